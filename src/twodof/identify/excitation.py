"""Exciting trajectories: the Fourier series of Swevers et al. [SGDV97] optimized for
the base-parameter regressor, and the scenario that runs one.

Per joint, r(t) = offset + Σ_l a_l/(l ω_f) sin(l ω_f t) − b_l/(l ω_f) cos(l ω_f t)
(:class:`twodof.sim.references.Fourier`), N harmonics of the base frequency ω_f. The
coefficients minimize the condition number of the base regressor stacked along one
period [SGDV97, (13)], with the smallest singular value as Gautier and Khalil's second
term [GK92] so that the motion's size counts too (with the condition number alone the
SCARA's joints 1, 2 moved ±0.12 and ±0.06 rad, with the second term ±0.21 and ±0.10 rad
of their ±1.57: the d3 joint, whose mass only its acceleration tells from its torque
offset, sets both criteria),

    min_{a, b}  log10 cond(W D) + log10(√rows / σ_min(W D))   W: Y's base columns on a
                                                               grid of the period

subject to, on that grid, every joint within its position box, its speed and its
acceleration limits, and starting (and so, periodically, ending) at rest: r'(0) = Σ a_l
= 0, r''(0) = ω_f Σ l b_l = 0. The offsets are the boxes' centres. D scales each base
column by its RMS over random states of the whole joint space, so the criterion does
not depend on the parameters' units and asks for a balance that a column's own
magnitude would hide. The Coulomb columns use tanh(q'/0.01) here (a smooth objective
for the optimizer; identification uses sign).

The constraints are linear in (a, b); the objective is smooth but not convex: scipy's
SLSQP (sequential quadratic programming, the method of [SGDV97]'s fmincon) from a
seeded random start, with the constraints' exact Jacobians and forward-difference
gradients of the objective (all perturbed trajectories in one vectorized regressor
call). The grid has 12 points per period of the highest harmonic;
the result is checked on a grid 20 times finer and shrunk to 0.999 of the bounds there
(between its points a peak is at most 9e-5 higher).

[GK92] M. Gautier, W. Khalil, Exciting trajectories for the identification of base
inertial parameters of robots, Int. J. Robot. Res. 11(4), 362-375, 1992.
"""

from __future__ import annotations

import json
import math
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.optimize

from .._tables import per_joint
from ..sim.references import Fourier
from .base import base_parameters, random_states
from .regressor import IdentifyError, regressor

__all__ = ["Limits", "Excitation", "limits_for", "design_excitation", "scenario_text",
           "robot_lines", "torque_check", "DEFAULT_QD", "DEFAULT_QDD", "WEIGHT"]

#: weight of the smallest singular value in the criterion (module docstring)
WEIGHT = 1.0
#: the trajectory stays this fraction inside its bounds (between grid points, see below)
MARGIN = 1e-3

#: default speed and acceleration bounds: (revolute rad/s, rad/s²), (prismatic m/s, m/s²)
DEFAULT_QD = {"R": 1.0, "P": 0.1}
DEFAULT_QDD = {"R": 5.0, "P": 0.5}


@dataclass(frozen=True)
class Limits:
    """Per joint: the position box [lo, hi] (rad or m), speed and acceleration bounds.

    Parameters
    ----------
    lo, hi : ndarray, shape (n,)
        Position box, rad or m.
    qd : ndarray, shape (n,)
        Speed bounds, rad/s or m/s.
    qdd : ndarray, shape (n,)
        Acceleration bounds, rad/s² or m/s².
    source : str
        Where the bounds come from.
    """

    lo: np.ndarray
    hi: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    source: str = ""

    @property
    def center(self) -> np.ndarray:
        """The middle of the position box, rad or m."""
        return 0.5 * (self.lo + self.hi)


def _per_joint(v, n, what, robot):
    def wrong(msg):
        return IdentifyError(f"{what}: one value > 0 or {n} (one per joint of {robot.name}), "
                             f"got {np.asarray(v).tolist()!r}")
    a = per_joint(v, n, what, wrong)
    if not np.all(np.isfinite(a)) or np.any(a <= 0):
        raise IdentifyError(f"{what}: one value > 0 or {n} (one per joint of {robot.name}), "
                            f"got {np.asarray(v).tolist()!r}")
    return a


