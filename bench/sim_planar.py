"""Benchmark: the simulation engine against what users of other tools would write,
all measured in this run on this machine, each row against a run of the same loop.

Scenario planar-rigid (sec. 4.3.3): the planar robot with the real parameters of
Table 4.1, 10 s at 1 kHz, an LSPB move in 2 s, a load at 4 s and 5 N m disturbances
at 6 s, the 2DOF controllers of Table 4.2. The loops (every row names its loop, and a
ratio is printed only between rows of one loop):

- A: what ``twodof.simulate("planar-rigid", "2dof")`` runs: rest start (the
  controllers hold the arm at r(0) before t = 0, output G(q0)), the analog
  controllers' state-space form integrated with the arm by RK4 at 1 ms, the load and
  disturbance events;
- Z: the same with the controllers' states at zero (start = "zero": the arm sags at
  first), the loop of the engine before issue 10;
- D: rest start, the controllers digital (Tustin at 1 ms, zero-order hold), events;
- B: loop A for 4000 (and 1000) robots with 8 parameters +-10 %, metrics only;
- F: planar-flexible's 2DOF cascade, zero start (a cascade always is), 0.1 ms steps.

Rows: twodof (``simulate``, its compiled kernel alone, a batch, the flexible robot);
scipy ``solve_ivp`` (the loop written plainly, numpy right-hand side, one call per
event segment) at rtol 1e-6 and at the rtol that matches the engine's accuracy, the
errors against DOP853 at rtol 1e-12 of the same loop; MuJoCo (``pip install
".[bench]"``: an MJCF arm whose mass matrix is checked against the planar model, RK4
at 1 ms, the digital controllers' difference equations in Python around ``mj_step``;
and ``mujoco.rollout`` of that run's torques, physics only, no ratio); Pinocchio
(``pin.aba`` in an RK4 loop in Python); the hand-specialized loop of bench/handwritten.py
(constants hoisted, states in locals, no recording, metrics or checks), with the
planar kernel's trigonometry since issue 24 (two sincos per stage) and before it
(three calls), serial and batched with ``prange``; the floor of an operation count
(8 sincos and ~250 other flops per RK4 step at this CPU's measured rates); the engine
of commit d11baf3 (before issue 10) from ``git archive``, loop Z.

Before any ratio is printed, the rows' results are compared: twodof against DOP853
(the accuracy row), the hand-specialized loops, Pinocchio, MuJoCo and the batch
against twodof's run of the same loop, each within 1e-9 rad (:func:`check`;
tests/test_bench.py runs it on a short run). Times are process CPU time (all threads
of this process: on a shared machine the load drops out) and wall time, min and
median of several rounds; ratios in CPU time first.

    python bench/sim_planar.py [--no-before]
"""

from __future__ import annotations

import argparse
import math
import os
import subprocess
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))

import twodof  # noqa: E402
import _planar2_direct  # noqa: E402
from _timing import Timing, interleaved, load_average, measure  # noqa: E402
from twodof.control.linear import joint_ss  # noqa: E402
from twodof.sim.engine import simulate_system  # noqa: E402
from twodof.sim.scenario import build_controllers, build_plant, load_scenario  # noqa: E402

SCN = load_scenario("planar-rigid")
CTRL = "2dof"
#: agreement of two runs of one loop, rad: RK4 against DOP853 at 1 ms is ~1e-10 here,
#: two runs of the same RK4 steps agree to rounding (~1e-15)
AGREE = 1e-9
#: the perturbed batch: these parameters, each uniform in +-10 %
BATCH_KEYS = ("m1", "m2", "l1", "l2", "lc1", "lc2", "J1", "J2")

LOOPS = {
    "A": "rest start, analog 2DOF (state space), load 4 s, disturbance 6 s",
    "Z": "loop A with the controllers' states at zero (start = \"zero\")",
    "D": "rest start, digital 2DOF (Tustin 1 ms, zero-order hold), load, disturbance",
    "B": "loop A for each robot of a batch (8 parameters +-10 %), metrics only",
    "F": "planar-flexible: 2DOF cascade, zero start, 0.1 ms steps, its events",
    "O": "open loop: MuJoCo's closed-loop torques replayed, no load, no disturbance",
}


class UnlikeLoops(AssertionError):
    """Two rows meant to run one loop do not give the same result."""


def start_of(scn, start):
    return replace(scn, simulation=replace(scn.simulation, start=start))


def digital(scn):
    """The scenario with its controllers sampled at every step (dt)."""
    return replace(scn, simulation=replace(scn.simulation, sample_time=scn.dt))


def nsteps(scn):
    return int(round(scn.duration / scn.dt))


# ------------------------------------------------------------------ the loop, written out

IDX = {k: i for i, k in enumerate(("m1", "m2", "l1", "l2", "lc1", "lc2", "J1", "J2", "mL",
                                   "JL", "g"))}


