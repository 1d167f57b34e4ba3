"""Controller and robot kinds are registered, not switched on (issue 8): a toy
controller kind and a toy robot kind defined here, in this test module only,
run through the scenario files, the engine, controller files, the C export
and the run-time loop without any other module knowing them."""

import math
import shutil
import subprocess
from dataclasses import dataclass
from typing import ClassVar

import numpy as np
import pytest
from numba import njit

import twodof
from twodof import robots
from twodof.control import kinds
from twodof.control.digital import Coefficients, Digital2DOF
from twodof.ctrlfile import load_controller, save_controller
from twodof.design import PolynomialController
from twodof.control.digitize import DigitalController
from twodof.export import export_c
from twodof.robots.base import RigidRobot, RobotError
from twodof.robots.registry import RobotKindError, robot_kind
from twodof.runtime import ControlLoop, SimulatedRobot
from twodof.sim.references import Hold, Step
from twodof.sim.scenario import simulate

# ------------------------------------------------------------------ a toy controller kind


@dataclass(frozen=True, eq=False)
class P(PolynomialController):
    """u = Kp (r - y): h = q = [Kp], k = [1]."""

    Kp: float = 0.0
    kind: ClassVar[str] = "toy-p"

    def __init__(self, Kp, name="P"):
        object.__setattr__(self, "Kp", float(Kp))
        super().__init__(h=[Kp], q=[Kp], k=[1.0], name=name)


class ToyPKind(kinds.ControllerKind):
    name, label, color, code = "toy-p", "P", "C7", 9

    def parse(self, table, n):
        kp = table.numbers("Kp", n, positive=True)
        table.done()
        return kp

    def build(self, spec, ctx):
        return [P(spec[j]) if j in ctx.free else None for j in range(ctx.n)]

    def discretize(self, ctrl, T, method, prewarp=None):
        return DigitalController(h=[ctrl.Kp], q=[ctrl.Kp], k=[1.0], T=T, method="zoh",
                                 name=ctrl.name, kind=self.name)

    def runner(self, dc, umax, form="B.3"):
        r = Digital2DOF(Coefficients.of(dc.h, dc.q, dc.k, dc.T), umax=umax, form="direct")
        r.kind = self.name
        return r

    def file_tables(self, ctrl):
        return {"gains": {"Kp": ctrl.Kp}}

    def from_file(self, tables, name, read):
        g = read(tables.get("gains"), "[gains]")
        c = P(g.number("Kp", positive=True), name=name)
        g.done()
        return c

    c_arrays = ("H",)

    def c_step(self, P_, form):
        return f"    s->u = {P_}_sat(s, H[0] * (r - y));\n    return s->u;\n"

    def c_reset(self, P_, form):
        return "    (void)y0;\n    (void)r0;\n    s->u = u0;\n"

    def c_what(self, form):
        return "proportional controller (toy kind of the tests)"


kinds.register(ToyPKind())


# ------------------------------------------------------------------ a toy robot kind

@njit(cache=True, inline="always")
def pendulum_prepare(p, c):
    c[0] = p[0] * p[1] * p[1]         # m l^2
    c[1] = p[0] * p[2] * p[1]         # m g l
    c[2] = p[3]                       # viscous damping at the pivot


@njit(cache=True, inline="always")
def pendulum_dynamics(c, t, x, H, b):
    H[0, 0] = c[0]
    b[0] = c[1] * math.sin(x[0]) + c[2] * x[1]


PENDULUM = {"joint_types": ["R"], "joint_names": ["theta"], "joint_limits": [[-3.2, 3.2]],
            "source": "a point mass on a massless rod (the tests' toy robot kind)",
            "nominal": {"m": 1.0, "l": 0.5, "g": 9.8, "c": 3.0},
            "real": {"m": 1.2, "l": 0.5, "g": 9.8, "c": 3.0}}


@robot_kind("toy-pendulum", prepare=pendulum_prepare, dynamics=pendulum_dynamics, nconst=3,
            data=PENDULUM)
@dataclass(frozen=True, eq=False)
class Pendulum(RigidRobot):
    PARAMETERS = ("m", "l", "g", "c")

    def potential_energy(self, q):
        p = self.params
        return p["m"] * p["g"] * p["l"] * (1 - np.cos(np.asarray(q, float)[..., 0]))


SCENARIO = """
name = "toy"
[robot]
model = "toy-pendulum"
params = "real"
[design]
num = [1.0]
den = [0.25, 0.0, 4.9]
[simulation]
duration = 12.0
dt = 0.001
[reference]
kind = "step"
start = [0.0]
goal = [0.3]
t0 = 0.5
[controllers.p]
kind = "toy-p"
Kp = [40.0]
[controllers.2dof]
rho = [1e6]
sigma = [1e3]
"""


