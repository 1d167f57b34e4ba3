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

from dataclasses import dataclass

import numpy as np

from . import kernels
from .base import RigidRobot
from .kinematics import dh_chain

__all__ = ["Scara4"]


@dataclass(frozen=True, eq=False)
class Scara4(RigidRobot):
    """Dynamics in :func:`twodof.robots.kernels.scara4_terms`."""

    PARAMETERS = ("J1", "J2", "J3", "J4", "m1", "m2", "m3", "m4", "l1", "l2", "lc1", "lc2",
                  "d0", "mL", "JL", "g")
    KIND = kernels.SCARA4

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
        """Rows (α, a, d, θ) of Table A.1 at q."""
        q = np.asarray(q, float)
        p = self.params
        zero = np.zeros(q.shape[:-1])
        return [(zero, p["l1"] + zero, p["d0"] + zero, q[..., 0]),
                (np.pi + zero, p["l2"] + zero, zero, q[..., 1]),
                (zero, zero, q[..., 2], zero),
                (zero, zero, zero, q[..., 3])]

    def forward_kinematics(self, q) -> np.ndarray:
        """T_0^4 (A.1), the end-effector pose in the base frame, shape (..., 4, 4)."""
        return dh_chain(self.dh_table(q))