def _urdf_velocity(robot):
    """The URDF's velocity limits of a chain robot's joints (None where not known)."""
    src = getattr(robot, "source", "")
    if robot.kind.name != "chain" or not src or not Path(src).is_file():
        return None
    try:
        import pinocchio as pin
        m = pin.buildModelFromUrdf(src)
    except Exception:        # noqa: BLE001 - a URDF Pinocchio took once; limits only
        return None
    out = []
    for name in robot.joint_names:
        jid = m.getJointId(name)
        if jid >= m.njoints:
            return None
        v = float(m.velocityLimit[m.joints[jid].idx_v])
        out.append(v if v > 0 and math.isfinite(v) else math.nan)
    return np.array(out)


def limits_for(robot, safety=None, qd_max=None, qdd_max=None, span: float = 0.5) -> Limits:
    """The excitation's bounds: positions within the middle `span` of each joint's range
    (the robot's limits, or a scenario's [safety] q_min/q_max), speed within qd_max
    (default the [safety] qd_max, else half the URDF's velocity limit, at most
    DEFAULT_QD), acceleration within qdd_max (default DEFAULT_QDD).

    Parameters
    ----------
    robot : RigidRobot
        The robot.
    safety : dict, optional
        A scenario's ``[safety]`` table.
    qd_max, qdd_max : array_like, optional
        Speed and acceleration bounds per joint.
    span : float
        The fraction of each joint's range used.

    Returns
    -------
    Limits
    """
    n = robot.n
    if not (0 < span <= 1):
        raise IdentifyError(f"--range must be in (0, 1] (a fraction of each joint's range), "
                            f"got {span!r}")
    lim = np.array(robot.joint_limits, float)
    src = ["the robot's joint limits"]
    safety = dict(safety or {})
    for k, col in (("q_min", 0), ("q_max", 1)):
        if k in safety:
            v = np.asarray(safety[k], float)
            lim[:, col] = np.where(np.isfinite(v), v, lim[:, col])
            src = ["the scenario's [safety]"]
    if np.any(lim[:, 1] <= lim[:, 0]) or not np.all(np.isfinite(lim)):
        raise IdentifyError(f"{robot.name}: the joint limits are not finite ranges: "
                            f"{lim.tolist()}")
    c, h = lim.mean(axis=1), 0.5 * span * (lim[:, 1] - lim[:, 0])
    types = robot.joint_types
    if qd_max is not None:
        qd = _per_joint(qd_max, n, "--qd-max", robot)
    elif "qd_max" in safety and np.all(np.isfinite(safety["qd_max"])):
        qd = 0.8 * np.asarray(safety["qd_max"], float)
    else:
        qd = np.array([DEFAULT_QD[t] for t in types])
        urdf = _urdf_velocity(robot)
        if urdf is not None:
            qd = np.where(np.isfinite(urdf), np.minimum(qd, 0.5 * urdf), qd)
    qdd = _per_joint(qdd_max, n, "--qdd-max", robot) if qdd_max is not None else \
        np.array([DEFAULT_QDD[t] for t in types])
    return Limits(lo=c - h, hi=c + h, qd=qd, qdd=qdd,
                  source=f"{src[0]} (middle {100 * span:g} %)")


@dataclass(frozen=True, eq=False)
class Excitation:
    """An optimized excitation and how it came out.

    Parameters
    ----------
    reference : Fourier
        The trajectory (a reference kind of scenarios).
    cond : float
        The condition number reached.
    cond_start : float
        The condition number of the starting point.
    seconds : float
        The optimization's time, s.
    iterations : int
        SLSQP iterations.
    peak : dict
        The largest |q'|, |q''| reached per joint.
    limits : Limits
        The bounds it keeps.
    """

    reference: Fourier
    cond: float              #: of the scaled base regressor over one period
    cond_start: float        #: of the random start
    seconds: float
    iterations: int
    peak: dict               #: "q", "qd", "qdd": per joint max |.| (q: of r − offset)
    limits: Limits


def _basis(omega, N, t):
    """(A, B) per derivative order 0..2, each (len(t), N): r = off + A a + B b, etc."""
    lw = omega * np.arange(1, N + 1)
    ph = np.outer(t, lw)
    s, c = np.sin(ph), np.cos(ph)
    return ((s / lw, -c / lw), (c, s), (-s * lw, c * lw))


