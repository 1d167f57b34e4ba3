"""The fixed-rate control loop of appendix C (Main3.Mod's ``Controller``).

Every period T: wait for the absolute deadline t0 + k T (sleep, then spin
the last 0.3 ms: never ``sleep(T)``, which drifts), read the joint states,
apply the changes requested since the last cycle (controller switches with a
bumpless reset, new polynomials or gains — each applied whole, between two
samples), compute the set-point, step one controller per joint, write the
torques, log. A cycle whose work ends after the next deadline is a missed
deadline; late cycles are not skipped (every sample is computed, the plant of
a simulated robot advances once per cycle), they run at once until the loop
is back on time.

The log (t, set-point, position, speed, u, active controller, cycle time) is
preallocated and written as CSV and .mat when the loop ends — also on an
error or Ctrl-C, with the cycles done so far.
"""

from __future__ import annotations

import collections
import csv
import gc
import math
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import scipy.io

from .._io import atomic_write
from ..errors import TwoDOFError

__all__ = ["ControlLoop", "LoopReport", "LoopError", "controller_codes"]

def controller_codes() -> dict:
    """Codes of the active controller in the log: 0 none, then each kind's own."""
    from ..control import kinds
    return {"none": 0, **{k: kinds.get(k).code for k in kinds.names()}}


def _code(c) -> int:
    return 0 if c is None else controller_codes().get(getattr(c, "kind", "none"), 0)


class LoopError(TwoDOFError, ValueError):
    """A bad loop set-up or request."""


@dataclass(frozen=True)
class LoopReport:
    """What a run did: cycles, missed deadlines, cycle-time and wake-up statistics (s)."""

    cycles: int
    missed: int
    period: float
    cycle_time: dict        #: percentiles of the work per cycle
    lateness: dict          #: percentiles of wake-up time after the deadline
    log_files: tuple = ()
    interrupted: bool = False
    changes_applied: int = 0
    extra: dict = field(default_factory=dict)

    @property
    def miss_fraction(self) -> float:
        return self.missed / self.cycles if self.cycles else 0.0


def _percentiles(x) -> dict:
    x = np.asarray(x)
    if x.size == 0:
        return {}
    return {f"p{p:g}": float(np.percentile(x, p)) for p in (50, 90, 99, 99.9)} | {
        "max": float(x.max()), "mean": float(x.mean())}


