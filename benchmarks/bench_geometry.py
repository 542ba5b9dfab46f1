"""Stages of the neighbouring practicals: curvature, smoothing, LSCM and the Laplacian spectrum.

Registered in the harness (``python -m benchmarks``, see :mod:`benchmarks.harness`): every stage runs
ours and each installed peer alternately, round after round, on icospheres (closed: curvature, smoothing,
spectrum) and hemispheres (disks: LSCM), and on spot / bunnyhead. Same work as the peer:

* where the peer takes arrays (libigl, scipy), ours is timed **from (V, F)** (``SurfaceMesh(V, F)``
  included) and **on a built mesh** (a fresh mesh built before the timer, nothing derived cached);
* PyGEL3D works on its own ``Manifold``: "pygel3d" is timed on a Manifold built before the timer (as
  our built mesh), "pygel3d from (V, F)" with ``Manifold.from_triangles(V, F)`` inside the timer; its
  per-vertex curvature functions are called for every vertex (its Python API has no bulk call).

Run this module alone for the geometry stages only::

    python -m benchmarks.bench_geometry --sizes medium --out geometry-report

(``python -m benchmarks --stages curvature_gaussian,...`` is the same.) Goals: at most 1.0x libigl /
PyGEL3D / scipy at 100k faces and above, from (V, F) and on a built mesh.
"""

from __future__ import annotations

import sys

import numpy as np

import halfedge as he
from halfedge import operators as ops
from halfedge import shapes, solvers

from . import harness as H

#: k of the spectrum stage, and the smoothing iterations
EIGEN_K = 16
SMOOTH_ITERATIONS = 10

ANGLE, POINTWISE = ", angle defect", ", pointwise K"
PYGEL, PYGEL_VF = "pygel3d", "pygel3d from (V, F)"

GEOMETRY_STAGES = {
    "curvature_gaussian": (
        "Gaussian curvature", "faces",
        "Two equal-work pairs. **Angle defect** (integrated): ours `angle_defect(m)` against libigl "
        "`gaussian_curvature(V, F)` (which is the angle defect). **Pointwise** (divided by the mixed Voronoi "
        "area): ours `gaussian_curvature(m)` against PyGEL3D's `Manifold.gaussian_curvature(v)` for every "
        "vertex. Ours from (V, F) and on a built mesh; PyGEL3D on a built Manifold and from (V, F)."),
    "curvature_mean": (
        "Mean curvature", "faces",
        "ours: `mean_curvature(m)` (`H n = L X / (2 M)`, Voronoi mass, signed by the area-weighted normal); "
        "libigl: the tutorial's recipe `cotmatrix`, `massmatrix(VORONOI)`, `HN = -M^-1 L V`, "
        "`per_vertex_normals`, `H = |HN| / 2` signed; PyGEL3D: `Manifold.mean_curvature(v)` for every vertex."),
    "curvature_principal": (
        "Principal curvatures and directions", "faces",
        "ours: `principal_curvatures(m)` (per-face shape operators, Rusinkiewicz 2004); libigl: "
        "`principal_curvature(V, F)` (quadric fit, its default radius 5); PyGEL3D: "
        "`Manifold.principal_curvatures(v)` for every vertex (one-ring quadric fit). Same output "
        "(values and directions), different estimators."),
    "smooth_laplacian": (
        f"Laplacian smoothing, {SMOOTH_ITERATIONS} steps", "faces",
        f"ours: `laplacian_smooth(m, {SMOOTH_ITERATIONS}, 0.5, boundary='free')` (uniform weights; a new mesh); "
        f"PyGEL3D: `laplacian_smooth(manifold, 0.5, {SMOOTH_ITERATIONS})` in place on a fresh Manifold "
        "(built outside the timer, or inside for the from-(V, F) column). Equal results (tests/test_smoothing.py)."),
    "smooth_taubin": (
        f"Taubin smoothing, {SMOOTH_ITERATIONS} steps", "faces",
        f"ours: `taubin_smooth(m, {SMOOTH_ITERATIONS}, 0.5, -0.52, boundary='free')`; PyGEL3D: "
        f"`taubin_smooth(manifold, {SMOOTH_ITERATIONS})` (its lam, mu = 0.5, -0.52), as above."),
    "lscm": (
        "LSCM with two pins", "faces",
        "On hemispheres (disks) and bunnyhead. ours: `lscm(m, b, bc)`; libigl: `lscm(V, F, b, bc)`, the same "
        "two boundary vertices pinned at (0, 0) and (1, 0). Equal results (tests/test_parameterization.py)."),
    "eigen": (
        f"Laplacian eigenpairs, k = {EIGEN_K}", "faces",
        f"The {EIGEN_K} smallest eigenpairs of `L phi = lambda M phi` (Voronoi mass). ours: "
        f"`laplacian_eigenpairs(m, {EIGEN_K})` (shift-invert Lanczos on the default factorization backend; it "
        f"asks ARPACK for {EIGEN_K + 8} pairs); libigl + scipy: `cotmatrix`, `massmatrix`, then "
        f"`scipy.sparse.linalg.eigsh(-L, {EIGEN_K}, M, sigma)` with the same shift (SuperLU inside), run like "
        "ours with one OpenBLAS thread so that only the solvers differ."),
}

