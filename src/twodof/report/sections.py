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
from .. import designer, plots, robots
from ..pid import PD, PID, pd_from_bandwidth
from . import criteria as K
from .compare import compare, in_notation, load_printed
from .html import Section, esc, fmt, num, table

__all__ = ["Context", "Entry", "linear_models", "table_3_1", "table_4_3", "table_4_6",
           "table_4_7", "chapter_5_design", "rounding"]

RHO, SIGMA = 1e11, 1e4  # Tables 4.2, 4.5 (rho of SCARA joint 3 is 1e13)


@dataclass
class Context:
    """What a section needs: where to write figures, the printed values."""

    out: Path
    printed: dict = field(default_factory=load_printed)
    figures: list = field(default_factory=list)
    #: table -> (its Entries, its design inputs), for the rounding section
    digits: dict = field(default_factory=dict)
    #: step(text): called at each sub-step of a long section (progress)
    step: object = None

    def save(self, fig, name: str) -> str:
        plots.save(fig, self.out / name)
        self.figures.append(name)
        return name

    def progress(self, text: str):
        """Report a sub-step of the section being computed."""
        if self.step is not None:
            self.step(text)


@dataclass(frozen=True)
class Entry:
    """One printed coefficient beside ours. `kind` is "computed" (an output of the method:
    counted), "structural: ..." (exact by construction whatever the method computes: the
    monic 1 and k(0) = 0 of k, Tustin's −8, the zero s term of a model; shown, not
    counted) or "input: ..." (a value passed through from an input: not counted)."""

    label: str
    c: object                       #: its Comparison
    kind: str = "computed"

    @property
    def counted(self) -> bool:
        return self.kind == "computed"


def _status(c, kind="computed") -> str:
    if not c.agrees:
        return '<span class="bad">differs</span>'
    if kind != "computed":
        return f'<span class="na">{esc(kind)}, not counted</span>'
    if c.truncated and c.rounded:
        return '<span class="ok">all digits</span>'
    if c.truncated:
        return '<span class="ok">all digits (truncated)</span>'
    return '<span class="ok">all digits (rounded)</span>'


def _k_structure(name: str, i: int, n: int) -> str:
    """The structural entries of an analog k(s) = s² + k₁ s (monic, k(0) = 0 for zero
    steady-state error)."""
    if name.startswith("k") and i == 0:
        return "structural: k monic"
    if name.startswith("k") and i == n - 1:
        return "structural: k(0) = 0"
    return "computed"


def _tustin_structure(name: str, i: int, n: int) -> str:
    """k(z) of (B.2) from a monic k(s) with k(0) = 0: its z coefficient −8 k₁ + 2T² k₃ is
    −8 exactly."""
    return "structural: −8 k₁ + 2T² k₃ = −8" if name.startswith("k") and i == 1 else "computed"


def _compare_rows(label, ours, printed_list, kind=lambda i, n: "computed"):
    """Rows comparing coefficient arrays; returns (rows, Entries). `kind(i, n)` classes
    coefficient i of n."""
    rows, entries = [], []
    n = len(printed_list)
    for i, (v, p) in enumerate(zip(np.asarray(ours, float), printed_list)):
        c = compare(v, p)
        power = n - 1 - i
        mono = "1" if power == 0 else ("s" if power == 1 else f"s<sup>{power}</sup>")
        e = Entry(f"{label} [{mono}]", c, kind(i, n))
        entries.append(e)
        rows.append([f"{esc(label)} [{mono}]", esc(p), esc(in_notation(float(v), p)),
                     f"{c.rel_diff:.2e}", _status(c, e.kind)])
    return rows, entries


