"""The design page of ``twodof tune``: Bokeh widgets and plots over :mod:`.model`.

Every control calls :meth:`Page.request`, which coalesces a burst of changes (a
dragged slider) into one evaluation on the next tick of the server's loop; an
evaluation that fails shows its message and leaves the last good design drawn.

Every value the browser sends is untrusted (:mod:`.browser` reads it: a choice only if
the page offered it, text only up to a length, a file name only inside the working
folder); whatever else goes wrong in a callback is a message on the page, never an
exception in the server's loop. The widgets and plots are built by :mod:`twodof.tune.layout`, the
numbers shown by :mod:`.readout`, Save and Load are :mod:`.files`, Simulate
:mod:`.simulation`.
"""

from __future__ import annotations

import html
import math
import time
from functools import partial
from pathlib import Path

import numpy as np

from .. import poly
from ..errors import TwoDOFError
from . import model as M
from .browser import MAX_TEXT, URDF_CHOICE, guarded, log
from .files import Files
from .readout import readout_html
from .simulation import NO_SCENARIO, Simulation, scenarios_for


def _finite(x):
    x = np.asarray(x, float).copy()
    x[~np.isfinite(x)] = np.nan
    return x


def _db(x):
    with np.errstate(divide="ignore", invalid="ignore"):
        return _finite(20.0 * np.log10(np.asarray(x, float)))


class Page(Files, Simulation):
    """One browser session's page (Bokeh builds one per connection).

    Building it builds the widgets and plots, connects their callbacks, lays them out in
    `doc` and draws the first design.

    Parameters
    ----------
    doc : bokeh.document.Document
        The session's document.
    workdir : path-like
        The working folder: Save, Load and a URDF file name are read inside it only
        (resolved here).
    """

    def __init__(self, doc, workdir: Path):
        from bokeh.models import ColumnDataSource

        from . import layout as L        # Bokeh, the tune extra: loaded when a page is built

        self.doc, self.workdir = doc, Path(workdir).resolve()
        self.view = None
        self._failed = False         # the page shows a failed evaluation (not the Div's text:
        self._pending = False        # the browser can set that)
        self._syncing = False
        self._sim_thread = None      # the simulation running, if any (one at a time)
        self.last_update_ms = math.nan
        self.count = 0               # evaluations so far, shown (tests wait on it)
        self._label = ""
        w = self.w = L.controls()
        #: what the server offered each choice widget (the browser can change a widget's
        #: options as well)
        self._offered = L.offered(w)
        (self.error, self.plant_label, self.readout, self.save_msg, self.sim_msg,
         self.sim_anim) = L.messages()
        self._readout_html = ""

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

        pz = L.pole_zero(self.src_cl, self.src_obs, self.src_zero)
        bode, base_lines = L.bode(self.src_f, self.src_bf)
        resp, effort, dist, more = L.responses(self.src_t, self.src_bt)
        self._base_items = L.baseline_items((bode, resp, dist), base_lines + more)
        self.sim_err, self.sim_tau = L.simulation()
        self._sim_lines = [f.line([], []) for f in (self.sim_err, self.sim_tau)]

        self._connect()
        L.arrange(doc, w, plant_label=self.plant_label, save_msg=self.save_msg,
                  sim_msg=self.sim_msg, error=self.error, readout=self.readout,
                  sim_anim=self.sim_anim, design=(pz, bode, resp, effort, dist),
                  simulated=(self.sim_err, self.sim_tau))
        self._guard_patches(doc)
        self._on_robot(None, None, None)
        self.update()

    def _connect(self):
        """Every widget's callback: a change asks for an evaluation, the robot offers its
        joints and scenarios, a slider and its text field follow each other, the buttons
        save, load and simulate."""
        w = self.w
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

    def _guard_patches(self, doc):
        """Every change the browser sends arrives as a patch of this document: one Bokeh
        refuses (a value of the wrong type, a model it does not hold) is a message on the
        page, not an exception in Bokeh's message handler (a traceback in the log)."""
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

    # ------------------------------------------------------------------ events

    @guarded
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

    @guarded
    def _on_robot(self, attr, old, new):
        """Offer the scenarios and the joints of the robot chosen. A choice the page did not
        offer changes neither, a URDF that cannot be read leaves the joints as they are
        (the evaluation that follows says why)."""
        try:
            robot = self._choice("robot")
        except TwoDOFError:
            robot = None
        if robot is not None:
            opts = list(scenarios_for(robot)) if robot != URDF_CHOICE else []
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

    @guarded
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

    @guarded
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
        """The plant the page shows: typed c(s), a(s), or a robot joint's model (2.8).

        Returns
        -------
        num, den : tuple of float
            c(s), a(s), highest power first.
        label : str
            The robot joint's model as text (the working folder's path left out), or ""
            for a typed plant.

        Raises
        ------
        TuneInputError
            A choice the page did not offer, a field that cannot be read, no URDF file
            named, or as :func:`twodof.tune.model.robot_plant`.
        RobotError
            A robot or URDF file the loader refuses.
        """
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
        """What the page's controls set, read and checked (:mod:`.browser`).

        Every choice widget is checked, the ones this plant does not use too; ω0 is read
        only for a sine, δ_r only for the separate variant.

        Returns
        -------
        Inputs

        Raises
        ------
        TuneInputError
            A choice the page did not offer, a field that cannot be read (ρ, σ not a
            number, more than one disturbance), or as :meth:`plant`.
        RobotError
            As :meth:`plant`.
        """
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

    @guarded
    def update(self):
        """Evaluate the page's inputs and draw the design; a failure is its message.

        A failed evaluation shows its message above the readout and leaves the last good
        design drawn (and Save saves nothing until a good one); the readout shows the
        evaluation's number and its time, ms, server side.
        """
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
        """Put a design's poles, frequency and time responses, the baseline's curves and
        the readout on the page's data sources.

        Parameters
        ----------
        v : View
            The design (:func:`twodof.tune.model.evaluate`); magnitudes are drawn in dB,
            non-finite values as gaps.
        """
        ctrl, lp = v.ctrl, v.loop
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
        self._readout_html = readout_html(v)


BUSY = ("twodof tune is busy: it serves {limit} pages at a time, and that many are open. "
        "Close a tab of this page (a closed one is let go within about ten seconds) and "
        "reload.")


class Sessions:
    """The pages alive on one server, bounded: each holds a design, its plots and a thread,
    and its build runs on the server's one loop (a burst of clients would stall every page
    already served). The server answers a page request past the bound with "busy" (HTTP
    503, :mod:`.server`); a session made another way (a WebSocket with an old token) gets
    the busy text as its page.

    Parameters
    ----------
    limit : int
        The most pages alive at a time.

    Attributes
    ----------
    live : int
        The pages alive now (counted by :func:`build`).
    """

    def __init__(self, limit: int):
        self.limit, self.live = int(limit), 0

    @property
    def full(self) -> bool:
        """As many pages are alive as the limit allows."""
        return self.live >= self.limit


def build(doc, workdir: Path, sessions: Sessions | None = None):
    """Bokeh application entry: one :class:`Page` per browser session (within the bound
    of `sessions`; past it, a page that says busy).

    Parameters
    ----------
    doc : bokeh.document.Document
        The new session's document.
    workdir : path-like
        The working folder of the page (:class:`Page`).
    sessions : Sessions, optional
        The bound on live pages; a page built counts in it until its session is
        destroyed. None: no bound.

    Returns
    -------
    Page or None
        The page; None when `sessions` is full (the document then holds the busy text).
    """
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

