"""`twodof identify`: a robot identified from a logged run."""

from __future__ import annotations

import sys

from ._common import add_doc, CLIError, _command_text, _positive, _robot_and_lock

ABOUT = {
    "identify": (
        'Identify a robot from a logged run: its base parameters with their standard '
        'deviations, friction, and a physically consistent robot nearest to them; '
        'writes an identified robot file, a scenario on it, a sweep over the 3-sigma '
        'box and a page (index.html) into --out.'),
}


@add_doc
def add(sub, command):
    """Register `identify` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_identify``, is set as the parsed options' ``func``, with
    ``blas_threads=1``.

    Parameters
    ----------
    %(add_parameters)s
    """
    idp = command(sub, "identify", ABOUT, legend=IDENTIFY_HELP,
                   help="identify a robot's masses, inertias and friction from a logged "
                        "run; write an identified robot, a scenario, a sweep and a page")
    idp.add_argument("log", help="the run's log: twodof run's .csv or .mat, or a CSV with "
                                 "--columns")
    idp.add_argument("--robot", required=True,
                     help="the robot's description: a shipped robot, a URDF or a robot file")
    idp.add_argument("--out", required=True, help="folder for the results (created; files "
                                                  "twodof did not write are never replaced)")
    idp.add_argument("--validate", metavar="LOG2", help="a second run's log: its torques "
                                                        "predicted by the identified model")
    idp.add_argument("--scenario", help="the scenario the logs were run from (default: a "
                                        "shipped one of the robot): the identified scenario, "
                                        "sweep and simulated comparison are made from it")
    idp.add_argument("--controller", help="the scenario's controller the validation run used "
                                          "(default 2dof)")
    idp.add_argument("--columns", help='a CSV\'s columns, in the robot\'s joint order: '
                                       '"t=time; q=pos1,pos2; tau=trq1,trq2"')
    idp.add_argument("--torque", choices=("held", "previous", "sampled"), default="held",
                     help="held: each torque acts from its sample to the next (a command; "
                          "twodof run); previous: from the sample before (twodof simulate's "
                          "digital runs); sampled: measured at its sample")
    idp.add_argument("--cutoff", type=_positive("--cutoff", hi=1e6, unit=" Hz"),
                     help="position filter cut-off, Hz (default: 8 times the top of the "
                          "positions' spectrum)")
    idp.add_argument("--decimate", type=int, help="keep every D-th sample (default: from the "
                                                  "cut-off)")
    idp.add_argument("--min-speed", type=float, default=0.05,
                     help="rad/s (m/s): samples of a slower joint are not used (stiction)")
    idp.add_argument("--lock", help='URDF joints held fixed, e.g. "finger_1 finger_2"')
    idp.set_defaults(func=cmd_identify, blas_threads=1)


# ------------------------------------------------------------------ excite, identify (issue 20)

IDENTIFY_HELP = """\
From a logged run to an identified robot: base parameters (the combinations of masses,
first moments and inertias the torques determine), their standard deviations, friction
(viscous, Coulomb, offset per joint), a physically consistent robot nearest to them, and
files the rest of twodof takes: DIR/<robot>-identified.toml (a robot file for
design-robot, scenarios, tune, sweep; for an arm from a URDF also a URDF copy with the
identified inertials), a scenario on the identified robot, a sweep over the
identification's 3-sigma box, and DIR/index.html.

What to log on a real robot: every joint's position (the encoder, as measured: the
filters do the smoothing) and the torque the joint receives (the command your loop
sends, after any gear ratio and torque constant: joint-side N m, N for prismatic; or a
measured joint torque), with a time stamp, at a fixed rate of 500 Hz to 1 kHz or more
(identify needs f_s above 10 times the cut-off, and the cut-off 8 times the motion's
band). A CSV with a header: give --columns "t=time; q=pos1,pos2; tau=trq1,trq2" in the
robot's joint order. twodof run's logs (.csv, .mat) are read as they are.

How to excite it safely: generate the trajectory with `twodof excite`, which keeps every
joint inside the middle of its range (--range), below speed and acceleration bounds
(--qd-max, --qdd-max, or a scenario's [safety]), starting and ending at rest, and writes
a [safety] table (limits 10 % wider, hold on a fault). Run it first on the simulated robot
(twodof run), then on the hardware at reduced bounds, with the emergency stop in reach,
payload off, and nothing in the workspace; raise the bounds step by step.
"""


def _identify_options(args):
    from ..identify.estimate import Options
    from ..identify.logs import parse_columns
    columns = parse_columns(args.columns) if args.columns else None
    return columns, Options(cutoff=args.cutoff, decimate=args.decimate, torque=args.torque,
                            min_speed=args.min_speed)


def _identify_progress():
    """Stage lines on stderr, on a terminal only."""
    if not sys.stderr.isatty():
        return None

    def say(stage, seconds):
        print(f"identify   {stage} ({seconds:.1f} s)", file=sys.stderr, flush=True)
    return say


