"""Report sections for appendix B's digital controllers beyond Table 4.7: the six
transformations of Table B.1, and the bench's PD and PID of Table 4.8 in their
digital forms (B.4) and (B.6)–(B.8), against appendix C's ``InitPID``.

Every check here is against a computation written in this module without twodof's
discretization code: scipy's state-space transforms for the substitution methods,
responses integrated by an ODE solver for the step- and impulse-invariant ones, the
exponential of each root for the matched one, exact rational arithmetic for (B.5).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
from scipy import integrate, signal

from .. import designer, robots
from ..control.digitize import discretize
from ..discrete import METHODS, loop_is_stable
from ..sim.scenario import build_controllers, load_scenario
from .html import Section, esc, fmt, table
from .sections import RHO, SIGMA, Context

__all__ = ["table_b_1", "table_4_8", "init_pid", "pid_b5_exact", "TOL_DEFINITION"]

T = 1e-3                    #: s, the bench's sampling period (sec. 4.4.4)
N_SAMPLES = 60              #: samples of the step and impulse responses compared
#: relative tolerance of a definition check: the conversions between polynomial and
#: state-space forms lose ~1e-12 on these coefficients; the ODE solver runs at 1e-12
TOL_DEFINITION = 1e-8

_NAMES = {"impulse": "impulse invariant, C(z) = T Z[C(s)]",
          "zoh": "step invariant, C(z) = (1 − z⁻¹) Z[C(s)/s]",
          "forward": "forward difference, s = (z − 1)/T",
          "backward": "backward difference, s = (z − 1)/(T z)",
          "tustin": "trapezoidal (Tustin), s = (2/T)(z − 1)/(z + 1)",
          "matched": "pole–zero mapping, z = exp(sT)"}


def _rel(a, b) -> float:
    a, b = np.atleast_1d(np.asarray(a, complex)), np.atleast_1d(np.asarray(b, complex))
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))


def _strip(p) -> np.ndarray:
    p = np.atleast_1d(np.asarray(p, float))
    nz = np.flatnonzero(np.abs(p) > 1e-14 * np.max(np.abs(p)))
    return p[nz[0]:] if nz.size else p[-1:]


def _realization(num, den):
    """Controllable canonical (A, B, C, D) of num/den (proper), written here."""
    den = np.asarray(den, float)
    num = np.concatenate([np.zeros(den.size - len(num)), np.asarray(num, float)]) / den[0]
    den = den / den[0]
    D = num[0]
    sp = num[1:] - D * den[1:]                 # strictly proper part, s^(n-1)..s^0
    n = den.size - 1
    A = np.zeros((n, n))
    A[0, :] = -den[1:]
    A[1:, :-1] = np.eye(n - 1)
    B = np.zeros(n)
    B[0] = 1.0
    return A, B, sp, D


def _response(num, den, kind: str) -> np.ndarray:
    """C(s)'s step response y(kT), or impulse response g(kT) of its strictly proper part,
    k = 0..N_SAMPLES−1, by integrating x' = A x (+ B) with DOP853 at rtol 1e-12."""
    A, B, C, D = _realization(num, den)
    t = np.arange(N_SAMPLES) * T
    if kind == "step":
        f, x0 = (lambda _t, x: A @ x + B), np.zeros_like(B)
    else:
        f, x0 = (lambda _t, x: A @ x), B.copy()
    sol = integrate.solve_ivp(f, (0.0, t[-1]), x0, method="DOP853", t_eval=t, rtol=1e-12,
                              atol=1e-14)
    y = C @ sol.y
    return y + D if kind == "step" else y


