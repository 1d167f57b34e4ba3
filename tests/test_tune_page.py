"""The design page in a real browser: `twodof tune` served in a subprocess, driven by
Playwright in headless Chromium (Debian's, /usr/bin/chromium; nothing is downloaded).

The quick loop (-m "not slow") keeps four of them (Tables 3.1 and 4.6, the slider, the
save); the rest are marked slow. Every number the page shows is compared with the library called directly for the same
inputs (lqr_2dof, analysis.loop, discretize), and Tables 3.1 and 4.6 with the printed
digits the report compares against (report/printed.toml).
"""

import os
import re
import shutil
import subprocess
import sys
import time
import tomllib
import urllib.request
from importlib import resources

import numpy as np
import pytest

from twodof import analysis as A
from twodof.ctrlfile import load_controller
from twodof.design import lqr_2dof
from twodof.control.digitize import discretize
from twodof.report.compare import compare
from twodof.tune import model as M

playwright = pytest.importorskip("playwright.sync_api", reason="playwright is not installed "
                                 "(pip install '.[test]')")
CHROMIUM = os.environ.get("TWODOF_CHROMIUM") or shutil.which("chromium") or \
    shutil.which("chromium-browser")
if not CHROMIUM:
    pytest.skip("no Chromium: apt-get install chromium (or set TWODOF_CHROMIUM to its path)",
                allow_module_level=True)

# what a sandboxed root session needs: no sandbox, no GPU, and no background connections
# (this machine's network is closed; Chromium's own update and sync calls would be refused)
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
        "--disable-background-networking", "--disable-component-update", "--disable-sync"]
PRINTED = tomllib.loads(resources.files("twodof.report").joinpath("printed.toml").read_text())


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    work = tmp_path_factory.mktemp("tune")
    # the server's log goes to a file: a pipe nobody reads would fill and block it
    err = open(tmp_path_factory.mktemp("tune-log") / "server.err", "w+")
    # the bound on live pages is test_tune_server's: here pages follow each other faster
    # than a closed one is let go (10 s), and the 9th would be answered "busy"
    p = subprocess.Popen([sys.executable, "-m", "twodof.cli", "tune", "--no-browser",
                          "--port", "0", "--dir", str(work), "--max-sessions", "200"], stdout=subprocess.PIPE,
                         stderr=err, text=True)
    line = p.stdout.readline()
    m = re.search(r"(http://\S+/)", line)
    if not m:
        p.kill()
        err.seek(0)
        pytest.fail(f"no URL from twodof tune: {line!r} {err.read()!r}")
    yield m.group(1), work, p
    p.terminate()
    p.wait(10)
    err.seek(0)
    log = err.read()
    err.close()
    assert "Traceback" not in log, log


@pytest.fixture(scope="module")
def browser():
    with playwright.sync_playwright() as pw:
        b = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS)
        yield b
        b.close()


@pytest.fixture
def page(server, browser):
    url = server[0]
    pg = browser.new_page(viewport={"width": 1500, "height": 1800})
    pg.goto(url)
    pg.locator("#evaluation").wait_for(timeout=60_000)
    yield pg
    pg.close()


def evaluation(pg) -> int:
    return int(pg.locator("#evaluation").inner_text())


def changed(pg, action, timeout=30.0):
    """Do `action` and wait for the page's next evaluation."""
    n = evaluation(pg)
    action()
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        try:
            if evaluation(pg) > n:
                return
        except (ValueError, playwright.Error):
            pass
        time.sleep(0.02)
    raise AssertionError(f"the page did not evaluate again within {timeout} s")


FILE_FIELDS = ("save_path", "load_path", "T")     # read when a button is pressed


def set_text(pg, key, value):
    box = pg.locator(f".tune-{key} input")
    box.fill(value)
    if key in FILE_FIELDS:
        box.press("Enter")
    else:
        changed(pg, lambda: box.press("Enter"))


def select(pg, key, value):
    box = pg.locator(f".tune-{key} select")
    if box.input_value() != value:          # choosing the shown option changes nothing
        changed(pg, lambda: box.select_option(value))


def wait_for(pg, elem_id, ok, timeout=60.0):
    """Wait until the text of `elem_id` satisfies `ok` (the page's state, not a delay)."""
    end = time.monotonic() + timeout
    text = None
    while time.monotonic() < end:
        try:
            text = shown(pg, elem_id)
            if ok(text):
                return text
        except playwright.Error:
            pass
        time.sleep(0.02)
    raise AssertionError(f"#{elem_id} did not reach the expected state: {text!r}")


