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

The names are imported when first used (PEP 562), so ``import twodof`` and
the command line start in milliseconds, before numpy, scipy and numba load.
"""

from __future__ import annotations

import importlib

__version__ = "0.2.0"

_LAZY = {
    "lqr_2dof": "design", "place_2dof": "design", "robust_2dof": "design",
    "lqr_poles": "design", "lqr_factor": "design", "observer_poles": "design",
    "observer_factor": "design", "Controller2DOF": "design",
    "PolynomialController": "design", "DesignData": "design",
    "PD": "pid", "PID": "pid",
    "loop": "analysis", "margins": "analysis",
    "joint_models": "linearize", "JointModel": "linearize",
    "TransferFunction": "tf",
    "simulate": "sim", "discretize": "control.digitize", "DigitalController": "control.digitize",
    "TwoDOFError": "errors", "PolynomialError": "errors", "PlantError": "errors",
    "WeightError": "errors", "DesignError": "errors", "AccuracyWarning": "errors",
}
_SUBMODULES = ("robots", "sim", "analysis", "poly", "design", "discrete", "control", "plots",
               "report", "runtime", "export", "ctrlfile", "linearize", "pid", "tf", "errors",
               "cli")

__all__ = [*_LAZY, "robots", "sim", "__version__"]


def __getattr__(name):
    if name in _LAZY:
        value = getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    elif name in _SUBMODULES:
        value = importlib.import_module(f".{name}", __name__)
    else:
        raise AttributeError(f"module 'twodof' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted([*__all__, *_SUBMODULES])
