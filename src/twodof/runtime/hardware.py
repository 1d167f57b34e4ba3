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

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np

from ..errors import TwoDOFError
from ..sim import layout
from ..sim.specialize import engine_for
from ..specialize import specialized
from .rt_layout import RT_PERIOD, RT_TEV, RT_THW

__all__ = ["JointState", "HardwareInterface", "SimulatedRobot", "HardwareError"]


class HardwareError(TwoDOFError, RuntimeError):
    """The hardware (or its simulation) failed."""


@dataclass(frozen=True)
class JointState:
    """The state interfaces: joint positions (rad or m) and velocities (rad/s or m/s),
    and optionally the reading's `stamp` (a sequence number or the sensor's time): the
    loop's safety policy takes a stamp that stops advancing for a stale sensor."""

    position: np.ndarray
    velocity: np.ndarray
    stamp: object = None


@runtime_checkable
class HardwareInterface(Protocol):
    """What the control loop needs from a robot."""

    joint_names: tuple

    def read_state(self) -> JointState:
        """The current positions and velocities."""

    def write_command(self, effort) -> None:
        """Joint torques (N m, or N for prismatic joints) to hold until the next write."""


class SimulatedRobot:
    """A robot model as hardware: RK4 substeps of the simulation engine's compiled core.

    Parameters
    ----------
    robot : RigidRobot or FlexibleRobot
        The simulated plant (single robot, not a batch).
    period : float
        Control period T (s): each ``write_command`` advances the plant by T.
    substeps : int
        RK4 steps per period.
    q0, qd0 : initial state; locked : joints held fixed (0-based).
    events : sequence of twodof.sim.Event
        Loads, disturbances (Td of (2.1)) and parameter changes, applied at the first
        period that starts at or after their time (each event applies itself, as in
        the engine).
    friction : twodof.sim.Friction, optional
        Joint friction, as in the simulation engine.
    sensors : twodof.sim.sensors.Sensors, optional
        What ``read_state`` reports (encoder resolution, noise, the speed by backward
        difference) and what ``write_command`` applies (delay, rate limit), as the
        engine's sampled loop does (one read and one write per period).
    """

    def __init__(self, robot, period: float, substeps: int = 1, q0=None, qd0=None,
                 locked=(), events=(), friction=None, sensors=None):
        if robot.batch_shape:
            raise HardwareError("a simulated robot is one robot, not a batch")
        if not period > 0 or not (isinstance(substeps, int) and substeps >= 1):
            raise HardwareError("period must be > 0 and substeps an integer >= 1")
        n = self._n = robot.n
        self.robot = robot
        self.joint_names = tuple(robot.joint_names)
        self.period, self.substeps = float(period), substeps
        q = np.zeros(n) if q0 is None else np.array(q0, float)
        qd = np.zeros(n) if qd0 is None else np.array(qd0, float)
        blocks = [q, qd]
        if robot.FLEXIBLE:
            blocks += [np.asarray(robot.equilibrium_rotor(q), float), qd.copy()]
        self._x = np.ascontiguousarray(np.concatenate(blocks))[None, :]
        self.free = np.ones(n, np.bool_)
        for j in locked:
            self.free[j] = False
        self.t = 0.0
        self._events = sorted(events, key=lambda e: e.t)
        self._td = np.zeros((1, n))
        from ..sim.friction import FrictionError, no_friction
        try:
            self._fr = no_friction(1, n) if friction is None else friction.rows(1, n)
        except FrictionError as e:
            raise HardwareError(str(e)) from None
        self._plant()
        self._sens = None
        if sensors is not None:
            from ..sim.sensors import SensorError
            try:
                rows = sensors.rows(n, getattr(robot, "rigid", robot).joint_types)
            except SensorError as e:
                raise HardwareError(str(e)) from None
            self._sens = (rows, int(sensors.delay), np.random.default_rng(sensors.seed))
            self._yprev, self._line, self._uprev, self._k = None, [], np.zeros(n), 0
        self._uhold = np.zeros((1, n))
        self._status = np.zeros((1, 3), np.int64)
        self._rt = rt_for(robot.kind, bool(robot.FLEXIBLE), n)
        self._u0 = np.zeros(n)
        # compile (or load) the core now, not in the first cycle of a real-time loop
        self._hold()

    def _plant(self):
        # copies: the robot's rows may be read-only, and an event writes into these
        P, K, J = (np.array(a, float, order="C") for a in self.robot.engine_rows(1))
        old = getattr(self, "_p", None)
        if getattr(self, "_work", None) is not None and all(
                a.shape == b.shape and a.dtype == b.dtype
                for a, b in ((old.P, P), (old.K, K), (old.J, J), (old.TD, self._td))):
            # an event: the kept work arrays refer to these rows, so they take the new
            # values in place (making the work again, and typing it for the compiled
            # entries, would cost ~3 ms inside the cycle)
            old.P[...], old.K[...], old.J[...] = P, K, J
            if old.TD is not self._td:
                old.TD[...] = self._td
                self._td = old.TD
            return
        self._p = layout.Plant(P, K, J, self._td, self.free, self.robot.nconst, self._fr,
                               None, 0, 0)
        self._work = None                   # the core's work arrays: made again for them

    def _span(self, t0):
        return (t0, self.period / self.substeps, self.substeps)

    def _hold(self):
        """The core's work arrays for this robot's state (hold_work: made once per plant,
        an event writes its rows into them) and the compiled entry of hold_into for
        their types."""
        if self._work is None:
            p = self._p
            self._work = self._rt.hold_work((p.P, p.K, p.J, p.TD), p.free, p.nconst,
                                                (self._x, self._uhold, self._status),
                                                self._span(0.0), p.FR)
            self._hold_into = entry(self._rt.hold_into,
                                    (self._work, self._u0, self._span(0.0)))
        return self._work

    def _advance(self, t0, u):
        """One period of the plant from t0 under the torques u; False if one is not
        finite."""
        if u.dtype != np.float64 or u.shape != (self._n,) or not u.flags.c_contiguous:
            # the compiled entry takes its argument types on trust
            raise HardwareError(f"command must be {self._n} float64 torques, got {u!r}")
        return self._hold_into(self._hold(), u, self._span(t0))

    def _actuate(self, u):
        """Delay and rate limit of the commanded torques (sim/sensors.py)."""
        rows, d, _ = self._sens
        if d:
            if self._k == 0:
                self._line = [u.copy() for _ in range(d)]
            self._line.append(u.copy())
            u = self._line.pop(0)
        r = rows[:, 2] * self.period
        if self._k > 0:
            u = np.minimum(np.maximum(u, self._uprev - r), self._uprev + r)
        self._uprev = np.array(u, float)
        self._k += 1
        return np.ascontiguousarray(u)

    @property
    def q(self) -> np.ndarray:
        return self._x[0, :self._n]

    @property
    def qd(self) -> np.ndarray:
        return self._x[0, self._n:2 * self._n]

    def read_state(self) -> JointState:
        x, n = self._x[0], self._n
        if self._sens is None:
            return JointState(x[:n].copy(), x[n:2 * n].copy())
        rows, _, rng = self._sens
        y = x[:n].copy()
        res, noise = rows[:, 0], rows[:, 1]
        q = res > 0
        y[q] = res[q] * np.floor(y[q] / res[q] + 0.5)
        if np.any(noise > 0):
            y = y + noise * rng.standard_normal(n)
        v = np.zeros(n) if self._yprev is None else (y - self._yprev) / self.period
        self._yprev = y
        return JointState(y, v)

    def _apply_events(self):
        """The events due at the start of this period (each applies itself, as in the
        engine); the plant's rows are rebuilt once if any did."""
        if self._events and self._events[0].t <= self.t + 1e-12:
            while self._events and self._events[0].t <= self.t + 1e-12:
                self.robot, self._td = self._events.pop(0).apply(self.robot, self._td)
            self._plant()

    def compiled_cycle(self):
        """The loop's cycles in one compiled call, waits included (read, controllers, log
        row, one period of the plant: rt_core.rt_block), or None where it does not apply:
        simulated sensors (their reading is done here, in Python), or a subclass that
        reads or writes differently (a test injecting a fault)."""
        if self._sens is not None or type(self).read_state is not SimulatedRobot.read_state \
                or type(self).write_command is not SimulatedRobot.write_command or \
                not sys.platform.startswith("linux"):   # its clock is Linux's clock_nanosleep
            return None
        return _CompiledCycle(self)

    def write_command(self, effort) -> None:
        u = np.ascontiguousarray(effort, dtype=float)
        if u.shape != (self._n,):
            raise HardwareError(f"command must be {self._n} finite torques, got {effort!r}")
        self._apply_events()
        if self._sens is not None:
            u = self._actuate(u)
        if not self._advance(self.t, u):
            raise HardwareError(f"command must be {self._n} finite torques, got {effort!r}")
        self.t += self.period
        if self._status[0, 0]:          # the core's check: a bound left, or not finite
            raise HardwareError(f"the simulated robot diverged at t = {self.t:.4f} s")


