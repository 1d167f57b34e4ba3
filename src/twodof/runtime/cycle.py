"""The controllers of a loop as one compiled bank (:mod:`twodof.control.kernels`).

:func:`pack` copies each joint's controller — coefficients and state — into the
bank's rows; the loop steps the bank in compiled code and, when it ends, writes the
states back (:func:`unpack`), so the controller objects are where they would be had
their ``step`` run. A switch or a coefficient change between two samples re-packs
one row. A controller class the bank does not know (anything with ``step``,
``reset`` and ``T``) keeps its row of kind PYTHON and is stepped in Python.

The bank knows :class:`twodof.control.digital.Digital2DOF` ((B.3) or the direct form),
:class:`twodof.control.digital.DigitalPD` (B.4) and
:class:`twodof.control.digital.DigitalPID` (B.6), and a subclass of one of them whose
``step`` is its base's.
"""

from __future__ import annotations

import math

import numpy as np

from ..control import kernels as KN
from ..control.digital import Digital2DOF, DigitalPD, DigitalPID

__all__ = ["Bank", "pack", "load_row", "store_row", "unpack", "row_kind"]


def row_kind(c) -> int:
    """The bank's kind code for a controller (PYTHON for a class it does not know, or a
    subclass that steps differently).

    Parameters
    ----------
    c : controller or None
        A joint's digital controller; None for a joint without one.

    Returns
    -------
    int
        A kind code of :mod:`twodof.control.kernels`: NONE (no controller), B3 or
        DIRECT (a Digital2DOF of form "B.3" or "direct"), PD or PD_MEASURED (a DigitalPD
        with the derivative by difference or measured), PID, or PYTHON.
    """
    if c is None:
        return KN.NONE
    step = type(c).step
    if step is Digital2DOF.step:
        return KN.B3 if c.form == "B.3" else KN.DIRECT
    if step is DigitalPD.step:
        return KN.PD_MEASURED if c.derivative == "measured" else KN.PD
    if step is DigitalPID.step:
        return KN.PID
    return KN.PYTHON


class Bank:
    """The arrays of :func:`twodof.control.kernels.step_bank`, preallocated once.

    One row per joint; made empty here (every row of kind NONE) and filled by
    :func:`load_row`.

    Parameters
    ----------
    n : int
        Joints (rows).
    width : int
        Columns of the coefficient and history arrays: at least the largest m + 1 of
        the controllers it is to hold (m a controller's order).
    T : float
        The controllers' sampling period, s.

    Attributes
    ----------
    kind : ndarray of int64, shape (n,)
        Each row's kind code (:func:`row_kind`).
    order : ndarray of int64, shape (n,)
        Each row's order m.
    H, Q, K : ndarray, shape (n, width)
        The coefficients of h(z), q(z), k(z) of (B.2), highest power first (the
        coefficient of the newest sample first), padded with zeros; a PD's (B.4) and a
        PID's (B.6) in the same layout.
    R, Y, A, B : ndarray, shape (n, width)
        The histories, newest first: r and y in R and Y (rad or m; a PID keeps its
        errors e = r − y in R), w and x of (B.3) in A and B (N m or N; the direct form
        and the PID keep u in A).
    bias : ndarray, shape (n,)
        A PD's bumpless bias, N m (N).
    decay : ndarray, shape (n,)
        The factor by which that bias decays per sample.
    umax : ndarray, shape (n,)
        Each controller's saturation, N m (N); inf: none.
    T : float
        The sampling period, s.
    """

    def __init__(self, n: int, width: int, T: float):
        self.kind = np.zeros(n, np.int64)
        self.order = np.zeros(n, np.int64)
        self.H, self.Q, self.K = (np.zeros((n, width)) for _ in range(3))
        self.R, self.Y, self.A, self.B = (np.zeros((n, width)) for _ in range(4))
        self.bias = np.zeros(n)
        self.decay = np.ones(n)
        self.umax = np.full(n, math.inf)
        self.T = float(T)

    def arrays(self) -> tuple:
        """The bank as :func:`twodof.control.kernels.step_bank` takes it.

        Returns
        -------
        tuple
            ``(kind, order, H, Q, K, R, Y, A, B, bias, decay, umax, T)``: the bank's own
            arrays (not copies), so that compiled steps update the bank.
        """
        return (self.kind, self.order, self.H, self.Q, self.K, self.R, self.Y, self.A,
                self.B, self.bias, self.decay, self.umax, self.T)


