"""A small sample of the accuracy battery (benchmarks/bench_accuracy.py), the default rule and its shapes.

The full battery (31 meshes, 10 sources each) is ``python -m benchmarks --stage
accuracy``; here a few of its meshes, 3 farthest-point sources each, check
that the default ``HeatGeodesics(mesh)`` is at or below the better of
potpourri3d (robust) and libigl against exact distances (pygeodesic), with no
slack. The same meshes at the peers' own setting (t_coef = 1, Neumann) lose
to one of them (measured), so these tests fail if the rule is lost.
"""

import sys
from pathlib import Path

import numpy as np
import pytest

import halfedge as he
from conftest import require_package
from halfedge import operators as ops
from halfedge import shapes
from halfedge.solvers import HeatGeodesics
from halfedge.solvers.heat import corner_turning, curvature_variation, default_settings, default_shift

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from benchmarks import bench_accuracy as BA  # noqa: E402


def peers():
    return {"pygeodesic": require_package("pygeodesic.geodesic"), "potpourri3d": require_package("potpourri3d"),
            "igl": require_package("igl")}


# measured means (3 sources): default / potpourri3d / libigl, in % of max d*
SAMPLE = {
    "pretzel genus 2": lambda: shapes.pretzel(2, levels=2),          # genus 2: libigl beats potpourri3d
    "thin torus 64x8": lambda: shapes.torus(64, 8, 1.0, 0.1),
    "jittered sphere 2k": lambda: BA.random_sphere(2000, 2, jittered=True),
    "sheared grid 30": lambda: BA.sheared_grid(30),                  # obtuse: libigl breaks down
    "scan, bumps 2k": lambda: BA.scanned_patch(1000, 0),             # scanned: libigl beats potpourri3d
}


@pytest.mark.parametrize("name", list(SAMPLE))
def test_default_is_at_or_below_the_better_peer(name):
    entry = BA.evaluate_mesh(SAMPLE[name](), peers(), n_sources=3)
    m, v = entry["methods"], entry["verdict"]
    assert m[BA.DEFAULT]["failed_sources"] == 0
    assert v["status"] == "met", (name, {k: r["mean"] for k, r in m.items()})
    # every documented switch ran on every source
    assert all(r["failed_sources"] == 0 for k, r in m.items() if k.startswith("ours"))


def test_peers_setting_loses_on_the_sample():
    """Without the rule (t_coef = 1, Neumann: potpourri3d's method) the genus-2 pretzel loses to libigl."""
    p = peers()
    mesh = SAMPLE["pretzel genus 2"]()
    entry = BA.evaluate_mesh(mesh, p, n_sources=3)
    plain = entry["methods"]["ours (t_coef=1)"]["mean"]
    assert plain > min(entry["methods"][BA.PP]["mean"], entry["methods"][BA.IGL]["mean"])
    assert entry["methods"][BA.DEFAULT]["mean"] < 0.95 * plain


def test_farthest_point_sources_are_spread_and_interior():
    mesh = shapes.disk(8)
    P = np.asarray(mesh.positions)
    sources, exact = BA.farthest_point_sources(mesh, lambda s: np.linalg.norm(P - P[s], axis=1), 6)
    assert len(set(sources)) == 6 and not np.asarray(mesh.boundary_vertex_mask())[sources].any()
    D = np.array([exact[s] for s in sources])
    assert D[:, sources][~np.eye(6, dtype=bool)].min() > 0.3      # no two close together on a unit disk


def test_verdict_has_no_slack_and_counts_failures():
    def entry(ours, pp, igl):
        rec = lambda e: {"errors": e, "mean": None if np.isnan(e).any() else float(np.mean(e)),  # noqa: E731
                         "worst": None, "failed_sources": int(np.isnan(e).sum())}
        return {"methods": {BA.DEFAULT: rec(ours), BA.PP: rec(pp), BA.IGL: rec(igl)}}
    assert BA.verdict(entry([0.01, 0.01], [0.01, 0.01], [0.02, 0.02]))["status"] == "met"        # equal
    assert BA.verdict(entry([0.01, 0.0101], [0.01, 0.01], [0.02, 0.02]))["status"] == "missed"
    assert BA.verdict(entry([0.001, np.nan], [0.01, 0.01], [0.02, 0.02]))["status"] == "missed"  # ours raised
    v = BA.verdict(entry([0.009, 0.011], [0.01, 0.01], [np.nan, 0.02]))                        # libigl failed
    assert v["status"] == "met" and v["source_losses"] == 1 and v["worst_source_ratio"] == pytest.approx(1.1)


