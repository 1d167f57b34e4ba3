"""What a call of the compiled core receives: a few named tuples of arrays,
and the row and column numbers inside the packed arrays.

The core's integrator is compiled without numba's reference counting
(:mod:`twodof.sim.core`), so these tuples cost nothing as they pass
between its pieces.
"""

from __future__ import annotations

from collections import namedtuple

__all__ = ["QMAX", "Plant", "Control", "Drive", "State", "Rec", "Met", "Work", "R", "RD", "RDD", "UFF",
           "OP", "OC", "XP", "XC", "OV", "XV", "MAXE", "IAE", "PEAKU", "PREVE", "PREVT", "SAT"]

#: per member: P (nb, p) parameter rows, K, J (nb, n) joint stiffness and rotor inertia
#: (flexible robots; (nb, 0) otherwise), TD (nb, n) input disturbance; free (n,) the joints
#: not locked; nconst the length of the kind's constants vector
Plant = namedtuple("Plant", ["P", "K", "J", "TD", "free", "nconst"])

#: mode: 0 open loop (u = u_ff), 1 one controller per joint, 2 the cascade of chapter 5;
#: ns: integration steps per controller sample (0: analog); need_dot: the cascade needs
#: z_d'; BI (2, 4, K) int, BF (2, 2, K) float, BN (2,) int: banks 0 (per joint, or link
#: stage) and 1 (rotor stage) in compressed rows, packed as below; umax (n,); Pn (p,),
#: Kn, Jn (n,): the cascade's nominal model
Control = namedtuple("Control", ["mode", "ns", "need_dot", "BI", "BF", "BN", "umax", "Pn",
                                 "Kn", "Jn"])

#: the segment: first global step, its time t0 (s), dt (s), number of steps, REF
#: (4, 2 nsteps + 1, n): r, r', r'' and u_ff on the half-step grid; final: take the sample
#: at the end (the run ends with this segment)
Drive = namedtuple("Drive", ["step0", "t0", "dt", "nsteps", "REF", "final"])

#: x (nb, nx) flat states, uhold (nb, n) torques held by sampled controllers, status
#: (nb, 3): 0/1 diverged, the sample where it did, the joint
State = namedtuple("State", ["x", "uhold", "status"])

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
#: input vector v = (x_c, w)
Work = namedtuple("Work", ["c", "cn", "TD", "Kr", "Jr", "fm", "free", "H", "Hn", "Hp", "Hm",
                           "Mw", "idx", "bv", "bn", "bp", "bm", "rhs", "qdd", "u", "us", "w",
                           "w2", "xe", "z", "zdot", "wv", "wdot", "zd", "zdd", "v", "qde", "ae",
                           "kk", "xs", "xn", "uh", "vb"])

# rows of Drive.REF
R, RD, RDD, UFF = 0, 1, 2, 3
# A bank maps v = (x_c, w) — its m states, then the inputs w (4 per joint: r, r', y, y') —
# to the outputs u = [C D] v and the next states (or derivatives) [A B] v. Both matrices
# are stored by rows, nonzeros only: rows of Control.BI: OP (n + 1 row pointers), OC
# (columns into v) of [C D]; XP (m + 1), XC of [A B]; rows of Control.BF: their values.
# Control.BN[b] is the bank's number of states m.
OP, OC, XP, XC = 0, 1, 2, 3
OV, XV = 0, 1
# columns of Met.ACC
MAXE, IAE, PEAKU, PREVE, PREVT, SAT = 0, 1, 2, 3, 4, 5
