"""A sweep's results on disk: one Parquet file per finished chunk, and a manifest.

``DIR/manifest.json`` holds the sweep file's text and digest, the seed, the twodof
version, the number of variants and chunks, and the chunks done; ``DIR/chunks/
chunk-<k>.parquet`` holds chunk k, one row per variant and controller. Every file is
written to a temporary name and renamed, so a sweep killed at any point leaves whole
chunks only; the chunk files are the truth (a chunk written just before a kill, whose
manifest update was lost, is found on resume and not run again).
"""

from __future__ import annotations

import json
import os
from pathlib import Path

from .._io import atomic_write, atomic_write_text, read_limited
from .spec import SweepError, SweepSpec

__all__ = ["SweepStore", "FORMAT"]

FORMAT = "twodof-sweep"


class SweepStore:
    """The directory of one sweep (created on open, refused if it holds another)."""

    def __init__(self, path, spec: SweepSpec):
        self.dir = Path(path)
        self.spec = spec
        self.manifest = self.dir / "manifest.json"
        self.chunks = self.dir / "chunks"

    def open(self) -> "SweepStore":
        """Claim the directory: new, empty, or holding this same sweep (resumed). The
        chunks found whole are in `found` (every chunk file is checked once, here)."""
        if self.dir.exists() and not self.dir.is_dir():
            raise SweepError(f"{self.dir}: not a directory")
        if os.path.lexists(self.manifest):
            m = self.read_manifest()
            if m.get("format") != FORMAT:
                raise SweepError(f"{self.dir}: manifest.json is not a twodof sweep manifest")
            if m.get("digest") != self.spec.digest:
                raise SweepError(f"{self.dir} holds another sweep ({m.get('origin')}, a "
                                 "different spec): give another --out, not mixed results")
        elif self.dir.exists() and any(self.dir.iterdir()):
            raise SweepError(f"{self.dir} is not empty and holds no sweep manifest: give "
                             "another --out")
        self.chunks.mkdir(parents=True, exist_ok=True)
        self.found = self.done()
        self.write_manifest(self.found)
        return self

    def read_manifest(self) -> dict:
        try:
            return json.loads(read_limited(self.manifest, 50_000_000, SweepError))
        except ValueError as e:
            if isinstance(e, SweepError):
                raise
            raise SweepError(f"{self.manifest}: not valid JSON ({e})") from None

    def chunk_path(self, k: int) -> Path:
        return self.chunks / f"chunk-{k:06d}.parquet"

    def rows_expected(self, k: int) -> int:
        lo = k * self.spec.chunk
        return (min(lo + self.spec.chunk, self.spec.n_variants) - lo) * len(
            self.spec.controllers)

    def done(self) -> list:
        """The chunks whose files are whole (their row count is checked)."""
        import pyarrow.parquet as pq
        out = []
        for k in range(self.spec.n_chunks):
            p = self.chunk_path(k)
            if p.exists():
                try:
                    if pq.read_metadata(p).num_rows == self.rows_expected(k):
                        out.append(k)
                except Exception:  # noqa: BLE001 - a damaged file is run again
                    pass
        return out

    def write_chunk(self, k: int, table) -> Path:
        import pyarrow.parquet as pq
        if table.num_rows != self.rows_expected(k):
            raise SweepError(f"chunk {k}: {table.num_rows} rows, expected "
                             f"{self.rows_expected(k)}")
        return atomic_write(self.chunk_path(k), lambda tmp: pq.write_table(table, tmp))

    def write_manifest(self, done) -> None:
        from .. import __version__
        s = self.spec
        m = {"format": FORMAT, "version": 1, "origin": s.origin, "digest": s.digest,
             "twodof": __version__, "scenario": s.scenario, "controllers": list(s.controllers),
             "parameters": list(s.names), "seed": s.seed, "sampling": s.sampling,
             "variants": s.n_variants, "chunk": s.chunk, "chunks": s.n_chunks,
             "chunks_done": sorted(done), "spec": s.text}
        atomic_write_text(self.manifest, json.dumps(m, indent=1) + "\n")

    def tables(self):
        """The finished chunks as {column: numpy array}, one at a time (bounded memory)."""
        import pyarrow.parquet as pq
        for k in self.done():
            t = pq.read_table(self.chunk_path(k))
            yield {c: t.column(c).to_numpy(zero_copy_only=False) for c in t.column_names}
