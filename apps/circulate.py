"""``halfedge circulate MESH --vertex V``: see what the circulators do.

A teaching view: the one-ring of a vertex with its outgoing halfedges drawn
as arrows numbered in circulation order (or the halfedges of a face), the
boundary loops highlighted, and the sequence printed.
"""

from __future__ import annotations

import numpy as np

from halfedge import operators as ops

from .common import DEFAULT_SMALL, check_face, check_vertex, load_mesh, save_fields
from .viewer import COLORS, Viewer

NAME = "circulate"
HELP = "draw and print a vertex's outgoing halfedges (or a face's halfedges) in circulation order"
DESCRIPTION = """\
Shows what mesh.outgoing_halfedges(v) does: the one-ring of vertex V with
its outgoing halfedges as (orange) arrows numbered 0, 1, 2, ... in circulation order
(counter-clockwise around the outward normal; for a boundary vertex the fan
starts at the interior halfedge along one boundary edge and ends with the
outgoing boundary halfedge), the boundary loops in red, and prints the
sequence: halfedge id, tip vertex, face (-1 on the boundary), edge.

--face F does the same for mesh.face_halfedges(f).
Without MESH: a small disk (shapes.disk(2), vertex 0 at its centre).
"""


def add_arguments(p) -> None:
    g = p.add_mutually_exclusive_group()
    g.add_argument("--vertex", type=int, default=None, metavar="V", help="vertex to circulate around (default 0)")
    g.add_argument("--face", type=int, default=None, metavar="F", help="circulate around a face instead")


def vertex_sequence(mesh, v: int) -> list:
    """Rows (order, halfedge, tip, face, edge, boundary) of ``outgoing_halfedges(v)``."""
    return [(i, h, mesh.tip(h), mesh.face(h), mesh.edge(h), mesh.is_boundary_halfedge(h))
            for i, h in enumerate(mesh.outgoing_halfedges(v))]


def face_sequence(mesh, f: int) -> list:
    """Rows (order, halfedge, tail, tip, edge, opposite face) of ``face_halfedges(f)``."""
    return [(i, h, mesh.tail(h), mesh.tip(h), mesh.edge(h), mesh.face(mesh.twin(h)))
            for i, h in enumerate(mesh.face_halfedges(f))]


def _print_vertex(mesh, v, rows, log) -> None:
    kind = "boundary vertex" if mesh.is_boundary_vertex(v) else "interior vertex"
    log.info(f"vertex {v} ({kind}, degree {mesh.degree(v)}): outgoing_halfedges({v}), "
             "counter-clockwise around the outward normal")
    log.info("   #  halfedge  tip  face  edge")
    for i, h, tip, face, edge, boundary in rows:
        note = "  (boundary halfedge)" if boundary else ""
        log.info(f"  {i:2d}  {h:8d}  {tip:3d}  {face:4d}  {edge:4d}{note}")
    log.info(f"adjacent_vertices({v}): {list(mesh.adjacent_vertices(v))}")
    log.info(f"adjacent_faces({v}):    {list(mesh.adjacent_faces(v))}")


def _print_face(mesh, f, rows, log) -> None:
    log.info(f"face {f} ({len(rows)} vertices): face_halfedges({f}), counter-clockwise around its normal")
    log.info("   #  halfedge  tail -> tip  edge  face across")
    for i, h, tail, tip, edge, other in rows:
        log.info(f"  {i:2d}  {h:8d}  {tail:4d} -> {tip:<4d} {edge:4d}  {other:4d}")
    log.info(f"face_vertices({f}): {list(mesh.face_vertices(f))}")
    log.info(f"face_faces({f}):    {list(mesh.face_faces(f))}")