def design_excitation(robot, harmonics: int = 5, period: float = 10.0, limits=None,
                      seed: int = 0, maxiter: int = 200, progress=None) -> Excitation:
    """The coefficients of an N-harmonic excitation of base period `period` (s) for
    `robot` within `limits` (:func:`limits_for` by default).

    Parameters
    ----------
    robot : RigidRobot
        The description.
    harmonics : int
        N, harmonics of the Fourier series.
    period : float
        The base period, s.
    limits : Limits, optional
        The bounds (default :func:`limits_for`).
    seed : int
        The starting point's seed.
    maxiter : int
        SLSQP iterations at most.
    progress : callable, optional
        Told the optimization's progress.

    Returns
    -------
    Excitation

    Raises
    ------
    IdentifyError
        Bounds that leave no room to move, or an optimization that finds no trajectory
        within them.

    References
    ----------
    Swevers, Ganseman, Tükel, De Schutter and Van Brussel (1997), the Fourier trajectory;
    Gautier and Khalil (1992), the condition-number criterion.
    """
    t_start = time.perf_counter()
    if not (isinstance(harmonics, int) and 1 <= harmonics <= 20):
        raise IdentifyError(f"--harmonics must be a whole number in 1..20, got {harmonics!r}")
    if not (math.isfinite(period) and period > 0):
        raise IdentifyError(f"--period must be > 0 (s), got {period!r}")
    lim = limits or limits_for(robot)
    N = harmonics
    omega = 2 * math.pi / period
    crit = _criterion(robot, lim, N, omega, period)
    cons, M, ub, E = _constraints(crit, lim)
    x0 = _start(M, ub, E, seed)
    cond0 = crit.cond_of(x0)
    it = [0]

    def step(xk):
        it[0] += 1
        if progress:
            progress(min(it[0] / maxiter, 0.99))
    sol = scipy.optimize.minimize(crit.fun_grad, x0, jac=True, method="SLSQP",
                                  constraints=cons, callback=step,
                                  options={"maxiter": maxiter, "ftol": 1e-4})
    x, (q, qd, qdd) = _inside_bounds(crit, sol.x, lim, omega, period)
    a, b = crit.unpack(x)
    center = crit.center
    ref = Fourier(omega=omega, offset=center, a=a, b=b)
    if progress:
        progress(1.0)
    return Excitation(reference=ref, cond=crit.cond_of(x), cond_start=cond0,
                      seconds=time.perf_counter() - t_start, iterations=int(sol.nit),
                      peak={"q": np.max(np.abs(q - center), axis=0),
                            "qd": np.max(np.abs(qd), axis=0), "qdd": np.max(np.abs(qdd), axis=0)},
                      limits=lim)


@dataclass(frozen=True, eq=False)
class _Criterion:
    """The criterion of the module docstring for an N-harmonic excitation of n joints, on a
    grid of `rows` points of one period: x = (a, b), the coefficients joint by joint;
    `bas` the grid's basis (:func:`_basis`), D the base columns' scaling, `fric_c` the
    base columns of Coulomb friction (smoothed by tanh(q'/0.01))."""

    n: int
    N: int
    rows: int
    bas: tuple
    center: np.ndarray
    reg: object
    B: object
    D: np.ndarray
    ni: int
    fric_c: list

    def unpack(self, x):
        """(a, b), each (n, N), of the coefficient vector x."""
        n, N = self.n, self.N
        a = x[:n * N].reshape(n, N)
        b = x[n * N:].reshape(n, N)
        return a, b

    def states(self, x, basis):
        """q, q', q'' (rad or m, /s, /s²) of the trajectory x on the grid of `basis`."""
        a, b = self.unpack(x)
        out = [self.center + basis[0][0] @ a.T + basis[0][1] @ b.T]
        out += [basis[k][0] @ a.T + basis[k][1] @ b.T for k in (1, 2)]
        return out

    def conds(self, X):
        """log10 cond of the scaled base regressor for each row of X (one vectorized
        regressor call for all of them)."""
        n, N, rows, bas, B, ni = self.n, self.N, self.rows, self.bas, self.B, self.ni
        m = X.shape[0]
        a = X[:, :n * N].reshape(m, n, N)
        b = X[:, n * N:].reshape(m, n, N)
        qs = [np.einsum("gl,mjl->mgj", bas[k][0], a) + np.einsum("gl,mjl->mgj", bas[k][1], b)
              for k in range(3)]
        qs[0] = qs[0] + self.center
        Y = self.reg.matrix(*(v.reshape(m * rows, n) for v in qs))
        W = B.columns(Y)
        if self.fric_c:
            smooth = np.tanh(qs[1].reshape(m * rows, n) / 0.01)
            for k in self.fric_c:
                j = (B.base[k] - ni) // 3
                W[:, j, k] = smooth[:, j]
        sv = np.linalg.svd(W.reshape(m, rows * n, B.b) * self.D, compute_uv=False)
        smin = np.maximum(sv[:, -1], 1e-300 * sv[:, 0])
        return np.log10(sv[:, 0] / smin) + WEIGHT * np.log10(np.sqrt(rows * n) / smin)

    def cond_of(self, x):
        """The condition number of the scaled base regressor of the trajectory x."""
        B, ni = self.B, self.ni
        q, qd, qdd = self.states(x, self.bas)
        W = B.columns(self.reg.matrix(q, qd, qdd))
        for k in self.fric_c:
            j = (B.base[k] - ni) // 3
            W[:, j, k] = np.tanh(qd[:, j] / 0.01)
        sv = np.linalg.svd(W.reshape(self.rows * self.n, B.b) * self.D, compute_uv=False)
        return float(sv[0] / sv[-1])

    def fun_grad(self, x):
        """The objective and its forward-difference gradient, in one batch."""
        h = 1e-7 * max(1.0, float(np.abs(x).max()))
        f = self.conds(np.vstack([x, x + h * np.eye(x.size)]))
        return float(f[0]), (f[1:] - f[0]) / h


