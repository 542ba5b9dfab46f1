"""The ``halfedge`` command line apps (halfedge.apps).

Every subcommand runs in-process through ``main(argv)`` under polyscope's
``openGL_mock`` backend (``--gl mock``: no pixels, fast), with and without
MESH, and on spot / bunnyhead (skipped when ../shared/data is absent). One
subprocess test renders with EGL and checks the PNG (skipped with the reason
where EGL is missing); one runs the installed ``halfedge`` script.
"""

from __future__ import annotations

import os
import shutil
import struct
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("polyscope", reason="the apps need polyscope: pip install 'pyhalfedge[viz]'")

from halfedge.apps import cli  # noqa: E402
from halfedge.apps.cli import main  # noqa: E402

MOCK = ["--gl", "mock", "--size", "320x240"]


def run(capsys, *argv):
    """main(argv) in-process: (exit code, stdout, stderr)."""
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code, err, *fragments):
    assert code != 0
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1, err
    assert "Traceback" not in err
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


# ------------------------------------------------------------------ every subcommand, default meshes
@pytest.mark.parametrize("command, extra, expect", [
    ("warmup", [], "f = linear"),
    ("warmup", ["--function", "both"], "f = sin"),
    ("gradient", [], "a source"),
    ("laplacian", [], "row sums"),
    ("laplace", [], "maximum principle"),
    ("heat", [], "div X at the source"),
    ("geodesics", [], "only the right-hand side changes"),
    ("circulate", [], "outgoing_halfedges(0)"),
    ("circulate", ["--vertex", "7"], "boundary halfedge"),
    ("circulate", ["--face", "3"], "face_halfedges(3)"),
])
def test_subcommand_default_mesh_writes_picture(capsys, tmp_path, command, extra, expect):
    png = tmp_path / f"{command}.png"
    code, out, err = run(capsys, command, *MOCK, "--screenshot", png, *extra)
    assert code == 0, err
    assert "no MESH given" in out
    assert expect in out
    assert png.exists() and png.stat().st_size > 0
    assert f"wrote {png}" in out


def test_info_default_mesh(capsys):
    code, out, err = run(capsys, "info")
    assert code == 0, err
    for word in ("vertices 4,608", "genus 1", "closed", "smallest", "degenerate faces: none", "triangle mesh"):
        assert word in out


def test_identities_default_mesh_all_hold(capsys):
    code, out, err = run(capsys, "identities")
    assert code == 0, err
    assert "FAIL" not in out
    assert "all identities hold" in out
    assert out.count(" ok") >= 9


def test_quiet_prints_nothing(capsys, tmp_path):
    code, out, err = run(capsys, "geodesics", *MOCK, "-q", "--screenshot", tmp_path / "g.png")
    assert code == 0
    assert out == "" and err == ""
    assert (tmp_path / "g.png").exists()


def test_no_screenshot_writes_nothing(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "heat", *MOCK, "--no-screenshot")
    assert code == 0, err
    assert list(tmp_path.iterdir()) == []


def test_default_picture_name_in_current_directory(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "warmup", *MOCK)
    assert code == 0, err
    assert (tmp_path / "warmup.png").exists()


def test_environment_variable_selects_backend(capsys, tmp_path, monkeypatch):
    monkeypatch.setenv("HALFEDGE_GL", "mock")
    code, out, err = run(capsys, "warmup", "--screenshot", tmp_path / "w.png")
    assert code == 0, err
    monkeypatch.setenv("HALFEDGE_GL", "nonsense")
    code, out, err = run(capsys, "warmup", "--screenshot", tmp_path / "w.png")
    assert_one_line_error(code, err, "HALFEDGE_GL")


# ------------------------------------------------------------------ the real meshes
def test_info_spot(capsys, spot_path):
    code, out, err = run(capsys, "info", spot_path)
    assert code == 0, err
    assert "vertices 2,930" in out and "faces 5,856" in out and "genus 0" in out


def test_info_bunnyhead_with_picture(capsys, tmp_path, bunnyhead_path):
    code, out, err = run(capsys, "info", bunnyhead_path, *MOCK, "--screenshot", tmp_path / "i.png")
    assert code == 0, err
    assert "1 boundary loop(s) of 98 vertices" in out
    assert (tmp_path / "i.png").exists()


