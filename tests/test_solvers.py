"""Tests of halfedge.solvers: Laplace (Q7), Poisson and heat diffusion (Q8) on meshes.

The linear-algebra backends themselves are tested in test_linear.py; here the
PDE solvers are checked against identities (linear functions are harmonic on
flat meshes, the maximum principle, conservation of heat) and against dense
solves, never against pasted arrays.
"""

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import assume, given, settings, strategies as st

import halfedge as he
from halfedge import operators as ops
from halfedge.solvers import (
    DirichletSolver,
    factorize,
    heat_diffusion,
    solve_dirichlet,
    solve_laplace,
    solve_poisson,
)
from halfedge.testing import convex_hull_spheres, delaunay_disks, meshes

FAST = settings(max_examples=15, deadline=None)


def two_spheres():
    """Two disjoint icospheres: a closed mesh with two connected components."""
    a = he.shapes.icosphere(1)
    V = np.vstack([a.positions, np.asarray(a.positions) + [3.0, 0, 0]])
    F = np.vstack([a.fv_indices(), a.fv_indices() + a.n_vertices])
    return he.SurfaceMesh(V, F)


def free_rows(mesh, fixed):
    mask = np.ones(mesh.n_vertices, bool)
    mask[fixed] = False
    return mask


# ---------------------------------------------------------------------------------------------
# the package re-exports the linear solvers
# ---------------------------------------------------------------------------------------------

def test_linear_solvers_are_reexported():
    from halfedge.solvers import linear
    assert factorize is linear.factorize
    assert DirichletSolver is linear.DirichletSolver
    assert solve_dirichlet is linear.solve_dirichlet


# ---------------------------------------------------------------------------------------------
# Laplace
# ---------------------------------------------------------------------------------------------

@FAST
@given(delaunay_disks(min_points=10, max_points=80, relabel=True), st.floats(-2, 2), st.floats(-2, 2),
       st.floats(-1, 1))
def test_laplace_reproduces_linear_boundary_data_on_flat_disks(mesh, a, b, c):
    g = lambda p: a * p[:, 0] + b * p[:, 1] + c  # noqa: E731
    u = solve_laplace(mesh, values=g)
    assert np.abs(u - g(np.asarray(mesh.positions))).max() < 1e-10


@FAST
@given(delaunay_disks(min_points=10, max_points=80), st.integers(0, 2**32 - 1))
def test_laplace_maximum_principle_with_positive_weights(mesh, seed):
    L = ops.cotan_laplacian(mesh)
    boundary = mesh.boundary_vertex_mask()
    off = sp.triu(L, 1).tocoo()
    interior_edge = ~(boundary[off.row] & boundary[off.col])
    assert (off.data[interior_edge] <= 1e-12).all()  # Delaunay: nonnegative weights where it matters
    g = np.random.default_rng(seed).uniform(-1, 1, int(boundary.sum()))
    u = solve_laplace(mesh, values=g)
    assert u.min() >= g.min() - 1e-12 and u.max() <= g.max() + 1e-12
    assert np.array_equal(u[boundary], g)


def test_laplace_bunnyhead_smooth_boundary_data(bunnyhead):
    boundary = np.flatnonzero(bunnyhead.boundary_vertex_mask())
    g0 = lambda p: np.sin(3 * p[:, 0]) + np.cos(2 * p[:, 1]) * p[:, 2]  # noqa: E731
    u = solve_laplace(bunnyhead, values=g0)
    L = ops.cotan_laplacian(bunnyhead)
    free = free_rows(bunnyhead, boundary)
    assert np.abs((L @ u)[free]).max() < 1e-10
    assert np.array_equal(u[boundary], g0(np.asarray(bunnyhead.positions)[boundary]))
    # smooth: the harmonic u has less Dirichlet energy than any other extension, e.g. g0 itself
    g_all = g0(np.asarray(bunnyhead.positions))
    assert u @ (L @ u) < g_all @ (L @ g_all)


def test_laplace_several_fields_and_explicit_fixed():
    mesh = he.shapes.grid(6, 5)
    fixed = np.flatnonzero(mesh.boundary_vertex_mask())
    P = np.asarray(mesh.positions)[fixed]
    vals = np.stack([P[:, 0], P[:, 1], np.ones(len(fixed))], 1)
    U = solve_laplace(mesh, fixed=fixed, values=vals)
    assert U.shape == (mesh.n_vertices, 3)
    assert np.allclose(U[:, 0], mesh.positions[:, 0], rtol=0.0, atol=1e-12)
    assert np.allclose(U[:, 2], 1.0, rtol=0.0, atol=1e-12)
    # a boolean mask is the same as the indices
    u = solve_laplace(mesh, fixed=mesh.boundary_vertex_mask(), values=P[:, 0] ** 2)
    assert np.allclose(u, solve_laplace(mesh, values=P[:, 0] ** 2), rtol=0.0, atol=1e-14)


