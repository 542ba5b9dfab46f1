"""halfedge.batch and ``halfedge batch``: one row per mesh, error rows, resume, Dask equals the process pool."""

from __future__ import annotations

import json

import numpy as np
import pytest

from conftest import require_package

import halfedge as he
from halfedge import shapes


@pytest.fixture(scope="module")
def batch():
    require_package("pandas", "batch", "halfedge.batch returns pandas DataFrames")
    from halfedge import batch
    return batch


GOOD = {
    "torus.obj": lambda: shapes.torus(14, 8, 1.0, 0.4),
    "sphere.ply": lambda: shapes.icosphere(2),
    "disk.off": lambda: shapes.disk(3),
    "cube.obj": lambda: shapes.cube(),
}


@pytest.fixture(scope="module")
def folder(tmp_path_factory):
    """Four good meshes, two broken files and a non-manifold one (and a file batch must not collect)."""
    d = tmp_path_factory.mktemp("meshes")
    for name, build in GOOD.items():
        he.write_mesh(d / name, build())
    (d / "sub").mkdir()
    he.write_mesh(d / "sub" / "small-torus.obj", shapes.torus(8, 6, 1.0, 0.3))
    (d / "truncated.off").write_text("OFF\n3 1 0\n0 0 0\n")
    (d / "garbage.ply").write_bytes(b"\x00\x01 not a ply file\n")
    (d / "fin.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n")
    (d / "notes.txt").write_text("not a mesh")
    return d


BAD = {"truncated.off", "garbage.ply", "fin.obj"}


def _cli_error(capsys, command, path) -> str:
    from halfedge.apps.cli import main
    assert main([command, str(path), "-q"]) == 1
    err = capsys.readouterr().err.strip()
    prefix = f"halfedge {command}: error: "
    assert err.startswith(prefix)
    return err[len(prefix):]


def test_one_row_per_mesh_with_errors(batch, folder, capsys):
    from halfedge.apps import info
    table = batch.run("info", [folder], workers=1)
    names = [p.rsplit("/", 1)[-1] for p in table["path"]]
    assert sorted(names) == sorted(list(GOOD) + ["small-torus.obj"] + list(BAD))
    assert table["path"].is_unique and table["hash"].str.len().eq(64).all()
    for row in table.itertuples():
        name = row.path.rsplit("/", 1)[-1]
        if name in BAD:
            assert row.status == "error"
            assert row.error == _cli_error(capsys, "info", row.path)     # the CLI's own one-line message
            assert row.error.startswith(row.error_class + ": ")
        else:
            assert row.status == "ok" and row.manifold == True  # noqa: E712 (a pandas boolean)
            s = info.summary(he.read_mesh(row.path))
            for key in ("vertices", "faces", "genus", "boundary_loops", "obtuse_faces"):
                assert getattr(row, key) == s[key], (name, key)
            assert row.edge_length_mean == s["edge_length_mean"]
            assert row.degenerate_faces == len(s["degenerate_faces"])
            assert json.loads(row.boundary_loop_sizes) == s["boundary_loop_sizes"]
    fin = table[table["path"].str.endswith("fin.obj")].iloc[0]
    assert fin.error_class == "NonManifoldEdgeError" and fin.manifold == False  # noqa: E712


def test_other_jobs_and_options(batch, folder):
    good = [str(folder / name) for name in GOOD]
    g = batch.run("geodesics", good + [str(folder / "fin.obj")], workers=1, options={"source": [1]})
    assert list(g["status"]) == ["ok"] * 4 + ["error"]
    assert (g["sources"][:4] == "1").all() and (g["distance_max"][:4] > 0).all()
    c = batch.run("curvature", good[:2], workers=1, options={"kind": "mean"})
    assert (c["residual"] < 1e-8).all() and "H_median" in c
    s = batch.run("spectrum", good[1:2], workers=1, options={"k": 4})
    assert abs(s["eigenvalue_0"][0]) < 1e-8 and s["eigenvalue_3"][0] > 0
    r = batch.run("repair", [folder / "fin.obj"], workers=1)
    assert r["status"][0] == "ok" and r["non_manifold_edges"][0] == 1
    f = batch.run("geodesics", good[:1], workers=1, options=["--farthest", "3"])
    assert len(f["sources"][0].split()) == 3 and f["sources"][0].startswith("0 ")
    with pytest.raises(ValueError, match="invalid options"):
        batch.run("geodesics", good, options=["--bogus"])
    with pytest.raises(ValueError, match="no option"):
        batch.run("info", good, options={"nonsense": 1})
    with pytest.raises(KeyError, match="unknown job"):
        batch.run("nojob", good)


