"""bench/sim_planar.py compares like with like (issue 24): on a short run with the
scenario's events moved inside it, every pair of the bench's rows that runs one loop
agrees within the bench's 1e-9 rad (twodof against solve_ivp DOP853 at rtol 1e-12, the
hand-specialized loops, Pinocchio, MuJoCo, the batch), and the check catches the pair the
bench printed before: the default rest-start run against a zero-start reference. Not a
timed test: no time is measured or bounded."""

import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))

import sim_planar as B  # noqa: E402

#: planar-rigid for 1 s, its load and disturbance at a tenth of their times (0.4, 0.6 s)
SHORT = replace(B.SCN, simulation=replace(B.SCN.simulation, duration=1.0),
                events=tuple(replace(e, t=e.t / 10) for e in B.SCN.events))


@pytest.fixture(scope="module")
def runs():
    return B.runs(SHORT)


def test_the_short_run_has_both_events_and_the_default_rest_start():
    assert [e.kind for e in SHORT.events] == ["load", "disturbance"]
    assert [k0 for k0, *_ in B.segments(SHORT)] == [0, 400, 600]
    assert SHORT.simulation.start == "rest"


def test_every_pair_of_rows_of_one_loop_agrees_within_1e_9_rad(runs):
    rows = B.check(runs)
    assert [w for w, _, _ in rows] == [w for w, a, _ in B.PAIRS if a in runs]
    assert {"dop853", "engine_direct", "hand", "hand_direct", "hand_batch"} <= set(runs)
    # the accuracy row is an integration error, not a copy: RK4 at 1 ms against DOP853
    err = dict((w, e) for w, e, _ in rows)[B.PAIRS[0][0]]
    assert 1e-14 < err <= 1e-9


def test_the_hand_specialized_loops_follow_the_engine_to_rounding(runs):
    q = runs["engine"][-1]
    np.testing.assert_allclose(runs["hand"], q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(runs["hand_direct"], q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(runs["hand_batch"], runs["engine_batch"], rtol=0, atol=1e-12)


def test_a_reference_of_another_start_is_caught_before_any_ratio(runs):
    """The accuracy row as printed before issue 24: rest start against zero start."""
    unlike = dict(runs, dop853=B.ivp_closed_loop(B.start_of(SHORT, "zero"), "DOP853", 1e-12,
                                                 1e-12))
    with pytest.raises(B.UnlikeLoops, match="DOP853"):
        B.check(unlike)


def test_a_run_with_another_event_is_caught():
    """The hand-specialized loop without the disturbance (as the bench ran it before)."""
    no_dist = replace(SHORT, events=SHORT.events[:1])
    res = {"engine": B.engine_q(SHORT), "hand": B.hand_loop(no_dist)()}
    with pytest.raises(B.UnlikeLoops, match="hand-specialized"):
        B.check(res)
