"""``halfedge geodesics MESH``: questions 10-12, geodesic distance by the heat method."""

from __future__ import annotations

import time

import numpy as np

from .common import (DEFAULT_CLOSED, add_heat_arguments, camera_vertices, check_sources, farthest_sources, fmt_count,
                     fmt_seconds, load_mesh, make_solver, save_fields, source_positions)
from .viewer import Viewer

NAME = "geodesics"
HELP = "Q10-12: geodesic distance by the heat method (timings, isolines picture, interactive source picking)"
DESCRIPTION = """\
Questions 10-12: the heat method (halfedge.solvers.HeatGeodesics).
  1. heat:     (M + t L) u = delta_sources
  2. X = -grad u / |grad u|
  3. Poisson:  L phi = -div(X) / 2, shifted to 0 at the sources (by default
     fit on their one rings, except on closed meshes of varying curvature).
Everything that does not depend on the source is built once: the
factorizations of M + tL and L. Changing the source (Q12) changes only the
right-hand side: the command times a second query from another vertex to
show it. --each computes one field per source (a batch of right-hand
sides); without it the sources form one set (distance to the nearest).
--refine runs on the intrinsic Delaunay refinement of the mesh (inserted
vertices until every angle is at least --min-angle, for coarse meshes of
slivers): it prints the insertions and the timings, and the picture shows
the distance at the mesh's own vertices.

Picture: the distance with polyscope's stripes, sources in orange.
--show opens polyscope: click the mesh to move the source (shift-click
adds one), slider for t_coef (refactorizes), toggles for u / X / div X /
distance. Without MESH: a torus.
"""


def add_arguments(p) -> None:
    add_heat_arguments(p)
    p.add_argument("--each", action="store_true",
                   help="one distance field per source (many right-hand sides at once) instead of one set")
    p.add_argument("--farthest", type=int, default=None, metavar="K",
                   help="use K well-spread sources instead: the first --source (a vertex), then each next vertex "
                        "farthest from those chosen (by the heat distance, the factorizations reused)")


def distance_quantity(surface, d, name: str = "distance", enabled: bool = True) -> None:
    """Register a distance with stripes (polyscope's distance-quantity look, viridis colours)."""
    finite = np.isfinite(d)
    top = float(d[finite].max()) if finite.any() else 1.0
    surface.add_scalar_quantity(name, np.where(finite, d, top), enabled=enabled, cmap="viridis",
                                vminmax=(0.0, top or 1.0), isolines_enabled=True, isoline_style="stripe",
                                isoline_period=(top or 1.0) / 16, isoline_darkness=0.55)


def other_vertex(mesh, d) -> int:
    """A second source for the Q12 timing: the vertex farthest from the first (by the computed distance)."""
    finite = np.where(np.isfinite(d), d, -1.0)
    return int(np.argmax(finite))


def compute(mesh, args, log) -> dict:
    """Distances of ``halfedge geodesics`` (what it prints, with the same messages on ``log``).

    Parameters
    ----------
    mesh : halfedge.SurfaceMesh
        The mesh.
    args : argparse.Namespace
        The command's options (``--source``, ``--each``, the heat options of
        :func:`~halfedge.apps.common.add_heat_arguments`).
    log : halfedge.apps.common.Log
        Where the messages and the stage timings go (``log.timings``).

    Returns
    -------
    dict
        ``distance`` (the field), ``solver``, ``sources``, ``extra`` (the
        arrays ``--save`` writes besides the distance) and ``summary``, the
        printed numbers as scalars (what ``halfedge batch geodesics`` stores).

    Examples
    --------
    >>> import argparse
    >>> from halfedge import shapes
    >>> from halfedge.apps.common import Log
    >>> from halfedge.apps.cli import build_parser
    >>> args = build_parser().parse_args(["geodesics", "--no-screenshot"])
    >>> r = compute(shapes.icosphere(2), args, Log(0))
    >>> r["summary"]["distance_max"] > 3.0
    True
    """
    sources = check_sources(mesh, args.source)
    solver = make_solver(mesh, args, log)
    if getattr(args, "farthest", None):
        if args.farthest < 1:
            raise ValueError(f"--farthest {args.farthest}: need at least 1 source")
        if not isinstance(sources[0], (int, np.integer)):
            raise ValueError("--farthest starts from a vertex: the first --source must be a vertex id")
        with log.stage(f"{args.farthest} farthest-point sources from vertex {sources[0]}", key="farthest"):
            sources = farthest_sources(solver, int(sources[0]), args.farthest)
        log.info(f"  sources: {' '.join(map(str, sources))}")
    extra = {}
    if args.each and len(sources) > 1:
        start = time.perf_counter()
        fields = []
        batch = 16
        chunks = [sources[i:i + batch] for i in range(0, len(sources), batch)]
        for chunk in log.progress(chunks, desc="distance fields"):
            fields.append(solver.distances(chunk))
        D = np.vstack(fields)
        elapsed = time.perf_counter() - start
        log.timings["distance"] = elapsed
        log.info(f"{len(sources)} distance fields (one per source) ... {fmt_seconds(elapsed)} "
                 f"({fmt_seconds(elapsed / len(sources))} per source, factorizations reused)")
        d = D.min(axis=0)
        extra["distances"] = D
        extra["sources"] = np.array(sources)
    else:
        listed = " ".join(map(str, sources))
        with log.stage(f"distance from source(s) {listed} (solves only: the factorizations are reused)",
                       key="distance"):
            d = solver.distance(sources)
    finite = np.isfinite(d)
    far = int(np.argmax(np.where(finite, d, -1)))
    log.info(f"  distance: max {d[finite].max():.4g} at vertex {far}"
             f"{'' if finite.all() else f', {fmt_count((~finite).sum())} unreachable vertices (inf)'}")
    v2 = other_vertex(mesh, d)
    with log.stage(f"Q12: new source (vertex {v2}): only the right-hand side changes", key="second"):
        solver.distance(v2)
    fac, second = log.timings.get("factorize", 0.0), log.timings.get("second", 0.0)
    if second > 0:
        log.info(f"  the factorization ({fmt_seconds(fac)}) is reused: a new source costs "
                 f"{fmt_seconds(second)} ({fac / second:.0f}x less than factorizing again)")
    summary = {"sources": " ".join(map(str, sources)), "distance_max": float(d[finite].max()),
               "distance_max_vertex": far, "distance_mean": float(d[finite].mean()),
               "distance_median": float(np.median(d[finite])), "unreachable_vertices": int((~finite).sum()),
               "second_source": v2}
    summary.update({f"seconds_{key}": float(log.timings[key])
                    for key in ("assemble", "factorize", "farthest", "distance", "second") if key in log.timings})
    return {"distance": d, "solver": solver, "sources": sources, "extra": extra, "summary": summary}


