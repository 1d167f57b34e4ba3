"""The error contract of the command line (issue 9): every fault the adversarial
pass found, each as its own test named after it. Every one must end in exit
status 2 (130 for Ctrl-C) with one line naming the field or argument, and no
traceback; and the public API raises the library's exception types."""

import math
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

import twodof
from twodof.cli import main
from twodof.errors import TwoDOFError
from twodof.sim.scenario import _pkg_dir

PLANAR = (_pkg_dir() / "planar-rigid.toml").read_text()
DESIGN = ["--num", "1", "--den", "1 0 0", "--rho", "1e11", "--sigma", "1e4"]


def one_line(argv, capsys, words, code=2):
    got = main(argv)
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert got == code, err
    assert len(lines) == 1 and "Traceback" not in err, err
    assert words in lines[0], lines[0]
    return lines[0]


def scenario(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return str(p)


@pytest.fixture(autouse=True)
def _in_tmp(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)          # default outputs (results/, report/) land here


# ------------------------------------------------------------------ start-up and signals

_SITECUSTOMIZE = """
import os, signal, sys
_at, _sig = os.environ["TWODOF_TEST_SIGNAL_AT"], getattr(signal, os.environ["TWODOF_TEST_SIGNAL"])
def _hook(event, args):
    if event == "import" and args[0] == _at:
        os.kill(os.getpid(), _sig)
sys.addaudithook(_hook)
"""

# the program's start-up, in order: the command line's own modules, the heavy imports
# held by main(), then the command (the signal is then an ordinary KeyboardInterrupt)
_START_UP = ["argparse", "json", "twodof._text", "numpy", "scipy.linalg", "numba",
             "twodof.sim.engine", "twodof.design"]
_ENTRIES = {"python -m twodof.cli": ["-m", "twodof.cli"], "python -m twodof": ["-m", "twodof"],
            "console script": ["-c", "import sys; from twodof._start import main; "
                                     "sys.exit(main())"]}


def _child_env(tmp_path, **extra):
    """An environment whose interpreter runs tests/_sitecustomize's hook first (the
    PYTHONPATH the test run has, e.g. a mutated src/, stays behind it)."""
    import os
    site = tmp_path / "site"
    site.mkdir(exist_ok=True)
    (site / "sitecustomize.py").write_text(_SITECUSTOMIZE)
    env = dict(os.environ, **extra)
    env["PYTHONPATH"] = os.pathsep.join(p for p in (str(site), env.get("PYTHONPATH")) if p)
    return env


_SIGNALS = {"SIGINT": (130, "twodof: interrupted"), "SIGTERM": (143, "twodof: terminated")}
# every import of the start-up for one entry and SIGINT; the other entries and SIGTERM at
# the first of the command line's imports and at the heavy ones
_CASES = ([("python -m twodof.cli", "SIGINT", at) for at in _START_UP]
          + [(e, sig, at) for e in _ENTRIES for sig in _SIGNALS for at in ("argparse", "numba")
             if (e, sig) != ("python -m twodof.cli", "SIGINT")])


@pytest.mark.parametrize("entry,sig,at", _CASES)
def test_a_signal_at_any_import_of_start_up_is_one_line(tmp_path, entry, sig, at):
    """Issue 23: SIGINT in the first 50-300 ms was a KeyboardInterrupt traceback (it landed
    in the command line's own imports, before main() held it). The signal is sent by the
    child itself at the moment it starts importing `at` (an audit hook): the same instant
    on a fast and a slow machine."""
    p = subprocess.run([sys.executable, *_ENTRIES[entry], "design", *DESIGN],
                       env=_child_env(tmp_path, TWODOF_TEST_SIGNAL_AT=at,
                                      TWODOF_TEST_SIGNAL=sig),
                       capture_output=True, text=True, timeout=300)
    code, line = _SIGNALS[sig]
    assert "Traceback" not in p.stderr, p.stderr
    assert (p.returncode, p.stderr.strip().splitlines()) == (code, [line]), p.stderr


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc/PID/status")
@pytest.mark.parametrize("delay", [0.0, 0.05, 0.3])
def test_ctrl_c_during_start_up_is_one_line(delay):
    """A real Ctrl-C while the program starts, sent once twodof's first line has held the
    signals: the child's /proc status shows SIGTERM caught (Python's own start-up does
    not catch it), so the verdict does not depend on how fast the interpreter starts.
    A signal before that instant is Python's own (its start-up, `site`), which no
    program can handle."""
    p = subprocess.Popen([sys.executable, "-m", "twodof", "simulate", "planar-rigid",
                          "--out", "startup-test"], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    term_bit = 1 << (signal.SIGTERM - 1)
    while p.poll() is None:
        try:
            with open(f"/proc/{p.pid}/status") as f:
                cgt = next(int(x.split()[1], 16) for x in f if x.startswith("SigCgt:"))
        except (OSError, StopIteration):
            break
        if cgt & term_bit:
            break
        time.sleep(0.001)
    time.sleep(delay)
    p.send_signal(signal.SIGINT)
    out, err = p.communicate(timeout=300)
    assert "Traceback" not in err
    if p.returncode != 0:                 # the run may have finished before the signal
        assert p.returncode == 130 and err.strip().splitlines()[-1] == "twodof: interrupted"


def test_main_leaves_the_callers_signal_handlers_as_it_found_them(tmp_path, capsys):
    """Issue 23: pytest ignored SIGTERM inside the README-examples test and kept starting
    examples: main() left its own SIGTERM handler installed in the caller's process."""
    def mine(signum, frame):
        pass
    old = {s: signal.signal(s, mine) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        for argv in (["design", *DESIGN], ["design", "--foo"],
                     ["run", "scara-bench", "--duration", "0.05", "--no-realtime", "--log",
                      str(tmp_path / "r")]):
            main(argv)
            assert signal.getsignal(signal.SIGINT) is mine, argv
            assert signal.getsignal(signal.SIGTERM) is mine, argv
    finally:
        for s, h in old.items():
            signal.signal(s, h)
    capsys.readouterr()


def test_a_test_run_that_called_main_still_stops_on_sigterm(tmp_path):
    """The same through pytest itself: a test that called main() then waits; SIGTERM sent
    once it waits (it writes a file) ends the pytest process (killed by the signal), not
    a Terminated exception that fails one test and lets the next start."""
    (tmp_path / "test_waits.py").write_text(
        "import pathlib, time\n"
        "from twodof.cli import main\n"
        "def test_waits():\n"
        "    main(['design', '--num', '1', '--den', '1 0 0', '--rho', '1', '--sigma', '1'])\n"
        "    pathlib.Path('waiting').write_text('')\n"
        "    time.sleep(120)\n"
        "def test_next():\n"
        "    pathlib.Path('next-started').write_text('')\n")
    p = subprocess.Popen([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          "test_waits.py"], cwd=tmp_path, stdout=subprocess.PIPE,
                         stderr=subprocess.STDOUT, text=True)
    while not (tmp_path / "waiting").exists():
        assert p.poll() is None, p.stdout.read()
        time.sleep(0.05)
    p.send_signal(signal.SIGTERM)
    p.communicate(timeout=120)
    assert p.returncode == -signal.SIGTERM and not (tmp_path / "next-started").exists()


def test_twodof_alone_prints_the_help(capsys):
    assert main([]) == 0
    out = capsys.readouterr().out
    for cmd in ("design", "simulate", "discretize", "export", "run", "reproduce"):
        assert cmd in out


def test_help_shows_choices_and_defaults(capsys):
    with pytest.raises(SystemExit):
        main(["discretize", "--help"])
    out = capsys.readouterr().out
    assert "{impulse,zoh,forward,backward,tustin,matched}" in out and "(default: tustin)" in out
    with pytest.raises(SystemExit):
        main(["run", "--help"])
    out = capsys.readouterr().out
    assert "(default: 1000.0)" in out and "(default: 2dof)" in out


def _help(capsys, *argv):
    with pytest.raises(SystemExit):
        main([*argv, "--help"])
    return capsys.readouterr().out


def test_every_command_has_a_description_in_its_help(capsys):
    """Issue 23: no command's --help said what the command does, only its options."""
    from twodof.cli import about, build_parser
    sub = next(a for a in build_parser()._actions if a.dest == "command")
    assert set(sub.choices) == set(about())
    for name in sub.choices:
        out = _help(capsys, name)
        head = " ".join(out.split("\n\n")[1].split())      # the paragraph after the usage
        assert head == " ".join(about()[name].split()), name


def test_help_shows_a_default_only_where_there_is_one(capsys):
    """Issue 23: required options showed "(default: None)", a help that names its default
    showed it twice ("(default: FILE-digital.toml) (default: None)")."""
    for name in ("design", "analyze", "design-robot", "simulate", "sweep", "discretize",
                 "export", "run", "tune", "reproduce"):
        out = " ".join(_help(capsys, name).split())
        assert "(default: None)" not in out and "(default: False)" not in out, name
        assert not re.search(r"default[^()]*\) \(default:", out), name
    out = _help(capsys, "discretize")
    assert out.count("FILE-digital.toml") == 1 and "(default: tustin)" in out


@pytest.mark.parametrize("argv", [["design", "--foo"], ["design", "--num", "1", "--foo"],
                                  ["simulate", "--foo"], ["sweep", "--bar", "x"]])
def test_an_unknown_option_is_named_even_when_required_ones_are_missing(argv, capsys):
    """Issue 23: `twodof design --foo` said only which options are required."""
    line = one_line(argv, capsys, "unrecognized arguments:")
    assert argv[-1] in line or argv[-2] in line


def test_a_log_gets_progress_lines_by_time_not_by_fraction(monkeypatch):
    """Issue 23: piped progress printed lines at 25 % steps, all with the same time (the
    run went faster than the clock's one decimal). A log gets a line at most every
    Progress.LOG_EVERY s and the last one; the clock is the test's."""
    import io

    import twodof.cli._common as cli
    t = [0.0]
    monkeypatch.setattr(cli.time, "monotonic", lambda: t[0])
    buf = io.StringIO()
    p = cli.Progress("run", stream=buf)
    for step in range(100):             # 0.1 s per percent: 10 s in all
        t[0] = 0.1 * step
        p(step / 100)
    t[0] = 10.0
    p(1.0)
    lines = buf.getvalue().splitlines()
    times = [float(re.search(r"\(([0-9.]+) s\)", x).group(1)) for x in lines]
    assert lines[-1] == "run: 100% (10.0 s)"
    assert len(set(times)) == len(times) and all(b - a >= 2.0 for a, b in zip(times, times[1:-1]))
    assert 4 <= len(lines) <= 6


def test_the_metrics_table_aligns_long_joint_names():
    """Issue 23: a URDF's joint names (shoulder_lift_joint) pushed their rows' numbers out
    of their columns; a loop that never settled was shown as inf."""
    from types import SimpleNamespace

    from twodof.cli.simulate import _metrics_table
    m = SimpleNamespace(max_abs_e=1e-3, ss_end=1e-5, iae=2e-3, peak_u=12.5,
                        settling={"move": 0.41, "load@4s": math.inf})
    res = SimpleNamespace(joint_names=["q1", "shoulder_lift_joint"], metrics=lambda: [m, m])
    lines = _metrics_table({"2dof": res, "a-long-controller": res}).splitlines()
    cols = [line.index("max|e|") + len("max|e|") for line in lines[:1]]
    for line in lines[1:]:
        assert line.index("e-03") + len("e-03") == cols[0], line
    assert "load@4s not settled" in lines[1] and "inf" not in lines[1]


# ------------------------------------------------------------------ inputs that used to exit 1

def test_binary_junk_in_a_scenario(tmp_path, capsys):
    p = tmp_path / "junk.toml"
    p.write_bytes(b"\xff\xfe\x00\x81binary")
    one_line(["simulate", str(p)], capsys, "not UTF-8")


def test_a_tiny_rho_prints_the_whole_design_with_infinite_bounds(capsys):
    """Issue 23: --rho 1e-308 printed half the design, then `internal error: TypeError`
    (the GM bound S/(S-1) of (3.18) is unbounded for ||S||inf = 1 and reached the
    printer as None). An unbounded bound prints as inf, and the JSON says null."""
    argv = ["design", "--num", "1", "--den", "1 0 0", "--rho", "1e-308", "--sigma", "1e4"]
    assert main(argv) == 0
    out, err = capsys.readouterr()
    assert err == "" and "GM = inf (bound >= inf)" in out.splitlines()[-1]
    assert main([*argv, "--json"]) == 0
    import json
    assert json.loads(capsys.readouterr().out)["margins"]["gm_bound"] is None


def test_a_tiny_dt(tmp_path, capsys):
    one_line(["simulate", scenario(tmp_path, PLANAR.replace("dt = 0.001", "dt = 5e-324"))],
             capsys, "steps, more than")


def test_a_huge_duration(tmp_path, capsys):
    one_line(["simulate", scenario(tmp_path, PLANAR.replace("duration = 10.0",
                                                            "duration = 1e308"))],
             capsys, "steps, more than")


def test_a_robot_parameter_that_is_not_a_number(tmp_path, capsys):
    text = PLANAR.replace('params = "real"', 'params = {m1 = "x"}')
    one_line(["simulate", scenario(tmp_path, text)], capsys, "[robot] params m1: must be a "
                                                             "finite number")


def test_a_sine_controller_with_an_lspb_reference(tmp_path, capsys):
    text = PLANAR.replace("sigma = [1e4, 1e4]", 'sigma = [1e4, 1e4]\nreference = "sine"')
    one_line(["simulate", scenario(tmp_path, text), "--controller", "2dof"], capsys,
             "needs a sine [reference]")


def test_a_controller_file_nested_50000_deep(tmp_path, capsys):
    p = tmp_path / "deep.toml"
    p.write_text("a = " + "[" * 50000 + "]" * 50000 + "\n")
    one_line(["export", str(p), "--out", str(tmp_path)], capsys, "not valid TOML")


def test_analyze_with_a_huge_pd(capsys):
    one_line(["analyze", *DESIGN, "--pd", "1e308 1e308"], capsys, "outside 1e-150..1e150")


def test_discretize_with_a_huge_T(tmp_path, capsys):
    f = tmp_path / "c.toml"
    assert main(["design", *DESIGN, "--save", str(f)]) == 0
    capsys.readouterr()
    one_line(["discretize", str(f), "--T", "1e308"], capsys, "--T must be finite and in")


def test_a_plot_of_an_unknown_format(capsys):
    one_line(["analyze", *DESIGN, "--plot", "x.xyz"], capsys, "--plot must end in .png")


def test_a_run_at_1e9_hz(capsys):
    """It tried to allocate 74.5 GiB."""
    one_line(["run", "scara-bench", "--rate", "1e9"], capsys, "--rate must be finite and in")


def test_locking_a_joint_names_the_joint_and_the_field(tmp_path, capsys):
    """It used to say only "h: the zero polynomial is not allowed"."""
    text = (_pkg_dir() / "scara-bench.toml").read_text().replace("locked = [3, 4]",
                                                                   "locked = [3]")
    one_line(["simulate", scenario(tmp_path, text), "--controller", "pd"], capsys,
             "[controllers.pd] joint 4: Kp must be finite and > 0")


def test_prewarp_at_or_above_nyquist_is_refused(tmp_path, capsys):
    """--prewarp >= pi/T gave an unstable controller (pole modulus 7.6e9) and exit 0."""
    f = tmp_path / "c.toml"
    assert main(["design", *DESIGN, "--save", str(f)]) == 0
    capsys.readouterr()
    one_line(["discretize", str(f), "--T", "0.001", "--prewarp", "3142"], capsys,
             "below the Nyquist frequency")


def test_a_5000_coefficient_denominator(capsys):
    one_line(["design", "--num", "1", "--den", " ".join(["1"] * 5000), "--rho", "1",
              "--sigma", "1"], capsys, "more than the 21")


def test_simulate_dev_zero(capsys):
    one_line(["simulate", "/dev/zero"], capsys, "not a regular file")


def _missing_every_other_deadline(monkeypatch):
    """ControlLoop.run as it is, its report saying half the deadlines were missed (a
    machine that cannot hold the rate, without depending on this machine's speed)."""
    import dataclasses

    from twodof.runtime.loop import ControlLoop
    run = ControlLoop.run

    def late(self, *a, **k):
        rep = run(self, *a, **k)
        return dataclasses.replace(rep, missed=rep.cycles // 2)
    monkeypatch.setattr(ControlLoop, "run", late)


def test_a_run_that_misses_its_deadlines_says_so_and_keeps_its_log(tmp_path, capsys,
                                                                   monkeypatch):
    """`run --rate 1e6` missed every deadline and exited 0 without a word; then (issue 23)
    a run of the simulated robot exited 2 on a busy machine by a "more than 5 %" rule that
    neither the README nor --help stated, while both say its misses are only counted.
    They are counted, said in one warning line, and the run is the run: exit 0."""
    _missing_every_other_deadline(monkeypatch)
    code = main(["run", "scara-bench", "--duration", "0.05", "--log", str(tmp_path / "miss")])
    out, err = capsys.readouterr()
    assert code == 0 and (tmp_path / "miss.mat").exists()
    assert "missed     25 deadlines (50.000 %)" in out
    assert err.strip().splitlines()[-1].startswith(
        "twodof: warning: 50.0 % of the deadlines were missed: this machine did not hold "
        "1000 Hz")


def test_a_run_with_max_misses_faults_on_missed_deadlines(tmp_path, capsys, monkeypatch):
    """--max-misses K makes K in a row a safety fault (exit 2). The run starts 1 s late
    (ControlLoop.run's start_delay = -1, as tests/test_runtime_cycle.py does): its 500
    cycles are all past their deadlines, whatever this machine's speed."""
    from twodof.runtime.loop import ControlLoop
    run = ControlLoop.run
    monkeypatch.setattr(ControlLoop, "run", lambda self, *a, **k: run(self, *a, **k,
                                                                      start_delay=-1.0))
    code = main(["run", "scara-bench", "--duration", "0.5", "--max-misses", "10", "--log",
                 str(tmp_path / "miss")])
    err = capsys.readouterr().err
    assert code == 2 and "safety stop: consecutive missed deadlines" in err, err


def test_a_run_of_no_cycle_is_refused(capsys):
    one_line(["run", "scara-bench", "--rate", "10", "--duration", "0.01"], capsys, "is no cycle")


def test_an_unknown_controller_entry_lists_the_known_ones(capsys):
    one_line(["simulate", "planar-rigid", "--controller", "lqg"], capsys,
             "it has 2dof, pd, pid")


def test_results_of_another_scenario_are_not_overwritten(tmp_path, capsys):
    """A copied scenario keeping name = "planar-rigid" used to overwrite the shipped
    scenario's results folder."""
    a = tmp_path / "a" / "planar-rigid.toml"
    a.parent.mkdir()
    a.write_text(PLANAR.replace("duration = 10.0", "duration = 0.5").replace(
        "t = 4.0", "t = 0.2").replace("t = 6.0", "t = 0.3"))
    out = tmp_path / "results"
    assert main(["simulate", str(a), "--controller", "pd", "--out", str(out)]) == 0
    capsys.readouterr()
    b = tmp_path / "b" / "planar-rigid.toml"
    b.parent.mkdir()
    b.write_text(a.read_text())
    one_line(["simulate", str(b), "--controller", "pd", "--out", str(out)], capsys,
             "holds the results of")


def test_results_go_under_the_scenario_files_own_name(tmp_path, capsys):
    f = tmp_path / "my experiment.toml"
    f.write_text(PLANAR.replace("duration = 10.0", "duration = 0.5").replace(
        "t = 4.0", "t = 0.2").replace("t = 6.0", "t = 0.3"))
    assert main(["simulate", str(f), "--controller", "pd", "--out", str(tmp_path / "r")]) == 0
    assert (tmp_path / "r" / "my_experiment" / "pd.csv").exists()


def test_a_scenario_name_cannot_write_outside_out(tmp_path, capsys):
    f = tmp_path / "evil.toml"
    f.write_text(PLANAR.replace('name = "planar-rigid"', 'name = "../../x"').replace(
        "duration = 10.0", "duration = 0.5").replace("t = 4.0", "t = 0.2").replace(
        "t = 6.0", "t = 0.3"))
    assert main(["simulate", str(f), "--controller", "pd", "--out", str(tmp_path / "r")]) == 0
    assert (tmp_path / "r" / "evil" / "pd.csv").exists() and not (tmp_path / "x").exists()


def test_save_refuses_a_device_node(capsys):
    """--save /dev/full as root turned the device node into a regular file."""
    one_line(["design", *DESIGN, "--save", "/dev/full"], capsys, "a device; refusing")


@pytest.mark.parametrize("kind", ["fifo", "symlink"])
def test_save_refuses_a_fifo_or_a_symlink(tmp_path, capsys, kind):
    import os
    p = tmp_path / "target"
    if kind == "fifo":
        os.mkfifo(p)
    else:
        (tmp_path / "real").write_text("keep")
        os.symlink(tmp_path / "real", p)
    one_line(["design", *DESIGN, "--save", str(p)], capsys, "refusing to replace it")
    if kind == "symlink":
        assert (tmp_path / "real").read_text() == "keep"


@pytest.mark.parametrize("argv", [["simulate", "{f}"], ["discretize", "{f}", "--T", "1e-3"],
                                  ["export", "{f}", "--out", "o.c"], ["log", "convert", "{f}"]])
def test_reading_a_fifo_is_refused_not_a_hang(tmp_path, argv):
    """A plain open() of a FIFO waits for a writer forever: `twodof simulate fifo` hung."""
    import os
    f = tmp_path / "pipe"
    os.mkfifo(f)
    cmd = [sys.executable, "-m", "twodof.cli", *(a.format(f=f) for a in argv)]
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert "not a regular file" in lines[0], lines[0]


@pytest.mark.parametrize("argv", [["design", *DESIGN, "--save", "{f}"],
                                  ["analyze", *DESIGN, "--plot", "{f}"]])
def test_a_users_own_file_is_not_overwritten(tmp_path, capsys, argv):
    """--save or --plot over a file twodof did not write used to replace it silently; a
    file that only mentions twodof (a script importing it) is still the user's."""
    f = tmp_path / "notes.png"
    for text in ("my notes", "import twodof\nprint(twodof.__version__)\n"):
        f.write_text(text)
        one_line([a.format(f=f) for a in argv], capsys, "twodof did not write it")
        assert f.read_text() == text


@pytest.mark.parametrize("suffix", ["png", "pdf", "svg"])
def test_twodof_replaces_its_own_outputs(tmp_path, capsys, suffix):
    c, fig = tmp_path / "c.toml", tmp_path / f"loop.{suffix}"
    before = {}
    for rho in ("1e11", "1e9"):
        design = [*DESIGN[:5], rho, *DESIGN[6:]]
        assert main(["design", *design, "--save", str(c)]) == 0, capsys.readouterr().err
        assert main(["analyze", *design, "--plot", str(fig)]) == 0, capsys.readouterr().err
        now = (c.read_text(), fig.read_bytes())
        assert now != before.get("last")                   # replaced, with the new design
        before["last"] = now
    assert "rho = 1000000000.0" in c.read_text()


def test_export_does_not_overwrite_a_users_c_file(tmp_path, capsys):
    c = tmp_path / "c.toml"
    assert main(["design", *DESIGN, "--save", str(c)]) == 0
    assert main(["discretize", str(c), "--T", "1e-3"]) == 0
    (tmp_path / "fw").mkdir()
    (tmp_path / "fw" / "ctl.c").write_text("int main(void) { return 0; }\n")
    one_line(["export", str(tmp_path / "c-digital.toml"), "--out", str(tmp_path / "fw"),
              "--prefix", "ctl"], capsys, "twodof did not write it")
    assert "return 0" in (tmp_path / "fw" / "ctl.c").read_text()
    assert not (tmp_path / "fw" / "ctl.h").exists()


def test_a_named_output_in_a_missing_directory_is_refused(tmp_path, capsys):
    """--plot /nonexistent/x.png used to create /nonexistent."""
    one_line(["analyze", *DESIGN, "--plot", str(tmp_path / "typo" / "x.png")], capsys,
             "create it first")
    assert not (tmp_path / "typo").exists()


def test_a_run_never_overwrites_a_log(tmp_path, capsys):
    log = tmp_path / "exp"
    (tmp_path / "exp.csv").write_text("t\n0\n")
    one_line(["run", "scara-bench", "--duration", "0.01", "--log", str(log)], capsys,
             "a run never overwrites a log")
    assert (tmp_path / "exp.csv").read_text() == "t\n0\n"


def test_run_claims_its_default_results_folder(tmp_path, capsys):
    """The default log folder results/<scenario>/ used to skip the ownership check."""
    other = tmp_path / "results" / "scara-bench"
    other.mkdir(parents=True)
    (other / ".twodof-scenario").write_text("/somewhere/else/scara-bench.toml\n")
    one_line(["run", "scara-bench", "--duration", "0.01"], capsys, "holds the results of")


def test_a_closed_pipe_ends_quietly_with_141():
    """`twodof ... | head` used to print 'error: [Errno 32] Broken pipe' and exit 2."""
    import shlex
    cmd = f"{sys.executable} -m twodof.cli analyze {shlex.join(DESIGN)} --json | true"
    r = subprocess.run(["bash", "-c", cmd + "; echo ${PIPESTATUS[0]}"], capture_output=True,
                       text=True, timeout=120)
    assert r.stdout.strip() == "141" and r.stderr == "", r


def test_delta_r_without_separate_poles_is_an_error(capsys):
    """--delta-r used to be ignored without --poles separate."""
    one_line(["design", *DESIGN, "--delta-r", "1 10"], capsys, "only with poles='separate'")


def test_an_ill_scaled_coprime_plant_is_not_called_non_coprime(capsys):
    """c = 1e100 put the poles at 1.5e35 rad/s and the error said 'a and b not coprime'."""
    line = one_line(["design", "--num", "1e100", "--den", "1 0 0", "--rho", "1e11", "--sigma",
                     "1e4"], capsys, "singular in double precision")
    assert "coprime, so rescale" in line and "1.47e+35 rad/s" in line


def test_an_unnamed_value_error_is_an_internal_error(capsys, monkeypatch):
    """A bare ValueError is a missing check, not the user's fault: exit 1, not 2."""
    import twodof.cli as cli

    def boom(args):
        raise ValueError("array must not contain infs or NaNs")
    parser = cli.build_parser
    monkeypatch.setattr(cli, "build_parser", lambda: _with_func(parser(), boom))
    assert main(["design", *DESIGN]) == 1
    assert "internal error: ValueError" in capsys.readouterr().err


def _with_func(parser, fn):
    for action in parser._subparsers._group_actions:
        for sp in action.choices.values():
            sp.set_defaults(func=fn)
    return parser


def test_written_files_follow_the_umask_and_keep_an_existing_mode(tmp_path, capsys):
    import os
    old = os.umask(0o022)
    try:
        f = tmp_path / "c.toml"
        assert main(["design", *DESIGN, "--save", str(f)]) == 0
        assert f.stat().st_mode & 0o777 == 0o644
        os.chmod(f, 0o640)
        assert main(["design", *DESIGN, "--save", str(f)]) == 0
        assert f.stat().st_mode & 0o777 == 0o640
    finally:
        os.umask(old)


CH3 = (_pkg_dir() / "ch3-example.toml").read_text()
# PD poles at -300 (double) with RK4 at dt = 0.01: lambda dt = -3 is outside RK4's
# stability interval (-2.785), so the simulated loop diverges whatever the plant does
FAST_PD = CH3.replace("Kp = [900.0]\nKd = [60.0]", "Kp = [90000.0]\nKd = [600.0]").replace(
    "dt = 0.001", "dt = 0.01")


def test_a_run_that_diverges_exits_2_and_keeps_its_results(tmp_path, capsys):
    """Used to print a warning and exit 0, though the README promises exit 2."""
    f = scenario(tmp_path, FAST_PD, "d.toml")
    assert main(["simulate", f, "--controller", "pd", "--out", str(tmp_path / "o")]) == 2
    out, err = capsys.readouterr()
    last = err.strip().splitlines()[-1]
    assert last.startswith("twodof: error: pd: the closed loop diverged at t = ")
    assert "Traceback" not in err
    assert (tmp_path / "o" / "d" / "pd.csv").stat().st_size > 0


def test_an_expected_divergence_exits_0_and_an_unexpected_stable_loop_exits_2(tmp_path,
                                                                            capsys):
    marked = FAST_PD.replace("Kd = [600.0]", "Kd = [600.0]\ndiverges = true")
    f = scenario(tmp_path, marked, "e.toml")
    assert main(["simulate", f, "--controller", "pd", "--out", str(tmp_path / "o")]) == 0
    assert "as the scenario expects" in capsys.readouterr().out
    stable = CH3.replace("Kd = [60.0]", "Kd = [60.0]\ndiverges = true", 1)
    f = scenario(tmp_path, stable, "f.toml")
    assert main(["simulate", f, "--controller", "pd", "--out", str(tmp_path / "o")]) == 2
    assert "expects this loop to diverge" in capsys.readouterr().err


def test_diverges_must_be_true_or_false(tmp_path, capsys):
    f = scenario(tmp_path, CH3.replace("Kd = [60.0]", "Kd = [60.0]\ndiverges = 1", 1))
    one_line(["simulate", f], capsys, "diverges: must be true or false")


# ------------------------------------------------------------------ the public API

def test_simulate_with_zero_duration_is_refused():
    with pytest.raises(TwoDOFError, match="duration must be a finite number > 0"):
        twodof.simulate("planar-rigid", "pd", duration=0)


def test_simulate_with_record_every_zero_is_refused():
    with pytest.raises(TwoDOFError, match="record_every must be an integer >= 1"):
        twodof.simulate("planar-rigid", "pd", record_every=0)


def test_observer_roots_that_are_not_numbers():
    with pytest.raises(twodof.DesignError, match="observer_roots: roots must be numbers"):
        twodof.lqr_2dof([1], [1, 0, 0], 1e6, 1e3, observer_roots="x")


def test_discretize_none():
    with pytest.raises(twodof.DesignError, match="got None"):
        twodof.discretize(None, 1e-3)


def test_a_robot_parameter_that_is_a_word():
    with pytest.raises(twodof.robots.RobotError, match="parameter m2 must be a number"):
        twodof.robots.load("planar2", {"m2": "heavy"})


def test_library_errors_are_value_errors():
    for exc in (twodof.DesignError, twodof.PlantError, twodof.robots.RobotError):
        assert issubclass(exc, ValueError) and issubclass(exc, TwoDOFError)
    assert np.isfinite(twodof.lqr_2dof([1], [1, 0, 0], 1e6, 1e3).h).all()


def test_a_compile_is_announced_on_any_stream_and_never_silent_for_long(capsys, monkeypatch):
    """Issue 24: the compile notice was printed only on a terminal, so a pipe or a CI log
    saw minutes of silence. Now on any stream: the line, "still compiling" every
    COMPILE_TICK s, and "compiled" once done() says so. The clock here is the test's
    events: done() turns true once a "still compiling" line has been written."""
    import twodof.cli as cli
    from twodof import specialize
    monkeypatch.setenv("TWODOF_COMPILE_NOTICES", "1")
    monkeypatch.setattr(cli, "COMPILE_TICK", 0.5)
    monkeypatch.setattr(specialize, "on_compile", None)
    cli._notice_compiles()
    seen = []

    def done():
        seen.append(capsys.readouterr().err)
        return any("still compiling" in x for x in seen)
    specialize.on_compile("compiling the simulation engine for toy (1 rigid joint)", done)
    t0 = time.monotonic()
    while not any("twodof: compiled " in x for x in seen) and time.monotonic() - t0 < 120:
        time.sleep(0.05)
        seen.append(capsys.readouterr().err)
    text = "".join(seen)
    lines = [x for x in text.splitlines() if x]
    assert lines[0] == "twodof: compiling the simulation engine for toy (1 rigid joint)"
    assert any(x.startswith("twodof: still compiling the simulation engine for toy (1 rigid "
                            "joint) (") for x in lines[1:-1])
    assert lines[-1].startswith("twodof: compiled the simulation engine for toy (1 rigid "
                                "joint) in ") and "cached from now on" in lines[-1]


def test_the_suite_and_a_user_can_turn_the_compile_notices_off(monkeypatch):
    import twodof.cli as cli
    from twodof import specialize
    monkeypatch.setenv("TWODOF_COMPILE_NOTICES", "0")
    monkeypatch.setattr(specialize, "on_compile", None)
    cli._notice_compiles()
    assert specialize.on_compile is None


def test_warm_compiles_one_scenario_per_engine(tmp_path, monkeypatch, capsys):
    """`twodof warm` plans one scenario per engine (robot kind, plant form, joint count)
    and runs each: planar-rigid and its sweep's scenario share one engine, the flexible
    robot has its own."""
    from twodof import warm
    planned = warm.plan(["planar-rigid", "planar-rigid", "planar-flexible", "ch3-example"])
    assert [name for _, name in planned] == ["planar-rigid", "planar-flexible", "ch3-example"]
    ran = []
    monkeypatch.setattr(warm, "warm_one", ran.append)

    class Inline:                       # the pool's processes, in this one
        def __init__(self, max_workers):
            pass

        def __enter__(self):
            return self

        def __exit__(self, *a):
            return False

        def submit(self, fn, arg):
            import concurrent.futures
            f = concurrent.futures.Future()
            f.set_result(fn(arg) or 0.0)
            return f
    monkeypatch.setattr(warm, "ProcessPoolExecutor", Inline)
    assert main(["warm", "planar-rigid", "ch3-example"]) == 0
    assert ran == ["planar-rigid", "ch3-example"]
    assert "compiled   2 engines" in capsys.readouterr().out
    one_line(["warm", "--jobs", "0"], capsys, "--jobs must be >= 1")


LATE_SIGINT = """
import os, signal, sys, time
class Late:                          # deleted while the interpreter finalizes
    def __del__(self):
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(0.2)
late = Late()
sys.argv = ["twodof", "robots"]
{entry}
"""


@pytest.mark.parametrize("entry", [
    "import runpy; runpy.run_module('twodof.cli', run_name='__main__')",
    "from twodof._start import main; sys.exit(main())",
])
def test_a_signal_while_python_finalizes_does_not_change_the_exit_status(entry):
    """Once the command's status is decided, SIGINT and SIGTERM are ignored: Python's
    finalization puts back the default action of a signal with a Python handler, and a
    second Ctrl-C landing there killed the run (status -2, not the 130 of the first:
    seen in test_signals_at_random_times_lose_at_most_one_block)."""
    p = subprocess.run([sys.executable, "-c", LATE_SIGINT.format(entry=entry)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, (p.returncode, p.stderr)


FINALIZER_RAISES = """
import sys
from twodof import _signals
class Left:                           # what a compile cut by the signal leaves behind
    def __del__(self):
        raise AttributeError("finalized too late")
left = Left()
_signals.quiet_after_interrupt(int(sys.argv[1]))
"""


@pytest.mark.parametrize("code, quiet", [(130, True), (143, True), (0, False), (2, False)])
def test_an_interrupted_command_prints_no_finalizer_traceback_after_its_line(code, quiet):
    """A Ctrl-C during a numba compile left llvmlite objects whose __del__ failed at exit,
    a traceback after "twodof: interrupted" (seen in test_ctrl_c_during_start_up_is_one_line
    once start-up got faster). After 130 or 143 such errors are dropped, not otherwise."""
    out = subprocess.run([sys.executable, "-c", FINALIZER_RAISES, str(code)],
                         capture_output=True, text=True, timeout=120)
    assert ("Traceback" in out.stderr) is not quiet, out.stderr
