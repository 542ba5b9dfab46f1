"""``halfedge batch COMMAND INPUTS... --out TABLE``: a per-mesh command over many files, one row per mesh."""

from __future__ import annotations

import os
import sys
import time

from .common import fmt_count, fmt_seconds

NAME = "batch"
HELP = "run info, geodesics, curvature, spectrum or repair over many meshes: one table row per mesh"
DESCRIPTION = """\
Runs COMMAND (info, geodesics, curvature, spectrum or repair, with the
command's default options or --job-args) over INPUTS: mesh files, folders (their OBJ,
OFF and PLY files, recursively) and globs, and writes one row per mesh to
TABLE (Parquet for .parquet, else CSV): the numbers the command prints,
or, for a file it cannot process, the error class and the one-line
message it prints after 'error:'. A bad file never stops the run.

Where: --scheduler ADDRESS uses an existing Dask cluster; otherwise a
dask.distributed LocalCluster of --workers single-threaded workers (default
one per core), or a plain process pool when Dask is not installed or with
--pool. Rows are journalled to TABLE.partial.jsonl as they arrive; --resume
keeps the rows of TABLE (and of the journal of an interrupted run) and
computes only the meshes not in it (keyed by path and content hash).
Python: halfedge.batch.run(job, paths, client=None). Needs the batch extra:
pip install -e '.[batch]'.
"""
RENDERS = False
TAKES_MESH = False


def add_arguments(p) -> None:
    from halfedge.batch import DEFAULT_TIME_LIMIT, JOBS
    p.add_argument("job", metavar="COMMAND", choices=tuple(JOBS),
                   help=f"the per-mesh command: {', '.join(JOBS)}")
    p.add_argument("inputs", nargs="+", metavar="INPUTS", help="mesh files, folders and globs")
    p.add_argument("--out", required=True, metavar="TABLE", help="the table to write (.parquet or .csv)")
    where = p.add_mutually_exclusive_group()
    where.add_argument("--scheduler", metavar="ADDRESS", default=None,
                       help="address of a running Dask scheduler (tcp://host:8786)")
    where.add_argument("--pool", action="store_true",
                       help="a plain process pool even when Dask is installed")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="worker processes of the local cluster or pool (default: one per core)")
    p.add_argument("--job-args", metavar="ARGS", default=None,
                   help="options of COMMAND as on its own command line, in one quoted word "
                        "(--job-args='--farthest 4', --job-args='--kind mean', --job-args='-k 6')")
    p.add_argument("--resume", action="store_true", help="skip the meshes already in TABLE")
    p.add_argument("--time-limit", type=float, default=DEFAULT_TIME_LIMIT, metavar="S",
                   help=f"seconds per mesh before its row says timeout (default {DEFAULT_TIME_LIMIT:g}; 0: none)")


def _where(args, log):
    """The ``client`` of :func:`halfedge.batch.run` and a description."""
    n = args.workers or os.cpu_count() or 1
    if args.scheduler:
        return args.scheduler, f"the Dask scheduler at {args.scheduler}"
    if not args.pool:
        try:
            import distributed  # noqa: F401
            return "local", f"a Dask LocalCluster of {n} worker(s)"
        except ImportError:
            log.detail("dask.distributed is not installed: a plain process pool")
    return None, f"a process pool of {n} worker(s)" if n > 1 else "this process"


def run(args, log) -> int:
    from halfedge import batch
    if args.save:
        raise ValueError("batch writes its rows to --out: --save is not used here")
    if args.workers is not None and args.workers < 1:
        raise ValueError(f"--workers {args.workers}: need at least 1")
    import shlex
    options = shlex.split(args.job_args) if args.job_args else None
    client, where = _where(args, log)
    names = batch.expand_inputs(args.inputs)
    log.info(f"batch {args.job}: {fmt_count(len(names))} mesh file(s) on {where} -> {args.out}")
    counts = {"done": 0, "failed": 0}
    bar = None
    if log.verbosity >= 1:
        try:
            from tqdm import tqdm
            bar = tqdm(total=None, desc=f"batch {args.job}", unit="mesh", file=log.err, dynamic_ncols=True)
        except ImportError:  # pragma: no cover - tqdm comes with the viz extra
            bar = None

    def progress(row):
        if isinstance(row, int):           # the number of meshes to compute
            if bar is not None:
                bar.reset(total=row)
            return
        counts["done"] += 1
        counts["failed"] += row["status"] != "ok"
        if bar is not None:
            bar.update(1)
            bar.set_postfix(failed=counts["failed"], refresh=False)
        elif log.verbosity >= 1:
            print(f"batch {args.job}: {counts['done']} done, {counts['failed']} failed", file=log.err, flush=True)

    start = time.perf_counter()
    try:
        table = batch.run(args.job, names, client, workers=args.workers, out=args.out, resume=args.resume,
                          time_limit=args.time_limit or None, options=options,
                          progress=progress)
    finally:
        if bar is not None:
            bar.close()
    elapsed = time.perf_counter() - start
    failed = int((table["status"] != "ok").sum())
    kept = len(table) - counts["done"]
    rate = counts["done"] / elapsed if elapsed > 0 else float("inf")
    log.info(f"{fmt_count(len(table))} rows ({fmt_count(counts['done'])} computed in {fmt_seconds(elapsed)}, "
             f"{rate:.1f} meshes/s; {fmt_count(kept)} kept from the table; {fmt_count(failed)} error row(s)) "
             f"-> {args.out}")
    for row in table[table["status"] != "ok"].itertuples():
        log.detail(f"  {row.path}: {row.error}")
    sys.stdout.flush()
    return 0
