"""Any serial chain of revolute and prismatic joints: the robot kind "chain", with
compiled dynamics for H(q) (composite rigid bodies) and b = C(q, q') q' + G(q)
(recursive Newton–Euler), the terms of (2.1) for an arm described in a URDF
(:func:`twodof.robots.from_urdf`).

Written by hand, not taken from Pinocchio, because the engine inlines a robot's
dynamics into its compiled integrator (one machine-code loop, no calls through
Python or C++ per stage); Pinocchio is the reference it is tested against.

Frames follow the URDF: joint i's frame sits in its parent's at the fixed
placement (R0_i, p0_i) and moves by the joint, a rotation by q_i about the unit
axis a_i (revolute) or a translation a_i q_i (prismatic), both in joint i's own
coordinates. Link i (with every link fixed to it merged in) has mass m_i, centre
of mass c_i and rotational inertia I_i about c_i, in joint i's frame. Gravity g
(m/s²) points along −z of the base. The payload (mass mL at p_L in the last
joint's frame, isotropic inertia JL about its centre) is part of the last link.

Spatial algebra (Featherstone's, 6-vectors at a frame's origin): motion
(ω, v), force (n, f); a link's inertia (m, h = m c, I_O = inertia about the
origin) maps (ω, v) to (I_O ω + h × v, m v − h × ω).

Parameters (names of :attr:`ChainRobot.PARAMETERS`, SI units), per joint
i = 1..n: ``j{i}_type`` (0 revolute, 1 prismatic), ``j{i}_ax, _ay, _az``,
``j{i}_R11 .. _R33`` (row-major), ``j{i}_px, _py, _pz``; ``m{i}`` (kg),
``c{i}x, c{i}y, c{i}z`` (m), ``I{i}xx, I{i}xy, I{i}xz, I{i}yy, I{i}yz, I{i}zz``
(kg m²); then ``mL``, ``JL``, ``pLx, pLy, pLz`` and ``g``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import njit

from .base import RigidRobot, RobotError
from .registry import robot_kind

__all__ = ["ChainRobot", "chain_parameters", "inertia_problem", "NP", "NG"]

NP = 26     #: parameters per joint
NG = 6      #: global parameters: mL, JL, pLx, pLy, pLz, g
NC = 29     #: constants per joint: type, axis (3), R0 (9), p0 (3), m, h (3), I_O (9)
NW = 44     #: work per joint: R (9), r (3), v (6), a (6), f (6), composite m, h, I_O (13), 1
_G = 3      #: the constants start with the base acceleration (0, 0, g): gravity's reaction

_JOINT = (["type", "ax", "ay", "az"] + [f"R{r}{c}" for r in (1, 2, 3) for c in (1, 2, 3)]
          + ["px", "py", "pz"])
_LINK = ["m", "cx", "cy", "cz", "Ixx", "Ixy", "Ixz", "Iyy", "Iyz", "Izz"]


def chain_parameters(n: int) -> tuple:
    """The parameter names of an n-joint chain, in kernel order.

    Parameters
    ----------
    n : int
        Joints.

    Returns
    -------
    tuple of str
    """
    out = []
    for i in range(1, n + 1):
        out += [f"j{i}_{k}" for k in _JOINT]
        out += [f"m{i}", f"c{i}x", f"c{i}y", f"c{i}z"] + [f"I{i}{k}" for k in
                                                           ("xx", "xy", "xz", "yy", "yz", "zz")]
    return tuple(out + ["mL", "JL", "pLx", "pLy", "pLz", "g"])


def inertia_problem(I) -> str | None:
    """Why I (kg m², about the centre of mass, (3, 3) or a batch (..., 3, 3)) is not the
    rotational inertia of a rigid body with mass, or None: it must be positive definite,
    and each principal moment at most the sum of the other two (the triangle inequality:
    I_xx = ∫ y² + z² dm, and so on). For a batch, the first member that fails.

    Parameters
    ----------
    I : array_like, shape (3, 3) or (..., 3, 3)
        Inertia tensor(s), kg m².

    Returns
    -------
    str or None
    """
    ev = np.linalg.eigvalsh(np.asarray(I, float).reshape(-1, 3, 3))
    bad = ~(ev[:, 0] > 0)
    if bad.any():
        e = ev[int(np.argmax(bad))]
        return (f"inertia is not positive definite (eigenvalues "
                f"{', '.join(f'{x:.3g}' for x in e)} kg m^2)")
    bad = ev[:, 0] + ev[:, 1] < ev[:, 2] * (1 - 1e-9)
    if bad.any():
        e = ev[int(np.argmax(bad))]
        return (f"inertia violates the triangle inequality (principal moments "
                f"{', '.join(f'{x:.3g}' for x in e)}): no rigid body has it")
    return None


def const_size(n: int) -> int:
    """Length of the compiled kernel's constants vector of an n-joint chain.

    Parameters
    ----------
    n : int
        Joints.

    Returns
    -------
    int
    """
    return _G + n * (NC + NW)


@njit(cache=True, inline="always")
def chain_prepare(p, c):
    """Per joint: type, axis, fixed placement, and the link's (m, h, I_O) about its joint's
    origin, the payload added to the last link; the base acceleration (0, 0, g)."""
    n = (p.size - NG) // NP
    g = p[n * NP + 5]
    c[0] = 0.0
    c[1] = 0.0
    c[2] = g
    mL, JL = p[n * NP], p[n * NP + 1]
    pl0, pl1, pl2 = p[n * NP + 2], p[n * NP + 3], p[n * NP + 4]
    for i in range(n):
        o = i * NP
        k = _G + i * NC
        for e in range(16):
            c[k + e] = p[o + e]
        m = p[o + 16]
        x, y, z = p[o + 17], p[o + 18], p[o + 19]
        Ixx, Ixy, Ixz, Iyy, Iyz, Izz = p[o + 20], p[o + 21], p[o + 22], p[o + 23], p[o + 24], \
            p[o + 25]
        cc = x * x + y * y + z * z
        # about the origin: I_c + m (|c|² 1 − c cᵀ)
        Ox = Ixx + m * (cc - x * x)
        Oy = Iyy + m * (cc - y * y)
        Oz = Izz + m * (cc - z * z)
        Oxy = Ixy - m * x * y
        Oxz = Ixz - m * x * z
        Oyz = Iyz - m * y * z
        hx, hy, hz = m * x, m * y, m * z
        if i == n - 1:
            ll = pl0 * pl0 + pl1 * pl1 + pl2 * pl2
            m += mL
            hx += mL * pl0
            hy += mL * pl1
            hz += mL * pl2
            Ox += JL + mL * (ll - pl0 * pl0)
            Oy += JL + mL * (ll - pl1 * pl1)
            Oz += JL + mL * (ll - pl2 * pl2)
            Oxy -= mL * pl0 * pl1
            Oxz -= mL * pl0 * pl2
            Oyz -= mL * pl1 * pl2
        c[k + 16] = m
        c[k + 17] = hx
        c[k + 18] = hy
        c[k + 19] = hz
        c[k + 20] = Ox
        c[k + 21] = Oxy
        c[k + 22] = Oxz
        c[k + 23] = Oxy
        c[k + 24] = Oy
        c[k + 25] = Oyz
        c[k + 26] = Oxz
        c[k + 27] = Oyz
        c[k + 28] = Oz


@njit(cache=True, inline="always")
def _transforms(c, x, n, w0):
    """The placement (R, r) of every joint frame in its parent's at q: R = R0 Rot(a, q)
    (Rodrigues) for a revolute joint, r = p0 + R0 a q for a prismatic one."""
    for i in range(n):
        k = _G + i * NC
        w = w0 + i * NW
        q = x[i]
        ax, ay, az = c[k + 1], c[k + 2], c[k + 3]
        if c[k] == 0.0:
            cq, sq = math.cos(q), math.sin(q)
            v = 1.0 - cq
            j00 = cq + ax * ax * v
            j01 = ax * ay * v - az * sq
            j02 = ax * az * v + ay * sq
            j10 = ay * ax * v + az * sq
            j11 = cq + ay * ay * v
            j12 = ay * az * v - ax * sq
            j20 = az * ax * v - ay * sq
            j21 = az * ay * v + ax * sq
            j22 = cq + az * az * v
            for r in range(3):
                a0, a1, a2 = c[k + 4 + 3 * r], c[k + 5 + 3 * r], c[k + 6 + 3 * r]
                c[w + 3 * r] = a0 * j00 + a1 * j10 + a2 * j20
                c[w + 3 * r + 1] = a0 * j01 + a1 * j11 + a2 * j21
                c[w + 3 * r + 2] = a0 * j02 + a1 * j12 + a2 * j22
            c[w + 9] = c[k + 13]
            c[w + 10] = c[k + 14]
            c[w + 11] = c[k + 15]
        else:
            for e in range(9):
                c[w + e] = c[k + 4 + e]
            for r in range(3):
                c[w + 9 + r] = c[k + 13 + r] + q * (c[k + 4 + 3 * r] * ax + c[k + 5 + 3 * r] * ay
                                                    + c[k + 6 + 3 * r] * az)


@njit(cache=True, inline="always")
def chain_dynamics(c, t, x, H, b):
    """H(q) by composite rigid bodies and b = C(q, q') q' + G(q) by recursive
    Newton–Euler with q'' = 0 and the base accelerating upward at g."""
    n = H.shape[0]
    w0 = _G + n * NC
    _transforms(c, x, n, w0)
    # ---- RNEA, forward: v_i = X_i v_{i-1} + S_i q'_i, a_i = X_i a_{i-1} + v_i x S_i q'_i
    pw0 = pw1 = pw2 = pv0 = pv1 = pv2 = 0.0                 # base velocity
    pa0 = pa1 = pa2 = 0.0
    pb0, pb1, pb2 = c[0], c[1], c[2]                          # base acceleration
    for i in range(n):
        k = _G + i * NC
        w = w0 + i * NW
        R00, R01, R02 = c[w], c[w + 1], c[w + 2]
        R10, R11, R12 = c[w + 3], c[w + 4], c[w + 5]
        R20, R21, R22 = c[w + 6], c[w + 7], c[w + 8]
        r0, r1, r2 = c[w + 9], c[w + 10], c[w + 11]
        # motion transform: (E m_w, E (m_v − r × m_w)), E = Rᵀ
        u0 = pv0 - (r1 * pw2 - r2 * pw1)
        u1 = pv1 - (r2 * pw0 - r0 * pw2)
        u2 = pv2 - (r0 * pw1 - r1 * pw0)
        ww0 = R00 * pw0 + R10 * pw1 + R20 * pw2
        ww1 = R01 * pw0 + R11 * pw1 + R21 * pw2
        ww2 = R02 * pw0 + R12 * pw1 + R22 * pw2
        vv0 = R00 * u0 + R10 * u1 + R20 * u2
        vv1 = R01 * u0 + R11 * u1 + R21 * u2
        vv2 = R02 * u0 + R12 * u1 + R22 * u2
        u0 = pb0 - (r1 * pa2 - r2 * pa1)
        u1 = pb1 - (r2 * pa0 - r0 * pa2)
        u2 = pb2 - (r0 * pa1 - r1 * pa0)
        aw0 = R00 * pa0 + R10 * pa1 + R20 * pa2
        aw1 = R01 * pa0 + R11 * pa1 + R21 * pa2
        aw2 = R02 * pa0 + R12 * pa1 + R22 * pa2
        av0 = R00 * u0 + R10 * u1 + R20 * u2
        av1 = R01 * u0 + R11 * u1 + R21 * u2
        av2 = R02 * u0 + R12 * u1 + R22 * u2
        qd = x[n + i]
        s0, s1, s2 = c[k + 1] * qd, c[k + 2] * qd, c[k + 3] * qd
        if c[k] == 0.0:            # revolute: S q' = (a q', 0)
            ww0 += s0
            ww1 += s1
            ww2 += s2
            # v x (S q') = (ω × s, v × s)
            aw0 += ww1 * s2 - ww2 * s1
            aw1 += ww2 * s0 - ww0 * s2
            aw2 += ww0 * s1 - ww1 * s0
            av0 += vv1 * s2 - vv2 * s1
            av1 += vv2 * s0 - vv0 * s2
            av2 += vv0 * s1 - vv1 * s0
        else:                      # prismatic: S q' = (0, a q'); v x (S q') = (0, ω × s)
            vv0 += s0
            vv1 += s1
            vv2 += s2
            av0 += ww1 * s2 - ww2 * s1
            av1 += ww2 * s0 - ww0 * s2
            av2 += ww0 * s1 - ww1 * s0
        # f = I a + v x* (I v)
        m = c[k + 16]
        hx, hy, hz = c[k + 17], c[k + 18], c[k + 19]
        O00, O01, O02 = c[k + 20], c[k + 21], c[k + 22]
        O11, O12, O22 = c[k + 24], c[k + 25], c[k + 28]
        # I v
        In0 = O00 * ww0 + O01 * ww1 + O02 * ww2 + (hy * vv2 - hz * vv1)
        In1 = O01 * ww0 + O11 * ww1 + O12 * ww2 + (hz * vv0 - hx * vv2)
        In2 = O02 * ww0 + O12 * ww1 + O22 * ww2 + (hx * vv1 - hy * vv0)
        If0 = m * vv0 - (hy * ww2 - hz * ww1)
        If1 = m * vv1 - (hz * ww0 - hx * ww2)
        If2 = m * vv2 - (hx * ww1 - hy * ww0)
        # I a
        Fn0 = O00 * aw0 + O01 * aw1 + O02 * aw2 + (hy * av2 - hz * av1)
        Fn1 = O01 * aw0 + O11 * aw1 + O12 * aw2 + (hz * av0 - hx * av2)
        Fn2 = O02 * aw0 + O12 * aw1 + O22 * aw2 + (hx * av1 - hy * av0)
        Ff0 = m * av0 - (hy * aw2 - hz * aw1)
        Ff1 = m * av1 - (hz * aw0 - hx * aw2)
        Ff2 = m * av2 - (hx * aw1 - hy * aw0)
        # v x* (n, f) = (ω × n + v × f, ω × f)
        Fn0 += ww1 * In2 - ww2 * In1 + vv1 * If2 - vv2 * If1
        Fn1 += ww2 * In0 - ww0 * In2 + vv2 * If0 - vv0 * If2
        Fn2 += ww0 * In1 - ww1 * In0 + vv0 * If1 - vv1 * If0
        Ff0 += ww1 * If2 - ww2 * If1
        Ff1 += ww2 * If0 - ww0 * If2
        Ff2 += ww0 * If1 - ww1 * If0
        c[w + 24] = Fn0
        c[w + 25] = Fn1
        c[w + 26] = Fn2
        c[w + 27] = Ff0
        c[w + 28] = Ff1
        c[w + 29] = Ff2
        pw0, pw1, pw2, pv0, pv1, pv2 = ww0, ww1, ww2, vv0, vv1, vv2
        pa0, pa1, pa2, pb0, pb1, pb2 = aw0, aw1, aw2, av0, av1, av2
        # the composite inertia starts as the link's own
        for e in range(13):
            c[w + 30 + e] = c[k + 16 + e]
    # ---- RNEA backward and CRBA composites: τ_i = S_iᵀ f_i, f_{i-1} += X_iᵀ f_i
    for i in range(n - 1, -1, -1):
        k = _G + i * NC
        w = w0 + i * NW
        ax, ay, az = c[k + 1], c[k + 2], c[k + 3]
        if c[k] == 0.0:
            b[i] = ax * c[w + 24] + ay * c[w + 25] + az * c[w + 26]
        else:
            b[i] = ax * c[w + 27] + ay * c[w + 28] + az * c[w + 29]
        if i == 0:
            break
        p = w - NW
        R00, R01, R02 = c[w], c[w + 1], c[w + 2]
        R10, R11, R12 = c[w + 3], c[w + 4], c[w + 5]
        R20, R21, R22 = c[w + 6], c[w + 7], c[w + 8]
        r0, r1, r2 = c[w + 9], c[w + 10], c[w + 11]
        n0, n1, n2 = c[w + 24], c[w + 25], c[w + 26]
        f0, f1, f2 = c[w + 27], c[w + 28], c[w + 29]
        g0 = R00 * f0 + R01 * f1 + R02 * f2
        g1 = R10 * f0 + R11 * f1 + R12 * f2
        g2 = R20 * f0 + R21 * f1 + R22 * f2
        c[p + 24] += R00 * n0 + R01 * n1 + R02 * n2 + (r1 * g2 - r2 * g1)
        c[p + 25] += R10 * n0 + R11 * n1 + R12 * n2 + (r2 * g0 - r0 * g2)
        c[p + 26] += R20 * n0 + R21 * n1 + R22 * n2 + (r0 * g1 - r1 * g0)
        c[p + 27] += g0
        c[p + 28] += g1
        c[p + 29] += g2
        # composite of i into i - 1: h' = R h, I' = R I Rᵀ, then moved by r
        m = c[w + 30]
        h0, h1, h2 = c[w + 31], c[w + 32], c[w + 33]
        e0 = R00 * h0 + R01 * h1 + R02 * h2
        e1 = R10 * h0 + R11 * h1 + R12 * h2
        e2 = R20 * h0 + R21 * h1 + R22 * h2
        # T = R I (3x3), I' = T Rᵀ
        I00, I01, I02 = c[w + 34], c[w + 35], c[w + 36]
        I11, I12, I22 = c[w + 38], c[w + 39], c[w + 42]
        T00 = R00 * I00 + R01 * I01 + R02 * I02
        T01 = R00 * I01 + R01 * I11 + R02 * I12
        T02 = R00 * I02 + R01 * I12 + R02 * I22
        T10 = R10 * I00 + R11 * I01 + R12 * I02
        T11 = R10 * I01 + R11 * I11 + R12 * I12
        T12 = R10 * I02 + R11 * I12 + R12 * I22
        T20 = R20 * I00 + R21 * I01 + R22 * I02
        T21 = R20 * I01 + R21 * I11 + R22 * I12
        T22 = R20 * I02 + R21 * I12 + R22 * I22
        P00 = T00 * R00 + T01 * R01 + T02 * R02
        P01 = T00 * R10 + T01 * R11 + T02 * R12
        P02 = T00 * R20 + T01 * R21 + T02 * R22
        P11 = T10 * R10 + T11 * R11 + T12 * R12
        P12 = T10 * R20 + T11 * R21 + T12 * R22
        P22 = T20 * R20 + T21 * R21 + T22 * R22
        rr = r0 * r0 + r1 * r1 + r2 * r2
        rh = r0 * e0 + r1 * e1 + r2 * e2
        # I_p = I' + m (|r|² 1 − r rᵀ) + 2 (r·h') 1 − r h'ᵀ − h' rᵀ
        P00 += m * (rr - r0 * r0) + 2.0 * rh - 2.0 * r0 * e0
        P11 += m * (rr - r1 * r1) + 2.0 * rh - 2.0 * r1 * e1
        P22 += m * (rr - r2 * r2) + 2.0 * rh - 2.0 * r2 * e2
        P01 += -m * r0 * r1 - r0 * e1 - e0 * r1
        P02 += -m * r0 * r2 - r0 * e2 - e0 * r2
        P12 += -m * r1 * r2 - r1 * e2 - e1 * r2
        c[p + 30] += m
        c[p + 31] += m * r0 + e0
        c[p + 32] += m * r1 + e1
        c[p + 33] += m * r2 + e2
        c[p + 34] += P00
        c[p + 35] += P01
        c[p + 36] += P02
        c[p + 37] += P01
        c[p + 38] += P11
        c[p + 39] += P12
        c[p + 40] += P02
        c[p + 41] += P12
        c[p + 42] += P22
    # ---- CRBA: F = Ic_i S_i, carried down the chain; H_ij = S_jᵀ F
    for i in range(n):
        k = _G + i * NC
        w = w0 + i * NW
        ax, ay, az = c[k + 1], c[k + 2], c[k + 3]
        m = c[w + 30]
        h0, h1, h2 = c[w + 31], c[w + 32], c[w + 33]
        if c[k] == 0.0:             # (I_O a, −h × a)
            n0 = c[w + 34] * ax + c[w + 35] * ay + c[w + 36] * az
            n1 = c[w + 37] * ax + c[w + 38] * ay + c[w + 39] * az
            n2 = c[w + 40] * ax + c[w + 41] * ay + c[w + 42] * az
            f0 = -(h1 * az - h2 * ay)
            f1 = -(h2 * ax - h0 * az)
            f2 = -(h0 * ay - h1 * ax)
            H[i, i] = ax * n0 + ay * n1 + az * n2
        else:                       # (h × a, m a)
            n0 = h1 * az - h2 * ay
            n1 = h2 * ax - h0 * az
            n2 = h0 * ay - h1 * ax
            f0, f1, f2 = m * ax, m * ay, m * az
            H[i, i] = ax * f0 + ay * f1 + az * f2
        for j in range(i, 0, -1):
            wj = w0 + j * NW
            R00, R01, R02 = c[wj], c[wj + 1], c[wj + 2]
            R10, R11, R12 = c[wj + 3], c[wj + 4], c[wj + 5]
            R20, R21, R22 = c[wj + 6], c[wj + 7], c[wj + 8]
            r0, r1, r2 = c[wj + 9], c[wj + 10], c[wj + 11]
            g0 = R00 * f0 + R01 * f1 + R02 * f2
            g1 = R10 * f0 + R11 * f1 + R12 * f2
            g2 = R20 * f0 + R21 * f1 + R22 * f2
            m0 = R00 * n0 + R01 * n1 + R02 * n2 + (r1 * g2 - r2 * g1)
            m1 = R10 * n0 + R11 * n1 + R12 * n2 + (r2 * g0 - r0 * g2)
            m2 = R20 * n0 + R21 * n1 + R22 * n2 + (r0 * g1 - r1 * g0)
            n0, n1, n2, f0, f1, f2 = m0, m1, m2, g0, g1, g2
            kj = _G + (j - 1) * NC
            bx, by, bz = c[kj + 1], c[kj + 2], c[kj + 3]
            hij = bx * n0 + by * n1 + bz * n2 if c[kj] == 0.0 else bx * f0 + by * f1 + bz * f2
            H[i, j - 1] = hij
            H[j - 1, i] = hij


@njit(cache=True)
def chain_diag_gravity(c, Q, out):
    """H_ii(q) and G_i(q) of every joint for the rows q of Q (M, n): out[m, :n] the
    diagonal of H, out[m, n:] G. O(n) per configuration, not the O(n²) of all of H:
    with q' = 0 and q'' = 0 the links i..n move as one rigid body, so
    G_i = S_iᵀ Ic_i a_i, a_i = (0, g_i) with g_i the base's upward acceleration
    (0, 0, g) in frame i, and H_ii = S_iᵀ Ic_i S_i, with Ic_i the composite inertia of
    links i..n (the same composites, in the same order of operations, as
    :func:`chain_dynamics`). Both depend on q only through the placements of the joints
    after i, and G_i also through the orientation of frame i."""
    n = Q.shape[1]
    w0 = _G + n * NC
    gv = np.empty((n, 3))
    x = np.zeros(2 * n)
    for row in range(Q.shape[0]):
        for i in range(n):
            x[i] = Q[row, i]
        _transforms(c, x, n, w0)
        p0, p1, p2 = c[0], c[1], c[2]
        for i in range(n):                       # g_i = Rᵀ g_{i-1}
            w = w0 + i * NW
            u0 = c[w] * p0 + c[w + 3] * p1 + c[w + 6] * p2
            u1 = c[w + 1] * p0 + c[w + 4] * p1 + c[w + 7] * p2
            u2 = c[w + 2] * p0 + c[w + 5] * p1 + c[w + 8] * p2
            gv[i, 0], gv[i, 1], gv[i, 2] = u0, u1, u2
            p0, p1, p2 = u0, u1, u2
            k = _G + i * NC
            for e in range(13):
                c[w + 30 + e] = c[k + 16 + e]
        for i in range(n - 1, -1, -1):
            k = _G + i * NC
            w = w0 + i * NW
            ax, ay, az = c[k + 1], c[k + 2], c[k + 3]
            m = c[w + 30]
            h0, h1, h2 = c[w + 31], c[w + 32], c[w + 33]
            g0, g1, g2 = gv[i, 0], gv[i, 1], gv[i, 2]
            if c[k] == 0.0:
                n0 = c[w + 34] * ax + c[w + 35] * ay + c[w + 36] * az
                n1 = c[w + 37] * ax + c[w + 38] * ay + c[w + 39] * az
                n2 = c[w + 40] * ax + c[w + 41] * ay + c[w + 42] * az
                out[row, i] = ax * n0 + ay * n1 + az * n2
                out[row, n + i] = (ax * (h1 * g2 - h2 * g1) + ay * (h2 * g0 - h0 * g2)
                                   + az * (h0 * g1 - h1 * g0))
            else:
                out[row, i] = ax * (m * ax) + ay * (m * ay) + az * (m * az)
                out[row, n + i] = m * (ax * g0 + ay * g1 + az * g2)
            if i == 0:
                break
            p = w - NW
            R00, R01, R02 = c[w], c[w + 1], c[w + 2]
            R10, R11, R12 = c[w + 3], c[w + 4], c[w + 5]
            R20, R21, R22 = c[w + 6], c[w + 7], c[w + 8]
            r0, r1, r2 = c[w + 9], c[w + 10], c[w + 11]
            e0 = R00 * h0 + R01 * h1 + R02 * h2
            e1 = R10 * h0 + R11 * h1 + R12 * h2
            e2 = R20 * h0 + R21 * h1 + R22 * h2
            I00, I01, I02 = c[w + 34], c[w + 35], c[w + 36]
            I11, I12, I22 = c[w + 38], c[w + 39], c[w + 42]
            T00 = R00 * I00 + R01 * I01 + R02 * I02
            T01 = R00 * I01 + R01 * I11 + R02 * I12
            T02 = R00 * I02 + R01 * I12 + R02 * I22
            T10 = R10 * I00 + R11 * I01 + R12 * I02
            T11 = R10 * I01 + R11 * I11 + R12 * I12
            T12 = R10 * I02 + R11 * I12 + R12 * I22
            T20 = R20 * I00 + R21 * I01 + R22 * I02
            T21 = R20 * I01 + R21 * I11 + R22 * I12
            T22 = R20 * I02 + R21 * I12 + R22 * I22
            P00 = T00 * R00 + T01 * R01 + T02 * R02
            P01 = T00 * R10 + T01 * R11 + T02 * R12
            P02 = T00 * R20 + T01 * R21 + T02 * R22
            P11 = T10 * R10 + T11 * R11 + T12 * R12
            P12 = T10 * R20 + T11 * R21 + T12 * R22
            P22 = T20 * R20 + T21 * R21 + T22 * R22
            rr = r0 * r0 + r1 * r1 + r2 * r2
            rh = r0 * e0 + r1 * e1 + r2 * e2
            P00 += m * (rr - r0 * r0) + 2.0 * rh - 2.0 * r0 * e0
            P11 += m * (rr - r1 * r1) + 2.0 * rh - 2.0 * r1 * e1
            P22 += m * (rr - r2 * r2) + 2.0 * rh - 2.0 * r2 * e2
            P01 += -m * r0 * r1 - r0 * e1 - e0 * r1
            P02 += -m * r0 * r2 - r0 * e2 - e0 * r2
            P12 += -m * r1 * r2 - r1 * e2 - e1 * r2
            c[p + 30] += m
            c[p + 31] += m * r0 + e0
            c[p + 32] += m * r1 + e1
            c[p + 33] += m * r2 + e2
            c[p + 34] += P00
            c[p + 35] += P01
            c[p + 36] += P02
            c[p + 37] += P01
            c[p + 38] += P11
            c[p + 39] += P12
            c[p + 40] += P02
            c[p + 41] += P12
            c[p + 42] += P22


@robot_kind("chain", prepare=chain_prepare, dynamics=chain_dynamics, nconst=0)
@dataclass(frozen=True, eq=False, repr=False)
class ChainRobot(RigidRobot):
    """A serial chain of revolute and prismatic joints (a robot from a URDF).

    Made by :func:`twodof.robots.from_urdf` or :func:`twodof.robots.load` ("ur5", "panda",
    ...); its dynamics (composite rigid bodies for H, recursive Newton–Euler for C q' + G)
    are compiled like the dissertation's robots.

    Parameters
    ----------
    %(robot_fields)s
    link_names : tuple of str
        The link each joint moves, its fixed children merged in.
    effort_limits : tuple of float
        N m or N, from the URDF; inf where none.
    flange : str
        The frame the payload sits at.

    Raises
    ------
    RobotError
        A parameter missing or invalid, a joint type other than "R" or "P".

    References
    ----------
    Featherstone (2008) for the recursive algorithms; Carpentier et al. (2019),
    Pinocchio, which parses the URDF and against which the tests check the dynamics.
    """

    link_names: tuple = ()
    effort_limits: tuple = ()
    flange: str = ""

    @property
    def PARAMETERS(self):            # per instance: the names depend on the joint count
        return chain_parameters(len(self.joint_types))

    @property
    def SIGNED(self):
        pos = {f"m{i}" for i in range(1, self.n + 1)} | {
            f"I{i}{k}" for i in range(1, self.n + 1) for k in ("xx", "yy", "zz")} | {"mL", "JL"}
        return tuple(k for k in self.PARAMETERS if k not in pos)

    @property
    def nconst(self) -> int:
        return const_size(self.n)

    def __post_init__(self):
        super().__post_init__()
        bad = [nm for nm, t in zip(self.joint_names, self.joint_types) if t not in ("R", "P")]
        if bad:
            raise RobotError(f"{self.name}: joint {bad[0]} must be 'R' or 'P'")
        for i, t in enumerate(self.joint_types, start=1):
            want = 0.0 if t == "R" else 1.0
            if np.any(np.asarray(self.params[f"j{i}_type"]) != want):
                raise RobotError(f"{self.name}: j{i}_type must be {want:g} for a "
                                 f"{'revolute' if t == 'R' else 'prismatic'} joint")
        # every link a rigid body, as from_urdf loads them (merged links stay ones): a
        # variant of a sweep or a with_params gets the URDF's checks too
        p = self.params
        for i in range(1, self.n + 1):
            m = np.asarray(p[f"m{i}"])
            if not np.all(m > 0):
                raise RobotError(f"{self.name}: link {i}: mass m{i} must be > 0, got "
                                 f"{float(m.flat[int(np.argmax(~(m > 0)))]):g} kg")
            c = [np.asarray(p[f"I{i}{k}"]) for k in ("xx", "xy", "xz", "yy", "yz", "zz")]
            c = np.broadcast_arrays(*c)
            why = inertia_problem(np.stack([np.stack([c[0], c[1], c[2]], -1),
                                            np.stack([c[1], c[3], c[4]], -1),
                                            np.stack([c[2], c[4], c[5]], -1)], -2))
            if why:
                raise RobotError(f"{self.name}: link {i} (I{i}xx..I{i}zz): {why}")
        object.__setattr__(self, "link_names", tuple(self.link_names))
        object.__setattr__(self, "effort_limits", tuple(float(v) for v in self.effort_limits))

    def with_params(self, **changes) -> "ChainRobot":
        unknown = [k for k in changes if k not in self.params]
        if unknown:
            raise RobotError(f"{self.name}: unknown parameters {unknown[:5]}; a chain's are "
                             "j<i>_*, m<i>, c<i>x..z, I<i>xx..zz, mL, JL, pLx..z, g")
        p = dict(self.params)
        p.update(changes)
        return type(self)(params=p, joint_types=self.joint_types, joint_names=self.joint_names,
                          joint_limits=self.joint_limits, name=self.name, source=self.source,
                          link_names=self.link_names, effort_limits=self.effort_limits,
                          flange=self.flange)

    def scaled(self, mass_scale) -> "ChainRobot":
        """The arm with link i's mass and rotational inertia multiplied by mass_scale[i]
        (its centre of mass kept): a link made denser or lighter, for a "real" plant
        that differs from the URDF. Entries may be arrays of shape (B,) for a batch.

        Parameters
        ----------
        mass_scale : sequence of float or ndarray
            One factor per link (> 0), or arrays (B,) for a batch.

        Returns
        -------
        ChainRobot

        Raises
        ------
        RobotError
            Wrong number of factors or a factor that is not > 0.
        """
        s = list(mass_scale)
        if len(s) != self.n:
            raise RobotError(f"{self.name}: mass_scale needs {self.n} factors, one per link, "
                             f"got {len(s)}")
        ch = {}
        for i, f in enumerate(s, start=1):
            f = np.asarray(f, float)
            if not np.all(np.isfinite(f)) or np.any(f <= 0):
                raise RobotError(f"{self.name}: mass_scale of link {i} must be > 0, got {f!r}")
            for k in ["m"] + [f"I{a}" for a in ("xx", "xy", "xz", "yy", "yz", "zz")]:
                key = f"m{i}" if k == "m" else f"I{i}{k[1:]}"
                ch[key] = np.asarray(self.params[key]) * f
        return self.with_params(**ch)

    def diag_and_gravity(self, q) -> np.ndarray:
        """(H_11 .. H_nn, G_1 .. G_n) at q, shape (..., 2n), by :func:`chain_diag_gravity`
        (O(n) per configuration): what the joint models (2.3) bound. One robot only.

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint positions, rad or m.

        Returns
        -------
        ndarray, shape (..., 2n)

        Raises
        ------
        RobotError
            A batch of robots.
        """
        q = np.asarray(q, float)
        if q.shape[-1:] != (self.n,):
            raise RobotError(f"{self.name}: q needs a last axis of length {self.n}, got "
                             f"{q.shape}")
        return self.diag_gravity_evaluator()(q.reshape(-1, self.n)).reshape(
            q.shape[:-1] + (2 * self.n,))

    def diag_gravity_evaluator(self):
        """The function Q (M, n) -> (M, 2n) of :meth:`diag_and_gravity` with the
        constants prepared once (a search calls it many times)."""
        if self.batch_shape:
            raise RobotError(f"{self.name}: diag_and_gravity needs a single robot, not a "
                             "batch of variants")
        c = np.empty(const_size(self.n))
        chain_prepare(np.ascontiguousarray(self.param_matrix(())), c)
        n = self.n

        def evaluate(Q):
            Q = np.ascontiguousarray(Q, dtype=float)
            out = np.empty((Q.shape[0], 2 * n))
            chain_diag_gravity(c, Q, out)
            return out
        return evaluate

    def potential_energy(self, q):
        """V(q) = −Σ m_i gᵀ x_ci (the payload with the last link), J.

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint positions, rad or m.

        Returns
        -------
        ndarray
        """
        q = np.asarray(q, float)
        g = np.asarray(self.params["g"], float)
        V = 0.0
        for i, (m, c) in enumerate(self._mass_points(), start=1):
            V = V + m * g * self._world_point(q, i, c)[..., 2]
        return V

    def _mass_points(self):
        p = self.params
        pts = []
        for i in range(1, self.n + 1):
            pts.append((p[f"m{i}"], np.array([p[f"c{i}x"], p[f"c{i}y"], p[f"c{i}z"]])))
        last = pts[-1]
        mL = p["mL"]
        pL = np.array([p["pLx"], p["pLy"], p["pLz"]])
        mt = last[0] + mL
        cm = (last[0] * last[1] + mL * pL) / mt if np.all(mt > 0) else last[1]
        pts[-1] = (mt, cm)
        return pts

    def _world_point(self, q, upto: int, point) -> np.ndarray:
        """Base coordinates of a point fixed in joint `upto`'s frame (1-based), at q."""
        p = self.params
        q = np.asarray(q, float)
        R = np.broadcast_to(np.eye(3), q.shape[:-1] + (3, 3))
        o = np.zeros(q.shape[:-1] + (3,))
        for i in range(1, upto + 1):
            R0 = np.array([[p[f"j{i}_R{r}{c}"] for c in (1, 2, 3)] for r in (1, 2, 3)], float)
            p0 = np.array([p[f"j{i}_px"], p[f"j{i}_py"], p[f"j{i}_pz"]], float)
            a = np.array([p[f"j{i}_ax"], p[f"j{i}_ay"], p[f"j{i}_az"]], float)
            qi = q[..., i - 1]
            o = o + np.einsum("...ij,j->...i", R, p0)
            R = R @ R0
            if self.joint_types[i - 1] == "R":
                K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
                s, cq = np.sin(qi)[..., None, None], np.cos(qi)[..., None, None]
                Rj = np.eye(3) + s * K + (1 - cq) * (K @ K)
                R = R @ Rj
            else:
                o = o + np.einsum("...ij,j->...i", R, a) * qi[..., None]
        return o + np.einsum("...ij,j->...i", R, np.asarray(point, float))

    def forward_kinematics(self, q):
        """Position of the flange (the payload's point) in the base frame, m, shape (..., 3).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint positions, rad or m.

        Returns
        -------
        ndarray, shape (..., 3)
        """
        p = self.params
        return self._world_point(q, self.n, [p["pLx"], p["pLy"], p["pLz"]])