def _tally(entries) -> str:
    """What a digit claim counts: the computed coefficients, and the others apart."""
    counted = [e for e in entries if e.counted]
    agree = sum(e.c.agrees for e in counted)
    worst = max((e.c.rel_diff for e in counted), default=0.0)
    text = (f"{agree} of the {len(counted)} computed coefficients agree to every printed digit "
            f"(truncated or rounded: the text uses both, see 'How the text rounds'), largest "
            f"relative difference {worst:.1e}")
    apart = [e for e in entries if not e.counted]
    if apart:
        kinds = sorted({e.kind.split(": ", 1)[1] for e in apart})
        text += (f"; {len(apart)} more entries are exact by construction or inputs passed "
                 f"through ({'; '.join(kinds)}): shown, not counted")
    return text


def _compared(entries) -> dict:
    """The values a digit claim compares: its computed coefficients."""
    return {e.label: e.c.value for e in entries if e.counted}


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
    return (table(["loop", "‖S‖∞", "at ω (rad/s)", "GM", "GM bound ≥ S̄/(S̄−1)", "GM lower",
                   "bound ≤ S̄/(S̄+1)", "PM (deg)", "PM bound ≥ 2 asin(1/2S̄)"], rows)
            + "<p>GM ∞: the phase of L never crosses −180° above the crossover, so no gain "
              "increase destabilizes the loop; GM lower: the gain reduction that does "
              "(0: none does).</p>")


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
    return "; ".join(f"{a:.3g}..{b:.3g} rad/s" for a, b in c.failing)


def _bounds_hold(lp) -> bool:
    m = A.margins(lp)
    return m.gm >= m.gm_bound * (1 - 1e-9) and m.pm >= m.pm_bound - 1e-9 and \
        m.gm_lower <= m.gm_lower_bound * (1 + 1e-9)


# --------------------------------------------------------------------------- sections

def _model_kind(params: dict):
    """Classes a model coefficient: the s term of H s² + G is zero by the form (2.8); a
    value equal to a robot parameter is that input passed through (SCARA joint 4's
    H̄44 = J4)."""
    def kind(i, n, value):
        if i == 1:
            return "structural: no s term in (2.8)"
        same = [k for k, v in params.items() if v != 0 and abs(value - v) <= 1e-12 * abs(v)]
        return f"input: {same[0]} = {params[same[0]]:g}" if same else "computed"
    return kind


def linear_models(ctx: Context) -> Section:
    """(4.5), (4.6), Table 4.4: joint models derived from the parameter files (2.8)."""
    s = Section("models", "Linear joint models (4.5), (4.6), Table 4.4")
    pr = ctx.printed["models"]
    s.p("Each model is derived by <code>twodof.joint_models(robot, mode='regulation')</code> "
        "(2.5)–(2.8), bounding H<sub>ii</sub>(q) and G<sub>i</sub>(q) numerically over the joint "
        "space, from the nominal parameters of Table 4.1 (planar robot) and Table A.2 (SCARA), "
        "no load. The dissertation prints them rounded to 4 decimals; the unrounded values are "
        "what its controller tables were computed with (see Table 4.6).")
    rows, entries, inputs = [], [], {}
    cases = [("planar2", ["planar_joint1_den", "planar_joint2_den"]),
             ("scara4", [f"scara_joint{i}_den" for i in range(1, 5)])]
    for name, keys in cases:
        robot = robots.load(name, "nominal")
        params = {k: float(v) for k, v in robot.params.items()}
        inputs.update({f"{name}.{k}": v for k, v in params.items()})
        kind = _model_kind(params)
        for m, key in zip(designer.models(robot), keys):
            den = np.asarray(m.den, float)
            r, e = _compare_rows(f"{name} joint {m.joint + 1}", den, pr[key],
                                 lambda i, n, den=den: kind(i, n, float(den[i])))
            rows += r
            entries += e
    s.add(table(_CMP_HEAD, rows))
    ctx.digits["(4.5), (4.6), Table 4.4"] = (entries, inputs)
    loaded = designer.models(robots.load("planar2", "nominal").with_load(0.6, 3.0))
    s.p("Not printed, but needed for Table 4.3: the nominal planar models with the load "
        "mL = 0.6 kg, JL = 3 kg m² — " + "; ".join(
            f"joint {m.joint + 1}: {fmt(m.H_bar, 6)} s² + {fmt(m.G_bar, 6)}" for m in loaded)
        + ".")
    counted = [e for e in entries if e.counted]
    s.claim("(4.5), (4.6) and Table 4.4 come out of joint_models to every printed digit, "
            "rounded", all(e.c.rounded for e in entries), "reproduced",
            "criterion: each coefficient rounded (not truncated) to the printed decimals equals "
            f"the printed value, as (4.5) and Table 4.4 print them (5.74037 → 5.7404); "
            f"{sum(e.c.rounded for e in counted)} of the {len(counted)} computed coefficients "
            f"do; {len(entries) - len(counted)} more are the zero s terms of the form (2.8) or "
            "an input passed through (SCARA joint 4's H̄44 = J4 = 0.1): shown, not counted",
            inputs=inputs, compared=_compared(entries))
    return s


