"""Layout checks of a report page in headless Chromium (Debian's, /usr/bin/chromium;
nothing is downloaded): used by test_report.py on the whole report and by
test_report_html.py on a small page."""

from __future__ import annotations

import os
import shutil

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def chromium() -> str | None:
    return os.environ.get("TWODOF_CHROMIUM") or shutil.which("chromium") or \
        shutil.which("chromium-browser")


_MEASURE = """() => {
  const cs = getComputedStyle(document.body);
  const b = document.body.getBoundingClientRect();
  const left = b.left + parseFloat(cs.paddingLeft), right = b.right - parseFloat(cs.paddingRight);
  const out = [];
  document.querySelectorAll('table').forEach((t, i) => {
    const r = t.getBoundingClientRect();
    if (r.right > right + 0.5 || r.left < left - 0.5)
      out.push(`table ${i} (${t.closest('section')?.id || 'top'}, first header `
               + `"${t.querySelector('th')?.innerText}") spans ${r.left.toFixed(0)}..`
               + `${r.right.toFixed(0)} px, the text column ${left.toFixed(0)}..${right.toFixed(0)}`);
  });
  if (document.documentElement.scrollWidth > window.innerWidth)
    out.push(`the page is ${document.documentElement.scrollWidth} px wide in a `
             + `${window.innerWidth} px window`);
  const nav = document.querySelector('nav');
  if (nav) {
    nav.scrollIntoView();
    const lis = [...nav.querySelectorAll('li')];
    const boxes = lis.map(l => l.getBoundingClientRect());
    for (let i = 0; i < lis.length; i++)
      for (let j = i + 1; j < lis.length; j++) {
        const a = boxes[i], c = boxes[j];
        if (a.left < c.right - 0.5 && c.left < a.right - 0.5 && a.top < c.bottom - 0.5
            && c.top < a.bottom - 0.5)
          out.push(`contents entries ${i + 1} and ${j + 1} overlap`);
      }
    // every point of an entry's text must show that entry: a marker or text of another
    // entry painted over it is hit instead
    lis.forEach((l, i) => {
      const a = l.querySelector('a');
      for (const r of a.getClientRects()) {
        for (const x of [r.left + 1, (r.left + r.right) / 2, r.right - 1]) {
          const hit = document.elementFromPoint(x, (r.top + r.bottom) / 2);
          if (hit && !l.contains(hit))
            out.push(`contents entry ${i + 1}: its text at x = ${x.toFixed(0)} is covered by `
                     + `"${hit.innerText.slice(0, 30)}"`);
        }
      }
    });
  }
  return out;
}"""


def problems(path, width: int = 1400) -> list:
    """What overflows or overlaps in the page at `path` in a `width` px window: tables
    wider than the text column, a page wider than the window, contents entries that
    overlap or cover each other."""
    from playwright.sync_api import sync_playwright
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=chromium(), args=ARGS)
        try:
            pg = b.new_page(viewport={"width": width, "height": 900})
            pg.goto(f"file://{path}")
            return pg.evaluate(_MEASURE)
        finally:
            b.close()
