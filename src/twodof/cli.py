"""Command line: ``twodof design | analyze | scenarios | simulate | discretize |
export | run | reproduce``.

Thin by design: parse, call the public API, print. Bad input of any kind is
one line on stderr, ``twodof: error: ...``, and exit status 2; Ctrl-C is one
line and status 130. No traceback reaches the user.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import re
import sys
import time

import numpy as np

from . import __version__
from .errors import TwoDOFError

EXIT_USAGE = 2


class CLIError(TwoDOFError, ValueError):
    """A command-line argument is malformed."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (its default prints the usage too)."""

    def error(self, message):
        raise CLIError(message)


# ------------------------------------------------------------------ argument parsing

def parse_coefficients(text: str, name: str) -> list[float]:
    """Coefficients from "4.2359 0 0", "4.2359,0,0" or "[4.2359, 0, 0]"."""
    body = text.strip()
    if body.startswith("[") and body.endswith("]"):
        body = body[1:-1]
    tokens = [t for t in re.split(r"[\s,;]+", body) if t]
    if not tokens:
        raise CLIError(f"{name}: no coefficients given")
    out = []
    for t in tokens:
        try:
            v = float(t)
        except ValueError:
            raise CLIError(f"{name}: cannot parse {t!r} as a number") from None
        if not math.isfinite(v):
            raise CLIError(f"{name}: coefficients must be finite, got {t!r}")
        out.append(v)
    if all(v == 0 for v in out):
        raise CLIError(f"{name}: the zero polynomial is not allowed")
    return out


def _positive(name):
    def conv(text):
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{name} must be a number, got {text!r}") from None
        if not math.isfinite(v) or v <= 0:
            raise argparse.ArgumentTypeError(f"{name} must be finite and > 0, got {text!r}")
        return v
    return conv


def _add_design_args(p):
    p.add_argument("--num", required=True, help='plant numerator c(s), e.g. "1"')
    p.add_argument("--den", required=True, help='plant denominator a(s), e.g. "4.2359 0 0"')
    p.add_argument("--rho", required=True, type=_positive("--rho"), help="output weight rho > 0 (3.44)")
    p.add_argument("--sigma", required=True, type=_positive("--sigma"),
                   help="observer weight sigma > 0 (3.51)")
    p.add_argument("--reference", default="step", choices=["step", "ramp", "sine"],
                   help="reference modes p_r: s, s^2, s^2 + w0^2 (default step)")
    p.add_argument("--w0", type=_positive("--w0"), help="sine reference frequency, rad/s")
    p.add_argument("--poles", default="extended", choices=["extended", "separate"],
                   help="closed-loop poles from (3.55) or (3.56) (default extended)")
    p.add_argument("--delta-r", help='delta_r(s) for --poles separate, e.g. "1 10"')
    p.add_argument("--a-bar", default="product", choices=["product", "lcm"],
                   help="a_bar = a p_r (default) or lcm(a, p_r) (3.53)")
    p.add_argument("--observer-roots", help='n-1 observer roots instead of sigma\'s, e.g. "-20"')


def _design_from_args(args):
    from .design import lqr_2dof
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
                    raise CLIError(f"--observer-roots: cannot parse {t!r} as a number") from None
        if not obs:
            raise CLIError("--observer-roots: no roots given")
    return lqr_2dof(num, den, args.rho, args.sigma, reference=args.reference, w0=args.w0,
                    poles=args.poles, delta_r=delta_r, a_bar=args.a_bar, observer_roots=obs)


def _complex_list(z):
    return [[float(np.real(v)), float(np.imag(v))] for v in np.asarray(z)]


def design_summary(ctrl) -> dict:
    """The design as a JSON-ready dict (keys used by scripts: h, q, k, closed_loop_poles,
    observer_poles, S_inf)."""
    from .analysis import loop, margins
    lp = loop(ctrl)
    m = margins(lp)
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


def _poly_text(p, var="s") -> str:
    p = np.asarray(p, float)
    n = p.size - 1
    terms = []
    for i, c in enumerate(p):
        d = n - i
        if c == 0 and n > 0:
            continue
        mono = "" if d == 0 else f"{var}" if d == 1 else f"{var}^{d}"
        coef = "" if (c == 1 and mono) else "-" if (c == -1 and mono) else f"{c:.10g} "
        terms.append(f"{coef}{mono}".strip())
    return " + ".join(terms).replace("+ -", "- ")