def planar_terms(p, q1, q2, v1, v2):
    """H11, H12, H22 and b = C q' + G of (4.1)-(4.3) with the load in H12, written out
    from the parameter mapping p (values or arrays)."""
    m1, m2, l1, l2, lc1, lc2, J1, J2, mL, JL, g = (p[k] for k in IDX)
    alpha = m2 * l1 * lc2 + mL * l1 * l2
    c2, s2 = np.cos(q2), np.sin(q2)
    h22 = m2 * lc2 ** 2 + mL * l2 ** 2 + J2 + JL
    H11 = m1 * lc1 ** 2 + m2 * (l1 ** 2 + lc2 ** 2) + mL * (l1 ** 2 + l2 ** 2) + J1 + J2 + \
        JL + 2 * alpha * c2
    H12 = h22 + alpha * c2
    g12 = g * (m2 * lc2 + mL * l2) * np.cos(q1 + q2)
    b1 = -alpha * (2 * v1 * v2 + v2 ** 2) * s2 + g * (m1 * lc1 + (m2 + mL) * l1) * \
        np.cos(q1) + g12
    b2 = alpha * v1 ** 2 * s2 + g12
    return H11, H12, h22, b1, b2


def segments(scn):
    """The run's pieces of constant parameters and disturbance: (k0, k1, params, td),
    steps k0..k1, from the scenario's load and disturbance events in time order."""
    p = dict(build_plant(scn).params)
    td = np.zeros(2)
    N, dt = nsteps(scn), scn.dt
    out, k0 = [], 0
    for ev in sorted(scn.events, key=lambda e: e.t):
        k = int(round(ev.t / dt))
        if k > k0:
            out.append((k0, k, dict(p), td.copy()))
            k0 = k
        if ev.kind == "load":
            p["mL"], p["JL"] = float(ev.values.get("mL", 0.0)), float(ev.values.get("JL", 0.0))
        elif ev.kind == "disturbance":
            td = np.broadcast_to(np.asarray(ev.values["torque"], float), (2,)).copy()
        else:
            raise ValueError(f"the written-out loop knows load and disturbance events, not "
                             f"{ev.kind!r}")
    out.append((k0, N, dict(p), td.copy()))
    return out


def joint_controllers(scn):
    return [joint_ss(c.h, c.q, c.k) for c in build_controllers(scn, CTRL)]


def rest_state(j, q0, r0, u0):
    """The controller state at rest, computed here: 0 = A x + B w and u0 = C x + D w with
    w = (r0, 0, q0, 0) (a unique solution: an integrator's state is fixed by u0). q0, r0,
    u0 scalars or arrays (B,); returns (..., m)."""
    m = j.A.shape[0]
    M = np.vstack([j.A, j.C])
    Mp = np.linalg.pinv(M)
    if np.linalg.matrix_rank(M) < m:
        raise ValueError("the controller's rest state is not unique")
    q0, r0, u0 = np.broadcast_arrays(*(np.asarray(v, float) for v in (q0, r0, u0)))
    w = np.stack([r0, np.zeros_like(r0), q0, np.zeros_like(q0)], -1)
    rhs = np.concatenate([-(w @ j.B.T), u0[..., None] - w @ j.D.T], -1)
    x = rhs @ Mp.T
    if not np.allclose(rhs, x @ M.T, rtol=1e-12, atol=1e-9 * np.abs(rhs).max()):
        raise ValueError("no controller state holds the arm at rest")
    return x


def initial_state(scn, js, start, p=None):
    """(q0, q0' = 0, controller states) of loop A or Z, computed here."""
    r0 = np.asarray(scn.reference.evaluate(np.array([0.0]))[0][0], float)
    q0 = r0 if scn.q0 is None else np.asarray(scn.q0, float)
    p = dict(build_plant(scn).params) if p is None else p
    G = planar_terms(p, q0[0], q0[1], 0.0, 0.0)[3:]
    xc = [np.zeros(j.A.shape[0]) if start == "zero" else rest_state(j, q0[i], r0[i], G[i])
          for i, j in enumerate(js)]
    return np.concatenate([q0, np.zeros(2), *xc])


# ------------------------------------------------------------------ scipy

def ivp_closed_loop(scn, method="RK45", rtol=1e-6, atol=1e-9):
    """The scenario's analog loop (its start) as a scipy user would write it: q at every
    step, shape (N + 1, 2)."""
    js = joint_controllers(scn)
    ref = scn.reference
    N = nsteps(scn)
    t_out = np.arange(N + 1) * scn.dt

    def f(t, x, p, td):
        q, qd = x[0:2], x[2:4]
        r, rd, _ = ref.evaluate(np.array([t]))
        u, dxc = np.empty(2), np.empty(4)
        for j in range(2):
            w = np.array([r[0, j], rd[0, j], q[j], qd[j]])
            xj = x[4 + 2 * j:6 + 2 * j]
            u[j] = js[j].C[0] @ xj + js[j].D[0] @ w
            dxc[2 * j:2 * j + 2] = js[j].A @ xj + js[j].B @ w
        H11, H12, h22, b1, b2 = planar_terms(p, q[0], q[1], qd[0], qd[1])
        f1, f2 = u[0] - td[0] - b1, u[1] - td[1] - b2
        det = H11 * h22 - H12 * H12
        return np.concatenate([qd, [(h22 * f1 - H12 * f2) / det, (H11 * f2 - H12 * f1) / det],
                               dxc])

    x = initial_state(scn, js, scn.simulation.start)
    qs = []
    for i, (k0, k1, p, td) in enumerate(segments(scn)):
        sol = solve_ivp(f, (k0 * scn.dt, k1 * scn.dt), x, args=(p, td), method=method,
                        rtol=rtol, atol=atol, t_eval=t_out[k0:k1 + 1])
        x = sol.y[:, -1]
        qs.append(sol.y[:2].T if i == 0 else sol.y[:2].T[1:])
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


