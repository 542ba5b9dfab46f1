"""Benchmark and accuracy report of the heat method (halfedge.solvers.HeatGeodesics).

Two parts, in one run so that timings are comparable (the development
machine has 2 cores shared with other jobs: compare only within a run):

1. Timing on 1-to-4 subdivided spot (11.7k, 46.8k, 187k and 749k vertices;
   ``--mesh icosphere`` for icospheres of 10k .. 655k), interleaved over
   ``--repeat`` rounds, median reported:

   * ours, per linear-solver backend: precompute from (V, F) =
     ``SurfaceMesh(V, F)`` + operator assembly + every factorization (the
     work of the peers, which take arrays); per-source =
     ``distance(s)``; batch = ``distances(100 sources)``;
   * potpourri3d ``MeshHeatMethodDistanceSolver(V, F)`` (its default
     ``use_robust=True``, as in the issue's anchors): construction,
     ``compute_distance(s)``, and 100 such calls;
   * libigl ``heat_geodesics_precompute(V, F, t)`` / ``heat_geodesics_solve``.

   Correctness at each size: max |d - d_libigl| / max d_libigl for ours and
   potpourri3d, and each one's maximum distance (at 750k potpourri3d's
   |grad u|^2 underflows and its maximum is wrong).

2. Accuracy (``--accuracy``): mean |d - d_exact| / max d_exact from a fixed
   source (vertex 0) and averaged over 20 random sources, on spot and
   bunnyhead against exact polyhedral geodesics (pygeodesic, MMP) and on
   icospheres against great-circle distances; ours (default and
   ``boundary="average"``), potpourri3d (``use_robust=False`` and True),
   libigl, all with t = h^2.

Run from the repository root::

    python3 benchmarks/bench_heat.py                              # 10k, 47k, 187k + accuracy
    python3 benchmarks/bench_heat.py --sizes 750k --repeat 1 --no-accuracy
    python3 benchmarks/bench_heat.py --sizes 47k --backends cholespy,scipy
    python3 benchmarks/bench_heat.py --study t_coef_boundary,regularization,iterative_heat

3. Studies (``--study``) behind the defaults of docs/heat-method.md: error
   vs ``t_coef`` and vs the boundary condition (bunnyhead, spot, flat grids,
   a jittered grid, a disk), the Poisson regulariser (pin vs potpourri3d's
   ``L + 1e-6 I``), and an iterative heat step.
"""

from __future__ import annotations

import argparse
import gc
import os
import platform
import statistics
import time
from pathlib import Path

import numpy as np

import halfedge as he
from halfedge import shapes
from halfedge.solvers import HeatGeodesics, available_backends

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
SIZES = {"10k": 1, "47k": 2, "187k": 3, "750k": 4}          # spot subdivision levels
ICO_SIZES = {"10k": 5, "47k": 6, "187k": 7, "750k": 8}       # icosphere levels (10k, 41k, 164k, 655k)


def optional(name):
    try:
        return __import__(name)
    except Exception:  # pragma: no cover - not installed
        return None


pp3d = optional("potpourri3d")
igl = optional("igl")


def arrays(mesh):
    return np.ascontiguousarray(mesh.positions, dtype=np.float64), np.ascontiguousarray(mesh.fv_indices(), np.int64)


def clock(fn, collect=False):
    if collect:
        gc.collect()
    t0 = time.perf_counter()
    out = fn()
    return time.perf_counter() - t0, out


def fmt(x):
    if x is None or not np.isfinite(x):
        return "-"
    if x >= 10:
        return f"{x:.1f}"
    if x >= 1:
        return f"{x:.2f}"
    if x >= 0.1:
        return f"{x:.3f}"
    return f"{x * 1000:.1f}ms"


# ---------------------------------------------------------------------------------------------
# timing
# ---------------------------------------------------------------------------------------------

