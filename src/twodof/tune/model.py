"""What the design page shows, computed from what it was given: pure functions.

:func:`evaluate` takes a :class:`Inputs` (plant, weights, design variant) and
returns a :class:`View` with the controller of :func:`twodof.design.lqr_2dof`,
its loop analysis (:mod:`twodof.analysis`) and the linear responses the page
plots. The page (:mod:`twodof.tune.page`) only draws a View; the browser
tests compare what it draws with these functions called directly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import numpy as np
from scipy import optimize, signal

from .. import _text
from .. import analysis as A
from .. import poly
from .. import designer, robots
from .._text import MAX_COEFFICIENTS
from ..design import check_plant
from ..errors import DesignError, TwoDOFError
from ..pid import PD, PID, baseline_gains

__all__ = ["Inputs", "View", "evaluate", "parse_numbers", "parse_polynomial", "robot_plant",
           "bandwidth",
           "responses", "TuneInputError"]


class TuneInputError(TwoDOFError, ValueError):
    """A field of the page that cannot be read (named in the message)."""


def parse_numbers(text: str, what: str, *, allow_empty: bool = False) -> tuple:
    """'1, 0 0' or '[1, 0, 0]' -> (1.0, 0.0, 0.0); an error names the field.

    Parameters
    ----------
    text : str
        Numbers separated by spaces, commas or semicolons, optionally in brackets.
    what : str
        The field's name, for the message.
    allow_empty : bool, optional
        Empty text gives () instead of an error.

    Returns
    -------
    tuple of float

    Raises
    ------
    TuneInputError
        No number (unless `allow_empty`), more than 21, one that is not a number or not
        finite.
    """
    return tuple(_text.parse_numbers(text, what, TuneInputError, allow_empty=allow_empty))


def parse_polynomial(text: str, what: str) -> tuple:
    """A typed polynomial, with the command line's parser and limits (twodof._text).

    Parameters
    ----------
    text : str
        Coefficients, highest power first ("4.2359 0 0", "[1, 10]").
    what : str
        The field's name, for the message ("c(s)", "δ_r").

    Returns
    -------
    tuple of float

    Raises
    ------
    TuneInputError
        As :func:`parse_numbers` (empty text too), a coefficient other than 0 outside
        1e-150..1e150 in magnitude, or all coefficients zero.
    """
    return tuple(_text.parse_coefficients(text, what, TuneInputError))


def parse_one(text: str, what: str) -> float:
    """Exactly one finite number.

    Parameters
    ----------
    text : str
        The field's text.
    what : str
        The field's name, for the message ("ω0", "T").

    Returns
    -------
    float

    Raises
    ------
    TuneInputError
        As :func:`parse_numbers`, or more than one number.
    """
    v = parse_numbers(text, what)
    if len(v) != 1:
        raise TuneInputError(f"{what}: give one number, got {len(v)}")
    return v[0]


def parse_roots(text: str, what: str) -> tuple:
    """'-30, -40+5j, -40-5j' (or -40+5i) -> complex roots (empty text: none).

    Parameters
    ----------
    text : str
        Roots separated by spaces or commas, optionally in brackets or parentheses; a
        complex one as -3+4j or -3+4i, without spaces.
    what : str
        The field's name, for the message.

    Returns
    -------
    tuple of complex
        The roots as given, rad/s (not checked for stability or conjugate pairs here:
        the design checks them).

    Raises
    ------
    TuneInputError
        More than 21 roots, or one that is not a number or not finite.
    """
    t = str(text).strip().strip("[]()").replace(",", " ")
    toks = t.split()
    if len(toks) > MAX_COEFFICIENTS:
        raise TuneInputError(f"{what}: {len(toks)} roots, more than the {MAX_COEFFICIENTS} "
                             "accepted")
    out = []
    for tok in toks:
        z = tok[:-1] + "j" if tok.endswith("i") and not tok.lower().endswith("inf") else tok
        try:
            v = complex(z)
        except ValueError:
            raise TuneInputError(f"{what}: {tok[:20]!r} is not a number (complex as -3+4j)") \
                from None
        if not (math.isfinite(v.real) and math.isfinite(v.imag)):
            raise TuneInputError(f"{what}: {tok!r} is not finite")
        out.append(v)
    return tuple(out)


def load_robot(robot: str):
    """A shipped robot's nominal model by name, or a rigid robot from a URDF file path
    (anything ending in .urdf) or a robot file (.toml, e.g. one twodof identify wrote).

    Cached: a shipped robot by name, a file by its resolved path until its modification
    time or size changes.

    Parameters
    ----------
    robot : str
        A shipped robot's name ("scara4"), or the path of a ``.urdf`` or ``.toml`` file
        (the case of the suffix is ignored).

    Returns
    -------
    Robot
        The robot with its nominal parameters.

    Raises
    ------
    TuneInputError
        A ``.urdf`` or ``.toml`` path that is not a file.
    RobotError
        An unknown name, or a file the robot loader refuses.
    """
    if str(robot).lower().endswith((".urdf", ".toml")):
        p = Path(robot)
        st = p.stat() if p.is_file() else None
        if st is None:
            raise TuneInputError(f"{'robot' if str(robot).lower().endswith('.toml') else 'URDF'} "
                                 f"file {robot}: not found")
        return _urdf(str(p.resolve()), st.st_mtime_ns, st.st_size)
    return _shipped(robot)


@lru_cache(maxsize=16)
def _shipped(name):
    return robots.load(name, "nominal")


@lru_cache(maxsize=8)
def _urdf(path, mtime_ns, size):
    return robots.load(path, "nominal") if path.lower().endswith(".toml") else \
        robots.from_urdf(path)


def robot_joints(robot: str) -> int:
    """Number of joints of `robot` (a name or a URDF path).

    Parameters
    ----------
    robot : str
        As for :func:`load_robot`.

    Returns
    -------
    int

    Raises
    ------
    TuneInputError, RobotError
        As :func:`load_robot`.
    """
    return load_robot(robot).n


def robot_plant(robot: str, joint: int, mode: str = "regulation") -> tuple:
    """(num, den, label) of joint `joint` (0-based) of a robot's nominal model (a shipped
    name, or a URDF path: :func:`load_robot`), the linear decoupled model (2.8)
    ("regulation"). Cached per model (a URDF until its file changes): a Panda's models
    take ~1 s.

    Parameters
    ----------
    robot : str
        As for :func:`load_robot`.
    joint : int
        The joint, counted from 0.
    mode : str, optional
        The model of :func:`twodof.designer.models`; "regulation", the decoupled model
        (2.8), is the one that needs no more data (the sinusoid's (2.12) needs the sine's
        amplitudes and frequencies, which this function does not pass).

    Returns
    -------
    num, den : tuple of float
        c(s) = 1 and a(s) = H̄ s² + Ḡ of (2.8), highest power first (H̄ in kg m², Ḡ
        in N m; kg and N for a prismatic joint).
    label : str
        The joint and its model, for the page.

    Raises
    ------
    TuneInputError
        `joint` outside the robot's joints, or as :func:`load_robot`.
    RobotError
        As :func:`load_robot`.

    References
    ----------
    Bisso (1999), (2.5)–(2.8).
    """
    rb = load_robot(robot)
    if not 0 <= joint < rb.n:
        raise TuneInputError(f"{robot} has joints 1..{rb.n}, got {joint + 1}")
    m = designer.models(rb, mode)[joint]
    label = (f"{robot} joint {joint + 1} ({rb.joint_names[joint]}): "
             f"{m.H_bar:.7g} s² + {m.G_bar:.7g}, (2.8)")
    return tuple(map(float, m.num)), tuple(map(float, m.den)), label


@dataclass(frozen=True)
class Inputs:
    """Everything the page's controls set. rho, sigma as in (3.44), (3.51).

    Attributes
    ----------
    num, den : tuple of float
        The plant c(s), a(s), highest power first.
    rho : float
        Output-error weight ρ > 0 of (3.44).
    sigma : float
        Observer weight σ > 0 of (3.51).
    reference : str, optional
        The reference modes: "step", "ramp" or "sine".
    w0 : float, optional
        The sine reference's frequency, rad/s.
    poles : str, optional
        "extended" (3.55) or "separate" (3.56).
    delta_r : tuple of float, optional
        δ_r of "separate", highest power first.
    a_bar : str, optional
        ā = a·p_r ("product") or lcm(a, p_r) ("lcm"), (3.53).
    observer_roots : tuple of complex, optional
        n − 1 observer roots instead of those from σ, rad/s.
    disturbance : float, optional
        Amplitude of the input-disturbance step, N m (N for a prismatic joint); sets
        W_s (3.69) and the disturbance response; 0: no W_s (and a zero response).
    baseline : str, optional
        "none", "pd" or "pid": a baseline tuned to the 2DOF's slowest closed-loop pole.
    horizon : float, optional
        Length of the time axis, s; None: from the poles (:func:`responses`).

    References
    ----------
    Bisso (1999), (3.44), (3.51), (3.53), (3.55), (3.56), (3.69).
    """

    num: tuple
    den: tuple
    rho: float
    sigma: float
    reference: str = "step"          #: step, ramp or sine
    w0: float | None = None          #: sine reference frequency, rad/s
    poles: str = "extended"          #: (3.55) or "separate" (3.56)
    delta_r: tuple | None = None     #: δ_r for "separate"
    a_bar: str = "product"           #: ā = a p_r or lcm(a, p_r)
    observer_roots: tuple | None = None
    disturbance: float = 1.0         #: amplitude of the input-disturbance step (N m), W_s (3.69)
    baseline: str = "none"           #: none, pd or pid, tuned to the 2DOF's bandwidth
    horizon: float | None = None     #: time axis length (s); default from the poles


@dataclass(frozen=True, eq=False)
class View:
    """One evaluated design: the controller, its loop, its numbers and its curves.

    Attributes
    ----------
    inputs : Inputs
        What it was evaluated from.
    ctrl : Controller2DOF
        The design of :func:`twodof.design.lqr_2dof`.
    loop : twodof.analysis.Loop
        Its loop on the plant.
    margins : twodof.analysis.Margins
        ‖S‖∞ (3.17), the margins and their bounds (3.18).
    bandwidth : float
        Closed-loop bandwidth, rad/s (:func:`bandwidth`).
    freq : dict
        ``omega`` (rad/s) and the magnitudes ``S``, ``T``, ``U``, ``L`` on it, with
        ``W_s`` and ``S_bound`` = 1/|W_s| (3.28) when there is a disturbance.
    time : dict
        The linear responses of :func:`responses`: ``t`` (s), ``r``, ``y``, ``u``,
        ``yd``, ``note``.
    baseline : dict, optional
        The baseline PD or PID: ``ctrl``, ``loop``, ``margins``, ``freq``, ``time`` (None
        where it has none) and a ``note`` when it cannot be drawn; None: no baseline.
    """

    inputs: Inputs
    ctrl: object
    loop: A.Loop
    margins: A.Margins
    bandwidth: float                 #: rad/s, |T| first below |T(0)|/√2
    freq: dict = field(repr=False)   #: "omega" and magnitudes
    time: dict = field(repr=False)   #: "t", "r", "y", "u", "yd"
    baseline: dict | None = field(default=None, repr=False)


def bandwidth(lp: A.Loop) -> float:
    """Closed-loop bandwidth (rad/s): the first ω where |T(jω)| = |T(0)|/√2, found on a
    log grid and refined by brentq; inf if |T| never falls that far.

    Parameters
    ----------
    lp : twodof.analysis.Loop
        The loop.

    Returns
    -------
    float
        rad/s; inf if |T| stays above |T(0)|/√2 on the grid, NaN if T(0) is 0 or not
        finite, the grid's first frequency if |T| is already below there.
    """
    T = lp.T
    g0 = abs(T.dcgain())
    if not math.isfinite(g0) or g0 == 0:
        return math.nan
    w = A.default_omega(lp, 600)
    m = T.mag(w) - g0 / math.sqrt(2.0)
    below = np.flatnonzero(m < 0)
    if not below.size:
        return math.inf
    i = int(below[0])
    if i == 0:
        return float(w[0])
    f = lambda x: float(T.mag(np.array([math.exp(x)]))[0]) - g0 / math.sqrt(2.0)  # noqa: E731
    return math.exp(optimize.brentq(f, math.log(w[i - 1]), math.log(w[i])))


def _reference(kind, t, w0):
    if kind == "ramp":
        return t.copy()
    if kind == "sine":
        return np.sin(w0 * t)
    return np.ones_like(t)


def _realization(nums, den):
    """Controllable canonical form of nums[i]/den (one shared state): A, B, C, D, and a
    mask of the numerators that are proper (an improper one gets a NaN output: a PD's u
    for a step reference is an impulse, and the page shows no curve rather than a
    wrong one)."""
    den = poly.trim(np.asarray(den, float))
    n = den.size - 1
    d = den / den[0]
    A = np.zeros((n, n))
    A[0, :] = -d[1:]
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros((n, 1))
    B[0, 0] = 1.0
    C, D, ok = np.zeros((len(nums), n)), np.zeros((len(nums), 1)), []
    for i, num in enumerate(nums):
        num = poly.trim(np.asarray(num, float)) / den[0]
        ok.append(num.size <= den.size)
        if not ok[-1]:
            continue
        num = np.concatenate([np.zeros(den.size - num.size), num])
        D[i, 0] = num[0]
        C[i] = num[1:] - num[0] * d[1:]
    return A, B, C, D, np.array(ok)


def responses(lp: A.Loop, reference: str, w0, disturbance: float, horizon=None) -> dict:
    """Linear responses of the loop (3.7), (3.10): y and u for the reference over
    [0, t_end], and y for an input-disturbance step of `disturbance` at t = 0
    (y/d_in = c k/δ, from a y = c (u + d_in), k u = q r − h y).

    All share δ, so one state-space simulation gives them (scipy.signal.lsim, linear
    interpolation of the input, exact for steps and ramps): y and u from the state
    driven by r, y_d from a second copy driven by d_in.

    Parameters
    ----------
    lp : twodof.analysis.Loop
        The loop (a 2DOF design's, or a PD's or PID's on the plant).
    reference : str
        "step", "ramp" (r = t) or "sine" (r = sin(w0 t)); anything else is a step.
    w0 : float or None
        The sine's frequency, rad/s.
    disturbance : float
        Amplitude of the input-disturbance step d_in, N m (N for a prismatic joint).
    horizon : float, optional
        t_end, s; None: 8 over the slowest pole's |Re| (three periods of a sine at
        least). Either is capped so that 2000 samples resolve the fastest pole (5 per
        1/|p|).

    Returns
    -------
    dict
        ``t`` (s), ``r``, ``y``, ``u``, ``yd`` (arrays on t; a response whose transfer
        function is improper, a PD's u for a step, is NaN) and ``note``: why the axis
        ends before the slowest mode settles, or "".

    References
    ----------
    Bisso (1999), (3.7), (3.10).
    """
    p = lp.poles
    slow = float(np.min(np.abs(p.real))) if p.size else 1.0
    fast = float(np.max(np.abs(p))) if p.size else 1.0
    settle = 8.0 / max(slow, 1e-9)
    t_end = float(horizon) if horizon else max(settle, 1e-3)
    if reference == "sine" and w0 and not horizon:
        t_end = max(t_end, 3 * 2 * math.pi / w0)
    # never so long that 2000 samples miss the fastest mode (5 per 1/|p|): the peaks shown
    # would be wrong; the axis then ends before the slowest mode has settled, and says so
    t_end = min(t_end, 2000 / (5 * fast))
    t = np.linspace(0.0, t_end, 500 if t_end * fast * 5 <= 500 else
                    int(math.ceil(t_end * fast * 5)) + 1)
    r = _reference(reference, t, w0)
    d = np.full_like(t, float(disturbance))
    A1, B1, C1, D1, ok = _realization((poly.mul(lp.c, lp.q), poly.mul(lp.a, lp.q),
                                       poly.mul(lp.c, lp.k)), lp.delta)
    n = A1.shape[0]
    Z, z = np.zeros((n, n)), np.zeros((n, 1))
    A2 = np.block([[A1, Z], [Z, A1]])
    B2 = np.block([[B1, z], [z, B1]])
    C2 = np.block([[C1[:2], np.zeros((2, n))], [np.zeros((1, n)), C1[2:]]])
    D2 = np.array([[D1[0, 0], 0.0], [D1[1, 0], 0.0], [0.0, D1[2, 0]]])
    out = signal.lsim(signal.StateSpace(A2, B2, C2, D2), np.column_stack([r, d]), t)[1]
    out = np.where(ok, out, np.nan)
    wanted = settle if not (reference == "sine" and w0) else max(settle, 6 * math.pi / w0)
    note = "" if horizon or t_end >= 0.999 * wanted else (
        f"the time axis ends at {t_end:.3g} s, before {wanted:.3g} s (the slowest mode's "
        f"settling{', three periods of the sine' if wanted > settle else ''}): 2000 samples "
        f"resolve the fastest mode ({fast:.3g} rad/s) no longer")
    return dict(t=t, r=r, y=out[:, 0], u=out[:, 1], yd=out[:, 2], note=note)


def _freq(lp: A.Loop, W_s) -> dict:
    w = A.default_omega(lp, 400)
    out = dict(omega=w, S=lp.S.mag(w), T=lp.T.mag(w), U=lp.U.mag(w), L=lp.L.mag(w))
    if W_s is not None:
        ws = W_s.mag(w)
        out["W_s"] = ws
        with np.errstate(divide="ignore"):
            out["S_bound"] = 1.0 / ws          # (3.28): |S| < 1/|W_s|
    return out


def _baseline(kind: str, lp: A.Loop, wc: float):
    """A PD (Kp = H̄ wc² − Ḡ floored, Kd = 2 H̄ wc, as twodof design-robot tunes them) or
    a PID with Ki = Kp wc/10, on the same plant; H̄, Ḡ are a's s² and s⁰ coefficients."""
    a = lp.a / lp.c[-1] if lp.c[-1] != 0 else lp.a
    Hb = float(a[-3]) if a.size >= 3 else 1.0
    Kp, Ki, Kd = baseline_gains(Hb, float(a[-1]), wc)
    return PD(Kp, Kd) if kind == "pd" else PID(Kp, Ki, Kd)


def evaluate(inp: Inputs) -> View:
    """Design (3.52)–(3.61) and analyse: the whole page in one pure call.

    Parameters
    ----------
    inp : Inputs
        What the page's controls set.

    Returns
    -------
    View
        The design, its loop analysis, its curves and the baseline's.

    Raises
    ------
    PlantError, PolynomialError
        The plant is not a proper coprime c/a (3.2).
    WeightError
        ρ or σ is not a finite number > 0.
    DesignError
        A design choice the design refuses (:func:`twodof.design.lqr_2dof`), or a
        designed loop that is unstable.
    TuneInputError
        `baseline` is not none, pd or pid.

    References
    ----------
    Bisso (1999), sec. 3.6.3, (3.52)–(3.61); the analysis (3.17), (3.18), (3.28).
    """
    c, a = check_plant(inp.num, inp.den)
    ctrl = designer.plant(c, a, inp.rho, inp.sigma, reference=inp.reference, w0=inp.w0,
                          poles=inp.poles, delta_r=inp.delta_r, a_bar=inp.a_bar,
                          observer_roots=inp.observer_roots)
    lp = A.loop(ctrl)
    if not lp.stable:
        raise DesignError("the designed loop is unstable (a design equation lost accuracy)")
    mg = A.margins(lp)
    W_s = A.disturbance_weight(c, a, inp.disturbance) if inp.disturbance else None
    view_time = responses(lp, inp.reference, inp.w0, inp.disturbance, inp.horizon)
    base = None
    if inp.baseline in ("pd", "pid"):
        wc = float(np.min(np.abs(ctrl.closed_loop_poles)))
        try:
            b = _baseline(inp.baseline, lp, wc)
        except TwoDOFError as e:
            # the rule is for H s² + G plants; the 2DOF design stands without it
            b = None
            base = dict(ctrl=None, loop=None, margins=None, freq=None, time=None,
                        note=f"no {inp.baseline.upper()} baseline for this plant: {e}")
    else:
        b = None
    if b is not None:
        blp = A.loop(b, plant=(c, a))
        if blp.stable:
            rt = responses(blp, inp.reference, inp.w0, inp.disturbance,
                           float(view_time["t"][-1]))
            base = dict(ctrl=b, loop=blp, margins=A.margins(blp), freq=_freq(blp, None),
                        time=rt)
        else:
            base = dict(ctrl=b, loop=blp, margins=None, freq=None, time=None,
                        note="the baseline's loop is unstable on this plant")
    if inp.baseline not in ("none", "pd", "pid"):
        raise TuneInputError(f"baseline must be none, pd or pid, got {inp.baseline!r}")
    return View(inputs=inp, ctrl=ctrl, loop=lp, margins=mg, bandwidth=bandwidth(lp),
                freq=_freq(lp, W_s), time=view_time, baseline=base)
