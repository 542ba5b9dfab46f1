"""Spectra of the Laplace-Beltrami operator: eigenpairs ``L phi = lambda M phi`` and the heat kernel signature.

``L`` is the weak cotan Laplacian (positive semi-definite) and ``M`` the
lumped mass matrix, so the eigenvalues are those of ``-Delta`` (the
analyst's Laplacian, negated): 0 (once per connected component, with the
constant eigenfunctions), then positive, ascending. On the unit sphere they
approach ``l (l + 1)`` with multiplicity ``2 l + 1``: 0, 2 (x3), 6 (x5),
12 (x7), ...

:func:`laplacian_eigenpairs` finds the smallest ``k`` by shift-invert
Lanczos (ARPACK's ``scipy.sparse.linalg.eigsh``) with the shifted matrix
``L - sigma M`` (``sigma < 0``: symmetric positive definite) factored once
by the solvers of :func:`halfedge.solvers.factorize` (PARDISO, CHOLMOD,
SuperLU), each Lanczos step being a solve; small meshes use a dense solver.
:func:`heat_kernel_signature` (Sun, Ovsjanikov and Guibas 2009) sums the
eigenpairs: ``HKS(x, t) = sum_i exp(-lambda_i t) phi_i(x)^2``.

>>> import numpy as np
>>> from halfedge import shapes
>>> from halfedge.solvers import laplacian_eigenpairs
>>> values, vectors = laplacian_eigenpairs(shapes.icosphere(3), 9)
>>> values.round(2).tolist()
[0.0, 2.0, 2.0, 2.0, 5.97, 5.97, 5.97, 5.97, 5.97]
"""

from __future__ import annotations

import contextlib
from collections import namedtuple

import numpy as np
import scipy.linalg
import scipy.sparse.linalg as sla

import halfedge.operators as ops

from . import linear
from ._common import check_mass_kind

__all__ = ["laplacian_eigenpairs", "heat_kernel_signature", "Eigenpairs", "EIGEN_METHODS", "DENSE_MAX_N"]

#: The result of :func:`laplacian_eigenpairs`: unpacks as ``values, vectors``.
Eigenpairs = namedtuple("Eigenpairs", "values vectors")

#: ``method=``: choose by size, dense (LAPACK), or shift-invert Lanczos (ARPACK) on a factorization.
EIGEN_METHODS = ("auto", "dense", "shift-invert")

#: ``method="auto"`` solves densely up to this many vertices, or when ``k`` is a third of them or
#: more (measured: at 642 vertices the dense path already takes 2-5 times as long as shift-invert).
DENSE_MAX_N = 200

#: The default shift is ``-SHIFT * 4 pi / area``: far below the first nonzero eigenvalue (about
#: ``8 pi / area`` for a sphere) so that the smallest eigenvalues converge first, yet large enough
#: that ``L - sigma M`` is comfortably positive definite.
SHIFT = 1e-3

#: The shift-invert path asks ARPACK for ``k + max(EXTRA_PAIRS, k // 2)`` pairs and returns the ``k``
#: smallest, so that a repeated eigenvalue at the end of the range is found in full.
EXTRA_PAIRS = 8


def _one_openblas_thread():
    """Limit OpenBLAS to one thread (with threadpoolctl, when installed) for ARPACK's small dense steps.

    Each Lanczos step's orthogonalization is a few small matrix-vector
    products: OpenBLAS's threads cost more than they give there, ten times
    more on a busy machine (docs/geometry.md); the dense path's LAPACK
    calls on matrices of a few hundred rows were measured faster on one
    thread too.
    """
    try:
        from threadpoolctl import ThreadpoolController
    except ImportError:                              # threadpoolctl comes with the fast extra
        return contextlib.nullcontext()
    return ThreadpoolController().select(internal_api="openblas").limit(limits=1)


def _check_k(k, n_used: int, n_vertices: int, caller: str) -> int:
    if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or k < 1:
        raise ValueError(f"{caller}: k must be a positive integer (the number of eigenpairs), got {k!r}")
    if k >= n_used:
        isolated = n_vertices - n_used
        which = (f"the {n_used} vertices in faces ({isolated} isolated vertices have no area and are left out)"
                 if isolated else f"its V = {n_used} vertices")
        raise ValueError(f"{caller}: k = {k} eigenpairs asked, but the problem has one unknown per vertex, "
                         f"{which}: k must be less than {n_used}")
    return int(k)


def _normalize_signs(vectors: np.ndarray) -> np.ndarray:
    """Flip each column so that its entry of largest magnitude (the first one on a tie) is positive."""
    rows = np.argmax(np.abs(vectors), axis=0)
    signs = np.sign(vectors[rows, np.arange(vectors.shape[1])])
    signs[signs == 0] = 1.0
    return vectors * signs


