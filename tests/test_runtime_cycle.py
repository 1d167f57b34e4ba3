"""The compiled cycle: the controller bank steps as the Python controllers do, to the
bit; the compiled path and the Python path give the same run; the compiled loop
allocates nothing per cycle."""

import copy
import tracemalloc

import numpy as np
import pytest

from twodof.control.kernels import step_bank
from twodof.runtime import SimulatedRobot
from twodof.runtime.cycle import pack, unpack
from twodof.runtime.run import prepare_run


@pytest.mark.parametrize("which", ["2dof", "direct", "pd", "pd-measured", "pid"])
def test_the_bank_steps_every_kind_as_its_python_step_to_the_bit(which):
    loop, _ = prepare_run("scara-bench", 1000, which.split("-")[0].replace("direct", "2dof"))
    ctrls = loop.controllers
    for c in ctrls:
        if c is not None and which == "direct":
            c.form = "direct"
        if c is not None and which == "pd-measured":
            c.derivative = "measured"
    for c in ctrls:
        if c is not None:
            c.umax = 50.0                        # saturation and anti-windup are exercised
    twin = copy.deepcopy(ctrls)
    if which.startswith("pd"):
        for c in ctrls + twin:
            if c is not None:
                c.bias = 3.0                     # a bumpless switch's decaying bias
    bank = pack(twin, loop.T)
    rng = np.random.default_rng(7)
    n = len(ctrls)
    u = np.zeros(n)
    sat = 0
    for _ in range(3000):
        r, y, rd, yd = (rng.normal(scale=0.3, size=n) for _ in range(4))
        want = [0.0 if c is None else c.step(r[j], y[j], rd[j], yd[j])
                for j, c in enumerate(ctrls)]
        step_bank(bank.arrays(), r, rd, y, yd, u)
        assert u.tolist() == want
        sat += int(np.sum(np.abs(u) == 50.0))
    assert sat > 100
    unpack(bank, twin, u)
    for a, b in zip(ctrls, twin):
        if a is not None:
            assert a.state() == b.state()
            assert getattr(a, "bias", 0.0) == getattr(b, "bias", 0.0)


class PythonPath(SimulatedRobot):
    """The same simulated robot, read and written through Python (not the compiled cycle)."""

    def __init__(self, base):
        self.__dict__.update(base.__dict__)

    def read_state(self):
        return super().read_state()


def _moved_events(tmp_path):
    """scara-regulation with its events at 0.2345 s and 0.3717 s: inside the compiled
    loop's blocks (4 s and 6 s fall on their 0.1 s returns)."""
    from twodof.sim.scenario import shipped_text
    text = shipped_text("scara-regulation")
    assert "t = 4.0" in text and "t = 6.0" in text
    f = tmp_path / "moved.toml"
    f.write_text(text.replace("t = 4.0", "t = 0.2345").replace("t = 6.0", "t = 0.3717"))
    return f


@pytest.mark.parametrize("scenario, which, seconds", [
    ("scara-bench", "2dof", 3.0), ("scara-bench", "pd", 3.0), ("scara-bench", "pid", 3.0),
    ("scara-regulation", "2dof", 7.0),       # its two events, at 4 s and 6 s
    ("moved", "2dof", 0.6)])
def test_the_compiled_cycle_gives_the_python_paths_run(scenario, which, seconds, tmp_path):
    if scenario == "moved":
        scenario = _moved_events(tmp_path)
    a, scn = prepare_run(scenario, 1000, which)
    assert scenario == "scara-bench" or len(scn.events) >= 2
    b, _ = prepare_run(scenario, 1000, which)
    b.hw = PythonPath(b.hw)
    ra, rb = a.run(seconds, realtime=False), b.run(seconds, realtime=False)
    assert ra.extra["compiled_cycle"] and not rb.extra["compiled_cycle"]
    for key in ("q", "qd", "u", "r", "controller"):
        np.testing.assert_array_equal(a.last_log[key], b.last_log[key])
    np.testing.assert_array_equal(a.hw.q, b.hw.q)
    for ca, cb in zip(a.controllers, b.controllers):
        if ca is not None:
            assert ca.state() == cb.state()


