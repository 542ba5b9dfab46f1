"""Intrinsic Delaunay triangulation by edge flips: the triangulation, known by its edge lengths.

An *intrinsic* triangulation keeps the vertices and the surface's metric but
not its edges: every edge is a geodesic on the surface, known only by its
length. Flipping every non-Delaunay edge (the two angles opposite it sum to
more than pi, i.e. ``cot(alpha) + cot(beta) < 0``) ends in the intrinsic
Delaunay triangulation, whose cotan Laplacian has non-negative weights
(Bobenko and Springborn 2007; the length-based flip of Sharp, Soliman and
Crane 2019, "Navigating intrinsic triangulations"). The flipped edge's new
length comes from laying the two triangles out in the plane.

This module holds the triangulation (lengths, flips, the tufted cover,
mollification); the operators built from lengths (Laplacian, mass,
gradient) are in :mod:`halfedge.operators.intrinsic`, which the methods of
:class:`IntrinsicTriangulation` call.

Lengths convention (as gpytoolbox and libigl): ``lengths[f, i]`` is the length
of the edge *opposite* corner ``i`` of ``faces[f]``, i.e. of the edge from
``faces[f, (i + 1) % 3]`` to ``faces[f, (i + 2) % 3]``.

>>> import halfedge as he
>>> from halfedge.intrinsic import intrinsic_delaunay
>>> idt = intrinsic_delaunay(he.shapes.icosphere(2))
>>> idt.n_flips                        # an icosphere is already Delaunay
0
>>> L = idt.laplacian()                # (V, V), symmetric positive semi-definite
"""

from __future__ import annotations

import math
import numbers
import warnings
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.sparse as sp

from ._build import INDEX
from .errors import MeshError, NotATriangleMeshError

__all__ = [
    "IntrinsicTriangulation",
    "intrinsic_delaunay",
    "refine_delaunay",
    "RefinementCapWarning",
    "MAX_MIN_ANGLE",
    "mollification_epsilon",
    "face_edge_lengths",
    "DELAUNAY_TOLERANCE",
]

#: An edge is flipped when its cotan weight sum ``cot(alpha) + cot(beta)`` is below ``-DELAUNAY_TOLERANCE``.
DELAUNAY_TOLERANCE = 1e-12

#: The largest angle bound of :func:`refine_delaunay` (degrees): Chew's second algorithm terminates up to 30.
MAX_MIN_ANGLE = 30.0
#: Default insertion cap of :func:`refine_delaunay`: this many per input vertex, plus :data:`MIN_INSERTION_CAP`.
INSERTIONS_PER_VERTEX = 10
MIN_INSERTION_CAP = 1000


class RefinementCapWarning(RuntimeWarning):
    """:func:`refine_delaunay` stopped at its insertion cap ``max_insertions`` before meeting the angle bound."""


