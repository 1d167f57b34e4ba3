"""The run-time loop's log, streamed to disk while the loop runs.

Rows (t, set-point, position, speed, command, active controller per joint)
are collected in blocks of a few hundred cycles; each full block is handed
to a writer thread that appends it to ``<log>.stream`` — a one-line JSON
header, then the rows as raw little-endian doubles, one ``write`` per block.
Writing bytes holds the interpreter lock for microseconds, not the
milliseconds that formatting text would take from the control loop, and a
crash, a second signal or SIGKILL loses at most the block being filled: the
file always holds whole blocks, contiguous from the first cycle.

At the end the stream becomes ``<log>.csv`` and ``<log>.mat`` (for MATLAB, or
NumPy through scipy.io), each written atomically; :func:`convert`
(``twodof log convert``) does the same for any stream, e.g. one a killed run
left behind. The stream file is created and its header written before the
first cycle, so a path that cannot be written is an error before the run.
"""

from __future__ import annotations

import json
import math
import os
import queue
import threading
from pathlib import Path

import numpy as np
import scipy.io

from .._io import atomic_write, open_regular, target_mode
from ..control import kinds
from ..control.kernels import SAFE
from ..errors import TwoDOFError

__all__ = ["StreamLog", "LogError", "convert", "read_stream", "FIELDS", "FORMAT"]

#: per-joint columns of a log row, after t
FIELDS = ("r", "q", "qd", "u", "controller")
FORMAT = "twodof-run-log"


class LogError(TwoDOFError, ValueError):
    """A log cannot be written or read."""


def _base(path) -> Path:
    p = Path(path)
    return p.with_suffix("") if p.suffix in (".csv", ".mat", ".stream") else p


def _ext(base: Path, ext: str) -> Path:
    """base + ext: appended, not with_suffix, so that 'exp.v1' gives 'exp.v1.csv' and two
    logs 'exp.v1' and 'exp.v2' never share files."""
    return base.with_name(base.name + ext)


