"""The simulation engine (twodof.sim.engine): against independent linear
simulations, batches, saturation, locked joints, divergence, files."""

import json

import numpy as np
import pytest
import scipy.io
from scipy import signal
from scipy.integrate import solve_ivp

import twodof
from twodof import robots
from twodof.control.linear import joint_ss
from twodof.control.digitize import discretize
from twodof.linearize import joint_models
from twodof.sim.engine import Event, SimulationDiverged, SimulationError, simulate_system
from twodof.sim.references import LSPB, Hold, Poly9


@pytest.fixture(scope="module")
def double_integrator():
    """The chapter-3 plant with its poles frozen at the origin: exactly 1/s^2 (3.66)."""
    return robots.load("ch3-plant", {"wr": 0.0})


@pytest.fixture(scope="module")
def table_3_1():
    return twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4)


def test_analog_loop_equals_lsim_of_T(double_integrator, table_3_1):
    """On a linear plant the nonlinear engine must give y = T r with T = c q/delta (3.7),
    simulated independently by scipy.signal.lsim."""
    ref = Poly9([0.0], [1.0], 1.0, 3.0)
    res = simulate_system(double_integrator, [table_3_1], ref, duration=5.0, dt=1e-3)
    lp = twodof.loop(table_3_1)
    # lsim interpolates its input linearly: give it a 10x finer grid than the engine's
    fine = np.linspace(0.0, 5.0, 50001)
    r = ref.evaluate(fine)[0][:, 0]
    _, y, _ = signal.lsim((lp.T.num, lp.T.den), r, fine)
    np.testing.assert_allclose(res.q[:, 0], y[::10], atol=1e-9)
    # and u = (a q / delta) r (3.10); U feeds r through with a gain of ~1e4, which turns
    # lsim's input interpolation error (~1e-9 on the fine grid) into ~1e-5 on u
    _, u, _ = signal.lsim((lp.U.num, lp.U.den), r, fine)
    np.testing.assert_allclose(res.u[:, 0], u[::10], atol=2e-5 * np.max(np.abs(u)))


def test_disturbance_response_equals_lsim(double_integrator, table_3_1):
    """An input step Td of 2 at 1 s (the chapter-3 disturbance): y = -(c k / delta) Td."""
    res = simulate_system(double_integrator, [table_3_1], Hold([0.0]), duration=4.0, dt=1e-3,
                          events=[Event(1.0, "disturbance", {"torque": [2.0]})])
    lp = twodof.loop(table_3_1)
    td = np.where(res.t >= 1.0, 2.0, 0.0)
    _, y, _ = signal.lsim((twodof.poly.mul(lp.c, lp.k), lp.delta), td, res.t, interp=False)
    np.testing.assert_allclose(res.q[:, 0], -y, atol=1e-9)


def test_digital_loop_equals_the_exact_sampled_recurrence(double_integrator, table_3_1):
    """ZOH at T = 1 ms on 1/s^2: the plant's exact discretization (RK4 is exact for a double
    integrator under constant u) closed with the Tustin controller's difference equations."""
    T = 1e-3
    dc = discretize(table_3_1, T, "tustin")
    ref = Poly9([0.0], [1.0], 0.2, 1.2)
    res = simulate_system(double_integrator, [dc], ref, duration=2.0, dt=T)
    Ad, Bd, *_ = signal.cont2discrete((np.array([[0, 1], [0, 0.0]]), np.array([[0], [1.0]]),
                                       np.eye(2), np.zeros((2, 1))), T, "zoh")
    k, q, h = dc.k / dc.k[0], dc.q / dc.k[0], dc.h / dc.k[0]
    N = res.t.size
    x = np.zeros(2)
    rs = ref.evaluate(res.t)[0][:, 0]
    ys, us, ws, xs = np.zeros(N), np.zeros(N), np.zeros(N), np.zeros(N)
    for i in range(N - 1):
        ys[i] = x[0]
        # (B.3): w = (q/k) r, x = (h/k) y, u = w - x
        ws[i] = q[0] * rs[i] + q[1] * rs[i - 1] * (i >= 1) + q[2] * rs[i - 2] * (i >= 2) \
            - k[1] * ws[i - 1] * (i >= 1) - k[2] * ws[i - 2] * (i >= 2)
        xs[i] = h[0] * ys[i] + h[1] * ys[i - 1] * (i >= 1) + h[2] * ys[i - 2] * (i >= 2) \
            - k[1] * xs[i - 1] * (i >= 1) - k[2] * xs[i - 2] * (i >= 2)
        us[i] = ws[i] - xs[i]
        x = Ad @ x + Bd[:, 0] * us[i]
    ys[-1] = x[0]
    np.testing.assert_allclose(res.q[:, 0], ys, atol=1e-10)
    np.testing.assert_allclose(res.u[1:, 0], us[:-1], atol=1e-7 * np.max(np.abs(us)))


