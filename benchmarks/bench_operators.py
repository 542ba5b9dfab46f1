"""Benchmark of the vectorized operators against libigl, and of the circulation path.

Run from the repository root (takes about a minute, mostly building and
timing the 1.3M-face sphere)::

    python3 benchmarks/bench_operators.py            # icospheres of 5k .. 1.3M faces
    python3 benchmarks/bench_operators.py --levels 4 5 6

What is timed (best of ``--repeats`` runs, wall clock):

* ``L+M``: ``cotan_laplacian(mesh)`` plus ``mass_matrix(mesh, kind)`` against
  ``igl.cotmatrix(V, F)`` plus ``igl.massmatrix(V, F, type)``, for the Voronoi
  (libigl's default for triangles) and barycentric mass matrices;
* ``G``: ``gradient_matrix(mesh)`` against ``igl.grad(V, F)``;
* ``circulation L``: ``cotan_laplacian(spot, method="circulation")``.

Every run of ours starts from a fresh mesh (``mesh.with_positions``), so
nothing cached by an earlier run (face geometry, cotangents, matrices, the
core's bulk arrays) is reused: the timing includes all the per-mesh work
from positions and connectivity. Mesh construction and the (V, F) arrays
given to libigl are prepared outside the timed region. Ours and libigl run
alternately, so that both see the same machine load. Goals (issue, Step 2): vectorized L+M at
most 0.8x libigl at 100k faces and above, G at most 1.0x ``igl.grad``,
circulation L on spot under 1 second.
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


def best_pair(ours, theirs, mesh, repeats: int) -> tuple:
    """Best wall times of ``ours(fresh mesh)`` and ``theirs()``, run alternately ``repeats`` times.

    Alternating the two keeps them under the same machine load; every run of
    ours gets a fresh mesh (``mesh.with_positions``: same connectivity, empty
    cache), made outside the timed region.
    """
    best_ours = best_theirs = np.inf
    for _ in range(repeats):
        best_ours = min(best_ours, timed(ours, mesh.with_positions(mesh.positions)))
        if theirs is not None:
            best_theirs = min(best_theirs, timed(lambda _: theirs()))
    return best_ours, best_theirs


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
        row[f"ours LM {kind}"], row[f"igl LM {kind}"] = best_pair(
            lambda m: (ops.cotan_laplacian(m), ops.mass_matrix(m, kind)), theirs, mesh, repeats)
    row["ours G"], row["igl G"] = best_pair(
        lambda m: ops.gradient_matrix(m), None if igl is None else (lambda: igl.grad(V, F)), mesh, repeats)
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
    print("| faces | vertices | L+M voronoi ours / igl (s) | ratio | L+M barycentric ours / igl (s) | ratio "
          "| G ours / igl (s) | ratio |")
    print("|---:|---:|---:|---:|---:|---:|---:|---:|")
    rows = []
    for level in args.levels:
        r = bench_level(level, args.repeats, igl)
        rows.append(r)
        cells = []
        for ours, theirs in (("ours LM voronoi", "igl LM voronoi"), ("ours LM barycentric", "igl LM barycentric"),
                             ("ours G", "igl G")):
            if igl is None:
                cells += [f"{r[ours]:.4f} / -", "-"]
            else:
                cells += [f"{r[ours]:.4f} / {r[theirs]:.4f}", f"{r[ours] / r[theirs]:.2f}"]
        print(f"| {r['faces']} | {r['vertices']} | " + " | ".join(cells) + " |", flush=True)
    print()
    if igl is not None:
        big = [r for r in rows if r["faces"] >= 80_000]
        worst_lm = max((r[f"ours LM {k}"] / r[f"igl LM {k}"] for r in big for k in ("voronoi", "barycentric")),
                       default=np.nan)
        worst_g = max((r["ours G"] / r["igl G"] for r in rows), default=np.nan)
        print(f"goals: L+M <= 0.8x libigl from ~100k faces (worst {worst_lm:.2f} at >= 80k faces); "
              f"G <= 1.0x igl.grad (worst {worst_g:.2f})")
    if SPOT.exists():
        spot = he.read_mesh(SPOT)
        t_circ, _ = best_pair(lambda m: ops.cotan_laplacian(m, method="circulation"), None, spot, args.repeats)
        t_vec, _ = best_pair(lambda m: ops.cotan_laplacian(m), None, spot, args.repeats)
        print(f"circulation cotan_laplacian on spot ({spot.n_vertices} vertices, {spot.n_faces} faces): "
              f"{t_circ:.3f} s (vectorized {t_vec * 1e3:.2f} ms)")
    else:
        print(f"{SPOT} not found: circulation timing skipped")


if __name__ == "__main__":
    main()
