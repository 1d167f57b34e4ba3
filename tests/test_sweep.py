"""Robustness sweeps (issue 12): sampling, the metrics of a variant against a single run,
kill-and-resume of the process and of a Dask worker, and bad input as one line."""

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from twodof.cli import main
from twodof.sweep import SweepError, load_sweep, run_sweep
from twodof.sweep.store import SweepStore

SWEEP = """
scenario = "planar-rigid"
controllers = ["2dof", "pd"]
samples = {samples}
sampling = "{sampling}"
seed = 7
chunk = {chunk}
[parameters.m1]
uniform = [0.4, 0.5]
[parameters.m2]
relative = [-0.2, 0.2]
[parameters."event1.mL"]
values = [0.0, 0.6, 2.0]
[parameters."event2.torque"]
uniform = [0.0, 10.0]
[requirements]
ss_end = 1e-4
"""


def sweep_file(tmp_path, name="s.toml", samples=12, sampling="sobol", chunk=8, text=None):
    p = tmp_path / name
    p.write_text(text if text is not None else
                 SWEEP.format(samples=samples, sampling=sampling, chunk=chunk))
    return p


def rows(out):
    t = pa.concat_tables([pq.read_table(p) for p in sorted((out / "chunks").glob("*.parquet"))])
    return t.to_pydict()


# ------------------------------------------------------------------ sampling

def test_the_same_file_and_seed_give_the_same_variants_corners_first(tmp_path):
    spec = load_sweep(sweep_file(tmp_path))
    a, b = spec.values(), load_sweep(sweep_file(tmp_path, "t.toml")).values()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k])
    assert spec.n_variants == 12 + 2 ** 4
    corners = np.column_stack([a[k][:16] for k in spec.names])
    lo = np.array([0.4, 1.2, 0.0, 0.0])      # m2 relative to the real plant's 1.5 kg, in
    hi = np.array([0.5, 1.8, 2.0, 10.0])     # decimal: 1.2, not 1.5 * 0.8 = 1.2000000000000002
    assert {tuple(bool(x) for x in np.isclose(c, hi)) for c in corners} == \
        {tuple(b == "1" for b in np.binary_repr(i, 4)) for i in range(16)}
    assert np.all((corners == lo) | np.isclose(corners, hi))
    body = np.column_stack([a[k][16:] for k in spec.names])
    assert np.all((body >= lo) & (body <= hi)) and len({tuple(r) for r in body}) == 12


def test_a_grid_is_the_full_product_and_the_seed_changes_a_sobol_sample(tmp_path):
    text = SWEEP.format(samples=0, sampling="grid", chunk=50).replace(
        "uniform = [0.4, 0.5]", "uniform = [0.4, 0.5]\npoints = 3").replace(
        "relative = [-0.2, 0.2]", "relative = [-0.2, 0.2]\npoints = 2")
    spec = load_sweep(sweep_file(tmp_path, text=text))
    assert spec.n_variants == 16 + 3 * 2 * 3 * 5
    v = spec.values()
    assert sorted(set(np.round(v["m1"][16:], 12))) == [0.4, 0.45, 0.5]
    other = load_sweep(sweep_file(tmp_path, "o.toml", text=SWEEP.format(
        samples=12, sampling="sobol", chunk=8).replace("seed = 7", "seed = 8"))).values()
    assert not np.array_equal(other["m1"][16:], load_sweep(sweep_file(tmp_path)).values()[
        "m1"][16:])


def test_discrete_values_are_equally_likely():
    """values = [0, 0.6, 2]: each takes a third of the unit interval."""
    from twodof.sweep.spec import Parameter
    p = Parameter("x", "values", 0.0, 2.0, values=(0.0, 0.6, 2.0))
    u = np.array([0.0, 0.33, 0.34, 0.66, 0.67, 0.999])
    np.testing.assert_array_equal(p.quantile(u), [0.0, 0.0, 0.6, 0.6, 2.0, 2.0])


def test_a_truncated_normal_is_the_normal_cdf_renormalized_on_its_range():
    """N(5, 0.3²) truncated to [4, 6]: u = (Φ(x) − Φ(a))/(Φ(b) − Φ(a)) with Φ the standard
    normal CDF (scipy.stats.norm) and a, b the standardized bounds; u = 0, 1 are the bounds."""
    from scipy.stats import norm
    from twodof.sweep.spec import Parameter
    p = Parameter("x", "normal", 4.0, 6.0, mean=5.0, std=0.3)
    u = np.array([0.0, 0.1, 0.5, 0.9, 1.0])
    x = p.quantile(u)
    a, b = norm.cdf((4.0 - 5.0) / 0.3), norm.cdf((6.0 - 5.0) / 0.3)
    np.testing.assert_allclose((norm.cdf((x - 5.0) / 0.3) - a) / (b - a), u, atol=1e-12)
    np.testing.assert_allclose(x[[0, 2, 4]], [4.0, 5.0, 6.0], rtol=1e-12)


