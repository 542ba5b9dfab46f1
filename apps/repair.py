"""``halfedge repair IN -o OUT``: make a usable mesh from a face soup, and say what changed."""

from __future__ import annotations

from pathlib import Path

import halfedge as he
from halfedge.io import read_repaired

from .common import fmt_count

NAME = "repair"
HELP = "merge duplicate vertices, remove bad faces, split non-manifold edges and vertices, orient"
DESCRIPTION = """\
Reads IN (OBJ, OFF or PLY) without requiring a manifold mesh and runs
halfedge.repair: duplicate vertices are merged (exactly equal, or within
--tolerance), repeated and degenerate faces removed, non-manifold edges
and bowtie vertices split by duplicating vertices, and each component
oriented consistently, flipping the fewest faces. Prints the report, one
line per change with the input's vertex and face ids (-v: every line, else
the first 200), and writes the result to OUT (PLY properties follow).
"""
RENDERS = False
TAKES_MESH = False


def add_arguments(p) -> None:
    p.add_argument("input", metavar="IN", help="OBJ, OFF or PLY file to repair")
    p.add_argument("-o", "--output", metavar="OUT", default=None,
                   help="write the repaired mesh here (.obj, .off or .ply; default: IN's name + "
                        "'-repaired' and IN's suffix, in the current directory)")
    p.add_argument("--tolerance", type=float, default=0.0, metavar="D",
                   help="merge vertices closer than D (default 0: exactly equal positions only)")
    p.add_argument("--remove-unused", action="store_true", help="also remove vertices that no face uses")


def run(args, log) -> int:
    with log.stage(f"reading and repairing {args.input}", key="repair"):
        mesh, report = read_repaired(args.input, merge_tolerance=args.tolerance, remove_unused=args.remove_unused)
    log.info(report.summary())
    shown = report.changes if log.verbosity >= 2 else report.changes[:200]
    for line in shown:
        log.info(f"  {line}")
    if len(shown) < len(report.changes):
        log.info(f"  ... {len(report.changes) - len(shown)} more (-v shows every line)")
    source = Path(args.input)
    path = Path(args.output) if args.output else Path(f"{source.stem}-repaired{source.suffix.lower()}")
    he.write_mesh(path, mesh)
    log.info(f"wrote {path} ({fmt_count(mesh.n_vertices)} vertices, {fmt_count(mesh.n_faces)} faces, "
             f"{mesh.n_boundary_loops} boundary loop(s), {mesh.n_components} component(s))")
    return 0
