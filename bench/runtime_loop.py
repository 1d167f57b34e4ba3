"""Benchmark: the 1 kHz loop against this machine's own latency (cyclictest).

In one session, at the same period (1 ms), SCHED_FIFO priority and CPU:

1. cyclictest -m -p PRIO -i 1000 -a CPU -l N   (Debian package rt-tests: the machine's
   wake-up latency with no work; skipped with a note if it is not installed)
2. twodof run scara-bench --rate 1000 --duration D --rt-priority PRIO --cpu CPU
   (the bench experiment of sec. 4.4.4: four joints, digital 2DOF, the simulated SCARA,
   the compiled loop: waits and cycles in one call without the GIL)
3. and 4. both again beside one bounded, self-terminating CPU-bound process
5. twodof run at 4 kHz, idle

and prints for each: the fraction of cycles that missed their deadline at the same
threshold (a wake-up later than one period for cyclictest, which does no work; the
work done after the next deadline for twodof), wake-up latency p50 / p99 / p99.9 / max
(cyclictest: the raw clock_nanosleep wake-up; twodof: after its 0.3 ms spin, so mostly
what the spin could not absorb) and twodof's cycle compute time.
Targets (issue 15): missed fraction <= 1.5x cyclictest's, idle and busy; cycle time
p99 <= 30 us; 4 kHz sustained.

    python bench/runtime_loop.py [--duration 20] [--priority 80] [--cpu 1]
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

BUSY = ("import time\n"
        "end = time.monotonic() + {s}\n"
        "while time.monotonic() < end:\n"
        "    pass\n")


def busy(seconds: float):
    """One CPU-bound process that ends by itself after `seconds`."""
    return subprocess.Popen([sys.executable, "-c", BUSY.format(s=seconds)])


def cyclictest(n: int, prio: int, cpu: int, period_us: int):
    exe = shutil.which("cyclictest")
    if exe is None:
        return None
    out = subprocess.run([exe, "-m", "-p", str(prio), "-i", str(period_us), "-a", str(cpu),
                          "-l", str(n), "-q", "-h", "50000"], capture_output=True, text=True)
    counts = {}
    over = 0
    for ln in out.stdout.splitlines():
        m = re.match(r"^(\d{6})\s+(\d+)", ln)
        if m:
            counts[int(m.group(1))] = counts.get(int(m.group(1)), 0) + int(m.group(2))
        m = re.match(r"# Histogram Overflows: (\d+)", ln)
        if m:
            over = int(m.group(1))
    mx = re.search(r"# Max Latencies: (\d+)", out.stdout)
    total = sum(counts.values()) + over
    if total == 0:
        raise RuntimeError(f"cyclictest printed no histogram: {out.stderr.strip()}")

    def pct(p):
        want, acc = p / 100 * total, 0
        for us in sorted(counts):
            acc += counts[us]
            if acc >= want:
                return float(us)
        return float("inf")
    late = sum(c for us, c in counts.items() if us > period_us) + over
    return dict(missed=late / total, p50=pct(50), p99=pct(99), p999=pct(99.9),
                max=float(mx.group(1)) if mx else float("nan"), cycle=None)


def twodof_run(rate: float, seconds: float, prio: int, cpu: int, log: Path):
    cmd = [sys.executable, "-m", "twodof.cli", "run", "scara-bench", "--rate", f"{rate:g}",
           "--duration", f"{seconds:g}", "--rt-priority", str(prio), "--cpu", str(cpu),
           "--max-misses", "0", "--log", str(log)]
    out = subprocess.run(cmd, capture_output=True, text=True)
    if "missed" not in out.stdout:
        raise RuntimeError(f"twodof run failed: {out.stderr.strip()}")
    m = re.search(r"missed\s+(\d+) deadlines", out.stdout)
    cycles = int(re.search(r"cycles\s+(\d+)", out.stdout).group(1))

    def pcts(line):
        return {k: float(v) for k, v in re.findall(r"(p[\d.]+|max|mean) ([\d.]+) us", line)}
    wake = pcts(re.search(r"wake-up (.*)", out.stdout).group(1))
    cyc = pcts(re.search(r"cycle time (.*)", out.stdout).group(1))
    setup = re.search(r"real time  (.*)", out.stdout).group(1)
    return dict(missed=int(m.group(1)) / cycles, p50=wake["p50"], p99=wake["p99"],
                p999=wake["p99.9"], max=wake["max"], cycle=cyc, setup=setup,
                warnings=[ln for ln in out.stderr.splitlines() if "warning" in ln])


def row(name, r):
    if r is None:
        return f"{name:38s} (cyclictest not installed: apt-get install rt-tests)"
    cyc = "" if r["cycle"] is None else \
        f"   cycle p50 {r['cycle']['p50']:.1f} p99 {r['cycle']['p99']:.1f} " \
        f"max {r['cycle']['max']:.1f}"
    return (f"{name:38s} {100 * r['missed']:7.3f} %   {r['p50']:7.1f} {r['p99']:8.1f} "
            f"{r['p999']:8.1f} {r['max']:8.1f}{cyc}")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=20.0, help="s per run")
    ap.add_argument("--priority", type=int, default=80)
    ap.add_argument("--cpu", type=int, default=1)
    args = ap.parse_args()
    D, P, C = args.duration, args.priority, args.cpu
    n = int(D * 1000)
    res = {}
    with tempfile.TemporaryDirectory() as d:
        res["cyclictest, idle"] = cyclictest(n, P, C, 1000)
        res["twodof run 1 kHz, idle"] = twodof_run(1000, D, P, C, Path(d) / "idle")
        b = busy(D + 3)
        try:
            res["cyclictest, one busy process"] = cyclictest(n, P, C, 1000)
        finally:
            b.wait()
        b = busy(D + 8)
        try:
            res["twodof run 1 kHz, one busy process"] = twodof_run(1000, D, P, C,
                                                                  Path(d) / "busy")
        finally:
            b.wait()
        res["twodof run 4 kHz, idle"] = twodof_run(4000, D / 2, P, C, Path(d) / "k4")
    setup = res["twodof run 1 kHz, idle"]["setup"]
    print(f"1 kHz loop vs cyclictest, {D:g} s each, SCHED_FIFO {P} on CPU {C} requested; "
          f"twodof got: {setup}")
    for r in res.values():
        for w in (r or {}).get("warnings", []):
            print("  " + w)
    print(f"{'':38s} {'missed':>9s}   {'wake-up latency, us: p50':>7s} {'p99':>6s} "
          f"{'p99.9':>8s} {'max':>8s}   (twodof: cycle compute time, us)")
    for name, r in res.items():
        print(row(name, r))
    ct = res["cyclictest, idle"]
    if ct is not None:
        for mode in ("idle", "one busy process"):
            c = res[f"cyclictest, {mode}"]["missed"]
            t = res[f"twodof run 1 kHz, {mode}"]["missed"]
            ratio = t / c if c else (0.0 if t == 0 else float("inf"))
            print(f"missed fraction, {mode}: twodof / cyclictest = "
                  f"{100 * t:.3f} % / {100 * c:.3f} % = {ratio:.2f}x (target <= 1.5x)")
    print(f"cycle compute time p99: {res['twodof run 1 kHz, idle']['cycle']['p99']:.1f} us "
          "idle (target <= 30 us); 4 kHz idle missed "
          f"{100 * res['twodof run 4 kHz, idle']['missed']:.3f} %")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
