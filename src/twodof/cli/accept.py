"""`twodof accept`: a hand-edited controller file checked and accepted."""

from __future__ import annotations

ABOUT = {
    "accept": (
        'Check a hand-edited controller file with every check a load runs (schema, the '
        "design identity, the kind's layout) and write its [check] hash anew."),
}

def add(sub, command):
    """Register `accept` in the subcommands `sub`."""
    ac = command(sub, "accept", ABOUT,
                        help="check a hand-edited controller file and re-write its [check]")
    ac.add_argument("file", help="controller file")
    ac.set_defaults(func=cmd_accept)


def cmd_accept(args):
    from ..ctrlfile import accept_edit
    path = accept_edit(args.file)
    print(f"accepted   {path} (checked, and its [check] written anew)")
    return 0
