"""The answer of a sweep: per controller, how many variants are stable and within the
requirements, the worst variant of each metric (re-runnable with `twodof simulate
--params`), and an HTML page with histograms and worst-case-vs-parameter plots.

Read chunk by chunk: memory is that of one chunk plus fixed-size histograms and a
bounded sample of points for the scatter plots, whatever the sweep's size.
"""

from __future__ import annotations

import math
import shlex
from dataclasses import dataclass, field

import numpy as np

from .._html import CSS, Section, esc, stamp, table
from .._io import atomic_write_text
from .animate import worst_animation
from .spec import SweepSpec

__all__ = ["Summary", "summarize", "write_page", "rerun_command", "variant_range",
           "numbering"]

METRICS = ("max_abs_e", "ss_end", "peak_u", "iae")
UNITS = {"max_abs_e": "rad", "ss_end": "rad", "peak_u": "N m", "iae": "rad s"}
#: log10 bin edges of the histograms: 1e-14 .. 1e6 in 0.05-decade bins (fixed, so that
#: chunks add up; the plots show the occupied part)
EDGES = np.linspace(-14.0, 6.0, 401)
SCATTER_MAX = 4000


@dataclass
class ControllerSummary:
    """One controller's results over a sweep's variants, added up chunk by chunk.

    A variant's value of a metric is its worst joint's; NaN counts as inf (a diverged
    run). Units: max |e| and final |e| rad (m for a prismatic joint), peak |u| N m (N),
    IAE rad s (m s).

    Attributes
    ----------
    name : str
        The controller entry of the sweep.
    variants : int
        Variants read.
    stable : int
        Variants whose run did not diverge.
    meets : int
        Variants within every requirement (the chunks' ``meets`` column).
    per_requirement : dict
        Requirement -> the variants stable and within it on every joint.
    worst : dict
        Metric (``max_abs_e``, ``ss_end``, ``peak_u``, ``iae``) -> (value, variant,
        {parameter: value}, joint) of the variant where it is largest.
    hist : dict
        Metric -> (counts of log10 of the variants' positive finite values over
        ``EDGES``, 400 bins from 1e-14 to 1e6, exact zeros in the first; the number
        not finite).
    scatter : dict
        Column (``p.<parameter>``, ``max_abs_e``, ``ss_end``, ``stable``) -> values of
        the first ``SCATTER_MAX`` (4000) variants, for the plots.
    """

    name: str
    variants: int = 0
    stable: int = 0
    meets: int = 0
    per_requirement: dict = field(default_factory=dict)   #: requirement -> variants within
    worst: dict = field(default_factory=dict)   #: metric -> (value, variant, params, joint)
    hist: dict = field(default_factory=dict)    #: metric -> counts over EDGES (+ nonfinite)
    scatter: dict = field(default_factory=dict)  #: column -> list of values (bounded)


@dataclass
class Summary:
    """The answer of a sweep (:func:`summarize`).

    Attributes
    ----------
    spec : SweepSpec
        The sweep (:class:`twodof.sweep.spec.SweepSpec`).
    joints : tuple of str
        The robot's joints, as the chunks' columns name them.
    controllers : dict
        Controller entry -> its :class:`ControllerSummary`.
    """

    spec: SweepSpec
    joints: tuple
    controllers: dict                            #: name -> ControllerSummary


def _joints(columns):
    return tuple(c.split(".", 1)[1] for c in columns if c.startswith("max_abs_e."))


