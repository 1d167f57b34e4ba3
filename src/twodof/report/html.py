"""Minimal HTML building blocks for the reproduction report (no template engine)."""

from __future__ import annotations

import html
from dataclasses import dataclass, field

__all__ = ["Claim", "Section", "table", "page", "esc", "fmt"]


def esc(x) -> str:
    return html.escape(str(x))


def fmt(v, digits: int = 10) -> str:
    """A float with `digits` significant digits; complex as a ± bj."""
    if isinstance(v, complex):
        if abs(v.imag) < 1e-12 * max(abs(v), 1.0):
            return fmt(v.real, digits)
        return f"{v.real:.{digits}g} {'+' if v.imag >= 0 else '−'} {abs(v.imag):.{digits}g}j"
    if isinstance(v, float):
        return f"{v:.{digits}g}"
    return str(v)


@dataclass
class Claim:
    """A statement of the dissertation checked by the report."""

    text: str
    holds: bool
    detail: str = ""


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

    def claim(self, text: str, holds: bool, detail: str = ""):
        self.claims.append(Claim(text, bool(holds), detail))


def table(headers, rows, cls: str = "") -> str:
    """An HTML table; cells are pre-escaped HTML strings."""
    head = "".join(f"<th>{h}</th>" for h in headers)
    body = "".join("<tr>" + "".join(f"<td>{c}</td>" for c in r) + "</tr>" for r in rows)
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


_CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1100px;margin:2em auto;
padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.8em 0;font-size:.9em}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:right;font-variant-numeric:tabular-nums}
th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}
.ok{color:#0a6d0a;font-weight:600}.bad{color:#b00020;font-weight:600}
.claims li{margin:.3em 0}figure{margin:1em 0}img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.85em;color:#555}code{background:#f6f6f6;padding:0 .2em}
nav ol{columns:2}
"""


def page(title: str, intro: str, sections: list) -> str:
    """The whole report: a summary of every claim, then the sections."""
    nav = "".join(f'<li><a href="#{esc(s.id)}">{esc(s.title)}</a></li>' for s in sections)
    total = sum(len(s.claims) for s in sections)
    held = sum(c.holds for s in sections for c in s.claims)
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{esc(title)}</title>"
             f"<style>{_CSS}</style></head><body><h1>{esc(title)}</h1>{intro}",
             f"<p><b>{held} of {total}</b> checked claims hold.</p><nav><ol>{nav}</ol></nav>"]
    for s in sections:
        items = "".join(
            f'<li><span class="{"ok" if c.holds else "bad"}">{"✔" if c.holds else "✘"}</span> '
            f"{esc(c.text)}{(' — ' + esc(c.detail)) if c.detail else ''}</li>" for c in s.claims)
        parts.append(f'<section id="{esc(s.id)}"><h2>{esc(s.title)}</h2>'
                     + "".join(s.body)
                     + (f'<h3>Checks</h3><ul class="claims">{items}</ul>' if items else "")
                     + "</section>")
    parts.append("</body></html>")
    return "\n".join(parts)
