"""``halfedge practical --out DIR``: answer the twelve questions of the practical in one go.

Writes one picture per question (or group of questions) and ``report.md``
with the numbers: identity residuals, Laplacian checks, timings, a panel of
several t values, several sources, and the answer to question 12 shown
with timings.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import halfedge as he
from halfedge import solvers

from . import geodesics, gradient, heat, identities, info, laplace, laplacian, warmup
from .common import (DEFAULT_CLOSED, DEFAULT_OPEN, FUNCTIONS, Log, example_function, farthest_sources, fmt_count,
                     fmt_seconds, load_mesh, warm_up_backend)
from .viewer import Viewer

NAME = "practical"
HELP = "answer all twelve questions: pictures and a report (report.md) in --out DIR"
DESCRIPTION = """\
Runs every question of the CGDI practical and writes, in DIR:

  q1-linear.png, q1-sin.png    Q1   vertex functions
  q3-gradient.png              Q2-3 f and its gradient arrows
  q4-divergence.png            Q4   div(grad f)
  q6-laplacian.png             Q6   f and Delta f
  q7-laplace.png               Q7   g0 and the harmonic u (on --boundary-mesh)
  q8-q9-heat.png               Q8-9 log u, grad u, X, div X
  q10-geodesics.png            Q10  distance from one source
  q10-sources.png              Q10  distance from several sources
  q11-t-panel.png              Q11  the distance for several t_coef values
  report.md                    the numbers and the answers, with the pictures

