"""Real-time set-up of the loop: what the OS grants is reported, what it refuses is a
warning, a request that cannot be right is an error; the wait keeps absolute deadlines."""

import os

import numpy as np
import pytest

from twodof.cli import main
from twodof.runtime import realtime as RT
from twodof.runtime.run import prepare_run, run_scenario
from twodof.runtime.safety import SafetyPolicy

OFF = SafetyPolicy(misses=0, action="zero")


def test_refused_privileges_are_warnings_and_the_loop_runs(monkeypatch):
    def refuse(*a):
        raise PermissionError(1, "Operation not permitted")
    monkeypatch.setattr(os, "sched_setscheduler", refuse)
    monkeypatch.setattr(os, "sched_setaffinity", refuse)

    class NoLock:
        def mlockall(self, flags):
            import ctypes
            ctypes.set_errno(12)
            return -1
    monkeypatch.setattr(RT, "_LIBC", NoLock())
    rt = RT.setup(80, cpu=sorted(os.sched_getaffinity(0))[0], lock=True)
    assert rt.priority is None and rt.cpu is None and not rt.locked
    assert len(rt.warnings) == 3
    assert "SCHED_FIFO 80 refused (Operation not permitted)" in rt.warnings[0]
    assert "memory not locked" in rt.warnings[2]
    assert rt.text().startswith("normal scheduling (SCHED_OTHER), memory not locked")


@pytest.mark.skipif(not hasattr(os, "sched_setscheduler"), reason="Linux scheduling only")
def test_sched_fifo_when_permitted_is_set_for_the_loop_and_undone_after():
    before = os.sched_getscheduler(0), os.sched_getaffinity(0)
    cpu = sorted(before[1])[-1]
    seen = {}

    def started(rt):
        seen["rt"] = rt
        seen["sched"] = os.sched_getscheduler(0)
        seen["cpus"] = os.sched_getaffinity(0)
    try:
        rep, _ = run_scenario("scara-bench", 1000, 0.2, rt_priority=10, cpu=cpu,
                              lock_memory=True, on_start=started, safety=OFF)
    except PermissionError:
        pytest.skip("cannot test")
    rt = seen["rt"]
    if rt.priority is None:
        pytest.skip(f"this machine refuses SCHED_FIFO: {rt.warnings}")
    assert seen["sched"] == os.SCHED_FIFO and seen["cpus"] == {cpu}
    assert rt.text().startswith(f"SCHED_FIFO 10 on CPU {cpu}")
    assert (os.sched_getscheduler(0), os.sched_getaffinity(0)) == before
    assert rep.cycles == 200


@pytest.mark.parametrize("argv, msg", [
    (["--rt-priority", "0"], "--rt-priority must be 1..99, got 0"),
    (["--rt-priority", "100"], "--rt-priority must be 1..99, got 100"),
    (["--cpu", "4096"], "--cpu 4096: this process may run on CPUs"),
    (["--max-misses", "-1"], "--max-misses must be >= 0"),
])
def test_run_cli_bad_real_time_requests_are_one_line_exit_2(argv, msg, tmp_path, capsys):
    code = main(["run", "scara-bench", "--duration", "0.1", "--log", str(tmp_path / "r"),
                 *argv])
    err = capsys.readouterr().err
    assert code == 2 and msg in err and err.count("\n") == 1, err


def test_run_cli_reports_its_real_time_setup(tmp_path, capsys):
    code = main(["run", "scara-bench", "--duration", "0.3", "--rt-priority", "20", "--log",
                 str(tmp_path / "r"), "--max-misses", "0"])
    out, err = capsys.readouterr()
    assert code in (0, 2), err
    assert "real time  " in out and ("SCHED_FIFO 20" in out or "warning: SCHED_FIFO" in err)
    assert "memory locked" in out or "memory not locked" in err
    assert "cycle      compiled loop without the GIL" in out and "wake-up    p50" in out


def test_wait_until_is_never_early_on_the_real_clock():
    """Whatever the machine's load: every return is at or after its deadline."""
    t0 = RT.now() + 0.01
    late = []
    for k in range(200):
        d = t0 + k * 1e-3
        RT.wait_until(d)
        late.append(RT.now() - d)
    assert min(late) >= 0
    assert RT.now() - t0 >= 0.199


