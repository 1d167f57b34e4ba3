"""Loop and response analysis of the 2DOF structure, sec. 3.3–3.5.

For a plant c/a and a controller u = (q r − h y)/k, with δ = a k + c h (3.5):

=========  =====================  ======
T = y/r    c q / δ                (3.7)
S = y/d    a k / δ                (3.8)
C = y/η    c h / δ                (3.9)
U = u/r    a q / δ                (3.10)
E = e/r    (a k + c (h − q)) / δ  (3.11)
L          c h / (a k)            (3.12)
=========  =====================  ======

‖S‖∞ is found from the critical points of |S(jω)|² (roots of a polynomial in
ω², on the frequency-scaled polynomials) refined by a bounded scalar search,
not read off a grid: the printed S̄ of the dissertation (1.7382 for Table 3.1)
is a grid value 0.13 % below the supremum (1.7404). Margins use the same
polynomial crossing equations.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np
from scipy import optimize

from . import poly
from .design import check_plant
from .errors import DesignError
from .tf import TransferFunction

__all__ = [
    "Loop", "loop", "Peak", "hinf_norm", "Margins", "margins", "margin_bounds",
    "LoopCheck", "disturbance_weight", "check_disturbance", "check_unmodelled",
    "check_noise", "error_response", "default_omega",
]


@dataclass(frozen=True, eq=False)
class Loop:
    """The closed loop of a plant c/a with a 2DOF (or 1DOF) controller.

    Made by :func:`loop`; its properties are the transfer functions of (3.7)–(3.12).

    Parameters
    ----------
    c, a : ndarray
        The plant c(s)/a(s), highest power first.
    h, q, k : ndarray
        The controller of (3.3).
    name : str
        The label in tables and plots.
    """

    c: np.ndarray
    a: np.ndarray
    h: np.ndarray
    q: np.ndarray
    k: np.ndarray
    name: str = ""

    @cached_property
    def delta(self) -> np.ndarray:
        """Closed-loop characteristic polynomial δ = a k + c h (3.5)."""
        return poly.add(poly.mul(self.a, self.k), poly.mul(self.c, self.h))

    @cached_property
    def poles(self) -> np.ndarray:
        """Roots of δ (closed-loop and observer poles together)."""
        return poly.roots(self.delta)

    @property
    def stable(self) -> bool:
        """Whether every root of δ (3.5) has a negative real part."""
        return bool(np.all(self.poles.real < 0))

    @property
    def T(self) -> TransferFunction:
        """Output response y/r (3.7)."""
        return TransferFunction(poly.mul(self.c, self.q), self.delta, "T")

    @property
    def S(self) -> TransferFunction:
        """Sensitivity y/d (3.8)."""
        return TransferFunction(poly.mul(self.a, self.k), self.delta, "S")

    @property
    def C(self) -> TransferFunction:
        """Complementary sensitivity y/η (3.9)."""
        return TransferFunction(poly.mul(self.c, self.h), self.delta, "C")

    @property
    def U(self) -> TransferFunction:
        """Control response u/r (3.10)."""
        return TransferFunction(poly.mul(self.a, self.q), self.delta, "u/r")

    @property
    def E(self) -> TransferFunction:
        """Error response e/r = 1 − T (3.11)."""
        m_e = poly.add(poly.mul(self.a, self.k), poly.mul(self.c, poly.sub(self.h, self.q)))
        return TransferFunction(m_e, self.delta, "e/r")

    @property
    def L(self) -> TransferFunction:
        """Loop gain c h / (a k) (3.12)."""
        return TransferFunction(poly.mul(self.c, self.h), poly.mul(self.a, self.k), "L")

    @cached_property
    def S_peak(self) -> "Peak":
        """‖S‖∞ and its frequency (3.17)."""
        if not self.stable:
            raise DesignError("the closed loop is unstable: ||S||inf is not defined")
        return hinf_norm(self.S)

    @property
    def S_inf(self) -> float:
        """‖S‖∞ = S̄ (3.17)."""
        return self.S_peak.value


def loop(controller, plant=None, name: str | None = None) -> Loop:
    """Closed loop of `controller` (anything with h, q, k) and a plant.

    `plant` is (num, den); it defaults to ``controller.plant`` for designed
    2DOF controllers. PD/PID objects need it given.

    Parameters
    ----------
    controller : Controller2DOF, PD, PID or PolynomialController
        Anything with polynomials h, q, k.
    plant : (num, den), optional
        c(s), a(s); required unless the controller carries its plant.
    name : str, optional
        The label; default the controller's name.

    Returns
    -------
    Loop

    Raises
    ------
    DesignError
        No plant given for a controller that carries none.
    PlantError
        A plant :func:`twodof.design.check_plant` refuses.

    Examples
    --------
    >>> import twodof
    >>> lp = twodof.loop(twodof.lqr_2dof([1], [1, 0, 0], rho=1e11, sigma=1e4))
    >>> round(lp.S_inf, 6)        # Table 3.1 prints the grid value 1.7382
    1.740391
    """
    if plant is None:
        plant = getattr(controller, "plant", None)
        if plant is None:
            raise DesignError(f"{type(controller).__name__} carries no plant: pass plant=(num, den)")
    c, a = check_plant(*plant)
    return Loop(c=c, a=a, h=np.asarray(controller.h, float), q=np.asarray(controller.q, float),
                k=np.asarray(controller.k, float),
                name=name if name is not None else getattr(controller, "name", ""))


# --------------------------------------------------------------------------- H-infinity norm

@dataclass(frozen=True)
class Peak:
    """A supremum of |G(jω)|: its value and the frequency (rad/s) where it occurs.

    Parameters
    ----------
    value : float
        The supremum.
    omega : float
        Where it is reached, rad/s (inf for a supremum approached as ω → ∞).
    """

    value: float
    omega: float


def _x_poly(p_scaled) -> np.ndarray:
    """|P(jω)|² as a polynomial in x = ω² (highest power first)."""
    pp = poly.mul(p_scaled, poly.mirror(p_scaled))  # even in s
    even = pp[::-1][::2]                            # coefficients of s^0, s^2, s^4, ...
    signs = np.where(np.arange(even.size) % 2 == 0, 1.0, -1.0)  # (jω)^(2i) = (−x)^i
    return poly.trim((even * signs)[::-1])


def _positive_real_roots(p, tol=1e-7) -> np.ndarray:
    p = np.trim_zeros(poly.trim(p), "b")  # roots at 0 are not crossings
    if p.size < 2:
        return np.zeros(0)
    r = np.roots(p)
    r = r[np.abs(r.imag) <= tol * np.maximum(np.abs(r), 1.0)].real
    return np.sort(r[r > 0])


def _candidates(Ns, Ds) -> np.ndarray:
    """Scaled frequencies where a peak of |G(jω)| may sit."""
    Pn, Pd = _x_poly(Ns), _x_poly(Ds)
    crit = poly.sub(poly.mul(np.polyder(Pn) if Pn.size > 1 else [0.0], Pd),
                    poly.mul(Pn, np.polyder(Pd) if Pd.size > 1 else [0.0]))
    crit = np.trim_zeros(poly.trim(crit), "b")
    xs = np.roots(crit) if crit.size > 1 else np.zeros(0)
    # near-multiple roots come out complex with a small imaginary part: keep them
    xs = xs[(xs.real > 0) & (np.abs(xs.imag) <= 1e-2 * np.abs(xs))].real
    out = [np.sqrt(xs), np.logspace(-4, 4, 801)]
    # each resonance, sampled on its own width |Re p| around |Im p|
    for pz in (np.roots(Ds), np.roots(Ns) if Ns.size > 1 else np.zeros(0)):
        for p_ in pz:
            if abs(p_.imag) > 0:
                width = max(abs(p_.real), 1e-12 * abs(p_))
                out.append(abs(p_.imag) + width * np.array([-4, -2, -1, -0.5, 0, 0.5, 1, 2, 4]))
                out.append([abs(p_)])
    c = np.concatenate(out)
    return np.unique(c[c > 0])


def hinf_norm(G: TransferFunction) -> Peak:
    """sup over ω ≥ 0 of |G(jω)| for a stable G, accurately.

    Candidates (on the frequency-scaled polynomials): the critical points of
    |G(jω)|², roots of a polynomial in ω²; every pole and zero resonance,
    sampled on its own damping width (the critical-point polynomial is
    ill-conditioned for clustered lightly damped modes, where two peaks may
    sit 1e-4 apart); a log grid; ω = 0 and ω → ∞. Every local maximum of the
    candidate sequence is then zoomed into (three levels of 41-point grids
    between its neighbours) and polished by a bounded scalar search.

    Parameters
    ----------
    G : TransferFunction
        Stable and proper.

    Returns
    -------
    Peak

    Raises
    ------
    DesignError
        G is unstable (the norm is not defined).

    Notes
    -----
    Checked against 40-digit arithmetic (mpmath) in the tests, where python-control's
    Hamiltonian bisection is off by up to 1e-3 on heavily weighted loops.
    """
    if not G.is_stable():
        raise DesignError("the H-infinity norm of an unstable transfer function is infinite")
    w0 = poly.natural_frequency(G.den)
    Ns, Ds = poly.scale(G.num, w0), poly.scale(G.den, w0)

    def mag(x):
        x = np.asarray(x, dtype=float)
        return np.abs(np.polyval(Ns, 1j * x) / np.polyval(Ds, 1j * x))

    pts = _candidates(Ns, Ds)
    vals = mag(pts)
    best_val, best_w = float(mag(0.0)), 0.0
    n = pts.size
    peaks = [i for i in range(n) if (i == 0 or vals[i] >= vals[i - 1])
             and (i == n - 1 or vals[i] >= vals[i + 1])]
    for i in peaks:
        lo = pts[i - 1] if i > 0 else pts[i] / 2
        hi = pts[i + 1] if i < n - 1 else pts[i] * 2
        for _ in range(3):
            xs = np.linspace(lo, hi, 41)
            j = int(np.argmax(mag(xs)))
            lo, hi = xs[max(j - 1, 0)], xs[min(j + 1, 40)]
        res = optimize.minimize_scalar(lambda x: -float(mag(x)), bounds=(lo, hi),
                                       method="bounded", options={"xatol": 1e-15 * hi})
        for v, x in ((-res.fun, res.x), (vals[i], pts[i]), (float(mag((lo + hi) / 2)), (lo + hi) / 2)):
            if v > best_val:
                best_val, best_w = float(v), float(x)
    inf_val = abs(Ns[0] / Ds[0]) if Ns.size == Ds.size else 0.0
    if inf_val >= best_val:
        return Peak(float(inf_val), math.inf)
    return Peak(best_val, best_w * w0)


# --------------------------------------------------------------------------- margins

@dataclass(frozen=True)
class Margins:
    """Stability margins of the loop gain L and their bounds from S̄ (3.18).

    gm is the upper gain margin (factor by which |L| may grow, ≥ 1, inf if
    unlimited), gm_lower the gain reduction margin (factor by which |L| may
    shrink before instability, ≤ 1, 0 if unlimited) — loops with integral
    action and a double integrator plant have both. pm in degrees is the
    smallest angle between L(jω_c) and −1 over the gain crossovers ω_c, the
    phase change that would put a closed-loop pole on the jω axis; where
    the standard 180° + ∠L is positive it is the same number.

    Parameters
    ----------
    gm, w_gm : float
        Upper gain margin (factor) and its phase crossover, rad/s.
    gm_lower, w_gm_lower : float
        Gain reduction margin (factor) and its phase crossover, rad/s.
    pm, w_pm : float
        Phase margin, degrees, and its gain crossover, rad/s.
    S_inf, w_S : float
        ‖S‖∞ (3.17) and where it is reached, rad/s.
    gm_bound, gm_lower_bound, pm_bound : float
        The bounds ‖S‖∞ implies (3.18): gm ≥ gm_bound, gm_lower ≤ gm_lower_bound,
        pm ≥ pm_bound (degrees).
    phase_crossovers, gain_crossovers : ndarray, optional
        Every crossover found, rad/s.
    """

    gm: float
    w_gm: float
    gm_lower: float
    w_gm_lower: float
    pm: float
    w_pm: float
    S_inf: float
    w_S: float
    gm_bound: float        #: S̄/(S̄−1) ≤ gm, (3.18)
    gm_lower_bound: float  #: gm_lower ≤ S̄/(S̄+1)
    pm_bound: float        #: 2 asin(1/(2S̄)) ≤ pm, degrees, (3.18)
    phase_crossovers: np.ndarray = field(repr=False, default=None)
    gain_crossovers: np.ndarray = field(repr=False, default=None)

    def as_dict(self) -> dict:
        """The margins as a dict of floats (JSON-ready: inf and NaN as None)."""
        d = {k: getattr(self, k) for k in ("gm", "w_gm", "gm_lower", "w_gm_lower", "pm", "w_pm",
                                           "S_inf", "w_S", "gm_bound", "gm_lower_bound",
                                           "pm_bound")}
        return {k: (None if not math.isfinite(v) else float(v)) for k, v in d.items()}


def margin_bounds(S_inf: float) -> tuple[float, float, float]:
    """(3.18): gm ≥ S̄/(S̄−1), gm_lower ≤ S̄/(S̄+1), pm ≥ 2 asin(1/(2S̄)) (degrees).

    Parameters
    ----------
    S_inf : float
        ‖S‖∞ = S̄ > 1.

    Returns
    -------
    gm_bound, gm_lower_bound, pm_bound : float
        Factor, factor, degrees.

    Examples
    --------
    >>> from twodof.analysis import margin_bounds
    >>> [round(b, 4) for b in margin_bounds(2.0)]      # S̄ = 2: GM ≥ 2, PM ≥ 28.96°
    [2.0, 0.6667, 28.955]
    """
    gm_b = S_inf / (S_inf - 1.0) if S_inf > 1 else math.inf
    pm_b = math.degrees(2 * math.asin(min(1.0, 1.0 / (2 * S_inf))))
    return gm_b, S_inf / (S_inf + 1.0), pm_b


def margins(lp: Loop) -> Margins:
    """Gain and phase margins of L = c h/(a k), from the polynomial crossing
    equations Im[N(jω) D(−jω)] = 0 and |N(jω)|² = |D(jω)|².

    Parameters
    ----------
    lp : Loop
        A stable loop.

    Returns
    -------
    Margins
        With the bounds of (3.18).

    Raises
    ------
    DesignError
        The loop is unstable.
    """
    N, D = poly.mul(lp.c, lp.h), poly.mul(lp.a, lp.k)
    w0 = poly.natural_frequency(lp.delta)
    Ns, Ds = poly.scale(N, w0), poly.scale(D, w0)
    P = poly.mul(Ns, poly.mirror(Ds))           # L(jω) |D|² = P(jω)
    deg = P.size - 1
    powers = np.arange(deg, -1, -1)
    im_coef = np.where(powers % 2 == 1, P * np.where(((powers - 1) // 2) % 2 == 0, 1.0, -1.0), 0.0)
    w_pc = _positive_real_roots(im_coef)
    def Lval(x):
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.polyval(Ns, 1j * x) / np.polyval(Ds, 1j * x)
    # a root of Im[N D*] where D(jω) = 0 is an open-loop pole on the jω axis (an undamped
    # plant mode, |L| = ∞ there), not a phase crossover
    w_pc = np.array([x for x in w_pc if np.isfinite(Lval(x)) and Lval(x).real < 0])
    w_gc = np.sqrt(_positive_real_roots(poly.sub(_x_poly(Ns), _x_poly(Ds))))
    gms = np.array([1.0 / abs(Lval(x)) for x in w_pc])
    # phase margin at a crossover: the angle between L(jw) and -1, i.e. the phase change
    # (lag or lead) that makes 1 + L vanish; this is the quantity (3.18) bounds.
    pms = np.array([180.0 - abs(np.degrees(np.angle(Lval(x)))) for x in w_gc])
    up = gms > 1
    gm = float(np.min(gms[up])) if np.any(up) else math.inf
    w_gm = float(w_pc[up][np.argmin(gms[up])] * w0) if np.any(up) else math.nan
    lo = gms < 1
    gm_lo = float(np.max(gms[lo])) if np.any(lo) else 0.0
    w_gm_lo = float(w_pc[lo][np.argmax(gms[lo])] * w0) if np.any(lo) else math.nan
    pm = float(np.min(pms)) if pms.size else math.inf
    w_pm = float(w_gc[np.argmin(pms)] * w0) if pms.size else math.nan
    pk = lp.S_peak
    gm_b, gml_b, pm_b = margin_bounds(pk.value)
    return Margins(gm=gm, w_gm=w_gm, gm_lower=gm_lo, w_gm_lower=w_gm_lo, pm=pm, w_pm=w_pm,
                   S_inf=pk.value, w_S=pk.omega, gm_bound=gm_b, gm_lower_bound=gml_b,
                   pm_bound=pm_b, phase_crossovers=w_pc * w0, gain_crossovers=w_gc * w0)


# --------------------------------------------------------------------------- loop conditions

def default_omega(lp: Loop, n: int = 2000) -> np.ndarray:
    """Log-spaced ω (rad/s) three decades either side of the loop's natural frequencies.

    Parameters
    ----------
    lp : Loop
        The loop.
    n : int
        Number of points.

    Returns
    -------
    ndarray
        rad/s.
    """
    r = np.concatenate([poly.roots(lp.delta), poly.roots(lp.a), poly.roots(lp.k)])
    m = np.abs(r[np.abs(r) > 0])
    lo = (m.min() if m.size else 1.0) / 1e3
    hi = (m.max() if m.size else 1.0) * 1e3
    return np.logspace(np.log10(lo), np.log10(hi), n)


@dataclass(frozen=True)
class LoopCheck:
    """Result of a loop condition over a frequency grid.

    `margin` is the ratio (allowed / actual) at each ω; the condition holds
    where it is > 1. `failing` lists the ω intervals (rad/s) where it fails,
    crossings refined by root finding.

    Parameters
    ----------
    name : str
        "disturbance", "unmodelled" or "noise".
    equation : str
        The condition checked, with its equation number.
    omega : ndarray
        The frequency grid, rad/s.
    margin : ndarray
        allowed / actual at each ω.
    failing : tuple of (float, float)
        The intervals where the condition fails, rad/s.
    worst : float
        The smallest margin on the grid.
    w_worst : float
        Where it is, rad/s.
    """

    name: str
    equation: str
    omega: np.ndarray = field(repr=False)
    margin: np.ndarray = field(repr=False)
    failing: tuple
    worst: float
    w_worst: float

    @property
    def holds(self) -> bool:
        """Whether the condition holds at every frequency checked (no failing interval)."""
        return not self.failing


def _check(name, equation, omega, ratio_fn) -> LoopCheck:
    omega = np.asarray(omega, dtype=float)
    m = ratio_fn(omega)
    bad = m <= 1.0
    intervals = []
    if np.any(bad):
        lw = np.log(omega)
        f = lambda x: ratio_fn(np.array([math.exp(x)]))[0] - 1.0  # noqa: E731
        edges = np.flatnonzero(np.diff(bad.astype(int)))
        starts = [omega[0]] if bad[0] else []
        ends = []
        for e in edges:
            try:
                x = optimize.brentq(f, lw[e], lw[e + 1])
                w = math.exp(x)
            except ValueError:
                w = omega[e]
            (starts if not bad[e] else ends).append(w)
        if bad[-1]:
            ends.append(omega[-1])
        intervals = list(zip(starts, ends))
    i = int(np.argmin(m))
    return LoopCheck(name=name, equation=equation, omega=omega, margin=m,
                     failing=tuple((float(a), float(b)) for a, b in intervals),
                     worst=float(m[i]), w_worst=float(omega[i]))


def disturbance_weight(num, den, amplitude: float) -> TransferFunction:
    """W_s for a step input disturbance of the given amplitude, (3.68)–(3.69), (4.7).

    A step T_d = A/s at the plant input gives the output disturbance
    d = (c/a)(A/s), the impulse response of W_s = A c / (s a).

    Parameters
    ----------
    num, den : array_like
        The plant c(s), a(s).
    amplitude : float
        The step's amplitude A, N m (N for a prismatic joint), > 0.

    Returns
    -------
    TransferFunction
        W_s(s).

    Examples
    --------
    >>> from twodof.analysis import disturbance_weight
    >>> disturbance_weight([1], [1, 0, 0], 2.0)       # (3.69): W_s = 2/s³
    TransferFunction(W_s: num=[2.0], den=[1.0, 0.0, 0.0, 0.0])
    """
    c, a = check_plant(num, den)
    return TransferFunction(float(amplitude) * c, poly.mul(a, [1.0, 0.0]), "W_s")


def _band(W: TransferFunction, ratio_fn):
    """Evaluate an approximate condition only where |W(jω)| ≥ 1 (elsewhere +inf)."""
    def f(w):
        out = np.full(np.shape(w), np.inf)
        inside = W.mag(w) >= 1.0
        if np.any(inside):
            out[inside] = ratio_fn(np.asarray(w)[inside])
        return out
    return f


def check_disturbance(lp: Loop, W_s: TransferFunction, omega=None, exact: bool = False) -> LoopCheck:
    """Disturbance rejection.

    Default: |L| > |W_s| (3.30), the low-frequency form, checked where
    |W_s| ≥ 1 (where the disturbance has energy, (3.27)). With `exact`:
    |S W_s| < 1 (3.28) at every ω.

    Parameters
    ----------
    lp : Loop
        The loop.
    W_s : TransferFunction
        The disturbance weight (:func:`disturbance_weight`).
    omega : array_like, optional
        Frequencies to check, rad/s (default :func:`default_omega`).
    exact : bool
        Check (3.28) instead of (3.30).

    Returns
    -------
    LoopCheck
    """
    omega = default_omega(lp) if omega is None else omega
    if exact:
        return _check("disturbance", "|S W_s| < 1 (3.28)", omega,
                      lambda w: 1.0 / np.maximum(np.abs(lp.S.freqresp(w) * W_s.freqresp(w)), 1e-300))
    return _check("disturbance", "|L| > |W_s| where |W_s| >= 1 (3.30)", omega,
                  _band(W_s, lambda w: lp.L.mag(w) / np.maximum(W_s.mag(w), 1e-300)))


def check_unmodelled(lp: Loop, W_c: TransferFunction, omega=None) -> LoopCheck:
    """Robust stability to unmodelled dynamics: |L W_c| < |1 + L| (3.23), every ω.

    Parameters
    ----------
    lp : Loop
        The loop.
    W_c : TransferFunction
        The multiplicative uncertainty weight of (3.20)–(3.21).
    omega : array_like, optional
        Frequencies to check, rad/s.

    Returns
    -------
    LoopCheck
    """
    omega = default_omega(lp) if omega is None else omega

    def ratio(w):
        Lw = lp.L.freqresp(w)
        return np.abs(1 + Lw) / np.maximum(np.abs(Lw * W_c.freqresp(w)), 1e-300)
    return _check("unmodelled dynamics", "|L W_c| < |1 + L| (3.23)", omega, ratio)


def check_noise(lp: Loop, W_eta: TransferFunction, omega=None, exact: bool = False) -> LoopCheck:
    """Noise attenuation.

    Default: |L| < |W_η|⁻¹ (3.33), the high-frequency form, checked where
    |W_η| ≥ 1 (where the noise has energy, (3.32)). With `exact`:
    |C W_η| < 1 (from 3.31) at every ω.

    Parameters
    ----------
    lp : Loop
        The loop.
    W_eta : TransferFunction
        The noise weight of (3.31)–(3.32).
    omega : array_like, optional
        Frequencies to check, rad/s.
    exact : bool
        Check |C W_η| < 1 instead of (3.33).

    Returns
    -------
    LoopCheck
    """
    omega = default_omega(lp) if omega is None else omega
    if exact:
        return _check("noise", "|C W_eta| < 1 (3.31)", omega,
                      lambda w: 1.0 / np.maximum(np.abs(lp.C.freqresp(w) * W_eta.freqresp(w)), 1e-300))
    return _check("noise", "|L| < 1/|W_eta| where |W_eta| >= 1 (3.33)", omega,
                  _band(W_eta, lambda w: 1.0 / np.maximum(lp.L.mag(w) * W_eta.mag(w), 1e-300)))


def error_response(lp: Loop, omega) -> np.ndarray:
    """Error frequency response e/r at jω (3.11); zero at the reference modes.

    Parameters
    ----------
    lp : Loop
        The loop.
    omega : array_like
        rad/s.

    Returns
    -------
    ndarray
        Complex e/r(jω).
    """
    return lp.E.freqresp(omega)
