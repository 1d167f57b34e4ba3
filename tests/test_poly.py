"""Polynomial algebra (twodof.poly): identities, exact cases and error paths."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from twodof import poly
from twodof.errors import DesignError, PolynomialError

coeffs = st.lists(st.floats(-10, 10, allow_nan=False), min_size=1, max_size=7).filter(
    lambda c: abs(c[0]) > 1e-3)


@given(coeffs, st.floats(-3, 3))
def test_mirror_evaluates_p_at_minus_s(p, s):
    assert np.isclose(poly.polyval(poly.mirror(p), s), poly.polyval(p, -s), rtol=1e-12, atol=1e-9)


@given(coeffs, st.floats(0.01, 100))
def test_scale_evaluates_p_at_w0_times_x(p, w0):
    x = 0.37
    assert np.isclose(poly.polyval(poly.scale(p, w0), x), poly.polyval(p, w0 * x), rtol=1e-10,
                      atol=1e-9)


def test_as_poly_rejects_empty_nan_and_zero():
    for bad in ([], [np.nan, 1.0], [0.0, 0.0], [[1.0, 2.0]], ["a"]):
        with pytest.raises(PolynomialError):
            poly.as_poly(bad)


def test_as_poly_trims_leading_zeros():
    assert poly.as_poly([0.0, 0.0, 2.0, 1.0]).tolist() == [2.0, 1.0]


def test_natural_frequency_is_geometric_mean_of_nonzero_roots():
    p = poly.mul([1, 2], [1, 50], [1, 0])      # roots -2, -50, 0
    assert np.isclose(poly.natural_frequency(p), 10.0)


def test_relative_residual_is_the_largest_difference_of_the_scaled_coefficients():
    """By hand: rhs = s² + 2 s + 3.3 has |roots| = √3.3 = ω0, so the coefficients scale to
    (3.3, 2√3.3, 3.3); lhs differs by 0.3 in the last: 0.3 / (2√3.3)."""
    w0 = np.sqrt(3.3)
    assert np.isclose(poly.relative_residual([1, 2, 3.0], [1, 2, 3.3]), 0.3 / (2 * w0), rtol=1e-12)
    assert poly.relative_residual([1, 2, 3.3], [1, 2, 3.3]) == 0.0


def test_diophantine_solves_and_checks_the_identity():
    a = poly.mul([1, 1], [1, 2])
    b = [1, 3]
    c = poly.mul([1, 4], [1, 5], [1, 6])
    x, y = poly.diophantine(a, b, c, deg_x=1, deg_y=1, monic_x=True)
    assert x[0] == 1.0
    np.testing.assert_allclose(poly.add(poly.mul(a, x), poly.mul(b, y)), c, rtol=1e-13)


def test_diophantine_with_badly_scaled_target():
    """(3.57) of Table 3.1: coefficients from 1 to 2e6 (rho = 1e11)."""
    a_bar = [1.0, 0, 0, 0]
    target = poly.mul(poly.spectral_factor(poly.add(poly.mul(a_bar, poly.mirror(a_bar)), [1e11])),
                      [1, 7.0710678118654755])
    k_bar, h = poly.diophantine(a_bar, [1.0], target, 1, 2, monic_x=True)
    lhs = poly.add(poly.mul(a_bar, k_bar), h)
    np.testing.assert_allclose(lhs, target, rtol=1e-13)


def _mp_diophantine(a, b, c, dx, dy):
    """x monic of degree dx, y of degree dy with a x + b y = c, in 60-digit arithmetic: the
    equations of the coefficients of s^0 .. s^(dx+dy) (the one of s^(dx+dy+1), the leading
    one, holds by the monic x), solved by mpmath's LU."""
    import mpmath
    mpmath.mp.dps = 60
    a, b, c = ([mpmath.mpf(float(v)) for v in p][::-1] for p in (a, b, c))   # a[i]: s^i
    n = dx + dy + 1
    M, rhs = mpmath.zeros(n, n), mpmath.zeros(n, 1)
    for k in range(n):
        rhs[k] = (c[k] if k < len(c) else 0) - (a[k - dx] if 0 <= k - dx < len(a) else 0)
        for j in range(dx):
            M[k, j] = a[k - j] if 0 <= k - j < len(a) else 0
        for j in range(dy + 1):
            M[k, dx + j] = b[k - j] if 0 <= k - j < len(b) else 0
    z = mpmath.lu_solve(M, rhs)
    x = [1.0] + [float(z[j]) for j in range(dx)][::-1]
    return np.array(x), np.array([float(z[dx + j]) for j in range(dy + 1)][::-1])


