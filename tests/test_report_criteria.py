"""report.criteria: a behaviour claim is decided only beyond the stated margin."""

import math

import pytest

from twodof.report import criteria as K


def test_two_numbers_within_the_margin_leave_a_comparison_inconclusive():
    # sec. 5.3.4's peak torques during the move (2DOF vs PD cascade, q1 and q2)
    for a, b in ((52.99, 53.12), (27.30, 27.53)):
        d = K.less(a, b, "2DOF", "PD", "N m")
        assert d.result == "inconclusive" and not d.holds
        assert "within the 10 % margin" in d.criterion and "2DOF 52.99" in K.less(
            52.99, 53.12, "2DOF", "PD").criterion


@pytest.mark.parametrize("a, b, result", [
    (1.0, 1.2, "holds"),            # 16.7 % apart
    (1.2, 1.0, "does not hold"),
    (1.0, 1.1, "inconclusive"),     # 9.1 % apart: within 10 %
    (1.0, 1.0, "inconclusive"),
    (0.0, 1e-4, "holds"),
])
def test_less_is_decided_by_the_separation_relative_to_the_larger(a, b, result):
    assert K.less(a, b).result == result
    assert K.greater(b, a).result == result        # the same comparison, the other way


def test_the_margin_is_ten_percent_of_the_larger_value():
    assert K.MARGIN == 0.10
    assert K.separation(0.9, 1.0) == pytest.approx(0.1)
    assert K.less(0.9, 1.0).result == "inconclusive"          # exactly the margin: not beyond
    assert K.less(0.8999, 1.0).result == "holds"


def test_a_run_that_never_settles_loses_to_one_that_does_and_two_are_not_told_apart():
    assert K.less(0.3, math.inf, "2DOF", "PID", "s").result == "holds"
    assert K.less(math.inf, 0.3).result == "does not hold"
    d = K.less(math.inf, math.inf, "2DOF", "PID", "s")
    assert d.result == "inconclusive" and "neither ends" in d.criterion
    assert "never (∞)" in d.criterion


def test_a_diverged_run_does_not_hold():
    assert K.less(math.nan, 1.0).result == "does not hold"


def test_every_is_as_weak_as_its_weakest_part():
    h, n, i = K.event(True, "a"), K.event(False, "b"), K.less(1.0, 1.05)
    assert K.every(h, h).result == "holds"
    assert K.every(h, i).result == "inconclusive"
    assert K.every(i, n, h).result == "does not hold"
    assert K.every(h, n).criterion == "a; b"


def test_a_decision_has_one_of_the_three_results():
    with pytest.raises(ValueError, match="holds, does not hold, inconclusive"):
        K.Decision("maybe", "")
