"""Smoke test of the benchmark harness: ``python -m benchmarks --quick`` (tiny meshes, well under 2 minutes).

The full report (``--sizes medium``) is not part of the test suite.  Peers
are optional: the harness never fails because one is missing, which the
second run checks by leaving all of them out.  The goal logic (scopes, the
worse of two vertex orders, accuracy failures, no slack) is also checked on
hand-made rows, where the expected verdict is known.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import require_package

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from benchmarks import harness as H  # noqa: E402
from benchmarks import report as R  # noqa: E402


def run_harness(out, *extra, timeout=240):
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-m", "benchmarks", "--quick", "--out", str(out), *extra],
                          cwd=REPO, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc


@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    out = tmp_path_factory.mktemp("bench-quick")
    run_harness(out)
    md = (out / "benchmarks.md").read_text()
    data = json.loads((out / "benchmarks" / "results.json").read_text())
    return out, md, data


def rows_of(data, stage):
    rows = [r for r in data["rows"] if r["stage"] == stage]
    assert rows, f"no {stage} row in the quick run"
    return rows


def test_quick_run_writes_report_json_and_plots(quick):
    out, md, data = quick
    assert "## Goals" in md and "## Timings" in md
    assert data["meta"]["nproc"] >= 1 and data["meta"]["versions"]["numpy"]
    stages = {row["stage"] for row in data["rows"]}
    assert {"obj_read", "build", "loop", "lm_voronoi", "lm_barycentric", "gradient", "intrinsic",
            "heat_precompute"} <= stages
    for row in data["rows"]:
        ours = row["contestants"][row["primary"]]
        assert ours["error"] is None, (row["case"], row["stage"], ours["error"])
        assert ours["median"] > 0 and len(ours["wall"]) == ours["runs"] >= 1
        assert row["primary"] == next(iter(row["scopes"].values()))
        assert set(row["group"]) == set(row["ours"])
    assert all(g["status"] in ("met", "missed", "not measured") for g in data["goals"])
    assert "cholmod" not in md and "scikit-sparse" not in md
    require_package("matplotlib", "bench")
    assert list((out / "benchmarks").glob("time_*.png"))


def test_operator_rows_have_both_scopes(quick):
    _, md, data = quick
    for stage in ("lm_voronoi", "lm_barycentric", "gradient", "laplace"):
        for row in rows_of(data, stage):
            assert list(row["scopes"]) == [H.VF, H.BUILT], (stage, row["scopes"])
            vf, built = (row["contestants"][row["scopes"][g]]["median"] for g in (H.VF, H.BUILT))
            assert vf > 0 and built > 0
    assert "ours from (V, F) / libigl" in md and "ours on a built mesh / libigl" in md
    goals = {g["id"]: g for g in data["goals"]}
    assert goals["lm_vf"]["target"] == "<= 1x" and "from (V, F)" in goals["lm_vf"]["title"]
    assert goals["lm_built"]["target"] == "<= 0.8x" and "on a built mesh" in goals["lm_built"]["title"]
    assert "from (V, F)" in goals["intrinsic"]["title"]
    assert all("from (V, F)" in goals[k]["title"] for k in ("heat_pre_47k", "heat_pre_187k"))


def test_heat_precompute_is_timed_from_arrays(quick):
    _, _, data = quick
    for row in rows_of(data, "heat_precompute"):
        vf = [n for n in row["ours"] if row["group"][n] == H.VF]
        built = [n for n in row["ours"] if row["group"][n] == H.BUILT]
        assert len(vf) >= 1 and len(built) == 1
        assert row["primary"] == row["scopes"][H.VF] and built == [f"ours[default] {H.BUILT}"]
    for row in rows_of(data, "heat_source"):        # the query stages use the from-(V, F) solvers only
        assert all(row["group"][n] == H.PREFACTORED for n in row["ours"])
        assert not any(H.BUILT in n for n in row["ours"])


def test_build_rows_have_natural_and_shuffled_ratios(quick):
    _, md, data = quick
    for row in rows_of(data, "build"):
        assert list(row["scopes"]) == [H.NATURAL, H.SHUFFLED]
        if "openmesh" in row["peers"]:
            assert row["vs"]["openmesh"] == [H.NATURAL]
            assert row["vs"]["openmesh (shuffled)"] == [H.SHUFFLED]
    build = next(g for g in data["goals"] if g["id"] == "build")
    assert build["target"] == "<= 0.7x" and "shuffled" in build["title"]
    if "openmesh" not in data["meta"]["missing_peers"]:
        assert "ours (shuffled) / openmesh (shuffled)" in md


def test_loop_goal_is_cold_with_warm_beside_it(quick):
    _, md, data = quick
    for row in rows_of(data, "loop"):
        assert list(row["scopes"]) == [H.COLD, H.WARM]
        cold, warm = (row["contestants"][n]["median"] for n in ("ours (cold)", "ours (warm)"))
        assert cold > 0 and warm > 0
    loop = next(g for g in data["goals"] if g["id"] == "loop")
    assert "cold" in loop["title"]
    if "openmesh" not in data["meta"]["missing_peers"]:
        assert loop["rows"] and all(x["group"] == H.COLD and x["peer_name"] == "openmesh (cold)"
                                    for x in loop["rows"])
        assert "warm (not counted)" in loop["measured"]


def test_intrinsic_pairs_do_equal_work(quick):
    _, md, data = quick
    tufted = (H.VF + H.TUFTED, H.BUILT + H.TUFTED)
    for row in rows_of(data, "intrinsic"):
        assert list(row["scopes"]) == [H.VF, H.BUILT, *tufted]
        if "robust_laplacian" in row["peers"]:
            assert row["vs"]["robust_laplacian"] == list(tufted)
        if "libigl" in row["peers"]:
            assert row["vs"]["libigl"] == [H.VF, H.BUILT]
    if any("robust_laplacian" in r["peers"] for r in rows_of(data, "intrinsic")):
        notes = [n for n in data["meta"]["notes"] if "against robust_laplacian.mesh_laplacian" in n]
        assert notes
        for note in notes:                 # the same L and M: equal work, verified
            dl, dm = (float(part.split("= ")[1].split(",")[0]) for part in note.split("max |d")[1:])
            assert dl < 1e-10 and dm < 1e-10, note


def test_missing_peers_are_skipped_not_fatal(tmp_path):
    run_harness(tmp_path, "--skip-peers", "all", "--stages", "build,obj_read,lm_voronoi", "--no-plots")
    md = (tmp_path / "benchmarks.md").read_text()
    assert "- openmesh: skipped" in md and "- libigl: skipped" in md
    data = json.loads((tmp_path / "benchmarks" / "results.json").read_text())
    assert {row["stage"] for row in data["rows"]} == {"build", "obj_read", "lm_voronoi"}
    assert all(row["peers"] == [] for row in data["rows"])
    build = next(g for g in data["goals"] if g["id"] == "build")
    assert build["status"] == "not measured" and "openmesh not installed" in build["measured"]


# ------------------------------------------------------------------------------ goal logic on made-up rows

def _rec(t):
    return {"median": t, "wall": [t], "runs": 1, "error": None}


def _row(stage, n_faces, ours, peers, vs=None, case="m"):
    """A result row: ``ours`` maps (name, group) -> time, ``peers`` name -> time."""
    contestants = {name: _rec(t) for (name, _g), t in ours.items()}
    contestants.update({p: _rec(t) for p, t in peers.items()})
    scopes = {}
    for name, g in ours:
        scopes.setdefault(g, name)
    return {"case": case, "family": "icosphere", "level": 0, "stage": stage, "n_vertices": n_faces // 2,
            "n_faces": n_faces, "primary": next(iter(scopes.values())), "scopes": scopes,
            "group": {name: g for name, g in ours}, "vs": vs or {p: None for p in peers},
            "ours": [name for name, _ in ours], "peers": list(peers), "contestants": contestants}


META = {"missing_peers": {}}


def _goal(goals, gid):
    return next(g for g in goals if g["id"] == gid)


def test_build_goal_counts_the_worse_vertex_order():
    row = _row("build", 300_000, {("ours", H.NATURAL): 0.05, ("ours (shuffled)", H.SHUFFLED): 0.05},
               {"openmesh": 0.1, "openmesh (shuffled)": 0.06},
               vs={"openmesh": [H.NATURAL], "openmesh (shuffled)": [H.SHUFFLED]})
    goal = _goal(R.evaluate_goals([row], None, None, META), "build")
    assert goal["status"] == "missed"            # natural 0.5x would pass; shuffled 0.83x does not
    assert goal["worst"]["group"] == H.SHUFFLED and goal["worst"]["ratio"] == pytest.approx(0.05 / 0.06)
    row["contestants"]["openmesh (shuffled)"] = _rec(0.08)
    assert _goal(R.evaluate_goals([row], None, None, META), "build")["status"] == "met"


def test_lm_goals_read_their_own_scope():
    row = _row("lm_voronoi", 1_310_720, {("ours from (V, F)", H.VF): 0.9, ("ours on a built mesh", H.BUILT): 0.7},
               {"libigl": 1.0})
    goals = R.evaluate_goals([row], None, None, META)
    assert _goal(goals, "lm_vf")["status"] == "met"          # 0.9 <= 1.0
    assert _goal(goals, "lm_built")["status"] == "met"       # 0.7 <= 0.8
    row["contestants"]["ours on a built mesh"] = _rec(0.85)
    goals = R.evaluate_goals([row], None, None, META)
    assert _goal(goals, "lm_vf")["status"] == "met" and _goal(goals, "lm_built")["status"] == "missed"
    small = _row("lm_voronoi", 5_000, {("ours from (V, F)", H.VF): 5.0, ("ours on a built mesh", H.BUILT): 5.0},
                 {"libigl": 1.0})
    assert _goal(R.evaluate_goals([small], None, None, META), "lm_vf")["status"] == "not measured"


def _accuracy(ours, peer, failed=0):
    rec = lambda m, f=0: {"1": {"mean_of_mean": None if f else m, "max_of_max": None if f else m,  # noqa: E731
                                "failed_sources": f, "n_sources": 4}}
    return {"sweep": [1.0], "notes": [], "cases": {"spot": {
        "n_vertices": 10, "n_faces": 16, "closed": True, "reference": "exact", "sources": [0, 1, 2, 3],
        "methods": {"ours": rec(ours, failed), "libigl": rec(peer), R.PP_DEFAULT: rec(peer)}}}}


def test_accuracy_goal_has_no_slack_and_counts_failures():
    def status(acc):
        return _goal(R.evaluate_goals([], acc, None, META), "accuracy")["status"]
    assert status(_accuracy(0.0100, 0.0100)) == "met"           # equal: at or better
    assert status(_accuracy(0.01005, 0.0100)) == "missed"       # 0.5% worse: no slack any more
    assert status(_accuracy(0.0090, 0.0100)) == "met"
    assert status(_accuracy(0.0010, 0.0100, failed=1)) == "missed"   # a raised source is a failure
    assert "failed on 1/4" in _goal(R.evaluate_goals([], _accuracy(0.001, 0.01, failed=1), None, META),
                                    "accuracy")["measured"]


def test_refine_precompute_goal_divides_by_the_unrefined_default():
    assert "refine_precompute" in H.HEAT and "refine_precompute" in H.STAGES
    row = _row("refine_precompute", 93_696, {("ours (refine=True)", H.VF): 2.5}, {H.UNREFINED: 1.8})
    goal = _goal(R.evaluate_goals([row], None, None, META), "refine_pre_50k")
    assert goal["status"] == "met" and goal["worst"]["ratio"] == pytest.approx(2.5 / 1.8, rel=1e-12, abs=0.0)
    row["contestants"][H.UNREFINED] = _rec(1.2)
    assert _goal(R.evaluate_goals([row], None, None, META), "refine_pre_50k")["status"] == "missed"   # 2.08x
    small = _row("refine_precompute", 5_856, {("ours (refine=True)", H.VF): 0.3}, {H.UNREFINED: 0.1})
    assert _goal(R.evaluate_goals([small], None, None, META), "refine_pre_50k")["status"] == "not measured"


def test_refine_sliver_goal_reads_the_coarse_sliver_meshes_of_the_battery():
    def case(n, angle, refined, peer):
        return {"n_vertices": n, "min_angle": angle, "verdict": {"status": "not measured"},
                "methods": {R.REFINED: {"mean": refined}, "potpourri3d": {"mean": peer}}}

    def goal(cases):
        return _goal(R.evaluate_goals([], {"battery": {"cases": cases}}, None, META), "refine_slivers")
    assert goal({"a": case(200, 1.0, 0.001, 0.003), "fine": case(50_000, 1.0, 0.01, 0.003),
                 "good angles": case(200, 20.0, 0.01, 0.003)})["status"] == "met"
    missed = goal({"a": case(200, 1.0, 0.001, 0.003), "b": case(300, 2.0, 0.0022, 0.004)})
    assert missed["status"] == "missed" and "b (0.55x)" in missed["measured"]
    assert goal({"a": case(200, 1.0, None, 0.003)})["status"] == "missed"          # refine=True failed
    assert goal({"fine": case(50_000, 1.0, 0.01, 0.003)})["status"] == "not measured"


def test_polygon_heat_rows_time_ours_from_arrays_against_potpourri3d(quick):
    require_package("potpourri3d", "test")
    _, md, data = quick
    rows = rows_of(data, "polygon_heat")
    assert {r["case"] for r in rows} == {"quad torus 48x24", "quad sphere 6x16^2"}      # the quick preset's two
    for row in rows:
        assert list(row["scopes"]) == [H.VF, H.BUILT], row["scopes"]
        assert row["n_faces"] in (1152, 1536)
        for name in ("ours from (V, F)", "ours on a built mesh", "potpourri3d"):
            record = row["contestants"][name]
            assert record["error"] is None and record["median"] > 0, (name, record)
    assert "Heat geodesics on quad and Catmull-Clark meshes" in md
