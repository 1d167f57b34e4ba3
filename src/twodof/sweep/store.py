"""A sweep's results on disk: one Parquet file per finished chunk, and a manifest.

``DIR/manifest.json`` holds the sweep file's text and digest, the seed, the twodof
version, the number of variants and chunks, the SHA-256 of every chunk file written
(``sha256``), the chunks in place (``chunks_done``) and the chunks' column names
(``columns``, from the first chunk); ``DIR/chunks/chunk-<k>.parquet``
holds chunk k, one row per variant and controller, and in its Parquet metadata the
sweep's digest, k and its variant range.

A chunk is committed in this order: its bytes to a temporary file in ``chunks/``, their
hash into the manifest (written to a temporary name and renamed), then the rename of the
chunk file into place. So a chunk file in place always has its hash recorded: a sweep
killed before the rename leaves a recorded chunk without a file (run again on resume,
the temporary file removed); killed after it, a chunk in place that ``chunks_done`` does
not list yet (checked and kept).

Every chunk is proved to belong when the store opens and again when it is read: a
regular file (never opened blocking, never through a symbolic link) whose SHA-256 is
the recorded one, whose metadata names this sweep, this chunk and its range, whose
columns are the sweep's, and whose variants, controllers and parameters are the ones
this sweep generates for that chunk. Anything else is one SweepError naming the file:
a foreign, edited or truncated chunk is never mixed into the results. The hash is not
keyed: it detects edits and mix-ups, not forgery (see SECURITY.md); the checks behind it
keep a forged chunk's parameters to the sweep's own.

``DIR/.twodof-sweep.lock`` is held (flock) from open() to close(): a second sweep into
the same folder is refused while the first runs.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import stat
import tempfile
from pathlib import Path

import numpy as np

from .. import __version__
from .._io import atomic_write_text, open_regular, read_limited, target_mode
from ..errors import OutputError
from .spec import SweepError, SweepSpec, meets

__all__ = ["SweepStore", "FORMAT", "VERSION", "LOCK", "META_KEY"]

FORMAT = "twodof-sweep"
VERSION = 2
LOCK = ".twodof-sweep.lock"
#: the Parquet (Arrow schema) metadata key of a chunk's provenance
META_KEY = b"twodof.sweep"
CHUNK_FORMAT = "twodof-sweep-chunk"
MANIFEST_MAX = 50_000_000
_CHUNK = re.compile(r"chunk-(\d{6})\.parquet")
#: what atomic writes leave behind when killed (tempfile names: ".<target>.<random>.tmp")
_TMP = re.compile(r"\.(chunk-\d{6}\.parquet|manifest\.json)\.[A-Za-z0-9_]+\.tmp")
_HEX = re.compile(r"[0-9a-f]{64}")
#: manifest key -> its JSON type (checked before any value is used)
_KEYS = {"format": str, "version": int, "origin": str, "digest": str, "twodof": str,
         "scenario": str, "controllers": list, "parameters": list, "seed": int,
         "sampling": str, "variants": int, "chunk": int, "chunks": int,
         "chunks_done": list, "sha256": dict, "columns": list, "spec": str}


def _what(mode) -> str:
    return ("a symbolic link" if stat.S_ISLNK(mode) else "a directory" if stat.S_ISDIR(mode)
            else "a FIFO" if stat.S_ISFIFO(mode) else "a socket" if stat.S_ISSOCK(mode)
            else "a device" if stat.S_ISCHR(mode) or stat.S_ISBLK(mode)
            else "not a regular file")


class SweepStore:
    """The directory of one sweep (created on open, refused if it holds another).

    Constructing it touches nothing; :meth:`open` claims the directory (and holds its
    lock until :meth:`close`).

    Parameters
    ----------
    path : str or Path
        The sweep's directory (``--out``); an empty path is refused.
    spec : SweepSpec
        The sweep (:class:`twodof.sweep.spec.SweepSpec`) whose results it holds.

    Attributes
    ----------
    dir : Path
        The directory.
    spec : SweepSpec
        The sweep.
    manifest : Path
        ``DIR/manifest.json``.
    chunks : Path
        ``DIR/chunks``, the chunk files' directory.
    sha : dict
        Chunk -> the SHA-256 (hex) of its file, as recorded (maybe not in place yet).
    committed : set
        The chunks whose files are in place (the manifest's ``chunks_done``).
    columns : list of str
        Every chunk's column names, in order (from the first chunk written).
    found : list of int
        The chunks found whole by :meth:`open` (each checked by :meth:`verify`).

    Raises
    ------
    SweepError
        An empty `path`.

    References
    ----------
    SECURITY.md, "Sweep stores": what a chunk must prove before it is used, the order a
    chunk is committed in, the lock.
    """

    def __init__(self, path, spec: SweepSpec):
        if not str(path).strip():
            raise SweepError("the sweep's directory is an empty path (it would be the "
                             "current folder): name one")
        self.dir = Path(path)
        self.spec = spec
        self.manifest = self.dir / "manifest.json"
        self.chunks = self.dir / "chunks"
        self.sha = {}            #: chunk -> SHA-256 of its file (recorded, maybe not in place)
        self.committed = set()   #: chunks whose files are in place
        self.columns = []        #: every chunk's column names, in order (from the first one)
        self.found = []
        self._lock = None
        self._made_lock = False      #: the lock file is this store's (removed if refused)
        self._opened = False

    # ------------------------------------------------------------------ open / close
    def open(self) -> "SweepStore":
        """Claim the directory: new, empty, or holding this same sweep (resumed), and
        hold its lock until close(). The chunks found whole are in `found` (every chunk
        file is checked here, and each one that does not belong is an error).

        Returns
        -------
        SweepStore
            This store, open.

        Raises
        ------
        SweepError
            A path that is not a directory or cannot be created; a lock file that cannot
            be opened, is not a regular file, or another sweep holds; a directory that
            is not empty and holds no manifest; a manifest (:meth:`read_manifest`) or a
            chunk (:meth:`verify`) that is not this sweep's; anything but a directory at
            ``chunks``, or a file in it that is not one of this sweep's chunks.
        """
        if os.path.lexists(self.dir) and not self.dir.is_dir():
            raise SweepError(f"{self.dir}: not a directory")
        try:
            self.dir.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise SweepError(f"cannot create {self.dir}: {e.strerror or e}") from None
        self._take_lock()
        try:
            self._claim()
        except BaseException:
            self.close()
            raise
        return self

    def close(self) -> None:
        """Release the folder's lock (the process's exit releases it too)."""
        if self._lock is not None:
            os.close(self._lock)
            self._lock = None

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def _take_lock(self):
        p = self.dir / LOCK
        flags = os.O_RDWR | os.O_NOFOLLOW | os.O_NONBLOCK | os.O_CLOEXEC
        try:
            try:
                fd = os.open(p, flags | os.O_CREAT | os.O_EXCL, 0o666)
                self._made_lock = True
            except FileExistsError:
                fd = os.open(p, flags)
        except OSError as e:
            raise SweepError(f"{p}: cannot open the sweep's lock file "
                             f"({'a symbolic link' if os.path.islink(p) else e.strerror})") \
                from None
        try:
            if not stat.S_ISREG(os.fstat(fd).st_mode):
                raise SweepError(f"{p}: the sweep's lock file is not a regular file")
            import fcntl        # POSIX only: here, so that reading a store needs no fcntl
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise SweepError(f"another sweep is writing into {self.dir}: wait for it "
                                 "to end, or give another --out") from None
            except OSError as e:
                raise SweepError(f"{p}: cannot lock it ({e.strerror})") from None
        except BaseException:
            os.close(fd)
            raise
        self._lock = fd

    def _claim(self):
        if os.path.lexists(self.manifest):
            self.read_manifest()
            self._chunks_dir(create=True)
            self.found = self._scan(clean=True)
            # a record without its file (killed before the rename, or removed): run again
            self.sha = {k: self.sha[k] for k in self.found}
        else:
            others = [e.name for e in os.scandir(self.dir)
                      if e.name != LOCK and not _TMP.fullmatch(e.name)]
            if others:
                if self._made_lock:              # not a sweep's folder: leave it as it was
                    (self.dir / LOCK).unlink(missing_ok=True)
                raise SweepError(f"{self.dir} is not empty and holds no sweep manifest: give "
                                 "another --out")
            for e in os.scandir(self.dir):       # a first manifest write killed midway
                if _TMP.fullmatch(e.name) and e.is_file(follow_symlinks=False):
                    os.unlink(e.path)
            self.sha, self.found = {}, []
            self.write_manifest()                # the manifest first: the folder is a sweep's
            self._chunks_dir(create=True)
        self.committed = set(self.found)
        self.write_manifest()
        self._opened = True

    def _chunks_dir(self, create=False) -> bool:
        """Whether DIR/chunks exists (created with `create`); a symbolic link or anything
        but a directory there is refused (chunk files would land outside DIR)."""
        try:
            st = os.lstat(self.chunks)
        except FileNotFoundError:
            if create:
                self.chunks.mkdir()
                return True
            return False
        if not stat.S_ISDIR(st.st_mode):
            raise SweepError(f"{self.chunks}: {_what(st.st_mode)}, not the sweep's chunk "
                             "directory; refusing to read or write chunks through it")
        return True

    # ------------------------------------------------------------------ manifest
    def read_manifest(self) -> dict:
        """The manifest, checked: a JSON object with exactly the keys of a version-2
        manifest, each of its type, of this sweep (digest, variants, chunks, ...), and
        its chunk records well formed. Its hashes are then in `sha`, its chunks_done in
        `committed`.

        Returns
        -------
        dict
            The manifest's JSON object.

        Raises
        ------
        SweepError
            Naming ``manifest.json``: not a regular file, unreadable, larger than 50 MB,
            not a JSON object; another format or version; a key missing, unknown or of
            another JSON type; another sweep's digest, or values the sweep file does not
            give; malformed hash records, ``chunks_done`` or ``columns``.
        """
        where = str(self.manifest)
        try:
            st = os.lstat(self.manifest)
        except OSError as e:
            raise SweepError(f"cannot read {where}: {e.strerror or e}") from None
        if not stat.S_ISREG(st.st_mode):
            raise SweepError(f"{where}: {_what(st.st_mode)}, not a sweep manifest")
        try:
            m = json.loads(read_limited(self.manifest, MANIFEST_MAX, SweepError))
        except SweepError:
            raise
        except (ValueError, RecursionError) as e:
            msg = str(e).splitlines()[0] if str(e) else "nested too deeply"
            raise SweepError(f"{where}: not valid JSON ({msg[:100]})") from None
        if not isinstance(m, dict):
            raise SweepError(f"{where}: not a twodof sweep manifest (a JSON "
                             f"{type(m).__name__ if m is not None else 'null'}, not an object)")
        if m.get("format") != FORMAT:
            raise SweepError(f"{where}: not a twodof sweep manifest (format is not {FORMAT!r})")
        v = m.get("version")
        if type(v) is not int or v != VERSION:
            raise SweepError(f"{where}: version {json.dumps(v)[:20]}; this twodof reads sweep "
                             f"manifests of version {VERSION} (its chunks carry hashes): give "
                             "another --out")
        for key, typ in _KEYS.items():
            if key not in m:
                raise SweepError(f"{where}: missing key {key!r}")
            if type(m[key]) is not typ:                     # bool is not int here
                raise SweepError(f"{where}: {key} must be a JSON {typ.__name__}, got "
                                 f"{json.dumps(m[key])[:40]}")
        extra = sorted(set(m) - set(_KEYS))
        if extra:
            raise SweepError(f"{where}: unknown key {extra[0][:40]!r}")
        s = self.spec
        if m["digest"] != s.digest:
            raise SweepError(f"{self.dir} holds another sweep ({m['origin'][:200]}, a "
                             "different spec): give another --out, not mixed results")
        # the digest matched: these follow from the sweep file, so a difference is an edit
        for key, want in (("variants", s.n_variants), ("chunk", s.chunk),
                          ("chunks", s.n_chunks), ("controllers", list(s.controllers)),
                          ("parameters", list(s.names)), ("seed", s.seed),
                          ("sampling", s.sampling)):
            if m[key] != want:
                raise SweepError(f"{where}: {key} is {json.dumps(m[key])[:60]}, the sweep "
                                 f"file gives {json.dumps(want)[:60]} (the manifest was edited)")
        sha = {}
        for key, h in m["sha256"].items():
            if not (key.isdigit() and key == str(int(key)) and int(key) < s.n_chunks):
                raise SweepError(f"{where}: sha256 has the key {key[:20]!r}, not a chunk "
                                 f"number 0..{s.n_chunks - 1}")
            if not isinstance(h, str) or not _HEX.fullmatch(h):
                raise SweepError(f"{where}: sha256 of chunk {key} is not 64 hex digits")
            sha[int(key)] = h
        done = m["chunks_done"]
        if not all(type(k) is int and k in sha for k in done) or len(set(done)) != len(done):
            raise SweepError(f"{where}: chunks_done must list distinct chunks that have a "
                             "sha256 record")
        cols = m["columns"]
        want = expected_columns(s)
        if cols or sha:
            if not all(isinstance(c, str) for c in cols) or len(set(cols)) != len(cols):
                raise SweepError(f"{where}: columns must be distinct column names")
            missing = [c for c in want if c not in cols]
            odd = [c for c in cols if c not in want and _extra_type(c, s.joints) is None]
            if missing or odd:
                raise SweepError(f"{where}: columns " + (f"lacks {missing[0]!r}" if missing
                                                         else f"has {odd[0][:60]!r}") +
                                 ", not the columns of this sweep's chunks")
        self.sha, self.committed, self.columns = sha, set(done), list(cols)
        return m

    def write_manifest(self) -> None:
        """The manifest with the hashes recorded so far and the chunks in place."""
        s = self.spec
        m = {"format": FORMAT, "version": VERSION, "origin": s.origin, "digest": s.digest,
             "twodof": __version__, "scenario": s.scenario, "controllers": list(s.controllers),
             "parameters": list(s.names), "seed": s.seed, "sampling": s.sampling,
             "variants": s.n_variants, "chunk": s.chunk, "chunks": s.n_chunks,
             "chunks_done": sorted(self.committed),
             "sha256": {str(k): h for k, h in sorted(self.sha.items())},
             "columns": list(self.columns), "spec": s.text}
        atomic_write_text(self.manifest, json.dumps(m, indent=1) + "\n")

    # ------------------------------------------------------------------ chunks
    def chunk_path(self, k: int) -> Path:
        """Where chunk k's file goes: ``DIR/chunks/chunk-<k, 6 digits>.parquet``.

        Parameters
        ----------
        k : int
            Chunk index, 0..n_chunks-1.

        Returns
        -------
        Path
        """
        return self.chunks / f"chunk-{k:06d}.parquet"

    def variant_range(self, k: int) -> tuple:
        """The variants of chunk k, lo..hi-1.

        Parameters
        ----------
        k : int
            Chunk index.

        Returns
        -------
        lo, hi : int
            ``k * chunk`` and the next chunk's start, at most the sweep's variant count.
        """
        lo = k * self.spec.chunk
        return lo, min(lo + self.spec.chunk, self.spec.n_variants)

    def rows_expected(self, k: int) -> int:
        """The rows of chunk k's table: its variants times the sweep's controllers.

        Parameters
        ----------
        k : int
            Chunk index.

        Returns
        -------
        int
        """
        lo, hi = self.variant_range(k)
        return (hi - lo) * len(self.spec.controllers)

    def _meta(self, k: int) -> dict:
        lo, hi = self.variant_range(k)
        return {"format": CHUNK_FORMAT, "digest": self.spec.digest, "chunk": k,
                "variants": [lo, hi], "controllers": list(self.spec.controllers)}

    def done(self) -> list:
        """The chunks in place whose files prove they belong (read only: the manifest's
        records against the files; a chunk that does not belong is a SweepError)."""
        if not os.path.lexists(self.manifest):
            return []
        self.read_manifest()
        return self._scan(clean=False)

    def _scan(self, clean: bool) -> list:
        """Every entry of chunks/: a chunk of this sweep, checked, or an error naming it;
        the temporary files of a killed write are removed (`clean`, under the lock)."""
        if not self._chunks_dir():
            return []
        found = []
        with os.scandir(self.chunks) as it:
            entries = sorted(it, key=lambda e: e.name)
        for e in entries:
            path = Path(e.path)
            mode = os.lstat(path).st_mode
            if _TMP.fullmatch(e.name) and not stat.S_ISDIR(mode):
                if clean:
                    path.unlink(missing_ok=True)
                continue
            hit = _CHUNK.fullmatch(e.name)
            if hit is None or int(hit.group(1)) >= self.spec.n_chunks:
                raise SweepError(f"{path}: not a chunk of this sweep (chunks "
                                 f"0..{self.spec.n_chunks - 1}); remove it")
            k = int(hit.group(1))
            if not stat.S_ISREG(mode):
                raise SweepError(f"{path}: {_what(mode)}, not a chunk file; remove it")
            self.verify(k)
            found.append(k)
        return found

    def _read(self, k: int) -> bytes:
        path = self.chunk_path(k)
        # rows x columns x 8 bytes is the data; Parquet's pages and metadata stay well
        # within 4 KiB a row and 1 MiB
        limit = (1 << 20) + 4096 * self.rows_expected(k)
        try:
            with open_regular(path, SweepError, follow_symlinks=False) as f:
                data = f.read(limit + 1)
        except FileNotFoundError:
            raise SweepError(f"{path}: missing (removed while the sweep was read)") from None
        except OSError as e:
            if os.path.islink(path):
                raise SweepError(f"{path}: a symbolic link, not a chunk file; remove it") \
                    from None
            raise SweepError(f"cannot read {path}: {e.strerror or e}") from None
        if len(data) > limit:
            raise SweepError(f"{path}: larger than {limit} bytes, not a chunk of this sweep")
        return data

    def verify(self, k: int):
        """Chunk k's table, proved to belong (see the module docstring), or a SweepError
        naming its file.

        Parameters
        ----------
        k : int
            Chunk index.

        Returns
        -------
        pyarrow.Table
            The chunk's table, read from the bytes whose hash was checked.

        Raises
        ------
        SweepError
            No hash recorded for it; its file missing, not a regular file (a link, a
            FIFO), unreadable or too large; a SHA-256 other than the recorded one; not
            Parquet; metadata, rows, columns, column types, variants, controllers,
            parameter values or ``meets`` other than this sweep's for chunk k.
        """
        import pyarrow as pa
        import pyarrow.parquet as pq
        path = self.chunk_path(k)
        if k not in self.sha:
            raise SweepError(f"{path}: manifest.json has no record of it (no SHA-256): not "
                             "written by this sweep; remove it to run the chunk again")
        data = self._read(k)
        if hashlib.sha256(data).hexdigest() != self.sha[k]:
            raise SweepError(f"{path}: its SHA-256 differs from the one manifest.json recorded "
                             "when it was written (edited, truncated or from another run); "
                             "remove it to run the chunk again")
        try:
            t = pq.read_table(pa.BufferReader(data))
        except Exception as e:  # noqa: BLE001 - any parser failure is this file's
            why = str(e).splitlines()[0][:80] if str(e).strip() else ""
            raise SweepError(f"{path}: not a readable Parquet file ({type(e).__name__}"
                             f"{': ' + why if why else ''})") from None
        try:
            self._check_table(k, t, path)
        except SweepError:
            raise
        except Exception as e:  # noqa: BLE001 - past its hash, a forged file's (bad UTF-8)
            raise SweepError(f"{path}: does not belong to this sweep: unreadable contents "
                             f"({type(e).__name__})") from None
        return t

    def _check_table(self, k, t, path):
        bad = f"{path}: does not belong to this sweep:"
        try:
            meta = json.loads((t.schema.metadata or {}).get(META_KEY, b"null"))
        except (ValueError, RecursionError):
            meta = None
        if not isinstance(meta, dict) or meta.get("format") != CHUNK_FORMAT:
            raise SweepError(f"{bad} no twodof chunk metadata")
        if meta.get("digest") != self.spec.digest:
            raise SweepError(f"{bad} its metadata names another sweep (digest "
                             f"{str(meta.get('digest'))[:12]}...)")
        if meta != self._meta(k):
            raise SweepError(f"{bad} its metadata is that of chunk {str(meta.get('chunk'))[:20]}, "
                             f"variants {str(meta.get('variants'))[:40]}, not chunk {k}")
        if t.num_rows != self.rows_expected(k):
            raise SweepError(f"{bad} {t.num_rows} rows, expected {self.rows_expected(k)}")
        want = expected_columns(self.spec)
        names = t.column_names
        # the manifest's list (checked to hold every column `want` names) is the sweep's:
        # every chunk has exactly these columns, so chunks concatenate and summarize
        for c in self.columns:
            if c not in names:
                raise SweepError(f"{bad} no column {c!r}")
        for c in names:
            if c not in self.columns:
                raise SweepError(f"{bad} a column {c[:60]!r} the sweep's chunks do not have")
        if names != self.columns:
            raise SweepError(f"{bad} its columns are not in the sweep's order (or repeated)")
        for c in names:
            typ = want.get(c) or _extra_type(c, self.spec.joints)
            col = t.column(c)
            if str(col.type) not in typ or col.null_count:
                raise SweepError(f"{bad} column {c!r} is {col.type} with {col.null_count} "
                                 f"nulls, expected {typ[0]} without nulls")
        # the rows are the variants and controllers of chunk k, with this sweep's values
        lo, hi = self.variant_range(k)
        n, ctrls = hi - lo, self.spec.controllers
        cols = {c: t.column(c).to_numpy(zero_copy_only=False) for c in names}
        if not np.array_equal(cols["variant"], np.tile(np.arange(lo, hi), len(ctrls))):
            raise SweepError(f"{bad} its variants are not {lo}..{hi - 1}, once per controller")
        if list(cols["controller"]) != [c for c in ctrls for _ in range(n)]:
            raise SweepError(f"{bad} its controllers are not {', '.join(ctrls)}")
        values = self.spec.values(lo, hi)
        for name in self.spec.names:
            if not np.array_equal(cols[f"p.{name}"], np.tile(values[name], len(ctrls))):
                raise SweepError(f"{bad} column 'p.{name}' differs from the sweep's variants "
                                 f"{lo}..{hi - 1}")
        if not np.array_equal(cols["meets"], meets(cols, self.spec.joints,
                                                   self.spec.requirements)):
            raise SweepError(f"{bad} column 'meets' disagrees with its stable and metric "
                             "columns and the sweep's requirements")

    def write_chunk(self, k: int, table) -> Path:
        """Commit chunk k (see the module docstring for the order).

        Parameters
        ----------
        k : int
            Chunk index.
        table : pyarrow.Table
            Its results (:func:`twodof.sweep.run.run_chunk`'s columns): one row per
            variant and controller. The first chunk written fixes the sweep's columns.

        Returns
        -------
        Path
            The chunk file, in place, its hash recorded in the manifest.

        Raises
        ------
        SweepError
            Another row count than :meth:`rows_expected`, other columns than the chunks
            before, anything but a directory at ``chunks``, or anything but a regular
            file appearing where the chunk file goes while it is written.
        OutputError
            Anything but a regular file where the chunk file goes when the write starts
            (:class:`twodof.errors.OutputError`, not converted to SweepError there).
        """
        import pyarrow as pa
        import pyarrow.parquet as pq
        if table.num_rows != self.rows_expected(k):
            raise SweepError(f"chunk {k}: {table.num_rows} rows, expected "
                             f"{self.rows_expected(k)}")
        self._chunks_dir()                     # still a directory, not a link put there since
        if not self.columns:
            self.columns = list(table.column_names)       # recorded with the first hash
        elif table.column_names != self.columns:
            raise SweepError(f"chunk {k}: columns {table.column_names} differ from the "
                             f"sweep's {self.columns}")
        table = table.replace_schema_metadata({META_KEY: json.dumps(self._meta(k))})
        buf = pa.BufferOutputStream()
        pq.write_table(table, buf)
        data = buf.getvalue().to_pybytes()
        path = self.chunk_path(k)
        mode = target_mode(path)               # refuses anything but a regular file there
        fd, tmp = tempfile.mkstemp(dir=self.chunks, prefix=f".{path.name}.", suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            os.chmod(tmp, mode)
            self.sha[k] = hashlib.sha256(data).hexdigest()
            self.write_manifest()              # the record first, then the file in place
            target_mode(path)
            os.replace(tmp, path)
        except OutputError as e:
            Path(tmp).unlink(missing_ok=True)
            raise SweepError(str(e)) from None
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
        self.committed.add(k)
        return path

    def tables(self):
        """The finished chunks as {column: numpy array}, one at a time (bounded memory),
        each proved to belong again as it is read."""
        for k in (sorted(self.committed) if self._opened else self.done()):
            t = self.verify(k)
            yield {c: t.column(c).to_numpy(zero_copy_only=False) for c in t.column_names}


#: column -> accepted Arrow types (the first is what run.py writes)
_FLOAT, _INT, _BOOL, _STR = ("double",), ("int64",), ("bool",), ("string", "large_string")


def expected_columns(spec: SweepSpec) -> dict:
    """The columns every chunk of `spec` has (run.run_chunk's), and their types.

    Parameters
    ----------
    spec : SweepSpec
        The sweep (its parameter names and joints).

    Returns
    -------
    dict
        Column -> the Arrow type names accepted for it (the first is what
        :mod:`twodof.sweep.run` writes): ``variant``, ``controller``, ``stable``,
        ``diverged_at``, ``meets``, ``p.<parameter>`` and per joint ``max_abs_e``,
        ``ss_end``, ``peak_u``, ``iae`` and ``at_limit``. The per-event and per-phase
        columns (``ss_before.<event>.<joint>``, ``settling.<phase>.<joint>``) are not
        in it: they depend on the scenario's events.
    """
    out = {"variant": _INT, "controller": _STR, "stable": _BOOL, "diverged_at": _FLOAT,
           "meets": _BOOL}
    out.update({f"p.{n}": _FLOAT for n in spec.names})
    for j in spec.joints:
        out.update({f"{m}.{j}": _FLOAT for m in ("max_abs_e", "ss_end", "peak_u", "iae")})
        out[f"at_limit.{j}"] = _INT
    return out


def _extra_type(column: str, joints) -> tuple | None:
    """The type of a per-event or per-phase column (ss_before.<event>.<joint>,
    settling.<phase>.<joint>), or None for a column no chunk has."""
    head, _, rest = column.partition(".")
    if head in ("ss_before", "settling") and any(rest.endswith("." + j) and
                                                 len(rest) > len(j) + 1 for j in joints):
        return _FLOAT
    return None
