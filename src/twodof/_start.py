"""The program's entry point: SIGINT and SIGTERM are held from its first line.

Python turns SIGINT into a KeyboardInterrupt at any bytecode, inside an import too, so
one that lands while the command line's modules load would print a traceback (and an
import of a compiled extension cut half-way can crash the interpreter at exit). The
program's first act is therefore to hold both signals; :func:`twodof.cli.main` honours a
held one as soon as its imports are done: one line, exit 130 or 143.

Standard library only, and nothing else runs before :func:`hold`.
"""

from __future__ import annotations

import signal

__all__ = ["main", "hold", "release"]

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


def main() -> int:
    """The ``twodof`` console script."""
    hold()
    from .cli import main as cli_main
    return cli_main()
