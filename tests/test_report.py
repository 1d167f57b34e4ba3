"""``twodof reproduce``: every section builds and every claim it checks holds."""

import pytest

from twodof.report import build
from twodof.report.sections import SECTIONS, Context


@pytest.fixture(scope="module")
def sections(tmp_path_factory):
    ctx = Context(out=tmp_path_factory.mktemp("report"))
    return ctx, [fn(ctx) for fn in SECTIONS]


def test_every_claim_of_the_report_holds(sections):
    _, secs = sections
    failed = [(s.title, c.text, c.detail) for s in secs for c in s.claims if not c.holds]
    assert not failed
    assert sum(len(s.claims) for s in secs) >= 15


def test_report_writes_index_and_figures(tmp_path):
    path = build(tmp_path / "out")
    html = path.read_text()
    assert path.name == "index.html" and "Table 3.1" in html and "Table 4.6" in html
    for png in ("fig3_8_loop_gain.png", "fig4_3_loop_gain.png", "fig4_7_loop_gain.png",
                "fig5_3_sensitivity.png"):
        assert (tmp_path / "out" / png).stat().st_size > 10_000
        assert png in html


def test_report_keeps_files_the_user_put_in_the_output_directory(tmp_path):
    mine = tmp_path / "notes.txt"
    mine.write_text("mine")
    build(tmp_path)
    assert mine.read_text() == "mine"
