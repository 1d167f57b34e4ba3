"""What twodof checks of a URDF description before Pinocchio parses it, so that a bad one
is refused with one line naming the link or joint: malformed XML, an unsupported or mimic
joint, a negative mass, an inertia that is not positive definite or not physical, a
description with no inertial at all (meshes only), links that form a loop or more than
one tree; and what Pinocchio's parser (urdfdom) would refuse with lines of its own on
stderr: a revolute or prismatic joint without ``<limit>``, a limit, effort or velocity
that is not a finite number (or negative), a missing parent or child, names given twice,
a link with two parents; and numbers past the bounds below (``MAX_MASS`` and
the others: a typo, not an arm). What only Pinocchio's model tells (a moving
link without mass once the fixed joints' links are merged, a tree that is not a chain once
the locked joints are) :func:`twodof.robots.urdf.from_urdf` checks on that model.
"""

from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np

from .base import RobotError
from .chain import inertia_problem

__all__ = ["read_urdf", "check_urdf", "MAX_BYTES", "MAX_MASS", "MAX_INERTIA", "MAX_LENGTH",
           "MAX_LIMIT"]

MAX_BYTES = 20_000_000   #: a URDF larger than this is refused (meshes are not read)
#: the largest numbers a description may hold: beyond them it is a typo, not an arm
MAX_MASS = 1e6           #: kg, per link
MAX_INERTIA = 1e6        #: kg m^2, per inertia component
MAX_LENGTH = 1e3         #: m: joint origins and centres of mass
MAX_LIMIT = 1e3          #: rad or m: revolute and prismatic joint limits

_SUPPORTED = ("revolute", "continuous", "prismatic", "fixed")


def read_urdf(source) -> tuple[str, str]:
    """(text, where) of a URDF given as a path or as its text.

    Parameters
    ----------
    source : str or Path
        The path of a URDF file, or its text (a string that starts with ``<``, leading
        whitespace aside).

    Returns
    -------
    text : str
        The URDF's text.
    where : str
        The file's path, or "URDF" for a text, to name it in errors.

    Raises
    ------
    RobotError
        No such file, not a regular file, larger than :data:`MAX_BYTES`, not readable as
        UTF-8, or neither a path nor a string.
    """
    if isinstance(source, Path) or (isinstance(source, str) and not source.lstrip().startswith("<")):
        p = Path(source)
        if not p.is_file():
            raise RobotError(f"URDF {source}: no such file" if not p.exists() else
                             f"URDF {source}: not a regular file")
        if p.stat().st_size > MAX_BYTES:
            raise RobotError(f"URDF {source}: larger than {MAX_BYTES} bytes")
        try:
            return p.read_text(encoding="utf-8"), str(p)
        except (OSError, UnicodeDecodeError) as e:
            raise RobotError(f"URDF {source}: cannot read it ({e})") from None
    if not isinstance(source, str):
        raise RobotError(f"from_urdf needs a path or the URDF text, got {type(source).__name__}")
    if len(source) > MAX_BYTES:
        raise RobotError(f"URDF text larger than {MAX_BYTES} bytes")
    return source, "URDF"


def _floats(text, n, where):
    try:
        v = [float(x) for x in (text or "").split()]
    except ValueError:
        raise RobotError(f"{where}: {text!r} is not {n} numbers") from None
    if len(v) != n or not all(math.isfinite(x) for x in v):
        raise RobotError(f"{where}: {text!r} is not {n} finite numbers")
    return v


def _number(el, key, where, what, required=False, lo=-math.inf, unit=""):
    """The attribute `key` of `el` as a finite number (None if absent and not required)."""
    text = el.get(key)
    if text is None:
        if required:
            raise RobotError(f"{where}: {what} needs {key}=" + (f" ({unit})" if unit else ""))
        return None
    try:
        v = float(text)
    except ValueError:
        v = math.nan
    if not math.isfinite(v):
        raise RobotError(f"{where}: {what} {key}={text!r} is not a finite number")
    if v < lo:
        raise RobotError(f"{where}: {what} {key}={text} must be >= {lo:g}")
    return v


