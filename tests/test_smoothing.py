"""halfedge.solvers smoothing: new meshes, the formulas, the peers, the boundary, area and volume.

* every function returns a new mesh with the same connectivity and never
  changes its argument (positions compared bit for bit);
* explicit Laplacian and Taubin smoothing equal PyGEL3D's
  ``laplacian_smooth`` / ``taubin_smooth`` (boundary free, PyGEL3D's rule),
  and the cotan variant equals ``X - s diag(L)^-1 L X`` with libigl's matrix;
* implicit smoothing equals a direct solve of ``(M - t C) X' = M X`` with
  libigl's ``cotmatrix`` C and ``massmatrix`` M (boundary free and fixed);
  a sphere shrinks by ``1 + 2 t / R^2`` per step;
* conformalized mean curvature flow rounds spot into a sphere, keeps area and
  centroid, and keeps a fixed boundary;
* boundary fixed keeps the boundary bit for bit, free moves it;
* Taubin keeps the volume far better than Laplacian smoothing; area and
  volume are reported;
* bad input (negative or too large step, mu of the wrong sign, t <= 0,
  unknown options, polygons) raises clear errors.
"""

from __future__ import annotations

import doctest

import numpy as np
import pytest
import scipy.sparse.linalg as sla
from hypothesis import HealthCheck, given, settings

import halfedge as he
from conftest import require_package
from halfedge import operators as ops
from halfedge import shapes, solvers
from halfedge.solvers import smoothing
from halfedge.testing import meshes

FEW = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def noisy(mesh, amount=0.3, seed=0):
    """``mesh`` with every vertex moved by a normal deviate of ``amount`` mean edge lengths."""
    rng = np.random.default_rng(seed)
    h = np.linalg.norm(ops.edge_vectors(mesh), axis=1).mean()
    return mesh.with_positions(mesh.positions + rng.normal(scale=amount * h, size=mesh.positions.shape))


def all_smoothers(mesh):
    t = np.linalg.norm(ops.edge_vectors(mesh), axis=1).mean() ** 2
    return {
        "laplacian uniform": lambda m, **kw: solvers.laplacian_smooth(m, 3, 0.5, **kw),
        "laplacian cotan": lambda m, **kw: solvers.laplacian_smooth(m, 2, 0.3, "cotan", **kw),
        "taubin": lambda m, **kw: solvers.taubin_smooth(m, 3, **kw),
        "implicit": lambda m, **kw: solvers.implicit_smooth(m, t, 2, **kw),
        "implicit uniform": lambda m, **kw: solvers.implicit_smooth(m, 0.5, 1, "uniform", **kw),
        "cmcf": lambda m, **kw: solvers.conformal_mean_curvature_flow(m, t, 2, **kw),
    }


# ================================================================ new meshes, arguments untouched
@pytest.mark.parametrize("name", list(all_smoothers(shapes.disk(2))))
@pytest.mark.parametrize("boundary", smoothing.BOUNDARY_MODES)
def test_returns_a_new_mesh_and_never_changes_its_argument(name, boundary):
    mesh = noisy(shapes.disk(6))
    before = mesh.positions.copy()
    smoothed, change = all_smoothers(mesh)[name](mesh, boundary=boundary, return_change=True)
    assert smoothed is not mesh and isinstance(smoothed, he.SurfaceMesh)
    assert np.array_equal(mesh.positions, before)                          # untouched
    assert np.array_equal(smoothed.fv_indices(), mesh.fv_indices())        # same connectivity
    assert not np.array_equal(smoothed.positions, before)
    assert isinstance(change, solvers.ShapeChange)
    if name == "cmcf" and boundary == "free":                              # normalized: the area is kept
        np.testing.assert_allclose(change.area_ratio, 1.0, rtol=1e-12, atol=0)
    else:
        assert change.area_after < change.area_before
    b = mesh.boundary_vertex_mask()
    moved = np.abs(smoothed.positions - before).max(axis=1)
    if boundary == "fixed":
        assert np.all(moved[b] == 0)
    else:
        assert moved[b].max() > 0
    assert moved[~b].max() > 0


