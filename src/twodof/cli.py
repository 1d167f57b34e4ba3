"""Command line: ``twodof design | analyze | design-robot | excite | identify | scenarios |
simulate | discretize | export | accept | run | log convert | reproduce``.

Thin by design: parse, call the public API, print. The error contract, one
for every command:

- bad input of any kind (a library error, an unreadable or malformed file,
  a number out of range, a failed numerical step on the user's data, memory
  exhausted by the request) is one line on stderr, ``twodof: error: ...``
  naming the field or argument, and exit status 2; warnings raised on the
  way are folded into that line, or printed one line each on success;
- Ctrl-C is one line and status 130, SIGTERM one line and 143: both are held
  from the program's first line (twodof._start, twodof._signals) until the
  imports are done;
- a bug (an exception no input should cause) is one line and status 1
  (``TWODOF_DEBUG=1`` shows its traceback).

Only the standard library is imported at module level.
"""

from __future__ import annotations

from . import _signals

if __name__ == "__main__":      # `python -m twodof.cli`: hold signals before the imports
    _signals.hold()

import argparse
import json
import math
import os
import re
import signal
import sys
import textwrap
import time
import warnings

from . import _text

EXIT_USAGE, EXIT_BUG, EXIT_INT, EXIT_TERM, EXIT_PIPE = 2, 1, 130, 143, 141
PLOT_FORMATS = ("png", "pdf", "svg")
METHODS = ("impulse", "zoh", "forward", "backward", "tustin", "matched")
#: the longest polynomial accepted on the command line (degree 20)
MAX_COEFFICIENTS = _text.MAX_COEFFICIENTS


class CLIError(ValueError):
    """A command-line argument is malformed."""


class Terminated(BaseException):
    """SIGTERM arrived."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (its default prints the usage too), and an unknown
    option named even when required ones are missing (argparse reports those first)."""

    def error(self, message):
        raise CLIError(message)

    def parse_known_args(self, args=None, namespace=None):
        try:
            return super().parse_known_args(args, namespace)
        except CLIError as e:
            if "required" not in str(e):
                raise
            extras = self._unknown(args)
            if extras:
                raise CLIError(f"unrecognized arguments: {' '.join(extras)}") from None
            raise

    def _unknown(self, args):
        """The arguments that look like options this parser does not have (by name or as
        the unique abbreviation argparse accepts)."""
        opts = self._option_string_actions
        out = []
        for a in args or ():
            name = str(a).split("=", 1)[0]
            if re.match(r"--?[A-Za-z]", name) and name not in opts and not (
                    name.startswith("--") and any(o.startswith(name) for o in opts)):
                out.append(a)
        return out


