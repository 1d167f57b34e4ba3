"""The compiled core of the simulation engine (numba): one RK4 step, one
divergence check, one recorder, one metrics accumulator for every robot kind,
controller form and batch size. This module is a template:
:mod:`twodof.sim.specialize` compiles a copy of it for each robot kind and
plant type, with the kind's kernel functions in place of the two names
marked ``SPECIALIZE`` below, so that the model is inlined into the
integrator (numba compiles one machine-code loop per kind; a call through a
function pointer or a literal-dispatch overload would cost reference counts
on every array in every stage).

A call integrates a batch of robots over one segment of constant parameters
and disturbance. Each batch member's state is one flat vector

    rigid:     x = (q, q', x_c)                     n + n + m
    flexible:  x = (q, q', q_M, q_M', x_1, x_2)     4 n + m1 + m2

advanced by classical Runge–Kutta 4 with fixed step dt. Controllers are
sparse linear banks (:mod:`twodof.sim.bank`): x_c' = A x_c + B w (analog,
integrated with the plant) or x_c[k+1] = A x_c[k] + B w[k] (digital,
sampled every ``ns`` steps, output held), u = C x_c + D w, with
w = (r_i, r'_i, y_i, y'_i) for every joint i. Modes: 0 open loop (u = u_ff),
1 one controller per joint, 2 the cascade on inverse dynamics (5.8)–(5.15)
(see :mod:`twodof.control.cascade`).

Samples are the states at t_k = k dt: the recorder keeps every ``every``-th,
the metrics see all of them (max |e|, IAE, peak |u|, the largest |e| in
time windows, the last sample outside the settling band in phases,
samples at the torque limit). A sample's u is the torque at t_k (analog) or
the one held over the step ending at t_k (digital).

The integrator is compiled without numba's reference counting
(``_nrt=False``): every array it touches is allocated before it starts
(:func:`_member`), and none is created or released inside, so passing the
named tuples of :mod:`twodof.sim.layout` between its pieces costs nothing.
With reference counting, the atomic counter updates on the arrays of those
tuples cost several times the step itself.
"""

from __future__ import annotations


import numpy as np
from numba import njit, prange

from twodof.robots.registry import template_dynamics as _dynamics  # SPECIALIZE
from twodof.robots.registry import template_prepare as _prepare  # SPECIALIZE
from twodof.sim.layout import (IAE, MAXE, OC, OP, OV, PEAKU, PREVE, PREVT, QMAX, R, RD,
                               RDD, SAT, UFF, XC, XP, XV, Work)

FLEXIBLE = False  # SPECIALIZE: True in the copy for Spong's flexible-joint model

__all__ = ["run_serial", "run_parallel", "eval_terms"]


# ------------------------------------------------------------------ small pieces

@njit(cache=True, inline="always")
def _solve_free(H, rhs, free, out, M, idx):
    """out = H⁻¹ rhs on the free joints (Gaussian elimination with partial pivoting,
    closed form for one or two free joints); 0 on locked joints."""
    n = rhs.size
    f = 0
    for i in range(n):
        out[i] = 0.0
        if free[i]:
            idx[f] = i
            f += 1
    if f == 1:
        out[idx[0]] = rhs[idx[0]] / H[idx[0], idx[0]]
        return
    if f == 2:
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
def _bank_in(BN, b, x, off, w, v):
    """v = (x_c, w): bank b's states (from x[off]) and the inputs w."""
    m = BN[b]
    for i in range(m):
        v[i] = x[off + i]
    for i in range(w.size):
        v[m + i] = w[i]


@njit(cache=True, inline="always")
def _bank_out(BI, BF, b, v, out):
    """out = [C D] v for bank b."""
    for i in range(out.size):
        acc = 0.0
        for k in range(BI[b, OP, i], BI[b, OP, i + 1]):
            acc += BF[b, OV, k] * v[BI[b, OC, k]]
        out[i] = acc


@njit(cache=True, inline="always")
def _bank_next(BI, BF, BN, b, v, dx, off):
    """dx[off:] = [A B] v for bank b (the derivative, or the next sampled state)."""
    for i in range(BN[b]):
        acc = 0.0
        for k in range(BI[b, XP, i], BI[b, XP, i + 1]):
            acc += BF[b, XV, k] * v[BI[b, XC, k]]
        dx[off + i] = acc


@njit(cache=True, inline="always")
def _inputs(w, REF, ri, x, n):
    """w = (r_i, r'_i, q_i, q'_i) at half-step ri, q and q' read from the state x."""
    for i in range(n):
        w[4 * i] = REF[R, ri, i]
        w[4 * i + 1] = REF[RD, ri, i]
        w[4 * i + 2] = x[i]
        w[4 * i + 3] = x[n + i]


