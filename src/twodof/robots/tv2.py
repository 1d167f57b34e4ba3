"""The time-varying second-order plant of the chapter-3 example, (3.67).

y'' + a1(t) y' + a2(t) y + Td = u with open-loop poles
sin(wr t) (cos(wa t) ± j sin(wa t)) (fig. 3.9; wr = 0.5, wa = 3 rad/s), so
a1 = −2 sin(wr t) cos(wa t) and a2 = sin²(wr t): the poles wander through
both half planes. It is a one-joint "robot" so the same engine simulates it;
its nominal design model is the double integrator (3.66).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .base import RigidRobot, RobotError
from .registry import robot_kind

__all__ = ["TimeVarying2"]


@njit(cache=True, inline="always")
def tv2_prepare(p, c):
    c[0] = p[0]
    c[1] = p[1]


@njit(cache=True, inline="always")
def tv2_dynamics(c, t, x, H, b):
    """y'' + a1(t) y' + a2(t) y: open-loop poles sin(wr t)(cos(wa t) ± j sin(wa t)), (3.67)."""
    rad = math.sin(c[0] * t)
    re = rad * math.cos(c[1] * t)
    H[0, 0] = 1.0
    b[0] = -2.0 * re * x[1] + rad * rad * x[0]


@robot_kind("ch3-plant", prepare=tv2_prepare, dynamics=tv2_dynamics, nconst=2, data="ch3-plant")
@dataclass(frozen=True, eq=False)
class TimeVarying2(RigidRobot):
    """Dynamics in :func:`tv2_dynamics`. Parameters wr, wa in rad/s.

    The plant of chapter 3's example (3.67) as a robot kind: a second-order joint whose
    open-loop poles move with time (sec. 3.7.1, fig. 3.9).

    Parameters
    ----------
    %(robot_fields)s

    %(robot_raises)s

    References
    ----------
    Bisso (1999), sec. 3.7.1, (3.66)–(3.67), fig. 3.9.
    """

    PARAMETERS = ("wr", "wa")

    def open_loop_poles(self, t) -> np.ndarray:
        """The two poles at time t (s), shape (..., 2), fig. 3.9.

        Parameters
        ----------
        t : float or array_like
            Time, s.

        Returns
        -------
        ndarray
            The poles, rad/s.
        """
        t = np.asarray(t, float)
        rad = np.sin(self.params["wr"] * t)
        ang = self.params["wa"] * t
        p = rad * (np.cos(ang) + 1j * np.sin(ang))
        return np.stack([p, np.conj(p)], -1)

    def potential_energy(self, q):
        raise RobotError("the time-varying plant (3.67) has no potential energy")

    def with_load(self, mL, JL):
        raise RobotError("the time-varying plant (3.67) carries no load")
