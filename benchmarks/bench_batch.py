"""Throughput of ``halfedge.batch.run`` (meshes per second) and its overhead against a plain loop.

``python -m benchmarks.bench_batch [--meshes 200] [--faces 10000] [--job info] [--rounds 5] [--out FILE.json]``
(or ``python -m benchmarks --stage batch``, which writes ``benchmarks/batch.md`` for the report).

Writes ``--meshes`` generated tori of about ``--faces`` faces (OBJ) to a
temporary folder, then times, in alternating rounds: the reference, a
plain loop calling the job's own function in a fresh process (spawned and
warmed once, as the workers are: a process's heap state changes the jobs'
speed by up to 25% here); the same loop in this process; ``run(...,
workers=1)`` (in this process: hashing, rows); the process pool at 2
workers; a ``dask.distributed.LocalCluster`` at 1 and 2 workers (when
installed; :func:`halfedge.batch.local_cluster`, the cluster of ``run(...,
"local")``). One-time start-up (imports, starting a cluster) is outside
the timings. Overhead at ``n`` workers is ``time_n * n / time_reference -
1`` in each round (the part of ``n`` cores' time not spent in the jobs),
reported as the median over the rounds with their range; the goal of the
datasets step is at most 10% at 2 workers for meshes of 10k faces.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import contextlib
import json
import math
import multiprocessing
import os
import tempfile
import time
from pathlib import Path

import numpy as np

import halfedge as he
from halfedge import batch, shapes


LOOP = "plain loop (fresh process)"


def make_folder(folder: Path, meshes: int, faces: int) -> list:
    m = max(3, int(math.sqrt(faces / 4)))        # torus(2m, m) has 4 m^2 triangles
    for i in range(meshes):
        he.write_mesh(folder / f"t{i:04d}.obj", shapes.torus(2 * m + i % 3, m, 1.0, 0.4))
    return batch.expand_inputs([folder])


def timed(function) -> tuple:
    """``(wall seconds, seconds inside the jobs)``: the rows' ``seconds`` summed, or the loop's own time."""
    start = time.perf_counter()
    value = function()
    wall = time.perf_counter() - start
    if isinstance(value, float):                 # a loop timed by itself
        return wall, value
    return wall, float(value["seconds"].sum())


def _timed_loop(names: list, job_name: str) -> float:
    """Seconds of a plain loop over the job's function (run in a fresh process: the reference)."""
    job = batch.JOBS[job_name]
    start = time.perf_counter()
    for name in names:
        job.function(name, batch.command_args(job_name, name, None))
    return time.perf_counter() - start


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--meshes", type=int, default=200)
    p.add_argument("--faces", type=int, default=10000)
    p.add_argument("--job", default="info", choices=tuple(batch.JOBS))
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    p.add_argument("--rounds", type=int, default=5,
                   help="rounds of all contestants in turn (the machine's speed drifts); the overheads are "
                        "medians of the per-round ratios")
    p.add_argument("--out", default=None, help="also write the results here (JSON)")
    args = p.parse_args(argv)
    results = {"meshes": args.meshes, "faces": args.faces, "job": args.job, "cores": os.cpu_count(),
               "rounds": args.rounds, "runs": {}}
    with tempfile.TemporaryDirectory() as scratch, contextlib.ExitStack() as stack:
        names = make_folder(Path(scratch), args.meshes, args.faces)
        # the reference: the loop in a fresh process (as the workers are); the same loop in this
        # process, whose heap the benchmark itself has grown, is shown beside it
        spawn = multiprocessing.get_context("spawn")
        reference = stack.enter_context(cf.ProcessPoolExecutor(max_workers=1, mp_context=spawn))
        reference.submit(_timed_loop, names, args.job).result()      # imports and caches out of the timings
        contestants = {LOOP: lambda: reference.submit(_timed_loop, names, args.job).result(),
                       "plain loop, this process": lambda: _timed_loop(names, args.job),
                       "run, in process": lambda: batch.run(args.job, names, workers=1)}
        _timed_loop(names, args.job)
        batch.run(args.job, names[:2], workers=1)            # and run's own (pandas): a one-time start-up cost
        for n in args.workers:
            if n > 1:
                contestants[f"process pool, {n} worker{'s' * (n > 1)}"] = \
                    lambda n=n: batch.run(args.job, names, workers=n)
        try:
            import distributed
        except ImportError:
            distributed = None
        if distributed is not None:
            for n in args.workers:
                cluster = stack.enter_context(batch.local_cluster(n))
                client = stack.enter_context(distributed.Client(cluster, set_as_default=False))
                batch.run(args.job, names[:2 * n], client)     # workers import halfedge out of the timing
                contestants[f"dask LocalCluster, {n} worker{'s' * (n > 1)}"] = \
                    lambda c=client: batch.run(args.job, names, c)
        times = {label: [] for label in contestants}
        job_times = {label: [] for label in contestants}
        for r in range(args.rounds):
            order = list(contestants) if r % 2 == 0 else list(reversed(contestants))
            for label in order:
                wall, jobs = timed(contestants[label])
                if label == LOOP:                       # the time measured inside the fresh process
                    wall = jobs
                times[label].append(wall)
                job_times[label].append(jobs)
        results["all_seconds"] = times
        results["all_job_seconds"] = job_times
    ref = np.array(times[LOOP])
    for label, seconds in times.items():
        n = 1 if "worker" not in label else int(label.split(", ")[1].split()[0])
        wall, jobs = np.array(seconds), np.array(job_times[label])
        ratio = wall * n / ref - 1.0
        own = wall * n / jobs - 1.0                  # the part of n cores' time not in this run's jobs
        slower = jobs / ref - 1.0                    # the jobs themselves, against the fresh loop
        median = float(np.median(seconds))
        results["runs"][label] = {"seconds": median, "meshes_per_second": args.meshes / median,
                                  "overhead": float(np.median(ratio)),
                                  "overhead_range": [float(ratio.min()), float(ratio.max())],
                                  "overhead_over_jobs": float(np.median(own)),
                                  "overhead_over_jobs_range": [float(own.min()), float(own.max())],
                                  "jobs_slower": float(np.median(slower))}
        print(f"{label:32s} {median:8.2f} s {args.meshes / median:8.1f} meshes/s  "
              f"overhead {np.median(ratio):+.1%} (rounds {ratio.min():+.1%} .. {ratio.max():+.1%}); "
              f"over its jobs {np.median(own):+.1%} ({own.min():+.1%} .. {own.max():+.1%}); "
              f"jobs {np.median(slower):+.1%}")
    if args.out:
        Path(args.out).write_text(json.dumps(results, indent=2))
    return results


