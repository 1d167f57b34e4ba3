"""The compiled core of the simulation engine (numba).

One call integrates a batch of rigid robots in closed loop with a linear
controller bank over one segment of constant parameters and disturbance:
fixed-step classical Runge–Kutta 4 on the plant, with the controller either
integrated with it (analog) or sampled every `ns` steps with zero-order
hold (digital). The robot's H(q) and b = C q' + G come from
:func:`twodof.robots.kernels.terms`, the reference (r, r') is given on the
half-step grid the RK4 stages need. Locked joints keep q' = q'' = 0 (their
rows of H q'' = τ − b are dropped). Torques are clipped to ±umax.

Status per batch member: 0 ok, 1 diverged (|q| > QMAX or not finite) with
the step and joint recorded.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from ..robots.kernels import terms

QMAX = 1e4  #: |q| beyond this (rad or m), or |q'| beyond 1e4 QMAX, is divergence


@njit(cache=True, inline="always")
def _solve_free(H, rhs, free, out, M, idx):
    """out = H⁻¹ rhs on the free joints (Gaussian elimination with partial pivoting,
    work arrays M (n, n+1) and idx (n,) preallocated); 0 on locked joints."""
    n = rhs.size
    f = 0
    for i in range(n):
        out[i] = 0.0
        if free[i]:
            idx[f] = i
            f += 1
    if f == 2:      # the common planar / bench case in closed form
        i0, i1 = idx[0], idx[1]
        a, b, c, d = H[i0, i0], H[i0, i1], H[i1, i0], H[i1, i1]
        det = a * d - b * c
        out[i0] = (d * rhs[i0] - b * rhs[i1]) / det
        out[i1] = (a * rhs[i1] - c * rhs[i0]) / det
        return
    for a in range(f):
        for c in range(f):
            M[a, c] = H[idx[a], idx[c]]
        M[a, f] = rhs[idx[a]]
    for c in range(f):
        piv = c
        for a in range(c + 1, f):
            if abs(M[a, c]) > abs(M[piv, c]):
                piv = a
        if piv != c:
            for cc in range(f + 1):
                tmp = M[c, cc]
                M[c, cc] = M[piv, cc]
                M[piv, cc] = tmp
        for a in range(c + 1, f):
            fac = M[a, c] / M[c, c]
            for cc in range(c, f + 1):
                M[a, cc] -= fac * M[c, cc]
    for a in range(f - 1, -1, -1):
        s = M[a, f]
        for cc in range(a + 1, f):
            s -= M[a, cc] * out[idx[cc]]
        out[idx[a]] = s / M[a, a]


@njit(cache=True, inline="always")
def _control(Cc, Dc, off, xc, r, rd, y, yd, umax, u):
    """u_i = C_i x_i + D_i (r_i, r'_i, y_i, y'_i), clipped to ±umax_i (block-diagonal bank)."""
    for i in range(u.size):
        s = Dc[i, 0] * r[i] + Dc[i, 1] * rd[i] + Dc[i, 2] * y[i] + Dc[i, 3] * yd[i]
        for k in range(off[i], off[i + 1]):
            s += Cc[k] * xc[k]
        if s > umax[i]:
            s = umax[i]
        elif s < -umax[i]:
            s = -umax[i]
        u[i] = s


@njit(cache=True, inline="always")
def _plant_deriv(kind, p, t, q, qd, u, td, free, H, b, rhs, qdd, M, idx):
    terms(kind, p, t, q, qd, H, b)
    for i in range(q.size):
        rhs[i] = u[i] - td[i] - b[i]
    _solve_free(H, rhs, free, qdd, M, idx)


@njit(cache=True, inline="always")
def _ctrl_deriv(A, Bc, off, xc, r, rd, y, yd, dxc):
    """x_i' = A_i x_i + B_i (r_i, r'_i, y_i, y'_i) per joint block (or x[k+1] when digital)."""
    for i in range(r.size):
        for k in range(off[i], off[i + 1]):
            s = Bc[k, 0] * r[i] + Bc[k, 1] * rd[i] + Bc[k, 2] * y[i] + Bc[k, 3] * yd[i]
            for kk in range(off[i], off[i + 1]):
                s += A[k, kk] * xc[kk]
            dxc[k] = s


