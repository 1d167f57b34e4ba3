"""The 2DOF design (twodof.design): dissertation tables, design identities,
internal model principle, and LQR poles against scipy's Riccati solver."""

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import linalg

import twodof
from twodof import poly, robots
from twodof.analysis import loop
from twodof.design import check_plant
from twodof.errors import DesignError, PlantError, WeightError
from twodof.linearize import joint_models
from twodof.report.compare import compare, load_printed

from strategies import coprime_plants, log_weights

PRINTED = load_printed()


def _assert_printed(ctrl, table, suffix=""):
    for name in ("h", "q", "k"):
        for v, p in zip(getattr(ctrl, name), table[f"{name}{suffix}"]):
            c = compare(v, p)
            assert c.truncated, f"{name}{suffix}: {v!r} does not truncate to printed {p}"


def test_table_3_1_to_every_printed_digit():
    """Table 3.1: 1/s^2, step, rho = 1e11, sigma = 1e4 (sec. 3.7.1)."""
    ctrl = twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4)
    _assert_printed(ctrl, PRINTED["table_3_1"])


def test_table_4_6_to_every_printed_digit_with_the_unrounded_scara_model():
    """Table 4.6 from the SCARA nominal model (Table A.2): H11 = 4.2358756, H22 = 0.841142.
    The printed Table 4.4 rounds these; the unrounded ones give every digit."""
    models = joint_models(robots.load("scara4", "nominal"))
    for j in (0, 1):
        ctrl = twodof.lqr_2dof(*models[j], 1e11, 1e4)
        _assert_printed(ctrl, PRINTED["table_4_6"], str(j + 1))


@pytest.mark.parametrize("joint, a2, tol", [(1, 4.2359, 1e-5), (2, 0.8411, 2e-4)])
def test_table_4_6_with_the_rounded_table_4_4_model_differs_only_by_rounding(joint, a2, tol):
    """With the printed (rounded) models the designs differ by ~3e-6 / ~3e-5: the rounding."""
    ctrl = twodof.lqr_2dof([1], [a2, 0, 0], 1e11, 1e4)
    t = PRINTED["table_4_6"]
    rel = [compare(v, p).rel_diff for n in "hqk" for v, p in zip(getattr(ctrl, n), t[f"{n}{joint}"])]
    assert max(rel) < tol
    assert max(rel) > 1e-7      # and the rounding is really what differs


def test_table_4_3_follows_from_the_loaded_nominal_models_except_a_k1_typo():
    """Table 4.3 needs the nominal planar model with mL = 0.6, JL = 3; printed k1 = 52.9512
    where the method gives 52.95000 (a typo: every other digit of the table agrees)."""
    models = joint_models(robots.load("planar2", "nominal").with_load(0.6, 3.0))
    t = PRINTED["table_4_3"]
    for j, m in enumerate(models, start=1):
        ctrl = twodof.lqr_2dof(*m, 1e11, 1e4)
        for name in "hqk":
            for i, (v, p) in enumerate(zip(getattr(ctrl, name), t[f"{name}{j}"])):
                if (name, j, i) == ("k", 1, 1):
                    assert np.isclose(v, _k1_by_riccati(m), rtol=1e-9)
                    assert not compare(v, p).agrees
                else:
                    assert compare(v, p).truncated, (name, j, i, v, p)


def _care_poles(c, a, rho):
    """Closed-loop LQR poles of c/a from scipy's Riccati solver on a controllable canonical
    realization, state weight rho C^T C (output weight rho), input weight 1 (3.50)."""
    c, a = np.asarray(c, float), np.asarray(a, float)
    n = a.size - 1
    an = a / a[0]
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1, :] = -an[1:][::-1]
    B = np.zeros((n, 1))
    B[-1, 0] = 1.0
    C = np.zeros((1, n))
    C[0, :c.size] = (c / a[0])[::-1]
    P = linalg.solve_continuous_are(A, B, rho * C.T @ C, np.eye(1))
    return np.linalg.eigvals(A - B @ B.T @ P)


def _k1_by_riccati(m, rho=1e11, sigma=1e4):
    """The s coefficient κ of k = s² + κ s for the plant 1/(H s² + G), derived: δ = a k + c h
    = H s⁴ + H κ s³ + ... (c h has degree 2), and δ = H δ̄F q̂ (3.5), so κ is minus the sum
    of the roots of δ̄F (the LQR poles of the extended plant ā = a s, (3.55), here from
    scipy's Riccati solver) and of q̂ (the real part of the observer pair: the stable roots
    of a(s) a(−s) + σ c(s) c(−s), from numpy)."""
    a = np.array([m.H_bar, 0.0, m.G_bar])
    lqr = _care_poles([1.0], np.append(a, 0.0), rho)
    obs = np.roots(np.polyadd(np.polymul(a, a * [1, -1, 1]), [sigma]))
    obs = obs[obs.real < 0]
    return float(-(lqr.sum().real + obs.real.mean()))


