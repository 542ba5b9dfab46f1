"""``halfedge heat MESH``: questions 8-9, the heat u, its gradient, X = -grad u / |grad u| and div X."""

from __future__ import annotations

import numpy as np

from halfedge import operators as ops

from .common import (DEFAULT_CLOSED, add_heat_arguments, camera_vertices, load_mesh, make_solver, save_fields,
                     source_positions)
from .viewer import Viewer

NAME = "heat"
HELP = "Q8-9: heat u from the sources, grad u, X = -grad u/|grad u| and div X"
DESCRIPTION = """\
Questions 8 and 9, the first two steps of the heat method
(halfedge.solvers.HeatGeodesics): one backward Euler step of the heat
equation  (M + t L) u = delta_sources  with  t = t_coef * h^2  (h the mean
edge length; the practical's M U0 differs by the factor M_ss, which does
not change the direction of grad u), then the per-face gradient grad u,
the unit field  X = -grad u / |grad u|  and its divergence div X
(positive at the sources, negative where the fronts meet).

Picture (2 x 2): log10 u | grad u, X | div X. Without MESH: a torus.
"""


def add_arguments(p) -> None:
    add_heat_arguments(p)


def compute(solver, sources) -> dict:
    mesh = solver.mesh
    u = solver.heat(sources)
    grad = ops.gradient(mesh, u) if mesh.is_triangle_mesh() else ops.polygon_gradient(mesh, u)
    X = solver.normalized_gradient(sources)
    div = solver.divergence_of_x(sources)
    return {"u": u, "grad": grad, "X": X, "div": div}


def report(r: dict, sources, log) -> list:
    u, div = r["u"], r["div"]
    rows = [
        ("u min / max", f"{u.min():.3g} / {u.max():.3g} (max at vertex {int(u.argmax())})"),
        ("|grad u| min / max", f"{np.linalg.norm(r['grad'], axis=1).min():.3g} / "
                               f"{np.linalg.norm(r['grad'], axis=1).max():.3g}"),
        ("|X| (unit where grad u is not 0)", f"{np.linalg.norm(r['X'], axis=1).min():.3g} .. "
                                            f"{np.linalg.norm(r['X'], axis=1).max():.3g}"),
        ("div X at the source(s)", ", ".join(f"{div[s]:+.3g}" for s in sources[:5] if isinstance(s, int)) or "-"),
        ("div X min (where fronts meet)", f"{div.min():+.3g} at vertex {int(div.argmin())}"),
        ("sum of div X", f"{div.sum():.2e}"),
    ]
    for label, value in rows:
        log.info(f"  {label}: {value}")
    return rows


def draw(viewer, mesh, r: dict, sources, smooth: bool = True) -> None:
    """2 x 2 panels: log10 u | grad u, X | div X (u decays exponentially: a log scale shows it)."""
    viewer.layout(mesh, 4, cols=2, azimuth=viewer.azimuth_facing(mesh, camera_vertices(mesh, sources)))
    logu = np.log10(np.maximum(r["u"], np.finfo(float).tiny))
    a = viewer.surface("u", mesh, panel=0, smooth=smooth)
    a.add_scalar_quantity("log10 u (heat)", logu, enabled=True, cmap="magma")
    a.add_scalar_quantity("u (heat)", r["u"], enabled=False, cmap="magma")
    b = viewer.surface("grad u", mesh, panel=1, smooth=smooth)
    b.add_scalar_quantity("log10 u (heat)", logu, enabled=True, cmap="magma")
    b.add_vector_quantity("grad u", r["grad"], defined_on="faces", enabled=True, color=(0.3, 0.8, 1.0),
                          length=0.03, radius=0.002)
    c = viewer.surface("X", mesh, panel=2, smooth=smooth)
    c.add_vector_quantity("X = -grad u / |grad u|", r["X"], defined_on="faces", enabled=True,
                          color=(0.1, 0.25, 0.75), length=0.008, radius=0.0012)
    d = viewer.surface("div X", mesh, panel=3, smooth=smooth)
    m = float(np.percentile(np.abs(r["div"]), 99)) or 1.0
    d.add_scalar_quantity("div X", r["div"], enabled=True, cmap="coolwarm", vminmax=(-m, m))
    for panel in range(4):
        viewer.points(f"sources {panel}", source_positions(mesh, sources), panel=panel, radius=0.006)
    viewer.frame()


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_CLOSED, log)
    solver = make_solver(mesh, args, log)
    with log.stage(f"heat, gradient, X and div X from source(s) {' '.join(map(str, args.source))}"):
        r = compute(solver, list(args.source) if len(args.source) > 1 else args.source[0])
    report(r, args.source, log)
    if args.save:
        save_fields(args.save, mesh, log, vertex={"u": r["u"], "div_X": r["div"]},
                    face={"grad_u": r["grad"], "X": r["X"]})
    if not args.no_screenshot or args.show:
        viewer = Viewer.from_args(args, log, up)
        draw(viewer, mesh, r, args.source, smooth=True)
        viewer.finish(args, "heat.png")
    return 0
