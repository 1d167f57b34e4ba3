"""The fixed-rate control loop of appendix C (Main3.Mod's ``Controller``).

Every period T: wait for the absolute deadline t0 + k T (sleep, then spin
the last 0.3 ms: never ``sleep(T)``, which drifts), read the joint states,
apply the changes requested since the last cycle (controller switches with a
bumpless reset, new polynomials or gains — each checked when it was
requested, applied whole between two samples), compute the set-point, step
one controller per joint, log the row, write the torques. A cycle whose work
ends after the next deadline is a missed deadline; late cycles are not
skipped (every sample is computed, the plant of a simulated robot advances
once per cycle), they run at once until the loop is back on time.

Stopping: SIGINT (Ctrl-C) and SIGTERM end the loop after the cycle under
way; further signals while the log is finished are noted and ignored. The
log is streamed (:mod:`twodof.runtime.log`): every command is logged before
it is sent, a crash loses at most one block of rows, and the CSV and
``.mat`` are made from the stream at the end.
"""

from __future__ import annotations

import collections
import gc
import math
import signal
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import TwoDOFError
from .log import StreamLog

__all__ = ["ControlLoop", "LoopReport", "LoopError", "controller_codes"]


class LoopError(TwoDOFError, ValueError):
    """A bad loop set-up or request."""


def controller_codes() -> dict:
    """Codes of the active controller in the log: 0 none, then each kind's own."""
    from ..control import kinds
    return {"none": 0, **{k: kinds.get(k).code for k in kinds.names()}}


def _code(c) -> int:
    return 0 if c is None else controller_codes().get(getattr(c, "kind", "none"), 0)


@dataclass(frozen=True)
class LoopReport:
    """What a run did: cycles, missed deadlines, cycle-time and wake-up statistics (s)."""

    cycles: int
    missed: int
    period: float
    cycle_time: dict        #: percentiles of the work per cycle
    lateness: dict          #: percentiles of wake-up time after the deadline
    log_files: tuple = ()
    interrupted: bool = False
    changes_applied: int = 0
    stop_reason: str = "done"    #: done, SIGINT, SIGTERM or interrupt
    extra: dict = field(default_factory=dict)

    @property
    def miss_fraction(self) -> float:
        return self.missed / self.cycles if self.cycles else 0.0


def _percentiles(x) -> dict:
    x = np.asarray(x)
    if x.size == 0:
        return {}
    return {f"p{p:g}": float(np.percentile(x, p)) for p in (50, 90, 99, 99.9)} | {
        "max": float(x.max()), "mean": float(x.mean())}


class _Signals:
    """SIGINT and SIGTERM set a stop flag (main thread only); the previous handlers come
    back on exit."""

    #: the signal that stopped the last loop of this process (None until one does): a
    #: caller's handler, restored on exit, can tell a further signal is part of the same
    #: request to stop (the `twodof run` command ignores it, its log being complete)
    stopped_by = None

    def __init__(self):
        self.stop = None
        self.count = 0
        self._old = {}

    def _handler(self, signum, frame):
        self.count += 1
        if self.stop is None:
            self.stop = signal.Signals(signum).name
            _Signals.stopped_by = self.stop

    def __enter__(self):
        _Signals.stopped_by = None
        if threading.current_thread() is threading.main_thread():
            for s in (signal.SIGINT, signal.SIGTERM):
                self._old[s] = signal.signal(s, self._handler)
        return self

    def __exit__(self, *exc):
        for s, h in self._old.items():
            signal.signal(s, h)
        return False