def _width(controllers) -> int:
    w = 3                                   # a PID's (B.6) histories hold three values
    for c in controllers:
        co = getattr(c, "coefficients", None)
        if co is not None:
            w = max(w, co.order + 1)
    return w


def load_row(bank: Bank, j: int, c):
    """Joint j's row from controller c: its kind, coefficients and state.

    The row is cleared first; a row of kind NONE or PYTHON keeps nothing else.

    Parameters
    ----------
    bank : Bank
        The bank.
    j : int
        The joint, 0-based.
    c : controller or None
        The joint's controller (None: no command).

    Raises
    ------
    ValueError
        The controller's order + 1 is more than the bank's width (pack a new bank);
        a plain ValueError, not a twodof error (the loop widens the bank before).
    """
    kd = row_kind(c)
    bank.kind[j] = kd
    for a in (bank.H, bank.Q, bank.K, bank.R, bank.Y, bank.A, bank.B):
        a[j] = 0.0
    bank.bias[j], bank.decay[j], bank.umax[j], bank.order[j] = 0.0, 1.0, math.inf, 0
    if kd in (KN.NONE, KN.PYTHON):
        return
    co = c.coefficients
    m = co.order
    if co.order + 1 > bank.H.shape[1]:
        raise ValueError("the bank is narrower than this controller: pack again")
    bank.order[j] = m
    bank.H[j, :m + 1], bank.Q[j, :m + 1], bank.K[j, :m + 1] = co.h, co.q, co.k
    bank.umax[j] = c.umax
    st = c.state()
    for a, key in ((bank.R, "r"), (bank.Y, "y"), (bank.A, "a"), (bank.B, "b")):
        a[j, :len(st[key])] = st[key]
    if kd in (KN.PD, KN.PD_MEASURED):
        bank.bias[j], bank.decay[j] = c.bias, c._decay


def store_row(bank: Bank, j: int, c):
    """Controller c's state from joint j's row (what its own steps would have left).

    Nothing for a row of kind NONE or PYTHON (a controller stepped in Python keeps its
    own state).

    Parameters
    ----------
    bank : Bank
        The bank.
    j : int
        The joint, 0-based.
    c : controller
        The controller the row was loaded from: its histories (and a PD's bias) are
        written in place.
    """
    kd = int(bank.kind[j])
    if kd in (KN.NONE, KN.PYTHON):
        return
    m1 = len(c._r)
    c._r[:] = bank.R[j, :m1].tolist()
    c._y[:] = bank.Y[j, :m1].tolist()
    c._a[:] = bank.A[j, :m1].tolist()
    c._b[:] = bank.B[j, :m1].tolist()
    if kd in (KN.PD, KN.PD_MEASURED):
        c.bias = float(bank.bias[j])


def pack(controllers, T: float, width: int | None = None) -> Bank:
    """A bank holding every joint's controller (None: no command).

    Parameters
    ----------
    controllers : sequence
        Per joint a digital controller, or None.
    T : float
        Their sampling period, s.
    width : int, optional
        Columns of the bank; default the largest order + 1 of the controllers, at
        least 3 (a PID's (B.6) histories).

    Returns
    -------
    Bank

    Raises
    ------
    ValueError
        A `width` narrower than a controller needs (see :func:`load_row`).
    """
    w = _width(controllers) if width is None else width
    bank = Bank(len(controllers), w, T)
    for j, c in enumerate(controllers):
        load_row(bank, j, c)
    return bank


def unpack(bank: Bank, controllers, u_last):
    """Write the bank's states back into the controllers; `u_last` sets their last
    applied output.

    Rows of kind NONE or PYTHON are left out.

    Parameters
    ----------
    bank : Bank
        The bank the controllers were packed into.
    controllers : sequence
        The same controllers, per joint (None: no controller).
    u_last : array_like, shape (n,)
        The torques applied last, N m (N): each controller's ``u``.
    """
    for j, c in enumerate(controllers):
        if c is not None and bank.kind[j] not in (KN.NONE, KN.PYTHON):
            store_row(bank, j, c)
            c.u = float(u_last[j])