@njit(cache=True, inline="always")
def _clip(u, umax):
    for i in range(u.size):
        if u[i] > umax[i]:
            u[i] = umax[i]
        elif u[i] < -umax[i]:
            u[i] = -umax[i]


@njit(cache=True, inline="always")
def _diverged(x, n, blocks):
    """The first joint whose position or speed left the bound (or is not finite), or -1."""
    for c in range(blocks):
        lim = QMAX if c % 2 == 0 else 1e4 * QMAX
        for j in range(n):
            if not (abs(x[c * n + j]) < lim):
                return j
    return -1


# ------------------------------------------------------------------ a stage

@njit(cache=True, inline="always")
def _cascade(ctrl, dr, wk, xs, dx, t, ri):
    """u of the cascade (5.8)-(5.15) on the nominal model (Hn, bn, Kn, Jn) at stage (t, xs):
    the link bank's w gives z_d (5.10), the rotor bank's v gives u (5.13)."""
    n = wk.u.size
    o1 = 4 * n
    o2 = o1 + ctrl.BN[0]
    BI, BF, BN, REF, Kn, vb = ctrl.BI, ctrl.BF, ctrl.BN, dr.REF, ctrl.Kn, wk.vb
    z, zdot, zd, zdd, qde, wv = wk.z, wk.zdot, wk.zd, wk.zdd, wk.qde, wk.wv
    for j in range(n):
        z[j] = xs[2 * n + j] - xs[j]
        zdot[j] = xs[3 * n + j] - xs[n + j]
    _inputs(wk.w, REF, ri, xs, n)
    _bank_in(BN, 0, xs, o1, wk.w, vb)
    _bank_out(BI, BF, 0, vb, wv)
    _bank_next(BI, BF, BN, 0, vb, dx, o1)
    _dynamics(wk.cn, t, xs, wk.Hn, wk.bn)
    for j in range(n):
        acc = wk.bn[j]
        for l in range(n):
            acc += wk.Hn[j, l] * wv[l]
        zd[j] = acc / Kn[j]                                        # z_d (5.10)
        wk.rhs[j] = Kn[j] * z[j] - wk.bn[j]
    _solve_free(wk.Hn, wk.rhs, wk.free, qde, wk.Mw, wk.idx)         # q̈ estimate (5.3)
    for j in range(n):
        zdd[j] = 0.0
    if ctrl.need_dot:
        # z_d' by the chain rule: w' = C x_1' + D (r', r'', q', q̈_est), and a central
        # difference of the nominal model along (q', q̈_est)
        w2 = wk.w2
        for j in range(n):
            w2[4 * j] = REF[RD, ri, j]
            w2[4 * j + 1] = REF[RDD, ri, j]
            w2[4 * j + 2] = xs[n + j]
            w2[4 * j + 3] = qde[j]
        _bank_in(BN, 0, dx, o1, w2, vb)
        _bank_out(BI, BF, 0, vb, wk.wdot)
        nrm = 1.0
        for j in range(n):
            nrm = max(nrm, abs(xs[n + j]), abs(qde[j]))
        eps = 1e-5 / nrm
        xe = wk.xe
        for j in range(n):
            xe[j] = xs[j] + eps * xs[n + j]
            xe[n + j] = xs[n + j] + eps * qde[j]
        _dynamics(wk.cn, t, xe, wk.Hp, wk.bp)
        for j in range(n):
            xe[j] = xs[j] - eps * xs[n + j]
            xe[n + j] = xs[n + j] - eps * qde[j]
        _dynamics(wk.cn, t, xe, wk.Hm, wk.bm)
        for j in range(n):
            acc = (wk.bp[j] - wk.bm[j]) / (2 * eps)
            for l in range(n):
                acc += (wk.Hp[j, l] - wk.Hm[j, l]) / (2 * eps) * wv[l] + wk.Hn[j, l] * wk.wdot[l]
            zdd[j] = acc / Kn[j]
    w2 = wk.w2
    for j in range(n):
        w2[4 * j] = zd[j]
        w2[4 * j + 1] = zdd[j]
        w2[4 * j + 2] = z[j]
        w2[4 * j + 3] = zdot[j]
    _bank_in(BN, 1, xs, o2, w2, vb)
    _bank_out(BI, BF, 1, vb, wk.v)
    _bank_next(BI, BF, BN, 1, vb, dx, o2)
    for j in range(n):
        wk.u[j] = ctrl.Jn[j] * (wk.v[j] + qde[j]) + Kn[j] * z[j] + REF[UFF, ri, j]   # (5.13)


