"""`twodof analyze`: a design's loop analysis (margins, ||S||inf, the disturbance condition)."""

from __future__ import annotations

import json

from ._common import add_doc, PLOT_FORMATS, _floats, _plot_path, _poly_text, _positive
from .design import _add_design_args, _design_from_args, _design_text, design_summary

ABOUT = {
    "analyze": (
        'Design as `twodof design` does, then analyse the loop: ||S||inf, gain and '
        'phase margins with their bounds (3.18), the input-disturbance condition '
        '(3.28)/(3.30) for a step of --disturbance, optionally against a PD or PID on '
        'the same plant, and a figure of |L|, |S|, |C| and |W_s|.'),
}


@add_doc
def add(sub, command):
    """Register `analyze` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_analyze``, is set as the parsed options' ``func``.

    Parameters
    ----------
    %(add_parameters)s
    """
    a = command(sub, "analyze", ABOUT,
                       help="loop analysis of a design (margins, ||S||inf, disturbance check)")
    _add_design_args(a)
    a.add_argument("--disturbance", type=_positive("--disturbance", hi=1e12), default=1.0,
                   help="step input disturbance amplitude of the weight W_s (3.68)")
    a.add_argument("--pd", type=_floats("--pd", 2), metavar='"KP KD"',
                   help="compare with a PD controller")
    a.add_argument("--pid", type=_floats("--pid", 3), metavar='"KP KI KD"',
                   help="compare with a PID controller")
    a.add_argument("--plot", type=_plot_path("--plot"), metavar="FILE.png",
                   help=f"write |L|, |S|, |C|, |W_s| to a figure ({', '.join(PLOT_FORMATS)})")
    a.add_argument("--json", action="store_true", help="print a JSON object")
    a.set_defaults(func=cmd_analyze)


def cmd_analyze(args):
    """Run `twodof analyze`: design as `twodof design` does, then analyse the loop.

    Prints the design, then the input-disturbance check of a step of ``--disturbance``
    through the weight W_s (3.68) in its low-frequency form ``|L| > |W_s|`` (3.30) and its
    exact form ``|S W_s| < 1`` (3.28), and ‖S‖∞ of a PD or PID on the same plant if asked;
    or all of it as one JSON object (``--json``). ``--plot`` writes the figure of
    ``|L|``, ``|S|``, ``|C|`` and ``|W_s|``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: the design's, ``num``, ``den`` (the plant's c(s) and a(s)
        as text), ``rho``, ``sigma``, ``reference``, ``w0`` (rad/s), ``poles``,
        ``delta_r``, ``a_bar``, ``observer_roots``;
        and ``disturbance`` (the step's amplitude, N m), ``pd`` ([Kp, Kd]), ``pid``
        ([Kp, Ki, Kd]), ``plot`` (a .png, .pdf or .svg path), ``json``.

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    CLIError
        A malformed polynomial or observer root, or ``--reference sine`` without ``--w0``.
    PlantError, WeightError, DesignError
        The design refused (:func:`twodof.design.lqr_2dof`): an improper or non-coprime
        plant, a weight not > 0, observer roots not n − 1 stable values.
    DesignError
        The 2DOF loop is unstable (its margins are not defined).
    OutputError
        The figure's file exists and twodof did not write it, or its folder is missing.

    References
    ----------
    Bisso (1999), (3.18), (3.28), (3.30), (3.68).
    """
    from .. import analysis as A
    from .. import plots
    from ..pid import PD, PID
    ctrl = _design_from_args(args)
    lp = A.loop(ctrl, name="2DOF")
    W_s = A.disturbance_weight(ctrl.num, ctrl.den, args.disturbance)
    checks = [A.check_disturbance(lp, W_s), A.check_disturbance(lp, W_s, exact=True)]
    m = A.margins(lp)
    s = design_summary(ctrl, m)
    s["loop_checks"] = [{"equation": c.equation, "holds": c.holds, "failing": list(c.failing),
                         "worst_margin": c.worst, "w_worst": c.w_worst} for c in checks]
    extra = {}
    if args.pd:
        extra["PD"] = A.loop(PD(*args.pd), plant=(ctrl.num, ctrl.den))
    if args.pid:
        extra["PID"] = A.loop(PID(*args.pid), plant=(ctrl.num, ctrl.den))
    for label, other in extra.items():
        s.setdefault("compare", {})[label] = {"S_inf": other.S_inf if other.stable else None,
                                              "stable": other.stable}
    if args.plot:
        fig = plots.analysis_figure(lp, W_s, extra=extra,
                                    title=f"2DOF on {_poly_text(ctrl.num)} / ({_poly_text(ctrl.den)})")
        plots.save(fig, args.plot, user_path=True)
    if args.json:
        print(json.dumps(s, indent=2))
        return 0
    lines = [_design_text(ctrl, s, m)]
    for c in checks:
        status = "holds" if c.holds else f"FAILS on {c.failing}"
        lines.append(f"check      {c.equation}: {status} (worst margin {c.worst:.3g} "
                     f"at {c.w_worst:.3g} rad/s)")
    for label, other in extra.items():
        lines.append(f"compare    {label}: ||S||inf = {other.S_inf:.4f}" if other.stable
                     else f"compare    {label}: closed loop unstable")
    if args.plot:
        lines.append(f"plot       {args.plot}")
    print("\n".join(lines))
    return 0
