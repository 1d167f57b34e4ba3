"""Opening and playing an animation file (twodof.viz) in headless Chromium.

The files of `twodof simulate --animate`: planar-rigid (2DOF, PD, PID and the reference,
10 s at 1 kHz shown at 60 frames/s) and ur5-pick (the same, with the UR5's meshes). Per
file, in Debian's headless Chromium (Playwright, software WebGL: SwiftShader, no GPU):

* size of the file, and the time to write it from the results (min / median);
* open: from navigation to the player's first frame drawn (performance.now() at ready);
* play: the animation played in real time; per frame, the player's work (the arms moved,
  the readout updated, the scene rendered and gl.finish() waited for) and the interval
  between frames (the display's 60 Hz when the work fits);
* baseline, the same session and page: the scene rendered each frame without moving
  anything (three.js's render of this scene alone), the cost the player adds to;
* and the UR5 file with the URDF's visual meshes as Pinocchio loads them (95,672
  triangles, what meshcat's MeshcatVisualizer sends), not simplified: what the
  simplification (twodof.viz.mesh) buys.

    python bench/animation.py [--seconds S] [--rounds N]
"""

from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np
from _timing import timed

from twodof.sim.scenario import build_plant, load_scenario, simulate
from twodof.viz import geometry as G
from twodof.viz import write_animation

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
VIEW = {"width": 1280, "height": 720}


def files(out: Path, rounds: int):
    made = []
    for name, cell in (("planar-rigid", None), ("ur5-pick", None), ("ur5-pick", 0.0)):
        scn = load_scenario(name)
        runs = simulate(scn, "all")
        robot = build_plant(scn)
        label = name if cell is None else f"{name}, full meshes (as Pinocchio loads them)"
        path = out / f"{name}{'' if cell is None else '-full'}.html"
        keep = G.MESH_CELL
        G.MESH_CELL = G.MESH_CELL if cell is None else cell
        G._load_visuals.cache_clear()
        try:
            lo, med, _ = timed(lambda: write_animation(path, runs, robot, scn.events,
                                                       title=scn.title), rounds)
        finally:
            G.MESH_CELL = keep
            G._load_visuals.cache_clear()
        made.append((label, path, lo, med))
    return made


def ms(v):
    v = np.asarray(v, float)
    return f"{v.min():6.1f} / {np.median(v):6.1f}"


def browse(path: Path, seconds: float, rounds: int):
    from playwright.sync_api import sync_playwright
    chromium = shutil.which("chromium") or shutil.which("chromium-browser")
    opened, work, interval, base = [], [], [], []
    with sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=chromium, args=ARGS)
        for _ in range(rounds):
            pg = b.new_page(viewport=VIEW)
            pg.goto(path.as_uri())
            pg.wait_for_function("window.twodof && window.twodof.ready", timeout=120_000)
            opened.append(pg.evaluate("twodof.readyAt"))
            for render_only, into in ((False, None), (True, base)):
                pg.evaluate(f"twodof.setFrame(0); twodof.measure(true, {str(render_only).lower()});"
                            " twodof.play()")
                pg.wait_for_timeout(1000 * seconds)
                pg.evaluate("twodof.pause()")
                st = pg.evaluate("twodof.stats()")
                if into is None:
                    work.extend(st["work"][1:])
                    interval.extend(st["interval"])
                else:
                    into.extend(st["work"][1:])
            pg.close()
        b.close()
    return opened, work, interval, base


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=4.0, help="played per round (s)")
    ap.add_argument("--rounds", type=int, default=3)
    a = ap.parse_args()
    out = Path(tempfile.mkdtemp())
    print(f"headless Chromium {VIEW['width']}x{VIEW['height']}, software WebGL; "
          f"{a.rounds} rounds, {a.seconds:g} s played each; ms, min / median; load average "
          f"{os.getloadavg()[0]:.1f} on {os.cpu_count()} CPUs")
    for name, path, lo, med in files(out, a.rounds):
        opened, work, interval, base = browse(path, a.seconds, a.rounds)
        print(f"{name}: {path.stat().st_size / 1e6:.2f} MB, written in {1e3 * lo:.0f} / "
              f"{1e3 * med:.0f} ms")
        print(f"  open to first frame    {ms(opened)}")
        print(f"  frame work (player)    {ms(work)}   ({len(work)} frames)")
        print(f"  frame interval         {ms(interval)}")
        print(f"  baseline: render only  {ms(base)}   player / baseline (medians) "
              f"{np.median(work) / np.median(base):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
