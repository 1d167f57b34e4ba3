"""Polynomial algebra for the 2DOF design.

Polynomials are 1-D float arrays of coefficients, **highest power first**
(numpy/MATLAB order): ``[1, 2, 3]`` is s² + 2s + 3.

The LQR weights of the dissertation (ρ up to 1e13) make the design
polynomials badly scaled: the coefficients of h(s) span seven decades. Every
routine that finds roots or solves a linear system here therefore works on
the frequency-scaled polynomial p(ω0 x), with ω0 the geometric mean of the
root moduli, where the coefficients are balanced, and maps back. Results are
checked by their residual; a failed check raises or warns with
:class:`~twodof.errors.AccuracyWarning`. numpy's ``polymul``/``polyadd`` are
used where they are exact enough; the Sylvester-matrix gcd, the Diophantine
solver and the Newton-refined spectral factor are written here because no
numpy/scipy routine does them (scipy has no polynomial gcd or spectral
factorization).
"""

from __future__ import annotations

import warnings
import numpy as np

from .errors import AccuracyWarning, DesignError, PolynomialError, SingularEquationError

__all__ = [
    "as_poly", "degree", "trim", "pad", "mirror", "scale", "add", "sub", "mul", "monic",
    "polyval", "roots", "natural_frequency", "relative_residual", "divide",
    "convolution_matrix", "diophantine", "gcd", "lcm", "are_coprime",
    "is_even", "spectral_factor", "from_roots", "real_part_reduction", "to_text",
]

EPS = np.finfo(float).eps


def as_poly(p, name: str = "polynomial") -> np.ndarray:
    """Return `p` as a trimmed float coefficient array, highest power first.

    Parameters
    ----------
    p : array_like
        Coefficients, highest power first; a scalar is a constant polynomial.
    name : str
        What `p` is, for the error message ("denominator", "h", ...).

    Returns
    -------
    ndarray
        A new 1-D float array without leading zeros (:func:`trim`).

    Raises
    ------
    PolynomialError
        If `p` is empty, not 1-D, not numeric, not finite, or all zero.
    """
    try:
        arr = np.atleast_1d(np.asarray(p, dtype=float))
    except (TypeError, ValueError) as e:
        raise PolynomialError(f"{name}: coefficients must be numbers, got {p!r}") from e
    if arr.ndim != 1:
        raise PolynomialError(f"{name}: expected a 1-D coefficient array, got shape {arr.shape}")
    if arr.size == 0:
        raise PolynomialError(f"{name}: no coefficients given")
    if not np.all(np.isfinite(arr)):
        raise PolynomialError(f"{name}: coefficients must be finite, got {arr.tolist()}")
    arr = trim(arr)
    if arr.size == 1 and arr[0] == 0.0:
        raise PolynomialError(f"{name}: the zero polynomial is not allowed")
    return arr


def trim(p, rtol: float = 0.0) -> np.ndarray:
    """Strip leading coefficients with |p_i| <= rtol·max|p| (exact zeros by default).

    Parameters
    ----------
    p : array_like
        Coefficients, highest power first.
    rtol : float
        Relative threshold: 0 strips exact zeros only.

    Returns
    -------
    ndarray
        A copy from the first coefficient above the threshold on; ``[0.0]`` for an
        empty or all-zero `p`. Inner and trailing coefficients are kept as they are.
    """
    p = np.atleast_1d(np.asarray(p, dtype=float))
    if p.size == 0:
        return np.zeros(1)
    thresh = rtol * np.max(np.abs(p))
    nz = np.flatnonzero(np.abs(p) > thresh)
    if nz.size == 0:
        return np.zeros(1)
    return p[nz[0]:].copy()