def _criterion(robot, lim: Limits, N: int, omega: float, period: float) -> _Criterion:
    """The criterion for `robot` on a grid of 12 points per period of the highest
    harmonic: the base regressor, and D scaling each base column by its RMS over 300
    random states of the whole joint space (module docstring)."""
    n = robot.n
    reg = regressor(robot)
    B = base_parameters(reg)
    rows = 12 * N
    t = np.arange(rows) * period / rows
    bas = _basis(omega, N, t)
    rq, rd, rdd = random_states(reg, {}, 300, seed=1)
    Wr = B.columns(reg.matrix(rq, rd, rdd)).reshape(-1, B.b)
    D = 1.0 / np.maximum(np.sqrt(np.mean(Wr ** 2, axis=0)), 1e-300)
    ni = reg.n_inertial
    fric_c = [k for k, col in enumerate(B.base) if col >= ni and (col - ni) % 3 == 1]
    return _Criterion(n=n, N=N, rows=rows, bas=bas, center=lim.center, reg=reg, B=B, D=D,
                      ni=ni, fric_c=fric_c)


def _constraints(crit: _Criterion, lim: Limits) -> tuple:
    """SLSQP's constraints, linear in x: |M x| <= ub, one row for every grid point, joint
    and order (the position box about its centre, the speed and acceleration bounds), and
    E x = 0, the start at rest r'(0) = Σ a_l = 0, r''(0) = ω_f Σ l b_l = 0; with their
    exact Jacobians. Returns (constraints, M, ub, E)."""
    n, N, rows, bas = crit.n, crit.N, crit.rows, crit.bas
    blocks, bounds = [], []
    half = 0.5 * (lim.hi - lim.lo)
    for order, bound in ((0, half), (1, lim.qd), (2, lim.qdd)):
        A_, B_ = bas[order]
        for j in range(n):
            M = np.zeros((rows, 2 * n * N))
            M[:, j * N:(j + 1) * N] = A_
            M[:, n * N + j * N:n * N + (j + 1) * N] = B_
            blocks.append(M)
            bounds.append(np.full(rows, bound[j]))
    M = np.vstack(blocks)
    ub = np.concatenate(bounds)
    E = np.zeros((2 * n, 2 * n * N))
    for j in range(n):
        E[j, j * N:(j + 1) * N] = 1.0                                     # r'(0) = 0
        E[n + j, n * N + j * N:n * N + (j + 1) * N] = np.arange(1, N + 1)  # r''(0) = 0
    cons = [{"type": "ineq", "fun": lambda x: ub - M @ x, "jac": lambda x: -M},
            {"type": "ineq", "fun": lambda x: ub + M @ x, "jac": lambda x: M},
            {"type": "eq", "fun": lambda x: E @ x, "jac": lambda x: E}]
    return cons, M, ub, E


