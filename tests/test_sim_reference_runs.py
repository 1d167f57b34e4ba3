"""Every shipped scenario and controller gives the trajectories the engine gave
before its core was rewritten (issue 10): tests/data/reference_runs.npz holds
every 20th sample of q, q' and u of each run, recorded with the engine of
commit d11baf3 (its `_commit` entry), and the same runs of the run-time loop
against the simulated SCARA.

The bound is 1e-13 rad (q) and 1e-11 rad/s (q'): both engines integrate the
same equations with the same RK4 steps; only the order of floating-point
operations differs (hoisted constants, sparse controller banks, and since
issue 24 the planar robot's cos(q1 + q2) from the angle-sum identity), so
agreement is at rounding level: at most 1.2e-14 rad and 1.1e-12 rad/s over
these runs. The diverging rigid-2dof run on the flexible robot amplifies
rounding until it leaves the bound at the same step.
"""

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

import twodof
from twodof.runtime.run import run_scenario
from twodof.sim.scenario import available, load_scenario

REF = np.load(Path(__file__).parent / "data" / "reference_runs.npz")
EVERY = int(REF["_every"])
CASES = [(s, c) for s in available() for c in load_scenario(s).controllers
         if f"{s}/{c}/q" in REF.files]          # the scenarios the stored engine knew


def _zero_start(name):
    """The stored runs started their controllers from zero states (start = "zero"; the
    default since is "rest", tested in tests/test_sim_engine.py) and had no friction
    (scara-bench's [friction] came later, tested in tests/test_sim_friction.py)."""
    scn = load_scenario(name)
    return replace(scn, simulation=replace(scn.simulation, start="zero"), friction=None)


@pytest.mark.parametrize("scenario, controller", CASES)
def test_trajectories_equal_the_stored_reference_run(scenario, controller):
    res = twodof.simulate(_zero_start(scenario), controller, on_diverge="mark")
    key = f"{scenario}/{controller}"
    assert res.status.tolist() == REF[key + "/status"].tolist()
    q, q_ref = res.q[::EVERY], REF[key + "/q"]
    # a diverging run is compared while the arm is still in its range (|q| < 10 rad):
    # beyond, the instability amplifies rounding; its divergence time is checked below
    ok = np.all(np.abs(q_ref) < 10.0, axis=1)
    assert q.shape == q_ref.shape
    np.testing.assert_allclose(q[ok], q_ref[ok], rtol=0, atol=1e-13)
    np.testing.assert_allclose(res.qd[::EVERY][ok], REF[key + "/qd"][ok], rtol=0, atol=1e-11)
    if key + "/diverged_at" in REF.files:
        assert res.meta["diverged_at"] == pytest.approx(REF[key + "/diverged_at"].tolist())


def test_a_batch_of_variants_equals_the_stored_reference_run():
    m2 = REF["batch/planar-rigid/2dof/m2"]
    res = twodof.simulate(_zero_start("planar-rigid"), "2dof", params={"m2": m2})
    np.testing.assert_allclose(res.q[:, ::EVERY], REF["batch/planar-rigid/2dof/q"], rtol=0,
                               atol=1e-13)


@pytest.mark.parametrize("controller", ["2dof", "pd", "pid"])
def test_the_run_time_loop_equals_the_stored_reference_run(controller):
    rep, loop = run_scenario(_zero_start("scara-bench"), controller=controller,
                             realtime=False)
    log = loop.last_log
    np.testing.assert_allclose(log["q"][::EVERY], REF[f"runloop/scara-bench/{controller}/q"],
                               rtol=0, atol=1e-13)
    # u of (B.3) is w - x, two terms of ~1e5 |y| that cancel: its rounding error is
    # relative to max |u|, not to u itself
    u_ref = REF[f"runloop/scara-bench/{controller}/u"]
    np.testing.assert_allclose(log["u"][::EVERY], u_ref, rtol=0,
                               atol=1e-9 * np.max(np.abs(u_ref)))


def test_the_reference_file_names_its_commit():
    assert str(REF["_commit"]).startswith("d11baf3")
    assert len(CASES) == 16
    assert load_scenario("planar-rigid").name == "planar-rigid"