#: the datasets step's goal: overhead at 2 workers against the plain loop
GOAL_OVERHEAD = 0.10


def write_batch_report(out: Path, results: dict) -> Path:
    """``out/benchmarks/batch.json`` and ``batch.md`` (the section docs/benchmarks.md shows) from :func:`main`."""
    folder = Path(out) / "benchmarks"
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "batch.json").write_text(json.dumps(results, indent=1))
    lines = ["# Batch throughput", "",
             f"{results['meshes']} generated tori of about {results['faces']:,} faces, the `{results['job']}` job, "
             f"{results['cores']} cores; {results['rounds']} alternating rounds. The reference is the plain loop "
             "over the job's function in a fresh process (as the workers are; the same loop in the benchmark's "
             "own process is shown beside it). Overhead at n workers is `time * n / reference time - 1` in each "
             "round (the part of n cores' time not spent in the jobs): the median over the rounds, and their "
             "range. Seconds are medians. One-time start-up (imports, starting a cluster) is outside the "
             "timings.", "",
             "The last two columns split it: the overhead over the run's own jobs (`time * n / sum of the rows' "
             "seconds - 1`: scheduling, hashing, rows, idle workers) and how much slower the jobs themselves ran "
             "than in the fresh loop (the process they ran in).", "",
             "| | seconds | meshes/s | overhead (range over rounds) | over its own jobs (range) | jobs slower |",
             "|---|---:|---:|---:|---:|---:|"]
    for label, run in results["runs"].items():
        low, high = run.get("overhead_range", (run["overhead"], run["overhead"]))
        overhead = "reference" if label == LOOP else f"{run['overhead']:+.1%} ({low:+.1%} .. {high:+.1%})"
        if "overhead_over_jobs" in run and label != LOOP:
            a, b = run["overhead_over_jobs_range"]
            own = f"{run['overhead_over_jobs']:+.1%} ({a:+.1%} .. {b:+.1%})"
            slower = f"{run['jobs_slower']:+.1%}"
        else:
            own = slower = ""
        lines.append(f"| {label} | {run['seconds']:.2f} | {run['meshes_per_second']:.1f} | {overhead} | {own} "
                     f"| {slower} |")
    runs = results["runs"]
    two = {label: run for label, run in runs.items() if ", 2 workers" in label}
    here = runs.get("plain loop, this process")
    if two and all("overhead_over_jobs" in run for run in two.values()):
        verdict = "met" if all(run["overhead_over_jobs"] <= GOAL_OVERHEAD for run in two.values()) else "**missed**"
        lines += ["", f"Goal: at most {GOAL_OVERHEAD:.0%} overhead at 2 workers. Over the run's own jobs: "
                  + ", ".join(f"{label} {run['overhead_over_jobs']:+.1%}" for label, run in two.items())
                  + f" ({verdict})."]
        if here is not None:
            lines += ["Against the plain loop in this process: " + ", ".join(
                f"{label} {run['seconds'] * 2 / here['seconds'] - 1:+.1%}" for label, run in two.items())
                + "; against the loop in a fresh process: " + ", ".join(
                f"{label} {run['overhead']:+.1%}" for label, run in two.items())
                + f", where the jobs themselves ran slower, as the loop in this process did "
                f"({here['jobs_slower']:+.1%})."]
    path = folder / "batch.md"
    path.write_text("\n".join(lines) + "\n")
    return path


if __name__ == "__main__":
    main()
