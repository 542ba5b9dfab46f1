"""Subdivision surfaces: Loop, Catmull-Clark and sqrt(3), each as a sparse subdivision matrix.

Every scheme here is linear: one level maps the positions ``X`` (V, 3) to
``S @ X`` for a sparse *subdivision matrix* ``S`` (V', V) whose rows are the
scheme's stencils, and the new faces depend on the connectivity only. So each
level is: the stencils (``*_matrix``), the new face list, and ``S`` applied to
the positions and to every float vertex attribute (other dtypes take the row
of the vertex with the largest weight; each new face takes its parent face's
row; see :mod:`halfedge.modeling.carry`).

Each matrix exists twice, as everywhere in pyhalfedge: ``method="vectorized"``
(default) assembles it from the halfedge arrays in numpy; ``method="circulation"``
walks every vertex's one-ring and every edge's two faces with the circulators
and writes the stencil exactly as the papers draw it. The tests hold the two
equal.

Numbering (all schemes): the input vertices keep their ids ``0 .. V-1``; the
vertex of edge ``e`` is ``V + e`` (edges numbered as in the input mesh: by first
appearance in the face list, the order libigl and OpenMesh use); face points
come after the edge points.

=========================  =================================  ======================  =============
scheme                     V'                                 F'                      input
=========================  =================================  ======================  =============
:func:`loop_subdivide`     V + E                              4 F                     triangles
:func:`catmull_clark`      V + E + F                          sum of face sizes       any polygons
:func:`sqrt3_subdivide`    V + F (closed)                     3 F (closed)            triangles
=========================  =================================  ======================  =============

>>> from halfedge import shapes
>>> from halfedge.modeling import loop_subdivide
>>> mesh = loop_subdivide(shapes.icosphere(0), levels=2)
>>> mesh.n_vertices, mesh.n_faces, mesh.euler_characteristic()
(162, 320, 2)
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..errors import MeshError
from ..mesh import SurfaceMesh
from .carry import carry_face_data, carry_vertex_data

__all__ = [
    "loop_subdivide",
    "loop_matrix",
    "catmull_clark",
    "catmull_clark_matrix",
    "sqrt3_subdivide",
    "sqrt3_matrix",
    "LOOP_WEIGHTS",
]

#: The two choices of Loop's vertex weight ``beta(n)`` (``weights=``).
LOOP_WEIGHTS = ("warren", "loop")

METHODS = ("vectorized", "circulation")


# ============================================================== checks and helpers
def _check_levels(levels) -> int:
    try:
        value = int(levels)
    except (TypeError, ValueError):
        raise MeshError(f"levels must be an integer >= 0, got {levels!r}") from None
    if value != levels or value < 0:
        raise MeshError(f"levels must be an integer >= 0, got {levels!r}")
    return value


def _check_method(method: str, what: str) -> str:
    if method not in METHODS:
        raise MeshError(f"{what}: method must be one of {', '.join(METHODS)}, got {method!r}")
    return method


def _check_input(mesh, what: str, triangles: bool) -> None:
    if not isinstance(mesh, SurfaceMesh):
        raise MeshError(f"{what} needs a halfedge.SurfaceMesh, got {type(mesh).__name__}")
    if mesh.has_garbage():
        raise MeshError(f"{what}: the mesh has deleted elements; call mesh.garbage_collection() first")
    if mesh.n_faces == 0:
        raise MeshError(f"{what}: the mesh has no faces ({mesh.n_vertices} vertices): nothing to subdivide")
    if triangles:
        mesh.require_triangles(what)


def loop_beta(n, weights: str = "warren"):
    """Loop's weight ``beta(n)`` of each neighbour of an interior vertex of valence ``n``.

    ``"warren"`` (libigl's and OpenMesh's choice, Warren 1995): ``3 / 16`` for
    ``n = 3``, else ``3 / (8 n)``. ``"loop"`` (Loop 1987):
    ``(5/8 - (3/8 + cos(2 pi / n) / 4)^2) / n``. The vertex keeps
    ``1 - n beta``. Both give the same limit surface class (C2 away from
    extraordinary vertices); they agree to within 0.02 for every ``n``.

    >>> float(loop_beta(6)), float(loop_beta(6, "loop"))
    (0.0625, 0.0625)
    """
    n = np.asarray(n, dtype=np.float64)
    with np.errstate(divide="ignore", invalid="ignore"):
        if weights == "warren":
            return np.where(n == 3, 3.0 / 16.0, 3.0 / (8.0 * n))
        if weights == "loop":
            return (5.0 / 8.0 - (3.0 / 8.0 + np.cos(2.0 * np.pi / n) / 4.0) ** 2) / n
    raise MeshError(f"loop weights must be one of {', '.join(LOOP_WEIGHTS)}, got {weights!r}")


def sqrt3_alpha(n):
    """Kobbelt's relaxation weight ``alpha(n) = (4 - 2 cos(2 pi / n)) / 9`` of sqrt(3) subdivision.

    An old interior vertex of valence ``n`` moves to
    ``(1 - alpha) p + alpha / n * sum(ring)``.

    >>> round(float(sqrt3_alpha(6)), 12)
    0.333333333333
    """
    n = np.asarray(n, dtype=np.float64)
    return (4.0 - 2.0 * np.cos(2.0 * np.pi / n)) / 9.0


def _matrix(rows, cols, vals, shape) -> sp.csr_matrix:
    S = sp.coo_matrix((np.asarray(vals, dtype=np.float64), (np.asarray(rows, dtype=np.int64),
                                                           np.asarray(cols, dtype=np.int64))), shape=shape)
    S = S.tocsr()
    S.sum_duplicates()
    S.sort_indices()
    return S


def _subdivided(mesh, S, faces, parent) -> SurfaceMesh:
    """The mesh ``(S @ X, faces)`` with the input's vertex and face attributes carried."""
    positions = np.asarray(S @ np.asarray(mesh.positions))
    out = SurfaceMesh(positions, faces)
    carry_vertex_data(mesh, out, S)
    carry_face_data(mesh, out, parent)
    return out


