"""A sweep's summary page animates its worst variant beside the nominal (twodof.sweep.animate):
the controller whose worst max |e| is the sweep's worst, run on the scenario as written and
on that variant, each arm with its own link lengths."""

import base64
import json
import re

import numpy as np
import pytest

from twodof.cli import main
from twodof.sweep import load_sweep
from twodof.sweep.animate import file_name, worst_animation
from twodof.sweep.run import run_chunk
from twodof.sweep.summary import summarize

pytest.importorskip("meshcat", reason="the viz extra is not installed (pip install '.[viz]')")
pytest.importorskip("pyarrow")

SWEEP = """
scenario = "planar-rigid"
controllers = ["2dof", "pd"]
samples = 8
sampling = "sobol"
seed = 7
chunk = 8
[parameters.l1]
uniform = [1.0, 1.3]
[parameters."event1.mL"]
uniform = [0.0, 2.0]
"""


def page_data(path):
    m = re.search(r'<script type="application/json" id="twodof-data">(.*?)</script>',
                  path.read_text(), re.S)
    return json.loads(m.group(1).replace("<\\/", "</"))


def test_the_worst_variant_is_drawn_beside_the_nominal_with_its_own_lengths(tmp_path):
    f = tmp_path / "s.toml"
    f.write_text(SWEEP)
    spec = load_sweep(f)
    summ = summarize(spec, [run_chunk(spec, k) for k in range(spec.n_chunks)])
    worst = max(((cs.worst["max_abs_e"], c) for c, cs in summ.controllers.items()),
                key=lambda w: w[0][0])
    (value, var, params, _), c = worst
    frag = worst_animation(summ, tmp_path)
    assert f'<iframe src="{file_name(spec)}"' in frag and f"variant {var}" in frag
    d = page_data(tmp_path / file_name(spec))
    robots = [t for t in d["tracks"] if t["role"] == "robot"]
    assert [t["label"] for t in robots] == [f"{c.upper()}, nominal",
                                            f"{c.upper()}, variant {var} (worst)"]
    assert [t["arm"] for t in robots] == [0, 1]
    # planar-rigid starts at rest at q = 0: the elbow (body 2's origin) sits at (l1, 0, 0)
    for t, l1 in zip(robots, (1.0, params["l1"])):
        poses = np.frombuffer(base64.b64decode(t["poses"]), "<f4").reshape(-1, 2, 7)
        np.testing.assert_allclose(poses[0, 1, :3], [l1, 0.0, 0.0], atol=1e-6)


def test_the_summary_page_shows_it(tmp_path, capsys):
    f = tmp_path / "s.toml"
    f.write_text(SWEEP)
    assert main(["sweep", str(f), "--out", str(tmp_path / "out")]) == 0
    capsys.readouterr()
    name = file_name(load_sweep(f))
    assert f'<iframe src="{name}"' in (tmp_path / "out" / "summary.html").read_text()
    assert (tmp_path / "out" / name).stat().st_size > 100_000
