"""The design page's readout: a design's numbers as HTML, each under an element id
(``S_inf``, ``poles``, ``coef-h`` ...) the tests read.

Coefficients and poles are printed with repr(), all 17 significant digits, so what the
page shows is what :func:`twodof.design.lqr_2dof` returned.
"""

from __future__ import annotations

import html
import math

import numpy as np

from . import model as M


def fmt(v, digits=6) -> str:
    """A margin or bound for reading: `digits` significant digits, ∞ for +inf, 0 for -inf,
    — for none or NaN.

    Parameters
    ----------
    v : float or None
        The number, in its own unit (a margin is a ratio, a phase margin degrees).
    digits : int, optional
        Significant digits.

    Returns
    -------
    str
    """
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "∞" if v is not None and v > 0 else ("—" if v is None or math.isnan(v) else "0")
    return f"{v:.{digits}g}"


def roots_text(r) -> str:
    """Roots in full digits, sorted by real part (then the upper of a pair first), a real
    one without its rounding-level imaginary part.

    Parameters
    ----------
    r : array_like
        The roots, rad/s.

    Returns
    -------
    str
        The roots by repr(), comma-separated; a complex one as ``a+bj`` (an imaginary
        part below 1e-12 of max(1, |z|) is dropped).
    """
    out = []
    for z in sorted(np.asarray(r, complex), key=lambda z: (z.real, -z.imag)):
        out.append(repr(float(z.real)) if abs(z.imag) < 1e-12 * max(1.0, abs(z))
                   else f"{float(z.real)!r}{'+' if z.imag >= 0 else '-'}{float(abs(z.imag))!r}j")
    return ", ".join(out)


def readout_html(v: M.View) -> str:
    """The numbers of the design `v`: ‖S‖∞ (3.17), the margins against their bounds
    (3.18), the bandwidth, the peaks of u and of the disturbance's y, the baseline's, the
    closed-loop and observer poles, and the controller u = (q r − h y)/k.

    Parameters
    ----------
    v : View
        The evaluated design (:func:`twodof.tune.model.evaluate`).

    Returns
    -------
    str
        Two HTML tables, each number under its element id.

    References
    ----------
    Bisso (1999), (3.17), (3.18).
    """
    ctrl, mg, t, b = v.ctrl, v.margins, v.time, v.baseline or {}
    cl, ob = np.asarray(ctrl.closed_loop_poles), np.asarray(ctrl.observer_poles)
    rows = [("‖S‖∞ (3.17)", "S_inf", repr(float(mg.S_inf)), f"at ω = {fmt(mg.w_S)} rad/s"),
            ("gain margin", "gm", fmt(mg.gm), f"≥ {fmt(mg.gm_bound)} by (3.18)"),
            ("lower gain margin", "gm_lower", fmt(mg.gm_lower),
             f"≤ {fmt(mg.gm_lower_bound)} by (3.18)"),
            ("phase margin (deg)", "pm", fmt(mg.pm), f"≥ {fmt(mg.pm_bound)} by (3.18)"),
            ("bandwidth (rad/s)", "bandwidth", fmt(v.bandwidth), "|T| = |T(0)|/√2"),
            ("peak |u| for the reference", "peak_u", fmt(float(np.nanmax(np.abs(t["u"]))))
             if np.isfinite(t["u"]).any() else "—", "linear loop"),
            ("peak |y| for the disturbance", "peak_yd",
             fmt(float(np.nanmax(np.abs(t["yd"])))), "y/d_in = c k/δ")]
    if b.get("margins") is not None:
        bm = b["margins"]
        rows.append((f"baseline {type(b['ctrl']).__name__} ‖S‖∞, pm", "baseline",
                     f"{fmt(bm.S_inf)}, {fmt(bm.pm)}°", html.escape(repr(b["ctrl"]))[:80]))
    elif b:
        rows.append(("baseline", "baseline", html.escape(b.get("note", "")), ""))
    body = "".join(f"<tr><td>{a}</td><td id='{k}'><b>{val}</b></td><td>{note}</td></tr>"
                   for a, k, val, note in rows)
    numbers = (f"<table>{body}<tr><td>closed-loop poles δ̄F</td>"
               f"<td colspan=2 id='poles'>{roots_text(cl)}</td></tr>"
               f"<tr><td>observer poles q̂</td><td colspan=2 id='observer_poles'>"
               f"{roots_text(ob)}</td></tr></table>")
    coef = "".join(f"<tr><td>{n}(s)</td><td id='coef-{n}'>"
                   f"{', '.join(repr(float(x)) for x in getattr(ctrl, n))}</td></tr>"
                   for n in ("h", "q", "k"))
    return numbers + ("<table><tr><td colspan=2>controller, highest power "
                      f"first (u = (q r − h y)/k)</td></tr>{coef}</table>")
