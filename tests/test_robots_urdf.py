"""Robots from URDF (twodof.robots.urdf): the shipped arms, what a bad description is told,
and an independent physics check in MuJoCo."""


import numpy as np
import pytest

from twodof import robots
from twodof.robots import RobotError
from twodof.robots.urdf import SHIPPED, shipped_path

pytest.importorskip("pinocchio")

LINK = ('<link name="{n}"><inertial><mass value="{m}"/><inertia ixx="{i}" ixy="0" ixz="0" '
        'iyy="{i}" iyz="0" izz="{i}"/></inertial></link>')
JOINT = ('<joint name="{n}" type="{t}"><parent link="{p}"/><child link="{c}"/>'
         '<origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>'
         '<limit lower="-1" upper="1" effort="10" velocity="1"/></joint>')


def arm(*extra_links, joints=None, links=None):
    """A two-link arm (base, a, b) with edits."""
    links = links or [LINK.format(n="a", m=1.0, i=0.1), LINK.format(n="b", m=1.0, i=0.1)]
    joints = joints or [JOINT.format(n="j1", t="revolute", p="base", c="a"),
                        JOINT.format(n="j2", t="revolute", p="a", c="b")]
    return ('<robot name="t"><link name="base"/>' + "".join(links) + "".join(extra_links)
            + "".join(joints) + "</robot>")


@pytest.mark.parametrize("name, n", [("ur3", 6), ("ur5", 6), ("ur10", 6), ("panda", 7)])
def test_the_shipped_arms_load_by_name_from_example_robot_data(name, n):
    r = robots.load(name)
    assert r.n == n and r.name == name and name in robots.available()
    assert shipped_path(name).is_file() and "example-robot-data" in str(shipped_path(name))
    assert all(np.isfinite(r.joint_limits).ravel())
    if name == "panda":      # the fingers are held: a tree made a chain
        assert "panda_finger_joint1" not in r.joint_names and set(SHIPPED[name][1])


def test_a_urdf_loads_from_text_or_path_and_keeps_names_limits_and_efforts(tmp_path):
    p = tmp_path / "arm.urdf"
    p.write_text(arm())
    for src in (arm(), str(p), p):
        r = robots.from_urdf(src)
        assert r.joint_names == ("j1", "j2") and r.link_names == ("a", "b")
        np.testing.assert_array_equal(r.joint_limits, [[-1, 1], [-1, 1]])
        assert r.effort_limits == (10.0, 10.0)


def test_continuous_joints_are_bounded_over_one_turn():
    r = robots.from_urdf(arm(joints=[JOINT.format(n="j1", t="continuous", p="base", c="a"),
                                     JOINT.format(n="j2", t="revolute", p="a", c="b")]))
    np.testing.assert_allclose(r.joint_limits[0], [-np.pi, np.pi])


@pytest.mark.parametrize("typ", ["continuous", "revolute", "prismatic"])
@pytest.mark.parametrize("axis", ["0 0.6 0.8", "0 -1 0", "0 0 -2", "1 1 0"])
def test_a_joint_about_any_axis_loads_with_its_unit_axis(typ, axis):
    """Oblique and negative axes (Pinocchio's *Unaligned joint classes, which for a
    continuous joint expose no axis) load; the kernel gets the URDF's axis normalized."""
    r = robots.from_urdf(arm(joints=[JOINT.format(n="j1", t=typ, p="base", c="a").replace(
        '<axis xyz="0 1 0"/>', f'<axis xyz="{axis}"/>'),
        JOINT.format(n="j2", t="revolute", p="a", c="b")]))
    a = np.array([float(v) for v in axis.split()])
    got = [r.params[k] for k in ("j1_ax", "j1_ay", "j1_az")]
    np.testing.assert_allclose(got, a / np.linalg.norm(a), rtol=0, atol=1e-15)
    assert r.joint_types[0] == ("P" if typ == "prismatic" else "R")


def test_locking_a_joint_merges_its_link():
    free = robots.from_urdf(arm())
    held = robots.from_urdf(arm(), lock={"j2": 0.0})
    assert held.n == 1
    # at q2 = 0 both links stand on the axis line: joint 1 sees both masses
    np.testing.assert_allclose(held.mass_matrix([0.3])[0, 0],
                               free.mass_matrix([0.3, 0.0])[0, 0], rtol=1e-12)