def to_text(p, var: str = "s", digits: int = 10) -> str:
    """p as text, highest power first: "4.2358756 s^2 - 3 s + 1".

    Zero terms are left out, unit coefficients written as "s^2", "-s".

    Parameters
    ----------
    p : array_like
        Coefficients, highest power first (not trimmed: a leading zero is left out as
        any zero term is).
    var : str
        The variable's name ("s", "z").
    digits : int
        Significant digits of each coefficient (``format`` code ``g``).

    Returns
    -------
    str
        The polynomial; "0" when every coefficient is zero.
    """
    p = np.atleast_1d(np.asarray(p, dtype=float))
    n = p.size - 1
    terms = []
    for i, c in enumerate(p):
        d = n - i
        if c == 0 and n > 0:
            continue
        mono = "" if d == 0 else var if d == 1 else f"{var}^{d}"
        coef = "" if (c == 1 and mono) else "-" if (c == -1 and mono) else f"{c:.{digits}g} "
        terms.append(f"{coef}{mono}".strip())
    return " + ".join(terms).replace("+ -", "- ") if terms else "0"


def degree(p) -> int:
    """Degree of `p` after trimming leading zeros (0 for a constant).

    Parameters
    ----------
    p : array_like
        Coefficients, highest power first.

    Returns
    -------
    int
        The degree; 0 also for the zero polynomial.
    """
    return trim(p).size - 1


def mirror(p) -> np.ndarray:
    """p(−s): the coefficient of s^k is multiplied by (−1)^k.

    The p*(s) = p(−s) of the spectral factorizations (3.47), (3.51), (3.55).

    Parameters
    ----------
    p : array_like
        Coefficients, highest power first (not trimmed).

    Returns
    -------
    ndarray
        The coefficients of p(−s), as many as `p` has.
    """
    p = np.asarray(p, dtype=float)
    powers = np.arange(p.size - 1, -1, -1)
    return p * np.where(powers % 2 == 0, 1.0, -1.0)


def scale(p, w0: float) -> np.ndarray:
    """p(ω0·x): the coefficient of x^k is multiplied by ω0^k.

    The frequency scaling of the module docstring: with ω0 from
    :func:`natural_frequency`, the coefficients of p(ω0 x) are balanced.

    Parameters
    ----------
    p : array_like
        Coefficients in s, highest power first (not trimmed).
    w0 : float
        The scale ω0, rad/s; ``1 / w0`` maps a scaled polynomial back.

    Returns
    -------
    ndarray
        The coefficients of p(ω0 x), as many as `p` has.
    """
    p = np.asarray(p, dtype=float)
    powers = np.arange(p.size - 1, -1, -1)
    return p * float(w0) ** powers


def pad(p, n: int) -> np.ndarray:
    """`p` with leading zeros to `n` coefficients (the same polynomial).

    Parameters
    ----------
    p : array_like
        Coefficients, highest power first.
    n : int
        The length wanted.

    Returns
    -------
    ndarray
        `p` as floats, zeros in front up to length `n`; a `p` of `n` or more
        coefficients is returned as it is (never shortened).
    """
    p = np.asarray(p, dtype=float)
    return np.concatenate([np.zeros(n - p.size), p]) if p.size < n else p


def add(*ps) -> np.ndarray:
    """Sum of polynomials of any degrees.

    Parameters
    ----------
    *ps : array_like
        At least one polynomial, each highest power first.

    Returns
    -------
    ndarray
        The sum, leading zeros stripped (:func:`trim`).
    """
    n = max(np.size(p) for p in ps)
    return trim(sum(pad(p, n) for p in ps))


def sub(p, q) -> np.ndarray:
    """p − q.

    Parameters
    ----------
    p, q : array_like
        Coefficients, highest power first, of any degrees.

    Returns
    -------
    ndarray
        The difference, leading zeros stripped (:func:`trim`).
    """
    n = max(np.size(p), np.size(q))
    return trim(pad(p, n) - pad(q, n))


def mul(*ps) -> np.ndarray:
    """Product of polynomials (``numpy.convolve`` in turn).

    Parameters
    ----------
    *ps : array_like
        The factors, each highest power first; none gives the constant 1.

    Returns
    -------
    ndarray
        The product (not trimmed: leading zeros of a factor stay).
    """
    out = np.ones(1)
    for p in ps:
        out = np.convolve(out, np.asarray(p, dtype=float))
    return out


