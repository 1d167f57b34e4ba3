"""Robot models: ``load(name, params)`` for the registered kinds ("planar2",
"scara4", the time-varying plant "ch3-plant" of (3.67)) and the flexible-joint
sets built over them ("planar2-flexible"), and robot files by path.

Parameter sets live in ``robots/data/<name>.toml`` with units and source. A
*robot file* is the same kind of parameter set given by path (``load("my-arm.toml")``,
anything ending in .toml): ``format = "twodof-robot"``, ``version = 1``, ``kind`` (a
registered kind, whose [nominal] and [real] tables it holds, or "urdf" with ``urdf = "..."``
(relative to the file) and ``lock = [...]``), ``name``; other tables ([friction],
[identification], [units]) are for the reader. ``twodof identify`` writes them. A
new rigid kind is one module: its class decorated with
:func:`~twodof.robots.registry.robot_kind` and its compiled kernel functions
(see :mod:`twodof.robots.registry`), plus its parameter file.
"""

from __future__ import annotations

import functools
import os
import tomllib
from collections.abc import Mapping
from pathlib import Path

from importlib import resources

from .._io import read_limited
from . import registry
from .base import RigidRobot, RobotError, read_parameter_file
from .chain import ChainRobot
from .flexible import FlexibleRobot
from .planar2 import Planar2
from .scara4 import Scara4
from .tv2 import TimeVarying2
from .urdf import SHIPPED as ARMS
from .urdf import from_urdf, shipped_path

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
    flexible sets, and the arms of example-robot-data (``ARMS``)."""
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
    (N m/rad) and rotor inertia J (kg m²) per joint.

    Parameters
    ----------
    robot : RigidRobot
        The links' model.
    K : float or array_like, shape (n,)
        Joint stiffness, N m/rad.
    J : float or array_like, shape (n,)
        Rotor inertia (link side), kg m².

    Returns
    -------
    FlexibleRobot

    Raises
    ------
    RobotError
        K or J not finite and > 0, or of the wrong shape.

    References
    ----------
    Spong (1987); Bisso (1999), (2.17)–(2.19).
    """
    return FlexibleRobot(robot, K, J)


def load(name: str, params="real") -> RigidRobot:
    """A robot model with the named parameter set.

    Parameters
    ----------
    name : str or path
        A robot of :func:`available`: the dissertation's ("planar2", "scara4",
        "ch3-plant", "planar2-flexible"), an arm of example-robot-data ("ur3", "ur5",
        "ur10", "panda"; ``pip install "twodof[urdf]"``), or the path of a robot file
        (``*.toml``, e.g. one ``twodof identify`` wrote).
    params : "real", "nominal" or dict
        "real" is the simulated plant, "nominal" the design values. A dict
        overrides entries of the nominal set (unknown keys are an error);
        array values make a batch of robot variants.

    Returns
    -------
    RigidRobot or FlexibleRobot

    Raises
    ------
    RobotError
        An unknown name, a parameter set or value the model refuses, or a malformed
        robot file.

    References
    ----------
    Bisso (1999), Table 4.1 (planar2), Tables A.1, A.2 (scara4), Table 5.1
    (planar2-flexible).

    Examples
    --------
    >>> from twodof import robots
    >>> arm = robots.load("planar2", params={"m2": 1.5})
    >>> arm.n, arm.params["m2"]
    (2, 1.5)
    """
    if isinstance(name, os.PathLike):
        name = os.fspath(name)
    if not isinstance(name, str):
        raise RobotError(f"robot name must be a string, got {name!r}")
    key = _load_key(name, params)
    hit = _LOADED.get(key) if key is not None else None
    if hit is None:
        hit = _load(name, params)
        if key is not None:
            if len(_LOADED) >= 64:
                _LOADED.pop(next(iter(_LOADED)))
            _LOADED[key] = hit
    return hit


#: robots loaded by name and parameter set: robots are immutable, so one object serves
#: every call (a scenario run loads its plant and its design model; reading the parameter
#: file and validating the robot again each time was a tenth of a simulation)
_LOADED: dict = {}


