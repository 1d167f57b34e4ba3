"""``twodof run``: a scenario's controllers, digital at the loop rate, in the
real-time loop against the scenario's robot simulated as hardware (the bench
experiment of sec. 4.4.4 without the bench)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from ..control import kinds
from ..control.digitize import from_digital
from ..ctrlfile import dumps
from ..sim.scenario import (ScenarioError, build_controllers, build_plant, design_plants,
                             entry_of, load_scenario)
from .hardware import SimulatedRobot
from .loop import ControlLoop
from .safety import SafetyError, SafetyPolicy

__all__ = ["prepare_run", "run_scenario", "safety_policy"]

#: the holding PD of the safe action "hold" when [safety] gives none: critically damped at
#: this bandwidth (rad/s) on each joint's design model, Kp = H w^2, Kd = 2 H w
HOLD_BANDWIDTH = 10.0


def safety_policy(scn, **overrides):
    """The scenario's [safety] with `overrides` (None values ignored); the holding PD
    defaults to HOLD_BANDWIDTH on the design models (H = a's s² coefficient / c(0)).

    Missed deadlines are not a fault unless [safety] `misses` or an override asks for
    it (SafetyPolicy's own default, 100, is for hardware): a scenario's robot is
    simulated and advances by T per cycle whatever the wall clock does, so a late cycle
    changes nothing in the run, while one stall of a loaded machine (100 ms on a shared
    CI runner) would end it. The misses are still counted and reported, and `twodof run`
    warns when more than 5 % of them were missed.

    Parameters
    ----------
    scn : Scenario
        The scenario: its [safety] table (or none) and, for the holding PD, its design
        models (:func:`twodof.sim.scenario.design_plants`).
    **overrides
        SafetyPolicy fields replacing [safety]'s: ``misses``, ``q_min``, ``q_max``
        (rad or m), ``qd_max`` (rad/s or m/s), ``stale``, ``action`` ("zero", "hold",
        "stop"), ``kp`` (N m/rad), ``kd`` (N m s/rad), ``hold_time`` (s); None values
        ignored.

    Returns
    -------
    SafetyPolicy
        Not yet checked against the robot: the loop does that (SafetyError) before its
        log is opened.

    Raises
    ------
    SafetyError
        An override that is not a SafetyPolicy field.
    ScenarioError, LinearizeError
        The design models of the holding PD cannot be made.
    """
    known = {f.name for f in dataclasses.fields(SafetyPolicy)}
    unknown = sorted(set(overrides) - known)
    if unknown:
        raise SafetyError(f"unknown safety settings {unknown}; known: {sorted(known)}")
    d = dict(scn.safety or {})
    d.update({k: v for k, v in overrides.items() if v is not None})
    d.setdefault("misses", 0)
    if "kp" not in d and d.get("action", "hold") == "hold":
        kp, kd = [], []
        for j, pl in enumerate(design_plants(scn)):
            if pl is None or j in scn.locked:
                kp.append(0.0)
                kd.append(0.0)
                continue
            num, den = pl
            H = float(den[0]) / float(num[-1])
            kp.append(H * HOLD_BANDWIDTH ** 2)
            kd.append(2 * H * HOLD_BANDWIDTH)
        d["kp"], d["kd"] = kp, kd
    return SafetyPolicy(**d)


def prepare_run(scenario, rate: float = 1000.0, controller: str = "2dof", log=None, umax=None):
    """The loop for one controller of a (rigid-robot) scenario, checked and ready.

    Controllers are made digital at T = 1/rate the way their kind runs in a
    scenario (the scenario's method for 2DOF, (B.4) for PD, (B.6) for PID); the
    plant advances by T per cycle in RK4 steps no longer than the scenario's dt.
    Returns (ControlLoop, Scenario).

    The simulated robot (:class:`~twodof.runtime.hardware.SimulatedRobot`) has the
    scenario's plant, events, locked joints, friction and sensors, and starts at
    [simulation] initial_q (default the reference at t = 0); with ``start = "rest"`` the
    controllers start holding it there (their states reset to the position and the
    gravity torque). The loop's ``design`` holds each joint's controller file text
    for the log.

    Parameters
    ----------
    scenario : str, path or Scenario
        As :func:`twodof.sim.scenario.load_scenario` takes it.
    rate : float
        The loop rate, Hz: T = 1/rate.
    controller : str
        The scenario's controller entry; a per-joint kind (a cascade runs only in
        `twodof simulate`).
    log : str or path, optional
        The log's path without suffix (the loop streams ``<log>.stream``, then writes
        ``.csv`` and ``.mat``); None: no log.
    umax : sequence of float, optional
        Per joint, the controllers' saturation ``|u|`` ≤ umax, N m (N); default the
        scenario's torque_limit (none: unlimited).

    Returns
    -------
    loop, scenario : ControlLoop, Scenario

    Raises
    ------
    ScenarioError
        An unknown scenario or entry, a cascade, a rate that is not a finite number
        > 0, or a design that fails.
    HardwareError
        The plant or its friction or sensors cannot be simulated as hardware.
    LoopError
        The loop refuses the controllers.

    References
    ----------
    Bisso (1999), sec. 4.4.4, appendix B, (B.4), (B.6), appendix C.
    """
    scn = load_scenario(scenario)
    if not kinds.get(entry_of(scn, controller).kind).per_joint:
        raise ScenarioError(f"{scn.origin}: [controllers.{controller}] is a cascade: it runs "
                            "analog in `twodof simulate`, not in the digital loop")
    if isinstance(rate, bool) or not (isinstance(rate, (int, float)) and math.isfinite(rate)
                                      and rate > 0):
        raise ScenarioError(f"rate must be a finite number > 0 (Hz), got {rate!r}")
    T = 1.0 / rate
    digital = build_controllers(scn, controller, sample_time=T)
    limits = scn.torque_limit if umax is None else umax
    ctrls = [None if d is None else
             from_digital(d, umax=float(limits[j]) if limits is not None else float("inf"))
             for j, d in enumerate(digital)]
    plant = build_plant(scn)
    r0 = scn.reference.evaluate([0.0])[0][0]
    q0 = np.asarray(r0 if scn.q0 is None else scn.q0, float)
    hw = SimulatedRobot(plant, T, substeps=max(1, int(round(T / scn.dt))), q0=q0,
                        locked=scn.locked, events=scn.events, friction=scn.friction,
                        sensors=scn.sensors)
    if scn.simulation.start == "rest":
        # as `twodof simulate` starts: the controllers held the robot at q0 before t = 0
        hold = getattr(plant, "rigid", plant).gravity(q0)   # a flexible robot's links
        for j, c in enumerate(ctrls):
            if c is not None:
                c.reset(float(q0[j]), float(q0[j]), float(hold[j]))
    loop = ControlLoop(hw, ctrls, rate, setpoint=scn.reference, log=log)
    loop.design = [None if d is None else dumps(d) for d in digital]
    return loop, scn


def run_scenario(scenario, rate: float = 1000.0, duration: float | None = None,
                 controller: str = "2dof", log=None, realtime: bool = True, umax=None,
                 **run_options):
    """Prepare and run (with the scenario's safety policy unless `safety` is given);
    returns (LoopReport, ControlLoop).

    :func:`prepare_run`, then :meth:`ControlLoop.run <twodof.runtime.loop.ControlLoop.run>`.

    Parameters
    ----------
    scenario : str, path or Scenario
        As :func:`twodof.sim.scenario.load_scenario` takes it.
    rate : float
        The loop rate, Hz.
    duration : float, optional
        Loop time, s (default the scenario's duration).
    controller : str
        The scenario's controller entry (a per-joint kind).
    log : str or path, optional
        The log's path without suffix; None: no log.
    realtime : bool
        Wait for the deadlines (True), or run the cycles back to back.
    umax : sequence of float, optional
        Per joint saturation, N m (N); default the scenario's torque_limit.
    **run_options
        More arguments of ControlLoop.run: ``safety`` (default :func:`safety_policy`
        of the scenario), ``start_delay``, ``on_start``, ``rt_priority``, ``cpu``,
        ``lock_memory``.

    Returns
    -------
    report, loop : LoopReport, ControlLoop

    Raises
    ------
    ScenarioError, HardwareError, LoopError
        As :func:`prepare_run`.
    RealtimeError, LogError, SafetyError
        As ControlLoop.run: a real-time request that cannot be right, a log that
        exists, a policy that cannot be applied.
    """
    loop, scn = prepare_run(scenario, rate, controller, log, umax)
    run_options.setdefault("safety", safety_policy(scn))
    return loop.run(duration or scn.duration, realtime=realtime, **run_options), loop
