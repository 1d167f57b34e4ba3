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
from dataclasses import replace
from importlib import resources
from pathlib import Path


from .._io import read_limited
from ..control import kinds
from ..errors import TwoDOFError
from .. import designer
from .engine import RunPlan, run
from .scenario_file import parse_scenario, read_toml
# the specs are this module's public names too
from .scenario_spec import (MAX_BYTES, MAX_STEPS, ControllerEntry, DesignSpec,  # noqa: F401
                            RobotSpec, Scenario, ScenarioError, SimulationSpec)

__all__ = ["ScenarioError", "Scenario", "RobotSpec", "DesignSpec", "SimulationSpec",
           "ControllerEntry", "DesignContext", "design_plants", "available", "load_scenario",
           "build_plant", "build_controllers", "simulate", "shipped_text", "MAX_STEPS"]





def _pkg_dir():
    return resources.files("twodof").joinpath("scenarios")


def shipped_text(name: str) -> str:
    """The TOML text of a shipped scenario (a starting point for one's own).

    Parameters
    ----------
    name : str
        A shipped scenario's name (:func:`available`).

    Returns
    -------
    str

    Raises
    ------
    OSError
        No shipped scenario of that name (FileNotFoundError).
    """
    return _pkg_dir().joinpath(f"{name}.toml").read_text()


@functools.cache
def available() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.name[:-5] for p in _pkg_dir().iterdir() if p.name.endswith(".toml"))















# ------------------------------------------------------------------ reading

def load_scenario(spec) -> Scenario:
    """A shipped scenario by name, or a scenario file by path.

    A file is parsed once per version of it (path, mtime, size), a shipped scenario
    once per process; the result is immutable.

    Parameters
    ----------
    spec : str, path or Scenario
        A shipped scenario's name (:func:`available`), the path of a scenario file
        (.toml), or a Scenario (returned as it is).

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        Neither a name nor a path, an unknown name, a file that cannot be read (missing,
        larger than MAX_BYTES, not UTF-8) or that is malformed
        (:func:`twodof.sim.scenario_file.parse_scenario`).
    """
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
    return parse_scenario(read_toml(text, f"scenario {name!r}"), f"scenario {name!r}", name)


@functools.lru_cache(maxsize=64)
def _from_file(path: str, mtime_ns: int, size: int) -> Scenario:
    """A scenario file, parsed once per version of it (path, mtime, size)."""
    text = read_limited(path, MAX_BYTES, ScenarioError)
    return parse_scenario(read_toml(text, path), path, Path(path).stem)
























# ------------------------------------------------------------------ building blocks

def build_plant(scn: Scenario):
    """The simulated robot: [robot] with its parameter set (``params``, "real" by default).

    Parameters
    ----------
    scn : Scenario
        The scenario.

    Returns
    -------
    RigidRobot or FlexibleRobot

    Raises
    ------
    RobotError
        The robot or its parameter set cannot be loaded.
    """
    return scn.robot.load(scn.robot.params)


