"""Reference trajectories (twodof.sim.references): values and derivatives."""

import numpy as np
import pytest

from twodof.sim.references import LSPB, POLY9, Hold, PerJoint, Poly9, Sine, Step, TrajectoryError


def test_poly9_has_zero_derivatives_up_to_the_fourth_at_both_ends():
    """Assumption 5.1: r', r'', r''', r'''' continuous and zero at the ends of the move."""
    assert np.polyval(POLY9, 0) == 0 and np.isclose(np.polyval(POLY9, 1), 1)
    for k in range(1, 5):
        d = np.polyder(POLY9, k)
        assert np.isclose(np.polyval(d, 0), 0) and np.isclose(np.polyval(d, 1), 0, atol=1e-9)


@pytest.mark.parametrize("ref", [Poly9([0.0, 1.0], [1.0, -0.5], 1.0, 3.0),
                                 LSPB([0.0, 0.0], [0.5, 1.0], 0.0, 2.0),
                                 LSPB([-1.0], [-0.5], 0.5, 2.5, blend=0.4),
                                 Sine([0.5, 0.4], [0.5, 0.8], phase=[0.1, 0.0], offset=[0, 1])])
def test_derivatives_are_those_of_the_position(ref):
    t = np.linspace(0, 4, 40001)
    r, rd, rdd = ref.evaluate(t)
    np.testing.assert_allclose(np.gradient(r, t, axis=0)[5:-5], rd[5:-5], atol=2e-4)
    # the second derivative is piecewise (LSPB): compare away from the blend corners
    smooth = np.ones(t.size, bool)
    if isinstance(ref, LSPB):
        T = ref.tf - ref.t0
        for c in (ref.t0, ref.t0 + ref.blend * T, ref.tf - ref.blend * T, ref.tf):
            smooth &= np.abs(t - c) > 1e-3
    np.testing.assert_allclose(np.gradient(rd, t, axis=0)[smooth][5:-5], rdd[smooth][5:-5],
                               atol=2e-3)


def test_moves_start_and_end_at_rest_at_the_set_points():
    for ref in (Poly9([0.0], [1.0], 1.0, 3.0), LSPB([0.2], [0.7], 0.0, 2.0)):
        r, rd, _ = ref.evaluate(np.array([0.0, ref.t0, ref.tf, 10.0]))
        np.testing.assert_allclose(r[:, 0], [ref.start[0], ref.start[0], ref.goal[0], ref.goal[0]])
        np.testing.assert_allclose(rd, 0, atol=1e-12)


def test_lspb_velocity_is_constant_between_the_blends():
    ref = LSPB([0.0], [1.0], 0.0, 2.0, blend=0.25)
    _, rd, rdd = ref.evaluate(np.linspace(0.6, 1.4, 9))
    np.testing.assert_allclose(rd, 1.0 / (2.0 * 0.75))
    np.testing.assert_allclose(rdd, 0.0)


def test_per_joint_and_hold_and_step():
    ref = PerJoint((Sine([0.5], [0.5]), Hold([0.3]), Step([0.0], [1.0], 2.0)))
    r, _, _ = ref.evaluate(np.array([0.0, np.pi, 3.0]))
    np.testing.assert_allclose(r, [[0, 0.3, 0], [0.5, 0.3, 1], [0.5 * np.sin(1.5), 0.3, 1]])
    assert ref.n == 3 and ref.end_time() == np.inf


@pytest.mark.parametrize("bad", [lambda: Poly9([0], [1], 2.0, 1.0), lambda: LSPB([0], [1], 0, 2, blend=0.7),
                                 lambda: Poly9([0, 0], [1], 0, 1), lambda: Sine([np.nan], [1])])
def test_inconsistent_references_are_named(bad):
    with pytest.raises(TrajectoryError):
        bad()


def _fourier():
    from twodof.sim.references import Fourier
    return Fourier(omega=2 * np.pi / 5, offset=[0.2, -0.4],
                   a=[[0.3, -0.1, 0.05], [0.0, 0.4, -0.2]],
                   b=[[0.1, 0.2, -0.15], [-0.3, 0.0, 0.1]])


def test_fourier_derivatives_are_those_of_the_position_and_it_repeats_every_period():
    """Swevers' series (3): r' and r'' against finite differences of r (independent of the
    closed forms), and r(t + 2π/ω_f) = r(t)."""
    ref = _fourier()
    t = np.linspace(0, 10, 100001)
    r, rd, rdd = ref.evaluate(t)
    np.testing.assert_allclose(np.gradient(r, t, axis=0)[5:-5], rd[5:-5], atol=1e-7)
    np.testing.assert_allclose(np.gradient(rd, t, axis=0)[5:-5], rdd[5:-5], atol=1e-6)
    r2 = ref.evaluate(t + ref.period)
    for x, y in zip(r2, (r, rd, rdd)):
        np.testing.assert_allclose(x, y, atol=1e-12)
    assert ref.end_time() == np.inf and ref.n == 2


def test_fourier_speed_amplitudes_are_the_coefficients():
    """r' = Σ a_l cos(l ω t) + b_l sin(l ω t): at t = 0 it is Σ a_l, a quarter period of
    the first harmonic alone later Σ b_l sin(l π / 2)."""
    from twodof.sim.references import Fourier
    ref = _fourier()
    _, rd0, _ = ref.evaluate([0.0])
    np.testing.assert_allclose(rd0[0], ref.a.sum(axis=1), atol=1e-15)
    one = Fourier(omega=1.0, offset=[0.0], a=[[0.0]], b=[[2.0]])
    _, rd, _ = one.evaluate([np.pi / 2])
    assert rd[0, 0] == pytest.approx(2.0, abs=1e-15)


@pytest.mark.parametrize("kw, words", [
    (dict(omega=0.0), "omega"), (dict(omega=float("nan")), "omega"),
    (dict(a=[[0.1, 0.2]]), "one row"), (dict(b=[[0.1], [0.2]]), "same number"),
    (dict(a=[[0.1, float("inf")], [0, 0]]), "finite")])
def test_inconsistent_fourier_references_are_named(kw, words):
    from twodof.sim.references import Fourier
    args = dict(omega=1.0, offset=[0.0, 0.0], a=[[0.1, 0.2], [0.0, 0.1]],
                b=[[0.0, 0.1], [0.2, 0.0]])
    args.update(kw)
    with pytest.raises(TrajectoryError, match=words):
        Fourier(**args)