def summarize(spec: SweepSpec, chunks) -> Summary:
    """Aggregate chunks ({column: array}, e.g. SweepStore.tables() or run_chunk's), one
    at a time.

    Parameters
    ----------
    spec : SweepSpec
        The sweep: its controllers, parameters and requirements.
    chunks : iterable of dict
        Each chunk's columns -> numpy arrays
        (:meth:`twodof.sweep.store.SweepStore.tables`,
        :func:`twodof.sweep.run.run_chunk`), consumed once, one at a time.

    Returns
    -------
    Summary
        Memory bounded whatever the sweep's size: counts, fixed histograms, the worst
        variants and at most ``SCATTER_MAX`` points per controller.
    """
    out = {c: ControllerSummary(c) for c in spec.controllers}
    joints = ()
    for d in chunks:
        joints = joints or _joints(list(d))
        for c, cs in out.items():
            sel = d["controller"] == c
            if not sel.any():
                continue
            cs.variants += int(sel.sum())
            cs.stable += int(d["stable"][sel].sum())
            cs.meets += int(d["meets"][sel].sum())
            for req, bound in spec.requirements.items():
                w = np.max([np.nan_to_num(d[f"{req}.{j}"][sel], nan=math.inf) for j in joints],
                           axis=0)
                ok = d["stable"][sel] & (w <= bound)
                cs.per_requirement[req] = cs.per_requirement.get(req, 0) + int(ok.sum())
            for met in METRICS:
                per_joint = np.array([np.nan_to_num(d[f"{met}.{j}"][sel], nan=math.inf)
                                      for j in joints])
                w = per_joint.max(axis=0)
                i = int(np.argmax(w))
                if met not in cs.worst or w[i] > cs.worst[met][0]:
                    row = np.flatnonzero(sel)[i]
                    cs.worst[met] = (float(w[i]), int(d["variant"][row]),
                                     {n: float(d[f"p.{n}"][row]) for n in spec.names},
                                     joints[int(np.argmax(per_joint[:, i]))])
                fin = np.isfinite(w) & (w > 0)
                h, _ = np.histogram(np.log10(w[fin]), EDGES)
                h[0] += int(np.sum(np.isfinite(w) & (w <= 0)))     # exact zeros: first bin
                old = cs.hist.get(met)
                cs.hist[met] = (h if old is None else old[0] + h,
                                (0 if old is None else old[1]) + int(np.sum(~np.isfinite(w))))
            room = SCATTER_MAX - len(cs.scatter.get("max_abs_e", []))
            if room > 0:
                rows = np.flatnonzero(sel)[:room]
                for n in spec.names:
                    cs.scatter.setdefault(f"p.{n}", []).extend(d[f"p.{n}"][rows].tolist())
                for met in ("max_abs_e", "ss_end"):
                    w = np.max([d[f"{met}.{j}"][rows] for j in joints], axis=0)
                    cs.scatter.setdefault(met, []).extend(w.tolist())
                cs.scatter.setdefault("stable", []).extend(d["stable"][rows].tolist())
    return Summary(spec, joints, out)


def rerun_command(spec: SweepSpec, controller: str, params: dict) -> str:
    """The `twodof simulate` command that runs one variant alone (exact floats).

    Parameters
    ----------
    spec : SweepSpec
        The sweep (its scenario).
    controller : str
        The controller entry.
    params : dict
        Parameter -> the variant's value (``ControllerSummary.worst``'s).

    Returns
    -------
    str
        ``twodof simulate SCENARIO --controller C --params k=v,...``, each value its
        ``repr`` (it reads back exactly), quoted for a POSIX shell.
    """
    p = ",".join(f"{k}={v!r}" for k, v in params.items())
    return shlex.join(["twodof", "simulate", spec.scenario, "--controller", controller,
                       "--params", p])


#: what the variants after the corners are, per sampling
SAMPLES = {"sobol": "Sobol samples", "lhs": "Latin-hypercube samples",
           "random": "random samples", "grid": "grid points"}


def variant_range(spec: SweepSpec, lo: int, hi: int, dash: str = "–") -> str:
    """What variants lo..hi-1 are, for a reader: the numbering puts the 2^d corners of
    the box first (if the sweep has them), then the samples (spec.unit_points), e.g.
    "variants 1024–1087 (the first 64 of the 1024 Sobol samples, after the 1024 corners
    of the box)".

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    lo, hi : int
        The variants lo..hi-1 (0-based), e.g. a chunk's
        (:meth:`twodof.sweep.store.SweepStore.variant_range`).
    dash : str
        Written between the ends of a range.

    Returns
    -------
    str
    """
    nc = spec._corners()
    nb = spec.n_variants - nc
    parts = []
    if lo < nc:
        b = min(hi, nc)
        parts.append(f"the {nc} corners of the box" if (lo, b) == (0, nc) else
                     f"corners {lo + 1}{dash}{b} of the box's {nc}")
    if hi > nc:
        a, b = max(lo, nc) - nc, hi - nc
        what = SAMPLES[spec.sampling]
        body = (f"the {nb} {what}" if (a, b) == (0, nb) else
                f"the first {b} of the {nb} {what}" if a == 0 else
                f"{what} {a + 1}{dash}{b} of {nb}")
        parts.append(body + (f", after the {nc} corners of the box" if lo >= nc and nc
                             else ""))
    return f"variants {lo}{dash}{hi - 1} ({'; '.join(parts)})"


