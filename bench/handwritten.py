"""A hand-specialized planar-2DOF closed loop: what a careful engineer writes for
exactly one robot and one controller form (bench/sim_planar.py's "machine limit"
rows). The planar robot's constants are hoisted, every state is a local scalar, the
two order-2 2DOF controllers are written out in observable canonical form
(k = s^2 + a1 s + a0, states x1, x2 per joint), r comes from the same half-step grid
as the engine's. It does no recording, metrics or divergence checks: a floor for the
engine, not a replacement. One call runs one segment of constant parameters and
disturbance (as the engine does between events); ``k0`` is the segment's first step.

Two trigonometric forms, each compiled as a serial loop and a batch (``prange`` over
robots, each its own parameter row):

- ``run``, ``run_batch``: one sin/cos pair per angle per stage (LLVM turns each pair
  into one ``sincos`` call) and cos(q1 + q2) = c1 c2 - s1 s2: two sincos calls per
  stage, the trigonometry of :func:`twodof.robots.planar2.planar2_dynamics`;
- ``run_direct``, ``run_batch_direct``: sin q2 and cos q2 (one sincos), cos(q1 + q2)
  and cos q1: three calls per stage, the planar kernel's form before issue 24.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange


def _make(pairs):
    """(serial loop, batch loop) with the trigonometry of `pairs` (see the module)."""

    @njit(inline="always")
    def trig(Q1, Q2):
        """cos q1, cos q2, sin q2, cos(q1 + q2)."""
        if pairs:
            c1, s1 = math.cos(Q1), math.sin(Q1)
            c2, s2 = math.cos(Q2), math.sin(Q2)
            return c1, c2, s2, c1 * c2 - s1 * s2
        return math.cos(Q1), math.cos(Q2), math.sin(Q2), math.cos(Q1 + Q2)

    @njit(inline="always")
    def loop(p, ctrl, R, k0, dt, nsteps, x, td):
        """x = (q1, q2, qd1, qd2, x11, x12, x21, x22), advanced nsteps in place; ctrl
        rows per joint: (a1, a0, bq1, bq0, bh1, bh0, dq, dh) with
        x1' = -a1 x1 + x2 + bq1 r - bh1 y, x2' = -a0 x1 + bq0 r - bh0 y,
        u = x1 + dq r - dh y."""
        m1, m2, l1, l2, lc1, lc2, J1, J2, mL, JL, g = (p[0], p[1], p[2], p[3], p[4], p[5],
                                                        p[6], p[7], p[8], p[9], p[10])
        alpha = m2 * l1 * lc2 + mL * l1 * l2
        h11 = (m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2) + mL * (l1 * l1 + l2 * l2) + J1
               + J2 + JL)
        h22 = m2 * lc2 * lc2 + mL * l2 * l2 + J2 + JL
        g1 = g * (m1 * lc1 + (m2 + mL) * l1)
        g12 = g * (m2 * lc2 + mL * l2)
        a1a, a0a, bqa1, bqa0, bha1, bha0, dqa, dha = (ctrl[0, 0], ctrl[0, 1], ctrl[0, 2],
                                                      ctrl[0, 3], ctrl[0, 4], ctrl[0, 5],
                                                      ctrl[0, 6], ctrl[0, 7])
        a1b, a0b, bqb1, bqb0, bhb1, bhb0, dqb, dhb = (ctrl[1, 0], ctrl[1, 1], ctrl[1, 2],
                                                      ctrl[1, 3], ctrl[1, 4], ctrl[1, 5],
                                                      ctrl[1, 6], ctrl[1, 7])
        q1, q2, v1, v2, xa1, xa2, xb1, xb2 = x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7]
        td1, td2 = td[0], td[1]
        for i in range(nsteps):
            # stage values accumulate in s*: derivatives of the 8 states
            s1 = s2 = s3 = s4 = s5 = s6 = s7 = s8 = 0.0
            d1 = d2 = d3 = d4 = d5 = d6 = d7 = d8 = 0.0
            k = k0 + i
            for st in range(4):
                if st == 0:
                    h, ri, w = 0.0, 2 * k, 1.0
                elif st == 1 or st == 2:
                    h, ri, w = 0.5 * dt, 2 * k + 1, 2.0
                else:
                    h, ri, w = dt, 2 * k + 2, 1.0
                Q1, Q2, V1, V2 = q1 + h * d1, q2 + h * d2, v1 + h * d3, v2 + h * d4
                XA1, XA2, XB1, XB2 = xa1 + h * d5, xa2 + h * d6, xb1 + h * d7, xb2 + h * d8
                r1, r2 = R[ri, 0], R[ri, 1]
                ua = XA1 + dqa * r1 - dha * Q1
                ub = XB1 + dqb * r2 - dhb * Q2
                e5 = -a1a * XA1 + XA2 + bqa1 * r1 - bha1 * Q1
                e6 = -a0a * XA1 + bqa0 * r1 - bha0 * Q1
                e7 = -a1b * XB1 + XB2 + bqb1 * r2 - bhb1 * Q2
                e8 = -a0b * XB1 + bqb0 * r2 - bhb0 * Q2
                c1, c2, s2_, c12 = trig(Q1, Q2)
                H11 = h11 + 2.0 * alpha * c2
                H12 = h22 + alpha * c2
                gq = g12 * c12
                b1 = -alpha * (2.0 * V1 * V2 + V2 * V2) * s2_ + g1 * c1 + gq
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
        x[0], x[1], x[2], x[3], x[4], x[5], x[6], x[7] = q1, q2, v1, v2, xa1, xa2, xb1, xb2

    @njit
    def run(p, ctrl, R, k0, dt, nsteps, x0, td):
        """One robot: the state after nsteps from x0 (a new array)."""
        x = x0.copy()
        loop(p, ctrl, R, k0, dt, nsteps, x, td)
        return x

    @njit(parallel=True)
    def run_batch(P, ctrl, R, k0, dt, nsteps, X, td):
        """Robot b with parameter row P[b] from state X[b], advanced in place."""
        for b in prange(P.shape[0]):
            loop(P[b], ctrl, R, k0, dt, nsteps, X[b], td)

    return run, run_batch


run, run_batch = _make(True)
run_direct, run_batch_direct = _make(False)


def controller_rows(ctrls):
    """The (a1, a0, bq1, bq0, bh1, bh0, dq, dh) rows of order-2 JointSS controllers."""
    rows = []
    for j in ctrls:
        A, B, C, D = j.A, j.B, j.C, j.D
        if not (A.shape == (2, 2) and A[0, 1] == 1 and A[1, 1] == 0 and C[0, 0] == 1
                and D[0, 1] == 0 and D[0, 3] == 0 and not B[:, 1].any() and not B[:, 3].any()):
            raise ValueError("the hand-specialized loop takes order-2 2DOF controllers in "
                             "observable canonical form, positions only (no r', y' terms)")
        rows.append([-A[0, 0], -A[1, 0], B[0, 0], B[1, 0], -B[0, 2], -B[1, 2], D[0, 0],
                     -D[0, 2]])
    return np.array(rows)
