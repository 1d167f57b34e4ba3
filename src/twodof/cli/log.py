"""`twodof log convert`: the .csv and .mat of a streamed run log."""

from __future__ import annotations

from ._common import _Parser

ABOUT = {
    "log": (
        'Run logs: make the .csv and .mat of a streamed log (for example of a killed '
        'run).'),
}

def add(sub, command):
    """Register `log` in the subcommands `sub`."""
    lg = command(sub, "log", ABOUT, help="run logs: make the .csv and .mat "
                                                          "of a streamed log")
    lg_sub = lg.add_subparsers(dest="log_command", parser_class=_Parser, metavar="ACTION",
                               required=True)
    cv = lg_sub.add_parser("convert", help="write <log>.csv and <log>.mat from <log>.stream "
                                           "(e.g. of a killed run)")
    cv.add_argument("file", help="the streamed log, <log>.stream")
    cv.set_defaults(func=cmd_log)


def cmd_log(args):
    from ..runtime.log import convert
    for p in convert(args.file):
        print(f"written    {p}")
    return 0
