"""Reading a run's log for identification: time, joint positions and joint torques.

Accepted:

- twodof's own logs: ``twodof run``'s ``<log>.csv`` / ``<log>.mat`` and ``twodof simulate``'s
  ``results/.../<controller>.csv`` / ``.mat`` (columns ``t``, ``q_<joint>``, ``qd_<joint>``,
  ``u_<joint>``): the columns are found by the robot's joint names, so their order in
  the file does not matter;
- any CSV with a header row and a column map naming its columns, in the robot's joint
  order: ``"t=time; q=pos1,pos2; tau=eff1,eff2"`` (optionally ``qd=...``, unused: speeds
  are differentiated from the filtered positions, the same way for every log).

A log is untrusted input: every column must be there once, every value finite, time
strictly increasing at a fixed rate (steps within ±5 % of their median: a real-time
loop's jitter; filtering needs a fixed rate), and the joint count the robot's.
"""

from __future__ import annotations

import csv
import io
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.io

from .._io import open_regular
from .regressor import IdentifyError

__all__ = ["Log", "read_log", "parse_columns", "MAX_BYTES", "JITTER"]

#: the largest log read (a 10^7-row CSV of a 6-joint arm is ~2 GB; 1 kHz for hours)
MAX_BYTES = 4 << 30
#: a time step may differ from the median step by this fraction
JITTER = 0.05


@dataclass(frozen=True, eq=False)
class Log:
    """A checked log: t (N,), q and tau (N, n), in the robot's joint order.

    Made by :func:`read_log`: every value finite, time strictly increasing at a fixed
    rate (steps within ``JITTER`` of their median).

    Attributes
    ----------
    t : ndarray, shape (N,)
        Sample times, s.
    q : ndarray, shape (N, n)
        Joint positions, rad (m for a prismatic joint).
    tau : ndarray, shape (N, n)
        Joint torques, N m (N): twodof's ``u_<joint>`` columns, or the CSV's ``tau``.
    joint_names : tuple of str
        The robot's joints, the columns' order.
    origin : str
        The file read, for messages.
    """

    t: np.ndarray
    q: np.ndarray
    tau: np.ndarray
    joint_names: tuple
    origin: str

    @property
    def T(self) -> float:
        """The sample period (s): the median step."""
        return float(np.median(np.diff(self.t)))

    @property
    def duration(self) -> float:
        """The time the log covers (s): its samples times the period."""
        return float(self.t[-1] - self.t[0]) + self.T


def parse_columns(text: str) -> dict:
    """{"t": [col], "q": [cols], "tau": [cols], "qd": [cols]} from the --columns map.

    Parameters
    ----------
    text : str
        ``KEY=COLUMN[,COLUMN...]`` parts separated by ``;`` or newlines, KEY one of t,
        q, qd and tau, e.g. ``"t=time; q=pos1,pos2; tau=eff1,eff2"``.

    Returns
    -------
    dict
        KEY -> its column names, in the robot's joint order; t, q and tau always there,
        qd when given (it is not used).

    Raises
    ------
    IdentifyError
        A part that is not KEY=COLUMNS with a known KEY, a key given twice, an empty
        column name, t, q or tau missing, or t naming more than one column.
    """
    out = {}
    for part in re.split(r"[;\n]", text or ""):
        part = part.strip()
        if not part:
            continue
        key, eq, cols = part.partition("=")
        key = key.strip()
        if not eq or key not in ("t", "q", "qd", "tau"):
            raise IdentifyError(f"--columns: {part[:40]!r}: give KEY=COLUMN[,COLUMN...] with "
                                "KEY t, q, qd or tau, e.g. 't=time; q=pos1,pos2; tau=eff1,eff2'")
        if key in out:
            raise IdentifyError(f"--columns: {key} given twice")
        names = [c.strip() for c in cols.split(",")]
        if not all(names):
            raise IdentifyError(f"--columns: {key}: an empty column name")
        out[key] = names
    for key in ("t", "q", "tau"):
        if key not in out:
            raise IdentifyError(f"--columns: missing {key}= (t, q and tau are needed)")
    if len(out["t"]) != 1:
        raise IdentifyError("--columns: t= names one column")
    return out


