"""The ``halfedge`` command: every question of the CGDI practical as a subcommand.

Run ``halfedge --help`` for the list and ``halfedge COMMAND --help`` for the
options. MESH is optional everywhere: without it a generated shape is used.
Pictures are rendered headless to PNG unless ``--show`` opens a window.

Errors reach the user as one line on stderr and exit status 1 (2 for bad
command-line usage); ``-v`` adds the traceback.
"""

from __future__ import annotations

import argparse
import sys
import traceback

import numpy as np

import halfedge as he

from . import (batch, circulate, curvature, decimate, exercise, fill_holes, geodesics, gradient, heat, identities,
               info, laplace, laplacian, parameterize, practical, remesh, repair, smooth, spectrum, subdivide, warmup)
from .common import Log
from .viewer import GL_BACKENDS, RenderError

__all__ = ["main", "build_parser", "COMMANDS"]

#: Subcommand modules in the order of the practical, the neighbouring practicals, exercise mode, modeling,
#: then batch (the per-mesh commands over many files).
COMMANDS = (info, warmup, gradient, identities, laplacian, laplace, heat, geodesics, circulate, practical,
            curvature, smooth, parameterize, spectrum, exercise, subdivide, decimate, remesh, fill_holes, repair,
            batch)


def _size(text: str):
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 1024x768, got {text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"picture size {w}x{h} out of range (16..8192)")
    return (w, h)


def _common_options(render: bool, mesh: bool) -> argparse.ArgumentParser:
    """Options every subcommand shares (a parent parser)."""
    p = argparse.ArgumentParser(add_help=False)
    if mesh:
        p.add_argument("mesh", nargs="?", metavar="MESH", default=None,
                       help="OBJ, OFF or PLY file (default: a generated shape, see the command's help)")
    g = p.add_argument_group("output")
    g.add_argument("-q", "--quiet", action="store_true", help="print nothing but errors")
    g.add_argument("-v", "--verbose", action="count", default=0,
                   help="more details (-vv also shows polyscope's messages); tracebacks on errors")
    if render:
        g.add_argument("--show", action="store_true",
                       help="open the interactive polyscope window (headless PNG when there is no display)")
        g.add_argument("--screenshot", metavar="PATH", default=None,
                       help="write the picture here (PNG; default: COMMAND.png in the current directory)")
        g.add_argument("--no-screenshot", action="store_true", help="compute and print only, no picture")
        g.add_argument("--size", type=_size, default=None, metavar="WxH",
                       help="picture / window size in pixels (default 1024x768; 800x600 for practical)")
        g.add_argument("--up", choices=("x", "y", "z"), default=None,
                       help="up axis of the mesh for the camera (default: y for files, z for generated shapes)")
        g.add_argument("--azimuth", type=float, default=None, metavar="DEG",
                       help="turn the camera around the up axis (degrees; default -55, a view from the left)")
        g.add_argument("--gl", choices=tuple(GL_BACKENDS), default=None,
                       help="OpenGL backend: auto (window if --show and a display, else headless EGL), "
                            "egl, glfw, or mock (no pixels, for tests); default $HALFEDGE_GL or auto")
        g.add_argument("--frames", type=int, default=None, help=argparse.SUPPRESS)
    g.add_argument("--save", metavar="PATH", default=None,
                   help="write the computed fields: .npz (arrays) or .ply (mesh with vertex/face properties)")
    return p


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="halfedge",
        description="pyhalfedge: discrete differential operators and the heat method on half-edge "
                    "meshes, one command per question of the CGDI practical.",
        epilog="Examples: halfedge info ../shared/data/spot.obj; halfedge geodesics; "
               "halfedge geodesics ../shared/data/spot.obj --source 0 --show; "
               "halfedge practical --out report",
    )
    parser.add_argument("--version", action="version", version=f"halfedge (pyhalfedge) {he.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    sub.required = True
    for module in COMMANDS:
        parents = [_common_options(render=getattr(module, "RENDERS", True),
                                   mesh=getattr(module, "TAKES_MESH", True))]
        p = sub.add_parser(module.NAME, parents=parents, help=module.HELP, description=module.DESCRIPTION,
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        module.add_arguments(p)
        p.set_defaults(run=module.run)
    return parser


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split()) or type(exc).__name__
    name = type(exc).__name__
    if isinstance(exc, (he.MeshError, RenderError, np.linalg.LinAlgError)) or name.endswith("Error"):
        if not text.startswith(name):
            return f"{name}: {text}"
    return text


def main(argv=None) -> int:
    """Run the ``halfedge`` command with ``argv`` (default ``sys.argv[1:]``); returns the exit status."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version or a usage error (argparse printed it)
        return int(exc.code or 0)
    verbosity = 0 if args.quiet else 1 + args.verbose
    log = Log(verbosity)
    if hasattr(args, "gl") and args.gl is None:
        import os
        args.gl = os.environ.get("HALFEDGE_GL", "auto")
        if args.gl not in GL_BACKENDS:
            print(f"halfedge {args.command}: error: HALFEDGE_GL={args.gl!r} is not one of "
                  f"{', '.join(GL_BACKENDS)}", file=sys.stderr)
            return 2
    if hasattr(args, "size") and args.size is None:
        args.size = (800, 600) if args.command == "practical" else (1024, 768)
    try:
        return int(args.run(args, log) or 0)
    except KeyboardInterrupt:
        print(f"halfedge {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:  # output piped into e.g. `head`, which closed early: not an error
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except (he.MeshError, OSError, ValueError, ArithmeticError, RuntimeError, ImportError,
            np.linalg.LinAlgError, MemoryError) as exc:
        if args.verbose:
            traceback.print_exc()
        print(f"halfedge {args.command}: error: {_one_line(exc)}", file=sys.stderr)
        return 1


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
