"""Simulation results: trajectories, per-joint metrics, and files for MATLAB/NumPy users."""

from __future__ import annotations

import csv
import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.io

from .._io import atomic_write
from ..errors import OutputError
from . import layout

__all__ = ["SimResult", "JointMetrics", "BatchMetrics", "finish_metrics"]


#: rows formatted at a time by save_csv (bounds its memory whatever the run's length)
CSV_CHUNK = 65536


@dataclass(frozen=True)
class JointMetrics:
    """Per-joint figures of merit (rad or m for errors, N m or N for torques, s for times).

    Computed on every integration step while the run went (not on the recorded
    samples); e = r − q.

    Attributes
    ----------
    max_abs_e : float
        max |e| over the run, rad (m for a prismatic joint).
    iae : float
        ∫ |e| dt over the whole run (trapezoid on the dt grid), rad s (m s); inf for a
        run that diverged.
    peak_u : float
        max |u| of the applied torque, N m (N).
    ss_before : dict
        Event label -> max |e| in the steady-state window just before the event, rad
        (m); NaN for an empty window or one past a divergence.
    ss_end : float
        max |e| in the final window, rad (m).
    settling : dict
        Phase label ("move": the end of the reference move, then each event) -> the time
        from the phase's start until |e| stays within the band, s; inf if it never
        does.
    at_limit : int
        Samples with |u| at the torque limit.
    """

    max_abs_e: float
    iae: float                 #: ∫ |e| dt over the whole run (trapezoid on the dt grid)
    peak_u: float
    ss_before: dict            #: event label -> max |e| in the window just before it
    ss_end: float              #: max |e| in the final window
    settling: dict             #: phase label -> time from the phase start until |e| stays <= band
    at_limit: int = 0          #: samples with |u| at the torque limit

    def as_dict(self) -> dict:
        """The metrics as a JSON-ready dict: the attributes by name, a value that is not
        finite (a settling never reached, an empty window) as None.

        Returns
        -------
        dict
        """
        def clean(v):
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            if isinstance(v, int):
                return v
            return None if (isinstance(v, float) and not math.isfinite(v)) else float(v)
        return {k: clean(getattr(self, k)) for k in
                ("max_abs_e", "iae", "peak_u", "ss_before", "ss_end", "settling", "at_limit")}


@dataclass(frozen=True, eq=False)
class BatchMetrics:
    """The metrics of every variant as arrays (variants, joints), as the core computed
    them on every step. ss_before and settling map labels to such arrays.

    Attributes
    ----------
    max_abs_e, iae, peak_u, ss_end : ndarray, shape (variants, n)
        As the fields of :class:`JointMetrics` (rad or m, rad s or m s, N m or N).
    ss_before, settling : dict of ndarray, shape (variants, n)
        Event label -> the window's max |e| (rad or m), phase label -> the settling
        time (s), as in :class:`JointMetrics`.
    at_limit : ndarray of int, shape (variants, n)
        Samples at the torque limit.
    diverged : ndarray of bool, shape (variants,)
        Whether each variant's run diverged.
    diverged_at : ndarray, shape (variants,)
        When it diverged, s; NaN where it did not.
    """

    max_abs_e: np.ndarray
    iae: np.ndarray
    peak_u: np.ndarray
    ss_before: dict
    ss_end: np.ndarray
    settling: dict
    at_limit: np.ndarray
    diverged: np.ndarray       #: (variants,) bool
    diverged_at: np.ndarray    #: (variants,) s, NaN where the run did not diverge

    def joint(self, v: int, j: int) -> JointMetrics:
        """One variant's metrics of one joint.

        Parameters
        ----------
        v : int
            The variant (a flat index; 0 for a single run).
        j : int
            The joint, 0-based.

        Returns
        -------
        JointMetrics
        """
        return JointMetrics(max_abs_e=float(self.max_abs_e[v, j]), iae=float(self.iae[v, j]),
                            peak_u=float(self.peak_u[v, j]),
                            ss_before={k: float(a[v, j]) for k, a in self.ss_before.items()},
                            ss_end=float(self.ss_end[v, j]),
                            settling={k: float(a[v, j]) for k, a in self.settling.items()},
                            at_limit=int(self.at_limit[v, j]))