GEOMETRY = ("curvature_gaussian", "curvature_mean", "curvature_principal", "smooth_laplacian", "smooth_taubin",
            "eigen")
DISK = ("lscm",)


def hemisphere(level: int) -> he.SurfaceMesh:
    """The faces of ``shapes.icosphere(level)`` above the equator: a disk of ``10 * 4^level`` faces."""
    sphere = shapes.icosphere(level)
    fv = sphere.fv_indices()
    keep = fv[sphere.positions[fv].mean(axis=1)[:, 2] > 1e-9]
    used = np.unique(keep)
    new = np.full(sphere.n_vertices, -1)
    new[used] = np.arange(used.size)
    return he.SurfaceMesh(sphere.positions[used], new[keep])


# ------------------------------------------------------------------------------------------ peers
def _pygel_pair(ctx, name, work):
    """PyGEL3D's ``work(manifold)`` on a Manifold built before the timer, and with the build timed."""
    p = ctx.peers
    if "pygel3d" not in p:
        return []
    hmesh = p["pygel3d"]
    V, F = ctx.V, np.ascontiguousarray(ctx.F, dtype=np.int32)
    return [H.Contestant(PYGEL, work, prepare=lambda: hmesh.Manifold.from_triangles(V, F), peer=True,
                         vs=(H.BUILT + name,) if name else (H.BUILT,)),
            H.Contestant(PYGEL_VF, lambda _: work(hmesh.Manifold.from_triangles(V, F)), peer=True,
                         vs=(H.VF + name,) if name else (H.VF,))]


def _every_vertex(method):
    return lambda g: [getattr(g, method)(v) for v in g.vertices()]


def stage_curvature_gaussian(ctx):
    out = H.scoped(ctx, "ours (angle defect)", ops.angle_defect, suffix=ANGLE)
    out += H.scoped(ctx, "ours (pointwise)", ops.gaussian_curvature, suffix=POINTWISE)
    if "igl" in ctx.peers:
        igl, V, F = ctx.peers["igl"], ctx.V, ctx.F
        out.append(H.Contestant("libigl", lambda _: igl.gaussian_curvature(V, F), peer=True,
                                vs=(H.VF + ANGLE, H.BUILT + ANGLE)))
    out += _pygel_pair(ctx, POINTWISE, _every_vertex("gaussian_curvature"))
    return out


def _igl_mean_curvature(igl, V, F):
    """libigl's tutorial 203: the mean curvature from the cotan Laplacian, signed by the normals."""
    L = igl.cotmatrix(V, F)
    M = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)
    HN = -(L @ V) / M.diagonal()[:, None]
    N = igl.per_vertex_normals(V, F)
    return 0.5 * np.linalg.norm(HN, axis=1) * np.sign(np.einsum("ij,ij->i", HN, N))


def stage_curvature_mean(ctx):
    out = H.scoped(ctx, "ours", ops.mean_curvature)
    if "igl" in ctx.peers:
        igl, V, F = ctx.peers["igl"], ctx.V, ctx.F
        out.append(H.Contestant("libigl", lambda _: _igl_mean_curvature(igl, V, F), peer=True))
    out += _pygel_pair(ctx, "", _every_vertex("mean_curvature"))
    return out


def stage_curvature_principal(ctx):
    out = H.scoped(ctx, "ours", ops.principal_curvatures)
    if "igl" in ctx.peers:
        igl, V, F = ctx.peers["igl"], ctx.V, ctx.F
        out.append(H.Contestant("libigl", lambda _: igl.principal_curvature(V, F), peer=True))
    out += _pygel_pair(ctx, "", _every_vertex("principal_curvatures"))
    return out


def stage_smooth_laplacian(ctx):
    out = H.scoped(ctx, "ours", lambda m: solvers.laplacian_smooth(m, SMOOTH_ITERATIONS, 0.5, boundary="free",
                                                                   progress=False))
    if "pygel3d" in ctx.peers:
        hmesh = ctx.peers["pygel3d"]
        out += _pygel_pair(ctx, "", lambda g: hmesh.laplacian_smooth(g, 0.5, SMOOTH_ITERATIONS))
    return out


def stage_smooth_taubin(ctx):
    out = H.scoped(ctx, "ours", lambda m: solvers.taubin_smooth(m, SMOOTH_ITERATIONS, 0.5, -0.52, boundary="free",
                                                                progress=False))
    if "pygel3d" in ctx.peers:
        hmesh = ctx.peers["pygel3d"]
        out += _pygel_pair(ctx, "", lambda g: hmesh.taubin_smooth(g, SMOOTH_ITERATIONS))
    return out


