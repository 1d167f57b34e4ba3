"""The design page's widgets, plots and their layout (Bokeh models, built once per page).

Each widget is named and classed by its key (``tune-<key>``): the tests and the browser
find it so. This is the page's one module that imports Bokeh (the ``tune`` extra) as it
loads: :class:`twodof.tune.page.Page` imports it when it builds a page.
"""

from __future__ import annotations

from bokeh.layouts import column, row
from bokeh.models import (Button, CheckboxGroup, DataRange1d, Div, Select, Slider,
                          TextInput)
from bokeh.plotting import figure

from .browser import DIGITAL_METHODS, RIGID, URDF_CHOICE

#: the page's roots: the controls and the readout (the message of a bad input right above
#: it) side by side, the plots below
TEMPLATE = """{% block contents %}
<div style="display: flex; align-items: flex-start">
{{ embed(roots.tune_controls) }}
<div>{{ embed(roots.tune_readout) }}</div>
</div>
{{ embed(roots.tune_plots) }}
{% endblock %}"""


def controls() -> dict:
    """The page's input widgets by key: the plant, the design choices (ρ (3.44), σ (3.51),
    δ_r (3.56), ā), the baseline, the controller files and the simulation."""
    w = {}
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
    return w


def offered(w: dict) -> dict:
    """What the server offers each choice widget of `w` at first: a value from the browser
    is read only if it is one of these (the browser can change a widget's options as
    well).

    Parameters
    ----------
    w : dict
        The widgets of :func:`controls`, by key.

    Returns
    -------
    dict
        Key -> tuple of the options of each Select, and ``"digital"`` -> the indices of
        its checkboxes.
    """
    out = {key: tuple(w[key].options) for key in w if isinstance(w[key], Select)}
    out["digital"] = tuple(range(len(w["digital"].labels)))
    return out


def messages() -> tuple:
    """The page's texts, (error, plant_label, readout, save_msg, sim_msg, sim_anim), of
    fixed sizes, so that the page does not jump as their text changes."""
    # the message of a bad input sits right above the readout, where the user looks after
    # a change
    error = Div(text="", name="error", styles={"color": "#b00020"}, width=600, height=75)
    plant_label = Div(text="", name="plant_label", width=300, height=40)
    # one Div for the status line, the numbers and the coefficients: each changed Div
    # costs the browser a re-render (~14 ms each in a Chrome trace of this page)
    readout = Div(text="", name="readout", width=600, height=470)
    save_msg = Div(text="", name="save_msg", width=300, height=80)
    sim_msg = Div(text="", name="sim_msg", width=300, height=160)
    sim_anim = Div(text="", name="sim_anim", width=620, height=560,    # 3D, twodof.viz
                   disable_math=True)        # the page text has $ signs
    return error, plant_label, readout, save_msg, sim_msg, sim_anim


def pole_zero(cl, obs, zero):
    """The s-plane: closed-loop poles δ̄F (×, source `cl`), observer poles q̂ (○, `obs`) and
    the plant's zeros c (□, `zero`).

    Parameters
    ----------
    cl, obs, zero : bokeh.models.ColumnDataSource
        Columns ``x`` (real part, 1/s) and ``y`` (imaginary part, rad/s) of the
        closed-loop poles, the observer poles and the plant's zeros.

    Returns
    -------
    bokeh.plotting.figure
    """
    pz = figure(title="Closed-loop poles (×), observer poles (○), plant zeros (□)",
                width=420, height=320, name="pz")
    pz.scatter("x", "y", source=cl, marker="x", size=11, line_width=2,
               color="#1f77b4", legend_label="δ̄F")
    pz.scatter("x", "y", source=obs, marker="circle", size=9, fill_alpha=0,
               line_width=2, color="#d62728", legend_label="q̂")
    pz.scatter("x", "y", source=zero, marker="square", size=8, fill_alpha=0,
               color="#2ca02c", legend_label="c")
    pz.xaxis.axis_label, pz.yaxis.axis_label = "Re (1/s)", "Im (rad/s)"
    return pz


