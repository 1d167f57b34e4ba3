"""The run-time loop's safety policy, with injected faults: a NaN reading, a joint driven
past its limit, a sleep in the hardware read, a sensor whose stamp stops, and the
`twodof run` exit it gives."""

import json
import time

import numpy as np
import pytest

from twodof.cli import main
from twodof.runtime import SimulatedRobot
from twodof.runtime.hardware import JointState
from twodof.runtime.run import prepare_run
from twodof.runtime.safety import SafetyError, SafetyPolicy

KP, KD = [400.0, 100.0, 0.0, 0.0], [40.0, 10.0, 0.0, 0.0]


class Faulty(SimulatedRobot):
    """The simulated SCARA with a fault injected into its reading from cycle `at`."""

    def __init__(self, base: SimulatedRobot, fault, at):
        self.__dict__.update(base.__dict__)
        self.fault, self.at, self.k = fault, at, 0
        self.sleep = time.sleep

    def read_state(self):
        st = super().read_state()
        k, self.k = self.k, self.k + 1
        if k < self.at:
            return JointState(st.position, st.velocity, stamp=k)
        if self.fault == "nan":
            p = st.position.copy()
            p[1] = np.nan
            return JointState(p, st.velocity, stamp=k)
        if self.fault == "sleep":
            self.sleep(0.003)
        if self.fault == "stall" and k == self.at:
            self.sleep(0.15)                 # one stall of a loaded machine: 150 periods
        if self.fault == "stale":
            return JointState(st.position, st.velocity, stamp=self.at)
        return JointState(st.position, st.velocity, stamp=k)


class VirtualClock:
    """The loop's clock with no time passing but what the hardware's `sleep` takes: the
    misses a test injects are then the only ones (a loaded CI machine's stalls are not)."""

    def __init__(self, monkeypatch):
        from twodof.runtime import realtime
        self.t = 1000.0
        monkeypatch.setattr(realtime, "now", lambda: self.t)
        monkeypatch.setattr(realtime, "wait_until", self.wait_until)

    def wait_until(self, deadline, spin=0.0):
        self.t = max(self.t, deadline)

    def sleep(self, s):
        self.t += s


def loop_with(fault=None, at=0, clock=None):
    loop, scn = prepare_run("scara-bench", 1000, "2dof")
    if fault is not None:
        loop.hw = Faulty(loop.hw, fault, at)
        if clock is not None:
            loop.hw.sleep = clock.sleep
    return loop


def test_a_nan_reading_gets_zero_torque_in_the_same_cycle_and_is_logged(tmp_path):
    loop = loop_with("nan", 50)
    loop.log = tmp_path / "run"
    rep = loop.run(1.0, realtime=False, safety=SafetyPolicy(action="hold", kp=KP, kd=KD,
                                                            hold_time=0.1))
    f = rep.fault
    assert f.reason == "a state value is not finite" and f.joint == 1 and f.cycle == 50
    log = loop.last_log
    assert np.all(log["u"][1:50, :2] != 0) and np.all(log["u"][50:] == 0)  # hold: q not finite
    assert np.all(log["controller"][50:] == 127) and np.all(log["controller"][:50, :2] == 3)
    assert rep.cycles == 50 + 1 + 100 and rep.stop_reason == "safety"
    saved = json.loads((tmp_path / "run.fault.json").read_text())
    assert saved["fault"]["cycle"] == 50 and "not finite" in saved["text"]


