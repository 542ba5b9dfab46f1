"""Tests of halfedge.solvers.linear: every installed backend, Dirichlet elimination, errors."""

import subprocess
import sys

import numpy as np
import pytest
import scipy.sparse as sp

from conftest import missing, require_package
from halfedge.solvers import linear
from halfedge.solvers.linear import (
    DirichletSolver,
    Factorization,
    available_backends,
    factorize,
    nested_dissection_ordering,
    solve_dirichlet,
)

_IMPORT = {"cholespy": "cholespy", "pardiso": "pypardiso", "qdldl": "qdldl", "amg": "pyamg"}


def _need(backend):
    """Skip (fail under CI) unless ``backend`` works here: the README's install brings every backend."""
    if backend != "scipy":
        require_package(_IMPORT[backend], "all")
    if backend not in available_backends():
        missing(f"linear solver backend {backend} is importable but not usable here")


ALL = list(linear.BACKENDS)


# ---------------------------------------------------------------------------------------------
# test matrices
# ---------------------------------------------------------------------------------------------

def random_spd(n, density=0.01, seed=0):
    rng = np.random.default_rng(seed)
    B = sp.random(n, n, density=density, random_state=rng, format="csr")
    S = B + B.T
    # strictly diagonally dominant with positive diagonal -> SPD
    d = np.asarray(abs(S).sum(axis=1)).ravel() + rng.uniform(0.5, 1.5, n)
    return (S + sp.diags(d)).tocsr()


def grid_mesh(nx=24, ny=20):
    """A flat triangulated rectangle with jittered interior vertices: (V, F)."""
    rng = np.random.default_rng(3)
    x, y = np.meshgrid(np.linspace(0, 1, nx), np.linspace(0, 0.8, ny))
    V = np.stack([x.ravel(), y.ravel(), np.zeros(x.size)], 1)
    interior = (x.ravel() > 0) & (x.ravel() < 1) & (y.ravel() > 0) & (y.ravel() < 0.8)
    V[interior, :2] += rng.uniform(-0.2, 0.2, (interior.sum(), 2)) / nx
    idx = np.arange(nx * ny).reshape(ny, nx)
    a, b, c, d = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel()
    F = np.concatenate([np.stack([a, b, d], 1), np.stack([a, d, c], 1)])
    return V, F


def cotan_laplacian(V, F):
    """Positive semi-definite cotan Laplacian and lumped mass."""
    n = len(V)
    I, J, W = [], [], []
    P = V[F]
    area2 = np.linalg.norm(np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]), axis=1)
    for k in range(3):
        i, j, o = F[:, (k + 1) % 3], F[:, (k + 2) % 3], F[:, k]
        cot = np.einsum("ij,ij->i", V[i] - V[o], V[j] - V[o]) / area2
        I += [i, j]
        J += [j, i]
        W += [-0.5 * cot, -0.5 * cot]
    off = sp.coo_matrix((np.concatenate(W), (np.concatenate(I), np.concatenate(J))), shape=(n, n)).tocsr()
    L = (off - sp.diags(np.asarray(off.sum(axis=1)).ravel())).tocsr()
    mass = np.bincount(F.ravel(), np.repeat(area2 / 6, 3), minlength=n)
    return L, sp.diags(mass).tocsr()


@pytest.fixture(scope="module")
def spd():
    return random_spd(300)


@pytest.fixture(scope="module")
def lap():
    V, F = grid_mesh()
    L, M = cotan_laplacian(V, F)
    return V, F, L, M


def relres(A, x, b):
    return np.linalg.norm(A @ x - b) / np.linalg.norm(b)