def monic(p) -> np.ndarray:
    """p divided by its leading coefficient.

    Parameters
    ----------
    p : array_like
        Coefficients, highest power first; leading zeros are stripped first.

    Returns
    -------
    ndarray
        The monic polynomial (leading coefficient 1).

    Raises
    ------
    PolynomialError
        The zero polynomial (no leading coefficient to divide by: it gave NaN), or a
        coefficient that is not finite.
    """
    p = np.atleast_1d(np.asarray(p, dtype=float))
    if not np.all(np.isfinite(p)):      # before trim: its threshold of inf is a NaN warning
        raise PolynomialError(f"monic: coefficients must be finite, got {p.tolist()}")
    p = trim(p)
    if p[0] == 0.0:
        raise PolynomialError("monic: the zero polynomial has no leading coefficient")
    return p / p[0]


def polyval(p, s):
    """Evaluate p at (complex) points s (``numpy.polyval``).

    Parameters
    ----------
    p : array_like
        Coefficients, highest power first.
    s : complex or array_like
        The points, e.g. jω with ω in rad/s.

    Returns
    -------
    complex or ndarray
        p(s), of the shape of `s`.
    """
    return np.polyval(np.asarray(p, dtype=float), s)


def from_roots(r) -> np.ndarray:
    """Monic real polynomial with roots `r` (conjugates must be paired).

    Parameters
    ----------
    r : array_like
        The roots (rad/s for a polynomial in s), complex ones with their conjugates.

    Returns
    -------
    ndarray
        The real coefficients, highest power first; ``[1.0]`` for no roots.

    Raises
    ------
    PolynomialError
        The roots are not closed under conjugation (the polynomial would have complex
        coefficients beyond 1e-9 of the largest).
    """
    r = np.asarray(r, dtype=complex)
    if r.size == 0:
        return np.ones(1)
    p = np.poly(r)
    if np.max(np.abs(p.imag)) > 1e-9 * np.max(np.abs(p)):
        raise PolynomialError(f"roots {r.tolist()} are not closed under conjugation")
    return p.real.copy()


def natural_frequency(*ps) -> float:
    """Geometric mean of the moduli of the nonzero roots of the product of `ps`.

    This is the ω0 that balances the coefficients of p(ω0 x); 1 if there are
    no nonzero roots. Roots below 1e-12, or ten decades below the largest
    root of their polynomial, do not set the scale: they are far more often
    the rounding residue of an exact (possibly multiple) zero root, split to
    ~ε^(1/m), than real dynamics, and would pull ω0 towards 0 and destroy the
    balance it is meant to give. Only the conditioning depends on this
    choice, never a result.

    Parameters
    ----------
    *ps : array_like
        Polynomials in s, each highest power first; their roots are pooled (the
        product is not formed).

    Returns
    -------
    float
        ω0, rad/s for polynomials in s.
    """
    logs = []
    for p in ps:
        p = trim(p)
        if p.size < 2:
            continue
        r = np.abs(np.roots(p))
        r = r[np.isfinite(r)]
        if r.size == 0:
            continue
        r = r[(r > 1e-12) & (r > 1e-10 * r.max())]
        logs.extend(np.log(r))
    return float(np.exp(np.mean(logs))) if logs else 1.0


def roots(p) -> np.ndarray:
    """Roots of p, computed on the frequency-scaled polynomial for accuracy.

    ``numpy.roots`` of p(ω0 x), ω0 from :func:`natural_frequency`, times ω0.

    Parameters
    ----------
    p : array_like
        Coefficients, highest power first.

    Returns
    -------
    ndarray of complex
        The roots (rad/s for a polynomial in s); empty for a constant.
    """
    p = trim(p)
    if p.size == 1:
        return np.zeros(0, dtype=complex)
    w0 = natural_frequency(p)
    return np.roots(scale(p, w0)) * w0


