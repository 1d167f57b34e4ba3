"""twodof.identify.consistent: the nearest rigid-body robot to base parameters, checked
against physics (the same torques as the true robot, pseudo-inertias positive
definite) and against the log-Cholesky map's own inverse."""

import numpy as np
import pytest

from identify_cases import FRICTION, true_robot
from twodof import robots
from twodof.identify import regressor
from twodof.identify.base import base_parameters, random_states
from twodof.identify.consistent import _from_U, _to_U, consistent, pseudo_inertia_ok


@pytest.mark.parametrize("name", ["planar2", "scara4", "ur5"])
def test_exact_base_parameters_give_a_robot_with_the_true_robots_torques(name):
    """β of a true robot (±20 % off the description) with a small covariance: the fitted
    robot differs from the true one where no torque can tell (m2 of planar2 alone, m1 of
    the SCARA), but its inverse dynamics and friction torques equal the true robot's on
    300 random states to 1e-7, and every link is a rigid body (pseudo-inertia ≻ 0)."""
    nominal = robots.load(name, "nominal")
    true = true_robot(name)
    reg = regressor(nominal)
    B = base_parameters(reg)
    beta = B.values(reg.theta(true, *FRICTION[name]))
    cov = np.diag((1e-9 * np.abs(beta) + 1e-12) ** 2)
    c = consistent(beta, cov, B, nominal)
    q, qd, qdd = random_states(reg, {}, 300, seed=9)
    fv, fc, off = (np.asarray(v) for v in FRICTION[name])
    want = true.inverse_dynamics(q, qd, qdd) + fv * qd + fc * np.sign(qd) + off
    got = c.robot.inverse_dynamics(q, qd, qdd) + c.viscous * qd + c.coulomb * np.sign(qd) \
        + c.offset
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-7 * np.abs(want).max())
    if name == "ur5":
        pi = reg.pi(c.robot)
        assert all(pseudo_inertia_ok(pi[10 * i:10 * i + 10]) for i in range(6))
    else:
        assert all(v >= 0 for v in c.params.values())


def test_the_log_cholesky_map_inverts():
    """π → U → π for the UR5's links (their URDF inertias): the same ten numbers to 1e-12
    of the link's largest."""
    reg = regressor(robots.load("ur5", "nominal"))
    pi = reg.pi()
    for i in range(6):
        p = pi[10 * i:10 * i + 10]
        np.testing.assert_allclose(_from_U(_to_U(p)), p, rtol=0, atol=1e-12 * np.abs(p).max())


def test_an_inconsistent_estimate_gives_the_nearest_rigid_body():
    """planar2 base parameters with ZZ2 = J2 + m2 lc2² = −0.1, which no body has: the fit
    keeps every parameter ≥ 0 (a rigid body of the model), and it is a minimum of its
    objective: moving any parameter by ±1 % (within its bound) does not lower
    ‖(β(p) − β̂)/σ‖² + ε²‖(p − p₀)/s‖²; it trades the impossible ZZ2 against the base
    parameters that share m2 (it does not just clip ZZ2)."""
    from twodof.identify.consistent import EPSILON, _Family
    nominal = robots.load("planar2", "nominal")
    reg = regressor(nominal)
    B = base_parameters(reg)
    beta = B.values(reg.theta(nominal))
    k = B.names.index("ZZ2")
    beta[k] = -0.1
    sd = 0.01 * np.abs(beta) + 1e-3
    c = consistent(beta, np.diag(sd ** 2), B, nominal)
    assert all(v >= 0 for v in c.params.values())
    assert c.misfit[k] > 5
    fam = _Family(reg, nominal)
    x = np.array([c.params[n] for n in fam.names])

    def cost(x):
        th = np.concatenate([reg.pi(fam.robot_params(x, as_robot=True)), c.theta[6:]])
        r = (B.values(th) - beta) / sd
        return r @ r + EPSILON ** 2 * np.sum(((x - fam.x0) / fam.scale) ** 2)
    c0 = cost(x)
    for i in range(x.size):
        for f in (0.99, 1.01):
            y = x.copy()
            y[i] *= f
            assert cost(y) >= c0 * (1 - 1e-9)
