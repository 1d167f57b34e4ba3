"""Running a sweep: chunks of variants on the compiled batch engine, locally or as Dask
tasks, each finished chunk stored before the next is counted (see store.py).

A chunk is one batch call of the engine per controller, metrics only: its memory is
that of `chunk` variants' metrics, whatever the sweep's size. On Dask each chunk is one
task returning its columns; the client writes them, so workers need no shared disk,
and a task lost with its worker is run again by the scheduler.
"""

from __future__ import annotations

import logging
import math
import sys
import time

import numpy as np

from ..sim.scenario import build_plant, load_scenario, simulate
from .spec import SweepError, SweepSpec, meets, variant_scenario
from .store import SweepStore

__all__ = ["run_chunk", "run_sweep", "metric_columns"]


def _batch(values: dict, n: int) -> dict:
    return {k: np.ascontiguousarray(np.broadcast_to(np.asarray(v, float), (n,)))
            for k, v in values.items()}


def metric_columns(res, names) -> dict:
    """Columns of a batch result's metrics: stable, diverged_at and, per joint,
    max_abs_e, ss_end, peak_u, iae, at_limit, ss_before.<event>, settling.<phase>.

    Parameters
    ----------
    res : SimResult
        A metrics-only batch result.
    names : sequence of str
        The joints' names, for the column names.

    Returns
    -------
    dict
        Column name -> ndarray, one value per variant.
    """
    m = res.metrics_data
    cols = {"stable": ~np.asarray(m.diverged, bool),
            "diverged_at": np.asarray(m.diverged_at, float)}
    for j, jn in enumerate(names):
        for key in ("max_abs_e", "ss_end", "peak_u", "iae"):
            cols[f"{key}.{jn}"] = np.asarray(getattr(m, key))[:, j].astype(float)
        cols[f"at_limit.{jn}"] = np.asarray(m.at_limit)[:, j].astype(np.int64)
        for lab, a in m.ss_before.items():
            cols[f"ss_before.{lab}.{jn}"] = np.asarray(a)[:, j].astype(float)
        for lab, a in m.settling.items():
            cols[f"settling.{lab}.{jn}"] = np.asarray(a)[:, j].astype(float)
    return cols


def run_chunk(spec: SweepSpec, k: int) -> dict:
    """Columns (numpy arrays) of chunk k: variant, controller, the parameters, the
    metrics, and `meets` (stable and within every requirement of the sweep).

    Parameters
    ----------
    spec : SweepSpec
        The sweep.
    k : int
        The chunk, 0-based.

    Returns
    -------
    dict
    """
    lo = k * spec.chunk
    hi = min(lo + spec.chunk, spec.n_variants)
    n = hi - lo
    values = _batch(spec.values(lo, hi), n)
    scn, robot = variant_scenario(load_scenario(spec.scenario), values)
    if not robot:                       # only event values vary: the plant is a batch too
        first = sorted(getattr(build_plant(scn), "rigid", build_plant(scn)).params)[0]
        robot = {first: np.full(n, float(getattr(build_plant(scn), "rigid",
                                                 build_plant(scn)).params[first]))}
    out = []
    for c in spec.controllers:
        res = simulate(scn, c, params=robot, metrics_only=True, on_diverge="mark")
        cols = {"variant": np.arange(lo, hi, dtype=np.int64),
                "controller": np.array([c] * n, dtype=object)}
        cols.update({f"p.{name}": values[name] for name in spec.names})
        cols.update(metric_columns(res, res.joint_names))
        cols["meets"] = meets(cols, res.joint_names, spec.requirements)
        out.append(cols)
    return {key: np.concatenate([o[key] for o in out]) for key in out[0]}


def _table(cols):
    import pyarrow as pa
    return pa.table({k: pa.array(list(v) if v.dtype == object else v) for k, v in cols.items()})