def table_3_1(ctx: Context) -> Section:
    """Table 3.1 and figure 3.8: the double-integrator design of sec. 3.7.1."""
    s = Section("table-3-1", "Table 3.1 and figure 3.8 — 2DOF design on 1/s² (sec. 3.7.1)")
    pr = ctx.printed["table_3_1"]
    ctrl = designer.plant([1.0], [1.0, 0.0, 0.0], RHO, SIGMA, reference="step")     # (3.66), sec. 3.7.1
    inputs = {"c": [1.0], "a": [1.0, 0.0, 0.0], "rho": RHO, "sigma": SIGMA}
    s.p("Plant (3.66) c = 1, a = s², step reference, ρ = 10¹¹, σ = 10⁴; extended factorization "
        "(3.55), ā = a·s, q̂ = s − Re λ of the observer pair, ĥ monic in (3.58).")
    rows, entries = [], []
    for name in ("h", "q", "k"):
        r, e = _compare_rows(f"{name}(s)", getattr(ctrl, name), pr[name],
                             lambda i, n, name=name: _k_structure(name, i, n))
        rows += r
        entries += e
    s.add(table(_CMP_HEAD, rows))
    ctx.digits["Table 3.1"] = (entries, inputs)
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
    s.claim("Table 3.1 comes out of lqr_2dof to every printed digit",
            all(e.c.agrees for e in entries), "reproduced", _tally(entries), inputs=inputs,
            compared=_compared(entries))
    s.claim("the printed S̄ = 1.7382 is the supremum of |S(jω)|", S_cmp.agrees, "not reproduced"
            if not S_cmp.agrees else "reproduced",
            f"twodof {lp.S_inf:.4f}: the printed value is "
            f"{100 * (lp.S_inf - 1.7382) / lp.S_inf:.2f} % below the supremum, consistent "
            "with a maximum over a frequency grid (the text does not say how it was found)",
            inputs=inputs, compared={"S_inf": lp.S_inf})
    s.claim("‖S‖∞ ≤ 2 (3.19), the robustness requirement of the design", lp.S_inf <= 2,
            "quantitative", f"‖S‖∞ = {lp.S_inf:.4f} against the text's bound 2; ‖S‖∞ is checked "
            "against 40-digit arithmetic in the tests", inputs=inputs,
            compared={"S_inf": lp.S_inf})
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
            K.less(float(lp.L.mag(high)), float(pd.L.mag(high)), "|L| 2DOF", "PD"),
            "behaviour")
    return s


def _model_inputs(models, prefix="") -> dict:
    return {f"{prefix}joint {m.joint + 1} {k}": v for m in models
            for k, v in (("H_bar", m.H_bar), ("G_bar", m.G_bar))}


