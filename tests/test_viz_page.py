"""The animation files in a real browser: Playwright drives Debian's headless Chromium
(/usr/bin/chromium, software WebGL; nothing is downloaded) on files opened from disk.

Where the arm is drawn is checked against kinematics computed here, not by twodof.viz:
the planar robot's (4.1) end point (``Planar2.forward_kinematics``) and its elbow
l1 (cos q1, sin q1) by hand, the SCARA's printed (A.1) by hand, the UR5's joint frames and
flange by Pinocchio. The page shows a red dot at one joint or the flange (its test hook
``twodof.probe``, placed by the body frames the animation moves), the test finds the dot's
pixels in a screenshot and compares their centre with the point projected through the
camera matrices the page reports. Time runs on Playwright's virtual clock.
"""

import io
import os
import shutil

import numpy as np
import pytest

from twodof.sim.scenario import load_scenario, simulate

playwright = pytest.importorskip("playwright.sync_api", reason="playwright is not installed "
                                 "(pip install '.[test]')")
pytest.importorskip("meshcat", reason="the viz extra is not installed (pip install '.[viz]')")
from PIL import Image  # noqa: E402  (matplotlib's dependency)

from twodof.viz import write_animation  # noqa: E402

CHROMIUM = os.environ.get("TWODOF_CHROMIUM") or shutil.which("chromium") or \
    shutil.which("chromium-browser")
if not CHROMIUM:
    pytest.skip("no Chromium: apt-get install chromium (or set TWODOF_CHROMIUM to its path)",
                allow_module_level=True)

# as tests/test_tune_page.py: no sandbox, no GPU (WebGL falls back to SwiftShader), no
# background connections
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
VIEW = {"width": 1000, "height": 640}
#: px: the dot's centre against the projected point; measured at most 0.22 px (median
#: 0.11) over the planar, SCARA and flexible files, a frame's motion at 1 s is ~3 px
PX = 1.0

SCENARIOS = {"planar": "planar-rigid", "scara": "scara-regulation", "flexible": "planar-flexible",
             "ur5": "ur5-pick"}


@pytest.fixture(scope="module")
def browser():
    with playwright.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


_made = {}


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """kind -> (file, scenario, runs, robot), each simulated and written once."""
    out = tmp_path_factory.mktemp("viz")

    def make(kind):
        if kind not in _made:
            scn = load_scenario(SCENARIOS[kind])
            runs = simulate(scn, "all", on_diverge="mark")
            robot = scn.robot.load("real")
            path = write_animation(out / f"{kind}.html", runs, robot, scn.events,
                                   title=scn.title)
            _made[kind] = (path, scn, runs, robot)
        return _made[kind]
    yield make
    _made.clear()


class Opened:
    """A page with what it requested and every error it logged."""

    def __init__(self, browser, path, clock=False):
        self.page = browser.new_page(viewport=VIEW)
        self.url = path.as_uri()
        self.requests, self.errors = [], []
        self.page.on("request", lambda r: self.requests.append(r.url))
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        self.page.on("console", lambda m: self.errors.append(m.text)
                     if m.type == "error" else None)
        if clock:                  # installed before the page's scripts, then held still:
            self.page.clock.install(time=0)         # only run_for moves it
        self.page.goto(self.url)
        if clock:
            self.page.clock.pause_at(1000)
        assert self.page.evaluate("window.twodof && window.twodof.ready") is True

    def ev(self, expr, arg=None):
        return self.page.evaluate(expr, arg)

    def image(self) -> np.ndarray:
        return np.asarray(Image.open(io.BytesIO(self.page.screenshot())).convert("RGB"),
                          dtype=int)

    def dot(self, track, point):
        """The centre (x, y) of the probe's red dot, CSS px."""
        self.ev("([t, p]) => twodof.probe(t, p)", [track, point])
        img = self.image()
        self.ev("twodof.probe(null)")
        red = (img[..., 0] > 200) & (img[..., 1] < 70) & (img[..., 2] < 70)
        assert red.sum() >= 8, f"no dot drawn for track {track} point {point}"
        ys, xs = np.nonzero(red)
        return np.array([xs.mean() + 0.5, ys.mean() + 0.5])

    def project(self, p):
        """A base-frame point (m) on the page through the page's own camera matrices."""
        cam = self.ev("twodof.camera()")
        V = np.array(cam["view"]).reshape(4, 4).T            # three.js: column-major
        P = np.array(cam["projection"]).reshape(4, 4).T
        c = P @ V @ np.append(np.asarray(p, float), 1.0)
        ndc = c[:3] / c[3]
        return np.array([cam["left"] + (ndc[0] + 1) / 2 * cam["width"],
                         cam["top"] + (1 - ndc[1]) / 2 * cam["height"]])

    def close(self):
        self.page.close()
        assert not self.errors, self.errors
        assert set(self.requests) == {self.url}, \
            f"requests besides the file itself: {set(self.requests) - {self.url}}"


