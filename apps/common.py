"""Plumbing shared by the ``halfedge`` commands: messages, timed stages, progress,
default meshes, the example functions of the practical, the heat-method solver
setup that several commands share, and saving results.

Nothing here is geometry processing: the commands load a mesh, call
:mod:`halfedge.operators` / :mod:`halfedge.solvers`, and use these helpers to
tell the user what happened and to write files.
"""

from __future__ import annotations

import contextlib
import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp

import halfedge as he
from halfedge import operators as ops
from halfedge import shapes, solvers

__all__ = [
    "Log",
    "load_mesh",
    "DEFAULT_CLOSED",
    "DEFAULT_OPEN",
    "DEFAULT_SMALL",
    "example_function",
    "FUNCTIONS",
    "save_fields",
    "add_heat_arguments",
    "make_solver",
    "warm_up_backend",
    "check_vertex",
    "farthest_sources",
    "check_face",
    "fmt_count",
    "fmt_seconds",
]


# --------------------------------------------------------------- messages
def fmt_count(n: int) -> str:
    """``187394`` -> ``'187,394'``."""
    return f"{int(n):,}"


def fmt_seconds(seconds: float) -> str:
    """A duration in the unit that reads best (``'12 ms'``, ``'2.1 s'``)."""
    if seconds < 1e-3:
        return f"{seconds * 1e6:.0f} us"
    if seconds < 1.0:
        return f"{seconds * 1e3:.1f} ms"
    return f"{seconds:.2f} s"


class Log:
    """Messages of one command run.

    ``verbosity`` 0 is ``-q`` (only errors and the final file names are
    silenced too), 1 the default, 2 ``-v`` (details and tracebacks).
    Results go to ``out`` (stdout), progress bars to stderr.
    """

    def __init__(self, verbosity: int = 1, out=None, err=None):
        self.verbosity = verbosity
        self.out = out if out is not None else sys.stdout
        self.err = err if err is not None else sys.stderr
        self.timings: dict[str, float] = {}

    def info(self, message: str = "") -> None:
        """A normal line of output (hidden by ``-q``)."""
        if self.verbosity >= 1:
            print(message, file=self.out, flush=True)

    def detail(self, message: str) -> None:
        """A line shown with ``-v`` only."""
        if self.verbosity >= 2:
            print(message, file=self.out, flush=True)

    def warn(self, message: str) -> None:
        """A warning on stderr (shown unless ``-q``)."""
        if self.verbosity >= 1:
            print(f"halfedge: note: {message}", file=self.err, flush=True)

    @contextlib.contextmanager
    def stage(self, label: str, key: str | None = None):
        """Time a block and print ``label ... 2.1 s`` when it ends.

        The duration is also stored in ``self.timings[key or label]`` so a
        report can quote it.
        """
        start = time.perf_counter()
        yield
        elapsed = time.perf_counter() - start
        self.timings[key or label] = elapsed
        self.info(f"{label} ... {fmt_seconds(elapsed)}")

    def progress(self, iterable, total: int | None = None, desc: str = ""):
        """Iterate with a progress bar on stderr (tqdm if installed, else plain lines)."""
        if self.verbosity < 1:
            yield from iterable
            return
        if total is None:
            try:
                total = len(iterable)
            except TypeError:
                total = None
        try:
            from tqdm import tqdm
        except ImportError:  # pragma: no cover - depends on the environment
            tqdm = None
        if tqdm is not None:
            yield from tqdm(iterable, total=total, desc=desc, file=self.err, leave=False,
                            dynamic_ncols=True, disable=None)
            return
        for i, item in enumerate(iterable):  # pragma: no cover - fallback without tqdm
            print(f"{desc}: {i + 1}/{total if total is not None else '?'}", file=self.err, flush=True)
            yield item


# --------------------------------------------------------------- meshes
#: Generated meshes used when no MESH is given: (description, builder, up axis).
DEFAULT_CLOSED = ("a torus (shapes.torus(96, 48), closed, genus 1)",
                  lambda: shapes.torus(96, 48, 1.0, 0.4), "z")
DEFAULT_OPEN = ("a disk (shapes.disk(20), flat, one boundary loop)",
                lambda: shapes.disk(20), "z")
DEFAULT_SMALL = ("a small disk (shapes.disk(2), one boundary loop)",
                 lambda: shapes.disk(2), "z")