@pytest.mark.parametrize("command", ["warmup", "gradient", "laplacian", "heat", "identities"])
def test_subcommands_on_spot(capsys, tmp_path, spot_path, command):
    code, out, err = run(capsys, command, spot_path, *([] if command == "identities" else
                                                       [*MOCK, "--screenshot", tmp_path / "p.png"]))
    assert code == 0, err
    assert "reading" in out


def test_geodesics_spot_several_sources_and_save(capsys, tmp_path, spot_path):
    npz = tmp_path / "d.npz"
    code, out, err = run(capsys, "geodesics", spot_path, "--source", 0, 100, 2000, "--each", *MOCK,
                         "--screenshot", tmp_path / "g.png", "--save", npz)
    assert code == 0, err
    assert "3 distance fields" in out and "factorizing" in out
    data = np.load(npz)
    assert data["distances"].shape == (3, 2930)
    assert data["vertex/distance"].shape == (2930,)
    assert np.all(data["distances"][[0, 1, 2], [0, 100, 2000]] < 1e-9)
    assert np.allclose(data["vertex/distance"], data["distances"].min(axis=0))


def test_laplace_bunnyhead_save_ply(capsys, tmp_path, bunnyhead_path):
    ply = tmp_path / "u.ply"
    code, out, err = run(capsys, "laplace", bunnyhead_path, *MOCK, "--screenshot", tmp_path / "l.png",
                         "--save", ply)
    assert code == 0, err
    assert "holds" in out
    header = ply.read_bytes().split(b"end_header\n")[0].decode()
    assert "element vertex 1550" in header and "property double u" in header
    assert "property double g0" in header and "element face 3000" in header


def test_ply_with_properties_reads_back(capsys, tmp_path):
    """The PLY written by --save is a valid mesh file for halfedge.read_mesh."""
    import halfedge as he
    ply = tmp_path / "g.ply"
    code, out, err = run(capsys, "gradient", *MOCK, "--no-screenshot", "--save", ply)
    assert code == 0, err
    mesh = he.read_mesh(ply)
    assert (mesh.n_vertices, mesh.n_faces) == (4608, 9216)


def test_circulate_bunnyhead_boundary_vertex(capsys, tmp_path, bunnyhead_path, bunnyhead):
    v = int(np.flatnonzero(bunnyhead.boundary_vertex_mask())[0])
    code, out, err = run(capsys, "circulate", bunnyhead_path, "--vertex", v, *MOCK,
                         "--screenshot", tmp_path / "c.png")
    assert code == 0, err
    assert "boundary vertex" in out and "(boundary halfedge)" in out
    hs = [int(line.split()[1]) for line in out.splitlines() if line.strip()[:2].strip().isdigit()
          and len(line.split()) >= 5]
    assert hs == list(bunnyhead.outgoing_halfedges(v))


def test_practical_spot_bunnyhead(capsys, tmp_path, spot_path, bunnyhead_path):
    out_dir = tmp_path / "report"
    code, out, err = run(capsys, "practical", "--out", out_dir, "--mesh", spot_path,
                         "--boundary-mesh", bunnyhead_path, *MOCK)
    assert code == 0, err
    report = (out_dir / "report.md").read_text()
    for q in ("Q1.", "Q2-Q4", "Q5.", "Q6.", "Q7.", "Q8-Q9", "Q10.", "Q11.", "Q12."):
        assert f"## {q}" in report
    assert "Only the right-hand side changes" in report
    assert "FAIL" not in report
    assert "spot.obj" in report and "bunnyhead.obj" in report
    pictures = {p.name for p in out_dir.glob("*.png")}
    assert {"q1-linear.png", "q1-sin.png", "q3-gradient.png", "q4-divergence.png", "q6-laplacian.png", "q7-laplace.png",
            "q8-q9-heat.png", "q10-geodesics.png", "q10-sources.png", "q11-t-panel.png"} <= pictures
    for name in pictures:
        assert f"({name})" in report


def test_practical_default_meshes(capsys, tmp_path):
    code, out, err = run(capsys, "practical", "--out", tmp_path / "r", *MOCK, "--t-coefs", "1", "10",
                         "--no-screenshot")
    assert code == 0, err
    report = (tmp_path / "r" / "report.md").read_text()
    assert "generated a torus" in report and "generated a disk" in report
    assert "## Q12." in report


