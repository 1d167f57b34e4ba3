"""`twodof simulate SCENARIO --animate` (twodof.cli): results/<scenario>/animation.html,
drawn from the runs it saved; a robot that cannot be drawn is refused before any run."""

import base64
import json
import re
from pathlib import Path

import numpy as np
import pytest

from twodof.cli import main

pytest.importorskip("meshcat", reason="the viz extra is not installed (pip install '.[viz]')")


def page_data(path: Path) -> dict:
    text = path.read_text()
    m = re.search(r'<script type="application/json" id="twodof-data">(.*?)</script>', text, re.S)
    return json.loads(m.group(1).replace("<\\/", "</"))


def floats(b64: str) -> np.ndarray:
    return np.frombuffer(base64.b64decode(b64), "<f4")


def test_animate_writes_the_runs_it_saved(capsys):
    code = main(["simulate", "planar-rigid", "--controller", "2dof", "--animate"])
    out, err = capsys.readouterr()
    assert code == 0, err
    path = Path("results/planar-rigid/animation.html")
    assert f"animation  {path}" in out.splitlines()
    d = page_data(path)
    assert [(t["label"], t["role"]) for t in d["tracks"]] == [("2DOF", "robot"),
                                                              ("reference r", "reference")]
    assert len(d["t"]) == 601 and d["fps"] == 60
    csv = np.genfromtxt("results/planar-rigid/2dof.csv", delimiter=",", names=True)
    k = int(np.argmin(np.abs(csv["t"] - 2.0)))
    q = floats(d["tracks"][0]["q"]).reshape(601, 2)
    np.testing.assert_allclose(q[120], [csv["q_q1"][k], csv["q_q2"][k]], rtol=1e-6)


def test_animate_draws_the_variant_of_params(capsys):
    """--params l1=1.25: the elbow (body 2's origin) of the first frame is 1.25 m from the
    shoulder, at the run's q1 (planar-rigid starts at rest at q = 0)."""
    code = main(["simulate", "planar-rigid", "--controller", "pd", "--animate",
                 "--params", "l1=1.25"])
    out, err = capsys.readouterr()
    assert code == 0, err
    path = next(Path("results/planar-rigid").glob("params-*/animation.html"))
    d = page_data(path)
    poses = floats(d["tracks"][0]["poses"]).reshape(601, 2, 7)
    np.testing.assert_allclose(poses[0, 1, :3], [1.25, 0.0, 0.0], atol=1e-6)


def test_a_robot_without_a_drawing_is_one_line_before_any_run(capsys):
    code = main(["simulate", "ch3-example", "--animate"])
    out, err = capsys.readouterr()
    assert code == 2
    assert err.startswith("twodof: error: no 3D drawing for robot 'ch3-plant'")
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
    assert not Path("results").exists()
