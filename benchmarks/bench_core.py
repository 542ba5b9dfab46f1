"""Half-edge core against openmesh-python, in one process, interleaved.

Run:  python benchmarks/bench_core.py [--max-subdivisions 8] [--repeat 5]

Icospheres of about 20k, 330k and 1.3M faces (subdivision levels 5, 7, 8):
mesh build from (V, F), a Python loop over every vertex one-ring with the
circulators, and the bulk ``vv_indices()``. Each row prints the median of
``--repeat`` runs after a warm-up, and ours / openmesh (below 1: we are faster).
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


def interleaved(ours, theirs, repeat: int) -> tuple[float, float]:
    """Medians of ``ours`` and ``theirs`` timed alternately, so drift hits both alike."""
    ours(), theirs()
    a, b = [], []
    for _ in range(repeat):
        start = time.perf_counter(); ours(); a.append(time.perf_counter() - start)
        start = time.perf_counter(); theirs(); b.append(time.perf_counter() - start)
    return statistics.median(a), statistics.median(b)


def loop_ours(mesh):
    def run():
        count = 0
        for v in range(mesh.n_vertices):
            for _ in mesh.adjacent_vertices(v):
                count += 1
        return count
    return run


def loop_openmesh(om_mesh):
    def run():
        count = 0
        for vh in om_mesh.vertices():
            for _ in om_mesh.vv(vh):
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
        build = interleaved(lambda: he.SurfaceMesh(V, F), (lambda: om.TriMesh(V, F)) if om else (lambda: None), args.repeat)
        rows.append(("build from (V, F)", n_faces, *build))
        # with_positions gives a mesh sharing connectivity but with empty caches, so vv is recomputed
        rows.append(("bulk vv_indices()", n_faces, *interleaved(
            lambda: mesh.with_positions(V).vv_indices(),
            (lambda: om_mesh.vv_indices()) if om else (lambda: None), args.repeat)))
        if n_faces <= args.loop_max_faces:
            # the warm-up run builds the circulators' lists once per mesh; the timed runs are the loop itself
            rows.append(("Python loop over all one-rings", n_faces, *interleaved(
                loop_ours(mesh), loop_openmesh(om_mesh) if om else (lambda: None), max(3, args.repeat // 2))))

    print(f"\n{'stage':34s} {'faces':>9s} {'ours (s)':>10s} {'openmesh (s)':>13s} {'ratio':>7s}")
    for name, n_faces, ours, theirs in rows:
        ratio = ours / theirs if om and theirs > 0 else float("nan")
        print(f"{name:34s} {n_faces:9d} {ours:10.4f} {theirs if om else float('nan'):13.4f} {ratio:7.2f}")


if __name__ == "__main__":
    main()
