"""The design page's server (twodof.tune.server) as a client meets it: `twodof tune` in a
subprocess, spoken to over HTTP, Bokeh's WebSocket (tests/tune_client.py) and, for the
pages that must keep working, headless Chromium. Every test waits on what the server says
or does; timeouts only guard against a hang."""

import re
import signal
import subprocess
import sys
import threading
import urllib.error
import urllib.request

import pytest

pytest.importorskip("bokeh", reason="the design page needs Bokeh")


class Served:
    """`twodof tune` (or a script around it) in a subprocess, its log in a file."""

    def __init__(self, tmp_path, *args, script=None):
        self.work = tmp_path / "work"
        self.work.mkdir(exist_ok=True)
        self.log_path = tmp_path / "server.err"
        cmd = [sys.executable, str(script)] if script else [sys.executable, "-m", "twodof.cli"]
        self.p = subprocess.Popen(cmd + ["tune", "--no-browser", "--port", "0", "--dir",
                                         str(self.work), *args],
                                  stdout=subprocess.PIPE, stderr=open(self.log_path, "w"),
                                  text=True)
        line = self.p.stdout.readline()
        m = re.search(r"(http://\S+/)", line)
        if not m:
            self.p.kill()
            pytest.fail(f"no URL from twodof tune: {line!r} {self.log()!r}")
        self.url = m.group(1)
        self.port = int(re.search(r":(\d+)/", self.url).group(1))

    def log(self) -> str:
        return self.log_path.read_text()

    def get(self, path="", host=None, timeout=60):
        """(status, body) of a GET."""
        req = urllib.request.Request(self.url + path, headers={"Host": host} if host else {})
        try:
            with urllib.request.urlopen(req, timeout=timeout) as r:
                return r.status, r.read().decode()
        except urllib.error.HTTPError as e:
            return e.code, e.read().decode()

    def stop(self):
        if self.p.poll() is None:
            self.p.terminate()
            self.p.wait(30)
        assert "Traceback" not in self.log(), self.log()


@pytest.fixture
def served(tmp_path):
    made = []

    def start(*args, script=None):
        made.append(Served(tmp_path, *args, script=script))
        return made[-1]
    yield start
    for s in made:
        s.stop()


# ------------------------------------------------------------------ SIGTERM

SLOW_BUILD = '''
import sys, time
import twodof.tune.model as M
real = M.evaluate

def evaluate(inp):
    # the first evaluation is part of building a page: say so, then take an hour
    print("twodof-test: building a page", file=sys.stderr, flush=True)
    time.sleep(3600)
    return real(inp)
M.evaluate = evaluate
from twodof.cli import main
sys.exit(main(sys.argv[1:]))
'''


