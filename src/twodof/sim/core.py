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
from twodof.sim.layout import (IAE, MAXE, PEAKU, PREVE, PREVT, QMAX, R, RD, RDD, SAT, UFF,
                               Work)

FLEXIBLE = False  # SPECIALIZE: True in the copy for Spong's flexible-joint model
NJ = 0  # SPECIALIZE: the number of joints in the copy compiled for one (a constant, so that
#         every loop over the joints is unrolled)

__all__ = ["run_serial", "run_parallel", "NJ"]


# ------------------------------------------------------------------ small pieces

@njit(cache=True, inline="always")
def _solve_free(H, rhs, idx, f, out, M):
    """out = H⁻¹ rhs on the f free joints idx[:f] (Gaussian elimination with partial
    pivoting, closed form for one or two); 0 on locked joints."""
    if f < NJ:
        for i in range(NJ):
            out[i] = 0.0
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
def _solve_small(H, rhs, idx, f, out, M):
    """:func:`_solve_free` of a copy for one or two joints: the closed forms alone."""
    if f == NJ:                   # every joint free: constant indices (NJ is compiled in)
        if NJ == 1:
            out[0] = rhs[0] / H[0, 0]
            return
        a, b, c, d = H[0, 0], H[0, 1], H[1, 0], H[1, 1]
        det = a * d - b * c
        out[0] = (d * rhs[0] - b * rhs[1]) / det
        out[1] = (a * rhs[1] - c * rhs[0]) / det
        return
    for i in range(NJ):
        out[i] = 0.0
    if f == 1:
        out[idx[0]] = rhs[idx[0]] / H[idx[0], idx[0]]


@njit(cache=True, inline="always")
def _bank_out(BO, BD, b, x, off, w, out):
    """out_i = x_0 + D_i . w_i for every joint i of bank b (x_0: its first state, at
    x[off + BO[b, i]]; none when it has no state)."""
    for i in range(NJ):
        acc = BD[b, i, 0] * w[i, 0] + BD[b, i, 1] * w[i, 1] + BD[b, i, 2] * w[i, 2] \
            + BD[b, i, 3] * w[i, 3]
        if BO[b, i + 1] > BO[b, i]:
            acc += x[off + BO[b, i]]
        out[i] = acc


@njit(cache=True, inline="always")
def _bank_next(BO, BF, b, x, off, w, dx):
    """dx[off + k] = a_k x_0 + x_{k+1} + B_k . w_i for every state k of bank b (the
    derivative, or the next sampled state; observable canonical form)."""
    for i in range(NJ):
        s0, s1 = BO[b, i], BO[b, i + 1]
        if s1 == s0:
            continue
        x0 = x[off + s0]
        w0, w1, w2, w3 = w[i, 0], w[i, 1], w[i, 2], w[i, 3]
        for k in range(s0, s1):
            acc = BF[b, k, 0] * x0 + BF[b, k, 1] * w0 + BF[b, k, 2] * w1 + BF[b, k, 3] * w2 \
                + BF[b, k, 4] * w3
            if k + 1 < s1:
                acc += x[off + k + 1]
            dx[off + k] = acc


@njit(cache=True, inline="always")
def _joint_inputs(w, REF, ri, x):
    """w_i = (r_i, r'_i, q_i, q'_i) at half-step ri, q and q' read from the state x."""
    n = NJ
    for i in range(n):
        w[i, 0] = REF[ri, R, i]
        w[i, 1] = REF[ri, RD, i]
        w[i, 2] = x[i]
        w[i, 3] = x[n + i]


