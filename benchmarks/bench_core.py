"""Half-edge core against openmesh-python, in one process, interleaved.

Run:  python benchmarks/bench_core.py [--max-subdivisions 8] [--repeat 5]

Icospheres of about 20k, 330k and 1.3M faces (subdivision levels 5, 7, 8):
mesh build from (V, F) on the natural vertex order and on a shuffled one
(vertex ids randomly permuted, faces remapped), a Python loop over every
vertex one-ring with the circulators -- cold (the first traversal of a fresh
mesh, built before the timer starts: what the circulators build on first use
is timed) and warm (the same mesh again) -- and the bulk ``vv_indices()`` on a
fresh mesh. Each row prints the median of ``--repeat`` runs after a warm-up,
and ours / openmesh (below 1: we are faster). ``python -m benchmarks`` runs
the same stages in the full report.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

import halfedge as he


def median_time(fn, repeat: int) -> float:
    fn()  # warm-up
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def interleaved(ours, theirs, repeat: int, prepare_ours=None, prepare_theirs=None) -> tuple[float, float]:
    """Medians of ``ours`` and ``theirs`` timed alternately, so drift hits both alike.

    ``prepare_*`` (untimed) make the argument of each run, e.g. a fresh mesh for a cold run.
    """
    def once(run, prepare):
        arg = prepare() if prepare else None
        start = time.perf_counter()
        run(arg) if prepare else run()
        return time.perf_counter() - start
    once(ours, prepare_ours), once(theirs, prepare_theirs)
    a, b = [], []
    for _ in range(repeat):
        a.append(once(ours, prepare_ours))
        b.append(once(theirs, prepare_theirs))
    return statistics.median(a), statistics.median(b)


def shuffled(V, F, seed=0):
    """(V, F) with the vertex ids randomly permuted and the faces remapped."""
    perm = np.random.default_rng(seed).permutation(len(V))
    Vs = np.empty_like(V)
    Vs[perm] = V
    return Vs, perm[F]


def loop_ours(mesh=None):
    def run(fresh=None):
        mesh_ = mesh if fresh is None else fresh
        count = 0
        for v in range(mesh_.n_vertices):
            for _ in mesh_.adjacent_vertices(v):
                count += 1
        return count
    return run


def loop_openmesh(om_mesh=None):
    def run(fresh=None):
        m = om_mesh if fresh is None else fresh
        count = 0
        for vh in m.vertices():
            for _ in m.vv(vh):
                count += 1
        return count
    return run


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--levels", type=int, nargs="+", default=[5, 7, 8], help="icosphere subdivision levels")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--loop-max-faces", type=int, default=400_000,
                        help="skip the (slow) Python loop rows above this many faces")
    args = parser.parse_args(argv)
    try:
        import openmesh as om
    except ImportError:
        om = None
        print("openmesh not installed: peer columns skipped (pip install openmesh)")

    rows = []
    for level in args.levels:
        sphere = he.shapes.icosphere(level)
        V, F = np.array(sphere.positions), np.array(sphere.fv_indices())
        n_faces = F.shape[0]
        mesh = he.SurfaceMesh(V, F)
        om_mesh = om.TriMesh(V, F) if om else None
        none = lambda *_: None  # noqa: E731
        build = interleaved(lambda: he.SurfaceMesh(V, F), (lambda: om.TriMesh(V, F)) if om else none, args.repeat)
        rows.append(("build from (V, F), natural order", n_faces, *build))
        Vs, Fs = shuffled(V, F)
        build = interleaved(lambda: he.SurfaceMesh(Vs, Fs), (lambda: om.TriMesh(Vs, Fs)) if om else none,
                            args.repeat)
        rows.append(("build from (V, F), shuffled order", n_faces, *build))
        # a fresh mesh per run (built untimed): nothing derived is cached, so vv is computed
        fresh = lambda: he.SurfaceMesh(V, F)  # noqa: E731
        rows.append(("bulk vv_indices(), built mesh", n_faces, *interleaved(
            lambda m: m.vv_indices(), (lambda: om_mesh.vv_indices()) if om else none, args.repeat,
            prepare_ours=fresh)))
        if n_faces <= args.loop_max_faces:
            rounds = max(3, args.repeat // 2)
            # cold: the first traversal of a fresh mesh (what the circulators build on first use is timed)
            rows.append(("Python loop over all one-rings, cold", n_faces, *interleaved(
                loop_ours(), loop_openmesh() if om else none, rounds, prepare_ours=fresh,
                prepare_theirs=(lambda: om.TriMesh(V, F)) if om else None)))
            # warm: the same mesh again (the warm-up run builds what the circulators need)
            rows.append(("Python loop over all one-rings, warm", n_faces, *interleaved(
                loop_ours(mesh), loop_openmesh(om_mesh) if om else none, rounds)))

    print(f"\n{'stage':40s} {'faces':>9s} {'ours (s)':>10s} {'openmesh (s)':>13s} {'ratio':>7s}")
    for name, n_faces, ours, theirs in rows:
        ratio = ours / theirs if om and theirs > 0 else float("nan")
        print(f"{name:40s} {n_faces:9d} {ours:10.4f} {theirs if om else float('nan'):13.4f} {ratio:7.2f}")


if __name__ == "__main__":
    main()
