"""Experiments as data: scenario files (TOML), validated, turned into a plant,
controllers and a simulation.

A scenario names the simulated robot and its parameter set, the design model
(parameter set, joint-model mode, or an explicit plant), the reference, the
events and the controllers (2dof, pd, pid) with their weights or gains. The
shipped ones reproduce the dissertation's experiments; a copied and edited
file runs by path. Joints in files are numbered from 1, as in the text.
"""

from __future__ import annotations

import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from .. import robots
from ..control.cascade import cascade_2dof, cascade_pd
from ..design import lqr_2dof
from ..discrete import digital_pd, digital_pid, discretize
from .._tables import TableReader
from ..errors import TwoDOFError
from ..linearize import joint_models
from ..pid import PD, PID
from .engine import Event, simulate_system
from .references import LSPB, Hold, Poly9, Sine, Step, TrajectoryError

__all__ = ["ScenarioError", "Scenario", "available", "load_scenario", "build_plant",
           "build_controllers", "simulate", "CONTROLLERS"]

CONTROLLERS = ("pd", "pid", "2dof", "rigid-2dof")


class ScenarioError(TwoDOFError, ValueError):
    """A scenario is unknown or its file is malformed."""


def _reader(table, where, origin):
    return TableReader(table, where, origin, ScenarioError)


def _pkg_dir():
    return resources.files("twodof").joinpath("scenarios")


def available() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.name[:-5] for p in _pkg_dir().iterdir() if p.name.endswith(".toml"))


# ------------------------------------------------------------------ the scenario