def bench_size(mesh, backends, repeat, n_sources, n_batch, pp_calls):
    rng = np.random.default_rng(0)
    V, F = arrays(mesh)
    singles = rng.choice(mesh.n_vertices, n_sources, replace=False).tolist()
    batch = rng.choice(mesh.n_vertices, n_batch, replace=False).tolist()
    times = {}                                               # (impl, what) -> list of seconds
    results = {}

    def add(impl, what, t):
        times.setdefault((impl, what), []).append(t)

    t_h2 = HeatGeodesics(mesh).t
    for rnd in range(repeat):
        for backend in backends:
            impl = f"ours[{backend}]"
            # from (V, F), as potpourri3d and libigl: the mesh build and the assembly are timed
            t, solver = clock(lambda: HeatGeodesics(he.SurfaceMesh(V, F), backend=backend).precompute(), True)
            add(impl, "precompute", t)
            solver.distance(singles[0])                      # warm
            for s in singles:
                t, d = clock(lambda: solver.distance(s))
                add(impl, "per-source", t)
            if n_batch:
                t, _ = clock(lambda: solver.distances(batch))
                add(impl, "batch", t)
            results[impl] = solver.distance(0)
            solver = None
        if pp3d is not None:
            t, ref = clock(lambda: pp3d.MeshHeatMethodDistanceSolver(V, F), True)
            add("potpourri3d", "precompute", t)
            ref.compute_distance(singles[0])
            for s in singles:
                t, _ = clock(lambda: ref.compute_distance(s))
                add("potpourri3d", "per-source", t)
            if pp_calls and rnd == 0:
                t, _ = clock(lambda: [ref.compute_distance(s) for s in batch[:pp_calls]])
                add("potpourri3d", "batch", t * len(batch) / min(pp_calls, len(batch)))
            results["potpourri3d"] = ref.compute_distance(0)
            ref = None
        if igl is not None:
            data = igl.HeatGeodesicsData()
            t, _ = clock(lambda: igl.heat_geodesics_precompute(V, F, t_h2, data), True)
            add("libigl", "precompute", t)
            for s in singles:
                t, _ = clock(lambda: igl.heat_geodesics_solve(data, np.array([s], dtype=np.int64)))
                add("libigl", "per-source", t)
            results["libigl"] = igl.heat_geodesics_solve(data, np.array([0], dtype=np.int64))
            data = None
    # libigl's discretisation (Neumann/Dirichlet average, Voronoi mass): should match it to rounding
    results["ours[libigl settings]"] = HeatGeodesics(mesh, boundary="average", mass="voronoi").distance(0)
    med = {k: statistics.median(v) for k, v in times.items()}
    return med, results


def print_timing(label, mesh, med, results, n_batch):
    impls = []
    for impl, _ in med:
        if impl not in impls:
            impls.append(impl)
    pp = {w: med.get(("potpourri3d", w)) for w in ("precompute", "per-source", "batch")}
    print(f"\n### {label}: V = {mesh.n_vertices}, F = {mesh.n_faces}\n")
    print(f"| implementation | precompute | per-source | {n_batch} sources | ratio to potpourri3d "
          f"(pre / src / {n_batch}) | max d | max abs diff to libigl / max |")
    print("|---|---|---|---|---|---|---|")
    ref = results.get("libigl")
    impls += [k for k in results if k not in impls]
    for impl in impls:
        row = [med.get((impl, w)) for w in ("precompute", "per-source", "batch")]
        ratios = " / ".join(f"{r / p:.2f}" if (r is not None and p) else "-" for r, p in zip(row, pp.values()))
        d = results.get(impl)
        dmax = f"{d.max():.4f}" if d is not None else "-"
        diff = f"{np.abs(d - ref).max() / ref.max():.1e}" if (d is not None and ref is not None) else "-"
        print(f"| {impl} | {fmt(row[0])} | {fmt(row[1])} | {fmt(row[2])} | {ratios} | {dmax} | {diff} |")
    print("\n(batch for potpourri3d = that many separate compute_distance calls; seconds unless ms)")


# ---------------------------------------------------------------------------------------------
# accuracy
# ---------------------------------------------------------------------------------------------

def rel_error(d, exact):
    return float(np.abs(d - exact).mean() / exact.max())


