"""Per-joint linear controllers in state-space form, as the engine runs them.

Every linear controller of twodof — 2DOF u = (q r − h y)/k, PD, PID, analog
or digital — is one joint's system with input w = (r, r', y, y') and output
u: x' = A x + B w (analog) or x[k+1] = A x[k] + B w[k] (sampled at period T),
u = C x + D w. The derivative inputs carry an improper part of relative
degree −1 exactly (the PD's Kd s uses r' and the measured y'), so
Kp + Kd s needs no filter.

The strictly proper part is realized in observable canonical form with the
common denominator k (q/k and h/k share its states): for monic
k = s^m + a_{m−1} s^{m−1} + … + a_0, A has −a_{m−1..0} in its first column
and ones on the superdiagonal, C = e_1ᵀ, and the columns of B are the
numerator coefficients. scipy.signal.tf2ss gives the controllable form of
single-input systems only; this MISO form is its transpose.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .. import poly
from ..errors import DesignError

__all__ = ["JointSS", "joint_ss", "bank", "as_joint_ss"]


@dataclass(frozen=True, eq=False)
class JointSS:
    """One joint's controller: inputs (r, r', y, y'), output u; `T` None for analog.

    x' = A x + B w (analog) or x[k+1] = A x[k] + B w[k] (digital, period T), u = C x +
    D w, with w = (r, r', y, y') in rad, rad/s, rad, rad/s (m, m/s for a prismatic
    joint) and u in N m (N). Made by :func:`joint_ss`; the fields are not checked.

    Attributes
    ----------
    A : ndarray, shape (m, m)
        State matrix (observable canonical form when made by :func:`joint_ss`).
    B : ndarray, shape (m, 4)
        Input matrix, columns for r, r', y, y'.
    C : ndarray, shape (1, m)
        Output row.
    D : ndarray, shape (1, 4)
        Direct feedthrough of r, r', y, y' (the r' and y' columns carry an improper
        part such as a PD's Kd s).
    T : float or None
        Sampling period, s; None for an analog controller.
    name : str
        The label.
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray
    T: float | None = None
    name: str = ""

    @property
    def order(self) -> int:
        """The number of states m."""
        return self.A.shape[0]


def _split(p, k):
    """p/k = d1 s + d0 + rem/k with deg rem < deg k (p of degree ≤ deg k + 1)."""
    p, k = poly.trim(p), poly.trim(k)
    m = k.size - 1
    if p.size - 1 > m + 1:
        raise DesignError(f"controller numerator of degree {p.size - 1} exceeds deg k + 1 = {m + 1}")
    if p.size - 1 >= m:
        quo, rem = np.polydiv(p, k)
    else:
        quo, rem = np.zeros(1), p
    quo = poly.pad(quo, 2)
    rem = poly.pad(poly.trim(rem) if np.any(rem) else np.zeros(1), max(m, 1))[-max(m, 1):]
    return quo[0], quo[1], rem


def joint_ss(h, q, k, T: float | None = None, name: str = "") -> JointSS:
    """State-space form of u = (q r − h y)/k; `T` marks a z-domain controller.

    q/k and h/k are split into d1 s + d0 + rem/k; d0 and d1 go to D (d1 on r' and y'),
    rem/k to the observable canonical form of the module docstring, k made monic.

    Parameters
    ----------
    h, q : array_like
        h and q, highest power first, in s (degree at most deg k + 1) or in z
        (degree at most deg k).
    k : array_like
        k, highest power first (leading zeros are stripped); not the zero polynomial
        (not checked).
    T : float, optional
        Sampling period, s, of a controller in z; None: analog.
    name : str
        The label.

    Returns
    -------
    JointSS
        Of order deg k.

    Raises
    ------
    DesignError
        deg h or deg q > deg k + 1, or a controller in z (`T` given) with deg h or
        deg q > deg k.

    References
    ----------
    Bisso (1999), (3.3), (B.3).
    """
    k = poly.trim(np.asarray(k, float))
    lead = k[0]
    h, q, k = np.asarray(h, float) / lead, np.asarray(q, float) / lead, k / lead
    m = k.size - 1
    dq1, dq0, rq = _split(q, k)
    dh1, dh0, rh = _split(h, k)
    if T is not None and (dq1 != 0 or dh1 != 0):
        raise DesignError("a digital controller must be proper (deg h, deg q <= deg k)")
    A = np.zeros((m, m))
    if m:
        A[:, 0] = -k[1:]
        A[:-1, 1:] = np.eye(m - 1)
    B = np.zeros((m, 4))
    if m:
        B[:, 0] = rq[-m:]
        B[:, 2] = -rh[-m:]
    C = np.zeros((1, m))
    if m:
        C[0, 0] = 1.0
    D = np.array([[dq0, dq1, -dh0, -dh1]])
    return JointSS(A=A, B=B, C=C, D=D, T=T, name=name)


def bank(joints) -> tuple:
    """The controllers of n joints as one block-diagonal bank for the engine:
    A (m, m), Bc (m, 4), Cc (m,), Dc (n, 4) and state offsets off (n + 1,); joint i
    owns states off[i]:off[i+1] and reads its own (r_i, r'_i, y_i, y'_i). Also the
    common period T (None for analog).

    Parameters
    ----------
    joints : iterable of JointSS
        One per joint, all analog or all digital with one period.

    Returns
    -------
    A : ndarray, shape (m, m)
        Block-diagonal state matrix, m the total number of states.
    Bc : ndarray, shape (m, 4)
        The joints' B stacked.
    Cc : ndarray, shape (m,)
        The joints' C rows one after the other: u_i = Cc[s] x[s] + Dc[i] w_i with
        s = off[i]:off[i+1].
    Dc : ndarray, shape (n, 4)
        The joints' D rows.
    off : ndarray of int64, shape (n + 1,)
        State offsets.
    T : float or None
        The common period, s; None for analog.

    Raises
    ------
    DesignError
        Analog and digital controllers mixed, or two periods.
    """
    joints = list(joints)
    n = len(joints)
    Ts = {j.T for j in joints}
    if len(Ts) != 1:
        raise DesignError("all joint controllers must be analog, or digital with one period T")
    off = np.zeros(n + 1, dtype=np.int64)
    off[1:] = np.cumsum([j.order for j in joints])
    m = int(off[-1])
    A, Bc, Cc, Dc = np.zeros((m, m)), np.zeros((m, 4)), np.zeros(m), np.zeros((n, 4))
    for i, j in enumerate(joints):
        s = slice(off[i], off[i + 1])
        A[s, s] = j.A
        Bc[s] = j.B
        Cc[s] = j.C[0]
        Dc[i] = j.D[0]
    return A, Bc, Cc, Dc, off, Ts.pop()


def as_joint_ss(c) -> JointSS:
    """A joint controller as JointSS: anything with polynomials h, q, k (analog, or digital
    with a period T), a JointSS itself (it has A, B, C, D), or None (a locked joint).

    Parameters
    ----------
    c : object
        A :class:`~twodof.design.PolynomialController`, a
        :class:`~twodof.control.kinds.base.DigitalController`, anything else with
        h, q, k (and T, s, when digital), anything with A, B, C, D (returned as it
        is), or None: no controller (zero torque), as the engine gives a locked joint.

    Returns
    -------
    JointSS
        For None a system with no states and zero output, named "none".

    Raises
    ------
    DesignError
        `c` has neither h, q, k nor A, B, C, D, or :func:`joint_ss` refuses its
        polynomials.
    """
    if c is None:
        return JointSS(A=np.zeros((0, 0)), B=np.zeros((0, 4)), C=np.zeros((1, 0)),
                       D=np.zeros((1, 4)), T=None, name="none")
    if all(hasattr(c, f) for f in ("A", "B", "C", "D")):
        return c
    if not all(hasattr(c, f) for f in ("h", "q", "k")):
        raise DesignError(f"a joint controller needs polynomials h, q, k or a state-space form, "
                          f"got {type(c).__name__}")
    return joint_ss(c.h, c.q, c.k, T=getattr(c, "T", None), name=getattr(c, "name", ""))
