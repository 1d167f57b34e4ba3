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
import copy
import gc
import math
import signal
import threading
from pathlib import Path

import numpy as np

from ..control import kernels as KN
from .cycle import load_row, pack, store_row, unpack
from .log import controller_codes
from .safety import SafetyPolicy
from .session import RETURN_EVERY, LoopError, LoopReport, Session, _code  # noqa: F401

__all__ = ["ControlLoop", "LoopReport", "LoopError", "controller_codes"]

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
        The robot: ``read_state()``, ``write_command(u)`` (N m or N) and its
        ``joint_names``; a :class:`~twodof.runtime.hardware.SimulatedRobot` runs the
        cycles compiled.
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
    names : sequence of str, optional
        The joints' names in the log (default the hardware's ``joint_names``).
    keep : bool
        Also keep the log in memory (``last_log``).
    block : int
        Rows per streamed block.

    Raises
    ------
    LoopError
        A rate that is not a finite number > 0, a controller count that is not the
        joint count, a controller without ``step``, ``reset`` and ``T``, a controller
        period other than 1/rate, or a controller on a locked joint.

    References
    ----------
    Bisso (1999), appendix C (Main3.Mod's ``Controller``).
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
        position, set-point and torque.

        Parameters
        ----------
        joint : int
            The joint, 0-based.
        controller : digital controller or None
            With ``step``, ``reset`` and ``T`` = the loop's period (Digital2DOF,
            DigitalPD, DigitalPID); None leaves the joint without command (torque 0).
        bumpless : bool
            Reset the new controller from the position, set-point and torque of the
            cycle that applies it (appendix C), so that the torque does not jump.

        Raises
        ------
        LoopError
            `joint` out of range, a controller without step(), reset() and T, a
            period other than the loop's, or a locked joint.
        """
        self._check_joint(joint)
        self._check_controller(joint, controller)
        self._pending.append(("switch", joint, controller, bumpless))
        self._ctl[0] = 1

    def request_coefficients(self, joint: int, coefficients):
        """New polynomials (or gains, as Coefficients) for joint `joint` at the next cycle,
        checked now against the controller the joint will have by then (order, layout,
        period).

        Applied whole between two samples: a cycle never sees half of them.

        Parameters
        ----------
        joint : int
            The joint, 0-based.
        coefficients : Coefficients
            h(z), q(z), k(z) of (B.2) and T (:class:`twodof.control.digital.Coefficients`),
            of the same order and period as the controller; a PD's or PID's in the
            layout of (B.4) or (B.6).

        Raises
        ------
        LoopError
            `joint` out of range, no controller on it, or coefficients for another
            period.
        DesignError
            Not Coefficients, another order, or not the layout of the controller's kind.
        """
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

        SIGINT and SIGTERM (from the main thread) end the run after the cycle under
        way; the log is finished either way (:class:`~twodof.runtime.session.Session`).

        Parameters
        ----------
        duration : float
            Loop time to run, s: round(duration / T) cycles (at least one).
        realtime : bool
            Wait for each cycle's absolute deadline t0 + k T; False: back to back.
        start_delay : float
            s between the end of the set-up and the first deadline.
        on_start : callable(RealtimeSetup), optional
            Called once, just before the first cycle.
        safety : SafetyPolicy, optional
            Limits, missed deadlines and the safe action for this run.
        rt_priority : int, optional
            SCHED_FIFO priority of the loop thread (1..99 on Linux).
        cpu : int, optional
            The CPU to pin the loop thread to.
        lock_memory : bool
            Lock the process's memory (mlockall) for the run.

        Returns
        -------
        LoopReport
            Cycles run, missed deadlines, cycle-time and wake-up statistics, the log
            files, how the run stopped and the safety fault, if any.

        Raises
        ------
        LoopError
            A duration that is not > 0 or is less than one period, or a set-point of
            the wrong shape.
        RealtimeError
            A priority out of range or a CPU this process may not run on (before the
            log is opened).
        LogError
            One of the log's files exists (a run never overwrites a log), or the log
            cannot be written.
        SafetyError
            A safety policy that cannot be applied (sizes, signs, an unknown action).
        HardwareError
            A torque command that is not finite, or the simulated robot diverged.

        References
        ----------
        Bisso (1999), appendix C.
        """
        lock = (rt_priority, cpu, lock_memory)
        s = Session(self, duration, realtime, safety, lock[:2])
        gc_was = gc.isenabled()
        with _Signals() as sig:
            try:
                s.enter(start_delay, on_start, lock)
                s.cycles(sig)
            except KeyboardInterrupt:
                s.interrupted, s.reason = True, "interrupt"
            finally:
                s.teardown(gc_was)
        return s.report(sig.count)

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