def _halfedge_arrays(mesh):
    """tail, tip, face, next, prev as plain arrays (read once per level)."""
    return (np.asarray(mesh.halfedge_tail), np.asarray(mesh.halfedge_tip), np.asarray(mesh.halfedge_face),
            np.asarray(mesh.halfedge_next), np.asarray(mesh.halfedge_prev))


# ============================================================== Loop
def loop_faces(mesh) -> np.ndarray:
    """(4F, 3) int64: the faces of one Loop (or midpoint) level, in libigl's order.

    Face ``f = (v0, v1, v2)`` with edge points ``m_i = V + e_i`` (``e_i`` the
    edge from ``v_i`` to ``v_{i+1}``, ``mesh.fe_indices()[f, i]``) becomes the
    faces ``4f .. 4f+3``: ``(v0, m0, m2), (v1, m1, m0), (m0, m1, m2), (m1, v2, m2)``,
    exactly the faces ``igl.loop`` returns. All keep the parent's orientation.
    """
    fv = np.asarray(mesh.fv_indices(), dtype=np.int64)
    m = np.asarray(mesh.fe_indices(), dtype=np.int64) + mesh.n_vertices
    v0, v1, v2 = fv[:, 0], fv[:, 1], fv[:, 2]
    m0, m1, m2 = m[:, 0], m[:, 1], m[:, 2]
    return np.stack([np.stack([v0, m0, m2], 1), np.stack([v1, m1, m0], 1),
                     np.stack([m0, m1, m2], 1), np.stack([m1, v2, m2], 1)], axis=1).reshape(-1, 3)


def _loop_matrix_vectorized(mesh, weights: str) -> sp.csr_matrix:
    n_v, n_e = mesh.n_vertices, mesh.n_edges
    tail, tip, face, nxt, _prev = _halfedge_arrays(mesh)
    rows, cols, vals = [], [], []
    # --- edge points: 3/8 of each end, 1/8 of each opposite corner; the midpoint on the boundary
    a, b = tail[0::2], tip[0::2]
    boundary_edge = (face[0::2] < 0) | (face[1::2] < 0)
    opposite = tip[nxt]                         # tip(next(h)): the corner opposite h in its face
    edge_rows = n_v + np.arange(n_e)
    end_weight = np.where(boundary_edge, 0.5, 3.0 / 8.0)
    rows += [edge_rows, edge_rows]
    cols += [a, b]
    vals += [end_weight, end_weight]
    inner = np.flatnonzero(~boundary_edge)
    rows += [edge_rows[inner], edge_rows[inner]]
    cols += [opposite[2 * inner], opposite[2 * inner + 1]]
    vals += [np.full(inner.size, 1.0 / 8.0)] * 2
    # --- vertex points: beta(n) per neighbour of an interior vertex; 3/4, 1/8, 1/8 on the boundary
    on_boundary = np.asarray(mesh.boundary_vertex_mask())
    degree = np.asarray(mesh.vertex_degrees())
    beta = np.where(degree > 0, loop_beta(np.maximum(degree, 1), weights), 0.0)
    interior_out = np.flatnonzero(~on_boundary[tail])          # halfedges leaving interior vertices
    rows.append(tail[interior_out])
    cols.append(tip[interior_out])
    vals.append(beta[tail[interior_out]])
    boundary_h = np.flatnonzero(face < 0)                      # boundary halfedge a -> b: neighbours a, b
    rows += [tail[boundary_h], tip[boundary_h]]
    cols += [tip[boundary_h], tail[boundary_h]]
    vals += [np.full(boundary_h.size, 1.0 / 8.0)] * 2
    keep = np.where(on_boundary, 3.0 / 4.0, 1.0 - degree * beta)
    rows.append(np.arange(n_v))
    cols.append(np.arange(n_v))
    vals.append(keep)
    return _matrix(np.concatenate(rows), np.concatenate(cols), np.concatenate(vals), (n_v + n_e, n_v))


