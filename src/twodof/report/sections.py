"""The sections of ``twodof reproduce``: one function per table or figure
group of the dissertation (the simulated experiments are in
:mod:`twodof.report.experiments`). Each takes a :class:`Context` and returns
a :class:`~twodof.report.html.Section`; the order of the report is the one
list :data:`twodof.report.SECTIONS`.

Design inputs (plants, weights) are the dissertation's, cited beside each
call; plants of the robots come from :func:`twodof.joint_models` on the
parameter files, never typed in.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import analysis as A
from .. import plots, robots
from ..design import lqr_2dof
from ..linearize import joint_models
from ..pid import PD, PID, pd_from_bandwidth
from .compare import compare, in_notation, load_printed
from .html import Section, esc, fmt, num, table

__all__ = ["Context", "linear_models", "table_3_1", "table_4_3", "table_4_6", "table_4_7",
           "chapter_5_design"]

RHO, SIGMA = 1e11, 1e4  # Tables 4.2, 4.5 (rho of SCARA joint 3 is 1e13)


@dataclass
class Context:
    """What a section needs: where to write figures, the printed values."""

    out: Path
    printed: dict = field(default_factory=load_printed)
    figures: list = field(default_factory=list)

    def save(self, fig, name: str) -> str:
        plots.save(fig, self.out / name)
        self.figures.append(name)
        return name


def _status(c) -> str:
    if c.truncated and c.rounded:
        return '<span class="ok">all digits</span>'
    if c.truncated:
        return '<span class="ok">all digits (truncated)</span>'
    if c.rounded:
        return '<span class="ok">all digits (rounded)</span>'
    return '<span class="bad">differs</span>'


def _compare_rows(label, ours, printed_list):
    """Rows comparing coefficient arrays; returns (rows, comparisons)."""
    rows, comps = [], []
    n = len(printed_list)
    for i, (v, p) in enumerate(zip(np.asarray(ours, float), printed_list)):
        c = compare(v, p)
        comps.append(c)
        power = n - 1 - i
        mono = "1" if power == 0 else ("s" if power == 1 else f"s<sup>{power}</sup>")
        rows.append([f"{esc(label)} [{mono}]", esc(p), esc(in_notation(float(v), p)),
                     f"{c.rel_diff:.2e}", _status(c)])
    return rows, comps


_CMP_HEAD = ["coefficient", "printed", "twodof (in the printed notation)", "rel. diff.", "digits"]


def _value_row(label, value, printed) -> tuple:
    """A table row and the Comparison of one printed number."""
    c = compare(value, printed)
    return [esc(label), esc(printed), esc(in_notation(value, printed)), f"{c.rel_diff:.2e}",
            _status(c)], c


def _poly_html(p, var="s") -> str:
    """A polynomial as text, highest power first (its coefficients kept apart)."""
    p = np.asarray(p, float)
    n = p.size - 1
    terms = []
    for i, c in enumerate(p):
        d = n - i
        if c == 0:
            continue
        mono = "" if d == 0 else var if d == 1 else f"{var}<sup>{d}</sup>"
        coef = "" if (c == 1 and mono) else f"{c:.8g}"
        terms.append(f"{coef} {mono}".strip() if coef and mono else coef or mono)
    return " + ".join(terms).replace("+ -", "− ") or "0"


def _margins_table(loops: dict) -> str:
    rows = []
    for label, lp in loops.items():
        m = A.margins(lp)
        gm = fmt(float(m.gm), 4)
        rows.append([esc(label), num(m.S_inf, ".6f"), num(m.w_S), gm, num(m.gm_bound),
                     num(m.gm_lower), num(m.gm_lower_bound), num(m.pm, ".2f"),
                     num(m.pm_bound, ".2f")])
    return table(["loop", "‖S‖∞", "at ω (rad/s)", "GM", "GM bound ≥ S̄/(S̄−1)", "GM lower",
                  "bound ≤ S̄/(S̄+1)", "PM (deg)", "PM bound ≥ 2 asin(1/2S̄)"], rows)


OMEGA_CHECK = (1e-5, 1e5, 4001)   #: rad/s: the grid of the loop conditions, log-spaced
PLOTTED = 1e-2                    #: rad/s: the low end of the loop-gain figures

_NO_WEIGHTS = ("The text gives no W<sub>c</sub> or W<sub>η</sub> for its examples (\"we assume "
               "the gains at high frequency are adequate\", sec. 3.7.1), so (3.23)–(3.25) and "
               "(3.31)–(3.33) cannot be checked; only the disturbance conditions are.")


def _disturbance_checks(s: Section, loops: dict, W_s, where: str, text_says_pd=False):
    """(3.30) |L| > |W_s| where the weight constrains the loop (|W_s| >= 1) and the exact
    (3.28) |S W_s| < 1 at every frequency of OMEGA_CHECK. With integral action (2DOF, PID)
    both can hold everywhere; a PD's |L|/|W_s| -> 0 as ω -> 0, so any PD fails at low
    enough frequency. `text_says_pd`: the text claims (3.30) for the PD too (sec. 3.7.1),
    a claim that depends on the range, and the row says which."""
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
                        "text says of all three controllers", approx.holds,
                        "behaviour" if approx.holds else "not reproduced",
                        f"fails below {lo30:.3g} rad/s, holds on {lo30:.3g}..{top:.3g} rad/s "
                        f"(the plot starts at {PLOTTED:g} rad/s, where it holds"
                        f"{'' if lo30 <= PLOTTED else ' only in part'}); no PD can meet it on "
                        "the whole band: its |L|/|W_s| → 0 as ω → 0")
        else:
            s.claim(f"{label} {where} rejects the step disturbance: |S W_s| < 1 (3.28) at every "
                    "frequency", exact.holds, "behaviour",
                    f"checked on {grid}; smallest margin 1/|S W_s| {exact.worst:.3g} at "
                    f"{exact.w_worst:.3g} rad/s; the low-frequency form |L| > |W_s| (3.30) "
                    f"{'holds' if approx.holds else 'fails'} on the whole band |W_s| ≥ 1 "
                    f"({OMEGA_CHECK[0]:g}..{top:.3g} rad/s)")
    s.add(table(["loop", f"|L| > |W_s| (3.30) where |W_s| ≥ 1: {OMEGA_CHECK[0]:g}..{top:.3g} "
                 "rad/s", f"|S W_s| < 1 (3.28), {esc(grid)}", "smallest 1/|S W_s| (at rad/s)"],
                rows))


def _spans(c) -> str:
    return "; ".join(f"{a:.3g}..{b:.3g} rad/s" for a, b in c.failing)


def _bounds_hold(lp) -> bool:
    m = A.margins(lp)
    return m.gm >= m.gm_bound * (1 - 1e-9) and m.pm >= m.pm_bound - 1e-9 and \
        m.gm_lower <= m.gm_lower_bound * (1 + 1e-9)


# --------------------------------------------------------------------------- sections

def linear_models(ctx: Context) -> Section:
    """(4.5), (4.6), Table 4.4: joint models derived from the parameter files (2.8)."""
    s = Section("models", "Linear joint models (4.5), (4.6), Table 4.4")
    pr = ctx.printed["models"]
    s.p("Each model is derived by <code>twodof.joint_models(robot, mode='regulation')</code> "
        "(2.5)–(2.8), bounding H<sub>ii</sub>(q) and G<sub>i</sub>(q) numerically over the joint "
        "space, from the nominal parameters of Table 4.1 (planar robot) and Table A.2 (SCARA), "
        "no load. The dissertation prints them rounded to 4 decimals; the unrounded values are "
        "what its controller tables were computed with (see Table 4.6).")
    rows, ok = [], True
    cases = [("planar2", ["planar_joint1_den", "planar_joint2_den"]),
             ("scara4", [f"scara_joint{i}_den" for i in range(1, 5)])]
    for name, keys in cases:
        for m, key in zip(joint_models(robots.load(name, "nominal")), keys):
            r, comps = _compare_rows(f"{name} joint {m.joint + 1}", m.den, pr[key])
            rows += r
            ok &= all(c.agrees for c in comps)
    s.add(table(_CMP_HEAD, rows))
    loaded = joint_models(robots.load("planar2", "nominal").with_load(0.6, 3.0))
    s.p("Not printed, but needed for Table 4.3: the nominal planar models with the load "
        "mL = 0.6 kg, JL = 3 kg m² — " + "; ".join(
            f"joint {m.joint + 1}: {m.H_bar:.6g} s² + {m.G_bar:.6g}" for m in loaded) + ".")
    s.claim("(4.5), (4.6) and Table 4.4 come out of joint_models to every printed digit", ok,
            "reproduced", "each coefficient rounded to the 4 printed decimals")
    return s


def table_3_1(ctx: Context) -> Section:
    """Table 3.1 and figure 3.8: the double-integrator design of sec. 3.7.1."""
    s = Section("table-3-1", "Table 3.1 and figure 3.8 — 2DOF design on 1/s² (sec. 3.7.1)")
    pr = ctx.printed["table_3_1"]
    ctrl = lqr_2dof([1.0], [1.0, 0.0, 0.0], RHO, SIGMA, reference="step")     # (3.66), sec. 3.7.1
    s.p("Plant (3.66) c = 1, a = s², step reference, ρ = 10¹¹, σ = 10⁴; extended factorization "
        "(3.55), ā = a·s, q̂ = s − Re λ of the observer pair, ĥ monic in (3.58).")
    rows, comps = [], []
    for name in ("h", "q", "k"):
        r, c = _compare_rows(f"{name}(s)", getattr(ctrl, name), pr[name])
        rows += r
        comps += c
    s.add(table(_CMP_HEAD, rows))
    lp = A.loop(ctrl, name="2DOF")
    pd = A.loop(pd_from_bandwidth(30.0), plant=ctrl.plant, name="PD")        # Kp = 30², Kd = 60
    pid = A.loop(PID(900.0, 900.0, 60.0), plant=ctrl.plant, name="PID")      # Kp = Ki = 30², Kd = 60
    S_row, S_cmp = _value_row("‖S‖∞ (S̄)", lp.S_inf, pr["S_inf"])
    grid10 = float(lp.S.mag(np.arange(10.0, 1000.0, 10.0)).max())
    s.add(table(_CMP_HEAD[:1] + ["printed", "twodof", "rel. diff.", "digits"], [S_row]))
    s.p(f"‖S‖∞: twodof finds the supremum {lp.S_inf:.10f} at ω = {lp.S_peak.omega:.4f} rad/s "
        "(critical points of |S(jω)|², refined, checked against 40-digit arithmetic in the "
        f"tests). The printed 1.7382 is {100 * (lp.S_inf - 1.7382) / lp.S_inf:.2f} % below it, "
        "as a maximum over a frequency grid is (any grid gives a value at most the supremum: "
        f"a 10 rad/s grid gives {grid10:.4f}).")
    s.add(_margins_table({"2DOF": lp, "PD (30², 60)": pd, "PID (30², 30², 60)": pid}))
    W_s = A.disturbance_weight([1.0], [1.0, 0.0, 0.0], 2.0)                  # (3.69): 2/s³
    omega = np.logspace(-2, 4, 1200)
    s.figure(ctx.save(plots.loop_gain_figure({"2DOF": lp, "PD": pd, "PID": pid}, W_s, omega,
                                             "Fig. 3.8 — loop gain on 1/s², W_s = 2/s³"),
                      "fig3_8_loop_gain.png"),
             "Figure 3.8: |L(jω)| of 2DOF, PD and PID on the nominal double integrator and "
             "the disturbance weight |W_s| = |2/s³| (3.69).")
    w_low = 1.0
    s.claim("Table 3.1 comes out of lqr_2dof to every printed digit", all(c.agrees for c in comps),
            "reproduced", f"9 coefficients, largest relative difference "
            f"{max(c.rel_diff for c in comps):.1e}")
    telling = [c for c in comps if c.truncated != c.rounded]
    s.claim("the printed digits are truncated, not rounded", all(c.truncated for c in comps),
            "quantitative", "every coefficient truncated to its printed digits equals the "
            f"printed one; but only {len(telling)} of the {len(comps)} tell truncation from "
            "rounding (for the others both give the printed digits): "
            + ", ".join(sorted({f"{c.value:.11g} prints as {c.printed}" for c in telling})))
    s.claim("the printed S̄ = 1.7382 is the supremum of |S(jω)|", S_cmp.agrees, "not reproduced"
            if not S_cmp.agrees else "reproduced",
            f"twodof {lp.S_inf:.4f}: the printed value is "
            f"{100 * (lp.S_inf - 1.7382) / lp.S_inf:.2f} % below the supremum, consistent "
            "with a maximum over a frequency grid (the text does not say how it was found)")
    s.claim("‖S‖∞ ≤ 2 (3.19), the robustness requirement of the design", lp.S_inf <= 2,
            "quantitative", f"‖S‖∞ = {lp.S_inf:.4f}")
    s.claim("GM, PM satisfy the bounds (3.18) from S̄", _bounds_hold(lp), "sanity",
            "a theorem for every stable loop")
    _disturbance_checks(s, {"2DOF": lp, "PD": pd, "PID": pid}, W_s, "on 1/s²",
                        text_says_pd=True)
    s.p(_NO_WEIGHTS)
    low, high = omega[omega <= w_low], 1e4
    ratio_low = float(np.min(lp.L.mag(low) / pd.L.mag(low)))
    s.claim(f"2DOF |L| exceeds PD's at low frequency (ω ≤ {w_low} rad/s), as fig. 3.8 shows",
            ratio_low > 1, "sanity", f"smallest |L_2DOF|/|L_PD| below {w_low} rad/s "
            f"{ratio_low:.3g}: the 2DOF's integral action makes |L| grow one order faster as "
            "ω → 0")
    s.claim(f"2DOF |L| is below PD's at {high:g} rad/s, as fig. 3.8 shows",
            bool(lp.L.mag(high) < pd.L.mag(high)), "behaviour",
            f"{float(lp.L.mag(high)):.3g} vs {float(pd.L.mag(high)):.3g}")
    return s


def table_4_3(ctx: Context) -> Section:
    """Table 4.3 and figure 4.3: the planar robot's designs (sec. 4.3.2)."""
    s = Section("table-4-3", "Table 4.3 and figure 4.3 — planar robot designs (sec. 4.3.2)")
    pr = ctx.printed["table_4_3"]
    nominal = robots.load("planar2", "nominal")
    unloaded = joint_models(nominal)
    loaded = joint_models(nominal.with_load(0.6, 3.0))
    s.p("The text says these controllers were designed on the unloaded nominal models "
        "(4.5), (4.6) with ρ = 10¹¹, σ = 10⁴ (Table 4.2). They were not: the printed "
        "polynomials follow from the nominal models <b>with</b> the load mL = 0.6 kg, "
        "JL = 3 kg m² that the simulation attaches at 4 s. Both designs are shown.")
    rows, comps_loaded, comps_unloaded = [], [], []
    for j in range(2):
        cu = lqr_2dof(unloaded[j].num, unloaded[j].den, RHO, SIGMA)
        cl = lqr_2dof(loaded[j].num, loaded[j].den, RHO, SIGMA)
        for name in ("h", "q", "k"):
            key = f"{name}{j + 1}"
            for i, ptxt in enumerate(pr[key]):
                c_l = compare(getattr(cl, name)[i], ptxt)
                c_u = compare(getattr(cu, name)[i], ptxt)
                comps_loaded.append((key, i, c_l))
                comps_unloaded.append(c_u)
                power = len(pr[key]) - 1 - i
                rows.append([f"{key} [s<sup>{power}</sup>]", esc(ptxt),
                             fmt(float(getattr(cu, name)[i]), 10), f"{c_u.rel_diff:.2e}",
                             fmt(float(getattr(cl, name)[i]), 10), f"{c_l.rel_diff:.2e}",
                             _status(c_l)])
    s.add(table(["coefficient", "printed", "unloaded design", "rel. diff.", "loaded design",
                 "rel. diff.", "digits (loaded)"], rows))
    bad = [(k, i, c) for k, i, c in comps_loaded if not c.agrees]
    s.p("With the loaded models every printed digit agrees except the s coefficient of k₁: "
        f"the method gives {fmt(bad[0][2].value, 8) if bad else '—'}, printed 52.9512 "
        "(a typo for 52.9500, relative difference "
        f"{bad[0][2].rel_diff:.1e} if so)." if bad else "All digits agree.")
    loops, S_rows = {}, []
    for j in range(2):
        cl = lqr_2dof(loaded[j].num, loaded[j].den, RHO, SIGMA)
        on_loaded = A.loop(cl)
        on_unloaded = A.loop(cl, plant=tuple(unloaded[j]))
        loops[f"joint {j + 1}"] = on_loaded
        p = pr[f"S_inf{j + 1}"]
        cS = compare(on_loaded.S_inf, p)
        S_rows.append([f"joint {j + 1}", p, f"{on_loaded.S_inf:.5f}",
                       f"{cS.rel_diff:.2e}", _status(cS), f"{on_unloaded.S_inf:.5f}"])
        s.claim(f"the printed S̄ = {p} of joint {j + 1} is the supremum of |S(jω)|", cS.agrees,
                "reproduced" if cS.agrees else "not reproduced",
                f"twodof {on_loaded.S_inf:.4f} (loaded design, loaded model), "
                f"{100 * (on_loaded.S_inf - float(p)) / on_loaded.S_inf:.2f} % above the "
                "printed value, consistent with a maximum over a frequency grid")
    s.add(table(["", "printed S̄", "loaded design, loaded model", "rel. diff.", "digits",
                 "loaded design on (4.5)/(4.6)"], S_rows))
    s.p("The printed S̄ are near the loaded designs' suprema on the loaded models, below them "
        "as grid maxima are.")
    # fig. 4.3: joint 1 on (4.5) with the design the text describes, PD 2000 + 200 s
    c1 = lqr_2dof(unloaded[0].num, unloaded[0].den, RHO, SIGMA)
    lp = A.loop(c1, name="2DOF")
    pd = A.loop(PD(2000.0, 200.0), plant=tuple(unloaded[0]), name="PD")
    pid = A.loop(PID(2000.0, 1000.0, 200.0), plant=tuple(unloaded[0]), name="PID")
    W_s1 = A.disturbance_weight(*unloaded[0], 5.0)                         # (4.7)
    omega = np.logspace(-2, 4, 1200)
    s.figure(ctx.save(plots.loop_gain_figure({"2DOF": lp, "PD": pd, "PID": pid}, W_s1, omega,
                                             "Fig. 4.3 — planar joint 1, W_s1 = 5/(H̄11 s³ + Ḡ1 s)"),
                      "fig4_3_loop_gain.png"),
             "Figure 4.3: |L| of the joint-1 loop (4.5) with 2DOF (unloaded design), PD "
             "2000 + 200s and PID 2000 + 200s + 1000/s, and |W_s1| (4.7).")
    s.add(_margins_table({"2DOF joint 1 on (4.5)": lp, "PD on (4.5)": pd, "PID on (4.5)": pid}))
    only_k1 = [(k, i) for k, i, _ in bad] == [("k1", 1)]
    s.claim("Table 4.3 follows from the loaded nominal models to every printed digit except k₁",
            only_k1, "reproduced", f"{len(comps_loaded) - len(bad)} of {len(comps_loaded)} "
            "coefficients to every printed digit")
    s.claim("the printed k₁ = s² + 52.9512 s", not only_k1, "not reproduced",
            f"the method gives {bad[0][2].value:.7g} (relative difference "
            f"{bad[0][2].rel_diff:.1e}): a typo for 52.9500" if bad else "")
    s.claim("Table 4.3 follows from the unloaded models (4.5), (4.6), as the text says",
            all(c.agrees for c in comps_unloaded), "not reproduced",
            f"{sum(not c.agrees for c in comps_unloaded)} of {len(comps_unloaded)} coefficients "
            "differ; the loaded models give the table")
    _disturbance_checks(s, {"2DOF": lp, "PD": pd, "PID": pid}, W_s1, "on (4.5), W_s1 of (4.7)")
    s.p(_NO_WEIGHTS)
    return s


