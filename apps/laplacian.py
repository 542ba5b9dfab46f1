"""``halfedge laplacian MESH``: question 6, the cotan Laplace-Beltrami operator."""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from halfedge import operators as ops

from .common import DEFAULT_CLOSED, FUNCTIONS, example_function, load_mesh, save_fields
from .viewer import Viewer

NAME = "laplacian"
HELP = "Q6: the cotan Laplacian L, the mass matrix M and Delta f = M^-1 L f"
DESCRIPTION = """\
Question 6: assemble the weak cotan Laplacian L (sparse, symmetric
positive semi-definite, rows and columns summing to zero) and the
barycentric mass matrix M (halfedge.operators.cotan_laplacian,
mass_matrix), and apply Delta_cotan = M^-1 L to the functions of question 1
(halfedge.operators.laplace_beltrami). Sign: M^-1 L approximates minus
the analyst's Laplacian (the practical's Delta f := -div grad f).

Picture: f (top) and Delta f (bottom), for the linear and the sin
function. Without MESH: a torus.
"""


def add_arguments(p) -> None:
    p.add_argument("--mass", choices=ops.MASS_KINDS, default="barycentric",
                   help="vertex areas of M (default barycentric, the practical's)")


def compute(mesh, mass: str = "barycentric") -> dict:
    fs = {k: example_function(mesh, k) for k in FUNCTIONS}
    if mesh.is_triangle_mesh():
        L = ops.cotan_laplacian(mesh)
        M = ops.mass_matrix(mesh, kind=mass)
        lap = {k: ops.laplace_beltrami(mesh, f, kind=mass) for k, f in fs.items()}
    else:                                  # the polygon operators (de Goes et al. 2020) and the lumped mass
        ops.polygon.check_polygon_mass(mass, "laplacian")
        L, M = ops.polygon_laplacian(mesh), ops.polygon_mass_matrix(mesh)
        area = M.diagonal()
        lap = {k: np.where(area > 0, L @ f / np.where(area > 0, area, 1.0), 0.0) for k, f in fs.items()}
    return {"L": L, "M": M, "f": fs, "lap": lap}


def report(mesh, r: dict, log) -> list:
    L, M = r["L"], r["M"]
    interior = ~mesh.boundary_vertex_mask() & (np.asarray(mesh.vertex_halfedge) >= 0)
    ones = np.ones(mesh.n_vertices)
    off = (L - sp.diags(L.diagonal())).tocsr()
    rows = [
        ("L size, nonzeros", f"{L.shape[0]:,} x {L.shape[1]:,}, {L.nnz:,} ({L.nnz / max(L.shape[0], 1):.1f} per row)"),
        ("max |L 1| (row sums)", f"{np.abs(L @ ones).max():.2e}"),
        ("max |1^T L| (column sums)", f"{np.abs(ones @ L).max():.2e}"),
        ("max |L - L^T|", f"{abs(L - L.T).max() if L.nnz else 0.0:.2e}"),
        ("negative cotan weights (positive off-diagonal entries)", f"{int((off.data > 1e-15).sum()) // 2:,} edges"),
        ("sum(M) (surface area)", f"{M.diagonal().sum():.6g}"),
    ]
    lin = r["lap"]["linear"]
    rows.append(("max |Delta f| inside, f linear", f"{np.abs(lin[interior]).max(initial=0.0):.2e}"
                 " (0 on flat meshes only)"))
    s = r["lap"]["sin"]
    rows.append(("Delta f, f = sin: min / max", f"{s.min():.3g} / {s.max():.3g}"))
    for label, value in rows:
        log.info(f"  {label}: {value}")
    return rows


def _robust_range(values, mask) -> float:
    """Colour range of a Laplacian: the 95th percentile of |values| at interior vertices
    (boundary rows of M^-1 L are large and would wash the picture out)."""
    v = np.abs(values[mask]) if mask.any() else np.abs(values)
    m = float(np.percentile(v, 95)) if v.size else 1.0
    return m if m > 0 else (float(np.abs(values).max()) or 1.0)


def draw(viewer, mesh, r: dict, smooth: bool = True) -> None:
    viewer.layout(mesh, 4, cols=2)
    interior = ~mesh.boundary_vertex_mask()
    for col, k in enumerate(FUNCTIONS):
        s = viewer.surface(f"f {k}", mesh, panel=col, smooth=smooth)
        s.add_scalar_quantity(f"f ({k})", r["f"][k], enabled=True, cmap="viridis")
        d = viewer.surface(f"Delta f {k}", mesh, panel=2 + col, smooth=smooth)
        m = _robust_range(r["lap"][k], interior)
        if k == "linear":
            m = max(m, 1e-6 * (np.ptp(r["f"][k]) or 1.0))  # zero (to rounding) on flat meshes: keep it white
        d.add_scalar_quantity(f"Delta f ({k})", r["lap"][k], enabled=True, cmap="coolwarm", vminmax=(-m, m))
    viewer.frame()


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_CLOSED, log)
    with log.stage(f"assembling L and M ({args.mass}) and applying M^-1 L"):
        r = compute(mesh, args.mass)
    report(mesh, r, log)
    if args.save:
        save_fields(args.save, mesh, log,
                    vertex={**{f"f_{k}": v for k, v in r["f"].items()},
                            **{f"laplacian_{k}": v for k, v in r["lap"].items()},
                            "mass": r["M"].diagonal()})
    if not args.no_screenshot or args.show:
        viewer = Viewer.from_args(args, log, up)
        draw(viewer, mesh, r, smooth=True)
        viewer.finish(args, "laplacian.png")
    return 0
