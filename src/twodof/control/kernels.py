"""The digital controllers of :mod:`twodof.control.digital`, compiled: one call steps
every joint of a loop (the run-time loop's cycle, :mod:`twodof.runtime.cycle`).

A bank is a tuple of arrays, one row per joint, packed by
:func:`twodof.runtime.cycle.pack`: kind codes, orders, the polynomials h, q, k of
(B.2) padded to the longest, the histories (newest first), the PD's bumpless bias
and its decay, the saturation and the period. Each kind's arithmetic is the Python
``step`` of its class, operation for operation and in the same order, so that a
loop gives the same torques to the last bit either way (tests/test_runtime_cycle.py).
"""

from __future__ import annotations

import numpy as np
from numba import njit, types

__all__ = ["NONE", "B3", "DIRECT", "PD", "PD_MEASURED", "PID", "PYTHON", "step_bank",
           "check_state", "guarded_step", "log_row", "ZERO", "HOLD", "STOP", "SAFE", "now",
           "wait_until"]

#: kind codes of a bank row
NONE, B3, DIRECT, PD, PD_MEASURED, PID, PYTHON = 0, 1, 2, 3, 4, 5, -1


@njit(cache=True, inline="always")
def _sat(u, umax):
    return umax if u > umax else (-umax if u < -umax else u)


@njit(cache=True)
def step_bank(bank, r, rd, y, yd, u):
    """u[j] for every joint from r, r', y, y' (rad or m, and per s); rows of kind PYTHON
    are left as they are (a controller class the bank does not know, stepped in
    Python), rows of kind NONE get 0."""
    kind, order, H, Q, K, R, Y, A, B, bias, decay, umax, T = bank
    for j in range(kind.size):
        kd = kind[j]
        if kd == PYTHON:
            continue
        if kd == NONE:
            u[j] = 0.0
            continue
        m = order[j]
        if kd == B3 or kd == DIRECT:
            for i in range(m, 0, -1):
                R[j, i] = R[j, i - 1]
                Y[j, i] = Y[j, i - 1]
                A[j, i] = A[j, i - 1]
                B[j, i] = B[j, i - 1]
            R[j, 0] = r[j]
            Y[j, 0] = y[j]
            if kd == B3:
                w = Q[j, 0] * R[j, 0]
                x = H[j, 0] * Y[j, 0]
                for i in range(1, m + 1):
                    w += Q[j, i] * R[j, i] - K[j, i] * A[j, i]
                    x += H[j, i] * Y[j, i] - K[j, i] * B[j, i]
                w /= K[j, 0]
                x /= K[j, 0]
                v = w - x
                us = _sat(v, umax[j])
                A[j, 0] = w + (us - v)
                B[j, 0] = x
            else:
                s = Q[j, 0] * R[j, 0] - H[j, 0] * Y[j, 0]
                for i in range(1, m + 1):
                    s += Q[j, i] * R[j, i] - H[j, i] * Y[j, i] - K[j, i] * A[j, i]
                v = s / K[j, 0]
                us = _sat(v, umax[j])
                A[j, 0] = us
            u[j] = us
        elif kd == PD or kd == PD_MEASURED:
            e = r[j] - y[j]
            if kd == PD_MEASURED:
                v = (H[j, 0] + H[j, 1]) * e - H[j, 1] * T * (rd[j] - yd[j])
            else:
                v = H[j, 0] * e + H[j, 1] * (R[j, 0] - Y[j, 0])
            if bias[j] != 0.0:
                v += bias[j]
                bias[j] *= decay[j]
            R[j, 0] = r[j]
            Y[j, 0] = y[j]
            u[j] = _sat(v, umax[j])
        elif kd == PID:
            R[j, 2] = R[j, 1]
            R[j, 1] = R[j, 0]
            R[j, 0] = r[j] - y[j]
            v = (-K[j, 1] * A[j, 0] - K[j, 2] * A[j, 1] + H[j, 0] * R[j, 0] + H[j, 1] * R[j, 1]
                 + H[j, 2] * R[j, 2])
            us = _sat(v, umax[j])
            A[j, 1] = A[j, 0]
            A[j, 0] = us
            u[j] = us


