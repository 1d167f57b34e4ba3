"""Digital controllers that run: one ``step`` per sample, explicit state.

- :class:`Digital2DOF`: the 2DOF difference equations (B.3), structure of
  figs. B.2/B.3: w = (q/k) r, x = (h/k) y, u = w − x; or, with
  ``form="direct"``, k(z) u = q(z) r − h(z) y. Why two forms: in (B.3) both
  filters carry the integrator of k, so in regulation at a nonzero set-point
  w and x ramp without bound while u = w − x stays put (appendix C's code
  does this; after ~1e7 samples the ramps have eaten about 7 digits of the
  difference). The direct form has only bounded states. Both give the same
  transfer functions.
- :class:`DigitalPD` (B.4) and :class:`DigitalPID` (B.5)–(B.8).
- :class:`RampFilter`: the set-point rate limiter of appendix C.

Coefficients are an immutable :class:`Coefficients` snapshot held by
reference; ``set_coefficients`` swaps the reference, and ``step`` reads it
once, so a change from another thread is seen whole or not at all. State is
plain preallocated arrays (no allocation per step). Saturation to ±umax with
anti-windup: the recursion remembers the applied (saturated) torque.
``reset(y0, r0, u0)`` puts the state where a controller that had run with
constant inputs (r0, y0) and output u0 would be, so a switch between
controllers is bumpless.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..discrete import pd_b4, pid_b6
from ..errors import DesignError

__all__ = ["Coefficients", "Digital2DOF", "DigitalPD", "DigitalPID", "RampFilter"]


@dataclass(frozen=True, eq=False)
class Coefficients:
    """h(z), q(z), k(z) of (B.2), highest power first, all of length m + 1.

    Build it with :meth:`Coefficients.of`, which pads and checks; the constructor
    itself checks nothing.

    Attributes
    ----------
    h, q, k : tuple of float
        The polynomials in z of k(z) u = q(z) r − h(z) y, highest power first, each
        m + 1 coefficients (h and q padded with leading zeros to the length of k).
    T : float
        Sampling period, s.

    References
    ----------
    Bisso (1999), (B.2)–(B.3).
    """

    h: tuple
    q: tuple
    k: tuple
    T: float

    @classmethod
    def of(cls, h, q, k, T) -> Coefficients:
        """Checked coefficients: h and q padded to the length of k.

        Parameters
        ----------
        h, q : array_like
            h(z) and q(z), highest power first, at most as many coefficients as `k`
            (a proper controller).
        k : array_like
            k(z), highest power first, with a nonzero leading coefficient; its
            length m + 1 sets the order m.
        T : float
            Sampling period, s.

        Returns
        -------
        Coefficients

        Raises
        ------
        DesignError
            A polynomial that is not finite, k(z) with a zero leading coefficient, or
            a `T` that is not a finite number > 0. (An h or q longer than k raises
            numpy's ValueError from the padding instead; a `T` that is not a number,
            a TypeError.)
        """
        k = np.asarray(k, float)
        m = k.size - 1
        pad = lambda p: np.concatenate([np.zeros(m + 1 - len(p)), np.asarray(p, float)])  # noqa: E731
        h, q = pad(h), pad(q)
        for name, p in (("h", h), ("q", q), ("k", k)):
            if p.size != m + 1 or not np.all(np.isfinite(p)):
                raise DesignError(f"digital controller: {name} must be {m + 1} finite numbers")
        if k[0] == 0:
            raise DesignError("digital controller: k(z) must have a nonzero leading coefficient")
        if not (math.isfinite(T) and T > 0):
            raise DesignError(f"digital controller: T must be > 0, got {T!r}")
        return cls(tuple(h.tolist()), tuple(q.tolist()), tuple(k.tolist()), float(T))

    @property
    def order(self) -> int:
        """The order m: the degree of k(z) (``len(k) - 1``)."""
        return len(self.k) - 1


def check_b4(c: Coefficients):
    """Check that `c` has the layout of the digital PD (B.4): order 1, k = [1, 0], q = h.

    Parameters
    ----------
    c : Coefficients
        The coefficients to check.

    Raises
    ------
    DesignError
        Another layout.

    References
    ----------
    Bisso (1999), (B.4).
    """
    if c.order != 1 or c.k != (1.0, 0.0) or c.h != c.q:
        raise DesignError("a (B.4) PD needs k = [1, 0] and h = q of two coefficients")


def check_b6(c: Coefficients):
    """Check that `c` has the layout of the digital PID (B.6): order 2,
    k = [1, −(1 + β), β] with 0 <= β < 1 (to 1e-12 relative), q = h.

    Parameters
    ----------
    c : Coefficients
        The coefficients to check.

    Raises
    ------
    DesignError
        Another layout.

    References
    ----------
    Bisso (1999), (B.6)–(B.8).
    """
    if c.order != 2 or c.k[0] != 1.0 or c.h != c.q:
        raise DesignError("a (B.6) PID needs k = [1, a4, a5] and h = q of three coefficients")
    if not (0.0 <= c.k[2] < 1.0 and abs(c.k[1] + 1.0 + c.k[2]) <= 1e-12 * (2 + abs(c.k[1]))):
        raise DesignError(f"(B.6) needs k = [1, -(1 + beta), beta] with 0 <= beta < 1, got "
                          f"k = {list(c.k)}")


def pid_gains(c: Coefficients) -> tuple:
    """(Kp, Ki, Kd, N) from (B.6) coefficients a1..a5 (B.7)–(B.8): with β = a5,
    a3 + β a2 = Kp (γ − β² − 2 β γ) and Kp = a1/(1 + γ) give γ = N β, then
    Ki = (a2 + (1 + β) Kp + 2 Kp γ)/T and Td = β N T/(1 − β), Kd = Kp Td.

    The inverse of :func:`twodof.discrete.pid_b6` (to rounding).

    Parameters
    ----------
    c : Coefficients
        (B.6) coefficients: h = [α1, α2, α3], k = [1, α4, α5] (:func:`check_b6`'s
        layout, not checked here), period T in s.

    Returns
    -------
    Kp, Ki, Kd, N : float
        Kp in N m/rad, Ki in N m/(rad s), Kd in N m s/rad, N dimensionless; β = 0
        (no derivative) gives Kd = 0 and N = inf.

    References
    ----------
    Bisso (1999), (B.5)–(B.8).
    """
    a1, a2, a3 = c.h
    beta, T = c.k[2], c.T
    s = a3 + beta * a2
    den = s - a1 + 2 * a1 * beta
    gamma = -(a1 * beta * beta + s) / den if den != 0 else 0.0
    Kp = a1 / (1 + gamma)
    Ki = (a2 + (1 + beta) * Kp + 2 * Kp * gamma) / T
    if beta == 0:
        return Kp, Ki, 0.0, math.inf
    N = gamma / beta
    Td = beta * N * T / (1 - beta)
    return Kp, Ki, Kp * Td, N


class _Base:
    """Shared state handling: histories (newest first) and the coefficient reference."""

    kind = "digital"

    def __init__(self, coeffs: Coefficients, umax: float = math.inf, name: str = ""):
        self._c = coeffs
        self.umax = float(umax)
        if not self.umax > 0:
            raise DesignError(f"umax must be > 0, got {umax!r}")
        self.name = name or self.kind
        m1 = coeffs.order + 1
        self._r = [0.0] * m1       # r(k), r(k-1), ...
        self._y = [0.0] * m1
        self._a = [0.0] * m1       # w (B.3) or u (direct)
        self._b = [0.0] * m1       # x (B.3)
        self.u = 0.0               #: last applied output

    @property
    def coefficients(self) -> Coefficients:
        return self._c

    @property
    def T(self) -> float:
        return self._c.T

    def check_coefficients(self, coeffs):
        """Raise unless `coeffs` can replace this controller's: Coefficients of the same
        order and period (and the layout of its difference equation)."""
        if not isinstance(coeffs, Coefficients):
            raise DesignError(f"coefficients must be a Coefficients, got "
                              f"{type(coeffs).__name__}")
        if coeffs.order != self._c.order:
            raise DesignError(f"new coefficients have order {coeffs.order}, the controller "
                              f"{self._c.order}: build a new controller instead")
        if coeffs.T != self._c.T:
            raise DesignError(f"new coefficients are for T = {coeffs.T} s, the controller runs "
                              f"at T = {self._c.T} s")

    def set_coefficients(self, coeffs: Coefficients):
        """Replace the polynomials or gains (checked first): one reference swap."""
        self.check_coefficients(coeffs)
        self._c = coeffs

    def _sat(self, u):
        return self.umax if u > self.umax else (-self.umax if u < -self.umax else u)

    def state(self) -> dict:
        """A copy of the explicit state."""
        return {"r": list(self._r), "y": list(self._y), "a": list(self._a), "b": list(self._b),
                "u": self.u}


class Digital2DOF(_Base):
    """The digital 2DOF controller (B.2)–(B.3), one ``step`` per sample T.

    Parameters
    ----------
    coeffs : Coefficients
        h(z), q(z), k(z) and T (:meth:`Coefficients.of`).
    umax : float
        Output limit |u| <= umax, N m (N for a prismatic joint); inf: none. The
        recursion remembers the saturated torque (anti-windup).
    name : str
        The label.
    form : {"B.3", "direct"}
        "B.3": the two filters w = (q/k) r, x = (h/k) y of figs. B.2/B.3 and
        u = w − x; "direct": k(z) u = q(z) r − h(z) y, whose states stay bounded in
        regulation at a nonzero set-point (the module docstring says why).

    Attributes
    ----------
    u : float
        The last applied (saturated) output, N m.
    form : str
        As given.

    Raises
    ------
    DesignError
        An unknown `form`, or a `umax` that is not > 0.

    References
    ----------
    Bisso (1999), (B.2)–(B.3), figs. B.2–B.3, appendix C (``Algo2DOF``).
    """

    kind = "2dof"

    def __init__(self, coeffs: Coefficients, umax: float = math.inf, name: str = "2DOF",
                 form: str = "B.3"):
        if form not in ("B.3", "direct"):
            raise DesignError(f"form must be 'B.3' or 'direct', got {form!r}")
        super().__init__(coeffs, umax, name)
        self.form = form

    def step(self, r: float, y: float, r_dot=None, y_dot=None) -> float:
        """u(k) from r(k), y(k) (speeds unused: the 2DOF law needs positions only).

        Parameters
        ----------
        r : float
            The reference r(k), rad (m for a prismatic joint).
        y : float
            The measured position y(k), rad (m).
        r_dot, y_dot : float, optional
            Speeds, rad/s (m/s); unused, taken so that every controller has one
            signature.

        Returns
        -------
        float
            u(k), N m (N), saturated to ±umax.
        """
        c = self._c                                     # one read: never a torn update
        h, q, k = c.h, c.q, c.k
        R, Y, A, B = self._r, self._y, self._a, self._b
        m = len(k) - 1
        for i in range(m, 0, -1):
            R[i] = R[i - 1]
            Y[i] = Y[i - 1]
            A[i] = A[i - 1]
            B[i] = B[i - 1]
        R[0] = r
        Y[0] = y
        if self.form == "B.3":
            w = q[0] * R[0]
            x = h[0] * Y[0]
            for i in range(1, m + 1):
                w += q[i] * R[i] - k[i] * A[i]
                x += h[i] * Y[i] - k[i] * B[i]
            w /= k[0]
            x /= k[0]
            u = w - x
            us = self._sat(u)
            A[0] = w + (us - u)                        # anti-windup: w absorbs the excess
            B[0] = x
        else:
            s = q[0] * R[0] - h[0] * Y[0]
            for i in range(1, m + 1):
                s += q[i] * R[i] - h[i] * Y[i] - k[i] * A[i]
            u = s / k[0]
            us = self._sat(u)
            A[0] = us                                  # anti-windup: remember what was applied
        self.u = us
        return us

    def reset(self, y0: float, r0: float | None = None, u0: float = 0.0):
        """State of a controller that ran with constant inputs (r0, y0) and gave u0.

        Direct form: past r = r0, y = y0, u = u0. (B.3): with k(1) = 0 a constant
        input drives w(p) = W0 + s p through k(z) w = q(z) r0, so
        s_w = −q(1) r0 / Σ_i i k_i (k_i the coefficient of delay i), likewise s_x for
        h, y0; the histories hold those ramps with w − x = u0 at the last sample.
        Without an integrator the filters have steady states and u0 cannot be chosen.

        Parameters
        ----------
        y0 : float
            The constant measured position, rad (m).
        r0 : float, optional
            The constant reference, rad (m); default `y0`.
        u0 : float
            The output to continue from, N m (N): the torque applied before the
            switch. In (B.3) form without an integrator in k it is not reached (see
            above); ``u`` is set to it either way.
        """
        r0 = y0 if r0 is None else r0
        c = self._c
        m = c.order
        k = np.asarray(c.k)
        self._r[:] = [float(r0)] * (m + 1)
        self._y[:] = [float(y0)] * (m + 1)
        if self.form == "direct":
            self._a[:] = [float(u0)] * (m + 1)
            self._b[:] = [0.0] * (m + 1)
        else:
            k1 = float(np.sum(k))
            qs, hs = float(np.sum(c.q)) * r0, float(np.sum(c.h)) * y0
            if abs(k1) > 1e-12 * np.max(np.abs(k)):
                self._a[:] = [qs / k1] * (m + 1)
                self._b[:] = [hs / k1] * (m + 1)
            else:
                jk = float(np.sum(np.arange(m + 1) * k))
                sw, sx = -qs / jk, -hs / jk
                # slot j holds the value at sample n - 1 - j (n: the next step)
                self._a[:] = [float(u0) - j * sw for j in range(m + 1)]
                self._b[:] = [-j * sx for j in range(m + 1)]
        self.u = float(u0)


class DigitalPD(_Base):
    """(B.4): u(k) = Kp e(k) + Kd (e(k) − e(k−1))/T, e = r − y.

    With ``derivative="measured"`` the derivative term is Kd (r' − y') from the
    measured speeds, as the XOberon PD of appendix C is called with them.

    A PD has no state that could hold a given torque, so a bumpless switch to it
    (``reset(y0, r0, u0)``) adds the difference u0 − u_PD as a bias that decays
    with time constant `bumpless_tau` (s): the standard bumpless transfer.

    Parameters
    ----------
    Kp : float
        Proportional gain, N m/rad (N/m for a prismatic joint).
    Kd : float
        Derivative gain, N m s/rad (N s/m).
    T : float
        Sampling period, s.
    umax : float
        Output limit |u| <= umax, N m (N); inf: none.
    name : str
        The label.
    derivative : {"difference", "measured"}
        Kd (e(k) − e(k−1))/T of (B.4), or Kd (r' − y') from the speeds given to
        :meth:`DigitalPD.step`.
    bumpless_tau : float
        Time constant of the bumpless-transfer bias, s, > 0.

    Attributes
    ----------
    u : float
        The last applied (saturated) output, N m.
    bias : float
        The bumpless-transfer bias still added, N m; decays by exp(−T/bumpless_tau)
        per step.
    derivative : str
        As given.

    Raises
    ------
    DesignError
        An unknown `derivative`, a `bumpless_tau` or `umax` that is not > 0, or a `T`
        that :func:`twodof.discrete.check_T` refuses.

    References
    ----------
    Bisso (1999), (B.4), appendix C.
    """

    kind = "pd"

    def __init__(self, Kp, Kd, T, umax=math.inf, name="PD", derivative="difference",
                 bumpless_tau=0.05):
        if derivative not in ("difference", "measured"):
            raise DesignError("derivative must be 'difference' (B.4) or 'measured'")
        if not bumpless_tau > 0:
            raise DesignError("bumpless_tau must be > 0 (s)")
        super().__init__(Coefficients.of(*pd_b4(Kp, Kd, T), T), umax, name)
        self.derivative = derivative
        self.bias = 0.0
        self._decay = math.exp(-T / bumpless_tau)

    @property
    def Kp(self) -> float:
        """Kp of the current coefficients (B.4): h = [Kp + Kd/T, −Kd/T]."""
        h = self._c.h
        return h[0] + h[1]

    @property
    def Kd(self) -> float:
        """Kd of the current coefficients (B.4), N m s/rad: −h[1] T."""
        return -self._c.h[1] * self._c.T

    def check_coefficients(self, coeffs):
        """(B.4) coefficients (k = [1, 0], h = q) of this period; the gains follow them.

        Parameters
        ----------
        coeffs : Coefficients
            The proposed replacement.

        Raises
        ------
        DesignError
            Not a Coefficients, another order or period, or not the (B.4) layout
            (:func:`check_b4`).
        """
        super().check_coefficients(coeffs)
        check_b4(coeffs)

    def set_gains(self, Kp, Kd):
        """Replace the gains: the (B.4) coefficients of `Kp`, `Kd` at this period, one
        reference swap (``set_coefficients``).

        Parameters
        ----------
        Kp : float
            Proportional gain, N m/rad (N/m).
        Kd : float
            Derivative gain, N m s/rad (N s/m).
        """
        self.set_coefficients(Coefficients.of(*pd_b4(Kp, Kd, self.T), self.T))

    def step(self, r, y, r_dot=None, y_dot=None) -> float:
        """u(k) of (B.4) from e(k) = r(k) − y(k), plus the decaying bumpless bias.

        Parameters
        ----------
        r : float
            The reference r(k), rad (m).
        y : float
            The measured position y(k), rad (m).
        r_dot, y_dot : float, optional
            Reference and measured speeds, rad/s (m/s); needed with
            ``derivative="measured"``, unused otherwise.

        Returns
        -------
        float
            u(k), N m (N), saturated to ±umax.

        Raises
        ------
        DesignError
            ``derivative="measured"`` and a speed is None.
        """
        c = self._c                                     # one read: never a torn update
        e = r - y
        if self.derivative == "measured":
            if r_dot is None or y_dot is None:
                raise DesignError("a PD with measured derivative needs r_dot and y_dot")
            h0, h1 = c.h
            u = (h0 + h1) * e - h1 * c.T * (r_dot - y_dot)
        else:
            # h = q = [Kp + Kd/T, -Kd/T], k = [1, 0]
            u = c.h[0] * e + c.h[1] * (self._r[0] - self._y[0])
        if self.bias:
            u += self.bias
            self.bias *= self._decay
        self._r[0], self._y[0] = r, y
        self.u = self._sat(u)
        return self.u

    def reset(self, y0, r0=None, u0=0.0, r_dot=0.0, y_dot=0.0):
        """Previous error = the current one (no derivative kick), and the bias u0 − u_PD
        (decaying with `bumpless_tau`) so that the first output is u0.

        The first :meth:`step` gives u0 when its inputs are (r0, y0) (and, with
        ``derivative="measured"``, the speeds given here).

        Parameters
        ----------
        y0 : float
            The measured position, rad (m).
        r0 : float, optional
            The reference, rad (m); default `y0`.
        u0 : float
            The output to continue from, N m (N).
        r_dot, y_dot : float
            Reference and measured speeds, rad/s (m/s), for ``derivative="measured"``.
        """
        r0 = y0 if r0 is None else r0
        self._r[0], self._y[0] = float(r0), float(y0)
        e = float(r0) - float(y0)
        u_pd = self.Kp * e + (self.Kd * (r_dot - y_dot) if self.derivative == "measured" else 0.0)
        self.bias = float(u0) - u_pd
        self.u = float(u0)


class DigitalPID(_Base):
    """(B.6)–(B.8): u(k) = −α4 u(k−1) − α5 u(k−2) + α1 e(k) + α2 e(k−1) + α3 e(k−2).

    The coefficients are :func:`twodof.discrete.pid_b6`'s;
    :meth:`DigitalPID.from_coefficients` builds one from stored coefficients instead.

    Parameters
    ----------
    Kp : float
        Proportional gain, N m/rad (N/m for a prismatic joint), > 0.
    Ki : float
        Integral gain, N m/(rad s), >= 0.
    Kd : float
        Derivative gain, N m s/rad, >= 0.
    N : float
        The derivative filter's N of (B.5), > 0.
    T : float
        Sampling period, s.
    umax : float
        Output limit |u| <= umax, N m (N); inf: none. The recursion remembers the
        saturated torque (anti-windup).
    name : str
        The label.

    Attributes
    ----------
    u : float
        The last applied (saturated) output, N m.

    Raises
    ------
    DesignError
        Kp <= 0, N <= 0, Ki < 0 or Kd < 0 (or a gain not finite), a `T` that
        :func:`twodof.discrete.check_T` refuses, or a `umax` that is not > 0.

    References
    ----------
    Bisso (1999), (B.5)–(B.8), appendix C (``AlgoPID``); Chen (1993).
    """

    kind = "pid"

    def __init__(self, Kp, Ki, Kd, N, T, umax=math.inf, name="PID"):
        super().__init__(Coefficients.of(*pid_b6(Kp, Ki, Kd, N, T), T), umax, name)

    @classmethod
    def from_coefficients(cls, coeffs: Coefficients, umax=math.inf, name="PID") -> DigitalPID:
        """A PID known by its (B.6) coefficients (e.g. read from a file).

        Parameters
        ----------
        coeffs : Coefficients
            h = q = [α1, α2, α3], k = [1, α4, α5] and T (s).
        umax : float
            Output limit, N m (N); inf: none.
        name : str
            The label.

        Returns
        -------
        DigitalPID

        Raises
        ------
        DesignError
            Coefficients without the (B.6) layout (:func:`check_b6`), or a `umax` that
            is not > 0.
        """
        check_b6(coeffs)
        obj = cls.__new__(cls)
        _Base.__init__(obj, coeffs, umax, name)
        return obj

    @property
    def gains(self) -> tuple:
        """(Kp, Ki, Kd, N) of the current coefficients, (B.6)–(B.8) solved for them."""
        return pid_gains(self._c)

    def check_coefficients(self, coeffs):
        """(B.6) coefficients of this period; the gains follow them.

        Parameters
        ----------
        coeffs : Coefficients
            The proposed replacement.

        Raises
        ------
        DesignError
            Not a Coefficients, another order or period, or not the (B.6) layout
            (:func:`check_b6`).
        """
        super().check_coefficients(coeffs)
        check_b6(coeffs)

    def set_gains(self, Kp, Ki, Kd, N=None):
        """Replace the gains: the (B.6) coefficients of the new gains at this period,
        one reference swap (``set_coefficients``).

        Parameters
        ----------
        Kp : float
            Proportional gain, N m/rad, > 0.
        Ki : float
            Integral gain, N m/(rad s).
        Kd : float
            Derivative gain, N m s/rad.
        N : float, optional
            The derivative filter's N, > 0; default the current one (:attr:`gains`).

        Raises
        ------
        DesignError
            Kp <= 0 or N <= 0, or coefficients without the (B.6) layout (Kd < 0, say).
        """
        N = self.gains[3] if N is None else N
        self.set_coefficients(Coefficients.of(*pid_b6(Kp, Ki, Kd, N, self.T), self.T))

    def step(self, r, y, r_dot=None, y_dot=None) -> float:
        """u(k) of (B.6) from e(k) = r(k) − y(k).

        Parameters
        ----------
        r : float
            The reference r(k), rad (m).
        y : float
            The measured position y(k), rad (m).
        r_dot, y_dot : float, optional
            Speeds, rad/s (m/s); unused.

        Returns
        -------
        float
            u(k), N m (N), saturated to ±umax.
        """
        c = self._c
        E, U = self._r, self._a                         # e history, u history
        E[2], E[1], E[0] = E[1], E[0], r - y
        a1, a2, a3 = c.h
        a4, a5 = c.k[1], c.k[2]
        u = -a4 * U[0] - a5 * U[1] + a1 * E[0] + a2 * E[1] + a3 * E[2]
        us = self._sat(u)
        U[1], U[0] = U[0], us                           # anti-windup: applied torque
        self.u = us
        return us

    def reset(self, y0, r0=None, u0=0.0):
        """Past errors = the current one, past outputs = u0.

        Appendix C's ``InitPID`` also sets the past outputs to the torque applied
        before, but zeroes the past errors. With the inputs unchanged the first
        :meth:`step` gives u0 + T Ki (1 − β) e0, the integral's increment alone.

        Parameters
        ----------
        y0 : float
            The measured position, rad (m).
        r0 : float, optional
            The reference, rad (m); default `y0`.
        u0 : float
            The output to continue from, N m (N).
        """
        r0 = y0 if r0 is None else r0
        e0 = float(r0) - float(y0)
        self._r[:] = [e0, e0, e0]
        self._a[:] = [float(u0), float(u0), 0.0]
        self.u = float(u0)


@dataclass
class RampFilter:
    """Set-point rate limiter (appendix C's ``RF.RampFilter``): the filtered set-point
    moves towards the requested one by at most `rate` (rad/s or m/s) per second.

    Calling it with the requested set-point (rad or m) advances one sample T and returns
    the filtered one.

    Attributes
    ----------
    rate : float
        The largest speed of the filtered set-point, rad/s (m/s), > 0.
    T : float
        Sampling period, s, > 0.
    value : float
        The filtered set-point now, rad (m).

    Raises
    ------
    DesignError
        `rate` or `T` not > 0.

    References
    ----------
    Bisso (1999), appendix C (``Algo2DOF`` filters the set-point with it).
    """

    rate: float
    T: float
    value: float = 0.0

    def __post_init__(self):
        if not (self.rate > 0 and self.T > 0):
            raise DesignError("RampFilter needs rate > 0 and T > 0")

    def reset(self, value: float):
        """Put the filtered set-point at `value` (rad or m), e.g. the current position.

        Parameters
        ----------
        value : float
            The new filtered set-point, rad (m).
        """
        self.value = float(value)

    def __call__(self, target: float) -> float:
        d = self.rate * self.T
        self.value += min(max(target - self.value, -d), d)
        return self.value
