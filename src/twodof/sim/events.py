"""Events: something that happens to the simulated robot at a time t (s).

An event applies itself: ``event.apply(robot, td)`` returns the robot and the
input disturbance Td of (2.1) from t on. The simulation engine and the
run-time loop's simulated hardware both use this, so an event means the same
in both. A kind registers itself (:class:`EventKind`, :func:`register`): how its
[[events]] table gives its values and what it does; the scenario reader asks
:data:`KINDS`, so a new kind is one class in one module.

A scenario's ``[[events]]`` tables (in any order: they are applied in time order) each
have ``t`` (s, ≥ 0, at most the run's duration) and ``kind``, and the kind's keys:

- ``load`` (:class:`Load`): ``mL`` (kg) and ``JL`` (kg m²), a payload at the end
  effector;
- ``disturbance`` (:class:`Disturbance`): ``torque`` (N m, or N for a prismatic joint;
  one number for every joint or one per joint), a step input disturbance Td of (2.1);
- ``params`` (:class:`Params`): ``values``, a table of robot parameter names and their
  new values (in the units of the robot's parameter file).

The engine applies an event at the integration step nearest its time
(round(t / dt)); the simulated hardware of ``twodof run`` at the first period that
starts at or after it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import TwoDOFError

__all__ = ["Event", "EventError", "EventKind", "KINDS", "register"]


class EventError(TwoDOFError, ValueError):
    """An event is of an unknown kind or has bad values."""


class EventKind:
    """An event kind: how a scenario's [[events]] table gives its values, and what it does
    to the robot. Subclass, set `name`, and :func:`register` an instance.

    Attributes
    ----------
    name : str
        The kind's name, the ``kind`` of an ``[[events]]`` table (class attribute).
    """

    name = ""

    def read(self, r, n: int, sub) -> dict:
        """The values from the event's table `r` (a TableReader) for n joints; `sub(table,
        where)` reads a nested table.

        ``t`` and ``kind`` are read by the scenario reader; every other key of the table
        must be read through `r` (one left unread is an "unknown key" error after this
        returns).

        Parameters
        ----------
        r : twodof._tables.TableReader
            The ``[[events]]`` table.
        n : int
            Joints of the scenario's robot.
        sub : callable
            ``sub(table, where)``: a TableReader of a nested table `table` (a dict),
            named `where` in error messages, raising the same error class.

        Returns
        -------
        dict
            The event's values, as :meth:`apply` takes them (``Event.values``).

        Raises
        ------
        NotImplementedError
            On the base class: a kind implements it.
        """
        raise NotImplementedError

    def apply(self, robot, td, values):
        """(robot, td) from the event's time on.

        Parameters
        ----------
        robot : RigidRobot or FlexibleRobot
            The simulated robot until now (a batch of variants in a sweep).
        td : ndarray, shape (nb, n)
            The input disturbance Td of (2.1) until now, N m (N), per batch member and
            joint (nb = 1 for one robot and for the simulated hardware).
        values : dict
            The event's values (:meth:`read`'s result, or ``Event.values``).

        Returns
        -------
        robot : RigidRobot or FlexibleRobot
            The robot from the event on (robots are immutable: a new one, or `robot`).
        td : ndarray, shape (nb, n)
            Td from the event on (a new array, or `td`).

        Raises
        ------
        NotImplementedError
            On the base class: a kind implements it.
        """
        raise NotImplementedError


#: name -> EventKind
KINDS: dict = {}


def register(kind: EventKind) -> EventKind:
    """Register an event kind (an instance) under its ``name`` in :data:`KINDS`.

    Registering another instance of the same class again replaces it.

    Parameters
    ----------
    kind : EventKind
        The kind; its ``name`` is what ``kind = "..."`` of an ``[[events]]`` table names.

    Returns
    -------
    EventKind
        `kind`.

    Raises
    ------
    EventError
        `kind` has no name, or its name is registered for another class.
    """
    if not kind.name or (kind.name in KINDS and type(KINDS[kind.name]) is not type(kind)):
        raise EventError(f"event kind {kind.name!r}: no name, or registered twice")
    KINDS[kind.name] = kind
    return kind


class Load(EventKind):
    """A load mL (kg), JL (kg m²) attached to the end effector (replaces the previous one).

    In a scenario: ``[[events]] kind = "load"`` with ``mL`` (kg, ≥ 0) and ``JL``
    (kg m², ≥ 0; the load's inertia about its centre), both required.
    """

    name = "load"

    def read(self, r, n, sub):
        """``mL`` (kg) and ``JL`` (kg m²) of the table, each a number ≥ 0.

        Parameters
        ----------
        r : twodof._tables.TableReader
            The ``[[events]]`` table.
        n : int
            Joints (not used: a load is one mass and one inertia).
        sub : callable
            Nested-table reader (not used).

        Returns
        -------
        dict
            ``{"mL": float, "JL": float}``.

        Raises
        ------
        TwoDOFError
            The reader's error class (a ``ScenarioError`` for a scenario file): a key
            missing, not a finite number, or < 0.
        """
        return {"mL": r.number("mL", nonneg=True), "JL": r.number("JL", nonneg=True)}

    def apply(self, robot, td, values):
        """The robot carrying the load: ``robot.with_load(mL, JL)`` (a value missing from
        `values` is 0); `td` unchanged.

        Parameters
        ----------
        robot : RigidRobot or FlexibleRobot
            The robot until now.
        td : ndarray, shape (nb, n)
            Td of (2.1), N m (N): returned as it is.
        values : dict
            ``mL`` (kg) and ``JL`` (kg m²), numbers or per-variant arrays.

        Returns
        -------
        robot : RigidRobot or FlexibleRobot
        td : ndarray

        Raises
        ------
        RobotError
            A value negative or not finite, or a robot that carries no load (the
            robot's ``with_load``).
        """
        return robot.with_load(values.get("mL", 0.0), values.get("JL", 0.0)), td


class Disturbance(EventKind):
    """A step input disturbance Td of (2.1) (N m or N per joint, or per batch member and
    joint) from t on; replaces the previous one.

    In a scenario: ``[[events]] kind = "disturbance"`` with ``torque`` (N m, or N for a
    prismatic joint; one number for every joint, or one per joint). Td enters (2.1) as
    H q'' + C q' + G + Td = u: a positive Td opposes a positive torque u.
    """

    name = "disturbance"

    def read(self, r, n, sub):
        """``torque`` of the table: one number (every joint) or n, N m (N).

        Parameters
        ----------
        r : twodof._tables.TableReader
            The ``[[events]]`` table.
        n : int
            Joints.
        sub : callable
            Nested-table reader (not used).

        Returns
        -------
        dict
            ``{"torque": ndarray of shape (n,)}``.

        Raises
        ------
        TwoDOFError
            The reader's error class (a ``ScenarioError`` for a scenario file): the key
            missing, not finite, or of another length than n.
        """
        return {"torque": r.numbers("torque", n)}

    def apply(self, robot, td, values):
        """Td from now on: ``values["torque"]`` (0 if missing) broadcast to the shape of
        `td`; the robot unchanged.

        Parameters
        ----------
        robot : RigidRobot or FlexibleRobot
            The robot: returned as it is.
        td : ndarray, shape (nb, n)
            Td until now (only its shape is used: the new one replaces it).
        values : dict
            ``torque``, N m (N): a number, n values, or (nb, n).

        Returns
        -------
        robot : RigidRobot or FlexibleRobot
        td : ndarray, shape (nb, n)
            A new array.

        Raises
        ------
        EventError
            A torque that is not finite, or not broadcastable to the shape of `td`.
        """
        torque = np.asarray(values.get("torque", 0.0), float)
        if not np.all(np.isfinite(torque)):
            raise EventError(f"disturbance torque must be finite, got {values.get('torque')!r}")
        try:
            return robot, np.broadcast_to(torque, td.shape).copy()
        except ValueError:
            raise EventError(f"disturbance torque has shape {torque.shape}, the run needs "
                             f"{td.shape[-1]} values (one per joint)") from None


class Params(EventKind):
    """Robot parameters replaced from t on (a table `values`: name = number).

    In a scenario: ``[[events]] kind = "params"`` with ``values = { m2 = 1.5, ... }``, the
    robot's parameter names (those of its parameter file, in its units) and their new
    values. A name the robot does not have is an error when the event is applied.
    """

    name = "params"

    def read(self, r, n, sub):
        """The nested table ``values``: parameter name = finite number.

        Parameters
        ----------
        r : twodof._tables.TableReader
            The ``[[events]]`` table.
        n : int
            Joints (not used).
        sub : callable
            ``sub(table, where)`` reads the nested ``values`` table.

        Returns
        -------
        dict
            Parameter name -> float.

        Raises
        ------
        TwoDOFError
            The reader's error class (a ``ScenarioError`` for a scenario file):
            ``values`` missing or not a table, or a value that is not a finite number.
        """
        vr = sub(r.get("values"), "values")
        values = {k: vr.number(k) for k in list(vr.t)}
        vr.done()
        return values

    def apply(self, robot, td, values):
        """``robot.with_params(**values)``; `td` unchanged.

        Parameters
        ----------
        robot : RigidRobot or FlexibleRobot
            The robot until now.
        td : ndarray, shape (nb, n)
            Td of (2.1), N m (N): returned as it is.
        values : dict
            Parameter name -> new value (a number, or an array for a batch).

        Returns
        -------
        robot : RigidRobot or FlexibleRobot
        td : ndarray

        Raises
        ------
        RobotError
            A parameter the robot does not have, or an invalid value (the robot's
            ``with_params``).
        """
        return robot.with_params(**values), td


for _k in (Load(), Disturbance(), Params()):
    register(_k)


@dataclass(frozen=True)
class Event:
    """Something that happens at time t (s).

    kind "load": values mL (kg), JL (kg m²) attached to the end effector;
    "disturbance": values torque (per joint, N m or N), a step input
    disturbance Td of (2.1) from t on (replaces the previous one);
    "params": robot parameters replaced from t on.

    Attributes
    ----------
    t : float
        Time of the event, s (finite).
    kind : str
        A registered kind (:data:`KINDS`): ``"load"``, ``"disturbance"``, ``"params"``,
        or one registered since.
    values : dict
        The kind's values (:class:`Load`, :class:`Disturbance`, :class:`Params`).

    Raises
    ------
    EventError
        An unknown kind, a time that is not a finite number, or values that are not a
        dict. The values themselves are checked when the event is applied.
    """

    t: float
    kind: str
    values: dict = field(default_factory=dict)

    def __post_init__(self):
        if self.kind not in KINDS:
            raise EventError(f"unknown event kind {self.kind!r} ({', '.join(KINDS)})")
        if isinstance(self.t, bool) or not isinstance(self.t, (int, float)) or \
                not math.isfinite(self.t):
            raise EventError(f"event time must be a finite number (s), got {self.t!r}")
        if not isinstance(self.values, dict):
            raise EventError(f"event values must be a dict, got {type(self.values).__name__}")

    @property
    def label(self) -> str:
        """``"<kind>@<t>s"``: the event's phase name in a run's metrics."""
        return f"{self.kind}@{self.t:g}s"

    def apply(self, robot, td):
        """(robot, td) from this event's time on: its kind's :meth:`EventKind.apply`.

        Parameters
        ----------
        robot : RigidRobot or FlexibleRobot
            The robot until now.
        td : ndarray, shape (nb, n)
            The input disturbance Td of (2.1) until now, N m (N).

        Returns
        -------
        robot : RigidRobot or FlexibleRobot
        td : ndarray, shape (nb, n)

        Raises
        ------
        EventError, RobotError
            Values the kind cannot apply (see the kind).
        """
        return KINDS[self.kind].apply(robot, td, self.values)