def test_a_joint_past_its_limit_is_held_where_it_was_by_the_safety_pd():
    # scara-bench moves joint 1 from -1 to -0.5 rad: a limit at -0.9 is crossed on the way
    loop = loop_with()
    pol = SafetyPolicy(q_min=[-1.1, -0.2, -1, -1], q_max=[-0.9, 0.6, 1, 1], action="hold",
                       kp=[4000.0, 1000.0, 0, 0], kd=[400.0, 60.0, 0, 0], hold_time=1.0)
    rep = loop.run(3.0, realtime=False, safety=pol)
    f, log = rep.fault, loop.last_log
    k = f.cycle
    assert f.reason == "position outside its limits" and f.joint == 0
    assert log["q"][k, 0] > -0.9 >= log["q"][k - 1, 0]          # the first cycle past it
    # from that cycle the torque is the PD about the position of that cycle
    q_hold = log["q"][k, :2]
    want = np.array(pol.kp[:2]) * (q_hold - log["q"][k:, :2]) - \
        np.array(pol.kd[:2]) * log["qd"][k:, :2]
    np.testing.assert_allclose(log["u"][k:, :2], want, rtol=1e-12, atol=1e-9)
    # and it holds: joint 1 stops within a few mrad of where the fault found it
    assert abs(log["q"][-1, 0] - q_hold[0]) < 0.02 and abs(log["qd"][-1, 0]) < 0.05
    assert rep.cycles == k + 1 + 1000


def test_a_sleep_in_the_hardware_read_stops_after_k_missed_deadlines():
    # real time, a real 3 ms sleep from cycle 100: the fault comes by cycle 110 (earlier if
    # the machine itself made the cycles before late)
    loop = loop_with("sleep", 100)
    rep = loop.run(1.0, realtime=True, safety=SafetyPolicy(misses=10, action="zero",
                                                           hold_time=0.05))
    f = rep.fault
    assert f.reason == "consecutive missed deadlines" and f.joint is None
    assert f.cycle <= 110 and f.detail == "10 in a row"
    log = loop.last_log
    assert np.all(log["u"][f.cycle:] == 0) and np.all(log["controller"][f.cycle:] == 127)
    assert np.any(log["u"][f.cycle - 1, :2] != 0)        # the cycle before was still control


def test_the_kth_missed_deadline_in_a_row_makes_the_next_cycle_safe(monkeypatch):
    clock = VirtualClock(monkeypatch)
    loop = loop_with("sleep", 100, clock)
    rep = loop.run(1.0, realtime=True, safety=SafetyPolicy(misses=10, action="zero",
                                                           hold_time=0.05))
    # cycles 100..109 each take the 3 ms: the tenth in a row is 109, the safe action 110
    # (the safe cycles read with the sleep too: 100..160 are all late)
    assert rep.fault.cycle == 110 and rep.cycles == 110 + 1 + 50 and rep.missed == 61
    log = loop.last_log
    assert np.all(log["controller"][110:] == 127) and np.all(log["controller"][:110, :2] == 3)


def test_a_scenario_run_counts_a_long_stall_and_faults_on_it_only_when_asked(monkeypatch):
    # the CI failure of stop 18: one ~120 ms stall ended `twodof run scara-bench` (the
    # simulated robot) with "100 missed deadlines in a row"
    from twodof.runtime.run import safety_policy
    from twodof.sim.scenario import load_scenario
    scn = load_scenario("scara-bench")
    assert safety_policy(scn).misses == 0
    clock = VirtualClock(monkeypatch)
    loop = loop_with("stall", 100, clock)
    rep = loop.run(0.5, realtime=True, safety=safety_policy(scn))
    # cycle 100 ends 150 ms late; the cycles after it run at once until back on time:
    # cycle k is late while 100 T + 0.15 s > (k + 1) T, k = 100..248
    assert rep.fault is None and rep.cycles == 500 and rep.missed == 149
    loop = loop_with("stall", 100, clock)
    rep = loop.run(0.5, realtime=True, safety=safety_policy(scn, misses=100))
    assert rep.fault.reason == "consecutive missed deadlines" and rep.fault.cycle == 200


