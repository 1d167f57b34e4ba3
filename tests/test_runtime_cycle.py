"""The compiled cycle: the controller bank steps as the Python controllers do, to the
bit; the compiled path and the Python path give the same run; a cycle allocates no
Python memory."""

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


def test_a_cycle_allocates_no_python_memory():
    """tracemalloc around 20,000 cycles of the Python-visible part: the compiled call with
    the arguments the loop builds (the wait is a ctypes call on preallocated structures)."""
    loop, _ = prepare_run("scara-bench", 1000, "2dof")
    loop.run(0.05, realtime=False)                     # compiled and warm
    fast = loop.hw.compiled_cycle()
    from twodof.runtime.safety import SafetyPolicy
    bank = pack(loop.controllers, loop.T)
    ba = bank.arrays()
    n, N, B = 4, 20000, 200
    t = np.arange(N) * loop.T
    r_all, rd_all, _ = loop.setpoint.evaluate(t)
    pre = (np.ascontiguousarray(r_all), np.ascontiguousarray(rd_all))
    u, y, yd = np.zeros(n), np.zeros(n), np.zeros(n)
    guard = SafetyPolicy(misses=0, action="zero").guard(n)
    LT = np.zeros(B)
    LR, LQ, LQD, LU = (np.zeros((B, n)) for _ in range(4))
    LC = np.zeros((B, n), np.int64)
    codes = np.zeros(n, np.int64)
    from twodof.runtime.realtime import now
    fast.warm(ba, (pre, 0, u, y, yd, guard, (LT, LR, LQ, LQD, LU, LC, 0, 0.0), codes))
    for k in range(100):
        fast.cycle(ba, (pre, k, u, y, yd, guard, (LT, LR, LQ, LQD, LU, LC, k % B, t[k]), codes))
    tracemalloc.start()
    before = tracemalloc.take_snapshot()
    for k in range(100, N):
        now()
        fast.cycle(ba, (pre, k, u, y, yd, guard, (LT, LR, LQ, LQD, LU, LC, k % B, t[k]), codes))
        now()
    after = tracemalloc.take_snapshot()
    tracemalloc.stop()
    grown = [s for s in after.compare_to(before, "lineno") if s.size_diff > 0]
    total = sum(s.size_diff for s in grown)
    assert total < 2048, grown[:5]          # the snapshot's own bookkeeping, not per cycle
    assert np.all(np.isfinite(loop.hw.q))
