"""Goals, profiles of the missed ones, and the Markdown / JSON / PNG output of ``python -m benchmarks``."""

from __future__ import annotations

import cProfile
import gc
import json
import linecache
import math
import pstats
import sys
import time
import types
import warnings
from pathlib import Path

import numpy as np

from . import harness as H
from . import bench_accuracy as BA
from .bench_geometry import GEOMETRY_GOALS
from .bench_polygon_heat import POLYGON_GOALS
from .accuracy import PP_DEFAULT, tc_key

# ---------------------------------------------------------------------------------------------
# goals
# ---------------------------------------------------------------------------------------------

BIG_FACES = 100_000
VF, BUILT = H.VF, H.BUILT


def _pick(row, group, which="primary"):
    """(name, median) of our implementation in ``group``: its primary one, or the fastest of the group."""
    c = row["contestants"]
    if which == "best":
        best = [(c[n]["median"], n) for n in row["ours"]
                if row["group"].get(n) == group and c.get(n, {}).get("median")]
        if not best:
            return None, None
        t, n = min(best)
        return n, t
    n = row["scopes"].get(group)
    return n, c.get(n, {}).get("median") if n else None


def ratio_rows(rows, stages, pairs, which="primary", cond=lambda r: True):
    """One entry per row and (group of ours, peer) pair with both times measured."""
    out = []
    for r in rows:
        if r["stage"] not in stages or not cond(r):
            continue
        for group, peer in pairs:
            name, ours = _pick(r, group, which)
            theirs = r["contestants"].get(peer, {}).get("median")
            if ours and theirs:
                out.append({"case": r["case"], "stage": r["stage"], "n_vertices": r["n_vertices"],
                            "n_faces": r["n_faces"], "group": group, "ours_name": name, "ours": ours,
                            "peer_name": peer, "peer": theirs, "ratio": ours / theirs})
    return out


def _big(r):
    return r["n_faces"] >= BIG_FACES


#: the timing goals; ``pairs`` are (group of ours, peer) compared in each row (the worst ratio counts),
#: ``info`` pairs are reported beside the goal without counting
TIMING_GOALS = [
    dict(id="build", title="Mesh build from (V, F) vs openmesh-python, natural and shuffled vertex order "
         "(the worse counts), at 100k faces and above", target=0.7, stages=("build",),
         pairs=((H.NATURAL, "openmesh"), (H.SHUFFLED, "openmesh (shuffled)")), cond=_big,
         scope="rows with >= 100k faces, both vertex orders"),
    dict(id="obj_read", title="OBJ read (parse + build the mesh) vs openmesh-python's read_trimesh, at 100k "
         "faces and above", target=1.0, stages=("obj_read",), pairs=(("parse + build", "openmesh"),), cond=_big,
         scope="rows with >= 100k faces"),
    dict(id="loop", title="Python circulation over all one-rings, cold (first traversal of a fresh mesh) vs "
         "openmesh-python's first traversal of a fresh TriMesh", target=0.3, stages=("loop",),
         pairs=((H.COLD, "openmesh (cold)"),), info=(("warm", ((H.WARM, "openmesh (warm)"),)),),
         scope="every size measured"),
    dict(id="lm_vf", title="L + M (vectorized, Voronoi and barycentric mass) from (V, F) vs libigl, at 100k "
         "faces and above", target=1.0, stages=("lm_voronoi", "lm_barycentric"), pairs=((VF, "libigl"),),
         cond=_big, scope="rows with >= 100k faces", report_outside=True),
    dict(id="lm_built", title="L + M (vectorized, Voronoi and barycentric mass) on a built mesh vs libigl, at "
         "100k faces and above", target=0.8, stages=("lm_voronoi", "lm_barycentric"),
         pairs=((BUILT, "libigl"),), cond=_big, scope="rows with >= 100k faces", report_outside=True),
    dict(id="intrinsic", title="Intrinsic Delaunay Laplacian from (V, F) vs libigl's intrinsic_delaunay_cotmatrix, "
         "at 100k faces and above", target=1.0, stages=("intrinsic",), pairs=((VF, "libigl"),), cond=_big,
         info=(("on a built mesh", ((BUILT, "libigl"),)),), scope="rows with >= 100k faces", report_outside=True),
    dict(id="heat_pre_47k", title="Heat precompute from (V, F) vs potpourri3d at 47k vertices, default install",
         target=1.0, stages=("heat_precompute",), pairs=((VF, "potpourri3d"),),
         cond=lambda r: 40_000 <= r["n_vertices"] < 60_000, scope="the 47k-vertex row (spot x2)"),
    dict(id="heat_pre_187k", title="Heat precompute from (V, F) vs potpourri3d at 187k vertices and above, best "
         "installed backend", target=0.5, stages=("heat_precompute",), pairs=((VF, "potpourri3d"),), which="best",
         cond=lambda r: r["n_vertices"] >= 150_000, scope="rows with >= 187k vertices"),
    dict(id="refine_pre_50k", title="Heat precompute with refine=True (refinement included) vs the unrefined "
         "default, both from (V, F), at 47k vertices", target=2.0, stages=("refine_precompute",),
         pairs=((VF, H.UNREFINED),), cond=lambda r: 40_000 <= r["n_vertices"] < 60_000,
         scope="the 47k-vertex row (spot x2)"),
    dict(id="heat_source", title="Per-source solve on a prefactored solver vs potpourri3d, default install",
         target=1.0, stages=("heat_source",), pairs=((H.PREFACTORED, "potpourri3d"),),
         scope="every size measured"),
    dict(id="heat_100", title="100 sources on a prefactored solver vs 100 potpourri3d calls, default install",
         target=0.3, stages=("heat_100",), pairs=((H.PREFACTORED, "potpourri3d"),), scope="every size measured"),
]


TIMING_GOALS += GEOMETRY_GOALS      # curvature, smoothing, LSCM, spectrum (benchmarks/bench_geometry.py)
TIMING_GOALS += POLYGON_GOALS       # heat geodesics on polygon meshes (benchmarks/bench_polygon_heat.py)


def _fmt_ratio(r, target):
    """Two decimals, more when two would round onto the target (0.5003 is a miss of 0.5)."""
    for digits in (2, 3, 4):
        if round(r, digits) != target:
            return f"{r:.{digits}f}"
    return f"{r:.4f}"


