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

A scenario's ``[safety]`` table (for ``twodof run``) gives the fields of
:class:`SafetyPolicy` by name; :func:`twodof.runtime.run.safety_policy` makes the
policy from it, with the command line's overrides and a holding PD of its own.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass, field

import numpy as np

from ..control import kernels as KN
from ..errors import TwoDOFError

__all__ = ["SafetyPolicy", "Fault", "SafetyError", "ACTIONS", "REASONS"]

#: safe action name -> its code in the compiled cycle (:mod:`twodof.control.kernels`)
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
    run (the row of its log), and the action.

    The run's report carries it, and ``<log>.fault.json`` holds :meth:`as_dict` and
    :meth:`text`.

    Attributes
    ----------
    reason : str
        One of the texts of :data:`REASONS`.
    joint : int or None
        The joint that tripped it, 0-based; None for a fault of the loop (missed
        deadlines, a stale sensor).
    t : float
        Loop time of the first cycle of the safe action, s.
    cycle : int
        That cycle's index in this run (the row of its log).
    action : str
        The safe action applied: ``"zero"``, ``"hold"`` or ``"stop"``.
    detail : str
        The values that tripped it (e.g. ``"q = 1.2 outside [-1, 1]"``), or "".
    """

    reason: str
    joint: int | None
    t: float
    cycle: int
    action: str
    detail: str = ""

    def text(self, names=None) -> str:
        """The fault in one line: reason, joint (1-based, with its name), time, cycle,
        detail and action.

        Parameters
        ----------
        names : sequence of str, optional
            The joints' names, indexed by `joint`.

        Returns
        -------
        str
            E.g. "position outside its limits (joint 2 elbow) at t = 1.2340 s (cycle
            1234): q = 1.2 outside [-1, 1]; applied hold".
        """
        who = "" if self.joint is None else \
            f" (joint {self.joint + 1}{'' if names is None else ' ' + str(names[self.joint])})"
        d = f": {self.detail}" if self.detail else ""
        return f"{self.reason}{who} at t = {self.t:.4f} s (cycle {self.cycle}){d}; " \
               f"applied {self.action}"

    def as_dict(self) -> dict:
        """The fields as a dict (JSON-ready), as ``<log>.fault.json`` holds them.

        Returns
        -------
        dict
            ``reason``, ``joint``, ``t``, ``cycle``, ``action``, ``detail``.
        """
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

    The fields are checked when a run takes the policy (:meth:`guard`, before the log
    is opened), not here. Per-joint fields take one number for every joint or one per
    joint. With the defaults (action "hold" and no kp) :meth:`guard` refuses the
    policy: give kp (and kd) or another action. A run given no policy takes
    ``SafetyPolicy(misses=0, action="zero")``.

    The safe actions, from the cycle of the fault on: "zero" torque on every joint;
    "hold", the PD kp (q_hold − q) − kd q' about the position q_hold of that cycle on
    each joint that has a controller (zero torque on the others, and on every joint in
    a cycle whose reading, or the one q_hold was taken from, has a value that is not
    finite); "stop", zero torque and the run ends with that cycle.

    Attributes
    ----------
    misses : int
        Consecutive missed deadlines that make a fault (0: never), ≥ 0. Deadlines exist
        in a real-time run only. Default 100.
    q_min, q_max : float or array_like or None
        Position limits per joint, rad or m (±inf: none on that joint, not NaN;
        q_min < q_max). None (default): none.
    qd_max : float or array_like or None
        Speed bounds |q'| per joint, rad/s or m/s, > 0 (inf: none). None (default): none.
    stale : int
        A fault when a reading's ``stamp`` has equalled the previous reading's in this
        many cycles in a row, ≥ 1 (hardware whose readings carry a stamp only).
        Default 3.
    action : str
        The safe action: ``"zero"``, ``"hold"`` (default) or ``"stop"``.
    kp, kd : float or array_like or None
        The holding PD per joint (action "hold"): kp in N m/rad (N/m), kd in N m s/rad
        (N s/m), finite and ≥ 0; "hold" needs kp > 0 on some joint. None: 0.
    hold_time : float
        s of safe action before the run ends (action "stop": none), ≥ 0. Default 0.5.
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
        """The compiled cycle's guard tuple for n joints (fresh flags).

        Parameters
        ----------
        n : int
            Joints.

        Returns
        -------
        tuple
            ``(lo, hi, vmax, action, kp, kd, qhold, flags)`` as
            :func:`twodof.control.kernels.guarded_step` takes it: the limits, bounds and
            gains as float arrays of shape (n,) (±inf where none), the action's code
            (:data:`ACTIONS`), the hold position (NaN until a fault) and the flags
            (int64, shape (3,), zero).

        Raises
        ------
        SafetyError
            An unknown action; `misses` not an integer ≥ 0 or `stale` not one ≥ 1;
            `hold_time` not a finite number ≥ 0; a per-joint field neither one value
            nor n, or NaN; q_min not below q_max on a joint; qd_max ≤ 0; kp or kd
            negative or not finite; action "hold" without kp > 0 on any joint.
        """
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