def shown(pg, elem_id) -> str:
    return pg.locator(f"#{elem_id}").inner_text()


def coefficients(pg, name):
    return np.array([float(x) for x in shown(pg, f"coef-{name}").split(",")])


def shown_poles(pg):
    return np.array(sorted((complex(x.strip().replace(" ", "")) for x in
                            shown(pg, "poles").split(", ")), key=lambda z: (z.real, z.imag)))


def assert_page_is(pg, num, den, rho, sigma, **design):
    """Coefficients, ‖S‖∞, poles, margins and bandwidth on the page equal lqr_2dof +
    analysis for the same inputs."""
    ctrl = lqr_2dof(num, den, rho, sigma, **design)
    for n in ("h", "q", "k"):
        np.testing.assert_array_equal(coefficients(pg, n), getattr(ctrl, n))
    assert float(shown(pg, "S_inf")) == A.loop(ctrl).S_inf
    want = np.array(sorted(ctrl.closed_loop_poles, key=lambda z: (z.real, z.imag)))
    np.testing.assert_allclose(shown_poles(pg), want, rtol=1e-15)
    lp = A.loop(ctrl)
    mg = A.margins(lp)
    for key, v in (("gm", mg.gm), ("gm_lower", mg.gm_lower), ("pm", mg.pm),
                   ("bandwidth", M.bandwidth(lp))):
        txt = shown(pg, key)
        assert (txt == "∞") if v == float("inf") else float(txt) == pytest.approx(v, rel=1e-5), \
            (key, txt, v)
    obs = np.array(sorted(ctrl.observer_poles, key=lambda z: (z.real, z.imag)))
    got = np.array(sorted((complex(x.strip()) for x in shown(pg, "observer_poles").split(", ")
                           if x.strip()), key=lambda z: (z.real, z.imag)))
    np.testing.assert_allclose(got, obs, rtol=1e-15)
    return ctrl


def test_page_opens_with_the_double_integrator_of_table_3_1(page):
    ctrl = assert_page_is(page, [1.0], [1.0, 0.0, 0.0], 1e11, 1e4)
    pr = PRINTED["table_3_1"]
    for n in ("h", "q", "k"):
        shown_c = coefficients(page, n)
        assert all(compare(v, p).agrees for v, p in zip(shown_c, pr[n])), (n, shown_c, pr[n])
    # the report's S̄ row: the supremum, 1.7404, which the printed 1.7382 is below
    assert float(shown(page, "S_inf")) == pytest.approx(1.7403914822, abs=1e-9)
    assert ctrl.data.rho == 1e11


def test_moving_the_rho_slider_redesigns_to_what_lqr_2dof_gives(page):
    handle = page.locator(".tune-log_rho .noUi-handle")
    handle.focus()
    changed(page, lambda: handle.press("ArrowRight"))
    rho = float(page.locator(".tune-rho input").input_value())
    assert rho == pytest.approx(10 ** 11.05, rel=1e-5)    # one slider step, 0.05 decade
    assert_page_is(page, [1.0], [1.0, 0.0, 0.0], rho, 1e4)


def test_table_4_6_on_the_page_from_the_scara_joints(page):
    select(page, "source", "robot joint")
    pr = PRINTED["table_4_6"]
    for j in (1, 2):
        select(page, "joint", str(j))
        num, den, _ = M.robot_plant("scara4", j - 1)
        assert_page_is(page, num, den, 1e11, 1e4)
        for n in ("h", "q", "k"):
            c = coefficients(page, n)
            assert all(compare(v, p).agrees for v, p in zip(c, pr[f"{n}{j}"])), (j, n, c)


@pytest.mark.parametrize("field, text, message", [
    ("num", "1 1", "not coprime"),
    ("num", "1 0 0", "improper plant"),
    ("den", "1 x 0", "a(s): cannot parse 'x' as a number"),
    ("num", "1e300", "c(s): coefficient '1e300' is outside 1e-150..1e150"),
    ("rho", "-1", "rho must be finite and > 0"),
    ("observer", "3", "observer_roots"),
])
@pytest.mark.slow
def test_bad_input_shows_a_message_keeps_the_last_design_and_the_server_answers(
        page, server, field, text, message):
    before = shown(page, "S_inf")
    if field == "num":
        set_text(page, "den", "1 1 0")          # a = s (s + 1): c = s + 1 shares a factor
        before = shown(page, "S_inf")
    set_text(page, field, text)
    assert message in shown(page, "error_text")
    assert "last good design stays shown" in shown(page, "error_text")
    assert shown(page, "S_inf") == before
    with urllib.request.urlopen(server[0], timeout=10) as r:
        assert r.status == 200
    good = {"num": "1", "den": "1 0 0", "rho": "1e11", "observer": ""}[field]
    set_text(page, field, good)
    assert page.locator("#error_text").count() == 0


