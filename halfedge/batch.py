"""The per-mesh commands over many meshes: one table row per mesh.

:func:`run` runs a job (``info``, ``geodesics``, ``curvature``,
``spectrum``, ``repair``) over OBJ/OFF/PLY files, in a plain process pool
or on a Dask cluster (``dask.distributed``), and returns a pandas DataFrame
with one row per mesh; ``halfedge batch`` is the command-line front end.

Each job is the single-mesh command's own code (``halfedge info``'s
:func:`halfedge.apps.info.summary`, ``halfedge geodesics``'s
:func:`halfedge.apps.geodesics.compute`, ...) run with the command's
default options, so a row holds the numbers the command prints.

A file that cannot be read or processed never stops the run: its row has
``status`` ``"error"`` (or ``"timeout"`` past the per-mesh time limit),
``error_class`` and ``error``, the one-line message the command prints
after ``halfedge COMMAND: error:``. Rows are keyed by ``path`` (absolute)
and ``hash`` (SHA-256 of the file's bytes); with ``out``, each row is
appended to a journal (``OUT.partial.jsonl``) as it arrives, and the table
(Parquet for ``.parquet``, else CSV) is written at the end, so an
interrupted run loses at most the meshes in flight and ``resume=True``
computes only the meshes not yet in the table or the journal.

Needs pandas (and pyarrow for Parquet, dask[distributed] for a cluster):
``pip install -e '.[batch]'``.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import json
import os
import signal
import threading
import time
from dataclasses import dataclass
from functools import lru_cache
from pathlib import Path
from typing import Callable, Iterable

import numpy as np

__all__ = ["run", "local_cluster", "command_args", "JOBS", "Job", "expand_inputs", "content_hash", "read_table",
           "MESH_SUFFIXES", "DEFAULT_TIME_LIMIT", "MAX_MESHES_PER_TASK", "MeshTimeoutError"]

#: File suffixes that :func:`expand_inputs` collects from folders.
MESH_SUFFIXES = (".obj", ".off", ".ply")

#: Per-mesh time limit of :func:`run` and ``halfedge batch`` in seconds.
DEFAULT_TIME_LIMIT = 600.0

#: Columns every row has, before the job's own.
KEY_COLUMNS = ("path", "hash", "job", "status", "error_class", "error", "seconds")


class MeshTimeoutError(RuntimeError):
    """A mesh took longer than the per-mesh time limit of :func:`run`."""


# --------------------------------------------------------------- jobs
@dataclass(frozen=True)
class Job:
    """A per-mesh job of :func:`run`: ``function(path, args) -> dict`` of scalars.

    ``args`` is the namespace ``halfedge COMMAND PATH`` would get (the
    command's defaults, overridden by :func:`run`'s ``options``); for a job
    added to :data:`JOBS` that is no command, the namespace of ``options``.
    A job added at run time reaches process-pool workers (forked) but not
    the workers of a Dask cluster, which import :mod:`halfedge.batch` afresh.

    Examples
    --------
    >>> JOBS["vertex-count"] = Job("vertex-count", lambda path, args: {"n": 3}, "a constant, for the example")
    >>> run("vertex-count", [], workers=1).empty
    True
    >>> del JOBS["vertex-count"]
    """

    name: str
    function: Callable
    description: str


def _scalar(value):
    if isinstance(value, np.generic):
        return value.item()
    return value


def _flat(summary: dict) -> dict:
    """A command's summary as table cells: numbers and strings only.

    3-vectors become ``KEY_x``, ``KEY_y``, ``KEY_z``; index arrays (isolated
    vertices, degenerate faces) their count; other lists and dicts JSON text.
    """
    row = {}
    for key, value in summary.items():
        if isinstance(value, np.ndarray) and value.dtype.kind == "f" and value.shape == (3,):
            for axis, x in zip("xyz", value):
                row[f"{key}_{axis}"] = float(x)
        elif isinstance(value, np.ndarray) or (isinstance(value, list) and key.endswith(("vertices", "faces"))):
            row[key] = int(len(value))
        elif isinstance(value, dict):
            row[key] = json.dumps({str(k): _scalar(v) for k, v in value.items()})
        elif isinstance(value, (list, tuple)):
            row[key] = json.dumps([_scalar(v) for v in value])
        else:
            row[key] = _scalar(value)
    return row


def _load(path):
    from halfedge.apps.common import Log, load_mesh
    mesh, _, _ = load_mesh(path, None, Log(0))
    return mesh


def _info_job(path, args) -> dict:
    from halfedge.apps import info
    row = _flat(info.summary(_load(path)))
    row["manifold"] = True
    return row


def _geodesics_job(path, args) -> dict:
    from halfedge.apps import geodesics
    from halfedge.apps.common import Log
    mesh = _load(path)
    row = {"vertices": mesh.n_vertices, "faces": mesh.n_faces}
    row.update(geodesics.compute(mesh, args, Log(0))["summary"])
    return row


def _curvature_job(path, args) -> dict:
    from halfedge.apps import curvature
    mesh = _load(path)
    row = {"vertices": mesh.n_vertices, "kind": args.kind}
    row.update(curvature.stats(curvature.compute(mesh, args.kind, args.area, args.normals)))
    return row


def _spectrum_job(path, args) -> dict:
    from halfedge import solvers
    from halfedge.apps import spectrum
    mesh = _load(path)
    values, _ = solvers.laplacian_eigenpairs(mesh, args.k, args.mass, backend=args.solver)
    row = {"vertices": mesh.n_vertices, "k": int(args.k),
           "multiplicities": json.dumps([[round(v, 12), n] for v, n in spectrum.clusters(values)])}
    row.update({f"eigenvalue_{i}": float(v) for i, v in enumerate(values)})
    return row


def _repair_job(path, args) -> dict:
    from halfedge.io import read_repaired
    mesh, report = read_repaired(path, merge_tolerance=args.tolerance, remove_unused=args.remove_unused)
    row = {"summary": report.summary(), "changes": len(report.changes)}
    row.update({kind: int(n) for kind, n in report.counts.items()})
    row.update({"vertices": mesh.n_vertices, "faces": mesh.n_faces, "components": mesh.n_components,
                "boundary_loops": mesh.n_boundary_loops})
    return row


#: The jobs of :func:`run` by name: the single-mesh commands' own summaries.
JOBS = {
    "info": Job("info", _info_job, "halfedge info: counts, topology, edge lengths, angles, degenerate and "
                                   "obtuse faces; manifold (a non-manifold file is an error row with "
                                   "manifold False)"),
    "geodesics": Job("geodesics", _geodesics_job, "halfedge geodesics: distance statistics from --source "
                                                  "(default vertex 0), stage timings"),
    "curvature": Job("curvature", _curvature_job, "halfedge curvature: Gauss-Bonnet and the curvature's "
                                                  "percentiles"),
    "spectrum": Job("spectrum", _spectrum_job, "halfedge spectrum: the K smallest eigenvalues"),
    "repair": Job("repair", _repair_job, "halfedge repair: what was changed (the repaired mesh is not written)"),
}


@lru_cache(maxsize=None)
def _parser():
    from halfedge.apps.cli import build_parser
    return build_parser()


def command_args(job: str, path: str, options: dict | None = None):
    """The arguments a job's function gets for one mesh: what ``halfedge JOB PATH`` would parse.

    Parameters
    ----------
    job : str
        A name of :data:`JOBS`.
    path : str
        The mesh file.
    options : dict or list of str, optional
        As for :func:`run`.

    Returns
    -------
    argparse.Namespace
        The command's defaults with ``options`` set; for a job that is no
        command, the namespace of ``options``. ``JOBS[job].function(path,
        command_args(job, path))`` is one mesh's row, as :func:`run` makes
        it (without the key columns, the time limit and the error rows).

    Raises
    ------
    ValueError
        An option the command does not have.

    Examples
    --------
    >>> command_args("geodesics", "mesh.obj", {"farthest": 4}).farthest
    4
    """
    import argparse
    from halfedge.apps.cli import COMMANDS
    if job not in {module.NAME for module in COMMANDS}:
        return argparse.Namespace(**{key.replace("-", "_"): value for key, value in (options or {}).items()})
    argv = [job, path] + (["--no-screenshot"] if job in ("geodesics", "curvature", "spectrum") else [])
    if isinstance(options, (list, tuple)):          # the command's own command-line options
        try:
            return _parser().parse_args(argv + [str(a) for a in options])
        except SystemExit:
            raise ValueError(f"invalid options for halfedge {job}: {' '.join(map(str, options))} "
                             f"(see halfedge {job} --help)") from None
    args = _parser().parse_args(argv)
    for key, value in (options or {}).items():
        key = key.replace("-", "_")
        if not hasattr(args, key):
            raise ValueError(f"halfedge {job} has no option {key!r}")
        setattr(args, key, value)
    return args


# --------------------------------------------------------------- one mesh
_NON_MANIFOLD = ("NonManifoldEdgeError", "NonManifoldVertexError", "InconsistentOrientationError")


class _PastTimeLimit(MeshTimeoutError):
    """Raised asynchronously in a thread past its deadline (:class:`_Watchdog`); reported as MeshTimeoutError."""


class _Watchdog:
    """One daemon thread per process that interrupts threads past their per-mesh deadline.

    ``PyThreadState_SetAsyncExc`` raises :class:`_PastTimeLimit` once in
    the late thread, at its next Python instruction (a long call into
    compiled code ends first). Once only: a job that swallows it (``except
    Exception``) runs to its end. :meth:`disarm` clears an exception raised
    but not yet delivered.
    """

    def __init__(self):
        self.reset()

    def reset(self) -> None:
        """No deadlines, no thread (also in a forked child: threads do not survive a fork, locks may be held)."""
        self._cv = threading.Condition()
        self._deadlines = {}              # thread ident -> monotonic deadline
        self._thread = None

    @staticmethod
    def _raise_in(ident: int, exc) -> None:
        import ctypes
        ctypes.pythonapi.PyThreadState_SetAsyncExc(ctypes.c_ulong(ident), ctypes.py_object(exc) if exc else None)

    def _watch(self) -> None:
        with self._cv:
            while True:
                now = time.monotonic()
                for ident, deadline in list(self._deadlines.items()):
                    if deadline <= now:
                        del self._deadlines[ident]
                        self._raise_in(ident, _PastTimeLimit)
                nearest = min(self._deadlines.values(), default=now + 3600.0)
                self._cv.wait(timeout=max(nearest - now, 1e-3))

    def arm(self, seconds: float) -> None:
        """The calling thread gets :class:`_PastTimeLimit` if it has not called :meth:`disarm` in ``seconds``."""
        with self._cv:
            if self._thread is None or not self._thread.is_alive():
                self._thread = threading.Thread(target=self._watch, daemon=True, name="halfedge-batch-watchdog")
                self._thread.start()
            self._deadlines[threading.get_ident()] = time.monotonic() + seconds
            self._cv.notify()

    def disarm(self) -> None:
        ident = threading.get_ident()
        with self._cv:
            self._deadlines.pop(ident, None)
            self._raise_in(ident, None)         # clear one raised but not yet delivered


_WATCHDOG = _Watchdog()
if hasattr(os, "register_at_fork"):          # a forked pool worker starts with no watchdog (threads do not fork)
    os.register_at_fork(after_in_child=_WATCHDOG.reset)


def _with_time_limit(function, seconds):
    """``function()``, or MeshTimeoutError after ``seconds``.

    In a process's main thread (the process pool) by SIGALRM. Elsewhere
    (Dask's worker threads) by :class:`_Watchdog`: the computation is
    interrupted at its next Python instruction, in the thread it runs in (a
    thread per mesh made the jobs about 15% slower in a Dask worker).
    """
    if not seconds or seconds <= 0:
        return function()
    message = f"the mesh took longer than the time limit of {seconds:g} s"
    if threading.current_thread() is threading.main_thread() and hasattr(signal, "SIGALRM"):
        def alarm(signum, frame):
            raise MeshTimeoutError(message)
        previous = signal.signal(signal.SIGALRM, alarm)
        signal.setitimer(signal.ITIMER_REAL, seconds)
        try:
            return function()
        finally:
            signal.setitimer(signal.ITIMER_REAL, 0)
            signal.signal(signal.SIGALRM, previous)
    try:
        _WATCHDOG.arm(seconds)
        return function()
    except _PastTimeLimit:
        raise MeshTimeoutError(message) from None
    finally:
        _WATCHDOG.disarm()


def _run_one(job: str, path: str, digest: str, options: dict | None, time_limit: float | None) -> dict:
    """The row of one mesh (never raises for the mesh's own errors)."""
    from halfedge.apps.cli import _one_line
    start = time.perf_counter()
    if digest is None:          # hashed here, in parallel, unless resume needed the keys first
        digest = content_hash(path)
    row = {"path": path, "hash": digest, "job": job, "status": "ok", "error_class": None, "error": None}
    try:
        args = command_args(job, path, options)
        row.update(_with_time_limit(lambda: JOBS[job].function(path, args), time_limit))
    except Exception as exc:
        row["status"] = "timeout" if isinstance(exc, MeshTimeoutError) else "error"
        row["error_class"] = type(exc).__name__
        row["error"] = _one_line(exc)
        if job == "info":
            row["manifold"] = False if type(exc).__name__ in _NON_MANIFOLD else None
    row["seconds"] = time.perf_counter() - start
    return row


# --------------------------------------------------------------- inputs and keys
def expand_inputs(inputs: Iterable) -> list:
    """Mesh files named by ``inputs``: files, folders (their OBJ/OFF/PLY files, recursively) and globs.

    Parameters
    ----------
    inputs : iterable of str or path-like
        File names, folder names or glob patterns (``"scans/*.ply"``,
        ``"data/**/*.obj"``).

    Returns
    -------
    list of str
        Absolute paths, sorted within each input, each once, in the order
        of ``inputs``.

    Raises
    ------
    FileNotFoundError
        An input that is no file, no folder and matches no file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> for name in ("b.off", "a.obj", "notes.txt"):
    ...     _ = (folder / name).write_text("")
    >>> [pathlib.Path(p).name for p in expand_inputs([folder])]
    ['a.obj', 'b.off']
    """
    import glob
    out, seen = [], set()
    for item in inputs:
        item = os.fspath(item)
        p = Path(item)
        if p.is_dir():
            found = sorted(q for q in p.rglob("*") if q.is_file() and q.suffix.lower() in MESH_SUFFIXES)
        elif p.is_file():
            found = [p]
        else:
            found = sorted(Path(q) for q in glob.glob(item, recursive=True) if Path(q).is_file())
            if not found:
                raise FileNotFoundError(f"{item}: no such file or folder, and no file matches it")
        for q in found:
            name = str(q.resolve())
            if name not in seen:
                seen.add(name)
                out.append(name)
    return out


def content_hash(path) -> str:
    """SHA-256 of the file's bytes (hex), the second half of a row's key.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> p = pathlib.Path(tempfile.mkdtemp()) / "empty.obj"
    >>> _ = p.write_bytes(b"")
    >>> content_hash(p)[:16]
    'e3b0c44298fc1c14'
    """
    h = hashlib.sha256()
    try:
        with open(path, "rb") as fh:
            for block in iter(lambda: fh.read(1 << 20), b""):
                h.update(block)
    except OSError:
        return ""          # the job reports the error
    return h.hexdigest()


# --------------------------------------------------------------- the table
def _journal(out: Path) -> Path:
    return out.with_name(out.name + ".partial.jsonl")


def _read_rows(out: Path) -> list:
    import pandas as pd
    rows = []
    if out.exists():
        frame = pd.read_parquet(out) if out.suffix.lower() == ".parquet" else pd.read_csv(out)
        frame = frame.astype(object).where(frame.notna(), None)
        rows += frame.to_dict("records")
    journal = _journal(out)
    if journal.exists():
        with open(journal, encoding="utf-8") as fh:
            for line in fh:
                try:
                    rows.append(json.loads(line))
                except json.JSONDecodeError:      # the last line of a killed run may be cut
                    pass
    return rows


def read_table(out):
    """The rows of a :func:`run` table, with those of its journal if the run was interrupted.

    Parameters
    ----------
    out : str or path-like
        The ``out`` of :func:`run` (``.parquet`` or ``.csv``).

    Returns
    -------
    pandas.DataFrame
        One row per mesh (a mesh's last row when it was computed twice).

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from halfedge import shapes, write_mesh
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> write_mesh(folder / "cube.off", shapes.cube())
    >>> _ = run("info", [folder], workers=1, out=folder / "t.csv")
    >>> read_table(folder / "t.csv")[["status", "genus"]].values.tolist()
    [['ok', 0]]
    """
    import pandas as pd
    return _frame(pd, _read_rows(Path(out)))


def _frame(pd, rows: list):
    latest = {}
    for row in rows:
        latest[(row.get("path"), row.get("hash"))] = row
    frame = pd.DataFrame(list(latest.values()))
    if frame.empty:
        return pd.DataFrame(columns=list(KEY_COLUMNS))
    for column in frame.columns:       # counts stay integers and flags booleans beside missing values
        values = [row[column] for row in latest.values() if row.get(column) is not None
                  and not (isinstance(row[column], float) and np.isnan(row[column]))]
        if values and all(isinstance(v, (bool, np.bool_)) for v in values):
            frame[column] = frame[column].astype("boolean")
        elif values and all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in values):
            frame[column] = frame[column].astype("Int64")
    first = [c for c in KEY_COLUMNS if c in frame.columns]
    return frame[first + [c for c in frame.columns if c not in first]].reset_index(drop=True)


def _write_table(frame, out: Path) -> None:
    tmp = out.with_name(out.name + ".tmp")
    if out.suffix.lower() == ".parquet":
        frame.to_parquet(tmp, index=False)
    else:
        frame.to_csv(tmp, index=False)
    os.replace(tmp, out)


# --------------------------------------------------------------- execution
#: A task of the process pool or of Dask runs up to this many meshes one after the other: one
#: task per mesh costs the scheduler (and the pool) a round trip per mesh, which for meshes of
#: 10k faces (15-20 ms each) was a large part of the time (docs/datasets.md). Small enough that a
#: run killed mid-way loses few meshes, and that every worker gets several tasks.
MAX_MESHES_PER_TASK = 8


def _chunks(tasks: list, workers: int) -> list:
    """``tasks`` in consecutive groups of at most :data:`MAX_MESHES_PER_TASK`, at least 4 per worker.

    The last ``workers * size`` meshes go in groups of a quarter of the size,
    so that the workers finish at nearly the same time.
    """
    workers = max(1, workers)
    size = max(1, min(MAX_MESHES_PER_TASK, len(tasks) // (4 * workers)))
    tail = max(0, len(tasks) - workers * size) // size * size if size > 1 else len(tasks)
    small = max(1, size // 4)
    return [tasks[i:i + size] for i in range(0, tail, size)] + \
        [tasks[i:i + small] for i in range(tail, len(tasks), small)]


def _run_many(args: list) -> list:
    """The rows of several meshes, one after the other (a task of the pool or of Dask)."""
    return [_run_one(*a) for a in args]


def _in_process(tasks, submit_args):
    for task in tasks:
        yield _run_one(*submit_args(task))


def _died_row(args, exc) -> dict:
    """The row of a mesh whose worker process died (killed, out of memory, a crash in compiled code)."""
    job, path, digest = args[:3]
    digest = content_hash(path) if digest is None else digest
    message = " ".join(str(exc).split()) or type(exc).__name__
    return {"path": path, "hash": digest, "job": job, "status": "error", "error_class": type(exc).__name__,
            "error": f"{type(exc).__name__}: the worker process died on this mesh ({message})", "seconds": None}


def _exit_with_parent(parent: int) -> None:
    """Pool worker initializer: exit when the ``run`` process is gone (killed: its workers would stay)."""
    def watch():
        while os.getppid() == parent:
            time.sleep(0.5)
        os._exit(1)
    threading.Thread(target=watch, daemon=True, name="halfedge-batch-parent-watch").start()


def _process_pool(tasks, submit_args, workers):
    """Rows from a process pool; a worker that dies breaks the pool, which is started again.

    The first round runs the meshes in groups (:func:`_chunks`). The meshes
    not finished when the pool broke are run again one per task in a new
    pool; a mesh whose pool broke twice is then run alone in a pool of its
    own, and gets an error row if that one breaks too: only the mesh that
    kills its worker is lost.
    """
    broken = {}
    rounds = [(_chunks(list(tasks), workers), workers)]
    while rounds:
        groups, n = rounds.pop(0)
        pool = cf.ProcessPoolExecutor(max_workers=max(1, min(n, len(groups))), initializer=_exit_with_parent,
                                      initargs=(os.getpid(),))
        retry, alone = [], []
        try:
            futures = {pool.submit(_run_many, [submit_args(task) for task in group]): group for group in groups}
            for future in cf.as_completed(futures):
                group = futures[future]
                try:
                    rows = future.result()
                except cf.process.BrokenProcessPool as exc:
                    for task in group:
                        broken[task] = broken.get(task, 0) + 1
                        if n == 1 and len(groups) == 1 and len(group) == 1:
                            yield _died_row(submit_args(task), exc)
                        else:
                            (alone if broken[task] >= 2 else retry).append(task)
                    continue
                yield from rows
        finally:
            pool.shutdown(wait=True, cancel_futures=True)
        if retry:
            rounds.append(([[task] for task in retry], workers))
        rounds.extend(([[task]], 1) for task in alone)


def _dask(tasks, submit_args, client):
    """Rows from a Dask cluster: groups of meshes (:func:`_chunks`), then one per task where a group died.

    A task whose workers died (``KilledWorker``, after Dask's own retries)
    has its meshes run again one per task, and a mesh whose task died again
    is run alone on the cluster (a worker's death also fails the tasks
    queued on it): only the mesh that kills its workers gets an error row.
    """
    from distributed import as_completed
    workers = max(1, sum(client.nthreads().values()))         # task slots: every worker's threads
    groups = _chunks(list(tasks), workers)
    # one message to the scheduler, not one per group
    futures = client.map(_run_many, [[submit_args(task) for task in group] for group in groups], pure=False)
    group_of = dict(zip((f.key for f in futures), groups))
    singles = []
    try:
        # with_results: results stream back in the background (a result() per future is a round trip)
        for future, rows in as_completed(futures, loop=client.loop, with_results=True, raise_errors=False):
            if future.status == "finished":
                yield from rows
            else:             # KilledWorker: a mesh of the group killed its workers; find which, one by one
                singles.extend(group_of[future.key])
        alone = []
        if singles:
            futures = client.map(_run_one, *zip(*(submit_args(task) for task in singles)), pure=False)
            task_of = dict(zip((f.key for f in futures), singles))
            for future, row in as_completed(futures, loop=client.loop, with_results=True, raise_errors=False):
                if future.status == "finished":
                    yield row
                else:         # the culprit, or a mesh queued on the worker it killed: run it alone
                    alone.append(task_of[future.key])
        for task in alone:
            futures = [client.submit(_run_one, *submit_args(task), pure=False)]
            try:
                row = futures[0].result()       # _run_one never raises: only the worker's death does
            except Exception as exc:
                row = _died_row(submit_args(task), exc)
            yield row
    finally:
        client.cancel([f for f in futures if not f.done()])


#: What Dask's nannies put in the environment of a worker before starting it, which slows numpy-heavy jobs.
_DASK_MALLOC_KEY = "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_"


def local_cluster(workers: int | None = None):
    """A ``distributed.LocalCluster`` of single-threaded worker processes, with glibc's default malloc.

    Dask starts its workers with ``MALLOC_TRIM_THRESHOLD_=65536`` (to give
    memory back to the system sooner). Setting that variable also fixes
    glibc's ``mmap`` threshold at 128 KiB, so every array of more than 16k
    float64 values is fresh memory from the kernel, paid in page faults on
    first touch: the ``info`` job of a 10k-face mesh ran 1.5x slower in such
    a worker than in a plain process (docs/datasets.md). This cluster's
    workers start without the variable (unless it is set in this process's
    environment by the user), like a plain Python process.

    Parameters
    ----------
    workers : int, optional
        Number of worker processes (default ``os.cpu_count()``).

    Returns
    -------
    distributed.LocalCluster
        Close it when done (it is a context manager); ``run(job, paths,
        distributed.Client(cluster))`` uses it.

    Examples
    --------
    >>> import distributed
    >>> from halfedge import batch
    >>> with batch.local_cluster(1) as cluster:           # doctest: +SKIP
    ...     with distributed.Client(cluster) as client:
    ...         table = batch.run("info", ["meshes/"], client)
    """
    import dask
    from distributed import LocalCluster
    inherited = os.environ.get("MALLOC_TRIM_THRESHOLD_")
    # a nanny copies its variables into this process's environment: one left by an earlier cluster
    # (Dask's value) would be inherited by the new workers, so it is taken out while they start
    dask_value = str(dask.config.get(_DASK_MALLOC_KEY, None))
    left_by_dask = inherited is not None and inherited == dask_value
    if left_by_dask:
        del os.environ["MALLOC_TRIM_THRESHOLD_"]
    try:
        with dask.config.set({_DASK_MALLOC_KEY: None}):
            return LocalCluster(n_workers=workers or os.cpu_count() or 1, threads_per_worker=1,
                                dashboard_address=None)
    finally:
        if left_by_dask:
            os.environ["MALLOC_TRIM_THRESHOLD_"] = inherited


def _dask_client(client, workers):
    """``(client, owned)`` for ``client`` (a Client, ``"local"`` or a scheduler address)."""
    from distributed import Client
    if not isinstance(client, str):
        return client, False
    if client == "local":
        return Client(local_cluster(workers)), True
    return Client(client), True


def run(job: str, paths, client=None, *, workers: int | None = None, out=None, resume: bool = False,
        time_limit: float | None = DEFAULT_TIME_LIMIT, options: dict | None = None, progress=None):
    """Run the per-mesh ``job`` over ``paths``: one row per mesh.

    Parameters
    ----------
    job : str
        A name of :data:`JOBS`: ``"info"``, ``"geodesics"``, ``"curvature"``,
        ``"spectrum"`` or ``"repair"``.
    paths : iterable of str or path-like
        Mesh files, folders and globs (:func:`expand_inputs`).
    client : None, distributed.Client or str, optional
        None: a plain process pool of ``workers`` processes (``workers=1``:
        in this process, one mesh after the other). A ``distributed.Client``:
        its cluster. ``"local"``: a new ``distributed.LocalCluster`` of
        ``workers`` single-threaded workers (default one per core), closed
        at the end. Any other string: the address of a Dask scheduler.
    workers : int, optional
        Number of processes (default ``os.cpu_count()``).
    out : str or path-like, optional
        Table to write: Parquet for ``.parquet``, CSV otherwise. Rows are
        journalled to ``OUT.partial.jsonl`` as they arrive; the table is
        written and the journal removed at the end.
    resume : bool
        Keep the rows of ``out`` (and of its journal) and compute only the
        meshes whose (path, content hash) has no row yet; the row of a file
        that changed since is replaced, rows of files not in ``paths`` are
        kept. Without it an existing table is replaced.
    time_limit : float or None
        Seconds per mesh (default :data:`DEFAULT_TIME_LIMIT`); a mesh past
        it gets a ``"timeout"`` row. None: no limit.
    options : dict or list of str, optional
        Options of the command overriding its defaults: a dict by their
        ``argparse`` names (``{"source": [3]}`` or ``{"farthest": 4}`` for
        geodesics, ``{"kind": "mean"}`` for curvature, ``{"k": 6}`` for
        spectrum), or the command-line words (``["--farthest", "4"]``).
    progress : callable, optional
        Called first with the number of meshes to compute (an int: those
        not kept from the table), then with each new row (a dict) as it
        arrives (the CLI's progress bar).

    Returns
    -------
    pandas.DataFrame
        One row per mesh in the order of ``paths``: ``path``, ``hash``,
        ``job``, ``status`` (``"ok"``, ``"error"`` or ``"timeout"``),
        ``error_class``, ``error`` (the command's one-line message),
        ``seconds``, then the job's columns (missing values on error rows).

    Raises
    ------
    KeyError
        ``job`` is not a name of :data:`JOBS`.
    ValueError
        An unknown option, or ``resume`` on a table of another job.
    FileNotFoundError
        An input matches no file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from halfedge import shapes, write_mesh
    >>> folder = pathlib.Path(tempfile.mkdtemp())
    >>> write_mesh(folder / "torus.obj", shapes.torus(12, 8, 1.0, 0.4))
    >>> _ = (folder / "broken.off").write_text("OFF\\n3 1 0\\n0 0 0\\n")
    >>> table = run("info", [folder], workers=1)
    >>> table["status"].tolist(), table["genus"].tolist()
    (['error', 'ok'], [<NA>, 1])
    >>> table.error[0].split(":")[0]
    'MeshFileError'

    """
    import pandas as pd
    if job not in JOBS:
        raise KeyError(f"unknown job {job!r} (choose from {', '.join(JOBS)})")
    command_args(job, "mesh.obj", options)          # unknown options fail here, not once per mesh
    names = expand_inputs(paths)
    out = Path(out) if out is not None else None
    # the content hashes are needed first only to resume; otherwise each worker hashes its own file
    keys = [(name, content_hash(name) if resume and out is not None else None) for name in names]
    previous = []
    if out is not None:
        if resume:
            previous = _read_rows(out)
            others = sorted({str(r.get("job")) for r in previous} - {job})
            if others:
                raise ValueError(f"{out} holds rows of the {', '.join(others)} job, not {job}: resume it with "
                                 f"the same job, or write {job} to another table")
            current = dict(keys)
            # a file changed since its row was written (new hash) is computed again, its old row dropped
            previous = [r for r in previous if current.get(r.get("path"), r.get("hash")) == r.get("hash")]
        else:
            for stale in (out, _journal(out)):
                if stale.exists():
                    stale.unlink()
    done = {(r.get("path"), r.get("hash")) for r in previous}
    todo = [key for key in keys if key not in done]

    def submit_args(key):
        return (job, key[0], key[1], options, time_limit)

    if progress is not None:
        progress(len(todo))
    owned = None
    if not todo:
        results = iter(())
    elif client is None:
        n = workers or os.cpu_count() or 1
        results = _in_process(todo, submit_args) if n == 1 or len(todo) <= 1 else \
            _process_pool(todo, submit_args, min(n, len(todo)))
    else:
        client, own = _dask_client(client, workers)
        owned = client if own else None
        results = _dask(todo, submit_args, client)
    rows = list(previous)
    journal = None
    try:
        if out is not None:
            journal = open(_journal(out), "a", encoding="utf-8")
        for row in results:
            rows.append(row)
            if journal is not None:
                journal.write(json.dumps(row, default=_scalar) + "\n")
                journal.flush()
            if progress is not None:
                progress(row)
    finally:
        if journal is not None:
            journal.close()
        if owned is not None:
            cluster = getattr(owned, "cluster", None)
            owned.close()
            if cluster is not None:
                cluster.close()
    # rows in the order of paths (one row per path: resume drops stale ones), before the frame is
    # made: its columns come in order of first appearance, the same however the rows arrived
    order = {name: i for i, name in enumerate(names)}
    rows.sort(key=lambda row: order.get(row.get("path"), len(order)))
    frame = _frame(pd, rows)
    if out is not None:
        _write_table(frame, out)
        _journal(out).unlink(missing_ok=True)
    return frame