def _where(x, spec):
    """``case`` plus what tells the entry apart within the goal (our backend, the stage, the group)."""
    parts = [x["case"]]
    if x["ours_name"].startswith("ours[") and spec.get("which") == "best":
        parts.append(x["ours_name"].split(" ")[0])
    if len(spec["stages"]) > 1:
        parts.append(x["stage"])
    if len(spec["pairs"]) > 1:
        parts.append(x["group"])
    return ", ".join(parts)


def evaluate_goals(rows, accuracy, check, meta):
    goals = []
    missing = meta.get("missing_peers", {})
    for g in TIMING_GOALS:
        which, cond = g.get("which", "primary"), g.get("cond", lambda r: True)
        found = ratio_rows(rows, g["stages"], g["pairs"], which, cond)
        goal = {"id": g["id"], "title": g["title"], "target": f"<= {g['target']:g}x", "scope": g["scope"],
                "rows": found}
        peers = {p.split(" (")[0] for _, p in g["pairs"]}
        if not found:
            goal["status"] = "not measured"
            absent = sorted(p for p in peers if p in missing)
            goal["measured"] = (f"{', '.join(absent)} not installed" if absent else
                                f"no row in {g['scope']} with this preset (use --sizes medium or large)")
        else:
            worst = max(found, key=lambda x: x["ratio"])
            goal["worst"] = worst
            goal["status"] = "met" if worst["ratio"] <= g["target"] else "missed"
            lo = min(x["ratio"] for x in found)
            spread = f"{lo:.2f} .. {worst['ratio']:.2f} over {len(found)} ratios" if len(found) > 1 else "1 ratio"
            goal["measured"] = f"worst {_fmt_ratio(worst['ratio'], g['target'])}x ({_where(worst, g)}); {spread}"
            misses = [x for x in found if x["ratio"] > g["target"]]
            if misses and len(misses) < len(found):
                goal["measured"] += "; missed at " + ", ".join(
                    f"{_where(x, g)} ({_fmt_ratio(x['ratio'], g['target'])})" for x in misses)
        for label, pairs in g.get("info", ()):
            extra = ratio_rows(rows, g["stages"], pairs, which, cond)
            if extra:
                goal["measured"] += (f"; {label} (not counted): {min(x['ratio'] for x in extra):.2f} .. "
                                     f"{max(x['ratio'] for x in extra):.2f}")
        if g.get("report_outside"):
            outside = [x for x in ratio_rows(rows, g["stages"], g["pairs"], which) if not cond(x)]
            if outside:
                w = max(outside, key=lambda x: x["ratio"])
                goal["measured"] += (f"; outside that scope (smaller meshes) up to {w['ratio']:.2f}x "
                                     f"({w['case']}, {w['n_faces']:,} faces)")
        goals.append(goal)
    goals.insert(next(i for i, g in enumerate(goals) if g["id"] == "heat_100"), _goal_750k(check, missing))
    goals.append(_goal_accuracy(accuracy, missing))
    goals.append(_goal_refine_slivers(accuracy))
    return goals


def _goal_750k(check, missing):
    goal = {"id": "correct_750k", "title": "Correct distances at 750k vertices (where potpourri3d's are wrong)",
            "target": f"mean error <= {100 * 0.03:g}% and max d within 3% of exact, every source", "scope": "spot x4"}
    if not check or "skipped" in check:
        goal["status"] = "not measured"
        goal["measured"] = (check or {}).get("skipped", "the 750k check runs with --sizes medium or large")
        return goal
    impl = check["implementations"]
    ours = impl.get("ours (t_coef=1)", {})
    per = ours.get("per_source", {})
    n = len(check["sources"])
    ok = sum(1 for v in per.values() if v.get("correct"))
    raised = sum(1 for v in per.values() if "raised" in v)
    parts = [f"ours (default t_coef=1): correct on {ok}/{n} sources"]
    if raised:
        parts.append(f"raised HeatUnderflowError on {raised}")
    worst = [v["mean"] for v in per.values() if "mean" in v]
    if worst:
        parts.append(f"worst mean error {100 * max(worst):.2f}%")
    alt = impl.get("ours (t_coef=4)")
    if alt:
        ok4 = sum(1 for v in alt["per_source"].values() if v.get("correct"))
        parts.append(f"t_coef=4: correct on {ok4}/{n}")
    pp = impl.get("potpourri3d")
    if pp and "per_source" in pp:
        okp = sum(1 for v in pp["per_source"].values() if v.get("correct"))
        means = [v["mean"] for v in pp["per_source"].values() if "mean" in v]
        parts.append(f"potpourri3d correct on {okp}/{n}" + (f" (worst mean error {100 * max(means):.1f}%)" if means else ""))
    goal["measured"] = "; ".join(parts)
    goal["status"] = "met" if ok == n else "missed"
    return goal


def default_label(entry):
    return "ours" if entry["closed"] else "ours (neumann)"


def _acc_cell(rec):
    """(mean error or None, failure text or None) of one method at one t_coef."""
    if not rec:
        return None, None
    n_failed = rec.get("failed_sources") or 0
    if n_failed:
        return None, f"failed on {n_failed}/{rec.get('n_sources', '?')} sources"
    return rec.get("mean_of_mean"), None


def _goal_battery(battery, missing):
    """The accuracy goal on the battery: the default at or below min(potpourri3d, libigl) on every mesh."""
    goal = {"id": "accuracy", "title": "Accuracy battery: the default at or below min(potpourri3d, libigl) on every mesh",
            "target": "mean error over the sources <= the better peer's (potpourri3d robust, libigl), no slack; "
                      "a source where a method raised or returned non-finite values is a failure of that method; "
                      f"per source, losses by more than {100 * BA.SOURCE_NOISE:g}% are counted",
            "scope": f"every mesh of the battery ({len(battery['cases'])} meshes)"}
    rows = {n: e["verdict"] for n, e in battery["cases"].items() if e["verdict"]["status"] != "not measured"}
    if not rows:
        goal["status"] = "not measured"
        goal["measured"] = "; ".join(battery.get("notes", [])) or "no battery mesh with a peer"
        return goal
    misses = [f"{n} ({v['ratio']:.3f}x)" if "ratio" in v else f"{n} ({v.get('why')})"
              for n, v in rows.items() if v["status"] != "met"]
    ratios = [v["ratio"] for v in rows.values() if "ratio" in v]
    losses = sum(v.get("source_losses", 0) for v in rows.values())
    n_src = sum(len(e["sources"]) for n, e in battery["cases"].items() if n in rows)
    goal["status"] = "missed" if misses else "met"
    goal["measured"] = (f"{len(rows) - len(misses)}/{len(rows)} meshes met; default / best peer "
                        f"{min(ratios):.3f}-{max(ratios):.3f}; {losses}/{n_src} sources worse than the better peer "
                        f"by more than {100 * BA.SOURCE_NOISE:g}%" + (f". Missed: {', '.join(misses)}" if misses else ""))
    return goal


