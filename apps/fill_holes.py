"""``halfedge fill-holes MESH -o OUT``: close boundary loops (Liepa 2003)."""

from __future__ import annotations

from halfedge import modeling

from .common import DEFAULT_OPEN, fmt_count, load_mesh
from .modeling_common import add_output_argument, draw_before_after, report_quality, write_result

NAME = "fill-holes"
HELP = "fill boundary loops: triangulate, refine, fair (before/after picture, closed / genus check)"
DESCRIPTION = """\
Hole filling (halfedge.modeling.fill_holes, Liepa 2003): each boundary loop
is triangulated minimising the largest dihedral angle, then the area; the
patch is refined to the loop's edge length and faired (bi-Laplacian, cotan
weights); the mesh around it does not move.

--max-edges N fills only loops of at most N edges; --no-refine keeps the bare
triangulation; --no-fair skips the fairing. Prints whether the result is
closed, valid and its genus. The practical's bunnyhead.obj has one hole.
Without MESH: a flat disk.
"""


def add_arguments(p) -> None:
    add_output_argument(p, "filled")
    p.add_argument("--max-edges", type=int, default=None, metavar="N",
                   help="fill only boundary loops of at most N edges (default: all)")
    p.add_argument("--no-refine", action="store_true", help="keep the bare triangulation (no new vertices)")
    p.add_argument("--no-fair", action="store_true", help="refine but do not fair the patch")


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_OPEN, log)
    loops = mesh.n_boundary_loops
    with log.stage(f"filling {loops} boundary loop(s)", key="fill"):
        out = modeling.fill_holes(mesh, max_boundary_length=args.max_edges, refine=not args.no_refine,
                                  fair=not args.no_fair)
    log.info(f"  {loops} -> {out.n_boundary_loops} boundary loop(s), {fmt_count(out.n_vertices - mesh.n_vertices)} "
             f"new vertices, {fmt_count(out.n_faces - mesh.n_faces)} new faces")
    report_quality(mesh, out, log, distance=False)
    write_result(args, name, "filled", out, log)
    draw_before_after(args, log, up, mesh, out, "input", "filled", "fill-holes.png")
    return 0
