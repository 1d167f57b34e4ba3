"""Frames along a run (twodof.viz.frames): the display rate, which sample each frame
shows, the poses, a diverged run, the events, and the results it refuses."""

import math

import numpy as np
import pytest

from twodof import robots
from twodof.sim.events import Event
from twodof.sim.results import SimResult
from twodof.viz import VizError, arm_of, frames_of
from twodof.viz.frames import MAX_FRAMES

PLANAR = robots.load("planar2", "real")
ARM = arm_of(PLANAR)


def run(duration=10.0, dt=1e-3, n=2, phases=None, meta=None, extra=None, q=None, name="2dof"):
    """A SimResult as the engine makes one: t = k dt, q a smooth motion, r its target."""
    t = np.arange(int(round(duration / dt)) + 1) * dt
    if q is None:
        q = np.stack([0.5 * np.sin(0.7 * t + j) for j in range(n)], -1)
    return SimResult(t=t, r=np.clip(q + 0.01, -10, 10), q=q, qd=np.gradient(q, dt, axis=0),
                     u=np.zeros_like(q), joint_names=tuple(f"q{j + 1}" for j in range(n)),
                     phases=dict(phases or {}), controller=name, meta=dict(meta or {}),
                     extra=dict(extra or {}))


def quat_to_matrix(x, y, z, w):
    """The rotation of a unit quaternion, written out (not scipy's)."""
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def test_a_10_s_run_at_1_khz_is_601_frames_at_60_per_second_each_the_nearest_sample():
    res = run()
    fr = frames_of({"2dof": res}, ARM)
    assert fr.fps == 60 and len(fr.t) == 601
    np.testing.assert_allclose(fr.t, np.arange(601) / 60, rtol=0, atol=1e-12)
    robot, ref = fr.tracks
    assert (robot.role, ref.role) == ("robot", "reference")
    for k in (0, 1, 7, 120, 599, 600):
        i = int(np.argmin(np.abs(res.t - k / 60)))
        assert abs(res.t[i] - k / 60) <= 0.5e-3
        np.testing.assert_allclose(robot.q[k], res.q[i], rtol=1e-6)
        np.testing.assert_allclose(ref.q[k], res.r[i], rtol=1e-6)


def test_each_frames_poses_are_the_arms_body_poses_at_that_sample():
    res = run()
    tr = frames_of(res, ARM).tracks[0]
    for k in (0, 33, 600):
        T = ARM.fk(tr.q[k].astype(float))
        for b in range(ARM.bodies):
            x, y, z, qx, qy, qz, qw = tr.poses[k, b].astype(float)
            assert math.isclose(qx * qx + qy * qy + qz * qz + qw * qw, 1, rel_tol=1e-6)
            np.testing.assert_allclose([x, y, z], T[b, :3, 3], atol=1e-6)
            np.testing.assert_allclose(quat_to_matrix(qx, qy, qz, qw), T[b, :3, :3], atol=1e-6)


def test_a_diverged_run_is_drawn_until_it_diverged_and_the_camera_frames_the_others():
    """The engine marks divergence with NaN from that sample on and meta diverged_at; the
    frames hold the last finite pose, ``until`` says when to stop drawing it, and the
    camera's box is that of the runs that did not diverge (and the reference)."""
    good = run(q=np.full((10001, 2), 0.1))
    q = good.q.copy()
    q[3000:3200] = 3.0                     # swinging wildly before it diverged
    q[3200:] = np.nan
    bad = SimResult(t=good.t, r=good.r, q=q, qd=good.qd, u=good.u,
                    joint_names=good.joint_names, phases={}, meta={"diverged_at": [3.2]})
    fr = frames_of({"good": good, "bad": bad}, ARM)
    assert [tr.role for tr in fr.tracks] == ["robot", "robot", "reference"]
    kept, wild = fr.tracks[0], fr.tracks[1]
    assert math.isinf(kept.until) and wild.until == 3.2
    assert np.all(np.isfinite(wild.poses)) and np.all(wild.q[192:] == wild.q[191])
    lo, hi = fr.bounds
    far = ARM.joint_points(np.array([3.0, 3.0]))       # where only the wild arm went
    assert np.any((far < lo - 1e-6) | (far > hi + 1e-6))
    for p in (ARM.flange_points(np.array([0.1, 0.1])), ARM.flange_points(np.array([0.11, 0.11]))):
        assert np.all(lo <= p + 1e-6) and np.all(p <= hi + 1e-6)


