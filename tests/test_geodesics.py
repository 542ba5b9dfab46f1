"""Tests of the heat method (halfedge.solvers.HeatGeodesics) against independent truth.

Truth: Euclidean distance on flat convex meshes, great-circle distance on
spheres, exact polyhedral geodesics (MMP, pygeodesic) on spot and bunnyhead,
and the reference implementations potpourri3d and libigl run with the same t.
Errors are reported as mean |d - d_exact| / max d_exact (the issue's measure).
"""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings

import halfedge as he
from conftest import missing, require_package
from halfedge import operators as ops
from halfedge.solvers import (HeatGeodesics, HeatUnderflowError, HeatUnderflowWarning, _heat_engine, available_backends,
                              geodesic_distance, heat, linear)
from halfedge.testing import convex_hull_spheres, delaunay_disks

SOURCE = 0  # the fixed source vertex of the accuracy tests


def rel_error(d, exact):
    return np.abs(d - exact).mean() / exact.max()


def arrays(mesh):
    return np.asarray(mesh.positions, dtype=np.float64), np.asarray(mesh.fv_indices(), dtype=np.int64)


def exact_distance(mesh, sources):
    pygeodesic = require_package("pygeodesic.geodesic")
    V, F = arrays(mesh)
    d, _ = pygeodesic.PyGeodesicAlgorithmExact(V, F).geodesicDistances(np.atleast_1d(sources))
    return d


@pytest.fixture(scope="module")
def spot_exact(spot):
    return exact_distance(spot, SOURCE)


@pytest.fixture(scope="module")
def bunnyhead_exact(bunnyhead):
    return exact_distance(bunnyhead, SOURCE)


def two_components():
    a = he.shapes.icosphere(2)
    V = np.vstack([a.positions, np.asarray(a.positions) + [5.0, 0, 0]])
    return he.SurfaceMesh(V, np.vstack([a.fv_indices(), a.fv_indices() + a.n_vertices])), a


# ---------------------------------------------------------------------------------------------
# accuracy against exact geodesics and reference implementations
# ---------------------------------------------------------------------------------------------

def test_spot_against_exact_geodesics(spot, spot_exact):
    d = HeatGeodesics(spot).distance(SOURCE)
    assert d[SOURCE] == 0.0
    assert rel_error(d, spot_exact) <= 0.010


def test_bunnyhead_against_exact_geodesics(bunnyhead, bunnyhead_exact):
    d = HeatGeodesics(bunnyhead).distance(SOURCE)
    assert rel_error(d, bunnyhead_exact) <= 0.016


