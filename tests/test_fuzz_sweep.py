"""A seeded fuzzer over sweep stores (issue 23): a finished small sweep's folder, its
manifest and its chunk files mutated — every manifest key removed, of a wrong type or a
wrong value, the manifest not an object, truncated or binary; chunks truncated, bytes
flipped, metadata changed, columns renamed, values edited, swapped between two sweeps or
within one, replaced by a FIFO, a symbolic link or a directory; with and without the
manifest's hash re-recorded to match (a forger's edit) — and resumed through the command
line. Every outcome must be exit 0 with the unbroken sweep's result (the mutation was
harmless: a chunk removed is run again) or one line `twodof: error: ...` naming the
store, exit 2: never a traceback, an internal error, a hang, or results mixed in.

A fixed count of mutants, not a time budget: 200 in the slow test
(TWODOF_FUZZ_SWEEP=N for more, TWODOF_FUZZ_SEED for another sequence), and each kind
once in the quick one (QUICK). A hang fails the mutant (SIGALRM), or, inside C code,
ends the run through faulthandler (its dump in hang.txt): never a silent wait.
"""

import faulthandler
import functools
import hashlib
import json
import os
import random
import shutil
import signal

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq
import pytest

from twodof.cli import main
from twodof.sweep import load_sweep, run_sweep
from twodof.sweep import summary as S
from twodof.sweep.store import SweepStore

N = int(os.environ.get("TWODOF_FUZZ_SWEEP", "200"))
SEED = int(os.environ.get("TWODOF_FUZZ_SEED", "1999"))
#: a mutant that has not ended by then is a hang (a resume here takes well under 10 s)
HANG = 300

SMALL = """scenario = "planar-rigid"
controllers = ["pd"]
samples = 8
seed = {seed}
chunk = 4
[parameters.m1]
uniform = [0.4, 0.5]
[parameters.m2]
relative = [-0.2, 0.2]
[requirements]
ss_end = 1e-4
"""


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    """Two finished sweeps of 12 variants in 3 chunks (seeds 7 and 8), their files'
    bytes, and the pristine result: {seed: (sweep file, folder, rows, summary lines)}."""
    base = tmp_path_factory.mktemp("sweeps")
    out = {}
    for seed in (7, 8):
        f = base / f"s{seed}.toml"
        f.write_text(SMALL.format(seed=seed))
        spec = load_sweep(f)
        d = base / f"pristine{seed}"
        with run_sweep(spec, d, progress=False) as store:
            lines = S.text(S.summarize(spec, store.tables())).splitlines()
        out[seed] = (f, d, rows(d), lines)
    return out


def rows(d):
    t = pa.concat_tables([pq.read_table(p) for p in sorted((d / "chunks").iterdir())])
    return {c: np.asarray(t.column(c).to_numpy(zero_copy_only=False)) for c in t.column_names}


def same_rows(a, b):
    return list(a) == list(b) and all(
        a[c].shape == b[c].shape and (np.array_equal(a[c], b[c], equal_nan=True)
                                      if a[c].dtype.kind == "f" else np.array_equal(a[c], b[c]))
        for c in a)


# ------------------------------------------------------------------ mutations

JUNK = [None, True, False, 0, -1, 7, 1.5, float("1e308"), "", "x", [], [0], ["x"], {},
        {"0": 1}, {"a": "b"}]


def _manifest(d):
    return json.loads((d / "manifest.json").read_text())


def _put_manifest(d, m, text=None):
    (d / "manifest.json").write_text(json.dumps(m) if text is None else text,
                                     errors="surrogateescape")


def _rerecord(d, k):
    """The manifest's hash of chunk k made to match its present bytes (a forger)."""
    m = _manifest(d)
    p = d / "chunks" / f"chunk-{k:06d}.parquet"
    if p.is_file() and not p.is_symlink():
        m["sha256"][str(k)] = hashlib.sha256(p.read_bytes()).hexdigest()
        _put_manifest(d, m)


def _wrong_value(rng, key, v):
    """A value of the right JSON type but wrong for this sweep (or, for some keys, a
    harmless one: the origin, the scenario's path and the spec text may change)."""
    if isinstance(v, bool):
        return not v
    if isinstance(v, int):
        return rng.choice([v + 1, v - 1, -v - 1, 10**30, 2**63])
    if isinstance(v, str):
        return rng.choice([v + "x", v[:-1], "", v.upper(), "\x00" + v, "é" * 300])
    if isinstance(v, list):
        return rng.choice([v + v[:1], v[::-1] + ["x"], [], v[:-1], [10**6]]) if v else [0]
    if isinstance(v, dict):
        w = dict(v)
        choice = rng.randrange(5)
        if choice == 0 and w:
            w.pop(rng.choice(sorted(w)))
        elif choice == 1:
            w[str(rng.choice([3, 99, -1]))] = "0" * 64
        elif choice == 2 and w:
            k = rng.choice(sorted(w))
            h = w[k]
            i = rng.randrange(len(h))
            w[k] = h[:i] + ("0" if h[i] != "0" else "1") + h[i + 1:]
        elif choice == 3 and len(w) > 1:
            a, b = rng.sample(sorted(w), 2)
            w[a], w[b] = w[b], w[a]
        else:
            w["0" + (rng.choice(sorted(w)) if w else "0")] = "f" * 64
        return w
    return v


