"""The printed standard deviations mean what they say: over 100 seeded closed-loop runs
with encoder quantization and noise, each base parameter's true value lies within its
3σ interval in at least 95 % of the runs."""

import numpy as np
import pytest

from identify_cases import excitation, excitation_scenario, loop_log, true_robot
from twodof import robots
from twodof.identify import regressor
from twodof.identify.estimate import estimate, prepare

RUNS = 100


@pytest.mark.slow
def test_three_sigma_intervals_cover_the_true_base_parameters_in_95_percent_of_runs(tmp_path):
    """planar2 off its description by up to 20 %, viscous friction, run by `twodof run`'s
    loop (2DOF digital at 500 Hz, the simulated robot back to back) on a 5 s Fourier
    excitation for 10 s, with an encoder of 2^18 counts per turn (2.4e-5 rad, rounded)
    plus 1e-5 rad of Gaussian noise, seeded 0..99: the controllers see the noise (it
    reaches the torque), as on a real robot. For every base parameter: |β̂ − β| ≤ 3σ in
    ≥ 95 % of the runs; and σ is neither too small nor grossly conservative: the
    standard deviation of (β̂ − β)/σ over the runs is between 0.3 and 1.25 (observed:
    every parameter inside 3σ in 100 of 100 runs, standard deviations 0.68-0.81, means
    within ±0.3: the prewhitened sandwich covariance overstates the scatter by
    1.2-1.5x; with σ halved the test fails).
    Coulomb friction is left out: stiction, which its model does not have, biases the
    estimate beyond σ (README, "Identify")."""
    true = true_robot("planar2", seed=5)
    ref = excitation(true, seed=6, period=5.0, speed=1.0)
    scn = excitation_scenario(tmp_path / "exc.toml", true, ref, duration=10.0, rate=500.0,
                              sensors="counts = 262144\nnoise = 1e-5\nseed = 0",
                              friction="viscous = [2.0, 1.5]")
    reg = regressor(robots.load("planar2", "nominal"))
    z = []
    for seed in range(RUNS):
        log = loop_log(scn, rate=500.0, seed=seed)
        est = estimate(prepare(log, reg), reg)
        want = est.B.values(reg.theta(true, [2.0, 1.5], 0.0, 0.0))
        z.append((est.beta - want) / est.std)
    z = np.array(z)
    inside = np.mean(np.abs(z) <= 3, axis=0)
    assert np.all(inside >= 0.95), dict(zip(est.B.names, inside))
    spread = z.std(axis=0)
    assert np.all((spread > 0.3) & (spread < 1.25)), dict(zip(est.B.names, spread))
