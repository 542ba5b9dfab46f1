"""Smoke test of the benchmark harness: ``python -m benchmarks --quick`` (tiny meshes, < 2 minutes).

The full report (``--sizes medium``) is not part of the test suite.  Peers
are optional: the harness never fails because one is missing, which the
second run checks by leaving all of them out.
"""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def run_harness(out, *extra, timeout=150):
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = subprocess.run([sys.executable, "-m", "benchmarks", "--quick", "--out", str(out), *extra],
                          cwd=REPO, env=env, capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return proc


def test_quick_run_writes_report_json_and_plots(tmp_path):
    run_harness(tmp_path)
    md = (tmp_path / "benchmarks.md").read_text()
    data = json.loads((tmp_path / "benchmarks" / "results.json").read_text())
    assert "## Goals" in md and "## Timings" in md
    assert data["meta"]["nproc"] >= 1 and data["meta"]["versions"]["numpy"]
    stages = {row["stage"] for row in data["rows"]}
    assert {"obj_read", "build", "loop", "lm_voronoi", "gradient"} <= stages
    for row in data["rows"]:
        ours = row["contestants"][row["primary"]]
        assert ours["error"] is None, (row["case"], row["stage"], ours["error"])
        assert ours["median"] > 0 and len(ours["wall"]) == ours["runs"] >= 1
    assert all(g["status"] in ("met", "missed", "not measured", "partly measured") for g in data["goals"])
    pytest.importorskip("matplotlib")
    assert list((tmp_path / "benchmarks").glob("time_*.png"))


def test_missing_peers_are_skipped_not_fatal(tmp_path):
    run_harness(tmp_path, "--skip-peers", "all", "--stages", "build,obj_read,lm_voronoi", "--no-plots")
    md = (tmp_path / "benchmarks.md").read_text()
    assert "- openmesh: skipped" in md and "- libigl: skipped" in md
    data = json.loads((tmp_path / "benchmarks" / "results.json").read_text())
    assert {row["stage"] for row in data["rows"]} == {"build", "obj_read", "lm_voronoi"}
    assert all(row["peers"] == [] for row in data["rows"])
    build = next(g for g in data["goals"] if g["id"] == "build")
    assert build["status"] == "not measured"