@njit(cache=True, inline="always")
def _controls(ctrl, dr, wk, xs, dx, t, ri, o1):
    """wk.u at stage (t, xs) and the derivatives of the controllers' states (from o1)."""
    n = wk.u.size
    u = wk.u
    for j in range(o1, xs.size):
        dx[j] = 0.0
    if ctrl.mode == 1:
        if ctrl.ns != 0:
            for j in range(n):
                u[j] = wk.uh[j]                  # held (u_ff and the limits already in it)
            return
        _inputs(wk.w, dr.REF, ri, xs, n)
        _bank_in(ctrl.BN, 0, xs, o1, wk.w, wk.vb)
        _bank_out(ctrl.BI, ctrl.BF, 0, wk.vb, u)
        _bank_next(ctrl.BI, ctrl.BF, ctrl.BN, 0, wk.vb, dx, o1)
        for j in range(n):
            u[j] += dr.REF[UFF, ri, j]
    elif ctrl.mode == 0:
        for j in range(n):
            u[j] = dr.REF[UFF, ri, j]
    elif FLEXIBLE:                               # mode 2 (the engine checks the robot)
        _cascade(ctrl, dr, wk, xs, dx, t, ri)
    _clip(u, ctrl.umax)


@njit(cache=True, inline="always")
def _plant(wk, xs, dx, t):
    """The plant's state derivatives under wk.u, real parameters: (2.1) H q'' + C q' + G +
    Td = u, or Spong's (2.17)-(2.18) when FLEXIBLE."""
    n = wk.u.size
    u, TD, fm, rhs = wk.u, wk.TD, wk.fm, wk.rhs
    _dynamics(wk.c, t, xs, wk.H, wk.bv)
    if FLEXIBLE:
        for j in range(n):
            wk.z[j] = xs[2 * n + j] - xs[j]
            rhs[j] = wk.Kr[j] * wk.z[j] - wk.bv[j]
    else:
        for j in range(n):
            rhs[j] = u[j] - TD[j] - wk.bv[j]
    _solve_free(wk.H, rhs, wk.free, wk.qdd, wk.Mw, wk.idx)
    for j in range(n):
        dx[j] = xs[n + j] * fm[j]
        dx[n + j] = wk.qdd[j]
    if FLEXIBLE:
        for j in range(n):
            dx[2 * n + j] = xs[3 * n + j] * fm[j]
            dx[3 * n + j] = (u[j] - TD[j] - wk.Kr[j] * wk.z[j]) / wk.Jr[j] * fm[j]


@njit(cache=True, inline="always")
def _sample_controllers(ctrl, dr, wk, x, uh, ri, o1):
    """A controller sample: the held torque u(k) and the states x_c(k+1) from w(k)."""
    n = uh.size
    _inputs(wk.w, dr.REF, ri, x, n)
    _bank_in(ctrl.BN, 0, x, o1, wk.w, wk.vb)
    _bank_out(ctrl.BI, ctrl.BF, 0, wk.vb, uh)
    for j in range(n):
        uh[j] += dr.REF[UFF, ri, j]
    _clip(uh, ctrl.umax)
    _bank_next(ctrl.BI, ctrl.BF, ctrl.BN, 0, wk.vb, x, o1)


# ------------------------------------------------------------------ samples

@njit(cache=True, inline="always")
def _record(rec, wk, bi, k, x):
    """Keep sample k of member bi (state x, torque wk.us) when it is on the recording grid."""
    if rec.every > 0 and k % rec.every == 0:
        kk = k // rec.every
        n = wk.us.size
        for j in range(n):
            rec.q[bi, kk, j] = x[j]
            rec.qd[bi, kk, j] = x[n + j]
            rec.u[bi, kk, j] = wk.us[j]
        if FLEXIBLE:
            for j in range(n):
                rec.qM[bi, kk, j] = x[2 * n + j]
                rec.zd[bi, kk, j] = wk.zd[j]


@njit(cache=True, inline="always")
def _measure(met, wk, bi, k, t):
    """Feed sample k (time t; |e| per joint in wk.ae, torque wk.us) to the metrics."""
    ACC, ae, u = met.ACC, wk.ae, wk.us
    for j in range(ae.size):
        a = ae[j]
        if a > ACC[bi, j, MAXE]:
            ACC[bi, j, MAXE] = a
        au = abs(u[j])
        if au > ACC[bi, j, PEAKU]:
            ACC[bi, j, PEAKU] = au
        if k > 0:
            ACC[bi, j, IAE] += 0.5 * (a + ACC[bi, j, PREVE]) * (t - ACC[bi, j, PREVT])
        ACC[bi, j, PREVE] = a
        ACC[bi, j, PREVT] = t
        if au >= met.umax[j]:
            ACC[bi, j, SAT] += 1.0
    for w in range(met.WB.shape[1]):
        if met.WB[0, w] <= k and k < met.WB[1, w]:
            for j in range(ae.size):
                if ae[j] > met.WIN[bi, j, w]:
                    met.WIN[bi, j, w] = ae[j]
    for p in range(met.PB.shape[1]):
        if met.PB[0, p] <= k and k < met.PB[1, p]:
            for j in range(ae.size):
                if not (ae[j] <= met.band):          # NaN counts as outside
                    met.OVER[bi, j, p] = k


