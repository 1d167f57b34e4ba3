"""The engine compiled per robot kind from its template (twodof.sim.specialize)."""

import os

import pytest

from twodof import robots
from twodof.sim import specialize


def test_a_cache_directory_others_can_write_is_not_used(tmp_path, monkeypatch):
    """Its files are imported as code: a directory writable by others is replaced by a
    private temporary one."""
    d = tmp_path / "shared"
    d.mkdir()
    os.chmod(d, 0o777)
    monkeypatch.setenv("TWODOF_CACHE_DIR", str(d))
    monkeypatch.setattr(specialize, "_PRIVATE_TMP", None)
    got = specialize.cache_dir()
    assert not str(got).startswith(str(d)) and (os.stat(got).st_mode & 0o077) == 0


def test_a_private_cache_directory_is_used(tmp_path, monkeypatch):
    d = tmp_path / "mine"
    monkeypatch.setenv("TWODOF_CACHE_DIR", str(d))
    assert specialize.cache_dir() == d / "engine"
    assert (os.stat(d).st_mode & 0o077) == 0


def test_the_generated_engine_names_its_kind_and_imports_its_functions():
    kind = robots.load("planar2").kind
    mod = specialize.engine_for(kind, flexible=False)
    text = open(mod.__file__).read()
    assert "from twodof.robots.planar2 import planar2_dynamics as _dynamics" in text
    assert "FLEXIBLE = False  # generated" in text
    assert specialize.engine_for(kind, flexible=True) is not mod
    assert specialize.engine_for(kind, flexible=False) is mod


@pytest.mark.parametrize("flexible", [False, True])
def test_the_template_has_the_lines_specialization_replaces(flexible):
    text = specialize._TEMPLATE.read_text()
    assert text.count("# SPECIALIZE") == 4