def _start(M, ub, E, seed: int):
    """The seeded random start: projected onto r'(0) = r''(0) = 0, then scaled inside the
    bounds |M x| <= ub with room to move."""
    rng = np.random.default_rng(seed)
    x0 = rng.standard_normal(M.shape[1])
    x0 = x0 - E.T @ np.linalg.lstsq(E @ E.T, E @ x0, rcond=None)[0]
    x0 *= 0.5 / max(np.max(np.abs(M @ x0) / ub), 1e-300)
    return x0


def _inside_bounds(crit: _Criterion, x, lim: Limits, omega: float, period: float) -> tuple:
    """The bounds between the grid points: x checked on a 20 times finer grid and shrunk
    to 1 − MARGIN of the bounds if it exceeds that there; returns (x, its q, q', q'' on
    the finer grid)."""
    N, rows, center = crit.N, crit.rows, crit.center
    half = 0.5 * (lim.hi - lim.lo)
    fine = np.arange(20 * rows) * period / (20 * rows)
    q, qd, qdd = crit.states(x, _basis(omega, N, fine))
    over = max(np.max(np.abs(q - center) / half), np.max(np.abs(qd) / lim.qd),
               np.max(np.abs(qdd) / lim.qdd))
    # on that grid (240 points per period of the highest harmonic) a peak between two
    # points is at most (2π/240)²/8 = 9e-5 above them: a margin of 1e-3 keeps the bounds
    if over > 1.0 - MARGIN:
        x = x * (1.0 - MARGIN) / over
        q, qd, qdd = crit.states(x, _basis(omega, N, fine))
    return x, (q, qd, qdd)


def _toml_list(v, fmt="{:.17g}"):
    return "[" + ", ".join(fmt.format(float(x)) for x in np.ravel(v)) + "]"


#: the first line of every scenario twodof excite writes (a file twodof may replace)
SIGNATURE = "# twodof excitation scenario."


def scenario_text(robot_line: str, robot, exc: Excitation, periods: int, rate: float,
                  design, origin: str) -> str:
    """The scenario that runs an excitation: the reference, a 2DOF and its PD baseline
    (twodof design-robot's), digital at `rate`, [safety] at the position box widened by
    a tenth of its width and 1.5 times the speed bound, holding on a fault.

    Parameters
    ----------
    robot_line : str
        The scenario's ``[robot]`` line naming the robot.
    robot : RigidRobot
        The robot.
    exc : Excitation
        The excitation.
    periods : int
        Periods to run.
    rate : float
        The loop rate, Hz.
    design : RobotDesign
        The 2DOF and PD per joint.
    origin : str
        What the file's first line says it came from.

    Returns
    -------
    str
    """
    ref = exc.reference
    lim = exc.limits
    T = 1.0 / rate
    duration = periods * ref.period
    steps = round(duration / T)
    duration = steps * T
    q0 = ref.evaluate([0.0])[0][0]
    width = lim.hi - lim.lo
    rho = [j.ctrl.data.rho for j in design.joints]
    sigma = [j.ctrl.data.sigma for j in design.joints]
    kp = [j.pd.Kp for j in design.joints]
    kd = [j.pd.Kd for j in design.joints]
    lines = [
        f"{SIGNATURE} Written by `{origin}`.",
        "# A periodic Fourier-series reference (Swevers et al. 1997) whose coefficients",
        "# minimize the condition number of the base-parameter regressor along a period, within",
        f"# the bounds below ({lim.source}). Run it with `twodof run` (simulated robot, or",
        "# your hardware) and identify the log with `twodof identify`.",
        f"# cond of the scaled base regressor over a period: {exc.cond:.4g} (start {exc.cond_start:.4g})",
        f'name = "excite-{robot.name}"',
        f'title = "Excitation of {robot.name}: {ref.a.shape[1]} harmonics of {ref.period:g} s, '
        f'{periods} periods"',
        "",
        "[robot]",
        robot_line,
        "",
        "[design]",
        'params = "nominal"',
        'mode = "regulation"',
        "",
        "[simulation]",
        f"duration = {duration!r}",
        f"dt = {T!r}",
        f"sample_time = {T!r}",
        f"initial_q = {_toml_list(q0)}",
        "",
        "[reference]",
        'kind = "fourier"',
        f"omega = {ref.omega!r}              # rad/s: period {ref.period:g} s",
        f"offset = {_toml_list(ref.offset)}",
        "a = [" + ", ".join(_toml_list(r) for r in ref.a) + "]   # rad/s (m/s), cos terms of r'",
        "b = [" + ", ".join(_toml_list(r) for r in ref.b) + "]   # rad/s (m/s), sin terms of r'",
        "",
        "# peak |r - offset| " + _toml_list(exc.peak["q"], "{:.4g}") + ", |r'| "
        + _toml_list(exc.peak["qd"], "{:.4g}") + ", |r''| " + _toml_list(exc.peak["qdd"], "{:.4g}"),
        "# bounds: " + _toml_list(lim.lo, "{:.4g}") + " .. " + _toml_list(lim.hi, "{:.4g}")
        + ", |r'| <= " + _toml_list(lim.qd, "{:.4g}") + ", |r''| <= "
        + _toml_list(lim.qdd, "{:.4g}"),
        "",
        "[controllers.2dof]",
        f"rho = {_toml_list(rho, '{:.6g}')}",
        f"sigma = {_toml_list(sigma, '{:.6g}')}",
        "",
        "[controllers.pd]        # critically damped at the 2DOF's slowest pole (design-robot)",
        f"Kp = {_toml_list(kp, '{:.6g}')}",
        f"Kd = {_toml_list(kd, '{:.6g}')}",
        "",
        "[safety]",
        f"q_min = {_toml_list(lim.lo - 0.1 * width)}",
        f"q_max = {_toml_list(lim.hi + 0.1 * width)}",
        f"qd_max = {_toml_list(1.5 * lim.qd)}",
        'action = "hold"',
        "",
    ]
    return "\n".join(lines)


