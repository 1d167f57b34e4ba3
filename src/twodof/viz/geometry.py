"""The arm drawn from a robot object: its moving bodies, their solids, joints and flange,
and the forward kinematics that places every body (vectorized over samples).

- The planar robot of sec. 4.3 (Table 4.1) in the vertical x-z plane of the view: q1 from
  the horizontal x axis, q2 relative to link 1, both about -y, so that the dissertation's
  (x, y) is the view's (x, z) and gravity points along -z. Links are boxes of lengths
  l1, l2.
- The SCARA of appendix A: bodies are the Denavit-Hartenberg frames of Table A.1
  (``Scara4.dh_table``), link i a box along -x_i from frame i's origin (length a_i), the
  quill (d3) a rod along frame 3's z axis, the tool a small plate turned by theta4.
- A URDF arm (:class:`~twodof.robots.ChainRobot`): bodies are the joint frames (the ones
  the chain's dynamics use); solids are the URDF's visual geometry as Pinocchio loads it
  (``buildGeomFromUrdf``: meshes, STL or DAE, through coal's loader, and primitives),
  else a rod from each joint to the next.
- A flexible robot is drawn as its rigid model (the rotor angles are a second arm, see
  :mod:`twodof.viz.frames`).

Lengths in m, angles in rad, poses 4x4 homogeneous matrices in the base frame (z up).
"""

from __future__ import annotations

import functools
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import TwoDOFError
from ..robots import ChainRobot, FlexibleRobot, Planar2, Scara4
from ..robots.kinematics import dh_transform
from ..robots.urdf import _erd_root
from .mesh import cluster

__all__ = ["VizError", "Shape", "Joint", "Arm", "arm_of", "MESH_CELL"]

#: meshes are simplified on a grid of this cell, relative to the arm's reach (1.24 cm on
#: the UR5: its 95,672 visual triangles become 7,205), see :mod:`twodof.viz.mesh`
MESH_CELL = 0.01


class VizError(TwoDOFError, ValueError):
    """A robot or a result that cannot be drawn as asked."""


@dataclass(frozen=True, eq=False)
class Shape:
    """A solid fixed to a body: ``kind`` "box" (size = edge lengths x, y, z), "cylinder"
    (size = radius, length; its axis is the local z), "sphere" (size = radius,) or
    "mesh" (``mesh`` indexes :attr:`Arm.meshes`); ``pose`` 4x4 in the body's frame;
    ``color`` an RGB triple in 0..1 (None: the arm's colour).

    Attributes
    ----------
    kind : str
        ``"box"``, ``"cylinder"``, ``"sphere"`` or ``"mesh"``.
    size : tuple of float
        m: a box's edge lengths (x, y, z); a cylinder's (radius, length), its axis the
        local z; a sphere's (radius,); empty for a mesh.
    pose : ndarray, shape (4, 4)
        Its placement in the body's frame (m).
    mesh : int
        For a mesh, its index in :attr:`Arm.meshes`; else -1.
    color : tuple of float, optional
        RGB in 0..1; None: the arm's colour (its track's).
    """

    kind: str
    size: tuple
    pose: np.ndarray
    mesh: int = -1
    color: tuple | None = None


@dataclass(frozen=True, eq=False)
class Joint:
    """Joint ``index`` (0-based) drawn on ``body`` (the body it moves): its origin and unit
    axis in that body's frame, and its type "R" or "P".

    Attributes
    ----------
    index : int
        The joint, 0-based.
    body : int
        The body it moves (an index into the poses ``Arm.fk`` gives).
    origin : ndarray, shape (3,)
        Its origin in that body's frame, m.
    axis : ndarray, shape (3,)
        Its unit axis in that body's frame.
    type : str
        ``"R"`` (revolute) or ``"P"`` (prismatic).
    """

    index: int
    body: int
    origin: np.ndarray
    axis: np.ndarray
    type: str


