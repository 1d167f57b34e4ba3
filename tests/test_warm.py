"""Compiling ahead (twodof.warm): the engines of a first run, in a second process."""

import os
import subprocess
import sys

import pytest

#: a first `twodof run`, with a listener on numba's compiles in this process (a function
#: loaded from the cache is no compile)
FIRST_RUN = """
import sys
from numba.core import event
names = []
class Compiles(event.Listener):
    def on_start(self, e):
        d = str(e.data.get("dispatcher", "")) if e.data else ""
        names.append(d[d.find("function ") + 9:].split(" ")[0])
    def on_end(self, e):
        pass
event.register("numba:compile", Compiles())
from twodof.cli import main
status = main(["run", "ch3-example", "--duration", "0.01", "--no-realtime", "--log",
               sys.argv[1]])
print("compiled:", status, " ".join(names))
"""


@pytest.mark.slow          # compiles the 1-joint robot's engine and loop from scratch (~25 s)
@pytest.mark.skipif(len(getattr(os, "sched_getaffinity", lambda _: [0, 1])(0)) < 2,
                    reason="the second process needs a CPU of its own")
def test_a_first_run_compiles_the_rk4_step_once_in_the_process_ahead(tmp_path):
    """On empty caches `twodof run` starts the simulation engine's compile in a second
    process; the loop's plant (hold_into) is compiled in this one on top of that engine's
    RK4 step (_integrate), loaded from the cache, not compiled again: the loop's types
    are the engine's (a writable reference, the member index a run-time integer)."""
    env = dict(os.environ, TWODOF_CACHE_DIR=str(tmp_path / "c"),
               NUMBA_CACHE_DIR=str(tmp_path / "n"))
    env.pop("TWODOF_COMPILE_AHEAD", None)
    out = subprocess.run([sys.executable, "-c", FIRST_RUN, str(tmp_path / "log")], env=env,
                         cwd=tmp_path, capture_output=True, text=True, timeout=900)
    line = [ln for ln in out.stdout.splitlines() if ln.startswith("compiled:")]
    assert line, out.stdout + out.stderr
    status, *compiled = line[-1].split()[1:]
    assert status == "0", out.stderr
    assert "hold_into" in compiled and "rt_block" in compiled
    assert "_integrate" not in compiled and "run_serial" not in compiled
    # the second process compiled it (the loop stops that process once the RK4 step is
    # there: what it would compile after is no use to a run)
    assert any("._integrate-" in p.name for p in (tmp_path / "n").rglob("*.nbc"))