def _identify_write(out, files: dict, figures: dict) -> list:
    """Write every file into `out` (created; its parent must exist), each replacing only
    a file twodof wrote; all targets are checked before the first is written."""
    from pathlib import Path

    from .. import plots
    from .._io import atomic_write_text, check_user_target
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise CLIError(f"--out {out}: not a directory")
    if not out.parent.is_dir():
        raise CLIError(f"--out {out}: no directory {out.parent}; create it first")
    targets = [out / n for n in list(files) + list(figures)]
    if out.is_dir():
        for t in targets:
            check_user_target(t)
    out.mkdir(exist_ok=True)
    for name, text in files.items():
        atomic_write_text(out / name, text, user_path=True)
    for name, fig in figures.items():
        plots.save(fig, out / name, user_path=True)
    return targets


def _print_identification(ident, motion, written, stem, out):
    import numpy as np
    est, B = ident.est, ident.B
    print(f"identified {ident.robot.name} from {ident.log.origin}: {ident.log.t.size} "
          f"samples, cut-off {ident.prep.cutoff:.3g} Hz, every {ident.prep.decimation}th kept, "
          f"condition number {est.deficiency.cond:.4g}")
    w = max(len(n) for n in B.names)
    print(f"{'base parameter':<{w}} {'description':>12} {'identified':>12} {'std':>10} "
          f"{'std %':>8}")
    nom = ident.beta_nominal
    for k, n in enumerate(B.names):
        print(f"{n:<{w}} {nom[k]:12.6g} {est.beta[k]:12.6g} {est.std[k]:10.3g} "
              f"{est.rel_std[k]:8.3g}")
    for label, f in (("torque fit", ident.fit_log), ("validation", ident.validation)):
        if f is not None:
            print(f"{label:<10} " + ", ".join(
                f"{nm} RMS {r:.3g} N m R² {q:.4f}" for nm, r, q in zip(
                    ident.robot.joint_names, f.rms, f.r2) if np.isfinite(r)))
    if motion is not None:
        print("simulated  " + ", ".join(f"{nm} RMS {r:.3g}" for nm, r in
                                        zip(ident.robot.joint_names, motion.rms)))
    print(f"files      {len(written)} in {out}/ (index.html)")
    print(f"next       twodof design-robot {out}/{stem}.toml --rho 1e11 --sigma 1e4 --out "
          "ctrl/")


def cmd_identify(args):
    """Run `twodof identify`: a robot identified from a logged run, written into ``--out``.

    :func:`twodof.identify.pipeline.identify` of the log (and ``--validate``'s), then
    the files (the identified robot file, for an arm from a URDF a URDF copy, a
    scenario on the identified robot, a sweep over the 3-sigma box, the figures and
    ``index.html``), every target checked before the first is written. Prints the
    base parameters beside the description's with their standard deviations, the
    torque fits, and the next commands.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: ``log``, ``robot``, ``out``, ``validate`` (a second log),
        ``scenario`` (the logs' scenario: its reference's period is used), ``controller``,
        ``columns``, ``torque`` ("held", "previous" or "sampled"), ``cutoff`` (Hz),
        ``decimate``, ``min_speed`` (rad/s, m/s), ``lock``.

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    CLIError
        An unknown robot, the files of the identification cannot be made, or ``--out`` is
        not a directory or has no parent folder.
    IdentifyError
        A malformed ``--columns`` or log, another robot's joint count, a log too short,
        or a base parameter the run leaves unresolved.
    ScenarioError
        The ``--scenario`` file cannot be read.
    OutputError
        A target exists that twodof did not write.

    References
    ----------
    Gautier (1990); Gautier and Khalil (1992); Swevers et al. (1997).
    """
    import tempfile

    from ..identify.output import identification_files
    from ..identify.page import figures, page
    from ..identify.regressor import IdentifyError
    from ..identify.pipeline import identify
    robot, lock = _robot_and_lock(args)
    columns, options = _identify_options(args)
    period = None
    if args.scenario:
        from ..sim.scenario import load_scenario
        ref = load_scenario(args.scenario).reference
        period = getattr(ref, "period", None)
    ident = identify(args.log, robot, columns=columns, options=options,
                     validate=args.validate, progress=_identify_progress(), period=period)
    with tempfile.TemporaryDirectory(prefix="twodof-identify-") as tmp:
        try:
            stem, files, motion, notes = identification_files(
                ident, lock, tmp, command=_command_text(args, "identify", ("log",)),
                scenario=args.scenario, controller=args.controller)
        except IdentifyError as e:
            raise CLIError(str(e)) from None
    figs = figures(ident, motion)
    commands = [f"twodof design-robot {args.out}/{stem}.toml --rho 1e11 --sigma 1e4 --out ctrl/"]
    if f"{stem}-scenario.toml" in files:
        commands += [f"twodof simulate {args.out}/{stem}-scenario.toml",
                     f"twodof sweep {args.out}/{stem}-sweep.toml --out sweep-{stem}"]
    commands.append(f"twodof tune   (Plant: robot joint, file {args.out}/{stem}.toml)")
    files["index.html"] = page(ident, commands, sorted(list(files) + list(figs)), motion,
                               notes)
    written = _identify_write(args.out, files, figs)
    for note in notes:
        print(f"note       {note}")
    _print_identification(ident, motion, written, stem, args.out)
    return 0
