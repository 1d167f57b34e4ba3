"""Report sections for the simulated experiments of chapters 3, 4 and 5.

Each section runs one scenario with every controller it defines, shows the
figure in the dissertation's layout and the metrics table, and checks the
conclusions the text draws from its figures. The criteria are fixed here,
before any result, and are the same for every controller:

- "zero steady-state error": the largest |e| in the 0.1 s before each event and
  at the end of the run is below TOL;
- "keeps an error": that largest |e| is above TOL;
- "settles faster / slower": the time from a phase's start (the end of the move,
  an event) until |e| stays within TOL, over the dissertation's own duration
  (the scenario's); a run that has not settled by the end never settles (∞ in a
  comparison, "not settled" in the tables).

Every comparison, against TOL or between two controllers, is decided with the one
margin of :mod:`twodof.report.criteria`: numbers within MARGIN of each other leave
the claim inconclusive. A claim that needs a longer run (the PIDs' slow integral
action) says so in its row, and is checked beside the one over the text's duration.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
from matplotlib.figure import Figure

from .. import analysis as A
from .. import designer, plots, poly, robots
from ..pid import PD
from ..sim.engine import simulate_system
from ..sim.friction import Friction
from ..sim.references import Hold
from ..sim.scenario import build_plant, load_scenario, simulate, with_controller, with_design
from ..viz.embed import frame_file
from . import criteria as K
from .html import DECIDED, Section, esc, fmt, num

TOL = 1e-4   #: "zero" steady-state error, rad or m: the settling band of the metrics


def _settle(t: float) -> str:
    return "not settled by the end" if math.isinf(t) else num(t, ".3g")


def _metrics_rows(results):
    """One row per controller, joint and phase (its start, each event, the end): the
    steady |e| before it and the time to settle after it; the run's max |e|, IAE and
    peak |u| once per joint."""
    head = ("<thead><tr><th>controller</th><th>joint</th><th>max |e|</th><th>IAE</th>"
            '<th>peak |u|</th><th class="text">phase</th><th>steady |e| before it</th>'
            f"<th>time to settle within {TOL:g} after it (s)</th></tr></thead>")
    rows = []
    for cname, res in results.items():
        label = res.meta.get("label", cname)
        for jn, m in zip(res.joint_names, res.metrics()):
            phases = list(dict.fromkeys([*m.settling, *m.ss_before]))
            lines = [(ph, num(m.ss_before[ph], ".2e") if ph in m.ss_before else "—",
                      _settle(m.settling[ph]) if ph in m.settling else "—") for ph in phases]
            lines.append(("end of the run", num(m.ss_end, ".2e"), "—"))
            n = len(lines)
            first = (f'<td rowspan="{n}">{esc(label)}</td><td rowspan="{n}">{esc(jn)}</td>'
                     f'<td rowspan="{n}">{num(m.max_abs_e, ".3e")}</td>'
                     f'<td rowspan="{n}">{num(m.iae, ".3e")}</td>'
                     f'<td rowspan="{n}">{num(m.peak_u)}</td>')
            for k, (ph, ssb, st) in enumerate(lines):
                rows.append("<tr>" + (first if k == 0 else "") + f'<td class="text">{esc(ph)}</td>'
                            f"<td>{ssb}</td><td>{st}</td></tr>")
    return f'<table class="metrics">{head}<tbody>{"".join(rows)}</tbody></table>'


def _run(ctx, s: Section, name: str, fig_name: str):
    scn = load_scenario(name)
    ctx.progress(f"simulating {name}: {', '.join(scn.controllers)}")
    results = simulate(scn, "all", on_diverge="mark")
    s.p(f"Scenario <code>{esc(name)}</code> (<code>twodof simulate {esc(name)} --plot</code>): "
        f"{esc(scn.title)}, {scn.duration:g} s. Steady-state values are the largest |e| over "
        f"the {results[next(iter(results))].window:g} s before each event and at the end; "
        f"settling is the time after each phase start until |e| stays within {TOL:g}.")
    events = " Dashed lines mark the events." if scn.events else ""
    s.figure(ctx.save(plots.time_response_figure(results, f"{scn.title} (figs. {scn.figures})"),
                      fig_name), f"Figs. {scn.figures}: error r − q and control effort u per "
                                 f"joint (joints held or at zero throughout are left out)."
                                 f"{events}")
    s.add(_metrics_rows(results))
    s.add(frame_file(ctx.out / f"animation_{name}.html", results, build_plant(scn), scn.events,
                     title=scn.title))
    return scn, results


def _max_abs_e(res, t0: float, t1: float) -> list:
    """Per joint, the largest |r − q| over t0 <= t <= t1 (s)."""
    m = (res.t >= t0) & (res.t <= t1)
    return [float(v) for v in np.abs(np.asarray(res.e)[m]).reshape(int(m.sum()), -1).max(axis=0)]


def _phase_at(res, t: float) -> str:
    """What happens at time t (s): the start, an event or the move, within 50 ms."""
    near = [k.split("@")[0] for k, t0 in res.phases.items() if 0 <= t - t0 < 0.05]
    if near:
        return f"the {near[0]}" + (" start" if near[0] == "move" else "")
    return "the first instants of the run" if t < 0.05 else "no event"


def _worst_steady(m) -> float:
    return max(dict(m.ss_before, end=m.ss_end).values())


def _e(v) -> str:
    """An error or torque in a claim's numbers (0 below criteria.ZERO)."""
    return num(v, ".1e")


