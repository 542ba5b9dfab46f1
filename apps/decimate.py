"""``halfedge decimate MESH -o OUT``: quadric error decimation (Garland and Heckbert 1997)."""

from __future__ import annotations

from halfedge import modeling

from .common import DEFAULT_CLOSED, fmt_count, load_mesh
from .modeling_common import add_output_argument, draw_before_after, report_quality, write_result

NAME = "decimate"
HELP = "quadric error decimation to a face count or an error (before/after picture, Hausdorff distance)"
DESCRIPTION = """\
Decimation by edge collapses (halfedge.modeling.decimate): rounds of
independent collapses, cheapest quadric error first, each checked by the
link conditions and for normal flips; boundaries and feature edges are
kept. The result is manifold with the input's genus and boundary loops.

--faces N (default: 10% of the input), --ratio R (a fraction of the input's
faces) or --error E (a distance). Prints the quality numbers and the
Hausdorff distance to the input. Without MESH: a torus.
"""


def add_arguments(p) -> None:
    add_output_argument(p, "decimated")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--faces", type=int, default=None, metavar="N", help="target face count")
    g.add_argument("--ratio", type=float, default=None, metavar="R",
                   help="target face count as a fraction of the input's (default 0.1)")
    p.add_argument("--error", type=float, default=None, metavar="E",
                   help="stop before a collapse costs more than this distance (alone, or with --faces/--ratio)")
    p.add_argument("--metric", choices=modeling.METRICS, default="quadric", help="collapse cost (default quadric)")


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_CLOSED, log)
    target = args.faces
    if target is None and (args.ratio is not None or args.error is None):
        ratio = 0.1 if args.ratio is None else args.ratio
        if not 0 < ratio <= 1:
            raise ValueError(f"--ratio must lie in (0, 1], got {ratio}")
        target = max(int(round(ratio * mesh.n_faces)), modeling.minimum_faces(mesh))
    what = f"{fmt_count(target)} faces" if target is not None else f"error {args.error:g}"
    with log.stage(f"decimating to {what} ({args.metric})", key="decimate"):
        out, _maps = modeling.decimate(mesh, target_faces=target, target_error=args.error, metric=args.metric,
                                       progress=log.verbosity >= 1)
    log.info(f"  {fmt_count(mesh.n_faces)} -> {fmt_count(out.n_faces)} faces")
    report_quality(mesh, out, log)
    write_result(args, name, "decimated", out, log)
    draw_before_after(args, log, up, mesh, out, "input", f"{fmt_count(out.n_faces)} faces", "decimate.png")
    return 0
