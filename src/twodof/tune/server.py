"""Serve the design page: a Bokeh server bound to 127.0.0.1 by default.

Bokeh (not Panel): the page needs widgets, linked plots and a Python callback per
change, which Bokeh's server gives directly; Panel is built on it and would add a
second layer (and ~30 MB) for nothing this page uses.
"""

from __future__ import annotations

import socket
from functools import partial
from pathlib import Path

from ..errors import TwoDOFError

__all__ = ["serve", "TuneServerError"]


class TuneServerError(TwoDOFError, OSError):
    """The page cannot be served (port taken, Bokeh missing)."""


def _free_port(host: str) -> int:
    with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
        s.bind((host, 0))
        return s.getsockname()[1]


def make_server(port: int = 5006, host: str = "127.0.0.1", workdir="."):
    """A started (not yet looping) Bokeh server with the page at '/'; port 0 picks a
    free one. Returns (server, url)."""
    try:
        from bokeh.application import Application
        from bokeh.application.handlers.function import FunctionHandler
        from bokeh.server.server import Server
    except ImportError:
        raise TuneServerError("twodof tune needs Bokeh: pip install 'twodof[tune]'") from None
    from . import page
    workdir = Path(workdir).resolve()
    if not workdir.is_dir():
        raise TuneServerError(f"working folder {workdir} is not a directory")
    port = _free_port(host) if port == 0 else int(port)
    if not 0 < port < 65536:
        raise TuneServerError(f"--port must be 1..65535 or 0 (any free one), got {port}")
    app = Application(FunctionHandler(partial(page.build, workdir=workdir)))
    origins = [f"{host}:{port}", f"localhost:{port}", f"127.0.0.1:{port}"]
    try:
        server = Server({"/": app}, address=host, port=port, allow_websocket_origin=origins,
                        num_procs=1)
    except OSError as e:
        raise TuneServerError(f"cannot listen on {host}:{port}: {e.strerror or e}") from None
    server.start()
    shown = f"[{host}]" if ":" in host else host
    return server, f"http://{shown}:{port}/"


def serve(port: int = 5006, host: str = "127.0.0.1", open_browser: bool = True,
          workdir=".") -> None:
    """Serve until interrupted (Ctrl-C ends it: KeyboardInterrupt reaches the caller)."""
    server, url = make_server(port, host, workdir)
    print(f"twodof tune: {url}  (files are saved under {Path(workdir).resolve()}; "
          "Ctrl-C stops)", flush=True)
    if open_browser:
        server.io_loop.add_callback(server.show, "/")
    try:
        server.io_loop.start()
    finally:
        server.stop()
