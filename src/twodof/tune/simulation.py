"""The design page's Simulate: a robot joint's design in a shipped scenario (the nonlinear
robot), in a thread of its own, one at a time, shown as error and torque curves and a 3D
animation (:mod:`twodof.viz`).
"""

from __future__ import annotations

import functools
import html
import threading
from functools import partial

import numpy as np

from ..errors import TwoDOFError
from ..sim import scenario as S
from ..viz.embed import frame_inline
from .browser import Browser, guarded, log

NO_SCENARIO = "(no shipped scenario on this robot)"
SIM_NEEDS_JOINT = ("Simulate runs a robot joint's design in a shipped scenario (the "
                   "nonlinear robot): choose Plant: robot joint to use it")


@functools.cache
def scenarios_for(robot: str) -> tuple:
    """Shipped scenarios on this robot with a 2DOF entry (the simulate button's choices);
    the shipped files do not change while the server runs, so each robot is looked up
    once, not at every change of the robot choice."""
    out = []
    for name in S.available():
        try:
            scn = S.load_scenario(name)
        except TwoDOFError:
            continue
        if scn.robot.model == robot and "2dof" in scn.controllers and not scn.flexible:
            out.append(name)
    return tuple(out)


class Simulation(Browser):
    """Simulate of the page (a mixin of :class:`twodof.tune.page.Page`: it reads the
    page's inputs with `inputs`, draws in `sim_err`, `sim_tau`, `sim_anim` and writes
    `sim_msg`)."""

    def _sim_ready(self):
        """Simulate only for a robot joint (it runs a shipped scenario of that robot), and
        one run at a time; the reason is shown under the button."""
        joint = self.w["source"].value == "robot joint"
        self.w["simulate"].disabled = not joint or self._sim_thread is not None
        if not joint:
            self.sim_msg.text = f"<span id='sim_why'>{SIM_NEEDS_JOINT}</span>"
        elif "id='sim_why'" in self.sim_msg.text:
            self.sim_msg.text = ""

    @guarded
    def simulate(self):
        """Run the chosen shipped scenario with this design's ρ, σ on the chosen joint (the
        other joints as the scenario has them), in a thread of its own (a daemon: SIGTERM
        does not wait for it; a simulation writes nothing), one at a time: the button is
        disabled meanwhile, and a click the browser sends anyway is refused here."""
        if self._sim_thread is not None:
            return
        try:
            if self._choice("source") != "robot joint":
                self.sim_msg.text = SIM_NEEDS_JOINT
                return
            name = self._choice("scenario")
            if name == NO_SCENARIO:
                self.sim_msg.text = "no shipped scenario uses this robot"
                return
            inp = self.inputs()
            j = int(self._choice("joint")) - 1
            baseline = self._choice("baseline")
        except TwoDOFError as e:
            self.sim_msg.text = (f"<span id='sim_refused' style='color:#b00020'>not simulated: "
                                 f"{html.escape(str(e)[:300])}</span>")
            return
        if inp.observer_roots is not None:
            self.sim_msg.text = ("a scenario's 2DOF entry takes ρ and σ, not observer roots: "
                                 "clear the observer roots to simulate")
            return
        self.sim_msg.text = (f"simulating {html.escape(name)} … (ρ, σ and the reference on "
                             f"joint {j + 1}; the pole variant, δ_r and ā on every joint)")
        self._sim_thread = threading.Thread(target=self._simulate, args=(name, j, inp, baseline),
                                            name="twodof-tune-simulate", daemon=True)
        self._sim_ready()
        self._sim_thread.start()

    def _simulate(self, name, j, inp, baseline):
        try:
            scn = S.load_scenario(name)
            spec = scn.controllers["2dof"].spec
            rho, sigma = np.array(spec.rho, float), np.array(spec.sigma, float)
            rho[j], sigma[j] = inp.rho, inp.sigma
            scn = S.with_controller(scn, "2dof", rho=rho, sigma=sigma,
                                    reference=tuple(inp.reference if i == j else r
                                                    for i, r in enumerate(spec.reference)),
                                    poles=inp.poles, a_bar=inp.a_bar,
                                    delta_r=None if inp.delta_r is None else
                                    np.asarray(inp.delta_r, float))
            which = ["2dof"] + ([baseline] if baseline in scn.controllers else [])
            results = {c: S.simulate(scn, c, on_diverge="mark") for c in which}
            anim = frame_inline(results, S.build_plant(scn), scn.events, height=520, width=610,
                                title=f"{name}, joint {j + 1} with this page's ρ, σ")
        except Exception as e:   # noqa: BLE001 - the button must come back whatever failed
            known = isinstance(e, (TwoDOFError, ArithmeticError))
            if not known:
                log.warning("design page: %s in a simulation: %s", type(e).__name__, e)
            what = "simulation failed" if known else \
                f"simulation failed (internal error {type(e).__name__}; please report it)"
            msg = (f"<span style='color:#b00020'>{what}: "
                   f"{html.escape(str(e)[:300])}</span>")
            self.doc.add_next_tick_callback(partial(self._sim_text, msg))
            return
        self.doc.add_next_tick_callback(partial(self._sim_show, name, j, results, anim))

    def _sim_text(self, msg):
        self._sim_thread = None
        self._sim_ready()
        self.sim_msg.text = msg

    @guarded
    def _sim_show(self, name, j, results, anim=""):
        from bokeh.models import ColumnDataSource
        self._sim_thread = None
        self._sim_ready()
        self.sim_anim.text = anim
        for r in self._sim_lines:
            r.visible = False
        colors = ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b", "#e377c2")
        lines = []
        for c, res in results.items():
            e = np.asarray(res.e)
            src = ColumnDataSource(dict(t=res.t, **{f"e{i}": e[:, i] for i in range(e.shape[1])},
                                        **{f"u{i}": res.u[:, i] for i in range(res.u.shape[1])}))
            dash = "solid" if c == "2dof" else "dotted"
            for i in range(e.shape[1]):
                lines.append(self.sim_err.line("t", f"e{i}", source=src, color=colors[i % 7],
                                               line_dash=dash, legend_label=f"{c} joint {i + 1}"))
                lines.append(self.sim_tau.line("t", f"u{i}", source=src, color=colors[i % 7],
                                               line_dash=dash))
        self._sim_lines = lines
        parts = []
        for c, res in results.items():
            div = res.meta.get("diverged_at")
            state = f"diverged at t = {div[0]:.4f} s" if div else "stable"
            mx = np.nanmax(np.abs(np.asarray(res.e)), axis=0)
            parts.append(f"{c}: {state}; max |e| per joint: "
                         + ", ".join(f"{x:.3g}" for x in mx))
        self.sim_msg.text = (f"<span id='simulated'>{html.escape(name)} with ρ, σ of this page "
                             f"on joint {j + 1}: " + "; ".join(parts) + "</span>")
