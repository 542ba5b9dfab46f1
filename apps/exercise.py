"""``halfedge exercise new DIR`` / ``halfedge exercise check DIR``: the practical as student exercises.

``new`` writes the student's folder (:func:`halfedge.exercise.new_exercise`);
``check`` runs :func:`halfedge.exercise.check_exercise` and prints one block
per question (or ``--json``), and with ``--draw`` renders each
counterexample to ``DIR/counterexamples/Qn.png`` with the differing element
highlighted. The checking is library code; this module prints and draws.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from .common import fmt_seconds
from .viewer import COLORS, GL_BACKENDS, Viewer

NAME = "exercise"
HELP = "the practical as exercises: `new DIR` writes a student folder, `check DIR` grades it"
DESCRIPTION = """\
Exercise mode.

  halfedge exercise new DIR [--mesh M ...] [--solution]
      writes DIR/practical.py (one function per question, with the
      practical's formula in its docstring and a body that raises
      NotImplementedError), DIR/README.md for the student, and copies the
      meshes given with --mesh to DIR/meshes/.

  halfedge exercise check DIR [--question Q3 ...] [--json] [--seed N] [--examples N] [--draw]
      checks each written function against pyhalfedge's reference on random
      meshes (hypothesis), then on DIR/meshes/ (or generated shapes). A
      failure shows the smallest mesh hypothesis shrinks it to, the first
      differing element, expected and actual values, and a hint for a
      common mistake. Exit status 0 when at least one question is written
      and every written question passes, 1 otherwise.