@dataclass(frozen=True, eq=False)
class Arm:
    """What the animation draws of a robot.

    ``fk(q)`` maps joint positions (..., n) to the poses of the moving bodies in the base
    frame, (..., bodies, 4, 4). ``shapes`` are (body, Shape) pairs, body -1 being the
    fixed base. ``flange`` is (body, point in its frame) where a payload sits.
    ``skeleton`` are thin rods along the chain (the rotor arm of a flexible robot).
    ``scale`` (m) sizes markers and arrows; ``view`` is the direction from the scene's
    centre to the camera; ``grid`` the pose of the floor (or wall) grid, whose plane is
    its local x-z plane.

    Attributes
    ----------
    name : str
        The robot's name.
    n : int
        Joints.
    bodies : int
        Moving bodies (one per joint for every kind drawn here).
    fk : callable
        ``fk(q)``: joint positions (..., n), rad (m), -> the bodies' poses in the base
        frame, (..., bodies, 4, 4).
    shapes : tuple of (int, Shape)
        The solids, each on its body (-1: the fixed base).
    joints : tuple of Joint
        The joints, in order.
    flange : tuple
        (body, point (3,) in its frame, m): where a payload sits.
    skeleton : tuple of (int, Shape)
        Thin rods along the chain and a ball at each joint: the rotor arm of a flexible
        robot.
    scale : float
        The arm's size, m (its reach): markers, arrows and the grid are sized by it.
    view : tuple of float
        The direction from the scene's centre to the camera.
    grid : ndarray, shape (4, 4)
        The pose of the floor (or wall) grid, in its local x-z plane.
    meshes : tuple
        (vertices float32 (V, 3) m, triangles uint32 (T, 3)) of each mesh a Shape names.
    notes : tuple of str
        What was drawn otherwise than asked (a mesh not found: links drawn as rods).
    joint_names : tuple of str
        The robot's joints.
    joint_types : tuple of str
        ``"R"`` or ``"P"`` per joint.
    """

    name: str
    n: int
    bodies: int
    fk: object
    shapes: tuple
    joints: tuple
    flange: tuple
    skeleton: tuple
    scale: float
    view: tuple
    grid: np.ndarray
    meshes: tuple = ()            #: (vertices float32 (V, 3), triangles uint32 (T, 3))
    notes: tuple = ()             #: what was drawn otherwise than asked (a mesh not found)
    joint_names: tuple = ()
    joint_types: tuple = field(default=())

    def flange_points(self, q) -> np.ndarray:
        """Base coordinates of the flange point at q, shape (..., 3).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint positions, rad (m for a prismatic joint).

        Returns
        -------
        ndarray, shape (..., 3)
            m, in the base frame.
        """
        b, p = self.flange
        T = self.fk(q)[..., b, :, :]
        return T[..., :3, :3] @ np.asarray(p, float) + T[..., :3, 3]

    def joint_points(self, q) -> np.ndarray:
        """Base coordinates of every joint's origin at q, shape (..., n, 3).

        Parameters
        ----------
        q : array_like, shape (..., n)
            Joint positions, rad (m for a prismatic joint).

        Returns
        -------
        ndarray, shape (..., n, 3)
            m, in the base frame.
        """
        T = self.fk(q)
        out = [T[..., j.body, :3, :3] @ j.origin + T[..., j.body, :3, 3] for j in self.joints]
        return np.stack(out, -2)


# --------------------------------------------------------------------- small helpers

def _pose(R=None, p=(0.0, 0.0, 0.0)) -> np.ndarray:
    T = np.eye(4)
    if R is not None:
        T[:3, :3] = R
    T[:3, 3] = p
    return T


def _rot_axis(axis, q) -> np.ndarray:
    """Rotation matrices about the unit `axis` by angles q (Rodrigues), shape q.shape + (3, 3)."""
    a = np.asarray(axis, float)
    K = np.array([[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]])
    q = np.asarray(q, float)[..., None, None]
    return np.eye(3) + np.sin(q) * K + (1.0 - np.cos(q)) * (K @ K)