def numbering(spec: SweepSpec, dash: str = "..") -> str:
    """How a sweep's variants are numbered: corners first, then the samples.

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    dash : str
        Written between the ends of a range.

    Returns
    -------
    str
        E.g. "variants 0..15 are the 16 corners of the box, 16..1039 are 1024 Sobol
        samples (seed 0)".
    """
    nc, n = spec._corners(), spec.n_variants
    seed = "" if spec.sampling == "grid" else f" (seed {spec.seed})"
    parts = [f"{0}{dash}{nc - 1} are the {nc} corners of the box"] if nc else []
    if n > nc:
        parts.append(f"{nc}{dash}{n - 1} are {n - nc} {SAMPLES[spec.sampling]}{seed}")
    return "variants " + ", ".join(parts)


def text(summary: Summary) -> str:
    """The summary a terminal shows at the end of `twodof sweep`.

    Parameters
    ----------
    summary : Summary
        The sweep's summary.

    Returns
    -------
    str
        Lines: the sweep, its numbering, the requirements, and per controller the
        stable and within-requirements counts and the worst max |e|, final |e| and peak
        |u| (with their joint and variant).
    """
    s = summary.spec
    lines = [f"{s.n_variants} variants of {s.scenario} over {', '.join(s.names)}",
             numbering(s)]
    req = ", ".join(f"{k} <= {v:g}" for k, v in s.requirements.items()) or "none given"
    lines.append(f"requirements: {req} (every joint)")
    for c, cs in summary.controllers.items():
        if not cs.variants:
            continue
        lines.append(f"{c:<10} stable {cs.stable}/{cs.variants} "
                     f"({100 * cs.stable / cs.variants:.2f} %), within requirements "
                     f"{cs.meets}/{cs.variants} ({100 * cs.meets / cs.variants:.2f} %)")
        for met in ("max_abs_e", "ss_end", "peak_u"):
            v, var, _, j = cs.worst[met]
            lines.append(f"           worst {met} {_num(v)} {UNITS[met]} ({j}, variant {var})")
    return "\n".join(lines)


def _num(v, spec=".3g"):
    return "not finite (diverged)" if not math.isfinite(v) else format(v, spec)


def _figures(summary: Summary, out):
    """PNG figures: histograms per metric, and worst |e| against each parameter."""
    import matplotlib                       # ~0.3 s: only where figures are drawn
    matplotlib.use("Agg")
    from matplotlib.figure import Figure    # matplotlib: as above

    from .. import plots                    # matplotlib's figures: as above
    names = []
    fig = Figure(figsize=(10, 6.5), layout="constrained")
    axs = fig.subplots(2, 2)
    centers = 0.5 * (EDGES[1:] + EDGES[:-1])
    for ax, met in zip(axs.ravel(), METRICS):
        used = []
        for i, (c, cs) in enumerate(summary.controllers.items()):
            if met in cs.hist:
                h, bad = cs.hist[met]
                ax.step(centers, h, where="mid", color=f"C{i}",
                        label=f"{c}" + (f" ({bad} not finite)" if bad else ""))
                used.extend(np.flatnonzero(h).tolist())
        bound = summary.spec.requirements.get(met)
        if bound:
            ax.axvline(math.log10(bound), color="k", ls="--", lw=1, label="requirement")
            used.extend(np.searchsorted(EDGES, [math.log10(bound)]).tolist())
        if used:
            ax.set_xlim(EDGES[max(min(used) - 10, 0)], EDGES[min(max(used) + 11, EDGES.size - 1)])
        ax.set_xlabel(f"log10 worst-joint {met} ({UNITS[met]})")
        ax.set_ylabel("variants")
        ax.legend(fontsize=8)
    plots.save(fig, out / "sweep_histograms.png")
    names.append("sweep_histograms.png")
    params = summary.spec.names
    fig = Figure(figsize=(10, 2.6 * math.ceil(len(params) / 2)), layout="constrained")
    axs = np.atleast_1d(fig.subplots(math.ceil(len(params) / 2), 2)).ravel()
    for ax, n in zip(axs, params):
        for i, (c, cs) in enumerate(summary.controllers.items()):
            if cs.scatter:
                y = np.asarray(cs.scatter["max_abs_e"], float)
                ax.scatter(cs.scatter[f"p.{n}"], np.where(np.isfinite(y), y, np.nan), s=4,
                           color=f"C{i}", label=c, alpha=0.6)
        ax.set_yscale("log")
        ax.set_xlabel(n)
        ax.set_ylabel("worst-joint max |e| (rad)")
        ax.legend(fontsize=8)
    for ax in axs[len(params):]:
        ax.set_visible(False)
    plots.save(fig, out / "sweep_vs_parameters.png")
    names.append("sweep_vs_parameters.png")
    return names


