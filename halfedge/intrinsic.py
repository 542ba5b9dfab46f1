"""Intrinsic Delaunay triangulation by edge flips, and operators from edge lengths.

An *intrinsic* triangulation keeps the vertices and the surface's metric but
not its edges: every edge is a geodesic on the surface, known only by its
length. Flipping every non-Delaunay edge (the two angles opposite it sum to
more than pi, i.e. ``cot(alpha) + cot(beta) < 0``) ends in the intrinsic
Delaunay triangulation, whose cotan Laplacian has non-negative weights
(Bobenko and Springborn 2007; the length-based flip of Sharp, Soliman and
Crane 2019, "Navigating intrinsic triangulations"). The flipped edge's new
length comes from laying the two triangles out in the plane.

Lengths convention (as gpytoolbox and libigl): ``lengths[f, i]`` is the length
of the edge *opposite* corner ``i`` of ``faces[f]``, i.e. of the edge from
``faces[f, (i + 1) % 3]`` to ``faces[f, (i + 2) % 3]``.

>>> import halfedge as he
>>> from halfedge.intrinsic import intrinsic_delaunay, cotan_laplacian_from_lengths
>>> idt = intrinsic_delaunay(he.shapes.icosphere(2))
>>> idt.n_flips                        # an icosphere is already Delaunay
0
>>> L = idt.laplacian()                # (V, V), symmetric positive semi-definite
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from ._build import INDEX
from .errors import DegenerateGeometryError, MeshError, NotATriangleMeshError

__all__ = [
    "IntrinsicTriangulation",
    "intrinsic_delaunay",
    "face_edge_lengths",
    "cotangents_from_lengths",
    "cotan_laplacian_from_lengths",
    "mass_matrix_from_lengths",
    "face_layouts_from_lengths",
    "gradient_matrix_from_lengths",
]

#: An edge is flipped when its cotan weight ``cot(alpha) + cot(beta)`` is below ``-DELAUNAY_TOLERANCE``.
DELAUNAY_TOLERANCE = 1e-12


@dataclass(frozen=True)
class IntrinsicTriangulation:
    """The result of :func:`intrinsic_delaunay`: same vertices, new faces, edge lengths.

    Attributes
    ----------
    faces : (F, 3) int64 array
        The intrinsic triangles (face ``f`` is the input's face ``f`` after
        the flips; orientation kept). Two faces may share more than one edge.
    lengths : (F, 3) float64 array
        ``lengths[f, i]``: length of the edge opposite corner ``i`` of ``faces[f]``.
    face_halfedges : (F, 3) int64 array
        ``face_halfedges[f, i]``: the halfedge from corner ``i`` to corner
        ``i + 1`` of ``faces[f]``; its edge is ``h // 2`` and its twin ``h ^ 1``
        (halfedge ids are the input mesh's, the flipped edges keep their ids).
    edge_lengths : (E,) float64 array
        Length of every edge.
    n_vertices : int
    n_flips : int
        Number of edge flips performed (0 for a mesh that is already Delaunay).
    """

    faces: np.ndarray
    lengths: np.ndarray
    face_halfedges: np.ndarray
    edge_lengths: np.ndarray
    n_vertices: int
    n_flips: int

    def cotan_weights(self) -> np.ndarray:
        """(E,) ``(cot(alpha) + cot(beta)) / 2`` per edge (one angle on a boundary edge).

        After :func:`intrinsic_delaunay` every interior edge has a weight
        ``>= -tolerance``; a boundary edge keeps the sign of its one angle's cotangent.
        """
        cot = cotangents_from_lengths(self.lengths)
        opposite = self.face_halfedges[:, [1, 2, 0]].reshape(-1)
        return 0.5 * np.bincount(opposite // 2, weights=cot.reshape(-1), minlength=self.edge_lengths.size)

    def laplacian(self) -> sp.csr_matrix:
        """(V, V) cotan Laplacian of the intrinsic triangulation (see :func:`cotan_laplacian_from_lengths`)."""
        return cotan_laplacian_from_lengths(self.faces, self.lengths, self.n_vertices)

    def mass_matrix(self, kind: str = "barycentric") -> sp.csr_matrix:
        """(V, V) mass matrix of the intrinsic triangulation (see :func:`mass_matrix_from_lengths`)."""
        return mass_matrix_from_lengths(self.faces, self.lengths, self.n_vertices, kind)


def face_edge_lengths(vertices, faces) -> np.ndarray:
    """(F, 3) float64: ``lengths[f, i]`` = length of the edge opposite corner ``i`` of ``faces[f]``."""
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    p = vertices[faces]
    return np.stack([np.linalg.norm(p[:, (i + 2) % 3] - p[:, (i + 1) % 3], axis=1) for i in range(3)], axis=1)


def _double_areas(lengths: np.ndarray) -> np.ndarray:
    """(F,) twice the triangle areas from side lengths (Heron, in Kahan's stable ordering)."""
    s = -np.sort(-lengths, axis=1)          # a >= b >= c
    a, b, c = s[:, 0], s[:, 1], s[:, 2]
    product = (a + (b + c)) * (c - (a - b)) * (c + (a - b)) * (a + (b - c))
    return 0.5 * np.sqrt(np.maximum(product, 0.0))


def cotangents_from_lengths(lengths) -> np.ndarray:
    """(F, 3) float64: cotangent of the angle at corner ``i`` (opposite the edge ``lengths[:, i]``).

    ``cot = (b^2 + c^2 - a^2) / (4 A)`` with ``a`` the opposite side and ``A``
    the area (law of cosines over twice the area).

    Raises
    ------
    DegenerateGeometryError
        A triangle has zero area (or its lengths violate the triangle inequality).
    """
    lengths = np.asarray(lengths, dtype=np.float64)
    sq = lengths * lengths
    double_area = _double_areas(lengths)
    if not (double_area > 0).all():
        f = int(np.flatnonzero(~(double_area > 0))[0])
        raise DegenerateGeometryError(f"face {f} has zero area: edge lengths {lengths[f].tolist()}")
    total = sq.sum(axis=1, keepdims=True)
    return (total - 2.0 * sq) / (2.0 * double_area[:, None])   # (b^2 + c^2 - a^2) / (4 A)


def _check_faces_lengths(faces, lengths):
    faces = np.asarray(faces, dtype=INDEX)
    lengths = np.asarray(lengths, dtype=np.float64)
    if faces.ndim != 2 or faces.shape[1] != 3 or lengths.shape != faces.shape:
        raise MeshError(f"faces and lengths must both be (F, 3) arrays, got {faces.shape} and {lengths.shape}")
    return faces, lengths


def cotan_laplacian_from_lengths(faces, lengths, n_vertices: int | None = None) -> sp.csr_matrix:
    """Cotan Laplacian from edge lengths only.

    ``L[i, j] = -(cot(alpha_ij) + cot(beta_ij)) / 2`` for each edge, and
    ``L[i, i] = -sum_j L[i, j]``: the weak (stiffness) form, symmetric
    positive semi-definite, ``L @ 1 = 0``. libigl's ``cotmatrix`` is ``-L``.

    Parameters
    ----------
    faces : (F, 3) int array
    lengths : (F, 3) float array
        ``lengths[f, i]``: length of the edge opposite corner ``i``.
    n_vertices : int, optional
        Matrix size V (default ``faces.max() + 1``).

    Returns
    -------
    (V, V) scipy.sparse.csr_matrix
    """
    faces, lengths = _check_faces_lengths(faces, lengths)
    n = int(faces.max()) + 1 if n_vertices is None else int(n_vertices)
    half_cot = 0.5 * cotangents_from_lengths(lengths)
    rows, cols, vals = [], [], []
    for i in range(3):
        j, k = faces[:, (i + 1) % 3], faces[:, (i + 2) % 3]
        w = half_cot[:, i]
        rows += [j, k, j, k]
        cols += [k, j, j, k]
        vals += [-w, -w, w, w]
    return sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(n, n)).tocsr()


def mass_matrix_from_lengths(faces, lengths, n_vertices: int | None = None,
                             kind: str = "barycentric") -> sp.csr_matrix:
    """Mass matrix from edge lengths only; its entries sum to the surface area.

    Parameters
    ----------
    faces : (F, 3) int array
    lengths : (F, 3) float array
        ``lengths[f, i]``: length of the edge opposite corner ``i``.
    n_vertices : int, optional
        Matrix size V (default ``faces.max() + 1``).
    kind : {"barycentric", "galerkin"}
        ``"barycentric"``: diagonal, a third of each adjacent triangle's area;
        ``"galerkin"``: the consistent piecewise-linear mass matrix
        (``A / 6`` on the diagonal, ``A / 12`` off it, per triangle).

    Returns
    -------
    (V, V) scipy.sparse.csr_matrix, symmetric positive definite
    """
    faces, lengths = _check_faces_lengths(faces, lengths)
    n = int(faces.max()) + 1 if n_vertices is None else int(n_vertices)
    area = 0.5 * _double_areas(lengths)
    if kind == "barycentric":
        diagonal = np.bincount(faces.reshape(-1), weights=np.repeat(area / 3.0, 3), minlength=n)
        return sp.diags(diagonal).tocsr()
    if kind == "galerkin":
        rows = np.repeat(faces, 3, axis=1).reshape(-1)
        cols = np.tile(faces, (1, 3)).reshape(-1)
        vals = np.where(rows == cols, 1.0 / 6.0, 1.0 / 12.0) * np.repeat(area, 9)
        return sp.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()
    raise MeshError(f"unknown mass matrix kind {kind!r}: choose 'barycentric' or 'galerkin'")


def face_layouts_from_lengths(lengths) -> np.ndarray:
    """(F, 3, 2) float64: each triangle laid out in its own plane, counter-clockwise.

    Corner 0 at the origin, corner 1 on the positive x axis, corner 2 above
    it (y > 0), with the given edge lengths (``lengths[f, i]`` opposite
    corner ``i``). This is the per-face 2D frame of intrinsic operators.
    """
    lengths = np.asarray(lengths, dtype=np.float64)
    l_jk, l_ki, l_ij = lengths[:, 0], lengths[:, 1], lengths[:, 2]
    x = (l_ij ** 2 + l_ki ** 2 - l_jk ** 2) / (2.0 * l_ij)
    y = np.sqrt(np.maximum(l_ki ** 2 - x ** 2, 0.0))
    layout = np.zeros((lengths.shape[0], 3, 2))
    layout[:, 1, 0] = l_ij
    layout[:, 2, 0] = x
    layout[:, 2, 1] = y
    return layout


def gradient_matrix_from_lengths(faces, lengths, n_vertices: int | None = None) -> sp.csr_matrix:
    """(2F, V) gradient of piecewise-linear vertex functions, in per-face 2D frames.

    Row ``a * F + f`` is component ``a`` (0: x, 1: y) of the gradient on face
    ``f`` in the frame of :func:`face_layouts_from_lengths` (component-major,
    like libigl's ``grad``). On face ``(i, j, k)``, ``grad phi_i = J e_jk /
    (2 A)`` with ``e_jk`` the laid-out edge from ``j`` to ``k`` and ``J`` the
    rotation by +90 degrees: the practical's ``n x e_jk / (2 A)`` with ``n`` the
    frame's +z. Hence ``G^T diag(A, A) G`` is :func:`cotan_laplacian_from_lengths`
    and the practical's (unnormalized) divergence is ``-2 G^T diag(A, A)``.

    Parameters
    ----------
    faces : (F, 3) int array
    lengths : (F, 3) float array
        ``lengths[f, i]``: length of the edge opposite corner ``i``.
    n_vertices : int, optional
        Number of columns V (default ``faces.max() + 1``).

    Returns
    -------
    (2F, V) scipy.sparse.csr_matrix
    """
    faces, lengths = _check_faces_lengths(faces, lengths)
    n = int(faces.max()) + 1 if n_vertices is None else int(n_vertices)
    n_faces = faces.shape[0]
    layout = face_layouts_from_lengths(lengths)
    double_area = layout[:, 1, 0] * layout[:, 2, 1]  # base times height
    rows, cols, vals = [], [], []
    for i in range(3):
        edge = layout[:, (i + 2) % 3] - layout[:, (i + 1) % 3]  # e_jk, opposite corner i
        for a, component in enumerate((-edge[:, 1], edge[:, 0])):  # J e = (-e_y, e_x)
            rows.append(a * n_faces + np.arange(n_faces))
            cols.append(faces[:, i])
            vals.append(component / double_area)
    return sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                         shape=(2 * n_faces, n)).tocsr()


