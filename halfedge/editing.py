"""Topology editing of triangle meshes: edge flip, edge split, face split, edge collapse.

The operations are methods of :class:`MeshEditing`, a mixin that
:class:`~halfedge.SurfaceMesh` inherits; they act on the mesh's connectivity
arrays (``next``, ``prev``, ``tail``, ``face`` per halfedge, one halfedge per
vertex and face)::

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
* deleted elements keep their rows until :meth:`~MeshEditing.garbage_collection` drops
  them, together with the elements.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from ._build import INDEX
from .errors import InvalidMeshError, MeshError, NotATriangleMeshError

__all__ = [
    "GarbageMaps",
    "MeshEditing",
    "flip_edge",
    "is_flip_ok",
    "split_edge",
    "split_face",
    "collapse_edge",
    "is_collapse_ok",
    "garbage_collection",
]

#: Old-to-new id maps returned by :meth:`MeshEditing.garbage_collection` (int64 arrays, -1 for deleted ids).
GarbageMaps = namedtuple("GarbageMaps", "vertices edges faces halfedges")

_HALFEDGE_ARRAYS = ("_next", "_prev", "_tail", "_face")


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


def _check_weight(t, what: str) -> float:
    t = float(t)
    if not 0.0 <= t <= 1.0:
        raise MeshError(f"{what}: t must lie in [0, 1], got {t}")
    return t


class MeshEditing:
    """The editing operations of :class:`~halfedge.SurfaceMesh` (a mixin; see the module docstring).

    It works on the host's connectivity arrays (``_next``, ``_prev``, ``_tail``,
    ``_face``, ``_vertex_halfedge``, ``_face_halfedge``, ``_positions``), its
    editing state (``_buffers``, the deletion marks ``_vdel``, ``_edel``,
    ``_fdel``, ``_n_deleted``, ``_conn_shared``, ``_positions_shared``,
    ``_edited``, ``_version``, all set up by ``SurfaceMesh``) and its attribute
    stores.
    """

    __slots__ = ()

    # ============================================================== storage
    def _buffer(self, key: str, current: np.ndarray, needed: int, copy: bool) -> None:
        """Make ``self._buffers[key]`` hold ``current`` with room for ``needed`` rows (copying if asked)."""
        buffer = self._buffers.get(key)
        if copy or buffer is None or buffer.shape[0] < needed:
            capacity = needed + needed // 2 + 16
            grown = np.empty((capacity,) + current.shape[1:], dtype=current.dtype)
            grown[: current.shape[0]] = current
            self._buffers[key] = grown

    def _reserve(self, vertices: int = 0, edges: int = 0, faces: int = 0, positions: bool = False) -> None:
        """Make the arrays private and writable with room for the given numbers of new elements.

        ``positions``: the operation will overwrite an existing position row, so a
        positions array handed out earlier must be copied first.
        """
        n_v, n_h, n_f = self.n_vertices, self.n_halfedges, self.n_faces
        if self._buffers is None:
            self._buffers = {}
            self._vdel = np.zeros(n_v, dtype=bool)
            self._edel = np.zeros(n_h // 2, dtype=bool)
            self._fdel = np.zeros(n_f, dtype=bool)
        copy = self._conn_shared
        for name in _HALFEDGE_ARRAYS:
            self._buffer(name, getattr(self, name), n_h + 2 * edges, copy)
        self._buffer("_edel", self._edel, n_h // 2 + edges, False)
        self._buffer("_vertex_halfedge", self._vertex_halfedge, n_v + vertices, copy)
        self._buffer("_vdel", self._vdel, n_v + vertices, False)
        self._buffer("_face_halfedge", self._face_halfedge, n_f + faces, copy)
        self._buffer("_fdel", self._fdel, n_f + faces, False)
        copy_positions = self._positions_shared and (positions or "_positions" not in self._buffers)
        self._buffer("_positions", self._positions, n_v + vertices, copy_positions)
        if copy_positions:
            self._positions_shared = False
        self._conn_shared = False
        self._resize(n_v, n_h // 2, n_f)

    def _resize(self, n_vertices: int, n_edges: int, n_faces: int) -> None:
        """Point the mesh's arrays at the first rows of its buffers; new rows are blank (-1, not deleted)."""
        buffers = self._buffers
        old_v, old_h, old_f = self._vertex_halfedge.size, self._next.size, self._face_halfedge.size
        n_h = 2 * n_edges
        for name in _HALFEDGE_ARRAYS:
            view = buffers[name][:n_h]
            view[old_h:] = -1
            setattr(self, name, view)
        self._edel = buffers["_edel"][:n_edges]
        self._edel[old_h // 2:] = False
        self._vertex_halfedge = buffers["_vertex_halfedge"][:n_vertices]
        self._vertex_halfedge[old_v:] = -1
        self._vdel = buffers["_vdel"][:n_vertices]
        self._vdel[old_v:] = False
        self._positions = buffers["_positions"][:n_vertices]
        self._positions[old_v:] = 0.0
        self._face_halfedge = buffers["_face_halfedge"][:n_faces]
        self._face_halfedge[old_f:] = -1
        self._fdel = buffers["_fdel"][:n_faces]
        self._fdel[old_f:] = False

    def _allocate(self, vertices: int, edges: int, faces: int) -> tuple[int, int, int]:
        """Add blank elements; return the first new vertex, edge and face ids."""
        first = self.n_vertices, self.n_edges, self.n_faces
        self._reserve(vertices, edges, faces)
        self._resize(first[0] + vertices, first[1] + edges, first[2] + faces)
        return first

    def _changed(self) -> None:
        self._edited = True
        self._version += 1

    # ============================================================== checks and navigation
    def _triangles_only(self, what: str) -> None:
        if not self.is_triangle_mesh():
            raise NotATriangleMeshError(f"{what} needs a triangle mesh; this one has polygon faces "
                                        "(mesh.triangulated() makes one)")

    def _live_edge(self, e, what: str) -> int:
        """Checked edge id; raises for deleted edges."""
        self._triangles_only(what)
        e = self._check("edge", e, self.n_edges)
        if self._edel is not None and self._edel[e]:
            raise MeshError(f"{what}: edge {e} is deleted (garbage_collection() pending)")
        return e

    def _ring(self, v: int):
        """Neighbours of live vertex ``v`` (counter-clockwise), from the arrays."""
        prev, tail = self._prev, self._tail
        start = h = int(self._vertex_halfedge[v])
        if h < 0:
            return
        while True:
            yield int(tail[h ^ 1])
            h = int(prev[h]) ^ 1  # twin(prev(h))
            if h == start:
                return

    def _is_boundary_vertex(self, v: int) -> bool:
        h = int(self._vertex_halfedge[v])
        return h >= 0 and self._face[h ^ 1] < 0

    def _fix_vertex_halfedge(self, v: int, candidate: int) -> None:
        """Give live vertex ``v`` a valid halfedge: keep the current one if it still leaves ``v``
        (else take ``candidate``, which does), then, if ``v`` is on the boundary, switch to the
        interior halfedge whose twin is a boundary halfedge."""
        prev, tail, face = self._prev, self._tail, self._face
        h = int(self._vertex_halfedge[v])
        if h < 0 or self._edel[h >> 1] or tail[h] != v:
            h = candidate
        start = g = h
        while True:
            if face[g ^ 1] < 0 and face[g] >= 0:
                h = g
                break
            g = int(prev[g]) ^ 1
            if g == start:
                break
        self._vertex_halfedge[v] = h

    def _link(self, a: int, b: int) -> None:
        """next(a) = b (and prev(b) = a)."""
        self._next[a] = b
        self._prev[b] = a

    # ============================================================== flip
    def _flip_problem(self, e: int):
        """Why edge ``e`` cannot be flipped, or None."""
        h = 2 * e
        nxt, tail, face = self._next, self._tail, self._face
        if face[h] < 0 or face[h ^ 1] < 0:
            return "it is a boundary edge"
        a = int(tail[nxt[nxt[h]]])       # corner opposite to the edge in the face of h
        b = int(tail[nxt[nxt[h ^ 1]]])   # ... in the face of twin(h)
        if a == b:
            return f"both faces have the same opposite corner {a}"
        if any(u == b for u in self._ring(a)):
            return f"the opposite corners {a} and {b} are already joined by an edge"
        return None

    def is_flip_ok(self, e: int) -> bool:
        """True if edge ``e`` can be flipped (OpenMesh's ``is_flip_ok``).

        The edge must be live and interior, and the two opposite corners must
        differ and not be joined by an edge already. Triangle meshes only.
        """
        self._triangles_only("is_flip_ok")
        e = self._check("edge", e, self.n_edges)
        if self._edel is not None and self._edel[e]:
            return False
        return self._flip_problem(e) is None

    def flip_edge(self, e: int) -> None:
        """Flip interior edge ``e`` of a triangle mesh to join the two opposite corners.

        The edge keeps its id (and its ``edge_data`` row); its halfedge ``2e``
        then runs from the corner opposite in the face of ``2e + 1`` to the
        corner opposite in the face of ``2e`` (as OpenMesh's ``flip``). The two
        faces keep their ids. Raises :class:`MeshError` naming the reason
        when :meth:`is_flip_ok` is False.
        """
        e = self._live_edge(e, "flip_edge")
        problem = self._flip_problem(e)
        if problem:
            v0, v1 = self._tail[2 * e], self._tail[2 * e + 1]
            raise MeshError(f"cannot flip edge {e} ({v0}, {v1}): {problem}")
        self._reserve()
        nxt, tail, face = self._next, self._tail, self._face
        vertex_halfedge, face_halfedge = self._vertex_halfedge, self._face_halfedge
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
        self._link(a0, a2)
        self._link(a2, b1)
        self._link(b1, a0)
        self._link(b0, b2)
        self._link(b2, a1)
        self._link(a1, b0)
        face[a1] = fb
        face[b1] = fa
        face_halfedge[fa] = a2    # = next(a0); see "Face halfedges" in the module docstring
        face_halfedge[fb] = b2
        if vertex_halfedge[va0] == b0:
            vertex_halfedge[va0] = a1
        if vertex_halfedge[vb0] == a0:
            vertex_halfedge[vb0] = b1
        self._changed()

    # ============================================================== splits
    def split_edge(self, e: int, t: float = 0.5) -> int:
        """Insert a vertex on edge ``e`` and split the one or two faces at it; return the new vertex.

        The new vertex is at ``(1 - t) p0 + t p1`` for ``(v0, v1) = edge_vertices(e)``,
        and gets id ``n_vertices``; edges and faces are created and numbered as
        OpenMesh's ``split(eh, vh)`` does. Boundary edges may be split.
        See :mod:`halfedge.editing` for how attributes follow.
        """
        # OpenMesh's TriConnectivity::split(eh, vh): the new vertex v cuts e, whose halfedge 2e keeps
        # its id and now starts at v; the half beyond v is a new edge; _split_left_face and
        # _split_right_face cut the faces on either side (a boundary side is relinked instead).
        e = self._live_edge(e, "split_edge")
        t = _check_weight(t, f"split_edge({e})")
        h0 = 2 * e
        o0 = h0 + 1
        f0, f3 = int(self._face[h0]), int(self._face[o0])
        parents = [f for f in (f0, f3) if f >= 0]   # the faces cut in two
        n_v, n_e, n_f = self.n_vertices, self.n_edges, self.n_faces
        v, first_edge, first_face = self._allocate(1, 1 + len(parents), len(parents))
        tail, vertex_halfedge = self._tail, self._vertex_halfedge
        v2 = int(tail[h0])                      # tip of o0
        w = int(tail[o0])
        self._positions[v] = (1.0 - t) * self._positions[v2] + t * self._positions[w]
        e1 = 2 * first_edge                     # new edge v -> v2
        t1 = e1 + 1
        new_edge, new_face = first_edge + 1, first_face
        tail[e1], tail[t1] = v, v2
        vertex_halfedge[v] = h0
        tail[h0] = v                            # o0 now points to v
        if f0 >= 0:
            self._split_left_face(h0, t1, 2 * new_edge, new_face)
            new_edge, new_face = new_edge + 1, new_face + 1
        else:
            self._link(int(self._prev[h0]), t1)
            self._link(t1, h0)
            vertex_halfedge[v] = e1             # interior, its twin t1 is on the boundary
        if f3 >= 0:
            self._split_right_face(o0, e1, 2 * new_edge, new_face)
            new_edge += 1
        else:
            self._link(e1, int(self._next[o0]))
            self._link(o0, e1)
            # the new vertex keeps h0: interior, and its twin o0 is on the boundary
        if vertex_halfedge[v2] == h0:
            vertex_halfedge[v2] = t1
        self._split_edge_attributes((n_v, n_e, n_f), e, (v2, w), t, new_edge - first_edge, parents)
        self._changed()
        return v

    def _split_left_face(self, h0: int, t1: int, e0: int, f1: int) -> None:
        """Cut the face of ``h0`` (which now leaves the new vertex ``v``) by a new edge ``e0``.

        ``e0`` runs from ``v`` to the corner opposite; ``t1`` (into ``v``) is the
        other half of the split edge. The face keeps ``h0`` and its next
        halfedge, the new face ``f1`` takes the rest.
        """
        nxt, tail, face, face_halfedge = self._next, self._tail, self._face, self._face_halfedge
        f0 = int(face[h0])
        h1 = int(nxt[h0])
        h2 = int(nxt[h1])
        t0 = e0 + 1
        tail[e0], tail[t0] = tail[h0], tail[h2]  # new edge v -> v1, the corner opposite
        face_halfedge[f0] = h1
        face_halfedge[f1] = t1
        face[h1] = face[t0] = face[h0] = f0
        face[h2] = face[t1] = face[e0] = f1
        self._link(h0, h1)
        self._link(h1, t0)
        self._link(t0, h0)
        self._link(e0, h2)
        self._link(h2, t1)
        self._link(t1, e0)

    def _split_right_face(self, o0: int, e1: int, e2: int, f2: int) -> None:
        """Cut the face of ``o0`` (which now points to the new vertex ``v``) by a new edge ``e2``.

        ``e2`` runs from ``v`` to the corner opposite; ``e1`` (from ``v``) is the
        other half of the split edge. The face keeps ``o0`` and its previous
        halfedge, the new face ``f2`` takes the rest.
        """
        nxt, tail, face, face_halfedge = self._next, self._tail, self._face, self._face_halfedge
        f3 = int(face[o0])
        o1 = int(nxt[o0])
        o2 = int(nxt[o1])
        t2 = e2 + 1
        tail[e2], tail[t2] = tail[e1], tail[o2]  # new edge v -> v3, the corner opposite
        face_halfedge[f2] = t2
        face_halfedge[f3] = e2
        face[o1] = face[t2] = face[e1] = f2
        face[o2] = face[o0] = face[e2] = f3
        self._link(e1, o1)
        self._link(o1, t2)
        self._link(t2, e1)
        self._link(o0, e2)
        self._link(e2, o2)
        self._link(o2, o0)

    def _split_edge_attributes(self, counts, e: int, ends, t: float, n_new_edges: int, parents) -> None:
        """Rows for the new vertex, edges, halfedges and faces of a split of edge ``e`` (module docstring)."""
        n_v, n_e, n_f = counts
        self.vertex_data.extend_rows(n_v, n_v + 1, lambda rows: _mix(rows, ends, (1.0 - t, t)))
        self.edge_data.extend_rows(n_e, n_e + n_new_edges, lambda rows: np.concatenate(
            [rows[[e]], _zeros(rows, n_new_edges - 1)]))
        self.halfedge_data.extend_rows(2 * n_e, 2 * (n_e + n_new_edges), lambda rows: np.concatenate(
            [rows[[2 * e + 1, 2 * e]], _zeros(rows, 2 * n_new_edges - 2)]))
        self.face_data.extend_rows(n_f, n_f + len(parents), lambda rows: rows[parents])

    def split_face(self, f: int, barycentric=(1 / 3, 1 / 3, 1 / 3)) -> int:
        """Insert a vertex inside triangle ``f`` and join it to the three corners; return it.

        The vertex is at ``sum(barycentric[i] * p[face_vertices(f)[i]])`` (the
        weights are normalized to sum 1). Face ``f`` keeps the corner pair
        starting at its halfedge; two faces are added (as OpenMesh's
        ``split(fh, vh)``).
        """
        self._triangles_only("split_face")
        f = self._check("face", f, self.n_faces)
        if self._fdel is not None and self._fdel[f]:
            raise MeshError(f"split_face: face {f} is deleted (garbage_collection() pending)")
        weights = np.asarray(barycentric, dtype=np.float64).reshape(-1)
        if weights.size != 3 or not np.isfinite(weights).all() or abs(weights.sum()) < 1e-300:
            raise MeshError(f"split_face({f}): barycentric must be 3 finite weights with a nonzero sum, "
                            f"got {np.asarray(barycentric).tolist()}")
        weights = weights / weights.sum()
        n_v, n_e, n_f = self.n_vertices, self.n_edges, self.n_faces
        v, first_edge, first_face = self._allocate(1, 3, 2)
        nxt, tail, face = self._next, self._tail, self._face
        first = int(self._face_halfedge[f])
        corners = (int(tail[first]), int(tail[nxt[first]]), int(tail[self._prev[first]]))
        hend = int(self._prev[first])           # OpenMesh's halfedge of the face
        self._positions[v] = weights @ self._positions[list(corners)]
        # OpenMesh's PolyConnectivity::split(fh, vh), unrolled for a triangle
        hold = 2 * first_edge                   # new edge tip(hend) -> v
        tail[hold], tail[hold + 1] = corners[0], v
        self._link(hend, hold)
        face[hold] = f
        hold ^= 1
        new_face, new_edge = first_face, first_edge + 1
        hh = first
        while hh != hend:
            hnext = int(nxt[hh])
            hnew = 2 * new_edge                 # new edge tip(hh) -> v
            tail[hnew], tail[hnew + 1] = int(tail[hnext]), v
            self._link(hnew, hold)
            self._link(hold, hh)
            self._link(hh, hnew)
            face[hnew] = face[hold] = face[hh] = new_face
            self._face_halfedge[new_face] = hnew
            hold = hnew ^ 1
            hh = hnext
            new_face += 1
            new_edge += 1
        self._link(hold, hend)
        self._link(int(nxt[hend]), hold)
        face[hold] = f
        self._face_halfedge[f] = 2 * first_edge
        self._vertex_halfedge[v] = hold
        self.vertex_data.extend_rows(n_v, n_v + 1, lambda rows: _mix(rows, corners, weights))
        self.edge_data.extend_rows(n_e, n_e + 3, lambda rows: _zeros(rows, 3))
        self.halfedge_data.extend_rows(2 * n_e, 2 * n_e + 6, lambda rows: _zeros(rows, 6))
        self.face_data.extend_rows(n_f, n_f + 2, lambda rows: rows[[f, f]])
        self._changed()
        return v

    # ============================================================== collapse
    def _collapse_problem(self, h: int):
        """Why halfedge ``h`` cannot be collapsed (OpenMesh's ``is_collapse_ok``), or None."""
        nxt, tail, face = self._next, self._tail, self._face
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
        ring0 = list(self._ring(v0))
        if ring0.count(v1) > 1:
            # not one of OpenMesh's conditions: it collapses and leaves the parallel edge as a loop
            # (an edge from a vertex to itself), which is no longer a triangle mesh
            return (f"vertices {v0} and {v1} are joined by {ring0.count(v1)} edges: the collapse would turn "
                    "the others into loops")
        ring1 = set(self._ring(v1))
        for u in ring0:
            if u in ring1 and u != vl and u != vr:
                return (f"vertices {v0} and {v1} have the common neighbour {u}, which is not a corner of the faces "
                        "at the edge (the collapse would make a non-manifold edge)")
        if self._is_boundary_vertex(v0) and self._is_boundary_vertex(v1) and face[h] >= 0 and face[o] >= 0:
            return f"it is an interior edge joining the boundary vertices {v0} and {v1}"
        return None

    def is_collapse_ok(self, e: int) -> bool:
        """True if edge ``e`` can be collapsed (OpenMesh's link conditions, and one more).

        Both endpoints and the edge are live; on each side that has a face,
        the face's two other edges are not both boundary edges; the two
        opposite corners differ; the endpoints' one-rings share no vertex but
        the opposite corners; an edge between two boundary vertices is a
        boundary edge. Triangle meshes only.

        One condition more than OpenMesh's ``is_collapse_ok``: no other edge
        joins the same two vertices. Parallel edges arise on tiny closed
        meshes (collapse an edge of a tetrahedron, then split an edge);
        OpenMesh collapses one of them and leaves the other as a loop, an
        edge from a vertex to itself, which :meth:`validate` rejects.
        """
        self._triangles_only("is_collapse_ok")
        e = self._check("edge", e, self.n_edges)
        if self._edel is not None and self._edel[e]:
            return False
        return self._collapse_problem(2 * e) is None

    def _delete_edge(self, e: int) -> None:
        self._edel[e] = True
        for name in _HALFEDGE_ARRAYS:
            getattr(self, name)[2 * e: 2 * e + 2] = -1

    def _collapse_loop(self, h0: int, deleted_faces: list, deleted_edges: list) -> tuple[int, int]:
        """Remove the two-halfedge loop ``h0, next(h0)``, keeping ``h1 = next(h0)`` in the face across ``h0``.

        Returns the two loop vertices' new outgoing halfedges as (vertex, halfedge) pairs.
        """
        nxt, prev, tail, face = self._next, self._prev, self._tail, self._face
        h1 = int(nxt[h0])
        o0 = h0 ^ 1
        o1 = h1 ^ 1
        v0 = int(tail[h1])                      # tip of h0
        v1 = int(tail[h0])                      # tip of h1
        fh, fo = int(face[h0]), int(face[o0])
        self._link(h1, int(nxt[o0]))
        self._link(int(prev[o0]), h1)
        face[h1] = fo
        if fo >= 0 and self._face_halfedge[fo] == o0:
            self._face_halfedge[fo] = h1
        if fh >= 0:
            deleted_faces.append(fh)
        deleted_edges.append(h0 >> 1)
        return (v0, h1), (v1, o1)

    def collapse_edge(self, e: int, t: float = 0.5) -> int:
        """Collapse edge ``e`` into one vertex at ``(1 - t) p0 + t p1``; return that vertex.

        ``(v0, v1) = edge_vertices(e)``: ``v1`` survives (OpenMesh's
        ``collapse`` of halfedge ``2e``), ``v0``, the edge, the one or two
        faces at it and one more edge of each are *deleted*: marked, keeping
        their ids until :meth:`garbage_collection`. Raises :class:`MeshError`
        naming the reason when :meth:`is_collapse_ok` is False.
        """
        e = self._live_edge(e, "collapse_edge")
        t = _check_weight(t, f"collapse_edge({e})")
        h = 2 * e
        problem = self._collapse_problem(h)
        if problem:
            raise MeshError(f"cannot collapse edge {e} ({int(self._tail[h])}, {int(self._tail[h ^ 1])}): {problem}")
        self._reserve(positions=True)
        nxt, prev, tail, face = self._next, self._prev, self._tail, self._face
        o = h ^ 1
        hn, hp = int(nxt[h]), int(prev[h])
        on, op = int(nxt[o]), int(prev[o])
        fh, fo = int(face[h]), int(face[o])
        vo, vh = int(tail[h]), int(tail[o])     # vo is removed, vh survives
        n_v = self.n_vertices
        self._positions[vh] = (1.0 - t) * self._positions[vo] + t * self._positions[vh]
        self.vertex_data.assign_row(vh, n_v, lambda rows: _mix(rows, (vo, vh), (1.0 - t, t))[0])
        # PolyConnectivity::collapse_edge: every halfedge leaving vo now leaves vh
        g = h
        while True:
            tail[g] = vh
            g = int(prev[g]) ^ 1
            if g == h:
                break
        self._link(hp, hn)
        self._link(op, on)
        if fh >= 0:
            self._face_halfedge[fh] = nxt[hn]
        if fo >= 0:
            self._face_halfedge[fo] = nxt[on]
        deleted_faces: list = []
        deleted_edges = [e]
        fixes = [(vh, hn)]
        # PolyConnectivity::collapse: remove the loops left where the faces were triangles
        if nxt[nxt[hn]] == hn:
            fixes += self._collapse_loop(int(nxt[hn]), deleted_faces, deleted_edges)
        if nxt[nxt[on]] == on:
            fixes += self._collapse_loop(on, deleted_faces, deleted_edges)
        for edge in deleted_edges:
            self._delete_edge(edge)
        for f in deleted_faces:
            self._fdel[f] = True
            self._face_halfedge[f] = -1
        self._vdel[vo] = True
        self._vertex_halfedge[vo] = -1
        for v, candidate in fixes:
            self._fix_vertex_halfedge(v, candidate)
        dv, de, df = self._n_deleted
        self._n_deleted = (dv + 1, de + len(deleted_edges), df + len(deleted_faces))
        self._changed()
        return vh

    # ============================================================== garbage collection
    def _maps(self):
        """Old-to-new maps (-1 for deleted) and the kept ids of vertices, edges, faces, halfedges."""
        kept = []
        maps = []
        for deleted, n in ((self._vdel, self.n_vertices), (self._edel, self.n_edges), (self._fdel, self.n_faces)):
            keep = np.ones(n, dtype=bool) if deleted is None else ~deleted
            new = np.full(n, -1, dtype=INDEX)
            ids = np.flatnonzero(keep)
            new[ids] = np.arange(ids.size, dtype=INDEX)
            kept.append(ids)
            maps.append(new)
        vmap, emap, fmap = maps
        halfedges = np.arange(self.n_halfedges, dtype=INDEX)
        hmap = np.where(emap[halfedges >> 1] >= 0, 2 * emap[halfedges >> 1] + (halfedges & 1), -1)
        kept_h = np.flatnonzero(hmap >= 0)
        return (vmap, emap, fmap, hmap), (kept[0], kept[1], kept[2], kept_h)

    def _check_references(self, maps, kept) -> None:
        """Raise InvalidMeshError if a live element refers to a deleted or missing one."""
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

        check(kept_h, self._next, hmap, "halfedge", "next", False)
        check(kept_h, self._prev, hmap, "halfedge", "prev", False)
        check(kept_h, self._tail, vmap, "halfedge", "tail", False)
        check(kept_h, self._face, fmap, "halfedge", "face", True)
        check(kept_v, self._vertex_halfedge, hmap, "vertex", "halfedge", True)
        check(kept_f, self._face_halfedge, hmap, "face", "halfedge", False)

    def _live_connectivity(self):
        """The live part of the connectivity, renumbered, for ``validate()``.

        Returns the arguments of the checks in :mod:`halfedge.mesh`: compacted ``next``,
        ``tail``, ``face``, ``vertex_halfedge``, ``face_halfedge``, face sizes and
        the original ids of the kept halfedges and vertices (for messages).
        """
        maps, kept = self._maps()
        self._check_references(maps, kept)
        vmap, _emap, fmap, hmap = maps
        kept_v, _kept_e, kept_f, kept_h = kept
        face = self._face[kept_h]
        return (hmap[self._next[kept_h]], vmap[self._tail[kept_h]], np.where(face >= 0, fmap[face], -1),
                np.where(self._vertex_halfedge[kept_v] >= 0, hmap[self._vertex_halfedge[kept_v]], -1),
                hmap[self._face_halfedge[kept_f]], np.full(kept_f.size, 3, dtype=INDEX), kept_h, kept_v,
                hmap[self._prev[kept_h]])

    def garbage_collection(self) -> GarbageMaps:
        """Remove deleted elements, compacting every array in order; return the index maps.

        Returns
        -------
        GarbageMaps
            Named tuple ``(vertices, edges, faces, halfedges)`` of int64
            arrays mapping each old id to its new id (-1 for deleted ones).
            Attributes (``vertex_data``, ...) are compacted the same way.
        """
        maps, kept = self._maps()
        vmap, emap, fmap, hmap = maps
        kept_v, kept_e, kept_f, kept_h = kept
        if self.has_garbage():
            self._check_references(maps, kept)
            face = self._face[kept_h]
            vertex_halfedge = self._vertex_halfedge[kept_v]
            arrays = {
                "_next": hmap[self._next[kept_h]],
                "_prev": hmap[self._prev[kept_h]],
                "_tail": vmap[self._tail[kept_h]],
                "_face": np.where(face >= 0, fmap[face], -1),
                "_vertex_halfedge": np.where(vertex_halfedge >= 0, hmap[vertex_halfedge], -1),
                "_face_halfedge": hmap[self._face_halfedge[kept_f]],
                "_positions": self._positions[kept_v],
            }
            for name, array in arrays.items():
                setattr(self, name, array)
            self._buffers = {name: array for name, array in arrays.items()}
            self._vdel = self._buffers["_vdel"] = np.zeros(kept_v.size, dtype=bool)
            self._edel = self._buffers["_edel"] = np.zeros(kept_e.size, dtype=bool)
            self._fdel = self._buffers["_fdel"] = np.zeros(kept_f.size, dtype=bool)
            self._conn_shared = self._positions_shared = False
            self.vertex_data.compact_rows(vmap >= 0)
            self.edge_data.compact_rows(emap >= 0)
            self.face_data.compact_rows(fmap >= 0)
            self.halfedge_data.compact_rows(hmap >= 0)
            self._n_deleted = (0, 0, 0)
            self._changed()
        for array in (vmap, emap, fmap, hmap):
            array.flags.writeable = False
        return GarbageMaps(vmap, emap, fmap, hmap)


# The operations as functions of a mesh, as this module offered them before the mixin.
is_flip_ok = MeshEditing.is_flip_ok
flip_edge = MeshEditing.flip_edge
split_edge = MeshEditing.split_edge
split_face = MeshEditing.split_face
is_collapse_ok = MeshEditing.is_collapse_ok
collapse_edge = MeshEditing.collapse_edge
garbage_collection = MeshEditing.garbage_collection