def test_chapter_5_poles_come_from_the_separate_variant():
    """Sec. 5.3.3 prints [-125.74 +- 125.74j; -10]: (3.56) with delta_r = s + 10."""
    ctrl = twodof.lqr_2dof([1], [1, 0, 0], 1e9, 1e4, poles="separate", delta_r=[1, 10])
    got = np.sort_complex(ctrl.closed_loop_poles)
    np.testing.assert_allclose(got, np.sort_complex([-125.74 - 125.74j, -125.74 + 125.74j, -10]),
                               atol=5e-3)
    ext = twodof.lqr_2dof([1], [1, 0, 0], 1e9, 1e4)
    assert np.max(np.abs(ext.closed_loop_poles)) < 40       # (3.55) gives slow poles instead


def _check_design(c, a, ctrl, p_r):
    d = ctrl.data
    # (3.55): the extended spectral factor times its mirror is the factorized polynomial
    rho = d.rho
    Delta = poly.add(poly.mul(d.a_bar, poly.mirror(d.a_bar)), rho * poly.mul(c, poly.mirror(c)))
    assert poly.relative_residual(poly.mul(d.delta_F_bar, poly.mirror(d.delta_F_bar)), Delta) < 1e-12
    assert np.all(poly.roots(d.delta_F_bar).real < 0)
    lhs = poly.add(poly.mul(d.a_bar, d.k_bar), poly.mul(c, ctrl.h))
    rhs = poly.mul(d.delta_F_bar, d.q_hat)
    # rhs is a product of stable polynomials with positive leading coefficient: every
    # coefficient is positive, so a coefficient-wise relative comparison is meaningful.
    assert np.all(rhs > 0)
    np.testing.assert_allclose(lhs, rhs, rtol=1e-9, atol=0)
    # internal model principle (3.37): p_r divides k and h - q
    poly.divide(ctrl.k, p_r, rtol=1e-9)
    poly.divide(poly.sub(ctrl.h, ctrl.q), p_r, rtol=1e-9)
    lp = loop(ctrl)
    assert lp.stable
    assert ctrl.proper
    w = np.logspace(-2, 3, 50)
    np.testing.assert_allclose(lp.S.freqresp(w) + lp.C.freqresp(w), 1.0, rtol=0, atol=1e-9)
    return lp


@given(coprime_plants("step"), log_weights, log_weights)
def test_robust_design_identities_for_step_references(plant, rho, sigma):
    c, a = plant
    ctrl = twodof.lqr_2dof(c, a, rho, sigma, reference="step")
    lp = _check_design(c, a, ctrl, [1.0, 0.0])
    assert np.isclose(lp.T.dcgain(), 1.0, rtol=1e-9)                   # T(0) = 1


@given(coprime_plants("ramp"), log_weights, log_weights)
def test_robust_design_identities_for_ramp_references(plant, rho, sigma):
    c, a = plant
    ctrl = twodof.lqr_2dof(c, a, rho, sigma, reference="ramp")
    lp = _check_design(c, a, ctrl, [1.0, 0.0, 0.0])
    # e/r = (a k + c (h - q)) / delta has a double zero at s = 0 (3.36)
    poly.divide(lp.E.num, [1.0, 0.0, 0.0], rtol=1e-9)


@given(st.floats(0.2, 5.0).flatmap(lambda w0: st.tuples(st.just(w0), coprime_plants("sine", w0))),
       log_weights, log_weights)
def test_robust_design_identities_for_sine_references(w0_plant, rho, sigma):
    w0, (c, a) = w0_plant
    ctrl = twodof.lqr_2dof(c, a, rho, sigma, reference="sine", w0=w0)
    lp = _check_design(c, a, ctrl, [1.0, 0.0, w0 ** 2])
    poly.divide(lp.E.num, [1.0, 0.0, w0 ** 2], rtol=1e-9)   # e/r blocks the sine (3.36)


@pytest.mark.parametrize("rho", [1.0, 1e3, 1e6, 1e9, 1e11, 1e13])
@pytest.mark.parametrize("num, den", [([1.0], [1.0, 0.0, 0.0]),
                                      ([1.0], [3.5, 0.0, 34.3]),
                                      ([2.0, 1.0], [1.0, 3.0, -2.0, 5.0]),
                                      ([1.0, -1.0, 4.0], [0.5, 1.0, 2.0, 3.0, 1.0])])
