"""Loop analysis (twodof.analysis): identities, the H-infinity norm against
python-control, margins and their (3.18) bounds, loop conditions."""

import control
import numpy as np
import pytest
from hypothesis import given

import twodof
from twodof import analysis as A
from twodof import poly
from twodof.pid import PD, PID

from strategies import coprime_plants, log_weights


@pytest.fixture(scope="module")
def table_3_1_loop():
    return A.loop(twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4))


def test_loop_functions_match_python_controls_block_interconnection(table_3_1_loop):
    """S, T, C, U, E of (3.7)-(3.11) against the loop python-control builds from the
    blocks of fig. 3.2 (plant G = c/a, u = (q/k) r - (h/k) y) with its own polynomial
    algebra and feedback(): a wrong numerator or δ in twodof.analysis fails here, where
    S + C = 1 (true for any δ defined as a k + c h) could not."""
    lp = table_3_1_loop
    G = control.tf(lp.c.tolist(), lp.a.tolist())
    H = control.tf(lp.h.tolist(), lp.k.tolist())
    Q = control.tf(lp.q.tolist(), lp.k.tolist())
    ref = {"S": control.feedback(1, G * H), "C": control.feedback(G * H, 1),
           "T": control.feedback(G, H) * Q, "U": control.feedback(1, G * H) * Q}
    ref["E"] = 1 - ref["T"]
    w = np.logspace(-3, 5, 400)
    for name, sys_ in ref.items():
        want = np.asarray(sys_(1j * w)).ravel()
        np.testing.assert_allclose(getattr(lp, name).freqresp(w), want, rtol=1e-8,
                                   atol=1e-12, err_msg=name)
    np.testing.assert_allclose(lp.L.freqresp(w), np.asarray((G * H)(1j * w)).ravel(),
                               rtol=1e-9)


def test_the_closed_loop_polynomial_is_the_designed_one(table_3_1_loop):
    """δ = a k + c h of the loop equals δ̄F q̂, with δ̄F the design's spectral factor
    (3.5), (3.55) (tests/test_design.py checks δ̄F against its mirror and scipy's
    Riccati solver)."""
    lp = table_3_1_loop
    d = twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4).data
    np.testing.assert_allclose(lp.delta / lp.delta[0],
                               poly.mul(d.delta_F_bar, d.q_hat) / d.delta_F_bar[0], rtol=1e-10)


def test_S_inf_of_table_3_1_to_four_digits_beside_the_printed_value(table_3_1_loop):
    """Printed S = 1.7382 (sec. 3.7.1) is a grid value; the supremum is 1.7404."""
    pk = table_3_1_loop.S_peak
    assert f"{pk.value:.4f}" == "1.7404"
    assert abs(pk.value - 1.7382) / 1.7382 > 1e-3       # the printed value is not the supremum
    # independent: python-control's Hamiltonian bisection (scipy method)
    ref = control.system_norm(table_3_1_loop.S.to_control(), p="inf", method="scipy", tol=1e-12)
    assert np.isclose(pk.value, ref, rtol=1e-9)
    # and no grid point exceeds it
    w = np.linspace(pk.omega * 0.8, pk.omega * 1.2, 200001)
    assert np.max(table_3_1_loop.S.mag(w)) <= pk.value * (1 + 1e-14)


@given(coprime_plants("step"), log_weights, log_weights)
def test_hinf_norm_is_the_supremum_and_matches_python_control(plant, rho, sigma):
    """Against a dense grid (a lower bound that must come within 1e-9 near our peak) and
    python-control's Hamiltonian bisection, which is itself only good to ~1e-5 on these
    badly scaled loops, worse on sharp peaks and heavy weights (seen: 1.0034751846 where
    40-digit arithmetic gives 1.0034767493, and 373.6925 for 373.7292, as twodof does; see
    the mpmath test below)."""
    lp = A.loop(twodof.lqr_2dof(*plant, rho, sigma))
    pk = lp.S_peak
    w = np.logspace(-4, 6, 20001) * poly.natural_frequency(lp.delta)
    assert np.max(lp.S.mag(w)) <= pk.value * (1 + 1e-12)
    if np.isfinite(pk.omega):
        near = pk.omega * (1 + np.linspace(-1e-3, 1e-3, 2001))
        assert np.isclose(np.max(lp.S.mag(near)), pk.value, rtol=1e-9)
    ref = control.system_norm(lp.S.to_control(), p="inf", method="scipy", tol=1e-12)
    # ours is an attained value of |S| (checked above): it can only be missed peaks if lower
    assert pk.value >= ref * (1 - 1e-9)
    if max(rho, sigma) <= 1e6 and pk.value < 3:   # where the Hamiltonian test is well posed
        assert np.isclose(pk.value, ref, rtol=1e-5)


