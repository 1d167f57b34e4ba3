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

Against :class:`~twodof.runtime.SimulatedRobot` the waits and cycles run in one
compiled call without the interpreter lock (``rt_block`` of runtime/rt_core.py), which
returns to Python only for a requested change, a due event, a safety fault, a
full log block, or every RETURN_EVERY s; other hardware runs the compiled
controller bank between its own ``read_state`` and ``write_command`` in Python.

Stopping: SIGINT (Ctrl-C) and SIGTERM end the loop after the cycle under
way (on the compiled path: within RETURN_EVERY s, or one period if that is
longer); further signals while the log is finished are noted and ignored. The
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
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..control import kernels as KN
from ..errors import TwoDOFError
from . import realtime as realtime_mod
from . import rt_layout as C
from .cycle import load_row, pack, store_row, unpack
from .hardware import HardwareError
from .log import StreamLog, controller_codes
from .safety import REASONS, Fault, SafetyPolicy

__all__ = ["ControlLoop", "LoopReport", "LoopError", "controller_codes"]

#: the compiled loop returns to Python at least this often (s; at least once a cycle):
#: how long a signal (Ctrl-C, SIGTERM) may wait for the loop to see it
RETURN_EVERY = 0.1


class LoopError(TwoDOFError, ValueError):
    """A bad loop set-up or request."""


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
    stop_reason: str = "done"    #: done, SIGINT, SIGTERM, interrupt or safety
    extra: dict = field(default_factory=dict)
    fault: object = None         #: the safety.Fault that stopped the controllers, or None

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
        self._ctl = np.zeros(1, np.int64)    # 1 once a change is requested: the compiled
        #                                      loop returns before its next cycle
        self._u = np.zeros(self.n)
        self.t = 0.0            #: loop time of the next cycle (s); run() continues from it
        #: the joints' controller files (ctrlfile.dumps; None for a joint without one): the
        #: design a run's log records in its header and .mat, set by whoever built the
        #: controllers (runtime.run.prepare_run)
        self.design = None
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
        self._ctl[0] = 1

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
        self._ctl[0] = 1

    # ------------------------------------------------------------------ run
    def _apply_pending(self, q, r, u, codes, bank):
        """The changes requested before this cycle began (a flood of requests from another
        thread cannot starve the loop), each checked on request; applied to the controller
        objects and to their bank rows. Returns (how many, the bank): a controller of
        higher order than the bank holds gets a wider bank (every row packed again)."""
        done = 0
        self._ctl[0] = 0             # before the pops: a request made meanwhile sets it again
        for _ in range(len(self._pending)):
            what, j, obj, bumpless = self._pending.popleft()
            if what == "switch":
                old = self.controllers[j]
                if old is not None:
                    store_row(bank, j, old)         # the old one keeps its last state
                    old.u = float(u[j])
                if obj is not None and bumpless:
                    obj.reset(float(q[j]), float(r[j]), float(u[j]))
                self.controllers[j] = obj
                codes[j] = _code(obj)
                co = getattr(obj, "coefficients", None)
                if co is not None and co.order + 1 > bank.H.shape[1]:
                    unpack(bank, [c if i != j else None for i, c in
                                  enumerate(self.controllers)], u)
                    bank = pack(self.controllers, self.T)
                else:
                    load_row(bank, j, obj)
            else:
                c = self.controllers[j]
                c.set_coefficients(obj)
                m = obj.order
                bank.H[j, :m + 1], bank.Q[j, :m + 1], bank.K[j, :m + 1] = obj.h, obj.q, obj.k
            done += 1
        return done, bank

    @staticmethod
    def _warm(fast, ba, bufs, block):
        """Compile or load the cycle's compiled functions on copies of its arguments (the
        compiled loop: for the types of its arguments, running nothing)."""
        import copy
        pre, u, y, yd, guard, logs, codes = copy.deepcopy(bufs)
        ba2 = copy.deepcopy(ba)
        r = np.zeros_like(u) if pre is None else pre[0][0].copy()
        rd = np.zeros_like(u) if pre is None else pre[1][0].copy()
        KN.check_state(y, yd, (guard[0], guard[1], guard[2]))
        KN.guarded_step(ba2, r, rd, y, yd, u, guard)
        KN.log_row((*logs, 0, 0.0), y, yd, u, r, codes, False)
        if fast is not None:
            ts = np.zeros(2, np.int64)
            KN.wait_until(ts, KN.now(ts), 0.0)
            fast.warm(ba, *block)

    def run(self, duration: float, realtime: bool = True, start_delay: float = 0.02,
            on_start=None, safety: SafetyPolicy | None = None, rt_priority: int | None = None,
            cpu: int | None = None, lock_memory: bool = False) -> LoopReport:
        """Run for `duration` s of loop time, continuing from the loop time where the
        previous run stopped. With `realtime`, cycles wait for their deadlines; without,
        they run back to back (for tests and batch work). `on_start(setup)` is called when
        everything is ready (the log open, the real-time set-up made: a
        :class:`~twodof.runtime.realtime.RealtimeSetup`), just before the first cycle.

        `safety` (a :class:`~twodof.runtime.safety.SafetyPolicy`; default: a state value
        that is not finite stops the controllers, zero torque; missed deadlines are only
        counted) and the
        real-time requests `rt_priority` (SCHED_FIFO), `cpu` (affinity) and `lock_memory`
        (mlockall) apply to this run; a request the OS refuses is a warning in
        ``report.extra["realtime"]``.
        """
        if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
            raise LoopError(f"duration must be > 0 (s), got {duration!r}")
        N = int(round(duration / self.T))
        if N < 1:
            raise LoopError(f"duration {duration} s is less than one period {self.T} s")
        policy = safety if safety is not None else SafetyPolicy(misses=0, action="zero")
        n, T, B = self.n, self.T, self.block
        guard = policy.guard(n)
        realtime_mod.validate(rt_priority, cpu)         # before the log is opened
        flags = guard[7]
        k0 = int(round(self.t / T))
        t_loop = (k0 + np.arange(N)) * T
        pre = None
        if hasattr(self.setpoint, "evaluate"):
            r_all, rd_all, _ = self.setpoint.evaluate(t_loop)
            pre = (np.ascontiguousarray(r_all, float), np.ascontiguousarray(rd_all, float))
            for name, a in zip(("r", "r'"), pre):
                if a.shape != (N, n):     # the compiled loop indexes them unchecked
                    raise LoopError(f"the set-point's {name} has shape {a.shape} for {N} "
                                    f"cycles of {n} joints, not ({N}, {n})")
        names = list(self.names or self.hw.joint_names)
        bank = pack(self.controllers, T)
        ba = bank.arrays()
        python_rows = [j for j in range(n) if bank.kind[j] == KN.PYTHON]
        fast = None
        if pre is not None and self.ramp is None and not python_rows:
            io = getattr(self.hw, "compiled_cycle", None)
            fast = io() if io is not None else None
        stream = StreamLog(self.log, names, T, B, controllers=self.design).open() \
            if self.log is not None else None
        keep = {k: np.full((N, n), np.nan) for k in ("r", "q", "qd", "u")} if self.keep else None
        if keep is not None:
            keep["controller"] = np.zeros((N, n), np.int8)
        LT = np.zeros(B)
        LR, LQ, LQD, LU = (np.zeros((B, n)) for _ in range(4))
        LC = np.zeros((B, n), np.int64)
        cyc = np.zeros(N)
        late = np.zeros(N)
        missed = applied = done = 0
        interrupted = False
        codes = np.array([_code(c) for c in self.controllers], np.int64)
        u = self._u
        y, yd = np.zeros(n), np.zeros(n)
        r = np.zeros(n)
        rd = np.zeros(n)
        reason = "done"
        fault = None
        end_k = N
        consecutive = 0
        stamp_last, stamp_same = None, 0
        gc_was = gc.isenabled()
        rt = realtime_mod.RealtimeSetup()
        fault_log = None
        pending_fault = None
        clock = realtime_mod.now
        wait = realtime_mod.wait_until
        # the spin absorbs the last stretch of wake-up latency; at most a quarter period, so
        # that a SCHED_FIFO loop leaves the CPU most of each period (the kernel throttles
        # real-time tasks that use more than sched_rt_runtime_us, 95 % by default)
        spin = min(3e-4, 0.25 * T)

        def flush(m, k_first):
            if stream is not None:
                stream.put(LT[:m], LR[:m], LQ[:m], LQD[:m], LU[:m], LC[:m].astype(np.int8))
            if keep is not None:
                sl = slice(k_first, k_first + m)
                keep["r"][sl], keep["q"][sl], keep["qd"][sl], keep["u"][sl] = \
                    LR[:m], LQ[:m], LQD[:m], LU[:m]
                keep["controller"][sl] = LC[:m]

        # the compiled loop's arguments (rt_block, runtime/rt_core.py), made once
        ts = np.zeros(2, np.int64)
        ist = np.zeros(C.NI, np.int64)
        fst = np.zeros(C.NF)
        bio = None
        if fast is not None:
            bio = (pre, u, y, yd, guard, (LT, LR, LQ, LQD, LU, LC), codes, t_loop, cyc, late,
                   ts, self._ctl)
            ist[C.RT_B], ist[C.RT_NSTEPS] = B, getattr(self.hw, "substeps", 1)
            ist[C.RT_MISSES], ist[C.RT_REALTIME] = policy.misses, bool(realtime)
            fst[C.RT_T], fst[C.RT_SPIN] = T, spin
            fst[C.RT_DT] = getattr(self.hw, "period", T) / ist[C.RT_NSTEPS]
        # back in Python at least every 0.1 s, for signals (Python runs its handlers only
        # between two bytecodes of the main thread); each return costs some tens of us of
        # Python between two cycles, and fewer returns measured fewer missed deadlines
        chunk = max(1, int(RETURN_EVERY / T))

        def after_cycle(kk, code):
            """The loop's work after cycle kk: its safety code, the log block, the end."""
            nonlocal fault, end_k, pending_fault
            if code > 0 and fault is None:
                jj = None if code // 1000 in (4, 5) else code % 1000
                fault = Fault(REASONS[code // 1000], jj, float(t_loop[kk]), kk,
                              policy.action, self._fault_detail(code, y, yd, guard))
            if fault is not None and end_k == N:
                hold = 0 if policy.action == "stop" else int(round(policy.hold_time / T))
                end_k = min(N, fault.cycle + 1 + hold)
            elif pending_fault is not None and end_k == N and kk + 1 >= N:
                pending_fault = None

        def apply_requests(q, r):
            """The changes requested so far, applied before this cycle."""
            nonlocal applied, bank, ba, python_rows
            got, bank = self._apply_pending(q, r, u, codes, bank)
            applied += got
            ba = bank.arrays()
            python_rows = [j for j in range(n) if bank.kind[j] == KN.PYTHON]

        def miss_fault(kk, count):
            # the next cycle is safe (flags set), reported when that cycle runs (a run
            # that ends first has applied nothing)
            nonlocal pending_fault
            pending_fault = Fault(REASONS[4], None, float(t_loop[kk] + T), kk + 1,
                                  policy.action, f"{count} in a row")

        with _Signals() as sig:
            try:
                # compile (or load) every compiled piece now, on copies, before the first
                # deadline and before the thread is made real-time
                self._warm(fast, ba, (pre, u, y, yd, guard, (LT, LR, LQ, LQD, LU, LC), codes),
                           (bio, ist, fst))
                if realtime:
                    rt = realtime_mod.setup(rt_priority, cpu, lock_memory)
                if on_start is not None:
                    on_start(rt)
                gc.disable()      # no collector pauses inside the loop
                t0 = clock() + start_delay
                fst[C.RT_T0] = t0
                k = 0
                waited = None          # the wake-up of cycle k, when it was waited for
                while k < N:
                    if sig.stop:
                        reason, interrupted = sig.stop, True
                        break
                    if k >= end_k:
                        break
                    if pending_fault is not None:       # the cycle that applies it
                        fault, pending_fault = pending_fault, None
                        after_cycle(k - 1, 0)
                    if fast is not None:
                        # the compiled loop runs cycles (waits included) without the GIL
                        # until a change is asked for, an event is due, a safety code, a
                        # full log block, the end or `chunk` cycles
                        if self._pending:
                            self._ctl[0] = 1      # a request the flag may have missed
                        ist[C.RT_K], ist[C.RT_STOP] = k, min(end_k, k + chunk)
                        ist[C.RT_WAITED] = waited is not None
                        fst[C.RT_WAKE] = 0.0 if waited is None else waited
                        ret = fast.block(ba, bio, ist, fst)
                        missed, consecutive = int(ist[C.RT_MISSED]), int(ist[C.RT_CONSECUTIVE])
                        k = done = int(ist[C.RT_K])
                        waited = None
                        if ret == 1:               # woken for cycle k, not run
                            waited = float(fst[C.RT_WAKE])
                            if self._pending:
                                apply_requests(fast.position(), pre[0][k])
                                if python_rows:    # a controller the bank cannot step
                                    fast = None
                            else:
                                # a request's flag set after _apply_pending took it: left
                                # set, every cycle would come back here
                                self._ctl[0] = 0
                                if self._pending:
                                    self._ctl[0] = 1
                            continue
                        if ret == -1:
                            raise HardwareError("a torque command was not finite")
                        if ret == -2:
                            raise HardwareError(f"the simulated robot diverged at t = "
                                                f"{self.hw.t:.4f} s")
                        if ist[C.RT_MISS_FAULT]:
                            miss_fault(k - 1, consecutive)
                        after_cycle(k - 1, int(ist[C.RT_CODE]))
                        if (k - 1) % B == B - 1:
                            flush(B, k - B)
                        continue
                    deadline = t0 + k * T
                    if waited is not None:
                        wake, waited = waited, None
                    else:
                        if realtime:
                            wait(deadline, spin)
                        wake = clock()
                    i = k % B
                    st = self.hw.read_state()
                    y[:] = st.position
                    yd[:] = st.velocity
                    stamp = getattr(st, "stamp", None)
                    if stamp is not None and not flags[0]:
                        stamp_same = stamp_same + 1 if stamp == stamp_last else 0
                        stamp_last = stamp
                        if stamp_same >= policy.stale:
                            flags[0], flags[1] = 1, 5000
                    if pre is not None:
                        r[:], rd[:] = pre[0][k], pre[1][k]
                    else:
                        r[:], rd[:] = (np.asarray(a, float) for a in
                                       self.setpoint(t_loop[k]))
                    if self.ramp is not None:
                        r[:] = [f(x) for f, x in zip(self.ramp, r)]
                    if self._pending:
                        apply_requests(y, r)
                    # a controller stepped in Python is not stepped on a reading the
                    # safety checks will refuse (its state would take the bad sample)
                    if python_rows and not flags[0] and \
                            KN.check_state(y, yd, (guard[0], guard[1], guard[2])) == 0:
                        for j in python_rows:
                            u[j] = self.controllers[j].step(float(r[j]), float(y[j]),
                                                            float(rd[j]), float(yd[j]))
                    code = KN.guarded_step(ba, r, rd, y, yd, u, guard)
                    KN.log_row((LT, LR, LQ, LQD, LU, LC, i, t_loop[k]), y, yd, u, r,
                               codes, flags[0] != 0)
                    # the row is logged before the command goes out
                    self.hw.write_command(u)
                    if flags[1] == 5000 and fault is None:
                        code = 5000
                    done = k + 1
                    if i == B - 1:
                        flush(B, k - B + 1)
                    end = clock()
                    cyc[k] = end - wake
                    late[k] = wake - deadline if realtime else 0.0
                    if realtime and end > deadline + T:
                        missed += 1
                        consecutive += 1
                        if policy.misses and consecutive >= policy.misses and not flags[0]:
                            flags[0], flags[1] = 1, 4000
                            miss_fault(k, consecutive)
                    else:
                        consecutive = 0
                    after_cycle(k, code)
                    k += 1
                if sig.stop and reason == "done":
                    reason, interrupted = sig.stop, True
            except KeyboardInterrupt:
                interrupted, reason = True, "interrupt"
            finally:
                realtime_mod.restore(rt)
                if gc_was:
                    gc.enable()
                self.t = float((k0 + done) * T)
                unpack(bank, self.controllers, u)
                m = done % B
                if m:                                     # the last, partial block
                    flush(m, done - m)
                if stream is not None:
                    stream.close()
                self.last_log = None if keep is None else \
                    {"t": t_loop[:done], **{key: v[:done] for key, v in keep.items()}}
                files = ()
                if stream is not None:
                    files = tuple(str(p) for p in stream.finish(controller_codes()))
                if fault is not None and self.log is not None:
                    fault_log = self.log.with_name(self.log.name + ".fault.json")
                    _write_fault(fault_log, fault, names)
                    files = files + (str(fault_log),)
        if fault is not None and reason == "done":
            reason = "safety"
        return LoopReport(cycles=done, missed=missed, period=T,
                          cycle_time=_percentiles(cyc[:done]),
                          lateness=_percentiles(late[:done]), log_files=files,
                          interrupted=interrupted, changes_applied=applied, stop_reason=reason,
                          extra={"signals": sig.count, "realtime": rt,
                                 "compiled_cycle": fast is not None},
                          fault=fault)

    @staticmethod
    def _fault_detail(code, y, yd, guard) -> str:
        kind, j = code // 1000, code % 1000
        lo, hi, vmax = guard[0], guard[1], guard[2]
        if kind == 1:
            return f"q = {y[j]!r}, q' = {yd[j]!r}"
        if kind == 2:
            return f"q = {y[j]:.6g} outside [{lo[j]:.6g}, {hi[j]:.6g}]"
        if kind == 3:
            return f"|q'| = {abs(yd[j]):.6g} above {vmax[j]:.6g}"
        return ""


def _write_fault(path, fault, names):
    import json

    from .._io import atomic_write_text
    atomic_write_text(path, json.dumps({"fault": fault.as_dict(),
                                        "text": fault.text(names)}, indent=1) + "\n")
