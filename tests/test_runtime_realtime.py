"""Real-time set-up of the loop: what the OS grants is reported, what it refuses is a
warning, a request that cannot be right is an error; the wait keeps absolute deadlines."""

import os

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


def test_wait_until_keeps_absolute_deadlines_without_drift():
    t0 = RT.now() + 0.01
    late = []
    for k in range(200):
        d = t0 + k * 1e-3
        RT.wait_until(d)
        late.append(RT.now() - d)
    assert min(late) >= 0                        # never early
    # the deadlines are absolute: the 200th is 199 ms after the first, whatever each took
    assert RT.now() - t0 == pytest.approx(0.199, abs=0.005)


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
