"""The rigid-robot interface: H(q) q'' + C(q, q') q' + G(q) + Td = u, (2.1).

A robot is an immutable model (parameters, joint data) whose methods are
pure functions of the state. Every method broadcasts over leading batch axes:
q of shape (..., n) gives H of shape (..., n, n), and any parameter may be an
array of shape (B,) to model B parameter variants at once.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar
from importlib import resources
from pathlib import Path
from types import MappingProxyType

import numpy as np

from ..errors import TwoDOFError
from ..specialize import specialized
from . import registry

__all__ = ["RigidRobot", "RobotError", "read_parameter_file", "terms_for"]

_TERMS = Path(__file__).with_name("terms.py")

#: from this many states on, RigidRobot.terms spreads them over numba's threads; fewer
#: run serially: waking the sleeping worker threads costs 8-18 ms inside a simulation
#: (issue 24), more than evaluating hundreds of states
PARALLEL_TERMS = 512


def frozen(x):
    """A hashable stand-in of a robot's field (arrays by shape, type and bytes).

    What :meth:`RigidRobot.design_key` is made of: two arrays give equal stand-ins only
    if they have the same shape, dtype and bytes.

    Parameters
    ----------
    x : object
        An array, a mapping (its items sorted by key), a list or tuple (element by
        element), or a hashable value (returned as it is).

    Returns
    -------
    object
        A hashable value: ("array", shape, dtype, bytes) for an array, nested tuples
        for a mapping or sequence.
    """
    if isinstance(x, np.ndarray):
        return ("array", x.shape, x.dtype.str, x.tobytes())
    if isinstance(x, Mapping):
        return tuple(sorted((k, frozen(v)) for k, v in x.items()))
    if isinstance(x, (list, tuple)):
        return tuple(frozen(v) for v in x)
    return x


def terms_for(kind):
    """The compiled evaluator of H and C q' + G of a robot kind (robots/terms.py
    specialized for it).

    Parameters
    ----------
    kind : RobotKind
        The registered kind.

    Returns
    -------
    callable
    """
    return specialized(_TERMS, kind, role="terms", entry="eval_terms",
                       what="the robot's dynamics")


class RobotError(TwoDOFError, ValueError):
    """Unknown robot, unknown or invalid parameter."""


def read_parameter_file(name: str) -> dict:
    """The parameter file ``robots/data/<name>.toml`` as a dict (a fresh copy).

    Parameters
    ----------
    name : str
        The file's stem ("planar2", "scara4", ...).

    Returns
    -------
    dict

    Raises
    ------
    RobotError
        No such file.
    """
    return copy.deepcopy(_parameter_file(name))


@functools.cache
def _parameter_file(name: str) -> dict:
    try:
        text = resources.files(__package__).joinpath("data", f"{name}.toml").read_text()
    except FileNotFoundError as e:
        raise RobotError(f"no parameter file for robot {name!r}") from e
    return tomllib.loads(text)


#: the constructor's fields every robot kind takes (RigidRobot's), and what a bad one
#: raises: a kind's class docstring writes ``%(robot_fields)s`` and ``%(robot_raises)s``
#: (scipy's doccer convention) instead of copying them
ROBOT_DOC = {
    "robot_fields": """    params : Mapping[str, float or ndarray]
        Physical parameters in SI units (kg, m, kg m², m/s²), including gravity ``g``;
        arrays make a batch of robot variants. Read-only once made.
    joint_types : tuple of {"R", "P"}
        Revolute or prismatic, per joint.
    joint_names : tuple of str
        The joints' names.
    joint_limits : array_like, shape (n, 2)
        Joint ranges (rad or m) over which configuration-dependent terms are
        bounded for the linear models (2.3).
    name : str
        The model's name.
    source : str
        Where the parameter values come from.""",
    "robot_raises": """    Raises
    ------
    RobotError
        A parameter missing, not a finite number, or negative where it is a mass, length
        or inertia.""",
}


def _fill_doc(cls):
    """Put the shared sections of :data:`ROBOT_DOC` into `cls`'s docstring."""
    if cls.__doc__ and "%(robot_" in cls.__doc__:
        cls.__doc__ = cls.__doc__.replace("%(robot_fields)s", ROBOT_DOC["robot_fields"].strip()
                                          ).replace("%(robot_raises)s",
                                                    ROBOT_DOC["robot_raises"].strip())


