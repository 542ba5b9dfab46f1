"""The accuracy battery of the heat method: ours (default and every documented switch) against the peers.

Run alone with ``python -m benchmarks --stage accuracy`` (a few minutes) or
``python benchmarks/bench_accuracy.py [--quick] [--json PATH]``.

Every mesh gets exact polyhedral distances from pygeodesic (MMP,
``PyGeodesicAlgorithmExact``) from ``N_SOURCES`` sources chosen by
farthest-point sampling on the exact distances (interior vertices only, the
first one nearest the centroid). The error of one distance field is
``mean_i |d_i - d*_i| / max d*``; a row gives its mean and its worst value
over the sources, for

* ours: ``HeatGeodesics(mesh)`` (the default rule) and each documented
  switch (``intrinsic_delaunay=False``, every ``boundary``, ``t_coef`` 0.5 / 1
  / 2, ``mass="voronoi"``, and ``refine=True`` once :class:`HeatGeodesics`
  accepts it);
* potpourri3d: ``MeshHeatMethodDistanceSolver(V, F)`` (its default robust mode);
* libigl: ``heat_geodesics_precompute(V, F, h^2)`` / ``heat_geodesics_solve``
  (h the mesh's mean edge length, its defaults otherwise).

A method that raises or returns a non-finite value on a source fails that
mesh. Meshes: spot and bunnyhead (with ../shared/data), and generated ones of
several kinds and resolutions (:data:`KINDS`), built here from seeds:
higher genus (:func:`halfedge.shapes.pretzel`), thin tori, obtuse and sliver
triangles, random irregular remeshes of spheres and tori, noise-perturbed
surfaces, several boundary loops, scanned-like patches (Poisson-disk samples,
Delaunay, a ragged alpha-shape boundary, holes, normal noise).
"""

from __future__ import annotations

import inspect
import sys
import time
import warnings
from pathlib import Path

import numpy as np
from scipy.spatial import ConvexHull, Delaunay
from scipy.stats import qmc

if __package__ in (None, ""):                     # python benchmarks/bench_accuracy.py
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import halfedge as he
import halfedge.operators as ops
from halfedge import shapes
from halfedge.solvers import HeatGeodesics
from halfedge.solvers.heat import SHIFTS, curvature_variation, default_settings, default_shift

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data"

#: sources per mesh (farthest-point sampling)
N_SOURCES = 10
#: per-source noise: a source where the default is worse than the better peer by more than this
#: fraction counts as a per-source loss
SOURCE_NOISE = 0.02

DEFAULT = "ours (default)"
PP = "potpourri3d"
IGL = "libigl"


# ---------------------------------------------------------------------------------------------
# battery-only mesh generators
# ---------------------------------------------------------------------------------------------

def _orient_outward(V, F):
    n = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    flip = (n * (V[F].mean(1) - V.mean(0))).sum(1) < 0
    F = F.copy()
    F[flip] = F[flip][:, ::-1]
    return F


def random_sphere(n, seed, jittered=False):
    """Convex hull of n points on the unit sphere: uniform random (slivers) or a jittered Fibonacci set."""
    rng = np.random.default_rng(seed)
    if jittered:
        i = np.arange(n) + 0.5
        z = 1 - 2 * i / n
        phi = np.pi * (1 + 5 ** 0.5) * i
        P = np.column_stack([np.sqrt(1 - z ** 2) * np.cos(phi), np.sqrt(1 - z ** 2) * np.sin(phi), z])
        P += rng.normal(scale=0.3 * np.sqrt(4 * np.pi / n), size=P.shape)
    else:
        P = rng.normal(size=(n, 3))
    P /= np.linalg.norm(P, axis=1, keepdims=True)
    return he.SurfaceMesh(P, _orient_outward(P, ConvexHull(P).simplices))


def _periodic_delaunay(uv, box):
    """Delaunay triangles of points of the unit square, periodic in both directions, in the metric ``box``."""
    n = len(uv)
    shifts = np.array([(i, j) for i in (-1, 0, 1) for j in (-1, 0, 1)], float)
    P = ((uv[None] + shifts[:, None]) * np.asarray(box)).reshape(-1, 2)
    tri = Delaunay(P)
    c = P[tri.simplices].mean(1)
    keep = (c[:, 0] >= 0) & (c[:, 0] < box[0]) & (c[:, 1] >= 0) & (c[:, 1] < box[1])
    a = P[tri.simplices[keep]]
    S = tri.simplices[keep] % n
    cross = ((a[:, 1, 0] - a[:, 0, 0]) * (a[:, 2, 1] - a[:, 0, 1])
             - (a[:, 1, 1] - a[:, 0, 1]) * (a[:, 2, 0] - a[:, 0, 0]))
    S[cross < 0] = S[cross < 0][:, ::-1]
    return S


