"""`twodof tune`: the interactive design page."""

from __future__ import annotations

from ._common import add_doc, Terminated

ABOUT = {
    "tune": (
        'Serve the interactive design page on this machine and open it in the browser: '
        'plant or robot joint, rho and sigma, poles, |S| |T| |u/r| |L|, margins, '
        'responses, a baseline, simulate, save and load. Ctrl-C stops it.'),
}


@add_doc
def add(sub, command):
    """Register `tune` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_tune``, is set as the parsed options' ``func``.

    Parameters
    ----------
    %(add_parameters)s
    """
    tu = command(sub, "tune", ABOUT,
                        help="the interactive design page in the browser: plant, rho, sigma, "
                             "loops, responses, save")
    tu.add_argument("--port", type=int, default=5006, help="port (0: any free one)")
    tu.add_argument("--host", default="127.0.0.1",
                    help="address to listen on (another than 127.0.0.1 lets other machines "
                         "design and save files here)")
    tu.add_argument("--no-browser", action="store_true", help="print the URL only")
    tu.add_argument("--max-sessions", type=int, default=8,
                    help="pages served at a time; past it a new one is answered busy (503)")
    tu.add_argument("--dir", default=".", help="folder where the page saves and loads "
                                               "controller files")
    tu.set_defaults(func=cmd_tune)


def cmd_tune(args):
    """Run `twodof tune`: serve the interactive design page until Ctrl-C or SIGTERM.

    :func:`twodof.tune.server.serve`; the browser is opened on the page unless
    ``--no-browser``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: ``port`` (0: any free one), ``host``, ``no_browser``,
        ``max_sessions``, ``dir`` (the folder the page saves and loads controller files
        in).

    Returns
    -------
    int
        The exit status, 0 (``twodof.cli.main`` makes Ctrl-C 130 and SIGTERM 143).

    Raises
    ------
    TuneServerError
        Bokeh missing, ``--dir`` not a directory, or a port or session count out of
        range.
    KeyboardInterrupt
        Ctrl-C stopped the server.
    Terminated
        SIGTERM stopped the server (``twodof.cli._common.Terminated``).
    """
    import gc

    from ..tune import server
    # stopped, the process ends next: Python's last collection of all the pages' objects
    # took 1-4 s on a loaded machine, 0.1 s with them frozen (the OS takes the memory back)
    try:
        server.serve(port=args.port, host=args.host, open_browser=not args.no_browser,
                     workdir=args.dir, max_sessions=args.max_sessions)
    except KeyboardInterrupt:
        gc.freeze()
        raise
    except server.Terminated:
        gc.freeze()
        raise Terminated() from None
    return 0
