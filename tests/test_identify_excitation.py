"""twodof.identify.excitation: the optimized Fourier excitation lowers the condition
number, keeps its bounds between the optimizer's grid points and starts at rest; its
scenario table is parsed with one-line errors."""

import numpy as np
import pytest

from twodof import robots
from twodof.identify import regressor
from twodof.identify.base import base_parameters
from twodof.identify.excitation import design_excitation, limits_for
from twodof.sim.scenario import ScenarioError, load_scenario


@pytest.mark.parametrize("name", ["planar2", "scara4"])
def test_the_excitation_lowers_the_condition_number_within_its_bounds(name):
    """cond of the RMS-scaled base regressor over a period, recomputed here from the
    reference on a 4000-point grid with sign() for Coulomb friction (not the optimizer's
    tanh and its 60-point grid): well below the random start's, and every bound held on
    that grid, with r' = r'' = 0 at t = 0."""
    r = robots.load(name, "nominal")
    lim = limits_for(r, qd_max=[1, 1, 0.3, 1][:r.n], qdd_max=[5, 5, 2, 5][:r.n])
    exc = design_excitation(r, limits=lim)
    ref = exc.reference
    t = np.linspace(0, ref.period, 4000, endpoint=False)
    q, qd, qdd = ref.evaluate(t)
    assert np.all(np.abs(q - lim.center) <= lim.hi - lim.center)
    assert np.all(np.abs(qd) <= lim.qd) and np.all(np.abs(qdd) <= lim.qdd)
    np.testing.assert_allclose(qd[0], 0, atol=1e-12)
    np.testing.assert_allclose(qdd[0], 0, atol=1e-12)
    reg = regressor(r)
    B = base_parameters(reg)
    from twodof.identify.base import random_states
    Wr = B.columns(reg.matrix(*random_states(reg, {}, 300, seed=1))).reshape(-1, B.b)
    D = 1.0 / np.sqrt(np.mean(Wr ** 2, axis=0))
    sv = np.linalg.svd(B.columns(reg.matrix(q, qd, qdd)).reshape(-1, B.b) * D,
                       compute_uv=False)
    cond = sv[0] / sv[-1]
    assert cond < 0.3 * exc.cond_start
    assert cond == pytest.approx(exc.cond, rel=0.5)


def test_bounds_come_from_a_scenarios_safety_and_are_checked(tmp_path):
    r = robots.load("planar2", "nominal")
    lim = limits_for(r, {"q_min": (-1.0, -0.5), "q_max": (1.0, 0.5), "qd_max": (2.0, 2.0)},
                     span=1.0)
    np.testing.assert_allclose(lim.lo, [-1.0, -0.5])
    np.testing.assert_allclose(lim.qd, [1.6, 1.6])           # 0.8 of [safety] qd_max
    from twodof.identify import IdentifyError
    with pytest.raises(IdentifyError, match="--range"):
        limits_for(r, span=1.5)
    with pytest.raises(IdentifyError, match="--harmonics"):
        design_excitation(r, harmonics=0)


@pytest.mark.parametrize("table, words", [
    ('omega = 1.0\noffset = [0.0, 0.0]\na = [[0.1], [0.2]]\nb = [[0.1]]', "b: must be 2 lists"),
    ('omega = 1.0\noffset = [0.0, 0.0]\na = [[0.1], [0.2, 0.3]]\nb = [[0.1], [0.2]]',
     "same number of harmonics"),
    ('omega = -1.0\noffset = [0.0, 0.0]\na = [[0.1], [0.2]]\nb = [[0.1], [0.2]]', "omega"),
    ('omega = 1.0\noffset = [0.0, 0.0]\na = [[0.1], [0.2]]\nb = [[0.1], [0.2]]\nc = 1',
     "unknown key 'c'")])
def test_a_malformed_fourier_reference_is_named(tmp_path, table, words):
    p = tmp_path / "s.toml"
    p.write_text(f'name = "s"\n[robot]\nmodel = "planar2"\n[design]\n[simulation]\n'
                 f'duration = 1.0\ndt = 0.001\n[reference]\nkind = "fourier"\n{table}\n'
                 '[controllers.2dof]\nrho = 1e11\nsigma = 1e4\n')
    with pytest.raises(ScenarioError, match=words) as e:
        load_scenario(p)
    assert "\n" not in str(e.value)
