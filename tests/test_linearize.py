"""Linear decoupled joint models (twodof.linearize), sec. 2.2."""

import numpy as np
import pytest

from twodof import robots
from twodof.linearize import LinearizeError, joint_models
from twodof.report.compare import compare, load_printed

PRINTED = load_printed()["models"]


@pytest.mark.parametrize("name, keys", [
    ("planar2", ["planar_joint1_den", "planar_joint2_den"]),
    ("scara4", [f"scara_joint{i}_den" for i in range(1, 5)]),
])
def test_regulation_models_give_4_5_4_6_and_table_4_4(name, keys):
    """Derived from the nominal parameters, no load; printed to 4 decimals (rounded)."""
    for m, key in zip(joint_models(robots.load(name, "nominal")), keys):
        for v, p in zip(m.den, PRINTED[key]):
            assert compare(v, p).agrees, (name, m.joint, v, p)


def test_unrounded_scara_inertias_are_those_of_table_a2():
    m = joint_models(robots.load("scara4", "nominal"))
    assert np.isclose(m[0].H_bar, 4.2358756, rtol=1e-12)
    assert np.isclose(m[1].H_bar, 0.841142, rtol=1e-12)


def test_loaded_planar_models_by_hand_from_table_4_1():
    """(4.1)-(4.3) with a load mL at the end of link 2 (inertia JL): H11 = c1 + 2 α cos q2
    is largest at q2 = 0, H22 = m2 lc2² + mL l2² + J2 + JL is constant, and gravity
    G1 = g (m1 lc1 + (m2 + mL) l1) cos q1 + g (m2 lc2 + mL l2) cos(q1 + q2),
    G2 = g (m2 lc2 + mL l2) cos(q1 + q2) are largest at q1 = q2 = 0. With Table 4.1's
    nominal set and mL = 0.6 kg, JL = 3 kg m² this gives H̄11 = 18.42119, Ḡ1 = 32.7026,
    H̄22 = 9.23723, Ḡ2 = 10.829, the models Table 4.3 was designed on."""
    rob = robots.load("planar2", "nominal").with_load(0.6, 3.0)
    p = rob.params
    m1, m2, l1, l2, lc1, lc2, J1, J2, mL, JL, g = (p[k] for k in (
        "m1", "m2", "l1", "l2", "lc1", "lc2", "J1", "J2", "mL", "JL", "g"))
    assert (mL, JL) == (0.6, 3.0)
    alpha = m2 * l1 * lc2 + mL * l1 * l2
    c1 = m1 * lc1 ** 2 + m2 * (l1 ** 2 + lc2 ** 2) + mL * (l1 ** 2 + l2 ** 2) + J1 + J2 + JL
    k2 = g * (m2 * lc2 + mL * l2)
    want = [c1 + 2 * alpha, g * (m1 * lc1 + (m2 + mL) * l1) + k2,
            m2 * lc2 ** 2 + mL * l2 ** 2 + J2 + JL, k2]
    m = joint_models(rob)
    np.testing.assert_allclose([m[0].H_bar, m[0].G_bar, m[1].H_bar, m[1].G_bar], want,
                               rtol=1e-9)
    np.testing.assert_allclose(want, [18.42119, 32.7026, 9.23723, 10.829], rtol=1e-12)


def test_sinusoid_models_of_the_planar_robot_by_hand():
    """Planar robot: c1 = -alpha (2 q1' q2' + q2'^2) sin q2, c2 = alpha q1'^2 sin q2, so with
    the other joint at A sin(w t): joint 1 M2 = 2 alpha w2 A2, M3 = alpha w2^2 A2^2 (the
    q2'^2 term), M1 = H12_bar w2^2 A2; joint 2 M2 = 0, M3 = alpha w1^2 A1^2, M1 = H12_bar w1^2 A1."""
    r = robots.load("planar2", "nominal")
    p = r.params
    alpha = p["m2"] * p["l1"] * p["lc2"]
    H12 = p["m2"] * (p["lc2"] ** 2 + p["l1"] * p["lc2"]) + p["J2"]
    A, w = np.array([0.5, 0.4]), np.array([0.5, 0.8])
    m1, m2 = joint_models(r, "sinusoid", A, w)
    np.testing.assert_allclose([m1.M["M1"], m1.M["M2"], m1.M["M3"]],
                               [H12 * w[1] ** 2 * A[1], 2 * alpha * w[1] * A[1],
                                alpha * w[1] ** 2 * A[1] ** 2], rtol=1e-9)
    np.testing.assert_allclose([m2.M["M1"], m2.M["M2"], m2.M["M3"]],
                               [H12 * w[0] ** 2 * A[0], 0.0, alpha * w[0] ** 2 * A[0] ** 2],
                               rtol=1e-9, atol=1e-12)
    assert np.isclose(m1.den[2], m1.M["M1"] + m1.M["M3"] + 21.0014, rtol=1e-9)


def test_held_joints_contribute_nothing_to_the_sinusoid_model():
    r = robots.load("scara4", "nominal")
    reg = joint_models(r)
    sin = joint_models(r, "sinusoid", [0.5, 0.4, 0, 0], [0.5, 0.8, 0, 0])
    np.testing.assert_allclose(sin[2].den, reg[2].den)        # d3 decoupled from 1, 2
    assert sin[0].den[1] > 0 and sin[1].den[1] == 0


def test_bad_arguments_are_named():
    r = robots.load("planar2", "nominal")
    with pytest.raises(LinearizeError, match="mode"):
        joint_models(r, "tracking")
    with pytest.raises(LinearizeError, match="amplitudes"):
        joint_models(r, "sinusoid")
    with pytest.raises(LinearizeError, match="shape"):
        joint_models(r, "sinusoid", [1, 2, 3], [1, 2, 3])


def test_the_bounds_of_a_7_joint_arm_are_not_below_a_dense_search():
    """Panda (7 joints, over its joint limits): H̄ii and Ḡi from the default search (4096
    Sobol points, corners, pattern search) against the maximum over 2^16 further Sobol
    points and their own pattern search. The bound may not be lower than what the denser
    search finds (a bound below the true maximum would not be one); it is what the
    denser search finds to 1e-6 or above it."""
    pytest.importorskip("pinocchio")
    from twodof.linearize import maximize
    r = robots.load("panda")
    models = joint_models(r)
    fast = np.array([m.H_bar for m in models] + [m.G_bar for m in models])

    def terms(Q):
        H, b = r.terms(Q)
        return np.concatenate([np.diagonal(H, axis1=-2, axis2=-1), b], axis=-1)
    dense, _ = maximize(terms, r.joint_limits, n_random=2 ** 16, refine=8, seed=11)
    assert np.all(fast >= dense * (1 - 1e-6)), (fast, dense)
    # and each bound is attained: the configuration it reports gives the value
    for i, m in enumerate(models):
        H, b = r.terms(m.at["H"])
        assert np.isclose(H[i, i], m.H_bar, rtol=1e-12)
        assert np.isclose(abs(r.gravity(m.at["G"])[i]), m.G_bar, rtol=1e-12)
