"""What numba compiles in a fresh process on its own empty caches (tests that a compiled
piece is loaded from the cache, not compiled again)."""

import os
import subprocess
import sys

#: put before a test's code: `names` collects every function numba compiles (a function
#: loaded from the cache is no compile); the code prints them after "compiled:"
LISTENER = """
from numba.core import event
names = []
class Compiles(event.Listener):
    def on_start(self, e):
        d = str(e.data.get("dispatcher", "")) if e.data else ""
        names.append(d[d.find("function ") + 9:].split(" ")[0])
    def on_end(self, e):
        pass
event.register("numba:compile", Compiles())
"""


def compiled_in(steps, tmp_path) -> list:
    """Run each code of `steps` in a new process, one after the other, sharing one empty
    private cache (TWODOF_CACHE_DIR, NUMBA_CACHE_DIR under tmp_path); returns the names
    of the functions the last one compiled."""
    env = dict(os.environ, TWODOF_CACHE_DIR=str(tmp_path / "c"),
               NUMBA_CACHE_DIR=str(tmp_path / "n"))
    for code in steps:
        out = subprocess.run([sys.executable, "-c", LISTENER + code +
                              "\nprint('compiled:', *names)\n"], env=env, cwd=tmp_path,
                             capture_output=True, text=True, timeout=900)
        assert out.returncode == 0, out.stderr
    return out.stdout.split("compiled:")[-1].split()
