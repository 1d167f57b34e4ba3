"""report.sections: the digit tables count their structural entries apart, compare outputs
never inputs, say how the text rounds, and show the values an independent computation
gives. Chapter 5's section alone is quick; the tests of all digit tables share one
rendering of them (~10 s on a loaded machine: marked slow)."""

import html as H
import math
import re

import numpy as np
import pytest
from scipy import optimize

from twodof import robots
from twodof.design import lqr_2dof
from twodof.linearize import joint_models
from twodof.report import render
from twodof.report import chapter5 as C5
from twodof.report import sections as S
from twodof.report.html import overlap

DIGITS = [S.linear_models, S.table_3_1, S.table_4_3, S.table_4_6, S.table_4_7, S.rounding,
          C5.chapter_5_design]


def _render(tmp_path_factory, sections):
    out = tmp_path_factory.mktemp("digits")
    path, secs = render(out, sections=sections)
    return path.read_text(encoding="utf-8"), {s.id: s for s in secs}


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    return _render(tmp_path_factory, DIGITS)


@pytest.fixture(scope="module")
def ch5(tmp_path_factory):
    return _render(tmp_path_factory, [C5.chapter_5_design])


def _claim(secs, sid, start):
    return next(c for c in secs[sid].claims if c.text.startswith(start))


def _rows(html):
    return [[H.unescape(re.sub(r"<[^>]+>", "", c)).strip()
             for c in re.findall(r"<td[^>]*>(.*?)</td>", r, flags=re.S)]
            for r in re.findall(r"<tr>(.*?)</tr>", html, flags=re.S)]


def _row(html, first, printed):
    rows = [r for r in _rows(html) if r and r[0] == first and r[1] == printed]
    assert len(rows) == 1, (first, printed, rows)
    return rows[0]


def sup_S(num, den, h, k):
    """sup |S(jω)| = |a k / (a k + c h)| by a dense log grid and a bounded refinement,
    numpy and scipy only (no twodof)."""
    def mag(lw):
        s = 1j * np.exp(lw)
        ak = np.polyval(den, s) * np.polyval(k, s)
        return np.abs(ak / (ak + np.polyval(num, s) * np.polyval(h, s)))
    lw = np.linspace(math.log(1e-2), math.log(1e5), 40001)
    i = int(np.argmax(mag(lw)))
    r = optimize.minimize_scalar(lambda x: -mag(np.array([x]))[0],
                                 bounds=(lw[max(i - 1, 0)], lw[min(i + 1, lw.size - 1)]),
                                 method="bounded", options={"xatol": 1e-12})
    return -r.fun


@pytest.mark.slow
def test_every_digit_claim_compares_outputs_that_are_none_of_its_inputs(report):
    _, secs = report
    claims = [c for s in secs.values() for c in s.claims]
    for c in claims:
        assert overlap(c) == [], (c.text, overlap(c))
        if c.cls in ("reproduced", "quantitative"):
            assert c.inputs and c.compared, c.text


def test_chapter_5s_real_pole_is_the_chosen_input_not_a_compared_result(ch5):
    html, secs = ch5
    assert [overlap(c) for c in secs["ch5-design"].claims] == [[]] * 3
    pair = _claim(secs, "ch5-design", "the printed pole pair")
    assert pair.cls == "quantitative" and pair.holds
    assert pair.inputs["delta_r root"] == -10.0
    assert all(abs(abs(v) - 10.0) > 1 for v in pair.compared.values()
               for v in ([v.real, v.imag] if isinstance(v, complex) else [v]))
    assert not [c for c in secs["ch5-design"].claims if c.cls == "reproduced"]
    row = _row(html, "real pole", "-10")
    assert "input" in row[-1] and "not compared" in row[-1]
    design = _claim(secs, "ch5-design", "the printed rigid-stage design")
    assert design.cls == "not reproduced" and not design.holds
    assert "23 % below the printed S̄" in design.detail


def test_the_pole_pair_row_is_the_lqr_pair_of_one_over_s_squared(ch5):
    html, _ = ch5
    r = 1e9 ** 0.25 / math.sqrt(2)          # roots of s⁴ + ρ in the left half plane
    assert float(_row(html, "pole pair, real part", "-125.74")[2]) == pytest.approx(-r, rel=1e-9)
    assert float(_row(html, "pole pair, imaginary part", "125.74")[2]) == pytest.approx(r,
                                                                                       rel=1e-9)