def draw_vertex(viewer, mesh, v: int, rows) -> None:
    x = mesh.positions
    viewer.layout(mesh)
    s = viewer.surface("mesh", mesh, smooth=False, edges=True)
    ring = np.zeros(mesh.n_faces)
    ring[list(mesh.adjacent_faces(v))] = 1.0
    s.add_scalar_quantity("one-ring faces", ring, defined_on="faces", enabled=True, cmap="blues",
                          vminmax=(-0.6, 1.6))
    viewer.loops("boundary loops", mesh, radius=0.004)
    tips = np.array([x[r[2]] for r in rows])
    vectors = 0.82 * (tips - x[v])
    viewer.arrows("outgoing halfedges", np.repeat(x[v][None], len(rows), axis=0), vectors,
                  radius=_arrow_radius(mesh, tips - x[v]), color=COLORS["ring"])
    viewer.points("vertex", x[v], radius=1.8 * _arrow_radius(mesh, tips - x[v]))
    for i, (_, h, tip, *_rest) in enumerate(rows):
        viewer.label(x[v] + 0.55 * (x[tip] - x[v]), f"{i}:h{h}")
    viewer.frame(focus=_focus(mesh, np.vstack([x[v][None], tips])), direction=_normal(mesh, [v]))


def draw_face(viewer, mesh, f: int, rows) -> None:
    x = mesh.positions
    viewer.layout(mesh)
    s = viewer.surface("mesh", mesh, smooth=False, edges=True)
    mark = np.zeros(mesh.n_faces)
    mark[f] = 1.0
    neighbours = [g for g in mesh.face_faces(f) if g >= 0]
    mark[neighbours] = 0.4
    s.add_scalar_quantity("face and neighbours", mark, defined_on="faces", enabled=True, cmap="blues",
                          vminmax=(-0.6, 1.6))
    viewer.loops("boundary loops", mesh, radius=0.004)
    corners = np.array([x[r[2]] for r in rows])
    center = corners.mean(axis=0)
    tails = center + 0.8 * (corners - center)
    heads = center + 0.8 * (np.array([x[r[3]] for r in rows]) - center)
    viewer.arrows("face halfedges", tails, 0.9 * (heads - tails), radius=_arrow_radius(mesh, heads - tails),
                  color=COLORS["ring"])
    for i, (_, h, *_rest) in enumerate(rows):
        viewer.label(0.5 * (tails[i] + heads[i]), f"{i}:h{h}")
    viewer.frame(focus=_focus(mesh, corners), direction=_normal(mesh, list(mesh.face_vertices(f))))


def _arrow_radius(mesh, vectors) -> float:
    """Arrow thickness as a fraction of the scene size (polyscope's unit), so that arrows look the
    same on a one-ring of any size: 6 % of the arrows' mean length."""
    scene = float(np.linalg.norm(np.ptp(mesh.positions, axis=0))) or 1.0
    return 0.06 * float(np.linalg.norm(vectors, axis=1).mean()) / scene


def _focus(mesh, points):
    """The points to frame: the drawn elements, grown so that their neighbourhood shows."""
    center = points.mean(axis=0)
    return center + 1.6 * (points - center)


def _normal(mesh, vertices):
    """Camera direction: along the mean normal of the vertices (looking at the outside)."""
    if not mesh.is_triangle_mesh():
        return None
    n = ops.vertex_normals(mesh, degenerate="clamp")[vertices].sum(axis=0)
    return n if np.linalg.norm(n) > 0 else None


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_SMALL, log)
    if args.face is not None:
        f = check_face(mesh, args.face)
        rows = face_sequence(mesh, f)
        _print_face(mesh, f, rows, log)
    else:
        v = check_vertex(mesh, 0 if args.vertex is None else args.vertex, what="vertex")
        if mesh.vertex_halfedge[v] < 0:
            raise ValueError(f"vertex {v} is isolated (in no face): it has no halfedges to circulate")
        rows = vertex_sequence(mesh, v)
        _print_vertex(mesh, v, rows, log)
    if args.save:
        save_fields(args.save, mesh, log, extra={"halfedges_in_order": np.array([r[1] for r in rows])})
    if not args.no_screenshot or args.show:
        viewer = Viewer.from_args(args, log, up)
        if args.face is not None:
            draw_face(viewer, mesh, f, rows)
        else:
            draw_vertex(viewer, mesh, v, rows)
        viewer.finish(args, "circulate.png")
    return 0
