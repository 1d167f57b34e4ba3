"""Robots from a URDF: a serial chain of revolute, continuous and prismatic joints
as a :class:`~twodof.robots.chain.ChainRobot`, parsed with Pinocchio (PyPI ``pin``,
the ``urdf`` extra), which also merges the links that fixed joints attach.

The arms shipped by ``example-robot-data`` load by name (:data:`SHIPPED`): the
package installs its URDFs as data files and no importable module, so they are
found through the installed distribution's file list.

The description is checked before Pinocchio sees it (:mod:`.urdf_checks`), so that a
bad one is refused with one line naming the link or joint; on Pinocchio's model,
a moving link without mass and a tree that is not a chain (lock the joints of the
other branches). What the parser still writes to stderr (an unreadable ``<visual>``,
which it skips) becomes one warning.
"""

from __future__ import annotations

import contextlib
import functools
import math
import os
import re
import sys
import tempfile
import warnings
from importlib import metadata
from pathlib import Path

import numpy as np

from .base import RobotError
from .chain import ChainRobot, chain_parameters
from .urdf_checks import check_urdf, read_urdf

__all__ = ["from_urdf", "SHIPPED", "shipped_path", "mujoco_model", "random_chain_urdf"]

#: arms of example-robot-data loadable by name: (file, fixed joints held, at what)
SHIPPED = {
    "ur3": ("ur_description/urdf/ur3_robot.urdf", {}),
    "ur5": ("ur_description/urdf/ur5_robot.urdf", {}),
    "ur10": ("ur_description/urdf/ur10_robot.urdf", {}),
    "panda": ("panda_description/urdf/panda.urdf",
              {"panda_finger_joint1": 0.0, "panda_finger_joint2": 0.0}),
}


def _need_pin():
    try:
        import pinocchio
    except ImportError:
        raise RobotError("robots from URDF need Pinocchio: pip install \"twodof[urdf]\" "
                         "(PyPI package pin)") from None
    return pinocchio


@functools.cache
def _erd_root() -> Path:
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise RobotError("the shipped arms need example-robot-data: pip install "
                         "\"twodof[urdf]\"") from None
    for f in dist.files or ():
        s = str(f).replace(os.sep, "/")
        if s.endswith("ur_description/urdf/ur5_robot.urdf"):
            return Path(dist.locate_file(f)).parents[2]
    raise RobotError("example-robot-data is installed but its robots/ directory was not found")


def shipped_path(name: str) -> Path:
    """The URDF file of a shipped arm.

    Parameters
    ----------
    name : str
        "ur3", "ur5", "ur10" or "panda".

    Returns
    -------
    Path

    Raises
    ------
    RobotError
        Not a shipped arm, or example-robot-data lacks the file.
    """
    if name not in SHIPPED:
        raise RobotError(f"no shipped arm {name!r}; shipped: {', '.join(SHIPPED)}")
    p = _erd_root() / SHIPPED[name][0]
    if not p.is_file():
        raise RobotError(f"{name}: {p} is missing from example-robot-data")
    return p



_PARSER_LINE = re.compile(r"^(Error|Warning|Info|Debug):\s+(.*)$|^\s+at line \d+ in ")


@contextlib.contextmanager
def _fd2_captured():
    """Descriptor 2 into a temporary file while Pinocchio's URDF parser (urdfdom) runs: it
    writes its complaints there itself, several lines each, past Python. Yields a list
    that holds the captured text afterwards."""
    out = []
    try:
        if sys.stderr is not None:
            sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):           # no descriptor 2 (an embedded interpreter)
        yield out
        return
    with tempfile.TemporaryFile() as tmp:
        os.dup2(tmp.fileno(), 2)
        try:
            yield out
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            tmp.seek(0)
            out.append(tmp.read().decode("utf-8", "replace"))


