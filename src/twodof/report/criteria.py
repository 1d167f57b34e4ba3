"""How the report decides a claim: the margin that separates two numbers, and the
size below which a number is printed as zero.

Both are fixed here, once, for every claim and every controller:

- **MARGIN**: two numbers compared by a behaviour claim (a time, a torque, an error
  against another controller's or against a band) decide it only when they differ
  by more than MARGIN of the larger. Within it the claim is *inconclusive*: a
  simulation of a model with assumed parameters does not separate two controllers
  by 0.2 %, nor does a reader of the dissertation's figures.
- **ZERO**: a number of magnitude below ZERO (rad, m, N m, s, or a dimensionless
  ratio, all of order one in this report) is printed as 0; at that size it is the
  rounding of double-precision arithmetic, not a value.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["MARGIN", "ZERO", "RESULTS", "Decision", "less", "greater", "event", "every",
           "separation"]

MARGIN = 0.10
ZERO = 1e-12

#: a claim's possible results
RESULTS = ("holds", "does not hold", "inconclusive")


@dataclass(frozen=True)
class Decision:
    """The result of a claim and the rule, with its numbers, that gave it.

    Attributes
    ----------
    result : str
        One of :data:`RESULTS`: "holds", "does not hold" or "inconclusive".
    criterion : str
        The rule that decided it, with its numbers ("time to the 0.0001 band: 2DOF 0.41 s
        vs PD 1.2 s: 66 % apart, beyond the 10 % margin").

    Raises
    ------
    ValueError
        `result` is not one of :data:`RESULTS`.
    """

    result: str
    criterion: str

    def __post_init__(self):
        if self.result not in RESULTS:
            raise ValueError(f"a decision is one of {', '.join(RESULTS)}, got {self.result!r}")

    @property
    def holds(self) -> bool:
        """The result is "holds" (inconclusive is not)."""
        return self.result == "holds"


def num(v, spec: str = ".4g") -> str:
    """A number in format `spec`, ∞ for infinities, — for NaN (a diverged run) and 0 for
    a magnitude below ZERO (rounding noise, said once in the report's introduction).

    Parameters
    ----------
    v : float
        The number (anything ``float()`` takes), in its own unit.
    spec : str, optional
        A format specification of ``format()``.

    Returns
    -------
    str
    """
    v = float(v)
    if math.isnan(v):
        return "—"
    if math.isinf(v):
        return "∞" if v > 0 else "−∞"
    if abs(v) < ZERO:
        return "0"
    return format(v, spec)


def _n(v: float, unit: str) -> str:
    if math.isinf(v):
        return "never (∞)"
    return f"{num(v, '.4g')}{' ' + unit if unit else ''}"


def separation(a: float, b: float) -> float:
    """|a − b| relative to the larger magnitude; 1 when exactly one is infinite, 0 when
    both are (two runs that never settle are not told apart).

    Parameters
    ----------
    a, b : float
        The two numbers, in one unit.

    Returns
    -------
    float
        In [0, 2] (2 for opposite signs of equal size); 0 when both are 0.
    """
    if math.isinf(a) and math.isinf(b):
        return 0.0
    if math.isinf(a) or math.isinf(b):
        return 1.0
    big = max(abs(a), abs(b))
    return abs(a - b) / big if big > 0 else 0.0


def _compare(a, b, what_a, what_b, unit, margin, a_first_smaller: bool) -> Decision:
    a, b = float(a), float(b)
    nums = " ".join(x for x in (what_a, _n(a, unit), "vs", what_b, _n(b, unit)) if x)
    if math.isnan(a) or math.isnan(b):
        return Decision("does not hold", f"{nums}: no value (a diverged run)")
    sep = separation(a, b)
    if sep <= margin:
        why = ("neither ends within the run" if math.isinf(a) else
               f"{100 * sep:.2g} % apart, within the {100 * margin:g} % margin")
        return Decision("inconclusive", f"{nums}: {why}")
    ok = a < b if a_first_smaller else a > b
    return Decision("holds" if ok else "does not hold",
                    f"{nums}: {100 * sep:.3g} % apart, beyond the {100 * margin:g} % margin")


def less(a: float, b: float, what_a: str = "", what_b: str = "", unit: str = "",
         margin: float = MARGIN) -> Decision:
    """"a < b", decided only when a and b differ by more than `margin` of the larger
    (a NaN, a diverged run, does not hold).

    Parameters
    ----------
    a, b : float
        The numbers compared, in one unit (an infinite time: a run that never settles).
    what_a, what_b : str, optional
        What each number is, for the criterion's text ("time to the band: 2DOF", "PD").
    unit : str, optional
        Their unit, for the criterion's text ("s", "rad", "N m").
    margin : float, optional
        The relative :func:`separation` at or below which the claim is inconclusive.

    Returns
    -------
    Decision
        "holds" if a < b beyond the margin, "does not hold" if a > b beyond it or either
        is NaN, else "inconclusive"; its criterion states both numbers and their
        separation.
    """
    return _compare(a, b, what_a, what_b, unit, margin, True)


def greater(a: float, b: float, what_a: str = "", what_b: str = "", unit: str = "",
            margin: float = MARGIN) -> Decision:
    """"a > b", decided only when they differ by more than `margin` of the larger.

    Parameters
    ----------
    a, b : float
        The numbers compared, in one unit.
    what_a, what_b : str, optional
        What each number is, for the criterion's text.
    unit : str, optional
        Their unit, for the criterion's text.
    margin : float, optional
        The relative :func:`separation` at or below which the claim is inconclusive.

    Returns
    -------
    Decision
        "holds" if a > b beyond the margin, "does not hold" if a < b beyond it or either
        is NaN, else "inconclusive".
    """
    return _compare(a, b, what_a, what_b, unit, margin, False)


def event(happened: bool, criterion: str) -> Decision:
    """A claim decided by an event that has no size (a run diverges, a bound is a
    theorem): holds if it happened; the criterion says what was looked for.

    Parameters
    ----------
    happened : bool
        Whether the event happened.
    criterion : str
        What was looked for.

    Returns
    -------
    Decision
        "holds" or "does not hold", never inconclusive.
    """
    return Decision("holds" if happened else "does not hold", criterion)


def every(*decisions: Decision) -> Decision:
    """All of several decisions: does not hold if one does not, inconclusive if one is,
    else holds.

    Parameters
    ----------
    *decisions : Decision
        The decisions combined.

    Returns
    -------
    Decision
        Its criterion is theirs, joined by "; ". With no decisions: holds.
    """
    results = [d.result for d in decisions]
    result = ("does not hold" if "does not hold" in results else
              "inconclusive" if "inconclusive" in results else "holds")
    return Decision(result, "; ".join(d.criterion for d in decisions))