def laplacian_eigenpairs(mesh, k: int, mass: str = "voronoi", *, sigma=None, method: str = "auto",
                         backend: str = "auto", tol: float = 0.0, maxiter=None) -> Eigenpairs:
    """The ``k`` smallest eigenpairs of the generalized problem ``L phi = lambda M phi``.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh; several connected components are fine (each has its
        own zero eigenvalue), isolated vertices too (no area: they are left
        out, and every eigenvector is 0 there).
    k : int
        How many eigenpairs, ``1 <= k < V`` (``V`` not counting isolated
        vertices).
    mass : {"voronoi", "barycentric"}
        The mass matrix ``M`` (:func:`halfedge.operators.mass_matrix`).
    sigma : float, optional
        The shift, negative (``L - sigma M`` must be positive definite for
        the Cholesky backends). Default ``-1e-3 * 4 pi / area``.
    method : {"auto", "dense", "shift-invert"}
        ``"dense"``: LAPACK's ``eigh`` on the dense matrices (all at once,
        for small meshes); ``"shift-invert"``: ARPACK's Lanczos on
        ``(L - sigma M)^-1 M``, with ``L - sigma M`` factored once by
        ``backend`` (it is asked for ``k + max(8, k // 2)`` pairs, so that a
        repeated eigenvalue at the end of the range is not cut);
        ``"auto"``: dense up to :data:`DENSE_MAX_N` vertices or for
        ``k >= V / 3``, else shift-invert.
    backend : str
        The factorization of :func:`halfedge.solvers.factorize` (``"auto"``,
        ``"pardiso"``, ``"cholespy"``, ``"scipy"``; not ``"amg"``: its
        iterative solves are not accurate enough for Lanczos).
    tol, maxiter :
        Passed to ``scipy.sparse.linalg.eigsh`` (``tol=0``: machine precision).

    Returns
    -------
    Eigenpairs
        A named tuple ``(values, vectors)``: ``values`` (k,) ascending,
        ``>= 0`` (the first ``C`` are exactly 0 for a mesh of ``C``
        components); ``vectors`` (V, k), M-orthonormal
        (``vectors.T @ M @ vectors = I``), with ``L vectors = M vectors
        diag(values)``. The zero eigenvectors are the components'
        indicator functions divided by the square roots of their areas
        (constants); each vector's entry of largest magnitude is positive.
        Within a repeated eigenvalue (the sphere's ``l (l + 1)``) the
        vectors are some orthonormal basis of its eigenspace.

    Raises
    ------
    ValueError
        ``k < 1`` or ``k >= V``; ``sigma >= 0``; unknown options.
    NotATriangleMeshError, DegenerateGeometryError
    scipy.sparse.linalg.ArpackNoConvergence
        Lanczos did not converge within ``maxiter``.

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> from halfedge.solvers import laplacian_eigenpairs
    >>> mesh = shapes.icosphere(4)                     # the unit sphere: l (l + 1) with multiplicity 2 l + 1
    >>> values, vectors = laplacian_eigenpairs(mesh, 4, method="shift-invert")
    >>> values.round(3).tolist()
    [0.0, 2.0, 2.0, 2.0]
    >>> bool(np.allclose(vectors[:, 0], 1 / np.sqrt(4 * np.pi), rtol=1e-2, atol=0))   # 1 / sqrt(area)
    True
    """
    caller = "laplacian_eigenpairs"
    mesh.require_triangles(caller)
    check_mass_kind(mass)
    if method not in EIGEN_METHODS:
        raise ValueError(f"{caller}: method must be one of {EIGEN_METHODS}, got {method!r}")
    used = np.flatnonzero(mesh.vertex_halfedge >= 0)
    n = used.size
    k = _check_k(k, n, mesh.n_vertices, caller)
    L = ops.cotan_laplacian(mesh)
    M = ops.mass_matrix(mesh, mass)
    if n < mesh.n_vertices:
        L, M = L[used][:, used], M[used][:, used]
    m = np.asarray(M.diagonal())
    if method == "dense" or (method == "auto" and (n <= DENSE_MAX_N or 3 * k >= n)):
        with _one_openblas_thread():
            values, vectors = scipy.linalg.eigh(L.toarray(), np.diag(m), subset_by_index=[0, k - 1])
    else:
        if backend == "amg":
            raise ValueError(f"{caller}: backend 'amg' is iterative and too inexact for shift-invert Lanczos; "
                             "use a direct backend (auto, pardiso, cholespy, scipy)")
        if sigma is None:
            sigma = -SHIFT * 4 * np.pi / m.sum()
        sigma = float(sigma)
        if not (np.isfinite(sigma) and sigma < 0):
            raise ValueError(f"{caller}: sigma must be negative (L - sigma M is factored by Cholesky), got {sigma!r}")
        factorization = linear.factorize((L - sigma * M).tocsr(), backend, check_symmetric=False)
        inverse = sla.LinearOperator((n, n), matvec=factorization.solve, matmat=factorization.solve,
                                     dtype=np.float64)
        start = np.random.default_rng(0).uniform(0.5, 1.5, n)          # reproducible runs
        # a few more pairs than asked: Lanczos can miss copies of a repeated eigenvalue that the
        # range would cut (measured: a sphere and a torus, k = 12, lost two of a fivefold 5.97)
        wanted = min(n - 1, k + max(EXTRA_PAIRS, k // 2))
        with _one_openblas_thread():
            values, vectors = sla.eigsh(L, wanted, M, sigma=sigma, which="LM", OPinv=inverse, v0=start,
                                        tol=tol, maxiter=maxiter)
        order = np.argsort(values)[:k]
        values, vectors = values[order], vectors[:, order]
    # the kernel exactly: one constant per component, 1 / sqrt(area) on it
    labels = mesh.connected_components()[used]
    _, labels = np.unique(labels, return_inverse=True)
    components = int(labels.max()) + 1
    zero = min(components, k)
    areas = np.bincount(labels, weights=m, minlength=components)
    for c in range(zero):                                          # components in order of their first vertex
        vectors[:, c] = np.where(labels == c, 1.0 / np.sqrt(areas[c]), 0.0)
    values[:zero] = 0.0
    values = np.maximum(values, 0.0)
    vectors = _normalize_signs(vectors)
    if n < mesh.n_vertices:
        full = np.zeros((mesh.n_vertices, k))
        full[used] = vectors
        vectors = full
    return Eigenpairs(values, vectors)


def heat_kernel_signature(mesh, times=None, k: int = 100, mass: str = "voronoi", *, eigenpairs=None,
                          backend: str = "auto") -> np.ndarray:
    """The heat kernel signature (Sun, Ovsjanikov and Guibas 2009) at every vertex.

    ``HKS(x, t) = k_t(x, x) = sum_i exp(-lambda_i t) phi_i(x)^2`` over the
    eigenpairs of :func:`laplacian_eigenpairs`: how much of a unit of heat
    put at ``x`` is still there after time ``t``, per unit area. Small
    ``t`` sees the local curvature (``1 / (4 pi t) + K / (12 pi) + ...``),
    large ``t`` the whole shape (it tends to ``1 / area``).

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    times : array_like of float, optional
        The times ``t > 0``. Default: 16 times log-spaced between
        ``4 ln 10 / lambda_k`` and ``4 ln 10 / lambda_1`` (the paper's
        choice: the range the truncated sum resolves).
    k : int
        Eigenpairs in the sum (at most ``V - 1``; fewer are used on small
        meshes). The truncation error at time ``t`` is about
        ``exp(-lambda_k t)``.
    mass : {"voronoi", "barycentric"}
        The mass matrix.
    eigenpairs : (values, vectors), optional
        Reuse eigenpairs already computed (``k`` and ``mass`` are then ignored).
    backend : str
        For :func:`laplacian_eigenpairs`.

    Returns
    -------
    (V, T) float64 array
        ``HKS[x, j]`` at time ``times[j]``; positive, decreasing in ``t``.
        0 at isolated vertices.

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> from halfedge.solvers import heat_kernel_signature
    >>> from halfedge.solvers import surface_area
    >>> sphere = shapes.icosphere(3)
    >>> hks = heat_kernel_signature(sphere, [0.1, 10.0], k=50)
    >>> bool(np.allclose(hks[:, 1], 1 / surface_area(sphere), rtol=1e-6, atol=0))   # large t: 1 / area
    True
    """
    caller = "heat_kernel_signature"
    if eigenpairs is None:
        n_used = int((mesh.vertex_halfedge >= 0).sum())
        values, vectors = laplacian_eigenpairs(mesh, max(1, min(int(k), n_used - 1)), mass, backend=backend)
    else:
        values, vectors = (np.asarray(a, dtype=np.float64) for a in eigenpairs)
        if values.ndim != 1 or vectors.shape != (mesh.n_vertices, values.size):
            raise ValueError(f"{caller}: eigenpairs must be (values (k,), vectors (V, k)) with V = "
                             f"{mesh.n_vertices}, got shapes {values.shape} and {vectors.shape}")
    if times is None:
        positive = values[values > 1e-12 * max(values.max(), 1e-300)]
        if positive.size < 1:
            raise ValueError(f"{caller}: no nonzero eigenvalue to choose default times from; pass times=")
        times = np.geomspace(4 * np.log(10) / positive.max(), 4 * np.log(10) / positive.min(), 16)
    times = np.atleast_1d(np.asarray(times, dtype=np.float64))
    if times.ndim != 1 or not (np.isfinite(times).all() and (times > 0).all()):
        raise ValueError(f"{caller}: times must be positive finite numbers, got {times!r}")
    return (vectors ** 2) @ np.exp(-np.outer(values, times))
