"""`twodof log convert`: the .csv and .mat of a streamed run log."""

from __future__ import annotations

from ._common import add_doc, _Parser

ABOUT = {
    "log": (
        'Run logs: make the .csv and .mat of a streamed log (for example of a killed '
        'run).'),
}


@add_doc
def add(sub, command):
    """Register `log convert` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_log``, is set as the parsed options' ``func``.

    Parameters
    ----------
    %(add_parameters)s
    """
    lg = command(sub, "log", ABOUT, help="run logs: make the .csv and .mat "
                                                          "of a streamed log")
    lg_sub = lg.add_subparsers(dest="log_command", parser_class=_Parser, metavar="ACTION",
                               required=True)
    cv = lg_sub.add_parser("convert", help="write <log>.csv and <log>.mat from <log>.stream "
                                           "(e.g. of a killed run)")
    cv.add_argument("file", help="the streamed log, <log>.stream")
    cv.set_defaults(func=cmd_log)


def cmd_log(args):
    """Run `twodof log convert`: ``<log>.csv`` and ``<log>.mat`` of a streamed log.

    :func:`twodof.runtime.log.convert`; prints each file written.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: ``file``, the streamed log ``<log>.stream`` (for example of
        a killed run).

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    LogError
        The stream cannot be read, or ``<log>.csv`` or ``<log>.mat`` exists (never
        overwritten).
    """
    from ..runtime.log import convert
    for p in convert(args.file):
        print(f"written    {p}")
    return 0
