"""report.html: claims carry their inputs and compared values, results and classes; the
page's numbers and layout."""

import re

import pytest

from twodof.report import criteria as K
from twodof.report.html import CLASSES, Claim, Section, fmt, headline, num, overlap, page, table


def test_a_compared_value_that_is_an_input_is_found():
    # chapter 5: the real pole −10 of the printed poles is the root of the chosen δ_r = s + 10
    c = Claim("the (3.56) variant gives the printed poles", True, "reproduced",
              inputs={"rho": 1e9, "delta_r root": -10.0},
              compared={"pair": complex(-125.743, 125.743), "real pole": -10.000000000000002})
    assert overlap(c) == [("real pole", "delta_r root")]
    # the magnitude decides: a coefficient 10 of δ_r = s + 10 is the same number
    c2 = Claim("x", True, "reproduced", inputs={"delta_r": [1.0, 10.0]},
               compared={"pole": -10.0})
    assert overlap(c2) == [("pole", "delta_r[1]")]


def test_outputs_apart_from_the_inputs_and_zeros_are_not_an_overlap():
    c = Claim("pair only", True, "quantitative", inputs={"rho": 1e9, "d0": 0.0},
              compared={"pair": complex(-125.743, 125.743), "G": 0.0})
    assert overlap(c) == []


def test_a_behaviour_claim_needs_a_stated_margin_criterion():
    with pytest.raises(ValueError, match="stated margin criterion"):
        Claim("2DOF settles faster", True, "behaviour")
    with pytest.raises(ValueError, match="stated margin criterion"):
        Claim("PD keeps an error (fig. 4.12)", True, "simulated stand-in")
    c = Claim("2DOF settles faster", K.less(0.3, 0.31, "2DOF", "PID", "s"), "behaviour")
    assert (c.result, c.holds) == ("inconclusive", False) and "margin" in c.criterion


def test_the_headline_counts_each_result_of_each_class():
    s = Section("x", "x")
    s.claim("a", K.less(1.0, 2.0), "behaviour")
    s.claim("b", K.less(1.0, 1.05), "behaviour")
    s.claim("c", K.less(2.0, 1.0), "simulated stand-in")
    s.claim("d", False, "not reproduced")
    s.claim("e", True, "consistency")
    h = headline([s])
    assert "<td>behaviour</td><td>2</td><td class=\"text\">1 hold, 0 do not hold, 1 " \
           "inconclusive</td>" in h
    assert "0 hold, 1 do not hold, 0 inconclusive" in h
    assert "1 not given by the method" in h
    assert "1 hold, 0 do not hold (not evidence)" in h
    assert set(re.findall(r"<tr><td>([^<]+)</td>", h)) == set(CLASSES)


def test_the_classes_include_the_stand_in_for_a_measurement_and_consistency():
    assert "bench measurement" in CLASSES["simulated stand-in"]
    assert "not counted as evidence" in CLASSES["consistency"]
    assert "inconclusive" in CLASSES["behaviour"]


@pytest.mark.parametrize("v, spec, text", [
    (1.762e-18, ".4g", "0"),            # Table 4.3's GM lower of the PD: rounding noise
    (-5.637e-15, ".4g", "0"),
    (1.8e-12, ".1e", "1.8e-12"),        # above ZERO: a value
    (float("inf"), ".4g", "∞"),
    (float("nan"), ".4g", "—"),
])
def test_numbers_below_the_zero_tolerance_print_as_zero(v, spec, text):
    assert num(v, spec) == text


def test_complex_parts_below_the_zero_tolerance_print_as_zero():
    assert fmt(complex(3e-15, 125.743), 6) == "0 + 125.743j"
    assert fmt(-125.74334, 6) == "-125.743"


def test_text_columns_are_marked_for_wrapping_and_left_alignment():
    t = table(["a", "b"], [["1", "words"]], text=(1,))
    assert '<th class="text">b</th>' in t and '<td class="text">words</td>' in t
    assert "<td>1</td>" in t


def _wide_page(tmp_path):
    """A page with the report's widest kinds of table and a long contents list."""
    secs = []
    for i in range(16):
        s = Section(f"s{i}", f"Sec. 4.4.{i}, figs. 4.12–4.14 — SCARA bench run, digital "
                             "controllers at 1 ms, joint friction (simulated)" if i % 3 == 0
                    else f"Table 4.{i} and appendix C — digital 2DOF controllers, Tustin at 1 ms")
        s.add(table(["loop", "‖S‖∞", "at ω (rad/s)", "GM", "GM bound ≥ S̄/(S̄−1)", "GM lower",
                     "bound ≤ S̄/(S̄+1)", "PM (deg)", "PM bound ≥ 2 asin(1/2S̄)"],
                    [["2DOF joint 1 on (4.5)", "1.716554", "34.85", "∞", "2.396", "0.06769",
                      "0.6319", "35.64", "33.87"]]))
        s.claim("a claim with a long text " * 4, K.less(1.0, 1.05, "x", "y"), "behaviour",
                "numbers " * 40)
        secs.append(s)
    p = tmp_path / "index.html"
    p.write_text(page("t", "<p>intro</p>", secs), encoding="utf-8")
    return p


def test_a_page_fits_a_1400_px_window_and_its_contents_entries_do_not_overlap(tmp_path):
    pytest.importorskip("playwright.sync_api")
    import report_layout
    if not report_layout.chromium():
        pytest.skip("no Chromium (set TWODOF_CHROMIUM)")
    assert report_layout.problems(_wide_page(tmp_path)) == []
