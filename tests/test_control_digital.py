"""Running digital controllers (twodof.control.digital): (B.3) against exact
arithmetic and scipy.signal.dlsim, anti-windup, bumpless reset, atomic updates."""

import sys
import threading

import numpy as np
import pytest
from scipy import signal

import twodof
from twodof import robots
from twodof.control.digital import Coefficients, Digital2DOF, DigitalPD, DigitalPID, RampFilter
from twodof.control.digitize import DigitalController, digital_pid, discretize, from_digital
from twodof.errors import DesignError
from twodof.linearize import joint_models

T = 1e-3


@pytest.fixture(scope="module")
def table_4_7():
    models = joint_models(robots.load("scara4", "nominal"))
    return [discretize(twodof.lqr_2dof(*m, 1e11, 1e4), T, "tustin") for m in models[:2]]


def _run(ctl, r, y):
    return np.array([ctl.step(a, b) for a, b in zip(r, y)])


def _exact(num, den, x):
    """y = (num/den) x by the recursion in 40-digit arithmetic."""
    import mpmath
    mpmath.mp.dps = 40
    num = [mpmath.mpf(float(v)) for v in num]
    den = [mpmath.mpf(float(v)) for v in den]
    m = len(den) - 1
    num = [mpmath.mpf(0)] * (m + 1 - len(num)) + num
    X = [mpmath.mpf(float(v)) for v in x]
    Y = []
    for n in range(len(X)):
        s = sum(num[i] * X[n - i] for i in range(m + 1) if n - i >= 0)
        s -= sum(den[i] * Y[n - i] for i in range(1, m + 1) if n - i >= 0)
        Y.append(s / den[0])
    return np.array([float(v) for v in Y])


@pytest.mark.parametrize("form", ["B.3", "direct"])
def test_table_4_7_controllers_are_exact_to_rounding(table_4_7, form):
    """Step and sinusoid responses against 40-digit arithmetic: the difference equations
    add no error beyond rounding, which accumulates through the integrator of k (about
    N eps relative after N samples)."""
    pytest.importorskip("mpmath")
    N = 2000
    k = np.arange(N)
    for dc in table_4_7:
        for r, y in ((np.ones(N), np.zeros(N)), (np.sin(2 * np.pi * k / 250), np.zeros(N)),
                     (np.zeros(N), np.ones(N)), (np.ones(N), 0.3 * np.sin(0.01 * k))):
            u = _run(from_digital(dc, form=form), r, y)
            ref = _exact(dc.q, dc.k, r) - _exact(dc.h, dc.k, y)
            assert np.max(np.abs(u - ref)) < 4 * N * np.finfo(float).eps * np.max(np.abs(ref))


def _random_digital(rng):
    """A well-scaled digital 2DOF controller: a Tustin design on a random plant."""
    a = np.real(np.poly(rng.uniform(-3, 3, 2)))
    c = twodof.lqr_2dof([rng.uniform(0.5, 2)], a, 10 ** rng.uniform(0, 4), 10 ** rng.uniform(0, 3))
    return discretize(c, rng.uniform(0.01, 0.1), "tustin")


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("form", ["B.3", "direct"])
def test_step_and_sine_responses_equal_dlsim(seed, form):
    """Against scipy.signal.dlsim of the same z-transfer functions q/k and h/k, to 1e-12."""
    rng = np.random.default_rng(seed)
    dc = _random_digital(rng)
    N = 1000
    k = np.arange(N)
    for r, y in ((np.ones(N), np.zeros(N)), (np.sin(0.05 * k), np.zeros(N)),
                 (np.zeros(N), np.ones(N)), (np.zeros(N), np.sin(0.07 * k))):
        u = _run(from_digital(dc, form=form), r, y)
        _, ur = signal.dlsim((dc.q, dc.k, dc.T), r)
        _, uy = signal.dlsim((dc.h, dc.k, dc.T), y)
        ref = (ur - uy)[:, 0]
        assert np.max(np.abs(u - ref)) <= 1e-12 * np.max(np.abs(ref))


