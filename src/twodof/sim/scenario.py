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
    """The TOML text of a shipped scenario (a starting point for one's own)."""
    return _pkg_dir().joinpath(f"{name}.toml").read_text()


@functools.cache
def available() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.name[:-5] for p in _pkg_dir().iterdir() if p.name.endswith(".toml"))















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
    return parse_scenario(read_toml(text, f"scenario {name!r}"), f"scenario {name!r}", name)


@functools.lru_cache(maxsize=64)
def _from_file(path: str, mtime_ns: int, size: int) -> Scenario:
    """A scenario file, parsed once per version of it (path, mtime, size)."""
    text = read_limited(path, MAX_BYTES, ScenarioError)
    return parse_scenario(read_toml(text, path), path, Path(path).stem)
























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