def _block_args(loop, N, B):
    """The compiled loop's arguments as ControlLoop.run makes them, for N cycles in log
    blocks of B rows."""
    from twodof.runtime.safety import SafetyPolicy
    from twodof.runtime import rt_layout as C
    n = loop.n
    ba = pack(loop.controllers, loop.T).arrays()
    t = np.arange(N) * loop.T
    r_all, rd_all, _ = loop.setpoint.evaluate(t)
    pre = (np.ascontiguousarray(r_all), np.ascontiguousarray(rd_all))
    guard = SafetyPolicy(misses=0, action="zero").guard(n)
    log = (np.zeros(B), *(np.zeros((B, n)) for _ in range(4)), np.zeros((B, n), np.int64))
    io = (pre, np.zeros(n), np.zeros(n), np.zeros(n), guard, log, np.zeros(n, np.int64), t,
          np.zeros(N), np.zeros(N), np.zeros(2, np.int64), np.zeros(1, np.int64))
    ist, fst = np.zeros(11, np.int64), np.zeros(8)
    ist[C.RT_B], ist[C.RT_NSTEPS], ist[C.RT_REALTIME] = B, loop.hw.substeps, 1
    fst[C.RT_T], fst[C.RT_DT] = loop.T, loop.T / loop.hw.substeps
    return ba, io, ist, fst


@pytest.mark.parametrize("which", ["2dof", "pd", "pid"])
def test_the_compiled_loop_allocates_nothing_per_cycle(which):
    """numba's allocation counter (arrays, and the wrappers of arguments from Python) and
    tracemalloc (Python memory) around the compiled loop: a call of 20,000 cycles back to
    back, or of 200 in real time (each sleeping to its deadline), makes the same
    allocations as a call of 10, its arguments' wrappers (~100); the cycles none.
    Seen to fail with hold_into's work arrays made each period (hold_step)."""
    from numba.core.runtime import _nrt_python as nrt
    from numba.core.runtime import rtsys
    from twodof.runtime.realtime import now
    from twodof.runtime import rt_layout as C
    loop, _ = prepare_run("scara-bench", 1000, which)
    loop.run(0.05, realtime=False)                     # compiled and warm
    fast = loop.hw.compiled_cycle()
    N = 20210
    ba, io, ist, fst = _block_args(loop, N, N)         # one log block: no return inside
    fst[C.RT_SPIN] = 3e-4
    fast.warm(ba, io, ist, fst)

    def cycles(k, m, sleep=False):
        ist[C.RT_K], ist[C.RT_STOP] = k, k + m
        # back to back (no wait), or in real time from 5 ms ahead (every cycle sleeps)
        ist[C.RT_REALTIME] = sleep
        fst[C.RT_T0] = now() - k * loop.T + 0.005
        before = rtsys.get_allocation_stats()
        assert fast.block(ba, io, ist, fst) == 0 and ist[C.RT_K] == k + m
        after = rtsys.get_allocation_stats()
        return after.alloc - before.alloc, after.free - before.free
    was = nrt.memsys_stats_enabled()
    nrt.memsys_enable_stats()
    try:
        cycles(0, 10)
        few = cycles(10, 10)
        tracemalloc.start()
        snap = tracemalloc.take_snapshot()
        many = cycles(20, 19990)
        t_sleep = now()
        slept = cycles(20010, 200, sleep=True)           # 0.2 s of real time
        t_sleep = now() - t_sleep
        grown = [d for d in tracemalloc.take_snapshot().compare_to(snap, "lineno")
                 if d.size_diff > 0]
        tracemalloc.stop()
    finally:
        if not was:
            nrt.memsys_disable_stats()
    assert many == few == slept and few[0] == few[1], (few, many, slept)
    assert sum(d.size_diff for d in grown) < 2048, grown[:5]   # the snapshot's own
    assert np.all(np.isfinite(loop.hw.q)) and np.all(io[8][20:N] > 0)   # cycles timed
    # the first windows ran back to back (no lateness recorded), the last one waited for
    # its deadlines: 200 of them from 5 ms ahead, never early, take 204 ms at least
    assert np.all(io[9][20:20010] == 0) and np.all(io[9][20010:] >= 0) and t_sleep >= 0.204 - 1e-9