def run(args, log) -> int:
    mesh, name, up = load_mesh(args.mesh, DEFAULT_CLOSED, log)
    r = compute(mesh, args, log)
    d, solver, sources, extra = r["distance"], r["solver"], r["sources"], r["extra"]
    if args.save:
        save_fields(args.save, mesh, log, vertex={"distance": d}, extra=extra)
    if not args.no_screenshot or args.show:
        viewer = Viewer.from_args(args, log, up)
        state = draw(viewer, mesh, d, sources, smooth=True)
        if args.show:
            viewer.set_gui(make_gui(viewer, solver, state, args, log))
        viewer.finish(args, "geodesics.png")
    return 0


def draw(viewer, mesh, d, sources, smooth: bool = True) -> dict:
    viewer.layout(mesh, azimuth=viewer.azimuth_facing(mesh, camera_vertices(mesh, sources)))
    s = viewer.surface("mesh", mesh, smooth=smooth)
    distance_quantity(s, d)
    viewer.points("sources", source_positions(mesh, sources), radius=0.006)
    viewer.frame()
    return {"surface": s, "sources": list(sources), "distance": d}


def make_gui(viewer, solver, state, args, log):
    """The ImGui panel of ``--show``: pick sources by clicking, t_coef slider, field toggles."""
    ps, psim = viewer.ps, viewer.psim
    mesh = solver.mesh
    surface = state["surface"]
    surface.set_selection_mode("vertices_only")
    ui = {"t_coef": float(solver.t_coef), "solver": solver, "show": {"distance": True, "u": False,
                                                                   "X": False, "div X": False},
          "message": "click a vertex to move the source, shift-click to add one", "last_pick": None}

    def recompute():
        srcs = state["sources"]
        start = time.perf_counter()
        sol = ui["solver"]
        d = sol.distance(srcs)
        distance_quantity(surface, d, enabled=ui["show"]["distance"])
        if ui["show"]["u"] or ui["show"]["X"] or ui["show"]["div X"]:
            surface.add_scalar_quantity("u", sol.heat(srcs), enabled=ui["show"]["u"], cmap="inferno")
            surface.add_vector_quantity("X", sol.normalized_gradient(srcs), defined_on="faces",
                                        enabled=ui["show"]["X"], color=(0.1, 0.25, 0.75))
            div = sol.divergence_of_x(srcs)
            m = float(np.percentile(np.abs(div), 99)) or 1.0
            surface.add_scalar_quantity("div X", div, enabled=ui["show"]["div X"], cmap="coolwarm", vminmax=(-m, m))
        viewer.points("sources", source_positions(mesh, srcs), radius=0.006)
        ui["message"] = f"sources {srcs}: {fmt_seconds(time.perf_counter() - start)} (factorization reused)"

    def gui():
        psim.TextUnformatted("Heat method geodesics")
        psim.TextUnformatted(ui["message"])
        changed, value = psim.SliderFloat("t_coef", ui["t_coef"], 0.05, 50.0)
        if changed:
            ui["t_coef"] = value
        if psim.Button("refactorize with this t_coef"):
            start = time.perf_counter()
            ui["solver"] = type(solver)(mesh, t_coef=ui["t_coef"], boundary=solver.boundary, shift=solver.shift,
                                        backend=args.solver,
                                        intrinsic_delaunay=solver.intrinsic_delaunay, refine=solver.refine,
                                        min_angle=args.min_angle)
            ui["solver"].precompute()
            fac = time.perf_counter() - start
            try:
                recompute()
                ui["message"] = f"t_coef {ui['t_coef']:.3g}: factorized in {fmt_seconds(fac)}"
            except ArithmeticError as exc:
                ui["message"] = f"t_coef {ui['t_coef']:.3g}: {exc}"
        for key in ("distance", "u", "X", "div X"):
            changed, on = psim.Checkbox(key, ui["show"][key])
            if changed:
                ui["show"][key] = on
                recompute()
        if ps.have_selection():
            pick = ps.get_selection()
            data = pick.structure_data
            if pick.is_hit and pick.structure_name == "mesh" and data.get("element_type") == "vertex":
                v = int(data["index"])
                if v != ui["last_pick"]:
                    ui["last_pick"] = v
                    if psim.GetIO().KeyShift:
                        if v not in state["sources"]:
                            state["sources"].append(v)
                    else:
                        state["sources"] = [v]
                    recompute()
                    log.info(f"picked vertex {v}: {ui['message']}")   # one line per pick, for scripts and tests
    return gui