def _roots_text(z) -> str:
    return ", ".join(f"{v.real:.6g}" if abs(v.imag) < 1e-12 else f"{v.real:.6g}{v.imag:+.6g}j"
                     for v in np.asarray(z))


def _print_design(ctrl, s):
    m = s["margins"]
    print(f"plant      c(s) = {_poly_text(ctrl.num)}")
    print(f"           a(s) = {_poly_text(ctrl.den)}")
    print(f"design     rho = {s['rho']:g}, sigma = {s['sigma']:g}, reference {s['reference']} "
          f"(p_r = {_poly_text(s['p_r'])}), poles {s['poles_method']}")
    print(f"h(s) = {_poly_text(ctrl.h)}")
    print(f"q(s) = {_poly_text(ctrl.q)}")
    print(f"k(s) = {_poly_text(ctrl.k)}")
    print(f"closed-loop poles (delta_F_bar): {_roots_text(ctrl.closed_loop_poles)}")
    print(f"observer poles (q_hat):          {_roots_text(ctrl.observer_poles)}")
    print(f"||S||inf = {s['S_inf']:.6f} at w = {s['w_S_inf']:.6g} rad/s")
    gm = "inf" if m["gm"] is None else f"{m['gm']:.4g}"
    print(f"margins    GM = {gm} (bound >= {m['gm_bound']:.4g}), "
          f"GM_lower = {m['gm_lower']:.4g} (bound <= {m['gm_lower_bound']:.4g}), "
          f"PM = {m['pm']:.2f} deg (bound >= {m['pm_bound']:.2f} deg)")


# ------------------------------------------------------------------ commands

def cmd_design(args):
    ctrl = _design_from_args(args)
    if args.save:
        from .ctrlfile import save_controller
        save_controller(ctrl, args.save)
    s = design_summary(ctrl)
    if args.json:
        print(json.dumps(s, indent=2))
    else:
        _print_design(ctrl, s)
    return 0


def cmd_analyze(args):
    from . import analysis as A
    from . import plots
    from .pid import PD, PID
    ctrl = _design_from_args(args)
    lp = A.loop(ctrl, name="2DOF")
    W_s = A.disturbance_weight(ctrl.num, ctrl.den, args.disturbance)
    checks = [A.check_disturbance(lp, W_s), A.check_disturbance(lp, W_s, exact=True)]
    s = design_summary(ctrl)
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
        plots.save(fig, args.plot)
    if args.json:
        print(json.dumps(s, indent=2))
    else:
        _print_design(ctrl, s)
        for c in checks:
            status = "holds" if c.holds else f"FAILS on {c.failing}"
            print(f"check      {c.equation}: {status} (worst margin {c.worst:.3g} "
                  f"at {c.w_worst:.3g} rad/s)")
        for label, other in extra.items():
            print(f"compare    {label}: ||S||inf = {other.S_inf:.4f}" if other.stable
                  else f"compare    {label}: closed loop unstable")
        if args.plot:
            print(f"plot       {args.plot}")
    return 0


class _Progress:
    """A one-line progress bar on stderr for runs that take long enough to need one."""

    def __init__(self, label: str, stream=None):
        self.label, self.stream = label, stream or sys.stderr
        self.t0 = time.monotonic()
        self.shown = False

    def __call__(self, frac: float):
        if time.monotonic() - self.t0 < 0.5 and not self.shown:
            return
        self.shown = True
        filled = int(30 * frac)
        self.stream.write(f"\r{self.label:<24} [{'#' * filled}{'.' * (30 - filled)}] {100 * frac:5.1f}%")
        if frac >= 1:
            self.stream.write("\n")
        self.stream.flush()


def cmd_scenarios(args):
    from .sim.scenario import available, load_scenario
    for name in available():
        scn = load_scenario(name)
        ctrls = ", ".join(scn.controllers)
        print(f"{name:<18} {scn.title} (figs. {scn.figures}) [{ctrls}]")
    return 0


def _metrics_table(results: dict) -> str:
    lines = [f"{'controller':<10} {'joint':<7} {'max|e|':>10} {'ss end':>10} {'IAE':>10} "
             f"{'peak|u|':>9}  settling after each phase (s)"]
    for cname, res in results.items():
        for jn, m in zip(res.joint_names, res.metrics()):
            settle = ", ".join(f"{k} {v:.3g}" for k, v in m.settling.items())
            lines.append(f"{cname:<10} {jn:<7} {m.max_abs_e:10.3e} {m.ss_end:10.3e} "
                         f"{m.iae:10.3e} {m.peak_u:9.4g}  {settle}")
    return "\n".join(lines)