def _check_joint(j, where, locked, links):
    """One <joint>: what urdfdom (Pinocchio's parser) would refuse with lines of its own on
    stderr, and what twodof cannot model, each one line naming the joint."""
    name, typ = j.get("name"), j.get("type", "?")
    if not name:
        raise RobotError(f"{where}: a <joint> has no name")
    at = f"{where}: joint {name}"
    for tag in ("parent", "child"):
        el = j.find(tag)
        if el is None or not el.get("link"):
            raise RobotError(f"{at}: needs <{tag} link=\"...\"/>")
        if el.get("link") not in links:
            raise RobotError(f"{at}: {tag} link {el.get('link')!r} is not a <link> of the "
                             "description")
    if name not in locked:
        if typ not in _SUPPORTED:
            raise RobotError(f"{at}: type {typ!r} is not supported (a serial chain of "
                             "revolute, continuous and prismatic joints; lock= it to hold it "
                             "fixed)")
        if j.find("mimic") is not None:
            raise RobotError(f"{at}: mimic joints are not supported (lock= it)")
    for tag in ("origin", "axis"):
        el = j.find(tag)
        if el is not None:
            for k in ("xyz", "rpy"):
                if el.get(k) is not None:
                    v = _floats(el.get(k), 3, f"{at} {tag} {k}")
                    if tag == "origin" and k == "xyz" and max(map(abs, v)) > MAX_LENGTH:
                        raise RobotError(f"{at}: origin xyz {el.get(k)!r} is more than "
                                         f"{MAX_LENGTH:g} m away")
            if tag == "axis" and typ in ("revolute", "continuous", "prismatic") and \
                    el.get("xyz") is not None and \
                    math.hypot(*_floats(el.get("xyz"), 3, at)) < 1e-9:
                raise RobotError(f"{at}: axis xyz {el.get('xyz')!r} has no direction "
                                 "(its length is below 1e-9)")
    unit = {"prismatic": ("m", "N", "m/s")}.get(typ, ("rad", "N m", "rad/s"))
    lim = j.find("limit")
    if lim is None:
        if typ in ("revolute", "prismatic"):
            raise RobotError(f"{at}: a {typ} joint needs <limit lower= upper= effort= "
                             f"velocity=>: its range ({unit[0]}), which the joint models are "
                             f"bounded over, and its effort ({unit[1]}) and velocity "
                             f"({unit[2]}) limits")
    else:
        what = "<limit>"
        lo = _number(lim, "lower", at, what)
        hi = _number(lim, "upper", at, what)
        _number(lim, "effort", at, what, required=True, lo=0.0, unit=unit[1])
        _number(lim, "velocity", at, what, required=True, lo=0.0, unit=unit[2])
        for k, v in (("lower", lo), ("upper", hi)):
            if v is not None and abs(v) > MAX_LIMIT and typ in ("revolute", "prismatic"):
                raise RobotError(f"{at}: <limit> {k}={v:g} is beyond +-{MAX_LIMIT:g} "
                                 f"{unit[0]}: give a finite range (or joint_limits=)")
    for tag, keys in (("dynamics", ("damping", "friction")),
                      ("safety_controller", ("soft_lower_limit", "soft_upper_limit",
                                             "k_position", "k_velocity")),
                      ("calibration", ("rising", "falling")),
                      ("mimic", ("multiplier", "offset"))):
        el = j.find(tag)
        if el is not None:
            for k in keys:
                _number(el, k, at, f"<{tag}>")



