"""The half-edge surface mesh.

Conventions (also in docs/conventions.md)
-----------------------------------------
* Elements are plain integers. Vertex ``i`` is ``vertices[i]``, face ``j`` is
  ``faces[j]``, exactly as the caller gave them.
* Every edge ``e`` has the two halfedges ``2e`` and ``2e + 1``:
  ``twin(h) = h ^ 1`` and ``edge(h) = h // 2``.
* A halfedge goes from its ``tail`` vertex to its ``tip`` vertex and has the
  face on its left, seen from outside (faces are counter-clockwise around the
  outward normal). A boundary halfedge has face ``-1``; boundary halfedges
  are linked by ``next`` into closed boundary loops.
* Every circulator turns **counter-clockwise around the outward normal**.
  Around a vertex the step is ``h = twin(prev(h))``. For a boundary vertex
  the fan is walked contiguously from one boundary edge to the other: it
  starts at the interior halfedge along a boundary edge, ends with the
  outgoing boundary halfedge, so the first and last adjacent vertices are the
  two boundary neighbours. Around a face the step is ``h = next(h)``, starting
  at the halfedge from the face's first to its second vertex, so
  ``face_vertices(f)`` is the face as given.

Topology editing
----------------
Connectivity lives in a handful of int64 arrays (``next``, ``prev``,
``tail``, ``face`` per halfedge; one halfedge per vertex and face). The
build makes ``next``, ``tail`` and the vertex and face halfedges;
``prev`` and ``face`` are derived on first use (``_prev``, ``_face``).
Every derived array is cached under the connectivity ``_version``; an
editing operation (:meth:`SurfaceMesh.flip_edge`, ``split_edge``,
``split_face``, ``collapse_edge``, inherited from
:class:`halfedge.editing.MeshEditing`)
changes the arrays in place and bumps ``_version``, and the caches then
rebuild themselves (see ``_cached``).

The arrays are views of buffers with spare capacity, so new elements cost
amortized O(1). Before the first edit (and after any array was handed out by
a property such as ``halfedge_next`` or ``positions``) the buffers are copied,
so an array a caller holds never changes under them.

A collapse *deletes* elements; they keep their ids (and rows in every
per-element array) until :meth:`SurfaceMesh.garbage_collection` compacts the
mesh and returns the old-to-new index maps. While deletions are pending:

* ``n_vertices``, ``n_edges``, ``n_faces``, ``n_halfedges`` count the whole
  index space, deleted elements included (as OpenMesh does), so that every
  per-element array keeps one row per id; ``euler_characteristic()`` counts
  live elements only; ``deleted_vertices()`` etc. give the marks;
* navigation, circulators, ``validate()``, ``boundary_loops()`` and the editing
  operations work on live elements (the entries of a deleted halfedge are -1);
* bulk arrays (``fv_indices()``, ``vv_indices()``, ...) raise a
  :class:`MeshError` asking for ``garbage_collection()`` (as openmesh-python's
  do), so no computation silently mixes in deleted elements.
"""

from __future__ import annotations

from collections import namedtuple
import weakref
from typing import Iterator

import numpy as np

from ._build import (
    INDEX,
    Connectivity,
    FaceList,
    as_face_list,
    as_vertices,
    build_connectivity,
    fan_walk,
    fans_per_vertex,
    halfedge_faces,
    prev_halfedges,
    readonly,
)
from .attributes import AttributeStore
from .editing import MeshEditing
from .errors import IndexOutOfRangeError, InvalidMeshError, MeshError, NotATriangleMeshError

__all__ = ["SurfaceMesh"]

# Memoryviews of the connectivity arrays, for the navigation methods and the circulators:
# indexing one with an int gives a Python int (indexing the numpy array gives a slower numpy
# scalar), and making one copies nothing, where a list would convert every element first
# (docs/design/core.md). ``ccw[h]`` is ``twin(prev(h))``: the next outgoing halfedge
# counter-clockwise around tail(h).
_Views = namedtuple("_Views", "next prev tail tip face ccw vertex_halfedge face_halfedge")


