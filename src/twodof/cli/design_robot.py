"""`twodof design-robot`: every joint of an arm designed at once, written as controller files."""

from __future__ import annotations

import json
import os
import re

from ._common import (add_doc, 
    EXIT_USAGE,
    CLIError,
    Progress,
    _finite,
    _per_joint_arg,
    _robot_arg,
    safe_name,
)

ABOUT = {
    "design-robot": (
        'Design every joint of an arm: the linear joint models (2.8) bounded over the '
        'joint box, then per joint the 2DOF controller (3.52)-(3.61) with rho and '
        'sigma, a PD and a PID baseline (the same tuning rule as the design page); '
        'writes one controller file per joint and controller and summary.json into '
        '--out.'),
}


@add_doc
def add(sub, command):
    """Register `design-robot` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_design_robot``, is set as the parsed options' ``func``.

    Parameters
    ----------
    %(add_parameters)s
    """
    dr = command(sub, "design-robot", ABOUT,
                        help="design every joint of an arm (a URDF or a shipped robot): "
                             "2DOF, PD and PID controller files and a summary",
                        legend="It prints one row per joint:\n\n" + DESIGN_ROBOT_LEGEND)
    dr.add_argument("robot", help="a URDF file, a robot file (.toml, e.g. from twodof "
                                  "identify), or a shipped robot (planar2, scara4, ur5, "
                                  "panda, ...)")
    dr.add_argument("--rho", required=True, help='output-error weight, one or one per joint, '
                                                 'e.g. "1e11" (3.44)')
    dr.add_argument("--sigma", required=True, help="observer weight, one or one per joint "
                                                   "(3.51)")
    dr.add_argument("--reference", default="step", choices=["step", "ramp", "sine"],
                    help="references tracked with zero error")
    dr.add_argument("--w0", help="sine frequencies (rad/s), one or one per joint")
    dr.add_argument("--lock", help='URDF joints held fixed, e.g. "finger_1 finger_2"')
    dr.add_argument("--out", required=True, help="folder for the controller files (new, empty, "
                                                 "or an earlier design of this robot)")
    dr.add_argument("--json", action="store_true", help="print the summary as JSON")
    dr.set_defaults(func=cmd_design_robot)


def design_dir(out, robot_name: str):
    """The --out folder of design-robot, claimed by this robot: a folder holding anything
    but an earlier design of the same robot is refused, not written into.

    Nothing is created here: the caller writes the mark file once every file's text is
    made.

    Parameters
    ----------
    out : str or Path
        The folder: new, empty, or holding an earlier design of `robot_name`.
    robot_name : str
        The robot's name, as the mark file ``.twodof-design`` records it.

    Returns
    -------
    folder, mark : Path
        The folder and its mark file.

    Raises
    ------
    CLIError
        `out` is not a directory, holds another robot's design, or is not empty and
        holds no twodof design.
    """
    from pathlib import Path
    d = Path(out)
    mark = d / ".twodof-design"
    if d.exists() and not d.is_dir():
        raise CLIError(f"--out {d}: not a directory")
    if os.path.lexists(mark):
        from .._io import read_limited
        owner = read_limited(mark, 4096, CLIError).strip()
        if owner != robot_name:
            raise CLIError(f"{d} holds the design of {owner}, not {robot_name}: give another "
                           "--out")
    elif d.exists() and any(d.iterdir()):
        raise CLIError(f"--out {d} is not empty and holds no twodof design: give a new or "
                       "empty folder")
    return d, mark


def cmd_design_robot(args):
    """Run `twodof design-robot`: every free joint of an arm designed, written as files.

    Per joint (:func:`twodof.robot_design.design_robot`): the 2DOF controller, a PD and a
    PID baseline, written as ``<joint>.toml``, ``<joint>-pd.toml``, ``<joint>-pid.toml``
    into ``--out`` with ``summary.json``, every text made before the first file is
    written. Prints the table of :func:`design_robot_table` and its legend, or the
    summary as JSON (``--json``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: ``robot`` (a URDF, a robot file or a shipped robot),
        ``rho``, ``sigma`` (text: one value or one per joint), ``reference``, ``w0``
        (rad/s, one or one per joint), ``lock`` (URDF joints held fixed), ``out``,
        ``json``.

    Returns
    -------
    int
        The exit status: 0; with ``--json``, 2 when a nominal loop is unstable (the
        files are written either way).

    Raises
    ------
    CLIError
        A malformed option, an unknown robot, ``--reference sine`` without ``--w0``, too
        many joints, an ``--out`` folder refused by :func:`design_dir`, two joints giving
        one file name, or (without ``--json``, after the files are written) an unstable
        nominal loop.
    RobotError, LinearizeError, DesignError
        The robot cannot be loaded, its joint models made, or a joint designed.
    OutputError
        A file cannot be written.

    References
    ----------
    Bisso (1999), sec. 2.2, (2.8), (3.52)–(3.61).
    """
    from .._io import atomic_write_text
    from ..robot_design import design_robot
    lock = [t for t in re.split(r"[\s,]+", args.lock or "") if t]
    robot = _robot_arg(args.robot, lock)
    n = robot.n
    rho = _per_joint_arg(args.rho, "--rho", n)
    sigma = _per_joint_arg(args.sigma, "--sigma", n)
    w0 = _per_joint_arg(args.w0, "--w0", n) if args.w0 else None
    if args.reference == "sine" and w0 is None:
        raise CLIError("--reference sine needs --w0 (rad/s), one or one per joint")
    from ..ctrlfile import dumps
    from ..linearize import MAX_JOINTS
    if n > MAX_JOINTS:
        raise CLIError(f"{args.robot}: {n} joints; design-robot bounds the joint models of at "
                       f"most {MAX_JOINTS} (the search grows as n^3, ~30 s at 50 joints): "
                       "--lock joints to hold them fixed")
    design = design_robot(robot, rho, sigma, reference=args.reference, w0=w0,
                          progress=Progress("joint models"))
    d, mark = design_dir(args.out, robot.name)
    # every file's text is made before the first is written
    texts = {}
    for j in design.joints:
        stem = safe_name(j.name, f"joint{j.joint + 1}")
        for suffix, ctrl in (("", j.ctrl), ("-pd", j.pd), ("-pid", j.pid)):
            texts[d / f"{stem}{suffix}.toml"] = dumps(ctrl)
    if len(texts) != 3 * len(design.joints):
        raise CLIError("two joints' names give the same file name; rename one in the URDF")
    summary = _finite(design.as_dict())
    summary["g"] = float(robot.params["g"])
    summary["files"] = [str(f) for f in texts]
    summary_text = json.dumps(summary, indent=2, allow_nan=False) + "\n"
    d.mkdir(parents=True, exist_ok=True)
    atomic_write_text(mark, robot.name + "\n")
    for path, text in texts.items():
        atomic_write_text(path, text)
    atomic_write_text(d / "summary.json", summary_text)
    files = list(texts)
    if args.json:
        print(summary_text, end="")
        return 0 if design.all_stable else EXIT_USAGE
    print(f"robot      {robot.name}: {n} joints, {len(design.joints)} designed"
          f"{' (' + str(len(design.locked)) + ' locked)' if design.locked else ''}")
    print(f"gravity    g = {robot.params['g']:g} m/s^2 along -z of the base "
          f"({_gravity_source(robot)})")
    print(design_robot_table(design))
    print(DESIGN_ROBOT_LEGEND)
    print(f"files      {len(files)} controller files and summary.json in {d}")
    if not design.all_stable:
        bad = [f"{j.name} {c}" for j in design.joints for c in j.loops
               if not j.loops[c]["stable"]]
        raise CLIError(f"unstable nominal loops: {', '.join(bad)}")
    return 0


