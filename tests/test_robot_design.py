"""A whole arm at once (twodof.robot_design, `twodof design-robot`), and scenarios on arms
from a URDF."""

import json

import numpy as np
import pytest

from twodof import analysis as A
from twodof import robots
from twodof.cli import main
from twodof.ctrlfile import load_controller
from twodof.robot_design import design_robot

from test_robots_chain import planar2_urdf

pytest.importorskip("pinocchio")


@pytest.fixture(scope="module")
def ur5_design():
    return design_robot(robots.load("ur5"), 1e11, 1e4)


def test_every_joint_of_the_arm_gets_a_stable_robust_2dof_loop(ur5_design):
    assert len(ur5_design.joints) == 6 and ur5_design.all_stable
    for j in ur5_design.joints:
        lp = A.loop(j.ctrl)
        assert lp.stable and lp.S_inf < 2.0                      # (3.19)
        assert j.loops["2dof"]["S_inf"] == lp.S_inf
        # zero steady-state error to steps: k(0) = 0, h(0) = q(0) (3.36)
        assert j.ctrl.k[-1] == 0 and np.isclose(j.ctrl.h[-1], j.ctrl.q[-1], rtol=1e-12)


def test_the_pd_baseline_is_critically_damped_at_the_2dofs_slowest_pole(ur5_design):
    """H̄ s² + Kd s + Kp + Ḡ = H̄ (s + ω_c)² wherever Kp = H̄ ω_c² − Ḡ is positive."""
    for j in ur5_design.joints:
        Hb, Gb, wc = j.model.H_bar, j.model.G_bar, j.omega_c
        assert wc == pytest.approx(min(abs(j.ctrl.closed_loop_poles)))
        char = np.array([Hb, j.pd.Kd, j.pd.Kp + Gb])
        np.testing.assert_allclose(np.roots(char), [-wc, -wc], rtol=1e-6)
        assert j.pid.Ki == pytest.approx(j.pd.Kp * wc / 10)


