"""What identify writes, so that the rest of twodof takes the identified robot:

- ``<name>.toml``, a robot file (:func:`twodof.robots.load` by path): for planar2 and
  scara4 the kind's parameter set ([nominal] = [real] = the identified, physically
  consistent parameters); for an arm from a URDF, ``kind = "urdf"`` naming the next file:
- ``<name>.urdf``, a copy of the arm's URDF with every moving link's ``<inertial>`` the
  identified one (the links merged into it, by fixed or locked joints, given none) and
  each joint's ``<dynamics damping friction>`` the identified viscous and Coulomb
  friction (what MuJoCo and Gazebo read);
- both with a ``[friction]`` table (viscous, Coulomb, offset per joint) and an
  ``[identification]`` table (the base parameters, their estimates and standard
  deviations, the log);
- ``<name>-scenario.toml``: the scenario the log was run from (``--scenario``, else a
  shipped one of the robot) with the identified robot as its plant and the identified
  friction: ``twodof simulate`` runs it beside the log, and
- ``<name>-sweep.toml``: a sweep over it: up to 8 parameters, each over ±3σ of the
  identification (its standard deviation with the others held at the estimate, from the
  base parameters' covariance), the 2^8 corners and 256 Sobol samples: "is my controller
  robust to what I do not know about my robot".

Every file starts with a line naming twodof, so that identify replaces only files it
wrote (:func:`twodof._io.check_user_target`).
"""

from __future__ import annotations

import json
import math
import tomllib
import xml.etree.ElementTree as ET
from importlib import resources
from pathlib import Path

import numpy as np

from .._io import atomic_write_text, read_limited, safe_name
from ..robots.base import read_parameter_file
from ..sim.scenario import load_scenario
from .consistent import kind_parameters
from .regressor import IdentifyError
from .validate import simulated_beside

__all__ = ["toml_text", "robot_file_text", "urdf_copy_text", "scenario_text", "sweep_text",
           "SWEEP_PARAMETERS", "default_scenario"]

#: the most parameters a written sweep varies (its 2^d corners are always run)
SWEEP_PARAMETERS = 8


# ------------------------------------------------------------------ TOML

def _value(v) -> str:
    if isinstance(v, str):
        return json.dumps(v, ensure_ascii=False)
    if isinstance(v, (bool, np.bool_)):
        return "true" if v else "false"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        v = float(v)
        if math.isnan(v):
            raise IdentifyError("cannot write nan to a file")
        return "inf" if v == math.inf else "-inf" if v == -math.inf else repr(v)
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_value(x) for x in (v.tolist() if isinstance(v, np.ndarray)
                                                   else v)) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_value(x)}" for k, x in v.items()) + " }"
    raise IdentifyError(f"cannot write {type(v).__name__} to a TOML file")


def _key(k: str) -> str:
    return k if k.replace("_", "").replace("-", "").isalnum() and k.isascii() else json.dumps(k)


def _table(prefix, d, out, comments):
    scalars = {k: v for k, v in d.items()
               if not isinstance(v, dict) and not (isinstance(v, list) and v and
                                                   all(isinstance(x, dict) for x in v))}
    if prefix:
        note = comments.get(prefix)
        out.append(f"\n[{prefix}]" + (f"        # {note}" if note else ""))
    for k, v in scalars.items():
        out.append(f"{_key(k)} = {_value(v)}")
    for k, v in d.items():
        name = f"{prefix}.{_key(k)}" if prefix else _key(k)
        if isinstance(v, dict):
            _table(name, v, out, comments)
        elif isinstance(v, list) and v and all(isinstance(x, dict) for x in v):
            for item in v:
                out.append(f"\n[[{name}]]")
                for kk, vv in item.items():
                    out.append(f"{_key(kk)} = {_value(vv)}")


def _one_line(text) -> str:
    """`text` as one line of a comment: line breaks and other control characters as
    their escapes (``\\n``)."""
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode()
                   for c in str(text))


