"""From a log to base parameters: filtering, differentiation, decimation, least squares.

The steps, each the standard one of the identification literature [GP01, SGDV97]:

1. Positions, zero-phase low-pass. q is filtered forward and backward
   (scipy.signal.butter of order 4 + filtfilt: no phase lag, amplitude
   1/(1 + (f/f_c)⁸)), then differentiated by the 5-point central difference (error
   O(T⁴): exact for quartics). The cut-off f_c is what makes q'' usable: every harmonic
   of the motion must lie well below it (at f_c/5 the amplitude error is 4e-6) while
   the encoder's quantization and noise, amplified by (2πf)² in q'', are cut above it.
   Default: 8 times the top of the motion's band, the highest frequency at which the
   positions' spectrum (Welch, Blackman-Harris window) is within 60 dB of its peak,
   clipped to [0.5 Hz, f_s/5] (the filter's amplitude error at the band's top is then
   (1/8)⁸ = 6e-8, and the noise above 8 times the motion's band, which q'' would amplify
   by (2πf)², is cut); ``cutoff`` sets it.
2. Parallel filtering and decimation [GP01]: the torque and every column of
   Y(q̂, q̂', q̂'') get the same zero-phase low-pass at f_d = f_c / 2 and are kept every
   D-th sample, D = ⌊0.4 f_s / f_d⌋ (f_d at 0.8 of the new Nyquist frequency): τ = Y θ
   holds sample by sample, so it holds for the filtered sequences too. f_d lies below
   f_c so that what the position filter took from q'' (the closed loop's fast
   transients, a zero-order hold's steps) is taken from the torque too, while below f_d
   q̂ is q to (f_d/f_c)⁸; the rows left are close to uncorrelated.
3. A torque the log holds from its sample to the next (a controller's command, twodof
   run's ``u``: ``torque = "held"``) acts, to second order in T, as the mean of two
   consecutive commands at the sample between them; one held from the sample before to
   its own (``torque = "previous"``: twodof simulate's ``u`` of digital controllers) as
   the mean of it and the next; a measured torque (``torque = "sampled"``) is used as
   logged.
4. A joint's equation is weighted (both sides, before the parallel filter, so that it
   still holds exactly) by 0 where the joint moves slower than ``min_speed`` — its
   friction sticks or follows the Stribeck curve there, which Coulomb + viscous does
   not model — rising as a Hann ramp to 1 over 3/f_c s plus D samples: the position
   filter spreads a stop's kink over q̂'' for that long, and a ramp, unlike a cut,
   does not mix the torque's fast content down into the parallel filter's band. A
   decimated row is used where the filtered weight is above 1/2; ``20/f_c`` s at both
   ends are not used (both filters' start-up: e^-24 of it is left).
5. Least squares on the base columns: ordinary, then weighted by each joint's
   residual standard deviation σ_j (Gautier's weighted least squares: the joints'
   torques have different noise levels). The covariance is the sandwich
   (WᵀW)⁻¹ Ω (WᵀW)⁻¹ with Ω Newey and West's long-run covariance of the scores
   [NW87], not σ̂² (WᵀW)⁻¹: the residual is not white (the encoder noise reaches it
   through q'', whose spectrum rises as f⁴ up to f_d, far from the low frequencies the
   regressor lives at), and the white-noise formula gave standard deviations 2 to 5
   times the scatter of the estimates over seeded runs; prewhitened [AM92], the
   standard deviations are 1 to 1.7 times that scatter (tests/test_identify_coverage.py).
   It gives each base parameter's standard deviation and its relative value in %.

[GP01] M. Gautier, Ph. Poignet, Extended Kalman filtering and weighted least squares
dynamic identification of robot, Control Engineering Practice 9(12), 1361-1372, 2001.
[SGDV97] see :class:`twodof.sim.references.Fourier`.
[NW87] W. K. Newey, K. D. West, A simple, positive semi-definite, heteroskedasticity and
autocorrelation consistent covariance matrix, Econometrica 55(3), 703-708, 1987.
[NW94] W. K. Newey, K. D. West, Automatic lag selection in covariance matrix estimation,
Rev. Econ. Stud. 61(4), 631-653, 1994.
[AM92] D. W. K. Andrews, J. C. Monahan, An improved heteroskedasticity and
autocorrelation consistent covariance matrix estimator, Econometrica 60(4), 953-966,
1992.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.linalg
import scipy.ndimage
import scipy.signal

from .base import BaseParameters, Deficiency, base_parameters, run_deficiency
from .logs import Log
from .regressor import IdentifyError, Regressor

__all__ = ["Options", "Prepared", "Estimate", "prepare", "estimate", "auto_cutoff",
           "HELD_RANGE"]

#: the default cut-off is this many times the top of the positions' spectrum: the
#: filter's amplitude error there is (1/8)^8 = 6e-8
BAND_FACTOR = 8.0
#: a slow sample's equation weight ramps back to 1 over this many 1/f_c s (plus D
#: samples): what the position filter makes of a stop (a kink in q, a jump in q'')
#: decays as exp(-2.4 f_c t), to 0.07 % by 3/f_c
RAMP_FC = 3.0
#: a joint whose position spans less than this (rad or m) over the log is held
HELD_RANGE = 1e-3
#: how a log's torque relates to its samples (module docstring, step 3)
TORQUE = ("held", "previous", "sampled")
#: the fewest used rows per base parameter
ROWS_PER_PARAMETER = 5


@dataclass(frozen=True)
class Options:
    """Choices of the estimation (module docstring).

    Attributes
    ----------
    cutoff : float, optional
        The position filter's cut-off f_c, Hz, below the log's Nyquist frequency; None:
        from the positions' spectrum (:func:`auto_cutoff`).
    decimate : int, optional
        Keep every D-th sample, D >= 1; None: D = ⌊0.4 f_s / f_d⌋ = ⌊0.8 f_s / f_c⌋ (step
        2 of the module docstring).
    torque : str
        How the log's torque relates to its samples: ``"held"``, ``"previous"`` or
        ``"sampled"`` (step 3).
    min_speed : float
        rad/s (m/s): a joint's rows where it moves slower are not used (step 4).
    order : int
        Butterworth order of both filters.

    Raises
    ------
    IdentifyError
        A cut-off that is not a finite number > 0, a decimation that is not a whole
        number >= 1, an unknown torque choice, or a minimum speed that is not a finite
        number >= 0.
    """

    cutoff: float | None = None      #: Hz, the position filter (None: from the spectrum)
    decimate: int | None = None      #: keep every D-th sample (None: ⌊0.8 f_s / f_c⌋)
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
    """A log made into regression data (decimated samples k, joints j).

    Made by :func:`prepare`; K is the number of decimated samples kept.

    Attributes
    ----------
    t : ndarray, shape (K,)
        The kept samples' times, s.
    q : ndarray, shape (K, n)
        Positions after the zero-phase low-pass, rad (m).
    qd : ndarray, shape (K, n)
        Speeds differentiated from them, rad/s (m/s).
    qdd : ndarray, shape (K, n)
        Accelerations, rad/s² (m/s²).
    tau : ndarray, shape (K, n)
        The torque, N m (N): corrected for how it was held, weighted and filtered as the
        regressor.
    Y : ndarray, shape (K, n, len θ)
        The regressor at (q, q', q''), weighted, filtered and decimated with the torque.
    use : ndarray of bool, shape (K, n)
        The rows used: where the filtered weight is above 1/2.
    held : dict
        0-based joints that do not move over the log (a span under ``HELD_RANGE``) ->
        their mean position, rad (m).
    cutoff : float
        The position filter's cut-off f_c, Hz.
    cutoff_source : str
        How it was chosen (``"given"``, or :func:`auto_cutoff`'s reason).
    decimation : int
        D: every D-th sample of the log is kept.
    T : float
        The log's sample period, s.
    raw : tuple
        (the torque before the parallel filter, the weights (N, n), the filter's (b, a),
        the indices of the kept samples): what :meth:`with_torque_order` filters again.
    """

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
    raw: tuple = ()          #: (torque before the parallel filter, weights, filter, kept rows)

    def with_torque_order(self, order) -> "Prepared":
        """The same log with joint j's equation taking the torque column order[j] (to test
        whether a log's torque columns are in another order than its positions).

        Parameters
        ----------
        order : sequence of int
            A permutation of the joints 0..n-1.

        Returns
        -------
        Prepared
            A copy whose ``tau`` is the permuted torque, weighted and filtered as before;
            every other field as this one's.
        """
        tau, w, (bd, ad), keep = self.raw
        new = scipy.signal.filtfilt(bd, ad, tau[:, list(order)] * w, axis=0)[keep]
        return replace(self, tau=new)


def _band_edge(q, fs):
    """The highest frequency (Hz) at which a position's spectrum (Welch, Blackman-Harris
    window: sidelobes at -92 dB) is above 1e-6 of its peak (-60 dB), over the joints."""
    edge = 0.0
    nper = int(min(q.shape[0], 2 ** int(math.log2(max(q.shape[0] // 2, 16)))))
    for x in q.T:
        x = scipy.signal.detrend(x)
        if not np.any(x):
            continue
        f, P = scipy.signal.welch(x, fs=fs, window="blackmanharris", nperseg=nper)
        above = np.flatnonzero(P > 1e-6 * P.max())
        if above.size:
            edge = max(edge, float(f[above[-1]]))
    return edge


def auto_cutoff(q, T) -> tuple[float, str]:
    """The default position cut-off (Hz) and how it was chosen (module docstring).

    Parameters
    ----------
    q : ndarray, shape (N, n)
        Logged positions, rad (m).
    T : float
        Their sample period, s.

    Returns
    -------
    fc : float
        ``BAND_FACTOR`` (8) times the top of the positions' spectrum (Welch,
        Blackman-Harris; the highest frequency within 60 dB of the peak), clipped to
        [0.5 Hz, f_s/5].
    why : str
        Which of the three it is, for the page.
    """
    fs = 1.0 / T
    edge = _band_edge(q, fs)
    fc = min(max(BAND_FACTOR * edge, 0.5), fs / 5)
    why = (f"{BAND_FACTOR:g} × {edge:.3g} Hz, the top of the positions' spectrum (-60 dB)"
           if 0.5 < BAND_FACTOR * edge < fs / 5 else
           f"f_s/5 (the positions' spectrum reaches {edge:.3g} Hz)"
           if BAND_FACTOR * edge >= fs / 5 else "0.5 Hz, the lowest")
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
    """Filter, differentiate, build the regressor, filter it with the torque, decimate.

    Steps 1 to 4 of the module docstring.

    Parameters
    ----------
    log : Log
        The checked log (:func:`twodof.identify.logs.read_log`).
    reg : Regressor
        The robot's regressor; its joints must be the log's.
    options : Options
        The cut-off, decimation, torque timing, minimum speed and filter order.

    Returns
    -------
    Prepared

    Raises
    ------
    IdentifyError
        The log's joints are not the robot's; a given cut-off at or above the log's
        Nyquist frequency; a log too short for the filters' start-up at both ends
        (20/f_c s each); or no joint that moves (each spans less than ``HELD_RANGE``).

    References
    ----------
    Gautier and Poignet (2001), the parallel filtering and decimation.
    """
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
    fd = 0.5 * fc
    D = options.decimate or max(1, int(0.4 * fs / fd))
    if fd >= 0.8 * fs / (2 * D):
        fd = 0.8 * fs / (2 * D)
    trim = int(math.ceil(20.0 * fs / fc)) + 2
    N = log.t.size
    if N <= 2 * trim + 4 * D:
        raise IdentifyError(f"{log.origin}: {log.duration:.3g} s of log; the filters at "
                            f"{fc:.3g} Hz need {trim / fs:.3g} s at each end and some between "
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
    # samples where a joint is slow are taken out of its equation before the parallel
    # filter (both sides times 0: the equation still holds exactly there), so that their
    # mismatch is not spread over the neighbours
    # the weight of each joint's equation: 0 at slow samples and rising as a Hann ramp
    # over 3/f_c s + D samples (both sides multiplied: the equation still holds exactly)
    fast = np.abs(qd) >= options.min_speed
    for j in held:
        fast[:, j] = False
    ramp = int(math.ceil(RAMP_FC * fs / fc)) + D
    w = np.empty((N, reg.n))
    for j in range(reg.n):
        d = scipy.ndimage.distance_transform_edt(fast[:, j]) if not fast[:, j].all() else \
            np.full(N, float(ramp))
        w[:, j] = 0.5 - 0.5 * np.cos(np.pi * np.minimum(d, ramp) / ramp)
    bd, ad = scipy.signal.butter(options.order, fd / (fs / 2))
    Y = scipy.signal.filtfilt(bd, ad, Y * w[:, :, None], axis=0)
    tau_raw = tau
    tau = scipy.signal.filtfilt(bd, ad, tau * w, axis=0)
    share = scipy.signal.filtfilt(bd, ad, w, axis=0)
    keep = np.arange(trim, N - trim, D)
    use = share[keep] > 0.5
    return Prepared(t=log.t[keep], q=qf[keep], qd=qd[keep], qdd=qdd[keep], tau=tau[keep],
                    Y=Y[keep], use=use, held=held, cutoff=fc, cutoff_source=why,
                    decimation=D, T=T, raw=(tau_raw, w, (bd, ad), keep))


@dataclass(frozen=True, eq=False)
class Estimate:
    """Base parameters estimated from a prepared log.

    Attributes
    ----------
    B : BaseParameters
        The base parameters estimated.
    beta : ndarray, shape (b,)
        The weighted least-squares estimate β̂ (units of each combination: kg, kg m,
        kg m², N m s/rad, N m).
    cov : ndarray, shape (b, b)
        Its covariance: the sandwich with Newey and West's prewhitened long-run
        covariance (step 5).
    beta_ols : ndarray, shape (b,)
        The ordinary least-squares estimate the weights come from.
    sigma : ndarray, shape (n,)
        Per joint, the standard deviation of the ordinary least-squares residual, N m
        (N); nan for a joint with no row used.
    predicted : ndarray, shape (K, n)
        Y β̂ on every decimated sample, N m (N).
    residual : ndarray, shape (K, n)
        Measured − predicted torque, N m (N); nan where a row is not used.
    rows : ndarray of int, shape (n,)
        The rows used per joint.
    deficiency : Deficiency
        The run's rank and condition number (:func:`twodof.identify.base.run_deficiency`).
    extra : dict
        Room for more results; :func:`estimate` leaves it empty.
    """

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
        """The estimates' standard deviations, the square roots of ``cov``'s diagonal."""
        return np.sqrt(np.diag(self.cov))

    @property
    def rel_std(self) -> np.ndarray:
        """Standard deviations in % of the estimates (inf for an estimate of 0)."""
        with np.errstate(divide="ignore", invalid="ignore"):
            return np.where(self.beta != 0, 100 * self.std / np.abs(self.beta), np.inf)


def _rows(prep: Prepared, B: BaseParameters):
    W = B.columns(prep.Y)                         # (K, n, b)
    sel = prep.use
    k, j = np.nonzero(sel)
    return W[sel], prep.tau[sel], j, k


def hac_lags(K: int) -> int:
    """Newey and West's lag count for K samples, ⌊4 (K/100)^(2/9)⌋ [NW94].

    Parameters
    ----------
    K : int
        Samples (the decimated log's).

    Returns
    -------
    int

    References
    ----------
    Newey and West (1994), automatic lag selection.
    """
    return int(4 * (K / 100.0) ** (2.0 / 9.0))


def _long_run(scores, sample, K):
    """The long-run covariance of the per-sample scores s_k = Σ_(rows of sample k) x e that
    the sandwich estimator puts between (WᵀW)⁻¹ and (WᵀW)⁻¹: Newey and West's
    Σ_l w_l Σ_k u_k u_{k+l}ᵀ (l = −L..L, Bartlett weights 1 − |l|/(L+1)) [NW87] of the
    scores prewhitened by a diagonal AR(1), recoloured by (1 − a)⁻¹ [AM92]."""
    b = scores.shape[1]
    S = np.zeros((K, b))
    np.add.at(S, sample, scores)
    # prewhitened [AM92] by each score component's AR(1): the residual's spectrum is
    # far from flat, and Bartlett's few lags alone overstate it at low frequency
    a = np.sum(S[1:] * S[:-1], axis=0) / np.maximum(np.sum(S[:-1] ** 2, axis=0), 1e-300)
    a = np.clip(a, -0.97, 0.97)
    U = S[1:] - a * S[:-1]
    out = U.T @ U
    L = hac_lags(K)
    for lag in range(1, L + 1):
        G = U[lag:].T @ U[:-lag]
        out += (1.0 - lag / (L + 1.0)) * (G + G.T)
    d = 1.0 / (1.0 - a)
    return out * np.outer(d, d) * K / (K - 1)


def unresolved_text(B: BaseParameters, d: Deficiency, reg: Regressor) -> str:
    """One line naming what a rank-deficient run leaves unresolved, and what to do.

    Parameters
    ----------
    B : BaseParameters
        The base parameters (their names).
    d : Deficiency
        What the run leaves unresolved (:func:`twodof.identify.base.run_deficiency`).
    reg : Regressor
        The regressor (its joints, to name those to excite).

    Returns
    -------
    str
        The first three unresolved combinations (and how many more), and the joints
        they involve.
    """
    names = B.names
    parts, joints = [], set()
    for dep, terms in d.combos[:3]:
        involved = [names[dep]] + [names[i] for _, i in terms]
        if terms:
            comb = "; ".join(f"{names[i]} {'−' if c < 0 else '+'} {abs(c):.4g}·({names[dep]})"
                             for c, i in terms[:3])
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
    regressor leaves combinations unresolved is an IdentifyError naming them.

    Parameters
    ----------
    prep : Prepared
        The prepared log (:func:`prepare`).
    reg : Regressor
        Its robot's regressor.
    B : BaseParameters, optional
        The base parameters to estimate; default: those of `reg` with the log's held
        joints held (:func:`twodof.identify.base.base_parameters`).

    Returns
    -------
    Estimate

    Raises
    ------
    IdentifyError
        Fewer than ``ROWS_PER_PARAMETER`` (5) usable rows per base parameter (naming the
        joints that never move faster than the minimum speed), or a run whose regressor
        leaves base parameters unresolved (:func:`unresolved_text`).

    References
    ----------
    Gautier and Poignet (2001), the weighted least squares; Newey and West (1987) and
    Andrews and Monahan (1992), the covariance.
    """
    if B is None:
        B = base_parameters(reg, held=prep.held)
    W, y, joint, sample = _rows(prep, B)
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
    Rinv = scipy.linalg.solve_triangular(Rr, np.eye(B.b))
    Ainv = Rinv @ Rinv.T
    cov = Ainv @ _long_run(Ww * ew[:, None], sample, prep.tau.shape[0]) @ Ainv \
        * R / max(R - B.b, 1)
    K, _ = prep.tau.shape
    pred = np.einsum("knb,b->kn", B.columns(prep.Y), beta)
    resid = np.where(prep.use, prep.tau - pred, np.nan)
    return Estimate(B=B, beta=beta, cov=cov, beta_ols=beta0, sigma=sigma, predicted=pred,
                    residual=resid, rows=rows, deficiency=d)