def test_table_4_7_responses_equal_dlsim_to_its_own_rounding(table_4_7):
    """dlsim's state-space recursion is itself off by 1-6e-12 on these coefficients
    (~6.5e4 with an integrator) — measured against 40-digit arithmetic, where step() is
    within 3e-14 — so the agreement is asserted at 1e-11 here."""
    N = 2000
    for dc in table_4_7:
        u = _run(from_digital(dc), np.ones(N), np.zeros(N))
        _, ur = signal.dlsim((dc.q, dc.k, dc.T), np.ones(N))
        assert np.max(np.abs(u - ur[:, 0])) < 1e-11 * np.max(np.abs(ur))


@pytest.mark.parametrize("form", ["B.3", "direct"])
def test_saturation_with_anti_windup_limits_the_overshoot(form):
    """Table 3.1's controller at 1 ms on the double integrator, |u| <= 4 (the sec. 3.7.1
    criterion), a unit step: the anti-windup controller remembers the applied torque and
    overshoots by 0.3; clipping a plain one lets it wind up and overshoot by 3.7."""
    from twodof.runtime.hardware import SimulatedRobot
    dc = discretize(twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4), T, "tustin")
    over = {}
    for aw in (True, False):
        hw = SimulatedRobot(robots.load("ch3-plant", {"wr": 0.0}), T)
        ctl = from_digital(dc, umax=4.0 if aw else np.inf, form=form)
        ys, us = [], []
        for _ in range(4000):
            y = hw.read_state().position[0]
            u = float(np.clip(ctl.step(1.0, y), -4.0, 4.0))
            hw.write_command([u])
            ys.append(y)
            us.append(u)
        over[aw] = max(ys) - 1.0
        assert max(abs(x) for x in us) <= 4.0
    assert over[True] < 0.5 and over[False] > 5 * over[True]


def test_the_pid_remembers_the_applied_torque_and_does_not_wind_up():
    """PID 100 + 100/s + 20 s (N = 10) at 1 ms on the double integrator, |u| <= 4, a unit
    step: the (B.6) recursion on the applied (saturated) torque settles without
    overshoot (3e-5 below 1); a PID clipped outside its recursion winds up and overshoots
    by 0.88."""
    from twodof.runtime.hardware import SimulatedRobot
    over = {}
    for aw in (True, False):
        hw = SimulatedRobot(robots.load("ch3-plant", {"wr": 0.0}), T)
        ctl = DigitalPID(100.0, 100.0, 20.0, 10.0, T, umax=4.0 if aw else np.inf)
        ys = []
        for _ in range(8000):
            y = hw.read_state().position[0]
            hw.write_command([float(np.clip(ctl.step(1.0, y), -4.0, 4.0))])
            ys.append(y)
        over[aw] = max(ys) - 1.0
    assert over[True] < 1e-3 and over[False] > 0.5


def test_a_digital_controllers_own_torque_limit_is_applied():
    import dataclasses
    d = dataclasses.replace(twodof.control.digitize.digital_pd(4000, 100, T), umax=5.0)
    assert from_digital(d).step(1.0, 0.0) == 5.0 and from_digital(d).step(-1.0, 0.0) == -5.0
    assert from_digital(d, umax=np.inf).step(1.0, 0.0) == pytest.approx(4000 + 100 / T)


def test_coefficients_of_another_period_are_refused_either_way():
    ctl = Digital2DOF(Coefficients.of([1.0], [1.0], [1.0], T))
    for other in (T / 2, 2 * T):
        with pytest.raises(DesignError, match="T = "):
            ctl.set_coefficients(Coefficients.of([1.0], [1.0], [1.0], other))


def test_b4_and_b6_layouts_are_checked_when_coefficients_change():
    """(B.4) needs h = q; (B.6) needs k = [1, −(1 + β), β] (here −1.8 + 1 + 0.85 = 0.05)."""
    pd = DigitalPD(4000, 100, T)
    with pytest.raises(DesignError, match="B.4"):
        pd.set_coefficients(Coefficients.of([2.0, -1.0], [3.0, -1.0], [1.0, 0.0], T))
    with pytest.raises(DesignError, match=r"\(B\.6\) needs k"):
        DigitalPID.from_coefficients(Coefficients.of([1.0, 2.0, 3.0], [1.0, 2.0, 3.0],
                                                     [1.0, -1.8, 0.85], T))


