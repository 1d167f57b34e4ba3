"""`twodof reproduce`: the dissertation's tables and figures recomputed into a report."""

from __future__ import annotations

import sys

ABOUT = {
    "reproduce": (
        "Recompute the dissertation's tables and figures and write the report "
        '(index.html): every printed value beside ours with the digit comparison, every '
        'claim of the text with its evidence class and numbers.'),
}

def add(sub, command):
    """Register `reproduce` in the subcommands `sub`."""
    r = command(sub, "reproduce", ABOUT,
                       help="recompute the dissertation's tables and figures into a report")
    r.add_argument("--out", default="report", help="output directory")
    r.set_defaults(func=cmd_reproduce)


def cmd_reproduce(args):
    from ..report import build

    def progress(i, n, title, elapsed):
        print(f"[{i}/{n}] {title} ({elapsed:.1f} s)", file=sys.stderr, flush=True)
    path = build(args.out, progress=progress)
    print(path)
    return 0
