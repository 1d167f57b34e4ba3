"""Cascade control on inverse dynamics for flexible-joint robots, (5.8)–(5.15).

Stage one linearizes the link subsystem (5.4): with
z_d = K⁻¹ [H(q) w + C(q, q') q' + G(q)] (5.10) it becomes q'' = w + H⁻¹ K e_z
(5.11), one double integrator per joint driven by the link controller's w
(5.12). Stage two linearizes the rotor subsystem (5.5): with
u = J v + B_z + G_z (5.13) it becomes z'' = v (5.14)–(5.15), driven by the
rotor controller's v with reference z_d. Both stages use the nominal model,
so the linearization is inexact, as in the dissertation. The controller
needs q, q', z, z' (assumption 5.2).

With (5.6)–(5.7), B_z + G_z = J H⁻¹ (K z − C q' − G) + K z, so
u = J (v + q̈_est) + K z with q̈_est = H⁻¹ (K z − C q' − G) (5.3): the link
acceleration the nominal model predicts from the measured deflection.

The derivative z_d' that a rotor controller with derivative action (PD)
needs is computed, not guessed: by the chain rule,
z_d' = K⁻¹ [∂/∂q (H w) q' + ∂/∂(q, q')(C q' + G) (q', q̈_est) + H w'],
the directional derivative along (q', q̈_est) of the model's terms (a
central difference of the exact model functions, step 1e-5 scaled), and
w' from the link controllers' own state equations with r', r'' and q̈_est.
2DOF rotor controllers are proper and need no z_d'.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import designer
from ..errors import DesignError
from ..pid import pd_from_bandwidth
from ..robots.flexible import FlexibleRobot
from .linear import bank, joint_ss

__all__ = ["CascadeController", "cascade_2dof", "cascade_pd"]

DOUBLE_INTEGRATOR = ([1.0], [1.0, 0.0, 0.0])   #: the linearized stages (5.12), (5.15)


@dataclass(frozen=True, eq=False)
class CascadeController:
    """Link-stage controllers (output w), rotor-stage controllers (output v) and the
    nominal flexible model used by (5.10) and (5.13).

    Attributes
    ----------
    link : tuple of PolynomialController
        Per joint, the link stage's controller (h, q, k on the double integrator
        (5.12)): w from the link reference r and the link position q.
    rotor : tuple of PolynomialController
        Per joint, the rotor stage's controller (on the double integrator (5.15)): v
        from the deflection reference z_d and the deflection z = qM − q.
    model : FlexibleRobot
        The nominal flexible model of (5.10) and (5.13): one robot, not a batch.
    name : str
        The label in tables and plots.
    kind : str
        The controller kind (:mod:`twodof.control.kinds`): "cascade-2dof" or
        "cascade-pd".

    Raises
    ------
    DesignError
        Not n link and n rotor controllers for the model's n joints, or a model that
        is a batch of robots.

    References
    ----------
    Bisso (1999), sec. 5.3.2, (5.8)–(5.15).
    """

    link: tuple
    rotor: tuple
    model: FlexibleRobot
    name: str = "cascade"
    kind: str = "cascade-2dof"     #: the controller kind (:mod:`twodof.control.kinds`)

    def __post_init__(self):
        n = self.model.n
        if len(self.link) != n or len(self.rotor) != n:
            raise DesignError(f"a cascade for {n} joints needs {n} link and {n} rotor controllers")
        if self.model.batch_shape:
            raise DesignError("the cascade's nominal model must be a single robot")

    def banks(self):
        """(link bank, rotor bank) as engine state-space banks."""
        return (bank([joint_ss(c.h, c.q, c.k) for c in self.link]),
                bank([joint_ss(c.h, c.q, c.k) for c in self.rotor]))

    def engine_form(self):
        """(link JointSS, rotor JointSS, nominal model, z_d' needed) for the engine."""
        link = [joint_ss(c.h, c.q, c.k) for c in self.link]
        rotor = [joint_ss(c.h, c.q, c.k) for c in self.rotor]
        return link, rotor, self.model, self.needs_zd_dot

    @property
    def needs_zd_dot(self) -> bool:
        """True when a rotor controller uses the derivative of its reference."""
        return bool(np.any(self.banks()[1][3][:, 1] != 0))

    def output(self, q, qd, z, zd, x1, x2, r, rd, rdd, t=0.0):
        """Reference implementation (numpy) of one evaluation: returns
        u, z_d, z_d', x1', x2'. The engine's compiled version must agree.

        Parameters
        ----------
        q, qd : ndarray, shape (n,)
            Link positions (rad) and speeds (rad/s).
        z, zd : ndarray, shape (n,)
            Deflections z = qM − q (rad) and their speeds (rad/s).
        x1, x2 : ndarray
            The link stage's and the rotor stage's controller states, the joints'
            states one after the other (:meth:`banks`).
        r, rd, rdd : ndarray, shape (n,)
            The link reference and its first two derivatives: rad, rad/s, rad/s².
        t : float
            Time, s (for a time-varying model).

        Returns
        -------
        u : ndarray, shape (n,)
            The motor torques (5.13), N m.
        z_d, z_d_dot : ndarray, shape (n,)
            The deflection reference (5.10), rad, and its derivative, rad/s (zero
            unless a rotor controller needs it).
        dx1, dx2 : ndarray
            The derivatives of `x1` and `x2`.
        """
        (A1, B1, C1, D1, off1, _), (A2, B2, C2, D2, off2, _) = self.banks()
        rig, K, J = self.model.rigid, self.model.K, self.model.J
        n = self.model.n

        def out(C, D, off, x, a, b, c, d):
            y = D[:, 0] * a + D[:, 1] * b + D[:, 2] * c + D[:, 3] * d
            return y + np.array([C[off[i]:off[i + 1]] @ x[off[i]:off[i + 1]] for i in range(n)])

        def deriv(A, B, off, x, a, b, c, d):
            dx = A @ x
            for i in range(n):
                s = slice(off[i], off[i + 1])
                dx[s] += B[s] @ np.array([a[i], b[i], c[i], d[i]])
            return dx
        w = out(C1, D1, off1, x1, r, rd, q, qd)
        dx1 = deriv(A1, B1, off1, x1, r, rd, q, qd)
        H, b = rig.terms(q, qd, t)
        z_d = (H @ w + b) / K                                           # (5.10)
        qdd = np.linalg.solve(H, K * z - b)                             # (5.3)
        z_d_dot = np.zeros(n)
        if self.needs_zd_dot:
            wdot = out(C1, D1, off1, dx1, rd, rdd, qd, qdd)
            eps = 1e-5 / max(1.0, np.max(np.abs(qd)), np.max(np.abs(qdd)))
            Hp, bp = rig.terms(q + eps * qd, qd + eps * qdd, t)
            Hm, bm = rig.terms(q - eps * qd, qd - eps * qdd, t)
            z_d_dot = (((Hp - Hm) @ w + bp - bm) / (2 * eps) + H @ wdot) / K
        v = out(C2, D2, off2, x2, z_d, z_d_dot, z, zd)
        dx2 = deriv(A2, B2, off2, x2, z_d, z_d_dot, z, zd)
        u = J * (v + qdd) + K * z                                       # (5.13)
        return u, z_d, z_d_dot, dx1, dx2


def cascade_2dof(model: FlexibleRobot, rigid_rho=1e9, rigid_sigma=1e4, rotor_rho=1e11,
                 rotor_sigma=1e4, poles="separate", delta_r=(1.0, 10.0)) -> CascadeController:
    """2DOF controllers in both stages, designed on 1/s² with step modes (sec. 5.3.3).

    The default (3.56) variant with δ_r = s + 10 gives the printed rigid-stage pair
    −125.74 ± 125.74j (the −10 beside it is δ_r's root, chosen: the text does not state
    δ_r); with poles="extended" (3.55) the rotor loop (~68 rad/s) is too slow for the
    link loop and the cascade loses stability.

    Parameters
    ----------
    model : FlexibleRobot
        The nominal flexible model (5.10), (5.13).
    rigid_rho, rigid_sigma : float
        Output-error weight (3.44) and observer weight (3.51) of the link stage.
    rotor_rho, rotor_sigma : float
        The same of the rotor stage.
    poles : {"separate", "extended"}
        δ̄F = δF·δ_r (3.56), or the extended factorization (3.55), in both stages.
    delta_r : sequence of float
        δ_r(s) for "separate", highest power first (default s + 10); ignored for
        "extended".

    Returns
    -------
    CascadeController
        Kind "cascade-2dof", the same controller on every joint of each stage.

    Raises
    ------
    WeightError
        A weight that is not a finite number > 0.
    DesignError
        A `delta_r` the design refuses (not stable, or of the wrong degree).

    References
    ----------
    Bisso (1999), sec. 5.3.3, (3.55), (3.56).
    """
    kw = dict(poles=poles, delta_r=list(delta_r) if poles == "separate" else None)
    link = designer.plant(*DOUBLE_INTEGRATOR, rigid_rho, rigid_sigma, **kw)
    rotor = designer.plant(*DOUBLE_INTEGRATOR, rotor_rho, rotor_sigma, **kw)
    n = model.n
    return CascadeController(link=(link,) * n, rotor=(rotor,) * n, model=model, name="2dof")


def cascade_pd(model: FlexibleRobot, rigid_w=20.0, rotor_w=40.0) -> CascadeController:
    """PD in both stages: Kp = w², Kd = 2w, w = 20 (link) and 40 (rotor) rad/s (sec. 5.3.3).

    Each stage's PD is critically damped on its double integrator (5.12), (5.15)
    (:func:`twodof.pid.pd_from_bandwidth`).

    Parameters
    ----------
    model : FlexibleRobot
        The nominal flexible model (5.10), (5.13).
    rigid_w : float
        The link stage's double root, rad/s.
    rotor_w : float
        The rotor stage's double root, rad/s.

    Returns
    -------
    CascadeController
        Kind "cascade-pd".

    Raises
    ------
    DesignError
        A bandwidth that is not a finite number > 0.

    References
    ----------
    Bisso (1999), sec. 5.3.3.
    """
    n = model.n
    return CascadeController(link=(pd_from_bandwidth(rigid_w),) * n,
                             rotor=(pd_from_bandwidth(rotor_w),) * n, model=model, name="pd",
                             kind="cascade-pd")