#: what design-robot's table shows, printed under it and in its --help
DESIGN_ROBOT_LEGEND = """\
model      joint i alone: (H_bar s^2 + G_bar) q_i = u_i - Td_i (2.8), H_bar = max H_ii(q),
           G_bar = max |G_i(q)| over the joint limits (2.3) (kg m^2 and N m; kg and N for
           a prismatic joint); G_bar below 1e-12 of the arm's largest is shown as 0
w_c        rad/s: the magnitude of the slowest closed-loop pole of the joint's 2DOF design;
           the baselines aim at it: the PD puts both roots of H_bar s^2 + Kd s + Kp + G_bar
           at -w_c, Kd = 2 H_bar w_c, Kp = H_bar w_c^2 - G_bar (at least 0.1 H_bar w_c^2);
           the PID adds Ki = Kp w_c / 10 (its integral zero a decade below w_c)
loops      ||S||inf, gain margin GM and phase margin PM (deg) of the nominal 2DOF loop, and
           ||S||inf of the PID's; Kp N m/rad, Kd N m s/rad, Ki N m/(rad s) (N/m ... for a
           prismatic joint)"""


def design_robot_table(design) -> str:
    """design-robot's table: one row per designed joint, every column as wide as its
    widest entry (joint names of any length).

    Parameters
    ----------
    design : RobotDesign
        The arm's design.

    Returns
    -------
    str
        A header and one line per joint: H̄ (kg m²), Ḡ (N m; shown as 0 below 1e-12 of
        the arm's largest), ω_c (rad/s), the 2DOF loop's ‖S‖∞, GM and PM (deg), the
        PID's Kp, Kd, Ki and ‖S‖∞ (DESIGN_ROBOT_LEGEND says the rest).
    """
    gmax = max([j.model.G_bar for j in design.joints] + [0.0])
    rows = []
    for j in design.joints:
        t = j.loops["2dof"]
        gb = j.model.G_bar if abs(j.model.G_bar) > 1e-12 * gmax else 0.0
        rows.append([j.name, f"{j.model.H_bar:.4g}", f"{gb:.4g}", f"{j.omega_c:.3g}",
                     f"{t['S_inf']:.4f}", "inf" if t["gm"] == float("inf") else f"{t['gm']:.3g}",
                     f"{t['pm']:.1f}", f"{j.pid.Kp:.4g}", f"{j.pid.Kd:.4g}", f"{j.pid.Ki:.4g}",
                     f"{j.loops['pid']['S_inf']:.4f}"])
    head = ["joint", "H_bar", "G_bar", "w_c", "||S||inf", "GM", "PM", "Kp", "Kd", "Ki (PID)",
            "PID ||S||inf"]
    widths = [max(len(r[c]) for r in rows + [head]) for c in range(len(head))]
    fmt = lambda r: "  ".join(v.ljust(widths[0]) if c == 0 else v.rjust(widths[c])  # noqa
                              for c, v in enumerate(r)).rstrip()
    return "\n".join(fmt(r) for r in [head] + rows)


def _gravity_source(robot) -> str:
    """Why a robot has its g: the dissertation's robots the 9.8 its printed models imply,
    an arm from a URDF the 9.81 of Pinocchio and ROS."""
    from ..robots import ChainRobot
    g = robot.params["g"]
    if isinstance(robot, ChainRobot):
        return ("an arm from a URDF: 9.81, the standard gravity Pinocchio and ROS use"
                if g == 9.81 else "an arm from a URDF, its g set")
    return ("the dissertation's: its printed models imply 9.8, e.g. d3's 3.5 s^2 + 34.3 in "
            "Table 4.4" if g == 9.8 else "set for this robot")
