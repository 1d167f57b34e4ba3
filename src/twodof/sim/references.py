"""Reference trajectories with their derivatives, per joint.

Each reference maps times t (s) to (r, r', r'') of shape (len(t), n): rad, rad/s and
rad/s² for a revolute joint, m, m/s and m/s² for a prismatic one. All are vectorized
numpy; the engine samples them once on its time grid (the half-steps of RK4).

A scenario's ``[reference]`` table names its kind, and the kind reads the other keys
(a key no kind reads is an error; a number given for a per-joint key stands for every
joint, a list has one value per joint):

- ``hold`` (:class:`Hold`): ``value``;
- ``step`` (:class:`Step`): ``start``, ``goal``, ``t0``;
- ``poly9`` (:class:`Poly9`): ``start``, ``goal``, ``t0``, ``tf``;
- ``lspb`` (:class:`LSPB`): ``start``, ``goal``, ``t0``, ``tf``, ``blend``;
- ``sine`` (:class:`Sine`): ``amplitude``, ``omega``, ``phase``, ``offset``;
- ``fourier`` (:class:`Fourier`): ``omega``, ``offset``, ``a``, ``b``.

Each class's docstring gives its keys' units and defaults. :class:`PerJoint` (one
reference per joint) is built in Python only.

A reference kind registers itself: a :class:`Reference` subclass decorated with
:func:`reference_kind` and a classmethod ``from_table(r, n)`` that reads its
``[reference]`` table (``r``, a :class:`twodof._tables.TableReader`) for n joints. The
scenario reader asks :data:`KINDS` and lists no kind itself, so a new kind is one class
in one module.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import TwoDOFError

__all__ = ["TrajectoryError", "Reference", "Hold", "Step", "LSPB", "Poly9", "Sine", "Fourier",
           "PerJoint", "POLY9", "KINDS", "reference_kind"]

#: name in a scenario's [reference] kind -> Reference class
KINDS: dict = {}


def reference_kind(name: str):
    """Class decorator: register a Reference subclass (with ``from_table``) as `name`.

    The class is put in :data:`KINDS` under `name` and gets the class attribute
    ``kind = name``; a scenario's ``[reference]`` table with ``kind = "<name>"`` is then
    read by its ``from_table(r, n)`` (``r`` a ``twodof._tables.TableReader`` of the
    table, n the robot's joint count), which returns the reference. Every key of the
    table must be read through ``r``: one left unread is an "unknown key" error.

    Parameters
    ----------
    name : str
        The kind's name in a scenario's ``[reference]`` table.

    Returns
    -------
    callable
        The decorator; it returns the class it is applied to.

    Raises
    ------
    TrajectoryError
        When the decorator is applied: `name` is registered already for another class,
        or the class has no callable ``from_table``.
    """
    def register(cls):
        if name in KINDS and KINDS[name] is not cls:
            raise TrajectoryError(f"reference kind {name!r} is registered twice")
        if not callable(getattr(cls, "from_table", None)):
            raise TrajectoryError(f"reference kind {name!r} needs a from_table(r, n)")
        KINDS[name] = cls
        cls.kind = name
        return cls
    return register


class TrajectoryError(TwoDOFError, ValueError):
    """Inconsistent reference parameters (a scenario file reports it as a
    :class:`twodof.sim.scenario_spec.ScenarioError` naming the file)."""


#: 126 s^5 - 420 s^6 + 540 s^7 - 315 s^8 + 70 s^9: the order-9 polynomial from 0 to 1 on
#: [0, 1] with zero derivatives up to the 4th at both ends (assumption 5.1).
POLY9 = np.array([70.0, -315.0, 540.0, -420.0, 126.0, 0.0, 0.0, 0.0, 0.0, 0.0])


def _endpoints(ref):
    """Check and freeze `start` and `goal` of a move or step."""
    for f in ("start", "goal"):
        object.__setattr__(ref, f, _vec(getattr(ref, f), f))
    if ref.start.shape != ref.goal.shape:
        raise TrajectoryError("start and goal need the same number of joints")


def _flat(r):
    """(r, r', r'') of a piecewise-constant reference: zero derivatives."""
    z = np.zeros_like(r)
    return r, z, z.copy()


def _vec(x, name):
    a = np.atleast_1d(np.asarray(x, dtype=float))
    if a.ndim != 1 or not np.all(np.isfinite(a)):
        raise TrajectoryError(f"{name} must be a finite number or list of numbers, got {x!r}")
    return a


class Reference:
    """Base of the reference kinds: ``evaluate(t) -> (r, rd, rdd)``, each of shape
    (len(t), n).

    A subclass gives ``n``, :meth:`evaluate` and, where it is not the base's,
    :meth:`end_time` and :meth:`sinusoid`; a registered kind also a classmethod
    ``from_table(r, n)`` (:func:`reference_kind`).

    Attributes
    ----------
    n : int
        Number of joints.
    """

    n: int

    def evaluate(self, t):
        """The reference and its first two derivatives at times `t`.

        Parameters
        ----------
        t : float or array_like
            Times, s (a scalar is one time).

        Returns
        -------
        r, rd, rdd : ndarray, shape (len(t), n)
            r (rad or m), r' (rad/s or m/s) and r'' (rad/s² or m/s²) per time and joint.

        Raises
        ------
        NotImplementedError
            On the base class: a subclass implements it.
        """
        raise NotImplementedError

    def end_time(self) -> float:
        """Time after which the reference is constant (inf for periodic ones).

        The base's is 0 (constant from the start). The engine uses it for the "move"
        phase of a run's metrics (the phase ends at this time, if it is inside the run).

        Returns
        -------
        float
            s.
        """
        return 0.0

    def sinusoid(self):
        """(amplitude, ω in rad/s) per joint of a sine reference, for a design that tracks
        it with zero error (p_r = s² + ω², (3.52), (3.53)) and the sinusoid joint models
        (2.12); None for a reference that is no sine (the base's answer).

        Returns
        -------
        tuple of ndarray, or None
            (amplitude in rad or m, ω in rad/s), each of shape (n,); None for a
            reference that is no sine.

        References
        ----------
        Bisso (1999), (2.9)–(2.12), (3.52), (3.53).
        """
        return None


@reference_kind("hold")
@dataclass(frozen=True)
class Hold(Reference):
    """Constant set-point: r = value, r' = r'' = 0 at every t.

    In a scenario: ``[reference] kind = "hold"`` with ``value`` (rad or m, per joint).

    Attributes
    ----------
    value : float or array_like
        The set-point per joint, rad or m (a scalar is one joint); stored as a 1-D float
        array.

    Raises
    ------
    TrajectoryError
        `value` is not finite or not a number or 1-D list of numbers.
    """

    value: np.ndarray

    @classmethod
    def from_table(cls, r, n):
        """The hold of a ``[reference]`` table: its key ``value`` (rad or m).

        Parameters
        ----------
        r : twodof._tables.TableReader
            The ``[reference]`` table.
        n : int
            Joints: ``value`` is one number (every joint) or n numbers.

        Returns
        -------
        Hold

        Raises
        ------
        TwoDOFError
            The reader's error class (a ``ScenarioError`` for a scenario file): `value`
            missing, not a finite number, or a list of another length than n.
        """
        return cls(value=r.numbers("value", n))

    def __post_init__(self):
        object.__setattr__(self, "value", _vec(self.value, "value"))

    @property
    def n(self):
        """Number of joints: the size of `value`."""
        return self.value.size

    def evaluate(self, t):
        """r = value at every time, r' = r'' = 0.

        Parameters
        ----------
        t : float or array_like
            Times, s.

        Returns
        -------
        r, rd, rdd : ndarray, shape (len(t), n)
            rad (m), rad/s (m/s), rad/s² (m/s²).
        """
        t = np.atleast_1d(np.asarray(t, float))
        return _flat(np.broadcast_to(self.value, (t.size, self.n)).copy())


@dataclass(frozen=True)
class _FromTo(Reference):
    """A reference from `start` to `goal` (one value per joint, rad or m; TrajectoryError
    if either is not finite or they differ in size)."""

    start: np.ndarray
    goal: np.ndarray

    def __post_init__(self):
        _endpoints(self)

    @property
    def n(self):
        return self.start.size


@reference_kind("step")
@dataclass(frozen=True)
class Step(_FromTo):
    """Step from `start` to `goal` at t0: r = start for t < t0, goal for t ≥ t0.

    The derivatives returned are zero at every t (the step's impulse at t0 is not
    represented).

    In a scenario: ``[reference] kind = "step"`` with ``start``, ``goal`` (rad or m, per
    joint) and ``t0`` (s, ≥ 0, default 0).

    Attributes
    ----------
    start, goal : float or array_like
        Position before and from t0 on, rad or m per joint (stored as 1-D float arrays
        of the same size).
    t0 : float
        Time of the step, s.

    Raises
    ------
    TrajectoryError
        `start` or `goal` not finite, or of different sizes.
    """

    t0: float = 0.0

    @classmethod
    def from_table(cls, r, n):
        """The step of a ``[reference]`` table: ``start``, ``goal`` (rad or m) and ``t0``
        (s, ≥ 0, default 0).

        Parameters
        ----------
        r : twodof._tables.TableReader
            The ``[reference]`` table.
        n : int
            Joints: ``start`` and ``goal`` are one number (every joint) or n numbers.

        Returns
        -------
        Step

        Raises
        ------
        TwoDOFError
            The reader's error class (a ``ScenarioError`` for a scenario file): a key
            missing, not finite, of another length than n, or ``t0`` < 0.
        """
        return cls(start=r.numbers("start", n), goal=r.numbers("goal", n),
                   t0=r.number("t0", 0.0, nonneg=True))

    def end_time(self):
        """The step's time t0 (s): the reference is constant after it."""
        return self.t0

    def evaluate(self, t):
        """r = start for t < t0, goal for t ≥ t0; r' = r'' = 0 at every time.

        Parameters
        ----------
        t : float or array_like
            Times, s.

        Returns
        -------
        r, rd, rdd : ndarray, shape (len(t), n)
            rad (m), rad/s (m/s), rad/s² (m/s²).
        """
        t = np.atleast_1d(np.asarray(t, float))[:, None]
        return _flat(np.where(t >= self.t0, self.goal, self.start))


@dataclass(frozen=True)
class _Move(_FromTo):
    """A move from `start` at t0 to `goal` at tf (s, finite, t0 < tf) along the scalar
    profile s(τ), τ = (t − t0)/(tf − t0) of a subclass's ``_shape``; TrajectoryError
    otherwise."""

    t0: float
    tf: float

    def __post_init__(self):
        super().__post_init__()
        if not (math.isfinite(self.t0) and math.isfinite(self.tf)) or self.tf <= self.t0:
            raise TrajectoryError(f"a move needs t0 < tf, got t0 = {self.t0}, tf = {self.tf}")

    def end_time(self):
        """The end of the move, tf (s)."""
        return self.tf

    @classmethod
    def _args(cls, r, n):
        return dict(start=r.numbers("start", n), goal=r.numbers("goal", n),
                    t0=r.number("t0", 0.0, nonneg=True), tf=r.number("tf", positive=True))

    @classmethod
    def from_table(cls, r, n):
        """The move of a ``[reference]`` table: ``start``, ``goal`` (rad or m), ``t0``
        (s, ≥ 0, default 0) and ``tf`` (s, > t0).

        Parameters
        ----------
        r : twodof._tables.TableReader
            The ``[reference]`` table.
        n : int
            Joints: ``start`` and ``goal`` are one number (every joint) or n numbers.

        Returns
        -------
        Reference
            An instance of the class it is called on.

        Raises
        ------
        TwoDOFError
            The reader's error class (a ``ScenarioError`` for a scenario file): a key
            missing, not finite, of another length than n, ``t0`` < 0 or ``tf`` ≤ 0.
        TrajectoryError
            ``tf`` ≤ ``t0``.
        """
        return cls(**cls._args(r, n))

    def _shape(self, t):
        """s(τ) and its first two derivatives in τ ∈ [0, 1] (scalar profile)."""
        raise NotImplementedError

    def evaluate(self, t):
        """r = start + (goal − start) s(τ) with τ = (t − t0)/(tf − t0) clipped to [0, 1];
        r' and r'' are zero outside the open interval (t0, tf).

        Parameters
        ----------
        t : float or array_like
            Times, s.

        Returns
        -------
        r, rd, rdd : ndarray, shape (len(t), n)
            rad (m), rad/s (m/s), rad/s² (m/s²).
        """
        t = np.atleast_1d(np.asarray(t, float))
        T = self.tf - self.t0
        tau = np.clip((t - self.t0) / T, 0.0, 1.0)
        s, ds, dds = self._shape(tau)
        inside = ((t > self.t0) & (t < self.tf))[:, None]
        d = self.goal - self.start
        r = self.start + d * s[:, None]
        rd = np.where(inside, d * ds[:, None] / T, 0.0)
        rdd = np.where(inside, d * dds[:, None] / T ** 2, 0.0)
        return r, rd, rdd


@reference_kind("poly9")
@dataclass(frozen=True)
class Poly9(_Move):
    """Order-9 polynomial move from `start` (t ≤ t0) to `goal` (t ≥ tf) with zero
    velocity, acceleration, jerk and snap at both ends (assumption 5.1).

    The profile is s(τ) = 126 τ⁵ − 420 τ⁶ + 540 τ⁷ − 315 τ⁸ + 70 τ⁹ (:data:`POLY9`),
    τ = (t − t0)/(tf − t0).

    In a scenario: ``[reference] kind = "poly9"`` with ``start``, ``goal`` (rad or m, per
    joint), ``t0`` (s, ≥ 0, default 0) and ``tf`` (s, > t0).

    Attributes
    ----------
    start, goal : float or array_like
        Position before t0 and from tf on, rad or m per joint (stored as 1-D float
        arrays of the same size).
    t0, tf : float
        Start and end of the move, s (finite, t0 < tf).

    Raises
    ------
    TrajectoryError
        `start` or `goal` not finite or of different sizes; t0, tf not finite or
        tf ≤ t0.

    References
    ----------
    Bisso (1999), assumption 5.1 (sec. 5.3.2); the order-9 references of sec. 3.7.2
    and 5.3.4.
    """

    def _shape(self, tau):
        return (np.polyval(POLY9, tau), np.polyval(np.polyder(POLY9), tau),
                np.polyval(np.polyder(POLY9, 2), tau))


@reference_kind("lspb")
@dataclass(frozen=True)
class LSPB(_Move):
    """Linear segment with parabolic blends [Cra86]: constant acceleration for the
    first and last `blend` fraction of the move (0 < blend ≤ 0.5), constant
    velocity between.

    With T = tf − t0 and d = goal − start, the acceleration is ±d / (blend (1 − blend)
    T²) in the blends and the velocity between them d / ((1 − blend) T).

    In a scenario: ``[reference] kind = "lspb"`` with ``start``, ``goal`` (rad or m, per
    joint), ``t0`` (s, ≥ 0, default 0), ``tf`` (s, > t0) and ``blend`` (fraction of
    tf − t0, default 0.25).

    Attributes
    ----------
    start, goal : float or array_like
        Position before t0 and from tf on, rad or m per joint (stored as 1-D float
        arrays of the same size).
    t0, tf : float
        Start and end of the move, s (finite, t0 < tf).
    blend : float
        Duration of each parabolic blend as a fraction of tf − t0, in (0, 0.5].

    Raises
    ------
    TrajectoryError
        `start` or `goal` not finite or of different sizes; t0, tf not finite or
        tf ≤ t0; `blend` outside (0, 0.5].

    References
    ----------
    Craig (1986) [Cra86], the references of Bisso (1999), sec. 4.3.3, 4.4.3 and
    4.4.4.
    """

    blend: float = 0.25

    def __post_init__(self):
        super().__post_init__()
        if not (0.0 < self.blend <= 0.5):
            raise TrajectoryError(f"LSPB blend must be in (0, 0.5], got {self.blend}")

    @classmethod
    def from_table(cls, r, n):
        """The LSPB move of a ``[reference]`` table: ``start``, ``goal`` (rad or m),
        ``t0`` (s, ≥ 0, default 0), ``tf`` (s, > t0) and ``blend`` (default 0.25).

        Parameters
        ----------
        r : twodof._tables.TableReader
            The ``[reference]`` table.
        n : int
            Joints: ``start`` and ``goal`` are one number (every joint) or n numbers.

        Returns
        -------
        LSPB

        Raises
        ------
        TwoDOFError
            The reader's error class (a ``ScenarioError`` for a scenario file): a key
            missing, not finite, of another length than n, ``t0`` < 0 or ``tf`` ≤ 0.
        TrajectoryError
            ``tf`` ≤ ``t0``, or ``blend`` outside (0, 0.5].
        """
        return cls(**cls._args(r, n), blend=r.number("blend", 0.25))

    def _shape(self, tau):
        b = self.blend
        a = 1.0 / (b * (1.0 - b))      # normalized acceleration: s(1) = 1
        s = np.where(tau < b, 0.5 * a * tau ** 2,
                     np.where(tau <= 1 - b, a * b * (tau - b / 2), 1 - 0.5 * a * (1 - tau) ** 2))
        ds = np.where(tau < b, a * tau, np.where(tau <= 1 - b, a * b, a * (1 - tau)))
        dds = np.where(tau < b, a, np.where(tau <= 1 - b, 0.0, -a))
        return s, ds, dds


@reference_kind("sine")
@dataclass(frozen=True)
class Sine(Reference):
    """offset + A sin(ω t + φ) per joint (ω in rad/s).

    r' = A ω cos(ω t + φ), r'' = −A ω² sin(ω t + φ). A design in ``"sinusoid"`` mode
    takes A and ω from it (:meth:`sinusoid`).

    In a scenario: ``[reference] kind = "sine"`` with ``amplitude`` (rad or m),
    ``omega`` (rad/s, ≥ 0), ``phase`` (rad, default 0) and ``offset`` (rad or m,
    default 0), each per joint.

    Attributes
    ----------
    amplitude : float or array_like
        A per joint, rad or m; its size is the joint count.
    omega : float or array_like
        ω per joint, rad/s (one value for every joint, or one per joint).
    phase : float or array_like
        φ per joint, rad.
    offset : float or array_like
        Per joint, rad or m.

    Raises
    ------
    TrajectoryError
        A value not finite, or not a number or 1-D list of numbers.

    References
    ----------
    Bisso (1999), sec. 2.2.2 (the sinusoidal references of (2.9)–(2.12)) and
    (3.52)–(3.53) (p_r = s² + ω²).
    """

    amplitude: np.ndarray
    omega: np.ndarray
    phase: np.ndarray = 0.0
    offset: np.ndarray = 0.0

    def __post_init__(self):
        A = _vec(self.amplitude, "amplitude")
        n = A.size
        for f in ("omega", "phase", "offset"):
            v = np.broadcast_to(_vec(getattr(self, f), f), (n,)).copy()
            object.__setattr__(self, f, v)
        object.__setattr__(self, "amplitude", A)

    @property
    def n(self):
        """Number of joints: the size of `amplitude`."""
        return self.amplitude.size

    @classmethod
    def from_table(cls, r, n):
        """The sine of a ``[reference]`` table: ``amplitude`` (rad or m), ``omega`` (rad/s,
        ≥ 0), ``phase`` (rad, default 0) and ``offset`` (rad or m, default 0).

        Parameters
        ----------
        r : twodof._tables.TableReader
            The ``[reference]`` table.
        n : int
            Joints: each key is one number (every joint) or n numbers.

        Returns
        -------
        Sine

        Raises
        ------
        TwoDOFError
            The reader's error class (a ``ScenarioError`` for a scenario file): a key
            missing, not finite, of another length than n, or ``omega`` < 0.
        """
        return cls(amplitude=r.numbers("amplitude", n), omega=r.numbers("omega", n, nonneg=True),
                   phase=r.numbers("phase", n, default=np.zeros(n)),
                   offset=r.numbers("offset", n, default=np.zeros(n)))

    def sinusoid(self):
        """(amplitude, omega) per joint: rad or m, rad/s.

        Returns
        -------
        tuple of ndarray
            (`amplitude`, `omega`), each of shape (n,).
        """
        return self.amplitude, self.omega

    def end_time(self):
        """inf (periodic), or 0 when every amplitude is zero (constant)."""
        return math.inf if np.any(self.amplitude != 0) else 0.0

    def evaluate(self, t):
        """offset + A sin(ω t + φ), A ω cos(ω t + φ), −A ω² sin(ω t + φ) at times `t`.

        Parameters
        ----------
        t : float or array_like
            Times, s.

        Returns
        -------
        r, rd, rdd : ndarray, shape (len(t), n)
            rad (m), rad/s (m/s), rad/s² (m/s²).
        """
        t = np.atleast_1d(np.asarray(t, float))[:, None]
        ph = self.omega * t + self.phase
        A, w = self.amplitude, self.omega
        return (self.offset + A * np.sin(ph), A * w * np.cos(ph), -A * w * w * np.sin(ph))


@reference_kind("fourier")
@dataclass(frozen=True)
class Fourier(Reference):
    """The periodic excitation of Swevers et al. [SGDV97, (3)]: per joint i, with base
    frequency ω_f (rad/s, period 2π/ω_f) and N harmonics,

        r_i(t) = offset_i + Σ_l a_il/(l ω_f) sin(l ω_f t) − b_il/(l ω_f) cos(l ω_f t)

    so that r_i' = Σ_l a_il cos(l ω_f t) + b_il sin(l ω_f t): `a`, `b` are (n, N) speed
    amplitudes (rad/s or m/s). The sums run over l = 1 .. N.

    In a scenario: ``[reference] kind = "fourier"`` with ``omega`` (ω_f, rad/s, > 0, one
    number), ``offset`` (rad or m, per joint) and ``a``, ``b`` (n lists, one per joint, of
    N speed amplitudes each, rad/s or m/s; the same N on every joint).

    Attributes
    ----------
    omega : float
        The base frequency ω_f, rad/s (finite, > 0; a Python or numpy float or a Python
        int).
    offset : float or array_like
        offset_i per joint, rad or m; its size is the joint count.
    a, b : array_like, shape (n, N)
        Speed amplitudes of the cosine (a) and sine (b) terms of r', rad/s or m/s (N ≥ 1,
        the same shape for both).

    Raises
    ------
    TrajectoryError
        `omega` not a finite number > 0; `offset`, `a` or `b` not finite; `a` or `b`
        without one row per joint or without a harmonic; `a` and `b` of different
        shapes.

    References
    ----------
    [SGDV97] J. Swevers, C. Ganseman, D. B. Tükel, J. De Schutter, H. Van Brussel,
    Optimal robot excitation and identification, IEEE Trans. Robot. Autom. 13(5),
    730-740, 1997.
    """

    omega: float
    offset: np.ndarray
    a: np.ndarray
    b: np.ndarray

    def __post_init__(self):
        w = self.omega
        if isinstance(w, bool) or not isinstance(w, (int, float, np.floating)) or \
                not math.isfinite(w) or w <= 0:
            raise TrajectoryError(f"fourier omega must be a finite number > 0 (rad/s), got {w!r}")
        off = _vec(self.offset, "offset")
        arrs = []
        for f in ("a", "b"):
            v = np.atleast_2d(np.asarray(getattr(self, f), dtype=float))
            if v.ndim != 2 or v.shape[0] != off.size or v.shape[1] < 1 or \
                    not np.all(np.isfinite(v)):
                raise TrajectoryError(f"fourier {f} must be finite, one row of harmonics per "
                                      f"joint ({off.size}), got shape {v.shape}")
            arrs.append(v)
        if arrs[0].shape != arrs[1].shape:
            raise TrajectoryError("fourier a and b need the same number of harmonics")
        object.__setattr__(self, "omega", float(w))
        object.__setattr__(self, "offset", off)
        object.__setattr__(self, "a", arrs[0])
        object.__setattr__(self, "b", arrs[1])

    @property
    def n(self):
        """Number of joints: the size of `offset`."""
        return self.offset.size

    @classmethod
    def from_table(cls, r, n):
        """omega (rad/s), offset (n), a and b (n lists of N harmonics each).

        Parameters
        ----------
        r : twodof._tables.TableReader
            The ``[reference]`` table: ``omega`` (rad/s, > 0), ``offset`` (rad or m, one
            number or n), ``a`` and ``b`` (rad/s or m/s: n lists of N numbers each).
        n : int
            Joints.

        Returns
        -------
        Fourier

        Raises
        ------
        TwoDOFError
            The reader's error class (a ``ScenarioError`` for a scenario file): a key
            missing or not finite, ``omega`` ≤ 0, ``a`` or ``b`` not n lists of numbers,
            or joints with different numbers of harmonics within ``a`` or within ``b``.
        TrajectoryError
            ``a`` and ``b`` with different numbers of harmonics.
        """
        rows = {}
        for key in ("a", "b"):
            v = r.get(key)
            if not (isinstance(v, list) and len(v) == n and all(isinstance(x, list)
                                                                for x in v)):
                raise r._err(key, f"must be {n} lists (one per joint) of harmonic amplitudes")
            rows[key] = [r.numbers_value(key, x) for x in v]
            if len({x.size for x in rows[key]}) != 1:
                raise r._err(key, "every joint needs the same number of harmonics")
        return cls(omega=r.number("omega", positive=True), offset=r.numbers("offset", n),
                   a=np.array(rows["a"]), b=np.array(rows["b"]))

    @property
    def period(self) -> float:
        """The period 2π/ω_f, s."""
        return 2.0 * math.pi / self.omega

    def end_time(self):
        """inf (periodic), or 0 when every amplitude is zero (constant)."""
        return math.inf if np.any(self.a != 0) or np.any(self.b != 0) else 0.0

    def evaluate(self, t):
        """r, r' and r'' of the series at times `t` (the formulas of the class).

        Parameters
        ----------
        t : float or array_like
            Times, s.

        Returns
        -------
        r, rd, rdd : ndarray, shape (len(t), n)
            rad (m), rad/s (m/s), rad/s² (m/s²).
        """
        t = np.atleast_1d(np.asarray(t, float))
        lw = self.omega * np.arange(1, self.a.shape[1] + 1)          # (N,)
        ph = t[:, None] * lw                                          # (T, N)
        s, c = np.sin(ph), np.cos(ph)
        r = self.offset + s @ (self.a / lw).T - c @ (self.b / lw).T
        rd = c @ self.a.T + s @ self.b.T
        rdd = -s @ (self.a * lw).T + c @ (self.b * lw).T
        return r, rd, rdd


@dataclass(frozen=True)
class PerJoint(Reference):
    """One single-joint reference per joint (e.g. sines on 1, 2 and holds on 3, 4).

    Not a registered kind (no scenario table): built in Python. Its joints are those of
    its parts, in order. :meth:`sinusoid` is the base's (None), even when the parts are
    sines.

    Attributes
    ----------
    parts : tuple of Reference
        The references, in joint order (each may have several joints; not checked).
    """

    parts: tuple

    @property
    def n(self):
        """Number of joints: the sum of the parts'."""
        return sum(p.n for p in self.parts)

    def end_time(self):
        """The latest of the parts' end times, s."""
        return max(p.end_time() for p in self.parts)

    def evaluate(self, t):
        """The parts' r, r', r'' side by side, in joint order.

        Parameters
        ----------
        t : float or array_like
            Times, s.

        Returns
        -------
        r, rd, rdd : ndarray, shape (len(t), n)
            rad (m), rad/s (m/s), rad/s² (m/s²).
        """
        outs = [p.evaluate(t) for p in self.parts]
        return tuple(np.concatenate([o[i] for o in outs], axis=1) for i in range(3))