class _Progress:
    """A tqdm bar (rate, ETA) on a terminal; a line every ~10 % otherwise."""

    def __init__(self, total, done, label):
        self.total, self.n, self.t0, self.n0 = total, done, time.monotonic(), done
        self.bar = None
        self.next_line = done + max(total // 10, 1)
        try:
            from tqdm import tqdm
        except ImportError:              # the plain lines then
            tqdm = None
        if sys.stderr.isatty() and tqdm is not None:
            self.bar = tqdm(total=total, initial=done, unit="variant", desc=label,
                            file=sys.stderr, dynamic_ncols=True, smoothing=0.1)

    def update(self, k):
        self.n += k
        if self.bar is not None:
            self.bar.update(k)
        elif self.n >= self.next_line or self.n == self.total:
            el = time.monotonic() - self.t0
            rate = (self.n - self.n0) / el if el > 0 else math.inf
            eta = (self.total - self.n) / rate if rate > 0 else math.inf
            print(f"sweep: {self.n}/{self.total} variants, {rate:.0f}/s, ETA {eta:.0f} s",
                  file=sys.stderr, flush=True)
            self.next_line = self.n + max(self.total // 10, 1)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _client(scheduler, workers):
    """(Client, cluster or None): on `scheduler`, or on a LocalCluster started here."""
    try:
        from dask.distributed import Client, LocalCluster
    except ImportError:
        raise SweepError("--dask needs dask.distributed: pip install 'twodof[sweep]'") \
            from None
    # Ctrl-C and lost workers are reported by this command, not by distributed's loggers
    for name in ("distributed", "tornado"):
        logging.getLogger(name).setLevel(logging.CRITICAL)
    if scheduler:
        try:
            return Client(scheduler, timeout=10), None
        except (OSError, TimeoutError, ValueError) as e:
            raise SweepError(f"cannot reach the Dask scheduler {scheduler}: {e}") from None
    # one thread per worker and one numba thread each: the workers are the parallelism
    cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                           dashboard_address=None, env={"NUMBA_NUM_THREADS": "1"})
    return Client(cluster), cluster


def run_sweep(spec: SweepSpec, out, *, dask: bool = False, scheduler: str | None = None,
              workers: int = 2, progress: bool = True, on_chunk=None) -> SweepStore:
    """Run every chunk not yet in `out` (resuming a sweep killed before); returns the
    store, still holding the folder's lock: read it (`tables()`), then `close()` it.
    `on_chunk(k)` is called after chunk k is stored (tests kill from there).

    Parameters
    ----------
    spec : SweepSpec
        The sweep (:func:`twodof.sweep.spec.load_sweep`).
    out : str or Path
        The sweep's folder (created if absent; one that holds another sweep is refused).
    dask : bool
        Run the chunks as Dask tasks.
    scheduler : str, optional
        An existing Dask scheduler's address; default: a LocalCluster.
    workers : int
        The LocalCluster's workers.
    progress : bool
        A progress bar on a terminal (tqdm).
    on_chunk : callable, optional
        ``on_chunk(k)`` after chunk k is stored.

    Returns
    -------
    SweepStore

    Raises
    ------
    SweepError
        A folder that holds another sweep or that another sweep is writing into, a chunk
        or manifest that is not this sweep's own (named), or a scheduler that cannot be
        reached.

    See Also
    --------
    twodof.sweep.summary : the summary and its page.
    """
    # the cluster first: a scheduler that cannot be reached leaves no directory behind
    client = _client(scheduler, workers) if (dask or scheduler) else None
    try:
        store = SweepStore(out, spec).open()
    except BaseException:
        if client is not None:
            _close(client)
        raise
    done = set(store.found)
    todo = [k for k in range(spec.n_chunks) if k not in done]
    bar = _Progress(spec.n_variants, sum(store.rows_expected(k) for k in done) //
                    len(spec.controllers), spec.origin) if progress else None

    def stored(k, cols):
        store.write_chunk(k, _table(cols))
        done.add(k)
        if bar is not None:
            bar.update(store.rows_expected(k) // len(spec.controllers))
        if on_chunk is not None:
            on_chunk(k)
    try:
        if client is None:
            for k in todo:
                stored(k, run_chunk(spec, k))
        else:
            _run_dask(spec, todo, stored, client[0])
        store.write_manifest()          # chunks_done: the last chunk's rename too
    except BaseException:
        store.close()
        raise
    finally:
        if bar is not None:
            bar.close()
        if client is not None:
            _close(client)
    return store


def _close(client):
    c, cluster = client
    c.close()
    if cluster is not None:
        cluster.close()


def _run_dask(spec, todo, stored, client):
    from dask.distributed import as_completed
    # pure=False: a chunk is always computed by a task of its own, never deduplicated
    futures = {client.submit(run_chunk, spec, k, pure=False, retries=3): k for k in todo}
    for fut in as_completed(futures):
        stored(futures[fut], fut.result())
