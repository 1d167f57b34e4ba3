"""SCARA robot with 4 joints (θ1, θ2, d3, θ4), appendix A, (A.1)–(A.4), Table A.2.

Joints 1, 2 and 4 turn about vertical axes, d3 translates vertically; only d3
feels gravity, G3 = m_a g. A load mL (kg), JL (kg m²) is carried by the end
effector.

As printed, (A.2) couples joints 1, 2, 4 through J4. With a load the
end-effector inertia about its axis is J4 + JL (JL enters J_a of (A.4) in the
same places), so the coupling entries H14 = H24 = H44 use J4 + JL here; with
JL = 0 this is (A.2) exactly and H is the mass matrix of a Lagrangian.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .base import RigidRobot
from .kinematics import dh_chain
from .registry import robot_kind

__all__ = ["Scara4"]


@njit(cache=True, inline="always")
def scara4_prepare(p, c):
    """aux1, aux2, aux3, m_a of (A.4), the coupling inertia J4 + JL and m_a g."""
    J1, J2, J3, J4, m1, m2, m3, m4 = p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]
    l1, l2, lc1, lc2 = p[8], p[9], p[10], p[11]      # p[12] = d0 is kinematic only
    mL, JL, g = p[13], p[14], p[15]
    ma = m3 + m4 + mL                                                             # (A.4)
    Ja = J3 + J4 + JL
    c[0] = J1 + J2 + Ja + (m2 + ma) * l1 * l1 + m2 * lc2 * lc2 + ma * l2 * l2 + m1 * lc1 * lc1
    c[1] = m2 * l1 * lc2 + ma * l2 * l1
    c[2] = J2 + Ja + m2 * lc2 * lc2 + ma * l2 * l2
    c[3] = ma
    c[4] = J4 + JL
    c[5] = ma * g


@njit(cache=True, inline="always")
def scara4_dynamics(c, t, x, H, b):
    aux2 = c[1]
    c2, s2 = math.cos(x[1]), math.sin(x[1])
    for i in range(4):
        for j in range(4):
            H[i, j] = 0.0
    H[0, 0] = c[0] + 2.0 * aux2 * c2                                              # (A.3)
    H[0, 1] = c[2] + aux2 * c2
    H[1, 0] = H[0, 1]
    H[1, 1] = c[2]
    H[2, 2] = c[3]
    H[0, 3] = c[4]
    H[3, 0] = c[4]
    H[1, 3] = c[4]
    H[3, 1] = c[4]
    H[3, 3] = c[4]
    qd0, qd1 = x[4], x[5]
    b[0] = -(2.0 * aux2 * s2 * qd0 * qd1 + aux2 * s2 * qd1 * qd1)                 # (A.2): -c1
    b[1] = aux2 * qd0 * qd0 * s2
    b[2] = c[5]
    b[3] = 0.0


@robot_kind("scara4", prepare=scara4_prepare, dynamics=scara4_dynamics, nconst=6, data="scara4")
@dataclass(frozen=True, eq=False)
class Scara4(RigidRobot):
    """Dynamics in :func:`scara4_dynamics`.

    The four-joint SCARA of sec. 4.4 and appendix A (DH Table A.1, parameters Table A.2).

    Parameters
    ----------
    %(robot_fields)s

    %(robot_raises)s

    References
    ----------
    Bisso (1999), sec. 4.4, appendix A, Tables A.1, A.2.
    """

    PARAMETERS = ("J1", "J2", "J3", "J4", "m1", "m2", "m3", "m4", "l1", "l2", "lc1", "lc2",
                  "d0", "mL", "JL", "g")

    def aux(self):
        """aux1, aux2, aux3, m_a, J_a of (A.4)."""
        p = self.params
        ma = p["m3"] + p["m4"] + p["mL"]
        Ja = p["J3"] + p["J4"] + p["JL"]
        aux1 = (p["J1"] + p["J2"] + Ja + (p["m2"] + ma) * p["l1"] ** 2 + p["m2"] * p["lc2"] ** 2
                + ma * p["l2"] ** 2 + p["m1"] * p["lc1"] ** 2)
        aux2 = p["m2"] * p["l1"] * p["lc2"] + ma * p["l2"] * p["l1"]
        aux3 = p["J2"] + Ja + p["m2"] * p["lc2"] ** 2 + ma * p["l2"] ** 2
        return aux1, aux2, aux3, ma, Ja

    def potential_energy(self, q):
        q = np.asarray(q, float)
        _, _, _, ma, _ = self.aux()
        return ma * self.params["g"] * q[..., 2]

    def dh_table(self, q):
        """Rows (α, a, d, θ) of Table A.1 at q.

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint positions, rad or m.

        Returns
        -------
        ndarray
            The DH rows (alpha, a, d, theta) of Table A.1 at q.
        """
        q = np.asarray(q, float)
        p = self.params
        zero = np.zeros(q.shape[:-1])
        return [(zero, p["l1"] + zero, p["d0"] + zero, q[..., 0]),
                (np.pi + zero, p["l2"] + zero, zero, q[..., 1]),
                (zero, zero, q[..., 2], zero),
                (zero, zero, zero, q[..., 3])]

    def forward_kinematics(self, q) -> np.ndarray:
        """T_0^4 (A.1), the end-effector pose in the base frame, shape (..., 4, 4).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint positions, rad or m.

        Returns
        -------
        ndarray
        """
        return dh_chain(self.dh_table(q))
