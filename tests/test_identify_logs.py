"""twodof.identify.logs: twodof's own logs and a user's CSV read right; every malformed
log refused with one line naming the problem."""

import numpy as np
import pytest
import scipy.io

from twodof import robots
from twodof.identify import IdentifyError
from twodof.identify.logs import parse_columns, read_log


def _csv(path, header, rows):
    path.write_text(",".join(header) + "\n" + "\n".join(",".join(repr(float(x)) for x in r)
                                                        for r in rows) + "\n")
    return path


def _twodof_rows(N=100, T=1e-3):
    t = np.arange(N) * T
    q = np.column_stack([np.sin(t), np.cos(t)])
    u = np.column_stack([2 * t, -t])
    return t, q, u


def test_a_twodof_run_csv_is_read_by_joint_name_in_any_column_order(tmp_path):
    """The columns of `twodof run`'s log are found by the robot's joint names: the same
    arrays whether u_q2 comes before u_q1 or not."""
    r = robots.load("planar2", "nominal")
    t, q, u = _twodof_rows()
    h = ["t", "r_q1", "r_q2", "q_q1", "q_q2", "qd_q1", "qd_q2", "u_q1", "u_q2", "controller_q1",
         "controller_q2"]
    rows = np.column_stack([t, q, q, 0 * q, u, np.full((t.size, 2), 3)])
    a = read_log(_csv(tmp_path / "a.csv", h, rows), r)
    order = [0, 1, 2, 3, 4, 5, 6, 8, 7, 9, 10]
    b = read_log(_csv(tmp_path / "b.csv", [h[i] for i in order], rows[:, order]), r)
    for x in (a, b):
        np.testing.assert_array_equal(x.t, t)
        np.testing.assert_array_equal(x.q, q)
        np.testing.assert_array_equal(x.tau, u)
    assert a.T == pytest.approx(1e-3)


def test_a_twodof_mat_log_and_a_user_csv_with_a_column_map(tmp_path):
    r = robots.load("planar2", "nominal")
    t, q, u = _twodof_rows()
    scipy.io.savemat(tmp_path / "run.mat", {"t": t, "q": q, "u": u, "qd": 0 * q,
                                            "joint_names": np.array(["q1", "q2"], dtype=object)})
    m = read_log(tmp_path / "run.mat", r)
    np.testing.assert_array_equal(m.q, q)
    np.testing.assert_array_equal(m.tau, u)
    p = _csv(tmp_path / "mine.csv", ["time", "enc_b", "enc_a", "trq_a", "trq_b"],
             np.column_stack([t, q[:, 1], q[:, 0], u[:, 0], u[:, 1]]))
    c = read_log(p, r, parse_columns("t=time; q=enc_a,enc_b; tau=trq_a,trq_b"))
    np.testing.assert_array_equal(c.q, q)
    np.testing.assert_array_equal(c.tau, u)


@pytest.mark.parametrize("edit, words", [
    (lambda h, x: (h[:7] + h[8:], np.delete(x, 7, 1)), "no column 'u_q1'"),
    (lambda h, x: (h[:8] + ["u_q1"] + h[9:], x), "appears twice"),
    (lambda h, x: (h, _set(x, (5, 3), np.nan)), "'q_q1' is not finite at row 6"),
    (lambda h, x: (h, _set(x, (7, 0), x[5, 0])), "time does not increase at row 8"),
    (lambda h, x: (h, _set(x, (slice(50, None), 0), x[50:, 0] + 0.0004)), "time steps vary"),
])
def test_malformed_logs_are_one_line_naming_the_problem(tmp_path, edit, words):
    r = robots.load("planar2", "nominal")
    t, q, u = _twodof_rows()
    h = ["t", "r_q1", "r_q2", "q_q1", "q_q2", "qd_q1", "qd_q2", "u_q1", "u_q2"]
    x = np.column_stack([t, q, q, 0 * q, u])
    h2, x2 = edit(list(h), x.copy())
    p = _csv(tmp_path / "bad.csv", h2, x2)
    with pytest.raises(IdentifyError, match=words) as e:
        read_log(p, r)
    assert "\n" not in str(e.value)


def test_rows_of_another_width_are_refused(tmp_path):
    r = robots.load("planar2", "nominal")
    (tmp_path / "r.csv").write_text("t,q_q1,q_q2,u_q1,u_q2\n0,0,0,0,0\n0.001,0,0,0\n")
    with pytest.raises(IdentifyError, match="a row is not 5 numbers"):
        read_log(tmp_path / "r.csv", r)


def _set(x, idx, v):
    x[idx] = v
    return x


def test_a_log_of_another_robot_is_refused(tmp_path):
    """A planar2 log given to the SCARA (4 joints): the joint counts are named."""
    t, q, u = _twodof_rows()
    h = ["t", "q_q1", "q_q2", "u_q1", "u_q2"]
    p = _csv(tmp_path / "p2.csv", h, np.column_stack([t, q, u]))
    with pytest.raises(IdentifyError, match="the log has 2 joints .* the robot scara4 4"):
        read_log(p, robots.load("scara4", "nominal"))
    with pytest.raises(IdentifyError, match="--columns: q names 2 columns, the robot scara4 has 4"):
        read_log(p, robots.load("scara4", "nominal"),
                 parse_columns("t=t; q=q_q1,q_q2; tau=u_q1,u_q2"))


@pytest.mark.parametrize("text, words", [
    ("t=time; q=a,b", "missing tau="), ("t=time; q=a,b; tau=c,d; q=e,f", "q given twice"),
    ("time; q=a; tau=b", "KEY=COLUMN"), ("t=a,b; q=c; tau=d", "t= names one column"),
    ("t=time; q=a,; tau=c,d", "empty column")])
def test_a_malformed_column_map_is_named(text, words):
    with pytest.raises(IdentifyError, match=words):
        parse_columns(text)


def test_a_column_mapped_twice_and_files_that_are_not_logs(tmp_path):
    r = robots.load("planar2", "nominal")
    t, q, u = _twodof_rows()
    p = _csv(tmp_path / "m.csv", ["t", "a", "b", "c"], np.column_stack([t, q, u[:, 0]]))
    with pytest.raises(IdentifyError, match="'a' is mapped twice"):
        read_log(p, r, parse_columns("t=t; q=a,b; tau=c,a"))
    (tmp_path / "x.csv").write_text("hello\n")
    with pytest.raises(IdentifyError, match="no rows|not a twodof log"):
        read_log(tmp_path / "x.csv", r)
    (tmp_path / "y.mat").write_bytes(b"not a mat file at all")
    with pytest.raises(IdentifyError, match="not a readable .mat"):
        read_log(tmp_path / "y.mat", r)
    with pytest.raises(IdentifyError, match="cannot read the log"):
        read_log(tmp_path / "missing.csv", r)