def random_torus(n, major, minor, seed, poisson=True):
    """A torus remeshed from n random points: Poisson-disk (irregular valence) or uniform (slivers)."""
    aspect = minor / major
    if poisson:
        eng = qmc.PoissonDisk(d=2, radius=0.8 * np.sqrt(aspect / n), seed=seed, l_bounds=[0, 0],
                              u_bounds=[1, aspect])
        uv = eng.fill_space()
        uv[:, 1] /= aspect
    else:
        rng = np.random.default_rng(seed)
        kept = []
        while sum(len(k) for k in kept) < n:           # area-uniform: density R + r cos v
            c = rng.random((2 * n, 2))
            kept.append(c[rng.random(2 * n) < (major + minor * np.cos(2 * np.pi * c[:, 1])) / (major + minor)])
        uv = np.concatenate(kept)[:n]
    F = _periodic_delaunay(uv, (1.0, aspect))
    u, v = 2 * np.pi * uv[:, 0], 2 * np.pi * uv[:, 1]
    rho = major + minor * np.cos(v)
    V = np.stack([rho * np.cos(u), rho * np.sin(u), minor * np.sin(v)], 1)
    n_ = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    centre = np.stack([major * np.cos(u), major * np.sin(u), 0 * u], 1)
    if (((V[F].mean(1) - centre[F].mean(1)) * n_).sum(1) < 0).mean() > 0.5:
        F = F[:, ::-1]
    return he.SurfaceMesh(V, F)


def perturbed(mesh, sigma, seed):
    """Vertices moved along their normals by N(0, (sigma h)^2), h the mean edge length."""
    V = np.asarray(mesh.positions, float)
    ev = mesh.ev_indices()
    h = np.linalg.norm(V[ev[:, 1]] - V[ev[:, 0]], axis=1).mean()
    N = np.asarray(ops.vertex_normals(mesh))
    rng = np.random.default_rng(seed)
    return mesh.with_positions(V + N * rng.normal(scale=sigma * h, size=(len(V), 1)))


def jittered_grid(n, amount, seed):
    """``shapes.grid(n, n)`` with interior vertices moved by up to ``amount`` cells (no fold-over below 0.5)."""
    g = shapes.grid(n, n)
    V = np.array(g.positions)
    inner = ~np.asarray(g.boundary_vertex_mask())
    V[inner, :2] += np.random.default_rng(seed).uniform(-amount, amount, (inner.sum(), 2)) / n
    return he.SurfaceMesh(V, g.fv_indices())


def sheared_grid(n, shear=2.0):
    """``shapes.grid(n, n)`` with ``x += shear y``: flat, convex, 116-degree triangles."""
    g = shapes.grid(n, n)
    V = np.array(g.positions)
    V[:, 0] += shear * V[:, 1]
    return he.SurfaceMesh(V, g.fv_indices())


def sliver_strip(n, seed):
    """A flat strip of slivers: a 2-row grid of n columns whose middle row is pulled towards the edges."""
    rng = np.random.default_rng(seed)
    g = shapes.grid(n, 4, width=float(n), height=1.0)
    V = np.array(g.positions)
    row = np.round(V[:, 1] * 4).astype(int)
    mid = (row == 2) & (V[:, 0] > 0) & (V[:, 0] < n)
    V[mid, 1] += rng.choice([-1, 1], mid.sum()) * 0.22
    return he.SurfaceMesh(V, g.fv_indices())


def _compact(V, F):
    used = np.unique(F)
    remap = -np.ones(len(V), int)
    remap[used] = np.arange(used.size)
    return V[used], remap[F]


def _drop_pinched(F, n):
    """Remove faces at vertices where the boundary passes twice (pinched), until there is none."""
    for _ in range(100):
        m = he.SurfaceMesh(np.zeros((n, 3)), F)
        tails = np.asarray(m.halfedge_tail)[np.asarray(m.boundary_halfedge_mask())]
        bad = np.flatnonzero(np.bincount(tails, minlength=n) > 1)
        if bad.size == 0:
            return F
        F = F[~np.isin(F, bad).any(1)]
    return F


