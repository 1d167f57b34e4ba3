"""`twodof scenarios`: the shipped experiments."""

from __future__ import annotations

from ._common import add_doc

import sys

ABOUT = {
    "scenarios": (
        'List the shipped experiments (the simulations of chapters 3, 4 and 5), or '
        'print one as TOML to start your own.'),
}


@add_doc
def add(sub, command):
    """Register `scenarios` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_scenarios``, is set as the parsed options' ``func``.

    Parameters
    ----------
    %(add_parameters)s
    """
    sc = command(sub, "scenarios", ABOUT,
                        help="list the shipped experiments, or print one to start your own")
    sc.add_argument("--show", metavar="NAME", default=None,
                    help="print the scenario file NAME (e.g. `twodof scenarios --show "
                         "planar-rigid > mine.toml`, edit, `twodof simulate mine.toml`)")
    sc.set_defaults(func=cmd_scenarios)


def cmd_scenarios(args):
    """Run `twodof scenarios`: list the shipped experiments, or print one as TOML.

    The list has a line per shipped scenario: its name, title, figures and
    controllers (or why it cannot load here, e.g. an arm without the urdf extra).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: ``show``, a shipped scenario's name to print, or None.

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    ScenarioError
        ``--show`` names no shipped scenario.
    """
    from ..sim.scenario import ScenarioError, available, load_scenario, shipped_text
    if args.show:
        if args.show not in available():
            raise ScenarioError(f"no shipped scenario {args.show!r} (has: "
                                f"{', '.join(available())})")
        sys.stdout.write(shipped_text(args.show))
        return 0
    for name in available():
        try:
            scn = load_scenario(name)
        except ScenarioError as e:            # e.g. an arm without the urdf extra
            print(f"{name:<18} (cannot load here: {e})")
            continue
        ctrls = ", ".join(scn.controllers)
        figs = f" (figs. {scn.figures})" if scn.figures else ""
        print(f"{name:<18} {scn.title}{figs} [{ctrls}]")
    return 0
