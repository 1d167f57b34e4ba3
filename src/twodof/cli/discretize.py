"""`twodof discretize`: the digital equivalent of a controller file (Table B.1)."""

from __future__ import annotations

from ._common import METHODS, _poly_text, _positive

ABOUT = {
    "discretize": (
        'Make the digital equivalent of an analog controller file by a method of Table '
        'B.1 at sampling period T, and write it as a digital controller file (for '
        'export and run).'),
}

def add(sub, command):
    """Register `discretize` in the subcommands `sub`."""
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
