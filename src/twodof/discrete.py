"""Digital equivalents of analog controllers, appendix B, Table B.1.

Methods (Table B.1): "impulse" invariant C(z) = T Z[C(s)]; "zoh" (step
invariant) C(z) = (1 − z⁻¹) Z[C(s)/s]; "forward" difference s = (z − 1)/T;
"backward" difference s = (z − 1)/(T z); "tustin" (trapezoidal)
s = (2/T)(z − 1)/(z + 1), with optional prewarping at ω_p; "matched"
pole–zero mapping z = e^{sT}.

The three substitution methods are done here as polynomial substitution,
multiplied through by (T(z + 1))^m, (T z)^m or T^m for m the largest degree,
so a 2DOF controller keeps one common denominator k(z) and the coefficients
come out in the unnormalized form of (B.2) that Table 4.7 prints. "zoh" and
"impulse" call scipy.signal.cont2discrete (the impulse method adds the direct
term D, which scipy refuses); "matched" is written here because
python-control's version matches the DC gain, undefined for the integrators
every zero-error 2DOF controller has: this one matches the gain after
removing the poles and zeros at s = 0 and maps zeros at infinity to z = −1.

Polynomials in z are highest power first.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import poly
from .design import check_positive
from .errors import DesignError
from .tf import TransferFunction

__all__ = ["METHODS", "DIGITAL_METHODS", "c2d", "DiscreteTF", "discretize_tf", "pd_b4",
           "pid_b6", "polynomial_digital", "provenance", "loop_is_stable", "check_T"]

#: the methods of Table B.1, in its order (names as the functions here take them)
METHODS = ("impulse", "zoh", "forward", "backward", "tustin", "matched")
_ALIASES = {"step": "zoh", "step-invariant": "zoh", "impulse-invariant": "impulse",
            "euler": "forward", "forward_diff": "forward", "backward_diff": "backward",
            "bilinear": "tustin", "trapezoidal": "tustin", "pole-zero": "matched",
            "matched-pz": "matched"}


def _method(method: str) -> str:
    m = _ALIASES.get(str(method).lower(), str(method).lower())
    if m not in METHODS:
        raise DesignError(f"unknown discretization method {method!r}; expected one of "
                          f"{', '.join(METHODS)}")
    return m


#: the longest sampling period accepted, s
T_MAX = 1e6


def check_T(T) -> float:
    """A sampling period T (s): finite, > 0, at most :data:`T_MAX`.

    Parameters
    ----------
    T : float
        The sampling period, s.

    Returns
    -------
    float
        `T` as a float.

    Raises
    ------
    DesignError
        `T` is not a finite number > 0 (a bool is not one), or is longer than
        :data:`T_MAX`.
    """
    T = check_positive(T, "sampling period T", DesignError, " (s)")
    if T > T_MAX:
        raise DesignError(f"sampling period T = {T:g} s is longer than {T_MAX:g} s")
    return T


def _substitute(p, m, num_s, den_s):
    """Σ p_i s^i with s = num_s/den_s, times den_s^m (m ≥ deg p)."""
    p = poly.trim(p)
    d = p.size - 1
    out = np.zeros(1)
    for i, c in enumerate(p):
        power = d - i
        term = c * poly.mul(*([num_s] * power), *([den_s] * (m - power)))
        out = poly.add(out, term)
    return poly.pad(out, m + 1)


def _substitution(method, T, prewarp):
    """(num_s, den_s) with s = num_s(z)/den_s(z), scaled so den_s carries the T of (B.2)."""
    if method == "forward":
        return np.array([1.0, -1.0]), np.array([T])
    if method == "backward":
        return np.array([1.0, -1.0]), np.array([T, 0.0])
    if prewarp is not None:
        prewarp = check_positive(prewarp, "prewarp frequency", DesignError, " (rad/s)")
        if prewarp >= math.pi / T:
            raise DesignError(f"prewarp frequency {prewarp:g} rad/s must be below the Nyquist "
                              f"frequency pi/T = {math.pi / T:g} rad/s")
    c = 2.0 / T if prewarp is None else prewarp / math.tan(prewarp * T / 2)
    # s = c (z - 1)/(z + 1) = 2 (z - 1) / ((2/c)(z + 1)); 2/c = T without prewarping
    return np.array([2.0, -2.0]), (2.0 / c) * np.array([1.0, 1.0])


def _matched(num, den, T):
    z_s, p_s = poly.roots(num), poly.roots(den)
    k0 = int(np.sum(np.abs(z_s) < 1e-12)) - int(np.sum(np.abs(p_s) < 1e-12))
    zf, pf = z_s[np.abs(z_s) >= 1e-12], p_s[np.abs(p_s) >= 1e-12]
    zz = np.exp(z_s * T)
    pz = np.exp(p_s * T)
    n_inf = p_s.size - z_s.size
    zz = np.concatenate([zz, -np.ones(max(n_inf, 0))])
    numz, denz = poly.from_roots(zz), poly.from_roots(pz)
    # gain: G(s)/s^k0 at s -> 0 equals G(z)/((z-1)/T)^k0 at z -> 1
    gs = num[0] / den[0] * np.prod(-zf) / np.prod(-pf)
    zz_f = np.exp(zf * T)
    pz_f = np.exp(pf * T)
    gz = np.prod(1 - zz_f) / np.prod(1 - pz_f) * 2.0 ** max(n_inf, 0) * T ** k0
    K = float(np.real(gs / gz))
    return K * numz, denz


def c2d(num, den, T, method: str = "tustin", prewarp: float | None = None):
    """Discretize C(s) = num/den by a method of Table B.1; returns (num_z, den_z).

    The substitution methods ("forward", "backward", "tustin") also accept an
    improper C(s), such as a PD's Kp + Kd s; the others need a proper one.
    `prewarp` (rad/s) applies to Tustin.

    Parameters
    ----------
    num, den : array_like
        C(s)'s numerator and denominator, highest power first.
    T : float
        Sampling period, s.
    method : str
        A method of Table B.1 (:data:`METHODS`) or an alias: "step",
        "step-invariant" (zoh), "impulse-invariant", "euler", "forward_diff",
        "backward_diff", "bilinear", "trapezoidal" (tustin), "pole-zero", "matched-pz";
        case-insensitive.
    prewarp : float, optional
        Tustin only: the frequency ω_p, rad/s, below the Nyquist frequency π/T, at
        which the digital frequency response equals the analog one.

    Returns
    -------
    num_z, den_z : ndarray
        C(z)'s numerator and denominator, powers of z highest first. The
        substitution methods multiply through by (T(z + 1))^m, (T z)^m or T^m (m the
        larger degree of num and den): the unnormalized form of (B.2), both with m + 1
        coefficients. "zoh", "impulse" and "matched" give a monic den_z.

    Raises
    ------
    DesignError
        `T` (:func:`check_T`), an unknown method, `prewarp` with a method other than
        tustin, a `prewarp` that is not a number > 0 below π/T, or an improper C(s) for
        "impulse", "zoh" or "matched".
    PolynomialError
        `den` is not a polynomial (empty, not finite, zero).

    References
    ----------
    Bisso (1999), Table B.1, (B.1)–(B.2); Åström and Wittenmark (1984), Chen (1993),
    the sources of Table B.1.
    """
    T = check_T(T)
    method = _method(method)
    num, den = poly.trim(np.asarray(num, float)), poly.as_poly(den, "denominator")
    if prewarp is not None and method != "tustin":
        raise DesignError("prewarp applies to the tustin method only")
    if method in ("forward", "backward", "tustin"):
        m = max(num.size, den.size) - 1
        ns, ds = _substitution(method, T, prewarp)
        return _substitute(num, m, ns, ds), _substitute(den, m, ns, ds)
    if num.size > den.size:
        raise DesignError(f"method {method!r} needs a proper transfer function")
    if method == "matched":
        return _matched(num, den, T)
    from scipy import signal    # ~0.6 s (it imports scipy.stats): the zoh and impulse
    #                             methods alone need it, not a simulate call's import
    if method == "zoh":
        nz, dz, _ = signal.cont2discrete((num, den), T, method="zoh")
        return poly.trim(nz[0]), dz
    # impulse invariant: T Z[C_sp(s)] plus the direct term D
    D = num[0] / den[0] if num.size == den.size else 0.0
    sp = poly.sub(num, D * den) if D else num
    if not np.any(sp):
        return np.array([D]), np.ones(1)
    nz, dz, _ = signal.cont2discrete((sp, den), T, method="impulse")
    return poly.add(poly.trim(nz[0]), D * dz), dz


@dataclass(frozen=True, eq=False)
class DiscreteTF:
    """num(z)/den(z) with sampling period T (s).

    Made by :func:`discretize_tf`; the fields are not checked here.

    Attributes
    ----------
    num, den : ndarray
        Numerator and denominator in z, highest power first.
    T : float
        Sampling period, s.
    """

    num: np.ndarray
    den: np.ndarray
    T: float

    def freqresp(self, omega) -> np.ndarray:
        """C(e^{jωT}) for ω in rad/s.

        Parameters
        ----------
        omega : array_like
            Frequencies, rad/s.

        Returns
        -------
        ndarray
            Complex values, of the shape of `omega`.
        """
        z = np.exp(1j * np.asarray(omega, float) * self.T)
        return np.polyval(self.num, z) / np.polyval(self.den, z)

    def poles(self) -> np.ndarray:
        """Roots of den(z) (dimensionless points of the z plane).

        Returns
        -------
        ndarray of complex
        """
        return poly.roots(self.den)

    def is_stable(self) -> bool:
        """All poles strictly inside the unit circle, |z| < 1.

        Returns
        -------
        bool
        """
        return bool(np.all(np.abs(self.poles()) < 1))


#: methods a digital controller may name: Table B.1 and the PID form (B.6)
DIGITAL_METHODS = METHODS + ("B.6",)


def _check_resolution(obj, T):
    """Refuse a T so short against the controller's dynamics that the digital
    coefficients keep fewer than ~8 significant digits of them: the z-domain roots
    e^{sT} of every nonzero root s of h, q, k sit within |s| T of 1."""
    rs = np.concatenate([poly.roots(p) for p in (obj.h, obj.q, obj.k) if p.size > 1] or
                        [np.zeros(0)])
    rs = np.abs(rs[np.abs(rs) > 0])
    if rs.size and rs.min() * T < 1e-8:
        raise DesignError(f"sampling period T = {T:g} s is too short for this controller: its "
                          f"slowest mode ({rs.min():.3g} rad/s) moves only {rs.min() * T:.1e} "
                          "in z, below the precision of its coefficients")


def loop_is_stable(dc, num, den) -> bool:
    """Is the sampled-data loop of digital controller `dc` and the plant num/den (under
    zero-order hold at dc.T) stable? Roots of a(z) k(z) + c(z) h(z) inside |z| < 1.

    c(z)/a(z) is the plant's step-invariant ("zoh") equivalent at dc.T; only h and k
    enter (q acts outside the loop).

    Parameters
    ----------
    dc : DigitalController
        The digital controller (:class:`~twodof.control.kinds.base.DigitalController`,
        or anything with h, k in z and a period T in s).
    num, den : array_like
        The analog plant c(s), a(s), highest power first; strictly proper or proper.

    Returns
    -------
    bool
        True when every closed-loop root has |z| < 1.

    Raises
    ------
    DesignError
        An improper plant, or a period `dc.T` that :func:`check_T` refuses.
    PolynomialError
        `den` is not a polynomial.

    References
    ----------
    Bisso (1999), Table B.1 (step invariant), (3.5) in z.
    """
    nz, dz = c2d(num, den, dc.T, "zoh")
    char = poly.add(poly.mul(dz, dc.k), poly.mul(nz, dc.h))
    return bool(np.all(np.abs(poly.roots(char)) < 1.0))


def polynomial_digital(obj, T, method, prewarp=None):
    """(h(z), q(z), k(z)) of a controller's polynomials by a method of Table B.1, one
    common denominator k(z), in the unnormalized form of (B.2) for the substitution
    methods.

    The substitution methods map h, q and k each (times (T(z + 1))^m, (T z)^m or T^m,
    m the largest degree); the others map h/k and q/k (:func:`c2d`) and check that both
    give one k(z), then monic.

    Parameters
    ----------
    obj : PolynomialController
        The analog controller (:class:`~twodof.design.PolynomialController` or
        anything with h, q, k in s, highest power first).
    T : float
        Sampling period, s.
    method : str
        A method of Table B.1 or an alias (as for :func:`c2d`).
    prewarp : float, optional
        Tustin's prewarping frequency, rad/s.

    Returns
    -------
    h, q, k : ndarray
        The polynomials in z, highest power first, leading zeros stripped.

    Raises
    ------
    DesignError
        `T` (:func:`check_T`), an unknown method, `prewarp` with a method other than
        tustin or not below π/T, a `T` so short that the controller's slowest nonzero
        root s has |s| T < 1e-8 (fewer than ~8 significant digits left in its
        coefficients), an improper controller (a PD) for "impulse", "zoh" or
        "matched", or q/k and h/k that did not map to one denominator.

    References
    ----------
    Bisso (1999), Table B.1, (B.1)–(B.3).
    """
    T = check_T(T)
    m_ = _method(method)
    if prewarp is not None and m_ != "tustin":
        raise DesignError("prewarp applies to the tustin method only")
    _check_resolution(obj, T)
    if m_ in ("forward", "backward", "tustin"):
        m = max(obj.h.size, obj.q.size, obj.k.size) - 1
        ns, ds = _substitution(m_, T, prewarp)
        h, q, k = (_substitute(p, m, ns, ds) for p in (obj.h, obj.q, obj.k))
    else:
        hn, hd = c2d(obj.h, obj.k, T, m_, prewarp)
        qn, qd = c2d(obj.q, obj.k, T, m_, prewarp)
        k = poly.monic(hd)
        if poly.relative_residual(poly.monic(qd), k, w0=1.0) > 1e-9:
            raise DesignError("q/k and h/k did not map to one denominator")
        h, q = hn / hd[0], qn / qd[0]
    return poly.trim(h), poly.trim(q), poly.trim(k)


def provenance(obj, prewarp=None) -> dict:
    """Where a digital controller came from: the analog polynomials, and the plant and
    weights of a design.

    Parameters
    ----------
    obj : PolynomialController
        The analog controller; a :class:`~twodof.design.Controller2DOF` also gives its
        plant (``num``, ``den``) and design data (``data``).
    prewarp : float, optional
        Tustin's prewarping frequency, rad/s, if one was used.

    Returns
    -------
    dict
        "analog_kind" (the controller's kind, "polynomial" if it has none), "h", "q",
        "k" (lists, highest power first), and where known "plant_num", "plant_den",
        "rho", "sigma", "reference", "w0" (rad/s) and "prewarp" (rad/s); keys whose
        value is None are left out.
    """
    source = {"analog_kind": getattr(obj, "kind", "polynomial"), "h": obj.h.tolist(),
              "q": obj.q.tolist(), "k": obj.k.tolist()}
    if getattr(obj, "num", None) is not None:
        source.update(plant_num=obj.num.tolist(), plant_den=obj.den.tolist())
    data = getattr(obj, "data", None)
    if data is not None:
        source.update(rho=data.rho, sigma=data.sigma, reference=data.reference)
        if data.w0 is not None:
            source["w0"] = data.w0
    if prewarp is not None:
        source["prewarp"] = float(prewarp)
    return {k: v for k, v in source.items() if v is not None}


def discretize_tf(obj, T, method: str = "tustin", prewarp: float | None = None) -> "DiscreteTF":
    """Digital equivalent of a transfer function (a TransferFunction or a (num, den) pair)
    by a method of Table B.1. A controller is made digital by its kind:
    :func:`twodof.control.digitize.discretize`.

    Parameters
    ----------
    obj : TransferFunction or tuple
        A :class:`~twodof.tf.TransferFunction`, or a pair (num, den) of coefficient
        arrays in s, highest power first.
    T : float
        Sampling period, s.
    method : str
        A method of Table B.1 or an alias (as for :func:`c2d`).
    prewarp : float, optional
        Tustin's prewarping frequency, rad/s.

    Returns
    -------
    DiscreteTF
        num(z)/den(z) as :func:`c2d` gives them, with period `T`.

    Raises
    ------
    DesignError
        `obj` is None or neither a TransferFunction nor a pair, or :func:`c2d` refuses
        `T`, the method, `prewarp` or an improper transfer function.
    PolynomialError
        The denominator is not a polynomial.

    References
    ----------
    Bisso (1999), Table B.1.
    """
    if obj is None:
        raise DesignError("discretize needs a controller or a transfer function, got None")
    if isinstance(obj, TransferFunction):
        num, den = obj.num, obj.den
    else:
        try:
            num, den = obj
        except (TypeError, ValueError):
            raise DesignError(f"discretize needs a controller, a TransferFunction or a "
                              f"(num, den) pair, got {type(obj).__name__}") from None
    T = check_T(T)
    nz, dz = c2d(num, den, T, _method(method), prewarp)
    return DiscreteTF(num=nz, den=dz, T=T)


def pd_b4(Kp: float, Kd: float, T: float):
    """(h, q, k) of u(k) = Kp e(k) + Kd (e(k) − e(k−1))/T, (B.4): the backward
    difference of Kp + Kd s. Kp in N m/rad, Kd in N m s/rad, T in s.

    Parameters
    ----------
    Kp : float
        Proportional gain, N m/rad (N/m for a prismatic joint).
    Kd : float
        Derivative gain, N m s/rad (N s/m).
    T : float
        Sampling period, s.

    Returns
    -------
    h, q, k : ndarray
        h = q = [Kp + Kd/T, −Kd/T] and k = [1, 0] in z, highest power first: k(z) u =
        q(z) r − h(z) y is (B.4) with e = r − y.

    Raises
    ------
    DesignError
        `T` is not a finite number > 0 up to :data:`T_MAX` (the gains are not checked).

    References
    ----------
    Bisso (1999), (B.4).
    """
    T = check_T(T)
    a = np.array([Kp + Kd / T, -Kd / T])
    return a, a.copy(), np.array([1.0, 0.0])


def pid_b6(Kp: float, Ki: float, Kd: float, N: float, T: float):
    """(h, q, k) of the PID with filtered derivative (B.5), forward difference on the
    integral and backward on the derivative, (B.6)–(B.8):

    u(k) = −α4 u(k−1) − α5 u(k−2) + α1 e(k) + α2 e(k−1) + α3 e(k−2),
    β = Td/(Td + N T), γ = N β, Td = Kd/Kp; h = q = [α1, α2, α3], k = [1, α4, α5].

    Parameters
    ----------
    Kp : float
        Proportional gain, N m/rad (N/m for a prismatic joint), > 0.
    Ki : float
        Integral gain Kp/Ti of (B.5), N m/(rad s).
    Kd : float
        Derivative gain Kp Td, N m s/rad.
    N : float
        The derivative filter's N of (B.5), > 0 (the dissertation takes 3 ≤ N ≤ 10;
        not enforced).
    T : float
        Sampling period, s.

    Returns
    -------
    h, q, k : ndarray
        h = q = [α1, α2, α3] and k = [1, α4, α5] of (B.7), in z, highest power first.

    Raises
    ------
    DesignError
        `T` is not a finite number > 0 up to :data:`T_MAX`, Kp <= 0 or N <= 0, Ki < 0 or
        Kd < 0, or a gain that is not finite.

    References
    ----------
    Bisso (1999), (B.5)–(B.8); Chen (1993).
    """
    T = check_T(T)
    if not (Kp > 0 and N > 0 and math.isfinite(Kp) and math.isfinite(N)):
        raise DesignError(f"digital PID needs Kp > 0 and N > 0, got Kp = {Kp}, N = {N}")
    # a negative Kd put the filter's pole β = Td/(Td + N T) anywhere (Kd = -N T Kp: a
    # division by zero), a negative Ki an integral that pushes the error up
    if not (Ki >= 0 and Kd >= 0 and math.isfinite(Ki) and math.isfinite(Kd)):
        raise DesignError(f"digital PID needs finite Ki >= 0 and Kd >= 0, got Ki = {Ki}, "
                          f"Kd = {Kd}")
    Td = Kd / Kp
    beta = Td / (Td + N * T)
    gamma = N * beta
    a1 = Kp * (1 + gamma)
    a2 = T * Ki - (1 + beta) * Kp - 2 * Kp * gamma
    a3 = Kp * beta - T * Ki * beta + Kp * gamma
    a4, a5 = -(1 + beta), beta
    a = np.array([a1, a2, a3])
    return a, a.copy(), np.array([1.0, a4, a5])
