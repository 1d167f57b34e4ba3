"""Benchmark: what a user waits for the first time (issue 24, item 3): three commands, each
in a fresh process on a cold cache, as typed:

- ``twodof simulate planar-rigid``, to its exit;
- ``twodof run scara-bench``, to its first cycle (the "running" line on stderr), then
  stopped with SIGINT as a user's Ctrl-C;
- ``twodof reproduce``, to its exit.

Each gets a new, empty private cache: ``TWODOF_CACHE_DIR`` (the compiled engines) and
``NUMBA_CACHE_DIR`` (numba's own cache of every ``cache=True`` function of the package)
point into a new temporary directory, and the command runs in an empty working directory
(its results/ and report/ land there). stdout and stderr are pipes, as for a user who
logs the output: a line counts when it reaches the pipe. Printed per command: the seconds
it took (wall, and the process's CPU time), the longest silence on stdout and stderr
together (from the start, between any two outputs, to the end) with the output on either
side of it, and the targets of issue 24: simulate <= 15 s, run to its first cycle
<= 15 s, reproduce <= 4 min with no silence longer than 10 s.

Python's own bytecode cache and matplotlib's font cache are left as they are.

    python bench/first_run.py [--only simulate,run,reproduce] [--keep DIR]
"""

from __future__ import annotations

import argparse
import os
import selectors
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from _timing import load_average

#: (key, what, arguments of `twodof`, the line that ends the wait (None: the exit), target s)
COMMANDS = [
    ("simulate", "twodof simulate planar-rigid", ["simulate", "planar-rigid"], None, 15.0),
    ("run", "twodof run scara-bench, to its first cycle", ["run", "scara-bench"], "running",
     15.0),
    ("reproduce", "twodof reproduce", ["reproduce"], None, 240.0),
]
#: the longest silence allowed (s), for reproduce
SILENCE = 10.0
#: a command still running after this long (s) is stopped: the bench reports it missed
LIMIT = 3600.0


def first_run(args, until, root: Path):
    """Run `twodof args` in a fresh process with an empty cache under `root`; returns a dict:
    seconds (to the `until` line, or to the exit), cpu (the process's CPU time, s),
    silence (the longest, s) and the output before and after it, status, the output."""
    cache, numba, work = root / "cache", root / "numba", root / "work"
    for d in (cache, numba, work):
        d.mkdir(mode=0o700, parents=True, exist_ok=False)
    env = dict(os.environ, TWODOF_CACHE_DIR=str(cache), NUMBA_CACHE_DIR=str(numba))
    env.pop("PYTHONUNBUFFERED", None)
    t0 = time.perf_counter()
    p = subprocess.Popen([sys.executable, "-m", "twodof", *args], cwd=work, env=env,
                         stdin=subprocess.DEVNULL, stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE)
    sel = selectors.DefaultSelector()
    sel.register(p.stdout, selectors.EVENT_READ, "stdout")
    sel.register(p.stderr, selectors.EVENT_READ, "stderr")
    events = []                        # (time since start, stream, text)
    buf = {"stdout": b"", "stderr": b""}
    reached = None
    stopped = False
    while sel.get_map():
        if time.perf_counter() - t0 > LIMIT and not stopped:
            p.send_signal(signal.SIGINT)
            stopped = True
        for key, _ in sel.select(timeout=1.0):
            chunk = os.read(key.fileobj.fileno(), 65536)
            if not chunk:
                sel.unregister(key.fileobj)
                continue
            t = time.perf_counter() - t0
            buf[key.data] += chunk
            *lines, buf[key.data] = buf[key.data].split(b"\n")
            text = "\n".join(ln.decode(errors="replace") for ln in lines)
            events.append((t, key.data, text if lines else chunk.decode(errors="replace")))
            if until and reached is None and any(ln.startswith(until.encode())
                                                 for ln in lines):
                reached = t
                p.send_signal(signal.SIGINT)        # the user's Ctrl-C
    _, status, ru = os.wait4(p.pid, 0)
    p.returncode = os.waitstatus_to_exitcode(status)
    t_exit = time.perf_counter() - t0
    end = reached if until else t_exit
    upto = t_exit if end is None else end
    seen = [e for e in events if e[0] <= upto]
    stamps = [0.0] + [t for t, _, _ in seen] + [upto]
    gap, i = max((b - a, i) for i, (a, b) in enumerate(zip(stamps[:-1], stamps[1:], strict=True)))
    before = seen[i - 1][2].strip().splitlines()[-1:] if i > 0 else ["(the start)"]
    after = seen[i][2].strip().splitlines()[:1] if i < len(seen) else ["(the end)"]
    return {"seconds": end, "exit_seconds": t_exit, "cpu": ru.ru_utime + ru.ru_stime,
            "silence": gap, "before": before[0] if before else "", "after":
            after[0] if after else "", "status": p.returncode, "stopped": stopped,
            "output": "".join(f"[{t:7.1f} s {s}] {x}\n" for t, s, x in events)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--only", default="simulate,run,reproduce",
                    help="comma-separated: simulate, run, reproduce")
    ap.add_argument("--keep", type=Path,
                    help="work under this new directory and keep it (the outputs, caches and "
                         "each command's timed output in <key>.log)")
    args = ap.parse_args(argv)
    keys = [k.strip() for k in args.only.split(",") if k.strip()]
    unknown = set(keys) - {c[0] for c in COMMANDS}
    if unknown:
        ap.error(f"--only: unknown {sorted(unknown)}")
    print(f"first runs on a cold cache (TWODOF_CACHE_DIR, NUMBA_CACHE_DIR empty), "
          f"{os.cpu_count()} cores, load average {load_average()}; {sys.executable}")
    results = {}
    base = args.keep or Path(tempfile.mkdtemp(prefix="twodof-first-run-"))
    if args.keep:
        base.mkdir(parents=True, exist_ok=False)
    try:
        for key, what, cmd, until, target in COMMANDS:
            if key not in keys:
                continue
            r = first_run(cmd, until, base / key)
            (base / f"{key}.log").write_text(r["output"])
            results[key] = (what, r, target)
            took = "did not reach its first cycle" if r["seconds"] is None else \
                f"{r['seconds']:.1f} s"
            print(f"\n{what}: {took} (exit {r['status']} after {r['exit_seconds']:.1f} s, "
                  f"CPU {r['cpu']:.1f} s{', stopped at the limit' if r['stopped'] else ''}); "
                  f"load average {load_average()}")
            print(f"  longest silence {r['silence']:.1f} s, after: {r['before'][:100]!r}")
            print(f"  {'':16} before: {r['after'][:100]!r}")
    finally:
        if not args.keep:
            subprocess.run(["rm", "-rf", str(base)], check=False)
        else:
            print(f"\noutputs, caches and timed logs kept in {base}")
    print("\ntargets of issue 24 (item 3, cold cache, this machine):")
    for key, (what, r, target) in results.items():
        want = 130 if key == "run" else 0       # run: stopped by our SIGINT
        ok = r["seconds"] is not None and r["seconds"] <= target and r["status"] == want
        got = "—" if r["seconds"] is None else f"{r['seconds']:.1f} s"
        print(f"  {what:44} <= {target:5.0f} s  {got:>9}  {'met' if ok else 'MISSED'}")
        if key == "reproduce":
            print(f"  {'  no silence longer than':44} <= {SILENCE:5.0f} s  "
                  f"{r['silence']:7.1f} s  {'met' if r['silence'] <= SILENCE else 'MISSED'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
