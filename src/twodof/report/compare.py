"""Compare computed numbers with the dissertation's printed digits."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from decimal import ROUND_DOWN, ROUND_HALF_EVEN, Decimal
from importlib import resources

__all__ = ["Comparison", "compare", "load_printed", "in_notation"]


def load_printed() -> dict:
    """The printed values of ``report/printed.toml``."""
    return tomllib.loads(resources.files(__package__).joinpath("printed.toml").read_text())


def _unit(text: str) -> Decimal:
    """Place value of the last printed digit of `text` (e.g. "0.0102E6" -> 1e2)."""
    t = text.strip().upper()
    mant, _, exp = t.partition("E")
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    return Decimal(1).scaleb(int(exp or 0) - decimals)


@dataclass(frozen=True)
class Comparison:
    """A computed value beside a printed one (made by :func:`compare`).

    Attributes
    ----------
    printed : str
        The printed number as the dissertation prints it ("0.01024667E6").
    value : float
        The computed value.
    rel_diff : float
        |value − printed| / |printed| (the absolute difference if printed is 0).
    truncated : bool
        The value truncated to the printed digits equals the printed number.
    rounded : bool
        The value rounded (half to even) to the printed digits equals the printed number.
    """

    printed: str
    value: float
    rel_diff: float     #: |value − printed| / |printed| (abs diff if printed is 0)
    truncated: bool     #: value truncated to the printed digits equals the printed number
    rounded: bool       #: value rounded to the printed digits equals the printed number

    @property
    def agrees(self) -> bool:
        """The value gives every printed digit, truncated or rounded (the text uses both)."""
        return self.truncated or self.rounded


def _integer(text: str) -> bool:
    """Printed with no decimal point and no exponent (1, 0, -8)."""
    t = text.strip().upper()
    return "." not in t and "E" not in t


def compare(value: float, printed_text: str) -> Comparison:
    """Does `value` give `printed_text` to every printed digit?

    A value printed as an integer (the monic 1 of k, the 0 of k(0), Tustin's −8) is
    structurally exact, not rounded: it agrees only if it equals the integer to
    rounding (1e-12 relative), so compare(1.9, "1") disagrees. Otherwise the value is
    truncated and rounded (half to even) at the place of the last printed digit, and
    its sign must match the printed one (unless that is 0).

    Parameters
    ----------
    value : float
        The computed value.
    printed_text : str
        The printed number, a decimal with an optional exponent ("52.9512",
        "0.01024667E6", "-8").

    Returns
    -------
    Comparison
        The value, the printed text, their relative difference and whether truncation
        or rounding gives the printed digits.

    Raises
    ------
    decimal.InvalidOperation
        `printed_text` is not a decimal number.
    """
    p = Decimal(printed_text.strip().upper().replace("E+", "E"))
    v = Decimal(repr(float(value)))
    if _integer(printed_text):
        ok = abs(v - p) <= Decimal("1e-12") * max(Decimal(1), abs(p))
        rel = float(abs(v - p) / abs(p)) if p != 0 else float(abs(v - p))
        return Comparison(printed=printed_text, value=float(value), rel_diff=rel, truncated=ok,
                          rounded=ok)
    unit = _unit(printed_text)
    trunc = (abs(v) / unit).quantize(Decimal(1), rounding=ROUND_DOWN) * unit
    rnd = (abs(v) / unit).quantize(Decimal(1), rounding=ROUND_HALF_EVEN) * unit
    sign_ok = (v < 0) == (p < 0) or p == 0
    rel = float(abs(v - p) / abs(p)) if p != 0 else float(abs(v - p))
    return Comparison(printed=printed_text, value=float(value), rel_diff=rel,
                      truncated=sign_ok and trunc == abs(p), rounded=sign_ok and rnd == abs(p))


def in_notation(value: float, printed_text: str, extra: int = 5) -> str:
    """`value` written in the notation of `printed_text` (its exponent, its decimals and
    `extra` more), so the digits can be read side by side: 10246.6701512 beside
    "0.01024667E6" is "0.0102466701512E6".

    Parameters
    ----------
    value : float
        The computed value.
    printed_text : str
        The printed number whose notation is copied. Printed as an integer, the value is
        written as an integer if it is one, else by its shortest repr.
    extra : int, optional
        Decimals written beyond the printed ones.

    Returns
    -------
    str
    """
    t = printed_text.strip().upper()
    mant, _, exp = t.partition("E")
    decimals = len(mant.split(".")[1]) if "." in mant else 0
    if _integer(printed_text):
        return repr(float(value)).rstrip("0").rstrip(".") if float(value) != int(value) \
            else str(int(value))
    e = int(exp or 0)
    m = Decimal(repr(float(value))).scaleb(-e)
    body = f"{m:.{decimals + extra}f}"
    return f"{body}E{e}" if exp else body
