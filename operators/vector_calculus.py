"""Gradient, divergence, curl and rotation of piecewise-linear functions and per-face vector fields.

These are the discrete operators of the CGDI practical (questions 2-5), on a
triangle mesh with faces counter-clockwise around the outward normal. For a
face ``t = (i, j, k)`` (in the face's vertex order), ``e_jk = x_k - x_j`` is
the edge opposite ``i``, oriented counter-clockwise; ``n_t`` is the unit
normal and ``a_t`` the area.

=====================  ======================================================  ==========
operator               formula                                                 shape
=====================  ======================================================  ==========
:func:`gradient`       ``grad f = sum_i f_i grad phi_i``,                      (F, 3)
                       ``grad phi_i = (n_t x e_jk) / (2 a_t)``
:func:`divergence`     ``div(U)_i = - sum_{t ∋ i} u_t . (n_t x e_jk)``         (V,)
:func:`curl`           ``curl(U)_i = sum_{t ∋ i} u_t . e_jk``                  (V,)
:func:`rotate`         ``Rot u_t = n_t x u_t`` (90 degrees anticlockwise)      (F, 3)
=====================  ======================================================  ==========

and the matrices :func:`gradient_matrix` (3F, V), :func:`divergence_matrix`
(V, 3F), :func:`curl_matrix` (V, 3F). A per-face vector field ``U`` is an
(F, 3) array; its flat index ``3 t + c`` (``U.reshape(-1)``) is component
``c`` of face ``t``, which is also the row / column numbering of the matrices.
Several functions at once: ``f`` of shape (V, k) gives gradients (F, 3, k),
and ``U`` of shape (F, 3, k) gives (V, k) divergences and curls.

Identities (exact up to rounding; docs/conventions.md derives them):
``div(U) = curl(Rot U)``; ``curl(U) = -div(Rot U)``;
``-div(grad f) = 2 L f`` with ``L`` the cotan Laplacian; ``curl(grad f)_i = 0``
at an interior vertex and ``f[r_last] - f[r_first]`` at a boundary vertex
whose counter-clockwise neighbours are ``r_first ... r_last``.

Every function takes ``method="vectorized"`` (default: numpy on the
halfedge arrays) or ``method="circulation"`` (a Python loop that walks the
circulators and accumulates the practical's terms one by one: the
specification) and returns the same values.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from . import circulation
from ._checks import (
    cached_matrix,
    check_degenerate,
    check_method,
    csr_from_coo,
    face_vector_field,
    vertex_function,
)
from .geometry import blocks, face_geometry, raw_face_geometry

__all__ = [
    "gradient",
    "gradient_matrix",
    "divergence",
    "divergence_matrix",
    "curl",
    "curl_matrix",
    "rotate",
]


def _shape_result(values: np.ndarray, squeeze: bool) -> np.ndarray:
    return values[..., 0] if squeeze else values


# ================================================================ gradient
def gradient(mesh, f, method: str = "vectorized", degenerate: str = "raise") -> np.ndarray:
    """Per-face gradient of the piecewise-linear interpolant of vertex values (practical Q3).

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    f : (V,) or (V, k) array_like of float
        One value per vertex, or ``k`` functions at once (one per column).
    method : {"vectorized", "circulation"}
        ``"vectorized"`` computes ``(gradient_matrix(mesh) @ f)``;
        ``"circulation"`` loops over the faces.
    degenerate : {"raise", "clamp"}
        What to do with degenerate faces (see :mod:`halfedge.operators.geometry`).

    Returns
    -------
    (F, 3) float64 array, or (F, 3, k) for ``f`` of shape (V, k)
        ``grad f_t = f_i grad phi_i + f_j grad phi_j + f_k grad phi_k`` with
        ``grad phi_i = (n_t x e_jk) / (2 a_t)``, ``e_jk = x_k - x_j``: constant on
        each face and tangent to it (orthogonal to ``n_t``). For a linear
        function ``f = a . x`` it is ``a`` projected onto the face's plane.

    Raises
    ------
    MeshError
        ``f`` has the wrong shape (the message gives the expected one).
    NotATriangleMeshError, DegenerateGeometryError

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import gradient
    >>> mesh = shapes.grid(2, 2)
    >>> x = mesh.positions[:, 0]
    >>> gradient(mesh, 3 * x, method="circulation")[0].round(12).tolist()
    [3.0, 0.0, 0.0]

    The circulation path is, for each face ``t = (i, j, k)``::

        n, two_area = unit normal and 2 a_t of t
        for (a, b, c) in ((i, j, k), (j, k, i), (k, i, j)):
            grad_phi_a = cross(n, x[c] - x[b]) / two_area
            grad[t] += f[a] * grad_phi_a
    """
    check_method(method, "gradient")
    mesh.require_triangles("gradient")
    values, squeeze = vertex_function(mesh, f, "gradient")
    if method == "circulation":
        check_degenerate(degenerate, "gradient")
        face_geometry(mesh, degenerate, "gradient")           # the degeneracy check, once
        grad = _per_column(values, lambda f: circulation.gradient(mesh, f, degenerate))
    else:
        G = gradient_matrix(mesh, degenerate=degenerate)
        grad = (G @ values).reshape(mesh.n_faces, 3, values.shape[1])
    return _shape_result(grad, squeeze)


def _per_column(values: np.ndarray, compute) -> np.ndarray:
    """Apply a one-function routine of :mod:`~halfedge.operators.circulation` to every column (last axis).

    The results are stacked along a new last axis.
    """
    columns = [compute(values[..., col]) for col in range(values.shape[-1])]
    if not columns:                               # k = 0: the shape of one result, with no column
        return np.zeros(np.shape(compute(np.zeros(values.shape[:-1]))) + (0,))
    return np.stack(columns, axis=-1)


def gradient_matrix(mesh, method: str = "vectorized", degenerate: str = "raise") -> sp.csr_matrix:
    """The gradient operator as a sparse matrix.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    method : {"vectorized", "circulation"}
        Assemble from the face arrays in numpy, or loop over the faces.
    degenerate : {"raise", "clamp"}
        What to do with degenerate faces.

    Returns
    -------
    (3F, V) scipy.sparse.csr_matrix
        Row ``3 t + c`` is component ``c`` of the gradient on face ``t``:
        ``G[3t + c, i] = (grad phi_i)_c`` for the three vertices ``i`` of ``t``,
        ``grad phi_i = (n_t x e_jk) / (2 a_t)``. So
        ``(G @ f).reshape(F, 3) == gradient(mesh, f)``. Each row sums to 0.
        libigl's ``igl.grad`` is the same matrix with component-major rows
        (``c F + t``). Canonical format (sorted indices). Cached: see *Notes*.

    Raises
    ------
    NotATriangleMeshError, DegenerateGeometryError

    Notes
    -----
    Computed once per mesh (``mesh.cached``). Every call returns a new
    ``csr_matrix`` sharing the cached read-only ``data``, ``indices`` and
    ``indptr``: use it freely in products, sums, slicing and solvers, but
    call ``.copy()`` before writing into it.

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> from halfedge.operators import gradient_matrix
    >>> mesh = shapes.grid(2, 2)
    >>> G = gradient_matrix(mesh, method="circulation")
    >>> G.shape, bool(np.allclose(G @ np.ones(mesh.n_vertices), 0, rtol=0, atol=1e-12))
    ((24, 9), True)
    """
    check_method(method, "gradient_matrix")
    check_degenerate(degenerate, "gradient_matrix")
    geo = face_geometry(mesh, degenerate, "gradient_matrix")
    if method == "circulation":
        compute = lambda: circulation.gradient_matrix(mesh, degenerate)      # noqa: E731
    else:
        compute = lambda: _gradient_matrix_vectorized(mesh, geo)             # noqa: E731
    return cached_matrix(mesh, ("gradient_matrix", method, degenerate), compute)


def _normal_cross_edges(geo) -> list:
    """``n_t x e_jk`` at corner c of every face: three (3, F) component tuples (``e_jk = e_{c+1}``)."""
    nx, ny, nz = geo.cross * geo.inv_two_area
    out = []
    for c in range(3):
        ex, ey, ez = geo.edges[(c + 1) % 3]     # e_jk: the edge opposite corner c
        out.append((ny * ez - nz * ey, nz * ex - nx * ez, nx * ey - ny * ex))
    return out


def _gradient_matrix_vectorized(mesh, geo) -> sp.csr_matrix:
    """CSR arrays written directly, block by block; each row's three columns in increasing order."""
    fv = mesh.fv_indices()
    n_f = fv.shape[0]
    data = np.empty((n_f, 3, 3))                 # (face, component, slot): row 3f + d, sorted slots
    indices = np.empty((n_f, 3, 3), dtype=np.int32)
    corners_of = np.ascontiguousarray(fv.T)
    for part in blocks(n_f):
        a, b, c = corners_of[:, part]
        low = np.minimum(np.minimum(a, b), c)
        high = np.maximum(np.maximum(a, b), c)
        middle = a + b + c - low - high
        inv = geo.inv_two_area[part]
        inv_sq = inv * inv
        nx, ny, nz = geo.cross[:, part]          # N = 2 a n, so (n x e) / (2 a) = (N x e) / |N|^2
        grad_phi = []                            # per corner: (n x e_jk) / (2 a), e_jk opposite it
        for corner in range(3):
            ex, ey, ez = geo.edges[(corner + 1) % 3, :, part]
            grad_phi.append(((ny * ez - nz * ey) * inv_sq, (nz * ex - nx * ez) * inv_sq,
                             (nx * ey - ny * ex) * inv_sq))
        for slot, vertex in enumerate((low, middle, high)):
            first, second = a == vertex, b == vertex           # which corner holds this vertex
            for d in range(3):
                data[part, d, slot] = np.where(first, grad_phi[0][d],
                                               np.where(second, grad_phi[1][d], grad_phi[2][d]))
            indices[part, :, slot] = vertex[:, None]
    indptr = np.arange(0, 9 * n_f + 1, 3, dtype=np.int32 if 9 * n_f < 2**31 else np.int64)
    G = sp.csr_matrix((data.reshape(-1), indices.reshape(-1), indptr), shape=(3 * n_f, mesh.n_vertices))
    G.has_canonical_format = True                # distinct vertices in increasing order in every row
    return G


