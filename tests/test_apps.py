"""The ``halfedge`` command line apps (halfedge.apps).

Every subcommand runs in-process through ``main(argv)`` under polyscope's
``openGL_mock`` backend (``--gl mock``: no pixels, fast), with and without
MESH, and on spot / bunnyhead. Then the installed ``halfedge`` script renders
every command's picture headless with EGL (one small mesh each, all in
parallel) and the pixels are checked: not blank, and the colour map each
picture promises (viridis, coolwarm, magma, the distance stripes, the
numbered arrows of ``circulate``, u on its own range in ``laplace``). Last,
``halfedge geodesics --show`` runs in a real window under Xvfb and an
``xdotool`` click moves the source.

Missing pieces (polyscope, EGL, ../shared/data, xvfb-run, xdotool) skip on a
developer's machine and fail under ``CI=true`` (see conftest.py).
"""

from __future__ import annotations

import json
import os
import re
import shutil
import struct
import subprocess
import sys
import textwrap
import zlib
from pathlib import Path

import numpy as np
import pytest

from conftest import DATA, missing, require_data, require_package, require_renderer
from halfedge.apps import cli
from halfedge.apps.cli import main

MOCK = ["--gl", "mock", "--size", "320x240"]


@pytest.fixture
def polyscope():
    """The tests that draw (even with the mock backend) need polyscope (the viz extra)."""
    return require_package("polyscope", "viz", reason="the apps draw with polyscope")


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
def test_subcommand_default_mesh_writes_picture(polyscope, capsys, tmp_path, command, extra, expect):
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


def test_quiet_prints_nothing(polyscope, capsys, tmp_path):
    code, out, err = run(capsys, "geodesics", *MOCK, "-q", "--screenshot", tmp_path / "g.png")
    assert code == 0
    assert out == "" and err == ""
    assert (tmp_path / "g.png").exists()


def test_no_screenshot_writes_nothing(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "heat", *MOCK, "--no-screenshot")
    assert code == 0, err
    assert list(tmp_path.iterdir()) == []


def test_default_picture_name_in_current_directory(polyscope, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, "warmup", *MOCK)
    assert code == 0, err
    assert (tmp_path / "warmup.png").exists()


def test_environment_variable_selects_backend(polyscope, capsys, tmp_path, monkeypatch):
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


def test_info_bunnyhead_with_picture(polyscope, capsys, tmp_path, bunnyhead_path):
    code, out, err = run(capsys, "info", bunnyhead_path, *MOCK, "--screenshot", tmp_path / "i.png")
    assert code == 0, err
    assert "1 boundary loop(s) of 98 vertices" in out
    assert (tmp_path / "i.png").exists()


@pytest.mark.parametrize("command", ["warmup", "gradient", "laplacian", "heat", "identities"])
def test_subcommands_on_spot(polyscope, capsys, tmp_path, spot_path, command):
    code, out, err = run(capsys, command, spot_path, *([] if command == "identities" else
                                                       [*MOCK, "--screenshot", tmp_path / "p.png"]))
    assert code == 0, err
    assert "reading" in out


def test_geodesics_spot_several_sources_and_save(polyscope, capsys, tmp_path, spot_path):
    npz = tmp_path / "d.npz"
    code, out, err = run(capsys, "geodesics", spot_path, "--source", 0, 100, 2000, "--each", *MOCK,
                         "--screenshot", tmp_path / "g.png", "--save", npz)
    assert code == 0, err
    assert "3 distance fields" in out and "factorizing" in out
    data = np.load(npz)
    assert data["distances"].shape == (3, 2930)
    assert data["vertex/distance"].shape == (2930,)
    assert np.all(data["distances"][[0, 1, 2], [0, 100, 2000]] < 1e-9)
    np.testing.assert_array_equal(data["vertex/distance"], data["distances"].min(axis=0))


def test_laplace_bunnyhead_save_ply(polyscope, capsys, tmp_path, bunnyhead_path):
    ply = tmp_path / "u.ply"
    code, out, err = run(capsys, "laplace", bunnyhead_path, *MOCK, "--screenshot", tmp_path / "l.png",
                         "--save", ply)
    assert code == 0, err
    assert "holds" in out
    header = ply.read_bytes().split(b"end_header\n")[0].decode()
    assert "element vertex 1550" in header and "property double u" in header
    assert "property double g0" in header and "element face 3000" in header


