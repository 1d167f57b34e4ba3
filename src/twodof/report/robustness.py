"""Report section: robustness over whole uncertainty sets (issue 12).

The dissertation shows robustness at a few points (the real plant of Tables 4.1 and
A.2 against the nominal design model). This section runs the shipped sweep files over
the parameter box those tables span (planar robot) or an assumed +-10 % box (SCARA, for
which Table A.2 gives one set), with the nominal designs of the text, and counts the
variants in which each controller meets the report's zero-error criterion (the 1e-4
band at the end of the run). It then checks the linear robustness test against the
simulation: for a subset of variants, the text's nominal 2DOF design on the variant's
own decoupled joint models (2.8), loaded, must give a stable loop with ||S||_inf <= 2
(3.19) and |S W_s| < 1 (3.28) for the scenario's disturbance; where it does, does the
nonlinear simulation of that variant meet the criterion?
"""

from __future__ import annotations

import numpy as np

from .. import analysis as A
from .. import designer
from ..sim.scenario import build_controllers, build_plant, load_scenario
from ..sweep import load_sweep, run_chunk
from ..sweep import summary as S
from ..sweep.spec import variant_scenario
from . import criteria as K
from .html import Section, esc, table
from .loops import OMEGA_CHECK

__all__ = ["robustness"]

#: the frequency grid of every loop condition of the report (loops.OMEGA_CHECK)
_OMEGA = np.logspace(np.log10(OMEGA_CHECK[0]), np.log10(OMEGA_CHECK[1]), OMEGA_CHECK[2])
_GRID = f"{OMEGA_CHECK[0]:g}..{OMEGA_CHECK[1]:g} rad/s, {OMEGA_CHECK[2]} points"

#: variants of each sweep whose linear test is computed (the first ones of the sample
#: body, after the corners: a spread-out subset)
LINEAR_SUBSET = 64


def _linear_robust(scn, ctrls, values, amplitude) -> str:
    """The nominal design on one variant's loaded joint models: "" if it is stable with
    ||S||inf <= 2 and |S W_s| < 1 on every joint, else the first condition that fails
    ("unstable", "S_inf" or "(3.28)")."""
    scn_v, robot = variant_scenario(scn, values)
    plant = build_plant(scn_v).with_params(**robot) if robot else build_plant(scn_v)
    load = next((e for e in scn_v.events if e.kind == "load"), None)
    if load is not None:
        plant = plant.with_load(float(np.asarray(load.values.get("mL", 0.0))),
                                float(np.asarray(load.values.get("JL", 0.0))))
    for c, (num, den) in zip(ctrls, (tuple(m) for m in designer.models(plant))):
        if c is None:
            continue
        lp = A.loop(c, plant=(num, den))
        if not lp.stable:
            return "unstable"
        if lp.S_inf > 2.0:
            return "S_inf"
        W_s = A.disturbance_weight(num, den, amplitude)
        if not A.check_disturbance(lp, W_s, _OMEGA, exact=True).holds:
            return "(3.28)"
    return ""


def _one(ctx, s: Section, name: str):
    """One shipped sweep in the section: its runs and summary page, the claims on each
    controller over the set, and the linear test against the simulation."""
    spec, chunks, summ = _run_sweep(ctx, s, name)
    _sweep_claims(s, name, spec, summ)
    _linear_against_simulation(ctx, s, name, spec, chunks)


def _run_sweep(ctx, s: Section, name: str) -> tuple:
    """Run the sweep `name` chunk by chunk and add its summary page (figures renamed by
    the sweep, so that two sweeps' do not overwrite each other); returns (spec, chunks,
    summary)."""
    spec = load_sweep(name)
    chunks = []
    for k in range(spec.n_chunks):
        lo_k, hi_k = k * spec.chunk, min((k + 1) * spec.chunk, spec.n_variants)
        ctx.progress(f"sweep {name}: chunk {k + 1} of {spec.n_chunks} (variants "
                     f"{lo_k}..{hi_k - 1} of {spec.n_variants})")
        chunks.append(run_chunk(spec, k))
    summ = S.summarize(spec, chunks)
    body = S.page_sections(summ, ctx.out, Section, table, esc)
    # the figures of two sweeps must not overwrite each other
    for i, frag in enumerate(body.body):
        body.body[i] = frag.replace('src="sweep_', f'src="{name}_sweep_')
    for f in ("sweep_histograms.png", "sweep_vs_parameters.png"):
        (ctx.out / f).replace(ctx.out / f"{name}_{f}")
        ctx.figures.append(f"{name}_{f}")
    s.add(f"<h3>{esc(name)}: {spec.n_variants} variants, {len(spec.names)} parameters</h3>")
    s.body.extend(body.body)
    return spec, chunks, summ


