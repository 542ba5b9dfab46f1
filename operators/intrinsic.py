"""Operators of a triangulation known only by its edge lengths (intrinsic operators).

A triangle mesh's cotan Laplacian, mass matrices and gradient depend on its
edge lengths only; this module computes them from lengths, for any
triangulation: the mesh's own (:func:`halfedge.operators.cotan_laplacian` and
:func:`~halfedge.operators.mass_matrix` are this module applied to the mesh's
edge lengths, as gpytoolbox's ``cotangent_laplacian`` calls
``cotangent_laplacian_intrinsic``) or an intrinsic Delaunay triangulation
(:func:`halfedge.intrinsic.intrinsic_delaunay`, whose methods call these).

Conventions (as gpytoolbox and libigl): ``lengths[f, i]`` is the length of the
edge *opposite* corner ``i`` of ``faces[f]``; ``face_halfedges[f, i]`` is the
halfedge from corner ``i`` to corner ``i + 1``, so it is opposite corner
``i + 2``; a halfedge ``h`` has edge ``h >> 1`` and twin ``h ^ 1``.

The cotangent chain, one function per step and one name per meaning:

==========================================  =======  =================================================
function                                    shape    value
==========================================  =======  =================================================
:func:`cotangents_from_lengths`             (F, 3)   cotangent of the angle at each corner
:func:`halfedge_cotans_from_corners`        (H,)     cotangent of the angle opposite each halfedge,
                                                     0 for a halfedge in no face
:func:`edge_cotan_weights_from_halfedges`   (E,)     ``w_e = (cot[2e] + cot[2e + 1]) / 2``
:func:`laplacian_from_edge_weights`         (V, V)   ``L_ij = -w_ij``, ``L_ii = sum_j w_ij``
==========================================  =======  =================================================

(geometry-central's ``halfedgeCotanWeights`` and ``edgeCotanWeights`` are the
second and third steps, up to its halving of the first.) The same chain on a
mesh: :func:`halfedge.operators.halfedge_cotans`,
:func:`~halfedge.operators.edge_cotan_weights`,
:func:`~halfedge.operators.cotan_laplacian`.

Every cotangent and area comes from one kernel, :func:`corner_cotangents`:
``cot = (b^2 + c^2 - a^2) / (4 A)`` (``a`` the opposite side) with ``4 A`` by
Heron's formula in Kahan's stable ordering, computed over blocks of
triangles small enough that the temporaries of a block stay in cache.

>>> import numpy as np
>>> from halfedge.operators.intrinsic import cotan_laplacian_from_lengths
>>> L = cotan_laplacian_from_lengths([[0, 1, 2]], [[1.0, 1.0, 1.0]])   # one equilateral triangle
>>> np.round(L.toarray(), 6).tolist()[0]                              # w = cot(60 deg) / 2
[0.57735, -0.288675, -0.288675]
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
import scipy.sparse as sp

from halfedge.errors import DegenerateGeometryError, MeshError

from ._checks import DEGENERACY_TOLERANCE, MASS_KINDS, few

__all__ = [
    "corner_cotangents",
    "triangle_geometry_from_lengths",
    "cotangents_from_lengths",
    "face_areas_from_lengths",
    "degenerate_triangles_from_lengths",
    "halfedge_cotans_from_corners",
    "edge_cotan_weights_from_halfedges",
    "laplacian_from_edge_weights",
    "cotan_laplacian_from_lengths",
    "vertex_areas_from_lengths",
    "mass_matrix_from_lengths",
    "face_layouts_from_lengths",
    "gradient_matrix_from_lengths",
    "canonical_csr",
    "diagonal_matrix",
    "LENGTH_MASS_KINDS",
]

#: Mass matrices from lengths: the diagonal kinds :data:`halfedge.operators.MASS_KINDS` and the
#: consistent (non-diagonal) piecewise-linear mass matrix.
LENGTH_MASS_KINDS = MASS_KINDS + ("galerkin",)

#: Triangles per block of the kernels: a block's dozen temporaries stay in a core's cache.
BLOCK = 8192

#: :func:`triangle_geometry_from_lengths`: ``cotangents`` (F, 3), ``areas`` (F,) (true areas,
#: never clamped) and ``degenerate`` (F,) bool (see :func:`degenerate_triangles_from_lengths`).
TriangleGeometry = namedtuple("TriangleGeometry", "cotangents areas degenerate")


def _blocks(n: int):
    return [slice(start, min(n, start + BLOCK)) for start in range(0, n, BLOCK)]


def _columns(lengths) -> np.ndarray:
    """``lengths`` (F, 3) as a (3, F) array whose rows are the three sides (a view when possible)."""
    lengths = np.asarray(lengths, dtype=np.float64)
    if lengths.ndim != 2 or lengths.shape[1] != 3:
        raise MeshError(f"lengths must be an (F, 3) array, got shape {lengths.shape}")
    return lengths.T


# =========================================================== the kernel
def corner_cotangents(la, lb, lc):
    """Cotangents at the three corners, and four times the area, of triangles given by their sides.

    Parameters
    ----------
    la, lb, lc : (n,) float arrays
        Side lengths; ``la`` is opposite corner 0, ``lb`` corner 1, ``lc`` corner 2.

    Returns
    -------
    cot : (3, n) float64 array
        ``cot[0] = (lb^2 + lc^2 - la^2) / (4 A)`` and likewise at corners 1, 2:
        negative at an obtuse angle. A zero-area triangle gets ``+inf`` or
        ``-inf`` (the sign of the numerator; a zero numerator counts as
        positive); never raises.
    four_area : (n,) float64 array
        ``4 A`` by Heron's formula in Kahan's stable ordering (0 when the
        lengths violate the triangle inequality).

    Examples
    --------
    >>> import numpy as np
    >>> cot, four_area = corner_cotangents(np.array([5.0]), np.array([4.0]), np.array([3.0]))
    >>> cot[:, 0].tolist(), four_area.tolist()          # right angle at corner 0
    ([0.0, 0.75, 1.3333333333333333], [24.0])
    """
    cot, four_area, _ = _kernel(la, lb, lc, None)
    return cot, four_area


def _kernel(la, lb, lc, tolerance):
    """:func:`corner_cotangents`, and with a ``tolerance`` the degeneracy flags ``~(4 A > tolerance * sum l^2)``."""
    la, lb, lc = (np.asarray(x, dtype=np.float64) for x in (la, lb, lc))
    n = la.size
    cot = np.empty((3, n))
    four_area = np.empty(n)
    flags = None if tolerance is None else np.empty(n, dtype=bool)
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for part in _blocks(n):
            a, b, c = la[part], lb[part], lc[part]
            # scale before squaring where a product of four sums (~ l^4) could under- or overflow:
            # divide by the power of two k of the longest side (exact: the same bits elsewhere)
            longest = np.maximum(np.maximum(a, b), c)
            if not ((longest > 2.0 ** -225) & (longest < 2.0 ** 225)).all():
                _, k = np.frexp(longest)
                k[~(np.isfinite(a) & np.isfinite(b) & np.isfinite(c))] = 0
                a, b, c = np.ldexp(a, -k), np.ldexp(b, -k), np.ldexp(c, -k)
            else:
                k = None
            # Kahan: sort x >= y >= z, then 16 A^2 = (x+(y+z)) (z-(x-y)) (z+(x-y)) (x+(y-z))
            low, high = np.minimum(a, b), np.maximum(a, b)
            z, middle = np.minimum(low, c), np.maximum(low, c)
            x, y = np.maximum(high, middle), np.minimum(high, middle)
            x_minus_y = x - y
            product = x + (y + z)
            product *= z - x_minus_y
            product *= z + x_minus_y
            product *= x + (y - z)
            np.maximum(product, 0.0, out=product)
            area4 = np.sqrt(product, out=four_area[part])
            a2, b2, c2 = a * a, b * b, c * c
            total = a2 + b2
            total += c2
            for corner, opposite in enumerate((a2, b2, c2)):     # (total - 2 a^2) = b^2 + c^2 - a^2
                out = cot[corner, part]
                np.multiply(opposite, -2.0, out=out)
                out += total
                out /= area4
            if flags is not None:                               # NaN compares False: flagged (scale-invariant)
                total *= tolerance
                np.less_equal(area4, total, out=flags[part])
                flags[part] |= ~(area4 == area4) | ~(total == total)
            if k is not None:
                np.ldexp(area4, 2 * k, out=area4)               # 4 A in true units
        flat = four_area == 0.0
        if flat.any():                                          # 0 / 0 -> +inf
            cot[:, flat] = np.where(cot[:, flat] < 0, -np.inf, np.inf)
    return cot, four_area, flags


def triangle_geometry_from_lengths(lengths, degenerate: str = "raise",
                                   tolerance: float = DEGENERACY_TOLERANCE) -> TriangleGeometry:
    """Corner cotangents, areas and the degeneracy test of every triangle, in one pass.

    Parameters
    ----------
    lengths : (F, 3) float array
        ``lengths[f, i]``: length of the edge opposite corner ``i``.
    degenerate : {"raise", "clamp"}
        ``"raise"``: a triangle with zero area (or lengths violating the
        triangle inequality) raises :class:`~halfedge.DegenerateGeometryError`.
        ``"clamp"``: for the cotangents, ``4 A`` is raised to
        ``tolerance * (a^2 + b^2 + c^2)``, so that every cotangent is at most
        about ``1 / tolerance``; a triangle whose lengths are all 0 or not
        finite gets cotangents 0.
    tolerance : float
        The degeneracy threshold, :data:`halfedge.operators.DEGENERACY_TOLERANCE` by default.

    Returns
    -------
    TriangleGeometry
        ``cotangents`` (F, 3) (column ``i`` at corner ``i``), ``areas`` (F,)
        (Heron, never clamped) and ``degenerate`` (F,) bool, as
        :func:`degenerate_triangles_from_lengths`.

    Examples
    --------
    >>> geometry = triangle_geometry_from_lengths([[5.0, 4.0, 3.0]])
    >>> geometry.cotangents.tolist(), geometry.areas.tolist(), geometry.degenerate.tolist()
    ([[0.0, 0.75, 1.3333333333333333]], [6.0], [False])
    """
    if degenerate not in ("raise", "clamp"):
        raise MeshError(f"degenerate must be 'raise' or 'clamp', got {degenerate!r}")
    la, lb, lc = _columns(lengths)
    cot, four_area, flat = _kernel(la, lb, lc, tolerance)
    if flat.any():
        total = la[flat] ** 2 + lb[flat] ** 2 + lc[flat] ** 2
        if degenerate == "raise":
            bad = ~(four_area > 0)
            if bad.any():
                f = int(np.flatnonzero(bad)[0])
                raise DegenerateGeometryError(
                    f"face {f} has zero area: edge lengths {np.asarray(lengths)[f].tolist()} "
                    f"({int(bad.sum())} such faces in all)")
        else:
            cot[:, flat] = _clamped_cotangents(la[flat], lb[flat], lc[flat], four_area[flat], total, tolerance)
    return TriangleGeometry(cot.T, 0.25 * four_area, flat)


def _clamped_cotangents(la, lb, lc, four_area, total, tolerance):
    """(3, n) cotangents of degenerate triangles with ``4 A`` raised to ``tolerance * total`` (0 if dropped)."""
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        floor = np.maximum(four_area, tolerance * total)
        dropped = ~(np.isfinite(floor) & (floor > 0))
        sides = np.stack([la * la, lb * lb, lc * lc])
        cot = (total - 2.0 * sides) / floor
    cot[:, dropped] = 0.0
    return cot


def cotangents_from_lengths(lengths, degenerate: str = "raise") -> np.ndarray:
    """(F, 3) float64: cotangent of the angle at corner ``i`` (opposite the edge ``lengths[:, i]``).

    ``cot = (b^2 + c^2 - a^2) / (4 A)`` with ``a`` the opposite side and ``A``
    the area (law of cosines over twice the area; ``4 A`` by Heron's formula
    in Kahan's stable ordering). See :func:`triangle_geometry_from_lengths`
    for ``degenerate``.

    Parameters
    ----------
    lengths : (F, 3) float array
        ``lengths[f, i]``: length of the edge opposite corner ``i``.
    degenerate : {"raise", "clamp"}

    Returns
    -------
    (F, 3) float64 array

    Raises
    ------
    DegenerateGeometryError
        A triangle has zero area, with ``degenerate="raise"``.

    Examples
    --------
    >>> (cotangents_from_lengths([[1.0, 1.0, 2 ** 0.5]]).round(12) + 0.0).tolist()   # right angle at corner 2
    [[1.0, 1.0, 0.0]]
    """
    return triangle_geometry_from_lengths(lengths, degenerate).cotangents


def face_areas_from_lengths(lengths) -> np.ndarray:
    """(F,) float64: triangle areas from side lengths (Heron's formula in Kahan's stable ordering).

    Parameters
    ----------
    lengths : (F, 3) float array

    Returns
    -------
    (F,) float64 array
        0 for lengths violating the triangle inequality.

    Examples
    --------
    >>> face_areas_from_lengths([[3.0, 4.0, 5.0]]).tolist()
    [6.0]
    """
    return 0.25 * corner_cotangents(*_columns(lengths))[1]


def degenerate_triangles_from_lengths(lengths, tolerance: float = DEGENERACY_TOLERANCE, *,
                                      areas=None) -> np.ndarray:
    """(F,) bool: triangles with ``4 A <= tolerance * (a^2 + b^2 + c^2)`` or non-finite lengths.

    Since ``(a^2 + b^2 + c^2) / (4 A)`` is the sum of the three corner
    cotangents, this flags the triangles with a corner angle within about
    ``tolerance`` radians of 0 or pi: the test of
    :func:`halfedge.operators.degenerate_faces`, from lengths.

    Parameters
    ----------
    lengths : (F, 3) float array
    tolerance : float, optional
        :data:`halfedge.operators.DEGENERACY_TOLERANCE` by default.
    areas : (F,) float array, optional
        The triangle areas (:func:`face_areas_from_lengths`) when already known.

    Returns
    -------
    (F,) bool array

    Examples
    --------
    >>> degenerate_triangles_from_lengths([[1.0, 1.0, 1.0], [1.0, 1.0, 2.0]]).tolist()
    [False, True]
    """
    if areas is None:
        return triangle_geometry_from_lengths(lengths, "clamp", tolerance).degenerate
    la, lb, lc = _columns(lengths)
    with np.errstate(invalid="ignore", over="ignore"):
        # in units of the longest side's power of two (scale-invariant; nothing under- or overflows)
        _, k = np.frexp(np.maximum(np.maximum(la, lb), lc))
        k[~(np.isfinite(la) & np.isfinite(lb) & np.isfinite(lc))] = 0
        la, lb, lc = np.ldexp(la, -k), np.ldexp(lb, -k), np.ldexp(lc, -k)
        four_area = 4.0 * np.ldexp(np.asarray(areas, dtype=np.float64), -2 * k)
        return ~(four_area > tolerance * (la * la + lb * lb + lc * lc))


# ====================================================== cotangent chain
def halfedge_cotans_from_corners(face_halfedges, cotangents, n_halfedges: int) -> np.ndarray:
    """(H,) cotangent of the angle opposite every halfedge, 0 for a halfedge in no face.

    Parameters
    ----------
    face_halfedges : (F, 3) int array
        ``face_halfedges[f, i]``: the halfedge from corner ``i`` to corner
        ``i + 1``, opposite corner ``i + 2``.
    cotangents : (F, 3) float array
        Corner cotangents (:func:`cotangents_from_lengths`).
    n_halfedges : int

    Returns
    -------
    (H,) float64 array
        ``cot[face_halfedges[f, i]] = cotangents[f, (i + 2) % 3]``.

    Examples
    --------
    >>> halfedge_cotans_from_corners([[0, 2, 4]], [[1.0, 2.0, 3.0]], 6).tolist()
    [3.0, 0.0, 1.0, 0.0, 2.0, 0.0]
    """
    face_halfedges = np.asarray(face_halfedges)
    cotangents = np.asarray(cotangents, dtype=np.float64)
    cot = np.zeros(int(n_halfedges))
    for i in range(3):
        cot[face_halfedges[:, i]] = cotangents[:, (i + 2) % 3]
    return cot


def edge_cotan_weights_from_halfedges(halfedge_cotans) -> np.ndarray:
    """(E,) the cotan weight of every edge, ``w_e = (cot[2e] + cot[2e + 1]) / 2``.

    A boundary edge has one cotangent (the other is 0), halved. Negative when
    the two opposite angles sum to more than pi.

    Parameters
    ----------
    halfedge_cotans : (H,) float array, H = 2E

    Returns
    -------
    (E,) float64 array

    Examples
    --------
    >>> edge_cotan_weights_from_halfedges([3.0, 0.0, 1.0, 1.0]).tolist()
    [1.5, 1.0]
    """
    pairs = np.asarray(halfedge_cotans, dtype=np.float64).reshape(-1, 2)
    return 0.5 * (pairs[:, 0] + pairs[:, 1])


def laplacian_from_edge_weights(halfedge_tail, edge_weights, n_vertices: int) -> sp.csr_matrix:
    """(V, V) weak Laplacian of edge weights: ``L_ij = -w_ij`` on edges, ``L_ii = sum_j w_ij``.

    One entry per halfedge ``h``, at ``(tail(h), tip(h))`` with
    ``tip(h) = tail(h ^ 1)`` and value ``-w[h >> 1]``, plus the diagonal;
    entries at the same position (an edge repeated between two vertices, or a
    loop edge from a vertex to itself, whose two entries cancel its diagonal
    share) are summed.

    Parameters
    ----------
    halfedge_tail : (H,) int array, H = 2E
        The tail vertex of every halfedge, halfedges ``2e`` and ``2e + 1``
        being the two of edge ``e``.
    edge_weights : (E,) float array
    n_vertices : int

    Returns
    -------
    (V, V) scipy.sparse.csr_matrix
        Symmetric, rows summing to 0; canonical (sorted indices, no
        duplicates), int32 indices when they fit.

    Examples
    --------
    >>> laplacian_from_edge_weights([0, 1], [2.0], 2).toarray().tolist()
    [[2.0, -2.0], [-2.0, 2.0]]
    """
    tail = np.asarray(halfedge_tail)
    weights = np.asarray(edge_weights, dtype=np.float64)
    if tail.ndim != 1 or tail.size != 2 * weights.size:
        raise MeshError(f"halfedge_tail must have two entries per edge weight, got shapes {tail.shape} "
                        f"and {weights.shape}")
    n = int(n_vertices)
    ends = tail.reshape(-1, 2)
    n_h = tail.size
    index = np.int32 if n_h + n < 2**31 else np.int64
    rows, cols = np.empty(n_h + n, dtype=index), np.empty(n_h + n, dtype=index)
    values = np.empty(n_h + n)
    rows[:n_h] = tail
    tips = cols[:n_h].reshape(-1, 2)
    tips[:, 0], tips[:, 1] = ends[:, 1], ends[:, 0]                  # tip(h) = tail(h ^ 1)
    np.negative(weights, out=values[:n_h].reshape(-1, 2)[:, 0])
    values[1:n_h:2] = values[0:n_h:2]
    np.negative(np.bincount(tail, weights=values[:n_h], minlength=n), out=values[n_h:])   # L_ii = sum_j w_ij
    rows[n_h:] = cols[n_h:] = np.arange(n, dtype=index)
    return canonical_csr(values, rows, cols, (n, n))


def canonical_csr(values, rows, cols, shape) -> sp.csr_matrix:
    """CSR matrix with sorted column indices and duplicates summed, from COO arrays (index dtype kept).

    >>> canonical_csr([1.0, 2.0, 4.0], [0, 0, 1], [1, 1, 0], (2, 2)).toarray().tolist()
    [[0.0, 3.0], [4.0, 0.0]]
    """
    matrix = sp.coo_matrix((values, (rows, cols)), shape=shape).tocsr()
    matrix.sum_duplicates()                     # no-op when already canonical
    return matrix


def _check_faces_lengths(faces, lengths):
    faces = np.asarray(faces)
    lengths = np.asarray(lengths, dtype=np.float64)
    if faces.ndim != 2 or faces.shape[1] != 3 or lengths.shape != faces.shape or faces.dtype.kind not in "iu":
        raise MeshError(f"faces and lengths must both be (F, 3) arrays (faces of integers), got {faces.shape} "
                        f"{faces.dtype} and {lengths.shape}")
    return faces, lengths


def _n_vertices(faces, n_vertices):
    if n_vertices is not None:
        return int(n_vertices)
    return int(faces.max()) + 1 if faces.size else 0


def cotan_laplacian_from_lengths(faces, lengths, n_vertices: int | None = None, *,
                                 face_halfedges=None, degenerate: str = "raise") -> sp.csr_matrix:
    """Cotan Laplacian from edge lengths only.

    ``L[i, j] = -(cot(alpha_ij) + cot(beta_ij)) / 2`` for each edge, and
    ``L[i, i] = -sum_j L[i, j]``: the weak (stiffness) form, symmetric
    positive semi-definite (for non-negative weights), ``L @ 1 = 0``.
    libigl's ``cotmatrix`` is ``-L``.

    Parameters
    ----------
    faces : (F, 3) int array
    lengths : (F, 3) float array
        ``lengths[f, i]``: length of the edge opposite corner ``i``.
    n_vertices : int, optional
        Matrix size V (default ``faces.max() + 1``).
    face_halfedges : (F, 3) int array, optional
        ``face_halfedges[f, i]``: the halfedge from corner ``i`` to corner
        ``i + 1`` (edge ``h >> 1``, twin ``h ^ 1``). With it the edges are
        those of the halfedges (an intrinsic triangulation may join two
        vertices by two edges); without it, triangles that share two
        vertices share the edge between them.
    degenerate : {"raise", "clamp"}
        See :func:`triangle_geometry_from_lengths`.

    Returns
    -------
    (V, V) scipy.sparse.csr_matrix
        Canonical (sorted indices, no duplicates).

    Examples
    --------
    >>> L = cotan_laplacian_from_lengths([[0, 1, 2], [0, 2, 3]], [[1, 2 ** 0.5, 1], [1, 1, 2 ** 0.5]])
    >>> L.diagonal().round(12).tolist()            # the unit square, split along 0-2
    [1.0, 1.0, 1.0, 1.0]
    """
    faces, lengths = _check_faces_lengths(faces, lengths)
    n = _n_vertices(faces, n_vertices)
    cot = cotangents_from_lengths(lengths, degenerate)
    if face_halfedges is None:
        # per triangle corner: -cot / 2 at (j, k) and (k, j) for the corner i opposite j k
        rows = np.concatenate([faces[:, 1], faces[:, 2], faces[:, 2], faces[:, 0], faces[:, 0], faces[:, 1]])
        cols = np.concatenate([faces[:, 2], faces[:, 1], faces[:, 0], faces[:, 2], faces[:, 1], faces[:, 0]])
        half = -0.5 * cot.T
        off = np.concatenate([half[0], half[0], half[1], half[1], half[2], half[2]])
        diagonal = -np.bincount(rows, weights=off, minlength=n)
        return canonical_csr(np.concatenate([off, diagonal]), np.concatenate([rows, np.arange(n)]),
                             np.concatenate([cols, np.arange(n)]), (n, n))
    face_halfedges = np.asarray(face_halfedges)
    n_h = 2 * (int(face_halfedges.max()) // 2 + 1) if face_halfedges.size else 0
    tail = np.zeros(n_h, dtype=face_halfedges.dtype)
    tail[face_halfedges] = faces
    alone = np.ones(n_h, dtype=bool)                 # halfedges in no face: tail = tip of the twin
    alone[face_halfedges] = False
    tip = np.zeros(n_h, dtype=face_halfedges.dtype)
    tip[face_halfedges] = np.roll(faces, -1, axis=1)
    tail[alone] = tip[np.flatnonzero(alone) ^ 1]
    weights = edge_cotan_weights_from_halfedges(halfedge_cotans_from_corners(face_halfedges, cot, n_h))
    return laplacian_from_edge_weights(tail, weights, n)


# ============================================================ mass
def vertex_areas_from_lengths(faces, lengths, n_vertices: int, kind: str = "barycentric", *,
                              degenerate: str = "raise", cotangents=None, areas=None) -> np.ndarray:
    """(V,) vertex areas: the diagonal of :func:`mass_matrix_from_lengths` for "barycentric" or "voronoi".

    Parameters
    ----------
    faces : (F, 3) int array
    lengths : (F, 3) float array
    n_vertices : int
    kind : {"barycentric", "voronoi"}
        ``"barycentric"``: a third of each adjacent triangle's area.
        ``"voronoi"``: mixed Voronoi areas (Meyer et al. 2003, as libigl's
        ``MASSMATRIX_TYPE_VORONOI``): vertex ``i`` of a triangle without
        obtuse angle gets its circumcentric share
        ``(l_ij^2 cot_k + l_ik^2 cot_j) / 8``; in an obtuse triangle the
        obtuse corner gets half the area and the others a quarter.
    degenerate : {"raise", "clamp"}
        Only for ``"voronoi"``: a degenerate triangle
        (:func:`degenerate_triangles_from_lengths`) raises, or with
        ``"clamp"`` gives a third of its area to each corner.
    cotangents : (F, 3) float array, optional
        The corner cotangents of ``lengths``, when already known (degenerate
        triangles get thirds whatever their cotangents).
    areas : (F,) float array, optional
        The triangle areas (:func:`face_areas_from_lengths`), when already known.

    Returns
    -------
    (V,) float64 array
        Summing to the total area.

    Examples
    --------
    >>> vertex_areas_from_lengths([[0, 1, 2]], [[5.0, 4.0, 3.0]], 3, "voronoi").tolist()
    [3.0, 1.5, 1.5]
    """
    faces, lengths = _check_faces_lengths(faces, lengths)
    n = int(n_vertices)
    if kind not in MASS_KINDS:
        raise MeshError(f"unknown vertex area kind {kind!r}: choose one of {MASS_KINDS}")
    if kind == "barycentric":
        areas = face_areas_from_lengths(lengths) if areas is None else np.asarray(areas, dtype=np.float64)
        shares = np.broadcast_to((areas / 3.0)[None, :], (3, areas.size))
    else:
        if degenerate not in ("raise", "clamp"):
            raise MeshError(f"degenerate must be 'raise' or 'clamp', got {degenerate!r}")
        sides = _columns(lengths)
        if areas is None or cotangents is None:
            geometry = triangle_geometry_from_lengths(lengths, "clamp")
            areas, flat, cot = geometry.areas, geometry.degenerate, geometry.cotangents
        else:
            areas, cot = np.asarray(areas, dtype=np.float64), np.asarray(cotangents, dtype=np.float64)
            flat = degenerate_triangles_from_lengths(lengths, areas=areas)
        if degenerate == "raise" and flat.any():
            f = np.flatnonzero(flat)
            raise DegenerateGeometryError(
                f"Voronoi areas: {f.size} degenerate face(s) (area ~0), face {few(f)}; edge lengths of face "
                f"{int(f[0])}: {lengths[f[0]].tolist()}; pass degenerate='clamp' to give them thirds")
        shares = _voronoi_shares(sides, cot.T, areas, flat)
    total = np.bincount(faces[:, 0], weights=shares[0], minlength=n)
    total += np.bincount(faces[:, 1], weights=shares[1], minlength=n)
    total += np.bincount(faces[:, 2], weights=shares[2], minlength=n)
    return total


def _voronoi_shares(sides, cot, areas, flat) -> np.ndarray:
    """(3, F) mixed Voronoi share of each corner (blocked): circumcentric, obtuse halves / quarters, or thirds."""
    shares = np.empty((3, areas.size))
    for part in _blocks(areas.size):
        sq = [s[part] * s[part] for s in sides]
        c = cot[:, part]
        obtuse = c < 0
        any_obtuse = obtuse.any(axis=0)
        quarter = 0.25 * areas[part]
        for i in range(3):
            j, k = (i + 1) % 3, (i + 2) % 3
            voronoi = sq[k] * c[k]                  # (l_ij^2 cot_k + l_ik^2 cot_j) / 8
            voronoi += sq[j] * c[j]
            voronoi *= 0.125
            shares[i, part] = np.where(any_obtuse, np.where(obtuse[i], 2.0 * quarter, quarter), voronoi)
    if flat.any():
        shares[:, flat] = areas[flat] / 3.0
    return shares


def mass_matrix_from_lengths(faces, lengths, n_vertices: int | None = None,
                             kind: str = "barycentric", *, degenerate: str = "raise",
                             cotangents=None, areas=None) -> sp.csr_matrix:
    """Mass matrix from edge lengths only; its entries sum to the surface area.

    Parameters
    ----------
    faces : (F, 3) int array
    lengths : (F, 3) float array
        ``lengths[f, i]``: length of the edge opposite corner ``i``.
    n_vertices : int, optional
        Matrix size V (default ``faces.max() + 1``).
    kind : {"barycentric", "voronoi", "galerkin"}
        The diagonal kinds of :func:`vertex_areas_from_lengths`, or
        ``"galerkin"``: the consistent piecewise-linear mass matrix
        (``A / 6`` on the diagonal, ``A / 12`` off it, per triangle).
    degenerate : {"raise", "clamp"}
        Only for ``"voronoi"``, see :func:`vertex_areas_from_lengths`.
    cotangents, areas : optional
        Already computed corner cotangents (F, 3) and areas (F,) of ``lengths``.

    Returns
    -------
    (V, V) scipy.sparse.csr_matrix
        Symmetric positive semi-definite (definite without isolated vertices).

    Examples
    --------
    >>> mass_matrix_from_lengths([[0, 1, 2]], [[5.0, 4.0, 3.0]]).diagonal().tolist()
    [2.0, 2.0, 2.0]
    """
    faces, lengths = _check_faces_lengths(faces, lengths)
    n = _n_vertices(faces, n_vertices)
    if kind in MASS_KINDS:
        diagonal = vertex_areas_from_lengths(faces, lengths, n, kind, degenerate=degenerate,
                                             cotangents=cotangents, areas=areas)
        return diagonal_matrix(diagonal)
    if kind == "galerkin":
        area = face_areas_from_lengths(lengths) if areas is None else np.asarray(areas, dtype=np.float64)
        rows = np.repeat(faces, 3, axis=1).reshape(-1)
        cols = np.tile(faces, (1, 3)).reshape(-1)
        vals = np.where(rows == cols, 1.0 / 6.0, 1.0 / 12.0) * np.repeat(area, 9)
        return canonical_csr(vals, rows, cols, (n, n))
    raise MeshError(f"unknown mass matrix kind {kind!r}: choose one of {LENGTH_MASS_KINDS}")


def diagonal_matrix(diagonal) -> sp.csr_matrix:
    """(n, n) canonical CSR matrix with the given diagonal (int32 indices when they fit).

    >>> diagonal_matrix(np.array([1.0, 2.0])).toarray().tolist()
    [[1.0, 0.0], [0.0, 2.0]]
    """
    n = diagonal.size
    index = np.int32 if n < 2**31 - 1 else np.int64
    return sp.csr_matrix((diagonal, np.arange(n, dtype=index), np.arange(n + 1, dtype=index)), shape=(n, n))


# ======================================================== gradient
def face_layouts_from_lengths(lengths) -> np.ndarray:
    """(F, 3, 2) float64: each triangle laid out in its own plane, counter-clockwise.

    Corner 0 at the origin, corner 1 on the positive x axis, corner 2 above
    it (y > 0), with the given edge lengths (``lengths[f, i]`` opposite
    corner ``i``). This is the per-face 2D frame of the intrinsic operators.

    Parameters
    ----------
    lengths : (F, 3) float array

    Returns
    -------
    (F, 3, 2) float64 array

    Examples
    --------
    >>> face_layouts_from_lengths([[5.0, 4.0, 3.0]])[0].tolist()
    [[0.0, 0.0], [3.0, 0.0], [0.0, 4.0]]
    """
    l_jk, l_ki, l_ij = _columns(lengths)
    with np.errstate(divide="ignore", invalid="ignore"):
        x = (l_ij * l_ij + l_ki * l_ki - l_jk * l_jk) / (2.0 * l_ij)
    y = np.sqrt(np.maximum(l_ki * l_ki - x * x, 0.0))
    layout = np.zeros((l_jk.size, 3, 2))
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
        Canonical; each row sums to 0.

    Examples
    --------
    >>> G = gradient_matrix_from_lengths([[0, 1, 2]], [[5.0, 4.0, 3.0]])
    >>> (G @ [0.0, 3.0, 0.0]).tolist()            # f = x in the frame: gradient (1, 0)
    [1.0, 0.0]
    """
    faces, lengths = _check_faces_lengths(faces, lengths)
    n = _n_vertices(faces, n_vertices)
    n_faces = faces.shape[0]
    layout = face_layouts_from_lengths(lengths)
    double_area = layout[:, 1, 0] * layout[:, 2, 1]            # base times height
    rows, cols, vals = [], [], []
    for i in range(3):
        edge = layout[:, (i + 2) % 3] - layout[:, (i + 1) % 3]  # e_jk, opposite corner i
        for a, component in enumerate((-edge[:, 1], edge[:, 0])):  # J e = (-e_y, e_x)
            rows.append(a * n_faces + np.arange(n_faces))
            cols.append(faces[:, i])
            vals.append(component / double_area)
    return canonical_csr(np.concatenate(vals), np.concatenate(rows), np.concatenate(cols), (2 * n_faces, n))