--mesh (closed, default a torus) is used for Q1-6 and Q8-12,
--boundary-mesh (with boundary, default a disk) for Q7 and the flat checks.
The practical's meshes: --mesh spot.obj --boundary-mesh bunnyhead.obj.
"""

TAKES_MESH = False


def add_arguments(p) -> None:
    p.add_argument("--out", required=True, metavar="DIR", help="directory for the pictures and report.md")
    p.add_argument("--mesh", default=None, metavar="MESH", help="closed mesh for Q1-6 and Q8-12 (default a torus)")
    p.add_argument("--boundary-mesh", default=None, metavar="MESH",
                   help="mesh with boundary for Q7 (default a disk)")
    p.add_argument("--t-coefs", type=float, nargs="+", default=[0.1, 1.0, 10.0, 100.0], metavar="C",
                   help="t_coef values of the Q11 panel (default 0.1 1 10 100)")
    p.add_argument("--n-sources", type=int, default=3, metavar="K",
                   help="number of sources of the multi-source picture (default 3)")
    p.add_argument("--solver", default="auto", help="linear solver backend (default auto)")


class _Report:
    """Markdown assembled section by section."""

    def __init__(self):
        self.lines: list = []

    def add(self, *lines: str) -> None:
        self.lines.extend(lines)

    def table(self, header, rows) -> None:
        self.add("| " + " | ".join(header) + " |", "|" + "---|" * len(header))
        for row in rows:
            self.add("| " + " | ".join(str(c).replace("|", "\\|") for c in row) + " |")
        self.add("")

    def image(self, path, alt: str) -> None:
        if path is not None:
            self.add(f"![{alt}]({Path(path).name})", "")

    def code(self, text: str) -> None:
        self.add("```python", text.strip("\n"), "```", "")

    def text(self) -> str:
        return "\n".join(self.lines) + "\n"


@dataclass
class Practical:
    """Everything the steps of one ``halfedge practical`` run share.

    ``closed`` (Q1-6, Q8-12) and ``opened`` (Q7) are the two meshes with the
    camera up axes ``closed_up`` / ``opened_up``; ``report`` collects the
    markdown; the heat-method fields are filled by the steps that build them
    (Q8-9 builds ``solver``, Q10 picks ``sources``) for the later ones.
    """

    args: object
    log: Log
    out: Path
    report: "_Report"
    closed: he.SurfaceMesh
    closed_up: str
    opened: he.SurfaceMesh
    opened_up: str
    solver: object = None
    build_time: float = 0.0
    sources: list = field(default_factory=list)
    identities_ok: bool = True

    def picture(self, name: str, up: str, draw, *draw_args, **draw_kw):
        """Render one picture ``out/name`` with a fresh scene; returns its path (None with --no-screenshot)."""
        if self.args.no_screenshot:
            return None
        viewer = Viewer.from_args(self.args, self.log, up)
        draw(viewer, *draw_args, **draw_kw)
        path = viewer.screenshot(self.out / name)
        self.log.detail(f"  wrote {path}")
        return path


def _exact_distance(mesh, source: int):
    """Exact polyhedral geodesic distance (pygeodesic, if installed) for the Q11 errors.

    On a polygon mesh: on its triangulation (same vertices), the surface the polygons' distances approximate.
    """
    try:
        import pygeodesic.geodesic as geodesic
    except ImportError:
        return None
    mesh = mesh if mesh.is_triangle_mesh() else mesh.triangulated()
    algo = geodesic.PyGeodesicAlgorithmExact(np.ascontiguousarray(mesh.positions),
                                             np.ascontiguousarray(mesh.fv_indices().astype(np.int32)))
    d, _ = algo.geodesicDistances(np.array([source], dtype=np.int32), None)
    return np.asarray(d, float)


def run(args, log) -> int:
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    start_all = time.perf_counter()
    closed, cname, cup = load_mesh(args.mesh, DEFAULT_CLOSED, log)
    opened, oname, oup = load_mesh(args.boundary_mesh, DEFAULT_OPEN, log)
    R = _Report()
    mesh_label = args.mesh or f"generated {DEFAULT_CLOSED[0]}"
    bmesh_label = args.boundary_mesh or f"generated {DEFAULT_OPEN[0]}"
    R.add("# The CGDI practical, answered by pyhalfedge", "",
          f"Generated by `halfedge practical` (pyhalfedge {he.__version__}).", "",
          f"* closed mesh (Q1-6, Q8-12): `{mesh_label}`: {fmt_count(closed.n_vertices)} vertices, "
          f"{fmt_count(closed.n_faces)} faces",
          f"* mesh with boundary (Q7): `{bmesh_label}`: {fmt_count(opened.n_vertices)} vertices, "
          f"{fmt_count(opened.n_faces)} faces, {opened.n_boundary_loops} boundary loop(s)", "",
          "Sign conventions: `L` is the weak cotan Laplacian (symmetric positive semi-definite), "
          "`M` the barycentric mass matrix, `Delta_cotan = M^-1 L` (the practical's "
          "`Delta f := -div(grad f)`).", "")
    polygons = [label for label, mesh in (("the closed mesh", closed), ("the mesh with boundary", opened))
                if not mesh.is_triangle_mesh()]
    if polygons:
        R.add(f"**Polygon meshes.** {' and '.join(polygons).capitalize()} {'has' if len(polygons) == 1 else 'have'} "
              "faces that are not triangles: every step there uses the polygon operators of de Goes, Butts "
              "and Desbrun (2020; docs/conventions.md, section 10), which are the triangle formulas below on "
              "a triangle: the gradient per polygon, `L = polygon_laplacian(mesh, stabilization=1.0)`, `M = "
              "polygon_mass_matrix(mesh)` (lumped). The angle and obtuse counts are those of the fan "
              "triangulation, and Q11's exact distances are on it (the same vertices).", "")

    warm_up_backend(args.solver, log, closed.n_vertices)  # load the solver library before timing anything
    context = Practical(args, log, out, R, closed, cup, opened, oup)
    for label, step in log.progress(STEPS, desc="practical"):
        t0 = time.perf_counter()
        step(context)
        log.info(f"{label} ... {fmt_seconds(time.perf_counter() - t0)}")

    R.add("---", "", f"Total time: {fmt_seconds(time.perf_counter() - start_all)}.", "")
    report = out / "report.md"
    report.write_text(R.text(), encoding="utf-8")
    pictures = sorted(p.name for p in out.glob("q*.png"))
    log.info(f"wrote {report} and {len(pictures)} pictures in {out}: {', '.join(pictures)}")
    return 0


# ------------------------------------------------------------------ the questions
def _step_mesh(run: Practical) -> None:
    run.report.add("## The meshes (`halfedge info`)", "")
    for label, mesh in (("closed mesh", run.closed), ("mesh with boundary", run.opened)):
        s = info.summary(mesh)
        run.report.table(["" + label, ""], [
            ("V / E / F", f"{fmt_count(s['vertices'])} / {fmt_count(s['edges'])} / {fmt_count(s['faces'])}"),
            ("Euler characteristic, genus", f"{s['euler_characteristic']}, {s['genus']}"),
            ("boundary loops", f"{s['boundary_loops']}"),
            ("mean edge length h", f"{s['edge_length_mean']:.4g}"),
            ("smallest / largest angle", f"{s['smallest_angle_deg']:.2f} / {s['largest_angle_deg']:.2f} deg"),
            ("obtuse triangles", fmt_count(s["obtuse_faces"])),
        ])


def _step_Q1(run: Practical) -> None:
    run.report.add("## Q1. Warm-up: a function on the vertices", "",
                   "A linear and a trigonometric function of the (centred, normalized) vertex positions, "
                   "shown as vertex scalar quantities that polyscope interpolates linearly on the faces.", "")
    run.report.code("""
