"""The run-time loop of appendix C (twodof.runtime): against the engine, bumpless
switching, whole coefficient updates from another thread, logs, Ctrl-C."""

import re
import threading
import time

import numpy as np
import pytest
import scipy.io

from compile_events import compiled_in
from twodof import robots
from twodof.cli import main
from twodof.control.digital import Coefficients, Digital2DOF
from twodof.control.digitize import from_digital
from twodof.runtime import ControlLoop, SimulatedRobot
from twodof.runtime.run import run_scenario
from twodof.runtime.safety import SafetyPolicy
from twodof.sim.references import Hold
from twodof.sim.scenario import build_controllers, build_plant, load_scenario, simulate

T = 1e-3
BENCH = load_scenario("scara-bench")


def _controllers(which):
    return [None if d is None else from_digital(d)
            for d in build_controllers(BENCH, which, sample_time=T)]


def _bench_loop(which, rest=True, friction=True):
    """The bench run in the loop; `rest`: the step objects reset() to hold the robot at
    q0 (zero torque: joints 1, 2 feel no gravity), as the engine's start = "rest";
    `friction`: the scenario's joint friction on the simulated hardware."""
    plant = build_plant(BENCH)
    hw = SimulatedRobot(plant, T, q0=BENCH.q0, locked=BENCH.locked,
                        friction=BENCH.friction if friction else None)
    ctrls = _controllers(which)
    if rest:
        hold = plant.gravity(BENCH.q0)
        for j, c in enumerate(ctrls):
            if c is not None:
                c.reset(float(BENCH.q0[j]), float(BENCH.q0[j]), float(hold[j]))
    return ControlLoop(hw, ctrls, 1000.0, BENCH.reference)


@pytest.mark.parametrize("which", ["pd", "pid", "2dof"])
def test_loop_against_simulated_hardware_equals_the_engine(which):
    """The same bench run two ways: the (B.3)/(B.4)/(B.6) step objects in the loop, and
    the engine's state-space controllers (fig. 4.12-4.14 layout), both started at rest
    (reset() of each step object; the engine's rest_states of its canonical banks: two
    independent constructions of the same initial state)."""
    loop = _bench_loop(which)
    loop.run(3.0, realtime=False)
    eng = simulate(BENCH, which, duration=3.0)
    q_loop = loop.last_log["q"]
    np.testing.assert_allclose(q_loop, eng.q[:-1], atol=1e-9)


@pytest.mark.parametrize("frm, to", [("pid", "2dof"), ("2dof", "pid"), ("pd", "2dof"),
                                     ("2dof", "pd"), ("pid", "pd")])
def test_switching_controllers_is_bumpless(frm, to):
    """At 1.5 s joint 1 changes controller: |du| at the switch is below what the new
    controller changes u in one sample right after; without reset it jumps by newtons.
    Without friction: a joint held by static friction changes u less per sample, which
    says nothing about the transfer."""
    jumps = {}
    for bumpless in (True, False):
        loop = _bench_loop(frm, friction=False)
        loop.run(1.5, realtime=False)
        before = loop.last_log["u"][-1, 0]
        loop.request_switch(0, _controllers(to)[0], bumpless=bumpless)
        loop.run(0.01, realtime=False)
        u = loop.last_log["u"][:, 0]
        jumps[bumpless] = (abs(u[0] - before), np.max(np.abs(np.diff(u[:4]))))
    jump, next_change = jumps[True]
    assert jump < next_change
    assert jumps[False][0] > 100 * jump