def _build(pin, text, where):
    """Pinocchio's model of the description. The parser's own lines on stderr become one
    line: the error's message if it fails, a warning if it went on (a <visual> it could
    not read, say); anything else written to stderr meanwhile is passed on unchanged."""
    err = None
    with _fd2_captured() as captured:
        try:
            model = pin.buildModelFromXML(text)
        except Exception as e:      # noqa: BLE001 - Pinocchio raises RuntimeError, ValueError
            err = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
    said, other = [], []
    for line in "".join(captured).splitlines():
        m = _PARSER_LINE.match(line)
        if m is None:
            other.append(line)
        elif m.group(1) in ("Error", "Warning"):
            said.append(m.group(2).strip())
    if other and sys.stderr is not None:
        sys.stderr.write("\n".join(other) + "\n")
    if err is not None:
        raise RobotError(f"{where}: Pinocchio cannot build it: "
                         f"{'; '.join(said[:2]) if said else err}")
    if said:
        warnings.warn(f"{where}: Pinocchio's URDF parser skipped what it could not read: "
                      f"{'; '.join(said[:2])}", stacklevel=3)
    return model


def from_urdf(source, *, lock=(), payload=None, joint_limits=None, flange=None,
              g: float = 9.81, name: str | None = None) -> ChainRobot:
    """A rigid robot model from a URDF (a path or the text).

    Any serial arm of revolute, continuous and prismatic joints about any axis. The
    description is checked before Pinocchio reads it (every joint's ``<limit>``, finite
    numbers, one parent per link, masses and lengths within :data:`~twodof.robots.urdf_checks.MAX_MASS` and
    :data:`~twodof.robots.urdf_checks.MAX_LENGTH`); fixed links are merged into the link they hang from.

    Parameters
    ----------
    source : str or Path
        The URDF file, or its XML text.
    lock : sequence of joint names, or dict name -> position (rad or m)
        Joints held fixed (at 0, or at the given position), e.g. a gripper's fingers:
        their links become part of the link they hang from. Any joint can be locked,
        which turns a tree into a chain.
    payload : (mass kg, inertia kg m²), optional
        A load at the flange (an isotropic inertia about its centre).
    joint_limits : dict name -> (lo, hi) or array (n, 2), optional
        The ranges the joint models are bounded over (default: the URDF's; continuous
        joints -pi..pi).
    flange : str, optional
        The frame the payload sits at (default: "flange", "tool0", a frame ending in
        "tcp", "ee_link", else the deepest link fixed to the last joint).
    g : float
        Gravity (m/s²) along −z of the base (9.81: Pinocchio's and ROS's standard).
    name : str, optional
        The model's name (default: the URDF's robot name).

    Returns
    -------
    ChainRobot

    Raises
    ------
    RobotError
        A description that fails a check (the message names the joint or link and what
        it needs), or one Pinocchio cannot build.

    References
    ----------
    Carpentier et al. (2019), Pinocchio; the URDF format of ROS.
    """
    pin = _need_pin()
    text, where = read_urdf(source)
    locked = dict(lock) if isinstance(lock, dict) else {k: None for k in lock}
    root = check_urdf(text, where, locked)
    child_of = {j.get("name"): (j.find("child").get("link", "?") if j.find("child") is not None
                                else "?") for j in root.findall("joint")}
    model = _build(pin, text, where)
    unknown = [k for k in locked if k not in child_of]
    if unknown:
        raise RobotError(f"{where}: lock: no joint {unknown[0]!r}")
    if locked:
        model = _locked(pin, model, locked, where)
    n = _chain_length(model, where)
    params, types, names, lims, links, effort = _chain(pin, model, n, child_of, where)
    lims = _limits(lims, names, types, joint_limits, where)
    fl_name, pL = _flange(model, n, flange, where)
    mL, JL = (0.0, 0.0) if payload is None else _payload(payload, where)
    params.update(mL=mL, JL=JL, pLx=float(pL[0]), pLy=float(pL[1]), pLz=float(pL[2]),
                  g=float(g))
    assert tuple(params) == chain_parameters(n)
    robot_name = name or root.get("name") or "urdf-robot"
    return ChainRobot(params=params, joint_types=tuple(types), joint_names=tuple(names),
                      joint_limits=lims, name=robot_name, source=where, link_names=tuple(links),
                      effort_limits=tuple(e if e > 0 else math.inf for e in effort),
                      flange=fl_name)