@dataclass(frozen=True, eq=False)
class RigidRobot:
    """Base of the rigid robot models (2.1): H(q) q'' + C(q, q') q' + G(q) + Td = u.

    Subclasses give H, C q', G through a compiled kernel registered with
    :func:`twodof.robots.registry.robot_kind`; everything else (energies, inverse and
    forward dynamics, Christoffel symbols, batches of variants) is computed here from it.
    Use :func:`twodof.robots.load` or :func:`twodof.robots.from_urdf` to make one.

    Parameters
    ----------
    %(robot_fields)s

    %(robot_raises)s

    References
    ----------
    Bisso (1999), (2.1)–(2.3).

    Examples
    --------
    >>> import numpy as np
    >>> from twodof import robots
    >>> arm = robots.load("planar2", "nominal")
    >>> H = arm.mass_matrix(np.zeros(2))
    >>> bool(np.allclose(H, H.T))
    True
    """

    params: Mapping
    joint_types: tuple
    joint_names: tuple
    joint_limits: np.ndarray
    name: str = "robot"
    source: str = ""

    #: parameter names of this model, in kernel order (subclasses set it)
    PARAMETERS: ClassVar[tuple] = ()
    #: parameters that may be negative; all others are masses, lengths, inertias >= 0
    SIGNED: ClassVar[tuple] = ("g", "d0")

    def __post_init__(self):
        p = {}
        if not isinstance(self.params, Mapping):
            raise RobotError(f"{self.name}: params must be a mapping of names to numbers")
        for key, v in self.params.items():
            try:
                arr = np.asarray(v, dtype=float)
            except (TypeError, ValueError):
                raise RobotError(f"{self.name}: parameter {key} must be a number or an array of "
                                 f"numbers, got {v!r}") from None
            if not np.all(np.isfinite(arr)):
                raise RobotError(f"{self.name}: parameter {key} must be finite, got {v!r}")
            if key not in self.SIGNED and np.any(arr < 0):
                raise RobotError(f"{self.name}: parameter {key} must be >= 0, got {v!r}")
            arr.setflags(write=False)
            p[key] = float(arr) if arr.ndim == 0 else arr
        missing = [k for k in self.PARAMETERS if k not in p]
        if missing:
            raise RobotError(f"{self.name}: missing parameters {missing}")
        object.__setattr__(self, "params", MappingProxyType(p))
        lim = np.asarray(self.joint_limits, dtype=float)
        lim.setflags(write=False)
        object.__setattr__(self, "joint_limits", lim)
        object.__setattr__(self, "joint_types", tuple(self.joint_types))
        object.__setattr__(self, "joint_names", tuple(self.joint_names))

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        _fill_doc(cls)

    # ------------------------------------------------------------------ model
    @property
    def n(self) -> int:
        """Number of joints."""
        return len(self.joint_types)

    @property
    def batch_shape(self) -> tuple:
        """Broadcast shape of the array-valued parameters (() for one robot)."""
        shape = self.__dict__.get("_batch_shape")
        if shape is None:           # the parameters are read-only: computed once
            shape = np.broadcast_shapes(*(np.shape(v) for v in self.params.values()))
            object.__setattr__(self, "_batch_shape", shape)
        return shape

    #: the registered kind (:func:`twodof.robots.registry.robot_kind`); None: unregistered
    KIND: ClassVar[object] = None

    @property
    def key(self) -> str:
        """Dispatch key of this model's compiled dynamics (an error if unregistered)."""
        return registry.key_of(self)

    @property
    def nconst(self) -> int:
        """Length of the constants vector of the kernel protocol."""
        registry.key_of(self)
        return type(self).KIND.nconst

    # ------------------------------------------------------------- engine protocol
    @property
    def kind(self):
        """The registered robot kind (its compiled kernel functions)."""
        return registry.kind_of(self)

    #: False: the engine integrates H q'' + C q' + G + Td = u (2.1)
    FLEXIBLE: ClassVar[bool] = False

    def engine_rows(self, nb: int):
        """(P, K, J): parameter rows for nb batch members; K, J are empty for rigid joints.
        New arrays at every call (a caller may write into them), copied from the rows
        made once per robot and nb.

        Parameters
        ----------
        nb : int
            Batch members.

        Returns
        -------
        P, K, J : ndarray
        """
        memo = self.__dict__.setdefault("_rows", {})
        P = memo.get(nb)
        if P is None:
            P = memo[nb] = _rows(self.param_matrix(self.batch_shape).reshape(
                -1, len(self.PARAMETERS)), nb)
        return P.copy(), np.zeros((nb, 0)), np.zeros((nb, 0))

    def param_matrix(self, shape=None) -> np.ndarray:
        """Parameters as rows in kernel order, shape (*shape, P) (default: batch_shape).

        Parameters
        ----------
        shape : tuple, optional
            The batch shape to broadcast to.

        Returns
        -------
        ndarray
        """
        own = shape is None or tuple(shape) == self.batch_shape
        if own and "_param_matrix" in self.__dict__:
            return self.__dict__["_param_matrix"].copy()
        shape = self.batch_shape if shape is None else shape
        P = np.stack([np.broadcast_to(np.asarray(self.params[k], float), shape)
                      for k in self.PARAMETERS], -1)
        if own:
            object.__setattr__(self, "_param_matrix", P.copy())
        return P

    def design_key(self) -> tuple:
        """A hashable identity of what a design from this robot depends on (its class and
        every field: parameters, joints, limits, names), computed once: the design
        cache (:mod:`twodof.designer`) keys by it instead of rebuilding the robot."""
        key = self.__dict__.get("_design_key")
        if key is None:
            key = (type(self).__qualname__,) + tuple(
                (f.name, frozen(getattr(self, f.name))) for f in dataclasses.fields(self))
            object.__setattr__(self, "_design_key", key)
        return key

    def terms(self, q, qd=None, t=0.0):
        """H(q) and b = C(q, q') q' + G(q) from the compiled kernel, broadcast over
        the leading axes of q, q', t and the parameter batch.

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Positions (rad or m) and speeds (rad/s or m/s); qd defaults to zero.
        t : float or array_like
            Time, s (for time-varying models).

        Returns
        -------
        H : ndarray, shape (..., n, n)
            kg m² (kg).
        b : ndarray, shape (..., n)
            N m (N).
        """
        q = np.asarray(q, float)
        qd = np.zeros_like(q) if qd is None else np.asarray(qd, float)
        n = self.n
        if q.shape[-1:] != (n,) or qd.shape[-1:] != (n,):
            raise RobotError(f"{self.name}: q and qd need a last axis of length {n}, got "
                             f"{q.shape} and {qd.shape}")
        shape = np.broadcast_shapes(q.shape[:-1], qd.shape[:-1], self.batch_shape, np.shape(t))
        M = int(np.prod(shape, dtype=int))
        Q = np.broadcast_to(q, shape + (n,)).reshape(M, n)
        QD = np.broadcast_to(qd, shape + (n,)).reshape(M, n)
        T = np.broadcast_to(np.asarray(t, float), shape).reshape(M)
        P = self.param_matrix(shape).reshape(M, -1)
        X = np.ascontiguousarray(np.concatenate([Q, QD], axis=1))
        H = np.empty((M, n, n))
        b = np.empty((M, n))
        ev = terms_for(registry.kind_of(self))
        f = ev.eval_terms_parallel if M >= PARALLEL_TERMS else ev.eval_terms
        # writable C arrays whatever came in: a read-only one (a broadcast scalar t) is
        # another signature, compiled anew (0.2-0.3 s of a first run)
        f(np.require(P, float, ("C", "W")), np.require(T, float, ("C", "W")), X, H, b,
          self.nconst)
        return H.reshape(shape + (n, n)), b.reshape(shape + (n,))

    def mass_matrix(self, q, t=0.0) -> np.ndarray:
        """H(q), symmetric positive definite, shape (..., n, n).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Positions, rad or m.
        t : float
            Time, s (for time-varying models).

        Returns
        -------
        ndarray
        """
        return self.terms(q, None, t)[0]

    def gravity(self, q, t=0.0) -> np.ndarray:
        """G(q) = b(q, 0), shape (..., n).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Positions, rad or m.
        t : float
            Time, s (for time-varying models).

        Returns
        -------
        ndarray
        """
        return self.terms(q, None, t)[1]

    def coriolis(self, q, qd, t=0.0) -> np.ndarray:
        """The vector C(q, q') q' of Coriolis and centrifugal torques = b(q, q') − G(q).

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Positions (rad or m) and speeds (rad/s or m/s).
        t : float
            Time, s.

        Returns
        -------
        ndarray, shape (..., n)
            N m (N).
        """
        H, b = self.terms(q, qd, t)
        return b - self.gravity(q, t)

    def potential_energy(self, q) -> np.ndarray:
        """V(q) with G = ∂V/∂q, J.

        Parameters
        ----------
        q : array_like, shape (..., n)
            Positions, rad or m.

        Returns
        -------
        ndarray
            J, zero at the kernel's reference configuration.
        """
        raise NotImplementedError

    # --------------------------------------------------------------- derived
    def forward_dynamics(self, q, qd, u, td=0.0, t=0.0) -> np.ndarray:
        """q'' = H⁻¹ (u − Td − C q' − G), (2.1). Torques in N m (N for prismatic joints).

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            State: rad or m, rad/s or m/s.
        u : array_like, shape (..., n)
            Applied torques, N m (N).
        td : array_like
            Disturbance torques Td of (2.1), N m (N).
        t : float
            Time, s.

        Returns
        -------
        ndarray
            Accelerations, rad/s² (m/s²).
        """
        H, b = self.terms(q, qd, t)
        rhs = np.asarray(u, float) - np.asarray(td, float) - b
        rhs = np.broadcast_to(rhs, np.broadcast_shapes(rhs.shape, b.shape))
        H = np.broadcast_to(H, rhs.shape[:-1] + H.shape[-2:])
        return np.linalg.solve(H, rhs[..., None])[..., 0]

    def inverse_dynamics(self, q, qd, qdd, t=0.0) -> np.ndarray:
        """u = H q'' + C q' + G.

        Parameters
        ----------
        q, qd, qdd : array_like, shape (..., n)
            Positions, speeds and accelerations.
        t : float
            Time, s.

        Returns
        -------
        ndarray
            Torques, N m (N).
        """
        H, b = self.terms(q, qd, t)
        return (H @ np.asarray(qdd, float)[..., None])[..., 0] + b

    def kinetic_energy(self, q, qd) -> np.ndarray:
        """½ q'ᵀ H(q) q', J.

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Positions and speeds.

        Returns
        -------
        ndarray
        """
        qd = np.asarray(qd, float)
        return 0.5 * np.einsum("...i,...ij,...j->...", qd, self.mass_matrix(q), qd)

    def energy(self, q, qd) -> np.ndarray:
        """Total mechanical energy T + V, J.

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Positions and speeds.

        Returns
        -------
        ndarray
        """
        return self.kinetic_energy(q, qd) + self.potential_energy(q)

    def christoffel(self, q, eps: float = 1e-3) -> np.ndarray:
        """Christoffel symbols of the first kind h_ijk (2.2), shape (..., n, n, n).

        h_ijk = ½ (∂H_ij/∂q_k + ∂H_ik/∂q_j − ∂H_jk/∂q_i), so that
        (C q')_i = Σ_jk h_ijk q'_j q'_k. The derivatives of the mass matrix are
        central differences with one Richardson step (error O(ε⁴) + rounding,
        about 1e-13 relative), so any robot that gives H gets its Christoffel
        symbols without hand-derived terms.

        Parameters
        ----------
        q : array_like, shape (..., n)
            Positions.
        eps : float
            Difference step, rad or m.

        Returns
        -------
        ndarray, shape (..., n, n, n)
        """
        q = np.asarray(q, float)
        n = self.n

        def central(k, h):
            e = np.zeros(n)
            e[k] = h
            return (self.mass_matrix(q + e) - self.mass_matrix(q - e)) / (2 * h)

        dH = np.stack([(4 * central(k, eps / 2) - central(k, eps)) / 3 for k in range(n)], axis=-1)
        # dH[..., i, j, k] = ∂H_ij/∂q_k
        return 0.5 * (dH + np.swapaxes(dH, -1, -2) - np.moveaxis(dH, -1, -3))

    def coriolis_matrix(self, q, qd) -> np.ndarray:
        """C(q, q') with C_ij = Σ_k h_ijk q'_k; Ḣ − 2C is skew-symmetric.

        Parameters
        ----------
        q, qd : array_like, shape (..., n)
            Positions and speeds.

        Returns
        -------
        ndarray, shape (..., n, n)
        """
        return np.einsum("...ijk,...k->...ij", self.christoffel(q), np.asarray(qd, float))

    # ------------------------------------------------------------- variants
    def with_params(self, **changes) -> "RigidRobot":
        """A copy with some parameters replaced (arrays make a batch). The same changes
        of numbers give the same robot object (robots are immutable): an event that
        attaches a load builds it once, not at every run.

        Parameters
        ----------
        **changes : float or array_like
            Parameter name = new value; array values make a batch.

        Returns
        -------
        RigidRobot

        Raises
        ------
        RobotError
            An unknown parameter or an invalid value.
        """
        unknown = [k for k in changes if k not in self.params]
        if unknown:
            raise RobotError(f"{self.name}: unknown parameters {unknown}; known: "
                             f"{sorted(self.params)}")
        key = None
        if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in
               changes.values()):
            key = tuple(sorted((k, float(v)) for k, v in changes.items()))
            hit = self.__dict__.setdefault("_variants", {}).get(key)
            if hit is not None:
                return hit
        p = dict(self.params)
        p.update(changes)
        out = self._made(p)
        if key is not None and len(self._variants) < 64:
            self._variants[key] = out
        return out

    def _made(self, params) -> "RigidRobot":
        """This robot with other parameters (a subclass with more fields overrides it)."""
        return type(self)(params=params, joint_types=self.joint_types,
                          joint_names=self.joint_names, joint_limits=self.joint_limits,
                          name=self.name, source=self.source)

    def with_load(self, mL: float, JL: float) -> "RigidRobot":
        """The robot carrying a load of mass mL (kg) and inertia JL (kg m²) at the end effector.

        Parameters
        ----------
        mL : float
            Mass, kg.
        JL : float
            Inertia about its centre, kg m².

        Returns
        -------
        RigidRobot
        """
        for v, nm in ((mL, "mL"), (JL, "JL")):
            if np.any(np.asarray(v, float) < 0) or not np.all(np.isfinite(v)):
                raise RobotError(f"load {nm} must be finite and >= 0, got {v!r}")
        return self.with_params(mL=mL, JL=JL)

    def __repr__(self) -> str:
        shape = self.batch_shape
        batch = f", batch={shape}" if shape else ""
        return f"<{type(self).__name__} {self.name!r} n={self.n}{batch}>"


_fill_doc(RigidRobot)


def _rows(P, nb):
    """Rows of P (one, or one per batch member) as nb contiguous rows, a new writable array
    (a read-only one, as a broadcast view is, is another type to the compiled engine)."""
    return np.array(np.broadcast_to(P, (nb, P.shape[-1])), dtype=float, order="C")