@pytest.mark.parametrize("num, den, rho, sigma", [([1], [1, 0, 0], 1e11, 1e4),
                                                  ([-2], [0.21875, 0, 0], 1.0, 1e11),
                                                  ([-1], [1, -5, 1, -5, 0], 10.0, 10.0),
                                                  ([1, 2], [1, 3, -1, 2], 1e6, 1e2)])
def test_hinf_norm_agrees_with_40_digit_arithmetic(num, den, rho, sigma):
    """The peak of |S(jw)| located in 40-digit arithmetic (mpmath) on the same coefficients."""
    mpmath = pytest.importorskip("mpmath")
    lp = A.loop(twodof.lqr_2dof(num, den, rho, sigma))
    pk = lp.S_peak
    mpmath.mp.dps = 40
    N = [mpmath.mpf(float(x)) for x in lp.S.num]
    D = [mpmath.mpf(float(x)) for x in lp.S.den]

    def horner(p, s):
        acc = mpmath.mpc(0)
        for c in p:
            acc = acc * s + c
        return acc

    def mag(w):
        s = mpmath.mpc(0, w)
        return abs(horner(N, s) / horner(D, s))
    w_star = mpmath.findroot(lambda w: mpmath.diff(mag, w), pk.omega)
    assert np.isclose(pk.value, float(mag(w_star)), rtol=1e-13)
    assert np.isclose(pk.omega, float(w_star), rtol=1e-5)


def test_hinf_norm_at_omega_zero_and_of_a_plain_resonance_by_hand():
    """0.5/(s + 1) has its supremum at ω = 0 (a strictly proper G: 0, not 1, at ω → ∞);
    3/(s² + 2ζ s + 1), ζ = 0.2, peaks at ω = √(1 − 2ζ²) with 3/(2ζ√(1 − ζ²)) [the
    second-order resonance, by hand]."""
    pk = A.hinf_norm(twodof.tf.TransferFunction([0.5], [1.0, 1.0]))
    assert pk.value == pytest.approx(0.5, rel=1e-14) and pk.omega == 0.0
    z = 0.2
    pk = A.hinf_norm(twodof.tf.TransferFunction([3.0], [1.0, 2 * z, 1.0]))
    assert np.isclose(pk.value, 3 / (2 * z * np.sqrt(1 - z * z)), rtol=1e-13)
    assert np.isclose(pk.omega, np.sqrt(1 - 2 * z * z), rtol=1e-7)


def test_hinf_norm_of_a_resonance_with_a_zero_agrees_with_40_digit_arithmetic():
    """(6.6 s + 2.4)/(s² + 0.21 s + 6.35): the peak sits between the samples of the
    resonance and is found from the critical points of |G|² (without them the search
    stops 3.6e-7 below it); the reference is the stationary point of |G(jω)| located in
    40-digit arithmetic."""
    mpmath = pytest.importorskip("mpmath")
    G = twodof.tf.TransferFunction([6.6, 2.4], [1.0, 0.21, 6.35])
    pk = A.hinf_norm(G)
    mpmath.mp.dps = 40

    def mag(w):
        s = mpmath.mpc(0, w)
        return abs((mpmath.mpf("6.6") * s + mpmath.mpf("2.4")) /
                   (s * s + mpmath.mpf("0.21") * s + mpmath.mpf("6.35")))
    w_star = mpmath.findroot(lambda w: mpmath.diff(mag, w), pk.omega)
    assert np.isclose(pk.value, float(mag(w_star)), rtol=1e-13)


def test_an_unstable_closed_loop_is_unstable_and_has_no_S_inf():
    """PD 1 + s on 1/(s² − 4): δ = s² + s − 3 has roots (−1 ± √13)/2, one of them in the
    right half plane."""
    lp = A.loop(PD(1.0, 1.0), plant=([1.0], [1.0, 0.0, -4.0]))
    np.testing.assert_allclose(np.sort(lp.poles.real), [(-1 - np.sqrt(13)) / 2,
                                                        (-1 + np.sqrt(13)) / 2], rtol=1e-12)
    assert not lp.stable
    with pytest.raises(twodof.errors.DesignError, match="unstable"):
        lp.S_peak


