"""``twodof reproduce``: the dissertation's tables and figures recomputed,
each printed value beside ours, written as ``index.html`` plus PNG figures.

To add a section, write a function ``(Context) -> Section`` in
:mod:`twodof.report.sections` and append it to ``SECTIONS``.
"""

from __future__ import annotations

from pathlib import Path

from .._io import atomic_write_text
from .html import page
from .sections import SECTIONS, Context

__all__ = ["build", "render"]

_INTRO = ("<p>Every number below is recomputed by twodof from the dissertation's data "
          "(C. J. V. Bisso, <i>Controle de posição de robôs manipuladores rígidos e com "
          "transmissões flexíveis utilizando controladores na estrutura de dois graus de "
          "liberdade</i>, UFSC 1999) and shown beside the printed value. Where they differ, "
          "the section says exactly what differs and why; the method is never bent to hit a "
          "printed number.</p>")


def build(out="report", progress=None, sections=None) -> Path:
    """Compute every section and write ``out/index.html``; returns its path."""
    return render(out, progress, sections)[0]


def render(out="report", progress=None, sections=None):
    """As :func:`build`, returning (path, the computed sections with their claims)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ctx = Context(out=out)
    done = []
    for fn in sections or SECTIONS:
        if progress:
            progress(f"reproduce: {fn.__doc__.splitlines()[0] if fn.__doc__ else fn.__name__}")
        done.append(fn(ctx))
    path = out / "index.html"
    atomic_write_text(path, page("twodof — reproduction of the dissertation", _INTRO, done))
    return path, done
