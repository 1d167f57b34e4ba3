"""Benchmark: the joint models' bounds (sec. 2.2, (2.3)) of arms with many joints, against
what a user of scipy and Pinocchio would write, both measured in this run.

What is timed is the search for H̄jj = max |H_jj(q)| and Ḡj = max |G_j(q)| over the joint
box, every joint j (``twodof.linearize.bound_terms``, the part of ``joint_models`` that
grows with the joints), on:

- the 7-joint Panda of example-robot-data (fingers held), over its joint limits;
- generated 12- and 30-joint arms (``twodof.robots.urdf.random_chain_urdf(n, seed=0)``:
  revolute, continuous and prismatic joints, oblique axes), over their limits.

Rows per arm:

- twodof: ``bound_terms`` (warm: the compiled kernels loaded; the first call of the
  process, which loads them from numba's cache, is given once);
- scipy over Pinocchio, the baseline: the same 4096 Sobol points evaluated with
  Pinocchio's ``crba`` (diagonal) and ``rnea(q, 0, 0)`` (gravity), then for each of the
  2n functions ``scipy.optimize.minimize(-|f|, method="L-BFGS-B", bounds=...)`` from its
  4 best points; its bounds are compared with twodof's (the largest relative shortfall
  and excess; twodof's are attained values, so a baseline above them would show a
  twodof bound that is not the maximum);
- the earlier twodof search (``linearize.maximize`` over all of H and b, the code before
  this benchmark existed), for the Panda only (the 12-joint arm took 2.5 min with it).

Wall time (min and median of the rounds) and process CPU time (min), so that a shared
machine's load shows as their difference. The targets of issue 24 item 4 are judged on
the minimum wall time.

    pip install ".[urdf,bench]"; python bench/joint_models.py [--rounds 3]
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np

from twodof import robots
from twodof.linearize import MAX_JOINTS, bound_terms, maximize
from twodof.robots.urdf import random_chain_urdf, shipped_path, SHIPPED

TARGETS = {"panda": 1.0, "chain12": 5.0, "chain30": 60.0}    #: s, issue 24 item 4


def timed(fn, rounds):
    """(min wall s, median wall s, min CPU s, the last result) of `rounds` calls."""
    wall, cpu, out = [], [], None
    for _ in range(rounds):
        w0, c0 = time.perf_counter(), time.process_time()
        out = fn()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return min(wall), float(np.median(wall)), min(cpu), out


def arms():
    import pinocchio as pin
    m = pin.buildModelFromUrdf(str(shipped_path("panda")))
    m = pin.buildReducedModel(m, [m.getJointId(k) for k in SHIPPED["panda"][1]], pin.neutral(m))
    yield "panda", robots.load("panda"), m
    for n in (12, 30):
        text = random_chain_urdf(n, seed=0)
        yield f"chain{n}", robots.from_urdf(text), pin.buildModelFromXML(text)


def pinocchio_terms(model):
    """Q (M, n) -> |diag crba|, |rnea(q, 0, 0)|, (M, 2n): a loop over configurations, as a
    user of Pinocchio's Python API writes it (continuous joints take (cos, sin))."""
    import pinocchio as pin
    data = model.createData()
    cont = [jm.nq == 2 for jm in list(model.joints)[1:]]

    def f(Q):
        n = Q.shape[1]
        out = np.empty((Q.shape[0], 2 * n))
        z = np.zeros(n)
        for k, q in enumerate(Q):
            qp = np.concatenate([[np.cos(v), np.sin(v)] if c else [v] for v, c in zip(q, cont)])
            out[k, :n] = np.diag(pin.crba(model, data, qp))
            out[k, n:] = pin.rnea(model, data, qp, z, z)
        return np.abs(out)
    return f


def scipy_search(f, lim, starts=4, seed=0):
    """The baseline: Sobol samples (4096, as twodof's) and L-BFGS-B from the best of each
    function."""
    from scipy.optimize import minimize
    from scipy.stats import qmc
    n = lim.shape[0]
    u = qmc.Sobol(n, scramble=True, seed=seed).random_base2(12)
    S = lim[:, 0] + (lim[:, 1] - lim[:, 0]) * u
    V = f(S)
    best = V.max(axis=0)
    for k in range(2 * n):
        for s in S[np.argsort(-V[:, k])[:starts]]:
            res = minimize(lambda q: -f(q[None])[0, k], s, method="L-BFGS-B",
                           bounds=list(zip(lim[:, 0], lim[:, 1])))
            best[k] = max(best[k], -res.fun)
    return best


def agreement(base, ours, who):
    """How another search's bounds compare with twodof's: the largest shortfall and excess,
    relative, over the functions not ~0 (below 1e-12 of the largest of their kind)."""
    h = ours.size // 2
    scale = np.repeat([ours[:h].max(), ours[h:].max()], h)
    big = np.abs(ours) > 1e-12 * scale
    rel = (base - ours)[big] / np.abs(ours[big])
    low, high = max(0.0, -rel.min()), max(0.0, rel.max())
    return (f"{who} lower by up to {low:.1e}, higher by up to {high:.1e}"
            if max(low, high) > 1e-12 else f"{who} equal to 1e-12")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3, help="rounds of each twodof row")
    args = ap.parse_args(argv)
    try:
        import pinocchio  # noqa: F401
    except ImportError:
        print("needs Pinocchio: pip install \".[urdf]\"")
        return 1
    print(f"{os.cpu_count()} cores; the search's joint limit (linearize.MAX_JOINTS): "
          f"{MAX_JOINTS}\n")
    rows, met = [], []
    first = None
    for name, robot, model in arms():
        if first is None:
            w0 = time.perf_counter()
            bound_terms(robot)
            first = time.perf_counter() - w0
        tmin, tmed, cmin, (ours, _) = timed(lambda: bound_terms(robot), args.rounds)
        rows.append((f"{name} ({robot.n} joints): twodof bound_terms", tmin, tmed, cmin, ""))
        f = pinocchio_terms(model)
        bmin, bmed, bcpu, base = timed(lambda: scipy_search(f, robot.joint_limits), 1)
        rows.append((f"{name}: scipy L-BFGS-B over Pinocchio crba/rnea", bmin, bmed, bcpu,
                     f"{bmin / tmin:.0f}x twodof's time; {agreement(base, ours, 'bounds')}"))
        if name == "panda":
            def earlier():
                def terms(Q):
                    H, b = robot.terms(Q)
                    return np.concatenate([np.diagonal(H, axis1=-2, axis2=-1), b], axis=-1)
                return maximize(terms, robot.joint_limits)[0]
            emin, emed, ecpu, old = timed(earlier, 1)
            rows.append(("panda: the earlier twodof search (maximize over terms)", emin, emed,
                         ecpu, f"{emin / tmin:.0f}x; {agreement(old, ours, 'bounds')}"))
        met.append((name, robot.n, tmin, TARGETS[name]))
    print(f"{'':58} {'wall min':>9} {'median':>9} {'CPU min':>9}  note")
    for what, t0, t1, c, note in rows:
        print(f"{what:58} {t0:8.3f}s {t1:8.3f}s {c:8.3f}s  {note}")
    print(f"\nfirst call in this process (numba's cache loaded): {first:.2f} s")
    print("\ntargets of issue 24 item 4 (twodof's minimum wall time):")
    for name, n, t, lim in met:
        print(f"  {name} ({n} joints) <= {lim:g} s  {t:8.3f} s  {'met' if t <= lim else 'MISSED'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
