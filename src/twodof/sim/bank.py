"""Controllers as the compiled core runs them: sparse linear banks.

Every linear controller of twodof — 2DOF, PD, PID, analog or digital, and
both stages of the chapter-5 cascade — is a state-space system per joint
(:mod:`twodof.control.linear`). For the core, the joints' systems are
stacked into one bank with inputs w = (r_i, r'_i, y_i, y'_i) for every joint
i and one output per joint, and only the nonzero entries of A, B, C, D are
kept (packed as in :mod:`twodof.sim.layout`).

Controllers are recognized by what they offer, not by their class: a
cascade has ``engine_form()``; a per-joint controller has polynomials
h, q, k (and a period T when digital) or a state-space form.
"""

from __future__ import annotations

import numpy as np

from ..control.linear import JointSS, as_joint_ss, bank
from ..errors import TwoDOFError
from .layout import Control

__all__ = ["dense_bank", "pack_banks", "open_loop", "control_for"]


def dense_bank(joints):
    """The per-joint systems `joints` (JointSS) as one system with inputs w = (r_i, r'_i,
    y_i, y'_i) for every joint i: (A, B, C, D) of shapes (m, m), (m, 4n), (n, m), (n, 4n)."""
    n = len(joints)
    A, Bc, Cc, Dc, off, _ = bank(joints)
    m = A.shape[0]
    B, C, D = np.zeros((m, 4 * n)), np.zeros((n, m)), np.zeros((n, 4 * n))
    for i in range(n):
        s = slice(off[i], off[i + 1])
        B[s, 4 * i:4 * i + 4] = Bc[s]
        C[i, s] = Cc[s]
        D[i, 4 * i:4 * i + 4] = Dc[i]
    return A, B, C, D


def _rows(M):
    """Row pointers, column indices and values of the nonzeros of M, by rows."""
    ptr = np.zeros(M.shape[0] + 1, np.int64)
    cols, vals = [], []
    for i, row in enumerate(M):
        nz = np.flatnonzero(row)
        cols.append(nz)
        vals.append(row[nz])
        ptr[i + 1] = ptr[i] + nz.size
    return ptr, np.concatenate(cols or [np.zeros(0, np.int64)]), \
        np.concatenate(vals or [np.zeros(0)])


def pack_banks(*banks):
    """Up to two dense banks (A, B, C, D) as the core's packed (BI, BF, BN): [C D] and
    [A B] by rows, nonzeros only (see :mod:`twodof.sim.layout`); a missing bank is empty."""
    parts = []
    for A, B, C, D in banks:
        parts.append((_rows(np.hstack([C, D])), _rows(np.hstack([A, B])), A.shape[0]))
    K = max([2] + [a.size for (o, x, _) in parts for a in (*o, *x)])
    BI = np.zeros((2, 4, K), np.int64)
    BF = np.zeros((2, 2, K))
    BN = np.zeros(2, np.int64)
    for b, ((optr, ocol, oval), (xptr, xcol, xval), m) in enumerate(parts):
        for row, arr in ((0, optr), (1, ocol), (2, xptr), (3, xcol)):
            BI[b, row, :arr.size] = arr
        BF[b, 0, :oval.size] = oval
        BF[b, 1, :xval.size] = xval
        BN[b] = m
    return BI, BF, BN


def _no_bank(n):
    """A bank with no states and zero output."""
    return np.zeros((0, 0)), np.zeros((0, 4 * n)), np.zeros((n, 0)), np.zeros((n, 4 * n))


def open_loop(n, umax, nparams=1):
    """The Control of a run without controllers: u = u_ff, clipped to umax."""
    BI, BF, BN = pack_banks(_no_bank(n), _no_bank(n))
    return Control(0, 0, False, BI, BF, BN, umax, np.zeros(nparams), np.ones(n), np.ones(n))


def _joints(controllers, free, error):
    try:
        joints = [as_joint_ss(None if not free[j] else c) for j, c in enumerate(controllers)]
    except TwoDOFError as e:
        raise error(str(e)) from e
    Ts = {j.T for j, f in zip(joints, free) if f}
    if len(Ts) > 1:
        raise error("controllers must all be analog or all digital with one period T")
    T = Ts.pop() if Ts else None
    return [j if j.T == T else JointSS(j.A, j.B, j.C, j.D, T=T) for j in joints], T


def control_for(robot, controllers, free, umax, dt, error):
    """The core's Control for `controllers` on `robot`, and what the result should say
    about it (meta). `error` is the exception class for a set-up that cannot run."""
    n = robot.n
    flexible = robot.FLEXIBLE
    if controllers is None:
        return open_loop(n, umax), {"T": None, "mode": "open loop"}
    if hasattr(controllers, "engine_form"):
        if not flexible:
            raise error("a cascade on inverse dynamics (5.8)-(5.15) controls flexible-joint "
                        "robots; this robot is rigid")
        link, rotor, nominal, need = controllers.engine_form()
        if len(link) != n or len(rotor) != n:
            raise error(f"a cascade for {n} joints needs {n} link and {n} rotor controllers")
        if any(j.T is not None for j in (*link, *rotor)):
            raise error("the cascade runs analog controllers")
        if nominal.kind is not robot.kind or nominal.n != n:
            raise error("the cascade's nominal model is not of the simulated robot's kind")
        if nominal.batch_shape:
            raise error("the cascade's nominal model must be a single robot")
        Pn = np.ascontiguousarray(nominal.rigid.param_matrix(()), dtype=float)
        BI, BF, BN = pack_banks(dense_bank(link), dense_bank(rotor))
        ctrl = Control(2, 0, bool(need), BI, BF, BN, umax, Pn,
                       np.ascontiguousarray(nominal.K, dtype=float),
                       np.ascontiguousarray(nominal.J, dtype=float))
        return ctrl, {"T": None, "mode": "cascade", "zd_dot_needed": bool(need)}
    try:
        count = len(controllers)
    except TypeError:
        raise error(f"controllers must be a sequence of {n} (one per joint), a cascade or "
                    f"None, got {type(controllers).__name__}") from None
    if count != n:
        raise error(f"{robot.name} has {n} joints, got {count} controllers")
    joints, T = _joints(controllers, free, error)
    ns = 0
    if T is not None:
        ns = int(round(T / dt))
        if ns < 1 or abs(ns * dt - T) > 1e-9 * T:
            raise error(f"the sample period T = {T} s must be a multiple of dt = {dt} s")
    BI, BF, BN = pack_banks(dense_bank(joints), _no_bank(n))
    ctrl = Control(1, ns, False, BI, BF, BN, umax, np.zeros(1), np.ones(n), np.ones(n))
    return ctrl, {"T": T, "mode": "rigid" if flexible else "per joint"}
