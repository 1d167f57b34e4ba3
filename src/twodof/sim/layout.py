"""What a call of the compiled core receives: a few named tuples of arrays,
and the row and column numbers inside the packed arrays.

The core's integrator is compiled without numba's reference counting
(:mod:`twodof.sim.core`), so these tuples cost nothing as they pass
between its pieces.
"""

from __future__ import annotations

from collections import namedtuple

__all__ = ["QMAX", "Plant", "Control", "Drive", "State", "Rec", "Met", "Work", "R", "RD", "RDD", "UFF",
            "MAXE", "IAE", "PEAKU", "PREVE", "PREVT", "SAT"]

#: per member: P (nb, p) parameter rows, K, J (nb, n) joint stiffness and rotor inertia
#: (flexible robots; (nb, 0) otherwise), TD (nb, n) input disturbance; free (n,) the joints
#: not locked; nconst the length of the kind's constants vector; FR (nb, n, 5) friction
#: per joint (viscous, coulomb, static, stribeck, band: sim/friction.py); SEN (n, 3) the
#: sampled loop's sensors and actuators (resolution, noise, rate limit), DL its delay in
#: samples and SEED its noise seed (sim/sensors.py)
Plant = namedtuple("Plant", ["P", "K", "J", "TD", "free", "nconst", "FR", "SEN", "DL",
                             "SEED"])

#: mode: 0 open loop (u = u_ff), 1 one controller per joint, 2 the cascade of chapter 5;
#: ns: integration steps per controller sample (0: analog); need_dot: the cascade needs
#: z_d'; banks 0 (per joint, or the link stage) and 1 (the rotor stage), every joint's
#: controller in observable canonical form: BO (2, n + 1) int, joint i's states are
#: BO[b, i]:BO[b, i + 1]; BF (2, M, 5): per state k, (a_k, B_k0..B_k3) with
#: x_k' = a_k x_0 + x_{k+1} + B_k . w_i (x_{k+1} = 0 for the last); BD (2, n, 4): u_i =
#: x_0 + D_i . w_i, w_i = (r_i, r'_i, y_i, y'_i); umax (n,), or one inf for no limit;
#: Pn (p,), Kn, Jn (n,): the cascade's nominal model
Control = namedtuple("Control", ["mode", "ns", "need_dot", "BO", "BF", "BD", "umax", "Pn",
                                 "Kn", "Jn"])

#: the segment: first global step, its time t0 (s), dt (s), number of steps, REF
#: (2 nsteps + 1, 4, n): r, r', r'' and u_ff on the half-step grid; final: take the
#: sample at the end (the run ends with this segment)
Drive = namedtuple("Drive", ["step0", "t0", "dt", "nsteps", "REF", "final"])

#: x (nb, nx) flat states, uhold (nb, n) torques held by sampled controllers, status
#: (nb, 3): 0/1 diverged, the sample where it did, the joint; SS (nb, (2 + max(DL, 1)) n)
#: the sensors' memory: last measurement, a flag that there is one, the delay line
State = namedtuple("State", ["x", "uhold", "status", "SS"])

#: record every `every` samples (0: none) into q, qd, u, qM, zd, each (nb, nrec, n)
#: (qM, zd have nrec = 0 for rigid robots)
Rec = namedtuple("Rec", ["every", "q", "qd", "u", "qM", "zd"])

#: band (rad or m); WB (2, W): windows of samples [k_lo, k_hi) for the largest |e| (WIN
#: (nb, n, W)); PB (2, P): phases [k_lo, k_hi) for the last sample outside the band (OVER
#: (nb, n, P), -1: none); ACC (nb, n, 6): the columns below; umax (n,) for counting samples
#: at the torque limit
Met = namedtuple("Met", ["band", "WB", "PB", "ACC", "WIN", "OVER", "umax"])

QMAX = 1e4  #: |q| beyond this (rad or m), or |q'| beyond 1e4 QMAX, is divergence

#: per-member work arrays of the core: the member's plant rows (c: the kind's constants, cn:
#: the cascade's nominal ones, TD, Kr, Jr, fm: 1 on free joints, free), scratch space, and
#: uh: the member's row of State.uhold (the torque sampled controllers hold); vb: a bank's
#: inputs w (n, 4), w2 the rotor stage's; idx[:nf]: the free joints
#: FR: the member's friction rows, fric: any of it nonzero, tapp: the torque that would
#: accelerate each joint without friction (last stage), vold: speeds before the step,
#: stk: 1 on the joints held by static friction (last stage), sidx: scratch joint list
Work = namedtuple("Work", ["c", "cn", "TD", "Kr", "Jr", "fm", "free", "H", "Hn", "Hp", "Hm",
                           "Mw", "idx", "bv", "bn", "bp", "bm", "rhs", "qdd", "u", "us", "w",
                           "w2", "xe", "z", "zdot", "wv", "wdot", "zd", "zdd", "v", "qde", "ae",
                           "kk", "xs", "xn", "uh", "nf", "FR", "tapp", "vold", "fric", "stk",
                           "sidx", "SEN", "DL", "ss", "sensed"])

# rows of Drive.REF
R, RD, RDD, UFF = 0, 1, 2, 3
# columns of Met.ACC
MAXE, IAE, PEAKU, PREVE, PREVT, SAT = 0, 1, 2, 3, 4, 5
