"""Accuracy of the heat method against exact distances, and the 750k-vertex correctness check.

Error measure (per source): ``mean |d - d_exact| / max d_exact`` and
``max |d - d_exact| / max d_exact``; a table cell is the mean of the first
and the maximum of the second over the sources.

References: exact polyhedral geodesics (pygeodesic, the MMP algorithm) on
spot and bunnyhead; great-circle distance ``arccos(p . q)`` on unit
icospheres (the distance on the sphere the mesh approximates, so it
includes the discretisation error of the mesh); Euclidean distance on a
flat grid (exact polyhedral distance there).
"""

from __future__ import annotations

import time
import warnings

import numpy as np

import halfedge as he
from halfedge import shapes
from halfedge.solvers import BOUNDARY_CONDITIONS, HeatGeodesics, HeatUnderflowError

from .harness import DATA, sheared_grid

SWEEP = {"full": (0.25, 0.5, 1.0, 2.0, 4.0), "quick": (0.5, 1.0, 2.0)}
PP_DEFAULT = "potpourri3d"
PP_PLAIN = "potpourri3d (use_robust=False)"


def tc_key(tc):
    return f"{tc:g}"


def _arrays(mesh):
    return (np.ascontiguousarray(mesh.positions, dtype=np.float64),
            np.ascontiguousarray(mesh.fv_indices(), dtype=np.int64))


def _errors(d, exact):
    d = np.asarray(d, dtype=float)
    scale = float(np.max(exact))
    if d.shape != exact.shape or not np.isfinite(d).all():
        return float("nan"), float("nan")
    e = np.abs(d - exact)
    return float(e.mean() / scale), float(e.max() / scale)


def accuracy_cases(cfg, peers, notes):
    """(name, mesh, exact(s), reference text, sources)."""
    quick = cfg.accuracy == "quick"
    n_src = 2 if quick else 10
    rng = np.random.default_rng(1)
    out = []

    def sources(mesh):
        free = np.flatnonzero(~np.asarray(mesh.boundary_vertex_mask()))
        return rng.choice(free, min(n_src, free.size), replace=False).tolist()

    pyg = peers.get("pygeodesic")
    for name in ("spot", "bunnyhead"):
        path = DATA / f"{name}.obj"
        if not path.exists():
            notes.append(f"{path} not found: no {name} accuracy row")
            continue
        if pyg is None:
            notes.append(f"pygeodesic not installed: no exact reference, no {name} accuracy row")
            continue
        mesh = he.read_mesh(path)
        alg = pyg.PyGeodesicAlgorithmExact(*_arrays(mesh))
        out.append((name, mesh, lambda s, alg=alg: np.asarray(alg.geodesicDistances(np.array([s]))[0]),
                    "exact polyhedral (pygeodesic)", sources(mesh)))
    for level in ((3,) if quick else (3, 4, 5)):
        mesh = shapes.icosphere(level)
        P = np.asarray(mesh.positions)
        P = P / np.linalg.norm(P, axis=1, keepdims=True)
        out.append((f"icosphere({level})", mesh, lambda s, P=P: np.arccos(np.clip(P @ P[s], -1.0, 1.0)),
                    "great circle", sources(mesh)))
    for n in ((20,) if quick else (30, 60)):
        mesh = shapes.grid(n, n)
        P = np.asarray(mesh.positions)
        out.append((f"grid {n}x{n}", mesh, lambda s, P=P: np.linalg.norm(P - P[s], axis=1),
                    "Euclidean (flat)", sources(mesh)))
    for n in ((20,) if quick else (30, 60)):   # obtuse triangles; a convex parallelogram, so still Euclidean
        mesh = sheared_grid(n)
        P = np.asarray(mesh.positions)
        out.append((f"sheared grid {n}x{n}", mesh, lambda s, P=P: np.linalg.norm(P - P[s], axis=1),
                    "Euclidean (flat)", sources(mesh)))
    return out


