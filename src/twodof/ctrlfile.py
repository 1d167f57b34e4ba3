"""Controller files: what the design step writes and the run-time loop reads.

TOML, versioned (``format = "twodof-controller"``, ``version = 2``): the
kind (:mod:`twodof.control.kinds`), the domain (s or z), a name, the tables
of the kind (plant and design of a 2DOF, gains of a PD/PID, the
polynomials), and for a digital controller its period T, method, provenance
and optional torque limit. Numbers are written with Python's shortest
round-trip repr, so loading gives the same floats bit for bit.

What a file guarantees (see SECURITY.md):

- nothing is executed or unpickled on load: tomllib parses it, and every
  table is checked against its schema (types, ranges, known keys; unknown
  keys, missing keys and a wrong version are refused);
- a ``[check]`` table holds a SHA-256 content hash of everything else (the
  parsed data in canonical JSON: kind, name, domain, method, T, limits,
  coefficients, design data, provenance). Any edit that changes a value is
  refused; a deliberate edit is accepted with ``accept_edit=True`` (or
  ``twodof accept FILE``), which re-hashes it after the checks. The hash is
  not keyed: it catches edits and corruption, not a forger who recomputes it;
  the schema checks still hold for any file that loads;
- a digital controller's coefficients must have the layout its kind runs
  ((B.4) for pd, (B.6) for pid), and a 2DOF design must satisfy its own
  identities, so a file that loads is a controller that runs as saved.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
import tomllib
from pathlib import Path

import numpy as np

from . import poly
from ._io import atomic_write_text, read_limited
from ._tables import TableReader
from .control import kinds
from .design import Controller2DOF, lqr_2dof
from .discrete import DIGITAL_METHODS, METHODS, c2d
from .control.kinds import DigitalController
from .errors import TwoDOFError

__all__ = ["ControllerFileError", "save_controller", "load_controller", "dumps", "loads",
           "accept_edit", "FORMAT", "VERSION", "NAME_PATTERN", "MAX_BYTES"]

FORMAT, VERSION = "twodof-controller", 2
#: names written into files and generated code: letters, digits and a few separators
NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9 _.+()-]{0,63}")
#: the largest controller file read (a designed controller takes a few kB)
MAX_BYTES = 1 << 20
_SOURCE_NUMBERS = ("rho", "sigma", "w0", "prewarp")
_SOURCE_ARRAYS = ("h", "q", "k", "plant_num", "plant_den")


class ControllerFileError(TwoDOFError, ValueError):
    """A controller file is malformed, of another version, or was edited."""


# ------------------------------------------------------------------ writing

def _num(v) -> str:
    v = float(v)
    if not math.isfinite(v):
        raise ControllerFileError(f"cannot write a non-finite number {v!r}")
    return repr(v)


def _val(v) -> str:
    if isinstance(v, str):
        return json.dumps(v)                       # a TOML basic string, escapes and all
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_val(x) for x in np.asarray(v, dtype=object).tolist()) + "]"
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    return _num(v)


def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def _tables(name: str, d: dict) -> list[str]:
    """TOML text of table `name` and its subtables (dict values)."""
    lines = [f"[{name}]"] if name else []
    subs = []
    for k, v in d.items():
        if v is None:
            continue
        if isinstance(v, dict):
            subs.append((f"{name}.{_key(k)}" if name else _key(k), v))
        else:
            lines.append(f"{_key(k)} = {_val(v)}")
    out = ["\n".join(lines)] if lines else []
    for sub, v in subs:
        out += _tables(sub, v)
    return out


def _canonical(data: dict) -> str:
    """The parsed content (without [check]) as canonical JSON: what the hash covers."""
    return json.dumps({k: v for k, v in data.items() if k != "check"}, sort_keys=True,
                      separators=(",", ":"), allow_nan=False)


def _non_finite(o, where=""):
    """The dotted key of the first NaN or infinity in parsed TOML, else None (TOML has
    nan and inf literals; the canonical JSON of the hash has not)."""
    if isinstance(o, float) and not math.isfinite(o):
        return where or "the top level"
    items = o.items() if isinstance(o, dict) else enumerate(o) if isinstance(o, list) else ()
    for k, v in items:
        hit = _non_finite(v, f"{where}[{k}]" if isinstance(k, int) else
                          f"{where}.{k}" if where else str(k))
        if hit:
            return hit
    return None


def _digest(data: dict) -> str:
    return hashlib.sha256(_canonical(data).encode()).hexdigest()


def _check_name(name, where="name"):
    if not isinstance(name, str) or not NAME_PATTERN.fullmatch(name):
        raise ControllerFileError(f"{where} must be 1-64 letters, digits, spaces or _.+()-, "
                                  f"got {name!r}")
    return name


def _body(ctrl) -> dict:
    """The file's data, as tables."""
    kind = kinds.of(ctrl)
    top = {"format": FORMAT, "version": VERSION, "kind": kind.name,
           "domain": "z" if isinstance(ctrl, DigitalController) else "s",
           "name": _check_name(ctrl.name)}
    if isinstance(ctrl, DigitalController):
        tables = {"polynomials": {"h": ctrl.h, "q": ctrl.q, "k": ctrl.k},
                  "digital": {"T": ctrl.T, "method": ctrl.method}}
        if ctrl.source:
            tables["source"] = dict(ctrl.source)
        if ctrl.umax is not None:
            tables["limits"] = {"umax": ctrl.umax}
    else:
        tables = kind.file_tables(ctrl)
    return top, tables


