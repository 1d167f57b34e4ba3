"""A small immutable SISO transfer function N(s)/D(s) for loop analysis.

Only what the analysis needs: evaluation on the imaginary axis, poles and
zeros, products, and conversion to python-control and scipy.signal for users
who already work with them.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import poly

__all__ = ["TransferFunction"]


@dataclass(frozen=True, eq=False)
class TransferFunction:
    """N(s)/D(s), coefficients highest power first. Time unit s, ω in rad/s.

    Parameters
    ----------
    num, den : array_like
        N(s) and D(s).
    name : str
        A label ("T", "S", ...).

    Examples
    --------
    >>> from twodof.tf import TransferFunction
    >>> G = TransferFunction([1.0], [1.0, 1.0])
    >>> round(float(abs(G.freqresp([1.0])[0])), 6)   # |1/(j + 1)| = 1/sqrt(2)
    0.707107
    """

    num: np.ndarray
    den: np.ndarray
    name: str = ""

    def __post_init__(self):
        num = poly.trim(np.asarray(self.num, dtype=float))
        den = poly.as_poly(self.den, f"{self.name or 'transfer function'} denominator")
        num.setflags(write=False)
        den.setflags(write=False)
        object.__setattr__(self, "num", num)
        object.__setattr__(self, "den", den)

    def __call__(self, s):
        """Value at complex points s."""
        s = np.asarray(s)
        with np.errstate(divide="ignore", invalid="ignore"):
            return poly.polyval(self.num, s) / poly.polyval(self.den, s)

    def freqresp(self, omega) -> np.ndarray:
        """G(jω) for ω in rad/s.

        Parameters
        ----------
        omega : array_like
            Frequencies, rad/s.

        Returns
        -------
        ndarray
            Complex values.
        """
        return self(1j * np.asarray(omega, dtype=float))

    def mag(self, omega) -> np.ndarray:
        """|G(jω)|.

        Parameters
        ----------
        omega : array_like
            Frequencies, rad/s.

        Returns
        -------
        ndarray
        """
        return np.abs(self.freqresp(omega))

    def poles(self) -> np.ndarray:
        """Roots of D(s), rad/s."""
        return poly.roots(self.den)

    def zeros(self) -> np.ndarray:
        """Roots of N(s), rad/s."""
        return poly.roots(self.num) if np.any(self.num) else np.zeros(0, dtype=complex)

    def is_stable(self) -> bool:
        """All poles in the open left half plane."""
        return bool(np.all(self.poles().real < 0))

    def dcgain(self) -> float:
        """G(0) (inf for a pole at s = 0)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return float(self.num[-1] / self.den[-1]) if self.den[-1] != 0 else np.inf

    def __mul__(self, other: TransferFunction) -> TransferFunction:
        return TransferFunction(poly.mul(self.num, other.num), poly.mul(self.den, other.den))

    def to_control(self):
        """As a python-control ``TransferFunction`` (needs ``pip install twodof[control]``)."""
        try:
            import control
        except ImportError as e:  # pragma: no cover - depends on the environment
            raise ImportError("to_control() needs python-control: pip install 'twodof[control]'") from e
        return control.tf(self.num.tolist(), self.den.tolist())

    def to_scipy(self):
        """As a ``scipy.signal.TransferFunction`` (continuous time)."""
        from scipy import signal    # scipy.signal (~0.6 s): only for this conversion
        return signal.TransferFunction(self.num, self.den)

    def __repr__(self) -> str:
        label = f"{self.name}: " if self.name else ""
        return f"TransferFunction({label}num={self.num.tolist()}, den={self.den.tolist()})"
