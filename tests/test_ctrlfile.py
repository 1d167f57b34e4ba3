"""Controller files (twodof.ctrlfile): bit-for-bit round trips, the CLI path from
design to digital file, a content hash over every field, and a schema that
refuses anything a saved controller could not have been (issue 9)."""

import re

import numpy as np
import pytest

import twodof
from twodof.cli import main
from twodof.ctrlfile import (ControllerFileError, accept_edit, dumps, load_controller, loads,
                             save_controller)
from twodof.control.digitize import digital_pd, digital_pid, discretize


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
    discretize(twodof.PID(400, 200, 40, N=20), 1e-3, "tustin"),
    twodof.PD(2000, 200), twodof.PID(2000, 1000, 200, N=5), twodof.PID(1, 2, 3),
    twodof.PolynomialController(h=[1.0, 2.0], q=[1.0, 1.5], k=[1.0, 3.0], name="mine"),
])
def test_digital_and_baseline_round_trips_are_bit_for_bit(tmp_path, ctrl):
    back = load_controller(save_controller(ctrl, tmp_path / "c.toml"))
    _same(ctrl, back, ("h", "q", "k"))
    assert type(back) is type(ctrl) and back.kind == ctrl.kind and back.name == ctrl.name
    if hasattr(ctrl, "T"):
        assert back.T == ctrl.T and back.method == ctrl.method


def test_a_digital_file_records_where_it_came_from():
    c = twodof.lqr_2dof([1], [4.2358756, 0, 0], 1e11, 1e4)
    back = loads(dumps(discretize(c, 1e-3, "tustin")))
    assert back.source["rho"] == 1e11 and back.source["plant_den"] == [4.2358756, 0.0, 0.0]
    assert back.source["sigma"] == 1e4 and back.source["reference"] == "step"
    assert back.source["h"] == c.h.tolist() and back.source["analog_kind"] == "2dof"


def test_cli_design_save_discretize_export(tmp_path, capsys):
    f = tmp_path / "j1.toml"
    assert main(["design", "--num", "1", "--den", "4.2358756 0 0", "--rho", "1e11", "--sigma",
                 "1e4", "--save", str(f)]) == 0
    assert f"saved      {f}" in capsys.readouterr().out
    assert main(["discretize", str(f), "--T", "0.001", "--method", "tustin"]) == 0
    out = capsys.readouterr().out
    assert "h(z) = 65720.11864 z^2" in out
    d = load_controller(tmp_path / "j1-digital.toml")
    assert d.T == 0.001 and np.isclose(d.k[0], 4.17529858270156)
    assert main(["export", str(tmp_path / "j1-digital.toml"), "--lang", "c", "--out",
                 str(tmp_path / "c"), "--prefix", "joint1"]) == 0
    assert (tmp_path / "c" / "joint1.h").exists() and (tmp_path / "c" / "joint1.c").exists()


# ------------------------------------------------------------------ integrity

DIGITAL = dumps(discretize(twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4), 1e-3))
ANALOG = dumps(twodof.lqr_2dof([1], [4.2358756, 0, 0], 1e11, 1e4))
PID_FILE = dumps(digital_pid(4000, 800, 60, 3, 1e-3))


def _value_edits(text):
    """Every `key = value` line but the check, with its value changed: numbers nudged in
    their last digit, strings and booleans replaced."""
    lines = text.splitlines()
    for i, line in enumerate(lines):
        m = re.match(r'^(\S+) = (.*)$', line)
        if not m or m.group(1) == "sha256":
            continue
        key, val = m.groups()
        if val.startswith('"'):
            new = '"x' + val[1:]
        elif val.startswith("["):
            new = re.sub(r"(-?\d+\.\d+(e[-+]?\d+)?)", lambda g: repr(float(g.group(1)) * 1.000001
                                                                     + 1e-300), val, count=1)
        elif val in ("true", "false"):
            new = "false" if val == "true" else "true"
        else:
            new = repr(float(val) * 1.000001 + 1e-300) if "." in val or "e" in val else \
                str(int(val) + 1)
        yield key, "\n".join(lines[:i] + [f"{key} = {new}"] + lines[i + 1:]) + "\n"


