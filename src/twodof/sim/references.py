"""Reference trajectories with their derivatives, per joint.

Each reference maps times t (s) to (r, r', r'') of shape (len(t), n). All
are vectorized numpy; the engine samples them once on its time grid.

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
    """Class decorator: register a Reference subclass (with ``from_table``) as `name`."""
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
    """Inconsistent reference parameters."""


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
    """Base: ``evaluate(t) -> (r, rd, rdd)``, each of shape (len(t), n)."""

    n: int

    def evaluate(self, t):
        raise NotImplementedError

    def end_time(self) -> float:
        """Time after which the reference is constant (inf for periodic ones)."""
        return 0.0

    def sinusoid(self):
        """(amplitude, ω in rad/s) per joint of a sine reference, for a design that tracks
        it with zero error (p_r = s² + ω², (3.53)) and the sinusoid joint models (2.12);
        None for a reference that is no sine."""
        return None


@reference_kind("hold")
@dataclass(frozen=True)
class Hold(Reference):
    """Constant set-point."""

    value: np.ndarray

    @classmethod
    def from_table(cls, r, n):
        return cls(value=r.numbers("value", n))

    def __post_init__(self):
        object.__setattr__(self, "value", _vec(self.value, "value"))

    @property
    def n(self):
        return self.value.size

    def evaluate(self, t):
        t = np.atleast_1d(np.asarray(t, float))
        return _flat(np.broadcast_to(self.value, (t.size, self.n)).copy())


@dataclass(frozen=True)
class _FromTo(Reference):
    """A reference from `start` to `goal` (one value per joint)."""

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
    """Step from `start` to `goal` at t0 (derivatives are zero except at t0)."""

    t0: float = 0.0

    @classmethod
    def from_table(cls, r, n):
        return cls(start=r.numbers("start", n), goal=r.numbers("goal", n),
                   t0=r.number("t0", 0.0, nonneg=True))

    def end_time(self):
        return self.t0

    def evaluate(self, t):
        t = np.atleast_1d(np.asarray(t, float))[:, None]
        return _flat(np.where(t >= self.t0, self.goal, self.start))


@dataclass(frozen=True)
class _Move(_FromTo):
    t0: float
    tf: float

    def __post_init__(self):
        super().__post_init__()
        if not (math.isfinite(self.t0) and math.isfinite(self.tf)) or self.tf <= self.t0:
            raise TrajectoryError(f"a move needs t0 < tf, got t0 = {self.t0}, tf = {self.tf}")

    def end_time(self):
        return self.tf

    @classmethod
    def _args(cls, r, n):
        return dict(start=r.numbers("start", n), goal=r.numbers("goal", n),
                    t0=r.number("t0", 0.0, nonneg=True), tf=r.number("tf", positive=True))

    @classmethod
    def from_table(cls, r, n):
        return cls(**cls._args(r, n))

    def _shape(self, t):
        """s(τ) and its first two derivatives in τ ∈ [0, 1] (scalar profile)."""
        raise NotImplementedError

    def evaluate(self, t):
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
    velocity, acceleration, jerk and snap at both ends (assumption 5.1)."""

    def _shape(self, tau):
        return (np.polyval(POLY9, tau), np.polyval(np.polyder(POLY9), tau),
                np.polyval(np.polyder(POLY9, 2), tau))


@reference_kind("lspb")
@dataclass(frozen=True)
class LSPB(_Move):
    """Linear segment with parabolic blends [Cra86]: constant acceleration for the
    first and last `blend` fraction of the move (0 < blend ≤ 0.5), constant
    velocity between."""

    blend: float = 0.25

    def __post_init__(self):
        super().__post_init__()
        if not (0.0 < self.blend <= 0.5):
            raise TrajectoryError(f"LSPB blend must be in (0, 0.5], got {self.blend}")

    @classmethod
    def from_table(cls, r, n):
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
    """offset + A sin(ω t + φ) per joint (ω in rad/s)."""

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
        return self.amplitude.size

    @classmethod
    def from_table(cls, r, n):
        return cls(amplitude=r.numbers("amplitude", n), omega=r.numbers("omega", n, nonneg=True),
                   phase=r.numbers("phase", n, default=np.zeros(n)),
                   offset=r.numbers("offset", n, default=np.zeros(n)))

    def sinusoid(self):
        return self.amplitude, self.omega

    def end_time(self):
        return math.inf if np.any(self.amplitude != 0) else 0.0

    def evaluate(self, t):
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
    amplitudes (rad/s or m/s).

    [SGDV97] J. Swevers, C. Ganseman, D. B. Tükel, J. De Schutter, H. Van Brussel,
    Optimal robot excitation and identification, IEEE Trans. Robot. Autom. 13(5),
    730-740, 1997."""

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
        return self.offset.size

    @classmethod
    def from_table(cls, r, n):
        """omega (rad/s), offset (n), a and b (n lists of N harmonics each)."""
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
        return 2.0 * math.pi / self.omega

    def end_time(self):
        return math.inf if np.any(self.a != 0) or np.any(self.b != 0) else 0.0

    def evaluate(self, t):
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
    """One single-joint reference per joint (e.g. sines on 1, 2 and holds on 3, 4)."""

    parts: tuple

    @property
    def n(self):
        return sum(p.n for p in self.parts)

    def end_time(self):
        return max(p.end_time() for p in self.parts)

    def evaluate(self, t):
        outs = [p.evaluate(t) for p in self.parts]
        return tuple(np.concatenate([o[i] for o in outs], axis=1) for i in range(3))
