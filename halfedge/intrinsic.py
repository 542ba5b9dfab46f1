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
    "mollification_epsilon",
    "face_edge_lengths",
    "cotangents_from_lengths",
    "degenerate_triangles_from_lengths",
    "cotan_laplacian_from_lengths",
    "mass_matrix_from_lengths",
    "vertex_areas_from_lengths",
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
        the flips; orientation kept). Two faces may share more than one edge,
        and an edge may join a vertex to itself (a Delta-complex). On a
        tufted cover there are 2F faces on the cover's vertices: ``F + f``
        starts as the mirror image of face ``f``.
    lengths : (F, 3) float64 array
        ``lengths[f, i]``: length of the edge opposite corner ``i`` of ``faces[f]``.
    face_halfedges : (F, 3) int64 array
        ``face_halfedges[f, i]``: the halfedge from corner ``i`` to corner
        ``i + 1`` of ``faces[f]``; its edge is ``h // 2`` and its twin ``h ^ 1``
        (halfedge ids are the input mesh's, the flipped edges keep their ids).
    edge_lengths : (E,) float64 array
        Length of every edge (on a tufted cover, 2E slots: those of edges in
        no face are unused, see :meth:`mean_edge_length`).
    n_vertices : int
    n_flips : int
        Number of edge flips performed (0 for a mesh that is already Delaunay).
    mollify_epsilon : float
        The constant added to every edge length by intrinsic mollification
        (0 unless ``mollify_factor`` was given and some triangle needed it).
    cover_vertex_of : (V',) int64 array or None
        For a triangulation of the tufted cover (``tufted=True`` on a mesh
        with boundary): the mesh vertex of every cover vertex (``faces`` and
        ``face_halfedges`` then refer to the cover). None otherwise.
        :meth:`laplacian`, :meth:`mass_matrix` and :meth:`gradient_matrix`
        always act on the mesh's V vertices.
    cotangents : (F, 3) float64 array
        ``cotangents[f, i]``: cotangent of the angle at corner ``i``
        (:func:`cotangents_from_lengths` of ``lengths``, computed once).
    """

    faces: np.ndarray
    lengths: np.ndarray
    face_halfedges: np.ndarray
    edge_lengths: np.ndarray
    n_vertices: int
    n_flips: int
    mollify_epsilon: float = 0.0
    cover_vertex_of: np.ndarray | None = None
    cotangents: np.ndarray | None = None

    def mean_edge_length(self) -> float:
        """Mean length of the edges of the triangulation (of the cover's, for a tufted cover)."""
        in_a_face = np.zeros(self.edge_lengths.size, dtype=bool)
        in_a_face[self.face_halfedges.reshape(-1) >> 1] = True
        return float(self.edge_lengths[in_a_face].mean())

    def cotan_weights(self) -> np.ndarray:
        """(E,) ``(cot(alpha) + cot(beta)) / 2`` per edge (one angle on a boundary edge).

        After :func:`intrinsic_delaunay` every interior edge has a weight
        ``>= -tolerance``; a boundary edge keeps the sign of its one angle's cotangent.
        """
        cot = self.cotangents if self.cotangents is not None else cotangents_from_lengths(self.lengths)
        opposite_edge = (self.face_halfedges >> 1)[:, [1, 2, 0]].reshape(-1)
        return 0.5 * np.bincount(opposite_edge, weights=cot.reshape(-1), minlength=self.edge_lengths.size)

    def laplacian(self) -> sp.csr_matrix:
        """(V, V) cotan Laplacian of the intrinsic triangulation (see :func:`cotan_laplacian_from_lengths`).

        Assembled per edge (one entry per halfedge plus the diagonal), so
        an edge shared by two triangles is summed once, not twice. On a
        tufted cover it is folded onto the mesh's vertices:
        ``P^T L_cover P / 2`` (Sharp and Crane 2020), ``P`` the (V', V)
        0/1 matrix of :attr:`cover_vertex_of`.
        """
        entries = _edge_laplacian_entries(self.faces, self.face_halfedges, self.cotan_weights(), self.n_cover_vertices)
        return self._fold(*entries)

    def mass_matrix(self, kind: str = "barycentric") -> sp.csr_matrix:
        """(V, V) mass matrix of the intrinsic triangulation (see :func:`mass_matrix_from_lengths`).

        On a tufted cover, folded like :meth:`laplacian` (it still sums to the surface area).
        """
        if self.cover_vertex_of is None and kind in ("barycentric", "voronoi"):
            n = self.n_vertices
            areas = vertex_areas_from_lengths(self.faces, self.lengths, n, kind, degenerate="clamp",
                                              cotangents=self.cotangents)
            return sp.csr_matrix((areas, np.arange(n), np.arange(n + 1)), shape=(n, n))
        matrix = mass_matrix_from_lengths(self.faces, self.lengths, self.n_cover_vertices, kind).tocoo()
        return self._fold(matrix.data, matrix.row, matrix.col)

    @classmethod
    def of_mesh(cls, mesh, degenerate: str = "raise") -> "IntrinsicTriangulation":
        """The mesh's own triangulation, as an intrinsic one (no flips): its edge lengths and faces.

        The length-based operators of this class then give the mesh's
        (extrinsic) cotan Laplacian and mass matrices: this is how
        :func:`halfedge.operators.cotan_laplacian` and
        :func:`halfedge.operators.mass_matrix` compute them.

        Parameters
        ----------
        mesh : SurfaceMesh
            A triangle mesh without pending deletions.
        degenerate : {"raise", "clamp"}
            See :func:`cotangents_from_lengths`.
        """
        if not mesh.is_triangle_mesh():
            raise NotATriangleMeshError("an intrinsic triangulation needs a triangle mesh (mesh.triangulated())")
        fh = np.asarray(mesh.fh_indices(), dtype=INDEX)
        points = np.asarray(mesh.positions)
        ends = np.asarray(mesh.halfedge_tail).reshape(-1, 2)
        d = points[ends[:, 1]] - points[ends[:, 0]]
        edge_lengths = np.sqrt(np.einsum("ij,ij->i", d, d))
        lengths = edge_lengths[(fh >> 1)[:, [1, 2, 0]]]          # opposite corner i: the halfedge fh[:, i + 1]
        cotangents = cotangents_from_lengths(lengths, degenerate) if fh.size else np.zeros((0, 3))
        return cls(np.asarray(mesh.fv_indices(), dtype=INDEX), lengths, fh, edge_lengths, mesh.n_vertices, 0,
                   cotangents=cotangents)

    def gradient_matrix(self) -> sp.csr_matrix:
        """(2F, V) gradient in the 2D frame of each intrinsic triangle (see :func:`gradient_matrix_from_lengths`).

        On a tufted cover the columns are the mesh's vertices (``G_cover P``),
        so ``G^T diag(A, A) G / 2`` is :meth:`laplacian` there (``G^T diag(A, A) G`` otherwise).
        """
        G = gradient_matrix_from_lengths(self.faces, self.lengths, self.n_cover_vertices).tocoo()
        if self.cover_vertex_of is None:
            return G.tocsr()
        return sp.csr_matrix((G.data, (G.row, self.cover_vertex_of[G.col])), shape=(G.shape[0], self.n_vertices))

    def mirror_multiplicity(self) -> np.ndarray | None:
        """How many faces of a tufted cover each face stands for: 2, 1 or 0 (None without a cover).

        The cover is symmetric under the swap of its two copies, and so is
        its Delaunay triangulation up to ties: a face's mirror image (the
        other copy's vertices, reversed) is then a face with the same
        lengths, and folded operators get the same contribution from both.
        Of each such pair the face with the smaller id gets 2 and the other
        0; a face that is its own mirror (one that crosses the boundary,
        from a vertex to its image) and a face whose mirror is not in the
        triangulation (a tie broken differently in the two copies) get 1.
        The faces with a non-zero multiplicity, weighted by it, give the
        same gradient norms and divergence of a folded function as all the
        faces, for about half the work.

        Returns
        -------
        (F',) float64 array or None
        """
        if self.cover_vertex_of is None:
            return None
        n, vertex_of = self.n_vertices, self.cover_vertex_of
        n_cover = vertex_of.size
        n_faces = self.faces.shape[0]
        multiplicity = np.ones(n_faces)
        if n_cover ** 3 >= 2 ** 63:
            return multiplicity                                  # (keys would overflow: no pairing)
        swap = np.arange(n_cover, dtype=INDEX)                  # cover vertex -> its image in the other copy
        copies = np.arange(n, n_cover, dtype=INDEX)
        swap[copies] = vertex_of[copies]
        swap[vertex_of[copies]] = copies

        def keys(faces):
            """One integer per oriented triangle: its corners rotated to put the smallest first."""
            first = np.argmin(faces, axis=1)
            rows = np.arange(faces.shape[0])
            a, b, c = faces[rows, first], faces[rows, (first + 1) % 3], faces[rows, (first + 2) % 3]
            return (a * n_cover + b) * n_cover + c
        key, wanted = keys(self.faces), keys(swap[self.faces][:, [0, 2, 1]])   # the mirror is reversed
        order = np.argsort(key, kind="stable")
        sorted_key = key[order]
        if (sorted_key[1:] == sorted_key[:-1]).any():
            return multiplicity                                  # two faces on the same oriented corners
        at = np.minimum(np.searchsorted(sorted_key, wanted), n_faces - 1)
        mirror = np.where(sorted_key[at] == wanted, order[at], -1)
        ids = np.arange(n_faces)
        paired = (mirror >= 0) & (mirror != ids)
        paired[paired] = mirror[mirror[paired]] == ids[paired]
        gap = np.abs(np.sort(self.lengths, axis=1) - np.sort(self.lengths[np.maximum(mirror, 0)], axis=1)).max(axis=1)
        paired &= gap <= 1e-12 * self.lengths.max(initial=0.0)
        paired[paired] = paired[mirror[paired]]                 # both sides agree
        multiplicity[paired] = np.where(ids[paired] < mirror[paired], 2.0, 0.0)
        return multiplicity

    @property
    def n_cover_vertices(self) -> int:
        """V' (the tufted cover's vertex count), or V without a cover."""
        return self.n_vertices if self.cover_vertex_of is None else int(self.cover_vertex_of.size)

    def _fold(self, values, rows, cols) -> sp.csr_matrix:
        """Canonical (V, V) CSR from COO entries on the (cover) vertices, folded as ``P^T A P / 2``."""
        if self.cover_vertex_of is not None:
            rows, cols, values = self.cover_vertex_of[rows], self.cover_vertex_of[cols], 0.5 * values
        return _canonical_csr(values, rows, cols, self.n_vertices)


def face_edge_lengths(vertices, faces) -> np.ndarray:
    """(F, 3) float64: ``lengths[f, i]`` = length of the edge opposite corner ``i`` of ``faces[f]``."""
    vertices = np.asarray(vertices, dtype=np.float64)
    faces = np.asarray(faces)
    p = vertices[faces]
    return np.stack([np.linalg.norm(p[:, (i + 2) % 3] - p[:, (i + 1) % 3], axis=1) for i in range(3)], axis=1)


def _sorted3(a, b, c):
    """Elementwise ``(x, y, z)`` with ``x >= y >= z``, the three arrays sorted (a min/max network)."""
    low, high = np.minimum(a, b), np.maximum(a, b)
    z, middle = np.minimum(low, c), np.maximum(low, c)
    return np.maximum(high, middle), np.minimum(high, middle), z


def _four_areas(a, b, c):
    """Four times the areas of triangles with sides ``a, b, c`` (Heron, in Kahan's stable ordering)."""
    x, y, z = _sorted3(a, b, c)
    product = (x + (y + z)) * (z - (x - y)) * (z + (x - y)) * (x + (y - z))
    return np.sqrt(np.maximum(product, 0.0))


def _double_areas(lengths: np.ndarray) -> np.ndarray:
    """(F,) twice the triangle areas from side lengths (Heron, in Kahan's stable ordering)."""
    return 0.5 * _four_areas(lengths[:, 0], lengths[:, 1], lengths[:, 2])


#: ``degenerate="clamp"``: a triangle counts as degenerate when ``4 A <= CLAMP_TOLERANCE * (a^2 + b^2 + c^2)``
#: (the same test as :data:`halfedge.operators.DEGENERACY_TOLERANCE`), and its ``4 A`` is raised to that floor.
CLAMP_TOLERANCE = 1e-12


def degenerate_triangles_from_lengths(lengths, tolerance: float = CLAMP_TOLERANCE) -> np.ndarray:
    """(F,) bool: triangles with ``4 A <= tolerance * (a^2 + b^2 + c^2)`` (zero, near-zero or non-finite area).

    Parameters
    ----------
    lengths : (F, 3) float array
    tolerance : float, optional
        The default is :data:`CLAMP_TOLERANCE`, the threshold of ``degenerate="clamp"``.
    """
    lengths = np.asarray(lengths, dtype=np.float64)
    four_area = _four_areas(lengths[:, 0], lengths[:, 1], lengths[:, 2])
    with np.errstate(invalid="ignore", over="ignore"):
        return ~(four_area > tolerance * (lengths * lengths).sum(axis=1))


def cotangents_from_lengths(lengths, degenerate: str = "raise") -> np.ndarray:
    """(F, 3) float64: cotangent of the angle at corner ``i`` (opposite the edge ``lengths[:, i]``).

    ``cot = (b^2 + c^2 - a^2) / (4 A)`` with ``a`` the opposite side and ``A``
    the area (law of cosines over twice the area; ``4 A`` by Heron's formula
    in Kahan's stable ordering).

    Parameters
    ----------
    lengths : (F, 3) float array
        ``lengths[f, i]``: length of the edge opposite corner ``i``.
    degenerate : {"raise", "clamp"}
        ``"raise"``: a zero-area triangle raises. ``"clamp"``: ``4 A`` is
        raised to ``CLAMP_TOLERANCE * (a^2 + b^2 + c^2)``, and a triangle with
        non-finite lengths or all lengths 0 gets cotangents 0.

    Raises
    ------
    DegenerateGeometryError
        A triangle has zero area (or its lengths violate the triangle
        inequality), with ``degenerate="raise"``.
    """
    lengths = np.asarray(lengths, dtype=np.float64)
    sq = lengths * lengths
    total = sq.sum(axis=1, keepdims=True)
    four_area = _four_areas(lengths[:, 0], lengths[:, 1], lengths[:, 2])[:, None]
    if degenerate == "clamp":
        with np.errstate(invalid="ignore", over="ignore"):
            four_area = np.maximum(four_area, CLAMP_TOLERANCE * total)
            dropped = ~(np.isfinite(four_area) & (four_area > 0))
        if dropped.any():
            four_area = np.where(dropped, np.inf, four_area)
            total = np.where(dropped, 0.0, total)
            sq = np.where(dropped, 0.0, sq)
    elif degenerate != "raise":
        raise MeshError(f"degenerate must be 'raise' or 'clamp', got {degenerate!r}")
    elif not (four_area > 0).all():
        f = int(np.flatnonzero(~(four_area[:, 0] > 0))[0])
        raise DegenerateGeometryError(f"face {f} has zero area: edge lengths {lengths[f].tolist()}")
    return (total - 2.0 * sq) / four_area          # (b^2 + c^2 - a^2) / (4 A)


def _check_faces_lengths(faces, lengths):
    faces = np.asarray(faces, dtype=INDEX)
    lengths = np.asarray(lengths, dtype=np.float64)
    if faces.ndim != 2 or faces.shape[1] != 3 or lengths.shape != faces.shape:
        raise MeshError(f"faces and lengths must both be (F, 3) arrays, got {faces.shape} and {lengths.shape}")
    return faces, lengths


def cotan_laplacian_from_lengths(faces, lengths, n_vertices: int | None = None, *,
                                 face_halfedges=None, degenerate: str = "raise") -> sp.csr_matrix:
    """Cotan Laplacian from edge lengths only.

    ``L[i, j] = -(cot(alpha_ij) + cot(beta_ij)) / 2`` for each edge, and
    ``L[i, i] = -sum_j L[i, j]``: the weak (stiffness) form, symmetric
    positive semi-definite, ``L @ 1 = 0``. libigl's ``cotmatrix`` is ``-L``.
    :func:`halfedge.operators.cotan_laplacian` is this function applied to
    a mesh's edge lengths.

    Parameters
    ----------
    faces : (F, 3) int array
    lengths : (F, 3) float array
        ``lengths[f, i]``: length of the edge opposite corner ``i``.
    n_vertices : int, optional
        Matrix size V (default ``faces.max() + 1``).
    face_halfedges : (F, 3) int array, optional
        ``face_halfedges[f, i]``: the halfedge from corner ``i`` to corner
        ``i + 1`` (edge ``h // 2``, twin ``h ^ 1``). With it the matrix is
        assembled per edge (one entry per halfedge plus the diagonal) instead
        of per triangle corner (half the entries to sum).
    degenerate : {"raise", "clamp"}
        See :func:`cotangents_from_lengths`.

    Returns
    -------
    (V, V) scipy.sparse.csr_matrix
        Canonical (sorted indices, no duplicates).
    """
    faces, lengths = _check_faces_lengths(faces, lengths)
    n = (int(faces.max()) + 1 if faces.size else 0) if n_vertices is None else int(n_vertices)
    cot = cotangents_from_lengths(lengths, degenerate)
    if face_halfedges is not None:
        face_halfedges = np.asarray(face_halfedges, dtype=INDEX)
        n_edges = int(face_halfedges.max()) // 2 + 1 if face_halfedges.size else 0
        weight = 0.5 * np.bincount(face_halfedges[:, [1, 2, 0]].reshape(-1) // 2, weights=cot.reshape(-1),
                                   minlength=n_edges)
        return _edge_laplacian(faces, face_halfedges, weight, n)
    rows, cols, vals = [], [], []
    for i in range(3):
        j, k = faces[:, (i + 1) % 3], faces[:, (i + 2) % 3]
        w = 0.5 * cot[:, i]
        rows += [j, k]
        cols += [k, j]
        vals += [-w, -w]
    off = np.concatenate(vals)
    rows = np.concatenate(rows)
    diagonal = -np.bincount(rows, weights=off, minlength=n)
    return _canonical_csr(np.concatenate([off, diagonal]), np.concatenate([rows, np.arange(n)]),
                          np.concatenate([np.concatenate(cols), np.arange(n)]), n)


def _edge_laplacian(faces, face_halfedges, weight, n) -> sp.csr_matrix:
    """(n, n) Laplacian from per-edge weights: one entry per halfedge plus the diagonal."""
    return _canonical_csr(*_edge_laplacian_entries(faces, face_halfedges, weight, n), n)


def _edge_laplacian_entries(faces, face_halfedges, weight, n):
    """COO ``(values, rows, cols)`` of the Laplacian of per-edge weights (halfedges in faces, plus twins alone).

    Written into preallocated arrays (int32 indices when they fit): one
    entry per halfedge, then the diagonal.
    """
    halfedges = face_halfedges.reshape(-1)
    edges = halfedges >> 1
    closed = halfedges.size == 2 * weight.size              # every edge has both halfedges in a face
    alone = None if closed else np.flatnonzero(np.bincount(edges, minlength=weight.size)[edges] == 1)
    m = halfedges.size + (0 if alone is None else alone.size)   # alone: the twin of a boundary halfedge
    index = np.int32 if m + n < 2**31 else np.int64
    values, rows, cols = np.empty(m + n), np.empty(m + n, dtype=index), np.empty(m + n, dtype=index)
    k = halfedges.size
    rows[:k] = faces.reshape(-1)                            # tail of each face halfedge
    cols[:k].reshape(-1, 3)[:] = np.roll(faces, -1, axis=1)  # its tip
    np.negative(weight[edges], out=values[:k])
    if alone is not None and alone.size:
        rows[k:m], cols[k:m] = cols[:k][alone], rows[:k][alone]
        values[k:m] = values[:k][alone]
    np.negative(np.bincount(rows[:m], weights=values[:m], minlength=n), out=values[m:])
    rows[m:] = cols[m:] = np.arange(n)
    return values, rows, cols


def _canonical_csr(values, rows, cols, n) -> sp.csr_matrix:
    """(n, n) CSR with sorted indices and duplicates summed, int32 indices when they fit."""
    index = np.int32 if len(rows) + n < 2**31 else np.int64
    rows, cols = np.asarray(rows), np.asarray(cols)
    if rows.dtype != index:                             # (int32 already when built by this module)
        rows, cols = rows.astype(index), cols.astype(index)
    matrix = sp.coo_matrix((values, (rows, cols)), shape=(n, n)).tocsr()
    matrix.sum_duplicates()
    return matrix


def mass_matrix_from_lengths(faces, lengths, n_vertices: int | None = None,
                             kind: str = "barycentric", *, degenerate: str = "raise") -> sp.csr_matrix:
    """Mass matrix from edge lengths only; its entries sum to the surface area.

    :func:`halfedge.operators.mass_matrix` is this function applied to a
    mesh's edge lengths.

    Parameters
    ----------
    faces : (F, 3) int array
    lengths : (F, 3) float array
        ``lengths[f, i]``: length of the edge opposite corner ``i``.
    n_vertices : int, optional
        Matrix size V (default ``faces.max() + 1``).
    kind : {"barycentric", "voronoi", "galerkin"}
        ``"barycentric"``: diagonal, a third of each adjacent triangle's area;
        ``"voronoi"``: diagonal, mixed Voronoi areas (Meyer et al. 2003, as
        libigl's ``MASSMATRIX_TYPE_VORONOI``: the circumcentric share
        ``(l_ij^2 cot_k + l_ik^2 cot_j) / 8`` in a non-obtuse triangle, else
        half the area to the obtuse corner and a quarter to the others);
        ``"galerkin"``: the consistent piecewise-linear mass matrix
        (``A / 6`` on the diagonal, ``A / 12`` off it, per triangle).
    degenerate : {"raise", "clamp"}
        Only for ``"voronoi"`` (cotangents): ``"clamp"`` gives a degenerate
        triangle (``4 A <= CLAMP_TOLERANCE * (a^2 + b^2 + c^2)``) a third of its
        area per corner instead of raising.

    Returns
    -------
    (V, V) scipy.sparse.csr_matrix, symmetric positive definite
    """
    faces, lengths = _check_faces_lengths(faces, lengths)
    n = (int(faces.max()) + 1 if faces.size else 0) if n_vertices is None else int(n_vertices)
    if kind in ("barycentric", "voronoi"):
        areas = vertex_areas_from_lengths(faces, lengths, n, kind, degenerate=degenerate)
        return sp.csr_matrix((areas, np.arange(n), np.arange(n + 1)), shape=(n, n))
    if kind == "galerkin":
        area = 0.5 * _double_areas(lengths)
        rows = np.repeat(faces, 3, axis=1).reshape(-1)
        cols = np.tile(faces, (1, 3)).reshape(-1)
        vals = np.where(rows == cols, 1.0 / 6.0, 1.0 / 12.0) * np.repeat(area, 9)
        return sp.coo_matrix((vals, (rows, cols)), shape=(n, n)).tocsr()
    raise MeshError(f"unknown mass matrix kind {kind!r}: choose 'barycentric', 'voronoi' or 'galerkin'")


def vertex_areas_from_lengths(faces, lengths, n_vertices: int, kind: str = "barycentric", *,
                              degenerate: str = "raise", cotangents=None) -> np.ndarray:
    """(V,) the diagonal of :func:`mass_matrix_from_lengths` for ``kind`` "barycentric" or "voronoi".

    ``cotangents``: the (F, 3) :func:`cotangents_from_lengths` of ``lengths``
    when already known (the Voronoi areas need them; degenerate faces get
    thirds whatever their cotangents).
    """
    faces = np.asarray(faces)
    lengths = np.asarray(lengths, dtype=np.float64)
    sq = lengths * lengths
    four_area = _four_areas(lengths[:, 0], lengths[:, 1], lengths[:, 2])
    third = four_area / 12.0
    if kind == "barycentric":
        shares = (third, third, third)
    elif kind == "voronoi":
        if degenerate not in ("raise", "clamp"):
            raise MeshError(f"degenerate must be 'raise' or 'clamp', got {degenerate!r}")
        with np.errstate(invalid="ignore", over="ignore"):
            flat = ~(four_area > CLAMP_TOLERANCE * sq.sum(axis=1))     # degenerate_triangles_from_lengths
        if degenerate == "raise" and flat.any():
            f = int(np.flatnonzero(flat)[0])
            raise DegenerateGeometryError(f"face {f} is degenerate (area ~0): edge lengths {lengths[f].tolist()}")
        cot = cotangents_from_lengths(lengths, "clamp") if cotangents is None else np.asarray(cotangents)
        obtuse = cot < 0
        any_obtuse = obtuse.any(axis=1)
        quarter = four_area / 16.0
        shares = []
        for i in range(3):
            j, k = (i + 1) % 3, (i + 2) % 3
            # corner i touches the edges opposite j and k: its Voronoi cell (l_ij^2 cot_k + l_ik^2 cot_j) / 8
            voronoi = (sq[:, k] * cot[:, k] + sq[:, j] * cot[:, j]) * 0.125
            share = np.where(any_obtuse, np.where(obtuse[:, i], 2.0 * quarter, quarter), voronoi)
            if flat.any():
                share[flat] = third[flat]
            shares.append(share)
    else:
        raise MeshError(f"unknown vertex area kind {kind!r}: choose 'barycentric' or 'voronoi'")
    n = int(n_vertices)
    total = np.bincount(faces[:, 0], weights=shares[0], minlength=n)
    total += np.bincount(faces[:, 1], weights=shares[1], minlength=n)
    total += np.bincount(faces[:, 2], weights=shares[2], minlength=n)
    return total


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


def intrinsic_delaunay(mesh, tolerance: float = DELAUNAY_TOLERANCE, *,
                       mollify_factor: float = 0.0, tufted: bool = False) -> IntrinsicTriangulation:
    """Flip non-Delaunay interior edges, by edge lengths, until every edge is Delaunay.

    Starts from the mesh's edge lengths; an interior edge is flipped when
    ``cot(alpha) + cot(beta) < -tolerance`` (alpha, beta the angles opposite it).
    The flips run in vectorized rounds: each round tests every edge that may
    have changed, picks non-Delaunay edges no two of which share a triangle
    (so their flips are independent) and flips them all at once; the edges of
    the flipped quads are tested again in the next round. The last few flips
    of long chains run one by one from a worklist. The mesh is not changed.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh without pending deletions.
    tolerance : float, optional
        An edge counts as Delaunay when ``cot(alpha) + cot(beta) >= -tolerance``.
    mollify_factor : float, optional
        Intrinsic mollification (Sharp and Crane 2020, section 4.5): before
        flipping, add the smallest constant ``epsilon >= 0`` to every edge
        length such that every triangle satisfies the triangle inequality with
        margin ``delta = mollify_factor * mean edge length``. 0 (default)
        leaves the lengths exact (as libigl's ``intrinsic_delaunay_cotmatrix``);
        geometry-central's robust heat method uses ``1e-5``. Use it for meshes
        with zero-area or needle triangles, which otherwise raise
        :class:`~halfedge.DegenerateGeometryError`.
    tufted : bool, optional
        Triangulate the *tufted cover* instead (Sharp and Crane 2020): the
        mesh glued to a mirrored copy of itself along its boundary, a closed
        surface on which boundary edges are interior and can be flipped too.
        Its Laplacian, folded back onto the mesh's vertices, has
        non-negative weights on *every* edge (a plain intrinsic Delaunay
        triangulation keeps the negative weight of a boundary edge opposite
        an obtuse angle). Equal to ``robust_laplacian.mesh_laplacian``. No
        effect on a closed mesh.

    Returns
    -------
    IntrinsicTriangulation
        ``mollify_epsilon`` says what was added to the lengths;
        ``cover_vertex_of`` is set for a tufted cover.

    Raises
    ------
    NotATriangleMeshError
        The mesh has a face with more than three sides.
    DegenerateGeometryError
        A triangle has zero area (with ``mollify_factor=0``).
    """
    if not mesh.is_triangle_mesh():
        raise NotATriangleMeshError("intrinsic_delaunay needs a triangle mesh (mesh.triangulated() makes one)")
    if not (mollify_factor >= 0 and math.isfinite(mollify_factor)):
        raise MeshError(f"mollify_factor must be a finite number >= 0, got {mollify_factor!r}")
    fh = mesh.fh_indices()                         # also refuses a mesh with pending deletions
    n_faces = fh.shape[0]
    nxt = np.array(mesh.halfedge_next, dtype=INDEX)
    face = np.array(mesh.halfedge_face, dtype=INDEX)
    tail = np.array(mesh.halfedge_tail, dtype=INDEX)
    face_halfedge = np.array(fh[:, 0], dtype=INDEX)
    positions = np.asarray(mesh.positions)
    cover_vertex_of = None
    if tufted and n_faces and (face < 0).any():
        nxt, face, tail, face_halfedge, cover_vertex_of = _tufted_cover(mesh, nxt, face, tail, face_halfedge)
        positions = positions[cover_vertex_of]
        n_faces *= 2
    ev = tail.reshape(-1, 2)
    d = positions[ev[:, 1]] - positions[ev[:, 0]]
    length = np.sqrt(np.einsum("ij,ij->i", d, d))
    h1 = nxt[face_halfedge]
    opposite = np.stack([h1, nxt[h1], face_halfedge], axis=1)     # the halfedge opposite each corner
    epsilon = 0.0
    if n_faces and mollify_factor > 0:
        used = opposite // 2
        in_a_face = np.zeros(length.size, dtype=bool)        # (the cover's unused slots are not edges)
        in_a_face[used] = True
        epsilon = mollification_epsilon(length[used], mollify_factor * length[in_a_face].mean())
        length += epsilon
    n_flips = 0
    cot = None
    if n_faces:
        # the Delaunay test of every edge at once, from each triangle's cotangents (one area per triangle)
        cot = np.zeros(nxt.size)
        cot[opposite] = _face_cotangents(length[opposite // 2])
        interior = (face[0::2] >= 0) & (face[1::2] >= 0)
        weight = cot[0::2] + cot[1::2]
        first = np.flatnonzero(interior & (weight < -tolerance))
        n_flips, left = _flip_rounds(first, nxt, tail, face, length, face_halfedge, cot, tolerance)
        if left.size:   # memoryviews: Python-int indexing of the same buffers, no copies
            n_more = _flip_to_delaunay(left.tolist(), memoryview(nxt), memoryview(face), memoryview(tail),
                                       memoryview(length), memoryview(face_halfedge), tolerance)
            n_flips += n_more
            if n_more:
                cot = None                        # the one-by-one flips do not maintain it
    h1 = nxt[face_halfedge]
    face_halfedges = np.stack([face_halfedge, h1, nxt[h1]], axis=1)
    faces = tail[face_halfedges]
    face_lengths = length[face_halfedges[:, [1, 2, 0]] // 2]
    if not n_faces:
        cotangents = np.zeros((0, 3))
    elif cot is None or not np.isfinite(cotangents := cot[face_halfedges[:, [1, 2, 0]]]).all():
        cotangents = cotangents_from_lengths(face_lengths)   # recomputed, or naming a zero-area face
    return IntrinsicTriangulation(faces, face_lengths, face_halfedges, length, mesh.n_vertices, n_flips,
                                  epsilon, cover_vertex_of, cotangents)


def _face_cotangents(lengths):
    """(F, 3) cotangent at each corner, never raising: +-inf for a zero-area triangle (as :func:`_cot_opposite`)."""
    return np.stack(_corner_cotangents(lengths[:, 0], lengths[:, 1], lengths[:, 2]), axis=1)


def _corner_cotangents(la, lb, lc):
    """Cotangents opposite the sides ``la, lb, lc`` of triangles (three arrays); +-inf at zero area."""
    four_area = _four_areas(la, lb, lc)
    a2, b2, c2 = la * la, lb * lb, lc * lc
    out = []
    with np.errstate(divide="ignore", invalid="ignore"):
        for numerator in (b2 + c2 - a2, c2 + a2 - b2, a2 + b2 - c2):
            cot = numerator / four_area
            flat = four_area == 0.0
            if flat.any():
                cot[flat] = np.where(numerator[flat] < 0, -np.inf, np.inf)
            out.append(cot)
    return out


def _tufted_cover(mesh, nxt, face, tail, face_halfedge):
    """Half-edge arrays of the tufted cover of a manifold mesh with boundary.

    Copy 1 is the mesh; copy 2 is the mesh with every face reversed, its
    interior vertices duplicated (ids ``V, V + 1, ...``) and its boundary
    vertices shared. Halfedge ``h`` of a face keeps id ``h``; its mirror in
    copy 2 (from ``tip(h)`` to ``tail(h)``, face ``F + face(h)``) gets id
    ``H + h``, except on a boundary edge, where it takes the slot of the
    boundary halfedge ``h ^ 1``: it *is* the twin of ``h`` on the cover. The
    slots ``H + 2e, H + 2e + 1`` of boundary edges stay unused (face -1).

    Returns ``(next, face, tail, face_halfedge, cover_vertex_of)``.
    """
    n_v, n_f, n_h = mesh.n_vertices, mesh.n_faces, nxt.size
    prev = np.asarray(mesh.halfedge_prev)
    boundary_edge = (face[0::2] < 0) | (face[1::2] < 0)
    inner = np.flatnonzero(face >= 0)
    mirror = n_h + np.arange(n_h, dtype=INDEX)
    on_boundary = boundary_edge[np.arange(n_h) >> 1]
    mirror[on_boundary] = np.arange(n_h, dtype=INDEX)[on_boundary] ^ 1
    duplicated = ~np.asarray(mesh.boundary_vertex_mask()) & (np.asarray(mesh.vertex_halfedge) >= 0)
    copy_of = np.arange(n_v, dtype=INDEX)
    copy_of[duplicated] = n_v + np.arange(int(duplicated.sum()), dtype=INDEX)
    cover_next = np.full(2 * n_h, -1, dtype=INDEX)
    cover_face = np.full(2 * n_h, -1, dtype=INDEX)
    cover_tail = np.zeros(2 * n_h, dtype=INDEX)
    cover_next[inner], cover_face[inner], cover_tail[inner] = nxt[inner], face[inner], tail[inner]
    m = mirror[inner]
    cover_next[m] = mirror[prev[inner]]                  # the reversed face runs backwards
    cover_face[m] = n_f + face[inner]
    cover_tail[m] = copy_of[tail[inner ^ 1]]              # from tip(h) to tail(h)
    cover_vertex_of = np.concatenate([np.arange(n_v, dtype=INDEX), np.flatnonzero(duplicated).astype(INDEX)])
    return cover_next, cover_face, cover_tail, np.concatenate([face_halfedge, mirror[face_halfedge]]), cover_vertex_of


def mollification_epsilon(face_edge_lengths, delta: float) -> float:
    """Smallest ``epsilon >= 0`` making every triangle ``delta``-strictly valid after ``l += epsilon``.

    Sharp and Crane 2020 (section 4.5): ``l_ij + l_jk - l_ki >= delta`` for
    every triangle and every corner; adding ``epsilon`` to all three lengths
    adds ``epsilon`` to each such sum.

    Parameters
    ----------
    face_edge_lengths : (F, 3) float array
        The three edge lengths of every triangle (in any order).
    delta : float
        The margin, ``>= 0``.

    Returns
    -------
    float
    """
    lengths = np.asarray(face_edge_lengths, dtype=np.float64)
    slack = lengths.sum(axis=1, keepdims=True) - 2.0 * lengths     # l_j + l_k - l_i per corner
    return float(max(0.0, (delta - slack).max()))


#: Below this many non-Delaunay edges a vectorized round costs more than flipping them one by one.
_MIN_ROUND = 64


def _flip_rounds(active, nxt, tail, face, length, face_halfedge, cot, tolerance):
    """Vectorized flip rounds over the arrays (changed in place).

    ``active``: the non-Delaunay interior edges; ``cot`` (H,): the cotangent
    opposite every halfedge of a triangle, kept up to date (each round
    recomputes it on the two new triangles of every flip, one area each).
    Returns ``(n_flips, left)``: the flips done, and the non-Delaunay edges
    left when a round would have fewer than ``_MIN_ROUND`` of them.
    """
    n_flips = 0
    unowned = np.iinfo(INDEX).max
    owner = np.full(face_halfedge.size, unowned, dtype=INDEX)
    interior = (face[0::2] >= 0) & (face[1::2] >= 0)       # flips never change it
    slot = np.empty(length.size, dtype=INDEX)
    while active.size >= _MIN_ROUND:
        a0 = 2 * active
        b0 = a0 + 1
        fa, fb = face[a0], face[b0]
        # independent set: an edge is flipped when it is the lowest-numbered candidate of both its triangles
        np.minimum.at(owner, fa, active)
        np.minimum.at(owner, fb, active)
        chosen = (owner[fa] == active) & (owner[fb] == active)
        owner[fa] = owner[fb] = unowned
        waiting = active[~chosen]            # untouched by this round's flips unless they border one
        edges = active[chosen]
        a0, b0, fa, fb = a0[chosen], b0[chosen], fa[chosen], fb[chosen]
        a1 = nxt[a0]; a2 = nxt[a1]; b1 = nxt[b0]; b2 = nxt[b1]
        l0 = length[edges]
        la1, la2, lb1, lb2 = (length[g >> 1] for g in (a1, a2, b1, b2))
        # the quad laid out with tail(a0) at the origin and tip(a0) at (l0, 0)
        xk = (l0 * l0 + la2 * la2 - la1 * la1) / (2.0 * l0)
        yk = np.sqrt(np.maximum(la2 * la2 - xk * xk, 0.0))
        xm = (l0 * l0 + lb1 * lb1 - lb2 * lb2) / (2.0 * l0)
        ym = -np.sqrt(np.maximum(lb1 * lb1 - xm * xm, 0.0))
        l_new = np.hypot(xk - xm, yk - ym)
        length[edges] = l_new
        va1, vb1 = tail[a2], tail[b2]
        tail[a0] = vb1
        tail[b0] = va1
        nxt[a0] = a2; nxt[a2] = b1; nxt[b1] = a0       # triangle fa: a0, a2, b1
        nxt[b0] = b2; nxt[b2] = a1; nxt[a1] = b0       # triangle fb: b0, b2, a1
        face[a1] = fb
        face[b1] = fa
        face_halfedge[fa] = a2
        face_halfedge[fb] = b2
        n_flips += edges.size
        for x, y, z, lx, ly, lz in ((a0, a2, b1, l_new, la2, lb1), (b0, b2, a1, l_new, lb2, la1)):
            cot[x], cot[y], cot[z] = _corner_cotangents(lx, ly, lz)     # opposite x, y, z
        touched = np.concatenate([a1, a2, b1, b2]) >> 1
        touched = touched[interior[touched]]
        touched = touched[cot[2 * touched] + cot[2 * touched + 1] < -tolerance]
        active = np.concatenate([waiting, touched])
        slot[active] = np.arange(active.size)           # dedupe in O(size): keep each edge's last copy
        active = active[slot[active] == np.arange(active.size)]
    return n_flips, active


def _flip_to_delaunay(worklist, nxt, face, tail, length, face_halfedge, tolerance) -> int:
    """The flip loop, one edge at a time (integer handles, as in :func:`halfedge.editing.flip_edge`).

    ``worklist`` holds edge ids to test; the other arguments are indexable
    sequences (lists or memoryviews), changed in place. Each flip pushes the
    four edges of its quad back. Returns the number of flips.
    """
    queued = bytearray(len(length))
    for e in worklist:
        queued[e] = 1
    n_flips = 0
    cot_sum = _cot_sum
    while worklist:
        e = worklist.pop()
        queued[e] = 0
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
        va1, vb1 = tail[a2], tail[b2]     # may be one vertex: the new edge is then a loop (a Delta-complex)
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
                queued[k] = 1
                worklist.append(k)
    return n_flips
