"""Topology editing in rounds: many independent flips, splits or collapses applied at once, in numpy.

:class:`WorkingMesh` holds a triangle mesh's connectivity as plain, writable
numpy arrays, numbered as :class:`halfedge.SurfaceMesh` numbers them
(``twin(h) = h ^ 1``, ``edge(h) = h // 2``, ``next``, ``prev``, ``tail``, ``face``
per halfedge, one halfedge per vertex and face). Its operations take *sets*
of elements and apply each element's edit exactly as the one-at-a-time
editing methods of :class:`halfedge.SurfaceMesh` (OpenMesh's
``TriConnectivity``) would, all at once:

* :meth:`WorkingMesh.collapse` -- halfedges ``h``: ``tail(h)`` merges into ``tip(h)``;
* :meth:`WorkingMesh.flip` -- interior edges;
* :meth:`WorkingMesh.split` -- edges, each at a new vertex;
* :meth:`WorkingMesh.compact` -- drop deleted elements (garbage collection).

The sets must be *independent*, so that the edits do not interact: no two
collapses have endpoints in a common face (their closed one-rings of faces
are disjoint), no two flips or splits share a face. The selection functions
:func:`independent_collapses` and :func:`independent_edges` pick such sets
from priorities, in numpy: an element is taken when it has the best priority
of every element it conflicts with, so a round takes local optima, like a
greedy algorithm would, but all of them at once. Whether an edit is allowed
(link conditions, normal flips) is the caller's business: the collapse
conditions of :meth:`halfedge.SurfaceMesh.is_collapse_ok` are
:meth:`WorkingMesh.collapse_ok` here, tested equal to it.

Nothing here loops over elements in Python; each operation is a few passes
of numpy over the affected halfedges, and :meth:`WorkingMesh.compact` one
pass over all of them.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from ..errors import MeshError
from ..mesh import SurfaceMesh
from .vectors import cross, dot

__all__ = ["WorkingMesh", "CompactMaps", "independent_collapses", "independent_collapses_by_rank", "priority_ranks",
           "independent_edges", "independent_flips", "independent_by_vertices", "EXCLUDED",
           "collapse_normals_ok", "constrained_collapses"]

#: Old-to-new ids after :meth:`WorkingMesh.compact` (-1 for deleted elements).
CompactMaps = namedtuple("CompactMaps", "vertices edges faces")


class WorkingMesh:
    """A triangle mesh's connectivity and positions as writable numpy arrays, edited in rounds.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh without pending deletions; its arrays are copied
        (the mesh is not changed).

    Attributes
    ----------
    positions : (V, 3) float64
    next, prev, tail, face : (H,) int64
        ``face`` is -1 for boundary halfedges; deleted halfedges hold -1 everywhere.
    vertex_halfedge : (V,) int64
        An outgoing halfedge (-1 for isolated and deleted vertices).
    face_halfedge : (F,) int64
    vertex_deleted, edge_deleted, face_deleted : bool arrays

    Examples
    --------
    Collapse two far-apart edges of an icosphere in one call, then compact:

    >>> from halfedge import shapes
    >>> W = WorkingMesh(shapes.icosphere(1))
    >>> h = np.array([0, 2 * 100])
    >>> bool(W.collapse_ok(h).all())
    True
    >>> W.collapse(h)
    >>> _maps = W.compact()
    >>> out = W.to_mesh()
    >>> out.n_faces, out.euler_characteristic()
    (76, 2)
    """

    def __init__(self, mesh: SurfaceMesh):
        if mesh.has_garbage():
            raise MeshError("WorkingMesh: the mesh has deleted elements; call mesh.garbage_collection() first")
        mesh.require_triangles("WorkingMesh")
        self.positions = np.array(mesh.positions, dtype=np.float64)
        self.next = np.array(mesh.halfedge_next, dtype=np.int64)
        self.prev = np.array(mesh.halfedge_prev, dtype=np.int64)
        self.tail = np.array(mesh.halfedge_tail, dtype=np.int64)
        self.face = np.array(mesh.halfedge_face, dtype=np.int64)
        self.vertex_halfedge = np.array(mesh.vertex_halfedge, dtype=np.int64)
        self.face_halfedge = np.array(mesh.face_halfedge, dtype=np.int64)
        self.vertex_deleted = np.zeros(mesh.n_vertices, dtype=bool)
        self.edge_deleted = np.zeros(mesh.n_edges, dtype=bool)
        self.face_deleted = np.zeros(mesh.n_faces, dtype=bool)
        self._degrees = None            # degrees(), until the next edit
        self._boundary = None           # boundary_vertices(), until the next edit

    # ------------------------------------------------------------------ counts and bulk queries
    @property
    def n_vertices(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_halfedges(self) -> int:
        return int(self.next.size)

    @property
    def n_edges(self) -> int:
        return self.n_halfedges // 2

    @property
    def n_faces(self) -> int:
        return int(self.face_halfedge.size)

    def n_live_faces(self) -> int:
        return self.n_faces - int(self.face_deleted.sum())

    @property
    def tip(self) -> np.ndarray:
        """(H,) ``tail(twin(h))``."""
        return self.tail.reshape(-1, 2)[:, ::-1].reshape(-1)

    def live_edges(self) -> np.ndarray:
        return np.flatnonzero(~self.edge_deleted)

    def face_vertices(self) -> np.ndarray:
        """(F, 3) the corners of every face, from its halfedge (rows of deleted faces are garbage)."""
        h0 = np.maximum(self.face_halfedge, 0)
        h1 = self.next[h0]
        return np.stack([self.tail[h0], self.tail[h1], self.tail[self.next[h1]]], axis=1)

    def boundary_vertices(self) -> np.ndarray:
        """(V,) bool: vertices with a boundary halfedge (read-only; recomputed after an edit)."""
        if self._boundary is None:
            mask = np.zeros(self.n_vertices, dtype=bool)
            mask[self.tail[(self.face == -1) & (self.tail >= 0)]] = True
            mask.flags.writeable = False
            self._boundary = mask
        return self._boundary

    def degrees(self) -> np.ndarray:
        """(V,) number of edges at each vertex (read-only; recomputed after an edit)."""
        if self._degrees is None:
            live = self.tail >= 0
            self._degrees = np.bincount(self.tail[live], minlength=self.n_vertices)
            self._degrees.flags.writeable = False
        return self._degrees

    def boundary_edges(self) -> np.ndarray:
        """(E,) bool: live edges with a boundary halfedge."""
        return ((self.face[0::2] == -1) | (self.face[1::2] == -1)) & ~self.edge_deleted

    def outgoing(self, vertices: np.ndarray, width: int | None = None) -> np.ndarray:
        """(k, d) outgoing halfedges of each vertex, counter-clockwise from its vertex halfedge, padded with -1.

        A vectorized circulator: every walk steps ``h = twin(prev(h))`` until it
        is back at its start. ``d`` is the largest degree met (or ``width``).
        """
        vertices = np.asarray(vertices, dtype=np.int64)
        start = self.vertex_halfedge.take(vertices)
        degree = np.where(start >= 0, self.degrees().take(vertices), 0)
        if width is None:
            width = int(degree.max(initial=0))
        width = max(width, 1)
        # every walk takes all `width` steps (no shrinking set of active walks: plain takes), then the steps
        # past each vertex's degree (back at its start, or none for an isolated vertex) are blanked
        walk = np.empty((width, vertices.size), dtype=np.int64)
        h, prev = start, self.prev
        for step in range(width):
            walk[step] = h
            if step + 1 < width:
                h = prev.take(h) ^ 1
        out = walk.T.copy()
        out[np.arange(width) >= degree[:, None]] = -1
        return out

    def to_mesh(self) -> SurfaceMesh:
        """A :class:`SurfaceMesh` of the live faces (the working mesh must be compact)."""
        if self.vertex_deleted.any() or self.edge_deleted.any() or self.face_deleted.any():
            raise MeshError("WorkingMesh.to_mesh: compact() first")
        return SurfaceMesh(self.positions, self.face_vertices())

    # ------------------------------------------------------------------ conditions
    def collapse_ok(self, halfedges: np.ndarray, simplicial: bool = True, rings=None) -> np.ndarray:
        """(k,) bool: can ``tail(h)`` be merged into ``tip(h)``? The conditions of ``SurfaceMesh.is_collapse_ok``.

        On each side that has a face, its two other edges are not both on the
        boundary; the opposite corners differ; the endpoints' one-rings share
        no vertex but the opposite corners and are not joined by a second
        edge; an interior edge does not join two boundary vertices. With
        ``simplicial`` (default) two more conditions keep the result a
        simplicial surface (no two faces on the same three vertices): an
        opposite corner keeps at least 3 edges (2 on the boundary), and the
        merged vertex keeps at least 3 edges (2 on the boundary). ``rings``:
        the :meth:`outgoing` halfedges of the tails and tips, if the caller
        has them.
        """
        h = np.asarray(halfedges, dtype=np.int64)
        ok = np.ones(h.size, dtype=bool)
        if not h.size:
            return ok
        nxt, tail, face = self.next, self.tail, self.face
        o = h ^ 1
        v0, v1 = tail[h], tail[o]
        fh, fo = face[h] >= 0, face[o] >= 0
        hn, on = nxt[h], nxt[o]
        hp, op = nxt[hn], nxt[on]
        vl = np.where(fh, tail[hp], -1)
        vr = np.where(fo, tail[op], -2)
        ok &= ~(fh & (face[hn ^ 1] < 0) & (face[hp ^ 1] < 0))
        ok &= ~(fo & (face[on ^ 1] < 0) & (face[op ^ 1] < 0))
        ok &= vl != vr
        boundary = self.boundary_vertices()
        ok &= ~(boundary[v0] & boundary[v1] & fh & fo)
        degree = self.degrees()
        if not simplicial:
            degree = np.full(degree.size, 10 ** 6)
        # the opposite corners lose an edge; the merged vertex has deg(v0) + deg(v1) - 2 - (faces at the edge)
        low = lambda v: np.where(boundary[v], 2, 3)  # noqa: E731
        ok &= ~fh | (degree[np.maximum(vl, 0)] - 1 >= low(np.maximum(vl, 0)))
        ok &= ~fo | (degree[np.maximum(vr, 0)] - 1 >= low(np.maximum(vr, 0)))
        merged = degree[v0] + degree[v1] - 2 - fh.astype(int) - fo.astype(int)
        ok &= merged >= np.where(boundary[v0] | boundary[v1], 2, 3)
        # link condition: the common neighbours are exactly the opposite corners
        check = np.flatnonzero(ok)
        if check.size:
            if rings is None:
                out0, out1 = self.outgoing(v0[check]), self.outgoing(v1[check])
            else:
                out0, out1 = rings[0][check], rings[1][check]
            ring0 = np.where(out0 >= 0, self.tail[out0 ^ 1], -1)
            ring1 = np.where(out1 >= 0, self.tail[out1 ^ 1], -1)
            n_v = self.n_vertices
            row0 = np.repeat(np.arange(check.size), ring0.shape[1]).reshape(ring0.shape)
            row1 = np.repeat(np.arange(check.size), ring1.shape[1]).reshape(ring1.shape)
            twice = np.bincount(row0[ring0 == v1[check][:, None]], minlength=check.size) > 1
            keys = np.concatenate([(row0 * n_v + ring0)[ring0 >= 0], (row1 * n_v + ring1)[ring1 >= 0]])
            keys.sort()
            dup = keys[1:][keys[1:] == keys[:-1]]
            rows, common = dup // n_v, dup % n_v
            corner = (common == vl[check][rows]) | (common == vr[check][rows])
            bad = np.bincount(rows[~corner], minlength=check.size) > 0
            ok[check] = ~(bad | twice)
        return ok

    def flip_ok(self, edges: np.ndarray) -> np.ndarray:
        """(k,) bool: the conditions of ``SurfaceMesh.is_flip_ok`` (interior, opposite corners differ and not joined)."""
        e = np.asarray(edges, dtype=np.int64)
        h = 2 * e
        face, nxt, tail = self.face, self.next, self.tail
        ok = (face[h] >= 0) & (face[h ^ 1] >= 0)
        a = tail[nxt[nxt[h]]]
        b = tail[nxt[nxt[h ^ 1]]]
        ok &= a != b
        check = np.flatnonzero(ok)
        if check.size:
            out = self.outgoing(a[check])
            ring = np.where(out >= 0, self.tail[out ^ 1], -1)
            ok[check] = ~(ring == b[check][:, None]).any(axis=1)
        return ok

    # ------------------------------------------------------------------ edits
    def collapse(self, halfedges: np.ndarray, points: np.ndarray | None = None) -> None:
        """Merge ``tail(h)`` into ``tip(h)`` for each of the independent halfedges, at ``points`` (k, 3).

        The edge of ``h``, the one or two faces at it and one more edge of each
        are deleted (as ``SurfaceMesh.collapse_edge``); the merged vertex keeps
        the id of ``tip(h)`` and moves to ``points`` (default: stays). The
        conditions (:meth:`collapse_ok`) and independence are the caller's.
        """
        h = np.asarray(halfedges, dtype=np.int64)
        if not h.size:
            return
        nxt, prv, tail, face = self.next, self.prev, self.tail, self.face
        o = h ^ 1
        v0, v1 = tail[h].copy(), tail[o].copy()
        if points is not None:
            self.positions[v1] = points
        fh, fo = face[h].copy(), face[o].copy()
        hn, hp = nxt[h].copy(), prv[h].copy()
        on, op = nxt[o].copy(), prv[o].copy()
        degree, boundary = self._updated_caches(v0, v1, fh >= 0, fo >= 0, tail[hp], tail[op])
        vmap = np.arange(self.n_vertices + 1)
        vmap[v0] = v1
        vmap[-1] = -1                                      # deleted halfedges' -1 reads the last slot
        vmap.take(tail, out=tail)
        # a boundary side: the boundary loop skips o
        side = fo < 0
        self._link(op[side], on[side])
        side = fh < 0
        self._link(hp[side], hn[side])
        deleted_edges = [h >> 1]
        # an interior side (h, hn, hp): hn takes the place of b = twin(hp) (both now v1 -> vl); edge(hp) goes
        side = np.flatnonzero(fh >= 0)
        self._replace(hp[side] ^ 1, hn[side])
        deleted_edges.append(hp[side] >> 1)
        # the other side (o, on, op): op takes the place of c = twin(on) (both now vr -> v1); edge(on) goes
        side = np.flatnonzero(fo >= 0)
        self._replace(on[side] ^ 1, op[side])
        deleted_edges.append(on[side] >> 1)
        edges = np.concatenate(deleted_edges)
        self.edge_deleted[edges] = True
        for array in (nxt, prv, tail, face):
            array[2 * edges] = -1
            array[2 * edges + 1] = -1
        gone = np.concatenate([fh[fh >= 0], fo[fo >= 0]])
        self.face_deleted[gone] = True
        self.face_halfedge[gone] = -1
        self.vertex_deleted[v0] = True
        self.vertex_halfedge[v0] = -1
        self._fix_vertex_halfedges()
        self._degrees, self._boundary = degree, boundary

    def _updated_caches(self, v0, v1, fh, fo, vl, vr):
        """degrees() and boundary_vertices() after the collapses of ``v0`` into ``v1`` (None if not cached).

        The survivor has ``deg(v0) + deg(v1) - 2 - (faces at the edge)`` edges,
        each opposite corner (``vl`` where ``fh``, ``vr`` where ``fo``) one
        fewer; the survivor is on the boundary if either end was. No other
        vertex changes (the collapses are independent).
        """
        degree, boundary = self._degrees, self._boundary
        if degree is not None:
            degree = degree.copy()
            degree[v1] += degree[v0] - 2 - fh - fo
            degree[v0] = 0
            np.subtract.at(degree, vl[fh], 1)                   # a corner may be shared by two collapses
            np.subtract.at(degree, vr[fo], 1)
            degree.flags.writeable = False
        if boundary is not None:
            boundary = boundary.copy()
            boundary[v1] |= boundary[v0]
            boundary[v0] = False
            boundary.flags.writeable = False
        return degree, boundary

    def _link(self, a: np.ndarray, b: np.ndarray) -> None:
        self.next[a] = b
        self.prev[b] = a

    def _replace(self, old: np.ndarray, new: np.ndarray) -> None:
        """Put halfedge ``new`` where ``old`` is in its face or boundary loop (``old`` is then unlinked)."""
        if not old.size:
            return
        before, after = self.prev[old].copy(), self.next[old].copy()
        self._link(before, new)
        self._link(new, after)
        f = self.face[old].copy()
        self.face[new] = f
        inner = f >= 0
        fix = inner.copy()
        fix[inner] = self.face_halfedge[f[inner]] == old[inner]
        self.face_halfedge[f[fix]] = new[fix]

    def _fix_vertex_halfedges(self) -> None:
        """Every live vertex gets an outgoing halfedge; a boundary vertex the one whose twin is a boundary halfedge."""
        self._degrees = self._boundary = None
        vh = np.full(self.n_vertices + 1, -1, dtype=np.int64)   # the last slot takes deleted halfedges' -1
        vh[self.tail] = np.arange(self.n_halfedges)               # the last halfedge leaving each vertex
        boundary = np.flatnonzero(self.face == -1) ^ 1
        vh[self.tail.take(boundary)] = boundary         # tail(twin(b)) = tip(b): the interior halfedge leaving it
        self.vertex_halfedge = vh[:-1]

    def flip(self, edges: np.ndarray) -> None:
        """Flip each of the independent interior edges (no two in one face), as ``SurfaceMesh.flip_edge``."""
        e = np.asarray(edges, dtype=np.int64)
        if not e.size:
            return
        nxt, tail, face = self.next, self.tail, self.face
        a0 = 2 * e
        b0 = a0 + 1
        a1 = nxt[a0]
        a2 = nxt[a1]
        b1 = nxt[b0]
        b2 = nxt[b1]
        va1 = tail[a2].copy()
        vb1 = tail[b2].copy()
        fa, fb = face[a0].copy(), face[b0].copy()
        tail[a0] = vb1
        tail[b0] = va1
        self._link(a0, a2)
        self._link(a2, b1)
        self._link(b1, a0)
        self._link(b0, b2)
        self._link(b2, a1)
        self._link(a1, b0)
        face[a1] = fb
        face[b1] = fa
        self.face_halfedge[fa] = a0
        self.face_halfedge[fb] = b0
        self._fix_vertex_halfedges()

    def split(self, edges: np.ndarray, points: np.ndarray) -> np.ndarray:
        """Split each of the independent edges (no two in one face) at a new vertex; return the new vertices.

        Edge ``e`` (halfedge ``h = 2e`` or its twin, whichever has a face: call
        it ``a -> b``) keeps ``a -> v``; a new edge ``v -> b`` and one new edge
        from ``v`` to each opposite corner are added, the face of ``a -> b`` is
        cut in two, and so is the other face (if any).
        """
        e = np.asarray(edges, dtype=np.int64)
        k = e.size
        if not k:
            return np.zeros(0, dtype=np.int64)
        face = self.face
        h = 2 * e
        h = np.where(face[h] >= 0, h, h ^ 1)
        o = h ^ 1
        interior = face[o] >= 0
        n_interior = int(interior.sum())
        n_v, n_e, n_f = self.n_vertices, self.n_edges, self.n_faces
        n_new_edges = 2 * k + n_interior
        self._grow(k, n_new_edges, k + n_interior)
        nxt, prv, tail, face = self.next, self.prev, self.tail, self.face
        v = n_v + np.arange(k)
        self.positions[v] = points
        b = tail[o].copy()
        h1 = nxt[h].copy()
        h2 = nxt[h1].copy()
        c = tail[h2].copy()
        f1 = face[h].copy()
        g = 2 * (n_e + np.arange(k))                        # v -> b
        s = 2 * (n_e + k + np.arange(k))                    # v -> c
        f3 = n_f + np.arange(k)
        tail[o] = v
        tail[g], tail[g ^ 1] = v, b
        tail[s], tail[s ^ 1] = v, c
        # the face of h: (a, v, c) and the new face (v, b, c)
        self._link(h, s)
        self._link(s, h2)
        self._link(g, h1)
        self._link(h1, s ^ 1)
        self._link(s ^ 1, g)
        face[s] = f1
        face[g] = face[h1] = face[s ^ 1] = f3
        self.face_halfedge[f1] = h
        self.face_halfedge[f3] = g
        # the other side
        bo = np.flatnonzero(~interior)
        if bo.size:                                        # boundary loop: ... -> (b -> v) -> (v -> a) -> ...
            po = prv[o[bo]].copy()
            self._link(po, g[bo] ^ 1)
            self._link(g[bo] ^ 1, o[bo])
            face[g[bo] ^ 1] = -1
        io = np.flatnonzero(interior)
        if io.size:
            oo = o[io]
            o1 = nxt[oo].copy()
            o2 = nxt[o1].copy()
            d = tail[o2].copy()
            f2 = face[oo].copy()
            t = 2 * (n_e + 2 * k + np.arange(io.size))       # v -> d
            f4 = n_f + k + np.arange(io.size)
            gi = g[io] ^ 1                                   # b -> v
            tail[t], tail[t ^ 1] = v[io], d
            self._link(o1, t ^ 1)
            self._link(t ^ 1, oo)
            self._link(gi, t)
            self._link(t, o2)
            self._link(o2, gi)
            face[t ^ 1] = f2
            face[gi] = face[t] = face[o2] = f4
            self.face_halfedge[f2] = oo
            self.face_halfedge[f4] = gi
        self._fix_vertex_halfedges()
        return v

    def _grow(self, vertices: int, edges: int, faces: int) -> None:
        """Room for new elements (blank rows)."""
        def grown(array, n, fill):
            extra = np.full((n,) + array.shape[1:], fill, dtype=array.dtype)
            return np.concatenate([array, extra])
        self.positions = grown(self.positions, vertices, 0.0)
        self.vertex_halfedge = grown(self.vertex_halfedge, vertices, -1)
        self.vertex_deleted = grown(self.vertex_deleted, vertices, False)
        for name in ("next", "prev", "tail", "face"):
            setattr(self, name, grown(getattr(self, name), 2 * edges, -1))
        self.edge_deleted = grown(self.edge_deleted, edges, False)
        self.face_halfedge = grown(self.face_halfedge, faces, -1)
        self.face_deleted = grown(self.face_deleted, faces, False)

    def compact(self) -> CompactMaps:
        """Drop deleted elements, renumbering in order (as ``SurfaceMesh.garbage_collection``); return the maps."""
        def renumber(deleted):
            keep = ~deleted
            new = np.full(deleted.size, -1, dtype=np.int64)
            new[keep] = np.arange(int(keep.sum()))
            return new, np.flatnonzero(keep)
        vmap, kept_v = renumber(self.vertex_deleted)
        emap, kept_e = renumber(self.edge_deleted)
        fmap, kept_f = renumber(self.face_deleted)
        if kept_v.size == vmap.size and kept_e.size == emap.size and kept_f.size == fmap.size:
            return CompactMaps(vmap, emap, fmap)
        kept_h = np.empty(2 * kept_e.size, dtype=np.int64)
        np.multiply(kept_e, 2, out=kept_h[0::2])
        np.add(kept_h[0::2], 1, out=kept_h[1::2])
        hmap = np.full(self.n_halfedges, -1, dtype=np.int64)
        hmap[kept_h] = np.arange(kept_h.size)
        # take: several times faster than fancy indexing here; a -1 (boundary face, isolated vertex) reads the
        # -1 appended to the map
        face_map = np.append(fmap, -1)
        self.next = hmap.take(self.next.take(kept_h))
        self.prev = hmap.take(self.prev.take(kept_h))
        self.tail = vmap.take(self.tail.take(kept_h))
        self.face = face_map.take(self.face.take(kept_h))
        self.vertex_halfedge = np.append(hmap, -1).take(self.vertex_halfedge.take(kept_v))
        self.face_halfedge = hmap.take(self.face_halfedge.take(kept_f))
        self.positions = self.positions.take(kept_v, axis=0)
        self.vertex_deleted = np.zeros(kept_v.size, dtype=bool)
        self.edge_deleted = np.zeros(kept_e.size, dtype=bool)
        self.face_deleted = np.zeros(kept_f.size, dtype=bool)
        self._degrees = self._boundary = None
        return CompactMaps(vmap, emap, fmap)


# ============================================================== independent sets
def independent_collapses(edge_vertices: np.ndarray, priority: np.ndarray, n_vertices: int) -> np.ndarray:
    """Indices of a set of edges to collapse at once: no two have endpoints in a common face.

    An edge is taken when its ``priority`` is the smallest (ties: the smaller
    index) among all edges with an endpoint in the closed one-ring of either
    of its endpoints -- the edges whose collapse would touch one of its
    faces. So every taken edge is a local minimum, the best edge of the set is
    always taken, and two taken edges are at least two edges apart.

    Parameters
    ----------
    edge_vertices : (E, 2) int
        The endpoints of every edge of the mesh (all of them: the one-rings are read from here).
    priority : (E,) float
        Smaller is better; ``inf`` marks edges that must not be taken (they
        do not block others).
    n_vertices : int

    Returns
    -------
    (k,) int64 array of edge indices, in increasing order.

    Examples
    --------
    On a path 0 - 1 - 2 - 3 - 4 the cheapest edge (1, 2) blocks every edge touching 0 .. 3; on a longer
    path two local minima five edges apart are both taken.

    >>> edges = np.array([[0, 1], [1, 2], [2, 3], [3, 4]])
    >>> independent_collapses(edges, np.array([5.0, 1.0, 2.0, 3.0]), 5).tolist()
    [1]
    >>> independent_collapses(np.array([[0, 1], [1, 2], [2, 3], [3, 4], [4, 5], [5, 6]]),
    ...                       np.array([1.0, 9, 9, 9, 9, 2]), 7).tolist()
    [0, 5]
    """
    return independent_collapses_by_rank(edge_vertices, priority_ranks(priority), n_vertices)


def priority_ranks(priority: np.ndarray) -> np.ndarray:
    """(E,) int64: the position of each edge in increasing ``priority`` (ties by index); :data:`EXCLUDED` for ``inf``."""
    priority = np.asarray(priority, dtype=np.float64)
    n_e = priority.size
    candidates = np.flatnonzero(np.isfinite(priority))
    rank = np.full(n_e, EXCLUDED, dtype=np.int64)
    order = candidates[np.argsort(priority[candidates], kind="stable")]
    rank[order] = np.arange(order.size)
    return rank


#: The key of an edge that :func:`independent_collapses_by_rank` must not take.
EXCLUDED = np.iinfo(np.int64).max


def independent_collapses_by_rank(edge_vertices: np.ndarray, rank: np.ndarray, n_vertices: int,
                                  candidates: np.ndarray | None = None,
                                  blockers: np.ndarray | None = None) -> np.ndarray:
    """:func:`independent_collapses` from distinct int64 keys (smaller is better; :data:`EXCLUDED` excludes).

    Lets a caller order once and exclude edges (set their key to
    :data:`EXCLUDED`) between passes. Keys must be distinct, e.g. the ranks of
    :func:`priority_ranks`. ``candidates``: the sorted indices of the edges
    whose key is not :data:`EXCLUDED`, if the caller keeps that list (it
    shrinks from pass to pass; all the edges still block through the one-rings).
    ``blockers`` (n_vertices,): the least key, at each vertex, of edges that
    are not candidates but still block the candidates around them (they are
    never taken). ``edge_vertices`` may also be a pair ``(a, b)`` of (E,) arrays.
    An end of -1 (a deleted edge of an uncompacted mesh) reads and writes the
    last vertex slot: give ``n_vertices`` one more than the vertices then.
    """
    a, b = (edge_vertices[:, 0], edge_vertices[:, 1]) if isinstance(edge_vertices, np.ndarray) else edge_vertices
    if candidates is None:
        candidates = np.flatnonzero(rank < EXCLUDED)
    if not candidates.size:
        return candidates
    ca, cb, r = a.take(candidates), b.take(candidates), rank.take(candidates)
    best1 = np.full(n_vertices, EXCLUDED, dtype=np.int64) if blockers is None else blockers.copy()
    np.minimum.at(best1, ca, r)
    np.minimum.at(best1, cb, r)
    best2 = best1.copy()                                       # ... at a vertex of its closed one-ring
    np.minimum.at(best2, a, best1.take(b))
    np.minimum.at(best2, b, best1.take(a))
    return candidates[(r == best2.take(ca)) & (r == best2.take(cb))]


def independent_edges(edge_faces: np.ndarray, priority: np.ndarray, n_faces: int) -> np.ndarray:
    """Indices of a set of edges no two of which share a face, each the best of the edges of its faces.

    For rounds of flips and splits. ``edge_faces`` (E, 2) holds the faces on
    either side (-1 for none); ``priority`` (E,), smaller is better, ``inf``
    for edges not to take.
    """
    priority = np.asarray(priority, dtype=np.float64)
    n_e = priority.size
    candidates = np.flatnonzero(np.isfinite(priority))
    if not candidates.size:
        return candidates
    rank = np.full(n_e, n_e, dtype=np.int64)
    order = candidates[np.argsort(priority[candidates], kind="stable")]
    rank[order] = np.arange(order.size)
    best = np.full(n_faces + 1, n_e, dtype=np.int64)          # slot n_faces stands for "no face"
    f0 = np.where(edge_faces[:, 0] >= 0, edge_faces[:, 0], n_faces)
    f1 = np.where(edge_faces[:, 1] >= 0, edge_faces[:, 1], n_faces)
    np.minimum.at(best, f0[candidates], rank[candidates])
    np.minimum.at(best, f1[candidates], rank[candidates])
    best[n_faces] = -1                                         # never blocks
    r = rank[candidates]
    ok = ((best[f0[candidates]] == r) | (f0[candidates] == n_faces)) & \
         ((best[f1[candidates]] == r) | (f1[candidates] == n_faces))
    return np.sort(candidates[ok])


def independent_flips(mesh: WorkingMesh, priority: np.ndarray) -> np.ndarray:
    """Edges of ``mesh`` to flip at once: no two share a face or would create the same edge.

    :func:`independent_edges` on the faces of each edge, then, of flips that
    would join the same two corners, only the best. ``priority`` (E,), smaller
    is better, ``inf`` for edges not to flip (give ``inf`` where
    :meth:`WorkingMesh.flip_ok` is False).
    """
    priority = np.asarray(priority, dtype=np.float64)
    edge_faces = np.stack([mesh.face[0::2], mesh.face[1::2]], axis=1)
    chosen = independent_edges(edge_faces, priority, mesh.n_faces)
    if chosen.size < 2:
        return chosen
    h = 2 * chosen
    c = mesh.tail[mesh.next[mesh.next[h]]]
    d = mesh.tail[mesh.next[mesh.next[h ^ 1]]]
    keys = np.minimum(c, d) * mesh.n_vertices + np.maximum(c, d)
    order = np.lexsort((priority[chosen], keys))
    first = np.ones(order.size, dtype=bool)
    first[1:] = keys[order][1:] != keys[order][:-1]
    return np.sort(chosen[order[first]])


# ============================================================== checks shared by the algorithms
def collapse_normals_ok(W: WorkingMesh, h, points, cos_limit: float, rings=None) -> np.ndarray:
    """(k,) bool: merging ``tail(h)`` into ``tip(h)`` at ``points`` (k, 3) turns no remaining face too far.

    Every face around either end ``(m, p, q)`` (``m`` the moving end; read off
    an outgoing halfedge ``g``: ``p = tip(g)``, ``q = tail(prev(g))``) except the
    one or two at the edge keeps ``n_old . n_new > cos_limit |n_old| |n_new|``
    and does not become degenerate. ``rings``: the outgoing halfedges (k, d)
    of the tails and of the tips (:meth:`WorkingMesh.outgoing`), if the caller has them.
    """
    tail = W.tail
    v0, v1 = tail[h], tail[h ^ 1]
    if rings is None:
        rings = W.outgoing(v0), W.outgoing(v1)
    out = np.concatenate(rings, axis=1).ravel()
    flat = np.flatnonzero(out >= 0)
    g = out.take(flat)
    row = flat // (rings[0].shape[1] + rings[1].shape[1])
    m, p, q = tail.take(g), tail.take(g ^ 1), tail.take(W.prev.take(g))
    other = np.where(m == v0.take(row), v1.take(row), v0.take(row))
    keep = np.flatnonzero((W.face.take(g) >= 0) & (p != other) & (q != other))   # the faces at the edge disappear
    row, m, p, q = row.take(keep), m.take(keep), p.take(keep), q.take(keep)
    X = W.positions
    xp, xq, xm = X.take(p, axis=0), X.take(q, axis=0), X.take(m, axis=0)
    n_old = cross(xp - xm, xq - xm)
    x_new = np.asarray(points, dtype=np.float64).take(row, axis=0)
    e1, e2 = xp - x_new, xq - x_new
    n_new = cross(e1, e2)
    norm_old = np.sqrt(dot(n_old, n_old))
    norm_new = np.sqrt(dot(n_new, n_new))
    d = xq - xp
    lengths = dot(e1, e1) + dot(e2, e2) + dot(d, d)
    good = (dot(n_old, n_new) > cos_limit * norm_old * norm_new) & (2 * norm_new > 1e-10 * lengths)
    ok = np.ones(h.size, dtype=bool)
    ok[row[~good]] = False
    return ok


def constrained_collapses(ca, cb, ka, kb, along):
    """Where a collapse of edges ``(a, b)`` may go, given constrained vertices and edges.

    ``ca, cb``: the ends are constrained (on a boundary or feature line);
    ``ka, kb``: they are corners (fixed); ``along``: the edge itself is
    constrained. A constrained vertex joined to a free one stays where it is
    (the free one moves to it); two constrained vertices merge only along a
    constrained edge, onto a corner if one is; two corners never merge.

    Returns (keep_a, keep_b, invalid) bool arrays: the merged vertex is at
    ``a`` / at ``b``; the collapse is not allowed.
    """
    along = ca & cb & along
    keep_a = (ca & ~cb) | (along & ka)
    keep_b = (cb & ~ca) | (along & kb & ~ka)
    invalid = (ca & cb & ~along) | (ka & kb) | (ka & ~keep_a) | (kb & ~keep_b)
    return keep_a, keep_b, invalid


def independent_by_vertices(items: np.ndarray, priority: np.ndarray, n_vertices: int) -> np.ndarray:
    """Indices of items (k, m) of vertex ids (-1 for none) no two of which share a vertex, each the best at its vertices.

    For rounds of flips that change the valences of their four vertices:
    an item is taken when its ``priority`` (smaller is better, ``inf``: never)
    is the best of every item touching one of its vertices.
    """
    priority = np.asarray(priority, dtype=np.float64)
    rank = priority_ranks(priority)
    items = np.asarray(items, dtype=np.int64)
    best = np.full(n_vertices + 1, EXCLUDED, dtype=np.int64)      # slot n_vertices: "no vertex"
    slots = np.where(items >= 0, items, n_vertices)
    candidates = np.flatnonzero(rank < EXCLUDED)
    for j in range(items.shape[1]):
        np.minimum.at(best, slots[candidates, j], rank[candidates])
    best[n_vertices] = EXCLUDED
    ok = np.ones(candidates.size, dtype=bool)
    for j in range(items.shape[1]):
        s = slots[candidates, j]
        ok &= (best[s] == rank[candidates]) | (s == n_vertices)
    return np.sort(candidates[ok])
