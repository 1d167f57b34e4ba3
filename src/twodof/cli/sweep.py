"""`twodof sweep`: a scenario over an uncertainty set."""

from __future__ import annotations

from ._common import add_doc, CLIError

ABOUT = {
    "sweep": (
        'Run a scenario over an uncertainty set (a box of plant parameters and event '
        'values, its corners and random samples) in batches, metrics only; resumable '
        'after a kill, locally or on Dask. Writes Parquet chunks, a manifest and '
        'summary.html into --out.'),
}


@add_doc
def add(sub, command):
    """Register `sweep` in the subcommands `sub`: its parser, options and handler.

    The handler, ``cmd_sweep``, is set as the parsed options' ``func``.

    Parameters
    ----------
    %(add_parameters)s
    """
    sw = command(sub, "sweep", ABOUT,
                        help="a scenario over an uncertainty set: metrics of every variant, "
                             "resumable, locally or on Dask")
    sw.add_argument("file", help="a shipped sweep (planar-rigid, scara-regulation) or a sweep "
                                 "file (.toml): scenario, controllers, parameters, sampling, "
                                 "requirements")
    sw.add_argument("--out", required=True, help="directory for the Parquet results, the "
                                                  "manifest and summary.html (a sweep killed "
                                                  "before resumes from it)")
    sw.add_argument("--dask", action="store_true",
                    help="run the chunks as tasks on a dask.distributed LocalCluster")
    sw.add_argument("--scheduler", default=None, metavar="tcp://HOST:PORT",
                    help="run on an existing Dask cluster instead")
    sw.add_argument("--workers", type=int, default=2, help="LocalCluster workers (--dask)")
    sw.set_defaults(func=cmd_sweep)


def cmd_sweep(args):
    """Run `twodof sweep`: a scenario over an uncertainty set, metrics of every variant.

    :func:`twodof.sweep.run_sweep` into ``--out`` (locally, or on Dask with ``--dask``
    or ``--scheduler``), resuming a sweep killed before; then the summary, printed and
    written as ``summary.html``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed options: ``file`` (a shipped sweep or a sweep file), ``out``,
        ``dask``, ``scheduler`` (tcp://HOST:PORT), ``workers``.

    Returns
    -------
    int
        The exit status, 0.

    Raises
    ------
    CLIError
        ``--workers`` below 1, pyarrow missing, or an empty ``--out``.
    SweepError
        The sweep file cannot be read or fails a check, a folder holding another sweep
        or one that another sweep is writing into, a chunk that is not this sweep's
        own, or a scheduler that cannot be reached.
    """
    from pathlib import Path

    from ..sweep import load_sweep, run_sweep
    from ..sweep import summary as S
    spec = load_sweep(args.file)
    if args.workers < 1:
        raise CLIError(f"--workers must be >= 1, got {args.workers}")
    try:
        import pyarrow  # noqa: F401
    except ImportError:
        raise CLIError("twodof sweep needs pyarrow: pip install 'twodof[sweep]'") from None
    if not args.out.strip():
        raise CLIError("--out: an empty path (it would be the current folder): name the "
                       "sweep's directory")
    out = Path(args.out)
    with run_sweep(spec, out, dask=args.dask, scheduler=args.scheduler,
                   workers=args.workers) as store:        # its lock held to the end
        summ = S.summarize(spec, store.tables())
        print(S.text(summ))
        print(f"page       {S.write_page(summ, out)}")
    print(f"results    {out}/chunks/ ({spec.n_chunks} Parquet files), {out}/manifest.json")
    return 0