# ============================================================== divergence
def divergence(mesh, U, method: str = "vectorized", degenerate: str = "raise") -> np.ndarray:
    """The practical's vertex divergence of a per-face vector field (Q4).

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    U : (F, 3) or (F, 3, k) array_like of float
        One vector per face (or ``k`` fields, the last axis).
    method : {"vectorized", "circulation"}
        ``divergence_matrix(mesh) @ U.reshape(3F, k)``, or a loop over the
        vertices walking ``mesh.outgoing_halfedges(i)``.
    degenerate : {"raise", "clamp"}
        What to do with degenerate faces.

    Returns
    -------
    (V,) float64 array, or (V, k)
        ``div(U)_i = - sum over faces t = (i, j, k) around i of u_t . (n_t x e_jk)``,
        ``e_jk = x_k - x_j`` the edge of ``t`` opposite ``i``. Not divided by
        any area: since ``n_t x e_jk = 2 a_t grad phi_i``, it is twice the
        weak (integrated) divergence, ``div(U) = -2 G^T A U``. Positive at
        sources, negative at sinks; ``-div(grad f) = 2 L f``. Only the
        tangential part of ``u_t`` matters. Isolated vertices get 0.

    Raises
    ------
    MeshError
        ``U`` has the wrong shape.
    NotATriangleMeshError, DegenerateGeometryError

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> from halfedge.operators import divergence, gradient
    >>> mesh = shapes.vertex_onering(6)
    >>> f = -np.sum(mesh.positions ** 2, axis=1)   # maximum at the centre 0: a sink
    >>> bool(divergence(mesh, gradient(mesh, f), method="circulation")[0] < 0)
    True

    The circulation path is, for each vertex ``i``::

        for h in mesh.outgoing_halfedges(i):      # h = i -> j in face t = (i, j, k)
            t = mesh.face(h)
            if t == -1: continue                  # the outgoing boundary halfedge
            e_jk = edge vector of mesh.next(h)    # j -> k, opposite i
            div[i] -= dot(U[t], cross(n_t, e_jk))
    """
    check_method(method, "divergence")
    mesh.require_triangles("divergence")
    values, squeeze = face_vector_field(mesh, U, "divergence")
    if method == "circulation":
        check_degenerate(degenerate, "divergence")
        face_geometry(mesh, degenerate, "divergence")
        out = _per_column(values, lambda field: circulation.divergence(mesh, field, degenerate))
    else:
        out = divergence_matrix(mesh, degenerate=degenerate) @ values.reshape(3 * mesh.n_faces, values.shape[2])
    return _shape_result(out, squeeze)