def _sweep_claims(s: Section, name: str, spec, summ):
    """What the text's controllers do over the whole set: the 2DOF design keeps zero
    steady-state error (sec. 3.5), a PD leaves one, a PID nulls it within the text's 10 s."""
    cs = summ.controllers
    t = cs["2dof"]
    band = float(spec.requirements.get("ss_end", 1e-4))
    s.claim(f"{name}: the 2DOF design keeps zero steady-state error on every plant of the "
            "set (sec. 3.5)", K.every(K.less(t.worst["ss_end"][0], band, "worst final |e|",
                                             "the band"),
                                      K.event(t.stable == t.variants, "all variants stable")),
            "behaviour",
            f"{t.meets} of {t.variants} variants within the {band:g} band at the end; "
            f"{t.stable} stable; the worst is variant {t.worst['ss_end'][1]}",
            reshaped="the text's one real plant extended to the box of the sweep file")
    assumed = "; PD and PID gains assumed (the text gives none for this run)" \
        if name.startswith("scara") else ""
    box = "the text's one real plant extended to the box of the sweep file" + assumed
    if "pd" in cs:
        o = cs["pd"]
        s.claim(f"{name}: PD leaves a steady-state error on every plant of the set",
                o.meets == 0, "sanity", f"{o.variants - o.meets} of {o.variants} variants "
                f"outside the band (least final |e| above it); worst {o.worst['ss_end'][0]:.2e}:"
                " a PD holds a torque only with an error", reshaped=box)
    if "pid" in cs:
        o = cs["pid"]
        s.claim(f"{name}: PID nulls the error within the text's 10 s on every plant of the set",
                K.less(o.worst["ss_end"][0], band, "worst final |e|", "the band"), "behaviour",
                f"{o.meets} of {o.variants} variants within the band at 10 s", reshaped=box)


def _linear_against_simulation(ctx, s: Section, name: str, spec, chunks):
    """The linear robustness test (stable, ‖S‖∞ ≤ 2 (3.19), |S W_s| < 1 (3.28) on each
    variant's loaded joint models) on a subset of LINEAR_SUBSET variants, tabulated
    against the nonlinear simulation's verdict on the same variants, and the claim that
    they agree where the test says robust."""
    scn = load_scenario(spec.scenario)
    ctrls = build_controllers(scn, "2dof")
    dist = next((e for e in scn.events if e.kind == "disturbance"), None)
    amp = float(np.max(np.abs(dist.values["torque"]))) if dist is not None else 1.0
    start = 2 ** len(spec.names) if spec.corners else 0
    lo, hi = start, min(start + LINEAR_SUBSET, spec.n_variants)
    vals = spec.values(lo, hi)
    sim = {int(v): bool(m) for c in chunks for v, m, cc in
           zip(c["variant"], c["meets"], c["controller"]) if cc == "2dof"}
    counts = {(a, b): 0 for a in (True, False) for b in (True, False)}
    why = {"unstable": 0, "S_inf": 0, "(3.28)": 0}
    ctx.progress(f"sweep {name}: the linear test on {hi - lo} variants")
    for i in range(hi - lo):
        fail = _linear_robust(scn, ctrls, {k: float(v[i]) for k, v in vals.items()}, amp)
        if fail:
            why[fail] += 1
        counts[(not fail, sim[lo + i])] += 1
    s.add(table([f"2DOF, {esc(S.variant_range(spec, lo, hi))}", "simulation: zero error",
                 "simulation: error above the band"],
                [["linear test (3.19), (3.28): robust", f"{counts[(True, True)]}",
                  f"{counts[(True, False)]}"],
                 ["linear test: not shown robust", f"{counts[(False, True)]}",
                  f"{counts[(False, False)]}"]]))
    passed, n = counts[(True, True)] + counts[(True, False)], hi - lo
    all_zero = counts[(True, False)] + counts[(False, False)] == 0
    reasons = ", ".join(f"{v} by {k if k != 'S_inf' else '‖S‖∞ > 2'}" for k, v in why.items()
                        if v) or "none"
    s.claim(f"{name}: where the linear test (stable, ||S||∞ ≤ 2 (3.19), |S W_s| < 1 (3.28) on "
            "the variant's loaded joint models) says robust, the nonlinear simulation agrees",
            counts[(True, False)] == 0 and counts[(True, True)] > 0, "consistency",
            f"twodof's linear analysis against twodof's simulation, no printed value: "
            f"{passed} of {n} variants pass the linear test and every one has zero error in "
            "simulation"
            + (f"; this cannot fail here, since all {n} have zero error in simulation"
               if all_zero else "")
            + f". {n - passed} of {n} fail the linear test ({reasons}), and "
            f"{counts[(False, True)]} of those have zero error all the same (the test is "
            "sufficient, not necessary)"
            + (": on this set it says little about the nonlinear robot"
               if counts[(False, True)] > n / 2 else "") + f"; (3.28) on {_GRID}")


def robustness(ctx) -> Section:
    """Robustness over uncertainty sets: the shipped sweeps (issue 12).

    For the sweeps ``planar-rigid`` and ``scara-regulation``: every controller of the
    text, designed on the nominal model, over the sweep's box (its corners and a Sobol
    sample), counted by the zero-error criterion (largest |e| in the final 0.1 s below
    1e-4 rad or m); then the linear robustness test on a subset of variants against the
    simulation.

    Parameters
    ----------
    ctx : Context
        The report's context (its progress callback: each sweep is a sub-step).

    Returns
    -------
    Section
        Per sweep, the counts per controller and the linear test against the
        simulation, with their claims.

    References
    ----------
    Bisso (1999), sec. 3.5; Table 4.1 (the planar box), Table A.2 (the SCARA's one
    parameter set, around which the box is assumed); (2.8), (3.19), (3.28).
    """
    s = Section("robustness", "Robustness over uncertainty sets — planar robot and SCARA "
                "(sweeps)")
    s.p("Each controller of the text, designed on the nominal model, over every plant of "
        "the sweep file's box (twodof sweep &lt;name&gt; runs the same, with Parquet "
        "results): corners of the box plus a Sobol sample. The criterion is the report's: "
        "the largest |e| in the final 0.1 s below 1e-4 rad (or m).")
    for name in ("planar-rigid", "scara-regulation"):
        _one(ctx, s, name)
    return s
