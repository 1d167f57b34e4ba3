"""One identification, end to end: log → base parameters → a consistent robot, checked.

:func:`identify` runs the steps of the other modules in order, reporting each to
`progress`, and refuses (IdentifyError, one line) what cannot give a trustworthy model:
a log that is not the robot's, a run that leaves combinations unresolved (named), torque
columns that fit another joint's dynamics better than their own (swapped columns).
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

__all__ = ["Identification", "identify", "POOR_R2", "GOOD_R2"]

#: a joint whose torque is explained this poorly (R²) makes identify look for swapped
#: torque columns ...
POOR_R2 = 0.5
#: ... and a swap that explains every joint this well is taken as the log's mistake
GOOD_R2 = 0.9


@dataclass(frozen=True, eq=False)
class Identification:
    """Everything one identification found (see :func:`identify`)."""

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
        return self.fit.robot

    @property
    def beta_nominal(self) -> np.ndarray:
        """The description's base parameters (its friction 0)."""
        return self.B.values(self.reg.theta(self.robot))


def _swap_check(prep, B, reg, est, origin):
    """An IdentifyError if some joint's torque is poorly explained and swapping two
    joints' torque columns explains them all well."""
    fit = torque_fit(prep, B, est.beta)
    if not np.any(fit.r2 < POOR_R2):
        return
    n = reg.n
    for i, j in itertools.combinations(range(n), 2):
        tau = prep.tau.copy()
        tau[:, [i, j]] = tau[:, [j, i]]
        p2 = replace(prep, tau=tau)
        try:
            e2 = estimate(p2, reg, B)
        except IdentifyError:
            continue
        r2 = torque_fit(p2, B, e2.beta).r2
        if np.all(r2[np.isfinite(r2)] >= GOOD_R2):
            names = reg.robot.joint_names
            raise IdentifyError(
                f"{origin}: the torques of joints {names[i]} and {names[j]} fit each "
                f"other's dynamics (R² {', '.join(f'{x:.2f}' for x in r2)}), not their own "
                f"(R² {', '.join(f'{x:.2f}' for x in fit.r2)}): the torque columns are in "
                "another joint order than the positions (check the log, or --columns tau=...)")


def identify(log, robot, *, columns=None, options: Options = Options(), validate=None,
             progress=None) -> Identification:
    """Identify `robot` (its kinematics and nominal inertia: a robot object) from `log`
    (a path, read by :func:`twodof.identify.logs.read_log` with `columns`, or a Log);
    `validate`: a second log (path or Log) to predict. `progress(stage, seconds)` is
    called after each stage."""
    t0 = time.perf_counter()
    times = {}

    def done(stage):
        times[stage] = time.perf_counter() - t0
        if progress:
            progress(stage, times[stage])
    reg = regressor(robot)
    lg = log if isinstance(log, Log) else read_log(log, robot, columns)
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
