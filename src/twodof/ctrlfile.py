"""Controller files: what the design step writes and the run-time loop reads.

TOML, versioned (``format = "twodof-controller"``, ``version = 1``): the
kind (2dof, pd, pid), the domain (s or z), the plant and weights it was
designed for, the sampling period and method of a digital one, and every
coefficient, written with Python's shortest round-trip repr so that loading
gives the same floats bit for bit. Nothing is executed or unpickled on load:
the file is parsed by tomllib and every field is checked; a ``[check]`` table
holds a SHA-256 of the coefficients, so a hand-edited number is caught (edit
the numbers and delete ``[check]`` to accept a change on purpose).
"""

from __future__ import annotations

import hashlib
import math
import os
import re
import tempfile
import tomllib
from pathlib import Path

import numpy as np

from .design import Controller2DOF, DesignData, PolynomialController
from .discrete import DigitalController
from .errors import TwoDOFError
from .pid import PD, PID

__all__ = ["ControllerFileError", "save_controller", "load_controller", "dumps", "loads",
           "FORMAT", "VERSION"]

FORMAT, VERSION = "twodof-controller", 1


class ControllerFileError(TwoDOFError, ValueError):
    """A controller file is malformed, of another version, or was tampered with."""


# ------------------------------------------------------------------ writing

def _num(v) -> str:
    v = float(v)
    if not math.isfinite(v):
        raise ControllerFileError(f"cannot write a non-finite number {v!r}")
    return repr(v)


def _val(v) -> str:
    if isinstance(v, str):
        return '"' + v.replace("\\\\", "\\\\\\\\").replace('"', '\\\\"') + '"'
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (list, tuple, np.ndarray)):
        return "[" + ", ".join(_val(x) for x in np.asarray(v, dtype=object).tolist()) + "]"
    if isinstance(v, (int, np.integer)) and not isinstance(v, bool):
        return str(int(v))
    return _num(v)


def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else _val(k)


def _table(name, d) -> str:
    lines = [f"[{name}]"] if name else []
    for k, v in d.items():
        if v is None:
            continue
        lines.append(f"{_key(k)} = {_val(v)}")
    return "\n".join(lines)


_ARRAYS = ("p_r", "p_r_bar", "a_bar", "delta_F_bar", "q_hat", "k_bar", "q_bar", "h_hat",
           "delta", "delta_r")


def _digest(polys: dict, T) -> str:
    h = hashlib.sha256()
    for key in sorted(polys):
        h.update(key.encode())
        h.update(np.asarray(polys[key], dtype="<f8").tobytes())
    if T is not None:
        h.update(np.asarray([T], dtype="<f8").tobytes())
    return h.hexdigest()


def dumps(ctrl) -> str:
    """The file text of a controller (Controller2DOF, PD, PID or DigitalController)."""
    top = {"format": FORMAT, "version": VERSION}
    parts = []
    if isinstance(ctrl, DigitalController):
        top.update(kind=ctrl.kind, domain="z", name=ctrl.name)
        polys = {"h": ctrl.h, "q": ctrl.q, "k": ctrl.k}
        parts.append(_table("polynomials", polys))
        parts.append(_table("digital", {"T": ctrl.T, "method": ctrl.method}))
        if ctrl.source:
            parts.append(_table("source", {k: v for k, v in ctrl.source.items()
                                           if v is not None}))
        T = ctrl.T
    elif isinstance(ctrl, (PD, PID)):
        top.update(kind="pd" if isinstance(ctrl, PD) else "pid", domain="s", name=ctrl.name)
        gains = {"Kp": ctrl.Kp, "Kd": ctrl.Kd} if isinstance(ctrl, PD) else \
            {"Kp": ctrl.Kp, "Ki": ctrl.Ki, "Kd": ctrl.Kd, "N": ctrl.N}
        parts.append(_table("gains", gains))
        polys = {"h": ctrl.h, "q": ctrl.q, "k": ctrl.k}
        parts.append(_table("polynomials", polys))
        T = None
    elif isinstance(ctrl, Controller2DOF):
        top.update(kind="2dof", domain="s", name=ctrl.name)
        parts.append(_table("plant", {"num": ctrl.num, "den": ctrl.den}))
        d = ctrl.data
        parts.append(_table("design", {
            "method": d.method, "rho": d.rho, "sigma": d.sigma, "reference": d.reference,
            "w0": d.w0, "poles": d.poles, "a_bar": d.a_bar_method, "h_hat": d.h_hat_choice}))
        parts.append(_table("design.polynomials", {k: getattr(d, k) for k in _ARRAYS}))
        parts.append(_table("design.residuals", d.residuals) if d.residuals else "")
        polys = {"h": ctrl.h, "q": ctrl.q, "k": ctrl.k}
        parts.append(_table("polynomials", polys))
        T = None
    elif isinstance(ctrl, PolynomialController):
        top.update(kind="polynomial", domain="s", name=ctrl.name)
        polys = {"h": ctrl.h, "q": ctrl.q, "k": ctrl.k}
        parts.append(_table("polynomials", polys))
        T = None
    else:
        raise ControllerFileError(f"cannot save a {type(ctrl).__name__}")
    parts.append(_table("check", {"sha256": _digest(polys, T)}))
    head = "# twodof controller file: edit the numbers and delete [check] to accept a change\n"
    body = [_table("", top)] + [p for p in parts if p]
    return head + "\n\n".join(body) + "\n"


def save_controller(ctrl, path) -> Path:
    """Write a controller file (atomically: an interrupted save leaves the old file)."""
    path = Path(path)
    text = dumps(ctrl)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return path


