"""Robot kinds: each rigid-robot model registers its compiled dynamics here.

A robot kind is one module (``planar2.py``, ``scara4.py``, …) holding its
model class and two numba functions, the *kernel protocol* every engine
(the simulation core, the run-time loop's simulated plant, the numpy API of
:class:`~twodof.robots.base.RigidRobot`) talks to:

``prepare(p, c)``
    from the parameter row ``p`` (the model's ``PARAMETERS`` in order, SI
    units) write the configuration-independent constants ``c`` (length
    ``nconst``): done once per parameter set, not in every integration stage;
``dynamics(c, t, x, H, b)``
    for the state ``x = (q, q')`` stacked (length 2n) at time t (s), write
    the mass matrix ``H`` (n, n) and ``b = C(q, q') q' + G(q)`` (n,) of (2.1).

The class is registered with :func:`robot_kind`; :func:`twodof.robots.load`
finds it by name, and :mod:`twodof.sim.specialize` compiles the engine for
it with these two functions inlined. The functions must be module-level (the
compiled engine imports them by name). ``kind.key`` carries a hash of the
kind's source, so an edited model is compiled anew instead of being served
stale from numba's cache. A class that was never registered has no kind:
using it is an error, never a default branch.
"""

from __future__ import annotations

import hashlib
import inspect
from dataclasses import dataclass
from pathlib import Path

from numba import njit

from ..errors import TwoDOFError

__all__ = ["RobotKind", "RobotKindError", "robot_kind", "kinds", "get", "key_of",
           "kind_of"]


class RobotKindError(TwoDOFError, ValueError):
    """A robot kind is unknown, registered twice, or its kernel functions are missing."""


@dataclass(frozen=True, eq=False)
class RobotKind:
    """A registered robot model: its class, compiled kernel functions and data.

    Parameters
    ----------
    name : str
        The kind's name.
    cls : type
        The robot class (a :class:`~twodof.robots.base.RigidRobot` subclass).
    prepare : numba function
        ``prepare(p, c)``: the constants c of parameter row p.
    dynamics : numba function
        ``dynamics(c, t, x, H, b)``: H(q) and b = C q' + G into H and b.
    nconst : int
        Length of the constants vector c (per robot: see const_size).
    data : str, dict or None
        Parameter-file name under robots/data, a dict, or None.
    key : str
        The literal dispatch key "name@hash".
    """

    name: str
    cls: type
    prepare: object          #: numba function prepare(p, c)
    dynamics: object         #: numba function dynamics(c, t, x, H, b)
    nconst: int              #: length of the constants vector c (per robot: see const_size)
    data: object = None      #: parameter-file name under robots/data, a dict, or None
    key: str = ""            #: literal dispatch key "name@hash"


_KINDS: dict[str, RobotKind] = {}


def _source_hash(*objs) -> str:
    h = hashlib.sha256()
    for fn in objs:
        py = getattr(fn, "py_func", fn)
        try:
            h.update(Path(inspect.getsourcefile(py)).read_bytes())
        except (TypeError, OSError):     # no source (interactive): never reuse a cache entry
            h.update(repr(id(py)).encode())
        h.update(getattr(py, "__qualname__", "").encode())
    return h.hexdigest()[:16]


def robot_kind(name: str, *, prepare, dynamics, nconst: int, data=None):
    """Class decorator registering a rigid-robot model under `name`.

    Parameters
    ----------
    name : str
        The name :func:`twodof.robots.load` accepts.
    prepare, dynamics : numba functions
        The kernel protocol of this module's docstring.
    nconst : int
        Length of the constants vector ``c``.
    data : str or dict, optional
        The parameter set: a file name under ``robots/data`` (without ``.toml``)
        or the parsed dict itself (for kinds defined outside the package).
    """
    if not isinstance(name, str) or not name or "@" in name or ":" in name:
        raise RobotKindError(f"a robot kind needs a plain name, got {name!r}")
    for label, fn in (("prepare", prepare), ("dynamics", dynamics)):
        if not hasattr(fn, "py_func"):
            raise RobotKindError(f"robot kind {name!r}: {label} must be a numba njit function")
        qual = fn.py_func.__qualname__
        if "<" in qual or "." in qual or getattr(inspect.getmodule(fn.py_func), qual, None) \
                is not fn:
            raise RobotKindError(f"robot kind {name!r}: {label} must be a module-level function "
                                 "(the compiled engine imports it by name)")
    if not (isinstance(nconst, int) and nconst >= 0):
        raise RobotKindError(f"robot kind {name!r}: nconst must be an integer >= 0")

    def register(cls):
        if name in _KINDS and _KINDS[name].cls.__qualname__ != cls.__qualname__:
            raise RobotKindError(f"robot kind {name!r} is already registered by "
                                 f"{_KINDS[name].cls.__qualname__}")
        key = f"{name}@{_source_hash(prepare, dynamics)}"
        kind = RobotKind(name=name, cls=cls, prepare=prepare, dynamics=dynamics, nconst=nconst,
                         data=data, key=key)
        _KINDS[name] = kind
        cls.KIND = kind
        return cls
    return register


def kinds() -> list[str]:
    """Names of the registered robot kinds."""
    return sorted(_KINDS)


def get(name: str) -> RobotKind:
    """The registered robot kind called `name`.

    Parameters
    ----------
    name : str
        A kind's name ("planar2", "scara4", "chain", ...).

    Returns
    -------
    RobotKind

    Raises
    ------
    RobotKindError
        No kind of that name (the message names the registered ones).
    """
    try:
        return _KINDS[name]
    except KeyError:
        raise RobotKindError(f"unknown robot kind {name!r}; registered: "
                             f"{', '.join(kinds())}") from None


def kind_of(robot) -> RobotKind:
    """The registered kind of a robot instance (an error for unregistered classes).

    Parameters
    ----------
    robot : RigidRobot
        A robot instance.

    Returns
    -------
    RobotKind

    Raises
    ------
    RobotKindError
        Its class is not registered.
    """
    kind = getattr(type(robot), "KIND", None)
    if not isinstance(kind, RobotKind):
        raise RobotKindError(f"{type(robot).__name__} is not a registered robot kind: decorate "
                             "it with twodof.robots.registry.robot_kind(...)")
    return kind


def key_of(robot) -> str:
    """The key (name@source hash) of a robot instance's kind.

    Parameters
    ----------
    robot : RigidRobot
        A robot instance.

    Returns
    -------
    str

    Raises
    ------
    RobotKindError
        Its class is not registered.
    """
    return kind_of(robot).key


@njit(cache=True)
def template_prepare(p, c):
    """Placeholder of the engine template (:mod:`twodof.sim.core`): never called."""
    raise RuntimeError("the engine template was called without a robot kind")


@njit(cache=True)
def template_dynamics(c, t, x, H, b):
    """Placeholder of the engine template (:mod:`twodof.sim.core`): never called."""
    raise RuntimeError("the engine template was called without a robot kind")
