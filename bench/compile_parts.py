"""Benchmark: what a first run compiles, function by function (issue 24, item 3).

bench/first_run.py times the commands a user types; this one says where that time goes.
Each case runs in a fresh process on an empty private cache (``TWODOF_CACHE_DIR`` and
``NUMBA_CACHE_DIR`` in a new temporary directory), with a listener on numba's
``numba:compile`` events, and prints every compile of 0.3 s or more, nested as numba
compiled them (a caller's time includes its callees'), and the case's total:

- ``simulate``: ``twodof.simulate("planar-rigid", "2dof")``, the first run of the planar
  robot's simulation engine;
- ``run``: ``twodof run scara-bench --duration 0.05 --no-realtime``, the run-time loop's
  compiles for the SCARA before and during its first cycles.

    python bench/compile_parts.py [--only simulate,run]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile

from _timing import load_average

#: the code each case runs in its fresh process, after the listener is registered
CASES = {
    "simulate": 'import twodof\ntwodof.simulate("planar-rigid", "2dof")\n',
    "run": ('import contextlib, io\nfrom twodof.cli import main\n'
            'with contextlib.redirect_stdout(io.StringIO()):\n'
            '    main(["run", "scara-bench", "--duration", "0.05", "--no-realtime", "--log", '
            'LOG])\n'),
}

LISTENER = '''
import sys, time
from numba.core import event
marks = []
class Listener(event.Listener):
    def on_start(self, e):
        d = str(e.data.get("dispatcher", "")) if e.data else ""
        marks.append((True, d[d.find("function ") + 9:].split(" ")[0], time.perf_counter()))
    def on_end(self, e):
        marks.append((False, "", time.perf_counter()))
event.register("numba:compile", Listener())
LOG = sys.argv[1]
t0 = time.perf_counter()
'''

REPORT = '''
total = time.perf_counter() - t0
stack = []
for start, name, t in marks:
    if start:
        stack.append((name, t))
        continue
    name, t1 = stack.pop()
    if t - t1 >= 0.3:
        print(f"  {t - t1:6.2f} s  {'  ' * len(stack)}{name}", file=sys.__stdout__)
print(f"  {total:6.2f} s  in all (imports, compiles, the run)", file=sys.__stdout__)
'''


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default=",".join(CASES), help="cases, comma separated")
    args = ap.parse_args(argv)
    print(f"compiles of a first run, cold caches; load average {load_average()}")
    for key in args.only.split(","):
        with tempfile.TemporaryDirectory(prefix="twodof-compile-") as d:
            env = dict(os.environ, TWODOF_CACHE_DIR=os.path.join(d, "engine"),
                       NUMBA_CACHE_DIR=os.path.join(d, "numba"), TWODOF_COMPILE_NOTICES="0")
            code = LISTENER + CASES[key] + REPORT
            print(f"\n{key}: (a caller's time includes the compiles nested under it)")
            p = subprocess.run([sys.executable, "-c", code, os.path.join(d, "run")], env=env,
                               cwd=d, stdout=subprocess.PIPE, stderr=subprocess.DEVNULL,
                               text=True)
            print(p.stdout.rstrip() if p.returncode in (0, 130) or p.stdout
                  else f"  failed, exit {p.returncode}")
    print(f"\nload average at the end: {load_average()}")


if __name__ == "__main__":
    main()
