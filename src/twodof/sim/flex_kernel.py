"""The compiled core for flexible-joint robots (Spong's model (2.17)–(2.18)).

State per batch member: q, q', qM, qM' and the controller states. Modes:

0. open loop: u = u_ff(t);
1. rigid: one linear controller per joint on the link position (a rigid-robot
   design applied directly), u = C x + D (r, r', q, q') + u_ff;
2. cascade on inverse dynamics (5.8)–(5.15), with the nominal model (Hn, bn,
   Kn, Jn): the link bank gives w from (r, r', q, q');
   z_d = Kn⁻¹ [Hn(q) w + Cn q' + Gn] (5.10); the rotor bank gives v from
   (z_d, z_d', z, z'); u = Jn v + B_z + G_z (5.13), which with (5.6)–(5.7)
   is u = Jn (v + q̈_est) + Kn z, q̈_est = Hn⁻¹ (Kn z − Cn q' − Gn) (5.3).
   z_d' is needed only when a rotor controller uses the derivative of its
   reference (PD); it is computed by the chain rule:
   z_d' = Kn⁻¹ [d/dt (Hn(q) w + bn(q, q'))|_w + Hn w'], the first term a
   central difference of the model along (q', q̈_est), w' from the link
   controllers' own state equations and q̈_est.

RK4 with fixed step, torques clipped to ±umax, Td subtracted at the motor.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..robots.kernels import terms
from .kernel import QMAX, _ctrl_deriv, _solve_free


@njit(cache=True, inline="always")
def _bank_out(Cc, Dc, off, xc, a, b, c, d, out):
    """out_i = C_i x_i + D_i (a_i, b_i, c_i, d_i) (unclipped)."""
    for i in range(out.size):
        s = Dc[i, 0] * a[i] + Dc[i, 1] * b[i] + Dc[i, 2] * c[i] + Dc[i, 3] * d[i]
        for k in range(off[i], off[i + 1]):
            s += Cc[k] * xc[k]
        out[i] = s


@njit(cache=True)
def _stage(kind, P, Kr, Jr, Pn, Kn, Jn, mode, t, q, qd, qM, qMd, x1, x2, r, rd, rdd, uff, td,
           umax, A1, B1, C1, D1, off1, A2, B2, C2, D2, off2, need_dot, free,
           H, b, Hp, bp, Hm, bm, rhs, tmp, Mw, idx, w, wdot, zd_, zdd_, v, qdd_est, z, zdot,
           qe, qde, u, dq, dqd, dqM, dqMd, dx1, dx2):
    n = q.size
    for i in range(n):
        z[i] = qM[i] - q[i]
        zdot[i] = qMd[i] - qd[i]
    if mode == 0:
        for i in range(n):
            u[i] = uff[i]
    elif mode == 1:
        _bank_out(C1, D1, off1, x1, r, rd, q, qd, u)
        _ctrl_deriv(A1, B1, off1, x1, r, rd, q, qd, dx1)
        for i in range(n):
            u[i] += uff[i]
    else:
        _bank_out(C1, D1, off1, x1, r, rd, q, qd, w)
        _ctrl_deriv(A1, B1, off1, x1, r, rd, q, qd, dx1)
        terms(kind, Pn, t, q, qd, H, b)
        for i in range(n):
            s = b[i]
            for j in range(n):
                s += H[i, j] * w[j]
            zd_[i] = s / Kn[i]                                  # (5.10)
            rhs[i] = Kn[i] * z[i] - b[i]
        _solve_free(H, rhs, free, qdd_est, Mw, idx)            # (5.3), nominal
        for i in range(n):
            zdd_[i] = 0.0
        if need_dot:
            # w' from the link controllers: C x' + D (r', r'', q', q̈_est)
            _bank_out(C1, D1, off1, dx1, rd, rdd, qd, qdd_est, wdot)
            nrm = 1.0
            for i in range(n):
                nrm = max(nrm, abs(qd[i]), abs(qdd_est[i]))
            eps = 1e-5 / nrm
            for i in range(n):
                qe[i] = q[i] + eps * qd[i]
                qde[i] = qd[i] + eps * qdd_est[i]
            terms(kind, Pn, t, qe, qde, Hp, bp)
            for i in range(n):
                qe[i] = q[i] - eps * qd[i]
                qde[i] = qd[i] - eps * qdd_est[i]
            terms(kind, Pn, t, qe, qde, Hm, bm)
            for i in range(n):
                s = (bp[i] - bm[i]) / (2 * eps)
                for j in range(n):
                    s += (Hp[i, j] - Hm[i, j]) / (2 * eps) * w[j] + H[i, j] * wdot[j]
                zdd_[i] = s / Kn[i]
        _bank_out(C2, D2, off2, x2, zd_, zdd_, z, zdot, v)
        _ctrl_deriv(A2, B2, off2, x2, zd_, zdd_, z, zdot, dx2)
        for i in range(n):
            u[i] = Jn[i] * (v[i] + qdd_est[i]) + Kn[i] * z[i] + uff[i]   # (5.13)
    for i in range(n):
        if u[i] > umax[i]:
            u[i] = umax[i]
        elif u[i] < -umax[i]:
            u[i] = -umax[i]
    # the plant, real parameters (2.17)-(2.18)
    terms(kind, P, t, q, qd, H, b)
    for i in range(n):
        rhs[i] = Kr[i] * z[i] - b[i]
    _solve_free(H, rhs, free, tmp, Mw, idx)
    for i in range(n):
        dq[i] = qd[i]
        dqd[i] = tmp[i]
        dqM[i] = qMd[i]
        dqMd[i] = (u[i] - td[i] - Kr[i] * z[i]) / Jr[i]


@njit(cache=True, parallel=True)
def run_flex(kind, P, Kr, Jr, Pn, Kn, Jn, mode, q, qd, qM, qMd, x1, x2,
             A1, B1, C1, D1, off1, A2, B2, C2, D2, off2, need_dot,
             step0, t0, dt, nsteps, Rr, Rrd, Rrdd, Uff, td, umax, rec_every,
             out_q, out_qd, out_qM, out_u, out_r, out_zd, status):
    """Integrate `nsteps` RK4 steps for every batch member (rows of P, Kr, Jr, q, ...).

    Rr, Rrd, Rrdd, Uff are given at t0 + j dt/2, j = 0 .. 2 nsteps. The state
    after global step s is recorded at index s // rec_every when divisible.
    """
    nb, n = q.shape
    m1, m2 = x1.shape[1], x2.shape[1]
    free = np.ones(n, np.bool_)
    for bi in prange(nb):
        if status[bi, 0] != 0:
            continue
        H = np.empty((n, n))
        Hp = np.empty((n, n))
        Hm = np.empty((n, n))
        b = np.empty(n)
        bp = np.empty(n)
        bm = np.empty(n)
        rhs = np.empty(n)
        tmp = np.empty(n)
        Mw = np.empty((n, n + 1))
        idx = np.empty(n, np.int64)
        w = np.zeros(n)
        wdot = np.zeros(n)
        zd_ = np.zeros(n)
        zdd_ = np.zeros(n)
        v = np.zeros(n)
        qdd_est = np.zeros(n)
        z = np.empty(n)
        zdot = np.empty(n)
        qe = np.empty(n)
        qde = np.empty(n)
        u = np.empty(n)
        r = np.empty(n)
        rd = np.empty(n)
        rdd = np.empty(n)
        uf = np.empty(n)
        kq = np.zeros((4, 4, n))
        kx1 = np.zeros((4, m1))
        kx2 = np.zeros((4, m2))
        s_q = np.empty((4, n))
        s_x1 = np.empty(m1)
        s_x2 = np.empty(m2)
        Q = (q[bi], qd[bi], qM[bi], qMd[bi])
        X1 = x1[bi]
        X2 = x2[bi]
        p, kr, jr = P[bi], Kr[bi], Jr[bi]
        for i in range(nsteps):
            gstep = step0 + i
            t = t0 + i * dt
            for st in range(4):
                h = 0.0 if st == 0 else (0.5 * dt if st < 3 else dt)
                ri = 2 * i if st == 0 else (2 * i + 1 if st < 3 else 2 * i + 2)
                for c in range(4):
                    for j in range(n):
                        s_q[c, j] = Q[c][j] + (h * kq[st - 1, c, j] if st > 0 else 0.0)
                for j in range(m1):
                    s_x1[j] = X1[j] + (h * kx1[st - 1, j] if st > 0 else 0.0)
                for j in range(m2):
                    s_x2[j] = X2[j] + (h * kx2[st - 1, j] if st > 0 else 0.0)
                for j in range(n):
                    r[j] = Rr[ri, j]
                    rd[j] = Rrd[ri, j]
                    rdd[j] = Rrdd[ri, j]
                    uf[j] = Uff[ri, j]
                _stage(kind, p, kr, jr, Pn, Kn, Jn, mode, t + h, s_q[0], s_q[1], s_q[2], s_q[3],
                       s_x1, s_x2, r, rd, rdd, uf, td, umax, A1, B1, C1, D1, off1, A2, B2, C2, D2,
                       off2, need_dot, free, H, b, Hp, bp, Hm, bm, rhs, tmp, Mw, idx, w, wdot,
                       zd_, zdd_, v, qdd_est, z, zdot, qe, qde, u, kq[st, 0], kq[st, 1],
                       kq[st, 2], kq[st, 3], kx1[st], kx2[st])
            for c in range(4):
                for j in range(n):
                    Q[c][j] += dt / 6.0 * (kq[0, c, j] + 2 * kq[1, c, j] + 2 * kq[2, c, j]
                                           + kq[3, c, j])
            for j in range(m1):
                X1[j] += dt / 6.0 * (kx1[0, j] + 2 * kx1[1, j] + 2 * kx1[2, j] + kx1[3, j])
            for j in range(m2):
                X2[j] += dt / 6.0 * (kx2[0, j] + 2 * kx2[1, j] + 2 * kx2[2, j] + kx2[3, j])
            for j in range(n):
                bad = False
                for c in range(4):
                    lim = QMAX if c % 2 == 0 else 1e4 * QMAX
                    if not (abs(Q[c][j]) < lim):
                        bad = True
                if bad:
                    status[bi, 0] = 1
                    status[bi, 1] = gstep + 1
                    status[bi, 2] = j
            if status[bi, 0] != 0:
                break
            if (gstep + 1) % rec_every == 0:
                k = (gstep + 1) // rec_every
                for j in range(n):
                    r[j] = Rr[2 * i + 2, j]
                    rd[j] = Rrd[2 * i + 2, j]
                    rdd[j] = Rrdd[2 * i + 2, j]
                    uf[j] = Uff[2 * i + 2, j]
                _stage(kind, p, kr, jr, Pn, Kn, Jn, mode, t + dt, Q[0], Q[1], Q[2], Q[3], X1, X2,
                       r, rd, rdd, uf, td, umax, A1, B1, C1, D1, off1, A2, B2, C2, D2, off2,
                       need_dot, free, H, b, Hp, bp, Hm, bm, rhs, tmp, Mw, idx, w, wdot, zd_,
                       zdd_, v, qdd_est, z, zdot, qe, qde, u, s_q[0], s_q[1], s_q[2], s_q[3],
                       s_x1, s_x2)
                for j in range(n):
                    out_q[bi, k, j] = Q[0][j]
                    out_qd[bi, k, j] = Q[1][j]
                    out_qM[bi, k, j] = Q[2][j]
                    out_u[bi, k, j] = u[j]
                    out_r[bi, k, j] = r[j]
                    out_zd[bi, k, j] = zd_[j]
