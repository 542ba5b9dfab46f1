"""Vectorized construction of half-edge connectivity from a face list.

Everything here works on whole arrays: no Python loop runs over faces or
halfedges (loops run only over the maximum face size or vertex degree, or
build an error message once something is already known to be wrong).

Halfedge numbering (shared with :mod:`halfedge.mesh`):

* the two halfedges of edge ``e`` are ``2e`` and ``2e + 1``, so
  ``twin(h) = h ^ 1`` and ``edge(h) = h // 2``;
* edges are numbered in order of first appearance while reading the faces
  corner by corner, and halfedge ``2e`` is the direction of that first
  appearance. OpenMesh's ``add_face`` creates edges in the same order, so for
  a manifold input both libraries give the same halfedge and edge ids.

Two paths build the same arrays:

* the fast path (:func:`as_vertices`, :func:`as_face_list`,
  :func:`build_connectivity` on an (F, k) array, see
  :func:`_build_uniform`): one packed uint64 key per corner
  ``undirected edge | corner | direction`` sorted once, so that the two
  corners of an edge end up adjacent and the orientation check is an xor;
  int32 intermediates, strided copies and sequential gathers where faces
  are uniform, spent work arrays reused, and a bowtie check that walks
  every vertex's fan once and compares the total length with H. It only
  *detects* bad input, and leaves ``prev`` and ``face`` to be derived on
  first use (:func:`prev_halfedges`, :func:`halfedge_faces`);
* the reference path (the ``*_reference`` functions): every input (lists,
  mixed polygons, padding), and every input the fast path rejects, so that
  every error is raised from one place, naming the offending elements.
  Tests hold the two equal array for array (tests/test_mesh.py).

docs/design/core.md explains the choices with the measurements behind them.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import chain

import numpy as np

from .errors import (
    DegenerateFaceError,
    IndexOutOfRangeError,
    InconsistentOrientationError,
    MeshError,
    NonFiniteCoordinatesError,
    NonManifoldEdgeError,
    NonManifoldVertexError,
)

INDEX = np.int64
_I32_MAX = 2**31 - 1


class FaceList:
    """Faces as a flat corner array: face ``f`` is ``corners[start[f]:start[f] + size[f]]``.

    ``corners`` (C,) int64, or int32 from the fast path (the vertex id of
    every corner, face after face); ``start``, ``size`` (F,) int64: offset and
    number of corners of each face; ``uniform``: k when every face has k
    corners, else 0. For uniform faces ``start`` and ``size`` are made on
    first use (None given).
    """

    __slots__ = ("corners", "uniform", "n_faces", "_start", "_size")

    def __init__(self, corners: np.ndarray, start, size, uniform: int):
        self.corners = corners
        self.uniform = uniform
        self.n_faces = corners.size // uniform if uniform else size.size
        self._start = start
        self._size = size

    @property
    def start(self) -> np.ndarray:
        if self._start is None:
            self._start = np.arange(0, self.corners.size, self.uniform, dtype=INDEX)
        return self._start

    @property
    def size(self) -> np.ndarray:
        if self._size is None:
            self._size = np.full(self.n_faces, self.uniform, dtype=INDEX)
        return self._size


@dataclass(frozen=True)
class Connectivity:
    """The arrays a half-edge mesh is built with (int64, read-only).

    ``prev`` and ``face`` may be None (the fast path makes neither): the mesh
    then derives them on first use with :func:`prev_halfedges` and
    :func:`halfedge_faces`.
    """

    next: np.ndarray             # (H,)
    tail: np.ndarray             # (H,)
    vertex_halfedge: np.ndarray  # (V,), -1 for isolated vertices
    face_halfedge: np.ndarray    # (F,), from corner 0 to corner 1 of the face
    corner_halfedge: np.ndarray  # (C,), halfedge leaving each corner, in FaceList order
    prev: np.ndarray | None = None   # (H,)
    face: np.ndarray | None = None   # (H,), -1 for boundary halfedges


# ================================================== the fast path of the common case
def as_vertices(vertices) -> np.ndarray:
    """Same as :func:`as_vertices_reference`; the finiteness test is one sum (exact test only on failure)."""
    if isinstance(vertices, np.ndarray) and vertices.ndim == 2 and vertices.shape[1:] == (3,) \
            and vertices.dtype.kind in "fiu" and vertices.dtype != np.bool_:
        array = np.array(vertices, dtype=np.float64, copy=True)
        # A sum is finite only if every term is (an overflow to inf just means: check exactly).
        with np.errstate(over="ignore", invalid="ignore"):
            if np.isfinite(np.add.reduce(array, axis=None)):
                return array
    return as_vertices_reference(vertices)


def as_face_list(faces, n_vertices: int, padding=None) -> FaceList:
    """Same as :func:`as_face_list_reference`; fast checks for an (F, k) integer ndarray without padding."""
    if not (isinstance(faces, np.ndarray) and faces.dtype != object and faces.ndim == 2
            and padding is None and faces.dtype != np.bool_ and np.issubdtype(faces.dtype, np.integer)
            and faces.shape[1] >= 3 and faces.shape[0] > 0):
        return as_face_list_reference(faces, n_vertices, padding)
    k = faces.shape[1]
    flat = np.ascontiguousarray(faces).reshape(-1)
    # Range: one unsigned max (negative ids become huge).
    if int(flat.view(f"u{flat.dtype.itemsize}").max()) >= n_vertices:
        _check_faces(FaceList(flat.astype(INDEX), None, None, k), n_vertices)  # raises
    # int32 corners when the ids fit: half the memory, and the build works in int32.
    corners = flat.astype(np.int32 if n_vertices <= _I32_MAX else INDEX)
    result = FaceList(corners, None, None, k)
    if k > 6 or _repeated_vertex(corners.reshape(-1, k)).any():
        _check_faces(result, n_vertices)  # raises, or accepts (k > 6)
    return result


def _repeated_vertex(rows: np.ndarray) -> np.ndarray:
    """(F,) bool: True where a row of the (F, k) array repeats a value (k(k-1)/2 column comparisons)."""
    k = rows.shape[1]
    clash = rows[:, 0] == rows[:, 1]
    for i in range(k):
        for j in range(i + 1, k):
            if (i, j) != (0, 1):
                clash |= rows[:, i] == rows[:, j]
    return clash


def _rolled(a: np.ndarray, k: int, shift: int, out: np.ndarray) -> np.ndarray:
    """``out`` (flat, per corner) = ``a`` rolled by ``-shift`` inside every k-corner face."""
    for j in range(k):
        out[j::k] = a[(j + shift) % k::k]
    return out


def build_connectivity(faces: FaceList, n_vertices: int) -> Connectivity:
    """Same as :func:`build_connectivity_reference` (same arrays, same errors)."""
    k = faces.uniform
    n_corners = faces.corners.size
    if k < 3 or n_corners < 2 or n_vertices == 0:
        return build_connectivity_reference(faces, n_vertices)
    cb = int(n_corners - 1).bit_length() + 1  # corner id and direction bit
    if n_corners > _I32_MAX // 4 or n_vertices > _I32_MAX // 2 \
            or (int(n_vertices) * int(n_vertices) - 1).bit_length() + cb > 64:
        return build_connectivity_reference(faces, n_vertices)
    conn = _build_uniform(faces, n_vertices, k, cb)
    if conn is None:  # something is wrong with the input: the reference raises the right error
        return build_connectivity_reference(faces, n_vertices)
    return conn


def _build_uniform(faces: FaceList, n: int, k: int, cb: int):
    """The connectivity of ``n`` vertices and uniform k-corner faces, or None if the input is bad.

    The fast path of :func:`build_connectivity`, in whole-array passes:

    1. :func:`_sorted_edge_keys`: one packed key per corner, sorted, so that
       the corners of an undirected edge are adjacent;
    2. :func:`_pair_corners`: the two corners of every interior edge; None
       for a non-manifold edge or an inconsistent orientation;
    3. :func:`_edge_corners`: edges in order of first appearance (OpenMesh's
       numbering): the first corner of each edge and the corner of its twin;
    4. the halfedge arrays: the halfedge of every corner, ``tail``, ``next``
       (with :func:`_link_boundary` for the boundary loops), one outgoing
       halfedge per vertex;
    5. :func:`_single_fans`: None if a vertex has several fans (a bowtie).

    ``prev`` and ``face`` are left to the mesh to derive when first used.
    ``next`` is built in int32 for the fan walk, whose gathers then read half
    the memory, and widened at the end. Arrays whose contents are used up
    are reused for later ones of the same size: fresh memory costs a page
    fault per page, as much as several passes over it (docs/design/core.md).
    Returns a :class:`Connectivity`.
    """
    corners = faces.corners
    n_corners = corners.size
    ids = np.arange(n_corners, dtype=INDEX)
    keys, tips, spare = _sorted_edge_keys(corners, n, k, cb, ids)
    pairs = _pair_corners(keys, cb, spare)
    if pairs is None:
        return None  # non-manifold edge or inconsistent orientation
    first, second, interior, mate = _edge_corners(*pairs, n_corners)
    del pairs
    n_halfedges = 2 * first.size
    same_size = n_halfedges == n_corners  # closed: the corner work arrays fit the halfedges
    if not same_size:
        ids = np.arange(n_halfedges, dtype=INDEX)
    # Halfedge 2e leaves edge e's first corner, 2e + 1 its twin's corner (none on the boundary).
    corner_halfedge = keys.view(INDEX)  # the keys are used up
    corner_halfedge[first] = ids[0::2]
    if interior is None:
        corner_halfedge[second] = ids[1::2]
        boundary = None
    else:
        corner_halfedge[second[interior]] = ids[1::2][interior]
        boundary = ids[1::2][~interior]
    # tail(2e) is the vertex of edge e's first corner, tail(2e + 1) = tip(2e) the next one.
    tail = mate if same_size else np.empty(n_halfedges, dtype=INDEX)  # the mates are used up
    tail[0::2] = corners[first]
    tail[1::2] = tips[first]
    following = _rolled(corner_halfedge, k, 1, tips)  # the halfedge leaving the next corner (int32)
    nxt = spare if same_size else np.empty(n_halfedges, dtype=np.int32)
    nxt[0::2] = following[first]
    if boundary is None:
        nxt[1::2] = following[second]
    else:
        nxt[1::2][interior] = following[second[interior]]
        _link_boundary(nxt, boundary, tail[boundary], tail[boundary ^ 1], n, faces)
    del following, first, second
    vertex_halfedge = np.full(n, -1, dtype=INDEX)
    vertex_halfedge[tail] = ids  # the last write wins: the largest outgoing halfedge
    if boundary is not None:
        vertex_halfedge[tail[boundary ^ 1]] = boundary ^ 1  # the interior halfedge along the boundary
    if not _single_fans(vertex_halfedge, nxt):
        return None  # bowtie vertex
    ids[:] = nxt  # widened into the buffer of the ids
    conn = Connectivity(next=ids, tail=tail, vertex_halfedge=vertex_halfedge,
                        face_halfedge=corner_halfedge[0::k].copy(), corner_halfedge=corner_halfedge)
    _freeze(conn)
    return conn


def _sorted_edge_keys(corners: np.ndarray, n: int, k: int, cb: int, ids: np.ndarray):
    """Sorted packed keys ``(min * n + max) << cb | corner << 1 | (tail > tip)``, one per corner.

    ``ids`` is ``arange(C)``. Returns ``(keys, tips, spare)``: the sorted (C,)
    uint64 keys (unsigned: a key may use all 64 bits), the (C,) int32 tip of
    every corner's halfedge (the next corner's vertex), and a (C,) int32
    work array whose contents are used up. int32 intermediates halve the
    memory traffic.
    """
    n_corners = corners.size
    c32 = corners if corners.dtype == np.int32 else corners.astype(np.int32)
    tips = _rolled(c32, k, 1, np.empty(n_corners, dtype=np.int32))
    keys = np.empty(n_corners, dtype=np.uint64)
    np.minimum(c32, tips, out=keys.view(np.int64))
    keys *= np.uint64(n)
    work = np.maximum(c32, tips)
    keys += work.view(np.uint32)
    keys <<= np.uint64(cb)
    np.multiply(ids, 2, out=work, casting="unsafe")
    work += np.greater(c32, tips)
    keys |= work.view(np.uint32)
    keys.sort()
    return keys, tips, work


def _pair_corners(keys: np.ndarray, cb: int, spare: np.ndarray):
    """The two corners of every interior edge from the sorted keys, or None if the input is bad.

    Returns ``(c0, c1, closed)``: (E_interior,) int64 corner ids, ``c0 < c1``,
    one pair per interior edge in key order; ``closed`` when every corner is
    paired (no boundary), in which case ``c0``, ``c1`` are views of ``keys``
    (overwritten). None when three corners share an edge (non-manifold) or
    two corners of an edge run the same direction (orientation). ``spare``:
    a work array of ``keys.size`` int32.
    """
    n_corners = keys.size
    mask = np.uint64((1 << (cb - 1)) - 1)
    if n_corners % 2 == 0:
        # Closed: at every (2i, 2i + 1) the same undirected edge, in opposite directions.
        x = np.bitwise_xor(keys[0::2], keys[1::2], out=spare.view(np.uint64))
        x &= ~(mask << np.uint64(1))
        x ^= np.uint64(1)
        if not x.any():
            keys >>= np.uint64(1)
            keys &= mask
            corner = keys.view(np.int64)
            return corner[0::2], corner[1::2], True
        del x
    edge = keys >> np.uint64(cb)
    same = edge[1:] == edge[:-1]
    del edge
    if n_corners > 2 and (same[1:] & same[:-1]).any():
        return None  # non-manifold edge
    at = np.flatnonzero(same)
    del same
    k0, k1 = keys[at], keys[at + 1]
    del at
    if not ((k0 ^ k1) & np.uint64(1)).all():
        return None  # inconsistent orientation
    for pair in (k0, k1):
        pair >>= np.uint64(1)
        pair &= mask
    return k0.view(np.int64), k1.view(np.int64), False


def _edge_corners(c0: np.ndarray, c1: np.ndarray, closed: bool, n_corners: int):
    """Edges in order of first appearance: ``(first, second, interior, work)``.

    ``first`` (E,) int64, increasing: the corner where edge ``e`` first
    appears (OpenMesh numbers edges so); ``second`` (E,) int64: the other
    corner of the edge, -1 on the boundary; ``interior`` (E,) bool, or None
    when the mesh is closed (every edge interior); ``work``: a (C,) int64
    array whose contents are used up.
    """
    mate = np.full(n_corners, -1, dtype=INDEX)
    mate[c0] = c1
    if closed:
        first = np.flatnonzero(mate >= 0)
        return first, mate[first], None, mate
    mate[c1] = -2
    first = np.flatnonzero(mate != -2)
    second = mate[first]
    return first, second, second >= 0, mate


def _freeze(conn: Connectivity) -> None:
    for array in (conn.next, conn.vertex_halfedge, conn.face_halfedge, conn.corner_halfedge,
                  conn.tail, conn.prev, conn.face):
        if array is not None:
            array.flags.writeable = False


def _rolled_index(c: np.ndarray, k: int) -> np.ndarray:
    """Index of the corner after each corner in ``c`` (uniform k-corner faces)."""
    nc = c + 1
    nc[nc % k == 0] -= k
    return nc


def _single_fans(vertex_halfedge: np.ndarray, nxt: np.ndarray) -> bool:
    """True when the outgoing halfedges of every vertex form one fan.

    Walks ``h -> next(twin(h))`` (the clockwise rotation around ``tail(h)``,
    whose cycles are those of the counter-clockwise one) from
    ``vertex_halfedge[v]`` until back at the start, all vertices at once.
    Each walk is at most as long as its vertex's degree, so all walks
    together cover all H halfedges exactly when every vertex has a single
    fan. ``nxt`` may be int32.
    """
    n_halfedges = nxt.size
    start = vertex_halfedge if vertex_halfedge.min() >= 0 else vertex_halfedge[vertex_halfedge >= 0]
    # In increasing order the first gathers read nxt almost sequentially (fewer cache misses).
    start = np.sort(start.astype(nxt.dtype))
    h = start ^ 1                    # twin of the start
    g = np.empty_like(h)             # next(h): the following outgoing halfedge
    done = np.empty(h.size, dtype=bool)
    total = steps = 0
    while True:
        np.take(nxt, h, out=g, mode="clip")  # indices are in range; "clip" skips the check
        steps += 1
        np.equal(g, start, out=done)
        if done.any():
            n_done = int(np.count_nonzero(done))
            total += steps * n_done
            if n_done == g.size:
                return total == n_halfedges
            keep = ~done
            g, start = g[keep], start[keep]
            h, done = np.empty_like(g), np.empty(g.size, dtype=bool)
        if steps > n_halfedges:
            return False
        np.bitwise_xor(g, 1, out=h)


# ================================================== the reference path (every input, exact errors)
def as_vertices_reference(vertices) -> np.ndarray:
    """Check and copy vertex positions into a (V, 3) float64 array (every input; exact messages)."""
    try:
        array = np.array(vertices, dtype=np.float64, copy=True)
    except (TypeError, ValueError) as exc:
        raise MeshError(f"vertices must be a (V, 3) array of numbers: {exc}") from None
    if array.ndim != 2 or array.shape[1] != 3:
        raise MeshError(f"vertices must have shape (V, 3), got {array.shape}")
    if not np.isfinite(array).all():
        finite = np.isfinite(array).all(axis=1)
        bad = np.flatnonzero(~finite)
        raise NonFiniteCoordinatesError(
            f"vertex {bad[0]} has non-finite coordinates {array[bad[0]].tolist()}"
            + (f" ({bad.size} vertices in all: {_few(bad)})" if bad.size > 1 else "")
        )
    return array


def as_face_list_reference(faces, n_vertices: int, padding=None) -> FaceList:
    """Check faces (an (F, k) int array or a list of index sequences) and flatten them (every input).

    Raises
    ------
    MeshError
        Wrong shape or dtype.
    IndexOutOfRangeError
        An index is negative or at least ``n_vertices``.
    DegenerateFaceError
        A face has fewer than 3 vertices or repeats a vertex.
    """
    if isinstance(faces, np.ndarray) and faces.dtype != object:
        array = faces
        if array.ndim != 2:
            raise MeshError(f"faces must be an (F, k) array or a list of index sequences, got shape {array.shape}")
        _check_integer_dtype(array.dtype)
        array = array.astype(INDEX, copy=False)
        if padding is not None:
            return _from_padded(array, padding, n_vertices)
        n_faces, k = array.shape
        corners = array.reshape(-1).copy()
        size = np.full(n_faces, k, dtype=INDEX)
        start = np.arange(n_faces, dtype=INDEX) * k
        uniform = k
    else:
        try:
            faces = list(faces)
            sizes = np.fromiter((len(f) for f in faces), dtype=INDEX, count=len(faces))
        except TypeError as exc:
            raise MeshError(f"faces must be an (F, k) array or a list of index sequences: {exc}") from None
        total = int(sizes.sum())
        try:
            flat = np.asarray(list(chain.from_iterable(faces)))
        except (TypeError, ValueError) as exc:
            raise MeshError(f"faces must be an (F, k) array or a list of index sequences: {exc}") from None
        if flat.size:
            _check_integer_dtype(flat.dtype)
        corners = flat.astype(INDEX, copy=False).reshape(-1)
        if corners.size != total:
            raise MeshError("faces must be a list of flat index sequences")
        size = sizes
        start = np.zeros(len(faces), dtype=INDEX)
        np.cumsum(sizes[:-1], out=start[1:])
        uniform = int(sizes[0]) if sizes.size and (sizes == sizes[0]).all() else 0
        if padding is not None:
            keep = corners != padding
            if not keep.all():
                # Padding is only allowed at the end of each face.
                return _from_padded_lists(corners, start, size, padding, n_vertices)
    result = FaceList(corners, start, size, uniform)
    _check_faces(result, n_vertices)
    return result


def _check_integer_dtype(dtype) -> None:
    if dtype == np.bool_ or not np.issubdtype(dtype, np.integer):
        raise MeshError(f"faces must hold integer vertex indices, got dtype {dtype}")


def _from_padded(array: np.ndarray, padding: int, n_vertices: int) -> FaceList:
    keep = array != padding
    size = keep.sum(axis=1).astype(INDEX)
    # Padding must be trailing: row i keeps exactly its first size[i] entries.
    if not (keep == (np.arange(array.shape[1]) < size[:, None])).all():
        bad = int(np.flatnonzero((keep != (np.arange(array.shape[1]) < size[:, None])).any(axis=1))[0])
        raise MeshError(f"face {bad}: padding value {padding} may only appear at the end of a row: {array[bad].tolist()}")
    corners = array[keep]
    start = np.zeros(array.shape[0], dtype=INDEX)
    np.cumsum(size[:-1], out=start[1:])
    uniform = int(size[0]) if size.size and (size == size[0]).all() else 0
    result = FaceList(corners, start, size, uniform)
    _check_faces(result, n_vertices)
    return result


def _from_padded_lists(corners, start, size, padding, n_vertices) -> FaceList:
    width = int(size.max())
    dense = np.full((size.size, width), padding, dtype=INDEX)
    columns = np.arange(corners.size) - np.repeat(start, size)
    dense[np.repeat(np.arange(size.size), size), columns] = corners
    return _from_padded(dense, padding, n_vertices)


def _check_faces(faces: FaceList, n_vertices: int) -> None:
    corners, start, size = faces.corners, faces.start, faces.size
    small = np.flatnonzero(size < 3)
    if small.size:
        f = int(small[0])
        raise DegenerateFaceError(
            f"face {f} has {int(size[f])} vertices {corners[start[f]:start[f] + size[f]].tolist()}; "
            f"a face needs at least 3" + (f" ({small.size} such faces: {_few(small)})" if small.size > 1 else "")
        )
    if corners.size and (corners.min() < 0 or corners.max() >= n_vertices):
        c = int(np.flatnonzero((corners < 0) | (corners >= n_vertices))[0])
        f = int(_face_of_corner(faces)[c])
        raise IndexOutOfRangeError(
            f"face {f} uses vertex index {int(corners[c])}, out of range for {n_vertices} vertices "
            f"(face {corners[start[f]:start[f] + size[f]].tolist()})"
        )
    # A repeated vertex inside a face: sort (face, vertex) keys and look for neighbours.
    if 0 < faces.uniform <= 6:
        rows = corners.reshape(-1, faces.uniform)
        clash = np.zeros(rows.shape[0], dtype=bool)
        for i in range(faces.uniform):
            for j in range(i + 1, faces.uniform):
                clash |= rows[:, i] == rows[:, j]
        repeated = np.flatnonzero(clash)
    elif faces.uniform:
        rows = np.sort(corners.reshape(-1, faces.uniform), axis=1)
        repeated = np.flatnonzero((rows[:, 1:] == rows[:, :-1]).any(axis=1))
    else:
        keys = np.sort(_face_of_corner(faces) * max(n_vertices, 1) + corners)
        repeated = np.unique(keys[1:][keys[1:] == keys[:-1]] // max(n_vertices, 1))
    if repeated.size:
        f = int(repeated[0])
        raise DegenerateFaceError(
            f"face {f} repeats a vertex: {corners[start[f]:start[f] + size[f]].tolist()}"
            + (f" ({repeated.size} such faces: {_few(repeated)})" if repeated.size > 1 else "")
        )


def _few(ids, limit: int = 10) -> str:
    ids = np.asarray(ids).tolist()
    text = ", ".join(str(i) for i in ids[:limit])
    return text + (", ..." if len(ids) > limit else "")


def _corner_tips(faces: FaceList) -> np.ndarray:
    """The vertex after each corner in its face (wrapping around)."""
    if faces.uniform:
        k = faces.uniform
        return np.roll(faces.corners.reshape(-1, k), -1, axis=1).reshape(-1)
    return faces.corners[_next_corner(faces)]


def _next_corner(faces: FaceList) -> np.ndarray:
    """Index of the corner after each corner in its face (wrapping to the face's first corner)."""
    n_corners = faces.corners.size
    if faces.uniform:
        k = faces.uniform
        return np.roll(np.arange(n_corners, dtype=INDEX).reshape(-1, k), -1, axis=1).reshape(-1)
    nxt = np.arange(1, n_corners + 1, dtype=INDEX)
    nxt[faces.start + faces.size - 1] = faces.start
    return nxt


def _prev_corner(faces: FaceList, next_corner: np.ndarray) -> np.ndarray:
    """Index of the corner before each corner in its face."""
    if faces.uniform:
        k = faces.uniform
        return np.roll(np.arange(faces.corners.size, dtype=INDEX).reshape(-1, k), 1, axis=1).reshape(-1)
    return inverse_permutation(next_corner)


def _face_of_corner(faces: FaceList) -> np.ndarray:
    if faces.uniform:
        return np.arange(faces.corners.size, dtype=INDEX) // faces.uniform
    return np.repeat(np.arange(faces.n_faces, dtype=INDEX), faces.size)


def _sort_undirected(corners: np.ndarray, tips: np.ndarray, n_vertices: int):
    """Sort corners by undirected edge key, ties by corner index.

    Returns (order, sorted_key). When key and corner index fit in 64 bits
    together, one packed unsigned sort does it (faster than a stable
    argsort); otherwise a stable argsort.
    """
    n_corners = corners.size
    key = np.minimum(corners, tips)
    key *= n_vertices
    key += np.maximum(corners, tips)
    corner_bits = max(int(n_corners).bit_length(), 1)
    key_bits = max(int(n_vertices) * int(n_vertices), 1).bit_length()
    if corner_bits + key_bits <= 64:
        packed = key.astype(np.uint64)
        packed <<= np.uint64(corner_bits)
        packed |= np.arange(n_corners, dtype=np.uint64)
        packed.sort()
        order = (packed & np.uint64((1 << corner_bits) - 1)).astype(INDEX)
        packed >>= np.uint64(corner_bits)
        return order, packed.astype(INDEX)
    order = np.argsort(key, kind="stable")
    return order, key[order]


def build_connectivity_reference(faces: FaceList, n_vertices: int) -> Connectivity:
    """Pair halfedges into edges, link boundary loops and check manifoldness (every input).

    The reference path: :func:`build_connectivity` hands it every input its
    fast path does not take, and every input that fails a check there, so
    that errors always come from here with the offending elements named.
    Three passes: :func:`_paired_corners_checked` (the two corners of every
    interior edge, or the edge and orientation errors),
    :func:`_halfedges_of_corners` (the halfedge arrays) and
    :func:`_check_single_fans` (the vertex error).

    Raises
    ------
    NonManifoldEdgeError, InconsistentOrientationError, NonManifoldVertexError
        Naming the vertices and faces involved.
    """
    if faces.corners.dtype != INDEX:  # int32 corners of the fast path: products below need int64
        faces = FaceList(faces.corners.astype(INDEX), faces.start, faces.size, faces.uniform)
    tips = _corner_tips(faces)
    pair_first, pair_second = _paired_corners_checked(faces, tips, n_vertices)
    conn = _halfedges_of_corners(faces, tips, pair_first, pair_second, n_vertices)
    _check_single_fans(conn)
    _freeze(conn)
    return conn


def _paired_corners_checked(faces: FaceList, tips: np.ndarray, n_vertices: int):
    """``(pair_first, pair_second)``: the corners of every interior edge, first < second.

    Raises NonManifoldEdgeError or InconsistentOrientationError naming the edge and faces.
    """
    corners = faces.corners
    order, sorted_key = _sort_undirected(corners, tips, n_vertices)
    # Consecutive equal keys are the two corners of one interior edge.
    same = sorted_key[1:] == sorted_key[:-1]
    if corners.size > 2 and (same[1:] & same[:-1]).any():
        _raise_non_manifold_edge(faces, order, sorted_key, same, tips)
    pair_first, pair_second = order[:-1][same], order[1:][same]
    if (corners[pair_first] == corners[pair_second]).any():
        _raise_inconsistent(faces, pair_first, pair_second, tips)
    return pair_first, pair_second


def _halfedges_of_corners(faces: FaceList, tips, pair_first, pair_second, n_vertices: int) -> Connectivity:
    """The halfedge arrays (prev and face included) from the corner pairs of the interior edges."""
    corners = faces.corners
    n_corners = corners.size
    # Edges are numbered in order of first appearance: rank the first corner of every edge.
    is_first = np.ones(n_corners, dtype=bool)
    is_first[pair_second] = False
    first_corners = np.flatnonzero(is_first)  # in corner order, so edge e is first_corners[e]
    n_edges = first_corners.size
    corner_halfedge = np.empty(n_corners, dtype=INDEX)
    corner_halfedge[first_corners] = np.arange(0, 2 * n_edges, 2, dtype=INDEX)
    corner_halfedge[pair_second] = corner_halfedge[pair_first] + 1

    n_halfedges = 2 * n_edges
    halfedge_corner = np.full(n_halfedges, -1, dtype=INDEX)
    halfedge_corner[corner_halfedge] = np.arange(n_corners, dtype=INDEX)
    boundary = np.flatnonzero(halfedge_corner < 0)
    if boundary.size:
        halfedge_corner[boundary] = halfedge_corner[boundary ^ 1]  # placeholder, fixed below
    tail = corners[halfedge_corner]
    face = _face_of_corner(faces)[halfedge_corner]
    next_corner = _next_corner(faces)
    nxt = corner_halfedge[next_corner][halfedge_corner]
    prv = corner_halfedge[_prev_corner(faces, next_corner)][halfedge_corner]
    if boundary.size:
        face[boundary] = -1
        tail[boundary] = tips[halfedge_corner[boundary]]  # tail(b) = tip(twin(b))
        _link_boundary(nxt, boundary, tail[boundary], tail[boundary ^ 1], n_vertices, faces)
        prv[nxt[boundary]] = boundary

    # One outgoing halfedge per vertex; on the boundary, the interior one whose twin is a boundary
    # halfedge, so that counter-clockwise circulation sweeps the fan from one boundary edge to the other.
    vertex_halfedge = np.full(n_vertices, -1, dtype=INDEX)
    vertex_halfedge[tail] = np.arange(n_halfedges, dtype=INDEX)
    vertex_halfedge[tail[boundary ^ 1]] = boundary ^ 1
    return Connectivity(next=nxt, tail=tail, vertex_halfedge=vertex_halfedge,
                        face_halfedge=corner_halfedge[faces.start], corner_halfedge=corner_halfedge,
                        prev=prv, face=face)


def _check_single_fans(conn: Connectivity) -> None:
    """Raise NonManifoldVertexError naming a vertex whose faces form several fans, and the fans."""
    bowties = np.flatnonzero(~single_fan(conn.vertex_halfedge, conn.prev, conn.tail))
    if bowties.size:
        v = int(bowties[0])
        fans = _fans_of_vertex(conn.prev, conn.tail, conn.face, v)
        raise NonManifoldVertexError(
            f"vertex {v} is non-manifold: its faces form {len(fans)} separate fans: "
            + "; ".join(_few(f) for f in fans)
            + (f" ({bowties.size} such vertices in all)" if bowties.size > 1 else "")
        )


def _link_boundary(nxt, boundary, boundary_tail, boundary_tip, n_vertices, faces) -> None:
    """Set ``next`` of every boundary halfedge: the boundary halfedge leaving its tip.

    ``boundary_tail``, ``boundary_tip``: the tail and tip of each halfedge of ``boundary``.
    """
    outgoing = np.bincount(boundary_tail, minlength=n_vertices)
    crowded = np.flatnonzero(outgoing > 1)
    if crowded.size:
        v = int(crowded[0])
        around = np.unique(_face_of_corner(faces)[faces.corners == v])
        raise NonManifoldVertexError(
            f"vertex {v} is a bowtie: its faces form {int(outgoing[v])} separate fans "
            f"(it lies on {int(outgoing[v])} boundary gaps); faces around it: {_few(around)}"
            + (f" ({crowded.size} such vertices in all)" if crowded.size > 1 else "")
        )
    boundary_out = np.full(n_vertices, -1, dtype=INDEX)
    boundary_out[boundary_tail] = boundary
    nxt[boundary] = boundary_out[boundary_tip]


def _raise_non_manifold_edge(faces, order, sorted_key, same, tips):
    triple = np.flatnonzero(same[1:] & same[:-1])
    i = int(triple[0])
    key = sorted_key[i]
    members = order[sorted_key == key]
    corners = faces.corners
    a, b = sorted((int(corners[members[0]]), int(tips[members[0]])))
    face_ids = sorted(int(f) for f in _face_of_corner(faces)[members])
    n_bad = np.unique(sorted_key[1:][triple]).size
    raise NonManifoldEdgeError(
        f"edge ({a}, {b}) is shared by {len(face_ids)} faces: {', '.join(map(str, face_ids))}"
        + (f" ({n_bad} non-manifold edges in all)" if n_bad > 1 else "")
    )


def _raise_inconsistent(faces, pair_first, pair_second, tips):
    corners = faces.corners
    bad = np.flatnonzero(corners[pair_first] == corners[pair_second])
    c1, c2 = int(pair_first[bad[0]]), int(pair_second[bad[0]])
    face_of_corner = _face_of_corner(faces)
    raise InconsistentOrientationError(
        f"faces {int(face_of_corner[c1])} and {int(face_of_corner[c2])} both use the directed edge "
        f"({int(corners[c1])} -> {int(tips[c1])}): their orientations disagree"
        + (f" ({bad.size} such edges in all)" if bad.size > 1 else "")
    )


def fan_walk(vertex_halfedge: np.ndarray, prev: np.ndarray, degree: np.ndarray):
    """Walk ``h = twin(prev(h))`` around every vertex at once.

    Returns ``(by_degree, steps)``: the non-isolated vertices in decreasing
    degree, and an iterator that yields, for step ``s = 0, 1, ...``, the
    current halfedges of the vertices with more than ``s`` edges (a prefix
    of ``by_degree``, so no step compresses arrays).
    """
    top = int(degree.max()) if degree.size else 0
    # A 16-bit key lets numpy use its linear-time radix sort.
    key = (top - degree).astype(np.uint16 if top < 2**16 else np.int64)
    by_degree = np.argsort(key, kind="stable")[: np.count_nonzero(degree)]
    at_least = np.bincount(degree, minlength=top + 1)[::-1].cumsum()[::-1]  # vertices with >= d edges

    def steps():
        h = vertex_halfedge[by_degree]
        for n in at_least[1:].tolist():
            yield h[:n]
            step = prev[h[:n]]
            step ^= 1  # twin(prev(h))
            h[:n] = step
    return by_degree, steps()


def single_fan(vertex_halfedge: np.ndarray, prev: np.ndarray, tail: np.ndarray) -> np.ndarray:
    """(V,) bool: True where the outgoing halfedges of a vertex form one fan (isolated: True).

    Walks around every vertex for as many steps as it has edges, marking the
    halfedges met: every vertex has one fan exactly when every halfedge is met.
    """
    n_vertices = vertex_halfedge.size
    ok = np.ones(n_vertices, dtype=bool)
    if tail.size == 0:
        return ok
    seen = np.zeros(tail.size, dtype=bool)
    _, steps = fan_walk(vertex_halfedge, prev, np.bincount(tail, minlength=n_vertices))
    for h in steps:
        seen[h] = True
    if not seen.all():
        ok[np.unique(tail[~seen])] = False
    return ok


def readonly(array: np.ndarray) -> np.ndarray:
    """A read-only view of ``array`` (the array itself stays writable for its owner)."""
    view = array.view()
    view.flags.writeable = False
    return view


def inverse_permutation(perm: np.ndarray) -> np.ndarray:
    """Return ``inv`` with ``inv[perm[i]] = i``."""
    inv = np.empty_like(perm)
    inv[perm] = np.arange(perm.size, dtype=perm.dtype)
    return inv


def prev_halfedges(nxt: np.ndarray, closed_triangles: bool = False) -> np.ndarray:
    """(H,) int64 read-only: ``prev``, the inverse permutation of ``next``.

    ``closed_triangles``: every face is a triangle and no halfedge is on the
    boundary, so that ``prev = next o next`` (one gather instead of a scatter).
    """
    prv = nxt[nxt] if closed_triangles else inverse_permutation(nxt)
    prv.flags.writeable = False
    return prv


def halfedge_faces(corner_halfedge: np.ndarray, faces: FaceList, n_halfedges: int) -> np.ndarray:
    """(H,) int64 read-only: the face of every halfedge, -1 for boundary halfedges.

    The halfedge leaving corner ``c`` lies in the face of ``c``; halfedges that
    leave no corner are on the boundary.
    """
    face = np.full(n_halfedges, -1, dtype=INDEX)
    if faces.uniform:
        k = faces.uniform
        ids = np.arange(faces.n_faces, dtype=INDEX)
        for j in range(k):
            face[corner_halfedge[j::k]] = ids
    else:
        face[corner_halfedge] = _face_of_corner(faces)
    face.flags.writeable = False
    return face


def rotation(nxt: np.ndarray) -> np.ndarray:
    """The counter-clockwise rotation of outgoing halfedges, ``h -> twin(prev(h))``, for every h."""
    return inverse_permutation(nxt) ^ 1


def fans_per_vertex(nxt: np.ndarray, tail: np.ndarray, n_vertices: int) -> np.ndarray:
    """Number of cycles of the rotation ``twin(prev(h))`` among each vertex's outgoing halfedges.

    A manifold vertex has exactly one (isolated vertices have zero). Cycles are
    labelled by their smallest halfedge with pointer doubling, so the cost is
    ``O(H log(max degree))``.
    """
    n_halfedges = nxt.size
    if n_halfedges == 0:
        return np.zeros(n_vertices, dtype=INDEX)
    step = rotation(nxt)
    label = np.arange(n_halfedges, dtype=INDEX)
    longest = int(np.bincount(tail, minlength=n_vertices).max())
    reach = 1
    while reach < longest:
        np.minimum(label, label[step], out=label)
        step = step[step]
        reach *= 2
    return np.bincount(tail[label == np.arange(n_halfedges)], minlength=n_vertices)


def _fans_of_vertex(prev: np.ndarray, tail: np.ndarray, face: np.ndarray, v: int) -> list[list[int]]:
    """Faces of each separate fan around vertex ``v`` (for error messages only)."""
    remaining = set(np.flatnonzero(tail == v).tolist())
    fans = []
    while remaining:
        start = h = min(remaining)
        fan = []
        while True:
            remaining.discard(h)
            if face[h] >= 0:
                fan.append(int(face[h]))
            h = int(prev[h]) ^ 1
            if h == start or h not in remaining:
                break
        fans.append(sorted(fan))
    return fans
