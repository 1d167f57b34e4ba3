"""The inverse dynamics linear in the parameters: τ = Y(q, q', q'') θ, θ = (π, φ).

π are a robot's *standard* inertial parameters, in Khalil and Dombre's names, per link j
(1-based, the link joint j moves):

- an arm from a URDF (kind "chain"): the ten of a rigid body about its joint's frame,
  ``M{j}`` (kg), the first moments ``MX{j} MY{j} MZ{j}`` = m c (kg m) and the inertia
  about the frame's origin ``XX{j} XY{j} XZ{j} YY{j} YZ{j} ZZ{j}`` = I_c + m (|c|² 1 − c cᵀ)
  (kg m²), in the joint frame;
- planar2 (4.1)–(4.3): the planar subset its model has, ``M{j}``, ``MX{j}`` = m_j lc_j,
  ``ZZ{j}`` = J_j + m_j lc_j² (the centre of mass on the link's line, J about it);
- scara4 (A.2)–(A.4): ``M{j} MX{j} ZZ{j}`` for links 1 and 2 as planar2's, ``M3 ZZ3``
  (= m3, J3) and ``M4 ZZ4`` (= m4, J4) for the prismatic and the wrist link.

A payload is part of the last link (a run cannot tell them apart: it moves with it), so
the payload of a robot is folded into the last link's π (:meth:`Regressor.pi`) and
Y π equals the kind's own inverse dynamics with or without one.

φ are per joint j the friction terms the identification adds: viscous ``FV{j}``
(N m s/rad), Coulomb ``FC{j}`` (N m) and a constant offset ``OFF{j}`` (N m; a torque
sensor's or a current loop's bias), with the columns q'_j, sign(q'_j) and 1 in joint j's
row only. (No rigid kind here has rotor inertias: the flexible model's J is not
identified.)

The chain's Y is Newton–Euler's in regressor form [Atkeson, An and Hollerbach 1986]: the
force on link i, I_i a_i + v_i ×* I_i v_i, is linear in π_i, A_i(v_i, a_i) π_i, and joint
j ≤ i feels S_jᵀ X_{j..i}ᵀ A_i. It is vectorized over the samples (numpy), the frames
and motion are those of :mod:`twodof.robots.chain`'s kernel; the tests check it against
Pinocchio's ``computeJointTorqueRegressor`` and every kind's Y π against its own
compiled inverse dynamics. planar2's and scara4's are written from their equations as
τ = Φ(q, q', q'') c with c the kernel's constants (linear in π: c = A π).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import partial

import numpy as np

from ..errors import TwoDOFError

__all__ = ["IdentifyError", "Regressor", "regressor", "FRICTION", "friction_names"]

#: the friction terms per joint, in column order
FRICTION = ("FV", "FC", "OFF")


class IdentifyError(TwoDOFError, ValueError):
    """A robot, a log or an option that identification cannot use."""


def friction_names(n: int) -> tuple:
    """The names of the friction terms φ of `n` joints, in θ's column order.

    Parameters
    ----------
    n : int
        Joints.

    Returns
    -------
    tuple of str
        ``FV1, FC1, OFF1, FV2, ...``: per joint (1-based) its viscous (N m s/rad),
        Coulomb (N m) and offset (N m) term, in the order of
        :data:`~twodof.identify.regressor.FRICTION`.
    """
    return tuple(f"{k}{j}" for j in range(1, n + 1) for k in FRICTION)


@dataclass(frozen=True, eq=False)
class Regressor:
    """A robot's τ = Y θ: the kinematics of `robot` (lengths, axes, g; its inertial
    values are not used by Y), the names of θ and what each means in the kind's
    parameters.

    Made by :func:`regressor`, not by hand: its two private fields are the kind's Y
    and π functions.

    Attributes
    ----------
    robot : RigidRobot
        The robot whose kinematics Y evaluates (one robot, not a batch).
    inertial : tuple of str
        The names of π (the standard inertial parameters, the module docstring), in
        column order.
    meaning : dict
        Name of π -> its definition in the robot's own parameters (``"m2·lc2 (+ mL·l2)"``).
    link : tuple of int
        Per name of π: the 1-based link it belongs to.
    axis : tuple of int
        Per link: its joint's axis as 0, 1, 2 (x, y, z of its frame); empty for planar2
        and scara4 (every joint about or along z).
    """

    robot: object
    inertial: tuple          #: names of π, in column order
    meaning: dict            #: name -> its definition in the robot's parameters
    link: tuple              #: per name of π: the 1-based link it belongs to
    _Y: object               #: (q, qd, qdd) -> (N, n, len(inertial))
    _pi: object              #: robot -> π
    axis: tuple = ()         #: per link: its joint's axis as 0, 1, 2 (x, y, z of its frame)

    @property
    def n(self) -> int:
        """The robot's joint count."""
        return self.robot.n

    @property
    def names(self) -> tuple:
        """θ = π, then the friction terms joint by joint."""
        return self.inertial + friction_names(self.n)

    @property
    def n_inertial(self) -> int:
        """The length of π: θ's first columns, before the 3 n friction terms."""
        return len(self.inertial)

    def inertial_matrix(self, q, qd, qdd) -> np.ndarray:
        """Y for π alone, shape (N, n, len(π)), from states of shape (N, n).

        Parameters
        ----------
        q : array_like, shape (N, n) or (n,)
            Joint positions, rad (m for a prismatic joint).
        qd : array_like, shape (N, n) or (n,)
            Joint speeds, rad/s (m/s).
        qdd : array_like, shape (N, n) or (n,)
            Joint accelerations, rad/s² (m/s²).

        Returns
        -------
        ndarray, shape (N, n, len(π))
            Row j of sample k: the torque of joint j (N m, N) per unit of each standard
            parameter.

        Raises
        ------
        IdentifyError
            The three arrays are not all of shape (N, n).
        """
        q, qd, qdd = (np.atleast_2d(np.asarray(a, float)) for a in (q, qd, qdd))
        if not (q.shape == qd.shape == qdd.shape and q.shape[1] == self.n):
            raise IdentifyError(f"{self.robot.name}: q, q', q'' need shape (N, {self.n}), got "
                                f"{q.shape}, {qd.shape}, {qdd.shape}")
        return self._Y(q, qd, qdd)

    def friction_matrix(self, qd) -> np.ndarray:
        """The friction columns (N, n, 3 n): q'_j, sign(q'_j), 1 in joint j's row.

        Parameters
        ----------
        qd : array_like, shape (N, n) or (n,)
            Joint speeds, rad/s (m/s); not checked against the robot's n.

        Returns
        -------
        ndarray, shape (N, n, 3 n)
            The columns of ``FV{j}``, ``FC{j}``, ``OFF{j}`` (:func:`friction_names`).
        """
        qd = np.atleast_2d(np.asarray(qd, float))
        N, n = qd.shape
        F = np.zeros((N, n, 3 * n))
        for j in range(n):
            F[:, j, 3 * j] = qd[:, j]
            F[:, j, 3 * j + 1] = np.sign(qd[:, j])
            F[:, j, 3 * j + 2] = 1.0
        return F

    def matrix(self, q, qd, qdd) -> np.ndarray:
        """Y for θ = (π, φ), shape (N, n, len(θ)).

        Parameters
        ----------
        q : array_like, shape (N, n) or (n,)
            Joint positions, rad (m for a prismatic joint).
        qd : array_like, shape (N, n) or (n,)
            Joint speeds, rad/s (m/s).
        qdd : array_like, shape (N, n) or (n,)
            Joint accelerations, rad/s² (m/s²).

        Returns
        -------
        ndarray, shape (N, n, len(θ))
            :meth:`inertial_matrix`'s columns, then :meth:`friction_matrix`'s; Y θ is
            the joint torque, N m (N).

        Raises
        ------
        IdentifyError
            The three arrays are not all of shape (N, n).
        """
        return np.concatenate([self.inertial_matrix(q, qd, qdd), self.friction_matrix(qd)],
                              axis=2)

    def pi(self, robot=None) -> np.ndarray:
        """π of `robot` (default: this regressor's), its payload folded into the last link.

        Parameters
        ----------
        robot : RigidRobot, optional
            A robot of the same kind and joint count (only its parameters are read);
            default: ``robot``.

        Returns
        -------
        ndarray, shape (len(π),)
            Its standard inertial parameters, in ``inertial``'s order (kg, kg m,
            kg m²).

        Raises
        ------
        IdentifyError
            `robot` is a batch of variants.
        """
        rob = self.robot if robot is None else robot
        if rob.batch_shape:
            raise IdentifyError(f"{rob.name}: π of one robot, not a batch")
        return np.asarray(self._pi(rob), float)

    def theta(self, robot=None, viscous=0.0, coulomb=0.0, offset=0.0) -> np.ndarray:
        """θ of `robot` with per-joint friction (one number or n).

        Parameters
        ----------
        robot : RigidRobot, optional
            As for :meth:`pi`; default: ``robot``.
        viscous : float or array_like of n floats
            Viscous friction per joint, N m s/rad (N s/m).
        coulomb : float or array_like of n floats
            Coulomb friction per joint, N m (N).
        offset : float or array_like of n floats
            Constant torque offset per joint, N m (N).

        Returns
        -------
        ndarray, shape (len(θ),)
            π, then ``FV1, FC1, OFF1, FV2, ...``.

        Raises
        ------
        IdentifyError
            `robot` is a batch of variants.
        """
        phi = np.stack([np.broadcast_to(np.asarray(v, float), (self.n,))
                        for v in (viscous, coulomb, offset)], axis=1).ravel()
        return np.concatenate([self.pi(robot), phi])