@njit(cache=True, inline="always")
def _clip(u, umax):
    if umax[0] == np.inf and umax.size == 1:
        return
    for i in range(NJ):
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
    n = NJ
    o1 = 4 * n
    o2 = o1 + ctrl.BO[0, n]
    BO, BF, BD, REF, Kn = ctrl.BO, ctrl.BF, ctrl.BD, dr.REF, ctrl.Kn
    z, zdot, zd, zdd, qde, wv = wk.z, wk.zdot, wk.zd, wk.zdd, wk.qde, wk.wv
    for j in range(n):
        z[j] = xs[2 * n + j] - xs[j]
        zdot[j] = xs[3 * n + j] - xs[n + j]
    _joint_inputs(wk.w, REF, ri, xs)
    _bank_out(BO, BD, 0, xs, o1, wk.w, wv)
    _bank_next(BO, BF, 0, xs, o1, wk.w, dx)
    _dynamics(wk.cn, t, xs, wk.Hn, wk.bn)
    for j in range(n):
        acc = wk.bn[j]
        for l in range(n):
            acc += wk.Hn[j, l] * wv[l]
        zd[j] = acc / Kn[j]                                        # z_d (5.10)
        wk.rhs[j] = Kn[j] * z[j] - wk.bn[j]
    _solve_free(wk.Hn, wk.rhs, wk.idx, wk.nf, qde, wk.Mw)          # q̈ estimate (5.3)
    for j in range(n):
        zdd[j] = 0.0
    if ctrl.need_dot:
        # z_d' by the chain rule: w' = C x_1' + D (r', r'', q', q̈_est), and a central
        # difference of the nominal model along (q', q̈_est)
        w2 = wk.w2
        for j in range(n):
            w2[j, 0] = REF[ri, RD, j]
            w2[j, 1] = REF[ri, RDD, j]
            w2[j, 2] = xs[n + j]
            w2[j, 3] = qde[j]
        _bank_out(BO, BD, 0, dx, o1, w2, wk.wdot)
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
        w2[j, 0] = zd[j]
        w2[j, 1] = zdd[j]
        w2[j, 2] = z[j]
        w2[j, 3] = zdot[j]
    _bank_out(BO, BD, 1, xs, o2, w2, wk.v)
    _bank_next(BO, BF, 1, xs, o2, w2, dx)
    for j in range(n):
        wk.u[j] = ctrl.Jn[j] * (wk.v[j] + qde[j]) + Kn[j] * z[j] + REF[ri, UFF, j]   # (5.13)


@njit(cache=True, inline="always")
def _controls(ctrl, dr, wk, xs, dx, t, ri, o1):
    """wk.u at stage (t, xs) and the derivatives of the controllers' states (from o1)."""
    n = NJ
    u = wk.u
    if ctrl.mode == 1:
        if ctrl.ns != 0:
            for j in range(n):
                u[j] = wk.uh[j]                  # held (u_ff and the limits already in it)
            for j in range(o1, xs.size):
                dx[j] = 0.0                      # sampled states move at samples only
            return
        _joint_inputs(wk.w, dr.REF, ri, xs)
        _bank_out(ctrl.BO, ctrl.BD, 0, xs, o1, wk.w, u)
        _bank_next(ctrl.BO, ctrl.BF, 0, xs, o1, wk.w, dx)
        for j in range(n):
            u[j] += dr.REF[ri, UFF, j]
    elif ctrl.mode == 0:
        for j in range(n):
            u[j] = dr.REF[ri, UFF, j]
    elif FLEXIBLE:                               # mode 2 (the engine checks the robot)
        _cascade(ctrl, dr, wk, xs, dx, t, ri)
    _clip(u, ctrl.umax)


@njit(cache=True, inline="always")
def _slide(FR, j, v):
    """Sliding friction of joint j at speed v (outside the band): the Stribeck curve plus
    viscous (sim/friction.py)."""
    fv, fc, fs, vs = FR[j, 0], FR[j, 1], FR[j, 2], FR[j, 3]
    r = v / vs
    level = fc + (fs - fc) * np.exp(-r * r)
    return (level if v > 0 else -level) + fv * v


@njit(cache=True, inline="always")
def _unstuck(wk):
    """wk.sidx[:f] = the free joints not held by static friction; returns f."""
    f = 0
    for a in range(wk.nf):
        j = wk.idx[a]
        if wk.stk[j] == 0.0:
            wk.sidx[f] = j
            f += 1
    return f