def mujoco_model(scn):
    import mujoco
    plant = build_plant(scn)
    p = plant.params
    m = mujoco.MjModel.from_xml_string(MJCF.format(dt=scn.dt, **{k: p[k] for k in (
        "g", "m1", "m2", "l1", "lc1", "lc2", "J1", "J2")}))
    d = mujoco.MjData(m)
    # the MJCF arm is the planar model: compare mass matrices at random configurations
    err = 0.0
    for q in np.random.default_rng(0).uniform(-3, 3, (20, 2)):
        d.qpos[:] = q
        mujoco.mj_forward(m, d)
        M = np.zeros((2, 2))
        mujoco.mj_fullM(m, d, M)
        err = max(err, float(np.max(np.abs(M - plant.mass_matrix(q)))))
    return m, d, err


def mujoco_closed_loop(scn, m, d):
    """fn() -> (torques (N, 2), q at the end) of loop D: the digital controllers'
    difference equations (direct form, started at rest: past r = r0, y = q0,
    u = G(q0)) around mj_step; the load added to link 2's inertial, the disturbance as
    qfrc_applied. The controllers and the reference are made once, outside fn."""
    import mujoco
    from twodof.control.digitize import from_digital
    orig = {f: getattr(m, f).copy() for f in ("body_mass", "body_ipos", "body_inertia")}
    dig = build_controllers(digital(scn), CTRL)
    x0 = initial_state(scn, joint_controllers(scn), "rest")
    r0 = scn.reference.evaluate(np.array([0.0]))[0][0]
    segs = segments(scn)
    G = planar_terms(segs[0][2], x0[0], x0[1], 0.0, 0.0)[3:]
    N = nsteps(scn)
    r = scn.reference.evaluate(np.arange(N) * scn.dt)[0]
    l2 = build_plant(scn).params["l2"]

    def fn():
        ctrls = [from_digital(c, form="direct") for c in dig]
        for j, c in enumerate(ctrls):
            c.reset(float(x0[j]), float(r0[j]), float(G[j]))
        for f, v in orig.items():           # undo an earlier run's load
            getattr(m, f)[:] = v
        mujoco.mj_resetData(m, d)
        d.qpos[:] = x0[:2]
        us = np.empty((N, 2))
        for k0, k1, p, td in segs:
            if p["mL"] or p["JL"]:     # link 2 with the load at its end: mass, COM, inertia
                body = 2
                m2, lc2 = orig["body_mass"][body], orig["body_ipos"][body][0]
                mL, JL = p["mL"], p["JL"]
                c = (m2 * lc2 + mL * l2) / (m2 + mL)
                J = orig["body_inertia"][body][2] + m2 * (lc2 - c) ** 2 + JL + \
                    mL * (l2 - c) ** 2
                m.body_mass[body] = m2 + mL
                m.body_ipos[body][0] = c
                m.body_inertia[body][:] = J
            d.qfrc_applied[:] = -td
            for k in range(k0, k1):
                for j in range(2):
                    us[k, j] = ctrls[j].step(r[k, j], d.qpos[j])
                d.ctrl[:] = us[k]
                mujoco.mj_step(m, d)
        return us, d.qpos.copy()
    return fn


def mujoco_rollout(m, us):
    import mujoco
    from mujoco import rollout
    d = mujoco.MjData(m)
    state0 = np.zeros((1, mujoco.mj_stateSize(m, mujoco.mjtState.mjSTATE_FULLPHYSICS)))
    return rollout.rollout(m, d, state0, us[None, :, :])


