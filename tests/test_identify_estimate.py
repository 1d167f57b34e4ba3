"""twodof.identify.estimate: noise-free logs give the true base parameters; the engine's
own closed-loop runs too; the weights follow each joint's noise."""

import numpy as np
import pytest

from identify_cases import FRICTION, exact_log, excitation, true_robot
from twodof import robots
from twodof.identify import regressor
from twodof.identify.estimate import Options, estimate, prepare
from twodof.identify.logs import Log


def _truth(est, reg, robot, name):
    return est.B.values(reg.theta(robot, *FRICTION[name]))


@pytest.mark.parametrize("name", ["planar2", "scara4", "ur5"])
def test_a_noise_free_log_gives_base_parameters_and_friction_to_1e6(name):
    """A "true" robot (every inertial parameter off the description, nonzero friction and
    offsets) moved along a Fourier excitation, its log the exact samples of the motion and
    of the robot's own inverse dynamics plus friction at 1 kHz: every base parameter and
    every friction term is recovered to 1e-6 of its true value (observed: largest 4e-7,
    2e-7, 7e-7; median ~1e-8: the estimator is consistent, filtering, 5-point
    differentiation and parallel decimation add errors of order (f/f_c)⁸ and (ωT)⁴
    only, times the conditioning; the UR5 runs twodof excite's trajectory, 20 SLSQP
    iterations). The regressor is built from the description (nominal inertia; the
    kinematics are the true ones)."""
    true = true_robot(name)
    nominal = robots.load(name, "nominal")
    if name == "ur5":      # a random excitation leaves the UR5's XZ3 weak (cond 318: 2e-6)
        from twodof.identify.excitation import design_excitation
        ref = design_excitation(nominal, maxiter=20).reference
    else:
        ref = excitation(true)
    log = exact_log(true, ref, FRICTION[name])
    reg = regressor(nominal)
    est = estimate(prepare(log, reg, Options(torque="sampled")), reg)
    want = _truth(est, reg, true, name)
    assert np.all(want != 0)
    np.testing.assert_allclose(est.beta, want, rtol=1e-6, atol=0)


def test_a_closed_loop_run_of_the_engine_gives_the_base_parameters():
    """planar2 off its description by up to 20 %, with Coulomb and viscous friction, run
    by the engine (2DOF controllers digital at 1 kHz, zero-order hold, the Fourier
    excitation as reference): the log's torque is held from the sample before
    (torque="previous"); every inertial base parameter within 1e-3 of its value and the
    friction terms within 1e-2 N m (observed: 3e-4 and 1.2e-3 N m; the torque between
    samples is a hold, not a sample of a smooth torque, and the joints stick for a
    moment where they reverse; read with the wrong alignment, "held", the errors reach
    4e-2)."""
    from dataclasses import replace

    from twodof.sim.friction import Friction
    from twodof.sim.scenario import load_scenario, simulate
    true = true_robot("planar2", seed=3)
    ref = excitation(true, seed=2)
    fv, fc, _ = FRICTION["planar2"]
    text = _scenario(true, ref)
    scn = replace(load_scenario(text), friction=Friction(viscous=fv, coulomb=fc))
    res = simulate(scn, "2dof")
    log = Log(t=res.t, q=res.q, tau=res.u, joint_names=true.joint_names, origin="engine")
    reg = regressor(robots.load("planar2", "nominal"))
    est = estimate(prepare(log, reg, Options(torque="previous")), reg)
    want = est.B.values(reg.theta(true, fv, fc, 0.0))
    inertial = [k for k in range(est.B.b) if not est.B.is_friction(k)]
    np.testing.assert_allclose(est.beta[inertial], want[inertial], rtol=1e-3)
    fr = [k for k in range(est.B.b) if est.B.is_friction(k)]
    np.testing.assert_allclose(est.beta[fr], want[fr], rtol=0, atol=1e-2)


def _scenario(true, ref, tmp=None):
    import tempfile
    from pathlib import Path
    p = true.params
    over = ", ".join(f"{k} = {float(p[k])!r}" for k in ("m1", "m2", "lc1", "lc2", "J1", "J2"))
    rows = lambda m: "[" + ", ".join("[" + ", ".join(repr(float(x)) for x in r) + "]"  # noqa
                                     for r in m) + "]"
    q0 = ref.evaluate([0.0])[0][0]
    text = f"""name = "exc"
[robot]
model = "planar2"
params = {{ {over} }}
[design]
params = "nominal"
[simulation]
duration = 20.0
dt = 0.001
sample_time = 0.001
initial_q = [{float(q0[0])!r}, {float(q0[1])!r}]
[reference]
kind = "fourier"
omega = {ref.omega!r}
offset = [{float(ref.offset[0])!r}, {float(ref.offset[1])!r}]
a = {rows(ref.a)}
b = {rows(ref.b)}
[controllers.2dof]
rho = 1e11
sigma = 1e4
"""
    d = Path(tempfile.mkdtemp())
    f = d / "exc.toml"
    f.write_text(text)
    return str(f)


def test_each_joint_is_weighted_by_its_own_noise():
    """Gaussian torque noise of 0.05 N m on joint 1 and 0.5 N m on joint 2: the weighted
    least squares' σ_j (of the filtered, decimated residuals, the same filter on both)
    stand in the ratio 10 to within 15 %, and the estimate is within 4σ of the truth."""
    true = true_robot("planar2")
    log = exact_log(true, excitation(true), FRICTION["planar2"], duration=40.0)
    rng = np.random.default_rng(4)
    noisy = Log(t=log.t, q=log.q, tau=log.tau + rng.normal(size=log.tau.shape) * [0.05, 0.5],
                joint_names=log.joint_names, origin="noisy")
    reg = regressor(robots.load("planar2", "nominal"))
    est = estimate(prepare(noisy, reg, Options(torque="sampled", cutoff=20.0)), reg)
    assert est.sigma[1] / est.sigma[0] == pytest.approx(10.0, rel=0.15)
    want = _truth(est, reg, true, "planar2")
    assert np.all(np.abs(est.beta - want) < 4 * est.std)
