"""The dissertation's conclusions from its simulations, asserted on the shipped
scenarios. Each test names the figure it stands for. "Zero" steady-state error
is below 1e-4 rad (or m), the largest |e| over the 0.1 s before each event and
at the end."""

import numpy as np
import pytest

import twodof
from twodof import analysis as A
from twodof.sim.scenario import DesignContext, load_scenario, simulate

ZERO = 1e-4


@pytest.fixture(scope="module")
def runs():
    return {name: simulate(name, "all") for name in
            ("ch3-example", "planar-rigid", "scara-regulation", "scara-sine", "scara-bench")}


def _checkpoints(m):
    return dict(m.ss_before, end=m.ss_end)


@pytest.mark.parametrize("name, fig", [("ch3-example", "3.12"), ("planar-rigid", "4.6"),
                                       ("scara-regulation", "4.8, 4.9")])
def test_2dof_has_zero_steady_state_error_before_each_event_and_at_the_end(runs, name, fig):
    """Figs. 3.12, 4.6, 4.8, 4.9, 4.14."""
    res = runs[name]["2dof"]
    for j, m in enumerate(res.metrics()):
        if j in load_scenario(name).locked:
            continue
        for where, e in _checkpoints(m).items():
            assert e < ZERO, f"fig. {fig}: 2DOF |e| = {e:.2e} on {res.joint_names[j]} at {where}"


@pytest.mark.parametrize("name, fig", [("ch3-example", "3.10"), ("planar-rigid", "4.5"),
                                       ("scara-regulation", "4.8 (PD assumed)")])
def test_pd_keeps_a_steady_state_error_under_gravity_load_and_disturbance(runs, name, fig):
    """Figs. 3.10, 4.5: the error grows with the load and the disturbance."""
    res = runs[name]["pd"]
    for jn, m in zip(res.joint_names, res.metrics()):
        assert m.ss_end > ZERO, f"fig. {fig}: PD reaches zero error on {jn}"
        first = min(m.ss_before.values()) if m.ss_before else 0.0
        assert m.ss_end > first, f"fig. {fig}: PD error on {jn} does not grow after the events"


def test_pd_on_the_planar_robot_has_a_gravity_error_before_the_load(runs):
    """Fig. 4.5: the planar robot is in a vertical plane, PD cannot hold it exactly."""
    for m in runs["planar-rigid"]["pd"].metrics():
        assert m.ss_before["load@4s"] > ZERO


@pytest.mark.parametrize("name, fig", [("planar-rigid", "4.4"),
                                       ("scara-regulation", "4.8 (PID assumed)")])
def test_pid_reaches_zero_error_but_settles_slower_than_2dof_after_the_disturbance(runs, name,
                                                                                   fig):
    """Fig. 4.4: PID nulls the error (given time: the run is extended to 60 s) but its
    settling after the 5 N m disturbance is longer than the 2DOF's."""
    pid = simulate(name, "pid", duration=60.0).metrics()
    tdof = runs[name]["2dof"].metrics()
    ev = "disturbance@6s"
    for j, (mp, m2) in enumerate(zip(pid, tdof)):
        assert mp.ss_end < ZERO, f"fig. {fig}: PID does not reach zero error on joint {j + 1}"
        assert mp.settling[ev] > m2.settling[ev], \
            f"fig. {fig}: PID settles in {mp.settling[ev]:.3g} s, 2DOF in {m2.settling[ev]:.3g} s"


def _late_max(res, t0, t1):
    m = (res.t >= t0) & (res.t <= t1)
    return float(np.abs(res.e[m]).max())