def _zero_error_2dof(s, res, fig, cls="sanity", why="the internal-model principle: a stable "
                                                     "loop with the step modes in k nulls it"):
    for jn, m in zip(res.joint_names, res.metrics()):
        worst = _worst_steady(m)
        s.claim(f"2DOF: zero steady-state error on {jn} before each event and at the end "
                f"(fig. {fig})", K.less(worst, TOL, "largest steady |e|", "the band")
                if cls in DECIDED else worst < TOL, cls,
                f"largest {_e(worst)} (band {TOL:g}); {why}")


def _settles(s, a, b, joint, phase, label_a, label_b, reshaped="", cls="behaviour"):
    """Claim: controller a settles after `phase` faster than b, both by the same band."""
    ta, tb = a.settling[phase], b.settling[phase]
    s.claim(f"{label_a} settles faster than {label_b} on {joint} after {phase}",
            K.less(ta, tb, f"time to the {TOL:g} band: {label_a}", label_b, "s"), cls,
            f"largest |e| over the run {label_a} {num(a.max_abs_e, '.2e')}, "
            f"{label_b} {num(b.max_abs_e, '.2e')}", reshaped)


def ch3_example(ctx) -> Section:
    """Sec. 3.7.2, figs. 3.9–3.12: the time-varying plant (3.67).

    Parameters
    ----------
    ctx : Context
        The report's context: the printed values, where the figures go, the progress
        callback (each simulation is a sub-step).

    Returns
    -------
    Section
        The run of scenario ``ch3-example`` (2DOF, PD, PID), figure 3.9's open-loop poles,
        the metrics, and the claims on peak torque, steady-state error and settling.

    References
    ----------
    Bisso (1999), sec. 3.7.2, (3.67), figs. 3.9–3.12.
    """
    s = Section("ch3-example", "Sec. 3.7.2, figs. 3.9–3.12 — 2DOF, PD, PID on a time-varying plant")
    scn, res = _run(ctx, s, "ch3-example", "fig3_10_12_ch3.png")
    s.figure(ctx.save(plots.poles_figure(robots.load("ch3-plant"), np.linspace(0, 10, 2001)),
                      "fig3_9_poles.png"), "Figure 3.9: open-loop poles of (3.67) during the run.")
    pd, pid, tdof = (res[c].metrics()[0] for c in ("pd", "pid", "2dof"))
    ev = "disturbance@5s"
    peaks = (pd.peak_u, pid.peak_u, tdof.peak_u)
    s.claim("peak |u| of PD, PID and 2DOF within the design limit 4 and alike (sec. 3.7.2)",
            K.every(K.less(max(peaks), 4.0, "largest peak |u|", "the limit", "N m"),
                    K.less(max(peaks) / min(peaks), 1.25, "largest/smallest peak", "")),
            "behaviour", f"PD {pd.peak_u:.2f}, PID {pid.peak_u:.2f}, 2DOF {tdof.peak_u:.2f} N m; "
            "alike: the largest within 25 % of the smallest")
    s.claim("PD: an error at the final position, growing after the disturbance (fig. 3.10)",
            pd.ss_before[ev] > TOL and pd.ss_end > pd.ss_before[ev], "sanity",
            f"{_e(pd.ss_before[ev])} before, {_e(pd.ss_end)} at the end: a PD holds a torque "
            "only with an error")
    # the criterion of every steady-state claim: max |e| in the final window, against TOL;
    # the PID's error oscillates with the plant, so the margin is narrow and stated, with
    # the largest |e| after the disturbance transient beside it
    late = _max_abs_e(res["pid"], 6.0, scn.duration)[0]
    ctx.progress("PID over 60 s")
    long_pid = simulate(scn, "pid", duration=60.0).metrics()[0]
    s.claim("PID: no zero error in steady state despite its integral action, the plant "
            "varying too fast (fig. 3.11)",
            K.greater(pid.ss_end, TOL, "|e| in the final window", "the band"), "behaviour",
            f"{pid.ss_end / TOL:.2f}× the band (the largest |e| over 6..{scn.duration:g} s, "
            f"after the disturbance transient, is {_e(late)}); 2DOF {_e(tdof.ss_end)}")
    s.claim("the PID's error persists: it is not a slow transient",
            K.greater(long_pid.ss_end, TOL, "|e| in the final window of a 60 s run",
                      "the band"), "behaviour", f"{long_pid.ss_end / TOL:.2f}× the band",
            reshaped=f"run extended from {scn.duration:g} s to 60 s")
    _zero_error_2dof(s, res["2dof"], "3.12", "behaviour", "the plant is time-varying, so the "
                     "internal-model principle does not guarantee it")
    _settles(s, tdof, pid, "y", ev, "2DOF", "PID")
    return s