def test_events_put_a_payload_and_arrows_from_their_time_on_and_are_checked_against_the_runs():
    phases = {"move": 2.0, "load@4s": 4.0, "disturbance@6s": 6.0}
    events = (Event(4.0, "load", {"mL": 0.6, "JL": 3.0}),
              Event(6.0, "disturbance", {"torque": [5.0, -2.0]}))
    fr = frames_of({"2dof": run(phases=phases), "pd": run(phases=phases, name="pd")}, ARM,
                   events)
    for tr in fr.tracks[:2]:
        assert tr.payload == ((4.0, 0.6, 3.0),)
        assert tr.disturbance == ((6.0, [5.0, -2.0]),)
    assert [(t, k) for t, k, _ in fr.events] == [(4.0, "load"), (6.0, "disturbance")]
    with pytest.raises(VizError, match="load@5s is not an event of the run '2dof'"):
        frames_of(run(phases=phases), ARM, [Event(5.0, "load", {"mL": 1.0})])
    with pytest.raises(VizError, match="sim.Event"):
        frames_of(run(phases=phases), ARM, [{"t": 4.0}])


def test_a_flexible_run_adds_a_rotor_arm_at_qm():
    flex = robots.load("planar2-flexible", "real")
    res = run()
    qM = res.q + 0.02
    res = run(extra={"qM": qM})
    fr = frames_of({"2dof": res}, arm_of(flex))
    link, rotor, ref = fr.tracks
    assert (link.role, rotor.role, ref.role) == ("robot", "rotor", "reference")
    assert rotor.of == 0 and "qM" in rotor.label
    np.testing.assert_allclose(rotor.q[120], qM[2000], rtol=1e-6)


def test_a_long_run_is_shown_at_a_lower_rate_within_max_frames():
    fr = frames_of(run(duration=1000.0, dt=0.01), ARM)
    assert len(fr.t) <= MAX_FRAMES and fr.fps < 60
    assert fr.t[-1] == pytest.approx(1000.0, abs=1 / fr.fps)


def test_results_that_cannot_be_animated_are_refused_by_name():
    with pytest.raises(VizError, match="at least one run"):
        frames_of({}, ARM)
    with pytest.raises(VizError, match="run 'pd': the result has 4 joints, robot 'planar2' has 2"):
        frames_of({"pd": run(n=4)}, ARM)
    batch = run()
    batch = SimResult(t=batch.t, r=batch.r[None], q=batch.q[None], qd=batch.qd[None],
                      u=batch.u[None], joint_names=batch.joint_names, phases={},
                      batch_shape=(1,))
    with pytest.raises(VizError, match="batch"):
        frames_of({"x": batch}, ARM)
    with pytest.raises(VizError, match="metrics-only"):
        frames_of({"x": run(meta={"metrics_only": True})}, ARM)
    with pytest.raises(VizError, match="not a SimResult"):
        frames_of({"x": np.zeros(3)}, ARM)
    with pytest.raises(VizError, match="fps"):
        frames_of(run(), ARM, fps=0)


def test_runs_on_robots_of_other_lengths_are_each_drawn_with_their_own_arm():
    """A sweep's variant beside the nominal: each run's poses come from its own robot's
    (4.1); one reference ghost per arm."""
    longer = robots.load("planar2", {"l1": 1.3, "l2": 0.6})
    arms = {"nominal": ARM, "variant": arm_of(longer)}
    fr = frames_of({"nominal": run(), "variant": run(name="v")}, arms)
    assert [(tr.role, tr.arm) for tr in fr.tracks] == [("robot", 0), ("robot", 1),
                                                       ("reference", 0), ("reference", 1)]
    assert fr.arms[1] is arms["variant"]
    tr = fr.tracks[1]
    q = tr.q[100].astype(float)
    x, y = longer.forward_kinematics(q)
    T = arms["variant"].fk(q)[1]
    np.testing.assert_allclose(tr.poses[100, 1, :3], T[:3, 3], atol=1e-6)
    np.testing.assert_allclose(arms["variant"].flange_points(q), [x, 0, y], atol=1e-12)
    with pytest.raises(VizError, match="missing"):
        frames_of({"nominal": run(), "variant": run()}, {"nominal": ARM})


def test_two_runs_of_one_controller_are_told_apart_in_label_and_colour():
    fr = frames_of({"nominal": run(meta={"label": "PD", "kind": "pd"}),
                    "variant": run(meta={"label": "PD", "kind": "pd"})}, ARM)
    a, b = fr.tracks[:2]
    assert (a.label, b.label) == ("PD (nominal)", "PD (variant)") and a.color != b.color