class SurfaceMesh(MeshEditing):
    """A manifold surface mesh (triangles or polygons, with or without boundary).

    Parameters
    ----------
    vertices : (V, 3) array_like of float
        Vertex positions. Copied; the mesh's copy is read-only.
    faces : (F, k) array_like of int, or sequence of index sequences
        Vertex indices of each face, counter-clockwise around the outward
        normal. Faces may have any size k >= 3 and sizes may be mixed.
        Unreferenced (isolated) vertices are allowed.
    padding : int, optional
        If given, this value marks unused trailing slots of a row (as in
        ``fv_indices()`` of a mixed polygon mesh, or OpenMesh's arrays, which
        pad with -1). Without it every entry must be a vertex index.

    Raises
    ------
    MeshError
        Wrong shapes or dtypes.
    NonFiniteCoordinatesError
        A vertex coordinate is NaN or infinite.
    IndexOutOfRangeError
        A face index is negative or ``>= V``.
    DegenerateFaceError
        A face has fewer than 3 vertices or repeats one.
    NonManifoldEdgeError
        An edge is used by more than two faces.
    InconsistentOrientationError
        Two faces use the same directed edge.
    NonManifoldVertexError
        The faces around a vertex form more than one fan.

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import SurfaceMesh
    >>> mesh = SurfaceMesh(np.eye(3), [[0, 1, 2]])
    >>> mesh.n_vertices, mesh.n_edges, mesh.n_faces, mesh.n_boundary_loops
    (3, 3, 1, 1)
    >>> list(mesh.adjacent_vertices(0))   # boundary neighbours first and last
    [1, 2]
    """

    def __init__(self, vertices, faces, *, padding: int | None = None):
        positions = as_vertices(vertices)
        face_list = as_face_list(faces, positions.shape[0], padding)
        conn = build_connectivity(face_list, positions.shape[0])
        self._setup(positions, face_list, conn)

    def _setup(self, positions, face_list: FaceList, conn: Connectivity) -> None:
        """Hold the arrays (``conn.prev``, ``conn.face`` None: derived on first use)."""
        positions.flags.writeable = False
        self._positions = positions
        self._built_faces = face_list
        self._next = conn.next
        self._tail = conn.tail
        self._prev_array = conn.prev
        self._face_array = conn.face
        self._vertex_halfedge = conn.vertex_halfedge
        self._face_halfedge = conn.face_halfedge
        self._built_corner_halfedge = conn.corner_halfedge
        # Editing state (see halfedge/editing.py): private buffers with spare capacity, created at the
        # first edit; deletion marks; whether the current arrays may be referenced outside this mesh.
        self._buffers = None
        self._vdel = self._edel = self._fdel = None
        self._n_deleted = (0, 0, 0)
        self._conn_shared = True
        self._positions_shared = True
        self._edited = False
        self._version = 0
        self._cache: dict = {}
        self._cache_version = 0
        self._view_cache = None
        self._view_version = 0
        # The stores read the counts through a weak reference: a closure over self would make a
        # reference cycle, so a large mesh would wait for the cyclic garbage collector to be freed.
        mesh = weakref.ref(self)
        self.vertex_data = AttributeStore("vertex", _count_of(mesh, "n_vertices"))
        self.face_data = AttributeStore("face", _count_of(mesh, "n_faces"))
        self.edge_data = AttributeStore("edge", _count_of(mesh, "n_edges"))
        self.halfedge_data = AttributeStore("halfedge", _count_of(mesh, "n_halfedges"))

    def _cached(self, name: str, compute):
        """Return the derived value ``name``, recomputing it if connectivity changed."""
        if self._cache_version != self._version:
            self._cache.clear()
            self._cache_version = self._version
        try:
            return self._cache[name]
        except KeyError:
            value = self._cache[name] = compute()
            return value

    def cached(self, key, compute):
        """Return ``compute()``, computed once per mesh and connectivity version.

        For quantities derived from this mesh (areas, cotangents, operator
        matrices): positions are read-only and connectivity edits bump a
        version that clears the cache, so a cached value is never stale.
        ``key`` must be hashable and should name the quantity and its
        parameters, e.g. ``("cotan_laplacian", "vectorized")``. Callers must
        treat the returned object as read-only.
        """
        return self._cached(("user", key), compute)

    def with_positions(self, vertices) -> "SurfaceMesh":
        """A new mesh with the same connectivity and new vertex positions.

        Connectivity arrays are shared (they are read-only), so this costs one
        copy of the positions. Attributes are not carried over.

        Parameters
        ----------
        vertices : (V, 3) array_like of float
        """
        self._require_collected("with_positions")
        positions = as_vertices(vertices)
        if positions.shape[0] != self.n_vertices:
            raise MeshError(f"with_positions needs {self.n_vertices} vertices, got {positions.shape[0]}")
        other = object.__new__(SurfaceMesh)
        conn = Connectivity(next=self._next, tail=self._tail, vertex_halfedge=self._vertex_halfedge,
                            face_halfedge=self._face_halfedge, corner_halfedge=self._corner_halfedge,
                            prev=self._prev_array, face=self._face_array)
        SurfaceMesh._setup(other, positions, self._faces, conn)
        self._conn_shared = True  # both meshes now hold the same arrays: an edit copies first
        return other

    # ------------------------------------------------------------------ counts
    @property
    def n_vertices(self) -> int:
        """Number of vertices V (isolated ones included; deleted ones too until garbage collection)."""
        return int(self._positions.shape[0])

    @property
    def n_faces(self) -> int:
        """Number of faces F (deleted ones included until garbage collection)."""
        return int(self._face_halfedge.size)

    @property
    def n_halfedges(self) -> int:
        """Number of halfedges H = 2E (boundary halfedges included; deleted ones until garbage collection)."""
        return int(self._next.size)

    @property
    def n_edges(self) -> int:
        """Number of edges E (deleted ones included until garbage collection)."""
        return self.n_halfedges // 2

    @property
    def n_boundary_loops(self) -> int:
        """Number of boundary loops (0 for a closed mesh)."""
        return len(self.boundary_loops())

    @property
    def positions(self) -> np.ndarray:
        """(V, 3) float64 read-only array of vertex positions.

        Editing operations never change an array already handed out: a split
        or collapse works on a fresh copy, so take the property again after one.
        """
        self._positions_shared = True
        return readonly(self._positions)

    def __repr__(self) -> str:
        kind = "triangle" if self.is_triangle_mesh() else "polygon"
        deleted = ""
        if self.has_garbage():
            dv, de, df = self._n_deleted
            deleted = f", deleted {dv} vertices, {de} edges, {df} faces (garbage_collection() pending)"
        return (f"<SurfaceMesh ({kind}): {self.n_vertices} vertices, {self.n_edges} edges, "
                f"{self.n_faces} faces, {self.n_boundary_loops} boundary loops{deleted}>")

    # -------------------------------------------------- connectivity arrays
    @property
    def halfedge_next(self) -> np.ndarray:
        """(H,) int64: the next halfedge around the same face (or boundary loop)."""
        return self._export(self._next)

    @property
    def halfedge_prev(self) -> np.ndarray:
        """(H,) int64: the previous halfedge around the same face (or boundary loop)."""
        return self._export(self._prev)

    @property
    def halfedge_twin(self) -> np.ndarray:
        """(H,) int64: the opposite halfedge of the same edge, ``h ^ 1``."""
        return self._cached("twin", lambda: readonly(np.arange(self.n_halfedges, dtype=INDEX) ^ 1))

    @property
    def halfedge_tail(self) -> np.ndarray:
        """(H,) int64: the vertex each halfedge leaves."""
        return self._export(self._tail)

    @property
    def halfedge_tip(self) -> np.ndarray:
        """(H,) int64: the vertex each halfedge points to, ``tail(twin(h))``."""
        # tails of the twins: the pairs (2e, 2e + 1) swapped, a strided copy rather than a gather
        return self._cached("tip", lambda: readonly(self._tail.reshape(-1, 2)[:, ::-1].ravel()))

    @property
    def halfedge_face(self) -> np.ndarray:
        """(H,) int64: the face to the left of each halfedge, -1 for boundary halfedges."""
        return self._export(self._face)

    @property
    def halfedge_edge(self) -> np.ndarray:
        """(H,) int64: the edge of each halfedge, ``h // 2``."""
        return self._cached("edge", lambda: readonly(np.arange(self.n_halfedges, dtype=INDEX) // 2))

    @property
    def vertex_halfedge(self) -> np.ndarray:
        """(V,) int64: the outgoing halfedge circulation starts from (-1 if isolated).

        For a boundary vertex it is the interior halfedge along a boundary edge
        (its twin is a boundary halfedge).
        """
        return self._export(self._vertex_halfedge)

    @property
    def face_halfedge(self) -> np.ndarray:
        """(F,) int64: the halfedge from each face's first vertex to its second."""
        return self._export(self._face_halfedge)

    @property
    def edge_halfedge(self) -> np.ndarray:
        """(E,) int64: the first halfedge ``2e`` of each edge."""
        return self._cached("edge_halfedge", lambda: readonly(np.arange(0, self.n_halfedges, 2, dtype=INDEX)))

    # The build makes next, tail, vertex_halfedge, face_halfedge and the corner halfedges; prev
    # and face are derived from them on first use (editing and garbage collection set them).
    @property
    def _prev(self) -> np.ndarray:
        """(H,) ``prev``, derived from ``next`` on first use."""
        if self._prev_array is None:
            faces = self._built_faces
            closed_triangles = (not self._edited and faces.uniform == 3
                                and self.n_halfedges == faces.corners.size)
            self._prev_array = prev_halfedges(self._next, closed_triangles)
        return self._prev_array

    @_prev.setter
    def _prev(self, array: np.ndarray) -> None:
        self._prev_array = array

    @property
    def _face(self) -> np.ndarray:
        """(H,) ``face``, derived from the corner halfedges on first use."""
        if self._face_array is None:
            self._face_array = halfedge_faces(self._corner_halfedge, self._faces, self.n_halfedges)
        return self._face_array

    @_face.setter
    def _face(self, array: np.ndarray) -> None:
        self._face_array = array

    def _export(self, array: np.ndarray) -> np.ndarray:
        """A read-only view of a connectivity array; the next edit copies the buffers first."""
        self._conn_shared = True
        return readonly(array)

    @property
    def _faces(self) -> FaceList:
        """The faces as a flat corner list (as built, or derived from the halfedges after edits)."""
        if not self._edited:
            return self._built_faces
        self._require_collected("the face list")
        return self._cached("face_list", lambda: _triangle_face_list(self._tail[self._corner_halfedge]))

    @property
    def _corner_halfedge(self) -> np.ndarray:
        """(C,) halfedge leaving each corner, in face-list order."""
        if not self._edited:
            return self._built_corner_halfedge
        self._require_collected("the face list")

        def compute():
            h0 = self._face_halfedge
            h1 = self._next[h0]
            return np.stack([h0, h1, self._next[h1]], axis=1).reshape(-1)
        return self._cached("corner_halfedge", compute)

    def _views(self) -> _Views:
        """Memoryviews of the connectivity for the navigation methods and circulators (remade after edits)."""
        views = self._view_cache
        if views is None or self._view_version != self._version:
            views = self._view_cache = _Views(
                next=memoryview(self._next), prev=memoryview(self._prev), tail=memoryview(self._tail),
                tip=memoryview(self.halfedge_tip), face=memoryview(self._face),
                ccw=memoryview(self._prev ^ 1),
                vertex_halfedge=memoryview(self._vertex_halfedge), face_halfedge=memoryview(self._face_halfedge))
            self._view_version = self._version
        return views

    # ------------------------------------------------------------ navigation
    def _check(self, kind: str, index, count: int) -> int:
        i = int(index)
        if not 0 <= i < count or i != index:
            raise IndexOutOfRangeError(f"{kind} {index!r} out of range: the mesh has {count} {kind}s")
        return i

    def next(self, h: int) -> int:
        """The next halfedge around the face (or boundary loop) of ``h``."""
        return self._views().next[self._check("halfedge", h, self.n_halfedges)]

    def prev(self, h: int) -> int:
        """The previous halfedge around the face (or boundary loop) of ``h``."""
        return self._views().prev[self._check("halfedge", h, self.n_halfedges)]

    def twin(self, h: int) -> int:
        """The opposite halfedge of the same edge: ``h ^ 1``."""
        return self._check("halfedge", h, self.n_halfedges) ^ 1

    def tail(self, h: int) -> int:
        """The vertex that halfedge ``h`` leaves."""
        return self._views().tail[self._check("halfedge", h, self.n_halfedges)]

    def tip(self, h: int) -> int:
        """The vertex that halfedge ``h`` points to (``tail(twin(h))``)."""
        return self._views().tip[self._check("halfedge", h, self.n_halfedges)]

    def face(self, h: int) -> int:
        """The face to the left of ``h``, or -1 if ``h`` is a boundary halfedge."""
        return self._views().face[self._check("halfedge", h, self.n_halfedges)]

    def edge(self, h: int) -> int:
        """The edge of halfedge ``h``: ``h // 2``."""
        return self._check("halfedge", h, self.n_halfedges) // 2

    def is_boundary_halfedge(self, h: int) -> bool:
        """True if ``h`` has no face (it runs along a boundary loop)."""
        return self.face(h) == -1

    def halfedge_of_vertex(self, v: int) -> int:
        """The outgoing halfedge that circulation around ``v`` starts from (-1 if isolated)."""
        return self._views().vertex_halfedge[self._check("vertex", v, self.n_vertices)]

    def halfedge_of_face(self, f: int) -> int:
        """The halfedge from the first to the second vertex of face ``f``."""
        return self._views().face_halfedge[self._check("face", f, self.n_faces)]

    def halfedge_of_edge(self, e: int) -> int:
        """The first halfedge ``2e`` of edge ``e``."""
        return 2 * self._check("edge", e, self.n_edges)

    def edge_vertices(self, e: int) -> tuple[int, int]:
        """The two vertices ``(tail, tip)`` of the halfedge ``2e`` of edge ``e``."""
        h = self.halfedge_of_edge(e)
        tail = self._views().tail
        return tail[h], tail[h ^ 1]

    def is_boundary_vertex(self, v: int) -> bool:
        """True if ``v`` lies on a boundary loop (False for isolated vertices)."""
        h = self.halfedge_of_vertex(v)
        return h >= 0 and self._views().face[h ^ 1] == -1

    def is_boundary_edge(self, e: int) -> bool:
        """True if edge ``e`` has a face on one side only."""
        h = self.halfedge_of_edge(e)
        face = self._views().face
        return face[h] == -1 or face[h ^ 1] == -1

    def degree(self, v: int) -> int:
        """Number of edges at vertex ``v`` (0 if isolated)."""
        if self.has_garbage():
            return sum(1 for _ in self.outgoing_halfedges(v))
        return int(self.vertex_degrees()[self._check("vertex", v, self.n_vertices)])

    # ------------------------------------------------------------ circulators
    def outgoing_halfedges(self, v: int) -> Iterator[int]:
        """Halfedges leaving ``v``, counter-clockwise around the outward normal.

        Starts at ``halfedge_of_vertex(v)``; for a boundary vertex that is the
        interior halfedge along one boundary edge, and the outgoing boundary
        halfedge comes last. Each step is ``h = twin(prev(h))``.

        >>> mesh = SurfaceMesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0]], [[0, 1, 2], [0, 2, 3]])
        >>> [mesh.tip(h) for h in mesh.outgoing_halfedges(0)]
        [1, 2, 3]
        """
        views = self._views()
        ccw = views.ccw
        start = h = _start(views.vertex_halfedge, v, "vertex")
        if h < 0:
            return
        while True:
            yield h
            h = ccw[h]  # twin(prev(h))
            if h == start:
                return

    def incoming_halfedges(self, v: int) -> Iterator[int]:
        """Halfedges pointing to ``v``: the twins of :meth:`outgoing_halfedges`, same order."""
        for h in self.outgoing_halfedges(v):
            yield h ^ 1

    def adjacent_vertices(self, v: int) -> Iterator[int]:
        """Neighbours of ``v``, counter-clockwise around the outward normal.

        For a boundary vertex the first and last are its two boundary neighbours.
        """
        views = self._views()
        tip, ccw = views.tip, views.ccw
        start = h = _start(views.vertex_halfedge, v, "vertex")
        if h < 0:
            return
        while True:
            yield tip[h]
            h = ccw[h]  # twin(prev(h))
            if h == start:
                return

    def adjacent_edges(self, v: int) -> Iterator[int]:
        """Edges at ``v``, counter-clockwise around the outward normal (edge of each outgoing halfedge)."""
        for h in self.outgoing_halfedges(v):
            yield h >> 1

    def adjacent_faces(self, v: int) -> Iterator[int]:
        """Faces around ``v`` (real faces only), counter-clockwise around the outward normal.

        For a boundary vertex the fan runs from one boundary edge to the other.
        """
        views = self._views()
        face, ccw = views.face, views.ccw
        start = h = _start(views.vertex_halfedge, v, "vertex")
        if h < 0:
            return
        while True:
            f = face[h]
            if f >= 0:
                yield f
            h = ccw[h]  # twin(prev(h))
            if h == start:
                return

    def face_halfedges(self, f: int) -> Iterator[int]:
        """Halfedges of face ``f`` in its vertex order (counter-clockwise around the outward normal).

        Starts at the halfedge from ``faces[f][0]`` to ``faces[f][1]``; each step is ``h = next(h)``.
        """
        views = self._views()
        nxt = views.next
        start = h = _start(views.face_halfedge, f, "face")
        if h < 0:
            raise MeshError(f"face {f} is deleted (garbage_collection() pending)")
        while True:
            yield h
            h = nxt[h]
            if h == start:
                return

    def face_vertices(self, f: int) -> Iterator[int]:
        """Vertices of face ``f`` in the order given (counter-clockwise around the outward normal)."""
        tail = self._views().tail
        for h in self.face_halfedges(f):
            yield tail[h]

    def face_edges(self, f: int) -> Iterator[int]:
        """Edges of face ``f``: edge ``i`` joins face vertex ``i`` to vertex ``i + 1`` (counter-clockwise)."""
        for h in self.face_halfedges(f):
            yield h >> 1

    def face_faces(self, f: int) -> Iterator[int]:
        """Faces across each edge of ``f``, counter-clockwise, skipping boundary edges."""
        face = self._views().face
        for h in self.face_halfedges(f):
            g = face[h ^ 1]
            if g >= 0:
                yield g

    def boundary_loops(self) -> list[list[int]]:
        """Boundary loops, each a list of boundary halfedges in ``next`` order.

        A loop starts at its smallest halfedge; loops are sorted by it. Along a
        loop the mesh lies to the right of each halfedge (the loop turns
        clockwise around a hole, seen from outside).
        """
        def compute():
            nxt = self._views().next
            loops = []
            seen = np.zeros(self.n_halfedges, dtype=bool)
            for b in np.flatnonzero(self._boundary_halfedges()).tolist():
                if seen[b]:
                    continue
                loop = []
                h = b
                while True:
                    loop.append(h)
                    seen[h] = True
                    h = nxt[h]
                    if h == b:
                        break
                loops.append(loop)
            return loops
        return [list(loop) for loop in self._cached("boundary_loops", compute)]

    def _boundary_halfedges(self) -> np.ndarray:
        """(H,) bool: live halfedges without a face."""
        if self._built_closed():
            return np.zeros(self.n_halfedges, dtype=bool)
        boundary = self._face == -1
        if self.has_garbage():
            boundary &= ~np.repeat(self._edel, 2)
        return boundary

    def _built_closed(self) -> bool:
        """True when the mesh is unedited and every halfedge leaves a corner: no boundary, known without ``face``."""
        return not self._edited and self.n_halfedges == self._built_faces.corners.size

    def boundary_loop_vertices(self) -> list[list[int]]:
        """Boundary loops as lists of vertices (the tails of :meth:`boundary_loops`)."""
        loops = self.boundary_loops()
        if not loops:                       # closed: no need for the circulators' views (ms on large meshes)
            return []
        tail = self._views().tail
        return [[tail[h] for h in loop] for loop in loops]

    # ------------------------------------------------------------ bulk arrays
    def _require_collected(self, what: str) -> None:
        """Raise if deletions are pending (bulk arrays would mix in deleted elements)."""
        if self.has_garbage():
            dv, de, df = self._n_deleted
            raise MeshError(f"{what} needs a mesh without deleted elements: {dv} vertices, {de} edges and "
                            f"{df} faces are deleted; call mesh.garbage_collection() first")

    def face_sizes(self) -> np.ndarray:
        """(F,) int64: number of vertices of each face."""
        return readonly(self._faces.size)

    def _padded(self, flat: np.ndarray) -> np.ndarray:
        """Scatter a per-corner array into an (F, kmax) int64 array padded with -1."""
        faces = self._faces
        if faces.uniform:
            return flat.reshape(-1, faces.uniform).astype(INDEX)
        width = int(faces.size.max()) if faces.n_faces else 0
        out = np.full((faces.n_faces, width), -1, dtype=INDEX)
        rows = np.repeat(np.arange(faces.n_faces), faces.size)
        out[rows, np.arange(flat.size) - np.repeat(faces.start, faces.size)] = flat
        return out

    def fv_indices(self) -> np.ndarray:
        """(F, kmax) int64: vertices of each face in the given order, padded with -1."""
        self._require_collected("fv_indices()")
        return self._cached("fv", lambda: readonly(self._padded(self._faces.corners)))

    def fh_indices(self) -> np.ndarray:
        """(F, kmax) int64: halfedge ``i`` of a face goes from its vertex ``i`` to ``i + 1``; padded with -1."""
        self._require_collected("fh_indices()")
        return self._cached("fh", lambda: readonly(self._padded(self._corner_halfedge)))

    def fe_indices(self) -> np.ndarray:
        """(F, kmax) int64: edge ``i`` of a face joins its vertex ``i`` to ``i + 1``; padded with -1."""
        def compute():
            fh = self.fh_indices()
            return readonly(np.where(fh >= 0, fh // 2, -1))
        return self._cached("fe", compute)

    def ev_indices(self) -> np.ndarray:
        """(E, 2) int64: tail and tip of the halfedge ``2e`` of each edge."""
        self._require_collected("ev_indices()")
        return self._cached("ev", lambda: readonly(self._tail.reshape(-1, 2).copy()))

    def ef_indices(self) -> np.ndarray:
        """(E, 2) int64: faces of halfedges ``2e`` and ``2e + 1`` (-1 on a boundary side)."""
        self._require_collected("ef_indices()")
        return self._cached("ef", lambda: readonly(self._face.reshape(-1, 2).copy()))

    def vertex_degrees(self) -> np.ndarray:
        """(V,) int64: number of edges at each vertex."""
        self._require_collected("vertex_degrees()")
        return self._cached("degrees", lambda: readonly(np.bincount(self._tail, minlength=self.n_vertices)))

    def boundary_vertex_mask(self) -> np.ndarray:
        """(V,) bool: True for vertices on a boundary loop."""
        self._require_collected("boundary_vertex_mask()")

        def compute():
            mask = np.zeros(self.n_vertices, dtype=bool)
            if not self._built_closed():
                mask[self._tail[self._face == -1]] = True
            return readonly(mask)
        return self._cached("boundary_vertices", compute)

    def boundary_edge_mask(self) -> np.ndarray:
        """(E,) bool: True for edges with a face on one side only."""
        self._require_collected("boundary_edge_mask()")
        return self._cached("boundary_edges", lambda: readonly((self._face.reshape(-1, 2) == -1).any(axis=1)))

    def boundary_halfedge_mask(self) -> np.ndarray:
        """(H,) bool: True for boundary halfedges (face -1)."""
        self._require_collected("boundary_halfedge_mask()")
        return self._cached("boundary_halfedges", lambda: readonly(self._boundary_halfedges()))

    def vh_indices(self) -> np.ndarray:
        """(V, dmax) int64: outgoing halfedges of each vertex in circulator order, padded with -1."""
        self._require_collected("vh_indices()")

        def compute():
            degrees = self.vertex_degrees()
            width = int(degrees.max()) if degrees.size else 0
            by_degree, steps = fan_walk(self._vertex_halfedge, self._prev, degrees)
            rows = np.full((by_degree.size, width), -1, dtype=INDEX)  # in by_degree order
            for step, h in enumerate(steps):
                rows[: h.size, step] = h
            out = np.full((self.n_vertices, width), -1, dtype=INDEX)
            out[by_degree] = rows
            return readonly(out)
        return self._cached("vh", compute)

    def voh_indices(self) -> np.ndarray:
        """Alias of :meth:`vh_indices` (OpenMesh's name for outgoing halfedges)."""
        return self.vh_indices()

    def vv_indices(self) -> np.ndarray:
        """(V, dmax) int64: neighbours of each vertex in circulator order, padded with -1."""
        def compute():
            vh = self.vh_indices()
            tip = self.halfedge_tip
            return readonly(np.where(vh >= 0, tip[vh], -1))
        return self._cached("vv", compute)

    def ve_indices(self) -> np.ndarray:
        """(V, dmax) int64: edges at each vertex in circulator order, padded with -1."""
        vh = self.vh_indices()
        return np.where(vh >= 0, vh // 2, -1)

    def vf_indices(self) -> np.ndarray:
        """(V, dmax) int64: faces around each vertex in circulator order, padded with -1.

        A boundary vertex's outgoing boundary halfedge is last in circulation,
        so its row is its faces followed by the padding.
        """
        def compute():
            vh = self.vh_indices()
            return readonly(np.where(vh >= 0, self._face[vh], -1))
        return self._cached("vf", compute)

    # -------------------------------------------------------- global queries
    def euler_characteristic(self) -> int:
        """V - E + F of the live elements (isolated vertices count in V, deleted elements do not)."""
        dv, de, df = self._n_deleted
        return (self.n_vertices - dv) - (self.n_edges - de) + (self.n_faces - df)

    def genus(self) -> int:
        """Total genus: the sum over the connected components with faces of their genus g_i.

        Each such component has ``chi_i = 2 - 2 g_i - b_i`` (``b_i`` boundary
        loops); isolated vertices (``chi = 1`` each) are left out.

        Examples
        --------
        >>> from halfedge import shapes
        >>> shapes.torus(12, 8).genus(), shapes.icosphere(1).genus(), shapes.grid(2, 2).genus()
        (1, 0, 0)
        """
        self._require_collected("genus()")
        isolated = self.isolated_vertices().size
        components = self.n_components - isolated
        chi = self.euler_characteristic() - isolated
        return (2 * components - self.n_boundary_loops - chi) // 2

    def is_closed(self) -> bool:
        """True if the mesh has no boundary halfedge."""
        return not bool(self._boundary_halfedges().any())

    def is_triangle_mesh(self) -> bool:
        """True if every face is a triangle."""
        # editing operations accept triangle meshes only and keep them so
        return self._edited or self._built_faces.uniform == 3 or (self.n_faces == 0)

    def require_triangles(self, what: str = "this operation") -> None:
        """Raise :class:`NotATriangleMeshError` naming a polygon face, unless every face is a triangle.

        Parameters
        ----------
        what : str
            What needs the triangles, for the message (e.g. ``"cotan_laplacian"``).

        Examples
        --------
        >>> from halfedge import shapes
        >>> shapes.cube().require_triangles("gradient")
        Traceback (most recent call last):
        ...
        halfedge.errors.NotATriangleMeshError: gradient needs a triangle mesh, but face 0 has 4 vertices (6 of 6 faces are not triangles); triangulate first with mesh.triangulated()
        """
        if self.is_triangle_mesh():
            return
        sizes = self.face_sizes()
        bad = np.flatnonzero(sizes != 3)
        raise NotATriangleMeshError(
            f"{what} needs a triangle mesh, but face {int(bad[0])} has {int(sizes[bad[0]])} vertices "
            f"({bad.size} of {sizes.size} faces are not triangles); triangulate first with mesh.triangulated()")

    def isolated_vertices(self) -> np.ndarray:
        """(n,) int64: live vertices used by no face, in increasing order."""
        isolated = self._vertex_halfedge < 0
        if self.has_garbage():
            isolated &= ~self._vdel
        return np.flatnonzero(isolated)

    def connected_components(self) -> np.ndarray:
        """(V,) int64: component label of each vertex (isolated vertices get their own)."""
        self._require_collected("connected_components()")

        def compute():
            from scipy.sparse import csr_matrix
            from scipy.sparse.csgraph import connected_components
            tail, n = self._tail, self.n_vertices
            n_e = tail.size // 2
            # a node per edge, joined to its two ends (tail[2e], tail[2e + 1]): the rows come grouped,
            # so no sort (sorting the halfedges by tail was most of the time); the weak components
            # of this graph are the mesh's (every edge node hangs on two vertex nodes), read off at the vertices
            indptr = np.full(n_e + n + 1, 2 * n_e, dtype=np.int32)
            indptr[: n_e + 1] = np.arange(0, 2 * n_e + 1, 2, dtype=np.int32)
            graph = csr_matrix((np.ones(tail.size), (tail + n_e).astype(np.int32), indptr), shape=(n_e + n, n_e + n))
            count, labels = connected_components(graph, directed=True, connection="weak")
            if count == 1:
                return readonly(np.zeros(n, dtype=INDEX))
            labels = labels[n_e:]
            # numbered in the order of each component's first vertex
            _, first = np.unique(labels, return_index=True)
            rank = np.empty(count, dtype=INDEX)
            rank[labels[np.sort(first)]] = np.arange(count, dtype=INDEX)
            return readonly(rank[labels])
        return self._cached("components", compute)

    @property
    def n_components(self) -> int:
        """Number of connected components (isolated vertices included)."""
        labels = self.connected_components()
        return int(labels.max()) + 1 if labels.size else 0

    def triangulated(self, return_face_index: bool = False):
        """Fan-triangulate every polygon (vertex 0 of each face to each later edge).

        Parameters
        ----------
        return_face_index : bool
            Also return the (T,) array giving, for each triangle, its face in this mesh.

        Returns
        -------
        SurfaceMesh, or (SurfaceMesh, (T,) int64 array)
            A new mesh with the same vertices; this mesh is not changed.
        """
        self._require_collected("triangulated()")
        faces = self._faces
        fans = faces.size - 2
        parent = np.repeat(np.arange(faces.n_faces, dtype=INDEX), fans)
        offset = np.arange(fans.sum(), dtype=INDEX) - np.repeat(np.cumsum(fans) - fans, fans)
        first = faces.start[parent]
        triangles = np.stack([faces.corners[first], faces.corners[first + offset + 1],
                              faces.corners[first + offset + 2]], axis=1)
        mesh = SurfaceMesh(self._positions, triangles)
        return (mesh, parent) if return_face_index else mesh

    # ------------------------------------------------------------ editing
    # flip_edge, split_edge, split_face, collapse_edge, is_flip_ok, is_collapse_ok and
    # garbage_collection come from MeshEditing (halfedge/editing.py).
    def has_garbage(self) -> bool:
        """True if some elements are deleted and :meth:`garbage_collection` has not run since."""
        return self._n_deleted != (0, 0, 0)

    def deleted_vertices(self) -> np.ndarray:
        """(V,) bool: True for deleted vertices (a fresh array)."""
        return np.zeros(self.n_vertices, dtype=bool) if self._vdel is None else self._vdel.copy()

    def deleted_edges(self) -> np.ndarray:
        """(E,) bool: True for deleted edges (both their halfedges are deleted; a fresh array)."""
        return np.zeros(self.n_edges, dtype=bool) if self._edel is None else self._edel.copy()

    def deleted_faces(self) -> np.ndarray:
        """(F,) bool: True for deleted faces (a fresh array)."""
        return np.zeros(self.n_faces, dtype=bool) if self._fdel is None else self._fdel.copy()

    def is_deleted_vertex(self, v: int) -> bool:
        """True if vertex ``v`` is deleted."""
        v = self._check("vertex", v, self.n_vertices)
        return self._vdel is not None and bool(self._vdel[v])

    def is_deleted_edge(self, e: int) -> bool:
        """True if edge ``e`` is deleted."""
        e = self._check("edge", e, self.n_edges)
        return self._edel is not None and bool(self._edel[e])

    def is_deleted_face(self, f: int) -> bool:
        """True if face ``f`` is deleted."""
        f = self._check("face", f, self.n_faces)
        return self._fdel is not None and bool(self._fdel[f])

    # ------------------------------------------------------------- validation
    def validate(self) -> None:
        """Check every connectivity invariant; raise naming the first failing halfedge.

        Checked: array sizes; ``next`` is a permutation; the tail of ``next(h)``
        is the tip of ``h``; ``twin`` (``h ^ 1``) is an involution without fixed
        points whose tail is the tip of ``h``; each face's ``next`` cycle has the
        face's size and stays in the face; boundary loops are closed (``next``
        of a boundary halfedge is a boundary halfedge); each vertex's halfedge
        leaves it (and for a boundary vertex has a boundary twin); every vertex
        has exactly one fan.

        Deleted elements (pending garbage collection) are checked to be
        unreferenced by live ones, and the live part is checked as above; ids
        in messages are this mesh's ids.

        Raises
        ------
        InvalidMeshError
        """
        if self.has_garbage():
            arrays = self._live_connectivity()
        else:
            sizes = np.full(self.n_faces, 3, dtype=INDEX) if self._edited else self._built_faces.size
            arrays = (self._next, self._tail, self._face, self._vertex_halfedge, self._face_halfedge, sizes,
                      None, None, self._prev)
        _check_connectivity(*arrays)

    # ------------------------------------------------------------ interop
    @classmethod
    def from_openmesh(cls, om_mesh) -> "SurfaceMesh":
        """Build from an ``openmesh.TriMesh`` or ``openmesh.PolyMesh`` (positions and faces copied)."""
        vertices = np.asarray(om_mesh.points(), dtype=np.float64)
        faces = np.asarray(om_mesh.face_vertex_indices(), dtype=INDEX)
        return cls(vertices, faces, padding=-1)

    def to_openmesh(self):
        """Return an ``openmesh.TriMesh`` (triangle meshes) or ``openmesh.PolyMesh`` with the same elements.

        Requires the optional ``openmesh`` package. OpenMesh adds faces in the
        same order and numbers edges by first appearance as we do, so vertex,
        face, edge and halfedge ids agree.
        """
        try:
            import openmesh
        except ImportError:
            raise ImportError("to_openmesh needs the openmesh package: pip install openmesh") from None
        self._require_collected("to_openmesh()")
        if self.is_triangle_mesh():
            return openmesh.TriMesh(self._positions.copy(), self.fv_indices().astype(np.int32))
        mesh = openmesh.PolyMesh()
        handles = [mesh.add_vertex(p) for p in self._positions]
        for row in self.fv_indices().tolist():
            mesh.add_face([handles[i] for i in row if i >= 0])
        return mesh


def _check_connectivity(nxt, tail, face, vertex_halfedge, face_halfedge, sizes, halfedge_ids, vertex_ids,
                        prv) -> None:
    """The checks of :meth:`SurfaceMesh.validate` on bare arrays, raising :class:`InvalidMeshError`.

    Three passes: :func:`_check_halfedge_links` (ranges, next / prev / twin
    and their tails and faces), :func:`_check_face_cycles` and
    :func:`_check_vertex_halfedges` (one fan per vertex included).
    ``halfedge_ids`` and ``vertex_ids`` map the (compacted) indices to the
    mesh's ids for the messages, or are None.
    """
    names = _Names(halfedge_ids, vertex_ids)
    n_h = nxt.size
    if n_h % 2 or tail.size != n_h or face.size != n_h or prv.size != n_h:
        raise InvalidMeshError("halfedge arrays have inconsistent sizes")
    if n_h == 0:
        if (vertex_halfedge != -1).any() or face_halfedge.size:
            raise InvalidMeshError("a mesh without halfedges has a vertex or face halfedge")
        return
    _check_halfedge_links(nxt, prv, tail, face, vertex_halfedge.size, face_halfedge.size, names)
    _check_face_cycles(nxt, face, face_halfedge, sizes, names)
    _check_vertex_halfedges(nxt, tail, face, vertex_halfedge, names)


class _Names:
    """The mesh's ids of compacted halfedges and vertices (identity when None), for messages."""

    def __init__(self, halfedge_ids, vertex_ids):
        self.halfedge_ids, self.vertex_ids = halfedge_ids, vertex_ids

    def halfedge(self, h) -> int:
        return int(h) if self.halfedge_ids is None else int(self.halfedge_ids[h])

    def vertex(self, v) -> int:
        return int(v) if self.vertex_ids is None else int(self.vertex_ids[v])

    def fail(self, mask: np.ndarray, what: str) -> None:
        """Raise naming the first halfedge where ``mask`` is True."""
        bad = np.flatnonzero(mask)
        if bad.size:
            raise InvalidMeshError(f"halfedge {self.halfedge(bad[0])}: {what}" +
                                   (f" ({bad.size} halfedges fail)" if bad.size > 1 else ""))


def _check_halfedge_links(nxt, prv, tail, face, n_v: int, n_f: int, names: _Names) -> None:
    """Ranges; next a permutation with inverse prev; twin = h ^ 1; tails and faces consistent."""
    n_h = nxt.size
    fail = names.fail
    halfedges = np.arange(n_h, dtype=INDEX)
    fail((nxt < 0) | (nxt >= n_h), "next is out of range")
    fail(np.bincount(nxt, minlength=n_h) != 1, "is the next of several halfedges (next is not a permutation)")
    fail((prv < 0) | (prv >= n_h), "prev is out of range")
    fail(prv[nxt] != halfedges, "prev(next(h)) is not h (prev is not the inverse of next)")
    fail((tail < 0) | (tail >= n_v), "tail is out of range")
    fail((face < -1) | (face >= n_f), "face is out of range")
    twin = halfedges ^ 1
    fail((twin == halfedges) | (twin[twin] != halfedges), "twin is not an involution without fixed points")
    fail(tail[twin] == tail, "has the same tail as its twin")
    fail(tail[nxt] != tail[twin], "tail of next(h) is not tip(h)")
    fail(face[nxt] != face, "next(h) lies in another face")
    fail((face == -1) & (face[twin] == -1), "both halfedges of its edge are boundary halfedges")


def _check_face_cycles(nxt, face, face_halfedge, sizes, names: _Names) -> None:
    """Walking ``size[f]`` steps from each face's halfedge returns to it, visiting only its own halfedges."""
    fail = names.fail
    h = face_halfedge.copy()
    fail(face[h] != np.arange(face_halfedge.size), "is a face's halfedge but not in that face")
    visits = np.zeros(nxt.size, dtype=INDEX)
    for step in range(int(sizes.max()) if sizes.size else 0):
        alive = sizes > step
        visits[h[alive]] += 1
        h[alive] = nxt[h[alive]]
    fail(h != face_halfedge, "face cycle length differs from the face size")
    fail((face >= 0) & (visits != 1), "is not visited exactly once by its face's cycle")


def _check_vertex_halfedges(nxt, tail, face, vertex_halfedge, names: _Names) -> None:
    """Each vertex's halfedge leaves it (with a boundary twin on the boundary); one fan per vertex."""
    vh = vertex_halfedge
    n_v = vh.size
    used = vh >= 0
    vertices = np.flatnonzero(used)
    if (tail[vh[used]] != vertices).any():
        v = int(vertices[tail[vh[used]] != vertices][0])
        raise InvalidMeshError(f"vertex {names.vertex(v)}: its halfedge {names.halfedge(vh[v])} does not leave it")
    on_boundary = np.zeros(n_v, dtype=bool)
    on_boundary[tail[face == -1]] = True
    wrong = on_boundary & used & (face[np.where(used, vh, 0) ^ 1] != -1)
    if wrong.any():
        v = int(np.flatnonzero(wrong)[0])
        raise InvalidMeshError(f"vertex {names.vertex(v)}: boundary vertex whose halfedge {names.halfedge(vh[v])} "
                               "has no boundary twin")
    unused = (~used) & (np.bincount(tail, minlength=n_v) > 0)
    if unused.any():
        v = int(np.flatnonzero(unused)[0])
        raise InvalidMeshError(f"vertex {names.vertex(v)}: has outgoing halfedges but no vertex halfedge")
    fans = fans_per_vertex(nxt, tail, n_v)
    if (fans > 1).any():
        v = int(np.flatnonzero(fans > 1)[0])
        raise InvalidMeshError(f"vertex {names.vertex(v)}: its halfedges form {int(fans[v])} fans "
                               "(non-manifold vertex)")


def _count_of(mesh_ref, count: str):
    """``() -> mesh.<count>`` through a weak reference; None once the mesh is gone (see AttributeStore)."""
    def read():
        mesh = mesh_ref()
        return None if mesh is None else getattr(mesh, count)
    return read


def _triangle_face_list(corners: np.ndarray) -> FaceList:
    """The FaceList of triangles with the given (3F,) corners."""
    n_faces = corners.size // 3
    return FaceList(corners, np.arange(n_faces, dtype=INDEX) * 3, np.full(n_faces, 3, dtype=INDEX), 3)


def _start(halfedge_of, index, kind: str) -> int:
    """``halfedge_of[index]``, rejecting negative and out-of-range indices with a clear error.

    -1 for an isolated or deleted vertex and for a deleted face.
    """
    try:
        if index >= 0:
            return halfedge_of[index]
    except (IndexError, TypeError):
        pass
    raise IndexOutOfRangeError(f"{kind} {index!r} out of range: the mesh has {len(halfedge_of)} {kind}s")