@njit(cache=True, inline="always")
def _rigid_friction(wk, xs):
    """q'' of a rigid robot with friction (wk.rhs holds u − T_d − C q' − G on entry).
    Joints inside Karnopp's band are held (q''_j = 0) as long as the torque holding
    them, with the coupling through H(q) of the others' motion, is within the static
    level; the joint that needs most beyond it breaks away (friction ∓F_s), and the set
    is solved again (at most n times). The others slide (Stribeck + viscous)."""
    n = NJ
    FR, rhs, qdd, H = wk.FR, wk.rhs, wk.qdd, wk.H
    for j in range(n):
        wk.tapp[j] = rhs[j]
        v = xs[n + j]
        if wk.free[j] and FR[j, 2] > 0.0 and abs(v) < FR[j, 4]:
            wk.stk[j] = 1.0
        else:
            wk.stk[j] = 0.0
            if abs(v) < FR[j, 4]:
                rhs[j] -= FR[j, 0] * v
            else:
                rhs[j] -= _slide(FR, j, v)
    for _ in range(n + 1):
        f = _unstuck(wk)
        _solve_free(H, rhs, wk.sidx, f, qdd, wk.Mw)
        if f < n:
            for j in range(n):                 # _solve_free left them untouched
                if wk.stk[j] != 0.0 or not wk.free[j]:
                    qdd[j] = 0.0
        worst, excess, lam_w = -1, 0.0, 0.0
        for j in range(n):
            if wk.stk[j] == 0.0:
                continue
            lam = wk.tapp[j]
            for l in range(n):
                lam -= H[j, l] * qdd[l]
            e = abs(lam) - FR[j, 2]
            if e > excess:
                worst, excess, lam_w = j, e, lam
        if worst < 0:
            return
        wk.stk[worst] = 0.0
        rhs[worst] = wk.tapp[worst] - (FR[worst, 2] if lam_w > 0 else -FR[worst, 2])


@njit(cache=True, inline="always")
def _stick(wk, x, vi):
    """After a step: the joints held in the last stage, and those whose speed crossed
    zero with the applied torque below breakaway, are stopped by a plastic impulse on
    that set S: v'_S = 0 and the momentum (H v)_F of the others kept, v'_F = H_FF⁻¹ (H v)_F
    (H of the last stage). It removes kinetic energy, never adds any. A rotor (flexible
    robot) is its own inertia: its speed is set to zero."""
    n = NJ
    FR = wk.FR
    any_ = False
    for j in range(n):
        v, v0 = x[vi + j], wk.vold[j]
        if wk.free[j] and FR[j, 2] > 0.0 and (wk.stk[j] != 0.0 or (
                v * v0 < 0.0 and abs(wk.tapp[j]) <= FR[j, 2])):
            wk.stk[j] = 1.0
            any_ = True
        else:
            wk.stk[j] = 0.0
    if not any_:
        return
    if FLEXIBLE:
        for j in range(n):
            if wk.stk[j] != 0.0:
                x[vi + j] = 0.0
        return
    for j in range(n):
        p = 0.0
        for l in range(n):
            p += wk.H[j, l] * x[vi + l]
        wk.rhs[j] = p
    f = _unstuck(wk)
    _solve_free(wk.H, wk.rhs, wk.sidx, f, wk.qdd, wk.Mw)
    for j in range(n):
        x[vi + j] = wk.qdd[j] if (wk.stk[j] == 0.0 and wk.free[j]) else 0.0


@njit(cache=True, inline="always")
def _rotor_friction(wk, j, v, tm):
    """Friction on rotor j (its own inertia: Karnopp's band alone decides)."""
    FR = wk.FR
    if abs(v) < FR[j, 4]:
        wk.stk[j] = 1.0 if (FR[j, 2] > 0.0 and abs(tm) <= FR[j, 2]) else 0.0
        return min(max(tm, -FR[j, 2]), FR[j, 2]) + FR[j, 0] * v
    wk.stk[j] = 0.0
    return _slide(FR, j, v)


@njit(cache=True, inline="always")
def _plant(wk, xs, dx, t):
    """The plant's state derivatives under wk.u, real parameters: (2.1) H q'' + C q' + G +
    Td + F = u, or Spong's (2.17)-(2.18) when FLEXIBLE (friction F on the rotors)."""
    n = NJ
    u, TD, fm, rhs = wk.u, wk.TD, wk.fm, wk.rhs
    _dynamics(wk.c, t, xs, wk.H, wk.bv)
    if FLEXIBLE:
        for j in range(n):
            wk.z[j] = xs[2 * n + j] - xs[j]
            rhs[j] = wk.Kr[j] * wk.z[j] - wk.bv[j]
    else:
        for j in range(n):
            rhs[j] = u[j] - TD[j] - wk.bv[j]
    if not FLEXIBLE and wk.fric:
        _rigid_friction(wk, xs)
    else:
        _solve_free(wk.H, rhs, wk.idx, wk.nf, wk.qdd, wk.Mw)
    for j in range(n):
        dx[j] = xs[n + j] * fm[j]
        dx[n + j] = wk.qdd[j]
    if FLEXIBLE:
        for j in range(n):
            dx[2 * n + j] = xs[3 * n + j] * fm[j]
            tm = u[j] - TD[j] - wk.Kr[j] * wk.z[j]
            if wk.fric:
                wk.tapp[j] = tm
                tm -= _rotor_friction(wk, j, xs[3 * n + j], tm)
            dx[3 * n + j] = tm / wk.Jr[j] * fm[j]


