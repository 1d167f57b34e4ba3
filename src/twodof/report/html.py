"""HTML building blocks for the reproduction report (no template engine), and the
classes a claim's evidence falls in.

Every claim the report checks has a class, fixed when the claim is written:

- **reproduced**: printed digits of the dissertation come out of the method, and
  they are outputs: no compared value is one of the claim's inputs, and entries
  exact by construction (a monic 1, k(0) = 0) are counted apart;
- **quantitative**: a number compared with the text or with an independent
  computation, with its tolerance and the tolerance's reason;
- **behaviour**: a qualitative statement of the text, turned into a criterion fixed
  before looking at the result and the same for every controller, decided with the
  margin of :mod:`twodof.report.criteria` (within it: inconclusive);
- **simulated stand-in**: the same for a statement the text makes about a bench
  *measurement* (figs. 4.12–4.14), checked on a simulation with assumed friction:
  it says what the model does, not what the bench did;
- **consistency**: two computations of twodof agree (a linear test against the
  nonlinear simulation): shown, never counted as evidence;
- **sanity**: what theory or physics guarantees for any design (a PD's steady error
  under a constant load, the internal-model principle, the bounds (3.18)): shown,
  never counted as evidence;
- **not reproduced**: a printed value or a claim the method does not give, stated
  as such with why.

The headline counts claims per class and result; a claim that holds only with a
reshaped run (a longer duration, assumed gains) says so in its row.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from .._html import CSS, esc, table
from .._html import Section as _Section
from .criteria import MARGIN, ZERO, Decision, num

__all__ = ["Claim", "Section", "CLASSES", "DECIDED", "table", "page", "esc", "fmt", "num",
           "overlap"]

#: the evidence classes of a claim, each with what counts as one
CLASSES = {
    "reproduced": "printed digits of the dissertation come out of the method; the values "
                  "compared are outputs, never inputs, and entries exact by construction are "
                  "counted apart",
    "quantitative": "a number against the text or an independent computation, tolerance "
                    "stated",
    "behaviour": "a statement of the text as a criterion fixed beforehand, the same for every "
                 f"controller; two numbers within {100 * MARGIN:g} % of each other leave it "
                 "inconclusive",
    "simulated stand-in": "a statement about a bench measurement (figs. 4.12–4.14), checked "
                          "on a simulation with assumed friction, as for behaviour: evidence "
                          "of the model, not of the bench",
    "consistency": "two computations of twodof agree: shown, not counted as evidence",
    "sanity": "guaranteed by theory or physics: shown, not counted as evidence",
    "not reproduced": "printed values or statements the method does not give; each row says "
                      "why",
}

#: classes whose claims must be decided by a stated margin criterion (a Decision)
DECIDED = ("behaviour", "simulated stand-in")


def fmt(v, digits: int = 10) -> str:
    """A float with `digits` significant digits (∞ for infinities, 0 below ZERO);
    complex as a ± bj.

    Parameters
    ----------
    v : float, complex or object
        The value; a complex one with a negligible imaginary part (below 1e-12 of its
        magnitude, or of 1) is written as its real part; anything not a float or
        complex (an int, a numpy float32) by ``str``.
    digits : int, optional
        Significant digits.

    Returns
    -------
    str
        Plain text (not escaped).
    """
    if isinstance(v, complex):
        if abs(v.imag) < 1e-12 * max(abs(v), 1.0):
            return fmt(v.real, digits)
        return f"{fmt(v.real, digits)} {'+' if v.imag >= 0 else '−'} {fmt(abs(v.imag), digits)}j"
    if isinstance(v, float):
        if math.isinf(v):
            return "∞" if v > 0 else "−∞"
        if abs(v) < ZERO:
            return "0"
        return f"{v:.{digits}g}"
    return str(v)


def _values(d) -> list:
    """(name, float) of a claim's inputs or compared values, lists flattened."""
    out = []
    for k, v in (d or {}).items():
        vs = v if isinstance(v, (list, tuple)) else [v]
        for i, x in enumerate(vs):
            if isinstance(x, complex):
                out += [(f"{k}[{i}].re", x.real), (f"{k}[{i}].im", x.imag)]
            else:
                out.append((k if len(vs) == 1 else f"{k}[{i}]", float(x)))
    return out