# ---------------------------------------------------------------------------------------------
# factorize
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("backend", ALL)
def test_random_spd_vector_and_matrix_rhs(backend, spd):
    _need(backend)
    n = spd.shape[0]
    rng = np.random.default_rng(1)
    fac = factorize(spd, backend=backend)
    assert isinstance(fac, Factorization)
    assert fac.backend == backend and fac.n == n and fac.shape == (n, n)
    assert fac.factor_seconds >= 0
    b = rng.standard_normal(n)
    x = fac.solve(b)
    assert x.shape == (n,) and x.dtype == np.float64
    assert relres(spd, x, b) < 1e-10
    B = rng.standard_normal((n, 5))
    X = fac.solve(B)
    assert X.shape == (n, 5)
    assert relres(spd, X, B) < 1e-10
    X1 = fac.solve(B[:, :1])
    assert X1.shape == (n, 1)
    assert relres(spd, X1, B[:, :1]) < 1e-10
    # callable alias, list input, integer input
    assert np.allclose(fac(list(b)), x, rtol=1e-12, atol=1e-14)
    bi = np.arange(n) % 7
    assert relres(spd, fac.solve(bi), bi) < 1e-10


@pytest.mark.parametrize("backend", ALL)
def test_laplacian_heat_matrix(backend, lap):
    _need(backend)
    V, F, L, M = lap
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    t = np.mean(np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1)) ** 2
    A = (M + t * L).tocsc()
    b = np.zeros(A.shape[0])
    b[7] = 1.0
    x = factorize(A, backend).solve(b)
    assert relres(A, x, b) < 1e-10
    B = np.random.default_rng(2).standard_normal((A.shape[0], 3))
    X = factorize(A, backend).solve(B)
    assert X.shape == B.shape and relres(A, X, B) < 1e-10


def test_backends_agree(spd, lap):
    V, F, L, M = lap
    A2 = (M + 1e-3 * L).tocsr()
    for A in (spd, A2):
        rng = np.random.default_rng(5)
        B = rng.standard_normal((A.shape[0], 3))
        ref = factorize(A, "scipy").solve(B)
        for name in available_backends():
            X = factorize(A, name).solve(B)
            assert np.linalg.norm(X - ref) <= 1e-8 * np.linalg.norm(ref), name


def test_auto_reports_backend(spd):
    fac = factorize(spd)
    assert fac.backend in available_backends()
    assert fac.backend != "amg"
    assert fac.backend == linear.auto_backend(spd.shape[0])
    large = next(b for b in linear.AUTO_ORDER if b in available_backends())
    assert linear.auto_backend() == linear.auto_backend(linear.AUTO_SMALL_N) == large
    small = "cholespy" if "cholespy" in available_backends() else large
    assert linear.auto_backend(linear.AUTO_SMALL_N - 1) == small
    assert fac.backend in repr(fac)
    assert "scipy" in available_backends()


def test_input_not_modified(spd):
    for name in available_backends():
        for fmt in ("csr", "csc", "coo"):
            A = spd.asformat(fmt).copy()
            snap = A.copy()
            b = np.ones(A.shape[0])
            b0 = b.copy()
            fac = factorize(A, name)
            fac.solve(b)
            assert (abs(A - snap)).nnz == 0 and A.format == fmt, (name, fmt)
            if fmt != "coo":
                assert np.array_equal(A.indices, snap.indices) and np.array_equal(A.indptr, snap.indptr)
            np.testing.assert_array_equal(b, b0)


def test_dense_and_sparse_array_inputs(spd):
    dense = spd.toarray()
    b = np.ones(spd.shape[0])
    x = factorize(dense, "scipy").solve(b)
    assert relres(spd, x, b) < 1e-10
    x2 = factorize(sp.csr_array(spd), "scipy").solve(b)
    np.testing.assert_allclose(x2, x, rtol=1e-12, atol=0.0)


def test_complex_rhs(spd):
    rng = np.random.default_rng(9)
    b = rng.standard_normal(spd.shape[0]) + 1j * rng.standard_normal(spd.shape[0])
    x = factorize(spd, "scipy").solve(b)
    assert np.iscomplexobj(x)
    assert np.linalg.norm(spd @ x - b) / np.linalg.norm(b) < 1e-10


def test_tiny_and_empty_systems():
    fac = factorize(sp.csr_matrix(np.array([[4.0]])), "scipy")
    np.testing.assert_allclose(fac.solve(np.array([2.0])), [0.5], rtol=1e-15, atol=0.0)
    fac0 = factorize(sp.csr_matrix((0, 0)), "scipy")
    assert fac0.solve(np.zeros(0)).shape == (0,)
    assert fac0.solve(np.zeros((0, 3))).shape == (0, 3)


