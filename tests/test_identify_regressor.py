"""twodof.identify.regressor: τ = Y θ against each kind's own compiled inverse dynamics,
against Pinocchio's computeJointTorqueRegressor, and planar2's and scara4's hand-written
regressors against the chain's on the same robots written as URDFs."""

import numpy as np
import pytest

from twodof import robots
from twodof.identify import IdentifyError, regressor

pin = pytest.importorskip("pinocchio")


def _states(robot, N, seed):
    rng = np.random.default_rng(seed)
    lim = np.asarray(robot.joint_limits)
    q = rng.uniform(np.maximum(lim[:, 0], -3), np.minimum(lim[:, 1], 3), (N, robot.n))
    return q, rng.normal(0, 2, (N, robot.n)), rng.normal(0, 5, (N, robot.n))


def _robot(name, load):
    r = robots.load(name, "nominal")
    if name in ("planar2", "scara4"):
        return r.with_load(*load)
    return r.with_params(mL=load[0], JL=load[1])


@pytest.mark.parametrize("name", ["planar2", "scara4", "ur5", "panda"])
@pytest.mark.parametrize("load", [(0.0, 0.0), (0.6, 0.3)])
def test_y_pi_equals_the_kinds_own_inverse_dynamics(name, load):
    """Y(q, q', q'') π(robot) = H q'' + C q' + G of the robot's compiled kernel on 200
    random states, to 1e-12 of the largest torque, with and without a payload (folded
    into the last link's π)."""
    r = _robot(name, load)
    Y = regressor(r)
    q, qd, qdd = _states(r, 200, 1)
    tau = r.inverse_dynamics(q, qd, qdd)
    got = np.einsum("nkp,p->nk", Y.inertial_matrix(q, qd, qdd), Y.pi())
    np.testing.assert_allclose(got, tau, rtol=0, atol=1e-12 * np.abs(tau).max())


def test_the_friction_columns_add_viscous_coulomb_and_offset_per_joint():
    """θ's friction part: τ_j gains FV_j q'_j + FC_j sign(q'_j) + OFF_j, nothing else."""
    r = robots.load("scara4", "nominal")
    Y = regressor(r)
    q, qd, qdd = _states(r, 50, 2)
    fv, fc, off = np.array([5.8, 9.5, 1.0, 0.2]), np.array([26.0, 10.6, 3.0, 0.0]), \
        np.array([0.5, -0.3, 0.0, 0.1])
    got = np.einsum("nkp,p->nk", Y.matrix(q, qd, qdd), Y.theta(None, fv, fc, off))
    want = r.inverse_dynamics(q, qd, qdd) + fv * qd + fc * np.sign(qd) + off
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-12 * np.abs(want).max())
    assert len(Y.names) == len(Y.theta()) == 10 + 12


def _pin_model(name):
    from twodof.robots.urdf import SHIPPED, shipped_path
    m = pin.buildModelFromUrdf(str(shipped_path(name)))
    if SHIPPED[name][1]:
        m = pin.buildReducedModel(m, [m.getJointId(k) for k in SHIPPED[name][1]],
                                  pin.neutral(m))
    return m


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_the_chain_regressor_equals_pinocchios_joint_torque_regressor(name):
    """computeJointTorqueRegressor on 100 random states (q in the joint limits, q' and q''
    normal): the same matrix to 1e-12 of its largest entry. Pinocchio orders a body's ten
    parameters m, mc, Ixx, Ixy, Iyy, Ixz, Iyz, Izz (inertia about the joint frame), ours
    put Ixz before Iyy; its gravity is set to the robot's."""
    r = robots.load(name)
    m = _pin_model(name)
    m.gravity.linear[:] = [0.0, 0.0, -r.params["g"]]
    d = m.createData()
    q, qd, qdd = _states(r, 100, 3)
    ours = regressor(r).inertial_matrix(q, qd, qdd)
    order = np.concatenate([10 * i + np.array([0, 1, 2, 3, 4, 5, 7, 6, 8, 9])
                            for i in range(r.n)])
    for k in range(100):
        P = pin.computeJointTorqueRegressor(m, d, q[k], qd[k], qdd[k])[:, order]
        np.testing.assert_allclose(ours[k], P, rtol=0, atol=1e-12 * np.abs(P).max())


@pytest.mark.parametrize("name", ["planar2", "scara4"])
def test_the_hand_written_regressors_give_the_chains_torques_on_the_same_robot(name):
    """planar2's and scara4's Y π equal the chain regressor's Y π of the same robot
    written as a URDF (tests/test_robots_chain.py's planar2_urdf, scara4_urdf), so each
    hand-written Y is checked by a second, independent one (Newton-Euler), to 1e-12."""
    from test_robots_chain import planar2_urdf, scara4_urdf
    hand = robots.load(name, "nominal")
    text = (planar2_urdf if name == "planar2" else scara4_urdf)(hand.params)
    chain = robots.from_urdf(text, g=hand.params["g"])
    q, qd, qdd = _states(hand, 100, 4)
    a = regressor(hand)
    b = regressor(chain)
    ta = np.einsum("nkp,p->nk", a.inertial_matrix(q, qd, qdd), a.pi())
    tb = np.einsum("nkp,p->nk", b.inertial_matrix(q, qd, qdd), b.pi())
    np.testing.assert_allclose(ta, tb, rtol=0, atol=1e-12 * np.abs(tb).max())


def test_kinds_without_a_regressor_are_named():
    with pytest.raises(IdentifyError, match="flexible"):
        regressor(robots.load("planar2-flexible", "nominal"))
    with pytest.raises(IdentifyError, match="ch3-plant"):
        regressor(robots.load("ch3-plant", "nominal"))
    with pytest.raises(IdentifyError, match="batch"):
        regressor(robots.load("planar2", {"m1": np.array([0.4, 0.5])}))