def test_coefficient_changes_from_another_thread_are_applied_whole():
    """While the loop runs (real time), another thread sends new coefficients for joint 1,
    each once the loop has taken the one before: version v is u = v (r - y) with
    k = [c_v], h = q = [v c_v]. Every logged sample is one version, never a mix; the log
    changes version exactly as often as the loop says it applied a change; and a request
    is applied at the next cycle — the compiled loop returns for it — so versions change
    at any cycle, not only where the loop returns anyway (every 100 cycles, RETURN_EVERY,
    and at each full log block). Counts, not rates: the same verdict at any speed."""
    from twodof.runtime.loop import RETURN_EVERY
    rng = np.random.default_rng(1)
    versions = [Coefficients.of([v * c], [v * c], [c], T)
                for v, c in zip(range(1, 60), rng.uniform(0.5, 3.0, 59))]
    hw = SimulatedRobot(robots.load("ch3-plant", {"wr": 0.0}), T, q0=[0.0])
    loop = ControlLoop(hw, [Digital2DOF(versions[0])], 1000.0, Hold([0.01]))
    started, stop = threading.Event(), threading.Event()
    sent = [0]

    def writer():
        started.wait()
        i = 1
        while not stop.is_set():
            loop.request_coefficients(0, versions[i % len(versions)])
            sent[0] += 1
            i += 1
            while loop._pending and not stop.is_set():     # taken at the next cycle
                time.sleep(1e-4)
    th = threading.Thread(target=writer)
    th.start()
    try:
        rep = loop.run(1.0, realtime=True, on_start=lambda rt: started.set())
    finally:
        stop.set()
        started.set()
        th.join()
    log = loop.last_log
    gain = log["u"][:, 0] / (log["r"][:, 0] - log["q"][:, 0])
    assert np.all(np.abs(gain - np.round(gain)) < 1e-6)
    changes = np.flatnonzero(np.diff(np.round(gain))) + 1          # cycles of a new version
    first = int(round(gain[0]) != 1)                       # one applied before cycle 0
    assert changes.size + first == rep.changes_applied >= sent[0] - 1 >= 1
    chunk = int(RETURN_EVERY / T)
    assert np.any(changes % chunk != 0)


def test_real_time_run_writes_a_log_matlab_can_read(tmp_path):
    """`twodof run scara-bench` in real time: the .mat log has t, set-point, position,
    speed and u per joint."""
    # missed deadlines are not what this test checks: a loaded machine must not stop it
    rep, _ = run_scenario("scara-bench", rate=1000, duration=0.5, log=tmp_path / "bench",
                          safety=SafetyPolicy(misses=0, action="zero"))
    assert rep.cycles == 500
    m = scipy.io.loadmat(tmp_path / "bench.mat")
    for key in ("t", "r", "q", "qd", "u", "controller"):
        assert key in m
    assert m["q"].shape == (500, 4) and m["t"].size == 500
    assert np.all(m["controller"][:, :2] == 3) and np.all(m["controller"][:, 2:] == 0)
    csv = np.genfromtxt(tmp_path / "bench.csv", delimiter=",", names=True)
    np.testing.assert_allclose(csv["q_theta1"], m["q"][:, 0], rtol=1e-11)


def test_ctrl_c_keeps_the_log(tmp_path):
    """An interrupt in cycle 200 ends the run; the 199 cycles done are in the log."""
    class Interrupting(SimulatedRobot):
        def read_state(self):
            if self.t > 0.1985:
                raise KeyboardInterrupt
            return super().read_state()
    hw = Interrupting(build_plant(BENCH), T, q0=BENCH.q0, locked=BENCH.locked)
    loop = ControlLoop(hw, _controllers("2dof"), 1000.0, BENCH.reference, log=tmp_path / "x")
    rep = loop.run(1.0, realtime=False)
    assert rep.interrupted and rep.cycles == 199
    assert scipy.io.loadmat(tmp_path / "x.mat")["q"].shape == (199, 4)


