"""Experiments as data: scenario files (TOML), validated table by table into
typed specs, then turned into a plant, controllers and a simulation.

A scenario names the simulated robot and its parameter set (``[robot]``), the
design model (``[design]``: parameter set, joint-model mode, or an explicit
plant), the integration (``[simulation]``), the reference, the events and
the controllers: ``[controllers.<entry>]`` tables, each of a registered
controller kind (``kind = "..."``, by default the entry's name) whose own
module parses the rest of the table (:mod:`twodof.control.kinds`). Optional:
``[friction]``, ``[sensors]`` and, for ``twodof run``, ``[safety]`` (limits and the
safe action of the run-time loop, :mod:`twodof.runtime.safety`). The
shipped scenarios reproduce the dissertation's experiments; a copied and
edited file runs by path. Joints in files are numbered from 1, as in the
text.
"""

from __future__ import annotations

import functools
import os
import tomllib
from dataclasses import dataclass, field, replace
from importlib import resources
from pathlib import Path

import numpy as np

from .. import robots
from .._io import read_limited
from .._tables import TableReader
from ..control import kinds
from ..errors import TwoDOFError
from .. import designer
from .engine import RunPlan, run
from .events import Event, EventError
from .events import KINDS as EVENT_KINDS
from .references import KINDS as REFERENCE_KINDS
from .references import TrajectoryError

__all__ = ["ScenarioError", "Scenario", "RobotSpec", "DesignSpec", "SimulationSpec",
           "ControllerEntry", "DesignContext", "design_plants", "available", "load_scenario",
           "build_plant", "build_controllers", "simulate", "shipped_text", "MAX_STEPS"]

#: the most integration steps (duration / dt) a scenario may ask for: 10^8 steps of a
#: 4-joint robot are minutes of compute and ~10 GB of trajectories
MAX_STEPS = 10**8
#: the largest scenario file read
MAX_BYTES = 1 << 20


class ScenarioError(TwoDOFError, ValueError):
    """A scenario is unknown or its file is malformed."""


def _reader(table, where, origin):
    return TableReader(table, where, origin, ScenarioError)


def _pkg_dir():
    return resources.files("twodof").joinpath("scenarios")


def shipped_text(name: str) -> str:
    """The TOML text of a shipped scenario (a starting point for one's own)."""
    return _pkg_dir().joinpath(f"{name}.toml").read_text()


@functools.cache
def available() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.name[:-5] for p in _pkg_dir().iterdir() if p.name.endswith(".toml"))


# ------------------------------------------------------------------ the specs

@dataclass(frozen=True)
class RobotSpec:
    """[robot]: the simulated plant: a robot by name (``model``), a robot file (``model``
    ending in .toml, relative to the scenario file: :func:`twodof.robots.load`) or a URDF
    file (``urdf``, relative to the scenario file, with ``lock`` naming joints held fixed);
    for an arm from a URDF, ``mass_scale`` (one factor per link) makes the real plant
    differ from the description the design uses."""

    model: str                       #: a robot name, or the URDF path
    params: object = "real"          #: "real", "nominal" or a dict of overrides
    locked: tuple = ()               #: 0-based joints held fixed
    torque_limit: np.ndarray | None = None   #: per joint, N m or N
    urdf: str | None = None          #: absolute path of a URDF file
    lock: tuple = ()                 #: URDF joints held fixed (names)
    mass_scale: tuple | None = None  #: per link, real plant only

    def load(self, params="real"):
        """The robot with parameter set `params` ("real": the plant, with mass_scale)."""
        if self.urdf is not None:
            st = os.stat(self.urdf)
            rob = _urdf_robot(self.urdf, st.st_mtime_ns, st.st_size, self.lock)
            if isinstance(params, dict):
                rob = rob.with_params(**params)
        else:
            rob = robots.load(self.model, params)
        if self.mass_scale is not None and params == "real":
            rob = rob.scaled(self.mass_scale)
        return rob