@njit(cache=True)
def check_state(q, qd, limits):
    """The safety checks of a reading: 0 if it is fine, else (code, joint): 1 a value not
    finite, 2 a position outside [lo, hi], 3 a speed above its bound. limits = (lo, hi,
    vmax) arrays (±inf: no bound)."""
    lo, hi, vmax = limits
    for j in range(q.size):
        if not (abs(q[j]) < 1e300 and abs(qd[j]) < 1e300):    # NaN fails both
            return 1 * 1000 + j
    for j in range(q.size):
        if q[j] < lo[j] or q[j] > hi[j]:
            return 2 * 1000 + j
        if abs(qd[j]) > vmax[j]:
            return 3 * 1000 + j
    return 0


#: safe actions of the run-time loop's safety policy
ZERO, HOLD, STOP = 0, 1, 2
#: the log's controller code on the rows of a safe action
SAFE = 127


@njit(cache=True)
def guarded_step(bank, r, rd, y, yd, u, guard):
    """step_bank under the safety policy: returns 0, or the fault code of
    :func:`check_state` in the cycle that found it. guard = (lo, hi, vmax, action, kp,
    kd, qhold, flags): flags[0] = 1 once a fault holds (set here, or by the loop for a
    missed-deadline or stale-sensor fault), flags[1] its code, flags[2] = 1 once the
    hold position is taken. From the cycle of the fault on, u is the safe action:
    zero torque, or (HOLD) a PD kp (q_hold − y) − kd y' about the position of that
    cycle (zero if a value is not finite); STOP is zero torque and the loop ends."""
    lo, hi, vmax, action, kp, kd, qhold, flags = guard
    code = 0
    if flags[0] == 0:
        code = check_state(y, yd, (lo, hi, vmax))
        if code != 0:
            flags[0] = 1
            flags[1] = code
    if flags[0] == 0:
        step_bank(bank, r, rd, y, yd, u)
        return 0
    n = y.size
    ok = True
    for j in range(n):
        if not (abs(y[j]) < 1e300 and abs(yd[j]) < 1e300):
            ok = False
    if flags[2] == 0:
        flags[2] = 1
        for j in range(n):
            qhold[j] = y[j] if ok else np.nan
    kind = bank[0]
    for j in range(n):
        if action == HOLD and ok and abs(qhold[j]) < 1e300 and kind[j] != NONE:
            u[j] = kp[j] * (qhold[j] - y[j]) - kd[j] * yd[j]
        else:
            u[j] = 0.0
    return code


@njit(cache=True)
def log_row(log, y, yd, u, r, codes, faulted):
    """Row i of the loop's log buffers: t, r, q, q', u and the controller codes (SAFE for
    the rows of a safe action). log = (LT, LR, LQ, LQD, LU, LC, i, t)."""
    LT, LR, LQ, LQD, LU, LC, i, t = log
    LT[i] = t
    for j in range(y.size):
        LR[i, j] = r[j]
        LQ[i, j] = y[j]
        LQD[i, j] = yd[j]
        LU[i, j] = u[j]
        LC[i, j] = SAFE if faulted else codes[j]


# The loop's clock inside compiled code (the run-time loop's compiled block, runtime/rt_core.py
# rt_block), as runtime/realtime.py's `now` and `wait_until` do from Python: libc's
# clock_gettime and clock_nanosleep, declared by name (numba resolves them in the
# process, so the functions stay cacheable); timespec pointers are passed as addresses
# (intp: the same register as a pointer in the x86-64 and AArch64 Linux ABIs).
_clock_gettime = types.ExternalFunction("clock_gettime", types.int32(types.int32, types.intp))
_clock_nanosleep = types.ExternalFunction(
    "clock_nanosleep", types.int32(types.int32, types.int32, types.intp, types.intp))
_CLOCK_MONOTONIC, _TIMER_ABSTIME, _EINTR = 1, 1, 4


@njit(cache=True, nogil=True)
def now(ts):
    """CLOCK_MONOTONIC in s; ts: an int64 array of 2 (a struct timespec) to use."""
    _clock_gettime(_CLOCK_MONOTONIC, ts.ctypes.data)
    return ts[0] + ts[1] * 1e-9


@njit(cache=True, nogil=True)
def wait_until(ts, deadline, spin):
    """Sleep until `spin` s before `deadline` (CLOCK_MONOTONIC, s) on the absolute
    deadline (TIMER_ABSTIME: no drift), again if a signal interrupts it, then spin."""
    s = deadline - spin
    if s > now(ts):
        sec = int(s)
        while True:
            ts[0] = sec
            ts[1] = int((s - sec) * 1e9)
            if _clock_nanosleep(_CLOCK_MONOTONIC, _TIMER_ABSTIME, ts.ctypes.data, 0) != _EINTR:
                break
    while now(ts) < deadline:
        pass