def divergence_matrix(mesh, method: str = "vectorized", degenerate: str = "raise") -> sp.csr_matrix:
    """The practical's divergence as a sparse matrix.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    method : {"vectorized", "circulation"}
        Assemble from the face arrays, or loop over the vertices.
    degenerate : {"raise", "clamp"}
        What to do with degenerate faces.

    Returns
    -------
    (V, 3F) scipy.sparse.csr_matrix
        ``D[i, 3t + c] = -(n_t x e_jk)_c`` for each face ``t = (i, j, k)``
        around ``i``; ``D @ U.reshape(-1) == divergence(mesh, U)``.
        ``D = -2 G^T A`` with ``G`` the gradient matrix and ``A`` the (3F, 3F)
        diagonal of face areas, so ``-D G = 2 L``. Canonical format. Cached:
        see *Notes*.

    Raises
    ------
    NotATriangleMeshError, DegenerateGeometryError

    Notes
    -----
    Computed once per mesh (``mesh.cached``). Every call returns a new
    ``csr_matrix`` sharing the cached read-only ``data``, ``indices`` and
    ``indptr``: use it freely in products, sums, slicing and solvers, but
    call ``.copy()`` before writing into it.

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import divergence_matrix
    >>> divergence_matrix(shapes.grid(2, 2), method="circulation").shape
    (9, 24)
    """
    check_method(method, "divergence_matrix")
    check_degenerate(degenerate, "divergence_matrix")
    geo = face_geometry(mesh, degenerate, "divergence_matrix")
    if method == "circulation":
        def compute():
            return circulation.divergence_matrix(mesh, degenerate)
    else:
        def compute():
            return _corner_matrix(mesh, [tuple(-component for component in vector)
                                         for vector in _normal_cross_edges(geo)])
    return cached_matrix(mesh, ("divergence_matrix", method, degenerate), compute)