def relative_residual(lhs, rhs, w0: float | None = None) -> float:
    """Scale-free relative difference of two polynomials.

    Both are frequency-scaled by ω0 (default: that of `rhs`) so that no
    coefficient dominates by its units, then max|lhs − rhs| / max|rhs|.

    Parameters
    ----------
    lhs, rhs : array_like
        The two polynomials, highest power first, of any degrees (zero-padded to one
        length); `rhs` is the reference.
    w0 : float, optional
        The scale ω0, rad/s; default :func:`natural_frequency` of `rhs`; 1 compares
        the coefficients as they are.

    Returns
    -------
    float
        The relative difference (0 when equal).
    """
    if w0 is None:
        w0 = natural_frequency(rhs)
    n = max(np.size(lhs), np.size(rhs))
    a, b = scale(pad(lhs, n), w0), scale(pad(rhs, n), w0)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), np.finfo(float).tiny))


def convolution_matrix(p, d: int) -> np.ndarray:
    """Matrix M with M @ x == p * x for x of degree d (d+1 coefficients).

    The Toeplitz blocks of the Sylvester-type systems of :func:`diophantine` and
    :func:`divide`.

    Parameters
    ----------
    p : array_like
        Coefficients, highest power first (not trimmed).
    d : int
        The degree of the other factor x.

    Returns
    -------
    ndarray, shape (len(p) + d, d + 1)
        Column j holds `p` shifted down by j rows.
    """
    p = np.asarray(p, dtype=float)
    m = p.size
    M = np.zeros((m + d, d + 1))
    for j in range(d + 1):
        M[j:j + m, j] = p
    return M


def divide(p, d, rtol: float = 1e-9) -> np.ndarray:
    """Exact quotient p / d, checked: raises if d does not divide p.

    Solved as a least-squares deconvolution on the frequency-scaled
    polynomials, which is better conditioned than synthetic division.

    Parameters
    ----------
    p : array_like
        The dividend, highest power first.
    d : array_like
        The divisor, highest power first, of degree at most that of `p`.
    rtol : float
        Largest relative remainder (:func:`relative_residual` of the scaled
        polynomials) accepted as an exact division.

    Returns
    -------
    ndarray
        The quotient, degree deg p − deg d.

    Raises
    ------
    PolynomialError
        deg d > deg p, or the remainder exceeds `rtol`.
    """
    p, d = trim(p), trim(d)
    dq = p.size - d.size
    if dq < 0:
        raise PolynomialError(f"cannot divide degree {p.size - 1} by degree {d.size - 1}")
    # Scale by the divisor and a first quotient, not by p: rounding residue in p
    # (say s^2 (s + 2) + 1e-16) has spurious tiny roots that must not set the scale.
    q0, *_ = np.linalg.lstsq(convolution_matrix(d, dq), p, rcond=None)
    w0 = natural_frequency(q0, d)
    ps, ds = scale(p, w0), scale(d, w0)
    M = convolution_matrix(ds, dq)
    qs, *_ = np.linalg.lstsq(M, ps, rcond=None)
    res = relative_residual(M @ qs, ps, w0=1.0)
    if res > rtol:
        raise PolynomialError(f"division is not exact (relative remainder {res:.2e})")
    return scale(qs, 1.0 / w0)


