"""Benchmark: the simulation engine against what users of other tools would write,
all measured in this run on this machine.

Scenario planar-rigid (sec. 4.3.3): the planar robot with the real parameters of
Table 4.1, 10 s at 1 kHz, an LSPB move in 2 s, a load at 4 s and 5 N m disturbances
at 6 s, the 2DOF controllers of Table 4.2. Rows:

- twodof: ``twodof.simulate("planar-rigid", "2dof")`` (design cached, as in any second
  call), the compiled kernel alone (ns per RK4 step), a batch of 4000 perturbed robots
  in metrics-only mode (and 1000, to show the cost is linear), the flexible robot
  (planar-flexible, 2DOF cascade) in ns per step;
- scipy: the same closed loop written plainly for ``solve_ivp`` (a numpy right-hand
  side with the robot's equations written out, the controllers' state-space form, one
  call per event segment): RK45 at rtol 1e-6, and at the rtol that matches the
  engine's accuracy; each one's error against DOP853 at rtol 1e-12;
- MuJoCo (``pip install ".[bench]"``): an equivalent MJCF arm (its mass matrix is
  checked against the planar model), RK4 at 1 ms, the 2DOF controllers run as their
  Tustin difference equations in a Python loop around ``mj_step``; and
  ``mujoco.rollout`` replaying that run's torques open loop (physics only);
- Pinocchio (``pip install ".[bench]"``): the analog closed loop with ``pin.aba`` and
  RK4 written in Python;
- the machine's limit: the same loop hand-specialized for this robot and controller
  (bench/handwritten.py: constants hoisted, states in locals, no recording, metrics
  or checks), and a floor from an operation count: 16 trigonometric calls and ~250
  other flops per RK4 step at this CPU's measured rates, max of the two (the floor if
  they overlapped completely; their sum, printed too, if they did not overlap at all);
- before: the engine of commit d11baf3 (before issue 10), measured in this run from a
  git worktree of that commit, if git history is at hand.

Min and median of several rounds; ratios are against the row named in the table.

    python bench/sim_planar.py
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import twodof  # noqa: E402
from _timing import timed  # noqa: E402
from twodof.control.linear import joint_ss  # noqa: E402
from twodof.sim.engine import simulate_system  # noqa: E402
from twodof.sim.scenario import build_controllers, build_plant, load_scenario  # noqa: E402

SCN = load_scenario("planar-rigid")
PLANT = build_plant(SCN)
CTRLS = build_controllers(SCN, "2dof")
N = int(round(SCN.duration / SCN.dt))
ROWS = []


def row(what, tmin, tmed, steps=N, note=""):
    ROWS.append((what, tmin, tmed, steps, note))


# ------------------------------------------------------------------ the plain scipy loop

def planar_rhs_numpy(p):
    """H(q) q'' + C q' + G = u - Td of (4.1)-(4.3) with the load in H12, written out."""
    def f(q, qd, u, td, mL, JL):
        m1, m2, l1, l2, lc1, lc2, J1, J2, g = (p[k] for k in ("m1", "m2", "l1", "l2", "lc1",
                                                               "lc2", "J1", "J2", "g"))
        alpha = m2 * l1 * lc2 + mL * l1 * l2
        c2, s2 = math.cos(q[1]), math.sin(q[1])
        h22 = m2 * lc2 ** 2 + mL * l2 ** 2 + J2 + JL
        H11 = m1 * lc1 ** 2 + m2 * (l1 ** 2 + lc2 ** 2) + mL * (l1 ** 2 + l2 ** 2) + J1 + J2 + \
            JL + 2 * alpha * c2
        H12 = h22 + alpha * c2
        g12 = g * (m2 * lc2 + mL * l2) * math.cos(q[0] + q[1])
        b1 = -alpha * (2 * qd[0] * qd[1] + qd[1] ** 2) * s2 + g * (m1 * lc1 + (m2 + mL) * l1) * \
            math.cos(q[0]) + g12
        b2 = alpha * qd[0] ** 2 * s2 + g12
        f1, f2 = u[0] - td[0] - b1, u[1] - td[1] - b2
        det = H11 * h22 - H12 * H12
        return (h22 * f1 - H12 * f2) / det, (H11 * f2 - H12 * f1) / det
    return f