@njit(cache=True, parallel=True)
def run(kind, P, q, qd, xc, uhold, A, Bc, Cc, Dc, off, digital, ns, step0, t0, dt, nsteps,
        Rr, Rrd, td, umax, free, rec_every, out_q, out_qd, out_u, out_r, status):
    """Integrate `nsteps` steps from t0 for every batch member b (rows of P, q, qd, xc).

    The controller bank is block diagonal: joint i owns states off[i]:off[i+1], with
    A (m, m), Bc (m, 4), Cc (m,), Dc (n, 4) for its inputs (r_i, r'_i, y_i, y'_i).
    q, qd, xc, uhold are updated in place. `step0` is the global index of the
    first step; the state after global step s is recorded at out_*[b, s // rec_every]
    whenever s is a multiple of `rec_every`. Rr, Rrd hold r, r' at t0 + j dt/2,
    j = 0 .. 2 nsteps.
    """
    nb = q.shape[0]
    n = q.shape[1]
    m = xc.shape[1]
    for bi in prange(nb):
        if status[bi, 0] != 0:
            continue
        p = P[bi]
        H = np.empty((n, n))
        bv = np.empty(n)
        rhs = np.empty(n)
        u = np.empty(n)
        rr = np.empty(n)
        rrd = np.empty(n)
        kq = np.zeros((4, n))
        kqd = np.zeros((4, n))
        kx = np.zeros((4, m))
        qs = np.empty(n)
        qds = np.empty(n)
        xs = np.empty(m)
        Mw = np.empty((n, n + 1))
        idx = np.empty(n, np.int64)
        qq = q[bi]
        qv = qd[bi]
        xx = xc[bi]
        uh = uhold[bi]
        for i in range(nsteps):
            gstep = step0 + i
            t = t0 + i * dt
            if digital and gstep % ns == 0:
                for j in range(n):
                    rr[j] = Rr[2 * i, j]
                    rrd[j] = Rrd[2 * i, j]
                _control(Cc, Dc, off, xx, rr, rrd, qq, qv, umax, uh)
                _ctrl_deriv(A, Bc, off, xx, rr, rrd, qq, qv, xs)   # x[k+1] = A x[k] + B w[k]
                for j in range(m):
                    xx[j] = xs[j]
            # RK4 stages at t, t + dt/2, t + dt/2, t + dt
            for st in range(4):
                if st == 0:
                    ts, ri = t, 2 * i
                    for j in range(n):
                        qs[j] = qq[j]
                        qds[j] = qv[j]
                    for j in range(m):
                        xs[j] = xx[j]
                else:
                    h = 0.5 * dt if st < 3 else dt
                    ts, ri = (t + 0.5 * dt, 2 * i + 1) if st < 3 else (t + dt, 2 * i + 2)
                    for j in range(n):
                        qs[j] = qq[j] + h * kq[st - 1, j]
                        qds[j] = qv[j] + h * kqd[st - 1, j]
                    for j in range(m):
                        xs[j] = xx[j] + h * kx[st - 1, j]
                if digital:
                    for j in range(n):
                        u[j] = uh[j]
                else:
                    for j in range(n):
                        rr[j] = Rr[ri, j]
                        rrd[j] = Rrd[ri, j]
                    _control(Cc, Dc, off, xs, rr, rrd, qs, qds, umax, u)
                    _ctrl_deriv(A, Bc, off, xs, rr, rrd, qs, qds, kx[st])
                _plant_deriv(kind, p, ts, qs, qds, u, td, free, H, bv, rhs, kqd[st], Mw, idx)
                for j in range(n):
                    kq[st, j] = qds[j] if free[j] else 0.0
            for j in range(n):
                qq[j] += dt / 6.0 * (kq[0, j] + 2 * kq[1, j] + 2 * kq[2, j] + kq[3, j])
                qv[j] += dt / 6.0 * (kqd[0, j] + 2 * kqd[1, j] + 2 * kqd[2, j] + kqd[3, j])
            if not digital:
                for j in range(m):
                    xx[j] += dt / 6.0 * (kx[0, j] + 2 * kx[1, j] + 2 * kx[2, j] + kx[3, j])
            for j in range(n):
                if not (abs(qq[j]) < QMAX) or not (abs(qv[j]) < 1e4 * QMAX):
                    status[bi, 0] = 1
                    status[bi, 1] = gstep + 1
                    status[bi, 2] = j
            if status[bi, 0] != 0:
                break
            if (gstep + 1) % rec_every == 0:
                k = (gstep + 1) // rec_every
                for j in range(n):
                    out_q[bi, k, j] = qq[j]
                    out_qd[bi, k, j] = qv[j]
                    out_r[bi, k, j] = Rr[2 * i + 2, j]
                if digital:
                    for j in range(n):
                        out_u[bi, k, j] = uh[j]      # the held torque of the step just ended
                else:
                    for j in range(n):
                        rr[j] = Rr[2 * i + 2, j]
                        rrd[j] = Rrd[2 * i + 2, j]
                    _control(Cc, Dc, off, xx, rr, rrd, qq, qv, umax, u)
                    for j in range(n):
                        out_u[bi, k, j] = u[j]


@njit(cache=True)
def advance(kind, p, t0, q, qd, u, td, free, dt, nsub):
    """Advance one rigid robot by nsub RK4 steps of dt under a held torque u (ZOH);
    q, qd updated in place. The simulated hardware of the run-time loop uses this."""
    n = q.size
    H = np.empty((n, n))
    b = np.empty(n)
    rhs = np.empty(n)
    Mw = np.empty((n, n + 1))
    idx = np.empty(n, np.int64)
    kq = np.zeros((4, n))
    kqd = np.zeros((4, n))
    qs = np.empty(n)
    qds = np.empty(n)
    for i in range(nsub):
        t = t0 + i * dt
        for st in range(4):
            h = 0.0 if st == 0 else (0.5 * dt if st < 3 else dt)
            for j in range(n):
                qs[j] = q[j] + (h * kq[st - 1, j] if st > 0 else 0.0)
                qds[j] = qd[j] + (h * kqd[st - 1, j] if st > 0 else 0.0)
            _plant_deriv(kind, p, t + h, qs, qds, u, td, free, H, b, rhs, kqd[st], Mw, idx)
            for j in range(n):
                kq[st, j] = qds[j] if free[j] else 0.0
        for j in range(n):
            q[j] += dt / 6.0 * (kq[0, j] + 2 * kq[1, j] + 2 * kq[2, j] + kq[3, j])
            qd[j] += dt / 6.0 * (kqd[0, j] + 2 * kqd[1, j] + 2 * kqd[2, j] + kqd[3, j])
