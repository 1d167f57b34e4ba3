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
from . import layout

__all__ = ["SimResult", "JointMetrics", "BatchMetrics", "finish_metrics"]


#: rows formatted at a time by save_csv (bounds its memory whatever the run's length)
CSV_CHUNK = 65536


@dataclass(frozen=True)
class JointMetrics:
    """Per-joint figures of merit (rad or m for errors, N m or N for torques, s for times)."""

    max_abs_e: float
    iae: float                 #: ∫ |e| dt over the whole run (trapezoid on the dt grid)
    peak_u: float
    ss_before: dict            #: event label -> max |e| in the window just before it
    ss_end: float              #: max |e| in the final window
    settling: dict             #: phase label -> time from the phase start until |e| stays <= band
    at_limit: int = 0          #: samples with |u| at the torque limit

    def as_dict(self) -> dict:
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
    them on every step. ss_before and settling map labels to such arrays."""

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
        return JointMetrics(max_abs_e=float(self.max_abs_e[v, j]), iae=float(self.iae[v, j]),
                            peak_u=float(self.peak_u[v, j]),
                            ss_before={k: float(a[v, j]) for k, a in self.ss_before.items()},
                            ss_end=float(self.ss_end[v, j]),
                            settling={k: float(a[v, j]) for k, a in self.settling.items()},
                            at_limit=int(self.at_limit[v, j]))


def finish_metrics(met, status, phases: dict, event_labels, dt) -> BatchMetrics:
    """Turn the core's accumulators into :class:`BatchMetrics`. A variant that diverged
    at sample s has no data from s on: a window or phase reaching past s gives NaN (a
    window) or inf (never settled), its IAE is inf."""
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
        return bool(self.batch_shape)

    @property
    def n(self) -> int:
        return self.q.shape[-1]

    # ------------------------------------------------------------------ metrics
    def metrics(self, variant: int | None = None) -> list:
        """JointMetrics per joint (of one batch variant, by default the first), computed
        on every integration step while the run went."""
        v = 0 if variant is None else int(variant)
        nv = self.metrics_data.max_abs_e.shape[0]
        if not -nv <= v < nv:
            raise IndexError(f"variant {v} out of range 0..{nv - 1}")
        return [self.metrics_data.joint(v, j) for j in range(self.n)]

    def metrics_dict(self) -> dict:
        return {"scenario": self.scenario, "controller": self.controller,
                "diverged_at": self.meta.get("diverged_at"),
                "settling_band": self.band, "steady_state_window": self.window,
                "phases": self.phases,
                "joints": {name: m.as_dict() for name, m in zip(self.joint_names, self.metrics())}}

    def _need_trajectories(self):
        if self.meta.get("metrics_only"):
            raise ValueError("a metrics-only result has no trajectories to save")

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
        """Columns t, r_*, q_*, qd_*, u_*, e_* (one batch variant)."""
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
        """MATLAB .mat (v5) with t, r, q, qd, u, e (batch arrays keep their variant axis)."""
        self._need_trajectories()
        path = Path(path)
        data = {"t": self.t, "r": self.r, "q": self.q, "qd": self.qd, "u": self.u, "e": self.e,
                **self.extra,
                "joint_names": np.array(self.joint_names, dtype=object),
                "scenario": self.scenario, "controller": self.controller}
        atomic_write(path, lambda tmp: scipy.io.savemat(tmp, data, do_compression=True, appendmat=False))
        return path

    def save_metrics(self, path) -> Path:
        path = Path(path)
        text = json.dumps(self.metrics_dict(), indent=2)
        atomic_write(path, lambda tmp: Path(tmp).write_text(text))
        return path
