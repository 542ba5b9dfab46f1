"""halfedge.solvers spectra: the sphere's l (l + 1), scipy's eigsh, components, the heat kernel signature.

* unit sphere (icosphere(5)): 0 once, then the first nonzero eigenvalue
  within 1% of 2 with multiplicity exactly 3, then 6 (x5) and 12 (x7); the
  discretization error of the l = 2 eigenvalue measured at three
  resolutions falls by about 4 per level (second order);
* equal to ``scipy.sparse.linalg.eigsh`` with scipy's own shift-invert
  (SuperLU inside) on spot: values to 1e-9, eigenvectors up to sign; every
  factorization backend, and the dense path, give the same pairs;
* ``L phi = lambda M phi`` residuals, M-orthonormality, the exact kernel (one
  constant per component, isolated vertices left out);
* the heat kernel signature equals ``[expm(-t M^-1 L) M^-1]_xx`` computed by
  scipy.linalg.expm, tends to 1 / area, and takes reused eigenpairs;
* ``k >= V``, ``k < 1``, a positive shift, the amg backend: clear errors.
"""

from __future__ import annotations

import doctest

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse.linalg as sla

import halfedge as he
from halfedge import operators as ops
from halfedge import shapes, solvers
from halfedge.solvers import spectra


def relative_values(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


# ================================================================ the unit sphere
@pytest.fixture(scope="module")
def sphere5():
    mesh = shapes.icosphere(5)
    return mesh, solvers.laplacian_eigenpairs(mesh, 16)


def test_unit_sphere_first_nonzero_eigenvalue_is_2_with_multiplicity_3(sphere5):
    mesh, (values, vectors) = sphere5
    assert mesh.n_vertices == 10242
    assert values[0] == 0.0
    np.testing.assert_allclose(values[1:4], 2.0, rtol=0.01, atol=0)        # the bound
    assert np.abs(values[1:4] - 2.0).max() < 1e-4                          # measured 4e-9
    assert values[4] > 5.9                                                  # so exactly three
    np.testing.assert_allclose(values[4:9], 6.0, rtol=0.01, atol=0)        # l = 2: five
    np.testing.assert_allclose(values[9:16], 12.0, rtol=0.01, atol=0)      # l = 3: seven
    # the l = 1 eigenfunctions are the coordinates: x, y, z lie in their span
    P = vectors[:, 1:4]
    M = ops.mass_matrix(mesh, "voronoi")
    for c in range(3):
        x = mesh.positions[:, c]
        residual = x - P @ (P.T @ (M @ x))
        assert np.sqrt(residual @ (M @ residual) / (x @ (M @ x))) < 1e-2


def test_discretization_error_is_second_order():
    errors = []
    for level in (3, 4, 5):
        values, _ = solvers.laplacian_eigenpairs(shapes.icosphere(level), 9, method="shift-invert")
        errors.append(np.abs(values[4:9] - 6.0).max())
    # measured 3.4e-2, 8.5e-3, 2.1e-3: a quarter per level (h halves)
    assert errors[0] > errors[1] > errors[2]
    assert 3.0 < errors[0] / errors[1] < 5.0 and 3.0 < errors[1] / errors[2] < 5.0


# ================================================================ against scipy, the backends, dense
def test_equal_to_scipy_eigsh_with_its_own_shift_invert(spot):
    k = 12
    values, vectors = solvers.laplacian_eigenpairs(spot, k, method="shift-invert")
    L, M = ops.cotan_laplacian(spot), ops.mass_matrix(spot, "voronoi")
    theirs, their_vectors = sla.eigsh(L.tocsc(), k, M.tocsc(), sigma=-1e-3, which="LM")
    order = np.argsort(theirs)
    theirs, their_vectors = theirs[order], their_vectors[:, order]
    np.testing.assert_allclose(values, np.maximum(theirs, 0), rtol=0, atol=1e-9 * theirs.max())
    # simple eigenvalues (spot has no symmetry): the same vectors up to sign
    overlap = np.abs(np.einsum("ij,ij->j", vectors, M @ their_vectors))
    np.testing.assert_allclose(overlap, 1.0, rtol=0, atol=1e-7)


def jittered_disk():
    """shapes.disk(11) with its vertices moved at random: no symmetry, so every eigenvalue is simple."""
    disk = shapes.disk(11)
    x = np.array(disk.positions)
    x += np.random.default_rng(1).normal(scale=0.02, size=x.shape)
    return disk.with_positions(x)


@pytest.mark.parametrize("which", ["bunnyhead", "disk"])
def test_every_backend_and_the_dense_path_agree(which, bunnyhead):
    mesh = bunnyhead if which == "bunnyhead" else jittered_disk()          # 1,550 and 397 vertices
    k = 8
    reference, ref_vectors = solvers.laplacian_eigenpairs(mesh, k, method="shift-invert", backend="scipy")
    M = ops.mass_matrix(mesh, "voronoi")
    backends = [b for b in solvers.available_backends() if b not in ("amg", "scipy")]   # pardiso, cholespy
    for backend in backends + (["dense"] if which == "disk" else []):
        if backend == "dense":
            values, vectors = solvers.laplacian_eigenpairs(mesh, k, method="dense")
        else:
            values, vectors = solvers.laplacian_eigenpairs(mesh, k, method="shift-invert", backend=backend)
        np.testing.assert_allclose(values, reference, rtol=1e-9, atol=1e-12, err_msg=backend)
        np.testing.assert_allclose(np.abs(np.einsum("ij,ij->j", vectors, M @ ref_vectors)), 1.0, rtol=0,
                                   atol=1e-7, err_msg=backend)
        # the sign rule makes them equal, not just parallel
        np.testing.assert_allclose(vectors, ref_vectors, rtol=0, atol=1e-6, err_msg=backend)


@pytest.mark.parametrize("mass", ["voronoi", "barycentric"])
def test_residuals_orthonormality_and_the_sign_rule(spot, mass):
    values, vectors = solvers.laplacian_eigenpairs(spot, 10, mass)
    L, M = ops.cotan_laplacian(spot), ops.mass_matrix(spot, mass)
    residual = L @ vectors - (M @ vectors) * values
    assert np.abs(residual).max() < 1e-9 * np.abs(L @ vectors).max()
    np.testing.assert_allclose(vectors.T @ (M @ vectors), np.eye(10), rtol=0, atol=1e-9)
    assert np.all(np.diff(values) >= 0)
    rows = np.argmax(np.abs(vectors), axis=0)
    assert np.all(vectors[rows, np.arange(10)] > 0)


# ================================================================ several components, isolated vertices
def test_several_components_and_an_isolated_vertex():
    sphere, torus = shapes.icosphere(3), shapes.torus(24, 12)
    V = np.vstack([sphere.positions, torus.positions + 4.0, [[9.0, 9.0, 9.0]]])
    F = np.vstack([sphere.fv_indices(), torus.fv_indices() + sphere.n_vertices])
    mesh = he.SurfaceMesh(V, F)
    k = 12
    values, vectors = solvers.laplacian_eigenpairs(mesh, k, method="shift-invert")
    assert values[0] == 0.0 and values[1] == 0.0 and values[2] > 0.1     # one zero per surface
    on_sphere = np.arange(mesh.n_vertices) < sphere.n_vertices
    areas = [smoothing_area(sphere), smoothing_area(torus)]
    np.testing.assert_allclose(vectors[on_sphere, 0], 1 / np.sqrt(areas[0]), rtol=1e-12, atol=0)
    assert np.all(vectors[~on_sphere, 0] == 0)
    assert np.all(vectors[-1] == 0)                                         # the isolated vertex
    # the spectrum is the union of the two surfaces' spectra
    alone = np.sort(np.concatenate([solvers.laplacian_eigenpairs(sphere, k).values,
                                    solvers.laplacian_eigenpairs(torus, k).values]))[:k]
    np.testing.assert_allclose(values, alone, rtol=1e-9, atol=1e-12)
    dense = solvers.laplacian_eigenpairs(mesh, k, method="dense").values
    np.testing.assert_allclose(dense, alone, rtol=1e-9, atol=1e-12)


def smoothing_area(mesh):
    return float(ops.mass_matrix(mesh, "voronoi").sum())


# ================================================================ heat kernel signature
def test_heat_kernel_signature_against_the_matrix_exponential():
    mesh = shapes.icosphere(2)                                              # 162 vertices
    n = mesh.n_vertices
    L = ops.cotan_laplacian(mesh).toarray()
    m = ops.mass_matrix(mesh, "voronoi").diagonal()
    values, vectors = solvers.laplacian_eigenpairs(mesh, n - 1)
    times = np.array([0.4, 1.0, 3.0])
    assert np.exp(-values.max() * times.min()) < 1e-10                      # the missing pair is negligible
    hks = solvers.heat_kernel_signature(mesh, times, eigenpairs=(values, vectors))
    for j, t in enumerate(times):
        kernel = scipy.linalg.expm(-t * L / m[:, None]) / m[None, :]          # expm(-t M^-1 L) M^-1
        np.testing.assert_allclose(hks[:, j], np.diag(kernel), rtol=1e-8, atol=0)
    assert np.all(np.diff(hks, axis=1) < 0)                                 # decreasing in t


def test_heat_kernel_signature_defaults_and_limits(spot):
    hks = solvers.heat_kernel_signature(spot, k=30)
    assert hks.shape == (spot.n_vertices, 16) and np.all(hks > 0)
    late = solvers.heat_kernel_signature(spot, [1e4], k=10)
    np.testing.assert_allclose(late[:, 0], 1 / smoothing_area(spot), rtol=1e-9, atol=0)
    pairs = solvers.laplacian_eigenpairs(spot, 30)
    np.testing.assert_allclose(solvers.heat_kernel_signature(spot, eigenpairs=pairs), hks, rtol=1e-12, atol=0)
    with pytest.raises(ValueError, match="times must be positive"):
        solvers.heat_kernel_signature(spot, [0.0, 1.0], eigenpairs=pairs)
    with pytest.raises(ValueError, match="eigenpairs must be"):
        solvers.heat_kernel_signature(spot, [1.0], eigenpairs=(pairs.values, pairs.vectors[:10]))


# ================================================================ errors, docs
def test_bad_input_raises_clear_errors():
    mesh = shapes.icosphere(1)                                              # 42 vertices
    with pytest.raises(ValueError, match="k = 42 eigenpairs asked.*V = 42 vertices.*less than 42"):
        solvers.laplacian_eigenpairs(mesh, 42)
    with pytest.raises(ValueError, match="k = 100"):
        solvers.laplacian_eigenpairs(mesh, 100, method="shift-invert")
    isolated = he.SurfaceMesh(np.vstack([mesh.positions, [[3.0, 3.0, 3.0]]]), mesh.fv_indices())
    with pytest.raises(ValueError, match="the 42 vertices in faces .1 isolated"):
        solvers.laplacian_eigenpairs(isolated, 42)
    for k in (0, -3, 2.5, True):
        with pytest.raises(ValueError, match="positive integer"):
            solvers.laplacian_eigenpairs(mesh, k)
    with pytest.raises(ValueError, match="sigma must be negative"):
        solvers.laplacian_eigenpairs(mesh, 4, sigma=0.5, method="shift-invert")
    with pytest.raises(ValueError, match="amg"):
        solvers.laplacian_eigenpairs(mesh, 4, method="shift-invert", backend="amg")
    with pytest.raises(ValueError, match="method"):
        solvers.laplacian_eigenpairs(mesh, 4, method="lobpcg")
    with pytest.raises(he.NotATriangleMeshError):
        solvers.laplacian_eigenpairs(shapes.cube(), 3)


def test_docstring_examples():
    result = doctest.testmod(spectra, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0 and result.attempted > 5