def finish_metrics(met, status, phases: dict, event_labels, dt) -> BatchMetrics:
    """Turn the core's accumulators into :class:`BatchMetrics`. A variant that diverged
    at sample s has no data from s on: a window or phase reaching past s gives NaN (a
    window) or inf (never settled), its IAE is inf.

    Parameters
    ----------
    met : layout.Met
        The engine's metric accumulators (:mod:`twodof.sim.layout`): ``ACC`` (variants,
        n, 6) (max |e|, IAE, peak |u|, ..., samples at the limit), ``WIN`` and ``WB``
        (each window's max |e| and its sample range), ``OVER`` and ``PB`` (each phase's
        last sample outside the band and its sample range).
    status : ndarray of int, shape (variants, 3)
        Per variant: nonzero in column 0 if it diverged, the first invalid sample in
        column 1.
    phases : dict
        Phase label -> its start time, s ("move", then each event's label).
    event_labels : sequence of str
        The events' labels, in the order of the windows before them.
    dt : float
        The integration step, s.

    Returns
    -------
    BatchMetrics
    """
    div = status[:, 0] != 0
    s = np.where(div, status[:, 1], np.iinfo(np.int64).max)      # first invalid sample
    windows = {}
    for w, label in enumerate([*event_labels, "end"]):
        lo, hi = met.WB[:, w]
        vals = met.WIN[:, :, w].copy()
        vals[(s < hi) | (hi <= lo)] = math.nan                   # reaches past s, or empty
        windows[label] = vals
    settling = {}
    for p, (label, t0) in enumerate(phases.items()):
        lo, hi = met.PB[:, p]
        if hi <= lo:                                             # no sample in the phase
            continue
        over = met.OVER[:, :, p]
        val = np.where(over < 0, 0.0,
                       np.where(over == hi - 1, math.inf, (over + 1) * dt - t0))
        val[s < hi] = math.inf
        settling[label] = val
    ACC = met.ACC
    iae = ACC[:, :, layout.IAE].copy()
    iae[div] = math.inf
    return BatchMetrics(max_abs_e=ACC[:, :, layout.MAXE].copy(), iae=iae,
                        peak_u=ACC[:, :, layout.PEAKU].copy(),
                        ss_before={k: windows[k] for k in event_labels}, ss_end=windows["end"],
                        settling=settling, at_limit=ACC[:, :, layout.SAT].astype(np.int64),
                        diverged=div, diverged_at=np.where(div, status[:, 1] * dt, math.nan))


