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
    # G_1 is zero (joint 1 turns about the vertical): terms() gives rounding noise there,
    # ~1e-14 N m, so each bound is held to 1e-12 of the largest of its kind as well
    floor = 1e-12 * np.repeat([dense[:r.n].max(), dense[r.n:].max()], r.n)
    assert np.all(fast >= dense * (1 - 1e-6) - floor), (fast, dense)
    # and each bound is attained: the configuration it reports gives the value
    for i, m in enumerate(models):
        H, b = r.terms(m.at["H"])
        assert np.isclose(H[i, i], m.H_bar, rtol=1e-12)
        assert np.isclose(abs(r.gravity(m.at["G"])[i]), m.G_bar, rtol=1e-12)


# ------------------------------------------------------------------ the search that scales

def _earlier_search(r):
    """The bounds as joint_models found them before bound_terms (the previous commit's
    code, kept as linearize.maximize): all of H and b from terms(), every function in
    every step of one pattern search."""
    from twodof.linearize import maximize

    def terms(Q):
        H, b = r.terms(Q)
        return np.concatenate([np.diagonal(H, axis1=-2, axis2=-1), b], axis=-1)
    return maximize(terms, r.joint_limits)[0]


SHIPPED_ROBOTS = [("planar2", lambda: robots.load("planar2", "nominal")),
                  ("planar2 loaded", lambda: robots.load("planar2", "nominal").with_load(0.6, 3.0)),
                  ("scara4", lambda: robots.load("scara4", "nominal")),
                  ("scara4 real", lambda: robots.load("scara4", "real")),
                  ("ur3", lambda: robots.load("ur3")), ("ur5", lambda: robots.load("ur5")),
                  ("ur10", lambda: robots.load("ur10")), ("panda", lambda: robots.load("panda"))]


@pytest.mark.parametrize("name, make", SHIPPED_ROBOTS, ids=[n for n, _ in SHIPPED_ROBOTS])
def test_the_bounds_are_those_of_the_earlier_search_on_every_shipped_robot(name, make):
    """H̄ii and Ḡi of joint_models equal the earlier search's to 1e-12 relative (observed
    <= 8e-14), where a value is below 1e-12 of the largest of its kind it is rounding
    noise around zero (G of a joint about the vertical: ~1e-14 N m there, 0 here)."""
    if name in ("ur3", "ur5", "ur10", "panda"):
        pytest.importorskip("pinocchio")
    r = make()
    models = joint_models(r)
    new = np.array([m.H_bar for m in models] + [m.G_bar for m in models])
    old = _earlier_search(r)
    floor = 1e-12 * np.repeat([old[:r.n].max(), old[r.n:].max()], r.n)
    np.testing.assert_allclose(new, old, rtol=1e-12, atol=0.0 + floor.max())
    assert np.all(np.abs(new - old) <= 1e-12 * np.abs(old) + floor)


def _pin_arm(n, seed):
    pin = pytest.importorskip("pinocchio")
    from twodof.robots.urdf import random_chain_urdf
    text = random_chain_urdf(n, seed)
    m = pin.buildModelFromXML(text)
    return pin, m, m.createData(), robots.from_urdf(text)


def _pin_terms(pin, m, d, Q):
    """Diagonal of Pinocchio's crba and its rnea(q, 0, 0) (gravity) at the rows of Q."""
    nq2 = [jm.nq == 2 for jm in list(m.joints)[1:]]
    out = np.empty((Q.shape[0], 2 * Q.shape[1]))
    z = np.zeros(Q.shape[1])
    for k, q in enumerate(Q):
        qp = np.concatenate([[np.cos(v), np.sin(v)] if c else [v] for v, c in zip(q, nq2)])
        out[k, :Q.shape[1]] = np.diag(pin.crba(m, d, qp))
        out[k, Q.shape[1]:] = pin.rnea(m, d, qp, z, z)
    return out


def test_h_jj_does_not_depend_on_the_joints_before_j_nor_g_on_prismatic_ones_before():
    """What bound_terms exploits, checked on Pinocchio (independent of twodof's kernel):
    for a serial chain on a fixed base H_jj(q) depends only on q_j+1..q_n, and G_j not
    on a prismatic q_i with i < j. A generated 12-joint arm, 20 configurations, each
    joint moved alone by a random amount: H_jj and G_j change by at most 1e-13 of their
    size where the fact says so, and by more than 1e-6 somewhere else (so the check can
    fail). bound_terms' own measurement of the dependence finds the same pattern."""
    from twodof.linearize import _evaluator, _structure
    pin, m, d, r = _pin_arm(12, 4)
    n = r.n
    rng = np.random.default_rng(0)
    Q = rng.uniform(r.joint_limits[:, 0], r.joint_limits[:, 1], (20, n))
    base = _pin_terms(pin, m, d, Q)
    size = np.abs(base).max(axis=0)
    varies = np.zeros((2 * n, n), bool)
    for i in range(n):
        Qi = Q.copy()
        Qi[:, i] += rng.uniform(0.3, 1.0, 20)
        dv = np.abs(_pin_terms(pin, m, d, Qi) - base).max(axis=0)
        varies[:, i] = dv > 1e-6 * size
        for j in range(n):
            if i <= j:                                   # H_jj, joints up to j
                assert dv[j] <= 1e-13 * size[j], (i, j, dv[j])
            if i < j and r.joint_types[i] == "P":        # G_j, a prismatic joint before j
                assert dv[n + j] <= 1e-13 * size[n + j], (i, j, dv[n + j])
    assert varies[:n].sum() > 30 and varies[n:].sum() > 60
    dep, ok = _structure(_evaluator(r), r.joint_limits, r.joint_types,
                         np.abs(_evaluator(r)(Q)).max(axis=0), seed=0)
    assert ok
    for j in range(n):
        assert not dep[j, :j + 1].any()
        assert not dep[n + j, [i for i in range(j) if r.joint_types[i] == "P"]].any()
    assert np.array_equal(dep[varies], np.ones(varies.sum(), bool))   # what varies is searched


