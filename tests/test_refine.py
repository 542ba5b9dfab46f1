"""Intrinsic Delaunay refinement (halfedge.intrinsic.refine_delaunay) and the heat method on it.

What is checked, and against what:

* the angle bound on every triangle except those at a vertex whose angle
  sum is below 60 degrees (the paper's exception), non-negative cotan
  weights, the Delaunay property and the total area (to 1e-12), on the
  hypothesis families of :mod:`halfedge.testing` (their random disks and
  hulls have slivers of a degree or two);
* where the inserted vertices are: on flat convex disks every intrinsic edge
  is a straight segment, so its length must equal the distance in space
  between its ends' locations (an identity no step of the refinement uses);
  on curved meshes, walking every halfedge on the input triangles from its
  tail along its signpost must end at its tip;
* distances: on poor meshes they converge to the exact polyhedral distances
  (pygeodesic's MMP) as the refinement gets finer, and on coarse sliver
  meshes the refined heat method's mean error is at most half of
  potpourri3d's ``MeshHeatMethodDistanceSolver(V, F)`` (the issue's goal);
* bad input: clear errors, and a warning that names the cap.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from scipy.spatial import ConvexHull

import halfedge as he
import halfedge.operators as ops
from conftest import require_package
from halfedge.intrinsic import RefinementCapWarning, intrinsic_delaunay, refine_delaunay
from halfedge.solvers import HeatGeodesics
from halfedge.testing import convex_hull_spheres, delaunay_disks, meshes

SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large])


# ------------------------------------------------------------------ meshes with slivers
def hull_sphere(n: int = 200, seed: int = 0) -> he.SurfaceMesh:
    """Convex hull of random points on the unit sphere: coarse, closed, with slivers (smallest angle ~0.3 deg)."""
    rng = np.random.default_rng(seed)
    P = rng.normal(size=(n, 3))
    P /= np.linalg.norm(P, axis=1, keepdims=True)
    F = ConvexHull(P).simplices.copy()
    N = np.cross(P[F[:, 1]] - P[F[:, 0]], P[F[:, 2]] - P[F[:, 0]])
    outward = (N * P[F].mean(axis=1)).sum(axis=1) > 0
    F[~outward] = F[~outward][:, ::-1]
    return he.SurfaceMesh(P, F)


def sliver_grid() -> he.SurfaceMesh:
    """A unit square of 40 x 3 cells: long thin triangles (smallest angle 4.3 degrees), one boundary loop."""
    return he.shapes.grid(40, 3, width=1.0, height=1.0)


def smallest_angle(mesh) -> float:
    return float(np.degrees(np.asarray(ops.corner_angles(mesh))).min())


def refined(mesh, *args, **kwargs):
    """refine_delaunay, failing on any warning (a test mesh must not hit the cap)."""
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return refine_delaunay(mesh, *args, **kwargs)


def exact_distances(mesh, source: int):
    pygeodesic = require_package("pygeodesic.geodesic", "test", "exact distances come from pygeodesic (MMP)")
    solver = pygeodesic.PyGeodesicAlgorithmExact(np.asarray(mesh.positions), np.asarray(mesh.fv_indices()))
    return solver.geodesicDistances(np.array([source]), None)[0]


def mean_error(d, exact):
    return float(np.abs(d - exact).mean() / exact.max())


# ------------------------------------------------------------------ the triangulation
def test_the_test_meshes_are_poor():
    assert smallest_angle(hull_sphere()) < 1.0
    assert smallest_angle(sliver_grid()) < 5.0


@settings(max_examples=60, **SETTINGS)
@given(meshes(kind="any", min_points=4, max_points=70), st.sampled_from([15.0, 20.0, 25.0, 30.0]))
def test_every_triangle_meets_the_bound_except_at_sharp_vertices(mesh, bound):
    tri = refined(mesh, bound)
    angles = np.degrees(tri.corner_angles())
    exempt = tri.faces_at_sharp_vertices()
    if (~exempt).any():
        assert angles[~exempt].min() >= bound * (1 - 1e-9)
    # the exempt triangles are those at a vertex of angle sum < 60 degrees, and nothing else
    sharp = tri.angle_sums() < np.radians(60.0)
    np.testing.assert_array_equal(exempt, sharp[tri.faces].any(axis=1))
    # every cotan weight >= 0 (interior edges Delaunay, boundary edges not opposite an obtuse angle),
    # except at sharp vertices
    tail = tri.halfedge_tail
    at_sharp = sharp[tail[0::2]] | sharp[tail[1::2]]
    weights = tri.edge_cotan_weights()
    assert weights[~at_sharp].min() >= -1e-9
    # the same surface: the same area, the same angle sums at the input's vertices
    # (each insertion and flip recomputes areas from lengths: hypothesis found 3.3e-12 relative on a
    # closed 112-face mesh; a lost or doubled triangle changes the area by far more)
    area = np.asarray(ops.face_areas(mesh)).sum()
    np.testing.assert_allclose(tri.areas.sum(), area, rtol=1e-10, atol=0)
    np.testing.assert_allclose(tri.angle_sums()[:mesh.n_vertices], angle_sums(mesh), rtol=1e-9, atol=1e-12)
    assert tri.n_vertices == mesh.n_vertices + tri.n_insertions
    assert not tri.refinement["capped"]


def angle_sums(mesh):
    """Angle sums of the mesh's vertices, from its own triangles (the extrinsic corner angles)."""
    angles = np.asarray(ops.corner_angles(mesh))
    return np.bincount(np.asarray(mesh.fv_indices()).ravel(), weights=angles.ravel(), minlength=mesh.n_vertices)