def _methods(mesh, tc, peers):
    """{label: single-source distance function} at t_coef = tc (t = tc h^2 for libigl)."""
    closed = mesh.is_closed()
    fns = {}
    for intrinsic in (True, False):              # the default (intrinsic Delaunay), then the mesh's own cotan L
        for bc in (("neumann",) if closed else BOUNDARY_CONDITIONS):
            solver = HeatGeodesics(mesh, t_coef=tc, boundary=bc, intrinsic_delaunay=intrinsic)
            variant = [] if closed else [bc]
            variant += [] if intrinsic else ["cotan"]
            fns["ours" + (f" ({', '.join(variant)})" if variant else "")] = solver.distance
    V, F = _arrays(mesh)
    if "potpourri3d" in peers:
        pp3d = peers["potpourri3d"]
        fns[PP_DEFAULT] = pp3d.MeshHeatMethodDistanceSolver(V, F, t_coef=tc).compute_distance
        fns[PP_PLAIN] = pp3d.MeshHeatMethodDistanceSolver(V, F, t_coef=tc, use_robust=False).compute_distance
    if "igl" in peers:
        igl = peers["igl"]
        data = igl.HeatGeodesicsData()
        igl.heat_geodesics_precompute(V, F, HeatGeodesics(mesh, t_coef=tc, intrinsic_delaunay=False).t, data)
        fns["libigl"] = lambda s, data=data: igl.heat_geodesics_solve(data, np.array([s], dtype=np.int64))
    return fns


def run_accuracy(cfg, peers, log):
    notes = []
    sweep = SWEEP["quick" if cfg.accuracy == "quick" else "full"]
    cases = accuracy_cases(cfg, peers, notes)
    for note in notes:
        log(note)
    result = {"sweep": list(sweep), "notes": notes, "cases": {}}
    for name, mesh, exact, reference, srcs in cases:
        t0 = time.perf_counter()
        exacts = {s: exact(s) for s in srcs}
        entry = {"n_vertices": mesh.n_vertices, "n_faces": mesh.n_faces, "closed": bool(mesh.is_closed()),
                 "reference": reference, "sources": [int(s) for s in srcs], "methods": {}}
        for tc in sweep:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    fns = _methods(mesh, tc, peers)
                except Exception as exc:      # pragma: no cover - reported, never raised
                    entry.setdefault("errors", []).append(f"t_coef={tc:g}: {type(exc).__name__}: {exc}")
                    continue
                for label, fn in fns.items():
                    rec = {"mean": [], "max": [], "error": None}
                    for s in srcs:
                        try:
                            mean, mx = _errors(fn(int(s)), exacts[s])
                        except Exception as exc:
                            rec["error"] = f"{type(exc).__name__}: {exc}"[:300]
                            mean = mx = float("nan")
                        rec["mean"].append(mean)
                        rec["max"].append(mx)
                    vals = np.array(rec["mean"])
                    ok = np.isfinite(vals)
                    # a source where the method raised or returned non-finite values is a failure of the
                    # method: no mean over the others stands for the row (mean_of_succeeded is information)
                    rec["n_sources"] = int(vals.size)
                    rec["failed_sources"] = int((~ok).sum())
                    complete = bool(ok.all()) and vals.size > 0
                    rec["mean_of_mean"] = float(vals.mean()) if complete else None
                    rec["max_of_max"] = float(np.max(rec["max"])) if complete else None
                    rec["mean_of_succeeded"] = float(vals[ok].mean()) if ok.any() else None
                    entry["methods"].setdefault(label, {})[tc_key(tc)] = rec
        result["cases"][name] = entry
        log(f"accuracy {name} (V = {mesh.n_vertices}, {len(srcs)} sources): "
            + ", ".join(f"{k} {100 * v['1']['mean_of_mean']:.2f}%" if v["1"]["mean_of_mean"] is not None else
                        f"{k} failed on {v['1']['failed_sources']}/{v['1']['n_sources']} sources"
                        for k, v in entry["methods"].items() if "1" in v)
            + f"  [{time.perf_counter() - t0:.1f} s]")
    return result


# ---------------------------------------------------------------------------------------------
# correctness at 750k vertices
# ---------------------------------------------------------------------------------------------

#: a distance field counts as correct when both are within this fraction of max d_exact
CORRECT_MEAN = 0.03
CORRECT_MAX_D = 0.03


