"""The design page's Python objects on a bare Bokeh Document, changed as the browser
changes them (tests/tune_client.py): what the server does with values it did not offer,
file names, and what the page shows first. The same page in a real browser is
test_tune_page.py."""

import logging
import shutil
from importlib import resources

import numpy as np
import pytest
from tune_client import DocPage, change

from twodof.design import lqr_2dof
from twodof.tune import page as P

pytest.importorskip("bokeh", reason="the design page needs Bokeh")


@pytest.fixture
def work(tmp_path):
    w = tmp_path / "work"
    w.mkdir()
    return w


@pytest.fixture
def outside(tmp_path):
    """A folder beside the working folder with a scenario, a URDF and a controller file
    that would load if the page read them."""
    o = tmp_path / "elsewhere"
    o.mkdir()
    shutil.copy(resources.files("twodof.scenarios").joinpath("scara-regulation.toml"),
                o / "x.toml")
    from test_robots_chain import planar2_urdf

    from twodof import robots
    (o / "arm.urdf").write_text(planar2_urdf(robots.load("planar2", "nominal").params))
    return o


@pytest.fixture
def dp(work, monkeypatch):
    ran = []

    def no_run(self, name, j, inp, baseline):     # a simulation's thread, recorded only
        ran.append(name)
        self.doc.add_next_tick_callback(lambda: self._sim_text("recorded"))
    monkeypatch.setattr(P.Page, "_simulate", no_run)
    d = DocPage(work)
    d.simulated = ran
    return d


def table_3_1_shown(d):
    ctrl = lqr_2dof([1.0], [1.0, 0.0, 0.0], 1e11, 1e4)
    return all(np.array_equal(getattr(d.page.view.ctrl, n), getattr(ctrl, n))
               for n in ("h", "q", "k"))


# ------------------------------------------------------------------ values not offered

@pytest.mark.parametrize("key, value", [
    ("source", "robot joint "), ("robot", "/elsewhere/arm.urdf"), ("robot", "SCARA4"),
    ("joint", "5"), ("joint", "abc"), ("reference", "parabola"), ("poles", "../x"),
    ("a_bar", ""), ("baseline", "lqr"),
])
def test_a_choice_the_page_did_not_offer_is_a_message_and_the_design_stays(dp, key, value):
    assert table_3_1_shown(dp)
    n = dp.evaluation
    dp.set(key, value)
    assert "is not one of the choices this page offered" in dp.error
    assert table_3_1_shown(dp)               # the last good design stays
    assert "evaluation" in dp.page.readout.text and dp.evaluation == n + 1
    # the message stays until the value is put right, whatever else changes
    dp.set("rho", "1e10")
    assert "is not one of the choices" in dp.error
    dp.set(key, dp.page._offered[key][0])
    dp.set("rho", "1e11")
    assert dp.error == ""


def test_a_scenario_path_the_page_did_not_offer_is_not_run(dp, outside):
    dp.set("source", "robot joint")
    dp.set("scenario", str(outside / "x.toml"))
    dp.press("simulate")
    assert "not simulated" in dp.page.sim_msg.text and "not one of the choices" in \
        dp.page.sim_msg.text
    assert dp.simulated == []
    # options the browser set itself widen nothing: the page's own record decides
    dp.send(change(dp.w["scenario"], "options", [str(outside / "x.toml")]))
    dp.set("scenario", str(outside / "x.toml"))
    dp.press("simulate")
    assert dp.simulated == []
    dp.set("scenario", "scara-regulation")    # an offered one runs
    dp.press("simulate")
    assert dp.simulated == ["scara-regulation"]


def test_a_urdf_path_through_the_robot_choice_is_not_read(dp, outside, monkeypatch):
    read = []
    real = P.M.load_robot
    monkeypatch.setattr(P.M, "load_robot", lambda r: (read.append(r), real(r))[1])
    dp.set("source", "robot joint")
    dp.set("robot", str(outside / "arm.urdf"))
    assert "Robot (nominal model)" in dp.error and "not one of the choices" in dp.error
    assert not any("arm.urdf" in r for r in read)
    assert "elsewhere" not in dp.page.plant_label.text


def test_boxes_and_methods_not_offered_are_not_saved(dp, work):
    dp.set("digital", [0, 3])
    dp.set("save_path", "c.toml")
    dp.press("save")
    assert "not saved" in dp.page.save_msg.text and "box 3" in dp.page.save_msg.text
    dp.set("digital", [0])
    dp.set("method", "exec")
    dp.press("save")
    assert "not saved" in dp.page.save_msg.text and "not one of the choices" in \
        dp.page.save_msg.text
    assert list(work.iterdir()) == []