def test_a_sensor_whose_stamp_stops_is_a_stale_reading():
    loop = loop_with("stale", 30)
    rep = loop.run(1.0, realtime=False, safety=SafetyPolicy(stale=3, action="stop"))
    f = rep.fault
    assert f.reason == "stale sensor reading"
    # stamps 0..29, then 30 repeated: the third repeat (cycle 33) is the fault
    assert f.cycle == 33 and rep.cycles == 34
    assert np.all(loop.last_log["u"][33] == 0) and np.any(loop.last_log["u"][32, :2] != 0)


def test_stop_ends_the_loop_in_the_cycle_of_the_fault():
    loop = loop_with("nan", 20)
    rep = loop.run(1.0, realtime=False, safety=SafetyPolicy(action="stop"))
    assert rep.fault.cycle == 20 and rep.cycles == 21


def test_the_compiled_cycle_checks_the_state_as_the_python_path_does():
    # the same limit fault on the compiled path (SimulatedRobot as shipped) and on the
    # Python path (a subclass that reads the same values)
    pol = SafetyPolicy(q_max=[-0.9, 1, 1, 1], action="zero", hold_time=0.01)
    a = loop_with()
    ra = a.run(2.0, realtime=False, safety=pol)
    b = loop_with("nan", 10 ** 9)                      # never faulty: only the path differs
    rb = b.run(2.0, realtime=False, safety=pol)
    assert ra.extra["compiled_cycle"] and not rb.extra["compiled_cycle"]
    assert ra.fault.cycle == rb.fault.cycle
    for key in ("q", "qd", "u", "r", "controller"):
        np.testing.assert_array_equal(a.last_log[key], b.last_log[key])


@pytest.mark.parametrize("kw, msg", [
    (dict(action="brake"), "zero, hold or stop"),
    (dict(misses=-1), "misses must be an integer >= 0"),
    (dict(q_min=[0, 0, 0, 0], q_max=[0, 1, 1, 1]), "q_min must be below q_max"),
    (dict(q_min=[0, 0]), "4 values, one per joint"),
    (dict(action="hold"), "needs kp > 0"),
    (dict(stale=0), "stale must be an integer >= 1"),
])
def test_a_bad_policy_is_an_error_naming_it(kw, msg):
    with pytest.raises(SafetyError, match=msg):
        SafetyPolicy(**kw).guard(4)


def test_run_cli_safety_stop_is_one_line_exit_2_and_the_fault_file(tmp_path, capsys):
    from twodof.sim.scenario import shipped_text
    text = shipped_text("scara-bench") + ('\n[safety]\nq_max = [-0.9, 1.0, 1.0, 1.0]\n'
                                          'action = "hold"\nhold_time = 0.1\n')
    (tmp_path / "bench.toml").write_text(text)
    code = main(["run", str(tmp_path / "bench.toml"), "--duration", "3", "--no-realtime",
                 "--log", str(tmp_path / "r")])
    out, err = capsys.readouterr()
    assert code == 2
    last = err.strip().splitlines()[-1]
    assert last.startswith("twodof: error: safety stop: position outside its limits (joint 1 "
                           "theta1) at t = ") and "applied hold" in last
    assert (tmp_path / "r.fault.json").exists() and (tmp_path / "r.csv").exists()


def test_a_speed_above_its_bound_is_a_fault_on_that_joint():
    loop = loop_with()
    rep = loop.run(3.0, realtime=False, safety=SafetyPolicy(qd_max=[10, 0.3, 10, 10],
                                                            action="zero", hold_time=0.0))
    f, log = rep.fault, loop.last_log
    assert f.reason == "speed above its bound" and f.joint == 1
    assert abs(log["qd"][f.cycle, 1]) > 0.3 >= np.max(np.abs(log["qd"][:f.cycle, 1]))


def test_a_fault_the_run_ends_before_applying_is_not_reported(monkeypatch):
    # the 5th consecutive miss in the last cycle: no cycle applied a safe action
    loop = loop_with("sleep", 95, VirtualClock(monkeypatch))
    rep = loop.run(0.1, realtime=True, safety=SafetyPolicy(misses=5, action="zero"))
    assert rep.cycles == 100 and rep.fault is None
    assert not np.any(loop.last_log["controller"] == 127)