@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated experiment (see the module docstring)."""

    name: str
    title: str
    figures: str
    origin: str
    model: str
    params: object                 #: "real", "nominal" or a dict of overrides
    locked: tuple                  #: 0-based joint indices held fixed
    torque_limit: object
    design: dict
    duration: float
    dt: float
    sample_time: float             #: 0 for analog controllers
    discretization: str
    q0: np.ndarray | None
    reference: object
    events: tuple
    controllers: dict = field(default_factory=dict)
    n: int = 0
    record_every: int = 1
    flexible: bool = False

    @property
    def digital(self) -> bool:
        return self.sample_time > 0


def load_scenario(spec) -> Scenario:
    """A shipped scenario by name, or a scenario file by path."""
    if isinstance(spec, Scenario):
        return spec
    spec = str(spec)
    path = Path(spec)
    if spec in available():
        text = _pkg_dir().joinpath(f"{spec}.toml").read_text()
        origin = f"scenario {spec!r}"
    elif path.suffix == ".toml" or path.exists():
        try:
            text = path.read_text()
        except OSError as e:
            raise ScenarioError(f"cannot read scenario file {spec}: {e.strerror}") from e
        origin = str(path)
    else:
        raise ScenarioError(f"unknown scenario {spec!r}; available: {', '.join(available())}")
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(f"{origin}: not valid TOML: {e}") from e
    return _parse(data, origin)


def _parse(data: dict, origin: str) -> Scenario:
    top = _reader(data, "the top level", origin)
    name = top.string("name")
    title = top.string("title", "")
    figures = top.string("figures", "")
    rob = _reader(top.get("robot"), "[robot]", origin)
    model = rob.string("model", choices=robots.available())
    params = rob.get("params", "real")
    if not (params in ("real", "nominal") or isinstance(params, dict)):
        raise ScenarioError(f"{origin}: [robot] params must be 'real', 'nominal' or a table")
    try:
        plant = robots.load(model, params)
    except robots.RobotError as e:
        raise ScenarioError(f"{origin}: [robot] {e}") from e
    n = plant.n
    locked = ()
    if rob.has("locked") and rob.t["locked"] != []:
        nums = rob.numbers("locked")
        if any(j != int(j) or not 1 <= j <= n for j in nums):
            raise ScenarioError(f"{origin}: [robot] locked: joint numbers must be 1..{n}")
        locked = tuple(int(j) - 1 for j in nums)
    rob.used.add("locked")
    torque_limit = rob.get("torque_limit", None)
    if torque_limit is not None:
        torque_limit = rob.numbers("torque_limit", n)
        if np.any(torque_limit <= 0):
            raise ScenarioError(f"{origin}: [robot] torque_limit must be > 0")
    rob.done()

    des = _reader(top.get("design"), "[design]", origin)
    design = {}
    if des.has("num") or des.has("den"):
        design["num"] = des.numbers("num")
        design["den"] = des.numbers("den")
    else:
        design["params"] = des.string("params", "nominal", choices=("real", "nominal"))
        design["mode"] = des.strings("mode", n, "regulation", choices=("regulation", "sinusoid"))
        if isinstance(design["mode"], str):
            design["mode"] = [design["mode"]] * n
        load = des.numbers("load", 2, default=None, nonneg=True)
        design["load"] = None if load is None else (float(load[0]), float(load[1]))
    des.done()

    sim = _reader(top.get("simulation"), "[simulation]", origin)
    duration = sim.number("duration", positive=True)
    dt = sim.number("dt", positive=True)
    sample_time = sim.number("sample_time", 0.0, nonneg=True)
    discretization = sim.string("discretization", "tustin")
    q0 = sim.numbers("initial_q", n, default=None)
    record_every = sim.number("record_every", 1.0, positive=True)
    if record_every != int(record_every):
        raise ScenarioError(f"{origin}: [simulation] record_every must be an integer")
    sim.done()
    flexible = isinstance(plant, robots.FlexibleRobot)
    if flexible and sample_time:
        raise ScenarioError(f"{origin}: [simulation] sample_time: the flexible-joint cascade "
                            "runs analog controllers")
    if abs(round(duration / dt) * dt - duration) > 1e-9 * duration:
        raise ScenarioError(f"{origin}: [simulation] duration must be a multiple of dt")
    if sample_time and abs(round(sample_time / dt) * dt - sample_time) > 1e-9 * sample_time:
        raise ScenarioError(f"{origin}: [simulation] sample_time must be a multiple of dt")

    reference = _reference(_reader(top.get("reference"), "[reference]", origin), n)

    events = []
    ev_list = top.get("events", [])
    if not isinstance(ev_list, list):
        raise ScenarioError(f"{origin}: events must be an array of tables [[events]]")
    for i, ev in enumerate(ev_list):
        r = _reader(ev, f"[[events]] #{i + 1}", origin)
        t = r.number("t", nonneg=True)
        if t > duration:
            raise ScenarioError(f"{origin}: [[events]] #{i + 1} t = {t} is after the end "
                                f"({duration} s)")
        kind = r.string("kind", choices=("load", "disturbance", "params"))
        if kind == "load":
            values = {"mL": r.number("mL", nonneg=True), "JL": r.number("JL", nonneg=True)}
        elif kind == "disturbance":
            values = {"torque": r.numbers("torque", n)}
        else:
            values = r.get("values")
            if not isinstance(values, dict):
                raise ScenarioError(f"{origin}: [[events]] #{i + 1} values must be a table")
        r.done()
        events.append(Event(t=t, kind=kind, values=values))

    ctrl_tab = _reader(top.get("controllers"), "[controllers]", origin)
    controllers = {}
    for cname in CONTROLLERS:
        if not ctrl_tab.has(cname):
            continue
        r = _reader(ctrl_tab.get(cname), f"[controllers.{cname}]", origin)
        if flexible and cname in ("2dof", "pd", "pid"):
            if cname == "pid":
                raise ScenarioError(f"{origin}: [controllers.pid] is not defined for a flexible "
                                    "robot (use 2dof or pd cascades, or rigid-2dof)")
            if cname == "2dof":
                c = {"rigid_rho": r.number("rigid_rho", positive=True),
                     "rigid_sigma": r.number("rigid_sigma", positive=True),
                     "rotor_rho": r.number("rotor_rho", positive=True),
                     "rotor_sigma": r.number("rotor_sigma", positive=True),
                     "poles": r.string("poles", "separate", choices=("extended", "separate")),
                     "delta_r": r.numbers("delta_r", 2, default=np.array([1.0, 10.0]))}
            else:
                c = {"rigid_w": r.number("rigid_w", positive=True),
                     "rotor_w": r.number("rotor_w", positive=True)}
            r.done()
            controllers[cname] = c
            continue
        if cname in ("2dof", "rigid-2dof"):
            c = {"rho": r.numbers("rho", n), "sigma": r.numbers("sigma", n),
                 "reference": r.strings("reference", n, "step", choices=("step", "ramp", "sine")),
                 "poles": r.string("poles", "extended", choices=("extended", "separate")),
                 "delta_r": r.numbers("delta_r", default=None),
                 "a_bar": r.string("a_bar", "product", choices=("product", "lcm"))}
            if isinstance(c["reference"], str):
                c["reference"] = [c["reference"]] * n
            free = [j for j in range(n) if j not in locked]
            for key in ("rho", "sigma"):
                if np.any(c[key][free] <= 0):
                    raise ScenarioError(f"{origin}: [controllers.2dof] {key} must be > 0")
        elif cname == "pd":
            c = {"Kp": r.numbers("Kp", n, nonneg=True), "Kd": r.numbers("Kd", n, nonneg=True)}
        else:
            c = {"Kp": r.numbers("Kp", n, nonneg=True), "Ki": r.numbers("Ki", n, nonneg=True),
                 "Kd": r.numbers("Kd", n, nonneg=True),
                 "N": r.number("N", None, positive=True)}
        r.done()
        controllers[cname] = c
    ctrl_tab.done()
    if not controllers:
        raise ScenarioError(f"{origin}: [controllers] defines none of {', '.join(CONTROLLERS)}")
    top.done()
    return Scenario(name=name, title=title, figures=figures, origin=origin, model=model,
                    params=params, locked=locked, torque_limit=torque_limit, design=design,
                    duration=duration, dt=dt, sample_time=sample_time,
                    discretization=discretization, q0=q0, reference=reference,
                    events=tuple(events), controllers=controllers, n=n,
                    record_every=int(record_every), flexible=flexible)


def _reference(r: TableReader, n: int):
    kind = r.string("kind", choices=("poly9", "lspb", "step", "sine", "hold"))
    try:
        if kind in ("poly9", "lspb"):
            args = dict(start=r.numbers("start", n), goal=r.numbers("goal", n),
                        t0=r.number("t0", 0.0, nonneg=True), tf=r.number("tf", positive=True))
            ref = Poly9(**args) if kind == "poly9" else LSPB(**args,
                                                               blend=r.number("blend", 0.25))
        elif kind == "step":
            ref = Step(start=r.numbers("start", n), goal=r.numbers("goal", n),
                       t0=r.number("t0", 0.0, nonneg=True))
        elif kind == "sine":
            ref = Sine(amplitude=r.numbers("amplitude", n), omega=r.numbers("omega", n, nonneg=True),
                       phase=r.numbers("phase", n, default=np.zeros(n)),
                       offset=r.numbers("offset", n, default=np.zeros(n)))
        else:
            ref = Hold(value=r.numbers("value", n))
    except TrajectoryError as e:
        raise ScenarioError(f"{r.origin}: [reference] {e}") from e
    r.done()
    return ref


# ------------------------------------------------------------------ building blocks

def build_plant(scn: Scenario):
    """The simulated robot."""
    return robots.load(scn.model, scn.params)


def _design_robot(scn: Scenario):
    """The design model (nominal parameters, optional load)."""
    rob = robots.load(scn.model, scn.design["params"])
    return rob.with_load(*scn.design["load"]) if scn.design.get("load") else rob


def _design_plants(scn: Scenario):
    d = scn.design
    if "num" in d:
        return [(d["num"], d["den"])] * scn.n
    rob = _design_robot(scn)
    if scn.flexible:
        rob = rob.rigid              # a rigid-robot design for the rigid-2dof case
    modes = d["mode"]
    out = [None] * scn.n
    if "regulation" in modes:
        reg = joint_models(rob)
        for j, m in enumerate(modes):
            if m == "regulation":
                out[j] = tuple(reg[j])
    if "sinusoid" in modes:
        ref = scn.reference
        if not isinstance(ref, Sine):
            raise ScenarioError(f"{scn.origin}: [design] mode 'sinusoid' needs a sine reference")
        sin = joint_models(rob, "sinusoid", amplitudes=ref.amplitude, frequencies=ref.omega)
        for j, m in enumerate(modes):
            if m == "sinusoid":
                out[j] = tuple(sin[j])
    return out


def build_controllers(scn: Scenario, which: str = "2dof", sample_time: float | None = None) -> list:
    """One controller per joint (None for locked joints), analog or digital as the
    scenario says, or digital at `sample_time` (s) when given. A digital PID without
    N in the file takes N = 3, appendix C's value."""
    if which not in scn.controllers:
        raise ScenarioError(f"{scn.origin}: no [controllers.{which}] (has: "
                            f"{', '.join(scn.controllers)})")
    c = scn.controllers[which]
    T = scn.sample_time if sample_time is None else float(sample_time)
    if scn.flexible and which in ("2dof", "pd"):
        model = _design_robot(scn)
        if which == "2dof":
            return cascade_2dof(model, c["rigid_rho"], c["rigid_sigma"], c["rotor_rho"],
                                c["rotor_sigma"], poles=c["poles"], delta_r=tuple(c["delta_r"]))
        return cascade_pd(model, c["rigid_w"], c["rotor_w"])
    out = []
    plants = _design_plants(scn) if which in ("2dof", "rigid-2dof") else None
    for j in range(scn.n):
        if j in scn.locked:
            out.append(None)
            continue
        if which in ("2dof", "rigid-2dof"):
            ref = c["reference"][j]
            w0 = float(scn.reference.omega[j]) if ref == "sine" else None
            ctrl = lqr_2dof(*plants[j], c["rho"][j], c["sigma"][j], reference=ref, w0=w0,
                            poles=c["poles"], delta_r=c["delta_r"], a_bar=c["a_bar"])
            out.append(discretize(ctrl, T, scn.discretization) if T else ctrl)
        elif which == "pd":
            out.append(digital_pd(c["Kp"][j], c["Kd"][j], T) if T else PD(c["Kp"][j], c["Kd"][j]))
        else:
            if T:
                out.append(digital_pid(c["Kp"][j], c["Ki"][j], c["Kd"][j], c["N"] or 3.0, T))
            else:
                out.append(PID(c["Kp"][j], c["Ki"][j], c["Kd"][j], N=c["N"]))
    return out


