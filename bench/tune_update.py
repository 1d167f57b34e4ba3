"""Update time of the design page (twodof tune): one ρ change, redesigned and redrawn.

Three numbers per plant, min and median over the rounds:

* server: the page's whole update on the server (read the fields, lqr_2dof, loop
  analysis, margins, bandwidth, linear responses, filling the plots' data sources),
  Page.update() on a Bokeh document, no browser;
* browser: end to end in headless Chromium (Playwright): a ρ slider step (ArrowRight on
  its handle) until the page shows the next evaluation's number, and until the last
  canvas drawing call of the plots; this includes the websocket round trip and Bokeh's
  redraw. The bench waits for the page's own signal, no fixed delay: the evaluation
  counter (``#evaluation``, in the readout the page's update sets last, in the same
  patch as the plots' data), then for every plot to have painted since its last paint
  request (each plot view's schedule_paint and repaint are instrumented; Bokeh's own
  ``view.ready`` promise is not used: its paint throttle can cancel a scheduled paint
  without resolving it, and it then never resolves), both awaited inside the page;
* baseline: what a user does today per try (the issue's "one CLI call and one PNG"),
  in-process so that no interpreter start is counted: lqr_2dof, analysis.loop, margins,
  and the analysis figure of twodof.plots saved as a PNG with matplotlib.

The target of issue 14 is 150 ms per update for 2nd-4th order plants.

    python bench/tune_update.py [--rounds N] [--no-browser]
"""

from __future__ import annotations

import argparse
import math
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

from _timing import load_average, measure

from twodof import analysis as A
from twodof import plots
from twodof.design import lqr_2dof

#: (label, c, a, rho): 1/s² (Table 3.1); a motor with an electrical time constant; a
#: two-mass flexible joint (Jm = 0.01, Jl = 0.1 kg m², k = 100 N m/rad), rho chosen for
#: poles of the same order as the others
PLANTS = [("2nd order: 1/s² (Table 3.1)", "1", "1 0 0", 1e11),
          ("3rd order: 1/(s²(0.01 s + 1))", "1", "0.01 1 0 0", 1e9),
          ("4th order: two-mass joint", "100", "0.001 0 11 0 0", 1e5)]


def server_side(rounds: int):
    from bokeh.document import Document

    from twodof.tune.page import Page
    out = []
    work = tempfile.mkdtemp()
    for label, num, den, rho in PLANTS:
        pg = Page(Document(), work)
        pg.w["num"].value, pg.w["den"].value = num, den
        k = [0]

        def step():
            k[0] += 1
            pg.w["rho"].value = f"{rho * 10 ** (0.05 * (k[0] % 20)):.6g}"
            pg.update()
            assert pg.error.text == "", pg.error.text
        step()
        out.append(measure(step, rounds))
    return out


def baseline(rounds: int):
    out = []
    png = Path(tempfile.mkdtemp()) / "try.png"
    for label, num, den, rho in PLANTS:
        c = [float(x) for x in num.split()]
        a = [float(x) for x in den.split()]

        def one():
            ctrl = lqr_2dof(c, a, rho, 1e4)
            lp = A.loop(ctrl)
            A.margins(lp)
            plots.analysis_figure(lp).savefig(png, dpi=100)
        one()
        out.append(measure(one, rounds))
    return out


#: in the page: the keydown time, the frame in which the new evaluation number is in
#: the DOM, and the last canvas drawing call (every plot redraws on its canvas, so the
#: last stroke or fill is the end of "redraws everything")
PROBE = """() => {
  function find(root) {
    const e = root.getElementById ? root.getElementById('evaluation') : null;
    if (e) return e;
    for (const el of root.querySelectorAll('*'))
      if (el.shadowRoot) { const f = find(el.shadowRoot); if (f) return f; }
    return null;
  }
  window._probe = {kd: 0, seen: 0, draw: 0};
  // every plot: when it last asked for a paint, when its last paint began
  window._plots = [];
  for (const v of Bokeh.index.all_views()) {
    if (typeof v.throttled_paint !== 'function') continue;
    const schedule = v.schedule_paint.bind(v), repaint = v.repaint.bind(v);
    v._asked = 0;
    v._painted = 0;
    v.schedule_paint = function () { if (!this.is_paused) this._asked = performance.now();
                                     return schedule(); };
    v.repaint = function () { this._painted = performance.now(); return repaint(); };
    window._plots.push(v);
  }
  document.addEventListener('keydown', () => { window._probe = {kd: performance.now(), seen: 0,
                                                                 draw: 0}; }, true);
  const C = CanvasRenderingContext2D.prototype;
  for (const m of ['stroke', 'fill', 'fillText', 'fillRect'])  {
    const f = C[m];
    C[m] = function (...a) { window._probe.draw = performance.now(); return f.apply(this, a); };
  }
  let last = null, el = null;
  function tick() {
    if (!el || !el.isConnected) el = find(document);
    const t = el ? el.textContent : null;
    if (t !== last) { if (last !== null) window._probe.seen = performance.now(); last = t; }
    requestAnimationFrame(tick);
  }
  tick();
}"""