def test_default_omega_spans_three_decades_beyond_the_loops_roots():
    """PD 900 + 18 s on 1/s²: δ = s² + 18 s + 900 has |roots| = 30, a = s² only roots at
    0 (left out), k = 1 none: 0.03 to 3e4 rad/s, log-spaced."""
    w = A.default_omega(A.loop(PD(900.0, 18.0), plant=([1], [1, 0, 0])))
    assert w.size == 2000 and np.isclose(w[0], 0.03, rtol=1e-12) and np.isclose(w[-1], 3e4, rtol=1e-12)
    np.testing.assert_allclose(np.diff(np.log(w)), np.log(1e6) / 1999, rtol=1e-9)


def test_margins_with_three_crossovers_each_are_the_nearest_ones():
    """(s + 1)(s − 1)² with ρ = σ = 1 (an unstable plant, a stable loop): L crosses −180°
    three times — gain factors 1.22 and 1.75 above 1, 0.92 below — and |L| = 1 three
    times. The margins are the nearest: gm the smallest factor above 1, gm_lower the
    largest below, pm the smallest angle to −1. Independent: python-control's
    stability_margins (returnall; its phase margins 180° + ∠L may be negative, the
    angle to −1 is their absolute value), and the definition of gm: a k + g c h is
    stable for g just below gm and unstable just above."""
    lp = A.loop(twodof.lqr_2dof([1.0], np.poly([-1.0, 1.0, 1.0]), 1.0, 1.0))
    m = A.margins(lp)
    gms, pms, _, wpc, wgc, _ = control.stability_margins(lp.L.to_control(), returnall=True)
    gms, pms, wpc, wgc = (np.asarray(x) for x in (gms, pms, wpc, wgc))
    assert (gms > 1).sum() == 2 and (gms < 1).sum() == 1 and pms.size == 3
    up = gms > 1
    assert np.isclose(m.gm, gms[up].min(), rtol=1e-8)
    assert np.isclose(m.w_gm, wpc[up][np.argmin(gms[up])], rtol=1e-8)
    assert np.isclose(m.gm_lower, gms[~up].max(), rtol=1e-8)
    assert np.isclose(m.pm, np.abs(pms).min(), rtol=1e-8)
    assert np.isclose(m.w_pm, wgc[np.argmin(np.abs(pms))], rtol=1e-8)
    assert m.pm < 0.2 * np.abs(pms).max()                 # the nearest, not any

    def stable(g):
        return np.all(np.roots(poly.add(poly.mul(lp.a, lp.k), g * poly.mul(lp.c, lp.h))).real < 0)
    assert stable(1.0) and stable(0.99 * m.gm) and not stable(1.01 * m.gm)
    assert stable(1.01 * m.gm_lower) and not stable(0.99 * m.gm_lower)


def test_margins_match_python_control(table_3_1_loop):
    m = A.margins(table_3_1_loop)
    gm, pm, sm, wpc, wgc, wms = control.stability_margins(table_3_1_loop.L.to_control(),
                                                          returnall=True)
    assert np.isclose(m.gm_lower, gm[0], rtol=1e-8) and np.isclose(m.w_gm_lower, wpc[0], rtol=1e-8)
    assert np.isclose(m.pm, pm[0], rtol=1e-8) and np.isclose(m.w_pm, wgc[0], rtol=1e-8)
    assert np.isclose(m.w_S, wms[0], rtol=1e-6)
    assert np.isclose(1 / m.S_inf, sm[0], rtol=1e-6)
    assert m.gm == np.inf


@given(coprime_plants("step"), log_weights, log_weights)
def test_margins_satisfy_the_bounds_3_18(plant, rho, sigma):
    """GM >= S/(S-1), gain-reduction margin <= S/(S+1), PM >= 2 asin(1/(2S)) [Wol95]."""
    m = A.margins(A.loop(twodof.lqr_2dof(*plant, rho, sigma)))
    assert m.gm >= m.gm_bound * (1 - 1e-9)
    assert m.gm_lower <= m.gm_lower_bound * (1 + 1e-9)
    assert m.pm >= m.pm_bound - 1e-7


