"""From a log to base parameters: filtering, differentiation, decimation, least squares.

The steps, each the standard one of the identification literature [GP01, SGDV97]:

1. **Positions, zero-phase low-pass.** q is filtered forward and backward
   (scipy.signal.butter of order 4 + filtfilt: no phase lag, amplitude
   1/(1 + (f/f_c)⁸)), then differentiated by the 5-point central difference (error
   O(T⁴): exact for quartics). The cut-off f_c is what makes q'' usable: every harmonic
   of the motion must lie well below it (at f_c/5 the amplitude error is 4e-6) while
   the encoder's quantization and noise, amplified by (2πf)² in q'', are cut above it.
   Default: twice the highest frequency at which the positions' spectrum (Welch) stands
   1000 times above its noise floor (the median level over the upper half of the band),
   clipped to [0.5 Hz, f_s/5]; ``cutoff`` sets it.
2. **Parallel filtering and decimation** [GP01]: the torque and every column of
   Y(q̂, q̂', q̂'') get the same zero-phase low-pass (cut-off 0.8 × the new Nyquist
   frequency) and are kept every D-th sample, D = ⌊f_s / (4 f_c)⌋: τ = Y θ holds sample
   by sample, so it holds for the filtered sequences too, while the torque's content
   above the motion's band (quantization-driven controller action, a zero-order hold's
   steps) is removed and the rows left are close to uncorrelated.
3. A torque the log holds from its sample to the next (a controller's command, twodof
   run's ``u``: ``torque = "held"``) acts, to second order in T, as the mean of two
   consecutive commands at the sample between them; one held from the sample before to
   its own (``torque = "previous"``: twodof simulate's ``u`` of digital controllers) as
   the mean of it and the next; a measured torque (``torque = "sampled"``) is used as
   logged.
4. Rows are dropped where the joint moves slower than ``min_speed`` (its friction is
   sticking or on the Stribeck curve there, which Coulomb + viscous does not model),
   and ``10/f_c`` s at both ends (the filters' start-up: e^-24 of it is left).
5. **Least squares** on the base columns: ordinary, then weighted by each joint's
   residual standard deviation σ_j (Gautier's weighted least squares: the joints'
   torques have different noise levels); the covariance σ̂² (WᵀW)⁻¹ of the weighted
   problem gives each base parameter's standard deviation and its relative value in %.

[GP01] M. Gautier, Ph. Poignet, Extended Kalman filtering and weighted least squares
dynamic identification of robot, Control Engineering Practice 9(12), 1361-1372, 2001.
[SGDV97] see :class:`twodof.sim.references.Fourier`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
import scipy.signal

from .base import BaseParameters, Deficiency, base_parameters, run_deficiency
from .logs import Log
from .regressor import IdentifyError, Regressor

__all__ = ["Options", "Prepared", "Estimate", "prepare", "estimate", "auto_cutoff",
           "HELD_RANGE"]

#: a joint whose position spans less than this (rad or m) over the log is held
HELD_RANGE = 1e-3
#: how a log's torque relates to its samples (module docstring, step 3)
TORQUE = ("held", "previous", "sampled")
#: the fewest used rows per base parameter
ROWS_PER_PARAMETER = 5


@dataclass(frozen=True)
class Options:
    """Choices of the estimation (module docstring)."""

    cutoff: float | None = None      #: Hz, the position filter (None: from the spectrum)
    decimate: int | None = None      #: keep every D-th sample (None: ⌊f_s / (4 f_c)⌋)
    torque: str = "held"             #: "held", "previous" or "sampled" (module docstring)
    min_speed: float = 0.05          #: rad/s (m/s): slower rows are not used
    order: int = 4                   #: Butterworth order of both filters

    def __post_init__(self):
        if self.cutoff is not None and not (math.isfinite(self.cutoff) and self.cutoff > 0):
            raise IdentifyError(f"cutoff must be a frequency > 0 (Hz), got {self.cutoff!r}")
        if self.decimate is not None and not (isinstance(self.decimate, int) and
                                              self.decimate >= 1):
            raise IdentifyError(f"decimate must be a whole number >= 1, got {self.decimate!r}")
        if self.torque not in TORQUE:
            raise IdentifyError(f"torque must be one of {', '.join(TORQUE)}, got "
                                f"{self.torque!r}")
        if not (math.isfinite(self.min_speed) and self.min_speed >= 0):
            raise IdentifyError(f"min speed must be >= 0, got {self.min_speed!r}")


@dataclass(frozen=True, eq=False)
class Prepared:
    """A log made into regression data (decimated samples k, joints j)."""

    t: np.ndarray            #: (K,)
    q: np.ndarray            #: (K, n) filtered
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray          #: (K, n) torque, filtered as the regressor
    Y: np.ndarray            #: (K, n, len θ) the regressor, filtered and decimated
    use: np.ndarray          #: (K, n) rows used
    held: dict               #: joints held over the log -> their mean position
    cutoff: float            #: Hz
    cutoff_source: str
    decimation: int
    T: float                 #: s, the log's sample period


def _spectrum_edge(q, fs):
    """The highest frequency (Hz) at which a position's Welch spectrum is 1000 times
    above its noise floor, over the joints."""
    edge = 0.0
    nper = int(min(q.shape[0], max(256, 2 ** int(math.log2(max(q.shape[0] // 4, 2))))))
    for x in q.T:
        x = scipy.signal.detrend(x)
        if not np.any(x):
            continue
        f, P = scipy.signal.welch(x, fs=fs, nperseg=nper)
        upper = P[f >= fs / 4]
        floor = float(np.median(upper)) if upper.size else 0.0
        above = np.flatnonzero(P > 1e3 * max(floor, 1e-300))
        if above.size:
            edge = max(edge, float(f[above[-1]]))
    return edge


def auto_cutoff(q, T) -> tuple[float, str]:
    """The default position cut-off (Hz) and how it was chosen (module docstring)."""
    fs = 1.0 / T
    edge = _spectrum_edge(q, fs)
    fc = min(max(2.0 * edge, 0.5), fs / 5)
    why = (f"2 × {edge:.3g} Hz, where the positions' spectrum is 1000 × its noise floor"
           if 0.5 < 2 * edge < fs / 5 else
           f"f_s/5 (the spectrum is above its floor up to {edge:.3g} Hz)" if 2 * edge >= fs / 5
           else "0.5 Hz, the lowest")
    return fc, why


def _five_point(x, T):
    """First and second derivatives by 5-point central differences (the two samples at
    each end copy their neighbour's: they are trimmed)."""
    d1 = np.empty_like(x)
    d2 = np.empty_like(x)
    d1[2:-2] = (x[:-4] - 8 * x[1:-3] + 8 * x[3:-1] - x[4:]) / (12 * T)
    d2[2:-2] = (-x[:-4] + 16 * x[1:-3] - 30 * x[2:-2] + 16 * x[3:-1] - x[4:]) / (12 * T * T)
    d1[[0, 1]] = d1[2]
    d1[[-2, -1]] = d1[-3]
    d2[[0, 1]] = d2[2]
    d2[[-2, -1]] = d2[-3]
    return d1, d2


def prepare(log: Log, reg: Regressor, options: Options = Options()) -> Prepared:
    """Filter, differentiate, build the regressor, filter it with the torque, decimate."""
    if tuple(log.joint_names) != tuple(reg.robot.joint_names):
        raise IdentifyError(f"{log.origin}: joints {log.joint_names} are not the robot's "
                            f"{reg.robot.joint_names}")
    T = log.T
    fs = 1.0 / T
    if options.cutoff is not None:
        fc, why = float(options.cutoff), "given"
        if fc >= fs / 2:
            raise IdentifyError(f"cutoff {fc:g} Hz is at or above the log's Nyquist frequency "
                                f"{fs / 2:g} Hz")
    else:
        fc, why = auto_cutoff(log.q, T)
    D = options.decimate or max(1, int(fs / (4 * fc)))
    trim = int(math.ceil(10.0 * fs / fc)) + 2
    N = log.t.size
    if N <= 2 * trim + 4 * D:
        raise IdentifyError(f"{log.origin}: {log.duration:.3g} s of log; the filters at "
                            f"{fc:.3g} Hz need {10 / fc:.3g} s at each end and some between "
                            "(a longer run, or a higher cutoff)")
    span = np.ptp(log.q, axis=0)
    held = {j: float(np.mean(log.q[:, j])) for j in range(reg.n) if span[j] < HELD_RANGE}
    if len(held) == reg.n:
        raise IdentifyError(f"{log.origin}: no joint moves (each spans less than "
                            f"{HELD_RANGE:g} rad or m): a run that excites nothing")
    b, a = scipy.signal.butter(options.order, fc / (fs / 2))
    qf = scipy.signal.filtfilt(b, a, log.q, axis=0)
    qd, qdd = _five_point(qf, T)
    for j, v in held.items():                   # a held joint does not move
        qf[:, j], qd[:, j], qdd[:, j] = v, 0.0, 0.0
    tau = log.tau.copy()
    if options.torque == "held":
        tau[1:] = 0.5 * (tau[1:] + tau[:-1])
    elif options.torque == "previous":
        tau[:-1] = 0.5 * (tau[:-1] + tau[1:])
    Y = reg.matrix(qf, qd, qdd)
    bd, ad = scipy.signal.butter(options.order, 0.8 / D)
    Y = scipy.signal.filtfilt(bd, ad, Y, axis=0)
    tau = scipy.signal.filtfilt(bd, ad, tau, axis=0)
    keep = np.arange(trim, N - trim, D)
    use = np.abs(qd[keep]) >= options.min_speed
    for j in held:
        use[:, j] = False
    return Prepared(t=log.t[keep], q=qf[keep], qd=qd[keep], qdd=qdd[keep], tau=tau[keep],
                    Y=Y[keep], use=use, held=held, cutoff=fc, cutoff_source=why,
                    decimation=D, T=T)


@dataclass(frozen=True, eq=False)
class Estimate:
    """Base parameters estimated from a prepared log."""

    B: BaseParameters
    beta: np.ndarray         #: weighted least squares
    cov: np.ndarray          #: its covariance
    beta_ols: np.ndarray
    sigma: np.ndarray        #: (n,) residual standard deviation per joint (N m), nan if unused
    predicted: np.ndarray    #: (K, n) Y β
    residual: np.ndarray     #: (K, n) measured − predicted, nan where a row is not used
    rows: np.ndarray         #: (n,) rows used per joint
    deficiency: Deficiency
    extra: dict = field(default_factory=dict)

    @property
    def std(self) -> np.ndarray:
        return np.sqrt(np.diag(self.cov))

    @property
    def rel_std(self) -> np.ndarray:
        """Standard deviations in % of the estimates (inf for an estimate of 0)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.beta != 0, 100 * self.std / np.abs(self.beta), np.inf)


def _rows(prep: Prepared, B: BaseParameters):
    W = B.columns(prep.Y)                         # (K, n, b)
    sel = prep.use
    return W[sel], prep.tau[sel], np.nonzero(sel)[1]


def unresolved_text(B: BaseParameters, d: Deficiency, reg: Regressor) -> str:
    """One line naming what a rank-deficient run leaves unresolved, and what to do."""
    names = B.names
    parts, joints = [], set()
    for dep, terms in d.combos[:3]:
        involved = [names[dep]] + [names[i] for _, i in terms]
        if terms:
            comb = "; ".join(f"{names[i]} + {c:.4g}·({names[dep]})" for c, i in terms[:3])
            parts.append(f"{' and '.join(involved[:3])} are identified only as {comb}")
        else:
            parts.append(f"{names[dep]} is not excited at all")
        for k in [dep] + [i for _, i in terms]:
            th = B.base[k]
            if th < reg.n_inertial:
                joints.add(reg.link[th])
            else:
                joints.add((th - reg.n_inertial) // 3 + 1)
    which = ", ".join(reg.robot.joint_names[j - 1] for j in sorted(joints)) or "every joint"
    more = f" (and {len(d.combos) - 3} more)" if len(d.combos) > 3 else ""
    return (f"from this run, {'; '.join(parts)}{more}: excite {which} faster and over a "
            "wider range")


def estimate(prep: Prepared, reg: Regressor, B: BaseParameters | None = None) -> Estimate:
    """Weighted least squares of the base parameters (module docstring); a run whose
    regressor leaves combinations unresolved is an IdentifyError naming them."""
    if B is None:
        B = base_parameters(reg, held=prep.held)
    W, y, joint = _rows(prep, B)
    n = reg.n
    rows = np.bincount(joint, minlength=n)
    if W.shape[0] < ROWS_PER_PARAMETER * B.b:
        slow = [reg.robot.joint_names[j] for j in range(n) if j not in prep.held and
                rows[j] == 0]
        raise IdentifyError(f"{W.shape[0]} usable samples for {B.b} base parameters"
                            + (f" (joints {', '.join(slow)} never move faster than the minimum "
                               "speed)" if slow else "") + ": a longer or faster run")
    d = run_deficiency(W)
    if d.rank < B.b:
        raise IdentifyError(unresolved_text(B, d, reg))
    beta0 = np.linalg.lstsq(W, y, rcond=None)[0]
    e0 = y - W @ beta0
    R = W.shape[0]
    sigma = np.full(n, np.nan)
    for j in range(n):
        m = joint == j
        if m.any():
            dof = max(m.sum() - B.b * m.sum() / R, 1.0)
            sigma[j] = math.sqrt(float(e0[m] @ e0[m]) / dof)
    floor = 1e-12 * max(float(np.abs(y).max()), 1e-300)
    w = 1.0 / np.maximum(sigma[joint], floor)
    Ww, yw = W * w[:, None], y * w
    Q, Rr = scipy.linalg.qr(Ww, mode="economic")
    beta = scipy.linalg.solve_triangular(Rr, Q.T @ yw)
    ew = yw - Ww @ beta
    s2 = float(ew @ ew) / max(R - B.b, 1)
    Rinv = scipy.linalg.solve_triangular(Rr, np.eye(B.b))
    cov = s2 * (Rinv @ Rinv.T)
    K, _ = prep.tau.shape
    pred = np.einsum("knb,b->kn", B.columns(prep.Y), beta)
    resid = np.where(prep.use, prep.tau - pred, np.nan)
    return Estimate(B=B, beta=beta, cov=cov, beta_ols=beta0, sigma=sigma, predicted=pred,
                    residual=resid, rows=rows, deficiency=d)