def scanned_patch(n, seed, holes=0, noise=0.15, ragged=0.25, surface="bumps"):
    """A scanned-like patch: Poisson-disk samples of a ragged disk, Delaunay, alpha-shape boundary, holes,
    lifted to a bumpy height field or a sphere cap, with normal noise (irregular valence, ragged boundary)."""
    rng = np.random.default_rng(seed)
    radius = 0.9 * np.sqrt(1.0 / n)
    P = (qmc.PoissonDisk(d=2, radius=radius / 2.2, seed=seed).fill_space() - 0.5) * 2.2
    theta = np.arctan2(P[:, 1], P[:, 0])
    k = np.arange(1, 6)
    amp, phase = rng.normal(size=5) * ragged / k, rng.random(5) * 2 * np.pi
    P = P[np.linalg.norm(P, axis=1) < 1.0 + (amp * np.cos(k * theta[:, None] + phase)).sum(1)]
    S = Delaunay(P).simplices
    a = P[S]
    cross = ((a[:, 1, 0] - a[:, 0, 0]) * (a[:, 2, 1] - a[:, 0, 1])
             - (a[:, 1, 1] - a[:, 0, 1]) * (a[:, 2, 0] - a[:, 0, 0]))
    S[cross < 0] = S[cross < 0][:, ::-1]
    la, lb, lc = (np.linalg.norm(a[:, i] - a[:, j], axis=1) for i, j in ((1, 2), (2, 0), (0, 1)))
    keep = la * lb * lc / (2 * np.abs(cross) + 1e-300) < 2.0 * radius      # circumradius: the alpha shape
    centres = a.mean(1)
    for c, r in zip(rng.uniform(-0.6, 0.6, (holes, 2)), rng.uniform(0.08, 0.16, holes)):
        keep &= np.linalg.norm(centres - c, axis=1) > r
    P, S = _compact(P, _drop_pinched(S[keep], len(P)))
    if surface == "bumps":
        V = np.column_stack([P, 0.25 * np.sin(2.5 * P[:, 0]) * np.cos(2.0 * P[:, 1]) + 0.15 * P[:, 0] ** 2])
    else:                                                                   # a sphere cap (stereographic)
        q = P / 1.6
        d = 1 + (q ** 2).sum(1)
        V = 1.2 * np.column_stack([2 * q[:, 0] / d, 2 * q[:, 1] / d, (1 - (q ** 2).sum(1)) / d])
    labels = np.asarray(he.SurfaceMesh(V, S).connected_components())
    S = S[labels[S[:, 0]] == np.bincount(labels).argmax()]                  # the largest component
    mesh = he.SurfaceMesh(*_compact(V, S))
    return perturbed(mesh, noise, seed + 1) if noise else mesh


def _real(name, noise=None, seed=0, subdivided=0):
    def build():
        path = DATA / f"{name}.obj"
        if not path.exists():
            return None
        mesh = he.read_mesh(path)
        for _ in range(subdivided):
            mesh = shapes.subdivide(mesh)
        return perturbed(mesh, noise, seed) if noise else mesh
    return build