def _loop_matrix_circulation(mesh, weights: str) -> sp.csr_matrix:
    """Loop's stencils, one vertex and one edge at a time, read off the circulators."""
    n_v = mesh.n_vertices
    triplets = []
    for v in range(n_v):
        ring = list(mesh.adjacent_vertices(v))
        if not ring:                                    # isolated: stays
            triplets.append((v, v, 1.0))
        elif mesh.is_boundary_vertex(v):                # the two boundary neighbours are first and last
            triplets += [(v, v, 3 / 4), (v, ring[0], 1 / 8), (v, ring[-1], 1 / 8)]
        else:
            n = len(ring)
            beta = float(loop_beta(n, weights))
            triplets.append((v, v, 1.0 - n * beta))
            triplets += [(v, w, beta) for w in ring]
    for e in range(mesh.n_edges):
        h = mesh.halfedge_of_edge(e)
        a, b = mesh.tail(h), mesh.tip(h)
        row = n_v + e
        if mesh.is_boundary_edge(e):
            triplets += [(row, a, 1 / 2), (row, b, 1 / 2)]
        else:
            c = mesh.tip(mesh.next(h))                  # corner opposite a -> b
            d = mesh.tip(mesh.next(mesh.twin(h)))       # corner opposite b -> a
            triplets += [(row, a, 3 / 8), (row, b, 3 / 8), (row, c, 1 / 8), (row, d, 1 / 8)]
    rows, cols, vals = zip(*triplets)
    return _matrix(rows, cols, vals, (n_v + mesh.n_edges, n_v))


def loop_matrix(mesh, *, weights: str = "warren", method: str = "vectorized", return_faces: bool = False):
    """Loop's subdivision matrix ``S``: one level of :func:`loop_subdivide` is ``X' = S @ X``.

    The matrix ``igl::loop(n_verts, F, S, NF)`` returns (the same rows, to
    rounding, and the same new faces with ``return_faces=True``).

    Stencils (Loop 1987; the boundary rules of Hoppe et al. 1994, as libigl):

    * vertex ``v`` (row ``v``), interior of valence ``n``:
      ``(1 - n beta(n)) x_v + beta(n) sum(ring)``, :func:`loop_beta`;
      on the boundary: ``3/4 x_v + 1/8 (x_a + x_b)``, ``a, b`` its two boundary
      neighbours; an isolated vertex stays;
    * edge ``e = (a, b)`` (row ``V + e``), interior: ``3/8 (x_a + x_b) + 1/8 (x_c + x_d)``,
      ``c, d`` the corners opposite; boundary: ``1/2 (x_a + x_b)``.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh with at least one face.
    weights : {"warren", "loop"}
        ``beta(n)``: Warren's (default, as libigl) or Loop's original.
    method : {"vectorized", "circulation"}
    return_faces : bool
        Also return the (4F, 3) new faces (:func:`loop_faces`).

    Returns
    -------
    S : (V + E, V) scipy.sparse.csr_matrix
        Rows sum to 1; entries are non-negative.
    faces : (4F, 3) int64 array, if ``return_faces``

    Examples
    --------
    >>> from halfedge import shapes
    >>> S = loop_matrix(shapes.tetrahedron())
    >>> S.shape, bool(abs(S.sum(axis=1) - 1).max() < 1e-15)
    ((10, 4), True)
    """
    _check_input(mesh, "loop_matrix", triangles=True)
    _check_method(method, "loop_matrix")
    loop_beta(3, weights)                         # validates the name
    S = (_loop_matrix_vectorized if method == "vectorized" else _loop_matrix_circulation)(mesh, weights)
    return (S, loop_faces(mesh)) if return_faces else S


