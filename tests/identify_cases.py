"""Robots and logs the identification tests share: "true" robots that differ from the
shipped descriptions, and logs made from their own dynamics."""

import numpy as np

from twodof import robots
from twodof.identify.logs import Log
from twodof.sim.references import Fourier

#: per joint: viscous (N m s/rad), Coulomb (N m), offset (N m) of the true robots
FRICTION = {"planar2": ([2.0, 1.5], [3.0, 1.0], [0.2, -0.1]),
            "scara4": ([5.80, 9.50, 4.0, 0.3], [25.98, 10.62, 5.0, 0.4],
                       [0.3, -0.2, 0.5, 0.05]),
            "ur5": ([3.0, 4.0, 2.5, 0.8, 0.6, 0.5], [6.0, 7.0, 5.0, 1.2, 1.0, 0.8],
                    [0.4, -0.3, 0.2, 0.05, -0.04, 0.03])}


def true_robot(name, seed=0, spread=0.2):
    """The shipped robot with every link's mass and inertia off by up to ±spread (planar2
    and scara4: each inertial parameter; a URDF arm: each link's mass, centre of mass
    (±2 cm) and inertia about it (scaled, and turned by a random rotation), so that no
    base parameter is zero)."""
    r = robots.load(name, "nominal")
    rng = np.random.default_rng(seed)
    if name == "planar2":
        keys = ("m1", "m2", "lc1", "lc2", "J1", "J2")
    elif name == "scara4":
        keys = ("m1", "m2", "m3", "m4", "lc1", "lc2", "J1", "J2", "J3", "J4")
    else:
        ch = {}
        for j in range(1, r.n + 1):
            p = r.params
            ch[f"m{j}"] = p[f"m{j}"] * (1 + rng.uniform(-spread, spread))
            for a in "xyz":
                ch[f"c{j}{a}"] = p[f"c{j}{a}"] + rng.uniform(-0.02, 0.02)
            I = np.array([[p[f"I{j}xx"], p[f"I{j}xy"], p[f"I{j}xz"]],
                          [p[f"I{j}xy"], p[f"I{j}yy"], p[f"I{j}yz"]],
                          [p[f"I{j}xz"], p[f"I{j}yz"], p[f"I{j}zz"]]])
            w, V = np.linalg.eigh(I)
            w = w * (1 + rng.uniform(-spread, spread, 3))
            w = np.maximum(w, 1e-4)
            w[2] = min(w[2], 0.95 * (w[0] + w[1]))          # stay a rigid body
            Q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
            I2 = (V @ Q) @ np.diag(w) @ (V @ Q).T
            for k, (a, b) in zip(("xx", "xy", "xz", "yy", "yz", "zz"),
                                 ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
                ch[f"I{j}{k}"] = float(I2[a, b])
        return r.with_params(**ch)
    return r.with_params(**{k: r.params[k] * (1 + rng.uniform(-spread, spread))
                            for k in keys})


def excitation(robot, seed=1, harmonics=5, period=10.0, speed=0.8):
    """A random Fourier excitation inside the middle 80 % of the joint ranges, at rest at
    t = 0 (Σ a = 0, Σ l b = 0), speeds up to about `speed` rad/s."""
    rng = np.random.default_rng(seed)
    n, N = robot.n, harmonics
    a = rng.normal(size=(n, N))
    b = rng.normal(size=(n, N))
    a -= a.mean(axis=1, keepdims=True)
    lv = np.arange(1, N + 1)
    b -= np.outer(b @ lv / (lv @ lv), lv)
    lim = np.asarray(robot.joint_limits, float)
    c, h = lim.mean(axis=1), 0.4 * (lim[:, 1] - lim[:, 0])
    ref = Fourier(omega=2 * np.pi / period, offset=c, a=a, b=b)
    t = np.linspace(0, period, 2001)
    r, rd, _ = ref.evaluate(t)
    s = np.minimum(speed / np.abs(rd).max(axis=0), h / np.abs(r - c).max(axis=0))
    return Fourier(omega=ref.omega, offset=c, a=a * s[:, None], b=b * s[:, None])


def exact_log(robot, ref, friction, duration=20.0, rate=1000.0):
    """Samples of the reference as the motion and of the robot's torque along it (its
    compiled inverse dynamics plus the friction): a noise-free log of a perfect tracker."""
    t = np.arange(0.0, duration, 1.0 / rate)
    q, qd, qdd = ref.evaluate(t)
    fv, fc, off = (np.asarray(v, float) for v in friction)
    tau = robot.inverse_dynamics(q, qd, qdd) + fv * qd + fc * np.sign(qd) + off
    return Log(t=t, q=q, tau=tau, joint_names=robot.joint_names, origin="exact log")


def excitation_scenario(path, true, ref, duration, rate=1000.0, sensors="", friction="",
                        controller="2dof"):
    """A scenario file running `ref` on `true` (planar2 or scara4: its parameters as
    [robot] params) under 2DOF controllers digital at `rate`; `sensors` and `friction`
    are TOML table bodies."""
    p = true.params
    keys = [k for k in true.PARAMETERS if k != "g"]
    over = ", ".join(f"{k} = {float(p[k])!r}" for k in keys)

    def row(v):
        return "[" + ", ".join(repr(float(x)) for x in np.ravel(v)) + "]"
    q0 = ref.evaluate([0.0])[0][0]
    text = f"""name = "excite-test"
[robot]
model = "{true.name}"
params = {{ {over} }}
[design]
params = "nominal"
[simulation]
duration = {duration!r}
dt = {1.0 / rate!r}
sample_time = {1.0 / rate!r}
initial_q = {row(q0)}
[reference]
kind = "fourier"
omega = {ref.omega!r}
offset = {row(ref.offset)}
a = [{", ".join(row(r) for r in ref.a)}]
b = [{", ".join(row(r) for r in ref.b)}]
[controllers.2dof]
rho = 1e11
sigma = 1e4
"""
    if sensors:
        text += f"[sensors]\n{sensors}\n"
    if friction:
        text += f"[friction]\n{friction}\n"
    path.write_text(text)
    return path


def loop_log(scenario, rate=1000.0, **sensor_changes):
    """The log of `twodof run`'s loop (the simulated robot, back to back) on a scenario,
    its [sensors] changed as given (e.g. seed=3), as an identification Log."""
    from dataclasses import replace

    from twodof.runtime.run import prepare_run
    from twodof.sim.scenario import load_scenario
    scn = load_scenario(scenario)
    if sensor_changes:
        scn = replace(scn, sensors=replace(scn.sensors, **sensor_changes))
    loop, scn = prepare_run(scn, rate, "2dof")
    loop.keep = True
    loop.run(scn.duration, realtime=False)
    L = loop.last_log
    return Log(t=L["t"], q=L["q"], tau=L["u"], joint_names=tuple(loop.hw.joint_names),
               origin=str(scenario))
