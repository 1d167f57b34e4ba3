"""The serial-chain kernel (twodof.robots.chain) against Pinocchio on real arms, against the
hand-written planar2 and scara4 models written as URDFs, and against physics."""

import numpy as np
import pytest

from twodof import robots
from twodof.robots.urdf import SHIPPED, shipped_path

pin = pytest.importorskip("pinocchio")


def _pin_model(name):
    m = pin.buildModelFromUrdf(str(shipped_path(name)))
    if SHIPPED[name][1]:
        ids = [m.getJointId(k) for k in SHIPPED[name][1]]
        m = pin.buildReducedModel(m, ids, pin.neutral(m))
    return m


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_mass_matrix_bias_gravity_and_forward_dynamics_equal_pinocchios(name):
    """crba, rnea (q'' = 0), computeGeneralizedGravity and aba on 200 random states: the
    same numbers to 1e-10 relative (observed: ~1e-15)."""
    r = robots.load(name)
    m = _pin_model(name)
    d = m.createData()
    rng = np.random.default_rng(7)
    Q = rng.uniform(r.joint_limits[:, 0], r.joint_limits[:, 1], (200, r.n))
    QD = rng.uniform(-3, 3, (200, r.n))
    U = rng.uniform(-20, 20, (200, r.n))
    H, b = r.terms(Q, QD)                       # one vectorized call for all states
    G = r.gravity(Q)
    A = r.forward_dynamics(Q, QD, U)
    for k in range(200):
        Hp = pin.crba(m, d, Q[k]).copy()
        Hp = np.triu(Hp) + np.triu(Hp, 1).T
        np.testing.assert_allclose(H[k], Hp, rtol=0, atol=1e-10 * np.abs(Hp).max())
        bp = pin.rnea(m, d, Q[k], QD[k], np.zeros(r.n))
        np.testing.assert_allclose(b[k], bp, rtol=0, atol=1e-10 * max(1.0, np.abs(bp).max()))
        Gp = pin.computeGeneralizedGravity(m, d, Q[k])
        np.testing.assert_allclose(G[k], Gp, rtol=0, atol=1e-10 * max(1.0, np.abs(Gp).max()))
        ap = pin.aba(m, d, Q[k], QD[k], U[k])
        np.testing.assert_allclose(A[k], ap, rtol=0, atol=1e-10 * max(1.0, np.abs(ap).max()))


def pin_q(model, q):
    """Pinocchio's configuration of joint angles q: (cos q, sin q) for a continuous joint."""
    out = []
    for jm, qi in zip(list(model.joints)[1:], q):
        out += [np.cos(qi), np.sin(qi)] if jm.nq == 2 else [qi]
    return np.array(out)


def test_oblique_continuous_revolute_and_prismatic_joints_give_pinocchios_dynamics():
    """A generated 12-joint arm (robots.urdf.random_chain_urdf: continuous, revolute and
    prismatic joints about oblique axes as well as +-x, +-y, +-z, so Pinocchio builds its
    RevoluteUnboundedUnaligned, RevoluteUnaligned and PrismaticUnaligned joints) loads,
    and its H, C q' + G equal Pinocchio's crba and rnea (q'' = 0) on 100 random states to
    1e-12 of their largest entry."""
    from twodof.robots.urdf import random_chain_urdf
    text = random_chain_urdf(12, seed=5)
    r = robots.from_urdf(text)
    m = pin.buildModelFromXML(text)
    d = m.createData()
    shorts = {jm.shortname() for jm in list(m.joints)[1:]}
    assert {"JointModelRevoluteUnboundedUnaligned", "JointModelRevoluteUnaligned",
            "JointModelPrismaticUnaligned"} <= shorts, shorts
    rng = np.random.default_rng(2)
    Q = rng.uniform(r.joint_limits[:, 0], r.joint_limits[:, 1], (100, r.n))
    QD = rng.uniform(-2, 2, (100, r.n))
    H, b = r.terms(Q, QD)
    for k in range(100):
        qp = pin_q(m, Q[k])
        Hp = pin.crba(m, d, qp).copy()
        Hp = np.triu(Hp) + np.triu(Hp, 1).T
        np.testing.assert_allclose(H[k], Hp, rtol=0, atol=1e-12 * np.abs(Hp).max())
        bp = pin.rnea(m, d, qp, QD[k], np.zeros(r.n))
        np.testing.assert_allclose(b[k], bp, rtol=0, atol=1e-12 * np.abs(bp).max())