def loop_subdivide(mesh, levels: int = 1, *, weights: str = "warren", method: str = "vectorized") -> SurfaceMesh:
    """Loop subdivision (Loop 1987): every triangle split 1-to-4, positions smoothed by :func:`loop_matrix`.

    Equal to ``igl.loop(V, F, levels)`` vertex for vertex and face for face
    (``tests/test_modeling_subdivision.py``, to 1e-12), on closed meshes and
    with boundary: libigl uses the same cubic B-spline boundary rules
    (boundary vertices ``3/4, 1/8, 1/8`` of their two boundary neighbours,
    boundary edge points the midpoints; interior stencils unchanged next to
    the boundary). With ``weights="loop"`` the interior vertex weight is
    Loop's original ``beta``, which libigl does not offer.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh (any genus, with or without boundary), at least one face.
    levels : int
        Number of levels (0 returns a copy).
    weights : {"warren", "loop"}
        See :func:`loop_beta`.
    method : {"vectorized", "circulation"}
        How the stencils are assembled (same result).

    Returns
    -------
    SurfaceMesh
        A new mesh, per level ``V' = V + E``, ``F' = 4 F``, ``E' = 2E + 3F``,
        same Euler characteristic and boundary loops. Input vertices keep
        their ids; edge ``e``'s vertex is ``V + e``; face ``f`` becomes faces
        ``4f .. 4f+3`` (:func:`loop_faces`). ``vertex_data`` goes through ``S``
        (floats) or the largest weight (other dtypes); children take their
        parent's ``face_data`` row.

    Raises
    ------
    MeshError
        No faces, a bad ``levels`` or option.
    NotATriangleMeshError
        A face is not a triangle.

    Examples
    --------
    >>> from halfedge import shapes
    >>> fine = loop_subdivide(shapes.tetrahedron(), levels=3)
    >>> fine.n_vertices, fine.n_faces
    (130, 256)
    """
    levels = _check_levels(levels)
    _check_input(mesh, "loop_subdivide", triangles=True)
    _check_method(method, "loop_subdivide")
    loop_beta(3, weights)
    out = _copy(mesh)
    for _ in range(levels):
        S, faces = loop_matrix(out, weights=weights, method=method, return_faces=True)
        out = _subdivided(out, S, faces, np.repeat(np.arange(out.n_faces), 4))
    return out


def _copy(mesh) -> SurfaceMesh:
    """A new mesh with the same elements and attributes."""
    out = SurfaceMesh(np.asarray(mesh.positions), mesh.fv_indices(), padding=-1)
    carry_vertex_data(mesh, out, sp.identity(mesh.n_vertices, format="csr"))
    carry_face_data(mesh, out, np.arange(mesh.n_faces))
    return out


# ============================================================== Catmull-Clark
def _corner_halfedges(mesh) -> np.ndarray:
    """(C,) the halfedge leaving each corner, face by face in the faces' own vertex order."""
    fh = np.asarray(mesh.fh_indices(), dtype=np.int64)
    return fh[fh >= 0] if fh.ndim == 2 else fh.reshape(-1)