def accuracy(n_random):
    pygeodesic = optional("pygeodesic.geodesic")
    if pygeodesic is not None:
        import pygeodesic.geodesic as pygeodesic
    cases = []
    for name in ("spot", "bunnyhead"):
        path = DATA / f"{name}.obj"
        if path.exists() and pygeodesic is not None:
            mesh = he.read_mesh(path)
            V, F = arrays(mesh)
            alg = pygeodesic.PyGeodesicAlgorithmExact(V, F)
            cases.append((name, mesh, lambda s, alg=alg: alg.geodesicDistances(np.array([s]))[0]))
    for level in (3, 4, 5, 6):
        mesh = shapes.icosphere(level)
        P = np.asarray(mesh.positions)
        cases.append((f"icosphere({level})", mesh,
                      lambda s, P=P: np.arccos(np.clip(P @ P[s], -1.0, 1.0))))
    print("\n### Accuracy: mean |d - d_exact| / max d_exact, in %, t = h^2"
          f" (source 0 / mean over {n_random} random sources)\n")
    cols = ["ours (neumann)", "ours (average)", "potpourri3d", "potpourri3d robust", "libigl"]
    print("| mesh | V | " + " | ".join(cols) + " |")
    print("|---|---|" + "---|" * len(cols))
    rng = np.random.default_rng(1)
    for name, mesh, exact in cases:
        V, F = arrays(mesh)
        srcs = [0] + rng.choice(mesh.n_vertices, n_random, replace=False).tolist()
        solvers = {"ours (neumann)": HeatGeodesics(mesh, boundary="neumann"),
                   "ours (average)": HeatGeodesics(mesh, boundary="average")}
        t = solvers["ours (neumann)"].t
        fns = {k: (lambda s, h=h: h.distance(s)) for k, h in solvers.items()}
        if pp3d is not None:
            p0 = pp3d.MeshHeatMethodDistanceSolver(V, F, t_coef=1.0, use_robust=False)
            p1 = pp3d.MeshHeatMethodDistanceSolver(V, F, t_coef=1.0, use_robust=True)
            fns["potpourri3d"] = p0.compute_distance
            fns["potpourri3d robust"] = p1.compute_distance
        if igl is not None:
            data = igl.HeatGeodesicsData()
            igl.heat_geodesics_precompute(V, F, t, data)
            fns["libigl"] = lambda s, data=data: igl.heat_geodesics_solve(data, np.array([s], dtype=np.int64))
        errs = {k: [] for k in fns}
        import warnings
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")             # ours warns on the broken bunnyhead sources
            for s in srcs:
                e = exact(s)
                for k, fn in fns.items():
                    errs[k].append(rel_error(fn(s), e))
        cells = [f"{100 * errs[k][0]:.3f} / {100 * np.mean(errs[k]):.3f}" if k in errs else "-" for k in cols]
        print(f"| {name} | {mesh.n_vertices} | " + " | ".join(cells) + " |")


# ---------------------------------------------------------------------------------------------
# studies behind the defaults (docs/heat-method.md)
# ---------------------------------------------------------------------------------------------

def _exact_solver(mesh):
    import pygeodesic.geodesic as pygeodesic
    V, F = arrays(mesh)
    alg = pygeodesic.PyGeodesicAlgorithmExact(V, F)
    cache = {}

    def exact(s):
        if s not in cache:
            cache[s] = alg.geodesicDistances(np.array([s]))[0]
        return cache[s]
    return exact


def _euclidean(mesh):
    P = np.asarray(mesh.positions)
    return lambda s: np.linalg.norm(P - P[s], axis=1)


