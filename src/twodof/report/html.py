"""HTML building blocks for the reproduction report (no template engine), and the
classes a claim's evidence falls in.

Every claim the report checks has a class, fixed when the claim is written:

- **reproduced**: printed digits of the dissertation come out of the method;
- **quantitative**: a number compared with the text or with an independent
  computation, with its tolerance and the tolerance's reason;
- **behaviour**: a qualitative statement of the text, turned into a criterion fixed
  before looking at the result and the same for every controller (e.g. the time to
  the same settling band over the dissertation's own duration);
- **sanity**: what theory or physics guarantees for any design (a PD's steady error
  under a constant load, the internal-model principle, the bounds (3.18)): shown,
  never counted as evidence;
- **not reproduced**: a printed value or a claim the method does not give, stated
  as such with why.

The headline counts claims per class; a claim that holds only with a reshaped run
(a longer duration, assumed gains) says so in its row.
"""

from __future__ import annotations

import html
import math
from dataclasses import dataclass, field

__all__ = ["Claim", "Section", "CLASSES", "table", "page", "esc", "fmt", "num"]

CLASSES = {
    "reproduced": "printed digits of the dissertation agree",
    "quantitative": "a number against the text or an independent computation, tolerance "
                    "stated",
    "behaviour": "a statement of the text as a criterion fixed beforehand, the same for every "
                 "controller",
    "sanity": "guaranteed by theory or physics: shown, not counted as evidence",
    "not reproduced": "what the method does not give, and why",
}


def esc(x) -> str:
    return html.escape(str(x))


def fmt(v, digits: int = 10) -> str:
    """A float with `digits` significant digits (∞ for infinities); complex as a ± bj."""
    if isinstance(v, complex):
        if abs(v.imag) < 1e-12 * max(abs(v), 1.0):
            return fmt(v.real, digits)
        return f"{v.real:.{digits}g} {'+' if v.imag >= 0 else '−'} {abs(v.imag):.{digits}g}j"
    if isinstance(v, float):
        if math.isinf(v):
            return "∞" if v > 0 else "−∞"
        return f"{v:.{digits}g}"
    return str(v)


def num(v, spec: str = ".4g") -> str:
    """A number in format `spec`, ∞ for infinities and — for NaN (a diverged run)."""
    v = float(v)
    if math.isnan(v):
        return "—"
    if math.isinf(v):
        return "∞" if v > 0 else "−∞"
    return format(v, spec)


@dataclass
class Claim:
    """A statement of the dissertation checked by the report, with its evidence class."""

    text: str
    holds: bool
    cls: str
    detail: str = ""
    reshaped: str = ""          #: how the run differs from the text's, if it does

    def __post_init__(self):
        if self.cls not in CLASSES:
            raise ValueError(f"claim {self.text!r}: class must be one of "
                             f"{', '.join(CLASSES)}, got {self.cls!r}")
        self.holds = bool(self.holds)


@dataclass
class Section:
    """One part of the report: a table or figure group of the dissertation."""

    id: str
    title: str
    body: list = field(default_factory=list)    #: HTML fragments in order
    claims: list = field(default_factory=list)

    def p(self, text_html: str):
        self.body.append(f"<p>{text_html}</p>")

    def add(self, fragment: str):
        self.body.append(fragment)

    def figure(self, src: str, caption: str):
        self.body.append(f'<figure><img src="{esc(src)}" alt="{esc(caption)}">'
                         f"<figcaption>{esc(caption)}</figcaption></figure>")

    def claim(self, text: str, holds: bool, cls: str, detail: str = "", reshaped: str = ""):
        self.claims.append(Claim(text, holds, cls, detail, reshaped))


def table(headers, rows, cls: str = "") -> str:
    """An HTML table; cells are pre-escaped HTML strings."""
    head = "".join(f"<th>{h}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1150px;margin:2em auto;
padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.8em 0;font-size:.9em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:right;font-variant-numeric:tabular-nums;
white-space:nowrap}
td.text,th.text{white-space:normal;text-align:left}
th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}
.ok{color:#0a6d0a;font-weight:600}.bad{color:#b00020;font-weight:600}.na{color:#666}
figure{margin:1em 0}img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.85em;color:#555}code{background:#f6f6f6;padding:0 .2em}
nav ol{columns:2}.stamp{font-size:.85em;color:#555}
"""


def _mark(c: Claim) -> str:
    """A "not reproduced" claim states the text's claim; that it does not hold is the
    finding (holds=True there would mean it was reproduced after all)."""
    if c.cls == "not reproduced":
        return '<span class="na">not reproduced</span>' if not c.holds else \
            '<span class="bad">reproduced after all: reclassify</span>'
    return '<span class="ok">holds</span>' if c.holds else '<span class="bad">does not hold</span>'


def _claims_table(claims) -> str:
    rows = [[esc(c.cls), f'<span class="text">{esc(c.text)}</span>', _mark(c),
             esc(c.detail) + (f" <i>(run reshaped: {esc(c.reshaped)})</i>" if c.reshaped else "")]
            for c in claims]
    body = "".join("<tr>" + "".join(
        f'<td class="{"text" if k in (1, 3) else ""}">{cell}</td>' for k, cell in enumerate(r))
        + "</tr>" for r in rows)
    return ('<table class="claims"><thead><tr><th>class</th><th class="text">claim</th>'
            '<th>result</th><th class="text">numbers</th></tr></thead>'
            f"<tbody>{body}</tbody></table>")


def headline(sections) -> str:
    """Counts of claims per class (and how many hold), never one 'N of N'."""
    rows = []
    for cls, what in CLASSES.items():
        cs = [c for s in sections for c in s.claims if c.cls == cls]
        held = sum(c.holds for c in cs)
        result = (f"{len(cs) - held} of {len(cs)}: the method does not give them" if cls ==
                  "not reproduced" else
                  f"{held} of {len(cs)} hold" if cls != "sanity" else
                  f"{held} of {len(cs)} hold (not evidence)")
        rows.append([esc(cls), f"{len(cs)}", result, f'<span class="text">{esc(what)}</span>'])
    return table(["class", "claims", "result", "what counts"], rows)


def page(title: str, intro: str, sections: list, stamp: str = "") -> str:
    """The whole report: the counts per class, then the sections."""
    nav = "".join(f'<li><a href="#{esc(s.id)}">{esc(s.title)}</a></li>' for s in sections)
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{esc(title)}</title>"
             f"<style>{_CSS}</style></head><body><h1>{esc(title)}</h1>",
             f'<p class="stamp">{esc(stamp)}</p>' if stamp else "", intro,
             "<h2>Evidence, by class</h2>", headline(sections), f"<nav><ol>{nav}</ol></nav>"]
    for s in sections:
        parts.append(f'<section id="{esc(s.id)}"><h2>{esc(s.title)}</h2>' + "".join(s.body)
                     + (f"<h3>Claims</h3>{_claims_table(s.claims)}" if s.claims else "")
                     + "</section>")
    parts.append("</body></html>")
    return "\n".join(parts)
