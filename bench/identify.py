"""Benchmark: identifying the 6-joint UR5 from a 10 s, 1 kHz log, and optimizing its
excitation, measured in one run on this machine.

Rows (min and median of several rounds):

- the log: `twodof run`'s loop (the simulated UR5, its link masses off the URDF by 5-10 %
  as in ur5-pick, 2DOF controllers at 1 kHz, an encoder of 2^20 counts per turn plus
  1e-5 rad of noise) on `twodof excite`'s trajectory for 10 s;
- `twodof.identify.pipeline.identify` on it: reading the CSV, filters, regressor, base
  parameters, weighted least squares with its sandwich covariance, the consistent robot
  (target: under 5 s);
- the whole `twodof identify` command in a fresh interpreter (imports, the page's
  figures, every file written);
- the baseline a Pinocchio user would write: computeJointTorqueRegressor at every
  sample, the same finite differences of the raw positions, numpy's lstsq on all 60
  inertial columns (no filtering, no base parameters, no covariance);
- `twodof.identify.excitation.design_excitation` for the UR5 (5 harmonics, 10 s;
  target: under 60 s).

Both identify and excite run LAPACK on one thread (OPENBLAS_NUM_THREADS=1, as the
command line sets it): their matrices are small and numerous.

    python bench/identify.py
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import timed  # noqa: E402


def main():
    from twodof import robots
    from twodof.cli import main as cli
    from twodof.identify import regressor
    from twodof.identify.excitation import design_excitation
    from twodof.identify.pipeline import identify
    d = Path(tempfile.mkdtemp())
    print(f"work in {d}")
    ur5 = robots.load("ur5", "nominal")
    t0 = time.perf_counter()
    assert cli(["excite", "ur5", "--out", str(d / "exc.toml"), "--periods", "1"]) == 0
    print(f"twodof excite ur5 (one run, with imports warm): {time.perf_counter() - t0:.1f} s")
    text = (d / "exc.toml").read_text().replace(
        'params = "nominal"', 'params = "real"\nmass_scale = [1.05, 0.95, 1.08, 0.93, 1.10, 0.90]',
        1)
    text += "\n[sensors]\ncounts = 1048576\nnoise = 1e-5\n"
    (d / "exc.toml").write_text(text)
    assert cli(["run", str(d / "exc.toml"), "--no-realtime", "--log", str(d / "run1")]) == 0
    log = d / "run1.csv"
    lo, med, ident = timed(lambda: identify(log, ur5), 5)
    print(f"\nidentify(ur5, 10 s at 1 kHz): min {lo:.2f} s, median {med:.2f} s "
          f"(target < 5 s); stages of the last: "
          + ", ".join(f"{k} {v:.2f}" for k, v in ident.seconds.items()))
    print(f"  {ident.B.b} base parameters, condition number {ident.est.deficiency.cond:.3g}, "
          f"torque R² {', '.join(f'{r:.4f}' for r in ident.fit_log.r2)}")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(sys.path))
    ts = []
    for k in range(2):
        t0 = time.perf_counter()
        out = subprocess.run([sys.executable, "-m", "twodof.cli", "identify", str(log),
                              "--robot", "ur5", "--scenario", str(d / "exc.toml"), "--out",
                              str(d / "ident")], capture_output=True, text=True, env=env)
        ts.append(time.perf_counter() - t0)
        if out.returncode:
            sys.exit(out.stderr)
    print(f"twodof identify (fresh process, page and files): min {min(ts):.2f} s, median "
          f"{np.median(ts):.2f} s")

    # the baseline: Pinocchio's regressor per sample, raw differences, lstsq
    import pinocchio as pin

    from twodof.identify.logs import read_log
    from twodof.robots.urdf import shipped_path
    lg = read_log(log, ur5)

    def baseline():
        m = pin.buildModelFromUrdf(str(shipped_path("ur5")))
        dd = m.createData()
        T = lg.T
        qd = np.gradient(lg.q, T, axis=0)
        qdd = np.gradient(qd, T, axis=0)
        Y = np.vstack([pin.computeJointTorqueRegressor(m, dd, lg.q[k], qd[k], qdd[k])
                       for k in range(lg.t.size)])
        return np.linalg.lstsq(Y, lg.tau.ravel(), rcond=1e-10)[0]
    lo_b, med_b, _ = timed(baseline, 3)
    print(f"baseline (Pinocchio regressor per sample + lstsq, no filtering, no base "
          f"parameters, no covariance): min {lo_b:.2f} s, median {med_b:.2f} s "
          f"({lo / lo_b:.2f} x twodof's min)")
    lo_e, med_e, exc = timed(lambda: design_excitation(ur5), 3)
    print(f"\ndesign_excitation(ur5, 5 harmonics, 10 s): min {lo_e:.1f} s, median "
          f"{med_e:.1f} s (target < 60 s); cond {exc.cond_start:.3g} -> {exc.cond:.3g} in "
          f"{exc.iterations} SLSQP iterations")
    reg = regressor(ur5)
    q = np.random.default_rng(0).standard_normal((10000, 6))
    lo_y, med_y, _ = timed(lambda: reg.matrix(q, q, q), 5)
    print(f"regressor of 10,000 UR5 states (vectorized Newton-Euler): min {lo_y * 1e3:.0f} ms, "
          f"median {med_y * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
