"""The animation inside another page (twodof.viz.embed): a file and its <iframe>, the
page's own text in srcdoc, nothing for a robot without a drawing, a line without the
viewer."""

import html
import re

import pytest

from twodof import robots
from twodof.sim.scenario import build_plant, load_scenario, simulate
from twodof.viz import animation_html
from twodof.viz import html as viz_html
from twodof.viz.embed import frame_file, frame_inline
from twodof.viz.geometry import VizError

pytest.importorskip("meshcat", reason="the viz extra is not installed (pip install '.[viz]')")


@pytest.fixture(scope="module")
def planar():
    scn = load_scenario("planar-rigid")
    return scn, {"2dof": simulate(scn, "2dof")}, build_plant(scn)


def test_a_file_beside_the_page_and_its_frame(planar, tmp_path):
    scn, runs, rob = planar
    frag = frame_file(tmp_path / "animation_planar-rigid.html", runs, rob, scn.events,
                      title=scn.title)
    src = re.search(r'<iframe src="([^"]+)"', frag).group(1)
    assert src == "animation_planar-rigid.html"
    assert (tmp_path / src).read_text() == animation_html(runs, rob, scn.events, title=scn.title)
    assert f'<a href="{src}">open it alone</a>' in frag


def test_the_pages_own_text_in_srcdoc(planar):
    scn, runs, rob = planar
    frag = frame_inline(runs, rob, scn.events, title=scn.title)
    doc = html.unescape(re.search(r'srcdoc="([^"]*)"', frag).group(1))
    assert doc == animation_html(runs, rob, scn.events, title=scn.title)


def test_no_drawing_no_frame_and_no_viewer_one_line(planar, tmp_path, monkeypatch):
    scn, runs, _ = planar
    assert frame_file(tmp_path / "a.html", runs, robots.load("ch3-plant")) == ""
    assert not (tmp_path / "a.html").exists()

    def missing():
        raise VizError("animations need the viewer of PyPI package meshcat: pip install "
                       "\"twodof[viz]\"")
    monkeypatch.setattr(viz_html, "viewer_js", missing)
    for frag in (frame_file(tmp_path / "b.html", runs, planar[2], scn.events),
                 frame_inline(runs, planar[2], scn.events)):
        assert frag.startswith('<p class="twodof-animation-note">No 3D animation here: ')
        assert "pip install &quot;twodof[viz]&quot;" in frag
    assert not (tmp_path / "b.html").exists()
