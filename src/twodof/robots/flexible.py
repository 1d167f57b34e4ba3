"""Flexible-joint robots: Spong's simplified model (2.17)–(2.19).

    H(q) q'' + C(q, q') q' + G(q) + K (q − qM) = 0        (2.17)
    J qM'' − K (q − qM) = u − Td                           (2.18)

over any rigid model of the library (H, C q', G from its kernel), with a
diagonal stiffness K (N m/rad) and rotor inertias J (kg m², link side,
J = N² Jm of (2.19)). State (q, q', qM, qM'). In z = qM − q (5.1)–(5.7):

    H q'' + C q' + G = K z                                  (5.4)
    J z'' + B_z(q, q') + G_z(q, z) = u                      (5.5)
    B_z = −J H⁻¹ C q',   G_z = J H⁻¹ (K z − G) + K z        (5.6), (5.7)

As K → ∞, q → qM and the model tends to the rigid robot with the rotor
inertias added to the diagonal of H: (H + J) q'' + C q' + G = u.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .base import RigidRobot, RobotError, _rows, frozen

__all__ = ["FlexibleRobot"]


def _vec(v, n, name):
    a = np.asarray(v, float)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape[-1:] != (n,):
        raise RobotError(f"{name} needs {n} values (one per joint), got shape {a.shape}")
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise RobotError(f"{name} must be finite and > 0, got {v!r}")
    a = a.copy()
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class FlexibleRobot:
    """Spong's flexible-joint model (2.17)–(2.19) over a rigid model of the library.

    Parameters
    ----------
    rigid : RigidRobot
        The links' model (H, C q', G from its kernel).
    K : array_like, shape (n,) or (B, n)
        Joint stiffness, N m/rad, > 0.
    J : array_like, shape (n,) or (B, n)
        Rotor inertia, link side (J = N² Jm of (2.19)), kg m², > 0.
    name : str
        Default: the rigid model's name + "-flexible".

    Raises
    ------
    RobotError
        K or J of the wrong shape, not finite or not > 0.

    References
    ----------
    Spong (1987); Bisso (1999), (2.17)–(2.19), (5.1)–(5.7), Table 5.1.
    """

    rigid: RigidRobot
    K: np.ndarray
    J: np.ndarray
    name: str = ""

    def __post_init__(self):
        n = self.rigid.n
        object.__setattr__(self, "K", _vec(self.K, n, "stiffness K"))
        object.__setattr__(self, "J", _vec(self.J, n, "rotor inertia J"))
        if not self.name:
            object.__setattr__(self, "name", f"{self.rigid.name}-flexible")

    @property
    def n(self) -> int:
        """Number of joints (links)."""
        return self.rigid.n

    def design_key(self) -> tuple:
        """As :meth:`RigidRobot.design_key`: the links', stiffness, rotor inertia, name."""
        return ("FlexibleRobot", self.rigid.design_key(), frozen(self.K), frozen(self.J),
                self.name)

    @property
    def joint_names(self):
        """The rigid model's joint names."""
        return self.rigid.joint_names

    @property
    def batch_shape(self) -> tuple:
        """Broadcast shape of the rigid parameters, K and J (() for one robot)."""
        return np.broadcast_shapes(self.rigid.batch_shape, self.K.shape[:-1], self.J.shape[:-1])

    # ------------------------------------------------------------- engine protocol
    @property
    def kind(self):
        """The rigid model's registered kind: the engine runs Spong's model over it."""
        return self.rigid.kind

    #: True: the engine integrates Spong's model (2.17)-(2.18)
    FLEXIBLE = True

    @property
    def nconst(self) -> int:
        """Length of the rigid kernel's constants vector."""
        return self.rigid.nconst

    def engine_rows(self, nb: int):
        """(P, K, J) rows for nb batch members.

        Parameters
        ----------
        nb : int
            Batch members.

        Returns
        -------
        P, K, J : ndarray
        """
        P = self.rigid.engine_rows(nb)[0]
        return P, _rows(self.K.reshape(-1, self.n), nb), _rows(self.J.reshape(-1, self.n), nb)

    # ------------------------------------------------------------------ dynamics
    def forward_dynamics(self, q, qd, qM, qMd, u, td=0.0, t=0.0):
        """(q'', qM'') of (2.17)–(2.18).

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Link positions (rad) and speeds (rad/s).
        qM, qMd : array_like, shape (..., n)
            Rotor positions (rad) and speeds (rad/s).
        u : array_like, shape (..., n)
            Motor torques, N m.
        td : array_like
            Disturbance torques Td of (2.18), N m.
        t : float
            Time, s.

        Returns
        -------
        qdd, qMdd : ndarray
            rad/s².
        """
        H, b = self.rigid.terms(q, qd, t)
        z = np.asarray(qM, float) - np.asarray(q, float)
        rhs = self.K * z - b
        rhs = np.broadcast_to(rhs, np.broadcast_shapes(rhs.shape, H.shape[:-1]))
        qdd = np.linalg.solve(np.broadcast_to(H, rhs.shape[:-1] + H.shape[-2:]),
                              rhs[..., None])[..., 0]
        qMdd = (np.asarray(u, float) - np.asarray(td, float) - self.K * z) / self.J
        return qdd, qMdd

    def z_terms(self, q, qd, z, t=0.0):
        """B_z (5.6) and G_z (5.7) of the rotor subsystem in z = qM − q.

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Link positions (rad) and speeds (rad/s).
        z : array_like, shape (..., n)
            qM − q, rad.
        t : float
            Time, s.

        Returns
        -------
        B_z, G_z : ndarray
            N m.
        """
        H, b = self.rigid.terms(q, qd, t)
        G = self.rigid.gravity(q, t)
        Cqd = b - G
        solve = lambda v: np.linalg.solve(H, v[..., None])[..., 0]  # noqa: E731
        Bz = -self.J * solve(Cqd)
        Gz = self.J * solve(self.K * np.asarray(z, float) - G) + self.K * np.asarray(z, float)
        return Bz, Gz

    def rigid_limit_forward_dynamics(self, q, qd, u, t=0.0):
        """q'' of the K → ∞ limit, (H + J) q'' + C q' + G = u.

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Link positions (rad) and speeds (rad/s).
        u : array_like, shape (..., n)
            Torques, N m.
        t : float
            Time, s.

        Returns
        -------
        ndarray
            rad/s².
        """
        H, b = self.rigid.terms(q, qd, t)
        Hj = H + np.einsum("...i,ij->...ij", np.broadcast_to(self.J, H.shape[:-1]), np.eye(self.n))
        return np.linalg.solve(Hj, (np.asarray(u, float) - b)[..., None])[..., 0]

    def equilibrium_rotor(self, q, t=0.0):
        """qM at rest at link position q: K (qM − q) = G(q).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Link positions, rad.
        t : float
            Time, s.

        Returns
        -------
        ndarray
            rad.
        """
        return np.asarray(q, float) + self.rigid.gravity(q, t) / self.K

    def energy(self, q, qd, qM, qMd):
        """Kinetic energy of links and rotors, spring energy and gravity, J.

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Link positions (rad) and speeds (rad/s).
        qM, qMd : array_like, shape (..., n)
            Rotor positions and speeds.

        Returns
        -------
        ndarray
        """
        z = np.asarray(qM, float) - np.asarray(q, float)
        qMd = np.asarray(qMd, float)
        return (self.rigid.energy(q, qd) + 0.5 * np.sum(self.J * qMd ** 2, -1)
                + 0.5 * np.sum(self.K * z ** 2, -1))

    # ------------------------------------------------------------------ variants
    def with_load(self, mL, JL) -> FlexibleRobot:
        """The robot carrying a load at the end effector (:meth:`RigidRobot.with_load <twodof.robots.base.RigidRobot.with_load>` of its rigid model).

        Parameters
        ----------
        mL : float
            Mass, kg.
        JL : float
            Inertia about its centre, kg m².

        Returns
        -------
        FlexibleRobot
        """
        return FlexibleRobot(self.rigid.with_load(mL, JL), self.K, self.J, self.name)

    def with_params(self, **changes) -> FlexibleRobot:
        """Replace rigid parameters, or K and J (per joint, arrays for a batch).

        Parameters
        ----------
        **changes : float or array_like
            Rigid parameters, or ``K``, ``J``.

        Returns
        -------
        FlexibleRobot
        """
        K = changes.pop("K", self.K)
        J = changes.pop("J", self.J)
        rigid = self.rigid.with_params(**changes) if changes else self.rigid
        return FlexibleRobot(rigid, K, J, self.name)

    def __repr__(self) -> str:
        return f"<FlexibleRobot {self.name!r} n={self.n} K={self.K.tolist()} J={self.J.tolist()}>"
