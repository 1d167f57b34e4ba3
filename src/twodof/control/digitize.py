"""A controller made digital, and made to run: :func:`discretize` by a method of Table
B.1 as its kind defines it (appendix B), and :func:`from_digital`, the running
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
    """
    if obj is not None and hasattr(obj, "h") and hasattr(obj, "k"):
        return kinds.of(obj).discretize(obj, T, method, prewarp)
    return discretize_tf(obj, T, method, prewarp)


def from_digital(dc: DigitalController, umax: float | None = None, form: str = "B.3"):
    """The running controller for a digital controller, as its kind defines it:
    Digital2DOF for 2dof and polynomial (form (B.3) or "direct"), DigitalPD (B.4),
    DigitalPID (B.6). `umax` (N m) defaults to the controller's own limit, if any."""
    if umax is None:
        umax = math.inf if dc.umax is None else dc.umax
    return kinds.get(dc.kind).runner(dc, umax, form)


def digital_pd(Kp: float, Kd: float, T: float, name: str = "PD") -> DigitalController:
    """The digital PD (B.4), u(k) = Kp e(k) + Kd (e(k) − e(k−1))/T: the backward
    difference of Kp + Kd s (Kp N m/rad, Kd N m s/rad, T s)."""
    h, q, k = pd_b4(Kp, Kd, T)
    return DigitalController(h=h, q=q, k=k, T=T, method="backward", name=name, kind="pd")


def digital_pid(Kp: float, Ki: float, Kd: float, N: float, T: float,
                name: str = "PID") -> DigitalController:
    """The digital PID (B.6)–(B.8) of the PID with filtered derivative (B.5) (see
    :func:`twodof.discrete.pid_b6`)."""
    h, q, k = pid_b6(Kp, Ki, Kd, N, T)
    return DigitalController(h=h, q=q, k=k, T=T, method="B.6", name=name, kind="pid")