def page_sections(summary: Summary, out, Section, table, esc):
    """The HTML body (one Section) of a sweep: the table per controller and figures;
    shared by the sweep page and the reproduction report.

    Writes into `out` the figures (``sweep_histograms.png``,
    ``sweep_vs_parameters.png``) and the worst variant's animation
    (:func:`twodof.sweep.animate.worst_animation`, which simulates it), which the
    section refers to by file name.

    Parameters
    ----------
    summary : Summary
        The sweep's summary.
    out : Path
        The folder of the page the section goes into.
    Section : type
        The page's section class (``twodof._html.Section``: ``add``, ``p``,
        ``figure``), called as ``Section(id, title)``.
    table : callable
        ``table(headers, rows)`` -> an HTML table of cells given as HTML.
    esc : callable
        HTML escaping of text: every name from the sweep file goes through it.

    Returns
    -------
    Section
        Its id ``sweep-<digest[:8]>``: the parameters' ranges, the table per controller
        (variants, stable, within requirements, the worst variants), the command that
        reruns each controller's worst variant, the animation and the figures.
    """
    s = summary.spec
    sec = Section(f"sweep-{s.digest[:8]}", f"Robustness over {s.n_variants} variants of "
                  f"{s.scenario}")
    ranges = [[esc(p.name), esc(p.dist), f"{p.lo:.4g}", f"{p.hi:.4g}"] for p in s.parameters]
    sec.add(table(["parameter", "distribution", "from", "to"], ranges))
    rows = []
    for c, cs in summary.controllers.items():
        if not cs.variants:
            continue
        row = [esc(c), f"{cs.variants}", f"{100 * cs.stable / cs.variants:.2f} %",
               f"{100 * cs.meets / cs.variants:.2f} %"]
        for met in ("max_abs_e", "ss_end", "peak_u"):
            v, var, _, j = cs.worst[met]
            row.append(f"{esc(_num(v))} ({esc(j)}, #{var})")
        rows.append(row)
    req = ", ".join(f"{k} ≤ {v:g}" for k, v in s.requirements.items()) or "none"
    sec.add(table(["controller", "variants", "stable", f"within requirements ({esc(req)})",
                   "worst max |e| (rad)", "worst final |e| (rad)", "worst peak |u| (N m)"],
                  rows))
    cmds = []
    for c, cs in summary.controllers.items():
        if cs.variants:
            v, var, params, _ = cs.worst["max_abs_e"]
            cmds.append(f"<li>{esc(c)}, variant {var}: <code>"
                        f"{esc(rerun_command(s, c, params))}</code></li>")
    sec.p("The worst variant of each controller by max |e|, run alone:")
    sec.add(f"<ul>{''.join(cmds)}</ul>")
    sec.add(worst_animation(summary, out))
    for name in _figures(summary, out):
        sec.figure(name, "Worst-joint metrics of every variant (histograms)" if "hist" in name
                   else "Worst-joint max |e| against each parameter (up to "
                        f"{SCATTER_MAX} variants per controller)")
    return sec


def write_page(summary: Summary, out) -> str:
    """DIR/summary.html; returns its path.

    Parameters
    ----------
    summary : Summary
        The sweep's summary.
    out : Path
        The sweep's folder; the figures and the animation
        (:func:`page_sections`) are written there too, each file atomically.

    Returns
    -------
    str
        The page's path.
    """
    sec = page_sections(summary, out, Section, table, esc)
    html = (f"<!doctype html><html><head><meta charset='utf-8'><title>twodof sweep</title>"
            f"<style>{CSS}</style></head><body><h1>twodof sweep: {esc(summary.spec.origin)}"
            f"</h1><p class='stamp'>{esc(stamp())}</p>"
            f"<pre>{esc(text(summary))}</pre>" + "".join(sec.body) + "</body></html>")
    path = out / "summary.html"
    atomic_write_text(path, html)
    return str(path)