def ivp_closed_loop(method="RK45", rtol=1e-6, atol=1e-9):
    """The 2DOF closed loop of planar-rigid, as a scipy user would write it."""
    js = [joint_ss(c.h, c.q, c.k) for c in CTRLS]
    acc = planar_rhs_numpy(PLANT.params)
    ref = SCN.reference
    t_out = np.arange(N + 1) * SCN.dt

    def f(t, x, mL, JL, td):
        q, qd = x[0:2], x[2:4]
        r, rd, _ = ref.evaluate(np.array([t]))
        u, dxc = np.empty(2), np.empty(4)
        for j in range(2):
            w = np.array([r[0, j], rd[0, j], q[j], qd[j]])
            xj = x[4 + 2 * j:6 + 2 * j]
            u[j] = js[j].C[0] @ xj + js[j].D[0] @ w
            dxc[2 * j:2 * j + 2] = js[j].A @ xj + js[j].B @ w
        a1, a2 = acc(q, qd, u, td, mL, JL)
        return np.concatenate([qd, [a1, a2], dxc])

    x = np.zeros(8)
    segs = [(0.0, 4.0, 0.0, 0.0, (0.0, 0.0)), (4.0, 6.0, 0.6, 3.0, (0.0, 0.0)),
            (6.0, 10.0, 0.6, 3.0, (5.0, 5.0))]
    qs = []
    for k, (a, b, mL, JL, td) in enumerate(segs):
        te = t_out[(t_out >= a) & (t_out <= b)]
        sol = solve_ivp(f, (a, b), x, args=(mL, JL, np.array(td)), method=method, rtol=rtol,
                        atol=atol, t_eval=te)
        x = sol.y[:, -1]
        qs.append(sol.y[:2].T if k == 0 else sol.y[:2].T[1:])
    return np.concatenate(qs)


# ------------------------------------------------------------------ MuJoCo and Pinocchio

MJCF = """
<mujoco model="planar2">
  <option timestep="{dt}" integrator="RK4" gravity="0 -{g} 0"/>
  <worldbody>
    <body name="link1">
      <joint name="q1" type="hinge" axis="0 0 1" damping="0" armature="0"/>
      <inertial pos="{lc1} 0 0" mass="{m1}" diaginertia="{J1} {J1} {J1}"/>
      <body name="link2" pos="{l1} 0 0">
        <joint name="q2" type="hinge" axis="0 0 1" damping="0" armature="0"/>
        <inertial pos="{lc2} 0 0" mass="{m2}" diaginertia="{J2} {J2} {J2}"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor joint="q1" gear="1"/>
    <motor joint="q2" gear="1"/>
  </actuator>
</mujoco>
"""


def mujoco_model():
    import mujoco
    p = PLANT.params
    m = mujoco.MjModel.from_xml_string(MJCF.format(dt=SCN.dt, **{k: p[k] for k in (
        "g", "m1", "m2", "l1", "lc1", "lc2", "J1", "J2")}))
    d = mujoco.MjData(m)
    # the MJCF arm is the planar model: compare mass matrices at random configurations
    err = 0.0
    for q in np.random.default_rng(0).uniform(-3, 3, (20, 2)):
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        M = np.zeros((2, 2))
        mujoco.mj_fullM(m, d, M)
        err = max(err, float(np.max(np.abs(M - PLANT.mass_matrix(q)))))
    return m, d, err


