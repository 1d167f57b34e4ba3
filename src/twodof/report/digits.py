"""A printed coefficient beside ours: the rows of the report's digit tables, what each
entry counts as (computed by the method, exact by construction, or an input passed
through) and the tally a digit claim states."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .compare import compare, in_notation
from .html import esc


@dataclass(frozen=True)
class Entry:
    """One printed coefficient beside ours. `kind` is "computed" (an output of the method:
    counted), "structural: ..." (exact by construction whatever the method computes: the
    monic 1 and k(0) = 0 of k, Tustin's −8, the zero s term of a model; shown, not
    counted) or "input: ..." (a value passed through from an input: not counted)."""

    label: str
    c: object                       #: its Comparison
    kind: str = "computed"

    @property
    def counted(self) -> bool:
        return self.kind == "computed"


def status(c, kind="computed") -> str:
    """The digits cell of a row: differs, not counted (and why), or which rounding gives
    the printed digits."""
    if not c.agrees:
        return '<span class="bad">differs</span>'
    if kind != "computed":
        return f'<span class="na">{esc(kind)}, not counted</span>'
    if c.truncated and c.rounded:
        return '<span class="ok">all digits</span>'
    if c.truncated:
        return '<span class="ok">all digits (truncated)</span>'
    return '<span class="ok">all digits (rounded)</span>'


def k_structure(name: str, i: int, n: int) -> str:
    """The structural entries of an analog k(s) = s² + k₁ s (monic, k(0) = 0 for zero
    steady-state error)."""
    if name.startswith("k") and i == 0:
        return "structural: k monic"
    if name.startswith("k") and i == n - 1:
        return "structural: k(0) = 0"
    return "computed"


def tustin_structure(name: str, i: int, n: int) -> str:
    """k(z) of (B.2) from a monic k(s) with k(0) = 0: its z coefficient −8 k₁ + 2T² k₃ is
    −8 exactly."""
    return "structural: −8 k₁ + 2T² k₃ = −8" if name.startswith("k") and i == 1 else "computed"


def compare_rows(label, ours, printed_list, kind=lambda i, n: "computed"):
    """Rows comparing coefficient arrays; returns (rows, Entries). `kind(i, n)` classes
    coefficient i of n."""
    rows, entries = [], []
    n = len(printed_list)
    for i, (v, p) in enumerate(zip(np.asarray(ours, float), printed_list)):
        c = compare(v, p)
        power = n - 1 - i
        mono = "1" if power == 0 else ("s" if power == 1 else f"s<sup>{power}</sup>")
        e = Entry(f"{label} [{mono}]", c, kind(i, n))
        entries.append(e)
        rows.append([f"{esc(label)} [{mono}]", esc(p), esc(in_notation(float(v), p)),
                     f"{c.rel_diff:.2e}", status(c, e.kind)])
    return rows, entries


def tally(entries) -> str:
    """What a digit claim counts: the computed coefficients, and the others apart."""
    counted = [e for e in entries if e.counted]
    agree = sum(e.c.agrees for e in counted)
    worst = max((e.c.rel_diff for e in counted), default=0.0)
    text = (f"{agree} of the {len(counted)} computed coefficients agree to every printed digit "
            f"(truncated or rounded: the text uses both, see 'How the text rounds'), largest "
            f"relative difference {worst:.1e}")
    apart = [e for e in entries if not e.counted]
    if apart:
        kinds = sorted({e.kind.split(": ", 1)[1] for e in apart})
        text += (f"; {len(apart)} more entries are exact by construction or inputs passed "
                 f"through ({'; '.join(kinds)}): shown, not counted")
    return text


def compared_values(entries) -> dict:
    """The values a digit claim compares: its computed coefficients."""
    return {e.label: e.c.value for e in entries if e.counted}


CMP_HEAD = ["coefficient", "printed", "twodof (in the printed notation)", "rel. diff.", "digits"]


def value_row(label, value, printed) -> tuple:
    """A table row and the Comparison of one printed number."""
    c = compare(value, printed)
    return [esc(label), esc(printed), esc(in_notation(value, printed)), f"{c.rel_diff:.2e}",
            status(c)], c

