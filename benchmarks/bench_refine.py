"""Intrinsic Delaunay refinement: its cost at ~50k vertices and its accuracy on coarse sliver meshes.

Two parts, in one run (the development machine has 2 cores shared with
other jobs: compare only within a run):

1. **Cost** (``--sizes``): ``HeatGeodesics(SurfaceMesh(V, F), refine=True).precompute()``
   against ``HeatGeodesics(SurfaceMesh(V, F)).precompute()`` (the default,
   unrefined), both from (V, F), alternated round after round in this
   process; the median of the per-round ratios is reported, with the
   refinement alone (``refine_delaunay``) and its insertion count. Meshes:
   spot subdivided twice (46,850 vertices, the heat-method stages' 47k mesh)
   and the convex hull of 50k random points on a sphere (slivers everywhere:
   the worst case, information only).
2. **Accuracy** (``--accuracy``): mean over 10 random sources of
   mean |d - d*| / max d*, d* the exact polyhedral distance (pygeodesic's
   MMP), for ours refined (``HeatGeodesics(mesh, refine=True)``), ours
   unrefined and potpourri3d's ``MeshHeatMethodDistanceSolver(V, F)`` (its
   defaults, ``use_robust=True``), and ours with the angle bound only
   (``max_circumradius=None``, its insertions in brackets), on coarse meshes whose smallest angle is
   under 5 degrees (hulls of random sphere points, a 40 x 3 grid, a torus
   of 60 x 5, a UV sphere of 64 x 6) and on bunnyhead (2.9 degrees).

Run from the repository root::

    python3 benchmarks/bench_refine.py                  # both parts (a few minutes)
    python3 benchmarks/bench_refine.py --no-accuracy --rounds 9
"""

from __future__ import annotations

import argparse
import gc
import statistics
import time
import warnings
from pathlib import Path

import numpy as np

import halfedge as he
from halfedge import operators as ops
from halfedge import shapes
from halfedge.intrinsic import refine_delaunay
from halfedge.solvers import HeatGeodesics

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"


# ------------------------------------------------------------------ meshes
def hull_sphere(n: int, seed: int = 0) -> he.SurfaceMesh:
    """Convex hull of ``n`` random points on the unit sphere (closed; slivers of well under a degree)."""
    from scipy.spatial import ConvexHull
    rng = np.random.default_rng(seed)
    P = rng.normal(size=(n, 3))
    P /= np.linalg.norm(P, axis=1, keepdims=True)
    F = ConvexHull(P).simplices.copy()
    N = np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]])
    inward = (N * P[F].mean(axis=1)).sum(axis=1) < 0
    F[inward] = F[inward][:, ::-1]
    return he.SurfaceMesh(P, F)


def uv_sphere(n_around: int, n_rings: int) -> he.SurfaceMesh:
    """A latitude-longitude sphere with few rings: long thin triangles, fans at the poles."""
    theta = np.linspace(0, np.pi, n_rings + 1)[1:-1]
    phi = np.linspace(0, 2 * np.pi, n_around, endpoint=False)
    ring = np.stack([np.outer(np.sin(theta), np.cos(phi)), np.outer(np.sin(theta), np.sin(phi)),
                     np.repeat(np.cos(theta)[:, None], n_around, axis=1)], axis=-1).reshape(-1, 3)
    P = np.vstack([[0, 0, 1], ring, [0, 0, -1]])
    j = np.arange(n_around)
    faces = [np.stack([np.zeros(n_around, int), 1 + j, 1 + (j + 1) % n_around], axis=1)]
    for i in range(n_rings - 2):
        a, b = 1 + i * n_around + j, 1 + i * n_around + (j + 1) % n_around
        faces += [np.stack([a, a + n_around, b + n_around], axis=1), np.stack([a, b + n_around, b], axis=1)]
    base, south = 1 + (n_rings - 2) * n_around, len(P) - 1
    faces.append(np.stack([np.full(n_around, south), base + (j + 1) % n_around, base + j], axis=1))
    return he.SurfaceMesh(P, np.vstack(faces))


def accuracy_meshes():
    out = {"hull of 60 points": hull_sphere(60, 1), "hull of 200 points": hull_sphere(200),
           "hull of 500 points": hull_sphere(500, 2), "grid 40x3": shapes.grid(40, 3, width=1.0, height=1.0),
           "torus 60x5": shapes.torus(60, 5), "UV sphere 64x6": uv_sphere(64, 6)}
    if (DATA / "bunnyhead.obj").exists():
        out["bunnyhead"] = he.read_mesh(DATA / "bunnyhead.obj")
    return out


