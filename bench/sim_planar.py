"""Benchmark: the simulation engine against a straightforward solve_ivp loop.

Scenario planar-rigid (sec. 4.3.3): 10 s at 1 kHz, 2DOF controllers, load at
4 s, 5 N m disturbance at 6 s. Measured in this run:

1. one engine run vs the same closed loop written with scipy.integrate.solve_ivp
   (RK45, rtol 1e-6, atol 1e-9, output at 1 kHz, one call per event segment),
   both also checked against a tight DOP853 reference (rtol 1e-11);
2. the throughput (robot-seconds simulated per wall second) of a batch of 1000
   parameter variants (every mass, length and inertia perturbed by up to ±10 %,
   seeded) in one engine call, against the baseline's throughput.

Targets: single run ≥ 30× faster, batch throughput ≥ 300× the baseline's.
JIT compilation is a one-time cost (cached on disk) and reported apart.

    python bench/sim_planar.py
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

import twodof
from twodof.control.linear import joint_ss
from twodof.sim.engine import simulate_system
from twodof.sim.scenario import build_controllers, build_plant, load_scenario


def best_of(fn, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def ivp_closed_loop(robot, ctrls, scn, method="RK45", rtol=1e-6, atol=1e-9, t_eval=None):
    """The closed loop of scenario `scn`, written the obvious way for solve_ivp."""
    js = [joint_ss(c.h, c.q, c.k) for c in ctrls]
    n = robot.n
    orders = [j.order for j in js]
    offs = np.concatenate([[0], np.cumsum(orders)])
    ref = scn.reference

    def f(t, x, rob, td):
        q, qd, xc = x[:n], x[n:2 * n], x[2 * n:]
        r, rd, _ = ref.evaluate(np.array([t]))
        u = np.empty(n)
        dxc = np.empty_like(xc)
        for j, c in enumerate(js):
            w = np.array([r[0, j], rd[0, j], q[j], qd[j]])
            xj = xc[offs[j]:offs[j + 1]]
            u[j] = c.C[0] @ xj + c.D[0] @ w
            dxc[offs[j]:offs[j + 1]] = c.A @ xj + c.B @ w
        return np.concatenate([qd, rob.forward_dynamics(q, qd, u, td), dxc])

    x = np.zeros(2 * n + offs[-1])
    rob, td = robot, np.zeros(n)
    times = [0.0] + [e.t for e in scn.events] + [scn.duration]
    qs = []
    for k in range(len(times) - 1):
        if k > 0:
            ev = scn.events[k - 1]
            if ev.kind == "load":
                rob = rob.with_load(ev.values["mL"], ev.values["JL"])
            else:
                td = np.asarray(ev.values["torque"], float)
        te = None if t_eval is None else t_eval[(t_eval >= times[k]) & (t_eval <= times[k + 1])]
        sol = solve_ivp(f, (times[k], times[k + 1]), x, args=(rob, td), method=method, rtol=rtol,
                        atol=atol, t_eval=te)
        x = sol.y[:, -1]
        qs.append(sol.y[:n].T if k == 0 else sol.y[:n].T[1:])
    return np.concatenate(qs)


def main():
    scn = load_scenario("planar-rigid")
    plant = build_plant(scn)
    ctrls = build_controllers(scn, "2dof")
    t_out = np.round(np.arange(0, scn.duration + 1e-12, scn.dt), 12)

    def engine(robot=plant, record_every=1):
        return simulate_system(robot, ctrls, scn.reference, duration=scn.duration, dt=scn.dt,
                               events=scn.events, record_every=record_every)

    t0 = time.perf_counter()
    engine()
    compile_s = time.perf_counter() - t0

    t_engine, res = best_of(engine, 7)
    t_scenario, _ = best_of(lambda: twodof.simulate(scn, "2dof"), 3)
    t_base, q_base = best_of(lambda: ivp_closed_loop(plant, ctrls, scn, t_eval=t_out), 3)
    q_ref = ivp_closed_loop(plant, ctrls, scn, method="DOP853", rtol=1e-11, atol=1e-12,
                            t_eval=t_out)
    err_engine = float(np.max(np.abs(res.q - q_ref)))
    err_base = float(np.max(np.abs(q_base - q_ref)))

    rng = np.random.default_rng(2026)
    B = 1000
    keys = ("m1", "m2", "l1", "l2", "lc1", "lc2", "J1", "J2")
    variants = {k: plant.params[k] * rng.uniform(0.9, 1.1, B) for k in keys}
    t_batch, batch = best_of(lambda: engine(plant.with_params(**variants), record_every=10), 3)
    ok = int(np.sum(np.all(np.abs(batch.e[:, -1]) < 1e-4, axis=1)))

    base_tp = scn.duration / t_base
    batch_tp = B * scn.duration / t_batch
    single_ratio = t_base / t_engine
    batch_ratio = batch_tp / base_tp
    print("planar-rigid, 10 s at 1 kHz, 2DOF (sec. 4.3.3)")
    print(f"  first run (JIT compile unless cached)   {compile_s:8.2f} s")
    print(f"  solve_ivp RK45 baseline                 {t_base * 1e3:8.1f} ms   max |q - ref| "
          f"{err_base:.1e} rad")
    print(f"  twodof engine, one run                  {t_engine * 1e3:8.2f} ms   max |q - ref| "
          f"{err_engine:.1e} rad")
    print(f"  single-run speed-up                     {single_ratio:8.1f} x   (target >= 30 x)")
    print(f"  twodof.simulate, design included        {t_scenario * 1e3:8.2f} ms")
    print(f"  baseline throughput                     {base_tp:8.1f} robot-s/s")
    print(f"  engine batch of {B} variants            {t_batch:8.2f} s    "
          f"{batch_tp:8.0f} robot-s/s, {ok}/{B} with zero final error")
    print(f"  batch throughput vs baseline            {batch_ratio:8.0f} x   (target >= 300 x)")
    return 0 if (single_ratio >= 30 and batch_ratio >= 300) else 1


if __name__ == "__main__":
    raise SystemExit(main())