# ================================================================= flips
def _cot_sum(l0: float, a1: float, a2: float, b1: float, b2: float) -> float:
    """cot(alpha) + cot(beta) for the edge of length ``l0`` with triangles (l0, a1, a2) and (l0, b1, b2)."""
    return _cot_opposite(l0, a1, a2) + _cot_opposite(l0, b1, b2)


def _cot_opposite(a: float, b: float, c: float) -> float:
    """Cotangent of the angle opposite side ``a`` in the triangle (a, b, c)."""
    x, y, z = sorted((a, b, c), reverse=True)
    product = (x + (y + z)) * (z - (x - y)) * (z + (x - y)) * (x + (y - z))
    four_area = math.sqrt(product) if product > 0 else 0.0
    if four_area == 0.0:
        return -math.inf if b * b + c * c < a * a else math.inf
    return (b * b + c * c - a * a) / four_area


def intrinsic_delaunay(mesh, tolerance: float = DELAUNAY_TOLERANCE) -> IntrinsicTriangulation:
    """Flip non-Delaunay interior edges, by edge lengths, until every edge is Delaunay.

    Starts from the mesh's edge lengths; an interior edge is flipped when
    ``cot(alpha) + cot(beta) < -tolerance`` (alpha, beta the angles opposite it).
    The test is evaluated for all edges at once to seed a worklist; each flip
    pushes the four edges of its quad back. The mesh is not changed.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh without pending deletions.
    tolerance : float, optional

    Returns
    -------
    IntrinsicTriangulation
    """
    if not mesh.is_triangle_mesh():
        raise NotATriangleMeshError("intrinsic_delaunay needs a triangle mesh (mesh.triangulated() makes one)")
    fh = mesh.fh_indices()                         # also refuses a mesh with pending deletions
    n_faces = fh.shape[0]
    nxt_array = np.asarray(mesh.halfedge_next)
    face_array = np.asarray(mesh.halfedge_face)
    tail_array = np.asarray(mesh.halfedge_tail)
    positions = np.asarray(mesh.positions)
    ev = tail_array.reshape(-1, 2)
    length_array = np.linalg.norm(positions[ev[:, 1]] - positions[ev[:, 0]], axis=1)
    n_flips = 0
    if n_faces:
        # vectorized Delaunay test: cotangent opposite every interior halfedge
        corner_lengths = length_array[fh[:, [1, 2, 0]] // 2]   # opposite corner i is halfedge fh[:, i+1]
        cot = cotangents_from_lengths(corner_lengths)
        opposite = np.zeros(mesh.n_halfedges)
        opposite[fh[:, [1, 2, 0]].reshape(-1)] = cot.reshape(-1)
        weight = opposite[0::2] + opposite[1::2]
        interior = (face_array[0::2] >= 0) & (face_array[1::2] >= 0)
        worklist = np.flatnonzero(interior & (weight < -tolerance)).tolist()
    else:
        worklist = []
    if worklist:
        n_flips, nxt, tail, lengths, face_halfedge = _flip_to_delaunay(
            worklist, nxt_array.tolist(), face_array.tolist(), tail_array.tolist(), length_array.tolist(),
            fh[:, 0].tolist(), tolerance)
        h0 = np.asarray(face_halfedge, dtype=INDEX)
        nxt = np.asarray(nxt, dtype=INDEX)
        h1 = nxt[h0]
        h2 = nxt[h1]
        tail = np.asarray(tail, dtype=INDEX)
        faces = np.stack([tail[h0], tail[h1], tail[h2]], axis=1)
        face_halfedges = np.stack([h0, h1, h2], axis=1)
        length_array = np.asarray(lengths)
    else:
        faces = np.asarray(mesh.fv_indices(), dtype=INDEX).copy()
        face_halfedges = np.asarray(fh, dtype=INDEX).copy()
    face_lengths = length_array[face_halfedges[:, [1, 2, 0]] // 2]
    return IntrinsicTriangulation(faces, face_lengths, face_halfedges, length_array, mesh.n_vertices, n_flips)


def _flip_to_delaunay(worklist, nxt, face, tail, length, face_halfedge, tolerance):
    """The flip loop on Python lists (integer handles, as in :func:`halfedge.editing.flip_edge`).

    Returns ``(n_flips, next, tail, length, face_halfedge)``, the lists changed in place.
    """
    queued = [False] * len(length)
    for e in worklist:
        queued[e] = True
    n_flips = 0
    cot_sum = _cot_sum
    while worklist:
        e = worklist.pop()
        queued[e] = False
        a0 = 2 * e
        b0 = a0 + 1
        fa, fb = face[a0], face[b0]
        if fa < 0 or fb < 0:
            continue
        a1 = nxt[a0]
        a2 = nxt[a1]
        b1 = nxt[b0]
        b2 = nxt[b1]
        l0 = length[e]
        la1, la2, lb1, lb2 = length[a1 >> 1], length[a2 >> 1], length[b1 >> 1], length[b2 >> 1]
        if cot_sum(l0, la1, la2, lb1, lb2) >= -tolerance:
            continue
        va1, vb1 = tail[a2], tail[b2]
        if va1 == vb1:
            continue                      # both triangles share their third vertex too: nothing to flip to
        # lay the quad out with tail(a0) at the origin and tip(a0) at (l0, 0)
        xk = (l0 * l0 + la2 * la2 - la1 * la1) / (2.0 * l0)
        yk = math.sqrt(max(la2 * la2 - xk * xk, 0.0))
        xm = (l0 * l0 + lb1 * lb1 - lb2 * lb2) / (2.0 * l0)
        ym = -math.sqrt(max(lb1 * lb1 - xm * xm, 0.0))
        length[e] = math.hypot(xk - xm, yk - ym)
        tail[a0] = vb1
        tail[b0] = va1
        nxt[a0] = a2
        nxt[a2] = b1
        nxt[b1] = a0
        nxt[b0] = b2
        nxt[b2] = a1
        nxt[a1] = b0
        face[a1] = fb
        face[b1] = fa
        face_halfedge[fa] = a2
        face_halfedge[fb] = b2
        n_flips += 1
        for g in (a1, a2, b1, b2):
            k = g >> 1
            if not queued[k]:
                queued[k] = True
                worklist.append(k)
    return n_flips, nxt, tail, length, face_halfedge