def table_4_3(ctx: Context) -> Section:
    """Table 4.3 and figure 4.3: the planar robot's designs (sec. 4.3.2)."""
    s = Section("table-4-3", "Table 4.3 and figure 4.3 — planar robot designs (sec. 4.3.2)")
    pr = ctx.printed["table_4_3"]
    nominal = robots.load("planar2", "nominal")
    unloaded = designer.models(nominal)
    loaded = designer.models(nominal.with_load(0.6, 3.0))
    inputs = {"rho": RHO, "sigma": SIGMA, "mL": 0.6, "JL": 3.0, **_model_inputs(loaded)}
    s.p("The text says these controllers were designed on the unloaded nominal models "
        "(4.5), (4.6) with ρ = 10¹¹, σ = 10⁴ (Table 4.2). They were not: the printed "
        "polynomials follow from the nominal models <b>with</b> the load mL = 0.6 kg, "
        "JL = 3 kg m² that the simulation attaches at 4 s. Both designs are shown.")
    rows, ent_loaded, ent_unloaded = [], [], []
    for j in range(2):
        cu = designer.plant(unloaded[j].num, unloaded[j].den, RHO, SIGMA)
        cl = designer.plant(loaded[j].num, loaded[j].den, RHO, SIGMA)
        for name in ("h", "q", "k"):
            key = f"{name}{j + 1}"
            for i, ptxt in enumerate(pr[key]):
                c_l = compare(getattr(cl, name)[i], ptxt)
                c_u = compare(getattr(cu, name)[i], ptxt)
                kind = _k_structure(name, i, len(pr[key]))
                power = len(pr[key]) - 1 - i
                label = f"{key} [s<sup>{power}</sup>]"
                ent_loaded.append(Entry(f"{key} [s^{power}]", c_l, kind))
                ent_unloaded.append(Entry(f"{key} [s^{power}]", c_u, kind))
                rows.append([label, esc(ptxt), fmt(float(getattr(cu, name)[i]), 10),
                             f"{c_u.rel_diff:.2e}", fmt(float(getattr(cl, name)[i]), 10),
                             f"{c_l.rel_diff:.2e}", _status(c_l, kind)])
    s.add(table(["coefficient", "printed", "unloaded design", "rel. diff.", "loaded design",
                 "rel. diff.", "digits (loaded)"], rows))
    ctx.digits["Table 4.3"] = ([e for e in ent_loaded if e.c.agrees], inputs)
    bad = [e for e in ent_loaded if not e.c.agrees]
    s.p("With the loaded models every printed digit agrees except the s coefficient of k₁: "
        f"the method gives {fmt(bad[0].c.value, 8) if bad else '—'}, printed 52.9512 "
        "(a typo for 52.9500, relative difference "
        f"{bad[0].c.rel_diff:.1e} if so)." if bad else "All digits agree.")
    loops, S_rows = {}, []
    for j in range(2):
        cl = designer.plant(loaded[j].num, loaded[j].den, RHO, SIGMA)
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
                "printed value, consistent with a maximum over a frequency grid",
                inputs=inputs, compared={"S_inf": on_loaded.S_inf})
    s.add(table(["", "printed S̄", "loaded design, loaded model", "rel. diff.", "digits",
                 "loaded design on (4.5)/(4.6)"], S_rows))
    s.p("The printed S̄ are near the loaded designs' suprema on the loaded models, below them "
        "as grid maxima are.")
    # fig. 4.3: joint 1 on (4.5) with the design the text describes, PD 2000 + 200 s
    c1 = designer.plant(unloaded[0].num, unloaded[0].den, RHO, SIGMA)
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
    only_k1 = [e.label for e in bad] == ["k1 [s^1]"]
    s.claim("Table 4.3 follows from the loaded nominal models to every printed digit except k₁",
            only_k1, "reproduced", _tally(ent_loaded), inputs=inputs,
            compared=_compared([e for e in ent_loaded if e.c.agrees]))
    s.claim("the printed k₁ = s² + 52.9512 s", not only_k1, "not reproduced",
            f"the method gives {bad[0].c.value:.7g} (relative difference "
            f"{bad[0].c.rel_diff:.1e}): a typo for 52.9500" if bad else "",
            inputs=inputs, compared={"k1 [s^1]": bad[0].c.value} if bad else {})
    counted_u = [e for e in ent_unloaded if e.counted]
    s.claim("Table 4.3 follows from the unloaded models (4.5), (4.6), as the text says",
            all(e.c.agrees for e in ent_unloaded), "not reproduced",
            f"{sum(not e.c.agrees for e in counted_u)} of the {len(counted_u)} computed "
            "coefficients differ (the structural k monic, k(0) = 0 are not counted); the loaded "
            "models give the table", inputs={"rho": RHO, "sigma": SIGMA,
                                             **_model_inputs(unloaded)},
            compared=_compared(ent_unloaded))
    _disturbance_checks(s, {"2DOF": lp, "PD": pd, "PID": pid}, W_s1, "on (4.5), W_s1 of (4.7)")
    s.p(_NO_WEIGHTS)
    return s