def table_4_6(ctx: Context) -> Section:
    """Table 4.6 and figure 4.7: the SCARA designs (sec. 4.4.2)."""
    s = Section("table-4-6", "Table 4.6 and figure 4.7 — SCARA designs (sec. 4.4.2)")
    pr = ctx.printed["table_4_6"]
    models = joint_models(robots.load("scara4", "nominal"))
    rho = [1e11, 1e11, 1e13, 1e11]                                        # Table 4.5
    ctrls = [lqr_2dof(m.num, m.den, rho[i], SIGMA) for i, m in enumerate(models)]
    s.p("Joint models from Table A.2 (unrounded: H̄11 = "
        f"{models[0].H_bar:.7f}, H̄22 = {models[1].H_bar:.6f}), ρ of Table 4.5, σ = 10⁴.")
    rows, comps = [], []
    for j in range(2):
        for name in ("h", "q", "k"):
            r, c = _compare_rows(f"{name}{j + 1}(s)", getattr(ctrls[j], name), pr[f"{name}{j + 1}"])
            rows += r
            comps += c
    s.add(table(_CMP_HEAD, rows))
    # with the rounded models of Table 4.4: which printed digits they miss
    rnd_rows, missed = [], []
    for j, a2 in enumerate((4.2359, 0.8411)):
        c = lqr_2dof([1.0], [a2, 0.0, 0.0], RHO, SIGMA)
        cs = [compare(getattr(c, name)[i], ptxt) for name in ("h", "q", "k")
              for i, ptxt in enumerate(pr[f"{name}{j + 1}"])]
        missed.append(sum(not x.agrees for x in cs))
        rnd_rows.append([f"joint {j + 1}, a = {a2} s² (unrounded {models[j].den[0]:.7f})",
                         f"{missed[-1]} of {len(cs)}", f"{max(x.rel_diff for x in cs):.2e}"])
    s.add(table(["design on the rounded Table 4.4 model", "coefficients missing a printed digit",
                 "largest rel. diff. to Table 4.6"], rnd_rows))
    s.p("With the unrounded inertias every printed digit agrees; with the 4-decimal models of "
        "Table 4.4 some do not, so the table was computed from the unrounded ones.")
    other = []
    for j in (2, 3):
        c = ctrls[j]
        other.append([f"joint {j + 1}", f"ρ = {rho[j]:g}", _poly_html(c.h), _poly_html(c.q),
                      _poly_html(c.k), f"{A.loop(c).S_inf:.4f}"])
    s.add(table(["joints 3, 4 (not printed)", "weight", "h(s)", "q(s)", "k(s)", "‖S‖∞"], other))
    loops = {f"joint {j + 1}": A.loop(c) for j, c in enumerate(ctrls)}
    s.add(_margins_table(loops))
    lp = A.loop(ctrls[0], name="2DOF")
    W_s1 = A.disturbance_weight(*models[0], 5.0)
    s.figure(ctx.save(plots.loop_gain_figure({"2DOF": lp}, W_s1, np.logspace(-2, 4, 1200),
                                             "Fig. 4.7 — SCARA joint 1, W_s = 5/(H̄11 s³)"),
                      "fig4_7_loop_gain.png"),
             "Figure 4.7: |L| of SCARA joint 1 with its 2DOF controller and the disturbance "
             "weight for a 5 N m step.")
    s.claim("Table 4.6 comes out of lqr_2dof to every printed digit (unrounded models)",
            all(c.agrees for c in comps), "reproduced",
            f"{len(comps)} coefficients, largest relative difference "
            f"{max(c.rel_diff for c in comps):.1e}")
    s.claim("Table 4.6 was computed from the unrounded models: the rounded ones of Table 4.4 "
            "miss printed digits", all(m > 0 for m in missed), "quantitative",
            ", ".join(f"joint {j + 1}: {m} coefficients differ" for j, m in enumerate(missed)))
    S = [lp_.S_inf for lp_ in loops.values()]
    s.claim("all four SCARA loops have ‖S‖∞ < 2 (sec. 4.4.2)", max(S) < 2, "quantitative",
            ", ".join(f"{v:.4f}" for v in S))
    s.p("Disturbance rejection for a 5 N m (N for joint 3) step on each joint, W_s = "
        "5/(H̄ s³ + Ḡ s): the text shows joint 1 (fig. 4.7) and says the others are similar.")
    for j, c in enumerate(ctrls):
        _disturbance_checks(s, {"2DOF": loops[f"joint {j + 1}"]},
                            A.disturbance_weight(*models[j], 5.0), f"on SCARA joint {j + 1}")
    s.p(_NO_WEIGHTS)
    return s


