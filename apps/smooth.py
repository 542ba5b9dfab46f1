"""``halfedge smooth MESH --method ... -o OUT``: Laplacian, Taubin, implicit smoothing and conformal flow."""

from __future__ import annotations

import numpy as np

import halfedge as he
from halfedge import operators as ops
from halfedge import shapes, solvers

from .common import fmt_count, load_mesh, save_fields
from .viewer import Viewer

NAME = "smooth"
HELP = "smooth a mesh (laplacian, taubin, implicit, cmcf) and write it; area and volume change"
DESCRIPTION = """\
Smoothing (halfedge.solvers; every method returns a new mesh):
  laplacian  X <- X - step D^-1 L X, --iterations times (uniform or cotan weights)
  taubin     the same with lam > 0, then mu < -lam (keeps the size)
  implicit   (M + t L) X' = M X  (Desbrun et al. 1999), one factorization
  cmcf       conformalized mean curvature flow (Kazhdan et al. 2012):
             (M_k + t L_0) X_{k+1} = M_k X_k, area and centroid kept
Boundary vertices stay where they are unless --free-boundary. The command
prints the area and volume change and the largest displacement, and
writes the smoothed mesh to -o OUT (.obj, .off or .ply).

Picture: the mesh before (left) and after (right), coloured by how far
each vertex moved. Without MESH: a noisy sphere.
"""

METHODS = ("laplacian", "taubin", "implicit", "cmcf")

#: The default mesh: an icosphere with every vertex moved along its radius by 4% noise.
DEFAULT_NOISY = ("a noisy sphere (shapes.icosphere(4), radii with 4% noise)",
                 lambda: _noisy_sphere(), "z")


def _noisy_sphere():
    sphere = shapes.icosphere(4)
    noise = 1.0 + 0.04 * np.random.default_rng(0).standard_normal((sphere.n_vertices, 1))
    return sphere.with_positions(sphere.positions * noise)


def add_arguments(p) -> None:
    p.add_argument("--method", choices=METHODS, default="taubin", help="smoothing method (default taubin)")
    p.add_argument("-o", "--output", metavar="OUT", default=None,
                   help="write the smoothed mesh here (.obj, .off or .ply)")
    p.add_argument("--iterations", type=int, default=None, metavar="N",
                   help="steps (default: 10 for laplacian and taubin, 1 for implicit, 20 for cmcf)")
    p.add_argument("--step", type=float, default=0.5, help="laplacian: step in (0, 1] (default 0.5)")
    p.add_argument("--lam", type=float, default=0.5, help="taubin: smoothing step lam (default 0.5)")
    p.add_argument("--mu", type=float, default=-0.53, help="taubin: inflating step mu < -lam (default -0.53)")
    p.add_argument("--time", type=float, default=None, metavar="T",
                   help="implicit and cmcf: time step (default: 4 h^2 for implicit, h the mean edge length; "
                        "0.01 x area for cmcf)")
    p.add_argument("--weights", choices=solvers.SMOOTHING_WEIGHTS, default=None,
                   help="laplacian, taubin: uniform (default) or cotan; implicit: cotan (default) or uniform")
    p.add_argument("--free-boundary", action="store_true", help="smooth the boundary vertices too")
    p.add_argument("--solver", default="auto", help="linear solver backend for implicit and cmcf (default auto)")


def default_time(mesh, method: str) -> float:
    if method == "cmcf":
        return 0.01 * solvers.surface_area(mesh)
    h = float(np.linalg.norm(ops.edge_vectors(mesh), axis=1).mean())
    return 4.0 * h * h


def smooth(mesh, args, progress=None):
    """Call the smoother ``args.method`` with the options of the command line; returns (mesh, change, what)."""
    boundary = "free" if args.free_boundary else "fixed"
    method = args.method
    n = args.iterations if args.iterations is not None else {"laplacian": 10, "taubin": 10, "implicit": 1,
                                                                "cmcf": 20}[method]
    common = dict(boundary=boundary, return_change=True, progress=progress)
    if method == "laplacian":
        weights = args.weights or "uniform"
        out = solvers.laplacian_smooth(mesh, n, args.step, weights, **common)
        what = f"{n} Laplacian steps of {args.step:g} ({weights} weights)"
    elif method == "taubin":
        weights = args.weights or "uniform"
        out = solvers.taubin_smooth(mesh, n, args.lam, args.mu, weights, **common)
        what = f"{n} Taubin steps lam = {args.lam:g}, mu = {args.mu:g} ({weights} weights)"
    elif method == "implicit":
        t = args.time if args.time is not None else default_time(mesh, method)
        weights = args.weights or "cotan"
        out = solvers.implicit_smooth(mesh, t, n, weights, backend=args.solver, **common)
        what = f"{n} implicit step(s) (M + t L) X' = M X, t = {t:.3g} ({weights} weights)"
    else:
        t = args.time if args.time is not None else default_time(mesh, method)
        out = solvers.conformal_mean_curvature_flow(mesh, t, n, backend=args.solver, **common)
        what = f"{n} conformalized mean curvature flow step(s), t = {t:.3g}"
    return out[0], out[1], what + f", boundary {boundary}"


def draw(viewer, mesh, smoothed, moved, smooth_shading: bool = True) -> None:
    viewer.layout(mesh, 2)
    before = viewer.surface("before", mesh, panel=0, smooth=smooth_shading)
    top = float(np.percentile(moved, 98)) or 1.0
    before.add_scalar_quantity("displacement", moved, enabled=False, cmap="magma", vminmax=(0.0, top))
    after = viewer.surface("after", smoothed, panel=1, smooth=smooth_shading)
    after.add_scalar_quantity("displacement", moved, enabled=True, cmap="magma", vminmax=(0.0, top))
    viewer.loops("boundary before", mesh, panel=0)
    viewer.loops("boundary after", smoothed, panel=1)
    viewer.label_above(mesh, "before", panel=0)
    viewer.label_above(smoothed, "after", panel=1)
    viewer.frame()


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_NOISY, log)
    with log.stage(f"smoothing ({args.method})"):
        smoothed, change, what = smooth(mesh, args, progress=None if log.verbosity >= 1 else False)
    moved = np.linalg.norm(smoothed.positions - mesh.positions, axis=1)
    log.info(f"  {what}")
    log.info(f"  {change}")
    log.info(f"  largest displacement {moved.max():.4g} (median {np.median(moved):.3g}); "
             f"{fmt_count((moved > 0).sum())} of {fmt_count(mesh.n_vertices)} vertices moved")
    if args.output:
        he.write_mesh(args.output, smoothed)
        log.info(f"wrote {args.output} (the smoothed mesh)")
    else:
        log.detail("no -o OUT given: the smoothed mesh is not written")
    if args.save:
        save_fields(args.save, smoothed, log, vertex={"displacement": moved},
                    extra={"original_positions": mesh.positions})
    if not args.no_screenshot or args.show:
        viewer = Viewer.from_args(args, log, up)
        draw(viewer, mesh, smoothed, moved)
        viewer.finish(args, "smooth.png")
    return 0
