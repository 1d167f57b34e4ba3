"""Events: something that happens to the simulated robot at a time t (s).

An event applies itself: ``event.apply(robot, td)`` returns the robot and the
input disturbance Td of (2.1) from t on. The simulation engine and the
run-time loop's simulated hardware both use this, so an event means the same
in both. A kind registers itself (:class:`EventKind`, :func:`register`): how its
[[events]] table gives its values and what it does; the scenario reader asks
:data:`KINDS`, so a new kind is one class in one module.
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
    to the robot. Subclass, set `name`, and :func:`register` an instance."""

    name = ""

    def read(self, r, n: int, sub) -> dict:
        """The values from the event's table `r` (a TableReader) for n joints; `sub(table,
        where)` reads a nested table."""
        raise NotImplementedError

    def apply(self, robot, td, values):
        """(robot, td) from the event's time on."""
        raise NotImplementedError


#: name -> EventKind
KINDS: dict = {}


def register(kind: EventKind) -> EventKind:
    if not kind.name or (kind.name in KINDS and type(KINDS[kind.name]) is not type(kind)):
        raise EventError(f"event kind {kind.name!r}: no name, or registered twice")
    KINDS[kind.name] = kind
    return kind


class Load(EventKind):
    """A load mL (kg), JL (kg m²) attached to the end effector (replaces the previous one)."""

    name = "load"

    def read(self, r, n, sub):
        return {"mL": r.number("mL", nonneg=True), "JL": r.number("JL", nonneg=True)}

    def apply(self, robot, td, values):
        return robot.with_load(values.get("mL", 0.0), values.get("JL", 0.0)), td


class Disturbance(EventKind):
    """A step input disturbance Td of (2.1) (N m or N per joint, or per batch member and
    joint) from t on; replaces the previous one."""

    name = "disturbance"

    def read(self, r, n, sub):
        return {"torque": r.numbers("torque", n)}

    def apply(self, robot, td, values):
        torque = np.asarray(values.get("torque", 0.0), float)
        if not np.all(np.isfinite(torque)):
            raise EventError(f"disturbance torque must be finite, got {values.get('torque')!r}")
        try:
            return robot, np.broadcast_to(torque, td.shape).copy()
        except ValueError:
            raise EventError(f"disturbance torque has shape {torque.shape}, the run needs "
                             f"{td.shape[-1]} values (one per joint)") from None


class Params(EventKind):
    """Robot parameters replaced from t on (a table `values`: name = number)."""

    name = "params"

    def read(self, r, n, sub):
        vr = sub(r.get("values"), "values")
        values = {k: vr.number(k) for k in list(vr.t)}
        vr.done()
        return values

    def apply(self, robot, td, values):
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
        return f"{self.kind}@{self.t:g}s"

    def apply(self, robot, td):
        """(robot, td) from this event's time on."""
        return KINDS[self.kind].apply(robot, td, self.values)