@functools.lru_cache(maxsize=16)
def _urdf_robot(path, mtime_ns, size, lock):
    return robots.from_urdf(path, lock=lock)


@dataclass(frozen=True)
class DesignSpec:
    """[design]: the model the controllers are designed on."""

    params: str = "nominal"
    mode: tuple = ()                 #: per joint: "regulation" (2.8) or "sinusoid" (2.12)
    load: tuple | None = None        #: (mL, JL) on the design model
    num: np.ndarray | None = None    #: an explicit plant c(s)/a(s) for every joint
    den: np.ndarray | None = None


@dataclass(frozen=True)
class SimulationSpec:
    """[simulation]: the integration and sampling."""

    duration: float
    dt: float
    sample_time: float = 0.0         #: s; 0 for analog controllers
    discretization: str = "tustin"
    initial_q: np.ndarray | None = None
    record_every: int = 1
    start: str = "rest"              #: controllers start holding the robot ("rest") or at zero


@dataclass(frozen=True)
class ControllerEntry:
    """One [controllers.<name>] table: its kind and the kind's typed spec."""

    name: str
    kind: str
    spec: object
    label: str
    diverges: bool = False   # expected to lose stability (a counter-example, sec. 5.2)


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated experiment (see the module docstring)."""

    name: str
    title: str
    figures: str
    origin: str
    stem: str                        #: results go under this directory name
    robot: RobotSpec
    design: DesignSpec
    simulation: SimulationSpec
    reference: object
    events: tuple
    controllers: dict = field(default_factory=dict)   #: entry name -> ControllerEntry
    n: int = 0
    flexible: bool = False
    friction: object = None          #: sim.friction.Friction of the simulated plant, or None
    sensors: object = None           #: sim.sensors.Sensors of the sampled loop, or None
    safety: dict = None              #: [safety] of `twodof run` (runtime/safety.py), or None

    # the fields every run needs, by their short names
    duration = property(lambda self: self.simulation.duration)
    dt = property(lambda self: self.simulation.dt)
    sample_time = property(lambda self: self.simulation.sample_time)
    q0 = property(lambda self: self.simulation.initial_q)
    locked = property(lambda self: self.robot.locked)
    torque_limit = property(lambda self: self.robot.torque_limit)

    @property
    def digital(self) -> bool:
        return self.sample_time > 0


# ------------------------------------------------------------------ reading

def load_scenario(spec) -> Scenario:
    """A shipped scenario by name, or a scenario file by path."""
    if isinstance(spec, Scenario):
        return spec
    if not isinstance(spec, (str, os.PathLike)):
        raise ScenarioError(f"a scenario is a name or a path, got {type(spec).__name__}")
    spec = str(spec)
    if spec in available():
        return _shipped(spec)
    path = Path(spec)
    if path.suffix == ".toml" or path.exists():
        try:
            st = path.stat()
        except OSError as e:
            raise ScenarioError(f"cannot read scenario file {spec}: {e.strerror}") from None
        return _from_file(str(path.resolve()), st.st_mtime_ns, st.st_size)
    raise ScenarioError(f"unknown scenario {spec!r}; available: {', '.join(available())}")


@functools.cache
def _shipped(name: str) -> Scenario:
    text = _pkg_dir().joinpath(f"{name}.toml").read_text()
    return _parse(_toml(text, f"scenario {name!r}"), f"scenario {name!r}", name)


@functools.lru_cache(maxsize=64)
def _from_file(path: str, mtime_ns: int, size: int) -> Scenario:
    """A scenario file, parsed once per version of it (path, mtime, size)."""
    text = read_limited(path, MAX_BYTES, ScenarioError)
    return _parse(_toml(text, path), path, Path(path).stem)


def _toml(text, origin):
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ScenarioError(f"{origin}: not valid TOML: {str(e).splitlines()[0]}") from None
    except RecursionError:
        raise ScenarioError(f"{origin}: not valid TOML: nested too deeply") from None


def _robot(r: TableReader, base: Path | None):
    if r.has("urdf") == r.has("model"):
        raise ScenarioError(f"{r.origin}: [robot] needs model (a robot name) or urdf (a file), "
                            "one of them")
    urdf, lock = None, ()
    if r.has("urdf"):
        text = r.string("urdf")
        if base is None and not os.path.isabs(text):
            raise ScenarioError(f"{r.origin}: [robot] urdf: a shipped scenario needs an "
                                "absolute path")
        urdf = str(((base or Path("/")) / text).resolve())
        if not os.path.isfile(urdf):
            raise ScenarioError(f"{r.origin}: [robot] urdf: no such file {urdf}")
        model = urdf
        v = r.get("lock", [])
        v = [v] if isinstance(v, str) else v
        if not (isinstance(v, list) and all(isinstance(x, str) for x in v)):
            raise ScenarioError(f"{r.origin}: [robot] lock must be a list of joint names")
        lock = tuple(v)
    elif r.has("model") and isinstance(r.t["model"], str) and \
            r.t["model"].lower().endswith(".toml"):
        # a robot file (robots.load by path, e.g. one twodof identify wrote), relative to
        # the scenario file
        text = r.string("model")
        if base is None and not os.path.isabs(text):
            raise ScenarioError(f"{r.origin}: [robot] model: a shipped scenario needs an "
                                "absolute path")
        model = str(((base or Path("/")) / text).resolve())
        if not os.path.isfile(model):
            raise ScenarioError(f"{r.origin}: [robot] model: no such robot file {model}")
    else:
        model = r.string("model", choices=tuple(robots.available()))
    params = r.get("params", "real")
    if not (params in ("real", "nominal") or isinstance(params, dict)):
        raise ScenarioError(f"{r.origin}: [robot] params must be 'real', 'nominal' or a table")
    if isinstance(params, dict):
        pr = _reader(params, "[robot] params", r.origin)
        params = {k: pr.number(k) if not isinstance(params[k], list) else
                  pr.numbers(k, scalar=False).tolist() for k in list(params)}
        pr.done()
    try:
        probe = RobotSpec(model=model, urdf=urdf, lock=lock).load("nominal")
    except robots.RobotError as e:
        raise ScenarioError(f"{r.origin}: [robot] {e}") from None
    n = probe.n
    scale = None
    if r.has("mass_scale"):
        if not hasattr(probe, "scaled"):
            raise ScenarioError(f"{r.origin}: [robot] mass_scale applies to an arm from a URDF; "
                                f"{model} has its parameter sets (params)")
        scale = tuple(float(v) for v in r.numbers("mass_scale", n, positive=True))
    spec = RobotSpec(model=model, params=params, urdf=urdf, lock=lock, mass_scale=scale)
    try:
        plant = spec.load(params)
    except robots.RobotError as e:
        raise ScenarioError(f"{r.origin}: [robot] {e}") from None
    locked = ()
    if r.has("locked") and r.t["locked"] != []:
        nums = r.numbers("locked")
        if any(j != int(j) or not 1 <= j <= n for j in nums):
            raise ScenarioError(f"{r.origin}: [robot] locked: joint numbers must be 1..{n}")
        locked = tuple(sorted({int(j) - 1 for j in nums}))
    r.used.add("locked")
    limit = r.numbers("torque_limit", n, default=None, positive=True)
    r.done()
    return replace(spec, locked=locked, torque_limit=limit), plant


def _design(r: TableReader, n: int) -> DesignSpec:
    if r.has("num") or r.has("den"):
        spec = DesignSpec(num=r.numbers("num", scalar=False), den=r.numbers("den", scalar=False))
    else:
        load = r.numbers("load", 2, default=None, nonneg=True)
        spec = DesignSpec(params=r.string("params", "nominal", choices=("real", "nominal")),
                          mode=tuple(r.strings("mode", n, "regulation",
                                               choices=("regulation", "sinusoid"))),
                          load=None if load is None else (float(load[0]), float(load[1])))
    r.done()
    return spec


def _simulation(r: TableReader, n: int) -> SimulationSpec:
    duration = r.number("duration", positive=True)
    dt = r.number("dt", positive=True)
    sample_time = r.number("sample_time", 0.0, nonneg=True)
    every = r.number("record_every", 1.0, positive=True)
    spec = SimulationSpec(duration=duration, dt=dt, sample_time=sample_time,
                          discretization=r.string("discretization", "tustin",
                                                  choices=("impulse", "zoh", "forward",
                                                           "backward", "tustin", "matched")),
                          initial_q=r.numbers("initial_q", n, default=None),
                          start=r.string("start", "rest", choices=("rest", "zero")),
                          record_every=int(every) if every == int(every) and every < 2**31
                          else -1)
    r.done()
    where = f"{r.origin}: [simulation]"
    if spec.record_every < 1:
        raise ScenarioError(f"{where} record_every must be an integer >= 1")
    steps = duration / dt
    if not steps <= MAX_STEPS:
        raise ScenarioError(f"{where} duration/dt = {steps:.3g} steps, more than the "
                            f"{MAX_STEPS:.0e} a run may take")
    if abs(round(steps) * dt - duration) > 1e-9 * duration:
        raise ScenarioError(f"{where} duration must be a multiple of dt")
    if sample_time and abs(round(sample_time / dt) * dt - sample_time) > 1e-9 * sample_time:
        raise ScenarioError(f"{where} sample_time must be a multiple of dt")
    return spec


def _reference(r: TableReader, n: int):
    """The [reference] table: its kind (a registered reference kind) reads the rest."""
    kind = r.string("kind", choices=tuple(REFERENCE_KINDS))
    try:
        ref = REFERENCE_KINDS[kind].from_table(r, n)
    except TrajectoryError as e:
        raise ScenarioError(f"{r.origin}: [reference] {e}") from None
    r.done()
    return ref


def _events(top: TableReader, n: int, duration: float, origin: str) -> tuple:
    ev_list = top.get("events", [])
    if not isinstance(ev_list, list):
        raise ScenarioError(f"{origin}: events must be an array of tables [[events]]")
    events = []
    for i, ev in enumerate(ev_list):
        r = _reader(ev, f"[[events]] #{i + 1}", origin)
        t = r.number("t", nonneg=True)
        if t > duration:
            raise ScenarioError(f"{origin}: [[events]] #{i + 1} t = {t} is after the end "
                                f"({duration} s)")
        kind = r.string("kind", choices=tuple(EVENT_KINDS))
        values = EVENT_KINDS[kind].read(
            r, n, lambda table, where: _reader(table, f"[[events]] #{i + 1} {where}", origin))
        r.done()
        try:
            events.append(Event(t=t, kind=kind, values=values))
        except EventError as e:
            raise ScenarioError(f"{origin}: [[events]] #{i + 1}: {e}") from None
    return tuple(events)


def _controllers(r: TableReader, n: int, flexible: bool) -> dict:
    out = {}
    for entry in list(r.t):
        table = r.t[entry]
        if not isinstance(table, dict):
            raise ScenarioError(f"{r.origin}: [controllers.{entry}] must be a table")
        tr = _reader(table, f"[controllers.{entry}]", r.origin)
        try:
            kind = kinds.get(tr.string("kind", entry))
        except kinds.ControllerKindError as e:
            raise ScenarioError(f"{r.origin}: [controllers.{entry}] {e}") from None
        if kind.robots != "any" and kind.robots != ("flexible" if flexible else "rigid"):
            raise ScenarioError(f"{r.origin}: [controllers.{entry}] kind {kind.name!r} controls "
                                f"{kind.robots} robots; this one is "
                                f"{'flexible' if flexible else 'rigid'}")
        label = tr.string("label", kind.label)
        diverges = tr.boolean("diverges", False)
        try:
            spec = kind.parse(tr, n)
        except kinds.ControllerKindError as e:
            raise ScenarioError(f"{r.origin}: [controllers.{entry}] {e}") from None
        out[entry] = ControllerEntry(name=entry, kind=kind.name, spec=spec, label=label,
                                     diverges=diverges)
        r.used.add(entry)
    if not out:
        raise ScenarioError(f"{r.origin}: [controllers] defines no controller")
    return out


def _parse(data: dict, origin: str, stem: str) -> Scenario:
    top = _reader(data, "the top level", origin)
    name = top.string("name")
    title = top.string("title", "")
    figures = top.string("figures", "")
    base = Path(origin).parent if os.path.isabs(origin) else None
    robot, plant = _robot(_reader(top.get("robot"), "[robot]", origin), base)
    n = plant.n
    flexible = bool(plant.FLEXIBLE)
    design = _design(_reader(top.get("design"), "[design]", origin), n)
    sim = _simulation(_reader(top.get("simulation"), "[simulation]", origin), n)
    if flexible and sim.sample_time:
        raise ScenarioError(f"{origin}: [simulation] sample_time: the flexible-joint cascade "
                            "runs analog controllers")
    reference = _reference(_reader(top.get("reference"), "[reference]", origin), n)
    events = _events(top, n, sim.duration, origin)
    controllers = _controllers(_reader(top.get("controllers"), "[controllers]", origin), n,
                               flexible)
    friction = _friction(_reader(top.get("friction"), "[friction]", origin), n) \
        if top.has("friction") else None
    sensors = None
    if top.has("sensors"):
        if not sim.sample_time:
            raise ScenarioError(f"{origin}: [sensors] apply to sampled controllers: give "
                                "[simulation] sample_time")
        sensors = _sensors(_reader(top.get("sensors"), "[sensors]", origin), n,
                           plant.joint_types if hasattr(plant, "joint_types") else
                           plant.rigid.joint_types)
    safety = _safety(_reader(top.get("safety"), "[safety]", origin), n) \
        if top.has("safety") else None
    top.done()
    return Scenario(name=name, title=title, figures=figures, origin=origin, stem=stem,
                    robot=robot, design=design, simulation=sim, reference=reference,
                    events=events, controllers=controllers, n=n, flexible=flexible,
                    friction=friction, sensors=sensors, safety=safety)


def _safety(r: TableReader, n: int) -> dict:
    """[safety] of `twodof run` (runtime/safety.py): misses (consecutive missed deadlines,
    0: never), q_min, q_max (rad or m), qd_max (rad/s or m/s), stale (cycles), action
    ("zero", "hold", "stop"), kp, kd (the holding PD, N m/rad, N m s/rad), hold_time (s).
    Kept as the keys given; the run checks them against the robot."""
    out = {}
    for key in ("q_min", "q_max", "qd_max"):      # inf / -inf: no bound on that joint
        if r.has(key):
            out[key] = tuple(r.numbers(key, n, infinite=True).tolist())
    for key in ("kp", "kd"):
        if r.has(key):
            out[key] = tuple(r.numbers(key, n).tolist())
    for key in ("misses", "stale"):
        if r.has(key):
            v = r.number(key, nonneg=True)
            if v != int(v):
                raise r._err(key, f"must be a whole number, got {v!r}")
            out[key] = int(v)
    if r.has("hold_time"):
        out["hold_time"] = r.number("hold_time", nonneg=True)
    if r.has("action"):
        out["action"] = r.string("action", choices=("zero", "hold", "stop"))
    r.done()
    return out


def _sensors(r: TableReader, n: int, joint_types):
    """[sensors]: per joint (a number is every joint's) resolution (rad or m per count) or
    counts (per revolution, revolute joints), noise (rad or m), rate_limit (N m/s); delay
    (whole samples) and seed; see sim/sensors.py. A rate limit of 0 is none. A `source`
    string says where they come from."""
    from .sensors import SensorError, Sensors
    kw = {k: r.numbers(k, n, nonneg=True) for k in ("resolution", "counts", "noise",
                                                     "rate_limit") if r.has(k)}
    if "rate_limit" in kw:                 # 0 in a file: no limit on that joint
        kw["rate_limit"] = np.where(kw["rate_limit"] == 0, np.inf, kw["rate_limit"])
    for k in ("delay", "seed"):
        if r.has(k):
            v = r.number(k, nonneg=True)
            if v != int(v):
                raise ScenarioError(f"{r.origin}: [sensors] {k}: must be a whole number, got "
                                    f"{v!r}")
            kw[k] = int(v)
    r.string("source", "")
    r.done()
    s = Sensors(**kw)
    try:
        s.rows(n, joint_types)
    except SensorError as e:
        raise ScenarioError(f"{r.origin}: [sensors] {str(e).removeprefix('sensors ')}") \
            from None
    return s


def _friction(r: TableReader, n: int):
    """[friction]: per joint (a number is every joint's) viscous (N m s/rad), coulomb and
    static (N m; N for a prismatic joint), stribeck and band (rad/s or m/s); see
    sim/friction.py for the model. A `source` string says where the values come from."""
    from .friction import BAND, STRIBECK, Friction, FrictionError
    vals = {k: r.numbers(k, n, default=d, nonneg=True) for k, d in
            (("viscous", 0.0), ("coulomb", 0.0), ("static", None), ("stribeck", STRIBECK),
             ("band", BAND))}
    r.string("source", "")
    r.done()
    f = Friction(**{k: v for k, v in vals.items()})
    try:
        f.rows(1, n)
    except FrictionError as e:
        raise ScenarioError(f"{r.origin}: [friction] {str(e).removeprefix('friction ')}") \
            from None
    return f


# ------------------------------------------------------------------ building blocks

def build_plant(scn: Scenario):
    """The simulated robot."""
    return scn.robot.load(scn.robot.params)


class DesignContext:
    """What a controller kind needs to build a scenario's controllers: the joints, the
    design model and its joint models (computed once), the reference."""

    def __init__(self, scn: Scenario):
        self.scn = scn
        self.n = scn.n
        self.free = frozenset(j for j in range(scn.n) if j not in scn.locked)
        self.origin = scn.origin

    def design(self, fn, *args, **kwargs):
        """fn(*args, **kwargs), a design, once per distinct input (twodof.designer)."""
        return designer.cached(fn, *args, **kwargs)

    def design_robot(self):
        """The design model (nominal parameters, optional load)."""
        d = self.scn.design
        rob = self.scn.robot.load(d.params)
        return rob.with_load(*d.load) if d.load else rob

    def reference_frequency(self, j: int) -> float:
        sine = self.scn.reference.sinusoid()
        if sine is None:
            raise ScenarioError(f"{self.origin}: a sine-reference design needs a sine "
                                "[reference]")
        return float(sine[1][j])

    def plants(self) -> list:
        """(num, den) of each joint's design model."""
        d = self.scn.design
        if d.num is not None:
            return [(d.num, d.den)] * self.n
        rob = self.design_robot()
        rob = getattr(rob, "rigid", rob)          # a rigid design for a flexible robot
        out = [None] * self.n
        if "regulation" in d.mode:
            reg = designer.models(rob)
            for j, m in enumerate(d.mode):
                if m == "regulation":
                    out[j] = tuple(reg[j])
        if "sinusoid" in d.mode:
            sine = self.scn.reference.sinusoid()
            if sine is None:
                raise ScenarioError(f"{self.origin}: [design] mode 'sinusoid' needs a sine "
                                    "reference")
            sin = designer.models(rob, "sinusoid", amplitudes=sine[0], frequencies=sine[1])
            for j, m in enumerate(d.mode):
                if m == "sinusoid":
                    out[j] = tuple(sin[j])
        return out


def design_plants(scn: Scenario) -> list:
    """(num, den) of each joint's design model ([design]'s plant, or the joint models of
    the design robot: twodof.designer's cache, computed once per process)."""
    return DesignContext(scn).plants()


def entry_of(scn: Scenario, which: str) -> ControllerEntry:
    if which not in scn.controllers:
        raise ScenarioError(f"{scn.origin}: no [controllers.{which}] (has: "
                            f"{', '.join(scn.controllers)})")
    return scn.controllers[which]


def build_controllers(scn: Scenario, which: str = "2dof", sample_time: float | None = None):
    """The controllers of entry `which`: one per joint (None for locked joints), analog
    or digital as the scenario says, or digital at `sample_time` (s) when given; or one
    controller for the whole robot (a cascade)."""
    entry = entry_of(scn, which)
    kind = kinds.get(entry.kind)
    ctx = DesignContext(scn)
    try:
        built = kind.build(entry.spec, ctx)
    except TwoDOFError as e:
        if isinstance(e, ScenarioError):
            raise
        raise ScenarioError(f"{scn.origin}: [controllers.{which}] {e}") from None
    T = scn.sample_time if sample_time is None else float(sample_time)
    if not T:
        return built
    if not kind.per_joint:
        raise ScenarioError(f"{scn.origin}: [controllers.{which}] kind {kind.name!r} runs "
                            "analog only")
    try:
        return [None if c is None else ctx.design(kind.sampled, c, T, scn.simulation.
                                                  discretization) for c in built]
    except TwoDOFError as e:
        raise ScenarioError(f"{scn.origin}: [controllers.{which}] at T = {T:g} s: {e}") \
            from None


def simulate(scenario, controller: str = "2dof", *, progress=None, record_every=None,
             params: dict | None = None, on_diverge: str = "raise",
             duration: float | None = None, metrics_only: bool = False):
    """Run a scenario (name, path or Scenario) with one controller entry ("2dof", "pd",
    ...) or all of them ("all": a dict of results, in the file's order). `params`
    overrides plant parameters; arrays of shape (B,) simulate B variants in one call.
    `duration` (s) overrides the scenario's. Other friction (a sim.friction.Friction,
    per joint or per variant and joint): ``simulate(replace(scn, friction=f), ...)``."""
    scn = load_scenario(scenario)
    if controller == "all":
        return {c: simulate(scn, c, progress=progress, record_every=record_every, params=params,
                            on_diverge=on_diverge, duration=duration, metrics_only=metrics_only)
                for c in scn.controllers}
    entry = entry_of(scn, controller)
    plant = build_plant(scn)
    if params:
        try:
            plant = plant.with_params(**params)
        except TwoDOFError as e:
            raise ScenarioError(f"params: {e}") from None
    ctrls = build_controllers(scn, controller)
    plan = RunPlan(plant, ctrls, scn.reference,
                   duration=scn.duration if duration is None else duration, dt=scn.dt,
                   events=scn.events, torque_limit=scn.torque_limit, q0=scn.q0,
                   locked=scn.locked,
                   record_every=scn.simulation.record_every if record_every is None
                   else record_every,
                   metrics_only=metrics_only, on_diverge=on_diverge, scenario=scn.name,
                   start=scn.simulation.start,
                   friction=scn.friction, sensors=scn.sensors,
                   controller_name=controller, progress=progress)
    res = run(plan)
    res.meta.update(kind=entry.kind, label=entry.label)
    return res


def with_design(scn: Scenario, **changes) -> Scenario:
    """A copy of the scenario with [design] fields replaced (e.g. load=(0.6, 3.0))."""
    return replace(scn, design=replace(scn.design, **changes))


def with_controller(scn: Scenario, entry: str, **changes) -> Scenario:
    """A copy with fields of one controller entry's spec replaced."""
    e = entry_of(scn, entry)
    new = replace(e, spec=replace(e.spec, **changes))
    return replace(scn, controllers={**scn.controllers, entry: new})

