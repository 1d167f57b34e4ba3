"""The design page of ``twodof tune``: Bokeh widgets and plots over :mod:`.model`.

Every control calls :meth:`Page.request`, which coalesces a burst of changes (a
dragged slider) into one evaluation on the next tick of the server's loop; an
evaluation that fails shows its message and leaves the last good design drawn.

Every value the browser sends is untrusted: the browser can set any property of any
model (a Select's value and its options too). So the page keeps its own record of the
choices it offered and reads a choice only if it is one of them (:meth:`Page._choice`),
reads typed text only up to a length and without NUL characters (:meth:`Page._text`), and
turns every file name into a path only through :meth:`Page._target`; whatever else goes
wrong in a callback is a message on the page (:func:`_guarded`), never an exception in the
server's loop.
Numbers the tests read carry element ids (``S_inf``, ``poles``, ``coef-h`` ...);
coefficients are printed with repr(), all 17 significant digits, so what the page
shows is what :func:`twodof.design.lqr_2dof` returned.
"""

from __future__ import annotations

import functools
import html
import logging
import math
import threading
import time
from functools import partial
from pathlib import Path, PurePosixPath

import numpy as np

from .. import poly
from ..errors import TwoDOFError
from . import model as M

#: robots whose joints the page can model (rigid kinds and the URDF arms)
RIGID = ("scara4", "planar2", "ur3", "ur5", "ur10", "panda")
URDF_CHOICE = "URDF file…"
DIGITAL_METHODS = ("tustin", "zoh", "backward", "forward", "matched", "impulse")
NO_SCENARIO = "(no shipped scenario on this robot)"
#: the longest text a field is read with (a file name may be 4096 bytes on Linux)
MAX_TEXT = 4096
SIM_NEEDS_JOINT = ("Simulate runs a robot joint's design in a shipped scenario (the "
                   "nonlinear robot): choose Plant: robot joint to use it")
log = logging.getLogger(__name__)


def _guarded(method):
    """A callback of the page that cannot raise into Bokeh's loop (Bokeh would log a
    traceback and the browser would get an error reply): an exception no check of the page
    caught is shown on the page as an internal error, to be reported."""
    @functools.wraps(method)
    def call(self, *args):
        try:
            return method(self, *args)
        except Exception as e:     # noqa: BLE001 - the page must stay up whatever failed
            log.warning("design page: %s in %s: %s", type(e).__name__, method.__name__, e)
            self._show_error(f"<b>Internal error ({type(e).__name__} in {method.__name__}, a "
                             "check twodof lacks; please report it):</b> "
                             f"{html.escape(str(e)[:300])}")
    return call


def _fmt(v, digits=6) -> str:
    if v is None or (isinstance(v, float) and not math.isfinite(v)):
        return "∞" if v is not None and v > 0 else ("—" if v is None or math.isnan(v) else "0")
    return f"{v:.{digits}g}"


#: the page's roots: the controls and the readout (the message of a bad input right above
#: it) side by side, the plots below
TEMPLATE = """{% block contents %}
<div style="display: flex; align-items: flex-start">
{{ embed(roots.tune_controls) }}
<div>{{ embed(roots.tune_readout) }}</div>
</div>
{{ embed(roots.tune_plots) }}
{% endblock %}"""


def _roots_text(r) -> str:
    out = []
    for z in sorted(np.asarray(r, complex), key=lambda z: (z.real, -z.imag)):
        out.append(repr(float(z.real)) if abs(z.imag) < 1e-12 * max(1.0, abs(z))
                   else f"{float(z.real)!r}{'+' if z.imag >= 0 else '-'}{float(abs(z.imag))!r}j")
    return ", ".join(out)


def _finite(x):
    x = np.asarray(x, float).copy()
    x[~np.isfinite(x)] = np.nan
    return x


def _db(x):
    with np.errstate(divide="ignore", invalid="ignore"):
        return _finite(20.0 * np.log10(np.asarray(x, float)))


@functools.cache
def _scenarios_for(robot: str) -> tuple:
    """Shipped scenarios on this robot with a 2DOF entry (the simulate button's choices);
    the shipped files do not change while the server runs, so each robot is looked up
    once, not at every change of the robot choice."""
    from ..sim import scenario as S
    out = []
    for name in S.available():
        try:
            scn = S.load_scenario(name)
        except TwoDOFError:
            continue
        if scn.robot.model == robot and "2dof" in scn.controllers and not scn.flexible:
            out.append(name)
    return tuple(out)


