"""Report sections for the simulated experiments of chapters 3 and 4.

Each section runs one scenario with every controller it defines, shows the
figure in the dissertation's layout and the metrics table, and checks the
conclusions the text draws from its figures.
"""

from __future__ import annotations

import math

import numpy as np

from .. import analysis as A
from .. import plots
from ..design import lqr_2dof
from ..sim.scenario import DesignContext, load_scenario, simulate, with_controller, with_design
from .html import Section, esc, table

TOL = 1e-4   #: "zero" steady-state error, rad or m


def _metrics_rows(results):
    rows = []
    for cname, res in results.items():
        for jn, m in zip(res.joint_names, res.metrics()):
            ssb = "; ".join(f"{k}: {v:.2e}" for k, v in m.ss_before.items()) or "—"
            st = "; ".join(f"{k}: {'∞' if not math.isfinite(v) else f'{v:.3g}'}"
                           for k, v in m.settling.items()) or "—"
            rows.append([esc(cname.upper() if cname != "2dof" else "2DOF"), esc(jn),
                         f"{m.max_abs_e:.3e}", esc(ssb), f"{m.ss_end:.2e}", esc(st),
                         f"{m.iae:.3e}", f"{m.peak_u:.4g}"])
    return table(["controller", "joint", "max |e|", "steady |e| before", "steady |e| end",
                  f"settling to {TOL:g} after (s)", "IAE", "peak |u|"], rows)


def _run(ctx, s: Section, name: str, fig_name: str):
    scn = load_scenario(name)
    results = simulate(scn, "all", on_diverge="mark")
    s.p(f"Scenario <code>{esc(name)}</code> (<code>twodof simulate {esc(name)} --plot</code>): "
        f"{esc(scn.title)}. Steady-state values are the largest |e| over the "
        f"{results['2dof'].window:g} s before each event and at the end; settling is the time "
        f"after each phase start until |e| stays within {TOL:g}.")
    s.figure(ctx.save(plots.time_response_figure(results, f"{scn.title} (figs. {scn.figures})"),
                      fig_name), f"Figs. {scn.figures}: error r − q and control effort u per "
                                 "joint; dashed lines mark the events.")
    s.add(_metrics_rows(results))
    return scn, results


def _zero_error_2dof(s, res, fig):
    for jn, m in zip(res.joint_names, res.metrics()):
        checks = dict(m.ss_before, end=m.ss_end)
        worst = max(checks.values())
        s.claim(f"2DOF steady-state |e| < {TOL:g} on {jn} before each event and at the end "
                f"(fig. {fig})", worst < TOL, f"largest {worst:.1e}")


def ch3_example(ctx) -> Section:
    """Sec. 3.7.2, figs. 3.9–3.12: the time-varying plant (3.67)."""
    s = Section("ch3-example", "Sec. 3.7.2, figs. 3.9–3.12 — 2DOF, PD, PID on a time-varying plant")
    scn, res = _run(ctx, s, "ch3-example", "fig3_10_12_ch3.png")
    from .. import robots
    s.figure(ctx.save(plots.poles_figure(robots.load("ch3-plant"), np.linspace(0, 10, 2001)),
                      "fig3_9_poles.png"), "Figure 3.9: open-loop poles of (3.67) during the run.")
    pd, pid, tdof = (res[c].metrics()[0] for c in ("pd", "pid", "2dof"))
    ev = "disturbance@5s"
    s.claim("peak |u| of PD, PID and 2DOF within the design limit 4 and similar (sec. 3.7.2)",
            max(pd.peak_u, pid.peak_u, tdof.peak_u) <= 4.0 and
            max(pd.peak_u, pid.peak_u, tdof.peak_u) / min(pd.peak_u, pid.peak_u, tdof.peak_u) < 1.25,
            f"PD {pd.peak_u:.2f}, PID {pid.peak_u:.2f}, 2DOF {tdof.peak_u:.2f}")
    s.claim("PD: nonzero error at the final position, growing after the disturbance (fig. 3.10)",
            pd.ss_before[ev] > TOL and pd.ss_end > pd.ss_before[ev],
            f"{pd.ss_before[ev]:.1e} before, {pd.ss_end:.1e} at the end")
    s.claim("PID: slow to reject the disturbance, no zero error by the end despite the IMP "
            "(fig. 3.11; the plant varies too fast)", pid.ss_end > TOL, f"{pid.ss_end:.1e}")
    _zero_error_2dof(s, res["2dof"], "3.12")
    s.claim("2DOF rejects the disturbance faster than PID (fig. 3.12 vs 3.11)",
            tdof.settling[ev] < pid.settling[ev],
            f"settling {tdof.settling[ev]:.3g} s vs {pid.settling[ev]:.3g} s")
    return s