def test_save_writes_a_controller_file_and_its_digital_version_that_load(page, server):
    work = server[1]
    set_text(page, "save_path", "joint.toml")
    page.locator(".tune-save button").click()
    page.locator("#saved").wait_for(timeout=30_000)
    ctrl = lqr_2dof([1.0], [1.0, 0.0, 0.0], 1e11, 1e4)
    saved = load_controller(work / "joint.toml")
    for n in ("h", "q", "k"):
        np.testing.assert_array_equal(getattr(saved, n), getattr(ctrl, n))
    dig = load_controller(work / "joint-digital.toml")
    want = discretize(ctrl, 0.001, "tustin")
    assert dig.T == 0.001
    for n in ("h", "q", "k"):
        np.testing.assert_allclose(getattr(dig, n), getattr(want, n), rtol=1e-12)


@pytest.mark.slow
def test_save_refuses_a_path_outside_the_working_folder_and_a_foreign_file(page, server):
    work = server[1]
    set_text(page, "save_path", "../outside.toml")
    page.locator(".tune-save button").click()
    page.get_by_text("outside the working folder").wait_for(timeout=30_000)
    assert not (work.parent / "outside.toml").exists()
    (work / "notes.toml").write_text("my own notes\n")
    set_text(page, "save_path", "notes.toml")
    page.locator(".tune-save button").click()
    page.get_by_text("not saved").wait_for(timeout=30_000)
    assert (work / "notes.toml").read_text() == "my own notes\n"


@pytest.mark.slow
def test_loading_a_saved_design_puts_its_plant_and_weights_on_the_page(page, server):
    work = server[1]
    from twodof.ctrlfile import save_controller
    ctrl = lqr_2dof([2.0], [3.0, 0.0, 5.0], 1e9, 1e3)
    save_controller(ctrl, work / "other.toml")
    set_text(page, "load_path", "other.toml")
    changed(page, lambda: page.locator(".tune-load button").click())
    assert page.locator(".tune-rho input").input_value() == "1000000000.0"
    assert_page_is(page, [2.0], [3.0, 0.0, 5.0], 1e9, 1e3)


@pytest.mark.slow
def test_simulate_runs_the_scara_scenario_with_the_pages_weights(page):
    select(page, "source", "robot joint")
    page.locator(".tune-scenario select").select_option("scara-regulation")
    page.locator(".tune-simulate button").click()
    page.locator("#simulated").wait_for(timeout=600_000)
    text = shown(page, "simulated")
    assert "scara-regulation" in text and "2dof: stable" in text
    # the page's weights were the ones simulated: a run of the scenario with them agrees
    from twodof.sim import scenario as S
    scn = S.load_scenario("scara-regulation")
    res = S.simulate(scn, "2dof")
    want = np.nanmax(np.abs(np.asarray(res.e)), axis=0)
    got = [float(x) for x in text.split("max |e| per joint: ")[1].split(";")[0].split(", ")]
    np.testing.assert_allclose(got, want, rtol=2e-3)


@pytest.mark.slow
def test_a_urdf_of_ones_own_gives_the_joint_model_of_the_same_arm(page, server):
    from test_robots_chain import planar2_urdf

    from twodof import robots
    from twodof.linearize import joint_models
    pytest.importorskip("pinocchio", reason="URDF robots need the urdf extra")
    work = server[1]
    (work / "arm.urdf").write_text(planar2_urdf(robots.load("planar2", "nominal").params))
    select(page, "source", "robot joint")
    # each change waits for its own evaluation: the URDF's joints are offered by the
    # evaluation after the file's name, and a joint chosen before it would be reset
    changed(page, lambda: page.locator(".tune-robot select").select_option("URDF file…"))
    set_text(page, "urdf", "arm.urdf")
    wait_for(page, "plant_label", lambda t: t.startswith("arm.urdf joint 1"))
    select(page, "joint", "2")
    wait_for(page, "plant_label", lambda t: t.startswith("arm.urdf joint 2"))
    num, den, label = M.robot_plant(str(work / "arm.urdf"), 1)
    # the hand-written planar2 kernel's joint model (4.6), independent of the URDF route,
    # with the URDF's standard gravity 9.81 m/s² (planar2's parameter file has 9.8)
    ref = joint_models(robots.load("planar2", {"g": 9.81}))[1]
    np.testing.assert_allclose(den, ref.den, rtol=1e-9)
    assert_page_is(page, num, den, 1e11, 1e4)
    # the label names the file as the user did, not by the server's absolute path
    assert shown(page, "plant_label") == label.replace(f"{work}/", "")
    assert shown(page, "plant_label").startswith("arm.urdf joint 2 (q2)")


