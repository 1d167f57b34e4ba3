"""HTML pieces shared by the pages twodof writes (the reproduction report, a sweep's
summary page): escaping, tables, sections of fragments, the style sheet and the stamp
that says what made a page. Below both :mod:`twodof.report` and :mod:`twodof.sweep`,
so neither imports the other for them.
"""

from __future__ import annotations

import datetime
import html
import platform
import subprocess
from dataclasses import dataclass, field
from pathlib import Path

from . import __version__

__all__ = ["esc", "table", "Section", "CSS", "stamp"]


def esc(x) -> str:
    return html.escape(str(x))


def table(headers, rows, cls: str = "", text=()) -> str:
    """An HTML table; cells are pre-escaped HTML strings. Columns whose index is in
    `text` hold prose: left-aligned and wrapped."""
    def c(k):
        return ' class="text"' if k in text else ""
    head = "".join(f"<th{c(k)}>{h}</th>" for k, h in enumerate(headers))
    body = "".join("<tr>" + "".join(f"<td{c(k)}>{x}</td>" for k, x in enumerate(r)) + "</tr>"
                   for r in rows)
    return f'<table class="{cls}"><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>'


@dataclass
class Section:
    """One part of a page: an id, a title and HTML fragments in order."""

    id: str
    title: str
    body: list = field(default_factory=list)    #: HTML fragments in order

    def p(self, text_html: str):
        self.body.append(f"<p>{text_html}</p>")

    def add(self, fragment: str):
        self.body.append(fragment)

    def figure(self, src: str, caption: str):
        self.body.append(f'<figure><img src="{esc(src)}" alt="{esc(caption)}">'
                         f"<figcaption>{esc(caption)}</figcaption></figure>")


CSS = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1150px;margin:2em auto;
padding:0 1em;color:#222;line-height:1.45}
h1{font-size:1.6em}h2{border-bottom:1px solid #ccc;padding-bottom:.2em;margin-top:2em}
table{border-collapse:collapse;margin:.8em 0;font-size:.9em;max-width:100%}
th,td{border:1px solid #ccc;padding:.25em .6em;text-align:right;font-variant-numeric:tabular-nums;
white-space:nowrap}
th{white-space:normal;vertical-align:bottom}
td.text,th.text{white-space:normal;text-align:left}
th{background:#f3f3f3}td:first-child,th:first-child{text-align:left}
.ok{color:#0a6d0a;font-weight:600}.bad{color:#b00020;font-weight:600}.na{color:#666}
.maybe{color:#8a5a00;font-weight:600}
figure{margin:1em 0}img{max-width:100%;border:1px solid #eee}
figcaption{font-size:.85em;color:#555}code{background:#f6f6f6;padding:0 .2em;
overflow-wrap:anywhere}
nav ol{columns:2;column-gap:3em;list-style-position:inside;padding-left:0}
nav li{break-inside:avoid;padding-left:2em;text-indent:-2em}
.stamp{font-size:.85em;color:#555}
"""


def stamp() -> str:
    """What made this report: twodof's version (and git commit when run from a checkout),
    the date, Python and the numeric libraries' versions."""
    import numba    # ~0.2 s, numpy ~0.1 s: read only for their versions; the helpers stay light
    import numpy    # as numba
    import scipy    # as numba
    where = Path(__file__).resolve().parents[2]
    commit = ""
    if (where / ".git").exists():
        try:
            r = subprocess.run(["git", "-C", str(where), "describe", "--always", "--dirty"],
                               capture_output=True, text=True, timeout=10)
            commit = r.stdout.strip() if r.returncode == 0 else ""
        except (OSError, subprocess.SubprocessError):
            commit = ""
    now = datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    return (f"twodof {__version__}{f' (commit {commit})' if commit else ''}, {now}; "
            f"Python {platform.python_version()}, numpy {numpy.__version__}, "
            f"scipy {scipy.__version__}, numba {numba.__version__}")