def _z_to(v) -> np.ndarray:
    """A rotation taking the local z axis onto the direction v."""
    v = np.asarray(v, float)
    v = v / np.linalg.norm(v)
    z = np.array([0.0, 0.0, 1.0])
    c = float(z @ v)
    if c > 1 - 1e-12:
        return np.eye(3)
    if c < -1 + 1e-12:
        return np.diag([1.0, -1.0, -1.0])
    k = np.cross(z, v)
    s = np.linalg.norm(k)
    return _rot_axis(k / s, math.atan2(s, c))


def _rod(p0, p1, radius) -> Shape | None:
    """A cylinder from p0 to p1 (body coordinates), None if they coincide."""
    p0, p1 = np.asarray(p0, float), np.asarray(p1, float)
    d = p1 - p0
    L = float(np.linalg.norm(d))
    if L < 1e-9:
        return None
    return Shape("cylinder", (radius, L), _pose(_z_to(d), 0.5 * (p0 + p1)))


def _hub(origin, axis, radius, length) -> Shape:
    return Shape("cylinder", (radius, length), _pose(_z_to(axis), origin))


@functools.singledispatch
def arm_of(robot) -> Arm:
    """The :class:`Arm` of a robot: planar2, scara4 (and their flexible sets), or a URDF arm.

    Dispatched on the robot's class (``functools.singledispatch``): a flexible robot is
    drawn as its rigid model; a URDF arm with its visual geometry as Pinocchio loads it
    (meshes simplified by :func:`twodof.viz.mesh.cluster` on a cell of
    ``MESH_CELL`` times its reach), or with rods when there is none or it cannot be
    loaded (said in ``notes``).

    Parameters
    ----------
    robot : robot model
        One robot (not a batch of variants): a :class:`~twodof.robots.Planar2`,
        :class:`~twodof.robots.Scara4`, :class:`~twodof.robots.ChainRobot` or a
        ``twodof.robots.FlexibleRobot`` of either of the first two.

    Returns
    -------
    Arm

    Raises
    ------
    VizError
        A robot of another kind, or a batch of variants.
    """
    raise VizError(f"no 3D drawing for robot {getattr(robot, 'name', robot)!r}: twodof draws "
                   "the planar robot, the SCARA (and their flexible sets) and URDF arms")


@arm_of.register
def _(robot: FlexibleRobot) -> Arm:
    return arm_of(robot.rigid)


def _one(robot, keys):
    """Scalar parameters of one robot (a batch has no single drawing)."""
    if robot.batch_shape:
        raise VizError(f"{robot.name}: a batch of {robot.batch_shape} robot variants has no "
                       "single drawing; draw one variant")
    return [float(robot.params[k]) for k in keys]


# --------------------------------------------------------------------- planar robot

@arm_of.register
def _(robot: Planar2) -> Arm:
    l1, l2 = _one(robot, ("l1", "l2"))
    axis = np.array([0.0, -1.0, 0.0])        # q from +x towards +z: a rotation about -y

    def fk(q):
        q = np.asarray(q, float)
        T1 = np.zeros(q.shape[:-1] + (4, 4))
        T1[..., :3, :3] = _rot_axis(axis, q[..., 0])
        T1[..., 3, 3] = 1.0
        T2 = T1 @ (_pose(p=(l1, 0.0, 0.0)) @ _embed(_rot_axis(axis, q[..., 1])))
        return np.stack([T1, T2], -3)

    s = l1 + l2
    w = 0.045 * s
    joints = (Joint(0, 0, np.zeros(3), axis, "R"), Joint(1, 1, np.zeros(3), axis, "R"))
    y = np.array([0.0, 1.0, 0.0])
    shapes = (
        (-1, Shape("box", (0.16 * s, 0.02 * s, 0.16 * s), _pose(p=(0.0, 0.09 * s, 0.0)),
                   color=(0.45, 0.45, 0.5))),                              # the wall plate
        (-1, _hub((0.0, 0.045 * s, 0.0), y, 0.03 * s, 0.09 * s)),         # the shaft
        (0, Shape("box", (l1, 0.5 * w, w), _pose(p=(0.5 * l1, 0.0, 0.0)))),
        (0, _hub(np.zeros(3), y, 0.7 * w, 0.9 * w)),
        # link 2 in front of link 1 (the camera looks along +y)
        (1, Shape("box", (l2, 0.5 * w, 0.8 * w), _pose(p=(0.5 * l2, -0.6 * w, 0.0)))),
        (1, _hub((0.0, -0.3 * w, 0.0), y, 0.6 * w, 1.9 * w)),
    )
    grid = _pose(p=(0.0, 0.1 * s + 0.01, 0.0))       # the x-z plane, just behind the wall plate
    return Arm(name=robot.name, n=2, bodies=2, fk=fk, shapes=tuple(shapes), joints=joints,
               flange=(1, np.array([l2, 0.0, 0.0])),
               # the rotor arm in front of the links (towards the camera, -y), to be seen
               skeleton=_rods_between(
                   tuple(Joint(j.index, j.body, np.array([0.0, -1.5 * w, 0.0]), axis, "R")
                         for j in joints), (1, np.array([l2, -1.5 * w, 0.0])),
                   [np.array([l1, -1.5 * w, 0.0])], 0.009 * s),
               scale=s, view=(0.18, -1.0, 0.15), grid=grid,
               joint_names=robot.joint_names, joint_types=robot.joint_types)


