"""report.compare: a computed value against the dissertation's printed digits."""

import pytest

from twodof.report.compare import compare, in_notation


def test_a_value_printed_as_an_integer_must_equal_it():
    # the structural 1 (monic k) and 0 (k(0) = 0) of the tables are exact, not rounded
    assert not compare(1.9, "1").agrees
    assert not compare(0.9, "0").agrees
    assert not compare(1.0 + 1e-9, "1").agrees
    assert not compare(-8.0 + 1e-6, "-8").agrees
    assert compare(1.0, "1").agrees and compare(0.0, "0").agrees
    assert compare(-8.0 * (1 + 1e-15), "-8").agrees          # equal to rounding


@pytest.mark.parametrize("value, printed, truncated, rounded", [
    (2236067.9775, "2.23606797E6", True, False),     # Table 3.1 prints truncated digits
    (2236067.9775, "2.23606798E6", False, True),
    (10246.6701512, "0.01024667E6", True, True),
    (52.95004, "52.9512", False, False),             # Table 4.3's k1 typo
    (-125.7423, "-125.74", True, True),
    (125.7423, "-125.74", False, False),             # the sign is a digit
])
def test_printed_digits_agree_by_truncation_or_rounding_and_nothing_else(value, printed,
                                                                        truncated, rounded):
    c = compare(value, printed)
    assert (c.truncated, c.rounded) == (truncated, rounded)
    assert c.agrees == (truncated or rounded)


def test_values_are_written_in_the_printed_notation_with_more_digits():
    assert in_notation(10246.6701512, "0.01024667E6") == "0.0102466701512E6"
    assert in_notation(1.0, "1") == "1"
    assert in_notation(1.9, "1") == "1.9"
