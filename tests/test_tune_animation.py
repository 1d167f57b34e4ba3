"""The design page's Simulate shows the run's 3D animation beside its error plots
(twodof.tune.page, twodof.viz.embed): `twodof tune` served in a subprocess, driven by
Playwright in Debian's headless Chromium, as tests/test_tune_page.py does."""

import os
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

playwright = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
pytest.importorskip("bokeh")
pytest.importorskip("meshcat", reason="the viz extra is not installed (pip install '.[viz]')")
CHROMIUM = os.environ.get("TWODOF_CHROMIUM") or shutil.which("chromium")
if not CHROMIUM:
    pytest.skip("no Chromium", allow_module_level=True)
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]


@pytest.mark.slow
def test_simulate_shows_the_runs_animation_beside_the_error_plots(tmp_path):
    err = open(tmp_path / "server.err", "w+")
    p = subprocess.Popen([sys.executable, "-m", "twodof.cli", "tune", "--no-browser", "--port",
                          "0", "--dir", str(tmp_path)], stdout=subprocess.PIPE, stderr=err,
                         text=True)
    try:
        url = re.search(r"(http://\S+/)", p.stdout.readline()).group(1)
        with playwright.sync_playwright() as pw:
            b = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
            pg = b.new_page(viewport={"width": 1900, "height": 1800})
            pg.goto(url)
            pg.locator("#evaluation").wait_for(timeout=60_000)
            pg.locator(".tune-source select").select_option("robot joint")
            pg.locator(".tune-scenario select").select_option("scara-regulation")
            pg.locator(".tune-simulate button").click()
            pg.locator("#simulated").wait_for(timeout=600_000)
            frame = pg.frame_locator('iframe[title^="scara-regulation"]')
            frame.locator("#twodof-clock").wait_for(timeout=60_000)
            f = next(f for f in pg.frames if f.url == "about:srcdoc")
            assert f.evaluate("twodof.ready") is True
            roles = f.evaluate("twodof.roles")
            assert roles[0] == "robot" and roles[-1] == "reference"
            f.evaluate("twodof.setTime(2.0)")
            row = f.locator("#twodof-q tr").nth(1).inner_text().split()
            box = pg.locator('iframe[title^="scara-regulation"]').bounding_box()
            b.close()
    finally:
        p.terminate()
        p.wait(10)
        err.close()
    from twodof.sim import scenario as S
    res = S.simulate(S.load_scenario("scara-regulation"), "2dof")   # the page's weights are
    k = int(np.argmin(np.abs(res.t - 2.0)))                         # the scenario's
    assert row[0] == "2DOF"
    np.testing.assert_allclose([float(x) for x in row[1:5]], res.q[k], atol=6e-5)  # 4 digits
    assert box["width"] > 500 and box["height"] > 400