#: (name, kind, builder): the battery. ``QUICK`` is the sample of the tests and of ``--quick``.
KINDS = [
    ("spot", "real", _real("spot")),
    ("bunnyhead", "real, boundary", _real("bunnyhead")),
    ("spot, subdivided", "real, finer", _real("spot", subdivided=1)),
    ("spot, noise 0.2h", "noise", _real("spot", 0.2, 1)),
    ("bunnyhead, noise 0.2h", "noise, boundary", _real("bunnyhead", 0.2, 2)),
    ("pretzel genus 2", "genus 2", lambda: shapes.pretzel(2, levels=2)),
    ("pretzel genus 2, fine", "genus 2", lambda: shapes.pretzel(2, levels=3)),
    ("pretzel genus 3", "genus 3", lambda: shapes.pretzel(3, levels=2)),
    ("pretzel genus 3, fine", "genus 3", lambda: shapes.pretzel(3, levels=3)),
    ("thin torus 64x8", "thin torus", lambda: shapes.torus(64, 8, 1.0, 0.1)),
    ("thin torus 128x12", "thin torus", lambda: shapes.torus(128, 12, 1.0, 0.08)),
    ("torus 96x48", "torus, fine", lambda: shapes.torus(96, 48)),
    ("torus, noise 0.2h", "noise", lambda: perturbed(shapes.torus(64, 32, 1.0, 0.4), 0.2, 3)),
    ("icosphere(4), noise 0.3h", "noise", lambda: perturbed(shapes.icosphere(4), 0.3, 4)),
    ("random torus (Poisson disk)", "irregular remesh", lambda: random_torus(1500, 1.0, 0.3, 0)),
    ("random torus (uniform)", "irregular remesh, slivers", lambda: random_torus(1500, 1.0, 0.3, 1, poisson=False)),
    ("random thin torus", "irregular remesh, thin torus", lambda: random_torus(3000, 1.0, 0.1, 2)),
    ("random sphere 1k (uniform)", "irregular remesh, slivers", lambda: random_sphere(1000, 0)),
    ("random sphere 4k (uniform)", "irregular remesh, slivers", lambda: random_sphere(4000, 1)),
    ("jittered sphere 2k", "irregular remesh", lambda: random_sphere(2000, 2, jittered=True)),
    ("sheared grid 30", "obtuse", lambda: sheared_grid(30)),
    ("sheared grid 60", "obtuse", lambda: sheared_grid(60)),
    ("jittered grid 30", "obtuse, slivers", lambda: jittered_grid(30, 0.25, 0)),
    ("jittered grid 60", "obtuse, slivers", lambda: jittered_grid(60, 0.25, 1)),
    ("sliver strip", "slivers", lambda: sliver_strip(40, 0)),
    ("grid 30", "regular, boundary", lambda: shapes.grid(30, 30)),
    ("disk 16", "regular, boundary", lambda: shapes.disk(16)),
    ("cylinder 24x3, needles", "slivers, 2 loops", lambda: shapes.cylinder(24, 3, 1.0, 4.0)),
    ("scan, bumps 2k", "scanned", lambda: scanned_patch(1000, 0)),
    ("scan, bumps 7k", "scanned", lambda: scanned_patch(3000, 1)),
    ("scan, bumps with holes", "scanned, 5 loops", lambda: scanned_patch(2000, 2, holes=4)),
    ("scan, sphere cap", "scanned", lambda: scanned_patch(1500, 3, surface="cap")),
    ("scan, cap with holes 8k", "scanned, several loops", lambda: scanned_patch(4000, 4, holes=5, surface="cap")),
]
QUICK = ("bunnyhead", "pretzel genus 2", "thin torus 64x8")


# ---------------------------------------------------------------------------------------------
# the battery
# ---------------------------------------------------------------------------------------------

def _arrays(mesh):
    return (np.ascontiguousarray(mesh.positions, dtype=np.float64),
            np.ascontiguousarray(mesh.fv_indices(), dtype=np.int64))


def mean_edge_length(mesh):
    V = np.asarray(mesh.positions)
    ev = mesh.ev_indices()
    return float(np.linalg.norm(V[ev[:, 1]] - V[ev[:, 0]], axis=1).mean())


def farthest_point_sources(mesh, exact_from, k=N_SOURCES):
    """k interior source vertices by farthest-point sampling on exact distances; returns (sources, exact)."""
    interior = ~np.asarray(mesh.boundary_vertex_mask())
    cand = np.flatnonzero(interior)
    P = np.asarray(mesh.positions)
    s = int(cand[np.argmin(np.linalg.norm(P[cand] - P.mean(0), axis=1))])
    sources, exact = [], {}
    nearest = np.full(mesh.n_vertices, np.inf)
    for _ in range(min(k, cand.size)):
        exact[s] = d = np.asarray(exact_from(s), dtype=float)
        sources.append(s)
        nearest = np.minimum(nearest, d)
        s = int(np.argmax(np.where(interior, nearest, -1.0)))
    return sources, exact


def mesh_properties(mesh):
    """What the default rule and the report look at: boundary, curvature variation, angles, valence."""
    ang = np.degrees(np.asarray(ops.corner_angles(mesh)))
    deg = np.asarray(mesh.vertex_degrees())[~np.asarray(mesh.boundary_vertex_mask())]
    return {"n_vertices": mesh.n_vertices, "n_faces": mesh.n_faces, "closed": bool(mesh.is_closed()),
            "boundary_loops": int(mesh.n_boundary_loops), "genus_or_chi": int(mesh.euler_characteristic()),
            "curvature_variation": curvature_variation(mesh), "min_angle": float(ang.min()),
            "max_angle": float(ang.max()), "obtuse_fraction": float((ang > 90).any(1).mean()),
            "valence_std": float(deg.std()) if deg.size else 0.0,
            "default": [*default_settings(mesh)[:2], default_shift(mesh)]}