def _read_bytes(path: Path) -> bytes:
    try:
        with open_regular(path, IdentifyError) as f:
            data = f.read(MAX_BYTES + 1)
    except OSError as e:
        raise IdentifyError(f"cannot read the log {path}: {e.strerror or e}") from None
    if len(data) > MAX_BYTES:
        raise IdentifyError(f"{path}: larger than {MAX_BYTES} bytes")
    return data


def _csv_table(path: Path) -> tuple[list, np.ndarray]:
    data = _read_bytes(path)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise IdentifyError(f"{path}: not UTF-8 text (byte {e.start})") from None
    first, _, body = text.partition("\n")
    header = [h.strip() for h in next(csv.reader([first]))] if first.strip() else []
    if not header:
        raise IdentifyError(f"{path}: no header row (the first line names the columns)")
    seen = set()
    for h in header:
        if h in seen:
            raise IdentifyError(f"{path}: column {h!r} appears twice")
        seen.add(h)
    if not body.strip():
        raise IdentifyError(f"{path}: no rows under the header")
    try:
        # every column read as a number: a text column (twodof's controller codes are
        # numbers too) is an error naming the row
        arr = np.loadtxt(io.StringIO(body), delimiter=",", ndmin=2, dtype=float)
    except ValueError as e:
        msg = str(e).splitlines()[0] if str(e) else "unparsable"
        raise IdentifyError(f"{path}: a row is not {len(header)} numbers ({msg[:80]})") from None
    if arr.shape[1] != len(header):
        raise IdentifyError(f"{path}: rows have {arr.shape[1]} values, the header "
                            f"{len(header)} names")
    return header, arr


def _mat_table(path: Path) -> tuple[dict, tuple]:
    _read_bytes(path)                       # the same checks (regular file, size)
    try:
        m = scipy.io.loadmat(path, squeeze_me=False)
    except Exception as e:       # noqa: BLE001 - scipy's reader fails on junk in many ways
        raise IdentifyError(f"{path}: not a readable .mat file ({type(e).__name__}: "
                            f"{str(e)[:60]})") from None
    names = m.get("joint_names")
    if names is None:
        raise IdentifyError(f"{path}: no joint_names: not a twodof log (give a CSV and "
                            "--columns)")
    names = tuple(str(np.squeeze(x)) for x in np.asarray(names).ravel())
    return m, names


def _col(header, table, name, path, what):
    if name not in header:
        raise IdentifyError(f"{path}: no column {name!r} ({what})")
    return table[:, header.index(name)]


