"""`twodof robots`: the robots twodof ships."""

from __future__ import annotations

from ._common import add_doc

ABOUT = {
    "robots": (
        "List the robots twodof ships (the dissertation's planar and SCARA arms, and "
        "arms from example-robot-data's URDFs), or print a shipped arm's URDF path to "
        'copy and edit.'),
}


@add_doc
def add(sub, command):
    """Register `robots` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_robots``, is set as the parsed options' ``func``.

    Parameters
    ----------
    %(add_parameters)s
    """
    rb = command(sub, "robots", ABOUT,
                        help="list the robots twodof ships, or print a shipped arm's URDF path")
    rb.add_argument("--path", metavar="ARM", default=None,
                    help="print the URDF file of a shipped arm (e.g. ur5), to copy and edit")
    rb.set_defaults(func=cmd_robots)


def cmd_robots(args):
    """Run `twodof robots`: list the shipped robots, or print a shipped arm's URDF path.

    Without ``--path``, one line per robot of :func:`twodof.robots.available`: an arm
    from example-robot-data's URDFs with its source, or a robot with its joints.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: ``path``, a shipped arm's name (e.g. "ur5"), or None.

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    RobotError
        ``--path`` names no shipped arm, or example-robot-data lacks its file.
    """
    from .. import robots
    if args.path:
        from ..robots.urdf import shipped_path
        print(shipped_path(args.path))
        return 0
    for name in robots.available():
        if name in robots.ARMS:
            print(f"{name:<18} arm from example-robot-data's URDF ({robots.ARMS[name][0]})")
        else:
            r = robots.load(name, "nominal")
            print(f"{name:<18} {r.n} joints ({', '.join(r.joint_names)}), "
                  f"{getattr(r, 'rigid', r).source or 'twodof'}")
    return 0
