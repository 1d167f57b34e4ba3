"""The animation as one HTML file: the viewer's JavaScript, the player, the arm's solids
and meshes and every frame inlined, so that it opens from disk with no server and makes
no network request.

The viewer is MeshCat's (PyPI ``meshcat``, MIT): its package ships a 0.85 MB minified
bundle of three.js r132 (MIT) with orbit controls, lights and a scene tree, exposed as
``MeshCat.Viewer`` and ``MeshCat.THREE``. It is inlined as it is; the player
(``player.js`` beside this module) builds the arms with it and moves them. Why this and
not meshcat's own ``static_html()``: that asks a running meshcat server (a ZeroMQ
process) for its scene, and its animation player has no event marks, ghost or
per-controller legend; why not a WebGL writer of our own: three.js is the renderer the
robotics viewers use (Pinocchio's MeshcatVisualizer among them), well kept and tested,
and mesh loading stays in Pinocchio (coal's loader), so no browser loader is needed.

Meshes are packed as float32 vertices and uint16/uint32 triangle indices in base64;
trajectories as float32 positions and quaternions per body and frame.
"""

from __future__ import annotations

import base64
import functools
import html
import json
import math
from importlib import metadata, resources
from pathlib import Path

import numpy as np

from .. import __version__
from .frames import Frames
from .geometry import Arm, Shape, VizError

__all__ = ["page", "viewer_js", "VIEWER"]

#: polygon offset units between consecutive arms (of a 24-bit depth buffer's steps)
DEPTH_BIAS = 300

#: the distribution and file inlined as the viewer
VIEWER = ("meshcat", "meshcat/viewer/dist/main.min.js")


@functools.cache
def viewer_js() -> str:
    """The text of MeshCat's viewer bundle, found through the installed distribution's
    file list (importing meshcat would start loading its server's modules)."""
    dist_name, file = VIEWER
    try:
        dist = metadata.distribution(dist_name)
    except metadata.PackageNotFoundError:
        raise VizError("animations need the viewer of PyPI package meshcat: pip install "
                       "\"twodof[viz]\"") from None
    for f in dist.files or ():
        if str(f).replace("\\", "/").endswith(file):
            text = Path(dist.locate_file(f)).read_text(encoding="utf-8")
            if "MeshCat" not in text[:2000] or "</script" in text.lower():
                raise VizError(f"{file} of meshcat {dist.version} is not the viewer bundle "
                               "expected")
            return text
    raise VizError(f"meshcat {dist.version} is installed without {file}")


def _b64(a: np.ndarray) -> str:
    return base64.b64encode(np.ascontiguousarray(a).astype(a.dtype.newbyteorder("<"))
                            .tobytes()).decode("ascii")


def _row_major(T) -> list:
    return [round(float(x), 9) for x in np.asarray(T, float).reshape(16)]


def _shape(body: int, s: Shape) -> dict:
    return {"body": int(body), "kind": s.kind, "size": [float(x) for x in s.size],
            "pose": _row_major(s.pose), "mesh": int(s.mesh),
            "color": None if s.color is None else [float(c) for c in s.color]}


def _view(arm: Arm, frames: Frames, fov: float = 35.0) -> dict:
    """A camera that sees the whole box the arms visit from the arm's view direction."""
    lo, hi = (np.asarray(b, float) for b in frames.bounds)
    c = 0.5 * (lo + hi)
    radius = max(0.5 * float(np.linalg.norm(hi - lo)), 0.3 * arm.scale)
    d = np.asarray(arm.view, float)
    d = d / np.linalg.norm(d)
    dist = 1.15 * radius / math.sin(math.radians(fov) / 2)
    return {"target": c.tolist(), "eye": (c + dist * d).tolist(), "fov": fov,
            "near": dist / 50, "far": dist * 20}


def _grid_step(scale: float) -> float:
    for step in (0.05, 0.1, 0.25, 0.5, 1.0, 2.0, 5.0):
        if scale / step <= 12:
            return step
    return 10.0


def _arm(arm: Arm) -> dict:
    meshes = []
    for V, Fc in arm.meshes:
        u16 = V.shape[0] <= 65535
        meshes.append({"v": _b64(np.asarray(V, np.float32)),
                       "i": _b64(np.asarray(Fc, np.uint16 if u16 else np.uint32)), "u16": u16})
    return {"bodies": arm.bodies, "scale": arm.scale,
            "flange": [int(arm.flange[0]), [float(x) for x in arm.flange[1]]],
            "shapes": [_shape(b, s) for b, s in arm.shapes],
            "skeleton": [_shape(b, s) for b, s in arm.skeleton],
            "joints": [{"index": j.index, "body": j.body, "type": j.type,
                        "origin": [float(x) for x in j.origin],
                        "axis": [float(x) for x in j.axis]} for j in arm.joints],
            "joint_names": list(arm.joint_names), "joint_types": list(arm.joint_types),
            "meshes": meshes, "grid": _row_major(arm.grid)}