def m_manifest_key(rng, d, other, how=None):
    m = _manifest(d)
    key = rng.choice(sorted(m))
    how = how or rng.choice(["remove", "type", "value", "value"])
    if how == "remove":
        del m[key]
    elif how == "type":
        m[key] = rng.choice([j for j in JUNK if type(j) is not type(m[key])])
    else:
        m[key] = _wrong_value(rng, key, m[key])
    _put_manifest(d, m)
    return f"manifest {key}: {how}"


def m_manifest_whole(rng, d, other, how=None):
    text = (d / "manifest.json").read_text()
    how = how or rng.choice(["nonobject", "truncate", "binary", "flip", "empty", "deep", "extra",
                      "other", "nan", "bom"])
    if how == "nonobject":
        _put_manifest(d, None, rng.choice(["[]", "null", "5", '"x"', "true", "[{}]", "1e999"]))
    elif how == "truncate":
        _put_manifest(d, None, text[:rng.randrange(len(text))])
    elif how == "binary":
        (d / "manifest.json").write_bytes(bytes(rng.randrange(256) for _ in range(200)))
    elif how == "flip":
        b = bytearray((d / "manifest.json").read_bytes())
        i = rng.randrange(len(b))
        b[i] ^= 1 << rng.randrange(8)
        (d / "manifest.json").write_bytes(bytes(b))
    elif how == "empty":
        _put_manifest(d, None, "")
    elif how == "deep":
        _put_manifest(d, None, "[" * 200000 + "]" * 200000)
    elif how == "extra":
        m = _manifest(d)
        m[rng.choice(["extra", "", "sha256 ", "x" * 1000])] = 1
        _put_manifest(d, m)
    elif how == "other":                          # the other sweep's manifest
        shutil.copy(other / "manifest.json", d / "manifest.json")
    elif how == "nan":
        _put_manifest(d, None, text.replace('"seed": 7', '"seed": NaN').replace(
            '"seed": 8', '"seed": NaN'))
    else:
        (d / "manifest.json").write_bytes(b"\xef\xbb\xbf" + text.encode())
    return f"manifest whole: {how}"


def _table_edit(rng, t):
    """(changed table, what, the column of a single edited value or None); the metadata
    kept unless that is the change."""
    meta = t.schema.metadata
    how = rng.choice(["rename", "drop", "add", "value", "type", "metadata", "rows", "nulls"])
    cols = t.column_names
    c = rng.choice(cols)
    i = cols.index(c)
    edited = None
    if how == "rename":
        t = t.rename_columns([x + "_" if x == c else x for x in cols])
    elif how == "drop":
        t = t.drop_columns([c])
    elif how == "add":
        t = t.append_column("extra", pa.array([1.0] * t.num_rows))
    elif how == "value":
        col = t.column(c).to_pylist()
        j = rng.randrange(len(col))
        v = col[j]
        col[j] = (not v) if isinstance(v, bool) else (v + 1 if isinstance(v, (int, float))
                                                        and v == v else "zz" if isinstance(
                                                            v, str) else 0.5)
        t = t.set_column(i, c, pa.array(col, type=t.schema.field(c).type))
        edited = c
    elif how == "type":
        t = t.set_column(i, c, pa.array([str(x) for x in t.column(c).to_pylist()]))
    elif how == "metadata":
        m = json.loads(meta[b"twodof.sweep"])
        k = rng.choice(sorted(m))
        m[k] = _wrong_value(rng, k, m[k])
        meta = {**meta, b"twodof.sweep": json.dumps(m).encode()}
        if rng.random() < 0.3:
            meta = {k: v for k, v in meta.items() if k != b"twodof.sweep"}
    elif how == "rows":
        t = t.slice(0, t.num_rows - 1) if rng.random() < 0.5 else pa.concat_tables([t, t])
    else:
        t = t.set_column(i, c, pa.array([None] * t.num_rows, type=t.schema.field(c).type))
    return t.replace_schema_metadata(meta), how, edited


