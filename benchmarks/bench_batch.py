"""Throughput of ``halfedge.batch.run`` (meshes per second) and its overhead against a plain loop.

``python -m benchmarks.bench_batch [--meshes 200] [--faces 10000] [--job info] [--rounds 3] [--out FILE.json]``

Writes ``--meshes`` generated tori of about ``--faces`` faces (OBJ) to a
temporary folder, then times: a plain loop calling the job's own function
in this process (the reference), ``run(..., workers=1)`` (in this process:
the overhead of hashing, rows and the journal), the process pool at 1 and 2
workers, and a ``dask.distributed.LocalCluster`` at 1 and 2 workers (when
installed; :func:`halfedge.batch.local_cluster`, the cluster of ``run(...,
"local")``). One-time start-up (imports, starting the cluster) is kept out
of the timings, as it is for the loop. Overhead at ``n`` workers is ``time_n * n / time_loop - 1``:
the part of ``n`` cores' time not spent in the jobs; the goal of the
datasets step is at most 10% at 2 workers for meshes of 10k faces.
"""

from __future__ import annotations

import argparse
import contextlib
import json
import math
import os
import tempfile
import time
from pathlib import Path

import numpy as np

import halfedge as he
from halfedge import batch, shapes


def make_folder(folder: Path, meshes: int, faces: int) -> list:
    m = max(3, int(math.sqrt(faces / 4)))        # torus(2m, m) has 4 m^2 triangles
    for i in range(meshes):
        he.write_mesh(folder / f"t{i:04d}.obj", shapes.torus(2 * m + i % 3, m, 1.0, 0.4))
    return batch.expand_inputs([folder])


def timed(function) -> float:
    start = time.perf_counter()
    function()
    return time.perf_counter() - start


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--meshes", type=int, default=200)
    p.add_argument("--faces", type=int, default=10000)
    p.add_argument("--job", default="info", choices=tuple(batch.JOBS))
    p.add_argument("--workers", type=int, nargs="+", default=[1, 2])
    p.add_argument("--rounds", type=int, default=3,
                   help="rounds of all contestants in turn (the machine's speed drifts); medians are reported")
    p.add_argument("--out", default=None, help="also write the results here (JSON)")
    args = p.parse_args(argv)
    results = {"meshes": args.meshes, "faces": args.faces, "job": args.job, "cores": os.cpu_count(),
               "rounds": args.rounds, "runs": {}}
    with tempfile.TemporaryDirectory() as scratch, contextlib.ExitStack() as stack:
        names = make_folder(Path(scratch), args.meshes, args.faces)
        job = batch.JOBS[args.job]

        def loop():
            for name in names:
                job.function(name, batch._command_args(args.job, name, None))
        loop()                                               # imports and caches out of the timings
        batch.run(args.job, names[:2], workers=1)            # and run's own (pandas): a one-time start-up cost
        contestants = {"plain loop": loop, "run, in process": lambda: batch.run(args.job, names, workers=1)}
        for n in args.workers:
            if n > 1:
                contestants[f"process pool, {n} workers"] = lambda n=n: batch.run(args.job, names, workers=n)
        try:
            import distributed
        except ImportError:
            distributed = None
        if distributed is not None:
            for n in args.workers:
                cluster = stack.enter_context(batch.local_cluster(n))
                client = stack.enter_context(distributed.Client(cluster, set_as_default=False))
                batch.run(args.job, names[:2 * n], client)     # workers import halfedge out of the timing
                contestants[f"dask LocalCluster, {n} workers"] = lambda c=client: batch.run(args.job, names, c)
        times = {label: [] for label in contestants}
        for r in range(args.rounds):
            order = list(contestants) if r % 2 == 0 else list(reversed(contestants))
            for label in order:
                times[label].append(timed(contestants[label]))
        runs = {label: float(np.median(t)) for label, t in times.items()}
        results["all_seconds"] = times
    loop_time = runs["plain loop"]
    for label, seconds in runs.items():
        n = 1 if "in process" in label or label == "plain loop" else int(label.split(", ")[1].split()[0])
        results["runs"][label] = {"seconds": seconds, "meshes_per_second": args.meshes / seconds,
                                  "overhead": seconds * n / loop_time - 1.0}
        print(f"{label:32s} {seconds:8.2f} s {args.meshes / seconds:8.1f} meshes/s  "
              f"overhead {seconds * n / loop_time - 1.0:+.1%}")
    if args.out:
        Path(args.out).write_text(json.dumps(results, indent=2))
    return results


if __name__ == "__main__":
    main()