def test_battery_table_renders_every_row():
    entry = BA.evaluate_mesh(shapes.icosphere(2), peers(), n_sources=2)
    entry["kind"] = "sphere"
    lines = BA.table({"cases": {"icosphere(2)": entry}})
    assert lines[0].startswith("| mesh | kind | V | rule | ours (default) | potpourri3d | libigl |")
    assert "icosphere(2)" in lines[2] and "2, neumann" in lines[2]


# ---------------------------------------------------------------------------------------------
# the rule and the curvature test
# ---------------------------------------------------------------------------------------------

def test_default_rule_clauses():
    assert default_settings(shapes.icosphere(3))[:2] == (2.0, "neumann")          # constant curvature
    assert default_settings(shapes.torus(32, 16))[:2] == (0.8, "neumann")         # varying, closed
    assert default_settings(shapes.grid(10, 10))[:2] == (1.4, "average")          # a flat polygon
    assert default_settings(BA.sheared_grid(12))[:2] == (1.4, "average")          # a parallelogram
    assert default_settings(shapes.disk(8))[:2] == (0.8, "average")               # flat, round boundary
    assert default_settings(shapes.cylinder(24, 3, 1.0, 4.0))[:2] == (0.8, "average")   # flat, not a disk
    cap = BA.scanned_patch(500, 3, surface="cap")
    assert default_settings(cap)[:2] == (0.8, "average")                          # varying, with boundary
    assert default_settings(shapes.torus(32, 16), intrinsic_delaunay=False)[:2] == (1.0, "neumann")
    # the shift: at the source only on closed meshes of varying curvature (and the practical's method)
    assert default_shift(shapes.torus(32, 16)) == "source"
    assert default_shift(shapes.torus(32, 16), intrinsic_delaunay=False) == "source"
    assert {default_shift(m) for m in (shapes.icosphere(3), shapes.grid(10, 10), cap)} == {"one_ring"}
    # an isolated vertex does not change the class of the grid it sits beside
    g = shapes.grid(10, 10)
    lonely = he.SurfaceMesh(np.vstack([g.positions, [[3.0, 3, 3]]]), g.fv_indices())
    assert default_settings(lonely)[:2] == (1.4, "average")
    # explicit arguments win over the rule, one at a time
    s = HeatGeodesics(shapes.grid(10, 10), t_coef=0.5)
    assert (s.t_coef, s.boundary, s.shift) == (0.5, "average", "one_ring")
    s = HeatGeodesics(shapes.grid(10, 10), boundary="neumann")
    assert (s.t_coef, s.boundary, s.default_reason is not None) == (1.4, "neumann", True)
    s = HeatGeodesics(shapes.grid(10, 10), shift="source")
    assert (s.t_coef, s.boundary, s.shift) == (1.4, "average", "source")
    assert HeatGeodesics(shapes.grid(10, 10), t_coef=1.0, boundary="neumann",
                         shift="source").default_reason is None
    assert HeatGeodesics(shapes.grid(4, 4), t_coef="auto").t_coef == 1.4
    with pytest.raises(ValueError, match="t_coef must be a positive number or 'auto'"):
        HeatGeodesics(shapes.grid(4, 4), t_coef="fast")
    for bad in ("ring", "One_Ring", 0, True, ["one_ring"]):
        with pytest.raises(ValueError, match="shift must be one of"):
            HeatGeodesics(shapes.grid(4, 4), shift=bad)