def _text(ctrl) -> str:
    """The file text without [check]."""
    try:
        top, tables = _body(ctrl)
    except kinds.ControllerKindError as e:
        raise ControllerFileError(f"cannot save a {type(ctrl).__name__}: {e}") from e
    parts = _tables("", top)
    for name, t in tables.items():
        parts += _tables(name, t)
    return "\n\n".join(p for p in parts if p) + "\n"


def dumps(ctrl) -> str:
    """The file text of a controller (any registered kind, analog or digital).

    Parameters
    ----------
    ctrl : controller or DigitalController
        What to write.

    Returns
    -------
    str
        TOML, with its ``[check] sha256`` over every other field.

    Raises
    ------
    ControllerFileError
        A name that is not allowed in a file, or a value that is not finite.
    """
    body = _text(ctrl)
    digest = _digest(tomllib.loads(body))
    head = ("# twodof controller file. Edits are refused unless accepted: "
            "twodof accept FILE\n")
    return head + body + f"\n[check]\nsha256 = \"{digest}\"\n"


def save_controller(ctrl, path, *, user_path: bool = False) -> Path:
    """Write a controller file (atomically: an interrupted save leaves the old file).

    With `user_path` (a path the user named) the directory must exist and a file there
    is replaced only if twodof wrote it (see ``twodof._io.check_user_target``).

    Parameters
    ----------
    ctrl : controller or DigitalController
        Any registered kind, analog or digital.
    path : str or Path
        The file.
    user_path : bool
        The path came from the user (the command line, the design page).

    Returns
    -------
    Path

    Raises
    ------
    ControllerFileError
        A value the file cannot hold.
    OutputError
        The target is a directory, device, FIFO or symbolic link, its directory does not
        exist, or (with `user_path`) it is a file twodof did not write.

    See Also
    --------
    load_controller : read it back, checked.

    Examples
    --------
    >>> import tempfile, pathlib, twodof
    >>> from twodof.ctrlfile import load_controller, save_controller
    >>> ctrl = twodof.lqr_2dof([1], [1, 0, 0], rho=1e11, sigma=1e4)
    >>> path = save_controller(ctrl, pathlib.Path(tempfile.mkdtemp()) / "j1.toml")
    >>> back = load_controller(path)
    >>> bool((back.h == ctrl.h).all() and (back.k == ctrl.k).all())   # bit for bit
    True
    """
    return atomic_write_text(path, dumps(ctrl), user_path=user_path)


# ------------------------------------------------------------------ reading

def _R(table, where, origin):
    return TableReader(table, where, origin, ControllerFileError)


def _source(data, origin):
    """The provenance table of a digital file, checked key by key."""
    src = data.get("source")
    if src is None:
        return None
    s = _R(src, "[source]", origin)
    out = {}
    for key in list(src):
        if key in _SOURCE_ARRAYS:
            out[key] = s.numbers(key, scalar=False).tolist()
        elif key in _SOURCE_NUMBERS:
            out[key] = s.number(key, positive=True)
        elif key == "reference":
            out[key] = s.string(key, choices=("step", "ramp", "sine", "custom", "none"))
        elif key == "analog_kind":
            out[key] = s.string(key, choices=tuple(kinds.names()))
    s.done()
    return out


def _parse(text: str, origin: str) -> dict:
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ControllerFileError(f"{origin}: not valid TOML: {str(e).splitlines()[0]}") \
            from None
    except RecursionError:
        raise ControllerFileError(f"{origin}: not valid TOML: nested too deeply") from None


