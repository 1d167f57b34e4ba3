"""The animation inside another page: an ``<iframe>`` of a file written beside that page
(the reproduction report, a sweep's summary) or of its own text (``srcdoc``: the design
page, served with no folder of files), or nothing when the robot has no drawing, or one
line saying why there is none (the viewer not installed).
"""

from __future__ import annotations

import html
from pathlib import Path

from . import animation_html, arm_of, write_animation
from .geometry import VizError

__all__ = ["frame_file", "frame_inline", "HEIGHT", "CAPTION"]

HEIGHT = 560     #: px, the frame's height
CAPTION = ("3D animation of these runs: drag to turn, wheel to zoom; play or scrub the time "
           "bar. Each controller's arm in its colour, the reference as a grey ghost; a payload "
           "on the flange and yellow torque arrows from their events on.")


def _drawable(robot) -> bool:
    robots = robot.values() if isinstance(robot, dict) else [robot]
    try:
        for r in robots:
            arm_of(r)
    except VizError:
        return False
    return True


def _note(e: Exception) -> str:
    return f'<p class="twodof-animation-note">No 3D animation here: {html.escape(str(e))}</p>'


def _figure(frame: str, caption: str, link: str = "") -> str:
    more = f' (<a href="{link}">open it alone</a>)' if link else ""
    return (f'<figure class="twodof-animation">{frame}<figcaption>{html.escape(caption)}{more}'
            "</figcaption></figure>")


def frame_file(path, results, robot, events=(), *, title: str = "", caption: str = CAPTION,
               height: int = HEIGHT) -> str:
    """Write the animation to `path` and return a figure with an ``<iframe>`` of it for a page
    in the same folder; "" for a robot without a drawing; a line saying why when the file
    cannot be made. Arguments as :func:`twodof.viz.write_animation`.

    Parameters
    ----------
    path : str or Path
        The animation's file, in the folder of the page the figure goes into (the
        iframe names it by its file name alone).
    results : SimResult or dict name -> SimResult
        The runs, with trajectories.
    robot : robot model, or dict name -> robot model
        The simulated robot, or one per run.
    events : sequence of sim.Event
        The scenario's events.
    title : str
        The animation's title, and the iframe's.
    caption : str
        The figure's caption (escaped), followed by a link that opens the file alone.
    height : int
        The iframe's height, px.

    Returns
    -------
    str
        HTML: a ``<figure>`` with the iframe and caption; "" when a robot has no drawing;
        a ``<p class="twodof-animation-note">`` with the reason when the animation
        raises :class:`~twodof.viz.geometry.VizError` (the viewer not installed, results
        it cannot draw). Every text from the arguments is HTML-escaped.
    """
    if not _drawable(robot):
        return ""
    try:
        write_animation(path, results, robot, events, title=title)
    except VizError as e:
        return _note(e)
    src = html.escape(Path(path).name)
    frame = (f'<iframe src="{src}" title="{html.escape(title or "3D animation")}" '
             f'loading="lazy" style="width:100%;height:{int(height)}px;border:1px solid #ddd">'
             "</iframe>")
    return _figure(frame, caption, src)


def frame_inline(results, robot, events=(), *, title: str = "", caption: str = CAPTION,
                 height: int = HEIGHT, width: int | None = None) -> str:
    """A figure with the animation in an ``<iframe srcdoc>``: no file (about 1 MB of text);
    "" or a line as :func:`frame_file`.

    Parameters
    ----------
    results : SimResult or dict name -> SimResult
        The runs, with trajectories.
    robot : robot model, or dict name -> robot model
        The simulated robot, or one per run.
    events : sequence of sim.Event
        The scenario's events.
    title : str
        The animation's title, and the iframe's.
    caption : str
        The figure's caption (escaped).
    height : int
        The iframe's height, px.
    width : int, optional
        The iframe's width, px; default: the whole width (100 %).

    Returns
    -------
    str
        HTML: a ``<figure>`` whose iframe holds the whole animation page in its
        ``srcdoc`` attribute, escaped (quotes too); "" or a note as :func:`frame_file`.
    """
    if not _drawable(robot):
        return ""
    try:
        text = animation_html(results, robot, events, title=title)
    except VizError as e:
        return _note(e)
    w = f"{int(width)}px" if width else "100%"
    frame = (f'<iframe srcdoc="{html.escape(text, quote=True)}" '
             f'title="{html.escape(title or "3D animation")}" '
             f'style="width:{w};height:{int(height)}px;border:1px solid #ddd"></iframe>')
    return _figure(frame, caption)