def table_4_6(ctx: Context) -> Section:
    """Table 4.6 and figure 4.7: the SCARA designs (sec. 4.4.2)."""
    s = Section("table-4-6", "Table 4.6 and figure 4.7 — SCARA designs (sec. 4.4.2)")
    pr = ctx.printed["table_4_6"]
    models = designer.models(robots.load("scara4", "nominal"))
    rho = [1e11, 1e11, 1e13, 1e11]                                        # Table 4.5
    ctrls = [designer.plant(m.num, m.den, rho[i], SIGMA) for i, m in enumerate(models)]
    s.p("Joint models from Table A.2 (unrounded: H̄11 = "
        f"{models[0].H_bar:.7f}, H̄22 = {models[1].H_bar:.6f}), ρ of Table 4.5, σ = 10⁴.")
    inputs = {"rho": RHO, "sigma": SIGMA, **_model_inputs(models[:2])}
    rows, entries = [], []
    for j in range(2):
        for name in ("h", "q", "k"):
            r, e = _compare_rows(f"{name}{j + 1}(s)", getattr(ctrls[j], name), pr[f"{name}{j + 1}"],
                                 lambda i, n, name=name: _k_structure(name, i, n))
            rows += r
            entries += e
    s.add(table(_CMP_HEAD, rows))
    ctx.digits["Table 4.6"] = (entries, inputs)
    # with the rounded models of Table 4.4: which printed digits they miss
    rnd_rows, missed, rnd_compared = [], [], {}
    for j, a2 in enumerate((4.2359, 0.8411)):
        c = designer.plant([1.0], [a2, 0.0, 0.0], RHO, SIGMA)
        cs = [(f"{name}{j + 1} [{i}]", compare(getattr(c, name)[i], ptxt),
               _k_structure(name, i, len(pr[f"{name}{j + 1}"])))
              for name in ("h", "q", "k") for i, ptxt in enumerate(pr[f"{name}{j + 1}"])]
        cs = [(lab, x) for lab, x, kind in cs if kind == "computed"]
        rnd_compared.update({f"rounded model, {lab}": x.value for lab, x in cs})
        missed.append(sum(not x.agrees for _, x in cs))
        rnd_rows.append([f"joint {j + 1}, a = {a2} s² (unrounded {models[j].den[0]:.7f})",
                         f"{missed[-1]} of {len(cs)}", f"{max(x.rel_diff for _, x in cs):.2e}"])
    s.add(table(["design on the rounded Table 4.4 model", "computed coefficients missing a "
                 "printed digit", "largest rel. diff. to Table 4.6"], rnd_rows))
    s.p("With the unrounded inertias every printed digit agrees; with the 4-decimal models of "
        "Table 4.4 some do not, so the table was computed from the unrounded ones.")
    other = []
    for j in (2, 3):
        c = ctrls[j]
        other.append([f"joint {j + 1}", f"ρ = {rho[j]:g}", _poly_html(c.h), _poly_html(c.q),
                      _poly_html(c.k), f"{A.loop(c).S_inf:.4f}"])
    s.add(table(["joints 3, 4 (not printed)", "weight", "h(s)", "q(s)", "k(s)", "‖S‖∞"], other,
                text=(2, 3, 4)))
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
            all(e.c.agrees for e in entries), "reproduced", _tally(entries), inputs=inputs,
            compared=_compared(entries))
    s.claim("Table 4.6 was computed from the unrounded models: the rounded ones of Table 4.4 "
            "miss printed digits", all(m > 0 for m in missed), "quantitative",
            ", ".join(f"joint {j + 1}: {m} computed coefficients differ"
                      for j, m in enumerate(missed)),
            inputs={"rho": RHO, "sigma": SIGMA, "a1 (Table 4.4)": 4.2359,
                    "a2 (Table 4.4)": 0.8411}, compared=rnd_compared)
    S = [lp_.S_inf for lp_ in loops.values()]
    s.claim("all four SCARA loops have ‖S‖∞ < 2 (sec. 4.4.2)", max(S) < 2, "quantitative",
            ", ".join(f"{v:.4f}" for v in S) + " against the text's bound 2",
            inputs={"rho": rho, "sigma": SIGMA, **_model_inputs(models)},
            compared={f"S_inf joint {j + 1}": v for j, v in enumerate(S)})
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
    delta_r = [1.0, 10.0]              # chosen by the report: the text never states δ_r
    variants = {
        "(3.55) extended": dict(poles="extended"),
        "(3.56), δ_r = s + 10": dict(poles="separate", delta_r=delta_r),
    }
    rows, loops = [], {}
    for stage, rho in (("rigid stage ρ = 10⁹", 1e9), ("rotor stage ρ = 10¹¹", 1e11)):
        for vname, kw in variants.items():
            c = designer.plant(*plant, rho, SIGMA, **kw)
            lp = A.loop(c, name=vname)
            if rho == 1e9:
                loops[vname] = lp
            rows.append([esc(stage), esc(vname),
                         esc("; ".join(fmt(complex(p), 6) for p in c.closed_loop_poles)),
                         f"{lp.S_inf:.4f}"])
    s.add(table(["stage", "poles", "closed-loop poles (roots of δ̄F)", "‖S‖∞"], rows, text=(2,)))
    s.p(f"Printed: rigid-stage poles [−125.74 ± 125.74j; −10], S̄ = {pr['S_inf']}. The text "
        "never says how it placed the real pole. In the (3.56) variant δ̄F = δF·δ_r, the "
        "report <b>chooses</b> δ_r = s + 10, so the pole −10 is an input, not a result. Only "
        "the pair −125.74 ± 125.74j comes out of the method (the LQR pair of 1/s² at "
        "ρ = 10⁹: ±ρ<sup>1/4</sup>/√2 = 125.743). That variant's ‖S‖∞ is about 1.32, not "
        "1.723; (3.55) gives 1.79 with other poles (table above). So no variant gives the "
        "printed design, poles and S̄ together. The report runs (3.56): the variant matters for the "
        "cascade, because with (3.55) the rotor loop (~68 rad/s) is no faster than the link "
        "loop and the cascade of chapter 5 loses stability (simulated in the next section).")
    sep = designer.plant(*plant, 1e9, SIGMA, poles="separate", delta_r=delta_r)
    got = sorted(sep.closed_loop_poles, key=lambda z: (z.real, z.imag))
    rows, comps = [], []
    pp = pr["poles"]                                    # -125.74, 125.74 (+-j), -10
    for label, value, printed in (("pole pair, real part", got[0].real, pp[0]),
                                  ("pole pair, imaginary part", abs(got[0].imag), pp[1])):
        r, c = _value_row(label, value, printed)
        rows.append(r)
        comps.append(c)
    real = [z.real for z in got if abs(z.imag) < 1e-9]
    rows.append(["real pole", esc(pp[2]), esc(fmt(real[0], 6) if real else "—"), "—",
                 '<span class="na">the input δ_r = s + 10: not compared</span>'])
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
    inputs = {"rho": 1e9, "sigma": SIGMA, "delta_r root": -delta_r[1] / delta_r[0]}
    s.claim("the printed pole pair −125.74 ± 125.74j is the LQR pair of the (3.56) variant at "
            "ρ = 10⁹", all(c.agrees for c in comps), "quantitative",
            f"criterion: the printed 2 decimals; largest relative difference "
            f"{max(c.rel_diff for c in comps):.1e}. Not counted as a reproduction of the printed "
            "design: the variant was chosen (of two) to give this pair, the real pole −10 is "
            "the chosen δ_r, and the same sentence's S̄ is not given (next claim)",
            inputs=inputs, compared={"pair": complex(got[0])})
    s.claim("the printed rigid-stage design, poles [−125.74 ± 125.74j; −10] with S̄ = 1.723, "
            "comes out of one of the variants", any(c.agrees for c in S_comps),
            "not reproduced", "; ".join(f"{v}: ‖S‖∞ {lp.S_inf:.4f}" for v, lp in loops.items())
            + f": the (3.56) variant that gives the pair is "
            f"{100 * abs(loops['(3.56), δ_r = s + 10'].S_inf - 1.723) / 1.723:.0f} % below the "
            "printed S̄; (3.55) gives neither the pair nor S̄",
            inputs=inputs, compared={f"S_inf {v}": lp.S_inf for v, lp in loops.items()})
    # the PD of sec. 5.3.3: Kp = w_ri², Kd = 2 w_ri with w_ri = 20 on 1/s²
    w_ri = float(pr["pd_w_ri"])
    Kp, Kd = w_ri ** 2, 2 * w_ri
    pd_poles = np.sort(np.roots([1.0, Kd, Kp]).real)        # s² + Kd s + Kp (exact double root)
    s.add(table(["rigid-stage PD (sec. 5.3.3)", "printed", "from the printed gains"],
                [["w_ri", esc(pr["pd_w_ri"]), "—"],
                 ["Kp = w_ri², Kd = 2 w_ri", "—", f"{Kp:g}, {Kd:g}"],
                 ["closed-loop poles on 1/s²", esc("; ".join(pr["pd_poles"])),
                  esc("; ".join(fmt(float(p), 6) for p in pd_poles))]]))
    s.p(f"The text's own numbers disagree here. With w_ri = {w_ri:g} it gives Kp = {Kp:g}, "
        f"Kd = {Kd:g}, and on 1/s² these put the poles at the roots of s² + {Kd:g} s + {Kp:g} = "
        f"(s + {w_ri:g})²: a double pole at −{w_ri:g}, not the printed [−10; −10]. The printed "
        f"poles would need w_ri = 10 (Kp = 100, Kd = 20). The simulation runs the gains as "
        f"printed (scenario planar-flexible, rigid_w = {w_ri:g}).")
    s.claim("the rigid-stage PD (Kp = w_ri², Kd = 2 w_ri, w_ri = 20) has the printed poles "
            "[−10; −10] (sec. 5.3.3)", bool(np.allclose(pd_poles, [-10.0, -10.0])),
            "not reproduced", f"s² + {Kd:g} s + {Kp:g} has the double root "
            f"{fmt(float(pd_poles[0]), 6)}: the text's gains and its poles disagree",
            inputs={"Kp": Kp, "Kd": Kd},
            compared={f"pole {i + 1}": float(p) for i, p in enumerate(pd_poles)})
    return s


