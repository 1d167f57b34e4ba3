"""`twodof reproduce`: the dissertation's tables and figures recomputed into a report."""

from __future__ import annotations

from ._common import add_doc

import sys

ABOUT = {
    "reproduce": (
        "Recompute the dissertation's tables and figures and write the report "
        '(index.html): every printed value beside ours with the digit comparison, every '
        'claim of the text with its evidence class and numbers.'),
}


@add_doc
def add(sub, command):
    """Register `reproduce` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_reproduce``, is set as the parsed options' ``func``.

    Parameters
    ----------
    %(add_parameters)s
    """
    r = command(sub, "reproduce", ABOUT,
                       help="recompute the dissertation's tables and figures into a report")
    r.add_argument("--out", default="report", help="output directory")
    r.set_defaults(func=cmd_reproduce)


def cmd_reproduce(args):
    """Run `twodof reproduce`: the dissertation's tables and figures recomputed into a
    report.

    :func:`twodof.report.build` into ``--out``; a line per section on stderr as it
    starts, and the path of ``index.html`` on stdout.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: ``out``, the report's folder (created).

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    OSError
        The folder or a file in it cannot be written.
    """
    from ..report import build

    def progress(i, n, title, elapsed):
        print(f"[{i}/{n}] {title} ({elapsed:.1f} s)", file=sys.stderr, flush=True)
    path = build(args.out, progress=progress)
    print(path)
    return 0
