"""The design, built in one place: a plant or a robot and the design choices give the
per-joint controllers, with one cache keyed by the inputs.

Every part of twodof that needs a joint's model or a joint's 2DOF controller asks this
module — the scenario's controller kinds, ``design-robot``, the design page, the
report, the run-time set-up — so that the same inputs give the same object, computed
once per process:

- :func:`models`: the decoupled joint models (2.8)/(2.12) of a robot, bounded over its
  joint box (:func:`twodof.linearize.joint_models`);
- :func:`plant`: the robust LQR 2DOF controller (3.52)–(3.61) of one plant c(s)/a(s)
  (:func:`twodof.design.lqr_2dof`);
- :func:`joints`: one controller per free joint of a robot, from its models;
- ``per_joint``: one value or one per joint, the door every per-joint weight passes.

Designs are pure functions of their inputs and immutable, so a cached one is the
object itself, never a copy. The cache holds the last :data:`CACHE_SIZE` results.
"""

from __future__ import annotations

import collections
import dataclasses
import threading

import numpy as np

from ._tables import per_joint
from .design import lqr_2dof
from .errors import DesignError, WeightError
from .linearize import joint_models

__all__ = ["per_joint", "models", "plant", "joints", "cached", "CACHE_SIZE"]

#: designs and joint models kept (least recently used dropped first)
CACHE_SIZE = 512

_CACHE: collections.OrderedDict = collections.OrderedDict()
_LOCK = threading.Lock()


def _freeze(x):
    """A hashable stand-in of a design input (arrays, dicts, robots) for the cache."""
    if isinstance(x, np.ndarray):
        return _freeze(x.tolist()) if x.ndim else _freeze(x.item())
    if isinstance(x, np.generic):
        return _freeze(x.item())
    if isinstance(x, dict) or hasattr(x, "items"):
        return tuple(sorted((k, _freeze(v)) for k, v in x.items()))
    if isinstance(x, (list, tuple)):
        return tuple(_freeze(v) for v in x)
    if hasattr(x, "design_key"):                                # a robot
        return ("robot", x.design_key())
    if isinstance(x, (int, float)) and not isinstance(x, bool):
        try:
            return ("num", float(x).hex())                      # 1 and 1.0 alike, -0.0 apart
        except OverflowError:
            return ("int", x)
    return x


def cached(fn, *args, **kwargs):
    """fn(*args, **kwargs) computed once per distinct input (a pure function of them).

    The key is `fn` with the arguments frozen to hashable stand-ins (arrays by their
    values, a number by its exact binary value, 1 and 1.0 alike, a robot by its
    ``design_key()``). The last :data:`CACHE_SIZE` results are kept, the least recently
    used dropped first; the cache is shared by the process's threads.

    Parameters
    ----------
    fn : callable
        A pure function of its arguments: its result is returned as it is, never copied,
        so it must be immutable.
    *args, **kwargs
        Its arguments: numbers, arrays, strings, sequences and dicts of them, robots.

    Returns
    -------
    object
        ``fn(*args, **kwargs)``, from the cache when an equal input was computed before.

    Raises
    ------
    Exception
        Whatever `fn` raises (a failed call is not cached).
    """
    key = (fn, _freeze(args), _freeze(kwargs))
    with _LOCK:
        hit = _CACHE.get(key)
        if hit is not None:
            _CACHE.move_to_end(key)
            return hit
    out = fn(*args, **kwargs)
    with _LOCK:
        _CACHE[key] = out
        while len(_CACHE) > CACHE_SIZE:
            _CACHE.popitem(last=False)
    return out


def models(robot, mode: str = "regulation", amplitudes=None, frequencies=None,
           progress=None) -> list:
    """The joint models (2.8) (mode "regulation") or (2.12) ("sinusoid") of `robot`, cached.

    :func:`twodof.linearize.joint_models` once per distinct robot and mode.

    Parameters
    ----------
    robot : RigidRobot
        A rigid robot with its nominal parameters (what the design knows).
    mode : {"regulation", "sinusoid"}
        Regulation (2.8): H̄ii s² + Ḡi, bounded over the joint box; sinusoid (2.12):
        the other joints following the sine reference.
    amplitudes, frequencies : array_like, shape (n,), optional
        For "sinusoid" only: the sine reference's amplitudes A_j, rad (m for a prismatic
        joint), and frequencies w_j, rad/s. Ignored for "regulation".
    progress : callable(fraction), optional
        Told how the bounding search goes (0 to 1) when it runs, or only 1.0 when the
        models are in the cache.

    Returns
    -------
    list of JointModel
        One per joint; each unpacks as ``num, den``.

    Raises
    ------
    LinearizeError
        Too many joints, an unknown mode, or sinusoid amplitudes and frequencies missing,
        of the wrong shape or not finite.

    References
    ----------
    Bisso (1999), sec. 2.2, (2.8), (2.12).
    """
    kw = {} if mode == "regulation" else dict(amplitudes=amplitudes, frequencies=frequencies)
    told = []

    def tell(frac):
        told.append(frac)
        progress(frac)
    out = _cached_by(("models", robot, mode, kw), lambda: joint_models(
        robot, mode, progress=None if progress is None else tell, **kw))
    if progress is not None and not told:
        progress(1.0)                       # from the cache: done at once
    return out


