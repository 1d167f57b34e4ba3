"""Robustness sweeps: a controller over a whole uncertainty set of plants (issue 12).

spec.py reads a sweep file and samples it, run.py runs its chunks on the batch engine
(locally or on Dask), store.py keeps every finished chunk (Parquet) and a manifest to
resume from, summary.py answers the question: per controller, the fraction of variants
stable and within the requirements, the worst ones, and an HTML page.
"""

from .run import run_chunk, run_sweep
from .spec import SweepError, SweepSpec, load_sweep, variant_scenario
from .store import SweepStore

__all__ = ["SweepError", "SweepSpec", "SweepStore", "load_sweep", "run_chunk", "run_sweep",
           "variant_scenario"]