def test_planar_rigid_agrees_with_a_tight_solve_ivp():
    """The closed loop of fig. 4.6 (2DOF, load at 4 s, 5 N m at 6 s), integrated
    independently by scipy's DOP853 at rtol 1e-11, the controllers starting at rest: the
    states of each joint's (A, B, C, D) with A x = 0 (w = 0: q0 = r0 = 0) and C x = G_j(0),
    solved here from the joint's own state-space form."""
    r = robots.load("planar2", "real")
    ctrls = [twodof.lqr_2dof(*m, 1e11, 1e4) for m in joint_models(robots.load("planar2", "nominal"))]
    ref = LSPB([0, 0], [0.5, 1.0], 0, 2)
    ev = [Event(4, "load", {"mL": 0.6, "JL": 3}), Event(6, "disturbance", {"torque": [5, 5]})]
    res = simulate_system(r, ctrls, ref, duration=8.0, dt=1e-3, events=ev)
    js = [joint_ss(c.h, c.q, c.k) for c in ctrls]

    def f(t, x, rob, td):
        qv, qd, xc = x[:2], x[2:4], x[4:].reshape(2, 2)
        rr, rd, _ = ref.evaluate(np.array([t]))
        u = np.array([js[j].C[0] @ xc[j] + js[j].D[0] @ [rr[0, j], rd[0, j], qv[j], qd[j]]
                      for j in range(2)])
        dxc = np.array([js[j].A @ xc[j] + js[j].B @ [rr[0, j], rd[0, j], qv[j], qd[j]]
                        for j in range(2)])
        return np.concatenate([qd, rob.forward_dynamics(qv, qd, u, td), dxc.ravel()])
    x = np.zeros(8)
    G0 = r.gravity(np.zeros(2))
    for j in range(2):
        K = np.vstack([js[j].A, js[j].C])
        x[4 + 2 * j:6 + 2 * j] = np.linalg.lstsq(K, np.r_[0.0, 0.0, G0[j]], rcond=None)[0]
    loaded = r.with_load(0.6, 3)
    for (a, b), rob, td in (((0, 2), r, [0, 0]), ((2, 4), r, [0, 0]), ((4, 6), loaded, [0, 0]),
                            ((6, 8), loaded, [5.0, 5.0])):
        sol = solve_ivp(f, (a, b), x, args=(rob, np.array(td, float)), method="DOP853",
                        rtol=1e-11, atol=1e-12, dense_output=True)
        x = sol.y[:, -1]
        sel = (res.t >= a) & (res.t <= b)
        np.testing.assert_allclose(res.q[sel], sol.sol(res.t[sel])[:2].T, atol=2e-8)


def test_batch_equals_one_run_per_variant():
    r = robots.load("planar2", "real")
    ctrls = [twodof.PD(2000, 200)] * 2
    ref = LSPB([0, 0], [0.5, 1.0], 0, 1)
    m2 = np.array([1.2, 1.5, 1.9])
    batch = simulate_system(r.with_params(m2=m2), ctrls, ref, duration=2.0, dt=1e-3,
                            record_every=10)
    assert batch.q.shape == (3, 201, 2)
    for i, m in enumerate(m2):
        one = simulate_system(r.with_params(m2=float(m)), ctrls, ref, duration=2.0, dt=1e-3,
                              record_every=10)
        np.testing.assert_allclose(batch.q[i], one.q, rtol=0, atol=1e-13)


