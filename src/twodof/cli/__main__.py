"""`python -m twodof.cli`: the command line, SIGINT and SIGTERM held from its first line."""

from twodof import _signals

_signals.hold()

import sys  # noqa: E402

from twodof.cli import main  # noqa: E402

code = main()
_signals.ignore_at_exit()           # the status is decided: a late signal must not change it
_signals.quiet_after_interrupt(code)
sys.exit(code)
