"""Joint friction (issue 13): energy only dissipated, a joint below breakaway held still,
Coulomb deceleration as the formula says, and bad values refused with one line."""

import numpy as np
import pytest

from twodof import robots
from twodof.cli import main
from twodof.runtime import SimulatedRobot
from twodof.sim.engine import SimulationError, simulate_system
from twodof.sim.friction import Friction, FrictionError
from twodof.sim.references import Hold
from twodof.sim.scenario import _pkg_dir

FLAT = robots.load("planar2", "real").with_params(g=0.0)     # no gravity: only friction acts


def _coast(friction, duration=10.0, qd0=(2.0, -1.0), **kw):
    return simulate_system(FLAT, [None, None], Hold([0.0, 0.0]), duration=duration, dt=1e-3,
                           qd0=list(qd0), friction=friction, **kw)


def test_a_coasting_arm_loses_energy_at_every_step_and_comes_to_rest():
    res = _coast(Friction(viscous=[0.5, 0.3], coulomb=[4.0, 2.0], static=[5.0, 2.5]))
    E = FLAT.energy(res.q, res.qd)
    assert E[0] > 15.0
    assert np.max(np.diff(E)) < 1e-9                  # never created (RK4 error aside)
    assert np.all(res.qd[-1] == 0.0)                  # stuck: exactly at rest
    assert np.all(res.q[-500:] == res.q[-1])


def test_without_friction_the_same_arm_keeps_its_energy():
    res = _coast(None, duration=2.0)
    E = FLAT.energy(res.q, res.qd)
    assert abs(E[-1] - E[0]) < 1e-8 * E[0]


def test_a_torque_below_breakaway_does_not_move_the_arm_for_seconds():
    """u = (2, 1) N m against static levels (3, 1.5): both joints held, to the last bit,
    though the inertia couples them; u = (3.5, 0) breaks joint 1 free."""
    fr = Friction(coulomb=[2.5, 1.2], static=[3.0, 1.5])
    held = _coast(fr, duration=5.0, qd0=(0.0, 0.0), feedforward=lambda t: np.tile([2.0, 1.0],
                                                                                (len(t), 1)))
    assert np.max(np.abs(held.q)) == 0.0 and np.max(np.abs(held.qd)) == 0.0
    moved = _coast(fr, duration=1.0, qd0=(0.0, 0.0),
                   feedforward=lambda t: np.tile([3.5, 0.0], (len(t), 1)))
    assert moved.q[-1, 0] > 1e-3


def test_coulomb_friction_stops_a_single_joint_when_the_formula_says():
    """Joint 2 locked, joint 1 coasting from 1 rad/s with Coulomb F_c only: it decelerates
    at F_c / H11 and stops when its speed enters Karnopp's band (1e-3 rad/s by default),
    at t = (1 - 1e-3) H11 / F_c."""
    fc = 2.0
    res = simulate_system(FLAT, [None, None], Hold([0.0, 0.0]), duration=12.0, dt=1e-3,
                          qd0=[1.0, 0.0], locked=[1], friction=Friction(coulomb=[fc, 0.0]))
    H11 = FLAT.mass_matrix(np.zeros(2))[0, 0]
    t_stop = res.t[np.flatnonzero(res.qd[:, 0] == 0.0)[0]]
    assert abs(t_stop - (1.0 - 1e-3) * H11 / fc) <= 2e-3
    k = np.searchsorted(res.t, 0.5 * H11 / fc)
    assert abs(res.qd[k, 0] - (1.0 - fc / H11 * res.t[k])) < 1e-9


def test_the_stribeck_peak_needs_more_torque_to_start_than_to_keep_sliding():
    """F_s = 3 > F_c = 1: 2.5 N m holds joint 1 at rest, but keeps it sliding once moving."""
    fr = Friction(coulomb=[1.0, 0.0], static=[3.0, 0.0], stribeck=[0.05, 0.05])
    u = lambda t: np.tile([2.5, 0.0], (len(t), 1))       # noqa: E731
    rest = simulate_system(FLAT, [None, None], Hold([0.0, 0.0]), duration=2.0, qd0=[0.0, 0.0],
                           locked=[1], friction=fr, feedforward=u)
    going = simulate_system(FLAT, [None, None], Hold([0.0, 0.0]), duration=2.0,
                            qd0=[0.5, 0.0], locked=[1], friction=fr, feedforward=u)
    assert np.all(rest.q[:, 0] == 0.0)
    assert going.qd[-1, 0] > 0.5                       # net torque 2.5 - 1 accelerates it


