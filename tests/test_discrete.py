"""Discretization, Table B.1 (twodof.discrete): Table 4.7, scipy, python-control."""

import control
import mpmath
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy import signal

import twodof
from twodof import poly, robots
from twodof.discrete import c2d
from twodof.control.digitize import digital_pd, digital_pid, discretize
from twodof.errors import DesignError
from twodof.linearize import joint_models
from twodof.report.compare import compare, load_printed

PRINTED = load_printed()


@pytest.mark.parametrize("table", ["table_4_7", "appendix_c"])
def test_tustin_at_1ms_of_table_4_6_gives_table_4_7(table):
    """Table 4.7 (8 digits) and the 15-digit coefficients of appendix C's Init2DOF."""
    models = joint_models(robots.load("scara4", "nominal"))
    t = PRINTED[table]
    for j in (1, 2):
        dc = discretize(twodof.lqr_2dof(*models[j - 1], 1e11, 1e4), 1e-3, "tustin")
        for name in "hqk":
            for v, p in zip(getattr(dc, name), t[f"{name}{j}"]):
                assert compare(v, p).agrees, (table, name, j, v, p)


def test_tustin_is_b2_for_second_order_blocks():
    """(B.2): the z^2 coefficient of h(z) is 4 h1 + 2 T h2 + T^2 h3, etc."""
    h, k, T = np.array([3.0, 5.0, 7.0]), np.array([1.0, 2.0, 0.0]), 0.01
    hz, kz = c2d(h, k, T, "tustin")
    np.testing.assert_allclose(hz, [4 * h[0] + 2 * T * h[1] + T ** 2 * h[2],
                                    -8 * h[0] + 2 * T ** 2 * h[2],
                                    4 * h[0] - 2 * T * h[1] + T ** 2 * h[2]])
    np.testing.assert_allclose(kz, [4 + 4 * T, -8, 4 - 4 * T])


@st.composite
def stable_tfs(draw, proper="strict"):
    n = draw(st.integers(1, 4))
    poles = []
    while len(poles) < n:
        if n - len(poles) >= 2 and draw(st.booleans()):
            re, im = draw(st.floats(-8, -0.2)), draw(st.floats(0.1, 8))
            poles += [complex(re, im), complex(re, -im)]
        else:
            poles.append(complex(draw(st.floats(-8, -0.2)), 0))
    m = n - 1 if proper == "strict" else n
    # zeros away from the origin: a zero at s = 0 makes python-control's DC-gain matching 0/0
    zeros = [complex(draw(st.sampled_from([-1, 1])) * draw(st.floats(0.2, 8)), 0)
             for _ in range(m)]
    den = np.real(np.poly(poles))
    num = draw(st.floats(0.2, 5)) * (np.real(np.poly(zeros)) if zeros else np.ones(1))
    return num, den


def _rel(a, b):
    n = max(a.size, b.size)
    a, b = poly.pad(a, n), poly.pad(b, n)
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


@given(stable_tfs(), st.floats(1e-3, 0.05),
       st.sampled_from([("zoh", "zoh"), ("tustin", "bilinear"), ("forward", "euler"),
                        ("backward", "backward_diff"), ("impulse", "impulse")]))
def test_every_method_agrees_with_scipy_cont2discrete(tf, T, methods):
    """On sampling periods of 1 to 50 ms. Below that scipy's state-space route loses digits
    to discrete poles crowding z = 1 (seen: 3e-10 at T = 1e-4, where the polynomial
    substitution here is exact)."""
    ours, theirs = methods
    num, den = tf
    nz, dz = c2d(num, den, T, ours)
    sn, sd, _ = signal.cont2discrete((num, den), T, method=theirs)
    lead = dz[0]
    assert _rel(nz / lead, poly.trim(sn[0]) / sd[0]) < 1e-10
    assert _rel(dz / lead, sd / sd[0]) < 1e-10


@given(stable_tfs(proper="biproper"), st.floats(1e-3, 0.05))
def test_matched_agrees_with_python_control_where_it_applies(tf, T):
    """python-control matches the DC gain and maps no zeros at infinity, so compare on
    biproper plants without poles at the origin (where both conventions coincide)."""
    num, den = tf
    nz, dz = c2d(num, den, T, "matched")
    sysd = control.sample_system(control.tf(num.tolist(), den.tolist()), T, method="matched")
    pn, pd = np.asarray(sysd.num[0][0], float), np.asarray(sysd.den[0][0], float)
    assert _rel(nz / dz[0], pn / pd[0]) < 1e-9
    assert _rel(dz / dz[0], pd / pd[0]) < 1e-9