def test_sigint_stops_the_compiled_loop_within_its_return_interval(tmp_path):
    """The compiled loop runs without Python between its returns: a SIGINT 0.3 s into a
    real-time run ends it within RETURN_EVERY (0.1 s) of loop time after the signal, all
    rows logged."""
    import os
    import signal
    import threading
    from twodof.runtime import loop as loop_mod
    hw = SimulatedRobot(build_plant(BENCH), T, q0=BENCH.q0, locked=BENCH.locked)
    # one log block for the whole run: the loop returns for nothing but its interval
    loop = ControlLoop(hw, _controllers("2dof"), 1000.0, BENCH.reference, log=tmp_path / "s",
                       block=5000)
    from twodof.runtime.realtime import now
    started, sent = [], []

    def interrupt():
        sent.append(now())
        os.kill(os.getpid(), signal.SIGINT)
    timer = threading.Timer(0.3, interrupt)

    def start(rt):
        started.append(now())
        timer.start()
    rep = loop.run(5.0, realtime=True, on_start=start)
    timer.join()
    assert rep.extra["compiled_cycle"] and rep.interrupted and rep.stop_reason == "SIGINT"
    # the loop is never ahead of its deadlines (cycle k starts at t0 + k T, t0 after
    # on_start): when the signal was sent at most (sent - started)/T + 1 cycles had begun,
    # whatever the machine's speed; then at most RETURN_EVERY of loop time to see it.
    # 5000 if nothing saw it.
    assert 0 < rep.cycles <= (sent[0] - started[0]) / T + 1 + loop_mod.RETURN_EVERY / T, \
        (rep.cycles, sent[0] - started[0])
    assert scipy.io.loadmat(tmp_path / "s.mat")["q"].shape == (rep.cycles, 4)


def test_run_cli_prints_deadlines_and_writes_the_log(tmp_path, capsys):
    """Real time on a shared machine: deadlines may be missed when other work runs (a
    warning line past 5 %); the run, its statistics and its log are the same either way."""
    code = main(["run", "scara-bench", "--rate", "1000", "--duration", "0.3", "--log",
                 str(tmp_path / "r")])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "missed" in out and "cycle time p50" in out and (tmp_path / "r.mat").exists()
    # the real-time set-up is said once, in the statistics (issue 23: also in the start line)
    assert (out + err).count("clock_nanosleep") == 1 and "real time  " in out


@pytest.mark.parametrize("argv, words", [
    (["run", "planar-flexible", "--duration", "0.1"], "is a cascade: it runs analog"),
    (["run", "nope"], "unknown scenario"),
    (["run", "scara-bench", "--rate", "0"], "--rate"),
])
def test_run_cli_errors_are_one_line(argv, words, capsys):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and words in err


def test_loop_rejects_a_controller_of_another_period():
    hw = SimulatedRobot(robots.load("ch3-plant", {"wr": 0.0}), T)
    c = Digital2DOF(Coefficients.of([1.0], [1.0], [1.0], 2e-3))
    with pytest.raises(Exception, match="period"):
        ControlLoop(hw, [c], 1000.0, Hold([0.0]))


@pytest.mark.parametrize("rate", [float("inf"), float("nan"), 0.0, -1.0, True, "1000"])
def test_prepare_run_refuses_a_rate_that_is_not_a_finite_positive_number(rate):
    """Issue 23: rate=inf went through (T = 0) to an AttributeError deep in discretize."""
    from twodof.runtime.run import prepare_run
    from twodof.sim.scenario import ScenarioError
    with pytest.raises(ScenarioError, match="rate must be a finite number > 0"):
        prepare_run("scara-bench", rate=rate)


def test_a_run_log_carries_the_controllers_it_ran(tmp_path):
    """Issue 21: a run log's metadata carries the controllers (and their design data) it
    ran. The .mat holds each joint's controller file; loaded back, each is the digital
    controller the scenario's design gives at the loop's T (coefficients and the plant
    of its provenance)."""
    from twodof.ctrlfile import loads
    from twodof.sim.scenario import build_controllers, load_scenario
    run_scenario("scara-bench", rate=1000.0, duration=0.05, realtime=False, log=tmp_path / "r")
    want = build_controllers(load_scenario("scara-bench"), "2dof", sample_time=1e-3)
    files = [str(x[0]) if x.size else "" for x in
             scipy.io.loadmat(tmp_path / "r.mat")["controller_files"].ravel()]
    assert len(files) == 4
    for f, w in zip(files, want):
        if w is None:
            assert not f.strip()
            continue
        got = loads(f)
        np.testing.assert_array_equal(got.h, w.h)
        np.testing.assert_array_equal(got.k, w.k)
        assert got.source["plant_den"] == w.source["plant_den"] and got.T == 1e-3