def catmull_clark_faces(mesh) -> tuple[np.ndarray, np.ndarray]:
    """(C, 4) quads of one Catmull-Clark level and (C,) their parent faces.

    Corner ``i`` of face ``f`` (halfedge ``h`` from ``v_i`` to ``v_{i+1}``, ``p``
    the previous one) becomes the quad ``(v_i, V + edge(h), V + E + f, V + edge(p))``;
    quads are listed face by face, corners in the face's order.
    """
    n_v, n_e = mesh.n_vertices, mesh.n_edges
    corners = _corner_halfedges(mesh)
    tail, _tip, face, _nxt, prev = _halfedge_arrays(mesh)
    f = face[corners]
    quads = np.stack([tail[corners], n_v + corners // 2, n_v + n_e + f, n_v + prev[corners] // 2], axis=1)
    return quads, f


def _catmull_clark_matrix_vectorized(mesh) -> sp.csr_matrix:
    n_v, n_e, n_f = mesh.n_vertices, mesh.n_edges, mesh.n_faces
    tail, tip, face, _nxt, _prev = _halfedge_arrays(mesh)
    corners = _corner_halfedges(mesh)
    sizes = np.asarray(mesh.face_sizes(), dtype=np.float64)
    # face points: the centroids, P (F, V)
    P = _matrix(face[corners], tail[corners], 1.0 / sizes[face[corners]], (n_f, n_v))
    # edge points: (a + b + f0 + f1) / 4 inside, the midpoint on the boundary
    a, b = tail[0::2], tip[0::2]
    f0, f1 = face[0::2], face[1::2]
    boundary_edge = (f0 < 0) | (f1 < 0)
    end = np.where(boundary_edge, 0.5, 0.25)
    inner = np.flatnonzero(~boundary_edge)
    edge_v = _matrix(np.r_[np.arange(n_e), np.arange(n_e)], np.r_[a, b], np.r_[end, end], (n_e, n_v))
    edge_f = _matrix(np.r_[inner, inner], np.r_[f0[inner], f1[inner]], np.full(2 * inner.size, 0.25), (n_e, n_f))
    # vertex points, interior of valence n: ((n - 2) x + mean(ring) + mean(face points)) / n ... in weights:
    # (n - 2)/n x_v + 1/n^2 sum(ring) + 1/n^2 sum(face points); boundary: 3/4 x + 1/8 (x_a + x_b)
    on_boundary = np.asarray(mesh.boundary_vertex_mask())
    n = np.asarray(mesh.vertex_degrees(), dtype=np.float64)
    out = np.flatnonzero(~on_boundary[tail])             # halfedges leaving interior vertices (all have a face)
    w = 1.0 / n[tail[out]] ** 2
    bh = np.flatnonzero(face < 0)
    with np.errstate(divide="ignore", invalid="ignore"):
        keep = np.where(on_boundary, 0.75, np.where(n > 0, (n - 2.0) / n, 1.0))
    vert_v = _matrix(np.r_[tail[out], tail[bh], tip[bh], np.arange(n_v)],
                     np.r_[tip[out], tip[bh], tail[bh], np.arange(n_v)],
                     np.r_[w, np.full(2 * bh.size, 0.125), keep], (n_v, n_v))
    vert_f = _matrix(tail[out], face[out], w, (n_v, n_f))
    return sp.vstack([vert_v + vert_f @ P, edge_v + edge_f @ P, P], format="csr")


def _catmull_clark_matrix_circulation(mesh) -> sp.csr_matrix:
    """Catmull-Clark's stencils read off the circulators, one element at a time."""
    n_v, n_e = mesh.n_vertices, mesh.n_edges
    triplets = []

    def face_point(row, f, weight):                    # weight * centroid of face f
        corners = list(mesh.face_vertices(f))
        triplets.extend((row, c, weight / len(corners)) for c in corners)

    for v in range(n_v):
        ring = list(mesh.adjacent_vertices(v))
        if not ring:
            triplets.append((v, v, 1.0))
        elif mesh.is_boundary_vertex(v):
            triplets += [(v, v, 3 / 4), (v, ring[0], 1 / 8), (v, ring[-1], 1 / 8)]
        else:
            n = len(ring)
            # (Q + 2 R + (n - 3) x_v) / n, Q the mean face point, R the mean edge midpoint
            triplets.append((v, v, (n - 3) / n))
            for w in ring:                              # 2 R / n = sum((x_v + x_w) / 2) * 2 / n^2
                triplets += [(v, v, 1 / n ** 2), (v, w, 1 / n ** 2)]
            for f in mesh.adjacent_faces(v):            # Q / n
                face_point(v, f, 1 / n ** 2)
    for e in range(n_e):
        h = mesh.halfedge_of_edge(e)
        a, b = mesh.tail(h), mesh.tip(h)
        row = n_v + e
        if mesh.is_boundary_edge(e):
            triplets += [(row, a, 1 / 2), (row, b, 1 / 2)]
        else:                                           # (x_a + x_b + F_left + F_right) / 4
            triplets += [(row, a, 1 / 4), (row, b, 1 / 4)]
            face_point(row, mesh.face(h), 1 / 4)
            face_point(row, mesh.face(mesh.twin(h)), 1 / 4)
    for f in range(mesh.n_faces):
        face_point(n_v + n_e + f, f, 1.0)
    rows, cols, vals = zip(*triplets)
    return _matrix(rows, cols, vals, (n_v + n_e + mesh.n_faces, n_v))


def catmull_clark_matrix(mesh, *, method: str = "vectorized", return_faces: bool = False):
    """Catmull-Clark's subdivision matrix ``S`` (V + E + F, V): one level is ``X' = S @ X``.

    Stencils (Catmull and Clark 1978; boundary as cubic B-spline curves):

    * face point (row ``V + E + f``): the centroid of face ``f``;
    * edge point (row ``V + e``), interior: ``(x_a + x_b + F_left + F_right) / 4``;
      boundary: the midpoint;
    * vertex point, interior of valence ``n``: ``(Q + 2 R + (n - 3) x_v) / n``
      with ``Q`` the mean of the adjacent face points and ``R`` the mean of the
      incident edge midpoints; boundary: ``3/4 x_v + 1/8 (x_a + x_b)`` with its
      two boundary neighbours (corners are smoothed too: no sharp-corner rule).

    Returns ``S`` (csr, rows sum to 1), and with ``return_faces=True`` also the
    (C, 4) quads and their (C,) parent faces (:func:`catmull_clark_faces`).

    Examples
    --------
    >>> from halfedge import shapes
    >>> S, quads, parent = catmull_clark_matrix(shapes.cube(), return_faces=True)
    >>> S.shape, quads.shape, bool(np.allclose(S.sum(axis=1), 1.0, rtol=0, atol=1e-12))
    ((26, 8), (24, 4), True)
    """
    _check_input(mesh, "catmull_clark_matrix", triangles=False)
    _check_method(method, "catmull_clark_matrix")
    build = _catmull_clark_matrix_vectorized if method == "vectorized" else _catmull_clark_matrix_circulation
    S = build(mesh)
    return (S, *catmull_clark_faces(mesh)) if return_faces else S


def catmull_clark(mesh, levels: int = 1, *, method: str = "vectorized") -> SurfaceMesh:
    """Catmull-Clark subdivision: any polygon mesh in, a quad mesh out.

    Each level splits a k-gon into k quads around its face point
    (:func:`catmull_clark_matrix` gives the stencils). Equal to PyGEL3D's
    ``hmesh.cc_subdivide`` on closed meshes (same positions; the tests match
    them up by position since the numbering differs).

    Parameters
    ----------
    mesh : SurfaceMesh
        Any faces (triangles, quads, mixed polygons), with or without boundary.
    levels : int
        Number of levels (0 returns a copy).
    method : {"vectorized", "circulation"}

    Returns
    -------
    SurfaceMesh
        A new all-quad mesh (for ``levels >= 1``): per level ``V' = V + E + F``,
        ``F' = sum of the face sizes``, ``E' = 2E + sum of the face sizes``;
        same Euler characteristic. Input vertices keep their ids, the point
        of edge ``e`` is ``V + e``, the point of face ``f`` is ``V + E + f``;
        quads are listed face by face (:func:`catmull_clark_faces`).
        Attributes follow as in :func:`loop_subdivide`.

    Raises
    ------
    MeshError
        The mesh has no faces (an empty mesh), a bad ``levels``.

    Examples
    --------
    >>> from halfedge import shapes
    >>> cube = catmull_clark(shapes.cube(), levels=2)
    >>> cube.n_vertices, cube.n_faces, set(cube.face_sizes().tolist())
    (98, 96, {4})
    """
    levels = _check_levels(levels)
    _check_input(mesh, "catmull_clark", triangles=False)
    _check_method(method, "catmull_clark")
    out = _copy(mesh)
    for _ in range(levels):
        S, quads, parent = catmull_clark_matrix(out, method=method, return_faces=True)
        out = _subdivided(out, S, quads, parent)
    return out


# ============================================================== sqrt(3)
def _sqrt3_layout(mesh, trisect_boundary: bool):
    """Which faces get a centre vertex, the new vertices' ids, and the boundary edges to trisect."""
    tail, tip, face, _nxt, _prev = _halfedge_arrays(mesh)
    n_v, n_f = mesh.n_vertices, mesh.n_faces
    boundary_side = np.flatnonzero((face >= 0) & (face[np.arange(face.size) ^ 1] < 0))   # interior h, boundary twin
    centred = np.ones(n_f, dtype=bool)
    if trisect_boundary:
        per_face = np.bincount(face[boundary_side], minlength=n_f)
        if (per_face > 1).any():
            f = int(np.flatnonzero(per_face > 1)[0])
            raise MeshError(f"sqrt(3) boundary trisection needs at most one boundary edge per face, but face {f} "
                            f"has {int(per_face[f])} (a level without trisection comes first)")
        centred[face[boundary_side]] = False           # boundary faces are trisected instead
    centre = np.full(n_f, -1, dtype=np.int64)
    centre[centred] = n_v + np.arange(int(centred.sum()))
    n_centres = int(centred.sum())
    if trisect_boundary:
        first = n_v + n_centres + 2 * np.arange(boundary_side.size)      # x near tail(h), then y near tip(h)
    else:
        first = np.zeros(0, dtype=np.int64)
        boundary_side = boundary_side[:0]
    return centred, centre, boundary_side, first, n_v + n_centres + 2 * boundary_side.size


def sqrt3_faces(mesh, trisect_boundary: bool = False) -> tuple[np.ndarray, np.ndarray]:
    """(F', 3) faces of one sqrt(3) level and their (F',) parent faces.

    Every face ``f`` with a centre ``c_f`` is split 1-to-3 and every old
    interior edge between two centred faces is flipped, so each interior
    halfedge ``h`` (in face ``f``, twin in ``g``) gives the triangle
    ``(tail(h), c_g, c_f)`` (parent ``f``). An edge next to a face without a
    centre, or on the boundary, is not flipped: ``(tail(h), tip(h), c_f)``.
    With ``trisect_boundary`` the faces along the boundary get no centre; their
    boundary edge ``a -> b`` is cut in three at ``x, y`` and the face ``(a, b, m)``
    becomes ``(a, x, m), (x, y, m), (y, b, m)``. Triangles are listed by
    halfedge, then the trisected faces'.
    """
    tail, tip, face, nxt, _prev = _halfedge_arrays(mesh)
    centred, centre, boundary_side, first, _n = _sqrt3_layout(mesh, trisect_boundary)
    h = np.flatnonzero(face >= 0)
    h = h[centred[face[h]]]                                 # halfedges of centred faces
    f = face[h]
    g = face[h ^ 1]
    flipped = (g >= 0) & centred[np.maximum(g, 0)]
    tris = np.stack([tail[h], tip[h], centre[f]], axis=1)
    tris[flipped, 1] = centre[g[flipped]]
    parent = f
    if boundary_side.size:
        a, b = tail[boundary_side], tip[boundary_side]
        m = tip[nxt[boundary_side]]
        x, y = first, first + 1
        trisected = np.stack([np.stack([a, x, m], 1), np.stack([x, y, m], 1), np.stack([y, b, m], 1)],
                             axis=1).reshape(-1, 3)
        tris = np.vstack([tris, trisected])
        parent = np.concatenate([parent, np.repeat(face[boundary_side], 3)])
    return tris, parent


def _sqrt3_matrix_vectorized(mesh, trisect_boundary: bool) -> sp.csr_matrix:
    tail, tip, face, nxt, prev = _halfedge_arrays(mesh)
    n_v = mesh.n_vertices
    centred, centre, boundary_side, first, n_new = _sqrt3_layout(mesh, trisect_boundary)
    rows, cols, vals = [], [], []
    # centres: the centroids
    corner_h = np.flatnonzero(face >= 0)
    corner_h = corner_h[centred[face[corner_h]]]
    rows.append(centre[face[corner_h]])
    cols.append(tail[corner_h])
    vals.append(np.full(corner_h.size, 1.0 / 3.0))
    # old interior vertices: (1 - alpha) x + alpha / n sum(ring)
    on_boundary = np.asarray(mesh.boundary_vertex_mask())
    n = np.asarray(mesh.vertex_degrees(), dtype=np.float64)
    alpha = np.where(n > 0, sqrt3_alpha(np.maximum(n, 1)), 0.0)
    out = np.flatnonzero(~on_boundary[tail])
    rows.append(tail[out])
    cols.append(tip[out])
    vals.append((alpha / np.maximum(n, 1))[tail[out]])
    if trisect_boundary:
        # old boundary vertices (4, 19, 4) / 27; new ones (1, 16, 10) / 27 and (10, 16, 1) / 27
        bh = np.flatnonzero(face < 0)
        rows += [tail[bh], tip[bh]]
        cols += [tip[bh], tail[bh]]
        vals += [np.full(bh.size, 4.0 / 27.0)] * 2
        keep = np.where(on_boundary, 19.0 / 27.0, 1.0 - alpha)
        a, b = tail[boundary_side], tip[boundary_side]
        g = boundary_side ^ 1                           # the boundary halfedge b -> a
        before_a = tip[nxt[g]]                          # a's other boundary neighbour
        after_b = tail[prev[g]]                         # b's other boundary neighbour
        x, y = first, first + 1
        rows += [x, x, x, y, y, y]
        cols += [before_a, a, b, a, b, after_b]
        vals += [np.full(a.size, w / 27.0) for w in (1.0, 16.0, 10.0, 10.0, 16.0, 1.0)]
    else:
        keep = np.where(on_boundary, 1.0, 1.0 - alpha)
    rows.append(np.arange(n_v))
    cols.append(np.arange(n_v))
    vals.append(keep)
    return _matrix(np.concatenate(rows), np.concatenate(cols), np.concatenate(vals), (n_new, n_v))


def _sqrt3_matrix_circulation(mesh, trisect_boundary: bool) -> sp.csr_matrix:
    """Kobbelt's stencils read off the circulators."""
    n_v = mesh.n_vertices
    centred, centre, boundary_side, first, n_new = _sqrt3_layout(mesh, trisect_boundary)
    triplets = []
    for v in range(n_v):
        ring = list(mesh.adjacent_vertices(v))
        if not ring:
            triplets.append((v, v, 1.0))
        elif mesh.is_boundary_vertex(v):
            if trisect_boundary:                        # ternary cubic B-spline: (4, 19, 4) / 27
                triplets += [(v, v, 19 / 27), (v, ring[0], 4 / 27), (v, ring[-1], 4 / 27)]
            else:                                       # boundary vertices stay in the untrisecting levels
                triplets.append((v, v, 1.0))
        else:
            alpha = float(sqrt3_alpha(len(ring)))
            triplets.append((v, v, 1.0 - alpha))
            triplets += [(v, w, alpha / len(ring)) for w in ring]
    for f in range(mesh.n_faces):
        if centred[f]:
            triplets += [(int(centre[f]), c, 1 / 3) for c in mesh.face_vertices(f)]
    for k, h in enumerate(boundary_side.tolist()):
        a, b = mesh.tail(h), mesh.tip(h)
        g = mesh.twin(h)                                # boundary halfedge b -> a
        before_a = mesh.tip(mesh.next(g))
        after_b = mesh.tail(mesh.prev(g))
        x, y = int(first[k]), int(first[k]) + 1
        triplets += [(x, before_a, 1 / 27), (x, a, 16 / 27), (x, b, 10 / 27),
                     (y, a, 10 / 27), (y, b, 16 / 27), (y, after_b, 1 / 27)]
    rows, cols, vals = zip(*triplets)
    return _matrix(rows, cols, vals, (n_new, n_v))


def sqrt3_matrix(mesh, *, trisect_boundary: bool = False, method: str = "vectorized", return_faces: bool = False):
    """Kobbelt's sqrt(3) subdivision matrix ``S``: one level is ``X' = S @ X``.

    Stencils (Kobbelt 2000):

    * new vertex of face ``f``: its centroid;
    * old interior vertex of valence ``n``: ``(1 - alpha) x + alpha / n sum(ring)``,
      :func:`sqrt3_alpha`;
    * old boundary vertex: stays (``trisect_boundary=False``), or
      ``(4 x_a + 19 x + 4 x_b) / 27`` when the boundary is trisected, the new
      boundary points of edge ``a -> b`` being ``(x_a' + 16 x_a + 10 x_b) / 27``
      and ``(10 x_a + 16 x_b + x_b') / 27`` (``a'``, ``b'`` the next boundary
      vertices outwards): the ternary cubic B-spline, Kobbelt's boundary rule.

    Returns ``S`` (csr, (V', V), rows sum to 1) and with ``return_faces=True``
    also the faces and parents of :func:`sqrt3_faces`.

    Examples
    --------
    >>> from halfedge import shapes
    >>> S = sqrt3_matrix(shapes.icosphere(0))
    >>> S.shape
    (32, 12)
    >>> S[12].data.round(6).tolist()          # row V + 0: the centre of face 0 is its centroid
    [0.333333, 0.333333, 0.333333]
    """
    _check_input(mesh, "sqrt3_matrix", triangles=True)
    _check_method(method, "sqrt3_matrix")
    build = _sqrt3_matrix_vectorized if method == "vectorized" else _sqrt3_matrix_circulation
    S = build(mesh, bool(trisect_boundary))
    return (S, *sqrt3_faces(mesh, bool(trisect_boundary))) if return_faces else S


def sqrt3_subdivide(mesh, levels: int = 1, *, method: str = "vectorized") -> SurfaceMesh:
    """Kobbelt's sqrt(3) subdivision: a centre in every triangle, old edges flipped, old vertices relaxed.

    Two levels make a 1-to-9 split (a triadic refinement); the relaxation
    is :func:`sqrt3_matrix`. Boundary (Kobbelt 2000, section 4): in the odd
    levels (1st, 3rd, ... counted from this call's input) boundary edges are
    not flipped and boundary vertices stay; in the even levels the faces
    along the boundary are not centred, their boundary edge is trisected and
    the boundary polygon refined by the ternary cubic B-spline stencil. So the
    boundary takes two levels to be refined once: ``sqrt3_subdivide(m, 2)``
    differs from two calls with ``levels=1`` on meshes with boundary (the
    same on closed meshes).

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh with at least one face.
    levels : int
        Number of levels (0 returns a copy).
    method : {"vectorized", "circulation"}

    Returns
    -------
    SurfaceMesh
        A new mesh; on a closed mesh per level ``V' = V + F``, ``F' = 3 F``,
        ``E' = E + 3F`` (with boundary, each odd level adds one face less
        per boundary edge, each even level two more). Input vertices keep
        their ids; face ``f``'s centre is ``V + f`` on closed meshes.
        Attributes follow as in :func:`loop_subdivide` (a triangle across an
        old edge takes the row of the face on its halfedge's side).

    Examples
    --------
    >>> from halfedge import shapes
    >>> m = sqrt3_subdivide(shapes.icosphere(0), levels=2)
    >>> m.n_vertices, m.n_faces
    (92, 180)
    """
    levels = _check_levels(levels)
    _check_input(mesh, "sqrt3_subdivide", triangles=True)
    _check_method(method, "sqrt3_subdivide")
    out = _copy(mesh)
    for level in range(levels):
        trisect = level % 2 == 1 and not out.is_closed()
        S, faces, parent = sqrt3_matrix(out, trisect_boundary=trisect, method=method, return_faces=True)
        out = _subdivided(out, S, faces, parent)
    return out