def simulate(scenario, controller: str = "2dof", *, progress=None, record_every: int | None = None,
             params: dict | None = None, on_diverge: str = "raise",
             duration: float | None = None):
    """Run a scenario (name, path or Scenario) with one controller ("pd", "pid",
    "2dof") or all of them ("all", a dict of results). `params` overrides plant
    parameters; arrays of shape (B,) simulate B variants in one call.
    `duration` (s) overrides the scenario's, e.g. to watch a slow PID settle."""
    scn = load_scenario(scenario)
    if controller == "all":
        return {c: simulate(scn, c, progress=progress, record_every=record_every, params=params,
                            on_diverge=on_diverge, duration=duration)
                for c in CONTROLLERS if c in scn.controllers}
    if controller not in CONTROLLERS:
        raise ScenarioError(f"unknown controller {controller!r}; expected "
                            f"{', '.join(CONTROLLERS)} or all")
    plant = build_plant(scn)
    if params:
        plant = plant.with_params(**params)
    ctrls = build_controllers(scn, controller)
    return simulate_system(plant, ctrls, scn.reference, duration=duration or scn.duration,
                           dt=scn.dt,
                           events=scn.events, torque_limit=scn.torque_limit, q0=scn.q0,
                           locked=scn.locked, record_every=record_every or scn.record_every,
                           scenario=scn.name, controller_name=controller, progress=progress,
                           on_diverge=on_diverge)
