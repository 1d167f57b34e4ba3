"""Mutation testing on demand: does a test fail when the code it guards is broken?

    python tools/mutants.py                 # every mutant of tools/mutants.toml
    python tools/mutants.py poly analysis   # the mutants of these groups (or ids)
    python tools/mutants.py --list          # what there is, and the stored verdicts
    python tools/mutants.py --check         # does every mutant still apply to src/?
    python tools/mutants.py --write ...     # also store the verdicts in mutants-results.toml

Each mutant of ``tools/mutants.toml`` names a file under src/, a text to find in it
(exactly once), its replacement, the test files that guard it, and what we expect: killed,
or equivalent (with why: a change no behaviour can show). The script copies src/ once to a
temporary directory, applies one mutant at a time to the copy (never to the checkout),
runs the mutant's tests with PYTHONPATH set to the copy's absolute path (so subprocesses
import the mutant too), restores the file and prints a kill-rate table per group. The
mapped tests are first run on the unmutated copy: a test that fails there would make
every mutant look killed.

Compiled engines: the engine's file name hashes sim/core.py and a robot kind's kernels,
so a mutant there compiles a new engine (30-60 s). The runs use a private copy of the
engine cache (TWODOF_CACHE_DIR), so the user's cache never receives mutant engines.

CPU heavy: the tests run under ``nice -n 10``, one mutant at a time, ``-x`` (a mutant is
killed at its first failing test), quick loop only (``-m "not slow"``). Not part of CI.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SPEC = ROOT / "tools" / "mutants.toml"
RESULTS = ROOT / "tools" / "mutants-results.toml"
VERDICTS = ("killed", "survived", "error", "timeout")


@dataclass
class Mutant:
    id: str
    group: str
    file: str
    find: str
    replace: str
    tests: list
    expect: str = "killed"
    why: str = ""
    select: str = ""          #: a pytest -k expression, to keep a compiled mutant's run short
    verdict: str = ""
    killed_by: str = ""
    seconds: float = 0.0
    extra: dict = field(default_factory=dict)


def load(path: Path = SPEC) -> list[Mutant]:
    data = tomllib.loads(path.read_text())
    out, seen = [], set()
    for m in data.get("mutant", []):
        mu = Mutant(**m)
        if mu.id in seen:
            raise SystemExit(f"mutants.toml: duplicate id {mu.id!r}")
        if mu.expect not in ("killed", "equivalent"):
            raise SystemExit(f"mutants.toml: {mu.id}: expect must be killed or equivalent")
        if mu.expect == "equivalent" and not mu.why:
            raise SystemExit(f"mutants.toml: {mu.id}: an equivalent mutant needs its why")
        seen.add(mu.id)
        out.append(mu)
    return out


def check_applies(mutants: list[Mutant], src: Path) -> None:
    """Every `find` occurs exactly once in its file, and the replacement differs."""
    bad = []
    for m in mutants:
        text = (src / m.file).read_text()
        n = text.count(m.find)
        if n != 1 or m.find == m.replace:
            bad.append(f"{m.id}: {m.file}: the text to find occurs {n} times"
                       if n != 1 else f"{m.id}: the replacement is the text itself")
    if bad:
        raise SystemExit("mutants.toml does not apply to this source:\n  " + "\n  ".join(bad))


def _pytest(tests, select, pythonpath: Path, env_extra: dict, timeout: float):
    cmd = ["nice", "-n", "10", sys.executable, "-m", "pytest", *tests, "-x", "-q",
           "-p", "no:cacheprovider", "-m", "not slow", "-rf", "--no-header"]
    if select:
        cmd += ["-k", select]
    env = dict(os.environ)
    env["PYTHONPATH"] = str(pythonpath)
    env.update(env_extra)
    t0 = time.monotonic()
    p = subprocess.Popen(cmd, cwd=ROOT, env=env, stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        out, _ = p.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)        # the process group this call started
        out, _ = p.communicate()
        return "timeout", out, time.monotonic() - t0
    return p.returncode, out, time.monotonic() - t0


def _first_failure(out: str) -> str:
    m = re.search(r"^(?:FAILED|ERROR) (\S+)", out, re.M)
    return m.group(1) if m else ""


def run(mutants: list[Mutant], timeout: float, quiet: bool = False) -> None:
    with tempfile.TemporaryDirectory(prefix="twodof-mutants-") as tmp:
        tmp = Path(tmp)
        src = tmp / "src"
        shutil.copytree(ROOT / "src", src, ignore=shutil.ignore_patterns("__pycache__"))
        cache = tmp / "cache"
        (cache / "engine").mkdir(parents=True, mode=0o700)
        os.chmod(cache, 0o700)
        user_engines = _user_engine_dir()
        if user_engines is not None and user_engines.is_dir():
            shutil.copytree(user_engines, cache / "engine", dirs_exist_ok=True)
        env_extra = {"TWODOF_CACHE_DIR": str(cache)}
        check_applies(mutants, src)
        # the unmutated copy first: every mapped test file must pass on it
        base = {}
        for tests, select in sorted({(tuple(m.tests), m.select) for m in mutants}):
            rc, out, dt = _pytest(list(tests), select, src, env_extra, timeout)
            base[(tests, select)] = dt
            if rc != 0:
                raise SystemExit(f"the unmutated tests fail ({' '.join(tests)} "
                                 f"{select}):\n{out[-3000:]}")
            if not quiet:
                print(f"baseline  {' '.join(tests)}{' -k ' + select if select else ''}: "
                      f"passes, {dt:.0f} s", flush=True)
        for i, m in enumerate(mutants, 1):
            path = src / m.file
            original = path.read_bytes()
            stat = path.stat()
            try:
                path.write_text(original.decode().replace(m.find, m.replace, 1))
                limit = max(60.0, 10 * base[(tuple(m.tests), m.select)])
                if "@njit" in original.decode():     # a new engine to compile first
                    limit += 1200.0
                rc, out, dt = _pytest(m.tests, m.select, src, env_extra, limit)
            finally:
                path.write_bytes(original)
                os.utime(path, ns=(stat.st_atime_ns, stat.st_mtime_ns))
            m.seconds = round(dt, 1)
            if rc == "timeout":
                m.verdict, m.killed_by = "timeout", "(no verdict within the time limit)"
            elif rc == 0:
                m.verdict = "survived"
            elif rc == 1:
                m.verdict, m.killed_by = "killed", _first_failure(out)
            else:       # collection error, usage error: the mutant breaks import, not a test
                m.verdict, m.killed_by = "error", _first_failure(out) or f"pytest exit {rc}"
            if not quiet:
                flag = "" if (m.verdict == "killed") == (m.expect == "killed") else "  <-- " \
                    + ("expected killed" if m.expect == "killed" else "expected equivalent")
                print(f"[{i}/{len(mutants)}] {m.verdict:8s} {m.id} ({dt:.0f} s) "
                      f"{m.killed_by}{flag}", flush=True)


def _user_engine_dir():
    """The engine cache twodof uses for this user (copied, never written)."""
    env = os.environ.get("TWODOF_CACHE_DIR")
    if env:
        return Path(env) / "engine"
    xdg = os.environ.get("XDG_CACHE_HOME")
    return ((Path(xdg) if xdg else Path.home() / ".cache") / "twodof" / "engine")


#: the order of the groups in the table (others follow in file order)
GROUPS = ("design", "poly", "analysis", "discrete", "robots", "sim core", "control digital",
          "ctrlfile", "sweep")


def table(mutants: list[Mutant]) -> list[tuple]:
    """Per group: mutants, killed, survived (equivalent), survived (not), errors, rate.
    The kill rate is killed / (all − equivalent survivors − errors)."""
    groups: dict = {g: [] for g in GROUPS}
    for m in mutants:
        groups.setdefault(m.group, []).append(m)
    groups = {g: ms for g, ms in groups.items() if ms}
    rows = []
    for g, ms in list(groups.items()) + [("all", mutants)]:
        k = sum(m.verdict in ("killed", "timeout") for m in ms)
        eq = sum(m.verdict == "survived" and m.expect == "equivalent" for m in ms)
        sv = sum(m.verdict == "survived" and m.expect != "equivalent" for m in ms)
        er = sum(m.verdict == "error" for m in ms)
        nr = sum(not m.verdict for m in ms)
        denom = len(ms) - eq - er - nr
        rows.append((g, len(ms), k, eq, sv, er, nr, 100.0 * k / denom if denom else float("nan")))
    return rows


def print_table(mutants, markdown=False):
    rows = table(mutants)
    if markdown:
        print("| group | mutants | killed | equivalent | survived | kill rate |")
        print("|---|---:|---:|---:|---:|---:|")
        for g, n, k, eq, sv, er, nr, rate in rows:
            name = f"**{g}**" if g == "all" else g
            print(f"| {name} | {n} | {k} | {eq} | {sv} | {rate:.1f} % |")
        return
    print(f"{'group':16s} {'mutants':>7s} {'killed':>6s} {'equiv':>5s} {'surv':>4s} "
          f"{'error':>5s} {'not run':>7s} {'kill rate':>9s}")
    for g, n, k, eq, sv, er, nr, rate in rows:
        print(f"{g:16s} {n:7d} {k:6d} {eq:5d} {sv:4d} {er:5d} {nr:7d} {rate:8.1f} %")


def _toml_str(s) -> str:
    return json.dumps(str(s), ensure_ascii=False)      # a JSON string is a TOML basic string


def write_results(mutants: list[Mutant], path: Path = RESULTS) -> None:
    """Store the verdicts (merged with those already stored for mutants not run now)."""
    stored = read_results(path)
    for m in mutants:
        if m.verdict:
            stored[m.id] = {"verdict": m.verdict, "killed_by": m.killed_by,
                            "seconds": m.seconds}
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT,
                            capture_output=True, text=True).stdout.strip()
    lines = ["# Verdicts of tools/mutants.py (written by `python tools/mutants.py --write`).",
             f"# Source at commit {commit} (plus the working tree's changes, if any).", ""]
    for mid in sorted(stored):
        r = stored[mid]
        lines += [f"[{_toml_str(mid)}]", f"verdict = {_toml_str(r['verdict'])}",
                  f"killed_by = {_toml_str(r.get('killed_by', ''))}",
                  f"seconds = {float(r.get('seconds', 0.0))}", ""]
    path.write_text("\n".join(lines))


def read_results(path: Path = RESULTS) -> dict:
    return tomllib.loads(path.read_text()) if path.exists() else {}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("only", nargs="*", help="groups or mutant ids (default: all)")
    ap.add_argument("--list", action="store_true", help="list the mutants and stored verdicts")
    ap.add_argument("--write", action="store_true", help="store the verdicts")
    ap.add_argument("--check", action="store_true",
                    help="only check that every mutant applies to src/ (exactly one match)")
    ap.add_argument("--markdown", action="store_true", help="the table as Markdown")
    ap.add_argument("-k", dest="select", default=None,
                    help="a pytest -k expression for every mutant run now (which test kills it?)")
    ap.add_argument("--timeout", type=float, default=900.0,
                    help="seconds for one baseline run (a mutant gets max(60, 10 x baseline))")
    args = ap.parse_args(argv)
    mutants = load()
    if args.only:
        want = set(args.only)
        mutants = [m for m in mutants if m.group in want or m.id in want]
        if not mutants:
            raise SystemExit(f"no mutant in groups or ids {sorted(want)}")
    if args.select is not None:
        if args.write:
            raise SystemExit("-k runs a part of the tests: its verdicts are not stored")
        for m in mutants:
            m.select = args.select
    if args.check:
        check_applies(mutants, ROOT / "src")
        print(f"{len(mutants)} mutants apply")
        return 0
    if args.list:
        stored = read_results()
        for m in mutants:
            r = stored.get(m.id, {})
            m.verdict, m.killed_by = r.get("verdict", ""), r.get("killed_by", "")
            print(f"{m.group:14s} {m.id:44s} {m.verdict or '-':8s} expect {m.expect}")
        print()
        print_table(mutants, args.markdown)
        return 0
    run(mutants, args.timeout)
    print()
    print_table(mutants, args.markdown)
    surv = [m for m in mutants if m.verdict == "survived"]
    for m in surv:
        print(f"survived: {m.id} ({m.file}) — "
              + (f"equivalent: {m.why}" if m.expect == "equivalent" else "NO TEST KILLS IT"))
    if args.write:
        write_results(mutants)
    bad = [m for m in mutants if (m.verdict == "survived") != (m.expect == "equivalent")
           or m.verdict == "error"]
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