def _embed(R) -> np.ndarray:
    T = np.zeros(np.shape(R)[:-2] + (4, 4))
    T[..., :3, :3] = R
    T[..., 3, 3] = 1.0
    return T


def _rods_between(joints, flange, next_origins, radius) -> tuple:
    """The skeleton: per body, a rod from its joint to the next joint's origin (given in
    this body's frame, `next_origins`) or, for the last body, to the flange; a ball at
    each joint."""
    out = []
    for k, j in enumerate(joints):
        end = next_origins[k] if k < len(next_origins) else (
            flange[1] if flange[0] == j.body else None)
        if end is not None:
            rod = _rod(j.origin, end, radius)
            if rod is not None:
                out.append((j.body, rod))
        out.append((j.body, Shape("sphere", (2.2 * radius,), _pose(p=j.origin))))
    return tuple(out)


# --------------------------------------------------------------------- SCARA

@arm_of.register
def _(robot: Scara4) -> Arm:
    l1, l2, d0 = _one(robot, ("l1", "l2", "d0"))
    d3max = float(robot.joint_limits[2][1])
    s = l1 + l2

    def fk(q):
        q = np.asarray(q, float)
        T, out = None, []
        for alpha, a, d, theta in robot.dh_table(q):      # Table A.1
            A = dh_transform(alpha, a, d, theta)
            T = A if T is None else T @ A
            out.append(T)
        return np.stack(out, -3)

    w = 0.14 * l1
    floor = d0 - d3max - 0.15 * s
    quill = d3max + 0.12 * s
    z = np.array([0.0, 0.0, 1.0])
    # joint 1's axis meets link 1 at (-l1, 0, 0) of frame 1, joint 2's at (-l2, 0, 0) of frame 2
    joints = (Joint(0, 0, np.array([-l1, 0.0, 0.0]), z, "R"),
              Joint(1, 1, np.array([-l2, 0.0, 0.0]), z, "R"),
              Joint(2, 2, np.zeros(3), z, "P"),
              Joint(3, 3, np.zeros(3), z, "R"))
    grey = (0.45, 0.45, 0.5)
    shapes = (
        (-1, Shape("cylinder", (0.11 * s, d0 - floor - 0.5 * w),
                   _pose(_z_to(z), (0.0, 0.0, 0.5 * (floor + d0 - 0.5 * w))), color=grey)),
        (0, Shape("box", (l1, w, 0.5 * w), _pose(p=(-0.5 * l1, 0.0, 0.0)))),
        (0, _hub((-l1, 0.0, 0.0), z, 0.65 * w, 0.8 * w)),
        # link 2 below link 1: frame 2's z points down (alpha2 = 180 deg)
        (1, Shape("box", (l2, 0.85 * w, 0.5 * w), _pose(p=(-0.5 * l2, 0.0, 0.55 * w)))),
        (1, _hub((-l2, 0.0, 0.3 * w), z, 0.55 * w, 1.3 * w)),
        (1, _hub((0.0, 0.0, 0.55 * w), z, 0.5 * w, 0.7 * w)),
        # the quill rises along -z3 (up) from the tool point
        (2, Shape("cylinder", (0.15 * w, quill), _pose(_z_to(z), (0.0, 0.0, -0.5 * quill)))),
        (3, Shape("box", (0.7 * w, 0.18 * w, 0.25 * w), _pose(p=(0.25 * w, 0.0, 0.1 * w)))),
    )
    flange = (3, np.zeros(3))
    return Arm(name=robot.name, n=4, bodies=4, fk=fk, shapes=shapes, joints=joints,
               flange=flange,
               skeleton=_rods_between(joints, flange, [np.zeros(3)] * 3, 0.02 * s),
               scale=s, view=(1.0, -1.3, 1.0),
               grid=_pose(_rot_axis((1.0, 0.0, 0.0), math.pi / 2), (0.0, 0.0, floor)),
               joint_names=robot.joint_names, joint_types=robot.joint_types)


