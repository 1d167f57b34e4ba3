"""The program's entry point: SIGINT and SIGTERM are held from its first line.

Python turns SIGINT into a KeyboardInterrupt at any bytecode, inside an import too, so
one that lands while the command line's modules load would print a traceback. The
program's first act is therefore to hold both signals (:mod:`twodof._signals`);
:func:`twodof.cli.main` honours a held one as soon as its imports are done: one line,
exit 130 or 143.

Standard library only, and nothing else runs before the hold.
"""

from __future__ import annotations

from ._signals import hold, ignore_at_exit, quiet_after_interrupt

__all__ = ["main"]


def main() -> int:
    """The ``twodof`` console script."""
    hold()
    from .cli import main as cli_main      # after the hold: a signal in these imports waits
    code = cli_main()
    ignore_at_exit()                # the status is decided: a late signal must not change it
    quiet_after_interrupt(code)
    return code
