"""The arm the animation draws (twodof.viz.geometry, .mesh): its forward kinematics against
the dissertation's formulas and Pinocchio, its meshes against the URDF's own collision
meshes, and what cannot be drawn."""

import struct

import numpy as np
import pytest

from twodof import robots
from twodof.viz import VizError, arm_of
from twodof.viz.mesh import cluster

RNG = np.random.default_rng(26)


def test_the_planar_arm_ends_where_4_1_puts_the_end_point():
    """(4.1): x = l1 c1 + l2 c12, y = l1 s1 + l2 s12 (Planar2.forward_kinematics), drawn in
    the view's vertical x-z plane; the elbow at l1 (c1, s1) by hand."""
    rob = robots.load("planar2", "real")
    arm = arm_of(rob)
    q = RNG.uniform(-np.pi, np.pi, (50, 2))
    xy = rob.forward_kinematics(q)
    np.testing.assert_allclose(arm.flange_points(q), np.stack([xy[:, 0], 0 * xy[:, 0],
                                                              xy[:, 1]], -1), atol=1e-12)
    l1 = rob.params["l1"]
    elbow = np.stack([l1 * np.cos(q[:, 0]), 0 * q[:, 0], l1 * np.sin(q[:, 0])], -1)
    np.testing.assert_allclose(arm.joint_points(q)[:, 1], elbow, atol=1e-12)
    # gravity is -z, the picture's "down": q1 = -pi/2 hangs the arm straight down
    np.testing.assert_allclose(arm.flange_points([-np.pi / 2, 0.0]), [0, 0, -1.8], atol=1e-12)


def test_the_scara_pose_is_a_1_as_printed():
    """T_0^4 of (A.1), written out here from the printed matrix, with d0 != 0 (the data
    file has 0) so that its place is checked too."""
    rob = robots.load("scara4", {"d0": 0.35})
    arm = arm_of(rob)
    p = rob.params
    for q in RNG.uniform([-3, -3, 0, -3], [3, 3, 0.3, 3], (20, 4)):
        c1, s1 = np.cos(q[0]), np.sin(q[0])
        c12, s12 = np.cos(q[0] + q[1]), np.sin(q[0] + q[1])
        c4, s4 = np.cos(q[3]), np.sin(q[3])
        T = np.array([[c4 * c12 + s4 * s12, -s4 * c12 + c4 * s12, 0, p["l1"] * c1 + p["l2"] * c12],
                      [c4 * s12 - s4 * c12, -s4 * s12 - c4 * c12, 0, p["l1"] * s1 + p["l2"] * s12],
                      [0, 0, -1, p["d0"] - q[2]],
                      [0, 0, 0, 1]])
        np.testing.assert_allclose(arm.fk(q)[3], T, atol=1e-12)
        np.testing.assert_allclose(arm.flange_points(q), T[:3, 3], atol=1e-12)
        np.testing.assert_allclose(arm.joint_points(q)[0], [0, 0, p["d0"]], atol=1e-12)


def test_a_flexible_robot_is_drawn_as_its_rigid_model():
    flex = robots.load("planar2-flexible", "real")
    q = RNG.uniform(-3, 3, (5, 2))
    np.testing.assert_array_equal(arm_of(flex).fk(q), arm_of(flex.rigid).fk(q))


pin = pytest.importorskip("pinocchio")


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_a_urdf_arms_bodies_are_pinocchios_joint_frames(name):
    """Every body pose and the flange against Pinocchio's forward kinematics of the URDF
    file (the panda with its fingers locked, as twodof loads it)."""
    rob = robots.load(name)
    arm = arm_of(rob)
    model = pin.buildModelFromUrdf(rob.source)
    lock = [model.getJointId(j) for j in robots.ARMS[name][1]]
    if lock:
        model = pin.buildReducedModel(model, lock, pin.neutral(model))
    data = model.createData()
    for _ in range(10):
        q = RNG.uniform(-2, 2, rob.n)
        pin.framesForwardKinematics(model, data, q)
        T = arm.fk(q)
        for i in range(rob.n):
            np.testing.assert_allclose(T[i], data.oMi[i + 1].homogeneous, atol=1e-12)
        np.testing.assert_allclose(arm.flange_points(q),
                                   data.oMf[model.getFrameId(rob.flange)].translation,
                                   atol=1e-12)