# ---------------------------------------------------------------- kinematics, not twodof.viz

def planar_points(robot, q):
    """Joint 1, the elbow l1 (cos q1, sin q1) and the end point of (4.1) as the view draws
    the vertical plane: the dissertation's (x, y) is (x, 0, y)."""
    l1 = robot.params["l1"]
    x, y = robot.forward_kinematics(q)
    return {0: np.zeros(3), 1: np.array([l1 * np.cos(q[0]), 0.0, l1 * np.sin(q[0])]),
            "flange": np.array([x, 0.0, y])}


def scara_points(robot, q):
    """(A.1) as printed: the tool at (l1 c1 + l2 c12, l1 s1 + l2 s12, d0 - d3); joint 1's
    axis meets link 1 at (0, 0, d0), joint 2's at (l1 c1, l1 s1, d0); joints 3 and 4 act
    at the tool point."""
    p = robot.params
    l1, l2, d0 = p["l1"], p["l2"], p["d0"]
    t1, t12 = q[0], q[0] + q[1]
    tool = np.array([l1 * np.cos(t1) + l2 * np.cos(t12), l1 * np.sin(t1) + l2 * np.sin(t12),
                     d0 - q[2]])
    return {0: np.array([0.0, 0.0, d0]), 1: np.array([l1 * np.cos(t1), l1 * np.sin(t1), d0]),
            2: tool, 3: tool, "flange": tool}


def pinocchio_points(robot, q):
    """The joint frames' origins and the flange frame by Pinocchio, from the URDF file."""
    import pinocchio as pin
    model = pin.buildModelFromUrdf(robot.source)
    data = model.createData()
    pin.framesForwardKinematics(model, data, np.asarray(q, float))
    out = {i: np.array(data.oMi[i + 1].translation) for i in range(robot.n)}
    out["flange"] = np.array(data.oMf[model.getFrameId(robot.flange)].translation)
    return out


POINTS = {"planar": planar_points, "flexible": lambda rob, q: planar_points(rob.rigid, q),
          "scara": scara_points, "ur5": pinocchio_points}


def sample(res, t, name="q"):
    """The recorded sample nearest to t (s)."""
    k = int(np.argmin(np.abs(res.t - t)))
    assert abs(res.t[k] - t) <= 0.5e-3
    arr = res.r if name == "r" else res.extra["qM"] if name == "qM" else res.q
    return arr[k]


def assert_drawn_at(op, kind, made_kind, t, everything=True):
    """Every joint and the flange of the first arm (only its flange unless `everything`),
    and the flange of every other arm (controllers, rotors, the reference), where the
    kinematics put them at time t; an arm whose run diverged before t is not drawn."""
    _, scn, runs, robot = made_kind
    roles = op.ev("twodof.roles")
    results = list(runs.values())
    arms, r = [], 0
    for i, role in enumerate(roles):                 # the page's order: each run, its rotor
        if role == "robot":
            arms.append((i, results[r], "q"))
            r += 1
        elif role == "rotor":
            arms.append((i, results[r - 1], "qM"))
        else:
            arms.append((i, results[0], "r"))
    assert r == len(results)
    live = [a for a in arms if not ("diverged_at" in a[1].meta and a[2] != "r"
                                    and t >= a[1].meta["diverged_at"][0])]
    for n, (i, res, name) in enumerate(live):
        pts = POINTS[kind](robot, sample(res, t, name))
        for key in (list(pts) if n == 0 and everything else ["flange"]):
            got, want = op.dot(i, key), op.project(pts[key])
            assert np.hypot(*(got - want)) <= PX, (i, name, key, t, got, want)