def robot_lines(text: str, robot, lock=()) -> str:
    """The [robot] lines of a written scenario for the robot named as `text` was (a robot
    file, a URDF, or a shipped robot's name).

    Parameters
    ----------
    text : str
        The robot as the command line named it: a robot file (``.toml``), a URDF file
        (``.urdf`` or a path) or a shipped robot's name.
    robot : Robot
        The robot loaded from it: its name is the line of a shipped robot.
    lock : sequence of str
        The URDF joints held fixed (written as ``lock`` for a URDF only).

    Returns
    -------
    str
        ``model = "<robot file, absolute>"`` and ``params = "nominal"`` for a robot
        file; ``urdf = "<URDF file, absolute>"`` (and ``lock = [...]``) for a URDF;
        ``model = "<name>"`` and ``params = "nominal"`` for a shipped robot.
    """
    if text.lower().endswith(".toml"):
        return f'model = {json.dumps(str(Path(text).resolve()))}\nparams = "nominal"'
    if text.endswith(".urdf") or "/" in text or os.sep in text:
        line = f"urdf = {json.dumps(str(Path(text).resolve()))}"
        return line + (f"\nlock = {json.dumps(list(lock))}" if lock else "")
    return f'model = {json.dumps(robot.name)}\nparams = "nominal"'


def torque_check(robot, exc, limit) -> np.ndarray:
    """The peak |τ| per joint of the description's inverse dynamics along the excitation,
    each within `limit` (N m or N), else an IdentifyError naming the joint.

    The torques are the inverse dynamics of `robot` (its own parameters) along one
    period of the excitation's reference, on 2001 points.

    Parameters
    ----------
    robot : RigidRobot
        The description.
    exc : Excitation
        The excitation (:func:`design_excitation`).
    limit : array_like, shape (n,)
        Each joint's torque limit, N m (N for a prismatic joint).

    Returns
    -------
    ndarray, shape (n,)
        The peak |τ| per joint, N m (N).

    Raises
    ------
    IdentifyError
        A joint's peak is above its limit (the message names the joint and the options
        that lower it).
    """
    t = np.linspace(0.0, exc.reference.period, 2001)
    tau = np.abs(robot.inverse_dynamics(*exc.reference.evaluate(t)))
    peak = tau.max(axis=0)
    for j, (p, lim) in enumerate(zip(peak, limit)):
        if p > lim:
            raise IdentifyError(f"the excitation needs {p:.4g} N m on joint "
                                f"{robot.joint_names[j]}, above its limit {lim:.4g}: lower "
                                "--qdd-max (or --qd-max, --range)")
    return peak