def m_chunk(rng, d, other, how=None):
    """(label, column): `column` is the one value a forger changed where no check but
    re-running the chunk could see it (a metric; see SECURITY.md), "*" for any metric
    values (bits flipped), else None."""
    k = rng.randrange(3)
    p = d / "chunks" / f"chunk-{k:06d}.parquet"
    data = p.read_bytes()
    how = how or rng.choice(["truncate", "flip", "append", "table", "table", "swap", "foreign",
                      "empty", "delete"])
    forge = rng.random() < 0.5
    if how.endswith("+forged") or how.endswith("+plain"):
        how, forge = how.split("+")[0], how.endswith("+forged")
    edited = None
    if how == "truncate":
        p.write_bytes(data[:rng.randrange(len(data))])
    elif how == "flip":
        b = bytearray(data)
        for _ in range(rng.randint(1, 4)):
            i = rng.randrange(len(b))
            b[i] ^= 1 << rng.randrange(8)
        p.write_bytes(bytes(b))
    elif how == "append":
        p.write_bytes(data + bytes(rng.randrange(256) for _ in range(rng.randint(1, 64))))
    elif how == "table":
        t, what, edited = _table_edit(rng, pq.read_table(p))
        pq.write_table(t, p)
        how += f" {what} {edited or ''}"
    elif how == "swap":                          # two chunks of this sweep trade places
        j = (k + rng.randint(1, 2)) % 3
        q = d / "chunks" / f"chunk-{j:06d}.parquet"
        other_data = q.read_bytes()
        q.write_bytes(data)
        p.write_bytes(other_data)
        if forge:
            _rerecord(d, j)
    elif how == "foreign":                       # the other sweep's chunk k
        shutil.copy(other / "chunks" / p.name, p)
    elif how == "empty":
        p.write_bytes(b"")
    else:
        p.unlink()
    if forge:
        _rerecord(d, k)
    undetectable = edited if forge and edited is not None and edited not in (
        "variant", "controller") and not edited.startswith("p.") else None
    if forge and how == "flip":          # flipped bits in a metric's page: any of them
        undetectable = "*"
    return f"chunk {k}: {how}{' (hash re-recorded)' if forge else ''}", undetectable


def m_special(rng, d, other, how=None):
    """Special files where the store has regular files and directories."""
    k = rng.randrange(3)
    where, what = how.split("/") if how else (None, None)
    where = where or rng.choice(["chunk", "chunk", "manifest", "chunks", "lock", "extra"])
    p = {"chunk": d / "chunks" / f"chunk-{k:06d}.parquet", "manifest": d / "manifest.json",
         "chunks": d / "chunks", "lock": d / ".twodof-sweep.lock",
         "extra": d / "chunks" / rng.choice(["notes.txt", "chunk-000003.parquet",
                                             "chunk-7.parquet", ".chunk-000001.parquet.ab.tmp"])}[where]
    what = what or rng.choice(["fifo", "symlink", "directory"])
    aside = d.parent / f"{d.name}-aside-{where}"
    if os.path.lexists(p):
        if p.is_dir() and not p.is_symlink():
            shutil.move(str(p), str(aside))
        else:
            os.replace(p, aside)
    if what == "fifo":
        os.mkfifo(p)
    elif what == "symlink":
        p.symlink_to(aside if os.path.lexists(aside) else other / "manifest.json")
    else:
        p.mkdir()
    return f"{where} {p.name}: {what}"


def m_record(rng, d, other, how=None):
    """Records without files, files in place that chunks_done does not list, a killed
    write's temporary file: the states a kill leaves, each harmless."""
    k = rng.randrange(3)
    m = _manifest(d)
    how = how or rng.choice(["unlisted", "unrenamed", "stale"])
    if how == "unlisted":
        m["chunks_done"] = [j for j in m["chunks_done"] if j != k]
    elif how == "unrenamed":
        p = d / "chunks" / f"chunk-{k:06d}.parquet"
        p.rename(d / "chunks" / f".{p.name}.k1ll3d.tmp")
        m["chunks_done"] = [j for j in m["chunks_done"] if j != k]
    else:
        (d / "chunks" / f".chunk-{k:06d}.parquet.zz9.tmp").write_bytes(b"half a chunk")
    _put_manifest(d, m)
    return f"kill state chunk {k}: {how}"


FAMILIES = [m_manifest_key, m_manifest_whole, m_chunk, m_special, m_record]


# ------------------------------------------------------------------ the oracle

class Hang(BaseException):
    """Raised by SIGALRM in a mutant that has not ended (main() does not catch it)."""


def _alarm(signum, frame):
    raise Hang()


