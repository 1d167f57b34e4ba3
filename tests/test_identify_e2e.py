"""Run → log → identify → design → verify, from the command line, on a "true" SCARA: the
README's block "From a run to an identified robot", with its numbers checked."""

import re
import subprocess
import sys

import numpy as np
import pytest

from twodof import robots

#: the true robot: Table A.2's masses and inertias changed by -20..+20 % (lengths kept)
TRUE = {"J1": 0.184, "J2": 0.192, "J3": 0.09, "J4": 0.12, "m1": 13.68, "m2": 15.6,
        "m3": 2.3, "m4": 1.275}
PARAMS = "params = { " + ", ".join(f"{k} = {v!r}" for k, v in TRUE.items()) + " }"
BENCH_FRICTION = "coulomb = [25.98, 10.62, 0.0, 0.0]\nviscous = [5.80, 9.50, 0.0, 0.0]\n"
SENSORS = ("resolution = [3.07e-5, 3.07e-5, 1e-6, 3.07e-5]\nnoise = [1e-5, 1e-5, 1e-6, 1e-5]"
           "\n")


def _first_params(text, new):
    return text.replace('params = "nominal"', new, 1)


def _metrics(out):
    """{joint: (max|e|, ss end)} of the 2dof rows of simulate's table."""
    rows = {}
    for line in out.splitlines():
        m = re.match(r"2dof\s+(\S+)\s+(\S+)\s+(\S+)", line)
        if m:
            rows[m.group(1)] = (float(m.group(2)), float(m.group(3)))
    return rows


@pytest.mark.slow
def test_run_log_identify_design_verify_on_a_true_scara(tmp_path, capsys, monkeypatch):
    """The SCARA with its link masses and inertias off Table A.2 by up to 20 %, the bench's
    friction (scara-bench's) and an encoder of 3.07e-5 rad (1e-6 m) plus noise, run by
    `twodof run` on `twodof excite`'s trajectory for 20 s; `twodof identify` on the log;
    `twodof design-robot` on the identified robot file; the bench run (scara-bench, 12 s)
    on the true robot with the 2DOF designed on the description and on the identified
    model. What holds (observed in brackets):

    - every inertial base parameter within 3 % of the true robot's (2.0 %; the description
      is up to 25 % off), viscous and Coulomb friction within 1 % (0.4 %);
    - the identified robot's joint models H̄ (2.8) within 3 % of the true robot's (1.2 %;
      the description's: 17 %);
    - on the bench both designs meet the 1e-4 rad band by 12 s (final |e| 7.0e-6 and
      5.6e-6 rad), and the largest error of the identified design is the description's
      within 10 % (7.1e-3 vs 6.8e-3 rad, 1.04 times): identification does not improve
      this run. The 2DOF design tolerates the ±20 % inertia error; the error is the
      friction's, which no joint model (2.8) has."""
    monkeypatch.chdir(tmp_path)

    def cli(*argv):
        # a process of its own, as the README's block runs it: the command line sets one
        # BLAS thread before numpy loads, which in this process (numpy loaded by earlier
        # tests, with its threads) it could not, and the optimized excitation's digits
        # depend on the threads' order of summation
        r = subprocess.run([sys.executable, "-m", "twodof", *map(str, argv)], cwd=tmp_path,
                           capture_output=True, text=True, timeout=1800)
        assert r.returncode == 0, r.stderr
        return r.stdout
    cli("excite", "scara4", "--out", "excite.toml", "--qd-max", "1 1 0.3 1", "--qdd-max",
        "5 5 2 5")
    text = _first_params((tmp_path / "excite.toml").read_text(), PARAMS)
    (tmp_path / "excite.toml").write_text(text + f"\n[friction]\n{BENCH_FRICTION}\n"
                                          f"[sensors]\n{SENSORS}")
    cli("run", "excite.toml", "--no-realtime", "--log", "run1")
    cli("identify", "run1.csv", "--robot", "scara4", "--scenario", "scara-bench", "--out",
        "ident")
    ident = robots.load(str(tmp_path / "ident" / "scara4-identified.toml"))
    nominal = robots.load("scara4", "nominal")
    true = nominal.with_params(**TRUE)
    from twodof.identify import regressor
    from twodof.identify.base import base_parameters
    reg = regressor(nominal)
    B = base_parameters(reg)
    b_id, b_true, b_nom = (B.values(reg.theta(r))[:5] for r in (ident, true, nominal))
    assert np.max(np.abs(b_id / b_true - 1)) < 0.03
    assert np.max(np.abs(b_nom / b_true - 1)) > 0.2
    import tomllib
    fr = tomllib.loads((tmp_path / "ident" / "scara4-identified.toml").read_text())["friction"]
    np.testing.assert_allclose(fr["coulomb"][:2], [25.98, 10.62], rtol=0.01)
    np.testing.assert_allclose(fr["viscous"][:2], [5.80, 9.50], rtol=0.01)
    from twodof.linearize import joint_models
    H = {k: np.array([m.H_bar for m in joint_models(r)]) for k, r in
         (("id", ident), ("true", true), ("nom", nominal))}
    assert np.max(np.abs(H["id"] / H["true"] - 1)) < 0.03
    assert np.max(np.abs(H["nom"] / H["true"] - 1)) > 0.1
    cli("design-robot", "ident/scara4-identified.toml", "--rho", "1e11 1e11 1e13 1e11",
        "--sigma", "1e4", "--out", "ctrl-identified")
    bench = cli("scenarios", "--show", "scara-bench")
    bench = _first_params(bench, PARAMS).replace("duration = 6.0", "duration = 12.0")
    (tmp_path / "bench-nominal.toml").write_text(bench)
    (tmp_path / "bench-identified.toml").write_text(
        bench.replace('model = "scara4"', 'model = "ident/scara4-identified.toml"'))
    m_nom = _metrics(cli("simulate", "bench-nominal.toml", "--controller", "2dof"))
    m_id = _metrics(cli("simulate", "bench-identified.toml", "--controller", "2dof"))
    for j in ("theta1", "theta2"):
        assert m_nom[j][1] < 1e-4 and m_id[j][1] < 1e-4
    worst_nom = max(m_nom[j][0] for j in ("theta1", "theta2"))
    worst_id = max(m_id[j][0] for j in ("theta1", "theta2"))
    assert 0.9 < worst_id / worst_nom < 1.1
