"""One benchmark and accuracy report: every stage of pyhalfedge against its peers.

Run from the repository root::

    python -m benchmarks                          # --sizes small (a few minutes)
    python -m benchmarks --sizes medium --out docs   # the committed docs/benchmarks.md (~15-20 min)
    python -m benchmarks --sizes large            # adds timed heat rows at 750k vertices
    python -m benchmarks --quick                  # smoke test, well under two minutes
    python -m benchmarks --stage accuracy         # the accuracy battery alone (a few minutes)
    python -m benchmarks --stage fuzz --count 100000   # a long run of the IO mutation fuzzer
    python -m benchmarks --stage batch                 # halfedge.batch throughput against a plain loop

Meshes are generated here: icospheres (``shapes.icosphere(level)``, 20 * 4^level
faces: 1.3k .. 1.3M) for the core and operator stages, and spot subdivided
1-to-4 (``shapes.subdivide``: 2.9k, 11.7k, 46.8k, 187k, 750k vertices) for the
heat-method and Laplace stages, plus ../shared/data/spot.obj and bunnyhead.obj
(next to the repository) when present, and quad tori, quad spheres and
Catmull-Clark meshes (681-6,146 vertices) for the polygon heat stage.  For every mesh the stages run in this
process with ours and every installed peer timed *alternately*, round after
round, so that load from other jobs on the machine hits both sides alike.
Each time is the median of the rounds after one warm-up run (runs slower than
``--slow`` seconds are not warmed up: the first run counts, and the number of
runs is capped by ``--budget`` seconds per implementation and stage).

Same work as the peer: where a peer starts from arrays (libigl, gpytoolbox,
potpourri3d, robust_laplacian), our goal column is timed **from (V, F)**,
``SurfaceMesh(V, F)`` included; **on a built mesh** (a fresh
``SurfaceMesh(V, F)`` built before the timer starts, nothing derived cached)
is reported beside it.  Circulation is timed **cold** (the first traversal of
a fresh mesh, whatever the circulators build on first use included) and
warm; the mesh build on the natural vertex order and on a shuffled one.

Output (``--out DIR``, default ``benchmark-report``): ``DIR/benchmarks.md``
(tables with ratios, goals met / missed, accuracy tables), and
``DIR/benchmarks/`` with ``results.json`` (every raw time) and the PNG plots.
Peers that are not installed are skipped with a line saying so.
"""

from __future__ import annotations

import argparse
import datetime
import gc
import importlib
import importlib.metadata
import itertools
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
import warnings
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable

import numpy as np

import halfedge as he
from halfedge import operators as ops
from halfedge import shapes
from halfedge.solvers import HeatGeodesics, auto_backend, available_backends, solve_laplace

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data"

#: peer module -> (label in the report, distribution name for its version)
PEERS = {
    "openmesh": ("openmesh", "openmesh"),
    "igl": ("libigl", "libigl"),
    "potpourri3d": ("potpourri3d", "potpourri3d"),
    "gpytoolbox": ("gpytoolbox", "gpytoolbox"),
    "pygeodesic": ("pygeodesic", "pygeodesic"),
    "robust_laplacian": ("robust_laplacian", "robust-laplacian"),
    "pygel3d": ("pygel3d", "pygel3d"),
}

#: peer module -> the module actually imported (its API lives in a submodule)
PEER_MODULES = {"pygeodesic": "pygeodesic.geodesic", "pygel3d": "pygel3d.hmesh"}

#: seed of the vertex permutation of the shuffled build
SHUFFLE_SEED = 0

#: the scopes of our timings (the "group" of a contestant; a peer lists the groups it is compared with)
VF = "from (V, F)"            # SurfaceMesh(V, F) inside the timed region, as the peers that take arrays
BUILT = "on a built mesh"     # a fresh SurfaceMesh(V, F) built before the timer starts, nothing derived cached

