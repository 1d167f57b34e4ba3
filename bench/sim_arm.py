"""Benchmark: a 6-joint arm from its URDF, closed loop, against what users of Pinocchio and
MuJoCo would write, all measured in this run on this machine.

Scenario ur5-pick: the UR5 of example-robot-data with its links 5-10 % off the URDF, a
move in 2 s, a 2 kg payload at the flange at 5 s, disturbances at 7.5 s, one 2DOF
controller per joint; 10 s at 1 kHz (10,000 RK4 steps). Rows:

- twodof: ``twodof.simulate("ur5-pick", "2dof")`` (design cached, as in any second call);
  the same with the controllers digital (Tustin at 1 ms); a batch of 1000 arms with random
  link masses (+-10 %), metrics only;
- Pinocchio: the analog loop with ``pin.aba`` in a Python RK4 loop (controller states
  integrated with the arm), the URDF loaded by Pinocchio and its inertias scaled;
- MuJoCo: the URDF loaded by MuJoCo (meshes, joint damping and limits stripped), RK4 at
  1 ms, the digital controllers' difference equations in a Python loop around
  ``mj_step`` (controllers sampled, so compared with twodof's digital run);
- ``joint_models`` of the 7-joint Panda (the search over its joint limits).

Each baseline's final joint positions are compared with twodof's run of the same
loop (within 1e-9 rad, else no ratio is printed). Process CPU time and wall time, min
and median of several rounds; ratios in CPU time first.

    pip install ".[bench]"; python bench/sim_arm.py
"""

from __future__ import annotations

import os
import sys
from dataclasses import replace

import numpy as np

import twodof
from twodof import robots
from twodof.control.linear import joint_ss
from twodof.linearize import joint_models
from twodof.robots.urdf import shipped_path

from _timing import load_average, measure  # bench/ is the script's directory, on sys.path
from twodof.sim.scenario import build_controllers, build_plant, load_scenario

SCN = load_scenario("ur5-pick")
DIG = replace(SCN, simulation=replace(SCN.simulation, sample_time=1e-3))
PLANT = build_plant(SCN)
N = int(round(SCN.duration / SCN.dt))
SCALE = np.array(SCN.robot.mass_scale)
LOAD = next(e for e in SCN.events if e.kind == "load")
DIST = next(e for e in SCN.events if e.kind == "disturbance")
K_LOAD, K_DIST = int(round(LOAD.t / SCN.dt)), int(round(DIST.t / SCN.dt))
ROWS = []


def row(what, t, steps=N, note="", loop="A", base=None):
    """A table row: `t` a Timing; `base` the Timing of twodof's run of the same loop."""
    ROWS.append((what, t, steps, note, loop, base))


# ------------------------------------------------------------------ Pinocchio

def pinocchio_model():
    import pinocchio as pin
    model = pin.buildModelFromUrdf(str(shipped_path("ur5")))
    for i in range(1, model.njoints):       # the real arm: each link's mass and inertia scaled
        I = model.inertias[i]
        model.inertias[i] = pin.Inertia(I.mass * SCALE[i - 1], I.lever, I.inertia * SCALE[i - 1])
    return model


def pinocchio_closed_loop():
    """The analog 2DOF loop with pin.aba in a Python RK4 loop (4 aba calls per step)."""
    import pinocchio as pin
    model = pinocchio_model()
    data = model.createData()
    n = model.nv
    js = [joint_ss(c.h, c.q, c.k) for c in build_controllers(SCN, "2dof")]
    off = np.cumsum([0] + [j.order for j in js])
    dt = SCN.dt
    R, Rd, _ = SCN.reference.evaluate(0.5 * dt * np.arange(2 * N + 1))

    def f(x, ri, td):
        q, v = x[:n], x[n:2 * n]
        u = np.empty(n)
        dx = np.empty_like(x)
        for j in range(n):
            w = np.array([R[ri, j], Rd[ri, j], q[j], v[j]])
            xj = x[2 * n + off[j]:2 * n + off[j + 1]]
            u[j] = js[j].C[0] @ xj + js[j].D[0] @ w
            dx[2 * n + off[j]:2 * n + off[j + 1]] = js[j].A @ xj + js[j].B @ w
        dx[:n] = v
        dx[n:2 * n] = pin.aba(model, data, q, v, u - td)
        return dx

    x = np.zeros(2 * n + off[-1])
    x[:n] = SCN.q0
    # the rest start of twodof (controllers holding the arm at q0): the same states
    from twodof.sim.bank import control_for, rest_states
    ctrl, _ = control_for(PLANT, build_controllers(SCN, "2dof"), np.ones(n, bool),
                          np.full(n, np.inf), dt, RuntimeError)
    x[2 * n:] = rest_states(ctrl, SCN.q0[None], PLANT.gravity(SCN.q0)[None])[0]
    td = np.zeros(n)
    pL = np.array([PLANT.params["pLx"], PLANT.params["pLy"], PLANT.params["pLz"]])
    for k in range(N):
        if k == K_LOAD:
            model.inertias[n] = model.inertias[n] + pin.Inertia(
                LOAD.values["mL"], pL, np.eye(3) * LOAD.values["JL"])
        if k == K_DIST:
            td = np.asarray(DIST.values["torque"], float)
        k1 = f(x, 2 * k, td)
        k2 = f(x + 0.5 * dt * k1, 2 * k + 1, td)
        k3 = f(x + 0.5 * dt * k2, 2 * k + 1, td)
        k4 = f(x + dt * k3, 2 * k + 2, td)
        x = x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    return x[:n]