def test_design_robot_cli_writes_one_file_per_joint_that_reads_back(tmp_path, capsys):
    urdf = tmp_path / "arm.urdf"
    p = robots.load("planar2", "nominal").params
    urdf.write_text(planar2_urdf(p))
    out = tmp_path / "ctrl"
    assert main(["design-robot", str(urdf), "--rho", "1e11", "--sigma", "1e4", "--out",
                 str(out)]) == 0
    text = capsys.readouterr().out
    assert "q1" in text and "q2" in text and "2 joints" in text
    summary = json.loads((out / "summary.json").read_text())
    assert summary["all_loops_stable"] and len(summary["files"]) == 6
    # the hand-written planar model (at the URDF's default g = 9.81) gives the same designs
    ref = design_robot(robots.load("planar2", "nominal").with_params(g=9.81), 1e11, 1e4)
    for j, name in zip(ref.joints, ("q1", "q2")):
        c = load_controller(out / f"{name}.toml")
        np.testing.assert_allclose(c.h, j.ctrl.h, rtol=1e-9)
        assert load_controller(out / f"{name}-pd.toml").Kp == pytest.approx(j.pd.Kp, rel=1e-9)
    # the same robot again into its own folder: allowed; another robot there: refused
    assert main(["design-robot", str(urdf), "--rho", "1e11", "--sigma", "1e4", "--out",
                 str(out), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["robot"] == "planar2-urdf"
    assert main(["design-robot", "ur5", "--rho", "1e11", "--sigma", "1e4", "--out",
                 str(out)]) == 2
    assert "holds the design of planar2-urdf" in capsys.readouterr().err


@pytest.mark.parametrize("argv, words", [
    (["nope.urdf"], "no such file"),
    (["nothing-known"], "no robot 'nothing-known'"),
    (["ur5", "--rho", "1 2"], "--rho: one value or 6"),
    (["ur5", "--rho", "-1"], "--rho: values must be"),
    (["ur5", "--reference", "sine"], "needs --w0"),
    (["ur5", "--lock", "x"], "--lock applies to a URDF file"),
])
def test_design_robot_refuses_bad_input_in_one_line_and_writes_nothing(argv, words, tmp_path,
                                                                       capsys):
    full = ["design-robot", *argv]
    for flag, val in (("--rho", "1e11"), ("--sigma", "1e4")):
        if flag not in full:
            full += [flag, val]
    out = tmp_path / "never"
    assert main(full + ["--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert words in err and len(err.strip().splitlines()) == 1
    assert not out.exists()


def test_a_prismatic_joint_without_limit_is_one_line_naming_it(tmp_path, capfd):
    """Issue 23: exit 2 with Pinocchio's parser's lines on stderr around "The XML stream
    does not contain a valid URDF model"; now one line (the process's stderr, fd 2)."""
    urdf = tmp_path / "arm.urdf"
    text = planar2_urdf(robots.load("planar2", "nominal").params)
    head, tail = text.split('<joint name="q2"', 1)
    tail = tail.replace('type="revolute"', 'type="prismatic"', 1)
    tail = tail[:tail.index("<limit")] + tail[tail.index("</joint>"):]
    urdf.write_text(head + '<joint name="q2"' + tail)
    assert main(["design-robot", str(urdf), "--rho", "1e11", "--sigma", "1e4", "--out",
                 str(tmp_path / "out")]) == 2
    err = capfd.readouterr().err
    assert err.startswith("twodof: error: ") and len(err.strip().splitlines()) == 1, err
    assert "joint q2: a prismatic joint needs <limit" in err


def test_a_non_empty_folder_that_is_not_a_design_is_refused(tmp_path, capsys):
    (tmp_path / "notes.txt").write_text("mine")
    assert main(["design-robot", "ur5", "--rho", "1e11", "--sigma", "1e4", "--out",
                 str(tmp_path)]) == 2
    assert "not empty" in capsys.readouterr().err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.txt"]


# ------------------------------------------------------------------ scenarios on arms

SCENARIO = """
name = "my-arm"
[robot]
urdf = "arm.urdf"
mass_scale = [1.1, 0.9]
[design]
params = "nominal"
[simulation]
duration = 5.0
dt = 0.001
initial_q = [0.2, 0.4]
[reference]
kind = "poly9"
start = [0.2, 0.4]
goal = [0.6, 0.9]
t0 = 0.5
tf = 1.5
[[events]]
t = 2.0
kind = "load"
mL = 1.0
JL = 0.1
[controllers.2dof]
rho = [1e11, 1e11]
sigma = [1e4, 1e4]
[controllers.pd]
Kp = [2000.0, 2000.0]
Kd = [200.0, 200.0]
"""


def test_a_scenario_names_a_urdf_next_to_it_and_perturbs_its_links(tmp_path):
    import twodof
    p = robots.load("planar2", "nominal").params
    (tmp_path / "arm.urdf").write_text(planar2_urdf(p))
    f = tmp_path / "my-arm.toml"
    f.write_text(SCENARIO)
    res = twodof.simulate(str(f), "all")
    m2, mpd = res["2dof"].metrics(), res["pd"].metrics()
    assert all(m.ss_end < 1e-4 for m in m2) and all(m.ss_end > 1e-4 for m in mpd)
    from twodof.sim.scenario import build_plant, load_scenario
    scn = load_scenario(str(f))
    assert build_plant(scn).params["m1"] == pytest.approx(1.1 * p["m1"])
    f.write_text(SCENARIO.replace('mass_scale = [1.1, 0.9]', 'mass_scale = [1.1]'))
    with pytest.raises(twodof.sim.scenario.ScenarioError, match="mass_scale"):
        load_scenario(str(f))
    f.write_text(SCENARIO.replace('urdf = "arm.urdf"', 'urdf = "gone.urdf"'))
    with pytest.raises(twodof.sim.scenario.ScenarioError, match="no such file"):
        load_scenario(str(f))


def test_the_ur5_pick_scenario_2dof_nulls_the_error_after_payload_and_disturbance():
    """The shipped arm scenario (6 joints, links 5-10 % off the URDF, a 2 kg payload at
    4 s, disturbances at 6 s): the 2DOF's steady-state error is below the 1e-4 band
    before each event and at the end on every joint, the PD's is above it at the end on
    every joint (it holds the payload and the disturbance only with an error)."""
    import twodof
    res = twodof.simulate("ur5-pick", "all")
    for m in res["2dof"].metrics():
        assert max(dict(m.ss_before, end=m.ss_end).values()) < 1e-4
    for m in res["pd"].metrics():
        assert m.ss_end > 1e-4


# ------------------------------------------------------------------ what design-robot prints

def _long_names_urdf(p):
    """planar2 as a URDF with joint names of 40 and 37 characters."""
    return (planar2_urdf(p).replace('name="q1"', 'name="shoulder_pitch_joint_of_the_left_arm"')
            .replace('name="q2"', 'name="elbow_pitch_joint_of_the_left_arm"'))


def test_design_robot_prints_the_pid_gains_it_promises_and_says_what_w_c_is(tmp_path, capsys):
    """Issue 23: the README promises "baseline gains" and the table showed no PID gains;
    `w_c` was unexplained. Each row's Kp, Kd, Ki are the PD and PID files' gains (to the 4
    digits printed), and the table's legend and --help say what w_c is with its
    equations."""
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(planar2_urdf(robots.load("planar2", "nominal").params))
    assert main(["design-robot", str(urdf), "--rho", "1e11", "--sigma", "1e4", "--out",
                 str(tmp_path / "ctrl")]) == 0
    out = capsys.readouterr().out
    lines = out.splitlines()
    head = next(ln for ln in lines if ln.startswith("joint "))
    cols = head.split()
    assert ["Kp", "Kd", "Ki"] == [cols[7], cols[8], cols[9]] and "(PID)" in head
    for name in ("q1", "q2"):
        row = next(ln for ln in lines if ln.startswith(name + " ")).split()
        pid = load_controller(tmp_path / "ctrl" / f"{name}-pid.toml")
        pd = load_controller(tmp_path / "ctrl" / f"{name}-pd.toml")
        assert [float(v) for v in row[7:10]] == [float(f"{g:.4g}") for g in
                                                 (pid.Kp, pid.Kd, pid.Ki)]
        assert (pd.Kp, pd.Kd) == (pid.Kp, pid.Kd)
    assert "w_c        rad/s: the magnitude of the slowest closed-loop pole" in out
    assert "Kd = 2 H_bar w_c, Kp = H_bar w_c^2 - G_bar" in out and "Ki = Kp w_c / 10" in out
    with pytest.raises(SystemExit):
        main(["design-robot", "--help"])
    helptext = " ".join(capsys.readouterr().out.split())
    assert "the magnitude of the slowest closed-loop pole of the joint's 2DOF design" in helptext


@pytest.mark.parametrize("robot, g, why", [
    ("planar2", "9.8", "the dissertation's: its printed models imply 9.8"),
    ("URDF", "9.81", "an arm from a URDF: 9.81, the standard gravity Pinocchio and ROS use")])
def test_design_robot_says_which_g_the_model_has_and_why(robot, g, why, tmp_path, capsys):
    """planar2 and scara4 have the dissertation's g = 9.8 (its Table 4.4's d3 model
    3.5 s^2 + 34.3 is 3.5 kg times 9.8); an arm from a URDF has 9.81."""
    if robot == "URDF":
        robot = str(tmp_path / "arm.urdf")
        (tmp_path / "arm.urdf").write_text(planar2_urdf(robots.load("planar2", "nominal").params))
    assert main(["design-robot", robot, "--rho", "1e11", "--sigma", "1e4", "--out",
                 str(tmp_path / "ctrl")]) == 0
    line = next(ln for ln in capsys.readouterr().out.splitlines() if ln.startswith("gravity"))
    assert f"g = {g} m/s^2 along -z of the base ({why}" in line
    assert json.loads((tmp_path / "ctrl" / "summary.json").read_text())["g"] == float(g)


def test_long_joint_names_keep_design_robots_table_aligned(tmp_path, capsys):
    """Issue 23: names past 22 characters were cut and pushed the columns out of line;
    every column now ends at the same place in every row, the names whole."""
    import re
    urdf = tmp_path / "arm.urdf"
    urdf.write_text(_long_names_urdf(robots.load("planar2", "nominal").params))
    assert main(["design-robot", str(urdf), "--rho", "1e11", "--sigma", "1e4", "--out",
                 str(tmp_path / "ctrl")]) == 0
    lines = capsys.readouterr().out.splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.startswith("joint "))
    table = lines[i:i + 3]
    assert table[1].startswith("shoulder_pitch_joint_of_the_left_arm ")
    assert table[2].startswith("elbow_pitch_joint_of_the_left_arm ")
    ends = [[m.end() for m in re.finditer(r"\S+(?= {2}|$)", ln)] for ln in table]
    ends[0] = [m.end() for m in re.finditer(r"(\(PID\)|PID \|\|S\|\|inf|\S+)(?= {2}|$)",
                                            table[0])]
    # the names left-aligned, every other column right-aligned: its end is the same
    assert len(ends[0]) == 11 and ends[1][1:] == ends[0][1:] and ends[2][1:] == ends[0][1:], \
        table


def test_design_robot_past_the_joint_limit_is_one_line_and_writes_nothing(tmp_path, capsys):
    from twodof.linearize import MAX_JOINTS
    from twodof.robots.urdf import random_chain_urdf
    urdf = tmp_path / "long.urdf"
    urdf.write_text(random_chain_urdf(MAX_JOINTS + 1, 0))
    out = tmp_path / "ctrl"
    assert main(["design-robot", str(urdf), "--rho", "1e11", "--sigma", "1e4", "--out",
                 str(out)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1
    assert f"{MAX_JOINTS + 1} joints; design-robot bounds the joint models of at most " \
           f"{MAX_JOINTS}" in err and "--lock" in err
    assert not out.exists()


def test_design_robot_tells_its_progress(tmp_path, capsys, monkeypatch):
    """The joint models' search reports to the CLI's progress lines (twodof.cli.Progress:
    the elapsed time on any stream), from the samples to the end."""
    import twodof.cli.design_robot as cli
    seen = []

    class Recording(cli.Progress):
        def __call__(self, frac):
            seen.append(frac)
            super().__call__(frac)
    monkeypatch.setattr(cli, "Progress", Recording)
    assert main(["design-robot", "ur5", "--rho", "1e11", "--sigma", "1e4", "--out",
                 str(tmp_path / "ctrl")]) == 0
    assert seen and seen[-1] == 1.0 and seen == sorted(seen) and len(set(seen)) == len(seen)


def test_weights_of_the_wrong_length_are_a_weight_error_naming_the_weight():
    """A library caller gets twodof's error class, as the command line does (a bare
    ValueError before): rho and sigma a WeightError, w0 a DesignError."""
    from twodof import designer
    from twodof.errors import DesignError, WeightError
    scara = robots.load("scara4")
    with pytest.raises(WeightError, match=r"rho must be one number or 4 \(one per joint\)"):
        design_robot(scara, [1e3, 1e3], 1.0)
    plants = [([1.0], [1.0, 0.0, 0.0])] * 2
    with pytest.raises(WeightError, match="sigma must be"):
        designer.joints(plants, 1e3, [1.0, 2.0, 3.0])
    with pytest.raises(DesignError, match="w0 must be"):
        designer.joints(plants, 1e3, 1.0, reference="sine", w0=[1.0, 2.0, 3.0])