BAD = [
    ("<robot><link", "not well-formed XML"),
    ('<?xml version="1.0"?><!DOCTYPE r [<!ENTITY a "aaaa">]><robot/>', "DOCTYPE"),
    ("<model/>", "root element must be <robot>"),
    (arm(links=[LINK.format(n="a", m=-1.0, i=0.1), LINK.format(n="b", m=1.0, i=0.1)]),
     "link a: mass must be >= 0"),
    (arm(links=[LINK.format(n="a", m=1.0, i=-0.1), LINK.format(n="b", m=1.0, i=0.1)]),
     "link a: inertia is not positive definite"),
    (arm(links=[LINK.format(n="a", m=1.0, i=0.1),
                '<link name="b"><inertial><mass value="1"/><inertia ixx="1" ixy="0" ixz="0" '
                'iyy="0.1" iyz="0" izz="0.1"/></inertial></link>']),
     "link b: inertia violates the triangle inequality"),
    (arm(links=[LINK.format(n="a", m=1.0, i=0.1), '<link name="b"/>']),
     "link b (moved by joint j2) has no mass"),
    (arm(links=['<link name="a"><visual><geometry><mesh filename="a.stl"/></geometry></visual>'
                '</link>', '<link name="b"/>']), "mesh-only"),
    (arm(joints=[JOINT.format(n="j1", t="floating", p="base", c="a"),
                 JOINT.format(n="j2", t="revolute", p="a", c="b")]),
     "joint j1: type 'floating' is not supported"),
    (arm(joints=[JOINT.format(n="j1", t="revolute", p="base", c="a"),
                 JOINT.format(n="j2", t="revolute", p="a", c="b").replace(
                     "</joint>", '<mimic joint="j1"/></joint>')]), "joint j2: mimic"),
    (arm(LINK.format(n="c", m=1.0, i=0.1),
         joints=[JOINT.format(n="j1", t="revolute", p="base", c="a"),
                 JOINT.format(n="j2", t="revolute", p="a", c="b"),
                 JOINT.format(n="j3", t="revolute", p="a", c="c")]),
     "the robot is a tree, not a chain"),
    (arm(joints=[JOINT.format(n="j1", t="revolute", p="base", c="a"),
                 JOINT.format(n="j2", t="revolute", p="a", c="b").replace(
                     'xyz="0 0 0.5"', 'xyz="0 zero 0.5"')]), "joint j2 origin xyz"),
]


def _j1(typ="revolute", limit='<limit lower="-1" upper="1" effort="10" velocity="1"/>',
        axis="0 1 0", origin='xyz="0 0 0.5"', extra=""):
    """arm() with its first joint rewritten."""
    return arm(joints=[f'<joint name="j1" type="{typ}"><parent link="base"/><child link="a"/>'
                       f'<origin {origin}/><axis xyz="{axis}"/>{limit}{extra}</joint>',
                       JOINT.format(n="j2", t="revolute", p="a", c="b")])


#: what Pinocchio's parser (urdfdom) refuses with lines of its own on stderr around an
#: unhelpful one ("The XML stream does not contain a valid URDF model"), or lets through
#: as an absurd number: each one line naming the joint or link and what it needs (issue 23)
BAD += [
    (_j1("prismatic", limit=""), "joint j1: a prismatic joint needs <limit lower= upper= "
                                 "effort= velocity=>: its range (m)"),
    (_j1("revolute", limit=""), "joint j1: a revolute joint needs <limit"),
    (_j1("prismatic", limit='<limit lower="nan" upper="1" effort="1" velocity="1"/>'),
     "joint j1: <limit> lower='nan' is not a finite number"),
    (_j1(limit='<limit lower="-inf" upper="1" effort="1" velocity="1"/>'),
     "joint j1: <limit> lower='-inf' is not a finite number"),
    (_j1(limit='<limit lower="-1" upper="1" velocity="1"/>'),
     "joint j1: <limit> needs effort= (N m)"),
    (_j1("prismatic", limit='<limit lower="-1" upper="1" effort="1"/>'),
     "joint j1: <limit> needs velocity= (m/s)"),
    (_j1(limit='<limit lower="-1" upper="1" effort="-5" velocity="1"/>'),
     "joint j1: <limit> effort=-5 must be >= 0"),
    (_j1(limit='<limit lower="1" upper="-1" effort="1" velocity="1"/>'),
     "joint j1: limits 1..-1 rad are not a range"),
    (_j1(limit='<limit effort="1" velocity="1"/>'), "joint j1: limits 0..0 rad are not a range"),
    (_j1("prismatic", limit='<limit lower="-1e200" upper="1" effort="1" velocity="1"/>'),
     "joint j1: <limit> lower=-1e+200 is beyond +-1000 m"),
    (_j1(axis="0 0 0"), "joint j1: axis xyz '0 0 0' has no direction"),
    (_j1(extra='<dynamics damping="x"/>'), "joint j1: <dynamics> damping='x' is not a finite"),
    (_j1(origin='xyz="0 0 1e300"'), "joint j1: origin xyz '0 0 1e300' is more than 1000 m"),
    (arm(links=[LINK.format(n="a", m=1e300, i=0.1), LINK.format(n="b", m=1.0, i=0.1)]),
     "link a: mass 1e+300 kg is more than 1e+06 kg"),
    (arm(links=[LINK.format(n="a", m=1.0, i=0.1).replace('<mass', '<origin xyz="0 nan 0"/>'
                                                          '<mass'),
                LINK.format(n="b", m=1.0, i=0.1)]),
     "link a inertial origin xyz: '0 nan 0' is not 3 finite numbers"),
    (arm(LINK.format(n="b", m=1.0, i=0.1)), "two links are named 'b'"),
    (arm(joints=[JOINT.format(n="j1", t="revolute", p="base", c="a"),
                 JOINT.format(n="j2", t="revolute", p="a", c="zz")]),
     "joint j2: child link 'zz' is not a <link>"),
    (arm(joints=[JOINT.format(n="j1", t="revolute", p="base", c="a"),
                 JOINT.format(n="j2", t="revolute", p="a", c="b"),
                 JOINT.format(n="j3", t="revolute", p="b", c="a")]),
     "link a is the child of two joints, j1 and j3"),
]