def test_disconnected_matrix_all_backends():
    A = sp.block_diag([random_spd(40, 0.1, 1), random_spd(1, 1.0, 2), random_spd(60, 0.1, 3)]).tocsr()
    b = np.random.default_rng(0).standard_normal(A.shape[0])
    for name in available_backends():
        assert relres(A, factorize(A, name).solve(b), b) < 1e-10, name


def test_amg_reports_iterations(spd):
    _need("amg")
    fac = factorize(spd, "amg", rtol=1e-12)
    fac.solve(np.random.default_rng(0).standard_normal((spd.shape[0], 2)))
    assert len(fac.iterations) == 2 and all(i > 0 for i in fac.iterations)
    assert np.all(fac.solve(np.zeros(spd.shape[0])) == 0)


# ---------------------------------------------------------------------------------------------
# nested dissection
# ---------------------------------------------------------------------------------------------

def test_nested_dissection_is_a_permutation_and_reduces_fill(lap):
    import scipy.sparse.linalg as sla

    V, F, L, M = lap
    A = (M + 1e-3 * L).tocsc()
    n = A.shape[0]
    p = nested_dissection_ordering(A)
    assert p.shape == (n,) and np.array_equal(np.sort(p), np.arange(n))
    opts = dict(diag_pivot_thresh=0.0, options={"SymmetricMode": True})
    nd = sla.splu(A[p][:, p].tocsc(), permc_spec="NATURAL", **opts)
    # a random ordering fills in far more
    q = np.random.default_rng(0).permutation(n)
    rnd = sla.splu(A[q][:, q].tocsc(), permc_spec="NATURAL", **opts)
    assert nd.L.nnz < 0.5 * rnd.L.nnz
    # disconnected graphs and isolated vertices
    B = sp.block_diag([A, sp.identity(3), A]).tocsr()
    pb = nested_dissection_ordering(B, leaf_size=4)
    assert np.array_equal(np.sort(pb), np.arange(B.shape[0]))


# ---------------------------------------------------------------------------------------------
# Dirichlet
# ---------------------------------------------------------------------------------------------

def boundary_vertices(F):
    """Vertex ids on edges that belong to one face only."""
    E = np.sort(np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]]), axis=1)
    u, c = np.unique(E, axis=0, return_counts=True)
    return np.unique(u[c == 1])


@pytest.mark.parametrize("backend", ALL)
def test_dirichlet_laplace_reproduces_linear_function(backend, lap):
    """Cotan Laplace with linear boundary data is exact for linear functions on flat meshes."""
    _need(backend)
    V, F, L, M = lap
    n = len(V)
    bnd = boundary_vertices(F)
    u_true = 2.0 * V[:, 0] - 3.0 * V[:, 1] + 0.5
    x = solve_dirichlet(L, np.zeros(n), bnd, u_true[bnd], backend=backend)
    assert x.shape == (n,)
    np.testing.assert_array_equal(x[bnd], u_true[bnd])
    np.testing.assert_allclose(x, u_true, rtol=0.0, atol=1e-9)
    free = np.setdiff1d(np.arange(n), bnd)
    r = (L @ x)[free]          # free rows of L x = 0 hold
    assert np.abs(r).max() <= 1e-9 * abs(L).max()


