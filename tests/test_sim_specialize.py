"""The engine compiled per robot kind from its template (twodof.sim.specialize)."""

import os
import time
from pathlib import Path

import numpy as np
import pytest

from compile_events import compiled_in
from twodof import robots
from twodof import specialize
from twodof.sim.specialize import engine_for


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
    mod = engine_for(kind, flexible=False)
    text = open(mod.__file__).read()
    assert "from twodof.robots.planar2 import planar2_dynamics as _dynamics" in text
    assert "FLEXIBLE = False  # generated" in text
    assert engine_for(kind, flexible=True) is not mod
    assert engine_for(kind, flexible=False) is mod


@pytest.mark.parametrize("flexible", [False, True])
def test_the_template_has_the_lines_specialization_replaces(flexible):
    from twodof.sim.specialize import _TEMPLATE
    text = _TEMPLATE.read_text()
    assert text.count("# SPECIALIZE") == 4


@pytest.mark.slow          # compiles an engine from scratch (~10 s)
def test_a_first_compile_is_announced_once_and_a_cached_engine_is_not(tmp_path, monkeypatch):
    """The CLI prints the notice: the first run of a kind compiles for 10-30 s."""
    monkeypatch.setenv("TWODOF_CACHE_DIR", str(tmp_path / "c"))
    monkeypatch.setattr(specialize, "_LOADED", {})
    monkeypatch.setattr(specialize, "_ANNOUNCED", set())
    said = []
    monkeypatch.setattr(specialize, "on_compile", lambda text, done: said.append(text))
    robot = robots.load("ch3-plant")
    kind = robot.kind
    robot.gravity([0.0])                       # the robot's own evaluator (robots/terms.py)
    assert len(said) == 1 and "ch3-plant" in said[0] and "first run only" in said[0]
    assert "the robot's dynamics" in said[0]
    mod = engine_for(kind, flexible=False, n=1)
    assert len(said) == 1, "the engine is announced at its runner's first call"
    import twodof
    twodof.simulate("ch3-example", "pd", duration=6.0)   # compiles and caches it
    assert len(said) == 2 and "1 rigid joint)" in said[1] and "simulation engine" in said[1]
    monkeypatch.setattr(specialize, "_LOADED", {})
    monkeypatch.setattr(specialize, "_ANNOUNCED", set())
    engine_for(kind, flexible=False, n=1)
    robot.gravity([0.0])
    twodof.simulate("ch3-example", "pd", duration=6.0)
    assert len(said) == 2, "a cached engine is announced again"
    assert mod.__file__


def test_engines_of_an_earlier_source_are_pruned_from_the_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("TWODOF_CACHE_DIR", str(tmp_path / "c"))
    monkeypatch.setattr(specialize, "_LOADED", {})
    d = specialize.cache_dir()
    kind = robots.load("ch3-plant").kind
    stale = d / "twodof_engine_ch3_plant_1rigid_0123456789abcdef.py"
    other = d / "twodof_engine_ch3_plant_2rigid_0123456789abcdef.py"    # another joint count
    recent = d / "twodof_engine_ch3_plant_1rigid_fedcba9876543210.py"   # in use elsewhere
    (d / "__pycache__").mkdir(parents=True, exist_ok=True)
    stale_nbi = d / "__pycache__" / (stale.stem + "._integrate-355.py311.nbi")
    old = time.time() - specialize.PRUNE_AGE - 3600
    for f in (stale, other, stale_nbi, recent):
        f.write_text("# old")
        if f is not recent:
            os.utime(f, (old, old))
    mod = engine_for(kind, flexible=False, n=1)
    assert not stale.exists() and not stale_nbi.exists()
    assert other.exists() and os.path.exists(mod.__file__)
    # another version's engine used within PRUNE_AGE is kept: two environments (or a CI
    # clone beside a checkout) share the cache, and pruning it broke the other's run
    assert recent.exists()


# ------------------------------------------------------------------ what a copy leaves out

def test_each_copy_binds_only_the_code_it_runs():
    """A rigid copy binds stand-ins for the cascade and the rotors' friction, a flexible
    one for the links' friction, a copy for one or two joints the closed-form solve: numba
    compiles every branch of an inlined callee, so each copy would otherwise compile code
    it never runs (sim/core.py, the end of the module)."""
    planar, scara = robots.load("planar2").kind, robots.load("scara4").kind
    rigid, flexible = engine_for(planar, False, 2), engine_for(planar, True, 2)
    assert rigid._cascade is rigid._no_cascade
    assert rigid._rotor_friction is rigid._no_rotor_friction
    assert rigid._rigid_friction is not rigid._no_rigid_friction
    assert flexible._cascade is not flexible._no_cascade
    assert flexible._rigid_friction is flexible._no_rigid_friction
    assert flexible._rotor_friction is not flexible._no_rotor_friction
    assert rigid._solve_free is rigid._solve_small
    four = engine_for(scara, False, 4)
    assert four._solve_free is not four._solve_small