@pytest.mark.parametrize("text", [DIGITAL, ANALOG, PID_FILE], ids=["digital", "2dof", "pid"])
def test_an_edit_of_any_field_is_refused(tmp_path, text):
    """The tamper test: each field edited in turn, the file is refused naming itself."""
    edits = list(_value_edits(text))
    assert len(edits) >= 8
    for key, edited in edits:
        p = tmp_path / "edited.toml"
        p.write_text(edited)
        with pytest.raises(ControllerFileError, match=re.escape(str(p))) as info:
            load_controller(p)
        want = {"format": "format must be", "version": "is not supported"}.get(
            key, "sha256 does not match")
        assert want in str(info.value), key


@pytest.mark.parametrize("literal", ["nan", "inf", "-inf"])
def test_a_nan_or_inf_number_is_one_error_naming_it(literal):
    """Issue 23: TOML has nan and inf literals; one in a coefficient crashed in the hash
    (canonical JSON has no NaN): internal error, exit 1."""
    text = re.sub(r"(?m)^h = \[[^,]*", f"h = [{literal}", DIGITAL, count=1)
    assert text != DIGITAL
    with pytest.raises(ControllerFileError, match=r"polynomials\.h\[0\] is not a finite"):
        loads(text)
    with pytest.raises(ControllerFileError, match=r"polynomials\.h\[0\] is not a finite"):
        loads(text, accept_edit=True)


def test_a_file_without_its_check_is_refused():
    with pytest.raises(ControllerFileError, match="no \\[check\\] table"):
        loads(DIGITAL.split("\n[check]")[0])


def test_a_whitespace_or_comment_edit_is_not_an_edit():
    text = DIGITAL.replace("\n\n", "\n\n# a note\n\n", 1).replace(" = ", "   =   ", 3)
    assert loads(text).kind == "2dof"


def test_a_deliberate_edit_is_accepted_after_the_checks(tmp_path, capsys):
    p = tmp_path / "pd.toml"
    p.write_text(dumps(digital_pd(4000, 100, 1e-3)).replace("T = 0.001", "T = 0.002"))
    with pytest.raises(ControllerFileError, match="does not match"):
        load_controller(p)
    assert main(["accept", str(p)]) == 0
    assert "accepted" in capsys.readouterr().out
    assert load_controller(p).T == 0.002
    accept_edit(p)                                   # accepting twice changes nothing
    assert load_controller(p).T == 0.002


def _design_file(tmp_path):
    c = twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4)
    p = tmp_path / "c.toml"
    p.write_text(dumps(c))
    return c, p


@pytest.mark.parametrize("edit", [("rho = 100000000000.0", "rho = 1e12"),
                                  ("sigma = 10000.0", "sigma = 1e5")])
def test_accept_refuses_design_data_that_no_longer_gives_the_coefficients(tmp_path, edit):
    """`twodof accept` used to re-sign a [design] rho or sigma that the polynomials do not
    come from: a file that lies about its own design."""
    _, p = _design_file(tmp_path)
    p.write_text(p.read_text().replace(*edit))
    with pytest.raises(ControllerFileError, match="would make the file lie"):
        accept_edit(p)


def test_accept_keeps_an_edit_the_design_data_still_describes(tmp_path):
    c, p = _design_file(tmp_path)
    p.write_text(p.read_text().replace('name = "2DOF"', 'name = "joint1"'))
    accept_edit(p)
    assert load_controller(p).name == "joint1"
    np.testing.assert_array_equal(load_controller(p).h, c.h)


def test_given_observer_roots_record_no_sigma_and_accept_recomputes_from_them(tmp_path):
    """sigma does not set the observer when its roots are given: the file used to keep the
    unused sigma, which then described an observer the file does not have."""
    c = twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4, observer_roots=[-20.0])
    assert c.data.sigma is None
    p = tmp_path / "o.toml"
    p.write_text(dumps(c).replace('name = "2DOF"', 'name = "j"'))
    accept_edit(p)
    p.write_text(p.read_text().replace("rho = 100000000000.0", "rho = 1e10"))
    with pytest.raises(ControllerFileError, match="would make the file lie"):
        accept_edit(p)


def test_accept_refuses_a_digital_file_whose_source_and_method_disagree(tmp_path):
    c, _ = _design_file(tmp_path)
    p = tmp_path / "d.toml"
    text = dumps(discretize(c, 1e-3, "tustin"))
    p.write_text(text.replace('method = "tustin"', 'method = "zoh"'))
    with pytest.raises(ControllerFileError, match="by zoh at T = 0.001 s is not"):
        accept_edit(p)
    p.write_text(text.replace("T = 0.001", "T = 0.002"))
    with pytest.raises(ControllerFileError, match="remove \\[source\\]"):
        accept_edit(p)


