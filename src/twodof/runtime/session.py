"""One run of the fixed-rate loop (:meth:`twodof.runtime.ControlLoop.run`), in its named
phases: the set-up (set-points, controller bank, log, buffers, the compiled cycle's
arguments), the real-time entry (compile, SCHED_FIFO and friends, the start time), the
cycles (compiled blocks without the GIL, or one cycle at a time in Python), the safety
policy's faults, and the teardown (real-time set-up undone, the log finished, the
fault record written). The state of a run is this object's; the loop keeps only what
outlives a run (its time, controllers, pending requests).
"""

from __future__ import annotations

import gc
import json
import math
from dataclasses import dataclass, field

import numpy as np

from .._io import atomic_write_text
from ..control import kernels as KN
from . import realtime as realtime_mod
from . import rt_layout as C
from .cycle import pack, unpack
from .hardware import HardwareError
from .log import StreamLog, controller_codes
from ..errors import TwoDOFError
from .safety import REASONS, Fault, SafetyPolicy

__all__ = ["Session", "LoopReport", "LoopError", "RETURN_EVERY"]

#: the compiled loop returns to Python at least this often (s; at least once a cycle):
#: how long a signal (Ctrl-C, SIGTERM) may wait for the loop to see it
RETURN_EVERY = 0.1


class LoopError(TwoDOFError, ValueError):
    """A bad loop set-up or request."""


def _code(c) -> int:
    return 0 if c is None else controller_codes().get(getattr(c, "kind", "none"), 0)


@dataclass(frozen=True)
class LoopReport:
    """What a run did: cycles, missed deadlines, cycle-time and wake-up statistics (s).

    Attributes
    ----------
    cycles : int
        Cycles run (each one's row is in the log).
    missed : int
        Missed deadlines: cycles whose work ended after the next deadline.
    period : float
        The loop's period T, s.
    cycle_time : dict
        Percentiles of the work per cycle, s: "p50", "p90", "p99", "p99.9", "max",
        "mean" (empty for no cycle).
    lateness : dict
        The same of the wake-up time after the deadline, s.
    log_files : tuple of str
        The files written: the .csv and .mat made from the stream (which is then
        removed), and ``<log>.fault.json`` after a safety fault; () without a log.
    interrupted : bool
        A signal or KeyboardInterrupt stopped the run.
    changes_applied : int
        Requested switches and coefficient changes applied.
    stop_reason : str
        "done", "SIGINT", "SIGTERM", "interrupt" or "safety".
    extra : dict
        "signals" (the count of signals received), "realtime" (the RealtimeSetup with
        its warnings), "compiled_cycle" (whether the cycles ran compiled).
    fault : Fault or None
        The :class:`~twodof.runtime.safety.Fault` that stopped the controllers.
    """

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
        """Missed deadlines per cycle run (0 for no cycle)."""
        return self.missed / self.cycles if self.cycles else 0.0


def _percentiles(x) -> dict:
    x = np.asarray(x)
    if x.size == 0:
        return {}
    return {f"p{p:g}": float(np.percentile(x, p)) for p in (50, 90, 99, 99.9)} | {
        "max": float(x.max()), "mean": float(x.mean())}