_RT_TEMPLATE = Path(__file__).with_name("rt_core.py")


def rt_for(kind, flexible: bool, n: int):
    """The run-time loop's compiled module (hold_work, hold_into, rt_block) of a robot
    kind: runtime/rt_core.py specialized on the engine compiled for the same kind."""
    from ..control import kernels
    engine = engine_for(kind, flexible, n)
    return specialized(_RT_TEMPLATE, kind, role="rt", entry="hold_into", flexible=flexible,
                       n=n, depends=[kernels.__file__],
                       modules={"twodof.sim.core": engine.__name__},
                       what="the run-time loop")


def entry(f, args):
    """The compiled entry point of numba dispatcher `f` for the types of `args`
    (compiled, or loaded from the cache, if needed). Called directly it skips numba's
    dispatch, which would type every array of the nested tuples again at each call
    (~10 us a cycle); the arguments must then keep exactly these types."""
    from numba import typeof
    sig = tuple(typeof(a) for a in args)
    if sig not in f.overloads:
        f.compile(sig)
    return f.overloads[sig].entry_point


class _CompiledCycle:
    """SimulatedRobot's side of the compiled loop (rt_core.rt_block): events (loads,
    disturbances) are applied here between two blocks, as write_command applies them."""

    def __init__(self, hw: SimulatedRobot):
        self.hw = hw
        self._for = None                   # the work arrays rt_block's entry was made for

    def position(self) -> np.ndarray:
        return self.hw.q

    def warm(self, bank, io, ist, fst):
        """Compile (or load) rt_block for these argument types before the first deadline;
        nothing runs: the robot, the bank and the log stay as they are."""
        self._for = None
        self._entry(bank, io, ist, fst)

    def _entry(self, bank, io, ist, fst):
        hw = self.hw
        work = hw._hold()
        if work is not self._for:          # the run's own arrays keep their types
            self.rt_block = entry(hw._rt.rt_block, (work, bank, io, ist, fst))
            self._for = work
        return work

    def block(self, bank, io, ist, fst) -> int:
        """Cycles ist[RT_K] .. ist[RT_STOP] - 1, or fewer (rt_block's return says why: -2,
        the plant diverged, is the caller's to raise, after it has counted the cycles
        done)."""
        hw = self.hw
        hw._apply_events()
        work = self._entry(bank, io, ist, fst)
        fst[RT_THW], fst[RT_PERIOD] = hw.t, hw.period
        fst[RT_TEV] = hw._events[0].t if hw._events else np.inf
        ret = self.rt_block(work, bank, io, ist, fst)
        hw.t = float(fst[RT_THW])
        return ret