#: stage key -> (title, size axis, what is timed)
STAGES = {
    "obj_read": ("OBJ read", "faces",
                 "ours: `halfedge.read_obj(path)` (parse + build the SurfaceMesh, the work of openmesh's "
                 "`read_trimesh`); ours (arrays): `halfedge.io.read_obj_arrays` (parse only, the work of libigl's "
                 "`read_triangle_mesh` and gpytoolbox's `read_mesh`, which return arrays). The files are "
                 "written by `write_obj` (full `repr` precision)."),
    "build": ("Mesh build from (V, F)", "faces",
              "ours: `SurfaceMesh(V, F)`; openmesh: `TriMesh(V, F)`; on the vertex order as generated "
              "(\"natural\") and on the same mesh with its vertex ids randomly permuted and the faces remapped "
              f"(\"shuffled\", seed {SHUFFLE_SEED}): a numpy build sorts the corners and is insensitive to the order, "
              "openmesh loses locality. The goal counts the worse of the two ratios."),
    "loop": ("Python loop over all vertex one-rings", "faces",
             "ours: `for v in range(n): for w in mesh.adjacent_vertices(v)`; openmesh: "
             "`for vh in m.vertices(): for wh in m.vv(vh)`. **Cold** (the goal): the first traversal of a "
             "fresh mesh built before the timer starts (ours `SurfaceMesh(V, F)`, openmesh `TriMesh(V, F)`), "
             "so whatever our circulators build on first use is timed; **warm**: the same mesh object every "
             "round, traversed once before timing."),
    "bulk": ("Bulk neighbourhood arrays (vv + vf)", "faces",
             "ours: `vv_indices()` + `vf_indices()` on a fresh `SurfaceMesh(V, F)` built before the timer "
             "starts (nothing cached); openmesh: `vv_indices()` + `vf_indices()` of a built `TriMesh`. "
             "Both on a built mesh."),
    "lm_voronoi": ("L + M (Voronoi mass), vectorized", "faces",
                   "ours: `cotan_laplacian(m)` + `mass_matrix(m, 'voronoi')`, **from (V, F)** (`m = "
                   "SurfaceMesh(V, F)` timed too: the work of the peers, which take arrays) and **on a built "
                   "mesh** (a fresh mesh built before the timer starts, nothing cached); libigl: `cotmatrix` + "
                   "`massmatrix(VORONOI)`; gpytoolbox: `cotangent_laplacian` + `massmatrix(type='voronoi')`."),
    "lm_barycentric": ("L + M (barycentric mass), vectorized", "faces",
                       "as above with the barycentric lumped mass (libigl `MASSMATRIX_TYPE_BARYCENTRIC`, "
                       "gpytoolbox `type='barycentric'`), from (V, F) and on a built mesh."),
    "lm_circulation": ("L + M (Voronoi mass) by circulation", "faces",
                       "ours: `cotan_laplacian(m, method='circulation')` + `mass_matrix(m, 'voronoi', "
                       "method='circulation')` (Python loops over the half-edges), from (V, F) and on a built "
                       "mesh, against libigl's C++ (small sizes only)."),
    "gradient": ("Gradient matrix", "faces",
                 "ours: `gradient_matrix(m)` from (V, F) and on a built mesh; libigl: `grad(V, F)`; "
                 "gpytoolbox: `grad(V, F)`."),
    "intrinsic": ("Intrinsic Delaunay cotan Laplacian", "faces",
                  "Two equal-work pairs. **Plain** (L only, exact lengths): ours `intrinsic_delaunay(m)"
                  ".laplacian()` against libigl `intrinsic_delaunay_cotmatrix(V, F)`. **Tufted + mollified** "
                  "(L and M): ours `T = intrinsic_delaunay(m, tufted=True, mollify_factor=1e-5)`, "
                  "`T.laplacian()`, `T.mass_matrix()` against robust_laplacian `mesh_laplacian(V, F)` at its "
                  "defaults (geometry-central: tufted cover, mollification 1e-5, L and M). Ours from (V, F) "
                  "(the build timed) and on a built mesh. The flip counts and the agreement of the tufted "
                  "pair are in the notes."),
    "heat_precompute": ("Heat method: precompute", "vertices",
                        "ours[b]: `HeatGeodesics(SurfaceMesh(V, F), backend=b).precompute()` **from (V, F)** "
                        "(mesh build, operator assembly from positions and every factorization) per installed "
                        "direct backend, and the default backend (`auto`) **on a built mesh** (`ours[default]`: a "
                        "fresh mesh built before the timer starts); potpourri3d: `MeshHeatMethodDistanceSolver(V, F)` (its defaults, "
                        "`use_robust=True`); libigl: `heat_geodesics_precompute(V, F, t)` with its own t = h^2 "
                        "(h of the mesh)."),
    "heat_source": ("Heat method: per-source solve", "vertices",
                    "On the prefactored solvers of the precompute stage (from (V, F)). ours: `solver.distance(s)`; "
                    "potpourri3d: `compute_distance(s)`; libigl: `heat_geodesics_solve(data, [s])`; one timed run "
                    "is 10 consecutive queries (random sources, cycled), reported per query: a user's loop over "
                    "sources."),
    "heat_source_cold": ("Heat method: one cold query", "vertices",
                         "The same calls as the per-source solve, one query per timed run right after the "
                         "harness's `gc.collect()`, which evicts the caches: what a single query costs "
                         "when nothing of the solver is cached (information, no goal)."),
    "heat_100": ("Heat method: 100 sources", "vertices",
                 "On the prefactored solvers. ours: `solver.distances(sources)` (many-right-hand-side solves); "
                 "potpourri3d and libigl: 100 separate single-source calls."),
    "refine_precompute": ("Heat method with refinement: precompute", "vertices",
                          "ours (refine=True): `HeatGeodesics(SurfaceMesh(V, F), refine=True).precompute()` "
                          "**from (V, F)** (mesh build, intrinsic Delaunay refinement with its defaults: angle "
                          "bound 25 degrees, size bound `max_circumradius='auto'`, then the operators and every "
                          "factorization on the refined triangulation) against the unrefined default "
                          "`HeatGeodesics(SurfaceMesh(V, F)).precompute()` from (V, F), alternated in the same "
                          "process: what refinement adds to the precompute."),
    "laplace": ("Laplace Dirichlet solve", "vertices",
                "ours: `solve_laplace(m, fixed, values)` (assembly + elimination + factor + solve) from (V, F) "
                "and on a built mesh; libigl: `harmonic(V, F, b, bc, 1)`. Fixed: the 2% lowest (value 0) and 2% "
                "highest (value 1) vertices along the longest bounding-box axis."),
}

NOTES: list = []   # notes raised while running the stages (shown in the report)

#: the accuracy battery (benchmarks/bench_accuracy.py): a stage of its own, no timing rows
ACCURACY = "accuracy"

#: the IO mutation fuzzer (benchmarks/bench_fuzz.py): a stage of its own, run only when asked for
FUZZ = "fuzz"

#: throughput of halfedge.batch (benchmarks/bench_batch.py): a stage of its own, run only when asked for
BATCH = "batch"

CORE = ("obj_read", "build", "loop", "bulk", "lm_voronoi", "lm_barycentric", "lm_circulation", "gradient",
        "intrinsic")
CHEAP = ("obj_read", "build", "loop", "bulk", "lm_voronoi", "lm_barycentric", "gradient", "intrinsic")
HEAT = ("heat_precompute", "heat_source", "heat_source_cold", "heat_100", "refine_precompute", "laplace")


# ---------------------------------------------------------------------------------------------
# configuration
# ---------------------------------------------------------------------------------------------

@dataclass
class Config:
    sizes: str
    ico_all: tuple            # icosphere levels with every core stage
    ico_cheap: tuple          # icosphere levels with the cheap core stages only
    spot_heat: tuple          # spot subdivision levels with the heat / Laplace stages
    bunnyhead: bool
    repeat: int
    slow: float
    budget: float
    n_sources: int
    n_batch: int = 100
    sheared: tuple = ()       # sheared grids (side n: 2 n^2 faces, many obtuse triangles) for "intrinsic"
    loop_max_faces: int = 400_000
    circulation_max_faces: int = 25_000
    check_750k: bool = False
    accuracy: str = "full"    # "full", "quick" or "none"
    profile: bool = True
    plots: bool = True
    stages: tuple = ()        # restrict to these stages (empty: all)
    geometry: tuple = ()      # icosphere levels with the geometry stages (benchmarks/bench_geometry.py)
    hemispheres: tuple = ()   # hemisphere levels (disks: the LSCM stage)
    polygon: str = "all"      # the polygon meshes of the polygon_heat stage: "all", "quick" (two) or "none"


