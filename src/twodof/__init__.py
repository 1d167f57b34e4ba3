"""twodof: position control of robot manipulators with LQR-optimal
Two-Degree-of-Freedom polynomial controllers (Bisso, UFSC 1999; [Wol95]).

Public API
----------
lqr_2dof, place_2dof, robust_2dof    2DOF designs (3.38)–(3.61)
lqr_poles, observer_poles            the LQR poles (3.50), (3.51)
PD, PID                              baselines (sec. 3.7.1, (B.5))
loop, margins                        loop analysis (sec. 3.3–3.5)
joint_models                         linear joint models (2.8), (2.12)
robots.load                          robot models
simulate, sim.simulate_system        nonlinear simulation of scenarios / closed loops
discretize                           digital controllers, Table B.1
"""

from . import robots, sim
from .analysis import loop, margins
from .discrete import DigitalController, discretize
from .design import (Controller2DOF, DesignData, PolynomialController, lqr_2dof, lqr_factor,
                     lqr_poles, observer_factor, observer_poles, place_2dof, robust_2dof)
from .errors import (AccuracyWarning, DesignError, PlantError, PolynomialError, TwoDOFError,
                     WeightError)
from .linearize import JointModel, joint_models
from .pid import PD, PID
from .sim import simulate
from .tf import TransferFunction

__version__ = "0.1.0"

__all__ = [
    "lqr_2dof", "place_2dof", "robust_2dof", "lqr_poles", "lqr_factor", "observer_poles",
    "observer_factor", "Controller2DOF", "PolynomialController", "DesignData", "PD", "PID",
    "loop", "margins", "joint_models", "JointModel", "robots", "TransferFunction", "sim",
    "simulate", "discretize", "DigitalController",
    "TwoDOFError", "PolynomialError", "PlantError", "WeightError", "DesignError",
    "AccuracyWarning", "__version__",
]