@pytest.mark.parametrize("backend", ALL)
def test_dirichlet_solver_reuse_and_shapes(backend, lap):
    _need(backend)
    V, F, L, M = lap
    n = len(V)
    rng = np.random.default_rng(4)
    fixed = np.array([0, 17, 150, n - 1])
    ds = DirichletSolver(L, fixed, backend=backend)
    assert ds.backend == backend and ds.n == n
    assert ds.fixed.tolist() == fixed.tolist()
    assert ds.free.size == n - fixed.size
    free = ds.free
    for _ in range(2):
        b = rng.standard_normal(n)
        vals = rng.standard_normal(fixed.size)
        x = ds.solve(b, vals)
        assert x.shape == (n,)
        np.testing.assert_array_equal(x[fixed], vals)
        r = (L @ x - b)[free]
        assert np.linalg.norm(r) <= 1e-10 * np.linalg.norm(b[free])
    B = rng.standard_normal((n, 3))
    Vk = rng.standard_normal((fixed.size, 3))
    X = ds.solve(B, Vk)
    assert X.shape == (n, 3)
    np.testing.assert_array_equal(X[fixed], Vk)
    assert np.linalg.norm((L @ X - B)[free]) <= 1e-10 * np.linalg.norm(B[free])
    # 1-D b with 2-D values, 2-D b with 1-D values, scalar values, b=None
    X2 = ds.solve(B[:, 0], Vk)
    assert X2.shape == (n, 3)
    np.testing.assert_allclose(X2[:, 0], X[:, 0], rtol=1e-9, atol=1e-9)
    X3 = ds.solve(B, Vk[:, 0])
    assert X3.shape == (n, 3) and np.all(X3[fixed] == Vk[:, :1])
    x0 = ds.solve(None, 1.0)
    np.testing.assert_allclose(x0, 1.0, rtol=0.0, atol=1e-9)  # harmonic with constant data is constant
    assert ds(B[:, 0]).shape == (n,)


def test_dirichlet_mask_equals_indices_and_order_of_values(lap):
    V, F, L, M = lap
    n = len(V)
    A = (M + 1e-2 * L).tocsr()
    rng = np.random.default_rng(8)
    idx = np.array([90, 3, 41])
    mask = np.zeros(n, bool)
    mask[idx] = True
    vals = np.array([1.0, 2.0, 3.0])
    b = rng.standard_normal(n)
    x1 = solve_dirichlet(A, b, idx, vals, backend="scipy")
    order = np.argsort(idx)
    x2 = solve_dirichlet(A, b, mask, vals[order], backend="scipy")
    np.testing.assert_allclose(x1, x2, rtol=1e-12, atol=1e-14)
    assert x1[90] == 1.0 and x1[3] == 2.0 and x1[41] == 3.0


def test_dirichlet_heat_method_pin_one_vertex(lap):
    """L with one pinned vertex is SPD on a connected mesh (Poisson step of the heat method)."""
    V, F, L, M = lap
    n = len(V)
    rhs = np.random.default_rng(0).standard_normal(n)
    rhs -= rhs.mean()
    for name in available_backends():
        ds = DirichletSolver(L, [0], backend=name)
        x = ds.solve(rhs)
        assert x[0] == 0.0
        assert np.linalg.norm((L @ x - rhs)[1:]) <= 1e-10 * np.linalg.norm(rhs), name


def test_dirichlet_all_or_nothing_fixed(spd):
    n = spd.shape[0]
    vals = np.arange(n, dtype=float)
    np.testing.assert_array_equal(solve_dirichlet(spd, np.ones(n), np.ones(n, bool), vals), vals)
    b = np.ones(n)
    x = solve_dirichlet(spd, b, [], [], backend="scipy")
    assert relres(spd, x, b) < 1e-10


def test_dirichlet_does_not_modify_inputs(lap):
    V, F, L, M = lap
    L0 = L.copy()
    fixed = np.array([5, 6])
    b = np.ones(len(V))
    vals = np.array([1.0, 2.0])
    solve_dirichlet(L, b, fixed, vals)
    assert (abs(L - L0)).nnz == 0
    assert np.all(b == 1) and vals.tolist() == [1.0, 2.0] and fixed.tolist() == [5, 6]


# ---------------------------------------------------------------------------------------------
# errors
# ---------------------------------------------------------------------------------------------

def test_unknown_backend_lists_available(spd):
    with pytest.raises(ValueError, match="unknown linear solver backend 'nope'") as ei:
        factorize(spd, backend="nope")
    assert "scipy" in str(ei.value) and "installed" in str(ei.value)
    with pytest.raises(ValueError):
        factorize(spd, backend=3)


UNINSTALLED = """
import sys
sys.modules["pyamg"] = None                   # as if pyamg were not installed
import scipy.sparse as sp
from halfedge.solvers import available_backends, factorize
assert "amg" not in available_backends()
try:
    factorize(sp.identity(3, format="csr"), backend="amg")
except ValueError as exc:
    print(exc)
"""


