"""Plumbing shared by the modeling commands (``subdivide``, ``decimate``, ``remesh``, ``fill-holes``).

Each command reads MESH, calls one function of :mod:`halfedge.modeling`,
writes the result to ``-o OUT`` (OBJ, OFF or PLY), prints the quality
numbers of :func:`halfedge.modeling.mesh_quality` for the input and the
result, and renders the two side by side (before left, after right).
"""

from __future__ import annotations

from pathlib import Path

import halfedge as he
from halfedge import modeling

from .common import fmt_count
from .viewer import Viewer

__all__ = ["add_output_argument", "write_result", "report_quality", "draw_before_after"]

#: Surface colour of the result (right panel); the input keeps the viewer's grey.
RESULT_COLOR = (0.62, 0.78, 0.92)


def add_output_argument(p, default_suffix: str) -> None:
    p.add_argument("-o", "--output", metavar="OUT", default=None,
                   help=f"write the result here (.obj, .off or .ply; default: MESH's name + '-{default_suffix}.obj' "
                        "in the current directory)")


def write_result(args, name: str, suffix: str, mesh, log) -> Path:
    path = Path(args.output) if args.output else Path(f"{name}-{suffix}.obj")
    he.write_mesh(path, mesh)
    log.info(f"wrote {path} ({fmt_count(mesh.n_vertices)} vertices, {fmt_count(mesh.n_faces)} faces)")
    return path


_ROWS = (
    ("vertices / edges / faces", lambda q: f"{fmt_count(q['vertices'])} / {fmt_count(q['edges'])} / "
                                           f"{fmt_count(q['faces'])}"),
    ("boundary loops, Euler characteristic, genus", lambda q: f"{q['boundary_loops']}, {q['euler_characteristic']}, "
                                                              f"{q['genus']}"),
    ("closed, valid (manifold, oriented)", lambda q: f"{q['closed']}, {q['valid']}"),
    ("edge length mean (min .. max)", lambda q: f"{q['edge_length_mean']:.4g} ({q['edge_length_min']:.4g} .. "
                                                f"{q['edge_length_max']:.4g})"),
    ("smallest / largest angle", lambda q: f"{q['min_angle_deg']:.1f} / {q['max_angle_deg']:.1f} degrees"),
)


def report_quality(before, after, log, target_edge_length=None, distance: bool = True) -> dict:
    """Print the quality of the input and the result side by side; returns the result's numbers."""
    qb = modeling.mesh_quality(before)
    qa = modeling.mesh_quality(after, reference=before if distance else None, target_edge_length=target_edge_length)
    log.info("quality (input -> result):")
    for label, cell in _ROWS:
        log.info(f"  {label}: {cell(qb)} -> {cell(qa)}")
    if "edges_within_target" in qa:
        log.info(f"  edges within [0.8, 1.33] x {target_edge_length:.4g}: {100 * qa['edges_within_target']:.1f}%")
    if "hausdorff" in qa:
        scale = qb["edge_length_mean"]
        log.info(f"  Hausdorff distance to the input: {qa['hausdorff']:.4g} ({qa['hausdorff'] / scale:.3f} input "
                 f"mean edge lengths; result -> input {qa['hausdorff_to_input']:.4g}, input -> result "
                 f"{qa['hausdorff_from_input']:.4g})")
    return qa


def draw_before_after(args, log, up: str, before, after, title_before: str, title_after: str, png: str,
                      edges: bool = True):
    """The input (left) and the result (right), wireframe on; returns the picture's path (or None)."""
    if args.no_screenshot and not args.show:
        return None
    viewer = Viewer.from_args(args, log, up)
    viewer.layout(before, 2)
    viewer.surface("before", before, panel=0, smooth=False, edges=edges)
    viewer.loops("boundary before", before, panel=0, radius=0.003)
    viewer.surface("after", after, panel=1, smooth=False, edges=edges, color=RESULT_COLOR)
    viewer.loops("boundary after", after, panel=1, radius=0.003)
    viewer.label_above(before, title_before, panel=0)
    viewer.label_above(after, title_after, panel=1)
    viewer.frame()
    return viewer.finish(args, png)