def _locked(pin, model, locked: dict, where):
    """Pinocchio's model with the `locked` joints held (at their neutral position, or at
    the one given) and their links merged into the link they hang from."""
    q0 = pin.neutral(model)
    ids = []
    for nm, val in locked.items():
        jid = model.getJointId(nm)
        if jid >= model.njoints:            # a fixed joint: already merged
            continue
        jm = model.joints[jid]
        if val is not None:
            if jm.nq != 1:
                raise RobotError(f"{where}: lock: joint {nm} has {jm.nq} coordinates; it "
                                 "can be held at its neutral position only")
            q0[jm.idx_q] = float(val)
        ids.append(jid)
    return pin.buildReducedModel(model, sorted(ids), q0)


def _chain_length(model, where) -> int:
    """The number of moving joints, each hanging from the one before it (a serial chain)."""
    n = model.njoints - 1
    if n < 1:
        raise RobotError(f"{where}: no moving joints left")
    for i in range(1, model.njoints):
        if model.parents[i] != i - 1:
            raise RobotError(f"{where}: joint {model.names[i]} hangs from "
                             f"{model.names[model.parents[i]]}, not from "
                             f"{model.names[i - 1]}: the robot is a tree, not a chain; lock= "
                             "the joints of the other branches")
    return n


def _chain(pin, model, n: int, child_of: dict, where) -> tuple:
    """The chain's parameters from Pinocchio's model, joint by joint in the order of
    :func:`~twodof.robots.chain.chain_parameters`: its type and unit axis, its placement
    in the previous joint's frame (R, p), its link's mass m, centre of mass c and inertia
    I about it; with the joints' types ("R", "P"), names, ranges (rad or m; continuous
    -pi..pi), links and effort limits (N m or N; inf if the URDF gives none)."""
    params, types, names, lims, links, effort = {}, [], [], [], [], []
    q_neutral = pin.neutral(model)
    for i in range(1, n + 1):
        jm = model.joints[i]
        nm = model.names[i]
        kind, a = _axis(jm, q_neutral, where, nm)
        M = model.jointPlacements[i]
        R, p = np.asarray(M.rotation), np.asarray(M.translation)
        inert = model.inertias[i]
        link = child_of.get(nm, nm)
        if not inert.mass > 0:
            raise RobotError(f"{where}: link {link} (moved by joint {nm}) has no mass: its "
                             "<inertial> is missing or zero")
        k = f"j{i}_"
        params[k + "type"] = 0.0 if kind == "R" else 1.0
        params[k + "ax"], params[k + "ay"], params[k + "az"] = a
        for r in range(3):
            for c in range(3):
                params[f"{k}R{r + 1}{c + 1}"] = float(R[r, c])
        params[k + "px"], params[k + "py"], params[k + "pz"] = (float(v) for v in p)
        com, I = np.asarray(inert.lever), np.asarray(inert.inertia)
        params[f"m{i}"] = float(inert.mass)
        params[f"c{i}x"], params[f"c{i}y"], params[f"c{i}z"] = (float(v) for v in com)
        for key, (r, c) in zip(("xx", "xy", "xz", "yy", "yz", "zz"),
                               ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))):
            params[f"I{i}{key}"] = float(I[r, c])
        lo, hi = model.lowerPositionLimit[jm.idx_q], model.upperPositionLimit[jm.idx_q]
        if jm.nq == 2:                                  # continuous: cos, sin in Pinocchio
            lo, hi = -math.pi, math.pi
        types.append(kind)
        names.append(nm)
        lims.append((float(lo), float(hi)))
        links.append(link)
        effort.append(float(model.effortLimit[jm.idx_v]) if model.effortLimit.size else math.inf)
    return params, types, names, lims, links, effort


def _axis(jm, q, where, name):
    """("R" or "P", the unit axis in the joint's frame) from the joint's motion subspace
    S = (v, ω) (Pinocchio's order): any revolute, continuous or prismatic joint, about
    any axis (Pinocchio's joint classes for x, y, z, unaligned and unbounded ones alike
    have S, only some expose an ``axis``)."""
    if jm.nv != 1:
        raise RobotError(f"{where}: joint {name}: Pinocchio joint {jm.shortname()} has "
                         f"{jm.nv} degrees of freedom, not one")
    jd = jm.createData()
    jm.calc(jd, q)                        # S is constant for these joints: any q does
    S = np.asarray(jd.S, float).reshape(6)
    v, w = S[:3], S[3:]
    nv, nw = float(np.linalg.norm(v)), float(np.linalg.norm(w))
    if nw > 0 and nv <= 1e-12 * nw:
        return "R", w / nw
    if nv > 0 and nw <= 1e-12 * nv:
        return "P", v / nv
    raise RobotError(f"{where}: joint {name}: Pinocchio joint {jm.shortname()} is not a "
                     "revolute or prismatic joint")