def test_lqr_poles_agree_with_scipy_riccati(num, den, rho):
    """(3.50) against solve_continuous_are (see _care_poles)."""
    care = np.sort_complex(_care_poles(num, den, rho))
    ours = np.sort_complex(twodof.lqr_poles(np.asarray(num, float), np.asarray(den, float), rho))
    np.testing.assert_allclose(ours, care, rtol=1e-8)


def test_observer_poles_and_their_reduced_order_selection():
    """On 1/s² with σ = 10⁴: a(s) a(−s) + σ c(s) c(−s) = s⁴ + 10⁴, whose stable roots are
    10 e^{±3jπ/4} = 5√2 (−1 ± j); the reduced observer keeps the real part, −5√2."""
    full = twodof.observer_poles([1], [1, 0, 0], 1e4)
    r = 5 * np.sqrt(2)
    np.testing.assert_allclose(np.sort_complex(full), [-r - r * 1j, -r + r * 1j], rtol=1e-14)
    np.testing.assert_allclose(twodof.observer_poles([1], [1, 0, 0], 1e4, reduced=True), [-r],
                               rtol=1e-14)


def test_lcm_variant_removes_common_modes():
    """a = s^2 already contains the step mode: lcm gives a_bar = a, p_r_bar = 1 (3.53)."""
    ctrl = twodof.lqr_2dof([1], [1, 0, 0], 1e6, 1e3, a_bar="lcm")
    assert ctrl.data.p_r_bar.tolist() == [1.0]
    assert poly.degree(ctrl.k) == 1             # k = k_bar, no extra integrator
    lp = loop(ctrl)
    assert lp.stable
    poly.divide(poly.sub(ctrl.h, ctrl.q), [1, 0], rtol=1e-9)   # h - q still has the mode


def test_minimal_h_hat_gives_the_zero_error_controller_derived_by_hand():
    """1/s², step, ρ = 1e11, σ = 1e4, by hand: ā ā* + ρ = ρ − s⁶, whose stable factor is
    the Butterworth δ̄F = (s + w)(s² + w s + w²), w = ρ^(1/6); q̂ = s + r, r = 5√2 (the
    real part of the observer pair, test_observer_poles_...). δ = a k + c h = s² k + h
    = δ̄F q̂ = s⁴ + (2w + r) s³ + (2w² + 2wr) s² + (w³ + 2w² r) s + w³ r, so k = s (s + 2w + r)
    and h is its lower three coefficients — whatever fixes the free constant of (3.58).
    With q̄ of least degree (a constant) T = c q̄ q̂/(δ̄F q̂) = q̄/δ̄F, and T(0) = 1 gives
    q = w³ (s + r): one degree below the monic choice's q, and h − q = p_r ĥ vanishes at
    s = 0 (h(0) = q(0) = w³ r, the internal model (3.60))."""
    w, r = 1e11 ** (1 / 6), 5 * np.sqrt(2)
    b = twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4, h_hat="minimal")
    np.testing.assert_allclose(b.k, [1.0, 2 * w + r, 0.0], rtol=1e-12)
    np.testing.assert_allclose(b.h, [2 * w * w + 2 * w * r, w ** 3 + 2 * w * w * r, w ** 3 * r],
                               rtol=1e-12)
    np.testing.assert_allclose(b.q, [w ** 3, w ** 3 * r], rtol=1e-12)
    np.testing.assert_allclose(b.data.q_bar, [w ** 3], rtol=1e-12)
    a = twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4)
    assert poly.degree(a.q) == 2 and not np.allclose(a.q[-2:], b.q, rtol=1e-6)
    assert np.isclose(loop(b).T.dcgain(), 1.0)


def test_a_negative_leading_coefficient_is_moved_to_the_numerator_with_the_plant_unchanged():
    """c/a = 1/(−2 s² − 3) is −1/(2 s² + 3): both polynomials change sign (3.2)."""
    c, a = check_plant([1], [-2, 0, -3])
    assert c.tolist() == [-1.0] and a.tolist() == [2.0, 0.0, 3.0]
    flipped = twodof.lqr_2dof([-1], [-1, 0, 0], 1e11, 1e4)
    plain = twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4)
    for n in "hqk":
        np.testing.assert_allclose(getattr(flipped, n), getattr(plain, n), rtol=1e-12)


