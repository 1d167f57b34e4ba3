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
import re
import tomllib
from pathlib import Path

import numpy as np

from ._io import atomic_write_text
from ._tables import TableReader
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
    return atomic_write_text(path, dumps(ctrl))


# ------------------------------------------------------------------ reading

def _R(table, where, origin):
    return TableReader(table, where, origin, ControllerFileError)


def loads(text: str, origin: str = "controller file"):
    """Parse and check a controller file; returns the controller object."""
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise ControllerFileError(f"{origin}: not valid TOML: {e}") from e
    top = _R(data, "the top level", origin)
    if top.string("format") != FORMAT:
        raise ControllerFileError(f"{origin}: format must be {FORMAT!r}")
    version = top.get("version", None)
    if version != VERSION:
        raise ControllerFileError(f"{origin}: version {version!r} is not supported (this twodof "
                                  f"reads version {VERSION})")
    kind = top.string("kind", choices=("2dof", "pd", "pid", "polynomial"))
    domain = top.string("domain", choices=("s", "z"))
    name = top.string("name", None) or kind.upper()
    pol = _R(top.get("polynomials"), "[polynomials]", origin)
    polys = {k: pol.numbers(k, scalar=False) for k in ("h", "q", "k")}
    T = None
    if domain == "z":
        dig = _R(top.get("digital"), "[digital]", origin)
        T = dig.number("T", positive=True)
        method = dig.string("method")
    chk = data.get("check")
    if chk is not None:
        c = _R(chk, "[check]", origin)
        if c.string("sha256") != _digest(polys, T):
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
                c = PD(g.number("Kp"), g.number("Kd"), name=name)
            else:
                c = PID(g.number("Kp"), g.number("Ki"), g.number("Kd"), N=g.number("N", None),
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
        arrays = {k: dp.numbers(k, **({"default": None} if k == "delta_r" else {}), scalar=False)
                  for k in _ARRAYS}
        residuals = des.get("residuals", None) or {}
        if not isinstance(residuals, dict):
            raise ControllerFileError(f"{origin}: [design.residuals] must be a table")
        data_ = DesignData(method=des.string("method"), rho=des.number("rho", None),
                           sigma=des.number("sigma", None),
                           reference=des.string("reference"), poles=des.string("poles"),
                           a_bar_method=des.string("a_bar"), h_hat_choice=des.string("h_hat"),
                           w0=des.number("w0", None), residuals=dict(residuals),
                           **arrays)
        from . import poly
        return Controller2DOF(h=polys["h"], q=polys["q"], k=polys["k"], name=name,
                              num=plant.numbers("num", scalar=False),
                              den=plant.numbers("den", scalar=False),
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