def _stream(tmp_path):
    """A two-joint stream of three rows, as a run writes it, with its controller files."""
    from twodof.control.digitize import digital_pd
    from twodof.ctrlfile import dumps
    from twodof.runtime.log import StreamLog
    log = StreamLog(tmp_path / "r", ["q1", "q2"], 1e-3, controllers=[
        dumps(digital_pd(100.0, 10.0, 1e-3)), None]).open()
    z = np.zeros((3, 2))
    log.put(np.arange(3) * 1e-3, z, z, z, z, np.zeros((3, 2), np.int8))
    log.close()
    return tmp_path / "r.stream"


def test_a_stream_header_holds_the_controller_files():
    from twodof.ctrlfile import loads
    from twodof.runtime.log import read_stream
    import tempfile
    from pathlib import Path
    with tempfile.TemporaryDirectory() as d:
        got = read_stream(_stream(Path(d)))
    assert got["controllers"][1] is None and loads(got["controllers"][0]).kind == "pd"


@pytest.mark.parametrize("edit, words", [
    (lambda h: h.pop("joints"), "joints must be a list"),
    (lambda h: h.update(joints="q1"), "joints must be a list"),
    (lambda h: h.update(T=float("nan")), "period T must be a number > 0"),
    (lambda h: h.update(T=True), "period T must be a number > 0"),
    (lambda h: h.update(columns=h["columns"][:-1]), "columns are not those of its joints"),
    (lambda h: h.update(controllers=[1, 2]), "one controller file (or null) per joint"),
    (lambda h: h.update(version=2), "version 2 is not supported"),
    (lambda h: h.update(extra=1), "unknown header fields"),
])
def test_a_stream_header_that_was_edited_is_one_line(tmp_path, capsys, edit, words):
    """A log read back is input like any other: `twodof log convert` of a stream whose
    header was edited names the field, exit 2 (a missing key was a KeyError, exit 1)."""
    import json
    raw = _stream(tmp_path).read_bytes()
    head, body = raw.split(b"\n", 1)
    h = json.loads(head)
    edit(h)
    (tmp_path / "e.stream").write_bytes(json.dumps(h).encode() + b"\n" + body)
    assert main(["log", "convert", str(tmp_path / "e.stream")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err


@pytest.mark.parametrize("kw, message", [
    ({"q0": [0.1]}, "q0 must be 2 finite numbers"),
    ({"q0": [0.1, 0.2, 0.3]}, "q0 must be 2 finite numbers"),
    ({"qd0": [0.0, float("nan")]}, "qd0 must be 2 finite numbers"),
    ({"q0": "ab"}, "q0 must be 2 numbers"),
    ({"locked": [2]}, "locked joint 2 is not one of 0..1"),
])
def test_a_simulated_robot_refuses_initial_states_of_the_wrong_length(kw, message):
    """The compiled core reads n positions and n speeds: q0 = [0.1] on the 2-joint arm
    read past the state (qd became 4.65e-313) and 3 values shifted into qd; now each is
    a HardwareError naming the argument."""
    from twodof.runtime.hardware import HardwareError
    with pytest.raises(HardwareError, match=re.escape(message)):
        SimulatedRobot(robots.load("planar2", "nominal"), 1e-3, **kw)


#: a simulation compiles the robot's engine; then one period of the simulated hardware
SIMULATE = 'import twodof\ntwodof.simulate("ch3-example", "pd")\n'
HOLD = """
from twodof.runtime import SimulatedRobot
from twodof.sim.scenario import build_plant, load_scenario
SimulatedRobot(build_plant(load_scenario("ch3-example")), 0.001).write_command([0.5])
"""


@pytest.mark.slow          # compiles the 1-joint robot's engine and plant period (~20 s)
def test_the_simulated_robot_builds_on_the_engines_compiled_rk4_step(tmp_path):
    """On caches where a simulation compiled the robot's engine, the simulated
    hardware's period (hold_work, hold_into) compiles without compiling the RK4 step
    (_integrate) or its work arrays (_new_work) again: the loop's calls have the engine's
    types (a writable reference, the member index an int64, not the literal 0). A first
    `twodof run` after a first `twodof simulate` took 15 s longer before."""
    compiled = compiled_in([SIMULATE, HOLD], tmp_path)
    assert "hold_into" in compiled and "hold_work" in compiled
    assert "_integrate" not in compiled and "_new_work" not in compiled
