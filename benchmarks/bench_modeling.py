"""Benchmark: halfedge.modeling against libigl, PyGEL3D (and the issue's goals).

Stages, each on meshes generated from ../shared/data (spot.obj, bunnyhead.obj):

* **subdivision**: ``loop_subdivide`` against ``igl.loop`` and PyGEL3D's
  ``loop_subdivide``; ``catmull_clark`` against ``hmesh.cc_subdivide``;
  ``sqrt3_subdivide`` against ``hmesh.root3_subdivide`` (one level, spot and
  spot after one and two Loop levels: 5.9k, 23k, 94k faces). Ours and libigl
  are timed from (V, F) (``SurfaceMesh(V, F)`` included); PyGEL3D from its
  ``Manifold`` (built before the timer: its subdividers work in place, on a copy).
* **decimation**: spot after two Loop levels (93.7k faces) to 10% (9.4k faces,
  or ``--target``): ``decimate`` against ``igl.decimate`` (shortest edge),
  ``igl.qslim`` (quadrics) and ``hmesh.quadric_simplify``; symmetric Hausdorff
  distance to the input (``igl.hausdorff``) for each. Goals: Hausdorff at most
  1.1x ``igl.qslim``'s, time at most 1.0x ``igl.decimate``'s.
* **remeshing**: spot and bunnyhead to their mean edge length: share of edges
  within [0.8, 1.33] L, smallest angle, Hausdorff / L (goals 90%, 20 degrees, 0.2);
  beside it PyGEL3D's nearest tools chained (it has no isotropic remesher:
  ``gel_remesh_tools``), for time and quality.
* **hole filling**: bunnyhead: ours (triangulate, refine, fair) against
  ``hmesh.close_holes`` (one polygon per hole, then triangulated).

Ours and each peer are timed *alternately*, round after round, so that load
from other jobs hits both alike; each time is the median of ``--runs`` rounds
after one warm-up. Peers that are not installed are skipped with a line.

Usage::

    python benchmarks/bench_modeling.py [--runs 5] [--quick] [--json results.json]
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data"
sys.path.insert(0, str(REPO))

import halfedge as he  # noqa: E402
from halfedge import modeling  # noqa: E402


def _optional(name):
    try:
        return __import__(name, fromlist=["_"])
    except Exception as exc:          # ImportError, or a missing shared library
        print(f"  ({name} not available: {type(exc).__name__}: {exc}; its columns are skipped)")
        return None


def alternate(contestants: dict, runs: int) -> dict:
    """{name: median seconds}: each callable run once to warm up, then ``runs`` rounds, one of each per round."""
    times = {name: [] for name in contestants}
    for fn in contestants.values():
        fn()
    for _ in range(runs):
        for name, fn in contestants.items():
            start = time.perf_counter()
            fn()
            times[name].append(time.perf_counter() - start)
    return {name: statistics.median(t) for name, t in times.items()}


def arrays(mesh):
    return np.ascontiguousarray(mesh.positions, dtype=np.float64), np.ascontiguousarray(mesh.fv_indices(), np.int64)


def gel_arrays(m):
    """(V, F) of a PyGEL3D Manifold (compacted first); polygons are fanned into triangles."""
    m.cleanup()
    V = np.asarray(m.positions(), dtype=np.float64)
    tris = []
    for f in m.faces():
        c = list(m.circulate_face(f))
        tris += [(c[0], c[k], c[k + 1]) for k in range(1, len(c) - 1)]
    return V, np.asarray(tris, dtype=np.int64).reshape(-1, 3)


def table(title, header, rows):
    print(f"\n### {title}\n")
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for row in rows:
        print("| " + " | ".join(str(x) for x in row) + " |")


def bench_subdivision(meshes, igl, hmesh, runs, results):
    rows = []
    for name, mesh in meshes.items():
        V, F = arrays(mesh)
        c = {"ours loop": lambda: modeling.loop_subdivide(he.SurfaceMesh(V, F), 1),
             "ours catmull-clark": lambda: modeling.catmull_clark(he.SurfaceMesh(V, F), 1),
             "ours sqrt3": lambda: modeling.sqrt3_subdivide(he.SurfaceMesh(V, F), 1)}
        if igl is not None:
            c["igl.loop"] = lambda: igl.loop(V, F, 1)
        if hmesh is not None:
            base = hmesh.Manifold.from_triangles(V, F)
            for label, fn in (("pygel loop", hmesh.loop_subdivide), ("pygel cc", hmesh.cc_subdivide),
                              ("pygel root3", hmesh.root3_subdivide)):
                c[label] = (lambda fn=fn: fn(hmesh.Manifold(base)))
        t = alternate(c, runs)
        results.setdefault("subdivision", {})[name] = t
        err = ""
        if igl is not None:
            Vi, Fi = igl.loop(V, F, 1)
            ours = modeling.loop_subdivide(mesh, 1)
            same = np.array_equal(ours.fv_indices(), Fi)
            err = f"{np.abs(np.asarray(ours.positions) - Vi).max():.1e}{'' if same else ' (faces differ)'}"
        rows.append([name, f"{mesh.n_faces:,}", f"{t['ours loop'] * 1e3:.1f}",
                     f"{t['igl.loop'] * 1e3:.1f} ({t['igl.loop'] / t['ours loop']:.2f}x)" if "igl.loop" in t else "-",
                     f"{t['pygel loop'] * 1e3:.1f} ({t['pygel loop'] / t['ours loop']:.2f}x)" if "pygel loop" in t
                     else "-", err,
                     f"{t['ours catmull-clark'] * 1e3:.1f}",
                     f"{t['pygel cc'] * 1e3:.1f} ({t['pygel cc'] / t['ours catmull-clark']:.2f}x)" if "pygel cc" in t
                     else "-", f"{t['ours sqrt3'] * 1e3:.1f}",
                     f"{t['pygel root3'] * 1e3:.1f} ({t['pygel root3'] / t['ours sqrt3']:.2f}x)"
                     if "pygel root3" in t else "-"])
    table("Subdivision, one level (ms; peer time and peer / ours: above 1 we are faster)",
          ["mesh", "faces", "ours Loop", "igl.loop", "PyGEL3D loop", "max |ours - igl.loop|", "ours Catmull-Clark",
           "PyGEL3D cc", "ours sqrt3", "PyGEL3D root3"], rows)


def bench_decimation(mesh, fraction, igl, hmesh, runs, results):
    V, F = arrays(mesh)
    target = int(round(fraction * mesh.n_faces))
    c = {"ours": lambda: modeling.decimate(he.SurfaceMesh(V, F), target_faces=target)}
    if igl is not None:
        c["igl.decimate"] = lambda: igl.decimate(V, F, target)
        c["igl.qslim"] = lambda: igl.qslim(V, F, target)
    if hmesh is not None:
        keep = (target / 2 + 2) / mesh.n_vertices            # vertices of a closed genus-0 mesh with `target` faces
        c["pygel quadric_simplify"] = lambda: hmesh.quadric_simplify(hmesh.Manifold.from_triangles(V, F), keep)
    t = alternate(c, runs)
    outs = {"ours": arrays(modeling.decimate(mesh, target_faces=target)[0])}
    if igl is not None:
        outs["igl.decimate"] = tuple(np.ascontiguousarray(a) for a in igl.decimate(V, F, target)[:2])
        outs["igl.qslim"] = tuple(np.ascontiguousarray(a) for a in igl.qslim(V, F, target)[:2])
    if hmesh is not None:
        m = hmesh.Manifold.from_triangles(V, F)
        hmesh.quadric_simplify(m, (target / 2 + 2) / mesh.n_vertices)
        outs["pygel quadric_simplify"] = gel_arrays(m)
    ours_valid = modeling.mesh_quality(modeling.decimate(mesh, target_faces=target)[0])["valid"]
    rows, res = [], {}
    for name, (Vo, Fo) in outs.items():
        if igl is not None:
            h = float(igl.hausdorff(Vo, Fo.astype(np.int64), V, F))
        else:
            h = modeling.hausdorff_distance(he.SurfaceMesh(Vo, Fo), mesh)
            h = max(h)
        res[name] = {"seconds": t[name], "faces": int(len(Fo)), "hausdorff": h}
        rows.append([name, f"{len(Fo):,}", f"{t[name]:.3f}", f"{t[name] / t['ours']:.2f}", f"{h:.3g}"])
    results["decimation"] = res
    table(f"Decimation, {mesh.n_faces:,} -> {target:,} faces (s; peer / ours above 1: we are faster)",
          ["method", "faces", "seconds", "peer / ours", "Hausdorff to the input"], rows)
    if igl is not None:
        hq, ho = res["igl.qslim"]["hausdorff"], res["ours"]["hausdorff"]
        td, to = res["igl.decimate"]["seconds"], res["ours"]["seconds"]
        print(f"\n- Hausdorff: ours / igl.qslim = {ho / hq:.2f} (goal <= 1.1: {'met' if ho <= 1.1 * hq else 'missed'})")
        print(f"- time: ours / igl.decimate = {to / td:.2f} (goal <= 1.0: {'met' if to <= td else 'missed'})")
    print(f"- our output validates (manifold, oriented): {ours_valid}")


def gel_remesh_tools(hmesh, V, F, L, iterations=5):
    """PyGEL3D has no isotropic remesher; its nearest tools chained as Botsch and Kobbelt's loop (a Manifold).

    Per iteration: ``refine_edges`` above 4/3 L (then ``triangulate``: a split leaves a valence-two vertex),
    ``remove_needles`` below 4/5 L (it collapses only the short edge of needle triangles), ``optimize_valency``
    and ``maximize_min_angle`` (flips). It has no tangential relaxation or projection onto the input.
    """
    m = hmesh.Manifold.from_triangles(V, F)
    for _ in range(iterations):
        hmesh.refine_edges(m, 4 / 3 * L)
        hmesh.triangulate(m)
        hmesh.remove_needles(m, 0.8 * L / hmesh.average_edge_length(m))
        hmesh.optimize_valency(m)
        hmesh.maximize_min_angle(m)
    return m


def bench_remesh(meshes, runs, results, hmesh=None):
    rows = []
    for name, mesh in meshes.items():
        L = modeling.mesh_quality(mesh)["edge_length_mean"]
        V, F = arrays(mesh)
        c = {"ours": lambda: modeling.remesh(he.SurfaceMesh(V, F), target_edge_length=L)}
        outs = {"ours": modeling.remesh(mesh, target_edge_length=L)}
        if hmesh is not None:
            c["PyGEL3D tools"] = lambda: gel_remesh_tools(hmesh, V, F, L)
            outs["PyGEL3D tools"] = he.SurfaceMesh(*gel_arrays(gel_remesh_tools(hmesh, V, F, L)))
        t = alternate(c, runs)
        for method, out in outs.items():
            q = modeling.mesh_quality(out, reference=mesh, target_edge_length=L)
            results.setdefault("remesh", {}).setdefault(name, {})[method] = {"seconds": t[method], **{k: q[k] for k in (
                "faces", "edges_within_target", "min_angle_deg", "hausdorff", "valid", "genus")}}
            in_range = q["edges_within_target"]
            rows.append([name, method, f"{mesh.n_faces:,} -> {out.n_faces:,}", f"{t[method]:.2f}",
                         f"{100 * in_range:.1f}% ({'met' if in_range >= 0.9 else 'missed'})",
                         f"{q['min_angle_deg']:.1f} ({'met' if q['min_angle_deg'] >= 20 else 'missed'})",
                         f"{q['hausdorff'] / L:.3f} ({'met' if q['hausdorff'] < 0.2 * L else 'missed'})", q["valid"]])
    table("Isotropic remeshing to the mean edge length L, 5 iterations (from (V, F); PyGEL3D: its tools chained, "
          "see gel_remesh_tools)",
          ["mesh", "method", "faces", "seconds", "edges in [0.8, 1.33] L (goal 90%)", "min angle (goal 20)",
           "Hausdorff / L (goal 0.2)", "valid"], rows)


def bench_fill(mesh, hmesh, runs, results):
    V, F = arrays(mesh)
    c = {"ours": lambda: modeling.fill_holes(he.SurfaceMesh(V, F))}
    if hmesh is not None:
        c["pygel close_holes"] = lambda: hmesh.close_holes(hmesh.Manifold.from_triangles(V, F))
    t = alternate(c, runs)
    out = modeling.fill_holes(mesh)
    q = modeling.mesh_quality(out)
    results["fill_holes"] = {"seconds": t, "closed": q["closed"], "valid": q["valid"], "genus": q["genus"]}
    rows = [["ours (Liepa: triangulate, refine, fair)", f"{t['ours']:.3f}", q["closed"], q["valid"], q["genus"],
             f"{out.n_faces - mesh.n_faces:,}"]]
    if "pygel close_holes" in t:
        rows.append(["PyGEL3D close_holes (one polygon per hole)", f"{t['pygel close_holes']:.3f}", "-", "-", "-",
                     "1 polygon"])
    table(f"Hole filling, bunnyhead ({mesh.n_boundary_loops} loop)",
          ["method", "seconds", "closed", "valid", "genus", "new faces"], rows)


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--runs", type=int, default=5, help="timed rounds after one warm-up (default 5)")
    p.add_argument("--quick", action="store_true", help="smaller meshes and 2 rounds (a smoke test)")
    p.add_argument("--fraction", type=float, default=0.1, help="decimation target as a fraction (default 0.1)")
    p.add_argument("--json", default=None, help="write the raw numbers here")
    args = p.parse_args(argv)
    runs = 2 if args.quick else args.runs
    igl, hmesh = _optional("igl"), _optional("pygel3d.hmesh")
    spot = he.read_mesh(DATA / "spot.obj")
    bunny = he.read_mesh(DATA / "bunnyhead.obj")
    results = {}
    loop1 = modeling.loop_subdivide(spot, 1)
    subdivision_meshes = {"spot": spot, "spot Loop 1": loop1}
    big = loop1 if args.quick else modeling.loop_subdivide(spot, 2)
    if not args.quick:
        subdivision_meshes["spot Loop 2"] = big
    bench_subdivision(subdivision_meshes, igl, hmesh, runs, results)
    bench_decimation(big, args.fraction, igl, hmesh, runs, results)
    bench_remesh({"spot": spot, "bunnyhead": bunny}, max(1, runs // 2), results, hmesh)
    bench_fill(bunny, hmesh, runs, results)
    if args.json:
        Path(args.json).write_text(json.dumps(results, indent=1, default=float))
        print(f"\nwrote {args.json}")


if __name__ == "__main__":
    main()