def test_ply_with_properties_reads_back(capsys, tmp_path):
    """--save PATH.ply writes every field as PLY properties that halfedge.read_mesh gives back."""
    import halfedge as he
    from halfedge import operators as ops
    from halfedge.apps.common import example_function

    ply = tmp_path / "g.ply"
    code, out, err = run(capsys, "gradient", *MOCK, "--no-screenshot", "--save", ply)
    assert code == 0, err
    back = he.read_mesh(ply)
    assert (back.n_vertices, back.n_faces) == (4608, 9216)
    assert list(back.vertex_data) == ["f", "div_grad_f"] and list(back.face_data) == ["area", "normal", "grad_f"]
    header = ply.read_bytes().split(b"end_header\n")[0].decode()
    assert "property double nx" in header and "property double grad_f_2" in header
    torus = he.shapes.torus(96, 48, 1.0, 0.4)                 # the command's default mesh
    np.testing.assert_array_equal(back.positions, torus.positions)
    f = example_function(torus, "sin")
    np.testing.assert_array_equal(back.vertex_data["f"], f)
    np.testing.assert_array_equal(back.face_data["area"], ops.face_areas(torus))
    np.testing.assert_array_equal(back.face_data["normal"], ops.face_normals(torus))
    np.testing.assert_array_equal(back.face_data["grad_f"], ops.gradient(torus, f))


def test_save_fields_writes_a_copy_and_leaves_the_mesh_alone(tmp_path):
    import halfedge as he
    from halfedge.apps.common import Log, save_fields

    mesh = he.shapes.icosphere(1)
    mesh.vertex_data["mine"] = np.arange(mesh.n_vertices)
    u = np.linspace(0.0, 1.0, mesh.n_vertices)
    save_fields(tmp_path / "s.ply", mesh, Log(0), vertex={"u": u}, face={"X": np.ones((mesh.n_faces, 3))})
    assert list(mesh.vertex_data) == ["mine"] and len(mesh.face_data) == 0      # the user's mesh is untouched
    back = he.read_mesh(tmp_path / "s.ply")
    assert list(back.vertex_data) == ["u"] and list(back.face_data) == ["X"]  # only the fields are written
    np.testing.assert_array_equal(back.vertex_data["u"], u)
    with pytest.raises(he.MeshFileError, match="vertex attribute 'div X' cannot be a PLY property name"):
        save_fields(tmp_path / "t.ply", mesh, Log(0), vertex={"div X": u})


def test_circulate_bunnyhead_boundary_vertex(polyscope, capsys, tmp_path, bunnyhead_path, bunnyhead):
    v = int(np.flatnonzero(bunnyhead.boundary_vertex_mask())[0])
    code, out, err = run(capsys, "circulate", bunnyhead_path, "--vertex", v, *MOCK,
                         "--screenshot", tmp_path / "c.png")
    assert code == 0, err
    assert "boundary vertex" in out and "(boundary halfedge)" in out
    hs = [int(line.split()[1]) for line in out.splitlines() if line.strip()[:2].strip().isdigit()
          and len(line.split()) >= 5]
    assert hs == list(bunnyhead.outgoing_halfedges(v))


