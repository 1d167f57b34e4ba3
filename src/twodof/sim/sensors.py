"""Sensor and actuator effects of a sampled (digital) control loop.

At every controller sample k (period T):

- the measured position is the encoder's: y_k = Δ round(q_k / Δ) with the resolution Δ
  (rad or m per count; for a revolute joint also as ``counts`` per revolution,
  Δ = 2π / counts), plus Gaussian noise of standard deviation σ (rad or m, seeded);
- the measured speed, where a controller uses one, is the backward difference
  (y_k − y_{k−1}) / T of those measurements (0 at the first sample);
- the torque computed from sample k reaches the joint d samples later (computation and
  transport delay, a whole number of samples; the first d samples hold the first
  command);
- the applied torque changes by at most r T per sample (rate limit r, N m/s), after the
  delay, on top of the torque limit.

The engine applies them in its sampled-controller path; the simulated hardware of
`twodof run` (runtime/hardware.py) applies the same ones to what it reports and
receives, and the two agree (tests/test_sim_sensors.py), except that they draw the
noise from different generators (see `seed`).

A scenario's ``[sensors]`` table (only with digital controllers, ``[simulation]
sample_time``) gives the fields of :class:`Sensors` by name, each per-joint one a number
for every joint or one per joint, and an optional ``source`` string; there a
``rate_limit`` of 0 means no limit on that joint. In Python,
``sensors=Sensors(...)`` of :func:`twodof.sim.engine.simulate_system` and of
:class:`twodof.runtime.hardware.SimulatedRobot`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..errors import TwoDOFError

__all__ = ["Sensors", "SensorError"]


class SensorError(TwoDOFError, ValueError):
    """Sensor or actuator parameters that make no sense."""


@dataclass(frozen=True, eq=False)
class Sensors:
    """Per joint: `resolution` (rad or m per count, > 0) or `counts` per revolution
    (revolute joints only, > 0), neither for an exact measurement; `noise` (standard
    deviation, rad or m), `rate_limit` (N m/s, inf = none); for the loop: `delay` (whole
    samples) and `seed` (of the noise).

    The values are checked when the engine or the simulated hardware takes them
    (:meth:`rows`), not here: a :class:`SensorError`, which the engine reports as a
    :class:`twodof.sim.engine.SimulationError`, the simulated hardware as a
    :class:`twodof.runtime.hardware.HardwareError` and a scenario file as a
    :class:`twodof.sim.scenario_spec.ScenarioError`.

    Attributes
    ----------
    resolution : float or array_like or None
        Δ per joint, rad or m per count (finite, > 0). None (default): no quantization,
        unless `counts` is given.
    counts : float or array_like or None
        Counts per revolution per joint (whole numbers > 0; revolute joints only):
        Δ = 2π / counts rad. Not together with `resolution`. Default None.
    noise : float or array_like
        σ of the Gaussian measurement noise per joint, rad or m (finite, ≥ 0; 0, the
        default: none).
    rate_limit : float or array_like
        r per joint, N m/s (N/s for a prismatic joint), > 0; inf (the default): none.
    delay : int
        d, whole samples of computation and transport delay, 0..1000. Default 0.
    seed : int
        Seed of the noise, 0..2^31 − 1. Default 0. The same seed gives the same noise
        run after run, but the engine (numba's generator, seeded from it, the variant's
        index and the first step of each stretch it integrates in one call) and the
        simulated hardware (numpy's ``default_rng(seed)``) draw different sequences.
    """

    resolution: object = None
    counts: object = None
    noise: object = 0.0
    rate_limit: object = math.inf
    delay: int = 0
    seed: int = 0

    def rows(self, n: int, joint_types) -> np.ndarray:
        """(n, 3) rows (resolution, noise, rate limit), checked.

        Parameters
        ----------
        n : int
            Joints.
        joint_types : sequence of str
            Per joint ``"R"`` (revolute) or ``"P"`` (prismatic): `counts` is for
            revolute joints only.

        Returns
        -------
        ndarray, shape (n, 3)
            Per joint Δ (rad or m per count; 0: exact), σ (rad or m) and r (N m/s or N/s;
            inf: none). C-contiguous.

        Raises
        ------
        SensorError
            Both `resolution` and `counts`; a per-joint field that is neither one value
            nor n; a value negative or NaN; a resolution not finite or 0; counts that are
            not whole numbers > 0 or given for a prismatic joint; a noise not finite; a
            rate limit of 0; a delay that is not an integer in 0..1000 or a seed not one
            in 0..2^31 − 1.
        """
        def per_joint(name, v):
            try:
                a = np.broadcast_to(np.asarray(v, float), (n,)).copy()
            except ValueError:
                raise SensorError(f"sensors {name}: needs one value per joint ({n}), got "
                                  f"shape {np.shape(v)}") from None
            if np.any(np.isnan(a)) or np.any(a < 0):
                raise SensorError(f"sensors {name} must be >= 0, got {v!r}")
            return a
        if self.resolution is not None and self.counts is not None:
            raise SensorError("sensors: give resolution or counts, not both")
        res = np.zeros(n)
        if self.resolution is not None:
            res = per_joint("resolution", self.resolution)
            if not np.all(np.isfinite(res)) or np.any(res <= 0):
                raise SensorError(f"sensors resolution must be > 0 (rad or m per count; leave "
                                  f"it out for an exact measurement), got {self.resolution!r}")
        if self.counts is not None:
            c = per_joint("counts", self.counts)
            for j, (cj, jt) in enumerate(zip(c, joint_types)):
                if jt != "R":
                    raise SensorError(f"sensors counts: joint {j + 1} is prismatic: give "
                                      "resolution (m per count) instead")
                if cj <= 0 or cj != int(cj) or not np.isfinite(cj):
                    raise SensorError(f"sensors counts must be whole numbers > 0, got {cj!r}")
                res[j] = 2.0 * math.pi / cj
        noise = per_joint("noise", self.noise)
        if not np.all(np.isfinite(noise)):
            raise SensorError(f"sensors noise must be finite, got {self.noise!r}")
        rate = per_joint("rate_limit", self.rate_limit)
        if np.any(rate == 0):
            raise SensorError("sensors rate_limit must be > 0 (inf for none)")
        d = self.delay
        if isinstance(d, bool) or not isinstance(d, (int, np.integer)) or not 0 <= d <= 1000:
            raise SensorError(f"sensors delay must be a whole number of samples in 0..1000, "
                              f"got {d!r}")
        s = self.seed
        if isinstance(s, bool) or not isinstance(s, (int, np.integer)) or not 0 <= s < 2**31:
            raise SensorError(f"sensors seed must be an integer in 0..2^31-1, got {s!r}")
        return np.ascontiguousarray(np.column_stack([res, noise, rate]))


def exact(n: int) -> np.ndarray:
    """Rows of ideal sensors and actuators (the engine's default).

    Parameters
    ----------
    n : int
        Joints.

    Returns
    -------
    ndarray, shape (n, 3)
        Resolution 0 (exact), noise 0 and an infinite rate limit per joint.
    """
    out = np.zeros((n, 3))
    out[:, 2] = math.inf
    return out