def at_time(op, t):
    op.ev("(t) => twodof.setTime(t)", t)
    assert op.ev("twodof.time") == pytest.approx(t, abs=1e-9)


# ---------------------------------------------------------------- the tests

@pytest.mark.parametrize("kind", ["planar", "scara", "flexible"])
def test_each_arm_is_drawn_where_its_kinematics_put_it_at_0_1_and_2_s(browser, made, kind):
    m = made(kind)
    op = Opened(browser, m[0])
    for t in (0.0, 1.0, 2.0):           # at rest, the fastest point of the move, its end
        at_time(op, t)
        assert_drawn_at(op, kind, m, t)
    op.close()


@pytest.mark.slow
def test_the_ur5_with_its_meshes_is_drawn_where_pinocchio_puts_it_at_0_1_and_2_s(browser, made):
    m = made("ur5")
    assert m[0].stat().st_size <= 10_000_000                # issue 26: <= 10 MB with meshes
    op = Opened(browser, m[0])
    assert op.ev("twodof.viewer.scene.getObjectByName('arm0').children.length") == 6
    for t in (0.0, 1.0, 2.0):
        at_time(op, t)
        assert_drawn_at(op, "ur5", m, t)
    op.close()


def test_a_variant_of_other_lengths_is_drawn_with_its_own_lengths(browser, tmp_path):
    """A sweep's worst variant beside the nominal: the variant's flange where its own
    (4.1) puts it, the nominal's where the nominal's does, in one file."""
    scn = load_scenario("planar-rigid")
    runs = {"nominal": simulate(scn, "pd"),
            "variant": simulate(scn, "pd", params={"l1": 1.3, "l2": 0.6})}
    rob = {"nominal": scn.robot.load("real"),
           "variant": scn.robot.load("real").with_params(l1=1.3, l2=0.6)}
    path = write_animation(tmp_path / "pair.html", runs, rob, scn.events)
    op = Opened(browser, path)
    at_time(op, 1.0)
    for i, name in enumerate(runs):
        want = op.project(planar_points(rob[name], sample(runs[name], 1.0))["flange"])
        assert np.hypot(*(op.dot(i, "flange") - want)) <= PX, name
    op.close()


def test_the_planar_file_is_under_2_mb_with_60_frames_per_second(made):
    path, scn, runs, _ = made("planar")
    assert path.stat().st_size <= 2_000_000
    assert scn.duration == 10.0 and scn.dt == 1e-3
    text = path.read_text()
    assert text.count("<script") == 3 and "src=" not in text.split("twodof-data")[0][-3000:]


def test_the_canvas_draws_every_arm_and_the_legend_hides_it(browser, made):
    """Unticking an arm in the legend changes thousands of pixels (it was drawn); with every
    arm unticked the arms' pixels are gone."""
    op = Opened(browser, made("planar")[0])
    at_time(op, 2.0)
    boxes = op.page.locator("#twodof-arms input[type=checkbox]")
    n = boxes.count()
    assert n == 4                             # 2DOF, PD, PID, the reference
    full = op.image()
    assert len(np.unique(full.reshape(-1, 3), axis=0)) > 200          # not a blank canvas
    for k in range(n):
        boxes.nth(k).uncheck()
    empty = op.image()
    for k in range(n):
        boxes.nth(k).check()
        one = op.image()
        assert np.sum(np.any(np.abs(one - empty) > 24, axis=-1)) > 500, f"arm {k} not drawn"
        boxes.nth(k).uncheck()
    op.close()


