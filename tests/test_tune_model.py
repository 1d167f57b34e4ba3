"""What the design page computes (twodof.tune.model), without a browser."""

import math

import numpy as np
import pytest
from scipy import signal

from twodof import analysis as A
from twodof import robots
from twodof.design import lqr_2dof
from twodof.errors import TwoDOFError
from twodof.report.compare import compare, load_printed
from twodof.tune import model as M


def test_evaluate_is_lqr_2dof_and_its_loop():
    v = M.evaluate(M.Inputs(num=(1.0,), den=(1.0, 0.0, 0.0), rho=1e11, sigma=1e4))
    c = lqr_2dof([1.0], [1.0, 0.0, 0.0], 1e11, 1e4)
    for n in ("h", "q", "k"):
        assert np.array_equal(getattr(v.ctrl, n), getattr(c, n))
    assert v.margins.S_inf == A.loop(c).S_inf


def test_robot_plant_is_the_decoupled_model_by_hand_and_as_printed():
    """SCARA joint 2 from Table A.2 by hand: H22 = aux3 = J2 + J3 + J4 + JL + m2 lc2²
    + (m3 + m4 + mL) l2² (A.3)-(A.4), constant, and no gravity on a vertical axis, so the
    model (2.8) is 1/(H22 s²) = 1/(0.841142 s²), printed 0.8411 in Table 4.4. Planar
    joint 1, printed (4.5): 13.0451 s² + 21.0014."""
    num, den, label = M.robot_plant("scara4", 1)
    p = robots.load("scara4", "nominal").params
    H22 = (p["J2"] + p["J3"] + p["J4"] + p["JL"] + p["m2"] * p["lc2"] ** 2
           + (p["m3"] + p["m4"] + p["mL"]) * p["l2"] ** 2)
    assert num == (1.0,)
    np.testing.assert_allclose(den, [H22, 0.0, 0.0], rtol=1e-12)
    assert np.isclose(H22, 0.841142, rtol=1e-12)
    printed = load_printed()["models"]
    assert all(compare(v, s).agrees for v, s in zip(den, printed["scara_joint2_den"]))
    assert label == "scara4 joint 2 (theta2): 0.841142 s² + 0, (2.8)"
    num, den, _ = M.robot_plant("planar2", 0)
    assert num == (1.0,)
    assert all(compare(v, s).agrees for v, s in zip(den, printed["planar_joint1_den"]))


def test_bandwidth_is_where_T_falls_to_its_dc_gain_over_root_two():
    v = M.evaluate(M.Inputs(num=(1.0,), den=(1.0, 0.0, 0.0), rho=1e11, sigma=1e4))
    wb = v.bandwidth
    assert v.loop.T.mag([wb])[0] == pytest.approx(1 / math.sqrt(2), rel=1e-9)
    w = np.logspace(-3, math.log10(wb) - 1e-6, 400)
    assert np.all(v.loop.T.mag(w) > 1 / math.sqrt(2))     # the first crossing, not any


def test_step_response_matches_scipy_step_of_T_and_rejects_the_disturbance():
    v = M.evaluate(M.Inputs(num=(1.0,), den=(1.0, 0.0, 0.0), rho=1e11, sigma=1e4,
                            disturbance=2.0))
    t = v.time["t"]
    _, y = signal.step((v.loop.T.num, v.loop.T.den), T=t)
    np.testing.assert_allclose(v.time["y"], y, atol=1e-9)
    assert v.time["y"][-1] == pytest.approx(1.0, abs=1e-6)
    # robust zero error (internal model, 3.52): the disturbance's effect dies out
    assert abs(v.time["yd"][-1]) < 1e-3 * np.max(np.abs(v.time["yd"]))


def test_ramp_design_tracks_a_ramp_with_zero_error():
    v = M.evaluate(M.Inputs(num=(1.0,), den=(1.0, 0.0, 0.0), rho=1e9, sigma=1e4,
                            reference="ramp"))
    e = v.time["r"] - v.time["y"]
    assert abs(e[-1]) < 1e-4 * v.time["r"][-1]


def test_baseline_pd_without_filter_has_no_effort_curve_not_a_wrong_one():
    v = M.evaluate(M.Inputs(num=(1.0,), den=(1.0, 0.0, 0.0), rho=1e11, sigma=1e4,
                            baseline="pd"))
    assert np.all(np.isnan(v.baseline["time"]["u"]))      # an impulse for a step
    assert np.all(np.isfinite(v.baseline["time"]["y"]))


@pytest.mark.parametrize("text, what", [("1 x 0", "cannot parse 'x' as a number"),
                                        ("", "no numbers given"),
                                        ("1 inf", "must be finite, got 'inf'")])
def test_parse_numbers_names_the_field(text, what):
    with pytest.raises(M.TuneInputError, match=f"a\\(s\\): .*{what}"):
        M.parse_numbers(text, "a(s)")


@pytest.mark.parametrize("num, den, rho, match", [
    ((1.0, 0.0, 0.0), (1.0, 0.0, 0.0), 1e11, "improper plant"),
    ((1.0, 1.0), (1.0, 1.0, 0.0), 1e11, "not coprime: common factor s \\+ 1"),
    ((1.0,), (1.0, 0.0, 0.0), -1.0, "rho must be finite and > 0"),
])
def test_bad_design_inputs_raise_errors_naming_the_problem(num, den, rho, match):
    with pytest.raises(TwoDOFError, match=match):
        M.evaluate(M.Inputs(num=num, den=den, rho=rho, sigma=1e4))


def test_a_slow_sine_keeps_the_transient_resolved_and_says_the_axis_is_short():
    # ω0 = 0.001 rad/s: three periods are 18850 s, the closed loop's fastest mode 68 rad/s
    v = M.evaluate(M.Inputs(num=(1.0,), den=(1.0, 0.0, 0.0), rho=1e11, sigma=1e4,
                            reference="sine", w0=0.001, disturbance=1.0))
    t = v.time["t"]
    fast = float(np.max(np.abs(v.loop.poles)))
    assert (t[1] - t[0]) * fast <= 0.2 + 1e-12            # 5 samples per 1/|p| at least
    # the disturbance peak is the step response's (scipy, on a fine grid of its own)
    tf = np.linspace(0, 2.0, 20001)
    _, yd = signal.step((np.polymul(v.loop.c, v.loop.k), v.loop.delta), T=tf)
    assert np.max(np.abs(v.time["yd"])) == pytest.approx(np.max(np.abs(yd)), rel=1e-3)
    assert "before 1.88e+04 s" in v.time["note"]