def data(frames: Frames, title: str) -> dict:
    """The JSON the player reads.

    Parameters
    ----------
    frames : Frames
        The frames (:func:`twodof.viz.frames.frames_of`).
    title : str
        The page's title.

    Returns
    -------
    dict
        The title, fps and frame times; per arm its bodies, solids, skeleton, joints and
        meshes (float32 vertices and uint16 or uint32 indices in base64); the camera
        (target, eye, field of view); per track its poses and q (float32 in base64),
        payloads and disturbances; the event marks and the arms' notes. ``until`` is
        None for a whole run (JSON has no inf).
    """
    arm = frames.arms[0]
    tracks = []
    for tr in frames.tracks:
        tracks.append({"label": tr.label, "color": tr.color, "role": tr.role, "of": tr.of,
                       "arm": tr.arm,
                       "poses": _b64(tr.poses.astype(np.float32)),
                       "q": _b64(tr.q.astype(np.float32)),
                       "until": None if not math.isfinite(tr.until) else tr.until,
                       "payload": [list(p) for p in tr.payload],
                       "disturbance": [[t, list(Td)] for t, Td in tr.disturbance]})
    return {
        "title": title, "fps": frames.fps, "t": [round(float(t), 6) for t in frames.t],
        "grid_step": _grid_step(arm.scale),
        "depth_bias": DEPTH_BIAS,
        "arms": [_arm(a) for a in frames.arms],
        "view": _view(arm, frames),
        "tracks": tracks,
        "events": [{"t": t, "kind": k, "text": txt} for t, k, txt in frames.events],
        "notes": list(dict.fromkeys(n for a in frames.arms for n in a.notes)),
    }


_CSS = """
html, body { margin: 0; height: 100%; overflow: hidden; background: #fff;
  font: 13px/1.35 system-ui, sans-serif; color: #222; }
#twodof-view { position: fixed; inset: 0; background: linear-gradient(#fff, #d1d9e6); }
.twodof-probe #twodof-view { background: #fff; }
#twodof-legend { position: fixed; left: 8px; top: 8px; background: rgba(255,255,255,.85);
  padding: 6px 9px; border-radius: 5px; max-width: 46vw; }
#twodof-title { font-weight: 600; margin-bottom: 3px; }
#twodof-arms label { display: block; white-space: nowrap; cursor: pointer; }
.twodof-swatch { display: inline-block; width: 12px; height: 12px; margin: 0 5px -1px 2px;
  border-radius: 2px; }
.twodof-note { color: #555; font-size: 12px; max-width: 40vw; }
#twodof-q { border-collapse: collapse; margin-top: 4px; font: 12px ui-monospace, monospace; }
#twodof-q td { padding: 0 5px; text-align: right; }
#twodof-q td:first-child { text-align: left; max-width: 14em; overflow: hidden; }
#twodof-bar { position: fixed; left: 0; right: 0; bottom: 0; display: flex; gap: 8px;
  align-items: center; padding: 6px 10px 18px; background: rgba(255,255,255,.88); }
#twodof-play { width: 40px; height: 28px; font-size: 15px; }
#twodof-track { position: relative; flex: 1; }
#twodof-time { width: 100%; margin: 0; }
#twodof-marks { position: absolute; left: 8px; right: 8px; top: 0; bottom: 0;
  pointer-events: none; }
.twodof-mark { position: absolute; top: -4px; bottom: -4px; width: 0;
  border-left: 2px solid #d62728; }
.twodof-mark.twodof-disturbance { border-color: #e6ab02; }
.twodof-mark span { position: absolute; top: 100%; left: -2px; font-size: 11px; color: #444;
  white-space: nowrap; }
#twodof-clock { font: 13px ui-monospace, monospace; min-width: 15ch; }
.twodof-probe #twodof-legend, .twodof-probe #twodof-bar, .twodof-probe .dg { visibility: hidden; }
"""

_BODY = """<div id="twodof-view"></div>
<div id="twodof-legend"><div id="twodof-title"></div><div id="twodof-arms"></div>
<table id="twodof-q"></table></div>
<div id="twodof-bar"><button id="twodof-play" title="play (space)">▶</button>
<div id="twodof-track"><input id="twodof-time" type="range" min="0" max="0" step="1"
 value="0" aria-label="time"><div id="twodof-marks"></div></div>
<span id="twodof-clock"></span>
<select id="twodof-speed" aria-label="speed"><option value="0.25">0.25×</option>
<option value="0.5">0.5×</option><option value="1" selected>1×</option>
<option value="2">2×</option></select></div>
"""


def _script_safe(text: str) -> str:
    """JSON or code that cannot end its <script> element early."""
    return text.replace("</", "<\\/").replace("<!--", "<\\!--")


def page(frames: Frames, title: str = "") -> str:
    """The HTML text of the animation.

    One file: the viewer's bundle (:func:`viewer_js`), the data (:func:`data`, in a
    ``<script type="application/json">`` that no ``</`` can end early) and the player,
    under a Content-Security-Policy that allows no network request
    (``default-src 'none'``; inline scripts, eval and inline styles, images from data:
    and blob: URLs only).

    Parameters
    ----------
    frames : Frames
        The frames (:func:`twodof.viz.frames.frames_of`).
    title : str
        The page's title (escaped); default "twodof animation".

    Returns
    -------
    str

    Raises
    ------
    VizError
        The viewer (PyPI ``meshcat``) is not installed, or its bundle is not the one
        expected.
    """
    player = resources.files(__package__).joinpath("player.js").read_text(encoding="utf-8")
    blob = _script_safe(json.dumps(data(frames, title), separators=(",", ":"),
                                   allow_nan=False))
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n"
            f"<meta name=\"generator\" content=\"twodof {html.escape(__version__)}\">\n"
            f"<title>{html.escape(title or 'twodof animation')}</title>\n"
            "<meta http-equiv=\"Content-Security-Policy\" content=\"default-src 'none'; "
            "script-src 'unsafe-inline' 'unsafe-eval'; style-src 'unsafe-inline'; "
            "img-src data: blob:\">\n"
            f"<style>{_CSS}</style></head><body>\n{_BODY}"
            "<!-- viewer: meshcat (MIT), bundling three.js (MIT), dat.gui (Apache-2.0), "
            "msgpack-lite (MIT) -->\n"
            f"<script>{viewer_js()}</script>\n"
            f"<script type=\"application/json\" id=\"twodof-data\">{blob}</script>\n"
            f"<script>{player}</script>\n</body></html>\n")
