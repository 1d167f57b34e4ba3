"""Timing shared by the benchmarks: min and median of several rounds, in process CPU
time and in wall time.

Process CPU time (``time.process_time``: every thread of this process) is what the
computation costs; on a machine shared with other jobs the wall time also holds the
time this process waited for a core, so the two differ by the machine's load. A batch
run on all cores costs its CPU time summed over the cores."""

from __future__ import annotations

import os
import time
from typing import NamedTuple

import numpy as np


class Timing(NamedTuple):
    """Seconds: CPU (this process) and wall, min and median over the rounds; the last
    round's result."""

    cpu_min: float
    cpu_med: float
    wall_min: float
    wall_med: float
    out: object = None


def measure(fn, rounds) -> Timing:
    """`rounds` calls of fn(), each timed in process CPU time and wall time."""
    cpu, wall, out = [], [], None
    for _ in range(rounds):
        c0, w0 = time.process_time(), time.perf_counter()
        out = fn()
        wall.append(time.perf_counter() - w0)
        cpu.append(time.process_time() - c0)
    return Timing(min(cpu), float(np.median(cpu)), min(wall), float(np.median(wall)), out)


def timed(fn, rounds):
    """(min s, median s, the last result) of `rounds` calls of fn(), wall time."""
    t = measure(fn, rounds)
    return t.wall_min, t.wall_med, t.out


def load_average() -> str:
    """The machine's 1, 5, 15-minute load averages, for the printout."""
    try:
        return ", ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        return "unknown"


def interleaved(fns: dict, rounds) -> dict:
    """measure() of several functions in alternating rounds (the order rotated each
    round), so that a change of the machine's speed or load during the run falls on all
    of them alike: name -> Timing."""
    names = list(fns)
    cpu = {k: [] for k in names}
    wall = {k: [] for k in names}
    out = {}
    for r in range(rounds):
        for k in names[r % len(names):] + names[:r % len(names)]:
            c0, w0 = time.process_time(), time.perf_counter()
            out[k] = fns[k]()
            wall[k].append(time.perf_counter() - w0)
            cpu[k].append(time.process_time() - c0)
    return {k: Timing(min(cpu[k]), float(np.median(cpu[k])), min(wall[k]),
                      float(np.median(wall[k])), out[k]) for k in names}