@pytest.mark.parametrize("roots, gain", [((-3, -4, -5, -6), 0.01), ((-2, -3, -4, -5), 0.01),
                                         ((-3, -4, -5, -6), 0.1)])
def test_diophantine_is_the_60_digit_solution_of_an_ill_conditioned_design(roots, gain):
    """(3.57) ā k̄ + c h = δ̄F q̂ for c = gain, a = Π(s − root), step reference, ρ = σ = 1:
    weak weights on a low-gain plant, an ill-conditioned system. Against its solution in
    60-digit arithmetic (same float coefficients), the largest error relative to the
    largest coefficient, measured:

    ====================  ===============  ============  ======================
    case                  no refinement    one step      two steps (long double)
    ====================  ===============  ============  ======================
    (s+3)..(s+6), 0.01    1.1e-6           1.3e-10       1.3e-11
    (s+2)..(s+5), 0.01    1.5e-7           1.3e-11       1.3e-10
    (s+3)..(s+6), 0.1     2.7e-8           4.3e-11       1.6e-11
    ====================  ===============  ============  ======================

    so 1e-9 separates a refined solution from an unrefined one by 27x at least. (One step
    does the work; the second moves the error by up to 10x, either way.)"""
    import twodof
    ctrl = twodof.lqr_2dof([gain], np.poly(roots), 1.0, 1.0)
    d = ctrl.data
    a_bar, target = d.a_bar, poly.mul(d.delta_F_bar, d.q_hat)
    n, n_bar = len(roots), len(roots) + 1
    x, y = poly.diophantine(a_bar, ctrl.num, target, n - 1, n_bar - 1, monic_x=True)
    rx, ry = _mp_diophantine(a_bar, ctrl.num, target, n - 1, n_bar - 1)
    assert np.max(np.abs(x - rx)) <= 1e-9 * np.max(np.abs(rx))
    assert np.max(np.abs(y - ry)) <= 1e-9 * np.max(np.abs(ry))
    np.testing.assert_array_equal(ctrl.h, y)          # the design uses this solution


def test_diophantine_refuses_common_factor():
    a = poly.mul([1, 1], [1, 2])
    b = poly.mul([1, 1], [1, 3])
    c = poly.mul([1, 1], [1, 5], [1, 6])   # solvable, but x + t(s+3), y - t(s+2) also solve it
    with pytest.raises(DesignError, match="no unique solution"):
        poly.diophantine(a, b, c, 1, 1)


def test_diophantine_reports_no_solution():
    # x, y constants: a x + b y cannot make an s^3 term
    with pytest.raises(DesignError):
        poly.diophantine([1, 1], [1, 2], [1, 0, 0, 1], 0, 0)


def test_gcd_finds_common_root_and_lcm_the_product():
    a = poly.mul([1, 1], [1, 2])
    b = poly.mul([1, 1], [1, 3])
    np.testing.assert_allclose(poly.gcd(a, b), [1, 1], atol=1e-10)
    np.testing.assert_allclose(poly.lcm(a, b), poly.mul([1, 1], [1, 2], [1, 3]), atol=1e-9)
    assert not poly.are_coprime(a, b)


def test_gcd_of_double_integrator_and_step_mode_is_s():
    np.testing.assert_allclose(poly.gcd([4.2359, 0, 0], [1, 0]), [1, 0], atol=1e-12)


def test_coprime_polynomials_have_unit_gcd():
    assert poly.are_coprime([1, 3, 2], [1, 5])
    assert poly.gcd([1, 3, 2], [1, 5]).tolist() == [1.0]


def test_gcd_tolerance_separates_near_and_far_roots():
    assert not poly.are_coprime(poly.mul([1, 1]), poly.mul([1, 1 + 1e-12], [1, 5]))
    assert poly.are_coprime(poly.mul([1, 1]), poly.mul([1, 1.01], [1, 5]))