def _check(method: str, num, den, num_z, den_z) -> float:
    """Largest relative deviation of the digital num_z/den_z from `method`'s definition
    applied to num/den."""
    if method in ("forward", "backward", "tustin"):
        how = {"forward": "euler", "backward": "backward_diff", "tustin": "bilinear"}[method]
        nz, dz, _ = signal.cont2discrete((num, den), T, method=how)
        ours_n, ours_d = _strip(num_z) / den_z[0], np.asarray(den_z, float) / den_z[0]
        return max(_rel(ours_n, _strip(nz[0]) / dz[0]), _rel(ours_d, np.asarray(dz) / dz[0]))
    if method in ("zoh", "impulse"):
        u = np.ones(N_SAMPLES) if method == "zoh" else np.eye(1, N_SAMPLES)[0]
        digital = signal.lfilter(num_z, den_z, u)
        analog = _response(num, den, "step" if method == "zoh" else "impulse")
        if method == "impulse":             # T g(kT), and the direct term at k = 0
            analog = T * analog
            analog[0] += float(num[0] / den[0]) if len(num) == len(den) else 0.0
        return _rel(digital, analog)
    # matched: poles and zeros e^{sT}; G(s)/s^k0 at s = 0 equals G(z)/((z − 1)/T)^k0 at
    # z = 1, k0 = (zeros − poles) at s = 0
    rz, rp = np.roots(num), np.roots(den)
    dev = max(_rel(np.sort_complex(np.roots(num_z)), np.sort_complex(np.exp(rz * T))),
              _rel(np.sort_complex(np.roots(den_z)), np.sort_complex(np.exp(rp * T))))
    k0 = int(np.sum(np.abs(rz) < 1e-12)) - int(np.sum(np.abs(rp) < 1e-12))

    def deflate(p, root, times):
        for _ in range(times):
            p, _r = np.polydiv(p, [1.0, -root])
        return p
    ns, ds = deflate(num, 0.0, max(k0, 0)), deflate(den, 0.0, max(-k0, 0))
    nzd, dzd = deflate(num_z, 1.0, max(k0, 0)), deflate(den_z, 1.0, max(-k0, 0))
    g_s = np.polyval(ns, 0.0) / np.polyval(ds, 0.0)
    g_z = np.polyval(nzd, 1.0) / np.polyval(dzd, 1.0) * T ** k0     # G(z) T^k0/(z − 1)^k0
    return max(dev, _rel(g_z, g_s))


def table_b_1(ctx: Context) -> Section:
    """Table B.1: the six transformations on the Table 4.6 joint-1 controller.

    Each of ``twodof.discrete.METHODS`` discretizes the SCARA joint-1 design at
    T = 1 ms; h(z)/k(z) and q(z)/k(z) are checked against the method's definition computed
    here without twodof's discretization code (tolerance :data:`TOL_DEFINITION`), and the
    sampled loop's stability is shown.

    Parameters
    ----------
    ctx : Context
        The report's context: the printed values, where the figures go.

    Returns
    -------
    Section
        The table of the six digital controllers and one quantitative claim per method.

    References
    ----------
    Bisso (1999), appendix B, Table B.1; Table 4.6.
    """
    s = Section("table-b-1", "Table B.1 — the six transformations to a digital controller")
    models = designer.models(robots.load("scara4", "nominal"))
    ctrl = designer.plant(*models[0], RHO, SIGMA)
    inputs = {"T": T, "h(s)": list(map(float, ctrl.h)), "q(s)": list(map(float, ctrl.q)),
              "k(s)": list(map(float, ctrl.k))}
    s.p("Table B.1 defines six ways to a digital equivalent; the text uses only the "
        "trapezoidal one (Table 4.7) and prints no numbers for the others. Here the Table 4.6 "
        "joint-1 controller is discretized by each at T = 1 ms with "
        "<code>twodof.discretize(ctrl, 1e-3, method)</code>, and h(z)/k(z), q(z)/k(z) are "
        "checked against each definition computed without twodof's code: scipy's "
        "state-space transforms for the three substitutions; for the invariant methods the "
        f"first {N_SAMPLES} samples of the analog step (impulse) response, integrated by an ODE "
        "solver at relative tolerance 1e-12, against the digital one; for the pole–zero "
        "mapping the exponential of every root, and the gain of C(s) with its poles at s = 0 "
        "taken out against that of C(z) with its poles at z = 1 taken out (Table B.1 names no "
        "gain rule; this is twodof's). Tolerance: "
        f"{TOL_DEFINITION:g} relative. The last column is the sampled loop with the "
        "joint-1 model under a zero-order hold (twodof's own analysis, shown, not a claim).")
    rows = []
    for m in METHODS:
        ctx.progress(f"the {m} method")
        dc = discretize(ctrl, T, m)
        dev = max(_check(m, ctrl.h, ctrl.k, dc.h, dc.k), _check(m, ctrl.q, ctrl.k, dc.q, dc.k))
        stable = loop_is_stable(dc, *models[0])
        rows.append([esc(m), esc(_NAMES[m]), esc(" ".join(fmt(float(v), 8) for v in dc.k)),
                     esc(" ".join(fmt(float(v), 8) for v in dc.h)), f"{dev:.1e}",
                     "stable" if stable else '<span class="bad">unstable</span>'])
        # a digital coefficient equal to an analog one (a monic 1; the leading coefficient
        # that the forward and backward substitutions carry over unchanged) is an input
        # passed through: shown, not compared
        analog = [abs(float(v)) for k in ("h(s)", "q(s)", "k(s)") for v in inputs[k] if v]
        compared, passed = {}, 0
        for n in ("h", "q", "k"):
            for i, v in enumerate(getattr(dc, n)):
                if any(abs(abs(float(v)) - a) <= 1e-9 * a for a in analog):
                    passed += 1
                else:
                    compared[f"{n}(z)[{i}]"] = float(v)
        s.claim(f"Table B.1, {_NAMES[m]}: discretize gives the method's digital controller",
                dev <= TOL_DEFINITION, "quantitative",
                f"largest relative deviation from the definition {dev:.1e} (tolerance "
                f"{TOL_DEFINITION:g})" + (f"; {passed} of its coefficients equal an analog one "
                                          "(a monic 1, a leading coefficient carried over): "
                                          "not counted as compared" if passed else ""),
                inputs=inputs, compared=compared)
    s.add(table(["method", "Table B.1", "k(z)", "h(z)", "deviation from the definition",
                 "loop at 1 ms"], rows, text=(1, 2, 3)))
    return s