def loads(text: str, origin: str = "controller file", accept_edit: bool = False):
    """Parse and check a controller file; returns the controller object.

    Parameters
    ----------
    text : str
        The file's text.
    origin : str
        What to call it in messages (the path).
    accept_edit : bool
        Accept a file whose ``[check]`` does not match (after every other check):
        what ``twodof accept`` does.

    Returns
    -------
    controller or DigitalController

    Raises
    ------
    ControllerFileError
        Any check fails: TOML, schema (tables, keys, types, ranges), version, the hash,
        the kind's coefficient layout, the design identity, the round trip. The message
        names the file and the field.
    """
    data = _parse(text, origin)
    top = _R(data, "the top level", origin)
    if top.string("format") != FORMAT:
        raise ControllerFileError(f"{origin}: format must be {FORMAT!r}")
    version = top.get("version", None)
    if isinstance(version, bool) or version != VERSION:
        hint = " (a version-1 file: its check covered only the coefficients; design it " \
               "again)" if version == 1 and not isinstance(version, bool) else ""
        raise ControllerFileError(f"{origin}: version {version!r} is not supported (this "
                                  f"twodof reads version {VERSION}){hint}")
    bad = _non_finite(data)
    if bad:
        raise ControllerFileError(f"{origin}: {bad} is not a finite number (every number of "
                                  "a controller file is finite)")
    chk = _R(top.get("check", None) if "check" in data else {}, "[check]", origin)
    stored = chk.string("sha256", None)
    chk.done()
    if not accept_edit:
        if stored is None:
            raise ControllerFileError(f"{origin}: no [check] table: the file was written by "
                                      "hand or edited; accept it with `twodof accept FILE`")
        if stored != _digest(data):
            raise ControllerFileError(f"{origin}: [check] sha256 does not match the content "
                                      "(the file was edited): restore it, or accept the edit "
                                      "with `twodof accept FILE`")
    try:
        kind = kinds.get(top.string("kind", choices=tuple(kinds.names())))
    except kinds.ControllerKindError as e:
        raise ControllerFileError(f"{origin}: {e}") from None
    domain = top.string("domain", choices=("s", "z"))
    name = top.string("name")
    try:
        _check_name(name)
    except ControllerFileError as e:
        raise ControllerFileError(f"{origin}: {e}") from None
    read = lambda t, where: _R(t, where, origin)        # noqa: E731
    tables = {k: v for k, v in data.items() if k not in ("format", "version", "kind", "domain",
                                                          "name", "check")}
    try:
        if domain == "z":
            ctrl = _load_digital(kind, tables, name, origin, read)
        else:
            ctrl = kind.from_file(tables, name, read)
    except TwoDOFError as e:
        if isinstance(e, ControllerFileError):
            raise
        raise ControllerFileError(f"{origin}: {str(e).splitlines()[0]}") from None
    # what loaded must be what the file says, field for field: a key this twodof does not
    # know, or a value that does not survive the checks as written, is refused
    again = tomllib.loads(_text(ctrl))
    diff = _first_difference({k: v for k, v in data.items() if k != "check"}, again)
    if diff:
        raise ControllerFileError(f"{origin}: {diff}: unknown key, or a value that does not "
                                  "load as written")
    return ctrl


def _load_digital(kind, tables, name, origin, read):
    allowed = {"polynomials", "digital", "source", "limits"}
    extra = sorted(set(tables) - allowed)
    if extra:
        raise ControllerFileError(f"{origin}: unknown table {extra[0]!r} in a digital "
                                  "controller file")
    pol = read(tables.get("polynomials"), "[polynomials]")
    polys = {k: pol.numbers(k, scalar=False) for k in ("h", "q", "k")}
    pol.done()
    dig = read(tables.get("digital"), "[digital]")
    T = dig.number("T", positive=True)
    method = dig.string("method", choices=DIGITAL_METHODS)
    dig.done()
    umax = None
    if "limits" in tables:
        lim = read(tables["limits"], "[limits]")
        umax = lim.number("umax", positive=True)
        lim.done()
    return DigitalController(h=polys["h"], q=polys["q"], k=polys["k"], T=T, method=method,
                             name=name, kind=kind.name, source=_source(tables, origin),
                             umax=umax)


def _first_difference(a, b, path=""):
    """The first key path where two parsed files differ (or None)."""
    if isinstance(a, dict) and isinstance(b, dict):
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                return f"{path}{k}"
            d = _first_difference(a[k], b[k], f"{path}{k}.")
            if d:
                return d
        return None
    return None if json.dumps(a) == json.dumps(b) else path.rstrip(".")


