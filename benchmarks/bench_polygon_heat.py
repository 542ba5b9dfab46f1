"""Heat geodesics on polygon meshes: ours (polygon operators) against potpourri3d's PolygonMeshHeatSolver.

Reference: exact polyhedral distances (pygeodesic, Mitchell-Mount-Papadimitriou)
on the fan triangulation of each polygon mesh (``mesh.triangulated()``: the
same vertices). Error: mean |d - d_exact| over the vertices, relative to the
mean exact distance, averaged over a few source vertices. Time: one solver
built and one distance solved, median of the repeats (ours and
potpourri3d's alternating), factorizations included. potpourri3d starts from
(V, F), so ours does too (``SurfaceMesh(V, F)`` timed, F the (F, d) array
when every face has d corners, the list of lists otherwise); "on a built
mesh" times the same on a fresh mesh built before the timer starts. Each
implementation is imported and has run once before the timed rounds.

    nice -n 15 python -m benchmarks.bench_polygon_heat [--quick]
"""

from __future__ import annotations

import argparse
import time

import numpy as np


def meshes(quick: bool):
    """(name, mesh) pairs of the comparison: quad tori and spheres, Catmull-Clark meshes (the first 2 with ``quick``)."""
    from halfedge import shapes
    from halfedge.modeling import catmull_clark
    yield "quad torus 48x24", shapes.torus(48, 24, quads=True)
    yield "quad sphere 6x16^2", shapes.quad_sphere(16)
    if not quick:
        yield "quad torus 96x48", shapes.torus(96, 48, quads=True)
        yield "quad sphere 6x32^2", shapes.quad_sphere(32)
        yield "Catmull-Clark cube (4 levels)", catmull_clark(shapes.cube(), 4)
        yield "Catmull-Clark pentagon disk (3 levels)", catmull_clark(shapes.polygon_disk(5, height=0.4), 3)


def exact_distances(mesh, source):
    """(V,) exact polyhedral distances from vertex ``source`` on the triangulated mesh (pygeodesic, MMP)."""
    import pygeodesic.geodesic as geodesic
    tri = mesh.triangulated()
    algorithm = geodesic.PyGeodesicAlgorithmExact(np.asarray(tri.positions, dtype=float),
                                                  np.asarray(tri.fv_indices(), dtype=np.int32))
    return algorithm.geodesicDistances(np.array([source], dtype=np.int32))[0]


def _ours(mesh, source, **kwargs):
    from halfedge.solvers import HeatGeodesics
    return HeatGeodesics(mesh, **kwargs).distance(source)


def _potpourri(mesh, source, V, F):
    import potpourri3d as pp3d
    return pp3d.PolygonMeshHeatSolver(V, F).compute_distance(np.array([source], dtype=np.int64))


def run(quick: bool = False, repeats: int = 3, variants=None):
    variants = variants or {"ours": {}}
    rows = []
    for name, mesh in meshes(quick):
        V = np.asarray(mesh.positions, dtype=float)
        F = [list(mesh.face_vertices(f)) for f in range(mesh.n_faces)]
        rng = np.random.default_rng(0)
        sources = rng.choice(mesh.n_vertices, size=3, replace=False).tolist()
        errors = {key: [] for key in list(variants) + ["potpourri3d"]}
        for s in sources:
            exact = exact_distances(mesh, s)
            for key, kwargs in variants.items():
                errors[key].append(np.abs(_ours(mesh, s, **kwargs) - exact).mean() / exact.mean())
            d = _potpourri(mesh, s, V, F)
            errors["potpourri3d"].append(np.abs(d - d[s] - exact).mean() / exact.mean())
        from halfedge import SurfaceMesh
        faces = np.asarray(F) if len(set(map(len, F))) == 1 else F
        times = {"ours": [], "ours on a built mesh": [], "potpourri3d": []}
        for r in range(repeats):
            keys = tuple(times)
            for key in (keys if r % 2 == 0 else keys[::-1]):
                fresh = mesh.with_positions(mesh.positions)       # nothing cached
                start = time.perf_counter()
                if key == "ours":
                    _ours(SurfaceMesh(V, faces), sources[0])
                elif key == "ours on a built mesh":
                    _ours(fresh, sources[0])
                else:
                    _potpourri(fresh, sources[0], V, F)
                times[key].append(time.perf_counter() - start)
        row = {"mesh": name, "V": mesh.n_vertices, "F": mesh.n_faces}
        row.update({f"err {k}": float(np.mean(v)) for k, v in errors.items()})
        row.update({f"time {k}": float(np.median(v)) for k, v in times.items()})
        rows.append(row)
        print(row, flush=True)
    return rows