def test_matched_handles_integrators_by_the_gain_without_them():
    """k(s) of a zero-error 2DOF has a pole at s = 0: DC gain is infinite, so the gain of
    G(s)/s^k0 at 0 is matched instead; the poles map to e^{sT}."""
    c = twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4)
    dc = discretize(c, 1e-3, "matched")
    np.testing.assert_allclose(np.sort(np.roots(dc.k).real),
                               np.sort(np.exp(np.roots(c.k) * 1e-3).real), rtol=1e-12)
    # h/k ~ h(0)/(k'(0) s) near s = 0  <->  h(1)/((z-1)/T k~(1))
    gs = c.h[-1] / c.k[-2]
    gz = np.polyval(dc.h, 1.0) / np.polyval(np.polyder(dc.k), 1.0) / 1e-3
    assert np.isclose(gs, gz, rtol=1e-9)


@pytest.mark.parametrize("case", ["lag", "integrator"])
def test_matched_of_a_strictly_proper_c_is_its_definition(case):
    """The matched pole-zero map [Franklin, Powell & Workman, Digital Control, sec. 6.3.3],
    worked out by hand and evaluated in 40-digit arithmetic: poles and finite zeros go to
    e^{sT}, each zero at infinity to z = −1, and the gain matches C(s)/s^k0 at s = 0 with
    C(z)/((z − 1)/T)^k0 at z = 1.
    lag:        (s + 2)/((s + 1)(s + 3)) → K (z − e^{−2T})(z + 1)/((z − e^{−T})(z − e^{−3T})),
                K = (2/3) (1 − e^{−T})(1 − e^{−3T}) / (2 (1 − e^{−2T}))
    integrator: 1/(s (s + 1)) → K (z + 1)²/((z − 1)(z − e^{−T})), K = T (1 − e^{−T}) / 4
    The 2 and 4 are (1 − (−1))^n∞ of the zeros at infinity: the factor no biproper
    controller exercises."""
    mpmath.mp.dps = 40
    T = 0.1
    e = lambda x: mpmath.exp(-x * mpmath.mpf(T))     # noqa: E731
    if case == "lag":
        num, den = [1.0, 2.0], poly.mul([1.0, 1.0], [1.0, 3.0])
        K = mpmath.mpf(2) / 3 * (1 - e(1)) * (1 - e(3)) / (2 * (1 - e(2)))
        zeros, poles = [e(2), -1], [e(1), e(3)]
    else:
        num, den = [1.0], [1.0, 1.0, 0.0]
        K = mpmath.mpf(T) * (1 - e(1)) / 4
        zeros, poles = [-1, -1], [1, e(1)]
    def from_roots(rs, gain=1):
        p = [mpmath.mpf(gain)]
        for r in rs:                               # p(z) (z − r)
            p = [a - r * b for a, b in zip(p + [0], [0] + p)]
        return [float(c) for c in p]
    nz, dz = c2d(num, den, T, "matched")
    np.testing.assert_allclose(nz / dz[0], from_roots(zeros, K), rtol=1e-13)
    np.testing.assert_allclose(dz / dz[0], from_roots(poles), rtol=1e-13)


@given(stable_tfs(proper="biproper"), st.floats(1e-4, 1.0))
def test_tustin_maps_a_stable_controller_to_a_stable_one(tf, T):
    nz, dz = c2d(*tf, T, "tustin")
    assert np.all(np.abs(np.roots(dz)) < 1)


def test_tustin_with_prewarping_is_exact_at_the_prewarp_frequency():
    num, den, T, w = [10.0, 3.0], [1.0, 2.0, 50.0], 0.05, 7.0
    d = discretize((num, den), T, "tustin", prewarp=w)
    assert np.isclose(d.freqresp([w])[0], np.polyval(num, 1j * w) / np.polyval(den, 1j * w),
                      rtol=1e-12)
    plain = discretize((num, den), T, "tustin")
    assert not np.isclose(plain.freqresp([w])[0], d.freqresp([w])[0], rtol=1e-6)


