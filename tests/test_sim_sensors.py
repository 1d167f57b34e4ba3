"""Sensor and actuator effects of the sampled loop (issue 13): the engine and the
simulated hardware of `twodof run` agree sample for sample; quantization of a ramp is the
expected staircase; a delay of d samples shifts the response by exactly d samples; the
rate limit holds; noise is seeded; bad values are refused with one line."""

import math

import numpy as np
import pytest

from twodof import robots
from twodof.cli import main
from twodof.control.digitize import from_digital
from twodof.runtime import ControlLoop, SimulatedRobot
from twodof.runtime.hardware import HardwareError
from twodof.sim.engine import RunPlan, SimulationError, run
from twodof.sim.scenario import _pkg_dir, build_controllers, build_plant, load_scenario
from twodof.sim.sensors import SensorError, Sensors

BENCH = load_scenario("scara-bench")
T = 1e-3
RES = 2 * math.pi / (4096 * 50)          # a 4096-count encoder behind a 50:1 gear
SENS = Sensors(resolution=[RES, RES, 1e-6, RES], delay=2,
               rate_limit=[2000.0, 2000.0, math.inf, math.inf])


def _engine(which, sensors, duration=3.0):
    plan = RunPlan(build_plant(BENCH), build_controllers(BENCH, which), BENCH.reference,
                   duration=duration, dt=BENCH.dt, q0=BENCH.q0, locked=BENCH.locked,
                   friction=BENCH.friction, sensors=sensors)
    return run(plan)


@pytest.mark.parametrize("which", ["pd", "pid", "2dof"])
def test_the_engine_and_the_simulated_hardware_agree_with_sensors(which):
    """Two implementations (the compiled sampler, runtime/hardware.py in Python): the
    positions the loop measured are the engine's true positions through the encoder,
    to the last bit, over 3 s with quantization, a 2-sample delay and a rate limit."""
    eng = _engine(which, SENS)
    plant = build_plant(BENCH)
    hw = SimulatedRobot(plant, T, q0=BENCH.q0, locked=BENCH.locked, friction=BENCH.friction,
                        sensors=SENS)
    ctrls = [None if d is None else from_digital(d)
             for d in build_controllers(BENCH, which, sample_time=T)]
    for j, c in enumerate(ctrls):
        if c is not None:
            c.reset(float(BENCH.q0[j]), float(BENCH.q0[j]), 0.0)
    loop = ControlLoop(hw, ctrls, 1000.0, BENCH.reference)
    loop.run(3.0, realtime=False)
    measured = loop.last_log["q"][:, :2]
    expected = RES * np.floor(eng.q[:-1, :2] / RES + 0.5)
    np.testing.assert_array_equal(measured, expected)
    assert np.any(measured != eng.q[:-1, :2])            # the encoder did round


def test_quantization_of_a_ramp_is_the_expected_staircase():
    """Joint 1 coasting at 1 rad/s (no gravity, no friction, joint 2 locked): the encoder
    reads round(t / Δ) Δ at every period, a staircase of steps Δ = 0.01 rad."""
    flat = robots.load("planar2", "real").with_params(g=0.0)
    hw = SimulatedRobot(flat, T, qd0=[1.0, 0.0], locked=[1], sensors=Sensors(resolution=0.01))
    ys, qs = [], []
    for _ in range(500):
        qs.append(hw.q[0])
        ys.append(hw.read_state().position[0])
        hw.write_command([0.0, 0.0])
    ys, qs = np.array(ys), np.array(qs)
    np.testing.assert_allclose(qs, T * np.arange(500), atol=1e-12)       # the ramp
    np.testing.assert_array_equal(ys, 0.01 * np.floor(qs / 0.01 + 0.5))
    steps = np.diff(ys)
    assert set(np.round(steps, 12)) == {0.0, 0.01}


def test_a_delay_of_d_samples_shifts_the_response_by_exactly_d_samples():
    flat = robots.load("planar2", "real").with_params(g=0.0)
    cmds = [np.array([0.0, 0.0])] * 5 + [np.array([3.0, -1.0])] * 40
    runs = {}
    for d in (0, 3):
        hw = SimulatedRobot(flat, T, sensors=Sensors(delay=d))
        q = []
        for u in cmds:
            hw.write_command(u)
            q.append(hw.q.copy())
        runs[d] = np.array(q)
    np.testing.assert_array_equal(runs[3][3:], runs[0][:-3])
    assert np.all(runs[3][:8] == 0.0) and np.any(runs[0][5] != 0.0)