import halfedge as he
mesh = he.read_mesh("spot.obj")
x = mesh.positions                      # (V, 3), read-only
f = x @ [1.0, 2.0, 3.0]                 # linear
g = np.sin(4 * np.pi * x[:, 0]) * np.cos(3 * np.pi * x[:, 1]) + np.sin(2 * np.pi * x[:, 2])
""")
    paths = []
    for kind in FUNCTIONS:
        f = example_function(run.closed, kind)
        paths.append(run.picture(f"q1-{kind}.png", run.closed_up, warmup.draw, run.closed, {kind: f}))
    if paths[0] is not None:
        run.report.add("| linear | sin |", "|---|---|", f"| ![linear]({paths[0].name}) | ![sin]({paths[1].name}) |", "")


def _step_Q2_4(run: Practical) -> None:
    r = gradient.compute(run.closed, "sin")
    rows = gradient.report(r, Log(0))
    run.report.add("## Q2-Q4. Areas, normals, gradient and divergence", "",
                   "Per face: area `a_t`, unit normal `n_t` and the constant gradient "
                   "`grad f = sum_i f_i (n_t x e_jk) / (2 a_t)`; per vertex the divergence "
                   "`div(U)_i = -sum_t u_t . (n_t x e_jk)`. The divergence of `grad f` is positive at "
                   "sources (minima of f: the gradient points away) and negative at sinks (maxima).", "")
    run.report.code("""
from halfedge import operators as ops
areas, normals = ops.face_areas(mesh), ops.face_normals(mesh)   # (F,), (F, 3)
G = ops.gradient(mesh, g)                                       # (F, 3) per-face gradient
div = ops.divergence(mesh, G)                                   # (V,)
""")
    run.report.table(["quantity", "value"], rows)
    g = run.picture("q3-gradient.png", run.closed_up, gradient.draw, run.closed, r, panels=("grad",))
    d = run.picture("q4-divergence.png", run.closed_up, gradient.draw, run.closed, r, panels=("div",))
    if g is not None:
        run.report.add("| Q3: f and grad f | Q4: div(grad f) (red > 0: sources, blue < 0: sinks) |", "|---|---|",
                       f"| ![gradient]({g.name}) | ![divergence]({d.name}) |", "")


def _step_Q5(run: Practical) -> None:
    run.report.add("## Q5. Identities (`halfedge identities`)", "",
                   "Residuals (max abs) of the identities of vector calculus and of the Laplacian checks, "
                   "on both meshes (`L x = 0` inside only holds on flat meshes; on a curved mesh `L x` is the "
                   "mean-curvature normal).", "")
    run.report.code("""