def load_controller(path, accept_edit: bool = False):
    """Read a controller file written by :func:`save_controller`.

    Every field is checked as in :func:`loads`; nothing in the file is executed.

    Parameters
    ----------
    path : str or Path
        The file (a regular file of at most 1 MiB).
    accept_edit : bool
        As in :func:`loads`.

    Returns
    -------
    controller or DigitalController

    Raises
    ------
    ControllerFileError
        The file cannot be read (missing, a FIFO, a directory, too large, not UTF-8) or a
        check fails.
    """
    path = Path(path)
    return loads(read_limited(path, MAX_BYTES, ControllerFileError), str(path),
                 accept_edit=accept_edit)


def _lqr_again(num, den, d):
    """The LQR 2DOF design that [design] describes, computed again (observer roots from
    q_hat when sigma is not recorded: they were given, not derived from sigma)."""
    ref = d.p_r if d.reference == "custom" else d.reference
    return lqr_2dof(num, den, d.rho, d.sigma if d.sigma is not None else 1.0, reference=ref,
                    w0=d.w0, a_bar=d.a_bar_method, poles=d.poles, delta_r=d.delta_r,
                    h_hat=d.h_hat_choice,
                    observer_roots=None if d.sigma is not None else poly.roots(d.q_hat))


def _differs(got, want, rtol=1e-9) -> bool:
    got, want = np.atleast_1d(np.asarray(got, float)), np.atleast_1d(np.asarray(want, float))
    return got.shape != want.shape or not np.allclose(got, want, rtol=rtol,
                                                      atol=rtol * np.max(np.abs(want)))


def _check_claims(ctrl, origin):
    """What a file says it is must be what its numbers are: an accepted edit that leaves
    [design] (or a digital file's [source] and method) describing other coefficients
    would make the file lie, so the design is computed again and compared.

    A digital file's [source] rho and sigma are not re-derived: the provenance does not
    record the pole choice (3.55)/(3.56) they were used with; its analog polynomials
    are, through the method and T.
    """
    where = None
    try:
        if isinstance(ctrl, Controller2DOF) and ctrl.data.method == "lqr":
            again = _lqr_again(ctrl.num, ctrl.den, ctrl.data)
            for name in ("h", "q", "k"):
                if _differs(getattr(ctrl, name), getattr(again, name)):
                    where = (f"[design] (rho = {ctrl.data.rho:g}, sigma = {ctrl.data.sigma}) "
                             f"gives {name} = {np.round(getattr(again, name), 6).tolist()}, "
                             f"not [polynomials] {name}")
                    break
        elif isinstance(ctrl, DigitalController) and ctrl.source:
            src = ctrl.source
            sh, sq, sk = (np.asarray(src[x], float) for x in ("h", "q", "k"))
            if ctrl.method in METHODS:
                # compare u = (q r - h y)/k as maps, whatever the layout (B.2)/(B.4)
                pw = src.get("prewarp")
                z = np.exp(1j * np.array([0.1, 0.5, 1.0, 2.0, 3.0]))
                for name, num, dig in (("h", sh, ctrl.h), ("q", sq, ctrl.q)):
                    nz, dz = c2d(num, sk, ctrl.T, ctrl.method, pw)
                    want = np.polyval(nz, z) / np.polyval(dz, z)
                    got = np.polyval(dig, z) / np.polyval(ctrl.k, z)
                    if not np.allclose(got, want, rtol=1e-7, atol=1e-9 * np.max(np.abs(want))):
                        where = (f"[source] {name}/k by {ctrl.method} at T = {ctrl.T:g} s is "
                                 f"not the file's {name}(z)/k(z) (coefficients tuned by hand: "
                                 "remove [source])")
                        break
    except TwoDOFError as e:
        where = f"its design data cannot be computed again ({str(e).splitlines()[0]})"
    if where:
        raise ControllerFileError(f"{origin}: {where}; the edit would make the file lie: "
                                  "correct it, or design the controller again")


def accept_edit(path) -> Path:
    """Check a hand-edited controller file like any other and write it back with a new
    [check] (its values kept as edited). The design it claims is computed again and must
    give its coefficients.

    Parameters
    ----------
    path : str or Path
        The edited file.

    Returns
    -------
    Path

    Raises
    ------
    ControllerFileError
        A check fails (the file is left as it is).
    """
    ctrl = load_controller(path, accept_edit=True)
    _check_claims(ctrl, str(path))
    return save_controller(ctrl, path, user_path=True)
