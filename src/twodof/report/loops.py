"""The loop conditions of sec. 3.4 as the report states them: the margins against their
bounds (3.18) from ‖S‖∞ (3.17), and the disturbance conditions (3.28), (3.30) checked on one
frequency grid."""

from __future__ import annotations

import numpy as np

from .. import analysis as A
from . import criteria as K
from .html import Section, esc, fmt, num, table


def margins_table(loops: dict) -> str:
    """A table of each loop's ‖S‖∞ (3.17), gain and phase margins and their bounds (3.18).

    Parameters
    ----------
    loops : dict
        Row label -> :class:`~twodof.analysis.Loop`, in the table's order.

    Returns
    -------
    str
        The HTML table and a note on how GM ∞ and GM lower read.

    References
    ----------
    Bisso (1999), sec. 3.4, (3.17), (3.18).
    """
    rows = []
    for label, lp in loops.items():
        m = A.margins(lp)
        gm = fmt(float(m.gm), 4)
        rows.append([esc(label), num(m.S_inf, ".6f"), num(m.w_S), gm, num(m.gm_bound),
                     num(m.gm_lower), num(m.gm_lower_bound), num(m.pm, ".2f"),
                     num(m.pm_bound, ".2f")])
    return (table(["loop", "‖S‖∞", "at ω (rad/s)", "GM", "GM bound ≥ S̄/(S̄−1)", "GM lower",
                   "bound ≤ S̄/(S̄+1)", "PM (deg)", "PM bound ≥ 2 asin(1/2S̄)"], rows)
            + "<p>GM ∞: the phase of L never crosses −180° above the crossover, so no gain "
              "increase destabilizes the loop; GM lower: the gain reduction that does "
              "(0: none does).</p>")


OMEGA_CHECK = (1e-5, 1e5, 4001)   #: rad/s: the grid of the loop conditions, log-spaced
PLOTTED = 1e-2                    #: rad/s: the low end of the loop-gain figures

NO_WEIGHTS = ("The text gives no W<sub>c</sub> or W<sub>η</sub> for its examples (\"we assume "
              "the gains at high frequency are adequate\", sec. 3.7.1), so (3.23)–(3.25) and "
              "(3.31)–(3.33) cannot be checked; only the disturbance conditions are.")


def disturbance_checks(s: Section, loops: dict, W_s, where: str, text_says_pd=False):
    """(3.30) |L| > |W_s| where the weight constrains the loop (|W_s| >= 1) and the exact
    (3.28) |S W_s| < 1 at every frequency of OMEGA_CHECK. With integral action (2DOF, PID)
    both can hold everywhere; a PD's |L|/|W_s| -> 0 as ω -> 0, so any PD fails at low
    enough frequency. `text_says_pd`: the text claims (3.30) for the PD too (sec. 3.7.1),
    a claim that depends on the range, and the row says which.

    Adds to `s` the table of both conditions for every loop and, per loop, a claim: for
    a loop labelled "PD..." a sanity claim that (3.28) fails at low frequency (and, with
    `text_says_pd`, the text's (3.30) claim as not reproduced); for any other a behaviour
    claim that (3.28) holds everywhere.

    Parameters
    ----------
    s : Section
        The section the table and the claims are added to.
    loops : dict
        Label -> :class:`~twodof.analysis.Loop`; a label starting with "PD" marks a PD.
    W_s : TransferFunction
        The disturbance weight (:func:`twodof.analysis.disturbance_weight`).
    where : str
        Where the loops are, for the claims' text ("on 1/s²", "on SCARA joint 1").
    text_says_pd : bool, optional
        Add the claim that the PD meets (3.30) on the band |W_s| ≥ 1, as the text says.

    Returns
    -------
    None

    References
    ----------
    Bisso (1999), sec. 3.4, (3.26)–(3.30).
    """
    omega = np.logspace(np.log10(OMEGA_CHECK[0]), np.log10(OMEGA_CHECK[1]), OMEGA_CHECK[2])
    band = omega[W_s.mag(omega) >= 1.0]
    top = float(band.max()) if band.size else float("nan")
    grid = f"{OMEGA_CHECK[0]:g}..{OMEGA_CHECK[1]:g} rad/s, {OMEGA_CHECK[2]} log-spaced points"
    rows = []
    for label, lp in loops.items():
        approx = A.check_disturbance(lp, W_s, omega)
        exact = A.check_disturbance(lp, W_s, omega, exact=True)
        rows.append([esc(label), "holds" if approx.holds else esc(f"fails on {_spans(approx)}"),
                     "holds" if exact.holds else esc(f"fails on {_spans(exact)}"),
                     f"{exact.worst:.3g} at {exact.w_worst:.3g}"])
        if label.startswith("PD"):
            below = exact.failing[0][1] if exact.failing else float("nan")
            s.claim(f"PD {where}: |S W_s| < 1 (3.28) fails at low frequency", not exact.holds,
                    "sanity", f"fails below {below:.3g} rad/s, as for any PD: no integral "
                    "action")
            if text_says_pd:
                lo30 = approx.failing[0][1] if approx.failing else OMEGA_CHECK[0]
                s.claim(f"PD {where} meets (3.30) |L| > |W_s| over the band |W_s| ≥ 1, as the "
                        "text says of all three controllers", approx.holds, "not reproduced",
                        f"fails below {lo30:.3g} rad/s, holds on {lo30:.3g}..{top:.3g} rad/s "
                        f"(the plot starts at {PLOTTED:g} rad/s, where it holds"
                        f"{'' if lo30 <= PLOTTED else ' only in part'}); no PD can meet it on "
                        "the whole band: its |L|/|W_s| → 0 as ω → 0")
        else:
            s.claim(f"{label} {where} rejects the step disturbance: |S W_s| < 1 (3.28) at every "
                    "frequency", K.greater(exact.worst, 1.0, "smallest 1/|S W_s|", ""),
                    "behaviour",
                    f"checked on {grid}; smallest margin 1/|S W_s| {exact.worst:.3g} at "
                    f"{exact.w_worst:.3g} rad/s; the low-frequency form |L| > |W_s| (3.30) "
                    f"{'holds' if approx.holds else 'fails'} on the whole band |W_s| ≥ 1 "
                    f"({OMEGA_CHECK[0]:g}..{top:.3g} rad/s)")
    s.add(table(["loop", f"|L| > |W_s| (3.30) where |W_s| ≥ 1: {OMEGA_CHECK[0]:g}..{top:.3g} "
                 "rad/s", f"|S W_s| < 1 (3.28), {esc(grid)}", "smallest 1/|S W_s| (at rad/s)"],
                rows))


def _spans(c) -> str:
    """The frequency bands where a condition fails."""
    return "; ".join(f"{a:.3g}..{b:.3g} rad/s" for a, b in c.failing)


def bounds_hold(lp) -> bool:
    """The margins meet the bounds (3.18) their ‖S‖∞ implies (a theorem for a stable loop).

    Parameters
    ----------
    lp : Loop
        The loop (:func:`twodof.analysis.loop`).

    Returns
    -------
    bool
        GM ≥ S̄/(S̄ − 1), PM ≥ 2 asin(1/(2S̄)) and GM lower ≤ S̄/(S̄ + 1), each to 1e-9.

    References
    ----------
    Bisso (1999), (3.17), (3.18).
    """
    m = A.margins(lp)
    return m.gm >= m.gm_bound * (1 - 1e-9) and m.pm >= m.pm_bound - 1e-9 and \
        m.gm_lower <= m.gm_lower_bound * (1 + 1e-9)