U = rng.standard_normal((mesh.n_faces, 3))
ops.curl(mesh, ops.gradient(mesh, f))                            # 0 at interior vertices
ops.divergence(mesh, U) - ops.curl(mesh, ops.rotate(mesh, U))    # 0
""")
    flat = he.shapes.disk(12)
    all_ok = True
    for label, mesh in (("closed mesh", run.closed), ("mesh with boundary", run.opened), ("flat disk(12)", flat)):
        rows = identities.checks(mesh)
        table = []
        for row in rows:
            p = identities.passed(row)
            all_ok &= p is not False
            table.append((row[0], f"{row[1]:.2e}", f"{row[1] / row[2] if row[2] else row[1]:.1e}",
                          "ok" if p else ("FAIL" if p is False else f"n/a: {row[4]}")))
        run.report.add(f"**{label}**", "")
        run.report.table(["identity", "residual", "relative", "result"], table)
    run.identities_ok = all_ok


def _step_Q6(run: Practical) -> None:
    r = laplacian.compute(run.closed)
    rows = laplacian.report(run.closed, r, Log(0))
    run.report.add("## Q6. The cotan Laplace-Beltrami operator", "",
                   "`L` as a scipy sparse matrix: `L_ij = -w_ij` on edges, `L_ii = sum_k w_ik`, "
                   "`w_ij = (cot alpha_ij + cot beta_ij) / 2`; `M` diagonal with a third of the adjacent "
                   "areas; `Delta_cotan f = M^-1 L f`. Rows and columns sum to zero.", "")
    run.report.code("""
L = ops.cotan_laplacian(mesh)          # (V, V) csr, symmetric PSD
M = ops.mass_matrix(mesh)              # (V, V) diagonal, barycentric
lap = ops.laplace_beltrami(mesh, g)    # M^-1 L g, (V,)
""")
    run.report.table(["check", "value"], rows)
    run.report.image(run.picture("q6-laplacian.png", run.closed_up, laplacian.draw, run.closed, r),
                     "f (top) and Delta f (bottom) for the linear (left) and sin (right) functions")


def _step_Q7(run: Practical) -> None:
    t0 = time.perf_counter()
    r = laplace.compute(run.opened, "linear", run.args.solver)
    elapsed = time.perf_counter() - t0
    rows = laplace.report(r, Log(0))
    run.report.add("## Q7. Laplace's equation with Dirichlet boundary values", "",
                   "`Delta u = 0` inside, `u = g0` on the boundary: the boundary rows and columns of `L` are "
                   "eliminated and the free block `L_ff u_f = -L_fb g0` is solved with a sparse Cholesky-type "
                   "factorization (`L_ff` is positive definite). g0 is the linear function of Q1 on the "
                   "boundary vertices.", "")
    run.report.code("""
from halfedge import solvers
b = mesh.boundary_vertex_mask()
u = solvers.solve_laplace(mesh, values=f[b])    # fixed = boundary vertices by default
""")
    run.report.table(["quantity", "value"], rows + [("time (assembly + factorization + solve)", fmt_seconds(elapsed))])
    run.report.image(run.picture("q7-laplace.png", run.opened_up, laplace.draw, run.opened, r),
                     "g0 on the boundary (left) and the harmonic u (right)")


def _make_solver(mesh, t_coef, backend):
    """The practical's heat method: cotan operators on the mesh's own triangles (nothing factorized yet)."""
    return solvers.HeatGeodesics(mesh, t_coef=t_coef, backend=backend, intrinsic_delaunay=False)


def _step_Q8_9(run: Practical) -> None:
    warm_up_backend(run.args.solver, Log(0), run.closed.n_vertices)
    t0 = time.perf_counter()
    solver = _make_solver(run.closed, 1.0, run.args.solver).precompute()
    run.build_time = time.perf_counter() - t0
    run.solver = solver
    source = 0
    r = heat.compute(solver, [source])
    rows = heat.report(r, [source], Log(0))
    run.report.add("## Q8-Q9. Heat, its gradient, X and div X", "",
                   f"One backward Euler step `(M + t L) u = delta_s` with `t = h^2 = {solver.t:.3g}` "
                   "(the practical's `M U0` differs by the factor `M_ss`, which does not change the direction of "
                   "`grad u`), then `X = -grad u / |grad u|` and `div X`. u decays exponentially away from the "
                   "source, so the picture shows `log10 u`.", "")
    run.report.code("""
