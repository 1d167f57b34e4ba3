"""twodof.identify.base: base parameters (Gautier 1990) against derivations from the
models' equations, against numpy's SVD rank, and the identity W θ = W_B β."""

import numpy as np
import pytest

from twodof import robots
from twodof.identify import regressor
from twodof.identify.base import base_parameters, random_states, run_deficiency


def test_planar2_has_four_inertial_base_parameters_as_its_equations_group_them():
    """(4.2)-(4.3) with ZZ_i = J_i + m_i lc_i², MX_i = m_i lc_i: H11 − H22 − 2α cos q2 =
    ZZ1 + l1² M2, H22 = ZZ2, α = l1 MX2, the q1 gravity gain g (MX1 + l1 M2), and M1 enters
    nowhere: four combinations (l1 = 1.08 m, so l1² = 1.1664), plus 3 friction terms per
    joint."""
    r = robots.load("planar2", "nominal")
    B = base_parameters(regressor(r))
    assert B.names[:4] == ("ZZ1 + 1.1664·M2", "MX1 + 1.08·M2", "ZZ2", "MX2")
    assert B.names[4:] == ("FV1", "FC1", "OFF1", "FV2", "FC2", "OFF2")
    assert [B.reg.names[i] for i in B.absent] == ["M1"]
    p = r.params
    beta = B.values(regressor(r).theta())
    np.testing.assert_allclose(beta[:4], [
        p["J1"] + p["m1"] * p["lc1"] ** 2 + p["l1"] ** 2 * p["m2"],
        p["m1"] * p["lc1"] + p["l1"] * p["m2"],
        p["J2"] + p["m2"] * p["lc2"] ** 2, p["m2"] * p["lc2"]], rtol=1e-14)


def test_scara4_groups_the_links_that_turn_and_slide_together():
    """(A.2)-(A.4): links 3 and 4 enter through m_a = m3 + m4 and J3 + J4 (with J2 in
    aux3, and J4 alone in the wrist's row); the mass m2 only as l1² m2 beside J1 + m1 lc1²;
    m1 and m1 lc1 not at all (joint 1 turns about the vertical). With joints 3 and 4 held
    (the bench), m_a is seen only at the end of link 2."""
    reg = regressor(robots.load("scara4", "nominal"))
    B = base_parameters(reg)
    assert B.names[:5] == ("ZZ1 + 0.0625·M2", "ZZ2 + ZZ3", "MX2", "M3 + M4", "ZZ4")
    assert sorted(reg.names[i] for i in B.absent) == ["M1", "MX1"]
    held = base_parameters(reg, held={2: 0.1, 3: 0.0})
    assert held.names == ("ZZ1 + 0.0625·M2 + 0.0625·M3 + 0.0625·M4",
                          "ZZ2 + 0.0625·M3 + ZZ3 + 0.0625·M4 + ZZ4", "MX2 + 0.25·M3 + 0.25·M4",
                          "FV1", "FC1", "OFF1", "FV2", "FC2", "OFF2")


@pytest.mark.parametrize("name", ["planar2", "scara4", "ur5", "panda"])
def test_base_parameters_give_every_torque_and_their_count_is_the_svd_rank(name):
    """On 300 fresh random states (another seed): W θ = W_B β for a random θ (an identity
    that fails for a wrong K), to 1e-10; and the number of base parameters equals
    numpy's SVD rank of that W (another algorithm than the pivoted QR)."""
    reg = regressor(robots.load(name, "nominal"))
    B = base_parameters(reg)
    q, qd, qdd = random_states(reg, {}, 300, seed=11)
    W = reg.matrix(q, qd, qdd).reshape(-1, len(reg.names))
    theta = np.random.default_rng(5).normal(size=len(reg.names))
    lhs, rhs = W @ theta, B.columns(W) @ B.values(theta)
    np.testing.assert_allclose(rhs, lhs, rtol=0, atol=1e-10 * np.abs(lhs).max())
    assert B.b == np.linalg.matrix_rank(W / np.maximum(np.linalg.norm(W, axis=0), 1e-300))


def test_a_run_that_holds_a_joint_leaves_its_combinations_unresolved():
    """planar2 with q2 held at 0.3 rad, joint 1's rows: q2'' = 0, so ZZ2's column on joint
    1 (q1'' + q2'') is ZZ1's (q1''): the run sees only their sum, and run_deficiency says so
    (β_ZZ2 unresolved, with coefficient 1 on β_ZZ1); over the whole joint space the base
    regressor has full rank."""
    reg = regressor(robots.load("planar2", "nominal"))
    B = base_parameters(reg)
    rng = np.random.default_rng(0)
    N = 400
    q = np.column_stack([rng.uniform(-1, 1, N), np.full(N, 0.3)])
    qd = np.column_stack([rng.normal(size=N), np.zeros(N)])
    qdd = np.column_stack([rng.normal(size=N), np.zeros(N)])
    W = B.columns(reg.matrix(q, qd, qdd))[:, 0, :]       # joint 1's rows only
    d = run_deficiency(W[:, [0, 1, 2, 3, 4, 5]])
    assert d.rank == 5 and len(d.combos) == 1
    dep, terms = d.combos[0]
    assert B.names[dep] == "ZZ2" and [i for _, i in terms] == [0]
    assert terms[0][0] == pytest.approx(1.0, rel=1e-12)
    full = run_deficiency(B.columns(reg.matrix(*random_states(reg, {}, 400, 1))).reshape(
        -1, B.b))
    assert full.rank == B.b and not full.combos
