"""One identification, end to end: log → base parameters → a consistent robot, checked.

:func:`identify` runs the steps of the other modules in order, reporting each to
`progress`, and refuses (IdentifyError, one line) what cannot give a trustworthy model:
a log that is not the robot's, a run that leaves combinations unresolved (named), torque
columns that fit another joint's dynamics better than their own (swapped columns), a log
shorter than one period of the excitation it ran (``period``).
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass, field, replace

import numpy as np

from .base import BaseParameters, base_parameters
from .consistent import Consistent, consistent
from .estimate import Estimate, Options, Prepared, estimate, prepare
from .logs import Log, read_log
from .regressor import IdentifyError, Regressor, regressor
from .validate import TorqueFit, torque_fit

__all__ = ["Identification", "identify", "SWAP_GAIN"]

#: a swap of two torque columns that makes both joints' residuals this many times smaller
#: is taken as the log's mistake
SWAP_GAIN = 3.0


@dataclass(frozen=True, eq=False)
class Identification:
    """Everything one identification found (see :func:`identify`).

    Parameters
    ----------
    robot : RigidRobot
        The description identified from.
    reg : Regressor
        Its regressor.
    log : Log
        The run's log.
    options : Options
        The estimation's options.
    prep : Prepared
        The filtered, differentiated, decimated samples.
    B : BaseParameters
        The base parameters.
    est : Estimate
        The weighted least-squares estimate with its covariance.
    fit : Consistent
        The physically consistent robot nearest to it.
    fit_log : TorqueFit
        Measured against predicted torque on the log.
    validation : TorqueFit, optional
        The same on a second log.
    validation_log : Log, optional
        That log.
    seconds : dict
        Stage -> s it took.
    """

    robot: object            #: the description given (nominal parameters, kinematics)
    reg: Regressor
    log: Log
    options: Options
    prep: Prepared
    B: BaseParameters
    est: Estimate
    fit: Consistent          #: the identified robot
    fit_log: TorqueFit       #: torque prediction on the identification log
    validation: TorqueFit | None = None
    validation_log: Log | None = None
    seconds: dict = field(default_factory=dict)

    @property
    def identified(self):
        """The identified, physically consistent robot (``fit.robot``)."""
        return self.fit.robot

    @property
    def beta_nominal(self) -> np.ndarray:
        """The description's base parameters (its friction 0)."""
        return self.B.values(self.reg.theta(self.robot))


def _swap_check(prep, B, reg, est, origin):
    """An IdentifyError if swapping two joints' torque columns makes both joints'
    residuals SWAP_GAIN times smaller: the log's torques are in another joint order than
    its positions."""
    base = torque_fit(prep, B, est.beta)
    n = reg.n
    for i, j in itertools.combinations(range(n), 2):
        if not (prep.use[:, i].any() and prep.use[:, j].any()):
            continue
        order = list(range(n))
        order[i], order[j] = j, i
        p2 = prep.with_torque_order(order)
        try:
            e2 = estimate(p2, reg, B)
        except IdentifyError:
            continue
        f2 = torque_fit(p2, B, e2.beta)
        if f2.rms[i] * SWAP_GAIN < base.rms[i] and f2.rms[j] * SWAP_GAIN < base.rms[j]:
            names = reg.robot.joint_names
            raise IdentifyError(
                f"{origin}: the torques of joints {names[i]} and {names[j]} fit each other's "
                f"dynamics (RMS error {f2.rms[i]:.3g}, {f2.rms[j]:.3g} N m swapped, "
                f"{base.rms[i]:.3g}, {base.rms[j]:.3g} N m as given): the torque columns are "
                "in another joint order than the positions (check the log, or --columns "
                "tau=...)")


def identify(log, robot, *, columns=None, options: Options = Options(), validate=None,
             progress=None, period: float | None = None) -> Identification:
    """Identify `robot` (its kinematics and nominal inertia: a robot object) from `log`
    (a path, read by :func:`twodof.identify.logs.read_log` with `columns`, or a Log);
    `validate`: a second log (path or Log) to predict; `period` (s): the excitation's,
    which the log must cover. `progress(stage, seconds)` is called after each stage.

    Parameters
    ----------
    log : str, Path or Log
        The run's log.
    robot : RigidRobot
        The description: its kinematics and nominal inertia.
    columns : str, optional
        Which CSV columns hold t, q and tau (``"t=time; q=pos1,pos2; tau=trq1,trq2"``).
    options : Options
        Filters, decimation, how the torque was held, the slow-sample weighting.
    validate : str, Path or Log, optional
        A second log to predict.
    progress : callable, optional
        ``progress(stage, seconds)``.
    period : float, optional
        The excitation's period, s.

    Returns
    -------
    Identification

    Raises
    ------
    IdentifyError
        A malformed log (a column missing or duplicated, NaN, time not increasing at a
        fixed rate), another robot's joint count, a log shorter than the period or the
        filters' start-up, or a run that leaves a base parameter unresolved (named).

    References
    ----------
    Gautier (1990) for the base parameters; Gautier and Khalil (1992) for the excitation
    criterion; Swevers et al. (1997) for the Fourier trajectories; Rucker and Wensing (2022)
    for the consistent robot.
    """
    t0 = time.perf_counter()
    times = {}

    def done(stage):
        times[stage] = time.perf_counter() - t0
        if progress:
            progress(stage, times[stage])
    reg = regressor(robot)
    lg = log if isinstance(log, Log) else read_log(log, robot, columns)
    if period is not None and lg.duration < period:
        raise IdentifyError(f"{lg.origin}: {lg.duration:.4g} s of log, less than one period "
                            f"({period:.4g} s) of the excitation: a run of whole periods")
    done("read")
    prep = prepare(lg, reg, options)
    done("filtered")
    B = base_parameters(reg, held=prep.held)
    done("base parameters")
    est = estimate(prep, reg, B)
    _swap_check(prep, B, reg, est, lg.origin)
    done("estimated")
    fit = consistent(est.beta, est.cov, B, robot)
    done("consistent")
    vlog = vfit = None
    if validate is not None:
        vlog = validate if isinstance(validate, Log) else read_log(validate, robot, columns)
        vprep = prepare(vlog, reg, replace(options, cutoff=prep.cutoff))
        vfit = torque_fit(vprep, B, est.beta, origin=vlog.origin)
        done("validated")
    return Identification(robot=robot, reg=reg, log=lg, options=options, prep=prep, B=B,
                          est=est, fit=fit, fit_log=torque_fit(prep, B, est.beta, lg.origin),
                          validation=vfit, validation_log=vlog, seconds=times)
