"""report.robustness: the re-run commands of the worst variants print the numbers the
sweep file means (21.45 kg, not 21.450000000000003)."""

from decimal import Decimal

import pytest

from twodof.sweep import load_sweep
from twodof.sweep.summary import rerun_command


@pytest.mark.parametrize("name", ["planar-rigid", "scara-regulation"])
def test_every_corner_of_a_shipped_box_is_the_decimal_its_file_gives(name):
    spec = load_sweep(name)
    corners = 2 ** len(spec.names)
    vals = spec.values(0, corners)
    for p in spec.parameters:
        # the bounds are the decimals (a scenario value times 1 ± a relative range)
        for bound in (p.lo, p.hi):
            assert len(Decimal(repr(bound)).as_tuple().digits) <= 6, (p.name, bound)
        # and a corner is a bound itself, not lo + (hi − lo) an ulp away
        assert set(vals[p.name].tolist()) == {p.lo, p.hi}, p.name


def test_the_rerun_command_of_the_upper_corner_reads_as_the_file_means_it():
    spec = load_sweep("scara-regulation")
    top = 2 ** len(spec.names) - 1              # every parameter at its upper bound
    vals = {k: float(v[0]) for k, v in spec.values(top, top + 1).items()}
    cmd = rerun_command(spec, "2dof", vals)
    # Table A.2's m2 = 19.5 kg, +10 %: 21.45; J1 = 0.23 kg m², +10 %: 0.253
    assert "m2=21.45," in cmd and "J1=0.253," in cmd and "m4=1.65," in cmd
    assert "0000000" not in cmd and "9999999" not in cmd