def init_pid(Kp: float, Kd: float, Ki: float, N: float, Ts: float) -> dict:
    """Appendix C, StateCtrl.Mod, InitPID: the robot program's digital PID gains,
    transcribed statement by statement (one joint).

    Parameters
    ----------
    Kp : float
        Proportional gain, N·m/rad (N/m for a prismatic joint).
    Kd : float
        Derivative gain, N·m·s/rad.
    Ki : float
        Integral gain, N·m/(rad·s).
    N : float
        The derivative filter's N of (B.5) (dimensionless; the text puts it between 3
        and 10).
    Ts : float
        Sampling period, s.

    Returns
    -------
    dict
        ``alfa1`` ... ``alfa5``, the coefficients of (B.6): u(k) = −α4 u(k−1) − α5 u(k−2)
        + α1 e(k) + α2 e(k−1) + α3 e(k−2), with β = Td/(Td + N Ts), γ = N β, Td = Kd/Kp
        (B.7), (B.8).

    References
    ----------
    Bisso (1999), appendix C (InitPID), (B.6)–(B.8).
    """
    Td = Kd / Kp
    beta = Td / (Td + N * Ts)
    gamma = N * beta
    alfa1 = Kp * (1 + gamma)
    alfa2 = Ts * Ki - (1 + beta) * Kp - 2 * Kp * gamma
    alfa3 = Kp * beta - Ts * Ki * beta + Kp * gamma
    alfa4, alfa5 = -(1 + beta), beta
    return {"alfa1": alfa1, "alfa2": alfa2, "alfa3": alfa3, "alfa4": alfa4, "alfa5": alfa5}


def _pmul(a, b):
    out = [Fraction(0)] * (len(a) + len(b) - 1)
    for i, x in enumerate(a):
        for j, y in enumerate(b):
            out[i + j] += x * y
    return out


def _padd(a, b):
    n = max(len(a), len(b))
    a, b = [Fraction(0)] * (n - len(a)) + list(a), [Fraction(0)] * (n - len(b)) + list(b)
    return [x + y for x, y in zip(a, b)]


