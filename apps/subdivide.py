"""``halfedge subdivide MESH -o OUT``: Loop, Catmull-Clark or sqrt3 subdivision."""

from __future__ import annotations

from halfedge import modeling

from .common import DEFAULT_CLOSED, fmt_count, load_mesh
from .modeling_common import add_output_argument, draw_before_after, report_quality, write_result

NAME = "subdivide"
HELP = "Loop, Catmull-Clark or sqrt3 subdivision (before/after picture, quality numbers)"
DESCRIPTION = """\
Subdivision surfaces (halfedge.modeling): --scheme loop (triangles, 1-to-4,
Warren's weights: equal to igl.loop), catmull-clark (any polygons in, quads
out) or sqrt3 (Kobbelt's, triangles, 1-to-3 with edge flips).
Each level: V' = V + E, F' = 4F for Loop; V' = V + E + F quads for
Catmull-Clark; V' = V + F, F' = 3F for sqrt3 (closed meshes).

Picture: the input (left) and the result (right) with their edges. Without
MESH: a torus.
"""

SCHEMES = {"loop": modeling.loop_subdivide, "catmull-clark": modeling.catmull_clark,
           "sqrt3": modeling.sqrt3_subdivide}


def add_arguments(p) -> None:
    add_output_argument(p, "subdivided")
    p.add_argument("--scheme", choices=tuple(SCHEMES), default="loop", help="subdivision scheme (default loop)")
    p.add_argument("--levels", type=int, default=1, metavar="N", help="levels of subdivision (default 1)")


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_CLOSED, log)
    with log.stage(f"{args.scheme} subdivision, {args.levels} level(s)", key="subdivide"):
        out = SCHEMES[args.scheme](mesh, args.levels)
    log.info(f"  {fmt_count(mesh.n_faces)} -> {fmt_count(out.n_faces)} faces")
    report_quality(mesh, out, log, distance=False)
    write_result(args, name, "subdivided", out, log)
    draw_before_after(args, log, up, mesh, out, "input", f"{args.scheme} x {args.levels}", "subdivide.png")
    return 0
