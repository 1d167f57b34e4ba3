"""Validation: how well an identified model predicts torques, and motion.

- On any log (the identification's own, or a second run's, ``--validate``): the torque
  Y β̂ predicted from the measured motion against the measured torque, both through the
  same filters (estimate.prepare), per joint: RMS of the error (N m) and
  R² = 1 − Σ e² / Σ (τ − τ̄)², over the rows the estimate uses.
- Along a run's reference: the identified robot simulated by the scenario the run came
  from (the engine: `twodof simulate`), its positions beside the logged ones; this is
  the only place identify calls the engine.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import TwoDOFError
from ..sim.scenario import load_scenario, simulate
from .regressor import IdentifyError

__all__ = ["TorqueFit", "torque_fit", "Motion", "simulated_beside"]


@dataclass(frozen=True, eq=False)
class TorqueFit:
    """Measured against predicted torque on the rows an estimate uses.

    Attributes
    ----------
    t : ndarray, shape (K,)
        The prepared log's (decimated) sample times, s.
    measured : ndarray, shape (K, n)
        The filtered torque, N m (N); nan where a row is not used.
    predicted : ndarray, shape (K, n)
        Y β on every sample, N m (N).
    rms : ndarray, shape (n,)
        Per joint, the RMS of measured − predicted over the rows used, N m (N); nan for
        a joint with fewer than 2 rows.
    r2 : ndarray, shape (n,)
        Per joint, R² = 1 − Σ e² / Σ (τ − τ̄)² over the rows used; nan for fewer than 2
        rows or a constant torque.
    origin : str
        The log's file, for messages.
    """

    t: np.ndarray            #: (K,)
    measured: np.ndarray     #: (K, n), nan where a row is not used
    predicted: np.ndarray    #: (K, n)
    rms: np.ndarray          #: (n,) N m
    r2: np.ndarray           #: (n,)
    origin: str = ""


def torque_fit(prep, B, beta, origin: str = "") -> TorqueFit:
    """Prediction Y β of a prepared log (estimate.prepare) against its torque.

    Parameters
    ----------
    prep : Prepared
        The prepared log (:func:`twodof.identify.estimate.prepare`).
    B : BaseParameters
        The base parameters β belongs to.
    beta : array_like, shape (b,)
        The base parameters' values (an estimate, or a robot's K θ).
    origin : str
        The log's file, kept in the result.

    Returns
    -------
    TorqueFit
    """
    pred = np.einsum("knb,b->kn", B.columns(prep.Y), np.asarray(beta, float))
    meas = np.where(prep.use, prep.tau, np.nan)
    n = meas.shape[1]
    rms, r2 = np.full(n, np.nan), np.full(n, np.nan)
    for j in range(n):
        m = prep.use[:, j]
        if m.sum() < 2:
            continue
        e = prep.tau[m, j] - pred[m, j]
        rms[j] = float(np.sqrt(np.mean(e * e)))
        var = float(np.sum((prep.tau[m, j] - prep.tau[m, j].mean()) ** 2))
        r2[j] = 1.0 - float(e @ e) / var if var > 0 else np.nan
    return TorqueFit(t=prep.t, measured=meas, predicted=pred, rms=rms, r2=r2, origin=origin)


@dataclass(frozen=True, eq=False)
class Motion:
    """The identified robot simulated along a run's reference, beside the run's log.

    Attributes
    ----------
    t : ndarray, shape (N,)
        The log's sample times that the simulation covers, s.
    q_log : ndarray, shape (N, n)
        The logged positions there, rad (m).
    q_sim : ndarray, shape (N, n)
        The simulated positions, linearly interpolated to those times, rad (m).
    rms : ndarray, shape (n,)
        Per joint, the RMS of q_sim − q_log, rad (m).
    scenario : str
        The scenario simulated.
    controller : str
        Its controller entry.
    """

    t: np.ndarray
    q_log: np.ndarray
    q_sim: np.ndarray
    rms: np.ndarray          #: (n,) rad or m
    scenario: str
    controller: str


def simulated_beside(scenario, controller: str, log) -> Motion:
    """Simulate `scenario` (a path: its [robot] the identified robot) with its entry
    `controller` for the log's duration, and compare positions on the log's samples.

    The run lasts until the log's last time stamp or the scenario's duration, whichever
    is first, and is compared on the log's samples up to its end: the log's time is taken
    to count from the scenario's start (t = 0).

    Parameters
    ----------
    scenario : str or Path
        The identified scenario (:func:`twodof.identify.output.scenario_text`).
    controller : str
        Its controller entry to simulate.
    log : Log
        The run's log (:class:`twodof.identify.logs.Log`).

    Returns
    -------
    Motion

    Raises
    ------
    IdentifyError
        The scenario does not load or its simulation fails (any twodof error, its first
        line).
    """
    try:
        scn = load_scenario(scenario)
        dur = min(float(log.t[-1]), scn.duration)
        res = simulate(scn, controller, on_diverge="mark", duration=dur)
    except TwoDOFError as e:
        raise IdentifyError(f"validation run of {scenario}: {str(e).splitlines()[0]}") from None
    t = np.asarray(res.t, float)
    keep = log.t <= t[-1] + 1e-12
    qs = np.column_stack([np.interp(log.t[keep], t, res.q[:, j]) for j in range(res.q.shape[1])])
    ql = log.q[keep]
    return Motion(t=log.t[keep], q_log=ql, q_sim=qs,
                  rms=np.sqrt(np.mean((qs - ql) ** 2, axis=0)), scenario=str(scenario),
                  controller=controller)