@FEW
@given(meshes(max_points=50, relabel=True))
def test_every_smoother_on_random_meshes(mesh):
    before = mesh.positions.copy()
    for name, smooth in all_smoothers(mesh).items():
        out = smooth(mesh)
        assert np.array_equal(mesh.positions, before), name
        assert np.isfinite(out.positions).all(), name
        assert np.array_equal(out.fv_indices(), mesh.fv_indices()), name


def test_zero_iterations_is_an_unchanged_copy():
    mesh = noisy(shapes.icosphere(2))
    for smooth in (lambda m: solvers.laplacian_smooth(m, 0), lambda m: solvers.taubin_smooth(m, 0),
                   lambda m: solvers.implicit_smooth(m, 0.1, 0)):
        out = smooth(mesh)
        assert out is not mesh and np.array_equal(out.positions, mesh.positions)


def test_isolated_vertices_never_move():
    sphere = noisy(shapes.icosphere(2))
    mesh = he.SurfaceMesh(np.vstack([sphere.positions, [[5.0, 5.0, 5.0]]]), sphere.fv_indices())
    for name, smooth in all_smoothers(mesh).items():
        out = smooth(mesh, boundary="free")
        assert np.array_equal(out.positions[-1], [5.0, 5.0, 5.0]), name


# ================================================================ the formulas and the peers
def pygel_ids(g, positions):
    from scipy.spatial import cKDTree
    distance, ids = cKDTree(g.positions()).query(positions)
    assert distance.max() == 0
    return ids


@pytest.mark.parametrize("which", ["disk", "spot"])
def test_laplacian_and_taubin_equal_pygel3d(which, spot):
    hmesh = require_package("pygel3d.hmesh", reason="PyGEL3D's smoothing is the reference")
    mesh = noisy(shapes.disk(8)) if which == "disk" else spot
    V, F = np.ascontiguousarray(mesh.positions), np.ascontiguousarray(mesh.fv_indices())
    g = hmesh.Manifold.from_triangles(V, F)
    ids = pygel_ids(g, V)
    hmesh.laplacian_smooth(g, 0.25, 5)                                     # (its weight is a C float)
    ours = solvers.laplacian_smooth(mesh, 5, 0.25, boundary="free")
    np.testing.assert_allclose(ours.positions, g.positions()[ids], rtol=0, atol=1e-12)
    g = hmesh.Manifold.from_triangles(V, F)
    hmesh.taubin_smooth(g, 4)                                              # lam 0.5, mu -0.52
    ours = solvers.taubin_smooth(mesh, 4, 0.5, -0.52, boundary="free")
    np.testing.assert_allclose(ours.positions, g.positions()[ids], rtol=0, atol=1e-12)


def test_uniform_step_is_the_neighbour_average():
    mesh = noisy(shapes.disk(5))
    out = solvers.laplacian_smooth(mesh, 1, 0.7)
    x = mesh.positions
    for v in range(mesh.n_vertices):
        ring = list(mesh.adjacent_vertices(v))
        expected = x[v] if mesh.is_boundary_vertex(v) else x[v] + 0.7 * (x[ring].mean(axis=0) - x[v])
        np.testing.assert_allclose(out.positions[v], expected, rtol=0, atol=1e-14)


def test_cotan_steps_against_libigl(bunnyhead):
    igl = require_package("igl", reason="libigl's cotmatrix is the reference")
    mesh = bunnyhead
    X = np.array(mesh.positions)
    interior = ~mesh.boundary_vertex_mask()
    for _ in range(2):                                                     # the weights follow the geometry
        C = igl.cotmatrix(X, np.ascontiguousarray(mesh.fv_indices()))
        step = (C @ X) / C.diagonal()[:, None]                             # = -D^-1 L X
        X[interior] = X[interior] - 0.25 * step[interior]
    ours = solvers.laplacian_smooth(mesh, 2, 0.25, "cotan")
    np.testing.assert_allclose(ours.positions, X, rtol=0, atol=1e-12 * np.abs(X).max())


