"""Real-time set-up of the loop's thread, as far as the OS permits it, and the wait.

:func:`setup` asks for SCHED_FIFO at a priority (``--rt-priority``), pins the
thread to a CPU (``--cpu``), locks the process's memory (mlockall, so no page
fault in the cycle) — each one that the OS refuses is a one-line warning, not a
failure — and :func:`restore` undoes them when the loop ends. The garbage
collector is off in the cycle (the loop does it). :func:`wait_until` sleeps on an
absolute deadline of CLOCK_MONOTONIC (clock_nanosleep with TIMER_ABSTIME, the call
cyclictest makes) until `spin` s before it, then spins: the sleep cannot drift and
the spin absorbs the wake-up latency of the last stretch.

Written with ctypes over libc because neither the standard library nor any package
here offers an absolute clock_nanosleep or mlockall (os has sched_setscheduler and
sched_setaffinity, used as they are).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys
import time
from dataclasses import dataclass, field

from ..errors import TwoDOFError

__all__ = ["RealtimeSetup", "RealtimeError", "validate", "setup", "restore", "wait_until", "now"]


class RealtimeError(TwoDOFError, ValueError):
    """A real-time request that cannot be right (a priority out of range, a CPU this
    process may not use)."""

_CLOCK_MONOTONIC = 1
_TIMER_ABSTIME = 1
_MCL_CURRENT, _MCL_FUTURE = 1, 2


class _Timespec(ctypes.Structure):
    _fields_ = [("tv_sec", ctypes.c_long), ("tv_nsec", ctypes.c_long)]


def _libc():
    try:
        lib = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6", use_errno=True)
        lib.clock_nanosleep.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.POINTER(_Timespec),
                                        ctypes.POINTER(_Timespec)]
        return lib
    except (OSError, AttributeError):
        return None


_LIBC = _libc() if sys.platform.startswith("linux") else None
_TS = _Timespec()
_TS_P = ctypes.pointer(_TS)


def now() -> float:
    """CLOCK_MONOTONIC in s (the clock every deadline is on)."""
    return time.clock_gettime(time.CLOCK_MONOTONIC) if _LIBC is not None else \
        time.perf_counter()


def wait_until(deadline: float, spin: float = 3e-4) -> None:
    """Sleep until `spin` s before `deadline` (CLOCK_MONOTONIC, s), then spin to it.

    On Linux the sleep is clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) on the
    absolute time deadline − spin; elsewhere (or without libc) ``time.sleep`` of what
    remains. Returns at once, without sleeping, for a deadline already past.

    Parameters
    ----------
    deadline : float
        The absolute time to return at, s on the clock of :func:`now`.
    spin : float
        s before `deadline` at which the sleep ends and the busy wait begins.
    """
    s = deadline - spin
    if _LIBC is not None:
        if s > now():
            sec = int(s)
            _TS.tv_sec, _TS.tv_nsec = sec, int((s - sec) * 1e9)
            _LIBC.clock_nanosleep(_CLOCK_MONOTONIC, _TIMER_ABSTIME, _TS_P, None)
    else:                                        # pragma: no cover - not Linux
        rem = s - now()
        if rem > 0:
            time.sleep(rem)
    while now() < deadline:
        pass


@dataclass
class RealtimeSetup:
    """What the set-up got: each field is what holds, `warnings` what the OS refused.

    Made by :func:`setup` (a default one, all fields empty, for a run that is not real
    time); handed to a loop's ``on_start`` callback and kept in the run's report.

    Attributes
    ----------
    priority : int or None
        The SCHED_FIFO priority the thread runs at; None: the normal scheduler.
    cpu : int or None
        The CPU the thread is pinned to; None: not pinned.
    locked : bool
        Whether mlockall(MCL_CURRENT | MCL_FUTURE) succeeded.
    warnings : list of str
        One line per request the OS refused, saying what is needed for it.
    """

    priority: int | None = None          #: SCHED_FIFO priority, None: the normal scheduler
    cpu: int | None = None               #: the CPU the loop thread is pinned to
    locked: bool = False                 #: mlockall(MCL_CURRENT | MCL_FUTURE) succeeded
    warnings: list = field(default_factory=list)
    _saved: tuple = field(default=None, repr=False)

    def text(self) -> str:
        """One line for the start of a run.

        Returns
        -------
        str
            The scheduling, the CPU, the memory lock, and the fixed parts of the set-up
            (the collector off in the cycle, the absolute sleep and its spin).
        """
        sched = f"SCHED_FIFO {self.priority}" if self.priority is not None else \
            "normal scheduling (SCHED_OTHER)"
        where = f" on CPU {self.cpu}" if self.cpu is not None else ""
        mem = ", memory locked" if self.locked else ", memory not locked"
        return (f"{sched}{where}{mem}, GC off in the cycle, clock_nanosleep(TIMER_ABSTIME) "
                "+ spin (0.3 ms, at most T/4)")


def validate(priority: int | None = None, cpu: int | None = None, cli: bool = False) -> None:
    """Raise RealtimeError for a request that cannot be right, before anything is set up
    (a run checks this before it opens its log); the message names the parameter as
    ControlLoop.run takes it, or with `cli`, as `twodof run`'s option.

    A request the OS may refuse for want of privilege is not an error here (it is a
    warning of :func:`setup`).

    Parameters
    ----------
    priority : int, optional
        SCHED_FIFO priority: an int in the OS's range for SCHED_FIFO (1..99 on Linux;
        1..99 assumed elsewhere).
    cpu : int, optional
        A CPU this process may run on (its affinity set; not checked where the OS has
        no ``sched_getaffinity``).
    cli : bool
        Name the options ``--rt-priority`` and ``--cpu`` in the message.

    Raises
    ------
    RealtimeError
        A priority that is not an int in range, or a CPU outside the process's
        affinity set.
    """
    p_name, c_name = ("--rt-priority", "--cpu") if cli else ("rt_priority", "cpu =")
    linux = sys.platform.startswith("linux")
    if priority is not None:
        lo, hi = (os.sched_get_priority_min(os.SCHED_FIFO), os.sched_get_priority_max(
            os.SCHED_FIFO)) if linux else (1, 99)
        if isinstance(priority, bool) or not isinstance(priority, int) or \
                not lo <= priority <= hi:
            raise RealtimeError(f"{p_name} must be {lo}..{hi}, got {priority}")
    if cpu is not None and hasattr(os, "sched_getaffinity"):
        cpus = os.sched_getaffinity(0)
        if cpu not in cpus:
            raise RealtimeError(f"{c_name} {cpu}: this process may run on CPUs "
                                f"{', '.join(map(str, sorted(cpus)))}")


def setup(priority: int | None = None, cpu: int | None = None, lock: bool = True
          ) -> RealtimeSetup:
    """Set the calling thread up for the loop (Linux; elsewhere every request is a
    warning). A refused privilege is a warning in the result, not an error.

    What it changes is saved in the result, for :func:`restore`.

    Parameters
    ----------
    priority : int, optional
        SCHED_FIFO priority of the calling thread (sched_setscheduler); None: the
        scheduler is left as it is.
    cpu : int, optional
        The CPU to pin the calling thread to (sched_setaffinity); None: not pinned.
    lock : bool
        Lock the process's memory, present and future (mlockall).

    Returns
    -------
    RealtimeSetup
        What holds, and a warning per refused request.

    Raises
    ------
    RealtimeError
        What :func:`validate` refuses, before anything is changed.
    """
    validate(priority, cpu)
    rt = RealtimeSetup()
    saved_sched = saved_aff = None
    if priority is not None:
        try:
            saved_sched = (os.sched_getscheduler(0), os.sched_getparam(0).sched_priority)
            os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
            rt.priority = priority
        except (OSError, AttributeError) as e:
            saved_sched = None
            rt.warnings.append(f"SCHED_FIFO {priority} refused ({_why(e)}): running with "
                               "normal scheduling (needs root or CAP_SYS_NICE, e.g. "
                               "`sudo setcap cap_sys_nice+ep` on the interpreter, or rtprio "
                               "in /etc/security/limits.conf)")
    if cpu is not None:
        try:
            saved_aff = os.sched_getaffinity(0)
            os.sched_setaffinity(0, {cpu})
            rt.cpu = cpu
        except (OSError, AttributeError) as e:
            saved_aff = None
            rt.warnings.append(f"pinning to CPU {cpu} refused ({_why(e)})")
    if lock:
        if _LIBC is None:
            rt.warnings.append("memory not locked: mlockall is Linux only here")
        elif _LIBC.mlockall(_MCL_CURRENT | _MCL_FUTURE) == 0:
            rt.locked = True
        else:
            err = ctypes.get_errno()
            rt.warnings.append(f"memory not locked (mlockall: {os.strerror(err)}; raise "
                               "`ulimit -l` or give CAP_IPC_LOCK)")
    rt._saved = (saved_sched, saved_aff)
    return rt


def restore(rt: RealtimeSetup) -> None:
    """Undo :func:`setup`: the scheduler, the affinity and the memory lock as they were.

    Only what `rt`'s set-up changed is undone (nothing for a default RealtimeSetup); an
    OS error while undoing is ignored.

    Parameters
    ----------
    rt : RealtimeSetup
        What :func:`setup` returned, in the thread that called it.
    """
    saved_sched, saved_aff = rt._saved or (None, None)
    if saved_sched is not None:
        try:
            os.sched_setscheduler(0, saved_sched[0], os.sched_param(saved_sched[1]))
        except OSError:
            pass
    if saved_aff is not None:
        try:
            os.sched_setaffinity(0, saved_aff)
        except OSError:
            pass
    if rt.locked and _LIBC is not None:
        _LIBC.munlockall()


def _why(e) -> str:
    return os.strerror(e.errno) if getattr(e, "errno", None) else str(e)
