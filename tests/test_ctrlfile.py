"""Controller files (twodof.ctrlfile): bit-for-bit round trips, the CLI path from
design to digital file, and one-line errors on malformed or tampered files."""

import numpy as np
import pytest

import twodof
from twodof.cli import main
from twodof.ctrlfile import ControllerFileError, dumps, load_controller, loads, save_controller
from twodof.discrete import digital_pd, digital_pid, discretize


def _same(a, b, fields):
    for f in fields:
        x, y = getattr(a, f), getattr(b, f)
        assert np.array_equal(np.asarray(x), np.asarray(y)), f
        assert np.asarray(x).tobytes() == np.asarray(y).tobytes(), f


@pytest.mark.parametrize("ctrl", [
    twodof.lqr_2dof([1], [4.2358756, 0, 0], 1e11, 1e4),
    twodof.lqr_2dof([2.0, 1.0], [1.0, 3.0, -2.0, 5.0], 1e6, 1e2, reference="sine", w0=0.5),
    twodof.lqr_2dof([1], [1, 0, 0], 1e9, 1e4, poles="separate", delta_r=[1, 10]),
])
def test_analog_2dof_round_trip_is_bit_for_bit(tmp_path, ctrl):
    p = save_controller(ctrl, tmp_path / "c.toml")
    back = load_controller(p)
    _same(ctrl, back, ("h", "q", "k", "num", "den", "closed_loop_poles", "observer_poles"))
    _same(ctrl.data, back.data, ("p_r", "p_r_bar", "a_bar", "delta_F_bar", "q_hat", "k_bar",
                                 "q_bar", "h_hat", "delta"))
    assert (back.data.rho, back.data.sigma, back.data.reference, back.data.poles) == \
        (ctrl.data.rho, ctrl.data.sigma, ctrl.data.reference, ctrl.data.poles)


@pytest.mark.parametrize("ctrl", [
    discretize(twodof.lqr_2dof([1], [4.2358756, 0, 0], 1e11, 1e4), 1e-3, "tustin"),
    discretize(twodof.lqr_2dof([1], [1, 0, 0], 1e6, 1e3), 1e-2, "matched"),
    digital_pd(4000, 100, 1e-3), digital_pid(4000, 800, 60, 3, 1e-3),
    twodof.PD(2000, 200), twodof.PID(2000, 1000, 200, N=5),
])
def test_digital_and_pid_round_trips_are_bit_for_bit(tmp_path, ctrl):
    back = load_controller(save_controller(ctrl, tmp_path / "c.toml"))
    _same(ctrl, back, ("h", "q", "k"))
    assert type(back) is type(ctrl)
    if hasattr(ctrl, "T"):
        assert back.T == ctrl.T and back.method == ctrl.method and back.kind == ctrl.kind


def test_a_digital_file_records_where_it_came_from():
    c = twodof.lqr_2dof([1], [4.2358756, 0, 0], 1e11, 1e4)
    back = loads(dumps(discretize(c, 1e-3, "tustin")))
    assert back.source["rho"] == 1e11 and back.source["plant_den"] == [4.2358756, 0.0, 0.0]
    assert back.source["h"] == c.h.tolist()


def test_nothing_is_executed_on_load():
    text = dumps(twodof.PD(1, 1)).replace('name = "PD"', 'name = "__import__(\'os\')"')
    text = text.split("\n[check]")[0]
    assert loads(text).name == "__import__('os')"       # a string, nothing more


def test_cli_design_save_discretize_export(tmp_path, capsys):
    f = tmp_path / "j1.toml"
    assert main(["design", "--num", "1", "--den", "4.2358756 0 0", "--rho", "1e11", "--sigma",
                 "1e4", "--save", str(f)]) == 0
    assert main(["discretize", str(f), "--T", "0.001", "--method", "tustin"]) == 0
    out = capsys.readouterr().out
    assert "h(z) = 65720.11864 z^2" in out
    d = load_controller(tmp_path / "j1-digital.toml")
    assert d.T == 0.001 and np.isclose(d.k[0], 4.17529858270156)
    assert main(["export", str(tmp_path / "j1-digital.toml"), "--lang", "c", "--out",
                 str(tmp_path / "c"), "--prefix", "joint1"]) == 0
    assert (tmp_path / "c" / "joint1.h").exists() and (tmp_path / "c" / "joint1.c").exists()


GOOD = dumps(discretize(twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4), 1e-3))


@pytest.mark.parametrize("edit, words", [
    (lambda t: t.replace('format = "twodof-controller"', 'format = "pickle"'), "format"),
    (lambda t: t.replace("version = 1", "version = 7"), "version 7 is not supported"),
    (lambda t: t.replace('kind = "2dof"', 'kind = "lqg"'), "kind: must be one of"),
    (lambda t: t.replace("T = 0.001", "T = -0.001"), "[digital] T: must be > 0"),
    (lambda t: t.replace("T = 0.001", 'T = "fast"'), "[digital] T: must be a finite number"),
    (lambda t: t.replace("[digital]", "[digitally]"), "missing key 'digital'"),
    (lambda t: t.replace("h = [", "h = [true, "), "[polynomials] h: must be a list of numbers"),
    (lambda t: t.replace("-8.0", "-8.000001"), "[check] sha256 does not match"),
    (lambda t: t.replace("[polynomials]", "[polynomials"), "not valid TOML"),
])
def test_malformed_or_tampered_files_name_the_field(tmp_path, edit, words, capsys):
    p = tmp_path / "bad.toml"
    p.write_text(edit(GOOD))
    with pytest.raises(ControllerFileError) as info:
        load_controller(p)
    assert words in str(info.value)
    assert main(["export", str(p), "--out", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and words in err


def test_an_edit_is_accepted_when_the_check_is_removed():
    text = GOOD.replace("-8.0", "-8.000001").split("\n[check]")[0]
    assert loads(text).k[1] == -8.000001


def test_export_needs_a_digital_controller(tmp_path, capsys):
    f = tmp_path / "a.toml"
    save_controller(twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4), f)
    assert main(["export", str(f), "--out", str(tmp_path)]) == 2
    assert "twodof discretize" in capsys.readouterr().err