def test_the_rate_limit_bounds_every_change_of_the_applied_torque():
    eng = _engine("pd", Sensors(rate_limit=[100.0, 100.0, math.inf, math.inf]))
    du = np.abs(np.diff(eng.u[1:, :2], axis=0))
    assert du.max() <= 100.0 * T * (1 + 1e-12)
    free = _engine("pd", None)
    assert np.abs(np.diff(free.u[1:, :2], axis=0)).max() > 100.0 * T    # it did bind


def test_noise_is_seeded():
    noisy = Sensors(noise=[1e-4, 1e-4, 0.0, 0.0], seed=3)
    a, b = _engine("2dof", noisy, 1.0), _engine("2dof", noisy, 1.0)
    c = _engine("2dof", Sensors(noise=[1e-4, 1e-4, 0.0, 0.0], seed=4), 1.0)
    np.testing.assert_array_equal(a.q, b.q)
    assert np.any(a.q != c.q)
    hw = SimulatedRobot(robots.load("planar2", "real").with_params(g=0.0), T,
                        sensors=Sensors(noise=[1e-3, 0.0], seed=5))
    e = np.array([hw.read_state().position[0] for _ in range(4000)])
    assert abs(np.std(e) - 1e-3) < 0.05e-3 and abs(np.mean(e)) < 0.1e-3


@pytest.mark.parametrize("kw, words", [
    ({"resolution": -1.0}, "resolution must be >= 0"),
    ({"resolution": 0.0}, "resolution must be > 0"),
    ({"counts": [100, 100, 100, 100]}, "joint 3 is prismatic"),
    ({"resolution": 1e-3, "counts": 100}, "not both"),
    ({"delay": 1.5}, "whole number of samples"),
    ({"rate_limit": 0.0}, "rate_limit must be > 0"),
    ({"noise": [1e-3, 1e-3]}, "one value per joint (4)"),
])
def test_bad_sensors_are_refused(kw, words):
    with pytest.raises(SensorError, match=words.replace("(", r"\(").replace(")", r"\)")):
        Sensors(**kw).rows(4, ("R", "R", "P", "R"))
    with pytest.raises(SimulationError):
        _engine("pd", Sensors(**kw), 0.01)
    with pytest.raises(HardwareError):
        SimulatedRobot(build_plant(BENCH), T, sensors=Sensors(**kw))


def test_sensors_with_analog_controllers_are_an_error():
    plan = RunPlan(build_plant(BENCH), build_controllers(load_scenario("scara-regulation"), "pd"),
                   BENCH.reference, duration=0.01, q0=BENCH.q0, sensors=Sensors(delay=1))
    with pytest.raises(SimulationError, match="sampled"):
        run(plan)


@pytest.mark.parametrize("table, words", [
    ("delay = 1.5", "delay: must be a whole number"),
    ("counts = [100.0, 100.0, 100.0, 100.0]", "joint 3 is prismatic"),
    ("resolution = 0.0", "resolution must be > 0"),
    ("noise = -1.0", "noise: must be >= 0"),
    ("latency = 1", "unknown key 'latency'"),
])
def test_a_bad_sensors_table_is_one_line(tmp_path, capsys, table, words):
    f = tmp_path / "b.toml"
    f.write_text((_pkg_dir() / "scara-bench.toml").read_text() + "\n[sensors]\n" + table + "\n")
    assert main(["simulate", str(f), "--controller", "pd", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err


def test_a_sensors_table_needs_sampled_controllers(tmp_path, capsys):
    f = tmp_path / "r.toml"
    f.write_text((_pkg_dir() / "scara-regulation.toml").read_text() + "\n[sensors]\ndelay = 1\n")
    assert main(["simulate", str(f), "--controller", "pd", "--out", str(tmp_path / "o")]) == 2
    assert "sample_time" in capsys.readouterr().err


def test_a_sensors_table_runs_from_a_scenario_file(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text((_pkg_dir() / "scara-bench.toml").read_text() +
                 "\n[sensors]\nresolution = [3.07e-5, 3.07e-5, 1e-6, 3.07e-5]\ndelay = 1\n"
                 "rate_limit = "
                 "[2000.0, 2000.0, 0.0, 0.0]\nsource = \"assumed\"\n")
    assert main(["simulate", str(f), "--controller", "2dof", "--out", str(tmp_path / "o")]) == 0