def _pid_slower(ctx, s, scn, res, tdof, ev, note="", assumed=""):
    """The PID 'nulls the error but settles slower': over the text's duration, and with
    the run extended to 60 s (reshaped, stated). `assumed`: why the PID's gains are the
    report's, not the text's (a reshaping, stated in each row)."""
    ctx.progress("PID over 60 s")
    long = simulate(scn, "pid", duration=60.0)
    for jn, mp, m2, ml in zip(res["pid"].joint_names, res["pid"].metrics(), tdof.metrics(),
                              long.metrics()):
        _settles(s, m2, mp, jn, ev, "2DOF", "PID" + note, assumed)
        s.claim(f"PID{note} nulls the error on {jn} within the text's {scn.duration:g} s",
                K.less(mp.ss_end, TOL, f"|e| at {scn.duration:g} s", "the band"), "behaviour",
                "", assumed)
        s.claim(f"PID{note} nulls the error on {jn} eventually", ml.ss_end < TOL, "sanity",
                f"|e| {_e(ml.ss_end)} at 60 s, settled {fmt(ml.settling[ev], 3)} s after "
                f"{ev}: a stable loop with integral action nulls a constant disturbance",
                "; ".join(x for x in (f"run extended from {scn.duration:g} s to 60 s",
                                      assumed) if x))


