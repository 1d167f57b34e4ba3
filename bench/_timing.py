"""Timing shared by the benchmarks: min and median of several rounds."""

from __future__ import annotations

import time

import numpy as np


def timed(fn, rounds):
    """(min s, median s, the last result) of `rounds` calls of fn()."""
    ts, out = [], None
    for _ in range(rounds):
        t0 = time.perf_counter()
        out = fn()
        ts.append(time.perf_counter() - t0)
    return min(ts), float(np.median(ts)), out