def toml_text(data: dict, header=(), comments=None) -> str:
    """TOML of nested dicts (tables), lists of dicts (arrays of tables), numbers
    (shortest round-trip repr; ±inf), strings, booleans and lists; `header` lines come
    first as comments, `comments` maps a table name to a note on its header line.

    Parameters
    ----------
    data : dict
        The document: str keys; values str, bool, int, float (numpy scalars too), lists,
        tuples and arrays of them, dicts (tables, or inline tables inside a list) and
        lists of dicts (arrays of tables).
    header : sequence of str
        Comment lines at the top, each after ``#`` and a space (an empty one: ``#``).
        Each must be one line: the text is not escaped.
    comments : dict, optional
        Dotted table name -> a note written as a comment after its ``[name]`` line.

    Returns
    -------
    str
        The TOML text, checked to read back with ``tomllib``.

    Raises
    ------
    IdentifyError
        A nan, or a value of a type TOML cannot hold.
    """
    # a comment is one line: a newline in a header (a path, the command typed) would
    # end it and the rest would be read as TOML
    out = [f"# {_one_line(h)}" if h else "#" for h in header]
    _table("", data, out, {k: _one_line(v) for k, v in (comments or {}).items()})
    text = "\n".join(out) + "\n"
    tomllib.loads(text)                       # what is written must read back
    return text


# ------------------------------------------------------------------ the robot file

ROBOT_SIGNATURE = "twodof robot file."


def _identification_table(ident) -> dict:
    est, B = ident.est, ident.B
    return {"log": ident.log.origin, "samples": int(ident.log.t.size),
            "sample_time": ident.log.T, "cutoff_hz": ident.prep.cutoff,
            "decimation": ident.prep.decimation,
            "held": [ident.robot.joint_names[j] for j in sorted(ident.prep.held)],
            "condition_number": est.deficiency.cond,
            "base": list(B.names), "estimate": est.beta.tolist(), "std": est.std.tolist(),
            "nominal": ident.beta_nominal.tolist(), "consistent": ident.fit.beta.tolist()}


def _friction_table(ident) -> dict:
    fit = ident.fit
    return {"viscous": fit.viscous.tolist(), "coulomb": fit.coulomb.tolist(),
            "offset": fit.offset.tolist(),
            "source": f"twodof identify of {Path(ident.log.origin).name} (link side)"}


def robot_file_text(ident, name: str, command: str, urdf_name: str | None = None,
                    lock=()) -> str:
    """The identified robot file (the module docstring); an arm's names its URDF copy
    and the joints held (`lock`, as the arm was loaded).

    Parameters
    ----------
    ident : Identification
        The identification (:class:`twodof.identify.pipeline.Identification`).
    name : str
        The robot file's ``name``.
    command : str
        The command that wrote it, for its first line.
    urdf_name : str, optional
        The URDF copy's file name (:func:`urdf_copy_text`), needed for an arm from a
        URDF.
    lock : sequence of str
        The joints locked when the arm was loaded, written as the file's ``lock``.

    Returns
    -------
    str
        TOML (:func:`toml_text`): the kind's parameters ([nominal] = [real], planar2
        and scara4) or the ``urdf`` kind naming the copy, then the [friction] and
        [identification] tables.

    Raises
    ------
    IdentifyError
        An arm from a URDF without `urdf_name`, or a value that cannot be written.
    """
    rob = ident.identified
    kind = rob.kind.name
    head = [f"{ROBOT_SIGNATURE} Written by `{command}`.",
            "A robot parameter set like twodof's robots/data/*.toml, by path: robots.load(),",
            "twodof design-robot, scenarios ([robot] model = \"this file\"), twodof tune and",
            "twodof sweep take it. [nominal] = [real]: the identified parameters, a rigid",
            "body per link, nearest to the base-parameter estimates ([identification])."]
    data = {"format": "twodof-robot", "version": 1, "name": name}
    comments = {"friction": "identified; offset: a constant torque (twodof's friction model "
                            "has none)",
                "identification": "base parameters: estimate, std, description's, the "
                                  "robot's own"}
    if kind == "chain":
        if urdf_name is None:
            raise IdentifyError("an arm from a URDF needs its URDF copy")
        data.update(kind="urdf", urdf=urdf_name, lock=list(lock),
                    g=float(rob.params["g"]), description=f"{ident.robot.name} identified",
                    source=f"identified from {ident.log.origin}")
    else:
        ref = read_parameter_file(kind)
        values = {k: float(rob.params[k]) for k in rob.PARAMETERS if k != "g"}
        data.update(kind=kind, description=f"{ident.robot.name} identified",
                    source=f"identified from {ident.log.origin}", g=float(rob.params["g"]),
                    joint_types=list(rob.joint_types), joint_names=list(rob.joint_names),
                    joint_limits=np.asarray(rob.joint_limits).tolist())
        if "units" in ref:
            data["units"] = ref["units"]
        data["nominal"] = values
        data["real"] = dict(values)
        comments["nominal"] = "identified (fitted: " + ", ".join(kind_parameters(rob)) + \
            "; the rest as described)"
    data["friction"] = _friction_table(ident)
    data["identification"] = _identification_table(ident)
    return toml_text(data, head, comments)


