"""A sweep's worst variant beside the nominal, animated (twodof.viz): the controller whose
worst variant by max |e| is the worst of the sweep, run twice with trajectories, on the
scenario as written and on that variant (its plant parameters and event values, each arm
drawn with its own lengths), in one file beside the summary page.
"""

from __future__ import annotations

import math
from dataclasses import replace

from ..sim.scenario import build_plant, load_scenario, simulate
from ..viz.embed import CAPTION, frame_file
from .spec import variant_scenario

__all__ = ["worst_animation", "file_name"]


def file_name(spec) -> str:
    """The animation's file: one per sweep (the report puts two sweeps in one folder).

    Parameters
    ----------
    spec : SweepSpec
        The sweep (its digest).

    Returns
    -------
    str
        ``animation_worst_<first 8 hex digits of the digest>.html``.
    """
    return f"animation_worst_{spec.digest[:8]}.html"


def _worst(summary):
    """(controller, its worst max |e|, variant, params) of the worst variant, or None."""
    best = None
    for c, cs in summary.controllers.items():
        if not cs.variants or "max_abs_e" not in cs.worst:
            continue
        v, var, params, _ = cs.worst["max_abs_e"]
        key = (not math.isfinite(v), v if math.isfinite(v) else 0.0)    # diverged is worst
        if best is None or key > best[0]:
            best = (key, c, v, var, params)
    return None if best is None else best[1:]


def worst_animation(summary, out) -> str:
    """The HTML of a figure with the animation (:func:`file_name` in `out`), "" when there is no
    variant or no drawing, or a line saying why not (twodof.viz.embed).

    The worst variant is the one with the largest max |e| over every controller (a
    diverged one first); the nominal scenario and that variant are simulated again with
    trajectories (``on_diverge="mark"``) and drawn by
    :func:`twodof.viz.embed.frame_file`.

    Parameters
    ----------
    summary : Summary
        The sweep's summary (:class:`twodof.sweep.summary.Summary`).
    out : Path
        The folder the file is written into, beside the page that embeds it.

    Returns
    -------
    str
        An HTML ``<figure>`` with an ``<iframe>`` of the file; "" when no controller has
        a variant or the robot has no drawing; a one-line note when the file cannot be
        made (the viewer not installed).

    Raises
    ------
    ScenarioError
        The sweep's scenario no longer loads (:func:`twodof.sim.scenario.load_scenario`);
        what the two simulations raise is not caught here either.
    """
    picked = _worst(summary)
    if picked is None:
        return ""
    c, value, var, params = picked
    scn = load_scenario(summary.spec.scenario)
    scn_v, robot = variant_scenario(scn, params)
    nominal = simulate(scn, c, on_diverge="mark")
    worst = simulate(scn_v, c, params=robot or None, on_diverge="mark")
    label = nominal.meta.get("label", c)
    runs = {"nominal": replace(nominal, meta={**nominal.meta, "label": f"{label}, nominal"}),
            "variant": replace(worst, meta={**worst.meta,
                                            "label": f"{label}, variant {var} (worst)"})}
    plant = build_plant(scn)
    arms = {"nominal": plant, "variant": plant.with_params(**robot) if robot else plant}
    shown = "diverged" if not math.isfinite(value) else f"max |e| {value:.3g}"
    caption = (f"The worst variant of the sweep ({c}, variant {var}: {shown}) beside the "
               f"scenario as written, each with its own link lengths; payloads as the "
               f"scenario's events. " + CAPTION)
    return frame_file(out / file_name(summary.spec), runs, arms, scn.events,
                      title=f"{summary.spec.scenario}: {c}, nominal and variant {var}",
                      caption=caption)