@pytest.mark.parametrize("value", [float("nan"), float("inf"), 1e308, -400.0])
def test_a_slider_value_no_slider_gives_is_a_message(dp, value):
    dp.set("log_rho", value)
    assert "is not a value the slider gives" in dp.error
    assert dp.w["rho"].value == "1e11" and table_3_1_shown(dp)


def test_a_value_of_the_wrong_type_is_refused_with_a_message(dp, caplog):
    with caplog.at_level(logging.WARNING):
        dp.set("log_rho", "abc")
        dp.set("digital", "x")
    assert "Refused a value from the browser" in dp.error
    assert dp.w["log_rho"].value == 11 and dp.w["digital"].active == [0]
    assert not any(r.exc_info for r in caplog.records)


def test_a_click_on_simulate_while_a_run_is_under_way_starts_none(dp, monkeypatch):
    import threading
    started, release = [], threading.Event()

    def run(self, *a):
        started.append(a)
        release.wait(60)
    monkeypatch.setattr(P.Page, "_simulate", run)
    dp.set("source", "robot joint")
    dp.press("simulate")
    assert dp.w["simulate"].disabled
    dp.press("simulate")                        # the browser can send a click anyway
    thread = dp.page._sim_thread
    release.set()
    thread.join(60)
    assert len(started) == 1


def test_a_text_longer_than_a_field_takes_is_a_message(dp):
    dp.set("num", "1 " * 5000)
    assert "more than the 4096 a field takes" in dp.error
    dp.set("num", "1")
    dp.set("observer", "-1 " * 30)
    assert "30 roots, more than the 21" in dp.error


# ------------------------------------------------------------------ file names

@pytest.mark.parametrize("name, message", [
    (".", "names a folder"), ("..", "names a folder"), ("", "give a file name"),
    ("sub/", "names a folder"), ("./", "names a folder"), ("sub/..", "names a folder"),
    ("sub", "names a folder"), ("/", "names a folder"), ("sub/.", "names a folder"),
    ("../work", "outside the working folder"), ("   ", "give a file name"),
])
def test_a_save_name_that_is_no_file_in_the_folder_is_a_message(dp, work, name, message):
    (work / "sub").mkdir()
    before = sorted(p.name for p in work.parent.iterdir())
    dp.set("save_path", name)
    dp.press("save")
    assert "not saved" in dp.page.save_msg.text and message in dp.page.save_msg.text
    assert sorted(p.name for p in work.parent.iterdir()) == before
    assert list((work / "sub").iterdir()) == [] and list(work.iterdir()) == [work / "sub"]
    dp.set("load_path", name)
    dp.press("load")
    assert "not loaded" in dp.page.save_msg.text


def test_the_digital_file_goes_beside_the_named_one(dp, work):
    (work / "sub").mkdir()
    dp.set("save_path", "sub/j.toml")
    dp.press("save")
    assert "saved" in dp.page.save_msg.text
    assert sorted(p.name for p in (work / "sub").iterdir()) == ["j-digital.toml", "j.toml"]


# ------------------------------------------------------------------ first contact

def test_baseline_legend_entries_are_shown_only_with_a_baseline(dp):
    items = dp.page._base_items
    assert len(items) == 4                       # |S|, |L|, y, y_d of the baseline
    assert all("baseline" in it.label.value for it in items)
    assert not any(it.visible for it in items)
    dp.set("baseline", "pid")
    assert all(it.visible for it in items)
    dp.set("baseline", "none")
    assert not any(it.visible for it in items)


def test_simulate_is_disabled_for_a_typed_plant_and_the_page_says_why(dp):
    assert dp.w["simulate"].disabled
    assert "choose Plant: robot joint" in dp.page.sim_msg.text
    dp.set("source", "robot joint")
    assert not dp.w["simulate"].disabled and dp.page.sim_msg.text == ""
    dp.set("source", "transfer function")
    assert dp.w["simulate"].disabled and "choose Plant: robot joint" in dp.page.sim_msg.text


def test_the_bad_input_message_sits_right_above_the_readout(dp):
    root = next(r for r in dp.doc.roots if r.name == "tune_readout")
    assert root.children == [dp.page.error, dp.page.readout]
    assert dp.page.error.width == dp.page.readout.width


# ------------------------------------------------------------------ the session bound

def test_past_the_bound_a_session_gets_the_busy_text_not_a_page(work):
    from bokeh.document import Document
    s = P.Sessions(1)
    d1, d2 = Document(), Document()
    assert P.build(d1, work, s) is not None and s.live == 1
    assert P.build(d2, work, s) is None
    assert "busy" in d2.roots[0].text and "1 pages at a time" in d2.roots[0].text