def test_margin_bounds_3_18_are_the_formulas_at_a_hand_computed_S_inf():
    """PD Kp = w², Kd = 2ζw on 1/s² (ζ = 0.3, w = 30): S = s²/(s² + 2ζws + w²), whose peak
    is that of a second-order resonance mirrored in ω, S̄ = 1/(2ζ√(1−ζ²)) = 1.74714 (by
    hand). (3.18) at that S̄, by hand: GM ≥ S̄/(S̄−1), gain reduction ≤ S̄/(S̄+1),
    PM ≥ 2 asin(1/(2S̄)) = 33.259°. The PM itself, by hand: |L(jΩw)| = 1 at
    Ω² = 2ζ² + √(4ζ⁴ + 1), where the angle between L and −1 is atan(2ζΩ) = 33.272° — this
    loop nearly attains the bound, so a bound without its factor 2 (16.6°) or with asin
    replaced fails the value check, where "pm >= pm_bound" alone would still pass."""
    z, w = 0.3, 30.0
    m = A.margins(A.loop(PD(w * w, 2 * z * w), plant=([1], [1, 0, 0])))
    S = 1 / (2 * z * np.sqrt(1 - z * z))
    assert np.isclose(m.S_inf, S, rtol=1e-12)
    assert np.isclose(m.pm_bound, np.degrees(2 * np.arcsin(1 / (2 * S))), rtol=1e-12)
    assert np.isclose(m.pm_bound, 33.259002, atol=1e-6)
    assert np.isclose(m.gm_bound, S / (S - 1), rtol=1e-12)
    assert np.isclose(m.gm_lower_bound, S / (S + 1), rtol=1e-12)
    Om = np.sqrt(2 * z * z + np.sqrt(4 * z ** 4 + 1))
    assert np.isclose(m.pm, np.degrees(np.arctan(2 * z * Om)), rtol=1e-12)
    assert np.isclose(m.w_pm, Om * w, rtol=1e-12)
    assert m.pm - m.pm_bound < 0.02            # the bound is tight here: its value matters
    assert m.gm == np.inf and m.gm_lower == 0.0     # L = (Kd s + Kp)/s² never crosses -180°
    assert A.margin_bounds(1.0) == (np.inf, 0.5, pytest.approx(60.0))   # 2 asin(1/2) = 60°


def test_gain_reduction_margin_is_the_nearest_of_two_crossovers_with_large_loop_gain():
    """1/(s + 1)⁴ with ρ = 1e5, σ = 1e4: L crosses −180° three times, at 0.796 and
    1.788 rad/s with |L| > 1 (gain factors 0.067 and 0.520 put a closed-loop pole on the jω
    axis) and at 3.98 rad/s with |L| < 1. Shrinking the gain, the loop goes unstable at the
    first one reached from 1, the larger factor 0.520 (max over the crossovers, not min).
    Independent: python-control's stability_margins (returnall) on the same L, and the
    definition — a k + g c h has roots ±jω at g = gm_lower, and is stable just above it
    and unstable just below."""
    lp = A.loop(twodof.lqr_2dof([1.0], np.poly([-1.0] * 4), 1e5, 1e4))
    m = A.margins(lp)
    gms, _, _, wpc, _, _ = control.stability_margins(lp.L.to_control(), returnall=True)
    gms, wpc = np.asarray(gms), np.asarray(wpc)
    low = gms < 1
    assert low.sum() == 2                       # the case this test exists for
    i = np.argmax(gms[low])
    assert np.isclose(m.gm_lower, gms[low][i], rtol=1e-8)
    assert np.isclose(m.w_gm_lower, wpc[low][i], rtol=1e-8)
    assert np.isclose(m.gm, gms[~low].min(), rtol=1e-8)
    assert np.isclose(m.gm_lower, 0.52047, atol=1e-5) and m.gm_lower > 5 * gms[low].min()

    def char(g):
        return poly.add(poly.mul(lp.a, lp.k), g * poly.mul(lp.c, lp.h))
    r = np.roots(char(m.gm_lower))
    assert np.min(np.abs(r - 1j * m.w_gm_lower)) < 1e-6 * m.w_gm_lower
    assert np.all(np.roots(char(m.gm_lower * 1.01)).real < 0)
    assert np.any(np.roots(char(m.gm_lower * 0.99)).real > 0)
    assert m.gm_lower <= m.gm_lower_bound