PRESETS = {
    "quick": dict(ico_all=(2, 3), ico_cheap=(), spot_heat=(0,), bunnyhead=False, repeat=2, slow=1.0,
                  budget=1.5, n_sources=2, accuracy="quick", profile=False, sheared=(20,), geometry=(3,),
                  hemispheres=(3,), polygon="quick"),
    "small": dict(ico_all=(3, 4, 5, 6), ico_cheap=(), spot_heat=(0, 1, 2), bunnyhead=True, repeat=5,
                  slow=3.0, budget=8.0, n_sources=5, sheared=(50, 100, 224), geometry=(4, 5, 6),
                  hemispheres=(5, 6)),
    "medium": dict(ico_all=(3, 4, 5, 6, 7), ico_cheap=(8,), spot_heat=(0, 1, 2, 3), bunnyhead=True, repeat=5,
                   slow=3.0, budget=12.0, n_sources=5, check_750k=True, sheared=(50, 100, 224, 448, 708),
                   loop_max_faces=1_500_000, geometry=(5, 6, 7), hemispheres=(6, 7, 8)),
    "large": dict(ico_all=(3, 4, 5, 6, 7, 8), ico_cheap=(), spot_heat=(0, 1, 2, 3, 4), bunnyhead=True,
                  repeat=5, slow=3.0, budget=30.0, n_sources=5, check_750k=True, loop_max_faces=10 ** 9,
                  sheared=(50, 100, 224, 448, 708, 1000), geometry=(5, 6, 7, 8), hemispheres=(6, 7, 8)),
}


@dataclass
class Case:
    name: str
    family: str               # "icosphere", "spot" (subdivided spot), "bunnyhead", "sheared grid"
    level: int
    build: Callable[[], Any]
    stages: tuple
    path: Path | None = None  # an OBJ file on disk (real meshes); generated meshes are written to a temp dir


#: x += SHEAR * y on a unit grid: a parallelogram of triangles with 116-degree angles, half of
#: whose diagonals are not Delaunay (the obtuse mesh of the intrinsic stage and the accuracy set)
SHEAR = 2.0


def sheared_grid(n: int, shear: float = SHEAR):
    """``shapes.grid(n, n)`` with ``x += shear * y``: flat, convex, obtuse triangles."""
    grid = shapes.grid(n, n)
    V = np.array(grid.positions)
    V[:, 0] += shear * V[:, 1]
    return he.SurfaceMesh(V, grid.fv_indices())


def make_cases(cfg: Config) -> tuple[list[Case], list[str]]:
    """The meshes of a run, smallest first within each family, and notes about missing data."""
    notes = []
    cases = []
    for level in sorted(set(cfg.ico_all) | set(cfg.ico_cheap) | set(cfg.geometry)):
        stages = CORE if level in cfg.ico_all else CHEAP if level in cfg.ico_cheap else ()
        stages += GEOMETRY if level in cfg.geometry else ()
        cases.append(Case(f"icosphere({level})", "icosphere", level,
                          lambda level=level: shapes.icosphere(level), stages))
    for level in cfg.hemispheres:
        cases.append(Case(f"hemisphere({level})", "hemisphere", level,
                          lambda level=level: hemisphere(level), DISK))
    spot = DATA / "spot.obj"
    bunny = DATA / "bunnyhead.obj"
    if spot.exists():
        for level in cfg.spot_heat:
            name = "spot" if level == 0 else f"spot x{level}"
            stages = CORE + HEAT + GEOMETRY if level == 0 else HEAT
            cases.append(Case(name, "spot", level,
                              (lambda: he.read_mesh(spot)) if level == 0 else
                              (lambda level=level: shapes.subdivide(he.read_mesh(spot), level)),
                              stages, path=spot if level == 0 else None))
    else:
        notes.append(f"{spot} not found: the heat-method stages run on icospheres instead of subdivided spot, "
                     "and the spot accuracy rows are skipped.")
        for level in cfg.spot_heat:
            cases.append(Case(f"icosphere({level + 4}) [heat]", "icosphere-heat", level + 4,
                              lambda level=level: shapes.icosphere(level + 4), HEAT))
    if cfg.bunnyhead:
        if bunny.exists():
            cases.append(Case("bunnyhead", "bunnyhead", 0, lambda: he.read_mesh(bunny), CORE + HEAT + DISK,
                              path=bunny))
        else:
            notes.append(f"{bunny} not found: bunnyhead rows skipped.")
    for n in cfg.sheared:
        cases.append(Case(f"sheared grid {n}x{n}", "sheared grid", n, lambda n=n: sheared_grid(n), ("intrinsic",)))
    if cfg.polygon != "none":
        from .bench_polygon_heat import meshes
        for i, (name, mesh) in enumerate(meshes(cfg.polygon == "quick")):
            cases.append(Case(name, "polygon", i, lambda mesh=mesh: mesh, ("polygon_heat",)))
    if cfg.stages:
        for case in cases:
            case.stages = tuple(s for s in case.stages if s in cfg.stages)
        cases = [c for c in cases if c.stages]
    return cases, notes


# ---------------------------------------------------------------------------------------------
# peers and machine
# ---------------------------------------------------------------------------------------------

def load_peers(skip=()):
    """(modules, missing): installed peer modules by name, and a reason for each missing one."""
    peers, missing = {}, {}
    for name in PEERS:
        if name in skip or "all" in skip:
            missing[name] = "skipped (--skip-peers)"
            continue
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                module = importlib.import_module(PEER_MODULES.get(name, name))
        except Exception as exc:  # ImportError, OSError from a broken wheel, ...
            missing[name] = f"not installed ({type(exc).__name__}: {exc})"
        else:
            peers[name] = module
    return peers, missing


def _version(dist):
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return None


def machine_info() -> dict:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    try:
        nproc = len(os.sched_getaffinity(0))
    except AttributeError:
        nproc = os.cpu_count()
    mem = None
    try:
        with open("/proc/meminfo") as fh:
            for line in fh:
                if line.startswith("MemTotal"):
                    mem = round(int(line.split()[1]) / 2 ** 20, 1)
                    break
    except OSError:
        pass
    commit = None
    try:
        commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, capture_output=True,
                                text=True, timeout=10).stdout.strip() or None
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=REPO,
                               capture_output=True, text=True, timeout=10).stdout.strip()
        if commit and dirty:
            commit += " (with uncommitted changes)"
    except Exception:
        pass
    from halfedge.solvers import linear
    versions = {"python": platform.python_version()}
    for dist in ("numpy", "scipy", "pyhalfedge", "openmesh", "libigl", "potpourri3d", "gpytoolbox",
                 "pygeodesic", "pypardiso", "mkl", "cholespy", "qdldl", "pyamg", "matplotlib", "pygel3d",
                 "threadpoolctl"):
        versions[dist] = _version(dist)
    return {
        "date": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M UTC"),
        "cpu": cpu,
        "nproc": nproc,
        "machine": platform.machine(),
        "system": f"{platform.system()} {platform.release()}",
        "memory_gb": mem,
        "load_average_start": os.getloadavg()[0] if hasattr(os, "getloadavg") else None,
        "git": commit,
        "versions": versions,
        "backends": list(available_backends()),
        "auto_backend": linear.auto_backend(),                       # for large matrices
        "auto_backend_small": linear.auto_backend(1),                # below linear.AUTO_SMALL_N unknowns
        "auto_small_n": linear.AUTO_SMALL_N,
        "command": "python -m benchmarks " + " ".join(sys.argv[1:]),
    }