def urdf_source(robot) -> Path:
    """The URDF file an arm came from.

    Parameters
    ----------
    robot : ChainRobot
        An arm loaded from a URDF (its ``source``).

    Returns
    -------
    Path

    Raises
    ------
    IdentifyError
        Its ``source`` is not a file.
    """
    p = Path(robot.source)
    if not p.is_file():
        raise IdentifyError(f"{robot.name}: the URDF it came from ({robot.source}) is not a "
                            "file: identify needs it to write the identified copy")
    return p


def urdf_copy_text(ident, command: str, lock=()) -> str:
    """The arm's URDF with the identified inertials and friction (the module docstring).

    Parameters
    ----------
    ident : Identification
        The identification of an arm from a URDF.
    command : str
        The command that wrote it, for the comment at the top.
    lock : sequence of str
        The joints locked when the arm was loaded: the links beyond them (and beyond
        fixed joints) are merged into the moving link, their ``<inertial>`` removed.

    Returns
    -------
    str
        The URDF text: per moving link an ``<inertial>`` at its identified centre of
        mass (kg, m, kg m², in the link's frame), per joint
        ``<dynamics damping friction>`` the identified viscous (N m s/rad) and Coulomb
        (N m) friction.

    Raises
    ------
    IdentifyError
        The URDF is no longer a file, or a link of the robot is not in it.
    """
    robot, rob = ident.robot, ident.identified
    text = urdf_source(robot).read_text(encoding="utf-8")
    root = ET.fromstring(text)
    links = {el.get("name"): el for el in root.findall("link")}
    joints = root.findall("joint")
    children = {}
    for j in joints:
        p, c = j.find("parent"), j.find("child")
        if p is not None and c is not None:
            children.setdefault(p.get("link"), []).append((j, c.get("link")))
    locked = set(lock)
    moving = set(robot.joint_names)
    for i, (jname, lname) in enumerate(zip(robot.joint_names, robot.link_names), start=1):
        # the links merged into link i: reached through fixed or locked joints
        stack, merged = [lname], []
        while stack:
            cur = stack.pop()
            for j, child in children.get(cur, []):
                if j.get("name") not in moving and (j.get("type") == "fixed" or
                                                    j.get("name") in locked):
                    merged.append(child)
                    stack.append(child)
        for m in merged:
            el = links.get(m)
            ine = el.find("inertial") if el is not None else None
            if ine is not None:
                el.remove(ine)
        el = links.get(lname)
        if el is None:
            raise IdentifyError(f"{robot.name}: link {lname} is not in its URDF")
        old = el.find("inertial")
        if old is not None:
            el.remove(old)
        p = rob.params
        ine = ET.SubElement(el, "inertial")
        ET.SubElement(ine, "origin", xyz=" ".join(repr(float(p[f"c{i}{a}"])) for a in "xyz"),
                      rpy="0 0 0")
        ET.SubElement(ine, "mass", value=repr(float(p[f"m{i}"])))
        ET.SubElement(ine, "inertia", **{f"i{k}": repr(float(p[f"I{i}{k}"]))
                                         for k in ("xx", "xy", "xz", "yy", "yz", "zz")})
        for j in joints:
            if j.get("name") == jname:
                dyn = j.find("dynamics")
                if dyn is None:
                    dyn = ET.SubElement(j, "dynamics")
                dyn.set("damping", repr(float(ident.fit.viscous[i - 1])))
                dyn.set("friction", repr(float(ident.fit.coulomb[i - 1])))
    body = ET.tostring(root, encoding="unicode")
    return (f'<?xml version="1.0"?>\n<!-- {ROBOT_SIGNATURE} {robot.name} with the inertials '
            f'and joint friction identified by `{_xml_comment(command)}` -->\n{body}\n')


def _xml_comment(s: str) -> str:
    return s.replace("--", "- -")


# ------------------------------------------------------------------ scenario and sweep

def _shipped_scenarios() -> dict:
    """{name: TOML text} of the shipped scenarios (read as files: identify knows no
    engine)."""
    d = resources.files("twodof").joinpath("scenarios")
    return {p.name[:-5]: p.read_text(encoding="utf-8") for p in sorted(
        d.iterdir(), key=lambda p: p.name) if p.name.endswith(".toml")}