# ------------------------------------------------------------------ what is in the cache

def _fresh_engine(tmp_path, monkeypatch):
    """A 1-joint engine module in an empty private cache (nothing of it compiled)."""
    monkeypatch.setenv("TWODOF_CACHE_DIR", str(tmp_path / "c"))
    monkeypatch.setattr(specialize, "_LOADED", {})
    monkeypatch.setattr(specialize, "on_compile", None)
    return engine_for(robots.load("ch3-plant").kind, flexible=False, n=1)


def _cache_files(mod, entry, *suffixes):
    """Files of numba's cache for mod.entry, as numba names them."""
    where = Path(getattr(mod, entry)._cache._cache_path)
    where.mkdir(parents=True, exist_ok=True)
    for s in suffixes:
        (where / f"{mod.__name__}.{entry}-100.py311{s}").write_bytes(b"")


def test_compiled_needs_numba_index_and_data_of_the_function(tmp_path, monkeypatch):
    """numba writes a function's index before its data: only both say it is cached."""
    mod = _fresh_engine(tmp_path, monkeypatch)
    assert not specialize.compiled(mod, "_integrate")
    _cache_files(mod, "_integrate", ".nbi")
    assert not specialize.compiled(mod, "_integrate")
    _cache_files(mod, "_integrate", ".1.nbc")
    assert specialize.compiled(mod, "_integrate")
    assert not specialize.compiled(mod, "run_serial")


def test_a_compile_on_top_of_a_cached_engine_is_announced_once(tmp_path, monkeypatch):
    """A sweep's run_parallel compiles for ~30 s on an engine whose RK4 step is cached:
    without its own notice that was the longest silence of a first `twodof reproduce`
    (35.7 s; bench/first_run.py)."""
    mod = _fresh_engine(tmp_path, monkeypatch)
    said = []
    monkeypatch.setattr(specialize, "on_compile", lambda text, done: said.append((text, done)))
    monkeypatch.setattr(specialize, "_ANNOUNCED", set())
    _cache_files(mod, "_integrate", ".nbi", ".1.nbc")
    specialize.announce(mod, "_integrate", "the RK4 step")          # cached: nothing said
    specialize.announce(mod, "run_parallel")
    specialize.announce(mod, "run_parallel", "the batch engine")
    assert [t for t, _ in said] == ["compiling the simulation engine for ch3-plant (1 rigid "
                                    "joint): first run only, 10-30 s"]
    done = said[0][1]
    assert not done()
    _cache_files(mod, "run_parallel", ".nbi", ".1.nbc")
    assert done()


# ------------------------------------------------------------------ one set of types

def test_every_run_of_an_engine_passes_it_the_same_types(monkeypatch):
    """A read-only array is another numba type, so another compile of the whole engine
    (20 s of a first reproduce: the flexible robot's cascade passed read-only K and J of
    its nominal model, its per-joint controllers writable ones). The cascade, per-joint
    controllers, a digital loop and a batch all pass one set of types."""
    import numba
    import twodof
    from twodof.sim.scenario import build_plant, load_scenario
    scn = load_scenario("planar-flexible")
    robot = build_plant(scn)
    eng = engine_for(robot.kind, True, robot.n)
    seen = {}
    for name in ("run_serial", "run_parallel"):
        real = getattr(eng, name)

        def spy(*args, _real=real, _name=name):
            seen.setdefault(_name, set()).add(tuple(numba.typeof(a) for a in args))
            return _real(*args)
        monkeypatch.setattr(eng, name, spy)
    for entry in scn.controllers:
        twodof.simulate(scn, entry, metrics_only=True, on_diverge="mark")
    twodof.simulate(scn, "pd", metrics_only=True, on_diverge="mark",
                    params={"m1": np.linspace(0.9, 1.1, 64) * robot.rigid.params["m1"]})
    assert len(seen["run_serial"]) == 1 and len(seen["run_parallel"]) == 1
    assert seen["run_serial"] == seen["run_parallel"]


#: a single run, then a batch of 64 (run_parallel) of the same robot, in one process
BATCH_AFTER_SERIAL = """
import numpy as np
import twodof
twodof.simulate("ch3-example", "pd")
twodof.simulate("ch3-example", "pd", params={"wa": np.linspace(2.9, 3.1, 64)}, metrics_only=True)
"""


@pytest.mark.slow          # compiles the 1-joint robot's engine, serial and batch (~20 s)
def test_a_batch_builds_on_the_rk4_step_a_single_run_compiled(tmp_path):
    """run_parallel passes prange's unsigned index to the member's integration: as it
    was, a batch compiled _integrate and _new_work a second time (10-16 s per robot kind
    of a first reproduce); as int64 they are run_serial's."""
    compiled = compiled_in([BATCH_AFTER_SERIAL], tmp_path)
    assert "run_serial" in compiled and "run_parallel" in compiled
    assert compiled.count("_integrate") == 1 and compiled.count("_new_work") == 1
