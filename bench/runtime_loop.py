"""Benchmark: the fixed-rate loop of appendix C in real time.

Runs, as a user would,

    twodof run scara-bench --rate 1000 --duration 5

(the bench experiment of sec. 4.4.4: digital 2DOF controllers at T = 1 ms on the
simulated SCARA, absolute deadlines) three times, and prints the missed
deadlines and the cycle-time percentiles of each. Target: under 1 % of the
deadlines missed. The log is written to a temporary directory.

    python bench/runtime_loop.py
"""

from __future__ import annotations

import re
import subprocess
import sys
import tempfile
from pathlib import Path


def main() -> int:
    worst = 0.0
    with tempfile.TemporaryDirectory() as d:
        for i in range(3):
            cmd = [sys.executable, "-m", "twodof.cli", "run", "scara-bench", "--rate", "1000",
                   "--duration", "5", "--log", str(Path(d) / f"bench{i}")]
            out = subprocess.run(cmd, capture_output=True, text=True)
            if out.returncode != 0:
                print(out.stderr, file=sys.stderr)
                return out.returncode
            print(f"run {i + 1}: twodof run scara-bench --rate 1000 --duration 5")
            print("  " + out.stdout.strip().replace("\n", "\n  "))
            m = re.search(r"\(([\d.]+) %\)", out.stdout)
            worst = max(worst, float(m.group(1)))
    print(f"worst missed-deadline fraction {worst:.3f} % (target < 1 %)")
    return 0 if worst < 1.0 else 1


if __name__ == "__main__":
    raise SystemExit(main())