solver = solvers.HeatGeodesics(mesh, t_coef=1.0,   # t = h^2, h the mean edge length
                               intrinsic_delaunay=False)   # the practical's cotan L, on the mesh's faces
u = solver.heat(0)                                 # (V,)
X = solver.normalized_gradient(0)                  # (F, 3), unit
divX = solver.divergence_of_x(0)                   # (V,)
""")
    run.report.table(["quantity", "value"], rows)
    run.report.image(run.picture("q8-q9-heat.png", run.closed_up, heat.draw, run.closed, r, [source]),
                     "log10 u | grad u ; X | div X")


def _step_Q10(run: Practical) -> None:
    solver = run.solver
    t0 = time.perf_counter()
    d = solver.distance(0)
    single = time.perf_counter() - t0
    sources = farthest_sources(solver, 0, max(2, run.args.n_sources))
    d_many = solver.distance(sources)
    run.sources = sources
    run.report.add("## Q10. Geodesics in heat", "",
                   "Third step: solve the Poisson problem `L phi = -div(X) / 2` (L with one vertex pinned per "
                   "component; the right-hand side sums to zero) and shift phi to 0 at the sources. Several "
                   "sources in `U0` give the distance to the nearest one.", "")
    run.report.code(f"""
d = solver.distance(0)                 # (V,), 0 at the source
# several sources: the distance to the nearest one
dk = solver.distance({sources})
""")
    finite = np.isfinite(d)
    run.report.table(["quantity", "value"], [
        ("distance from vertex 0: max", f"{d[finite].max():.4g} at vertex {int(np.argmax(np.where(finite, d, -1)))}"),
        ("time of one query (factorizations already built)", fmt_seconds(single)),
        (f"{len(sources)} sources (farthest-point choice)", ", ".join(map(str, sources))),
        ("distance to the nearest source: max", f"{np.nanmax(np.where(np.isfinite(d_many), d_many, np.nan)):.4g}"),
    ])
    run.report.image(run.picture("q10-geodesics.png", run.closed_up, geodesics.draw, run.closed, d, [0]),
                     "distance from vertex 0")
    run.report.image(run.picture("q10-sources.png", run.closed_up, geodesics.draw, run.closed, d_many, sources),
                     "distance from several sources")


def _draw_t_panel(viewer, mesh, fields, source):
    n = len(fields)
    cols = 2 if n == 4 else n
    viewer.layout(mesh, n, cols=cols, azimuth=viewer.azimuth_facing(mesh, [source]))
    for i, (label, d) in enumerate(fields):
        s = viewer.surface(f"t_coef {label}", mesh, panel=i)
        if d is None:
            continue
        geodesics.distance_quantity(s, d)
        viewer.points(f"source {i}", mesh.positions[[source]], panel=i, radius=0.006)
        viewer.label_above(mesh, f"t_coef = {label}", panel=i)
    viewer.frame()


def _step_Q11(run: Practical) -> None:
    source = 0
    exact = _exact_distance(run.closed, source)
    rows, fields = [], []
    for c in run.log.progress(run.args.t_coefs, desc="t sweep"):
        t0 = time.perf_counter()
        solver = _make_solver(run.closed, c, run.args.solver).precompute()
        build = time.perf_counter() - t0
        try:
            d = solver.distance(source)
        except ArithmeticError as exc:  # HeatUnderflowError: t too small for this mesh
            note = " ".join(str(exc).split())[:90]
            rows.append((f"{c:g}", f"{solver.t:.3g}", fmt_seconds(build), "underflow", "-", note))
            fields.append((f"{c:g}", None))
            continue
        finite = np.isfinite(d)
        if exact is not None:
            ok = finite & (exact > 0)
            err = np.abs(d[ok] - exact[ok]).mean() / exact[ok].mean()
            err_text = f"{100 * err:.2f} %"
        else:
            err_text = "(pygeodesic not installed)"
        rows.append((f"{c:g}", f"{solver.t:.3g}", fmt_seconds(build), f"{d[finite].max():.4g}", err_text, ""))
        fields.append((f"{c:g}", d))
    run.report.add("## Q11. The effect of t", "",
                   "`t = t_coef * h^2`. Small t follows the geometry closely but is sensitive to the mesh "
                   "(and the heat underflows far from the source on large meshes); large t smooths the "
                   "distance: the isolines round off and the distance is overestimated near features. "
                   "`t_coef = 1` (t = h^2) is the paper's recommendation.", "")
    run.report.code("""