def mujoco_closed_loop(m, d):
    """The 2DOF controllers as their Tustin difference equations at 1 ms around mj_step;
    the load at 4 s is added to link 2's inertial, the disturbance as qfrc_applied."""
    import mujoco
    from twodof.control.digitize import from_digital
    digital = [from_digital(twodof.discretize(c, SCN.dt, "tustin"), form="direct")
               for c in CTRLS]
    mujoco.mj_resetData(m, d)
    r = SCN.reference.evaluate(np.arange(N) * SCN.dt)[0]
    us = np.empty((N, 2))
    for k in range(N):
        if k == 4000:          # load mL, JL at link 2's end: mass and inertia about its COM
            body = 2
            m2, lc2, l2 = m.body_mass[body], m.body_ipos[body][0], PLANT.params["l2"]
            mL, JL = 0.6, 3.0
            c = (m2 * lc2 + mL * l2) / (m2 + mL)
            J = m.body_inertia[body][2] + m2 * (lc2 - c) ** 2 + JL + mL * (l2 - c) ** 2
            m.body_mass[body] = m2 + mL
            m.body_ipos[body][0] = c
            m.body_inertia[body][:] = J
        if k == 6000:
            d.qfrc_applied[:] = -5.0
        for j in range(2):
            us[k, j] = digital[j].step(r[k, j], d.qpos[j])
        d.ctrl[:] = us[k]
        mujoco.mj_step(m, d)
    return us


def mujoco_rollout(m, d, us):
    import mujoco
    from mujoco import rollout
    state0 = np.zeros((1, mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    return rollout.rollout(m, d, state0, us[None, :, :])


def pinocchio_closed_loop():
    """The analog 2DOF loop with pin.aba in a Python RK4 loop (4 aba calls per step)."""
    import pinocchio as pin
    p = PLANT.params
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "q1")
    model.appendBodyToJoint(j1, pin.Inertia(p["m1"], np.array([p["lc1"], 0, 0]),
                                            np.diag([p["J1"]] * 3)), pin.SE3.Identity())
    j2 = model.addJoint(j1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([p["l1"], 0, 0])),
                        "q2")
    model.appendBodyToJoint(j2, pin.Inertia(p["m2"], np.array([p["lc2"], 0, 0]),
                                            np.diag([p["J2"]] * 3)), pin.SE3.Identity())
    model.gravity.linear = np.array([0, -p["g"], 0])
    data = model.createData()
    js = [joint_ss(c.h, c.q, c.k) for c in CTRLS]
    A = [j.A for j in js]
    B = [j.B for j in js]
    C = [j.C[0] for j in js]
    D = [j.D[0] for j in js]
    dt = SCN.dt
    R, Rd, _ = SCN.reference.evaluate(0.5 * dt * np.arange(2 * N + 1))

    def f(x, ri, td):
        q, v = x[0:2], x[2:4]
        u = np.empty(2)
        dx = np.empty(8)
        for j in range(2):
            w = np.array([R[ri, j], Rd[ri, j], q[j], v[j]])
            xj = x[4 + 2 * j:6 + 2 * j]
            u[j] = C[j] @ xj + D[j] @ w
            dx[4 + 2 * j:6 + 2 * j] = A[j] @ xj + B[j] @ w
        dx[0:2] = v
        dx[2:4] = pin.aba(model, data, q, v, u - td)
        return dx

    x = np.zeros(8)
    td = np.zeros(2)
    for k in range(N):
        if k == 4000:
            model.inertias[2] = model.inertias[2] + pin.Inertia(
                0.6, np.array([p["l2"], 0, 0]), np.diag([3.0] * 3))
        if k == 6000:
            td = np.array([5.0, 5.0])
        k1 = f(x, 2 * k, td)
        k2 = f(x + 0.5 * dt * k1, 2 * k + 1, td)
        k3 = f(x + 0.5 * dt * k2, 2 * k + 1, td)
        k4 = f(x + dt * k3, 2 * k + 2, td)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x


# ------------------------------------------------------------------ the machine's limit

