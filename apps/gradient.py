"""``halfedge gradient MESH``: questions 2-4, per-face gradients and their divergence."""

from __future__ import annotations

import numpy as np

from halfedge import operators as ops

from .common import DEFAULT_CLOSED, FUNCTIONS, example_function, load_mesh, save_fields
from .viewer import COLORS, Viewer

NAME = "gradient"
HELP = "Q2-4: face areas and normals, per-face gradient of f, divergence of the gradient"
DESCRIPTION = """\
Questions 2-4: the area and unit normal of every triangle, the per-face
gradient  grad f = sum_i f_i (n x e_jk) / (2 a)  of a vertex function f
(halfedge.operators.gradient), and its divergence at the vertices
div(U)_i = -sum_t u_t . (n_t x e_jk)  (halfedge.operators.divergence),
positive at sources (minima of f) and negative at sinks (maxima).

Picture: f with the gradient arrows (left), div(grad f) (right).
Without MESH: a torus.
"""


def add_arguments(p) -> None:
    p.add_argument("--function", choices=FUNCTIONS, default="sin", help="the function f (default sin)")


def compute(mesh, kind: str) -> dict:
    """Areas, normals, f, grad f and div(grad f)."""
    f = example_function(mesh, kind)
    if mesh.is_triangle_mesh():
        areas, normals = ops.face_areas(mesh), ops.face_normals(mesh)
        grad = ops.gradient(mesh, f)
        div = ops.divergence(mesh, grad)
    else:                                  # the polygon operators (de Goes et al. 2020)
        areas, normals = ops.polygon_areas(mesh), ops.polygon_normals(mesh)
        grad = ops.polygon_gradient(mesh, f)
        div = ops.polygon_divergence(mesh, grad)
    return {"f": f, "areas": areas, "normals": normals, "grad": grad, "div": div}


def report(r: dict, log) -> list:
    """Print the numbers; returns them as (label, value) rows for the practical report."""
    areas, normals, grad, div, f = r["areas"], r["normals"], r["grad"], r["div"], r["f"]
    rows = [
        ("total area", f"{areas.sum():.6g}"),
        ("face area min / max", f"{areas.min():.3g} / {areas.max():.3g}"),
        ("max | |n| - 1 |", f"{np.abs(np.linalg.norm(normals, axis=1) - 1).max():.2e}"),
        ("|grad f| min / max", f"{np.linalg.norm(grad, axis=1).min():.3g} / {np.linalg.norm(grad, axis=1).max():.3g}"),
        ("div(grad f) min / max", f"{div.min():.3g} / {div.max():.3g}"),
        ("sum of div(grad f)", f"{div.sum():.2e}"),
        (f"div(grad f) at the minimum of f (vertex {int(f.argmin())}): a source", f"{div[f.argmin()]:+.3g}"),
        (f"div(grad f) at the maximum of f (vertex {int(f.argmax())}): a sink", f"{div[f.argmax()]:+.3g}"),
    ]
    for label, value in rows:
        log.info(f"  {label}: {value}")
    return rows


def draw(viewer, mesh, r: dict, smooth: bool = True, panels=("grad", "div")) -> None:
    """f with the gradient arrows and/or div(grad f), side by side."""
    viewer.layout(mesh, len(panels))
    if "grad" in panels:
        _draw_gradient(viewer, mesh, r, smooth, panels.index("grad"))
    if "div" in panels:
        d = viewer.surface("div grad f", mesh, panel=panels.index("div"), smooth=smooth)
        m = float(np.percentile(np.abs(r["div"]), 98)) or 1.0
        d.add_scalar_quantity("div(grad f)", r["div"], enabled=True, cmap="coolwarm", vminmax=(-m, m))
    viewer.frame()


def _draw_gradient(viewer, mesh, r, smooth, panel):
    s = viewer.surface("f and grad f", mesh, panel=panel, smooth=smooth)
    s.add_scalar_quantity("f", r["f"], enabled=True, cmap="viridis")
    s.add_vector_quantity("grad f", r["grad"], defined_on="faces", enabled=True,
                          color=(0.35, 0.75, 0.95), length=0.02, radius=0.0018)
    s.add_vector_quantity("normals", r["normals"], defined_on="faces", enabled=False, color=COLORS["vector"])
    s.add_scalar_quantity("face areas", r["areas"], defined_on="faces", enabled=False)


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_CLOSED, log)
    with log.stage(f"areas, normals, gradient and divergence of f = {args.function}"):
        r = compute(mesh, args.function)
    report(r, log)
    if args.save:
        save_fields(args.save, mesh, log, vertex={"f": r["f"], "div_grad_f": r["div"]},
                    face={"area": r["areas"], "normal": r["normals"], "grad_f": r["grad"]})
    if not args.no_screenshot or args.show:
        viewer = Viewer.from_args(args, log, up)
        draw(viewer, mesh, r, smooth=True)
        viewer.finish(args, "gradient.png")
    return 0
