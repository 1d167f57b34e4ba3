"""The simulation engine: a rigid robot in closed loop with one linear
controller per joint, events, saturation, batches of parameter variants.

The plant is integrated with fixed-step RK4 (step `dt`); controllers are
analog (their states integrated with the plant) or digital (sampled with
zero-order hold every T, a multiple of dt). Events split the run into
segments of constant parameters and disturbance; each segment is one call
of a compiled kernel (:mod:`twodof.sim.kernel` for rigid robots,
:mod:`twodof.sim.flex_kernel` for flexible joints), which loops over the
batch in parallel. Linear controllers reach the kernels as state-space
matrices, the form every one of them has; the per-sample ``step()`` objects
serve the run-time loop.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..control.cascade import CascadeController
from ..control.linear import JointSS, bank, joint_ss
from ..errors import TwoDOFError
from ..robots.flexible import FlexibleRobot
from . import flex_kernel, kernel
from .references import Reference
from .results import SimResult

__all__ = ["Event", "SimulationError", "SimulationDiverged", "simulate_system", "as_joint_ss"]


class SimulationError(TwoDOFError, ValueError):
    """Inconsistent simulation set-up."""


class SimulationDiverged(TwoDOFError, RuntimeError):
    """The closed loop left every reasonable bound."""


@dataclass(frozen=True)
class Event:
    """Something that happens at time t (s).

    kind "load": values mL (kg), JL (kg m²) attached to the end effector;
    "disturbance": values torque (per joint, N m or N), a step input
    disturbance Td of (2.1) from t on (replaces the previous one);
    "params": robot parameters replaced from t on.
    """

    t: float
    kind: str
    values: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        return f"{self.kind}@{self.t:g}s"


def as_joint_ss(c) -> JointSS:
    """A joint controller as JointSS: analog (h, q, k) polynomials, a digital controller
    (with attribute T and z-domain h, q, k), a JointSS, or None (a locked joint)."""
    if c is None:
        return JointSS(A=np.zeros((0, 0)), B=np.zeros((0, 4)), C=np.zeros((1, 0)),
                       D=np.zeros((1, 4)), T=None, name="none")
    if isinstance(c, JointSS):
        return c
    T = getattr(c, "T", None)
    return joint_ss(c.h, c.q, c.k, T=T, name=getattr(c, "name", ""))


def _check_common(duration, dt, record_every, on_diverge, events):
    for name, v in (("duration", duration), ("dt", dt)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise SimulationError(f"{name} must be a finite number > 0 (s), got {v!r}")
    if not (isinstance(record_every, int) and record_every >= 1):
        raise SimulationError(f"record_every must be an integer >= 1, got {record_every!r}")
    if on_diverge not in ("raise", "mark"):
        raise SimulationError(f"on_diverge must be 'raise' or 'mark', got {on_diverge!r}")
    nsteps = int(round(duration / dt))
    if abs(nsteps * dt - duration) > 1e-9 * duration:
        raise SimulationError(f"duration {duration} s is not a multiple of dt = {dt} s")
    if nsteps % record_every:
        raise SimulationError("the number of steps must be a multiple of record_every")
    events = sorted(events, key=lambda e: e.t)
    for ev in events:
        if ev.kind not in ("load", "disturbance", "params"):
            raise SimulationError(f"unknown event kind {ev.kind!r} (load, disturbance, params)")
        if not (0 <= ev.t <= duration):
            raise SimulationError(f"event {ev.label} is outside the run 0..{duration} s")
    bounds = [0] + [int(round(ev.t / dt)) for ev in events] + [nsteps]
    return nsteps, events, bounds


def _param_rows(rigid, nb):
    """The rigid model's parameters as nb contiguous kernel rows (a single robot repeated,
    or one row per batch variant)."""
    P = rigid.param_matrix(rigid.batch_shape).reshape(-1, len(rigid.PARAMETERS))
    return np.ascontiguousarray(np.broadcast_to(P, (nb, P.shape[1])))


def _limits(torque_limit, n):
    umax = np.full(n, np.inf) if torque_limit is None else \
        np.broadcast_to(np.asarray(torque_limit, float), (n,)).copy()
    if np.any(~(umax > 0)):
        raise SimulationError(f"torque limits must be > 0, got {umax.tolist()}")
    return umax


def _drive(robot, events, bounds, dt, nsteps, reference, feedforward, call, status, progress,
           on_diverge, joint_names):
    """Run the segments between events; `call(rob, td, c0, m, Rr, Rrd, Rrdd, Uff)` runs one
    chunk of m steps from global step c0 in the compiled kernel."""
    n = len(joint_names)
    rob, td = robot, np.zeros(n)
    done = 0
    chunk = max(1, int(round(1.0 / dt)))          # ~1 s chunks keep progress alive
    for seg in range(len(bounds) - 1):
        if seg > 0:
            ev = events[seg - 1]
            if ev.kind == "load":
                rob = rob.with_load(ev.values.get("mL", 0.0), ev.values.get("JL", 0.0))
            elif ev.kind == "params":
                rob = rob.with_params(**ev.values)
            else:
                td = np.broadcast_to(np.asarray(ev.values.get("torque", 0.0), float), (n,)).copy()
        for c0 in range(bounds[seg], bounds[seg + 1], chunk):
            m = min(bounds[seg + 1], c0 + chunk) - c0
            tt = c0 * dt + 0.5 * dt * np.arange(2 * m + 1)
            Rr, Rrd, Rrdd = (np.ascontiguousarray(a) for a in reference.evaluate(tt))
            Uff = np.zeros((tt.size, n)) if feedforward is None else \
                np.ascontiguousarray(np.broadcast_to(feedforward(tt), (tt.size, n)), dtype=float)
            call(rob, td, c0, m, Rr, Rrd, Rrdd, Uff)
            done += m
            if progress is not None:
                progress(done / nsteps)
            if np.any(status[:, 0]) and on_diverge == "raise":
                b = int(np.flatnonzero(status[:, 0])[0])
                which = f" (variant {b})" if status.shape[0] > 1 else ""
                raise SimulationDiverged(
                    f"simulation diverged at t = {status[b, 1] * dt:.4f} s on joint "
                    f"{joint_names[status[b, 2]]}{which}: a position or speed left the bound "
                    f"{kernel.QMAX:g}")


def _phases(reference, events, duration):
    phases = {}
    t_end = reference.end_time()
    if 0 < t_end < duration:
        phases["move"] = float(t_end)
    for ev in events:
        phases[ev.label] = float(ev.t)
    return phases


def simulate_system(robot, controllers, reference: Reference, *, duration: float,
                    dt: float = 1e-3, events: Sequence[Event] = (), torque_limit=None,
                    q0=None, qd0=None, locked: Sequence[int] = (), record_every: int = 1,
                    scenario: str = "", controller_name: str = "", on_diverge: str = "raise",
                    progress: Callable[[float], None] | None = None, band: float = 1e-4,
                    window: float = 0.1, feedforward=None, qM0=None, qMd0=None) -> SimResult:
    """Simulate `robot` (possibly a batch of parameter variants) in closed loop.

    Parameters
    ----------
    robot : RigidRobot or FlexibleRobot
        The simulated plant (its parameters may be arrays of shape (B,)).
    controllers : sequence of n controllers, a CascadeController, or None
        Per joint: an analog PolynomialController, a digital controller, a
        JointSS, or None for a locked joint (analog and digital may not
        mix). A flexible robot takes a CascadeController (5.8)–(5.15), n
        per-joint analog controllers applied directly to the links, or None
        (open loop).
    reference : Reference
        r(t), r'(t), r''(t) for every joint (rad or m).
    duration, dt : float
        Simulated time and RK4 step, s.
    events : sequence of Event
    torque_limit : float or sequence, optional
        |u| ≤ limit per joint (N m or N); inf means none.
    q0, qd0 : sequence, optional
        Initial link state (default: r(0) and 0).
    qM0, qMd0 : sequence, optional
        Initial rotor positions and speeds of a flexible robot (default: the
        static equilibrium K (qM − q) = G(q), and the link speeds).
    locked : sequence of int
        Joints held fixed (q' = q'' = 0), e.g. SCARA joints 3, 4 on the bench.
    record_every : int
        Keep every k-th step (batches of thousands need not keep every step).
    on_diverge : {"raise", "mark"}
        Raise SimulationDiverged, or mark the variant in ``result.status``.
    feedforward : callable, optional
        u_ff(t) -> array (len(t), n) added to the controller's torque.
    """
    n = robot.n
    if reference.n != n:
        raise SimulationError(f"the reference has {reference.n} joints, the robot {n}")
    nsteps, events, bounds = _check_common(duration, dt, record_every, on_diverge, events)
    umax = _limits(torque_limit, n)
    shape = robot.batch_shape
    nb = int(np.prod(shape, dtype=int)) if shape else 1
    r0, rd0, _ = reference.evaluate(np.array([0.0]))
    q = np.broadcast_to(r0[0] if q0 is None else np.asarray(q0, float), (nb, n)).copy()
    qd = np.broadcast_to(np.zeros(n) if qd0 is None else np.asarray(qd0, float), (nb, n)).copy()
    nrec = nsteps // record_every + 1
    out = {k: np.zeros((nb, nrec, n)) for k in ("q", "qd", "u", "r")}
    out["q"][:, 0], out["qd"][:, 0], out["r"][:, 0] = q, qd, r0[0]
    status = np.zeros((nb, 3), dtype=np.int64)
    extra, meta = {}, {"dt": dt, "record_every": record_every}
    if isinstance(robot, FlexibleRobot):
        _flexible(robot, controllers, q, qd, qM0, qMd0, umax, out, extra, meta, status, nb, n,
                  events, bounds, dt, nsteps, reference, feedforward, record_every, progress,
                  on_diverge)
    else:
        _rigid(robot, controllers, q, qd, locked, umax, out, meta, status, nb, n, events,
               bounds, dt, nsteps, reference, feedforward, record_every, progress, on_diverge,
               r0, rd0)
    t = np.arange(nrec) * dt * record_every
    for b in np.flatnonzero(status[:, 0]):      # marked divergence: no data past it
        k0 = int(status[b, 1]) // record_every + 1
        for arr in (*out.values(), *extra.values()):
            arr[b, k0:] = np.nan
    if np.any(status[:, 0]):
        meta["diverged_at"] = (status[:, 1] * dt).tolist()
    squeeze = (lambda a: a[0]) if not shape else (lambda a: a.reshape(shape + a.shape[1:]))
    return SimResult(t=t, r=out["r"][0], q=squeeze(out["q"]), qd=squeeze(out["qd"]),
                     u=squeeze(out["u"]), joint_names=tuple(robot.joint_names),
                     phases=_phases(reference, events, duration), scenario=scenario,
                     controller=controller_name, status=status[:, 0].copy(), band=band,
                     window=window, meta=meta, extra={k: squeeze(v) for k, v in extra.items()})


def _rigid(robot, controllers, q, qd, locked, umax, out, meta, status, nb, n, events, bounds,
           dt, nsteps, reference, feedforward, record_every, progress, on_diverge, r0, rd0):
    if feedforward is not None:
        raise SimulationError("feedforward torques are supported for flexible robots only")
    if controllers is None or len(controllers) != n:
        raise SimulationError(f"{robot.name} has {n} joints, got "
                              f"{0 if controllers is None else len(controllers)} controllers")
    free = np.ones(n, dtype=np.bool_)
    for j in locked:
        if not 0 <= j < n:
            raise SimulationError(f"locked joint {j} out of range 0..{n - 1}")
        free[j] = False
    joints = [as_joint_ss(None if not free[j] else c) for j, c in enumerate(controllers)]
    Ts = {jc.T for jc, f in zip(joints, free) if f}
    if len(Ts) > 1:
        raise SimulationError("controllers must all be analog or all digital with one period T")
    T = Ts.pop() if Ts else None
    joints = [jc if jc.T == T else JointSS(jc.A, jc.B, jc.C, jc.D, T=T) for jc in joints]
    A, Bc, Cc, Dc, off, _ = bank(joints)
    digital = T is not None
    ns = 1
    if digital:
        ns = int(round(T / dt))
        if ns < 1 or abs(ns * dt - T) > 1e-9 * T:
            raise SimulationError(f"the sample period T = {T} s must be a multiple of dt = {dt} s")
    if np.any(qd[:, ~free] != 0):
        raise SimulationError("locked joints must start at rest")
    xc = np.zeros((nb, A.shape[0]))
    uhold = np.zeros((nb, n))
    if not digital:   # u(0) with the controller states at zero
        u0 = Dc[:, 0] * r0[0] + Dc[:, 1] * rd0[0] + Dc[:, 2] * q + Dc[:, 3] * qd
        out["u"][:, 0] = np.clip(u0, -umax, umax)
    meta.update(T=T, locked=list(locked))

    def call(rob, td, c0, m, Rr, Rrd, Rrdd, Uff):
        P = _param_rows(rob, nb)
        kernel.run(rob.KIND, P, q, qd, xc, uhold, A, Bc, Cc, Dc, off, digital, ns, c0, c0 * dt,
                   dt, m, Rr, Rrd, td, umax, free, record_every, out["q"], out["qd"], out["u"],
                   out["r"], status)
    _drive(robot, events, bounds, dt, nsteps, reference, None, call, status, progress,
           on_diverge, robot.joint_names)
    if digital and out["u"].shape[1] > 1:
        out["u"][:, 0] = out["u"][:, 1]


def _flexible(robot, controllers, q, qd, qM0, qMd0, umax, out, extra, meta, status, nb, n, events,
              bounds, dt, nsteps, reference, feedforward, record_every, progress, on_diverge):
    none = (np.zeros((0, 0)), np.zeros((0, 4)), np.zeros(0), np.zeros((n, 4)),
            np.zeros(n + 1, dtype=np.int64))
    if controllers is None:
        mode, b1, b2, need, nominal = 0, none, none, False, None
    elif isinstance(controllers, CascadeController):
        mode = 2
        (A1, B1, C1, D1, off1, T1), (A2, B2, C2, D2, off2, T2) = controllers.banks()
        if T1 is not None or T2 is not None:
            raise SimulationError("the cascade runs analog controllers")
        b1, b2 = (A1, B1, C1, D1, off1), (A2, B2, C2, D2, off2)
        need = controllers.needs_zd_dot
        nominal = controllers.model
        if nominal.n != n or nominal.rigid.KIND != robot.rigid.KIND:
            raise SimulationError("the cascade's nominal model is not of the simulated robot")
    else:
        if len(controllers) != n:
            raise SimulationError(f"{robot.name} has {n} joints, got {len(controllers)} "
                                  "controllers")
        joints = [as_joint_ss(c) for c in controllers]
        if any(j.T is not None for j in joints):
            raise SimulationError("controllers applied to a flexible robot must be analog")
        A1, B1, C1, D1, off1, _ = bank(joints)
        mode, b1, b2, need, nominal = 1, (A1, B1, C1, D1, off1), none, False, None
    if nominal is None:
        Pn = np.zeros(len(robot.rigid.PARAMETERS))
        Kn = Jn = np.ones(n)
    else:
        Pn = np.ascontiguousarray(nominal.rigid.param_matrix(()), dtype=float)
        Kn, Jn = np.asarray(nominal.K, float), np.asarray(nominal.J, float)
    if qM0 is None:
        qM = np.asarray(robot.equilibrium_rotor(q), float)
        qM = np.broadcast_to(qM, (nb, n)).copy()
    else:
        qM = np.broadcast_to(np.asarray(qM0, float), (nb, n)).copy()
    qMd = qd.copy() if qMd0 is None else np.broadcast_to(np.asarray(qMd0, float), (nb, n)).copy()
    x1 = np.zeros((nb, b1[0].shape[0]))
    x2 = np.zeros((nb, b2[0].shape[0]))
    extra["qM"] = np.zeros_like(out["q"])
    extra["z_d"] = np.zeros_like(out["q"])
    extra["qM"][:, 0] = qM
    meta.update(T=None, mode=("open loop", "rigid", "cascade")[mode], zd_dot_needed=bool(need))

    def call(rob, td, c0, m, Rr, Rrd, Rrdd, Uff):
        shape = (nb,)
        P = _param_rows(rob.rigid, nb)
        K = np.ascontiguousarray(np.broadcast_to(rob.K, shape + (n,)), dtype=float)
        J = np.ascontiguousarray(np.broadcast_to(rob.J, shape + (n,)), dtype=float)
        flex_kernel.run_flex(rob.rigid.KIND, P, K, J, Pn, Kn, Jn, mode, q, qd, qM, qMd, x1, x2,
                             *b1, *b2, need, c0, c0 * dt, dt, m, Rr, Rrd, Rrdd, Uff, td, umax,
                             record_every, out["q"], out["qd"], extra["qM"], out["u"], out["r"],
                             extra["z_d"], status)
    _drive(robot, events, bounds, dt, nsteps, reference, feedforward, call, status, progress,
           on_diverge, robot.joint_names)
    out["u"][:, 0] = out["u"][:, 1] if out["u"].shape[1] > 1 else 0.0