Teachers: docs/teaching.md.
"""
RENDERS = False
TAKES_MESH = False

_STATUS_WIDTH = 12


def _size(text: str):
    try:
        w, h = (int(x) for x in text.lower().split("x"))
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected WIDTHxHEIGHT such as 1024x768, got {text!r}") from None
    if not (16 <= w <= 8192 and 16 <= h <= 8192):
        raise argparse.ArgumentTypeError(f"picture size {w}x{h} out of range (16..8192)")
    return (w, h)


def _positive_int(text: str) -> int:
    try:
        n = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
    if n < 1:
        raise argparse.ArgumentTypeError(f"must be at least 1, got {n}")
    return n


def _positive_float(text: str) -> float:
    try:
        x = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not x > 0:
        raise argparse.ArgumentTypeError(f"must be positive, got {text}")
    return x


def _verbosity_options(p) -> None:
    # SUPPRESS: given after the action they count, and they never reset the ones given before it
    p.add_argument("-q", "--quiet", action="store_true", default=argparse.SUPPRESS, help="print nothing but errors")
    p.add_argument("-v", "--verbose", action="count", default=argparse.SUPPRESS, help="more details")


def add_arguments(p) -> None:
    """The ``new`` and ``check`` actions and their options, on the ``exercise`` subparser ``p``."""
    from halfedge.exercise import DEFAULT_EXAMPLES, DEFAULT_TIMEOUT

    sub = p.add_subparsers(dest="action", metavar="ACTION")
    sub.required = True
    new = sub.add_parser("new", help="write a student folder: practical.py (skeletons), README.md, meshes/",
                         description="Write DIR/practical.py (the skeleton: one function per question, bodies "
                                     "raising NotImplementedError), DIR/README.md and DIR/meshes/.")
    new.add_argument("directory", metavar="DIR", help="the folder to write (created if needed)")
    new.add_argument("--mesh", action="extend", nargs="+", default=[], metavar="M",
                     help="mesh files (OBJ, OFF, PLY) copied to DIR/meshes/: the checker tests on them too, "
                          "e.g. spot.obj bunnyhead.obj")
    new.add_argument("--solution", action="store_true",
                     help="write the model answer instead of the skeleton (for teachers)")
    new.add_argument("--force", action="store_true", help="overwrite an existing DIR/practical.py")
    _verbosity_options(new)

    check = sub.add_parser("check", help="check DIR/practical.py question by question",
                           description="Check DIR/practical.py against the references: random meshes first "
                                       "(hypothesis shrinks a failure to the smallest mesh), then DIR/meshes/.")
    check.add_argument("directory", metavar="DIR", help="the student's folder")
    check.add_argument("--question", action="extend", nargs="+", default=[], metavar="Q",
                       help="only these questions: Q2 ... Q10 (Q9 is Q10), a number, or a function name")
    check.add_argument("--json", action="store_true",
                       help="print a JSON list with one object per question (for autograders)")
    check.add_argument("--seed", type=int, default=0, help="seed of the random meshes (default 0): the same "
                                                            "seed gives the same counterexamples")
    check.add_argument("--examples", type=_positive_int, default=DEFAULT_EXAMPLES, metavar="N",
                       help=f"random cases per question before shrinking (default {DEFAULT_EXAMPLES})")
    check.add_argument("--timeout", type=_positive_float, default=DEFAULT_TIMEOUT, metavar="S",
                       help=f"seconds per question (default {DEFAULT_TIMEOUT:g}); a function still running "
                            "then is stopped and reported")
    check.add_argument("--draw", action="store_true",
                       help="render each counterexample to DIR/counterexamples/Qn.png, the differing element "
                            "highlighted (headless)")
    check.add_argument("--size", type=_size, default=None, metavar="WxH", help="picture size (default 1024x768)")
    check.add_argument("--gl", choices=tuple(GL_BACKENDS), default=None,
                       help="OpenGL backend for --draw (default $HALFEDGE_GL or auto: headless EGL)")
    _verbosity_options(check)


# ------------------------------------------------------------ new
def run_new(args, log) -> int:
    """``halfedge exercise new DIR``: write the folder (:func:`halfedge.exercise.new_exercise`), list it."""
    from halfedge.exercise import new_exercise

    written = new_exercise(args.directory, args.mesh, solution=args.solution, force=args.force)
    for path in written:
        log.info(f"wrote {path}")
    what = "the model answer" if args.solution else "one function per question, each raising NotImplementedError"
    log.info(f"{written[0]}: {what}")
    log.info(f"next: edit it, then  halfedge exercise check {args.directory}")
    return 0


# ------------------------------------------------------------ check
def _fmt(value, digits=4) -> str:
    if isinstance(value, list):
        return "[" + ", ".join(_fmt(v, digits) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:.{digits}g}"
    return str(value)


def _rows(rows, digits=4, limit=12) -> str:
    shown = ", ".join(_fmt(r, digits) for r in rows[:limit])
    return "[" + shown + (f", ... ({len(rows)} in all)" if len(rows) > limit else "") + "]"


def format_result(result, verbose: bool = False) -> list:
    """The lines of one question's block in the text report."""
    title = f"{result['question']:<4} {result['title']}"
    lines = [f"{title:<52} {result['status']:<{_STATUS_WIDTH}} {fmt_seconds(result.get('seconds', 0.0))}"]
    pad = "     "
    if result["status"] == "not started":
        return lines
    if result.get("message") and result["status"] != "pass":
        lines.append(pad + result["message"])
    ce = result.get("counterexample")
    if ce and ce.get("faces") is not None and ce.get("vertices") is not None:
        label = "around the element:" if ce.get("vertex_ids") is not None else "mesh:"
        lines.append(f"{pad}{label:<10} vertices {_rows(ce['vertices'])}")
        lines.append(f"{pad}{'':<10} faces    {_rows(ce['faces'], limit=20)}")
        if ce.get("vertex_ids") is not None:
            lines.append(f"{pad}{'':<10} (vertex ids in the mesh: {_rows(ce['vertex_ids'], limit=20)})")
    if ce and ce.get("inputs"):
        lines.append(pad + "inputs:    " + "; ".join(f"{k} = {_fmt(v)}" for k, v in ce["inputs"].items()))
    if ce and ce.get("element"):
        lines.append(f"{pad}at {ce['element']['text']}: expected {_fmt(ce['expected'], 6)}, "
                     f"got {_fmt(ce['actual'], 6)}")
    if result.get("traceback"):
        lines += [pad + line for line in result["traceback"]]
    if result.get("internal_traceback") and verbose:
        lines += [pad + line for line in result["internal_traceback"]]
    if result.get("hint"):
        lines.append(pad + "hint: " + result["hint"])
    if result.get("search", {}) and result["search"].get("note"):
        lines.append(pad + "note: " + result["search"]["note"])
    if result.get("output") and (verbose or result["status"] != "pass"):
        text = result["output"].rstrip().splitlines()
        lines.append(pad + f"your code printed ({len(text)} line{'s' if len(text) != 1 else ''}):")
        lines += [pad + "  | " + t for t in text[-10:]]
    if ce and ce.get("reproduce") and verbose:
        lines.append(pad + "to reproduce (python, in DIR):")
        lines += [pad + "    " + t for t in ce["reproduce"].splitlines()]
    if result.get("picture"):
        lines.append(pad + f"picture: {result['picture']}")
    return lines


def summary_line(results) -> str:
    """The report's last line: how many questions pass, fail, are not started.

    >>> summary_line([{"status": "pass"}, {"status": "fail"}, {"status": "not started"}])
    '1 of 3 questions pass, 1 fails, 1 not started'
    """
    counts = {s: sum(r["status"] == s for r in results) for s in ("pass", "fail", "not started")}
    return (f"{counts['pass']} of {len(results)} question{'s' if len(results) != 1 else ''} pass, "
            f"{counts['fail']} fail{'s' if counts['fail'] == 1 else ''}, {counts['not started']} not started")