def _limits(urdf, names, types, given, where):
    lims = np.array(urdf, float)
    if given is not None:
        if isinstance(given, dict):
            for nm, lh in given.items():
                if nm not in names:
                    raise RobotError(f"{where}: joint_limits: no moving joint {nm!r}")
                lims[names.index(nm)] = _pair(lh, f"{where}: joint_limits[{nm}]")
        else:
            arr = np.asarray(given, float)
            if arr.shape != lims.shape:
                raise RobotError(f"{where}: joint_limits must be ({len(names)}, 2), got "
                                 f"{arr.shape}")
            lims = np.array([_pair(r, f"{where}: joint_limits row {i + 1}")
                             for i, r in enumerate(arr)])
    for nm, t, (lo, hi) in zip(names, types, lims):
        if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
            raise RobotError(f"{where}: joint {nm}: limits {lo:g}..{hi:g} "
                             f"{'m' if t == 'P' else 'rad'} are not a range (finite, lower < "
                             "upper): fix its <limit lower= upper=> or give joint_limits")
    return lims


def _pair(v, where):
    try:
        lo, hi = (float(x) for x in v)
    except (TypeError, ValueError):
        raise RobotError(f"{where}: must be (lo, hi)") from None
    return lo, hi


def _payload(payload, where):
    try:
        m, J = (float(x) for x in payload)
    except (TypeError, ValueError):
        raise RobotError(f"{where}: payload must be (mass kg, inertia kg m^2)") from None
    if not (math.isfinite(m) and math.isfinite(J) and m >= 0 and J >= 0):
        raise RobotError(f"{where}: payload mass and inertia must be finite and >= 0")
    return m, J


def _flange(model, n, flange, where):
    """(name, position in the last joint's frame) of the payload's frame."""
    frames = [f for f in model.frames if f.parentJoint == n]
    if flange is not None:
        hit = [f for f in frames if f.name == flange]
        if not hit:
            raise RobotError(f"{where}: flange {flange!r} is not a frame on the last joint "
                             f"(frames there: {', '.join(f.name for f in frames)})")
        f = hit[0]
        return f.name, np.asarray(f.placement.translation)
    for pick in (lambda s: s == "flange", lambda s: s == "tool0", lambda s: s.endswith("tcp"),
                 lambda s: s == "ee_link"):
        hit = [f for f in frames if pick(f.name)]
        if hit:
            return hit[-1].name, np.asarray(hit[-1].placement.translation)
    bodies = [f for f in frames if f.type == pin_frame_type("BODY")]
    if bodies:                       # frames are in depth-first order: the deepest is last
        return bodies[-1].name, np.asarray(bodies[-1].placement.translation)
    return model.names[n], np.zeros(3)


def pin_frame_type(name):
    """Pinocchio's ``FrameType`` member called `name` (Pinocchio imported on first use).

    Parameters
    ----------
    name : str
        "BODY", "FIXED_JOINT", ...

    Returns
    -------
    pinocchio.FrameType
    """
    return getattr(_need_pin().FrameType, name)


def mujoco_model(name: str, dt: float = 1e-3, g: float = 9.81):
    """A shipped arm's URDF as a MuJoCo model for an independent check of the dynamics:
    meshes removed (MuJoCo cannot resolve package:// paths), no joint damping or friction
    and no joint limits (twodof's rigid model has neither, and limits would add constraint
    forces), RK4 at `dt` (s), gravity `g` (m/s^2) along -z. Needs the `mujoco` package
    (a tests/bench extra).

    Parameters
    ----------
    name : str
        A shipped arm.
    dt : float
        Time step, s.
    g : float
        Gravity, m/s².

    Returns
    -------
    mujoco.MjModel
    """
    import mujoco
    txt = shipped_path(name).read_text()
    txt = re.sub(r"<visual>.*?</visual>|<collision>.*?</collision>", "", txt, flags=re.S)
    txt = re.sub(r"<dynamics[^>]*/>", "", txt)
    spec = mujoco.MjSpec.from_string(txt)
    for j in spec.joints:
        j.limited = mujoco.mjtLimited.mjLIMITED_FALSE
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_RK4
    spec.option.timestep = dt
    spec.option.gravity = [0.0, 0.0, -g]
    return spec.compile()


