"""The run-time loop under faults (issue 9): signals stop it cleanly, the streamed
log survives SIGKILL, every command is logged before it is sent, requests are
checked in the caller's thread, and controllers keep their derived fields."""

import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import scipy.io

import twodof
from twodof import robots
from twodof.control.digital import Coefficients, DigitalPD, DigitalPID
from twodof.control.digitize import digital_pd, digital_pid, discretize, from_digital
from twodof.control.kinds import get
from twodof.errors import DesignError
from twodof.runtime import ControlLoop, SimulatedRobot
from twodof.runtime.log import LogError, read_stream
from twodof.runtime.loop import LoopError
from twodof.sim.references import Hold

T = 1e-3
BLOCK = 200                               # rows per streamed block (the loop's default)
RUNS = int(os.environ.get("TWODOF_SIGNAL_RUNS", "50"))


def _start(log, rate=2000, duration=60.0):
    cmd = [sys.executable, "-m", "twodof.cli", "run", "scara-bench", "--rate", str(rate),
           "--duration", str(duration), "--log", str(log)]
    p = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    line = p.stderr.readline()                       # "running ..." once the loop starts
    assert line.startswith("running"), line
    return p


def _streamed_rows(stream) -> int:
    try:
        return read_stream(stream)["t"].size
    except LogError:                                 # not created yet, or no header yet
        return 0


def _wait_for_rows(p, stream, rows):
    """Wait until the run has streamed `rows` rows (its cycles run: the "running" line
    comes before the start-up, which takes what it takes on a loaded machine). The only
    time limit is against a hang: a run that has exited, or 10 minutes."""
    end = time.monotonic() + 600
    while _streamed_rows(stream) < rows:
        assert p.poll() is None, p.communicate()
        assert time.monotonic() < end, f"no {rows} rows in {stream} after 10 minutes"
        time.sleep(0.01)


def _contiguous(t, rate):
    assert t.size and t[0] == 0.0
    np.testing.assert_allclose(np.diff(t), 1.0 / rate, rtol=1e-6)


def _signal_case(tmp_path, i, rng):
    """One seeded case: SIGTERM, a double SIGINT, or SIGKILL after a random time."""
    how = ["SIGTERM", "SIGINT2", "SIGKILL"][i % 3]
    log = tmp_path / f"run{i}"
    rate = 2000
    p = _start(log, rate)
    stream = log.with_suffix(".stream")
    _wait_for_rows(p, stream, BLOCK)                 # the cycles run (an event, not a time)
    time.sleep(rng.uniform(0.0, 0.5))
    if how == "SIGTERM":
        p.send_signal(signal.SIGTERM)
    elif how == "SIGINT2":
        p.send_signal(signal.SIGINT)
        time.sleep(rng.uniform(0.0, 0.05))
        p.send_signal(signal.SIGINT)
    else:
        on_disk = _streamed_rows(stream)
        p.send_signal(signal.SIGKILL)
    out, err = p.communicate(timeout=600)            # a hang guard, not a speed bound
    if how == "SIGKILL":
        # what was on disk stays, in whole blocks from the first cycle (how much the kill
        # loses is test_sigkill_loses_only_the_block_being_filled's, at a known cycle)
        assert p.returncode == -signal.SIGKILL
        d = read_stream(stream)
        assert d["t"].size >= on_disk >= BLOCK and d["t"].size % BLOCK == 0
        _contiguous(d["t"], rate)
        return
    assert p.returncode == (143 if how == "SIGTERM" else 130), err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "stopped by" in lines[0] and "Traceback" not in err
    cycles = int(lines[0].split("after ")[1].split()[0])
    m = scipy.io.loadmat(log.with_suffix(".mat"))
    csv = np.genfromtxt(log.with_suffix(".csv"), delimiter=",", names=True)
    assert m["q"].shape[0] == cycles == csv.size
    _contiguous(np.atleast_1d(csv["t"]), rate)
    assert not log.with_suffix(".stream").exists()


