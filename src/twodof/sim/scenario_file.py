"""Reading a scenario file (TOML) table by table into the typed specs of
:mod:`twodof.sim.scenario_spec`; every error names the file, the table and the key."""

from __future__ import annotations

import os
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np

from .. import robots
from .._tables import TableReader
from ..control import kinds
from .events import Event, EventError
from .events import KINDS as EVENT_KINDS
from .friction import BAND, STRIBECK, Friction, FrictionError
from .references import KINDS as REFERENCE_KINDS
from .references import TrajectoryError
from .scenario_spec import (MAX_STEPS, ControllerEntry, DesignSpec, RobotSpec,
                            Scenario, ScenarioError, SimulationSpec)
from .sensors import SensorError, Sensors

__all__ = ["parse_scenario", "read_toml"]


def _reader(table, where, origin):
    return TableReader(table, where, origin, ScenarioError)


def read_toml(text, origin):
    """The tables of a scenario file's text (``tomllib``).

    Parameters
    ----------
    text : str
        The file's text.
    origin : str
        Where it came from (a path, or ``scenario 'NAME'``), for the error message.

    Returns
    -------
    dict

    Raises
    ------
    ScenarioError
        Not valid TOML (the first line of tomllib's message), or nested too deeply.
    """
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


def parse_scenario(data: dict, origin: str, stem: str) -> Scenario:
    """A :class:`~twodof.sim.scenario_spec.Scenario` of a scenario file's tables, each
    validated.

    The tables in their order of dependence: [robot] (which fixes the joint count n),
    [design], [simulation], [reference], [[events]], [controllers.*] (each parsed by its
    controller kind), then the optional [friction], [sensors] and [safety]. An unknown
    key is an error; the file's format is on the documentation's formats
    page.

    Parameters
    ----------
    data : dict
        The file's tables (:func:`read_toml`).
    origin : str
        Where it came from: an absolute path (relative paths in [robot] are resolved
        against its folder), or ``scenario 'NAME'`` for a shipped one; every error names
        it.
    stem : str
        The directory name its results go under.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        A missing, unknown or malformed table or key, naming the file, the table and the
        key: e.g. [robot] with neither or both of model and urdf, a robot it cannot load,
        a duration that is not a multiple of dt or of more than MAX_STEPS steps, an event
        after the end, a controller kind for another kind of robot, [sensors] without a
        sample_time, or sample_time with a flexible robot.
    """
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
