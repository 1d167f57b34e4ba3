"""Shared test configuration: seeded, reproducible hypothesis runs whose files stay out of
the checkout, every test in its own directory, and subprocesses that import the same
twodof as the test process."""

import atexit
import os
import shutil
import tempfile


def absolute_pythonpath(value: str, cwd: str) -> str:
    """PYTHONPATH with every relative entry made absolute against `cwd`: the tests chdir
    into tmp_path, where `PYTHONPATH=src` would no longer reach src/ and a subprocess
    (`python -m twodof.cli ...`) would import another twodof than the one under test."""
    return os.pathsep.join(p if not p or os.path.isabs(p) else os.path.abspath(os.path.join(cwd, p))
                           for p in value.split(os.pathsep))


# the compile notices ("twodof: compiling ...", on any stream) are off: the tests' checks
# of stderr are of the error contract's one line (tests/test_cli_faults.py turns them on)
os.environ["TWODOF_COMPILE_NOTICES"] = "0"

if os.environ.get("PYTHONPATH"):
    os.environ["PYTHONPATH"] = absolute_pythonpath(os.environ["PYTHONPATH"], os.getcwd())

# Hypothesis keeps its files (caches; an example database, which derandomized runs do
# not use) in .hypothesis/ of the current directory, i.e. the checkout: a private
# temporary directory instead, removed at exit.
HYPOTHESIS_DIR = tempfile.mkdtemp(prefix="twodof-hypothesis-")
atexit.register(shutil.rmtree, HYPOTHESIS_DIR, True)
os.environ["HYPOTHESIS_STORAGE_DIRECTORY"] = HYPOTHESIS_DIR

from hypothesis import HealthCheck, settings  # noqa: E402
from hypothesis.configuration import set_hypothesis_home_dir  # noqa: E402

set_hypothesis_home_dir(HYPOTHESIS_DIR)

# Seeded and reproducible: the same examples on every run and machine.
settings.register_profile("twodof", derandomize=True, deadline=None, max_examples=200,
                          suppress_health_check=[HealthCheck.too_slow])
settings.load_profile("twodof")


import pytest  # noqa: E402


@pytest.fixture(autouse=True)
def _run_in_tmp(tmp_path, monkeypatch):
    """Every test runs in its own directory: default outputs (results/, report/) never
    land in the checkout."""
    monkeypatch.chdir(tmp_path)