# ------------------------------------------------------------------ the harness's stage (python -m benchmarks)
#: Stage of ``python -m benchmarks`` (benchmarks/harness.py): title, size axis, what is timed.
POLYGON_STAGES = {
    "polygon_heat": (
        "Heat geodesics on polygon meshes: one solver and one distance", "vertices",
        "ours: `HeatGeodesics(SurfaceMesh(V, F)).distance(s)` (the polygon operators of de Goes, Butts and "
        "Desbrun 2020; on first use QDLDL up to 1,200 vertices, PARDISO above: `FIRST_USE_QDLDL_MAX_N`) "
        "**from (V, F)** and on a built mesh; potpourri3d: "
        "`PolygonMeshHeatSolver(V, F).compute_distance([s])`, F as a list of lists (its faster input: 1.2x "
        "its time with the (F, 4) array here). Quad tori, quad spheres and Catmull-Clark meshes "
        "(`meshes()` of benchmarks/bench_polygon_heat.py, whose script also reports the errors: equal to "
        "potpourri3d's to 1e-13)."),
}


def stage_polygon_heat(ctx):
    """Contestants of the ``polygon_heat`` stage: ours from (V, F) and on a built mesh, potpourri3d."""
    from benchmarks import harness as H
    from halfedge.solvers import HeatGeodesics
    source = ctx.singles[0]
    out = H.scoped(ctx, "ours", lambda mesh: HeatGeodesics(mesh).distance(source))
    if "potpourri3d" in ctx.peers:
        pp3d, V, faces = ctx.peers["potpourri3d"], ctx.V, ctx.F.tolist()
        out.append(H.Contestant("potpourri3d", lambda _: pp3d.PolygonMeshHeatSolver(V, faces).compute_distance(
            np.array([source], dtype=np.int64)), peer=True))
    return out


POLYGON_FUNCS = {"polygon_heat": stage_polygon_heat}

#: The stage's goal (issue 18, Step 13): at most 1.0x potpourri3d from (V, F), on every mesh.
POLYGON_GOALS = [
    dict(id="polygon_heat", title="Heat geodesics on quad and Catmull-Clark meshes (one solver, one distance) "
         "from (V, F) vs potpourri3d's PolygonMeshHeatSolver", target=1.0, stages=("polygon_heat",),
         pairs=(("from (V, F)", "potpourri3d"),), info=(("on a built mesh", (("on a built mesh", "potpourri3d"),)),),
         scope="every mesh measured"),
]


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    rows = run(args.quick, args.repeats)
    print("| mesh | V | mean error ours | mean error potpourri3d | time ours from (V, F) | on a built mesh | "
          "time potpourri3d | ratio | ratio on a built mesh |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: | ---: | ---: |")
    for r in rows:
        ours, built, peer = r["time ours"], r["time ours on a built mesh"], r["time potpourri3d"]
        print(f"| {r['mesh']} | {r['V']:,} | {100 * r['err ours']:.2f}% | {100 * r['err potpourri3d']:.2f}% | "
              f"{1e3 * ours:.1f} ms | {1e3 * built:.1f} ms | {1e3 * peer:.1f} ms | {ours / peer:.2f} | "
              f"{built / peer:.2f} |")


if __name__ == "__main__":
    main()