def pid_b5_exact(Kp: str, Ki: str, Kd: str, N: str, T_: str):
    """(B.5) G(s) = Kp (1 + 1/(Ti s) + Td s/(1 + Td s/N)), Ti = Kp/Ki, Td = Kd/Kp, in exact
    rational arithmetic from the printed decimals: the integral by the forward difference
    s = (z − 1)/T, the derivative by the backward difference s = (z − 1)/(T z), summed over
    one common denominator. Returns (num, den), powers of z highest first, den monic.

    Parameters
    ----------
    Kp, Ki, Kd : str
        The printed gains as decimal text (anything ``fractions.Fraction`` takes):
        N·m/rad, N·m/(rad·s), N·m·s/rad.
    N : str
        The derivative filter's N (dimensionless), as text.
    T_ : str
        Sampling period, s, as text.

    Returns
    -------
    num, den : list of fractions.Fraction
        C(z) = num(z)/den(z), powers of z highest first, den monic (degree 2).

    References
    ----------
    Bisso (1999), (B.5)–(B.8).
    """
    Kp, Ki, Kd, N, T_ = (Fraction(x) for x in (Kp, Ki, Kd, N, T_))
    Ti, Td = Kp / Ki, Kd / Kp
    zm1 = [Fraction(1), Fraction(-1)]                       # z − 1
    # Kp / (Ti s), s = (z − 1)/T:  Kp T / (Ti (z − 1))
    n_i, d_i = [Kp * T_], [Ti * c for c in zm1]
    # Kp Td s / (1 + Td s / N), s = (z − 1)/(T z):  Kp Td N (z − 1) / (N T z + Td (z − 1))
    n_d = [Kp * Td * N * c for c in zm1]
    d_d = _padd([N * T_, Fraction(0)], [Td * c for c in zm1])
    den = _pmul(d_i, d_d)
    num = _padd(_padd([Kp * c for c in den], _pmul(n_i, d_d)), _pmul(n_d, d_i))
    lead = den[0]
    return [c / lead for c in num], [c / lead for c in den]


