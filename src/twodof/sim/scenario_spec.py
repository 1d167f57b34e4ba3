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
    differ from the description the design uses.

    Attributes
    ----------
    model : str
        A robot name (:func:`twodof.robots.available`), a robot file's absolute path, or
        (for a URDF) the URDF's path.
    params : {"real", "nominal"} or dict
        The simulated plant's parameter set: "real", "nominal", or a dict of overrides
        of the nominal set.
    locked : tuple of int
        Joints held fixed, 0-based (the file numbers them from 1).
    torque_limit : ndarray, shape (n,), optional
        ``|u|`` at most this per joint, N m (N for a prismatic joint); None: no limit.
    urdf : str, optional
        The absolute path of a URDF file; None for a robot by name or file.
    lock : tuple of str
        The URDF joints held fixed, by name (removed from the model).
    mass_scale : tuple of float, optional
        Per link, the factor of its mass and rotational inertia in the real plant only
        (an arm from a URDF).
    """

    model: str                       #: a robot name, or the URDF path
    params: object = "real"          #: "real", "nominal" or a dict of overrides
    locked: tuple = ()               #: 0-based joints held fixed
    torque_limit: np.ndarray | None = None   #: per joint, N m or N
    urdf: str | None = None          #: absolute path of a URDF file
    lock: tuple = ()                 #: URDF joints held fixed (names)
    mass_scale: tuple | None = None  #: per link, real plant only

    def load(self, params="real"):
        """The robot with parameter set `params` ("real": the plant, with mass_scale).

        A URDF is read once per version of the file (path, mtime, size) and lock.

        Parameters
        ----------
        params : {"real", "nominal"} or dict
            The parameter set: "real" (the simulated plant, `mass_scale` applied),
            "nominal" (the design values), or a dict of overrides (arrays make a batch).

        Returns
        -------
        RigidRobot or FlexibleRobot

        Raises
        ------
        RobotError
            An unknown robot, a parameter set or value it refuses, a malformed robot
            file or URDF.
        OSError
            The URDF file cannot be found.
        """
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
    """[design]: the model the controllers are designed on.

    Attributes
    ----------
    params : {"nominal", "real"}
        The design robot's parameter set.
    mode : tuple of str
        Per joint, the joint model: "regulation" (2.8) or "sinusoid" (2.12).
    load : (float, float), optional
        (mL, JL) on the design model's end effector: kg and kg m².
    num, den : ndarray, optional
        An explicit plant c(s)/a(s) for every joint, highest power first, instead of
        the joint models.
    """

    params: str = "nominal"
    mode: tuple = ()                 #: per joint: "regulation" (2.8) or "sinusoid" (2.12)
    load: tuple | None = None        #: (mL, JL) on the design model
    num: np.ndarray | None = None    #: an explicit plant c(s)/a(s) for every joint
    den: np.ndarray | None = None


@dataclass(frozen=True)
class SimulationSpec:
    """[simulation]: the integration and sampling.

    Attributes
    ----------
    duration : float
        Simulated time, s: a multiple of `dt`.
    dt : float
        RK4 step, s.
    sample_time : float
        Period of the digital controllers, s, a multiple of `dt`; 0 for analog
        controllers.
    discretization : str
        The digital controllers' method of Table B.1: "impulse", "zoh", "forward",
        "backward", "tustin" or "matched".
    initial_q : ndarray, shape (n,), optional
        The initial joint positions, rad (m); None: the reference at t = 0.
    record_every : int
        Keep every k-th integration step of the trajectories.
    start : {"rest", "zero"}
        The controllers start holding the robot at its initial position ("rest") or
        from zero states ("zero").
    """

    duration: float
    dt: float
    sample_time: float = 0.0         #: s; 0 for analog controllers
    discretization: str = "tustin"
    initial_q: np.ndarray | None = None
    record_every: int = 1
    start: str = "rest"              #: controllers start holding the robot ("rest") or at zero


@dataclass(frozen=True)
class ControllerEntry:
    """One [controllers.<name>] table: its kind and the kind's typed spec.

    Attributes
    ----------
    name : str
        The entry's name (``<name>`` of the table).
    kind : str
        Its registered controller kind (:mod:`twodof.control.kinds`).
    spec : object
        The kind's typed spec of the table (e.g. :class:`twodof.control.kinds.pd.PDSpec`).
    label : str
        Its name in plots and tables.
    diverges : bool
        The run is expected to lose stability (a counter-example, sec. 5.2).
    """

    name: str
    kind: str
    spec: object
    label: str
    diverges: bool = False   # expected to lose stability (a counter-example, sec. 5.2)


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated experiment (see the module docstring).

    Attributes
    ----------
    name, title, figures : str
        The file's ``name``, ``title`` and ``figures`` (the dissertation's figures it
        reproduces, or "").
    origin : str
        Where it was read from: the file's absolute path, or ``scenario 'NAME'`` for a
        shipped one; errors name it.
    stem : str
        The file's stem: results go under this directory name.
    robot : RobotSpec
        [robot]: the simulated plant.
    design : DesignSpec
        [design]: the model the controllers are designed on.
    simulation : SimulationSpec
        [simulation]: the integration and sampling.
    reference : Reference
        [reference]: r(t) of every joint (:mod:`twodof.sim.references`).
    events : tuple of Event
        The [[events]] (:mod:`twodof.sim.events`), in the file's order.
    controllers : dict
        Entry name -> :class:`ControllerEntry`, in the file's order.
    n : int
        The robot's number of joints.
    flexible : bool
        Whether the robot has flexible joints (chapter 5's cascade kinds).
    friction : Friction, optional
        [friction] of the simulated plant (:mod:`twodof.sim.friction`), or None.
    sensors : Sensors, optional
        [sensors] of the sampled loop (:mod:`twodof.sim.sensors`), or None.
    safety : dict, optional
        [safety] of `twodof run` (:mod:`twodof.runtime.safety`), the keys as given, or
        None.
    """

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
    @property
    def duration(self) -> float:
        """[simulation] duration, s."""
        return self.simulation.duration

    @property
    def dt(self) -> float:
        """[simulation] dt, the RK4 step, s."""
        return self.simulation.dt

    @property
    def sample_time(self) -> float:
        """[simulation] sample_time, s; 0 for analog controllers."""
        return self.simulation.sample_time

    @property
    def q0(self):
        """[simulation] initial_q, rad (m), or None: the reference at t = 0."""
        return self.simulation.initial_q

    @property
    def locked(self) -> tuple:
        """[robot] locked: the joints held fixed, 0-based."""
        return self.robot.locked

    @property
    def torque_limit(self):
        """[robot] torque_limit per joint, N m (N), or None."""
        return self.robot.torque_limit

    @property
    def digital(self) -> bool:
        """Whether the controllers are digital (a sample_time > 0)."""
        return self.sample_time > 0