@settings(max_examples=40, **SETTINGS)
@given(delaunay_disks(min_points=5, max_points=60))
def test_on_flat_disks_every_edge_length_is_the_distance_between_its_ends(mesh):
    # a convex planar domain: every geodesic is a straight segment, so an intrinsic edge's length is the
    # distance in space between the locations of its ends (the refinement itself never compares them)
    tri = refined(mesh, 28.0, max_circumradius=0.15)
    assert tri.n_insertions > 0
    x = tri.vertex_positions()
    tail = tri.halfedge_tail
    chord = np.linalg.norm(x[tail[1::2]] - x[tail[0::2]], axis=1)
    np.testing.assert_allclose(chord, tri.edge_lengths, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(x[:, 2], 0.0, rtol=0, atol=1e-15)
    # inserted vertices lie inside their input faces
    assert (tri.inserted_barycentric >= 0).all()
    np.testing.assert_allclose(tri.inserted_barycentric.sum(axis=1), 1.0, rtol=1e-12, atol=1e-12)


@settings(max_examples=30, **SETTINGS)
@given(meshes(kind=("sphere", "torus", "multi_boundary"), min_points=10, max_points=70))
def test_every_halfedge_walked_on_the_input_ends_at_its_tip(mesh):
    tri = refined(mesh, 25.0, max_circumradius=0.6 * intrinsic_delaunay(mesh).mean_edge_length())
    halfedges = tri.face_halfedges.reshape(-1)
    faces, bary = tri.trace_halfedges(halfedges)
    fv = np.asarray(mesh.fv_indices())
    ends = np.einsum("ni,nij->nj", bary, np.asarray(mesh.positions)[fv[faces]])
    tips = tri.vertex_positions()[tri.halfedge_tail[halfedges ^ 1]]
    scale = tri.edge_lengths.max()
    np.testing.assert_allclose(ends, tips, rtol=0, atol=1e-9 * scale)
    # a geodesic is never shorter than the chord between its ends, up to the error of the traced
    # positions of inserted vertices (the 1e-9 * scale above; 1.3e-12 relative was seen)
    tail = tri.halfedge_tail
    x = tri.vertex_positions()
    chord = np.linalg.norm(x[tail[1::2]] - x[tail[0::2]], axis=1)
    assert (chord <= tri.edge_lengths + 1e-9 * scale).all()


@settings(max_examples=20, **SETTINGS)
@given(meshes(kind=("disk", "sphere", "torus"), min_points=10, max_points=60), st.integers(0, 2 ** 32 - 1))
def test_locate_and_input_location_are_inverse(mesh, seed):
    tri = refined(mesh, 25.0, max_circumradius=0.5 * intrinsic_delaunay(mesh).mean_edge_length())
    rng = np.random.default_rng(seed)
    faces = rng.integers(0, mesh.n_faces, 20)
    bary = rng.dirichlet(np.ones(3), 20)
    f, b = tri.locate(faces, bary)
    g, c = tri.input_location(f, b)
    fv = np.asarray(mesh.fv_indices())
    P = np.asarray(mesh.positions)
    start = np.einsum("ni,nij->nj", bary, P[fv[faces]])
    back = np.einsum("ni,nij->nj", c, P[fv[g]])
    np.testing.assert_allclose(back, start, rtol=0, atol=1e-9 * tri.edge_lengths.max())
    assert (b >= 0).all() and (f >= 0).all() and (f < tri.faces.shape[0]).all()


def test_operators_of_the_refined_triangulation():
    mesh = hull_sphere(80, 3)
    tri = refined(mesh, 25.0)
    n = tri.n_vertices
    L, M, G = tri.laplacian(), tri.mass_matrix(), tri.gradient_matrix()
    assert L.shape == M.shape == (n, n) and G.shape == (2 * tri.faces.shape[0], n)
    np.testing.assert_allclose((L - L.T).toarray(), 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(L @ np.ones(n), 0.0, rtol=0, atol=1e-10)
    off = L.tocoo()
    assert off.data[off.row != off.col].max() <= 1e-12          # non-negative weights: L_ij <= 0
    np.testing.assert_allclose(M.diagonal().sum(), np.asarray(ops.face_areas(mesh)).sum(), rtol=1e-12, atol=0)
    area = np.tile(tri.areas, 2)
    np.testing.assert_allclose((G.T @ (area[:, None] * G.toarray())), L.toarray(), rtol=0, atol=1e-9)


def test_refinement_keeps_its_input_and_the_method_equals_the_function():
    mesh = sliver_grid()
    positions = np.array(mesh.positions)
    faces = np.array(mesh.fv_indices())
    idt = intrinsic_delaunay(mesh)
    lengths = idt.edge_lengths.copy()
    a = idt.refine_delaunay(25.0)
    b = refined(mesh, 25.0)
    assert a.n_insertions == b.n_insertions > 0
    np.testing.assert_array_equal(a.faces, b.faces)
    np.testing.assert_array_equal(a.edge_lengths, b.edge_lengths)
    np.testing.assert_array_equal(idt.edge_lengths, lengths)           # the input triangulation is untouched
    assert idt.n_vertices == mesh.n_vertices and idt.n_insertions == 0
    np.testing.assert_array_equal(mesh.positions, positions)           # and so is the mesh
    np.testing.assert_array_equal(mesh.fv_indices(), faces)


def test_a_delaunay_mesh_with_good_angles_is_left_alone():
    mesh = he.shapes.icosphere(2)
    tri = refined(mesh, 25.0)
    assert tri.n_insertions == 0 and tri.n_flips == 0
    np.testing.assert_array_equal(tri.faces, np.asarray(mesh.fv_indices()))


def test_boundary_edges_are_split_at_their_midpoints():
    # a point near the middle of the bottom side: the sliver's circumcentre lies beyond the boundary
    square = he.SurfaceMesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.02, 0]],
                            [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    tri = refined(square, 25.0)
    assert tri.refinement["n_boundary_splits"] > 0
    x = tri.vertex_positions()
    on_boundary = tri.boundary_vertex_mask()
    inserted = np.arange(tri.n_vertices) >= square.n_vertices
    bx = x[on_boundary & inserted]
    # inserted boundary vertices lie on the square's sides, at dyadic positions (midpoints of midpoints)
    side = np.minimum.reduce([np.abs(bx[:, 0]), np.abs(bx[:, 0] - 1), np.abs(bx[:, 1]), np.abs(bx[:, 1] - 1)])
    np.testing.assert_allclose(side, 0.0, rtol=0, atol=1e-15)
    along = np.where(np.abs(bx[:, 1]) < 1e-12, bx[:, 0], np.where(np.abs(bx[:, 1] - 1) < 1e-12, bx[:, 0], bx[:, 1]))
    np.testing.assert_allclose(along * 1024, np.round(along * 1024), rtol=0, atol=1e-9)
    assert np.degrees(tri.corner_angles()).min() >= 25.0


def test_sharp_cone_tip_is_exempt_and_refinement_terminates():
    # a closed thin cone: its tip's angle sum is about 20 degrees, below 60
    k, h = 6, 6.0
    ring = [[np.cos(2 * np.pi * i / k), np.sin(2 * np.pi * i / k), 0.0] for i in range(k)]
    P = np.array(ring + [[0, 0, h], [0, 0, 0]])
    F = [[i, (i + 1) % k, k] for i in range(k)] + [[(i + 1) % k, i, k + 1] for i in range(k)]
    cone = he.SurfaceMesh(P, F)
    tri = refined(cone, 30.0)
    sums = tri.angle_sums()
    assert np.degrees(sums[k]) < 60.0
    exempt = tri.faces_at_sharp_vertices()
    assert exempt.any()
    assert np.degrees(tri.corner_angles()[~exempt]).min() >= 30.0 * (1 - 1e-9)


# ------------------------------------------------------------------ the heat method on it
@settings(max_examples=8, **SETTINGS)
@given(st.one_of(delaunay_disks(min_points=15, max_points=50), convex_hull_spheres(min_points=15, max_points=50)))
def test_distances_converge_to_exact_under_refinement(mesh):
    exact = exact_distances(mesh, 0)
    area = np.asarray(ops.face_areas(mesh)).sum()
    errors = [mean_error(HeatGeodesics(mesh).distance(0), exact)]
    for n in (250, 1000, 4000):
        solver = HeatGeodesics(mesh, refine=True, max_circumradius=float(np.sqrt(area / n)))
        errors.append(mean_error(solver.distance(0), exact))
    assert errors[3] <= 0.6 * errors[0], errors
    assert errors[3] <= errors[1], errors
    assert errors[3] < 0.02, errors


@pytest.mark.parametrize("make", [hull_sphere, sliver_grid], ids=["hull-200", "grid-40x3"])
def test_refined_heat_method_halves_potpourri3d_error_on_coarse_sliver_meshes(make):
    pp3d = require_package("potpourri3d", "test", "the comparison is against potpourri3d's heat method")
    mesh = make()
    V, F = np.asarray(mesh.positions), np.asarray(mesh.fv_indices())
    peer = pp3d.MeshHeatMethodDistanceSolver(V, F)
    ours = HeatGeodesics(mesh, refine=True)
    sources = np.random.default_rng(1).choice(mesh.n_vertices, 5, replace=False)
    e_ours, e_peer = [], []
    for s in sources:
        exact = exact_distances(mesh, int(s))
        e_ours.append(mean_error(ours.distance(int(s)), exact))
        e_peer.append(mean_error(peer.compute_distance(int(s)), exact))
    assert np.mean(e_ours) <= 0.5 * np.mean(e_peer), (np.mean(e_ours), np.mean(e_peer))


def test_heat_geodesics_refine_reports_the_input_vertices():
    mesh = hull_sphere(100, 5)
    solver = HeatGeodesics(mesh, refine=True)
    n, n_all = mesh.n_vertices, solver.intrinsic.n_vertices
    assert n_all > n
    d = solver.distance(3)
    assert d.shape == (n,) and d[3] == 0.0
    full = solver.refined_distance(3)
    assert full.shape == (n_all,)
    np.testing.assert_allclose(full[:n], d, rtol=1e-12, atol=1e-14)
    D = solver.distances([3, 7, [3, 7]])
    assert D.shape == (3, n)
    np.testing.assert_allclose(D[0], d, rtol=1e-9, atol=1e-12)
    assert solver.heat(3).shape == (n,)
    assert solver.normalized_gradient(3).shape == (mesh.n_faces, 3)
    assert solver.divergence_of_x(3).shape == (n,)
    # a point source at a vertex is that vertex; a point source inside a face is located in the refinement
    f = int(np.flatnonzero(np.asarray(mesh.fv_indices())[:, 0] == 3)[0])
    np.testing.assert_allclose(solver.distance((f, (1.0, 0.0, 0.0))), d, rtol=1e-6, atol=1e-9)
    bary = np.array([0.5, 0.25, 0.25])
    inside = solver.distance((f, tuple(bary)))
    assert inside.min() > -0.05 and np.all(np.isfinite(inside))
    # 1-Lipschitz: the field from the point differs from each corner's by at most the distance between
    # them (plus the method's error); at its corners it is about that distance (a flat triangle)
    corners = np.asarray(mesh.fv_indices())[f]
    P = np.asarray(mesh.positions)
    point = bary @ P[corners]
    for c in corners:
        gap = np.linalg.norm(P[c] - point)
        assert np.abs(inside - solver.distance(int(c))).max() <= gap + 0.05
        assert abs(inside[c] - gap) <= 0.05 + 0.1 * gap


def test_edge_sources_on_the_refined_triangulation():
    """An (edge, t) point is the same point in a face of the edge, located in the refined triangles."""
    mesh = sliver_grid()                                  # flat and convex: the exact distance is Euclidean
    P, ev, ef, fv = (np.asarray(x) for x in (mesh.positions, mesh.ev_indices(), mesh.ef_indices(),
                                             mesh.fv_indices()))
    refined_solver, plain = HeatGeodesics(mesh, refine=True), HeatGeodesics(mesh)
    for e in (0, 57, 200):                                # boundary edges and an interior one
        t = 0.3
        a, b = ev[e]
        exact = np.linalg.norm(P - ((1 - t) * P[a] + t * P[b]), axis=1)
        d = refined_solver.distance((e, t))
        f = int(ef[e, 0] if ef[e, 0] >= 0 else ef[e, 1])
        bary = np.where(fv[f] == a, 1 - t, np.where(fv[f] == b, t, 0.0))
        np.testing.assert_allclose(refined_solver.distance((f, tuple(bary))), d, rtol=1e-12, atol=1e-14)
        assert mean_error(d, exact) <= 0.01, (e, mean_error(d, exact))
        assert mean_error(d, exact) <= 0.5 * mean_error(plain.distance((e, t)), exact)
    # mixed with a vertex source: the distance to the nearer one
    both = refined_solver.distance([3, (200, 0.5)])
    np.testing.assert_allclose(both, np.minimum(refined_solver.distance(3), refined_solver.distance((200, 0.5))),
                               rtol=0.0, atol=0.05)
    with pytest.raises(ValueError, match="must be in"):
        refined_solver.distance((5, 1.5))


def test_refine_follows_the_default_rule():
    """refine=True takes the default rule (h from the refined edges), with t_coef 4 where the curvature is constant."""
    from halfedge.solvers.heat import REFINED_CONSTANT_CURVATURE_T_COEF, default_settings, default_shift
    for mesh, constant in ((sliver_grid(), True), (hull_sphere(100, 5), True), (he.shapes.torus(60, 5), False)):
        solver = HeatGeodesics(mesh, refine=True)
        t_coef, boundary, reason = default_settings(mesh)
        assert solver.boundary == boundary and solver.shift == default_shift(mesh)
        if constant:
            assert solver.t_coef == REFINED_CONSTANT_CURVATURE_T_COEF == 4.0
            assert solver.default_reason.startswith("refine=True, constant Gaussian curvature")
        else:
            assert (solver.t_coef, solver.default_reason) == (t_coef, reason)
        assert solver.t == pytest.approx(solver.t_coef * solver.intrinsic.mean_edge_length() ** 2, rel=1e-12, abs=0.0)
    assert default_settings(sliver_grid())[:2] == (1.4, "average")  # the unrefined rule differs there
    solver = HeatGeodesics(sliver_grid(), refine=True, t_coef=0.5, boundary="neumann", shift="source")
    assert (solver.t_coef, solver.boundary, solver.default_reason) == (0.5, "neumann", None)


def test_refine_without_insertions_equals_the_intrinsic_delaunay_method():
    mesh = he.shapes.icosphere(2)
    a = HeatGeodesics(mesh, refine=True, max_circumradius=None, t_coef=2.0)
    assert a.intrinsic.n_insertions == 0
    b = HeatGeodesics(mesh, t_coef=2.0)
    np.testing.assert_allclose(a.distance(0), b.distance(0), rtol=1e-9, atol=1e-12)


# ------------------------------------------------------------------ bad input
@pytest.mark.parametrize("bad", [0.0, -5.0, 30.5, 45.0, float("nan"), float("inf"), True, "25", None])
def test_min_angle_outside_its_range_is_refused(bad):
    mesh = he.shapes.icosphere(0)
    with pytest.raises(ValueError, match="min_angle must be"):
        refine_delaunay(mesh, bad)
    with pytest.raises(ValueError, match="min_angle must be"):
        HeatGeodesics(mesh, refine=True, min_angle=bad)


@pytest.mark.parametrize("bad", [-1, 2.5, True, "10"])
def test_max_insertions_must_be_a_count(bad):
    with pytest.raises(ValueError, match="max_insertions must be"):
        refine_delaunay(he.shapes.icosphere(0), 25.0, bad)


@pytest.mark.parametrize("bad", [0.0, -1.0, float("nan"), "big", True])
def test_max_circumradius_must_be_a_length(bad):
    with pytest.raises(ValueError, match="max_circumradius must be"):
        refine_delaunay(he.shapes.icosphere(0), 25.0, max_circumradius=bad)
    with pytest.raises(ValueError, match="max_circumradius must be"):
        HeatGeodesics(he.shapes.icosphere(0), refine=True, max_circumradius=bad)


def test_a_polygon_mesh_is_refused():
    quad = he.SurfaceMesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2, 3]])
    with pytest.raises(he.NotATriangleMeshError):
        refine_delaunay(quad)
    with pytest.raises(he.NotATriangleMeshError):
        HeatGeodesics(quad, refine=True)


