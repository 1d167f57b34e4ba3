"""A robot kind's compiled evaluator of H(q) and b = C(q, q') q' + G(q), (2.1): a
template that :mod:`twodof.specialize` compiles once per kind, with the kind's
``prepare`` and ``dynamics`` (:mod:`twodof.robots.registry`) in place of the two lines
marked ``SPECIALIZE``. :meth:`twodof.robots.base.RigidRobot.terms` calls it.

It belongs to the robots, not to the simulator: evaluating a model needs no engine.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange

from twodof.robots.registry import template_dynamics as _dynamics  # SPECIALIZE
from twodof.robots.registry import template_prepare as _prepare  # SPECIALIZE

__all__ = ["eval_terms", "eval_terms_parallel"]


@njit(cache=True)
def eval_terms(P, t, X, H, b, nconst):
    """H and b for M states one after the other (rows of P, t, X = (q, q')): a few
    states, where waking numba's threads would cost more than the work."""
    c = np.empty(nconst)
    for m in range(X.shape[0]):
        _prepare(P[m], c)
        _dynamics(c, t[m], X[m], H[m], b[m])


@njit(cache=True, parallel=True)
def eval_terms_parallel(P, t, X, H, b, nconst):
    """As :func:`eval_terms`, the states spread over numba's threads (large batches)."""
    for m in prange(X.shape[0]):
        c = np.empty(nconst)
        _prepare(P[m], c)
        _dynamics(c, t[m], X[m], H[m], b[m])
