"""`twodof tune`: the interactive design page."""

from __future__ import annotations

from ._common import Terminated

ABOUT = {
    "tune": (
        'Serve the interactive design page on this machine and open it in the browser: '
        'plant or robot joint, rho and sigma, poles, |S| |T| |u/r| |L|, margins, '
        'responses, a baseline, simulate, save and load. Ctrl-C stops it.'),
}

def add(sub, command):
    """Register `tune` in the subcommands `sub`."""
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