@pytest.mark.parametrize("name", ["spot", "bunnyhead"])
def test_agrees_with_potpourri3d_at_the_same_t(name, request):
    pp3d = require_package("potpourri3d")
    mesh = request.getfixturevalue(name)
    V, F = arrays(mesh)
    ours = HeatGeodesics(mesh, t_coef=1.0, boundary="neumann", intrinsic_delaunay=False)
    ref = pp3d.MeshHeatMethodDistanceSolver(V, F, t_coef=1.0, use_robust=False)
    for s in (SOURCE, mesh.n_vertices // 2):
        d, dp = ours.distance(s), ref.compute_distance(s)
        # the remaining difference is potpourri3d's L + 1e-6 I in the Poisson step (we pin a vertex)
        assert np.abs(d - dp).max() <= 1e-3 * dp.max()


def test_average_boundary_with_voronoi_mass_equals_libigl(bunnyhead):
    igl = require_package("igl")
    V, F = arrays(bunnyhead)
    ours = HeatGeodesics(bunnyhead, boundary="average", mass="voronoi", intrinsic_delaunay=False)
    data = igl.HeatGeodesicsData()
    igl.heat_geodesics_precompute(V, F, ours.t, data)
    for s in (SOURCE, 700):
        ref = igl.heat_geodesics_solve(data, np.array([s], dtype=np.int64))
        # same discretisation (Neumann/Dirichlet average, Voronoi mass, unbiased Poisson step)
        assert np.abs(ours.distance(s) - ref).max() <= 1e-10 * ref.max()


def test_icosphere_error_decreases_with_refinement():
    errors = []
    for level in range(1, 6):
        mesh = he.shapes.icosphere(level)
        P = np.asarray(mesh.positions)
        great_circle = np.arccos(np.clip(P @ P[0], -1.0, 1.0))
        errors.append(np.abs(HeatGeodesics(mesh).distance(0) - great_circle).mean() / np.pi)
    assert all(b < a for a, b in zip(errors, errors[1:])), errors
    assert errors[-1] < 0.004


def test_flat_grid_approaches_euclidean_distance():
    errors = []
    for n in (10, 20, 40, 80):
        mesh = he.shapes.grid(n, n)
        P = np.asarray(mesh.positions)
        s = (n // 2) * (n + 1) + n // 2               # the centre
        errors.append(rel_error(HeatGeodesics(mesh).distance(s), np.linalg.norm(P - P[s], axis=1)))
    assert all(b < a for a, b in zip(errors, errors[1:])), errors
    assert errors[-1] < 0.008


def test_multi_source_is_pointwise_minimum(spot):
    solver = HeatGeodesics(spot)
    S = [0, 1000, 2000]
    single = solver.distances(S)
    multi = solver.distance(S)
    scale = multi.max()
    assert np.abs(multi - single.min(axis=0)).mean() <= 0.015 * scale
    assert np.abs(multi[S]).max() <= 0.015 * scale        # every source ~0, none favoured
    exact = exact_distance(spot, np.array(S))
    assert rel_error(multi, exact) <= 0.015


def test_distance_from_the_boundary_is_not_halved():
    # cgal#9565: a min |phi - phi(s)| rule halves distances near a boundary used as the source set
    mesh = he.shapes.disk(16)
    r = np.linalg.norm(np.asarray(mesh.positions)[:, :2], axis=1)
    boundary = np.flatnonzero(mesh.boundary_vertex_mask())
    d = HeatGeodesics(mesh).distance(boundary)
    exact = 1.0 - r
    near = (exact > 0.05) & (exact < 0.2)
    assert rel_error(d, exact) < 0.005
    assert (d[near] / exact[near]).min() > 0.9
    assert np.abs(d[boundary]).max() < 0.01


@settings(max_examples=10, deadline=None)
@given(convex_hull_spheres(min_points=200, max_points=400, min_angle=20))
def test_at_least_euclidean_distance_up_to_the_method_error(mesh):
    P = np.asarray(mesh.positions)
    d = HeatGeodesics(mesh).distance(0)
    chord = np.linalg.norm(P - P[0], axis=1)
    assert (d >= chord - 0.05 * d.max()).all()


# ---------------------------------------------------------------------------------------------
# prefactorization: changing the source changes only right-hand sides (Q12)
# ---------------------------------------------------------------------------------------------

def test_second_distance_call_does_no_new_factorization(spot, monkeypatch):
    calls = []
    real = linear.Factorization.__init__

    def counting(self, A):                  # every backend's factorization starts here
        calls.append(A.shape)
        real(self, A)

    monkeypatch.setattr(linear.Factorization, "__init__", counting)
    solver = HeatGeodesics(spot)
    assert calls == [] and solver.factorizations == {}      # lazy: nothing before the first query
    d0 = solver.distance(0)
    assert len(calls) == 2                                   # M + tL and the pinned L
    made = dict(solver.factorizations)
    d1 = solver.distance(17)
    solver.distances([3, [4, 5]])
    solver.heat(9), solver.normalized_gradient(9), solver.divergence_of_x(9)
    assert len(calls) == 2
    assert all(solver.factorizations[k] is v for k, v in made.items())
    assert not np.array_equal(d0, d1)


def test_lazy_precompute_and_repr():
    mesh = he.shapes.grid(6, 6)
    solver = HeatGeodesics(mesh, t_coef=1.0, boundary="average")
    assert "none yet" in repr(solver)
    solver.precompute()
    assert set(solver.factorizations) == {"heat_neumann", "heat_dirichlet", "poisson"}
    assert np.isclose(solver.t, solver.mean_edge_length ** 2, rtol=1e-15, atol=0.0)
    # the default rule: a flat grid is a polygon of constant (zero) Gaussian curvature
    auto = HeatGeodesics(mesh)
    assert (auto.t_coef, auto.boundary, auto.shift) == (1.4, "average", "one_ring")
    assert "a polygon of constant Gaussian curvature" in auto.default_reason
    assert np.isclose(HeatGeodesics(mesh, t_coef=3.0).t, 3.0 * solver.t, rtol=1e-15, atol=0.0)
    # on a closed mesh the boundary condition does not matter: one heat factorization
    closed = HeatGeodesics(he.shapes.icosphere(1), boundary="average").precompute()
    assert set(closed.factorizations) == {"heat_neumann", "poisson"}


def test_distances_equal_separate_calls(spot):
    solver = HeatGeodesics(spot)
    sources = [0, [10, 20], (5, (0.2, 0.3, 0.5)), 2929]
    D = solver.distances(sources)
    assert D.shape == (4, spot.n_vertices)
    for row, s in zip(D, sources):
        assert np.abs(row - solver.distance(s)).max() < 1e-12


def test_distances_batches_agree(monkeypatch):
    mesh = he.shapes.icosphere(2)
    solver = HeatGeodesics(mesh)
    full = solver.distances(list(range(7)))
    monkeypatch.setattr(_heat_engine, "BATCH_BYTES", 1)      # one column per batch
    monkeypatch.setattr(_heat_engine, "BATCH_MIN", 1)
    assert np.abs(solver.distances(list(range(7))) - full).max() < 1e-12


BATCH_BACKENDS = [b for b in ("scipy", "cholespy", "pardiso") if b in available_backends()]


@pytest.mark.parametrize("backend", BATCH_BACKENDS)
@pytest.mark.parametrize("boundary", ["neumann", "average", "dirichlet"])
def test_batches_reuse_their_work_arrays(monkeypatch, bunnyhead, backend, boundary):
    """Batches of 3 share one set of work arrays (right-hand sides cleared between batches): every
    field still equals its own distance() call, for vertex, set and point sources."""
    monkeypatch.setattr(_heat_engine, "BATCH_MIN", 1)
    monkeypatch.setattr(_heat_engine, "BATCH_MAX", 3)
    solver = HeatGeodesics(bunnyhead, boundary=boundary, backend=backend)
    interior = np.flatnonzero(~np.asarray(bunnyhead.boundary_vertex_mask()))
    face = int(np.flatnonzero(~np.asarray(bunnyhead.boundary_vertex_mask())[bunnyhead.fv_indices()].any(1))[0])
    sources = [int(interior[0]), [int(interior[5]), int(interior[900])], (face, (0.2, 0.3, 0.5)),
               int(interior[40]), int(interior[41]), [int(interior[7])], int(interior[300]), int(interior[-1])]
    D = solver.distances(sources)                        # batches of 3, 3, 2
    for row, s in zip(D, sources):
        d = solver.distance(s)
        assert np.abs(row - d).max() <= 1e-12 * d.max(), s


@pytest.mark.parametrize("backend", BATCH_BACKENDS)
def test_batches_are_equal_and_no_wider_than_the_backend_solves_best(monkeypatch, spot, backend):
    solver = HeatGeodesics(spot, backend=backend)
    widths = []
    store = heat.store_fields
    monkeypatch.setattr(heat, "store_fields", lambda out, start, D: widths.append(D.shape[1]) or store(out, start, D))
    D = solver.distances(list(range(100)))
    best = min(f.best_columns for f in solver.factorizations.values())
    assert np.abs(D[37] - solver.distance(37)).max() <= 1e-12 * D[37].max()
    assert sum(widths) == 100 and max(widths) <= best and max(widths) - min(widths) <= 1
    assert best == (20 if backend == "cholespy" else 32)


def test_batches_on_two_components(monkeypatch):
    monkeypatch.setattr(_heat_engine, "BATCH_MIN", 1)
    monkeypatch.setattr(_heat_engine, "BATCH_MAX", 2)
    mesh, one = two_components()
    solver = HeatGeodesics(mesh)
    sources = [0, one.n_vertices + 3, [1, one.n_vertices + 7], 5, one.n_vertices]
    D = solver.distances(sources)
    for row, s in zip(D, sources):
        d = solver.distance(s)
        assert np.array_equal(np.isinf(row), np.isinf(d))
        finite = np.isfinite(d)
        assert np.abs(row[finite] - d[finite]).max() <= 1e-12 * d[finite].max()


@pytest.mark.parametrize("backend", linear.BACKENDS)
def test_every_backend_gives_the_same_distance(bunnyhead, backend):
    if backend not in available_backends():
        missing(f"linear solver backend {backend} is not installed (the README's install brings it)")
    ref = HeatGeodesics(bunnyhead, boundary="average", backend="scipy").distances([SOURCE, 700])
    d = HeatGeodesics(bunnyhead, boundary="average", backend=backend).distances([SOURCE, 700])
    assert np.abs(d - ref).max() <= 1e-8 * ref.max()


# ---------------------------------------------------------------------------------------------
# sources, boundary conditions, intermediate fields
# ---------------------------------------------------------------------------------------------

def test_point_sources():
    mesh = he.shapes.grid(30, 30)
    solver = HeatGeodesics(mesh)
    F = mesh.fv_indices()
    f = 2 * (15 * 30 + 15)
    assert np.abs(solver.distance((f, [0.0, 1.0, 0.0])) - solver.distance(int(F[f, 1]))).max() < 1e-12
    b = np.array([0.2, 0.3, 0.5])
    P = np.asarray(mesh.positions)
    point = b @ P[F[f]]
    d = solver.distance((f, b))
    assert rel_error(d, np.linalg.norm(P - point, axis=1)) < 0.015
    # shift="source" makes the corners' distances right on average (weighted by the coordinates)
    d = HeatGeodesics(mesh, shift="source").distance((f, b))
    corner_error = d[F[f]] - np.linalg.norm(P[F[f]] - point, axis=1)
    assert abs(b @ corner_error) < 1e-12


def test_component_without_source_is_inf():
    mesh, one = two_components()
    d = HeatGeodesics(mesh).distance(3)
    n = one.n_vertices
    assert np.isinf(d[n:]).all() and np.isfinite(d[:n]).all()
    assert np.abs(d[:n] - HeatGeodesics(one).distance(3)).max() < 1e-10
    both = HeatGeodesics(mesh).distance([3, n + 3])      # one source on each: each shifted on its own
    assert np.isfinite(both).all() and both[3] == 0.0 and both[n + 3] == 0.0
    assert np.abs(both[n:] - both[:n]).max() < 1e-10


def test_isolated_vertex():
    g = he.shapes.grid(8, 8)
    mesh = he.SurfaceMesh(np.vstack([g.positions, [[3.0, 3, 3]]]), g.fv_indices())
    solver = HeatGeodesics(mesh)
    d = solver.distance(0)
    assert np.isinf(d[-1]) and np.isfinite(d[:-1]).all()
    assert np.abs(d[:-1] - HeatGeodesics(g).distance(0)).max() < 1e-10
    d2 = solver.distance([0, mesh.n_vertices - 1])
    assert d2[-1] == 0.0


@pytest.mark.parametrize("boundary", ["neumann", "dirichlet", "average"])
def test_boundary_conditions_on_a_flat_grid(boundary):
    mesh = he.shapes.grid(40, 40)
    P = np.asarray(mesh.positions)
    s = 20 * 41 + 13
    solver = HeatGeodesics(mesh, boundary=boundary)
    u = solver.heat(s)
    on_boundary = mesh.boundary_vertex_mask()
    if boundary == "dirichlet":
        assert (u[on_boundary] == 0).all()
    else:
        assert (u[on_boundary] > 0).all()
    limit = {"neumann": 0.008, "average": 0.010, "dirichlet": 0.03}[boundary]
    assert rel_error(solver.distance(s), np.linalg.norm(P - P[s], axis=1)) < limit


def test_dirichlet_rejects_a_boundary_source():
    mesh = he.shapes.grid(5, 5)
    with pytest.raises(ValueError, match="lies on the boundary"):
        HeatGeodesics(mesh, boundary="dirichlet").distance(0)
    assert np.isfinite(HeatGeodesics(mesh, boundary="average").distance(0)).all()


def test_intermediate_fields(spot):
    solver = HeatGeodesics(spot, intrinsic_delaunay=False)     # the practical's fields on the mesh's faces
    u = solver.heat(SOURCE)
    assert u.argmax() == SOURCE and u.shape == (spot.n_vertices,)
    X = solver.normalized_gradient(SOURCE)
    assert X.shape == (spot.n_faces, 3)
    assert np.allclose(np.linalg.norm(X, axis=1), 1.0, rtol=1e-14, atol=0.0)
    grad_u = ops.gradient(spot, u)
    assert np.allclose(X, -grad_u / np.linalg.norm(grad_u, axis=1)[:, None], rtol=0.0, atol=1e-13)
    assert np.abs((X * ops.face_normals(spot)).sum(1)).max() < 1e-12    # tangent
    div = solver.divergence_of_x(SOURCE)
    assert np.allclose(div, ops.divergence(spot, X), rtol=0.0, atol=1e-13 * np.abs(div).max())
    assert abs(div.sum()) < 1e-10 and div[SOURCE] > 0                   # a source: X diverges
    # the distance solves the Poisson step L phi = -div(X) / 2 (up to the pinned vertex)
    d = solver.distance(SOURCE)
    r = ops.cotan_laplacian(spot) @ d + div / 2
    assert np.abs(r[1:]).max() < 1e-10 * np.abs(div).max()


def test_stable_normalisation_on_a_tiny_scale():
    # scaling the mesh by s scales u by s^-2 and grad u by s^-3: at s = 1e60 |grad u|^2 ~ 1e-360
    # underflows, at s = 1e-70 it overflows (1e420); the distance must simply scale with the mesh
    mesh = he.shapes.icosphere(3)
    ref = HeatGeodesics(mesh).distance(0)
    for scale in (1e60, 1e-70):
        d = HeatGeodesics(mesh.with_positions(np.asarray(mesh.positions) * scale)).distance(0)
        assert np.abs(d / scale - ref).max() < 1e-9 * ref.max()


def test_underflow_falls_back_to_longer_times():
    mesh = he.shapes.grid(40, 40)
    solver = HeatGeodesics(mesh, t_coef=1e-5)
    assert (solver.heat(0) == 0).any()                        # u underflows far from the corner
    with pytest.warns(HeatUnderflowWarning, match="underflowed to 0"):
        d = solver.distance(0)
    assert np.isfinite(d).all() and d[0] == 0.0
    assert "heat_neumann@2t" in solver.factorizations
    with pytest.raises(HeatUnderflowError, match="larger t_coef"):
        HeatGeodesics(mesh, t_coef=1e-9).distance(0)          # even 1024 t underflows


def test_underflow_fallback_is_accurate(spot, spot_exact, monkeypatch):
    # pretend that u < 1e-11 underflowed (16% of spot's vertices): X there comes from the heat at 2t.
    # On this coarse mesh the distances at t and 2t differ by 2.5% of the maximum; the patched field
    # stays closer to the one at t.
    ref = HeatGeodesics(spot, intrinsic_delaunay=False).distance(SOURCE)
    at_2t = HeatGeodesics(spot, t_coef=2.0, intrinsic_delaunay=False).distance(SOURCE)
    solver = HeatGeodesics(spot, intrinsic_delaunay=False)
    monkeypatch.setattr(_heat_engine, "LOST_HEAT", 1e-11)
    lost = (solver.heat(SOURCE) < 1e-11).mean()
    assert 0.1 < lost < 0.3
    with pytest.warns(HeatUnderflowWarning):
        d = solver.distance(SOURCE)
    assert np.abs(d - ref).max() < 0.6 * np.abs(at_2t - ref).max()
    assert rel_error(d, spot_exact) <= 0.011


def test_warns_when_the_heat_step_breaks_down(bunnyhead):
    # vertex 1231 of bunnyhead has a neighbour across a strongly negative cotan weight: at
    # t_coef=1 the heat step of the mesh's own Laplacian oscillates and the result is unusable;
    # t_coef=2 is fine, and so is the default intrinsic Delaunay Laplacian
    exact = exact_distance(bunnyhead, 1231)
    with pytest.warns(RuntimeWarning, match="larger t_coef"):
        assert rel_error(HeatGeodesics(bunnyhead, intrinsic_delaunay=False).distance(1231), exact) > 0.5
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert rel_error(HeatGeodesics(bunnyhead, t_coef=2.0, intrinsic_delaunay=False).distance(1231), exact) < 0.03
        assert rel_error(HeatGeodesics(bunnyhead).distance(1231), exact) < 0.03


def test_one_shot_function():
    mesh = he.shapes.icosphere(2)
    assert np.array_equal(geodesic_distance(mesh, [1, 2], t_coef=2.0),
                          HeatGeodesics(mesh, t_coef=2.0).distance([1, 2]))


def test_bad_input():
    mesh = he.shapes.icosphere(1)
    solver = HeatGeodesics(mesh)
    with pytest.raises(he.IndexOutOfRangeError, match="source vertex 42"):
        solver.distance(42)
    with pytest.raises(he.IndexOutOfRangeError, match="source vertex -1"):
        solver.distance([0, -1])
    with pytest.raises(ValueError, match="empty source set"):
        solver.distance([])
    with pytest.raises(ValueError, match="sum to 1"):
        solver.distance((0, (0.5, 0.5, 0.5)))
    with pytest.raises(ValueError, match="in \\[0, 1\\]"):
        solver.distance((0, (1.5, -0.5, 0.0)))
    with pytest.raises(he.IndexOutOfRangeError, match="source face 80"):
        solver.distance((80, (1.0, 0.0, 0.0)))
    with pytest.raises(ValueError, match="invalid source"):
        solver.distance([0, "a"])
    with pytest.raises(ValueError, match="non-empty sequence"):
        solver.distances([])
    # a polygon mesh runs on the polygon operators (tests/test_polygon.py); the intrinsic triangulation needs triangles
    with pytest.raises(he.NotATriangleMeshError, match="face 0 is not a triangle"):
        HeatGeodesics(he.shapes.grid(3, 3, quads=True), intrinsic_delaunay=True)
    with pytest.raises(ValueError, match="boundary must be"):
        HeatGeodesics(mesh, boundary="robin")
    with pytest.raises(ValueError, match="t_coef"):
        HeatGeodesics(mesh, t_coef=0.0)
    with pytest.raises(ValueError, match="backend"):
        HeatGeodesics(mesh, backend="magic")


# ---------------------------------------------------------------- intrinsic Delaunay (Step 6)
def test_intrinsic_delaunay_is_more_accurate_on_bunnyhead(bunnyhead, bunnyhead_exact):
    """Measured: 1.56% -> 1.29% from the test source; vertex 1231 (a breakdown of the extrinsic
    heat step next to negative cotan weights) 68% -> 1.2%."""
    extrinsic = rel_error(HeatGeodesics(bunnyhead, intrinsic_delaunay=False).distance(SOURCE), bunnyhead_exact)
    intrinsic = rel_error(HeatGeodesics(bunnyhead, intrinsic_delaunay=True).distance(SOURCE), bunnyhead_exact)
    assert intrinsic <= 0.0135 and intrinsic < extrinsic
    exact = exact_distance(bunnyhead, 1231)
    with pytest.warns(RuntimeWarning):
        assert rel_error(HeatGeodesics(bunnyhead, intrinsic_delaunay=False).distance(1231), exact) > 0.5
    assert rel_error(HeatGeodesics(bunnyhead, intrinsic_delaunay=True).distance(1231), exact) < 0.02


def test_intrinsic_delaunay_not_worse_on_spot(spot, spot_exact):
    extrinsic = rel_error(HeatGeodesics(spot, intrinsic_delaunay=False).distance(SOURCE), spot_exact)
    intrinsic = rel_error(HeatGeodesics(spot, intrinsic_delaunay=True).distance(SOURCE), spot_exact)
    assert intrinsic <= extrinsic + 1e-4


def sheared_grid(n, shear=2.0):
    """A flat convex parallelogram of obtuse (116-degree) triangles: distances are Euclidean."""
    grid = he.shapes.grid(n, n)
    V = np.array(grid.positions)
    V[:, 0] += shear * V[:, 1]
    return he.SurfaceMesh(V, grid.fv_indices())


def euclidean(mesh, s):
    P = np.asarray(mesh.positions)
    return np.linalg.norm(P - P[s], axis=1)


@pytest.mark.parametrize("shear", [2.0, 5.0])
def test_intrinsic_delaunay_cures_obtuse_meshes(shear):
    """Measured (5 random sources, neumann): 30.6% -> 0.39% at shear 2, 39.7% -> 0.12% at shear 5;
    potpourri3d's robust mode 0.39% and 0.17%, use_robust=False 30.6% and 39.7%."""
    mesh = sheared_grid(30, shear)
    s = 31 * 15 + 15                                       # the middle vertex
    exact = euclidean(mesh, s)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")                    # the extrinsic heat step breaks down here
        extrinsic = rel_error(HeatGeodesics(mesh, intrinsic_delaunay=False).distance(s), exact)
    intrinsic = rel_error(HeatGeodesics(mesh, intrinsic_delaunay=True).distance(s), exact)
    assert extrinsic > 0.1
    assert intrinsic < 0.01 and intrinsic < extrinsic / 10
    pp3d = require_package("potpourri3d")
    robust = rel_error(pp3d.MeshHeatMethodDistanceSolver(*arrays(mesh)).compute_distance(s), exact)
    assert intrinsic <= robust * 1.05


@pytest.mark.parametrize("make", [lambda: sheared_grid(30), lambda: he.shapes.disk(10), "spot", "bunnyhead"])
def test_intrinsic_delaunay_agrees_with_potpourri3d_robust(make, request):
    """Same method (tufted intrinsic Delaunay, t from its mean edge length, Neumann): measured
    1.3e-5 (disk) .. 2.2e-4 (sheared grid) of the maximum; the rest is potpourri3d's L + 1e-6 I."""
    pp3d = require_package("potpourri3d")
    mesh = request.getfixturevalue(make) if isinstance(make, str) else make()
    ours = HeatGeodesics(mesh, t_coef=1.0, boundary="neumann", intrinsic_delaunay=True,   # potpourri3d's settings
                         shift="source")
    theirs = pp3d.MeshHeatMethodDistanceSolver(*arrays(mesh))
    for s in (0, mesh.n_vertices // 2):
        d, ref = ours.distance(s), theirs.compute_distance(s)
        assert np.abs(d - ref).max() <= 1e-3 * ref.max()


@settings(max_examples=15, deadline=None)
@given(delaunay_disks(min_points=30, max_points=120))
def test_intrinsic_delaunay_not_worse_on_random_flat_disks(mesh):
    """Flat Delaunay disks (a convex boundary: distances are Euclidean): the interior is already
    Delaunay, the cover flips the obtuse boundary triangles; never worse beyond noise."""
    s = int(np.flatnonzero(~np.asarray(mesh.boundary_vertex_mask()))[0])
    exact = euclidean(mesh, s)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        extrinsic = rel_error(HeatGeodesics(mesh, intrinsic_delaunay=False).distance(s), exact)
        intrinsic = rel_error(HeatGeodesics(mesh, intrinsic_delaunay=True).distance(s), exact)
    assert intrinsic <= 1.1 * extrinsic + 2e-3


def test_intrinsic_solver_reuses_factorizations_and_keeps_x_on_its_triangles():
    mesh = he.shapes.icosphere(3)
    solver = HeatGeodesics(mesh, t_coef=1.0, intrinsic_delaunay=True, shift="source")
    d = solver.distance(0)
    first = dict(solver.factorizations)
    solver.distance(7)
    assert solver.factorizations == first and solver.intrinsic.n_flips == 0
    # an icosphere is already Delaunay: the intrinsic result equals the extrinsic one
    assert np.allclose(d, HeatGeodesics(mesh, t_coef=1.0, intrinsic_delaunay=False).distance(0), rtol=0.0, atol=1e-10)
    # X is shown on the mesh's faces, from the same heat: here it is the extrinsic field
    X = solver.normalized_gradient(0)
    assert np.allclose(X, HeatGeodesics(mesh, t_coef=1.0, intrinsic_delaunay=False).normalized_gradient(0),
                       rtol=0.0, atol=1e-10)


def test_solve_laplace_on_intrinsic_delaunay_obeys_the_maximum_principle(bunnyhead):
    from halfedge.solvers import solve_laplace
    g = lambda p: np.sin(7 * p[:, 0]) + p[:, 1]  # noqa: E731
    u = solve_laplace(bunnyhead, values=g, intrinsic_delaunay=True)
    boundary = np.asarray(bunnyhead.boundary_vertex_mask())
    gb = g(np.asarray(bunnyhead.positions)[boundary])
    assert u.min() >= gb.min() - 1e-12 and u.max() <= gb.max() + 1e-12


def test_negative_heat_is_reported_not_returned_silently():
    """On obtuse triangles the mesh's own Laplacian has positive off-diagonal entries and the heat of
    the backward Euler step goes negative (the direction field is then garbage): a warning says so.
    The intrinsic Delaunay Laplacian of the tufted cover has none, so u >= 0 there."""
    mesh = sheared_grid(20, 5.0)
    s = 21 * 10 + 10
    cotan = HeatGeodesics(mesh, t_coef=0.1, intrinsic_delaunay=False)
    assert cotan.heat(s).min() < -5e-3 * cotan.heat(s).max()
    with pytest.warns(RuntimeWarning) as caught:
        cotan.distance(s)
    assert any("heat u goes negative" in str(w.message) for w in caught)
    intrinsic = HeatGeodesics(mesh, t_coef=0.1)
    assert intrinsic.heat(s).min() >= 0
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        d = intrinsic.distance(s)
    assert rel_error(d, euclidean(mesh, s)) < 0.05       # (t_coef = 0.1 on a coarse mesh: 4.2%; cotan 39%)


@pytest.mark.parametrize("make", [lambda: sheared_grid(20), lambda: he.shapes.disk(6), "bunnyhead"])
def test_half_of_the_cover_gives_the_same_distances(make, request, monkeypatch):
    mesh = request.getfixturevalue(make) if isinstance(make, str) else make()
    sources = [0, mesh.n_vertices // 2]
    halved = HeatGeodesics(mesh).distances(sources)
    from halfedge.intrinsic import IntrinsicTriangulation
    monkeypatch.setattr(IntrinsicTriangulation, "mirror_multiplicity", lambda self: None)
    whole = HeatGeodesics(mesh).distances(sources)
    assert np.abs(halved - whole).max() <= 1e-12 * whole.max()


# ---------------------------------------------------------------- sources on edges (Step 9)
def test_edge_source_against_exact_distance_from_the_point(spot):
    """pygeodesic takes vertex sources only: the exact distance from the point (1 - t) p0 + t p1 of edge e
    is that from the vertex which split_edge(e, t) inserts there, restricted to the original vertices."""
    e, t = 1234, 0.3
    split = he.SurfaceMesh(np.asarray(spot.positions), spot.fv_indices())
    v = split.split_edge(e, t)
    exact = exact_distance(split, v)[:spot.n_vertices]
    d = HeatGeodesics(spot).distance((e, t))
    on_split = HeatGeodesics(split).distance(v)[:spot.n_vertices]
    # measured: 0.75% from the edge point, 0.59% from the inserted vertex (the method's own error)
    assert rel_error(d, exact) <= 0.009
    assert rel_error(d, exact) <= rel_error(on_split, exact) + 0.003
    ends = spot.ev_indices()[e]
    length = np.linalg.norm(np.subtract(*np.asarray(spot.positions)[ends]))
    # the shift makes the two ends right on average, weighted by (1 - t, t)
    assert abs((1 - t) * (d[ends[0]] - t * length) + t * (d[ends[1]] - (1 - t) * length)) < 1e-12


def test_edge_source_equals_its_vertex_and_face_point_forms():
    mesh = he.shapes.grid(20, 20)
    solver = HeatGeodesics(mesh)
    e = 300
    a, b = mesh.ev_indices()[e]
    assert np.abs(solver.distance((e, 0.0)) - solver.distance(int(a))).max() < 1e-12
    assert np.abs(solver.distance((e, 1.0)) - solver.distance(int(b))).max() < 1e-12
    # the same point as a face point of a face containing the edge: barycentric (1 - t) at a, t at b
    f = int(mesh.halfedge_face[2 * e] if mesh.halfedge_face[2 * e] >= 0 else mesh.halfedge_face[2 * e + 1])
    corners = list(mesh.fv_indices()[f])
    bary = np.zeros(3)
    bary[corners.index(a)], bary[corners.index(b)] = 0.75, 0.25
    d_edge = solver.distance((e, 0.25))
    assert np.abs(d_edge - solver.distance((f, bary))).max() < 1e-12
    D = solver.distances([(e, 0.25), int(a), [(e, 0.25), 5]])
    assert np.abs(D[0] - d_edge).max() < 1e-12
    assert np.abs(D[2] - solver.distance([(e, 0.25), 5])).max() < 1e-12
    P = np.asarray(mesh.positions)
    point = 0.75 * P[a] + 0.25 * P[b]
    assert rel_error(d_edge, np.linalg.norm(P - point, axis=1)) < 0.01


def test_edge_source_bad_input():
    mesh = he.shapes.icosphere(1)
    solver = HeatGeodesics(mesh)
    with pytest.raises(he.IndexOutOfRangeError, match="source edge 120 is out of range"):
        solver.distance((120, 0.5))
    with pytest.raises(he.IndexOutOfRangeError, match="source edge -1"):
        solver.distances([0, (-1, 0.5)])
    for t in (1.5, -0.1, float("nan")):
        with pytest.raises(ValueError, match="on edge 3 must be in \\[0, 1\\]"):
            solver.distance((3, t))
    # an integer second item is a vertex id, not a position on an edge
    assert np.array_equal(solver.distance((3, 5)), solver.distance([3, 5]))


def test_cli_takes_edge_and_face_sources(tmp_path):
    from halfedge.apps import cli
    out = tmp_path / "d.npz"
    args = ["geodesics", "--source", "e10:0.5", "f3:0.2,0.3,0.5", "7", "--no-screenshot", "-q", "--save", str(out)]
    assert cli.main(args) == 0
    mesh = he.shapes.torus(96, 48)
    d = np.load(out)["vertex/distance"]
    assert np.abs(d - HeatGeodesics(mesh).distance([(10, 0.5), (3, (0.2, 0.3, 0.5)), 7])).max() < 1e-12
    assert cli.main(["geodesics", "--source", "e999999:0.5", "--no-screenshot", "-q"]) == 1


# ---------------------------------------------------------------------------------------------
# which backend "auto" takes, and the shared analysis of the heat and Poisson systems
# ---------------------------------------------------------------------------------------------

def test_auto_is_pardiso_on_first_use_and_auto_backend_in_precompute(spot):
    if "pardiso" not in available_backends():
        pytest.skip("PARDISO not installed: 'auto' is auto_backend(n) either way")
    lazy = HeatGeodesics(spot)
    d = lazy.distance(0)
    assert {f.backend for f in lazy.factorizations.values()} == {"pardiso"}
    ready = HeatGeodesics(spot).precompute()
    assert {f.backend for f in ready.factorizations.values()} == {linear.auto_backend(spot.n_vertices)}
    np.testing.assert_allclose(ready.distance(0), d, rtol=0, atol=1e-9 * d.max())
    # precompute() after a first query keeps the factorizations it has
    made = dict(lazy.factorizations)
    lazy.precompute()
    assert all(lazy.factorizations[k] is v for k, v in made.items())


@pytest.mark.parametrize("make", [lambda: he.shapes.icosphere(3), lambda: he.shapes.torus(24, 12, quads=True),
                                  lambda: he.shapes.grid(20, 20)], ids=["icosphere", "quad torus", "grid"])
def test_auto_is_qdldl_on_first_use_of_a_small_mesh(make):
    """Up to FIRST_USE_QDLDL_MAX_N unknowns the first query factors with QDLDL (one shared ordering):
    the same distances as another backend, also on the queries after it (each system then owns its factor)."""
    if "qdldl" not in available_backends():
        missing("qdldl is not installed (the README's install brings it)")
    mesh = make()
    assert mesh.n_vertices <= heat.FIRST_USE_QDLDL_MAX_N
    lazy = HeatGeodesics(mesh)
    ref = HeatGeodesics(mesh, backend="scipy")
    for s in (0, 7, 0, mesh.n_vertices - 1):                 # alternating heat / Poisson solves, query after query
        d = lazy.distance(s)
        np.testing.assert_allclose(d, ref.distance(s), rtol=0, atol=1e-9 * d.max())
    assert {f.backend for f in lazy.factorizations.values()} == {"qdldl"}
    assert "poisson" in lazy.factorizations and len(lazy.factorizations) == (3 if lazy.boundary == "average" else 2)
    D = lazy.distances([3, 5, 11])                            # batches of one column (best_columns 1)
    for row, s in zip(D, (3, 5, 11)):
        assert np.abs(row - ref.distance(s)).max() <= 1e-9 * row.max()
    big = he.shapes.icosphere(4)                              # 2,562 vertices: PARDISO's shared analysis
    if "pardiso" in available_backends() and big.n_vertices > heat.FIRST_USE_QDLDL_MAX_N:
        solver = HeatGeodesics(big)
        solver.distance(0)
        assert {f.backend for f in solver.factorizations.values()} == {"pardiso"}


def test_heat_and_poisson_systems_share_one_pattern():
    """heat_system keeps the zeros of L (right angles of a grid) and decouple keeps the pattern."""
    from halfedge.solvers._heat_engine import decouple, heat_system
    for mesh in (he.shapes.grid(6, 5), he.shapes.quad_sphere(4), he.shapes.torus(8, 6, quads=True)):
        if mesh.is_triangle_mesh():
            L, M = ops.cotan_laplacian(mesh).tocsr(), ops.mass_matrix(mesh).tocsr()
        else:
            L, M = ops.polygon_laplacian(mesh).tocsr(), ops.polygon_mass_matrix(mesh).tocsr()
        H = heat_system(L, M, 0.3)
        np.testing.assert_allclose(H.toarray(), (M + 0.3 * L).toarray(), rtol=0, atol=1e-15)
        pins, boundary = np.zeros(L.shape[0], bool), np.zeros(L.shape[0], bool)
        pins[0] = True
        boundary[np.asarray(mesh.boundary_vertex_mask())] = True
        systems = [decouple(H, pins), decouple(H, boundary | pins), decouple(L, pins)]
        for A in systems[1:]:
            assert np.array_equal(A.indptr, systems[0].indptr) and np.array_equal(A.indices, systems[0].indices)
        assert np.array_equal(systems[0].indices, L.indices)       # the pattern of L itself
        D = systems[1].toarray()
        fixed = boundary | pins
        assert np.all(D[fixed][:, ~fixed] == 0) and np.all(D[~fixed][:, fixed] == 0)
        np.testing.assert_array_equal(D[~fixed][:, ~fixed], H.toarray()[~fixed][:, ~fixed])
        assert np.all(np.diag(D)[fixed] == np.diag(H.toarray())[~fixed].mean())
    assert (ops.cotan_laplacian(he.shapes.grid(6, 5)).tocsr().data == 0).any()   # the zeros are there to keep


# ------------------------------------------------------------------ shift="one_ring"
def _exact_flat(mesh, points):
    P = np.asarray(mesh.positions)
    return np.min([np.linalg.norm(P - q, axis=1) for q in points], axis=0)


@pytest.mark.parametrize("mesh_name", ["grid", "jittered", "boundary corner"])
def test_one_ring_fit_returns_an_exact_field_unchanged(mesh_name):
    """An identity the fit never uses: exact distances plus any constant, shifted, are the exact distances
    again (vertex, edge and face sources, mixed sets). On a flat mesh the cone distance of every ring vertex
    is the straight line, so this holds to rounding."""
    from halfedge.solvers._heat_engine import one_ring_fit, parse_sources, shift_to_sources  # the fit alone
    rng = np.random.default_rng(3)
    mesh = he.shapes.grid(8, 8)
    if mesh_name == "jittered":
        P = np.array(mesh.positions)
        inner = ~np.asarray(mesh.boundary_vertex_mask())
        P[inner, :2] += rng.uniform(-0.02, 0.02, (inner.sum(), 2))
        mesh = mesh.with_positions(P)
    P, fv, ev = np.asarray(mesh.positions), np.asarray(mesh.fv_indices()), np.asarray(mesh.ev_indices())
    corner = 0 if mesh_name == "boundary corner" else 40
    face = int(np.flatnonzero((fv == 40).any(1))[0])
    cases = {corner: [P[corner]], (50, 0.3): [0.7 * P[ev[50, 0]] + 0.3 * P[ev[50, 1]]],
             (face, (0.2, 0.3, 0.5)): [np.array([0.2, 0.3, 0.5]) @ P[fv[face]]]}
    cases[(corner, (face, (0.2, 0.3, 0.5)))] = cases[corner] + cases[(face, (0.2, 0.3, 0.5))]
    for src, points in cases.items():
        src = list(src) if isinstance(src, tuple) and isinstance(src[1], tuple) and len(src[1]) == 2 else src
        exact = _exact_flat(mesh, points)
        parsed = parse_sources(mesh, src)
        parsed.fit = one_ring_fit(mesh, src)
        for n_components, labels in ((1, np.zeros(mesh.n_vertices, int)), (2, np.zeros(mesh.n_vertices, int))):
            phi = (exact + rng.uniform(-5, 5))[:, None].copy()
            out = shift_to_sources(phi, [parsed], labels, n_components)[:, 0]
            np.testing.assert_allclose(out, exact, rtol=0.0, atol=1e-12)
    # the same in a batch of fields (the vectorized path)
    srcs = [40, (50, 0.3), [40, 41]]
    parsed = [parse_sources(mesh, s) for s in srcs]
    for p, s in zip(parsed, srcs):
        p.fit = one_ring_fit(mesh, s)
    exact = np.stack([_exact_flat(mesh, [P[40]]), _exact_flat(mesh, [0.7 * P[ev[50, 0]] + 0.3 * P[ev[50, 1]]]),
                      _exact_flat(mesh, [P[40], P[41]])], axis=1)
    out = shift_to_sources(exact + np.array([1.0, -2.0, 3.5]), parsed, np.zeros(mesh.n_vertices, int), 1)
    np.testing.assert_allclose(out, exact, rtol=0.0, atol=1e-12)


def test_one_ring_distance_is_continuous_in_the_source_point():
    """A face point moving onto a vertex gives that vertex's field (its own value, 0, aside), on the
    intrinsic and on the refined triangulation."""
    mesh = he.shapes.icosphere(2)
    f = int(np.flatnonzero(np.asarray(mesh.fv_indices())[:, 0] == 5)[0])
    for solver in (HeatGeodesics(mesh, shift="one_ring"), HeatGeodesics(mesh, shift="one_ring", refine=True,
                                                                      max_circumradius=0.3)):
        at_vertex = solver.distance(5)
        assert at_vertex[5] == 0.0
        for eps in (1e-3, 1e-6):
            near = solver.distance((f, (1 - eps, eps / 2, eps / 2)))
            others = np.arange(mesh.n_vertices) != 5
            assert np.abs(near - at_vertex)[others].max() < 20 * eps * at_vertex.max()
        # exactly at the vertex, as a face point and as an edge point: the vertex source itself
        np.testing.assert_allclose(solver.distance((f, (1.0, 0.0, 0.0))), at_vertex, rtol=0.0, atol=1e-12)


def test_one_ring_shift_is_more_accurate_where_the_rule_takes_it():
    """Measured against exact distances (Euclidean on flat meshes, whose straight segments stay inside):
    the ring fit removes the apex offset of the Poisson step, so it beats the source shift on flat
    sheets and random spheres at the rule's t_coef (battery: 0.27x against 0.76x on a random sphere)."""
    rng = np.random.default_rng(0)
    mesh = he.shapes.grid(30, 30)
    P = np.array(mesh.positions)
    inner = ~np.asarray(mesh.boundary_vertex_mask())
    P[inner, :2] += rng.uniform(-0.25, 0.25, (inner.sum(), 2)) / 30
    mesh = mesh.with_positions(P)
    sources = [int(v) for v in rng.choice(np.flatnonzero(inner), 5, replace=False)]
    errors = {}
    for shift in ("source", "one_ring"):
        solver = HeatGeodesics(mesh, shift=shift)
        errors[shift] = np.mean([rel_error(solver.distance(s), euclidean(mesh, s)) for s in sources])
    assert errors["one_ring"] < 0.8 * errors["source"], errors


def test_one_ring_fit_on_a_polygon_mesh():
    """The fit walks polygon fans too (corner angles between consecutive ring edges): on a flat quad grid
    exact distances plus a constant come back exact, and the solver runs with shift="one_ring"."""
    from halfedge.solvers._heat_engine import one_ring_fit, parse_sources, shift_to_sources  # the fit alone
    V = np.array([[i, j, 0.0] for j in range(6) for i in range(6)], float)
    quads = he.SurfaceMesh(V, [[j * 6 + i, j * 6 + i + 1, (j + 1) * 6 + i + 1, (j + 1) * 6 + i]
                               for j in range(5) for i in range(5)])
    ev = np.asarray(quads.ev_indices())
    edge_point = 0.7 * V[ev[20, 0]] + 0.3 * V[ev[20, 1]]
    for src, points in ((14, [V[14]]), ((20, 0.3), [edge_point]), ([14, (20, 0.3)], [V[14], edge_point])):
        exact = _exact_flat(quads, points)
        parsed = parse_sources(quads, src)
        parsed.fit = one_ring_fit(quads, src)
        out = shift_to_sources((exact + 2.0)[:, None].copy(), [parsed], np.zeros(36, int), 1)[:, 0]
        np.testing.assert_allclose(out, exact, rtol=0.0, atol=1e-12)
    d = HeatGeodesics(quads, shift="one_ring").distance(14)
    assert d[14] == 0.0 and rel_error(d, _exact_flat(quads, [V[14]])) < 0.07     # source shift: 0.058
