"""twodof excite and twodof identify from the command line: what they write is taken by
design-robot, simulate, sweep and tune; bad input is one line, exit 2, nothing written."""


import numpy as np
import pytest

from identify_cases import FRICTION, exact_log, excitation, excitation_scenario, true_robot
from twodof import robots
from twodof.cli import main

ROBOT_FILE = "planar2-identified.toml"


def run(argv, capsys):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture(scope="module")
def run_log(tmp_path_factory):
    """`twodof run` of a Fourier excitation on a planar2 off its description (±20 %), with
    viscous friction and an encoder (2^18 counts per turn, 1e-5 rad noise): its .csv."""
    d = tmp_path_factory.mktemp("run")
    true = true_robot("planar2", seed=5)
    ref = excitation(true, seed=6, period=5.0, speed=1.0)
    scn = excitation_scenario(d / "exc.toml", true, ref, duration=15.0, rate=500.0,
                              sensors="counts = 262144\nnoise = 1e-5\nseed = 3",
                              friction="viscous = [2.0, 1.5]")
    code = main(["run", str(scn), "--rate", "500", "--no-realtime", "--log", str(d / "run1")])
    assert code == 0
    return d / "run1.csv", scn, true


def test_identify_writes_a_robot_that_design_robot_simulate_sweep_and_tune_take(
        run_log, tmp_path, capsys):
    """The identified robot file loads with robots.load by path and is within 3 % of the
    true robot's base parameters (the description is off by up to 20 %); design-robot
    designs on it, the identified scenario simulates, the sweep file loads and its first
    variants run, and the design page's plant takes the file."""
    log, scn, true = run_log
    code, out, err = run(["identify", log, "--robot", "planar2", "--scenario", scn,
                          "--validate", log, "--out", tmp_path / "id"], capsys)
    assert code == 0, err
    assert "validation" in out and "simulated" in out
    files = sorted(p.name for p in (tmp_path / "id").iterdir())
    assert files == sorted([ROBOT_FILE, "planar2-identified-scenario.toml",
                            "planar2-identified-sweep.toml", "index.html",
                            "identify_torques.png", "identify_residuals.png",
                            "identify_motion.png"])
    rob = robots.load(str(tmp_path / "id" / ROBOT_FILE), "nominal")
    from twodof.identify import regressor
    from twodof.identify.base import base_parameters
    reg = regressor(robots.load("planar2", "nominal"))
    B = base_parameters(reg)
    got, want, desc = (B.values(reg.theta(r))[:4] for r in (rob, true, reg.robot))
    assert np.all(np.abs(got / want - 1) < 0.03)
    assert np.max(np.abs(desc / want - 1)) > 0.1
    code, out, err = run(["design-robot", tmp_path / "id" / ROBOT_FILE, "--rho", "1e11",
                          "--sigma", "1e4", "--out", tmp_path / "ctrl"], capsys)
    assert code == 0, err
    assert "planar2-identified" in out
    code, out, err = run(["simulate", tmp_path / "id" / "planar2-identified-scenario.toml",
                          "--controller", "2dof", "--out", tmp_path / "res"], capsys)
    assert code == 0, err
    from twodof.sweep import load_sweep, run_sweep
    spec = load_sweep(tmp_path / "id" / "planar2-identified-sweep.toml")
    assert 1 <= len(spec.parameters) <= 8
    from dataclasses import replace
    small = replace(spec, samples=2, corners=False, chunk=2)
    pytest.importorskip("pyarrow")
    store = run_sweep(small, tmp_path / "sweep")
    from twodof.sweep import summary as S
    summ = S.summarize(small, store.tables())
    assert all(cs.variants == 2 for cs in summ.controllers.values())
    from twodof.tune import model as M
    num, den, label = M.robot_plant(str(tmp_path / "id" / ROBOT_FILE), 0)
    assert den[0] == pytest.approx(M.load_robot(str(tmp_path / "id" / ROBOT_FILE)).
                                   mass_matrix(np.zeros(2))[0, 0], rel=0.2)


def _write_csv(path, t, q, tau, names=("q1", "q2"), u_names=None):
    u_names = u_names or names
    head = ["t"] + [f"q_{n}" for n in names] + [f"u_{n}" for n in u_names]
    rows = np.column_stack([t, q, tau])
    path.write_text(",".join(head) + "\n" + "\n".join(",".join(repr(float(x)) for x in r)
                                                      for r in rows) + "\n")
    return path


def _exact(tmp_path, **kw):
    true = true_robot("planar2")
    ref = excitation(true)
    log = exact_log(true, ref, FRICTION["planar2"], duration=20.0, rate=500.0)
    return log, excitation_scenario(tmp_path / "exc.toml", true, ref, 20.0, rate=500.0)


BAD = ["missing", "nan", "backwards", "short", "other-robot", "still", "unresolved",
       "swapped", "columns"]