def default_scenario(robot) -> str | None:
    """The first shipped scenario whose plant is this robot (by name), if any.

    Parameters
    ----------
    robot : RigidRobot
        The robot; compared by ``name`` with each shipped scenario's ``[robot] model``.

    Returns
    -------
    str or None
        The scenario's name (as ``twodof simulate`` takes it), in the order of their
        file names.
    """
    for name, text in _shipped_scenarios().items():
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError:
            continue
        if data.get("robot", {}).get("model") == robot.name:
            return name
    return None


def scenario_text(ident, base: str, robot_file: str, name: str, command: str) -> str:
    """`base` (a shipped scenario's name or a file) with the identified robot as its plant
    and the identified friction.

    Parameters
    ----------
    ident : Identification
        The identification (its friction).
    base : str
        A shipped scenario's name (when no file of that name exists) or a scenario
        file's path (at most 1 MiB).
    robot_file : str
        The identified robot file, the new ``[robot] model`` (``params = "real"``;
        ``locked`` and ``torque_limit`` kept from `base`).
    name : str
        The scenario's ``name``.
    command : str
        The command that wrote it, for its first line.

    Returns
    -------
    str
        TOML: `base` with ``name``, ``title``, ``[robot]`` and ``[friction]`` (viscous,
        Coulomb; the offsets are not simulated) replaced.

    Raises
    ------
    IdentifyError
        `base` cannot be read, is not valid TOML, or its ``[robot]`` is not a table.
    """
    shipped = _shipped_scenarios()
    if base in shipped and not Path(base).exists():
        src = shipped[base]
    else:
        src = read_limited(base, 1 << 20, IdentifyError)
    try:
        data = tomllib.loads(src)
    except tomllib.TOMLDecodeError as e:
        raise IdentifyError(f"--scenario {base}: not valid TOML: {str(e).splitlines()[0]}") \
            from None
    robot = data.get("robot", {})
    if not isinstance(robot, dict):
        raise IdentifyError(f"--scenario {base}: [robot] must be a table")
    data["name"] = name
    data["title"] = f"{data.get('title', base)}, on the identified robot"
    data["robot"] = {"model": robot_file, "params": "real",
                     **{k: robot[k] for k in ("locked", "torque_limit") if k in robot}}
    fr = _friction_table(ident)
    data["friction"] = {"viscous": fr["viscous"], "coulomb": fr["coulomb"],
                        "source": fr["source"]}
    head = [f"twodof identified scenario. Written by `{command}`.",
            f"{base} with the identified robot ({robot_file}) as its plant and design model",
            "and the identified friction (the offsets are not simulated)."]
    return toml_text(data, head)


def sweep_box(ident) -> list:
    """[(parameter, low, high, 3σ/|value|)] of the sweep (the module docstring).

    Parameters
    ----------
    ident : Identification
        The identification (the identified robot and
        :class:`~twodof.identify.consistent.Consistent`'s ``sigma_params``).

    Returns
    -------
    list of (str, float, float, float)
        Per fitted parameter with a finite σ > 0: the value ± 3σ (the low end at 0 for
        a parameter that cannot be negative), and 3σ relative to the value; the
        ``SWEEP_PARAMETERS`` (8) largest relative ones, largest first. Empty when no
        parameter has one.
    """
    rob = ident.identified
    out = []
    signed = set(getattr(rob, "SIGNED", ()))
    for k, s in ident.fit.sigma_params.items():
        v = float(rob.params[k])
        if not (math.isfinite(s) and s > 0):
            continue
        lo, hi = v - 3 * s, v + 3 * s
        if k not in signed:
            lo = max(lo, 0.0)
        if not hi > lo:
            continue
        out.append((k, lo, hi, 3 * s / max(abs(v), 1e-300)))
    out.sort(key=lambda x: -x[3])
    return out[:SWEEP_PARAMETERS]


