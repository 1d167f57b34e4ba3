"""`twodof export`: C code of a digital controller file."""

from __future__ import annotations

ABOUT = {
    "export": (
        'Generate C code (a .h and a .c) of a digital controller file: its difference '
        'equations in the form (B.3) or direct, with the coefficients as saved.'),
}

def add(sub, command):
    """Register `export` in the subcommands `sub`."""
    x = command(sub, "export", ABOUT,
                       help="generate C code of a digital controller file")
    x.add_argument("file", help="digital controller file (from twodof discretize)")
    x.add_argument("--lang", default="c", choices=["c"], help="output language")
    x.add_argument("--out", required=True, help="output directory")
    x.add_argument("--prefix", help="C identifier prefix (default twodof_<kind>)")
    x.add_argument("--form", default="B.3", choices=["B.3", "direct"],
                   help="difference equations: two filters w = (q/k) r, x = (h/k) y (B.3), or "
                        "the direct k u = q r - h y")
    x.set_defaults(func=cmd_export)


def cmd_export(args):
    from ..ctrlfile import load_controller
    from ..export import export_c
    dc = load_controller(args.file)
    paths = export_c(dc, args.out, prefix=args.prefix, form=args.form)
    for p in paths:
        print(p)
    return 0
