"""See the arm move: a self-contained 3D animation (one HTML file) of simulated runs.

``animation_html(results, robot, events)`` draws the robot of a scenario (the planar
robot and the SCARA from their lengths and DH table, a URDF arm with its visual meshes)
moving along each run's trajectory, the reference as a ghost arm, the payload and the
disturbances of the events, and for a flexible robot the rotor angles as a second arm.
``write_animation(path, ...)`` writes it. The page opens from disk with no server and no
network; it needs the ``viz`` extra (the meshcat package ships the viewer's JavaScript).

It reads results and the robot; it designs and simulates nothing::

    from twodof.sim.scenario import load_scenario, simulate
    from twodof.viz import write_animation
    scn = load_scenario("planar-rigid")
    runs = simulate(scn, "all")
    write_animation("planar.html", runs, scn.robot.load("real"), scn.events)

Modules: :mod:`~twodof.viz.geometry` (the arm from a robot object),
:mod:`~twodof.viz.frames` (poses along the runs at 60 frames/s),
:mod:`~twodof.viz.html` (the file).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from .._io import atomic_write_text
from .frames import FPS, Frames, Track, frames_of
from .geometry import Arm, Joint, Shape, VizError, arm_of
from .html import page

__all__ = ["animation_html", "write_animation", "arm_of", "frames_of", "Arm", "Frames",
           "Track", "Shape", "Joint", "VizError", "FPS"]


def animation_html(results, robot, events=(), *, title: str = "", fps: float = FPS) -> str:
    """The animation of one or several runs of a scenario, as HTML text.

    Parameters
    ----------
    results : SimResult or dict name -> SimResult
        Runs with trajectories (``simulate(scn, "all")``), one arm each.
    robot : robot model, or dict name -> robot model
        The simulated robot (``build_plant(scn)``): planar2, scara4, their flexible sets,
        or a URDF arm; or one per run when they differ in their lengths (a variant).
    events : sequence of sim.Event
        The scenario's events (``scn.events``).
    title : str
        Shown on the page and as its title.
    fps : float
        Display rate, frames/s, in 1..1000 (lowered for a run longer than
        ``MAX_FRAMES`` frames).

    Returns
    -------
    str
        One self-contained HTML document (:func:`twodof.viz.html.page`): no server, no
        network request.

    Raises
    ------
    VizError
        A robot twodof cannot draw or a batch of variants; results that are not runs
        with trajectories of that robot; an event a run did not have; an fps out of
        range; the viewer (PyPI ``meshcat``, the ``viz`` extra) not installed.
    """
    if isinstance(robot, Mapping):
        made = {}
        arm = {k: made.setdefault(id(r), arm_of(r)) for k, r in robot.items()}
    else:
        arm = arm_of(robot)
    return page(frames_of(results, arm, events, fps), title)


def write_animation(path, results, robot, events=(), *, title: str = "",
                    fps: float = FPS) -> Path:
    """Write :func:`animation_html` to `path` (atomically); returns the path.

    Parameters
    ----------
    path : str or Path
        The HTML file; missing directories are created, and only a regular file there
        is replaced.
    results : SimResult or dict name -> SimResult
        As :func:`animation_html` takes them.
    robot : robot model, or dict name -> robot model
        As :func:`animation_html` takes it.
    events : sequence of sim.Event
        The scenario's events.
    title : str
        Shown on the page and as its title.
    fps : float
        Display rate, frames/s.

    Returns
    -------
    Path

    Raises
    ------
    VizError
        As :func:`animation_html`.
    OutputError
        Something other than a regular file at `path`
        (:class:`twodof.errors.OutputError`).
    """
    text = animation_html(results, robot, events, title=title, fps=fps)
    return atomic_write_text(Path(path), text)