# ---------------------------------------------------------------------------------------------
# timing
# ---------------------------------------------------------------------------------------------

@dataclass
class Contestant:
    name: str
    run: Callable[[Any], Any]
    prepare: Callable[[], Any] | None = None   # untimed, before every run (e.g. a fresh mesh)
    keep: bool = False                         # keep the last result (e.g. a prefactored solver)
    peer: bool = False
    per_run: int = 1                           # operations per timed run: the record is per operation
    group: str | None = None                   # ours: the scope of the timing (VF, BUILT, "cold", ...)
    vs: tuple | None = None                    # a peer: the groups of ours it is compared with (None: all)


def _timed(contestant):
    arg = contestant.prepare() if contestant.prepare is not None else None
    gc.collect()
    c0, t0 = time.process_time(), time.perf_counter()
    out = contestant.run(arg)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    return wall / contestant.per_run, cpu / contestant.per_run, out


def interleave(contestants, repeat, slow, budget):
    """Time the contestants alternately; returns ({name: record}, {name: kept result}).

    One warm-up run each; then rounds in which every contestant runs once,
    until each has ``repeat`` timed runs.  A contestant whose warm-up took at
    least ``slow`` seconds keeps the warm-up as its first sample and gets at
    most ``budget / warm-up`` runs (at least one).  An exception is recorded
    and the contestant dropped, never raised.
    """
    records = {c.name: {"wall": [], "cpu": [], "warmup": None, "warmup_counted": False, "error": None}
               for c in contestants}
    kept, target, active = {}, {}, []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for c in contestants:
            rec = records[c.name]
            try:
                wall, cpu, out = _timed(c)
            except Exception as exc:
                rec["error"] = f"{type(exc).__name__}: {exc}"[:400]
                continue
            rec["warmup"] = wall
            if wall >= slow:
                rec["wall"].append(wall)
                rec["cpu"].append(cpu)
                rec["warmup_counted"] = True
            target[c.name] = max(1, min(repeat, int(budget // max(wall, 1e-9)))) if wall >= slow else repeat
            if c.keep:
                kept[c.name] = out
            del out
            active.append(c)
        while True:
            todo = [c for c in active if len(records[c.name]["wall"]) < target[c.name]
                    and records[c.name]["error"] is None]
            if not todo:
                break
            for c in todo:
                rec = records[c.name]
                if c.keep:
                    kept.pop(c.name, None)          # free the previous solver before building the next
                try:
                    wall, cpu, out = _timed(c)
                except Exception as exc:
                    rec["error"] = f"{type(exc).__name__}: {exc}"[:400]
                    continue
                rec["wall"].append(wall)
                rec["cpu"].append(cpu)
                if c.keep:
                    kept[c.name] = out
                del out
    for rec in records.values():
        rec["median"] = statistics.median(rec["wall"]) if rec["wall"] else None
        rec["cpu_median"] = statistics.median(rec["cpu"]) if rec["cpu"] else None
        rec["runs"] = len(rec["wall"])
    return records, kept


# ---------------------------------------------------------------------------------------------
# stages
# ---------------------------------------------------------------------------------------------

class Context:
    """One mesh and everything the stages share for it."""

    def __init__(self, case: Case, tmpdir: str, cfg: Config, peers: dict):
        self.case, self.cfg, self.peers, self.tmpdir = case, cfg, peers, tmpdir
        self.mesh = case.build()
        self.V = np.ascontiguousarray(self.mesh.positions, dtype=np.float64)
        self.F = np.ascontiguousarray(self.mesh.fv_indices(), dtype=np.int64)
        self._path = case.path
        self._om = None
        self.solvers = {}
        rng = np.random.default_rng(0)
        n = self.mesh.n_vertices
        self.singles = rng.choice(n, min(cfg.n_sources, n), replace=False).tolist()
        self.batch = rng.choice(n, min(cfg.n_batch, n), replace=False).tolist()
        # amg is iterative; qdldl is for small matrices only (one right-hand side per call; the heat
        # method's first query up to FIRST_USE_QDLDL_MAX_N unknowns, timed in the polygon_heat stage)
        backends = [b for b in available_backends() if b not in ("amg", "cholmod", "qdldl")]
        self.auto = auto_backend(n)           # what backend="auto" takes at this size
        self.backends = [self.auto] + [b for b in backends if b != self.auto]
        self.default_name = f"ours[{self.auto}]"
        self.t = HeatGeodesics(self.mesh, intrinsic_delaunay=False).t    # libigl's own t = h^2 (h of the mesh)

    @property
    def path(self) -> Path:
        if self._path is None:
            slug = "".join(ch if ch.isalnum() else "_" for ch in self.case.name)
            self._path = Path(self.tmpdir) / f"{slug}.obj"
            he.write_obj(self._path, self.mesh)
        return self._path

    def om_mesh(self):
        if self._om is None:
            self._om = self.peers["openmesh"].TriMesh(self.V, self.F)
        return self._om

    def fresh(self):
        """A new ``SurfaceMesh(V, F)``: nothing shared with another mesh object, nothing derived cached."""
        return he.SurfaceMesh(self.V, self.F)

    def shuffled(self):
        """(V, F) with the vertex ids randomly permuted (seed ``SHUFFLE_SEED``) and the faces remapped."""
        perm = np.random.default_rng(SHUFFLE_SEED).permutation(len(self.V))
        V = np.empty_like(self.V)
        V[perm] = self.V
        return V, np.ascontiguousarray(perm[self.F])

    def close(self):
        if self.case.path is None and self._path is not None:
            try:
                self._path.unlink()
            except OSError:
                pass
        self.solvers.clear()


def scoped(ctx, name, op, keep=False, scopes=(VF, BUILT), suffix=""):
    """Our contestants running ``op(mesh)`` from (V, F) (build timed) and on a built mesh (build untimed).

    ``name`` is the base name: ``"ours"`` gives ``"ours from (V, F)"`` and ``"ours on a built mesh"``;
    ``suffix`` extends the group (e.g. ``", tufted + mollified"``).
    """
    V, F = ctx.V, ctx.F
    out = []
    if VF in scopes:
        out.append(Contestant(f"{name} {VF}", lambda _: op(he.SurfaceMesh(V, F)), keep=keep, group=VF + suffix))
    if BUILT in scopes:
        out.append(Contestant(f"{name} {BUILT}", op, prepare=ctx.fresh, keep=keep, group=BUILT + suffix))
    return out


def stage_obj_read(ctx):
    path = ctx.path
    mesh, arrays = "parse + build", "parse only"
    out = [Contestant("ours", lambda _: he.read_obj(path), group=mesh),
           Contestant("ours (arrays)", lambda _: he.io.read_obj_arrays(path), group=arrays)]
    p = ctx.peers
    if "openmesh" in p:
        out.append(Contestant("openmesh", lambda _: p["openmesh"].read_trimesh(str(path)), peer=True, vs=(mesh,)))
    if "igl" in p:
        out.append(Contestant("libigl", lambda _: p["igl"].read_triangle_mesh(str(path)), peer=True,
                              vs=(mesh, arrays)))
    if "gpytoolbox" in p and _gpytoolbox_reader_works(p["gpytoolbox"], path):
        out.append(Contestant("gpytoolbox", lambda _: p["gpytoolbox"].read_mesh(str(path)), peer=True,
                              vs=(mesh, arrays)))
    return out


_GPY_READER = {}


def _gpytoolbox_reader_works(gpy, path):
    """gpytoolbox's C++ OBJ reader can fail on a locale problem of the machine: test it once."""
    if "ok" not in _GPY_READER:
        try:
            gpy.read_mesh(str(path))
            _GPY_READER["ok"] = True
        except Exception as exc:
            _GPY_READER["ok"] = False
            NOTES.append(f"gpytoolbox's OBJ reader fails on this machine ({type(exc).__name__}: {exc}): "
                         "no gpytoolbox column for OBJ read.")
    return _GPY_READER["ok"]


NATURAL, SHUFFLED = "natural order", "shuffled order"


def stage_build(ctx):
    V, F = ctx.V, ctx.F
    Vs, Fs = ctx.shuffled()
    out = [Contestant("ours", lambda _: he.SurfaceMesh(V, F), group=NATURAL),
           Contestant("ours (shuffled)", lambda _: he.SurfaceMesh(Vs, Fs), group=SHUFFLED)]
    if "openmesh" in ctx.peers:
        om = ctx.peers["openmesh"]
        out.append(Contestant("openmesh", lambda _: om.TriMesh(V, F), peer=True, vs=(NATURAL,)))
        out.append(Contestant("openmesh (shuffled)", lambda _: om.TriMesh(Vs, Fs), peer=True, vs=(SHUFFLED,)))
    return out


COLD, WARM = "cold", "warm"


def one_rings(mesh):
    """Our loop: every neighbour of every vertex through the circulator."""
    count = 0
    for v in range(mesh.n_vertices):
        for _w in mesh.adjacent_vertices(v):
            count += 1
    return count


def om_one_rings(m):
    """openmesh-python's loop: every neighbour of every vertex through ``vv``."""
    count = 0
    for vh in m.vertices():
        for _w in m.vv(vh):
            count += 1
    return count


def stage_loop(ctx):
    if ctx.mesh.n_faces > ctx.cfg.loop_max_faces:
        return []
    warm = ctx.fresh()
    one_rings(warm)                        # what the circulators build on first use, before any timing
    out = [Contestant("ours (cold)", one_rings, prepare=ctx.fresh, group=COLD),
           Contestant("ours (warm)", lambda _: one_rings(warm), group=WARM)]
    if "openmesh" in ctx.peers:
        om, V, F = ctx.peers["openmesh"], ctx.V, ctx.F
        m = ctx.om_mesh()
        om_one_rings(m)
        out.append(Contestant("openmesh (cold)", om_one_rings, prepare=lambda: om.TriMesh(V, F), peer=True,
                              vs=(COLD,)))
        out.append(Contestant("openmesh (warm)", lambda _: om_one_rings(m), peer=True, vs=(WARM,)))
    return out


def stage_bulk(ctx):
    out = [Contestant("ours", lambda m: (m.vv_indices(), m.vf_indices()), prepare=ctx.fresh, group=BUILT)]
    if "openmesh" in ctx.peers:
        m = ctx.om_mesh()
        out.append(Contestant("openmesh", lambda _: (m.vv_indices(), m.vf_indices()), peer=True))
    return out


def _stage_lm(ctx, kind, method="vectorized"):
    V, F, p = ctx.V, ctx.F, ctx.peers
    out = scoped(ctx, "ours", lambda m: (ops.cotan_laplacian(m, method=method),
                                         ops.mass_matrix(m, kind, method=method)))
    if "igl" in p:
        igl = p["igl"]
        mtype = igl.MASSMATRIX_TYPE_VORONOI if kind == "voronoi" else igl.MASSMATRIX_TYPE_BARYCENTRIC
        out.append(Contestant("libigl", lambda _: (igl.cotmatrix(V, F), igl.massmatrix(V, F, mtype)), peer=True))
    if "gpytoolbox" in p and method == "vectorized":
        gpy = p["gpytoolbox"]
        out.append(Contestant("gpytoolbox", lambda _: (gpy.cotangent_laplacian(V, F), gpy.massmatrix(V, F, type=kind)),
                              peer=True))
    return out


def stage_lm_voronoi(ctx):
    return _stage_lm(ctx, "voronoi")


def stage_lm_barycentric(ctx):
    return _stage_lm(ctx, "barycentric")


def stage_lm_circulation(ctx):
    if ctx.mesh.n_faces > ctx.cfg.circulation_max_faces:
        return []
    return _stage_lm(ctx, "voronoi", method="circulation")


def stage_gradient(ctx):
    V, F, p = ctx.V, ctx.F, ctx.peers
    out = scoped(ctx, "ours", ops.gradient_matrix)
    if "igl" in p:
        out.append(Contestant("libigl", lambda _: p["igl"].grad(V, F), peer=True))
    if "gpytoolbox" in p:
        out.append(Contestant("gpytoolbox", lambda _: p["gpytoolbox"].grad(V, F), peer=True))
    return out


def stage_heat_precompute(ctx, backends=None):
    """Ours per backend from (V, F) (kept for the query stages), the default one also on a built mesh."""
    V, F, p, t = ctx.V, ctx.F, ctx.peers, ctx.t
    out = []
    for b in (backends or ctx.backends):
        def op(m, b=b):
            return HeatGeodesics(m, backend=b).precompute()
        out += scoped(ctx, f"ours[{b}]", op, scopes=(VF,), keep=True)
        if b == ctx.auto:                  # one column across sizes: the backend changes with the size
            out += scoped(ctx, "ours[default]", op, scopes=(BUILT,))
    for c in out:
        if c.group == VF:
            c.name = c.name[:-len(VF) - 1]     # "ours[pardiso]": the solvers the query stages use
    if "potpourri3d" in p:
        pp3d = p["potpourri3d"]
        out.append(Contestant("potpourri3d", lambda _: pp3d.MeshHeatMethodDistanceSolver(V, F), keep=True, peer=True))
    if "igl" in p:
        igl = p["igl"]

        def igl_pre(_):
            data = igl.HeatGeodesicsData()
            igl.heat_geodesics_precompute(V, F, t, data)
            return data
        out.append(Contestant("libigl", igl_pre, keep=True, peer=True))
    return out


def _query(ctx, name, solver):
    """Single-source query function of a kept solver."""
    if name.startswith("ours"):
        return solver.distance
    if name == "potpourri3d":
        return solver.compute_distance
    igl = ctx.peers["igl"]
    return lambda s: igl.heat_geodesics_solve(solver, np.array([s], dtype=np.int64))


# consecutive queries per timed run of the per-source stage: a single query of a small mesh takes
# well under a millisecond, and timing it alone right after the harness's gc.collect() measures the
# refill of the caches that the collection evicted (stage heat_source_cold reports that)
QUERIES_PER_RUN = 10
PREFACTORED = "prefactored solver"


def stage_heat_source(ctx, per_run=QUERIES_PER_RUN):
    out = []
    for name, solver in ctx.solvers.items():
        query = _query(ctx, name, solver)
        sources = itertools.cycle(ctx.singles)

        def prepare(it=sources, k=per_run):
            return [next(it) for _ in range(k)]

        def run(batch, q=query):
            for s in batch:
                q(s)

        ours = name.startswith("ours")
        out.append(Contestant(name, run, prepare=prepare, peer=not ours, per_run=per_run,
                              group=PREFACTORED if ours else None))
    return out


def stage_heat_source_cold(ctx):
    return stage_heat_source(ctx, per_run=1)


def stage_heat_100(ctx):
    out = []
    batch = ctx.batch
    for name, solver in ctx.solvers.items():
        if name.startswith("ours"):
            out.append(Contestant(name, lambda _, s=solver: s.distances(batch), group=PREFACTORED))
        else:
            query = _query(ctx, name, solver)
            out.append(Contestant(name, lambda _, q=query: [q(s) for s in batch], peer=True))
    return out


#: the baseline of the refinement stage: our unrefined default (a "peer" of the table only in that the
#: refined precompute is divided by it)
UNREFINED = "unrefined default"


def stage_refine_precompute(ctx):
    """ours (refine=True) and the unrefined default, both from (V, F); the ratio is what refinement costs."""
    V, F = ctx.V, ctx.F
    return [Contestant("ours (refine=True)", lambda _: HeatGeodesics(he.SurfaceMesh(V, F), refine=True).precompute(),
                       group=VF),
            Contestant(UNREFINED, lambda _: HeatGeodesics(he.SurfaceMesh(V, F)).precompute(), peer=True)]


def laplace_problem(V):
    axis = int(np.argmax(V.max(axis=0) - V.min(axis=0)))
    order = np.argsort(V[:, axis], kind="stable")
    k = max(1, len(V) // 50)
    fixed = np.concatenate([order[:k], order[-k:]]).astype(np.int64)
    values = np.concatenate([np.zeros(k), np.ones(k)])
    return fixed, values


def stage_laplace(ctx):
    V, F, p = ctx.V, ctx.F, ctx.peers
    fixed, values = laplace_problem(V)
    out = scoped(ctx, "ours", lambda m: solve_laplace(m, fixed, values))
    if "igl" in p:
        bc = values[:, None].copy()
        out.append(Contestant("libigl", lambda _: p["igl"].harmonic(V, F, fixed, bc, 1), peer=True))
    return out


TUFTED = ", tufted + mollified"
MOLLIFY = 1e-5     # robust_laplacian.mesh_laplacian's default mollify_factor


def _tufted_lm(m):
    from halfedge.intrinsic import intrinsic_delaunay
    triangulation = intrinsic_delaunay(m, tufted=True, mollify_factor=MOLLIFY)
    return triangulation.laplacian(), triangulation.mass_matrix()


def stage_intrinsic(ctx):
    from halfedge.intrinsic import intrinsic_delaunay
    V, F, p = ctx.V, ctx.F, ctx.peers
    plain = intrinsic_delaunay(ctx.mesh).n_flips
    tufted = intrinsic_delaunay(ctx.mesh, tufted=True, mollify_factor=MOLLIFY).n_flips
    NOTES.append(f"{ctx.case.name} ({ctx.mesh.n_faces} faces): the intrinsic Delaunay triangulation takes "
                 f"{plain} flips (tufted cover, mollified: {tufted})")
    out = scoped(ctx, "ours", lambda m: intrinsic_delaunay(m).laplacian())
    out += scoped(ctx, "ours (tufted, mollified)", _tufted_lm, suffix=TUFTED)
    out[2].keep = True                     # compared with robust_laplacian's result after the stage
    plain_groups, tufted_groups = (VF, BUILT), (VF + TUFTED, BUILT + TUFTED)
    if "igl" in p:
        out.append(Contestant("libigl", lambda _: p["igl"].intrinsic_delaunay_cotmatrix(V, F), peer=True,
                              vs=plain_groups))
    if "robust_laplacian" in p:
        out.append(Contestant("robust_laplacian", lambda _: p["robust_laplacian"].mesh_laplacian(V, F), peer=True,
                              vs=tufted_groups, keep=True))
    return out


def _relative_difference(a, b):
    scale = abs(b).max()
    return float(abs(a - b).max() / scale) if scale else float(abs(a - b).max())


def agreement_note(stage, ctx, kept):
    """A note on whether the equal-work pairs of ``stage`` computed the same thing (from their kept results)."""
    if stage != "intrinsic":
        return None
    ours = kept.get(f"ours (tufted, mollified) {VF}")
    theirs = kept.get("robust_laplacian")
    if ours is None or theirs is None:
        return None
    try:
        dl, dm = (_relative_difference(a, b) for a, b in zip(ours, theirs))
    except Exception as exc:             # shapes differ, ...: say so
        return f"{ctx.case.name}: ours (tufted, mollified) and robust_laplacian could not be compared ({exc})"
    return (f"{ctx.case.name}: ours (tufted, mollified) against robust_laplacian.mesh_laplacian: max |dL| / max |L| "
            f"= {dl:.1e}, max |dM| / max |M| = {dm:.1e}")


STAGE_FUNCS = {
    "obj_read": stage_obj_read, "build": stage_build, "loop": stage_loop, "bulk": stage_bulk,
    "lm_voronoi": stage_lm_voronoi, "lm_barycentric": stage_lm_barycentric,
    "lm_circulation": stage_lm_circulation, "gradient": stage_gradient,
    "heat_precompute": stage_heat_precompute, "heat_source": stage_heat_source,
    "heat_source_cold": stage_heat_source_cold,
    "heat_100": stage_heat_100, "refine_precompute": stage_refine_precompute, "laplace": stage_laplace,
    "intrinsic": stage_intrinsic,
}


# the neighbouring practicals' stages: curvature, smoothing, LSCM, spectrum (benchmarks/bench_geometry.py)
from .bench_geometry import DISK, GEOMETRY, GEOMETRY_FUNCS, GEOMETRY_STAGES, hemisphere  # noqa: E402

STAGES.update(GEOMETRY_STAGES)
STAGE_FUNCS.update(GEOMETRY_FUNCS)

# heat geodesics on polygon meshes (benchmarks/bench_polygon_heat.py)
from .bench_polygon_heat import POLYGON_FUNCS, POLYGON_STAGES  # noqa: E402

STAGES.update(POLYGON_STAGES)
STAGE_FUNCS.update(POLYGON_FUNCS)


def row_groups(contestants, ctx):
    """(group of each of ours, groups each peer is compared with, primary of each group in order)."""
    group = {c.name: c.group for c in contestants if not c.peer}
    vs = {c.name: (list(c.vs) if c.vs is not None else None) for c in contestants if c.peer}
    scopes = {}
    for c in contestants:
        if not c.peer and c.group not in scopes:
            scopes[c.group] = c.name
    for g in scopes:                       # the heat method: the default backend is the group's primary
        for c in contestants:
            if not c.peer and c.group == g and c.name.startswith(ctx.default_name):
                scopes[g] = c.name
                break
    return group, vs, scopes


def run_case(case, cfg, peers, tmpdir, log):
    """Every stage of one mesh; returns the result rows."""
    ctx = Context(case, tmpdir, cfg, peers)
    rows = []
    log(f"{case.name}: V = {ctx.mesh.n_vertices}, F = {ctx.mesh.n_faces}")
    try:
        for stage in case.stages:
            contestants = STAGE_FUNCS[stage](ctx)
            if not contestants:
                continue
            repeat = cfg.repeat
            if stage in ("heat_source", "heat_source_cold"):
                repeat = max(cfg.repeat, 2 * len(ctx.singles))
            t0 = time.perf_counter()
            records, kept = interleave(contestants, repeat, cfg.slow, cfg.budget)
            if stage == "heat_precompute":
                ctx.solvers = {name: kept[name] for c in contestants for name in [c.name]
                               if name in kept and (c.peer or c.group == VF)}
            else:
                note = agreement_note(stage, ctx, kept)
                if note:
                    NOTES.append(note)
            del kept
            group, vs, scopes = row_groups(contestants, ctx)
            row = {"case": case.name, "family": case.family, "level": case.level, "stage": stage,
                   "n_vertices": ctx.mesh.n_vertices, "n_faces": ctx.mesh.n_faces,
                   "primary": next(iter(scopes.values())), "scopes": scopes, "group": group, "vs": vs,
                   "peers": [c.name for c in contestants if c.peer],
                   "ours": [c.name for c in contestants if not c.peer],
                   "contestants": records}
            rows.append(row)
            summary = ", ".join(f"{k} {fmt_time(r['median'])}" if r["median"] is not None else f"{k} failed"
                                for k, r in records.items())
            log(f"  {stage:16s} {summary}  [{time.perf_counter() - t0:.1f} s]")
    finally:
        ctx.close()
    return rows


def fmt_time(x):
    if x is None or not np.isfinite(x):
        return "-"
    if x >= 100:
        return f"{x:.0f} s"
    if x >= 10:
        return f"{x:.1f} s"
    if x >= 1:
        return f"{x:.2f} s"
    if x >= 0.01:
        return f"{x * 1e3:.0f} ms"
    if x >= 0.001:
        return f"{x * 1e3:.1f} ms"
    return f"{x * 1e3:.2f} ms"


# ---------------------------------------------------------------------------------------------
# main
# ---------------------------------------------------------------------------------------------

def parse_args(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.split("\n\n")[0],
                                 epilog="\n\n".join(__doc__.split("\n\n")[1:]),
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", choices=["small", "medium", "large"], default="small",
                    help="mesh-size preset (default small; the committed report uses medium)")
    ap.add_argument("--quick", action="store_true", help="smoke test: tiny meshes, 2 rounds, < 2 minutes")
    ap.add_argument("--out", default="benchmark-report",
                    help="output folder: DIR/benchmarks.md and DIR/benchmarks/ (plots, results.json)")
    ap.add_argument("--repeat", type=int, help="timed rounds per stage after the warm-up")
    ap.add_argument("--budget", type=float, help="seconds per implementation and stage for slow runs")
    ap.add_argument("--stages", help="comma list of stages to run (default all but fuzz and batch): "
                    + ", ".join([*STAGES, ACCURACY, FUZZ, BATCH]))
    ap.add_argument("--stage", action="append", default=[], metavar="STAGE",
                    help="a stage to run (repeatable; with --stages, the union): e.g. --stage accuracy")
    ap.add_argument("--count", type=int, default=100_000, metavar="N",
                    help="mutants read by the fuzz stage (default 100000)")
    ap.add_argument("--seed", type=int, default=0, help="random seed of the fuzz stage (default 0)")
    ap.add_argument("--skip-peers", default="", help="comma list of peers to leave out (or 'all'): "
                    + ", ".join(PEERS))
    ap.add_argument("--no-accuracy", action="store_true", help="skip the accuracy tables")
    ap.add_argument("--no-750k", action="store_true", help="skip the 750k-vertex correctness check")
    ap.add_argument("--no-profile", action="store_true", help="do not profile the stages of missed goals")
    ap.add_argument("--no-plots", action="store_true", help="skip the matplotlib plots")
    ap.add_argument("--render-only", action="store_true",
                    help="no measurement: re-render DIR/benchmarks.md and the plots from DIR/benchmarks/results.json")
    return ap.parse_args(argv)


def make_config(args) -> Config:
    name = "quick" if args.quick else args.sizes
    cfg = Config(sizes=name, **PRESETS[name])
    if args.repeat:
        cfg.repeat = args.repeat
    if args.budget:
        cfg.budget = args.budget
    chosen = [s for s in (args.stages or "").split(",") if s] + list(args.stage)
    if chosen:
        unknown = set(chosen) - set(STAGES) - {ACCURACY, FUZZ, BATCH}
        if unknown:
            raise SystemExit(f"unknown stage(s) {sorted(unknown)}; "
                             f"choose from {', '.join([*STAGES, ACCURACY, FUZZ, BATCH])}")
        cfg.stages = tuple(dict.fromkeys(chosen))
    if args.no_accuracy:
        cfg.accuracy = "none"
    if args.no_750k:
        cfg.check_750k = False
    if args.no_profile:
        cfg.profile = False
    if args.no_plots:
        cfg.plots = False
    return cfg


def progress_bar(total, desc):
    """A tqdm bar on stderr when it is a terminal and tqdm is installed, else None (log lines only)."""
    if not sys.stderr.isatty():
        return None
    try:
        from tqdm import tqdm
    except ImportError:
        return None
    return tqdm(total=total, desc=desc, unit="mesh", file=sys.stderr, leave=False)


def main(argv=None):
    from . import accuracy as acc
    from . import report

    args = parse_args(argv)
    if args.render_only:
        return render_only(Path(args.out))
    cfg = make_config(args)
    start = time.perf_counter()

    progress = {"bar": None}

    def log(msg):
        line = f"[{time.perf_counter() - start:7.1f} s] {msg}"
        if progress["bar"] is not None:
            progress["bar"].write(line)
        else:
            print(line, flush=True)

    if FUZZ in cfg.stages:
        from . import bench_fuzz

        if args.count < 1:
            raise SystemExit(f"--count must be at least 1, got {args.count}")
        result = bench_fuzz.run_fuzz(args.count, args.seed, log)
        path = bench_fuzz.write_fuzz_report(Path(args.out), result)
        log(f"fuzz report written to {path}")
        cfg.stages = tuple(s for s in cfg.stages if s != FUZZ)
        if not cfg.stages:
            return path
    if BATCH in cfg.stages:
        from . import bench_batch

        result = bench_batch.main(["--rounds", str(max(3, cfg.repeat))])
        path = bench_batch.write_batch_report(Path(args.out), result)
        log(f"batch throughput report written to {path}")
        cfg.stages = tuple(s for s in cfg.stages if s != BATCH)
        if not cfg.stages:
            return path
    peers, missing = load_peers(tuple(s for s in args.skip_peers.split(",") if s))
    meta = machine_info()
    meta["preset"] = cfg.sizes
    meta["config"] = {k: v for k, v in cfg.__dict__.items()}
    meta["missing_peers"] = {PEERS[k][0]: v for k, v in missing.items()}
    log(f"pyhalfedge benchmarks, preset {cfg.sizes}: {meta['cpu']}, {meta['nproc']} cpus, "
        f"peers {', '.join(PEERS[k][0] for k in peers) or 'none'}")
    for name, why in missing.items():
        log(f"peer {PEERS[name][0]} {why}: its columns are skipped")
    cases, notes = make_cases(cfg)
    for note in notes:
        log(note)
    rows = []
    progress["bar"] = progress_bar(len(cases), "meshes")
    with tempfile.TemporaryDirectory(prefix="halfedge-bench-") as tmpdir:
        for case in cases:
            rows += run_case(case, cfg, peers, tmpdir, log)
            if progress["bar"] is not None:
                progress["bar"].update(1)
    if progress["bar"] is not None:
        progress["bar"].close()
        progress["bar"] = None
    for note in NOTES:
        log(note)
    meta["notes"] = notes + NOTES
    accuracy = None
    if cfg.accuracy != "none" and (not cfg.stages or ACCURACY in cfg.stages):
        from . import bench_accuracy
        accuracy = acc.run_accuracy(cfg, peers, log) if not cfg.stages else {"sweep": [], "notes": [], "cases": {}}
        accuracy["battery"] = bench_accuracy.run_battery(peers, log, quick=cfg.accuracy == "quick")
    check = acc.check_750k(cfg, peers, log) if (cfg.check_750k and not cfg.stages) else None
    meta["load_average_end"] = os.getloadavg()[0] if hasattr(os, "getloadavg") else None
    goals = report.evaluate_goals(rows, accuracy, check, meta)
    profiles = report.profile_missed(goals, cases, cfg, peers, log) if cfg.profile else {}
    meta["elapsed_s"] = round(time.perf_counter() - start, 1)
    md = report.write_report(Path(args.out), meta, cfg, rows, accuracy, check, goals, profiles, log)
    log(f"report written to {md}")
    return md


def render_only(out: Path):
    """Rebuild the report (goals re-evaluated, plots redrawn) from a previous run's results.json."""
    import json

    from . import report

    data = json.loads((out / "benchmarks" / "results.json").read_text())
    if any("scopes" not in r for r in data["rows"]):
        raise SystemExit(f"{out}/benchmarks/results.json was written by an older harness (no timing scopes): "
                         "run the benchmarks again")
    meta = data["meta"]
    cfg = Config(**meta["config"])
    goals = report.evaluate_goals(data["rows"], data["accuracy"], data["check_750k"], meta)
    md = report.write_report(out, meta, cfg, data["rows"], data["accuracy"], data["check_750k"], goals,
                             data.get("profiles") or {}, print)
    print(f"report re-rendered: {md}")
    return md


if __name__ == "__main__":
    main()
