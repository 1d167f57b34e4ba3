"""The simulation engine compiled for one robot kind: sim/core.py specialized by
:mod:`twodof.specialize` (the kind's ``prepare`` and ``dynamics`` inlined into the
integrator, the plant form and the joint count fixed)."""

from __future__ import annotations

from pathlib import Path

from ..robots.registry import RobotKind
from ..specialize import cache_dir, specialized

__all__ = ["engine_for", "cache_dir"]

_TEMPLATE = Path(__file__).with_name("core.py")


def engine_for(kind: RobotKind, flexible: bool = False, n: int = 0):
    """The compiled-engine module (run_serial, run_parallel) of a robot kind with n
    joints."""
    return specialized(_TEMPLATE, kind, role="engine", entry="_integrate",
                       flexible=flexible, n=n, what="the simulation engine")