def planar_rigid(ctx) -> Section:
    """Sec. 4.3.3, figs. 4.4–4.6: the planar robot with load and disturbance.

    Parameters
    ----------
    ctx : Context
        The report's context: the printed values, where the figures go, the progress
        callback (each simulation is a sub-step).

    Returns
    -------
    Section
        The run of scenario ``planar-rigid``, its metrics, the claims on each controller's
        steady-state error and settling, and a run with the Table 4.3 (loaded-model)
        designs.

    References
    ----------
    Bisso (1999), sec. 4.3.3, Table 4.3, figs. 4.4–4.6.
    """
    s = Section("planar-rigid", "Sec. 4.3.3, figs. 4.4–4.6 — planar robot, rigid joints")
    scn, res = _run(ctx, s, "planar-rigid", "fig4_4_6_planar.png")
    _zero_error_2dof(s, res["2dof"], "4.6")
    for jn, m in zip(res["pd"].joint_names, res["pd"].metrics()):
        s.claim(f"PD keeps a steady-state error on {jn} under gravity, growing with the load and "
                "the disturbance (fig. 4.5)",
                m.ss_before["load@4s"] > TOL and m.ss_end > m.ss_before["load@4s"], "sanity",
                f"{_e(m.ss_before['load@4s'])} → {_e(m.ss_end)}: a PD holds a torque only with "
                "an error")
    _pid_slower(ctx, s, scn, res, res["2dof"], "disturbance@6s")
    # the designs printed in Table 4.3 (nominal model with the load)
    ctx.progress("2DOF with the Table 4.3 (loaded-model) designs")
    loaded = simulate(with_design(scn, load=(0.6, 3.0)), "2dof")
    worst = max(_worst_steady(m) for m in loaded.metrics())
    s.p("With the Table 4.3 designs (nominal model with the load) instead of the unloaded ones, "
        f"the largest steady-state |e| is {_e(worst)}: both designs give zero error.")
    s.claim("the Table 4.3 (loaded-model) designs give zero steady-state error too", worst < TOL,
            "sanity", f"largest {_e(worst)}; the internal-model principle")
    return s


def scara_regulation(ctx) -> Section:
    """Sec. 4.4.3, figs. 4.8, 4.9: SCARA regulation.

    Parameters
    ----------
    ctx : Context
        The report's context: the printed values, where the figures go, the progress
        callback (each simulation is a sub-step).

    Returns
    -------
    Section
        The run of scenario ``scara-regulation`` and the claims on zero error, on which
        joint the load disturbs, and on the PD's and PID's (assumed gains) errors.

    References
    ----------
    Bisso (1999), sec. 4.4.3, figs. 4.8, 4.9.
    """
    s = Section("scara-regulation", "Sec. 4.4.3, figs. 4.8, 4.9 — SCARA regulation")
    scn, res = _run(ctx, s, "scara-regulation", "fig4_8_9_scara.png")
    r2 = res["2dof"]
    _zero_error_2dof(s, r2, "4.8, 4.9")
    win = (r2.t >= 4.0) & (r2.t < 6.0)
    peak = np.abs(r2.e[win]).max(axis=0)
    others = np.delete(peak, 2)
    s.claim("only joint 3 (d3, the one with gravity) is disturbed by the load (sec. 4.4.3)",
            K.greater(peak[2], 100 * others.max(), "max |e| of d3", "100 × the others'"),
            "behaviour", f"max |e| between the load and the disturbance: d3 {_e(peak[2])}, "
            f"others ≤ {_e(others.max())} (criterion: 100 times larger)")
    assumed = " (assumed gains)"
    pd = res["pd"].metrics()
    for jn, m in zip(res["pd"].joint_names, pd):
        s.claim(f"PD{assumed} leaves a steady-state error on {jn} after the disturbance",
                m.ss_end > TOL, "sanity", f"{_e(m.ss_end)}: a PD holds a torque only with an "
                "error", "PD gains assumed: the dissertation gives none for this run")
    _pid_slower(ctx, s, scn, res, r2, "disturbance@6s", assumed,
                "PID gains assumed: the dissertation gives none for this run")
    return s