def _stl(path):
    """Vertices of a binary STL, read here (80-byte header, count, 50-byte records)."""
    b = path.read_bytes()
    n = struct.unpack_from("<I", b, 80)[0]
    rec = np.frombuffer(b, dtype=np.dtype([("n", "<f4", 3), ("v", "<f4", (3, 3)),
                                           ("a", "<u2")]), count=n, offset=84)
    return rec["v"].reshape(-1, 3).astype(float)


def test_the_ur5_is_drawn_with_its_visual_meshes_where_its_collision_meshes_are():
    """Each moving link's visual mesh (DAE, loaded by Pinocchio and simplified) spans the
    same box as the URDF's collision mesh of that link (binary STL, read here) within
    1.5 cm: the meshes are in their link's frame, at their scale and the right way up. The
    base's visual mesh lies inside its collision box (its DAE has no triangles at the cable
    outlet the collision mesh covers, y < -0.074 m)."""
    from pathlib import Path
    rob = robots.load("ur5")
    arm = arm_of(rob)
    meshes = [(b, s) for b, s in arm.shapes if s.kind == "mesh"]
    assert len(meshes) == 7 and not arm.notes                # the base and six links
    assert [b for b, _ in meshes] == [-1, 0, 1, 2, 3, 4, 5]
    folder = Path(rob.source).parents[1] / "meshes" / "ur5" / "collision"
    names = ["base", "shoulder", "upperarm", "forearm", "wrist1", "wrist2", "wrist3"]
    for (body, s), nm in zip(meshes, names):
        R, p = s.pose[:3, :3], s.pose[:3, 3]     # the same <origin> as the collision mesh's
        W = arm.meshes[s.mesh][0].astype(float) @ R.T + p
        C = _stl(folder / f"{nm}.stl") @ R.T + p
        if nm == "base":
            assert np.all(W.min(0) >= C.min(0) - 0.015) and np.all(W.max(0) <= C.max(0) + 0.015)
            continue
        np.testing.assert_allclose(W.min(0), C.min(0), atol=0.015, err_msg=nm)
        np.testing.assert_allclose(W.max(0), C.max(0), atol=0.015, err_msg=nm)
    tris = sum(len(F) for _, F in arm.meshes)
    assert 3000 < tris < 20000                    # from 98 588: a software renderer's frame


def test_an_arm_without_meshes_is_drawn_as_rods_and_says_so():
    text = ('<robot name="t"><link name="base"/>'
            '<link name="a"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" '
            'iyy="0.1" iyz="0" izz="0.1"/></inertial></link>'
            '<joint name="j1" type="revolute"><parent link="base"/><child link="a"/>'
            '<origin xyz="0 0 0.5"/><axis xyz="0 1 0"/>'
            '<limit lower="-1" upper="1" effort="10" velocity="1"/></joint></robot>')
    arm = arm_of(robots.from_urdf(text))
    assert {s.kind for _, s in arm.shapes} == {"cylinder"} and arm.meshes == ()
    assert "rods" in arm.notes[0]


def test_what_cannot_be_drawn_is_refused_by_name():
    with pytest.raises(VizError, match="ch3-plant"):
        arm_of(robots.load("ch3-plant"))
    with pytest.raises(VizError, match="batch"):
        arm_of(robots.load("planar2", {"l1": np.array([1.0, 1.1])}))