def _study_meshes(rng):
    """(name, mesh, exact, sources) for the t_coef and boundary studies."""
    out = []
    bunny = he.read_mesh(DATA / "bunnyhead.obj")
    spot = he.read_mesh(DATA / "spot.obj")
    interior = np.flatnonzero(~bunny.boundary_vertex_mask())
    out.append(("bunnyhead", bunny, _exact_solver(bunny), rng.choice(interior, 300, replace=False)))
    out.append(("spot", spot, _exact_solver(spot), rng.choice(spot.n_vertices, 60, replace=False)))
    for n in (40, 80):
        g = shapes.grid(n, n)
        out.append((f"grid {n}x{n}", g, _euclidean(g),
                    rng.choice(np.flatnonzero(~g.boundary_vertex_mask()), 40, replace=False)))
    g = shapes.grid(50, 50)
    P = np.array(g.positions)
    inner = ~g.boundary_vertex_mask()
    P[inner, :2] += rng.uniform(-0.3, 0.3, (int(inner.sum()), 2)) / 50
    g = g.with_positions(P)
    out.append(("jittered grid 50x50", g, _euclidean(g), rng.choice(np.flatnonzero(inner), 40, replace=False)))
    d = shapes.disk(25)
    out.append(("disk(25)", d, _euclidean(d), rng.choice(np.flatnonzero(~d.boundary_vertex_mask()), 40,
                                                          replace=False)))
    return out


def _errors(solver, sources, exact):
    import warnings
    errs = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for s in sources:
            errs.append(rel_error(solver.distance(int(s)), exact(int(s))))
    return np.array(errs)


def study_t_coef_and_boundary():
    rng = np.random.default_rng(2)
    cases = _study_meshes(rng)
    print("\n### t_coef: mean (median) error, boundary='neumann'\n")
    tcs = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
    print("| mesh (sources) | " + " | ".join(f"t_coef={t:g}" for t in tcs) + " |")
    print("|---|" + "---|" * len(tcs))
    for name, mesh, exact, src in cases:
        src = src[:60]
        cells = []
        for tc in tcs:
            e = _errors(HeatGeodesics(mesh, t_coef=tc), src, exact)
            cells.append(f"{100 * e.mean():.2f}% ({100 * np.median(e):.2f}%)")
        print(f"| {name} ({len(src)}) | " + " | ".join(cells) + " |")
    print("\n### boundary condition: mean (median) error, sources away from the boundary\n")
    print("| mesh (sources) | t_coef | neumann | dirichlet | average |")
    print("|---|---|---|---|---|")
    for name, mesh, exact, src in cases:
        if mesh.is_closed():
            continue
        for tc in (1.0, 2.0):
            cells = []
            for bc in ("neumann", "dirichlet", "average"):
                e = _errors(HeatGeodesics(mesh, t_coef=tc, boundary=bc), src, exact)
                cells.append(f"{100 * e.mean():.3f}% ({100 * np.median(e):.3f}%)")
            print(f"| {name} ({len(src)}) | {tc:g} | " + " | ".join(cells) + " |")


def study_regularization(levels=(0, 1, 2, 3)):
    """Same pipeline, Poisson step regularised by a pin (ours) or by L + 1e-6 I (potpourri3d's)."""
    from halfedge import operators as ops
    from halfedge.solvers import factorize
    import scipy.sparse as sp
    spot = he.read_mesh(DATA / "spot.obj")
    print("\n### Poisson regularisation (source 0 on subdivided spot)\n")
    print("| V | ours (pin) | ours with L + 1e-6 I | potpourri3d use_robust=False | ours vs pp (max/max d) "
          "| L + 1e-6 I vs pp |")
    print("|---|---|---|---|---|---|")
    for level in levels:
        mesh = shapes.subdivide(spot, level)
        V, F = arrays(mesh)
        exact = _exact_solver(mesh)(0)
        solver = HeatGeodesics(mesh)
        d = solver.distance(0)
        b = -0.5 * solver.divergence_of_x(0)
        L = ops.cotan_laplacian(mesh)
        eps = factorize((L + 1e-6 * sp.identity(mesh.n_vertices)).tocsr()).solve(b)
        eps -= eps[0]
        dp = pp3d.MeshHeatMethodDistanceSolver(V, F, t_coef=1.0, use_robust=False).compute_distance(0)
        e = lambda x: f"{100 * rel_error(x, exact):.3f}%"  # noqa: E731
        print(f"| {mesh.n_vertices} | {e(d)} | {e(eps)} | {e(dp)} | {np.abs(d - dp).max() / dp.max():.1e} "
              f"| {np.abs(eps - dp).max() / dp.max():.1e} |")


