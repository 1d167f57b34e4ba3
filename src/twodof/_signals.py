"""SIGINT and SIGTERM held while the command line starts (see twodof._start): Python
turns SIGINT into a KeyboardInterrupt at any bytecode, inside an import too, and an
import of a compiled extension cut half-way can crash the interpreter at exit. Held
signals are honoured by :func:`twodof.cli.main` once its imports are done.

Standard library only.
"""

from __future__ import annotations

import signal
import sys

__all__ = ["hold", "release", "held", "ignore_at_exit", "quiet_after_interrupt"]

#: the signals that arrived while held, in order
held: list[int] = []


def _hold(signum, frame):
    held.append(signum)


def hold() -> None:
    """Hold SIGINT and SIGTERM (record them in :data:`held`) until :func:`release`."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, _hold)


def release(on_sigterm) -> int | None:
    """SIGINT back to KeyboardInterrupt, SIGTERM to `on_sigterm`; returns the first signal
    held meanwhile (and forgets them)."""
    signal.signal(signal.SIGINT, signal.default_int_handler)
    signal.signal(signal.SIGTERM, on_sigterm)
    first = held[0] if held else None
    held.clear()
    return first


def ignore_at_exit() -> None:
    """SIGINT and SIGTERM ignored from here to the process's end, once the command's exit
    status is decided: Python's finalization puts back the default action of every signal
    with a Python handler, and a second Ctrl-C landing there would kill the process
    (status -2) instead of letting it exit with its own (130 after the first)."""
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_IGN)


def quiet_after_interrupt(code: int) -> None:
    """After a command stopped by SIGINT or SIGTERM (exit status 130 or 143): what its
    cut-short work left is finalized at exit (llvmlite's objects of a numba compile the
    signal interrupted), and an error in their ``__del__`` printed a traceback after the
    command's one line. Such errors are dropped from here on; any other exit keeps them."""
    if code in (130, 143):
        sys.unraisablehook = _drop


def _drop(unraisable) -> None:
    """sys.unraisablehook that prints nothing."""