@pytest.mark.parametrize("form", ["B.3", "direct"])
def test_reset_is_bumpless(table_4_7, form):
    """After reset(y0, r0, u0), the first output is within one sample of integral action
    of u0, and no larger than the change the controller makes on the following sample."""
    dc = table_4_7[0]
    ctl = from_digital(dc, form=form)
    y0, r0, u0 = 0.2, 0.2 + 1e-3, 17.0
    ctl.reset(y0, r0, u0)
    u1 = ctl.step(r0, y0)
    u2 = ctl.step(r0, y0)
    assert abs(u1 - u0) <= abs(u2 - u1) * (1 + 1e-9) + 1e-12
    # switching in without reset (empty histories) from u0 = 0 jumps by ~16 N m
    warm = from_digital(dc, form=form)
    warm.reset(y0, r0, 0.0)
    cold = from_digital(dc, form=form)
    assert abs(cold.step(r0, y0)) > 100 * abs(warm.step(r0, y0))


def test_pid_reset_and_pd_reset_are_bumpless():
    pid = DigitalPID(4000, 800, 60, 3, T)
    pid.reset(0.5, 0.5, 12.0)
    assert abs(pid.step(0.5, 0.5) - 12.0) < 1e-9
    pd = DigitalPD(4000, 100, T, bumpless_tau=0.05)
    pd.reset(0.5, 0.5 + 1e-4, 7.0)
    assert np.isclose(pd.step(0.5 + 1e-4, 0.5), 7.0)               # no kick, no jump
    for _ in range(1000):                                         # the bias decays in ~tau
        u = pd.step(0.5 + 1e-4, 0.5)
    assert np.isclose(u, 4000 * 1e-4, rtol=1e-6)


def test_digital_pid_steps_b5_discretized_by_scipy():
    """DigitalPID (B.6) with Table 4.8's gains against scipy.signal.dlsim of (B.5)
    discretized by scipy itself, block by block (integrator by forward differences,
    filtered derivative by backward differences, as appendix B says): neither the
    coefficients nor the recursion come from twodof. The error e = r − y enters with its
    sign: r and y both vary."""
    Kp, Ki, Kd, N = 4000.0, 800.0, 60.0, 3.0
    ni, di, _ = signal.cont2discrete(([Ki], [1.0, 0.0]), T, method="euler")
    nd, dd, _ = signal.cont2discrete(([Kd, 0.0], [Kd / Kp / N, 1.0]), T, method="backward_diff")
    ni, nd = np.trim_zeros(ni[0], "f"), np.trim_zeros(nd[0], "f")
    num = np.polyadd(np.polyadd(Kp * np.polymul(di, dd), np.polymul(ni, dd)), np.polymul(nd, di))
    den = np.polymul(di, dd)
    k = np.arange(500)
    r, y = np.sin(k * 0.03), 0.4 * np.cos(k * 0.011)
    pid = DigitalPID(Kp, Ki, Kd, N, T)
    u = np.array([pid.step(a, b) for a, b in zip(r, y)])
    _, ref = signal.dlsim((num, den, T), r - y)
    np.testing.assert_allclose(u, ref[:, 0], rtol=1e-10, atol=1e-9 * np.max(np.abs(ref)))


def test_pd_with_measured_speed():
    pd = DigitalPD(4000, 100, T, derivative="measured")
    assert np.isclose(pd.step(1.0, 0.8, 0.5, 0.1), 4000 * 0.2 + 100 * 0.4)
    with pytest.raises(DesignError, match="r_dot"):
        pd.step(1.0, 0.8)