def _corner_matrix(mesh, corner_vectors) -> sp.csr_matrix:
    """(V, 3F) matrix with entry ``corner_vectors[c][d][t]`` at ``(fv[t, c], 3t + d)``."""
    fv = mesh.fv_indices()
    n_f = fv.shape[0]
    shape = (3, 3, n_f)                                       # (corner c, component d, face t)
    rows = np.broadcast_to(fv.T[:, None, :], shape)
    cols = np.broadcast_to(3 * np.arange(n_f) + np.arange(3)[:, None], shape)
    vals = np.array(corner_vectors, dtype=np.float64).reshape(shape)
    return csr_from_coo(vals.ravel(), rows.ravel(), cols.ravel(), (mesh.n_vertices, 3 * n_f))


# ==================================================================== curl
def curl(mesh, U, method: str = "vectorized") -> np.ndarray:
    """The practical's vertex curl of a per-face vector field (scalar, along the normal).

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh. Needs no areas or normals, so degenerate faces are fine.
    U : (F, 3) or (F, 3, k) array_like of float
    method : {"vectorized", "circulation"}

    Returns
    -------
    (V,) float64 array, or (V, k)
        ``curl(U)_i = sum over faces t = (i, j, k) around i of u_t . e_jk``:
        the circulation of ``U`` around the boundary of the one ring of ``i``
        (counter-clockwise). ``curl(grad f)_i = 0`` at interior vertices and
        ``f[ring[-1]] - f[ring[0]]`` at a boundary vertex, with
        ``ring = list(mesh.adjacent_vertices(i))``; ``curl(Rot U) = div(U)``.

    Raises
    ------
    MeshError, NotATriangleMeshError

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> from halfedge.operators import curl, gradient
    >>> mesh = shapes.vertex_onering(6)
    >>> f = np.sin(mesh.positions[:, 0]) + mesh.positions[:, 1] ** 3
    >>> abs(float(curl(mesh, gradient(mesh, f), method="circulation")[0])) < 1e-14
    True

    The circulation path is the loop of :func:`divergence` with the term
    ``curl[i] += dot(U[t], e_jk)``.
    """
    check_method(method, "curl")
    mesh.require_triangles("curl")
    values, squeeze = face_vector_field(mesh, U, "curl")
    if method == "circulation":
        out = _per_column(values, lambda field: circulation.curl(mesh, field))
    else:
        out = curl_matrix(mesh) @ values.reshape(3 * mesh.n_faces, values.shape[2])
    return _shape_result(out, squeeze)