def test_laplace_errors():
    sphere = he.shapes.icosphere(1)
    with pytest.raises(ValueError, match="no vertex is fixed"):
        solve_laplace(sphere, values=1.0)
    with pytest.raises(ValueError, match="Dirichlet values"):
        solve_laplace(he.shapes.grid(3, 3))
    with pytest.raises(ValueError, match="component 1 .* has no fixed vertex"):
        solve_laplace(two_spheres(), fixed=[0], values=[1.0])
    with pytest.raises(ValueError, match="shape"):
        solve_laplace(he.shapes.grid(3, 3), values=np.zeros(3))
    with pytest.raises(he.IndexOutOfRangeError):
        solve_laplace(sphere, fixed=[100], values=[0.0])
    # polygon meshes are solved with the polygon Laplacian (tests/test_polygon.py); the intrinsic one needs triangles
    with pytest.raises(he.NotATriangleMeshError, match="face 0 has 4 vertices"):
        solve_laplace(he.shapes.grid(3, 3, quads=True), values=0.0, intrinsic_delaunay=True)
    with_isolated = he.SurfaceMesh(np.vstack([he.shapes.grid(2, 2).positions, [[5.0, 5, 5]]]),
                                   he.shapes.grid(2, 2).fv_indices())
    with pytest.raises(ValueError, match="vertex 9 is isolated"):
        solve_laplace(with_isolated, values=0.0)


# ---------------------------------------------------------------------------------------------
# Poisson
# ---------------------------------------------------------------------------------------------

@FAST
@given(meshes(kind="boundary", min_points=12, max_points=60))
def test_poisson_dirichlet_residual_and_dense_agreement(mesh):
    P = np.asarray(mesh.positions)
    f = np.cos(3 * P[:, 0]) + P[:, 1]
    g = lambda p: p[:, 0] * p[:, 1]  # noqa: E731
    u = solve_poisson(mesh, f, values=g)
    L = ops.cotan_laplacian(mesh).toarray()
    M = ops.mass_matrix(mesh).toarray()
    fixed = np.flatnonzero(mesh.boundary_vertex_mask())
    free = free_rows(mesh, fixed)
    assume(free.any())
    scale = np.abs(M @ f).max() + np.abs(L).max() * np.abs(u).max()
    assert np.abs((L @ u - M @ f)[free]).max() < 1e-10 * scale
    assert np.array_equal(u[fixed], g(P[fixed]))
    # dense solve of the free block
    dense = u.copy()
    dense[free] = np.linalg.solve(L[np.ix_(free, free)], (M @ f)[free] - L[np.ix_(free, ~free)] @ u[~free])
    assert np.abs(u - dense).max() < 1e-9 * max(1.0, np.abs(u).max())


@FAST
@given(meshes(kind="closed", max_points=60))
def test_poisson_closed_mesh_zero_mean_rule(mesh):
    P = np.asarray(mesh.positions)
    f = np.sin(2 * P[:, 2]) + 0.3 + P[:, 0] ** 2      # incompatible on purpose: nonzero mean
    u = solve_poisson(mesh, f)
    L = ops.cotan_laplacian(mesh).toarray()
    m = ops.mass_matrix(mesh).diagonal()
    mean_f = (m @ f) / m.sum()
    # solves the compatible problem L u = M (f - mean f) on every row ...
    assert np.abs(L @ u - m * (f - mean_f)).max() < 1e-9 * np.abs(m * f).max() + 1e-12
    # ... and has zero M-weighted mean
    assert abs(m @ u) < 1e-10 * (m @ np.abs(u)) + 1e-14
    # dense agreement: the minimum-norm-in-M solution via the pseudo-inverse
    Mh = np.sqrt(m)
    A = L / Mh[:, None] / Mh[None, :]
    w = np.linalg.pinv(A, hermitian=True, rtol=1e-10) @ (Mh * (f - mean_f))
    dense = w / Mh
    dense -= (m @ dense) / m.sum()
    assert np.abs(u - dense).max() < 1e-8 * max(1.0, np.abs(u).max())


def test_poisson_compatible_data_unchanged_and_components():
    mesh = two_spheres()
    P = np.asarray(mesh.positions)
    m = ops.mass_matrix(mesh).diagonal()
    f = P[:, 2].copy()                                # odd in z on each sphere: mean 0 already
    u = solve_poisson(mesh, np.stack([f, f + 1.0], 1))
    assert u.shape == (mesh.n_vertices, 2)
    assert np.allclose(u[:, 0], u[:, 1], rtol=0.0, atol=1e-12)  # a constant shift of f is removed
    half = mesh.connected_components() == 0
    assert abs(m[half] @ u[half, 0]) < 1e-12 and abs(m[~half] @ u[~half, 0]) < 1e-12
    # on the unit sphere z is an eigenfunction: -Delta z = 2 z, so u ~ z / 2 (discretisation error)
    sphere = he.shapes.icosphere(4)
    z = np.asarray(sphere.positions)[:, 2]
    assert np.abs(solve_poisson(sphere, z) - z / 2).max() < 5e-3