@pytest.mark.parametrize("argv, message", [
    (["--dir", "no-such-folder"], "is not a directory"),
    (["--port", "70000"], "--port must be 1..65535"),
])
@pytest.mark.slow
def test_tune_cli_errors_are_one_line_exit_2(argv, message):
    p = subprocess.run([sys.executable, "-m", "twodof.cli", "tune", "--no-browser", *argv],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert p.stderr.count("\n") == 1 and message in p.stderr, p.stderr


@pytest.mark.slow
def test_tune_refuses_a_port_in_use_with_one_line(server):
    port = re.search(r":(\d+)/", server[0]).group(1)
    p = subprocess.run([sys.executable, "-m", "twodof.cli", "tune", "--no-browser", "--port",
                        port], capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "cannot listen on" in p.stderr, p.stderr
    assert p.stderr.count("\n") == 1


@pytest.mark.slow
def test_ctrl_c_stops_the_server_with_the_interrupted_line(tmp_path):
    import signal
    p = subprocess.Popen([sys.executable, "-m", "twodof.cli", "tune", "--no-browser", "--port",
                          "0", "--dir", str(tmp_path)], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    assert "http://127.0.0.1:" in p.stdout.readline()
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=30)
    assert p.returncode == 130 and err.strip() == "twodof: interrupted", err


@pytest.mark.parametrize("choices, design", [
    ({"reference": "ramp"}, dict(reference="ramp")),
    ({"reference": "sine", "w0": "5"}, dict(reference="sine", w0=5.0)),
    ({"poles": "separate", "delta_r": "1 20"}, dict(poles="separate", delta_r=[1, 20])),
    ({"sigma": "1000"}, {}),
    ({"observer": "-30"}, dict(observer_roots=[-30.0])),
])
@pytest.mark.slow
def test_every_design_choice_on_the_page_is_the_one_lqr_2dof_gets(page, choices, design):
    for key, value in choices.items():
        if key in ("reference", "poles"):
            select(page, key, value)
        else:
            set_text(page, key, value)
    sigma = float(choices.get("sigma", 1e4))
    assert_page_is(page, [1.0], [1.0, 0.0, 0.0], 1e11, sigma, **design)


@pytest.mark.slow
def test_the_pid_baseline_shown_is_the_rule_of_the_model(page):
    select(page, "baseline", "pid")
    v = M.evaluate(M.Inputs(num=(1.0,), den=(1.0, 0.0, 0.0), rho=1e11, sigma=1e4,
                            baseline="pid"))
    bm = v.baseline["margins"]
    S_txt, pm_txt = shown(page, "baseline").rstrip("°").split(", ")
    assert float(S_txt) == pytest.approx(bm.S_inf, rel=1e-5)
    assert float(pm_txt.rstrip("°")) == pytest.approx(bm.pm, rel=1e-5)


@pytest.mark.slow
def test_a_baseline_the_rule_cannot_tune_is_a_note_and_the_design_stands(page):
    set_text(page, "den", "1 0 0 0")
    select(page, "baseline", "pd")
    assert page.locator("#error_text").count() == 0
    assert "no PD baseline for this plant" in shown(page, "baseline")
    assert_page_is(page, [1.0], [1.0, 0.0, 0.0, 0.0], 1e11, 1e4)


@pytest.mark.parametrize("design", [dict(reference="sine", w0=5.0),
                                    dict(poles="separate", delta_r=[1.0, 20.0]),
                                    dict(observer_roots=[-30.0])])
@pytest.mark.slow
def test_load_restores_every_choice_of_the_design(page, server, design):
    from twodof.ctrlfile import save_controller
    ctrl = lqr_2dof([1.0], [1.0, 0.0, 0.0], 1e11, 1e4, **design)
    name = f"d{abs(hash(str(design))) % 10 ** 6}.toml"
    save_controller(ctrl, server[1] / name)
    set_text(page, "load_path", name)
    changed(page, lambda: page.locator(".tune-load button").click())
    assert "the page shows it" in shown(page, "file_msg")
    for n in ("h", "q", "k"):
        np.testing.assert_array_equal(coefficients(page, n), getattr(ctrl, n))


@pytest.mark.slow
def test_save_from_a_robot_joint_writes_that_joints_design(page, server):
    select(page, "source", "robot joint")
    select(page, "joint", "2")
    set_text(page, "save_path", "scara-j2.toml")
    page.locator(".tune-save button").click()
    page.locator("#saved").wait_for(timeout=30_000)
    num, den, _ = M.robot_plant("scara4", 1)
    saved = load_controller(server[1] / "scara-j2.toml")
    ctrl = lqr_2dof(num, den, 1e11, 1e4)
    for n in ("h", "q", "k"):
        np.testing.assert_array_equal(getattr(saved, n), getattr(ctrl, n))


@pytest.mark.slow
def test_save_refuses_a_symlink_and_says_what_a_partial_save_wrote(page, server):
    work = server[1]
    (work / "target.toml").write_text("mine\n")
    (work / "lnk.toml").symlink_to(work / "target.toml")
    set_text(page, "save_path", "lnk.toml")
    page.locator(".tune-save button").click()
    page.get_by_text("not saved").wait_for(timeout=30_000)
    assert (work / "target.toml").read_text() == "mine\n"
    (work / "half-digital.toml").write_text("someone else's\n")
    set_text(page, "save_path", "half.toml")
    page.locator(".tune-save button").click()
    page.locator("#file_msg", has_text="half-digital.toml").wait_for(timeout=30_000)
    msg = shown(page, "file_msg")
    assert "half-digital.toml" in msg and "(written: " in msg and "half.toml" in msg


@pytest.mark.slow
def test_save_while_the_page_shows_an_error_saves_nothing(page, server):
    set_text(page, "rho", "-1")
    set_text(page, "save_path", "during-error.toml")
    page.locator(".tune-save button").click()
    page.get_by_text("not saved: the page shows an error").wait_for(timeout=30_000)
    assert not (server[1] / "during-error.toml").exists()


@pytest.mark.slow
def test_a_nul_byte_in_a_file_name_is_a_message(page):
    set_text(page, "save_path", "a\x00b.toml")
    page.locator(".tune-save button").click()
    page.get_by_text("cannot hold a NUL character").wait_for(timeout=30_000)


def set_model(pg, name, attr, value):
    """Set a model's property in the browser as a script there could (BokehJS sends it to
    the server as the widget's change): any value, not only the choices offered."""
    pg.evaluate("([name, attr, value]) => { Bokeh.documents[0].get_model_by_name(name)[attr] "
                "= value; }", [name, attr, value])


@pytest.mark.slow
def test_a_scenario_or_robot_the_page_did_not_offer_is_refused(page, server, tmp_path):
    from test_robots_chain import planar2_urdf

    from twodof import robots
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    shutil.copy(resources.files("twodof.scenarios").joinpath("scara-regulation.toml"),
                elsewhere / "x.toml")
    (elsewhere / "arm.urdf").write_text(planar2_urdf(robots.load("planar2", "nominal").params))
    select(page, "source", "robot joint")
    set_model(page, "scenario", "value", str(elsewhere / "x.toml"))
    page.locator(".tune-simulate button").click()
    page.locator("#sim_refused").wait_for(timeout=30_000)
    assert "not one of the choices this page offered" in shown(page, "sim_refused")
    # a URDF outside the folder, given as the robot choice rather than as the URDF file
    before = shown(page, "S_inf")
    changed(page, lambda: set_model(page, "robot", "value", str(elsewhere / "arm.urdf")))
    assert "not one of the choices this page offered" in shown(page, "error_text")
    assert shown(page, "S_inf") == before and "arm.urdf" not in shown(page, "plant_label")
    with urllib.request.urlopen(server[0], timeout=10) as r:
        assert r.status == 200


@pytest.mark.slow
def test_the_bad_input_message_is_right_above_the_readout(page):
    set_text(page, "rho", "-1")
    msg = page.locator("#error_text").bounding_box()
    # the readout's first line: "evaluation N failed"
    out = page.locator("#evaluation").evaluate(
        "e => { const r = e.parentElement.getBoundingClientRect(); "
        "return {x: r.x, y: r.y, width: r.width, height: r.height}; }")
    # the same column, the message's last line right above the readout's first
    assert abs(msg["x"] - out["x"]) < 10, (msg, out)
    assert 0 <= out["y"] - (msg["y"] + msg["height"]) < 20, (msg, out)
    set_text(page, "rho", "1e11")
