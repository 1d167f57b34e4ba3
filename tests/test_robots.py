"""Robot models (twodof.robots): the printed equations, mass-matrix properties,
Coriolis terms consistent with H, and conservation of energy."""

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from twodof import robots
from twodof.robots import RobotError

RNG = np.random.default_rng(20261213)


def _random_states(robot, n=20):
    q = RNG.uniform(-np.pi, np.pi, (n, robot.n))
    if robot.name == "scara4":
        q[:, 2] = RNG.uniform(0.0, 0.3, n)
    return q, RNG.normal(0, 2, (n, robot.n))


@pytest.mark.parametrize("load", [(0.0, 0.0), (0.6, 3.0)])
def test_planar2_matches_4_2_and_4_3(load):
    """(4.2)-(4.3) transcribed independently. With a load, the printed H12 lacks
    mL l1 l2 cos q2 (see planar2.py); every other term is as printed."""
    mL, JL = load
    r = robots.load("planar2", "real").with_load(mL, JL)
    p = r.params
    m1, m2, l1, l2, lc1, lc2, J1, J2, g = (p[k] for k in ("m1", "m2", "l1", "l2", "lc1", "lc2",
                                                            "J1", "J2", "g"))
    alpha = m2 * l1 * lc2 + mL * l1 * l2
    for q, qd in zip(*_random_states(r)):
        c2 = np.cos(q[1])
        H11 = (m1 * lc1 ** 2 + m2 * (l1 ** 2 + lc2 ** 2 + 2 * l1 * lc2 * c2) + mL * (l1 ** 2 + l2 ** 2)
               + 2 * mL * l1 * l2 * c2 + J1 + J2 + JL)
        H12 = m2 * (lc2 ** 2 + l1 * lc2 * c2) + mL * l2 ** 2 + J2 + JL
        H22 = m2 * lc2 ** 2 + mL * l2 ** 2 + J2 + JL
        c1 = -alpha * (2 * qd[0] * qd[1] + qd[1] ** 2) * np.sin(q[1])
        c2_ = alpha * qd[0] ** 2 * np.sin(q[1])
        G1 = (g * m1 * lc1 * np.cos(q[0]) + g * m2 * (l1 * np.cos(q[0]) + lc2 * np.cos(q[0] + q[1]))
              + g * mL * (l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1])))
        G2 = g * (m2 * lc2 + mL * l2) * np.cos(q[0] + q[1])
        H = r.mass_matrix(q)
        np.testing.assert_allclose([H[0, 0], H[1, 1]], [H11, H22], rtol=1e-12)
        np.testing.assert_allclose(H[0, 1], H12 + mL * l1 * l2 * c2, rtol=1e-12)
        np.testing.assert_allclose(r.coriolis(q, qd), [c1, c2_], rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(r.gravity(q), [G1, G2], rtol=1e-12, atol=1e-12)


def test_scara4_matches_a2_to_a4_without_load():
    r = robots.load("scara4", "nominal")
    aux1, aux2, aux3, ma, Ja = r.aux()
    J4 = r.params["J4"]
    for q, qd in zip(*_random_states(r)):
        H = r.mass_matrix(q)
        want = np.array([[aux1 + 2 * aux2 * np.cos(q[1]), aux3 + aux2 * np.cos(q[1]), 0, J4],
                         [aux3 + aux2 * np.cos(q[1]), aux3, 0, J4],
                         [0, 0, ma, 0], [J4, J4, 0, J4]])
        np.testing.assert_allclose(H, want, rtol=1e-12)
        c1 = 2 * aux2 * np.sin(q[1]) * qd[0] * qd[1] + aux2 * np.sin(q[1]) * qd[1] ** 2
        c2 = aux2 * qd[0] ** 2 * np.sin(q[1])
        np.testing.assert_allclose(r.coriolis(q, qd), [-c1, c2, 0, 0], atol=1e-12)
        np.testing.assert_allclose(r.gravity(q), [0, 0, ma * 9.8, 0])


def test_scara4_forward_kinematics_is_a1():
    r = robots.load("scara4", "nominal")
    l1, l2, d0 = r.params["l1"], r.params["l2"], r.params["d0"]
    for q in _random_states(r)[0]:
        c12, s12 = np.cos(q[0] + q[1]), np.sin(q[0] + q[1])
        c4, s4 = np.cos(q[3]), np.sin(q[3])
        want = np.array([[c4 * c12 + s4 * s12, -s4 * c12 + c4 * s12, 0, l1 * np.cos(q[0]) + l2 * c12],
                         [c4 * s12 - s4 * c12, -s4 * s12 - c4 * c12, 0, l1 * np.sin(q[0]) + l2 * s12],
                         [0, 0, -1, d0 - q[2]], [0, 0, 0, 1]])
        np.testing.assert_allclose(r.forward_kinematics(q), want, atol=1e-12)


@pytest.mark.parametrize("name", ["planar2", "scara4"])
def test_mass_matrix_is_symmetric_positive_definite(name):
    r = robots.load(name, "real").with_load(0.7, 0.2)
    q, _ = _random_states(r, 200)
    H = r.mass_matrix(q)
    np.testing.assert_allclose(H, np.swapaxes(H, -1, -2), atol=0)
    assert np.all(np.linalg.eigvalsh(H) > 0)


@pytest.mark.parametrize("name", ["planar2", "scara4"])
def test_coriolis_is_the_christoffel_form_of_H_and_Hdot_minus_2C_is_skew(name):
    """C q' of the printed model equals sum_jk h_ijk q'_j q'_k from H (finite differences),
    and N = H' - 2C is skew-symmetric: the model is a Lagrangian one."""
    r = robots.load(name, "real").with_load(0.6, 0.3)
    for q, qd in zip(*_random_states(r)):
        C = r.coriolis_matrix(q, qd)
        np.testing.assert_allclose(C @ qd, r.coriolis(q, qd), rtol=1e-8, atol=1e-9)
        h = 1e-6
        Hdot = (r.mass_matrix(q + h * qd) - r.mass_matrix(q - h * qd)) / (2 * h)
        N = Hdot - 2 * C
        np.testing.assert_allclose(N, -N.T, atol=1e-7 * max(1.0, np.max(np.abs(Hdot))))


@pytest.mark.parametrize("name", ["planar2", "scara4"])
def test_energy_is_conserved_without_input_gravity_or_disturbance(name):
    r = robots.load(name, "real").with_load(0.6, 0.3).with_params(g=0.0)
    q0, qd0 = (x[0] for x in _random_states(r, 1))

    def f(t, x):
        n = r.n
        return np.concatenate([x[n:], r.forward_dynamics(x[:n], x[n:], np.zeros(n))])
    sol = solve_ivp(f, (0, 10), np.concatenate([q0, qd0]), method="DOP853", rtol=1e-13,
                    atol=1e-13, dense_output=False, t_eval=np.linspace(0, 10, 101))
    E = r.energy(sol.y[:r.n].T, sol.y[r.n:].T)
    assert np.max(np.abs(E - E[0])) / abs(E[0]) < 1e-8


@pytest.mark.parametrize("name", ["planar2", "scara4"])
def test_gravity_is_the_gradient_of_the_potential_energy_with_a_load(name):
    """G = ∂V/∂q (2.1), V by the model's potential_energy, its gradient by central
    differences (error ~1e-10 at h = 1e-5), with a load at the end effector."""
    r = robots.load(name, "real").with_load(0.6, 0.3)
    h = 1e-5
    for q in _random_states(r, 5)[0]:
        grad = [(r.potential_energy(q + h * e) - r.potential_energy(q - h * e)) / (2 * h)
                for e in np.eye(r.n)]
        np.testing.assert_allclose(r.gravity(q), grad, rtol=1e-8, atol=1e-8)


@pytest.mark.parametrize("name", ["planar2", "scara4"])
def test_energy_is_conserved_with_gravity(name):
    """½ q'ᵀ H q' + V with gravity on (the planar arm swings, the SCARA's d3 falls), no
    input, loaded: constant to the integrator's accuracy."""
    r = robots.load(name, "real").with_load(0.6, 0.3)
    q0, qd0 = (x[0] for x in _random_states(r, 1))

    def f(t, x):
        n = r.n
        return np.concatenate([x[n:], r.forward_dynamics(x[:n], x[n:], np.zeros(n))])
    sol = solve_ivp(f, (0, 3), np.concatenate([q0, qd0]), method="DOP853", rtol=1e-13,
                    atol=1e-13, t_eval=np.linspace(0, 3, 31))
    E = r.energy(sol.y[:r.n].T, sol.y[r.n:].T)
    scale = np.max(np.abs(r.kinetic_energy(sol.y[:r.n].T, sol.y[r.n:].T)))
    assert np.max(np.abs(E - E[0])) < 1e-8 * scale


def test_planar2_forward_kinematics_by_hand():
    """(x, y) = (l1 cos q1 + l2 cos(q1 + q2), l1 sin q1 + l2 sin(q1 + q2)); at (π/2, −π/2)
    the arm goes up l1, then right l2."""
    r = robots.load("planar2", "real")
    l1, l2 = r.params["l1"], r.params["l2"]
    np.testing.assert_allclose(r.forward_kinematics([np.pi / 2, -np.pi / 2]), [l2, l1],
                               atol=1e-15)
    for q in _random_states(r, 10)[0]:
        np.testing.assert_allclose(r.forward_kinematics(q), [
            l1 * np.cos(q[0]) + l2 * np.cos(q[0] + q[1]),
            l1 * np.sin(q[0]) + l2 * np.sin(q[0] + q[1])], rtol=1e-14, atol=1e-15)


def test_scara4_load_moves_with_d3_by_table_a2():
    """(A.4) with a load: m_a = m3 + m4 + mL is H33 and G3 = m_a g, from Table A.2's m3,
    m4 (the parameters, not the model's aux())."""
    r = robots.load("scara4", "nominal").with_load(1.5, 0.1)
    p = r.params
    ma = p["m3"] + p["m4"] + 1.5
    q = np.array([0.3, -0.7, 0.1, 0.2])
    assert np.isclose(r.mass_matrix(q)[2, 2], ma, rtol=1e-14)
    assert np.isclose(r.gravity(q)[2], ma * 9.8, rtol=1e-14)


def test_batch_of_parameter_variants_broadcasts():
    m2 = np.array([1.0, 1.5, 2.0])
    r = robots.load("planar2", "real").with_params(m2=m2)
    assert r.batch_shape == (3,)
    q = np.zeros((3, 2))
    H = r.mass_matrix(q)
    assert H.shape == (3, 2, 2)
    for i, m in enumerate(m2):
        single = robots.load("planar2", "real").with_params(m2=float(m))
        np.testing.assert_allclose(H[i], single.mass_matrix(q[i]))
        np.testing.assert_allclose(r.forward_dynamics(q, q, np.ones((3, 2)))[i],
                                   single.forward_dynamics(q[i], q[i], np.ones(2)))


def test_inverse_dynamics_inverts_forward_dynamics():
    r = robots.load("scara4", "nominal").with_load(1.0, 0.1)
    q, qd = _random_states(r, 10)
    u = RNG.normal(0, 5, (10, 4))
    np.testing.assert_allclose(r.inverse_dynamics(q, qd, r.forward_dynamics(q, qd, u)), u,
                               rtol=1e-10, atol=1e-10)


def test_bad_robot_and_parameters_are_named():
    with pytest.raises(RobotError, match="unknown robot"):
        robots.load("puma560")
    with pytest.raises(RobotError, match="unknown parameters"):
        robots.load("planar2", {"m7": 1.0})
    with pytest.raises(RobotError, match="unknown parameters"):
        robots.load("planar2").with_params(m7=1.0)
    with pytest.raises(RobotError, match=">= 0"):
        robots.load("planar2", {"m1": -1.0})
    with pytest.raises(RobotError, match="load"):
        robots.load("planar2").with_load(-1.0, 0.0)
    with pytest.raises(RobotError, match="params"):
        robots.load("planar2", "measured")


def test_a_robot_evaluates_its_dynamics_without_the_simulator():
    """Issue 21: robots/base.py's terms imported sim.specialize's engine inside a function;
    a robot owns its compiled evaluator (robots/terms.py), so importing and evaluating
    every shipped kind loads no twodof.sim module."""
    import subprocess
    import sys
    code = ("import sys, twodof.robots as R\n"
            "for name in ('planar2', 'scara4', 'ch3-plant', 'planar2-flexible'):\n"
            "    r = getattr(R.load(name), 'rigid', R.load(name))   # a flexible one's links\n"
            "    r.terms([0.1] * r.n, [0.2] * r.n)\n"
            "print(sorted(m for m in sys.modules if m.startswith('twodof.sim')))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=600)
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_the_dynamics_evaluator_runs_one_compiled_signature_whatever_t_and_q_are():
    """A scalar t is broadcast to a read-only view, a read-only array another numba
    type: each new type compiles the evaluator again (0.2-0.3 s of a first run). Every
    call passes writable C arrays."""
    from twodof.robots.base import terms_for
    r = robots.load("planar2")
    q = np.array([0.1, 0.2])
    q.setflags(write=False)
    r.terms(q)
    r.terms([0.1, 0.2], t=0.5)
    r.terms(np.zeros((3, 2)), np.ones((3, 2)), t=np.zeros(3))
    r.mass_matrix(np.broadcast_to(q, (2, 2)))
    r.gravity([0, 1])
    ev = terms_for(r.kind)
    assert len(ev.eval_terms.signatures) == 1, ev.eval_terms.signatures
