"""``halfedge parameterize MESH --method tutte|lscm|harmonic``: flatten a disk, with a checkerboard."""

from __future__ import annotations

import numpy as np

import halfedge as he
from halfedge import shapes, solvers

from .common import fmt_count, load_mesh, save_fields
from .viewer import Viewer

NAME = "parameterize"
HELP = "flatten a mesh with a boundary (Tutte, LSCM, harmonic): the flat layout beside it, checkerboard, distortion"
DESCRIPTION = """\
Parameterization (halfedge.solvers):
  tutte     the boundary on a circle or a square, every interior vertex a
            weighted average of its neighbours (mean-value weights by
            default: no triangle flips); needs a disk
  harmonic  the same with cotan weights (the discrete harmonic map)
  lscm      least-squares conformal map (Levy et al. 2002), two boundary
            vertices pinned; the boundary is free
Prints the distortion: flipped faces, the conformal distortion s1/s2
(1 = angles kept), the area distortion and the largest angle change.

Picture: the mesh with a checkerboard texture (left) and its flat layout
with the same texture (right): squares stay squares where the map is
conformal. Without MESH: a dome (a disk lifted onto a paraboloid).
"""

METHODS = ("tutte", "lscm", "harmonic")

DEFAULT_DOME = ("a dome (shapes.disk(16) lifted onto z = 0.8 (1 - r^2), one boundary loop)",
                lambda: _dome(), "z")


def _dome():
    disk = shapes.disk(16)
    x = np.array(disk.positions)
    x[:, 2] = 0.8 * (1.0 - x[:, 0] ** 2 - x[:, 1] ** 2)
    return disk.with_positions(x)


#: The world axes of the flat layout, per up axis: (right, up) of the front view (as the viewer's camera).
FLAT_AXES = {"y": ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)), "z": ((1.0, 0.0, 0.0), (0.0, 0.0, 1.0)),
             "x": ((0.0, 1.0, 0.0), (1.0, 0.0, 0.0))}


def add_arguments(p) -> None:
    p.add_argument("--method", choices=METHODS, default="tutte", help="parameterization (default tutte)")
    p.add_argument("--boundary", choices=solvers.BOUNDARY_SHAPES, default="circle",
                   help="tutte, harmonic: the convex polygon of the boundary (default circle)")
    p.add_argument("--weights", choices=solvers.TUTTE_WEIGHTS, default="mean_value",
                   help="tutte: edge weights (default mean_value)")
    p.add_argument("--checker", type=int, default=12, metavar="N",
                   help="checkerboard squares across the layout (default 12)")
    p.add_argument("--solver", default="auto", help="linear solver backend (default auto)")


def compute(mesh, method: str, boundary: str = "circle", weights: str = "mean_value", backend: str = "auto") -> dict:
    if method == "tutte":
        uv = solvers.tutte_embedding(mesh, boundary, weights, backend=backend)
        what = f"Tutte embedding onto a {boundary} ({weights.replace('_', '-')} weights)"
    elif method == "harmonic":
        uv = solvers.harmonic_map(mesh, boundary, backend=backend)
        what = f"harmonic map onto a {boundary} (cotan weights)"
    else:
        uv = solvers.lscm(mesh, backend=backend)
        what = "least-squares conformal map (two boundary vertices pinned)"
    return {"uv": uv, "what": what, "distortion": solvers.parameterization_distortion(mesh, uv)}


def report(r: dict, log) -> list:
    d = r["distortion"]
    ok = np.isfinite(d.conformal) & ~d.flipped
    rows = [("map", r["what"]),
            ("flipped or degenerate faces", f"{fmt_count(d.flipped.sum())} of {fmt_count(d.flipped.size)}")]
    if ok.any():
        q = np.percentile(d.conformal[ok], [50, 95])
        a = np.percentile(d.area[ok], [5, 50, 95])
        rows += [("conformal distortion s1/s2 median / 95% / max",
                  f"{q[0]:.4g} / {q[1]:.4g} / {d.conformal[ok].max():.4g}"),
                 ("area distortion 5% / median / 95%", f"{a[0]:.3g} / {a[1]:.3g} / {a[2]:.3g}"),
                 ("largest angle change", f"{np.degrees(np.nanmax(d.angle)):.3g} degrees")]
    for label, value in rows:
        log.info(f"  {label}: {value}")
    return rows


def flat_mesh(mesh, uv, up: str):
    """The layout as a mesh in the front plane of the camera, as wide as the mesh seen from the front."""
    right, vertical = (np.asarray(a) for a in FLAT_AXES[up])
    x = mesh.positions
    width = float(np.ptp(x @ right)) or float(np.ptp(x)) or 1.0
    scale = width / (float(np.ptp(uv[:, 0])) or 1.0)                     # as wide as the mesh: its panel's width
    p = (uv - 0.5 * (uv.min(axis=0) + uv.max(axis=0))) * scale
    centre = 0.5 * (x.min(axis=0) + x.max(axis=0))
    return he.SurfaceMesh(centre + p[:, :1] * right + p[:, 1:] * vertical, mesh.fv_indices())


def draw(viewer, mesh, r: dict, up: str, checker: int, azimuth=None, smooth: bool = True) -> None:
    uv = r["uv"]
    flat = flat_mesh(mesh, uv, up)
    viewer.layout(mesh, 2, elevation=12.0, azimuth=0.0 if azimuth is None else azimuth)
    size = float(np.ptp(uv, axis=0).max()) / max(int(checker), 1)
    for panel, (name, m) in enumerate((("mesh", mesh), ("flat layout", flat))):
        s = viewer.surface(name, m, panel=panel, smooth=smooth and panel == 0)
        s.add_parameterization_quantity("uv", uv, defined_on="vertices", coords_type="world", enabled=True,
                                        viz_style="checker", checker_size=size,
                                        checker_colors=((0.95, 0.55, 0.15), (0.15, 0.35, 0.75)))
        s.add_scalar_quantity("flipped", r["distortion"].flipped.astype(float), defined_on="faces", enabled=False)
        s.add_scalar_quantity("conformal distortion", np.nan_to_num(r["distortion"].conformal, posinf=10.0),
                              defined_on="faces", enabled=False)
        viewer.loops(f"boundary ({name})", m, panel=panel)
    viewer.frame()


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_DOME, log)
    with log.stage(f"parameterizing ({args.method})"):
        r = compute(mesh, args.method, args.boundary, args.weights, args.solver)
    report(r, log)
    if args.save:
        d = r["distortion"]
        save_fields(args.save, mesh, log, vertex={"uv": r["uv"]},
                    face={"conformal_distortion": np.nan_to_num(d.conformal, posinf=np.finfo(float).max),
                          "area_distortion": d.area, "angle_distortion": d.angle,
                          "flipped": d.flipped.astype(float)})
    if not args.no_screenshot or args.show:
        viewer = Viewer.from_args(args, log, args.up or up)
        draw(viewer, mesh, r, args.up or up, args.checker, azimuth=args.azimuth)
        viewer.finish(args, "parameterize.png")
    return 0
