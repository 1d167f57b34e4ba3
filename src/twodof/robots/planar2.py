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

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .base import RigidRobot
from .registry import robot_kind

__all__ = ["Planar2"]


@njit(cache=True, inline="always")
def planar2_prepare(p, c):
    """Constants of (4.2)–(4.3): α, H11 − 2α cos q2, H22, and the two gravity gains."""
    m1, m2, l1, l2, lc1, lc2, J1, J2, mL, JL, g = (p[0], p[1], p[2], p[3], p[4], p[5], p[6],
                                                    p[7], p[8], p[9], p[10])
    c[0] = m2 * l1 * lc2 + mL * l1 * l2                                      # α (4.3)
    c[1] = (m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2) + mL * (l1 * l1 + l2 * l2)
            + J1 + J2 + JL)
    c[2] = m2 * lc2 * lc2 + mL * l2 * l2 + J2 + JL                           # H22
    c[3] = g * (m1 * lc1 + (m2 + mL) * l1)                                   # G1 on cos q1
    c[4] = g * (m2 * lc2 + mL * l2)                                          # G on cos(q1 + q2)


@njit(cache=True, inline="always")
def planar2_dynamics(c, t, x, H, b):
    """H (4.2) and b = C q' + G (4.3) at x = (q1, q2, q1', q2')."""
    alpha = c[0]
    # one sin/cos pair per angle (LLVM turns each pair into one sincos call) and
    # cos(q1 + q2) by the angle-sum identity: two sincos calls, not four cos/sin
    c1, s1 = math.cos(x[0]), math.sin(x[0])
    c2, s2 = math.cos(x[1]), math.sin(x[1])
    H[0, 0] = c[1] + 2.0 * alpha * c2
    H[0, 1] = c[2] + alpha * c2
    H[1, 0] = H[0, 1]
    H[1, 1] = c[2]
    g12 = c[4] * (c1 * c2 - s1 * s2)
    qd0, qd1 = x[2], x[3]
    b[0] = -alpha * (2.0 * qd0 * qd1 + qd1 * qd1) * s2 + c[3] * c1 + g12
    b[1] = alpha * qd0 * qd0 * s2 + g12


@robot_kind("planar2", prepare=planar2_prepare, dynamics=planar2_dynamics, nconst=5,
            data="planar2")
@dataclass(frozen=True, eq=False)
class Planar2(RigidRobot):
    """Dynamics in :func:`planar2_dynamics`.

    The two-link planar robot of sec. 4.3 (Table 4.1) in a vertical plane.

    Parameters
    ----------
    %(robot_fields)s

    %(robot_raises)s

    References
    ----------
    Bisso (1999), sec. 4.3, (4.1)–(4.6), Table 4.1.
    """

    PARAMETERS = ("m1", "m2", "l1", "l2", "lc1", "lc2", "J1", "J2", "mL", "JL", "g")

    def potential_energy(self, q):
        q = np.asarray(q, float)
        p = self.params
        k12 = p["m2"] * p["lc2"] + p["mL"] * p["l2"]
        return p["g"] * ((p["m1"] * p["lc1"] + (p["m2"] + p["mL"]) * p["l1"]) * np.sin(q[..., 0])
                         + k12 * np.sin(q[..., 0] + q[..., 1]))

    def forward_kinematics(self, q):
        """End-effector position (x, y), m, shape (..., 2).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint positions, rad or m.

        Returns
        -------
        ndarray, shape (..., 2)
        """
        q = np.asarray(q, float)
        p = self.params
        x = p["l1"] * np.cos(q[..., 0]) + p["l2"] * np.cos(q[..., 0] + q[..., 1])
        y = p["l1"] * np.sin(q[..., 0]) + p["l2"] * np.sin(q[..., 0] + q[..., 1])
        return np.stack([x, y], -1)
