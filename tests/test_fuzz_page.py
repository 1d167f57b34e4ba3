"""Fuzzing the design page: every widget fed values the server did not offer.

The page's Python objects on a bare Bokeh Document get the changes a browser (or a script
in it) could send — through ``doc.apply_json_patch``, the server's own path for a
PATCH-DOC — with values of the wrong type, paths, huge and non-finite numbers, NUL bytes,
choices of other widgets, options and ranges rewritten, and presses of Save, Load and
Simulate. Seeded and capped by a count of cases (TWODOF_FUZZ_PAGE, 300 by default, 10-25 s;
TWODOF_FUZZ_PAGE_SEED for another seed), not by time. Each case must end in a message on
the page or in a normal design (the one the inputs shown give), with nothing raised, no
internal error, no file read or written outside the working folder, no simulation of a
scenario the page did not offer; after all of them the page designs Table 3.1 again. A
dozen of the same kind of values go through a real server's WebSocket, whose log must
hold no traceback.
"""

import logging
import os
import random
import shutil
from importlib import resources

import numpy as np
import pytest
from tune_client import DocPage, change, click

from twodof.design import lqr_2dof
from twodof.tune import page as P
from twodof.tune.browser import RIGID

pytest.importorskip("bokeh", reason="the design page needs Bokeh")

CASES = int(os.environ.get("TWODOF_FUZZ_PAGE", "300"))
SEED = int(os.environ.get("TWODOF_FUZZ_PAGE_SEED", "23"))


def string_values(out):
    return [str(out / "x.toml"), str(out / "arm.urdf"), str(out / "c.toml"),
            "../elsewhere/x.toml", "../elsewhere/arm.urdf", "/etc/passwd", "/dev/zero",
            "/proc/self/environ", "fifo.toml", "fifo.urdf", "link.toml", "link.urdf", ".",
            "..", "", " ", "sub/", "sub", "./", "a\x00b", "\x00", "x" * 100_000, "1 " * 3000,
            "nan", "inf", "-inf", "1e309", "1e-400", "-1", "0", "5", "99", "1e308", "1e-308",
            "1e150",
            P.URDF_CHOICE, P.NO_SCENARIO, "scara4 ", "SCARA4", "robot joint",
            "transfer function", "sine", "ramp", "separate", "lcm", "pd", "pid", "zoh",
            "matched", "scara-regulation", "planar-rigid", "ur5-pick", "planar-flexible",
            "arm.urdf", "ok.toml", "c.toml", "sub/c.toml", "\u202e.toml", "😀",
            "<script>alert(1)</script>", "1+2j", "-30+5j -30-5j", "[1, 2, 3]", "1,,2",
            "1e11", "-30", "-30 -40", "1 1", "1 0 0", "1 2 3 4 5", "0 0", "2", "1e4",
            "0.001", "1e-9", "panda", "ur10", "URDF file", "(no shipped scenario)"]


NUMBERS = [float("nan"), float("inf"), float("-inf"), 1e308, -1e308, 0.0, -0.0, 5e-324,
           2.0 ** 53 + 1, 1e20, 11.05, 3.0, -5.0, 300.0, -300.0, 301.0]
RAW = [None, True, False, [], [1, 2], {}, {"a": 1}, [0, 0, 0], [-1], [99], [0, 3], ["0"],
       "str", 1, -1, 2 ** 63, [None], [[0]], {"type": "number", "value": "nan"},
       {"type": "object", "name": "Div", "id": "x"}, {"id": "nowhere"}]


#: the page's values as it opens (good ones, to go on from after a message)
DEFAULTS = (("source", "transfer function"), ("num", "1"), ("den", "1 0 0"),
            ("log_rho", 11.0), ("log_sigma", 4.0), ("rho", "1e11"), ("sigma", "1e4"),
            ("observer", ""), ("dist", "1"), ("w0", "1"), ("delta_r", "1 10"),
            ("reference", "step"), ("poles", "extended"), ("a_bar", "product"),
            ("robot", "scara4"), ("urdf", ""), ("joint", "1"), ("baseline", "none"))


