"""Benchmark: robustness sweeps of the planar-rigid scenario (10 s at 1 kHz, 2DOF,
load and disturbance events), locally and through a 2-worker Dask LocalCluster, all
measured in this run on this machine.

Rows: `twodof sweep` (the whole command in a fresh process: sampling, chunks on the
batch engine, Parquet files, manifest, summary page) for 10^3, 10^4 and 10^5 variants
locally, and 10^5 with --dask; each process's peak resident memory (the client's; the
Dask workers' is not measured). The baseline is one `twodof.simulate` call of
the same scenario (design cached), timed here: what a user would loop over.

    pip install ".[sweep]"; python bench/sweep.py [--max 100000]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

SPEC = """
scenario = "planar-rigid"
controllers = ["2dof"]
samples = {n}
sampling = "sobol"
seed = 1
corners = false
{chunk}
[parameters.m1]
relative = [-0.1, 0.1]
[parameters.m2]
relative = [-0.1, 0.1]
[parameters."event1.mL"]
uniform = [0.0, 1.2]
"""

RUNNER = r"""
import resource, sys, time
from twodof.cli import main
t0 = time.perf_counter()
code = main(sys.argv[1:])
el = time.perf_counter() - t0
print("BENCH", code, el, resource.getrusage(resource.RUSAGE_SELF).ru_maxrss, flush=True)
"""


def sweep(tmp, n, dask=False, chunk=None):
    f = Path(tmp) / f"s{n}{'d' if dask else ''}.toml"
    f.write_text(SPEC.format(n=n, chunk=f"chunk = {chunk}" if chunk else ""))
    out = Path(tmp) / f"out{n}{'d' if dask else ''}"
    cmd = [sys.executable, "-c", RUNNER, "sweep", str(f), "--out", str(out)] + \
        (["--dask", "--workers", "2"] if dask else [])
    r = subprocess.run(cmd, capture_output=True, text=True)
    line = [x for x in r.stdout.splitlines() if x.startswith("BENCH")]
    if r.returncode or not line:
        sys.exit(f"sweep of {n} failed: {r.stderr[-2000:]}")
    _, code, el, rss = line[0].split()
    m = json.loads((out / "manifest.json").read_text())
    assert int(code) == 0 and m["variants"] == n
    return float(el), int(rss) / 1024.0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--max", type=int, default=100_000)
    args = ap.parse_args()
    import twodof
    twodof.simulate("planar-rigid", "2dof")               # compile and cache the design
    ts = []
    for _ in range(7):
        t0 = time.perf_counter()
        twodof.simulate("planar-rigid", "2dof", metrics_only=True)
        ts.append(time.perf_counter() - t0)
    single = min(ts)
    print(f"one twodof.simulate (metrics only): min {1e3 * single:.2f} ms, median "
          f"{1e3 * np.median(ts):.2f} ms")
    sizes = [n for n in (1_000, 10_000, 100_000) if n <= args.max]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        sweep(tmp, 256)                                    # warm the engine cache on disk
        for n in sizes:
            el, rss = sweep(tmp, n)
            rows.append((f"local, {n} variants", n, el, rss))
        el, rss = sweep(tmp, sizes[-1], dask=True)
        rows.append((f"Dask LocalCluster (2 workers), {sizes[-1]} variants", sizes[-1], el, rss))
    print("\n| run | wall time | variants/s | per variant | vs one simulate | peak RSS "
          "(client) |\n|---|---|---|---|---|---|")
    for name, n, el, rss in rows:
        per = el / n
        print(f"| {name} | {el:.1f} s | {n / el:,.0f} | {1e3 * per:.3f} ms | "
              f"{single / per:.1f}× faster | {rss:.0f} MB |")
    local = [r for r in rows if r[0].startswith("local")]
    print(f"\ncost per variant from {local[0][1]} to {local[-1][1]} variants: "
          + ", ".join(f"{1e3 * el / n:.3f}" for _, n, el, _ in local) + " ms")
    d, l_ = rows[-1], local[-1]
    print(f"Dask over local at {d[1]} variants: {100 * (d[2] / l_[2] - 1):+.1f} % "
          f"(target <= 15 %)")
    print(f"(machine: {os.cpu_count()} CPUs; chunk 256 variants, the default)")


if __name__ == "__main__":
    main()