def test_digital_pd_is_b4_and_the_backward_difference_of_kp_plus_kd_s():
    T = 1e-3
    a = digital_pd(4000, 100, T)
    b = discretize(twodof.PD(4000, 100), T, "backward")
    np.testing.assert_allclose(a.h / a.k[0], b.h / b.k[0], rtol=1e-14)
    np.testing.assert_allclose(a.h, [4000 + 100 / T, -100 / T])


def test_digital_pid_is_b5_discretized_as_b6_to_b8():
    """Forward difference on 1/(Ti s), backward on Td s/(1 + Td s/N), (B.5)."""
    Kp, Ki, Kd, N, T = 4000.0, 800.0, 60.0, 3.0, 1e-3
    d = digital_pid(Kp, Ki, Kd, N, T)
    Ti, Td = Kp / Ki, Kd / Kp
    for z in (0.3 + 0.2j, 1.7, -0.4j + 0.9):
        s_f, s_b = (z - 1) / T, (z - 1) / (T * z)
        want = Kp * (1 + 1 / (Ti * s_f) + Td * s_b / (1 + Td * s_b / N))
        assert np.isclose(np.polyval(d.h, z) / np.polyval(d.k, z), want, rtol=1e-12)


def _pid_by_scipy(Kp, Ki, Kd, N, T):
    """(B.5) discretized block by block by scipy.signal.cont2discrete, as (B.6) says: the
    integrator Ki/s by forward differences ("euler"), the filtered derivative
    Kd s/(1 + (Td/N) s) by backward differences ("backward_diff"), Kp as it is, summed over
    the common denominator; (num, den) with den monic."""
    ni, di, _ = signal.cont2discrete(([Ki], [1.0, 0.0]), T, method="euler")
    nd, dd, _ = signal.cont2discrete(([Kd, 0.0], [Kd / Kp / N, 1.0]), T, method="backward_diff")
    ni, nd = np.trim_zeros(ni[0], "f"), np.trim_zeros(nd[0], "f")
    num = np.polyadd(np.polyadd(Kp * np.polymul(di, dd), np.polymul(ni, dd)), np.polymul(nd, di))
    den = np.polymul(di, dd)
    return num / den[0], den / den[0]


@pytest.mark.parametrize("gains", [(4000.0, 800.0, 60.0, 3.0, 1e-3),     # Table 4.8, appendix C
                                   (250.0, 40.0, 9.0, 10.0, 5e-3),
                                   (30.0, 900.0, 0.5, 5.0, 2e-2)])
def test_b7_is_b5_discretized_block_by_block_by_scipy(gains):
    """α1..α5 of (B.7) against scipy's own forward/backward discretization of (B.5): a
    wrong α (a sign, a lost β in α3) fails here, also in the integral terms, which are
    small beside Kp's at Table 4.8's gains (T Ki β is 5e-5 of α3) and large in the third
    set (0.11 of α3, T Ki 0.30 of α2)."""
    num, den = _pid_by_scipy(*gains)
    d = digital_pid(*gains)
    np.testing.assert_allclose(d.k, den, rtol=1e-13)
    np.testing.assert_allclose(d.h, num, rtol=1e-12)


def test_b7_with_appendix_c_initpid_gains_is_the_exact_rational_result():
    """Appendix C, StateCtrl.Mod, InitPID: Kp = 4000, Kd = 60, Ki = 800, N = 3, Ts = 0.001
    (the PID the SCARA ran on joints 1 and 2, Table 4.8). By hand in exact rationals:
    Td = 3/200, β = Td/(Td + N Ts) = 5/6, γ = N β = 5/2, and C(z) = Kp + Ki Ts/(z − 1)
    + Kp γ (z − 1)/(z − β) over (z − 1)(z − β) = z² − (11/6) z + 5/6 has the numerator
    14000 z² − (409988/15) z + 39998/3 (its coefficients sum to Ki Ts (1 − β) = 2/15, the
    integrator's residue)."""
    from fractions import Fraction as F
    d = digital_pid(4000, 800, 60, 3, 0.001)
    alpha = [F(14000), F(-409988, 15), F(39998, 3)]
    assert sum(alpha) == F(800) * F(1, 1000) * (1 - F(5, 6))
    np.testing.assert_allclose(d.h, [float(a) for a in alpha], rtol=1e-15)
    np.testing.assert_allclose(d.k, [1.0, float(F(-11, 6)), float(F(5, 6))], rtol=1e-15)