def test_poisson_with_fixed_list_and_neumann_elsewhere():
    mesh = he.shapes.grid(8, 8)
    P = np.asarray(mesh.positions)
    u = solve_poisson(mesh, np.ones(mesh.n_vertices), fixed=[0], values=[0.0])
    L = ops.cotan_laplacian(mesh)
    M = ops.mass_matrix(mesh)
    r = L @ u - M @ np.ones(mesh.n_vertices)
    assert np.abs(r[1:]).max() < 1e-12 and u[0] == 0.0
    # fixed=[] -> natural boundary conditions everywhere: zero mean
    u2 = solve_poisson(mesh, P[:, 0], fixed=[])
    assert abs(M.diagonal() @ u2) < 1e-12


def test_poisson_errors():
    with pytest.raises(ValueError, match="f must have shape"):
        solve_poisson(he.shapes.icosphere(1), np.zeros(3))
    with pytest.raises(he.MeshError, match="lumped"):           # polygon meshes: only the lumped mass
        solve_poisson(he.shapes.grid(2, 2, quads=True), np.zeros(9), mass="voronoi")
    with pytest.raises(ValueError, match="mass"):
        solve_poisson(he.shapes.icosphere(1), np.zeros(42), mass="lumped")


# ---------------------------------------------------------------------------------------------
# heat diffusion
# ---------------------------------------------------------------------------------------------

@FAST
@given(convex_hull_spheres(min_points=8, max_points=80, min_angle=20), st.integers(1, 3),
       st.floats(1e-3, 1.0))
def test_heat_diffusion_conserves_heat_and_stays_positive(mesh, steps, t):
    m = ops.mass_matrix(mesh).diagonal()
    u0 = np.zeros(mesh.n_vertices)
    u0[0] = 1.0 / m[0]                                 # unit Dirac
    U = heat_diffusion(mesh, u0, t, steps=steps)
    assert abs(m @ U - 1.0) < 1e-12
    L = ops.cotan_laplacian(mesh)
    if (sp.triu(L, 1).data <= 0).all():                # positive weights: M + tL is an M-matrix
        assert (U > 0).all()


def test_heat_diffusion_steps_and_columns():
    mesh = he.shapes.icosphere(2)
    rng = np.random.default_rng(0)
    u0 = rng.uniform(0, 1, (mesh.n_vertices, 2))
    one = heat_diffusion(mesh, u0, 0.01)
    two = heat_diffusion(mesh, u0, 0.01, steps=2)
    assert np.allclose(heat_diffusion(mesh, one, 0.01), two, rtol=0.0, atol=1e-14)
    M = ops.mass_matrix(mesh)
    L = ops.cotan_laplacian(mesh)
    assert np.abs((M + 0.01 * L) @ one - M @ u0).max() < 1e-14
    # diffusion smooths: the Dirichlet energy decreases, the range shrinks
    assert (np.einsum("ij,ij->j", two, L @ two) < np.einsum("ij,ij->j", u0, L @ u0)).all()
    assert (two.max(0) - two.min(0) < u0.max(0) - u0.min(0)).all()


def test_heat_diffusion_isolated_vertex_and_errors():
    g = he.shapes.grid(3, 3)
    mesh = he.SurfaceMesh(np.vstack([g.positions, [[9.0, 9, 9]]]), g.fv_indices())
    u0 = np.ones(mesh.n_vertices)
    u0[-1] = 7.0
    U = heat_diffusion(mesh, u0, 0.1)
    assert U[-1] == 7.0 and np.allclose(U[:-1], 1.0, rtol=0.0, atol=1e-14)
    with pytest.raises(ValueError, match="t must be"):
        heat_diffusion(g, np.ones(16), -1.0)
    with pytest.raises(ValueError, match="steps"):
        heat_diffusion(g, np.ones(16), 0.1, steps=0)
    with pytest.raises(ValueError, match="u0 must have shape"):
        heat_diffusion(g, np.ones(3), 0.1)


# ---------------------------------------------------------------------------------------------
# the docstring examples
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("name", ["linear", "laplace", "heat", "heat_reference"])
def test_docstring_examples(name):
    import doctest
    import importlib
    module = importlib.import_module(f"halfedge.solvers.{name}")
    failed, tried = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert tried > 0 and failed == 0
