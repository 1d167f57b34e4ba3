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
    joints.

    :mod:`twodof.sim.core` with the kind's ``prepare`` and ``dynamics`` inlined
    (:func:`twodof.specialize.specialized`): the copy is written to the cache
    directory and imported on first use, kept per (kind, flexible, n) for the
    process; numba compiles it at its first call (tens of seconds) and caches the
    machine code on disk for the next processes.

    Parameters
    ----------
    kind : RobotKind
        The robot kind (:class:`~twodof.robots.registry.RobotKind`).
    flexible : bool
        The flexible-joint plant form (2.17)–(2.19): rotor states beside the links.
    n : int
        The number of joints, fixed in the compiled code; 0: not fixed.

    Returns
    -------
    module
        The engine, with ``run_serial`` and ``run_parallel`` (one call integrates one
        segment of a run, :func:`twodof.sim.core.run_serial`).
    """
    return specialized(_TEMPLATE, kind, role="engine", entry=None,
                       flexible=flexible, n=n, what="the simulation engine")
