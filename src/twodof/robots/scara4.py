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

from .base import RigidRobot
from .kinematics import dh_chain

__all__ = ["Scara4"]


@dataclass(frozen=True, eq=False)
class Scara4(RigidRobot):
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

    def mass_matrix(self, q):
        q = np.asarray(q, float)
        aux1, aux2, aux3, ma, _ = self.aux()
        j4 = self.params["J4"] + self.params["JL"]
        c2 = np.cos(q[..., 1])
        H11 = aux1 + 2 * aux2 * c2                                                 # (A.3)
        H12 = aux3 + aux2 * c2
        shape = np.shape(H11)
        b = lambda v: np.broadcast_to(v, shape)  # noqa: E731
        z = b(0.0)
        rows = [[H11, H12, z, b(j4)],
                [H12, b(aux3), z, b(j4)],
                [z, z, b(ma), z],
                [b(j4), b(j4), z, b(j4)]]
        return np.stack([np.stack(r, -1) for r in rows], -2)

    def coriolis(self, q, qd):
        q, qd = np.asarray(q, float), np.asarray(qd, float)
        _, aux2, _, _, _ = self.aux()
        s2 = np.sin(q[..., 1])
        q1d, q2d = qd[..., 0], qd[..., 1]
        c1 = 2 * aux2 * s2 * q1d * q2d + aux2 * s2 * q2d ** 2                         # (A.3)
        c2 = aux2 * q1d ** 2 * s2
        z = np.zeros_like(c1)
        return np.stack(np.broadcast_arrays(-c1, c2, z, z), -1)                      # (A.2): −c1, +c2

    def gravity(self, q):
        q = np.asarray(q, float)
        _, _, _, ma, _ = self.aux()
        z = np.zeros(q.shape[:-1])
        G3 = ma * self.params["g"] + z
        return np.stack(np.broadcast_arrays(z, z, G3, z), -1)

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
