"""Compare computed numbers with the dissertation's printed digits."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from decimal import ROUND_DOWN, ROUND_HALF_EVEN, Decimal
from importlib import resources

__all__ = ["Comparison", "compare", "load_printed"]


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
    """A computed value beside a printed one."""

    printed: str
    value: float
    rel_diff: float     #: |value − printed| / |printed| (abs diff if printed is 0)
    truncated: bool     #: value truncated to the printed digits equals the printed number
    rounded: bool       #: value rounded to the printed digits equals the printed number

    @property
    def agrees(self) -> bool:
        return self.truncated or self.rounded


def compare(value: float, printed_text: str) -> Comparison:
    """Does `value` give `printed_text` to every printed digit?"""
    p = Decimal(printed_text.strip().upper().replace("E+", "E"))
    v = Decimal(repr(float(value)))
    unit = _unit(printed_text)
    trunc = (abs(v) / unit).quantize(Decimal(1), rounding=ROUND_DOWN) * unit
    rnd = (abs(v) / unit).quantize(Decimal(1), rounding=ROUND_HALF_EVEN) * unit
    sign_ok = (v < 0) == (p < 0) or p == 0
    rel = float(abs(v - p) / abs(p)) if p != 0 else float(abs(v - p))
    return Comparison(printed=printed_text, value=float(value), rel_diff=rel,
                      truncated=sign_ok and trunc == abs(p), rounded=sign_ok and rnd == abs(p))