@pytest.mark.parametrize("boundary", smoothing.BOUNDARY_MODES)
def test_implicit_smoothing_against_a_direct_solve_with_libigl(boundary, bunnyhead):
    igl = require_package("igl", reason="libigl's cotmatrix and massmatrix are the reference")
    mesh = bunnyhead
    V, F = np.ascontiguousarray(mesh.positions), np.ascontiguousarray(mesh.fv_indices())
    C = igl.cotmatrix(V, F)
    M = igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_BARYCENTRIC)
    t = 4 * np.linalg.norm(ops.edge_vectors(mesh), axis=1).mean() ** 2
    A = (M - t * C).tocsc()
    X = V.copy()
    fixed = mesh.boundary_vertex_mask() if boundary == "fixed" else np.zeros(mesh.n_vertices, bool)
    free = ~fixed
    for _ in range(3):                                                     # the operators of the original mesh
        B = M @ X - A[:, fixed] @ X[fixed]
        X[free] = sla.spsolve(A[free][:, free].tocsc(), B[free])
    ours = solvers.implicit_smooth(mesh, t, 3, boundary=boundary)
    np.testing.assert_allclose(ours.positions, X, rtol=0, atol=1e-10 * np.abs(X).max())


def test_implicit_smoothing_shrinks_a_sphere_as_the_flow_says():
    R, t = 2.0, 0.04
    sphere = shapes.icosphere(5, radius=R)
    out = solvers.implicit_smooth(sphere, t, 2)
    radius = np.linalg.norm(out.positions, axis=1)
    # (M + t L) x = M x' with L x ~ 2 M x / R^2: r' = r / (1 + 2 t / R^2) per step
    np.testing.assert_allclose(radius, R / (1 + 2 * t / R ** 2) ** 2, rtol=2e-3, atol=0)


def test_taubin_keeps_the_volume_and_laplacian_shrinks(spot):
    _, lap = solvers.laplacian_smooth(spot, 20, 0.5, return_change=True)
    _, tau = solvers.taubin_smooth(spot, 20, return_change=True)
    assert lap.volume_ratio < 0.95
    assert abs(tau.volume_ratio - 1) < abs(lap.volume_ratio - 1) / 5
    assert "volume" in str(tau) and "%" in str(tau)
    assert np.isnan(solvers.shape_change(shapes.disk(3), shapes.disk(3)).volume_ratio)
    assert "not enclosed" in str(solvers.shape_change(shapes.disk(3), shapes.disk(3)))


def test_smoothing_removes_noise(spot):
    rough = noisy(spot, seed=3)
    def roughness(m):
        return float(np.abs(ops.mean_curvature_normal(m)).mean())
    t = np.linalg.norm(ops.edge_vectors(spot), axis=1).mean() ** 2
    # measured: 0.31, 0.51, 0.51 and 0.44 of the noisy mesh's (spot itself: 0.29)
    for out in (solvers.laplacian_smooth(rough, 5), solvers.taubin_smooth(rough, 5),
                solvers.implicit_smooth(rough, t), solvers.conformal_mean_curvature_flow(rough, t)):
        assert roughness(out) < 0.6 * roughness(rough)


# ================================================================ conformalized mean curvature flow
def centroid(mesh):
    """Area-weighted centroid of the triangles."""
    a = ops.face_areas(mesh)
    return (a[:, None] * mesh.positions[mesh.fv_indices()].mean(axis=1)).sum(axis=0) / a.sum()


def test_conformal_flow_makes_spot_round_and_keeps_its_area_and_centroid(spot):
    area = smoothing.surface_area(spot)
    ball, change = solvers.conformal_mean_curvature_flow(spot, 0.01 * area, iterations=30, return_change=True)
    centre = centroid(ball)
    r = np.linalg.norm(ball.positions - centre, axis=1)
    assert r.std() / r.mean() < 0.01                                       # measured 0.0043 (spot: 0.38)
    np.testing.assert_allclose(change.area_ratio, 1.0, rtol=1e-12, atol=0)
    np.testing.assert_allclose(centre, centroid(spot), rtol=0, atol=1e-12)
    assert np.all(ops.mean_curvature(ball) > 0)                            # convex