_MAPS = {   # the exact s <- z maps of Table B.1, evaluated in mpmath
    "forward": lambda z, T: (z - 1) / T,
    "backward": lambda z, T: (z - 1) / (T * z),
    "tustin": lambda z, T: 2 * (z - 1) / (T * (z + 1)),
}
_Z = [mpmath.mpc(0.3, 0.4), mpmath.mpc(-0.7, 0.2), mpmath.mpc(1.3, -0.5),
      mpmath.expj(mpmath.mpf("0.7e-2")), mpmath.expj(mpmath.mpf(2))]


def _mp_polyval(p, x):
    acc = mpmath.mpf(0)
    for c in p:                                   # Horner, highest power first
        acc = acc * x + mpmath.mpf(float(c))
    return acc


def _mp_roots(p):
    """Roots in mpmath from the companion matrix's eigenvalues (no coefficient-order
    convention to get wrong across mpmath versions)."""
    p = [mpmath.mpf(float(c)) for c in poly.trim(p)]
    n = len(p) - 1
    if n == 0:
        return []
    M = mpmath.zeros(n, n)
    for j in range(n):
        M[0, j] = -p[j + 1] / p[0]
    for i in range(1, n):
        M[i, i - 1] = 1
    return list(mpmath.eig(M, left=False, right=False))


@pytest.mark.parametrize("method", ["forward", "backward", "tustin"])
def test_a_2dof_controller_by_substitution_is_its_exact_s_to_z_map(method):
    """q(z)/k(z) and h(z)/k(z) equal q(s)/k(s), h(s)/k(s) at s = the method's map of z,
    evaluated in 40-digit arithmetic: an independent reference for the polynomial
    substitution (a wrong power of T, a swapped map or a lost factor fails here)."""
    mpmath.mp.dps = 40
    T = 1e-2
    c = twodof.lqr_2dof([1], [1, 0, 0], 1e6, 1e3)
    d = discretize(c, T, method)
    for z in _Z:
        s_ = _MAPS[method](z, mpmath.mpf(T))
        for p, pz in ((c.q, d.q), (c.h, d.h)):
            want = _mp_polyval(p, s_) / _mp_polyval(c.k, s_)
            got = _mp_polyval(pz, z) / _mp_polyval(d.k, z)
            assert abs(got - want) <= 1e-11 * abs(want), (method, z)


@pytest.mark.parametrize("method", ["zoh", "impulse"])
def test_a_2dof_controller_by_zoh_or_impulse_matches_scipy_block_by_block(method):
    """Each block q/k, h/k discretized on its own by scipy.signal.cont2discrete (state
    space, matrix exponential) has the frequency response of twodof's common-denominator
    form; impulse invariance scaled by T, as (B.1) and scipy define it."""
    T = 1e-2
    c = twodof.lqr_2dof([1], [1, 0, 0], 1e6, 1e3)
    d = discretize(c, T, method)
    zz = np.exp(1j * np.array([0.05, 0.7, 3.0, 40.0]) * T)
    for p, pz in ((c.q, d.q), (c.h, d.h)):
        D = p[0] / c.k[0] if p.size == c.k.size else 0.0
        sp = poly.sub(p, D * c.k) if method == "impulse" else p
        sn, sd, _ = signal.cont2discrete((sp, c.k), T, method=method)
        want = np.polyval(sn[0], zz) / np.polyval(sd, zz) + (D if method == "impulse" else 0)
        got = np.polyval(pz, zz) / np.polyval(d.k, zz)
        np.testing.assert_allclose(got, want, rtol=1e-8)


def test_a_2dof_controller_by_matched_maps_poles_and_zeros_to_exp_sT():
    """Roots of k(z), q(z), h(z) are e^{sT} of the roots of k(s), q(s), h(s), computed in
    mpmath; zeros at infinity go to z = −1."""
    mpmath.mp.dps = 40
    T = 1e-2
    c = twodof.lqr_2dof([1], [1, 0, 0], 1e6, 1e3)
    d = discretize(c, T, "matched")
    for p, pz in ((c.k, d.k), (c.q, d.q), (c.h, d.h)):
        roots = _mp_roots(p)
        want = sorted([complex(mpmath.exp(r * T)) for r in roots] + [-1.0] * (
            d.k.size - 1 - len(roots)), key=lambda x: (x.real, x.imag))
        got = sorted(np.roots(pz), key=lambda x: (x.real, x.imag))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


