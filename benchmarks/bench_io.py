"""Benchmark: reading OBJ files with pyhalfedge against OpenMesh's reader.

Geodesic spheres (an icosahedron whose faces are each cut into n^2
triangles, projected to the unit sphere) of about 10k, 100k and 1M faces are
written as OBJ with ``halfedge.write_obj`` (coordinates in full ``repr``
precision) to a temporary folder, then read back with

* ``read_obj_arrays``  -- parsing only: (V, 3) float64 and (F, 3) int64 arrays,
* ``read_obj``         -- parsing plus building the SurfaceMesh,
* ``openmesh.read_trimesh`` -- parsing plus building OpenMesh's TriMesh.

Each time is the median of ``--runs`` runs after one warm-up run. The ratio
column is OpenMesh's time divided by ours (above 1: we are faster).

Usage::

    python3 benchmarks/bench_io.py [--runs 5] [--frequencies 22 71 224]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

import halfedge as he


def geodesic_sphere(frequency: int):
    """Vertices (V, 3) and triangles (20 n^2, 3) of the frequency-n geodesic sphere."""
    t = (1 + 5 ** 0.5) / 2
    corners = np.array([[-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0], [0, -1, t], [0, 1, t],
                        [0, -1, -t], [0, 1, -t], [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1]])
    ico = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                    [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                    [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                    [8, 6, 7], [9, 8, 1]])
    n = frequency
    # barycentric lattice points (i, j) with i + j <= n on one icosahedron face
    i, j = (a.ravel() for a in np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij"))
    keep = i + j <= n
    i, j = i[keep], j[keep]
    local = np.full((n + 1, n + 1), -1)
    local[i, j] = np.arange(i.size)
    a, b = (x.ravel() for x in np.meshgrid(np.arange(n), np.arange(n), indexing="ij"))
    up, down = a + b <= n - 1, a + b <= n - 2
    triangles = np.vstack([
        np.stack([local[a[up], b[up]], local[a[up] + 1, b[up]], local[a[up], b[up] + 1]], axis=1),
        np.stack([local[a[down] + 1, b[down]], local[a[down] + 1, b[down] + 1],
                  local[a[down], b[down] + 1]], axis=1),
    ])
    weights = np.stack([n - i - j, i, j], axis=1) / n
    points = np.einsum("pk,fkd->fpd", weights, corners[ico]).reshape(-1, 3)
    faces = (triangles[None] + i.size * np.arange(len(ico))[:, None, None]).reshape(-1, 3)
    # merge the lattice points shared by neighbouring icosahedron faces
    _, first, inverse = np.unique(np.round(points * 1e6).astype(np.int64), axis=0,
                                  return_index=True, return_inverse=True)
    points = points[first]
    faces = inverse.ravel()[faces]
    return points / np.linalg.norm(points, axis=1, keepdims=True), faces


def median_time(function, runs: int) -> float:
    function()  # warm-up
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        function()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=5, help="timed runs per reader (after a warm-up)")
    parser.add_argument("--frequencies", type=int, nargs="+", default=[22, 71, 224],
                        help="geodesic frequencies n (20 n^2 faces; default ~10k, 100k, 1M)")
    args = parser.parse_args()
    try:
        import openmesh
    except ImportError:  # still time our readers
        openmesh = None
        print("openmesh is not installed: only pyhalfedge's readers are timed")

    rows = []
    with tempfile.TemporaryDirectory() as folder:
        for n in args.frequencies:
            vertices, faces = geodesic_sphere(n)
            mesh = he.SurfaceMesh(vertices, faces)
            path = Path(folder) / f"sphere_{n}.obj"
            he.write_obj(path, mesh)
            size_mb = path.stat().st_size / 1e6
            ours_arrays = median_time(lambda: he.io.read_obj_arrays(path), args.runs)
            ours_mesh = median_time(lambda: he.read_obj(path), args.runs)
            theirs = float("nan")
            if openmesh is not None:
                theirs = median_time(lambda: openmesh.read_trimesh(str(path)), args.runs)
            rows.append((mesh.n_faces, mesh.n_vertices, size_mb, ours_arrays, ours_mesh, theirs))
            path.unlink()

    print(f"OBJ read, median of {args.runs} runs after a warm-up (seconds)")
    header = ("faces", "vertices", "MB", "read_obj_arrays", "read_obj", "openmesh",
              "om/arrays", "om/read_obj")
    print("| " + " | ".join(header) + " |")
    print("|" + "|".join("---:" for _ in header) + "|")
    for faces, vertices, size_mb, arrays, full, theirs in rows:
        print(f"| {faces} | {vertices} | {size_mb:.1f} | {arrays:.4f} | {full:.4f} | {theirs:.4f} "
              f"| {theirs / arrays:.2f} | {theirs / full:.2f} |")


if __name__ == "__main__":
    main()