def test_without_corners_the_variants_are_the_samples(tmp_path):
    text = SWEEP.format(samples=12, sampling="sobol", chunk=8)
    spec = load_sweep(sweep_file(tmp_path, text=text.replace("chunk = 8",
                                                             "chunk = 8\ncorners = false")))
    assert spec.n_variants == 12 and spec.n_chunks == 2
    u = spec.unit_points()
    assert u.shape == (12, 4) and not np.any(np.all((u == 0) | (u == 1), axis=1))


def test_a_chunk_holds_its_variants_times_the_controllers_rows(tmp_path):
    """8 variants x 2 controllers rows a chunk, the last one short (28 variants); a chunk
    file with other rows is refused when the store opens
    (test_an_edited_or_truncated_chunk_is_refused_naming_it)."""
    spec = load_sweep(sweep_file(tmp_path, samples=12, chunk=8))
    store = SweepStore(tmp_path / "out", spec).open()
    assert store.rows_expected(0) == 16 and store.rows_expected(3) == 8   # 28 variants


def test_an_output_directory_with_other_files_is_refused(tmp_path, capsys):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "notes.txt").write_text("mine")
    one_line(["sweep", str(sweep_file(tmp_path, samples=2)), "--out", str(tmp_path / "out")],
             capsys, "is not empty and holds no sweep manifest")
    assert [p.name for p in (tmp_path / "out").iterdir()] == ["notes.txt"]


def test_meets_needs_stability_and_every_bound_with_nan_outside():
    from twodof.sweep.spec import meets
    cols = {"stable": np.array([True, False, True, True]),
            "ss_end.q1": np.array([1e-5, 1e-5, np.nan, 1e-5]),
            "ss_end.q2": np.array([1e-5, 1e-5, 1e-5, 2e-4])}
    np.testing.assert_array_equal(meets(cols, ("q1", "q2"), {"ss_end": 1e-4}),
                                  [True, False, False, False])


def test_metric_columns_mark_a_diverged_variant_unstable():
    from types import SimpleNamespace
    from twodof.sweep.run import metric_columns
    z = np.zeros((2, 1))
    m = SimpleNamespace(diverged=np.array([False, True]), diverged_at=np.array([np.nan, 0.3]),
                        max_abs_e=z, ss_end=z, peak_u=z, iae=z, at_limit=z, ss_before={},
                        settling={})
    cols = metric_columns(SimpleNamespace(metrics_data=m), ["q1"])
    np.testing.assert_array_equal(cols["stable"], [True, False])


def test_the_summary_counts_and_finds_the_worst_variant_by_hand(tmp_path):
    """Two chunks of hand-made rows, two controllers: stable and within-requirement counts,
    and the worst max |e| over both joints and chunks with its variant, joint and
    parameters."""
    from twodof.sweep.summary import summarize
    spec = load_sweep(sweep_file(tmp_path))

    def chunk(variants, stable, e1, e2):
        n = len(variants)
        d = {"variant": np.array(variants), "controller": np.array(["pd"] * n, dtype=object),
             "stable": np.array(stable), "meets": np.array(stable)}
        for met in ("max_abs_e", "ss_end", "peak_u", "iae"):
            d[f"{met}.q1"], d[f"{met}.q2"] = np.array(e1, float), np.array(e2, float)
        for name in spec.names:
            d[f"p.{name}"] = np.array(variants, float) / 10
        return d
    s = summarize(spec, [chunk([0, 1, 2], [True, False, True], [0.1, 5.0, 0.2], [0.3, 0.1, 0.1]),
                         chunk([3, 4], [True, True], [0.1, 0.1], [0.9, 0.2])])
    pd = s.controllers["pd"]
    assert (pd.variants, pd.stable, pd.meets) == (5, 4, 4)
    value, variant, params, joint = pd.worst["max_abs_e"]
    assert (value, variant, joint) == (5.0, 1, "q1") and params["m1"] == 0.1
    assert s.controllers["2dof"].variants == 0


def test_the_rerun_command_carries_the_exact_floats(tmp_path):
    from twodof.sweep.summary import rerun_command
    spec = load_sweep(sweep_file(tmp_path))
    cmd = rerun_command(spec, "pd", {"m1": 0.1 + 0.2, "m2": 1.5})
    assert cmd.endswith("--controller pd --params m1=0.30000000000000004,m2=1.5")


# ------------------------------------------------------------------ results

