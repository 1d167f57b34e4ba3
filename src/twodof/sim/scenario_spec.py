"""What a scenario is: its specs (robot, design model, simulation, controller entries) as
typed, immutable data; :mod:`twodof.sim.scenario_file` reads them from a file and
:mod:`twodof.sim.scenario` turns them into a plant, controllers and a run."""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass, field

import numpy as np

from .. import robots
from ..errors import TwoDOFError

__all__ = ["ScenarioError", "Scenario", "RobotSpec", "DesignSpec", "SimulationSpec",
           "ControllerEntry", "MAX_STEPS", "MAX_BYTES"]

#: the most integration steps (duration / dt) a scenario may ask for: 10^8 steps of a
#: 4-joint robot are minutes of compute and ~10 GB of trajectories
MAX_STEPS = 10**8
#: the largest scenario file read
MAX_BYTES = 1 << 20


class ScenarioError(TwoDOFError, ValueError):
    """A scenario is unknown or its file is malformed."""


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
