"""Command line (twodof.cli): JSON output and one-line errors with exit status 2."""

import re
import json
import subprocess
import sys

import pytest

from twodof import lqr_2dof
from twodof.analysis import loop
from twodof.cli import main
from twodof.report.compare import compare, load_printed

TABLE_4_6 = ["--num", "1", "--den", "4.2358756 0 0", "--rho", "1e11", "--sigma", "1e4"]


def run(argv, capsys):
    code = main(argv)
    out, err = capsys.readouterr()
    return code, out, err


def test_design_json_has_the_documented_keys(capsys):
    code, out, err = run(["design", *TABLE_4_6, "--json"], capsys)
    assert code == 0 and err == ""
    d = json.loads(out)
    for key in ("h", "q", "k", "closed_loop_poles", "observer_poles", "S_inf"):
        assert key in d
    # the printed digits of Table 4.6 (h1, SCARA joint 1) ...
    printed = load_printed()["table_4_6"]
    for name in "hqk":
        assert all(compare(v, p).agrees for v, p in zip(d[name], printed[f"{name}1"]))
    # ... and the library's design and loop to the last bit: the CLI prints what it computes
    ctrl = lqr_2dof([1.0], [4.2358756, 0.0, 0.0], 1e11, 1e4)
    for name in "hqk":
        assert d[name] == getattr(ctrl, name).tolist()
    assert d["S_inf"] == loop(ctrl).S_inf
    assert len(d["closed_loop_poles"]) == 3 and len(d["observer_poles"]) == 1
    assert all(len(p) == 2 for p in d["closed_loop_poles"])        # [re, im]


def test_design_text_output(capsys):
    code, out, _ = run(["design", "--num", "1", "--den", "1 0 0", "--rho", "1e11",
                        "--sigma", "1e4"], capsys)
    assert code == 0
    # Table 3.1's h2 = 0.01024667E6 (truncated), and the supremum 1.7404 of
    # tests/test_analysis.py (checked against python-control there)
    assert "h(s) = 10246.67" in out
    assert abs(float(re.search(r"\|\|S\|\|inf = ([\d.]+)", out)[1]) - 1.7404) < 5e-5


def test_sine_design_and_separate_poles(capsys):
    code, out, _ = run(["design", "--num", "1", "--den", "1 0 0", "--rho", "1e9", "--sigma", "1e4",
                        "--poles", "separate", "--delta-r", "1 10", "--json"], capsys)
    assert code == 0
    poles = [complex(*p) for p in json.loads(out)["closed_loop_poles"]]
    assert any(abs(p + 10) < 1e-9 for p in poles)
    code, out, _ = run(["design", "--num", "1", "--den", "4.2 0.5 0.5", "--rho", "1e11",
                        "--sigma", "1e4", "--reference", "sine", "--w0", "0.5", "--json"], capsys)
    assert code == 0 and json.loads(out)["p_r"] == [1.0, 0.0, 0.25]


@pytest.mark.parametrize("args, words", [
    (["--num", "1 1", "--den", "1 3 2"], "not coprime"),
    (["--num", "1 0 0", "--den", "1 0 0"], "improper"),
    (["--num", "1", "--den", "1 0 0", "--rho", "0"], "--rho"),
    (["--num", "1", "--den", "1 0 0", "--rho", "-5"], "--rho"),
    (["--num", "1", "--den", "1 0 0", "--sigma", "0"], "--sigma"),
    (["--num", "1", "--den", "1 0 0", "--sigma", "nan"], "--sigma"),
    (["--num", "nan", "--den", "1 0 0"], "finite"),
    (["--num", "1", "--den", "1 inf 0"], "finite"),
    (["--num", "", "--den", "1 0 0"], "no coefficients"),
    (["--num", "1", "--den", "   "], "no coefficients"),
    (["--num", "1", "--den", "1 x 0"], "cannot parse 'x'"),
    (["--num", "0", "--den", "1 0 0"], "zero polynomial"),
    (["--num", "1", "--den", "1 0 0", "--reference", "sine"], "--w0"),
    (["--num", "1", "--den", "1 0 0", "--poles", "separate"], "delta_r"),
])
def test_bad_input_is_one_line_and_exit_status_2(args, words, capsys):
    argv = ["design"]
    base = {"--rho": "1e11", "--sigma": "1e4"}
    for flag, val in base.items():
        if flag not in args:
            argv += [flag, val]
    code, out, err = run(argv + args, capsys)
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("twodof: error:")
    assert words in lines[0]
    assert "Traceback" not in err


def test_missing_arguments_are_one_line(capsys):
    code, _, err = run(["design", "--num", "1"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1


def test_console_script_reports_errors_without_traceback():
    """The installed entry point, as a user runs it."""
    p = subprocess.run([sys.executable, "-m", "twodof.cli", "design", "--num", "1 1", "--den",
                        "1 3 2", "--rho", "1", "--sigma", "1"], capture_output=True, text=True)
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and "Traceback" not in p.stderr


def test_analyze_writes_the_plot_and_checks(tmp_path, capsys):
    png = tmp_path / "a.png"
    code, out, _ = run(["analyze", "--num", "1", "--den", "1 0 0", "--rho", "1e11", "--sigma",
                        "1e4", "--disturbance", "2", "--pd", "900 60", "--plot", str(png), "--json"],
                       capsys)
    assert code == 0
    d = json.loads(out)
    assert png.stat().st_size > 10_000 and png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert all(c["holds"] for c in d["loop_checks"])
    assert d["compare"]["PD"]["stable"]
