"""`twodof reproduce` reports progress inside a section, not only between sections, on
any stream (a pipe as well as a terminal)."""

import twodof.report as report
from twodof.cli import main
from twodof.report.html import Section


def _two_steps(ctx):
    """A section with two sub-steps."""
    ctx.progress("first step")
    ctx.progress("second step")
    return Section("two", "two steps")


def _quiet(ctx):
    """A section without sub-steps."""
    return Section("quiet", "quiet")


def test_a_section_reports_each_sub_step_after_its_title_with_the_elapsed_time(tmp_path):
    calls = []
    report.render(tmp_path, progress=lambda *a: calls.append(a), sections=[_two_steps, _quiet])
    assert [(i, n, t) for i, n, t, _ in calls] == [
        (1, 2, "A section with two sub-steps"),
        (1, 2, "A section with two sub-steps: first step"),
        (1, 2, "A section with two sub-steps: second step"),
        (2, 2, "A section without sub-steps")]
    elapsed = [e for *_, e in calls]
    assert elapsed == sorted(elapsed) and elapsed[0] >= 0


def test_a_section_run_without_a_progress_callback_says_nothing(tmp_path):
    path, secs = report.render(tmp_path, sections=[_two_steps])
    assert path.exists() and secs[0].id == "two"


def test_twodof_reproduce_prints_a_line_per_sub_step_to_a_pipe(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr(report, "SECTIONS", [_two_steps, _quiet])
    assert main(["reproduce", "--out", str(tmp_path / "r")]) == 0
    out, err = capsys.readouterr()
    lines = err.splitlines()
    assert len(lines) == 4, lines
    assert lines[1].startswith("[1/2] A section with two sub-steps: first step (")
    assert lines[2].startswith("[1/2] A section with two sub-steps: second step (")
    assert all(line.endswith(" s)") for line in lines)
    assert out.strip().endswith("index.html")
