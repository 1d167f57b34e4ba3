"""The sections of ``twodof reproduce`` for the designs of chapters 3 and 4: one
function per table or figure group of the dissertation (the chapter-5 stage designs
are in :mod:`twodof.report.chapter5`, the simulated experiments in
:mod:`twodof.report.experiments`; the rows of the digit tables are
:mod:`twodof.report.digits`, the loop conditions :mod:`twodof.report.loops`). Each
takes a :class:`Context` and returns a :class:`~twodof.report.html.Section`; the
order of the report is the one list :data:`twodof.report.SECTIONS`.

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
from ..control.digitize import discretize
from ..pid import PD, PID, pd_from_bandwidth
from . import criteria as K
from .compare import compare, in_notation, load_printed
from .digits import (CMP_HEAD, Entry, compare_rows, compared_values, k_structure, status, tally,
                     tustin_structure, value_row)
from .html import Section, esc, fmt, table
from .loops import NO_WEIGHTS, bounds_hold, disturbance_checks, margins_table

__all__ = ["Context", "linear_models", "table_3_1", "table_4_3", "table_4_6", "table_4_7",
           "rounding"]

RHO, SIGMA = 1e11, 1e4  # Tables 4.2, 4.5 (rho of SCARA joint 3 is 1e13)


@dataclass
class Context:
    """What a section needs: where to write figures, the printed values.

    Attributes
    ----------
    out : pathlib.Path
        The report's directory; figures are written into it.
    printed : dict, optional
        The dissertation's printed values (:func:`~twodof.report.compare.load_printed`).
    figures : list of str, optional
        The file names of the figures written so far.
    digits : dict, optional
        Table label -> (its :class:`~twodof.report.digits.Entry` list, its design
        inputs), left by the digit tables for :func:`rounding`.
    step : callable, optional
        ``step(text)``, called at each sub-step of a long section (progress); None:
        none.
    """

    out: Path
    printed: dict = field(default_factory=load_printed)
    figures: list = field(default_factory=list)
    #: table -> (its Entries, its design inputs), for the rounding section
    digits: dict = field(default_factory=dict)
    #: step(text): called at each sub-step of a long section (progress)
    step: object = None

    def save(self, fig, name: str) -> str:
        """Write a figure into the report's directory and record its name.

        Parameters
        ----------
        fig : matplotlib.figure.Figure
            The figure (PNG at 120 dpi for a ``.png`` name).
        name : str
            Its file name inside ``out``.

        Returns
        -------
        str
            `name`, for ``Section.figure``.
        """
        plots.save(fig, self.out / name)
        self.figures.append(name)
        return name

    def progress(self, text: str):
        """Report a sub-step of the section being computed.

        Parameters
        ----------
        text : str
            What the sub-step does ("simulating planar-rigid: 2dof, pd, pid"); passed to
            :attr:`step`, if there is one.
        """
        if self.step is not None:
            self.step(text)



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
    """(4.5), (4.6), Table 4.4: joint models derived from the parameter files (2.8).

    Parameters
    ----------
    ctx : Context
        The report's context: the printed values, where the figures go.

    Returns
    -------
    Section
        The models' coefficients beside the printed ones, the loaded planar models Table 4.3
        needs, and the digit claim.

    References
    ----------
    Bisso (1999), (2.5)–(2.8), (4.5), (4.6), Tables 4.1, 4.4, A.2.
    """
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
            r, e = compare_rows(f"{name} joint {m.joint + 1}", den, pr[key],
                                 lambda i, n, den=den: kind(i, n, float(den[i])))
            rows += r
            entries += e
    s.add(table(CMP_HEAD, rows))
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
            inputs=inputs, compared=compared_values(entries))
    return s


def table_3_1(ctx: Context) -> Section:
    """Table 3.1 and figure 3.8: the double-integrator design of sec. 3.7.1.

    Parameters
    ----------
    ctx : Context
        The report's context: the printed values, where the figures go.

    Returns
    -------
    Section
        Table 3.1 beside the design, ‖S‖∞, the margins of 2DOF, PD and PID, figure 3.8 and
        the disturbance conditions, with their claims.

    References
    ----------
    Bisso (1999), sec. 3.7.1, (3.17)–(3.19), (3.28), (3.30), (3.66), (3.69), Table 3.1,
    fig. 3.8.
    """
    s = Section("table-3-1", "Table 3.1 and figure 3.8 — 2DOF design on 1/s² (sec. 3.7.1)")
    pr = ctx.printed["table_3_1"]
    ctrl = designer.plant([1.0], [1.0, 0.0, 0.0], RHO, SIGMA, reference="step")  # (3.66), 3.7.1
    inputs = {"c": [1.0], "a": [1.0, 0.0, 0.0], "rho": RHO, "sigma": SIGMA}
    s.p("Plant (3.66) c = 1, a = s², step reference, ρ = 10¹¹, σ = 10⁴; extended factorization "
        "(3.55), ā = a·s, q̂ = s − Re λ of the observer pair, ĥ monic in (3.58).")
    rows, entries = [], []
    for name in ("h", "q", "k"):
        r, e = compare_rows(f"{name}(s)", getattr(ctrl, name), pr[name],
                             lambda i, n, name=name: k_structure(name, i, n))
        rows += r
        entries += e
    s.add(table(CMP_HEAD, rows))
    ctx.digits["Table 3.1"] = (entries, inputs)
    lp = A.loop(ctrl, name="2DOF")
    pd = A.loop(pd_from_bandwidth(30.0), plant=ctrl.plant, name="PD")        # Kp = 30², Kd = 60
    pid = A.loop(PID(900.0, 900.0, 60.0), plant=ctrl.plant, name="PID")  # Kp = Ki = 30², Kd = 60
    S_row, S_cmp = value_row("‖S‖∞ (S̄)", lp.S_inf, pr["S_inf"])
    grid10 = float(lp.S.mag(np.arange(10.0, 1000.0, 10.0)).max())
    s.add(table(CMP_HEAD[:1] + ["printed", "twodof", "rel. diff.", "digits"], [S_row]))
    s.p(f"‖S‖∞: twodof finds the supremum {lp.S_inf:.10f} at ω = {lp.S_peak.omega:.4f} rad/s "
        "(critical points of |S(jω)|², refined, checked against 40-digit arithmetic in the "
        f"tests). The printed 1.7382 is {100 * (lp.S_inf - 1.7382) / lp.S_inf:.2f} % below it, "
        "as a maximum over a frequency grid is (any grid gives a value at most the supremum: "
        f"a 10 rad/s grid gives {grid10:.4f}).")
    s.add(margins_table({"2DOF": lp, "PD (30², 60)": pd, "PID (30², 30², 60)": pid}))
    W_s = A.disturbance_weight([1.0], [1.0, 0.0, 0.0], 2.0)                  # (3.69): 2/s³
    omega = np.logspace(-2, 4, 1200)
    s.figure(ctx.save(plots.loop_gain_figure({"2DOF": lp, "PD": pd, "PID": pid}, W_s, omega,
                                             "Fig. 3.8 — loop gain on 1/s², W_s = 2/s³"),
                      "fig3_8_loop_gain.png"),
             "Figure 3.8: |L(jω)| of 2DOF, PD and PID on the nominal double integrator and "
             "the disturbance weight |W_s| = |2/s³| (3.69).")
    w_low = 1.0
    s.claim("Table 3.1 comes out of lqr_2dof to every printed digit",
            all(e.c.agrees for e in entries), "reproduced", tally(entries), inputs=inputs,
            compared=compared_values(entries))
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
    s.claim("GM, PM satisfy the bounds (3.18) from S̄", bounds_hold(lp), "sanity",
            "a theorem for every stable loop")
    disturbance_checks(s, {"2DOF": lp, "PD": pd, "PID": pid}, W_s, "on 1/s²",
                        text_says_pd=True)
    s.p(NO_WEIGHTS)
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


def _table_4_3_rows(pr, unloaded, loaded) -> tuple:
    """Table 4.3's printed coefficients beside the designs on the unloaded models (4.5),
    (4.6) and on the loaded ones: (rows, the loaded design's Entries, the unloaded's)."""
    rows, ent_loaded, ent_unloaded = [], [], []
    for j in range(2):
        cu = designer.plant(unloaded[j].num, unloaded[j].den, RHO, SIGMA)
        cl = designer.plant(loaded[j].num, loaded[j].den, RHO, SIGMA)
        for name in ("h", "q", "k"):
            key = f"{name}{j + 1}"
            for i, ptxt in enumerate(pr[key]):
                c_l = compare(getattr(cl, name)[i], ptxt)
                c_u = compare(getattr(cu, name)[i], ptxt)
                kind = k_structure(name, i, len(pr[key]))
                power = len(pr[key]) - 1 - i
                label = f"{key} [s<sup>{power}</sup>]"
                ent_loaded.append(Entry(f"{key} [s^{power}]", c_l, kind))
                ent_unloaded.append(Entry(f"{key} [s^{power}]", c_u, kind))
                rows.append([label, esc(ptxt), fmt(float(getattr(cu, name)[i]), 10),
                             f"{c_u.rel_diff:.2e}", fmt(float(getattr(cl, name)[i]), 10),
                             f"{c_l.rel_diff:.2e}", status(c_l, kind)])
    return rows, ent_loaded, ent_unloaded


def _table_4_3_S(s: Section, pr, unloaded, loaded, inputs):
    """The printed S̄ of each joint beside the loaded design's ‖S‖∞ (3.17) on the loaded
    model (a claim each) and on the unloaded one."""
    S_rows = []
    for j in range(2):
        cl = designer.plant(loaded[j].num, loaded[j].den, RHO, SIGMA)
        on_loaded = A.loop(cl)
        on_unloaded = A.loop(cl, plant=tuple(unloaded[j]))
        p = pr[f"S_inf{j + 1}"]
        cS = compare(on_loaded.S_inf, p)
        S_rows.append([f"joint {j + 1}", p, f"{on_loaded.S_inf:.5f}",
                       f"{cS.rel_diff:.2e}", status(cS), f"{on_unloaded.S_inf:.5f}"])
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


def _figure_4_3(ctx: Context, s: Section, unloaded) -> tuple:
    """Figure 4.3 and its margins: joint 1 on (4.5) with the design the text describes,
    PD 2000 + 200 s and PID 2000 + 200 s + 1000/s; returns (those loops, W_s1 of (4.7))."""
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
    s.add(margins_table({"2DOF joint 1 on (4.5)": lp, "PD on (4.5)": pd, "PID on (4.5)": pid}))
    return {"2DOF": lp, "PD": pd, "PID": pid}, W_s1


def table_4_3(ctx: Context) -> Section:
    """Table 4.3 and figure 4.3: the planar robot's designs (sec. 4.3.2).

    Parameters
    ----------
    ctx : Context
        The report's context: the printed values, where the figures go.

    Returns
    -------
    Section
        Table 4.3 beside the designs on the unloaded and the loaded models, the printed S̄,
        figure 4.3, the margins and the disturbance conditions, with their claims.

    References
    ----------
    Bisso (1999), sec. 4.3.2, (4.5)–(4.7), Tables 4.2, 4.3, fig. 4.3.
    """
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
    rows, ent_loaded, ent_unloaded = _table_4_3_rows(pr, unloaded, loaded)
    s.add(table(["coefficient", "printed", "unloaded design", "rel. diff.", "loaded design",
                 "rel. diff.", "digits (loaded)"], rows))
    ctx.digits["Table 4.3"] = ([e for e in ent_loaded if e.c.agrees], inputs)
    bad = [e for e in ent_loaded if not e.c.agrees]
    s.p("With the loaded models every printed digit agrees except the s coefficient of k₁: "
        f"the method gives {fmt(bad[0].c.value, 8) if bad else '—'}, printed 52.9512 "
        "(a typo for 52.9500, relative difference "
        f"{bad[0].c.rel_diff:.1e} if so)." if bad else "All digits agree.")
    _table_4_3_S(s, pr, unloaded, loaded, inputs)
    fig_loops, W_s1 = _figure_4_3(ctx, s, unloaded)
    only_k1 = [e.label for e in bad] == ["k1 [s^1]"]
    s.claim("Table 4.3 follows from the loaded nominal models to every printed digit except k₁",
            only_k1, "reproduced", tally(ent_loaded), inputs=inputs,
            compared=compared_values([e for e in ent_loaded if e.c.agrees]))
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
            compared=compared_values(ent_unloaded))
    disturbance_checks(s, fig_loops, W_s1, "on (4.5), W_s1 of (4.7)")
    s.p(NO_WEIGHTS)
    return s


def table_4_6(ctx: Context) -> Section:
    """Table 4.6 and figure 4.7: the SCARA designs (sec. 4.4.2).

    Parameters
    ----------
    ctx : Context
        The report's context: the printed values, where the figures go.

    Returns
    -------
    Section
        Table 4.6 beside the designs on the unrounded models, what the rounded Table 4.4
        models miss, joints 3 and 4, the margins, figure 4.7 and the disturbance
        conditions, with their claims.

    References
    ----------
    Bisso (1999), sec. 4.4.2, Tables 4.4–4.6, A.2, fig. 4.7.
    """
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
            r, e = compare_rows(f"{name}{j + 1}(s)", getattr(ctrls[j], name), pr[f"{name}{j + 1}"],
                                 lambda i, n, name=name: k_structure(name, i, n))
            rows += r
            entries += e
    s.add(table(CMP_HEAD, rows))
    ctx.digits["Table 4.6"] = (entries, inputs)
    # with the rounded models of Table 4.4: which printed digits they miss
    rnd_rows, missed, rnd_compared = [], [], {}
    for j, a2 in enumerate((4.2359, 0.8411)):
        c = designer.plant([1.0], [a2, 0.0, 0.0], RHO, SIGMA)
        cs = [(f"{name}{j + 1} [{i}]", compare(getattr(c, name)[i], ptxt),
               k_structure(name, i, len(pr[f"{name}{j + 1}"])))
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
    s.add(margins_table(loops))
    lp = A.loop(ctrls[0], name="2DOF")
    W_s1 = A.disturbance_weight(*models[0], 5.0)
    s.figure(ctx.save(plots.loop_gain_figure({"2DOF": lp}, W_s1, np.logspace(-2, 4, 1200),
                                             "Fig. 4.7 — SCARA joint 1, W_s = 5/(H̄11 s³)"),
                      "fig4_7_loop_gain.png"),
             "Figure 4.7: |L| of SCARA joint 1 with its 2DOF controller and the disturbance "
             "weight for a 5 N m step.")
    s.claim("Table 4.6 comes out of lqr_2dof to every printed digit (unrounded models)",
            all(e.c.agrees for e in entries), "reproduced", tally(entries), inputs=inputs,
            compared=compared_values(entries))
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
        disturbance_checks(s, {"2DOF": loops[f"joint {j + 1}"]},
                            A.disturbance_weight(*models[j], 5.0), f"on SCARA joint {j + 1}")
    s.p(NO_WEIGHTS)
    return s


def table_4_7(ctx: Context) -> Section:
    """Table 4.7 and appendix C: the digital SCARA controllers (Tustin, T = 1 ms).

    Parameters
    ----------
    ctx : Context
        The report's context: the printed values, where the figures go.

    Returns
    -------
    Section
        Table 4.7 and appendix C's 15 digits beside the Tustin discretizations of the Table
        4.6 designs, with their digit claims.

    References
    ----------
    Bisso (1999), (B.2), Tables 4.6, 4.7, appendix C.
    """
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
                r, e = compare_rows(f"{name}{j}(z)", getattr(dc, name), pr[f"{name}{j}"],
                                     lambda i, n, name=name: tustin_structure(name, i, n))
                rows += r
                entries += e
        ctx.digits[label] = (entries, inputs)
        s.add(f"<h3>{esc(label)}</h3>")
        s.add(table(CMP_HEAD, [[c.replace("s<sup>", "z<sup>").replace("[s]", "[z]")
                                 for c in row] for row in rows]))
        s.claim(f"{label} comes out of discretize to every printed digit",
                all(e.c.agrees for e in entries), "reproduced", tally(entries), inputs=inputs,
                compared=compared_values(entries))
    return s


def rounding(ctx: Context) -> Section:
    """How the text rounds: per printed table, the values that tell the two rules apart.

    Reads the Entries the digit tables left in ctx.digits: they come before it in
    SECTIONS.

    Parameters
    ----------
    ctx : Context
        The report's context, its :attr:`~Context.digits` filled by the digit tables.

    Returns
    -------
    Section
        Per table, the values only truncation or only rounding gives, and a claim per
        table that has any.
    """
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