def diophantine(a, b, c, deg_x: int, deg_y: int, *, monic_x: bool = False,
                w0: float | None = None, rtol: float = 1e-9):
    """Solve the Diophantine (Bezout) equation a·x + b·y = c.

    x has degree `deg_x` (monic if `monic_x`), y has degree `deg_y`. The
    linear system on the coefficients (a Sylvester-type matrix) is solved on
    the frequency-scaled polynomials with column equilibration.

    Uniqueness is checked, not assumed: the coefficient matrix must have full
    column rank (true for the minimal solution deg y < deg a when a and b are
    coprime), and a solution must exist (residual below `rtol`).

    The design solves with it a k + c h = δ̂ q̂ (3.41), ā k̄ + c h = δ̄F q̂ (3.57)
    and q̂ q̄ + p_r ĥ = h (3.58) (:mod:`twodof.design`).

    Parameters
    ----------
    a, b, c : array_like
        The polynomials of a·x + b·y = c, highest power first.
    deg_x, deg_y : int
        The degrees of the unknowns x and y, >= 0.
    monic_x : bool
        x monic: its leading coefficient is fixed to 1 (exactly) and only the others
        are unknowns.
    w0 : float, optional
        The frequency scale ω0, rad/s; default :func:`natural_frequency` of `c`
        (of a and b when c is a constant).
    rtol : float
        Largest relative residual max|a x + b y − c| / max|c| of the frequency-scaled
        system (with `monic_x`, c less a times the fixed leading term of x) accepted
        as a solution.

    Returns
    -------
    x, y : ndarray
        Coefficients, highest power first (x has ``deg_x + 1`` entries, y
        ``deg_y + 1``).

    Raises
    ------
    DesignError
        A negative degree, deg c above deg(a x + b y), or a residual above `rtol`
        (no solution of these degrees).
    SingularEquationError
        More unknowns than equations, or a coefficient matrix singular to 1e-12
        (a and b not coprime): no unique solution. A subclass of DesignError.

    References
    ----------
    Bisso (1999), (3.41), (3.57), (3.58); Wolovich (1995).
    """
    a, b, c = trim(a), trim(b), trim(c)
    if deg_x < 0 or deg_y < 0:
        raise DesignError(f"degrees must be >= 0, got deg x = {deg_x}, deg y = {deg_y}")
    if w0 is None:
        w0 = natural_frequency(c) if degree(c) > 0 else natural_frequency(a, b)
    As, Bs, Cs = scale(a, w0), scale(b, w0), scale(c, w0)
    if monic_x:
        # x = x^deg_x + x~, so a x~ + b y = c - a x^deg_x with deg x~ < deg_x.
        # In the scaled variable x^deg_x becomes w0^deg_x * x^deg_x.
        Cs = sub(Cs, w0 ** deg_x * np.concatenate([As, np.zeros(deg_x)]))
        nx = deg_x          # free coefficients of x~
    else:
        nx = deg_x + 1
    cols = []
    if nx:
        cols.append(convolution_matrix(As, nx - 1))
    cols.append(convolution_matrix(Bs, deg_y))
    rows = max(c_.shape[0] for c_ in cols)
    rows = max(rows, Cs.size)
    M = np.hstack([np.vstack([np.zeros((rows - c_.shape[0], c_.shape[1])), c_]) for c_ in cols])
    rhs = pad(Cs, rows)
    if rhs.size > rows:  # c of higher degree than any a x + b y
        raise DesignError(f"no solution: deg c = {c.size - 1} exceeds deg(a x + b y)")
    norms = np.linalg.norm(M, axis=0)
    norms[norms == 0] = 1.0
    Mn = M / norms
    sv = np.linalg.svd(Mn, compute_uv=False)
    n_unk = Mn.shape[1]
    if n_unk > rows or sv[-1] <= 1e-12 * sv[0]:
        raise SingularEquationError(
            "the Diophantine equation a x + b y = c has no unique solution for "
            f"deg x = {deg_x}, deg y = {deg_y} (a and b not coprime, or too many unknowns)"
        )
    z, *_ = np.linalg.lstsq(Mn, rhs, rcond=None)
    # Two steps of iterative refinement with the residual in extended precision
    # (80-bit long double on x86-64; plain refinement where long double is double).
    # The ill-conditioned systems of weak weights on low-gain plants need it: (3.57) for
    # c = 0.01, a = (s+3)(s+4)(s+5)(s+6), rho = sigma = 1 has a forward error of 1e-6
    # without refinement, 1e-11 with it (tests/test_poly.py). Against a double residual
    # the long double one is worth a factor 0.1-12 (median 1.3) in the 14 of 1500 sampled
    # designs where the error exceeds 1e-12.
    Ml, rl = Mn.astype(np.longdouble), rhs.astype(np.longdouble)
    for _ in range(2):
        r = (rl - Ml @ z.astype(np.longdouble)).astype(float)
        dz, *_ = np.linalg.lstsq(Mn, r, rcond=None)
        z = z + dz
    z = z / norms
    res = float(np.max(np.abs(M @ z - rhs)) / max(np.max(np.abs(rhs)), np.finfo(float).tiny))
    if res > rtol:
        raise DesignError(f"the Diophantine equation a x + b y = c has no solution "
                          f"for deg x = {deg_x}, deg y = {deg_y} (relative residual {res:.1e})")
    xs = z[:nx]
    ys = z[nx:]
    if monic_x:
        xs = np.concatenate([[w0 ** deg_x], xs])
    x = scale(xs, 1.0 / w0)
    if monic_x:
        x[0] = 1.0  # exactly, not 1 +- rounding
    y = scale(ys, 1.0 / w0)
    return x, y