def trig_and_flop_rates():
    from numba import njit

    @njit(cache=True)
    def trig(a):
        s = 0.0
        for i in range(a.size):          # independent calls: the throughput, not latency
            s += math.cos(a[i])
        return s

    @njit(cache=True)
    def flops(a, b):
        s0 = s1 = s2 = s3 = 0.0
        for i in range(0, a.size, 4):    # four independent multiply-add chains
            s0 += a[i] * b[i]
            s1 += a[i + 1] * b[i + 1]
            s2 += a[i + 2] * b[i + 2]
            s3 += a[i + 3] * b[i + 3]
        return s0 + s1 + s2 + s3
    # arguments varying smoothly over -1..2 rad, as the joint angles of the run do: on
    # random arguments libm's branches mispredict and cos costs twice as much
    x = 0.5 + 1.5 * np.sin(np.arange(10**6) * 1e-4)
    trig(x[:10])
    flops(x[:16], x[:16])
    t_trig = timed(lambda: trig(x), 5)[0] / x.size
    y = x[:1024].copy()                  # in L1: the rate of the arithmetic, not of memory
    t_flop = timed(lambda: [flops(y, y) for _ in range(1000)], 5)[0] / (2 * y.size * 1000)
    return t_trig, t_flop


def handwritten_kernel():
    import handwritten as hw
    js = [joint_ss(c.h, c.q, c.k) for c in CTRLS]
    rows = hw.controller_rows(js)
    tt = 0.5 * SCN.dt * np.arange(2 * N + 1)
    R, Rd, _ = SCN.reference.evaluate(tt)
    p = PLANT.param_matrix(())
    hw.run(p, rows, R, Rd, SCN.dt, 10, np.zeros(8), np.zeros(2))
    return timed(lambda: hw.run(p, rows, R, Rd, SCN.dt, N, np.zeros(8), np.zeros(2)), 15)


# ------------------------------------------------------------------ the engine before issue 10

OLD = r"""
import time, numpy as np, twodof
from twodof.sim.engine import simulate_system
from twodof.sim.scenario import build_controllers, build_plant, load_scenario
scn = load_scenario("planar-rigid"); plant = build_plant(scn); ctrls = build_controllers(scn, "2dof")
f = lambda: simulate_system(plant, ctrls, scn.reference, duration=scn.duration, dt=scn.dt,
                            events=scn.events)
f()
ts = []
for i in range(7):
    t0 = time.perf_counter(); twodof.simulate(scn, "2dof"); ts.append(time.perf_counter() - t0)
rng = np.random.default_rng(2026)
keys = ("m1", "m2", "l1", "l2", "lc1", "lc2", "J1", "J2")
var = plant.with_params(**{k: plant.params[k] * rng.uniform(0.9, 1.1, 4000) for k in keys})
g = lambda: simulate_system(var, ctrls, scn.reference, duration=scn.duration, dt=scn.dt,
                            events=scn.events, record_every=10)
g()
tb = []
for i in range(2):
    t0 = time.perf_counter(); g(); tb.append(time.perf_counter() - t0)
print(min(ts), float(np.median(ts)), min(tb), float(np.median(tb)))
"""


def before_issue_10(commit="d11baf3"):
    """The engine of `commit`, run from a temporary git worktree (None without git)."""
    repo = HERE.parent
    with tempfile.TemporaryDirectory() as d:
        wt = Path(d) / "old"
        r = subprocess.run(["git", "-C", str(repo), "worktree", "add", "--detach", str(wt),
                            commit], capture_output=True, text=True)
        if r.returncode:
            return None
        try:
            env = dict(os.environ, PYTHONPATH=str(wt / "src"), NUMBA_CACHE_DIR=str(Path(d) / "nc"))
            out = subprocess.run([sys.executable, "-c", OLD], capture_output=True, text=True,
                                 env=env, cwd=d, timeout=900)
            if out.returncode:
                return None
            return [float(v) for v in out.stdout.split()]
        finally:
            subprocess.run(["git", "-C", str(repo), "worktree", "remove", "--force", str(wt)],
                           capture_output=True)