@pytest.fixture(scope="module")
def toy_file(tmp_path_factory):
    p = tmp_path_factory.mktemp("toy") / "toy.toml"
    p.write_text(SCENARIO)
    return p


def test_toy_robot_kind_loads_by_name_and_matches_its_equations():
    r = robots.load("toy-pendulum", "real")
    assert "toy-pendulum" in robots.available()
    q = np.array([[0.3], [1.1]])
    np.testing.assert_allclose(r.mass_matrix(q)[:, 0, 0], 1.2 * 0.25)
    np.testing.assert_allclose(r.gravity(q)[:, 0], 1.2 * 9.8 * 0.5 * np.sin(q[:, 0]))


def test_toy_robot_kind_conserves_energy_in_the_engine():
    """Open loop from rest at 1 rad, undamped: the pendulum swings without losing energy
    (RK4 at 1 ms over 5 s keeps it to ~1e-9 relative)."""
    r = robots.load("toy-pendulum", "real").with_params(c=0.0)
    res = twodof.sim.simulate_system(r, None, Hold([0.0]), duration=5.0, dt=1e-3, q0=[1.0])
    E = r.energy(res.q, res.qd)
    assert np.max(np.abs(E - E[0])) / E[0] < 1e-9
    assert res.q[:, 0].min() < -0.99                 # it really swung to the other side


def test_toy_kinds_run_from_a_scenario_file(toy_file):
    """The toy P controller leaves the steady error of a P on a pendulum,
    e = m g l sin(q)/Kp at equilibrium (reached after the damped swing); the 2DOF on the
    same robot nulls it."""
    res = simulate(toy_file, "p")
    q_end = res.q[-1, 0]
    assert res.meta["kind"] == "toy-p" and res.meta["label"] == "P"
    assert abs((0.3 - q_end) * 40.0 - 1.2 * 9.8 * 0.5 * math.sin(q_end)) < 1e-6
    tdof = simulate(toy_file, "2dof")
    assert abs(tdof.e[-1, 0]) < 1e-6 < abs(res.e[-1, 0])


def test_toy_controller_kind_round_trips_through_a_controller_file(tmp_path):
    path = save_controller(P(12.5), tmp_path / "p.toml")
    back = load_controller(path)
    assert type(back) is P and back.Kp == 12.5
    dc = twodof.discretize(back, 1e-3, "zoh")
    assert load_controller(save_controller(dc, tmp_path / "pz.toml")).kind == "toy-p"


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
def test_toy_controller_kind_exports_c_that_compiles(tmp_path):
    dc = twodof.discretize(P(3.0), 1e-3, "zoh")
    h, c = export_c(dc, tmp_path, prefix="toy")
    assert "H[0] * (r - y)" in c.read_text()
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-c", str(c), "-o",
                    str(tmp_path / "toy.o")], check=True)


def test_toy_kinds_run_in_the_real_time_loop():
    dc = twodof.discretize(P(40.0), 1e-3, "zoh")
    runner = kinds.get("toy-p").runner(dc, math.inf)
    hw = SimulatedRobot(robots.load("toy-pendulum", "real"), 1e-3)
    loop = ControlLoop(hw, [runner], 1000.0, Step([0.0], [0.3], 0.0))
    loop.run(12.0, realtime=False)
    assert np.all(loop.last_log["controller"] == 9)
    q = loop.last_log["q"][-1, 0]
    assert abs((0.3 - q) * 40.0 - 1.2 * 9.8 * 0.5 * math.sin(q)) < 1e-6   # a P steady error


def test_an_unregistered_robot_class_is_an_error_not_a_default_branch():
    """issue 8: a RigidRobot subclass without a registered kind used to return
    uninitialized memory as its mass matrix."""
    @dataclass(frozen=True, eq=False)
    class Unregistered(RigidRobot):
        PARAMETERS = ("m",)
    r = Unregistered(params={"m": 1.0}, joint_types=("R",), joint_names=("a",),
                     joint_limits=[[-1, 1]])
    with pytest.raises(RobotKindError, match="not a registered robot kind"):
        r.mass_matrix(np.zeros(1))
    with pytest.raises(RobotKindError, match="not a registered robot kind"):
        twodof.sim.simulate_system(r, [twodof.PD(1, 1)], Hold([0.0]), duration=0.1)


def test_a_robot_kind_needs_module_level_kernel_functions():
    @njit
    def local(p, c):
        c[0] = p[0]
    with pytest.raises(RobotKindError, match="module-level"):
        robot_kind("bad", prepare=local, dynamics=pendulum_dynamics, nconst=1)(Pendulum)


def test_unknown_kinds_are_named():
    with pytest.raises(kinds.ControllerKindError, match="unknown controller kind 'lqg'"):
        kinds.get("lqg")
    with pytest.raises(RobotError, match="unknown robot 'nope'"):
        robots.load("nope")