def test_clustering_moves_no_vertex_further_than_its_cell_and_keeps_the_winding():
    """A finely meshed unit sphere: every output vertex lies within the cell diagonal of
    the surface (|v| = 1 +- sqrt(3) h), far fewer triangles remain, and they still face
    outwards (normals . centres > 0, as the input's)."""
    u, v = np.meshgrid(np.linspace(0, np.pi, 120), np.linspace(0, 2 * np.pi, 240),
                       indexing="ij")
    P = np.stack([np.sin(u) * np.cos(v), np.sin(u) * np.sin(v), np.cos(u)], -1).reshape(-1, 3)
    i = np.arange(119)[:, None] * 240 + np.arange(239)[None, :]
    F = np.concatenate([np.stack([i, i + 240, i + 1], -1).reshape(-1, 3),
                        np.stack([i + 1, i + 240, i + 241], -1).reshape(-1, 3)])
    A = P[F]
    area = np.linalg.norm(np.cross(A[:, 1] - A[:, 0], A[:, 2] - A[:, 0]), axis=1)
    F = F[area > 1e-12]                                # the poles' degenerate slivers
    h = 0.1
    V2, F2 = cluster(P, F, h)
    assert len(F2) < 0.1 * len(F)
    r = np.linalg.norm(V2, axis=1)
    assert np.all(np.abs(r - 1) <= np.sqrt(3) * h)
    B = V2[F2.astype(int)]
    n = np.cross(B[:, 1] - B[:, 0], B[:, 2] - B[:, 0])
    assert np.mean(np.einsum("ij,ij->i", n, B.mean(1)) > 0) > 0.99
    V0, F0 = cluster(P, F, 0.0)
    assert len(F0) == len(F)


def test_a_visuals_origin_and_size_are_the_urdfs(tmp_path):
    """Primitive <visual>s with an <origin>: each solid's pose at q is Pinocchio's geometry
    placement oMg, its size the URDF's (a box's edges, a cylinder's radius and length)."""
    vis = ('<visual><origin xyz="0.1 -0.2 0.3" rpy="0.4 -0.5 0.6"/><geometry>{g}</geometry>'
           '</visual>')
    link = ('<link name="{n}"><inertial><mass value="1"/><inertia ixx="0.1" ixy="0" ixz="0" '
            'iyy="0.1" iyz="0" izz="0.1"/></inertial>{v}</link>')
    joint = ('<joint name="{n}" type="revolute"><parent link="{p}"/><child link="{c}"/>'
             '<origin xyz="0 0.1 0.5" rpy="0.3 0 0"/><axis xyz="0 1 0"/>'
             '<limit lower="-1" upper="1" effort="10" velocity="1"/></joint>')
    text = ('<robot name="t"><link name="base"/>'
            + link.format(n="a", v=vis.format(g='<box size="0.3 0.1 0.05"/>'))
            + link.format(n="b", v=vis.format(g='<cylinder radius="0.04" length="0.6"/>'))
            + joint.format(n="j1", p="base", c="a") + joint.format(n="j2", p="a", c="b")
            + "</robot>")
    path = tmp_path / "t.urdf"
    path.write_text(text)
    rob = robots.from_urdf(path)
    arm = arm_of(rob)
    assert [(b, s.kind) for b, s in arm.shapes] == [(0, "box"), (1, "cylinder")]
    assert arm.shapes[0][1].size == pytest.approx((0.3, 0.1, 0.05))
    assert arm.shapes[1][1].size == pytest.approx((0.04, 0.6))
    model = pin.buildModelFromUrdf(str(path))
    geom = pin.buildGeomFromUrdf(model, str(path), pin.VISUAL)
    data, gdata = model.createData(), geom.createData()
    q = np.array([0.7, -0.4])
    pin.forwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, geom, gdata)
    T = arm.fk(q)
    for (b, s), M in zip(arm.shapes, gdata.oMg):
        np.testing.assert_allclose(T[b] @ s.pose, M.homogeneous, atol=1e-12)
