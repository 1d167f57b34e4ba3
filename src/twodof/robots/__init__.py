"""Robot models: ``load(name, params)`` for the registered kinds ("planar2",
"scara4", the time-varying plant "ch3-plant" of (3.67)) and the flexible-joint
sets built over them ("planar2-flexible").

Parameter sets live in ``robots/data/<name>.toml`` with units and source. A
new rigid kind is one module: its class decorated with
:func:`~twodof.robots.registry.robot_kind` and its compiled kernel functions
(see :mod:`twodof.robots.registry`), plus its parameter file.
"""

from __future__ import annotations

import functools
from collections.abc import Mapping

from importlib import resources

from . import registry
from .base import RigidRobot, RobotError, read_parameter_file
from .chain import ChainRobot
from .flexible import FlexibleRobot
from .planar2 import Planar2
from .scara4 import Scara4
from .tv2 import TimeVarying2
from .urdf import SHIPPED as ARMS
from .urdf import from_urdf

__all__ = ["load", "available", "flexible", "from_urdf", "RigidRobot", "FlexibleRobot",
           "ChainRobot", "RobotError", "Planar2", "Scara4", "TimeVarying2", "registry", "ARMS"]


@functools.cache
def _flexible_sets() -> tuple:
    """Parameter files that put flexible joints over a rigid kind (they name a ``base``)."""
    out = []
    for p in resources.files(__package__).joinpath("data").iterdir():
        if p.name.endswith(".toml") and "base" in read_parameter_file(p.name[:-5]):
            out.append(p.name[:-5])
    return tuple(out)


def available() -> list[str]:
    """Names accepted by :func:`load`: the registered kinds with a parameter set, the
    flexible sets, and the arms of example-robot-data (:data:`ARMS`)."""
    kinds = [k for k in registry.kinds() if registry.get(k).data is not None]
    return sorted([*kinds, *_flexible_sets(), *ARMS])


def _data(name: str) -> dict:
    data = registry.get(name).data
    if isinstance(data, Mapping):
        return dict(data)
    if data is None:
        raise RobotError(f"robot kind {name!r} has no parameter set: build it with its class")
    return read_parameter_file(data)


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
    if not isinstance(name, str):
        raise RobotError(f"robot name must be a string, got {name!r}")
    if name in ARMS:
        return _load_arm(name, params)
    if name not in registry.kinds():
        if name in _flexible_sets():
            return _load_flexible(name, params)
        raise RobotError(f"unknown robot {name!r}; available: {', '.join(available())}")
    cls = registry.get(name).cls
    data = _data(name)
    if isinstance(params, str):
        if params not in ("real", "nominal"):
            raise RobotError(f"params must be 'real', 'nominal' or a dict, got {params!r}")
        values = dict(data[params])
    elif isinstance(params, Mapping):
        values = dict(data["nominal"])
        unknown = [k for k in params if k not in values and k not in cls.PARAMETERS]
        if unknown:
            raise RobotError(f"{name}: unknown parameters {unknown}; known: {sorted(values)}")
        values.update(params)
    else:
        raise RobotError(f"params must be 'real', 'nominal' or a dict, got {type(params).__name__}")
    if "g" in cls.PARAMETERS:
        values.setdefault("g", data.get("g", 9.8))
    return cls(params=values, joint_types=data["joint_types"], joint_names=data["joint_names"],
               joint_limits=data["joint_limits"], name=name, source=data.get("source", ""))


@functools.cache
def _arm(name: str) -> ChainRobot:
    from .urdf import shipped_path
    return from_urdf(shipped_path(name), lock=ARMS[name][1], name=name)


def _load_arm(name: str, params) -> ChainRobot:
    """A shipped arm: its URDF for "real" and "nominal" alike (a scenario perturbs the real
    plant with [robot] mass_scale); a dict replaces parameters."""
    robot = _arm(name)
    if isinstance(params, str):
        if params not in ("real", "nominal"):
            raise RobotError(f"params must be 'real', 'nominal' or a dict, got {params!r}")
        return robot
    if isinstance(params, Mapping):
        return robot.with_params(**params)
    raise RobotError(f"params must be 'real', 'nominal' or a dict, got {type(params).__name__}")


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