def curl_matrix(mesh, method: str = "vectorized") -> sp.csr_matrix:
    """The practical's curl as a sparse matrix.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh (degenerate faces are fine).
    method : {"vectorized", "circulation"}

    Returns
    -------
    (V, 3F) scipy.sparse.csr_matrix
        ``C[i, 3t + c] = (e_jk)_c`` for each face ``t = (i, j, k)`` around
        ``i``; ``C @ U.reshape(-1) == curl(mesh, U)``. ``C G`` vanishes on the
        rows of interior vertices. Canonical format. Cached: see *Notes*.

    Raises
    ------
    NotATriangleMeshError

    Notes
    -----
    Computed once per mesh (``mesh.cached``). Every call returns a new
    ``csr_matrix`` sharing the cached read-only ``data``, ``indices`` and
    ``indptr``: use it freely in products, sums, slicing and solvers, but
    call ``.copy()`` before writing into it.

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import curl_matrix
    >>> curl_matrix(shapes.grid(2, 2), method="circulation").shape
    (9, 24)
    """
    check_method(method, "curl_matrix")
    mesh.require_triangles("curl_matrix")
    if method == "circulation":
        def compute():
            return circulation.curl_matrix(mesh)
    else:
        def compute():
            geo = raw_face_geometry(mesh, "curl_matrix")
            return _corner_matrix(mesh, [tuple(geo.edges[(c + 1) % 3]) for c in range(3)])
    return cached_matrix(mesh, ("curl_matrix", method), compute)


# ================================================================== rotate
def rotate(mesh, U, method: str = "vectorized", degenerate: str = "raise") -> np.ndarray:
    """Rotate a per-face vector field by 90 degrees in each face: ``Rot u_t = n_t x u_t``.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    U : (F, 3) or (F, 3, k) array_like of float
    method : {"vectorized", "circulation"}
        numpy cross products, or a loop over the faces.
    degenerate : {"raise", "clamp"}
        What to do with degenerate faces (their normal is undefined).

    Returns
    -------
    (F, 3) float64 array, or (F, 3, k)
        ``n_t x u_t``: anticlockwise seen from outside (the outward normal
        points at the viewer). Tangent to the face; for tangent ``u``,
        ``Rot Rot u = -u``. ``div(U) = curl(Rot U)``.

    Raises
    ------
    MeshError, NotATriangleMeshError, DegenerateGeometryError

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import rotate
    >>> mesh = shapes.grid(1, 1)          # normals +z
    >>> rotate(mesh, [[1, 0, 0], [0, 1, 0]], method="circulation").tolist()
    [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]
    """
    check_method(method, "rotate")
    check_degenerate(degenerate, "rotate")
    geo = face_geometry(mesh, degenerate, "rotate")
    values, squeeze = face_vector_field(mesh, U, "rotate")
    if method == "circulation":
        out = _per_column(values, lambda field: circulation.rotate(mesh, field, degenerate))
    else:
        nx, ny, nz = (geo.cross * geo.inv_two_area)[:, :, None]
        ux, uy, uz = values[:, 0], values[:, 1], values[:, 2]
        out = np.stack([ny * uz - nz * uy, nz * ux - nx * uz, nx * uy - ny * ux], axis=1)
    return _shape_result(out, squeeze)