# ------------------------------------------------------------------ the interactive paths (mock)
def test_show_without_display_falls_back_to_png(capsys, tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    code, out, err = run(capsys, "geodesics", *MOCK, "--show", "--screenshot", tmp_path / "g.png")
    assert code == 0, err
    assert "no display available" in err and str(tmp_path / "g.png") in err
    assert (tmp_path / "g.png").exists()


def test_geodesics_gui_runs_and_picks_a_source(capsys, tmp_path, monkeypatch):
    """--show with a few frames of the mock backend runs the GUI callback; a fake pick
    of vertex 17 moves the source."""
    import polyscope as ps

    class Pick:
        is_hit = True
        structure_name = "mesh"
        structure_data = {"element_type": "vertex", "index": 17}

    from halfedge.solvers import HeatGeodesics

    queried = []
    original = HeatGeodesics.distance

    def spy(self, sources):
        queried.append(sources)
        return original(self, sources)

    monkeypatch.setattr(ps, "have_selection", lambda: True)
    monkeypatch.setattr(ps, "get_selection", lambda: Pick())
    monkeypatch.setattr(HeatGeodesics, "distance", spy)
    code, out, err = run(capsys, "geodesics", *MOCK, "--show", "--frames", 3)
    assert code == 0, err
    assert "opening the polyscope window" in out
    assert queried[0] == [0] and [17] in queried[1:]      # the click moved the source to vertex 17
    assert queried.count([17]) == 1                        # and only once, not every frame
    assert ps.get_point_cloud("sources").n_points() == 1


# ------------------------------------------------------------------ errors: one line, no traceback
@pytest.fixture
def bad_files(tmp_path):
    malformed = tmp_path / "malformed.obj"
    malformed.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n")
    nonmanifold = tmp_path / "nonmanifold.obj"
    nonmanifold.write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nv 1 1 1\nf 1 2 3\nf 2 1 4\nf 1 2 5\n")
    return {"missing": tmp_path / "missing.obj", "malformed": malformed, "nonmanifold": nonmanifold}


@pytest.mark.parametrize("kind, fragments", [
    ("missing", ["missing.obj", "no such file"]),
    ("malformed", ["malformed.obj:4", "malformed face index"]),
    ("nonmanifold", ["NonManifoldEdgeError", "edge (0, 1) is shared by 3 faces"]),
])
@pytest.mark.parametrize("command", ["info", "geodesics"])
def test_bad_mesh_files(capsys, bad_files, kind, fragments, command):
    code, out, err = run(capsys, command, bad_files[kind], *MOCK)
    assert_one_line_error(code, err, f"halfedge {command}: error:", *fragments)


@pytest.mark.parametrize("argv, fragments", [
    (["geodesics", "--source", "999999"], ["source vertex 999999 is out of range", "4,608 vertices"]),
    (["geodesics", "--source", "-1"], ["out of range"]),
    (["heat", "--source", "5000"], ["out of range"]),
    (["circulate", "--face", "10000"], ["face 10000 is out of range"]),
    (["circulate", "--vertex", "19"], ["vertex 19 is out of range"]),
    (["geodesics", "--t-coef", "-1"], ["t_coef must be positive"]),
    (["gradient", "--save", "out.txt", "--no-screenshot"], ["unknown suffix"]),
    (["warmup", "--screenshot", "picture.jpg"], ["PNG"]),
])
def test_bad_arguments(capsys, tmp_path, monkeypatch, argv, fragments):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *argv, *MOCK)
    assert_one_line_error(code, err, *fragments)


def test_no_opengl_says_what_to_install(capsys, tmp_path, monkeypatch):
    """Neither a display nor EGL: one line naming the Debian packages to install."""
    import polyscope as ps
    from halfedge.apps import viewer

    def fail(backend="auto"):
        raise RuntimeError("[polyscope] [EXCEPTION] EGL: could not initialize any device")

    monkeypatch.setitem(viewer._STATE, "backend", None)   # pretend polyscope was never started
    monkeypatch.setattr(ps, "init", fail)
    code, out, err = run(capsys, "geodesics", "--gl", "egl", "--screenshot", tmp_path / "g.png")
    assert_one_line_error(code, err, "cannot start OpenGL", "libegl1 libegl-mesa0 libgl1-mesa-dri",
                          "--no-screenshot")


def test_laplace_on_closed_mesh(capsys, spot_path):
    code, out, err = run(capsys, "laplace", spot_path, *MOCK)
    assert_one_line_error(code, err, "needs a mesh with boundary")