# ------------------------------------------------------------------ MuJoCo

def mujoco_model():
    import mujoco

    from twodof.robots.urdf import mujoco_model as load
    m = load("ur5", dt=SCN.dt, g=PLANT.params["g"])
    for i in range(1, m.nbody):             # moving bodies, in joint order
        m.body_mass[i] *= SCALE[i - 1]
        m.body_inertia[i] *= SCALE[i - 1]
    return m, mujoco.MjData(m)


def _add_payload(mujoco, m, body, mL, JL, pL):
    """The payload (mass mL at pL, isotropic JL) merged into a body: new centre of mass,
    the full inertia about it, back to MuJoCo's principal axes."""
    m0, c0 = m.body_mass[body], m.body_ipos[body].copy()
    Rq = np.zeros(9)
    mujoco.mju_quat2Mat(Rq, m.body_iquat[body])
    Rm = Rq.reshape(3, 3)
    I0 = Rm @ np.diag(m.body_inertia[body]) @ Rm.T
    mt = m0 + mL
    c = (m0 * c0 + mL * pL) / mt
    shift = lambda mass, d: mass * (d @ d * np.eye(3) - np.outer(d, d))      # noqa: E731
    I = I0 + shift(m0, c0 - c) + JL * np.eye(3) + shift(mL, pL - c)
    ev, V = np.linalg.eigh(I)
    if np.linalg.det(V) < 0:
        V[:, 0] = -V[:, 0]
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, V.ravel())
    m.body_mass[body], m.body_ipos[body], m.body_inertia[body] = mt, c, ev
    m.body_iquat[body] = q


def mujoco_closed_loop():
    import mujoco
    from twodof.control.digitize import from_digital
    m, d = mujoco_model()
    n = m.nv
    digital = [from_digital(c, form="direct") for c in build_controllers(DIG, "2dof")]
    hold = PLANT.gravity(SCN.q0)
    for j, c in enumerate(digital):
        c.reset(float(SCN.q0[j]), float(SCN.q0[j]), float(hold[j]))
    d.qpos[:] = SCN.q0
    r = SCN.reference.evaluate(np.arange(N) * SCN.dt)[0]
    pL = np.array([PLANT.params["pLx"], PLANT.params["pLy"], PLANT.params["pLz"]])
    td = np.asarray(DIST.values["torque"], float)
    u = np.empty(n)
    for k in range(N):
        if k == K_LOAD:
            _add_payload(mujoco, m, n, LOAD.values["mL"], LOAD.values["JL"], pL)
        for j in range(n):
            u[j] = digital[j].step(r[k, j], d.qpos[j])
        d.qfrc_applied[:] = u - td if k >= K_DIST else u       # H q'' + b + Td = u
        mujoco.mj_step(m, d)
    return d.qpos.copy()


# ------------------------------------------------------------------ run

LOOPS = {"A": "rest start (the controllers hold the arm at q0), analog 2DOF, payload 5 s, "
              "disturbance 7.5 s",
         "D": "loop A with the controllers digital (Tustin, 1 ms, zero-order hold)",
         "B": "loop A for each arm of a batch (link masses and inertias +-10 %), metrics only"}
#: two runs of one loop agree to this (rad) at 10 s, else no ratio is printed
AGREE = 1e-9