def test_refine_needs_an_intrinsic_triangulation():
    with pytest.raises(ValueError, match="intrinsic_delaunay=False"):
        HeatGeodesics(he.shapes.icosphere(1), refine=True, intrinsic_delaunay=False)


def test_hitting_the_cap_warns_and_names_it():
    mesh = sliver_grid()
    with pytest.warns(RefinementCapWarning, match=r"max_insertions=5\b"):
        tri = refine_delaunay(mesh, 25.0, max_insertions=5)
    assert tri.n_insertions == 5
    assert tri.refinement["capped"] and tri.refinement["n_left"] > 0
    with pytest.warns(RefinementCapWarning, match="max_insertions=0"):
        refine_delaunay(mesh, 25.0, max_insertions=0)
    with pytest.warns(RefinementCapWarning, match="max_insertions=7"):
        HeatGeodesics(mesh, refine=True, max_insertions=7)


def test_a_zero_area_triangle_needs_mollification():
    # a flat needle: the middle vertex on the segment between two others
    mesh = he.SurfaceMesh([[0, 0, 0], [2, 0, 0], [1, 0, 0], [1, 1, 0]], [[0, 2, 3], [2, 1, 3], [0, 1, 2]])
    with pytest.raises(he.DegenerateGeometryError, match="mollify_factor"):
        refine_delaunay(mesh)
    tri = refine_delaunay(mesh, mollify_factor=1e-5)
    assert np.isfinite(tri.edge_lengths).all()