def test_practical_spot_bunnyhead(polyscope, capsys, tmp_path, spot_path, bunnyhead_path):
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
def test_show_without_display_falls_back_to_png(polyscope, capsys, tmp_path, monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    code, out, err = run(capsys, "geodesics", *MOCK, "--show", "--screenshot", tmp_path / "g.png")
    assert code == 0, err
    assert "no display available" in err and str(tmp_path / "g.png") in err
    assert (tmp_path / "g.png").exists()


def test_geodesics_gui_runs_and_picks_a_source(polyscope, capsys, tmp_path, monkeypatch):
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
    assert re.search(r"picked vertex 17: sources \[17\]: .* \(factorization reused\)", out), out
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
def test_bad_arguments(polyscope, capsys, tmp_path, monkeypatch, argv, fragments):
    monkeypatch.chdir(tmp_path)
    code, out, err = run(capsys, *argv, *MOCK)
    assert_one_line_error(code, err, *fragments)


def test_no_opengl_says_what_to_install(polyscope, capsys, tmp_path, monkeypatch):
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


def _script() -> str:
    """The installed ``halfedge`` command of this interpreter's environment (the venv's bin)."""
    beside = Path(sys.executable).with_name("halfedge")
    path = str(beside) if beside.exists() else shutil.which("halfedge")
    if path is None:
        missing("the halfedge console script is not installed beside this Python (pip install -e .)")
    return path


def _headless_env():
    env = dict(os.environ)
    env.pop("DISPLAY", None)
    env.pop("WAYLAND_DISPLAY", None)
    env.pop("HALFEDGE_GL", None)
    return env


# ------------------------------------------------------------------ pixels
#: Hue bands in degrees (red wraps around 0).
HUES = {"red": (345, 15), "orange": (15, 45), "yellow": (45, 75), "green": (75, 150), "teal": (150, 195),
        "blue": (195, 250), "purple": (250, 345)}


def hsv(image: np.ndarray):
    """Hue (degrees), saturation and value of an (H, W, 3+) uint8 image, each (H, W) float."""
    rgb = image[..., :3].astype(float) / 255.0
    top, low = rgb.max(axis=-1), rgb.min(axis=-1)
    spread = top - low
    s = np.where(top > 0, spread / np.maximum(top, 1e-12), 0.0)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    safe = np.maximum(spread, 1e-12)
    h = np.where(top == r, (60.0 * (g - b) / safe) % 360.0,
                 np.where(top == g, 60.0 * (b - r) / safe + 120.0, 60.0 * (r - g) / safe + 240.0))
    return np.where(spread > 1e-12, h, 0.0), s, top


def coloured(image, band: str, s_min: float = 0.3, v_min: float = 0.15) -> np.ndarray:
    """Mask of the pixels whose hue is in ``band`` (saturated and not too dark)."""
    h, s, v = hsv(image)
    a, b = HUES[band]
    in_band = ((h >= a) | (h < b)) if a > b else ((h >= a) & (h < b))
    return in_band & (s > s_min) & (v > v_min)


def fraction(image, band: str, **kw) -> float:
    return float(coloured(image, band, **kw).mean())


def grey_fraction(image) -> float:
    """Unsaturated pixels that are not the white background (a grey surface, its shading)."""
    h, s, v = hsv(image)
    return float(((s < 0.12) & (v > 0.3) & (v < 0.93)).mean())


def stripe_edges(image) -> float:
    """Share of neighbouring surface pixels with a sharp brightness step: polyscope's isoline stripes
    give about 0.04 here, smooth shading 0.002."""
    h, s, v = hsv(image)
    surface = (s > 0.2) & (v > 0.1)
    steps = pairs = 0
    for a, b, va, vb in ((surface[:, 1:], surface[:, :-1], v[:, 1:], v[:, :-1]),
                         (surface[1:], surface[:-1], v[1:], v[:-1])):
        both = a & b
        steps += int((both & (np.abs(va - vb) > 0.08)).sum())
        pairs += int(both.sum())
    return steps / max(pairs, 1)


def hue_spread(image) -> float:
    """Degrees between the 10th and 90th percentile of the hue of the saturated pixels."""
    h, s, v = hsv(image)
    hues = h[(s > 0.25) & (v > 0.15)]
    return float(np.subtract(*np.percentile(hues, [90, 10]))) if hues.size else 0.0


def panels(image, rows: int, cols: int) -> list:
    """The image cut into a rows x cols grid, row-major (the layout of the commands' panels)."""
    height, width = image.shape[:2]
    return [image[r * height // rows:(r + 1) * height // rows, c * width // cols:(c + 1) * width // cols]
            for r in range(rows) for c in range(cols)]


def assert_viridis(image, name: str) -> None:
    """Viridis: its low end (purple, blue), its middle (teal) and its high end (green, yellow) are there."""
    got = {band: fraction(image, band) for band in ("purple", "blue", "teal", "green", "yellow")}
    assert got["purple"] + got["blue"] > 1e-3 and got["teal"] > 5e-3 and got["yellow"] + got["green"] > 1e-3, \
        (name, got)


def assert_coolwarm(image, name: str) -> None:
    got = {band: fraction(image, band) for band in ("red", "blue", "yellow", "green")}
    assert got["red"] > 1e-3 and got["blue"] > 1e-3, (name, got)
    assert got["yellow"] + got["green"] < 2e-3, (name, got)        # no viridis here


def assert_not_blank(image, name: str) -> None:
    assert image.shape[:2] == (SIZE[1], SIZE[0]), (name, image.shape)
    covered = (np.abs(image[..., :3].astype(int) - 255).sum(axis=2) > 30).mean()   # not background white
    assert 0.05 < covered < 0.995, (name, covered)
    colours = np.unique(image[..., :3].reshape(-1, 3) // 8, axis=0)
    assert len(colours) > 50, (name, len(colours))


def test_pixel_checks_can_fail():
    """The checks above reject what they must: a blank picture, grey, one hue, smooth shading."""
    white = np.full((SIZE[1], SIZE[0], 3), 255, np.uint8)
    with pytest.raises(AssertionError):
        assert_not_blank(white, "white")
    grey = white.copy()
    grey[50:250, 50:350] = 128
    assert grey_fraction(grey) > 0.4 and hue_spread(grey) == 0.0
    with pytest.raises(AssertionError):
        assert_viridis(grey, "grey")
    ramp = np.zeros((100, 256, 3), np.uint8)
    ramp[..., 2] = 200
    ramp[..., 1] = np.arange(256)[None, :] // 2                    # blue, brightening smoothly
    assert stripe_edges(ramp) < 1e-3
    ramp[:, ::16] //= 2                                           # dark stripes
    assert stripe_edges(ramp) > 0.05


# ------------------------------------------------------------------ every command's picture (EGL)
SIZE = (400, 300)
#: One small mesh per command: {tube} an open cylinder (two boundary loops), {bunnyhead} the practical's.
PICTURES = {
    "info": ["info", "{tube}", "--up", "z"],
    "warmup": ["warmup", "--function", "both"],
    "gradient": ["gradient"],
    "laplacian": ["laplacian"],
    "laplace": ["laplace", "{bunnyhead}"],
    "heat": ["heat"],
    "geodesics": ["geodesics"],
    "circulate": ["circulate"],
    "circulate-face": ["circulate", "--face", "3"],
    "practical": ["practical", "--out", "{folder}/practical"],
}


@pytest.fixture(scope="module")
def pictures(tmp_path_factory):
    """Run the installed script once per picture, all at once (each process pays its start-up), with EGL."""
    require_package("polyscope", "viz", reason="the apps draw with polyscope")
    require_renderer()
    import halfedge as he

    exe = _script()
    folder = tmp_path_factory.mktemp("pictures")
    he.write_mesh(folder / "tube.obj", he.shapes.cylinder(16, 4))
    names = {"tube": folder / "tube.obj", "bunnyhead": DATA / "bunnyhead.obj", "folder": folder}
    jobs = {}
    for name, argv in PICTURES.items():
        if "{bunnyhead}" in argv and not names["bunnyhead"].exists():
            continue        # the test of this picture says why (require_data)
        command = [exe, *(a.format(**names) for a in argv), "--gl", "egl", "--size", f"{SIZE[0]}x{SIZE[1]}"]
        if name != "practical":
            command += ["--screenshot", str(folder / f"{name}.png")]
        jobs[name] = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                      env=_headless_env())
    results = {}
    for name, proc in jobs.items():
        out, err = proc.communicate(timeout=600)
        results[name] = (proc.returncode, out, err)
    return folder, results


def picture(pictures, name: str, png: str | None = None) -> np.ndarray:
    folder, results = pictures
    code, out, err = results[name]
    assert code == 0, f"halfedge {name} failed: {err}"
    path = folder / (png or f"{name}.png")
    if png is None:
        assert f"wrote {path} ({SIZE[0]}x{SIZE[1]})" in out
    image = _read_png(path)
    assert_not_blank(image, name)
    return image


def test_picture_info(pictures):
    """The mesh in grey with its two boundary loops in red."""
    image = picture(pictures, "info")
    assert grey_fraction(image) > 0.05
    assert fraction(image, "red") > 2e-3


def test_picture_warmup(pictures):
    for i, panel in enumerate(panels(picture(pictures, "warmup"), 1, 2)):   # linear | sin
        assert_viridis(panel, f"warmup panel {i}")


def test_picture_gradient(pictures):
    left, right = panels(picture(pictures, "gradient"), 1, 2)
    assert_viridis(left, "f with grad f")
    assert_coolwarm(right, "div grad f")


def test_picture_laplacian(pictures):
    f_linear, f_sin, lap_linear, lap_sin = panels(picture(pictures, "laplacian"), 2, 2)
    assert_viridis(f_linear, "f linear")
    assert_viridis(f_sin, "f sin")
    assert_coolwarm(lap_sin, "Delta f sin")


def test_picture_laplace_shows_u_on_its_own_range(pictures):
    """g0 on the boundary of a grey mesh (left); u (right) spread over the colour map, as in the
    practical's figure: on g0's range (the old picture) u is one teal, a 21 degree hue spread."""
    require_data("bunnyhead.obj")
    left, right = panels(picture(pictures, "laplace"), 1, 2)
    assert grey_fraction(left) > 0.1 and fraction(left, "teal") + fraction(left, "blue") < 0.05
    assert fraction(right, "purple") > 5e-3 and fraction(right, "teal") > 5e-3
    assert hue_spread(right) > 60.0, hue_spread(right)
    assert stripe_edges(right) > 5e-3                              # u's isolines


def test_picture_heat(pictures):
    log_u, grad_u, x_field, div_x = panels(picture(pictures, "heat"), 2, 2)
    assert fraction(log_u, "purple") > 0.01 and fraction(log_u, "orange") + fraction(log_u, "red") > 2e-3  # magma
    assert fraction(x_field, "blue") > 2e-3                         # the blue arrows of X
    assert fraction(div_x, "red") > 1e-4 and fraction(div_x, "blue") > 1e-4     # coolwarm


def test_picture_geodesics_has_the_distance_stripes(pictures):
    image = picture(pictures, "geodesics")
    assert_viridis(image, "distance")
    assert stripe_edges(image) > 0.015, stripe_edges(image)


def _ring_and_labels(image):
    """The region of the dark blue faces, and the number of text labels (white boxes holding dark text)."""
    from scipy import ndimage

    h, s, v = hsv(image)
    ring = (s > 0.3) & (h > 185) & (h < 220) & (v > 0.3)
    # the arrows and labels cut the blue faces into wedges: close the gaps, then fill the holes
    inside = ndimage.binary_fill_holes(ndimage.binary_closing(ring, np.ones((9, 9))))
    assert inside.sum() > 0.02 * ring.size, "no blue faces"
    white = image[..., :3].min(axis=-1) > 216
    dark = v < 0.35
    boxes, count = ndimage.label(white)
    labels = 0
    for i, where in enumerate(ndimage.find_objects(boxes), start=1):
        box = boxes[where] == i
        touches_border = where[0].start == 0 or where[1].start == 0 or where[0].stop == white.shape[0] \
            or where[1].stop == white.shape[1]
        if touches_border or not 100 < box.sum() < 4000:
            continue                                      # the background, or specks
        text = ndimage.binary_fill_holes(box) & ~box & dark[where]
        labels += int(text.sum() >= 5)
    return inside, labels


@pytest.mark.parametrize("name, n_arrows", [("circulate", 6), ("circulate-face", 3)])
def test_picture_circulate_has_numbered_arrows_in_the_ring_colour(pictures, name, n_arrows):
    """disk(2): vertex 0 has 6 outgoing halfedges, face 3 has 3: one white label box per arrow,
    the arrows in the ring colour (COLORS["ring"], orange-yellow) on the blue faces."""
    image = picture(pictures, name)
    _, out, _ = pictures[1][name]
    rows = [line for line in out.splitlines() if re.match(r"\s+\d+\s+\d+", line)]
    assert len(rows) == n_arrows, out
    inside, labels = _ring_and_labels(image)
    assert labels == n_arrows
    ring_colour = coloured(image, "orange", s_min=0.35, v_min=0.5) | coloured(image, "yellow", s_min=0.35, v_min=0.5)
    assert (ring_colour & inside).sum() > 30
    assert fraction(image, "red") > 1e-3                           # the boundary loop


def test_practical_writes_every_picture(pictures):
    folder, results = pictures
    code, out, err = results["practical"]
    assert code == 0, err
    expected = ["q1-linear.png", "q1-sin.png", "q3-gradient.png", "q4-divergence.png", "q6-laplacian.png",
                "q7-laplace.png", "q8-q9-heat.png", "q10-geodesics.png", "q10-sources.png", "q11-t-panel.png"]
    assert sorted(p.name for p in (folder / "practical").glob("q*.png")) == sorted(expected)
    images = {name: picture(pictures, "practical", f"practical/{name}") for name in expected}
    assert_viridis(images["q1-sin.png"], "q1-sin")
    assert_coolwarm(images["q4-divergence.png"], "q4")
    assert stripe_edges(images["q10-sources.png"]) > 0.015
    for i, panel in enumerate(panels(images["q11-t-panel.png"], 2, 2)):
        assert stripe_edges(panel) > 0.01, f"t panel {i}"
    report = (folder / "practical" / "report.md").read_text()
    assert all(f"({name})" in report for name in expected)


# ------------------------------------------------------------------ the interactive window (Xvfb)
#: Runs under xvfb-run: opens `halfedge geodesics --show`, clicks along rows of the window until the
#: app reports a pick, grabs the screen (xwd, if installed), closes the app; writes result.json.
DRIVER = textwrap.dedent("""
    import json, os, shutil, subprocess, sys, time
    exe, folder = sys.argv[1], sys.argv[2]
    out_path = os.path.join(folder, "app.out")
    result = {"clicks": 0, "picked": False, "geometry": None, "screen": None, "display": os.environ.get("DISPLAY")}
    # --gl glfw: fail loudly rather than fall back to headless EGL; -vv: polyscope's messages in app.err
    app = subprocess.Popen([exe, "geodesics", "--show", "--gl", "glfw", "-vv"], stdout=open(out_path, "w"),
                           stderr=open(os.path.join(folder, "app.err"), "w"))

    def xdotool(*args):
        return subprocess.run(["xdotool", *args], capture_output=True, text=True).stdout

    def output():
        with open(out_path) as f:
            return f.read()

    try:
        window, deadline = "", time.time() + 90
        while not window and time.time() < deadline and app.poll() is None:
            window = (xdotool("search", "--name", "^halfedge$").split() or [""])[0]
            time.sleep(0.3)
        while "opening the polyscope window" not in output() and time.time() < deadline:
            time.sleep(0.2)
        if window:
            shell = dict(line.split("=", 1) for line in xdotool("getwindowgeometry", "--shell", window).split())
            result["geometry"] = [int(shell[k]) for k in ("X", "Y", "WIDTH", "HEIGHT")]
            width, height = result["geometry"][2:]
            time.sleep(2.0)                          # the first frames, the folding of the left panel
            for y in (0.62, 0.5, 0.75):
                for x in range(40, width - 380, 30):
                    xdotool("mousemove", "--window", window, str(x), str(int(y * height)),
                            "mousedown", "1", "sleep", "0.12", "mouseup", "1")
                    result["clicks"] += 1
                    time.sleep(0.4)
                    if "picked vertex" in output():
                        result["picked"] = True
                        break
                if result["picked"]:
                    break
            time.sleep(1.0)                          # the redraw with the selection panel
            if shutil.which("xwd"):
                screen = os.path.join(folder, "screen.xwd")
                subprocess.run(["xwd", "-root", "-silent", "-out", screen], check=False)
                result["screen"] = screen
    finally:
        app.terminate()
        try:
            app.wait(15)
        except subprocess.TimeoutExpired:
            app.kill()
        with open(os.path.join(folder, "result.json"), "w") as f:
            json.dump(result, f)
""")


@pytest.fixture(scope="module")
def show_session(tmp_path_factory):
    """`halfedge geodesics --show` in an Xvfb window, clicked by xdotool (one run for the tests below)."""
    require_package("polyscope", "viz", reason="the apps draw with polyscope")
    tools = {tool: shutil.which(tool) for tool in ("xvfb-run", "xdotool")}
    if not all(tools.values()):
        absent = ", ".join(t for t, p in tools.items() if p is None)
        missing(f"{absent} not found: the interactive test needs a virtual X server and xdotool "
                "(Debian/Ubuntu: apt-get install xvfb xdotool)")
    for attempt in (1, 2):
        folder = tmp_path_factory.mktemp("show")
        (folder / "driver.py").write_text(DRIVER)
        proc = subprocess.run([tools["xvfb-run"], "-a", "-s", "-screen 0 1280x1024x24", sys.executable,
                               str(folder / "driver.py"), _script(), str(folder)],
                              capture_output=True, text=True, env=_headless_env(), timeout=300, cwd=folder)
        assert proc.returncode == 0, proc.stderr
        result = json.loads((folder / "result.json").read_text())
        result["out"] = (folder / "app.out").read_text()
        result["err"] = (folder / "app.err").read_text()
        # a virtual X server that refuses the window (seen once on a loaded machine) is the
        # environment, not the app: try a fresh server once, and say so
        if result["geometry"] is not None or "cannot start OpenGL backend" not in result["err"]:
            break
        print(f"attempt {attempt}: no window under xvfb-run: {result['err'][-500:]}", file=sys.stderr)
    return result


def test_show_window_click_moves_the_source(show_session):
    out = show_session["out"]
    assert "opening the polyscope window" in out, show_session["err"]
    assert show_session["geometry"][2:] == [1024, 768]
    assert show_session["picked"], f"no pick after {show_session['clicks']} clicks: {out}"
    picks = re.findall(r"picked vertex (\d+): sources \[(\d+)\]: [\d.]+ (?:us|ms) \(factorization reused\)", out)
    assert picks, out
    vertex, source = picks[0]
    assert vertex == source and int(vertex) != 0       # the source moved from vertex 0 to the clicked one


def _read_xwd(path: Path) -> np.ndarray:
    """An X window dump (ZPixmap, true colour, 3 or 4 bytes a pixel) as an (H, W, 3) uint8 image."""
    data = path.read_bytes()
    (header_size, version, form, _, width, height, _, byte_order, _, _, _, bits, line_bytes, _,
     red, green, blue, _, _, colours) = struct.unpack(">20I", data[:80])
    assert version == 7 and form == 2 and bits in (24, 32), (version, form, bits)
    step = bits // 8                          # lines may be padded beyond width * step
    raw = np.frombuffer(data, np.uint8, count=height * line_bytes, offset=header_size + 12 * colours)
    raw = raw.reshape(height, line_bytes)[:, :width * step].reshape(height, width, step).astype(np.uint32)
    order = range(step) if byte_order == 0 else range(step - 1, -1, -1)    # least significant byte first
    pixels = sum(raw[..., i] << np.uint32(8 * k) for k, i in enumerate(order))

    def channel(mask):
        return ((pixels & mask) >> ((mask & -mask).bit_length() - 1)).astype(np.uint8)

    return np.stack([channel(red), channel(green), channel(blue)], axis=-1)


def test_show_window_panels_leave_the_model_visible(show_session):
    """No panel cuts the model: the strips of the window just outside the panels' edges (the right
    pane, polyscope's panel at the top left) show no surface pixel."""
    from halfedge.apps.viewer import LEFT_PANELS_HEIGHT, RIGHT_PANE_WIDTH

    if show_session["screen"] is None:
        missing("xwd not found: the screenshot of the Xvfb window needs it (Debian/Ubuntu: apt-get install x11-apps)")
    assert show_session["picked"]
    x, y, width, height = show_session["geometry"]
    window = _read_xwd(Path(show_session["screen"]))[y:y + height, x:x + width]
    h, s, v = hsv(window)
    surface = (s > 0.2) & (v > 0.1) & (v < 0.97)
    pane = width - RIGHT_PANE_WIDTH - 10                         # polyscope keeps a 10 px margin
    assert surface[:, pane - 12:pane - 2].sum() == 0              # left of the right pane
    assert surface[LEFT_PANELS_HEIGHT + 2:LEFT_PANELS_HEIGHT + 12, :300].sum() == 0  # below the left panels
    assert surface[:LEFT_PANELS_HEIGHT, 322:332].sum() == 0       # right of the left panels
    model = surface[LEFT_PANELS_HEIGHT:, :pane - 12]
    assert model.mean() > 0.1                                     # and the model is there, large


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
