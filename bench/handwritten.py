"""A hand-specialized planar-2DOF closed loop: what a careful engineer writes for
exactly one robot and one controller form (bench/sim_planar.py's "machine limit"
row). The planar robot's constants are hoisted, every state is a local scalar, the
two order-2 2DOF controllers are written out in observable canonical form
(k = s^2 + a1 s + a0, states x1, x2 per joint), r and r' come from the same
half-step grid as the engine's. It does no recording, metrics or divergence
checks: a floor for the engine, not a replacement.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def run(p, ctrl, R, Rd, dt, nsteps, x0, td):
    """x0 = (q1, q2, qd1, qd2, x11, x12, x21, x22); ctrl rows per joint:
    (a1, a0, bq1, bq0, bh1, bh0, dq, dh) with x1' = -a1 x1 + x2 + bq1 r - bh1 y,
    x2' = -a0 x1 + bq0 r - bh0 y, u = x1 + dq r - dh y. Returns the final state."""
    m1, m2, l1, l2, lc1, lc2, J1, J2, mL, JL, g = (p[0], p[1], p[2], p[3], p[4], p[5], p[6],
                                                    p[7], p[8], p[9], p[10])
    alpha = m2 * l1 * lc2 + mL * l1 * l2
    h11 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2) + mL * (l1 * l1 + l2 * l2) + J1 + J2 + JL
    h22 = m2 * lc2 * lc2 + mL * l2 * l2 + J2 + JL
    g1 = g * (m1 * lc1 + (m2 + mL) * l1)
    g12 = g * (m2 * lc2 + mL * l2)
    a1a, a0a, bqa1, bqa0, bha1, bha0, dqa, dha = (ctrl[0, 0], ctrl[0, 1], ctrl[0, 2], ctrl[0, 3],
                                                  ctrl[0, 4], ctrl[0, 5], ctrl[0, 6], ctrl[0, 7])
    a1b, a0b, bqb1, bqb0, bhb1, bhb0, dqb, dhb = (ctrl[1, 0], ctrl[1, 1], ctrl[1, 2], ctrl[1, 3],
                                                  ctrl[1, 4], ctrl[1, 5], ctrl[1, 6], ctrl[1, 7])
    q1, q2, v1, v2, xa1, xa2, xb1, xb2 = (x0[0], x0[1], x0[2], x0[3], x0[4], x0[5], x0[6],
                                          x0[7])
    td1, td2 = td[0], td[1]
    for i in range(nsteps):
        # stage values accumulate in k*: derivatives of the 8 states
        s1 = s2 = s3 = s4 = s5 = s6 = s7 = s8 = 0.0
        d1 = d2 = d3 = d4 = d5 = d6 = d7 = d8 = 0.0
        for st in range(4):
            if st == 0:
                h, ri, w = 0.0, 2 * i, 1.0
            elif st == 1:
                h, ri, w = 0.5 * dt, 2 * i + 1, 2.0
            elif st == 2:
                h, ri, w = 0.5 * dt, 2 * i + 1, 2.0
            else:
                h, ri, w = dt, 2 * i + 2, 1.0
            Q1, Q2, V1, V2 = q1 + h * d1, q2 + h * d2, v1 + h * d3, v2 + h * d4
            XA1, XA2, XB1, XB2 = xa1 + h * d5, xa2 + h * d6, xb1 + h * d7, xb2 + h * d8
            r1, r2 = R[ri, 0], R[ri, 1]
            ua = XA1 + dqa * r1 - dha * Q1
            ub = XB1 + dqb * r2 - dhb * Q2
            e5 = -a1a * XA1 + XA2 + bqa1 * r1 - bha1 * Q1
            e6 = -a0a * XA1 + bqa0 * r1 - bha0 * Q1
            e7 = -a1b * XB1 + XB2 + bqb1 * r2 - bhb1 * Q2
            e8 = -a0b * XB1 + bqb0 * r2 - bhb0 * Q2
            c2, s2_ = math.cos(Q2), math.sin(Q2)
            H11 = h11 + 2.0 * alpha * c2
            H12 = h22 + alpha * c2
            gq = g12 * math.cos(Q1 + Q2)
            b1 = -alpha * (2.0 * V1 * V2 + V2 * V2) * s2_ + g1 * math.cos(Q1) + gq
            b2 = alpha * V1 * V1 * s2_ + gq
            f1, f2 = ua - td1 - b1, ub - td2 - b2
            det = H11 * h22 - H12 * H12
            e3 = (h22 * f1 - H12 * f2) / det
            e4 = (H11 * f2 - H12 * f1) / det
            d1, d2, d3, d4, d5, d6, d7, d8 = V1, V2, e3, e4, e5, e6, e7, e8
            s1 += w * d1
            s2 += w * d2
            s3 += w * d3
            s4 += w * d4
            s5 += w * d5
            s6 += w * d6
            s7 += w * d7
            s8 += w * d8
        c = dt / 6.0
        q1 += c * s1
        q2 += c * s2
        v1 += c * s3
        v2 += c * s4
        xa1 += c * s5
        xa2 += c * s6
        xb1 += c * s7
        xb2 += c * s8
    return np.array([q1, q2, v1, v2, xa1, xa2, xb1, xb2])


def controller_rows(ctrls):
    """The (a1, a0, bq1, bq0, bh1, bh0, dq, dh) rows of order-2 JointSS controllers."""
    rows = []
    for j in ctrls:
        A, B, C, D = j.A, j.B, j.C, j.D
        assert A.shape == (2, 2) and A[0, 1] == 1 and A[1, 1] == 0 and C[0, 0] == 1
        rows.append([-A[0, 0], -A[1, 0], B[0, 0], B[1, 0], -B[0, 2], -B[1, 2], D[0, 0],
                     -D[0, 2]])
    return np.array(rows)
