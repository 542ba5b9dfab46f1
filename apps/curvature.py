"""``halfedge curvature MESH``: Gaussian, mean and principal curvatures, and Gauss-Bonnet."""

from __future__ import annotations

import numpy as np

from halfedge import operators as ops

from .common import DEFAULT_CLOSED, fmt_count, load_mesh, save_fields
from .viewer import Viewer

NAME = "curvature"
HELP = "Gaussian, mean or principal curvatures (with directions), and the Gauss-Bonnet check"
DESCRIPTION = """\
Discrete curvature (halfedge.operators.curvature):
  gaussian   K = (2 pi - sum of the angles) / A  (angle defect over the vertex area)
  mean       H = |L X| / (2 A), signed by the vertex normal
  principal  k_max >= k_min and their directions, from per-face shape operators
             (the gradient of the vertex normals, Rusinkiewicz 2004)
All are positive on a sphere with outward normals (1/R^2, 1/R, 1/R). Every
kind prints the Gauss-Bonnet check: the angle defects plus the boundary's
turning angles sum to 2 pi chi, exactly.

Picture: the curvature on a symmetric blue-red range (clipped at the 80th
percentile of |value|, so that both signs show); for principal, k_max and k_min side by side with their
directions as short lines. Without MESH: a torus (K > 0 outside, < 0 inside).
"""

KINDS = ("gaussian", "mean", "principal")


def add_arguments(p) -> None:
    p.add_argument("--kind", choices=KINDS, default="gaussian", help="which curvature (default gaussian)")
    p.add_argument("--area", choices=ops.MASS_KINDS, default="voronoi",
                   help="vertex area of the pointwise curvatures (default voronoi, mixed Voronoi areas)")
    p.add_argument("--normals", choices=ops.NORMAL_WEIGHTINGS, default="max",
                   help="vertex normals differentiated by --kind principal (default max: Max 1999)")


def compute(mesh, kind: str, area: str = "voronoi", normals: str = "max") -> dict:
    defect = ops.angle_defect(mesh)
    turning = ops.boundary_geodesic_curvature(mesh)
    chi = mesh.euler_characteristic()
    r = {"kind": kind, "angle_defect": defect, "turning": turning, "chi": chi,
         "gauss_bonnet": float(defect.sum() + turning.sum()), "residual":
         float(abs(defect.sum() + turning.sum() - 2 * np.pi * chi))}
    if kind == "gaussian":
        r["values"] = {"K": ops.gaussian_curvature(mesh, area)}
    elif kind == "mean":
        r["values"] = {"H": ops.mean_curvature(mesh, area)}
    else:
        pc = ops.principal_curvatures(mesh, normals)
        r["values"] = {"k_max": pc.k_max, "k_min": pc.k_min}
        r["directions"] = {"k_max": pc.d_max, "k_min": pc.d_min}
    return r


def stats(r: dict) -> dict:
    """The numbers :func:`report` prints, as scalars (what ``halfedge batch curvature`` stores).

    Parameters
    ----------
    r : dict
        A result of :func:`compute`.

    Returns
    -------
    dict
        ``chi``, ``gauss_bonnet``, ``residual`` and, for each curvature
        ``NAME`` of ``r["values"]`` with finite values, ``NAME_min``,
        ``NAME_p2``, ``NAME_median``, ``NAME_p98``, ``NAME_max``,
        ``NAME_positive`` and ``NAME_negative`` (vertex counts).

    Examples
    --------
    >>> from halfedge import shapes
    >>> s = stats(compute(shapes.icosphere(2), "gaussian"))
    >>> s["chi"], s["residual"] < 1e-9, s["K_negative"]
    (2, True, 0)
    """
    s = {"chi": int(r["chi"]), "gauss_bonnet": float(r["gauss_bonnet"]), "residual": float(r["residual"])}
    for name, v in r["values"].items():
        finite = v[np.isfinite(v)]
        if finite.size:
            lo, med, hi = np.percentile(finite, [2, 50, 98])
            s.update({f"{name}_min": float(finite.min()), f"{name}_p2": float(lo), f"{name}_median": float(med),
                      f"{name}_p98": float(hi), f"{name}_max": float(finite.max()),
                      f"{name}_positive": int((finite > 0).sum()), f"{name}_negative": int((finite < 0).sum())})
    return s