# --------------------------------------------------------------------- URDF arms

def _chain_placements(robot: ChainRobot):
    """(R0, p0, axis) of every joint, from the chain's parameters."""
    p = robot.params
    out = []
    for i in range(1, robot.n + 1):
        R0 = np.array([[float(p[f"j{i}_R{r}{c}"]) for c in (1, 2, 3)] for r in (1, 2, 3)])
        p0 = np.array([float(p[f"j{i}_p{k}"]) for k in "xyz"])
        a = np.array([float(p[f"j{i}_a{k}"]) for k in "xyz"])
        out.append((R0, p0, a / np.linalg.norm(a)))
    return out


@arm_of.register
def _(robot: ChainRobot) -> Arm:
    if robot.batch_shape:
        raise VizError(f"{robot.name}: a batch of {robot.batch_shape} robot variants has no "
                       "single drawing; draw one variant")
    place = _chain_placements(robot)
    types = robot.joint_types
    n = robot.n

    def fk(q):
        q = np.asarray(q, float)
        T = np.broadcast_to(np.eye(4), q.shape[:-1] + (4, 4))
        out = []
        for i, (R0, p0, a) in enumerate(place):
            M = np.zeros(q.shape[:-1] + (4, 4))
            M[..., 3, 3] = 1.0
            if types[i] == "R":
                M[..., :3, :3] = R0 @ _rot_axis(a, q[..., i])
                M[..., :3, 3] = p0
            else:
                M[..., :3, :3] = R0
                M[..., :3, 3] = p0 + (R0 @ a) * q[..., i, None]
            T = T @ M
            out.append(T)
        return np.stack(out, -3)

    pL = np.array([float(robot.params[k]) for k in ("pLx", "pLy", "pLz")])
    nxt = [place[i + 1][1] for i in range(n - 1)]     # joint i+1's origin in body i
    reach = float(sum(np.linalg.norm(v) for v in nxt) + np.linalg.norm(pL))
    reach = reach if reach > 0 else 1.0
    joints = tuple(Joint(i, i, np.zeros(3), place[i][2], types[i]) for i in range(n))
    flange = (n - 1, pL)
    shapes, meshes, notes = _urdf_visuals(robot, place, MESH_CELL * reach)
    if not shapes:
        r = 0.025 * reach
        shapes = []
        for i in range(n):
            end = nxt[i] if i < n - 1 else pL
            rod = _rod(np.zeros(3), end, r)
            if rod is not None:
                shapes.append((i, rod))
            shapes.append((i, _hub(np.zeros(3), place[i][2], 1.5 * r, 3.5 * r)))
        shapes.append((-1, Shape("cylinder", (3 * r, 2 * r), _pose(p=(0.0, 0.0, -r)),
                                 color=(0.45, 0.45, 0.5))))
    return Arm(name=robot.name, n=n, bodies=n, fk=fk, shapes=tuple(shapes), joints=joints,
               flange=flange, skeleton=_rods_between(joints, flange, nxt, 0.012 * reach),
               scale=reach, view=(1.2, -1.5, 0.8),
               grid=_pose(_rot_axis((1.0, 0.0, 0.0), math.pi / 2)),
               meshes=tuple(meshes), notes=tuple(notes),
               joint_names=robot.joint_names, joint_types=robot.joint_types)


