"""``twodof reproduce``: every section builds, every claim carries its evidence class and a
result decided by a stated criterion, the headline counts per class and result, the claims
that do not hold or are inconclusive are exactly the known ones, no claim compares one of
its inputs, and the page fits a 1400 px window."""

import re

import pytest

from twodof.report import render
from twodof.report.html import CLASSES, DECIDED, Claim, Section, headline, overlap
from twodof.sweep import load_sweep

#: the whole report is rendered once for this module (~2 min on a loaded machine): CI runs
#: it, not the quick loop
pytestmark = pytest.mark.slow

#: claims of the text the simulations do not confirm, each with why (the report says so in
#: its row); a change that makes one hold, or another fail, must update this list
DOES_NOT_HOLD = {
    # planar robot, sec. 4.3.3: "the PID nulls the error but settles slowly" -- by the end
    # of the text's 10 s its error is still 4.6e-4, 3.4e-4 > the 1e-4 band; it holds at 60 s
    "PID nulls the error on q1 within the text's 10 s",
    "PID nulls the error on q2 within the text's 10 s",
    # SCARA regulation: the same with the PID gains the report assumes (none are printed)
    *(f"PID (assumed gains) nulls the error on {j} within the text's 10 s"
      for j in ("theta1", "theta2", "d3", "theta4")),
    # bench with friction (PUMA 560 values): by 6 s the 2DOF has not yet broken theta1 free
    # (|e| 2.1e-4, twice the band; it settles 4.1 s after the move, 6.1 s into the run)
    "2DOF (Tustin, Table 4.7) reaches zero error on theta1 within the figure's 6 s (fig. 4.14)",
    # flexible joints, sec. 5.2: on a 12-pair gain grid the weakest PD (Kp 50, Kd 0.5) stays
    # stable, largest |e| 0.74 rad: 26 % below the criterion's 1 rad; the 11 others diverge
    "PD on link position and speed fails whatever the gains (sec. 5.2)",
    # the robustness sweeps: as on the one real plant, the PID has not nulled the error
    # by 10 s on any plant of either box (0 of 2048, 0 of 768)
    "planar-rigid: PID nulls the error within the text's 10 s on every plant of the set",
    "scara-regulation: PID nulls the error within the text's 10 s on every plant of the set",
}

#: claims whose two numbers lie within the report's 10 % margin
INCONCLUSIVE = {
    # sec. 5.3.4: during the move the 2DOF cascade's peak torque is 0.2 % (q1) and 0.8 %
    # (q2) below the PD's; over the run it is 2.1 and 8.5 times the PD's (the t = 0 spike)
    "during the polynomial move the 2DOF cascade's peak |u| on q1 is below the PD's "
    "(sec. 5.3.4)",
    "during the polynomial move the 2DOF cascade's peak |u| on q2 is below the PD's "
    "(sec. 5.3.4)",
    # bench: neither the 2DOF nor the PID settles on theta1 within the figure's 6 s
    "2DOF settles faster than PID on theta1 after move",
}

#: the headline: claims per class, and per result (holds, does not hold, inconclusive);
#: "not reproduced" claims are all not given by the method
HEADLINE = {
    "reproduced": (6, 6, 0, 0),
    "quantitative": (20, 20, 0, 0),
    "behaviour": (38, 27, 9, 2),
    "simulated stand-in": (10, 8, 1, 1),
    "consistency": (2, 2, 0, 0),
    "sanity": (32, 32, 0, 0),
    "not reproduced": (8, 0, 8, 0),
}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    (out / "notes.txt").write_text("mine")
    steps = []
    path, sections = render(out, progress=lambda *a: steps.append(a))
    return out, path, sections, steps


def _claims(secs):
    return [c for s in secs for c in s.claims]


def test_the_claims_that_do_not_hold_or_are_inconclusive_are_exactly_the_known_ones(report):
    secs = report[2]
    claims = [c for c in _claims(secs) if c.cls != "not reproduced"]
    assert {c.text for c in claims if c.result == "does not hold"} == DOES_NOT_HOLD
    assert {c.text for c in claims if c.result == "inconclusive"} == INCONCLUSIVE


