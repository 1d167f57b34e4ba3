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
    offers it. Subclasses set the class attributes and override what they support.

    A kind is one module of :mod:`twodof.control.kinds` with a subclass instance given to
    :func:`register`; scenarios, controller files, the C export, the command line, plots
    and the report ask the registry (:func:`get`, :func:`of`), so a new kind needs no other
    module changed (``tests/test_control_kinds.py`` adds a toy kind from the test module).

    Attributes
    ----------
    name : str
        The name in scenario files, controller files and the command line.
    label, color : str
        The label in figures and tables, and a matplotlib colour.
    code : int
        Code of the active controller in the run-time loop's log (0 is "none").
    per_joint : bool
        True: one controller per joint (a linear bank in the engine); False: one for the
        whole robot (a cascade).
    robots : {"rigid", "flexible", "any"}
        The robots it controls.
    c_arrays : tuple of str
        The coefficient arrays its C code uses.
    """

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
        """The typed spec of a ``[controllers.<entry>]`` table.

        Parameters
        ----------
        table : TableReader
            The table, read key by key (unknown keys are an error when it is done).
        n : int
            The robot's joint count (per-joint values have n entries).

        Returns
        -------
        object
            The kind's spec, given to :meth:`build`.

        Raises
        ------
        ControllerKindError
            The kind has no scenario table.
        """
        raise self._missing("scenario table")

    def build(self, spec, ctx):
        """The controllers of a scenario from the spec :meth:`parse` made.

        Parameters
        ----------
        spec : object
            What :meth:`parse` returned.
        ctx : DesignContext
            The scenario's design context: its joint models, free joints and design cache.

        Returns
        -------
        list or object
            One controller per joint (None where locked), or one object for the whole robot.

        Raises
        ------
        ControllerKindError
            The kind has no scenario builder.
        """
        raise self._missing("scenario builder")

    # ---- digital forms
    def discretize(self, ctrl, T: float, method: str, prewarp=None):
        """The DigitalController of an analog controller of this kind (Table B.1).

        Parameters
        ----------
        ctrl : controller
            An analog controller of this kind.
        T : float
            Sampling period, s.
        method : str
            A method of Table B.1 ("tustin", "zoh", ...).
        prewarp : float, optional
            Tustin's prewarping frequency, rad/s.

        Returns
        -------
        DigitalController

        Raises
        ------
        ControllerKindError
            The kind has no digital form.
        """
        raise self._missing("digital form")

    def sampled(self, ctrl, T: float, method: str):
        """The digital form this kind runs at period T in a scenario.

        Default: :meth:`discretize` with the scenario's Table B.1 `method`; a PD runs (B.4) and
        a PID (B.6) whatever the method.

        Parameters
        ----------
        ctrl : controller
            An analog controller of this kind.
        T : float
            Sampling period, s.
        method : str
            The scenario's ``[simulation] discretization``.

        Returns
        -------
        DigitalController
        """
        return self.discretize(ctrl, T, method)

    def check_digital(self, h, q, k):
        """Check (and normalize) a digital controller's coefficients for this kind.

        Default: any proper k(z) u = q(z) r − h(z) y.

        Parameters
        ----------
        h, q, k : ndarray
            The polynomials in z, highest power first.

        Returns
        -------
        h, q, k : ndarray
            Normalized where the kind's difference equation needs it (k monic for (B.4), (B.6)).

        Raises
        ------
        DesignError
            The coefficients do not have the kind's layout.
        """
        return h, q, k

    def runner(self, dc, umax: float, form: str = "B.3"):
        """The run-time step object of a DigitalController of this kind.

        Parameters
        ----------
        dc : DigitalController
            The controller.
        umax : float
            Saturation, N m (inf: none).
        form : {"B.3", "direct"}
            The difference equations of a 2DOF.

        Returns
        -------
        object
            With ``step(r, y, r_dot, y_dot)`` and ``reset(y0, r0, u0)``
            (:mod:`twodof.control.digital`).

        Raises
        ------
        ControllerKindError
            The kind has no run-time controller.
        """
        raise self._missing("run-time controller")

    # ---- controller files
    def file_tables(self, ctrl) -> dict:
        """The controller-file tables of an analog controller.

        Parameters
        ----------
        ctrl : controller
            An analog controller of this kind.

        Returns
        -------
        dict
            Table name -> dict (nested dicts for subtables), written by :mod:`twodof.ctrlfile`.

        Raises
        ------
        ControllerKindError
            The kind has no controller-file form.
        """
        raise self._missing("controller-file form")

    def from_file(self, tables: dict, name: str, read):
        """The analog controller from its controller-file tables.

        Parameters
        ----------
        tables : dict
            The file's tables.
        name : str
            The controller's name.
        read : callable
            ``read(table, where)`` gives a TableReader raising ControllerFileError.

        Returns
        -------
        controller

        Raises
        ------
        ControllerKindError
            The kind has no controller-file form.
        """
        raise self._missing("controller-file form")

    # ---- C export
    def c_step(self, P: str, form: str) -> str:
        """The C body of ``<P>_step`` (coefficient arrays H, Q, K in scope).

        Parameters
        ----------
        P : str
            The prefix, a validated C identifier.
        form : {"B.3", "direct"}
            The difference equations.

        Returns
        -------
        str

        Raises
        ------
        ControllerKindError
            The kind has no C code.
        """
        raise self._missing("C code")

    def c_reset(self, P: str, form: str) -> str:
        """The C body of ``<P>_reset``.

        Parameters
        ----------
        P : str
            The prefix, a validated C identifier.
        form : {"B.3", "direct"}
            The difference equations.

        Returns
        -------
        str

        Raises
        ------
        ControllerKindError
            The kind has no C code.
        """
        raise self._missing("C code")

    def c_what(self, form: str) -> str:
        """What the generated files say they hold, e.g. "PD controller (B.4)".

        Parameters
        ----------
        form : {"B.3", "direct"}
            The difference equations.

        Returns
        -------
        str

        Raises
        ------
        ControllerKindError
            The kind has no C code.
        """
        raise self._missing("C code")

    #: coefficient arrays the C code uses
    c_arrays: tuple = ("H", "Q", "K")

    def __repr__(self):
        return f"<controller kind {self.name!r}>"


def per_joint(ctx, make) -> list:
    """[make(j) for every free joint j, None for the locked ones]; an error names the
    joint (numbered from 1, as in scenario files).

    Parameters
    ----------
    ctx : DesignContext
        The scenario's design context (``n``, ``free``).
    make : callable
        ``make(j)`` -> the controller of joint j (0-based).

    Returns
    -------
    list

    Raises
    ------
    TwoDOFError
        Of the class `make` raised, its message prefixed with "joint <j+1>: ".
    """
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
    """Add a kind to the registry (its name must be new).

    Parameters
    ----------
    kind : ControllerKind
        A named instance.

    Returns
    -------
    ControllerKind
        `kind`, so that a module can write ``KIND = register(MyKind())``.

    Raises
    ------
    ControllerKindError
        Not a named ControllerKind, or another class already has the name.
    """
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
    """The registered kinds that run one controller per joint."""
    return [k for k, v in _KINDS.items() if v.per_joint]


def get(name) -> ControllerKind:
    """The kind called `name`.

    Parameters
    ----------
    name : str
        A registered kind's name.

    Returns
    -------
    ControllerKind

    Raises
    ------
    ControllerKindError
        No kind of that name (the message names the registered ones).

    Examples
    --------
    >>> from twodof.control import kinds
    >>> kinds.get("pid").label
    'PID'
    """
    try:
        return _KINDS[name]
    except (KeyError, TypeError):
        raise ControllerKindError(f"unknown controller kind {name!r}; registered: "
                                  f"{', '.join(_KINDS)}") from None


def of(ctrl) -> ControllerKind:
    """The kind of a controller object (by its ``kind`` attribute).

    Parameters
    ----------
    ctrl : object
        A controller: Controller2DOF, PD, PID, DigitalController, ...

    Returns
    -------
    ControllerKind

    Raises
    ------
    ControllerKindError
        The object names no registered kind.
    """
    return get(getattr(ctrl, "kind", None))


@dataclass(frozen=True, eq=False)
class DigitalController:
    """A digital controller (B.2)–(B.3): k(z) u = q(z) r − h(z) y, period T (s).

    `kind` names its controller kind (this registry), which checks
    the coefficient layout its difference equation needs: any proper h, q, k
    for "2dof" and "polynomial"; (B.4) for "pd" and (B.6) for "pid", whose
    coefficients are stored normalized (k monic). Arrays read-only.

    Parameters
    ----------
    h, q, k : array_like
        The polynomials in z of (B.2), highest power first; deg h, deg q ≤ deg k.
    T : float
        Sampling period, s.
    method : str
        How it was made: a method of Table B.1, "B.4" or "B.6" (or "" if unknown).
    name : str
        The label.
    kind : str
        The controller kind.
    source : dict, optional
        Provenance: the analog polynomials, plant and weights.
    umax : float, optional
        Torque limit |u| ≤ umax, N m (N); None: none.

    Raises
    ------
    DesignError
        An improper controller, an unknown method or kind, T or umax not a finite number
        > 0, or coefficients without the kind's layout.
    ControllerKindError
        An unknown kind.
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