@pytest.mark.slow
def test_the_sensitivity_peaks_in_the_rows_are_the_suprema_computed_here(report):
    html, _ = report
    # Table 3.1 from its printed h, k on 1/s²: the printed digits are 8-9 significant
    h = [10246.67, 381869.74, 2236067.97]
    k = [1.0, 143.32948, 0.0]
    assert float(_row(html, "‖S‖∞ (S̄)", "1.7382")[2]) == pytest.approx(
        sup_S([1.0], [1.0, 0.0, 0.0], h, k), rel=1e-6)
    # Table 4.3 on the loaded models, chapter 5's two variants: the designs, S computed here
    loaded = joint_models(robots.load("planar2", "nominal").with_load(0.6, 3.0))
    for j, p in ((0, "1.7104"), (1, "1.7204")):
        c = lqr_2dof(*loaded[j], 1e11, 1e4)
        row = _row(html, f"joint {j + 1}", p)
        assert float(row[2]) == pytest.approx(sup_S(*loaded[j], c.h, c.k), abs=2e-5)
    for name, kw in (("(3.55) extended", {}),
                     ("(3.56), δ_r = s + 10", dict(poles="separate", delta_r=[1.0, 10.0]))):
        c = lqr_2dof([1.0], [1.0, 0.0, 0.0], 1e9, 1e4, **kw)
        assert float(_row(html, f"S̄, {name}", "1.723")[2]) == pytest.approx(
            sup_S([1.0], [1.0, 0.0, 0.0], c.h, c.k), rel=1e-6)


def test_the_text_gives_the_pd_of_chapter_5_gains_whose_poles_are_not_the_printed_ones(ch5):
    html, secs = ch5
    c = _claim(secs, "ch5-design", "the rigid-stage PD")
    assert c.cls == "not reproduced" and not c.holds
    assert c.compared == {"pole 1": -20.0, "pole 2": -20.0}       # s² + 40 s + 400 = (s + 20)²
    assert "(s + 20)²" in html and "w_ri = 10" in html


@pytest.mark.slow
@pytest.mark.parametrize("sid, start, computed, apart", [
    # printed entries: Table 3.1 has 9, of which k's 1 and 0 are structural
    ("table-3-1", "Table 3.1 comes out", 7, 2),
    # Table 4.3: 18 entries, k1 and k2 each monic with k(0) = 0; k1's s term is the typo
    ("table-4-3", "Table 4.3 follows from the loaded", 14, 4),
    ("table-4-6", "Table 4.6 comes out", 14, 4),
    # Tustin: each k(z) has the structural −8
    ("table-4-7", "Table 4.7 comes out", 16, 2),
    ("table-4-7", "appendix C comes out", 16, 2),
])
def test_digit_claims_count_the_computed_coefficients_and_the_structural_ones_apart(
        report, sid, start, computed, apart):
    _, secs = report
    c = _claim(secs, sid, start)
    assert c.cls == "reproduced"
    assert f"of the {computed} computed coefficients" in c.detail, c.detail
    assert f"{apart} more entries are exact by construction" in c.detail
    assert len(c.compared) == computed - (sid == "table-4-3")    # k1's typo is not compared


@pytest.mark.slow
def test_the_models_count_their_zero_s_terms_and_the_input_passed_through_apart(report):
    html, secs = report
    c = _claim(secs, "models", "(4.5), (4.6) and Table 4.4")
    # 6 models × 3 printed entries: 6 zero s terms, and SCARA joint 4's H̄44 = J4 = 0.1
    assert "11 of the 11 computed coefficients do; 7 more" in c.detail
    assert not [v for v in c.compared.values() if v == 0.1]
    assert "input: J3 = 0.1" in html or "input: J4 = 0.1" in html
    assert "rounded (not truncated)" in c.detail


@pytest.mark.slow
@pytest.mark.parametrize("table, rule, value", [
    ("(4.5), (4.6), Table 4.4", "rounded", "5.7404"),
    ("(4.5), (4.6), Table 4.4", "rounded", "4.2359"),
    ("Table 3.1", "truncated", "2.23606797E6"),
    ("Table 4.3", "truncated", "67.1206"),
    ("Table 4.6", "truncated", "87.6492"),
    ("Table 4.7", "truncated", "3.82470141"),
    ("appendix C", "rounded", "0.65720118635667E5"),
])
def test_how_the_text_rounds_is_decided_per_table_by_the_values_that_tell(report, table, rule,
                                                                         value):
    html, secs = report
    c = _claim(secs, "rounding", f"{table}: the printed digits are {rule}")
    assert c.holds and value in c.compared
    row = next(r for r in _rows(html) if r and r[0] == table)
    assert value in (row[1] if rule == "truncated" else row[2])


@pytest.mark.slow
def test_rounding_noise_is_printed_as_zero_in_the_loop_tables(report):
    html, _ = report
    row = next(r for r in _rows(html) if r and r[0] == "PD on (4.5)")
    assert row[5] == "0"                     # GM lower: 1.8e-18 in double precision
    loops = [r for t in re.findall(r"<table.*?</table>", html, flags=re.S)
             if "<th>GM lower</th>" in t for r in _rows(t)]
    assert len(loops) >= 10
    assert not [r for r in loops if any(re.fullmatch(r"-?[\d.]+e-\d\d", x) for x in r)]
    assert "GM ∞: the phase of L never crosses" in html
