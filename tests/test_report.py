"""``twodof reproduce``: every section builds and every claim it checks holds."""

import pytest

from twodof.report import render


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    (out / "notes.txt").write_text("mine")
    path, sections = render(out)
    return out, path, sections


def test_every_claim_of_the_report_holds(report):
    _, _, secs = report
    failed = [(s.title, c.text, c.detail) for s in secs for c in s.claims if not c.holds]
    assert not failed
    assert sum(len(s.claims) for s in secs) >= 60


def test_report_writes_index_and_figures(report):
    out, path, _ = report
    html = path.read_text()
    assert path.name == "index.html"
    for title in ("Table 3.1", "Table 4.3", "Table 4.6", "figs. 4.4–4.6", "figs. 5.4, 5.5"):
        assert title in html
    figures = sorted(p.name for p in out.glob("*.png"))
    assert len(figures) >= 12
    for png in figures:
        assert (out / png).stat().st_size > 10_000 and png in html


def test_report_keeps_files_the_user_put_in_the_output_directory(report):
    out, _, _ = report
    assert (out / "notes.txt").read_text() == "mine"