@given(st.lists(st.floats(0.05, 30), min_size=1, max_size=5),
       st.lists(st.floats(0.1, 20), max_size=2))
def test_spectral_factor_times_mirror_equals_polynomial(real_roots, pair_moduli):
    roots = [-r for r in real_roots] + [m * np.exp(1j * 2.3) for m in pair_moduli] + \
            [m * np.exp(-1j * 2.3) for m in pair_moduli]
    f_true = 1.7 * poly.from_roots(roots)
    p = poly.mul(f_true, poly.mirror(f_true))
    f = poly.spectral_factor(p)
    assert poly.relative_residual(poly.mul(f, poly.mirror(f)), p) < 1e-12
    assert np.all(poly.roots(f).real < 0)
    # the factor is unique: compare coefficients (roots of repeated factors are ill-conditioned)
    assert poly.relative_residual(f, f_true) < 1e-9


@pytest.mark.parametrize("rho", [1.0, 1e5, 1e11, 1e13])
def test_spectral_factor_of_heavily_weighted_lqr_polynomial(rho):
    a = [3.5, 0, 34.3, 0]           # SCARA joint 3 times the step mode, Table 4.4
    p = poly.add(poly.mul(a, poly.mirror(a)), [rho])
    f = poly.spectral_factor(p)
    assert poly.relative_residual(poly.mul(f, poly.mirror(f)), p) < 1e-13
    assert np.isclose(f[0], 3.5)


def test_spectral_factor_rejects_odd_and_imaginary_axis_polynomials():
    with pytest.raises(DesignError):
        poly.spectral_factor([1, 1, 1])           # not even
    with pytest.raises(DesignError):
        poly.spectral_factor([1, 0, 2, 0, 1])     # (s^2 + 1)^2: roots on the jw axis
    with pytest.raises(DesignError):
        poly.spectral_factor([1, 0, 0])           # s^2 (p(0) = 0)
    with pytest.raises(DesignError, match="not positive on the imaginary axis"):
        poly.spectral_factor([1, 0, -1])          # s^2 - 1: p(jw) = -w^2 - 1 < 0


def test_real_part_reduction_replaces_fastest_pair_by_its_real_part():
    r = poly.real_part_reduction([-7.07 + 7.07j, -7.07 - 7.07j])
    np.testing.assert_allclose(r, [-7.07])
    r = poly.real_part_reduction([-1.0, -3 + 4j, -3 - 4j])
    np.testing.assert_allclose(np.sort(r.real), [-3.0, -1.0])
    r = poly.real_part_reduction([-10.0, -1 + 1j, -1 - 1j])
    np.testing.assert_allclose(np.sort_complex(r), np.sort_complex([-1 + 1j, -1 - 1j]))


def test_divide_is_exact_or_refuses():
    np.testing.assert_allclose(poly.divide(poly.mul([1, 2], [3, 4, 5]), [1, 2]), [3, 4, 5])
    with pytest.raises(PolynomialError):
        poly.divide([1, 2, 3], [1, 1])


def test_to_text_writes_terms_highest_first_and_leaves_zero_terms_out():
    assert poly.to_text([4.2358756, 0, 0]) == "4.2358756 s^2"
    assert poly.to_text([1, -3, 1]) == "s^2 - 3 s + 1"
    assert poly.to_text([-1, 0, 2.5], "z") == "-z^2 + 2.5"
    assert poly.to_text([0.0]) == "0" and poly.to_text([7.0]) == "7"
    assert poly.to_text([1 / 3, 1], digits=3) == "0.333 s + 1"


@pytest.mark.parametrize("p", [[0.0], [0.0, 0.0], [], [np.nan, 1.0], [1.0, np.inf]])
def test_monic_refuses_the_zero_polynomial_and_coefficients_not_finite(p):
    """The zero polynomial has no leading coefficient: monic divided by it and gave NaN."""
    with pytest.raises(PolynomialError, match="monic"):
        poly.monic(p)
    assert poly.monic([0.0, 2.0, 4.0]).tolist() == [1.0, 2.0]
