"""Topology editing of triangle meshes: edge flip, edge split, face split, edge collapse.

The functions act on the connectivity arrays of a :class:`~halfedge.SurfaceMesh`
(``next``, ``prev``, ``tail``, ``face`` per halfedge, one halfedge per vertex
and face) and are called through the mesh's methods::

    mesh.flip_edge(e)            # mesh.is_flip_ok(e) tells whether it is allowed
    v = mesh.split_edge(e, t)    # boundary edges too
    v = mesh.split_face(f, (0.2, 0.3, 0.5))
    v = mesh.collapse_edge(e, t) # mesh.is_collapse_ok(e): OpenMesh's link conditions
    maps = mesh.garbage_collection()

Each operation follows OpenMesh's ``TriConnectivity`` step for step (``flip``,
``split(eh, vh)``, ``split(fh, vh)``, ``collapse``), so the same operation on
the same element gives the same element ids in both libraries. Where OpenMesh
keeps a boundary vertex's outgoing *boundary* halfedge, we keep our convention
(the interior halfedge whose twin is a boundary halfedge).

An operation that is not allowed raises :class:`~halfedge.MeshError` naming the
element and the reason, and leaves the mesh unchanged. Every operation bumps
the mesh's connectivity version, so cached arrays and ``mesh.cached`` values
are recomputed.

Face halfedges
--------------
OpenMesh's halfedge of a face is the one *before* ours (its ``fv`` circulator
starts at that halfedge's tip, ours at our halfedge's tail, so both list a
face's vertices in the same order). The operations set a face's halfedge to
the ``next`` of OpenMesh's choice, so ``face_vertices(f)`` stays equal to
OpenMesh's ``fv(f)`` after any sequence of operations.

Storage
-------
The arrays are views of buffers with spare capacity (grown by half again when
full), so adding an element is amortized O(1). The first edit, and the first
edit after an array was handed out (``mesh.halfedge_next``, ``mesh.positions``,
...), copies the buffers, so arrays a caller holds never change.

Attributes
----------
``vertex_data``, ``face_data``, ``edge_data`` and ``halfedge_data`` follow
every operation:

* a new vertex gets the linear interpolation of the vertices it is made from
  (the two ends of a split or collapsed edge, the three corners of a split
  face, with the same weights as its position) for float and complex arrays,
  and the row of the vertex with the largest weight for other dtypes (ints,
  bools, labels are not averaged); a collapse writes that row into the
  surviving vertex;
* a face cut in pieces passes its row to every piece;
* the two halves of a split edge share its row (each halfedge row goes to the
  half in the same direction); edges and halfedges that have no predecessor
  (the new edges from a new vertex to the opposite corners) get zeros;
* a flip keeps the edge's row (the edge keeps its id); faces keep theirs;
* deleted elements keep their rows until :func:`garbage_collection` drops
  them, together with the elements.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from ._build import INDEX
from .errors import MeshError, NotATriangleMeshError

__all__ = [
    "GarbageMaps",
    "flip_edge",
    "is_flip_ok",
    "split_edge",
    "split_face",
    "collapse_edge",
    "is_collapse_ok",
    "garbage_collection",
    "live_connectivity",
]

#: Old-to-new id maps returned by :func:`garbage_collection` (int64 arrays, -1 for deleted ids).
GarbageMaps = namedtuple("GarbageMaps", "vertices edges faces halfedges")

_HALFEDGE_ARRAYS = ("_next", "_prev", "_tail", "_face")


# ============================================================== storage
def _buffer(mesh, key: str, current: np.ndarray, needed: int, copy: bool) -> None:
    """Make ``mesh._buffers[key]`` hold ``current`` with room for ``needed`` rows (copying if asked)."""
    buffer = mesh._buffers.get(key)
    if copy or buffer is None or buffer.shape[0] < needed:
        capacity = needed + needed // 2 + 16
        grown = np.empty((capacity,) + current.shape[1:], dtype=current.dtype)
        grown[: current.shape[0]] = current
        mesh._buffers[key] = grown


def _reserve(mesh, vertices: int = 0, edges: int = 0, faces: int = 0, positions: bool = False) -> None:
    """Make the arrays private and writable with room for the given numbers of new elements.

    ``positions``: the operation will overwrite an existing position row, so a
    positions array handed out earlier must be copied first.
    """
    n_v, n_h, n_f = mesh.n_vertices, mesh.n_halfedges, mesh.n_faces
    if mesh._buffers is None:
        mesh._buffers = {}
        mesh._vdel = np.zeros(n_v, dtype=bool)
        mesh._edel = np.zeros(n_h // 2, dtype=bool)
        mesh._fdel = np.zeros(n_f, dtype=bool)
    copy = mesh._conn_shared
    for name in _HALFEDGE_ARRAYS:
        _buffer(mesh, name, getattr(mesh, name), n_h + 2 * edges, copy)
    _buffer(mesh, "_edel", mesh._edel, n_h // 2 + edges, False)
    _buffer(mesh, "_vertex_halfedge", mesh._vertex_halfedge, n_v + vertices, copy)
    _buffer(mesh, "_vdel", mesh._vdel, n_v + vertices, False)
    _buffer(mesh, "_face_halfedge", mesh._face_halfedge, n_f + faces, copy)
    _buffer(mesh, "_fdel", mesh._fdel, n_f + faces, False)
    copy_positions = mesh._positions_shared and (positions or "_positions" not in mesh._buffers)
    _buffer(mesh, "_positions", mesh._positions, n_v + vertices, copy_positions)
    if copy_positions:
        mesh._positions_shared = False
    mesh._conn_shared = False
    _resize(mesh, n_v, n_h // 2, n_f)


def _resize(mesh, n_vertices: int, n_edges: int, n_faces: int) -> None:
    """Point the mesh's arrays at the first rows of its buffers; new rows are blank (-1, not deleted)."""
    buffers = mesh._buffers
    old_v, old_h, old_f = mesh._vertex_halfedge.size, mesh._next.size, mesh._face_halfedge.size
    n_h = 2 * n_edges
    for name in _HALFEDGE_ARRAYS:
        view = buffers[name][:n_h]
        view[old_h:] = -1
        setattr(mesh, name, view)
    mesh._edel = buffers["_edel"][:n_edges]
    mesh._edel[old_h // 2:] = False
    mesh._vertex_halfedge = buffers["_vertex_halfedge"][:n_vertices]
    mesh._vertex_halfedge[old_v:] = -1
    mesh._vdel = buffers["_vdel"][:n_vertices]
    mesh._vdel[old_v:] = False
    mesh._positions = buffers["_positions"][:n_vertices]
    mesh._positions[old_v:] = 0.0
    mesh._face_halfedge = buffers["_face_halfedge"][:n_faces]
    mesh._face_halfedge[old_f:] = -1
    mesh._fdel = buffers["_fdel"][:n_faces]
    mesh._fdel[old_f:] = False


def _allocate(mesh, vertices: int, edges: int, faces: int) -> tuple[int, int, int]:
    """Add blank elements; return the first new vertex, edge and face ids."""
    first = mesh.n_vertices, mesh.n_edges, mesh.n_faces
    _reserve(mesh, vertices, edges, faces)
    _resize(mesh, first[0] + vertices, first[1] + edges, first[2] + faces)
    return first


def _changed(mesh) -> None:
    mesh._edited = True
    mesh._version += 1


# ============================================================== attribute rows
def _mix(rows: np.ndarray, ids, weights) -> np.ndarray:
    """One row mixed from ``rows[ids]``: weighted sum for inexact dtypes, else the row of the largest weight."""
    if np.issubdtype(rows.dtype, np.inexact):
        out = weights[0] * rows[ids[0]]
        for i, w in zip(ids[1:], weights[1:]):
            out = out + w * rows[i]
        return np.asarray(out, dtype=rows.dtype)[None]
    return rows[[ids[int(np.argmax(weights))]]]


def _zeros(rows: np.ndarray, n: int) -> np.ndarray:
    return np.zeros((n,) + rows.shape[1:], dtype=rows.dtype)


# ============================================================== checks and navigation
def _triangles_only(mesh, what: str) -> None:
    if not mesh.is_triangle_mesh():
        raise NotATriangleMeshError(f"{what} needs a triangle mesh; this one has polygon faces "
                                    "(mesh.triangulated() makes one)")


def _live_edge(mesh, e, what: str) -> int:
    """Checked edge id; raises for deleted edges."""
    _triangles_only(mesh, what)
    e = mesh._check("edge", e, mesh.n_edges)
    if mesh._edel is not None and mesh._edel[e]:
        raise MeshError(f"{what}: edge {e} is deleted (garbage_collection() pending)")
    return e


def _ring(mesh, v: int):
    """Neighbours of live vertex ``v`` (counter-clockwise), from the arrays."""
    prev, tail = mesh._prev, mesh._tail
    start = h = int(mesh._vertex_halfedge[v])
    if h < 0:
        return
    while True:
        yield int(tail[h ^ 1])
        h = int(prev[h]) ^ 1  # twin(prev(h))
        if h == start:
            return


def _is_boundary_vertex(mesh, v: int) -> bool:
    h = int(mesh._vertex_halfedge[v])
    return h >= 0 and mesh._face[h ^ 1] < 0


def _fix_vertex_halfedge(mesh, v: int, candidate: int) -> None:
    """Give live vertex ``v`` a valid halfedge: keep the current one if it still leaves ``v``
    (else take ``candidate``, which does), then, if ``v`` is on the boundary, switch to the
    interior halfedge whose twin is a boundary halfedge."""
    prev, tail, face = mesh._prev, mesh._tail, mesh._face
    h = int(mesh._vertex_halfedge[v])
    if h < 0 or mesh._edel[h >> 1] or tail[h] != v:
        h = candidate
    start = g = h
    while True:
        if face[g ^ 1] < 0 and face[g] >= 0:
            h = g
            break
        g = int(prev[g]) ^ 1
        if g == start:
            break
    mesh._vertex_halfedge[v] = h


def _link(mesh, a: int, b: int) -> None:
    """next(a) = b (and prev(b) = a)."""
    mesh._next[a] = b
    mesh._prev[b] = a


# ============================================================== flip
def _flip_problem(mesh, e: int):
    """Why edge ``e`` cannot be flipped, or None."""
    h = 2 * e
    nxt, tail, face = mesh._next, mesh._tail, mesh._face
    if face[h] < 0 or face[h ^ 1] < 0:
        return "it is a boundary edge"
    a = int(tail[nxt[nxt[h]]])       # corner opposite to the edge in the face of h
    b = int(tail[nxt[nxt[h ^ 1]]])   # ... in the face of twin(h)
    if a == b:
        return f"both faces have the same opposite corner {a}"
    if any(u == b for u in _ring(mesh, a)):
        return f"the opposite corners {a} and {b} are already joined by an edge"
    return None


def is_flip_ok(mesh, e) -> bool:
    """True if edge ``e`` is live, interior, and its flip creates no existing edge (OpenMesh's rule)."""
    _triangles_only(mesh, "is_flip_ok")
    e = mesh._check("edge", e, mesh.n_edges)
    if mesh._edel is not None and mesh._edel[e]:
        return False
    return _flip_problem(mesh, e) is None


def flip_edge(mesh, e) -> None:
    """Flip edge ``e`` (see :meth:`SurfaceMesh.flip_edge`)."""
    e = _live_edge(mesh, e, "flip_edge")
    problem = _flip_problem(mesh, e)
    if problem:
        v0, v1 = mesh._tail[2 * e], mesh._tail[2 * e + 1]
        raise MeshError(f"cannot flip edge {e} ({v0}, {v1}): {problem}")
    _reserve(mesh)
    nxt, tail, face = mesh._next, mesh._tail, mesh._face
    vertex_halfedge, face_halfedge = mesh._vertex_halfedge, mesh._face_halfedge
    a0 = 2 * e
    b0 = a0 + 1
    a1 = int(nxt[a0])
    a2 = int(nxt[a1])
    b1 = int(nxt[b0])
    b2 = int(nxt[b1])
    va0 = int(tail[b0])      # tip of a0
    va1 = int(tail[a2])      # tip of a1
    vb0 = int(tail[a0])      # tip of b0
    vb1 = int(tail[b2])      # tip of b1
    fa, fb = int(face[a0]), int(face[b0])
    tail[a0] = vb1           # a0 now runs vb1 -> va1
    tail[b0] = va1           # b0 now runs va1 -> vb1
    _link(mesh, a0, a2)
    _link(mesh, a2, b1)
    _link(mesh, b1, a0)
    _link(mesh, b0, b2)
    _link(mesh, b2, a1)
    _link(mesh, a1, b0)
    face[a1] = fb
    face[b1] = fa
    face_halfedge[fa] = a2    # = next(a0); see "Face halfedges" in the module docstring
    face_halfedge[fb] = b2
    if vertex_halfedge[va0] == b0:
        vertex_halfedge[va0] = a1
    if vertex_halfedge[vb0] == a0:
        vertex_halfedge[vb0] = b1
    _changed(mesh)


# ============================================================== splits
def _check_weight(t, what: str) -> float:
    t = float(t)
    if not 0.0 <= t <= 1.0:
        raise MeshError(f"{what}: t must lie in [0, 1], got {t}")
    return t


def split_edge(mesh, e, t=0.5) -> int:
    """Split edge ``e`` at ``(1 - t) p0 + t p1`` (see :meth:`SurfaceMesh.split_edge`); return the new vertex.

    OpenMesh's ``TriConnectivity::split(eh, vh)``: the new vertex ``v`` cuts
    ``e``, whose halfedge ``2e`` keeps its id and now starts at ``v``; the
    half beyond ``v`` is a new edge; then :func:`_split_left_face` and
    :func:`_split_right_face` cut the faces on either side (a boundary side
    is relinked instead), and :func:`_split_edge_attributes` extends the
    attributes.
    """
    e = _live_edge(mesh, e, "split_edge")
    t = _check_weight(t, f"split_edge({e})")
    h0 = 2 * e
    o0 = h0 + 1
    f0, f3 = int(mesh._face[h0]), int(mesh._face[o0])
    parents = [f for f in (f0, f3) if f >= 0]   # the faces cut in two
    n_v, n_e, n_f = mesh.n_vertices, mesh.n_edges, mesh.n_faces
    v, first_edge, first_face = _allocate(mesh, 1, 1 + len(parents), len(parents))
    tail, vertex_halfedge = mesh._tail, mesh._vertex_halfedge
    v2 = int(tail[h0])                      # tip of o0
    w = int(tail[o0])
    mesh._positions[v] = (1.0 - t) * mesh._positions[v2] + t * mesh._positions[w]
    e1 = 2 * first_edge                     # new edge v -> v2
    t1 = e1 + 1
    new_edge, new_face = first_edge + 1, first_face
    tail[e1], tail[t1] = v, v2
    vertex_halfedge[v] = h0
    tail[h0] = v                            # o0 now points to v
    if f0 >= 0:
        _split_left_face(mesh, h0, t1, 2 * new_edge, new_face)
        new_edge, new_face = new_edge + 1, new_face + 1
    else:
        _link(mesh, int(mesh._prev[h0]), t1)
        _link(mesh, t1, h0)
        vertex_halfedge[v] = e1             # interior, its twin t1 is on the boundary
    if f3 >= 0:
        _split_right_face(mesh, o0, e1, 2 * new_edge, new_face)
        new_edge += 1
    else:
        _link(mesh, e1, int(mesh._next[o0]))
        _link(mesh, o0, e1)
        # the new vertex keeps h0: interior, and its twin o0 is on the boundary
    if vertex_halfedge[v2] == h0:
        vertex_halfedge[v2] = t1
    _split_edge_attributes(mesh, (n_v, n_e, n_f), e, (v2, w), t, new_edge - first_edge, parents)
    _changed(mesh)
    return v


def _split_left_face(mesh, h0: int, t1: int, e0: int, f1: int) -> None:
    """Cut the face of ``h0`` (which now leaves the new vertex ``v``) by a new edge ``e0``.

    ``e0`` runs from ``v`` to the corner opposite; ``t1`` (into ``v``) is the
    other half of the split edge. The face keeps ``h0`` and its next
    halfedge, the new face ``f1`` takes the rest.
    """
    nxt, tail, face, face_halfedge = mesh._next, mesh._tail, mesh._face, mesh._face_halfedge
    f0 = int(face[h0])
    h1 = int(nxt[h0])
    h2 = int(nxt[h1])
    t0 = e0 + 1
    tail[e0], tail[t0] = tail[h0], tail[h2]  # new edge v -> v1, the corner opposite
    face_halfedge[f0] = h1
    face_halfedge[f1] = t1
    face[h1] = face[t0] = face[h0] = f0
    face[h2] = face[t1] = face[e0] = f1
    _link(mesh, h0, h1)
    _link(mesh, h1, t0)
    _link(mesh, t0, h0)
    _link(mesh, e0, h2)
    _link(mesh, h2, t1)
    _link(mesh, t1, e0)


def _split_right_face(mesh, o0: int, e1: int, e2: int, f2: int) -> None:
    """Cut the face of ``o0`` (which now points to the new vertex ``v``) by a new edge ``e2``.

    ``e2`` runs from ``v`` to the corner opposite; ``e1`` (from ``v``) is the
    other half of the split edge. The face keeps ``o0`` and its previous
    halfedge, the new face ``f2`` takes the rest.
    """
    nxt, tail, face, face_halfedge = mesh._next, mesh._tail, mesh._face, mesh._face_halfedge
    f3 = int(face[o0])
    o1 = int(nxt[o0])
    o2 = int(nxt[o1])
    t2 = e2 + 1
    tail[e2], tail[t2] = tail[e1], tail[o2]  # new edge v -> v3, the corner opposite
    face_halfedge[f2] = t2
    face_halfedge[f3] = e2
    face[o1] = face[t2] = face[e1] = f2
    face[o2] = face[o0] = face[e2] = f3
    _link(mesh, e1, o1)
    _link(mesh, o1, t2)
    _link(mesh, t2, e1)
    _link(mesh, o0, e2)
    _link(mesh, e2, o2)
    _link(mesh, o2, o0)


def _split_edge_attributes(mesh, counts, e: int, ends, t: float, n_new_edges: int, parents) -> None:
    """Rows for the new vertex, edges, halfedges and faces of a split of edge ``e`` (module docstring)."""
    n_v, n_e, n_f = counts
    mesh.vertex_data._extend(n_v, n_v + 1, lambda rows: _mix(rows, ends, (1.0 - t, t)))
    mesh.edge_data._extend(n_e, n_e + n_new_edges, lambda rows: np.concatenate(
        [rows[[e]], _zeros(rows, n_new_edges - 1)]))
    mesh.halfedge_data._extend(2 * n_e, 2 * (n_e + n_new_edges), lambda rows: np.concatenate(
        [rows[[2 * e + 1, 2 * e]], _zeros(rows, 2 * n_new_edges - 2)]))
    mesh.face_data._extend(n_f, n_f + len(parents), lambda rows: rows[parents])


def split_face(mesh, f, barycentric=(1 / 3, 1 / 3, 1 / 3)) -> int:
    """Split triangle ``f`` at a point given by barycentric weights (see :meth:`SurfaceMesh.split_face`)."""
    _triangles_only(mesh, "split_face")
    f = mesh._check("face", f, mesh.n_faces)
    if mesh._fdel is not None and mesh._fdel[f]:
        raise MeshError(f"split_face: face {f} is deleted (garbage_collection() pending)")
    weights = np.asarray(barycentric, dtype=np.float64).reshape(-1)
    if weights.size != 3 or not np.isfinite(weights).all() or abs(weights.sum()) < 1e-300:
        raise MeshError(f"split_face({f}): barycentric must be 3 finite weights with a nonzero sum, "
                        f"got {np.asarray(barycentric).tolist()}")
    weights = weights / weights.sum()
    n_v, n_e, n_f = mesh.n_vertices, mesh.n_edges, mesh.n_faces
    v, first_edge, first_face = _allocate(mesh, 1, 3, 2)
    nxt, tail, face = mesh._next, mesh._tail, mesh._face
    first = int(mesh._face_halfedge[f])
    corners = (int(tail[first]), int(tail[nxt[first]]), int(tail[mesh._prev[first]]))
    hend = int(mesh._prev[first])           # OpenMesh's halfedge of the face
    mesh._positions[v] = weights @ mesh._positions[list(corners)]
    # OpenMesh's PolyConnectivity::split(fh, vh), unrolled for a triangle
    hold = 2 * first_edge                   # new edge tip(hend) -> v
    tail[hold], tail[hold + 1] = corners[0], v
    _link(mesh, hend, hold)
    face[hold] = f
    hold ^= 1
    new_face, new_edge = first_face, first_edge + 1
    hh = first
    while hh != hend:
        hnext = int(nxt[hh])
        hnew = 2 * new_edge                 # new edge tip(hh) -> v
        tail[hnew], tail[hnew + 1] = int(tail[hnext]), v
        _link(mesh, hnew, hold)
        _link(mesh, hold, hh)
        _link(mesh, hh, hnew)
        face[hnew] = face[hold] = face[hh] = new_face
        mesh._face_halfedge[new_face] = hnew
        hold = hnew ^ 1
        hh = hnext
        new_face += 1
        new_edge += 1
    _link(mesh, hold, hend)
    _link(mesh, int(nxt[hend]), hold)
    face[hold] = f
    mesh._face_halfedge[f] = 2 * first_edge
    mesh._vertex_halfedge[v] = hold
    mesh.vertex_data._extend(n_v, n_v + 1, lambda rows: _mix(rows, corners, weights))
    mesh.edge_data._extend(n_e, n_e + 3, lambda rows: _zeros(rows, 3))
    mesh.halfedge_data._extend(2 * n_e, 2 * n_e + 6, lambda rows: _zeros(rows, 6))
    mesh.face_data._extend(n_f, n_f + 2, lambda rows: rows[[f, f]])
    _changed(mesh)
    return v


# ============================================================== collapse
def _collapse_problem(mesh, h: int):
    """Why halfedge ``h`` cannot be collapsed (OpenMesh's ``is_collapse_ok``), or None."""
    nxt, tail, face = mesh._next, mesh._tail, mesh._face
    o = h ^ 1
    v0, v1 = int(tail[h]), int(tail[o])
    vl = vr = -1
    if face[h] >= 0:
        h1 = int(nxt[h])
        h2 = int(nxt[h1])
        vl = int(tail[h2])
        if face[h1 ^ 1] < 0 and face[h2 ^ 1] < 0:
            return f"the other two edges of face {int(face[h])} are both boundary edges"
    if face[o] >= 0:
        o1 = int(nxt[o])
        o2 = int(nxt[o1])
        vr = int(tail[o2])
        if face[o1 ^ 1] < 0 and face[o2 ^ 1] < 0:
            return f"the other two edges of face {int(face[o])} are both boundary edges"
    if vl == vr:
        return f"both faces have the same opposite corner {vl}"
    ring0 = list(_ring(mesh, v0))
    if ring0.count(v1) > 1:
        # not one of OpenMesh's conditions: it collapses and leaves the parallel edge as a loop
        # (an edge from a vertex to itself), which is no longer a triangle mesh
        return (f"vertices {v0} and {v1} are joined by {ring0.count(v1)} edges: the collapse would turn "
                "the others into loops")
    ring1 = set(_ring(mesh, v1))
    for u in ring0:
        if u in ring1 and u != vl and u != vr:
            return (f"vertices {v0} and {v1} have the common neighbour {u}, which is not a corner of the faces "
                    "at the edge (the collapse would make a non-manifold edge)")
    if _is_boundary_vertex(mesh, v0) and _is_boundary_vertex(mesh, v1) and face[h] >= 0 and face[o] >= 0:
        return f"it is an interior edge joining the boundary vertices {v0} and {v1}"
    return None


def is_collapse_ok(mesh, e) -> bool:
    """True if edge ``e`` passes OpenMesh's collapse link conditions and joins its ends alone (False if deleted)."""
    _triangles_only(mesh, "is_collapse_ok")
    e = mesh._check("edge", e, mesh.n_edges)
    if mesh._edel is not None and mesh._edel[e]:
        return False
    return _collapse_problem(mesh, 2 * e) is None


def _delete_edge(mesh, e: int) -> None:
    mesh._edel[e] = True
    for name in _HALFEDGE_ARRAYS:
        getattr(mesh, name)[2 * e: 2 * e + 2] = -1


def _collapse_loop(mesh, h0: int, deleted_faces: list, deleted_edges: list) -> tuple[int, int]:
    """Remove the two-halfedge loop ``h0, next(h0)``, keeping ``h1 = next(h0)`` in the face across ``h0``.

    Returns the two loop vertices' new outgoing halfedges as (vertex, halfedge) pairs.
    """
    nxt, prev, tail, face = mesh._next, mesh._prev, mesh._tail, mesh._face
    h1 = int(nxt[h0])
    o0 = h0 ^ 1
    o1 = h1 ^ 1
    v0 = int(tail[h1])                      # tip of h0
    v1 = int(tail[h0])                      # tip of h1
    fh, fo = int(face[h0]), int(face[o0])
    _link(mesh, h1, int(nxt[o0]))
    _link(mesh, int(prev[o0]), h1)
    face[h1] = fo
    if fo >= 0 and mesh._face_halfedge[fo] == o0:
        mesh._face_halfedge[fo] = h1
    if fh >= 0:
        deleted_faces.append(fh)
    deleted_edges.append(h0 >> 1)
    return (v0, h1), (v1, o1)


def collapse_edge(mesh, e, t=0.5) -> int:
    """Collapse edge ``e`` (see :meth:`SurfaceMesh.collapse_edge`); return the surviving vertex."""
    e = _live_edge(mesh, e, "collapse_edge")
    t = _check_weight(t, f"collapse_edge({e})")
    h = 2 * e
    problem = _collapse_problem(mesh, h)
    if problem:
        raise MeshError(f"cannot collapse edge {e} ({int(mesh._tail[h])}, {int(mesh._tail[h ^ 1])}): {problem}")
    _reserve(mesh, positions=True)
    nxt, prev, tail, face = mesh._next, mesh._prev, mesh._tail, mesh._face
    o = h ^ 1
    hn, hp = int(nxt[h]), int(prev[h])
    on, op = int(nxt[o]), int(prev[o])
    fh, fo = int(face[h]), int(face[o])
    vo, vh = int(tail[h]), int(tail[o])     # vo is removed, vh survives
    n_v = mesh.n_vertices
    mesh._positions[vh] = (1.0 - t) * mesh._positions[vo] + t * mesh._positions[vh]
    mesh.vertex_data._assign(vh, n_v, lambda rows: _mix(rows, (vo, vh), (1.0 - t, t))[0])
    # PolyConnectivity::collapse_edge: every halfedge leaving vo now leaves vh
    g = h
    while True:
        tail[g] = vh
        g = int(prev[g]) ^ 1
        if g == h:
            break
    _link(mesh, hp, hn)
    _link(mesh, op, on)
    if fh >= 0:
        mesh._face_halfedge[fh] = nxt[hn]
    if fo >= 0:
        mesh._face_halfedge[fo] = nxt[on]
    deleted_faces: list = []
    deleted_edges = [e]
    fixes = [(vh, hn)]
    # PolyConnectivity::collapse: remove the loops left where the faces were triangles
    if nxt[nxt[hn]] == hn:
        fixes += _collapse_loop(mesh, int(nxt[hn]), deleted_faces, deleted_edges)
    if nxt[nxt[on]] == on:
        fixes += _collapse_loop(mesh, on, deleted_faces, deleted_edges)
    for edge in deleted_edges:
        _delete_edge(mesh, edge)
    for f in deleted_faces:
        mesh._fdel[f] = True
        mesh._face_halfedge[f] = -1
    mesh._vdel[vo] = True
    mesh._vertex_halfedge[vo] = -1
    for v, candidate in fixes:
        _fix_vertex_halfedge(mesh, v, candidate)
    dv, de, df = mesh._n_deleted
    mesh._n_deleted = (dv + 1, de + len(deleted_edges), df + len(deleted_faces))
    _changed(mesh)
    return vh


# ============================================================== garbage collection
def _maps(mesh):
    """Old-to-new maps (-1 for deleted) and the kept ids of vertices, edges, faces, halfedges."""
    kept = []
    maps = []
    for deleted, n in ((mesh._vdel, mesh.n_vertices), (mesh._edel, mesh.n_edges), (mesh._fdel, mesh.n_faces)):
        keep = np.ones(n, dtype=bool) if deleted is None else ~deleted
        new = np.full(n, -1, dtype=INDEX)
        ids = np.flatnonzero(keep)
        new[ids] = np.arange(ids.size, dtype=INDEX)
        kept.append(ids)
        maps.append(new)
    vmap, emap, fmap = maps
    halfedges = np.arange(mesh.n_halfedges, dtype=INDEX)
    hmap = np.where(emap[halfedges >> 1] >= 0, 2 * emap[halfedges >> 1] + (halfedges & 1), -1)
    kept_h = np.flatnonzero(hmap >= 0)
    return (vmap, emap, fmap, hmap), (kept[0], kept[1], kept[2], kept_h)


def _check_references(mesh, maps, kept) -> None:
    """Raise InvalidMeshError if a live element refers to a deleted or missing one."""
    from .errors import InvalidMeshError
    vmap, _emap, fmap, hmap = maps
    kept_v, _kept_e, kept_f, kept_h = kept

    def check(ids, values, table, kind, what, allow_minus_one):
        values = values[ids]
        ok = (values >= 0) & (values < table.size)
        ok[ok] = table[values[ok]] >= 0
        if allow_minus_one:
            ok |= values == -1
        if not ok.all():
            i = int(np.flatnonzero(~ok)[0])
            raise InvalidMeshError(f"{kind} {int(ids[i])}: its {what} {int(values[i])} is deleted or out of range")

    check(kept_h, mesh._next, hmap, "halfedge", "next", False)
    check(kept_h, mesh._prev, hmap, "halfedge", "prev", False)
    check(kept_h, mesh._tail, vmap, "halfedge", "tail", False)
    check(kept_h, mesh._face, fmap, "halfedge", "face", True)
    check(kept_v, mesh._vertex_halfedge, hmap, "vertex", "halfedge", True)
    check(kept_f, mesh._face_halfedge, hmap, "face", "halfedge", False)


def live_connectivity(mesh):
    """The live part of the connectivity, renumbered, for ``validate()``.

    Returns the arguments of ``mesh._check_connectivity``: compacted ``next``,
    ``tail``, ``face``, ``vertex_halfedge``, ``face_halfedge``, face sizes and
    the original ids of the kept halfedges and vertices (for messages).
    """
    maps, kept = _maps(mesh)
    _check_references(mesh, maps, kept)
    vmap, _emap, fmap, hmap = maps
    kept_v, _kept_e, kept_f, kept_h = kept
    face = mesh._face[kept_h]
    return (hmap[mesh._next[kept_h]], vmap[mesh._tail[kept_h]], np.where(face >= 0, fmap[face], -1),
            np.where(mesh._vertex_halfedge[kept_v] >= 0, hmap[mesh._vertex_halfedge[kept_v]], -1),
            hmap[mesh._face_halfedge[kept_f]], np.full(kept_f.size, 3, dtype=INDEX), kept_h, kept_v,
            hmap[mesh._prev[kept_h]])


def garbage_collection(mesh) -> GarbageMaps:
    """Drop deleted elements and renumber the rest in order (see :meth:`SurfaceMesh.garbage_collection`)."""
    maps, kept = _maps(mesh)
    vmap, emap, fmap, hmap = maps
    kept_v, kept_e, kept_f, kept_h = kept
    if mesh.has_garbage():
        _check_references(mesh, maps, kept)
        face = mesh._face[kept_h]
        vertex_halfedge = mesh._vertex_halfedge[kept_v]
        arrays = {
            "_next": hmap[mesh._next[kept_h]],
            "_prev": hmap[mesh._prev[kept_h]],
            "_tail": vmap[mesh._tail[kept_h]],
            "_face": np.where(face >= 0, fmap[face], -1),
            "_vertex_halfedge": np.where(vertex_halfedge >= 0, hmap[vertex_halfedge], -1),
            "_face_halfedge": hmap[mesh._face_halfedge[kept_f]],
            "_positions": mesh._positions[kept_v],
        }
        for name, array in arrays.items():
            setattr(mesh, name, array)
        mesh._buffers = {name: array for name, array in arrays.items()}
        mesh._vdel = mesh._buffers["_vdel"] = np.zeros(kept_v.size, dtype=bool)
        mesh._edel = mesh._buffers["_edel"] = np.zeros(kept_e.size, dtype=bool)
        mesh._fdel = mesh._buffers["_fdel"] = np.zeros(kept_f.size, dtype=bool)
        mesh._conn_shared = mesh._positions_shared = False
        mesh.vertex_data._compact(vmap >= 0)
        mesh.edge_data._compact(emap >= 0)
        mesh.face_data._compact(fmap >= 0)
        mesh.halfedge_data._compact(hmap >= 0)
        mesh._n_deleted = (0, 0, 0)
        _changed(mesh)
    for array in (vmap, emap, fmap, hmap):
        array.flags.writeable = False
    return GarbageMaps(vmap, emap, fmap, hmap)