#: the refinement goal's meshes: coarse (fewer vertices than this) with an angle below SLIVER_DEGREES
COARSE_VERTICES, SLIVER_DEGREES = 2_000, 5.0
REFINED = "ours (refine=True)"


def _goal_refine_slivers(accuracy):
    """refine=True at most 0.5x potpourri3d's mean error on the battery's coarse sliver meshes."""
    goal = {"id": "refine_slivers", "title": "Heat method with refine=True on coarse sliver meshes: mean error at "
            "most 0.5x potpourri3d's (robust, its defaults)", "target": "<= 0.5x",
            "scope": f"battery meshes with < {COARSE_VERTICES:,} vertices and an angle < {SLIVER_DEGREES:g} degrees"}
    battery = (accuracy or {}).get("battery") or {}
    rows = {}
    for name, e in battery.get("cases", {}).items():
        m = e["methods"]
        if (e["n_vertices"] < COARSE_VERTICES and e["min_angle"] < SLIVER_DEGREES and REFINED in m and BA.PP in m
                and m[BA.PP]["mean"]):
            rows[name] = m[REFINED]["mean"] / m[BA.PP]["mean"] if m[REFINED]["mean"] is not None else float("inf")
    if not rows:
        goal["status"] = "not measured"
        goal["measured"] = "no coarse sliver mesh in this battery (the full battery has them; potpourri3d needed)"
        return goal
    misses = [f"{n} ({r:.2f}x)" for n, r in rows.items() if not r <= 0.5]
    goal["status"] = "missed" if misses else "met"
    goal["measured"] = (f"{len(rows) - len(misses)}/{len(rows)} meshes met; refined / potpourri3d "
                        f"{min(rows.values()):.2f}-{max(rows.values()):.2f}"
                        + (f". Missed: {', '.join(misses)}" if misses else ""))
    return goal


def _goal_accuracy(accuracy, missing):
    if accuracy and accuracy.get("battery") and accuracy["battery"].get("cases"):
        return _goal_battery(accuracy["battery"], missing)
    goal = {"id": "accuracy", "title": "Accuracy at or better than libigl and potpourri3d's robust mode on every mesh",
            "target": "mean error <= the peer's (defaults, t_coef=1), no slack; a source where a method raised "
                      "or returned non-finite values is a failure of that method",
            "scope": "every mesh of the accuracy set"}
    if not accuracy:
        goal["status"] = "not measured"
        goal["measured"] = "accuracy skipped (--no-accuracy)"
        return goal
    peers = [p for p in ("libigl", PP_DEFAULT) if p not in missing]    # labels, as in meta["missing_peers"]
    if not peers:
        goal["status"] = "not measured"
        goal["measured"] = "neither libigl nor potpourri3d installed"
        return goal
    parts, misses, seen = [], [], 0
    for name, e in accuracy["cases"].items():
        ours, ours_failed = _acc_cell(e["methods"].get(default_label(e), {}).get("1"))
        cells = []
        for peer in peers:
            rec = e["methods"].get(peer, {}).get("1")
            if not rec:
                continue
            theirs, their_failed = _acc_cell(rec)
            seen += 1
            cells.append(f"{peer} {their_failed or f'{100 * theirs:.4f}%'}")
            if ours_failed:
                misses.append(f"{name} vs {peer} (ours {ours_failed})")
            elif their_failed:
                continue                                  # ours succeeded where the peer failed: better
            elif ours > theirs:
                misses.append(f"{name} vs {peer}")
        if cells:
            parts.append(f"{name}: ours {ours_failed or f'{100 * ours:.4f}%'} vs " + ", ".join(cells))
    if not seen:
        goal["status"] = "not measured"
        goal["measured"] = "no accuracy case with both values"
        return goal
    goal["status"] = "missed" if misses else "met"
    goal["measured"] = ("; ".join(parts) + (f". Missed: {', '.join(misses)}" if misses else ""))
    return goal


# ---------------------------------------------------------------------------------------------
# profiles of missed goals
# ---------------------------------------------------------------------------------------------

OWN_DIRS = tuple(str(H.REPO / d) for d in ("halfedge", "operators", "solvers"))

# The source lines of our modules as imported: profiles quote lines from this snapshot, so that an
# edit of a file during a long run does not make them quote the wrong line.
_SOURCES = {}


def snapshot_sources():
    for module in list(sys.modules.values()):
        f = getattr(module, "__file__", None)
        if f and f.startswith(OWN_DIRS) and f.endswith(".py") and f not in _SOURCES:
            try:
                _SOURCES[f] = Path(f).read_text().splitlines()
            except OSError:
                pass


def _source_line(filename, line):
    lines = _SOURCES.get(filename)
    if lines is not None and 0 < line <= len(lines):
        return lines[line - 1].strip()
    return linecache.getline(filename, line).strip()


snapshot_sources()


def _code_object(key):
    filename, line, name = key
    for obj in gc.get_objects():
        if isinstance(obj, types.FunctionType):
            code = obj.__code__
            if code.co_filename == filename and code.co_firstlineno == line and code.co_name == name:
                return code
    return None


def _line_times(code, run, arg):
    """Seconds spent on each line of ``code`` (callees included) during ``run(arg)``."""
    times = {}
    state = {"line": None, "t": 0.0}

    def local(frame, event, _arg):
        now = time.perf_counter()
        if state["line"] is not None:
            times[state["line"]] = times.get(state["line"], 0.0) + now - state["t"]
        state["line"] = frame.f_lineno if event == "line" else None
        state["t"] = time.perf_counter()
        return local

    def tracer(frame, event, _arg):
        if frame.f_code is code:
            state["line"], state["t"] = None, time.perf_counter()
            return local
        return None

    sys.settrace(tracer)
    try:
        run(arg)
    finally:
        sys.settrace(None)
    return times


