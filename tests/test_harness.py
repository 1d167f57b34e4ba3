"""The test harness itself (tests/conftest.py): what a test imports in a subprocess, and
where hypothesis writes."""

import os
import subprocess
import sys
import tempfile
from pathlib import Path

from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.configuration import storage_directory

import twodof
from conftest import HYPOTHESIS_DIR, absolute_pythonpath

CHECKOUT = Path(__file__).resolve().parent.parent


def test_a_cli_subprocess_imports_the_twodof_under_test(tmp_path):
    """The tests run in tmp_path (conftest), and the CLI tests start `python -m twodof.cli`
    there: it must import the same files as this process — with a relative PYTHONPATH
    (`PYTHONPATH=src`) it imported the installed copy, and a mutation of src/ went
    unseen by every CLI test."""
    assert Path.cwd() == tmp_path
    code = "import twodof.cli, twodof; print(twodof.__file__); print(twodof.cli.__file__)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split()
    assert out == [twodof.__file__, twodof.cli.__file__]


def test_a_relative_pythonpath_is_made_absolute_against_where_pytest_started():
    here = os.path.join(os.sep, "work", "tree")
    assert absolute_pythonpath(os.pathsep.join(["src", "/abs/lib", "", "a/../b"]), here) == \
        os.pathsep.join([os.path.join(here, "src"), "/abs/lib", "", os.path.join(here, "b")])
    assert all(os.path.isabs(p) for p in os.environ.get("PYTHONPATH", "").split(os.pathsep)
               if p)


@settings(max_examples=5)
@given(st.integers())
def _a_property(x):
    assert x == x


def test_hypothesis_writes_into_a_temporary_directory_not_the_checkout():
    _a_property()
    home = Path(HYPOTHESIS_DIR)
    assert home.is_relative_to(tempfile.gettempdir()) and not home.is_relative_to(CHECKOUT)
    assert storage_directory("constants").path.is_relative_to(home)
    assert any(home.iterdir())                      # what the run above wrote is there
    assert settings().database is None              # derandomized: no example database