def test_placement_on_a_plant_with_a_non_monic_denominator():
    """1/(2 s²): a k + c h has the leading coefficient 2 of a (k monic), so δ = 2 δ̂ q̂ by
    hand, for (3.41) with poles −3 ± 4j, observer −20 (T = 25/(s² + 6 s + 25), T(0) = 1),
    and for the robust form with poles −10, −20, −30, observer −40."""
    ctrl = twodof.place_2dof([1], [2, 0, 0], poles=[-3 + 4j, -3 - 4j], observer_roots=[-20])
    lp = loop(ctrl)
    np.testing.assert_allclose(lp.delta, 2 * poly.mul([1, 6, 25], [1, 20]), rtol=1e-12)
    assert np.isclose(lp.T(2j), 25.0 / ((2j) ** 2 + 6 * 2j + 25))
    ctrl = twodof.place_2dof([1], [2, 0, 0], poles=[-10, -20, -30], observer_roots=[-40],
                             reference="step")
    np.testing.assert_allclose(loop(ctrl).delta, 2 * np.poly([-10, -20, -30, -40]), rtol=1e-12)


def test_a_design_identity_that_does_not_hold_is_a_warning(monkeypatch):
    """(3.57) is checked on the solution actually used: an h off by 1e-6 (as a solver
    losing digits would give) is an AccuracyWarning naming the identity, not silence."""
    from twodof.errors import AccuracyWarning
    solve = poly.diophantine
    calls = []

    def off(*a, **k):
        x, y = solve(*a, **k)
        calls.append(1)
        return (x, y * (1 + 1e-6)) if len(calls) == 1 else (x, y)
    monkeypatch.setattr(poly, "diophantine", off)
    with pytest.warns(AccuracyWarning) as seen:
        twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4)
    said = [str(w.message) for w in seen]
    assert any("(3.57)" in m and "1.0e-06" in m for m in said), said


def test_proper_means_h_and_q_both_of_degree_at_most_deg_k():
    """(3.4). The ideal PD Kp + Kd s is improper; the PID with a filtered derivative
    (B.5) is proper."""
    P = twodof.PolynomialController
    assert P(h=[1, 2], q=[3], k=[1, 1]).proper
    assert not P(h=[1, 2], q=[1], k=[1]).proper and not P(h=[1], q=[1, 2], k=[1]).proper
    assert not twodof.PD(900, 60).proper and twodof.PID(900, 900, 60, N=10).proper


def test_user_observer_roots_are_used():
    ctrl = twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4, observer_roots=[-50.0])
    np.testing.assert_allclose(ctrl.observer_poles, [-50.0])
    np.testing.assert_allclose(ctrl.data.q_hat, [1.0, 50.0])


def test_pole_placement_3_38_to_3_43():
    ctrl = twodof.place_2dof([1], [1, 0, 0], poles=[-3 + 4j, -3 - 4j], observer_roots=[-20])
    lp = loop(ctrl)
    np.testing.assert_allclose(poly.monic(lp.delta), poly.mul([1, 6, 25], [1, 20]), rtol=1e-12)
    assert np.isclose(lp.T.dcgain(), 1.0)
    # T = alpha c / delta_hat: the observer root cancels
    assert np.isclose(lp.T(2j), 25.0 / ((2j) ** 2 + 6 * 2j + 25))


def test_robust_pole_placement_with_given_poles():
    ctrl = twodof.place_2dof([1], [1, 0, 0], poles=[-10, -20, -30], observer_roots=[-40],
                             reference="step")
    np.testing.assert_allclose(np.sort(ctrl.closed_loop_poles.real), [-30, -20, -10])
    poly.divide(ctrl.k, [1, 0])


def test_controller_arrays_are_read_only():
    ctrl = twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4)
    with pytest.raises(ValueError):
        ctrl.h[0] = 0.0
    with pytest.raises(AttributeError):
        ctrl.h = np.zeros(3)


@pytest.mark.parametrize("kwargs, err, msg", [
    (dict(num=[1, 1], den=[1, 3, 2]), PlantError, "not coprime"),
    (dict(num=[1, 0, 0], den=[1, 0, 0]), PlantError, "improper"),
    (dict(rho=0.0), WeightError, "rho"),
    (dict(rho=-1.0), WeightError, "rho"),
    (dict(sigma=float("nan")), WeightError, "sigma"),
    (dict(reference="sine"), DesignError, "w0"),
    (dict(reference="cubic"), DesignError, "unknown reference"),
    (dict(reference=[1, 1]), DesignError, "imaginary axis"),
    (dict(poles="separate"), DesignError, "delta_r"),
    (dict(poles="separate", delta_r=[1, -10]), DesignError, "left half plane"),
    (dict(num=[1, 0], den=[1, 2, 1]), DesignError, "reference mode"),
    (dict(observer_roots=[1.0]), DesignError, "left half plane"),
])
def test_bad_input_is_named(kwargs, err, msg):
    args = dict(num=[1], den=[1, 0, 0], rho=1e11, sigma=1e4)
    args.update(kwargs)
    with pytest.raises(err, match=msg):
        twodof.lqr_2dof(args.pop("num"), args.pop("den"), args.pop("rho"), args.pop("sigma"),
                        **args)
