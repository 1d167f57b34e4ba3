"""Linear decoupled joint models from a rigid robot, sec. 2.2, (2.3)–(2.12).

Every configuration-dependent coefficient (H_ij, h_ijk, G_i) is bounded by
its maximum magnitude over the joint space (2.3), found numerically, so the same
code serves any robot that gives H(q) and G(q). The bounds H̄ii and Ḡi of every
model come from :func:`bound_terms`: Sobol samples (or a grid for few joints),
then a coordinate ascent whose every step maximizes a term exactly along one
joint (a term is a trigonometric polynomial of degree 2 in a revolute angle, a
parabola in a prismatic travel) over only the joints the term depends on (H_jj
on the joints after j), each step one vectorized evaluation of all starts. The
sinusoid's H̄ij and h̄ijk (all n² and n³ of them, the Christoffel symbols from
the mass matrix, :meth:`~twodof.robots.base.RigidRobot.christoffel`) come from :func:`maximize`, a
pattern search in which every step evaluates all candidate points and all terms
in one call.

For the planar robot and the SCARA the terms peak at the same configuration,
so the joint-space maximum equals the term-by-term bound of (4.4) and (4.8).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numba import njit

from .errors import TwoDOFError

__all__ = ["JointModel", "joint_models", "bound_terms", "bound", "maximize", "MAX_JOINTS",
           "MAX_SINUSOID_JOINTS"]


class LinearizeError(TwoDOFError, ValueError):
    """Bad arguments to :func:`joint_models`."""


@dataclass(frozen=True, eq=False)
class JointModel:
    """q_i(s) = (u_i − Td_i)/(H̄ii s² + M2 s + M4): the (num, den) a design takes.

    Unpacks as ``num, den = model``. For regulation M2 = 0 and M4 = Ḡi (2.8).

    Parameters
    ----------
    joint : int
        The joint, 0-based.
    num, den : ndarray
        c(s) = [1] and a(s) = H̄ii s² + M2 s + M4.
    mode : {"regulation", "sinusoid"}
        (2.8) or (2.12).
    H_bar : float
        H̄ii = max H_ii(q), kg m² (kg for a prismatic joint).
    G_bar : float
        Ḡi = max |G_i(q)|, N m (N).
    M : dict
        M1..M4 of (2.10)–(2.11) for "sinusoid".
    at : dict
        The configurations where H̄ii ("H") and Ḡi ("G") peak.

    References
    ----------
    Bisso (1999), sec. 2.2, (2.5)–(2.12).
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
        from scipy.stats import qmc    # scipy.stats (~0.5 s): only for arms of many joints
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

    Parameters
    ----------
    f : callable
        Q (M, n) -> values (M, F).
    lim : array_like, shape (n, 2)
        The box, rad or m.
    n_grid : int
        Grid points per joint when the grid is small enough.
    n_random : int
        Sobol samples otherwise.
    refine : int
        Best samples each function's search starts from.
    seed : int
        The Sobol scramble's seed.
    rtol : float
        The smallest step, relative to the box.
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
    case of :func:`maximize`.

    Parameters
    ----------
    f : callable
        q (..., n) -> values (...).
    robot : RigidRobot
        Whose joint ranges bound the search.
    n_grid, refine : int
        As in :func:`maximize`.

    Returns
    -------
    float
    """
    best, _ = maximize(lambda Q: np.asarray(f(Q), float)[:, None], robot.joint_limits,
                       n_grid=n_grid, refine=refine)
    return float(best[0])


#: the most joints :func:`joint_models` bounds by default (its `max_joints`): the search of
#: :func:`bound_terms` grows about as n³ (n batches per sweep of 2n bounds' starts, O(n)
#: per configuration): 3.7 s at 30 joints, 17 s at 40, 54 s at 60 (wall time; CPU 3.6,
#: 12.5, 45 s) on the 2-core machine of bench/joint_models.py; beyond 50 (~30 s) it is
#: refused rather than left running for minutes
MAX_JOINTS = 50
#: the most joints of the "sinusoid" mode: its H̄ij and h̄ijk are n² + n³ bounds of
#: :func:`maximize` (3 s for 2 joints, 6 s for 4, more than 5 minutes for 5)
MAX_SINUSOID_JOINTS = 4


def _evaluator(robot):
    """Q (M, n) -> (M, 2n): the diagonal of H and G, signed. A robot may give them itself
    (``diag_gravity_evaluator``: the chain kernel's O(n) per configuration), else from
    :meth:`RigidRobot.terms`."""
    own = getattr(robot, "diag_gravity_evaluator", None)
    if own is not None:
        return own()

    def f(Q):
        H, b = robot.terms(Q)
        return np.concatenate([np.diagonal(H, axis1=-2, axis2=-1), b], axis=-1)
    return f


def _structure(f, lim, types, scale, seed, tol=1e-9):
    """How each bound's function depends on each joint, measured: (dep, ok).

    dep[k, i] is False where function k does not vary with q_i (for a serial chain on a
    fixed base H_jj depends only on the joints after j, and G_j not on prismatic joints
    before j); ok says every function follows the model the line search is exact for:
    in a revolute q_i a trigonometric polynomial of degree <= 2 (the rotation enters H
    twice and G once), in a prismatic q_i a polynomial of degree <= 2. Measured along
    lines through 3 random configurations: 11 angles over a turn (harmonics 3..5 must
    vanish) or 5 points over twice the range (3rd and 4th differences must vanish), to
    `tol` times each function's `scale`."""
    n = lim.shape[0]
    rng = np.random.default_rng(seed)
    base = lim[:, 0] + (lim[:, 1] - lim[:, 0]) * rng.random((3, n))
    F = 2 * n
    dep = np.zeros((F, n), bool)
    ok = True
    for i in range(n):
        if types[i] == "R":
            line = base[:, i:i + 1] + 2 * np.pi * np.arange(11) / 11
        else:
            line = np.broadcast_to(lim[i, 0] + (lim[i, 1] - lim[i, 0]) *
                                   np.linspace(-0.5, 1.5, 5), (3, 5))
        P = np.repeat(base[:, None, :], line.shape[1], axis=1)
        P[:, :, i] = line
        V = np.asarray(f(P.reshape(-1, n)), float).reshape(P.shape[0], P.shape[1], F)
        lim_k = tol * scale                                            # (F,)
        dep[:, i] = np.max(np.abs(V - V[:, :1]), axis=(0, 1)) > lim_k
        if types[i] == "R":
            C = np.abs(np.fft.rfft(V, axis=1)) * (2 / 11)                # (3, 6, F)
            bad = np.max(C[:, 3:], axis=(0, 1)) > lim_k
        else:
            d3 = np.abs(np.diff(V, 3, axis=1)).max(axis=(0, 1))
            d4 = np.abs(np.diff(V, 4, axis=1)).max(axis=(0, 1))
            bad = np.maximum(d3, d4) > lim_k
        ok = ok and not bad.any()
    return dep, ok


@njit(cache=True)
def _trig_line_max(y, tc, lo, hi, grid, theta, val):
    """For each row r: the argmax theta[r] and max val[r] over [lo, hi] of |p(θ)|, p the
    trigonometric polynomial of degree 2 through y[r] (5 values) at θ = tc[r] + 2πl/5,
    l = 0..4 (exact: a discrete Fourier transform). A range of a turn or more is the
    whole circle. The best of a grid of `grid` intervals and of Newton's steps on p' = 0
    from each of the grid's local maxima of |p|, kept within the neighbouring intervals."""
    two_pi = 2.0 * math.pi
    full = hi - lo >= two_pi
    v = np.empty(grid + 1)
    for r in range(y.shape[0]):
        a0 = 0.0
        a1 = b1 = a2 = b2 = 0.0
        for l in range(5):
            t = two_pi * l / 5.0
            yl = y[r, l]
            a0 += yl
            a1 += yl * math.cos(t)
            b1 += yl * math.sin(t)
            a2 += yl * math.cos(2.0 * t)
            b2 += yl * math.sin(2.0 * t)
        a0 *= 0.2
        a1 *= 0.4
        b1 *= 0.4
        a2 *= 0.4
        b2 *= 0.4
        if full:
            plo, phi = -math.pi, math.pi
        else:
            plo, phi = lo - tc[r], hi - tc[r]
        h = (phi - plo) / grid
        for g in range(grid + 1):
            x = plo + g * h
            v[g] = (a0 + a1 * math.cos(x) + b1 * math.sin(x) + a2 * math.cos(2.0 * x)
                    + b2 * math.sin(2.0 * x))
        best, bx = -1.0, 0.0
        for g in range(grid + 1):
            xg = plo + g * h
            av = abs(v[g])
            if av > best:
                best, bx = av, xg
            if (g > 0 and av < abs(v[g - 1])) or (g < grid and av < abs(v[g + 1])):
                continue
            x = xg
            a, b = max(plo, xg - h), min(phi, xg + h)
            for _ in range(12):
                c1, s1 = math.cos(x), math.sin(x)
                c2, s2 = c1 * c1 - s1 * s1, 2.0 * s1 * c1
                d1 = -a1 * s1 + b1 * c1 - 2.0 * a2 * s2 + 2.0 * b2 * c2
                d2 = -a1 * c1 - b1 * s1 - 4.0 * a2 * c2 - 4.0 * b2 * s2
                if d2 == 0.0:
                    break
                xn = min(max(x - d1 / d2, a), b)
                if xn == x:
                    break
                x = xn
            av = abs(a0 + a1 * math.cos(x) + b1 * math.sin(x) + a2 * math.cos(2.0 * x)
                     + b2 * math.sin(2.0 * x))
            if av > best:
                best, bx = av, x
        t = tc[r] + bx
        if full:
            t = lo + (t - lo) % two_pi
        else:
            t = min(max(t, lo), hi)
        theta[r] = t
        val[r] = best


def _trig_max(y, tc, lo, hi, grid=32):
    """(argmax, max) over [lo, hi] of |p|, p through y (P, 5) at tc + 2πl/5
    (:func:`_trig_line_max`)."""
    theta, val = np.empty(y.shape[0]), np.empty(y.shape[0])
    _trig_line_max(np.ascontiguousarray(y), np.ascontiguousarray(tc), float(lo), float(hi),
                   grid, theta, val)
    return theta, val


def _quad_max(y, xc, d, lo, hi):
    """argmax and max over x in [lo, hi] of |p(x)|, p the parabola through y (P, 3) at
    x = xc, xc - d, xc + d: the ends and the vertex."""
    b = (y[:, 2] - y[:, 1]) / (2 * d)
    c = (y[:, 2] + y[:, 1] - 2 * y[:, 0]) / (2 * d * d)
    vert = np.where(c != 0, xc - b / np.where(c != 0, 2 * c, 1.0), lo)
    cand = np.stack([np.full_like(xc, lo), np.full_like(xc, hi), np.clip(vert, lo, hi)], 1)
    u = cand - xc[:, None]
    val = np.abs(y[:, :1] + b[:, None] * u + c[:, None] * u * u)
    j = np.argmax(val, axis=1)
    r = np.arange(y.shape[0])
    return cand[r, j], val[r, j]


def bound_terms(robot, progress=None, n_grid: int = 9, n_random: int = 16384,
                refine: int = 32, seed: int = 0, rtol: float = 1e-13,
                max_sweeps: int = 200):
    """H̄_jj = max |H_jj(q)| and Ḡ_j = max |G_j(q)| over the joint box (2.3), every j.

    The search: samples as :func:`maximize` takes them (`n_random` Sobol points, or a
    grid of `n_grid` per joint for few joints; one vectorized evaluation of all 2n
    functions), then from the `refine` best samples of each function a coordinate
    ascent in which each step maximizes the function exactly along one joint: the
    function is a trigonometric polynomial of degree 2 in a revolute angle and a
    parabola in a prismatic travel (:func:`_structure` measures this, and which joints
    each function depends on, for the robot at hand; a robot that does not follow it
    gets :func:`maximize` instead), so 5 (or 3) evaluations give the whole line and its
    maximum. Only the joints a function depends on are searched (H_jj: the joints after
    j). One step for all functions and starts is one evaluation batch of 2n·refine·5
    configurations, each O(n) for a chain (:meth:`~twodof.robots.chain.ChainRobot.diag_and_gravity`): O(n²)
    per batch, n batches per sweep. A start ends when a sweep gains less than `rtol`
    (relative, or 1e-13 of the function's size); every value evaluated in the box
    counts, so each bound is attained at the configuration returned with it. A
    dependence weaker than 1e-9 of a function's size is not searched (a bound may be low
    by that much).

    The search is local from its samples: a bound is the maximum it found, never more
    than the true one. On generated 12-joint arms (12 seeds) a search of 4 times the
    samples and 8 times the starts found no bound higher; on 30-joint arms (3 seeds) one
    of 8 times the samples and 4 times the starts found 0, 2 and 16 of the 60 higher,
    by up to 3 % (bench/joint_models.py and the tests hold the shipped arms).

    progress : callable(fraction), optional
        Called after the samples and after every sweep with the fraction of starts done.

    Returns (best (2n,), at (2n, n)): H̄_11..H̄_nn, Ḡ_1..Ḡ_n and where each is attained.

    Parameters
    ----------
    robot : RigidRobot
        A single robot (not a batch).
    progress : callable(fraction), optional
        Told the search's progress, 0 to 1.
    n_grid : int
        Grid points per joint for few joints.
    n_random : int
        Sobol samples.
    refine : int
        Best samples each ascent starts from.
    seed : int
        The Sobol scramble's seed.
    rtol : float
        Relative improvement below which an ascent stops.
    max_sweeps : int
        Most coordinate sweeps per start.

    Returns
    -------
    H_bar, G_bar : ndarray, shape (n,)
        The bounds, kg m² (kg) and N m (N).
    """
    lim = np.asarray(robot.joint_limits, float)
    n = lim.shape[0]
    f = _evaluator(robot)
    progress = _once_each(progress)
    Q = _samples(lim, n_grid, n_random, seed)
    V = np.abs(np.asarray(f(Q), float))
    # each function's size; one below 1e-6 of its kind's largest (H or G) is measured
    # against that floor, so that rounding noise around an exact zero counts as constant
    group = np.concatenate([np.full(n, V[:, :n].max()), np.full(n, V[:, n:].max())])
    scale = np.maximum(V.max(axis=0), 1e-6 * group)
    scale = np.where(scale > 0, scale, 1.0)
    dep, ok = _structure(f, lim, tuple(robot.joint_types), scale, seed)
    if not ok:
        return maximize(lambda X: f(X), lim, n_grid, n_random, refine, seed)
    if progress is not None:
        progress(0.05)
    asc = _Ascent(f, lim, tuple(robot.joint_types), dep, scale, Q, V, min(refine, Q.shape[0]))
    for sweep in range(max_sweeps):
        if not asc.active.any():
            break
        asc.sweep(rtol, max_sweeps - sweep - 1)
        if progress is not None:
            progress(0.05 + 0.95 * float(1 - asc.active.sum() / asc.total))
    asc.finish()
    if progress is not None:
        progress(1.0)
    return asc.rec, asc.rec_at


def _once_each(progress):
    """`progress` told each fraction once, increasing (None stays None)."""
    if progress is None:
        return None
    last = [-1.0]

    def tell(frac):
        if frac > last[0]:
            last[0] = frac
            progress(frac)
    return tell


class _Ascent:
    """The coordinate ascent of :func:`bound_terms`: for each of the F = 2n functions its
    k best samples as starts (S, their values SV, `active` while they gain), and the best
    value seen in the box per function (rec, at rec_at)."""

    def __init__(self, f, lim, types, dep, scale, Q, V, k):
        self.f, self.lim, self.types, self.dep = f, lim, types, dep
        self.n = n = lim.shape[0]
        self.F = F = 2 * n
        self.rec = V.max(axis=0)
        self.rec_at = Q[np.argmax(V, axis=0)].copy()
        top = np.argsort(-V, axis=0, kind="stable")[:k].T    # (F, k)
        self.S = Q[top].copy()                                # (F, k, n) the starts
        self.SV = np.take_along_axis(V.T, top, axis=1)        # (F, k)
        active = np.repeat(dep.any(axis=1)[:, None], k, axis=1)
        for a in range(F):                                    # starts equal where it matters
            proj = np.round(self.S[a][:, dep[a]], 15)
            _, first = np.unique(proj, axis=0, return_index=True)
            keep = np.zeros(k, bool)
            keep[first] = True
            active[a] &= keep
        self.active = active
        self.total = max(int(active.sum()), 1)
        self.atol = 1e-13 * scale
        self.width = lim[:, 1] - lim[:, 0]
        self.cols = np.arange(F)

    def sweep(self, rtol, left):
        """One sweep: each joint's line maximized for every active start, a pattern move,
        and the starts that stop (no gain, a twin, or no chance to reach the best)."""
        before, S_before = self.SV.copy(), self.S.copy()
        for i in range(self.n):
            if self.width[i] > 0:
                self._line(i)
        self._pattern_move(before, S_before)
        gain = self.SV - before
        self.active &= ~(gain <= rtol * np.abs(before) + self.atol[:, None])
        self._drop_twins()
        # a start below its function's best that would stay below it at its present gain
        # over every sweep left has no part in the bound (the budget decides it anyway)
        self.active &= ~(self.SV + np.maximum(gain, 0.0) * left <
                         self.rec[:, None] - self.atol[:, None])

    def _line(self, i):
        """Every active start that depends on joint i moved to its function's maximum
        along joint i: degree-2 trigonometric (5 points) or a parabola (3)."""
        lim, n, F, S, SV = self.lim, self.n, self.F, self.S, self.SV
        fi, ki = np.nonzero(self.active & self.dep[:, i][:, None])
        if fi.size == 0:
            return
        P0 = S[fi, ki]                               # (p, n)
        m = 5 if self.types[i] == "R" else 3
        offs = (2 * np.pi * np.arange(5) / 5 if m == 5 else
                np.array([0.0, -0.5, 0.5]) * self.width[i])
        X = np.repeat(P0[:, None, :], m, axis=1)
        X[:, :, i] += offs
        Y = np.asarray(self.f(X.reshape(-1, n)), float).reshape(fi.size, m, F)
        self._record(X.reshape(-1, n), np.abs(Y.reshape(-1, F)))
        y = Y[np.arange(fi.size), :, fi]             # (p, m): each start's own function
        cur = np.abs(y[:, 0])
        if m == 5:
            x, val = _trig_max(y, P0[:, i], lim[i, 0], lim[i, 1])
        else:
            x, val = _quad_max(y, P0[:, i], 0.5 * self.width[i], lim[i, 0], lim[i, 1])
        SV[fi, ki] = cur
        up = val > cur
        S[fi[up], ki[up], i] = x[up]
        SV[fi[up], ki[up]] = val[up]

    def _record(self, X, A):
        """Every evaluated point inside the box counts for the best value seen."""
        lim = self.lim
        inside = ((X >= lim[:, 0]) & (X <= lim[:, 1])).all(1)
        if inside.any():
            Ain = np.where(inside[:, None], A, -1.0)
            jb = np.argmax(Ain, axis=0)
            up = Ain[jb, self.cols] > self.rec
            self.rec = np.where(up, Ain[jb, self.cols], self.rec)
            self.rec_at[up] = X[jb[up]]

    def _pattern_move(self, before, S_before):
        """Hooke and Jeeves: along the sweep's own displacement d, to the sweep's start +
        2 d and + 4 d, for the starts the sweep moved: a ridge that is not along a joint is
        then followed in a few sweeps instead of zigzagged in many."""
        lim, S, SV = self.lim, self.S, self.SV
        fi, ki = np.nonzero(self.active & (SV > before))
        if not fi.size:
            return
        d = S[fi, ki] - S_before[fi, ki]
        X = np.clip(S[fi, ki][:, None, :] + np.array([1.0, 3.0])[None, :, None]
                    * d[:, None, :], lim[:, 0], lim[:, 1])
        Y = np.abs(np.asarray(self.f(X.reshape(-1, self.n)), float)).reshape(fi.size, 2, self.F)
        y = Y[np.arange(fi.size), :, fi]
        j = np.argmax(y, axis=1)
        yb = y[np.arange(fi.size), j]
        up = yb > SV[fi, ki]
        S[fi[up], ki[up]] = X[np.arange(fi.size), j][up]
        SV[fi[up], ki[up]] = yb[up]

    def _drop_twins(self):
        """Two starts of one function within 1e-4 of the box of each other climb the same
        hill: the lower one ends."""
        lim, dep = self.lim, self.dep
        for a in np.nonzero(self.active.sum(axis=1) > 1)[0]:
            ks = np.nonzero(self.active[a])[0]
            ks = ks[np.argsort(-self.SV[a, ks], kind="stable")]
            Z = (self.S[a, ks][:, dep[a]] - lim[dep[a], 0]) / \
                np.maximum(self.width[dep[a]], 1e-300)
            near = np.abs(Z[:, None, :] - Z[None, :, :]).max(axis=2) < 1e-4
            drop = np.triu(near, 1).any(axis=0)
            self.active[a, ks[drop]] = False

    def finish(self):
        """The starts' final points evaluated once more, each for its own function."""
        F, k = self.F, self.S.shape[1]
        Y = np.abs(np.asarray(self.f(self.S.reshape(-1, self.n)), float)).reshape(F, k, F)
        own = Y[self.cols, :, self.cols]                     # (F, k)
        j = np.argmax(own, axis=1)
        fin = own[self.cols, j]
        up = fin > self.rec
        self.rec = np.where(up, fin, self.rec)
        self.rec_at[up] = self.S[self.cols, j][up]


def joint_models(robot, mode: str = "regulation", amplitudes=None, frequencies=None, *,
                 progress=None, max_joints: int | None = MAX_JOINTS):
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
    progress : callable(fraction), optional
        Told the search's progress (:func:`bound_terms`), from 0 to 1.
    max_joints : int or None
        More joints than this are refused (:data:`MAX_JOINTS`; for "sinusoid"
        :data:`MAX_SINUSOID_JOINTS`; None: any).

    Returns
    -------
    list of JointModel
        One per joint; each unpacks as ``num, den``.

    Raises
    ------
    LinearizeError
        A batch of robots, too many joints, an unknown mode, or sinusoid amplitudes and
        frequencies missing, of the wrong shape or not finite.

    Notes
    -----
    H̄ii and Ḡi are found by :func:`bound_terms`; the sinusoid's H̄ij and h̄ijk by
    :func:`maximize` (all n² and n³ of them: that search does not scale with joints).

    References
    ----------
    Bisso (1999), sec. 2.2, (2.8), (2.12).

    Examples
    --------
    >>> from twodof import robots
    >>> from twodof.linearize import joint_models
    >>> m = joint_models(robots.load("scara4", "nominal"))[0]     # Table 4.4, joint 1
    >>> round(m.H_bar, 7), m.G_bar
    (4.2358756, 0.0)
    """
    n = robot.n
    A, w = _check_request(robot, mode, amplitudes, frequencies, max_joints)
    best, at = bound_terms(robot, progress=progress)
    H_bar, G_bar = best[:n].tolist(), best[n:].tolist()
    where = [{"H": at[i], "G": at[n + i]} for i in range(n)]
    if mode == "regulation":
        return [JointModel(joint=i, num=np.array([1.0]), den=np.array([H_bar[i], 0.0, G_bar[i]]),
                           mode=mode, H_bar=H_bar[i], G_bar=G_bar[i], at=where[i])
                for i in range(n)]
    return _sinusoid_models(robot, A, w, H_bar, G_bar, where)


def _check_request(robot, mode, amplitudes, frequencies, max_joints):
    """(A, w) of a sinusoid request (None, None for regulation), every argument checked."""
    n = robot.n
    if robot.batch_shape:
        raise LinearizeError("joint_models needs a single robot, not a batch of variants")
    if max_joints is not None and n > max_joints:
        raise LinearizeError(f"{robot.name}: {n} joints, more than the {max_joints} the joint "
                             f"models are bounded for (the search grows as n^3: ~30 s at 50 "
                             "joints); lock joints to hold them fixed")
    if mode not in ("regulation", "sinusoid"):
        raise LinearizeError(f"mode must be 'regulation' or 'sinusoid', got {mode!r}")
    if mode == "sinusoid" and max_joints is not None and n > MAX_SINUSOID_JOINTS:
        raise LinearizeError(f"{robot.name}: the sinusoid joint models bound every H_ij and "
                             f"h_ijk, {n ** 2 + n ** 3} bounds for {n} joints: at most "
                             f"{MAX_SINUSOID_JOINTS} joints (minutes beyond); use regulation "
                             "models")
    if mode != "sinusoid":
        return None, None
    if amplitudes is None or frequencies is None:
        raise LinearizeError("mode='sinusoid' needs the other joints' amplitudes and "
                             "frequencies")
    A = np.asarray(amplitudes, float)
    w = np.asarray(frequencies, float)
    if A.shape != (n,) or w.shape != (n,):
        raise LinearizeError(f"amplitudes and frequencies need shape ({n},), got "
                             f"{A.shape}, {w.shape}")
    if np.any(~np.isfinite(A)) or np.any(~np.isfinite(w)) or np.any(w < 0):
        raise LinearizeError("amplitudes must be finite and frequencies finite and >= 0")
    return np.abs(A), w


def _sinusoid_models(robot, A, w, H_bar, G_bar, where) -> list:
    """The sinusoid models (2.9)–(2.12): the other joints following A_j sin(w_j t) add
    M2 s and M1 + M3 to H̄ii s² + Ḡi, with every H̄ij and h̄ijk bounded by :func:`maximize`."""
    n = robot.n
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
                                 den=np.array([H_bar[i], M2, M4]), mode="sinusoid",
                                 H_bar=H_bar[i], G_bar=G_bar[i],
                                 M={"M1": M1, "M2": M2, "M3": M3, "M4": M4}, at=where[i]))
    return models