@pytest.mark.parametrize("text, words", BAD, ids=[w[:30] for _, w in BAD])
def test_a_bad_description_is_one_line_naming_the_link_or_joint(text, words, capfd):
    """... and nothing else reaches the process's stderr (Pinocchio's parser writes there
    itself, past Python)."""
    with pytest.raises(RobotError) as e:
        robots.from_urdf(text)
    msg = str(e.value)
    assert words in msg and "\n" not in msg
    assert capfd.readouterr().err == ""


def test_a_locked_joint_needs_what_the_parser_needs_too():
    with pytest.raises(RobotError, match="joint j2: a revolute joint needs <limit"):
        robots.from_urdf(arm(joints=[JOINT.format(n="j1", t="revolute", p="base", c="a"),
                                     JOINT.format(n="j2", t="revolute", p="a", c="b").replace(
                                         '<limit lower="-1" upper="1" effort="10" '
                                         'velocity="1"/>', "")]), lock=["j2"])


def test_what_the_parser_skips_is_one_warning_and_stderr_stays_clean(capfd):
    """A <visual> urdfdom cannot read: it goes on without it; twodof says so in one
    warning instead of urdfdom's lines on stderr."""
    text = arm(links=['<link name="a"><visual><origin xyz="0 nan 0"/><geometry><box size="1 1 '
                      '1"/></geometry></visual><inertial><mass value="1"/><inertia ixx="0.1" '
                      'ixy="0" ixz="0" iyy="0.1" iyz="0" izz="0.1"/></inertial></link>',
                      LINK.format(n="b", m=1.0, i=0.1)])
    with pytest.warns(UserWarning, match="Could not parse visual element for Link \\[a\\]"):
        assert robots.from_urdf(text).n == 2
    assert capfd.readouterr().err == ""


def test_bad_arguments_are_named(tmp_path):
    with pytest.raises(RobotError, match="no such file"):
        robots.from_urdf(str(tmp_path / "none.urdf"))
    with pytest.raises(RobotError, match="not a regular file"):
        robots.from_urdf(str(tmp_path))
    with pytest.raises(RobotError, match="lock: no joint 'j9'"):
        robots.from_urdf(arm(), lock=["j9"])
    with pytest.raises(RobotError, match="payload"):
        robots.from_urdf(arm(), payload=(-1.0, 0.0))
    with pytest.raises(RobotError, match="flange 'nope'"):
        robots.from_urdf(arm(), flange="nope")
    with pytest.raises(RobotError, match="joint_limits"):
        robots.from_urdf(arm(), joint_limits=[[0, 1]])


def test_a_tree_becomes_a_chain_when_the_other_branch_is_locked():
    text = arm(LINK.format(n="c", m=1.0, i=0.1),
               joints=[JOINT.format(n="j1", t="revolute", p="base", c="a"),
                       JOINT.format(n="j2", t="revolute", p="a", c="b"),
                       JOINT.format(n="j3", t="revolute", p="a", c="c")])
    assert robots.from_urdf(text, lock=["j3"]).joint_names == ("j1", "j2")


# ------------------------------------------------------------------ MuJoCo, open loop

def _mujoco_model(name):
    mujoco = pytest.importorskip("mujoco")
    from twodof.robots.urdf import mujoco_model
    return mujoco, mujoco_model(name, dt=1e-3, g=9.81)


def test_the_same_torques_give_the_same_motion_in_mujoco():
    """UR5 from its URDF in MuJoCo and in twodof's engine (SimulatedRobot), both RK4 at
    1 ms with the torque held over each step, from the same state, 1 s of gravity-holding
    torque plus sinusoids of 2-5 N m: the joint trajectories agree to 1e-9 rad (observed
    3e-13: the same equations, two implementations)."""
    from twodof.runtime.hardware import SimulatedRobot
    mujoco, m = _mujoco_model("ur5")
    d = mujoco.MjData(m)
    r = robots.load("ur5")
    assert [m.joint(i).name for i in range(m.njnt)] == list(r.joint_names)
    q0 = np.array([0.3, -1.0, 1.2, -0.5, 0.8, 0.2])
    d.qpos[:] = q0
    sim = SimulatedRobot(r, 1e-3, q0=q0)
    G = r.gravity(q0)
    t = np.arange(1000) * 1e-3
    U = G + np.stack([(2 + 0.5 * i) * np.sin(2 * t + i) for i in range(6)], axis=1)
    worst = 0.0
    for k in range(t.size):
        d.qfrc_applied[:] = U[k]
        mujoco.mj_step(m, d)
        sim.write_command(U[k])
        worst = max(worst, float(np.abs(d.qpos - sim.q).max()))
    assert worst < 1e-9
    assert np.abs(sim.q - q0).max() > 0.1            # and the arm really moved