def sweep_text(ident, scenario_file: str, controllers, command: str) -> str:
    """The sweep file over the identification's ±3σ box (:func:`sweep_box`).

    Parameters
    ----------
    ident : Identification
        The identification.
    scenario_file : str
        The identified scenario (:func:`scenario_text`), as the sweep names it.
    controllers : sequence of str
        The scenario's controller entries to sweep.
    command : str
        The command that wrote it, for its first line.

    Returns
    -------
    str
        TOML: each parameter uniform over its box, 256 Sobol samples (seed 0, chunks of
        256) after the box's corners, the requirement ``ss_end`` <= 1e-4.

    Raises
    ------
    IdentifyError
        No identified parameter has a finite standard deviation.
    """
    box = sweep_box(ident)
    if not box:
        raise IdentifyError("no identified parameter has a finite standard deviation: no "
                            "sweep to write")
    data = {"scenario": scenario_file, "controllers": list(controllers), "samples": 256,
            "sampling": "sobol", "seed": 0, "chunk": 256,
            "parameters": {k: {"uniform": [lo, hi]} for k, lo, hi, _ in box},
            "requirements": {"ss_end": 1e-4}}
    head = [f"twodof identify sweep. Written by `{command}`.",
            f"The plant of {scenario_file} over the identification's ±3σ: each parameter's",
            "standard deviation with the others held at the estimate (from the base parameters'",
            f"covariance); the {len(box)} least certain, relative 3σ "
            + ", ".join(f"{k} {100 * r:.3g} %" for k, _, _, r in box) + ".",
            "A box over the parameters: their correlations are not kept, so its corners reach",
            "beyond the base parameters' 3σ ellipsoid. Run: twodof sweep THIS --out DIR"]
    return toml_text(data, head)


def identification_files(ident, lock, work_dir, *, command: str, scenario=None,
                         controller=None) -> tuple:
    """(stem, {file name: text}, validation motion or None, notes) of an identification:
    every file's text made before any is written (the identified robot file, for a chain
    its URDF copy, a scenario on it and a sweep over its 3σ box when a scenario of the
    robot is known), and the identified robot simulated beside the validation log, run
    in `work_dir` (the files are written there for it). `command` is the first line of
    each file; `controller` the scenario's entry of the simulated comparison.

    Parameters
    ----------
    ident : Identification
        The identification.
    lock : sequence of str
        The joints locked when the arm was loaded (:func:`urdf_copy_text`).
    work_dir : str or Path
        A scratch folder: the robot file, the URDF copy and the scenario are written
        there (atomically) so that the scenario can be loaded and simulated.
    command : str
        The command, for each file's first line.
    scenario : str, optional
        The scenario the log was run from (a shipped name or a file); default: the
        first shipped one of the robot (:func:`default_scenario`).
    controller : str, optional
        The scenario's entry simulated beside the validation log; default ``2dof`` if
        the scenario has it, else its first.

    Returns
    -------
    stem : str
        The files' common stem, ``<robot>-identified`` made safe as a file name.
    files : dict
        File name -> text.
    motion : Motion or None
        The identified robot simulated along the validation log
        (:func:`twodof.identify.validate.simulated_beside`); None without a validation
        log or a scenario.
    notes : list of str
        What was not made, and why (no scenario known).

    Raises
    ------
    IdentifyError
        A `controller` the scenario does not have; a file that cannot be made (as
        :func:`robot_file_text`, :func:`urdf_copy_text`, :func:`scenario_text`,
        :func:`sweep_text` raise); a validation run that fails.
    ScenarioError
        The identified scenario does not load (:func:`twodof.sim.scenario.load_scenario`).
    """
    robot = ident.robot
    stem = safe_name(f"{robot.name}-identified", "robot-identified")
    files, notes = {}, []
    urdf = None
    if ident.identified.kind.name == "chain":
        urdf = f"{stem}.urdf"
        files[urdf] = urdf_copy_text(ident, command, lock)
    files[f"{stem}.toml"] = robot_file_text(ident, stem, command, urdf, lock)
    base = scenario or default_scenario(robot)
    motion = None
    if base is None:
        notes.append("no scenario of this robot is known: give --scenario (the scenario the "
                     "log was run from) for the identified scenario, the sweep file and the "
                     "simulated comparison")
        return stem, files, motion, notes
    scen = f"{stem}-scenario.toml"
    files[scen] = scenario_text(ident, base, f"{stem}.toml", f"{stem}-scenario", command)
    for name, text in files.items():
        atomic_write_text(Path(work_dir) / name, text)
    scn = load_scenario(Path(work_dir) / scen)
    ctrls = list(scn.controllers)
    files[f"{stem}-sweep.toml"] = sweep_text(ident, scen, ctrls, command)
    if ident.validation_log is not None:
        which = controller or ("2dof" if "2dof" in ctrls else ctrls[0])
        if which not in ctrls:
            raise IdentifyError(f"--controller: {base} has no controller {which!r} (it has "
                                f"{', '.join(ctrls)})")
        motion = simulated_beside(Path(work_dir) / scen, which, ident.validation_log)
    return stem, files, motion, notes
