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

__all__ = ["SimResult", "JointMetrics"]


@dataclass(frozen=True)
class JointMetrics:
    """Per-joint figures of merit (rad or m for errors, N m or N for torques, s for times)."""

    max_abs_e: float
    iae: float                 #: ∫ |e| dt over the whole run
    peak_u: float
    ss_before: dict            #: event label -> max |e| in the window just before it
    ss_end: float              #: max |e| in the final window
    settling: dict             #: phase label -> time from the phase start until |e| stays <= band

    def as_dict(self) -> dict:
        def clean(v):
            if isinstance(v, dict):
                return {k: clean(x) for k, x in v.items()}
            return None if (isinstance(v, float) and not math.isfinite(v)) else float(v)
        return {k: clean(getattr(self, k)) for k in
                ("max_abs_e", "iae", "peak_u", "ss_before", "ss_end", "settling")}


@dataclass(frozen=True, eq=False)
class SimResult:
    """Trajectories of one run (arrays (N, n)) or of a batch ((B, N, n)).

    t (s), r reference, q and qd joint positions and speeds, u applied torque,
    e = r − q. `phases` maps a label to its start time (the end of the
    reference move, each event), `status` is 0 per variant, or 1 where it
    diverged.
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

    @property
    def e(self) -> np.ndarray:
        """Tracking error r − q."""
        return self.r - self.q

    @property
    def batch(self) -> bool:
        return self.q.ndim == 3

    @property
    def n(self) -> int:
        return self.q.shape[-1]

    # ------------------------------------------------------------------ metrics
    def _joint_metrics(self, e, u) -> list:
        """Metrics per joint; samples past a marked divergence are NaN and count as
        unsettled, so the figures of a diverged run say so (inf, nan)."""
        t = self.t
        out = []
        end = t[-1]

        def peak(x):
            return float(np.max(x)) if x.size and not np.any(np.isnan(x)) else math.nan
        for j in range(self.n):
            ae = np.abs(e[:, j])
            ss_before = {}
            for label, t0 in self.phases.items():
                if label == "move":
                    continue
                mask = (t >= t0 - self.window) & (t < t0)
                ss_before[label] = peak(ae[mask]) if mask.any() else math.nan
            ss_end = peak(ae[t >= end - self.window])
            settling = {}
            for label, t0 in self.phases.items():
                after = t >= t0
                later = [t1 for t1 in self.phases.values() if t1 > t0]
                stop = min(later) if later else math.inf
                seg = after & (t < stop)
                if not seg.any():
                    continue
                tt, aa = t[seg], ae[seg]
                over = np.flatnonzero(~(aa <= self.band))        # NaN counts as outside
                if over.size == 0:
                    settling[label] = 0.0
                elif over[-1] == aa.size - 1:
                    settling[label] = math.inf          # still outside the band at the phase end
                else:
                    settling[label] = float(tt[over[-1] + 1] - t0)
            ok = ~np.isnan(ae)
            iae = float(np.sum((0.5 * (ae[1:] + ae[:-1]) * np.diff(t))[ok[1:] & ok[:-1]]))
            out.append(JointMetrics(max_abs_e=float(np.max(ae[ok])) if ok.any() else math.nan,
                                    iae=iae if ok.all() else math.inf,
                                    peak_u=float(np.max(np.abs(u[ok, j]))) if ok.any() else
                                    math.nan, ss_before=ss_before, ss_end=ss_end,
                                    settling=settling))
        return out

    def metrics(self, variant: int | None = None) -> list:
        """JointMetrics per joint (of one batch variant, by default the first)."""
        if self.batch:
            v = 0 if variant is None else variant
            return self._joint_metrics(self.e[v], self.u[v])
        return self._joint_metrics(self.e, self.u)

    def metrics_dict(self) -> dict:
        return {"scenario": self.scenario, "controller": self.controller,
                "diverged_at": self.meta.get("diverged_at"),
                "settling_band": self.band, "steady_state_window": self.window,
                "phases": self.phases,
                "joints": {name: m.as_dict() for name, m in zip(self.joint_names, self.metrics())}}

    # ------------------------------------------------------------------ files
    def _columns(self, v=None):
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

        def write(tmp):
            with open(tmp, "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(cols.keys())
                w.writerows(zip(*(np.char.mod("%.12g", c) for c in cols.values())))
        atomic_write(path, write)
        return path

    def save_mat(self, path) -> Path:
        """MATLAB .mat (v5) with t, r, q, qd, u, e (batch arrays keep their variant axis)."""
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
