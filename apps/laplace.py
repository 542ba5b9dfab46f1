"""``halfedge laplace MESH``: question 7, the Dirichlet problem Delta u = 0, u = g0 on the boundary."""

from __future__ import annotations

import numpy as np

from halfedge import operators as ops
from halfedge import solvers

from .common import DEFAULT_OPEN, FUNCTIONS, example_function, fmt_count, load_mesh, save_fields
from .viewer import Viewer

NAME = "laplace"
HELP = "Q7: harmonic u with u = g0 on the boundary (g0 and u side by side)"
DESCRIPTION = """\
Question 7: solve Laplace's equation  Delta u = 0  with  u = g0  on the
boundary (halfedge.solvers.solve_laplace: the boundary rows and columns
of L are eliminated and the free block is factored once). g0 is the linear
(default) or sin function of question 1 restricted to the boundary
vertices. u is harmonic: smooth, and between min g0 and max g0 when the
cotan weights are positive.

Picture: g0 on the boundary (left), u with isolines (right), each on
its own colour range (u: its 10th to 90th percentile).
The mesh needs a boundary; without MESH: a flat disk. The practical uses
bunnyhead.obj.
"""


def add_arguments(p) -> None:
    p.add_argument("--function", choices=FUNCTIONS, default="linear",
                   help="g0: this function of question 1 on the boundary vertices (default linear)")
    p.add_argument("--solver", default="auto", help="linear solver backend (default auto)")


def compute(mesh, kind: str = "linear", backend: str = "auto", log=None) -> dict:
    if mesh.is_closed():
        raise ValueError("laplace needs a mesh with boundary: the Dirichlet values g0 live on the boundary "
                         "vertices and this mesh is closed (try bunnyhead.obj, or no MESH for a disk)")
    boundary = mesh.boundary_vertex_mask()
    g = example_function(mesh, kind)
    g0 = g[boundary]
    u = solvers.solve_laplace(mesh, values=g0, backend=backend)
    L = ops.cotan_laplacian(mesh) if mesh.is_triangle_mesh() else ops.polygon_laplacian(mesh)
    free = ~boundary & (np.asarray(mesh.vertex_halfedge) >= 0)
    residual = float(np.abs((L @ u)[free]).max(initial=0.0))
    g0_field = np.where(boundary, g, np.nan)
    return {"u": u, "g0": g0, "g0_field": g0_field, "boundary": boundary, "residual": residual,
            "scale": float(abs(L.diagonal()).max() * np.abs(g0).max())}


def report(r: dict, log) -> list:
    u, g0 = r["u"], r["g0"]
    rows = [
        ("boundary (Dirichlet) vertices", f"{fmt_count(r['boundary'].sum())}"),
        ("g0 min / max", f"{g0.min():.4g} / {g0.max():.4g}"),
        ("u min / max", f"{u.min():.4g} / {u.max():.4g}"),
        ("maximum principle min g0 <= u <= max g0",
         "holds" if (u.min() >= g0.min() - 1e-9 and u.max() <= g0.max() + 1e-9) else
         "violated (negative cotan weights)"),
        ("max |L u| at free vertices", f"{r['residual']:.2e} (relative {r['residual'] / (r['scale'] or 1):.1e})"),
    ]
    for label, value in rows:
        log.info(f"  {label}: {value}")
    return rows


def u_color_range(u) -> tuple:
    """u's own colour range: its 10th to 90th percentile.

    By the maximum principle u's full range is g0's; far from the boundary u
    is nearly constant (the boundary's oscillations decay), so on the full
    range the picture shows one colour. The isolines still cover all of u.
    """
    lo, hi = (float(v) for v in np.percentile(u, [10.0, 90.0]))
    if not hi > lo:
        lo, hi = float(np.min(u)), float(np.max(u))
    return (lo, hi) if hi > lo else (lo - 0.5, lo + 0.5)


def draw(viewer, mesh, r: dict, smooth: bool = True) -> None:
    """g0 on the boundary (left, on g0's range) and u (right, on its own range, with isolines)."""
    viewer.layout(mesh, 2)
    lo, hi = float(r["g0"].min()), float(r["g0"].max())
    left = viewer.surface("g0", mesh, panel=0, smooth=smooth)
    # g0 is only defined on the boundary: the interior stays grey (no value), as in the practical's figure
    g_boundary = np.where(r["boundary"], r["g0_field"], lo)
    left.add_scalar_quantity("g0 (boundary values)", g_boundary, enabled=False, cmap="viridis", vminmax=(lo, hi))
    viewer.loops("g0 on the boundary", mesh, panel=0, radius=0.009, values=np.nan_to_num(r["g0_field"], nan=lo),
                 vminmax=(lo, hi))
    u_lo, u_hi = u_color_range(r["u"])
    right = viewer.surface("u", mesh, panel=1, smooth=smooth)
    right.add_scalar_quantity("u (harmonic)", r["u"], enabled=True, cmap="viridis", vminmax=(u_lo, u_hi),
                              isolines_enabled=True, isoline_style="stripe", isoline_period=(u_hi - u_lo) / 10,
                              isoline_darkness=0.85)
    viewer.loops("boundary of u", mesh, panel=1, radius=0.006, values=r["u"], vminmax=(u_lo, u_hi))
    viewer.frame()


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_OPEN, log)
    with log.stage(f"solving L u = 0 with u = g0 ({args.function}) on {fmt_count(mesh.boundary_vertex_mask().sum())} "
                   f"boundary vertices ({fmt_count(mesh.n_vertices)} x {fmt_count(mesh.n_vertices)} system)"):
        r = compute(mesh, args.function, args.solver)
    report(r, log)
    if args.save:
        save_fields(args.save, mesh, log, vertex={"u": r["u"], "g0": np.nan_to_num(r["g0_field"]),
                                                  "boundary": r["boundary"].astype(float)})
    if not args.no_screenshot or args.show:
        viewer = Viewer.from_args(args, log, up)
        draw(viewer, mesh, r, smooth=True)
        viewer.finish(args, "laplace.png")
    return 0
