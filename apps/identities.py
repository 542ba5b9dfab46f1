"""``halfedge identities MESH``: question 5 and the Laplacian sanity checks, as residuals."""

from __future__ import annotations

import numpy as np

from halfedge import operators as ops

from .common import DEFAULT_OPEN, example_function, load_mesh, save_fields

NAME = "identities"
HELP = "Q5: residuals of curl(grad f) = 0, div U = curl(Rot U), L 1 = 0, L x = 0, ..."
DESCRIPTION = """\
Question 5 and the checks of question 6, printed as residuals (max abs
values) with a relative tolerance:

  curl(grad f) = 0          at interior vertices, f = sin example
  div(U) = curl(Rot U)      for a random per-face field U
  -div(grad f) = 2 L f      the divergence of the gradient is the cotan Laplacian
  L 1 = 0, L = L^T          rows and columns sum to zero, symmetric
  L x = 0 inside            for the linear coordinate functions (flat meshes only;
                            on a curved mesh L x is the mean-curvature normal)
  sum(M) = area             the mass matrix holds the vertex areas
  vectorized = circulation  both implementations of L agree (meshes < 50k vertices)

Exit status 1 if a check fails. Without MESH: a flat disk (so every check applies).
On a polygon mesh the same checks run on the polygon operators (de Goes,
Butts and Desbrun 2020): -div(grad f) = 2 L f with L's stabilization 0, and
curl(grad f) = 0 on triangle and quad meshes only.
"""

RENDERS = False


def add_arguments(p) -> None:
    p.add_argument("--seed", type=int, default=0, help="seed of the random field U (default 0)")


def _is_flat(mesh) -> bool:
    """All vertices in one coordinate plane (display/applicability test, not geometry)."""
    x = mesh.positions
    extent = np.ptp(x, axis=0)
    return bool(extent.min() <= 1e-12 * max(extent.max(), 1e-300))


def checks(mesh, seed: int = 0, circulation_limit: int = 50_000) -> list:
    """Rows (name, residual, scale, applies, note) of every identity."""
    rng = np.random.default_rng(seed)
    f = example_function(mesh, "sin")
    interior = ~mesh.boundary_vertex_mask() & (np.asarray(mesh.vertex_halfedge) >= 0)
    triangles = mesh.is_triangle_mesh()
    if triangles:
        laplacian, mass, areas = ops.cotan_laplacian, ops.mass_matrix, ops.face_areas
        gradient, divergence, curl, rotate = ops.gradient, ops.divergence, ops.curl, ops.rotate
        L0 = L = laplacian(mesh)
    else:                                  # the polygon operators (de Goes et al. 2020)
        laplacian, mass, areas = ops.polygon_laplacian, ops.polygon_mass_matrix, ops.polygon_areas
        gradient, divergence = ops.polygon_gradient, ops.polygon_divergence
        curl, rotate = ops.polygon_curl, ops.polygon_rotate
        L, L0 = laplacian(mesh), laplacian(mesh, stabilization=0.0)
    M = mass(mesh)
    g = gradient(mesh, f)
    rows = []

    c = curl(mesh, g)
    exact = triangles or int(np.asarray(mesh.face_sizes()).max()) <= 4
    rows.append(("curl(grad f) = 0 (interior vertices)", np.abs(c[interior]).max(initial=0.0),
                 np.abs(divergence(mesh, g)).max(initial=0.0), exact,
                 "" if exact else "faces of 5 or more vertices: not exact there"))

    U = rng.standard_normal((mesh.n_faces, 3))
    div_u = divergence(mesh, U)
    rows.append(("div(U) = curl(Rot U) (random U)", np.abs(div_u - curl(mesh, rotate(mesh, U))).max(),
                 np.abs(div_u).max(), True, ""))

    two_lf = 2.0 * (L0 @ f)
    rows.append(("-div(grad f) = 2 L f" + ("" if triangles else " (stabilization 0)"),
                 np.abs(-divergence(mesh, g) - two_lf).max(), np.abs(two_lf).max(), True, ""))

    ones = np.ones(mesh.n_vertices)
    diag = np.abs(L.diagonal()).max()
    rows.append(("L 1 = 0 (rows sum to 0)", np.abs(L @ ones).max(), diag, True, ""))
    rows.append(("1^T L = 0 (columns sum to 0)", np.abs(ones @ L).max(), diag, True, ""))
    rows.append(("L = L^T", abs(L - L.T).max() if L.nnz else 0.0, diag, True, ""))

    flat = _is_flat(mesh)
    Lx = L @ mesh.positions
    scale = diag * np.ptp(mesh.positions, axis=0).max()
    rows.append(("L x = 0 at interior vertices (linear x)", np.abs(Lx[interior]).max(initial=0.0), scale, flat,
                 "" if flat else "curved mesh: L x is the mean-curvature normal, not 0"))

    area = areas(mesh).sum()
    rows.append(("sum(M) = surface area", abs(M.diagonal().sum() - area), area, True, ""))

    if mesh.n_vertices <= circulation_limit:
        Lc = laplacian(mesh, method="circulation")
        rows.append(("L vectorized = L circulation", abs(L - Lc).max() if L.nnz else 0.0, diag, True, ""))
    else:
        rows.append(("L vectorized = L circulation", float("nan"), diag, False,
                     f"skipped: more than {circulation_limit:,} vertices"))
    return rows


def passed(row, rtol: float = 1e-9) -> bool | None:
    """True/False for an applicable check, None when it does not apply."""
    name, residual, scale, applies, _ = row
    if not applies:
        return None
    return bool(residual <= rtol * max(scale, 1e-300) + 1e-300)


def print_rows(rows, log) -> bool:
    ok = True
    width = max(len(r[0]) for r in rows)
    log.info(f"  {'identity'.ljust(width)}  residual    relative    result")
    for row in rows:
        name, residual, scale, applies, note = row
        p = passed(row)
        rel = residual / scale if scale else residual
        result = "ok" if p else ("FAIL" if p is False else "n/a")
        ok &= p is not False
        tail = f"  ({note})" if note else ""
        log.info(f"  {name.ljust(width)}  {residual:9.2e}   {rel:9.2e}   {result}{tail}")
    return ok


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_OPEN, log)
    with log.stage("checking the identities"):
        rows = checks(mesh, args.seed)
    ok = print_rows(rows, log)
    log.info("all identities hold (relative tolerance 1e-9)" if ok else "some identities FAIL")
    if args.save:
        save_fields(args.save, mesh, log, extra={
            "names": np.array([r[0] for r in rows]),
            "residuals": np.array([r[1] for r in rows], float)})
    return 0 if ok else 1