class ControlLoop:
    """One digital controller per joint over a hardware interface at a fixed rate.

    Parameters
    ----------
    hardware : HardwareInterface
    controllers : list
        Per joint a digital controller with ``step(r, y, r_dot, y_dot)`` and
        ``reset(y0, r0, u0)`` (Digital2DOF, DigitalPD, DigitalPID), or None
        for a joint left without command (torque 0).
    rate : float
        Hz; the controllers' period must be 1/rate.
    setpoint : Reference or callable
        A Reference (r, r' precomputed for the whole run) or a callable
        t -> (r, r') evaluated every cycle.
    ramp : sequence of RampFilter or None
        Per-joint set-point rate limiters (appendix C).
    log : path, optional
        Writes ``<log>.csv`` and ``<log>.mat``.
    """

    def __init__(self, hardware, controllers, rate: float, setpoint, ramp=None, log=None,
                 names=None):
        if not (isinstance(rate, (int, float)) and math.isfinite(rate) and rate > 0):
            raise LoopError(f"rate must be a positive number (Hz), got {rate!r}")
        self.hw = hardware
        self.n = len(hardware.joint_names)
        if len(controllers) != self.n:
            raise LoopError(f"{self.n} joints, got {len(controllers)} controllers")
        self.T = 1.0 / rate
        for j, c in enumerate(controllers):
            if c is not None and abs(c.T - self.T) > 1e-12 * self.T:
                raise LoopError(f"joint {j + 1}: controller period {c.T} s does not match the "
                                f"loop period {self.T} s")
        self.controllers = list(controllers)
        self.setpoint = setpoint
        self.ramp = list(ramp) if ramp is not None else None
        self.log = None if log is None else Path(log)
        self._pending = collections.deque()
        self._u = np.zeros(self.n)
        self.names = names
        self.t = 0.0            #: loop time of the next cycle (s); run() continues from it
        self.last_log = None    #: the in-memory log of the last run

    # ------------------------------------------------------------------ requests
    def request_switch(self, joint: int, controller, bumpless: bool = True):
        """Replace joint `joint`'s controller at the next cycle (thread-safe). With
        `bumpless`, the new one is reset from the current position, set-point and torque."""
        if not 0 <= joint < self.n:
            raise LoopError(f"joint {joint} out of range 0..{self.n - 1}")
        if controller is not None and abs(controller.T - self.T) > 1e-12 * self.T:
            raise LoopError(f"controller period {controller.T} s does not match {self.T} s")
        self._pending.append(("switch", joint, controller, bumpless))

    def request_coefficients(self, joint: int, coefficients):
        """New polynomials (or gains, as Coefficients) for joint `joint` at the next cycle."""
        if not 0 <= joint < self.n:
            raise LoopError(f"joint {joint} out of range 0..{self.n - 1}")
        self._pending.append(("coefficients", joint, coefficients, None))

    # ------------------------------------------------------------------ run
    def run(self, duration: float, realtime: bool = True, start_delay: float = 0.02) -> LoopReport:
        """Run for `duration` s of loop time, continuing from the loop time where the
        previous run stopped. With `realtime`, cycles wait for their deadlines; without,
        they run back to back (for tests and batch work)."""
        if not (math.isfinite(duration) and duration > 0):
            raise LoopError(f"duration must be > 0 (s), got {duration!r}")
        N = int(round(duration / self.T))
        n, T = self.n, self.T
        k0 = int(round(self.t / T))
        t_loop = (k0 + np.arange(N)) * T
        pre = None
        if hasattr(self.setpoint, "evaluate"):
            r_all, rd_all, _ = self.setpoint.evaluate(t_loop)
            pre = (r_all, rd_all)
        log = {"t": t_loop, "r": np.full((N, n), np.nan), "q": np.full((N, n), np.nan),
               "qd": np.full((N, n), np.nan), "u": np.full((N, n), np.nan),
               "controller": np.zeros((N, n), dtype=np.int8)}
        cyc = np.zeros(N)
        late = np.zeros(N)
        missed = 0
        applied = 0
        done = 0
        interrupted = False
        codes = [_code(c) for c in self.controllers]
        spin = 3e-4
        gc_was = gc.isenabled()
        gc.disable()      # no collector pauses inside the loop
        try:
            t0 = time.perf_counter() + start_delay
            ctrls = self.controllers
            u = self._u
            for k in range(N):
                deadline = t0 + k * T
                if realtime:
                    while True:
                        rem = deadline - time.perf_counter()
                        if rem <= 0:
                            break
                        if rem > spin:
                            time.sleep(rem - spin)
                wake = time.perf_counter()
                st = self.hw.read_state()
                q, qd = st.position, st.velocity
                if pre is not None:
                    r, rd = pre[0][k], pre[1][k]
                else:
                    r, rd = (np.asarray(a, float) for a in self.setpoint(t_loop[k]))
                if self.ramp is not None:
                    r = np.array([f(x) for f, x in zip(self.ramp, r)])
                # what was requested before this cycle began (a flood of requests from
                # another thread cannot starve the loop)
                for _ in range(len(self._pending)):
                    what, j, obj, bumpless = self._pending.popleft()
                    if what == "switch":
                        if obj is not None and bumpless:
                            obj.reset(float(q[j]), float(r[j]), float(u[j]))
                        ctrls[j] = obj
                        codes[j] = _code(obj)
                    else:
                        ctrls[j].set_coefficients(obj)
                    applied += 1
                for j in range(n):
                    c = ctrls[j]
                    u[j] = 0.0 if c is None else c.step(float(r[j]), float(q[j]), float(rd[j]),
                                                         float(qd[j]))
                self.hw.write_command(u)
                log["r"][k], log["q"][k], log["qd"][k], log["u"][k] = r, q, qd, u
                log["controller"][k] = codes
                end = time.perf_counter()
                cyc[k] = end - wake
                late[k] = wake - deadline if realtime else 0.0
                if realtime and end > deadline + T:
                    missed += 1
                done = k + 1
        except KeyboardInterrupt:
            interrupted = True
        finally:
            if gc_was:
                gc.enable()
            self.t = float((k0 + done) * T)
            self.last_log = {k: v[:done] for k, v in log.items()}
            files = self._write_log(log, done) if self.log is not None else ()
        return LoopReport(cycles=done, missed=missed, period=T, cycle_time=_percentiles(cyc[:done]),
                          lateness=_percentiles(late[:done]), log_files=files,
                          interrupted=interrupted, changes_applied=applied)

    # ------------------------------------------------------------------ log
    def _write_log(self, log, done) -> tuple:
        names = list(self.names or self.hw.joint_names)
        data = {k: v[:done] for k, v in log.items()}
        base = self.log.with_suffix("") if self.log.suffix in (".csv", ".mat") else self.log
        base.parent.mkdir(parents=True, exist_ok=True)
        mat, csvp = base.with_suffix(".mat"), base.with_suffix(".csv")

        atomic_write(mat, lambda tmp: scipy.io.savemat(
            tmp, {**data, "joint_names": np.array(names, dtype=object), "T": self.T,
                  "controller_codes": np.array(list(controller_codes()), dtype=object)},
            do_compression=True, appendmat=False))

        def write_csv(tmp):
            with open(tmp, "w", newline="") as f:
                w = csv.writer(f)
                w.writerow(["t"] + [f"{a}_{nm}" for a in ("r", "q", "qd", "u", "controller")
                                    for nm in names])
                for i in range(done):
                    w.writerow([f"{data['t'][i]:.9g}"] + [f"{v:.12g}" for a in ("r", "q", "qd", "u")
                                                          for v in data[a][i]]
                               + [int(v) for v in data["controller"][i]])
        atomic_write(csvp, write_csv)
        return (str(csvp), str(mat))