def _sylvester(a, b) -> np.ndarray:
    """Square Sylvester matrix of a (deg m) and b (deg n): [T(a, n−1) | T(b, m−1)]."""
    m, n = a.size - 1, b.size - 1
    return np.hstack([convolution_matrix(a, n - 1), convolution_matrix(b, m - 1)])


def _gcd_degree(a, b, rtol):
    m, n = a.size - 1, b.size - 1
    if m == 0 or n == 0:
        return 0
    S = _sylvester(a / np.linalg.norm(a), b / np.linalg.norm(b))
    sv = np.linalg.svd(S, compute_uv=False)
    return int(np.sum(sv <= rtol * sv[0]))


def gcd(a, b, rtol: float = 1e-8) -> np.ndarray:
    """Monic greatest common divisor of a and b, to a relative tolerance.

    The gcd degree is the rank deficiency of the Sylvester matrix of the
    frequency-scaled, normalized polynomials (singular values below
    `rtol`·σ_max); the gcd itself is a / u where (u, v) spans the null space of
    a·v = b·u with deg u = deg a − deg gcd.

    The design takes p̄_r = p_r / gcd(a, p_r) for ā of (3.53), and names the
    common factor of a plant whose a and c are not coprime (sec. 3.2).

    Parameters
    ----------
    a, b : array_like
        The polynomials, highest power first.
    rtol : float
        Relative singular-value threshold of the rank decision.

    Returns
    -------
    ndarray
        The monic gcd; ``[1.0]`` when a and b are coprime.

    Raises
    ------
    PolynomialError
        `a` or `b` is not a polynomial (:func:`as_poly`), or the gcd found does not
        divide `a` exactly (:func:`divide`).

    References
    ----------
    Bisso (1999), sec. 3.2, (3.53).
    """
    a, b = as_poly(a, "a"), as_poly(b, "b")
    w0 = natural_frequency(a, b)
    As, Bs = scale(a, w0), scale(b, w0)
    d = _gcd_degree(As, Bs, rtol)
    if d == 0:
        return np.ones(1)
    m, n = As.size - 1, Bs.size - 1
    if d == min(m, n):  # the lower-degree polynomial divides the other
        g = As if m <= n else Bs
        return monic(scale(g, 1.0 / w0))
    # a v - b u = 0, deg v = n - d, deg u = m - d
    M = np.hstack([convolution_matrix(As, n - d), -convolution_matrix(Bs, m - d)])
    _, _, Vt = np.linalg.svd(M)
    null = Vt[-1]
    u = null[n - d + 1:]
    g = divide(As, u, rtol=max(rtol, 1e-9) * 1e3)
    return monic(scale(g, 1.0 / w0))


def lcm(a, b, rtol: float = 1e-8) -> np.ndarray:
    """Monic least common multiple a·b / gcd(a, b).

    Parameters
    ----------
    a, b : array_like
        The polynomials, highest power first.
    rtol : float
        The tolerance of :func:`gcd`.

    Returns
    -------
    ndarray
        The monic lcm.

    Raises
    ------
    PolynomialError
        `a` or `b` is not a polynomial, or the gcd does not divide `b` to 1e-6.
    """
    g = gcd(a, b, rtol)
    return monic(mul(monic(as_poly(a, "a")), divide(monic(as_poly(b, "b")), g, rtol=1e-6)))