def _cached_by(key, make):
    """make() once per `key` (frozen): for calls whose extra arguments (a progress
    callback) are not inputs of the result."""
    return cached(_Keyed(key, make))


class _Keyed:
    """A zero-argument call that the cache keys by `key`, not by identity."""

    def __init__(self, key, make):
        self.key, self.make = _freeze(key), make

    def __call__(self):
        return self.make()

    def __hash__(self):
        return hash(self.key)

    def __eq__(self, other):
        return isinstance(other, _Keyed) and other.key == self.key


def plant(num, den, rho: float, sigma: float, **choices):
    """The robust LQR 2DOF controller (3.52)–(3.61) of the plant c(s)/a(s) = num/den, cached.

    :func:`twodof.design.lqr_2dof` once per distinct input (:func:`cached`).

    Parameters
    ----------
    num, den : array_like
        The plant's c(s) and a(s), highest power first; deg c < deg a, coprime (3.2).
    rho : float
        Output-error weight ρ > 0 of (3.44): larger is a faster closed loop.
    sigma : float
        Observer weight σ > 0 of (3.51): sets the observer poles (the loop shape).
    **choices
        :func:`twodof.design.lqr_2dof`'s keyword arguments: ``reference``, ``w0``
        (rad/s), ``poles``, ``delta_r``, ``a_bar``, ``observer_roots``, ``h_hat``.

    Returns
    -------
    Controller2DOF
        The design; the same object for the same input, immutable.

    Raises
    ------
    PlantError
        An improper plant, or c and a (or c and ā) not coprime.
    WeightError
        ρ or σ not a finite number > 0.
    DesignError
        An unknown choice, a sine reference without w0, or observer roots that are not
        n − 1 stable values.

    References
    ----------
    Bisso (1999), sec. 3.6.3, (3.52)–(3.61); Wolovich (1995).
    """
    return cached(lqr_2dof, num, den, rho, sigma, **choices)


def joints(plants, rho, sigma, *, names=None, reference="step", w0=None, **choices) -> list:
    """One robust LQR 2DOF controller (3.52)–(3.61) per joint, each by :func:`plant`.

    Parameters
    ----------
    plants : sequence of (num, den) or None
        Each joint's plant c(s)/a(s) (a JointModel unpacks as one), or None for a locked
        joint: it gets no controller.
    rho, sigma : float or array_like, shape (n,)
        Output-error weight (3.44) and observer weight (3.51): one for every joint or
        one per joint (``per_joint``).
    names : sequence of str, optional
        The joints' names: each controller is named by its joint (the first 64
        characters) and a failed design names the joint; default: joints by number
        and controllers as :func:`plant` names them.
    reference : str or sequence of str
        The reference modes tracked with zero error, "step", "ramp" or "sine": one for
        every joint or one per joint.
    w0 : float or array_like, shape (n,), optional
        The sine references' frequencies, rad/s: one or one per joint.
    **choices
        Passed to :func:`plant` for every joint (``poles``, ``a_bar``, ...).

    Returns
    -------
    list of Controller2DOF or None
        One per joint, None for a locked one.

    Raises
    ------
    DesignError
        `reference` neither one nor one per joint, or a joint's design failed (the
        message names the joint).
    WeightError
        `rho` or `sigma` neither one number nor one per joint (DesignError for `w0`).
    PlantError, WeightError
        A joint's plant or weight rejected by :func:`twodof.design.lqr_2dof`.

    References
    ----------
    Bisso (1999), sec. 3.6.3, (3.52)–(3.61).
    """
    n = len(plants)
    rho, sigma = per_joint(rho, n, "rho", WeightError), per_joint(sigma, n, "sigma", WeightError)
    refs = [reference] * n if isinstance(reference, str) else list(reference)
    if len(refs) != n:
        raise DesignError(f"reference must be one or {n} (one per joint), got {len(refs)}")
    w0s = [None] * n if w0 is None else per_joint(w0, n, "w0", DesignError)
    out = []
    for j, pl in enumerate(plants):
        if pl is None:
            out.append(None)
            continue
        name = names[j] if names is not None else None
        try:
            c = plant(*pl, rho[j], sigma[j], reference=refs[j],
                      w0=None if w0s[j] is None else float(w0s[j]), **choices)
        except DesignError as e:
            raise DesignError(f"joint {name or j + 1}: {e}") from None
        out.append(dataclasses.replace(c, name=name[:64]) if name else c)
    return out