def chapter_5_design(ctx: Context) -> Section:
    """Sec. 5.3.3: the rigid- and rotor-stage designs on 1/s², figure 5.3."""
    s = Section("ch5-design", "Sec. 5.3.3 and figure 5.3 — cascade stage designs")
    pr = ctx.printed["chapter_5"]
    plant = ([1.0], [1.0, 0.0, 0.0])                                       # (5.12), (5.15)
    variants = {
        "(3.55) extended": dict(poles="extended"),
        "(3.56), δ_r = s + 10": dict(poles="separate", delta_r=[1.0, 10.0]),
    }
    rows, loops = [], {}
    for stage, rho in (("rigid stage ρ = 10⁹", 1e9), ("rotor stage ρ = 10¹¹", 1e11)):
        for vname, kw in variants.items():
            c = lqr_2dof(*plant, rho, SIGMA, **kw)
            lp = A.loop(c, name=vname)
            if rho == 1e9:
                loops[vname] = lp
            rows.append([esc(stage), esc(vname),
                         esc("; ".join(fmt(complex(p), 6) for p in c.closed_loop_poles)),
                         f"{lp.S_inf:.4f}"])
    s.add(table(["stage", "poles", "closed-loop poles (roots of δ̄F)", "‖S‖∞"], rows))
    s.p(f"Printed: rigid-stage poles [−125.74 ± 125.74j; −10], S̄ = {pr['S_inf']}. The poles are "
        "those of the (3.56) variant with δ_r = s + 10, whose ‖S‖∞ is about 1.32, not 1.723; "
        "(3.55) gives 1.79. No variant gives both printed numbers; the poles decide, since the "
        "variant matters for the cascade: with (3.55) the rotor loop (~68 rad/s) is no faster "
        "than the link loop and the cascade of chapter 5 loses stability (simulated in the "
        "next section).")
    sep = lqr_2dof(*plant, 1e9, SIGMA, poles="separate", delta_r=[1.0, 10.0])
    got = sorted(sep.closed_loop_poles, key=lambda z: (z.real, z.imag))
    rows, comps = [], []
    pp = pr["poles"]                                    # -125.74, 125.74 (+-j), -10
    for label, value, printed in (("pole pair, real part", got[0].real, pp[0]),
                                  ("pole pair, imaginary part", abs(got[0].imag), pp[1]),
                                  ("real pole", got[2].real, pp[2])):
        r, c = _value_row(label, value, printed)
        rows.append(r)
        comps.append(c)
    S_rows, S_comps = [], []
    for vname, lp in loops.items():
        r, c = _value_row(f"S̄, {vname}", lp.S_inf, pr["S_inf"])
        S_rows.append(r)
        S_comps.append(c)
    s.add(table(["rigid stage, (3.56) δ_r = s + 10", "printed", "twodof", "rel. diff.", "digits"],
                rows + S_rows))
    s.figure(ctx.save(plots.sensitivity_figure(loops, np.logspace(-1, 4, 1500),
                                               "Fig. 5.3 — sensitivity of the ideal rigid stage"),
                      "fig5_3_sensitivity.png"),
             "Figure 5.3: |S(jω)| of the linearized rigid subsystem 1/s² with the ρ = 10⁹ 2DOF "
             "controller, both pole variants.")
    s.claim("the (3.56) variant with δ_r = s + 10 gives the printed poles [−125.74 ± 125.74j; −10]",
            all(c.agrees for c in comps), "reproduced",
            f"largest relative difference {max(c.rel_diff for c in comps):.1e} (printed to 2 "
            "decimals)")
    s.claim("the printed S̄ = 1.723 comes out of one of the variants", any(c.agrees for c in
                                                                           S_comps),
            "not reproduced", "; ".join(f"{v}: {lp.S_inf:.4f}" for v, lp in loops.items())
            + ": no variant gives both printed numbers; the poles decide")
    return s