def random_chain_urdf(n: int, seed: int = 0, name: str | None = None) -> str:
    """The URDF text of a synthetic serial arm of `n` joints (for tests and benchmarks):
    every fifth joint (the 3rd, 8th, ...) continuous, every fourth (the 4th, 8th, ...)
    prismatic with 0.1-0.3 m of travel, the others revolute with limits of 0.5-3 rad
    either side; every third joint's axis along +-x, +-y or +-z, the others oblique
    (random unit vectors: Pinocchio's unaligned joint classes; from 8 joints on every
    joint type has both), placements 0.05-0.3 m away with
    random rpy; links of 0.2-3 kg with their centre of mass off the joint and a full
    inertia tensor (random principal moments that satisfy the triangle inequality,
    randomly rotated). The same (n, seed) gives the same text.

    Parameters
    ----------
    n : int
        Joints.
    seed : int
        The random generator's seed.
    name : str, optional
        The robot's name in the URDF.

    Returns
    -------
    str
    """
    if not (isinstance(n, int) and 1 <= n <= 1000):
        raise RobotError(f"random_chain_urdf: n must be an integer in 1..1000, got {n!r}")
    rng = np.random.default_rng(seed)
    aligned = [(1, 0, 0), (0, 1, 0), (0, 0, 1), (-1, 0, 0), (0, -1, 0), (0, 0, -1)]

    def vec(v):
        return " ".join(repr(float(x)) for x in v)

    parts = [f'<robot name="{name or f"chain{n}-seed{seed}"}"><link name="base"/>']
    for i in range(1, n + 1):
        m = float(rng.uniform(0.2, 3.0))
        pm = np.sort(rng.uniform(0.002, 0.05, 3))
        pm[2] = min(pm[2], 0.98 * (pm[0] + pm[1]))           # a rigid body's moments
        Qr, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        Ic = (Qr @ np.diag(pm) @ Qr.T).tolist()
        com = rng.uniform(-0.1, 0.1, 3)
        parts.append(f'<link name="link{i}"><inertial><origin xyz="{vec(com)}"/>'
                     f'<mass value="{m!r}"/><inertia ixx="{Ic[0][0]!r}" ixy="{Ic[0][1]!r}" '
                     f'ixz="{Ic[0][2]!r}" iyy="{Ic[1][1]!r}" iyz="{Ic[1][2]!r}" '
                     f'izz="{Ic[2][2]!r}"/></inertial></link>')
        if i % 4 == 0:
            typ, travel = "prismatic", float(rng.uniform(0.1, 0.3))
            lim = f'<limit lower="{-travel!r}" upper="{travel!r}" effort="100" velocity="1"/>'
        elif i % 5 == 3:
            typ, lim = "continuous", ""
        else:
            typ = "revolute"
            lo, hi = -float(rng.uniform(0.5, 3.0)), float(rng.uniform(0.5, 3.0))
            lim = f'<limit lower="{lo!r}" upper="{hi!r}" effort="100" velocity="2"/>'
        if i % 3 == 0:
            axis = aligned[int(rng.integers(6))]
        else:
            a = rng.normal(size=3)
            axis = a / np.linalg.norm(a)
        xyz = rng.normal(size=3)
        xyz *= rng.uniform(0.05, 0.3) / np.linalg.norm(xyz)
        rpy = rng.uniform(-np.pi, np.pi, 3)
        parts.append(f'<joint name="joint{i}" type="{typ}"><parent link="'
                     f'{"base" if i == 1 else f"link{i - 1}"}"/><child link="link{i}"/>'
                     f'<origin xyz="{vec(xyz)}" rpy="{vec(rpy)}"/><axis xyz="{vec(axis)}"/>'
                     f'{lim}</joint>')
    parts.append("</robot>")
    return "".join(parts)
