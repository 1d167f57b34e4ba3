"""The simulation engine: a robot (rigid or flexible, one or a batch of
parameter variants) in closed loop with its controllers, with events,
saturation, locked joints and feed-forward torques.

A run is described by one :class:`RunPlan` (robot, controllers, reference,
events, limits, recording) and executed by :func:`run`. The plant is
integrated with fixed-step RK4 (step `dt`); controllers are analog (their
states integrated with the plant) or digital (sampled with zero-order hold
every T, a multiple of dt). Events split the run into segments of constant
parameters and disturbance; each segment is one call of the compiled core
(:mod:`twodof.sim.core`, compiled for the robot's kind by
:mod:`twodof.sim.specialize`). Robots reach the core through their engine
protocol (``kind``, ``FLEXIBLE``, ``engine_rows``, ``nconst``), controllers
as linear banks (:mod:`twodof.sim.bank`): the engine knows neither robot nor
controller classes.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..errors import TwoDOFError
from . import layout
from .bank import control_for, rest_basis, rest_states
from .events import Event
from .friction import FrictionError, no_friction
from .sensors import SensorError, exact
from .references import Reference
from .results import SimResult, finish_metrics
from ..specialize import announce
from .specialize import engine_for

__all__ = ["Event", "SimulationError", "SimulationDiverged", "RunPlan", "run",
           "simulate_system"]

#: below this many batch members a run is serial: threads cost more than they save
PARALLEL_MIN = 64


class SimulationError(TwoDOFError, ValueError):
    """Inconsistent simulation set-up."""


class SimulationDiverged(TwoDOFError, RuntimeError):
    """The closed loop left every reasonable bound."""


def _positive_time(name, v):
    if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
        raise SimulationError(f"{name} must be a finite number > 0 (s), got {v!r}")
    return float(v)


@dataclass(frozen=True, eq=False)
class RunPlan:
    """Everything one simulation needs.

    The fields are checked on construction; what needs the robot's engine (the
    controllers, limits, initial state, friction, sensors) is checked by :func:`run`.

    Attributes
    ----------
    robot : RigidRobot or FlexibleRobot
        The simulated plant (its parameters may be arrays: a batch of variants of
        shape ``robot.batch_shape``).
    controllers : sequence of n controllers, a cascade, or None
        Per joint: an analog PolynomialController, a digital controller, a
        JointSS, or None (no controller: zero torque besides u_ff); analog and
        digital may not mix. A flexible robot also takes a CascadeController
        (5.8)–(5.15). None instead of a sequence: open loop.
    reference : Reference
        r(t), r'(t), r''(t) for every joint (rad or m).
    duration, dt : float
        Simulated time and RK4 step, s; duration a multiple of dt, at most 1e9 steps.
    events : sequence of Event
        Loads, disturbances and parameter changes (:mod:`twodof.sim.events`), each at
        a time within 0..duration s; they split the run into segments.
    torque_limit : float or sequence, optional
        |u| ≤ limit per joint (N m or N); None or inf: none.
    q0, qd0 : sequence, optional
        Initial link state (default: r(0) and 0).
    qM0, qMd0 : sequence, optional
        Initial rotor positions and speeds of a flexible robot (default: the
        static equilibrium K (qM − q) = G(q), and the link speeds).
    locked : sequence of int
        Joints held fixed (q' = q'' = 0), e.g. SCARA joints 3, 4 on the bench.
    record_every : int
        Keep every k-th step of the trajectories (>= 1; the number of steps must be a
        multiple of it unless `metrics_only`).
    metrics_only : bool
        Keep no trajectories: the metrics, computed while the run goes, are all
        a batch of 10^5 variants needs memory for.
    on_diverge : {"raise", "mark"}
        Raise SimulationDiverged, or mark the variant in ``result.status``.
    feedforward : callable, optional
        u_ff(t) -> array (len(t), n) added to the controllers' torque (N m).
    band, window : float
        Settling band (rad or m) and steady-state window (s) of the metrics.
    scenario, controller_name : str
        Labels carried into the result.
    progress : callable, optional
        Called with the fraction done (the run is then cut in chunks of 1 s of
        simulated time).
    start : {"rest", "zero"}
        "rest": per-joint controllers start in the state that holds the robot at q0 (as
        if they had held it there before t = 0: reference at q0, output the torque the
        real robot needs there); "zero": controller states at zero, so a robot under
        gravity starts with a transient. A cascade always starts from zero states.
    friction : Friction, optional
        Joint friction of the simulated plant (:mod:`twodof.sim.friction`), per joint or
        per variant and joint; on the rotors of a flexible robot.
    sensors : Sensors, optional
        Encoder resolution, noise, delay and torque rate limit of the sampled loop
        (:mod:`twodof.sim.sensors`); digital controllers only.

    Raises
    ------
    SimulationError
        `duration` or `dt` not a finite number > 0, a duration that is not a multiple
        of dt or of more than 1e9 steps, a bad `record_every`, an unknown `start` or
        `on_diverge`, a reference for another number of joints, an event that is not
        an Event or lies outside the run, or `band` or `window` not a finite number > 0.
    """

    robot: object
    controllers: object
    reference: Reference
    duration: float
    dt: float = 1e-3
    events: Sequence[Event] = ()
    torque_limit: object = None
    q0: object = None
    qd0: object = None
    qM0: object = None
    qMd0: object = None
    locked: Sequence[int] = ()
    record_every: int = 1
    metrics_only: bool = False
    on_diverge: str = "raise"
    feedforward: Callable | None = None
    band: float = 1e-4
    window: float = 0.1
    scenario: str = ""
    controller_name: str = ""
    progress: Callable[[float], None] | None = field(default=None, repr=False)
    start: str = "rest"
    friction: object = None
    sensors: object = None

    def __post_init__(self):
        duration = _positive_time("duration", self.duration)
        dt = _positive_time("dt", self.dt)
        object.__setattr__(self, "duration", duration)
        object.__setattr__(self, "dt", dt)
        re = self.record_every
        if isinstance(re, bool) or not isinstance(re, (int, np.integer)) or re < 1:
            raise SimulationError(f"record_every must be an integer >= 1, got {re!r}")
        if self.start not in ("rest", "zero"):
            raise SimulationError(f"start must be 'rest' or 'zero', got {self.start!r}")
        if self.on_diverge not in ("raise", "mark"):
            raise SimulationError(f"on_diverge must be 'raise' or 'mark', got "
                                  f"{self.on_diverge!r}")
        if self.nsteps > 10**9:
            raise SimulationError(f"duration/dt = {duration / dt:.3g} steps is more than this "
                                  "engine runs in one call (1e9)")
        if abs(self.nsteps * dt - duration) > 1e-9 * duration:
            raise SimulationError(f"duration {duration} s is not a multiple of dt = {dt} s")
        if not self.metrics_only and self.nsteps % re:
            raise SimulationError("the number of steps must be a multiple of record_every")
        n = self.robot.n
        if getattr(self.reference, "n", None) != n:
            raise SimulationError(f"the reference has {getattr(self.reference, 'n', '?')} "
                                  f"joints, the robot {n}")
        for ev in self.events:
            if not isinstance(ev, Event):
                raise SimulationError(f"events must be Event objects, got {ev!r}")
            if not (0 <= ev.t <= duration):
                raise SimulationError(f"event {ev.label} is outside the run 0..{duration} s")
        for name in ("band", "window"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not v > 0 or \
                    not math.isfinite(v):
                raise SimulationError(f"{name} must be a finite number > 0, got {v!r}")

    @property
    def nsteps(self) -> int:
        """The number of RK4 steps, duration/dt."""
        return int(round(self.duration / self.dt))

    @property
    def n(self) -> int:
        """The robot's number of joints."""
        return self.robot.n


def _vector(v, n, name, default):
    if v is None:
        return np.array(default, float)
    a = np.asarray(v, float)
    try:
        a = np.broadcast_to(a, a.shape[:-1] + (n,)) if a.ndim else np.full(n, float(a))
    except ValueError:
        raise SimulationError(f"{name} needs {n} values (one per joint), got {np.shape(v)}") \
            from None
    if not np.all(np.isfinite(a)):
        raise SimulationError(f"{name} must be finite, got {v!r}")
    return a


def _limits(torque_limit, n):
    if torque_limit is None:
        return np.full(n, np.inf)
    umax = np.asarray(torque_limit, float)
    try:
        umax = np.broadcast_to(umax, (n,)).copy()
    except ValueError:
        raise SimulationError(f"torque_limit needs 1 or {n} values, got {umax.size}") from None
    if np.any(~(umax > 0)):
        raise SimulationError(f"torque limits must be > 0, got {umax.tolist()}")
    return umax


def _initial_state(plan, nb, r0, flexible):
    """The flat states (q, q', [q_M, q_M']) of every member, controllers at zero."""
    n = plan.n
    q = np.broadcast_to(_vector(plan.q0, n, "q0", r0), (nb, n))
    qd = np.broadcast_to(_vector(plan.qd0, n, "qd0", np.zeros(n)), (nb, n))
    blocks = [q, qd]
    if flexible:
        qM = plan.robot.equilibrium_rotor(q) if plan.qM0 is None else \
            _vector(plan.qM0, n, "qM0", None)
        qMd = qd if plan.qMd0 is None else _vector(plan.qMd0, n, "qMd0", None)
        blocks += [np.broadcast_to(qM, (nb, n)), np.broadcast_to(qMd, (nb, n))]
    elif plan.qM0 is not None or plan.qMd0 is not None:
        raise SimulationError("qM0 and qMd0 are rotor states of a flexible robot")
    return np.concatenate(blocks, axis=1)


def _phases(reference, events, duration):
    phases = {}
    t_end = reference.end_time()
    if 0 < t_end < duration:
        phases["move"] = float(t_end)
    for ev in events:
        phases[ev.label] = float(ev.t)
    return phases


def _first_sample(x, dt, N):
    """The first k in 0..N+1 with k dt >= x (t_k = k dt as the core computes it)."""
    if not math.isfinite(x):
        return 0 if x < 0 else N + 1
    k = min(max(int(math.ceil(x / dt)), 0), N + 1)
    while k > 0 and (k - 1) * dt >= x:
        k -= 1
    while k <= N and k * dt < x:
        k += 1
    return k


def _sample_range(N, dt, lo, hi):
    """[k_lo, k_hi): the samples t_k = k dt, k = 0..N, with lo <= t_k < hi (empty: (0, 0))."""
    a, b = _first_sample(lo, dt, N), _first_sample(hi, dt, N)
    return (a, b) if b > a else (0, 0)


#: a run longer than this (steps) samples its reference chunk by chunk, not all at once
REF_CHUNK = 1 << 18


def _memory_budget() -> float:
    """Bytes a run's recording may take: half the machine's memory."""
    try:
        return 0.5 * os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 8e9


_CACHE: dict = {}


def _memo(kind, key, objs, make):
    """make(), remembered per `kind` while the objects `objs` are the same ones (by
    identity: references, controllers and robots are immutable): a run should not
    re-sample a reference or rebuild a controller bank it was given before."""
    slot = _CACHE.setdefault(kind, {})
    hit = slot.get(key)
    if hit is not None and len(hit[0]) == len(objs) and all(a is b for a, b in zip(hit[0], objs)):
        return hit[1]
    value = make()
    if len(slot) >= 4:
        slot.pop(next(iter(slot)))
    slot[key] = (tuple(objs), value)
    return value


def _metric_arrays(nb, n, phases, plan, umax):
    """The core's metric accumulators, with the sample ranges of the windows (before each
    event, the final one) and of the phases (from each start to the next later one)."""
    N, dt = plan.nsteps, plan.dt
    end, w = plan.duration, plan.window
    labels = [k for k in phases if k != "move"]
    windows = [(phases[k] - w, phases[k]) for k in labels] + [(end - w, math.inf)]
    starts = list(phases.values())
    spans = [(t0, min([t1 for t1 in starts if t1 > t0], default=math.inf)) for t0 in starts]
    WB = np.array([_sample_range(N, dt, lo, hi) for lo, hi in windows],
                  np.int64).T.reshape(2, -1)
    PB = np.array([_sample_range(N, dt, lo, hi) for lo, hi in spans],
                  np.int64).T.reshape(2, -1)
    return layout.Met(float(plan.band), np.ascontiguousarray(WB), np.ascontiguousarray(PB),
                      np.zeros((nb, n, 6)), np.full((nb, n, WB.shape[1]), -np.inf),
                      np.full((nb, n, PB.shape[1]), -1, np.int64), umax), labels


def _sampled_reference(plan, n, N, dt, k0=0):
    """r, r', r'' and u_ff on the half-step grid the RK4 stages need, rows by half-step
    (so a segment's rows are contiguous): steps k0 .. k0 + N."""
    tt = 0.5 * dt * (2 * k0 + np.arange(2 * N + 1))
    REF = np.zeros((tt.size, 4, n))
    r, rd, rdd = plan.reference.evaluate(tt)
    REF[:, layout.R], REF[:, layout.RD], REF[:, layout.RDD] = r, rd, rdd
    if plan.feedforward is not None:
        try:
            REF[:, layout.UFF] = np.broadcast_to(plan.feedforward(tt), (tt.size, n))
        except ValueError:
            raise SimulationError(f"feedforward(t) must return an array ({tt.size}, {n})") \
                from None
        if not np.all(np.isfinite(REF[:, layout.UFF])):
            raise SimulationError("feedforward torques must be finite")
    # writable, as the run-time loop's REF (runtime/rt_core.py) is: a read-only array is
    # another type, and the loop's plant would compile the RK4 step again instead of
    # loading the engine's from the cache. The core only reads it.
    return REF


def run(plan: RunPlan) -> SimResult:
    """Execute a :class:`RunPlan`; returns its :class:`~twodof.sim.results.SimResult`.

    The robot kind's compiled engine is built on its first use
    (:mod:`twodof.sim.specialize`; numba's cache keeps it afterwards). Batches of 64
    variants or more run on numba's threads.

    Parameters
    ----------
    plan : RunPlan
        The run.

    Returns
    -------
    SimResult
        The recorded trajectories (none with `metrics_only`), the reference at the
        recorded times, the metrics, the status of each variant and the controllers.

    Raises
    ------
    SimulationError
        What the plan's fields did not show: bad torque limits, locked joints out of
        range or not at rest, controllers the engine cannot run
        (:func:`twodof.sim.bank.control_for`), initial states of the wrong size,
        sensors with analog controllers, a bad `friction` or `sensors`, a `feedforward`
        of the wrong shape or not finite, or a recording larger than half the
        machine's memory.
    SimulationDiverged
        With ``on_diverge="raise"``, when a position or speed (link or rotor) of a
        variant reaches the bound (|q| >= 1e4 rad or m, |q'| >= 1e8 rad/s or m/s) or
        is not finite.
    """
    robot, n, dt, N = plan.robot, plan.n, plan.dt, plan.nsteps
    shape = robot.batch_shape
    nb = int(np.prod(shape, dtype=int)) if shape else 1
    flexible = bool(robot.FLEXIBLE)
    engine = engine_for(robot.kind, flexible, n)
    umax = _limits(plan.torque_limit, n)
    free = _free_joints(plan.locked, n)
    ctrls = plan.controllers
    parts = tuple(ctrls) if isinstance(ctrls, (list, tuple)) else (ctrls,)
    ctrl, meta = _memo("control", (tuple(map(id, parts)), robot.kind.key, flexible, n,
                                   tuple(free), umax.tobytes(), dt), parts,
                       lambda: control_for(robot, ctrls, free, umax, dt, SimulationError))
    meta = dict(meta)
    events = sorted(plan.events, key=lambda e: e.t)
    # the reference on the half-step grid the RK4 stages need: once for the whole run, or
    # chunk by chunk for a long one (its samples would not fit in memory)
    whole = N <= REF_CHUNK
    REF = _memo("reference", (id(plan.reference), id(plan.feedforward), N, dt),
                (plan.reference, plan.feedforward),
                lambda: _sampled_reference(plan, n, N, dt)) if whole else \
        _sampled_reference(plan, n, 0, dt)
    x = _initial_states(plan, ctrl, REF, nb, free, flexible)
    SEN, DL, SEED = _sensor_rows(plan, ctrl, n)
    st = layout.State(x, np.zeros((nb, n)), np.zeros((nb, 3), dtype=np.int64),
                      np.zeros((nb, (2 + max(DL, 1)) * n)))
    rec = _recorder(plan, nb, n, N, flexible)
    phases = _phases(plan.reference, events, plan.duration)
    met, event_labels = _metric_arrays(nb, n, phases, plan, umax)
    runner = engine.run_parallel if nb >= PARALLEL_MIN else engine.run_serial
    # the first run's notice, until this runner is in the cache
    announce(engine, "run_parallel" if nb >= PARALLEL_MIN else "run_serial")
    FR = _friction_rows(plan, nb, n)
    _segments(plan, runner, (ctrl, st, rec, met), events, REF if whole else None,
              (free, FR, SEN, DL, SEED), nb)
    meta.update(dt=dt, record_every=rec.every, locked=list(plan.locked),
                metrics_only=rec.every == 0)
    if np.any(st.status[:, 0]):
        meta["diverged_at"] = (st.status[:, 1] * dt).tolist()
    metrics = finish_metrics(met, st.status, phases, event_labels, dt)
    return _result(plan, ctrl, st.status, rec, REF if whole else None, phases, meta, metrics)


def _free_joints(locked, n) -> np.ndarray:
    free = np.ones(n, dtype=np.bool_)
    for j in locked:
        if isinstance(j, bool) or not isinstance(j, (int, np.integer)) or not 0 <= j < n:
            raise SimulationError(f"locked joint {j!r} out of range 0..{n - 1}")
        free[j] = False
    return free


def _initial_states(plan, ctrl, REF, nb, free, flexible) -> np.ndarray:
    """Every member's state x = (plant, controllers) at t = 0: the plant at q0, the
    controllers at rest or, with start = "rest", as if they had held the robot at q0
    before t = 0 (their output the torque that holds the real robot there, less u_ff)."""
    n, robot = plan.n, plan.robot
    x0 = _initial_state(plan, nb, REF[0, layout.R], flexible)
    if np.any(x0[:, n:2 * n][:, ~free] != 0):
        raise SimulationError("locked joints must start at rest")
    xc = np.zeros((nb, int(ctrl.BO[:, -1].sum())))
    if plan.start == "rest" and ctrl.mode == 1 and xc.shape[1]:
        q0 = x0[:, :n]
        rigid = getattr(robot, "rigid", robot)     # a flexible robot: K (qM - q) = G(q)
        u_hold = np.broadcast_to(rigid.terms(q0, np.zeros_like(q0))[1], (nb, n))
        u_hold = u_hold - REF[0, layout.UFF][None, :]
        basis = _memo("rest", (id(ctrl),), (ctrl,), lambda: rest_basis(ctrl))
        xc[:, :int(ctrl.BO[0, n])] = rest_states(ctrl, q0, u_hold * free[None, :], basis)
    return np.ascontiguousarray(np.concatenate([x0, xc], axis=1))


def _sensor_rows(plan, ctrl, n) -> tuple:
    """(SEN, delay, seed) of the run's sensors (exact ones when it has none)."""
    if plan.sensors is None:
        return exact(n), 0, 0
    if not ctrl.ns:
        raise SimulationError("sensors apply to sampled (digital) controllers; these are "
                              "analog")
    try:
        SEN = plan.sensors.rows(n, getattr(plan.robot, "rigid", plan.robot).joint_types)
    except SensorError as e:
        raise SimulationError(str(e)) from None
    except AttributeError:
        raise SimulationError(f"sensors must be a Sensors, got "
                              f"{type(plan.sensors).__name__}") from None
    return SEN, int(plan.sensors.delay), int(plan.sensors.seed)


def _recorder(plan, nb, n, N, flexible):
    """The trajectories' arrays (every `record_every`-th step; none for metrics only),
    refused when they would take more than half this machine's memory."""
    every = 0 if plan.metrics_only else int(plan.record_every)
    nrec = N // every + 1 if every else 0
    rec_extra = flexible and every > 0
    need = 8.0 * nb * nrec * n * (6 if rec_extra else 4)
    if need > _memory_budget():
        raise SimulationError(f"recording {nrec} samples of {nb} run(s) needs {need / 1e9:.1f} "
                              f"GB, more than half this machine's memory: record fewer samples "
                              f"(record_every) or metrics only")
    return layout.Rec(every, np.zeros((nb, nrec, n)), np.zeros((nb, nrec, n)),
                      np.zeros((nb, nrec, n)), np.zeros((nb, nrec if rec_extra else 0, n)),
                      np.zeros((nb, nrec if rec_extra else 0, n)))


def _friction_rows(plan, nb, n) -> np.ndarray:
    if plan.friction is None:
        return no_friction(nb, n)
    try:
        return plan.friction.rows(nb, n)
    except FrictionError as e:
        raise SimulationError(str(e)) from None
    except AttributeError:
        raise SimulationError(f"friction must be a Friction, got "
                              f"{type(plan.friction).__name__}") from None


def _segments(plan, runner, state, events, REF, rows, nb):
    """Integrate segment after segment of constant parameters and disturbance (an event
    starts the next), chunk by chunk (1 s with a progress callback, REF_CHUNK steps for a
    long run's reference); `REF` the whole run's reference, or None to sample each chunk."""
    ctrl, st, rec, met = state
    free, FR, SEN, DL, SEED = rows
    robot, n, dt, N = plan.robot, plan.n, plan.dt, plan.nsteps
    bounds = [0] + [int(round(ev.t / dt)) for ev in events] + [N]
    td = np.zeros((nb, n))
    chunk = max(1, int(round(1.0 / dt))) if plan.progress is not None else max(N, 1)
    if REF is None:
        chunk = min(chunk, REF_CHUNK)
    done = 0
    for seg in range(len(bounds) - 1):
        if seg > 0:
            robot, td = events[seg - 1].apply(robot, td)
        P, K, J = robot.engine_rows(nb)
        plant = layout.Plant(P, K, J, np.ascontiguousarray(td), free, robot.nconst, FR, SEN,
                             DL, SEED)
        a, b = bounds[seg], bounds[seg + 1]
        for c0 in range(a, max(b, a + 1), chunk):
            m = min(b, c0 + chunk) - c0
            last = seg == len(bounds) - 2 and c0 + m == b
            if m == 0 and not last:
                continue
            ref = REF[2 * c0:2 * (c0 + m) + 1] if REF is not None else \
                _sampled_reference(plan, n, m, dt, c0)
            runner(plant, ctrl, layout.Drive(c0, c0 * dt, dt, m, ref, last), st, rec, met)
            done += m
            if plan.progress is not None:
                plan.progress(done / max(N, 1))
            if plan.on_diverge == "raise" and np.any(st.status[:, 0]):
                b_ = int(np.flatnonzero(st.status[:, 0])[0])
                which = f" (variant {b_})" if nb > 1 else ""
                raise SimulationDiverged(
                    f"simulation diverged at t = {st.status[b_, 1] * dt:.4f} s on joint "
                    f"{plan.robot.joint_names[st.status[b_, 2]]}{which}: a position or speed "
                    f"left the bound {layout.QMAX:g}")


def _result(plan, ctrl, status, rec, REF, phases, meta, metrics) -> SimResult:
    """The SimResult of a finished run: the recorded trajectories (NaN from a marked
    divergence on), the reference at the recorded times, the metrics."""
    n, dt, every = plan.n, plan.dt, rec.every
    flexible = bool(plan.robot.FLEXIBLE)
    shape = plan.robot.batch_shape
    nrec = rec.q.shape[1]
    t = np.arange(nrec) * dt * every if every else np.zeros(0)
    out = {"q": rec.q, "qd": rec.qd, "u": rec.u}
    extra = {"qM": rec.qM, "z_d": rec.zd} if flexible and every > 0 else {}
    if ctrl.ns and every and nrec > 1:
        out["u"][:, 0] = out["u"][:, 1]          # the first held torque, not the zero before it
    for b_ in np.flatnonzero(status[:, 0]):      # marked divergence: no data from there on
        k0 = -(-int(status[b_, 1]) // every) if every else 0
        for arr in (*out.values(), *extra.values()):
            arr[b_, k0:] = np.nan
    squeeze = (lambda a: a[0]) if not shape else (lambda a: a.reshape(shape + a.shape[1:]))
    if not every:
        r_rec = np.zeros((0, n))
    elif REF is not None:
        r_rec = REF[::2 * every, layout.R].copy()
    else:
        r_rec = np.asarray(plan.reference.evaluate(t)[0], float)
    return SimResult(t=t, r=r_rec, q=squeeze(out["q"]), qd=squeeze(out["qd"]),
                     u=squeeze(out["u"]), joint_names=tuple(plan.robot.joint_names),
                     phases=phases, scenario=plan.scenario, controller=plan.controller_name,
                     status=status[:, 0].copy(), band=plan.band, window=plan.window, meta=meta,
                     extra={k: squeeze(v) for k, v in extra.items()}, batch_shape=shape,
                     metrics_data=metrics, controllers=plan.controllers)


def simulate_system(robot, controllers, reference: Reference, **options) -> SimResult:
    """Simulate `robot` in closed loop: ``run(RunPlan(robot, controllers, reference,
    **options))``; the options are the fields of :class:`RunPlan`.

    Parameters
    ----------
    robot : RigidRobot or FlexibleRobot
        The simulated plant, one robot or a batch.
    controllers : sequence, cascade or None
        As :class:`RunPlan`'s `controllers`.
    reference : Reference
        r(t), r'(t), r''(t) for every joint (rad or m).
    **options
        The other fields of :class:`RunPlan` by name: duration (s, required), dt (s),
        events, torque_limit (N m), ...

    Returns
    -------
    SimResult

    Raises
    ------
    SimulationError
        An option RunPlan does not have (or a missing duration), and everything
        :class:`RunPlan` and :func:`run` refuse.
    SimulationDiverged
        As :func:`run`.
    """
    try:
        plan = RunPlan(robot, controllers, reference, **options)
    except TypeError as e:
        raise SimulationError(f"simulate_system: {e}") from None
    return run(plan)