class Page:
    """One browser session's page (Bokeh builds one per connection)."""

    def __init__(self, doc, workdir: Path):
        from bokeh.layouts import column, row
        from bokeh.models import (Button, CheckboxGroup, ColumnDataSource, DataRange1d, Div,
                                  Select, Slider, TextInput)
        from bokeh.plotting import figure

        self.doc, self.workdir = doc, Path(workdir).resolve()
        self.view = None
        self._failed = False         # the page shows a failed evaluation (not the Div's text:
        self._pending = False        # the browser can set that)
        self._syncing = False
        self._sim_thread = None      # the simulation running, if any (one at a time)
        self.last_update_ms = math.nan
        self.count = 0               # evaluations so far, shown (tests wait on it)
        self._label = ""
        w = self.w = {}
        w["source"] = Select(title="Plant", value="transfer function",
                             options=["transfer function", "robot joint"], name="source")
        w["num"] = TextInput(title="c(s), highest power first", value="1", name="num")
        w["den"] = TextInput(title="a(s), highest power first", value="1 0 0", name="den")
        w["robot"] = Select(title="Robot (nominal model)", value="scara4",
                            options=list(RIGID) + [URDF_CHOICE], name="robot")
        w["urdf"] = TextInput(title="URDF file (in the working folder)", value="", name="urdf")
        w["joint"] = Select(title="Joint", value="1", options=["1", "2", "3", "4"], name="joint")
        w["reference"] = Select(title="Reference", value="step", options=["step", "ramp", "sine"],
                                name="reference")
        w["w0"] = TextInput(title="ω0 of a sine reference (rad/s)", value="1", name="w0")
        w["poles"] = Select(title="Pole variant", value="extended",
                            options=["extended", "separate"], name="poles")
        w["delta_r"] = TextInput(title="δ_r for separate (3.56)", value="1 10", name="delta_r")
        w["a_bar"] = Select(title="ā", value="product", options=["product", "lcm"], name="a_bar")
        w["log_rho"] = Slider(title="log10 ρ", start=-4, end=18, value=11, step=0.05,
                              name="log_rho")
        w["rho"] = TextInput(title="ρ (3.44)", value="1e11", name="rho")
        w["log_sigma"] = Slider(title="log10 σ", start=-4, end=14, value=4, step=0.05,
                                name="log_sigma")
        w["sigma"] = TextInput(title="σ (3.51)", value="1e4", name="sigma")
        w["observer"] = TextInput(title="observer roots (optional, n−1 of them)", value="",
                                  name="observer")
        w["dist"] = TextInput(title="input-disturbance step (N m); W_s (3.69)", value="1",
                              name="dist")
        w["baseline"] = Select(title="Baseline", value="none", options=["none", "pd", "pid"],
                               name="baseline")
        w["save_path"] = TextInput(title="controller file (in the working folder)",
                                   value="controller.toml", name="save_path")
        w["digital"] = CheckboxGroup(labels=["also save the digital controller"], active=[0],
                                     name="digital")
        w["T"] = TextInput(title="sample time T (s)", value="0.001", name="T")
        w["method"] = Select(title="method (Table B.1)", value="tustin",
                             options=list(DIGITAL_METHODS), name="method")
        w["save"] = Button(label="Save", button_type="success", name="save")
        w["load_path"] = TextInput(title="load a controller file", value="", name="load_path")
        w["load"] = Button(label="Load", name="load")
        w["scenario"] = Select(title="Scenario", value="", options=[], name="scenario")
        w["simulate"] = Button(label="Simulate (nonlinear robot)", button_type="primary",
                               name="simulate")
        for key, widget in w.items():
            widget.css_classes = [f"tune-{key}"]
        #: what the server offered each choice widget: a value from the browser is read only
        #: if it is one of these (the browser can change a widget's options as well)
        self._offered = {key: tuple(w[key].options) for key in w
                         if isinstance(w[key], Select)}
        self._offered["digital"] = tuple(range(len(w["digital"].labels)))
        # fixed sizes, so that the page does not jump as their text changes; the message of
        # a bad input sits right above the readout, where the user looks after a change
        self.error = Div(text="", name="error", styles={"color": "#b00020"}, width=600,
                         height=75)
        self.plant_label = Div(text="", name="plant_label", width=300, height=40)
        # one Div for the status line, the numbers and the coefficients: each changed Div
        # costs the browser a re-render (~14 ms each in a Chrome trace of this page)
        self.readout = Div(text="", name="readout", width=600, height=470)
        self._readout_html = ""
        self.save_msg = Div(text="", name="save_msg", width=300, height=80)
        self.sim_msg = Div(text="", name="sim_msg", width=300, height=160)
        self.sim_anim = Div(text="", name="sim_anim", width=620, height=560,    # 3D, twodof.viz
                            disable_math=True)        # the page text has $ signs

        self.src_cl = ColumnDataSource(dict(x=[], y=[]))
        self.src_obs = ColumnDataSource(dict(x=[], y=[]))
        self.src_zero = ColumnDataSource(dict(x=[], y=[]))
        self.src_f = ColumnDataSource(dict(w=[], S=[], T=[], U=[], L=[], Ws=[], Sb=[]))
        self.src_t = ColumnDataSource(dict(t=[], r=[], y=[], u=[], yd=[]))
        # the baseline's curves: sent only while a baseline is chosen
        self.src_bf = ColumnDataSource(dict(w=[], bS=[], bL=[]))
        self.src_bt = ColumnDataSource(dict(t=[], by=[], bu=[], byd=[]))
        self._baseline_shown = False
        self.src_sim = ColumnDataSource(dict(t=[]))

        pz = figure(title="Closed-loop poles (×), observer poles (○), plant zeros (□)",
                    width=420, height=320, name="pz")
        pz.scatter("x", "y", source=self.src_cl, marker="x", size=11, line_width=2,
                   color="#1f77b4", legend_label="δ̄F")
        pz.scatter("x", "y", source=self.src_obs, marker="circle", size=9, fill_alpha=0,
                   line_width=2, color="#d62728", legend_label="q̂")
        base_lines = []      # the baseline's lines: their legend entries only with a baseline
        pz.scatter("x", "y", source=self.src_zero, marker="square", size=8, fill_alpha=0,
                   color="#2ca02c", legend_label="c")
        pz.xaxis.axis_label, pz.yaxis.axis_label = "Re (1/s)", "Im (rad/s)"
        # magnitudes in dB: a linear y axis (a log one would span the bounds' 30 decades),
        # scaled to the loop's own curves, not to the weights'
        bode = figure(title="|S|, |T|, |u/r|, |L| (dB) and the bounds of (3.28), (3.30)",
                      x_axis_type="log", width=620, height=320, name="bode",
                      y_range=DataRange1d(only_visible=True))
        loop_lines = []
        for key, color, label, dash in (("S", "#1f77b4", "|S|", "solid"),
                                        ("T", "#ff7f0e", "|T|", "solid"),
                                        ("U", "#9467bd", "|u/r|", "solid"),
                                        ("L", "#2ca02c", "|L|", "solid"),
                                        ("Ws", "#7f7f7f", "|W_s| (|L| above, 3.30)", "dashed"),
                                        ("Sb", "#d62728", "1/|W_s| (|S| below, 3.28)", "dashed"),
                                        ("bS", "#1f77b4", "|S| baseline", "dotted"),
                                        ("bL", "#2ca02c", "|L| baseline", "dotted")):
            gl = bode.line("w", key, source=self.src_bf if key[0] == "b" else self.src_f,
                           color=color, line_dash=dash, line_width=2, legend_label=label)
            if key in ("S", "T", "U", "L", "bS", "bL"):
                loop_lines.append(gl)
            if key[0] == "b":
                base_lines.append(gl)
        bode.y_range.renderers = loop_lines
        bode.xaxis.axis_label = "ω (rad/s)"
        bode.legend.click_policy = "hide"
        bode.legend.label_text_font_size = "8pt"
        resp = figure(title="Reference response y (linear loop)", width=420, height=260,
                      name="resp")
        resp.line("t", "r", source=self.src_t, color="#7f7f7f", line_dash="dashed",
                  legend_label="r")
        resp.line("t", "y", source=self.src_t, color="#1f77b4", line_width=2, legend_label="2DOF")
        base_lines.append(resp.line("t", "by", source=self.src_bt, color="#ff7f0e",
                                    line_dash="dotted", line_width=2, legend_label="baseline"))
        effort = figure(title="Control effort u for the reference", width=420, height=260,
                        x_range=resp.x_range, name="effort")
        effort.line("t", "u", source=self.src_t, color="#1f77b4", line_width=2)
        effort.line("t", "bu", source=self.src_bt, color="#ff7f0e", line_dash="dotted",
                    line_width=2)
        dist = figure(title="Output y for an input-disturbance step", width=420, height=260,
                      name="dist_fig")
        dist.line("t", "yd", source=self.src_t, color="#1f77b4", line_width=2, legend_label="y")
        base_lines.append(dist.line("t", "byd", source=self.src_bt, color="#ff7f0e",
                                    line_dash="dotted", line_width=2, legend_label="y baseline"))
        for f in (resp, effort, dist):
            f.xaxis.axis_label = "t (s)"
        self._base_items = [it for f in (bode, resp, dist) for it in f.legend.items
                            if any(r in base_lines for r in it.renderers)]
        for it in self._base_items:
            it.visible = False
        self.sim_err = figure(title="Nonlinear simulation: tracking error per joint (rad or m)",
                              width=620, height=260, name="sim_err")
        self.sim_tau = figure(title="Nonlinear simulation: torque per joint (N m or N)",
                              width=620, height=260, x_range=self.sim_err.x_range,
                              name="sim_tau")
        self._sim_lines = [f.line([], []) for f in (self.sim_err, self.sim_tau)]

        for key in ("source", "joint", "reference", "poles", "a_bar", "baseline"):
            w[key].on_change("value", self._on_any)
        w["urdf"].on_change("value", self._on_robot)
        for key in ("num", "den", "w0", "delta_r", "observer", "dist"):
            w[key].on_change("value", self._on_any)
        w["log_rho"].on_change("value", partial(self._on_slider, "rho"))
        w["log_sigma"].on_change("value", partial(self._on_slider, "sigma"))
        w["rho"].on_change("value", partial(self._on_text, "rho"))
        w["sigma"].on_change("value", partial(self._on_text, "sigma"))
        w["robot"].on_change("value", self._on_robot)
        w["save"].on_click(self.save)
        w["load"].on_click(self.load)
        w["simulate"].on_click(self.simulate)

        plant_box = column(w["source"], w["num"], w["den"], w["robot"], w["urdf"], w["joint"],
                           self.plant_label, w["reference"], w["w0"], w["poles"],
                           w["delta_r"], w["a_bar"], width=300)
        knobs = column(w["log_rho"], w["rho"], w["log_sigma"], w["sigma"], w["observer"],
                       w["dist"], w["baseline"], width=300)
        files = column(w["save_path"], w["digital"], w["T"], w["method"], w["save"],
                       self.save_msg, w["load_path"], w["load"], width=300)
        sim = column(w["scenario"], w["simulate"], self.sim_msg, width=300)
        # three roots placed by TEMPLATE: a change of the readout's text lays out its own
        # root again, not the plots (in a Chrome trace, ~20 ms of the browser's update
        # was that layout, measuring every plot's tick labels)
        controls = column(
            Div(text="<h2>twodof tune — robust LQR 2DOF design (Wolovich's procedure, "
                     "ch. 3)</h2>"),
            row(plant_box, knobs), name="tune_controls")
        plots = column(row(pz, bode), row(resp, effort, dist),
                       row(column(files), sim, column(self.sim_err, self.sim_tau),
                           self.sim_anim),
                       name="tune_plots")
        for root in (controls, column(self.error, self.readout, name="tune_readout"), plots):
            doc.add_root(root)
        doc.template = TEMPLATE
        doc.title = "twodof tune"
        # every change the browser sends arrives as a patch of this document: one Bokeh
        # refuses (a value of the wrong type, a model it does not hold) is a message on the
        # page, not an exception in Bokeh's message handler (a traceback in the log)
        apply = doc.apply_json_patch

        def from_browser(patch, setter=None):
            try:
                apply(patch, setter=setter)
            except Exception as e:   # noqa: BLE001 - anything the browser sent that Bokeh refused
                text = str(e).splitlines()[0] if str(e).strip() else type(e).__name__
                log.warning("design page: refused a change from the browser: %s", text[:300])
                self._show_error(f"<b>Refused a value from the browser:</b> "
                                 f"{html.escape(text[:300])}.{self._kept()}")
        doc.apply_json_patch = from_browser
        self._on_robot(None, None, None)
        self.update()

    # ------------------------------------------------------------------ reading the browser

    def _title(self, key) -> str:
        return getattr(self.w[key], "title", None) or key

    def _offer(self, key, options, value):
        """Offer `options` in the Select `key` (and show `value`), and remember them."""
        self._offered[key] = tuple(options)
        self.w[key].options = list(options)
        self.w[key].value = value

    def _choice(self, key) -> str:
        """The value of a choice widget, if it is one the page offered: the browser can send
        any value (a Select's is Bokeh's AnyRef: a path, a number, a list), and change the
        options it shows as well."""
        v = self.w[key].value
        if not (isinstance(v, str) and v in self._offered[key]):
            raise M.TuneInputError(f"{self._title(key)}: {repr(v)[:80]} is not one of the "
                                   "choices this page offered")
        return v

    def _active(self, key) -> list:
        """The checked boxes of a CheckboxGroup, if they are boxes the page offered."""
        act = list(self.w[key].active)
        bad = [i for i in act if i not in self._offered[key]]
        if bad:
            raise M.TuneInputError(f"{self._title(key)}: box {bad[0]!r} is not one this page "
                                   "offered")
        return act

    def _text(self, key) -> str:
        """A text field's value: at most MAX_TEXT characters and no NUL character."""
        t = self.w[key].value
        if len(t) > MAX_TEXT:
            raise M.TuneInputError(f"{self._title(key)}: {len(t)} characters, more than the "
                                   f"{MAX_TEXT} a field takes")
        if "\x00" in t:
            raise M.TuneInputError(f"{self._title(key)}: cannot hold a NUL character")
        return t

    # ------------------------------------------------------------------ events

    @_guarded
    def _on_any(self, attr, old, new):
        self.request()

    def _robot_name(self) -> str:
        r = self._choice("robot")
        if r != URDF_CHOICE:
            return r
        t = self._text("urdf").strip()
        if not t:
            return ""
        if not t.lower().endswith((".urdf", ".toml")):
            raise M.TuneInputError(f"URDF file {t!r}: its name must end in .urdf (or .toml: "
                                   "a robot file)")
        return str(self._target(t))

    @_guarded
    def _on_robot(self, attr, old, new):
        """Offer the scenarios and the joints of the robot chosen. A choice the page did not
        offer changes neither, a URDF that cannot be read leaves the joints as they are
        (the evaluation that follows says why)."""
        try:
            robot = self._choice("robot")
        except TwoDOFError:
            robot = None
        if robot is not None:
            opts = list(_scenarios_for(robot)) if robot != URDF_CHOICE else []
            self._offer("scenario", opts or [NO_SCENARIO], (opts or [NO_SCENARIO])[0])
            try:
                name = self._robot_name()
                n = M.robot_joints(name) if name else None
            except (TwoDOFError, OSError):
                n = None
            if n is not None:
                joints = [str(i + 1) for i in range(n)]
                value = self.w["joint"].value
                self._offer("joint", joints, value if value in joints else "1")
        if attr is not None:
            self.request()

    @_guarded
    def _on_slider(self, which, attr, old, new):
        if self._syncing:
            return
        # a slider's value from the browser can be any number, not only one of its range
        if not (isinstance(new, (int, float)) and math.isfinite(new) and abs(new) <= 300):
            self._show_error(f"<b>Cannot design:</b> {html.escape(self._title('log_' + which))} "
                             f"= {html.escape(repr(new)[:40])} is not a value the slider "
                             f"gives (log10 of a number, within ±300).{self._kept()}")
            return
        self._syncing = True
        try:
            self.w[which].value = f"{10.0 ** new:.6g}"
        finally:
            self._syncing = False
        self.request()

    @_guarded
    def _on_text(self, which, attr, old, new):
        if self._syncing:
            return
        try:
            v = float(new) if len(new) <= MAX_TEXT else None
        except ValueError:
            v = None
        if v is not None and v > 0 and math.isfinite(v):
            sl = self.w["log_" + which]
            lv = math.log10(v)
            self._syncing = True
            try:
                sl.start, sl.end = min(sl.start, math.floor(lv)), max(sl.end, math.ceil(lv))
                sl.value = lv
            finally:
                self._syncing = False
        self.request()

    def request(self):
        """Evaluate on the next tick, once for any number of changes before it."""
        if not self._pending:
            self._pending = True
            self.doc.add_next_tick_callback(self.update)

    # ------------------------------------------------------------------ reading the page

    def _weight(self, which) -> float:
        t = self._text(which).strip()
        try:
            v = float(t)
        except ValueError:
            raise M.TuneInputError(f"{which} = {t[:40]!r} is not a number") from None
        return v        # lqr_2dof names rho <= 0, nan, inf itself

    def plant(self) -> tuple:
        if self._choice("source") == "robot joint":
            name = self._robot_name()
            if not name:
                raise M.TuneInputError("give the URDF file's name")
            num, den, label = M.robot_plant(name, int(self._choice("joint")) - 1)
            return num, den, label.replace(str(self.workdir) + "/", "")
        num = M.parse_polynomial(self._text("num"), "c(s)")
        den = M.parse_polynomial(self._text("den"), "a(s)")
        return num, den, ""

    def inputs(self) -> M.Inputs:
        # every choice is checked, the ones this plant does not use too: a value the page did
        # not offer is a message until it is put right, whatever the plant
        for key in ("source", "robot", "joint", "reference", "poles", "a_bar", "baseline"):
            self._choice(key)
        num, den, label = self.plant()
        self._label = label
        ref = self._choice("reference")
        w0 = M.parse_one(self._text("w0"), "ω0") if ref == "sine" else None
        poles = self._choice("poles")
        dr = M.parse_polynomial(self._text("delta_r"), "δ_r") if poles == "separate" \
            else None
        obs = M.parse_roots(self._text("observer"), "observer roots") or None
        dist = M.parse_numbers(self._text("dist"), "disturbance", allow_empty=True)
        if len(dist) > 1:
            raise M.TuneInputError("disturbance: give one number (N m), or none")
        return M.Inputs(num=num, den=den, rho=self._weight("rho"), sigma=self._weight("sigma"),
                        reference=ref, w0=w0, poles=poles, delta_r=dr,
                        a_bar=self._choice("a_bar"), observer_roots=obs,
                        disturbance=float(dist[0]) if dist else 0.0,
                        baseline=self._choice("baseline"))

    # ------------------------------------------------------------------ drawing

    def _kept(self) -> str:
        return " The last good design stays shown." if self.view is not None else ""

    def _show_error(self, text_html):
        """A failed evaluation (or a value the page refused): its message above the
        readout; the last good design stays drawn, and Save saves nothing until a good one."""
        self._failed = True
        # the message's last line just above the readout's first (the Div's height is fixed)
        # (a longer one scrolls: margin-top auto, not justify-content, keeps its top in reach)
        self.error.text = ("<div style='height: 71px; display: flex; flex-direction: column; "
                           "overflow-y: auto'><span id='error_text' style='margin-top: auto'>"
                           f"{text_html}</span></div>")
        self.readout.text = (f"<div>evaluation <span id='evaluation'>{self.count}</span> "
                             f"failed</div>{self._readout_html}")

    def _sim_ready(self):
        """Simulate only for a robot joint (it runs a shipped scenario of that robot), and
        one run at a time; the reason is shown under the button."""
        joint = self.w["source"].value == "robot joint"
        self.w["simulate"].disabled = not joint or self._sim_thread is not None
        if not joint:
            self.sim_msg.text = f"<span id='sim_why'>{SIM_NEEDS_JOINT}</span>"
        elif "id='sim_why'" in self.sim_msg.text:
            self.sim_msg.text = ""

    @_guarded
    def update(self):
        self._pending = False
        self.count += 1
        self._sim_ready()
        t0 = time.perf_counter()
        try:
            view = M.evaluate(self.inputs())
        except Exception as e:     # noqa: BLE001 - the page must stay up whatever failed
            known = isinstance(e, (TwoDOFError, ArithmeticError, np.linalg.LinAlgError))
            what = "Cannot design:" if known else f"Internal error ({type(e).__name__}, " \
                "a check twodof lacks; please report it):"
            if not known:
                log.warning("design page: %s in an evaluation: %s", type(e).__name__, e)
            self._show_error(f"<b>{what}</b> {html.escape(str(e)[:600])}.{self._kept()}")
            return
        self.view = view
        self._failed = False
        # one patch message for the whole redraw, not one per changed property
        self.doc.hold("combine")
        try:
            self.plant_label.text = f"<span id='plant_label'>{html.escape(self._label)}</span>"
            self.draw(view)
            self.error.text = ""
            self.last_update_ms = (time.perf_counter() - t0) * 1e3
            self.readout.text = (f"<div>evaluation <span id='evaluation'>{self.count}</span>: "
                                 f"<span id='update_ms'>{self.last_update_ms:.0f}</span> ms "
                                 "(design, analysis, responses, drawing; server side)</div>"
                                 + (f"<div id='time_note'>{html.escape(view.time['note'])}"
                                    "</div>" if view.time.get("note") else "")
                                 + self._readout_html)
        finally:
            self.doc.unhold()

    def draw(self, v: M.View):
        ctrl, lp, mg = v.ctrl, v.loop, v.margins
        cl, ob = np.asarray(ctrl.closed_loop_poles), np.asarray(ctrl.observer_poles)
        z = poly.roots(lp.c) if lp.c.size > 1 else np.zeros(0, complex)
        self.src_cl.data = dict(x=cl.real, y=cl.imag)
        self.src_obs.data = dict(x=ob.real, y=ob.imag)
        self.src_zero.data = dict(x=z.real, y=z.imag)
        f = v.freq
        nanw = np.full_like(f["omega"], np.nan)
        self.src_f.data = dict(w=f["omega"], S=_db(f["S"]), T=_db(f["T"]), U=_db(f["U"]),
                               L=_db(f["L"]), Ws=_db(f.get("W_s", nanw)),
                               Sb=_db(f.get("S_bound", nanw)))
        t = v.time
        self.src_t.data = dict(t=t["t"], r=t["r"], y=_finite(t["y"]), u=_finite(t["u"]),
                               yd=_finite(t["yd"]))
        b = v.baseline or {}
        bf, bt = b.get("freq"), b.get("time")
        if bf is not None and bt is not None:
            self.src_bf.data = dict(w=bf["omega"], bS=_db(bf["S"]), bL=_db(bf["L"]))
            self.src_bt.data = dict(t=bt["t"], by=_finite(bt["y"]), bu=_finite(bt["u"]),
                                    byd=_finite(bt["yd"]))
            self._baseline_shown = True
        elif self._baseline_shown:
            self.src_bf.data = dict(w=[], bS=[], bL=[])
            self.src_bt.data = dict(t=[], by=[], bu=[], byd=[])
            self._baseline_shown = False
        for it in self._base_items:          # no legend entry for a curve not drawn
            it.visible = self._baseline_shown
        rows = [("‖S‖∞ (3.17)", "S_inf", repr(float(mg.S_inf)), f"at ω = {_fmt(mg.w_S)} rad/s"),
                ("gain margin", "gm", _fmt(mg.gm), f"≥ {_fmt(mg.gm_bound)} by (3.18)"),
                ("lower gain margin", "gm_lower", _fmt(mg.gm_lower),
                 f"≤ {_fmt(mg.gm_lower_bound)} by (3.18)"),
                ("phase margin (deg)", "pm", _fmt(mg.pm), f"≥ {_fmt(mg.pm_bound)} by (3.18)"),
                ("bandwidth (rad/s)", "bandwidth", _fmt(v.bandwidth), "|T| = |T(0)|/√2"),
                ("peak |u| for the reference", "peak_u", _fmt(float(np.nanmax(np.abs(t["u"]))))
                 if np.isfinite(t["u"]).any() else "—", "linear loop"),
                ("peak |y| for the disturbance", "peak_yd",
                 _fmt(float(np.nanmax(np.abs(t["yd"])))), "y/d_in = c k/δ")]
        if b.get("margins") is not None:
            bm = b["margins"]
            rows.append((f"baseline {type(b['ctrl']).__name__} ‖S‖∞, pm", "baseline",
                         f"{_fmt(bm.S_inf)}, {_fmt(bm.pm)}°", html.escape(repr(b["ctrl"]))[:80]))
        elif b:
            rows.append(("baseline", "baseline", html.escape(b.get("note", "")), ""))
        body = "".join(f"<tr><td>{a}</td><td id='{k}'><b>{val}</b></td><td>{note}</td></tr>"
                       for a, k, val, note in rows)
        numbers = (f"<table>{body}<tr><td>closed-loop poles δ̄F</td>"
                   f"<td colspan=2 id='poles'>{_roots_text(cl)}</td></tr>"
                   f"<tr><td>observer poles q̂</td><td colspan=2 id='observer_poles'>"
                   f"{_roots_text(ob)}</td></tr></table>")
        coef = "".join(f"<tr><td>{n}(s)</td><td id='coef-{n}'>"
                       f"{', '.join(repr(float(x)) for x in getattr(ctrl, n))}</td></tr>"
                       for n in ("h", "q", "k"))
        self._readout_html = numbers + ("<table><tr><td colspan=2>controller, highest power "
                                        f"first (u = (q r − h y)/k)</td></tr>{coef}</table>")

    # ------------------------------------------------------------------ files

    def _target(self, text: str) -> Path:
        """The path of a file inside the working folder the server was started in: the page
        reads and writes nowhere else (anyone who can reach the port can press Save). The
        name must name a file: not empty, not the folder itself or another folder ('.',
        '..', 'sub/', an existing directory), not leaving the folder once resolved (an
        absolute path, '..', a symbolic link pointing out), no NUL character."""
        t = text.strip()
        if not t:
            raise M.TuneInputError("give a file name")
        if "\x00" in t or len(t) > MAX_TEXT:
            raise M.TuneInputError("a file name cannot hold a NUL character or be that long")
        if t.endswith("/") or t.rsplit("/", 1)[-1] in (".", ".."):
            raise M.TuneInputError(f"{t}: names a folder, not a file")
        p = self.workdir / t
        try:
            real = p.resolve()
        except (OSError, RuntimeError) as e:
            raise M.TuneInputError(f"{t}: {e}") from None
        if self.workdir not in real.parents:
            raise M.TuneInputError(f"{t}: outside the working folder {self.workdir}")
        if real.is_dir():
            raise M.TuneInputError(f"{t}: names a folder, not a file")
        # the path as named (not resolved): the writer refuses a symbolic link there
        return p

    @_guarded
    def save(self):
        from ..ctrlfile import save_controller
        from ..control.digitize import discretize
        if self.view is None or self._failed:
            self._save_text("not saved: the page shows an error, so its inputs are not the "
                            "design drawn; fix them first", bad=True)
            return
        done = []
        try:
            name = self._text("save_path").strip()
            path = self._target(name)
            ctrl = self.view.ctrl
            dc = dpath = None
            if 0 in self._active("digital"):
                T = M.parse_one(self._text("T"), "T")
                dc = discretize(ctrl, T, self._choice("method"))
                # the digital file's name from the name given, through the same check
                stem = PurePosixPath(name)
                dpath = self._target(str(stem.with_name(stem.stem + "-digital" + stem.suffix)))
            done.append(save_controller(ctrl, path, user_path=True))
            if dc is not None:
                done.append(save_controller(dc, dpath, user_path=True))
        except (TwoDOFError, OSError, ArithmeticError) as e:
            wrote = (" (written: " + ", ".join(str(p) for p in done) + ")") if done else ""
            self._save_text(f"not saved: {e}{wrote}", bad=True)
            return
        names = " and ".join(f"<code>{html.escape(str(p))}</code>" for p in done)
        self.save_msg.text = f"<span id='saved'>saved {names}</span>"

    def _save_text(self, text, bad=False):
        style = " style='color:#b00020'" if bad else ""
        self.save_msg.text = f"<span id='file_msg'{style}>{html.escape(text[:600])}</span>"

    @_guarded
    def load(self):
        from ..ctrlfile import load_controller
        try:
            ctrl = load_controller(self._target(self._text("load_path")))
        except (TwoDOFError, OSError) as e:
            self._save_text(f"not loaded: {e}", bad=True)
            return
        data = getattr(ctrl, "data", None)
        if data is not None and getattr(data, "rho", None) is not None and \
                getattr(ctrl, "num", None) is not None:
            self._show_design(ctrl, data)
            return
        text = ", ".join(f"{n}: [{', '.join(f'{x:.6g}' for x in getattr(ctrl, n))}]"
                         for n in ("h", "q", "k"))
        self._save_text(f"loaded {type(ctrl).__name__} {getattr(ctrl, 'name', '')}: {text} "
                        "(not an LQR design: shown, not redesigned)")

    def _show_design(self, ctrl, data):
        """Put an LQR design's plant and every design choice on the page, design it again
        and say whether the page now shows the file's controller."""
        w = self.w
        fmt = lambda p: " ".join(repr(float(x)) for x in p)  # noqa: E731
        self._syncing = True
        try:
            w["source"].value = "transfer function"
            w["num"].value, w["den"].value = fmt(ctrl.num), fmt(ctrl.den)
            for which, v in (("rho", data.rho), ("sigma", data.sigma)):
                if v is None:
                    continue
                w[which].value = repr(float(v))
                sl, lv = w["log_" + which], math.log10(v)
                sl.start, sl.end = min(sl.start, math.floor(lv)), max(sl.end, math.ceil(lv))
                sl.value = lv
            if data.reference in ("step", "ramp", "sine"):
                w["reference"].value = data.reference
            if data.w0 is not None:
                w["w0"].value = repr(float(data.w0))
            w["poles"].value = data.poles if data.poles in ("extended", "separate") \
                else "extended"
            if data.delta_r is not None:
                w["delta_r"].value = fmt(data.delta_r)
            w["a_bar"].value = data.a_bar_method
            # a design with given observer roots records no sigma: the roots are the file's
            w["observer"].value = "" if data.sigma is not None else \
                _roots_text(ctrl.observer_poles).replace(", ", " ")
        finally:
            self._syncing = False
        self._pending = False
        self.update()
        v = self.view
        same = v is not None and not self._failed and all(
            np.allclose(getattr(v.ctrl, n), getattr(ctrl, n), rtol=1e-9, atol=0)
            for n in ("h", "q", "k"))
        self._save_text("loaded the design: the page shows it, designed again from its "
                        "plant and choices" if same else
                        "loaded the file, but the page's design differs from it (see the "
                        "message above)", bad=not same)

    # ------------------------------------------------------------------ simulation

    @_guarded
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
        from ..sim import scenario as S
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
            from ..viz.embed import frame_inline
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

    @_guarded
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