class ControlLoop:
    """One digital controller per joint over a hardware interface at a fixed rate.

    Parameters
    ----------
    hardware : HardwareInterface
    controllers : list
        Per joint a digital controller with ``step(r, y, r_dot, y_dot)`` and
        ``reset(y0, r0, u0)`` (Digital2DOF, DigitalPD, DigitalPID), or None
        for a joint left without command (torque 0).
    rate : float
        Hz; the controllers' period must be 1/rate.
    setpoint : Reference or callable
        A Reference (r, r' precomputed for the whole run) or a callable
        t -> (r, r') evaluated every cycle.
    ramp : sequence of RampFilter or None
        Per-joint set-point rate limiters (appendix C).
    log : path, optional
        Streams ``<log>.stream``; writes ``<log>.csv`` and ``<log>.mat`` at the end.
    keep : bool
        Also keep the log in memory (``last_log``).
    block : int
        Rows per streamed block.
    """

    def __init__(self, hardware, controllers, rate: float, setpoint, ramp=None, log=None,
                 names=None, keep: bool = True, block: int = 200):
        if isinstance(rate, bool) or not (isinstance(rate, (int, float)) and math.isfinite(rate)
                                          and rate > 0):
            raise LoopError(f"rate must be a positive number (Hz), got {rate!r}")
        self.hw = hardware
        self.n = len(hardware.joint_names)
        if len(controllers) != self.n:
            raise LoopError(f"{self.n} joints, got {len(controllers)} controllers")
        self.T = 1.0 / rate
        for j, c in enumerate(controllers):
            self._check_controller(j, c)
        self.controllers = list(controllers)
        self.setpoint = setpoint
        self.ramp = list(ramp) if ramp is not None else None
        self.log = None if log is None else Path(log)
        self.names = names
        self.keep, self.block = keep, int(block)
        self._pending = collections.deque()
        self._u = np.zeros(self.n)
        self.t = 0.0            #: loop time of the next cycle (s); run() continues from it
        self.last_log = None    #: the in-memory log of the last run (keep=True)

    # ------------------------------------------------------------------ requests
    def _locked(self, joint) -> bool:
        free = getattr(self.hw, "free", None)
        return free is not None and not bool(free[joint])

    def _check_joint(self, joint):
        if isinstance(joint, bool) or not isinstance(joint, (int, np.integer)) or \
                not 0 <= joint < self.n:
            raise LoopError(f"joint {joint!r} out of range 0..{self.n - 1}")

    def _check_controller(self, joint, c):
        if c is None:
            return
        if not (hasattr(c, "step") and hasattr(c, "reset") and hasattr(c, "T")):
            raise LoopError(f"joint {joint + 1}: a controller needs step(), reset() and T")
        if abs(c.T - self.T) > 1e-12 * self.T:
            raise LoopError(f"joint {joint + 1}: controller period {c.T} s does not match the "
                            f"loop period {self.T} s")
        if self._locked(joint):
            raise LoopError(f"joint {joint + 1} is locked: it takes no controller")

    def request_switch(self, joint: int, controller, bumpless: bool = True):
        """Replace joint `joint`'s controller at the next cycle (thread-safe; checked now,
        in the caller's thread). With `bumpless`, the new one is reset from the current
        position, set-point and torque."""
        self._check_joint(joint)
        self._check_controller(joint, controller)
        self._pending.append(("switch", joint, controller, bumpless))

    def request_coefficients(self, joint: int, coefficients):
        """New polynomials (or gains, as Coefficients) for joint `joint` at the next cycle,
        checked now against the controller the joint will have by then (order, layout,
        period)."""
        self._check_joint(joint)
        target = self.controllers[joint]
        for what, j, obj, _ in list(self._pending):
            if what == "switch" and j == joint:
                target = obj
        if target is None:
            raise LoopError(f"joint {joint + 1} has no controller to take coefficients")
        if abs(getattr(coefficients, "T", math.nan) - self.T) > 1e-12 * self.T:
            raise LoopError(f"joint {joint + 1}: coefficients for T = "
                            f"{getattr(coefficients, 'T', None)} s on a loop of T = {self.T} s")
        target.check_coefficients(coefficients)
        self._pending.append(("coefficients", joint, coefficients, None))

    # ------------------------------------------------------------------ run
    def run(self, duration: float, realtime: bool = True, start_delay: float = 0.02,
            on_start=None) -> LoopReport:
        """Run for `duration` s of loop time, continuing from the loop time where the
        previous run stopped. With `realtime`, cycles wait for their deadlines; without,
        they run back to back (for tests and batch work). `on_start()` is called when
        everything is ready (the log open), just before the first cycle."""
        if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
            raise LoopError(f"duration must be > 0 (s), got {duration!r}")
        N = int(round(duration / self.T))
        if N < 1:
            raise LoopError(f"duration {duration} s is less than one period {self.T} s")
        n, T, B = self.n, self.T, self.block
        k0 = int(round(self.t / T))
        t_loop = (k0 + np.arange(N)) * T
        pre = None
        if hasattr(self.setpoint, "evaluate"):
            r_all, rd_all, _ = self.setpoint.evaluate(t_loop)
            pre = (r_all, rd_all)
        names = list(self.names or self.hw.joint_names)
        stream = StreamLog(self.log, names, T, B).open() if self.log is not None else None
        keep = {k: np.full((N, n), np.nan) for k in ("r", "q", "qd", "u")} if self.keep else None
        if keep is not None:
            keep["controller"] = np.zeros((N, n), np.int8)
        buf = {k: np.zeros((B, n)) for k in ("r", "q", "qd", "u")}
        buf["t"] = np.zeros(B)
        buf["controller"] = np.zeros((B, n), np.int8)
        cyc = np.zeros(N)
        late = np.zeros(N)
        missed = applied = done = 0
        interrupted = False
        codes = [_code(c) for c in self.controllers]
        spin = 3e-4
        gc_was = gc.isenabled()
        reason = "done"
        if on_start is not None:
            on_start()
        with _Signals() as sig:
            gc.disable()      # no collector pauses inside the loop
            try:
                t0 = time.perf_counter() + start_delay
                ctrls = self.controllers
                u = self._u
                for k in range(N):
                    if sig.stop:
                        reason, interrupted = sig.stop, True
                        break
                    deadline = t0 + k * T
                    if realtime:
                        while True:
                            rem = deadline - time.perf_counter()
                            if rem <= 0:
                                break
                            if rem > spin:
                                time.sleep(rem - spin)
                    wake = time.perf_counter()
                    st = self.hw.read_state()
                    q, qd = st.position, st.velocity
                    if pre is not None:
                        r, rd = pre[0][k], pre[1][k]
                    else:
                        r, rd = (np.asarray(a, float) for a in self.setpoint(t_loop[k]))
                    if self.ramp is not None:
                        r = np.array([f(x) for f, x in zip(self.ramp, r)])
                    # what was requested before this cycle began (a flood of requests from
                    # another thread cannot starve the loop); each was checked on request
                    for _ in range(len(self._pending)):
                        what, j, obj, bumpless = self._pending.popleft()
                        if what == "switch":
                            if obj is not None and bumpless:
                                obj.reset(float(q[j]), float(r[j]), float(u[j]))
                            ctrls[j] = obj
                            codes[j] = _code(obj)
                        else:
                            ctrls[j].set_coefficients(obj)
                        applied += 1
                    for j in range(n):
                        c = ctrls[j]
                        u[j] = 0.0 if c is None else c.step(float(r[j]), float(q[j]),
                                                             float(rd[j]), float(qd[j]))
                    # the row is logged before the command goes out
                    i = k % B
                    buf["t"][i] = t_loop[k]
                    buf["r"][i], buf["q"][i], buf["qd"][i], buf["u"][i] = r, q, qd, u
                    buf["controller"][i] = codes
                    if i == B - 1 and stream is not None:
                        stream.put(buf["t"], buf["r"], buf["q"], buf["qd"], buf["u"],
                                   buf["controller"])
                    if keep is not None:
                        keep["r"][k], keep["q"][k], keep["qd"][k], keep["u"][k] = r, q, qd, u
                        keep["controller"][k] = codes
                    done = k + 1
                    self.hw.write_command(u)
                    end = time.perf_counter()
                    cyc[k] = end - wake
                    late[k] = wake - deadline if realtime else 0.0
                    if realtime and end > deadline + T:
                        missed += 1
                if sig.stop and reason == "done":
                    reason, interrupted = sig.stop, True
            except KeyboardInterrupt:
                interrupted, reason = True, "interrupt"
            finally:
                if gc_was:
                    gc.enable()
                self.t = float((k0 + done) * T)
                if stream is not None:
                    if done > stream.rows:             # the last, partial block
                        m = done - stream.rows
                        stream.put(buf["t"][:m], buf["r"][:m], buf["q"][:m], buf["qd"][:m],
                                   buf["u"][:m], buf["controller"][:m])
                    stream.close()
                self.last_log = None if keep is None else \
                    {"t": t_loop[:done], **{key: v[:done] for key, v in keep.items()}}
                files = ()
                if stream is not None:
                    files = tuple(str(p) for p in stream.finish(controller_codes()))
        return LoopReport(cycles=done, missed=missed, period=T,
                          cycle_time=_percentiles(cyc[:done]),
                          lateness=_percentiles(late[:done]), log_files=files,
                          interrupted=interrupted, changes_applied=applied, stop_reason=reason,
                          extra={"signals": sig.count})