def profile_contestant(contestant):
    """cProfile one run: top functions by own time, and the line of ours that dominates."""
    arg = contestant.prepare() if contestant.prepare else None
    prof = cProfile.Profile()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        t0 = time.perf_counter()
        prof.enable()
        contestant.run(arg)
        prof.disable()
        total = time.perf_counter() - t0
    stats = pstats.Stats(prof).stats      # (file, line, name) -> (cc, nc, tottime, cumtime, callers)
    top = sorted(stats.items(), key=lambda kv: -kv[1][2])[:5]

    def label(key):
        f, line, name = key
        if f == "~":
            return name
        for d in OWN_DIRS:
            if f.startswith(d):
                f = str(Path(f).relative_to(H.REPO))
                break
        else:
            f = Path(f).name
        return f"{f}:{line}({name})"

    out = {"total_s": total,
           "top_own_time": [{"function": label(k), "own_s": v[2], "cum_s": v[3], "calls": v[1]} for k, v in top]}
    own = {k: v for k, v in stats.items() if k[0].startswith(OWN_DIRS)}
    chain = [k for k, v in own.items() if v[3] >= 0.5 * total]
    target = min(chain, key=lambda k: own[k][3]) if chain else (max(own, key=lambda k: own[k][2]) if own else None)
    if target is not None:
        out["dominant_function"] = {"function": label(target), "cum_s": own[target][3],
                                    "share": own[target][3] / total if total else None}
        code = _code_object(target)
        if code is not None:
            arg = contestant.prepare() if contestant.prepare else None
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                lines = _line_times(code, contestant.run, arg)
            if lines:
                line, secs = max(lines.items(), key=lambda kv: kv[1])
                whole = sum(lines.values())
                out["dominant_line"] = {
                    "where": f"{label((target[0], line, target[2])).rsplit('(', 1)[0].rsplit(':', 1)[0]}:{line}",
                    "code": _source_line(target[0], line),
                    "share_of_function": secs / whole if whole else None}
    return out


def profile_missed(goals, cases, cfg, peers, log):
    profiles = {}
    by_name = {c.name: c for c in cases}
    for goal in goals:
        if goal.get("status") != "missed" or not goal.get("rows"):
            continue
        spec = next(g for g in TIMING_GOALS if g["id"] == goal["id"])
        misses = [x for x in goal["rows"] if x["ratio"] > spec["target"]]
        # the largest mesh where the goal is missed: what limits it at scale
        size = "n_vertices" if spec["stages"][0].startswith("heat") else "n_faces"
        worst = max(misses, key=lambda x: (x[size], x["ratio"]))
        case = by_name.get(worst["case"])
        if case is None:
            continue
        log(f"profiling goal {goal['id']}: {worst['stage']} on {case.name} ({worst['ours_name']})")
        with __import__("tempfile").TemporaryDirectory(prefix="halfedge-prof-") as tmp:
            ctx = H.Context(case, tmp, cfg, peers)
            try:
                name = worst["ours_name"]
                if worst["stage"] in ("heat_source", "heat_100"):
                    backend = name[len("ours["):-1]
                    pre = H.stage_heat_precompute(ctx, backends=[backend])[0]
                    ctx.solvers = {name: pre.run(pre.prepare() if pre.prepare else None)}
                contestants = {c.name: c for c in H.STAGE_FUNCS[worst["stage"]](ctx)}
                contestant = contestants[name]
                contestant.run(contestant.prepare() if contestant.prepare else None)   # warm-up
                prof = profile_contestant(contestant)
                prof.update(case=case.name, stage=worst["stage"], implementation=name)
                profiles[goal["id"]] = prof
            except Exception as exc:   # a profile is a bonus, never a failure
                profiles[goal["id"]] = {"error": f"{type(exc).__name__}: {exc}"[:300]}
            finally:
                ctx.close()
    return profiles


# What the run itself shows beside the profile of a missed goal (shown only when the goal is missed).
# Every sentence is computed from this run's rows: no prose about the code, which changes under it.

def _row(rows, case, stage):
    return next((r for r in rows if r["case"] == case and r["stage"] == stage), None)


def _median(row, name):
    return (row or {}).get("contestants", {}).get(name, {}).get("median") if name else None


def run_facts(goal, rows, accuracy):
    """Sentences computed from the run's rows that locate the missed goal's cost (build share, scopes, ...)."""
    gid, worst = goal["id"], goal.get("worst")
    if not worst:
        return ""
    fmt = H.fmt_time
    case = worst["case"]
    if gid == "build":
        by = {}
        for x in goal["rows"]:
            if x["case"] == case:
                by[x["group"]] = x
        parts = [f"{g}: ours {fmt(x['ours'])} vs {fmt(x['peer'])} ({x['ratio']:.2f}x)" for g, x in by.items()]
        return f"On {case}: " + "; ".join(parts) + "."
    if gid == "loop":
        r = _row(rows, case, "loop")
        cold, warm = _median(r, "ours (cold)"), _median(r, "ours (warm)")
        if cold and warm:
            return (f"On {case} the first traversal takes {fmt(cold)} and a warm one {fmt(warm)}: "
                    f"{fmt(cold - warm)} ({100 * (cold - warm) / cold:.0f}%) is what the circulators build "
                    "on first use.")
        return ""
    if gid in ("lm_vf", "lm_built", "intrinsic"):
        r = _row(rows, case, worst["stage"])
        vf, built = _median(r, r["scopes"].get(VF)) if r else None, _median(r, r["scopes"].get(BUILT)) if r else None
        b = _row(rows, case, "build")
        build = _median(b, b["scopes"].get(H.NATURAL)) if b else None
        if vf and built:
            text = (f"On {case} ({worst['stage']}): {fmt(vf)} from (V, F), {fmt(built)} on a built mesh, so "
                    f"building the mesh is about {fmt(vf - built)} ({100 * (vf - built) / vf:.0f}%) of the "
                    "from-(V, F) time")
            if build:
                text += f" (the build stage measured `SurfaceMesh(V, F)` alone at {fmt(build)})"
            return text + "."
        return ""
    if gid in ("heat_pre_47k", "heat_pre_187k"):
        r = _row(rows, case, "heat_precompute")
        if not r:
            return ""
        pp = _median(r, "potpourri3d")
        name, t = _pick(r, VF, "best")
        built = _median(r, r["scopes"].get(BUILT))
        parts = []
        if name and pp:
            parts.append(f"the fastest installed backend from (V, F) on {case} is `{name[5:-1]}` ({t / pp:.2f}x)")
        if built and pp:
            parts.append(f"the default backend on a built mesh is {built / pp:.2f}x")
        return ("In this run " + "; ".join(parts) + ".") if parts else ""
    if gid == "correct_750k":
        return "The 750k table below gives every source's error and whether it raised."
    if gid == "accuracy" and accuracy:
        return "The accuracy battery below gives every method's error per mesh, the default rule's row first."
    return ""


