"""Coefficients typed by a user (the command line, the design page): one parser, one
set of limits, errors that name the field."""

from __future__ import annotations

import math
import re

__all__ = ["parse_numbers", "parse_coefficients", "within_limits", "MAX_COEFFICIENTS",
           "LIMITS", "LIMITS_TEXT"]

#: a polynomial of degree 20 at most from typed text
MAX_COEFFICIENTS = 21
#: the magnitude of a typed number other than 0: products and squares of two of them stay
#: finite and normal in double precision
LIMITS = (1e-150, 1e150)
LIMITS_TEXT = "1e-150..1e150"


def within_limits(v: float) -> bool:
    """Whether v is 0 or within LIMITS in magnitude (so also finite)."""
    return v == 0 or LIMITS[0] < abs(v) < LIMITS[1]


def _tokens(text) -> list[str]:
    body = str(text).strip()
    if body.startswith("[") and body.endswith("]"):
        body = body[1:-1]
    return [t for t in re.split(r"[\s,;]+", body) if t]


def parse_numbers(text: str, name: str, error, *, allow_empty: bool = False,
                  what: str = "numbers") -> list[float]:
    """Finite numbers from "1 2", "1,2" or "[1, 2]" (at most MAX_COEFFICIENTS); a bad one
    raises `error` naming `name`."""
    tokens = _tokens(text)
    if not tokens:
        if allow_empty:
            return []
        raise error(f"{name}: no {what} given")
    if len(tokens) > MAX_COEFFICIENTS:
        raise error(f"{name}: {len(tokens)} {what}, more than the {MAX_COEFFICIENTS} "
                    "(degree 20) accepted")
    out = []
    for t in tokens:
        try:
            v = float(t)
        except ValueError:
            raise error(f"{name}: cannot parse {t[:20]!r} as a number") from None
        if not math.isfinite(v):
            raise error(f"{name}: {what} must be finite, got {t!r}")
        out.append(v)
    return out


def parse_coefficients(text: str, name: str, error) -> list[float]:
    """Coefficients from "4.2359 0 0", "4.2359,0,0" or "[4.2359, 0, 0]", highest power
    first; finite, within 1e-150..1e150 in magnitude (or 0), not all zero. A bad one
    raises `error` (a TwoDOFError class) with a message naming `name`."""
    out = parse_numbers(text, name, error, what="coefficients")
    for t, v in zip(_tokens(text), out):
        if not within_limits(v):
            raise error(f"{name}: coefficient {t!r} is outside {LIMITS_TEXT}")
    if all(v == 0 for v in out):
        raise error(f"{name}: the zero polynomial is not allowed")
    return out
