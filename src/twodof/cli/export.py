"""`twodof export`: C code of a digital controller file."""

from __future__ import annotations

from ._common import add_doc

ABOUT = {
    "export": (
        'Generate C code (a .h and a .c) of a digital controller file: its difference '
        'equations in the form (B.3) or direct, with the coefficients as saved.'),
}


@add_doc
def add(sub, command):
    """Register `export` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_export``, is set as the parsed options' ``func``.

    Parameters
    ----------
    %(add_parameters)s
    """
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
    """Run `twodof export`: C code (a .h and a .c) of a digital controller file.

    :func:`twodof.export.export_c` with the file's controller; prints each path written.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: ``file`` (a digital controller file), ``lang`` ("c"),
        ``out`` (the output folder), ``prefix`` (the C identifiers' prefix), ``form``
        ("B.3": the two filters w = (q/k) r and x = (h/k) y; "direct": k u = q r − h y).

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    ControllerFileError
        The file cannot be read or fails a check.
    ExportError
        Not a digital controller, a prefix that is not a C identifier, or a kind without
        C code.
    OutputError
        A target that is not a regular file, or a file there that twodof did not write.

    References
    ----------
    Bisso (1999), appendix C, (B.3).
    """
    from ..ctrlfile import load_controller
    from ..export import export_c
    dc = load_controller(args.file)
    paths = export_c(dc, args.out, prefix=args.prefix, form=args.form)
    for p in paths:
        print(p)
    return 0