def pinocchio_closed_loop(scn):
    """The scenario's analog loop with pin.aba in a Python RK4 loop (4 aba calls per step);
    q at the end."""
    import pinocchio as pin
    p = build_plant(scn).params
    model = pin.Model()
    j1 = model.addJoint(0, pin.JointModelRZ(), pin.SE3.Identity(), "q1")
    model.appendBodyToJoint(j1, pin.Inertia(p["m1"], np.array([p["lc1"], 0, 0]),
                                            np.diag([p["J1"]] * 3)), pin.SE3.Identity())
    j2 = model.addJoint(j1, pin.JointModelRZ(), pin.SE3(np.eye(3), np.array([p["l1"], 0, 0])),
                        "q2")
    link2 = pin.Inertia(p["m2"], np.array([p["lc2"], 0, 0]), np.diag([p["J2"]] * 3))
    model.appendBodyToJoint(j2, link2, pin.SE3.Identity())
    model.gravity.linear = np.array([0, -p["g"], 0])
    data = model.createData()
    js = joint_controllers(scn)
    A = [j.A for j in js]
    B = [j.B for j in js]
    C = [j.C[0] for j in js]
    D = [j.D[0] for j in js]
    dt = scn.dt
    R, Rd, _ = scn.reference.evaluate(0.5 * dt * np.arange(2 * nsteps(scn) + 1))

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

    x = initial_state(scn, js, scn.simulation.start)
    for k0, k1, ps, td in segments(scn):
        model.inertias[2] = link2 + pin.Inertia(ps["mL"], np.array([p["l2"], 0, 0]),
                                                np.diag([ps["JL"]] * 3))
        for k in range(k0, k1):
            k1_ = f(x, 2 * k, td)
            k2 = f(x + 0.5 * dt * k1_, 2 * k + 1, td)
            k3 = f(x + 0.5 * dt * k2, 2 * k + 1, td)
            k4 = f(x + dt * k3, 2 * k + 2, td)
            x = x + dt / 6 * (k1_ + 2 * k2 + 2 * k3 + k4)
    return x[:2]


# ------------------------------------------------------------------ the machine's limit

def hand_setup(scn):
    import handwritten as hw
    js = joint_controllers(scn)
    R = scn.reference.evaluate(0.5 * scn.dt * np.arange(2 * nsteps(scn) + 1))[0]
    segs = [(k0, k1, np.array([p[k] for k in IDX], float), td) for k0, k1, p, td in
            segments(scn)]
    return hw, js, hw.controller_rows(js), np.ascontiguousarray(R), segs


def hand_loop(scn, direct=False):
    """fn() -> q at the end, of loop A by bench/handwritten.py (one call per segment)."""
    hw, js, rows, R, segs = hand_setup(scn)
    run = hw.run_direct if direct else hw.run
    x0 = initial_state(scn, js, scn.simulation.start)

    def fn():
        x = x0
        for k0, k1, p, td in segs:
            x = run(p, rows, R, k0, scn.dt, k1 - k0, x, td)
        return x[:2]
    fn()
    return fn


def batch_params(plant, B, seed=2026):
    rng = np.random.default_rng(seed)
    return {k: plant.params[k] * rng.uniform(0.9, 1.1, B) for k in BATCH_KEYS}


def hand_batch(scn, params, direct=False):
    """fn() -> q (B, 2) at the end, of loop A for every robot of the batch `params`, by
    bench/handwritten.py's prange loop."""
    hw, js, rows, R, segs = hand_setup(scn)
    run = hw.run_batch_direct if direct else hw.run_batch
    B = len(next(iter(params.values())))
    P0 = [np.tile(p, (B, 1)) for _, _, p, _ in segs]
    for P in P0:
        for k, v in params.items():
            P[:, IDX[k]] = v
    r0 = scn.reference.evaluate(np.array([0.0]))[0][0]
    q0 = r0 if scn.q0 is None else np.asarray(scn.q0, float)
    pb = {k: P0[0][:, i] for k, i in IDX.items()}
    G = planar_terms(pb, q0[0], q0[1], 0.0, 0.0)[3:]
    X0 = np.zeros((B, 8))
    X0[:, :2] = q0
    if scn.simulation.start == "rest":
        for j in range(2):
            X0[:, 4 + 2 * j:6 + 2 * j] = rest_state(js[j], q0[j], r0[j], G[j])
    P0 = [np.ascontiguousarray(P) for P in P0]

    def fn():
        X = X0.copy()
        for (k0, k1, _, td), P in zip(segs, P0):
            run(P, rows, R, k0, scn.dt, k1 - k0, X, td)
        return X[:, :2]
    fn()
    return fn


def rates():
    """Seconds per cos, per sin and cos of one angle (one fused sincos), per flop."""
    from numba import njit

    @njit(cache=True)
    def cos_only(a):
        s = 0.0
        for i in range(a.size):          # independent calls: the throughput, not latency
            s += math.cos(a[i])
        return s

    @njit(cache=True)
    def sincos(a):
        s = 0.0
        for i in range(a.size):
            s += math.cos(a[i]) + 0.5 * math.sin(a[i])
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
    cos_only(x[:10])
    sincos(x[:10])
    flops(x[:16], x[:16])
    t_cos = measure(lambda: cos_only(x), 5).cpu_min / x.size
    t_sc = measure(lambda: sincos(x), 5).cpu_min / x.size
    y = x[:1024].copy()                  # in L1: the rate of the arithmetic, not of memory
    t_flop = measure(lambda: [flops(y, y) for _ in range(1000)], 5).cpu_min / \
        (2 * y.size * 1000)
    return t_cos, t_sc, t_flop


# ------------------------------------------------------------------ the engine before issue 10