def planar_rigid(ctx) -> Section:
    """Sec. 4.3.3, figs. 4.4–4.6: the planar robot with load and disturbance."""
    s = Section("planar-rigid", "Sec. 4.3.3, figs. 4.4–4.6 — planar robot, rigid joints")
    scn, res = _run(ctx, s, "planar-rigid", "fig4_4_6_planar.png")
    _zero_error_2dof(s, res["2dof"], "4.6")
    for jn, m in zip(res["pd"].joint_names, res["pd"].metrics()):
        s.claim(f"PD keeps a steady-state error on {jn} under gravity, and it grows with the "
                "load and the disturbance (fig. 4.5)",
                m.ss_before["load@4s"] > TOL and m.ss_end > m.ss_before["load@4s"],
                f"{m.ss_before['load@4s']:.1e} → {m.ss_end:.1e}")
    long = simulate(scn, "pid", duration=60.0)
    for jn, mp, m2 in zip(long.joint_names, long.metrics(), res["2dof"].metrics()):
        ev = "disturbance@6s"
        s.claim(f"PID nulls the error on {jn} but settles slower than 2DOF after the disturbance "
                "(fig. 4.4, run extended to 60 s)",
                mp.ss_end < TOL and mp.settling[ev] > m2.settling[ev],
                f"PID |e| {mp.ss_end:.1e} at 60 s, settling {mp.settling[ev]:.3g} s vs 2DOF "
                f"{m2.settling[ev]:.3g} s")
    # the designs printed in Table 4.3 (nominal model with the load)
    loaded = simulate(with_design(scn, load=(0.6, 3.0)), "2dof")
    worst = max(max(dict(m.ss_before, end=m.ss_end).values()) for m in loaded.metrics())
    s.p("With the Table 4.3 designs (nominal model with the load) instead of the unloaded ones, "
        f"the largest steady-state |e| is {worst:.1e}: both designs give zero error.")
    s.claim("the Table 4.3 (loaded-model) designs give zero steady-state error too", worst < TOL)
    return s


def scara_regulation(ctx) -> Section:
    """Sec. 4.4.3, figs. 4.8, 4.9: SCARA regulation."""
    s = Section("scara-regulation", "Sec. 4.4.3, figs. 4.8, 4.9 — SCARA regulation")
    scn, res = _run(ctx, s, "scara-regulation", "fig4_8_9_scara.png")
    r2 = res["2dof"]
    _zero_error_2dof(s, r2, "4.8, 4.9")
    win = (r2.t >= 4.0) & (r2.t < 6.0)
    peak = np.abs(r2.e[win]).max(axis=0)
    others = np.delete(peak, 2)
    s.claim("only joint 3 (d3, the one with gravity) is disturbed by the load (sec. 4.4.3)",
            peak[2] > 100 * others.max(),
            f"max |e| after the load: d3 {peak[2]:.1e}, others ≤ {others.max():.1e}")
    pd = res["pd"].metrics()
    s.claim("PD (assumed gains) keeps a steady-state error on d3 under gravity and load",
            pd[2].ss_before["disturbance@6s"] > TOL, f"{pd[2].ss_before['disturbance@6s']:.1e}")
    for jn, m in zip(res["pd"].joint_names, pd):
        s.claim(f"PD (assumed gains) leaves a steady-state error on {jn} after the disturbance",
                m.ss_end > TOL, f"{m.ss_end:.1e}")
    long = simulate(scn, "pid", duration=60.0)
    for jn, mp, m2 in zip(long.joint_names, long.metrics(), r2.metrics()):
        ev = "disturbance@6s"
        s.claim(f"PID (assumed gains) nulls the error on {jn} but settles slower than 2DOF after "
                "the disturbance (run extended to 60 s)",
                mp.ss_end < TOL and mp.settling[ev] > m2.settling[ev],
                f"settling {mp.settling[ev]:.3g} s vs {m2.settling[ev]:.3g} s")
    return s