def main() -> int:
    print("ur5-pick, 10 s at 1 kHz, 2DOF per joint (6 joints); every number measured in this "
          f"run; load average {load_average()}\nloops:")
    for k, v in LOOPS.items():
        print(f"  {k}: {v}")
    twodof.simulate(SCN, "2dof")
    t_an = measure(lambda: twodof.simulate(SCN, "2dof"), 7)
    row('twodof.simulate("ur5-pick", "2dof")', t_an, loop="A")
    q_an = t_an.out.q[-1]
    twodof.simulate(DIG, "2dof")
    t_dig = measure(lambda: twodof.simulate(DIG, "2dof"), 7)
    row("  the same, controllers digital (Tustin, 1 ms)", t_dig, loop="D")
    q_dig = t_dig.out.q[-1]
    rng = np.random.default_rng(0)
    B = 1000
    s = rng.uniform(0.9, 1.1, (B, PLANT.n))
    params = {}
    for i in range(1, PLANT.n + 1):
        for k in [f"m{i}"] + [f"I{i}{a}" for a in ("xx", "xy", "xz", "yy", "yz", "zz")]:
            params[k] = PLANT.params[k] * s[:, i - 1]
    twodof.simulate(SCN, "2dof", params={k: v[:8] for k, v in params.items()}, metrics_only=True)
    t_b = measure(lambda: twodof.simulate(SCN, "2dof", params=params, metrics_only=True), 3)
    row(f"twodof batch of {B} arms (masses +-10 %), metrics only", t_b, steps=B * N, loop="B")

    pn = mj = None
    agree = []
    try:
        pn = measure(pinocchio_closed_loop, 3)
        e = float(np.abs(pn.out - q_an).max())
        agree.append(("Pinocchio vs twodof, q at 10 s (A)", e))
        row("Pinocchio aba + RK4 loop in Python (analog)", pn, loop="A", base=t_an,
            note=f"|q - twodof| at 10 s {e:.1e} rad")
    except ImportError:
        print("(Pinocchio not installed: pip install \".[bench]\")")
    try:
        mj = measure(mujoco_closed_loop, 3)
        e = float(np.abs(mj.out - q_dig).max())
        agree.append(("MuJoCo vs twodof digital, q at 10 s (D)", e))
        row("MuJoCo RK4 mj_step, digital controllers in Python", mj, loop="D", base=t_dig,
            note=f"|q - twodof digital| at 10 s {e:.1e} rad")
    except ImportError:
        print("(MuJoCo not installed: pip install \".[bench]\")")
    panda = robots.load("panda")
    panda.terms(np.zeros(7))
    jm = measure(lambda: joint_models(panda), 3)

    print(f"\nlike for like (each pair within {AGREE:g} rad, else no ratio is printed):")
    for what, e in agree:
        print(f"  {what:50} {e:9.1e} rad  {'ok' if e <= AGREE else 'UNLIKE'}")
    if any(e > AGREE for _, e in agree):
        print("UNLIKE LOOPS: no ratio printed")
        return 1
    print(f"\n{'':58} {'loop':4} {'CPU min':>9} {'CPU med':>9} {'wall min':>9} "
          f"{'wall med':>9} {'us/step':>8} {'vs twodof':>14}  note")
    print(f"{'':58} {'':4} {'ms':>9} {'ms':>9} {'ms':>9} {'ms':>9} {'CPU':>8} "
          f"{'CPU (wall)':>14}")
    for what, t, steps, note, loop, base in ROWS:
        vs = "" if base is None else \
            f"{t.cpu_min / base.cpu_min:.1f}x ({t.wall_min / base.wall_min:.1f}x)"
        print(f"{what:58} {loop:4} {t.cpu_min * 1e3:9.1f} {t.cpu_med * 1e3:9.1f} "
              f"{t.wall_min * 1e3:9.1f} {t.wall_med * 1e3:9.1f} {t.cpu_min / steps * 1e6:8.2f} "
              f"{vs:>14}  {note}")
    print(f"\njoint_models of the 7-joint Panda: {jm.cpu_min:.2f} s CPU min, {jm.wall_min:.2f} s "
          f"wall min, {jm.wall_med:.2f} s wall median")
    cores = os.cpu_count() or 1
    print(f"batch: {B * N / t_b.wall_min / 1e6:.2f} M robot-steps/s (wall) on {cores} cores, "
          f"{t_b.cpu_min / (B * N) * 1e6:.2f} us CPU per robot-step")
    print("\ntargets of issue 11 (CPU time):")
    checks = [("joint_models of the 7-joint arm < 30 s", jm.cpu_min, 30.0, "<")]
    if pn:
        checks.append(("single run >= 20x the Pinocchio Python loop", pn.cpu_min / t_an.cpu_min,
                       20.0, ">"))
    if mj:
        # per core: the batch's CPU time per arm against MuJoCo's CPU time per run
        checks.append(("batch per core >= 2x MuJoCo's Python loop",
                       mj.cpu_min / (t_b.cpu_min / B), 2.0, ">"))
    for what, got, lim, op in checks:
        ok = got < lim if op == "<" else got >= lim
        print(f"  {what:46} {got:9.2f}  {'met' if ok else 'MISSED'}")
    print(f"\nload average at the end: {load_average()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