#: in the page: wait until the evaluation counter differs from `prev`, then until every
#: plot has begun a paint after its last paint request (PROBE instruments them), both
#: checked once per animation frame inside the page (no round trip to this process while
#: it redraws); returns the probe's record
UPDATED = """async (prev) => {
  function find(root) {
    const e = root.getElementById ? root.getElementById('evaluation') : null;
    if (e) return e;
    for (const el of root.querySelectorAll('*'))
      if (el.shadowRoot) { const f = find(el.shadowRoot); if (f) return f; }
    return null;
  }
  const limit = new Promise((_, no) => setTimeout(() => no(new Error(
    'no update within 60 s (evaluation still ' + prev + ')')), 60000));
  const frames = (done) => new Promise((yes) => {
    function tick() { if (done()) yes(); else requestAnimationFrame(tick); }
    tick();
  });
  let el = null;
  await Promise.race([limit, frames(() => {
    if (!el || !el.isConnected) el = find(document);
    return el !== null && el.textContent !== prev;
  })]);
  if (window._plots)
    await Promise.race([limit, frames(() => window._plots.every((v) => v._painted >= v._asked))]);
  return window._probe || null;
}"""


def _evaluation(pg) -> str:
    return pg.evaluate("""() => {
      function find(root) {
        const e = root.getElementById ? root.getElementById('evaluation') : null;
        if (e) return e;
        for (const el of root.querySelectorAll('*'))
          if (el.shadowRoot) { const f = find(el.shadowRoot); if (f) return f; }
        return null;
      }
      const e = find(document); return e ? e.textContent : null; }""")


def browser_side(rounds: int):
    """(min, median) of keydown -> new numbers shown, and keydown -> last canvas draw, s."""
    from playwright.sync_api import sync_playwright
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    if not chromium:
        return None
    work = tempfile.mkdtemp()
    p = subprocess.Popen([sys.executable, "-m", "twodof.cli", "tune", "--no-browser", "--port",
                          "0", "--dir", work], stdout=subprocess.PIPE,
                         stderr=subprocess.DEVNULL, text=True)
    url = re.search(r"(http://\S+/)", p.stdout.readline()).group(1)
    args = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
            "--disable-background-networking", "--disable-component-update", "--disable-sync"]
    out = []
    try:
        with sync_playwright() as pw:
            b = pw.chromium.launch(executable_path=chromium, args=args)
            for label, num, den, rho in PLANTS:
                pg = b.new_page(viewport={"width": 1500, "height": 1800})
                pg.goto(url)
                ev = pg.locator("#evaluation")
                ev.wait_for(timeout=60_000)
                for key, val in (("num", num), ("den", den), ("rho", f"{rho:g}")):
                    box = pg.locator(f".tune-{key} input")
                    if box.input_value() == val:
                        continue
                    n = _evaluation(pg)
                    box.fill(val)
                    box.press("Enter")
                    pg.evaluate(UPDATED, n)
                pg.evaluate(PROBE)
                assert pg.evaluate("window._plots.length") >= 3
                handle = pg.locator(".tune-log_rho .noUi-handle")
                handle.focus()
                seen, drawn = [], []
                for i in range(rounds):
                    n = _evaluation(pg)
                    handle.press("ArrowRight" if i % 20 < 10 else "ArrowLeft")
                    pr = pg.evaluate(UPDATED, n)     # awaited in the page: no polling
                    assert _evaluation(pg) != n and pg.locator("#error_text").count() == 0
                    assert pr["seen"] > pr["kd"], pr
                    seen.append((pr["seen"] - pr["kd"]) / 1e3)
                    drawn.append((max(pr["draw"], pr["seen"]) - pr["kd"]) / 1e3)
                seen.sort()
                drawn.sort()
                out.append(((seen[0], seen[len(seen) // 2]), (drawn[0], drawn[len(drawn) // 2])))
                pg.close()
            b.close()
    finally:
        p.terminate()
        p.wait(10)
    return out


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=30)
    ap.add_argument("--no-browser", action="store_true")
    args = ap.parse_args()
    srv = server_side(args.rounds)
    base = baseline(max(5, args.rounds // 3))
    brw = None if args.no_browser else browser_side(args.rounds)
    print(f"design page update after a rho change, {args.rounds} rounds, ms (min / median); "
          f"load average {load_average()}")
    print(f"{'plant':32s} {'server CPU':>13s} {'server wall':>13s} {'numbers shown':>15s} "
          f"{'all redrawn':>15s} {'baseline CPU':>15s} {'baseline wall':>15s} "
          f"{'PNG/redrawn':>11s}")
    nan2 = (math.nan, math.nan)
    for i, (label, *_rest) in enumerate(PLANTS):
        s, bs = srv[i], base[i]
        seen, drawn = brw[i] if brw else (nan2, nan2)
        print(f"{label:32s} {s.cpu_min * 1e3:5.1f} / {s.cpu_med * 1e3:5.1f} "
              f"{s.wall_min * 1e3:5.1f} / {s.wall_med * 1e3:5.1f} {seen[0] * 1e3:6.1f} / "
              f"{seen[1] * 1e3:6.1f} {drawn[0] * 1e3:6.1f} / {drawn[1] * 1e3:6.1f} "
              f"{bs.cpu_min * 1e3:6.1f} / {bs.cpu_med * 1e3:6.1f} {bs.wall_min * 1e3:6.1f} / "
              f"{bs.wall_med * 1e3:6.1f} {bs.wall_med / drawn[1]:10.1f}x")
    print("ms, min / median. server: Page.update() alone, this process's CPU time and wall "
          "time; numbers shown: key\npress on the rho slider until the frame with the new "
          "evaluation's numbers; all redrawn: until the\nlast canvas drawing call of the plots "
          "(both wall time in the browser: the page's own update signal,\nthen every plot "
          "painted); baseline: lqr_2dof, analysis and a matplotlib PNG in this process.\n"
          "target: <= 150 ms per update (issue 14)")


if __name__ == "__main__":
    main()