@pytest.mark.parametrize("alias, scipy_name", [
    ("bilinear", "bilinear"), ("trapezoidal", "bilinear"), ("euler", "euler"),
    ("forward_diff", "euler"), ("backward_diff", "backward_diff"), ("step", "zoh"),
    ("step-invariant", "zoh"), ("impulse-invariant", "impulse")])
def test_each_alias_is_the_method_scipy_gives_that_name(alias, scipy_name):
    num, den, T = [2.0, 1.0], [1.0, 3.0, 5.0], 0.05
    nz, dz = c2d(num, den, T, alias)
    sn, sd, _ = signal.cont2discrete((num, den), T, method=scipy_name)
    assert _rel(nz / dz[0], poly.trim(sn[0]) / sd[0]) < 1e-10 and _rel(dz / dz[0], sd / sd[0]) < 1e-10


def test_the_matched_aliases_are_matched():
    num, den, T = [2.0, 1.0], [1.0, 3.0, 5.0], 0.05
    want = c2d(num, den, T, "matched")
    for alias in ("pole-zero", "matched-pz"):
        got = c2d(num, den, T, alias)
        np.testing.assert_array_equal(got[0], want[0]) and np.testing.assert_array_equal(got[1], want[1])


def test_prewarping_at_or_above_the_nyquist_frequency_is_refused():
    """π/T = 31.4 rad/s at T = 0.1 s: tan(ω T/2) is not the map there."""
    with pytest.raises(DesignError, match="Nyquist"):
        discretize(([1.0], [1.0, 1.0]), 0.1, "tustin", prewarp=40.0)
    discretize(([1.0], [1.0, 1.0]), 0.1, "tustin", prewarp=30.0)


def test_a_sampling_period_too_long_or_too_short_for_the_controller_is_refused():
    """Longer than T_MAX = 1e6 s; or so short that the slowest nonzero root s of h, q, k
    moves e^{sT} less than 1e-8 from 1 (Table 3.1's: |s| = 7.07, the observer; the
    fastest, 143 rad/s, would allow a period 20 times shorter)."""
    c = twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4)
    with pytest.raises(DesignError, match="longer than"):
        discretize(c, 2e6, "tustin")
    slowest = min(np.min(np.abs(r[np.abs(r) > 0])) for r in
                  (np.roots(c.h), np.roots(c.q), np.roots(c.k)))
    assert np.isclose(slowest, 5 * np.sqrt(2), rtol=1e-6)
    with pytest.raises(DesignError, match="too short"):
        discretize(c, 0.5e-8 / slowest, "tustin")


def test_discrete_stability_needs_every_pole_inside_the_unit_circle():
    assert not twodof.discrete.DiscreteTF(np.ones(1), np.poly([0.5, 1.5]), 0.1).is_stable()
    assert twodof.discrete.DiscreteTF(np.ones(1), np.poly([0.5, -0.9]), 0.1).is_stable()


def test_an_improper_digital_controller_is_refused():
    with pytest.raises(DesignError, match="improper"):
        twodof.control.digitize.DigitalController(h=[1, 2, 3], q=[1], k=[1, 2], T=1e-3)


def test_the_provenance_of_a_design_names_its_plant_and_weights():
    d = discretize(twodof.lqr_2dof([1], [4.2358756, 0, 0], 1e11, 1e4), 1e-3, "tustin")
    assert (d.source["rho"], d.source["sigma"], d.source["reference"]) == (1e11, 1e4, "step")
    assert d.source["plant_den"] == [4.2358756, 0.0, 0.0] and d.source["plant_num"] == [1.0]


@pytest.mark.parametrize("bad, msg", [(dict(T=0.0), "T must be"), (dict(method="euler2"), "unknown"),
                                      (dict(method="zoh", prewarp=3.0), "prewarp")])
def test_bad_discretization_arguments_are_named(bad, msg):
    args = dict(T=1e-3, method="tustin")
    args.update(bad)
    with pytest.raises(DesignError, match=msg):
        discretize(([1.0], [1.0, 1.0]), **args)