# ------------------------------------------------------------------ planar2, (4.1)-(4.3)

def _planar2(robot) -> Regressor:
    p = robot.params
    l1, g = p["l1"], p["g"]
    names = ("M1", "MX1", "ZZ1", "M2", "MX2", "ZZ2")
    meaning = {"M1": "m1", "MX1": "m1·lc1", "ZZ1": "J1 + m1·lc1²", "M2": "m2 (+ mL)",
               "MX2": "m2·lc2 (+ mL·l2)", "ZZ2": "J2 + m2·lc2² (+ JL + mL·l2²)"}
    # c = (α, H11 − 2α cos q2, H22, G1 gain, G12 gain) of planar2_prepare, c = A π
    A = np.zeros((5, 6))
    A[0, 4] = l1                                    # α = l1 MX2
    A[1, [2, 5]] = 1.0                              # ZZ1 + ZZ2 + l1² M2
    A[1, 3] = l1 * l1
    A[2, 5] = 1.0                                   # ZZ2
    A[3, 1], A[3, 3] = g, g * l1                    # g (MX1 + l1 M2)
    A[4, 4] = g                                     # g MX2

    def Y(q, qd, qdd):
        c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
        g1, g12 = np.cos(q[:, 0]), np.cos(q[:, 0] + q[:, 1])
        a1, a2, v1, v2 = qdd[:, 0], qdd[:, 1], qd[:, 0], qd[:, 1]
        Phi = np.zeros((q.shape[0], 2, 5))          # ∂τ/∂c of planar2_dynamics
        Phi[:, 0, 0] = 2 * c2 * a1 + c2 * a2 - (2 * v1 * v2 + v2 * v2) * s2
        Phi[:, 1, 0] = c2 * a1 + v1 * v1 * s2
        Phi[:, 0, 1] = a1
        Phi[:, 0, 2] = a2
        Phi[:, 1, 2] = a1 + a2
        Phi[:, 0, 3] = g1
        Phi[:, 0, 4] = g12
        Phi[:, 1, 4] = g12
        return Phi @ A

    def pi(rob):
        q = rob.params
        mL, JL, l2 = q["mL"], q["JL"], q["l2"]
        m2 = q["m2"] + mL
        return [q["m1"], q["m1"] * q["lc1"], q["J1"] + q["m1"] * q["lc1"] ** 2, m2,
                q["m2"] * q["lc2"] + mL * l2, q["J2"] + q["m2"] * q["lc2"] ** 2 + JL + mL * l2 ** 2]
    return Regressor(robot, names, meaning, (1, 1, 1, 2, 2, 2), Y, pi)