class Session:
    """The state of one run of `loop` for N cycles (see the module docstring).

    Made by :meth:`twodof.runtime.loop.ControlLoop.run`: the set-up happens here (the
    set-points of every cycle, the controller bank, the log opened, the buffers and
    the compiled cycle's arguments), then ``enter``, ``cycles``, ``teardown`` and
    ``report``.

    Parameters
    ----------
    loop : ControlLoop
        The loop (its hardware, controllers, set-point, log path, pending requests and
        loop time).
    duration : float
        Loop time to run, s: N = round(duration / T) cycles.
    realtime : bool
        Wait for the deadlines, or run back to back.
    safety : SafetyPolicy or None
        The run's policy; None: a state that is not finite stops the controllers (zero
        torque), missed deadlines only counted.
    lock : (int or None, int or None)
        The real-time requests (rt_priority, cpu), checked before the log is opened.

    Raises
    ------
    LoopError
        A duration not > 0 or under one period, or a set-point of the wrong shape.
    RealtimeError
        A priority or CPU that cannot be right.
    SafetyError
        A policy that cannot be applied to these joints.
    LogError
        A file of the log exists, or it cannot be written.
    """

    def __init__(self, loop, duration, realtime, safety, lock):
        if not (isinstance(duration, (int, float)) and math.isfinite(duration) and duration > 0):
            raise LoopError(f"duration must be > 0 (s), got {duration!r}")
        self.loop, self.realtime = loop, realtime
        self.N = N = int(round(duration / loop.T))
        if N < 1:
            raise LoopError(f"duration {duration} s is less than one period {loop.T} s")
        self.policy = safety if safety is not None else SafetyPolicy(misses=0, action="zero")
        self.n, self.T, self.B = n, T, B = loop.n, loop.T, loop.block
        self.guard = self.policy.guard(n)
        realtime_mod.validate(*lock)                      # before the log is opened
        self.flags = self.guard[7]
        self.k0 = int(round(loop.t / T))
        self.t_loop = (self.k0 + np.arange(N)) * T
        self.pre = self._setpoints()
        self.names = list(loop.names or loop.hw.joint_names)
        self.bank = pack(loop.controllers, T)
        self.ba = self.bank.arrays()
        self.python_rows = [j for j in range(n) if self.bank.kind[j] == KN.PYTHON]
        self.fast = None
        if self.pre is not None and loop.ramp is None and not self.python_rows:
            io = getattr(loop.hw, "compiled_cycle", None)
            self.fast = io() if io is not None else None
        self.stream = StreamLog(loop.log, self.names, T, B, controllers=loop.design).open() \
            if loop.log is not None else None
        self.codes = np.array([_code(c) for c in loop.controllers], np.int64)
        self._buffers()
        self._compiled_args()

    # ------------------------------------------------------------------ set-up
    def _setpoints(self):
        """(r, r') of every cycle, precomputed from a reference (None: a callable)."""
        sp = self.loop.setpoint
        if not hasattr(sp, "evaluate"):
            return None
        r_all, rd_all, _ = sp.evaluate(self.t_loop)
        pre = (np.ascontiguousarray(r_all, float), np.ascontiguousarray(rd_all, float))
        for name, a in zip(("r", "r'"), pre):
            if a.shape != (self.N, self.n):     # the compiled loop indexes them unchecked
                raise LoopError(f"the set-point's {name} has shape {a.shape} for {self.N} "
                                f"cycles of {self.n} joints, not ({self.N}, {self.n})")
        return pre

    def _buffers(self):
        """The log block, the in-memory log, the cycle statistics and the counters."""
        N, n, B = self.N, self.n, self.B
        self.keep = {k: np.full((N, n), np.nan) for k in ("r", "q", "qd", "u")} \
            if self.loop.keep else None
        if self.keep is not None:
            self.keep["controller"] = np.zeros((N, n), np.int8)
        self.LT = np.zeros(B)
        self.LR, self.LQ, self.LQD, self.LU = (np.zeros((B, n)) for _ in range(4))
        self.LC = np.zeros((B, n), np.int64)
        self.cyc, self.late = np.zeros(N), np.zeros(N)
        self.missed = self.applied = self.done = self.consecutive = 0
        self.interrupted, self.reason = False, "done"
        self.fault = self.pending_fault = None
        self.end_k = N
        self.u = self.loop._u
        self.y, self.yd, self.r, self.rd = (np.zeros(n) for _ in range(4))
        self.stamp_last, self.stamp_same = None, 0
        self.rt = realtime_mod.RealtimeSetup()
        self.files = ()
        # the spin absorbs the last stretch of wake-up latency; at most a quarter period,
        # so that a SCHED_FIFO loop leaves the CPU most of each period (the kernel
        # throttles real-time tasks that use more than sched_rt_runtime_us, 95 % default)
        self.spin = min(3e-4, 0.25 * self.T)

    def _compiled_args(self):
        """The compiled cycle's arguments (rt_block, runtime/rt_core.py), made once."""
        self.ts = np.zeros(2, np.int64)
        self.ist = ist = np.zeros(C.NI, np.int64)
        self.fst = fst = np.zeros(C.NF)
        self.bio = None
        if self.fast is not None:
            hw = self.loop.hw
            self.bio = (self.pre, self.u, self.y, self.yd, self.guard, self._log_block(),
                        self.codes, self.t_loop, self.cyc, self.late, self.ts, self.loop._ctl)
            ist[C.RT_B], ist[C.RT_NSTEPS] = self.B, getattr(hw, "substeps", 1)
            ist[C.RT_MISSES], ist[C.RT_REALTIME] = self.policy.misses, bool(self.realtime)
            fst[C.RT_T], fst[C.RT_SPIN] = self.T, self.spin
            fst[C.RT_DT] = getattr(hw, "period", self.T) / ist[C.RT_NSTEPS]
        # back in Python at least every RETURN_EVERY s, for signals (Python runs its
        # handlers only between two bytecodes of the main thread); each return costs some
        # tens of us between two cycles, and fewer returns measured fewer missed deadlines
        self.chunk = max(1, int(RETURN_EVERY / self.T))

    def _log_block(self) -> tuple:
        return (self.LT, self.LR, self.LQ, self.LQD, self.LU, self.LC)

    # ------------------------------------------------------------------ real-time entry
    def enter(self, start_delay, on_start, lock):
        """Compile (or load) every compiled piece, on copies, before the first deadline and
        before the thread is made real-time; then the real-time set-up, `on_start`, the
        collector off, and the start time t0.

        Parameters
        ----------
        start_delay : float
            s from now to t0, the first deadline.
        on_start : callable(RealtimeSetup) or None
            Called with the real-time set-up once everything is ready.
        lock : (int or None, int or None, bool)
            (rt_priority, cpu, lock_memory) for the real-time set-up (a realtime run
            only); a request the OS refuses is a warning in the set-up.
        """
        self.loop._warm(self.fast, self.ba, (self.pre, self.u, self.y, self.yd, self.guard,
                                             self._log_block(), self.codes),
                        (self.bio, self.ist, self.fst))
        if self.realtime:
            self.rt = realtime_mod.setup(*lock)
        if on_start is not None:
            on_start(self.rt)
        gc.disable()      # no collector pauses inside the loop
        self.t0 = realtime_mod.now() + start_delay
        self.fst[C.RT_T0] = self.t0

    # ------------------------------------------------------------------ cycles
    def cycles(self, sig):
        """Cycle after cycle until the end, a signal, or the end of a safety stop.

        Parameters
        ----------
        sig : object
            The loop's signal catcher: its ``stop`` is None, or the name of the signal
            ("SIGINT", "SIGTERM") that asked the run to stop.

        Raises
        ------
        HardwareError
            A torque command that is not finite, or the simulated robot diverged.
        """
        self.k, self.waited = 0, None     # waited: the wake-up of cycle k, if waited for
        while self.k < self.N:
            if sig.stop:
                self.reason, self.interrupted = sig.stop, True
                break
            if self.k >= self.end_k:
                break
            if self.pending_fault is not None:       # the cycle that applies it
                self.fault, self.pending_fault = self.pending_fault, None
                self.after_cycle(self.k - 1, 0)
            if self.fast is not None:
                self.compiled_block()
            else:
                self.python_cycle()
        if sig.stop and self.reason == "done":
            self.reason, self.interrupted = sig.stop, True

    def compiled_block(self):
        """Cycles without the GIL until a change is asked for, an event is due, a safety
        code, a full log block, the end or `chunk` cycles (rt_block's returns)."""
        loop, ist, fst, k = self.loop, self.ist, self.fst, self.k
        if loop._pending:
            loop._ctl[0] = 1      # a request the flag may have missed
        ist[C.RT_K], ist[C.RT_STOP] = k, min(self.end_k, k + self.chunk)
        ist[C.RT_WAITED] = self.waited is not None
        fst[C.RT_WAKE] = 0.0 if self.waited is None else self.waited
        ret = self.fast.block(self.ba, self.bio, ist, fst)
        self.missed, self.consecutive = int(ist[C.RT_MISSED]), int(ist[C.RT_CONSECUTIVE])
        self.k = k = self.done = int(ist[C.RT_K])
        self.waited = None
        if ret == 1:               # woken for cycle k, not run
            self.waited = float(fst[C.RT_WAKE])
            if loop._pending:
                self.apply_requests(self.fast.position(), self.pre[0][k])
                if self.python_rows:    # a controller the bank cannot step
                    self.fast = None
            else:
                # a request's flag set after _apply_pending took it: left set, every cycle
                # would come back here
                loop._ctl[0] = 0
                if loop._pending:
                    loop._ctl[0] = 1
            return
        if ret == -1:
            raise HardwareError("a torque command was not finite")
        if ret == -2:
            raise HardwareError(f"the simulated robot diverged at t = {loop.hw.t:.4f} s")
        if ist[C.RT_MISS_FAULT]:
            self.miss_fault(k - 1, self.consecutive)
        self.after_cycle(k - 1, int(ist[C.RT_CODE]))
        if (k - 1) % self.B == self.B - 1:
            self.flush(self.B, k - self.B)

    def python_cycle(self):
        """Cycle k in Python: wait, read, the set-point, requests, the controllers, the log
        row, the command; its timing and missed deadline."""
        loop, k, T, flags = self.loop, self.k, self.T, self.flags
        y, yd, r, rd, u = self.y, self.yd, self.r, self.rd, self.u
        deadline = self.t0 + k * T
        if self.waited is not None:
            wake, self.waited = self.waited, None
        else:
            if self.realtime:
                realtime_mod.wait_until(deadline, self.spin)
            wake = realtime_mod.now()
        i = k % self.B
        self._read(y, yd)
        if self.pre is not None:
            r[:], rd[:] = self.pre[0][k], self.pre[1][k]
        else:
            r[:], rd[:] = (np.asarray(a, float) for a in loop.setpoint(self.t_loop[k]))
        if loop.ramp is not None:
            r[:] = [f(x) for f, x in zip(loop.ramp, r)]
        if loop._pending:
            self.apply_requests(y, r)
        # a controller stepped in Python is not stepped on a reading the safety checks
        # will refuse (its state would take the bad sample)
        if self.python_rows and not flags[0] and \
                KN.check_state(y, yd, (self.guard[0], self.guard[1], self.guard[2])) == 0:
            for j in self.python_rows:
                u[j] = loop.controllers[j].step(float(r[j]), float(y[j]), float(rd[j]),
                                                float(yd[j]))
        code = KN.guarded_step(self.ba, r, rd, y, yd, u, self.guard)
        KN.log_row((*self._log_block(), i, self.t_loop[k]), y, yd, u, r, self.codes,
                   flags[0] != 0)
        loop.hw.write_command(u)                 # the row is logged before the command
        if flags[1] == 5000 and self.fault is None:
            code = 5000
        self.done = k + 1
        if i == self.B - 1:
            self.flush(self.B, k - self.B + 1)
        self._timing(k, wake, deadline, realtime_mod.now())
        self.after_cycle(k, code)
        self.k = k + 1

    def _read(self, y, yd):
        """The hardware's state into y, y'; a stamp that stops changing for `stale` cycles
        is a stale-sensor fault (flag 5000)."""
        st = self.loop.hw.read_state()
        y[:] = st.position
        yd[:] = st.velocity
        stamp = getattr(st, "stamp", None)
        flags = self.flags
        if stamp is not None and not flags[0]:
            self.stamp_same = self.stamp_same + 1 if stamp == self.stamp_last else 0
            self.stamp_last = stamp
            if self.stamp_same >= self.policy.stale:
                flags[0], flags[1] = 1, 5000

    def _timing(self, k, wake, deadline, end):
        """Cycle k's compute time, lateness and missed deadline (K in a row: the fault)."""
        self.cyc[k] = end - wake
        self.late[k] = wake - deadline if self.realtime else 0.0
        if self.realtime and end > deadline + self.T:
            self.missed += 1
            self.consecutive += 1
            if self.policy.misses and self.consecutive >= self.policy.misses and \
                    not self.flags[0]:
                self.flags[0], self.flags[1] = 1, 4000
                self.miss_fault(k, self.consecutive)
        else:
            self.consecutive = 0

    # ------------------------------------------------------------------ faults, requests, log
    def after_cycle(self, kk, code):
        """The loop's work after cycle kk: its safety code, the end of a safety stop.

        The first fault is recorded; the run then ends ``hold_time`` s after it (at once
        for the action "stop").

        Parameters
        ----------
        kk : int
            The cycle, an index into this run.
        code : int
            Its safety code: 0 none, else reason × 1000 + joint (the reasons of
            ``twodof.runtime.safety.REASONS``; 4000, 5000 concern the loop).
        """
        policy = self.policy
        if code > 0 and self.fault is None:
            jj = None if code // 1000 in (4, 5) else code % 1000
            self.fault = Fault(REASONS[code // 1000], jj, float(self.t_loop[kk]), kk,
                               policy.action,
                               self.loop._fault_detail(code, self.y, self.yd, self.guard))
        if self.fault is not None and self.end_k == self.N:
            hold = 0 if policy.action == "stop" else int(round(policy.hold_time / self.T))
            self.end_k = min(self.N, self.fault.cycle + 1 + hold)
        elif self.pending_fault is not None and self.end_k == self.N and kk + 1 >= self.N:
            self.pending_fault = None

    def miss_fault(self, kk, count):
        """The K-th missed deadline in a row: the next cycle is safe (flags set), reported
        when that cycle runs (a run that ends first has applied nothing).

        Parameters
        ----------
        kk : int
            The cycle whose deadline was missed K-th in a row.
        count : int
            K, the missed deadlines in a row.
        """
        self.pending_fault = Fault(REASONS[4], None, float(self.t_loop[kk] + self.T), kk + 1,
                                   self.policy.action, f"{count} in a row")

    def apply_requests(self, q, r):
        """The changes requested so far, applied before this cycle.

        A switched controller is reset from these values (bumpless); the bank is packed
        again if a new controller needs a wider one.

        Parameters
        ----------
        q : ndarray, shape (n,)
            The joints' positions this cycle, rad (m).
        r : ndarray, shape (n,)
            The set-points this cycle, rad (m).
        """
        got, self.bank = self.loop._apply_pending(q, r, self.u, self.codes, self.bank)
        self.applied += got
        self.ba = self.bank.arrays()
        self.python_rows = [j for j in range(self.n) if self.bank.kind[j] == KN.PYTHON]

    def flush(self, m, k_first):
        """The log block's first m rows to the stream and the in-memory log.

        Parameters
        ----------
        m : int
            Rows of the block to write (a full block, or the last partial one).
        k_first : int
            The cycle of its first row, an index into this run.
        """
        LT, LR, LQ, LQD, LU, LC = self._log_block()
        if self.stream is not None:
            self.stream.put(LT[:m], LR[:m], LQ[:m], LQD[:m], LU[:m], LC[:m].astype(np.int8))
        if self.keep is not None:
            keep, sl = self.keep, slice(k_first, k_first + m)
            keep["r"][sl], keep["q"][sl], keep["qd"][sl], keep["u"][sl] = \
                LR[:m], LQ[:m], LQD[:m], LU[:m]
            keep["controller"][sl] = LC[:m]

    # ------------------------------------------------------------------ teardown
    def teardown(self, gc_was: bool):
        """Undo the real-time set-up, put the controllers' state back, finish the log (the
        last partial block, the .csv and .mat) and write the fault record.

        Parameters
        ----------
        gc_was : bool
            Whether the garbage collector was enabled before the run (it is enabled
            again if so).
        """
        loop = self.loop
        realtime_mod.restore(self.rt)
        if gc_was:
            gc.enable()
        done = self.done
        loop.t = float((self.k0 + done) * self.T)
        unpack(self.bank, loop.controllers, self.u)
        m = done % self.B
        if m:                                     # the last, partial block
            self.flush(m, done - m)
        if self.stream is not None:
            self.stream.close()
        loop.last_log = None if self.keep is None else \
            {"t": self.t_loop[:done], **{key: v[:done] for key, v in self.keep.items()}}
        if self.stream is not None:
            self.files = tuple(str(p) for p in self.stream.finish(controller_codes()))
        if self.fault is not None and loop.log is not None:
            fault_log = loop.log.with_name(loop.log.name + ".fault.json")
            _write_fault(fault_log, self.fault, self.names)
            self.files = self.files + (str(fault_log),)

    def report(self, signals: int):
        """The run's :class:`LoopReport`; a safety fault makes the stop reason "safety".

        Parameters
        ----------
        signals : int
            The signals received during the run (``extra["signals"]``).

        Returns
        -------
        LoopReport
        """
        if self.fault is not None and self.reason == "done":
            self.reason = "safety"
        done = self.done
        return LoopReport(cycles=done, missed=self.missed, period=self.T,
                          cycle_time=_percentiles(self.cyc[:done]),
                          lateness=_percentiles(self.late[:done]), log_files=self.files,
                          interrupted=self.interrupted, changes_applied=self.applied,
                          stop_reason=self.reason,
                          extra={"signals": signals, "realtime": self.rt,
                                 "compiled_cycle": self.fast is not None},
                          fault=self.fault)


def _write_fault(path, fault, names):
    atomic_write_text(path, json.dumps({"fault": fault.as_dict(),
                                        "text": fault.text(names)}, indent=1) + "\n")