def test_the_headline_counts_are_the_known_ones(report):
    _, path, secs, _ = report
    got = {cls: (len(cs), sum(c.result == "holds" for c in cs),
                 sum(c.result == "does not hold" for c in cs),
                 sum(c.result == "inconclusive" for c in cs))
           for cls in CLASSES for cs in [[c for c in _claims(secs) if c.cls == cls]]}
    assert got == HEADLINE
    html = path.read_text()
    head = html[html.index("Evidence, by class"):html.index("<nav>")]
    for cls, (n, held, failed, inconclusive) in HEADLINE.items():
        assert re.search(rf"<td>{re.escape(cls)}</td><td>{n}</td>", head), cls
    assert "27 hold, 9 do not hold, 2 inconclusive" in head
    assert "8 not given by the method" in head
    total = len(_claims(secs))
    assert f"of {total}" not in html                        # no "118 of 118 hold"
    assert "(not evidence)" in headline(secs)


def test_a_not_reproduced_claim_is_one_that_does_not_hold(report):
    nr = [c for c in _claims(report[2]) if c.cls == "not reproduced"]
    assert len(nr) >= 6
    assert not [c.text for c in nr if c.holds]


def test_every_claim_has_a_class_and_a_claim_without_one_is_refused(report):
    assert all(c.cls in CLASSES for c in _claims(report[2]))
    s = Section("x", "x")
    with pytest.raises(TypeError):
        s.claim("no class given", True)                     # the class is not optional
    with pytest.raises(ValueError, match="class must be one of"):
        Claim("a made-up class", True, "evidence")


def test_no_claim_compares_one_of_its_inputs(report):
    """A claim's compared values are outputs: none equals an input (δ_r's root is not a
    reproduced pole, J4 is not a reproduced H̄44); a digit or number claim names both."""
    for c in _claims(report[2]):
        assert overlap(c) == [], (c.text, overlap(c))
        if c.cls in ("reproduced", "quantitative"):
            assert c.inputs and c.compared, c.text


def test_every_behaviour_claim_states_the_criterion_that_decided_it(report):
    decided = [c for c in _claims(report[2]) if c.cls in DECIDED]
    assert len(decided) == HEADLINE["behaviour"][0] + HEADLINE["simulated stand-in"][0]
    for c in decided:
        assert c.criterion, c.text
        if c.result == "inconclusive":                    # said why: the margin, or no end
            assert "% margin" in c.criterion or "neither ends" in c.criterion, c.text


def test_the_bench_figures_are_simulated_stand_ins_for_measurements(report):
    bench = next(s for s in report[2] if s.id == "scara-bench")
    assert len(bench.claims) == 10 and {c.cls for c in bench.claims} == {"simulated stand-in"}
    figs = [c for c in _claims(report[2]) if re.search(r"fig\. 4\.1[234]\b", c.text)]
    assert len(figs) == 6 and {c.cls for c in figs} == {"simulated stand-in"}


def test_the_linear_test_against_the_simulation_is_consistency_and_says_how_little(report):
    cons = [c for c in _claims(report[2]) if c.cls == "consistency"]
    assert len(cons) == 2 and all("linear test" in c.text for c in cons)
    scara = next(c for c in cons if c.text.startswith("scara-regulation"))
    # 23 of the 64 variants pass the linear test; 41 fail it and have zero error
    assert "23 of 64 variants pass" in scara.detail and "41 of 64 fail" in scara.detail
    assert "41 of those have zero error" in scara.detail
    assert "cannot fail here" in scara.detail and "says little" in scara.detail


def test_sanity_and_negative_results_are_never_reproductions(report):
    for c in _claims(report[2]):
        if c.cls == "reproduced":
            assert "digit" in c.text or "printed" in c.text, c.text


@pytest.mark.parametrize("first, printed", [
    ("‖S‖∞ (S̄)", "1.7382"), ("joint 1", "1.7104"), ("joint 2", "1.7204"),
    ("pole pair, real part", "-125.74"), ("pole pair, imaginary part", "125.74"),
    ("S̄, (3.55) extended", "1.723"), ("S̄, (3.56), δ_r = s + 10", "1.723")])
