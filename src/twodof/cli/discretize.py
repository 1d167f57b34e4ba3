"""`twodof discretize`: the digital equivalent of a controller file (Table B.1)."""

from __future__ import annotations

from ._common import add_doc, METHODS, _poly_text, _positive

ABOUT = {
    "discretize": (
        'Make the digital equivalent of an analog controller file by a method of Table '
        'B.1 at sampling period T, and write it as a digital controller file (for '
        'export and run).'),
}


@add_doc
def add(sub, command):
    """Register `discretize` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_discretize``, is set as the parsed options' ``func``.

    Parameters
    ----------
    %(add_parameters)s
    """
    z = command(sub, "discretize", ABOUT,
                       help="digital equivalent of a controller file (Table B.1 methods)")
    z.add_argument("file", help="analog controller file (from twodof design --save)")
    z.add_argument("--T", required=True, type=_positive("--T", hi=1e6, unit=" s"),
                   help="sampling period, s")
    z.add_argument("--method", default="tustin", choices=METHODS,
                   help="impulse or step (zoh) invariant, forward or backward difference, "
                        "trapezoidal (tustin), pole-zero matching")
    z.add_argument("--prewarp", type=_positive("--prewarp", unit=" rad/s"),
                   help="Tustin prewarping frequency, rad/s, below pi/T")
    z.add_argument("--out", help="digital controller file (default: FILE-digital.toml)")
    z.set_defaults(func=cmd_discretize)


def cmd_discretize(args):
    """Run `twodof discretize`: the digital equivalent of an analog controller file.

    The file's controller is made digital at sampling period ``--T`` by a method of
    Table B.1 (:func:`twodof.control.digitize.discretize`) and written as a digital
    controller file (default ``FILE-digital.toml`` beside it); h(z), q(z), k(z), T, the
    method and the kind are printed.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: ``file`` (an analog controller file), ``T`` (s), ``method``
        ("impulse", "zoh", "forward", "backward", "tustin" or "matched"), ``prewarp``
        (Tustin's prewarping frequency, rad/s, below π/T), ``out``.

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    ControllerFileError
        The file cannot be read, fails a check, or is already digital.
    DesignError
        An unknown method, or a 2DOF whose sampled-data loop is unstable at that T.
    OutputError
        The output file exists and twodof did not write it, or its folder is missing.

    References
    ----------
    Bisso (1999), appendix B, Table B.1.
    """
    from pathlib import Path

    from ..control.digitize import discretize
    from ..control.kinds import DigitalController
    from ..ctrlfile import ControllerFileError, load_controller, save_controller
    ctrl = load_controller(args.file)
    if isinstance(ctrl, DigitalController):
        raise ControllerFileError(f"{args.file}: already digital (domain z)")
    dc = discretize(ctrl, args.T, args.method, prewarp=args.prewarp)
    out = Path(args.out) if args.out else Path(args.file).with_name(
        Path(args.file).stem + "-digital.toml")
    save_controller(dc, out, user_path=True)
    print(f"h(z) = {_poly_text(dc.h, 'z')}")
    print(f"q(z) = {_poly_text(dc.q, 'z')}")
    print(f"k(z) = {_poly_text(dc.k, 'z')}")
    print(f"T = {dc.T:g} s, method {dc.method}, kind {dc.kind}")
    print(f"saved      {out}")
    return 0