def test_time_limit_row(batch, tmp_path):
    he.write_mesh(tmp_path / "big.obj", shapes.icosphere(5))
    table = batch.run("info", [tmp_path], workers=1, time_limit=1e-4)
    assert table["status"][0] == "timeout" and table["error_class"][0] == "MeshTimeoutError"


def test_resume_after_interrupt(batch, folder, tmp_path):
    out = tmp_path / "t.csv"
    seen = []

    def stop_after_three(row):
        if isinstance(row, dict):
            seen.append(row)
            if len(seen) == 3:
                raise KeyboardInterrupt
    with pytest.raises(KeyboardInterrupt):
        batch.run("info", [folder], workers=1, out=out, progress=stop_after_three)
    assert not out.exists()                                      # interrupted: only the journal
    partial = batch.read_table(out)
    assert len(partial) == 3

    calls = []
    table = batch.run("info", [folder], workers=1, out=out, resume=True, progress=calls.append)
    n = len(GOOD) + 1 + len(BAD)
    assert calls[0] == n - 3 and len(calls) == 1 + n - 3          # only the missing meshes are computed
    assert len(table) == n and out.exists()
    assert not out.with_name(out.name + ".partial.jsonl").exists()
    kept = table.set_index("path").loc[partial["path"], "seconds"]
    assert np.allclose(kept.to_numpy(float), partial["seconds"].to_numpy(float))   # not recomputed
    calls.clear()
    again = batch.run("info", [folder], workers=1, out=out, resume=True, progress=calls.append)
    assert calls == [0] and len(again) == n
    with pytest.raises(ValueError, match="rows of the info job"):
        batch.run("curvature", [folder], workers=1, out=out, resume=True)


def test_resume_recomputes_a_changed_file(batch, tmp_path):
    he.write_mesh(tmp_path / "a.obj", shapes.torus(10, 6, 1.0, 0.4))
    he.write_mesh(tmp_path / "b.obj", shapes.icosphere(1))
    out = tmp_path / "t.parquet"
    require_package("pyarrow", "batch", "Parquet tables")
    first = batch.run("info", [tmp_path], workers=1, out=out)
    he.write_mesh(tmp_path / "b.obj", shapes.icosphere(2))
    calls = []
    table = batch.run("info", [tmp_path], workers=1, out=out, resume=True, progress=calls.append)
    assert calls[0] == 1 and len(table) == 2 and table["path"].is_unique
    assert table["hash"][0] == first["hash"][0] and table["hash"][1] != first["hash"][1]
    assert table["vertices"][1] == shapes.icosphere(2).n_vertices


def _comparable(frame):
    frame = frame.drop(columns=[c for c in frame.columns if c.startswith("seconds")])
    frame = frame.sort_values("path").reset_index(drop=True)
    return frame.astype(object).where(frame.notna(), None)