# ------------------------------------------------------------------ the schema
# the quoted faults of issue 9, each checked as a deliberate edit (accept_edit=True): the
# schema refuses them even when the hash is bypassed

def _accepted(text):
    return loads(text, "f.toml", accept_edit=True)


def test_flipping_kind_2dof_to_pid_is_refused():
    """The 2DOF coefficients run as a PID grew to 2.6e7 within four samples."""
    with pytest.raises(ControllerFileError, match="acts on the error"):
        _accepted(DIGITAL.replace('kind = "2dof"', 'kind = "pid"'))
    with pytest.raises(ControllerFileError, match="does not match"):
        loads(DIGITAL.replace('kind = "2dof"', 'kind = "pid"'))


def test_a_method_string_cannot_inject_code():
    bad = DIGITAL.replace('method = "tustin"', 'method = "tustin */ #error INJECTED\\n/*"')
    with pytest.raises(ControllerFileError, match="method: must be one of"):
        _accepted(bad)


def test_a_name_cannot_inject_code():
    bad = DIGITAL.replace('name = "2DOF"', 'name = "x */ #error INJECTED /*"')
    with pytest.raises(ControllerFileError, match="name must be"):
        _accepted(bad)


def test_a_negative_rho_in_the_design_is_refused():
    with pytest.raises(ControllerFileError, match="rho: must be > 0"):
        _accepted(ANALOG.replace("rho = 100000000000.0", "rho = -1.0"))


def test_an_edited_plant_breaks_the_design_identity():
    with pytest.raises(ControllerFileError, match="design identity"):
        _accepted(ANALOG.replace("den = [4.2358756, 0.0, 0.0]", "den = [4.3, 0.0, 0.0]"))


def test_an_unknown_source_key_is_refused():
    bad = DIGITAL.replace("[source]", "[source]\nsecret = 1")
    with pytest.raises(ControllerFileError, match="unknown key 'secret' in \\[source\\]"):
        _accepted(bad)


def test_a_reordered_table_is_not_an_edit():
    """The check covers the parsed content in canonical (sorted) form: the order of the
    keys in a table is not content."""
    a, b = "T = 0.001\n", 'method = "tustin"\n'
    assert a + b in DIGITAL
    assert loads(DIGITAL.replace(a + b, b + a)).T == 1e-3


@pytest.mark.parametrize("name", ['x"y', "x\\y", "x\ny", "x'y"])
def test_a_name_that_could_leave_its_string_is_refused_on_save_and_load(name, tmp_path):
    with pytest.raises(ControllerFileError, match="name must be"):
        save_controller(twodof.PD(10, 1, name=name), tmp_path / "c.toml")
    escaped = name.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")
    with pytest.raises(ControllerFileError, match="name must be"):
        _accepted(DIGITAL.replace('name = "2DOF"', f'name = "{escaped}"'))


def test_a_value_that_does_not_load_as_written_is_refused():
    """An accepted edit writing 104000 (an integer) where the file has a float: what loads
    would be saved as 104000.0, not the file as written."""
    text = dumps(digital_pd(4000, 100, 1e-3))
    with pytest.raises(ControllerFileError, match="polynomials.h: unknown key, or a value "
                                                  "that does not load as written"):
        _accepted(text.replace("h = [104000.0,", "h = [104000,"))


def test_limits_and_provenance_numbers_must_be_positive_naming_their_table():
    import dataclasses
    pd = dumps(dataclasses.replace(digital_pd(4000, 100, 1e-3), umax=5.0))
    with pytest.raises(ControllerFileError, match=r"\[limits\] umax: must be > 0"):
        _accepted(pd.replace("umax = 5.0", "umax = -5.0"))
    with pytest.raises(ControllerFileError, match=r"\[source\] rho: must be > 0"):
        _accepted(DIGITAL.replace("rho = 100000000000.0", "rho = -1.0"))


def test_accept_refuses_a_rho_changed_by_a_tenth_of_a_percent(tmp_path):
    """rho 1e11 -> 1.001e11 leaves the file's own identities true, but the design computed
    again moves h by ~1e-4: more than the 1e-9 the claims are held to."""
    _, p = _design_file(tmp_path)
    p.write_text(p.read_text().replace("rho = 100000000000.0", "rho = 100100000000.0"))
    with pytest.raises(ControllerFileError, match="would make the file lie"):
        accept_edit(p)


