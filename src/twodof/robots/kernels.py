"""Compiled dynamics of the robot models: the single source of their equations.

Each model has a ``*_terms(p, t, q, qd, H, b)`` kernel that writes the mass
matrix H(q) and b = C(q, q') q' + G(q) for one state, p being the model's
parameter vector in the order of its ``PARAMETERS``. The numpy API of
:class:`~twodof.robots.base.RigidRobot` (mass matrix, gravity = b(q, 0),
Coriolis = b(q, q') − G) and the simulation engine both call these, so the
model the engine integrates is the one the tests check.

Compiled with numba (``cache=True``: compiled once per machine). The planar
and SCARA kernels follow (4.2)–(4.3) and (A.2)–(A.4) with the corrections
documented in planar2.py and scara4.py.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

PLANAR2, SCARA4, TV2 = 0, 1, 2


@njit(cache=True, inline="always")
def planar2_terms(p, t, q, qd, H, b):
    m1, m2, l1, l2, lc1, lc2, J1, J2, mL, JL, g = (p[0], p[1], p[2], p[3], p[4], p[5], p[6],
                                                    p[7], p[8], p[9], p[10])
    alpha = m2 * l1 * lc2 + mL * l1 * l2                                          # (4.3)
    h22 = m2 * lc2 * lc2 + mL * l2 * l2 + J2 + JL
    h11 = (m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2) + mL * (l1 * l1 + l2 * l2)
           + J1 + J2 + JL)
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    H[0, 0] = h11 + 2.0 * alpha * c2
    H[0, 1] = h22 + alpha * c2
    H[1, 0] = H[0, 1]
    H[1, 1] = h22
    c1a, c12 = math.cos(q[0]), math.cos(q[0] + q[1])
    k12 = m2 * lc2 + mL * l2
    b[0] = (-alpha * (2.0 * qd[0] * qd[1] + qd[1] * qd[1]) * s2
            + g * ((m1 * lc1 + (m2 + mL) * l1) * c1a + k12 * c12))
    b[1] = alpha * qd[0] * qd[0] * s2 + g * k12 * c12


@njit(cache=True, inline="always")
def scara4_terms(p, t, q, qd, H, b):
    J1, J2, J3, J4, m1, m2, m3, m4 = p[0], p[1], p[2], p[3], p[4], p[5], p[6], p[7]
    l1, l2, lc1, lc2 = p[8], p[9], p[10], p[11]      # p[12] = d0 is kinematic only
    mL, JL, g = p[13], p[14], p[15]
    ma = m3 + m4 + mL                                                             # (A.4)
    Ja = J3 + J4 + JL
    aux1 = J1 + J2 + Ja + (m2 + ma) * l1 * l1 + m2 * lc2 * lc2 + ma * l2 * l2 + m1 * lc1 * lc1
    aux2 = m2 * l1 * lc2 + ma * l2 * l1
    aux3 = J2 + Ja + m2 * lc2 * lc2 + ma * l2 * l2
    j4 = J4 + JL
    c2, s2 = math.cos(q[1]), math.sin(q[1])
    for i in range(4):
        for j in range(4):
            H[i, j] = 0.0
    H[0, 0] = aux1 + 2.0 * aux2 * c2                                              # (A.3)
    H[0, 1] = aux3 + aux2 * c2
    H[1, 0] = H[0, 1]
    H[1, 1] = aux3
    H[2, 2] = ma
    H[0, 3] = j4
    H[3, 0] = j4
    H[1, 3] = j4
    H[3, 1] = j4
    H[3, 3] = j4
    b[0] = -(2.0 * aux2 * s2 * qd[0] * qd[1] + aux2 * s2 * qd[1] * qd[1])          # (A.2): -c1
    b[1] = aux2 * qd[0] * qd[0] * s2
    b[2] = ma * g
    b[3] = 0.0


@njit(cache=True, inline="always")
def tv2_terms(p, t, q, qd, H, b):
    """y'' + a1(t) y' + a2(t) y: open-loop poles sin(wr t)(cos(wa t) ± j sin(wa t)), (3.67)."""
    wr, wa = p[0], p[1]
    rad = math.sin(wr * t)
    re = rad * math.cos(wa * t)
    H[0, 0] = 1.0
    b[0] = -2.0 * re * qd[0] + rad * rad * q[0]


@njit(cache=True, inline="always")
def terms(kind, p, t, q, qd, H, b):
    """Dispatch to the kernel of robot `kind`."""
    if kind == PLANAR2:
        planar2_terms(p, t, q, qd, H, b)
    elif kind == SCARA4:
        scara4_terms(p, t, q, qd, H, b)
    else:
        tv2_terms(p, t, q, qd, H, b)


@njit(cache=True, parallel=True)
def eval_terms(kind, P, t, Q, QD, Hout, Bout):
    """H and b for M states at once (rows of P, t, Q, QD)."""
    for m in prange(Q.shape[0]):
        terms(kind, P[m], t[m], Q[m], QD[m], Hout[m], Bout[m])


def evaluate(kind: int, P, t, Q, QD):
    """numpy front end of :func:`eval_terms` for flattened batches."""
    M, n = Q.shape
    H = np.empty((M, n, n))
    B = np.empty((M, n))
    eval_terms(kind, np.ascontiguousarray(P, dtype=np.float64),
               np.ascontiguousarray(t, dtype=np.float64), np.ascontiguousarray(Q, dtype=np.float64),
               np.ascontiguousarray(QD, dtype=np.float64), H, B)
    return H, B
