"""Update time of the design page (twodof tune): one ρ change, redesigned and redrawn.

Three numbers per plant, min and median over the rounds:

* server: the page's whole update on the server (read the fields, lqr_2dof, loop
  analysis, margins, bandwidth, linear responses, filling the plots' data sources),
  Page.update() on a Bokeh document, no browser;
* browser: end to end in headless Chromium (Playwright): a ρ slider step (ArrowRight on
  its handle) until the page shows the next evaluation's number; this includes the
  websocket round trip, Bokeh's redraw and Playwright's polling (a few ms);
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

from _timing import timed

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
        out.append(timed(step, rounds)[:2])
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
        out.append(timed(one, rounds)[:2])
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
                    n = ev.inner_text()
                    box.fill(val)
                    box.press("Enter")
                    pg.wait_for_timeout(800)
                    assert ev.inner_text() != n
                pg.evaluate(PROBE)
                handle = pg.locator(".tune-log_rho .noUi-handle")
                handle.focus()
                seen, drawn = [], []
                for i in range(rounds):
                    n = ev.inner_text()
                    handle.press("ArrowRight" if i % 20 < 10 else "ArrowLeft")
                    pg.wait_for_timeout(600)     # no polling from here while it redraws
                    pr = pg.evaluate("window._probe")
                    assert ev.inner_text() != n and pg.locator("#error_text").count() == 0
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
    print(f"design page update after a rho change, {args.rounds} rounds, ms (min / median)")
    print(f"{'plant':32s} {'server':>13s} {'numbers shown':>15s} {'all redrawn':>15s} "
          f"{'baseline PNG':>15s} {'PNG/redrawn':>11s}")
    nan2 = (math.nan, math.nan)
    for i, (label, *_rest) in enumerate(PLANTS):
        s, bs = srv[i], base[i]
        seen, drawn = brw[i] if brw else (nan2, nan2)
        print(f"{label:32s} {s[0] * 1e3:5.1f} / {s[1] * 1e3:5.1f} {seen[0] * 1e3:6.1f} / "
              f"{seen[1] * 1e3:6.1f} {drawn[0] * 1e3:6.1f} / {drawn[1] * 1e3:6.1f} "
              f"{bs[0] * 1e3:6.1f} / {bs[1] * 1e3:6.1f} {bs[1] / drawn[1]:10.1f}x")
    print("ms, min / median. server: Page.update() alone; numbers shown: key press on the rho "
          "slider until the frame\nwith the new evaluation's numbers; all redrawn: until the "
          "last canvas drawing call of the plots.\ntarget: <= 150 ms per update (issue 14)")


if __name__ == "__main__":
    main()