# ---------------------------------------------------------------------------------------------
# output
# ---------------------------------------------------------------------------------------------

def _json_default(o):
    if isinstance(o, (np.integer,)):
        return int(o)
    if isinstance(o, (np.floating,)):
        return float(o)
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, (tuple, set)):
        return list(o)
    return str(o)


def _fit_exponent(points):
    pts = [(x, y) for x, y in points if x > 0 and y and y > 0]
    big = [p for p in pts if p[0] >= 10_000]
    use = big if len(big) >= 2 else pts
    if len(use) < 2:
        return None
    x = np.log([p[0] for p in use])
    y = np.log([p[1] for p in use])
    return float(np.polyfit(x, y, 1)[0])


def stage_family(rows, stage):
    fams = [r["family"] for r in rows if r["stage"] == stage]
    for f in ("icosphere", "spot", "icosphere-heat"):
        if f in fams:
            return f
    return fams[0] if fams else None


def make_plots(outdir, rows, accuracy, log):
    """Write one log-log time plot per stage and the accuracy-versus-t plot into ``outdir``.

    Returns ``(plots, exponents, accuracy_plot)``: the PNG file name of each
    stage, the growth exponent k of time ~ n^k fitted per stage and
    implementation (sizes from 10k up), and the accuracy plot's file name
    (None without accuracy data). Without matplotlib nothing is drawn.
    """
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        from matplotlib.ticker import FuncFormatter, NullLocator
    except Exception as exc:
        log(f"matplotlib not available ({exc}): no plots (pip install matplotlib)")
        return {}, {}, None
    files, exponents = {}, {}
    for stage, (title, axis, _what) in H.STAGES.items():
        srows = [r for r in rows if r["stage"] == stage]
        fam = stage_family(rows, stage)
        srows = [r for r in srows if r["family"] == fam]
        if len({r["case"] for r in srows}) < 2:
            continue
        names = []
        for r in srows:
            names += [n for n in r["ours"] + r["peers"] if n not in names]
        fig, ax = plt.subplots(figsize=(5.6, 3.8), dpi=80)
        exponents[stage] = {}
        for i, name in enumerate(names):
            key = "n_faces" if axis == "faces" else "n_vertices"
            pts = sorted((r[key], r["contestants"].get(name, {}).get("median")) for r in srows)
            pts = [(x, y) for x, y in pts if y]
            if not pts:
                continue
            k = _fit_exponent(pts)
            exponents[stage][name] = k
            ours = name.startswith("ours")
            ax.plot([p[0] for p in pts], [p[1] for p in pts], marker="o" if ours else "s",
                    linestyle="-" if ours else "--", linewidth=1.4 if ours else 1.0, markersize=4,
                    label=f"{name} (n^{k:.2f})" if k is not None else name)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(f"{axis} ({fam})")
        ax.set_ylabel("seconds (median)")
        ax.set_title(title, fontsize=10)
        ax.grid(True, which="major", alpha=0.3)
        ax.legend(fontsize=7, loc="upper left")
        fig.tight_layout()
        path = outdir / f"time_{stage}.png"
        fig.savefig(path)
        plt.close(fig)
        files[stage] = path.name
    acc_file = None
    if accuracy and accuracy["cases"]:
        cases = list(accuracy["cases"].items())
        ncol = min(4, len(cases))
        nrow = math.ceil(len(cases) / ncol)
        fig, axes = plt.subplots(nrow, ncol, figsize=(3.4 * ncol, 2.9 * nrow), dpi=80, squeeze=False)
        sweep = accuracy["sweep"]
        for ax, (name, e) in zip(axes.ravel(), cases):
            for label, per_tc in e["methods"].items():
                ys = [per_tc.get(tc_key(tc), {}).get("mean_of_mean") for tc in sweep]
                xs = [tc for tc, y in zip(sweep, ys) if y is not None]
                ys = [100 * y for y in ys if y is not None]
                ours = label.startswith("ours")
                ax.plot(xs, ys, marker="o" if ours else "s", linestyle="-" if ours else "--", markersize=3,
                        linewidth=1.3 if ours else 1.0, label=label)
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.xaxis.set_minor_locator(NullLocator())
            ax.set_xticks(sweep)
            ax.set_xticklabels([f"{t:g}" for t in sweep], fontsize=7)
            ax.yaxis.set_major_formatter(FuncFormatter(lambda v, _pos: f"{v:g}"))
            lo, hi = ax.get_ylim()
            narrow = hi / lo < 10                      # less than a decade: label every minor tick
            ax.yaxis.set_minor_formatter(FuncFormatter(
                lambda v, _pos, narrow=narrow: f"{v:g}" if narrow or f"{v:.1g}"[0] in "25" else ""))
            ax.tick_params(labelsize=7)
            ax.set_title(f"{name} (V={e['n_vertices']})", fontsize=9)
            ax.set_xlabel("t_coef", fontsize=8)
            ax.set_ylabel("mean error, % of max d", fontsize=8)
            ax.grid(True, alpha=0.3)
            ax.legend(fontsize=5.5, loc="best")
        for ax in axes.ravel()[len(cases):]:
            ax.axis("off")
        fig.tight_layout()
        path = outdir / "accuracy_t_coef.png"
        fig.savefig(path)
        plt.close(fig)
        acc_file = path.name
    return files, exponents, acc_file


def _cell(rec):
    if not rec:
        return "-"
    if rec.get("median") is None:
        return "failed" if rec.get("error") else "-"
    s = H.fmt_time(rec["median"])
    if rec.get("runs") == 1:
        s += "¹"
    return s