def test_torque_limit_is_respected(double_integrator, table_3_1):
    res = simulate_system(double_integrator, [table_3_1], Poly9([0.0], [1.0], 0.5, 1.0),
                          duration=3.0, dt=1e-3, torque_limit=4.0)
    assert np.max(np.abs(res.u)) <= 4.0 + 1e-12
    # the move saturates both ways: accelerating at +4, braking at -4
    assert np.isclose(res.u.max(), 4.0) and np.isclose(res.u.min(), -4.0)


def test_a_feed_forward_torque_reaches_a_digital_controllers_plant(double_integrator):
    """Digital PD 100 + 20 s (B.4) on 1/s² with a constant feed-forward torque of 2 N m:
    at rest the PD balances it, Kp (r − q) + 2 = 0 with r = 0, so q = 2/Kp = 0.02."""
    from twodof.control.digitize import digital_pd
    res = simulate_system(double_integrator, [digital_pd(100.0, 20.0, 1e-3)], Hold([0.0]),
                          duration=10.0, dt=1e-3,
                          feedforward=lambda t: np.full((len(t), 1), 2.0))
    assert np.isclose(res.q[-1, 0], 2.0 / 100.0, rtol=1e-6)


def test_iae_is_the_trapezoid_integral_of_the_recorded_error(double_integrator, table_3_1):
    """The engine accumulates ∫|e| dt step by step; every step recorded, numpy's trapezoid
    rule over the recorded |r − q| must give the same number. The run ends in the middle
    of the move, where |e| is not 0: a rectangle rule differs from the trapezoid by
    dt |e(end)|/2 (it telescopes), which a run ending at rest would hide."""
    res = simulate_system(double_integrator, [table_3_1], Poly9([0.0], [1.0], 0.5, 1.5),
                          duration=1.0, dt=1e-3)
    assert abs(res.e[-1, 0]) > 1e-3 * np.max(np.abs(res.e))
    assert np.isclose(res.metrics_data.iae[0, 0], np.trapezoid(np.abs(res.e[:, 0]), res.t),
                      rtol=1e-12)


def test_locked_joints_do_not_move():
    r = robots.load("scara4", "nominal")
    ctrls = [twodof.PD(4000, 100), twodof.PD(2800, 70), None, None]
    res = simulate_system(r, ctrls, LSPB([0.0] * 4, [0.5, 0.5, 0.0, 0.0], 0, 1), duration=2.0,
                          dt=1e-3, locked=(2, 3))
    assert np.all(res.q[:, 2:] == 0) and np.all(res.qd[:, 2:] == 0)
    assert abs(res.q[-1, 0] - 0.5) < 1e-3


def test_unstable_loop_is_reported_with_time_and_joint(double_integrator):
    """Positive feedback on 1/s^2 (delta = s^2 - 50 s - 100): the run must stop with a
    clear error, not return garbage."""
    neg = twodof.PolynomialController(h=[-50.0, -100.0], q=[-50.0, -100.0], k=[1.0], name="x")
    with pytest.raises(SimulationDiverged, match=r"diverged at t = 0\.\d+ s on joint y"):
        simulate_system(double_integrator, [neg], Hold([0.1]), duration=30.0, dt=1e-3, q0=[0.0])


def test_a_diverging_variant_can_be_marked_instead(double_integrator):
    neg = twodof.PolynomialController(h=[-50.0, -100.0], q=[-50.0, -100.0], k=[1.0], name="x")
    res = simulate_system(double_integrator, [neg], Hold([0.1]), duration=3.0, dt=1e-3,
                          q0=[0.0], on_diverge="mark")
    assert res.status.tolist() == [1]