def scara_sine(ctx) -> Section:
    """Sec. 4.4.3, figs. 4.10, 4.11: sinusoidal tracking.

    Parameters
    ----------
    ctx : Context
        The report's context: the printed values, where the figures go, the progress
        callback (each simulation is a sub-step).

    Returns
    -------
    Section
        The run of scenario ``scara-sine``, figure 4.10 (e/r of joint 1), and per joint the
        claims that e/r is zero at ω0 and that the robot tracks within 1 % of the
        amplitude after 20 s.

    References
    ----------
    Bisso (1999), sec. 4.4.3, (2.12), figs. 4.10, 4.11.
    """
    s = Section("scara-sine", "Sec. 4.4.3, figs. 4.10, 4.11 — SCARA sinusoidal tracking")
    scn, res = _run(ctx, s, "scara-sine", "fig4_11_sine.png")
    r2 = res["2dof"]
    for j in (0, 1):
        ctrl = r2.controllers[j]           # the run's own design, read from its result
        w0 = float(ctrl.data.w0)
        lp = A.loop(ctrl)
        s.add(f"<p>Joint {j + 1} model (2.12): {esc(' '.join(f'{v:.6g}' for v in ctrl.den))}"
              f" (s², s, 1); ‖S‖∞ = {lp.S_inf:.4f}.</p>")
        if j == 0:
            s.figure(ctx.save(plots.error_response_figure(lp, w0, title="Fig. 4.10 — e/r of "
                                                          "joint 1, sine design"),
                              "fig4_10_error_bode.png"),
                     "Figure 4.10: tracking-error frequency response of the joint-1 loop; the "
                     "notch sits at ω0 = 0.5 rad/s.")
        e0 = abs(A.error_response(lp, [w0])[0])
        s.claim(f"the linear loop's error response is zero at ω0 = {w0} rad/s, joint {j + 1} "
                "(fig. 4.10)", e0 < 1e-9, "sanity",
                f"|e/r(jω0)| = {_e(e0)}: s² + ω0² divides k and h − q")
        A_j = float(scn.reference.amplitude[j])
        late = r2.t >= 20.0
        err = float(np.abs(r2.e[late, j]).max())
        s.claim(f"the nonlinear robot tracks within 1 % of the amplitude on joint {j + 1} after "
                "the transients (t ≥ 20 s, fig. 4.11)",
                K.less(err, 0.01 * A_j, "max |e|", "1 % of the amplitude", "rad"), "behaviour")
    return s


def scara_bench(ctx) -> Section:
    """Sec. 4.4.4, figs. 4.12–4.14: the bench run with digital controllers and friction.

    Parameters
    ----------
    ctx : Context
        The report's context: the printed values, where the figures go, the progress
        callback (each simulation is a sub-step).

    Returns
    -------
    Section
        The run of scenario ``scara-bench`` (simulated, with assumed friction), runs
        extended to 12 s, a friction sweep figure and the simulated stand-in claims.

    References
    ----------
    Bisso (1999), sec. 4.4.4, Tables 4.7, 4.8, figs. 4.12–4.14.
    """
    s = Section("scara-bench", "Sec. 4.4.4, figs. 4.12–4.14 — SCARA bench run, digital "
                               "controllers at 1 ms, joint friction (simulated)")
    scn, res = _run(ctx, s, "scara-bench", "fig4_12_14_bench.png")
    fr = scn.friction
    s.p("The text blames the PD's error on the real bench on friction and the harmonic drives "
        "(sec. 4.4.4). The simulated bench has joint friction (twodof.sim.friction: Coulomb "
        "and viscous, with Karnopp's zero-velocity band and joints held by static friction "
        "while the torque holding them stays below breakaway). Its values are not the "
        "bench's, which the text does not give, nor tuned to any figure: they are the PUMA "
        "560's joints 1 and 2 (Corke and Armstrong-Hélouvry, ICRA 1994), taken to the link "
        f"through the gear ratios: Coulomb {fr.coulomb[0]:g} and {fr.coulomb[1]:g} N m, "
        f"viscous {fr.viscous[0]:g} and {fr.viscous[1]:g} N m s/rad on θ1, θ2. Harmonic-drive "
        "flexibility is not modelled here (chapter 5 treats it).")
    s.p("Figures 4.12–4.14 are <b>measurements</b> on the bench. What follows is a "
        "simulation standing in for them, with friction the text does not give; its claims "
        "are classed <i>simulated stand-in</i>: they say what the model does under the text's "
        "description, not what the bench did.")
    m2, mp, mpd = (res[c].metrics() for c in ("2dof", "pid", "pd"))
    longer = 12.0
    ctx.progress(f"bench over {longer:g} s: 2DOF, PID, PD")
    m2l, mpl = (simulate(scn, c, duration=longer).metrics() for c in ("2dof", "pid"))
    mpd_l = simulate(scn, "pd", duration=longer).metrics()
    cls = "simulated stand-in"
    for j in (0, 1):
        jn = res["2dof"].joint_names[j]
        s.claim(f"the PD keeps a steady-state error on {jn} from friction (fig. 4.12)",
                K.every(K.greater(mpd[j].ss_end, TOL, f"|e| at {scn.duration:g} s", "the band"),
                        K.greater(mpd_l[j].ss_end, TOL, f"at {longer:g} s", "the band")), cls,
                "the joint sticks where Kp e falls below the Coulomb level")
        s.claim(f"2DOF (Tustin, Table 4.7) reaches zero error on {jn} within the figure's "
                f"{scn.duration:g} s (fig. 4.14)",
                K.less(m2[j].ss_end, TOL, f"|e| at {scn.duration:g} s", "the band"), cls)
        s.claim(f"2DOF reaches zero error on {jn} despite friction",
                K.less(m2l[j].ss_end, TOL, f"|e| at {longer:g} s", "the band"), cls,
                f"settled {fmt(m2l[j].settling['move'], 3)} s after the move",
                reshaped=f"run extended from {scn.duration:g} s to {longer:g} s")
        _settles(s, m2[j], mp[j], jn, "move", "2DOF", "PID", cls=cls)
        s.claim(f"the PID's residual error on {jn} 4 s after the move is larger than the 2DOF's "
                "(fig. 4.13)", K.greater(mp[j].ss_end, m2[j].ss_end, "|e| at the end PID",
                                         "2DOF"), cls,
                f"at {longer:g} s PID {_e(mpl[j].ss_end)}, 2DOF {_e(m2l[j].ss_end)}: the PID's "
                "integral mode (Kp/Ki = 5 s) takes long to break the joint free")
    ctx.progress("bench friction sweep: 21 Coulomb levels × 3 controllers")
    s.figure(ctx.save(_friction_sweep(scn), "fig_bench_friction_sweep.png"),
             "Bench, final |e| of θ1 against the Coulomb level (a batch of runs, the "
             "shipped values times 0 to 2, 12 s each): where each controller keeps an error.")
    return s