def ratio_columns(stage, srows):
    """The ratio columns of a stage's table: (group, which, peer, header), peer after peer."""
    groups, peers, vs, label = [], [], {}, {}
    for r in srows:
        for g, name in r["scopes"].items():
            if g not in groups:
                groups.append(g)
                label[g] = name
        for p in r["peers"]:
            if p not in peers:
                peers.append(p)
                vs[p] = r["vs"].get(p)
    heat = stage.startswith("heat")
    cols = []
    for p in peers:
        for g in groups:
            if vs[p] is not None and g not in vs[p]:
                continue
            if heat:
                base = "default" if g in (VF, H.PREFACTORED) else f"default {g}"
            else:
                base = "ours" if len(groups) == 1 else label[g]
            cols.append((g, "primary", p, f"{base} / {p}"))
            multi = any(sum(1 for n in r["ours"] if r["group"].get(n) == g) > 1 for r in srows)
            if heat and multi and p == "potpourri3d":
                cols.append((g, "best", p, f"best ours / {p}"))
    return cols


def timing_table(stage, srows):
    ours, peers = [], []
    for r in srows:
        ours += [n for n in r["ours"] if n not in ours]
        peers += [n for n in r["peers"] if n not in peers]
    rcols = ratio_columns(stage, srows)
    head = ["mesh", "V", "F"] + ours + peers + [h for *_, h in rcols]
    lines = ["| " + " | ".join(head) + " |", "|---|---:|---:|" + "---:|" * (len(head) - 3)]
    errors = []
    for r in srows:
        c = r["contestants"]
        cells = [r["case"], f"{r['n_vertices']:,}", f"{r['n_faces']:,}"]
        cells += [_cell(c.get(n)) for n in ours + peers]
        for g, w, p, _h in rcols:
            name, t = _pick(r, g, w)
            theirs = c.get(p, {}).get("median")
            if t and theirs:
                cells.append(f"**{t / theirs:.2f}**" + (f" ({name[5:-1]})" if w == "best" else ""))
            else:
                cells.append("-")
        lines.append("| " + " | ".join(cells) + " |")
        for n, rec in c.items():
            if rec.get("error"):
                errors.append(f"{r['case']}, {n}: `{rec['error'][:160]}`")
    if errors:
        lines.append("")
        lines += [f"- failed: {e}" for e in errors]
    return lines


def _pct(x):
    return "-" if x is None or not np.isfinite(x) else f"{100 * x:.2f}"


def _acc_text(r):
    """``mean / max`` in %, or the failure of the method on some sources (no mean over the others)."""
    if not r:
        return "-"
    if r.get("failed_sources"):
        return f"**failed** on {r['failed_sources']}/{r.get('n_sources', '?')} sources"
    return f"{_pct(r.get('mean_of_mean'))} / {_pct(r.get('max_of_max'))}"


def battery_section(battery):
    """The accuracy battery (Markdown lines): one row per mesh, the default rule against the peers."""
    out = ["## Accuracy battery of the heat method", "",
           f"`python -m benchmarks --stage accuracy` (benchmarks/bench_accuracy.py). Exact distances: pygeodesic "
           f"(MMP). Sources: {battery.get('n_sources', '?')} interior vertices per mesh by farthest-point sampling on "
           "the exact distances. A cell is `mean / worst` over the sources of mean |d - d*| / max d*, in %. "
           "**ours (default)** is `HeatGeodesics(mesh)`, whose rule (column \"rule\": t_coef, boundary) is stated in "
           "docs/heat-method.md; the other `ours` columns are the documented switches, one at a time. potpourri3d: "
           "`MeshHeatMethodDistanceSolver(V, F)` (robust, its defaults); libigl: `heat_geodesics_precompute(V, F, h^2)` "
           "(h the mesh's mean edge length). \"default / best peer\" is the mean error of the default over the "
           "better peer's (<= 1: met, no slack); \"worst source ratio\" the largest ratio over single sources, with "
           f"the number of sources above {1 + battery.get('source_noise', 0.02):g}x.", ""]
    for note in battery.get("notes", []):
        out.append(f"- {note}")
    if battery.get("notes"):
        out.append("")
    out += BA.table(battery)
    summary = battery.get("summary")
    if summary:
        out += ["", f"Met on {summary['met']}/{summary['meshes']} meshes; {summary['source_losses']} of "
                    f"{summary['sources']} sources worse than the better peer by more than "
                    f"{100 * battery.get('source_noise', 0.02):g}%."]
    out.append("")
    return out


def accuracy_section(accuracy):
    """The report's accuracy section (Markdown lines): error tables per mesh and method, failures named."""
    out = battery_section(accuracy["battery"]) if accuracy.get("battery") else []
    if not accuracy.get("cases"):
        return out
    out += ["## Accuracy of the heat method: t_coef sweep", ""]
    out.append("Error per source: mean and maximum of |d - d_exact| / max d_exact over the vertices; a cell "
               "gives the mean over the sources of the first and the maximum over the sources of the second, "
               "in percent (\"mean / max\"). Sources: random vertices away from the boundary (the same for every "
               "method). Ours with each boundary condition (closed meshes have none: one row), with the default "
               "intrinsic Delaunay Laplacian (tufted cover, t = t_coef h^2 with h its mean edge length) and with "
               "the mesh's own cotan Laplacian (\"cotan\", h of the mesh); potpourri3d with its default "
               "`use_robust=True` (intrinsic Delaunay, mollified) and with `use_robust=False`; libigl with its own "
               "t = t_coef h^2 (h the mesh's mean edge length). A method that raised or returned non-finite values on "
               "a source is marked **failed** for that mesh and t_coef (no mean over the other sources stands in "
               "for it), and it fails the accuracy goal.")
    out.append("")
    for note in accuracy.get("notes", []):
        out.append(f"- {note}")
    if accuracy.get("notes"):
        out.append("")
    cases = accuracy["cases"]
    if not cases:
        return out
    out += ["### At t_coef = 1 (the peers' default)", ""]
    peer_cols = []
    for e in cases.values():
        peer_cols += [k for k in e["methods"] if not k.startswith("ours") and k not in peer_cols]
    ours_cols = ["ours (Neumann, t_coef = 1)", "ours (best boundary condition)"]
    out.append("| mesh | V | reference | sources | " + " | ".join(ours_cols + peer_cols) + " |")
    out.append("|---|---:|---|---:|" + "---:|" * (len(ours_cols) + len(peer_cols)))
    for name, e in cases.items():
        m = e["methods"]
        d = m.get(default_label(e), {}).get("1", {})
        ours_variants = {k: v.get("1", {}) for k, v in m.items() if k.startswith("ours")}
        best_k = min(ours_variants, key=lambda k: ours_variants[k].get("mean_of_mean") or np.inf)
        b = ours_variants[best_k]
        cells = [name, f"{e['n_vertices']:,}", e["reference"], str(len(e["sources"])), _acc_text(d),
                 _acc_text(b) + ("" if e["closed"] else f" ({best_k[6:-1]})")]
        for k in peer_cols:
            cells.append(_acc_text(m.get(k, {}).get("1")))
        out.append("| " + " | ".join(cells) + " |")
    out += ["", "### t_coef sweep", ""]
    sweep = accuracy["sweep"]
    for name, e in cases.items():
        out.append(f"**{name}** (V = {e['n_vertices']:,}, {e['reference']}), mean / max in %:")
        out.append("")
        out.append("| method | " + " | ".join(f"t_coef = {t:g}" for t in sweep) + " |")
        out.append("|---|" + "---:|" * len(sweep))
        for label, per in e["methods"].items():
            cells = []
            for t in sweep:
                r = per.get(tc_key(t))
                if not r:
                    cells.append("-")
                    continue
                cells.append(_acc_text(r))
            out.append(f"| {label} | " + " | ".join(cells) + " |")
        out.append("")
        errs = {label: {t: r["error"] for t, r in per.items() if r.get("error")} for label, per in e["methods"].items()}
        for label, per in errs.items():
            for t, msg in per.items():
                out.append(f"- {label}, t_coef={t}: `{msg[:200]}`")
        if any(errs.values()):
            out.append("")
    return out


