"""The hardware interface of the control loop, shaped like ros2_control's:
a robot exports *state interfaces* (per joint: position, velocity) that the
controller reads, and *command interfaces* (per joint: effort) that it
writes. Here that is two methods, ``read_state()`` and ``write_command()``.

The shipped implementation, :class:`SimulatedRobot`, is a robot model
stepped by the simulation engine: each ``write_command`` holds the torque
(zero-order hold) for one period and advances the plant, so a loop against it
is the bench experiment without the bench.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import TwoDOFError
from ..robots.base import RigidRobot
from ..sim import kernel

__all__ = ["JointState", "HardwareInterface", "SimulatedRobot", "HardwareError"]


class HardwareError(TwoDOFError, RuntimeError):
    """The hardware (or its simulation) failed."""


@dataclass(frozen=True)
class JointState:
    """The state interfaces: joint positions (rad or m) and velocities (rad/s or m/s)."""

    position: np.ndarray
    velocity: np.ndarray


@runtime_checkable
class HardwareInterface(Protocol):
    """What the control loop needs from a robot."""

    joint_names: tuple

    def read_state(self) -> JointState:
        """The current positions and velocities."""

    def write_command(self, effort) -> None:
        """Joint torques (N m, or N for prismatic joints) to hold until the next write."""


class SimulatedRobot:
    """A rigid robot model as hardware: RK4 substeps of the engine's plant kernel.

    Parameters
    ----------
    robot : RigidRobot
        The simulated plant (single robot, not a batch).
    period : float
        Control period T (s): each ``write_command`` advances the plant by T.
    substeps : int
        RK4 steps per period.
    q0, qd0 : initial state; locked : joints held fixed (0-based).
    events : sequence of twodof.sim.Event
        Loads, disturbances (Td of (2.1)) and parameter changes, applied at the first
        period that starts at or after their time.
    """

    def __init__(self, robot: RigidRobot, period: float, substeps: int = 1, q0=None, qd0=None,
                 locked=(), events=()):
        if robot.batch_shape:
            raise HardwareError("a simulated robot is one robot, not a batch")
        if not period > 0 or not (isinstance(substeps, int) and substeps >= 1):
            raise HardwareError("period must be > 0 and substeps an integer >= 1")
        n = robot.n
        self.robot = robot
        self.joint_names = tuple(robot.joint_names)
        self.period, self.substeps = float(period), substeps
        self.q = np.zeros(n) if q0 is None else np.array(q0, float)
        self.qd = np.zeros(n) if qd0 is None else np.array(qd0, float)
        self.free = np.ones(n, np.bool_)
        for j in locked:
            self.free[j] = False
        self.t = 0.0
        self._p = np.ascontiguousarray(robot.param_matrix(()), dtype=float)
        self._events = sorted(events, key=lambda e: e.t)
        self._td = np.zeros(n)
        # compile (or load) the kernel now, not in the first cycle of a real-time loop
        kernel.advance(robot.KIND, self._p, 0.0, self.q.copy(), self.qd.copy(), np.zeros(n),
                       self._td, self.free, period / substeps, 1)

    def read_state(self) -> JointState:
        return JointState(self.q.copy(), self.qd.copy())

    def write_command(self, effort) -> None:
        u = np.ascontiguousarray(effort, dtype=float)
        if u.shape != self.q.shape or not np.all(np.isfinite(u)):
            raise HardwareError(f"command must be {self.q.size} finite torques, got {effort!r}")
        while self._events and self._events[0].t <= self.t + 1e-12:
            ev = self._events.pop(0)
            if ev.kind == "disturbance":
                self._td = np.broadcast_to(np.asarray(ev.values["torque"], float),
                                           self.q.shape).copy()
            else:
                self.robot = (self.robot.with_load(ev.values["mL"], ev.values["JL"])
                              if ev.kind == "load" else self.robot.with_params(**ev.values))
                self._p = np.ascontiguousarray(self.robot.param_matrix(()), dtype=float)
        dt = self.period / self.substeps
        kernel.advance(self.robot.KIND, self._p, self.t, self.q, self.qd, u, self._td, self.free,
                       dt, self.substeps)
        self.t += self.period
        if not (np.all(np.abs(self.q) < kernel.QMAX) and np.all(np.isfinite(self.qd))):
            raise HardwareError(f"the simulated robot diverged at t = {self.t:.4f} s")