def _friction_sweep(scn, levels=np.linspace(0.0, 2.0, 21), duration=12.0):
    """The bench's final |e| on θ1 for every controller, with the shipped Coulomb and
    viscous friction scaled by `levels` (one batch run per controller)."""
    B = levels.size
    fr = scn.friction
    batch = Friction(viscous=np.outer(levels, fr.viscous), coulomb=np.outer(levels, fr.coulomb))
    fig = Figure(figsize=(7, 4), layout="constrained")
    ax = fig.subplots()
    plant = build_plant(scn)
    first = sorted(plant.params)[0]
    for i, c in enumerate(("2dof", "pd", "pid")):
        res = simulate(replace(scn, friction=batch), c, duration=duration, metrics_only=True,
                       params={first: np.full(B, float(plant.params[first]))})
        e = res.metrics_data.ss_end[:, 0]
        ax.semilogy(levels * fr.coulomb[0], np.maximum(e, 1e-12), "o-", color=f"C{i}",
                    label=res.meta.get("label", c))
    ax.axhline(TOL, color="k", ls="--", lw=1, label=f"band {TOL:g} rad")
    ax.axvline(fr.coulomb[0], color="0.5", ls=":", lw=1, label="shipped value")
    ax.set_xlabel("Coulomb friction of θ1 (N m; θ2 scaled alike)")
    ax.set_ylabel(f"|e| of θ1 in the final window of {duration:g} s (rad)")
    ax.legend(fontsize=8)
    return fig


