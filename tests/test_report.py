"""``twodof reproduce``: every section builds, every claim carries its evidence class, the
headline counts per class, and the claims that do not hold are exactly the known ones."""

import re

import pytest

from twodof.report import render
from twodof.report.html import CLASSES, Claim, Section, headline

#: the whole report is rendered once for this module (~25 s): CI runs it, not the quick loop
pytestmark = pytest.mark.slow

#: claims of the text the simulations do not confirm, each with why (the report says so in
#: its row); a change that makes one hold, or another fail, must update this list
DOES_NOT_HOLD = {
    # planar robot, sec. 4.3.3: "the PID nulls the error but settles slowly" -- by the end
    # of the text's 10 s its error is still 5e-4 > the 1e-4 band; it holds at 60 s
    "PID nulls the error on q1 within the text's 10 s",
    "PID nulls the error on q2 within the text's 10 s",
    # SCARA regulation: the same with the PID gains the report assumes (none are printed)
    *(f"PID (assumed gains) nulls the error on {j} within the text's 10 s"
      for j in ("theta1", "theta2", "d3", "theta4")),
    # bench with friction (PUMA 560 values): by 6 s the 2DOF has not yet broken theta1 free
    # (|e| 2.1e-4; it settles 4.1 s after the move, 6.1 s into the run), nor has the PID
    "2DOF (Tustin, Table 4.7) reaches zero error on theta1 within the figure's 6 s (fig. 4.14)",
    "2DOF settles faster than PID on theta1 after move",
    # flexible joints, sec. 5.2: on a 12-pair gain grid the weakest PD (Kp 50, Kd 0.5) stays
    # stable, largest |e| 0.74 rad: by the criterion (diverges or |e| > 1 rad) it
    # does not fail; the 11 others diverge
    "PD on link position and speed fails whatever the gains (sec. 5.2)",
    # the robustness sweeps: as on the one real plant, the PID has not nulled the error
    # by 10 s on any plant of either box (0 of 2048, 0 of 768)
    "planar-rigid: PID nulls the error within the text's 10 s on every plant of the set",
    "scara-regulation: PID nulls the error within the text's 10 s on every plant of the set",
}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    (out / "notes.txt").write_text("mine")
    path, sections = render(out)
    return out, path, sections


def _claims(secs):
    return [c for s in secs for c in s.claims]


def test_the_claims_that_do_not_hold_are_exactly_the_known_ones(report):
    _, _, secs = report
    failing = {c.text for c in _claims(secs) if c.cls != "not reproduced" and not c.holds}
    assert failing == DOES_NOT_HOLD
    assert len(_claims(secs)) >= 60


def test_a_not_reproduced_claim_is_one_that_does_not_hold(report):
    _, _, secs = report
    nr = [c for c in _claims(secs) if c.cls == "not reproduced"]
    assert len(nr) >= 6
    assert not [c.text for c in nr if c.holds]


def test_every_claim_has_a_class_and_a_claim_without_one_is_refused(report):
    _, _, secs = report
    assert all(c.cls in CLASSES for c in _claims(secs))
    s = Section("x", "x")
    with pytest.raises(TypeError):
        s.claim("no class given", True)                     # the class is not optional
    with pytest.raises(ValueError, match="class must be one of"):
        Claim("a made-up class", True, "evidence")


def test_the_headline_counts_per_class_and_never_all_claims_at_once(report):
    _, path, secs = report
    html = path.read_text()
    head = html[html.index("Evidence, by class"):html.index("<nav>")]
    for cls in CLASSES:
        n = sum(c.cls == cls for c in _claims(secs))
        assert re.search(rf"<td>{re.escape(cls)}</td><td>{n}</td>", head), cls
    total = len(_claims(secs))
    assert f"of {total}" not in html                        # no "66 of 66 hold"
    # sanity checks are shown but not counted as evidence
    assert "(not evidence)" in headline(secs)


def test_sanity_and_negative_results_are_never_reproductions(report):
    _, _, secs = report
    for c in _claims(secs):
        if c.cls == "reproduced":
            assert "digit" in c.text or "printed" in c.text, c.text


def _cells(html):
    return re.findall(r"<td[^>]*>(.*?)</td>", html)


@pytest.mark.parametrize("printed", ["1.7382", "1.7104", "1.7204", "1.723", "-125.74",
                                     "125.74", "-10"])
def test_every_printed_robustness_number_sits_in_a_table_row_beside_ours(report, printed):
    """Table 3.1's and 4.3's S̄, chapter 5's poles and S̄: printed value, computed value and
    the digit comparison in one row."""
    _, path, _ = report
    html = path.read_text()
    rows = [r for r in re.findall(r"<tr>(.*?)</tr>", html) if printed in _cells(r)]
    assert rows, printed
    assert any(re.search(r"\d\.\d\de[-+]\d\d", r) and ("digits" in r or "differs" in r)
               for r in rows), rows


def test_the_loop_conditions_name_their_frequency_range(report):
    _, path, secs = report
    html = path.read_text()
    assert "1e-05..100000 rad/s, 4001 log-spaced points" in html
    cond = [c for c in _claims(secs) if "(3.28)" in c.text or "(3.30)" in c.text]
    assert len(cond) >= 10
    assert all("rad/s" in c.text + c.detail for c in cond)
    assert "cannot be checked" in html                       # no W_c, W_eta in the text


def test_a_claim_on_a_reshaped_run_says_so(report):
    _, _, secs = report
    claims = _claims(secs)
    reshaped = [c for c in claims if c.reshaped]
    assert reshaped and all(("60 s" in c.reshaped or "assumed" in c.reshaped or "grid" in
                             c.reshaped or "box of the sweep" in c.reshaped or
                             "extended from 6 s to 12 s" in c.reshaped) for c in reshaped)
    for c in claims:
        if "eventually" in c.text or "persists" in c.text:
            assert "60 s" in c.reshaped, c.text
        if "assumed gains" in c.text:
            assert "gives none" in c.reshaped, c.text
        if "whatever the gains" in c.text:
            assert "grid of 12 gain pairs" in c.reshaped, c.text


def test_no_table_cell_or_claim_prints_nan_or_inf(report):
    """A diverged run or an unsettled phase is said in words (or as ∞ for a gain margin),
    never as Python's 'nan' or 'inf'."""
    _, path, secs = report
    cells = re.findall(r"<td>(.*?)</td>", path.read_text(), flags=re.S)
    assert len(cells) > 200
    bad = [c for c in cells if re.search(r"\b(nan|inf)\b", c, flags=re.I)]
    assert not bad, bad[:5]
    words = [c.text + " " + c.detail for c in _claims(secs)]
    assert not [w for w in words if re.search(r"\b(nan|inf)\b|∞ s", w, flags=re.I)]


def test_report_writes_index_and_figures_with_a_stamp(report):
    out, path, _ = report
    html = path.read_text()
    assert path.name == "index.html"
    for title in ("Table 3.1", "Table 4.3", "Table 4.6", "figs. 4.4–4.6", "figs. 5.4, 5.5"):
        assert title in html
    assert re.search(r'class="stamp">twodof \d+\.\d+\.\d+.*numpy .*scipy .*numba ', html)
    figures = sorted(p.name for p in out.glob("*.png"))
    assert len(figures) >= 12
    for png in figures:
        assert (out / png).stat().st_size > 10_000 and png in html


def test_report_keeps_files_the_user_put_in_the_output_directory(report):
    out, _, _ = report
    assert (out / "notes.txt").read_text() == "mine"
