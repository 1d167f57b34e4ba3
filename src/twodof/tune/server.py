"""Serve the design page: a Bokeh server bound to 127.0.0.1 by default.

Bokeh (not Panel): the page needs widgets, linked plots and a Python callback per
change, which Bokeh's server gives directly; Panel is built on it and would add a
second layer (and ~30 MB) for nothing this page uses.

What the server adds to Bokeh's (anyone who can reach the port can use the page, and a
web page elsewhere can make the browser send requests to it):

- the Host header of every request Bokeh authenticates (the page, its WebSocket, its
  autoload script and metadata) must name the address the server is bound to
  (127.0.0.1:PORT, localhost:PORT, --host:PORT): another name is a DNS-rebinding page,
  refused with 403. Bokeh checks the Origin of a WebSocket (allow_websocket_origin), not
  the Host of a request;
- at most `max_sessions` pages at a time (Bokeh has no bound: every request for the page
  builds one on the server's single loop); past it a request for the page is answered
  "busy", HTTP 503, in a few milliseconds;
- session ids are signed with a key made at start-up, so that a WebSocket cannot open a
  session under an id the server did not give out;
- SIGTERM stops the server at once, even while a page is being built, exit 143.

Bokeh's hook for a per-request decision is its auth provider: its ``get_user_async`` runs
in the request handler's ``prepare()``, right before the page is built, with nothing
between them that yields to the loop, so a burst of requests is counted exactly.
"""

from __future__ import annotations

import secrets
import signal
import socket
import threading
from functools import partial
from pathlib import Path

from ..errors import TwoDOFError

__all__ = ["serve", "make_server", "TuneServerError", "Terminated", "MAX_SESSIONS"]

#: pages served at a time by default (each ~10 MB and one build on the loop, ~0.3 s)
MAX_SESSIONS = 8
#: a page whose browser went away is let go after this long (Bokeh's default is 15 s,
#: checked every 17 s: a closed tab would hold its place in the bound for half a minute)
UNUSED_SESSION_MS = 10_000
CHECK_UNUSED_MS = 1_000


class TuneServerError(TwoDOFError, OSError):
    """The page cannot be served (port taken, Bokeh missing)."""


class Terminated(SystemExit):
    """SIGTERM arrived while serving. A SystemExit, because asyncio lets only SystemExit
    and KeyboardInterrupt out of a task: any other exception raised while a request is
    handled (a page being built) stays in the task, is logged and the server serves on."""

    def __init__(self):
        super().__init__(143)


def _free_port(host: str) -> int:
    try:
        with socket.socket(socket.AF_INET6 if ":" in host else socket.AF_INET) as s:
            s.bind((host, 0))
            return s.getsockname()[1]
    except OSError as e:            # an unknown name, an address not on this machine
        raise TuneServerError(f"cannot listen on {host}: {e.strerror or e}") from None


def allowed_hosts(host: str, port: int) -> list:
    """The Host values (and WebSocket origins) the server answers: the address it is bound
    to, by number or as localhost.

    Parameters
    ----------
    host : str
        The address the server is bound to (an IPv6 one is written in brackets).
    port : int
        Its port.

    Returns
    -------
    list of str
        ``host:port``, ``localhost:port`` and ``127.0.0.1:port``, without repeats.
    """
    shown = f"[{host}]" if ":" in host else host
    return list(dict.fromkeys([f"{shown}:{port}", f"localhost:{port}", f"127.0.0.1:{port}"]))


def _gate(sessions, hosts):
    """Bokeh's auth provider, used as the per-request gate: a request whose Host is not one
    of `hosts` is refused (403), a request for a new page past the bound is answered busy
    (503). Both are written here and finish the request, so Bokeh builds nothing."""
    from bokeh.server.auth_provider import AuthProvider
    from bokeh.server.util import check_allowlist
    from bokeh.server.views.autoload_js_handler import AutoloadJsHandler
    from bokeh.server.views.doc_handler import DocHandler

    from .page import BUSY      # the page (~1 s): serve() loads it after Bokeh's check

    def refuse(handler, status, text):
        handler.set_status(status)
        handler.set_header("Content-Type", "text/plain; charset=utf-8")
        if status == 503:
            handler.set_header("Retry-After", "10")
        handler.finish(text + "\n")
        return "refused"

    async def admit(handler):
        host = handler.request.host.lower()
        if not check_allowlist(host, hosts):
            return refuse(handler, 403, f"twodof tune answers only to {', '.join(hosts)}, "
                                        f"not to the name {host[:100]!r}")
        if isinstance(handler, (DocHandler, AutoloadJsHandler)) and sessions.full:
            return refuse(handler, 503, BUSY.format(limit=sessions.limit))
        return "page"

    class Gate(AuthProvider):
        get_user_async = property(lambda self: admit)
        # never used (admit always returns a user), but Bokeh requires one with a hook
        get_login_url = property(lambda self: lambda handler: "/")

    return Gate()