def cmd_simulate(args):
    from pathlib import Path

    from . import plots
    from .sim.scenario import CONTROLLERS, load_scenario, simulate
    scn = load_scenario(args.scenario)
    which = [c for c in CONTROLLERS if c in scn.controllers] if args.controller == "all" \
        else [args.controller]
    out = Path(args.out) / scn.name
    results = {}
    for c in which:
        res = simulate(scn, c, progress=_Progress(f"{scn.name} {c}"), on_diverge="mark")
        if "diverged_at" in res.meta:
            print(f"warning    {c}: the closed loop diverged at t = {res.meta['diverged_at'][0]:.4f}"
                  " s; results stop there", file=sys.stderr)
        results[c] = res
        res.save_csv(out / f"{c}.csv")
        res.save_mat(out / f"{c}.mat")
        res.save_metrics(out / f"{c}_metrics.json")
    print(_metrics_table(results))
    if args.plot:
        fig = plots.time_response_figure(results, f"{scn.title} (figs. {scn.figures})")
        path = plots.save(fig, out / f"{scn.name}.png")
        print(f"figure     {path}")
    print(f"results    {out}/")
    return 0


def cmd_discretize(args):
    from pathlib import Path

    from .ctrlfile import ControllerFileError, load_controller, save_controller
    from .design import PolynomialController
    from .discrete import discretize
    ctrl = load_controller(args.file)
    if not isinstance(ctrl, PolynomialController):
        raise ControllerFileError(f"{args.file}: already digital (domain z)")
    dc = discretize(ctrl, args.T, args.method, prewarp=args.prewarp)
    out = Path(args.out) if args.out else Path(args.file).with_name(
        Path(args.file).stem + "-digital.toml")
    save_controller(dc, out)
    print(f"h(z) = {_poly_text(dc.h, 'z')}")
    print(f"q(z) = {_poly_text(dc.q, 'z')}")
    print(f"k(z) = {_poly_text(dc.k, 'z')}")
    print(f"T = {dc.T:g} s, method {dc.method}")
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


def cmd_run(args):
    from pathlib import Path

    from .runtime.run import prepare_run
    from .sim.scenario import load_scenario
    scn = load_scenario(args.scenario)
    log = args.log or str(Path("results") / f"{scn.name}-run")
    loop, scn = prepare_run(scn, rate=args.rate, controller=args.controller, log=log)
    print(f"running    {scn.name}, {args.controller}, {args.rate:g} Hz, "
          f"{'real time' if not args.no_realtime else 'back to back'}", file=sys.stderr)
    rep = loop.run(args.duration or scn.duration, realtime=not args.no_realtime)
    ct = rep.cycle_time
    print(f"cycles     {rep.cycles} at T = {rep.period * 1e3:g} ms")
    print(f"missed     {rep.missed} deadlines ({100 * rep.miss_fraction:.3f} %)")
    print("cycle time " + ", ".join(f"{k} {v * 1e6:.1f} us" for k, v in ct.items()))
    if rep.lateness:
        print("wake-up    " + ", ".join(f"{k} {v * 1e6:.1f} us" for k, v in rep.lateness.items()))
    for f in rep.log_files:
        print(f"log        {f}")
    if rep.interrupted:
        print("twodof: interrupted (the log holds the cycles done)", file=sys.stderr)
        return 130
    return 0


def cmd_reproduce(args):
    from .report import build
    path = build(args.out, progress=lambda msg: print(msg, file=sys.stderr))
    print(path)
    return 0


def _floats(name, count):
    def conv(text):
        vals = parse_coefficients(text, name)
        if len(vals) != count:
            raise argparse.ArgumentTypeError(f"{name} needs {count} numbers, got {len(vals)}")
        return vals
    return conv