def test_uninstalled_backend():
    out = subprocess.run([sys.executable, "-c", UNINSTALLED], capture_output=True, text=True, check=True,
                         timeout=120).stdout
    assert "'amg' is not installed (pip install pyamg)" in out and "installed backends: scipy" in out


def test_cholmod_is_gone(spd):
    """scikit-sparse has no wheels and nothing installs it: the backend was removed."""
    assert "cholmod" not in linear.BACKENDS and "cholmod" not in linear.AUTO_ORDER
    with pytest.raises(ValueError, match="unknown linear solver backend 'cholmod'"):
        factorize(spd, backend="cholmod")


def test_bad_matrices():
    with pytest.raises(ValueError, match="square"):
        factorize(sp.random(4, 5, density=0.5, format="csr"))
    with pytest.raises(ValueError, match="2-D"):
        factorize(np.ones(4))
    A = random_spd(20).tolil()
    A[3, 4] = np.nan
    A[4, 3] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        factorize(A.tocsr())
    A = random_spd(20).tolil()
    A[2, 2] = np.inf
    with pytest.raises(ValueError, match="non-finite.*row 2"):
        factorize(A.tocsr())
    B = random_spd(20).tolil()
    B[0, 5] = 1.0
    B[5, 0] = 0.0
    with pytest.raises(ValueError, match="not symmetric"):
        factorize(B.tocsr())
    with pytest.raises(ValueError, match="complex"):
        factorize(random_spd(20) * (1 + 1j))


@pytest.mark.parametrize("backend", [b for b in ALL if b != "amg"])
def test_not_positive_definite(backend, lap):
    _need(backend)
    V, F, L, M = lap
    with pytest.raises(np.linalg.LinAlgError):
        factorize(-(M + L), backend)          # negative diagonal
    # singular: cotan Laplacian without Dirichlet data (constants in the kernel)
    with pytest.raises(np.linalg.LinAlgError):
        factorize(L, backend)
    # indefinite with positive diagonal
    with pytest.raises(np.linalg.LinAlgError):
        factorize((L - 50 * M / M.diagonal().mean() * L.diagonal().mean()).tocsr(), backend)


def test_bad_rhs(spd):
    fac = factorize(spd, "scipy")
    n = spd.shape[0]
    with pytest.raises(ValueError, match="shape"):
        fac.solve(np.ones(n + 1))
    with pytest.raises(ValueError, match="shape"):
        fac.solve(np.ones((n, 2, 2)))
    with pytest.raises(ValueError, match="non-finite"):
        fac.solve(np.full(n, np.nan))
    with pytest.raises(ValueError, match="numeric"):
        fac.solve(np.array(["a"] * n))


