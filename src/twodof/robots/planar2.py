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

from .base import RigidRobot

__all__ = ["Planar2"]


@dataclass(frozen=True, eq=False)
class Planar2(RigidRobot):
    PARAMETERS = ("m1", "m2", "l1", "l2", "lc1", "lc2", "J1", "J2", "mL", "JL", "g")

    def _terms(self):
        p = self.params
        alpha = p["m2"] * p["l1"] * p["lc2"] + p["mL"] * p["l1"] * p["l2"]        # (4.3)
        h22 = p["m2"] * p["lc2"] ** 2 + p["mL"] * p["l2"] ** 2 + p["J2"] + p["JL"]
        h11 = (p["m1"] * p["lc1"] ** 2 + p["m2"] * (p["l1"] ** 2 + p["lc2"] ** 2)
               + p["mL"] * (p["l1"] ** 2 + p["l2"] ** 2) + p["J1"] + p["J2"] + p["JL"])
        return alpha, h11, h22

    def mass_matrix(self, q):
        q = np.asarray(q, float)
        alpha, h11, h22 = self._terms()
        c2 = np.cos(q[..., 1])
        H11 = h11 + 2 * alpha * c2
        H12 = h22 + alpha * c2
        H22 = np.broadcast_to(h22, np.shape(H11))
        return np.stack([np.stack([H11, H12], -1), np.stack([H12, H22], -1)], -2)

    def coriolis(self, q, qd):
        q, qd = np.asarray(q, float), np.asarray(qd, float)
        alpha, _, _ = self._terms()
        s2 = np.sin(q[..., 1])
        q1d, q2d = qd[..., 0], qd[..., 1]
        c1 = -alpha * (2 * q1d * q2d + q2d ** 2) * s2                                 # (4.2)
        c2 = alpha * q1d ** 2 * s2
        return np.stack(np.broadcast_arrays(c1, c2), -1)

    def gravity(self, q):
        q = np.asarray(q, float)
        p = self.params
        g = p["g"]
        c1, c12 = np.cos(q[..., 0]), np.cos(q[..., 0] + q[..., 1])
        k12 = p["m2"] * p["lc2"] + p["mL"] * p["l2"]
        G1 = g * ((p["m1"] * p["lc1"] + (p["m2"] + p["mL"]) * p["l1"]) * c1 + k12 * c12)
        G2 = g * k12 * c12
        return np.stack(np.broadcast_arrays(G1, G2), -1)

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