def build_parser() -> argparse.ArgumentParser:
    p = _Parser(prog="twodof", description="LQR-optimal 2DOF position control of robot manipulators")
    p.add_argument("--version", action="version", version=f"twodof {__version__}")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)

    d = sub.add_parser("design", help="design a robust LQR 2DOF controller (3.52)-(3.61)")
    _add_design_args(d)
    d.add_argument("--json", action="store_true", help="print a JSON object")
    d.add_argument("--save", metavar="FILE.toml", help="write the controller file")
    d.set_defaults(func=cmd_design)

    z = sub.add_parser("discretize", help="digital equivalent of a controller file (Table B.1)")
    z.add_argument("file", help="analog controller file (twodof design --save)")
    z.add_argument("--T", required=True, type=_positive("--T"), help="sampling period, s")
    z.add_argument("--method", default="tustin",
                   choices=["impulse", "zoh", "forward", "backward", "tustin", "matched"])
    z.add_argument("--prewarp", type=_positive("--prewarp"), help="Tustin prewarping, rad/s")
    z.add_argument("--out", help="digital controller file (default: FILE-digital.toml)")
    z.set_defaults(func=cmd_discretize)

    x = sub.add_parser("export", help="generate code of a digital controller file")
    x.add_argument("file", help="digital controller file (twodof discretize)")
    x.add_argument("--lang", default="c", choices=["c"])
    x.add_argument("--out", required=True, help="output directory")
    x.add_argument("--prefix", help="C identifier prefix (default twodof_<kind>)")
    x.add_argument("--form", default="B.3", choices=["B.3", "direct"],
                   help="2DOF difference equations: (B.3) or k u = q r - h y")
    x.set_defaults(func=cmd_export)

    rn = sub.add_parser("run", help="run a scenario's digital controllers in the real-time loop "
                                    "against the simulated robot")
    rn.add_argument("scenario", help="scenario name or .toml (rigid robots)")
    rn.add_argument("--rate", type=_positive("--rate"), default=1000.0, help="Hz (default 1000)")
    rn.add_argument("--duration", type=_positive("--duration"), help="s (default: the scenario's)")
    rn.add_argument("--controller", default="2dof", choices=["pd", "pid", "2dof"])
    rn.add_argument("--log", default=None, help="log path without suffix (writes .csv and .mat; "
                                                "default results/<scenario>-run)")
    rn.add_argument("--no-realtime", action="store_true",
                    help="run the cycles back to back instead of on deadlines")
    rn.set_defaults(func=cmd_run)

    a = sub.add_parser("analyze", help="loop analysis of a design, with Bode plots")
    _add_design_args(a)
    a.add_argument("--disturbance", type=_positive("--disturbance"), default=1.0,
                   help="step input disturbance amplitude for W_s (3.68) (default 1)")
    a.add_argument("--pd", type=_floats("--pd", 2), metavar='"KP KD"',
                   help="compare with a PD controller")
    a.add_argument("--pid", type=_floats("--pid", 3), metavar='"KP KI KD"',
                   help="compare with a PID controller")
    a.add_argument("--plot", metavar="FILE.png", help="write |L|, |S|, |C|, |W_s| to a figure")
    a.add_argument("--json", action="store_true", help="print a JSON object")
    a.set_defaults(func=cmd_analyze)

    sc = sub.add_parser("scenarios", help="list the shipped experiments")
    sc.set_defaults(func=cmd_scenarios)

    sm = sub.add_parser("simulate", help="run an experiment (a shipped name or a .toml file)")
    sm.add_argument("scenario", help="scenario name (see `twodof scenarios`) or path to a .toml")
    sm.add_argument("--controller", default="all", choices=["pd", "pid", "2dof", "rigid-2dof", "all"],
                    help="which controller to simulate (default all)")
    sm.add_argument("--out", default="results", help="output directory (default ./results)")
    sm.add_argument("--plot", action="store_true", help="write the error/effort figure")
    sm.set_defaults(func=cmd_simulate)

    r = sub.add_parser("reproduce", help="recompute the dissertation's tables and figures")
    r.add_argument("--out", default="report", help="output directory (default ./report)")
    r.set_defaults(func=cmd_reproduce)
    return p


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return args.func(args)
    except KeyboardInterrupt:
        print("twodof: interrupted", file=sys.stderr)
        return 130
    except (TwoDOFError, OSError) as e:
        msg = str(e).splitlines()[0] if str(e) else type(e).__name__
        print(f"twodof: error: {msg}", file=sys.stderr)
        return EXIT_USAGE
    except Exception as e:  # a bug, not bad input: still one line unless asked
        if os.environ.get("TWODOF_DEBUG"):
            raise
        print(f"twodof: internal error: {type(e).__name__}: {e} (set TWODOF_DEBUG=1 for a "
              "traceback)", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
