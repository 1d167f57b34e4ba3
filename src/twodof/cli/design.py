"""`twodof design`: the robust LQR 2DOF controller of a plant c(s)/a(s)."""

from __future__ import annotations

import json
import re
import sys

from ._common import add_doc, CLIError, _poly_text, _positive, _roots_text, parse_coefficients

ABOUT = {
    "design": (
        'Design the robust LQR 2DOF controller of sec. 3.6.3 for a plant c(s)/a(s): the '
        'LQR closed-loop poles of the spectral factorization (3.50)/(3.55), the '
        'observer poles (3.51), the internal model of the reference (p_r) and the '
        'Diophantine equations (3.57)-(3.59). Prints h, q, k, the poles, ||S||inf and '
        'the margins with their bounds (3.18); --save writes a controller file (hash- '
        'checked) for discretize, export and run.'),
}


@add_doc
def add(sub, command):
    """Register `design` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_design``, is set as the parsed options' ``func``.

    Parameters
    ----------
    %(add_parameters)s
    """
    d = command(sub, "design", ABOUT,
                       help="design a robust LQR 2DOF controller for a plant c(s)/a(s)")
    _add_design_args(d)
    d.add_argument("--json", action="store_true", help="print a JSON object")
    d.add_argument("--save", metavar="FILE.toml", help="write the controller file")
    d.set_defaults(func=cmd_design)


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
    from .. import designer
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
    """The design as a JSON-ready dict, as `twodof design --json` prints it.

    Parameters
    ----------
    ctrl : Controller2DOF
        The design.
    m : Margins, optional
        Its loop's margins (:func:`twodof.analysis.margins`), if already computed;
        computed here otherwise.

    Returns
    -------
    dict
        The keys scripts use: ``h``, ``q``, ``k`` (highest power first),
        ``closed_loop_poles`` and ``observer_poles`` ([re, im] pairs, rad/s), ``S_inf``
        (‖S‖∞) at ``w_S_inf`` (rad/s); and ``margins`` (with the bounds of (3.18)),
        ``plant``, ``rho``, ``sigma``, ``reference``, ``p_r``, ``poles_method``,
        ``a_bar``, ``residuals`` (the design identities' relative residuals).

    Raises
    ------
    DesignError
        `m` not given and the loop is unstable.
    """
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
    """The margins of a design's nominal loop, L = c h/(a k).

    Parameters
    ----------
    ctrl : Controller2DOF
        The design.

    Returns
    -------
    Margins
        ‖S‖∞, the gain and phase margins and their bounds (3.18)
        (:func:`twodof.analysis.margins` of :func:`twodof.analysis.loop`).

    Raises
    ------
    DesignError
        The loop is unstable.
    """
    from ..analysis import loop, margins
    return margins(loop(ctrl))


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
    """Run `twodof design`: the robust LQR 2DOF controller (3.52)–(3.61) of c(s)/a(s).

    Prints h, q, k, the closed-loop and observer poles, ‖S‖∞ and the margins with
    their bounds (3.18), or one JSON object (``--json``, :func:`design_summary`);
    ``--save`` writes the controller file (its "saved" line goes to stderr with
    ``--json``).

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: ``num``, ``den`` (the plant's c(s) and a(s)
        as text), ``rho``, ``sigma``, ``reference``, ``w0`` (rad/s), ``poles``,
        ``delta_r``, ``a_bar``, ``observer_roots``;
        ``json``, ``save`` (the controller file's path).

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
        The nominal loop is unstable (its margins are not defined).
    OutputError
        The ``--save`` file exists and twodof did not write it, or its folder is missing.

    References
    ----------
    Bisso (1999), sec. 3.6.3, (3.18), (3.52)–(3.61).
    """
    ctrl = _design_from_args(args)
    m = design_margins(ctrl)
    s = design_summary(ctrl, m)
    print(json.dumps(s, indent=2) if args.json else _design_text(ctrl, s, m))
    if args.save:
        from ..ctrlfile import save_controller
        path = save_controller(ctrl, args.save, user_path=True)
        print(f"saved      {path}", file=sys.stderr if args.json else sys.stdout)
    return 0
