"""Linear decoupled joint models from a rigid robot, sec. 2.2, (2.3)–(2.12).

Every configuration-dependent coefficient (H_ij, h_ijk, G_i) is bounded by
its maximum magnitude over the joint space (2.3), found numerically (a grid
over the joint ranges refined by bounded quasi-Newton search), so the same
code serves any robot that gives H(q) and G(q); the Christoffel symbols h_ijk
come from the mass matrix (:meth:`RigidRobot.christoffel`).

For the planar robot and the SCARA the terms peak at the same configuration,
so the joint-space maximum equals the term-by-term bound of (4.4) and (4.8).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import optimize

from .errors import TwoDOFError

__all__ = ["JointModel", "joint_models", "bound"]


class LinearizeError(TwoDOFError, ValueError):
    """Bad arguments to :func:`joint_models`."""


@dataclass(frozen=True, eq=False)
class JointModel:
    """q_i(s) = (u_i − Td_i)/(H̄ii s² + M2 s + M4): the (num, den) a design takes.

    Unpacks as ``num, den = model``. For regulation M2 = 0 and M4 = Ḡi (2.8).
    """

    joint: int
    num: np.ndarray
    den: np.ndarray
    mode: str
    H_bar: float
    G_bar: float
    M: dict = field(default_factory=dict)  #: M1..M4 of (2.10)–(2.11) for "sinusoid"

    def __iter__(self):
        yield self.num
        yield self.den


def bound(f, robot, n_grid: int = 9, refine: int = 3) -> float:
    """max over the joint ranges of |f(q)| (f vectorized over leading axes).

    A full grid with `n_grid` points per joint (endpoints and the middle
    included), then L-BFGS-B from the `refine` best grid points.
    """
    lim = robot.joint_limits
    axes = [np.linspace(lo, hi, n_grid) for lo, hi in lim]
    Q = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, robot.n)
    vals = np.abs(f(Q))
    best = float(np.max(vals))
    for i in np.argsort(vals)[::-1][:refine]:
        res = optimize.minimize(lambda x: -abs(float(f(x[None, :])[0])), Q[i], method="L-BFGS-B",
                                bounds=[tuple(b) for b in lim],
                                options={"ftol": 1e-15, "gtol": 1e-12})
        best = max(best, -float(res.fun))
    return best


def joint_models(robot, mode: str = "regulation", amplitudes=None, frequencies=None):
    """Linear decoupled model of every joint, (2.8) or (2.12).

    Parameters
    ----------
    robot : RigidRobot
        Use the nominal parameters (the design model).
    mode : {"regulation", "sinusoid"}
        Regulation (2.5)–(2.8): H̄ii s² + Ḡi (gravity made proportional to
        q_i, assumption 2.3). Sinusoid (2.9)–(2.12): the other joints follow
        A_j sin(w_j t); H̄ii s² + M2 s + M4 with
        M1 = Σ_j H̄ij w_j² A_j, M2 = 2 Σ_k h̄_iik w_k A_k (the q'_i terms of
        Σ h_ijk q'_j q'_k, h symmetric in j, k), M3 = Σ_jk h̄_ijk w_j A_j w_k A_k,
        M4 = M1 + M3 + Ḡi (j, k ≠ i).
    amplitudes, frequencies : array_like, shape (n,)
        A_j (rad or m) and w_j (rad/s) for "sinusoid"; a joint that is held
        has amplitude 0.

    Returns
    -------
    list of JointModel
    """
    n = robot.n
    if robot.batch_shape:
        raise LinearizeError("joint_models needs a single robot, not a batch of variants")
    H_bar = [bound(lambda Q, i=i: robot.mass_matrix(Q)[..., i, i], robot) for i in range(n)]
    G_bar = [bound(lambda Q, i=i: robot.gravity(Q)[..., i], robot) for i in range(n)]
    if mode == "regulation":
        return [JointModel(joint=i, num=np.array([1.0]), den=np.array([H_bar[i], 0.0, G_bar[i]]),
                           mode=mode, H_bar=H_bar[i], G_bar=G_bar[i]) for i in range(n)]
    if mode != "sinusoid":
        raise LinearizeError(f"mode must be 'regulation' or 'sinusoid', got {mode!r}")
    if amplitudes is None or frequencies is None:
        raise LinearizeError("mode='sinusoid' needs the other joints' amplitudes and frequencies")
    A = np.asarray(amplitudes, float)
    w = np.asarray(frequencies, float)
    if A.shape != (n,) or w.shape != (n,):
        raise LinearizeError(f"amplitudes and frequencies need shape ({n},), got {A.shape}, {w.shape}")
    if np.any(~np.isfinite(A)) or np.any(~np.isfinite(w)) or np.any(w < 0):
        raise LinearizeError("amplitudes must be finite and frequencies finite and >= 0")
    A = np.abs(A)
    Hb = np.array([[bound(lambda Q, i=i, j=j: robot.mass_matrix(Q)[..., i, j], robot)
                    for j in range(n)] for i in range(n)])
    gam = lambda i, j, k: bound(lambda Q: robot.christoffel(Q)[..., i, j, k], robot)  # noqa: E731
    models = []
    for i in range(n):
        others = [j for j in range(n) if j != i]
        M1 = sum(Hb[i, j] * w[j] ** 2 * A[j] for j in others)
        M2 = 2 * sum(gam(i, i, k) * w[k] * A[k] for k in others if A[k] > 0)
        M3 = sum(gam(i, j, k) * w[j] * A[j] * w[k] * A[k]
                 for j in others for k in others if A[j] > 0 and A[k] > 0)
        M4 = M1 + M3 + G_bar[i]
        models.append(JointModel(joint=i, num=np.array([1.0]),
                                 den=np.array([H_bar[i], M2, M4]), mode=mode, H_bar=H_bar[i],
                                 G_bar=G_bar[i], M={"M1": M1, "M2": M2, "M3": M3, "M4": M4}))
    return models