@pytest.fixture
def places(tmp_path):
    work, out = tmp_path / "work", tmp_path / "elsewhere"
    work.mkdir()
    out.mkdir()
    shutil.copy(resources.files("twodof.scenarios").joinpath("scara-regulation.toml"),
                out / "x.toml")
    from test_robots_chain import planar2_urdf

    from twodof import robots
    from twodof.ctrlfile import save_controller
    urdf = planar2_urdf(robots.load("planar2", "nominal").params)
    (out / "arm.urdf").write_text(urdf)
    (work / "arm.urdf").write_text(urdf)
    save_controller(lqr_2dof([2.0], [1.0, 0.0, 3.0], 1e9, 1e3), out / "c.toml")
    save_controller(lqr_2dof([1.0], [1.0, 0.0, 0.0], 1e10, 1e4), work / "ok.toml")
    (work / "sub").mkdir()
    os.mkfifo(work / "fifo.toml")
    os.mkfifo(work / "fifo.urdf")
    (work / "link.toml").symlink_to(out / "c.toml")
    (work / "link.urdf").symlink_to(out / "arm.urdf")
    return work, out


def snapshot(folder):
    return {p: (p.stat().st_mtime_ns, p.read_bytes()) for p in sorted(folder.rglob("*"))
            if p.is_file()}


def inside(path, work) -> bool:
    from pathlib import Path
    return work.resolve() in Path(path).resolve().parents


def hostile_event(rng, dp, strings):
    """One change a browser could send: a widget, a property, a value."""
    key = rng.choice(sorted(dp.w))
    w = dp.w[key]
    kind = type(w).__name__
    if kind == "Button":
        return click(w)
    attr = {"CheckboxGroup": "active"}.get(kind, "value")
    r = rng.random()
    if r < 0.1:           # the widget's other properties: its options, range, labels
        attr = {"Select": "options", "Slider": rng.choice(["start", "end", "step"]),
                "CheckboxGroup": "labels", "TextInput": "title"}[kind]
        value = rng.choice([[rng.choice(strings)], [], rng.choice(NUMBERS), "x"])
    elif r < 0.55:
        value = rng.choice(strings)
    elif r < 0.8:
        value = rng.choice(NUMBERS)
    else:
        return change(w, attr, rng.choice(RAW), raw=True)
    if key in ("source", "robot", "reference", "poles", "a_bar", "baseline", "method",
               "scenario", "joint") and attr == "value" and rng.random() < 0.3:
        value = rng.choice(dp.page._offered[key])      # some valid moves, to go deeper
    return change(w, attr, value)


@pytest.mark.slow
def test_every_widget_fed_values_not_offered_gives_a_message_or_a_normal_design(
        places, monkeypatch, caplog):
    from twodof import ctrlfile
    from twodof.sim import scenario as S
    work, out = places
    shipped = set(S.available())
    read, ran = [], []
    for mod, name, at in ((ctrlfile, "load_controller", 0), (ctrlfile, "save_controller", 1),
                          (S, "load_scenario", 0), (P.M, "load_robot", 0)):
        real = getattr(mod, name)
        monkeypatch.setattr(mod, name, lambda *a, _r=real, _n=name, _at=at, **k:
                            (read.append((_n, a[_at])), _r(*a, **k))[1])

    def no_run(self, name, j, inp, baseline):
        ran.append(name)
        self.doc.add_next_tick_callback(lambda: self._sim_text("recorded"))
    monkeypatch.setattr(P.Page, "_simulate", no_run)

    rng = random.Random(SEED)
    strings = string_values(out)
    before_out = snapshot(out)
    dp = DocPage(work)
    kinds = {"message": 0, "design": 0}
    caplog.set_level(logging.WARNING)
    for case in range(CASES):
        r = rng.random()
        if r < 0.02:
            dp = DocPage(work)                   # a fresh session now and then
        elif r < 0.4:
            dp.send(*(change(dp.w[k], "value", v) for k, v in DEFAULTS))   # or good values
        events = [hostile_event(rng, dp, strings) for _ in range(rng.choice((1, 1, 2, 3)))]
        what = f"case {case}: {[str(e)[:200] for e in events]}"
        read.clear()
        dp.send(*events)
        # nothing read or written outside the folder, no scenario the page did not offer
        for name, arg in read:
            if name == "load_scenario":
                assert arg in shipped, what
            elif not (name == "load_robot" and arg in RIGID):
                assert inside(arg, work), (what, name, arg)
        assert set(ran) <= shipped, what
        texts = dp.page.error.text + dp.page.save_msg.text + dp.page.sim_msg.text
        assert "Internal error" not in texts and "internal error" not in texts, (what, texts)
        bad = [r for r in caplog.records if r.exc_info or (
            r.name.startswith("twodof") and "refused a change from the browser"
            not in r.getMessage())]
        assert not bad, (what, [r.getMessage() for r in bad])
        caplog.clear()
        p = dp.page
        if p.error.text:
            kinds["message"] += 1
        else:
            # a normal design: the one the inputs shown give
            kinds["design"] += 1
            assert p.view is not None and not p._failed, what
            assert p.inputs() == p.view.inputs, what
            assert repr(float(p.view.margins.S_inf)) in p.readout.text, what
    assert snapshot(out) == before_out
    assert kinds["message"] > CASES // 10 and kinds["design"] > CASES // 10, kinds
    # and the page designs on: Table 3.1 from a fresh start of every value
    for key, value in DEFAULTS:
        dp.set(key, value)
    assert dp.error == ""
    ctrl = lqr_2dof([1.0], [1.0, 0.0, 0.0], 1e11, 1e4)
    for n in ("h", "q", "k"):
        np.testing.assert_array_equal(getattr(dp.page.view.ctrl, n), getattr(ctrl, n))