# ------------------------------------------------------------------ main

def main():
    print("planar-rigid, 10 s at 1 kHz, 2DOF (sec. 4.3.3); every number measured in this run\n")
    twodof.simulate(SCN, "2dof")                      # compile/load, and cache the designs
    res_min, res_med, res = timed(lambda: twodof.simulate(SCN, "2dof"), 15)
    row("twodof.simulate(\"planar-rigid\", \"2dof\")", res_min, res_med)
    # the kernel alone
    eng = twodof.sim.specialize.engine_for(PLANT.kind, False, 2)
    calls, orig = [], eng.run_serial

    def spy(*a):
        t0 = time.perf_counter()
        orig(*a)
        calls.append(time.perf_counter() - t0)
    eng.run_serial = spy
    per = []
    for _ in range(15):
        calls.clear()
        twodof.simulate(SCN, "2dof")
        per.append(sum(calls))
    eng.run_serial = orig
    k_min, k_med = min(per), float(np.median(per))
    row("  its compiled kernel alone", k_min, k_med)
    # batches, metrics only
    rng = np.random.default_rng(2026)
    keys = ("m1", "m2", "l1", "l2", "lc1", "lc2", "J1", "J2")
    for B in (1000, 4000):
        var = PLANT.with_params(**{k: PLANT.params[k] * rng.uniform(0.9, 1.1, B) for k in keys})

        def batch(v=var):
            return simulate_system(v, CTRLS, SCN.reference, duration=SCN.duration, dt=SCN.dt,
                                   events=SCN.events, metrics_only=True)
        batch()
        bmin, bmed, _ = timed(batch, 3)
        row(f"twodof batch of {B} variants, metrics only", bmin, bmed, steps=B * N)
    # flexible
    flex = load_scenario("planar-flexible")
    twodof.simulate(flex, "2dof")
    fmin, fmed, _ = timed(lambda: twodof.simulate(flex, "2dof"), 3)
    row("twodof planar-flexible, 2DOF cascade (0.1 ms steps)", fmin, fmed,
        steps=int(round(flex.duration / flex.dt)))

    # scipy, with accuracy against DOP853
    q_ref = ivp_closed_loop("DOP853", rtol=1e-12, atol=1e-12)
    err_engine = float(np.max(np.abs(res.q - q_ref)))
    smin, smed, q6 = timed(lambda: ivp_closed_loop("RK45", 1e-6, 1e-9), 3)
    err6 = float(np.max(np.abs(q6 - q_ref)))
    row("scipy solve_ivp RK45 rtol 1e-6, plain loop", smin, smed, note=f"error {err6:.1e} rad")
    tol = 1e-6
    while True:
        tol /= 10
        emin, emed, qe = timed(lambda: ivp_closed_loop("RK45", tol, tol * 1e-3), 2)
        err_e = float(np.max(np.abs(qe - q_ref)))
        if err_e <= err_engine or tol < 1e-12:
            break
    row(f"scipy solve_ivp RK45 rtol {tol:.0e} (engine's accuracy)", emin, emed,
        note=f"error {err_e:.1e} rad")

    # MuJoCo and Pinocchio
    mj = pn = None
    try:
        m, d, mj_err = mujoco_model()
        mujoco_closed_loop(m, d)
        mmin, mmed, us = timed(lambda: mujoco_closed_loop(m, d), 3)
        row("MuJoCo RK4 + mj_step, controllers in Python", mmin, mmed,
            note=f"model check: max |H_mj - H| {mj_err:.0e}")
        m2, d2, _ = mujoco_model()
        mujoco_rollout(m2, d2, us)
        rmin, rmed, _ = timed(lambda: mujoco_rollout(m2, d2, us), 5)
        row("MuJoCo rollout of those torques (open loop)", rmin, rmed)
        mj = mmin
    except ImportError:
        print("(MuJoCo not installed: pip install \".[bench]\")")
    try:
        pmin, pmed, _ = timed(pinocchio_closed_loop, 2)
        row("Pinocchio aba + RK4 loop in Python", pmin, pmed)
        pn = pmin
    except ImportError:
        print("(Pinocchio not installed: pip install \".[bench]\")")

    # the machine's limit
    hmin, hmed, _ = handwritten_kernel()
    row("hand-specialized kernel (bench/handwritten.py)", hmin, hmed)
    t_trig, t_flop = trig_and_flop_rates()
    floor = max(16 * t_trig, 250 * t_flop)
    row("floor: max(16 cos/sin, ~250 flops) per step", floor * N, floor * N,
        note=f"{t_trig * 1e9:.1f} ns/trig, {t_flop * 1e9:.2f} ns/flop; no overlap: "
             f"{(16 * t_trig + 250 * t_flop) * 1e9:.0f} ns")

    old = before_issue_10()
    if old:
        row("before (commit d11baf3): twodof.simulate", old[0], old[1])
        row("before (commit d11baf3): batch of 4000, every 10th step", old[2], old[3],
            steps=4000 * N)

    # the table
    print(f"{'':58} {'min':>10} {'median':>10} {'ns/step':>9} {'M steps/s':>10}  note")
    for what, tmin, tmed, steps, note in ROWS:
        print(f"{what:58} {tmin * 1e3:8.2f} ms {tmed * 1e3:7.2f} ms {tmin / steps * 1e9:9.0f} "
              f"{steps / tmin / 1e6:10.2f}  {note}")
    print()
    print(f"engine accuracy: max |q - DOP853| = {err_engine:.1e} rad")
    print(f"twodof.simulate / its kernel: {res_min / k_min:.2f} (min), median/min "
          f"{res_med / res_min:.2f}")
    print(f"kernel / hand-specialized: {k_min / hmin:.2f}   kernel: {k_min / N * 1e9:.0f} ns/step")
    print(f"solve_ivp at equal accuracy / twodof.simulate: {emin / res_min:.1f}x")
    if mj:
        print(f"MuJoCo Python loop / twodof.simulate: {mj / res_min:.1f}x")
    if pn:
        print(f"Pinocchio Python loop / twodof.simulate: {pn / res_min:.1f}x")
    print(f"batch of 4000: {4000 * N / ROWS[3][1] / 1e6:.1f} M robot-steps/s on "
          f"{os.cpu_count()} cores; cost per variant 1000 vs 4000: "
          f"{ROWS[2][1] / 1000 * 1e3:.3f} vs {ROWS[3][1] / 4000 * 1e3:.3f} ms")
    fl = ROWS[4]
    print(f"flexible kernel (whole run incl. overhead): {fl[1] / fl[3] * 1e9:.0f} ns/step")
    print(f"kernel / floor: {k_min / (floor * N):.2f}; hand-specialized / floor: "
          f"{hmin / (floor * N):.2f}")
    print()
    flex_ns = fl[1] / fl[3] * 1e9
    targets = [
        ("rigid kernel <= 1.5x hand-specialized", k_min / hmin, 1.5),
        ("rigid kernel <= 200 ns/step", k_min / N * 1e9, 200.0),
        ("simulate <= 2x its kernel", res_min / k_min, 2.0),
        ("simulate median <= 1.3x min", res_med / res_min, 1.3),
        ("solve_ivp at equal accuracy >= 10x simulate", -emin / res_min, -10.0),
        ("batch of 4000 >= 8 M robot-steps/s", -4000 * N / ROWS[3][1] / 1e6, -8.0),
        ("flexible <= 1500 ns/step", flex_ns, 1500.0),
    ]
    if mj:
        targets.insert(5, ("MuJoCo Python loop >= 5x simulate", -mj / res_min, -5.0))
    print("targets of issue 10:")
    for what, got, limit in targets:
        print(f"  {what:46} {abs(got):9.2f}  {'met' if got <= limit else 'MISSED'}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