@pytest.mark.parametrize("ratio", [1.0, 2.0, -2.0])
def test_the_stribeck_curve_has_its_formula_value_at_one_and_two_stribeck_speeds(ratio):
    """[ADC94] eq. (2): sliding friction F(v) = sign(v) (F_c + (F_s − F_c) exp(−(v/v_s)²))
    + f_v v. Joint 2 locked, no gravity: joint 1 at speed v has H11 q1'' = u − F(v) (H11
    constant at q2 = 0, no Coriolis term with q2' = 0), so the feed-forward u = F(v) of the
    formula keeps it at v exactly — every RK4 stage sees zero acceleration — while a curve
    off by δ drifts by δ t / H11 (exp(−|v/v_s|) instead of exp(−(v/v_s)²) is 0.23 N m off
    at 2 v_s: 0.018 rad/s after 1 s). At v = v_s both exponents are −1: that speed guards
    the scale of v_s, 2 v_s the power. Viscous f_v = 4 N m s/rad outweighs the Stribeck
    slope (−2.2 N m s/rad at most), so the constant speed is a stable solution."""
    fc, fs, vs, fv = 1.0, 3.0, 0.05, 4.0
    v = ratio * vs
    F = np.sign(v) * (fc + (fs - fc) * np.exp(-(v / vs) ** 2)) + fv * v
    fr = Friction(viscous=[fv, 0.0], coulomb=[fc, 0.0], static=[fs, 0.0], stribeck=[vs, vs])
    res = simulate_system(FLAT, [None, None], Hold([0.0, 0.0]), duration=1.0, dt=1e-3,
                          qd0=[v, 0.0], locked=[1], friction=fr,
                          feedforward=lambda t: np.tile([F, 0.0], (len(t), 1)))
    assert np.max(np.abs(res.qd[:, 0] - v)) < 1e-12
    assert np.isclose(res.q[-1, 0], v * 1.0, rtol=1e-9)


def test_the_simulated_hardware_has_the_same_friction():
    """twodof run's simulated robot and the engine, the same constant torque over 1 s with
    every friction term: the same trajectory (viscous, Stribeck and band included)."""
    fr = Friction(viscous=[0.4, 0.2], coulomb=[2.5, 1.2], static=[3.0, 1.5],
                  stribeck=[0.05, 0.05], band=[2e-3, 2e-3])
    u = np.array([4.0, 2.0])
    hw = SimulatedRobot(FLAT, 1e-3, friction=fr)
    q = []
    for _ in range(1000):
        q.append(hw.q.copy())
        hw.write_command(u)
    eng = simulate_system(FLAT, [None, None], Hold([0.0, 0.0]), duration=1.0, dt=1e-3,
                          qd0=[0.0, 0.0], friction=fr,
                          feedforward=lambda t: np.tile(u, (len(t), 1)))
    np.testing.assert_allclose(np.array(q), eng.q[:-1], rtol=0, atol=1e-12)
    assert eng.q[-1, 0] > 1e-2 and np.any(eng.q[:, 1] != 0.0)    # both joints did move


@pytest.mark.parametrize("kw, words", [
    ({"coulomb": [-1.0, 0.0]}, "coulomb must be >= 0"),
    ({"coulomb": [2.0, 1.0], "static": [1.0, 1.0]}, "static must be >= coulomb"),
    ({"coulomb": [1.0, 1.0], "band": [0.0, 1e-3]}, "band must be > 0"),
    ({"viscous": [np.nan, 0.0]}, "viscous must be finite"),
    ({"coulomb": [1.0, 1.0, 1.0]}, "one value per joint (2)"),
])
def test_bad_friction_is_refused(kw, words):
    with pytest.raises(FrictionError, match=words.replace("(", r"\(").replace(")", r"\)")):
        Friction(**kw).rows(1, 2)
    with pytest.raises(SimulationError, match=words.split(" (")[0]):
        _coast(Friction(**kw), duration=0.01)


@pytest.mark.parametrize("table, words", [
    ("coulomb = -1.0", "coulomb: must be >= 0"),
    ("coulomb = 2.0\nstatic = 1.0", "static must be >= coulomb"),
    ("coulomb = [1.0, 2.0]", "needs 4 values"),
    ("stiction = 1.0", "unknown key 'stiction'"),
])
def test_a_bad_friction_table_is_one_line(tmp_path, capsys, table, words):
    text = (_pkg_dir() / "scara-bench.toml").read_text()
    head, _, _ = text.partition("\n[friction]")
    f = tmp_path / "b.toml"
    f.write_text(head + "\n[friction]\n" + table + "\n")
    assert main(["simulate", str(f), "--controller", "pd", "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and words in err[0], err