# ------------------------------------------------------------------ scara4, (A.2)-(A.4)

def _scara4(robot) -> Regressor:
    p = robot.params
    l1, l2, g = p["l1"], p["l2"], p["g"]
    names = ("M1", "MX1", "ZZ1", "M2", "MX2", "ZZ2", "M3", "ZZ3", "M4", "ZZ4")
    meaning = {"M1": "m1", "MX1": "m1·lc1", "ZZ1": "J1 + m1·lc1²", "M2": "m2",
               "MX2": "m2·lc2", "ZZ2": "J2 + m2·lc2²", "M3": "m3", "ZZ3": "J3",
               "M4": "m4 (+ mL)", "ZZ4": "J4 (+ JL)"}
    # c = (aux1, aux2, aux3, m_a, J4 + JL, m_a g) of scara4_prepare, c = A π
    A = np.zeros((6, 10))
    A[0, [2, 5, 7, 9]] = 1.0                        # aux1
    A[0, 3] = l1 * l1
    A[0, [6, 8]] = l1 * l1 + l2 * l2
    A[1, 4] = l1                                    # aux2 = l1 MX2 + l1 l2 m_a
    A[1, [6, 8]] = l1 * l2
    A[2, [5, 7, 9]] = 1.0                           # aux3
    A[2, [6, 8]] = l2 * l2
    A[3, [6, 8]] = 1.0                              # m_a
    A[4, 9] = 1.0                                   # J4 + JL
    A[5, [6, 8]] = g                                # m_a g

    def Y(q, qd, qdd):
        c2, s2 = np.cos(q[:, 1]), np.sin(q[:, 1])
        a1, a2, a3, a4 = qdd.T
        v1, v2 = qd[:, 0], qd[:, 1]
        Phi = np.zeros((q.shape[0], 4, 6))          # ∂τ/∂c of scara4_dynamics
        Phi[:, 0, 0] = a1
        Phi[:, 0, 1] = 2 * c2 * a1 + c2 * a2 - s2 * (2 * v1 * v2 + v2 * v2)
        Phi[:, 1, 1] = c2 * a1 + v1 * v1 * s2
        Phi[:, 0, 2] = a2
        Phi[:, 1, 2] = a1 + a2
        Phi[:, 2, 3] = a3
        Phi[:, 0, 4] = a4
        Phi[:, 1, 4] = a4
        Phi[:, 3, 4] = a1 + a2 + a4
        Phi[:, 2, 5] = 1.0
        return Phi @ A

    def pi(rob):
        q = rob.params
        return [q["m1"], q["m1"] * q["lc1"], q["J1"] + q["m1"] * q["lc1"] ** 2, q["m2"],
                q["m2"] * q["lc2"], q["J2"] + q["m2"] * q["lc2"] ** 2, q["m3"], q["J3"],
                q["m4"] + q["mL"], q["J4"] + q["JL"]]
    return Regressor(robot, names, meaning, (1, 1, 1, 2, 2, 2, 3, 3, 4, 4), Y, pi)