@pytest.fixture(scope="module")
def thirty(folder, tmp_path_factory):
    """30 generated meshes (tori, spheres, disks, OBJ/OFF/PLY) and the broken files of ``folder``."""
    d = tmp_path_factory.mktemp("thirty")
    for i in range(30):
        mesh = (shapes.torus(10 + i, 6 + i // 3, 1.0, 0.4), shapes.icosphere(1 + i % 3), shapes.disk(2 + i % 5))[i % 3]
        he.write_mesh(d / f"m{i:02d}.{('obj', 'off', 'ply')[i % 3]}", mesh)
    for name in BAD:
        (d / name).write_bytes((folder / name).read_bytes())
    return d


def test_dask_equals_process_pool(batch, thirty, tmp_path):
    distributed = require_package("distributed", "batch", "the Dask path of halfedge.batch")
    require_package("pyarrow", "batch", "Parquet tables")
    folder = thirty
    pool = batch.run("info", [folder], workers=2, out=tmp_path / "pool.parquet")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster, distributed.Client(cluster) as client:
        dask = batch.run("info", [folder], client, out=tmp_path / "dask.parquet")
        dask_geo = batch.run("geodesics", [folder], client)
        by_address = batch.run("info", [folder], cluster.scheduler_address)     # --scheduler ADDRESS
        assert _comparable(by_address).to_dict("records") == _comparable(dask).to_dict("records")
        big = tmp_path / "big"
        big.mkdir()
        he.write_mesh(big / "big.obj", shapes.icosphere(5))
        late = batch.run("info", [big], client, time_limit=1e-3)        # the thread fallback of the time limit
        assert late["status"][0] == "timeout" and late["error_class"][0] == "MeshTimeoutError"
    serial_geo = batch.run("geodesics", [folder], workers=1)
    for a, b in ((pool, dask), (serial_geo, dask_geo)):
        a, b = _comparable(a), _comparable(b)
        assert list(a.columns) == list(b.columns)
        assert a.to_dict("records") == b.to_dict("records")
    assert _comparable(batch.read_table(tmp_path / "dask.parquet")).to_dict("records") == \
        _comparable(dask).to_dict("records")
    assert len(dask) == 33 and (dask["status"] == "error").sum() == len(BAD)


def test_cli(batch, folder, tmp_path, capsys):
    from halfedge.apps.cli import main
    out = tmp_path / "t.csv"
    assert main(["batch", "info", str(folder), str(folder / "*.obj"), "--out", str(out), "--pool",
                 "--workers", "2"]) == 0
    text = capsys.readouterr().out
    n = len(GOOD) + 1 + len(BAD)
    assert f"{n} rows ({n} computed" in text and f"{len(BAD)} error row(s)" in text
    assert len(batch.read_table(out)) == n
    assert main(["batch", "info", str(folder), "--out", str(out), "--pool", "--workers", "1", "--resume"]) == 0
    assert f"{n} rows (0 computed" in capsys.readouterr().out
    geo = tmp_path / "g.csv"
    assert main(["batch", "geodesics", str(folder / "torus.obj"), "--out", str(geo), "--pool", "--workers", "1",
                 "--job-args=--farthest 2 --cotan", "-q"]) == 0
    assert len(batch.read_table(geo)["sources"][0].split()) == 2
    assert main(["batch", "info", str(tmp_path / "nothing-*.obj"), "--out", str(out), "-q"]) == 1
    assert "no file matches" in capsys.readouterr().err


def _crash_on_fin(path, args):
    import os
    if path.endswith("fin.obj"):
        os._exit(3)                     # as a segfault or the OOM killer would: no exception, no row
    return {"size": os.path.getsize(path)}


def test_a_mesh_that_kills_its_worker(batch, folder, monkeypatch):
    """The process pool restarts; only the mesh that kills its worker gets an error row."""
    monkeypatch.setitem(batch.JOBS, "crash", batch.Job("crash", _crash_on_fin, "test job"))
    table = batch.run("crash", [folder], workers=2, time_limit=None)
    assert len(table) == len(GOOD) + 1 + len(BAD)
    bad = table[table["status"] != "ok"]
    assert list(bad["path"].str.rsplit("/", n=1).str[-1]) == ["fin.obj"]
    assert bad["error_class"].iloc[0] == "BrokenProcessPool" and "worker process died" in bad["error"].iloc[0]


def _crash_on_m06(path, args):
    import os
    if path.endswith("m06.obj"):
        os._exit(3)
    return {"size": os.path.getsize(path)}


def test_a_mesh_that_kills_its_worker_in_a_group(batch, thirty):
    """33 files on 2 workers run 4 to a task: the group's other meshes are run again, one mesh is lost."""
    assert len(batch._chunks(list(range(33)), 2)[0]) == 4
    batch.JOBS["crash06"] = batch.Job("crash06", _crash_on_m06, "test job")
    try:
        table = batch.run("crash06", [thirty], workers=2, time_limit=None)
    finally:
        del batch.JOBS["crash06"]
    assert len(table) == 33 and table["path"].is_unique
    bad = table[table["status"] != "ok"]
    assert list(bad["path"].str.rsplit("/", n=1).str[-1]) == ["m06.obj"]
    assert bad["error_class"].iloc[0] == "BrokenProcessPool"


def test_dask_a_mesh_that_kills_its_workers(batch, thirty, monkeypatch):
    """Dask: the group whose mesh kills its workers is run again one mesh per task; one error row."""
    distributed = require_package("distributed", "batch", "the Dask path of halfedge.batch")
    import dask
    from distributed.diagnostics.plugin import WorkerPlugin

    class CrashOnM06(WorkerPlugin):
        """Set up again on every restarted worker: adds the crash06 job."""

        def setup(self, worker):
            from halfedge import batch
            batch.JOBS["crash06"] = batch.Job("crash06", _crash_on_m06, "test job")

    monkeypatch.setitem(batch.JOBS, "crash06", batch.Job("crash06", _crash_on_m06, "test job"))
    with dask.config.set({"distributed.scheduler.allowed-failures": 0}):
        # not the default client: run() must use the one it is given
        with batch.local_cluster(2) as cluster, distributed.Client(cluster, set_as_default=False) as client:
            client.register_plugin(CrashOnM06(), name="crash06")
            table = batch.run("crash06", [thirty], client, time_limit=None)
    assert len(table) == 33 and table["path"].is_unique
    bad = table[table["status"] != "ok"]
    assert list(bad["path"].str.rsplit("/", n=1).str[-1]) == ["m06.obj"]
    assert bad["error_class"].iloc[0] == "KilledWorker" and "worker process died" in bad["error"].iloc[0]
    good = table[table["status"] == "ok"]
    assert (good["size"] > 0).all()


def _processes_naming(text: str) -> list:
    from pathlib import Path
    found = []
    for proc in Path("/proc").glob("[0-9]*"):
        try:
            if text.encode() in (proc / "cmdline").read_bytes():
                found.append(int(proc.name))
        except OSError:
            pass
    return found


def test_resume_after_the_run_is_killed(batch, tmp_path):
    """SIGKILL the ``halfedge batch`` process halfway: --resume computes only the missing rows."""
    import os
    import signal
    import subprocess
    import sys
    import time
    folder = tmp_path / "meshes"
    folder.mkdir()
    for i in range(12):
        he.write_mesh(folder / f"t{i:02d}.obj", shapes.torus(110 + i, 55, 1.0, 0.4))
    out = tmp_path / "t.csv"
    journal = tmp_path / "t.csv.partial.jsonl"
    cmd = [sys.executable, "-m", "halfedge.apps.cli", "batch", "geodesics", str(folder), "--out", str(out),
           "--pool", "--workers", "2", "-q"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and proc.poll() is None:
        if journal.exists() and journal.read_text().count("\n") >= 3:
            break
        time.sleep(0.02)
    os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    deadline = time.monotonic() + 10                     # its pool workers follow it
    while time.monotonic() < deadline and _processes_naming(str(out)):
        time.sleep(0.1)
    assert not _processes_naming(str(out)), "pool workers outlived the killed run"
    assert not out.exists(), "the run ended before it could be killed"
    done = batch.read_table(out)
    assert 3 <= len(done) < 12
    calls = []
    table = batch.run("geodesics", [folder], workers=1, out=out, resume=True, progress=calls.append)
    assert calls[0] == 12 - len(done) and len(table) == 12 and (table["status"] == "ok").all()
    kept = table.set_index("path").loc[done["path"], "seconds"]
    assert np.allclose(kept.to_numpy(float), done["seconds"].to_numpy(float))


def test_docstring_examples(batch):
    """The examples of halfedge.batch and of the command functions it reuses run as written."""
    import doctest
    from halfedge.apps import common, curvature, geodesics
    for module in (batch, common, curvature, geodesics):
        result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
        assert result.failed == 0, module.__name__
    assert doctest.testmod(batch).attempted >= 10


def _malloc_variable():
    import os
    return os.environ.get("MALLOC_TRIM_THRESHOLD_")


def test_local_cluster_workers_keep_the_default_malloc(batch, monkeypatch):
    """Dask's MALLOC_TRIM_THRESHOLD_ (left in this process by an earlier cluster) is not given to the workers."""
    distributed = require_package("distributed", "batch", "the Dask path of halfedge.batch")
    import dask
    dask_value = str(dask.config.get("distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_"))
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", dask_value)      # what a default LocalCluster leaves behind
    with batch.local_cluster(1) as cluster, distributed.Client(cluster) as client:
        assert client.submit(_malloc_variable).result() is None
        assert len(client.scheduler_info()["workers"]) == 1
    assert _malloc_variable() == dask_value                         # this process's environment is restored


def test_time_limit_interrupts_a_worker_thread(batch):
    """Off the main thread the limit stops the computation itself, and nothing fires after a mesh ends in time."""
    import threading
    import time as clock

    ticks = [0]

    def spin():                          # pure Python: interruptible at every instruction
        end = clock.monotonic() + 10.0
        while clock.monotonic() < end:
            ticks[0] += 1
        return "finished"

    out = {}

    def worker():
        start = clock.monotonic()
        try:
            batch._with_time_limit(spin, 0.2)
        except batch.MeshTimeoutError as exc:
            out["error"] = str(exc)
        out["elapsed"] = clock.monotonic() - start
        seen = ticks[0]
        out["in_time"] = [batch._with_time_limit(lambda: i, 0.05) for i in range(20)]
        clock.sleep(0.3)                 # past the short limits: no late exception may arrive here
        out["after"] = "quiet"
        out["spin_stopped"] = ticks[0] == seen       # interrupted, not left running in another thread

    thread = threading.Thread(target=worker)
    thread.start()
    thread.join(20.0)
    assert not thread.is_alive()
    assert "time limit of 0.2 s" in out["error"]
    assert 0.15 < out["elapsed"] < 2.0
    assert out["in_time"] == list(range(20)) and out["after"] == "quiet" and out["spin_stopped"]