def are_coprime(a, b, rtol: float = 1e-8) -> bool:
    """True when a and b have no common root (to relative tolerance `rtol`).

    The coprimeness of a and c that the plant needs (sec. 3.2, beside (3.2)), and of
    c and ā that step 2 of the robust design assumes (sec. 3.6.3): the Sylvester
    matrix of the scaled, normalized polynomials has full rank.

    Parameters
    ----------
    a, b : array_like
        The polynomials, highest power first.
    rtol : float
        Relative singular-value threshold (as in :func:`gcd`).

    Returns
    -------
    bool

    Raises
    ------
    PolynomialError
        `a` or `b` is not a polynomial (:func:`as_poly`).

    References
    ----------
    Bisso (1999), sec. 3.2, sec. 3.6.3 step 2.
    """
    a, b = as_poly(a, "a"), as_poly(b, "b")
    w0 = natural_frequency(a, b)
    return _gcd_degree(scale(a, w0), scale(b, w0), rtol) == 0


def is_even(p, rtol: float = 1e-12) -> bool:
    """True when p(s) = p(−s) (odd-power coefficients vanish).

    Parameters
    ----------
    p : array_like
        Coefficients, highest power first.
    rtol : float
        The odd-power coefficients of the frequency-scaled p may be this much of its
        largest coefficient.

    Returns
    -------
    bool
    """
    p = trim(p)
    w0 = natural_frequency(p)
    ps = scale(p, w0)
    odd = ps[np.arange(p.size - 1, -1, -1) % 2 == 1]
    return bool(np.all(np.abs(odd) <= rtol * np.max(np.abs(ps))))


def spectral_factor(p, *, rtol: float = 1e-10) -> np.ndarray:
    """Stable spectral factor f of an even polynomial: f(s)·f(−s) = p(s).

    Used for the LQR poles (3.47)–(3.50), the observer poles (3.51) and the
    extended factorization (3.55). `p` must be even of degree 2n with
    p(jω) > 0 for all real ω (no roots on the imaginary axis); f has degree n,
    all roots in the open left half plane and a positive leading coefficient
    √|p_2n|.

    Method: roots of the frequency-scaled polynomial p(ω0 x), the n stable
    ones form a first f; then Newton iterations on the coefficients of f for
    f f* = p (the Jacobian d ↦ d f* + f d* is nonsingular because f and f*
    are coprime), as in SLICOT's SB08MD, so the factor satisfies the identity
    to machine precision even where the roots are ill-conditioned.

    Parameters
    ----------
    p : array_like
        The even polynomial, highest power first: a(s)a(−s) + ρ c(s)c(−s) (3.47), its
        σ form (3.51) or ā form (3.55).
    rtol : float
        Largest relative residual of f f* = p (scaled) before an AccuracyWarning.

    Returns
    -------
    ndarray
        f, degree n, highest power first.

    Raises
    ------
    PolynomialError
        `p` is not a polynomial (:func:`as_poly`).
    DesignError
        If p is not even (odd degree, or odd-power coefficients beyond 1e-9), is not
        positive on the imaginary axis, has roots on (or within 1e-7 of) the imaginary
        axis or p(0) = 0, or the Newton refinement lost stability.

    Warns
    -----
    AccuracyWarning
        The residual of f f* = p exceeds `rtol`.

    References
    ----------
    Bisso (1999), (3.47)–(3.51), (3.55); Anderson and Moore (1989); SLICOT SB08MD.
    """
    p = as_poly(p, "spectral polynomial")
    if (p.size - 1) % 2:
        raise DesignError(f"spectral factorization needs an even degree, got {p.size - 1}")
    if not is_even(p, rtol=1e-9):
        raise DesignError("spectral factorization needs an even polynomial p(s) = p(-s)")
    n = (p.size - 1) // 2
    if n == 0:
        if p[0] <= 0:
            raise DesignError("spectral factorization needs p(jw) > 0")
        return np.array([np.sqrt(p[0])])
    if p[-1] == 0.0:
        raise DesignError("p(0) = 0: the polynomial has a root on the imaginary axis "
                          "(plant and weights give no stable LQR factor)")
    w0 = natural_frequency(p)
    ps = scale(p, w0)
    norm = np.max(np.abs(ps))
    ps = ps / norm
    ps[np.arange(ps.size - 1, -1, -1) % 2 == 1] = 0.0  # exactly even
    r = np.roots(ps)
    # p(jw) > 0 is needed. A root on the jw axis is a double root of the even p
    # (r and -conj(r) coincide), computed to ~sqrt(eps) of its own modulus.
    if np.any(np.abs(r.real) < 1e-7 * np.abs(r)):
        raise DesignError("the spectral polynomial has roots on (or within 1e-7 of) the "
                          "imaginary axis: a and c share a jw-axis root, or c has zeros near "
                          "the jw axis that the weight drives the optimal poles onto")
    stable = r[r.real < 0]
    if stable.size != n:
        raise DesignError(f"expected {n} stable roots in the spectral factorization, got {stable.size}")
    lead2 = ps[0] * (-1) ** n  # f_lead^2
    if lead2 <= 0:
        raise DesignError("spectral polynomial is not positive on the imaginary axis")
    f = from_roots(stable) * np.sqrt(lead2)
    f = _refine_spectral(f, ps)
    res = relative_residual(mul(f, mirror(f)), ps, w0=1.0)
    if res > rtol:
        warnings.warn(f"spectral factor residual {res:.1e} exceeds {rtol:.0e}", AccuracyWarning,
                      stacklevel=2)
    if np.any(np.roots(f).real >= 0):
        raise DesignError("Newton refinement of the spectral factor lost stability")
    return scale(f, 1.0 / w0) * np.sqrt(norm)