def _check_inertial(ine, name, where):
    """One link's <inertial>: its mass and inertia present, finite, within MAX_MASS and
    MAX_INERTIA, its centre of mass within MAX_LENGTH, and the inertia physical (positive
    definite, the triangle inequality: :func:`~twodof.robots.chain.inertia_problem`), each
    one line naming the link."""
    m_el, i_el = ine.find("mass"), ine.find("inertia")
    if m_el is None or i_el is None:
        raise RobotError(f"{where}: link {name}: <inertial> needs <mass> and <inertia>")
    o_el = ine.find("origin")
    if o_el is not None:
        for k in ("xyz", "rpy"):
            if o_el.get(k) is not None:
                v = _floats(o_el.get(k), 3, f"{where}: link {name} inertial origin {k}")
                if k == "xyz" and max(map(abs, v)) > MAX_LENGTH:
                    raise RobotError(f"{where}: link {name}: centre of mass "
                                     f"{o_el.get(k)!r} is more than {MAX_LENGTH:g} m away")
    mass = _floats(m_el.get("value"), 1, f"{where}: link {name} mass")[0]
    comps = [_floats(i_el.get(k, "0"), 1, f"{where}: link {name} inertia {k}")[0]
             for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")]
    if mass < 0:
        raise RobotError(f"{where}: link {name}: mass must be >= 0, got {mass:g} kg")
    if mass > MAX_MASS:
        raise RobotError(f"{where}: link {name}: mass {mass:g} kg is more than "
                         f"{MAX_MASS:g} kg")
    if max(map(abs, comps)) > MAX_INERTIA:
        raise RobotError(f"{where}: link {name}: an inertia component is more than "
                         f"{MAX_INERTIA:g} kg m^2")
    I = np.array([[comps[0], comps[1], comps[2]], [comps[1], comps[3], comps[4]],
                  [comps[2], comps[4], comps[5]]])
    if mass == 0:
        if np.any(I != 0):
            raise RobotError(f"{where}: link {name}: zero mass with a nonzero inertia")
        return
    why = inertia_problem(I)
    if why:
        raise RobotError(f"{where}: link {name}: {why}")


def check_urdf(text: str, where: str, locked) -> ET.Element:
    """The checks of the module docstring that the XML alone decides.

    Parameters
    ----------
    text : str
        The URDF's text.
    where : str
        What to call it in errors (a path, or "URDF").
    locked : collection of str
        The names of the joints to be held fixed: the joint types and mimic joints
        twodof cannot model are accepted on them.

    Returns
    -------
    xml.etree.ElementTree.Element
        The parsed ``<robot>`` element.

    Raises
    ------
    RobotError
        The first problem found, naming the link or joint: DOCTYPE or entity
        declarations, XML that is not well formed, a root that is not ``<robot>``, no
        links, a link or joint without a name or named twice, a bad ``<inertial>`` or
        ``<joint>`` (the module docstring), no inertial at all, a link with two parents,
        links that form a loop or more than one tree.
    """
    if "<!ENTITY" in text or "<!DOCTYPE" in text:
        raise RobotError(f"{where}: DOCTYPE and entity declarations are not accepted")
    try:
        root = ET.fromstring(text)
    except ET.ParseError as e:
        raise RobotError(f"{where}: not well-formed XML ({e})") from None
    if root.tag != "robot":
        raise RobotError(f"{where}: the root element must be <robot>, got <{root.tag}>")
    links = root.findall("link")
    if not links:
        raise RobotError(f"{where}: no <link> elements")
    names = set()
    for link in links:
        name = link.get("name")
        if not name:
            raise RobotError(f"{where}: a <link> has no name")
        if name in names:
            raise RobotError(f"{where}: two links are named {name!r}")
        names.add(name)
    any_inertial = False
    for link in links:
        name = link.get("name")
        ine = link.find("inertial")
        if ine is None:
            continue
        any_inertial = True
        _check_inertial(ine, name, where)
    if not any_inertial:
        raise RobotError(f"{where}: no link has an <inertial>: twodof needs masses and "
                         "inertias, not only geometry (a mesh-only description)")
    joint_names, parent_of = set(), {}
    for j in root.findall("joint"):
        _check_joint(j, where, locked, names)
        name = j.get("name")
        if name in joint_names:
            raise RobotError(f"{where}: two joints are named {name!r}")
        joint_names.add(name)
        child = j.find("child").get("link")
        if child in parent_of:
            raise RobotError(f"{where}: link {child} is the child of two joints, "
                             f"{parent_of[child]} and {name}")
        parent_of[child] = name
    roots = [nm for nm in names if nm not in parent_of]
    if len(roots) != 1:
        raise RobotError(f"{where}: the links form a loop or more than one tree (links "
                         f"without a parent joint: {', '.join(sorted(roots)) or 'none'})")
    return root
