"""twodof.identify.output: the files identify writes read back as the identified robot
(robot files through robots.load, the URDF copy through from_urdf and Pinocchio), and
malformed robot files are refused with one line."""

import numpy as np
import pytest

from identify_cases import FRICTION, exact_log, true_robot
from twodof import robots
from twodof.identify.estimate import Options
from twodof.identify.pipeline import identify

pin = pytest.importorskip("pinocchio")


@pytest.fixture(scope="module")
def ur5_identified():
    """The UR5 identified from an exact log of a true arm (masses, centres, inertias off
    the URDF), its excitation twodof excite's (20 iterations)."""
    from twodof.identify.excitation import design_excitation
    nominal = robots.load("ur5", "nominal")
    true = true_robot("ur5")
    ref = design_excitation(nominal, maxiter=20).reference
    log = exact_log(true, ref, FRICTION["ur5"], duration=20.0)
    return identify(log, nominal, options=Options(torque="sampled")), true


def test_the_urdf_copy_loads_as_the_identified_arm(ur5_identified, tmp_path):
    """The URDF copy, parsed by from_urdf (Pinocchio merging its fixed links), gives the
    identified arm's parameters to 1e-12, its inverse dynamics equal the true arm's on
    random states to 1e-6 (the log was exact), each joint carries the identified friction
    as <dynamics>, and the robot file naming it loads the same arm."""
    from twodof.identify import output
    from twodof.identify.base import random_states
    ident, true = ur5_identified
    text = output.urdf_copy_text(ident, "twodof identify test")
    (tmp_path / "arm.urdf").write_text(text)
    arm = robots.from_urdf(tmp_path / "arm.urdf", g=true.params["g"])
    for k in ident.fit.params:
        assert arm.params[k] == pytest.approx(ident.identified.params[k], rel=1e-12, abs=1e-12)
    q, qd, qdd = random_states(ident.reg, {}, 200, seed=4)
    want = true.inverse_dynamics(q, qd, qdd)
    np.testing.assert_allclose(arm.inverse_dynamics(q, qd, qdd), want, rtol=0,
                               atol=1e-6 * np.abs(want).max())
    m = pin.buildModelFromUrdf(str(tmp_path / "arm.urdf"))
    np.testing.assert_allclose(m.damping, ident.fit.viscous, rtol=1e-12)
    np.testing.assert_allclose(m.friction, ident.fit.coulomb, rtol=1e-12)
    (tmp_path / "arm.toml").write_text(output.robot_file_text(ident, "arm", "test", "arm.urdf"))
    again = robots.load(str(tmp_path / "arm.toml"))
    assert again.name == "arm" and again.n == 6
    np.testing.assert_allclose(again.inverse_dynamics(q, qd, qdd), arm.inverse_dynamics(
        q, qd, qdd), rtol=0, atol=1e-12 * np.abs(want).max())


def test_files_identify_wrote_carry_its_signature():
    """_io's check replaces a file only if twodof wrote it: each of identify's and excite's
    file kinds starts with a line it recognizes."""
    from twodof._io import SIGNATURES
    for head in (b"# twodof robot file. Written by", b"# twodof identified scenario. Written",
                 b"# twodof identify sweep. Written", b"# twodof excitation scenario. Written",
                 b'<?xml version="1.0"?>\n<!-- twodof robot file. ur5 with',
                 b"<!-- twodof identify page -->\n<!doctype html>"):
        assert any(s.search(head) for s in SIGNATURES), head
    assert not any(s.search(b"# my twodof robot file.") for s in SIGNATURES)


@pytest.mark.parametrize("text, words", [
    ('format = "twodof-robot"\nversion = 2\nkind = "planar2"', "not a twodof robot file"),
    ('format = "twodof-robot"\nversion = 1\nkind = "pendulum"', "kind must be one of"),
    ('format = "twodof-robot"\nversion = 1\nkind = "planar2"\n[real]\nm1 = 1.0',
     r"missing table \[nominal\]"),
    ('format = "twodof-robot"\nversion = 1\nkind = "planar2"\n[nominal]\nm9 = 1.0\n[real]',
     "'m9' is not a parameter of planar2"),
    ('format = "twodof-robot"\nversion = 1\nkind = "planar2"\n[nominal]\nm1 = 1.0\n[real]\n'
     'm1 = 1.0', "missing parameters"),
    ('format = "twodof-robot"\nversion = 1\nkind = "urdf"\nurdf = "nowhere.urdf"',
     "no such file"),
    ("not toml [", "not valid TOML")])
def test_a_malformed_robot_file_is_one_line_naming_it(tmp_path, text, words):
    p = tmp_path / "r.toml"
    p.write_text(text)
    with pytest.raises(robots.RobotError, match=words) as e:
        robots.load(str(p))
    assert "\n" not in str(e.value) and "r.toml" in str(e.value)


def test_a_line_break_in_a_header_or_note_stays_inside_its_comment():
    """A header line carries the command typed and the log's path: a newline in it ended
    the comment and the rest was read as TOML (a TOMLDecodeError, or a key written into
    the robot file). It is escaped, and the file reads back with only its own keys."""
    import tomllib

    from twodof.identify.output import toml_text
    text = toml_text({"m1": 1.5, "nominal": {"x": 2.0}},
                     header=["twodof identify /tmp/a\nm1 = 99"],
                     comments={"nominal": "fitted\n[evil]"})
    assert tomllib.loads(text) == {"m1": 1.5, "nominal": {"x": 2.0}}
    assert "# twodof identify /tmp/a\\nm1 = 99" in text