def switches(mesh):
    """{label: HeatGeodesics keyword arguments}: the default and each documented switch."""
    out = {DEFAULT: {}, "ours (intrinsic_delaunay=False)": {"intrinsic_delaunay": False}}
    for tc in (0.5, 1.0, 2.0):
        out[f"ours (t_coef={tc:g})"] = {"t_coef": tc}
    if not mesh.is_closed():
        for bc in ("neumann", "average", "dirichlet"):
            out[f"ours (boundary={bc})"] = {"boundary": bc}
    out["ours (mass=voronoi)"] = {"mass": "voronoi"}
    for shift in SHIFTS:
        out[f"ours (shift={shift})"] = {"shift": shift}
    if "refine" in inspect.signature(HeatGeodesics).parameters:
        out["ours (refine=True)"] = {"refine": True}
    return out


def _error(d, exact):
    d = np.asarray(d, dtype=float)
    if d.shape != exact.shape or not np.isfinite(d).all():
        return float("nan")
    return float(np.abs(d - exact).mean() / exact.max())


def _methods(mesh, peers):
    """{label: (make, query)}: ours with each switch, potpourri3d and libigl (those installed)."""
    V, F = _arrays(mesh)
    fns = {label: (lambda kw=kw: HeatGeodesics(mesh, **kw), lambda solver, s: solver.distance(s))
           for label, kw in switches(mesh).items()}
    if "potpourri3d" in peers:
        pp3d = peers["potpourri3d"]
        fns[PP] = (lambda: pp3d.MeshHeatMethodDistanceSolver(V, F), lambda solver, s: solver.compute_distance(s))
    if "igl" in peers:
        igl = peers["igl"]

        def igl_make():
            data = igl.HeatGeodesicsData()
            igl.heat_geodesics_precompute(V, F, mean_edge_length(mesh) ** 2, data)
            return data
        fns[IGL] = (igl_make, lambda data, s: igl.heat_geodesics_solve(data, np.array([s], dtype=np.int64)))
    return fns


def evaluate_mesh(mesh, peers, n_sources=N_SOURCES):
    """One battery row: properties, sources and per-method per-source errors (a failure is NaN + message)."""
    V, F = _arrays(mesh)
    alg = peers["pygeodesic"].PyGeodesicAlgorithmExact(V, F)
    sources, exact = farthest_point_sources(mesh, lambda s: alg.geodesicDistances(np.array([s]))[0], n_sources)
    entry = dict(mesh_properties(mesh), sources=sources, methods={})
    for label, (make, query) in _methods(mesh, peers).items():
        rec = {"errors": [], "failure": None}
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                solver = make()
            except Exception as exc:
                solver, rec["failure"] = None, f"{type(exc).__name__}: {exc}"[:300]
            for s in sources:
                e = float("nan")
                if solver is not None:
                    try:
                        e = _error(query(solver, int(s)), exact[s])
                    except Exception as exc:
                        rec["failure"] = rec["failure"] or f"source {s}: {type(exc).__name__}: {exc}"[:300]
                rec["errors"].append(e)
        errors = np.array(rec["errors"])
        rec["failed_sources"] = int((~np.isfinite(errors)).sum())
        rec["mean"] = float(errors.mean()) if rec["failed_sources"] == 0 else None
        rec["worst"] = float(errors.max()) if rec["failed_sources"] == 0 else None
        entry["methods"][label] = rec
    entry["verdict"] = verdict(entry)
    return entry


def verdict(entry):
    """The default against the better peer: mesh mean (no slack) and per source (``SOURCE_NOISE``)."""
    m = entry["methods"]
    ours = m.get(DEFAULT)
    peers = [m[p] for p in (PP, IGL) if p in m]
    if ours is None or not peers:
        return {"status": "not measured"}
    ok_peers = [p for p in peers if p["mean"] is not None]
    if ours["mean"] is None:
        return {"status": "missed", "why": "ours failed"}
    best = min((p["mean"] for p in ok_peers), default=float("inf"))
    errs = np.array(ours["errors"])
    per_source = np.min([np.where(np.isfinite(p["errors"]), p["errors"], np.inf) for p in peers], axis=0)
    ratio = errs / per_source
    losses = int((ratio > 1 + SOURCE_NOISE).sum())
    return {"status": "met" if ours["mean"] <= best else "missed", "ratio": ours["mean"] / best,
            "best_peer": best, "worst_source_ratio": float(np.max(ratio)), "source_losses": losses}