@pytest.mark.parametrize("kw, msg", [(dict(dt=-1e-3), "dt"), (dict(duration=0.0), "duration"),
                                     (dict(record_every=0), "record_every"),
                                     (dict(events=[Event(99, "load")]), "outside"),
                                     (dict(torque_limit=-1.0), "torque limits")])
def test_bad_setups_are_named(double_integrator, table_3_1, kw, msg):
    args = dict(duration=2.0, dt=1e-3)
    args.update(kw)
    with pytest.raises(SimulationError, match=msg):
        simulate_system(double_integrator, [table_3_1], Hold([0.0]), **args)


def test_an_unknown_event_kind_is_refused_when_the_event_is_made():
    from twodof.sim.events import EventError
    with pytest.raises(EventError, match="unknown event kind 'explode'"):
        Event(1, "explode")


def test_results_save_csv_mat_and_metrics(tmp_path, double_integrator, table_3_1):
    res = simulate_system(double_integrator, [table_3_1], Poly9([0.0], [1.0], 0.5, 1.5),
                          duration=3.0, dt=1e-3, events=[Event(2.0, "disturbance",
                                                               {"torque": [1.0]})])
    res.save_csv(tmp_path / "r.csv")
    res.save_mat(tmp_path / "r.mat")
    res.save_metrics(tmp_path / "m.json")
    data = np.genfromtxt(tmp_path / "r.csv", delimiter=",", names=True)
    np.testing.assert_allclose(data["q_y"], res.q[:, 0], rtol=1e-11, atol=1e-14)
    mat = scipy.io.loadmat(tmp_path / "r.mat")
    np.testing.assert_allclose(mat["q"][:, 0], res.q[:, 0])
    np.testing.assert_allclose(mat["e"], res.e)
    m = json.loads((tmp_path / "m.json").read_text())
    assert set(m["joints"]["y"]) == {"max_abs_e", "iae", "peak_u", "ss_before", "ss_end",
                                     "settling", "at_limit"}
    assert "disturbance@2s" in m["joints"]["y"]["ss_before"]
    assert not list(tmp_path.glob(".*tmp"))          # atomic writes leave no temporaries


def test_csv_written_in_chunks_is_the_same_file(tmp_path, double_integrator, table_3_1,
                                                monkeypatch):
    """save_csv formats a bounded number of rows at a time (a 10^8-sample run was killed
    for memory while formatting all at once); the chunk edges must not show."""
    from twodof.sim import results
    res = simulate_system(double_integrator, [table_3_1], Poly9([0.0], [1.0], 0.5, 1.5),
                          duration=1.0, dt=1e-3)
    res.save_csv(tmp_path / "whole.csv")
    monkeypatch.setattr(results, "CSV_CHUNK", 7)     # 1001 rows in 143 chunks
    res.save_csv(tmp_path / "chunks.csv")
    whole = (tmp_path / "whole.csv").read_text()
    assert whole == (tmp_path / "chunks.csv").read_text()
    assert whole.count("\n") == 1 + res.t.size


# ------------------------------------------------------------------ starting at rest

def _planar_2dof(T=None):
    models = joint_models(robots.load("planar2", "nominal"))
    ctrls = [twodof.lqr_2dof(*m, 1e11, 1e4) for m in models]
    return ctrls if T is None else [discretize(c, T, "tustin") for c in ctrls]


@pytest.mark.parametrize("T", [None, 1e-3])
def test_controllers_start_holding_the_robot_where_it_is(T):
    """start = "rest": held at q0 under gravity from t = 0 (the reference at q0), the
    2DOF loop has nothing to correct: |e| stays at rounding level and u(0) is the real
    robot's G(q0). With zero controller states the same run starts with a transient of
    millimetres: the difference the option makes."""
    real = robots.load("planar2", "real")
    q0 = np.array([0.3, 0.5])
    G = real.gravity(q0)
    kw = dict(duration=2.0, dt=1e-3, q0=q0)
    rest = simulate_system(real, _planar_2dof(T), Hold(q0), **kw)
    zero = simulate_system(real, _planar_2dof(T), Hold(q0), start="zero", **kw)
    assert np.abs(rest.e).max() < 1e-9
    np.testing.assert_allclose(rest.u[0], G, rtol=1e-9)
    assert np.abs(zero.e).max() > 1e-4