def run_check(args, log) -> int:
    """``halfedge exercise check DIR``: run :func:`halfedge.exercise.check_exercise`, print, draw; the exit status."""
    import halfedge.exercise as ex

    directory = Path(args.directory)
    ids = [ex.find_question(q) for q in args.question] if args.question else ex.question_ids()
    text = not args.json
    if text:
        log.info(f"checking {directory / 'practical.py'}: seed {args.seed}, {args.examples} random cases "
                 f"per question, {args.timeout:g} s per question")
    bar = _progress(log, len(ids)) if text else None

    def progress(qid, result):
        if bar is not None:
            if result is None:
                bar.set_description(f"checking {qid}")
            else:
                bar.update(1)
        if text and result is not None:
            for line in format_result(result, verbose=log.verbosity >= 2):
                _write(bar, line, log)

    results = ex.check_exercise(directory, ids, seed=args.seed, examples=args.examples, timeout=args.timeout,
                                progress=progress)
    if bar is not None:
        bar.close()
    if args.draw:
        _draw_all(args, log, directory, results, quiet=not text)
    if args.json:
        print(json.dumps(results, indent=2))
    else:
        log.info(summary_line(results))
        hints = [r for r in results if r["status"] == "fail" and r.get("counterexample", {}) and
                 (r["counterexample"] or {}).get("reproduce")]
        if hints and log.verbosity < 2:
            log.info("(-v shows Python lines that rebuild each counterexample; --json gives it in full)")
    return ex.exit_status(results)


def _progress(log, total):
    if log.verbosity < 1:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is in the viz extra
        return None
    return tqdm(total=total, file=log.err, leave=False, dynamic_ncols=True, disable=None, unit="question")


def _write(bar, line, log):
    if log.verbosity < 1:
        return
    if bar is not None and not bar.disable:
        bar.write(line, file=log.out)
    else:
        log.info(line)


# ------------------------------------------------------------ pictures
def _draw_all(args, log, directory, results, quiet=False):
    drawable = [r for r in results if r["status"] == "fail" and r.get("counterexample")
                and r["counterexample"].get("faces")]
    if not drawable:
        return
    folder = directory / "counterexamples"
    for result in drawable:
        viewer = Viewer(log, backend=args.gl, interactive=False, size=args.size, up="z")   # a clean scene
        draw_counterexample(viewer, result)
        path = viewer.screenshot(folder / f"{result['question']}.png")
        result["picture"] = str(path)
        if not quiet:
            log.info(f"wrote {path} ({result['question']}: {result['counterexample'].get('description', '')})")


