"""The time-varying second-order plant of the chapter-3 example, (3.67).

y'' + a1(t) y' + a2(t) y + Td = u with open-loop poles
sin(wr t) (cos(wa t) ± j sin(wa t)) (fig. 3.9; wr = 0.5, wa = 3 rad/s), so
a1 = −2 sin(wr t) cos(wa t) and a2 = sin²(wr t): the poles wander through
both half planes. It is a one-joint "robot" so the same engine simulates it;
its nominal design model is the double integrator (3.66).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import kernels
from .base import RigidRobot, RobotError

__all__ = ["TimeVarying2"]


@dataclass(frozen=True, eq=False)
class TimeVarying2(RigidRobot):
    """Dynamics in :func:`twodof.robots.kernels.tv2_terms`. Parameters wr, wa in rad/s."""

    PARAMETERS = ("wr", "wa")
    KIND = kernels.TV2

    def open_loop_poles(self, t) -> np.ndarray:
        """The two poles at time t (s), shape (..., 2), fig. 3.9."""
        t = np.asarray(t, float)
        rad = np.sin(self.params["wr"] * t)
        ang = self.params["wa"] * t
        p = rad * (np.cos(ang) + 1j * np.sin(ang))
        return np.stack([p, np.conj(p)], -1)

    def potential_energy(self, q):
        raise RobotError("the time-varying plant (3.67) has no potential energy")

    def with_load(self, mL, JL):
        raise RobotError("the time-varying plant (3.67) carries no load")