@pytest.mark.slow
def test_sigterm_while_a_page_is_built_stops_the_server_with_143(tmp_path):
    script = tmp_path / "slow_build.py"
    script.write_text(SLOW_BUILD)
    p = subprocess.Popen([sys.executable, str(script), "tune", "--no-browser", "--port", "0",
                          "--dir", str(tmp_path)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    url = re.search(r"(http://\S+/)", p.stdout.readline()).group(1)
    threading.Thread(target=lambda: _ignore(urllib.request.urlopen, url, timeout=120),
                     daemon=True).start()
    lines = []
    for line in p.stderr:                      # wait until the page is being built
        lines.append(line)
        if "building a page" in line:
            break
    p.send_signal(signal.SIGTERM)
    # the build would take an hour: only a server that stops inside it ends in time
    _, err = p.communicate(timeout=60)
    err = "".join(lines) + err
    assert p.returncode == 143, err
    assert "Traceback" not in err and err.strip().endswith("twodof: terminated"), err


def _ignore(f, *a, **kw):
    try:
        f(*a, **kw)
    except OSError:
        pass


@pytest.mark.slow
def test_sigterm_between_requests_stops_the_server_with_143(served):
    s = served()
    assert s.get()[0] == 200
    s.p.send_signal(signal.SIGTERM)
    s.p.wait(60)
    assert s.p.returncode == 143
    assert s.log().strip().splitlines()[-1] == "twodof: terminated"


# ------------------------------------------------------------------ Host

def test_a_request_naming_another_host_is_refused(served):
    s = served()
    for host in ("evil.example", f"evil.example:{s.port}", f"127.0.0.1.evil.example:{s.port}",
                 f"localhost:{s.port + 1}", f"[::1]:{s.port}"):
        for path in ("", "ws", "autoload.js", "metadata"):
            status, body = s.get(path, host=host)
            assert status == 403, (host, path, status)
        assert "answers only to" in body and f"127.0.0.1:{s.port}" in body
    for host in (f"127.0.0.1:{s.port}", f"localhost:{s.port}", f"LocalHost:{s.port}"):
        assert s.get(host=host)[0] == 200, host


@pytest.mark.slow
def test_the_host_named_by_host_is_answered(served):
    s = served("--host", "127.0.0.2")
    assert s.url.startswith("http://127.0.0.2:")
    assert s.get(host=f"127.0.0.2:{s.port}")[0] == 200
    assert s.get(host=f"127.0.0.3:{s.port}")[0] == 403


@pytest.mark.slow
def test_a_websocket_from_another_host_gets_no_session(served):
    from tune_client import WSClient
    s = served()
    c = WSClient(s.url)
    from tornado.httpclient import HTTPClientError, HTTPRequest
    from tornado.websocket import websocket_connect

    async def go():
        req = HTTPRequest(s.url.replace("http", "ws") + "ws",
                          headers={"Host": f"evil.example:{s.port}"})
        await websocket_connect(req, subprotocols=["bokeh", c.token])
    with pytest.raises(HTTPClientError, match="403"):
        c.run(go())
    c.close()


# ------------------------------------------------------------------ the session bound

def _burst(s, n):
    """n GETs of the page at once; their (status, body)."""
    out = [None] * n

    def one(i):
        out[i] = s.get(timeout=120)
    ts = [threading.Thread(target=one, args=(i,)) for i in range(n)]
    for t in ts:
        t.start()
    for t in ts:
        t.join()
    return out


@pytest.mark.slow
def test_twenty_requests_at_once_are_counted_exactly_against_the_bound(served):
    """The bound holds pages, not requests: of 20 GETs at once with room for 3, 3 are
    pages and 17 are "busy" (an exact count: the bound is checked just before each page
    is built, with nothing in between that lets another request in)."""
    s = served("--max-sessions", "3")
    got = _burst(s, 20)
    assert sorted(st for st, _ in got) == [200] * 3 + [503] * 17
    assert all("twodof tune is busy" in b for st, b in got if st == 503)


@pytest.mark.slow
def test_past_the_bound_a_page_is_busy_and_the_pages_served_keep_working(served):
    from test_tune_page import ARGS, CHROMIUM, changed, playwright, set_text, shown

    from twodof import analysis as A
    from twodof.design import lqr_2dof
    s = served("--max-sessions", "2")
    with playwright.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        pages = []
        for _ in range(2):
            pg = b.new_page(viewport={"width": 1500, "height": 1800})
            pg.goto(s.url)
            pg.locator("#evaluation").wait_for(timeout=60_000)
            pages.append(pg)
        got = _burst(s, 20)
        assert [st for st, _ in got] == [503] * 20
        assert all("twodof tune is busy: it serves 2 pages at a time" in body for _, body in got)
        # a browser that asks gets the text, and the pages served design on
        extra = b.new_page()
        resp = extra.goto(s.url)
        assert resp.status == 503 and "busy" in extra.content()
        for i, pg in enumerate(pages):
            rho = 10.0 ** (9 + i)
            set_text(pg, "rho", repr(rho))
            assert float(shown(pg, "S_inf")) == A.loop(lqr_2dof([1.0], [1.0, 0.0, 0.0], rho,
                                                                1e4)).S_inf
        # a page closed gives its place back (Bokeh lets it go after UNUSED_SESSION_MS)
        pages[0].close()
        status = 503
        for _ in range(600):
            status = extra.goto(s.url).status
            if status == 200:
                break
            extra.wait_for_timeout(100)
        assert status == 200
        extra.locator("#evaluation").wait_for(timeout=60_000)
        changed(extra, lambda: extra.locator(".tune-baseline select").select_option("pd"))
        b.close()


@pytest.mark.parametrize("kw, message", [
    ({"host": "no.such.host.invalid", "port": 0}, "cannot listen on no.such.host.invalid"),
    ({"port": "5006"}, "--port must be a whole number, got '5006'"),
    ({"max_sessions": 2.5}, "--max-sessions must be 1..1000, got 2.5"),
])
def test_make_server_names_a_bad_host_port_or_bound(tmp_path, kw, message):
    """Library callers get the same one-line TuneServerError as the command line (a bad
    host with port 0 was a bare socket.gaierror; a port given as text a ValueError)."""
    from twodof.tune.server import TuneServerError, make_server
    with pytest.raises(TuneServerError, match=re.escape(message)):
        make_server(workdir=tmp_path, **kw)