class StreamLog:
    """The streamed log of one run.

    Parameters
    ----------
    path : path
        ``<path>.stream`` while running, ``<path>.csv`` and ``<path>.mat`` at the end
        (a .csv, .mat or .stream suffix is dropped).
    names : sequence of str
        Joint names, for the column headers.
    period : float
        The loop period T (s), kept in the header.
    block : int
        Rows per block (what a crash may lose at most).
    controllers : sequence of str or None, optional
        The controller files (:func:`twodof.ctrlfile.dumps`) of the joints' controllers as
        the run starts, None for a joint without one: the design the log was made with
        (plant, weights, coefficients), kept in the header and the .mat.
    """

    def __init__(self, path, names, period: float, block: int = 200, controllers=None):
        self.base = _base(path)
        self.stream = _ext(self.base, ".stream")
        self.csv, self.mat = _ext(self.base, ".csv"), _ext(self.base, ".mat")
        self.names = list(names)
        self.period = float(period)
        self.block = int(block)
        self.controllers = None if controllers is None else list(controllers)
        self.cols = 1 + len(FIELDS) * len(self.names)
        self.rows = 0                     # rows handed to the writer
        self._q: queue.Queue = queue.Queue()
        self._fd = None
        self._thread = None
        self._error = None

    def open(self):
        """Create the stream and write its header now (errors here, before any cycle);
        the .csv and .mat targets are checked too."""
        for p in (self.csv, self.mat, self.stream):
            if os.path.lexists(p):
                raise LogError(f"{p} exists: a run never overwrites a log (choose another "
                               "--log, or move the old one away)")
        try:
            for p in (self.csv, self.mat):
                target_mode(p)
            self.stream.parent.mkdir(parents=True, exist_ok=True)
            mode = target_mode(self.stream)
            self._fd = os.open(self.stream, os.O_WRONLY | os.O_CREAT | os.O_TRUNC |
                               os.O_NOFOLLOW, mode)
            head = {"format": FORMAT, "version": 1, "T": self.period, "joints": self.names,
                    "columns": ["t"] + [f"{a}_{nm}" for a in FIELDS for nm in self.names]}
            if self.controllers is not None:
                head["controllers"] = self.controllers
            os.write(self._fd, (json.dumps(head) + "\n").encode())
        except OSError as e:
            raise LogError(f"cannot write the log {self.stream}: {e.strerror or e}") from None
        self._thread = threading.Thread(target=self._run, name="twodof-log", daemon=True)
        self._thread.start()
        return self

    def _run(self):
        while True:
            data = self._q.get()
            if data is None:
                return
            try:
                view = memoryview(data)
                while view:                              # one write for a regular file
                    view = view[os.write(self._fd, view):]
            except OSError as e:
                self._error = LogError(f"writing the log {self.stream} failed: "
                                       f"{e.strerror or e}")

    def put(self, t, r, q, qd, u, codes):
        """Hand a block of rows to the writer (packed now: the caller reuses its buffers).

        Parameters
        ----------
        t : ndarray, shape (m,)
            Loop times, s.
        r, q, qd, u : ndarray, shape (m, n)
            Set-points, positions, speeds (rad, m; rad/s, m/s) and commands (N m, N).
        codes : ndarray, shape (m, n)
            The active controllers' codes.
        """
        m = len(t)
        rows = np.empty((m, self.cols), "<f8")
        n = len(self.names)
        rows[:, 0] = t
        for k, a in enumerate((r, q, qd, u, codes)):
            rows[:, 1 + k * n:1 + (k + 1) * n] = a[:m]
        self.rows += m
        self._q.put(rows.tobytes())

    def close(self):
        """Write what is queued and close the stream; raises if a write failed."""
        if self._thread is not None:
            self._q.put(None)
            self._thread.join()
            self._thread = None
        if self._fd is not None:
            os.close(self._fd)
            self._fd = None
        if self._error is not None:
            raise self._error

    def finish(self, codes: dict) -> tuple:
        """The .csv and .mat from the stream; the stream is removed once both exist.

        Parameters
        ----------
        codes : dict
            Controller name -> code, stored in the .mat.

        Returns
        -------
        csv, mat : Path

        Raises
        ------
        LogError
            A file cannot be written.
        """
        paths = convert(self.stream, codes=codes)
        self.stream.unlink(missing_ok=True)
        return paths


def read_stream(path) -> dict:
    """A streamed log as arrays: t (N,), r, q, qd, u (N, n), controller (N, n) int, with
    its joint names and period T. A block cut short by a crash is dropped to whole rows.

    Parameters
    ----------
    path : str or Path
        The ``.stream`` file.

    Returns
    -------
    dict

    Raises
    ------
    LogError
        Not a regular file, unreadable, or not a twodof run log.
    """
    path = Path(path)
    try:
        with open_regular(path, LogError) as f:
            head = json.loads(f.readline().decode("utf-8"))
            body = f.read()
    except LogError:
        raise
    except (OSError, UnicodeDecodeError, ValueError) as e:
        raise LogError(f"cannot read the run log {path}: {e}") from None
    names, T, ctrls = _header(head, path)
    n = len(names)
    cols = 1 + len(FIELDS) * n
    rows = len(body) // (8 * cols)
    a = np.frombuffer(body[:rows * 8 * cols], "<f8").reshape(rows, cols)
    out = {"t": a[:, 0].copy(), "joint_names": names, "T": T}
    if ctrls is not None:
        out["controllers"] = ctrls
    for k, fld in enumerate(FIELDS):
        out[fld] = a[:, 1 + k * n:1 + (k + 1) * n].copy()
    out["controller"] = out["controller"].astype(np.int8)
    return out


#: the most joints a log header may name (a file read back is input like any other)
MAX_JOINTS = 1000


