"""`twodof excite`: an exciting trajectory for identification, as a scenario to run."""

from __future__ import annotations


from ._common import (add_doc, 
    CLIError,
    Progress,
    _command_text,
    _per_joint_arg,
    _positive,
    _robot_and_lock,
)
from .identify import IDENTIFY_HELP

ABOUT = {
    "excite": (
        "Optimize a Fourier-series excitation (Swevers et al. 1997) for the robot's "
        'base-parameter regressor (its condition number and smallest singular value, '
        "within the joints' position, speed and acceleration bounds) and write the "
        'scenario that runs it under a baseline controller.'),
}


@add_doc
def add(sub, command):
    """Register `excite` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_excite``, is set as the parsed options' ``func``, with
    ``blas_threads=1`` (many small SVDs: one BLAS thread is faster on a loaded machine).

    Parameters
    ----------
    %(add_parameters)s
    """
    ex = command(sub, "excite", ABOUT, legend=IDENTIFY_HELP[IDENTIFY_HELP.index(
                      "How to excite it safely"):],
                  help="an exciting trajectory for identification (Fourier series, "
                       "condition number minimized) as a scenario to run")
    ex.add_argument("robot", help="a shipped robot (planar2, scara4, ur5, ...), a URDF or a "
                                  "robot file (.toml)")
    ex.add_argument("--out", required=True, help="the scenario file to write (.toml)")
    ex.add_argument("--harmonics", type=int, default=5, help="harmonics per joint")
    ex.add_argument("--period", type=_positive("--period", hi=3600.0, unit=" s"),
                    default=10.0, help="base period, s")
    ex.add_argument("--periods", type=int, default=2, help="periods the scenario runs")
    ex.add_argument("--rate", type=_positive("--rate", hi=20000.0, unit=" Hz"),
                    default=1000.0, help="sample rate of the digital controllers and the log")
    ex.add_argument("--range", type=_positive("--range", hi=1.0), default=0.5,
                    help="fraction of each joint's range the motion stays in, about its middle")
    ex.add_argument("--qd-max", help="speed bounds, one or one per joint (rad/s, m/s; default "
                                     "1 and 0.1, or half the URDF's velocity limits, or the "
                                     "scenario's [safety])")
    ex.add_argument("--qdd-max", help="acceleration bounds, one or one per joint (rad/s^2, "
                                      "m/s^2; default 5 and 0.5)")
    ex.add_argument("--scenario", help="take position and speed bounds from this scenario's "
                                       "[safety] and torque limits from its [robot]")
    ex.add_argument("--lock", help='URDF joints held fixed, e.g. "finger_1 finger_2"')
    ex.add_argument("--rho", default="1e11", help="2DOF weights of the scenario's controllers")
    ex.add_argument("--sigma", default="1e4", help="observer weights")
    ex.add_argument("--seed", type=int, default=0, help="seed of the optimizer's start")
    # small matrices, many calls: one BLAS thread (on a loaded 2-core machine OpenBLAS's
    # threads waited on each other for up to 1 s per 360x54 SVD)
    ex.set_defaults(func=cmd_excite, blas_threads=1)








def cmd_excite(args):
    """Run `twodof excite`: an optimized Fourier excitation, written as a scenario to run.

    The bounds (:func:`twodof.identify.excitation.limits_for`: the middle ``--range`` of
    each joint's range, the speed and acceleration bounds, or a scenario's [safety]);
    the excitation (:func:`twodof.identify.excitation.design_excitation`); its torques
    checked against the torque limits (``--scenario``'s [robot], else the URDF's effort
    limits, if any); the 2DOF and PD controllers of design-robot with ``--rho``,
    ``--sigma``; and the scenario written to ``--out``. Prints the condition number, the
    peaks against their bounds, and the next commands.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: ``robot``, ``out`` (the scenario file), ``harmonics``,
        ``period`` (s), ``periods``, ``rate`` (Hz), ``range`` (a fraction), ``qd_max``
        (rad/s, m/s), ``qdd_max`` (rad/s², m/s²), ``scenario``, ``lock``, ``rho``,
        ``sigma`` (text: one value or one per joint), ``seed``.

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    CLIError
        A malformed option, an unknown robot, or a ``--scenario`` of another joint count.
    ScenarioError
        The ``--scenario`` file cannot be read.
    IdentifyError
        Bounds that leave no room to move, no trajectory found within them, or a torque
        above its limit.
    OutputError
        ``--out`` exists and twodof did not write it, or its folder is missing (checked
        before the optimization).
    DesignError
        The controllers of the scenario cannot be designed.

    References
    ----------
    Swevers, Ganseman, Tükel, De Schutter and Van Brussel (1997); Gautier and Khalil
    (1992).
    """
    from pathlib import Path

    from .._io import atomic_write_text
    from ..identify.excitation import (design_excitation, limits_for, robot_lines,
                                       scenario_text, torque_check)
    from ..robot_design import design_robot
    from ..sim.scenario import load_scenario
    robot, lock = _robot_and_lock(args)
    safety, limit = None, None
    if args.scenario:
        scn = load_scenario(args.scenario)
        if scn.n != robot.n:
            raise CLIError(f"--scenario {args.scenario}: {scn.n} joints, the robot {robot.n}")
        safety, limit = scn.safety, scn.torque_limit
    qd = _per_joint_arg(args.qd_max, "--qd-max", robot.n) if args.qd_max else None
    qdd = _per_joint_arg(args.qdd_max, "--qdd-max", robot.n) if args.qdd_max else None
    lim = limits_for(robot, safety, qd, qdd, span=args.range)
    if limit is None and getattr(robot, "effort_limits", ()):
        limit = list(robot.effort_limits)
    out = Path(args.out)
    from .._io import check_user_target
    check_user_target(out)                   # refused before the minutes of optimizing
    exc = design_excitation(robot, harmonics=args.harmonics, period=args.period, limits=lim,
                            seed=args.seed, progress=Progress("excite"))
    peak = torque_check(robot, exc, limit) if limit is not None else None
    rho = _per_joint_arg(args.rho, "--rho", robot.n)
    sigma = _per_joint_arg(args.sigma, "--sigma", robot.n)
    design = design_robot(robot, rho, sigma)
    command = _command_text(args, "excite", ("robot",))
    text = scenario_text(robot_lines(args.robot, robot, lock), robot, exc, args.periods,
                         args.rate, design, command)
    atomic_write_text(out, text, user_path=True)
    ref = exc.reference
    print(f"excitation {robot.name}: {ref.a.shape[1]} harmonics of {ref.period:g} s, "
          f"{args.periods} periods at {args.rate:g} Hz")
    print(f"cond       {exc.cond:.4g} (random start {exc.cond_start:.4g}; "
          f"{exc.iterations} SLSQP iterations, {exc.seconds:.1f} s)")
    fmt = lambda v: " ".join(f"{x:.3g}" for x in v)   # noqa: E731
    print(f"peak |r-c| {fmt(exc.peak['q'])}   (bound {fmt(lim.hi - lim.center)})")
    print(f"peak |r'|  {fmt(exc.peak['qd'])}   (bound {fmt(lim.qd)})")
    print(f"peak |r''| {fmt(exc.peak['qdd'])}   (bound {fmt(lim.qdd)})")
    if peak is not None:
        print(f"peak |u|   {fmt(peak)} N m of the description   (limit {fmt(limit)})")
    print(f"scenario   {out}")
    print(f"next       twodof run {out} --log run1   then   twodof identify run1.csv "
          f"--robot {args.robot} --scenario {out} --out identified/")
    return 0
