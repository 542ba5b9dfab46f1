"""``halfedge info MESH``: what kind of mesh is this? (the first thing to run)."""

from __future__ import annotations

import numpy as np

from halfedge import operators as ops
from halfedge.errors import NonFiniteCoordinatesError
from halfedge.intrinsic import mesh_edge_lengths

from .common import DEFAULT_CLOSED, fmt_count, load_mesh, save_fields
from .viewer import Viewer

NAME = "info"
HELP = "counts, topology and geometry summary of a mesh"
DESCRIPTION = """\
Counts (vertices, edges, faces, halfedges), connected components, boundary
loops, Euler characteristic and genus, closed or not, triangle or polygon
faces, isolated vertices, bounding box, edge lengths, the smallest angle,
degenerate and obtuse triangles.

Without MESH: the default closed shape (a torus). With --show or
--screenshot, also draws the mesh with its boundary loops in red.
"""


def add_arguments(p) -> None:
    pass


def summary(mesh) -> dict:
    """The numbers ``halfedge info`` prints, as a dict (also used by the practical report)."""
    s = {}
    s["vertices"], s["edges"], s["faces"], s["halfedges"] = (
        mesh.n_vertices, mesh.n_edges, mesh.n_faces, mesh.n_halfedges)
    s["components"] = mesh.n_components
    loops = mesh.boundary_loop_vertices()
    s["boundary_loops"] = len(loops)
    s["boundary_loop_sizes"] = [len(loop) for loop in loops]
    s["euler_characteristic"] = mesh.euler_characteristic()
    isolated = mesh.isolated_vertices()
    s["isolated_vertices"] = isolated
    s["genus"] = mesh.genus()
    s["closed"] = mesh.is_closed()
    sizes = mesh.face_sizes()
    values, counts = np.unique(sizes, return_counts=True)
    s["face_sizes"] = dict(zip(values.tolist(), counts.tolist()))
    s["triangles_only"] = mesh.is_triangle_mesh()
    x = mesh.positions
    s["bbox_min"], s["bbox_max"] = x.min(axis=0), x.max(axis=0)
    lengths = mesh_edge_lengths(mesh)
    top = lengths.max() if lengths.size else 0.0
    s["edge_length_mean"], s["edge_length_min"], s["edge_length_max"] = (   # the mean scaled: no overflow near 1e308
        top * (lengths / top).mean() if 0 < top < np.inf else lengths.mean(), lengths.min(), top)
    tri = mesh if s["triangles_only"] else mesh.triangulated()
    angles = ops.corner_angles(tri)
    if not np.isfinite(angles).all():   # an edge vector overflowed: say so rather than skip those faces
        bad = np.flatnonzero(~np.isfinite(angles).all(axis=1))
        raise NonFiniteCoordinatesError(
            f"coordinates out of range: the edge vectors of face {_few(bad)} overflow (largest coordinate "
            f"{np.abs(x).max():.3g}; differences must stay below {np.finfo(float).max:.3g})")
    s["smallest_angle_deg"] = float(np.degrees(np.nanmin(angles))) if angles.size else float("nan")
    s["largest_angle_deg"] = float(np.degrees(np.nanmax(angles))) if angles.size else float("nan")
    s["obtuse_faces"] = int((angles > np.pi / 2 + 1e-12).any(axis=1).sum())
    s["degenerate_faces"] = np.asarray(ops.degenerate_faces(tri))
    s["surface_area"] = float(ops.face_areas(tri).sum())
    return s


def _few(items, limit=8) -> str:
    items = list(map(int, items))
    text = ", ".join(map(str, items[:limit]))
    return text + (f", ... ({len(items)} in all)" if len(items) > limit else "")


def print_summary(s: dict, log) -> None:
    log.info(f"  vertices {fmt_count(s['vertices'])}, edges {fmt_count(s['edges'])}, "
             f"faces {fmt_count(s['faces'])}, halfedges {fmt_count(s['halfedges'])}")
    kinds = ", ".join(f"{fmt_count(n)} {'triangles' if k == 3 else 'quads' if k == 4 else f'{k}-gons'}"
                      for k, n in s["face_sizes"].items())
    log.info(f"  faces: {kinds} ({'triangle mesh' if s['triangles_only'] else 'polygon mesh'})")
    loops = s["boundary_loops"]
    sizes = ", ".join(map(str, s["boundary_loop_sizes"]))
    closed = "closed" if s["closed"] else f"open: {loops} boundary loop(s) of {sizes} vertices"
    log.info(f"  {closed}; {s['components']} connected component(s); Euler characteristic "
             f"{s['euler_characteristic']}; genus {s['genus']}")
    iso = s["isolated_vertices"]
    log.info(f"  isolated vertices: {_few(iso) if len(iso) else 'none'}")
    lo, hi = s["bbox_min"], s["bbox_max"]
    log.info("  bounding box: [" + ", ".join(f"{a:.4g}" for a in lo) + "] .. ["
             + ", ".join(f"{b:.4g}" for b in hi) + "], diagonal " + f"{np.linalg.norm(hi - lo):.4g}")
    log.info(f"  edge length: mean {s['edge_length_mean']:.4g} (min {s['edge_length_min']:.4g}, "
             f"max {s['edge_length_max']:.4g}); surface area {s['surface_area']:.4g}")
    of = "" if s["triangles_only"] else " (of the fan triangulation)"
    log.info(f"  angles{of}: smallest {s['smallest_angle_deg']:.2f} deg, largest {s['largest_angle_deg']:.2f} deg; "
             f"obtuse triangles {fmt_count(s['obtuse_faces'])}")
    deg = s["degenerate_faces"]
    where = "" if s["triangles_only"] else " (triangles of the fan triangulation)"
    log.info(f"  degenerate faces{where}: {_few(deg) if len(deg) else 'none'}")


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_CLOSED, log)
    s = summary(mesh)
    print_summary(s, log)
    if args.save:
        save_fields(args.save, mesh, log, vertex={"boundary": mesh.boundary_vertex_mask().astype(float),
                                                  "degree": mesh.vertex_degrees().astype(float)},
                    extra={"summary_components": np.array(s["components"])})
    if args.show or args.screenshot:
        viewer = Viewer.from_args(args, log, up)
        viewer.layout(mesh)
        surf = viewer.surface("mesh", mesh, edges=mesh.n_faces < 20000, smooth=False)
        if len(s["degenerate_faces"]) and s["triangles_only"]:
            mark = np.zeros(mesh.n_faces)
            mark[s["degenerate_faces"]] = 1.0
            surf.add_scalar_quantity("degenerate faces", mark, defined_on="faces", enabled=True, cmap="reds")
        viewer.loops("boundary loops", mesh, radius=0.003)
        viewer.frame()
        viewer.finish(args, "info.png")
    return 0