def scara_sine(ctx) -> Section:
    """Sec. 4.4.3, figs. 4.10, 4.11: sinusoidal tracking."""
    s = Section("scara-sine", "Sec. 4.4.3, figs. 4.10, 4.11 — SCARA sinusoidal tracking")
    scn, res = _run(ctx, s, "scara-sine", "fig4_11_sine.png")
    plants = DesignContext(scn).plants()
    c = scn.controllers["2dof"].spec
    r2 = res["2dof"]
    for j in (0, 1):
        w0 = float(scn.reference.omega[j])
        ctrl = lqr_2dof(*plants[j], c.rho[j], c.sigma[j], reference="sine", w0=w0)
        lp = A.loop(ctrl)
        s.add(f"<p>Joint {j + 1} model (2.12): {esc(' '.join(f'{v:.6g}' for v in plants[j][1]))}"
              f" (s², s, 1); ‖S‖∞ = {lp.S_inf:.4f}.</p>")
        if j == 0:
            s.figure(ctx.save(plots.error_response_figure(lp, w0, title="Fig. 4.10 — e/r of "
                                                          "joint 1, sine design"),
                              "fig4_10_error_bode.png"),
                     "Figure 4.10: tracking-error frequency response of the joint-1 loop; the "
                     "notch sits at ω0 = 0.5 rad/s.")
        e0 = abs(A.error_response(lp, [w0])[0])
        s.claim(f"the linear loop's error response is zero at ω0 = {w0} rad/s, joint {j + 1} "
                "(fig. 4.10)", e0 < 1e-9, f"|e/r(jω0)| = {e0:.1e}")
        A_j = float(scn.reference.amplitude[j])
        late = r2.t >= 20.0
        err = float(np.abs(r2.e[late, j]).max())
        s.claim(f"nonlinear tracking error of joint {j + 1} below 1 % of the amplitude after the "
                "transients (t ≥ 20 s, fig. 4.11)", err < 0.01 * A_j,
                f"{err:.1e} vs {0.01 * A_j:.1e}")
    return s


def scara_bench(ctx) -> Section:
    """Sec. 4.4.4, figs. 4.12–4.14: the bench run with digital controllers."""
    s = Section("scara-bench", "Sec. 4.4.4, figs. 4.12–4.14 — SCARA bench run, digital "
                               "controllers at 1 ms (simulated)")
    scn, res = _run(ctx, s, "scara-bench", "fig4_12_14_bench.png")
    m2, mp, mpd = (res[c].metrics() for c in ("2dof", "pid", "pd"))
    for j in (0, 1):
        jn = res["2dof"].joint_names[j]
        s.claim(f"2DOF (Tustin, Table 4.7) reaches zero error on {jn} (fig. 4.14)",
                m2[j].ss_end < TOL, f"{m2[j].ss_end:.1e}")
        s.claim(f"PID takes longer than 2DOF to null the error on {jn} (fig. 4.13): its "
                "residual 4 s after the move is over 100 times the 2DOF's",
                mp[j].ss_end > 100 * m2[j].ss_end,
                f"{mp[j].ss_end:.1e} vs {m2[j].ss_end:.1e}; to the {TOL:g} band PID takes "
                f"{mp[j].settling['move']:.3g} s, 2DOF {m2[j].settling['move']:.3g} s, then the "
                "PID's integral mode (Kp/Ki = 5 s) creeps")
    s.p("On the real robot the PD kept a steady-state error (fig. 4.12), which the text "
        "attributes to friction and the harmonic drives. Neither is modelled here and joints 1, "
        f"2 feel no gravity, so the simulated PD reaches zero error (|e| at the end "
        f"{mpd[0].ss_end:.1e}, {mpd[1].ss_end:.1e}): the simulation supports that explanation "
        "rather than reproducing the bench error.")
    s.claim("without friction or flexibility the simulated PD has no bench error (explains fig. "
            "4.12 as the text does)", max(mpd[0].ss_end, mpd[1].ss_end) < TOL)
    return s