def test_a_file_larger_than_1_mib_is_refused_before_it_is_parsed(tmp_path):
    p = tmp_path / "big.toml"
    p.write_text(DIGITAL + "#" * (1 << 20) + "\n")
    with pytest.raises(ControllerFileError, match="larger than 1048576 bytes"):
        load_controller(p)


def test_version_true_is_refused():
    with pytest.raises(ControllerFileError, match="version True is not supported"):
        _accepted(DIGITAL.replace("version = 2", "version = true"))


@pytest.mark.parametrize("extra, words", [
    ("flavour = 1", "flavour"), ("[limits]\numax = 5.0\ncolour = 3", "unknown key 'colour'"),
    ("[extra]\na = 1", "unknown table 'extra'")])
def test_unknown_keys_and_tables_are_refused(extra, words):
    head, _, tail = DIGITAL.partition("\n\n")
    text = (head + "\n" + extra + "\n\n" + tail) if not extra.startswith("[") else \
        DIGITAL.split("\n[check]")[0] + "\n" + extra + "\n"
    with pytest.raises(ControllerFileError, match=re.escape(words)):
        _accepted(text)


def test_an_unknown_analog_key_is_refused():
    with pytest.raises(ControllerFileError, match="unknown key 'flavour' in \\[gains\\]"):
        _accepted(dumps(twodof.PD(10, 1)).replace("[gains]", "[gains]\nflavour = 2"))


def test_a_file_nested_50000_deep_is_one_error():
    text = "a = " + "[" * 50000 + "]" * 50000 + "\n"
    with pytest.raises(ControllerFileError, match="nested too deeply|not valid TOML"):
        loads(text)


def test_a_huge_coefficient_list_is_refused():
    bad = DIGITAL.replace("h = [", "h = [" + "1.0, " * 200_000)
    with pytest.raises(ControllerFileError, match="more than the 101 accepted"):
        _accepted(bad)


@pytest.mark.parametrize("edit, words", [
    (lambda t: t.replace('format = "twodof-controller"', 'format = "pickle"'), "format"),
    (lambda t: t.replace("version = 2", "version = 7"), "version 7 is not supported"),
    (lambda t: t.replace("version = 2", "version = 1"), "version-1 file"),
    (lambda t: t.replace('kind = "2dof"', 'kind = "lqg"'), "kind: must be one of"),
    (lambda t: t.replace("T = 0.001", "T = -0.001"), "[digital] T: must be > 0"),
    (lambda t: t.replace("T = 0.001", 'T = "fast"'), "[digital] T: must be a finite number"),
    (lambda t: t.replace("[digital]", "[digitally]"), "unknown table 'digitally'"),
    (lambda t: t.replace("h = [", "h = [true, "), "[polynomials] h: must be a list of numbers"),
    (lambda t: t.replace("[polynomials]", "[polynomials"), "not valid TOML"),
])
def test_malformed_files_name_the_field(tmp_path, edit, words, capsys):
    p = tmp_path / "bad.toml"
    p.write_text(edit(DIGITAL))
    with pytest.raises(ControllerFileError) as info:
        load_controller(p, accept_edit=True)
    assert words in str(info.value)
    assert main(["accept", str(p)]) == 2
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and words in err


def test_binary_junk_and_special_files_are_one_error(tmp_path):
    p = tmp_path / "junk.toml"
    p.write_bytes(b"\xff\xfe\x00junk")
    with pytest.raises(ControllerFileError, match="not UTF-8"):
        load_controller(p)
    with pytest.raises(ControllerFileError, match="not a regular file"):
        load_controller("/dev/zero")


def test_nothing_is_executed_on_load():
    """A name that looks like code is refused as a name; no string is ever evaluated."""
    with pytest.raises(ControllerFileError, match="name must be"):
        _accepted(dumps(twodof.PD(1, 1)).replace('name = "PD"', 'name = "__import__(\'os\')"'))


def test_export_needs_a_digital_controller(tmp_path, capsys):
    f = tmp_path / "a.toml"
    save_controller(twodof.lqr_2dof([1], [1, 0, 0], 1e11, 1e4), f)
    assert main(["export", str(f), "--out", str(tmp_path)]) == 2
    assert "twodof discretize" in capsys.readouterr().err