def read_log(path, robot, columns=None) -> Log:
    """The log at `path` for `robot` (its joint names and count), with `columns` (the
    parsed --columns map) for a CSV that is not twodof's.

    The file is untrusted input (module docstring): a regular file of at most
    ``MAX_BYTES``, every column there once, every value finite, at least 3 rows, time
    strictly increasing at a fixed rate.

    Parameters
    ----------
    path : str or Path
        A twodof log (``.csv`` with columns ``t``, ``q_<joint>``, ``u_<joint>``, or
        ``.mat`` with arrays ``t``, ``q``, ``u`` and ``joint_names``; joints found by
        name) or any CSV with a header row and `columns`.
    robot : RigidRobot
        The robot the log is of (its ``joint_names``, ``n`` and ``name``).
    columns : dict, optional
        The column map (:func:`parse_columns`) of a CSV that is not twodof's; not for a
        ``.mat`` file.

    Returns
    -------
    Log

    Raises
    ------
    IdentifyError
        A file that cannot be read, is not a regular file, is too large or is not UTF-8
        text; no header, no rows, a column repeated or missing, a row that is not all
        numbers; a ``.mat`` file that is not a twodof log or has arrays of other shapes;
        another joint count or a joint the robot does not have; `columns` mapping a
        column twice or naming another number of joints; a value that is not finite;
        time not increasing, or its steps off their median by more than ``JITTER``.
    """
    path = Path(path)
    n, names = robot.n, tuple(robot.joint_names)
    if path.suffix.lower() == ".mat":
        if columns is not None:
            raise IdentifyError("--columns applies to a CSV log")
        m, lnames = _mat_table(path)
        if len(lnames) != n:
            raise IdentifyError(f"{path}: the log has {len(lnames)} joints "
                                f"({', '.join(lnames)}), the robot {robot.name} {n}")
        missing = [k for k in ("t", "q", "u") if k not in m]
        if missing:
            raise IdentifyError(f"{path}: no {missing[0]!r} array: not a twodof log")
        t = np.asarray(m["t"], float).ravel()
        q, tau = (np.asarray(m[k], float) for k in ("q", "u"))
        if q.shape != (t.size, n) or tau.shape != (t.size, n):
            raise IdentifyError(f"{path}: q and u must be ({t.size}, {n}), got {q.shape} and "
                                f"{tau.shape}")
        order = _order(lnames, names, path)
        q, tau = q[:, order], tau[:, order]
        cols = (["t"], [f"q_{x}" for x in names], [f"u_{x}" for x in names])
    else:
        header, table = _csv_table(path)
        if columns is None:
            qcols = [h for h in header if h.startswith("q_")]
            lnames = tuple(h[2:] for h in qcols)
            if "t" not in header or not qcols:
                raise IdentifyError(f"{path}: not a twodof log (no t and q_<joint> columns): "
                                    "give --columns 't=...; q=...; tau=...'")
            if len(lnames) != n:
                raise IdentifyError(f"{path}: the log has {len(lnames)} joints "
                                    f"({', '.join(lnames)}), the robot {robot.name} {n}")
            _order(lnames, names, path)
            cols = (["t"], [f"q_{x}" for x in names], [f"u_{x}" for x in names])
        else:
            cols = (columns["t"], columns["q"], columns["tau"])
            for key, cs in (("q", cols[1]), ("tau", cols[2])):
                if len(cs) != n:
                    raise IdentifyError(f"--columns: {key} names {len(cs)} columns, the robot "
                                        f"{robot.name} has {n} joints")
            flat = [c for group in cols for c in group]
            dup = [c for c in flat if flat.count(c) > 1]
            if dup:
                raise IdentifyError(f"--columns: column {dup[0]!r} is mapped twice")
        t = _col(header, table, cols[0][0], path, "time")
        q = np.column_stack([_col(header, table, c, path, f"position of joint {x}")
                             for c, x in zip(cols[1], names)])
        what = "torque of joint {}" if columns else "torque of joint {} (u_<joint>)"
        tau = np.column_stack([_col(header, table, c, path, what.format(x))
                               for c, x in zip(cols[2], names)])
    _check(path, t, q, tau, cols)
    return Log(t=t, q=q, tau=tau, joint_names=names, origin=str(path))


def _order(lnames, names, path):
    """Indices of the robot's joints in the log's order (an error naming the first
    joint the robot does not have)."""
    for x in lnames:
        if x not in names:
            raise IdentifyError(f"{path}: joint {x!r} of the log is not a joint of the robot "
                                f"({', '.join(names)})")
    dup = [x for x in lnames if list(lnames).count(x) > 1]
    if dup:
        raise IdentifyError(f"{path}: joint {dup[0]!r} appears twice")
    return [list(lnames).index(x) for x in names]


def _check(path, t, q, tau, cols):
    if t.size < 3:
        raise IdentifyError(f"{path}: {t.size} rows; a log needs many samples")
    for arr, group in ((t[:, None], cols[0]), (q, cols[1]), (tau, cols[2])):
        bad = ~np.isfinite(arr)
        if bad.any():
            row, c = np.argwhere(bad)[0]
            raise IdentifyError(f"{path}: column {group[c]!r} is not finite at row {row + 1} "
                                f"(t = {t[row]:.6g} s)" if np.isfinite(t[row]) else
                                f"{path}: column {group[c]!r} is not finite at row {row + 1}")
    dt = np.diff(t)
    if np.any(dt <= 0):
        k = int(np.argmax(dt <= 0))
        raise IdentifyError(f"{path}: time does not increase at row {k + 2} "
                            f"(t = {t[k]:.9g} then {t[k + 1]:.9g} s)")
    med = float(np.median(dt))
    off = np.abs(dt - med) > JITTER * med
    if off.any():
        k = int(np.argmax(off))
        raise IdentifyError(f"{path}: time steps vary from {dt.min():.6g} to {dt.max():.6g} s "
                            f"(row {k + 2}); identification needs a fixed rate: resample the "
                            "log")
