"""The reproduction report's experiment sections embed their runs' 3D animation
(twodof.report.experiments, twodof.viz.embed): a file beside index.html in an iframe,
which draws in headless Chromium when the report is opened from disk."""

import os
import re
import shutil

import pytest

from twodof.report import experiments as X
from twodof.report import render

pytest.importorskip("meshcat", reason="the viz extra is not installed (pip install '.[viz]')")
playwright = pytest.importorskip("playwright.sync_api", reason="playwright is not installed")
CHROMIUM = os.environ.get("TWODOF_CHROMIUM") or shutil.which("chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]

#: the sections of the issue: planar rigid, SCARA regulation and sine, the bench, the
#: flexible cascade (the chapter 3 plant has no arm to draw)
EXPERIMENTS = {"planar-rigid": X.planar_rigid, "scara-regulation": X.scara_regulation,
               "scara-sine": X.scara_sine, "scara-bench": X.scara_bench,
               "planar-flexible": X.planar_flexible}


def frames_of_sections(path):
    """section id -> the animation files its iframes show."""
    text = path.read_text()
    out = {}
    for m in re.finditer(r'<section id="([^"]+)">(.*?)</section>', text, re.S):
        out[m.group(1)] = re.findall(r'<iframe src="([^"]+)"', m.group(2))
    return out


def open_frames(path, names):
    """Open the report from disk; every iframe's animation must be ready and request
    nothing but the report and its own file."""
    if not CHROMIUM:
        pytest.skip("no Chromium")
    with playwright.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        pg = b.new_page(viewport={"width": 1200, "height": 900})
        seen = []
        pg.on("request", lambda r: seen.append(r.url))
        pg.goto(path.as_uri())
        for name in names:
            frame = pg.frame_locator(f'iframe[src="{name}"]')
            el = pg.locator(f'iframe[src="{name}"]')
            el.scroll_into_view_if_needed()                 # loading="lazy"
            frame.locator("#twodof-clock").wait_for(timeout=60_000)
            f = next(f for f in pg.frames if f.url.endswith(name))
            assert f.evaluate("twodof.ready && twodof.frames > 1") is True
        b.close()
    allowed = {path.as_uri()} | {(path.parent / n).as_uri() for n in names}
    assert {u for u in seen if not u.endswith(".png")} <= allowed, seen


def test_the_planar_section_shows_its_animation_which_draws(tmp_path):
    path, _ = render(tmp_path, sections=[X.planar_rigid])
    shown = frames_of_sections(path)
    assert shown == {"planar-rigid": ["animation_planar-rigid.html"]}
    assert (tmp_path / "animation_planar-rigid.html").stat().st_size < 2_000_000
    open_frames(path, shown["planar-rigid"])


@pytest.mark.slow
def test_every_experiment_section_with_an_arm_shows_its_animation(tmp_path):
    path, _ = render(tmp_path, sections=[X.ch3_example, *EXPERIMENTS.values()])
    shown = frames_of_sections(path)
    assert shown["ch3-example"] == []
    for sid in EXPERIMENTS:
        assert shown[sid] == [f"animation_{sid}.html"], sid
    open_frames(path, [f"animation_{sid}.html" for sid in EXPERIMENTS])