@dataclass
class Claim:
    """A statement of the dissertation checked by the report, with its evidence class.

    `holds` is a bool or a :class:`~twodof.report.criteria.Decision` (required for the
    DECIDED classes: their result may be "inconclusive"). `inputs` are the numbers the
    claim's computation starts from (weights, a chosen pole, parameters), `compared` the
    outputs set against the text: a compared value equal to an input is no evidence.

    Attributes
    ----------
    text : str
        The statement checked.
    holds : bool or Decision
        Its result; after construction a bool (a Decision's result and criterion are
        moved to `result` and `criterion`).
    cls : str
        Its evidence class, a key of :data:`CLASSES`.
    detail : str, optional
        The numbers behind it, as text.
    reshaped : str, optional
        How the run differs from the text's, if it does.
    inputs : dict, optional
        Name -> number (or list of numbers) the claim's computation starts from.
    compared : dict, optional
        Name -> number (or list) of the outputs set against the text.
    result : str, optional
        "holds", "does not hold" or "inconclusive"; set from `holds`.
    criterion : str, optional
        The stated margin criterion and its numbers; set from a Decision.

    Raises
    ------
    ValueError
        `cls` is not a class of :data:`CLASSES`, or a claim of a :data:`DECIDED` class
        is given a bare bool instead of a Decision.
    """

    text: str
    holds: object
    cls: str
    detail: str = ""
    reshaped: str = ""          #: how the run differs from the text's, if it does
    inputs: dict = field(default_factory=dict)
    compared: dict = field(default_factory=dict)
    result: str = ""            #: holds / does not hold / inconclusive
    criterion: str = ""         #: the stated margin criterion and its numbers

    def __post_init__(self):
        if self.cls not in CLASSES:
            raise ValueError(f"claim {self.text!r}: class must be one of "
                             f"{', '.join(CLASSES)}, got {self.cls!r}")
        if isinstance(self.holds, Decision):
            self.result, self.criterion = self.holds.result, self.holds.criterion
            self.holds = self.holds.holds
        elif self.cls in DECIDED:
            raise ValueError(f"claim {self.text!r}: a {self.cls} claim is decided by a stated "
                             "margin criterion (a criteria.Decision), not a bare bool")
        else:
            self.holds = bool(self.holds)
            self.result = "holds" if self.holds else "does not hold"


def overlap(claim: Claim, rel: float = 1e-9) -> list:
    """(compared, input) name pairs whose values are equal in magnitude (to `rel`): a
    compared value that is one of the claim's inputs. Zeros are left out: a zero input
    is an absence (no load, no offset), not a number a result could copy.

    Parameters
    ----------
    claim : Claim
        The claim whose `compared` and `inputs` are set against each other (lists
        flattened, complex numbers as their real and imaginary parts).
    rel : float, optional
        Relative tolerance of "equal".

    Returns
    -------
    list of tuple of str
        (compared name, input name) pairs; empty when no compared value is an input.
    """
    ins = [(k, v) for k, v in _values(claim.inputs) if v != 0]
    return [(kc, ki) for kc, c in _values(claim.compared) if c != 0 for ki, v in ins
            if abs(abs(c) - abs(v)) <= rel * max(abs(c), abs(v))]


@dataclass
class Section(_Section):
    """One part of the report: a table or figure group of the dissertation, and the
    claims it checks.

    Attributes
    ----------
    id : str
        The HTML anchor of the section.
    title : str
        Its heading.
    body : list of str, optional
        HTML fragments in order.
    claims : list of Claim, optional
        The claims it checks, in order.
    """

    claims: list = field(default_factory=list)

    def claim(self, text: str, holds, cls: str, detail: str = "", reshaped: str = "",
              inputs: dict | None = None, compared: dict | None = None):
        """Add a claim (:class:`Claim` of these fields) to the section.

        Parameters
        ----------
        text : str
            The statement checked.
        holds : bool or Decision
            Its result; a Decision for the :data:`DECIDED` classes.
        cls : str
            Its evidence class, a key of :data:`CLASSES`.
        detail : str, optional
            The numbers behind it.
        reshaped : str, optional
            How the run differs from the text's, if it does.
        inputs, compared : dict, optional
            The numbers the computation starts from, and the outputs set against the
            text (copied).

        Raises
        ------
        ValueError
            As :class:`Claim`: an unknown class, or a bare bool for a DECIDED class.
        """
        self.claims.append(Claim(text, holds, cls, detail, reshaped, dict(inputs or {}),
                                 dict(compared or {})))


