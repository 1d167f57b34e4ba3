"""PD and PID baselines (twodof.pid) in the 2DOF polynomial form."""

import numpy as np
import pytest

from twodof.errors import DesignError
from twodof.pid import PD, PID, pd_from_bandwidth


def test_pd_polynomials():
    c = PD(2000, 200)
    assert c.h.tolist() == [200, 2000] and c.q.tolist() == [200, 2000] and c.k.tolist() == [1]
    assert not c.proper


def test_pid_polynomials():
    c = PID(2000, 1000, 200)
    assert c.h.tolist() == [200, 2000, 1000] and c.k.tolist() == [1, 0]


def test_filtered_pid_is_b5():
    """Kp (1 + 1/(Ti s) + Td s/(1 + Td s/N)) with Ti = Kp/Ki, Td = Kd/Kp (B.5)."""
    Kp, Ki, Kd, N = 4000.0, 800.0, 60.0, 3.0
    c = PID(Kp, Ki, Kd, N=N)
    Ti, Td = Kp / Ki, Kd / Kp
    for s in (0.3j, 2 + 5j, 300j):
        want = Kp * (1 + 1 / (Ti * s) + Td * s / (1 + Td * s / N))
        assert np.isclose(np.polyval(c.h, s) / np.polyval(c.k, s), want, rtol=1e-12)
    assert c.proper


def test_pd_from_bandwidth_is_critically_damped_on_a_double_integrator():
    c = pd_from_bandwidth(20.0)
    assert (c.Kp, c.Kd) == (400.0, 40.0)
    # s^2 + Kd s + Kp = (s + 20)^2
    np.testing.assert_allclose(np.roots([1, c.Kd, c.Kp]), [-20, -20], atol=1e-6)


@pytest.mark.parametrize("args", [(0, 1), (-1, 1), (1, -1), (float("nan"), 1)])
def test_bad_gains_are_named(args):
    with pytest.raises(DesignError, match="K"):
        PD(*args)