@pytest.mark.slow
def test_signals_at_random_times_lose_at_most_one_block(tmp_path):
    """SIGTERM, a double SIGINT and SIGKILL, 50 seeded runs (TWODOF_SIGNAL_RUNS for more):
    after SIGTERM/SIGINT the log holds every cycle the run reports, parseable and
    contiguous; after SIGKILL the stream keeps what was on disk before the kill, in whole
    blocks from the first cycle."""
    rng = np.random.default_rng(2026)
    for i in range(RUNS):
        _signal_case(tmp_path, i, rng)


def test_sigterm_in_a_run_stops_it_and_keeps_the_log(tmp_path):
    """SIGTERM at 2 s of a 10 s run used to leave no log and no message."""
    _signal_case(tmp_path, 0, np.random.default_rng(1))


def test_a_second_sigint_during_the_log_write_loses_nothing(tmp_path):
    _signal_case(tmp_path, 1, np.random.default_rng(2))


_SELF_KILL = """
import os, signal, sys, time
import twodof
from twodof import robots
from twodof.control.digitize import from_digital
from twodof.control.digitize import discretize
from twodof.runtime import ControlLoop, SimulatedRobot
from twodof.runtime.log import LogError, read_stream
from twodof.sim.references import Hold

K, B, log = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]


class KilledAtCycle(SimulatedRobot):
    sent = 0

    def write_command(self, effort):
        KilledAtCycle.sent += 1
        if KilledAtCycle.sent == K:      # cycle K's row is logged, its command not sent
            full = (K // B) * B          # rows of the blocks handed to the log writer
            while not os.path.exists(log + ".stream") or \\
                    read_stream(log + ".stream")["t"].size < full:
                time.sleep(0.01)         # the writer thread's work, an event
            os.kill(os.getpid(), signal.SIGKILL)
        super().write_command(effort)


dc = discretize(twodof.lqr_2dof([1], [1, 0, 0], 1e6, 1e3), 1e-3)
hw = KilledAtCycle(robots.load("ch3-plant", {"wr": 0.0}), 1e-3, q0=[0.0])
ControlLoop(hw, [from_digital(dc)], 1000.0, Hold([0.1]), log=log, block=B).run(
    10.0, realtime=False)
"""