def run_battery(peers, log=print, quick=False, names=None):
    """The accuracy battery: {"cases": {name: row}, "notes": [...], "summary": {...}}."""
    notes = []
    result = {"n_sources": N_SOURCES, "source_noise": SOURCE_NOISE, "notes": notes, "cases": {}}
    if "pygeodesic" not in peers:
        notes.append("pygeodesic not installed: no exact reference, no accuracy battery")
        return result
    kinds = [k for k in KINDS if (not quick or k[0] in QUICK) and (names is None or k[0] in names)]
    bar = None
    if sys.stderr.isatty():
        try:
            from tqdm import tqdm
            bar = tqdm(total=len(kinds), desc="accuracy battery", unit="mesh", file=sys.stderr, leave=False)
        except ImportError:
            pass
    for name, kind, build in kinds:
        t0 = time.perf_counter()
        mesh = build()
        if mesh is None:
            notes.append(f"{name}: {DATA} not found, row skipped")
            continue
        entry = evaluate_mesh(mesh, peers, 2 if quick else N_SOURCES)
        entry["kind"] = kind
        result["cases"][name] = entry
        v = entry["verdict"]
        line = (f"accuracy {name} (V = {mesh.n_vertices}): default {_pct(entry['methods'][DEFAULT]['mean'])}, "
                + ", ".join(f"{p} {_pct(entry['methods'][p]['mean'])}" for p in (PP, IGL) if p in entry["methods"])
                + f" -> {v['status']}  [{time.perf_counter() - t0:.1f} s]")
        (bar.write if bar is not None else log)(line)
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    rows = [e["verdict"] for e in result["cases"].values() if e["verdict"]["status"] != "not measured"]
    result["summary"] = {"meshes": len(rows), "met": sum(r["status"] == "met" for r in rows),
                         "source_losses": sum(r.get("source_losses", 0) for r in rows),
                         "sources": sum(len(e["sources"]) for e in result["cases"].values())}
    return result


def _pct(x):
    return "failed" if x is None else f"{100 * x:.3f}%"


def table(result, switch_columns=True):
    """The battery as Markdown lines: one row per mesh, ``mean / worst`` in % of max d*."""
    cases = result["cases"]
    if not cases:
        return []
    labels = []
    for e in cases.values():
        labels += [k for k in e["methods"] if k not in labels]
    ours = [k for k in labels if k.startswith("ours") and k != DEFAULT]
    cols = [DEFAULT] + [p for p in (PP, IGL) if p in labels] + (ours if switch_columns else [])
    head = ["mesh", "kind", "V", "rule", *cols, "default / best peer", "worst source ratio"]
    out = ["| " + " | ".join(head) + " |", "|---|---|---:|---|" + "---:|" * (len(head) - 4)]
    for name, e in cases.items():
        m, v = e["methods"], e["verdict"]
        rule = ", ".join(f"{x:g}" if isinstance(x, float) else str(x) for x in e["default"])
        cells = [name, e.get("kind", ""), f"{e['n_vertices']:,}", rule]
        for c in cols:
            r = m.get(c)
            if r is None:
                cells.append("-")
            elif r["mean"] is None:
                cells.append(f"**failed** ({r['failed_sources']}/{len(r['errors'])})")
            else:
                txt = f"{100 * r['mean']:.3f} / {100 * r['worst']:.2f}"
                cells.append(f"**{txt}**" if c == DEFAULT and v.get("status") == "met" else txt)
        if "ratio" in v:
            cells.append(f"{v['ratio']:.3f}" + ("" if v["status"] == "met" else " (missed)"))
            cells.append(f"{v['worst_source_ratio']:.2f}" + (f" ({v['source_losses']} > {1 + SOURCE_NOISE:g}x)"
                                                            if v["source_losses"] else ""))
        else:
            cells += [v.get("why", "-"), "-"]
        out.append("| " + " | ".join(cells) + " |")
    return out


def main(argv=None):
    import argparse
    import importlib
    import json
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help=f"only {', '.join(QUICK)}, 2 sources each")
    ap.add_argument("--mesh", action="append", help="only this battery mesh (repeatable)")
    ap.add_argument("--json", help="write the result as JSON here")
    args = ap.parse_args(argv)
    peers = {}
    for name in ("pygeodesic.geodesic", "potpourri3d", "igl"):
        try:
            peers[name.split(".")[0]] = importlib.import_module(name)
        except ImportError as exc:
            print(f"{name} not installed ({exc}): its column is skipped")
    result = run_battery(peers, quick=args.quick, names=args.mesh)
    print("\n".join(table(result)))
    print(result.get("summary"))
    if args.json:
        Path(args.json).write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