for c in (0.1, 1, 10, 100):
    d = solvers.HeatGeodesics(mesh, t_coef=c, intrinsic_delaunay=False).distance(0)   # one factorization per t
""")
    header = ["t_coef", "t", "factorization", "max distance",
              "mean relative error vs exact" if exact is not None else "error vs exact", "note"]
    run.report.table(header, rows)
    if exact is not None:
        run.report.add(f"Exact polyhedral distance (MMP, pygeodesic): max {exact.max():.4g}.", "")
    run.report.image(run.picture("q11-t-panel.png", run.closed_up, _draw_t_panel, run.closed, fields, source),
                     "distance from vertex 0 for several t_coef values")


def _step_Q12(run: Practical) -> None:
    solver = run.solver
    rng = np.random.default_rng(0)
    k = 8
    sources = rng.choice(run.closed.n_vertices, size=min(k, run.closed.n_vertices), replace=False).tolist()
    one_by_one = []
    for s in sources:
        t0 = time.perf_counter()
        solver.distance(int(s))
        one_by_one.append(time.perf_counter() - t0)
    t0 = time.perf_counter()
    solver.distances([int(s) for s in sources])
    batch = time.perf_counter() - t0
    naive = []
    for s in sources[:3]:
        t0 = time.perf_counter()
        _make_solver(run.closed, 1.0, run.args.solver).distance(int(s))
        naive.append(time.perf_counter() - t0)
    per_query, per_naive = float(np.mean(one_by_one)), float(np.mean(naive))
    run.report.add("## Q12. Changing the source", "",
                   "**Answer.** Only the right-hand side changes. The matrices `M + t L` and `L` (and the "
                   "gradient and divergence operators) do not depend on the source, so they are assembled "
                   "and factorized once; a new source `x0` changes `U0` (the right-hand side of the heat "
                   "step), hence `u`, `X`, `div X` (the right-hand side of the Poisson step) and phi: two "
                   "triangular solves each, no new factorization. Many sources can even be solved at once as "
                   "several right-hand-side columns. (Changing t, on the other hand, changes `M + t L` and "
                   "needs a new factorization, see Q11.)", "")
    run.report.code("""
solver = solvers.HeatGeodesics(mesh, intrinsic_delaunay=False)   # nothing factorized yet
solver.precompute()                       # factorize M + tL and L once
for s in sources:
    d = solver.distance(s)                # right-hand sides only
D = solver.distances(sources)             # all at once: (k, V)
""")
    run.report.table(["what", "time"], [
        ("assemble + factorize once (Q8)", fmt_seconds(run.build_time)),
        (f"one new source, factorizations reused (mean of {len(sources)})", fmt_seconds(per_query)),
        (f"{len(sources)} sources in one batch `distances()` (per source)", fmt_seconds(batch / len(sources))),
        ("one new source with a new solver (factorizing again), mean of 3", fmt_seconds(per_naive)),
        ("speed-up of reusing the factorizations", f"{per_naive / per_query:.0f}x"),
    ])


#: The steps in the order of the practical: (label printed with its time, function of the run).
STEPS = (("meshes", _step_mesh), ("Q1", _step_Q1), ("Q2-4", _step_Q2_4), ("Q5", _step_Q5), ("Q6", _step_Q6),
         ("Q7", _step_Q7), ("Q8-9", _step_Q8_9), ("Q10", _step_Q10), ("Q11", _step_Q11), ("Q12", _step_Q12))
