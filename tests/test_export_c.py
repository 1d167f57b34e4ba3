"""C export (twodof.export): compiles warning-free and matches the Python step."""

import shutil
import subprocess

import numpy as np
import pytest

import twodof
from twodof import robots
from twodof.control.digital import DigitalPD, DigitalPID
from twodof.control.digitize import digital_pd, digital_pid, discretize, from_digital
from twodof.export import export_c
from twodof.linearize import joint_models

GCC = shutil.which("gcc")
pytestmark = pytest.mark.skipif(GCC is None, reason="gcc not installed")
FLAGS = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-O2"]

DRIVER = r"""
#include <stdio.h>
#include <stdlib.h>
#include "PFX.h"
int main(int argc, char **argv)
{
    PFX_state s;
    double r, y;
    FILE *in = fopen(argv[1], "r");
    (void)argc;
    PFX_init(&s, UMAX);
    while (fscanf(in, "%lf %lf", &r, &y) == 2) {
        printf("%.17g\n", PFX_step(&s, r, y));
    }
    fclose(in);
    return 0;
}
"""


def _compile_and_run(tmp_path, dc, prefix, form, r, y, umax="1e308"):
    export_c(dc, tmp_path, prefix=prefix, form=form)
    (tmp_path / "main.c").write_text(DRIVER.replace("PFX", prefix).replace("UMAX", umax))
    exe = tmp_path / "drv"
    res = subprocess.run([GCC, *FLAGS, "-o", str(exe), str(tmp_path / "main.c"),
                          str(tmp_path / f"{prefix}.c")], capture_output=True, text=True)
    assert res.returncode == 0 and res.stderr == "", res.stderr      # warning-free
    data = tmp_path / "in.txt"
    data.write_text("\n".join(f"{float(a)!r} {float(b)!r}" for a, b in zip(r, y)))
    out = subprocess.run([str(exe), str(data)], capture_output=True, text=True, check=True)
    return np.array([float(v) for v in out.stdout.split()])


def _signals(N=10_000):
    rng = np.random.default_rng(42)
    k = np.arange(N)
    r = np.where(k > 100, 0.5, 0.0) + 0.2 * np.sin(0.004 * k)
    y = r - 0.01 * np.sin(0.013 * k) + 1e-5 * rng.standard_normal(N)
    return r, y


@pytest.mark.parametrize("form", ["B.3", "direct"])
def test_exported_2dof_matches_python_step_over_10000_samples(tmp_path, form):
    model = joint_models(robots.load("scara4", "nominal"))[0]
    dc = discretize(twodof.lqr_2dof(*model, 1e11, 1e4), 1e-3, "tustin")     # Table 4.7, joint 1
    r, y = _signals()
    u_c = _compile_and_run(tmp_path, dc, "joint1", form, r, y)
    ctl = from_digital(dc, form=form)
    u_py = np.array([ctl.step(a, b) for a, b in zip(r, y)])
    assert np.max(np.abs(u_c - u_py)) <= 1e-12 * np.max(np.abs(u_py))


def test_exported_2dof_with_saturation_matches(tmp_path):
    dc = discretize(twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4), 1e-3, "tustin")
    r, y = _signals(3000)
    u_c = _compile_and_run(tmp_path, dc, "sat", "B.3", r, y, umax="4.0")
    ctl = from_digital(dc, umax=4.0)
    u_py = np.array([ctl.step(a, b) for a, b in zip(r, y)])
    assert np.max(np.abs(u_c)) <= 4.0
    assert np.max(np.abs(u_c - u_py)) <= 1e-12 * 4.0


@pytest.mark.parametrize("kind", ["pd", "pid"])
def test_exported_pd_and_pid_match_python(tmp_path, kind):
    T = 1e-3
    dc = digital_pd(4000, 100, T) if kind == "pd" else digital_pid(4000, 800, 60, 3, T)
    r, y = _signals()
    u_c = _compile_and_run(tmp_path, dc, kind, "B.3", r, y)
    ctl = DigitalPD(4000, 100, T) if kind == "pd" else DigitalPID(4000, 800, 60, 3, T)
    u_py = np.array([ctl.step(a, b) for a, b in zip(r, y)])
    assert np.max(np.abs(u_c - u_py)) <= 1e-12 * np.max(np.abs(u_py))
