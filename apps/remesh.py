"""``halfedge remesh MESH -o OUT``: isotropic remeshing (Botsch and Kobbelt 2004)."""

from __future__ import annotations

from halfedge import modeling

from .common import DEFAULT_CLOSED, fmt_count, load_mesh
from .modeling_common import add_output_argument, draw_before_after, report_quality, write_result

NAME = "remesh"
HELP = "isotropic remeshing to a target edge length (before/after picture, edge and angle quality)"
DESCRIPTION = """\
Isotropic remeshing (halfedge.modeling.remesh): split long edges, collapse
short ones, flip towards valence 6, tangential relaxation and projection
onto the input, --iterations times; boundaries and feature edges kept.

--length L (default: the input's mean edge length) or --scale S (S times the
mean edge length). Prints the share of edges within [0.8, 1.33] L, the
smallest angle and the Hausdorff distance to the input. Without MESH: a
torus.
"""


def add_arguments(p) -> None:
    add_output_argument(p, "remeshed")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--length", type=float, default=None, metavar="L", help="target edge length")
    g.add_argument("--scale", type=float, default=None, metavar="S",
                   help="target edge length as a multiple of the input's mean edge length (default 1)")
    p.add_argument("--iterations", type=int, default=5, metavar="N", help="iterations (default 5)")


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_CLOSED, log)
    length = args.length
    if length is None:
        length = (1.0 if args.scale is None else args.scale) * modeling.mesh_quality(mesh)["edge_length_mean"]
    with log.stage(f"remeshing to edge length {length:.4g}, {args.iterations} iterations", key="remesh"):
        out = modeling.remesh(mesh, target_edge_length=length, iterations=args.iterations,
                              progress=log.verbosity >= 1)
    log.info(f"  {fmt_count(mesh.n_faces)} -> {fmt_count(out.n_faces)} faces")
    report_quality(mesh, out, log, target_edge_length=length)
    write_result(args, name, "remeshed", out, log)
    draw_before_after(args, log, up, mesh, out, "input", f"L = {length:.3g}", "remesh.png")
    return 0