def _header(head, path):
    """(joint names, T, controller files or None) of a stream's header, checked: it is
    read back from disk, so each field is what a twodof run writes or the log is refused."""
    if not isinstance(head, dict) or head.get("format") != FORMAT:
        raise LogError(f"{path}: not a twodof run log")
    if head.get("version") != 1 or isinstance(head.get("version"), bool):
        raise LogError(f"{path}: run-log version {head.get('version')!r} is not supported")
    names, T = head.get("joints"), head.get("T")
    if not (isinstance(names, list) and 0 < len(names) <= MAX_JOINTS and
            all(isinstance(x, str) and 0 < len(x) <= 256 for x in names)):
        raise LogError(f"{path}: its header's joints must be a list of 1 to {MAX_JOINTS} "
                       "joint names")
    if isinstance(T, bool) or not isinstance(T, (int, float)) or not math.isfinite(T) or \
            T <= 0:
        raise LogError(f"{path}: its header's period T must be a number > 0 (s), got "
                       f"{str(T)[:40]}")
    want = ["t"] + [f"{a}_{nm}" for a in FIELDS for nm in names]
    if head.get("columns") != want:
        raise LogError(f"{path}: its header's columns are not those of its joints")
    ctrls = head.get("controllers")
    if ctrls is not None and not (isinstance(ctrls, list) and len(ctrls) == len(names) and
                                  all(c is None or isinstance(c, str) for c in ctrls)):
        raise LogError(f"{path}: its header's controllers must be one controller file (or "
                       "null) per joint")
    unknown = set(head) - {"format", "version", "T", "joints", "columns", "controllers"}
    if unknown:
        raise LogError(f"{path}: unknown header fields {sorted(unknown)[:5]}")
    return names, float(T), ctrls


def _csv_text(d) -> str:
    names = d["joint_names"]
    head = ",".join(["t"] + [f"{a}_{nm}" for a in FIELDS for nm in names])
    num = np.hstack([d["t"][:, None], d["r"], d["q"], d["qd"], d["u"]])
    fmt = ",".join(["%.9g"] + ["%.17g"] * (num.shape[1] - 1))
    lines = [fmt % tuple(row) + "," + ",".join(map(str, c.tolist()))
             for row, c in zip(num, d["controller"])]
    return head + "\n" + "\n".join(lines) + ("\n" if lines else "")


def controller_codes() -> dict:
    """Codes of the active controller in the log: 0 none, each kind's own, and 127 on the
    rows where the safety policy's action ran."""
    return {"none": 0, **{k: kinds.get(k).code for k in kinds.names()}, "safe action": SAFE}


def convert(stream_path, codes: dict | None = None) -> tuple:
    """Write ``<log>.csv`` and ``<log>.mat`` from a ``<log>.stream``; returns their paths.

    Parameters
    ----------
    stream_path : str or Path
        The ``<log>.stream``.
    codes : dict, optional
        Controller name -> code (default: the registered kinds', :func:`controller_codes`).

    Returns
    -------
    csv, mat : Path

    Raises
    ------
    LogError
        The stream cannot be read, or ``<log>.csv`` or ``<log>.mat`` exists (never
        overwritten).
    """
    d = read_stream(stream_path)
    base = _base(stream_path)
    csv, mat = _ext(base, ".csv"), _ext(base, ".mat")
    for p in (csv, mat):
        if os.path.lexists(p):
            raise LogError(f"{p} exists; converting would overwrite it (move it away first)")
    if codes is None:
        codes = controller_codes()
    text = _csv_text(d)
    atomic_write(csv, lambda tmp: Path(tmp).write_text(text))
    names = d.pop("joint_names")
    extra = {}
    if "controllers" in d:        # the design the run was made with: one file per joint
        extra["controller_files"] = np.array([c or "" for c in d.pop("controllers")],
                                             dtype=object)
    atomic_write(mat, lambda tmp: scipy.io.savemat(
        tmp, {**d, **extra, "joint_names": np.array(names, dtype=object),
              "controller_codes": np.array(list(codes), dtype=object)},
        do_compression=True, appendmat=False))
    return csv, mat