def planar_flexible(ctx) -> Section:
    """Sec. 5.3.4, figs. 5.4, 5.5: cascade control of the flexible-joint planar robot.

    Parameters
    ----------
    ctx : Context
        The report's context: the printed values, where the figures go, the progress
        callback (each simulation is a sub-step).

    Returns
    -------
    Section
        The run of scenario ``planar-flexible`` and the claims on the cascades' errors and
        torques, the rigid design's divergence, the PD on the links, and the pole
        variant (3.55) against (3.56).

    References
    ----------
    Bisso (1999), sec. 5.2, 5.3.4, (2.17)–(2.19), (3.55), (3.56), (5.8)–(5.15), figs. 5.4,
    5.5.
    """
    s = Section("planar-flexible", "Sec. 5.3.4, figs. 5.4, 5.5 — flexible joints, cascade "
                                   "control on inverse dynamics")
    scn, res = _run(ctx, s, "planar-flexible", "fig5_4_5_flexible.png")
    s.p("2DOF and PD are the cascade (5.8)–(5.15) with 2DOF or PD controllers in both stages, "
        "the linearizing maps computed with the nominal K, J and link parameters; "
        "rigid-robot 2DOF is the planar-rigid design (4.5), (4.6) applied to the links directly.")
    u0 = res["2dof"].u[0]
    s.p("At t = 0, with zero link error, the 2DOF cascade's torques start at "
        f"{u0[0]:.0f} and {u0[1]:.0f} N m and decay within a few milliseconds: its controllers "
        "start from zero internal state while the arm already holds itself against gravity. "
        "The dissertation does not say how its controllers were initialized; this spike, not "
        "the load, is the 2DOF cascade's peak torque over the run.")
    mpd = res["pd"].metrics()
    _zero_error_2dof(s, res["2dof"], "5.5")
    for jn, m in zip(res["pd"].joint_names, mpd):
        s.claim(f"the PD cascade does not reach zero error on {jn}: it grows with the load and "
                "the disturbance (fig. 5.4)", _worst_steady(m) > TOL and
                m.ss_end > m.ss_before["load@4s"], "sanity",
                f"{_e(m.ss_before['load@4s'])} before the load, {_e(m.ss_end)} at the end")
    _cascade_torque_in_move(s, scn, res)
    _rigid_design_diverges(s, res)
    _pd_on_links_fails(ctx, s)
    _pole_variant_decides(ctx, s, scn, res)
    return s


def _cascade_torque_in_move(s: Section, scn, res):
    """Sec. 5.3.4: during the polynomial move the 2DOF cascade's peak |u| is below the PD
    cascade's, joint by joint (the whole run's peaks and where they fall beside it)."""
    r2, rp = res["2dof"], res["pd"]
    mv = (r2.t >= scn.reference.t0) & (r2.t <= scn.reference.tf)
    for j, jn in enumerate(r2.joint_names):
        a, b = (float(np.nanmax(np.abs(r.u[mv, j]))) for r in (r2, rp))
        ta, tb = (float(np.nanmax(np.abs(r.u[:, j]))) for r in (r2, rp))
        at = float(r2.t[int(np.nanargmax(np.abs(r2.u[:, j])))])
        where = _phase_at(r2, at)
        s.claim(f"during the polynomial move the 2DOF cascade's peak |u| on {jn} is below the "
                "PD's (sec. 5.3.4)", K.less(a, b, "peak |u| during the move: 2DOF", "PD", "N m"),
                "behaviour",
                f"the move is the text's window ('na trajetória polinomial', "
                f"{scn.reference.t0:g}..{scn.reference.tf:g} s); over the whole run the 2DOF's "
                f"peak is {ta / tb:.1f}× the PD's, {ta:.1f} vs {tb:.1f} N m, at t = {at:.3f} s "
                f"({where})")


def _rigid_design_diverges(s: Section, res):
    """Sec. 5.2: the rigid-robot 2DOF design applied to the flexible links diverges, in
    the simulation and in linear theory: on each joint's flexible model (2.17)-(2.19)
    linearized about the rest pose, q/u = K / ((H s² + G + K)(J s² + K) − K²), its
    closed loop has a right-half-plane pole."""
    rig = res["rigid-2dof"]
    rigid = res["rigid-2dof"].controllers
    flex = robots.load("planar2-flexible", "real")
    growth = []
    for j, (c, m) in enumerate(zip(rigid, designer.models(flex.rigid))):
        Kj, Jj = float(flex.K[j]), float(flex.J[j])
        a = poly.sub(poly.mul([m.H_bar, 0.0, m.G_bar + Kj], [Jj, 0.0, Kj]), [Kj * Kj])
        lp = A.loop(c, plant=([Kj], a))
        growth.append(float(np.max(lp.poles.real)))
    s.claim("a rigid-robot 2DOF design applied directly to the flexible robot loses stability: "
            "the cascade is needed (sec. 5.2)", K.event(
                "diverged_at" in rig.meta and min(growth) > 0, "the simulation diverges (the "
                "engine's divergence test) and every linearized loop has a right-half-plane "
                "pole"), "behaviour",
            f"the simulation diverged at t = {rig.meta.get('diverged_at', [float('nan')])[0]:.2f}"
            " s; the linearized loops (rigid design on q/u = K/((H̄s² + Ḡ + K)(Js² + K) − K²)) "
            "have right-half-plane poles, largest real parts "
            + ", ".join(f"{g:.3g}" for g in growth) + " 1/s")