class _Help(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Defaults shown where there is one to show: not for required options, options
    without a default, flags, or help that states its default itself."""

    def _get_help_string(self, action):
        h = action.help or ""
        if action.required or action.default in (None, False, argparse.SUPPRESS) or \
                "default" in h:
            return h
        return super()._get_help_string(action)


# ------------------------------------------------------------------ argument parsing

def parse_coefficients(text: str, name: str) -> list[float]:
    """Coefficients from "4.2359 0 0", "4.2359,0,0" or "[4.2359, 0, 0]" (twodof._text)."""
    return _text.parse_coefficients(text, name, CLIError)


def _positive(name, lo=0.0, hi=math.inf, unit=""):
    def conv(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(v) or v <= lo or v > hi:
            rng = f"> {lo:g}" if hi == math.inf else f"in ({lo:g}, {hi:g}]"
            raise argparse.ArgumentTypeError(f"{name} must be finite and {rng}{unit}, got "
                                             f"{text!r}")
        return v
    return conv


def _floats(name, count):
    def conv(text):
        try:
            vals = parse_coefficients(text, name)
        except CLIError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
        if len(vals) != count:
            raise argparse.ArgumentTypeError(f"{name} needs {count} numbers, got {len(vals)}")
        return vals
    return conv


def _plot_path(name):
    def conv(text):
        suffix = text.rsplit(".", 1)[-1].lower() if "." in text else ""
        if suffix not in PLOT_FORMATS:
            raise argparse.ArgumentTypeError(f"{name} must end in .{', .'.join(PLOT_FORMATS)}, "
                                             f"got {text!r}")
        return text
    return conv


def safe_name(text: str, default: str = "scenario") -> str:
    """A name from a file made safe as one path component: letters, digits, '.', '_',
    '-' (others become '_'), no leading dot, at most 64 characters."""
    s = re.sub(r"[^A-Za-z0-9._-]", "_", str(text)).lstrip(".")[:64]
    return s or default


def _add_design_args(p):
    p.add_argument("--num", required=True, help='plant numerator c(s), highest power first, '
                                                'e.g. "1"')
    p.add_argument("--den", required=True, help='plant denominator a(s), e.g. "4.2359 0 0" '
                                                'for 4.2359 s^2')
    p.add_argument("--rho", required=True, type=_positive("--rho", hi=1e15),
                   help="output-error weight: larger is a faster closed loop (3.44)")
    p.add_argument("--sigma", required=True, type=_positive("--sigma", hi=1e15),
                   help="observer weight: sets the loop shape and robustness (3.51)")
    p.add_argument("--reference", default="step", choices=["step", "ramp", "sine"],
                   help="references tracked with zero error (modes s, s^2, s^2 + w0^2)")
    p.add_argument("--w0", type=_positive("--w0", hi=1e6, unit=" rad/s"),
                   help="sine reference frequency, rad/s")
    p.add_argument("--poles", default="extended", choices=["extended", "separate"],
                   help="closed-loop poles from the extended factorization (3.55) or as the LQR "
                        "poles times delta_r (3.56)")
    p.add_argument("--delta-r", help='delta_r(s) for --poles separate, e.g. "1 10" for s + 10')
    p.add_argument("--a-bar", default="product", choices=["product", "lcm"],
                   help="a_bar = a p_r, or the least common multiple of a and p_r (3.53)")
    p.add_argument("--observer-roots", help='the n-1 observer roots instead of sigma\'s, '
                                            'e.g. "-20"')


def _design_from_args(args):
    from . import designer
    num = parse_coefficients(args.num, "--num")
    den = parse_coefficients(args.den, "--den")
    if args.reference == "sine" and args.w0 is None:
        raise CLIError("--reference sine needs --w0 (rad/s)")
    delta_r = parse_coefficients(args.delta_r, "--delta-r") if args.delta_r else None
    obs = None
    if args.observer_roots:
        obs = []
        for t in re.split(r"[\s,;]+", args.observer_roots.strip()):
            if t:
                try:
                    obs.append(complex(t.replace("i", "j")))
                except ValueError:
                    raise CLIError(f"--observer-roots: cannot parse {t[:20]!r} as a number") \
                        from None
        if not obs:
            raise CLIError("--observer-roots: no roots given")
    return designer.plant(num, den, args.rho, args.sigma, reference=args.reference,
                          w0=args.w0, poles=args.poles, delta_r=delta_r, a_bar=args.a_bar,
                          observer_roots=obs)


def _complex_list(z):
    import numpy as np
    return [[float(np.real(v)), float(np.imag(v))] for v in np.asarray(z)]


def design_summary(ctrl, m=None) -> dict:
    """The design as a JSON-ready dict (keys used by scripts: h, q, k, closed_loop_poles,
    observer_poles, S_inf); `m`: its margins, if already computed."""
    if m is None:
        m = design_margins(ctrl)
    d = ctrl.data
    return {
        "h": ctrl.h.tolist(), "q": ctrl.q.tolist(), "k": ctrl.k.tolist(),
        "closed_loop_poles": _complex_list(ctrl.closed_loop_poles),
        "observer_poles": _complex_list(ctrl.observer_poles),
        "S_inf": m.S_inf, "w_S_inf": m.w_S,
        "margins": m.as_dict(),
        "plant": {"num": ctrl.num.tolist(), "den": ctrl.den.tolist()},
        "rho": d.rho, "sigma": d.sigma, "reference": d.reference, "p_r": d.p_r.tolist(),
        "poles_method": d.poles, "a_bar": d.a_bar_method,
        "residuals": d.residuals,
    }


def design_margins(ctrl):
    from .analysis import loop, margins
    return margins(loop(ctrl))


def _poly_text(p, var="s") -> str:
    from . import poly
    return poly.to_text(p, var)


def _roots_text(z) -> str:
    import numpy as np
    return ", ".join(f"{v.real:.6g}" if abs(v.imag) < 1e-12 else f"{v.real:.6g}{v.imag:+.6g}j"
                     for v in np.asarray(z))


def _design_text(ctrl, s, m) -> str:
    """The design as printed: made whole before anything is written, so that no half
    of it reaches stdout before an error. An unbounded margin or bound prints as inf."""
    sigma = "(observer roots given)" if s["sigma"] is None else f"{s['sigma']:g}"
    return "\n".join([
        f"plant      c(s) = {_poly_text(ctrl.num)}",
        f"           a(s) = {_poly_text(ctrl.den)}",
        f"design     rho = {s['rho']:g}, sigma = {sigma}, reference {s['reference']} "
        f"(p_r = {_poly_text(s['p_r'])}), poles {s['poles_method']}",
        f"h(s) = {_poly_text(ctrl.h)}",
        f"q(s) = {_poly_text(ctrl.q)}",
        f"k(s) = {_poly_text(ctrl.k)}",
        f"closed-loop poles (delta_F_bar): {_roots_text(ctrl.closed_loop_poles)}",
        f"observer poles (q_hat):          {_roots_text(ctrl.observer_poles)}",
        f"||S||inf = {m.S_inf:.6f} at w = {m.w_S:.6g} rad/s",
        f"margins    GM = {m.gm:.4g} (bound >= {m.gm_bound:.4g}), "
        f"GM_lower = {m.gm_lower:.4g} (bound <= {m.gm_lower_bound:.4g}), "
        f"PM = {m.pm:.2f} deg (bound >= {m.pm_bound:.2f} deg)"])


# ------------------------------------------------------------------ commands

def cmd_design(args):
    ctrl = _design_from_args(args)
    m = design_margins(ctrl)
    s = design_summary(ctrl, m)
    print(json.dumps(s, indent=2) if args.json else _design_text(ctrl, s, m))
    if args.save:
        from .ctrlfile import save_controller
        path = save_controller(ctrl, args.save, user_path=True)
        print(f"saved      {path}", file=sys.stderr if args.json else sys.stdout)
    return 0


def cmd_analyze(args):
    from . import analysis as A
    from . import plots
    from .pid import PD, PID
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


def _robot_arg(text: str, lock):
    """A shipped robot name, a robot file (.toml: the nominal set) or a URDF file."""
    from . import robots
    if text.lower().endswith(".toml"):
        if lock:
            raise CLIError("--lock applies to a URDF file; a robot file names its own")
        return robots.load(text, "nominal")
    if text.endswith(".urdf") or "/" in text or os.sep in text:
        return robots.from_urdf(text, lock=lock)
    if lock:
        raise CLIError("--lock applies to a URDF file; a shipped arm has its own")
    if text not in robots.available():
        raise CLIError(f"no robot {text!r}: a URDF file (.urdf) or one of "
                       f"{', '.join(robots.available())}")
    return robots.load(text, "nominal")


def _per_joint_arg(text, name, n):
    from ._tables import per_joint
    vals = per_joint(parse_coefficients(text, name), n, name,
                     lambda msg: CLIError(f"{name}: one value or {n} (one per joint)"))
    if any(not (0 < v <= 1e15) for v in vals):
        raise CLIError(f"{name}: values must be in (0, 1e15]")
    return vals.tolist()


def design_dir(out, robot_name: str):
    """The --out folder of design-robot, claimed by this robot: a folder holding anything
    but an earlier design of the same robot is refused, not written into."""
    from pathlib import Path
    d = Path(out)
    mark = d / ".twodof-design"
    if d.exists() and not d.is_dir():
        raise CLIError(f"--out {d}: not a directory")
    if os.path.lexists(mark):
        from ._io import read_limited
        owner = read_limited(mark, 4096, CLIError).strip()
        if owner != robot_name:
            raise CLIError(f"{d} holds the design of {owner}, not {robot_name}: give another "
                           "--out")
    elif d.exists() and any(d.iterdir()):
        raise CLIError(f"--out {d} is not empty and holds no twodof design: give a new or "
                       "empty folder")
    return d, mark


def cmd_design_robot(args):
    from ._io import atomic_write_text
    from .robot_design import design_robot
    lock = [t for t in re.split(r"[\s,]+", args.lock or "") if t]
    robot = _robot_arg(args.robot, lock)
    n = robot.n
    rho = _per_joint_arg(args.rho, "--rho", n)
    sigma = _per_joint_arg(args.sigma, "--sigma", n)
    w0 = _per_joint_arg(args.w0, "--w0", n) if args.w0 else None
    if args.reference == "sine" and w0 is None:
        raise CLIError("--reference sine needs --w0 (rad/s), one or one per joint")
    from .ctrlfile import dumps
    from .linearize import MAX_JOINTS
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
    widest entry (joint names of any length)."""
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
    from .robots import ChainRobot
    g = robot.params["g"]
    if isinstance(robot, ChainRobot):
        return ("an arm from a URDF: 9.81, the standard gravity Pinocchio and ROS use"
                if g == 9.81 else "an arm from a URDF, its g set")
    return ("the dissertation's: its printed models imply 9.8, e.g. d3's 3.5 s^2 + 34.3 in "
            "Table 4.4" if g == 9.8 else "set for this robot")


def _finite(o):
    """JSON-ready: numpy scalars as Python numbers, infinities (an unlimited margin) as
    null."""
    if isinstance(o, dict):
        return {k: _finite(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [_finite(v) for v in o]
    if hasattr(o, "item") and not isinstance(o, (str, bytes)):
        o = o.item()
    if isinstance(o, float) and not math.isfinite(o):
        return None
    return o


class Progress:
    """Progress on stderr: a redrawn bar on a terminal, a few plain lines in a log."""

    def __init__(self, label: str, stream=None):
        self.label, self.stream = label, stream or sys.stderr
        self.tty = hasattr(self.stream, "isatty") and self.stream.isatty()
        self.t0 = time.monotonic()
        self.shown = False
        self.last = -math.inf

    #: a log (not a terminal) gets a line at most this often (s), and the last one
    LOG_EVERY = 2.0

    def __call__(self, frac: float):
        el = time.monotonic() - self.t0
        if el < 0.5 and not self.shown and frac < 1:
            return
        if self.tty:
            filled = int(30 * frac)
            self.stream.write(f"\r{self.label:<24} [{'#' * filled}{'.' * (30 - filled)}] "
                              f"{100 * frac:5.1f}% {el:6.1f} s")
            if frac >= 1:
                self.stream.write("\n")
        elif frac >= 1 or el - self.last >= self.LOG_EVERY:
            # by time, not by fraction: lines of one instant say nothing a log reader wants
            self.stream.write(f"{self.label}: {100 * frac:.0f}% ({el:.1f} s)\n")
            self.last = el
        else:
            return
        self.shown = True
        self.stream.flush()


def cmd_robots(args):
    from . import robots
    if args.path:
        from .robots.urdf import shipped_path
        print(shipped_path(args.path))
        return 0
    for name in robots.available():
        if name in robots.ARMS:
            print(f"{name:<18} arm from example-robot-data's URDF ({robots.ARMS[name][0]})")
        else:
            r = robots.load(name, "nominal")
            print(f"{name:<18} {r.n} joints ({', '.join(r.joint_names)}), "
                  f"{getattr(r, 'rigid', r).source or 'twodof'}")
    return 0


def cmd_scenarios(args):
    from .sim.scenario import ScenarioError, available, load_scenario, shipped_text
    if args.show:
        if args.show not in available():
            raise ScenarioError(f"no shipped scenario {args.show!r} (has: "
                                f"{', '.join(available())})")
        sys.stdout.write(shipped_text(args.show))
        return 0
    for name in available():
        try:
            scn = load_scenario(name)
        except ScenarioError as e:            # e.g. an arm without the urdf extra
            print(f"{name:<18} (cannot load here: {e})")
            continue
        ctrls = ", ".join(scn.controllers)
        figs = f" (figs. {scn.figures})" if scn.figures else ""
        print(f"{name:<18} {scn.title}{figs} [{ctrls}]")
    return 0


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


def results_dir(out, scn):
    """out/<scenario file's stem>, claimed by this scenario: a folder another scenario's
    results are in is refused, not overwritten."""
    from pathlib import Path
    d = Path(out) / safe_name(scn.stem)
    mark = d / ".twodof-scenario"
    if mark.exists():
        owner = mark.read_text(encoding="utf-8", errors="replace").strip()
        if owner != scn.origin:
            raise CLIError(f"{d} holds the results of {owner}, not {scn.origin}: give "
                           "another --out")
    else:
        from ._io import atomic_write_text
        atomic_write_text(mark, scn.origin + "\n")
    return d


def cmd_simulate(args):
    from . import plots
    from .sim.scenario import load_scenario, simulate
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
        from .sim.scenario import build_plant
        from .viz import arm_of
        from .viz.html import viewer_js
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
        fig = plots.time_response_figure(results, scn.title + (f" (figs. {scn.figures})"
                                                               if scn.figures else ""))
        path = plots.save(fig, out / f"{safe_name(scn.stem)}.png")
        print(f"figure     {path}")
    if arm is not None:
        from .viz import write_animation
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
    import hashlib

    from .errors import TwoDOFError
    from .sim.scenario import build_plant
    from .sweep.spec import SweepError, _base_value, _check_event_value, variant_scenario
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
        try:
            _base_value(scn, name)
            if name.startswith("event"):
                _check_event_value(scn, name, x, "--params")
        except SweepError as e:
            raise CLIError(f"--params: {str(e).removeprefix('--params: ')}") from None
        values[name] = x
    scn, robot = variant_scenario(scn, values)
    try:                      # checked before any file is written
        build_plant(scn).with_params(**robot)
    except TwoDOFError as e:
        raise CLIError(f"--params: {str(e).splitlines()[0]}") from None
    tag = hashlib.sha256(",".join(f"{k}={v!r}" for k, v in sorted(values.items())).encode()
                         ).hexdigest()[:10]
    return scn, robot, tag


def cmd_tune(args):
    import gc

    from .tune import server
    # stopped, the process ends next: Python's last collection of all the pages' objects
    # took 1-4 s on a loaded machine, 0.1 s with them frozen (the OS takes the memory back)
    try:
        server.serve(port=args.port, host=args.host, open_browser=not args.no_browser,
                     workdir=args.dir, max_sessions=args.max_sessions)
    except KeyboardInterrupt:
        gc.freeze()
        raise
    except server.Terminated:
        gc.freeze()
        raise Terminated() from None
    return 0


def cmd_sweep(args):
    from pathlib import Path

    from .sweep import load_sweep, run_sweep
    from .sweep import summary as S
    spec = load_sweep(args.file)
    if args.workers < 1:
        raise CLIError(f"--workers must be >= 1, got {args.workers}")
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise CLIError("twodof sweep needs pyarrow: pip install 'twodof[sweep]'") from None
    if not args.out.strip():
        raise CLIError("--out: an empty path (it would be the current folder): name the "
                       "sweep's directory")
    out = Path(args.out)
    with run_sweep(spec, out, dask=args.dask, scheduler=args.scheduler,
                   workers=args.workers) as store:        # its lock held to the end
        summ = S.summarize(spec, store.tables())
        print(S.text(summ))
        print(f"page       {S.write_page(summ, out)}")
    print(f"results    {out}/chunks/ ({spec.n_chunks} Parquet files), {out}/manifest.json")
    return 0


def cmd_discretize(args):
    from pathlib import Path

    from .ctrlfile import ControllerFileError, load_controller, save_controller
    from .control.digitize import discretize
    from .control.kinds import DigitalController
    ctrl = load_controller(args.file)
    if isinstance(ctrl, DigitalController):
        raise ControllerFileError(f"{args.file}: already digital (domain z)")
    dc = discretize(ctrl, args.T, args.method, prewarp=args.prewarp)
    out = Path(args.out) if args.out else Path(args.file).with_name(
        Path(args.file).stem + "-digital.toml")
    save_controller(dc, out, user_path=True)
    print(f"h(z) = {_poly_text(dc.h, 'z')}")
    print(f"q(z) = {_poly_text(dc.q, 'z')}")
    print(f"k(z) = {_poly_text(dc.k, 'z')}")
    print(f"T = {dc.T:g} s, method {dc.method}, kind {dc.kind}")
    print(f"saved      {out}")
    return 0


def cmd_export(args):
    from .ctrlfile import load_controller
    from .export import export_c
    dc = load_controller(args.file)
    paths = export_c(dc, args.out, prefix=args.prefix, form=args.form)
    for p in paths:
        print(p)
    return 0


def cmd_accept(args):
    from .ctrlfile import accept_edit
    path = accept_edit(args.file)
    print(f"accepted   {path} (checked, and its [check] written anew)")
    return 0


def cmd_run(args):

    from .runtime.run import prepare_run
    from .sim.scenario import load_scenario
    scn = load_scenario(args.scenario)
    if args.controller not in scn.controllers:
        raise CLIError(f"--controller: {scn.origin} has no controller {args.controller!r} (it "
                       f"has {', '.join(scn.controllers)})")
    duration = args.duration or scn.duration
    cycles = duration * args.rate
    if cycles < 1:
        raise CLIError(f"--duration {duration:g} s at --rate {args.rate:g} Hz is no cycle")
    if cycles > 1e8:
        raise CLIError(f"--duration x --rate = {cycles:.3g} cycles, more than the 1e8 a log "
                       "holds")
    if args.log:
        log = args.log
    else:                          # a new log per run: a run never overwrites an old one
        stamp = time.strftime("%Y%m%d-%H%M%S")
        log = str(results_dir("results", scn) / f"run-{safe_name(args.controller)}-{stamp}")
    from .runtime import realtime
    from .runtime.run import safety_policy
    realtime.validate(args.rt_priority, args.cpu, cli=True)
    if args.max_misses is not None and args.max_misses < 0:
        raise CLIError(f"--max-misses must be >= 0, got {args.max_misses}")
    policy = safety_policy(scn, action=args.safe_action, misses=args.max_misses)
    loop, scn = prepare_run(scn, rate=args.rate, controller=args.controller, log=log)
    loop.keep = False                    # the streamed log is the record

    def started(rt):
        for w in rt.warnings:
            print(f"twodof: warning: {w}", file=sys.stderr, flush=True)
        # the set-up itself is printed once, in the statistics ("real time  ...")
        how = "real time" if not args.no_realtime else "back to back"
        if not args.no_realtime:
            how += (f", a safety fault after {policy.misses} missed deadlines in a row"
                    if policy.misses else ", missed deadlines counted (a fault only with "
                    "--max-misses K: the robot is simulated)")
        print(f"running    {scn.stem}, {args.controller}, {args.rate:g} Hz, {how}, log "
              f"{log}.stream", file=sys.stderr, flush=True)
    from .runtime import loop as loop_mod

    def after_stop(signum, frame):
        # a signal between the loop's exit and the end of this command: part of the
        # request that stopped the loop (a double Ctrl-C), or a new one
        if loop_mod._Signals.stopped_by is None:
            raise KeyboardInterrupt if signum == signal.SIGINT else Terminated()
    if threading_main():
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, after_stop)
    rep = loop.run(duration, realtime=not args.no_realtime, on_start=started, safety=policy,
                   rt_priority=args.rt_priority, cpu=args.cpu, lock_memory=not args.no_mlock)
    if rep.interrupted and threading_main():
        # the user asked to stop and the log is complete: a further signal must not kill
        # the process on its way out
        for s in (signal.SIGINT, signal.SIGTERM):
            signal.signal(s, signal.SIG_IGN)
    ct = rep.cycle_time
    if not args.no_realtime:
        print(f"real time  {rep.extra['realtime'].text()}")
    print("cycle      " + ("compiled loop without the GIL (wait, read, controllers, log row, "
                             "plant)" if rep.extra["compiled_cycle"] else
                             "Python around the compiled controllers"))
    print(f"cycles     {rep.cycles} at T = {rep.period * 1e3:g} ms")
    print(f"missed     {rep.missed} deadlines ({100 * rep.miss_fraction:.3f} %)")
    print("cycle time " + ", ".join(f"{k} {v * 1e6:.1f} us" for k, v in ct.items()))
    if rep.lateness and not args.no_realtime:
        print("wake-up    " + ", ".join(f"{k} {v * 1e6:.1f} us" for k, v in rep.lateness.items()))
    for f in rep.log_files:
        print(f"log        {f}")
    if rep.interrupted:
        during = "" if rep.fault is None else \
            f", during a safety stop: {rep.fault.text(loop.hw.joint_names)}"
        print(f"twodof: stopped by {rep.stop_reason} after {rep.cycles} cycles (all of them in "
              f"the log){during}", file=sys.stderr)
        return EXIT_TERM if rep.stop_reason == "SIGTERM" else EXIT_INT
    if rep.fault is not None:
        print(f"twodof: error: safety stop: {rep.fault.text(loop.hw.joint_names)}",
              file=sys.stderr)
        return EXIT_USAGE
    if not args.no_realtime and rep.miss_fraction > MISS_WARNING:
        # the robot is simulated: a late cycle changes nothing in its run, so this is a
        # statement about the machine, not a failed run (--max-misses makes it one)
        print(f"twodof: warning: {100 * rep.miss_fraction:.1f} % of the deadlines were "
              f"missed: this machine did not hold {args.rate:g} Hz (the simulated robot's "
              "run is the same; --max-misses K makes K in a row a safety fault)",
              file=sys.stderr)
    return 0


def cmd_log(args):
    from .runtime.log import convert
    for p in convert(args.file):
        print(f"written    {p}")
    return 0


#: the fraction of missed deadlines above which `twodof run` warns that the machine did
#: not hold the rate
MISS_WARNING = 0.05


def cmd_reproduce(args):
    from .report import build

    def progress(i, n, title, elapsed):
        print(f"[{i}/{n}] {title} ({elapsed:.1f} s)", file=sys.stderr, flush=True)
    path = build(args.out, progress=progress)
    print(path)
    return 0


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


def _command_text(args, name, positional):
    """The command as given (its non-default options), for the files' first line."""
    import shlex
    parts = ["twodof", name] + [str(getattr(args, p)) for p in positional]
    for k, v in vars(args).items():
        if k in positional or k in ("func", "command", "blas_threads") or v is None or \
                v is False:
            continue
        default = _DEFAULTS.get((name, k))
        if default is not None and v == default:
            continue
        parts += [f"--{k.replace('_', '-')}"] + ([] if v is True else [str(v)])
    return shlex.join(parts)


#: defaults of excite's and identify's options, left out of the command text
_DEFAULTS = {("excite", "harmonics"): 5, ("excite", "period"): 10.0, ("excite", "periods"): 2,
             ("excite", "rate"): 1000.0, ("excite", "range"): 0.5, ("excite", "rho"): "1e11",
             ("excite", "sigma"): "1e4", ("excite", "seed"): 0, ("identify", "torque"): "held",
             ("identify", "min_speed"): 0.05}


def _robot_and_lock(args):
    from . import robots
    lock = [t for t in re.split(r"[\s,]+", getattr(args, "lock", None) or "") if t]
    robot = _robot_arg(args.robot, lock)
    if not lock and robot.name in robots.ARMS and args.robot == robot.name:
        lock = list(robots.ARMS[robot.name][1])
    return robot, lock


def _scenario_robot_line(args, robot, lock):
    """The [robot] lines of a written scenario for the robot as given on the command line."""
    from pathlib import Path
    text = args.robot
    if text.lower().endswith(".toml"):
        return f'model = {json.dumps(str(Path(text).resolve()))}\nparams = "nominal"'
    if text.endswith(".urdf") or "/" in text or os.sep in text:
        line = f"urdf = {json.dumps(str(Path(text).resolve()))}"
        return line + (f"\nlock = {json.dumps(lock)}" if lock else "")
    return f'model = {json.dumps(robot.name)}\nparams = "nominal"'


def _excite_torque_check(robot, exc, limit):
    """The description's inverse dynamics along the excitation within the torque limits."""
    import numpy as np
    t = np.linspace(0.0, exc.reference.period, 2001)
    tau = np.abs(robot.inverse_dynamics(*exc.reference.evaluate(t)))
    peak = tau.max(axis=0)
    for j, (p, lim) in enumerate(zip(peak, limit)):
        if p > lim:
            raise CLIError(f"the excitation needs {p:.4g} N m on joint "
                           f"{robot.joint_names[j]}, above its limit {lim:.4g}: lower "
                           "--qdd-max (or --qd-max, --range)")
    return peak


def cmd_excite(args):
    from pathlib import Path

    from ._io import atomic_write_text
    from .identify.excitation import design_excitation, limits_for, scenario_text
    from .robot_design import design_robot
    from .sim.scenario import load_scenario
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
    from ._io import check_user_target
    check_user_target(out)                   # refused before the minutes of optimizing
    exc = design_excitation(robot, harmonics=args.harmonics, period=args.period, limits=lim,
                            seed=args.seed, progress=Progress("excite"))
    peak = _excite_torque_check(robot, exc, limit) if limit is not None else None
    rho = _per_joint_arg(args.rho, "--rho", robot.n)
    sigma = _per_joint_arg(args.sigma, "--sigma", robot.n)
    design = design_robot(robot, rho, sigma)
    command = _command_text(args, "excite", ("robot",))
    text = scenario_text(_scenario_robot_line(args, robot, lock), robot, exc, args.periods,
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


def _identify_options(args):
    from .identify.estimate import Options
    from .identify.logs import parse_columns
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


def _identify_texts(args, ident, lock, motion_dir):
    """Every file's text (name -> str), made before any is written; and the validation
    motion (the identified robot simulated beside --validate's log), run in motion_dir."""
    from pathlib import Path

    from ._io import atomic_write_text
    from .identify import output
    from .identify.validate import simulated_beside
    robot = ident.robot
    stem = safe_name(f"{robot.name}-identified", "robot-identified")
    command = _command_text(args, "identify", ("log",))
    files, notes = {}, []
    urdf = None
    if ident.identified.kind.name == "chain":
        urdf = f"{stem}.urdf"
        files[urdf] = output.urdf_copy_text(ident, command, lock)
    files[f"{stem}.toml"] = output.robot_file_text(ident, stem, command, urdf, lock)
    base = args.scenario or output.default_scenario(robot)
    motion = None
    if base is None:
        notes.append("no scenario of this robot is known: give --scenario (the scenario the "
                     "log was run from) for the identified scenario, the sweep file and the "
                     "simulated comparison")
    else:
        scen = f"{stem}-scenario.toml"
        files[scen] = output.scenario_text(ident, base, f"{stem}.toml", f"{stem}-scenario",
                                           command)
        from .sim.scenario import load_scenario
        for name, text in files.items():
            atomic_write_text(Path(motion_dir) / name, text)
        scn = load_scenario(Path(motion_dir) / scen)
        ctrls = list(scn.controllers)
        files[f"{stem}-sweep.toml"] = output.sweep_text(ident, scen, ctrls, command)
        if ident.validation_log is not None:
            which = args.controller if args.controller else ("2dof" if "2dof" in ctrls
                                                              else ctrls[0])
            if which not in ctrls:
                raise CLIError(f"--controller: {base} has no controller {which!r} (it has "
                               f"{', '.join(ctrls)})")
            motion = simulated_beside(Path(motion_dir) / scen, which, ident.validation_log)
    return stem, files, motion, notes


def _identify_write(out, files: dict, figures: dict) -> list:
    """Write every file into `out` (created; its parent must exist), each replacing only
    a file twodof wrote; all targets are checked before the first is written."""
    from pathlib import Path

    from . import plots
    from ._io import atomic_write_text, check_user_target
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
    import tempfile

    from .identify.page import figures, page
    from .identify.pipeline import identify
    robot, lock = _robot_and_lock(args)
    columns, options = _identify_options(args)
    period = None
    if args.scenario:
        from .sim.scenario import load_scenario
        ref = load_scenario(args.scenario).reference
        period = getattr(ref, "period", None)
    ident = identify(args.log, robot, columns=columns, options=options,
                     validate=args.validate, progress=_identify_progress(), period=period)
    with tempfile.TemporaryDirectory(prefix="twodof-identify-") as tmp:
        stem, files, motion, notes = _identify_texts(args, ident, lock, tmp)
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


def _add_identify_commands(sub):
    ex = _command(sub, "excite", legend=IDENTIFY_HELP[IDENTIFY_HELP.index(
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

    idp = _command(sub, "identify", legend=IDENTIFY_HELP,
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


# ------------------------------------------------------------------ parser

#: what each command does: its --help's description
_ABOUT = {
    "design": (
        'Design the robust LQR 2DOF controller of sec. 3.6.3 for a plant c(s)/a(s): the '
        'LQR closed-loop poles of the spectral factorization (3.50)/(3.55), the '
        'observer poles (3.51), the internal model of the reference (p_r) and the '
        'Diophantine equations (3.57)-(3.59). Prints h, q, k, the poles, ||S||inf and '
        'the margins with their bounds (3.18); --save writes a controller file (hash-'
        'checked) for discretize, export and run.'),
    "analyze": (
        'Design as `twodof design` does, then analyse the loop: ||S||inf, gain and '
        'phase margins with their bounds (3.18), the input-disturbance condition '
        '(3.28)/(3.30) for a step of --disturbance, optionally against a PD or PID on '
        'the same plant, and a figure of |L|, |S|, |C| and |W_s|.'),
    "design-robot": (
        'Design every joint of an arm: the linear joint models (2.8) bounded over the '
        'joint box, then per joint the 2DOF controller (3.52)-(3.61) with rho and sigma, '
        'a PD and a PID baseline (the same tuning rule as the design page); writes one '
        'controller file per joint and controller and summary.json into --out.'),
    "excite": (
        "Optimize a Fourier-series excitation (Swevers et al. 1997) for the robot's "
        "base-parameter regressor (its condition number and smallest singular value, "
        "within the joints' position, speed and acceleration bounds) and write the "
        "scenario that runs it under a baseline controller."),
    "identify": (
        "Identify a robot from a logged run: its base parameters with their standard "
        "deviations, friction, and a physically consistent robot nearest to them; writes "
        "an identified robot file, a scenario on it, a sweep over the 3-sigma box and a "
        "page (index.html) into --out."),
    "robots": (
        "List the robots twodof ships (the dissertation's planar and SCARA arms, and "
        "arms from example-robot-data's URDFs), or print a shipped arm's URDF path to "
        'copy and edit.'),
    "scenarios": (
        'List the shipped experiments (the simulations of chapters 3, 4 and 5), or '
        'print one as TOML to start your own.'),
    "simulate": (
        'Run an experiment: the nonlinear robot with its real parameters in closed loop '
        "with controllers designed on its nominal model, with the scenario's loads, "
        'disturbances, limits and sensors. Writes OUT/<scenario>/<controller>.csv, .mat '
        'and _metrics.json, and prints the metrics (settling band 1e-4 rad).'),
    "sweep": (
        'Run a scenario over an uncertainty set (a box of plant parameters and event '
        'values, its corners and random samples) in batches, metrics only; resumable '
        'after a kill, locally or on Dask. Writes Parquet chunks, a manifest and '
        'summary.html into --out.'),
    "tune": (
        'Serve the interactive design page on this machine and open it in the browser: '
        'plant or robot joint, rho and sigma, poles, |S| |T| |u/r| |L|, margins, '
        'responses, a baseline, simulate, save and load. Ctrl-C stops it.'),
    "discretize": (
        'Make the digital equivalent of an analog controller file by a method of Table '
        'B.1 at sampling period T, and write it as a digital controller file (for '
        'export and run).'),
    "export": (
        'Generate C code (a .h and a .c) of a digital controller file: its difference '
        'equations in the form (B.3) or direct, with the coefficients as saved.'),
    "accept": (
        'Check a hand-edited controller file with every check a load runs (schema, the '
        "design identity, the kind's layout) and write its [check] hash anew."),
    "run": (
        "Run a scenario's digital controllers in the fixed-rate loop of appendix C "
        'against the simulated robot: absolute deadlines, optional SCHED_FIFO, CPU '
        'pinning and locked memory, a safety policy, and a log streamed to disk '
        '(.stream, then .csv and .mat). Missed deadlines are counted (a warning past 5 '
        'percent); --max-misses K makes K in a row a safety fault.'),
    "log": (
        'Run logs: make the .csv and .mat of a streamed log (for example of a killed '
        'run).'),
    "reproduce": (
        "Recompute the dissertation's tables and figures and write the report "
        '(index.html): every printed value beside ours with the digit comparison, every '
        'claim of the text with its evidence class and numbers.'),
}


def _command(sub, name, legend: str = "", **kw):
    """A command's parser: its help line, its description (_ABOUT, then `legend` as it is
    laid out), the help format."""
    text = textwrap.fill(_ABOUT[name], 79) + (f"\n\n{legend}" if legend else "")
    return sub.add_parser(name, formatter_class=_Help, description=text, **kw)


def build_parser() -> argparse.ArgumentParser:
    from . import __version__
    p = _Parser(prog="twodof", formatter_class=_Help,
                description="LQR-optimal Two-Degree-of-Freedom position control of robot "
                            "manipulators: design, analyze, simulate, digitize, run.",
                epilog="Run `twodof COMMAND --help` for a command's options. Bad input is one "
                       "line on stderr and exit status 2.")
    p.add_argument("--version", action="version", version=f"twodof {__version__}")
    sub = p.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")

    d = _command(sub, "design",
                       help="design a robust LQR 2DOF controller for a plant c(s)/a(s)")
    _add_design_args(d)
    d.add_argument("--json", action="store_true", help="print a JSON object")
    d.add_argument("--save", metavar="FILE.toml", help="write the controller file")
    d.set_defaults(func=cmd_design)

    a = _command(sub, "analyze",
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

    dr = _command(sub, "design-robot",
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
    _add_identify_commands(sub)

    rb = _command(sub, "robots",
                        help="list the robots twodof ships, or print a shipped arm's URDF path")
    rb.add_argument("--path", metavar="ARM", default=None,
                    help="print the URDF file of a shipped arm (e.g. ur5), to copy and edit")
    rb.set_defaults(func=cmd_robots)

    sc = _command(sub, "scenarios",
                        help="list the shipped experiments, or print one to start your own")
    sc.add_argument("--show", metavar="NAME", default=None,
                    help="print the scenario file NAME (e.g. `twodof scenarios --show "
                         "planar-rigid > mine.toml`, edit, `twodof simulate mine.toml`)")
    sc.set_defaults(func=cmd_scenarios)

    sm = _command(sub, "simulate",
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

    sw = _command(sub, "sweep",
                        help="a scenario over an uncertainty set: metrics of every variant, "
                             "resumable, locally or on Dask")
    sw.add_argument("file", help="a shipped sweep (planar-rigid, scara-regulation) or a sweep "
                                 "file (.toml): scenario, controllers, parameters, sampling, "
                                 "requirements")
    sw.add_argument("--out", required=True, help="directory for the Parquet results, the "
                                                  "manifest and summary.html (a sweep killed "
                                                  "before resumes from it)")
    sw.add_argument("--dask", action="store_true",
                    help="run the chunks as tasks on a dask.distributed LocalCluster")
    sw.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                    help="run on an existing Dask cluster instead")
    sw.add_argument("--workers", type=int, default=2, help="LocalCluster workers (--dask)")
    sw.set_defaults(func=cmd_sweep)

    tu = _command(sub, "tune",
                        help="the interactive design page in the browser: plant, rho, sigma, "
                             "loops, responses, save")
    tu.add_argument("--port", type=int, default=5006, help="port (0: any free one)")
    tu.add_argument("--host", default="127.0.0.1",
                    help="address to listen on (another than 127.0.0.1 lets other machines "
                         "design and save files here)")
    tu.add_argument("--no-browser", action="store_true", help="print the URL only")
    tu.add_argument("--max-sessions", type=int, default=8,
                    help="pages served at a time; past it a new one is answered busy (503)")
    tu.add_argument("--dir", default=".", help="folder where the page saves and loads "
                                               "controller files")
    tu.set_defaults(func=cmd_tune)

    z = _command(sub, "discretize",
                       help="digital equivalent of a controller file (Table B.1 methods)")
    z.add_argument("file", help="analog controller file (from twodof design --save)")
    z.add_argument("--T", required=True, type=_positive("--T", hi=1e6, unit=" s"),
                   help="sampling period, s")
    z.add_argument("--method", default="tustin", choices=METHODS,
                   help="impulse or step (zoh) invariant, forward or backward difference, "
                        "trapezoidal (tustin), pole-zero matching")
    z.add_argument("--prewarp", type=_positive("--prewarp", unit=" rad/s"),
                   help="Tustin prewarping frequency, rad/s, below pi/T")
    z.add_argument("--out", help="digital controller file (default: FILE-digital.toml)")
    z.set_defaults(func=cmd_discretize)

    x = _command(sub, "export",
                       help="generate C code of a digital controller file")
    x.add_argument("file", help="digital controller file (from twodof discretize)")
    x.add_argument("--lang", default="c", choices=["c"], help="output language")
    x.add_argument("--out", required=True, help="output directory")
    x.add_argument("--prefix", help="C identifier prefix (default twodof_<kind>)")
    x.add_argument("--form", default="B.3", choices=["B.3", "direct"],
                   help="difference equations: two filters w = (q/k) r, x = (h/k) y (B.3), or "
                        "the direct k u = q r - h y")
    x.set_defaults(func=cmd_export)

    ac = _command(sub, "accept",
                        help="check a hand-edited controller file and re-write its [check]")
    ac.add_argument("file", help="controller file")
    ac.set_defaults(func=cmd_accept)

    rn = _command(sub, "run",
                        help="run a scenario's digital controllers in the real-time loop against "
                             "the simulated robot")
    rn.add_argument("scenario", help="scenario name or .toml")
    rn.add_argument("--rate", type=_positive("--rate", hi=20000.0, unit=" Hz"), default=1000.0,
                    help="loop rate, Hz")
    rn.add_argument("--duration", type=_positive("--duration", hi=86400.0, unit=" s"),
                    help="s (default: the scenario's)")
    rn.add_argument("--controller", default="2dof", help="a controller of the scenario")
    rn.add_argument("--log", default=None,
                    help="log path without suffix (writes .csv and .mat; default "
                         "results/<scenario>/run-<controller>-<date>-<time>); an existing "
                         "log is never overwritten")
    rn.add_argument("--no-realtime", action="store_true",
                    help="run the cycles back to back instead of on deadlines")
    rn.add_argument("--rt-priority", type=int, default=None, metavar="N",
                    help="SCHED_FIFO priority of the loop thread (1..99); a warning, not a "
                         "failure, where the OS refuses it")
    rn.add_argument("--cpu", type=int, default=None, metavar="K",
                    help="pin the loop thread to CPU K")
    rn.add_argument("--no-mlock", action="store_true",
                    help="do not lock the process's memory (mlockall)")
    rn.add_argument("--safe-action", choices=("zero", "hold", "stop"), default=None,
                    help="what a safety fault applies (default: the scenario's [safety], "
                         "else hold)")
    rn.add_argument("--max-misses", type=int, default=None, metavar="K",
                    help="consecutive missed deadlines that are a safety fault (default: "
                         "[safety] misses, else 0: never, the robot being simulated)")
    rn.set_defaults(func=cmd_run)

    lg = _command(sub, "log", help="run logs: make the .csv and .mat "
                                                          "of a streamed log")
    lg_sub = lg.add_subparsers(dest="log_command", parser_class=_Parser, metavar="ACTION",
                               required=True)
    cv = lg_sub.add_parser("convert", help="write <log>.csv and <log>.mat from <log>.stream "
                                           "(e.g. of a killed run)")
    cv.add_argument("file", help="the streamed log, <log>.stream")
    cv.set_defaults(func=cmd_log)

    r = _command(sub, "reproduce",
                       help="recompute the dissertation's tables and figures into a report")
    r.add_argument("--out", default="report", help="output directory")
    r.set_defaults(func=cmd_reproduce)
    return p


# ------------------------------------------------------------------ the error contract

def _input_errors():
    """Exception types that mean bad input (or a request too large), not a bug.

    The numeric errors of numpy and scipy (overflow, a singular matrix) come from the
    input's numbers and count; a plain ValueError does not: every check of the input
    raises a TwoDOFError naming the field, so an unnamed ValueError is a check this code
    lacks (or a bug), reported as an internal error (exit 1).
    """
    import numpy as np

    from .errors import TwoDOFError
    return (TwoDOFError, CLIError, OSError, MemoryError, RecursionError, ArithmeticError,
            np.linalg.LinAlgError)


def _one_line(e) -> str:
    msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
    if isinstance(e, MemoryError):
        msg = "not enough memory for this request" + (f" ({msg})" if msg != "MemoryError" else "")
    elif isinstance(e, RecursionError):
        msg = "input nested too deeply"
    elif isinstance(e, OSError) and getattr(e, "filename", None) and e.strerror:
        msg = f"{e.filename}: {e.strerror}"
    return msg


def _on_sigterm(signum, frame):
    raise Terminated()


def _import_heavy():
    """Import numpy, scipy, numba and the engine (with SIGINT and SIGTERM held by main: an
    import cut by KeyboardInterrupt can leave an extension half-initialized, seen as a
    crash at exit)."""
    import numpy  # noqa: F401
    import scipy.linalg  # noqa: F401
    from . import sim  # noqa: F401  (numba and the engine)


def _notice_compiles():
    """Say once, on stderr, when the first run of a robot kind compiles its engine.

    Only on a terminal: a script or CI reading stderr gets errors alone, one line each.
    """
    from . import specialize
    if not sys.stderr.isatty():
        return
    said = []

    def notice(text):
        if not said:
            said.append(text)
            print(f"twodof: {text}", file=sys.stderr, flush=True)
    specialize.on_compile = notice


def main(argv=None) -> int:
    """The command line; returns the exit status.

    The caller's SIGINT and SIGTERM handlers are as they were when it returns: a test run
    (pytest) that called it stays stoppable by SIGTERM, and the console script's are
    twodof._start's hold, so a signal on the way out is held, not a traceback.
    """
    if not threading_main():
        return _main(argv, False)
    old = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return _main(argv, True)
    finally:
        _signals.hold()
        for s, h in old.items():
            signal.signal(s, signal.SIG_DFL if h is None else h)


def _main(argv, main_thread: bool) -> int:
    if main_thread:                 # already held by the console script (twodof._start)
        _signals.hold()
    caught = []
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                parser = build_parser()
                args = parser.parse_args(argv)
                if getattr(args, "blas_threads", None):     # before numpy loads OpenBLAS
                    os.environ.setdefault("OPENBLAS_NUM_THREADS", str(args.blas_threads))
                if args.command is not None:
                    _import_heavy()
                    _notice_compiles()
            finally:
                held = _signals.release(_on_sigterm) if main_thread else None
            if args.command is None:
                parser.print_help()
                return 0
            if held == signal.SIGINT:
                raise KeyboardInterrupt
            if held == signal.SIGTERM:
                raise Terminated()
            code = args.func(args)
        for w in _unique(caught):
            print(f"twodof: warning: {_warning_text(w)}", file=sys.stderr)
        return code
    except KeyboardInterrupt:
        print("twodof: interrupted", file=sys.stderr)
        return EXIT_INT
    except Terminated:
        print("twodof: terminated", file=sys.stderr)
        return EXIT_TERM
    except BrokenPipeError:
        # the reader went away (`twodof ... | head`): stop quietly, as a shell tool would;
        # stdout goes to /dev/null so that Python's flush at exit cannot fail again
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):
            pass
        return EXIT_PIPE
    except Exception as e:   # noqa: BLE001 - every exception becomes one line
        try:
            bad_input = isinstance(e, _input_errors())
        except Exception:    # noqa: BLE001 - numpy itself failed to import
            bad_input = isinstance(e, (OSError, MemoryError))
        if not bad_input and os.environ.get("TWODOF_DEBUG"):
            raise
        msg = _one_line(e)
        ws = _unique(caught)
        if ws:
            msg += f" (warning: {_warning_text(ws[0])})"
        if bad_input:
            print(f"twodof: error: {msg}", file=sys.stderr)
            return EXIT_USAGE
        print(f"twodof: internal error: {type(e).__name__}: {msg} (set TWODOF_DEBUG=1 for a "
              "traceback)", file=sys.stderr)
        return EXIT_BUG


def threading_main() -> bool:
    """Signal handlers can be set only from the main thread (tests call main() too)."""
    import threading
    return threading.current_thread() is threading.main_thread()


def _warning_text(w) -> str:
    return str(w.message).strip().splitlines()[0] if str(w.message).strip() else \
        w.category.__name__


def _unique(ws):
    seen, out = set(), []
    for w in ws or ():
        t = _warning_text(w)
        if t not in seen:
            seen.add(t)
            out.append(w)
    return out


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