def load_mesh(path, default, log: Log):
    """Read ``path``, or build the ``default`` shape when ``path`` is None.

    Returns ``(mesh, name, up)``: the mesh, a short name for titles and file
    names, and the up axis for the camera ("y" for files, as spot and the
    bunny are modelled, the shape's own axis for generated meshes).
    """
    if path is None:
        description, build, up = default
        with log.stage(f"no MESH given, generating {description}", key="load"):
            mesh = build()
        name = description.split(" (")[0].replace("a ", "").replace(" ", "-")
    else:
        with log.stage(f"reading {path}", key="load"):
            mesh = he.read_mesh(path)
        name = Path(path).stem
        up = "y"
    log.info(f"  {fmt_count(mesh.n_vertices)} vertices, {fmt_count(mesh.n_faces)} faces, "
             f"{mesh.n_boundary_loops} boundary loop(s)")
    return mesh, name, up


def _check_index(i: int, count: int, what: str, elements: str) -> int:
    i = int(i)
    if not 0 <= i < count:
        raise he.IndexOutOfRangeError(
            f"{what} {i} is out of range: the mesh has {fmt_count(count)} {elements} (0..{count - 1})")
    return i


def check_vertex(mesh, v: int, what: str = "source vertex") -> int:
    """``v`` as a vertex index, or an IndexOutOfRangeError naming the valid range."""
    return _check_index(v, mesh.n_vertices, what, "vertices")


def check_face(mesh, f: int, what: str = "face") -> int:
    """``f`` as a face index, or an IndexOutOfRangeError naming the valid range."""
    return _check_index(f, mesh.n_faces, what, "faces")


# --------------------------------------------------------------- inputs
def _normalized_positions(mesh) -> np.ndarray:
    """Positions moved to the bounding-box centre and scaled to a unit diagonal,
    so the example functions look the same on any mesh."""
    x = mesh.positions
    lo, hi = x.min(axis=0), x.max(axis=0)
    scale = float(np.linalg.norm(hi - lo)) or 1.0
    return (x - 0.5 * (lo + hi)) / scale


def example_function(mesh, kind: str = "linear") -> np.ndarray:
    """The vertex function ``{f_i}`` of question 1: ``(V,)`` float array.

    ``"linear"``: ``f = x + 2 y + 3 z`` of the normalized positions (a linear
    function: its cotan Laplacian vanishes inside flat meshes);
    ``"sin"``: ``f = sin(4 pi x) cos(3 pi y) + sin(2 pi z)``, smooth with a few
    bumps, so the gradient has sources and sinks.
    """
    p = _normalized_positions(mesh)
    if kind == "linear":
        return p @ np.array([1.0, 2.0, 3.0])
    if kind == "sin":
        return np.sin(4 * np.pi * p[:, 0]) * np.cos(3 * np.pi * p[:, 1]) + np.sin(2 * np.pi * p[:, 2])
    raise ValueError(f"unknown function {kind!r} (choose from {', '.join(FUNCTIONS)})")


FUNCTIONS = ("linear", "sin")


# --------------------------------------------------------------- the heat-method solver
def parse_source(text: str):
    """A ``--source`` token: ``V`` (a vertex), ``eE:T`` (edge E at ``t = T`` in [0, 1], from its first
    vertex) or ``fF:B0,B1,B2`` (barycentric coordinates in face F), as :meth:`HeatGeodesics.distance`
    takes them: an int, an ``(edge, t)`` tuple or a ``(face, (b0, b1, b2))`` tuple."""
    import argparse
    t = text.strip()
    try:
        if t[:1] in "eE" and ":" in t:
            e, where = t[1:].split(":", 1)
            return (int(e), float(where))
        if t[:1] in "fF" and ":" in t:
            f, bary = t[1:].split(":", 1)
            b = tuple(float(x) for x in bary.split(","))
            if len(b) != 3:
                raise ValueError
            return (int(f), b)
        return int(t)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"invalid source {text!r}: a vertex id (17), an edge point eE:T (e120:0.25) or a face point "
            "fF:B0,B1,B2 (f8:0.2,0.3,0.5)") from None