def _package_dirs(urdf: Path) -> list:
    """Where package:// mesh paths are looked for: the URDF's folder and its parents, and
    example-robot-data's share/ folder when it is installed."""
    dirs = [str(p) for p in [urdf.parent, *list(urdf.parents)[:4]]]
    try:
        dirs.append(str(_erd_root().parents[1]))
    except TwoDOFError:
        pass
    return dirs


def _urdf_visuals(robot: ChainRobot, place, cell: float):
    """(shapes, meshes, notes) from the URDF's <visual> elements, as Pinocchio loads them;
    ([], [], notes) when there are none or they cannot be loaded."""
    src = Path(robot.source) if robot.source else None
    if src is None or not src.is_file():
        return [], [], ("no URDF file to read visual geometry from: links drawn as rods",)
    try:
        st = os.stat(src)
        key = tuple((tuple(map(tuple, R0.tolist())), tuple(p0.tolist())) for R0, p0, _ in place)
        return _load_visuals(str(src), st.st_mtime_ns, st.st_size, robot.joint_names, key,
                             cell)
    except VizError as e:
        return [], [], (str(e),)


@functools.lru_cache(maxsize=8)
def _load_visuals(path, mtime_ns, size, joint_names, place, cell):
    import pinocchio as pin
    try:
        model = pin.buildModelFromUrdf(path)
        geom = pin.buildGeomFromUrdf(model, path, pin.VISUAL, package_dirs=_package_dirs(
            Path(path)))
    except Exception as e:           # noqa: BLE001 - Pinocchio raises RuntimeError, ValueError
        msg = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise VizError(f"visual geometry of {path} not loaded ({msg}): links drawn as rods") \
            from None
    names = list(model.names)[1:]
    extra = [k for k, nm in enumerate(names, start=1) if nm not in joint_names]
    if extra:
        model, geom = pin.buildReducedModel(model, geom, extra, pin.neutral(model))
    if tuple(model.names[1:]) != tuple(joint_names):
        raise VizError(f"{path}: the URDF's joints {list(model.names[1:])} are not the "
                       f"robot's {list(joint_names)}: links drawn as rods")
    for i, (R0, p0) in enumerate(place, start=1):
        M = model.jointPlacements[i]
        if not (np.allclose(M.rotation, np.array(R0), atol=1e-9)
                and np.allclose(M.translation, np.array(p0), atol=1e-9)):
            raise VizError(f"{path}: joint {model.names[i]} sits elsewhere in the URDF than in "
                           "the robot (a joint locked away from 0?): links drawn as rods")
    import coal
    shapes, meshes, notes = [], [], []
    for o in geom.geometryObjects:
        body = int(o.parentJoint) - 1
        T = np.asarray(o.placement.homogeneous, float)
        color = tuple(float(c) for c in np.asarray(o.meshColor)[:3])
        g = o.geometry
        if isinstance(g, coal.BVHModelBase):
            F = np.array([[t[0], t[1], t[2]] for t in (g.tri_indices(k) for k in
                                                         range(g.num_tris))], np.int64)
            meshes.append(cluster(np.asarray(g.vertices(), float), F, cell))
            shapes.append((body, Shape("mesh", (), T, mesh=len(meshes) - 1, color=color)))
        elif isinstance(g, coal.Box):
            shapes.append((body, Shape("box", tuple(2 * np.asarray(g.halfSide)), T, color=color)))
        elif isinstance(g, coal.Cylinder):
            shapes.append((body, Shape("cylinder", (g.radius, 2 * g.halfLength), T, color=color)))
        elif isinstance(g, coal.Sphere):
            shapes.append((body, Shape("sphere", (g.radius,), T, color=color)))
        elif isinstance(g, coal.Capsule):
            shapes.append((body, Shape("cylinder", (g.radius, 2 * g.halfLength), T, color=color)))
        else:
            notes.append(f"visual {o.name}: {type(g).__name__} not drawn")
    return shapes, meshes, notes
