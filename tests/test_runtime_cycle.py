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


@pytest.mark.parametrize("scenario, which, seconds", [
    ("scara-bench", "2dof", 3.0), ("scara-bench", "pd", 3.0), ("scara-bench", "pid", 3.0),
    ("scara-regulation", "2dof", 7.0)])      # its two events, at 4 s and 6 s
def test_the_compiled_cycle_gives_the_python_paths_run(scenario, which, seconds):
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
    from twodof.sim import core as C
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


def test_the_compiled_loop_allocates_nothing_per_cycle():
    """numba's allocation counter (arrays, and the wrappers of arguments from Python) and
    tracemalloc (Python memory) around the compiled loop: a call of 20,000 cycles makes
    the same allocations as a call of 10, its arguments' wrappers; the cycles none.
    Seen to fail with hold_into's work arrays made each period (hold_step)."""
    from numba.core.runtime import _nrt_python as nrt
    from numba.core.runtime import rtsys
    from twodof.runtime.realtime import now
    from twodof.sim import core as C
    loop, _ = prepare_run("scara-bench", 1000, "2dof")
    loop.run(0.05, realtime=False)                     # compiled and warm
    fast = loop.hw.compiled_cycle()
    N = 20010
    ba, io, ist, fst = _block_args(loop, N, N)         # one log block: no return inside
    fast.warm(ba, io, ist, fst)

    def cycles(k, m):
        ist[C.RT_K], ist[C.RT_STOP] = k, k + m
        fst[C.RT_T0] = now() - k * loop.T - 1.0        # every deadline passed: no sleep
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
        grown = [d for d in tracemalloc.take_snapshot().compare_to(snap, "lineno")
                 if d.size_diff > 0]
        tracemalloc.stop()
    finally:
        if not was:
            nrt.memsys_disable_stats()
    assert many == few and few[0] == few[1], (few, many)
    assert sum(d.size_diff for d in grown) < 2048, grown[:5]   # the snapshot's own
    assert np.all(np.isfinite(loop.hw.q)) and np.all(io[8][20:N] > 0)   # cycles timed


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
        assert hw._engine.hold_step((p.P, p.K, p.J, p.TD), p.free, p.nconst,
                                    (x, uh, status), u, (t, 0.5e-3, 2), p.FR)
        np.testing.assert_array_equal(hw._x, x)
        stuck += int(np.any(hw.qd == 0.0))
        moved += int(np.all(hw.qd[:2] != 0.0))
    assert stuck > 0 and moved > 0                       # friction held and let go