def test_tracing_needs_a_refined_triangulation():
    with pytest.raises(ValueError, match="refine_delaunay"):
        intrinsic_delaunay(he.shapes.icosphere(1)).trace_halfedges([0])


# ------------------------------------------------------------------ the command line
def test_geodesics_refine_prints_the_insertions(capsys, tmp_path):
    require_package("polyscope", "viz", reason="the apps draw with polyscope")
    from halfedge.apps.cli import main
    path = tmp_path / "hull.obj"
    he.write_mesh(path, hull_sphere(120, 2))
    code = main(["geodesics", str(path), "--refine", "--min-angle", "28", "--gl", "mock", "--size", "320x240",
                 "--screenshot", str(tmp_path / "g.png")])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "intrinsic Delaunay refinement (min angle 28 degrees)" in out
    assert "insertions" in out and "smallest angle" in out
    assert "factorizing" in out and (tmp_path / "g.png").exists()
    code = main(["geodesics", str(path), "--refine", "--source", "e5:0.25", "f2:0.2,0.3,0.5", "--gl", "mock",
                 "--no-screenshot", "--save", str(tmp_path / "d.npz")])
    out, err = capsys.readouterr()
    assert code == 0, err
    assert "(5, 0.25)" in out and (tmp_path / "d.npz").exists()
    d = np.load(tmp_path / "d.npz")["vertex/distance"]
    assert d.shape == (120,) and np.isfinite(d).all()
    code = main(["geodesics", "--refine", "--min-angle", "31", "--gl", "mock", "--no-screenshot"])
    out, err = capsys.readouterr()
    assert code != 0 and "min_angle must be" in err and "Traceback" not in err
