"""Events: something that happens to the simulated robot at a time t (s).

An event applies itself: ``event.apply(robot, td)`` returns the robot and the
input disturbance Td of (2.1) from t on. The simulation engine and the
run-time loop's simulated hardware both use this, so an event means the same
in both. A new kind is one function registered in :data:`APPLY`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..errors import TwoDOFError

__all__ = ["Event", "EventError", "APPLY"]


class EventError(TwoDOFError, ValueError):
    """An event is of an unknown kind or has bad values."""


def _load(robot, td, values):
    """A load mL (kg), JL (kg m²) attached to the end effector (replaces the previous one)."""
    return robot.with_load(values.get("mL", 0.0), values.get("JL", 0.0)), td


def _disturbance(robot, td, values):
    """A step input disturbance Td (N m or N per joint, or per batch member and joint)."""
    torque = np.asarray(values.get("torque", 0.0), float)
    if not np.all(np.isfinite(torque)):
        raise EventError(f"disturbance torque must be finite, got {values.get('torque')!r}")
    try:
        return robot, np.broadcast_to(torque, td.shape).copy()
    except ValueError:
        raise EventError(f"disturbance torque has shape {torque.shape}, the run needs "
                         f"{td.shape[-1]} values (one per joint)") from None


def _params(robot, td, values):
    """Robot parameters replaced from t on."""
    return robot.with_params(**values), td


#: kind -> function(robot, td, values) -> (robot, td)
APPLY = {"load": _load, "disturbance": _disturbance, "params": _params}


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
        if self.kind not in APPLY:
            raise EventError(f"unknown event kind {self.kind!r} ({', '.join(APPLY)})")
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
        return APPLY[self.kind](robot, td, self.values)