def test_a_switch_to_a_controller_the_bank_cannot_step_runs_it_in_python():
    from twodof.control.digital import DigitalPID

    class Mine(DigitalPID):
        def step(self, r, y, r_dot=None, y_dot=None):
            return DigitalPID.step(self, r, y, r_dot, y_dot)
    loop = loop_with()
    loop.run(0.2, realtime=False)
    pid = prepare_run("scara-bench", 1000, "pid")[0].controllers[0]
    loop.request_switch(0, Mine.from_coefficients(pid.coefficients))   # applied in the run
    loop.run(0.5, realtime=False)
    assert len(np.unique(loop.last_log["u"][:, 0])) > 400       # stepped every cycle


def test_a_switch_to_a_wider_controller_mid_run_repacks_the_bank():
    from twodof.control.digital import Coefficients, Digital2DOF
    loop, _ = prepare_run("scara-bench", 1000, "pd")
    c = loop.controllers[0]
    k = [1.0, -1.5, 0.3, 0.2, 0.01]                 # order 4, wider than the PD's bank
    wide = Digital2DOF(Coefficients.of([c.Kp, 0, 0, 0, 0], [c.Kp, 0, 0, 0, 0], k, c.T))
    loop.request_switch(0, wide)
    rep = loop.run(0.1, realtime=False)
    assert rep.cycles == 100 and rep.changes_applied == 1
    assert np.all(loop.last_log["controller"][:, 0] == 3)


def test_on_start_raising_undoes_the_real_time_set_up():
    import os
    before = os.sched_getscheduler(0), os.sched_getaffinity(0)
    loop = loop_with()

    def boom(rt):
        raise RuntimeError("on_start failed")
    with pytest.raises(RuntimeError):
        loop.run(0.1, realtime=True, rt_priority=10, cpu=sorted(before[1])[0], on_start=boom)
    assert (os.sched_getscheduler(0), os.sched_getaffinity(0)) == before


def test_a_safety_table_leaves_a_joint_unbounded_with_inf_and_refuses_nan(tmp_path, capsys):
    from twodof.sim.scenario import ScenarioError, load_scenario, shipped_text
    from twodof.runtime.run import safety_policy
    base = shipped_text("scara-bench")
    (tmp_path / "a.toml").write_text(base + '\n[safety]\nq_max = [-0.9, inf, inf, inf]\n'
                                     'q_min = -inf\nqd_max = [inf, 0.3, inf, inf]\n')
    pol = safety_policy(load_scenario(tmp_path / "a.toml"))
    assert pol.q_max == (-0.9, np.inf, np.inf, np.inf) and pol.q_min == (-np.inf,) * 4
    lo, hi, vmax = pol.guard(4)[:3]
    assert np.isinf(hi[1:]).all() and hi[0] == -0.9 and vmax[1] == 0.3
    (tmp_path / "b.toml").write_text(base + '\n[safety]\nq_max = [nan, 1, 1, 1]\n')
    with pytest.raises(ScenarioError, match=r"q_max: must be numbers or ±inf, got \[nan"):
        load_scenario(tmp_path / "b.toml")
    (tmp_path / "c.toml").write_text(base + '\n[safety]\nkp = [inf, 1, 1, 1]\n')
    with pytest.raises(ScenarioError, match="kp: must be finite"):
        load_scenario(tmp_path / "c.toml")


def test_an_unknown_safety_override_is_a_safety_error_naming_it():
    """safety_policy(scn, misess=3) names the misspelt setting (a TypeError from the
    dataclass before)."""
    from twodof.runtime.run import safety_policy
    from twodof.runtime.safety import SafetyError
    from twodof.sim.scenario import load_scenario
    with pytest.raises(SafetyError, match=r"unknown safety settings \['misess'\]"):
        safety_policy(load_scenario("scara-bench"), misess=3)
