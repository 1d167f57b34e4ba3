"""The planar robot with the trigonometry of its kernel before issue 24, as a robot kind
of its own ("planar2-direct"), so that bench/sim_planar.py times the engine with both
forms in one process: sin q2 and cos q2 (one sincos), cos(q1 + q2) and cos q1, three
calls per stage where :func:`twodof.robots.planar2.planar2_dynamics` makes two sincos
calls. Same constants (planar2_prepare), same parameters, same equations (4.2)-(4.3)."""

from __future__ import annotations

import math
from dataclasses import dataclass, fields

from numba import njit

from twodof.robots.planar2 import Planar2, planar2_prepare
from twodof.robots.registry import robot_kind


@njit(cache=True, inline="always")
def planar2_direct_dynamics(c, t, x, H, b):
    """planar2_dynamics as of commit 975d5e4."""
    alpha = c[0]
    c2, s2 = math.cos(x[1]), math.sin(x[1])
    H[0, 0] = c[1] + 2.0 * alpha * c2
    H[0, 1] = c[2] + alpha * c2
    H[1, 0] = H[0, 1]
    H[1, 1] = c[2]
    g12 = c[4] * math.cos(x[0] + x[1])
    qd0, qd1 = x[2], x[3]
    b[0] = -alpha * (2.0 * qd0 * qd1 + qd1 * qd1) * s2 + c[3] * math.cos(x[0]) + g12
    b[1] = alpha * qd0 * qd0 * s2 + g12


@robot_kind("planar2-direct", prepare=planar2_prepare, dynamics=planar2_direct_dynamics,
            nconst=5, data="planar2")
@dataclass(frozen=True, eq=False)
class Planar2Direct(Planar2):
    """Planar2 with :func:`planar2_direct_dynamics`."""


def direct(robot: Planar2) -> Planar2Direct:
    """The same robot (parameters, joints, limits) with the direct trigonometry."""
    return Planar2Direct(**{f.name: getattr(robot, f.name) for f in fields(robot)})