def study_iterative_heat(levels=(0, 1, 2)):
    """Heat step solved by AMG-CG (rtol 1e-12) instead of a direct solve: the far field is lost."""
    from halfedge import operators as ops
    from halfedge.solvers import DirichletSolver, factorize
    spot = he.read_mesh(DATA / "spot.obj")
    print("\n### Heat step by AMG-CG vs direct (source 0 on subdivided spot)\n")
    print("| V | u range (direct) | max abs diff / max d | mean abs diff / max d |")
    print("|---|---|---|---|")
    for level in levels:
        mesh = shapes.subdivide(spot, level)
        solver = HeatGeodesics(mesh, backend="auto")
        d = solver.distance(0)
        u_direct = solver.heat(0)
        L, M = ops.cotan_laplacian(mesh), ops.mass_matrix(mesh)
        delta = np.zeros(mesh.n_vertices)
        delta[0] = 1.0
        u = factorize((M + solver.t * L).tocsr(), "amg").solve(delta)
        g = ops.gradient(mesh, u)
        X = -g / np.linalg.norm(g, axis=1, keepdims=True)
        phi = DirichletSolver(L, [0]).solve(-0.5 * ops.divergence(mesh, X), 0.0)
        print(f"| {mesh.n_vertices} | {u_direct.min():.1e} .. {u_direct.max():.1e} "
              f"| {np.abs(phi - d).max() / d.max():.2g} | {np.abs(phi - d).mean() / d.max():.2g} |")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="10k,47k,187k", help="comma list of 10k, 47k, 187k, 750k")
    ap.add_argument("--mesh", choices=["spot", "icosphere"], default="spot")
    ap.add_argument("--backends", default=None, help="comma list (default: every installed direct backend but qdldl)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--sources", type=int, default=5, help="single-source queries timed per round")
    ap.add_argument("--batch", type=int, default=100, help="sources of the batch query (0: skip)")
    ap.add_argument("--pp-calls", type=int, default=100,
                    help="potpourri3d calls actually made for the batch column (extrapolated to --batch)")
    ap.add_argument("--accuracy", dest="accuracy", action="store_true", default=True)
    ap.add_argument("--no-accuracy", dest="accuracy", action="store_false")
    ap.add_argument("--random-sources", type=int, default=20)
    ap.add_argument("--study", default="", help="comma list of: t_coef_boundary, regularization, iterative_heat "
                    "(the measurements of docs/heat-method.md; skips the timing part)")
    args = ap.parse_args()
    if args.study:
        for name in args.study.split(","):
            {"t_coef_boundary": study_t_coef_and_boundary, "regularization": study_regularization,
             "iterative_heat": study_iterative_heat}[name]()
        return
    backends = args.backends.split(",") if args.backends else [b for b in available_backends()
                                                               if b not in ("amg", "qdldl")]   # qdldl: small only
    print(f"# bench_heat: {platform.machine()}, {os.cpu_count()} cpus, python {platform.python_version()}, "
          f"numpy {np.__version__}; backends {backends}; potpourri3d {'yes' if pp3d else 'no'}, "
          f"libigl {'yes' if igl else 'no'}; load average {os.getloadavg()[0]:.2f}")
    spot = he.read_mesh(DATA / "spot.obj") if (args.mesh == "spot" and (DATA / "spot.obj").exists()) else None
    for size in [s for s in args.sizes.split(",") if s]:
        if spot is not None:
            mesh, label = shapes.subdivide(spot, SIZES[size]), f"spot subdivided {SIZES[size]}x ({size})"
        else:
            mesh, label = shapes.icosphere(ICO_SIZES[size]), f"icosphere({ICO_SIZES[size]}) ({size})"
        med, results = bench_size(mesh, backends, args.repeat, args.sources, args.batch, args.pp_calls)
        print_timing(label, mesh, med, results, args.batch)
    if args.accuracy:
        accuracy(args.random_sources)


if __name__ == "__main__":
    main()