OLD = r"""
import time, numpy as np, twodof
from twodof.sim.scenario import load_scenario
scn = load_scenario("planar-rigid")
twodof.simulate(scn, "2dof")
cpu, wall = [], []
for i in range(7):
    c0, t0 = time.process_time(), time.perf_counter()
    res = twodof.simulate(scn, "2dof")
    wall.append(time.perf_counter() - t0); cpu.append(time.process_time() - c0)
print(min(cpu), float(np.median(cpu)), min(wall), float(np.median(wall)),
      *res.q[-1].tolist())
"""


def before_issue_10(commit="d11baf3"):
    """(Timing, q at the end) of twodof.simulate by the engine of `commit` (zero start,
    its only one), exported with git archive into a temporary directory (None without
    git history)."""
    repo = HERE.parent
    with tempfile.TemporaryDirectory() as d:
        arch = subprocess.run(["git", "-C", str(repo), "archive", commit, "src"],
                              capture_output=True)
        if arch.returncode:
            return None
        subprocess.run(["tar", "-x", "-C", d], input=arch.stdout, check=True)
        env = dict(os.environ, PYTHONPATH=str(Path(d) / "src"),
                   NUMBA_CACHE_DIR=str(Path(d) / "nc"), TWODOF_CACHE_DIR=str(Path(d) / "tc"))
        out = subprocess.run([sys.executable, "-c", OLD], capture_output=True, text=True,
                             env=env, cwd=d, timeout=1800)
        if out.returncode:
            return None
        v = [float(s) for s in out.stdout.split()]
        return Timing(*v[:4]), np.array(v[4:6])


class KernelSpy:
    """The time an engine spends in its compiled kernel (run_serial) per wrapped call."""

    def __init__(self, eng):
        self.eng, self.orig, self.per = eng, eng.run_serial, []

        def spy(*a):
            c0, w0 = time.process_time(), time.perf_counter()
            self.orig(*a)
            self.per[-1][0] += time.process_time() - c0
            self.per[-1][1] += time.perf_counter() - w0
        eng.run_serial = spy

    def wrap(self, fn):
        def call():
            self.per.append([0.0, 0.0])
            return fn()
        return call

    def restore(self):
        self.eng.run_serial = self.orig

    def timing(self) -> Timing:
        a = np.array(self.per[1:])              # the first call: the warm-up
        return Timing(a[:, 0].min(), float(np.median(a[:, 0])), a[:, 1].min(),
                      float(np.median(a[:, 1])))


# ------------------------------------------------------------------ like for like

def engine_q(scn, **kw):
    return twodof.simulate(scn, CTRL, **kw).q


def runs(scn, batch=64):
    """Every loop of the bench run once on `scn` (no timing): the results :func:`check`
    compares. MuJoCo and Pinocchio are left out when not installed."""
    plant = build_plant(scn)
    ctrls = build_controllers(scn, CTRL)
    direct = simulate_system(_planar2_direct.direct(plant), ctrls, scn.reference,
                             duration=scn.duration, dt=scn.dt, events=scn.events, q0=scn.q0,
                             torque_limit=scn.torque_limit, start=scn.simulation.start)
    out = {"engine": engine_q(scn), "engine_direct": direct.q,
           "dop853": ivp_closed_loop(scn, "DOP853", 1e-12, 1e-12),
           "hand": hand_loop(scn)(), "hand_direct": hand_loop(scn, direct=True)(),
           "engine_digital": engine_q(digital(scn))}
    params = batch_params(plant, batch)
    out["engine_batch"] = twodof.simulate(scn, CTRL, params=params).q[:, -1]
    out["hand_batch"] = hand_batch(scn, params)()
    try:
        out["pinocchio"] = pinocchio_closed_loop(scn)
    except ImportError:
        pass
    try:
        m, d, _ = mujoco_model(scn)
        out["mujoco"] = mujoco_closed_loop(scn, m, d)()[1]
    except ImportError:
        pass
    return out


#: (what, result, twodof's result of the same loop); "engine" is a trajectory (N + 1, 2)
PAIRS = [("twodof vs solve_ivp DOP853 rtol 1e-12, every step (A)", "dop853", "engine"),
         ("twodof vs twodof with the direct trig, every step (A)", "engine_direct", "engine"),
         ("twodof vs hand-specialized, sincos pairs, q(end) (A)", "hand", "engine"),
         ("twodof vs hand-specialized, direct trig, q(end) (A)", "hand_direct", "engine"),
         ("twodof vs Pinocchio aba + RK4, q(end) (A)", "pinocchio", "engine"),
         ("twodof batch vs hand-specialized batch, q(end) (B)", "hand_batch", "engine_batch"),
         ("twodof digital vs MuJoCo, q(end) (D)", "mujoco", "engine_digital")]


def agreement(res, tol=AGREE):
    """[(what, max |difference| rad, ok)] of every pair of rows that run one loop."""
    rows = []
    for what, a, b in PAIRS:
        if a not in res:
            continue
        x, y = np.asarray(res[a]), np.asarray(res[b])
        if x.ndim == 1 and y.ndim == 2:      # a final state against a trajectory
            y = y[-1]
        if x.shape != y.shape:
            raise UnlikeLoops(f"{what}: results of shapes {x.shape} and {y.shape}")
        err = float(np.max(np.abs(x - y)))
        rows.append((what, err, bool(err <= tol)))
    return rows