def test_conformal_flow_with_a_fixed_boundary(bunnyhead):
    t = 0.01 * smoothing.surface_area(bunnyhead)
    out = solvers.conformal_mean_curvature_flow(bunnyhead, t, iterations=5)
    b = bunnyhead.boundary_vertex_mask()
    assert np.array_equal(out.positions[b], bunnyhead.positions[b])
    free = solvers.conformal_mean_curvature_flow(bunnyhead, t, iterations=2, boundary="free")
    np.testing.assert_allclose(smoothing.surface_area(free), smoothing.surface_area(bunnyhead), rtol=1e-12, atol=0)
    with pytest.raises(ValueError, match="normalize=True"):
        solvers.conformal_mean_curvature_flow(bunnyhead, t, normalize=True)


# ================================================================ area, volume, errors, docs
def test_area_and_volume():
    sphere = shapes.icosphere(6, radius=2.0)
    assert abs(smoothing.enclosed_volume(sphere) - 4 / 3 * np.pi * 8) < 1e-3 * 4 / 3 * np.pi * 8
    assert abs(smoothing.surface_area(sphere) - 16 * np.pi) < 1e-3 * 16 * np.pi
    moved = sphere.with_positions(sphere.positions + [10.0, -3.0, 1.0])
    np.testing.assert_allclose(smoothing.enclosed_volume(moved), smoothing.enclosed_volume(sphere), rtol=1e-12, atol=0)
    inside_out = he.SurfaceMesh(sphere.positions, sphere.fv_indices()[:, ::-1])
    assert smoothing.enclosed_volume(inside_out) < 0
    assert np.isnan(smoothing.enclosed_volume(shapes.disk(3)))


@pytest.mark.parametrize("call, match", [
    (lambda m: solvers.laplacian_smooth(m, 1, -0.5), r"step must be in \(0, 1\]"),
    (lambda m: solvers.laplacian_smooth(m, 1, 0.0), r"step must be in \(0, 1\]"),
    (lambda m: solvers.laplacian_smooth(m, 1, 1.5), r"step must be in \(0, 1\]"),
    (lambda m: solvers.laplacian_smooth(m, 1, float("nan")), "step"),
    (lambda m: solvers.laplacian_smooth(m, -1), "iterations must be an integer >= 0"),
    (lambda m: solvers.laplacian_smooth(m, 1.5), "iterations"),
    (lambda m: solvers.laplacian_smooth(m, weights="mean"), "weights must be one of"),
    (lambda m: solvers.laplacian_smooth(m, boundary="clamped"), "boundary must be one of"),
    (lambda m: solvers.taubin_smooth(m, lam=-0.5), "lam"),
    (lambda m: solvers.taubin_smooth(m, mu=0.53), "mu must be negative"),
    (lambda m: solvers.taubin_smooth(m, lam=0.6, mu=-0.5), "lam < -mu"),
    (lambda m: solvers.implicit_smooth(m, -1.0), "t must be a positive"),
    (lambda m: solvers.implicit_smooth(m, 0.0), "t must be a positive"),
    (lambda m: solvers.implicit_smooth(m, 0.1, mass="lumped"), "mass"),
    (lambda m: solvers.conformal_mean_curvature_flow(m, "soon"), "t must be a positive"),
])
def test_bad_input_raises_clear_errors(call, match):
    with pytest.raises(ValueError, match=match):
        call(shapes.icosphere(1))


def test_polygon_meshes_are_refused():
    with pytest.raises(he.NotATriangleMeshError, match="laplacian_smooth"):
        solvers.laplacian_smooth(shapes.cube())


def test_docstring_examples():
    result = doctest.testmod(smoothing, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0 and result.attempted > 10
