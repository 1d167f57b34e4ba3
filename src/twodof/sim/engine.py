"""The simulation engine: a rigid robot in closed loop with one linear
controller per joint, events, saturation, batches of parameter variants.

The plant is integrated with fixed-step RK4 (step `dt`); controllers are
analog (their states integrated with the plant) or digital (sampled with
zero-order hold every T, a multiple of dt). Events split the run into
segments of constant parameters and disturbance; each segment is one call
of the compiled kernel (:mod:`twodof.sim.kernel`), which loops over the
batch in parallel.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np

from ..control.linear import JointSS, bank, joint_ss
from ..errors import TwoDOFError
from . import kernel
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


def as_joint_ss(c, dt=None) -> JointSS:
    """A joint controller as JointSS: analog (h, q, k) polynomials, a digital controller
    (with attribute T and z-domain h, q, k), a JointSS, or None (a locked joint)."""
    if c is None:
        return JointSS(A=np.zeros((0, 0)), B=np.zeros((0, 4)), C=np.zeros((1, 0)),
                       D=np.zeros((1, 4)), T=None, name="none")
    if isinstance(c, JointSS):
        return c
    T = getattr(c, "T", None)
    return joint_ss(c.h, c.q, c.k, T=T, name=getattr(c, "name", ""))


def simulate_system(robot, controllers: Sequence, reference: Reference, *, duration: float,
                    dt: float = 1e-3, events: Sequence[Event] = (), torque_limit=None,
                    q0=None, qd0=None, locked: Sequence[int] = (), record_every: int = 1,
                    scenario: str = "", controller_name: str = "", on_diverge: str = "raise",
                    progress: Callable[[float], None] | None = None, band: float = 1e-4,
                    window: float = 0.1) -> SimResult:
    """Simulate `robot` (possibly a batch of parameter variants) in closed loop.

    Parameters
    ----------
    robot : RigidRobot
        The simulated plant (its parameters may be arrays of shape (B,)).
    controllers : sequence of n controllers
        Per joint: an analog PolynomialController, a digital controller, a
        JointSS, or None for a locked joint. Analog and digital may not mix.
    reference : Reference
        r(t), r'(t) for every joint (rad or m).
    duration, dt : float
        Simulated time and RK4 step, s.
    events : sequence of Event
    torque_limit : float or sequence, optional
        |u| ≤ limit per joint (N m or N); inf means none.
    q0, qd0 : sequence, optional
        Initial state (default: r(0) and 0).
    locked : sequence of int
        Joints held fixed (q' = q'' = 0), e.g. SCARA joints 3, 4 on the bench.
    record_every : int
        Keep every k-th step (batches of thousands need not keep every step).
    on_diverge : {"raise", "mark"}
        Raise SimulationDiverged, or mark the variant in ``result.status``.
    """
    n = robot.n
    if len(controllers) != n:
        raise SimulationError(f"{robot.name} has {n} joints, got {len(controllers)} controllers")
    if reference.n != n:
        raise SimulationError(f"the reference has {reference.n} joints, the robot {n}")
    for name, v in (("duration", duration), ("dt", dt)):
        if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
            raise SimulationError(f"{name} must be a finite number > 0 (s), got {v!r}")
    if not (isinstance(record_every, int) and record_every >= 1):
        raise SimulationError(f"record_every must be an integer >= 1, got {record_every!r}")
    if on_diverge not in ("raise", "mark"):
        raise SimulationError(f"on_diverge must be 'raise' or 'mark', got {on_diverge!r}")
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
    nsteps_total = int(round(duration / dt))
    if abs(nsteps_total * dt - duration) > 1e-9 * duration:
        raise SimulationError(f"duration {duration} s is not a multiple of dt = {dt} s")
    if nsteps_total % record_every:
        raise SimulationError("the number of steps must be a multiple of record_every")
    umax = np.full(n, np.inf) if torque_limit is None else \
        np.broadcast_to(np.asarray(torque_limit, float), (n,)).copy()
    if np.any(~(umax > 0)):
        raise SimulationError(f"torque limits must be > 0, got {umax.tolist()}")

    # events -> segments of constant (robot, td)
    events = sorted(events, key=lambda e: e.t)
    for ev in events:
        if ev.kind not in ("load", "disturbance", "params"):
            raise SimulationError(f"unknown event kind {ev.kind!r} (load, disturbance, params)")
        if not (0 <= ev.t <= duration):
            raise SimulationError(f"event {ev.label} is outside the run 0..{duration} s")
    bounds = [0] + [int(round(ev.t / dt)) for ev in events] + [nsteps_total]

    shape = robot.batch_shape
    nb = int(np.prod(shape, dtype=int)) if shape else 1
    r0, rd0, _ = reference.evaluate(np.array([0.0]))
    q = np.broadcast_to(r0[0] if q0 is None else np.asarray(q0, float), (nb, n)).copy()
    qd = np.broadcast_to(np.zeros(n) if qd0 is None else np.asarray(qd0, float), (nb, n)).copy()
    if np.any(qd[:, ~free] != 0):
        raise SimulationError("locked joints must start at rest")
    xc = np.zeros((nb, A.shape[0]))
    uhold = np.zeros((nb, n))
    nrec = nsteps_total // record_every + 1
    out = {k: np.zeros((nb, nrec, n)) for k in ("q", "qd", "u", "r")}
    out["q"][:, 0], out["qd"][:, 0], out["r"][:, 0] = q, qd, r0[0]
    if not digital:   # u(0) with the controller states at zero
        u0 = Dc[:, 0] * r0[0] + Dc[:, 1] * rd0[0] + Dc[:, 2] * q + Dc[:, 3] * qd
        out["u"][:, 0] = np.clip(u0, -umax, umax)
    status = np.zeros((nb, 3), dtype=np.int64)

    rob, td = robot, np.zeros(n)
    done_steps = 0
    for seg in range(len(bounds) - 1):
        if seg > 0:
            ev = events[seg - 1]
            if ev.kind == "load":
                rob = rob.with_load(ev.values.get("mL", 0.0), ev.values.get("JL", 0.0))
            elif ev.kind == "params":
                rob = rob.with_params(**ev.values)
            else:
                td = np.broadcast_to(np.asarray(ev.values.get("torque", 0.0), float), (n,)).copy()
        P = np.ascontiguousarray(np.broadcast_to(rob.param_matrix(rob.batch_shape).reshape(-1, len(
            rob.PARAMETERS)), (nb, len(rob.PARAMETERS))))
        s0, s1 = bounds[seg], bounds[seg + 1]
        # chunks of ~1 s keep the progress callback alive on long runs
        chunk = max(1, int(round(1.0 / dt)))
        for c0 in range(s0, s1, chunk):
            c1 = min(s1, c0 + chunk)
            m = c1 - c0
            tt = c0 * dt + 0.5 * dt * np.arange(2 * m + 1)
            Rr, Rrd, _ = reference.evaluate(tt)
            kernel.run(rob.KIND, P, q, qd, xc, uhold, A, Bc, Cc, Dc, off, digital, ns, c0, c0 * dt, dt, m,
                       np.ascontiguousarray(Rr), np.ascontiguousarray(Rrd), td, umax, free,
                       record_every, out["q"], out["qd"], out["u"], out["r"], status)
            done_steps += m
            if progress is not None:
                progress(done_steps / nsteps_total)
            if np.any(status[:, 0]) and on_diverge == "raise":
                b = int(np.flatnonzero(status[:, 0])[0])
                t_bad = status[b, 1] * dt
                jn = robot.joint_names[status[b, 2]]
                which = f" (variant {b})" if shape else ""
                raise SimulationDiverged(
                    f"simulation diverged at t = {t_bad:.4f} s on joint {jn}{which}: |q| or |q'| "
                    f"left the bound {kernel.QMAX:g}")
    if digital:
        out["u"][:, 0] = out["u"][:, 1] if nrec > 1 else 0.0
    t = np.arange(nrec) * dt * record_every
    phases = {}
    t_end = reference.end_time()
    if 0 < t_end < duration:
        phases["move"] = float(t_end)
    for ev in events:
        phases[ev.label] = float(ev.t)
    squeeze = (lambda a: a[0]) if not shape else (lambda a: a.reshape(shape + a.shape[1:]))
    return SimResult(t=t, r=out["r"][0], q=squeeze(out["q"]), qd=squeeze(out["qd"]),
                     u=squeeze(out["u"]), joint_names=tuple(robot.joint_names), phases=phases,
                     scenario=scenario, controller=controller_name, status=status[:, 0].copy(),
                     band=band, window=window,
                     meta={"dt": dt, "T": T, "record_every": record_every, "locked": list(locked)})