def report(r: dict, log) -> list:
    s = stats(r)
    rows = [("Gauss-Bonnet: sum of angle defects + boundary turning",
             f"{s['gauss_bonnet']:.12g} = 2 pi chi with chi = {s['chi']} (residual {s['residual']:.1e})")]
    for name in r["values"]:
        if f"{name}_min" in s:
            rows.append((f"{name} min / 2% / median / 98% / max",
                         " / ".join(f"{s[f'{name}_{k}']:.4g}" for k in ("min", "p2", "median", "p98", "max"))))
            rows.append((f"{name} > 0 / < 0 at", f"{fmt_count(s[f'{name}_positive'])} / "
                                                  f"{fmt_count(s[f'{name}_negative'])} vertices"))
    for label, value in rows:
        log.info(f"  {label}: {value}")
    return rows


def symmetric_range(values) -> tuple:
    """``(-m, m)`` with ``m`` the 80th percentile of ``|values|``: curvature is concentrated (a torus's
    inside is more than twice as curved as its outside), so a wider range would wash one sign out."""
    finite = np.abs(values[np.isfinite(values)])
    m = float(np.percentile(finite, 80)) if finite.size else 1.0
    return (-m, m) if m > 0 else (-1.0, 1.0)


#: At most this many vertices carry a direction line in the principal picture.
MAX_DIRECTIONS = 1500


def direction_sample(mesh) -> np.ndarray:
    """Vertices spread over the mesh (every k-th in a shuffled order) for the direction lines."""
    n = mesh.n_vertices
    if n <= MAX_DIRECTIONS:
        return np.arange(n)
    return np.sort(np.random.default_rng(0).permutation(n)[:MAX_DIRECTIONS])


def draw(viewer, mesh, r: dict, smooth: bool = True) -> None:
    names = list(r["values"])
    viewer.layout(mesh, len(names))
    h = float(np.linalg.norm(ops.edge_vectors(mesh), axis=1).mean())
    shared = symmetric_range(np.concatenate(list(r["values"].values())))
    for panel, name in enumerate(names):
        values = r["values"][name]
        s = viewer.surface(name, mesh, panel=panel, smooth=smooth)
        vmin, vmax = shared if len(names) > 1 else symmetric_range(values)
        s.add_scalar_quantity(name, np.nan_to_num(values), enabled=True, cmap="coolwarm", vminmax=(vmin, vmax))
        if "directions" in r:
            # a line field (both ways) at a sample of the vertices, so that the lines stay apart
            shown = direction_sample(mesh)
            d = np.nan_to_num(r["directions"][name][shown]) * h * 0.45 * np.sqrt(mesh.n_vertices / shown.size)
            for sign, label in ((1.0, "+"), (-1.0, "-")):
                viewer.arrows(f"{name} direction {label}", mesh.positions[shown], sign * d, panel=panel,
                              color=(0.1, 0.1, 0.1), radius=0.0012)
        viewer.label_above(mesh, name, panel=panel)
    viewer.frame()


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_CLOSED, log)
    with log.stage(f"{args.kind} curvature"):
        r = compute(mesh, args.kind, args.area, args.normals)
    report(r, log)
    if args.save:
        vertex = {"angle_defect": r["angle_defect"], "boundary_turning": r["turning"]}
        vertex.update({k: np.nan_to_num(v) for k, v in r["values"].items()})
        for k, d in r.get("directions", {}).items():
            vertex[f"d_{k[2:]}"] = np.nan_to_num(d)
        save_fields(args.save, mesh, log, vertex=vertex)
    if not args.no_screenshot or args.show:
        viewer = Viewer.from_args(args, log, up)
        draw(viewer, mesh, r, smooth=True)
        viewer.finish(args, "curvature.png")
    return 0
