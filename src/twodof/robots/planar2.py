"""Planar two-link robot in a vertical plane, eqs. (4.1)–(4.3), Table 4.1.

q = (q1, q2) rad, q1 from the horizontal, q2 relative to link 1. A point
load mL (kg) with inertia JL (kg m²) sits at the end of link 2.

One correction to the printed model: (4.2) gives
H12 = m2 (lc2² + l1 lc2 cos q2) + mL l2² + J2 + JL, without the load's
mL l1 l2 cos q2, while its Coriolis constant α = m2 l1 lc2 + mL l1 l2 (4.3)
and H11 include the load. The printed H12 is not the mass matrix of any
Lagrangian (Ḣ − 2C would not be skew, energy would not be conserved), so here
H12 = m2 lc2² + mL l2² + J2 + JL + α cos q2, which equals (4.2) when mL = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kernels
from .base import RigidRobot

__all__ = ["Planar2"]


@dataclass(frozen=True, eq=False)
class Planar2(RigidRobot):
    """Dynamics in :func:`twodof.robots.kernels.planar2_terms`."""

    PARAMETERS = ("m1", "m2", "l1", "l2", "lc1", "lc2", "J1", "J2", "mL", "JL", "g")
    KIND = kernels.PLANAR2

    def potential_energy(self, q):
        q = np.asarray(q, float)
        p = self.params
        k12 = p["m2"] * p["lc2"] + p["mL"] * p["l2"]
        return p["g"] * ((p["m1"] * p["lc1"] + (p["m2"] + p["mL"]) * p["l1"]) * np.sin(q[..., 0])
                         + k12 * np.sin(q[..., 0] + q[..., 1]))

    def forward_kinematics(self, q):
        """End-effector position (x, y), m, shape (..., 2)."""
        q = np.asarray(q, float)
        p = self.params
        x = p["l1"] * np.cos(q[..., 0]) + p["l2"] * np.cos(q[..., 0] + q[..., 1])
        y = p["l1"] * np.sin(q[..., 0]) + p["l2"] * np.sin(q[..., 0] + q[..., 1])
        return np.stack([x, y], -1)