# ------------------------------------------------------------------ one batch member

@njit(cache=True, _nrt=False, error_model="numpy", fastmath={"contract", "arcp", "nsz"})
def _integrate(ctrl, dr, st, rec, met, wk, bi):
    """Integrate member bi over the segment `dr` with the work arrays wk (no allocation,
    no reference counting: see the module docstring)."""
    x = st.x[bi]
    uh = st.uhold[bi]
    n = uh.size
    nx = x.size
    blocks = 4 if FLEXIBLE else 2
    o1 = blocks * n                      # first controller state
    held = ctrl.ns != 0 and ctrl.mode == 1
    kk, xs = wk.kk, wk.xs
    dt = dr.dt
    for i in range(dr.nsteps + 1):
        last = i == dr.nsteps            # the end of the segment: a sample at most
        if last and not dr.final:
            return
        g = dr.step0 + i
        t = dr.t0 + i * dt
        ri = 2 * i
        if held:
            for j in range(n):
                wk.us[j] = uh[j]         # the torque held over the step ending at t_g
            if not last and g % ctrl.ns == 0:
                _sample_controllers(ctrl, dr, wk, x, uh, ri, o1)
        for s in range(4):
            if s == 0:
                tt, rr = t, ri
                for j in range(nx):
                    xs[j] = x[j]
            else:
                h = 0.5 * dt
                tt, rr = t + h, ri + 1
                if s == 3:
                    h = dt
                    tt, rr = t + dt, ri + 2
                for j in range(nx):
                    xs[j] = x[j] + h * kk[s - 1, j]
            dx = kk[s]
            _controls(ctrl, dr, wk, xs, dx, tt, rr, o1)
            if s == 0:
                # the sample at t_g: the state before the step, with the torque at t_g
                # (analog) or held over the step ending at t_g (digital)
                if not held:
                    for j in range(n):
                        wk.us[j] = wk.u[j]
                for j in range(n):
                    wk.ae[j] = abs(dr.REF[R, ri, j] - x[j])
                _record(rec, wk, bi, g, x)
                _measure(met, wk, bi, g, g * dt)
                if last:
                    return
            _plant(wk, xs, dx, tt)
        for j in range(nx):
            x[j] += dt / 6.0 * (kk[0, j] + 2 * kk[1, j] + 2 * kk[2, j] + kk[3, j])
        jbad = _diverged(x, n, blocks)
        if jbad >= 0:
            st.status[bi, 0] = 1
            st.status[bi, 1] = g + 1
            st.status[bi, 2] = jbad
            return


@njit(cache=True)
def _member(plant, ctrl, dr, st, rec, met, bi):
    """Allocate member bi's work arrays, prepare its constants, integrate."""
    if st.status[bi, 0] != 0:
        return
    n = plant.free.size
    nx = st.x.shape[1]
    fm = np.zeros(n)
    for j in range(n):
        if plant.free[j]:
            fm[j] = 1.0
    wk = Work(np.empty(plant.nconst), np.empty(plant.nconst), plant.TD[bi], plant.K[bi],
              plant.J[bi], fm, plant.free, np.zeros((n, n)), np.zeros((n, n)),
              np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n + 1)), np.zeros(n, np.int64),
              np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
              np.zeros(n), np.zeros(n), np.zeros(4 * n), np.zeros(4 * n), np.zeros(2 * n),
              np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
              np.zeros(n), np.zeros(n), np.zeros(n), np.zeros((4, nx)), np.zeros(nx),
              np.zeros(nx), st.uhold[bi], np.zeros(nx + 4 * n))
    _prepare(plant.P[bi], wk.c)
    if ctrl.mode == 2:
        _prepare(ctrl.Pn, wk.cn)
    _integrate(ctrl, dr, st, rec, met, wk, bi)


@njit(cache=True)
def run_serial(plant, ctrl, dr, st, rec, met):
    """Integrate one segment for every batch member, one after the other."""
    for bi in range(st.x.shape[0]):
        _member(plant, ctrl, dr, st, rec, met, bi)


@njit(cache=True, parallel=True)
def run_parallel(plant, ctrl, dr, st, rec, met):
    """As :func:`run_serial`, the batch members spread over numba's threads."""
    for bi in prange(st.x.shape[0]):
        _member(plant, ctrl, dr, st, rec, met, bi)


@njit(cache=True, parallel=True)
def eval_terms(P, t, X, H, b, nconst):
    """H and b = C q' + G for M states at once (rows of P, t, X = (q, q'))."""
    for m in prange(X.shape[0]):
        c = np.empty(nconst)
        _prepare(P[m], c)
        _dynamics(c, t[m], X[m], H[m], b[m])
