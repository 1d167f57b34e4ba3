"""Analog PD and PID baselines, sec. 3.7.1, 4.3.2, Table 4.8, 5.3.3.

Both are 1DOF controllers: in the 2DOF structure (3.3) they have q = h
(error feedback), so the loop analysis of :mod:`twodof.analysis` applies
unchanged. The ideal PD Kp + Kd s is improper (deg h > deg k); the PID with
a filtered derivative (B.5) is proper.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

import numpy as np

from .design import PolynomialController
from .errors import DesignError

__all__ = ["PD", "PID", "pd_from_bandwidth"]


def _gain(v, name, allow_zero=True) -> float:
    try:
        g = float(v)
    except (TypeError, ValueError) as e:
        raise DesignError(f"{name} must be a number, got {v!r}") from e
    if not math.isfinite(g) or g < 0 or (g == 0 and not allow_zero):
        raise DesignError(f"{name} must be finite and {'>=' if allow_zero else '>'} 0, got {v!r}")
    return g


@dataclass(frozen=True, eq=False)
class PD(PolynomialController):
    """u = (Kp + Kd s) e: h = q = Kd s + Kp, k = 1.  Kp in N m/rad, Kd in N m s/rad.

    Parameters
    ----------
    Kp : float
        Proportional gain, N m/rad (N/m for a prismatic joint), > 0.
    Kd : float
        Derivative gain, N m s/rad, ≥ 0.
    name : str
        The label in tables and plots.

    Raises
    ------
    DesignError
        A gain that is not a finite number (Kp > 0, Kd ≥ 0).

    References
    ----------
    Bisso (1999), sec. 3.7.1, 4.3.2.

    Examples
    --------
    >>> from twodof.pid import PD
    >>> pd = PD(900.0, 60.0)           # sec. 3.7.1: w_PD = 30, Kp = w², Kd = 2w
    >>> pd.h, pd.k
    (array([ 60., 900.]), array([1.]))
    """

    Kp: float = 0.0
    Kd: float = 0.0

    kind: ClassVar[str] = "pd"

    def __init__(self, Kp: float, Kd: float, name: str = "PD"):
        Kp, Kd = _gain(Kp, "Kp", False), _gain(Kd, "Kd")
        object.__setattr__(self, "Kp", Kp)
        object.__setattr__(self, "Kd", Kd)
        super().__init__(h=[Kd, Kp], q=[Kd, Kp], k=[1.0], name=name)


@dataclass(frozen=True, eq=False)
class PID(PolynomialController):
    """u = (Kp + Ki/s + Kd s) e, or with a derivative filter (B.5) when N is given:

    Kp (1 + 1/(Ti s) + Td s / (1 + Td s/N)), Ti = Kp/Ki, Td = Kd/Kp.
    Ideal: h = q = Kd s² + Kp s + Ki, k = s.

    Parameters
    ----------
    Kp : float
        Proportional gain, N m/rad, > 0.
    Ki : float
        Integral gain, N m/(rad s), ≥ 0.
    Kd : float
        Derivative gain, N m s/rad, ≥ 0.
    N : float, optional
        Derivative filter ratio of (B.5), > 0; None: the ideal PID.
    name : str
        The label in tables and plots.

    Raises
    ------
    DesignError
        A gain that is not a finite number in its range.

    References
    ----------
    Bisso (1999), sec. 3.7.1, (B.5); Åström and Hägglund (1995) for the filtered derivative.
    """

    Kp: float = 0.0
    Ki: float = 0.0
    Kd: float = 0.0
    N: float | None = None

    kind: ClassVar[str] = "pid"

    def __init__(self, Kp: float, Ki: float, Kd: float, N: float | None = None, name: str = "PID"):
        Kp, Ki, Kd = _gain(Kp, "Kp", False), _gain(Ki, "Ki"), _gain(Kd, "Kd")
        for f, v in (("Kp", Kp), ("Ki", Ki), ("Kd", Kd), ("N", N)):
            object.__setattr__(self, f, v)
        if N is None:
            h = [Kd, Kp, Ki]
            k = [1.0, 0.0]
        else:
            N = _gain(N, "N", False)
            object.__setattr__(self, "N", N)
            tf = Kd / Kp / N  # derivative filter time constant Td/N, s
            # Kp + Ki/s + Kd s/(1 + tf s) over the common denominator s (1 + tf s)
            h = np.polyadd(np.polyadd(np.polymul([Kp], [tf, 1.0, 0.0]),
                                      np.polymul([Ki], [tf, 1.0])), [Kd, 0.0, 0.0])
            k = [tf, 1.0, 0.0]
        super().__init__(h=h, q=h, k=k, name=name)


def pd_from_bandwidth(w: float, name: str = "PD") -> PD:
    """Critically damped PD on a double integrator: Kp = w², Kd = 2w (3.7.1, 5.3.3).

    Parameters
    ----------
    w : float
        The double root's magnitude, rad/s, > 0.
    name : str
        The label.

    Returns
    -------
    PD

    Raises
    ------
    DesignError
        w is not a finite number > 0.
    """
    w = _gain(w, "w", False)
    return PD(w * w, 2 * w, name=name)


def baseline_gains(H_bar: float, G_bar: float, wc: float) -> tuple:
    """(Kp, Ki, Kd) of the PD/PID baselines twodof sets beside a 2DOF design of
    closed-loop bandwidth wc (rad/s) on the joint model H̄ s² + Ḡ: Kd = 2 H̄ wc,
    Kp = H̄ wc² − Ḡ (floored at 0.1 H̄ wc²), Ki = Kp wc/10 (the PID; the PD takes Kp, Kd).

    Parameters
    ----------
    H_bar : float
        H̄ of the joint model (2.8), kg m² (kg for a prismatic joint).
    G_bar : float
        Ḡ of the joint model, N m/rad.
    wc : float
        The closed-loop bandwidth, rad/s.

    Returns
    -------
    Kp, Ki, Kd : float
        N m/rad, N m/(rad s), N m s/rad.
    """
    Kd = 2.0 * H_bar * wc
    Kp = max(H_bar * wc * wc - G_bar, 0.1 * H_bar * wc * wc)
    return Kp, Kp * wc / 10.0, Kd