def test_work_arrays_kept_between_periods_give_fresh_ones_results_to_the_bit():
    """hold_into zeroes the work arrays it keeps (SimulatedRobot._hold) instead of making
    them each period: the robot's state equals, to the bit, hold_step's on arrays made
    for each call, with friction sticking and slipping and the scenario's load events."""
    from twodof.sim.scenario import build_plant, load_scenario
    scn, bench = load_scenario("scara-regulation"), load_scenario("scara-bench")
    assert scn.events and bench.friction is not None
    hw = SimulatedRobot(build_plant(scn), 1e-3, substeps=2, q0=scn.q0, events=scn.events,
                        friction=bench.friction)
    x, uh, status = hw._x.copy(), hw._uhold.copy(), hw._status.copy()
    stuck = moved = 0
    for k in range(7000):                                    # past the events at 4 and 6 s
        t = k * 1e-3
        u = np.array([40.0 * np.sin(3 * t), 20.0 * np.sin(2 * t + 1), 0.4 * np.sin(5 * t),
                      0.02 * np.sin(7 * t)]) - 2.0 * hw.qd
        hw.write_command(u)
        p = hw._p                                  # this period's plant, events applied
        assert hw._rt.hold_step((p.P, p.K, p.J, p.TD), p.free, p.nconst,
                                    (x, uh, status), u, (t, 0.5e-3, 2), p.FR)
        np.testing.assert_array_equal(hw._x, x)
        stuck += int(np.any(hw.qd == 0.0))
        moved += int(np.all(hw.qd[:2] != 0.0))
    assert stuck > 0 and moved > 0                       # friction held and let go


def test_a_diverging_plant_leaves_the_same_log_and_time_on_both_paths(tmp_path):
    """planar-flexible's rigid 2DOF diverges at 1.925 s: both paths log the 1924 cycles
    done and end at the same loop time (the compiled path once lost the block under way)."""
    from twodof.runtime.hardware import HardwareError
    out = []
    for python in (False, True):
        loop, _ = prepare_run("planar-flexible", 1000, "rigid-2dof")
        if python:
            loop.hw = PythonPath(loop.hw)
        with pytest.raises(HardwareError, match="diverged at t = "):
            loop.run(3.0, realtime=False)
        out.append((len(loop.last_log["t"]), loop.t, loop.last_log["q"]))
    (na, ta, qa), (nb, tb, qb) = out
    assert na == nb and ta == tb and na > 1000
    np.testing.assert_array_equal(qa, qb)


def test_a_change_flag_left_set_does_not_keep_the_loop_in_python(monkeypatch):
    from twodof.runtime import hardware
    calls = []
    block = hardware._CompiledCycle.block
    monkeypatch.setattr(hardware._CompiledCycle, "block",
                        lambda self, *a: calls.append(1) or block(self, *a))
    loop, _ = prepare_run("scara-bench", 1000, "2dof")
    loop._ctl[0] = 1                      # as a request whose flag came after it was taken
    rep = loop.run(1.0, realtime=False)
    assert rep.cycles == 1000 and loop._ctl[0] == 0
    assert len(calls) <= 12               # 5 log blocks, 10 returns of 0.1 s, once more


def test_a_set_point_of_the_wrong_shape_is_refused_before_the_run():
    from twodof.runtime.loop import LoopError

    class TwoColumns:
        def evaluate(self, t):
            return np.zeros((t.size, 2)), np.zeros((t.size, 2)), None
    loop, _ = prepare_run("scara-bench", 1000, "2dof")
    loop.setpoint = TwoColumns()
    with pytest.raises(LoopError, match=r"set-point's r has shape \(100, 2\) for 100 cycles "
                                        r"of 4 joints"):
        loop.run(0.1, realtime=False)


@pytest.mark.parametrize("which", ["2dof", "pid"])
def test_a_missed_deadline_fault_comes_at_the_same_cycle_on_both_paths(which):
    """A run started 1 s late (start_delay = -1): every cycle misses its deadline until
    the loop has caught up, so the 10th in a row is cycle 9 and cycle 10 is the first
    safe one, on the compiled path as on the Python path."""
    from twodof.runtime.safety import SafetyPolicy
    pol = SafetyPolicy(misses=10, action="zero", hold_time=0.02)
    got = []
    for python in (False, True):
        loop, _ = prepare_run("scara-bench", 1000, which)
        if python:
            loop.hw = PythonPath(loop.hw)
        rep = loop.run(1.0, realtime=True, start_delay=-1.0, safety=pol)
        assert rep.extra["compiled_cycle"] is not python
        got.append((rep.fault.cycle, rep.fault.detail, rep.cycles,
                    loop.last_log["controller"].copy()))
    for g in got:
        assert g[:3] == (10, "10 in a row", 10 + 1 + 20)
        assert np.all(g[3][10:] == 127) and not np.any(g[3][:10] == 127)
