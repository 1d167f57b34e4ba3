"""report.digital: Table B.1's six methods checked by their definitions, Table 4.8's
gains and the bench's digital PID against appendix C's InitPID and (B.5)."""

import cmath
import tomllib
from importlib import resources

import numpy as np
import pytest

from twodof import robots
from twodof.design import lqr_2dof
from twodof.discrete import METHODS
from twodof.control.digitize import discretize
from twodof.linearize import joint_models
from twodof.report import digital as D
from twodof.report.html import overlap
from twodof.report.sections import Context
from twodof.sim.scenario import load_scenario

PRINTED = tomllib.loads(resources.files("twodof.report").joinpath("printed.toml").read_text())


@pytest.fixture(scope="module")
def joint1():
    m = joint_models(robots.load("scara4", "nominal"))[0]
    return lqr_2dof(*m, 1e11, 1e4)


@pytest.mark.parametrize("method", METHODS)
def test_each_method_meets_its_definition_and_a_changed_coefficient_does_not(joint1, method):
    dc = discretize(joint1, D.T, method)
    assert D._check(method, joint1.h, joint1.k, dc.h, dc.k) <= D.TOL_DEFINITION
    assert D._check(method, joint1.q, joint1.k, dc.q, dc.k) <= D.TOL_DEFINITION
    for i in range(3):                              # any coefficient 1e-6 off is seen
        h = np.array(dc.h, float)
        h[i] *= 1 + 1e-6
        assert D._check(method, joint1.h, joint1.k, h, dc.k) > 10 * D.TOL_DEFINITION, i


def test_the_step_response_integrated_here_is_that_of_the_transfer_function():
    # 1/(s + 2): y(t) = (1 − e^{−2t})/2; impulse g(t) = e^{−2t}
    t = np.arange(D.N_SAMPLES) * D.T
    assert np.allclose(D._response([1.0], [1.0, 2.0], "step"), (1 - np.exp(-2 * t)) / 2,
                       rtol=1e-11, atol=1e-14)
    assert np.allclose(D._response([1.0], [1.0, 2.0], "impulse"), np.exp(-2 * t), rtol=1e-11)


def test_init_pid_is_the_oberon_listing_of_appendix_c():
    # the statements of InitPID with Kp = 4000, Kd = 60, Ki = 800, N = 3, Ts = 0.001,
    # worked by hand: Td = 0.015, beta = 0.015/0.018 = 5/6, gamma = 2.5
    a = D.init_pid(4000.0, 60.0, 800.0, 3.0, 0.001)
    assert a["alfa1"] == pytest.approx(4000 * 3.5)
    assert a["alfa2"] == pytest.approx(0.8 - (11 / 6) * 4000 - 2 * 4000 * 2.5)
    assert a["alfa3"] == pytest.approx(4000 * 5 / 6 - 0.8 * 5 / 6 + 4000 * 2.5)
    assert (a["alfa4"], a["alfa5"]) == pytest.approx((-11 / 6, 5 / 6))


def test_the_exact_b5_discretization_is_b5_with_its_two_substitutions():
    """num/den of pid_b5_exact at points z against G(s) of (B.5) evaluated there with the
    integral's s = (z − 1)/T and the derivative's s = (z − 1)/(T z)."""
    Kp, Ki, Kd, N, T = 4000.0, 800.0, 60.0, 3.0, 0.001
    num, den = D.pid_b5_exact("4000", "800", "60", "3", "0.001")
    assert den[0] == 1
    Ti, Td = Kp / Ki, Kd / Kp
    for z in (cmath.exp(1j * w * T) for w in (0.3, 10.0, 700.0, 2500.0)):
        s_i, s_d = (z - 1) / T, (z - 1) / (T * z)
        G = Kp * (1 + 1 / (Ti * s_i) + Td * s_d / (1 + Td * s_d / N))
        ours = np.polyval([float(c) for c in num], z) / np.polyval([float(c) for c in den], z)
        assert abs(ours - G) <= 1e-10 * abs(G)


def test_table_4_8_is_what_the_bench_scenario_runs():
    pr = PRINTED["table_4_8"]
    c = load_scenario("scara-bench").controllers
    for j in (0, 1):
        assert (c["pd"].spec.Kp[j], c["pd"].spec.Kd[j]) == (float(pr["pd_Kp"][j]),
                                                           float(pr["pd_Kd"][j]))
        assert (c["pid"].spec.Kp[j], c["pid"].spec.Kd[j], c["pid"].spec.Ki[j]) == (
            float(pr["pid_Kp"][j]), float(pr["pid_Kd"][j]), float(pr["pid_Ki"][j]))
    ic = PRINTED["appendix_c_pid"]
    assert c["pid"].spec.N == float(ic["N"])
    assert [float(x) for x in ic["Kp"]] == [float(x) for x in pr["pid_Kp"]]


@pytest.fixture(scope="module")
def sections(tmp_path_factory):
    ctx = Context(out=tmp_path_factory.mktemp("digital"))
    return D.table_b_1(ctx), D.table_4_8(ctx)


def test_every_claim_of_the_digital_sections_holds_and_compares_outputs_only(sections):
    claims = [c for s in sections for c in s.claims]
    assert len(claims) == len(METHODS) + 4
    assert all(c.holds and c.cls == "quantitative" for c in claims), \
        [c.text for c in claims if not c.holds]
    for c in claims:
        assert c.inputs and c.compared and overlap(c) == [], c.text


def test_the_forward_difference_leading_coefficient_is_an_input_not_a_result(sections):
    fwd = next(c for c in sections[0].claims if "forward difference" in c.text)
    h0 = next(v for k, v in fwd.inputs.items() if k == "h(s)")[0]
    assert h0 not in fwd.compared.values()
    assert "3 of its coefficients equal an analog one" in fwd.detail


def test_the_pid_rows_show_init_pid_and_exact_b5_beside_the_bench_controller(sections):
    html = "".join(sections[1].body)
    assert "14000" in html                      # α1 = Kp (1 + γ) = 4000 · 3.5
    assert "-1.83333333333333" in html          # α4 = −(1 + β), β = 5/6
    assert "InitPID" in html and "(B.5) exact" in html