BUSY = ("twodof tune is busy: it serves {limit} pages at a time, and that many are open. "
        "Close a tab of this page (a closed one is let go within about ten seconds) and "
        "reload.")


class Sessions:
    """The pages alive on one server, bounded: each holds a design, its plots and a thread,
    and its build runs on the server's one loop (a burst of clients would stall every page
    already served). The server answers a page request past the bound with "busy" (HTTP
    503, :mod:`.server`); a session made another way (a WebSocket with an old token) gets
    the busy text as its page."""

    def __init__(self, limit: int):
        self.limit, self.live = int(limit), 0

    @property
    def full(self) -> bool:
        return self.live >= self.limit


def build(doc, workdir: Path, sessions: Sessions | None = None):
    """Bokeh application entry: one :class:`Page` per browser session (within the bound
    of `sessions`; past it, a page that says busy)."""
    if sessions is not None and sessions.full:
        from bokeh.models import Div
        doc.add_root(Div(text=f"<p id='busy'>{html.escape(BUSY.format(limit=sessions.limit))}"
                              "</p>", width=600))
        doc.title = "twodof tune: busy"
        return None
    page = Page(doc, workdir)
    if sessions is not None:
        sessions.live += 1

        def gone(ctx):
            sessions.live -= 1
        doc.on_session_destroyed(gone)
    return page

