"""Scenario files (twodof.sim.scenario) and the simulate/scenarios commands."""

import re

import numpy as np
import pytest

import twodof
from twodof.cli import main
from twodof.sim.scenario import ScenarioError, available, load_scenario, simulate

SHIPPED = ["ch3-example", "planar-rigid", "scara-regulation", "scara-sine", "scara-bench",
           "planar-flexible"]


def test_every_experiment_of_the_dissertation_is_shipped():
    assert sorted(set(available()) - {"ur5-pick"}) == sorted(SHIPPED)
    for name in SHIPPED:
        scn = load_scenario(name)
        assert scn.name == name and scn.figures


def test_simulate_from_python_returns_the_result(tmp_path):
    res = twodof.simulate("ch3-example", controller="2dof")
    assert res.controller == "2dof" and res.q.shape == (10001, 1)
    allres = twodof.simulate("ch3-example", controller="all")
    assert set(allres) == {"pd", "pid", "2dof"}


def test_a_copied_and_edited_scenario_runs_by_path(tmp_path):
    text = (twodof.sim.scenario._pkg_dir() / "planar-rigid.toml").read_text()
    text = text.replace('name = "planar-rigid"', 'name = "my-planar"').replace(
        "duration = 10.0", "duration = 3.0").replace("torque = [5.0, 5.0]", "torque = [9.0, 9.0]")
    text = text.replace("t = 4.0", "t = 1.0").replace("t = 6.0", "t = 2.0")
    path = tmp_path / "mine.toml"
    path.write_text(text)
    res = simulate(str(path), "pd")
    assert res.scenario == "my-planar" and res.t[-1] == 3.0
    assert "disturbance@2s" in res.phases


BASE = """
name = "x"
[robot]
model = "planar2"
[design]
mode = "regulation"
[simulation]
duration = 1.0
dt = 0.001
[reference]
kind = "lspb"
start = [0.0, 0.0]
goal = [0.5, 1.0]
tf = 0.5
[controllers.pd]
Kp = [100.0, 100.0]
Kd = [20.0, 20.0]
"""


@pytest.mark.parametrize("edit, words", [
    (lambda t: t.replace('name = "x"\n', ""), "missing key 'name'"),
    (lambda t: t.replace("duration = 1.0\n", ""), "missing key 'duration' in [simulation]"),
    (lambda t: t.replace("dt = 0.001", "dt = -0.001"), "[simulation] dt: must be > 0"),
    (lambda t: t.replace("dt = 0.001", 'dt = "fast"'), "[simulation] dt: must be a finite number"),
    (lambda t: t.replace("Kp = [100.0, 100.0]", "Kp = [100.0]"), "needs 2 values"),
    (lambda t: t.replace("Kp = [100.0, 100.0]", 'Kp = "big"'), "Kp: must be a list of numbers"),
    (lambda t: t.replace('model = "planar2"', 'model = "puma"'), "model: must be one of"),
    (lambda t: t.replace('kind = "lspb"', 'kind = "spline"'), "kind: must be one of"),
    (lambda t: t.replace("tf = 0.5", "tf = 0.5\ntypo = 1"), "unknown key 'typo' in [reference]"),
    (lambda t: t + "[[events]]\nt = 9.0\nkind = \"load\"\nmL = 1.0\nJL = 0.1\n", "after the end"),
    (lambda t: t + "[[events]]\nt = 0.5\nkind = \"load\"\nJL = 0.1\n", "missing key 'mL'"),
    (lambda t: t.replace("[controllers.pd]", "[controllers.lqg]"),
     "[controllers.lqg] unknown controller kind 'lqg'"),
    (lambda t: t.replace("[controllers.pd]", "[controllers.pd]\nkind = \"cascade-pd\""),
     "controls flexible robots"),
    (lambda t: t.replace("duration = 1.0", "duration = 1.0005"), "multiple of dt"),
    (lambda t: t.replace("tf = 0.5", "tf = 0.5\nt0 = 0.7"), "t0 < tf"),
    (lambda t: t + "[oops", "not valid TOML"),
])
def test_malformed_scenarios_name_the_problem(tmp_path, edit, words):
    path = tmp_path / "bad.toml"
    path.write_text(edit(BASE))
    with pytest.raises(ScenarioError) as info:
        load_scenario(str(path))
    assert words in str(info.value)


def test_unknown_scenario_is_named():
    with pytest.raises(ScenarioError, match="unknown scenario 'nope'; available: ch3-example"):
        load_scenario("nope")


@pytest.mark.parametrize("argv", [["simulate", "nope"], ["simulate", "{bad}"],
                                  ["simulate", "ch3-example", "--controller", "lqr"]])
def test_cli_errors_are_one_line_and_exit_2(argv, tmp_path, capsys):
    if argv[1] == "{bad}":
        p = tmp_path / "bad.toml"
        p.write_text(BASE.replace("dt = 0.001", "dt = -1.0"))
        argv = ["simulate", str(p)]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and err.startswith("twodof: error:")


def test_cli_simulate_writes_results_and_figure(tmp_path, capsys):
    assert main(["simulate", "ch3-example", "--out", str(tmp_path), "--plot"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"2dof\s+y\s+", out)
    d = tmp_path / "ch3-example"
    for c in ("pd", "pid", "2dof"):
        assert (d / f"{c}.csv").exists() and (d / f"{c}.mat").exists()
        assert (d / f"{c}_metrics.json").exists()
    assert (d / "ch3-example.png").stat().st_size > 20_000


def test_cli_scenarios_lists_them(capsys):
    assert main(["scenarios"]) == 0
    out = capsys.readouterr().out
    for name in SHIPPED:
        assert name in out


def test_batch_of_perturbed_robots_is_one_call():
    rng = np.random.default_rng(7)
    m2 = rng.uniform(1.2, 1.8, 50)
    res = simulate("planar-rigid", "2dof", params={"m2": m2}, record_every=10)
    assert res.q.shape == (50, 1001, 2)
    assert np.all(np.abs(res.e[:, -1]) < 1e-4)     # zero error for every variant


def test_saving_a_metrics_only_result_is_an_output_error(tmp_path):
    """It has no trajectories: twodof's OutputError says so (a bare ValueError before)."""
    from twodof.errors import OutputError
    res = twodof.simulate("planar-rigid", "2dof", metrics_only=True)
    with pytest.raises(OutputError, match="metrics-only result has no trajectories"):
        res.save_csv(tmp_path / "x.csv")
