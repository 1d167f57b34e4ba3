"""What adding a kind costs (issue 21): a reference kind and an event kind are one class
each, in one module — here this test module — and a scenario file uses them by name;
nothing in twodof lists them. (A controller kind and a robot kind added from a test
module: tests/test_control_kinds.py.)"""

from dataclasses import dataclass

import numpy as np
import pytest

from twodof.sim import events as E
from twodof.sim.references import KINDS, Reference, reference_kind
from twodof.sim.scenario import ScenarioError, load_scenario, simulate


@reference_kind("cubic")
@dataclass(frozen=True)
class Cubic(Reference):
    """A cubic move from `start` to `goal` over [0, tf]: r = start + d (3 τ² − 2 τ³)."""

    start: np.ndarray
    goal: np.ndarray
    tf: float

    @classmethod
    def from_table(cls, r, n):
        return cls(r.numbers("start", n), r.numbers("goal", n), r.number("tf", positive=True))

    @property
    def n(self):
        return self.start.size

    def end_time(self):
        return self.tf

    def evaluate(self, t):
        tau = np.clip(np.atleast_1d(np.asarray(t, float)) / self.tf, 0.0, 1.0)[:, None]
        d = self.goal - self.start
        inside = (tau > 0) & (tau < 1)
        return (self.start + d * (3 * tau ** 2 - 2 * tau ** 3),
                np.where(inside, d * (6 * tau - 6 * tau ** 2) / self.tf, 0.0),
                np.where(inside, d * (6 - 12 * tau) / self.tf ** 2, 0.0))


class Kick(E.EventKind):
    """A disturbance of `torque` on every joint, as a kind of its own."""

    name = "kick"

    def read(self, r, n, sub):
        return {"torque": np.full(n, r.number("torque"))}

    def apply(self, robot, td, values):
        return robot, np.broadcast_to(values["torque"], td.shape).copy()


E.register(Kick())

SCENARIO = """
name = "cubic-kick"
title = "a reference kind and an event kind from a test module"
[robot]
model = "ch3-plant"
params = "nominal"
[design]
num = [1.0]
den = [1.0, 0.0, 0.0]
[simulation]
duration = 4.0
dt = 0.001
[reference]
kind = "cubic"
start = [0.0]
goal = [1.0]
tf = 1.5
[[events]]
t = 3.0
kind = "kick"
torque = 2.0
[controllers.2dof]
rho = [1e11]
sigma = [1e4]
"""


def test_a_reference_kind_is_one_class_and_runs_from_a_scenario_file(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(SCENARIO)
    scn = load_scenario(p)
    assert isinstance(scn.reference, Cubic) and "cubic" in KINDS
    res = simulate(scn, "2dof")
    # the reference the engine sampled is the cubic's own formula at its mid-point
    k = int(round(0.75 / 1e-3))
    assert res.r[k, 0] == pytest.approx(0.5, abs=1e-12)
    assert res.r[-1, 0] == 1.0 and abs(res.e[int(round(2.9 / 1e-3)), 0]) < 1e-3


def test_an_event_kind_is_one_class_and_acts_like_the_built_in_disturbance(tmp_path):
    """The kick of 2 N m at 3 s gives the run the built-in disturbance would give."""
    p = tmp_path / "s.toml"
    p.write_text(SCENARIO)
    kick = simulate(load_scenario(p), "2dof")
    q = tmp_path / "d.toml"
    q.write_text(SCENARIO.replace('kind = "kick"\ntorque = 2.0',
                                  'kind = "disturbance"\ntorque = [2.0]'))
    builtin = simulate(load_scenario(q), "2dof")
    assert np.array_equal(kick.q, builtin.q) and np.max(np.abs(kick.e[3100:])) > 1e-5


def test_an_unknown_kind_names_the_registered_ones(tmp_path):
    p = tmp_path / "s.toml"
    p.write_text(SCENARIO.replace('kind = "cubic"', 'kind = "quintic"'))
    with pytest.raises(ScenarioError, match="cubic") as e:
        load_scenario(p)
    assert "lspb" in str(e.value)
