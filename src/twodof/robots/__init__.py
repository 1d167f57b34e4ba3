"""Robot models: ``load(name, params)`` for "planar2", "scara4" and the
time-varying plant "ch3-plant" of (3.67).

Parameter sets live in ``robots/data/<name>.toml`` with units and source.
"""

from __future__ import annotations

from collections.abc import Mapping

from .base import RigidRobot, RobotError, read_parameter_file
from .flexible import FlexibleRobot
from .planar2 import Planar2
from .scara4 import Scara4
from .tv2 import TimeVarying2

__all__ = ["load", "available", "flexible", "RigidRobot", "FlexibleRobot", "RobotError",
           "Planar2", "Scara4", "TimeVarying2"]

_MODELS = {"planar2": Planar2, "scara4": Scara4, "ch3-plant": TimeVarying2}
_FLEXIBLE = ("planar2-flexible",)


def available() -> list[str]:
    """Names accepted by :func:`load`."""
    return sorted([*_MODELS, *_FLEXIBLE])


def flexible(robot: RigidRobot, K, J) -> FlexibleRobot:
    """Spong's flexible-joint model (2.17)–(2.19) over any rigid model: stiffness K
    (N m/rad) and rotor inertia J (kg m²) per joint."""
    return FlexibleRobot(robot, K, J)


def load(name: str, params="real") -> RigidRobot:
    """A robot model with the named parameter set.

    Parameters
    ----------
    name : {"planar2", "scara4", "ch3-plant", "planar2-flexible"}
    params : "real", "nominal" or dict
        "real" is the simulated plant, "nominal" the design values. A dict
        overrides entries of the nominal set (unknown keys are an error);
        array values make a batch of robot variants.
    """
    if name in _FLEXIBLE:
        return _load_flexible(name, params)
    if name not in _MODELS:
        raise RobotError(f"unknown robot {name!r}; available: {', '.join(available())}")
    data = read_parameter_file(name)
    if isinstance(params, str):
        if params not in ("real", "nominal"):
            raise RobotError(f"params must be 'real', 'nominal' or a dict, got {params!r}")
        values = dict(data[params])
    elif isinstance(params, Mapping):
        values = dict(data["nominal"])
        unknown = [k for k in params if k not in values and k not in _MODELS[name].PARAMETERS]
        if unknown:
            raise RobotError(f"{name}: unknown parameters {unknown}; known: {sorted(values)}")
        values.update(params)
    else:
        raise RobotError(f"params must be 'real', 'nominal' or a dict, got {type(params).__name__}")
    if "g" in _MODELS[name].PARAMETERS:
        values.setdefault("g", data.get("g", 9.8))
    return _MODELS[name](params=values, joint_types=data["joint_types"],
                         joint_names=data["joint_names"], joint_limits=data["joint_limits"],
                         name=name, source=data.get("source", ""))


def _load_flexible(name: str, params) -> FlexibleRobot:
    """A flexible model: the base rigid set plus K, J of the same set ("real"/"nominal");
    a dict overrides entries (K and J as per-joint lists) of the nominal set."""
    data = read_parameter_file(name)
    if isinstance(params, str):
        if params not in ("real", "nominal"):
            raise RobotError(f"params must be 'real', 'nominal' or a dict, got {params!r}")
        return FlexibleRobot(load(data["base"], params), data[params]["K"], data[params]["J"],
                             name)
    if not isinstance(params, Mapping):
        raise RobotError(f"params must be 'real', 'nominal' or a dict, got {type(params).__name__}")
    over = dict(params)
    K = over.pop("K", data["nominal"]["K"])
    J = over.pop("J", data["nominal"]["J"])
    return FlexibleRobot(load(data["base"], over), K, J, name)