def check_section(check):
    out = ["## Heat method at 750k vertices: correctness", ""]
    if not check or "skipped" in check:
        out.append(f"Not run: {(check or {}).get('skipped', 'runs with --sizes medium or large')}.")
        return out + [""]
    out.append(f"{check['mesh']} ({check['n_vertices']:,} vertices, {check['n_faces']:,} faces). Midpoint "
               f"subdivision keeps the surface and the vertex ids of spot, so the exact polyhedral distances "
               f"(pygeodesic on spot) are known at the {check['compared_on']:,} original vertices; errors are "
               f"measured there, for sources {', '.join(map(str, check['sources']))}. A field counts as correct "
               f"when its mean error is at most {100 * check['criterion']['mean']:g}% of max d_exact and its "
               f"maximum is within {100 * check['criterion']['max_d']:g}% of the exact maximum. Single cold runs.")
    out.append("")
    out.append("| implementation | precompute | source | mean error | max error | max d / exact max | correct |")
    out.append("|---|---:|---:|---:|---:|---:|---|")
    for label, rec in check["implementations"].items():
        if rec.get("error"):
            out.append(f"| {label} | failed: `{rec['error'][:120]}` | | | | | no |")
            continue
        first = True
        for s, v in rec["per_source"].items():
            pre = H.fmt_time(rec["precompute_s"]) if first else ""
            first = False
            if "raised" in v:
                out.append(f"| {label} | {pre} | {s} | raised `{v['raised'][:90]}...` | | | no (refused) |")
            elif "mean" in v:
                out.append(f"| {label} | {pre} | {s} | {100 * v['mean']:.2f}% | {100 * v['max']:.2f}% | "
                           f"{v['max_d']:.4f} / {v['max_d_exact']:.4f} | {'yes' if v['correct'] else '**no**'} |")
            else:
                out.append(f"| {label} | {pre} | {s} | {v.get('nonfinite')} non-finite values | | | **no** |")
    return out + [""]


def goals_section(goals, profiles, meta, rows, accuracy):
    out = ["## Goals", "",
           "Ratios are ours / peer in the same run (below 1: pyhalfedge is faster). \"Default install\" is "
           f"`backend=\"auto\"`, which resolves to `{meta['auto_backend']}` here"
           + (f" (`{meta['auto_backend_small']}` below {meta['auto_small_n']:,} unknowns)"
              if meta.get("auto_backend_small", meta["auto_backend"]) != meta["auto_backend"] else "")
           + " (pyhalfedge depends on pypardiso on x86_64 / AMD64 outside macOS, on cholespy on x86_64 "
           "Linux, and on qdldl, which only the heat method's first query on small meshes uses); \"best installed "
           "backend\" is the fastest of "
           f"{', '.join(f'`{b}`' for b in meta['backends'] if b not in ('amg', 'cholmod', 'qdldl'))} in the same row. "
           "Every goal names its scope: **from (V, F)** times `SurfaceMesh(V, F)` too, the work of a peer that "
           "takes arrays; **on a built mesh** starts from a fresh mesh built before the timer starts (nothing "
           "derived cached); the loop goal is the **cold** first traversal of a fresh mesh. Goals at 100k faces "
           "and above count every such row of the run, the largest (1.3M faces) included.", "",
           "| goal | target | measured | status |", "|---|---|---|---|"]
    for g in goals:
        status = {"met": "**met**", "missed": "**MISSED**"}.get(g["status"], g["status"])
        out.append(f"| {g['title']} | {g['target']} | {g['measured']} | {status} |")
    out.append("")
    missed = [g for g in goals if g["status"] == "missed"]
    n_met = sum(g["status"] == "met" for g in goals)
    out.append(f"{n_met} of {len(goals)} goals met, {len(missed)} missed, "
               f"{sum(g['status'] not in ('met', 'missed') for g in goals)} not measured in this run.")
    out.append("")
    if missed:
        out += ["### What limits the missed goals", "",
                "From this run only: the profile (cProfile, then a line trace of our dominant function) of the "
                "largest mesh where the goal is missed, and the figures of the run that split its cost.", ""]
        for g in missed:
            text = f"- **{g['title']}** ({g['measured']})."
            prof = profiles.get(g["id"])
            if prof and "error" not in prof:
                top = ", ".join(f"`{t['function']}` {t['own_s']:.3g} s" for t in prof["top_own_time"][:3])
                text += (f" Profile of {prof['implementation']} / {prof['stage']} on {prof['case']} "
                         f"({prof['total_s']:.3g} s under cProfile): most own time in {top}.")
                dom = prof.get("dominant_function")
                if dom:
                    text += f" Our dominant function: `{dom['function']}` ({100 * (dom['share'] or 0):.0f}% of the run)"
                    line = prof.get("dominant_line")
                    if line:
                        text += (f", dominated by the line `{line['where']}`: `{line['code']}` "
                                 f"({100 * (line['share_of_function'] or 0):.0f}% of that function)")
                    text += "."
            elif prof:
                text += f" (profiling failed: {prof['error']})"
            facts = run_facts(g, rows, accuracy)
            if facts:
                text += " " + facts
            out.append(text)
        out.append("")
    return out


