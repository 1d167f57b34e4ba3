"""Frames along a run: the poses of every drawn arm at the display rate (60 frames/s by
default), from the recorded trajectories, and what the events show when.

One arm per result (a controller of the scenario) at q, a ghost arm at the reference r,
and, for a flexible robot, a rotor arm at the rotor angles qM (Spong's model (2.17)-(2.18):
the links are at q, the motors at qM). Frame k shows the recorded sample nearest to
t_k = k / fps. A run that diverged is drawn until it did (its samples are NaN from there
on). Events come from the scenario: a load puts a payload on the flange from its time on,
a disturbance Td of (2.1) an arrow at each joint it acts on, pointing the way -Td turns
(or pushes) the joint (Td enters (2.1) as H q'' + C q' + G + Td = u).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
from scipy.spatial.transform import Rotation

from ..control import kinds
from ..sim.events import Event
from ..sim.results import SimResult
from .geometry import Arm, VizError

__all__ = ["Track", "Frames", "frames_of", "FPS", "MAX_FRAMES"]

FPS = 60.0             #: display rate, frames/s
MAX_FRAMES = 36_000    #: 10 minutes at 60 frames/s: a longer run is shown at a lower rate

_REFERENCE = "#7f7f7f"


@dataclass(frozen=True, eq=False)
class Track:
    """One arm along the frames: ``poses`` (frames, bodies, 7) = position (m) and unit
    quaternion (x, y, z, w) of every body; ``q`` (frames, n) the joint values shown;
    ``role`` "robot", "reference" or "rotor"; ``of`` the robot track a rotor arm belongs
    to; ``arm`` the index of its drawing in ``Frames.arms``; ``until`` (s) the last
    time with data (inf: the whole run); ``payload`` the
    (t, mL kg, JL kg m²) of each load event, ``disturbance`` the (t, Td per joint).

    Attributes
    ----------
    label : str
        The legend's text: the controller's label, ``"reference r"``, or the label
        and ``"rotor (qM)"``.
    color : str
        Its colour, ``#rrggbb`` (the controller kind's, as the figures use).
    role : str
        ``"robot"``, ``"reference"`` or ``"rotor"``.
    poses : ndarray of float32, shape (frames, bodies, 7)
        Per frame and body: position (m) and unit quaternion (x, y, z, w) in the base
        frame.
    q : ndarray of float32, shape (frames, n)
        The joint values shown, rad (m); after a divergence the last finite ones.
    until : float
        The last time with data, s (inf: the whole run).
    of : int
        For a rotor arm, the index of its robot track in ``Frames.tracks``; else -1.
    payload : tuple
        (t s, mL kg, JL kg m²) of each load event, empty for the reference and rotor
        tracks.
    disturbance : tuple
        (t s, [Td per joint, N m or N]) of each disturbance event, empty for the
        reference and rotor tracks.
    arm : int
        The index of the drawing in ``Frames.arms``.
    """

    label: str
    color: str
    role: str
    poses: np.ndarray
    q: np.ndarray
    until: float = math.inf
    of: int = -1
    payload: tuple = ()
    disturbance: tuple = ()
    arm: int = 0


@dataclass(frozen=True, eq=False)
class Frames:
    """Frame times ``t`` (s), the rate ``fps``, the tracks, the events (t, kind, text),
    the box (lo, hi) every drawn joint and flange visits (m), and the arms the tracks are
    drawn with (one, or one per run whose robot differs: a sweep's variant).

    Made by :func:`frames_of`.

    Attributes
    ----------
    t : ndarray, shape (frames,)
        Frame times k / fps, s, from 0 up to the longest run's end.
    fps : float
        The display rate, frames/s.
    tracks : tuple of Track
        Per run its robot arm (and rotor arm), then the reference arms (one per distinct
        reference).
    events : tuple
        (t s, kind, text) of each event, marked on the time bar.
    bounds : tuple
        (lo, hi), each an ndarray (3,), m: the box the bodies, joints and flange of
        every track with data for the whole run visit (of every track when none has),
        the base's origin included.
    arms : tuple of Arm
        The drawings, each once; ``Track.arm`` indexes them.
    """

    t: np.ndarray
    fps: float
    tracks: tuple
    events: tuple
    bounds: tuple
    arms: tuple = ()


def _colors(results: Mapping) -> dict:
    """Each result's label and colour: its controller kind's (as the figures use), told
    apart when two entries share a kind."""
    from matplotlib.colors import to_hex    # ~50 ms: only when frames are made

    out, used = {}, set()
    for i, (name, res) in enumerate(results.items()):
        label = str(res.meta.get("label") or name)
        try:
            c = kinds.get(res.meta.get("kind", name)).color
        except kinds.ControllerKindError:
            c = f"C{i % 10}"
        if c in used:
            c = f"C{(i + 5) % 10}"
        used.add(c)
        out[name] = (label, to_hex(c))
    labels = [lab for lab, _ in out.values()]
    for name, (label, c) in out.items():          # two runs of one entry: say which is which
        if labels.count(label) > 1:
            out[name] = (f"{label} ({name})", c)
    return out


def _check(results, arm):
    """(results as a dict, the arm of each run)."""
    if isinstance(results, SimResult):
        results = {results.controller or "run": results}
    if not isinstance(results, Mapping) or not results:
        raise VizError("give a SimResult or a dict name -> SimResult with at least one run")
    if isinstance(arm, Mapping):
        missing = [k for k in results if k not in arm]
        if missing or not all(isinstance(a, Arm) for a in arm.values()):
            raise VizError(f"arms: give an Arm for every run (missing: {missing})")
        arms = {k: arm[k] for k in results}
    elif isinstance(arm, Arm):
        arms = {k: arm for k in results}
    else:
        raise VizError(f"arm must be an Arm or a dict run -> Arm, got {type(arm).__name__}")
    for name, res in results.items():
        arm = arms[name]
        if not isinstance(res, SimResult):
            raise VizError(f"run {name!r}: not a SimResult ({type(res).__name__})")
        if res.batch:
            raise VizError(f"run {name!r}: a batch result {res.batch_shape}: animate one variant")
        if res.meta.get("metrics_only") or res.t.size == 0:
            raise VizError(f"run {name!r}: a metrics-only result has no trajectories to animate")
        if res.n != arm.n:
            raise VizError(f"run {name!r}: the result has {res.n} joints, robot {arm.name!r} "
                           f"has {arm.n}")
        if res.q.shape != (res.t.size, arm.n) or res.r.shape != res.q.shape:
            raise VizError(f"run {name!r}: q and r must be ({res.t.size}, {arm.n}), got "
                           f"{res.q.shape} and {res.r.shape}")
        if not np.all(np.isfinite(res.t)) or np.any(np.diff(res.t) <= 0):
            raise VizError(f"run {name!r}: its times must be finite and increasing")
    if len({a.n for a in arms.values()}) != 1:
        raise VizError("the arms of one animation must have the same joints")
    return dict(results), arms


def _nearest(t: np.ndarray, tk: np.ndarray) -> np.ndarray:
    """Index of the sample of t nearest to each tk."""
    i = np.clip(np.searchsorted(t, tk), 1, t.size - 1) if t.size > 1 else np.zeros(
        tk.size, int)
    if t.size > 1:
        i = np.where(np.abs(t[i - 1] - tk) <= np.abs(t[i] - tk), i - 1, i)
    return i


def _hold(q: np.ndarray) -> np.ndarray:
    """NaN rows replaced by the last finite one (the arm is hidden there)."""
    ok = np.all(np.isfinite(q), axis=1)
    if ok.all():
        return q
    if not ok.any():
        return np.zeros_like(q)
    idx = np.where(ok, np.arange(len(q)), 0)
    np.maximum.accumulate(idx, out=idx)
    first = int(np.argmax(ok))
    idx[:first] = first
    return q[idx]


def _poses(arm: Arm, q: np.ndarray) -> np.ndarray:
    T = arm.fk(q)                                          # (F, B, 4, 4)
    F, B = T.shape[:2]
    quat = Rotation.from_matrix(T[..., :3, :3].reshape(-1, 3, 3)).as_quat()   # x, y, z, w
    return np.concatenate([T[..., :3, 3], quat.reshape(F, B, 4)], -1).astype(np.float32)


def _events(events, results: dict, n: int):
    """(payload segments, disturbance segments, marks) of the scenario's events, each
    checked against the runs: an event every run did not see is refused."""
    payload, dist, marks = [], [], []
    for ev in events:
        if not isinstance(ev, Event):
            raise VizError(f"events must be sim.Event objects, got {type(ev).__name__}")
        for name, res in results.items():
            if ev.label not in res.phases:
                had = ", ".join(k for k in res.phases if k != "move") or "none"
                raise VizError(f"event {ev.label} is not an event of the run {name!r} "
                               f"(its events: {had})")
        if ev.kind == "load":
            mL, JL = float(ev.values.get("mL", 0.0)), float(ev.values.get("JL", 0.0))
            payload.append((float(ev.t), mL, JL))
            marks.append((float(ev.t), "load", f"load {mL:g} kg, {JL:g} kg m² at the flange"))
        elif ev.kind == "disturbance":
            Td = np.broadcast_to(np.asarray(ev.values.get("torque", 0.0), float), (n,))
            dist.append((float(ev.t), [float(x) for x in Td]))
            marks.append((float(ev.t), "disturbance",
                          "disturbance Td = " + ", ".join(f"{x:g}" for x in Td)))
        else:
            marks.append((float(ev.t), ev.kind, f"{ev.kind}: " + ", ".join(
                f"{k} = {v}" for k, v in ev.values.items())))
    return tuple(payload), tuple(dist), tuple(marks)


def frames_of(results, arm, events=(), fps: float = FPS) -> Frames:
    """The frames of one or several runs of a scenario on `arm`.

    Parameters
    ----------
    results : SimResult or dict name -> SimResult
        Runs with trajectories (one variant each), e.g. ``simulate(scn, "all")``.
    arm : Arm, or dict name -> Arm
        The drawing of the simulated robot (:func:`twodof.viz.geometry.arm_of`), or one
        per run (runs on robots of different lengths, e.g. a sweep's variant).
    events : sequence of sim.Event
        The scenario's events (``Scenario.events``); each must be in every run's phases.
    fps : float
        Display rate, frames/s (lowered for runs longer than MAX_FRAMES frames).
    """
    results, arms = _check(results, arm)
    drawn = list({id(a): a for a in arms.values()}.values())        # each Arm once
    index = {name: next(i for i, a in enumerate(drawn) if a is arms[name]) for name in arms}
    n = drawn[0].n
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 1 <= fps <= 1000):
        raise VizError(f"fps must be a number in 1..1000, got {fps!r}")
    t_end = max(float(res.t[-1]) for res in results.values())
    fps = min(float(fps), (MAX_FRAMES - 1) / t_end) if t_end > 0 else float(fps)
    tk = np.arange(int(math.floor(t_end * fps + 1e-9)) + 1) / fps
    payload, dist, marks = _events(events, results, n)
    tracks, refs = [], []
    for name, (label, color) in _colors(results).items():
        res, arm, ai = results[name], arms[name], index[name]
        k = _nearest(res.t, tk)
        q = res.q[k]
        bad = ~np.all(np.isfinite(q), axis=1)
        until = math.inf
        if "diverged_at" in res.meta:
            until = float(res.meta["diverged_at"][0])
        elif bad.any():
            until = float(tk[int(np.argmax(bad))])
        if bad.any():
            until = min(until, float(tk[int(np.argmax(bad))]))
        q = _hold(q)
        tracks.append(Track(label, color, "robot", _poses(arm, q), q.astype(np.float32),
                            until=until, payload=payload, disturbance=dist, arm=ai))
        r = _hold(res.r[k])
        if not any(ai == j and np.allclose(r, x, atol=1e-12) for x, j in refs):
            refs.append((r, ai))
        qM = res.extra.get("qM")
        if qM is not None and np.shape(qM) == res.q.shape:
            m = _hold(np.asarray(qM, float)[k])
            tracks.append(Track(f"{label} rotor (qM)", color, "rotor", _poses(arm, m),
                                m.astype(np.float32), until=until, of=len(tracks) - 1,
                                arm=ai))
    for i, (r, ai) in enumerate(refs):
        tracks.append(Track("reference r" + (f" {i + 1}" if len(refs) > 1 else ""),
                            _REFERENCE, "reference", _poses(drawn[ai], r),
                            r.astype(np.float32), arm=ai))
    pts = []          # the camera frames what the runs that did not diverge visit
    kept = [tr for tr in tracks if math.isinf(tr.until)] or tracks
    for tr in kept:
        pts.append(tr.poses[..., :3].reshape(-1, 3))
        pts.append(drawn[tr.arm].flange_points(tr.q.astype(float)))
        pts.append(drawn[tr.arm].joint_points(tr.q.astype(float)).reshape(-1, 3))
    P = np.concatenate(pts)
    P = P[np.all(np.isfinite(P), axis=1)]
    P = np.vstack([P, np.zeros((1, 3))])
    return Frames(t=tk, fps=fps, tracks=tuple(tracks), events=marks,
                  bounds=(P.min(0), P.max(0)), arms=tuple(drawn))