def _pd_on_links_fails(ctx, s: Section):
    """Sec. 5.2: PD on link position and speed fails whatever the gains. "Whatever the
    gains" cannot be simulated: a grid over three decades of Kp and two of the damping
    ratio Kd/Kp stands for it, 10 s from rest each, and the claim says so."""
    real = robots.load("planar2-flexible", "real")
    KP, KD_RATIO = (50.0, 500.0, 5000.0, 50000.0), (0.01, 0.1, 1.0)
    fails, kept, ds = [], [], []
    ctx.progress(f"PD on the links: {len(KP) * len(KD_RATIO)} gain pairs")
    for kp in KP:
        for ratio in KD_RATIO:
            r = simulate_system(real, [PD(kp, kp * ratio)] * 2, Hold([0.0, 0.0]), duration=10.0,
                                dt=1e-4, record_every=100, on_diverge="mark")
            worst = float(np.nanmax(np.abs(r.e)))
            d = K.event(True, f"Kp {kp:g}, Kd {kp * ratio:g}: diverges") if r.status[0] else \
                K.greater(worst, 1.0, f"Kp {kp:g}, Kd {kp * ratio:g}: largest |e|", "", "rad")
            ds.append(d)
            fell = d.holds
            fails.append(fell)
            if not fell:
                kept.append(f"Kp {kp:g}, Kd {kp * ratio:g} stays stable, largest |e| "
                            f"{worst:.2f} rad")
    held = [d for d in ds if not d.holds]
    verdict = K.every(*ds)
    s.claim("PD on link position and speed fails whatever the gains (sec. 5.2)",
            K.Decision(verdict.result, f"every pair diverges or lets the arm fall by more than "
                       f"1 rad; the pairs that do not: {'; '.join(d.criterion for d in held)}"
                       if held else "every pair diverges or lets the arm fall by more than 1 rad"),
            "behaviour", f"{sum(fails)} of the {len(fails)} pairs of a grid (Kp "
            f"{', '.join(f'{k:g}' for k in KP)}; Kd/Kp {', '.join(f'{k:g}' for k in KD_RATIO)})"
            " diverge or let the arm fall by more than 1 rad in 10 s"
            + (f"; held: {'; '.join(kept)}" if kept else ""),
            reshaped="'whatever the gains' checked on a grid of 12 gain pairs")


def _pole_variant_decides(ctx, s: Section, scn, res):
    """The cascade with the (3.55) factorization in both stages (rotor poles no faster than
    the link loop) diverges; with (3.56), δ_r = s + 10, it does not."""
    ctx.progress("the cascade with (3.55) in both stages")
    e = simulate(with_controller(scn, "2dof", poles="extended"), "2dof", on_diverge="mark")
    s.p("The pole variant decides: with the (3.55) factorization in both stages (rotor poles at "
        "~68 rad/s, no faster than the link loop) the cascade "
        + (f"diverges at t = {e.meta['diverged_at'][0]:.2f} s." if "diverged_at" in e.meta
           else "stays stable.")
        + " With (3.56) and δ_r = s + 10 (rotor poles at ~560 rad/s) it meets every claim above.")
    s.claim("with (3.55) in both stages the cascade loses stability, with (3.56) it does not",
            K.event("diverged_at" in e.meta and "diverged_at" not in res["2dof"].meta,
                    "the engine's divergence test: the (3.55) run diverges, the (3.56) run "
                    "does not"), "behaviour",
            f"(3.55): diverged at {e.meta.get('diverged_at', [math.nan])[0]:.2f} s; (3.56): "
            "stable over 10 s")