def table_4_7(ctx: Context) -> Section:
    """Table 4.7 and appendix C: the digital SCARA controllers (Tustin, T = 1 ms)."""
    from ..control.digitize import discretize
    s = Section("table-4-7", "Table 4.7 and appendix C — digital 2DOF controllers, Tustin at 1 ms")
    models = designer.models(robots.load("scara4", "nominal"))
    analog = [designer.plant(*models[j], RHO, SIGMA) for j in (0, 1)]
    digital = [discretize(c, 1e-3, "tustin") for c in analog]
    inputs = {"T": 1e-3, **{f"{n}{j + 1}(s)": list(map(float, getattr(c, n)))
                            for j, c in enumerate(analog) for n in ("h", "q", "k")}}
    s.p("The Table 4.6 designs discretized by the trapezoidal rule (B.2) at T = 1 ms with "
        "<code>twodof.discretize(ctrl, 1e-3, 'tustin')</code>, coefficients in the unnormalized "
        "form of (B.2). Appendix C lists the same coefficients to 15 digits, as loaded into the "
        "robot's XOberon program.")
    for key, label in (("table_4_7", "Table 4.7"), ("appendix_c", "appendix C")):
        pr = ctx.printed[key]
        rows, entries = [], []
        for j, dc in enumerate(digital, start=1):
            for name in ("h", "q", "k"):
                r, e = _compare_rows(f"{name}{j}(z)", getattr(dc, name), pr[f"{name}{j}"],
                                     lambda i, n, name=name: _tustin_structure(name, i, n))
                rows += r
                entries += e
        ctx.digits[label] = (entries, inputs)
        s.add(f"<h3>{esc(label)}</h3>")
        s.add(table(_CMP_HEAD, [[c.replace("s<sup>", "z<sup>").replace("[s]", "[z]")
                                 for c in row] for row in rows]))
        s.claim(f"{label} comes out of discretize to every printed digit",
                all(e.c.agrees for e in entries), "reproduced", _tally(entries), inputs=inputs,
                compared=_compared(entries))
    return s


