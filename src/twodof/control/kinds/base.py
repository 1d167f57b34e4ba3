"""The controller-kind registry.

A controller kind — 2DOF, PD, PID, a general polynomial controller, the
cascades of chapter 5, or one of your own — is one object that owns
everything kind-specific about it:

- its scenario table (``parse``: a ``[controllers.<entry>]`` table to a typed
  spec) and how a scenario builds it per joint from that spec (``build``);
- its digital form (``discretize`` by a method of Table B.1, ``sampled``: the
  form it runs at period T in a scenario, ``check_digital``: the coefficient
  layout a digital controller of this kind must have);
- its controller-file tables (``file_tables`` / ``from_file``);
- its run-time step object (``runner``) and log code (``code``);
- its C code (``c_step`` / ``c_reset``);
- its plot label and colour.

The engine, controller files, C export, CLI, run-time loop and report ask
the registry (:func:`get`, :func:`of`) and never list kinds themselves. A
new kind is one module that subclasses :class:`ControllerKind` and calls
:func:`register`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import poly
from ...design import check_positive
from ...discrete import DIGITAL_METHODS, check_T
from ...errors import DesignError, TwoDOFError

__all__ = ["ControllerKind", "ControllerKindError", "register", "get", "names", "of",
           "per_joint_names", "per_joint", "DigitalController"]


class ControllerKindError(TwoDOFError, ValueError):
    """An unknown controller kind, or something a kind does not offer."""


class ControllerKind:
    """Base of the controller kinds: every method names what is missing unless a kind
    offers it. Subclasses set the class attributes and override what they support."""

    #: the name in scenario files, controller files and the CLI
    name: str = ""
    #: label in figures and tables, and a matplotlib colour
    label: str = ""
    color: str = "C0"
    #: code of the active controller in the run-time loop's log (0 is "none")
    code: int = 0
    #: True: one controller per joint (run by the engine as a linear bank); False: the
    #: kind builds one controller for the whole robot (a cascade)
    per_joint: bool = True
    #: robots it controls: "rigid", "flexible" or "any"
    robots: str = "any"

    def _missing(self, what):
        return ControllerKindError(f"controller kind {self.name!r} has no {what}")

    # ---- scenarios
    def parse(self, table, n: int):
        """The typed spec of a ``[controllers.<entry>]`` table (a TableReader)."""
        raise self._missing("scenario table")

    def build(self, spec, ctx):
        """The controllers of a scenario: a list with one per joint (None where locked),
        or one object for the whole robot. `ctx` is the scenario's DesignContext."""
        raise self._missing("scenario builder")

    # ---- digital forms
    def discretize(self, ctrl, T: float, method: str, prewarp=None):
        """The DigitalController of an analog controller of this kind (Table B.1)."""
        raise self._missing("digital form")

    def sampled(self, ctrl, T: float, method: str):
        """The digital form this kind runs at period T in a scenario (default: the
        Table B.1 `method`)."""
        return self.discretize(ctrl, T, method)

    def check_digital(self, h, q, k):
        """(h, q, k) of a digital controller of this kind, checked (and normalized where
        the kind's difference equation needs it); an error if they do not have its
        layout. Default: any proper k(z) u = q(z) r − h(z) y."""
        return h, q, k

    def runner(self, dc, umax: float, form: str = "B.3"):
        """The run-time step object of a DigitalController of this kind."""
        raise self._missing("run-time controller")

    # ---- controller files
    def file_tables(self, ctrl) -> dict:
        """The tables (name -> dict; nested dicts for subtables) of an analog controller."""
        raise self._missing("controller-file form")

    def from_file(self, tables: dict, name: str, read):
        """The analog controller from its file tables; ``read(table, where)`` gives a
        TableReader raising ControllerFileError."""
        raise self._missing("controller-file form")

    # ---- C export
    def c_step(self, P: str, form: str) -> str:
        """The C body of ``<P>_step`` (coefficient arrays H, Q, K in scope)."""
        raise self._missing("C code")

    def c_reset(self, P: str, form: str) -> str:
        """The C body of ``<P>_reset``."""
        raise self._missing("C code")

    #: coefficient arrays the C code uses
    c_arrays: tuple = ("H", "Q", "K")

    def __repr__(self):
        return f"<controller kind {self.name!r}>"


def per_joint(ctx, make) -> list:
    """[make(j) for every free joint j, None for the locked ones]; an error names the
    joint (numbered from 1, as in scenario files)."""
    out = []
    for j in range(ctx.n):
        if j not in ctx.free:
            out.append(None)
            continue
        try:
            out.append(make(j))
        except TwoDOFError as e:
            raise type(e)(f"joint {j + 1}: {e}") from None
    return out


_KINDS: dict[str, ControllerKind] = {}


def register(kind: ControllerKind) -> ControllerKind:
    """Add a kind to the registry (its name must be new)."""
    if not isinstance(kind, ControllerKind) or not kind.name:
        raise ControllerKindError("register() takes a named ControllerKind instance")
    if kind.name in _KINDS and type(_KINDS[kind.name]) is not type(kind):
        raise ControllerKindError(f"controller kind {kind.name!r} is already registered")
    _KINDS[kind.name] = kind
    return kind


def names() -> list[str]:
    """The registered kinds, in registration order."""
    return list(_KINDS)


def per_joint_names() -> list[str]:
    return [k for k, v in _KINDS.items() if v.per_joint]


def get(name) -> ControllerKind:
    """The kind called `name` (an error naming the registered ones otherwise)."""
    try:
        return _KINDS[name]
    except (KeyError, TypeError):
        raise ControllerKindError(f"unknown controller kind {name!r}; registered: "
                                  f"{', '.join(_KINDS)}") from None


def of(ctrl) -> ControllerKind:
    """The kind of a controller object (by its ``kind`` attribute)."""
    return get(getattr(ctrl, "kind", None))


@dataclass(frozen=True, eq=False)
class DigitalController:
    """A digital controller (B.2)–(B.3): k(z) u = q(z) r − h(z) y, period T (s).

    `kind` names its controller kind (this registry), which checks
    the coefficient layout its difference equation needs: any proper h, q, k
    for "2dof" and "polynomial"; (B.4) for "pd" and (B.6) for "pid", whose
    coefficients are stored normalized (k monic). Arrays read-only.
    """

    h: np.ndarray
    q: np.ndarray
    k: np.ndarray
    T: float
    method: str = ""
    name: str = "2DOF"
    kind: str = "2dof"
    source: dict = None    #: provenance: the analog polynomials, plant and weights
    umax: float | None = None   #: torque limit |u| <= umax (N m or N), None: none

    def __post_init__(self):
        if self.umax is not None:
            object.__setattr__(self, "umax", check_positive(self.umax, "umax", DesignError,
                                                            " (N m)"))
        kind = get(self.kind)
        if not kind.per_joint:
            raise DesignError(f"controller kind {self.kind!r} has no digital form")
        if self.method not in DIGITAL_METHODS + ("",):
            raise DesignError(f"unknown digital method {self.method!r}; expected one of "
                              f"{', '.join(DIGITAL_METHODS)}")
        polys = [np.array(poly.as_poly(getattr(self, f), f)) for f in ("h", "q", "k")]
        object.__setattr__(self, "T", check_T(self.T))
        if max(polys[0].size, polys[1].size) > polys[2].size:
            raise DesignError("improper digital controller: deg h, deg q must be <= deg k")
        for f, a in zip(("h", "q", "k"), kind.check_digital(*polys)):
            a = np.array(a, float)
            a.setflags(write=False)
            object.__setattr__(self, f, a)
