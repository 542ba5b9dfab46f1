"""Benchmark of the vectorized operators against libigl, and of the circulation path.

Run from the repository root::

    python3 benchmarks/bench_operators.py            # icospheres of 5k .. 1.3M faces
    python3 benchmarks/bench_operators.py --levels 4 5 6

What is timed (best of ``--repeats`` runs, wall clock):

* ``L+M``: ``cotan_laplacian(mesh)`` plus ``mass_matrix(mesh, kind)`` against
  ``igl.cotmatrix(V, F)`` plus ``igl.massmatrix(V, F, type)``, for the Voronoi
  (libigl's default for triangles) and barycentric mass matrices;
* ``G``: ``gradient_matrix(mesh)`` against ``igl.grad(V, F)``;
* ``circulation L``: ``cotan_laplacian(spot, method="circulation")``.

Ours is timed in two scopes. **From (V, F)**: ``SurfaceMesh(V, F)`` is built
inside the timed region, the work libigl does from the same arrays (the goal
scope). **On a built mesh**: a fresh ``SurfaceMesh(V, F)`` is built before the
timer starts, so nothing derived (face geometry, cotangents, matrices, bulk
arrays) is cached. Ours and libigl run alternately, so that both see the same
machine load. Goals (issue 13): L+M from (V, F) at most 1.0x libigl and on a
built mesh at most 0.8x, at 100k faces and above; ``python -m benchmarks``
reports them with every peer.
"""

from __future__ import annotations

import argparse
import gc
import platform
import time
from pathlib import Path

import numpy as np

import halfedge as he
from halfedge import operators as ops
from halfedge import shapes

SPOT = Path(__file__).resolve().parents[2] / "shared" / "data" / "spot.obj"


def timed(run, arg=None) -> float:
    gc.collect()
    start = time.perf_counter()
    run(arg)
    return time.perf_counter() - start


def best_times(ours, theirs, V, F, repeats: int) -> tuple:
    """Best wall times of ours from (V, F), ours on a built mesh, and ``theirs()``, run alternately.

    Alternating keeps them under the same machine load. From (V, F), the
    ``SurfaceMesh(V, F)`` build is timed; on a built mesh, a fresh mesh is
    built outside the timed region (nothing derived cached).
    """
    best_vf = best_built = best_theirs = np.inf
    for _ in range(repeats):
        best_vf = min(best_vf, timed(lambda _: ours(he.SurfaceMesh(V, F))))
        best_built = min(best_built, timed(ours, he.SurfaceMesh(V, F)))
        if theirs is not None:
            best_theirs = min(best_theirs, timed(lambda _: theirs()))
    return best_vf, best_built, best_theirs


def bench_level(level: int, repeats: int, igl) -> dict:
    mesh = shapes.icosphere(level)
    V = np.ascontiguousarray(mesh.positions)
    F = np.ascontiguousarray(mesh.fv_indices())
    row = {"level": level, "faces": mesh.n_faces, "vertices": mesh.n_vertices}
    for kind, igl_type in (("voronoi", "MASSMATRIX_TYPE_VORONOI"), ("barycentric", "MASSMATRIX_TYPE_BARYCENTRIC")):
        theirs = None
        if igl is not None:
            mass_type = getattr(igl, igl_type)
            theirs = lambda: (igl.cotmatrix(V, F), igl.massmatrix(V, F, mass_type))  # noqa: E731
        row[f"vf LM {kind}"], row[f"built LM {kind}"], row[f"igl LM {kind}"] = best_times(
            lambda m: (ops.cotan_laplacian(m), ops.mass_matrix(m, kind)), theirs, V, F, repeats)
    row["vf G"], row["built G"], row["igl G"] = best_times(
        ops.gradient_matrix, None if igl is None else (lambda: igl.grad(V, F)), V, F, repeats)
    return row


def main(argv=None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--levels", type=int, nargs="+", default=[4, 5, 6, 7, 8],
                        help="icosphere subdivision levels (F = 20 * 4^level)")
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args(argv)
    try:
        import igl
    except ImportError:
        igl = None
        print("libigl not installed (pip install libigl): timing ours only")
    print(f"# bench_operators: Python {platform.python_version()}, numpy {np.__version__}, "
          f"{platform.machine()}, best of {args.repeats}")
    print()
    cols = [("LM voronoi", "L+M voronoi"), ("LM barycentric", "L+M barycentric"), ("G", "G")]
    print("| faces | vertices | " + " | ".join(f"{t} from (V, F) / built / igl (s) | ratios (V, F) / built"
                                              for _, t in cols) + " |")
    print("|---:|---:|" + "---:|---:|" * len(cols))
    rows = []
    for level in args.levels:
        r = bench_level(level, args.repeats, igl)
        rows.append(r)
        cells = []
        for key, _ in cols:
            vf, built, theirs = r[f"vf {key}"], r[f"built {key}"], r[f"igl {key}"]
            if igl is None:
                cells += [f"{vf:.4f} / {built:.4f} / -", "-"]
            else:
                cells += [f"{vf:.4f} / {built:.4f} / {theirs:.4f}", f"{vf / theirs:.2f} / {built / theirs:.2f}"]
        print(f"| {r['faces']} | {r['vertices']} | " + " | ".join(cells) + " |", flush=True)
    print()
    if igl is not None:
        big = [r for r in rows if r["faces"] >= 100_000]
        kinds = ("voronoi", "barycentric")
        worst_vf = max((r[f"vf LM {k}"] / r[f"igl LM {k}"] for r in big for k in kinds), default=np.nan)
        worst_built = max((r[f"built LM {k}"] / r[f"igl LM {k}"] for r in big for k in kinds), default=np.nan)
        print(f"goals at >= 100k faces: L+M from (V, F) <= 1.0x libigl (worst {worst_vf:.2f}); "
              f"on a built mesh <= 0.8x (worst {worst_built:.2f})")
    if SPOT.exists():
        spot = he.read_mesh(SPOT)
        V, F = np.ascontiguousarray(spot.positions), np.ascontiguousarray(spot.fv_indices())
        _, t_circ, _ = best_times(lambda m: ops.cotan_laplacian(m, method="circulation"), None, V, F, args.repeats)
        _, t_vec, _ = best_times(ops.cotan_laplacian, None, V, F, args.repeats)
        print(f"circulation cotan_laplacian on spot ({spot.n_vertices} vertices, {spot.n_faces} faces), on a built "
              f"mesh: {t_circ:.3f} s (vectorized {t_vec * 1e3:.2f} ms)")
    else:
        print(f"{SPOT} not found: circulation timing skipped")


if __name__ == "__main__":
    main()