@pytest.mark.parametrize("which", ["panda", "chain12"])
def test_the_diagonal_and_gravity_kernel_equals_pinocchio(which):
    """ChainRobot.diag_and_gravity (O(n) per configuration, what joint_models bounds):
    the diagonal of crba and rnea(q, 0, 0) on 200 random configurations, to 1e-12 of the
    largest; and the diagonal is that of terms() bit for bit (the same composites)."""
    from twodof.robots.urdf import random_chain_urdf
    if which == "panda":
        r, m = robots.load("panda"), _pin_model("panda")
    else:
        text = random_chain_urdf(12, seed=6)
        r, m = robots.from_urdf(text), pin.buildModelFromXML(text)
    d = m.createData()
    rng = np.random.default_rng(4)
    Q = rng.uniform(r.joint_limits[:, 0], r.joint_limits[:, 1], (200, r.n))
    D = r.diag_and_gravity(Q)
    H, _ = r.terms(Q)
    np.testing.assert_array_equal(D[:, :r.n], np.diagonal(H, axis1=1, axis2=2))
    for k in range(200):
        qp = pin_q(m, Q[k])
        Hp = np.diag(pin.crba(m, d, qp))
        Gp = pin.rnea(m, d, qp, np.zeros(r.n), np.zeros(r.n))
        np.testing.assert_allclose(D[k, :r.n], Hp, rtol=0, atol=1e-12 * np.abs(Hp).max())
        np.testing.assert_allclose(D[k, r.n:], Gp, rtol=0, atol=1e-12 * np.abs(Gp).max())


# ------------------------------------------------------------------ the dissertation's robots

def _link(name, m, com, J):
    x, y, z = com
    return (f'<link name="{name}"><inertial><origin xyz="{x!r} {y!r} {z!r}"/>'
            f'<mass value="{m!r}"/><inertia ixx="{J!r}" ixy="0" ixz="0" iyy="{J!r}" iyz="0" '
            f'izz="{J!r}"/></inertial></link>')


def _joint(name, typ, parent, child, xyz, axis, lim=(-3.14159, 3.14159)):
    return (f'<joint name="{name}" type="{typ}"><parent link="{parent}"/>'
            f'<child link="{child}"/><origin xyz="{xyz[0]!r} {xyz[1]!r} {xyz[2]!r}"/>'
            f'<axis xyz="{axis}"/><limit lower="{lim[0]}" upper="{lim[1]}" effort="1e3" '
            'velocity="10"/></joint>')


def planar2_urdf(p) -> str:
    """(4.1)-(4.3) as a URDF: a vertical plane (x forward, z up), both joints about −y so
    that q > 0 lifts the link; J_i about the centre of mass (any axis: only y matters)."""
    return ('<robot name="planar2-urdf"><link name="base"/>'
            + _link("link1", p["m1"], (p["lc1"], 0, 0), p["J1"])
            + _link("link2", p["m2"], (p["lc2"], 0, 0), p["J2"])
            + _joint("q1", "revolute", "base", "link1", (0, 0, 0), "0 -1 0")
            + _joint("q2", "revolute", "link1", "link2", (p["l1"], 0, 0), "0 -1 0")
            + '<link name="tip"/><joint name="tip_fixed" type="fixed"><parent link="link2"/>'
              f'<child link="tip"/><origin xyz="{p["l2"]!r} 0 0"/></joint></robot>')


def scara4_urdf(p) -> str:
    """(A.1)-(A.4) as a URDF: θ1, θ2 about z, d3 along +z, θ4 about z; m3, m4 at the end
    of link 2 (distance l2), as the model puts them."""
    return ('<robot name="scara4-urdf"><link name="base"/>'
            + _link("l1", p["m1"], (p["lc1"], 0, 0), p["J1"])
            + _link("l2", p["m2"], (p["lc2"], 0, 0), p["J2"])
            + _link("l3", p["m3"], (0, 0, 0), p["J3"])
            + _link("l4", p["m4"], (0, 0, 0), p["J4"])
            + _joint("theta1", "revolute", "base", "l1", (0, 0, 0), "0 0 1")
            + _joint("theta2", "revolute", "l1", "l2", (p["l1"], 0, 0), "0 0 1")
            + _joint("d3", "prismatic", "l2", "l3", (p["l2"], 0, 0), "0 0 1", (-0.2, 0.2))
            + _joint("theta4", "revolute", "l3", "l4", (0, 0, 0), "0 0 1") + "</robot>")


