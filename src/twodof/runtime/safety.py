"""The loop's safety policy: when to stop controlling, and what to do instead.

A fault is any of: `misses` consecutive missed deadlines, a position outside its
limits or a speed above its bound, a value of the state that is not finite, or a
stale sensor (a reading whose ``stamp`` has not advanced for `stale` cycles, for
hardware whose JointState carries one). From the cycle that finds it (a missed
deadline: the next cycle) the loop applies the safe action — zero torque, a PD
holding the position of that cycle, or zero torque and stop — for `hold_time` s,
then ends; the run's report and ``<log>.fault.json`` say why and when, and the log's
controller column is 127 on those rows. The checks of the state run in the
compiled cycle (:func:`twodof.control.kernels.guarded_step`).
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from ..control import kernels as KN
from ..errors import TwoDOFError

__all__ = ["SafetyPolicy", "Fault", "SafetyError", "ACTIONS", "REASONS"]

ACTIONS = {"zero": KN.ZERO, "hold": KN.HOLD, "stop": KN.STOP}
#: fault codes // 1000 -> reason
REASONS = {1: "a state value is not finite", 2: "position outside its limits",
           3: "speed above its bound", 4: "consecutive missed deadlines",
           5: "stale sensor reading"}


class SafetyError(TwoDOFError, ValueError):
    """A safety policy that cannot be applied (sizes, signs, an unknown action)."""


@dataclass(frozen=True)
class Fault:
    """What stopped the controllers: reason, the joint (0-based, None for the loop), the
    loop time (s) of the cycle that applied the safe action first and its index in this
    run (the row of its log), and the action."""

    reason: str
    joint: int | None
    t: float
    cycle: int
    action: str
    detail: str = ""

    def text(self, names=None) -> str:
        who = "" if self.joint is None else \
            f" (joint {self.joint + 1}{'' if names is None else ' ' + str(names[self.joint])})"
        d = f": {self.detail}" if self.detail else ""
        return f"{self.reason}{who} at t = {self.t:.4f} s (cycle {self.cycle}){d}; " \
               f"applied {self.action}"

    def as_dict(self) -> dict:
        return {"reason": self.reason, "joint": self.joint, "t": self.t, "cycle": self.cycle,
                "action": self.action, "detail": self.detail}


def _per_joint(v, n, name, default):
    if v is None:
        return np.full(n, default, float)
    a = np.asarray(v, float)
    if a.ndim == 0:
        a = np.full(n, float(a))
    if a.shape != (n,):
        raise SafetyError(f"safety {name}: {n} values, one per joint, got {a.shape}")
    if np.any(np.isnan(a)):
        raise SafetyError(f"safety {name}: not a number")
    return a.astype(float)


@dataclass(frozen=True)
class SafetyPolicy:
    """Limits and the safe action (SI units: rad or m, rad/s or m/s, N m/rad, N m s/rad).

    misses : consecutive missed deadlines that make a fault (0: never)
    q_min, q_max : position limits per joint (None: none)
    qd_max : speed bounds per joint (None: none)
    stale : cycles a reading's stamp may stay the same (hardware with stamps only)
    action : "zero", "hold" or "stop"
    kp, kd : the holding PD per joint (action "hold")
    hold_time : s of safe action before the loop ends ("stop": none)
    """

    misses: int = 100
    q_min: object = None
    q_max: object = None
    qd_max: object = None
    stale: int = 3
    action: str = "hold"
    kp: object = None
    kd: object = None
    hold_time: float = 0.5
    _arrays: dict = field(default=None, repr=False, compare=False)

    def guard(self, n: int) -> tuple:
        """The compiled cycle's guard tuple for n joints (fresh flags)."""
        if self.action not in ACTIONS:
            raise SafetyError(f"safety action must be zero, hold or stop, got {self.action!r}")
        if isinstance(self.misses, bool) or not isinstance(self.misses, numbers.Integral) or \
                self.misses < 0:
            raise SafetyError(f"safety misses must be an integer >= 0, got {self.misses!r}")
        if isinstance(self.stale, bool) or not isinstance(self.stale, numbers.Integral) or \
                self.stale < 1:
            raise SafetyError(f"safety stale must be an integer >= 1, got {self.stale!r}")
        if not (isinstance(self.hold_time, (int, float)) and math.isfinite(self.hold_time)
                and self.hold_time >= 0):
            raise SafetyError(f"safety hold_time must be >= 0 s, got {self.hold_time!r}")
        lo = _per_joint(self.q_min, n, "q_min", -math.inf)
        hi = _per_joint(self.q_max, n, "q_max", math.inf)
        if np.any(lo >= hi):
            raise SafetyError("safety q_min must be below q_max on every joint")
        vmax = _per_joint(self.qd_max, n, "qd_max", math.inf)
        if np.any(vmax <= 0):
            raise SafetyError("safety qd_max must be > 0")
        kp = _per_joint(self.kp, n, "kp", 0.0)
        kd = _per_joint(self.kd, n, "kd", 0.0)
        if np.any(kp < 0) or np.any(kd < 0) or not (np.all(np.isfinite(kp))
                                                    and np.all(np.isfinite(kd))):
            raise SafetyError("safety kp and kd must be finite and >= 0")
        if self.action == "hold" and not np.any(kp > 0):
            raise SafetyError("safety action hold needs kp > 0 on some joint (kp, kd: the "
                              "holding PD)")
        return (lo, hi, vmax, ACTIONS[self.action], kp, kd, np.full(n, np.nan),
                np.zeros(3, np.int64))
