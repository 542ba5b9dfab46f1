"""The commands of the neighbouring practicals: ``halfedge curvature``, ``smooth``, ``parameterize``, ``spectrum``.

Each command runs in-process (``--gl mock``: the numbers it prints, the
fields it saves with ``--save``, the mesh ``smooth -o`` writes, one-line
errors), and all four draw real pictures headless with EGL in one test
(:func:`render_pictures`, skipped or failed under CI by
``require_renderer()``), checked for their colour maps.
"""

from __future__ import annotations

import numpy as np
import pytest

import halfedge as he
from conftest import missing, require_package, require_renderer
from halfedge import operators as ops
from halfedge import shapes, solvers

MOCK = ["--gl", "mock", "--size", "320x240"]
PICTURE_SIZE = (400, 300)


def run_app(capsys, *argv):
    """``halfedge ARGV`` in-process: (exit code, stdout, stderr)."""
    from halfedge.apps.cli import main
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


def assert_one_line_error(code, err, *fragments):
    lines = [line for line in err.splitlines() if line.strip()]
    assert code == 1 and len(lines) == 1 and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in lines[0], lines[0]


def render_pictures(tmp_path, commands: dict) -> dict:
    """Run the installed ``halfedge`` script headless with EGL, one process per command, all at once.

    ``commands`` maps a name to an argv; returns {name: (H, W, 3) uint8 picture}, each checked not blank.
    """
    import os
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    require_package("polyscope", "viz", reason="the commands draw with polyscope")
    require_renderer()
    image_module = require_package("PIL.Image", "bench", reason="the pictures are decoded with Pillow")
    beside = Path(sys.executable).with_name("halfedge")
    exe = str(beside) if beside.exists() else shutil.which("halfedge")
    if exe is None:
        missing("the halfedge console script is not installed beside this Python (pip install -e .)")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "HALFEDGE_GL")}
    jobs = {}
    for name, argv in commands.items():
        png = tmp_path / f"{name}.png"
        jobs[name] = (png, subprocess.Popen(
            [exe, *map(str, argv), "--gl", "egl", "--size", f"{PICTURE_SIZE[0]}x{PICTURE_SIZE[1]}", "--screenshot",
             str(png)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=tmp_path))
    images = {}
    for name, (png, proc) in jobs.items():
        out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, (name, err)
        with image_module.open(png) as im:
            image = np.asarray(im.convert("RGB"))
        assert image.shape[:2] == (PICTURE_SIZE[1], PICTURE_SIZE[0]), name
        covered = (np.abs(image.astype(int) - 255).sum(axis=2) > 30).mean()   # not the white background
        assert 0.05 < covered < 0.995, (name, covered)
        assert len(np.unique(image.reshape(-1, 3) // 8, axis=0)) > 50, name
        images[name] = image
    return images


def hue_fractions(image) -> dict:
    """Shares of saturated pixels that are red, blue, orange and yellow-green (coolwarm: red and blue only)."""
    rgb = image.astype(float) / 255.0
    top, low = rgb.max(axis=-1), rgb.min(axis=-1)
    spread = np.maximum(top - low, 1e-12)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    h = np.where(top == r, (60.0 * (g - b) / spread) % 360.0,
                 np.where(top == g, 60.0 * (b - r) / spread + 120.0, 60.0 * (r - g) / spread + 240.0))
    saturated = ((top - low) / np.maximum(top, 1e-12) > 0.3) & (top > 0.15)
    bands = {"red": (h >= 330) | (h < 15), "orange": (h >= 15) & (h < 45), "yellow_green": (h >= 45) & (h < 150),
             "blue": (h >= 195) & (h < 250), "purple": (h >= 250) & (h < 330)}
    return {name: float((band & saturated).mean()) for name, band in bands.items()}


# ================================================================ curvature
@pytest.mark.parametrize("kind", ["gaussian", "mean", "principal"])
def test_curvature_command_default_mesh(capsys, tmp_path, kind):
    require_package("polyscope", "viz", reason="the command draws with polyscope")
    code, out, err = run_app(capsys, "curvature", "--kind", kind, *MOCK, "--screenshot", tmp_path / "c.png")
    assert code == 0, err
    assert "no MESH given" in out and "Gauss-Bonnet" in out and "chi = 0" in out
    residual = float(out.split("(residual ")[1].split(")")[0])
    assert residual < 1e-10
    assert (tmp_path / "c.png").exists()
    assert {"gaussian": "K min", "mean": "H min", "principal": "k_min min"}[kind] in out


def test_curvature_command_on_spot_saves_the_fields(capsys, tmp_path, spot_path, spot):
    npz = tmp_path / "k.npz"
    code, out, err = run_app(capsys, "curvature", spot_path, "--kind", "principal", "--no-screenshot", "--save", npz)
    assert code == 0, err
    assert "chi = 2" in out
    data = np.load(npz)
    pc = ops.principal_curvatures(spot)
    np.testing.assert_array_equal(data["vertex/k_max"], pc.k_max)
    np.testing.assert_array_equal(data["vertex/d_min"], pc.d_min)
    np.testing.assert_array_equal(data["vertex/angle_defect"], ops.angle_defect(spot))


def test_curvature_command_errors_are_one_line(capsys, tmp_path):
    cube = tmp_path / "cube.obj"
    he.write_mesh(cube, shapes.cube())
    code, out, err = run_app(capsys, "curvature", cube, "--no-screenshot")
    assert_one_line_error(code, err, "NotATriangleMeshError", "triangulate")


# ================================================================ smooth
def test_smooth_command_writes_the_smoothed_mesh(capsys, tmp_path, spot_path, spot):
    out_mesh = tmp_path / "smooth.obj"
    code, out, err = run_app(capsys, "smooth", spot_path, "--method", "laplacian", "--iterations", 3,
                             "-o", out_mesh, "--no-screenshot")
    assert code == 0, err
    assert "3 Laplacian steps of 0.5" in out and "area" in out and "volume" in out and f"wrote {out_mesh}" in out
    written = he.read_mesh(out_mesh)
    np.testing.assert_allclose(written.positions, solvers.laplacian_smooth(spot, 3).positions, rtol=0, atol=1e-12)
    assert np.array_equal(written.fv_indices(), spot.fv_indices())


@pytest.mark.parametrize("method", ["taubin", "implicit", "cmcf", "laplacian"])
def test_smooth_command_every_method_on_the_default_mesh(capsys, tmp_path, method):
    require_package("polyscope", "viz", reason="the command draws with polyscope")
    code, out, err = run_app(capsys, "smooth", "--method", method, *MOCK, "--screenshot", tmp_path / "s.png",
                             "--save", tmp_path / "s.npz")
    assert code == 0, err
    assert "no MESH given" in out and "largest displacement" in out and "%" in out
    assert (tmp_path / "s.png").exists() and "displacement" in str(list(np.load(tmp_path / "s.npz").keys()))


def test_smooth_command_bad_input_is_one_line(capsys, tmp_path):
    code, out, err = run_app(capsys, "smooth", "--method", "laplacian", "--step", -0.5, "--no-screenshot")
    assert_one_line_error(code, err, "step must be in (0, 1]", "-0.5")
    code, out, err = run_app(capsys, "smooth", "--method", "implicit", "--time", 0, "--no-screenshot")
    assert_one_line_error(code, err, "t must be a positive")
    code, out, err = run_app(capsys, "smooth", "--method", "taubin", "--mu", 0.3, "--no-screenshot")
    assert_one_line_error(code, err, "mu must be negative")


# ================================================================ parameterize
@pytest.mark.parametrize("method", ["tutte", "lscm", "harmonic"])
def test_parameterize_command(capsys, tmp_path, bunnyhead_path, bunnyhead, method):
    require_package("polyscope", "viz", reason="the command draws with polyscope")
    npz = tmp_path / "uv.npz"
    code, out, err = run_app(capsys, "parameterize", bunnyhead_path, "--method", method, *MOCK,
                             "--screenshot", tmp_path / "p.png", "--save", npz)
    assert code == 0, err
    assert "flipped or degenerate faces: 0 of 3,000" in out and "conformal distortion" in out
    uv = np.load(npz)["vertex/uv"]
    expected = {"tutte": solvers.tutte_embedding, "lscm": solvers.lscm, "harmonic": solvers.harmonic_map}[method]
    np.testing.assert_allclose(uv, expected(bunnyhead), rtol=0, atol=1e-12)


def test_parameterize_command_default_mesh_and_errors(capsys, tmp_path, spot_path):
    require_package("polyscope", "viz", reason="the command draws with polyscope")
    code, out, err = run_app(capsys, "parameterize", "--boundary", "square", *MOCK, "--screenshot", tmp_path / "p.png")
    assert code == 0, err
    assert "no MESH given, generating a dome" in out and "onto a square" in out
    code, out, err = run_app(capsys, "parameterize", spot_path, "--no-screenshot")
    assert_one_line_error(code, err, "MeshError", "needs a topological disk", "closed (no boundary loop, genus 0)")
    tube = tmp_path / "tube.obj"
    he.write_mesh(tube, shapes.cylinder(12, 4))
    code, out, err = run_app(capsys, "parameterize", tube, "--no-screenshot")
    assert_one_line_error(code, err, "this mesh has 2 boundary loops")


# ================================================================ spectrum
def test_spectrum_command_default_sphere(capsys, tmp_path):
    require_package("polyscope", "viz", reason="the command draws with polyscope")
    code, out, err = run_app(capsys, "spectrum", "-k", 9, *MOCK, "--screenshot", tmp_path / "s.png",
                             "--save", tmp_path / "s.npz")
    assert code == 0, err
    assert "2 (x3)   unit sphere: l = 1, l (l + 1) = 2 x3" in out
    assert "(x5)   unit sphere: l = 2" in out
    data = np.load(tmp_path / "s.npz")
    assert data["eigenvalues"].shape == (9,) and data["vertex/phi_8"].shape == (2562,)


def test_spectrum_command_errors_are_one_line(capsys, spot_path):
    code, out, err = run_app(capsys, "spectrum", spot_path, "-k", 5000, "--no-screenshot")
    assert_one_line_error(code, err, "k = 5000", "less than 2930")


# ================================================================ the pictures, rendered
def test_the_geometry_commands_draw_their_pictures(tmp_path, bunnyhead_path):
    """curvature, smooth, parameterize (LSCM on bunnyhead) and spectrum, rendered headless with EGL."""
    images = render_pictures(tmp_path, {
        "curvature": ["curvature"], "principal": ["curvature", "--kind", "principal"], "smooth": ["smooth"],
        "parameterize": ["parameterize", bunnyhead_path, "--method", "lscm"], "spectrum": ["spectrum", "-k", "4"]})
    for name in ("curvature", "spectrum"):                                  # coolwarm: red and blue, no green
        got = hue_fractions(images[name])
        assert got["red"] > 1e-3 and got["blue"] > 1e-3 and got["yellow_green"] < 2e-3, (name, got)
    got = hue_fractions(images["principal"])                                # the torus: k_max > 0 everywhere
    assert got["red"] > 1e-2 and got["yellow_green"] < 2e-3, got
    got = hue_fractions(images["smooth"])                                   # magma: purple and orange
    assert got["purple"] > 1e-2 and got["orange"] + got["yellow_green"] > 1e-3, got
    got = hue_fractions(images["parameterize"])                             # the checkerboard's two colours
    assert got["orange"] > 0.02 and got["blue"] > 0.02, got
    dark = (images["principal"].max(axis=2) < 60).mean()                    # the direction lines
    assert dark > 2e-3, dark