@pytest.mark.parametrize("name, urdf", [("planar2", planar2_urdf), ("scara4", scara4_urdf)])
@pytest.mark.parametrize("load", [(0.0, 0.0), (0.6, 3.0)])
def test_the_dissertations_robots_written_as_urdf_give_their_hand_written_dynamics(name, urdf,
                                                                                   load):
    """H, C q' and G of the generic kernel equal planar2's (4.1)-(4.3) and scara4's
    (A.1)-(A.4) to 1e-12, with and without the load at the end effector."""
    hand = robots.load(name, "nominal").with_load(*load)
    chain = robots.from_urdf(urdf(hand.params), g=hand.params["g"], payload=load)
    rng = np.random.default_rng(3)
    lim = np.asarray(hand.joint_limits)
    Q = rng.uniform(np.maximum(lim[:, 0], -3), np.minimum(lim[:, 1], 3), (100, hand.n))
    QD = rng.uniform(-4, 4, (100, hand.n))
    H1, b1 = hand.terms(Q, QD)
    H2, b2 = chain.terms(Q, QD)
    scale = np.abs(H1).max()
    np.testing.assert_allclose(H2, H1, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(chain.gravity(Q), hand.gravity(Q), rtol=0,
                               atol=1e-12 * max(1.0, np.abs(hand.gravity(Q)).max()))
    np.testing.assert_allclose(b2, b1, rtol=0, atol=1e-12 * max(1.0, np.abs(b1).max()))


def test_gravity_is_the_gradient_of_the_potential_energy():
    """G = ∂V/∂q, V from the links' centres of mass (a separate, numpy computation)."""
    r = robots.load("panda").with_load(1.5, 0.01)
    q = np.array([0.3, -0.5, 0.4, -1.8, 0.2, 1.4, -0.6])
    h = 1e-6
    grad = np.array([(r.potential_energy(q + h * e) - r.potential_energy(q - h * e)) / (2 * h)
                     for e in np.eye(r.n)])
    np.testing.assert_allclose(r.gravity(q), grad, rtol=1e-7, atol=1e-7)


def test_energy_is_conserved_without_gravity_and_torque():
    """The unforced arm with g = 0 keeps its kinetic energy: RK4 at 0.1 ms over 1 s."""
    from twodof.sim.engine import simulate_system
    from twodof.sim.references import Hold
    r = robots.load("ur5").with_params(g=0.0)
    q0 = np.array([0.1, -1.0, 1.2, -0.4, 0.7, 0.0])
    qd0 = np.array([1.0, -0.5, 0.8, 1.5, -1.0, 2.0])
    res = simulate_system(r, None, Hold(q0), duration=1.0, dt=1e-4, q0=q0, qd0=qd0)
    E = r.kinetic_energy(res.q, res.qd)
    assert np.abs(E - E[0]).max() < 1e-8 * E[0]


def test_a_payload_adds_its_mass_at_the_flange():
    """mL at the flange: G changes by mL g times the flange's lever, from the kinematics."""
    r = robots.load("ur5")
    q = np.array([0.0, -0.6, 0.9, -1.0, 0.4, 0.0])
    dG = r.with_load(2.0, 0.0).gravity(q) - r.gravity(q)
    h = 1e-6
    z = lambda qq: r.forward_kinematics(qq)[2]                            # noqa: E731
    lever = np.array([(z(q + h * e) - z(q - h * e)) / (2 * h) for e in np.eye(6)])
    np.testing.assert_allclose(dG, 2.0 * r.params["g"] * lever, rtol=1e-6, atol=1e-8)


def test_mass_scale_scales_mass_and_inertia_and_keeps_the_centre_of_mass():
    r = robots.load("ur5")
    s = r.scaled([1.1, 1.0, 1.0, 1.0, 1.0, 0.5])
    assert s.params["m1"] == pytest.approx(1.1 * r.params["m1"])
    assert s.params["I6zz"] == pytest.approx(0.5 * r.params["I6zz"])
    assert s.params["c2z"] == r.params["c2z"]
    with pytest.raises(robots.RobotError, match="mass_scale"):
        r.scaled([1.0] * 5)
    with pytest.raises(robots.RobotError, match="must be > 0"):
        r.scaled([1.0] * 5 + [0.0])