@njit(cache=True, inline="always")
def _measure_joints(wk, T):
    """The sensors at a sample (sim/sensors.py): encoder quantization and noise on y,
    the speed by backward difference of the measurements."""
    n = NJ
    w, SEN, ss = wk.w, wk.SEN, wk.ss
    for i in range(n):
        y = w[i, 2]
        if SEN[i, 0] > 0.0:
            y = SEN[i, 0] * np.floor(y / SEN[i, 0] + 0.5)
        if SEN[i, 1] > 0.0:
            y += SEN[i, 1] * np.random.standard_normal()
        w[i, 3] = (y - ss[i]) / T if ss[n + i] != 0.0 else 0.0
        ss[i] = y
        ss[n + i] = 1.0
        w[i, 2] = y


@njit(cache=True, inline="always")
def _actuate(wk, uh, k, T):
    """The commanded torques uh of sample k reach the joints DL samples later, each
    changing by at most rate limit x T per sample (sim/sensors.py). wk.v holds the
    torques applied before this sample."""
    n, DL, ss, SEN = NJ, wk.DL, wk.ss, wk.SEN
    if DL > 0:
        base = 2 * n + (k % DL) * n
        if k == 0:                       # the line starts full of the first command
            for s in range(DL):
                for j in range(n):
                    ss[2 * n + s * n + j] = uh[j]
        for j in range(n):
            c = uh[j]
            uh[j] = ss[base + j]
            ss[base + j] = c
    for j in range(n):
        r = SEN[j, 2] * T
        if r < np.inf and k > 0:
            uh[j] = min(max(uh[j], wk.v[j] - r), wk.v[j] + r)