def check_750k(cfg, peers, log, level=4, n_sources=4):
    """Spot subdivided 4x (749,570 vertices) against exact distances on the original vertices.

    Midpoint subdivision keeps the surface and the original vertex ids, so
    the exact polyhedral distance between original vertices is the one
    computed by pygeodesic on the 2,930-vertex spot.  Every run here is a
    single cold run (precompute times included for information).
    """
    spot = DATA / "spot.obj"
    if not spot.exists():
        return {"skipped": f"{spot} not found"}
    if "pygeodesic" not in peers:
        return {"skipped": "pygeodesic not installed (exact reference)"}
    base = he.read_mesh(spot)
    n0 = base.n_vertices
    alg = peers["pygeodesic"].PyGeodesicAlgorithmExact(*_arrays(base))
    rng = np.random.default_rng(3)
    sources = [0] + rng.choice(np.arange(1, n0), n_sources, replace=False).tolist()
    exact = {s: np.asarray(alg.geodesicDistances(np.array([s]))[0]) for s in sources}
    t0 = time.perf_counter()
    mesh = shapes.subdivide(base, level)
    V, F = _arrays(mesh)
    out = {"mesh": f"spot x{level}", "n_vertices": mesh.n_vertices, "n_faces": mesh.n_faces,
           "compared_on": n0, "sources": sources, "implementations": {},
           "criterion": {"mean": CORRECT_MEAN, "max_d": CORRECT_MAX_D}}
    log(f"750k check: spot x{level}, V = {mesh.n_vertices} ({time.perf_counter() - t0:.1f} s to subdivide)")

    def evaluate(label, make, query):
        rec = {"per_source": {}, "error": None}
        t = time.perf_counter()
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                solver = make()
        except Exception as exc:
            rec["error"] = f"{type(exc).__name__}: {exc}"[:400]
            out["implementations"][label] = rec
            return
        rec["precompute_s"] = time.perf_counter() - t
        for s in sources:
            item = {}
            t = time.perf_counter()
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    d = np.asarray(query(solver, s), dtype=float)
            except HeatUnderflowError as exc:
                item["raised"] = f"HeatUnderflowError: {str(exc)[:200]}"
            except Exception as exc:
                item["raised"] = f"{type(exc).__name__}: {str(exc)[:200]}"
            else:
                item["solve_s"] = time.perf_counter() - t
                de = exact[s]
                d0 = d[:n0]
                finite = np.isfinite(d0)
                item["nonfinite"] = int((~finite).sum())
                if finite.all():
                    e = np.abs(d0 - de)
                    item["mean"] = float(e.mean() / de.max())
                    item["max"] = float(e.max() / de.max())
                    item["max_d"] = float(d0.max())
                    item["max_d_exact"] = float(de.max())
                    item["correct"] = bool(item["mean"] <= CORRECT_MEAN
                                           and abs(item["max_d"] / item["max_d_exact"] - 1) <= CORRECT_MAX_D)
                else:
                    item["correct"] = False
            rec["per_source"][str(s)] = item
        del solver
        out["implementations"][label] = rec
        ok = sum(1 for v in rec["per_source"].values() if v.get("correct"))
        log(f"  {label}: precompute {rec['precompute_s']:.1f} s, correct on {ok}/{len(sources)} sources")

    evaluate("ours (t_coef=1)", lambda: HeatGeodesics(mesh).precompute(), lambda h, s: h.distance(s))
    ours = out["implementations"]["ours (t_coef=1)"]["per_source"]
    if any("raised" in v for v in ours.values()):
        evaluate("ours (t_coef=4)", lambda: HeatGeodesics(mesh, t_coef=4.0).precompute(), lambda h, s: h.distance(s))
    if "potpourri3d" in peers:
        pp3d = peers["potpourri3d"]
        evaluate("potpourri3d", lambda: pp3d.MeshHeatMethodDistanceSolver(V, F), lambda h, s: h.compute_distance(s))
    if "igl" in peers:
        igl = peers["igl"]
        t = HeatGeodesics(mesh, intrinsic_delaunay=False).t     # libigl's own t = h^2 (h of the mesh)

        def igl_make():
            data = igl.HeatGeodesicsData()
            igl.heat_geodesics_precompute(V, F, t, data)
            return data
        evaluate("libigl", igl_make, lambda data, s: igl.heat_geodesics_solve(data, np.array([s], dtype=np.int64)))
    out["elapsed_s"] = time.perf_counter() - t0
    return out