def _load_key(name, params):
    """The cache key of load(name, params), or None when it is not cached (a dict of
    parameters); a robot file's key holds its modification time and size."""
    if not isinstance(params, str):
        return None
    if name.lower().endswith(".toml"):
        try:
            st = os.stat(name)
        except OSError:
            return None                   # load names the problem
        return (os.path.realpath(name), st.st_mtime_ns, st.st_size, params)
    # a kind registered anew (an edited model) is another robot
    kind = registry.get(name).key if name in registry.kinds() else None
    return (name, params, kind)


def _load(name, params):
    if name.lower().endswith(".toml"):
        return _load_file(name, params)
    if name in ARMS:
        return _load_arm(name, params)
    if name not in registry.kinds():
        if name in _flexible_sets():
            return _load_flexible(name, params)
        raise RobotError(f"unknown robot {name!r}; available: {', '.join(available())}")
    return _from_data(registry.get(name).cls, _data(name), params, name)


def _from_data(cls, data, params, name):
    """A robot of class `cls` from a parameter set's dict (a data file's, a robot file's)."""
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


#: the largest robot file read
FILE_MAX_BYTES = 1 << 20
ROBOT_FILE_FORMAT = "twodof-robot"


def _load_file(path: str, params):
    """A robot file (the module docstring), checked: an unknown format, version or kind, a
    missing or unknown parameter are one line naming the file."""
    p = Path(path)
    if not p.is_file():
        raise RobotError(f"robot file {path}: no such file" if not p.exists() else
                         f"robot file {path}: not a regular file")
    text = read_limited(p, FILE_MAX_BYTES, RobotError)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise RobotError(f"robot file {path}: not valid TOML: {str(e).splitlines()[0]}") from None
    if data.get("format") != ROBOT_FILE_FORMAT or data.get("version") != 1:
        raise RobotError(f"robot file {path}: not a twodof robot file (format = "
                         f"\"{ROBOT_FILE_FORMAT}\", version = 1)")
    kind = data.get("kind")
    name = data.get("name", p.stem)
    if not isinstance(name, str) or not name:
        raise RobotError(f"robot file {path}: name must be a string")
    if not (params in ("real", "nominal") or isinstance(params, Mapping)):
        raise RobotError(f"params must be 'real', 'nominal' or a dict, got {params!r}")
    if kind == "urdf":
        urdf, lock, g = data.get("urdf"), data.get("lock", []), data.get("g", 9.81)
        if not isinstance(urdf, str) or not (isinstance(lock, list) and
                                               all(isinstance(x, str) for x in lock)):
            raise RobotError(f"robot file {path}: kind \"urdf\" needs urdf = \"file.urdf\" and "
                             "lock = [joint names]")
        if isinstance(g, bool) or not isinstance(g, (int, float)):
            raise RobotError(f"robot file {path}: g must be a number")
        target = (p.parent / urdf).resolve()
        st = target.stat() if target.is_file() else None
        if st is None:
            raise RobotError(f"robot file {path}: urdf {urdf}: no such file")
        robot = _urdf_file(str(target), st.st_mtime_ns, st.st_size, tuple(lock), float(g),
                           name)
        return robot if isinstance(params, str) else robot.with_params(**params)
    known = [k for k in registry.kinds() if registry.get(k).data is not None]
    if kind not in known:
        raise RobotError(f"robot file {path}: kind must be one of {', '.join(known)} or urdf, "
                         f"got {kind!r}")
    cls = registry.get(kind).cls
    for key in ("nominal", "real"):
        table = data.get(key)
        if not isinstance(table, dict):
            raise RobotError(f"robot file {path}: missing table [{key}]")
        extra = [k for k in table if k not in cls.PARAMETERS]
        if extra:
            raise RobotError(f"robot file {path}: [{key}] {extra[0]!r} is not a parameter of "
                             f"{kind} ({', '.join(cls.PARAMETERS)})")
    base = _data(kind)
    for key in ("joint_types", "joint_names", "joint_limits"):
        data.setdefault(key, base[key])
    data.setdefault("source", f"robot file {path}")
    try:
        return _from_data(cls, data, params, name)
    except RobotError as e:
        raise RobotError(f"robot file {path}: {e}") from None


@functools.lru_cache(maxsize=8)
def _urdf_file(path, mtime_ns, size, lock, g, name):
    """A robot file's URDF, parsed once per version of the file (path, mtime, size)."""
    return from_urdf(path, lock=lock, g=g, name=name)