# ------------------------------------------------------------------ any serial chain

#: the ten standard parameters of a chain link, in column order (Khalil's names)
CHAIN_LINK = ("M", "MX", "MY", "MZ", "XX", "XY", "XZ", "YY", "YZ", "ZZ")


def _skew(v):
    """[v]× for v of shape (N, 3): shape (N, 3, 3)."""
    S = np.zeros(v.shape[:-1] + (3, 3))
    S[..., 0, 1], S[..., 0, 2] = -v[..., 2], v[..., 1]
    S[..., 1, 0], S[..., 1, 2] = v[..., 2], -v[..., 0]
    S[..., 2, 0], S[..., 2, 1] = -v[..., 1], v[..., 0]
    return S


def _sym_op(x):
    """L(x) with I x = L(x) (Ixx, Ixy, Ixz, Iyy, Iyz, Izz) for a symmetric I: (N, 3, 6)."""
    L = np.zeros(x.shape[:-1] + (3, 6))
    L[..., 0, 0], L[..., 0, 1], L[..., 0, 2] = x[..., 0], x[..., 1], x[..., 2]
    L[..., 1, 1], L[..., 1, 3], L[..., 1, 4] = x[..., 0], x[..., 1], x[..., 2]
    L[..., 2, 2], L[..., 2, 4], L[..., 2, 5] = x[..., 0], x[..., 1], x[..., 2]
    return L


def _rodrigues(a, q):
    """Rot(a, q) for a unit axis a and angles q (N,): (N, 3, 3)."""
    K = _skew(np.asarray(a, float)[None, :])[0]
    s, c = np.sin(q)[:, None, None], np.cos(q)[:, None, None]
    return np.eye(3) + s * K + (1 - c) * (K @ K)


