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
    counted) or "input: ..." (a value passed through from an input: not counted).

    Attributes
    ----------
    label : str
        The coefficient ("h1(s) [s<sup>2</sup>]", "k1 [s^1]").
    c : Comparison
        Its computed value beside the printed one (:func:`~twodof.report.compare.compare`).
    kind : str, optional
        "computed", "structural: <why>" or "input: <which>", as above.
    """

    label: str
    c: object                       #: its Comparison
    kind: str = "computed"

    @property
    def counted(self) -> bool:
        """The entry is an output of the method, counted in a digit claim's tally."""
        return self.kind == "computed"


def status(c, kind="computed") -> str:
    """The digits cell of a row: differs, not counted (and why), or which rounding gives
    the printed digits.

    Parameters
    ----------
    c : Comparison
        The coefficient's comparison.
    kind : str, optional
        Its :class:`Entry` kind; any other than "computed" is shown as not counted.

    Returns
    -------
    str
        An HTML ``<span>`` of class ok, bad or na.
    """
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
    steady-state error).

    Parameters
    ----------
    name : str
        The polynomial's name ("h", "q1", "k2"); only those starting with "k" have
        structural entries.
    i : int
        The coefficient's index, highest power first.
    n : int
        The number of coefficients.

    Returns
    -------
    str
        An :class:`Entry` kind: "structural: k monic" (i = 0), "structural: k(0) = 0"
        (i = n − 1) or "computed".
    """
    if name.startswith("k") and i == 0:
        return "structural: k monic"
    if name.startswith("k") and i == n - 1:
        return "structural: k(0) = 0"
    return "computed"


def tustin_structure(name: str, i: int, n: int) -> str:
    """k(z) of (B.2) from a monic k(s) with k(0) = 0: its z coefficient −8 k₁ + 2T² k₃ is
    −8 exactly.

    Parameters
    ----------
    name : str
        The polynomial's name ("h1", "k2"); only those starting with "k" have a
        structural entry.
    i : int
        The coefficient's index, highest power of z first.
    n : int
        The number of coefficients (not used: the structural one is always index 1).

    Returns
    -------
    str
        An :class:`Entry` kind: "structural: −8 k₁ + 2T² k₃ = −8" or "computed".

    References
    ----------
    Bisso (1999), (B.2), Table 4.7.
    """
    return "structural: −8 k₁ + 2T² k₃ = −8" if name.startswith("k") and i == 1 else "computed"


def compare_rows(label, ours, printed_list, kind=lambda i, n: "computed"):
    """Rows comparing coefficient arrays; returns (rows, Entries). `kind(i, n)` classes
    coefficient i of n.

    Parameters
    ----------
    label : str
        The polynomial's label ("h(s)", "k1(z)"); each row adds its power.
    ours : array_like
        The computed coefficients, highest power first.
    printed_list : list of str
        The printed coefficients, highest power first. The rows stop at the shorter of
        the two.
    kind : callable, optional
        ``kind(i, n) -> str``, the :class:`Entry` kind of coefficient i of n
        (:func:`k_structure`, :func:`tustin_structure`); by default every one is
        "computed".

    Returns
    -------
    rows : list of list of str
        Table rows of :data:`CMP_HEAD`'s columns, HTML.
    entries : list of Entry
        One per row.
    """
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
    """What a digit claim counts: the computed coefficients, and the others apart.

    Parameters
    ----------
    entries : list of Entry
        The claim's entries.

    Returns
    -------
    str
        How many computed entries agree to every printed digit, the largest relative
        difference, and how many entries are not counted and why.
    """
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
    """The values a digit claim compares: its computed coefficients.

    Parameters
    ----------
    entries : list of Entry
        The claim's entries.

    Returns
    -------
    dict
        Label -> computed value, of the counted entries only.
    """
    return {e.label: e.c.value for e in entries if e.counted}


#: the columns of a digit table
CMP_HEAD = ["coefficient", "printed", "twodof (in the printed notation)", "rel. diff.", "digits"]


def value_row(label, value, printed) -> tuple:
    """A table row and the Comparison of one printed number.

    Parameters
    ----------
    label : str
        What the number is ("‖S‖∞ (S̄)").
    value : float
        The computed value.
    printed : str
        The printed number.

    Returns
    -------
    row : list of str
        Label, printed, ours in the printed notation, relative difference, digits cell.
    c : Comparison
    """
    c = compare(value, printed)
    return [esc(label), esc(printed), esc(in_notation(value, printed)), f"{c.rel_diff:.2e}",
            status(c)], c