def bode(freq, base):
    """|S|, |T|, |u/r|, |L| in dB (source `freq`) with the bounds of (3.28) and (3.30),
    and the baseline's |S|, |L| (source `base`): (figure, the baseline's lines).

    Parameters
    ----------
    freq : bokeh.models.ColumnDataSource
        Columns ``w`` (rad/s) and, in dB, ``S``, ``T``, ``U``, ``L``, ``Ws`` (|W_s|) and
        ``Sb`` (1/|W_s|).
    base : bokeh.models.ColumnDataSource
        Columns ``w`` (rad/s) and the baseline's ``bS``, ``bL`` in dB.

    Returns
    -------
    fig : bokeh.plotting.figure
        Log ω axis; the y range follows the loop's own curves, not the weights'.
    base_lines : list
        The baseline's two line renderers.
    """
    # magnitudes in dB: a linear y axis (a log one would span the bounds' 30 decades),
    # scaled to the loop's own curves, not to the weights'
    fig = figure(title="|S|, |T|, |u/r|, |L| (dB) and the bounds of (3.28), (3.30)",
                 x_axis_type="log", width=620, height=320, name="bode",
                 y_range=DataRange1d(only_visible=True))
    loop_lines, base_lines = [], []
    for key, color, label, dash in (("S", "#1f77b4", "|S|", "solid"),
                                    ("T", "#ff7f0e", "|T|", "solid"),
                                    ("U", "#9467bd", "|u/r|", "solid"),
                                    ("L", "#2ca02c", "|L|", "solid"),
                                    ("Ws", "#7f7f7f", "|W_s| (|L| above, 3.30)", "dashed"),
                                    ("Sb", "#d62728", "1/|W_s| (|S| below, 3.28)", "dashed"),
                                    ("bS", "#1f77b4", "|S| baseline", "dotted"),
                                    ("bL", "#2ca02c", "|L| baseline", "dotted")):
        gl = fig.line("w", key, source=base if key[0] == "b" else freq,
                      color=color, line_dash=dash, line_width=2, legend_label=label)
        if key in ("S", "T", "U", "L", "bS", "bL"):
            loop_lines.append(gl)
        if key[0] == "b":
            base_lines.append(gl)
    fig.y_range.renderers = loop_lines
    fig.xaxis.axis_label = "ω (rad/s)"
    fig.legend.click_policy = "hide"
    fig.legend.label_text_font_size = "8pt"
    return fig, base_lines


def responses(time, base):
    """The linear loop's reference response y, its control effort u and its output for an
    input-disturbance step (source `time`), with the baseline's (source `base`):
    (resp, effort, dist figures, the baseline's lines).

    Parameters
    ----------
    time : bokeh.models.ColumnDataSource
        Columns ``t`` (s), ``r``, ``y``, ``u``, ``yd``.
    base : bokeh.models.ColumnDataSource
        The baseline's columns ``t`` (s), ``by``, ``bu``, ``byd``.

    Returns
    -------
    resp, effort, dist : bokeh.plotting.figure
        The reference response, the control effort (sharing resp's t axis) and the
        disturbance response.
    base_lines : list
        The baseline's line renderers that have a legend entry (of resp and dist).
    """
    base_lines = []
    resp = figure(title="Reference response y (linear loop)", width=420, height=260,
                  name="resp")
    resp.line("t", "r", source=time, color="#7f7f7f", line_dash="dashed",
              legend_label="r")
    resp.line("t", "y", source=time, color="#1f77b4", line_width=2, legend_label="2DOF")
    base_lines.append(resp.line("t", "by", source=base, color="#ff7f0e",
                                line_dash="dotted", line_width=2, legend_label="baseline"))
    effort = figure(title="Control effort u for the reference", width=420, height=260,
                    x_range=resp.x_range, name="effort")
    effort.line("t", "u", source=time, color="#1f77b4", line_width=2)
    effort.line("t", "bu", source=base, color="#ff7f0e", line_dash="dotted",
                line_width=2)
    dist = figure(title="Output y for an input-disturbance step", width=420, height=260,
                  name="dist_fig")
    dist.line("t", "yd", source=time, color="#1f77b4", line_width=2, legend_label="y")
    base_lines.append(dist.line("t", "byd", source=base, color="#ff7f0e",
                                line_dash="dotted", line_width=2, legend_label="y baseline"))
    for f in (resp, effort, dist):
        f.xaxis.axis_label = "t (s)"
    return resp, effort, dist, base_lines


