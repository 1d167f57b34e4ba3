"""Discretized PD and PID through every reader (issue 8): the engine, the run-time
controller (`from_digital`) and the C export all read a digital PD/PID of any
method as the controller it is, so each gives the analog controller's response
at a small sampling period.

The regression: `discretize(PD(100, 10), 1e-3, "backward")` was labelled (B.4)
with unnormalized coefficients h = [10.1, -10], k = [0.001, 0]; `from_digital`
read them as Kp = 0.1, Kd = 0.01 (1000x too small), the C export ignored k, and
a Tustin PID fed to DigitalPID ignored k[0].
"""

import shutil
import subprocess

import numpy as np
import pytest

import twodof
from twodof import robots
from twodof.control.digital import DigitalPD, DigitalPID
from twodof.control.digitize import from_digital
from twodof.export import export_c
from twodof.runtime import ControlLoop, SimulatedRobot
from twodof.sim.engine import simulate_system
from twodof.sim.references import Poly9

T = 1e-4                                        # s: ωT ≈ 2e-3 at the loops' bandwidth
PLANT = robots.load("ch3-plant", {"wr": 0.0})   # exactly 1/s^2 (3.66)
REF = Poly9([0.0], [1.0], 0.05, 0.45)
DURATION = 0.6
CASES = [(twodof.PD(400.0, 40.0), "backward", "pd"),
         (twodof.PD(400.0, 40.0), "tustin", "polynomial"),
         (twodof.PID(400.0, 200.0, 40.0, N=20.0), "tustin", "polynomial"),
         (twodof.PID(400.0, 200.0, 40.0, N=20.0), "backward", "polynomial"),
         (twodof.PID(400.0, 200.0, 40.0, N=20.0), "B.6", "pid")]


def _analog(ctrl):
    return simulate_system(PLANT, [ctrl], REF, duration=DURATION, dt=T)


@pytest.mark.parametrize("ctrl, method, kind", CASES)
def test_the_digital_kind_names_the_layout_of_the_coefficients(ctrl, method, kind):
    dc = twodof.discretize(ctrl, T, method)
    assert dc.kind == kind
    if kind in ("pd", "pid"):
        assert dc.k[0] == 1.0                     # (B.4)/(B.6) are stored normalized


def test_a_backward_pd_reads_back_its_gains():
    """The example of the issue: Kp = 100, Kd = 10 at T = 1 ms."""
    run = from_digital(twodof.discretize(twodof.PD(100, 10), 1e-3, "backward"))
    assert isinstance(run, DigitalPD) and run.Kp == pytest.approx(100) and \
        run.Kd == pytest.approx(10)


@pytest.mark.parametrize("ctrl, method, kind", CASES)
def test_engine_and_run_time_controller_give_the_analog_response(ctrl, method, kind):
    """max |q_digital - q_analog| within 0.2 % of the move: the sample-and-hold delay T/2
    at the loop's ~20 rad/s costs ~ωT/2 = 1e-3 of the response."""
    ana = _analog(ctrl)
    dc = twodof.discretize(ctrl, T, method)
    eng = simulate_system(PLANT, [dc], REF, duration=DURATION, dt=T)
    assert np.max(np.abs(eng.q - ana.q)) < 2e-3
    runner = from_digital(dc)
    if kind == "pid":
        assert isinstance(runner, DigitalPID)
    loop = ControlLoop(SimulatedRobot(PLANT, T), [runner], 1 / T, REF)
    loop.run(DURATION, realtime=False)
    # the loop's sample k applies u(k) over [kT, (k+1)T): the engine's run, sample for sample
    np.testing.assert_allclose(loop.last_log["q"][:, 0], eng.q[:-1, 0], rtol=0, atol=1e-9)


@pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")
@pytest.mark.parametrize("ctrl, method, kind", CASES)
def test_c_export_steps_like_the_run_time_controller(tmp_path, ctrl, method, kind):
    dc = twodof.discretize(ctrl, T, method)
    rng = np.random.default_rng(8)
    r, y = rng.normal(0, 1, 500), rng.normal(0, 1, 500)
    runner = from_digital(dc)
    want = np.array([runner.step(a, b) for a, b in zip(r, y)])
    h, c = export_c(dc, tmp_path, prefix="ctl")
    (tmp_path / "main.c").write_text(
        '#include <stdio.h>\n#include "ctl.h"\nint main(void){ctl_state s; double r, y;\n'
        'ctl_init(&s, 1e308);\nwhile (scanf("%lf %lf", &r, &y) == 2) printf("%.17g\\n", '
        'ctl_step(&s, r, y));\nreturn 0;}\n')
    exe = tmp_path / "ctl"
    subprocess.run(["gcc", "-std=c99", "-O2", "-ffp-contract=off", "-I", str(tmp_path),
                    str(c), str(tmp_path / "main.c"), "-o", str(exe)], check=True)
    out = subprocess.run([str(exe)], input="\n".join(f"{float(a)!r} {float(b)!r}" for a, b in zip(r, y)),
                         capture_output=True, text=True, check=True).stdout.split()
    np.testing.assert_array_equal(np.array(out, float), want)
