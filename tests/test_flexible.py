"""Flexible-joint robots (twodof.robots.flexible) and the cascade on inverse
dynamics (twodof.control.cascade), chapter 5."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from twodof import robots
from twodof.control.cascade import cascade_2dof, cascade_pd
from twodof.robots import FlexibleRobot, RobotError
from twodof.sim.engine import simulate_system
from twodof.sim.references import Hold, Poly9
from twodof.sim.scenario import simulate

RNG = np.random.default_rng(5)


def test_planar2_flexible_uses_tables_4_1_and_5_1():
    real, nom = robots.load("planar2-flexible", "real"), robots.load("planar2-flexible", "nominal")
    assert real.K.tolist() == [1000.0, 1000.0] and real.J.tolist() == [1.0, 1.0]
    assert nom.K.tolist() == [900.0, 1050.0] and nom.J.tolist() == [0.9, 1.1]
    assert real.rigid.params["m2"] == 1.5 and nom.rigid.params["m2"] == 1.3
    custom = robots.load("planar2-flexible", {"K": [5e3, 5e3], "m2": 2.0})
    assert custom.K.tolist() == [5e3, 5e3] and custom.rigid.params["m2"] == 2.0


def test_z_form_5_4_to_5_7_is_the_same_model():
    """(5.4)-(5.5) with B_z, G_z of (5.6)-(5.7) give the same accelerations as (2.17)-(2.18)."""
    f = robots.load("planar2-flexible", "real")
    for _ in range(10):
        q, qd, z, zd = (RNG.normal(0, 1, 2) for _ in range(4))
        u = RNG.normal(0, 20, 2)
        qdd, qMdd = f.forward_dynamics(q, qd, q + z, qd + zd, u)
        Bz, Gz = f.z_terms(q, qd, z)
        zdd = (u - Bz - Gz) / f.J                                   # (5.5)
        np.testing.assert_allclose(zdd, qMdd - qdd, rtol=1e-10, atol=1e-10)
        H, b = f.rigid.terms(q, qd)
        np.testing.assert_allclose(H @ qdd + b, f.K * z, rtol=1e-10)  # (5.4)


def test_flexible_energy_is_conserved_without_input_and_gravity():
    """Kinetic energy of links and rotors plus spring energy, over 10 s (compiled engine,
    RK4 at 0.1 ms, and scipy's DOP853 on the numpy model)."""
    f = robots.load("planar2-flexible", "real").with_load(0.6, 3.0).with_params(g=0.0)
    q0, qd0 = RNG.uniform(-1, 1, 2), RNG.normal(0, 1, 2)
    qM0, qMd0 = q0 + RNG.normal(0, 0.05, 2), RNG.normal(0, 1, 2)
    res = simulate_system(f, None, Hold([0.0, 0.0]), duration=10.0, dt=1e-4, q0=q0, qd0=qd0,
                          qM0=qM0, qMd0=qMd0, record_every=100)
    assert res.meta["mode"] == "open loop"

    def fun(t, x):
        qdd, qMdd = f.forward_dynamics(x[:2], x[2:4], x[4:6], x[6:], np.zeros(2))
        return np.concatenate([x[2:4], qdd, x[6:], qMdd])
    x0 = np.concatenate([q0, qd0, qM0, qMd0])
    sol = solve_ivp(fun, (0, 10), x0, method="DOP853", rtol=1e-13, atol=1e-13,
                    t_eval=np.linspace(0, 10, 101))
    E = f.energy(sol.y[:2].T, sol.y[2:4].T, sol.y[4:6].T, sol.y[6:].T)
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-8
    np.testing.assert_allclose(res.q[::10], sol.y[:2].T, atol=1e-8)     # the engine agrees


def test_flexible_robot_approaches_the_rigid_one_as_K_grows():
    """K = 1e3 .. 1e7 under the same torque: the link trajectory tends to that of the rigid
    limit (H + J) q'' + C q' + G = u, the difference shrinking monotonically."""
    base = robots.load("planar2-flexible", "real")
    ff = lambda t: np.stack([22.0 + 6 * np.sin(2 * t), 6.0 + 3 * np.sin(3 * t)], -1)  # noqa: E731
    T = 1.0
    rigid = solve_ivp(lambda t, x: np.concatenate(
        [x[2:], base.rigid_limit_forward_dynamics(x[:2], x[2:], ff(np.array([t]))[0])]),
        (0, T), np.zeros(4), method="DOP853", rtol=1e-12, atol=1e-13,
        t_eval=np.linspace(0, T, 1001))
    diffs = []
    for K in (1e3, 1e4, 1e5, 1e6, 1e7):
        f = base.with_params(K=[K, K])
        res = simulate_system(f, None, Hold([0.0, 0.0]), duration=T, dt=2e-5, record_every=50,
                              feedforward=ff, qM0=f.equilibrium_rotor([0.0, 0.0]))
        diffs.append(float(np.max(np.abs(res.q - rigid.y[:2].T))))
    assert all(a > b for a, b in zip(diffs, diffs[1:])), diffs
    assert diffs[-1] < 2e-4 * diffs[0]          # ~1/K: four decades of K, four of difference


@pytest.mark.parametrize("model", ["nominal", "real"])
def test_compiled_cascade_equals_the_numpy_reference(model):
    """The engine's PD cascade against a solve_ivp simulation built on
    CascadeController.output (5.10), (5.13). With the cascade built on the real model
    (exact linearization), its z_d' — computed by the chain rule with the model's q'' —
    must equal the time derivative of z_d along the trajectory; with the nominal model the
    predicted q'' differs from the real one, and so does z_d' (that part is skipped)."""
    real = robots.load("planar2-flexible", "real")
    c = cascade_pd(robots.load("planar2-flexible", model))
    assert c.needs_zd_dot
    ref = Poly9([0.0, 0.0], [0.5, 1.0], 0.2, 0.9)
    T = 1.0
    res = simulate_system(real, c, ref, duration=T, dt=1e-4, record_every=10)

    def fun(t, x):
        q, qd, qM, qMd = x[:2], x[2:4], x[4:6], x[6:]
        r, rd, rdd = (a[0] for a in ref.evaluate(np.array([t])))
        u, *_ = c.output(q, qd, qM - q, qMd - qd, np.zeros(0), np.zeros(0), r, rd, rdd)
        qdd, qMdd = real.forward_dynamics(q, qd, qM, qMd, u)
        return np.concatenate([qd, qdd, qMd, qMdd])
    q0 = np.zeros(2)
    x0 = np.concatenate([q0, np.zeros(2), real.equilibrium_rotor(q0), np.zeros(2)])
    sol = solve_ivp(fun, (0, T), x0, method="DOP853", rtol=1e-11, atol=1e-12, dense_output=True)
    np.testing.assert_allclose(res.q, sol.sol(res.t)[:2].T, atol=1e-8)
    np.testing.assert_allclose(res.extra["qM"], sol.sol(res.t)[4:6].T, atol=1e-8)
    if model == "nominal":
        return
    # z_d' by the chain rule equals d/dt z_d(t) along the trajectory
    ts = np.linspace(0.3, 0.9, 13)
    h = 1e-5
    for t in ts:
        def zd_at(tt):
            x = sol.sol(tt)
            r, rd, rdd = (a[0] for a in ref.evaluate(np.array([tt])))
            out = c.output(x[:2], x[2:4], x[4:6] - x[:2], x[6:] - x[2:4], np.zeros(0),
                           np.zeros(0), r, rd, rdd)
            return out[1], out[2]
        z_d, z_d_dot = zd_at(t)
        numeric = (zd_at(t + h)[0] - zd_at(t - h)[0]) / (2 * h)
        np.testing.assert_allclose(z_d_dot, numeric, rtol=1e-4, atol=1e-7)


@pytest.fixture(scope="module")
def flexible_runs():
    return simulate("planar-flexible", "all", on_diverge="mark")


def test_2dof_cascade_has_zero_error_before_each_event_and_at_the_end(flexible_runs):
    """Fig. 5.5."""
    for jn, m in zip(flexible_runs["2dof"].joint_names, flexible_runs["2dof"].metrics()):
        for where, e in dict(m.ss_before, end=m.ss_end).items():
            assert e < 1e-4, f"fig. 5.5: 2DOF cascade |e| = {e:.1e} on {jn} at {where}"


def test_pd_cascade_does_not_reach_zero_error(flexible_runs):
    """Fig. 5.4: the error grows with the load and the disturbance."""
    for m in flexible_runs["pd"].metrics():
        assert m.ss_end > 1e-4 and m.ss_before["disturbance@6s"] > 1e-4


def test_2dof_cascade_uses_less_torque_than_pd_during_the_move(flexible_runs):
    """Sec. 5.3.4: on the polynomial trajectory |u| of the 2DOF cascade is below the PD's.
    Only just: 52.99 vs 53.12 N m (q1), 27.30 vs 27.53 N m (q2), a 0.2 % and 0.8 % margin.
    The margin is not numerical noise: halving dt moves the 2DOF peak by 2e-4 N m, 600
    times less than the 0.12 N m difference. Over the whole run the 2DOF's peak is higher
    (111 and 234 N m at t = 0, from its controllers' zero initial state; see the report)."""
    t = flexible_runs["2dof"].t
    mv = (t >= 1.0) & (t <= 3.0)
    for j in range(2):
        assert np.max(np.abs(flexible_runs["2dof"].u[mv, j])) < \
            np.max(np.abs(flexible_runs["pd"].u[mv, j]))


def test_a_rigid_robot_controller_on_the_flexible_robot_diverges(flexible_runs):
    """Why the cascade is needed: the planar-rigid 2DOF design on the links loses stability."""
    rig = flexible_runs["rigid-2dof"]
    assert "diverged_at" in rig.meta and rig.meta["diverged_at"][0] < 4.0


def test_extended_poles_in_both_stages_destabilize_the_cascade():
    """With (3.55) the rotor loop (~68 rad/s) is too slow for the link loop: sec. 5.3.3
    prints the (3.56) poles with delta_r = s + 10, and the cascade needs them."""
    nom = robots.load("planar2-flexible", "nominal")
    real = robots.load("planar2-flexible", "real")
    ref = Poly9([0.0, 0.0], [0.5, 1.0], 1.0, 3.0)
    res = simulate_system(real, cascade_2dof(nom, poles="extended"), ref, duration=8.0, dt=1e-4,
                          record_every=10, on_diverge="mark")
    late = np.abs(res.e[res.t > 6.0])
    assert "diverged_at" in res.meta or np.nanmax(late) > 1e-2


def test_bad_flexible_parameters_are_named():
    with pytest.raises(RobotError, match="stiffness K"):
        FlexibleRobot(robots.load("planar2"), [1e3], [1.0, 1.0])
    with pytest.raises(RobotError, match="rotor inertia J"):
        FlexibleRobot(robots.load("planar2"), [1e3, 1e3], [1.0, -1.0])
