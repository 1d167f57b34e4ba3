"""The run-time loop's compiled side against the simulated robot: a template that
:mod:`twodof.specialize` compiles once per robot kind, plant form and joint count, on top
of the simulation engine compiled for the same (:mod:`twodof.sim.core`; the line marked
``SPECIALIZE`` imports that copy).

- :func:`hold_work` / :func:`hold_into`: the simulated hardware's plant, advanced one
  period under held torques with work arrays made once (no allocation per cycle);
- :func:`rt_block`: cycles of the loop of appendix C in one call without the GIL — the
  absolute-deadline wait, the reading, the controller bank under the safety policy
  (:mod:`twodof.control.kernels`), the log row, one period of the plant.

It belongs to the run-time loop, not to the simulator: the engine knows nothing of
deadlines, logs or safety.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from twodof.sim.core import NJ, _new_work, _run_work  # SPECIALIZE: this kind's engine
from twodof.control.kernels import guarded_step, log_row, now, wait_until
from twodof.runtime.rt_layout import (RT_B, RT_CODE, RT_CONSECUTIVE, RT_DT, RT_K,
                                      RT_MISS_FAULT, RT_MISSED, RT_MISSES, RT_NSTEPS,
                                      RT_PERIOD, RT_REALTIME, RT_SPIN, RT_STOP, RT_T, RT_T0,
                                      RT_TEV, RT_THW, RT_WAITED, RT_WAKE)
from twodof.sim.layout import UFF, Control, Drive, Met, Plant, Rec, State

__all__ = ["hold_work", "hold_into", "hold_step", "rt_block"]


@njit(cache=True)
def hold_work(rows, free, nconst, state, span, FR):
    """Everything hold_into needs for one robot (row 0 of x), allocated once: the core's
    tuples (Plant, Control, Drive's REF, State, Rec, Met) and the member's Work, for
    rows = (P, K, J, TD) of the plant, state = (x, uhold, status), span = (t0, dt,
    nsteps), FR = the plant's friction rows (1, n, 5). Built inside compiled code, so
    that Python handles one tuple instead of the forty arrays of run_serial's."""
    P, K, J, TD = rows
    x, uhold, status = state
    nsteps = span[2]
    n = NJ
    SEN = np.zeros((n, 3))
    for j in range(n):
        SEN[j, 2] = np.inf
    plant = Plant(P, K, J, TD, free, nconst, FR, SEN, 0, 0)
    ctrl = Control(0, 0, False, np.zeros((2, n + 1), np.int64), np.zeros((2, 1, 5)),
                   np.zeros((2, n, 4)), np.full(1, np.inf), np.zeros(1), np.ones(n),
                   np.ones(n))
    REF = np.zeros((2 * nsteps + 1, 4, n))
    st = State(x, uhold, status, np.zeros((1, 3 * n)))
    none = np.zeros((1, 0, n))
    rec = Rec(0, none, none, none, none, none)
    met = Met(1.0, np.zeros((2, 0), np.int64), np.zeros((2, 0), np.int64), np.zeros((1, n, 6)),
              np.zeros((1, n, 0)), np.zeros((1, n, 0), np.int64), np.full(n, np.inf))
    # member 0 as an int64 (the literal 0 is a type of its own): the calls of _new_work
    # and _integrate then have the simulation engine's types, and are loaded from its
    # cache instead of compiled again (10-15 s of a first run)
    return (plant, ctrl, REF, st, rec, met, _new_work(plant, st, np.int64(0)))


@njit(cache=True)
def _reset(a):
    for i in range(a.size):
        a.flat[i] = 0


@njit(cache=True)
def hold_into(work, u, span):
    """Advance the robot of `work` (hold_work) by nsteps RK4 steps of dt (s) from t0
    under the constant torque u: the simulated hardware's write_command and the run-time
    loop's compiled cycle. No allocation: the scratch arrays are zeroed instead, so each
    period starts from the work state of a fresh one (today's integrator writes each
    scratch value before reading it, so the zeroing is a guard for later changes: the
    to-the-bit test against fresh arrays passes without it).
    Returns False, advancing nothing, when a torque is not finite."""
    plant, ctrl, REF, st, rec, met, wk = work
    t0, dt, nsteps = span
    n = NJ
    for j in range(n):
        if not np.isfinite(u[j]):
            return False
    for i in range(2 * nsteps + 1):
        for j in range(n):
            REF[i, UFF, j] = u[j]
    if st.status[0, 0] != 0:
        return True
    _reset(st.SS)
    _reset(met.ACC)
    for a in (wk.H, wk.Hn, wk.Hp, wk.Hm, wk.Mw, wk.w, wk.w2, wk.kk):
        _reset(a)
    for a in (wk.bv, wk.bn, wk.bp, wk.bm, wk.rhs, wk.qdd, wk.u, wk.us, wk.xe, wk.z,
              wk.zdot, wk.wv, wk.wdot, wk.zd, wk.zdd, wk.v, wk.qde, wk.ae, wk.xs, wk.xn,
              wk.tapp, wk.vold, wk.stk):
        _reset(a)
    _reset(wk.sidx)
    dr = Drive(0, t0, dt, nsteps, REF, False)
    _run_work(plant, ctrl, dr, st, rec, met, wk, np.int64(0))   # not a literal: hold_work
    return True


@njit(cache=True)
def hold_step(rows, free, nconst, state, u, span, FR):
    """hold_into on work arrays made for this call (hold_work)."""
    return hold_into(hold_work(rows, free, nconst, state, span, FR), u, span)


@njit(cache=True, nogil=True)
def rt_block(work, bank, io, ist, fst):
    """Cycles ist[RT_K] .. ist[RT_STOP] - 1 of the run-time loop (runtime/loop.py)
    against the simulated robot in one compiled call without the GIL. For each: wait
    for its absolute deadline t0 + k T (sleep, then spin the last fst[RT_SPIN] s; no
    wait unless ist[RT_REALTIME]); read q, q' from the state; the controllers of the
    bank under the safety policy (control/kernels.py); the log row; one period of the
    plant under the torques held (hold_into on the robot's `work`, no allocation); its
    compute time, lateness and missed deadline. io = (REF, u, y, yd, guard, log, codes,
    t_loop, cyc, late, ts, ctl) with log = (LT, LR, LQ, LQD, LU, LC), ts an int64
    timespec, ctl[0] != 0 when a change is requested. The robot's time fst[RT_THW]
    advances by fst[RT_PERIOD] a cycle, as SimulatedRobot.t does.

    Returns, with ist[RT_K] the next cycle:
      0  after the last cycle asked for, a cycle with a safety code (ist[RT_CODE]), the
         `misses`-th missed deadline in a row (ist[RT_MISS_FAULT] = 1, flags set: the
         next cycle is safe), or the last row of a log block (k % B == B - 1);
      1  woken for cycle k (fst[RT_WAKE]) but not run: a change is requested or an
         event is due (its time fst[RT_TEV] reached); called again with ist[RT_WAITED]
         = 1 it runs cycle k without waiting again;
     -1  a torque was not finite, -2 the plant diverged (cycle k not done).
    """
    REF, u, y, yd, guard, log, codes, t_loop, cyc, late, ts, ctl = io
    LT, LR, LQ, LQD, LU, LC = log
    st = work[3]
    x, status = st.x, st.status
    flags = guard[7]
    n = NJ
    k, stop, B, nsteps = ist[RT_K], ist[RT_STOP], ist[RT_B], ist[RT_NSTEPS]
    misses, realtime = ist[RT_MISSES], ist[RT_REALTIME] != 0
    t0, T, spin, period, dt = fst[RT_T0], fst[RT_T], fst[RT_SPIN], fst[RT_PERIOD], fst[RT_DT]
    ist[RT_CODE] = 0
    ist[RT_MISS_FAULT] = 0
    while k < stop:
        deadline = t0 + k * T
        if ist[RT_WAITED] != 0:
            ist[RT_WAITED] = 0
            wake = fst[RT_WAKE]
        else:
            if realtime:
                wait_until(ts, deadline, spin)
            wake = now(ts)
            if ctl[0] != 0 or fst[RT_TEV] <= fst[RT_THW] + 1e-12:
                ist[RT_K] = k
                fst[RT_WAKE] = wake
                return 1
        i = k % B
        for j in range(n):
            y[j] = x[0, j]
            yd[j] = x[0, n + j]
        code = guarded_step(bank, REF[0][k], REF[1][k], y, yd, u, guard)
        log_row((LT, LR, LQ, LQD, LU, LC, i, t_loop[k]), y, yd, u, REF[0][k], codes,
                flags[0] != 0)
        if not hold_into(work, u, (fst[RT_THW], dt, nsteps)):
            ist[RT_K] = k
            return -1
        fst[RT_THW] += period
        if status[0, 0] != 0:
            ist[RT_K] = k
            return -2
        end = now(ts)
        cyc[k] = end - wake
        late[k] = wake - deadline if realtime else 0.0
        k += 1
        ist[RT_K] = k
        if realtime and end > deadline + T:
            ist[RT_MISSED] += 1
            ist[RT_CONSECUTIVE] += 1
            if misses != 0 and ist[RT_CONSECUTIVE] >= misses and flags[0] == 0:
                flags[0] = 1
                flags[1] = 4000
                ist[RT_MISS_FAULT] = 1
        else:
            ist[RT_CONSECUTIVE] = 0
        if code != 0 or ist[RT_MISS_FAULT] != 0 or i == B - 1:
            ist[RT_CODE] = code
            return 0
    return 0
