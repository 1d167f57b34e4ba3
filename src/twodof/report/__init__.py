"""``twodof reproduce``: the dissertation's tables and figures recomputed,
each printed value beside ours, written as ``index.html`` plus PNG figures.

To add a section, write a function ``(Context) -> Section`` (in
:mod:`twodof.report.sections` for the designs and tables of chapters 3 and 4,
:mod:`twodof.report.chapter5` for chapter 5's, :mod:`twodof.report.experiments` for
simulations) and put it in :data:`SECTIONS`, the one list that orders the report.
"""

from __future__ import annotations

import time
from pathlib import Path

from .._html import stamp
from .._io import atomic_write_text
from . import chapter5 as C5
from . import criteria
from . import digital as D
from . import experiments as X
from . import robustness as R
from . import sections as S
from .html import page
from .sections import Context

__all__ = ["build", "render", "SECTIONS"]

#: the report, in the dissertation's order
SECTIONS = [S.linear_models, S.table_3_1, S.table_4_3, S.table_4_6, S.table_4_7,
            D.table_b_1, D.table_4_8, S.rounding,
            X.ch3_example, X.planar_rigid, X.scara_regulation, X.scara_sine, X.scara_bench,
            C5.chapter_5_design, X.planar_flexible, R.robustness]

_INTRO = ("<p>Every number below is recomputed by twodof from the dissertation's data "
          "(C. J. V. Bisso, <i>Controle de posição de robôs manipuladores rígidos e com "
          "transmissões flexíveis utilizando controladores na estrutura de dois graus de "
          "liberdade</i>, UFSC 1999) and shown beside the printed value. Where they differ, "
          "the section says exactly what differs and why; the method is never bent to hit a "
          "printed number.</p>"
          f"<p>Two rules hold throughout. A number of magnitude below {criteria.ZERO:g} (rad, "
          "m, N m, s or a ratio, all of order one here) is printed as 0: at that size it is "
          "the rounding of double-precision arithmetic, not a value; relative differences "
          "are printed as computed. A behaviour claim compares two numbers (a time, a torque, "
          "an error against another controller's or against a band) and is decided only when "
          f"they differ by more than {100 * criteria.MARGIN:g} % of the larger; within that "
          "margin it is <i>inconclusive</i>. A run that has not settled by its end is said so "
          "in words; ∞ appears only as a gain margin (no gain increase destabilizes the loop) "
          "or as the time of a run that never settles inside a comparison.</p>")


def build(out="report", progress=None, sections=None) -> Path:
    """Compute every section and write ``out/index.html``; returns its path.

    Parameters
    ----------
    out : str or path-like, optional
        The report's directory, created if missing (with its parents); the PNG figures
        and ``index.html`` are written into it.
    progress : callable, optional
        ``progress(i, n, title, elapsed_s)``, called before section i of n (counted from
        1) with its title (the first line of the section function's docstring) and the
        seconds since the first section began; called again at each sub-step of a long
        section with title ``"<section title>: <sub-step>"``. None: no progress.
    sections : list of callable, optional
        The section functions ``(Context) -> Section`` to compute, in order; None (or an
        empty list) computes :data:`SECTIONS`, the whole report.

    Returns
    -------
    pathlib.Path
        ``out/index.html``.
    """
    return render(out, progress, sections)[0]


def render(out="report", progress=None, sections=None):
    """As :func:`build`, returning (path, the computed sections with their claims).

    Parameters
    ----------
    out : str or path-like, optional
        The report's directory, created if missing.
    progress : callable, optional
        ``progress(i, n, title, elapsed_s)``, as for :func:`build`.
    sections : list of callable, optional
        The section functions to compute; None (or empty) computes :data:`SECTIONS`.

    Returns
    -------
    path : pathlib.Path
        ``out/index.html``, written atomically once every section is computed.
    sections : list of Section
        The computed sections in order, each with its claims.
    """
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    ctx = Context(out=out)
    done = []
    todo = sections or SECTIONS
    t0 = time.monotonic()
    for i, fn in enumerate(todo, 1):
        title = fn.__doc__.splitlines()[0].rstrip(".") if fn.__doc__ else fn.__name__
        if progress:
            progress(i, len(todo), title, time.monotonic() - t0)

            def step(text, i=i, title=title):
                progress(i, len(todo), f"{title}: {text}", time.monotonic() - t0)
            ctx.step = step
        done.append(fn(ctx))
    path = out / "index.html"
    atomic_write_text(path, page("twodof — reproduction of the dissertation", _INTRO, done,
                                      stamp()))
    return path, done
