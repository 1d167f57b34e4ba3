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
from .compare import compare, load_printed
from .html import Section, esc, fmt, table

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
        rows.append([f"{esc(label)} [{mono}]", esc(p), fmt(float(v), 12),
                     f"{c.rel_diff:.2e}", _status(c)])
    return rows, comps


_CMP_HEAD = ["coefficient", "printed", "twodof", "rel. diff.", "digits"]


def _margins_table(loops: dict) -> str:
    rows = []
    for label, lp in loops.items():
        m = A.margins(lp)
        gm = "∞" if not np.isfinite(m.gm) else f"{m.gm:.4g}"
        rows.append([esc(label), f"{m.S_inf:.6f}", f"{m.w_S:.4g}", gm, f"{m.gm_bound:.4g}",
                     f"{m.gm_lower:.4g}", f"{m.gm_lower_bound:.4g}", f"{m.pm:.2f}",
                     f"{m.pm_bound:.2f}"])
    return table(["loop", "‖S‖∞", "at ω (rad/s)", "GM", "GM bound ≥ S̄/(S̄−1)", "GM lower",
                  "bound ≤ S̄/(S̄+1)", "PM (deg)", "PM bound ≥ 2 asin(1/2S̄)"], rows)


def _disturbance_checks(s: Section, loops: dict, W_s, where: str):
    """Check (3.30) on 1e-5–1e5 rad/s for every loop: it must hold with integral
    action (2DOF, PID) and fail at low frequency without it (PD)."""
    omega = np.logspace(-5, 5, 4001)
    for label, lp in loops.items():
        c = A.check_disturbance(lp, W_s, omega)
        if label == "PD":
            edge = c.failing[-1][1] if c.failing else float("nan")
            s.claim(f"PD: |L| > |W_s| (3.30) {where} fails at low frequency", not c.holds,
                    f"below {edge:.3g} rad/s: without integral action |L|/|W_s| → 0 as ω → 0, "
                    "a step disturbance leaves a steady-state error (the dissertation's plot "
                    "range starts above this)")
        else:
            s.claim(f"{label}: |L| > |W_s| (3.30) {where} at every frequency", c.holds,
                    "checked on 1e-5–1e5 rad/s" if c.holds else f"fails on {c.failing}")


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
    s.claim("(4.5), (4.6) and Table 4.4 come out of joint_models to every printed digit", ok)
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
    S_cmp = compare(lp.S_inf, pr["S_inf"])
    below = 100 * (lp.S_inf - float(pr["S_inf"])) / lp.S_inf
    s.p(f"‖S‖∞: printed S̄ = {pr['S_inf']}, twodof <b>{lp.S_inf:.4f}</b> "
        f"({lp.S_inf:.10f} at ω = {lp.S_peak.omega:.4f} rad/s), relative difference "
        f"{S_cmp.rel_diff:.2e}. The printed value is {below:.2f} % below the supremum: a "
        "maximum over a coarse frequency grid (any grid gives a value ≤ the supremum); twodof "
        "finds the critical points of |S(jω)|² and refines them.")
    s.add(_margins_table({"2DOF": lp, "PD (30², 60)": pd, "PID (30², 30², 60)": pid}))
    W_s = A.disturbance_weight([1.0], [1.0, 0.0, 0.0], 2.0)                  # (3.69): 2/s³
    omega = np.logspace(-2, 4, 1200)
    s.figure(ctx.save(plots.loop_gain_figure({"2DOF": lp, "PD": pd, "PID": pid}, W_s, omega,
                                             "Fig. 3.8 — loop gain on 1/s², W_s = 2/s³"),
                      "fig3_8_loop_gain.png"),
             "Figure 3.8: |L(jω)| of 2DOF, PD and PID on the nominal double integrator and "
             "the disturbance weight |W_s| = |2/s³| (3.69).")
    w_low = 1.0
    s.claim("Table 3.1 comes out of lqr_2dof to every printed digit", all(c.agrees for c in comps))
    s.claim("the printed digits are truncated, not rounded", all(c.truncated for c in comps),
            "2.2360679775E6 prints as 2.23606797E6")
    s.claim(f"‖S‖∞ = {lp.S_inf:.4f} (printed 1.7382) ≤ 2, (3.19)", lp.S_inf <= 2)
    s.claim("GM, PM satisfy the bounds (3.18) from S̄", _bounds_hold(lp))
    _disturbance_checks(s, {"2DOF": lp, "PD": pd, "PID": pid}, W_s, "on 1/s²")
    s.claim(f"2DOF |L| exceeds PD's at low frequency (ω ≤ {w_low} rad/s) and is below it at "
            "high frequency, as fig. 3.8 shows",
            bool(np.all(lp.L.mag(omega[omega <= w_low]) > pd.L.mag(omega[omega <= w_low]))
                 and lp.L.mag(1e4) < pd.L.mag(1e4)))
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
        S_rows.append([f"joint {j + 1}", p, f"{on_loaded.S_inf:.5f}",
                       f"{compare(on_loaded.S_inf, p).rel_diff:.2e}", f"{on_unloaded.S_inf:.5f}"])
    s.add(table(["", "printed S̄", "loaded design, loaded model", "rel. diff.",
                 "loaded design on (4.5)/(4.6)"], S_rows))
    s.p("The printed S̄ match the loaded designs on the loaded models, again slightly below the "
        "supremum (grid values).")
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
            only_k1, "k₁ = s² + 52.9500 s by the method, printed 52.9512")
    s.claim("Table 4.3 does not follow from the unloaded models (4.5), (4.6)",
            not all(c.agrees for c in comps_unloaded))
    _disturbance_checks(s, {"2DOF": lp, "PD": pd, "PID": pid}, W_s1, "on (4.5), W_s1 of (4.7)")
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
    # with the rounded models of Table 4.4
    rnd_rows, worst = [], [0.0, 0.0]
    for j, a2 in enumerate((4.2359, 0.8411)):
        c = lqr_2dof([1.0], [a2, 0.0, 0.0], RHO, SIGMA)
        for name in ("h", "q", "k"):
            for i, ptxt in enumerate(pr[f"{name}{j + 1}"]):
                cc = compare(getattr(c, name)[i], ptxt)
                worst[j] = max(worst[j], cc.rel_diff)
        rnd_rows.append([f"joint {j + 1}, a = {a2} s²", f"{worst[j]:.2e}"])
    s.add(table(["design on the rounded Table 4.4 model", "largest rel. diff. to Table 4.6"],
                rnd_rows))
    s.p("The rounding of the printed models (4 decimals) explains the whole difference: with "
        "the unrounded inertias every printed digit agrees.")
    other = []
    for j in (2, 3):
        c = ctrls[j]
        other.append([f"joint {j + 1}", f"ρ = {rho[j]:g}", esc(" ".join(f"{v:.8g}" for v in c.h)),
                      esc(" ".join(f"{v:.8g}" for v in c.q)), esc(" ".join(f"{v:.8g}" for v in c.k)),
                      f"{A.loop(c).S_inf:.4f}"])
    s.add(table(["joints 3, 4 (not printed)", "weight", "h", "q", "k", "‖S‖∞"], other))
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
            all(c.agrees for c in comps))
    s.claim("with the rounded 0.8411 the joint-2 design is within 2e-4 of Table 4.6", worst[1] < 2e-4,
            f"{worst[1]:.1e}")
    s.claim("all four SCARA loops have ‖S‖∞ < 2 (sec. 4.4.2)",
            all(lp_.S_inf < 2 for lp_ in loops.values()))
    _disturbance_checks(s, {"2DOF": lp}, W_s1, "for SCARA joint 1 (fig. 4.7)")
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
    target = np.array([complex(-125.74, 125.74), complex(-125.74, -125.74), -10.0])
    got = np.sort_complex(sep.closed_loop_poles)
    err = np.max(np.abs(np.sort_complex(target) - got) / np.abs(np.sort_complex(target)))
    s.figure(ctx.save(plots.sensitivity_figure(loops, np.logspace(-1, 4, 1500),
                                               "Fig. 5.3 — sensitivity of the ideal rigid stage"),
                      "fig5_3_sensitivity.png"),
             "Figure 5.3: |S(jω)| of the linearized rigid subsystem 1/s² with the ρ = 10⁹ 2DOF "
             "controller, both pole variants.")
    s.claim("the (3.56) variant with δ_r = s + 10 gives the printed poles [−125.74 ± 125.74j; −10]",
            err < 5e-5, f"largest relative difference {err:.1e} (printed to 2 decimals)")
    s.claim("no variant reproduces the printed S̄ = 1.723 (stated, not bent)",
            all(abs(lp.S_inf - 1.723) > 0.02 for lp in loops.values()))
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
                all(c.agrees for c in comps),
                f"largest relative difference {max(c.rel_diff for c in comps):.1e}")
    return s