def test_disturbance_weight_is_4_7():
    W = A.disturbance_weight([1], [13.0451, 0, 21.0014], 5.0)
    np.testing.assert_allclose(W.num, [5.0])
    np.testing.assert_allclose(W.den, [13.0451, 0, 21.0014, 0])


def test_disturbance_check_finds_where_pd_fails():
    """PD 900 + 60 s on 1/s^2 with W_s = 2/s^3: |L|/|W_s| = w |60 jw + 900| / 2, which is 1 at
    w = 2.2222e-3 rad/s; below it (3.30) fails (no integral action)."""
    lp = A.loop(PD(900, 60), plant=([1], [1, 0, 0]))
    W = A.disturbance_weight([1], [1, 0, 0], 2.0)
    chk = A.check_disturbance(lp, W, np.logspace(-5, 3, 2000))
    assert not chk.holds
    (lo, hi), = chk.failing
    edge = np.roots([3600, 0, 810000, 0, -4])   # w^2 (900^2 + 3600 w^2) = 4
    edge = edge[(edge.real > 0) & (abs(edge.imag) < 1e-12)].real[0]
    assert np.isclose(lo, 1e-5) and np.isclose(hi, edge, rtol=1e-9)
    pid = A.loop(PID(900, 900, 60), plant=([1], [1, 0, 0]))
    assert A.check_disturbance(pid, W, np.logspace(-5, 3, 2000)).holds


def test_unmodelled_dynamics_check_fails_where_the_uncertainty_is_large(table_3_1_loop):
    """W_c = 20 s/(s + 100): large uncertainty from crossover up; (3.23) must fail where
    |L W_c| >= |1 + L| and hold elsewhere, consistently with a direct evaluation."""
    lp = table_3_1_loop
    W_c = twodof.tf.TransferFunction([20.0, 0.0], [1.0, 100.0])
    w = np.logspace(-2, 5, 3000)
    chk = A.check_unmodelled(lp, W_c, w)
    direct = np.abs(lp.L.freqresp(w) * W_c.freqresp(w)) < np.abs(1 + lp.L.freqresp(w))
    assert chk.holds == bool(np.all(direct))
    inside = np.zeros_like(direct)
    for lo, hi in chk.failing:
        inside |= (w >= lo) & (w <= hi)
    assert np.array_equal(~direct, inside)
    assert not chk.holds


def test_noise_check_in_the_noise_band_and_exact(table_3_1_loop):
    """W_eta = 10 s/(s + 1e4) has |W_eta| >= 1 above ~1e3 rad/s, where |L| ~ 1e-2: (3.33)
    holds; W_eta = 1e4 s/(s + 1e2) reaches the crossover region, where it fails."""
    quiet = twodof.tf.TransferFunction([10.0, 0], [1, 1e4])
    loud = twodof.tf.TransferFunction([1e4, 0], [1, 1e2])
    assert A.check_noise(table_3_1_loop, quiet).holds
    assert A.check_noise(table_3_1_loop, quiet, exact=True).holds
    assert not A.check_noise(table_3_1_loop, loud).holds
    assert not A.check_noise(table_3_1_loop, loud, exact=True).holds


def test_error_response_vanishes_at_the_sine_frequency():
    """Fig. 4.10: the sine design's e/r is zero at w0 and small near it."""
    ctrl = twodof.lqr_2dof([1], [4.2358756, 0.50192, 0.4964], 1e11, 1e4, reference="sine", w0=0.5)
    lp = A.loop(ctrl)
    assert abs(A.error_response(lp, [0.5])[0]) < 1e-9
    assert abs(A.error_response(lp, [0.55])[0]) > 10 * abs(A.error_response(lp, [0.5])[0])


def test_pd_loop_is_analyzed_like_a_2dof_loop():
    lp = A.loop(PD(2000, 200), plant=([1], [13.0451, 0, 21.0014]))
    np.testing.assert_allclose(poly.monic(lp.delta), poly.monic([13.0451, 200, 2021.0014]))
    assert lp.stable and lp.S_inf < 2


def test_loop_needs_a_plant_for_pid():
    with pytest.raises(twodof.errors.DesignError, match="plant"):
        A.loop(PD(1, 1))


def test_to_control_round_trip(table_3_1_loop):
    sys = table_3_1_loop.T.to_control()
    w = np.array([0.3, 30.0, 300.0])
    np.testing.assert_allclose(sys(1j * w), table_3_1_loop.T.freqresp(w), rtol=1e-12)