def rounding(ctx: Context) -> Section:
    """How the text rounds: per printed table, the values that tell the two rules apart.

    Reads the Entries the digit tables left in ctx.digits: they come before it in
    SECTIONS."""
    s = Section("rounding", "How the text rounds its printed digits")
    s.p("A printed value agrees when its computed value, truncated <i>or</i> rounded to the "
        "printed digits, gives it. Most values cannot tell the two rules apart; the ones "
        "below can, and they show that the text does not print by one rule: its "
        "controller tables are truncated, its models and the 15 digits of appendix C rounded. "
        "Values exact by construction (a monic 1, k(0) = 0, Tustin's −8, the zero s terms) "
        "tell nothing and are left out.")
    rows = []
    for label, (entries, inputs) in ctx.digits.items():
        counted = [e for e in entries if e.counted and e.c.agrees]
        trunc = {e.c.printed: e for e in counted if e.c.truncated and not e.c.rounded}
        rnd = {e.c.printed: e for e in counted if e.c.rounded and not e.c.truncated}
        both = sum(e.c.truncated and e.c.rounded for e in counted)

        def show(d):
            return "; ".join(f"{in_notation(e.c.value, p, 3)} → {p}" for p, e in d.items()) or "—"
        rows.append([esc(label), esc(show(trunc)), esc(show(rnd)), f"{both}"])
        if not (trunc or rnd):
            continue
        rule = "truncated" if len(trunc) >= len(rnd) else "rounded"
        telling = trunc if rule == "truncated" else rnd
        against = rnd if rule == "truncated" else trunc
        s.claim(f"{label}: the printed digits are {rule}", not against, "quantitative",
                f"decided by the distinct printed values that tell the rules apart: "
                f"{len(telling)} {'gives' if len(telling) == 1 else 'give'} the printed digits "
                f"only {rule}"
                + (f", {len(against)} only the other way" if against else ", none the other way")
                + f"; the other {both} computed values agree either way", inputs=inputs,
                compared={p: e.c.value for p, e in {**trunc, **rnd}.items()})
    s.add(table(["table", "only truncation gives the printed digits",
                 "only rounding gives them", "values both give"], rows, text=(1, 2)))
    return s