def table_4_7(ctx: Context) -> Section:
    """Table 4.7 and appendix C: the digital SCARA controllers (Tustin, T = 1 ms)."""
    from ..discrete import discretize
    s = Section("table-4-7", "Table 4.7 and appendix C — digital 2DOF controllers, Tustin at 1 ms")
    models = joint_models(robots.load("scara4", "nominal"))
    digital = [discretize(lqr_2dof(*models[j], RHO, SIGMA), 1e-3, "tustin") for j in (0, 1)]
    s.p("The Table 4.6 designs discretized by the trapezoidal rule (B.2) at T = 1 ms with "
        "<code>twodof.discretize(ctrl, 1e-3, 'tustin')</code>, coefficients in the unnormalized "
        "form of (B.2). Appendix C lists the same coefficients to 15 digits, as loaded into the "
        "robot's XOberon program.")
    for key, label in (("table_4_7", "Table 4.7"), ("appendix_c", "appendix C")):
        pr = ctx.printed[key]
        rows, comps = [], []
        for j, dc in enumerate(digital, start=1):
            for name in ("h", "q", "k"):
                r, c = _compare_rows(f"{name}{j}(z)", getattr(dc, name), pr[f"{name}{j}"])
                rows += r
                comps += c
        s.add(f"<h3>{esc(label)}</h3>")
        s.add(table(_CMP_HEAD, [[c.replace("s<sup>", "z<sup>").replace("[s]", "[z]")
                                 for c in row] for row in rows]))
        s.claim(f"{label} comes out of discretize to every printed digit",
                all(c.agrees for c in comps), "reproduced",
                f"{len(comps)} coefficients, largest relative difference "
                f"{max(c.rel_diff for c in comps):.1e}")
    return s