def two_pins(mesh):
    """Two vertices of the first boundary loop, half a loop apart, pinned at (0, 0) and (1, 0)."""
    loop = mesh.boundary_loop_vertices()[0]
    return np.array([loop[0], loop[len(loop) // 2]], dtype=np.int64), np.array([[0.0, 0.0], [1.0, 0.0]])


def stage_lscm(ctx):
    if ctx.mesh.is_closed():
        return []
    b, bc = two_pins(ctx.mesh)
    out = H.scoped(ctx, "ours", lambda m: solvers.lscm(m, b, bc))
    if "igl" in ctx.peers:
        igl, V, F = ctx.peers["igl"], ctx.V, ctx.F
        out.append(H.Contestant("libigl", lambda _: igl.lscm(V, F, b, bc), peer=True))
    return out


def _one_openblas_thread():
    """One OpenBLAS thread (threadpoolctl), as ``laplacian_eigenpairs`` runs ARPACK."""
    import contextlib
    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:
        return contextlib.nullcontext()
    return ThreadpoolController().select(internal_api="openblas").limit(limits=1)


def _scipy_eigenpairs(igl, V, F):
    """libigl's matrices and scipy's shift-invert eigsh (its own SuperLU factorization)."""
    import scipy.sparse.linalg as sla

    from halfedge.solvers import spectra
    L = -igl.cotmatrix(V, F)
    M = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)
    sigma = -spectra.SHIFT * 4 * np.pi / M.diagonal().sum()
    with _one_openblas_thread():                     # the same threading as ours
        return sla.eigsh(L.tocsc(), EIGEN_K, M.tocsc(), sigma=sigma, which="LM")


def stage_eigen(ctx):
    if ctx.mesh.n_vertices <= 3 * EIGEN_K:
        return []
    out = H.scoped(ctx, "ours", lambda m: solvers.laplacian_eigenpairs(m, EIGEN_K, method="shift-invert"))
    if "igl" in ctx.peers:
        igl, V, F = ctx.peers["igl"], ctx.V, ctx.F
        out.append(H.Contestant("libigl + scipy", lambda _: _scipy_eigenpairs(igl, V, F), peer=True))
    return out


GEOMETRY_FUNCS = {
    "curvature_gaussian": stage_curvature_gaussian, "curvature_mean": stage_curvature_mean,
    "curvature_principal": stage_curvature_principal, "smooth_laplacian": stage_smooth_laplacian,
    "smooth_taubin": stage_smooth_taubin, "lscm": stage_lscm, "eigen": stage_eigen,
}


def _big(r):
    return r["n_faces"] >= 100_000


def _goal(key, title, pairs):
    return dict(id=key, title=f"{title}, at 100k faces and above", target=1.0, stages=(key,), pairs=pairs,
                cond=_big, scope="rows with >= 100k faces", report_outside=True)


#: The timing goals of these stages (the report adds them to its own): from (V, F) and on a built mesh.
GEOMETRY_GOALS = [
    _goal("curvature_gaussian", "Gaussian curvature vs libigl (angle defect) and PyGEL3D (pointwise)",
          ((H.VF + ANGLE, "libigl"), (H.BUILT + ANGLE, "libigl"), (H.VF + POINTWISE, PYGEL_VF),
           (H.BUILT + POINTWISE, PYGEL))),
    _goal("curvature_mean", "Mean curvature vs libigl and PyGEL3D",
          ((H.VF, "libigl"), (H.BUILT, "libigl"), (H.VF, PYGEL_VF), (H.BUILT, PYGEL))),
    _goal("curvature_principal", "Principal curvatures vs libigl and PyGEL3D",
          ((H.VF, "libigl"), (H.BUILT, "libigl"), (H.VF, PYGEL_VF), (H.BUILT, PYGEL))),
    _goal("smooth_laplacian", "Laplacian smoothing vs PyGEL3D", ((H.VF, PYGEL_VF), (H.BUILT, PYGEL))),
    _goal("smooth_taubin", "Taubin smoothing vs PyGEL3D", ((H.VF, PYGEL_VF), (H.BUILT, PYGEL))),
    _goal("lscm", "LSCM vs libigl", ((H.VF, "libigl"), (H.BUILT, "libigl"))),
    _goal("eigen", "Laplacian eigenpairs vs libigl's matrices + scipy's eigsh",
          ((H.VF, "libigl + scipy"), (H.BUILT, "libigl + scipy"))),
]


def main(argv=None):
    """``python -m benchmarks`` restricted to these stages."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if not any(a == "--stages" or a.startswith("--stages=") for a in argv):
        argv += ["--stages", ",".join(GEOMETRY_STAGES)]
    return H.main(argv)


if __name__ == "__main__":
    main()