def _chain_joints(robot):
    p = robot.params
    out = []
    for i in range(1, robot.n + 1):
        R0 = np.array([[p[f"j{i}_R{r}{c}"] for c in (1, 2, 3)] for r in (1, 2, 3)], float)
        p0 = np.array([p[f"j{i}_px"], p[f"j{i}_py"], p[f"j{i}_pz"]], float)
        a = np.array([p[f"j{i}_ax"], p[f"j{i}_ay"], p[f"j{i}_az"]], float)
        out.append((robot.joint_types[i - 1] == "R", R0, p0, a))
    return out


def _chain(robot) -> Regressor:
    """The regressor of an arm from a URDF (kind "chain"): ten standard parameters per
    link, Y by Newton–Euler in regressor form (:func:`_chain_Y`)."""
    n = robot.n
    joints = _chain_joints(robot)
    g = float(robot.params["g"])
    names = tuple(f"{k}{j}" for j in range(1, n + 1) for k in CHAIN_LINK)
    meaning = {}
    for j in range(1, n + 1):
        meaning.update({f"M{j}": f"m{j}", f"MX{j}": f"m{j}·c{j}x", f"MY{j}": f"m{j}·c{j}y",
                        f"MZ{j}": f"m{j}·c{j}z"})
        for ax in ("XX", "XY", "XZ", "YY", "YZ", "ZZ"):
            meaning[f"{ax}{j}"] = f"I{j}{ax.lower()} about joint {j}'s origin"
    if n:
        meaning[f"M{n}"] += " (+ mL)"
    link = tuple(j for j in range(1, n + 1) for _ in CHAIN_LINK)
    axis = tuple(int(np.argmax(np.abs(a))) if np.isclose(np.abs(a).max(), 1.0) else 2
                 for _, _, _, a in joints)
    return Regressor(robot, names, meaning, link, partial(_chain_Y, joints, g),
                     partial(_chain_pi, n), axis)


def _chain_Y(joints, g, q, qd, qdd):
    """Y (N, n, 10 n) of the chain `joints` (:func:`_chain_joints`) under gravity g
    (m/s²): joint j ≤ i feels S_jᵀ X_{j..i}ᵀ A_i π_i [Atkeson, An and Hollerbach 1986]."""
    frames, blocks = _chain_links(joints, g, q, qd, qdd)
    return _chain_joint_rows(joints, frames, blocks, q.shape[0])


def _chain_links(joints, g, q, qd, qdd) -> tuple:
    """The outward pass: per link i its frame (R, r) in its parent's and A_i (N, 6, 10),
    the force (n, f) = I_i a_i + v_i ×* I_i v_i that its motion asks, linear in its ten
    parameters; the motion propagated as :func:`twodof.robots.chain.chain_dynamics` does,
    the base accelerating up by g for gravity."""
    N = q.shape[0]
    w = np.zeros((N, 3))
    v = np.zeros((N, 3))
    aw = np.zeros((N, 3))
    av = np.zeros((N, 3))
    av[:, 2] = g                              # the base accelerates up: gravity
    frames, blocks = [], []
    for i, (rev, R0, p0, a) in enumerate(joints):
        if rev:
            R = R0 @ _rodrigues(a, q[:, i])
            r = np.broadcast_to(p0, (N, 3))
        else:
            R = np.broadcast_to(R0, (N, 3, 3))
            r = p0 + np.outer(q[:, i], R0 @ a)
        frames.append((R, r))
        Rt = np.swapaxes(R, 1, 2)
        # motion into frame i: (Rᵀ ω, Rᵀ (v − r × ω)), as chain_dynamics
        w_i = np.einsum("nab,nb->na", Rt, w)
        v_i = np.einsum("nab,nb->na", Rt, v - np.cross(r, w))
        aw_i = np.einsum("nab,nb->na", Rt, aw)
        av_i = np.einsum("nab,nb->na", Rt, av - np.cross(r, aw))
        s, sd = np.outer(qd[:, i], a), np.outer(qdd[:, i], a)
        if rev:                                # S = (a, 0)
            w_i = w_i + s
            aw_i = aw_i + sd + np.cross(w_i, s)
            av_i = av_i + np.cross(v_i, s)
        else:                                  # S = (0, a)
            v_i = v_i + s
            av_i = av_i + sd + np.cross(w_i, s)
        w, v, aw, av = w_i, v_i, aw_i, av_i
        # A_i: the link's force (n, f) = I a + v ×* I v, linear in its ten parameters
        A = np.zeros((N, 6, 10))
        lin = av + np.cross(w, v)
        W = _skew(w)
        A[:, 0:3, 1:4] = -_skew(lin)
        A[:, 0:3, 4:10] = _sym_op(aw) + W @ _sym_op(w)
        A[:, 3:6, 0] = lin
        A[:, 3:6, 1:4] = _skew(aw) + W @ W
        blocks.append(A)
    return frames, blocks