def add_heat_arguments(p) -> None:
    """Options of the commands that build a :class:`halfedge.solvers.HeatGeodesics` (heat, geodesics)."""
    p.add_argument("--source", type=parse_source, nargs="+", default=[0], metavar="S",
                   help="source(s) (default 0): vertex ids, edge points eE:T (t in [0, 1] from the edge's first "
                        "vertex) or face points fF:B0,B1,B2; several give the distance to the nearest")
    p.add_argument("--t-coef", type=float, default=None, metavar="C",
                   help="time step t = C * h^2, h the mean edge length (default: the library's rule, "
                        "docs/heat-method.md)")
    p.add_argument("--boundary", choices=solvers.BOUNDARY_CONDITIONS, default=None,
                   help="heat boundary condition on meshes with boundary (default: the library's rule)")
    p.add_argument("--shift", choices=solvers.heat.SHIFTS, default=None,
                   help="how the distance's constant is fixed: 0 at the source ('source', the practical's) or "
                        "fit on the source's one ring ('one_ring'); default: the library's rule")
    p.add_argument("--solver", default="auto",
                   help="linear solver backend: auto, scipy, cholespy, pardiso, amg (default auto)")
    p.add_argument("--cotan", action="store_true",
                   help="use the mesh's own cotan Laplacian (the practical's method) instead of the default "
                        "intrinsic Delaunay one (robust to obtuse triangles)")
    p.add_argument("--refine", action="store_true",
                   help="run on the intrinsic Delaunay refinement (vertices inserted until every triangle's "
                        "angles are >= --min-angle; for coarse meshes of slivers); values are shown at the "
                        "mesh's vertices")
    p.add_argument("--min-angle", type=float, default=25.0, metavar="DEG",
                   help="angle bound of --refine in degrees, in (0, 30] (default 25)")


def make_solver(mesh, args, log: Log):
    """A :class:`halfedge.solvers.HeatGeodesics` for ``args`` (see :func:`add_heat_arguments`),
    with its operators and factorizations built and each stage timed."""
    check_sources(mesh, args.source)
    intrinsic = not getattr(args, "cotan", False)
    refine = getattr(args, "refine", False)
    n = fmt_count(mesh.n_vertices)
    settings = dict(t_coef=args.t_coef, boundary=args.boundary, shift=getattr(args, "shift", None),
                    backend=args.solver)
    warm_up_backend(args.solver, log, mesh.n_vertices)
    if not mesh.is_triangle_mesh():
        if refine:
            raise ValueError("--refine runs on an intrinsic triangulation: a polygon mesh needs triangles "
                             "(triangulate it first)")
        solver = solvers.HeatGeodesics(mesh, **settings, intrinsic_delaunay=False)
        with log.stage("assembling the polygon operators (de Goes et al. 2020): L, M, gradient, divergence",
                       key="assemble"):
            ops.polygon_laplacian(mesh)
            ops.polygon_mass_matrix(mesh)
            ops.polygon_gradient_matrix(mesh)
    elif refine:
        if not intrinsic:
            raise ValueError("--refine runs on an intrinsic triangulation: it cannot be combined with --cotan")
        with log.stage(f"intrinsic Delaunay refinement (min angle {args.min_angle:g} degrees)", key="assemble"):
            solver = solvers.HeatGeodesics(mesh, **settings, refine=True, min_angle=args.min_angle)
        tri = solver.intrinsic
        info = tri.refinement
        log.info(f"  {fmt_count(tri.n_insertions)} insertions ({fmt_count(info['n_boundary_splits'])} on the "
                 f"boundary) in {info['n_rounds']} rounds, {fmt_count(tri.n_flips)} edge flips: "
                 f"{fmt_count(tri.n_vertices)} vertices, smallest angle "
                 f"{np.degrees(tri.corner_angles().min()):.1f} degrees (was "
                 f"{np.degrees(np.asarray(ops.corner_angles(mesh)).min()):.1f})"
                 + (f", circumradius <= {info['max_circumradius']:.3g} (a coarse mesh is refined to about "
                    f"{solvers.heat.REFINE_RESOLUTION:,} vertices' spacing)" if info["max_circumradius"] else ""))
        n = fmt_count(tri.n_vertices)
    elif intrinsic:
        with log.stage("intrinsic Delaunay triangulation (edge flips by lengths)", key="assemble"):
            solver = solvers.HeatGeodesics(mesh, **settings)
        log.info(f"  {solver.intrinsic.n_flips} edge flips")
    else:
        solver = solvers.HeatGeodesics(mesh, **settings, intrinsic_delaunay=False)
        with log.stage("assembling L, M, the gradient and divergence matrices", key="assemble"):
            ops.cotan_laplacian(mesh)
            ops.mass_matrix(mesh)
            ops.gradient_matrix(mesh)
            ops.divergence_matrix(mesh)
    with log.stage(f"factorizing M + tL and L ({n} x {n}, t = {solver.t:.3g})", key="factorize"):
        solver.precompute()
    backends = sorted({getattr(f, "backend", "?") for f in solver.factorizations.values()})
    log.info(f"  factorizations: {', '.join(solver.factorizations)} (backend {', '.join(backends)})")
    if solver.default_reason:
        log.detail(f"  default t_coef {solver.t_coef:g}, boundary {solver.boundary}, shift {solver.shift} "
                   f"({solver.default_reason})")
    return solver


