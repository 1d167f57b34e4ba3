"""`twodof accept`: a hand-edited controller file checked and accepted."""

from __future__ import annotations

from ._common import add_doc

ABOUT = {
    "accept": (
        'Check a hand-edited controller file with every check a load runs (schema, the '
        "design identity, the kind's layout) and write its [check] hash anew."),
}


@add_doc
def add(sub, command):
    """Register `accept` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_accept``, is set as the parsed options' ``func``.

    Parameters
    ----------
    %(add_parameters)s
    """
    ac = command(sub, "accept", ABOUT,
                        help="check a hand-edited controller file and re-write its [check]")
    ac.add_argument("file", help="controller file")
    ac.set_defaults(func=cmd_accept)


def cmd_accept(args):
    """Run `twodof accept`: check a hand-edited controller file and write its [check] anew.

    Every check a load runs is applied (the schema, the design identity, the kind's
    layout) and the design the file claims is computed again; the file is written back
    with its values as edited and a new [check] hash (``twodof.ctrlfile.accept_edit``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: ``file``, the controller file.

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    ControllerFileError
        A check fails; the file is left as it is (``twodof.cli.main`` prints one line and
        exits with status 2).
    """
    from ..ctrlfile import accept_edit
    path = accept_edit(args.file)
    print(f"accepted   {path} (checked, and its [check] written anew)")
    return 0