def baseline_items(figures, base_lines) -> list:
    """The legend entries of the baseline's lines in `figures`, hidden: they are shown
    only while a baseline is drawn.

    Parameters
    ----------
    figures : iterable of bokeh.plotting.figure
        Figures with a legend.
    base_lines : list
        The baseline's line renderers.

    Returns
    -------
    list
        The legend items that show one of `base_lines`, each set invisible.
    """
    items = [it for f in figures for it in f.legend.items
             if any(r in base_lines for r in it.renderers)]
    for it in items:
        it.visible = False
    return items


def simulation() -> tuple:
    """The nonlinear simulation's tracking error and torque per joint, on one time axis."""
    sim_err = figure(title="Nonlinear simulation: tracking error per joint (rad or m)",
                     width=620, height=260, name="sim_err")
    sim_tau = figure(title="Nonlinear simulation: torque per joint (N m or N)",
                     width=620, height=260, x_range=sim_err.x_range, name="sim_tau")
    return sim_err, sim_tau


def arrange(doc, w, *, plant_label, save_msg, sim_msg, error, readout, sim_anim,
            design, simulated):
    """Place the widgets `w`, the texts and the plots (`design`: pole-zero, Bode,
    response, effort, disturbance; `simulated`: error and torque) in `doc`'s three roots,
    laid out by TEMPLATE.

    Parameters
    ----------
    doc : bokeh.document.Document
        The session's document; its roots, template and title are set.
    w : dict
        The widgets of :func:`controls`, by key.
    plant_label, save_msg, sim_msg, error, readout, sim_anim : bokeh.models.Div
        The texts of :func:`messages`.
    design : tuple
        The figures (pole-zero, Bode, response, effort, disturbance).
    simulated : tuple
        The simulation's figures (error, torque).
    """
    pz, bode_fig, resp, effort, dist = design
    plant_box = column(w["source"], w["num"], w["den"], w["robot"], w["urdf"], w["joint"],
                       plant_label, w["reference"], w["w0"], w["poles"],
                       w["delta_r"], w["a_bar"], width=300)
    knobs = column(w["log_rho"], w["rho"], w["log_sigma"], w["sigma"], w["observer"],
                   w["dist"], w["baseline"], width=300)
    files = column(w["save_path"], w["digital"], w["T"], w["method"], w["save"],
                   save_msg, w["load_path"], w["load"], width=300)
    sim = column(w["scenario"], w["simulate"], sim_msg, width=300)
    # three roots placed by TEMPLATE: a change of the readout's text lays out its own
    # root again, not the plots (in a Chrome trace, ~20 ms of the browser's update
    # was that layout, measuring every plot's tick labels)
    controls = column(
        Div(text="<h2>twodof tune — robust LQR 2DOF design (Wolovich's procedure, "
                 "ch. 3)</h2>"),
        row(plant_box, knobs), name="tune_controls")
    plots = column(row(pz, bode_fig), row(resp, effort, dist),
                   row(column(files), sim, column(*simulated), sim_anim),
                   name="tune_plots")
    for root in (controls, column(error, readout, name="tune_readout"), plots):
        doc.add_root(root)
    doc.template = TEMPLATE
    doc.title = "twodof tune"