def _operators():
    """:mod:`halfedge.operators.intrinsic`, imported on first use (the core does not import the operators)."""
    from halfedge.operators import intrinsic
    return intrinsic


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
        (:func:`halfedge.operators.intrinsic.cotangents_from_lengths` of
        ``lengths``, computed once).
    areas : (F,) float64 array or None
        Triangle areas from the lengths (computed with the cotangents).
    halfedge_tail : (2E,) int64 array or None
        The tail vertex of every halfedge (of the cover's, on a tufted cover;
        0 in its unused slots).
    mesh : SurfaceMesh or None
        The input mesh the triangulation was built on (never changed); None
        for :meth:`of_mesh`, which the mesh itself caches.
    n_input_vertices : int or None
        After :meth:`refine_delaunay`: the input's vertex count V. Vertices
        ``0 .. V - 1`` are the input's, ``V .. n_vertices - 1`` the inserted
        ones. None for a triangulation without insertions.
    n_insertions : int
        Vertices inserted by :meth:`refine_delaunay` (``n_vertices - V``).
    inserted_faces, inserted_barycentric : (K,) int64 and (K, 3) float64 arrays, or None
        Where the inserted vertex ``V + k`` lies on the input surface: in
        input face ``inserted_faces[k]``, at barycentric coordinates
        ``inserted_barycentric[k]`` relative to ``mesh.fv_indices()[face]``
        (see :meth:`vertex_positions`).
    halfedge_directions : (2E,) float64 array or None
        After refinement, the *signpost* of every halfedge (Sharp, Soliman
        and Crane 2019): the angle at its tail, counter-clockwise, in
        ``[0, vertex_angle_sums[tail])`` (``[0, sum]`` at a boundary vertex,
        measured from its interior halfedge along the boundary).
    vertex_angle_sums : (V',) float64 array or None
        After refinement, the angle sum of every vertex (2 pi at an interior
        inserted vertex, pi at one on the boundary).
    refinement : dict or None
        After refinement: ``min_angle``, ``max_insertions``, ``max_circumradius``, ``n_boundary_splits``,
        ``n_rounds``, ``capped`` (the cap was hit) and ``n_left`` (triangles or
        boundary edges still to fix when it was).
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
    areas: np.ndarray | None = None
    halfedge_tail: np.ndarray | None = None
    mesh: object = field(default=None, compare=False, repr=False)
    n_input_vertices: int | None = None
    n_insertions: int = 0
    inserted_faces: np.ndarray | None = None
    inserted_barycentric: np.ndarray | None = None
    halfedge_directions: np.ndarray | None = None
    vertex_angle_sums: np.ndarray | None = None
    refinement: dict | None = field(default=None, compare=False)
    _cache: dict = field(default_factory=dict, init=False, compare=False, repr=False)

    def mean_edge_length(self) -> float:
        """Mean length of the edges of the triangulation (of the cover's, for a tufted cover)."""
        in_a_face = np.zeros(self.edge_lengths.size, dtype=bool)
        in_a_face[self.face_halfedges.reshape(-1) >> 1] = True
        return float(self.edge_lengths[in_a_face].mean())

    def _cotangents(self) -> np.ndarray:
        """The corner cotangents: :attr:`cotangents`, or computed from the lengths when not given."""
        if self.cotangents is not None:
            return self.cotangents
        return _operators().cotangents_from_lengths(self.lengths)

    def edge_cotan_weights(self) -> np.ndarray:
        """(E,) the cotan weight ``(cot(alpha) + cot(beta)) / 2`` of every edge (one angle on a boundary edge).

        The edge weights of the cotangent chain of
        :mod:`halfedge.operators.intrinsic` (``halfedge_cotans_from_corners``
        then ``edge_cotan_weights_from_halfedges``). After
        :func:`intrinsic_delaunay` every interior edge has a weight
        ``>= -tolerance``; a boundary edge keeps the sign of its one angle's
        cotangent. (Named after geometry-central's ``edgeCotanWeights``;
        :func:`halfedge.operators.halfedge_cotans` is the per-halfedge step.)
        """
        ops = _operators()
        cot = ops.halfedge_cotans_from_corners(self.face_halfedges, self._cotangents(),
                                               2 * self.edge_lengths.size)
        return ops.edge_cotan_weights_from_halfedges(cot)

    def laplacian(self) -> sp.csr_matrix:
        """(V, V) cotan Laplacian of the intrinsic triangulation, ``L_ij = -w_ij``, ``L_ii = sum_j w_ij``.

        Assembled per edge (one entry per halfedge plus the diagonal, see
        :func:`halfedge.operators.intrinsic.laplacian_from_edge_weights`), so
        an edge shared by two triangles is summed once, not twice. On a
        tufted cover it is folded onto the mesh's vertices:
        ``P^T L_cover P / 2`` (Sharp and Crane 2020), ``P`` the (V', V)
        0/1 matrix of :attr:`cover_vertex_of`.
        """
        ops = _operators()
        tail = self.halfedge_tail
        if tail is None:
            return self._fold(ops.cotan_laplacian_from_lengths(
                self.faces, self.lengths, self.n_cover_vertices, face_halfedges=self.face_halfedges,
                degenerate="clamp"))
        weights = self.edge_cotan_weights()
        if self.cover_vertex_of is not None:
            tail, weights = self.cover_vertex_of[tail], 0.5 * weights       # P^T L_cover P / 2
        return ops.laplacian_from_edge_weights(tail, weights, self.n_vertices)

    def mass_matrix(self, kind: str = "barycentric") -> sp.csr_matrix:
        """(V, V) mass matrix of the intrinsic triangulation.

        ``kind`` is one of :data:`halfedge.operators.intrinsic.LENGTH_MASS_KINDS`
        (see :func:`halfedge.operators.intrinsic.mass_matrix_from_lengths`);
        degenerate triangles give a third of their area to each corner. On a
        tufted cover, folded like :meth:`laplacian` (it still sums to the
        surface area).
        """
        ops = _operators()
        common = dict(degenerate="clamp", cotangents=self.cotangents, areas=self.areas)
        if kind in ops.MASS_KINDS:
            areas = ops.vertex_areas_from_lengths(self.faces, self.lengths, self.n_cover_vertices, kind, **common)
            if self.cover_vertex_of is not None:
                areas = 0.5 * np.bincount(self.cover_vertex_of, weights=areas, minlength=self.n_vertices)
            return ops.diagonal_matrix(areas)
        return self._fold(ops.mass_matrix_from_lengths(self.faces, self.lengths, self.n_cover_vertices, kind,
                                                       **common))

    def _fold(self, matrix) -> sp.csr_matrix:
        """A (V', V') matrix on the cover's vertices folded onto the mesh's, ``P^T A P / 2`` (as is without a cover)."""
        if self.cover_vertex_of is None:
            return matrix
        coo = matrix.tocoo()
        vertex_of = self.cover_vertex_of
        return _operators().canonical_csr(0.5 * coo.data, vertex_of[coo.row], vertex_of[coo.col],
                                          (self.n_vertices, self.n_vertices))

    @classmethod
    def of_mesh(cls, mesh, degenerate: str = "raise") -> "IntrinsicTriangulation":
        """The mesh's own triangulation, as an intrinsic one (no flips): its edge lengths and faces.

        The length-based operators of this class then give the mesh's
        (extrinsic) cotan Laplacian and mass matrices: this is how
        :func:`halfedge.operators.cotan_laplacian` and
        :func:`halfedge.operators.mass_matrix` compute them. (It does not
        keep the mesh, which caches it: no reference cycle; use
        :func:`refine_delaunay` on the mesh to refine it.)

        Parameters
        ----------
        mesh : SurfaceMesh
            A triangle mesh without pending deletions.
        degenerate : {"raise", "clamp"}
            See :func:`halfedge.operators.intrinsic.triangle_geometry_from_lengths`.
        """
        if not mesh.is_triangle_mesh():
            raise NotATriangleMeshError("an intrinsic triangulation needs a triangle mesh (mesh.triangulated())")
        fh = np.asarray(mesh.fh_indices(), dtype=INDEX)
        faces = np.asarray(mesh.fv_indices(), dtype=INDEX)
        lengths = face_edge_lengths(mesh.positions, faces)
        edge_lengths = np.empty(mesh.n_edges)
        for i in range(3):
            edge_lengths[fh[:, (i + 1) % 3] >> 1] = lengths[:, i]      # opposite corner i: fh[:, i + 1]
        geometry = _operators().triangle_geometry_from_lengths(lengths, degenerate)
        return cls(faces, lengths, fh, edge_lengths, mesh.n_vertices, 0, cotangents=geometry.cotangents,
                   areas=geometry.areas, halfedge_tail=np.asarray(mesh.halfedge_tail))

    def gradient_matrix(self) -> sp.csr_matrix:
        """(2F, V) gradient in the 2D frame of each intrinsic triangle.

        See :func:`halfedge.operators.intrinsic.gradient_matrix_from_lengths`.
        On a tufted cover the columns are the mesh's vertices (``G_cover P``),
        so ``G^T diag(A, A) G / 2`` is :meth:`laplacian` there (``G^T diag(A, A) G`` otherwise).
        """
        ops = _operators()
        G = ops.gradient_matrix_from_lengths(self.faces, self.lengths, self.n_cover_vertices)
        if self.cover_vertex_of is None:
            return G
        G = G.tocoo()
        return ops.canonical_csr(G.data, G.row, self.cover_vertex_of[G.col], (G.shape[0], self.n_vertices))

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

    # ------------------------------------------------------------------ refinement
    def refine_delaunay(self, min_angle: float = 25.0, max_insertions: int | None = None, *,
                        max_circumradius: float | None = None, progress=None) -> "IntrinsicTriangulation":
        """Intrinsic Delaunay refinement of the surface this triangulation is built on: a new triangulation.

        See :func:`refine_delaunay` (this method passes :attr:`mesh` and
        :attr:`mollify_epsilon` to it). The refinement always starts from
        the mesh's own triangles: a tufted cover is not refined (refinement
        splits the boundary edges that would get a negative weight instead),
        and refining a refined triangulation refines the mesh afresh with the
        new bound. ``self`` is not changed.

        Examples
        --------
        >>> import halfedge as he
        >>> idt = intrinsic_delaunay(he.shapes.icosphere(1))
        >>> refined = idt.refine_delaunay(min_angle=30.0)
        >>> refined.n_vertices - refined.n_insertions == idt.n_vertices
        True
        """
        if self.mesh is None:
            raise ValueError("refine_delaunay needs the mesh this triangulation was built on (its mesh is None): "
                             "use halfedge.intrinsic.refine_delaunay(mesh)")
        return _refine_mesh(self.mesh, self.mollify_epsilon, min_angle, max_insertions, DELAUNAY_TOLERANCE,
                            progress, max_circumradius)

    def _require_refined(self, what: str):
        if self.halfedge_directions is None:
            raise ValueError(f"{what} needs a triangulation made by refine_delaunay (it keeps the signposts)")

    def _navigator(self):
        """The walker over this triangulation and its input surface (:class:`halfedge._refine.Navigator`), made once."""
        nav = self._cache.get("navigator")
        if nav is None:
            self._require_refined("tracing")
            from . import _refine
            nav = self._cache["navigator"] = _refine.Navigator(
                self.mesh, self.face_halfedges, self.halfedge_tail, self.edge_lengths, self.halfedge_directions,
                self.vertex_angle_sums, self.inserted_faces, self.inserted_barycentric, self.boundary_vertex_mask())
        return nav

    def vertex_positions(self) -> np.ndarray:
        """(V', 3) positions in space of every vertex: the mesh's, then the inserted ones on its faces.

        An inserted vertex lies on input face ``inserted_faces[k]`` at
        barycentric coordinates ``inserted_barycentric[k]``; its position is
        that point of the (flat) input triangle.

        Examples
        --------
        >>> import halfedge as he
        >>> mesh = he.shapes.icosphere(0)
        >>> refine_delaunay(mesh).vertex_positions().shape[1]
        3
        """
        if self.mesh is None:
            raise ValueError("vertex_positions needs the mesh this triangulation was built on")
        P = np.asarray(self.mesh.positions, dtype=float)
        if not self.n_insertions:
            return P.copy()
        fv = np.asarray(self.mesh.fv_indices())
        inserted = np.einsum("ni,nij->nj", self.inserted_barycentric, P[fv[self.inserted_faces]])
        return np.vstack([P, inserted])

    def boundary_vertex_mask(self) -> np.ndarray:
        """(V',) bool: vertices on a boundary edge (a halfedge in no triangle whose twin is in one)."""
        n_h = 2 * self.edge_lengths.size
        in_face = np.zeros(n_h, dtype=bool)
        in_face[self.face_halfedges.reshape(-1)] = True
        ids = np.arange(n_h)
        boundary = ~in_face & in_face[ids ^ 1]
        mask = np.zeros(self.n_cover_vertices, dtype=bool)
        if self.halfedge_tail is not None:
            mask[self.halfedge_tail[boundary]] = True
        return mask

    def corner_angles(self) -> np.ndarray:
        """(F, 3) float64: the angle (radians) at corner ``i`` of every triangle, from its lengths."""
        cot = self._cotangents()
        return np.arctan2(1.0, cot)

    def angle_sums(self) -> np.ndarray:
        """(V',) float64: the sum of the corner angles at every vertex (the cone angle; pi-ish on a boundary)."""
        return np.bincount(self.faces.reshape(-1), weights=self.corner_angles().reshape(-1),
                           minlength=self.n_cover_vertices)

    def faces_at_sharp_vertices(self, threshold: float = 60.0) -> np.ndarray:
        """(F,) bool: triangles with a corner at a vertex whose angle sum is below ``threshold`` degrees.

        No triangulation gives every triangle around such a vertex an angle
        of 30 degrees or more, so :meth:`refine_delaunay` leaves these
        triangles as they are (Sharp, Soliman and Crane 2019, section 6.3):
        they are the exceptions to its angle bound.
        """
        sharp = self.angle_sums() < math.radians(threshold)
        return sharp[self.faces].any(axis=1)

    def trace_halfedges(self, halfedges):
        """Where each intrinsic halfedge ends when walked on the input surface: ``(input faces, barycentric)``.

        The walk leaves the halfedge's tail in the direction of its signpost
        and goes straight across the input triangles for the halfedge's
        length; on a consistent triangulation it ends at the tip's location
        (the tests check it). Needs a triangulation made by :meth:`refine_delaunay`.

        Parameters
        ----------
        halfedges : (n,) int array

        Returns
        -------
        faces : (n,) int64 array
        barycentric : (n, 3) float64 array
        """
        return self._navigator().trace_halfedges(halfedges)

    def locate(self, input_faces, barycentric):
        """Points of the input surface as points of this (refined) triangulation: ``(faces, barycentric)``.

        Parameters
        ----------
        input_faces : (n,) int array
        barycentric : (n, 3) float array
            Relative to ``mesh.fv_indices()[input_faces]``.

        Returns
        -------
        faces : (n,) int64 array
            Intrinsic triangles (rows of :attr:`faces`).
        barycentric : (n, 3) float64 array
            Relative to ``faces[...]`` of this triangulation.
        """
        return self._navigator().to_intrinsic(input_faces, barycentric)

    def input_location(self, faces, barycentric):
        """Points of this (refined) triangulation as points of the input surface: ``(input faces, barycentric)``.

        The inverse of :meth:`locate`.
        """
        return self._navigator().to_input(faces, barycentric)


#: Triangles (or flips) per block of the vectorized passes below: the temporaries stay in cache.
_BLOCK = 8192


def _blocks(n: int):
    return [slice(start, min(n, start + _BLOCK)) for start in range(0, n, _BLOCK)]


def face_edge_lengths(vertices, faces) -> np.ndarray:
    """(F, 3) float64: ``lengths[f, i]`` = length of the edge opposite corner ``i`` of ``faces[f]``.

    Parameters
    ----------
    vertices : (V, 3) float array
    faces : (F, 3) int array

    Returns
    -------
    (F, 3) float64 array
        Column-major (each column contiguous), ``|x[faces[f, i + 2]] - x[faces[f, i + 1]]|``.

    Examples
    --------
    >>> face_edge_lengths([[0, 0, 0], [3, 0, 0], [0, 4, 0]], [[0, 1, 2]]).tolist()
    [[5.0, 4.0, 3.0]]
    """
    points = np.ascontiguousarray(np.asarray(vertices, dtype=np.float64).T)    # (3, V)
    faces = np.asarray(faces)
    lengths = np.empty((3, faces.shape[0]))
    for part in _blocks(faces.shape[0]):
        x = points.take(faces[part].T, axis=1)                     # (component, corner, block)
        for i in range(3):
            d = x[:, (i + 2) % 3] - x[:, (i + 1) % 3]
            # scale before squaring (by an exact power of two) where a square could under- or overflow
            peak = np.abs(d).max(axis=0)
            k = None
            if not ((peak > 2.0 ** -500) & (peak < 2.0 ** 500)).all():
                _, k = np.frexp(peak)
                k[~np.isfinite(peak)] = 0
                d = np.ldexp(d, -k)
            d *= d
            total = d[0] + d[1]
            total += d[2]
            if k is None:
                np.sqrt(total, out=lengths[i, part])
            else:
                np.sqrt(total, out=total)
                with np.errstate(over="ignore"):
                    np.ldexp(total, k, out=lengths[i, part])
    return lengths.T


def intrinsic_delaunay(mesh, tolerance: float = DELAUNAY_TOLERANCE, *,
                       mollify_factor: float = 0.0, tufted: bool = False) -> IntrinsicTriangulation:
    """Flip non-Delaunay interior edges, by edge lengths, until every edge is Delaunay.

    Starts from the mesh's edge lengths; an interior edge is flipped when
    ``cot(alpha) + cot(beta) < -tolerance`` (alpha, beta the angles opposite it).
    The flips run in vectorized rounds (:func:`_flip_rounds`): each round
    picks non-Delaunay edges no two of which share a triangle, so that their
    flips are independent, flips them all at once and tests the edges of the
    flipped quads again. The last few flips of long chains run one by one
    from a worklist. The mesh is not changed.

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

    Examples
    --------
    >>> import halfedge as he
    >>> strip = he.SurfaceMesh([[0, 0, 0], [1, -0.1, 0], [2, 0, 0], [1, 0.1, 0]], [[0, 1, 2], [0, 2, 3]])
    >>> intrinsic_delaunay(strip).n_flips       # the long diagonal 0-2 is flipped to 1-3
    1
    """
    if not mesh.is_triangle_mesh():
        raise NotATriangleMeshError("intrinsic_delaunay needs a triangle mesh (mesh.triangulated() makes one)")
    if not (mollify_factor >= 0 and math.isfinite(mollify_factor)):
        raise MeshError(f"mollify_factor must be a finite number >= 0, got {mollify_factor!r}")
    nxt, face, tail, face_halfedge, corners, cover_vertex_of = _connectivity(mesh, tufted)
    opposite = _opposite_halfedges(nxt, face_halfedge)              # (3, F): the halfedge of each side
    lengths, length, epsilon = _lengths(mesh.positions, corners, opposite, nxt.size // 2, mollify_factor)
    n_flips, halfedge_cot, four_area = _flip_all(lengths, opposite, nxt, tail, face, length, face_halfedge,
                                                 tolerance)
    return _triangulation(mesh.n_vertices, n_flips, epsilon, cover_vertex_of, nxt, tail, length, face_halfedge,
                          halfedge_cot, four_area, mesh)


def refine_delaunay(mesh, min_angle: float = 25.0, max_insertions: int | None = None, *,
                    max_circumradius: float | None = None, mollify_factor: float = 0.0,
                    tolerance: float = DELAUNAY_TOLERANCE, progress=None) -> IntrinsicTriangulation:
    """Intrinsic Delaunay refinement: insert vertices until every triangle's angles are at least ``min_angle``.

    Chew's second algorithm on edge lengths (Sharp, Soliman and Crane 2019,
    *Navigating intrinsic triangulations*, section 6.3): starting from the
    intrinsic Delaunay triangulation of the mesh, the circumcentre of every
    triangle with an angle below the bound is inserted, found by walking
    from the triangle's barycentre straight across the intrinsic triangles;
    a circumcentre beyond a boundary edge splits that edge at its midpoint
    instead, and so does a boundary edge opposite an obtuse angle (so that
    every cotan weight, boundary edges included, is non-negative). Edge flips
    restore the Delaunay property after each round of insertions. Every
    inserted vertex's location on the input surface (input face and
    barycentric coordinates) is found by walking one of its new edges on
    the input triangles, using the *signposts* (the direction of every
    halfedge at its tail) that the flips and insertions keep up to date.
    The rounds are vectorized: each inserts an independent set of points
    (no two change the same triangle or neighbouring ones), largest
    circumradius first. The mesh is not changed; the result's first V
    vertices are the mesh's.

    Termination: triangles with a corner at a vertex whose angle sum (cone
    angle, or interior angle at a boundary vertex) is below 60 degrees are
    left alone (no triangulation around such a vertex meets a 30 degree
    bound; :meth:`IntrinsicTriangulation.faces_at_sharp_vertices`), so are
    corners of degree one, the bound is at most 30 degrees, and at most
    ``max_insertions`` vertices are inserted (a :class:`RefinementCapWarning`
    names the cap when it stops the refinement).

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh without pending deletions.
    min_angle : float, optional
        The angle bound in degrees, in (0, 30] (default 25, as geometry-central).
    max_insertions : int, optional
        The cap on inserted vertices; default ``10 V + 1000`` (plus
        ``2 A / max_circumradius^2`` with a size bound, A the area).
    max_circumradius : float, optional
        A size bound as well (geometry-central's ``circumradiusThresh``):
        triangles whose circumradius is larger are refined too, which
        upsamples a coarse mesh without changing its surface. None: no bound.
    mollify_factor : float, optional
        Intrinsic mollification as in :func:`intrinsic_delaunay` (0: none).
    tolerance : float, optional
        Delaunay flip tolerance, as in :func:`intrinsic_delaunay`.
    progress : bool or callable, optional
        True: a tqdm counter of insertions (on a terminal); a callable is
        called with the number of insertions so far after every round.

    Returns
    -------
    IntrinsicTriangulation
        With ``n_vertices = V + n_insertions``, ``n_input_vertices = V``, the
        inserted vertices' ``inserted_faces`` / ``inserted_barycentric``,
        the signposts and the ``refinement`` statistics. Its operators
        (:meth:`~IntrinsicTriangulation.laplacian`, ...) act on all V' vertices.

    Raises
    ------
    NotATriangleMeshError
        The mesh has a face with more than three sides.
    ValueError
        ``min_angle`` outside (0, 30], or ``max_insertions`` not an integer >= 0.
    DegenerateGeometryError
        A triangle has zero area (use ``mollify_factor``).

    Warns
    -----
    RefinementCapWarning
        The cap stopped the refinement: some triangles are still below the bound.

    Examples
    --------
    >>> import numpy as np
    >>> import halfedge as he
    >>> square = he.SurfaceMesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.02, 0]],
    ...                         [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])     # slivers of 2.3 degrees
    >>> refined = refine_delaunay(square, min_angle=25.0)
    >>> refined.n_insertions, bool(np.degrees(refined.corner_angles()).min() >= 25.0)
    (34, True)
    >>> bool(abs(refined.areas.sum() - 1.0) < 1e-14)      # the same surface: the same area
    True
    >>> refined.vertex_positions()[4:6].tolist()           # an input vertex, then the first inserted one
    [[0.5, 0.02, 0.0], [0.5, 0.0, 0.0]]
    """
    if not mesh.is_triangle_mesh():
        raise NotATriangleMeshError("refine_delaunay needs a triangle mesh (mesh.triangulated() makes one)")
    if not (mollify_factor >= 0 and math.isfinite(mollify_factor)):
        raise MeshError(f"mollify_factor must be a finite number >= 0, got {mollify_factor!r}")
    epsilon = 0.0
    if mollify_factor > 0 and mesh.n_faces:
        lengths = face_edge_lengths(mesh.positions, mesh.fv_indices())
        epsilon = mollification_epsilon(lengths, mollify_factor * float(mesh_edge_lengths(mesh).mean()))
    return _refine_mesh(mesh, epsilon, min_angle, max_insertions, tolerance, progress, max_circumradius)


def mesh_edge_lengths(mesh) -> np.ndarray:
    """(E,) length of every edge of the mesh (``hypot``: no overflow for coordinates up to ~1e307).

    >>> from halfedge import shapes
    >>> mesh_edge_lengths(shapes.grid(1, 1).with_positions(shapes.grid(1, 1).positions * 1e300)).max()
    np.float64(1.4142135623730952e+300)
    """
    points = np.ascontiguousarray(np.asarray(mesh.positions, dtype=float).T)      # (3, V)
    tail = np.asarray(mesh.halfedge_tail)
    with np.errstate(over="ignore"):         # an overflowing difference is inf, refused by the callers by name
        d = points.take(tail[1::2], axis=1) - points.take(tail[0::2], axis=1)  # take: faster than [idx] on (V, 3)
    return np.hypot(np.hypot(d[0], d[1]), d[2])


def _check_min_angle(min_angle) -> float:
    if isinstance(min_angle, bool) or not isinstance(min_angle, numbers.Real) or not (
            0.0 < float(min_angle) <= MAX_MIN_ANGLE):
        raise ValueError(f"min_angle must be a number of degrees in (0, {MAX_MIN_ANGLE:g}] (Chew's algorithm "
                         f"terminates only up to {MAX_MIN_ANGLE:g} degrees), got {min_angle!r}")
    return float(min_angle)


def _check_cap(max_insertions, n_vertices: int, size_term: float = 0.0) -> int:
    if max_insertions is None:
        return INSERTIONS_PER_VERTEX * n_vertices + MIN_INSERTION_CAP + int(math.ceil(size_term))
    if isinstance(max_insertions, bool) or not isinstance(max_insertions, numbers.Integral) or max_insertions < 0:
        raise ValueError(f"max_insertions must be an integer >= 0 (or None for the default "
                         f"{INSERTIONS_PER_VERTEX} V + {MIN_INSERTION_CAP}), got {max_insertions!r}")
    return int(max_insertions)


def _progress(progress):
    """``(callback, close)`` for the ``progress`` argument of :func:`refine_delaunay`."""
    if callable(progress):
        return progress, lambda: None
    if not progress:
        return None, lambda: None
    try:
        from tqdm.auto import tqdm
    except ImportError:
        return None, lambda: None
    bar = tqdm(desc="intrinsic Delaunay refinement", unit=" insertions", disable=None, leave=False)

    def callback(n):
        bar.update(n - bar.n)
    return callback, bar.close


def _refine_mesh(mesh, epsilon, min_angle, max_insertions, tolerance, progress,
                 max_circumradius=None) -> IntrinsicTriangulation:
    """:func:`refine_delaunay` once the lengths' mollification constant ``epsilon`` is known."""
    from . import _refine
    if not mesh.is_triangle_mesh():
        raise NotATriangleMeshError("refine_delaunay needs a triangle mesh (mesh.triangulated() makes one)")
    min_angle = _check_min_angle(min_angle)
    size_term = 0.0
    if max_circumradius is not None:
        if isinstance(max_circumradius, bool) or not isinstance(max_circumradius, numbers.Real) or not (
                float(max_circumradius) > 0):
            raise ValueError(f"max_circumradius must be a positive length or None, got {max_circumradius!r}")
        max_circumradius = float(max_circumradius)
        if math.isfinite(max_circumradius) and mesh.n_faces:
            area = float(_operators().face_areas_from_lengths(
                face_edge_lengths(mesh.positions, mesh.fv_indices())).sum())
            size_term = 2.0 * area / max_circumradius ** 2
    cap = _check_cap(max_insertions, mesh.n_vertices, size_term)
    mesh.fh_indices()                                   # refuses a mesh with pending deletions
    callback, close = _progress(progress)
    try:
        r = _refine.refine(mesh, epsilon, min_angle, cap, tolerance, callback,
                           math.inf if max_circumradius is None else max_circumradius)
    finally:
        close()
    tri = _triangulation(r.n_vertices, r.n_flips, epsilon, None, r.nxt, r.tail, r.length, r.face_halfedge,
                         None, None, mesh)
    info = dict(min_angle=min_angle, max_insertions=cap, max_circumradius=max_circumradius,
                n_boundary_splits=r.n_boundary_splits,
                n_rounds=r.n_rounds, capped=r.cap_hit, n_left=r.n_left)
    tri = replace(tri, n_input_vertices=r.n_input_vertices, n_insertions=r.n_insertions,
                  inserted_faces=r.inserted_faces, inserted_barycentric=r.inserted_barycentric,
                  halfedge_directions=r.direction, vertex_angle_sums=r.angle_sum, refinement=info)
    if r.cap_hit:
        warnings.warn(
            f"refine_delaunay stopped at its insertion cap max_insertions={cap} with {r.n_left} triangles (or "
            f"boundary edges opposite an obtuse angle) still below min_angle={min_angle:g} degrees: raise "
            f"max_insertions or lower min_angle", RefinementCapWarning, stacklevel=3)
    return tri


def _connectivity(mesh, tufted: bool):
    """Copies of the halfedge arrays that the flips change (of the tufted cover if asked and there is a boundary).

    Returns ``(next, face, tail, face_halfedge, corners, cover_vertex_of)``;
    ``corners`` (F, 3) are the faces' corners as mesh vertices.
    """
    fh = mesh.fh_indices()                         # also refuses a mesh with pending deletions
    nxt = np.array(mesh.halfedge_next, dtype=INDEX)
    face = np.array(mesh.halfedge_face, dtype=INDEX)
    tail = np.array(mesh.halfedge_tail, dtype=INDEX)
    face_halfedge = np.array(fh[:, 0], dtype=INDEX)
    if not (tufted and fh.shape[0] and (face < 0).any()):
        return nxt, face, tail, face_halfedge, mesh.fv_indices(), None
    nxt, face, tail, face_halfedge, cover_vertex_of = _tufted_cover(mesh, nxt, face, tail, face_halfedge)
    h1 = nxt[face_halfedge]
    corners = cover_vertex_of[np.stack([tail[face_halfedge], tail[h1], tail[nxt[h1]]], axis=1)]
    return nxt, face, tail, face_halfedge, corners, cover_vertex_of


def _lengths(positions, corners, opposite, n_edges: int, mollify_factor: float):
    """``(lengths, length, epsilon)``: (3, F) side lengths, (E,) edge lengths, the mollification constant.

    Edges in no face (the tufted cover's unused slots) get length 0.
    """
    lengths = face_edge_lengths(positions, corners).T                # (3, F): the side opposite each corner
    length = np.zeros(n_edges)
    in_a_face = np.zeros(n_edges, dtype=bool)
    for i in range(3):
        length[opposite[i] >> 1] = lengths[i]
        in_a_face[opposite[i] >> 1] = True
    epsilon = 0.0
    if lengths.size and mollify_factor > 0:
        epsilon = mollification_epsilon(lengths.T, mollify_factor * length[in_a_face].mean())
        lengths += epsilon
        length[in_a_face] += epsilon
    return lengths, length, epsilon


def _flip_all(lengths, opposite, nxt, tail, face, length, face_halfedge, tolerance):
    """Flip until every interior edge is Delaunay: vectorized rounds, then one by one.

    Returns ``(n_flips, halfedge_cot, four_area)``: the (H,) cotangent
    opposite every face halfedge and the (F,) four times the areas, kept up
    to date by the rounds (None when the one-by-one flips changed something,
    or for a mesh without faces).
    """
    if not lengths.size:
        return 0, None, None
    corner_cotangents = _operators().corner_cotangents
    # the cotangent opposite every halfedge of a triangle; +inf on the boundary, so that the
    # Delaunay test cot[2e] + cot[2e + 1] < -tolerance never picks a boundary edge
    cot, four_area = corner_cotangents(*lengths)
    halfedge_cot = np.full(nxt.size, np.inf)
    for i in range(3):
        halfedge_cot[opposite[i]] = cot[i]
    pairs = halfedge_cot.reshape(-1, 2)
    with np.errstate(invalid="ignore"):               # inf - inf at a zero-area triangle on the boundary
        first = np.flatnonzero(pairs[:, 0] + pairs[:, 1] < -tolerance)
        n_flips, left = _flip_rounds(first, nxt, tail, face, length, face_halfedge, halfedge_cot, four_area,
                                     tolerance, corner_cotangents)
    if left.size:   # memoryviews: Python-int indexing of the same buffers, no copies
        n_more = _flip_to_delaunay(left.tolist(), memoryview(nxt), memoryview(face), memoryview(tail),
                                   memoryview(length), memoryview(face_halfedge), tolerance)
        if n_more:
            return n_flips + n_more, None, None           # the one-by-one flips do not maintain them
    return n_flips, halfedge_cot, four_area


def _opposite_halfedges(nxt, face_halfedge) -> np.ndarray:
    """(3, F) int: the halfedge opposite corner ``i`` of every face (``face_halfedges[:, i + 1]``)."""
    opposite = np.empty((3, face_halfedge.size), dtype=INDEX)
    opposite[2] = face_halfedge
    np.take(nxt, face_halfedge, out=opposite[0])
    np.take(nxt, opposite[0], out=opposite[1])
    return opposite


def _triangulation(n_vertices, n_flips, epsilon, cover_vertex_of, nxt, tail, length, face_halfedge,
                   halfedge_cot, four_area, mesh=None) -> IntrinsicTriangulation:
    """The :class:`IntrinsicTriangulation` of the flipped arrays; cotangents recomputed where not kept."""
    opposite = _opposite_halfedges(nxt, face_halfedge)
    face_halfedges = np.empty((face_halfedge.size, 3), dtype=INDEX)
    face_halfedges[:, 0], face_halfedges[:, 1], face_halfedges[:, 2] = opposite[2], opposite[0], opposite[1]
    faces = tail[face_halfedges]
    lengths = np.empty(opposite.shape)                                # (3, F): the side opposite each corner
    cotangents = areas = None
    for i in range(3):
        np.take(length, opposite[i] >> 1, out=lengths[i])
    lengths = lengths.T                                               # (F, 3), column-major
    if halfedge_cot is not None:
        cotangents = halfedge_cot[opposite].T
        areas = 0.25 * four_area
    if cotangents is None or not np.isfinite(cotangents).all():
        # recomputed, or naming a zero-area face
        geometry = _operators().triangle_geometry_from_lengths(lengths, "raise")
        cotangents, areas = geometry.cotangents, geometry.areas
    return IntrinsicTriangulation(faces, lengths, face_halfedges, length, n_vertices, n_flips, epsilon,
                                  cover_vertex_of, cotangents, areas, tail, mesh)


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


def _flip_rounds(active, nxt, tail, face, length, face_halfedge, halfedge_cot, four_area, tolerance,
                 corner_cotangents):
    """Vectorized flip rounds over the arrays (changed in place).

    ``active``: the non-Delaunay interior edges. ``halfedge_cot`` (H,): the
    cotangent opposite every halfedge of a triangle (+inf on the boundary)
    and ``four_area`` (F,): four times each triangle's area, both kept up to
    date with ``corner_cotangents`` (:func:`halfedge.operators.intrinsic.corner_cotangents`).
    A round has three passes: pick independent flips, flip them (new lengths,
    cotangents, areas and connectivity), test the four outer edges of every
    flipped quad. Returns ``(n_flips, left)``: the flips done, and the
    non-Delaunay edges left when a round would have fewer than
    ``_MIN_ROUND`` of them.
    """
    n_flips = 0
    unowned = np.iinfo(INDEX).max
    owner = np.full(face_halfedge.size, unowned, dtype=INDEX)
    slot = np.empty(length.size, dtype=INDEX)
    while active.size >= _MIN_ROUND:
        edges, waiting = _independent_flips(active, face, owner, unowned)
        outer = _flip(edges, nxt, tail, face, length, face_halfedge, halfedge_cot, four_area, corner_cotangents)
        # the outer edges, tested again: their cotangent on the flipped side is the one just computed
        touched = [g[cot + halfedge_cot[g ^ 1] < -tolerance] >> 1 for g, cot in outer]
        active = np.concatenate([waiting] + touched)
        slot[active] = np.arange(active.size)           # dedupe in O(size): keep each edge's last copy
        active = active[slot[active] == np.arange(active.size)]
        n_flips += edges.size
    return n_flips, active


def _independent_flips(active, face, owner, unowned):
    """``(edges, waiting)``: the candidates that are the lowest-numbered of both their triangles, and the rest.

    No two of ``edges`` share a triangle, so they can be flipped at once;
    the lowest candidate overall is always among them. ``owner`` (F,) is
    scratch space, all ``unowned`` before and after.
    """
    sides = face.reshape(-1, 2)[active]                  # (n, 2): the two triangles of each candidate
    fa, fb = sides[:, 0], sides[:, 1]
    np.minimum.at(owner, fa, active)
    np.minimum.at(owner, fb, active)
    chosen = (owner[fa] == active) & (owner[fb] == active)
    owner[fa] = unowned
    owner[fb] = unowned
    return active[chosen], active[~chosen]


def _flip(edges, nxt, tail, face, length, face_halfedge, halfedge_cot, four_area, corner_cotangents):
    """Flip independent interior edges at once: lengths, cotangents, areas and connectivity.

    Edge ``e`` has halfedges ``a0 = 2e`` (triangle ``fa = a0, a1, a2``, i -> j
    -> k) and ``b0 = 2e + 1`` (``fb = b0, b1, b2``, j -> i -> m); after the
    flip ``a0`` goes m -> k in ``fa = a0, a2, b1`` and ``b0`` k -> m in
    ``fb = b0, b2, a1``. Returns the four outer halfedges with the
    cotangent now opposite each: ``[(a1, .), (a2, .), (b1, .), (b2, .)]``.
    """
    a0 = 2 * edges
    b0 = a0 + 1
    a1, b1 = nxt[a0], nxt[b0]
    a2, b2 = nxt[a1], nxt[b1]
    fa, fb = face[a0], face[b0]
    la1, la2, lb1, lb2 = length[a1 >> 1], length[a2 >> 1], length[b1 >> 1], length[b2 >> 1]
    l_new = _flipped_length(length[edges], la1, la2, lb1, lb2)
    cot_a, four_a = corner_cotangents(l_new, la2, lb1)        # opposite a0, a2, b1
    cot_b, four_b = corner_cotangents(l_new, lb2, la1)        # opposite b0, b2, a1
    length[edges] = l_new
    halfedge_cot[a0], halfedge_cot[a2], halfedge_cot[b1] = cot_a
    halfedge_cot[b0], halfedge_cot[b2], halfedge_cot[a1] = cot_b
    four_area[fa] = four_a
    four_area[fb] = four_b
    va1, vb1 = tail[a2], tail[b2]                           # k and m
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
    return [(a1, cot_b[2]), (a2, cot_a[1]), (b1, cot_a[2]), (b2, cot_b[1])]


def _flipped_length(l0, la1, la2, lb1, lb2) -> np.ndarray:
    """Length of the other diagonal of quads laid out in the plane (blocked).

    The edge ``l0`` goes from the origin to ``(l0, 0)``; the apex ``k`` of the
    triangle (l0, la1, la2) lies above it, at distance ``la2`` from the origin,
    the apex ``m`` of (l0, lb1, lb2) below, at distance ``lb1``.
    """
    out = np.empty(l0.size)
    for part in _blocks(l0.size):
        d0, a1, a2, b1, b2 = l0[part], la1[part], la2[part], lb1[part], lb2[part]
        d0_sq, a2_sq, b1_sq = d0 * d0, a2 * a2, b1 * b1
        half_inverse = 0.5 / d0
        xk = (d0_sq + a2_sq - a1 * a1) * half_inverse
        yk = np.sqrt(np.maximum(a2_sq - xk * xk, 0.0))
        xm = (d0_sq + b1_sq - b2 * b2) * half_inverse
        ym = np.sqrt(np.maximum(b1_sq - xm * xm, 0.0))      # below the axis: -ym
        xk -= xm
        yk += ym
        xk *= xk
        yk *= yk
        xk += yk
        np.sqrt(xk, out=out[part])
    return out



def _flip_to_delaunay(worklist, nxt, face, tail, length, face_halfedge, tolerance) -> int:
    """The flip loop, one edge at a time (integer handles, as in :meth:`halfedge.SurfaceMesh.flip_edge`).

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
