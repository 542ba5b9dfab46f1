"""Why heat geodesics on small polygon meshes cannot reach 1.0x potpourri3d: the unavoidable parts, timed alone.

``python -m benchmarks.polygon_heat_bound [--rounds 15]``

potpourri3d's ``PolygonMeshHeatSolver(V, F).compute_distance([s])`` is one
compiled pass: operators, two sparse Cholesky factorizations (Eigen), two
solves. From (V, F) ours must at least build the ``SurfaceMesh`` (the
equal-work rule of docs/benchmarks.md), factor the heat system ``M + t L``
and the Poisson system ``L`` (pinned) and solve each once. This script times
those parts alone on the meshes of ``bench_polygon_heat``, with the matrices
already assembled, for every installed direct backend (PARDISO and QDLDL with one
shared ordering each, :func:`halfedge.solvers.factorize_shared`), alternating with
potpourri3d round by round. Build + the fastest backend's two factorizations
and two solves is a lower bound of any implementation on these backends,
before a single operator is assembled.
"""

from __future__ import annotations

import argparse

import numpy as np


def main(argv=None) -> list:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--rounds", type=int, default=15)
    p.add_argument("--quick", action="store_true", help="the two smallest meshes only")
    args = p.parse_args(argv)
    import potpourri3d as pp3d
    import scipy.sparse as sp

    import halfedge.operators as ops

    from benchmarks.bench_polygon_heat import meshes
    from benchmarks.gaussian_bound import alternated_medians
    from halfedge import SurfaceMesh
    from halfedge.solvers import HeatGeodesics, available_backends, factorize_shared

    backends = [b for b in ("cholespy", "scipy", "pardiso", "qdldl") if b in available_backends()]
    rows = []
    for name, mesh in sorted(meshes(False), key=lambda item: item[1].n_vertices)[:2 if args.quick else None]:
        V = np.asarray(mesh.positions, dtype=float)
        F = [list(mesh.face_vertices(f)) for f in range(mesh.n_faces)]
        faces = np.asarray(F) if len(set(map(len, F))) == 1 else F
        # the two systems as HeatGeodesics makes them: M + t L and L with vertex 0 tied down (one pattern)
        L = sp.csr_matrix(ops.polygon_laplacian(mesh))
        M = sp.csr_matrix(ops.polygon_mass_matrix(mesh))
        pin = np.zeros(mesh.n_vertices)
        pin[0] = L[0, 0]
        systems = [(M + HeatGeodesics(mesh).t * L).tocsr(), (L + sp.diags(pin)).tocsr()]
        b = np.zeros(mesh.n_vertices)
        b[0] = 1.0
        parts = {
            "potpourri3d PolygonMeshHeatSolver + compute_distance":
                lambda: pp3d.PolygonMeshHeatSolver(V, F).compute_distance(np.array([0])),
            "ours: HeatGeodesics(SurfaceMesh(V, F)).distance": lambda: HeatGeodesics(SurfaceMesh(V, faces)).distance(0),
            "SurfaceMesh(V, F) alone": lambda: SurfaceMesh(V, faces),
        }
        for backend in backends:
            # factorize_shared: one analysis for PARDISO and QDLDL (whose second factor is made at its
            # first solve, so the solves are timed with the factorizations), each on its own otherwise
            parts[f"factor and solve both, {backend}"] = lambda backend=backend: [
                fac.solve(b) for fac in factorize_shared(systems, backend, check_symmetric=False,
                                                         check_kernel=False, check_definite=False)]
        medians = alternated_medians(parts, args.rounds)
        factor_keys = [k for k in medians if k.startswith("factor and solve")]
        best = min(factor_keys, key=medians.get)
        peer = medians["potpourri3d PolygonMeshHeatSolver + compute_distance"]
        bound = medians["SurfaceMesh(V, F) alone"] + medians[best]
        print(f"\n{name}: {mesh.n_vertices:,} vertices, {mesh.n_faces:,} faces; medians of {args.rounds} rounds")
        for key, seconds in medians.items():
            print(f"  {key:55s} {seconds * 1e3:7.2f} ms  {seconds / peer:5.2f}x potpourri3d")
        print(f"  lower bound (build + {best.split(', ', 1)[1]}): {bound * 1e3:.2f} ms = {bound / peer:.2f}x potpourri3d")
        rows.append({"mesh": name, "V": mesh.n_vertices, "medians": medians, "bound": bound / peer})
    return rows


if __name__ == "__main__":
    main()
