"""``halfedge warmup MESH``: question 1, a scalar function on the vertices."""

from __future__ import annotations

from .common import DEFAULT_CLOSED, FUNCTIONS, example_function, load_mesh, save_fields
from .viewer import Viewer

NAME = "warmup"
HELP = "Q1: a linear or trigonometric function of the vertex positions"
DESCRIPTION = """\
Question 1 of the practical: open a mesh and give every vertex a value
f_i computed from its position, shown as a vertex scalar quantity that
polyscope interpolates linearly on the faces.

  linear: f = x + 2y + 3z        sin: f = sin(4 pi x) cos(3 pi y) + sin(2 pi z)

(on positions centred and scaled to a unit bounding-box diagonal).
--function both draws the two side by side. Without MESH: a torus.
"""


def add_arguments(p) -> None:
    p.add_argument("--function", choices=FUNCTIONS + ("both",), default="linear",
                   help="which function (default linear; 'both' draws linear and sin side by side)")


def draw(viewer, mesh, fields: dict, smooth: bool = True) -> None:
    """One panel per function in ``fields`` ({name: (V,) values})."""
    viewer.layout(mesh, len(fields))
    for i, (name, f) in enumerate(fields.items()):
        s = viewer.surface(f"mesh {name}", mesh, panel=i, smooth=smooth)
        s.add_scalar_quantity(f"f ({name})", f, enabled=True, cmap="viridis")
    viewer.frame()


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_CLOSED, log)
    kinds = FUNCTIONS if args.function == "both" else (args.function,)
    fields = {k: example_function(mesh, k) for k in kinds}
    for k, f in fields.items():
        log.info(f"f = {k}: min {f.min():.4g}, max {f.max():.4g} at vertices "
                 f"{int(f.argmin())} and {int(f.argmax())}")
    if args.save:
        save_fields(args.save, mesh, log, vertex={f"f_{k}": f for k, f in fields.items()})
    if not args.no_screenshot or args.show:
        viewer = Viewer.from_args(args, log, up)
        draw(viewer, mesh, fields, smooth=True)
        viewer.finish(args, "warmup.png")
    return 0
