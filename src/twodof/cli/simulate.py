"""`twodof simulate`: run an experiment (a scenario) with its controllers."""

from __future__ import annotations

import math
import sys

from ._common import add_doc, CLIError, Progress, results_dir, safe_name

ABOUT = {
    "simulate": (
        'Run an experiment: the nonlinear robot with its real parameters in closed loop '
        "with controllers designed on its nominal model, with the scenario's loads, "
        'disturbances, limits and sensors. Writes OUT/<scenario>/<controller>.csv, .mat '
        'and _metrics.json, and prints the metrics (settling band 1e-4 rad).'),
}


@add_doc
def add(sub, command):
    """Register `simulate` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_simulate``, is set as the parsed options' ``func``.

    Parameters
    ----------
    %(add_parameters)s
    """
    sm = command(sub, "simulate", ABOUT,
                        help="run an experiment: a shipped name or a scenario .toml file")
    sm.add_argument("scenario", help="scenario name (see `twodof scenarios`) or path to a .toml")
    sm.add_argument("--controller", default="all",
                    help="a controller of the scenario (e.g. 2dof, pd, pid), or all")
    sm.add_argument("--out", default="results",
                    help="results go to OUT/<scenario file name>/")
    sm.add_argument("--plot", action="store_true", help="write the error/effort figure")
    sm.add_argument("--animate", action="store_true",
                    help="write animation.html: the arm moving in 3D, every controller, the "
                         "reference and the events (opens from disk; the viz extra)")
    sm.add_argument("--params", default=None, metavar="NAME=VALUE,...",
                    help="plant parameters and event values of one variant, as a sweep names "
                         "them (e.g. m1=0.45,event2.torque=7.5); results go to "
                         "OUT/<scenario>/params-<hash>/")
    sm.set_defaults(func=cmd_simulate)


def _metrics_table(results: dict) -> str:
    """Per controller and joint, columns as wide as their longest name (a URDF's joint
    names are long); a loop that never settles is "not settled", not inf."""
    names = [(c, jn) for c, res in results.items() for jn in res.joint_names]
    wc = max([10, *(len(c) for c, _ in names)])
    wj = max([5, *(len(j) for _, j in names)])
    lines = [f"{'controller':<{wc}} {'joint':<{wj}} {'max|e|':>10} {'ss end':>10} "
             f"{'IAE':>10} {'peak|u|':>9}  settling after each phase (s)"]
    for cname, res in results.items():
        for jn, m in zip(res.joint_names, res.metrics()):
            settle = ", ".join(f"{k} {v:.3g}" if math.isfinite(v) else f"{k} not settled"
                               for k, v in m.settling.items())
            lines.append(f"{cname:<{wc}} {jn:<{wj}} {m.max_abs_e:10.3e} {m.ss_end:10.3e} "
                         f"{m.iae:10.3e} {m.peak_u:9.4g}  {settle}")
    return "\n".join(lines)


def cmd_simulate(args):
    """Run `twodof simulate`: an experiment (a scenario) with its controllers.

    Each controller asked for runs with divergence marked, not raised
    (:func:`twodof.sim.scenario.simulate`); its ``<controller>.csv``, ``.mat`` and
    ``_metrics.json`` go to ``OUT/<scenario file's stem>/`` (``params-<hash>/`` under it
    for ``--params``). Prints the metrics table, then writes the figure (``--plot``) and
    the 3D animation (``--animate``, checked before the runs).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: ``scenario``, ``controller`` (an entry, or "all"), ``out``,
        ``plot``, ``animate``, ``params`` (``NAME=VALUE,...``: one variant's plant
        parameters and event values, named as a sweep names them).

    Returns
    -------
    int
        The exit status: 0, or 2 when a loop diverged that the scenario does not expect
        to (``diverges = true``), or stayed stable when it expects it to diverge (one
        line on stderr; the results are written either way).

    Raises
    ------
    CLIError
        A controller the scenario does not have, a malformed ``--params``, or an
        ``--out`` folder holding another scenario's results.
    ScenarioError
        An unknown or malformed scenario, or a design that fails.
    VizError
        ``--animate`` for an arm that cannot be drawn, or without the viz extra.
    """
    from ..sim.scenario import load_scenario, simulate
    scn = load_scenario(args.scenario)
    which = list(scn.controllers) if args.controller == "all" else [args.controller]
    for c in which:
        if c not in scn.controllers:
            raise CLIError(f"--controller: {scn.origin} has no controller {c!r} (it has "
                           f"{', '.join(scn.controllers)}, or all)")
    robot = None
    if args.params is not None:
        scn, robot, tag = _variant(scn, args.params)
    arm = None
    if args.animate:                  # refused before the runs: no drawing, no viewer
        from ..sim.scenario import build_plant
        from ..viz import arm_of
        from ..viz.html import viewer_js
        plant = build_plant(scn)
        arm = plant.with_params(**robot) if robot else plant
        arm_of(arm)
        viewer_js()
    out = results_dir(args.out, scn)
    if args.params is not None:
        out = out / f"params-{tag}"
    results, surprises = {}, []
    for c in which:
        res = simulate(scn, c, progress=Progress(f"{scn.stem} {c}"), on_diverge="mark",
                       params=robot or None)
        expected = scn.controllers[c].diverges
        if "diverged_at" in res.meta:
            at = f"the closed loop diverged at t = {res.meta['diverged_at'][0]:.4f} s"
            if expected:
                print(f"note: {c}: {at}, as the scenario expects (diverges = true); "
                      "its results stop there")
            else:
                surprises.append(f"{c}: {at}; its results stop there")
        elif expected:
            surprises.append(f"{c}: the scenario expects this loop to diverge "
                             "(diverges = true) and it stayed stable")
        results[c] = res
        stem = safe_name(c, "controller")
        res.save_csv(out / f"{stem}.csv")
        res.save_mat(out / f"{stem}.mat")
        res.save_metrics(out / f"{stem}_metrics.json")
    print(_metrics_table(results))
    if args.plot:
        from .. import plots    # matplotlib (~0.3 s): only when a figure is drawn
        fig = plots.time_response_figure(results, scn.title + (f" (figs. {scn.figures})"
                                                               if scn.figures else ""))
        path = plots.save(fig, out / f"{safe_name(scn.stem)}.png")
        print(f"figure     {path}")
    if arm is not None:
        from ..viz import write_animation
        path = write_animation(out / "animation.html", results, arm, scn.events,
                               title=scn.title)
        print(f"animation  {path}")
    print(f"results    {out}/")
    if surprises:
        print(f"twodof: error: {'; '.join(surprises)} (results in {out}/)", file=sys.stderr)
        return 2
    return 0


def _variant(scn, text):
    """(scenario, robot parameters, tag) of `--params NAME=VALUE,...`."""
    from ..sweep.spec import SweepError, variant_of
    values = {}
    if not text.strip():
        raise CLIError("--params: give NAME=VALUE pairs, e.g. m1=0.45,event1.mL=0.6")
    for item in text.split(","):
        name, eq, v = item.partition("=")
        name = name.strip()
        try:
            x = float(v)
        except ValueError:
            x = math.nan
        if not eq or not name or not math.isfinite(x):
            raise CLIError(f"--params: {item.strip()!r} is not NAME=NUMBER")
        if name in values:
            raise CLIError(f"--params: {name} given twice")
        values[name] = x
    try:
        return variant_of(scn, values, "--params")
    except SweepError as e:
        raise CLIError(f"--params: {str(e).removeprefix('--params: ')}") from None