class _VirtualClock:
    """CLOCK_MONOTONIC and clock_nanosleep on a virtual clock: each reading advances it by
    `tick` (so a spin ends), a sleep ends at its absolute target plus the next of
    `latencies` (the scheduler's wake-up latency), and `work(dt)` is a cycle's work."""

    def __init__(self, t, latencies, tick=1e-7):
        self.t, self.latencies, self.tick = t, list(latencies), tick
        self.sleeps = []

    def now(self):
        self.t += self.tick
        return self.t

    def clock_nanosleep(self, clock, flags, ts, rem):
        target = ts.contents.tv_sec + ts.contents.tv_nsec * 1e-9
        self.sleeps.append((clock, flags, target))
        self.t = max(self.t, target) + self.latencies.pop(0)
        return 0

    def work(self, dt):
        self.t += dt


def test_wait_until_sleeps_to_absolute_deadlines_and_spins_the_latency_away(monkeypatch):
    """On a virtual clock (the same verdict at any machine speed): 200 deadlines 1 ms
    apart, wake-up latencies of 0-0.25 ms (below the 0.3 ms spin) and one of 0.8 ms, work
    of 0-0.05 ms per cycle and of 3.05 ms at k = 100. Every wait sleeps with TIMER_ABSTIME
    on CLOCK_MONOTONIC to deadline − spin and returns within two clock readings after the
    deadline, or at once when the wake-up or the work came later than it; the three
    deadlines the work overran are not slept for, the next one is. The 200th wait ends
    199 ms after the first: a relative sleep, drifting by each cycle's work and latency,
    would end more than 3 ms later."""
    rng = np.random.default_rng(5)
    lat = list(rng.uniform(0.0, 2.5e-4, 200))
    lat[40] = 8e-4
    vc = _VirtualClock(1000.0, lat)
    monkeypatch.setattr(RT, "now", vc.now)
    monkeypatch.setattr(RT, "_LIBC", vc)
    T, spin, t0 = 1e-3, 3e-4, 1000.01
    ends, slept = [], []
    for k in range(200):
        d = t0 + k * T
        called, before = vc.t, len(vc.sleeps)
        RT.wait_until(d, spin)
        ends.append(vc.t)
        late = vc.t - d
        assert late >= 0                                    # never early
        slept.append(len(vc.sleeps) > before)
        assert slept[-1] == (called < d - spin - 2 * vc.tick) or \
            abs(called - (d - spin)) < 2 * vc.tick          # sleeps only if there is time
        if slept[-1]:
            clock, flags, target = vc.sleeps[-1]
            assert (clock, flags) == (RT._CLOCK_MONOTONIC, RT._TIMER_ABSTIME)
            assert abs(target - (d - spin)) < 2e-9          # absolute, spin before it
            woke = target + lat[before]
            assert late <= max(woke - d, 0.0) + 2 * vc.tick
        else:
            assert late <= max(called - d, 0.0) + 2 * vc.tick
        vc.work(3.05e-3 if k == 100 else rng.uniform(0, 5e-5))
    assert not any(slept[101:104]) and slept[104]           # the overrun, and back on time
    assert ends[-1] - ends[0] == pytest.approx(0.199, abs=1e-6)


def test_a_refused_request_leaves_no_log_behind(tmp_path, capsys):
    assert main(["run", "scara-bench", "--duration", "0.1", "--rt-priority", "0", "--log",
                 str(tmp_path / "r")]) == 2
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("kw, msg", [
    (dict(rt_priority=0), "rt_priority must be 1..99, got 0"),
    (dict(cpu=4096), "cpu = 4096: this process may run on CPUs"),
])
def test_the_loops_real_time_errors_name_its_own_parameters(kw, msg):
    from twodof.runtime.realtime import RealtimeError
    loop, _ = prepare_run("scara-bench", 1000, "2dof")
    with pytest.raises(RealtimeError, match=msg) as e:
        loop.run(0.01, **kw)
    assert "--" not in str(e.value)