def test_every_printed_robustness_number_sits_beside_the_value_computed_here(report, first,
                                                                            printed):
    """Table 3.1's and 4.3's S̄, chapter 5's pole pair and S̄: the row's twodof value is
    the supremum (the LQR pair) computed in the test without twodof's analysis."""
    import math

    from test_report_sections import _row, sup_S
    from twodof import robots
    from twodof.design import lqr_2dof
    from twodof.linearize import joint_models
    row = _row(report[1].read_text(), first, printed)
    value = float(row[2])
    if first.startswith("pole pair"):
        r = 1e9 ** 0.25 / math.sqrt(2)                      # roots of s⁴ + ρ
        assert value == pytest.approx(-r if "real" in first else r, rel=1e-9)
    elif first.startswith("joint"):
        m = joint_models(robots.load("planar2", "nominal").with_load(0.6, 3.0))[int(first[-1]) - 1]
        c = lqr_2dof(*m, 1e11, 1e4)
        assert value == pytest.approx(sup_S(*m, c.h, c.k), abs=2e-5)
    elif first.startswith("‖S‖∞"):
        assert value == pytest.approx(sup_S([1.0], [1.0, 0.0, 0.0], [10246.67, 381869.74,
                                                                     2236067.97],
                                            [1.0, 143.32948, 0.0]), rel=1e-6)
    else:
        kw = dict(poles="separate", delta_r=[1.0, 10.0]) if "3.56" in first else {}
        c = lqr_2dof([1.0], [1.0, 0.0, 0.0], 1e9, 1e4, **kw)
        assert value == pytest.approx(sup_S([1.0], [1.0, 0.0, 0.0], c.h, c.k), rel=1e-6)
    assert re.fullmatch(r"\d\.\d\de[-+]\d\d", row[3])          # the relative difference


def test_the_page_fits_a_1400_px_window_and_its_contents_do_not_overlap(report):
    pytest.importorskip("playwright.sync_api")
    import report_layout
    if not report_layout.chromium():
        pytest.skip("no Chromium (set TWODOF_CHROMIUM)")
    assert report_layout.problems(report[1]) == []


def test_the_long_sections_report_their_sub_steps(report):
    """Progress inside a section: every sweep chunk, every simulation section."""
    steps = [t for _, _, t, _ in report[3]]
    for name in ("planar-rigid", "scara-regulation"):
        n = load_sweep(name).n_chunks
        chunks = [t for t in steps if f"sweep {name}: chunk " in t]
        assert len(chunks) == n and f"chunk {n} of {n} (variants" in chunks[-1], chunks
    for title in ("Sec. 3.7.2", "Sec. 4.3.3", "Sec. 4.4.4", "Sec. 5.3.4", "Table B.1"):
        assert [t for t in steps if t.startswith(title) and ": " in t[len(title):]], title
    elapsed = [e for *_, e in report[3]]
    assert elapsed == sorted(elapsed)


def test_the_loop_conditions_name_their_frequency_range(report):
    _, path, secs, _ = report
    html = path.read_text()
    assert "1e-05..100000 rad/s, 4001 log-spaced points" in html
    cond = [c for c in _claims(secs) if "(3.28)" in c.text or "(3.30)" in c.text]
    assert len(cond) >= 10
    assert all("rad/s" in c.text + c.detail for c in cond)
    assert "cannot be checked" in html                       # no W_c, W_eta in the text


def test_a_claim_on_a_reshaped_run_says_so(report):
    secs = report[2]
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
    _, path, secs, _ = report
    cells = re.findall(r"<td>(.*?)</td>", path.read_text(), flags=re.S)
    assert len(cells) > 200
    bad = [c for c in cells if re.search(r"\b(nan|inf)\b", c, flags=re.I)]
    assert not bad, bad[:5]
    words = [c.text + " " + c.detail + " " + c.criterion for c in _claims(secs)]
    assert not [w for w in words if re.search(r"\b(nan|inf)\b|∞ s", w, flags=re.I)]


def test_report_writes_index_and_figures_with_a_stamp(report):
    out, path, _, _ = report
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
    out = report[0]
    assert (out / "notes.txt").read_text() == "mine"
