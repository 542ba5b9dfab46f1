"""Hole filling (Liepa 2003): triangulate each boundary loop, refine the patch, fair it.

:func:`fill_holes` closes boundary loops in three steps, after Peter Liepa's
*Filling holes in meshes* (SGP 2003):

1. **triangulation**: the polygon of a loop's vertices is triangulated by
   dynamic programming over its sub-polygons ``(i, ..., j)``, minimising
   first the largest dihedral angle between neighbouring triangles (the
   mesh's faces across the loop included), then the total area (Liepa's
   weight, after Barequet and Sharir). A triangulation that would add an
   edge the mesh already has is never chosen. One DP level (all
   sub-polygons of one size) is one numpy step;
2. **refinement**: the patch is remeshed (split, collapse, flip towards
   valence 6, tangential relaxation; :class:`halfedge.modeling.remeshing.Remesher`)
   to the mean edge length of the faces along the loops, the mesh around it
   locked;
3. **fairing**: the new vertices solve ``L M^-1 L x = 0`` (cotan Laplacian
   ``L``, lumped mass ``M`` of the filled mesh) with every other vertex
   fixed: a membrane-bending-smooth patch that meets the surface with
   continuous tangent planes (Liepa's "umbrella" fairing, with cotan
   weights).
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import MeshError
from ..mesh import SurfaceMesh
from .carry import carry_face_data, carry_vertex_data
from .closest import ClosestPoint
from .remeshing import Remesher
from .vectors import cross, dot

__all__ = ["fill_holes", "triangulate_loop"]

#: Refinement iterations of the patch (each: split, collapse, flip, relax).
REFINE_ITERATIONS = 4

#: Two maximal dihedral angles closer than this (radians) tie; the smaller area wins.
ANGLE_TIE = 1e-9


def triangulate_loop(points: np.ndarray, outside_normals: np.ndarray, forbidden=None) -> np.ndarray:
    """Liepa's minimum-weight triangulation of a closed polygon: (n - 2, 3) indices into ``points``.

    Weight of a triangulation: the pair (largest dihedral angle between two
    adjacent triangles, total area), compared lexicographically. Cost: about
    ``n^3 / 6`` candidate triangles (a 500-vertex loop: 2e7, about 5 s) and
    ``O(n^2)`` memory, one numpy step per sub-polygon size.

    Parameters
    ----------
    points : (n, 3) float array
        The polygon's vertices in order (n >= 3); a triangle ``(i, k, j)``
        with ``i < k < j`` has the orientation of the polygon.
    outside_normals : (n, 3) float array
        Unit normal of the face across polygon edge ``(i, i + 1 mod n)``
        (zero: no face there).
    forbidden : (n, n) bool array, optional
        Chords ``(i, j)`` that may not be used (edges the mesh already has).

    Returns
    -------
    (n - 2, 3) int64 array
        The triangles, each ``(i, k, j)`` with ``i < k < j``.

    Raises
    ------
    MeshError
        No triangulation avoids the forbidden chords.

    Examples
    --------
    >>> square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    >>> triangulate_loop(square, np.zeros((4, 3))).tolist()
    [[0, 1, 3], [1, 2, 3]]
    """
    P = np.asarray(points, dtype=np.float64)
    n = P.shape[0]
    if n < 3:
        raise MeshError(f"triangulate_loop: a polygon needs 3 vertices, got {n}")
    angle = np.full((n, n), np.inf)        # largest dihedral angle inside sub-polygon (i..j)
    area = np.full((n, n), np.inf)
    normal = np.zeros((n, n, 3))           # normal of the triangle on chord (i, j), inside (i..j)
    best = np.full((n, n), -1, dtype=np.int64)
    i1 = np.arange(n - 1)
    angle[i1, i1 + 1] = 0.0
    area[i1, i1 + 1] = 0.0
    normal[i1, i1 + 1] = outside_normals[:-1]
    bad = np.zeros((n, n), dtype=bool) if forbidden is None else np.array(forbidden, dtype=bool)
    bad[i1, i1 + 1] = bad[0, n - 1] = False                  # the polygon's own edges

    def between(u, v):                     # dihedral angle between unit normals (pi/2 against a zero normal)
        c = np.clip(dot(u, v), -1.0, 1.0)
        return np.arccos(c)

    for d in range(2, n):
        I = np.arange(n - d)
        J = I + d
        K = I[:, None] + np.arange(1, d)[None, :]             # (m, d - 1) candidates
        Ib, Jb = np.broadcast_to(I[:, None], K.shape), np.broadcast_to(J[:, None], K.shape)
        t = cross(P[K] - P[Ib], P[Jb] - P[Ib])                 # triangle (i, k, j)
        two_area = np.sqrt(dot(t, t))
        nt = t / np.maximum(two_area, 1e-300)[..., None]
        worst = np.maximum.reduce([angle[Ib, K], angle[K, Jb], between(nt, normal[Ib, K]), between(nt, normal[K, Jb])])
        if d == n - 1:                                         # the last triangle meets the face across (n-1, 0)
            worst = np.maximum(worst, between(nt, np.broadcast_to(outside_normals[-1], nt.shape)))
        total = area[Ib, K] + area[K, Jb] + 0.5 * two_area
        worst = np.where(bad[Ib, K] | bad[K, Jb] | (two_area <= 0), np.inf, worst)
        low = worst.min(axis=1)
        tied = worst <= low[:, None] + ANGLE_TIE
        pick = np.argmin(np.where(tied, total, np.inf), axis=1)
        rows = np.arange(I.size)
        angle[I, J] = np.where(bad[I, J] & (d < n - 1), np.inf, worst[rows, pick])
        area[I, J] = total[rows, pick]
        normal[I, J] = nt[rows, pick]
        best[I, J] = K[rows, pick]
    if not np.isfinite(angle[0, n - 1]):
        raise MeshError(f"fill_holes: no triangulation of a {n}-vertex loop avoids the mesh's existing edges")
    triangles = []
    stack = [(0, n - 1)]
    while stack:                                                # n - 2 triangles: read the choices back
        i, j = stack.pop()
        if j - i < 2:
            continue
        k = int(best[i, j])
        triangles.append((i, k, j))
        stack += [(i, k), (k, j)]
    return np.array(sorted(triangles), dtype=np.int64).reshape(-1, 3)


def _loops_to_fill(mesh, max_boundary_length):
    loops = [np.asarray(loop, dtype=np.int64) for loop in mesh.boundary_loops()]
    tail = np.asarray(mesh.halfedge_tail)
    keep, skipped = [], []
    for h in loops:
        v = tail[h]
        if max_boundary_length is not None and h.size > max_boundary_length:
            continue
        if np.unique(v).size != v.size:                      # pinched loop: filling would make it non-manifold
            skipped.append(int(v[0]))
            continue
        keep.append(h)
    if skipped:
        warnings.warn(f"fill_holes: boundary loops through a vertex twice (at vertices {skipped[:5]}) are left "
                      "open", stacklevel=3)
    return keep


def _face_normals(X, fv):
    n = cross(X[fv[:, 1]] - X[fv[:, 0]], X[fv[:, 2]] - X[fv[:, 0]])
    return n / np.maximum(np.sqrt(dot(n, n)), 1e-300)[:, None]


def _fair(X, faces, free):
    """Positions with the ``free`` vertices moved to solve ``L M^-1 L x = 0`` (others fixed) and the weights."""
    from halfedge.operators import cotan_laplacian, mass_matrix
    mesh = SurfaceMesh(X, faces)
    L = cotan_laplacian(mesh, degenerate="clamp")
    M = mass_matrix(mesh, degenerate="clamp")
    m = np.maximum(M.diagonal(), 1e-300)
    A = (L @ sp.diags(1.0 / m) @ L).tocsr()
    f = np.flatnonzero(free)
    c = np.flatnonzero(~free)
    Aff = A[f][:, f].tocsc()
    Afc = A[f][:, c]
    touched = np.flatnonzero(np.asarray(abs(Afc).sum(axis=0)).ravel() > 0)
    solve = spla.splu(Aff)
    W = -solve.solve(Afc[:, touched].toarray())               # (free, touched): each free vertex's weights
    weights = sp.csr_matrix((np.ones(c.size), (c, c)), shape=(X.shape[0], X.shape[0]))
    rows = np.repeat(f, touched.size)
    cols = np.tile(c[touched], f.size)
    weights = weights + sp.csr_matrix((W.ravel(), (rows, cols)), shape=weights.shape)
    return np.asarray(weights @ X), weights


def fill_holes(mesh, max_boundary_length: int | None = None, *, refine: bool = True, fair: bool = True) -> SurfaceMesh:
    """Close the boundary loops of a triangle mesh (Liepa 2003): triangulate, refine, fair.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh. Not changed.
    max_boundary_length : int, optional
        Fill only loops of at most this many boundary edges (None: every
        loop). A loop through one vertex twice is left open (warning).
    refine : bool
        Remesh the patches towards the mean edge length of the faces along
        the loops (default); False keeps the bare triangulation (no new
        vertices).
    fair : bool
        Move the patch's new vertices to the bi-Laplacian solution (default;
        no effect without ``refine``).

    Returns
    -------
    SurfaceMesh
        A new mesh: the input's vertices first (same ids and positions),
        then the patches' vertices. ``vertex_data``: input rows kept, new
        vertices get the fairing (or refinement) combination of input rows
        (floats) or the row of largest weight (other dtypes); ``face_data``:
        input faces keep their rows, a new face takes the row of the input
        face nearest its centroid.

    Raises
    ------
    MeshError
        Polygon faces (``NotATriangleMeshError``), no faces, a bad
        ``max_boundary_length``, a loop whose every triangulation repeats an
        existing edge.

    Examples
    --------
    >>> from halfedge import shapes
    >>> closed = fill_holes(shapes.open_cone(8))
    >>> closed.is_closed(), closed.euler_characteristic()
    (True, 2)
    """
    mesh.require_triangles("fill_holes")
    if mesh.n_faces == 0:
        raise MeshError("fill_holes: the mesh has no faces")
    if max_boundary_length is not None:
        if int(max_boundary_length) != max_boundary_length or max_boundary_length < 3:
            raise MeshError(f"fill_holes: max_boundary_length must be an integer >= 3, got {max_boundary_length!r}")
        max_boundary_length = int(max_boundary_length)
    X = np.array(mesh.positions, dtype=np.float64)
    fv = np.asarray(mesh.fv_indices(), dtype=np.int64)
    loops = _loops_to_fill(mesh, max_boundary_length)
    if not loops:
        out = SurfaceMesh(X, fv)
        carry_vertex_data(mesh, out, sp.identity(mesh.n_vertices, format="csr"))
        carry_face_data(mesh, out, np.arange(mesh.n_faces))
        return out
    tail = np.asarray(mesh.halfedge_tail)
    hface = np.asarray(mesh.halfedge_face)
    normals = _face_normals(X, fv)
    n_v = mesh.n_vertices
    edges = np.asarray(mesh.ev_indices(), dtype=np.int64)
    existing = sp.csr_matrix((np.ones(len(edges), dtype=np.int8), (edges[:, 0], edges[:, 1])), shape=(n_v, n_v))
    existing = existing + existing.T
    new_faces = []
    for h in loops:
        v = tail[h]
        outside = normals[hface[h ^ 1]]
        forbidden = existing[v][:, v].toarray() > 0
        tri = triangulate_loop(X[v], outside, forbidden)
        new_faces.append(v[tri])
    patch = np.concatenate(new_faces)
    filled = SurfaceMesh(X, np.concatenate([fv, patch]))
    weights = sp.identity(n_v, format="csr")
    if refine:
        # target length: the mean edge of the faces along the loops (a jagged loop's own edges are shorter)
        along = fv[hface[np.concatenate(loops) ^ 1]]
        d = X[along] - X[np.roll(along, 1, axis=1)]
        length = float(np.mean(np.sqrt(dot(d, d))))
        locked = np.ones(n_v, dtype=bool)
        state = Remesher(filled, length, None, True, locked_vertices=locked, project=False)
        W = state.W
        inside = (W.face[0::2] >= mesh.n_faces) & (W.face[1::2] >= mesh.n_faces)   # chords of the patches
        state.locked_edge &= ~inside
        state.constrained_edge &= ~inside
        for _ in range(REFINE_ITERATIONS):
            state.split_long_edges()
            state.collapse_short_edges()
            state.equalize_valences()
            state.relax()
        state.improve_angles()
        out_X, out_F = W.positions.copy(), W.face_vertices()
        origin = state.corner_origin                           # input vertex of each locked vertex, else -1
        order = np.concatenate([np.flatnonzero(origin >= 0)[np.argsort(origin[origin >= 0])],
                                np.flatnonzero(origin < 0)])
        rank = np.empty_like(order)
        rank[order] = np.arange(order.size)
        out_X, out_F = out_X[order], rank[out_F]
        free = np.zeros(out_X.shape[0], dtype=bool)
        free[n_v:] = True
        if free.any():                                         # attributes follow the fairing weights
            faired, weights = _fair(out_X, out_F, free)
            weights = weights[:, :n_v]
            if fair:
                out_X = faired
        out = SurfaceMesh(out_X, out_F)
    else:
        out = filled
    if len(mesh.vertex_data):
        carry_vertex_data(mesh, out, weights)
    if len(mesh.face_data):
        carry_face_data(mesh, out, _face_parents(mesh, out))
    return out


def _face_parents(mesh, out) -> np.ndarray:
    """The input face of each output face: itself for kept faces, the nearest to the centroid for new ones."""
    fv_in = np.sort(np.asarray(mesh.fv_indices(), dtype=np.int64), axis=1)
    fv_out = np.asarray(out.fv_indices(), dtype=np.int64)
    n = max(mesh.n_vertices, out.n_vertices) + 1
    key_in = (fv_in[:, 0] * n + fv_in[:, 1]) * n + fv_in[:, 2]
    s = np.sort(fv_out, axis=1)
    key_out = (s[:, 0] * n + s[:, 1]) * n + s[:, 2]
    order = np.argsort(key_in)
    pos = np.clip(np.searchsorted(key_in[order], key_out), 0, len(order) - 1)
    parent = np.where(key_in[order][pos] == key_out, order[pos], -1)
    new = np.flatnonzero(parent < 0)
    if new.size:
        X = np.asarray(out.positions)
        _q, near, _w = ClosestPoint(mesh.positions, mesh.fv_indices()).query(X[fv_out[new]].mean(axis=1))
        parent[new] = near
    return parent