def planar_flexible(ctx) -> Section:
    """Sec. 5.3.4, figs. 5.4, 5.5: cascade control of the flexible-joint planar robot."""
    from .. import robots
    from ..pid import PD
    from ..sim.engine import simulate_system
    from ..sim.references import Hold
    s = Section("planar-flexible", "Sec. 5.3.4, figs. 5.4, 5.5 — flexible joints, cascade "
                                   "control on inverse dynamics")
    scn, res = _run(ctx, s, "planar-flexible", "fig5_4_5_flexible.png")
    s.p("2DOF and PD are the cascade (5.8)–(5.15) with 2DOF or PD controllers in both stages, "
        "the linearizing maps computed with the nominal K, J and link parameters; "
        "rigid-robot 2DOF is the planar-rigid design (4.5), (4.6) applied to the links directly.")
    mpd = res["pd"].metrics()
    _zero_error_2dof(s, res["2dof"], "5.5")
    for jn, m in zip(res["pd"].joint_names, mpd):
        worst = max(dict(m.ss_before, end=m.ss_end).values())
        s.claim(f"the PD cascade does not reach zero error on {jn}: it grows with the load and "
                "the disturbance (fig. 5.4)", worst > TOL and m.ss_end > m.ss_before["load@4s"],
                f"{m.ss_before['load@4s']:.1e} before the load, {m.ss_end:.1e} at the end")
    mv = (res["2dof"].t >= scn.reference.t0) & (res["2dof"].t <= scn.reference.tf)
    for j, jn in enumerate(res["2dof"].joint_names):
        a, b = (float(np.nanmax(np.abs(res[c].u[mv, j]))) for c in ("2dof", "pd"))
        s.claim(f"during the polynomial move the 2DOF cascade's peak |u| on {jn} is below the "
                "PD's (sec. 5.3.4)", a < b, f"{a:.2f} vs {b:.2f} N m")
    rig = res["rigid-2dof"]
    s.claim("a rigid-robot 2DOF design applied directly to the flexible robot loses stability: "
            "the cascade is needed", "diverged_at" in rig.meta,
            f"diverged at t = {rig.meta.get('diverged_at', [float('nan')])[0]:.2f} s")
    real = robots.load("planar2-flexible", "real")
    fails = []
    for kp, kd in ((50, 5), (200, 20), (2000, 200), (20000, 2000)):
        r = simulate_system(real, [PD(kp, kd)] * 2, Hold([0.0, 0.0]), duration=10.0,
                            dt=1e-4, record_every=100, on_diverge="mark")
        fails.append(bool(r.status[0]) or float(np.nanmax(np.abs(r.e))) > 1.0)
    s.claim("PD on link position and speed fails whatever the gains (sec. 5.2): every pair "
            "tried, Kp from 50 to 20000, diverges or lets the arm fall", all(fails))
    e = simulate(with_controller(scn, "2dof", poles="extended"), "2dof", on_diverge="mark")
    s.p("The pole variant decides: with the (3.55) factorization in both stages (rotor poles at "
        "~68 rad/s, no faster than the link loop) the cascade "
        + (f"diverges at t = {e.meta['diverged_at'][0]:.2f} s." if "diverged_at" in e.meta
           else "stays stable.")
        + " With (3.56) and δ_r = s + 10 (rotor poles at ~560 rad/s) it meets every claim above.")
    s.claim("with (3.55) in both stages the cascade loses stability, with (3.56) it does not",
            "diverged_at" in e.meta and "diverged_at" not in res["2dof"].meta)
    return s