def table_4_8(ctx: Context) -> Section:
    """Table 4.8, (B.4), (B.6)–(B.8) and appendix C's InitPID: the bench's PD and PID.

    The gains of Table 4.8 are shown beside those the scenario ``scara-bench`` runs (they
    are its inputs); the digital PD's h(z) beside (B.4); the digital PID's coefficients
    beside :func:`init_pid` and :func:`pid_b5_exact` (tolerance 1e-12 relative).

    Parameters
    ----------
    ctx : Context
        The report's context: the printed values, where the figures go.

    Returns
    -------
    Section
        Its tables and two quantitative claims per joint.

    References
    ----------
    Bisso (1999), Table 4.8, (B.4)–(B.8), appendix C.
    """
    s = Section("table-4-8", "Table 4.8, (B.4), (B.6)–(B.8) and appendix C — the bench's digital "
                             "PD and PID")
    pr = ctx.printed["table_4_8"]
    ic = ctx.printed["appendix_c_pid"]
    scn = load_scenario("scara-bench")
    pd_spec, pid_spec = scn.controllers["pd"].spec, scn.controllers["pid"].spec
    rows = []
    for j in (0, 1):
        rows.append([f"joint {j + 1}", esc(pr["pd_Kp"][j]), esc(pr["pd_Kd"][j]),
                     esc(pr["pid_Kp"][j]), esc(pr["pid_Kd"][j]), esc(pr["pid_Ki"][j]),
                     esc(f"{pd_spec.Kp[j]:g}, {pd_spec.Kd[j]:g}; {pid_spec.Kp[j]:g}, "
                         f"{pid_spec.Kd[j]:g}, {pid_spec.Ki[j]:g}")])
    s.p("Table 4.8 prints the analog gains of the bench's PD and PID; they are inputs of the "
        "scenario <code>scara-bench</code> (the last column reads them back from it), not "
        "results. Appendix C's <code>InitPID</code> loads the PID gains Kp = "
        f"{', '.join(ic['Kp'])}, Kd = {', '.join(ic['Kd'])}, Ki = {', '.join(ic['Ki'])} with "
        f"N = {ic['N']} and Ts = {ic['Ts']} s: Table 4.8's, with the derivative filter N that "
        "(B.5) leaves between 3 and 10.")
    s.add(table(["Table 4.8", "PD Kp", "PD Kd", "PID Kp", "PID Kd", "PID Ki",
                 "scara-bench runs (PD Kp, Kd; PID Kp, Kd, Ki)"], rows))
    ctx.progress("the bench's digital PD and PID")
    pds, pids = build_controllers(scn, "pd"), build_controllers(scn, "pid")
    rows = []
    for j in (0, 1):
        rows.append([f"PD joint {j + 1} (B.4)", "h(z)", esc(" ".join(fmt(float(v), 10)
                                                                for v in pds[j].h)),
                     esc(f"Kp + Kd/T = {pd_spec.Kp[j] + pd_spec.Kd[j] / T:g}, "
                         f"−Kd/T = {-pd_spec.Kd[j] / T:g}")])
    s.add(table(["controller the bench runs", "polynomial", "coefficients", "(B.4)"], rows))
    rows = []
    for j in (0, 1):
        g = {k: float(ic[k][j]) for k in ("Kp", "Kd", "Ki")}
        ref = init_pid(g["Kp"], g["Kd"], g["Ki"], float(ic["N"]), float(ic["Ts"]))
        num_x, den_x = pid_b5_exact(ic["Kp"][j], ic["Ki"][j], ic["Kd"][j], ic["N"], ic["Ts"])
        dc = pids[j]
        ours = {"alfa1": dc.h[0], "alfa2": dc.h[1], "alfa3": dc.h[2], "alfa4": dc.k[1],
                "alfa5": dc.k[2]}
        exact = {"alfa1": num_x[0], "alfa2": num_x[1], "alfa3": num_x[2], "alfa4": den_x[1],
                 "alfa5": den_x[2]}
        for k in ours:
            rows.append([f"joint {j + 1}", esc(k.replace("alfa", "α")), fmt(float(ours[k]), 15),
                         fmt(ref[k], 15), f"{abs(ours[k] - ref[k]) / abs(ref[k]):.1e}",
                         fmt(float(exact[k]), 15),
                         f"{float(abs(Fraction(float(ours[k])) - exact[k]) / abs(exact[k])):.1e}"])
        inputs = {**g, "N": float(ic["N"]), "T": float(ic["Ts"])}
        dev_c = max(abs(ours[k] - ref[k]) / abs(ref[k]) for k in ours)
        dev_x = max(float(abs(Fraction(float(ours[k])) - exact[k]) / abs(exact[k])) for k in ours)
        s.claim(f"joint {j + 1}: the bench's digital PID (B.6)–(B.8) has the coefficients "
                "appendix C's InitPID computes from its gains", dev_c <= 1e-12, "quantitative",
                f"InitPID transcribed from the Oberon listing, in double precision; largest "
                f"relative difference {dev_c:.1e} (tolerance 1e-12: the same formulas, "
                "rounding only)", inputs=inputs, compared={k: float(v) for k, v in ours.items()})
        s.claim(f"joint {j + 1}: (B.6)–(B.8) is the forward (integral) / backward (derivative) "
                "difference discretization of (B.5)", dev_x <= 1e-12, "quantitative",
                f"against (B.5) discretized in exact rational arithmetic from the printed "
                f"decimals; largest relative difference {dev_x:.1e} (tolerance 1e-12: double "
                "rounding of the coefficients)", inputs=inputs,
                compared={k: float(v) for k, v in ours.items()})
    s.add(table(["PID", "", "twodof (the bench's controller)", "appendix C InitPID",
                 "rel. diff.", "(B.5) exact", "rel. diff."], rows))
    s.p("(B.6): u(k) = −α4 u(k−1) − α5 u(k−2) + α1 e(k) + α2 e(k−1) + α3 e(k−2), with (B.7), "
        "(B.8) β = Td/(Td + N T), γ = N β, Td = Kd/Kp. InitPID prints no α: it computes them "
        "on the robot from the gains above, so the comparison is with its statements run "
        "here, and with (B.5) itself.")
    return s
