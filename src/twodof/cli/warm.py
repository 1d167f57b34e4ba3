"""`twodof warm`: compile ahead the engines of the shipped scenarios (or the ones named)."""

from __future__ import annotations

import sys

from ._common import add_doc, CLIError

ABOUT = {
    "warm": (
        "Compile ahead, in parallel processes, every engine the named scenarios (default: "
        "all shipped ones) need: the simulation engine, the run-time loop's cycle and "
        "the robot's dynamics of each robot kind. A first run of a kind compiles for "
        "10-60 s; after warm it starts at once. Optional: run it once after installing."),
}


@add_doc
def add(sub, command):
    """Register `warm` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_warm``, is set as the parsed options' ``func``.

    Parameters
    ----------
    %(add_parameters)s
    """
    w = command(sub, "warm", ABOUT, help="compile ahead the engines of the shipped scenarios")
    w.add_argument("scenario", nargs="*", help="scenario names or .toml files (default: the "
                                               "shipped scenarios)")
    w.add_argument("--jobs", type=int, default=None,
                   help="processes at a time (default: this machine's CPUs, at most 4)")
    w.set_defaults(func=cmd_warm)


def cmd_warm(args):
    """Compile the engines; one line per scenario done, the total at the end.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options.

    Returns
    -------
    int
        The exit status.
    """
    import time

    from ..sim.scenario import available
    from ..warm import warm
    if args.jobs is not None and args.jobs < 1:
        raise CLIError(f"--jobs must be >= 1, got {args.jobs}")
    names = args.scenario or [n for n in available() if n != "ur5-pick" or _has_urdf()]
    t0 = time.monotonic()

    def said(done, total, name, seconds):
        print(f"warm       [{done}/{total}] {name}: {seconds:.1f} s", file=sys.stderr,
              flush=True)
    out = warm(names, jobs=args.jobs, progress=said)
    print(f"compiled   {len(out)} engines in {time.monotonic() - t0:.1f} s (cached from now "
          "on)")
    return 0


def _has_urdf() -> bool:
    try:
        import pinocchio  # noqa: F401  (optional: the urdf extra)
    except ImportError:
        return False
    return True
