"""Compile ahead: the engines a set of scenarios needs, before their first real run.

A robot kind's compiled code (its simulation engine, the run-time loop's cycle, its
dynamics evaluator: :mod:`twodof.specialize`) is built at its first use and cached on
disk; that first use takes 10-60 s. :func:`warm` makes each one a scenario needs by
running the scenario for a few steps with each of its controllers (and, for per-joint
controllers, a few cycles of the run-time loop), one process per engine, so that two
engines compile side by side on two cores.
"""

from __future__ import annotations

import os
import time
from concurrent.futures import ProcessPoolExecutor, as_completed

from .control import kinds
from .runtime.run import prepare_run
from .sim.scenario import build_plant, load_scenario, simulate

__all__ = ["plan", "warm", "warm_one"]


def plan(scenarios) -> list:
    """[(engine key, scenario name)]: one scenario for each distinct engine (robot kind,
    plant form, joint count) of `scenarios` (names or paths), in their order.

    Parameters
    ----------
    scenarios : iterable of str or path
        Shipped scenario names or scenario files.

    Returns
    -------
    list of (tuple, str)
        ((robot kind's key, flexible, joint count), the first scenario given that
        needs that engine).

    Raises
    ------
    ScenarioError
        A scenario that is unknown or malformed.
    RobotError
        A scenario's robot that cannot be loaded.
    """
    seen, out = set(), []
    for name in scenarios:
        scn = load_scenario(name)
        robot = build_plant(scn)
        key = (robot.kind.key, bool(robot.FLEXIBLE), robot.n)
        if key not in seen:
            seen.add(key)
            out.append((key, name))
    return out


def warm_one(scenario) -> float:
    """Run `scenario` with each controller (metrics only: once compiled, a run takes
    milliseconds), and the run-time loop for a few cycles (per-joint controllers): every
    compiled piece its runs use is then in the cache. Returns the seconds it took.

    The loop runs 5 ms of loop time at 1 kHz back to back, with the first per-joint
    controller entry; divergence in the simulations is marked, not raised.

    Parameters
    ----------
    scenario : str or path
        A shipped scenario's name or a scenario file.

    Returns
    -------
    float
        The wall-clock time it took, s.

    Raises
    ------
    ScenarioError
        An unknown or malformed scenario, or a design that fails.
    """
    t0 = time.monotonic()
    scn = load_scenario(scenario)
    for entry in scn.controllers:
        simulate(scn, entry, metrics_only=True, on_diverge="mark")
    loopable = [e for e, c in scn.controllers.items() if kinds.get(c.kind).per_joint]
    if loopable:
        loop, _ = prepare_run(scn, rate=1000.0, controller=loopable[0])
        loop.run(0.005, realtime=False)
    return time.monotonic() - t0


def warm(scenarios, jobs: int | None = None, progress=None) -> list:
    """Compile what `scenarios` need, `jobs` processes at a time (default: the CPUs this
    process may use, at most 4); `progress(done, total, scenario, seconds)` after each.
    Returns [(scenario, seconds)].

    One :func:`warm_one` per distinct engine (:func:`plan`), each in a process of its
    own, so that two engines compile side by side on two cores.

    Parameters
    ----------
    scenarios : iterable of str or path
        Shipped scenario names or scenario files.
    jobs : int, optional
        Processes at a time (default: the CPUs this process may use, at most 4).
    progress : callable(done, total, scenario, seconds), optional
        Called as each engine is done: the count done, the count to do, its scenario
        and its wall-clock time (s).

    Returns
    -------
    list of (str, float)
        (scenario, seconds) per engine, in the order they finished.

    Raises
    ------
    ScenarioError, RobotError
        As :func:`plan`, or :func:`warm_one` in a worker (re-raised here).
    """
    todo = [name for _, name in plan(scenarios)]
    jobs = jobs or max(1, min(4, len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity")
                              else (os.cpu_count() or 1)))
    out = []
    with ProcessPoolExecutor(max_workers=min(jobs, max(len(todo), 1))) as pool:
        futures = {pool.submit(warm_one, name): name for name in todo}
        for f in as_completed(futures):
            out.append((futures[f], f.result()))
            if progress is not None:
                progress(len(out), len(todo), futures[f], out[-1][1])
    return out