def test_a_sampled_variants_metrics_equal_a_single_simulate_with_its_params(tmp_path, capsys):
    """The worst PD variant of the sweep, re-run with the command the summary prints."""
    f = sweep_file(tmp_path)
    assert main(["sweep", str(f), "--out", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    assert "within requirements" in out and (tmp_path / "out" / "summary.html").exists()
    d = rows(tmp_path / "out")
    spec = load_sweep(f)
    pd_rows = [i for i, c in enumerate(d["controller"]) if c == "pd"]
    i = max(pd_rows, key=lambda i: d["max_abs_e.q1"][i])
    params = ",".join(f"{n}={d['p.' + n][i]!r}" for n in spec.names)
    assert main(["simulate", "planar-rigid", "--controller", "pd", "--params", params,
                 "--out", str(tmp_path / "single")]) == 0
    capsys.readouterr()
    single = json.loads(next((tmp_path / "single").glob("planar-rigid/params-*/pd_metrics.json"))
                        .read_text())
    for jn in ("q1", "q2"):
        m = single["joints"][jn]
        for key in ("max_abs_e", "ss_end", "peak_u", "iae"):
            assert d[f"{key}.{jn}"][i] == m[key], (key, jn)
        for ev, v in m["ss_before"].items():
            assert d[f"ss_before.{ev}.{jn}"][i] == v


def test_each_variant_is_stored_once_per_controller(tmp_path):
    spec = load_sweep(sweep_file(tmp_path, samples=20, chunk=7))
    run_sweep(spec, tmp_path / "out", progress=False)
    d = rows(tmp_path / "out")
    for c in spec.controllers:
        got = sorted(v for v, cc in zip(d["variant"], d["controller"]) if cc == c)
        assert got == list(range(spec.n_variants))
    m = json.loads((tmp_path / "out" / "manifest.json").read_text())
    assert m["chunks_done"] == list(range(spec.n_chunks)) and m["digest"] == spec.digest


def _kill_after_chunks(cmd, out, chunks):
    """Start `cmd` and SIGKILL it once `chunks` chunks are stored (an event: the first
    chunk includes compiling the engine, which takes what it takes on a loaded machine;
    the only limit is 10 minutes against a hang)."""
    p = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    end = time.monotonic() + 600
    while True:
        try:
            if len(json.loads((out / "manifest.json").read_text())["chunks_done"]) >= chunks:
                break
        except (OSError, ValueError):
            pass
        assert p.poll() is None, "the sweep ended before it could be killed mid-run"
        assert time.monotonic() < end, f"no {chunks} chunks stored after 10 minutes"
        time.sleep(0.02)
    p.send_signal(signal.SIGKILL)
    p.wait(timeout=600)


@pytest.mark.slow
def test_a_killed_sweep_resumes_without_losing_or_duplicating_a_variant(tmp_path):
    f = sweep_file(tmp_path, samples=48, chunk=4)
    spec = load_sweep(f)
    out = tmp_path / "out"
    cmd = [sys.executable, "-m", "twodof.cli", "sweep", str(f), "--out", str(out)]
    _kill_after_chunks(cmd, out, 3)
    done = SweepStore(out, spec).done()
    assert 3 <= len(done) < spec.n_chunks, done       # killed mid-run
    stamps = {k: SweepStore(out, spec).chunk_path(k).stat().st_mtime_ns for k in done}
    assert subprocess.run(cmd, capture_output=True, timeout=600).returncode == 0
    # resumed, not restarted: the chunks done before the kill were not run again
    assert all(SweepStore(out, spec).chunk_path(k).stat().st_mtime_ns == t
               for k, t in stamps.items())
    d = rows(out)
    for c in spec.controllers:
        assert sorted(v for v, cc in zip(d["variant"], d["controller"]) if cc == c) == \
            list(range(spec.n_variants))
    run_sweep(spec, tmp_path / "whole", progress=False)
    whole = rows(tmp_path / "whole")
    order = np.lexsort((d["controller"], d["variant"]))
    worder = np.lexsort((whole["controller"], whole["variant"]))
    np.testing.assert_array_equal(np.asarray(d["ss_end.q1"])[order],
                                  np.asarray(whole["ss_end.q1"])[worder])


@pytest.mark.slow
def test_a_dask_worker_killed_mid_sweep_has_its_chunk_run_again(tmp_path):
    from dask.distributed import Client, LocalCluster
    spec = load_sweep(sweep_file(tmp_path, samples=40, chunk=4))
    cluster = LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                           dashboard_address=None, env={"NUMBA_NUM_THREADS": "1"})
    client = Client(cluster)
    killed = []

    def kill_a_worker(k):
        """After the first stored chunk: SIGKILL a worker that is running a chunk now."""
        if killed:
            return
        for _ in range(60000):          # until a worker is busy; 10 minutes against a hang
            busy = [w for w, tasks in client.processing().items() if tasks]
            if busy:
                pid = client.run(os.getpid, workers=[busy[0]])[busy[0]]
                os.kill(pid, signal.SIGKILL)
                killed.append(pid)
                return
            time.sleep(0.01)
    try:
        run_sweep(spec, tmp_path / "out", scheduler=cluster.scheduler_address,
                  progress=False, on_chunk=kill_a_worker)
    finally:
        client.close()
        cluster.close()
    assert killed, "no worker was busy to kill"
    d = rows(tmp_path / "out")
    for c in spec.controllers:
        assert sorted(v for v, cc in zip(d["variant"], d["controller"]) if cc == c) == \
            list(range(spec.n_variants))


# ------------------------------------------------------------------ bad input

def one_line(argv, capsys, words):
    assert main(argv) == 2
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in err and words in lines[0], err
    return lines[0]


@pytest.mark.parametrize("edit, words", [
    (("[parameters.m1]", "[parameters.mass1]"), "unknown parameter 'mass1'"),
    (("[parameters.m1]", "[parameters.\"event9.mL\"]"), "event<i>.<key>, i = 1..2"),
    (("uniform = [0.4, 0.5]", "uniform = [0.5, 0.5]"), "an empty range"),
    (("relative = [-0.2, 0.2]", "relative = [-1.5, 0.2]"), "which the plant refuses"),
    (("relative = [-0.2, 0.2]", "normal = [1.3, 0.1]"), "give truncate"),
    (("samples = 12", "samples = 12\nsampling2 = 1"), "unknown key 'sampling2'"),
    (("controllers = [\"2dof\", \"pd\"]", "controllers = [\"lqr\"]"), "no controller 'lqr'"),
    (("[requirements]", "[requirements\n"), "not valid TOML"),
    (("values = [0.0, 0.6, 2.0]", "uniform = [-5.0, 0.6]"), "which event 1 refuses"),
    (("chunk = 8", "chunk = 0.5"), "chunk must be a whole number >= 1"),
    (("seed = 7", "seed = 1.5"), "seed must be a whole number"),
    (("controllers = [\"2dof\", \"pd\"]", "controllers = [\"pd\", \"pd\"]"), "at most once"),
    # the command line's number limits (a mass up to 1e308 ran, with an overflow warning)
    (("uniform = [0.4, 0.5]", "uniform = [0.4, 1e308]"), "1e+308 is outside 1e-150..1e150"),
    (("values = [0.0, 0.6, 2.0]", "values = [0.0, 1e-200]"), "outside 1e-150..1e150"),
    (("relative = [-0.2, 0.2]", "normal = [1e200, 0.1]\ntruncate = [0.0, 2.0]"),
     "outside 1e-150..1e150"),
    (("relative = [-0.2, 0.2]", "normal = [1.3, 0.1]\ntruncate = [0.0, 1e151]"),
     "outside 1e-150..1e150"),
    (("ss_end = 1e-4", "ss_end = 1e-300"), "outside 1e-150..1e150"),
])
def test_a_bad_sweep_file_is_one_line_and_writes_nothing(tmp_path, capsys, edit, words):
    f = sweep_file(tmp_path, text=SWEEP.format(samples=12, sampling="sobol",
                                               chunk=8).replace(*edit))
    one_line(["sweep", str(f), "--out", str(tmp_path / "out")], capsys, words)
    assert not (tmp_path / "out").exists()


def test_a_directory_holding_another_sweep_is_refused(tmp_path, capsys):
    assert main(["sweep", str(sweep_file(tmp_path, samples=2)), "--out",
                 str(tmp_path / "out")]) == 0
    capsys.readouterr()
    before = sorted(p.name for p in (tmp_path / "out" / "chunks").iterdir())
    other = sweep_file(tmp_path, "other.toml", samples=3)
    one_line(["sweep", str(other), "--out", str(tmp_path / "out")], capsys,
             "holds another sweep")
    assert sorted(p.name for p in (tmp_path / "out" / "chunks").iterdir()) == before


@pytest.mark.parametrize("where", [pytest.param("tcp://127.0.0.1:9", marks=pytest.mark.slow),
                                   "garbage"])     # the first waits out Client's 10 s timeout
def test_an_unreachable_scheduler_is_one_line_and_writes_nothing(tmp_path, capsys, where):
    one_line(["sweep", str(sweep_file(tmp_path, samples=2)), "--out", str(tmp_path / "o"),
              "--scheduler", where], capsys, "cannot reach the Dask scheduler")
    assert not (tmp_path / "o").exists()


def test_a_changed_scenario_is_another_sweep_not_a_resume(tmp_path, capsys):
    """The digest covered only the sweep file: editing the scenario's PD gains and
    re-running mixed chunks of two plants' results in one summary."""
    from twodof.sim.scenario import shipped_text
    scn = tmp_path / "myscn.toml"
    scn.write_text(shipped_text("planar-rigid"))
    f = sweep_file(tmp_path, text=SWEEP.format(samples=2, sampling="sobol", chunk=8).replace(
        'scenario = "planar-rigid"', 'scenario = "myscn.toml"'))
    out = str(tmp_path / "out")
    assert main(["sweep", str(f), "--out", out]) == 0
    capsys.readouterr()
    scn.write_text(shipped_text("planar-rigid").replace("Kp = [2000.0, 2000.0]",
                                                        "Kp = [20.0, 20.0]"))
    one_line(["sweep", str(f), "--out", out], capsys, "holds another sweep")


def test_chunks_of_the_unit_points_are_slices_of_the_whole(tmp_path):
    """A chunk's samples are generated for its range only (memory bounded by the chunk);
    they must be the same numbers as the whole design, for every sampling."""
    for sampling in ("sobol", "random", "lhs", "grid"):
        text = SWEEP.format(samples=37, sampling=sampling, chunk=5)
        if sampling == "grid":
            text = text.replace("uniform = [0.4, 0.5]", "uniform = [0.4, 0.5]\npoints = 3")
        spec = load_sweep(sweep_file(tmp_path, f"{sampling}.toml", text=text))
        whole = spec.unit_points()
        assert whole.shape == (spec.n_variants, 4)
        parts = np.vstack([spec.unit_points(lo, lo + 5) for lo in range(0, spec.n_variants, 5)])
        np.testing.assert_array_equal(parts, whole)


def test_a_sweep_file_without_the_toml_suffix_finds_its_scenario(tmp_path):
    from twodof.sim.scenario import shipped_text
    (tmp_path / "myscn.toml").write_text(shipped_text("planar-rigid"))
    f = sweep_file(tmp_path, "minesweep", text=SWEEP.format(samples=2, sampling="sobol",
                                                           chunk=8).replace(
        'scenario = "planar-rigid"', 'scenario = "myscn.toml"'))
    assert load_sweep(f).scenario == str((tmp_path / "myscn.toml").resolve())


def test_simulate_params_names_an_unknown_parameter(capsys):
    one_line(["simulate", "planar-rigid", "--params", "m9=1"], capsys, "unknown parameter 'm9'")
    one_line(["simulate", "planar-rigid", "--params", "m1=x"], capsys, "is not NAME=NUMBER")


@pytest.mark.parametrize("params, words", [("m1=-1", "m1 must be >= 0"),
                                           ("event1.mL=-2", "which event 1 refuses"),
                                           ("m1=0.4,m1=0.5", "m1 given twice"),
                                           ("", "give NAME=VALUE pairs")])
def test_simulate_params_refused_before_anything_is_written(tmp_path, capsys, params, words):
    one_line(["simulate", "planar-rigid", "--controller", "pd", "--params", params, "--out",
              str(tmp_path / "o")], capsys, words)
    assert not (tmp_path / "o").exists()


def test_load_sweep_raises_sweep_error(tmp_path):
    with pytest.raises(SweepError, match="needs exactly one of"):
        load_sweep(sweep_file(tmp_path, text=SWEEP.format(samples=1, sampling="lhs", chunk=1)
                              .replace("uniform = [0.4, 0.5]", "")))


# ------------------------------------------------------------------ the store: provenance

SMALL = """
scenario = "planar-rigid"
controllers = ["pd"]
samples = 4
seed = {seed}
chunk = 4
[parameters.m1]
uniform = [0.4, 0.5]
[parameters.m2]
relative = [-0.2, 0.2]
[requirements]
ss_end = 1e-4
"""


def small(tmp_path, name="a", seed=7, run=True):
    """A finished sweep of 8 variants in 2 chunks (4 corners, 4 Sobol samples), PD only:
    (sweep file, out dir)."""
    f = sweep_file(tmp_path, f"{name}.toml", text=SMALL.format(seed=seed))
    out = tmp_path / name
    if run:
        run_sweep(load_sweep(f), out, progress=False).close()
    return f, out


def manifest(out):
    return json.loads((out / "manifest.json").read_text())


def set_manifest(out, m):
    (out / "manifest.json").write_text(json.dumps(m))


def record(out, k):
    """Record chunk k's present content as committed (a forger who also edits the
    manifest): the checks behind the hash must then refuse it."""
    import hashlib
    m = manifest(out)
    m["sha256"][str(k)] = hashlib.sha256((out / "chunks" / f"chunk-{k:06d}.parquet")
                                         .read_bytes()).hexdigest()
    set_manifest(out, m)


def rewrite_chunk(out, k, edit):
    """Chunk k read, `edit(table) -> table` applied, written back (its metadata kept)."""
    p = out / "chunks" / f"chunk-{k:06d}.parquet"
    t = pq.read_table(p)
    pq.write_table(edit(t).replace_schema_metadata(t.schema.metadata), p)


def assert_same_rows(a, b):
    assert list(a) == list(b)
    for c in a:
        np.testing.assert_array_equal(np.asarray(a[c]), np.asarray(b[c]), err_msg=c)


def test_a_chunk_copied_from_another_sweep_is_refused_naming_it(tmp_path, capsys):
    """store.done() checked only a row count: chunk 0 of a seed-8 sweep, copied into the
    seed-7 sweep's folder, was summarized as the seed-7 sweep's own variants."""
    f, out = small(tmp_path)
    _, other = small(tmp_path, "b", seed=8)
    (out / "chunks" / "chunk-000000.parquet").write_bytes(
        (other / "chunks" / "chunk-000000.parquet").read_bytes())
    line = one_line(["sweep", str(f), "--out", str(out)], capsys, "chunk-000000.parquet")
    assert "SHA-256" in line
    # also when the manifest is made to agree: the chunk's own metadata says whose it is
    record(out, 0)
    one_line(["sweep", str(f), "--out", str(out)], capsys, "another sweep")


def test_an_edited_or_truncated_chunk_is_refused_naming_it(tmp_path, capsys):
    f, out = small(tmp_path)
    p = out / "chunks" / "chunk-000001.parquet"
    whole = p.read_bytes()
    rewrite_chunk(out, 1, lambda t: t.set_column(t.column_names.index("ss_end.q1"),
                                                 "ss_end.q1", pa.array([0.0] * t.num_rows)))
    one_line(["sweep", str(f), "--out", str(out)], capsys, "chunk-000001.parquet")
    p.write_bytes(whole[:len(whole) // 2])
    one_line(["sweep", str(f), "--out", str(out)], capsys, "chunk-000001.parquet")
    p.write_bytes(whole)
    assert main(["sweep", str(f), "--out", str(out)]) == 0


def test_a_chunk_the_manifest_never_recorded_is_refused(tmp_path, capsys):
    """A chunk file is in place only after its hash is in the manifest: one without a
    record was not written by this sweep."""
    f, out = small(tmp_path)
    m = manifest(out)
    del m["sha256"]["1"]
    m["chunks_done"] = [0]
    set_manifest(out, m)
    one_line(["sweep", str(f), "--out", str(out)], capsys, "chunk-000001.parquet")


def test_forged_chunk_contents_are_refused_even_with_a_matching_hash(tmp_path, capsys):
    """Edited parameters, a renamed column, rows cut off, a chunk moved to another index:
    each with the manifest's hash recomputed, so that only the chunk's own checks can
    see it."""
    f, out = small(tmp_path)
    whole = {k: (out / "chunks" / f"chunk-{k:06d}.parquet").read_bytes() for k in (0, 1)}
    edits = [
        (lambda t: t.set_column(t.column_names.index("p.m1"), "p.m1",
                                pa.array([9.0] * t.num_rows)), "p.m1"),
        (lambda t: t.rename_columns([c.replace("ss_end", "ss_fin") for c in t.column_names]),
         "ss_end.q1"),
        (lambda t: t.drop_columns(["meets"]), "meets"),
        (lambda t: t.set_column(t.column_names.index("meets"), "meets",
                                pa.array([not v for v in t.column("meets").to_pylist()])),
         "meets"),
        (lambda t: t.slice(0, t.num_rows - 2), "rows, expected"),      # rows cut off
    ]
    for edit, words in edits:
        rewrite_chunk(out, 1, edit)
        record(out, 1)
        line = one_line(["sweep", str(f), "--out", str(out)], capsys, "chunk-000001.parquet")
        assert words in line, line
        (out / "chunks" / "chunk-000001.parquet").write_bytes(whole[1])
        record(out, 1)
    (out / "chunks" / "chunk-000001.parquet").write_bytes(whole[0])     # chunk 0 as chunk 1
    record(out, 1)
    one_line(["sweep", str(f), "--out", str(out)], capsys, "chunk-000001.parquet")
    # a column name that is not UTF-8 (found by the fuzzer: pyarrow's UnicodeDecodeError)
    (out / "chunks" / "chunk-000001.parquet").write_bytes(
        whole[1].replace(b"ss_end.q1", b"ss_end.q\xe2"))
    record(out, 1)
    one_line(["sweep", str(f), "--out", str(out)], capsys, "chunk-000001.parquet")


def test_a_chunk_file_is_put_in_place_only_after_its_hash_is_recorded(tmp_path,
                                                                      monkeypatch):
    """The commit order, seen at each rename of a chunk file into place: the manifest
    on disk already holds that file's SHA-256 (so a kill at any point leaves no chunk
    file without its record)."""
    import hashlib
    f, out = small(tmp_path, run=False)
    real, seen = os.replace, []

    def replace(src, dst):
        if str(dst).endswith(".parquet"):
            k = int(os.path.basename(dst)[6:12])
            assert manifest(out)["sha256"][str(k)] == hashlib.sha256(
                open(src, "rb").read()).hexdigest()
            assert not os.path.exists(dst)
            seen.append(k)
        return real(src, dst)
    monkeypatch.setattr(os, "replace", replace)
    run_sweep(load_sweep(f), out, progress=False).close()
    assert seen == [0, 1]


def test_a_kill_between_the_hash_record_and_the_rename_resumes(tmp_path):
    """The commit order: chunk bytes to a temporary file, their hash into the manifest,
    then the rename. Killed after the record (the chunk file not yet in place, its
    temporary file left behind), or after the rename (the manifest's chunks_done not yet
    updated): both resume, and the result equals an unbroken run."""
    f, out = small(tmp_path)
    spec = load_sweep(f)
    before = rows(out)
    p1 = out / "chunks" / "chunk-000001.parquet"
    stale = out / "chunks" / ".chunk-000001.parquet.x1y2.tmp"
    p1.rename(stale)                             # recorded, not renamed
    m = manifest(out)
    m["chunks_done"] = [0]
    set_manifest(out, m)
    stamp0 = (out / "chunks" / "chunk-000000.parquet").stat().st_mtime_ns
    store = run_sweep(spec, out, progress=False)
    store.close()
    assert not stale.exists()
    assert_same_rows(rows(out), before)
    assert (out / "chunks" / "chunk-000000.parquet").stat().st_mtime_ns == stamp0
    m = manifest(out)
    m["chunks_done"] = [0]                       # renamed, chunks_done not yet updated
    set_manifest(out, m)
    stamp1 = p1.stat().st_mtime_ns
    run_sweep(spec, out, progress=False).close()
    assert p1.stat().st_mtime_ns == stamp1 and manifest(out)["chunks_done"] == [0, 1]


# ------------------------------------------------------------------ the store: special files

def test_a_fifo_as_a_chunk_is_refused_not_a_hang(tmp_path):
    """pq.read_metadata opened a FIFO blocking: `twodof sweep` hung, deaf to SIGTERM."""
    f, out = small(tmp_path)
    p = out / "chunks" / "chunk-000001.parquet"
    p.unlink()
    os.mkfifo(p)
    r = subprocess.run([sys.executable, "-m", "twodof.cli", "sweep", str(f), "--out", str(out)],
                       capture_output=True, text=True, timeout=120)
    lines = r.stderr.strip().splitlines()
    assert r.returncode == 2 and len(lines) == 1, r.stderr
    assert "chunk-000001.parquet" in lines[0] and "FIFO" in lines[0], lines[0]


@pytest.mark.parametrize("what", ["symlink", "directory"])
def test_a_chunk_that_is_a_symlink_or_a_directory_is_refused(tmp_path, capsys, what):
    f, out = small(tmp_path)
    p = out / "chunks" / "chunk-000001.parquet"
    elsewhere = tmp_path / "elsewhere.parquet"
    p.rename(elsewhere)
    if what == "symlink":
        p.symlink_to(elsewhere)
    else:
        p.mkdir()
    one_line(["sweep", str(f), "--out", str(out)], capsys, "chunk-000001.parquet")


def test_a_chunks_symlink_out_of_the_folder_is_refused(tmp_path, capsys):
    """chunks/ -> elsewhere: the resumed sweep wrote its chunk files outside --out."""
    f, out = small(tmp_path)
    (out / "chunks" / "chunk-000001.parquet").unlink()
    m = manifest(out)
    del m["sha256"]["1"]
    m["chunks_done"] = [0]
    set_manifest(out, m)
    elsewhere = tmp_path / "elsewhere"
    (out / "chunks").rename(elsewhere)
    (out / "chunks").symlink_to(elsewhere)
    one_line(["sweep", str(f), "--out", str(out)], capsys, "symbolic link")
    assert sorted(p.name for p in elsewhere.iterdir()) == ["chunk-000000.parquet"]


@pytest.mark.parametrize("text", ["[]", "null", "5", '"sweep"', "{", "\x00\xff", "[" * 100000])
def test_a_manifest_that_is_not_a_json_object_is_one_line(tmp_path, capsys, text):
    """json.loads("[]") and then m.get(...): an internal error, exit 1."""
    f, out = small(tmp_path)
    (out / "manifest.json").write_text(text, errors="surrogateescape")
    one_line(["sweep", str(f), "--out", str(out)], capsys, "manifest.json")


@pytest.mark.parametrize("key, value", [
    ("version", "2"), ("version", True), ("version", 1), ("digest", 5), ("chunks", "2"),
    ("chunks", 3), ("variants", 9), ("chunk", 4.0), ("chunks_done", {"0": 1}),
    ("chunks_done", [0, 0]), ("chunks_done", [7]), ("chunks_done", ["0"]), ("sha256", []),
    ("sha256", {"x": "0" * 64}), ("sha256", {"0": 5}), ("sha256", {"0": "zz"}),
    ("sha256", {"00": "0" * 64}), ("controllers", "pd"), ("controllers", ["pid"]),
    ("parameters", [1]), ("seed", None), ("sampling", ["sobol"]), ("spec", 0),
    ("origin", []), ("twodof", {}), ("scenario", 1.5), ("extra", 1), ("columns", []),
    ("columns", ["variant"]), ("columns", "variant"), ("columns", [1])])
def test_a_manifest_with_a_wrong_type_or_value_is_one_line(tmp_path, capsys, key, value):
    f, out = small(tmp_path)
    m = manifest(out)
    m[key] = value
    set_manifest(out, m)
    line = one_line(["sweep", str(f), "--out", str(out)], capsys, "manifest.json")
    assert key in line, line


@pytest.mark.parametrize("key", ["format", "version", "digest", "sha256", "chunks_done",
                                 "variants", "columns", "spec"])
def test_a_manifest_without_a_key_is_one_line(tmp_path, capsys, key):
    f, out = small(tmp_path)
    m = manifest(out)
    del m[key]
    set_manifest(out, m)
    one_line(["sweep", str(f), "--out", str(out)], capsys, "manifest.json")


# ------------------------------------------------------------------ the store: the lock

def test_a_folder_of_other_files_is_refused_and_left_as_it_was(tmp_path, capsys):
    f, out = small(tmp_path, run=False)
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    one_line(["sweep", str(f), "--out", str(out)], capsys, "not empty")
    assert sorted(p.name for p in out.iterdir()) == ["notes.txt"]


def test_a_sweep_into_a_folder_another_sweep_holds_is_refused(tmp_path, capsys):
    """Two sweeps started at once into one new folder both passed the empty-folder
    check. The lock is held from the test: no race to win or lose."""
    import fcntl

    from twodof.sweep.store import LOCK
    f, out = small(tmp_path, run=False)
    out.mkdir()
    with open(out / LOCK, "w") as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        line = one_line(["sweep", str(f), "--out", str(out)], capsys, "another sweep is "
                        f"writing into {out}")
        assert "Traceback" not in line
    assert sorted(p.name for p in out.iterdir()) == [LOCK]
    assert main(["sweep", str(f), "--out", str(out)]) == 0          # released: it runs


def test_a_second_sweep_started_while_the_first_runs_is_refused(tmp_path, capsys):
    """The second sweep starts from the first one's chunk hook: the first holds the
    folder then, whatever the machine's speed."""
    f, out = small(tmp_path, run=False)
    codes = []

    def second(k):
        if not codes:
            codes.append(main(["sweep", str(f), "--out", str(out)]))
            codes.append(capsys.readouterr().err)
    run_sweep(load_sweep(f), out, progress=False, on_chunk=second).close()
    assert codes[0] == 2 and f"another sweep is writing into {out}" in codes[1], codes
    assert len(codes[1].strip().splitlines()) == 1
    assert manifest(out)["chunks_done"] == [0, 1]


def test_out_empty_is_refused_not_the_current_folder(tmp_path, capsys, monkeypatch):
    """--out "" was the current folder: an empty one took the sweep's files."""
    f, _ = small(tmp_path, run=False)
    (tmp_path / "empty").mkdir()
    monkeypatch.chdir(tmp_path / "empty")
    one_line(["sweep", str(f), "--out", ""], capsys, "--out")
    assert not any((tmp_path / "empty").iterdir())


# ------------------------------------------------------------------ physical plants

def test_a_box_corner_without_inertia_is_refused(tmp_path, capsys):
    """Every parameter alone may reach 0 (a massless link is allowed), but the corner
    where all four do is a planar arm with H(q0) = 0: it ran, exit 0."""
    text = SMALL.format(seed=7).replace("[parameters.m1]\nuniform = [0.4, 0.5]\n"
                                        "[parameters.m2]\nrelative = [-0.2, 0.2]\n", "")
    for name in ("m1", "m2", "J1", "J2"):
        text += f"[parameters.{name}]\nuniform = [0.0, 1.0]\n"
    f = sweep_file(tmp_path, text=text)
    line = one_line(["sweep", str(f), "--out", str(tmp_path / "o")], capsys,
                    "the corner m1=0, m2=0, J1=0, J2=0 of the box")
    assert "mass matrix" in line and "positive definite" in line, line
    assert not (tmp_path / "o").exists()


UR5 = """
scenario = "ur5-pick"
controllers = ["pd"]
samples = 2
[parameters.I1xx]
relative = [{lo}, 0.0]
[parameters.I1zz]
relative = [{lo}, 0.0]
"""


def test_a_chain_links_inertia_must_be_a_rigid_bodys_at_every_corner(tmp_path, capsys):
    """The UR5's link 1 (Ixx = Iyy = 0.0108, Izz = 0.0070 kg m^2) with Ixx and Izz each
    down to half: each end alone is a rigid body, the corner where both are low breaks
    Iyy <= Ixx + Izz. Down to a fifth, Ixx alone already breaks it."""
    f = sweep_file(tmp_path, text=UR5.format(lo=-0.5))
    line = one_line(["sweep", str(f), "--out", str(tmp_path / "o")], capsys, "corner")
    assert "triangle inequality" in line and "I1xx=" in line, line
    f = sweep_file(tmp_path, text=UR5.format(lo=-0.8))
    line = one_line(["sweep", str(f), "--out", str(tmp_path / "o")], capsys,
                    "[parameters.I1xx] reaches")
    assert "triangle inequality" in line, line
    assert not (tmp_path / "o").exists()


def test_a_negative_mass_is_refused_at_either_end(tmp_path, capsys):
    f = sweep_file(tmp_path, text=SMALL.format(seed=7).replace("uniform = [0.4, 0.5]",
                                                               "uniform = [-0.1, 0.5]"))
    one_line(["sweep", str(f), "--out", str(tmp_path / "o")], capsys, "m1 must be >= 0")


# ------------------------------------------------------------------ what a variant number is

def test_the_reports_variant_range_says_what_the_variants_are():
    """The report's "variants 1024..1087" was unexplained: they are the first 64 points
    of the sweep's scrambled Sobol sequence (seed 1999), after the 2^10 corners."""
    from scipy.stats import qmc

    from twodof.sweep import summary as S
    spec = load_sweep("planar-rigid")
    assert S.variant_range(spec, 1024, 1088) == (
        "variants 1024–1087 (the first 64 of the 1024 Sobol samples, after the 1024 "
        "corners of the box)")
    u = spec.unit_points(0, 1088)
    assert set(np.unique(u[:1024])) == {0.0, 1.0} and len({tuple(r) for r in u[:1024]}) == 1024
    np.testing.assert_array_equal(u[1024:], qmc.Sobol(10, scramble=True, seed=1999).random(64))
    assert S.variant_range(spec, 0, 1024) == "variants 0–1023 (the 1024 corners of the box)"
    assert S.variant_range(spec, 1030, 1040) == (
        "variants 1030–1039 (Sobol samples 7–16 of 1024, after the 1024 corners of the box)")


def test_the_sweep_summary_says_how_variants_are_numbered(tmp_path, capsys):
    f, out = small(tmp_path, run=False)
    assert main(["sweep", str(f), "--out", str(out)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[:2] == ["8 variants of planar-rigid over m1, m2",
                         "variants 0..3 are the 4 corners of the box, 4..7 are 4 Sobol "
                         "samples (seed 7)"]