@pytest.mark.parametrize("case", BAD)
def test_bad_input_is_one_line_exit_2_and_nothing_written(case, tmp_path, capsys):
    """Each bad log or option: one line `twodof: error: ...` naming it, exit 2, and the
    --out folder never created."""
    log, scn = _exact(tmp_path)
    t, q, tau = log.t, log.q.copy(), log.tau.copy()
    robot, extra, words = "planar2", [], ""
    p = tmp_path / "log.csv"
    if case == "missing":
        words = "cannot read the log"
    elif case == "nan":
        q[100, 1] = np.nan
        words = "'q_q2' is not finite at row 101"
    elif case == "backwards":
        t = t.copy()
        t[50] = t[49]
        words = "time does not increase at row 51"
    elif case == "short":
        t, q, tau = t[:3000], q[:3000], tau[:3000]      # 6 s of a 10 s period
        extra, words = ["--scenario", scn], "less than one period"
    elif case == "other-robot":
        robot, words = "scara4", "the log has 2 joints"
    elif case == "still":
        q[:] = q[0]
        words = "no joint moves"
    elif case == "unresolved":
        # q2 creeps at a constant speed: q2'' = 0, so ZZ2's column on joint 1 is ZZ1's
        q[:, 1] = 0.3 + 0.02 * t / t[-1]
        words = "identified only as .*: excite"
    elif case == "swapped":
        tau = tau[:, ::-1]
        words = "fit each other's dynamics"
    elif case == "columns":
        extra, words = ["--columns", "t=t; q=q_q1; tau=u_q1,u_q2"], "q names 1 columns"
    if case != "missing":
        _write_csv(p, t, q, tau)
    out_dir = tmp_path / "out"
    code, out, err = run(["identify", p, "--robot", robot, "--out", out_dir, "--torque",
                          "sampled", *extra], capsys)
    assert code == 2, (out, err)
    assert err.startswith("twodof: error: ") and err.count("\n") == 1, err
    import re
    assert re.search(words, err), err
    assert not out_dir.exists()


def test_identify_replaces_only_files_it_wrote(run_log, tmp_path, capsys):
    """A file of the user's where identify would write: refused before anything is
    written, the file untouched; identify's own files are replaced on a second run."""
    log, scn, _ = run_log
    out = tmp_path / "id"
    out.mkdir()
    mine = out / ROBOT_FILE
    mine.write_text("my notes\n")
    code, _, err = run(["identify", log, "--robot", "planar2", "--scenario", scn, "--out", out],
                       capsys)
    assert code == 2 and "twodof did not write it" in err
    assert mine.read_text() == "my notes\n" and sorted(p.name for p in out.iterdir()) == [
        ROBOT_FILE]
    mine.unlink()
    for _ in range(2):
        code, _, err = run(["identify", log, "--robot", "planar2", "--scenario", scn, "--out",
                            out], capsys)
        assert code == 0, err


def test_excite_writes_a_scenario_within_its_bounds_that_runs(tmp_path, capsys):
    """twodof excite planar2: the scenario's Fourier reference, on a grid 100 times finer
    than the optimizer's, stays within the position box, the speed and the acceleration
    bounds, starts at rest; the scenario loads and `twodof run` runs it; a second excite
    to the same file replaces it, a file of the user's is refused."""
    from twodof.sim.scenario import load_scenario
    out = tmp_path / "exc.toml"
    code, text, err = run(["excite", "planar2", "--out", out, "--period", "5", "--qd-max", "0.8",
                           "--qdd-max", "3", "--range", "0.4", "--periods", "1"], capsys)
    assert code == 0, err
    scn = load_scenario(out)
    ref = scn.reference
    tt = np.linspace(0, ref.period, 20001)
    r, rd, rdd = ref.evaluate(tt)
    half = 0.4 * np.pi
    assert np.all(np.abs(r - ref.offset) <= half * (1 + 1e-9))
    assert np.all(np.abs(rd) <= 0.8 * (1 + 1e-9)) and np.all(np.abs(rdd) <= 3 * (1 + 1e-9))
    assert np.allclose(rd[0], 0, atol=1e-12) and np.allclose(rdd[0], 0, atol=1e-12)
    assert scn.safety["action"] == "hold"
    code, _, err = run(["run", out, "--no-realtime", "--duration", "0.5", "--log",
                        tmp_path / "r"], capsys)
    assert code == 0, err
    code, _, err = run(["excite", "planar2", "--out", out, "--period", "5"], capsys)
    assert code == 0, err
    (tmp_path / "mine.toml").write_text("x = 1\n")
    code, _, err = run(["excite", "planar2", "--out", tmp_path / "mine.toml"], capsys)
    assert code == 2 and "twodof did not write it" in err
    code, _, err = run(["excite", "planar2", "--out", tmp_path / "e.toml", "--qd-max",
                        "1 2 3"], capsys)
    assert code == 2 and "--qd-max: one value or 2" in err