@dataclass(frozen=True, eq=False)
class SimResult:
    """Trajectories of one run (arrays (N, n)) or of a batch ((B, N, n)), and the
    metrics of every variant.

    t (s), r reference, q and qd joint positions and speeds, u applied torque,
    e = r − q. `phases` maps a label to its start time (the end of the
    reference move, each event), `status` is 0 per variant, or 1 where it
    diverged. A metrics-only run has no trajectories (N = 0).

    Attributes
    ----------
    t : ndarray, shape (N,)
        The recorded times, s (every ``record_every``-th integration step).
    r : ndarray, shape (N, n)
        The reference at those times, rad (m for a prismatic joint).
    q, qd : ndarray, shape (N, n) or (B..., N, n)
        Joint positions (rad or m) and speeds (rad/s or m/s); NaN from a marked
        divergence on.
    u : ndarray, shape (N, n) or (B..., N, n)
        The applied torque, N m (N).
    joint_names : tuple of str
        The robot's joints.
    phases : dict
        Phase label -> its start time, s: "move" (the end of the reference move, if
        it ends within the run) and each event's label.
    scenario, controller : str
        The labels of the run (the scenario's name, the controller entry).
    window : float
        The steady-state window of the metrics, s.
    band : float
        The settling band of the metrics, rad (m).
    status : ndarray of int, shape (variants,)
        0 per variant, 1 where it diverged.
    meta : dict
        The engine's notes: ``dt``, ``record_every``, ``locked``, ``metrics_only``,
        ``diverged_at`` (s per variant, if one diverged); a scenario's run adds its
        entry's ``kind`` and ``label``.
    extra : dict
        More trajectories of the same shape, e.g. a flexible robot's rotor positions
        ``qM`` and the cascade's ``z_d``.
    batch_shape : tuple
        The variants' shape B (the plant's parameter arrays); () for a single run.
    metrics_data : BatchMetrics
        The metrics of every variant.
    controllers : object
        The controllers the run used, as given to the engine (one per joint, None for a
        locked joint, or a cascade), with their designs.
    """

    t: np.ndarray
    r: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    u: np.ndarray
    joint_names: tuple
    phases: dict
    scenario: str = ""
    controller: str = ""
    window: float = 0.1        #: s, the steady-state window
    band: float = 1e-4         #: settling band (rad or m)
    status: np.ndarray = None
    meta: dict = field(default_factory=dict)
    extra: dict = field(default_factory=dict)   #: more trajectories, e.g. qM and z_d
    batch_shape: tuple = ()
    metrics_data: BatchMetrics = None
    #: the controllers the run used, as given to the engine (one per joint, None for a
    #: locked one, or a cascade): their designs (plant, weights, polynomials) with them,
    #: so that whoever describes the run reads them instead of designing again
    controllers: object = None

    @property
    def e(self) -> np.ndarray:
        """Tracking error r − q."""
        return self.r - self.q

    @property
    def batch(self) -> bool:
        """Whether this is a batch of variants (``batch_shape`` not empty)."""
        return bool(self.batch_shape)

    @property
    def n(self) -> int:
        """The number of joints."""
        return self.q.shape[-1]

    # ------------------------------------------------------------------ metrics
    def metrics(self, variant: int | None = None) -> list:
        """JointMetrics per joint (of one batch variant, by default the first), computed
        on every integration step while the run went.

        Parameters
        ----------
        variant : int, optional
            The variant, a flat index into the batch (negative counts from the end);
            default 0, the only one of a single run.

        Returns
        -------
        list of JointMetrics
            One per joint.

        Raises
        ------
        IndexError
            `variant` out of range.
        """
        v = 0 if variant is None else int(variant)
        nv = self.metrics_data.max_abs_e.shape[0]
        if not -nv <= v < nv:
            raise IndexError(f"variant {v} out of range 0..{nv - 1}")
        return [self.metrics_data.joint(v, j) for j in range(self.n)]

    def metrics_dict(self) -> dict:
        """The first variant's metrics as a JSON-ready dict (``<controller>_metrics.json``).

        Returns
        -------
        dict
            ``scenario``, ``controller``, ``diverged_at``, ``settling_band`` (rad or m),
            ``steady_state_window`` (s), ``phases`` and ``joints`` (joint name ->
            :meth:`JointMetrics.as_dict`).
        """
        return {"scenario": self.scenario, "controller": self.controller,
                "diverged_at": self.meta.get("diverged_at"),
                "settling_band": self.band, "steady_state_window": self.window,
                "phases": self.phases,
                "joints": {name: m.as_dict() for name, m in zip(self.joint_names, self.metrics())}}

    def _need_trajectories(self):
        if self.meta.get("metrics_only"):
            raise OutputError("a metrics-only result has no trajectories to save (simulate "
                              "it without metrics_only to save them)")

    # ------------------------------------------------------------------ files
    def _columns(self, v=None):
        self._need_trajectories()
        pick = (lambda a: a[v]) if self.batch else (lambda a: a)
        cols = {"t": self.t}
        for name, arr in (("r", self.r), ("q", self.q), ("qd", self.qd), ("u", self.u),
                          ("e", self.e), *self.extra.items()):
            a = pick(arr)
            for j, jn in enumerate(self.joint_names):
                cols[f"{name}_{jn}"] = a[:, j]
        return cols

    def save_csv(self, path, variant: int | None = None) -> Path:
        """Columns t, r_*, q_*, qd_*, u_*, e_* (one batch variant).

        A column per joint of each trajectory, named ``<name>_<joint>``, and of the
        `extra` trajectories; written atomically.

        Parameters
        ----------
        path : str or Path
            The CSV file.
        variant : int, optional
            The batch variant to write (default the first); ignored for a single run.

        Returns
        -------
        Path

        Raises
        ------
        OutputError
            A metrics-only result (it has no trajectories), or the target is a directory, device, FIFO or symbolic link (missing folders
            are created).
        """
        path = Path(path)
        cols = self._columns(0 if (self.batch and variant is None) else variant)

        data = list(cols.values())
        fmt = ",".join(["%.12g"] * len(data))

        def write(tmp):
            with open(tmp, "w", newline="") as f:
                csv.writer(f).writerow(cols.keys())
                # in chunks: formatting every row at once took ~200 bytes of strings per
                # value, and a 10^8-sample run was killed for memory while saving
                for lo in range(0, data[0].size, CSV_CHUNK):
                    block = np.column_stack([c[lo:lo + CSV_CHUNK] for c in data])
                    f.write("\n".join(fmt % tuple(row) for row in block.tolist()))
                    f.write("\n")
        atomic_write(path, write)
        return path

    def save_mat(self, path) -> Path:
        """MATLAB .mat (v5) with t, r, q, qd, u, e (batch arrays keep their variant axis).

        Also the `extra` trajectories, ``joint_names``, ``scenario`` and ``controller``;
        compressed, written atomically.

        Parameters
        ----------
        path : str or Path
            The .mat file.

        Returns
        -------
        Path

        Raises
        ------
        OutputError
            A metrics-only result (it has no trajectories), or the target is a directory, device, FIFO or symbolic link (missing folders
            are created).
        """
        self._need_trajectories()
        path = Path(path)
        data = {"t": self.t, "r": self.r, "q": self.q, "qd": self.qd, "u": self.u, "e": self.e,
                **self.extra,
                "joint_names": np.array(self.joint_names, dtype=object),
                "scenario": self.scenario, "controller": self.controller}
        atomic_write(path, lambda tmp: scipy.io.savemat(tmp, data, do_compression=True, appendmat=False))
        return path

    def save_metrics(self, path) -> Path:
        """:meth:`metrics_dict` as JSON, written atomically.

        Parameters
        ----------
        path : str or Path
            The JSON file.

        Returns
        -------
        Path

        Raises
        ------
        OutputError
            The target is a directory, device, FIFO or symbolic link (missing folders
            are created).
        """
        path = Path(path)
        text = json.dumps(self.metrics_dict(), indent=2)
        atomic_write(path, lambda tmp: Path(tmp).write_text(text))
        return path
