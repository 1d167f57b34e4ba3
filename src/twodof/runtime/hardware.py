"""The hardware interface of the control loop, shaped like ros2_control's:
a robot exports *state interfaces* (per joint: position, velocity) that the
controller reads, and *command interfaces* (per joint: effort) that it
writes. Here that is two methods, ``read_state()`` and ``write_command()``.

The shipped implementation, :class:`SimulatedRobot`, is a robot model
stepped by the simulation engine: each ``write_command`` holds the torque
(zero-order hold) for one period and advances the plant, so a loop against it
is the bench experiment without the bench. Real hardware is a class of your own
with the members of :class:`HardwareInterface`, handed to
:class:`twodof.runtime.loop.ControlLoop`.

This is the interface of appendix C's ``Controller`` procedure (Main3.Mod), which
reads each joint's ``istValues.pos`` and ``istValues.speed`` and writes its
``outValues.force`` every period.
"""

from __future__ import annotations

import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol, runtime_checkable

import numpy as np
from numba import typeof

from ..control import kernels
from ..errors import TwoDOFError
from ..sim import layout
from ..sim.friction import FrictionError, no_friction
from ..sim.sensors import SensorError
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
    loop's safety policy takes a stamp that stops advancing for a stale sensor.

    Attributes
    ----------
    position : array_like, shape (n,)
        Joint positions, rad (m for a prismatic joint).
    velocity : array_like, shape (n,)
        Joint velocities, rad/s (m/s).
    stamp : object, optional
        What identifies the reading (compared with ``==`` to the previous one); None
        (the default): no stale-sensor check (the ``stale`` of
        :class:`twodof.runtime.safety.SafetyPolicy`).
    """

    position: np.ndarray
    velocity: np.ndarray
    stamp: object = None


@runtime_checkable
class HardwareInterface(Protocol):
    """What the control loop needs from a robot.

    A class with these three members (it need not subclass this one: it is a
    structural :class:`typing.Protocol`) drives a real robot in
    :class:`twodof.runtime.loop.ControlLoop`. Every cycle of period T the loop, in this
    order: waits for the cycle's absolute deadline (a real-time run), calls
    :meth:`read_state` once, computes the set-point and steps the controllers, logs the
    row, then calls :meth:`write_command` once. Both are called from the thread that
    runs :meth:`ControlLoop.run <twodof.runtime.loop.ControlLoop.run>`, with the
    garbage collector off and, in a real-time run, under the real-time set-up it was
    granted (SCHED_FIFO, CPU affinity, locked memory; :mod:`twodof.runtime.realtime`):
    their time counts in the cycle's, and a cycle whose work ends after the next
    deadline is a missed deadline, so they should not block beyond the hardware's own
    I/O.

    An exception raised by either ends the run: it propagates out of
    ``ControlLoop.run`` after the log is finished (the rows before it are kept). The
    loop sends no command after its last cycle (the end of the run, a signal, a safety
    stop after its hold time, or an error): what the actuators do then is up to the
    hardware and its driver.

    A loop against other hardware than :class:`SimulatedRobot` runs its cycles in
    Python, the known controller kinds stepped compiled (:mod:`twodof.runtime.cycle`);
    SimulatedRobot's ``compiled_cycle``, which runs whole cycles compiled, is internal.

    Parameters
    ----------
    *args, **kwargs
        Those of :class:`typing.Protocol`'s constructor: the protocol itself is not
        instantiated; your class has the constructor it needs.

    Attributes
    ----------
    joint_names : sequence of str
        One name per joint: their number is the loop's joint count n (read when the
        loop is made), and they head the log's columns unless the loop is given
        ``names``.

    References
    ----------
    Bisso (1999), appendix C.1 (Main3.Mod's ``Controller``).
    """

    joint_names: tuple

    def read_state(self) -> JointState:
        """The current positions and velocities.

        Called once per cycle, at its start (after the wait for its deadline).

        Returns
        -------
        JointState
            Or any object with the attributes ``position`` and ``velocity`` (n floats
            each, rad or m and rad/s or m/s; copied into the loop's arrays at once, so
            the hardware may reuse its own) and, optionally, ``stamp``. The loop
            checks them in the same cycle under its
            :class:`twodof.runtime.safety.SafetyPolicy`: a value that is not finite, a
            position outside its limits or a speed above its bound is a fault, and so
            is a ``stamp`` (other than None) equal to the previous reading's for
            ``stale`` cycles in a row.
        """

    def write_command(self, effort) -> None:
        """Joint torques (N m, or N for prismatic joints) to hold until the next write.

        Called once per cycle, after the cycle's row (with these torques) is logged:
        every command is logged before it is sent.

        Parameters
        ----------
        effort : ndarray, shape (n,)
            float64 torques per joint, N m (N): each joint's controller output (within
            its saturation), 0 for a joint without a controller, the safe action's
            after a fault. The loop's own buffer, overwritten in the next cycle: copy
            it to keep it. The loop does not check it further: refuse a value that is
            not finite (:class:`SimulatedRobot` raises :class:`HardwareError`).
        """


def _joint_values(v, n: int, name: str) -> np.ndarray:
    """n finite floats (zeros for None): the compiled core reads exactly n of each."""
    if v is None:
        return np.zeros(n)
    try:
        arr = np.array(v, float).reshape(-1)
    except (TypeError, ValueError):
        raise HardwareError(f"{name} must be {n} numbers, got {v!r}") from None
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise HardwareError(f"{name} must be {n} finite numbers (one per joint), got {v!r}")
    return arr


class SimulatedRobot:
    """A robot model as hardware: RK4 substeps of the simulation engine's compiled core.

    Parameters
    ----------
    robot : RigidRobot or FlexibleRobot
        The simulated plant (single robot, not a batch).
    period : float
        Control period T (s): each ``write_command`` advances the plant by T.
    substeps : int
        RK4 steps per period (an int ≥ 1).
    q0, qd0 : array_like, shape (n,), optional
        Initial joint positions (rad or m) and velocities (rad/s or m/s); default 0. A
        flexible robot's rotors start at the equilibrium of q0 with the speeds qd0.
    locked : sequence of int
        Joints held fixed (0-based).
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

    Attributes
    ----------
    robot : RigidRobot or FlexibleRobot
        The plant now (an event replaces it).
    joint_names : tuple of str
        The robot's joint names.
    period : float
        T, s.
    substeps : int
        RK4 steps per period.
    t : float
        The plant's time, s: a whole number of periods.
    free : ndarray of bool, shape (n,)
        False on the locked joints.

    Raises
    ------
    HardwareError
        A batch of robots; a period that is not > 0 or substeps that are not an
        integer ≥ 1; `q0` or `qd0` not n finite numbers, a locked joint that is not
        one of the robot's; friction or sensor parameters that their ``rows`` refuse (the
        message of their :class:`twodof.sim.friction.FrictionError` or
        :class:`twodof.sim.sensors.SensorError`).

    Notes
    -----
    The constructor compiles the run-time core for the robot's kind (or loads it from
    the cache, :func:`rt_for`), so that the first cycle of a real-time loop does not.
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
        q = _joint_values(q0, n, "q0")
        qd = _joint_values(qd0, n, "qd0")
        blocks = [q, qd]
        if robot.FLEXIBLE:
            blocks += [np.asarray(robot.equilibrium_rotor(q), float), qd.copy()]
        self._x = np.ascontiguousarray(np.concatenate(blocks))[None, :]
        self.free = np.ones(n, np.bool_)
        for j in locked:
            if not (isinstance(j, (int, np.integer)) and 0 <= j < n):
                raise HardwareError(f"locked joint {j!r} is not one of 0..{n - 1}")
            self.free[j] = False
        self.t = 0.0
        self._events = sorted(events, key=lambda e: e.t)
        self._td = np.zeros((1, n))
        try:
            self._fr = no_friction(1, n) if friction is None else friction.rows(1, n)
        except FrictionError as e:
            raise HardwareError(str(e)) from None
        self._plant()
        self._sens = None
        if sensors is not None:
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
        """The plant's joint positions now (rad or m): the true ones, not a sensor's
        reading; a view of the state (it changes with the next write)."""
        return self._x[0, :self._n]

    @property
    def qd(self) -> np.ndarray:
        """The plant's joint velocities now (rad/s or m/s): a view, as :attr:`q`."""
        return self._x[0, self._n:2 * self._n]

    def read_state(self) -> JointState:
        """The joint state, as the sensors report it.

        Without `sensors`: copies of the true positions and velocities. With them: the
        positions quantized to the resolution (Δ round(q/Δ)) plus the seeded noise, and
        as velocities the backward difference of those readings over one period (0 at
        the first read): one read per period is assumed.

        Returns
        -------
        JointState
            Positions (rad or m) and velocities (rad/s or m/s); no stamp.
        """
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
        """Hold `effort` for one period: the events due, then the plant advanced by T.

        First the events whose time is at or before the start of this period are
        applied (each applies itself, as in the engine); with `sensors`, the command
        then goes through the delay line and the rate limit; the plant is integrated
        over the period (`substeps` RK4 steps) under the constant torque, and ``t``
        advances by T.

        Parameters
        ----------
        effort : array_like, shape (n,)
            Joint torques, N m (N for a prismatic joint).

        Raises
        ------
        HardwareError
            `effort` not of n values (nothing is done); a torque reaching the plant
            that is not finite (with a delay, d writes after it was commanded; the
            plant is not advanced, the events due have been applied); or the plant
            diverged (a state bound left or a value not finite; once diverged, every
            later write raises it).
        RobotError, EventError
            An event whose values the robot refuses.
        """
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
    kind: runtime/rt_core.py specialized on the engine compiled for the same kind.

    numba compiles it at its first call for a new kind (10-60 s), later runs load it
    from the cache (:mod:`twodof.specialize`).

    Parameters
    ----------
    kind : twodof.robots.registry.RobotKind
        The robot kind (a robot's ``kind``).
    flexible : bool
        Spong's flexible-joint plant form.
    n : int
        Joints.

    Returns
    -------
    module
        The generated module (:func:`twodof.specialize.specialized`).
    """
    engine = engine_for(kind, flexible, n)
    return specialized(_RT_TEMPLATE, kind, role="rt", entry="hold_into", flexible=flexible,
                       n=n, depends=[kernels.__file__],
                       modules={"twodof.sim.core": engine.__name__},
                       what="the run-time loop")


def entry(f, args):
    """The compiled entry point of numba dispatcher `f` for the types of `args`
    (compiled, or loaded from the cache, if needed). Called directly it skips numba's
    dispatch, which would type every array of the nested tuples again at each call
    (~10 us a cycle); the arguments must then keep exactly these types.

    Parameters
    ----------
    f : numba dispatcher
        A ``@njit`` function.
    args : tuple
        Arguments of a call, whose numba types (``numba.typeof``) select the
        signature.

    Returns
    -------
    callable
        The compiled function for that signature; it does not check its arguments'
        types.

    Raises
    ------
    Exception
        numba's typing or lowering error when `f` does not compile for these types
        (not a twodof error).
    """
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