def resume_once(f, d, pristine_rows, pristine_lines, capsys, label, undetectable=None):
    # SIGALRM ends a hang in Python code (an open() of a FIFO returns EINTR to it); one
    # inside C code that retries is ended by faulthandler, its dump in hang.txt
    old = signal.signal(signal.SIGALRM, _alarm)
    signal.alarm(HANG)
    with open(d.parent / "hang.txt", "w") as dump:
        faulthandler.dump_traceback_later(HANG + 60, exit=True, file=dump)
        try:
            code = main(["sweep", str(f), "--out", str(d)])
        except Hang:
            pytest.fail(f"{label}: no end after {HANG} s (a hang)")
        finally:
            faulthandler.cancel_dump_traceback_later()
            signal.alarm(0)
            signal.signal(signal.SIGALRM, old)
    out, err = capsys.readouterr()
    lines = err.strip().splitlines()
    assert "Traceback" not in err and "internal error" not in err, (label, err[-2000:])
    assert code in (0, 2), (label, code, err[-2000:])
    if code == 2:
        assert len(lines) == 1 and lines[0].startswith("twodof: error: "), (label, err)
        assert str(d) in lines[0] or "another sweep" in lines[0], (label, lines[0])
        return code
    # exit 0: the unbroken sweep's result, from chunks that all prove they belong, all
    # regular files inside the folder (not read or written through a link)
    assert not (d / "chunks").is_symlink() and all(
        p.is_file() and not p.is_symlink() for p in (d / "chunks").iterdir()), label
    got = rows(d)
    if undetectable == "*":            # a forger's bits: the variants and parameters hold
        keep = [c for c in got if c in ("variant", "controller") or c.startswith("p.")]
        assert list(got) == list(pristine_rows), label
        got = {c: got[c] for c in keep}
        pristine_rows = {c: pristine_rows[c] for c in keep}
    elif undetectable is not None:     # a forger's metric value: that one cell may differ
        differ = got[undetectable] != pristine_rows[undetectable]
        if got[undetectable].dtype.kind == "f":
            differ &= ~(np.isnan(got[undetectable]) & np.isnan(pristine_rows[undetectable]))
        assert differ.sum() <= 1, label
        got[undetectable] = pristine_rows[undetectable]
    if undetectable is None:
        assert out.splitlines()[:len(pristine_lines)] == pristine_lines, (label, out)
    assert same_rows(got, pristine_rows), label
    assert SweepStore(d, load_sweep(f)).done() == [0, 1, 2], label
    return code


def _clean(d):
    """Remove a mutant's folder (and its aside copies), FIFOs and links included."""
    for p in [d, *d.parent.glob(f"{d.name}-aside-*")]:
        if p.is_symlink() or p.is_file() or (os.path.lexists(p) and not p.is_dir()):
            p.unlink()
        elif p.is_dir():
            shutil.rmtree(p)


def run_mutants(stores, tmp_path, capsys, monkeypatch, picks):
    # the page's figures are not what is fuzzed here, and cost most of a resume
    monkeypatch.setattr(S, "_figures", lambda summary, out: [])
    f, pristine, prow, plines = stores[7]
    other = stores[8][1]
    outcomes = {0: 0, 2: 0}
    for i, (family, rng) in enumerate(picks):
        d = tmp_path / f"m{i}"
        shutil.copytree(pristine, d, symlinks=True)
        what = family(rng, d, other)
        what, undetectable = what if isinstance(what, tuple) else (what, None)
        code = resume_once(f, d, prow, plines, capsys, f"#{i} {what}", undetectable)
        outcomes[code] += 1
        _clean(d)
    return outcomes


#: the quick test's mutants: each kind once (the slow test draws them at random)
QUICK = [(m_manifest_key, h) for h in ("remove", "type", "value")] + [
    (m_manifest_whole, h) for h in ("nonobject", "truncate", "binary", "deep", "other")] + [
    (m_chunk, h) for h in ("truncate+plain", "flip+plain", "table+plain", "table+forged",
                           "swap+forged", "foreign+plain", "foreign+forged", "delete+plain")] + [
    (m_special, h) for h in ("chunk/fifo", "chunk/symlink", "chunks/symlink", "manifest/fifo",
                             "lock/symlink", "extra/directory")] + [
    (m_record, h) for h in ("unlisted", "unrenamed", "stale")]


def test_each_kind_of_mutant_once_is_exit_0_or_one_line(stores, tmp_path, capsys,
                                                        monkeypatch):
    rng = random.Random(SEED)
    picks = [(functools.partial(fam, how=how), random.Random(rng.random()))
             for fam, how in QUICK]
    outcomes = run_mutants(stores, tmp_path, capsys, monkeypatch, picks)
    assert outcomes[2] >= 20 and outcomes[0] >= 4, outcomes


@pytest.mark.slow
def test_mutated_sweep_stores_end_in_the_right_result_or_one_line(stores, tmp_path, capsys,
                                                                  monkeypatch):
    rng = random.Random(SEED + 1)
    picks = [(rng.choice(FAMILIES), random.Random(rng.random())) for _ in range(N)]
    outcomes = run_mutants(stores, tmp_path, capsys, monkeypatch, picks)
    # the fuzzer reaches both outcomes: it is not only breaking the JSON
    assert outcomes[2] > N // 3 and outcomes[0] > N // 20, outcomes