# ------------------------------------------------------------------ a real WebSocket

@pytest.mark.slow
def test_values_not_offered_through_a_real_websocket_are_messages(tmp_path):
    from test_tune_server import Served
    from tune_client import WSClient

    from twodof import analysis as A
    s = Served(tmp_path)
    try:
        c = WSClient(s.url).connect()
        i = c.ids
        elsewhere = str(tmp_path / "elsewhere" / "x.toml")
        cases = [   # (events, the Div whose message answers, what it says)
            ([change(i["log_rho"], "value", "abc", raw=True)], "error",
             "Refused a value from the browser"),
            ([change(i["log_sigma"], "value", 1e308)], "error", "not a value the slider"),
            ([change(i["log_rho"], "value", float("nan"))], "error", "not a value the slider"),
            ([change(i["robot"], "value", "/etc/x.urdf")], "error", "not one of the choices"),
            ([change(i["joint"], "value", "abc")], "error", "not one of the choices"),
            # a Select's value is Bokeh's AnyRef: null passes Bokeh, not the page
            ([change(i["baseline"], "value", None, raw=True)], "error", "None is not one of"),
            ([change(i["digital"], "active", "x", raw=True)], "error", "Refused"),
            ([change(i["digital"], "active", [0, 7])] + [click(i["save"])], "save_msg",
             "box 7"),
            ([change(i["save_path"], "value", "."), click(i["save"])], "save_msg",
             "names a folder"),
            ([change(i["load_path"], "value", "a\x00b"), click(i["load"])], "save_msg",
             "NUL"),
            ([change(i["num"], "value", "1 " * 100_000)], "error", "more than the 4096"),
            ([change(i["source"], "value", "robot joint"),
              change(i["scenario"], "value", elsewhere), click(i["simulate"])], "sim_msg",
             "not one of the choices"),
            ([change("p0", "value", "x")], "error", "Refused"),     # a model it does not hold
        ]
        for k, (events, div, says) in enumerate(cases):
            c.patch(change(i[div], "text", ""))     # the browser can clear a Div too
            assert c.patch(*events, wait_for=div) == "OK"
            assert says in c.text(div), (events, c.text(div))
            # put right what the case set, so that the next one starts from a design (ρ
            # typed anew, "1.0e11" or "1e11", so that the page evaluates again)
            c.patch(change(i["log_sigma"], "value", 4.0), change(i["robot"], "value", "scara4"),
                    change(i["joint"], "value", "1"), change(i["baseline"], "value", "none"),
                    change(i["num"], "value", "1"), change(i["digital"], "active", [0]),
                    change(i["source"], "value", "transfer function"),
                    change(i["rho"], "value", ("1.0e11", "1e11")[k % 2]),
                    until=lambda c, n=c.evaluation: c.evaluation > n and c.designed())
        assert s.get()[0] == 200
        ctrl = lqr_2dof([1.0], [1.0, 0.0, 0.0], 1e10, 1e4)
        c.patch(change(i["rho"], "value", "1e10"),
                until=lambda c, n=c.evaluation: c.evaluation > n and c.designed())
        assert repr(float(A.loop(ctrl).S_inf)) in c.text("readout")
        c.close()
    finally:
        s.stop()            # asserts the log holds no traceback