def draw_counterexample(viewer, result) -> None:
    """Register a result's counterexample: the mesh with its edges, vertex ids, the differing element in red.

    A face is filled red; a vertex gets a red ball; a matrix entry ``(i, j)``
    its edge drawn red (or its vertex, on the diagonal); a per-face vector
    shows the expected (blue) and the actual (red) arrows at the face's
    centre. The boundary loops are dark, the vertices labelled with their
    ids, and a caption gives the element with the expected and actual values.
    """
    import halfedge as he
    from halfedge import operators as ops

    ce = result["counterexample"]
    x = np.asarray(ce["vertices"], float)
    faces = np.asarray(ce["faces"], np.int64)
    mesh = he.SurfaceMesh(x, faces)
    ids = ce.get("vertex_ids") or list(range(len(x)))
    local = {int(v): k for k, v in enumerate(ids)}
    viewer.layout(mesh)
    surface = viewer.surface("counterexample", mesh, smooth=False, edges=True)
    element = ce.get("element") or {}
    face_colors = np.tile(np.array(COLORS["surface"]), (len(faces), 1))
    focus = [x.mean(axis=0)]
    scene = float(np.linalg.norm(np.ptp(x, axis=0))) or 1.0
    edge_length = float(np.linalg.norm(x[faces[:, 1]] - x[faces[:, 0]], axis=1).mean()) or 1.0
    radius = 0.05 * edge_length / scene
    red = (0.86, 0.12, 0.12)
    vectors = False
    extra = np.empty((0, 3))
    if element.get("kind") == "face":
        f = _local_face(faces, [local.get(v, -1) for v in element["vertices"]])
        if f is not None:
            face_colors[f] = red
            focus = [x[faces[f]].mean(axis=0)]
            if isinstance(ce.get("expected"), list) and len(ce["expected"]) == 3:
                tips = _vector_arrows(viewer, x[faces[f]].mean(axis=0), ce["expected"], ce["actual"],
                                      edge_length, radius)
                vectors = tips is not None
                extra = tips if vectors else extra
    elif element.get("kind") == "vertex" and int(element["index"]) in local:
        v = local[int(element["index"])]
        viewer.points("differing vertex", x[v], radius=1.6 * radius, color=red)
        focus = [x[v]]
    elif element.get("kind") == "entry":
        i, j = (local.get(int(k), -1) for k in element["index"])
        if i >= 0 and j >= 0:
            if i == j:
                viewer.points("differing vertex", x[i], radius=1.6 * radius, color=red)
            else:
                viewer.curve("differing entry", np.stack([x[i], x[j]]), np.array([[0, 1]]), radius=0.8 * radius,
                             color=red)
                viewer.points("entry vertices", np.stack([x[i], x[j]]), radius=1.2 * radius, color=red)
            focus = [x[i], x[j]]
    surface.add_color_quantity("differing element", face_colors, defined_on="faces", enabled=True)
    _boundary_loops(viewer, mesh, 0.3 * radius)
    if len(x) <= 60:
        for k, v in enumerate(ids):
            viewer.label(x[k], str(v))
    title = f"{result['question']} {ce.get('function', '')}: {element.get('text', result.get('message', ''))}"
    if element:
        title += f": expected {_fmt(ce.get('expected'))}, got {_fmt(ce.get('actual'))}"
    normals = ops.face_normals(mesh, degenerate="clamp")
    direction = normals.sum(axis=0)
    if np.linalg.norm(direction) < 1e-9 * len(faces):                  # closed: look at the element
        direction = np.asarray(focus).mean(axis=0) - x.mean(axis=0)
    if np.linalg.norm(direction) == 0:
        direction = np.array([0.3, -1.0, 0.6])
    direction = direction / np.linalg.norm(direction)
    if vectors:                # arrows along the normal: look from 55 degrees off it, so that they show
        side = np.cross(direction, [1.0, 0.0, 0.0] if abs(direction[0]) < 0.9 else [0.0, 1.0, 0.0])
        direction = direction + 1.4 * side / np.linalg.norm(side)
    centre = x.mean(axis=0)
    fit = np.vstack([x, extra])
    fit = centre + 1.35 * (fit - centre)               # room for the balls, labels and arrow heads
    up = _picture_up(direction)
    caption = centre + (float(((fit - centre) @ up).max()) + 0.05 * float(np.ptp(fit @ up))) * up
    viewer.label(caption, title[:110])
    viewer.frame(direction=direction, focus=np.vstack([fit, caption]))


def _picture_up(direction):
    """The picture's up direction for a camera looking from ``direction`` (world up +z, as Viewer does)."""
    view = np.asarray(direction, float) / np.linalg.norm(direction)
    up = np.array([0.0, 0.0, 1.0])
    if abs(view @ up) > 0.999:
        view = view + 0.05 * np.array([1.0, 0.0, 0.0])
        view /= np.linalg.norm(view)
    right = np.cross(up, view)
    right /= np.linalg.norm(right)
    return np.cross(view, right)


def _boundary_loops(viewer, mesh, radius):
    """The boundary loops as thin dark curves (red is the differing element's colour)."""
    loops = mesh.boundary_loop_vertices()
    if not loops:
        return
    nodes = np.vstack([mesh.positions[loop] for loop in loops])
    starts = np.cumsum([0] + [len(loop) for loop in loops])
    edges = np.vstack([np.stack([np.arange(a, b), np.roll(np.arange(a, b), -1)], axis=1)
                       for a, b in zip(starts[:-1], starts[1:])])
    viewer.curve("boundary", nodes, edges, radius=radius, color=(0.25, 0.25, 0.3))


def _local_face(faces, corners):
    target = set(corners)
    for f, row in enumerate(faces.tolist()):
        if set(row) == target:
            return f
    return None


def _vector_arrows(viewer, centre, expected, actual, edge_length, radius):
    e, a = np.asarray(expected, float), np.asarray(actual, float)
    if not (np.isfinite(e).all() and np.isfinite(a).all()):
        return None
    longest = max(np.linalg.norm(e), np.linalg.norm(a)) or 1.0
    scale = 0.8 * edge_length / longest
    viewer.arrows("expected", centre[None], (scale * e)[None], color=(0.15, 0.35, 0.85), radius=0.6 * radius)
    viewer.arrows("actual", centre[None], (scale * a)[None], color=(0.86, 0.12, 0.12), radius=0.6 * radius)
    return np.stack([centre + scale * e, centre + scale * a])


def run(args, log) -> int:
    """Entry point of ``halfedge exercise`` (the ``new`` or ``check`` action)."""
    return run_new(args, log) if args.action == "new" else run_check(args, log)
