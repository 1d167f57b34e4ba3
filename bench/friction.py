"""Benchmark: what joint friction costs the engine, measured in one run on this machine.

Rows, each the min and median of several rounds:

- a batch of 4000 planar-rigid variants (2DOF, 10 s at 1 kHz, metrics only) without
  friction, with this tree's engine and with the engine of the commit before friction
  came in (a temporary git worktree): the frictionless path must not slow down by more
  than 20 %;
- the same batch with Coulomb and viscous friction on both joints (the held-joint logic
  runs at every stage), for what friction itself costs;
- one scara-bench run (digital controllers, the PUMA 560 friction of its file) against
  the same run without [friction].

    python bench/friction.py [--before fb77749]
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent

BATCH = r"""
import sys, time, numpy as np, twodof
from twodof.sim.engine import simulate_system
from twodof.sim.scenario import build_controllers, build_plant, load_scenario
scn = load_scenario("planar-rigid"); plant = build_plant(scn); ctrls = build_controllers(scn, "2dof")
rng = np.random.default_rng(2026)
keys = ("m1", "m2", "l1", "l2", "lc1", "lc2", "J1", "J2")
var = plant.with_params(**{k: plant.params[k] * rng.uniform(0.9, 1.1, 4000) for k in keys})
kw = {}
if sys.argv[1] == "friction":
    from twodof.sim.friction import Friction
    kw["friction"] = Friction(viscous=[0.5, 0.5], coulomb=[2.0, 1.0])
g = lambda: simulate_system(var, ctrls, scn.reference, duration=scn.duration, dt=scn.dt,
                            events=scn.events, metrics_only=True, **kw)
g()
tb = []
for i in range(5):
    t0 = time.perf_counter(); g(); tb.append(time.perf_counter() - t0)
print(min(tb), float(np.median(tb)))
"""


def batch(src, mode):
    """(min, median) s of the 4000-variant batch with the package at `src`."""
    with tempfile.TemporaryDirectory() as d:
        env = dict(os.environ, PYTHONPATH=str(src), NUMBA_CACHE_DIR=str(Path(d) / "nc"),
                   TWODOF_CACHE_DIR=str(Path(d) / "engine"))
        out = subprocess.run([sys.executable, "-c", BATCH, mode], capture_output=True,
                             text=True, env=env, cwd=d, timeout=1800)
        if out.returncode:
            sys.exit(f"batch run failed: {out.stderr[-2000:]}")
        return [float(v) for v in out.stdout.split()]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--before", default="fb77749", help="the commit before friction")
    args = ap.parse_args()
    steps = 4000 * 10_000
    rows = []
    rows.append(("this engine, no friction", *batch(HERE.parent / "src", "none")))
    with tempfile.TemporaryDirectory() as d:
        wt = Path(d) / "old"
        r = subprocess.run(["git", "-C", str(HERE.parent), "worktree", "add", "--detach",
                            str(wt), args.before], capture_output=True, text=True)
        if r.returncode == 0:
            try:
                rows.append((f"the engine of {args.before} (before friction)",
                             *batch(wt / "src", "none")))
            finally:
                subprocess.run(["git", "-C", str(HERE.parent), "worktree", "remove", "--force",
                                str(wt)], capture_output=True)
    rows.append(("this engine, Coulomb + viscous on both joints",
                 *batch(HERE.parent / "src", "friction")))
    print("planar-rigid, 4000 variants, 2DOF, 10 s at 1 kHz, metrics only, 2 threads\n")
    print("| engine | min | median | M robot-steps/s |\n|---|---|---|---|")
    for name, tmin, tmed in rows:
        print(f"| {name} | {tmin:.2f} s | {tmed:.2f} s | {steps / tmin / 1e6:.1f} |")
    if len(rows) == 3:
        print(f"\nwithout friction, this engine vs before: {100 * (rows[0][1] / rows[1][1] - 1):+.1f} %"
              " (target: no more than +20 %)")
    print(f"friction on vs off: {100 * (rows[-1][1] / rows[0][1] - 1):+.1f} %")

    import time

    import numpy as np
    from dataclasses import replace

    import twodof
    from twodof.sim.scenario import load_scenario
    scn = load_scenario("scara-bench")
    for label, s in (("scara-bench, PD, with its friction", scn),
                     ("scara-bench, PD, without", replace(scn, friction=None))):
        twodof.simulate(s, "pd")
        ts = []
        for _ in range(9):
            t0 = time.perf_counter()
            twodof.simulate(s, "pd")
            ts.append(time.perf_counter() - t0)
        print(f"{label}: min {1e3 * min(ts):.2f} ms, median {1e3 * np.median(ts):.2f} ms")


if __name__ == "__main__":
    main()