def test_usage_errors_exit_2(capsys):
    assert main(["geodesics", "--size", "big"]) == 2
    assert main(["nonsense"]) == 2
    assert main([]) == 2
    capsys.readouterr()
    assert main(["--version"]) == 0
    assert "pyhalfedge" in capsys.readouterr().out


def test_verbose_shows_traceback(capsys, bad_files):
    code, out, err = run(capsys, "info", bad_files["missing"], "-v")
    assert code == 1
    assert "Traceback" in err and "no such file" in err.splitlines()[-1]


def test_every_command_has_help(capsys):
    for module in cli.COMMANDS:
        with pytest.raises(SystemExit) as exc:
            cli.build_parser().parse_args([module.NAME, "--help"])
        assert exc.value.code == 0
        assert module.NAME in capsys.readouterr().out


# ------------------------------------------------------------------ subprocesses: EGL and the script
def _read_png(path: Path) -> np.ndarray:
    """Decode an 8-bit RGB/RGBA non-interlaced PNG into (H, W, C) uint8 (PIL if installed)."""
    try:
        from PIL import Image
    except ImportError:
        pass
    else:
        with Image.open(path) as im:
            return np.asarray(im.convert("RGBA"))
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    pos, idat, width = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        chunk = data[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            width, height, depth, color, _, _, interlace = struct.unpack(">IIBBBBB", chunk)
            assert depth == 8 and color in (2, 6) and interlace == 0
            channels = 3 if color == 2 else 4
        elif kind == b"IDAT":
            idat += chunk
        pos += 12 + length
    raw = np.frombuffer(zlib.decompress(idat), np.uint8).reshape(height, 1 + width * channels)
    out = np.zeros((height, width * channels), np.int32)
    prev = np.zeros(width * channels, np.int32)
    for y in range(height):
        kind, line = raw[y, 0], raw[y, 1:].astype(np.int32)
        cur = np.zeros_like(line)
        if kind == 0:
            cur = line
        elif kind == 2:
            cur = (line + prev) & 255
        else:  # 1 (sub), 3 (average), 4 (Paeth) depend on the left neighbour: go byte by byte
            for i in range(line.size):
                a = cur[i - channels] if i >= channels else 0
                b = prev[i]
                c = prev[i - channels] if i >= channels else 0
                if kind == 1:
                    pred = a
                elif kind == 3:
                    pred = (a + b) // 2
                else:
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pred = a if pa <= pb and pa <= pc else (b if pb <= pc else c)
                cur[i] = (line[i] + pred) & 255
        out[y] = cur
        prev = cur
    return out.reshape(height, width, channels).astype(np.uint8)


def _script():
    path = shutil.which("halfedge")
    if path is None:
        pytest.skip("the halfedge console script is not installed (pip install -e .)")
    return path


def _headless_env():
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    env.pop("HALFEDGE_GL", None)
    return env


def test_egl_render_is_not_blank(tmp_path):
    """The installed script renders the default geodesics picture headless with EGL."""
    png = tmp_path / "geodesics.png"
    proc = subprocess.run([_script(), "geodesics", "--gl", "egl", "--size", "320x240", "--screenshot", str(png)],
                          capture_output=True, text=True, env=_headless_env(), timeout=120)
    if proc.returncode != 0 and "cannot start OpenGL" in proc.stderr:
        pytest.skip(f"EGL is not available here: {proc.stderr.strip()}")
    assert proc.returncode == 0, proc.stderr
    assert "factorizing" in proc.stdout and f"wrote {png} (320x240)" in proc.stdout
    image = _read_png(png)
    assert image.shape[:2] == (240, 320)
    rgb = image[..., :3].astype(int)
    covered = (np.abs(rgb - 255).sum(axis=2) > 30).mean()   # not background white
    assert 0.08 < covered < 0.95, covered
    colours = np.unique(rgb.reshape(-1, 3) // 8, axis=0)
    assert len(colours) > 50, len(colours)


def test_installed_script_error_is_one_line(tmp_path):
    proc = subprocess.run([_script(), "geodesics", str(tmp_path / "nope.obj"), "--gl", "mock"],
                          capture_output=True, text=True, env=_headless_env(), timeout=60)
    assert proc.returncode == 1
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "no such file" in lines[0] and "Traceback" not in proc.stderr


def test_module_entry_point(tmp_path):
    proc = subprocess.run([sys.executable, "-m", "halfedge.apps.cli", "--version"],
                          capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and "pyhalfedge" in proc.stdout