def farthest_sources(solver, first: int, k: int) -> list:
    """k well-spread sources: each next one is the vertex farthest from the previous ones
    (by the heat-method distance itself, re-using the factorization: Q12 at work).

    Parameters
    ----------
    solver : halfedge.solvers.HeatGeodesics
        The solver (its factorizations are reused for every source).
    first : int
        The first source vertex.
    k : int
        Number of sources wanted (fewer when the mesh has fewer reachable vertices).

    Returns
    -------
    list of int

    Examples
    --------
    >>> from halfedge import shapes, solvers
    >>> s = farthest_sources(solvers.HeatGeodesics(shapes.icosphere(2)), 0, 3)
    >>> len(s), s[0]
    (3, 0)
    """
    sources = [first]
    nearest = solver.distance(first)
    while len(sources) < k:
        v = int(np.argmax(np.where(np.isfinite(nearest), nearest, -1.0)))
        if v in sources:
            break
        sources.append(v)
        nearest = np.minimum(nearest, solver.distance(v))
    return sources


def check_sources(mesh, sources) -> list:
    """``sources`` validated against the mesh (vertex, edge and face ids, t, barycentric coordinates)."""
    from halfedge.solvers import parse_sources
    for s in sources:
        if isinstance(s, (int, np.integer)):
            check_vertex(mesh, s)
        else:
            parse_sources(mesh, s)          # the library's specific errors
    return list(sources)


def source_positions(mesh, sources) -> np.ndarray:
    """(n, 3) positions of vertex, edge-point and face-point sources, for drawing them."""
    from halfedge.solvers import source_points
    return source_points(mesh, list(sources))


def camera_vertices(mesh, sources) -> list:
    """A vertex at or next to each source, for :meth:`Viewer.azimuth_facing`."""
    out = []
    for s in sources:
        if isinstance(s, (int, np.integer)):
            out.append(int(s))
        elif isinstance(s[1], float):
            out.append(int(mesh.ev_indices()[s[0], 0]))
        else:
            out.append(int(mesh.fv_indices()[s[0], 0]))
    return out


def warm_up_backend(backend: str, log: Log, n: int | None = None) -> str:
    """Load the linear solver library (MKL, CHOLMOD, ...) before timing anything:
    the first factorization would otherwise include the library's import time.
    ``n``: the size of the systems to come (``"auto"`` chooses by size). Returns the backend's name."""
    start = time.perf_counter()
    if backend == "auto":
        backend = solvers.auto_backend(n)
    name = solvers.factorize(sp.identity(2, format="csr"), backend).backend
    elapsed = time.perf_counter() - start
    log.timings["backend"] = elapsed
    log.detail(f"loading the linear solver backend {name} ... {fmt_seconds(elapsed)}")
    return name


# --------------------------------------------------------------- output
def save_fields(path, mesh, log: Log, vertex: dict | None = None, face: dict | None = None,
                extra: dict | None = None) -> Path:
    """Write computed fields so they can be used elsewhere.

    ``.npz``: the arrays under ``vertex/<name>``, ``face/<name>`` and
    ``<name>`` (``extra``), plus ``positions`` and ``faces``.
    ``.ply``: the mesh with one vertex / face property per field, written by
    :func:`halfedge.write_ply` from a copy of the mesh (the user's mesh and
    its attributes are not touched): a scalar field is the property
    ``name``, a vector field (n, k) the properties ``name_0 .. name_{k-1}``
    (``normal`` is ``nx ny nz``); ``halfedge.read_mesh`` reads them back into
    ``vertex_data`` / ``face_data``. ``extra`` is not written. Returns the
    path written.
    """
    path = Path(path)
    vertex, face, extra = dict(vertex or {}), dict(face or {}), dict(extra or {})
    suffix = path.suffix.lower()
    if suffix == ".npz":
        arrays = {"positions": mesh.positions, "faces": mesh.fv_indices()}
        arrays.update({f"vertex/{k}": np.asarray(v) for k, v in vertex.items()})
        arrays.update({f"face/{k}": np.asarray(v) for k, v in face.items()})
        arrays.update({k: np.asarray(v) for k, v in extra.items()})
        with open(path, "wb") as fh:
            np.savez_compressed(fh, **arrays)
    elif suffix == ".ply":
        copy = mesh.with_positions(mesh.positions)   # same connectivity, no attributes
        for name, values in vertex.items():
            copy.vertex_data[name] = values
        for name, values in face.items():
            copy.face_data[name] = values
        he.write_ply(path, copy)
    else:
        raise ValueError(f"--save {path}: unknown suffix {path.suffix or 'none'!r} (use .npz or .ply)")
    names = ", ".join(list(vertex) + list(face) + list(extra if suffix == ".npz" else {}))
    log.info(f"wrote {path} ({names})")
    return path