def test_coefficient_change_from_another_thread_is_never_half_applied():
    """Version v has k = [c_v], h = q = [v c_v]: u = v (r - y) exactly when whole; a torn
    update (h of one version, k of another) would give v c_v / c_w, not an integer.

    Deterministic by a handshake, not by luck of scheduling: the writer alternates the
    versions of a pair (2i+1, 2i+2) as fast as it can until the stepper has made 20 more
    steps, then moves to the next pair; the stepper runs until the writer is through, so
    every pair is stepped with. A short switch interval makes the two threads trade the
    GIL often, inside set_coefficients and step."""
    rng = np.random.default_rng(0)
    versions = [Coefficients.of([v * c], [v * c], [c], T)
                for v, c in zip(range(1, 401), rng.uniform(0.5, 3.0, 400))]
    ctl = Digital2DOF(versions[0])
    steps = [0]
    done = threading.Event()
    failed = []

    def writer():
        try:
            for a, b in zip(versions[0::2], versions[1::2]):
                mark = steps[0]
                while steps[0] < mark + 20:
                    ctl.set_coefficients(a)
                    ctl.set_coefficients(b)
        except BaseException as e:       # noqa: BLE001 - reported by the main thread
            failed.append(e)
        finally:
            done.set()
    old = sys.getswitchinterval()
    sys.setswitchinterval(1e-6)
    th = threading.Thread(target=writer)
    th.start()
    outs = []
    try:
        while not done.is_set():
            outs.append(ctl.step(1.0, 0.0))
            steps[0] += 1
        outs += [ctl.step(1.0, 0.0) for _ in range(20)]
    finally:
        done.set()
        th.join()
        sys.setswitchinterval(old)
    assert not failed
    outs = np.array(outs)
    assert np.all(np.abs(outs - np.round(outs)) < 1e-9)
    seen = set(np.round(outs).astype(int))
    assert all({2 * i + 1, 2 * i + 2} & seen for i in range(200))   # every pair ran


def test_ramp_filter_limits_the_set_point_rate():
    f = RampFilter(rate=2.0, T=T, value=0.0)
    out = np.array([f(1.0) for _ in range(1000)])
    assert np.max(np.diff(out)) <= 2.0 * T + 1e-15
    assert np.isclose(out[499], 1.0) and out[200] < 0.41


def test_from_digital_builds_the_right_kind(table_4_7):
    assert isinstance(from_digital(table_4_7[0]), Digital2DOF)
    assert isinstance(from_digital(digital_pid(4000, 800, 60, 3, T)), DigitalPID)
    pd = from_digital(twodof.control.digitize.digital_pd(4000, 100, T))
    assert isinstance(pd, DigitalPD) and np.isclose(pd.Kp, 4000) and np.isclose(pd.Kd, 100)


def test_bad_coefficients_are_named():
    with pytest.raises(DesignError, match="k"):
        Coefficients.of([1, 2], [1, 2], [0.0, 1.0], T)
    with pytest.raises(DesignError, match="T"):
        Coefficients.of([1], [1], [1], -1.0)
    with pytest.raises(DesignError, match="order"):
        Digital2DOF(Coefficients.of([1, 2], [1, 2], [1, 0.5], T)).set_coefficients(
            Coefficients.of([1], [1], [1], T))
    with pytest.raises(DesignError, match="improper"):
        DigitalController(h=[1, 2, 3], q=[1], k=[1, 2], T=T)


@pytest.mark.parametrize("Ki, Kd", [(0.0, -0.1), (-1.0, 1.0), (float("nan"), 1.0),
                                    (1.0, float("inf")),
                                    (1.0, -3 * 1e-3 * 100.0)])   # Kd = -N T Kp: beta's 1/0
def test_a_digital_pid_refuses_negative_or_non_finite_gains(Ki, Kd):
    """Kd < 0 put the derivative filter's pole beta = Td/(Td + N T) anywhere (at Kd = -N T
    Kp a ZeroDivisionError), Ki < 0 made an integral that drives the error up; both were
    accepted at construction."""
    with pytest.raises(DesignError, match="Ki >= 0 and Kd >= 0"):
        DigitalPID(100.0, Ki, Kd, 3.0, 1e-3)
    DigitalPID(100.0, 0.0, 0.0, 3.0, 1e-3)          # P alone stays a PID of (B.6)