def check(res, tol=AGREE):
    """:func:`agreement`, raising UnlikeLoops if a pair differs by more than `tol`."""
    rows = agreement(res, tol)
    bad = [r for r in rows if not r[2]]
    if bad:
        raise UnlikeLoops("; ".join(f"{w}: {e:.1e} rad > {tol:g}" for w, e, _ in bad))
    return rows


# ------------------------------------------------------------------ main

def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-before", action="store_true",
                    help="skip the engine of commit d11baf3 (it compiles for a minute)")
    args = ap.parse_args(argv)
    print("planar-rigid, 10 s at 1 kHz, 2DOF (sec. 4.3.3); every number measured in this run; "
          f"load average {load_average()}\n")
    print("loops:")
    for k, v in LOOPS.items():
        print(f"  {k}: {v}")
    print()
    N = nsteps(SCN)
    plant = build_plant(SCN)
    rows = {}

    def row(key, what, loop, t, steps=N, base=None, note=""):
        rows[key] = dict(what=what, loop=loop, t=t, steps=steps, base=base, note=note)

    # ---- twodof, loop A: simulate, its kernel, the hand-specialized loop, in turn
    ctrls = build_controllers(SCN, CTRL)
    opts = dict(duration=SCN.duration, dt=SCN.dt, events=SCN.events, q0=SCN.q0,
                torque_limit=SCN.torque_limit, start=SCN.simulation.start)
    pd = _planar2_direct.direct(plant)
    spies = {}
    for key, robot in (("kernel", plant), ("kernel_direct", pd)):
        spies[key] = KernelSpy(twodof.sim.specialize.engine_for(robot.kind, False, 2))
    fns = {"sim": spies["kernel"].wrap(lambda: twodof.simulate(SCN, CTRL)),
           "sim_direct": spies["kernel_direct"].wrap(
               lambda: simulate_system(pd, ctrls, SCN.reference, **opts)),
           "hand": hand_loop(SCN), "hand_direct": hand_loop(SCN, direct=True)}
    for f in fns.values():
        f()
    try:
        t = interleaved(fns, 21)
    finally:
        for sp in spies.values():
            sp.restore()
    row("sim", 'twodof.simulate("planar-rigid", "2dof")', "A", t["sim"])
    row("kernel", "  its compiled kernel alone", "A", spies["kernel"].timing())
    row("kernel_direct", "  the kernel with the direct trig (before issue 24)", "A",
        spies["kernel_direct"].timing())
    row("hand", "hand-specialized loop, sincos pairs (the kernel's trig)", "A", t["hand"])
    row("hand_direct", "hand-specialized loop, direct trig (before issue 24)", "A",
        t["hand_direct"])
    zero = start_of(SCN, "zero")
    twodof.simulate(zero, CTRL)
    row("sim_zero", 'twodof.simulate, start = "zero"', "Z",
        measure(lambda: twodof.simulate(zero, CTRL), 15))
    dig = digital(SCN)
    twodof.simulate(dig, CTRL)
    row("sim_dig", "twodof.simulate, controllers digital (Tustin 1 ms)", "D",
        measure(lambda: twodof.simulate(dig, CTRL), 15))
    res = {"engine": t["sim"].out.q, "engine_direct": t["sim_direct"].out.q,
           "hand": t["hand"].out, "hand_direct": t["hand_direct"].out}

    # ---- batches, metrics only, in turn with the hand-specialized batch
    bp = batch_params(plant, 1000)
    twodof.simulate(SCN, CTRL, params=bp, metrics_only=True)
    row("batch1000", "twodof batch of 1000 robots, metrics only", "B",
        measure(lambda: twodof.simulate(SCN, CTRL, params=bp, metrics_only=True), 3),
        steps=1000 * N)
    params = batch_params(plant, 4000)
    pdb = pd.with_params(**params)
    fns = {"batch4000": lambda: twodof.simulate(SCN, CTRL, params=params, metrics_only=True),
           "batch_direct": lambda: simulate_system(pdb, ctrls, SCN.reference, **opts,
                                                   metrics_only=True),
           "hbatch": hand_batch(SCN, params), "hbatch_direct": hand_batch(SCN, params,
                                                                          direct=True)}
    for f in fns.values():
        f()
    t = interleaved(fns, 3)
    row("batch4000", "twodof batch of 4000 robots, metrics only", "B", t["batch4000"],
        steps=4000 * N)
    row("batch_direct", "  the same with the direct trig (before issue 24)", "B",
        t["batch_direct"], steps=4000 * N)
    row("hbatch", "hand-specialized batch of 4000 (prange), sincos pairs", "B", t["hbatch"],
        steps=4000 * N)
    row("hbatch_direct", "hand-specialized batch of 4000 (prange), direct trig", "B",
        t["hbatch_direct"], steps=4000 * N)

    # ---- flexible
    flex = load_scenario("planar-flexible")
    twodof.simulate(flex, CTRL)
    row("flex", "twodof planar-flexible, 2DOF cascade", "F",
        measure(lambda: twodof.simulate(flex, CTRL), 3), steps=nsteps(flex))

    # ---- scipy, the accuracy row on loop A
    res["dop853"] = ivp_closed_loop(SCN, "DOP853", 1e-12, 1e-12)
    err_engine = float(np.max(np.abs(res["engine"] - res["dop853"])))
    s6 = measure(lambda: ivp_closed_loop(SCN, "RK45", 1e-6, 1e-9), 3)
    row("ivp6", "scipy solve_ivp RK45 rtol 1e-6, plain loop", "A", s6, base="sim",
        note=f"error {np.max(np.abs(s6.out - res['dop853'])):.1e} rad")
    tol = 1e-6
    while True:
        tol /= 10
        se = measure(lambda tol=tol: ivp_closed_loop(SCN, "RK45", tol, tol * 1e-3), 2)
        err_e = float(np.max(np.abs(se.out - res["dop853"])))
        if err_e <= err_engine or tol < 1e-12:
            break
    row("ivpeq", f"scipy solve_ivp RK45 rtol {tol:.0e} (engine's accuracy)", "A", se,
        base="sim", note=f"error {err_e:.1e} rad")

    # ---- MuJoCo and Pinocchio
    try:
        m, d, mj_err = mujoco_model(SCN)
        mj = mujoco_closed_loop(SCN, m, d)
        mj()
        mt = measure(mj, 3)
        row("mujoco", "MuJoCo RK4 mj_step, digital controllers in Python", "D", mt,
            base="sim_dig", note=f"model: max |H_mj - H| {mj_err:.0e}")
        res["mujoco"] = mt.out[1]
        m2, _, _ = mujoco_model(SCN)
        mujoco_rollout(m2, mt.out[0])
        row("rollout", "MuJoCo rollout of those torques (physics only)", "O",
            measure(lambda: mujoco_rollout(m2, mt.out[0]), 5))
    except ImportError:
        print("(MuJoCo not installed: pip install \".[bench]\")")
    try:
        pt = measure(lambda: pinocchio_closed_loop(SCN), 2)
        row("pin", "Pinocchio aba + RK4 loop in Python", "A", pt, base="sim")
        res["pinocchio"] = pt.out
    except ImportError:
        print("(Pinocchio not installed: pip install \".[bench]\")")

    # ---- the floor, the engine before issue 10
    t_cos, t_sc, t_flop = rates()
    floor = max(8 * t_sc, 250 * t_flop)
    row("floor", "floor: max(8 sincos, ~250 flops) per step", "A",
        Timing(floor * N, floor * N, math.nan, math.nan),
        note=f"{t_sc * 1e9:.1f} ns/sincos, {t_cos * 1e9:.1f} ns/cos, {t_flop * 1e9:.2f} "
             f"ns/flop; no overlap {(8 * t_sc + 250 * t_flop) * 1e9:.0f} ns")
    old = None if args.no_before else before_issue_10()
    if old:
        row("before", "before (commit d11baf3): twodof.simulate", "Z", old[0], base="sim_zero")

    # ---- like for like, before any ratio
    res["engine_digital"] = rows["sim_dig"]["t"].out.q
    small = batch_params(plant, 64)
    res["engine_batch"] = twodof.simulate(SCN, CTRL, params=small).q[:, -1]
    res["hand_batch"] = hand_batch(SCN, small)()
    print(f"like for like (each pair within {AGREE:g} rad, else no ratio is printed):")
    agree = agreement(res)
    for what, e, ok in agree:
        print(f"  {what:58} {e:9.1e} rad  {'ok' if ok else 'UNLIKE'}")
    if not all(ok for _, _, ok in agree) or len(agree) < 4:
        print("UNLIKE LOOPS: the rows above do not run the same loop; no ratio printed")
        return 1
    if old:
        e = float(np.max(np.abs(old[1] - rows["sim_zero"]["t"].out.q[-1])))
        print(f"  {'before (d11baf3) vs twodof, zero start, q(end) (Z)':58} {e:9.1e} rad  "
              f"{'ok' if e <= AGREE else 'UNLIKE (its ratio is left out)'}")
        if e > AGREE:
            del rows["before"]
    print()

    # ---- the table, CPU time first
    print(f"{'':56} {'loop':4} {'CPU min':>9} {'CPU med':>9} {'wall min':>9} {'wall med':>9} "
          f"{'ns/step':>8} {'vs twodof':>14}  note")
    print(f"{'':56} {'':4} {'ms':>9} {'ms':>9} {'ms':>9} {'ms':>9} {'CPU':>8} "
          f"{'CPU (wall)':>14}")
    print(f"{'':56} {'':4} (vs twodof: against twodof.simulate of the row's loop)")
    for key, r in rows.items():
        t = r["t"]
        base = rows.get(r["base"]) if r["base"] else None
        vs = ""
        if base is not None:
            assert base["loop"] == r["loop"], (key, r["base"])
            vs = f"{t.cpu_min / base['t'].cpu_min:.1f}x ({t.wall_min / base['t'].wall_min:.1f}x)"
        wall = "" if math.isnan(t.wall_min) else f"{t.wall_min * 1e3:9.2f} {t.wall_med * 1e3:9.2f}"
        print(f"{r['what']:56} {r['loop']:4} {t.cpu_min * 1e3:9.2f} {t.cpu_med * 1e3:9.2f} "
              f"{wall:19} {t.cpu_min / r['steps'] * 1e9:8.0f}  {vs}  {r['note']}")
    print()
    T = {k: r["t"] for k, r in rows.items()}
    cpu = {k: t.cpu_min for k, t in T.items()}
    wall = {k: t.wall_min for k, t in T.items()}

    def ratio(a, b):
        return f"{cpu[a] / cpu[b]:.2f}x CPU ({wall[a] / wall[b]:.2f}x wall)"
    print(f"engine accuracy (A): max |q - DOP853| = {err_engine:.1e} rad; scipy at that "
          f"accuracy: rtol {tol:.0e}, {err_e:.1e} rad")
    print(f"twodof.simulate / its kernel (A): {ratio('sim', 'kernel')}; median/min "
          f"{T['sim'].cpu_med / cpu['sim']:.2f} CPU ({T['sim'].wall_med / wall['sim']:.2f} "
          "wall)")
    print(f"kernel / hand-specialized (A), each with its trig: sincos pairs "
          f"{ratio('kernel', 'hand')}; direct {ratio('kernel_direct', 'hand_direct')}")
    print(f"the trig change (issue 24), direct / sincos pairs: kernel "
          f"{ratio('kernel_direct', 'kernel')}; hand-specialized {ratio('hand_direct', 'hand')}; "
          f"batch {ratio('batch_direct', 'batch4000')}; hand batch "
          f"{ratio('hbatch_direct', 'hbatch')}")
    print(f"batch of 4000 / hand-specialized batch (B, per robot-step): "
          f"{ratio('batch4000', 'hbatch')}; per robot-step {cpu['batch4000'] / (4000 * N) * 1e9:.0f}"
          f" vs {cpu['hbatch'] / (4000 * N) * 1e9:.0f} ns CPU")
    print(f"solve_ivp at equal accuracy / twodof.simulate (A): {ratio('ivpeq', 'sim')}")
    if "mujoco" in rows:
        print(f"MuJoCo Python loop / twodof.simulate digital (D): {ratio('mujoco', 'sim_dig')}")
    if "pin" in rows:
        print(f"Pinocchio Python loop / twodof.simulate (A): {ratio('pin', 'sim')}")
    cores = os.cpu_count()
    print(f"batch of 4000: {4000 * N / wall['batch4000'] / 1e6:.1f} M robot-steps/s (wall) on "
          f"{cores} cores; CPU per robot 1000 vs 4000: {cpu['batch1000'] / 1000 * 1e3:.3f} vs "
          f"{cpu['batch4000'] / 4000 * 1e3:.3f} ms")
    print(f"kernel / floor: {cpu['kernel'] / cpu['floor']:.2f}; hand-specialized / floor: "
          f"{cpu['hand'] / cpu['floor']:.2f}")
    print()

    def report(title, targets):
        print(title)
        for what, got, limit in targets:
            print(f"  {what:52} {abs(got):9.2f}  {'met' if got <= limit else 'MISSED'}")
    report("targets of issue 24 (CPU time):", [
        ("item 1: simulate <= 1.5x its kernel (default start)", cpu["sim"] / cpu["kernel"], 1.5),
        ("item 1: simulate median <= 1.2x min", T["sim"].cpu_med / cpu["sim"], 1.2),
        ("item 2: kernel <= 1.15x hand-specialized", cpu["kernel"] / cpu["hand"], 1.15),
        ("item 2: batch per robot-step <= 1.3x hand batch", cpu["batch4000"] / cpu["hbatch"],
         1.3),
    ])
    flex_ns = cpu["flex"] / rows["flex"]["steps"] * 1e9
    t10 = [("rigid kernel <= 1.5x hand-specialized", cpu["kernel"] / cpu["hand"], 1.5),
           ("rigid kernel <= 200 ns/step", cpu["kernel"] / N * 1e9, 200.0),
           ("simulate <= 2x its kernel", cpu["sim"] / cpu["kernel"], 2.0),
           ("simulate median <= 1.3x min", T["sim"].cpu_med / cpu["sim"], 1.3),
           ("solve_ivp at equal accuracy >= 10x simulate", -cpu["ivpeq"] / cpu["sim"], -10.0),
           ("batch of 4000 >= 8 M robot-steps/s (wall)", -4000 * N / wall["batch4000"] / 1e6,
            -8.0),
           ("flexible <= 1500 ns/step", flex_ns, 1500.0)]
    if "mujoco" in rows:
        t10.insert(5, ("MuJoCo Python loop >= 5x simulate (D)", -cpu["mujoco"] / cpu["sim_dig"],
                       -5.0))
    report("targets of issue 10 (CPU time, but the batch's rate):", t10)
    print(f"\nload average at the end: {load_average()}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