# ------------------------------------------------------------------ reading

class _R:
    def __init__(self, d, where, origin):
        if not isinstance(d, dict):
            raise ControllerFileError(f"{origin}: {where} must be a table")
        self.d, self.where, self.origin = d, where, origin

    def err(self, key, msg):
        return ControllerFileError(f"{self.origin}: {self.where} {key}: {msg}")

    def get(self, key, required=True):
        if key not in self.d:
            if required:
                raise ControllerFileError(f"{self.origin}: missing {key!r} in {self.where}")
            return None
        return self.d[key]

    def str(self, key, choices=None, required=True):
        v = self.get(key, required)
        if v is None:
            return None
        if not isinstance(v, str):
            raise self.err(key, f"must be a string, got {v!r}")
        if choices and v not in choices:
            raise self.err(key, f"must be one of {', '.join(choices)}, got {v!r}")
        return v

    def num(self, key, required=True, positive=False):
        v = self.get(key, required)
        if v is None:
            return None
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise self.err(key, f"must be a finite number, got {v!r}")
        if positive and v <= 0:
            raise self.err(key, f"must be > 0, got {v!r}")
        return float(v)

    def arr(self, key, required=True):
        v = self.get(key, required)
        if v is None:
            return None
        if not isinstance(v, list) or not v or not all(
                isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
            raise self.err(key, f"must be a non-empty list of numbers, got {v!r}")
        a = np.array(v, dtype=float)
        if not np.all(np.isfinite(a)):
            raise self.err(key, "must be finite")
        return a


def loads(text: str, origin: str = "controller file"):
    """Parse and check a controller file; returns the controller object."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ControllerFileError(f"{origin}: not valid TOML: {e}") from e
    top = _R(data, "the top level", origin)
    if top.str("format") != FORMAT:
        raise ControllerFileError(f"{origin}: format must be {FORMAT!r}")
    version = top.get("version")
    if version != VERSION:
        raise ControllerFileError(f"{origin}: version {version!r} is not supported (this twodof "
                                  f"reads version {VERSION})")
    kind = top.str("kind", ("2dof", "pd", "pid", "polynomial"))
    domain = top.str("domain", ("s", "z"))
    name = top.str("name", required=False) or kind.upper()
    pol = _R(top.get("polynomials"), "[polynomials]", origin)
    polys = {k: pol.arr(k) for k in ("h", "q", "k")}
    T = None
    if domain == "z":
        dig = _R(top.get("digital"), "[digital]", origin)
        T = dig.num("T", positive=True)
        method = dig.str("method")
    chk = data.get("check")
    if chk is not None:
        c = _R(chk, "[check]", origin)
        if c.str("sha256") != _digest(polys, T):
            raise ControllerFileError(f"{origin}: [check] sha256 does not match the coefficients "
                                      "(the file was edited): restore them, or delete [check] "
                                      "to accept the change")
    try:
        if domain == "z":
            if kind == "polynomial":
                raise ControllerFileError(f"{origin}: kind must be 2dof, pd or pid for a digital "
                                          "controller")
            src = data.get("source")
            if src is not None and not isinstance(src, dict):
                raise ControllerFileError(f"{origin}: [source] must be a table")
            return DigitalController(h=polys["h"], q=polys["q"], k=polys["k"], T=T, method=method,
                                     name=name, kind=kind, source=src)
        if kind in ("pd", "pid"):
            g = _R(top.get("gains"), "[gains]", origin)
            if kind == "pd":
                c = PD(g.num("Kp"), g.num("Kd"), name=name)
            else:
                c = PID(g.num("Kp"), g.num("Ki"), g.num("Kd"), N=g.num("N", required=False),
                        name=name)
            for k in ("h", "q", "k"):
                if not np.array_equal(getattr(c, k), polys[k]):
                    raise ControllerFileError(f"{origin}: [polynomials] {k} does not follow from "
                                              "the [gains]")
            return c
        if kind == "polynomial":
            return PolynomialController(h=polys["h"], q=polys["q"], k=polys["k"], name=name)
        plant = _R(top.get("plant"), "[plant]", origin)
        des = _R(top.get("design"), "[design]", origin)
        dp = _R(des.get("polynomials"), "[design.polynomials]", origin)
        arrays = {k: dp.arr(k, required=k != "delta_r") for k in _ARRAYS}
        residuals = des.get("residuals", required=False) or {}
        if not isinstance(residuals, dict):
            raise ControllerFileError(f"{origin}: [design.residuals] must be a table")
        data_ = DesignData(method=des.str("method"), rho=des.num("rho", required=False),
                           sigma=des.num("sigma", required=False),
                           reference=des.str("reference"), poles=des.str("poles"),
                           a_bar_method=des.str("a_bar"), h_hat_choice=des.str("h_hat"),
                           w0=des.num("w0", required=False), residuals=dict(residuals),
                           **arrays)
        from . import poly
        return Controller2DOF(h=polys["h"], q=polys["q"], k=polys["k"], name=name,
                              num=plant.arr("num"), den=plant.arr("den"),
                              closed_loop_poles=poly.roots(arrays["delta_F_bar"]),
                              observer_poles=poly.roots(arrays["q_hat"]), data=data_)
    except TwoDOFError as e:
        if isinstance(e, ControllerFileError):
            raise
        raise ControllerFileError(f"{origin}: {e}") from e


def load_controller(path):
    """Read a controller file written by :func:`save_controller` (or by hand)."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        raise ControllerFileError(f"cannot read {path}: {e.strerror}") from e
    return loads(text, str(path))