def _refine_spectral(f, p, iters: int = 8):
    """Newton iterations for f(s) f(−s) = p on the even coefficients."""
    n = f.size - 1
    even_rows = np.arange(2 * n, -1, -1) % 2 == 0  # rows of the degree-2n product
    best, best_res = f, relative_residual(mul(f, mirror(f)), p, w0=1.0)
    for _ in range(iters):
        J = np.empty((2 * n + 1, n + 1))
        fm = mirror(f)
        for i in range(n + 1):
            e = np.zeros(n + 1)
            e[i] = 1.0
            J[:, i] = mul(e, fm) + mul(f, mirror(e))
        F = mul(f, fm) - p
        step = np.linalg.solve(J[even_rows], F[even_rows])
        f = f - step
        res = relative_residual(mul(f, mirror(f)), p, w0=1.0)
        if res < best_res:
            best, best_res = f, res
        if res < 4 * EPS or np.max(np.abs(step)) < 4 * EPS * np.max(np.abs(f)):
            break
    return best


def real_part_reduction(r) -> np.ndarray:
    """Reduce n stable roots to n − 1 for a reduced-order observer (3.51).

    The fastest mode gives up one order: if the root of largest modulus is
    real it is dropped; if it is a complex pair, the pair is replaced by one
    real root at its real part. For n = 2 with a complex pair λ, λ̄ this gives
    q̂ = s − Re λ, the choice that reproduces Tables 3.1 and 4.6.

    Parameters
    ----------
    r : array_like
        The n stable roots of δH* (3.51), rad/s, complex ones with their conjugates.

    Returns
    -------
    ndarray of complex
        n − 1 roots: the others unchanged, in their order, then the real part of a
        reduced pair last.

    Raises
    ------
    DesignError
        `r` is empty.

    References
    ----------
    Bisso (1999), (3.51), sec. 3.6.3 step 3, Tables 3.1 and 4.6.
    """
    r = np.asarray(r, dtype=complex)
    if r.size == 0:
        raise DesignError("no roots to reduce")
    i = int(np.argmax(np.abs(r)))
    lam = r[i]
    tol = 1e-9 * max(abs(lam), 1.0)
    if abs(lam.imag) <= tol:
        return np.delete(r, i)
    # remove the pair (lam and its conjugate), add its real part
    dist = np.abs(r - np.conj(lam))
    dist[i] = np.inf
    j = int(np.argmin(dist))
    keep = np.delete(r, [i, j])
    return np.concatenate([keep, [complex(lam.real, 0.0)]])