def own_run_section(assets: Path, stage: str, title: str) -> list[str]:
    """The last ``--stage STAGE`` run (which writes ``benchmarks/STAGE.md``), if there is one, as a section."""
    path = assets / f"{stage}.md"
    if not path.exists():
        return []
    body = path.read_text().splitlines()
    body = body[1:] if body and body[0].startswith("# ") else body
    return [f"## {title}", "", f"From the last `python -m benchmarks --stage {stage}` run "
            f"([benchmarks/{stage}.md](benchmarks/{stage}.md); its own run, not this one's):", *body, ""]


def fuzz_section(assets: Path) -> list[str]:
    """The last IO fuzzing run (``--stage fuzz`` writes ``benchmarks/fuzz.md``), if there is one, as a section."""
    return own_run_section(assets, "fuzz", "IO fuzzing")


def batch_section(assets: Path) -> list[str]:
    """The last batch throughput run (``--stage batch`` writes ``benchmarks/batch.md``), if any, as a section."""
    return own_run_section(assets, "batch", "Datasets: batch throughput")


def write_report(out_dir: Path, meta, cfg, rows, accuracy, check, goals, profiles, log):
    """Write ``out_dir/benchmarks.md`` and ``out_dir/benchmarks/`` (results.json, plots) from one run.

    The sections, in order: machine and software, the goal table with the
    profile-based notes on missed goals, one timing table (and plot) per
    stage, the 750k correctness check and the accuracy tables.
    """
    out_dir = Path(out_dir)
    assets = out_dir / "benchmarks"
    assets.mkdir(parents=True, exist_ok=True)
    plots, exponents, acc_plot = make_plots(assets, rows, accuracy, log) if cfg.plots else ({}, {}, None)
    data = {"meta": meta, "rows": rows, "accuracy": accuracy, "check_750k": check, "goals": goals,
            "profiles": profiles, "growth_exponents": exponents}
    for g in data["goals"]:
        g.pop("rows_full", None)
    (assets / "results.json").write_text(json.dumps(data, indent=1, default=_json_default))
    v = meta["versions"]
    lines = ["# Benchmarks and accuracy report", "",
             f"Generated by `{meta['command'].strip()}` (preset `{meta['preset']}`) on **{meta['date']}** "
             f"in {meta['elapsed_s'] / 60:.1f} minutes. Raw numbers: [benchmarks/results.json](benchmarks/results.json).",
             "",
             f"**Machine:** {meta['cpu']}, {meta['nproc']} cpus ({meta['machine']}, {meta['system']}"
             + (f", {meta['memory_gb']} GB" if meta.get("memory_gb") else "") + "), shared with other jobs "
             f"(load average {meta['load_average_start']:.2f} at the start, {meta['load_average_end']:.2f} at the end): "
             "compare ratios within this run, not absolute times across runs.",
             "",
             f"**Software:** Python {v['python']}, numpy {v['numpy']}, scipy {v['scipy']}, pyhalfedge {v['pyhalfedge']}"
             + (f" (git {meta['git']})" if meta.get("git") else "") + "; peers: "
             + ", ".join(f"{k} {v[k]}" for k in ("openmesh", "libigl", "potpourri3d", "gpytoolbox", "pygeodesic")
                         if v.get(k) and k not in meta["missing_peers"])
             + "; linear-solver backends: " + ", ".join(f"{k} {v[k]}" for k in ("pypardiso", "cholespy", "qdldl", "pyamg")
                                                         if v.get(k))
             + f" (`auto` -> `{meta['auto_backend']}`"
             + (f", `{meta['auto_backend_small']}` below {meta['auto_small_n']:,} unknowns"
                if meta.get("auto_backend_small", meta["auto_backend"]) != meta["auto_backend"] else "")
             + ").", ""]
    for name, why in meta["missing_peers"].items():
        lines.append(f"- {name}: {why}; its columns are skipped.")
    for note in meta.get("notes", []):
        lines.append(f"- {note}")
    if meta["missing_peers"] or meta.get("notes"):
        lines.append("")
    lines.append("Reproduce: `python -m benchmarks --sizes medium --out docs` from the repository root "
                 "(`--sizes large` adds timed heat rows at 750k vertices, "
                 "`--quick` is a two-minute smoke test; `python -m benchmarks --help` for the options).")
    lines.append("")
    lines += goals_section(goals, profiles, meta, rows, accuracy)
    lines += ["## Timings", "",
              f"Median wall-clock time of {cfg.repeat} runs after one warm-up, ours and the peers alternating "
              f"round by round in one process. Runs slower than {cfg.slow:g} s are not repeated beyond a "
              f"{cfg.budget:g} s budget per implementation and stage and their first run counts "
              "(¹: a single run). Ours runs in the scopes each table names: from (V, F) (`SurfaceMesh(V, F)` "
              "timed), on a built mesh (a fresh `SurfaceMesh(V, F)` made before the timer starts, nothing derived "
              "cached), cold / warm for the loop. The plots show the mesh family of each "
              "stage (icospheres for the core stages, subdivided spot for the heat method) on log-log axes; the "
              "legend gives the growth exponent k of time ~ n^k fitted over the sizes from 10k up.", ""]
    for stage, (title, _axis, what) in H.STAGES.items():
        srows = [r for r in rows if r["stage"] == stage]
        if not srows:
            continue
        lines += [f"### {title}", "", what, ""]
        lines += timing_table(stage, srows)
        lines.append("")
        if stage in plots:
            lines += [f"![{title}](benchmarks/{plots[stage]})", ""]
    lines += check_section(check)
    if accuracy:
        lines += accuracy_section(accuracy)
        if acc_plot:
            lines += [f"![accuracy against t_coef](benchmarks/{acc_plot})", ""]
    md = out_dir / "benchmarks.md"
    lines += batch_section(assets)
    lines += fuzz_section(assets)
    md.write_text("\n".join(lines).rstrip() + "\n")
    total = sum(p.stat().st_size for p in assets.iterdir()) + md.stat().st_size
    log(f"output: {md} and {assets}/ ({total / 1e6:.2f} MB)")
    return md