class DesignContext:
    """What a controller kind needs to build a scenario's controllers: the joints, the
    design model and its joint models (computed once), the reference.

    Parameters
    ----------
    scn : Scenario
        The scenario.

    Attributes
    ----------
    scn : Scenario
        The scenario.
    n : int
        Its number of joints.
    free : frozenset of int
        The joints not locked, 0-based.
    origin : str
        The scenario's origin, for error messages.
    """

    def __init__(self, scn: Scenario):
        self.scn = scn
        self.n = scn.n
        self.free = frozenset(j for j in range(scn.n) if j not in scn.locked)
        self.origin = scn.origin

    def design(self, fn, *args, **kwargs):
        """fn(*args, **kwargs), a design, once per distinct input (twodof.designer).

        Parameters
        ----------
        fn : callable
            A pure function of its arguments with an immutable result.
        *args, **kwargs
            Its arguments.

        Returns
        -------
        object
            :func:`twodof.designer.cached` of the call.
        """
        return designer.cached(fn, *args, **kwargs)

    def design_robot(self):
        """The design model (nominal parameters, optional load)."""
        d = self.scn.design
        rob = self.scn.robot.load(d.params)
        return rob.with_load(*d.load) if d.load else rob

    def reference_frequency(self, j: int) -> float:
        """The sine reference's frequency of joint `j`, rad/s: w0 of p_r = s² + w0².

        Parameters
        ----------
        j : int
            The joint, 0-based.

        Returns
        -------
        float

        Raises
        ------
        ScenarioError
            The scenario's [reference] is no sine.
        """
        sine = self.scn.reference.sinusoid()
        if sine is None:
            raise ScenarioError(f"{self.origin}: a sine-reference design needs a sine "
                                "[reference]")
        return float(sine[1][j])

    def plants(self) -> list:
        """(num, den) of each joint's design model.

        [design]'s explicit plant for every joint, or per joint its mode's model of the
        design robot (its rigid model for a flexible robot): regulation (2.8) or
        sinusoid (2.12) with the sine reference's amplitudes and frequencies.

        Returns
        -------
        list of (ndarray, ndarray)
            Highest power first, one per joint.

        Raises
        ------
        ScenarioError
            A "sinusoid" mode without a sine reference.
        LinearizeError
            The joint models cannot be made.
        """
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
    the design robot: twodof.designer's cache, computed once per process).

    Parameters
    ----------
    scn : Scenario
        The scenario.

    Returns
    -------
    list of (ndarray, ndarray)
        One (c(s), a(s)) per joint, highest power first (:meth:`DesignContext.plants`).

    Raises
    ------
    ScenarioError
        A "sinusoid" mode without a sine reference.
    LinearizeError
        The joint models cannot be made.

    References
    ----------
    Bisso (1999), sec. 2.2, (2.8), (2.12).
    """
    return DesignContext(scn).plants()


def entry_of(scn: Scenario, which: str) -> ControllerEntry:
    """The scenario's controller entry `which`.

    Parameters
    ----------
    scn : Scenario
        The scenario.
    which : str
        An entry's name, e.g. "2dof" ([controllers.2dof]).

    Returns
    -------
    ControllerEntry

    Raises
    ------
    ScenarioError
        The scenario has no such entry (the message lists those it has).
    """
    if which not in scn.controllers:
        raise ScenarioError(f"{scn.origin}: no [controllers.{which}] (has: "
                            f"{', '.join(scn.controllers)})")
    return scn.controllers[which]


def build_controllers(scn: Scenario, which: str = "2dof", sample_time: float | None = None):
    """The controllers of entry `which`: one per joint (None for locked joints), analog
    or digital as the scenario says, or digital at `sample_time` (s) when given; or one
    controller for the whole robot (a cascade).

    Designed by the entry's controller kind on the design model; made digital by the
    kind's own ``sampled`` (the scenario's discretization for a 2DOF, (B.4) for a PD,
    (B.6) for a PID). Designs are cached (:func:`twodof.designer.cached`).

    Parameters
    ----------
    scn : Scenario
        The scenario.
    which : str
        The controller entry, e.g. "2dof", "pd", "pid".
    sample_time : float, optional
        Make them digital at this period, s, whatever [simulation] says; default the
        scenario's sample_time (0: analog).

    Returns
    -------
    list or object
        Per joint a controller (analog or digital) or None for a locked joint; or the
        cascade controller of a flexible robot (analog only).

    Raises
    ------
    ScenarioError
        No such entry; a design that fails (the message names the entry and the
        library's reason, and the period for a digital one); a digital period asked of a
        kind that runs analog only.

    References
    ----------
    Bisso (1999), appendix B, Table B.1, (B.4), (B.6).
    """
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
    per joint or per variant and joint): ``simulate(replace(scn, friction=f), ...)``.

    The simulated plant (:func:`build_plant`, with `params`) runs in closed loop with
    the entry's controllers (:func:`build_controllers`), the scenario's reference,
    events, torque limits, locked joints, friction and sensors
    (:func:`twodof.sim.engine.run`).

    Parameters
    ----------
    scenario : str, path or Scenario
        As :func:`load_scenario` takes it.
    controller : str
        A controller entry of the scenario, or "all".
    progress : callable(fraction), optional
        Told the fraction of the run done.
    record_every : int, optional
        Keep every k-th integration step of the trajectories (default: [simulation]'s).
    params : dict, optional
        Plant parameters overriding the simulated plant's (``with_params`` of the
        robot); arrays of shape (B,) make B variants.
    on_diverge : {"raise", "mark"}
        A variant whose state leaves its bounds: raise SimulationDiverged, or mark it
        in ``result.status`` (its trajectories NaN from there on).
    duration : float, optional
        Simulated time, s (default the scenario's).
    metrics_only : bool
        Keep no trajectories, only the metrics (computed on every step).

    Returns
    -------
    SimResult or dict
        The run's result (its ``meta`` with the entry's ``kind`` and ``label``); for
        "all", entry name -> SimResult in the file's order.

    Raises
    ------
    ScenarioError
        An unknown scenario or entry, `params` the plant refuses, or a design that
        fails.
    SimulationDiverged
        With ``on_diverge="raise"``: the closed loop diverged.
    SimulationError
        A run the engine refuses (e.g. analog and digital controllers mixed).
    """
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
    """A copy of the scenario with [design] fields replaced (e.g. load=(0.6, 3.0)).

    Parameters
    ----------
    scn : Scenario
        The scenario.
    **changes
        Fields of :class:`DesignSpec` (params, mode, load, num, den) and their new
        values; not validated here.

    Returns
    -------
    Scenario

    Raises
    ------
    TypeError
        A name that is not a field of DesignSpec.
    """
    return replace(scn, design=replace(scn.design, **changes))


def with_controller(scn: Scenario, entry: str, **changes) -> Scenario:
    """A copy with fields of one controller entry's spec replaced.

    Parameters
    ----------
    scn : Scenario
        The scenario.
    entry : str
        The controller entry, e.g. "2dof".
    **changes
        Fields of the entry's spec (its kind's, e.g. ``rho``, ``sigma`` of
        :class:`twodof.control.kinds.tdof.TwoDOFSpec`) and their new values; not
        validated here.

    Returns
    -------
    Scenario

    Raises
    ------
    ScenarioError
        The scenario has no such entry.
    TypeError
        A name that is not a field of the spec.
    """
    e = entry_of(scn, entry)
    new = replace(e, spec=replace(e.spec, **changes))
    return replace(scn, controllers={**scn.controllers, entry: new})