def make_server(port: int = 5006, host: str = "127.0.0.1", workdir=".",
                max_sessions: int = MAX_SESSIONS):
    """A started (not yet looping) Bokeh server with the page at '/'; port 0 picks a
    free one. Returns (server, url).

    Parameters
    ----------
    port : int, optional
        The TCP port, 1..65535; 0 picks a free one.
    host : str, optional
        The address to listen on; requests must name it (or localhost, 127.0.0.1) in
        their Host header (:func:`allowed_hosts`).
    workdir : path-like, optional
        The working folder of the page's Save and Load; must be a directory.
    max_sessions : int, optional
        The most pages served at a time, 1..1000; past it a page request is answered
        busy (HTTP 503).

    Returns
    -------
    server : bokeh.server.server.Server
        Started, its loop not yet running.
    url : str
        The page's address, ``http://host:port/``.

    Raises
    ------
    TuneServerError
        Bokeh is not installed, `workdir` is not a directory, `max_sessions` or `port`
        is out of range, or the address cannot be listened on.
    """
    try:
        from bokeh.application import Application
        from bokeh.application.handlers.function import FunctionHandler
        from bokeh.server.server import Server
    except ImportError:
        raise TuneServerError("twodof tune needs Bokeh: pip install 'twodof[tune]'") from None
    from . import page          # ~1 s: after Bokeh's check, so its absence is said at once
    workdir = Path(workdir).resolve()
    if not workdir.is_dir():
        raise TuneServerError(f"working folder {workdir} is not a directory")
    if not (isinstance(max_sessions, int) and 1 <= max_sessions <= 1000):
        raise TuneServerError(f"--max-sessions must be 1..1000, got {max_sessions!r}")
    if not isinstance(port, int) or isinstance(port, bool):
        raise TuneServerError(f"--port must be a whole number, got {port!r}")
    port = _free_port(host) if port == 0 else port
    if not 0 < port < 65536:
        raise TuneServerError(f"--port must be 1..65535 or 0 (any free one), got {port}")
    sessions = page.Sessions(max_sessions)
    app = Application(FunctionHandler(partial(page.build, workdir=workdir, sessions=sessions)))
    hosts = allowed_hosts(host, port)
    try:
        server = Server({"/": app}, address=host, port=port, allow_websocket_origin=hosts,
                        num_procs=1, auth_provider=_gate(sessions, hosts),
                        secret_key=secrets.token_bytes(32), sign_sessions=True,
                        unused_session_lifetime_milliseconds=UNUSED_SESSION_MS,
                        check_unused_sessions_milliseconds=CHECK_UNUSED_MS)
    except OSError as e:
        raise TuneServerError(f"cannot listen on {host}:{port}: {e.strerror or e}") from None
    server.start()
    shown = f"[{host}]" if ":" in host else host
    return server, f"http://{shown}:{port}/"


def serve(port: int = 5006, host: str = "127.0.0.1", open_browser: bool = True,
          workdir=".", max_sessions: int = MAX_SESSIONS) -> None:
    """Serve until interrupted: Ctrl-C ends it with KeyboardInterrupt, SIGTERM with
    :class:`Terminated`, both raised to the caller at once, even from inside a page being
    built (a simulation under way is a daemon thread, not waited for).

    Prints the page's address on standard output first. SIGTERM is handled only when
    called from the main thread (the previous handler is restored on the way out).

    Parameters
    ----------
    port : int, optional
        The TCP port, 1..65535; 0 picks a free one.
    host : str, optional
        The address to listen on.
    open_browser : bool, optional
        Open the page in the default browser once the server runs.
    workdir : path-like, optional
        The working folder of the page's Save and Load.
    max_sessions : int, optional
        The most pages served at a time, 1..1000.

    Raises
    ------
    TuneServerError
        As :func:`make_server`.
    KeyboardInterrupt
        Ctrl-C.
    Terminated
        SIGTERM (a SystemExit of status 143).
    """
    server, url = make_server(port, host, workdir, max_sessions)
    print(f"twodof tune: {url}  (files are saved under {Path(workdir).resolve()}; "
          "Ctrl-C stops)", flush=True)
    if open_browser:
        server.io_loop.add_callback(server.show, "/")

    def on_term(signum, frame):
        raise Terminated()
    old = None
    if threading.current_thread() is threading.main_thread():
        old = signal.signal(signal.SIGTERM, on_term)
    try:
        server.io_loop.start()
    finally:
        if old is not None:
            signal.signal(signal.SIGTERM, old)
        server.stop()
