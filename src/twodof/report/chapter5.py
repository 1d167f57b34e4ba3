"""The report's section on chapter 5's stage designs (sec. 5.3.3, figure 5.3): the rigid
and rotor stages of the cascade designed on 1/s² with both pole variants, the printed
rigid-stage design beside them, and the rigid-stage PD. The cascade's simulation is
:func:`twodof.report.experiments.planar_flexible`."""

from __future__ import annotations

import numpy as np

from .. import analysis as A
from .. import designer, plots
from .digits import value_row
from .html import Section, esc, fmt, table
from .sections import SIGMA, Context

__all__ = ["chapter_5_design"]


def chapter_5_design(ctx: Context) -> Section:
    """Sec. 5.3.3: the rigid- and rotor-stage designs on 1/s², figure 5.3.

    Both stages (rigid ρ = 10⁹, rotor ρ = 10¹¹, σ = 10⁴) designed with the (3.55) and
    the (3.56) pole variants (δ_r = s + 10, the report's choice: the text states none),
    the printed rigid-stage design beside them, and the rigid-stage PD.

    Parameters
    ----------
    ctx : Context
        The report's context: the printed values, where the figures go.

    Returns
    -------
    Section
        The stage designs' poles and ‖S‖∞, the printed values beside them, figure 5.3,
        and their claims.

    References
    ----------
    Bisso (1999), sec. 5.3.3, (3.55), (3.56), (5.12), (5.15), fig. 5.3.
    """
    s = Section("ch5-design", "Sec. 5.3.3 and figure 5.3 — cascade stage designs")
    pr = ctx.printed["chapter_5"]
    plant = ([1.0], [1.0, 0.0, 0.0])                                       # (5.12), (5.15)
    delta_r = [1.0, 10.0]              # chosen by the report: the text never states δ_r
    variants = {
        "(3.55) extended": dict(poles="extended"),
        "(3.56), δ_r = s + 10": dict(poles="separate", delta_r=delta_r),
    }
    loops = _stage_designs(s, pr, plant, variants)
    _printed_rigid_stage(ctx, s, pr, plant, delta_r, loops)
    _rigid_stage_pd(s, pr)
    return s


def _stage_designs(s: Section, pr, plant, variants) -> dict:
    """Both stages (rigid ρ = 10⁹, rotor ρ = 10¹¹) in both pole variants, (3.55) and
    (3.56): their closed-loop poles and ‖S‖∞; returns the rigid stage's loops by
    variant."""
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
    return loops


def _printed_rigid_stage(ctx: Context, s: Section, pr, plant, delta_r, loops: dict):
    """The printed rigid-stage design beside the variants: its pole pair against the
    (3.56) variant's (the real pole is the chosen δ_r, not compared), its S̄ against each
    variant's ‖S‖∞, and figure 5.3."""
    sep = designer.plant(*plant, 1e9, SIGMA, poles="separate", delta_r=delta_r)
    got = sorted(sep.closed_loop_poles, key=lambda z: (z.real, z.imag))
    rows, comps = [], []
    pp = pr["poles"]                                    # -125.74, 125.74 (+-j), -10
    for label, value, printed in (("pole pair, real part", got[0].real, pp[0]),
                                  ("pole pair, imaginary part", abs(got[0].imag), pp[1])):
        r, c = value_row(label, value, printed)
        rows.append(r)
        comps.append(c)
    real = [z.real for z in got if abs(z.imag) < 1e-9]
    rows.append(["real pole", esc(pp[2]), esc(fmt(real[0], 6) if real else "—"), "—",
                 '<span class="na">the input δ_r = s + 10: not compared</span>'])
    S_rows, S_comps = [], []
    for vname, lp in loops.items():
        r, c = value_row(f"S̄, {vname}", lp.S_inf, pr["S_inf"])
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


def _rigid_stage_pd(s: Section, pr):
    """The rigid-stage PD of sec. 5.3.3, Kp = w_ri², Kd = 2 w_ri on 1/s²: the poles its
    printed gains give beside the printed poles."""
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