def test_corner_turning_separates_polygons_from_round_and_ragged_boundaries():
    """pi minus the angle sum at the boundary vertices: a polygon turns only at its corners."""
    assert corner_turning(shapes.grid(8, 8)) == 1.0
    assert corner_turning(BA.sliver_strip(20, 0)) == 1.0
    assert corner_turning(shapes.disk(8)) == 0.0                                 # 2 pi spread evenly
    assert corner_turning(shapes.cylinder(12, 3, 1.0, 2.0)) == 0.0               # no turning at all
    assert corner_turning(shapes.icosphere(2)) == 0.0                            # closed
    assert 0.0 < corner_turning(BA.scanned_patch(500, 3, surface="cap")) < 1.0    # ragged
    # Gauss-Bonnet on a flat disk: the boundary turns by 2 pi in total, whatever its shape
    for mesh in (shapes.grid(8, 8), shapes.disk(8), BA.jittered_grid(10, 0.25, 0)):
        angles = np.asarray(ops.corner_angles(mesh))
        sums = np.bincount(np.asarray(mesh.fv_indices()).ravel(), weights=angles.ravel(), minlength=mesh.n_vertices)
        b = np.asarray(mesh.boundary_vertex_mask())
        assert np.isclose((np.pi - sums[b]).sum(), 2 * np.pi, rtol=1e-9, atol=1e-9)


def test_curvature_variation_against_gauss_bonnet_and_the_sphere():
    """Independent checks: 0 on flat meshes; near 0 on spheres (K = 1 / r^2 everywhere); the same for the
    same surface at any resolution and scale (so a fine torus is not mistaken for a sphere); noise raises it."""
    assert curvature_variation(shapes.grid(8, 8)) == 0.0
    ico = shapes.icosphere(3)
    assert curvature_variation(ico) < 0.05
    big = ico.with_positions(np.asarray(ico.positions) * 1e3)
    assert np.isclose(curvature_variation(big), curvature_variation(ico), rtol=1e-9, atol=0.0)
    assert curvature_variation(BA.perturbed(ico, 0.3, 0)) > 10 * curvature_variation(ico)
    # a torus has K from -1 / (r (R - r)) to 1 / (r (R + r)): far from constant at every resolution
    tori = [curvature_variation(shapes.torus(n, n // 2)) for n in (24, 96, 192)]
    assert min(tori) > 1.0 and max(tori) < 1.5 * min(tori)
    assert all(default_settings(shapes.torus(n, n // 2))[0] == 0.8 for n in (24, 192))
    # Gauss-Bonnet: the defects it uses sum to 2 pi chi
    angles = np.asarray(ops.corner_angles(ico))
    defect = 2 * np.pi - np.bincount(ico.fv_indices().ravel(), weights=angles.ravel())
    assert np.isclose(defect.sum(), 4 * np.pi, rtol=1e-12, atol=0.0)


@pytest.mark.parametrize("genus", [1, 2, 3])
def test_pretzel_has_the_genus_and_outward_normals(genus):
    mesh = shapes.pretzel(genus, levels=1)
    assert mesh.is_closed() and mesh.n_components == 1
    assert mesh.euler_characteristic() == 2 - 2 * genus
    n = np.asarray(ops.face_normals(mesh))
    c = np.asarray(mesh.positions)[mesh.fv_indices()].mean(axis=1)
    volume = (np.asarray(ops.face_areas(mesh)) * (n * c).sum(axis=1)).sum() / 3
    # 5 genus + 3 unit voxels before smoothing; Taubin smoothing keeps the volume within 25%
    assert 0.75 * (5 * genus + 3) < volume < 1.25 * (5 * genus + 3)
    with pytest.raises(he.MeshError, match="genus"):
        shapes.pretzel(0)


def test_report_renders_the_battery_and_its_goal():
    from benchmarks import harness as H
    from benchmarks import report as R
    entry = BA.evaluate_mesh(shapes.torus(24, 12), peers(), n_sources=2)
    entry["kind"] = "torus"
    battery = {"n_sources": 2, "source_noise": BA.SOURCE_NOISE, "notes": [], "cases": {"torus": entry},
               "summary": {"meshes": 1, "met": 1, "source_losses": 0, "sources": 2}}
    lines = R.accuracy_section({"sweep": [], "notes": [], "cases": {}, "battery": battery})
    assert lines[0] == "## Accuracy battery of the heat method" and any(line.startswith("| torus |") for line in lines)
    goal = R._goal_accuracy({"battery": battery, "cases": {}}, {})
    assert goal["status"] == entry["verdict"]["status"] and "meshes met" in goal["measured"]
    cfg = H.make_config(H.parse_args(["--stage", "accuracy", "--stages", "build"]))
    assert cfg.stages == ("build", "accuracy")