@pytest.mark.slow
def test_a_12_joint_chain_bounds_equal_a_brute_force_grid_of_pinocchio_on_a_small_box():
    """A generated 12-joint arm (revolute, continuous, prismatic; oblique axes) on a box
    2e-5 (rad or m) wide about a random configuration: every H̄jj and Ḡj of joint_models
    equals the maximum of |H_jj| and |G_j| from Pinocchio's crba and rnea on the full
    3^12 grid of the box (531441 configurations) to 1e-9 relative. The grid's own error
    is at most |f''| (w/4)^2 / 2 ~ 1e-11 relative here (w the width), so a search that
    missed a corner or a joint (an error ~ |f'| w ~ 1e-5) fails."""
    pin, m, d, r = _pin_arm(12, 8)
    n = r.n
    rng = np.random.default_rng(1)
    c = rng.uniform(r.joint_limits[:, 0] + 0.1, r.joint_limits[:, 1] - 0.1)
    w = 2e-5
    box = robots.from_urdf(random_chain_urdf_text(12, 8),
                           joint_limits=np.stack([c - w / 2, c + w / 2], 1))
    assert box.joint_types == r.joint_types
    models = joint_models(box)
    got = np.array([mm.H_bar for mm in models] + [mm.G_bar for mm in models])
    axes = [np.linspace(a - w / 2, a + w / 2, 3) for a in c]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, n)
    want = np.abs(_pin_terms(pin, m, d, grid)).max(axis=0)
    np.testing.assert_allclose(got, want, rtol=1e-9, atol=0)


def random_chain_urdf_text(n, seed):
    from twodof.robots.urdf import random_chain_urdf
    return random_chain_urdf(n, seed)


def test_a_12_joint_chain_bounds_are_not_below_scipys_search_over_pinocchio():
    """The whole joint box of a generated 12-joint arm: what a user of scipy would write,
    L-BFGS-B (bounded) on -|f| evaluated by Pinocchio, from the 2 best of 1024 Sobol
    points of each of the 24 functions, finds no value above joint_models' bound by more
    than 1e-9 relative; and each bound is attained: Pinocchio at the configuration
    joint_models reports gives the bound to 1e-12."""
    from scipy.optimize import minimize
    from scipy.stats import qmc
    pin, m, d, r = _pin_arm(12, 3)
    n = r.n
    models = joint_models(r)
    got = np.array([mm.H_bar for mm in models] + [mm.G_bar for mm in models])
    lo, hi = r.joint_limits[:, 0], r.joint_limits[:, 1]
    S = lo + (hi - lo) * qmc.Sobol(n, seed=5).random_base2(10)
    V = np.abs(_pin_terms(pin, m, d, S))
    for k in range(2 * n):
        fk = lambda q: -abs(_pin_terms(pin, m, d, q[None])[0, k])          # noqa: E731
        best = V[:, k].max()
        for s in S[np.argsort(-V[:, k])[:2]]:
            res = minimize(fk, s, method="L-BFGS-B", bounds=list(zip(lo, hi)))
            best = max(best, -res.fun)
        assert best <= got[k] * (1 + 1e-9), (k, best, got[k])
        at = models[k % n].at["H" if k < n else "G"]
        np.testing.assert_allclose(abs(_pin_terms(pin, m, d, at[None])[0, k]), got[k],
                                   rtol=1e-12)


def test_progress_is_told_from_the_samples_to_the_end():
    pytest.importorskip("pinocchio")
    seen = []
    joint_models(robots.load("ur5"), progress=seen.append)
    assert seen[0] == pytest.approx(0.05) and seen[-1] == 1.0
    assert all(b >= a for a, b in zip(seen, seen[1:])) and len(seen) > 3


def test_more_joints_than_the_stated_limit_are_refused_at_once():
    pytest.importorskip("pinocchio")
    from twodof.linearize import MAX_JOINTS, MAX_SINUSOID_JOINTS
    r = robots.from_urdf(random_chain_urdf_text(MAX_JOINTS + 1, 0))
    with pytest.raises(LinearizeError, match=f"{MAX_JOINTS + 1} joints, more than the "
                                             f"{MAX_JOINTS}"):
        joint_models(r)
    five = robots.from_urdf(random_chain_urdf_text(MAX_SINUSOID_JOINTS + 1, 0))
    with pytest.raises(LinearizeError, match=f"at most {MAX_SINUSOID_JOINTS} joints"):
        joint_models(five, "sinusoid", [0.1] * five.n, [1.0] * five.n)