def test_play_moves_the_arm_along_the_run_on_the_virtual_clock(browser, made):
    m = made("planar")
    op = Opened(browser, m[0], clock=True)
    start = op.dot(0, "flange")
    op.page.click("#twodof-play")
    op.page.clock.run_for(2000)
    t = op.ev("twodof.time")
    assert abs(t - 2.0) <= 1.5 / 60                # the frame of the last tick before 2 s
    assert op.ev("twodof.playing") is True
    assert op.page.locator("#twodof-clock").inner_text().startswith(f"t = {t:.2f} s")
    assert np.hypot(*(op.dot(0, "flange") - start)) > 50
    assert_drawn_at(op, "planar", m, t, everything=False)
    op.page.click("#twodof-play")                 # pause: the clock runs, the arm stays
    op.page.clock.run_for(1000)
    assert op.ev("twodof.time") == t and op.ev("twodof.playing") is False
    op.page.click("#twodof-play")
    op.ev("twodof.setTime(9.5)")                  # near the end; it plays on and stops there
    op.page.clock.run_for(1000)
    assert op.ev("twodof.time") == pytest.approx(10.0) and op.ev("twodof.playing") is False
    op.close()


def test_scrubbing_the_time_bar_moves_the_arm_to_that_time(browser, made):
    m = made("planar")
    op = Opened(browser, m[0])
    bar = op.page.locator("#twodof-time")
    box = bar.bounding_box()
    before = op.dot(0, "flange")
    bar.click(position={"x": 0.15 * box["width"], "y": box["height"] / 2})
    k = op.ev("twodof.frame")
    frames = op.ev("twodof.frames")
    assert frames == 601                          # 10 s at 60 frames/s, both ends
    assert abs(k / (frames - 1) - 0.15) < 0.03 and k > 0
    t = op.ev("twodof.time")
    assert t == pytest.approx(k / 60, abs=1e-6)
    assert np.hypot(*(op.dot(0, "flange") - before)) > 20
    assert_drawn_at(op, "planar", m, t, everything=False)
    bar.press("ArrowRight")                       # the focused slider steps one frame
    assert op.ev("twodof.frame") == k + 1
    op.close()


def test_the_events_are_marked_on_the_time_bar_and_shown_on_the_arm(browser, made):
    """planar-rigid: a 0.6 kg load at 4 s (a payload on the flange from then on), a
    disturbance at 6 s (an arrow at each joint from then on)."""
    op = Opened(browser, made("planar")[0])
    marks = op.page.locator(".twodof-mark")
    assert marks.count() == 2
    assert "load" in marks.nth(0).inner_text() and "disturbance" in marks.nth(1).inner_text()
    x = [marks.nth(i).bounding_box()["x"] for i in range(2)]
    bar = op.page.locator("#twodof-marks").bounding_box()
    assert [(v - bar["x"]) / bar["width"] for v in x] == pytest.approx([0.4, 0.6], abs=0.01)
    seen = """() => { const s = []; twodof.viewer.scene.getObjectByName("arm0").traverseVisible(
        (o) => { if (o.isMesh) s.push(o.geometry.type); }); return s; }"""
    for t, payload, arrows in ((3.9, 0, 0), (4.0, 1, 0), (6.0, 1, 2), (9.9, 1, 2)):
        at_time(op, t)
        kinds = op.ev(seen)
        assert kinds.count("SphereGeometry") == payload, t
        assert kinds.count("TorusGeometry") == arrows, t
    op.close()


def test_the_page_makes_no_request_even_without_its_content_security_policy(browser, made,
                                                                          tmp_path):
    """Opened() fails a page that requests anything but itself; the policy blocks requests
    before they are made, so the same page without it is opened too and played."""
    text = made("planar")[0].read_text()
    head, csp, rest = text.partition('<meta http-equiv="Content-Security-Policy"')
    assert csp
    bare = tmp_path / "bare.html"
    bare.write_text(head + rest.split(">", 1)[1])
    op = Opened(browser, bare, clock=True)
    op.page.click("#twodof-play")
    op.page.clock.run_for(1000)
    assert op.ev("twodof.time") > 0.9
    op.close()