# ------------------------------------------------------------------ cost
def cost(name, mesh, rounds, log):
    V, F = np.ascontiguousarray(mesh.positions), np.ascontiguousarray(mesh.fv_indices())

    def plain():
        return HeatGeodesics(he.SurfaceMesh(V, F)).precompute()

    def refined():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return HeatGeodesics(he.SurfaceMesh(V, F), refine=True).precompute()

    def refinement():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            return refine_delaunay(he.SurfaceMesh(V, F), mollify_factor=1e-5)

    plain(), refined()                                     # warm-up: imports, the backend's first call
    times = {"unrefined": [], "refined": [], "refinement": []}
    for _ in range(rounds):
        for key, op in (("unrefined", plain), ("refined", refined), ("refinement", refinement)):
            gc.collect()
            start = time.perf_counter()
            result = op()
            times[key].append(time.perf_counter() - start)
            if key == "refined":
                n_inserted = result.intrinsic.n_insertions
    ratios = [r / u for r, u in zip(times["refined"], times["unrefined"])]
    med = {k: statistics.median(v) for k, v in times.items()}
    log(f"| {name} | {mesh.n_vertices:,} | {n_inserted:,} | {med['unrefined']:.3f} | {med['refined']:.3f} | "
        f"{med['refinement']:.3f} | **{statistics.median(ratios):.2f}** ({min(ratios):.2f}-{max(ratios):.2f}) |")


# ------------------------------------------------------------------ accuracy
def accuracy(log, n_sources=10):
    import potpourri3d as pp3d
    import pygeodesic.geodesic as geodesic
    log("| mesh | V | smallest angle | inserted | potpourri3d | ours unrefined | ours, angle bound only | "
        "ours refined | refined / potpourri3d |")
    log("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
    rng = np.random.default_rng(0)
    for name, mesh in accuracy_meshes().items():
        V, F = np.asarray(mesh.positions), np.asarray(mesh.fv_indices())
        exact = geodesic.PyGeodesicAlgorithmExact(V, F)
        peer = pp3d.MeshHeatMethodDistanceSolver(V, F)
        plain = HeatGeodesics(mesh)
        refined = HeatGeodesics(mesh, refine=True)
        angle_only = HeatGeodesics(mesh, refine=True, max_circumradius=None)
        errors = {"pp": [], "plain": [], "angle": [], "refined": []}
        for s in rng.choice(mesh.n_vertices, n_sources, replace=False):
            d, _ = exact.geodesicDistances(np.array([s]), None)
            for key, field in (("pp", peer.compute_distance(int(s))), ("plain", plain.distance(int(s))),
                               ("angle", angle_only.distance(int(s))), ("refined", refined.distance(int(s)))):
                errors[key].append(np.abs(field - d).mean() / d.max())
        e = {k: float(np.mean(v)) for k, v in errors.items()}
        angle = np.degrees(np.asarray(ops.corner_angles(mesh))).min()
        log(f"| {name} | {mesh.n_vertices:,} | {angle:.2f} | {refined.intrinsic.n_insertions:,} | "
            f"{100 * e['pp']:.3f}% | {100 * e['plain']:.3f}% | {100 * e['angle']:.3f}% "
            f"({angle_only.intrinsic.n_insertions:,}) | {100 * e['refined']:.3f}% | "
            f"**{e['refined'] / e['pp']:.2f}** |")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=7, help="alternated rounds of the cost part (default 7)")
    ap.add_argument("--no-cost", action="store_true")
    ap.add_argument("--no-accuracy", action="store_true")
    ap.add_argument("--hull", type=int, default=50_000, help="points of the sliver hull of the cost part (0: none)")
    args = ap.parse_args(argv)
    log = print
    if not args.no_cost:
        log("| mesh | V | inserted | unrefined precompute (s) | refined precompute (s) | refinement alone (s) | "
            "refined / unrefined (min-max) |")
        log("|---|---:|---:|---:|---:|---:|---:|")
        spot = DATA / "spot.obj"
        mesh = shapes.subdivide(he.read_mesh(spot), 2) if spot.exists() else shapes.icosphere(6)
        cost("spot x2" if spot.exists() else "icosphere(6)", mesh, args.rounds, log)
        if args.hull:
            cost(f"hull of {args.hull:,} points", hull_sphere(args.hull), max(3, args.rounds // 2), log)
    if not args.no_accuracy:
        accuracy(log)


if __name__ == "__main__":
    main()