def test_a_pid_starts_at_rest_too_and_each_variant_holds_its_own_weight():
    """The PID's integrator holds G(q0) of each batch member (m2 varies)."""
    base = robots.load("planar2", "real")
    m2 = np.array([1.2, 1.5, 1.8])
    real = base.with_params(m2=m2)
    q0 = np.array([0.2, -0.4])
    pid = [twodof.PID(2000.0, 1000.0, 200.0)] * 2
    res = simulate_system(real, pid, Hold(q0), duration=1.0, dt=1e-3, q0=q0)
    assert np.abs(res.e).max() < 1e-9
    for v in range(3):
        np.testing.assert_allclose(res.u[v, 0], base.with_params(m2=m2[v]).gravity(q0),
                                   rtol=1e-9)


def test_start_must_be_rest_or_zero(double_integrator, table_3_1):
    with pytest.raises(SimulationError, match="start must be"):
        simulate_system(double_integrator, [table_3_1], Hold([0.0]), duration=1.0,
                        start="warm")


def test_the_run_time_loop_starts_at_rest_as_the_simulation_does():
    """`twodof run` resets its digital controllers to hold the robot at q0: the first
    command is G(q0) of the real robot, and the error before the move stays at rounding
    level (planar-rigid: gravity on both joints)."""
    from dataclasses import replace

    from twodof.runtime.run import run_scenario
    from twodof.sim.references import Hold
    from twodof.sim.scenario import build_plant, load_scenario
    scn = load_scenario("planar-rigid")
    q0 = np.array([0.3, 0.5])
    scn = replace(scn, reference=Hold(q0), events=(),
                  simulation=replace(scn.simulation, initial_q=q0, duration=1.0))
    rep, loop = run_scenario(scn, controller="2dof", realtime=False)
    log = loop.last_log
    np.testing.assert_allclose(log["u"][0], build_plant(scn).gravity(q0), rtol=1e-9)
    assert np.abs(log["r"] - log["q"]).max() < 1e-9


def test_a_long_run_samples_its_reference_chunk_by_chunk_with_the_same_result(monkeypatch):
    """Runs beyond REF_CHUNK steps never hold the whole half-step reference (1e8 steps of
    it are 13 GB): with a chunk of 700 steps the result is the one of a single chunk."""
    from twodof.sim import engine
    r = robots.load("planar2", "real")
    ref = LSPB([0, 0], [0.5, 1.0], 0, 2)
    ev = [Event(1.5, "disturbance", {"torque": [5, 5]})]
    kw = dict(duration=3.0, dt=1e-3, events=ev, record_every=10)
    one = simulate_system(r, _planar_2dof(), ref, **kw)
    monkeypatch.setattr(engine, "REF_CHUNK", 700)
    many = simulate_system(r, _planar_2dof(), ref, **kw)
    np.testing.assert_array_equal(many.q, one.q)
    np.testing.assert_allclose(many.r, one.r, rtol=0, atol=1e-15)
    assert many.metrics()[0] == one.metrics()[0]


def test_a_recording_larger_than_half_the_memory_is_refused_before_it_starts(monkeypatch):
    from twodof.sim import engine
    monkeypatch.setattr(engine, "_memory_budget", lambda: 1e5)
    with pytest.raises(SimulationError, match="record fewer samples"):
        simulate_system(robots.load("planar2"), _planar_2dof(), Hold([0, 0]), duration=10.0)
    res = simulate_system(robots.load("planar2"), _planar_2dof(), Hold([0, 0]), duration=10.0,
                          metrics_only=True)
    assert res.metrics()[0].max_abs_e < 1e-9