def test_bad_fixed(spd):
    n = spd.shape[0]
    with pytest.raises(ValueError, match="more than once"):
        DirichletSolver(spd, [1, 2, 1])
    with pytest.raises(ValueError, match="out of range"):
        DirichletSolver(spd, [0, n])
    with pytest.raises(ValueError, match="out of range"):
        DirichletSolver(spd, [-1])
    with pytest.raises(ValueError, match="mask"):
        DirichletSolver(spd, np.zeros(n - 1, bool))
    with pytest.raises(ValueError, match="integers"):
        DirichletSolver(spd, [0.5])
    with pytest.raises(ValueError, match="1-D"):
        DirichletSolver(spd, [[0, 1]])
    ds = DirichletSolver(spd, [0, 1])
    with pytest.raises(ValueError, match="values"):
        ds.solve(np.ones(n), [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="columns"):
        ds.solve(np.ones((n, 2)), np.ones((2, 3)))
    with pytest.raises(ValueError, match="non-finite"):
        ds.solve(np.ones(n), [np.nan, 0.0])
    with pytest.raises(ValueError, match="shape"):
        ds.solve(np.ones(n - 2), [0.0, 0.0])


def test_scipy_backend_nested_dissection_path(spd, lap, monkeypatch):
    """Large systems use nested dissection + NATURAL: force that path on small ones."""
    monkeypatch.setattr(linear, "SCIPY_MMD_MAX_N", 0)
    orderings = []
    ordering = linear.nested_dissection_ordering
    monkeypatch.setattr(linear, "nested_dissection_ordering", lambda A: orderings.append(A.shape) or ordering(A))
    V, F, L, M = lap
    for A in (spd, (M + 1e-3 * L).tocsr()):
        fac = factorize(A, "scipy")
        assert orderings[-1] == A.shape
        B = np.random.default_rng(0).standard_normal((A.shape[0], 2))
        assert relres(A, fac.solve(B), B) < 1e-10
        assert relres(A, fac.solve(B[:, 0]), B[:, 0]) < 1e-10
    with pytest.raises(np.linalg.LinAlgError):
        factorize((L - 50 * M / M.diagonal().mean() * L.diagonal().mean()).tocsr(), "scipy")
    ds = DirichletSolver(L, [0], backend="scipy")
    rhs = np.random.default_rng(1).standard_normal(len(V))
    x = ds.solve(rhs)
    assert np.linalg.norm((L @ x - rhs)[1:]) <= 1e-10 * np.linalg.norm(rhs)


# ---------------------------------------------------------------------------------------------
# the batch interface: solve_into, rhs_order, best_columns
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("backend", ALL)
def test_solve_into_equals_solve_and_writes_into_x(backend, spd):
    _need(backend)
    fac = factorize(spd, backend)
    assert fac.rhs_order in ("C", "F") and isinstance(fac.best_columns, int) and fac.best_columns >= 1
    n = spd.shape[0]
    B = np.asarray(np.random.default_rng(3).standard_normal((n, 4)), order=fac.rhs_order)
    B0 = B.copy(order="K")
    X = np.full((n, 4), np.nan, order=fac.rhs_order)
    assert fac.solve_into(B, X) is X
    np.testing.assert_allclose(X, fac.solve(B), rtol=1e-12, atol=1e-14)
    assert np.array_equal(B, B0)                                   # b is not modified
    assert relres(spd, X, B) < 1e-10
    x = fac.solve_into(B[:, 0].copy())                             # (n,): a new array
    np.testing.assert_allclose(x, X[:, 0], rtol=1e-12, atol=1e-14)
    col = np.empty((n, 1))                                         # (n, 1) is in both orders
    np.testing.assert_allclose(fac.solve_into(B[:, :1].copy(order="K"), col)[:, 0], X[:, 0], rtol=1e-12,
                               atol=1e-14)


def test_solve_into_refuses_what_it_would_have_to_copy(spd):
    for name in available_backends():
        fac = factorize(spd, name)
        n = spd.shape[0]
        other = "C" if fac.rhs_order == "F" else "F"
        good = np.ones((n, 3), order=fac.rhs_order)
        with pytest.raises(ValueError, match=f"memory order '{fac.rhs_order}'"):
            fac.solve_into(np.ones((n, 3), order=other))
        with pytest.raises(ValueError, match="x must be contiguous"):
            fac.solve_into(good, np.empty((n, 3), order=other))
        with pytest.raises(ValueError, match="x has shape"):
            fac.solve_into(good, np.empty((n, 2), order=fac.rhs_order))
        with pytest.raises(ValueError, match="float64 array of shape"):
            fac.solve_into(good.astype(np.float32))
        with pytest.raises(ValueError, match="float64 array of shape"):
            fac.solve_into(np.ones(n + 1))
        with pytest.raises(ValueError, match="got a list"):
            fac.solve_into([1.0] * n)


def test_rhs_order_and_best_columns_per_backend(spd):
    expected = {"scipy": ("F", 32), "cholespy": ("C", 20), "pardiso": ("F", 32), "qdldl": ("F", 1), "amg": ("F", 32)}
    for name in available_backends():
        fac = factorize(spd, name)
        assert (fac.rhs_order, fac.best_columns) == expected[name], name


# ---------------------------------------------------------------------------------------------
# factorize_shared: one PARDISO analysis for several matrices
# ---------------------------------------------------------------------------------------------

@pytest.mark.parametrize("backend", ["scipy", "cholespy", "pardiso", "qdldl"])
def test_factorize_shared_equals_separate_factorizations(backend, lap):
    _need(backend)
    _, _, L, M = lap
    pinned = (L + sp.diags(np.r_[1.0, np.zeros(L.shape[0] - 1)])).tocsr()   # L with vertex 0 tied down
    # the same pattern (M + tL, L + M) and a different one (pinned L has its zero-sum rows, not M's)
    mats = [(M + 1e-3 * L).tocsr(), (L + M).tocsr(), pinned, random_spd(L.shape[0], seed=4)]
    shared = linear.factorize_shared(mats, backend)
    assert [f.backend for f in shared] == [backend] * 4
    rng = np.random.default_rng(1)
    b = rng.standard_normal((L.shape[0], 3))
    for A, fac in zip(mats, shared):
        x = fac.solve(b)
        np.testing.assert_allclose(x, factorize(A, backend).solve(b), rtol=1e-9, atol=1e-12)
        assert relres(A, x, b) < 1e-10
        assert fac.factor_seconds > 0
    same = linear.factorize_shared(mats[:2], backend)        # one pattern: shared as it is
    for A, fac in zip(mats[:2], same):
        assert relres(A, fac.solve(b), b) < 1e-10


def test_factorize_shared_outlives_its_siblings(lap):
    _need("pardiso")
    _, _, L, M = lap
    A, B = (M + 1e-3 * L).tocsr(), (L + M).tocsr()
    first, second = linear.factorize_shared([A, B], "pardiso")
    b = np.ones(L.shape[0])
    del first                                          # the handle is released only with the last one
    assert relres(B, second.solve(b), b) < 1e-12


def test_factorize_shared_bad_input(lap, spd):
    _need("pardiso")
    _, _, L, M = lap
    with pytest.raises(ValueError, match="no matrices"):
        linear.factorize_shared([])
    with pytest.raises(ValueError, match="differ in size"):
        linear.factorize_shared([spd, (L + M).tocsr()])
    with pytest.raises(ValueError, match="amg"):
        linear.factorize_shared([spd], "amg")
    with pytest.raises(ValueError, match=r"matrices\[1\] is not symmetric"):
        linear.factorize_shared([spd, sp.triu(spd).tocsr() + sp.eye(spd.shape[0])])
    indefinite = (M - 10.0 * sp.eye(M.shape[0])).tocsr()
    with pytest.raises(np.linalg.LinAlgError, match=r"matrices\[1\]"):
        linear.factorize_shared([(L + M).tocsr(), indefinite], "pardiso")
    with pytest.raises(np.linalg.LinAlgError, match=r"matrices\[0\].*kernel|singular"):
        linear.factorize_shared([L, (L + M).tocsr()], "pardiso")
    negative = (L + M).tocsr()
    negative = negative - 2 * sp.diags(negative.diagonal() * (np.arange(M.shape[0]) == 5))
    with pytest.raises(np.linalg.LinAlgError, match=r"matrices\[1\].*\[5, 5\]"):
        linear.factorize_shared([(L + M).tocsr(), negative.tocsr()], "pardiso")


@pytest.mark.parametrize("backend", ["scipy", "cholespy", "pardiso", "qdldl"])
def test_factorize_shared_without_the_kernel_check(backend, lap, monkeypatch):
    _need(backend)
    _, _, L, M = lap
    pinned = (L + sp.diags(np.r_[1.0, np.zeros(L.shape[0] - 1)])).tocsr()
    mats = [(M + 1e-3 * L).tocsr(), pinned]
    b = np.random.default_rng(3).standard_normal(L.shape[0])
    checked = linear.factorize_shared(mats, backend)
    calls = []
    monkeypatch.setattr(linear, "_check_constant_kernel", lambda *a: calls.append(a))
    unchecked = linear.factorize_shared(mats, backend, check_kernel=False)
    assert calls == []                                        # the connected-components pass is skipped
    for A, one, other in zip(mats, checked, unchecked):
        np.testing.assert_allclose(other.solve(b), one.solve(b), rtol=1e-12, atol=1e-14)
    linear.factorize_shared(mats, backend)
    assert len(calls) == 2                                    # ... and run by default


def test_qdldl_shared_solver_refactors_in_place_then_gives_each_its_own(lap, monkeypatch):
    """One ordering for the set: the second matrix is factored in place on first use, then alternation splits."""
    _need("qdldl")
    import qdldl
    calls = {"orderings": 0, "updates": 0}

    class Counted:                                            # qdldl.Solver, counting its orderings and updates
        def __init__(self, *args, **kwargs):
            calls["orderings"] += 1
            self.solver = original(*args, **kwargs)

        def update(self, *args, **kwargs):
            calls["updates"] += 1
            return self.solver.update(*args, **kwargs)

        def solve(self, b):
            return self.solver.solve(b)

        def factors(self):
            return self.solver.factors()
    original = qdldl.Solver
    monkeypatch.setattr(qdldl, "Solver", Counted)
    _, _, L, M = lap
    pinned = (L + sp.diags(np.r_[1.0, np.zeros(L.shape[0] - 1)])).tocsr()
    mats = [(M + 1e-3 * L).tocsr(), pinned]
    b = np.random.default_rng(5).standard_normal(L.shape[0])
    first, second = linear.factorize_shared(mats, "qdldl")
    assert calls == {"orderings": 1, "updates": 0}
    assert second.factor_seconds == 0.0                       # not factored yet: on its first solve
    for A, fac in zip(mats, (first, second)):
        assert relres(A, fac.solve(b), b) < 1e-12
    assert calls == {"orderings": 1, "updates": 1}            # the second, factored in place
    assert second.factor_seconds > 0
    for rounds in range(3):                                   # heat, Poisson, heat, Poisson, ...
        for A, fac in zip(mats, (first, second)):
            assert relres(A, fac.solve(b), b) < 1e-12
    # the first matrix, back after the alternation, took a solver of its own once: no re-factoring per solve
    assert calls == {"orderings": 2, "updates": 1}
    np.testing.assert_allclose(first.solve(b), factorize(mats[0], "scipy").solve(b), rtol=1e-10, atol=1e-13)


def test_qdldl_detects_indefinite_matrices(lap):
    """QDLDL factors indefinite matrices silently: the pivots are read back (unless told not to)."""
    _need("qdldl")
    _, _, L, M = lap
    indefinite = (L - 0.5 * M).tocsr()                         # constants: 1^T A 1 = -area / 2 < 0
    assert indefinite.diagonal().min() > 0                    # passes the diagonal check
    assert np.linalg.eigvalsh(indefinite.toarray()).min() < 0
    with pytest.raises(np.linalg.LinAlgError, match="qdldl.*not positive definite.*pivot"):
        factorize(indefinite, "qdldl")
    first, second = linear.factorize_shared([(L + M).tocsr(), indefinite], "qdldl")
    with pytest.raises(np.linalg.LinAlgError, match="qdldl.*not positive definite"):
        second.solve(np.ones(L.shape[0]))                     # the second is factored (and checked) here
    b = np.ones(L.shape[0])
    assert relres((L + M).tocsr(), first.solve(b), b) < 1e-12  # its sibling still solves
    _, unchecked = linear.factorize_shared([(L + M).tocsr(), indefinite], "qdldl", check_definite=False)
    x = unchecked.solve(b)                                    # an LDL^T of an indefinite matrix: not refused
    assert relres(indefinite, x, b) < 1e-8


def test_backend_available():
    assert linear.backend_available("scipy")
    assert linear.backend_available("pardiso") == ("pardiso" in available_backends())
    with pytest.raises(ValueError, match="unknown backend 'mumps'"):
        linear.backend_available("mumps")


def test_pypardiso_is_pointed_at_the_wheels_mkl(monkeypatch):
    from halfedge.solvers._mkl import point_pypardiso_at_mkl
    monkeypatch.setenv("PYPARDISO_MKL_RT", "/kept/as/it/is")
    point_pypardiso_at_mkl()
    assert linear.os.environ["PYPARDISO_MKL_RT"] == "/kept/as/it/is"
    monkeypatch.delenv("PYPARDISO_MKL_RT")
    point_pypardiso_at_mkl()
    path = linear.os.environ.get("PYPARDISO_MKL_RT")
    if "pardiso" in available_backends():
        # the mkl wheel's library, found in <prefix>/lib without pypardiso's walk of sys.prefix
        assert path is not None and path.startswith((sys.prefix, sys.base_prefix)) and "mkl_rt" in path
