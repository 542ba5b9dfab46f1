"""The practical's operators on polygon meshes (de Goes, Butts and Desbrun 2020).

*Discrete Differential Operators on Polygonal Meshes* (SIGGRAPH 2020)
extends the practical's gradient, divergence, curl and Laplacian from
triangles to arbitrary polygons, planar or not, convex or not. A face ``f``
with vertices ``x_0 ... x_{d-1}`` (counter-clockwise around the outward
normal) has

=====================  ==========================================================  ==========
quantity               formula                                                     function
=====================  ==========================================================  ==========
vector area            ``a_f = 1/2 sum_i (x_i - x_0) x (x_{i+1} - x_0)``            :func:`polygon_vector_areas`
area, normal           ``A_f = |a_f|``, ``n_f = a_f / A_f`` (the best-fit plane's) :func:`polygon_areas`, :func:`polygon_normals`
centroid               ``c_f = (1/d) sum_i x_i`` (the best-fit plane passes it)    :func:`polygon_centroids`
edge vectors           ``e_i = x_{i+1} - x_i`` (halfedge ``fh[f, i]``)             :func:`polygon_edge_vectors`
hat gradient           ``grad phi_i = n_f x (x_{i-1} - x_{i+1}) / (2 A_f)``         :func:`polygon_gradient_matrix`
in-plane frame         ``e1`` along an edge, in the plane; ``e2 = n_f x e1``       :func:`polygon_face_frames`
=====================  ==========================================================  ==========

The hat gradient is the practical's ``n x e_jk / (2 a)`` with the edge
``e_jk`` opposite the corner replaced by the chord ``x_{i-1} - x_{i+1}``
from the corner's next vertex to its previous one (for a triangle
``(i, j, k)`` that chord is ``x_k - x_j = e_jk``). It is the paper's
``G_f = -(1/A_f) [n_f]_x E_f^T A_f`` (``A_f`` averaging the two ends of
each edge): by the divergence theorem, the mean gradient over the polygon
of the function linear along its edges, exact for linear functions on
planar polygons.

Operators (``method="vectorized"`` here, ``"circulation"`` in
:mod:`halfedge.operators.circulation`, tested equal):

* :func:`polygon_gradient` / :func:`polygon_gradient_matrix` (3F, V): one
  3-vector per face, tangent to its best-fit plane;
  :func:`polygon_in_plane_gradient_matrix` (2F, V) its two components in
  the frames of :func:`polygon_face_frames`;
* :func:`polygon_divergence` / :func:`polygon_divergence_matrix` (V, 3F),
  the practical's unnormalised divergence
  ``div(U)_i = -sum_{f ∋ i} u_f . (n_f x (x_prev - x_next))``, so that
  ``D = -2 G^T A`` as on triangles;
* :func:`polygon_curl` / :func:`polygon_curl_matrix`,
  ``curl(U)_i = sum_{f ∋ i} u_f . P_f (x_prev - x_next)`` with ``P_f`` the
  projection onto the face's plane (``curl(U) = -div(Rot U)``);
  :func:`polygon_rotate` ``Rot u_f = n_f x u_f``;
* :func:`polygon_laplacian` (V, V), ``L = sum_f A_f G_f^T G_f + lambda
  (P_f D_f)^T (P_f D_f)``: the consistent part plus the stabilization
  ``lambda`` times the squared residual of every edge difference that the
  face's constant gradient does not explain,
  ``r_k = (f_{k+1} - f_k) - e_k . grad f``. Symmetric positive
  semi-definite, constants in its kernel, ``L f = 0`` at interior vertices
  for linear ``f`` on a planar mesh (the residuals vanish);
* :func:`polygon_mass_matrix` (V, V), lumped: ``M_ii = sum_{f ∋ i} A_f / d_f``.

On a triangle every residual vanishes and each operator equals the
practical's (cotan Laplacian, barycentric mass, gradient, divergence,
curl) to rounding; the triangle operators of :mod:`halfedge.operators`
keep their own code. The vectorized paths group the faces by degree and
work on (3, d, F_d) arrays (components first, faces on the fast axis), with
no Python loop over faces.

>>> from halfedge import shapes
>>> from halfedge import operators as ops
>>> mesh = shapes.torus(8, 6, quads=True)
>>> L = ops.polygon_laplacian(mesh, stabilization=1.0)
>>> bool(abs(L @ np.ones(mesh.n_vertices)).max() < 1e-12), bool(abs(L - L.T).max() < 1e-15)
(True, True)
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from halfedge.errors import DegenerateGeometryError, MeshError

from . import circulation
from ._checks import (
    DEGENERACY_TOLERANCE,
    cached_array,
    cached_matrix,
    check_method,
    csr_from_coo,
    face_vector_field,
    few,
    readonly,
    vertex_function,
)

#: The kinds of :func:`polygon_laplacian`: de Goes, Butts and Desbrun's (2020) and the
#: virtual refinement of Bunge, Herholz, Kazhdan and Botsch (2020).
POLYGON_LAPLACIANS = ("de_goes", "virtual_refinement")

__all__ = [
    "POLYGON_LAPLACIANS",
    "polygon_degree_groups",
    "polygon_vector_areas",
    "polygon_areas",
    "polygon_normals",
    "polygon_centroids",
    "polygon_edge_vectors",
    "degenerate_polygons",
    "polygon_gradient",
    "polygon_gradient_matrix",
    "polygon_face_frames",
    "polygon_in_plane_gradient_matrix",
    "polygon_divergence",
    "polygon_divergence_matrix",
    "polygon_curl",
    "polygon_curl_matrix",
    "polygon_rotate",
    "polygon_laplacian",
    "polygon_mass_matrix",
    "virtual_vertex_weights",
]


# ============================================================ degree groups
def polygon_degree_groups(mesh) -> list:
    """The faces grouped by degree: ``[(d, faces, corners, halfedges), ...]`` in increasing ``d``.

    Parameters
    ----------
    mesh : SurfaceMesh
        Any polygon mesh (triangles are the group ``d = 3``).

    Returns
    -------
    list of (int, (F_d,) int64, (F_d, d) int64, (F_d, d) int64)
        The degree, the face ids of that degree (increasing), their vertices
        (``fv_indices`` rows cut to ``d``) and halfedges (``fh_indices``
        rows: halfedge ``i`` goes from corner ``i`` to corner ``i + 1``).
        Cached, read-only.

    Examples
    --------
    >>> from halfedge import SurfaceMesh
    >>> mesh = SurfaceMesh(np.eye(3).tolist() + [[1.0, 1.0, 0.0], [2.0, 0.0, 0.0]], [[0, 1, 2], [1, 0, 4, 3]])
    >>> [(d, faces.tolist()) for d, faces, corners, halfedges in polygon_degree_groups(mesh)]
    [(3, [0]), (4, [1])]
    """
    def compute():
        sizes = np.asarray(mesh.face_sizes())
        fv, fh = np.asarray(mesh.fv_indices()), np.asarray(mesh.fh_indices())
        if sizes.size and sizes.min() == sizes.max() == fv.shape[1]:       # one degree: the arrays as they are
            faces = np.arange(sizes.size)
            faces.flags.writeable = False
            return [(int(fv.shape[1]), faces, readonly(fv), readonly(fh))]
        groups = []
        for d in np.unique(sizes).tolist():
            faces = np.flatnonzero(sizes == d)
            corners, halfedges = fv[faces, :d].copy(), fh[faces, :d].copy()
            for array in (faces, corners, halfedges):
                array.flags.writeable = False
            groups.append((int(d), faces, corners, halfedges))
        return groups
    return mesh.cached(("halfedge.operators", "polygon", "groups"), compute)


def _group_geometry(mesh, corners):
    """(X, E, a) of one degree group, components first: positions and edge vectors (3, d, n), vector areas (3, n).

    ``E[:, i] = x_{i+1} - x_i``; ``a = 1/2 sum_i (x_i - x_0) x (x_{i+1} - x_0)``
    (the fan around ``x_0``). Components first so that every cross and dot
    product is a few operations on whole (d, n) slabs (numpy is slow on many
    short last axes). Cached on the mesh per degree, read-only.
    """
    def compute():
        d = corners.shape[1]
        points = np.ascontiguousarray(np.asarray(mesh.positions, dtype=np.float64).T)    # (3, V)
        X = points.take(corners.T, axis=1)                    # (3, d, n); take: ~5x faster than [:, idx]
        E = X[:, np.r_[1:d, 0]] - X
        R = X[:, 1:] - X[:, :1]                                               # x_i - x_0, i = 1 .. d-1
        a = 0.5 * _cross3(R[:, :-1], R[:, 1:]).sum(axis=1)
        for array in (X, E, a):
            array.flags.writeable = False
        return X, E, a
    return mesh.cached(("halfedge.operators", "polygon", "geometry", corners.shape[1]), compute)


def _face_sums(mesh) -> np.ndarray:
    """(F, 4) cached: the vector area (columns 0-2) and the sum of the squared edge lengths (column 3), one pass."""
    def compute():
        out = np.empty((mesh.n_faces, 4))
        groups = polygon_degree_groups(mesh)
        for d, faces, corners, _ in groups:
            _, E, a = _group_geometry(mesh, corners)
            at = slice(None) if len(groups) == 1 else faces
            out[at, :3] = a.T
            E2 = E * E
            out[at, 3] = E2.reshape(-1, E2.shape[2]).sum(axis=0)
        return out
    return cached_array(mesh, ("polygon", "face_sums"), compute)


def _per_face(mesh, compute_group, width: int, key: str) -> np.ndarray:
    """Scatter a per-group (n, width) result into an (F, width) cached array."""
    def compute():
        out = np.zeros((mesh.n_faces, width))
        for d, faces, corners, _ in polygon_degree_groups(mesh):
            out[faces] = compute_group(d, corners)
        return out
    return cached_array(mesh, ("polygon", key), compute)


# ============================================================ per-polygon geometry
def polygon_vector_areas(mesh) -> np.ndarray:
    """(F, 3) vector areas ``a_f = 1/2 sum_i (x_i - x_0) x (x_{i+1} - x_0)``, outward (counter-clockwise faces).

    Parameters
    ----------
    mesh : SurfaceMesh
        Any polygon mesh.

    Returns
    -------
    (F, 3) float64 array, read-only
        Equal to ``1/2 sum_i x_i x x_{i+1}`` (independent of the origin); its
        length is the area of a planar polygon and, for a non-planar one, the
        largest area of its projections, on the plane of normal ``a_f``. Half
        the triangle code's ``N`` on triangles. Never raises.

    Examples
    --------
    >>> from halfedge import shapes
    >>> polygon_vector_areas(shapes.cube(2.0))[1].tolist()     # the face z = +1: area 4, normal +z
    [0.0, 0.0, 4.0]
    """
    return cached_array(mesh, ("polygon", "vector_areas"), lambda: _face_sums(mesh)[:, :3])


def polygon_areas(mesh) -> np.ndarray:
    """(F,) areas ``A_f = |a_f|`` (:func:`polygon_vector_areas`); never raises.

    Parameters
    ----------
    mesh : SurfaceMesh
        Any polygon mesh.

    Returns
    -------
    (F,) float64 array, read-only
        ``face_areas`` on triangles; 0 for a polygon whose halves cancel.

    Examples
    --------
    >>> from halfedge import shapes
    >>> polygon_areas(shapes.grid(2, 1, quads=True)).tolist()
    [0.5, 0.5]
    """
    return cached_array(mesh, ("polygon", "areas"), lambda: np.linalg.norm(polygon_vector_areas(mesh), axis=1))


def polygon_normals(mesh) -> np.ndarray:
    """(F, 3) unit normals ``n_f = a_f / |a_f|``: the normal of each polygon's best-fit plane.

    Parameters
    ----------
    mesh : SurfaceMesh
        Any polygon mesh.

    Returns
    -------
    (F, 3) float64 array, read-only
        Outward unit normals (``face_normals`` on triangles).

    Raises
    ------
    DegenerateGeometryError
        Zero-area polygons (named; :func:`degenerate_polygons`).

    Examples
    --------
    >>> from halfedge import shapes
    >>> polygon_normals(shapes.cube())[0].tolist()              # the face z = -1/2
    [0.0, 0.0, -1.0]
    """
    _check_polygons(mesh, "polygon_normals")
    return cached_array(mesh, ("polygon", "normals"), lambda: polygon_vector_areas(mesh) / polygon_areas(mesh)[:, None])


def polygon_centroids(mesh) -> np.ndarray:
    """(F, 3) vertex centroids ``c_f = (1/d) sum_i x_i``; the best-fit plane is ``(x - c_f) . n_f = 0``.

    Parameters
    ----------
    mesh : SurfaceMesh
        Any polygon mesh.

    Returns
    -------
    (F, 3) float64 array, read-only

    Examples
    --------
    >>> from halfedge import shapes
    >>> polygon_centroids(shapes.cube())[1].tolist()
    [0.0, 0.0, 0.5]
    """
    return _per_face(mesh, lambda d, corners: np.asarray(mesh.positions)[corners].mean(axis=1), 3,
                     "centroids").reshape(-1, 3)


def polygon_edge_vectors(mesh) -> np.ndarray:
    """(F, kmax, 3) edge vectors per face: row ``[f, i]`` is ``x[fv[f, i+1]] - x[fv[f, i]]`` (zeros past the degree).

    Parameters
    ----------
    mesh : SurfaceMesh
        Any polygon mesh.

    Returns
    -------
    (F, kmax, 3) float64 array, read-only
        Row ``[f, i]`` is the edge vector of halfedge ``fh_indices()[f, i]``; the
        ``d`` edges of a face sum to 0.

    Examples
    --------
    >>> from halfedge import shapes
    >>> polygon_edge_vectors(shapes.grid(1, 1, quads=True))[0].tolist()
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]]
    """
    def compute():
        width = int(np.asarray(mesh.face_sizes()).max()) if mesh.n_faces else 0
        out = np.zeros((mesh.n_faces, width, 3))
        for d, faces, corners, _ in polygon_degree_groups(mesh):
            out[faces, :d] = _group_geometry(mesh, corners)[1].T
        return out
    return cached_array(mesh, ("polygon", "edge_vectors"), compute)


def degenerate_polygons(mesh) -> np.ndarray:
    """Ids of the faces with (near-)zero vector area: ``4 A_f <= DEGENERACY_TOLERANCE * sum_i |e_i|^2``.

    The triangle test of :func:`halfedge.operators.degenerate_faces` (the
    same on triangles), applied to the vector area; also true for
    non-finite geometry. A face folded onto itself (a "bowtie" quad whose two
    halves cancel) has zero vector area and is listed too.

    Parameters
    ----------
    mesh : SurfaceMesh
        Any polygon mesh.

    Returns
    -------
    (n,) int64 array, read-only
        Increasing face ids.

    Examples
    --------
    >>> from halfedge import SurfaceMesh
    >>> flat = SurfaceMesh([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0]], [[0, 1, 2, 3], [0, 3, 2, 1]])
    >>> degenerate_polygons(flat).tolist()                     # two quads folded onto each other: no
    []
    >>> line = SurfaceMesh([[0.0, 0, 0], [1, 0, 0], [2, 0, 0], [3, 0, 0]], [[0, 1, 2, 3]])
    >>> degenerate_polygons(line).tolist()
    [0]
    """
    def compute():
        total = _face_sums(mesh)[:, 3]                                       # sum of squared edge lengths
        area = polygon_areas(mesh)
        with np.errstate(invalid="ignore", over="ignore"):
            bad = ~(4.0 * area > DEGENERACY_TOLERANCE * total) | ~np.isfinite(total)
        return np.flatnonzero(bad)
    return cached_array(mesh, ("polygon", "degenerate"), compute)


def _check_polygons(mesh, caller: str) -> None:
    """Raise DegenerateGeometryError naming the degenerate polygons (see :func:`degenerate_polygons`)."""
    bad = degenerate_polygons(mesh)
    if bad.size:
        _raise_degenerate(caller, bad, "zero or near-zero vector area (its vertices on a line, or two halves "
                                       "that cancel), or non-finite geometry: the polygon operators divide by it")


def _raise_degenerate(caller: str, faces, why: str) -> None:
    faces = np.asarray(faces)
    noun = "face" if faces.size == 1 else "faces"
    raise DegenerateGeometryError(
        f"{caller}: {faces.size} degenerate polygon {noun}: {noun} {few(faces)} (each has {why}); fix or remove "
        f"{'it' if faces.size == 1 else 'them'} (halfedge.operators.degenerate_polygons lists them)")


# ============================================================ per-face element arrays
def _hat_gradients(mesh, faces, corners):
    """Components first: (3, d, n) ``grad phi_i = n_f x (x_{i-1} - x_{i+1}) / (2 A_f)``, (n,) areas, (3, n) normals.

    Also the (3, d, n) edges ``x_{i+1} - x_i`` and chords ``x_{i-1} - x_{i+1}``.
    Cached on the mesh per degree group (the Laplacian, gradient and
    divergence of one mesh all start from them), read-only; only called
    after :func:`_check_polygons` (the areas are positive).
    """
    def compute():
        _, E, a = _group_geometry(mesh, corners)
        area = polygon_areas(mesh)[faces]
        normal = a / area
        d = corners.shape[1]
        chord = -E - E[:, np.r_[d - 1, 0:d - 1]]                 # x_prev - x_next: the practical's e_jk
        grad = _cross3(normal[:, None, :], chord)
        grad /= 2.0 * area
        out = (grad, area, normal, E, chord)
        for array in out:
            array.flags.writeable = False
        return out
    return mesh.cached(("halfedge.operators", "polygon", "hat_gradients", corners.shape[1]), compute)


def _cross3(a, b):
    """The cross product along the first axis of broadcastable (3, ...) arrays (components first)."""
    return np.stack([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


def _element_laplacians(mesh, faces, corners, stabilization: float):
    """(d, d, n) ``A_f G_f^T G_f + lambda R_f^T R_f`` with the edge residuals ``R_f = D_f - E_f G_f``.

    Entry ``[i, j, f]``: corners ``i`` and ``j`` of face ``f`` (the faces on
    the fast axis: numpy's matmul and broadcasting are slow on many tiny
    matrices); each entry ``[i, j]`` adds the same products in the same
    order as ``[j, i]``, so every element matrix is exactly symmetric.
    """
    g, area, _, e, _ = _hat_gradients(mesh, faces, corners)      # (3, d, n)
    d = corners.shape[1]
    K = g[0][:, None, :] * g[0][None, :, :]                   # K[i, j, f]
    for c in (1, 2):
        K += g[c][:, None, :] * g[c][None, :, :]
    K *= area
    if stabilization != 0:
        R = -(e[0][:, None, :] * g[0][None, :, :])            # R[k, j, f]: residual of edge k for phi_j
        for c in (1, 2):
            R -= e[c][:, None, :] * g[c][None, :, :]
        k = np.arange(d)
        R[k, (k + 1) % d] += 1.0                              # D[k, k + 1] = 1, D[k, k] = -1
        R[k, k] -= 1.0
        S = R[0][:, None, :] * R[0][None, :, :]
        for row in range(1, d):
            S += R[row][:, None, :] * R[row][None, :, :]
        S *= stabilization
        K += S
    return K


def _check_stabilization(stabilization, caller: str) -> float:
    try:
        value = float(stabilization)
    except (TypeError, ValueError):
        raise ValueError(f"{caller}: stabilization must be a non-negative number, got {stabilization!r}") from None
    if not (np.isfinite(value) and value >= 0):
        raise ValueError(f"{caller}: stabilization must be a non-negative finite number, got {stabilization!r}")
    return value


# ============================================================ virtual refinement (Bunge et al. 2020)
#: Relative cut-off of the singular values in the virtual vertex's minimum-norm weights: a planar polygon's
#: (4, d) system has rank 3, and its rounding-level fourth singular value must not be inverted.
PINV_RCOND = 1e-10


def _virtual_weights(X) -> np.ndarray:
    """(n, d) affine weights of the virtual vertex of each polygon of X (n, d, 3).

    The point ``p`` minimizing the sum of the squared areas of the fan
    triangles ``(x_i, x_{i+1}, p)`` solves the 3x3 normal equations
    ``sum_i (|e_i|^2 I - e_i e_i^T) p = sum_i e_i x (x_i x x_{i+1})`` (in
    coordinates centred at the vertex centroid); its weights are the
    minimum-norm ``w`` with ``sum_i w_i x_i = p`` and ``sum_i w_i = 1``.
    """
    c = X.mean(axis=1)
    Y = X - c[:, None, :]
    E = np.roll(Y, -1, axis=1) - Y
    C = np.cross(Y, np.roll(Y, -1, axis=1))
    A = np.einsum("nd,ij->nij", np.einsum("ndc,ndc->nd", E, E), np.eye(3)) - np.einsum("ndi,ndj->nij", E, E)
    p = np.linalg.solve(A, np.cross(E, C).sum(axis=1)[:, :, None])[:, :, 0]
    B = np.concatenate([np.swapaxes(Y, 1, 2), np.ones((X.shape[0], 1, X.shape[1]))], axis=1)   # (n, 4, d)
    target = np.concatenate([p, np.ones((X.shape[0], 1))], axis=1)[:, :, None]
    return (np.linalg.pinv(B, rcond=PINV_RCOND) @ target)[:, :, 0]


def virtual_vertex_weights(mesh) -> np.ndarray:
    """(F, kmax) affine weights of each polygon's virtual vertex (Bunge, Herholz, Kazhdan and Botsch 2020).

    The virtual vertex ``p_f = sum_i w[f, i] x[fv[f, i]]`` minimizes the sum
    of the squared areas of the triangles ``(x_i, x_{i+1}, p_f)`` of the fan
    around it; ``w`` are the minimum-norm affine weights giving it (they sum
    to 1; zeros past the degree). For a triangle they are the barycentric
    coordinates of its centroid, for a regular polygon ``1 / d`` each.

    Parameters
    ----------
    mesh : SurfaceMesh
        Any polygon mesh.

    Returns
    -------
    (F, kmax) float64 array, read-only

    Raises
    ------
    DegenerateGeometryError
        A zero-area polygon (named).

    Examples
    --------
    >>> from halfedge import shapes
    >>> virtual_vertex_weights(shapes.grid(1, 1, quads=True)).round(12).tolist()
    [[0.25, 0.25, 0.25, 0.25]]
    """
    _check_polygons(mesh, "virtual_vertex_weights")

    def compute():
        width = int(np.asarray(mesh.face_sizes()).max()) if mesh.n_faces else 0
        out = np.zeros((mesh.n_faces, width))
        for d, faces, corners, _ in polygon_degree_groups(mesh):
            out[faces, :d] = _virtual_weights(np.asarray(mesh.positions)[corners])
        return out
    return cached_array(mesh, ("polygon", "virtual_weights"), compute)


def _cotangents(o, u, v):
    """cot of the angle at ``o`` between ``u - o`` and ``v - o`` (arrays (..., 3)), and ``|(u - o) x (v - o)|``."""
    a, b = u - o, v - o
    cross = np.linalg.norm(np.cross(a, b), axis=-1)
    return np.einsum("...c,...c->...", a, b) / cross, cross


def _virtual_refinement_elements(mesh, faces, corners):
    """(n, d, d) element matrices ``Q^T K Q``: the cotan Laplacian ``K`` of the fan around the virtual vertex.

    ``Q = [I; w^T]`` ((d + 1, d)) prolongs the corner values to the fan's
    d + 1 vertices (the virtual one last).
    """
    X = np.asarray(mesh.positions)[corners]
    n, d = corners.shape
    w = _virtual_weights(X)
    p = np.broadcast_to(np.einsum("nd,ndc->nc", w, X)[:, None, :], X.shape)
    a, b = X, np.roll(X, -1, axis=1)                           # fan triangle i = (x_i, x_{i+1}, p)
    cot_p, cross = _cotangents(p, a, b)                        # opposite the polygon's edge i
    cot_a = _cotangents(a, b, p)[0]                            # at x_i, opposite the edge x_{i+1} - p
    cot_b = _cotangents(b, p, a)[0]                            # at x_{i+1}, opposite the edge p - x_i
    total = (np.einsum("ndc,ndc->nd", b - a, b - a) + np.einsum("ndc,ndc->nd", p - a, p - a)
             + np.einsum("ndc,ndc->nd", p - b, p - b))
    bad = ~(2.0 * cross > DEGENERACY_TOLERANCE * total).all(axis=1)
    if bad.any():
        _raise_degenerate("polygon_laplacian(kind='virtual_refinement')", faces[bad],
                          "a zero-area triangle in the fan around its virtual vertex")
    K = np.zeros((n, d + 1, d + 1))
    i = np.arange(d)
    j = (i + 1) % d
    for first, second, cot in ((i, j, cot_p), (j, np.full(d, d), cot_a), (np.full(d, d), i, cot_b)):
        for c in range(d):                                     # the d fan triangles, all faces at once
            half = cot[:, c] / 2
            K[:, first[c], second[c]] -= half
            K[:, second[c], first[c]] -= half
            K[:, first[c], first[c]] += half
            K[:, second[c], second[c]] += half
    Q = np.concatenate([np.broadcast_to(np.eye(d), (n, d, d)), w[:, None, :]], axis=1)
    return np.einsum("nki,nkl,nlj->nij", Q, K, Q)


# ============================================================ gradient
def polygon_gradient_matrix(mesh, method: str = "vectorized") -> sp.csr_matrix:
    """(3F, V) gradient of the functions linear along the polygons' edges (de Goes et al. 2020, ``G_f``).

    Parameters
    ----------
    mesh : SurfaceMesh
        Any polygon mesh (triangles, quads, mixed; planar or not).
    method : {"vectorized", "circulation"}

    Returns
    -------
    (3F, V) scipy.sparse.csr_matrix
        Row ``3 f + c`` is component ``c`` on face ``f``:
        ``G[3f + c, i] = (grad phi_i)_c``, ``grad phi_i = n_f x (x_prev - x_next) / (2 A_f)``
        for each corner ``i`` of ``f`` (``x_prev``, ``x_next`` its neighbours in
        ``f``). Rows sum to 0; tangent to the best-fit plane; exact for linear
        functions on planar faces. On a triangle mesh equal to
        :func:`~halfedge.operators.gradient_matrix`. Cached, read-only buffers.

    Raises
    ------
    DegenerateGeometryError
        A face has (near-)zero vector area (the message names it).

    Examples
    --------
    >>> from halfedge import shapes
    >>> mesh = shapes.grid(2, 2, quads=True)
    >>> G = polygon_gradient_matrix(mesh)
    >>> (G @ (3 * mesh.positions[:, 0])).reshape(-1, 3)[0].round(12).tolist()
    [3.0, 0.0, 0.0]
    """
    check_method(method, "polygon_gradient_matrix")
    _check_polygons(mesh, "polygon_gradient_matrix")

    def vectorized():
        rows, cols, vals = [], [], []
        for d, faces, corners, _ in polygon_degree_groups(mesh):
            grad = _hat_gradients(mesh, faces, corners)[0]                   # (3, d, n)
            rows.append(np.broadcast_to(3 * faces + np.arange(3)[:, None, None], grad.shape).ravel())
            cols.append(np.broadcast_to(corners.T, grad.shape).ravel())
            vals.append(grad.ravel())
        return _assemble(rows, cols, vals, (3 * mesh.n_faces, mesh.n_vertices))
    compute = vectorized if method == "vectorized" else lambda: circulation.polygon_gradient_matrix(mesh)
    return cached_matrix(mesh, ("polygon_gradient_matrix", method), compute)


def polygon_face_frames(mesh) -> np.ndarray:
    """(2, F, 3) orthonormal axes of each polygon's best-fit plane: ``e1`` along an edge, ``e2 = n_f x e1``.

    ``e1`` is the first edge ``x_1 - x_0`` projected onto the plane of
    ``n_f`` (:func:`polygon_normals`) and normalised, or the longest
    projected edge where the first one's projection is shorter than
    ``1e-6`` times the polygon's edges (coincident corners, a first edge
    along the normal); ``(e1, e2, n_f)`` is right-handed. On a triangle
    ``e1 = unit(x_1 - x_0)``.

    Parameters
    ----------
    mesh : SurfaceMesh
        Any polygon mesh.

    Returns
    -------
    (2, F, 3) float64 array, read-only

    Raises
    ------
    DegenerateGeometryError
        Zero-area polygons (named; a polygon of positive area always has an
        edge of positive length in its plane).

    Examples
    --------
    >>> from halfedge import shapes
    >>> polygon_face_frames(shapes.grid(1, 1, quads=True))[:, 0].tolist()
    [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0]]
    """
    _check_polygons(mesh, "polygon_face_frames")

    def compute():
        out = np.empty((2, mesh.n_faces, 3))
        squared_edges = _face_sums(mesh)[:, 3]
        for d, faces, corners, _ in polygon_degree_groups(mesh):
            _, _, normal, E, _ = _hat_gradients(mesh, faces, corners)
            first = E[:, 0]
            e1 = first - (first[0] * normal[0] + first[1] * normal[1] + first[2] * normal[2]) * normal  # in-plane
            length = np.sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2])
            short = ~(length > 1e-6 * np.sqrt(squared_edges[faces]))
            if short.any():
                P = E[:, :, short] - (E[:, :, short] * normal[:, None, short]).sum(axis=0) * normal[:, None, short]
                longest = np.argmax((P * P).sum(axis=0), axis=0)
                e1[:, short] = P[:, longest, np.arange(longest.size)]
                length[short] = np.sqrt((e1[:, short] ** 2).sum(axis=0))
            e1 /= length
            out[0, faces] = e1.T
            out[1, faces] = _cross3(normal, e1).T
        return out
    return cached_array(mesh, ("polygon", "face_frames"), compute)


def polygon_in_plane_gradient_matrix(mesh) -> sp.csr_matrix:
    """(2F, V) gradient in the faces' own frames: row ``a F + f`` is ``e_a(f) . grad`` on face ``f``.

    The polygon gradient (:func:`polygon_gradient_matrix`) is tangent to each
    face's best-fit plane, so its two components along the axes of
    :func:`polygon_face_frames` carry it exactly:
    ``grad u_f = G2[f] u e1(f) + G2[F + f] u e2(f)``. Two thirds of the
    entries of the (3F, V) gradient, built directly (the heat method's
    gradient and divergence use it).

    Parameters
    ----------
    mesh : SurfaceMesh
        Any polygon mesh.

    Returns
    -------
    (2F, V) scipy.sparse.csr_matrix
        Rows sum to 0. Cached, read-only buffers.

    Raises
    ------
    DegenerateGeometryError
        Zero-area polygons (named).

    Examples
    --------
    >>> from halfedge import shapes
    >>> mesh = shapes.grid(2, 2, quads=True)
    >>> G2 = polygon_in_plane_gradient_matrix(mesh)
    >>> (G2 @ (3 * mesh.positions[:, 1]))[[0, mesh.n_faces]].round(12).tolist()     # e1 = x, e2 = y
    [0.0, 3.0]
    """
    frames = polygon_face_frames(mesh)

    def compute():
        nf = mesh.n_faces
        counts = np.tile(np.asarray(mesh.face_sizes(), dtype=np.int64), 2)
        # scipy keeps int32 indices when they fit; given int64 it checks and converts them (twice the time)
        index = np.int32 if max(int(counts.sum()), mesh.n_vertices) < 2 ** 31 else np.int64
        indptr = np.zeros(2 * nf + 1, dtype=index)
        np.cumsum(counts, out=indptr[1:])
        data = np.empty(indptr[-1])
        indices = np.empty(indptr[-1], dtype=index)
        groups = polygon_degree_groups(mesh)
        for d, faces, corners, _ in groups:
            grad = _hat_gradients(mesh, faces, corners)[0]                        # (3, d, n)
            for a in (0, 1):
                frame = frames[a].T if len(groups) == 1 else frames[a, faces].T    # (3, n)
                values = grad[0] * frame[0]
                values += grad[1] * frame[1]
                values += grad[2] * frame[2]                                       # (d, n)
                if len(groups) == 1:                                               # rows a F + f, d entries each
                    data[a * nf * d:(a + 1) * nf * d] = values.T.ravel()
                    indices[a * nf * d:(a + 1) * nf * d] = corners.ravel()
                else:
                    at = indptr[a * nf + faces] + np.arange(d)[:, None]            # (d, n)
                    data[at] = values
                    indices[at] = corners.T
        return sp.csr_matrix((data, indices, indptr), shape=(2 * nf, mesh.n_vertices))
    return cached_matrix(mesh, ("polygon_in_plane_gradient_matrix",), compute)


def _symmetrized(L) -> sp.csr_matrix:
    """``(L + L^T) / 2`` of a canonical CSR matrix, exactly symmetric; the pattern kept (zeros too).

    The sums of duplicates in an assembly are not ordered, so ``L[i, j]``
    and ``L[j, i]`` can differ in the last bit. For a structurally
    symmetric ``L`` its CSC arrays are those of ``L^T`` in CSR, on the
    same pattern: one vector sum (``a + b == b + a`` exactly).
    """
    T = L.tocsc()
    if np.array_equal(T.indptr, L.indptr) and np.array_equal(T.indices, L.indices):
        out = sp.csr_matrix(((L.data + T.data) * 0.5, L.indices, L.indptr), shape=L.shape)
        out.has_canonical_format = True
        return out
    return ((L + L.T) * 0.5).tocsr()


def _assemble(rows, cols, vals, shape) -> sp.csr_matrix:
    if not rows:
        return sp.csr_matrix(shape)
    if len(rows) == 1:                                   # one degree: no concatenation (copies)
        return csr_from_coo(vals[0], rows[0], cols[0], shape)
    return csr_from_coo(np.concatenate(vals), np.concatenate(rows), np.concatenate(cols), shape)


def polygon_gradient(mesh, f, method: str = "vectorized") -> np.ndarray:
    """Per-face gradient ``grad f_f = sum_{i in f} f_i grad phi_i`` of vertex values.

    Parameters
    ----------
    mesh : SurfaceMesh
    f : (V,) or (V, k) array_like of float
    method : {"vectorized", "circulation"}

    Returns
    -------
    (F, 3) or (F, 3, k) float64 array
        The mean gradient over each polygon of the function linear along its
        edges (tangent to the best-fit plane); ``a`` itself for ``f = a . x``
        on a planar face with ``a`` in its plane.

    Examples
    --------
    >>> from halfedge import shapes
    >>> mesh = shapes.cube()
    >>> polygon_gradient(mesh, mesh.positions[:, 0])[2].round(12).tolist()      # the face y = -1/2
    [1.0, 0.0, 0.0]
    """
    check_method(method, "polygon_gradient")
    values, squeeze = vertex_function(mesh, f, "polygon_gradient")
    if method == "circulation":
        _check_polygons(mesh, "polygon_gradient")
        grad = np.stack([circulation.polygon_gradient(mesh, values[:, j]) for j in range(values.shape[1])], axis=-1) \
            if values.shape[1] else np.zeros((mesh.n_faces, 3, 0))
    else:
        grad = (polygon_gradient_matrix(mesh) @ values).reshape(mesh.n_faces, 3, values.shape[1])
    return grad[..., 0] if squeeze else grad


# ============================================================ divergence, curl, rotation
def polygon_divergence_matrix(mesh, method: str = "vectorized") -> sp.csr_matrix:
    """(V, 3F) practical's divergence: ``D[i, 3f + c] = -(n_f x (x_prev - x_next))_c``; ``D = -2 G^T A``.

    ``A`` is the (3F, 3F) diagonal of the face areas; ``-D G = 2 sum_f A_f G_f^T G_f``,
    which is ``2 L`` for ``stabilization=0`` (and on triangles). Columns
    ``3 f + c`` match ``U.reshape(-1)``.

    Parameters
    ----------
    mesh : SurfaceMesh
        Any polygon mesh.
    method : {"vectorized", "circulation"}

    Returns
    -------
    (V, 3F) scipy.sparse.csr_matrix
        Cached, read-only buffers; ``divergence_matrix`` on triangles.

    Raises
    ------
    DegenerateGeometryError
        Zero-area polygons (named).

    Examples
    --------
    >>> from halfedge import shapes
    >>> polygon_divergence_matrix(shapes.cube()).shape
    (8, 18)
    """
    check_method(method, "polygon_divergence_matrix")
    _check_polygons(mesh, "polygon_divergence_matrix")

    def vectorized():
        rows, cols, vals = [], [], []
        for d, faces, corners, _ in polygon_degree_groups(mesh):
            grad, area = _hat_gradients(mesh, faces, corners)[:2]             # D = -2 G^T A, entry by entry
            rows.append(np.broadcast_to(corners.T, grad.shape).ravel())
            cols.append(np.broadcast_to(3 * faces + np.arange(3)[:, None, None], grad.shape).ravel())
            vals.append((-2.0 * area * grad).ravel())
        return _assemble(rows, cols, vals, (mesh.n_vertices, 3 * mesh.n_faces))
    compute = vectorized if method == "vectorized" else lambda: circulation.polygon_divergence_matrix(mesh)
    return cached_matrix(mesh, ("polygon_divergence_matrix", method), compute)


def polygon_divergence(mesh, U, method: str = "vectorized") -> np.ndarray:
    """The practical's vertex divergence on polygons: ``div(U)_i = -sum_{f ∋ i} u_f . (n_f x (x_prev - x_next))``.

    Parameters
    ----------
    mesh : SurfaceMesh
    U : (F, 3) or (F, 3, k) array_like of float
    method : {"vectorized", "circulation"}

    Returns
    -------
    (V,) or (V, k) float64 array
        Not divided by any area: twice the weak divergence, ``-2 G^T A U``.
        Positive at sources, negative at sinks.

    Examples
    --------
    >>> from halfedge import shapes
    >>> mesh = shapes.grid(2, 2, quads=True)
    >>> f = -np.sum((mesh.positions - 0.5) ** 2, axis=1)        # a maximum at the centre: a sink
    >>> bool(polygon_divergence(mesh, polygon_gradient(mesh, f))[4] < 0)
    True
    """
    check_method(method, "polygon_divergence")
    values, squeeze = face_vector_field(mesh, U, "polygon_divergence")
    if method == "circulation":
        _check_polygons(mesh, "polygon_divergence")
        out = _columns(lambda u: circulation.polygon_divergence(mesh, u), values, mesh.n_vertices)
    else:
        out = polygon_divergence_matrix(mesh) @ values.reshape(3 * mesh.n_faces, -1)
    return out[:, 0] if squeeze else out


def _columns(compute, values, n) -> np.ndarray:
    if values.shape[2] == 0:
        return np.zeros((n, 0))
    return np.stack([compute(values[:, :, j]) for j in range(values.shape[2])], axis=-1)


def polygon_curl_matrix(mesh, method: str = "vectorized") -> sp.csr_matrix:
    """(V, 3F) vertex curl: ``C[i, 3f + c] = (P_f (x_prev - x_next))_c``, ``P_f = I - n_f n_f^T``.

    ``C = -D R`` with ``R`` the rotation of :func:`polygon_rotate`; on a
    triangle mesh the practical's ``curl_matrix``.

    Parameters
    ----------
    mesh : SurfaceMesh
        Any polygon mesh.
    method : {"vectorized", "circulation"}

    Returns
    -------
    (V, 3F) scipy.sparse.csr_matrix
        Cached, read-only buffers.

    Examples
    --------
    >>> from halfedge import shapes
    >>> polygon_curl_matrix(shapes.cube()).shape
    (8, 18)
    """
    check_method(method, "polygon_curl_matrix")
    _check_polygons(mesh, "polygon_curl_matrix")

    def vectorized():
        rows, cols, vals = [], [], []
        for d, faces, corners, _ in polygon_degree_groups(mesh):
            _, _, normal, _, chord = _hat_gradients(mesh, faces, corners)               # (3, n), (3, d, n)
            tangent = chord - (chord * normal[:, None, :]).sum(axis=0) * normal[:, None, :]
            rows.append(np.broadcast_to(corners.T, tangent.shape).ravel())
            cols.append(np.broadcast_to(3 * faces + np.arange(3)[:, None, None], tangent.shape).ravel())
            vals.append(tangent.ravel())
        return _assemble(rows, cols, vals, (mesh.n_vertices, 3 * mesh.n_faces))
    compute = vectorized if method == "vectorized" else lambda: circulation.polygon_curl_matrix(mesh)
    return cached_matrix(mesh, ("polygon_curl_matrix", method), compute)


def polygon_curl(mesh, U, method: str = "vectorized") -> np.ndarray:
    """The practical's vertex curl on polygons: ``curl(U)_i = sum_{f ∋ i} u_f . P_f (x_prev - x_next)``.

    ``curl(grad f) = 0`` at interior vertices of triangle and quad meshes
    (planar or not); on faces of five or more vertices it is not exact.
    ``curl(U) = -div(Rot U)`` and ``div(U) = curl(Rot U)`` for every ``U``.

    Parameters
    ----------
    mesh : SurfaceMesh
    U : (F, 3) or (F, 3, k) array_like of float
    method : {"vectorized", "circulation"}

    Returns
    -------
    (V,) or (V, k) float64 array

    Examples
    --------
    >>> from halfedge import shapes
    >>> mesh = shapes.torus(6, 4, quads=True)
    >>> f = np.sin(3 * mesh.positions[:, 0])
    >>> bool(abs(polygon_curl(mesh, polygon_gradient(mesh, f))).max() < 1e-12)
    True
    """
    check_method(method, "polygon_curl")
    values, squeeze = face_vector_field(mesh, U, "polygon_curl")
    if method == "circulation":
        _check_polygons(mesh, "polygon_curl")
        out = _columns(lambda u: circulation.polygon_curl(mesh, u), values, mesh.n_vertices)
    else:
        out = polygon_curl_matrix(mesh) @ values.reshape(3 * mesh.n_faces, -1)
    return out[:, 0] if squeeze else out


def polygon_rotate(mesh, U, method: str = "vectorized") -> np.ndarray:
    """``Rot u_f = n_f x u_f``: 90 degrees anticlockwise around the best-fit normal, seen from outside.

    Parameters
    ----------
    mesh : SurfaceMesh
    U : (F, 3) or (F, 3, k) array_like of float
    method : {"vectorized", "circulation"}

    Returns
    -------
    (F, 3) or (F, 3, k) float64 array
        ``Rot Rot u = -u`` for tangent ``u``.

    Examples
    --------
    >>> from halfedge import shapes
    >>> mesh = shapes.grid(1, 1, quads=True)
    >>> polygon_rotate(mesh, [[1.0, 0.0, 0.0]]).tolist()
    [[0.0, 1.0, 0.0]]
    """
    check_method(method, "polygon_rotate")
    values, squeeze = face_vector_field(mesh, U, "polygon_rotate")
    if method == "circulation":
        _check_polygons(mesh, "polygon_rotate")
        out = np.stack([circulation.polygon_rotate(mesh, values[:, :, j]) for j in range(values.shape[2])], axis=-1) \
            if values.shape[2] else np.zeros((mesh.n_faces, 3, 0))
    else:
        out = np.cross(polygon_normals(mesh)[:, :, None], values, axis=1)
    return out[..., 0] if squeeze else out


# ============================================================ Laplacian and mass
def polygon_laplacian(mesh, stabilization: float = 1.0, method: str = "vectorized",
                      kind: str = "de_goes") -> sp.csr_matrix:
    """The weak polygon Laplacian of de Goes, Butts and Desbrun (2020), positive semi-definite.

    Parameters
    ----------
    mesh : SurfaceMesh
        Any polygon mesh (planar or non-planar, convex or not, with boundary).
    stabilization : float
        The paper's ``lambda >= 0`` (default 1, the paper's and
        geometry-central's value): the weight of the edge residuals, which
        control the functions the per-face gradient does not see (e.g. the
        checkerboard ``+1, -1, +1, -1`` on a square). Without it (0) the
        kernel grows on polygons of four or more vertices. It has no effect
        on triangles (their residuals are 0) nor on linear functions of a
        planar face.
    method : {"vectorized", "circulation"}
        numpy over the faces grouped by degree, or
        :func:`halfedge.operators.circulation.polygon_laplacian`, a loop over
        the faces adding each element matrix.
    kind : {"de_goes", "virtual_refinement"}
        ``"de_goes"`` (default): the operator below. ``"virtual_refinement"``:
        Bunge, Herholz, Kazhdan and Botsch (2020), *Polygon Laplacian Made
        Simple*: each polygon is split into the fan of triangles around its
        virtual vertex (:func:`virtual_vertex_weights`), whose value is the
        affine combination ``w . u`` of the corners', and ``L = P^T L_fan P``
        with ``L_fan`` the cotan Laplacian of the fan and ``P`` that
        prolongation (``stabilization`` is not used). Also symmetric positive
        semi-definite with the constants in its kernel (when the fan
        triangles are not degenerate), exact on linear functions of planar
        meshes, the cotan Laplacian on triangles; its weights can be
        negative like the cotan ones.

    Returns
    -------
    (V, V) scipy.sparse.csr_matrix
        ``L = sum_f (A_f G_f^T G_f + lambda R_f^T R_f)`` scattered to the face's
        vertices, ``R_f = D_f - E_f G_f`` the (d, d) matrix of the edge residuals
        ``r_k(u) = (u_{k+1} - u_k) - e_k . grad u`` (the paper's
        ``D_f^T (A_f U_f^T U_f + lambda P_f^T P_f) D_f``). Symmetric, positive
        semi-definite, rows sum to 0, kernel the constants on each component
        (``lambda > 0``); ``(L u)_i = 0`` at interior vertices for linear ``u`` on
        planar meshes; equal to :func:`~halfedge.operators.cotan_laplacian` on
        triangle meshes (to rounding). Entries for every pair of vertices of a
        face (diagonals of quads too). Cached, read-only buffers.

    Raises
    ------
    DegenerateGeometryError
        A face has (near-)zero vector area (the message names it).
    ValueError
        ``stabilization`` negative or not a number.

    Examples
    --------
    >>> from halfedge import shapes
    >>> mesh = shapes.grid(1, 1, quads=True)                     # one unit square
    >>> L = polygon_laplacian(mesh, stabilization=1.0)
    >>> L.toarray().round(6).tolist()[0]
    [1.5, -1.0, -1.0, 0.5]

    The circulation path, for each face ``f`` (see
    :func:`halfedge.operators.circulation.polygon_laplacian_element`)::

        for a, b in corner pairs of f:
            L[a, b] += A_f grad_phi[a] . grad_phi[b] + lambda * sum over edges k of r_k[a] r_k[b]
    """
    check_method(method, "polygon_laplacian")
    if kind not in POLYGON_LAPLACIANS:
        raise ValueError(f"polygon_laplacian: kind must be one of {POLYGON_LAPLACIANS}, got {kind!r}")
    lam = _check_stabilization(stabilization, "polygon_laplacian")
    _check_polygons(mesh, "polygon_laplacian")
    if kind == "virtual_refinement":
        lam = None                                                              # not used: one cache entry

    def vectorized():
        rows, cols, vals = [], [], []
        for d, faces, corners, _ in polygon_degree_groups(mesh):
            K = (_element_laplacians(mesh, faces, corners, lam) if lam is not None   # (d, d, n)
                 else _virtual_refinement_elements(mesh, faces, corners).transpose(1, 2, 0))
            rows.append(np.broadcast_to(corners.T[:, None, :], K.shape).ravel())
            cols.append(np.broadcast_to(corners.T[None, :, :], K.shape).ravel())
            vals.append(K.ravel())
        return _symmetrized(_assemble(rows, cols, vals, (mesh.n_vertices, mesh.n_vertices)))
    if method == "vectorized":
        compute = vectorized
    elif lam is None:
        compute = lambda: circulation.polygon_virtual_refinement_laplacian(mesh)     # noqa: E731
    else:
        compute = lambda: circulation.polygon_laplacian(mesh, lam)                    # noqa: E731
    return cached_matrix(mesh, ("polygon_laplacian", method, kind, lam), compute)


def polygon_mass_matrix(mesh, method: str = "vectorized") -> sp.csr_matrix:
    """(V, V) lumped mass matrix: ``M_ii = sum_{f ∋ i} A_f / d_f`` (``d_f`` the degree of ``f``).

    geometry-central's ``polygonVertexLumpedMassMatrix``; on a triangle mesh
    the practical's barycentric mass (a third of each triangle). Sums to the
    total area ``sum_f A_f`` (the vector areas' lengths). Never raises for
    degeneracy.

    Parameters
    ----------
    mesh : SurfaceMesh
        Any polygon mesh.
    method : {"vectorized", "circulation"}

    Returns
    -------
    (V, V) scipy.sparse.csr_matrix
        Diagonal, non-negative; cached, read-only buffers.

    Examples
    --------
    >>> from halfedge import shapes
    >>> polygon_mass_matrix(shapes.grid(1, 1, quads=True)).diagonal().tolist()
    [0.25, 0.25, 0.25, 0.25]
    """
    check_method(method, "polygon_mass_matrix")

    def vectorized():
        area = polygon_areas(mesh)
        m = np.zeros(mesh.n_vertices)
        for d, faces, corners, _ in polygon_degree_groups(mesh):
            m += np.bincount(corners.ravel(), np.repeat(area[faces] / d, d), minlength=mesh.n_vertices)
        n = mesh.n_vertices
        index = np.int32 if n < 2 ** 31 - 1 else np.int64          # scipy's own choice: no conversion
        return sp.csr_matrix((m, np.arange(n, dtype=index), np.arange(n + 1, dtype=index)), shape=(n, n))
    compute = vectorized if method == "vectorized" else lambda: circulation.polygon_mass_matrix(mesh)
    return cached_matrix(mesh, ("polygon_mass_matrix", method), compute)


def check_polygon_mass(kind: str, caller: str) -> None:
    """Raise a clear error for a mass kind the polygon operators do not have (only the lumped ``"barycentric"``)."""
    if kind != "barycentric":
        raise MeshError(f"{caller}: on a polygon mesh the mass matrix is the lumped one (polygon_mass_matrix, "
                        f"the barycentric mass of triangles); mass={kind!r} needs triangles "
                        f"(use mesh.triangulated())")
