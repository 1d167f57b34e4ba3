"""Linear decoupled joint models from a rigid robot, sec. 2.2, (2.3)–(2.12).

Every configuration-dependent coefficient (H_ij, h_ijk, G_i) is bounded by
its maximum magnitude over the joint space (2.3), found numerically (a grid,
or Sobol samples for many joints, refined by a pattern search in which every
step evaluates all candidate points and all terms in one vectorized call of
the compiled dynamics), so the same code serves any robot that gives H(q) and
G(q); the Christoffel symbols h_ijk come from the mass matrix
(:meth:`RigidRobot.christoffel`).

For the planar robot and the SCARA the terms peak at the same configuration,
so the joint-space maximum equals the term-by-term bound of (4.4) and (4.8).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.stats import qmc

from .errors import TwoDOFError

__all__ = ["JointModel", "joint_models", "bound", "maximize"]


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
    at: dict = field(default_factory=dict)  #: configurations where H̄ii ("H") and Ḡi ("G") peak

    def __iter__(self):
        yield self.num
        yield self.den


def _samples(lim, n_grid, n_random, seed):
    """The search's first points: a full grid of n_grid points per joint when that is
    at most n_random points, else a scrambled Sobol set; with the box's centre and (up to
    7 joints) its corners."""
    n = lim.shape[0]
    lo, hi = lim[:, 0], lim[:, 1]
    if n_grid ** n <= n_random:
        axes = [np.linspace(a, b, n_grid) for a, b in lim]
        Q = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, n)
    else:
        m = int(np.ceil(np.log2(n_random)))
        Q = lo + (hi - lo) * qmc.Sobol(n, scramble=True, seed=seed).random_base2(m)
        extra = [0.5 * (lo + hi)[None, :]]
        if n <= 7:
            corners = np.array(np.meshgrid(*[[0, 1]] * n, indexing="ij")).reshape(n, -1).T
            extra.append(lo + (hi - lo) * corners)
        Q = np.vstack([Q, *extra])
    return Q


def maximize(f, lim, n_grid: int = 9, n_random: int = 4096, refine: int = 16, seed: int = 0,
             rtol: float = 1e-10):
    """max over the box `lim` (n, 2) of |f_k(q)| for every column k of ``f(Q)``.

    `f` maps configurations Q (M, n) to values (M, F), vectorized, so each step of
    the search is one call for all points and all F functions. The search: samples
    (:func:`_samples`), then from the `refine` best samples of each function a
    pattern search (every joint ± a step, moved to the best improvement, the step
    halved when none improves) down to steps of `rtol` times the box.

    Returns (best (F,), at (F, n)): each maximum and the configuration reaching it.
    """
    lim = np.asarray(lim, float)
    n = lim.shape[0]
    lo, hi = lim[:, 0], lim[:, 1]
    width = np.where(hi > lo, hi - lo, 0.0)
    Q = _samples(lim, n_grid, n_random, seed)
    V = np.abs(np.asarray(f(Q), float))
    F = V.shape[1]
    k = min(refine, Q.shape[0])
    top = np.argsort(-V, axis=0)[:k].T                     # (F, k) sample indices
    S = Q[top]                                             # (F, k, n) starts
    SV = np.take_along_axis(V.T, top, axis=1)              # (F, k) their values
    step = np.broadcast_to(0.25 * width, (F, k, n)).copy()
    dirs = np.vstack([np.eye(n), -np.eye(n)])              # (2n, n)
    cols = np.arange(F)[:, None, None]
    for _ in range(400):
        if not np.any(step > rtol * np.maximum(width, 1e-300)):
            break
        C = np.clip(S[:, :, None, :] + dirs[None, None] * step[:, :, None, :], lo, hi)
        vals = np.abs(np.asarray(f(C.reshape(-1, n)), float)).reshape(F, k, 2 * n, F)
        own = vals[cols, np.arange(k)[None, :, None], np.arange(2 * n)[None, None, :],
                   np.broadcast_to(cols, (F, k, 2 * n))]   # (F, k, 2n): function f's own
        j = np.argmax(own, axis=2)
        best = np.take_along_axis(own, j[..., None], axis=2)[..., 0]
        up = best > SV
        S = np.where(up[..., None], np.take_along_axis(C, j[..., None, None], axis=2)[:, :, 0],
                     S)
        SV = np.where(up, best, SV)
        step = np.where(up[..., None], step, 0.5 * step)
    i = np.argmax(SV, axis=1)
    vmax = np.maximum(SV[np.arange(F), i], V.max(axis=0))
    at = np.where((SV[np.arange(F), i] >= V.max(axis=0))[:, None], S[np.arange(F), i],
                  Q[np.argmax(V, axis=0)])
    return vmax, at


def bound(f, robot, n_grid: int = 9, refine: int = 16) -> float:
    """max over the joint ranges of |f(q)| (f vectorized over leading axes): the scalar
    case of :func:`maximize`."""
    best, _ = maximize(lambda Q: np.asarray(f(Q), float)[:, None], robot.joint_limits,
                       n_grid=n_grid, refine=refine)
    return float(best[0])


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
    def diag_and_gravity(Q):
        H, b = robot.terms(Q)
        return np.concatenate([np.diagonal(H, axis1=-2, axis2=-1), b], axis=-1)
    best, at = maximize(diag_and_gravity, robot.joint_limits)
    H_bar, G_bar = best[:n].tolist(), best[n:].tolist()
    where = [{"H": at[i], "G": at[n + i]} for i in range(n)]
    if mode == "regulation":
        return [JointModel(joint=i, num=np.array([1.0]), den=np.array([H_bar[i], 0.0, G_bar[i]]),
                           mode=mode, H_bar=H_bar[i], G_bar=G_bar[i], at=where[i])
                for i in range(n)]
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
    Hb = maximize(lambda Q: robot.mass_matrix(Q).reshape(-1, n * n),
                  robot.joint_limits)[0].reshape(n, n)
    gb = maximize(lambda Q: robot.christoffel(Q).reshape(-1, n ** 3),
                  robot.joint_limits)[0].reshape(n, n, n)
    gam = lambda i, j, k: gb[i, j, k]  # noqa: E731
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
                                 G_bar=G_bar[i], M={"M1": M1, "M2": M2, "M3": M3, "M4": M4},
                                 at=where[i]))
    return models