def test_pid_on_the_time_varying_plant_is_slow_and_not_zero_error(runs):
    """Fig. 3.11: the plant varies too fast for the PID to null the error despite the IMP,
    and it rejects the disturbance more slowly than the 2DOF (fig. 3.12). By the
    criterion of every steady-state figure (max |e| in the final 0.1 s window) the PID's
    error is 1.51e-4, 1.5 times the band: a narrow margin, so the largest |e| after the
    disturbance transient (6..10 s, 5.7e-4) is checked too; the final window of a 60 s
    run gives 2.3e-4 (no slow transient). The 2DOF's is 1.3e-5."""
    pid, tdof = runs["ch3-example"]["pid"], runs["ch3-example"]["2dof"]
    assert 1.3 * ZERO < pid.metrics()[0].ss_end < 2 * ZERO
    assert _late_max(pid, 6.0, 10.0) > 4 * ZERO
    assert simulate("ch3-example", "pid", duration=60.0).metrics()[0].ss_end > 2 * ZERO
    assert _late_max(tdof, 6.0, 10.0) < ZERO
    ev = "disturbance@5s"
    assert pid.metrics()[0].settling[ev] > tdof.metrics()[0].settling[ev]


def test_control_effort_of_the_chapter_3_example_meets_the_criterion(runs):
    """Sec. 3.7.1: |u| <= 4, and the three controllers use similar effort (figs. 3.10-3.12)."""
    peaks = [runs["ch3-example"][c].metrics()[0].peak_u for c in ("pd", "pid", "2dof")]
    assert max(peaks) <= 4.0 and max(peaks) / min(peaks) < 1.25


def test_only_joint_3_is_disturbed_by_the_load_in_scara_regulation(runs):
    """Sec. 4.4.3, figs. 4.8, 4.9: only d3 has gravity, so only its error rises at 4 s."""
    res = runs["scara-regulation"]["2dof"]
    win = (res.t >= 4.0) & (res.t < 6.0)
    peak = np.abs(res.e[win]).max(axis=0)
    assert peak[2] > 100 * np.delete(peak, 2).max()


def test_scara_sine_error_response_is_zero_at_w0_and_tracking_error_is_below_1_percent(runs):
    """Fig. 4.10: e/r of the linear loop vanishes at w0; fig. 4.11: after the transients
    (t >= 20 s) the nonlinear tracking error is below 1 % of the amplitude."""
    scn = load_scenario("scara-sine")
    plants = DesignContext(scn).plants()
    c = scn.controllers["2dof"].spec
    res = runs["scara-sine"]["2dof"]
    for j in (0, 1):
        w0, amp = float(scn.reference.omega[j]), float(scn.reference.amplitude[j])
        lp = A.loop(twodof.lqr_2dof(*plants[j], c.rho[j], c.sigma[j], reference="sine",
                                    w0=w0))
        assert abs(A.error_response(lp, [w0])[0]) < 1e-9
        assert np.abs(res.e[res.t >= 20.0, j]).max() < 0.01 * amp


def test_bench_with_friction_pd_sticks_pid_is_slow_2dof_nulls_the_error():
    """Figs. 4.12-4.14 with the PUMA 560 friction of scara-bench.toml, over 12 s: the PD
    sticks with an error (5.6e-3, 3.3e-3 rad), the PID is still 6.2e-4, 2.3e-4 rad off,
    the 2DOF's integral breaks the joints free and nulls it (1.8e-12, 7.1e-6 rad)."""
    pd, pid, tdof = (simulate("scara-bench", c, duration=12.0).metrics()
                     for c in ("pd", "pid", "2dof"))
    for j in (0, 1):
        assert pd[j].ss_end > 30 * ZERO
        assert pid[j].ss_end > 2 * ZERO
        assert tdof[j].ss_end < 0.1 * ZERO


def test_bench_without_friction_the_pd_has_no_error():
    """The same bench without [friction] (and without gravity on joints 1, 2): the PD
    reaches zero error, so its error on the bench is the friction's."""
    from dataclasses import replace
    scn = replace(load_scenario("scara-bench"), friction=None)
    for m in simulate(scn, "pd").metrics()[:2]:
        assert m.ss_end < ZERO
