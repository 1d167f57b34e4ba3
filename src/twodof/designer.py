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
- :func:`~twodof._tables.per_joint`: one value or one per joint, the door every per-joint weight passes.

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
from .errors import DesignError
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
    """fn(*args, **kwargs) computed once per distinct input (a pure function of them)."""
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
    """The joint models (2.8) (mode "regulation") or (2.12) ("sinusoid", with the sine
    reference's `amplitudes` (rad) and `frequencies` (rad/s)) of `robot`, a rigid robot
    (its nominal parameters: what the design knows). `progress(fraction)` hears how the
    bounding search goes when it runs, or only 1.0 when the models are in the cache."""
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
    """The robust LQR 2DOF controller (3.52)–(3.61) of the plant c(s)/a(s) = num/den
    with output-error weight `rho` and observer weight `sigma`; `choices` are
    :func:`twodof.design.lqr_2dof`'s (reference, w0, poles, delta_r, a_bar,
    observer_roots, h_hat, name)."""
    return cached(lqr_2dof, num, den, rho, sigma, **choices)


def joints(plants, rho, sigma, *, names=None, reference="step", w0=None, **choices) -> list:
    """One 2DOF controller per joint: `plants` a (num, den) per joint (None for a locked
    joint: no controller), `rho`, `sigma`, `reference` and `w0` one or one per joint
    (:func:`~twodof._tables.per_joint`); a joint's failed design names the joint."""
    n = len(plants)
    rho, sigma = per_joint(rho, n, "rho"), per_joint(sigma, n, "sigma")
    refs = [reference] * n if isinstance(reference, str) else list(reference)
    if len(refs) != n:
        raise DesignError(f"reference must be one or {n} (one per joint), got {len(refs)}")
    w0s = [None] * n if w0 is None else per_joint(w0, n, "w0")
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