@njit(cache=True, inline="always")
def _sample_controllers(ctrl, dr, wk, x, uh, ri, o1):
    """A controller sample: the held torque u(k) and the states x_c(k+1) from w(k)."""
    n = NJ
    _joint_inputs(wk.w, dr.REF, ri, x)
    T = ctrl.ns * dr.dt
    if wk.sensed:
        _measure_joints(wk, T)
        for j in range(n):
            wk.v[j] = uh[j]
    _bank_out(ctrl.BO, ctrl.BD, 0, x, o1, wk.w, uh)
    for j in range(n):
        uh[j] += dr.REF[ri, UFF, j]
    _clip(uh, ctrl.umax)
    if wk.sensed:
        _actuate(wk, uh, (dr.step0 + ri // 2) // ctrl.ns, T)
    _bank_next(ctrl.BO, ctrl.BF, 0, x, o1, wk.w, wk.xn)
    for k in range(ctrl.BO[0, n]):
        x[o1 + k] = wk.xn[o1 + k]


# ------------------------------------------------------------------ samples

@njit(cache=True, inline="always")
def _record(mr, wk, kk, x):
    """Keep sample number kk of the recording grid (state x, torque wk.us) in the member's
    rows mr = (q, q', u, qM, z_d) of the recorder."""
    n = NJ
    q, qd, u = mr[0], mr[1], mr[2]
    for j in range(n):
        q[kk, j] = x[j]
        qd[kk, j] = x[n + j]
        u[kk, j] = wk.us[j]
    if FLEXIBLE:
        qM, zd = mr[3], mr[4]
        for j in range(n):
            qM[kk, j] = x[2 * n + j]
            zd[kk, j] = wk.zd[j]


@njit(cache=True, inline="always")
def _measure(met, mm, wk, k, t):
    """Feed sample k (time t; |e| per joint in wk.ae, torque wk.us) to the metrics: mm =
    the member's rows (ACC, WIN, OVER) of met."""
    ACC, WIN, OVER = mm
    ae, u = wk.ae, wk.us
    for j in range(NJ):
        a = ae[j]
        if a > ACC[j, MAXE]:
            ACC[j, MAXE] = a
        au = abs(u[j])
        if au > ACC[j, PEAKU]:
            ACC[j, PEAKU] = au
        if k > 0:
            ACC[j, IAE] += 0.5 * (a + ACC[j, PREVE]) * (t - ACC[j, PREVT])
        ACC[j, PREVE] = a
        ACC[j, PREVT] = t
        if au >= met.umax[j]:
            ACC[j, SAT] += 1.0
    for w in range(met.WB.shape[1]):
        if met.WB[0, w] <= k and k < met.WB[1, w]:
            for j in range(NJ):
                if ae[j] > WIN[j, w]:
                    WIN[j, w] = ae[j]
    for p in range(met.PB.shape[1]):
        if met.PB[0, p] <= k and k < met.PB[1, p]:
            for j in range(NJ):
                if not (ae[j] <= met.band):          # NaN counts as outside
                    OVER[j, p] = k


# ------------------------------------------------------------------ one batch member

@njit(cache=True, _nrt=False, error_model="numpy")
def _integrate(ctrl, dr, st, rec, met, wk, bi):
    """Integrate member bi over the segment `dr` with the work arrays wk (no allocation,
    no reference counting: see the module docstring)."""
    x = st.x[bi]
    uh = st.uhold[bi]
    n = NJ
    nx = x.size
    blocks = 4 if FLEXIBLE else 2
    o1 = blocks * n                      # first controller state
    held = ctrl.ns != 0 and ctrl.mode == 1
    acc, xs, dx = wk.kk[0], wk.xs, wk.kk[1]
    dt = dr.dt
    every = rec.every
    next_rec = -1 if every == 0 else -(-dr.step0 // every) * every
    mr = (rec.q[bi], rec.qd[bi], rec.u[bi], rec.qM[bi], rec.zd[bi])
    mm = (met.ACC[bi], met.WIN[bi], met.OVER[bi])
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
        for j in range(nx):
            xs[j] = x[j]
        for s in range(4):
            # stage s at (tt, xs); its derivative dx joins the RK4 sum with weight ws and
            # gives the next stage's state x + h dx
            if s == 0:
                tt, rr, ws, h = t, ri, 1.0, 0.5 * dt
            elif s == 1:
                tt, rr, ws, h = t + 0.5 * dt, ri + 1, 2.0, 0.5 * dt
            elif s == 2:
                tt, rr, ws, h = t + 0.5 * dt, ri + 1, 2.0, dt
            else:
                tt, rr, ws, h = t + dt, ri + 2, 1.0, 0.0
            _controls(ctrl, dr, wk, xs, dx, tt, rr, o1)
            if s == 0:
                # the sample at t_g: the state before the step, with the torque at t_g
                # (analog) or held over the step ending at t_g (digital)
                if not held:
                    for j in range(n):
                        wk.us[j] = wk.u[j]
                for j in range(n):
                    wk.ae[j] = abs(dr.REF[ri, R, j] - x[j])
                if g == next_rec:            # on the recording grid (no division per step)
                    _record(mr, wk, g // every, x)
                    next_rec += every
                _measure(met, mm, wk, g, g * dt)
                if last:
                    return
            _plant(wk, xs, dx, tt)
            if s == 0:
                for j in range(nx):
                    acc[j] = dx[j]
                    xs[j] = x[j] + h * dx[j]
            elif s < 3:
                for j in range(nx):
                    acc[j] += ws * dx[j]
                    xs[j] = x[j] + h * dx[j]
        vi = 3 * n if FLEXIBLE else n        # the speeds friction acts on
        if wk.fric:
            for j in range(n):
                wk.vold[j] = x[vi + j]
        for j in range(nx):
            x[j] += dt / 6.0 * (acc[j] + dx[j])
        if wk.fric:
            _stick(wk, x, vi)
        jbad = _diverged(x, n, blocks)
        if jbad >= 0:
            st.status[bi, 0] = 1
            st.status[bi, 1] = g + 1
            st.status[bi, 2] = jbad
            return


@njit(cache=True)
def _has_sensors(SEN, DL):
    if DL > 0:
        return True
    for j in range(SEN.shape[0]):
        if SEN[j, 0] != 0.0 or SEN[j, 1] != 0.0 or SEN[j, 2] < np.inf:
            return True
    return False


@njit(cache=True)
def _has_friction(FR):
    for j in range(FR.shape[0]):
        if FR[j, 0] != 0.0 or FR[j, 1] != 0.0 or FR[j, 2] != 0.0:
            return True
    return False


@njit(cache=True)
def _new_work(plant, st, bi):
    """Member bi's work arrays (Work), allocated."""
    n = plant.free.size
    nx = st.x.shape[1]
    fm = np.zeros(n)
    idx = np.zeros(n, np.int64)
    nf = 0
    for j in range(n):
        if plant.free[j]:
            fm[j] = 1.0
            idx[nf] = j
            nf += 1
    return Work(np.empty(plant.nconst), np.empty(plant.nconst), plant.TD[bi], plant.K[bi],
                plant.J[bi], fm, plant.free, np.zeros((n, n)), np.zeros((n, n)),
                np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n + 1)), idx,
                np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
                np.zeros(n), np.zeros(n), np.zeros((n, 4)), np.zeros((n, 4)), np.zeros(2 * n),
                np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n), np.zeros(n),
                np.zeros(n), np.zeros(n), np.zeros(n), np.zeros((4, nx)), np.zeros(nx),
                np.zeros(nx), st.uhold[bi], nf, plant.FR[bi], np.zeros(n), np.zeros(n),
                _has_friction(plant.FR[bi]), np.zeros(n), np.zeros(n, np.int64), plant.SEN,
                plant.DL, st.SS[bi], _has_sensors(plant.SEN, plant.DL))


# _run_work and _member are inlined into their callers at numba's level (inline="always"):
# as separate functions each re-optimized the whole of _integrate linked below it, and a
# first compile took ~2.5 s longer (13.6 s against 11 s for planar2 on this machine)
@njit(cache=True, inline="always")
def _run_work(plant, ctrl, dr, st, rec, met, wk, bi):
    """Prepare member bi's constants into wk and integrate the segment."""
    if wk.sensed and ctrl.ns != 0:
        # the noise of member bi over the segment from step0: the same numbers in any
        # thread and any batch split
        np.random.seed((plant.SEED * 7919 + bi * 104729 + dr.step0) % 2147483647)
    _prepare(plant.P[bi], wk.c)
    if ctrl.mode == 2:
        _prepare(ctrl.Pn, wk.cn)
    _integrate(ctrl, dr, st, rec, met, wk, bi)


@njit(cache=True, inline="always")
def _member(plant, ctrl, dr, st, rec, met, bi):
    """Allocate member bi's work arrays, prepare its constants, integrate."""
    if st.status[bi, 0] != 0:
        return
    _run_work(plant, ctrl, dr, st, rec, met, _new_work(plant, st, bi), bi)


@njit(cache=True)
def run_serial(plant, ctrl, dr, st, rec, met):
    """Integrate one segment for every batch member, one after the other."""
    for bi in range(st.x.shape[0]):
        _member(plant, ctrl, dr, st, rec, met, bi)


@njit(cache=True, parallel=True)
def run_parallel(plant, ctrl, dr, st, rec, met):
    """As :func:`run_serial`, the batch members spread over numba's threads."""
    for bi in prange(st.x.shape[0]):
        # prange's index is unsigned: as int64, _integrate and _new_work are those of
        # run_serial (compiled once, or loaded from its cache) instead of a second copy
        _member(plant, ctrl, dr, st, rec, met, np.int64(bi))


# ------------------------------------------------------------------ what a copy leaves out
# numba types, lowers and optimizes every branch of an inlined callee, those on FLEXIBLE
# and NJ too: a rigid copy compiled the cascade, and a two-joint copy the elimination for
# any number of joints, that it never runs (binding stand-ins made planar2's first compile
# 1.3 s shorter, min of 4 cold runs). Each copy binds the code it runs; _integrate looks
# its callees up when it is compiled, after this.

@njit(cache=True, inline="always")
def _no_cascade(ctrl, dr, wk, xs, dx, t, ri):
    """A rigid copy's _cascade: never called (the engine refuses mode 2 for a rigid
    robot)."""


@njit(cache=True, inline="always")
def _no_rigid_friction(wk, xs):
    """A flexible copy's _rigid_friction: never called (friction acts on its rotors)."""


@njit(cache=True, inline="always")
def _no_rotor_friction(wk, j, v, tm):
    """A rigid copy's _rotor_friction: never called (it has no rotors)."""
    return 0.0


if FLEXIBLE:
    _rigid_friction = _no_rigid_friction  # noqa: F811
else:
    _cascade = _no_cascade  # noqa: F811
    _rotor_friction = _no_rotor_friction  # noqa: F811
if 1 <= NJ <= 2:
    _solve_free = _solve_small  # noqa: F811
