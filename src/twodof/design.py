"""2DOF controller design: pole placement (3.6.1), LQR poles (3.6.2) and the
robust zero-error LQR procedure (3.6.3) [Wol95].

The controller is u = (q(s) r − h(s) y) / k(s), (3.3), for a plant
G = c(s)/a(s), deg c < deg a = n, a and c coprime, (3.1)–(3.2).
All polynomials are coefficient arrays, highest power first.

Design choices that reproduce Tables 3.1 and 4.6 to every printed digit, all
defaults here: the extended factorization (3.55); ā = a·p_r (no common modes
assumed, sec. 3.7.1); q̂ of degree n − 1 from the stable LQR observer roots
(3.51), the fastest mode reduced by one order (a complex pair becomes one real
root at its real part); ĥ monic in (3.58).
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, fields
from typing import ClassVar

import numpy as np

from . import poly
from .errors import (AccuracyWarning, DesignError, PlantError, PolynomialError,
                     SingularEquationError, WeightError)

__all__ = [
    "PolynomialController", "Controller2DOF", "DesignData",
    "check_plant", "check_weight", "check_positive", "reference_modes",
    "lqr_factor", "lqr_poles", "observer_factor", "observer_poles",
    "place_2dof", "lqr_2dof", "robust_2dof",
]

#: Identities of the design must hold to this relative residual (scale-free, see
#: :func:`twodof.poly.relative_residual`), else an AccuracyWarning is issued.
IDENTITY_RTOL = 1e-9


def _frozen(a) -> np.ndarray:
    a = np.array(a, dtype=float if np.isrealobj(a) else complex)
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class PolynomialController:
    """A linear controller in the 2DOF structure (3.3): u = (q r − h y) / k.

    1DOF controllers (PD, PID) are the special case q = h. Arrays are
    read-only; the object is immutable.

    Parameters
    ----------
    h, q, k : array_like
        The polynomials h(s), q(s), k(s) of (3.3), highest power first (or of z for a
        digital controller); deg q, deg h ≤ deg k for a proper controller (3.4).
    name : str
        The label in tables and plots.

    Raises
    ------
    PolynomialError
        A polynomial that is empty, not numeric or not finite.
    """

    h: np.ndarray
    q: np.ndarray
    k: np.ndarray
    name: str = "2DOF"

    #: the controller kind (:mod:`twodof.control.kinds`)
    kind: ClassVar[str] = "polynomial"

    def __post_init__(self):
        for f in ("h", "q", "k"):
            object.__setattr__(self, f, _frozen(poly.as_poly(getattr(self, f), f)))

    @property
    def proper(self) -> bool:
        """(3.4): deg q, deg h ≤ deg k."""
        dk = poly.degree(self.k)
        return poly.degree(self.h) <= dk and poly.degree(self.q) <= dk

    @property
    def order(self) -> int:
        """Order of the compensator, deg k (3.6)."""
        return poly.degree(self.k)


@dataclass(frozen=True, eq=False)
class DesignData:
    """Intermediate polynomials and choices of a 2DOF design (3.52)–(3.61).

    Kept on every :class:`Controller2DOF` as ``ctrl.data``; the controller file stores
    them, and loading it checks the design identity with them.

    Parameters
    ----------
    method : {"lqr", "placement", "robust-placement"}
        "lqr": the robust LQR procedure (3.6.3); "placement": (3.38)–(3.43) (3.6.1);
        "robust-placement": given poles with the robust steps (3.57)–(3.59).
    rho, sigma : float or None
        The weights of (3.44) and (3.51); None for a placement.
    reference : str
        "step", "ramp", "sine", "custom" or "none".
    p_r : ndarray
        The reference modes p_r(s) (3.52), monic.
    p_r_bar : ndarray
        The modes not in a: ā = a·p̄_r (3.53).
    a_bar : ndarray
        ā(s) of (3.53).
    delta_F_bar : ndarray
        The desired closed-loop polynomial δ̄F of degree n̄, (3.55) or (3.56).
    q_hat : ndarray
        The observer polynomial q̂, monic, degree n − 1 (3.51).
    k_bar : ndarray
        k̄ of (3.57), monic, degree n − 1.
    q_bar, h_hat : ndarray
        q̄ and ĥ of (3.58).
    delta : ndarray
        δ = a k + c h = δ̄F q̂ (3.5), (3.57).
    poles : {"extended", "separate", "placed"}
        How δ̄F was chosen: (3.55), (3.56) or given.
    a_bar_method : {"product", "lcm"}
        ā = a p_r, or the least common multiple of a and p_r.
    h_hat_choice : {"monic", "minimal"}
        How the free constant of (3.58) was fixed.
    delta_r : ndarray, optional
        δ_r of (3.56).
    w0 : float, optional
        The sine reference's frequency, rad/s.
    residuals : dict
        Identity name -> its relative residual (:func:`twodof.poly.relative_residual`).
    """

    method: str                    #: "lqr" (3.6.3), "placement" (3.6.1) or "robust-placement"
    rho: float | None              #: output-error weight of (3.44)
    sigma: float | None            #: observer weight of (3.51)
    reference: str                 #: "step", "ramp", "sine", "custom" or "none"
    p_r: np.ndarray                #: reference modes (3.52)
    p_r_bar: np.ndarray            #: modes not in a: ā = a·p̄_r (3.53)
    a_bar: np.ndarray              #: ā (3.53)
    delta_F_bar: np.ndarray        #: desired closed-loop polynomial δ̄F, degree n̄ (3.55)/(3.56)
    q_hat: np.ndarray              #: observer polynomial q̂, monic, degree n − 1
    k_bar: np.ndarray              #: k̄ of (3.57), monic, degree n − 1
    q_bar: np.ndarray              #: q̄ of (3.58)
    h_hat: np.ndarray              #: ĥ of (3.58)
    delta: np.ndarray              #: δ = a k + c h = δ̄F q̂ (3.5)
    poles: str                     #: "extended" (3.55), "separate" (3.56) or "placed"
    a_bar_method: str              #: "product" (ā = a p_r) or "lcm"
    h_hat_choice: str              #: "monic" or "minimal"
    delta_r: np.ndarray | None = None    #: δ_r of (3.56)
    w0: float | None = None              #: sine reference frequency, rad/s
    residuals: dict = field(default_factory=dict)  #: identity -> relative residual

    def __post_init__(self):
        for f in fields(self):
            v = getattr(self, f.name)
            if isinstance(v, np.ndarray):
                object.__setattr__(self, f.name, _frozen(v))


@dataclass(frozen=True, eq=False)
class Controller2DOF(PolynomialController):
    """A designed 2DOF controller with its plant and design data.

    Made by :func:`lqr_2dof`, :func:`place_2dof` and :func:`robust_2dof`; immutable.

    Parameters
    ----------
    h, q, k : ndarray
        Controller polynomials of (3.3), (3.59), highest power first.
    name : str
        The label in tables and plots.
    num, den : ndarray
        Plant c(s), a(s) the design used (den normalized to a positive
        leading coefficient).
    closed_loop_poles : ndarray
        Roots of δ̄F, the poles of T = c q̄ / δ̄F (3.61), rad/s.
    observer_poles : ndarray
        Roots of q̂, cancelled in T, present in S and C, rad/s.
    data : DesignData
        The intermediate polynomials and choices.

    See Also
    --------
    twodof.analysis.loop : the closed loop of this controller and its plant.
    twodof.ctrlfile.save_controller : write it to a controller file.
    """

    num: np.ndarray = None
    den: np.ndarray = None
    closed_loop_poles: np.ndarray = None
    observer_poles: np.ndarray = None
    data: DesignData = None

    kind: ClassVar[str] = "2dof"

    def __post_init__(self):
        super().__post_init__()
        for f in ("num", "den", "closed_loop_poles", "observer_poles"):
            object.__setattr__(self, f, _frozen(getattr(self, f)))

    @property
    def plant(self) -> tuple[np.ndarray, np.ndarray]:
        """(c, a) of the design plant."""
        return self.num, self.den

    def __repr__(self) -> str:
        return (f"Controller2DOF(h={self.h.tolist()}, q={self.q.tolist()}, k={self.k.tolist()}, "
                f"method={self.data.method!r})")


# --------------------------------------------------------------------------- input checks

def check_plant(num, den) -> tuple[np.ndarray, np.ndarray]:
    """Validate a plant c/a against (3.2): strictly proper and coprime.

    Parameters
    ----------
    num, den : array_like
        c(s) and a(s), highest power first.

    Returns
    -------
    c, a : ndarray
        The plant with a normalized to a positive leading coefficient (both
        polynomials multiplied by −1 if needed: the transfer function is unchanged).

    Raises
    ------
    PlantError
        deg c ≥ deg a, or c and a share a root.
    PolynomialError
        Empty, non-numeric or non-finite coefficients.

    Examples
    --------
    >>> from twodof.design import check_plant
    >>> c, a = check_plant([1], [-1, 0, 0])       # -1/(-s^2) is 1/s^2, a made positive
    >>> print(c, a[0])
    [-1.] 1.0
    """
    c = poly.as_poly(num, "plant numerator")
    a = poly.as_poly(den, "plant denominator")
    if poly.degree(c) >= poly.degree(a):
        raise PlantError(f"improper plant: deg num = {poly.degree(c)} must be < deg den = "
                         f"{poly.degree(a)} (3.2)")
    if not poly.are_coprime(a, c):
        g = poly.gcd(a, c)
        raise PlantError(f"plant numerator and denominator are not coprime: common factor "
                         f"{poly.to_text(poly.trim(g), digits=6)} (3.2)")
    if a[0] < 0:
        a, c = -a, -c
    return c, a


def check_positive(value, name: str, error=DesignError, unit: str = "") -> float:
    """`value` as a float, or `error` naming it unless it is a finite number > 0.

    Parameters
    ----------
    value : object
        What was given.
    name : str
        Its name in the message.
    error : type
        The exception class raised (a :class:`~twodof.errors.TwoDOFError`).
    unit : str
        The unit shown in the message, e.g. "s".

    Returns
    -------
    float

    Raises
    ------
    TwoDOFError
        Of class `error`: `value` is not a finite real number > 0 (a bool is not a number).
    """
    try:
        v = float(value)
    except (TypeError, ValueError) as e:
        raise error(f"{name} must be a number{unit}, got {value!r}") from e
    if not math.isfinite(v) or v <= 0:
        raise error(f"{name} must be finite and > 0{unit}, got {value!r}")
    return v


def check_weight(value, name: str) -> float:
    """A weight ρ or σ must be a finite number > 0 (3.47).

    Parameters
    ----------
    value : float
        The weight.
    name : str
        "rho" or "sigma", for the message.

    Returns
    -------
    float

    Raises
    ------
    WeightError
        The weight is not a finite number > 0.
    """
    return check_positive(value, name, WeightError)


def reference_modes(reference="step", w0: float | None = None) -> tuple[np.ndarray, str]:
    """Reference modes p_r(s) of (3.52): step s, ramp s², sine s² + ω0².

    Parameters
    ----------
    reference : {"step", "ramp", "sine"} or array_like
        A named reference, or explicit coefficients of a polynomial whose roots lie on the
        imaginary axis (made monic).
    w0 : float, optional
        The sine's frequency ω0, rad/s (required for "sine").

    Returns
    -------
    p_r : ndarray
        Monic, highest power first.
    label : str
        "step", "ramp", "sine" or "custom".

    Raises
    ------
    DesignError
        An unknown name, a sine without w0, or modes off the imaginary axis.

    Examples
    --------
    >>> from twodof.design import reference_modes
    >>> reference_modes("sine", w0=2.0)
    (array([1., 0., 4.]), 'sine')
    """
    if isinstance(reference, str):
        ref = reference.lower()
        if ref == "step":
            return np.array([1.0, 0.0]), "step"
        if ref == "ramp":
            return np.array([1.0, 0.0, 0.0]), "ramp"
        if ref in ("sine", "sinusoid"):
            if w0 is None:
                raise DesignError("a sine reference needs its frequency w0 (rad/s)")
            w = check_weight(w0, "w0")
            return np.array([1.0, 0.0, w * w]), "sine"
        raise DesignError(f"unknown reference {reference!r}: expected step, ramp, sine or "
                          "an array of modes p_r")
    p_r = poly.monic(poly.as_poly(reference, "reference modes p_r"))
    if poly.degree(p_r) < 1:
        raise DesignError("reference modes p_r must have degree >= 1")
    r = poly.roots(p_r)
    if np.any(np.abs(r.real) > 1e-9 * np.maximum(np.abs(r), 1.0)):
        raise DesignError(f"reference modes must lie on the imaginary axis (3.52), got roots "
                          f"{np.round(r, 6).tolist()}")
    return p_r, "custom"


def _check_roots(r, name: str, count: int | None = None) -> np.ndarray:
    try:
        r = np.atleast_1d(np.asarray(r, dtype=complex))
    except (TypeError, ValueError):
        raise DesignError(f"{name}: roots must be numbers, got {r!r}") from None
    if r.ndim != 1:
        raise DesignError(f"{name}: roots must be a flat list of numbers")
    if not np.all(np.isfinite(r)):
        raise DesignError(f"{name}: roots must be finite")
    if count is not None and r.size != count:
        raise DesignError(f"{name}: expected {count} roots, got {r.size}")
    if np.any(r.real >= 0):
        raise DesignError(f"{name}: all roots must be in the open left half plane, got "
                          f"{np.round(r, 6).tolist()}")
    try:
        poly.from_roots(r)
    except PolynomialError as e:
        raise DesignError(f"{name}: {e}") from e
    return r


# --------------------------------------------------------------------------- LQR poles

def lqr_factor(num, den, rho) -> np.ndarray:
    """Stable spectral factor δF* of a a* + ρ c c*, (3.47)–(3.50).

    Its roots are the closed-loop poles of the LQR minimizing
    ∫ ρ (y − r)² + u² dt (3.44). Leading coefficient = that of a.

    Parameters
    ----------
    num, den : array_like
        The plant c(s), a(s) (checked by :func:`check_plant`).
    rho : float
        The output-error weight ρ > 0 of (3.44).

    Returns
    -------
    ndarray
        δF*(s), degree n = deg a.

    Raises
    ------
    PlantError, WeightError
        A plant or weight that :func:`check_plant` or :func:`check_weight` refuses.

    References
    ----------
    Bisso (1999), (3.47)–(3.50); Anderson and Moore (1989).
    """
    c, a = check_plant(num, den)
    rho = check_weight(rho, "rho")
    return poly.spectral_factor(poly.add(poly.mul(a, poly.mirror(a)),
                                         rho * poly.mul(c, poly.mirror(c))))


def lqr_poles(num, den, rho) -> np.ndarray:
    """LQR optimal closed-loop poles, the n stable roots of (3.49)–(3.50).

    Parameters
    ----------
    num, den : array_like
        The plant c(s), a(s).
    rho : float
        The output-error weight ρ > 0 of (3.44).

    Returns
    -------
    ndarray
        n complex roots, rad/s.

    Raises
    ------
    PlantError, WeightError
        A bad plant or weight.

    Examples
    --------
    >>> import numpy as np
    >>> from twodof.design import lqr_poles
    >>> np.round(lqr_poles([1], [1, 0, 0], rho=1e4), 4)     # 1/s^2: 10 (-1 ± j)/sqrt(2)
    array([-7.0711+7.0711j, -7.0711-7.0711j])
    """
    return poly.roots(lqr_factor(num, den, rho))


def observer_factor(num, den, sigma) -> np.ndarray:
    """Stable spectral factor δH* of a a* + σ c c*, (3.51).

    Parameters
    ----------
    num, den : array_like
        The plant c(s), a(s).
    sigma : float
        The observer weight σ > 0 of (3.51).

    Returns
    -------
    ndarray
        δH*(s), degree n.

    Raises
    ------
    PlantError, WeightError
        A bad plant or weight.
    """
    c, a = check_plant(num, den)
    sigma = check_weight(sigma, "sigma")
    return poly.spectral_factor(poly.add(poly.mul(a, poly.mirror(a)),
                                         sigma * poly.mul(c, poly.mirror(c))))


def observer_poles(num, den, sigma, reduced: bool = False) -> np.ndarray:
    """LQR optimal observer poles, roots of δH* (3.51).

    With `reduced`, the n − 1 poles of a reduced-order observer, chosen by
    :func:`twodof.poly.real_part_reduction`.

    Parameters
    ----------
    num, den : array_like
        The plant c(s), a(s).
    sigma : float
        The observer weight σ > 0.
    reduced : bool
        n − 1 poles (the fastest mode reduced by one order) instead of n.

    Returns
    -------
    ndarray
        The poles, rad/s.

    Raises
    ------
    PlantError, WeightError
        A bad plant or weight.
    """
    r = poly.roots(observer_factor(num, den, sigma))
    return poly.real_part_reduction(r) if reduced else r


# --------------------------------------------------------------------------- designs

def _identity_check(name: str, lhs, rhs, residuals: dict, terms=()):
    """Backward-error check: |lhs − rhs| relative to the largest of rhs and the
    terms summed in lhs (frequency-scaled, see poly.relative_residual), so that
    rounding of large cancelling terms is not mistaken for a wrong solution."""
    w0 = poly.natural_frequency(rhs)
    n = max([np.size(rhs), np.size(lhs)] + [np.size(t) for t in terms])
    size = max(np.max(np.abs(poly.scale(poly.pad(t, n), w0))) for t in (rhs, *terms))
    diff = np.max(np.abs(poly.scale(poly.pad(poly.sub(lhs, rhs), n), w0)))
    res = float(diff / size)
    residuals[name] = res
    if res > IDENTITY_RTOL:
        warnings.warn(f"design identity {name} holds only to {res:.1e} (> {IDENTITY_RTOL:.0e})",
                      AccuracyWarning, stacklevel=3)


def _a_bar(a, c, p_r, method: str):
    """ā and p̄_r of (3.53), with the coprimeness of c and ā that step 2 assumes."""
    if method == "product":
        ab, p_r_bar = poly.mul(a, p_r), p_r.copy()
    elif method == "lcm":
        g = poly.gcd(a, p_r)
        p_r_bar = poly.monic(poly.divide(p_r, g) if poly.degree(g) > 0 else p_r.copy())
        ab = poly.mul(a, p_r_bar)
    else:
        raise DesignError(f"a_bar must be 'product' (a p_r) or 'lcm', got {method!r}")
    if not poly.are_coprime(ab, c):
        raise DesignError("c(s) has a zero at a reference mode: c and a_bar are not coprime, "
                          "zero steady-state error is impossible (step 2 of 3.6.3)")
    return ab, p_r_bar


def robust_2dof(num, den, p_r, delta_F_bar, q_hat, *, a_bar: str = "product",
                h_hat: str = "monic", _meta: dict | None = None) -> Controller2DOF:
    """Steps 3–5 of the robust zero-error procedure, (3.57)–(3.59).

    Given the reference modes `p_r`, the desired closed-loop polynomial
    δ̄F (degree n̄ = n + deg p̄_r, any stable polynomial: (3.55), (3.56) or
    placed by hand) and the monic observer polynomial q̂ (degree n − 1):

    3. solve ā k̄ + c h = δ̄F q̂ (3.57), k̄ monic of degree n − 1, h of degree n̄ − 1;
    4. solve q̂ q̄ + p_r ĥ = h (3.58); the solution is not unique, one free
       constant is fixed by ĥ monic (``h_hat="monic"``, reproduces the tables)
       or by q̄ of least degree (``h_hat="minimal"``);
    5. k = p̄_r k̄, q = q̂ q̄ (3.59).

    Then h − q = p_r ĥ and a k = ā k̄ contain the modes of p_r (3.60), so the
    steady-state error is zero for any plant the loop keeps stable.

    Parameters
    ----------
    num, den : array_like
        The plant c(s), a(s).
    p_r : array_like
        The reference modes (3.52), e.g. from :func:`reference_modes`.
    delta_F_bar : array_like
        δ̄F, stable, of degree n̄.
    q_hat : array_like
        q̂, monic, stable, of degree n − 1.
    a_bar : {"product", "lcm"}
        ā = a p_r, or the least common multiple of a and p_r (3.53).
    h_hat : {"monic", "minimal"}
        How the free constant of (3.58) is fixed.

    Returns
    -------
    Controller2DOF

    Raises
    ------
    PlantError
        A plant :func:`check_plant` refuses, or c and ā not coprime.
    DesignError
        Polynomials of the wrong degree, or unstable.

    References
    ----------
    Bisso (1999), sec. 3.6.3, (3.57)–(3.61); Wolovich (1995).
    """
    meta = dict(_meta or {})
    c, a = check_plant(num, den)
    n = poly.degree(a)
    p_r = poly.monic(poly.as_poly(p_r, "p_r"))
    r = poly.degree(p_r)
    if r < 1:
        raise DesignError("robust design needs reference modes p_r of degree >= 1")
    if h_hat not in ("monic", "minimal"):
        raise DesignError(f"h_hat must be 'monic' or 'minimal', got {h_hat!r}")
    ab, p_r_bar = _a_bar(a, c, p_r, a_bar)
    n_bar = poly.degree(ab)
    r_bar = poly.degree(p_r_bar)
    dFb = poly.as_poly(delta_F_bar, "delta_F_bar")
    if poly.degree(dFb) != n_bar:
        raise DesignError(f"delta_F_bar must have degree n_bar = {n_bar}, got {poly.degree(dFb)}")
    # leading coefficient of a k + c h is that of a (k monic, deg c h < deg a k)
    dFb = dFb * (ab[0] / dFb[0])
    qh = poly.as_poly(q_hat, "q_hat")
    if poly.degree(qh) != n - 1:
        raise DesignError(f"q_hat must have degree n - 1 = {n - 1}, got {poly.degree(qh)}")
    qh = poly.monic(qh)
    residuals: dict = {}

    target = poly.mul(dFb, qh)
    k_bar, h = poly.diophantine(ab, c, target, n - 1, n_bar - 1, monic_x=True)
    _identity_check("(3.57) a_bar k_bar + c h = delta_F_bar q_hat",
                    poly.add(poly.mul(ab, k_bar), poly.mul(c, h)), target, residuals,
                    terms=(poly.mul(ab, k_bar), poly.mul(c, h)))

    # (3.58) q̂ q̄ + p_r ĥ = h has one free constant when r̄ = r: fixed by ĥ monic
    # (square system in ĥ monic of degree n − 1 and q̄ of degree r), or by q̄ of
    # least degree r − 1. With r̄ < r (lcm) only the least-degree q̄ can be proper.
    if r_bar == r and h_hat == "monic":
        h_hat_p, q_bar = poly.diophantine(p_r, qh, h, n - 1, r, monic_x=True)
    else:
        deg_hh = max(n_bar - 1, n + r - 2) - r
        q_bar, h_hat_p = poly.diophantine(qh, p_r, h, r - 1, max(deg_hh, 0))
        q_bar, h_hat_p = poly.trim(q_bar), poly.trim(h_hat_p)
        if poly.degree(q_bar) > r_bar:
            raise DesignError(
                f"improper controller: with a_bar='lcm' q_bar needs degree {poly.degree(q_bar)} "
                f"> r_bar = {r_bar}; use a_bar='product'")
    _identity_check("(3.58) q_hat q_bar + p_r h_hat = h",
                    poly.add(poly.mul(qh, q_bar), poly.mul(p_r, h_hat_p)), h, residuals,
                    terms=(poly.mul(qh, q_bar), poly.mul(p_r, h_hat_p)))
    k = poly.mul(p_r_bar, k_bar)
    q = poly.mul(qh, q_bar)
    delta = poly.add(poly.mul(a, k), poly.mul(c, h))
    _identity_check("(3.5) a k + c h = delta_F_bar q_hat", delta, target, residuals,
                    terms=(poly.mul(a, k), poly.mul(c, h)))
    if poly.degree(q) > poly.degree(k) or poly.degree(h) > poly.degree(k):
        raise DesignError("improper controller: deg q or deg h exceeds deg k (3.4)")
    data = DesignData(
        method=meta.pop("method", "robust-placement"), rho=meta.pop("rho", None),
        sigma=meta.pop("sigma", None), reference=meta.pop("reference", "custom"),
        p_r=p_r, p_r_bar=p_r_bar, a_bar=ab, delta_F_bar=dFb, q_hat=qh, k_bar=k_bar,
        q_bar=poly.trim(q_bar), h_hat=poly.trim(h_hat_p), delta=delta,
        poles=meta.pop("poles", "placed"), a_bar_method=a_bar, h_hat_choice=h_hat,
        delta_r=meta.pop("delta_r", None), w0=meta.pop("w0", None), residuals=residuals)
    return Controller2DOF(h=poly.trim(h), q=poly.trim(q), k=k, name="2DOF", num=c, den=a,
                          closed_loop_poles=poly.roots(dFb), observer_poles=poly.roots(qh),
                          data=data)


def lqr_2dof(num, den, rho, sigma, reference="step", w0: float | None = None, *,
             a_bar: str = "product", poles: str = "extended", delta_r=None,
             observer_roots=None, h_hat: str = "monic") -> Controller2DOF:
    """Robust zero-error LQR 2DOF design, (3.52)–(3.61) [Wol95].

    Parameters
    ----------
    num, den : array_like
        Plant c(s), a(s), highest power first; deg c < deg a, coprime.
    rho : float
        Output-error weight ρ > 0 of (3.44); sets the closed-loop poles.
    sigma : float
        Observer weight σ > 0 of (3.51); sets the observer poles (loop shape).
    reference : {"step", "ramp", "sine"} or array_like
        Reference modes p_r: s, s², s² + w0², or explicit coefficients.
    w0 : float, optional
        Sine reference frequency, rad/s.
    a_bar : {"product", "lcm"}
        ā = a·p_r (the dissertation's designs) or the least common multiple
        of a and p_r (3.53).
    poles : {"extended", "separate"}
        δ̄F from the extended factorization (3.55) of ā ā* + ρ c c*, or
        δ̄F = δF·δ_r (3.56) with δF from a a* + ρ c c* and `delta_r` given.
    delta_r : array_like, optional
        Stable polynomial δ_r of degree deg p̄_r for ``poles="separate"``
        (chapter 5 uses s + 10).
    observer_roots : array_like, optional
        n − 1 stable observer roots instead of those from σ.
    h_hat : {"monic", "minimal"}
        How the free constant of (3.58) is fixed.

    Returns
    -------
    Controller2DOF

    Raises
    ------
    PlantError
        An improper plant, or c and a (or c and ā) not coprime.
    WeightError
        ρ or σ not a finite number > 0.
    DesignError
        An unknown option, a sine without w0, ``delta_r`` with ``poles="extended"``,
        or observer roots that are not n − 1 stable values.

    See Also
    --------
    twodof.analysis.loop : the loop it closes, with ‖S‖∞ and the margins.
    twodof.control.digitize.discretize : its digital form (Table B.1).

    References
    ----------
    Bisso (1999), sec. 3.6.3, (3.52)–(3.61), Table 3.1; Wolovich (1995).

    Examples
    --------
    Table 3.1, the double integrator with ρ = 1e11, σ = 1e4:

    >>> import numpy as np, twodof
    >>> ctrl = twodof.lqr_2dof([1], [1, 0, 0], rho=1e11, sigma=1e4)
    >>> np.round(ctrl.h, 2)
    array([  10246.67,  381869.74, 2236067.98])
    >>> np.round(ctrl.k, 4)
    array([  1.    , 143.3295,   0.    ])
    """
    c, a = check_plant(num, den)
    rho = check_weight(rho, "rho")
    sigma = check_weight(sigma, "sigma")
    n = poly.degree(a)
    p_r, label = reference_modes(reference, w0)
    ab, p_r_bar = _a_bar(a, c, p_r, a_bar)
    dFb, d_r = _closed_loop_factor(c, a, ab, p_r_bar, rho, poles, delta_r)
    if observer_roots is None:
        obs = poly.real_part_reduction(observer_poles(c, a, sigma)) if n > 1 else np.zeros(0)
    else:
        obs = _check_roots(observer_roots, "observer_roots", n - 1)
    q_hat = poly.from_roots(obs)
    try:
        return robust_2dof(c, a, p_r, dFb, q_hat, a_bar=a_bar, h_hat=h_hat,
                           _meta=dict(method="lqr", rho=rho,
                                      sigma=sigma if observer_roots is None else None,
                                      reference=label,
                                      poles=poles, delta_r=d_r,
                                      w0=None if w0 is None else float(w0)))
    except SingularEquationError:
        # c and a_bar were checked coprime above, so the equations have a unique exact
        # solution: a singular matrix here is the scaling of the data, not the plant
        wn = poly.natural_frequency(dFb)
        raise DesignError(
            f"the design equations (3.57)-(3.59) are singular in double precision: the "
            f"closed-loop poles would be near {wn:.3g} rad/s (rho = {rho:g} times "
            f"|c|^2 = {float(c[-1]) ** 2:.3g}); the plant is coprime, so rescale its gain "
            "or rho") from None


def _closed_loop_factor(c, a, ab, p_r_bar, rho, poles, delta_r):
    """(δ̄F, δ_r): the closed-loop polynomial from the extended factorization (3.55) of
    ā ā* + ρ c c*, or δF δ_r (3.56) with δF from a a* + ρ c c* and δ_r given."""
    if poles == "extended" and delta_r is not None:
        raise DesignError("delta_r is used only with poles='separate' (3.56); the extended "
                          "factorization (3.55) sets every pole")
    if poles == "extended":
        dFb = poly.spectral_factor(poly.add(poly.mul(ab, poly.mirror(ab)),
                                            rho * poly.mul(c, poly.mirror(c))))
        d_r = None
    elif poles == "separate":
        if delta_r is None:
            raise DesignError("poles='separate' (3.56) needs delta_r, a stable polynomial of "
                              f"degree {poly.degree(p_r_bar)}")
        d_r = poly.as_poly(delta_r, "delta_r")
        if poly.degree(d_r) != poly.degree(p_r_bar):
            raise DesignError(f"delta_r must have degree {poly.degree(p_r_bar)}, got "
                              f"{poly.degree(d_r)}")
        _check_roots(poly.roots(d_r), "delta_r")
        dFb = poly.mul(lqr_factor(c, a, rho), poly.monic(d_r))
    else:
        raise DesignError(f"poles must be 'extended' (3.55) or 'separate' (3.56), got {poles!r}")
    return dFb, d_r


def place_2dof(num, den, poles, observer_roots, alpha: float | None = None, *,
               reference=None, w0: float | None = None, a_bar: str = "product",
               h_hat: str = "monic") -> Controller2DOF:
    """2DOF pole placement, (3.38)–(3.43), or its robust form with given poles.

    Without `reference`: `poles` are the n desired closed-loop poles (roots of
    δ̂), `observer_roots` the n − 1 roots of q̂; solves a k + c h = δ̂ q̂ (3.41)
    with k monic, and q = α q̂ (3.42), so T = α c / δ̂ (3.43). `alpha` defaults
    to δ̂(0)/c(0), unit DC gain. This design has no robust zero error.

    With `reference` (as in :func:`lqr_2dof`): `poles` are the n̄ roots of
    δ̄F and the robust procedure (3.57)–(3.59) is applied.

    Parameters
    ----------
    num, den : array_like
        The plant c(s), a(s).
    poles : array_like
        The desired closed-loop poles, rad/s (n of them, or n̄ with `reference`).
    observer_roots : array_like
        The n − 1 stable roots of q̂, rad/s.
    alpha : float, optional
        The gain α of (3.42) (without `reference`).
    reference : {"step", "ramp", "sine"} or array_like, optional
        Reference modes for the robust form.
    w0 : float, optional
        A sine reference's frequency, rad/s.
    a_bar : {"product", "lcm"}
        ā of (3.53), for the robust form.
    h_hat : {"monic", "minimal"}
        The free constant of (3.58), for the robust form.

    Returns
    -------
    Controller2DOF

    Raises
    ------
    PlantError
        A bad plant.
    DesignError
        Wrong number of poles, unstable poles, or complex poles without their conjugates.

    References
    ----------
    Bisso (1999), sec. 3.6.1, (3.38)–(3.43).
    """
    c, a = check_plant(num, den)
    n = poly.degree(a)
    obs = _check_roots(observer_roots, "observer_roots", n - 1) if n > 1 else np.zeros(0)
    q_hat = poly.from_roots(obs)
    if reference is not None:
        p_r, label = reference_modes(reference, w0)
        n_bar = poly.degree(_a_bar(a, c, p_r, a_bar)[0])
        r = _check_roots(poles, "poles", n_bar)
        return robust_2dof(c, a, p_r, poly.from_roots(r), q_hat, a_bar=a_bar, h_hat=h_hat,
                           _meta=dict(method="robust-placement", reference=label,
                                      w0=None if w0 is None else float(w0)))
    r = _check_roots(poles, "poles", n)
    d_hat = a[0] * poly.from_roots(r)
    residuals: dict = {}
    target = poly.mul(d_hat, q_hat)
    k, h = poly.diophantine(a, c, target, n - 1, n - 1, monic_x=True)
    _identity_check("(3.41) a k + c h = delta_hat q_hat",
                    poly.add(poly.mul(a, k), poly.mul(c, h)), target, residuals,
                    terms=(poly.mul(a, k), poly.mul(c, h)))
    if alpha is None:
        if c[-1] == 0:
            raise DesignError("alpha = delta_hat(0)/c(0) is undefined: c(0) = 0; give alpha")
        alpha = d_hat[-1] / c[-1]
    q = float(alpha) * q_hat
    delta = poly.add(poly.mul(a, k), poly.mul(c, h))
    data = DesignData(method="placement", rho=None, sigma=None, reference="none",
                      p_r=np.ones(1), p_r_bar=np.ones(1), a_bar=a, delta_F_bar=d_hat,
                      q_hat=q_hat, k_bar=k, q_bar=np.array([float(alpha)]), h_hat=np.zeros(1),
                      delta=delta, poles="placed", a_bar_method="product", h_hat_choice="-",
                      residuals=residuals)
    return Controller2DOF(h=poly.trim(h), q=q, k=k, name="2DOF", num=c, den=a,
                          closed_loop_poles=poly.roots(d_hat), observer_poles=poly.roots(q_hat),
                          data=data)
