"""Every example of README.md runs as written: each ```python block in a fresh
interpreter and each ```sh block in bash, in an empty temporary directory, with this
interpreter's `twodof` on PATH.

A block preceded by ``<!-- readme-test: skip (why) -->`` is not run (the quick start,
which installs the package: .ci/run runs its test line on a clean clone, and the test
below checks they agree; the documentation build, which tests/test_docs.py runs); ``<!-- readme-test: slow -->`` marks a block as slow. ``<!-- readme-test: serves -->``
marks a command that serves a page until Ctrl-C (`twodof tune`): it runs as written with
$BROWSER set to a script that records the URL it is asked to open; the test fetches
that page, then sends Ctrl-C and expects exit 130.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

_BLOCK = re.compile(r"(?:<!--\s*readme-test:\s*(?P<mark>\w+)[^>]*-->\s*\n)?```(?P<lang>python|sh)"
                    r"\n(?P<code>.*?)```", re.S)


def _blocks():
    text = README.read_text()
    out = []
    for m in _BLOCK.finditer(text):
        line = text.count("\n", 0, m.start("code"))
        out.append((m.group("lang"), m.group("code"), m.group("mark"), line))
    return out


BLOCKS = _blocks()
SERVES = {code for _, code, mark, _ in BLOCKS if mark == "serves"}


def _params():
    for lang, code, mark, line in BLOCKS:
        marks = [pytest.mark.skip(reason="install command, run by .ci/run")] if mark == "skip" \
            else [pytest.mark.slow] if mark == "slow" else []
        yield pytest.param(lang, code, id=f"{lang}-line{line}", marks=marks)


def _env():
    env = dict(os.environ)
    env["PATH"] = str(Path(sys.executable).parent) + os.pathsep + env.get("PATH", "")
    env["MPLBACKEND"] = "Agg"
    return env


#: the README's step after the quick start: activate the environment the tests run in
#: (CI's .venv), as a user's shell would; outside a venv, this interpreter's bin on PATH
_ACTIVATE = Path(sys.prefix) / "bin" / "activate"


def _as_a_user_runs(code: str) -> str:
    if sys.prefix != sys.base_prefix and _ACTIVATE.exists():
        return f'source "{_ACTIVATE}"\n{code}'
    return code


def test_the_readme_says_to_activate_the_environment_the_examples_use():
    """Issue 23: after the quick start every block calls a bare `twodof`, which is not on
    PATH until the venv is activated; the README must say so right after it."""
    text = README.read_text()
    quick_end = text.index("```", text.index(".venv/bin/python -m pytest"))
    first_bare = text.index("\ntwodof ", quick_end)
    assert "source .venv/bin/activate" in text[quick_end:first_bare]


def _serve_and_open(code, tmp_path):
    import signal
    import time
    import urllib.request
    opened = tmp_path / "opened-url"
    browser = tmp_path / "browser.sh"
    browser.write_text(f'#!/bin/sh\necho "$1" > {opened}\n')
    browser.chmod(0o755)
    env = _env()
    env["BROWSER"] = str(browser)
    p = subprocess.Popen(["bash", "-euo", "pipefail", "-c", _as_a_user_runs(code)],
                         cwd=tmp_path, env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         start_new_session=True)
    try:
        end = time.monotonic() + 120
        while not (opened.exists() and opened.read_text().strip()):
            assert p.poll() is None, f"exited {p.returncode}: {p.stderr.read()}"
            assert time.monotonic() < end, "no browser was asked to open the page"
            time.sleep(0.1)
        url = opened.read_text().strip()
        with urllib.request.urlopen(url, timeout=30) as r:
            page = r.read().decode()
        assert r.status == 200 and "<title>twodof tune</title>" in page
    finally:
        os.killpg(p.pid, signal.SIGINT)
        out, err = p.communicate(timeout=30)
    assert p.returncode == 130 and "Traceback" not in err, err
    return url


@pytest.mark.parametrize("lang, code", list(_params()))
def test_readme_example_runs_as_written(lang, code, tmp_path):
    if lang == "sh" and code in SERVES:
        _serve_and_open(code, tmp_path)
        return
    if lang == "python":
        cmd = [sys.executable, "-c", code]
    else:
        cmd = ["bash", "-euo", "pipefail", "-c", _as_a_user_runs(code)]
    r = subprocess.run(cmd, cwd=tmp_path, env=_env(), capture_output=True, text=True,
                       timeout=900)
    assert r.returncode == 0, f"exit {r.returncode}\n--- stdout\n{r.stdout}\n--- stderr\n" \
                              f"{r.stderr}"
    assert "Traceback" not in r.stderr


def test_the_readme_has_python_and_sh_examples_and_only_the_install_is_skipped():
    langs = {lang for lang, *_ in BLOCKS}
    assert langs == {"python", "sh"}
    # the skipped blocks install the package: the quick start (first; .ci/run runs its
    # test line) and the documentation build (tests/test_docs.py runs that build)
    skipped = [code for _, code, mark, _ in BLOCKS if mark == "skip"]
    assert len(skipped) == 2 and all("pip install" in code for code in skipped)
    assert "sphinx-build" in skipped[1]


def test_the_quick_start_test_command_is_what_ci_runs():
    quick = next(code for _, code, mark, _ in BLOCKS if mark == "skip")
    ci = (ROOT / ".ci" / "run").read_text()
    test_line = next(ln for ln in quick.splitlines() if "pytest" in ln)
    assert test_line.strip() in ci
