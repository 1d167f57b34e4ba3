"""A controller made digital, and made to run: :func:`~twodof.control.digitize.discretize` by a method of Table
B.1 as its kind defines it (appendix B), and :func:`~twodof.control.digitize.from_digital`, the running
controller of a digital one. Both ask the kind registry (:mod:`twodof.control.kinds`),
so they live above it; :mod:`twodof.discrete` holds the Table B.1 mathematics they use.
"""

from __future__ import annotations

import math

from ..discrete import discretize_tf, pd_b4, pid_b6
from . import kinds
from .kinds import DigitalController

__all__ = ["discretize", "from_digital", "digital_pd", "digital_pid", "DigitalController"]


def discretize(obj, T, method: str = "tustin", prewarp: float | None = None):
    """Digital equivalent of a controller or transfer function (Table B.1).

    A controller (2DOF, PD, PID, polynomial) gives the
    :class:`~twodof.control.kinds.DigitalController` its kind defines: h(z), q(z), k(z) of
    (B.2) with one common denominator. A PD by backward differences is (B.4), kind
    "pd"; by any other method its digital form is not (B.4) and it is kind
    "polynomial" (run by the general difference equation), as is a PID by any method
    of Table B.1 (its (B.6) form is method "B.6"). A TransferFunction or a (num, den)
    pair gives a :class:`~twodof.discrete.DiscreteTF`. T in s, prewarp in rad/s.

    Parameters
    ----------
    obj : controller, TransferFunction or (num, den)
        What to discretize.
    T : float
        Sampling period, s, > 0.
    method : {"tustin", "impulse", "zoh", "forward", "backward", "matched"}
        The transformation of Table B.1.
    prewarp : float, optional
        Tustin's prewarping frequency, rad/s.

    Returns
    -------
    DigitalController or DiscreteTF

    Raises
    ------
    DesignError
        An unknown method, T not a finite number > 0, or a 2DOF whose sampled-data loop is
        unstable at that T.

    References
    ----------
    Bisso (1999), appendix B, Table B.1, (B.2)–(B.8).

    Examples
    --------
    >>> import twodof
    >>> dc = twodof.discretize(twodof.lqr_2dof([1], [4.2358756, 0, 0], 1e11, 1e4), T=0.001)
    >>> [round(float(v), 4) for v in dc.k]               # Table 4.7, joint 1
    [4.1753, -8.0, 3.8247]
    """
    if obj is not None and hasattr(obj, "h") and hasattr(obj, "k"):
        return kinds.of(obj).discretize(obj, T, method, prewarp)
    return discretize_tf(obj, T, method, prewarp)


def from_digital(dc: DigitalController, umax: float | None = None, form: str = "B.3"):
    """The running controller for a digital controller, as its kind defines it:
    Digital2DOF for 2dof and polynomial (form (B.3) or "direct"), DigitalPD (B.4),
    DigitalPID (B.6). `umax` (N m) defaults to the controller's own limit, if any.

    Parameters
    ----------
    dc : DigitalController
        The digital controller.
    umax : float, optional
        Saturation |u| ≤ umax, N m (N).
    form : {"B.3", "direct"}
        The 2DOF's difference equations: (B.3), or k u = q r − h y.

    Returns
    -------
    Digital2DOF, DigitalPD or DigitalPID
        With ``step(r, y, r_dot, y_dot)`` and ``reset(y0, r0, u0)``.
    """
    if umax is None:
        umax = math.inf if dc.umax is None else dc.umax
    return kinds.get(dc.kind).runner(dc, umax, form)


def digital_pd(Kp: float, Kd: float, T: float, name: str = "PD") -> DigitalController:
    """The digital PD (B.4), u(k) = Kp e(k) + Kd (e(k) − e(k−1))/T: the backward
    difference of Kp + Kd s (Kp N m/rad, Kd N m s/rad, T s).

    Parameters
    ----------
    Kp : float
        N m/rad.
    Kd : float
        N m s/rad.
    T : float
        Sampling period, s.
    name : str
        The label.

    Returns
    -------
    DigitalController
        Kind "pd", method "backward".
    """
    h, q, k = pd_b4(Kp, Kd, T)
    return DigitalController(h=h, q=q, k=k, T=T, method="backward", name=name, kind="pd")


def digital_pid(Kp: float, Ki: float, Kd: float, N: float, T: float,
                name: str = "PID") -> DigitalController:
    """The digital PID (B.6)–(B.8) of the PID with filtered derivative (B.5) (see
    :func:`twodof.discrete.pid_b6`).

    Parameters
    ----------
    Kp : float
        N m/rad.
    Ki : float
        N m/(rad s).
    Kd : float
        N m s/rad.
    N : float
        Derivative filter ratio of (B.5).
    T : float
        Sampling period, s.
    name : str
        The label.

    Returns
    -------
    DigitalController
        Kind "pid", method "B.6".
    """
    h, q, k = pid_b6(Kp, Ki, Kd, N, T)
    return DigitalController(h=h, q=q, k=k, T=T, method="B.6", name=name, kind="pid")