def test_sigkill_loses_only_the_block_being_filled(tmp_path):
    """A run SIGKILLed in cycle 1037 (blocks of 200 rows) once the log writer has written
    what it was handed: the stream holds the 1000 rows of the five full blocks, contiguous
    from the first cycle, and converts; only the 37 rows of the block being filled are
    lost. (At a kill at any moment the writer thread may also hold a block it has not
    written: the writes take microseconds, so it is behind by more only on a machine too
    slow to run the loop.)"""
    log = tmp_path / "k"
    r = subprocess.run([sys.executable, "-c", _SELF_KILL, "1037", str(BLOCK), str(log)],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == -signal.SIGKILL, r.stderr
    d = read_stream(log.with_suffix(".stream"))
    assert d["t"].size == 1000
    _contiguous(d["t"], 1000.0)
    assert twodof.cli.main(["log", "convert", str(log.with_suffix(".stream"))]) == 0
    assert scipy.io.loadmat(log.with_suffix(".mat"))["q"].shape == (1000, 1)


def test_a_killed_run_leaves_a_stream_that_converts(tmp_path):
    log = tmp_path / "k"
    p = _start(log)
    _wait_for_rows(p, log.with_suffix(".stream"), BLOCK)
    p.kill()
    p.communicate(timeout=600)
    assert twodof.cli.main(["log", "convert", str(log.with_suffix(".stream"))]) == 0
    m = scipy.io.loadmat(log.with_suffix(".mat"))
    assert m["q"].shape[1] == 4 and m["q"].shape[0] > 0


def test_an_unwritable_log_path_is_refused_before_the_run(tmp_path, capsys, monkeypatch):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    started = []
    monkeypatch.setattr(ControlLoop, "_warm", staticmethod(lambda *a: started.append(a)))
    code = twodof.cli.main(["run", "scara-bench", "--duration", "5",
                            "--log", str(blocker / "log")])
    err = capsys.readouterr().err
    assert code == 2 and "cannot write the log" in err and len(err.strip().splitlines()) == 1
    assert started == []               # refused before the start-up of the first cycle


def test_dotted_log_names_keep_their_own_files(tmp_path):
    """--log exp.v1 and exp.v2 used to become exp.csv/exp.mat both (with_suffix), the
    second run overwriting the first."""
    plant = robots.load("ch3-plant", {"wr": 0.0})
    dc = discretize(twodof.lqr_2dof([1], [1, 0, 0], 1e6, 1e3), T)
    for name, goal in (("exp.v1", 0.1), ("exp.v2", 0.2)):
        hw = SimulatedRobot(plant, T, q0=[0.0])
        ControlLoop(hw, [from_digital(dc)], 1000.0, Hold([goal]),
                    log=tmp_path / name).run(0.05, realtime=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == [
        "exp.v1.csv", "exp.v1.mat", "exp.v2.csv", "exp.v2.mat"]
    assert scipy.io.loadmat(tmp_path / "exp.v1.mat")["r"][-1, 0] == 0.1


class Recording(SimulatedRobot):
    """Simulated hardware that keeps every command it receives and interrupts at a cycle."""

    def __init__(self, *a, stop_at=None, **kw):
        super().__init__(*a, **kw)
        self.sent, self.stop_at = [], stop_at

    def write_command(self, effort):
        if self.stop_at is not None and len(self.sent) == self.stop_at:
            raise KeyboardInterrupt
        self.sent.append(np.array(effort, float))
        super().write_command(effort)


def test_every_command_sent_is_logged_first(tmp_path):
    """200 runs interrupted at random cycles: the hardware never has a command the log
    lacks (it used to get one more in 31 of 200)."""
    rng = np.random.default_rng(7)
    plant = robots.load("ch3-plant", {"wr": 0.0})
    dc = discretize(twodof.lqr_2dof([1], [1, 0, 0], 1e6, 1e3), T)
    for i in range(200):
        hw = Recording(plant, T, q0=[0.0], stop_at=int(rng.integers(0, 120)))
        loop = ControlLoop(hw, [from_digital(dc)], 1000.0, Hold([0.1]),
                           log=tmp_path / f"l{i}", block=16)
        rep = loop.run(0.2, realtime=False)
        sent = np.array(hw.sent).reshape(-1, 1)
        logged = loop.last_log["u"]
        assert rep.interrupted and len(logged) >= len(sent)
        np.testing.assert_array_equal(logged[:len(sent)], sent)
        m = scipy.io.loadmat(tmp_path / f"l{i}.mat")
        assert m["u"].shape[0] == len(logged)


# ------------------------------------------------------------------ requests

def _loop():
    hw = SimulatedRobot(robots.load("scara4", "nominal"), T, locked=(2, 3))
    c = [from_digital(digital_pd(4000, 100, T)), from_digital(digital_pd(2800, 70, T)), None,
         None]
    return ControlLoop(hw, c, 1000.0, Hold([0.0] * 4))


def test_coefficients_for_another_sampling_period_are_refused_when_requested():
    """T = 0.01 was applied silently to a 1 kHz loop."""
    loop = _loop()
    d = digital_pd(10, 1, 0.01)
    with pytest.raises(LoopError, match="T = 0.01 s on a loop of T = 0.001 s"):
        loop.request_coefficients(0, Coefficients.of(d.h, d.q, d.k, 0.01))


def test_coefficients_of_another_order_are_refused_when_requested():
    """They used to be accepted and stop the loop at the next cycle."""
    loop = _loop()
    with pytest.raises(DesignError, match="order 2"):
        loop.request_coefficients(0, Coefficients.of([1, 2, 3], [1, 2, 3], [1, -1.5, 0.5], T))


def test_a_request_for_a_locked_joint_is_refused():
    loop = _loop()
    with pytest.raises(LoopError, match="joint 3 has no controller"):
        loop.request_coefficients(2, Coefficients.of([1, 1], [1, 1], [1, 0], T))
    with pytest.raises(LoopError, match="joint 3 is locked"):
        loop.request_switch(2, from_digital(digital_pd(10, 1, T)))


def test_a_pd_layout_is_checked_when_requested():
    loop = _loop()
    with pytest.raises(DesignError, match="B.4"):
        loop.request_coefficients(0, Coefficients.of([2, -1], [2, -1], [1, 0.5], T))


def test_pd_set_coefficients_updates_its_gains():
    """With derivative="measured" the change used to be ignored, and a bumpless reset
    afterwards jumped to 905 instead of 5."""
    pd = DigitalPD(4000, 100, T, derivative="measured")
    d = digital_pd(10.0, 1.0, T)
    pd.set_coefficients(Coefficients.of(d.h, d.q, d.k, T))
    assert pd.Kp == pytest.approx(10.0) and pd.Kd == pytest.approx(1.0)
    assert pd.step(1.0, 0.5, 0.0, 0.0) == pytest.approx(5.0)
    pd.reset(0.5, 1.0, 5.0, r_dot=0.0, y_dot=0.0)
    assert pd.step(1.0, 0.5, 0.0, 0.0) == pytest.approx(5.0)


def test_pid_gains_follow_its_coefficients():
    pid = DigitalPID(4000, 800, 60, 3, T)
    d = digital_pid(100, 20, 5, 7, T)
    pid.set_coefficients(Coefficients.of(d.h, d.q, d.k, T))
    np.testing.assert_allclose(pid.gains, (100, 20, 5, 7), rtol=1e-9)


KINDS = {
    "2dof": discretize(twodof.lqr_2dof([1], [4.2358756, 0, 0], 1e11, 1e4), T, "tustin"),
    "polynomial": discretize(twodof.PID(400, 200, 40, N=20), T, "tustin"),
    "pd": digital_pd(4000, 100, T),
    "pid": digital_pid(4000, 800, 60, 3, T),
}
NEW = {
    "2dof": discretize(twodof.lqr_2dof([1], [4.2358756, 0, 0], 1e10, 1e4), T, "tustin"),
    "polynomial": discretize(twodof.PID(200, 100, 20, N=20), T, "tustin"),
    "pd": digital_pd(2000, 50, T),
    "pid": digital_pid(2000, 400, 30, 3, T),
}


@pytest.mark.parametrize("kind", list(KINDS))
def test_every_kind_after_a_change_and_after_a_bumpless_reset(kind):
    """After set_coefficients a controller steps exactly like one built with the new
    coefficients and the same past; after reset(y0, r0, u0) its first output at those
    inputs is u0 (to one sample of integral action, as reset() defines)."""
    rng = np.random.default_rng(3)
    r, y = rng.normal(0, 0.1, 50), rng.normal(0, 0.1, 50)
    a = get(kind).runner(KINDS[kind], math.inf)
    for ri, yi in zip(r[:25], y[:25]):
        a.step(ri, yi)
    new = NEW[kind]
    a.set_coefficients(Coefficients.of(new.h, new.q, new.k, T))
    b = get(kind).runner(new, math.inf)
    b._r[:], b._y[:], b._a[:], b._b[:] = a._r, a._y, a._a, a._b
    b.u = a.u
    if kind == "pd":
        b.bias = a.bias
    for ri, yi in zip(r[25:], y[25:]):
        assert a.step(ri, yi) == b.step(ri, yi)
    a.reset(0.2, 0.2 + 1e-4, 7.0)
    u1 = a.step(0.2 + 1e-4, 0.2)
    u2 = a.step(0.2 + 1e-4, 0.2)
    assert abs(u1 - 7.0) <= abs(u2 - u1) * (1 + 1e-9) + 1e-9