def _chain_joint_rows(joints, frames, blocks, N: int):
    """The inward pass: each link's A_i carried to every joint j ≤ i through the frames,
    (R n + r × R f, R f), and projected on the joint's motion S_j (its axis on n for a
    revolute joint, on f for a prismatic one)."""
    n = len(joints)
    out = np.zeros((N, n, 10 * n))
    for i in range(n):
        F = blocks[i]
        for j in range(i, -1, -1):
            rev, a = joints[j][0], joints[j][3]
            out[:, j, 10 * i:10 * i + 10] = a @ (F[:, 0:3] if rev else F[:, 3:6])
            if j:
                # to the parent's frame: (R n + r × R f, R f) for all ten columns
                R, r = frames[j]
                RF = R @ np.concatenate([F[:, 0:3], F[:, 3:6]], axis=2)
                nn, f = RF[:, :, :10], RF[:, :, 10:]
                F = np.concatenate([nn + _skew(r) @ f, f], axis=1)
    return out


def _chain_pi(n, rob):
    """π of a chain robot `rob`: per link m, m c and the inertia about the joint frame's
    origin, I_c + m (|c|² 1 − c cᵀ); the payload (mL, JL at pL) folded into link n."""
    p = rob.params
    out = []
    for j in range(1, n + 1):
        m = p[f"m{j}"]
        c = np.array([p[f"c{j}x"], p[f"c{j}y"], p[f"c{j}z"]])
        Ic = np.array([[p[f"I{j}xx"], p[f"I{j}xy"], p[f"I{j}xz"]],
                       [p[f"I{j}xy"], p[f"I{j}yy"], p[f"I{j}yz"]],
                       [p[f"I{j}xz"], p[f"I{j}yz"], p[f"I{j}zz"]]])
        h, IO = m * c, Ic + m * (c @ c * np.eye(3) - np.outer(c, c))
        if j == n:                              # the payload, as chain_prepare adds it
            mL, JL = p["mL"], p["JL"]
            pL = np.array([p["pLx"], p["pLy"], p["pLz"]])
            m, h = m + mL, h + mL * pL
            IO = IO + JL * np.eye(3) + mL * (pL @ pL * np.eye(3) - np.outer(pL, pL))
        out += [m, *h, IO[0, 0], IO[0, 1], IO[0, 2], IO[1, 1], IO[1, 2], IO[2, 2]]
    return out


_KINDS = {"planar2": _planar2, "scara4": _scara4, "chain": _chain}


def regressor(robot) -> Regressor:
    """The regressor of a rigid robot of a kind identification knows (planar2, scara4, an
    arm from a URDF).

    Parameters
    ----------
    robot : RigidRobot
        One robot (not a batch) of kind planar2, scara4 or chain (an arm from a URDF).

    Returns
    -------
    Regressor

    Raises
    ------
    IdentifyError
        A flexible-joint robot, a robot of another kind, or a batch of variants.

    References
    ----------
    Atkeson, An and Hollerbach (1986), the Newton–Euler equations in regressor form (the
    chain); Bisso (1999), (4.1)–(4.3) and (A.2)–(A.4) (planar2 and scara4).
    """
    kind = getattr(getattr(type(robot), "KIND", None), "name", None)
    if getattr(robot, "FLEXIBLE", False) or kind not in _KINDS:
        raise IdentifyError(f"{getattr(robot, 'name', robot)}: identification knows the rigid "
                            f"kinds {', '.join(_KINDS)} (an arm from a URDF is 'chain'), not "
                            f"{'a flexible-joint robot' if getattr(robot, 'FLEXIBLE', False) else kind!r}")
    if robot.batch_shape:
        raise IdentifyError(f"{robot.name}: one robot, not a batch of variants")
    return _KINDS[kind](robot)