_CSS = CSS

_RESULT_CSS = {"holds": "ok", "does not hold": "bad", "inconclusive": "maybe"}


def _mark(c: Claim) -> str:
    """A "not reproduced" claim states the text's claim; that it does not hold is the
    finding (holds=True there would mean it was reproduced after all)."""
    if c.cls == "not reproduced":
        return '<span class="na">not reproduced</span>' if not c.holds else \
            '<span class="bad">reproduced after all: reclassify</span>'
    return f'<span class="{_RESULT_CSS[c.result]}">{esc(c.result)}</span>'


def _numbers(c: Claim) -> str:
    parts = []
    if c.criterion:
        parts.append(f"<b>criterion:</b> {esc(c.criterion)}")
    if c.detail:
        parts.append(esc(c.detail))
    if c.reshaped:
        parts.append(f"<i>(run reshaped: {esc(c.reshaped)})</i>")
    return "<br>".join(parts)


def _claims_table(claims) -> str:
    rows = [[esc(c.cls), esc(c.text), _mark(c), _numbers(c)] for c in claims]
    return table(["class", "claim", "result", "numbers"], rows, "claims", text=(1, 3))


def _count(cs, cls) -> str:
    """The result cell of one class in the headline."""
    if cls == "not reproduced":
        given = sum(c.holds for c in cs)
        return (f"{len(cs) - given} not given by the method"
                + (f"; {given} reproduced after all" if given else ""))
    by = {r: sum(c.result == r for c in cs) for r in ("holds", "does not hold", "inconclusive")}
    text = f"{by['holds']} hold, {by['does not hold']} do not hold"
    if cls in DECIDED or by["inconclusive"]:
        text += f", {by['inconclusive']} inconclusive"
    return text + (" (not evidence)" if cls in ("sanity", "consistency") else "")


def headline(sections) -> str:
    """Counts of claims per class and result, never one 'N of N'.

    Parameters
    ----------
    sections : list of Section
        The computed sections.

    Returns
    -------
    str
        An HTML table, one row per class of :data:`CLASSES`.
    """
    rows = []
    for cls, what in CLASSES.items():
        cs = [c for s in sections for c in s.claims if c.cls == cls]
        rows.append([esc(cls), f"{len(cs)}", esc(_count(cs, cls)), esc(what)])
    return table(["class", "claims", "result", "what counts"], rows, "headline", text=(2, 3))


def page(title: str, intro: str, sections: list, stamp: str = "") -> str:
    """The whole report: the counts per class, then the sections.

    Parameters
    ----------
    title : str
        The page's title and heading (escaped here).
    intro : str
        HTML placed after the title, as given.
    sections : list of Section
        The computed sections, in order; each gets a link in the table of contents and
        its claims table.
    stamp : str, optional
        What made the page (:func:`twodof._html.stamp`); none if empty.

    Returns
    -------
    str
        The complete HTML document.
    """
    nav = "".join(f'<li><a href="#{esc(s.id)}">{esc(s.title)}</a></li>' for s in sections)
    parts = [f"<!doctype html><html><head><meta charset='utf-8'><title>{esc(title)}</title>"
             f"<style>{_CSS}</style></head><body><h1>{esc(title)}</h1>",
             f'<p class="stamp">{esc(stamp)}</p>' if stamp else "", intro,
             "<h2>Evidence, by class</h2>", headline(sections), f"<nav><ol>{nav}</ol></nav>"]
    for s in sections:
        parts.append(f'<section id="{esc(s.id)}"><h2>{esc(s.title)}</h2>' + "".join(s.body)
                     + (f"<h3>Claims</h3>{_claims_table(s.claims)}" if s.claims else "")
                     + "</section>")
    parts.append("</body></html>")
    return "\n".join(parts)
