"""Repair of face soups: from any list of faces to a manifold, consistently oriented mesh.

:func:`repair` takes what scanners and exporters write (duplicated
vertices, repeated and degenerate faces, edges shared by three or more
faces, bowtie vertices, flipped faces) and returns a
:class:`~halfedge.SurfaceMesh` with a :class:`RepairReport` that lists
every change element by element, with the input ids, and maps every
output vertex and face to the input one it came from.

The steps, in order (each a few whole-array passes; Python loops run only
over the elements that are actually changed, to write the report):

1. *merge vertices* whose positions are equal (``merge_tolerance=0``) or
   within ``merge_tolerance`` of each other (chains merge transitively); a
   merged group keeps its smallest vertex and that vertex's position;
2. *remove faces* with fewer than 3 vertices, a repeated vertex (after the
   merge) or zero (vector) area, then faces with the same vertex set as an
   earlier face (whatever the orientation): the first is kept;
3. *glue* every edge with exactly two faces; of an edge with more (a
   non-manifold edge), glue the two faces best attached elsewhere (most
   edges with exactly two faces, so that a fin is the face detached; ties:
   a mate running the edge the other way, then face order) and detach the rest;
4. *orient*: in each component of faces glued across edges, flip the fewest
   faces so that glued faces agree (for a non-orientable component, such as
   a Moebius strip, the edges that still disagree after a breadth-first
   orientation are detached);
5. *split vertices*: the corners at a vertex that are connected through
   glued edges form one fan; a vertex with several fans (a bowtie, or a
   vertex of a detached face) gets one copy per fan, so every fan is a disk
   or a half-disk. Steps 3-5 repeat in the rare case where a detached face
   still meets its edge through a fan (it is then detached on every edge).

Input arrays are never changed; the output positions are copies.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import sparse
from scipy.sparse import csgraph

from ._build import as_vertices_reference
from .errors import IndexOutOfRangeError, MeshError

__all__ = ["repair", "RepairReport"]

INDEX = np.int64

#: How many change lines ``str(report)`` shows (``report.changes`` has all of them).
SHOWN_CHANGES = 200


@dataclass
class RepairReport:
    """What :func:`repair` changed, element by element.

    Attributes
    ----------
    changes : list of str
        One line per change, naming the input elements (``"face 17 removed:
        duplicate of face 3"``, ``"vertex 9 split into 9, 1204 (2 fans)"``;
        ids after *into* are output vertex ids).
    vertex_map : (V',) int64 numpy.ndarray
        The input vertex of each output vertex: a vertex attribute ``a``
        of the input becomes ``a[report.vertex_map]``.
    face_map : (F',) int64 numpy.ndarray
        The input face of each output face.
    counts : dict
        Number of changes of each kind (``"merged_vertices"``,
        ``"removed_faces"`` = ``"duplicate_faces"`` + ``"degenerate_faces"``,
        ``"non_manifold_edges"``, ``"cut_edges"`` (of non-orientable
        components), ``"detached_faces"``, ``"split_vertices"``,
        ``"flipped_faces"``, ``"removed_vertices"``).
    flipped : (F',) bool numpy.ndarray
        True for output faces whose vertex order was reversed.
    """

    changes: list = field(default_factory=list)
    vertex_map: np.ndarray = None
    face_map: np.ndarray = None
    counts: dict = field(default_factory=dict)
    flipped: np.ndarray = None

    def summary(self) -> str:
        """One line: the number of changes of each kind, or that nothing changed.

        >>> RepairReport(counts={"merged_vertices": 2, "removed_faces": 3, "duplicate_faces": 1,
        ...                      "degenerate_faces": 2, "flipped_faces": 1}).summary()
        'repair: 2 merged vertices, 3 faces removed (1 duplicate, 2 degenerate), 1 face flipped'
        """
        c = {kind: int(n) for kind, n in self.counts.items()}

        def count(n, one, many):
            return f"{n} {one if n == 1 else many}"
        parts = []
        if c.get("merged_vertices"):
            parts.append(count(c["merged_vertices"], "merged vertex", "merged vertices"))
        if c.get("removed_faces"):
            why = [f"{c[k]} {k.split('_')[0]}" for k in ("duplicate_faces", "degenerate_faces") if c.get(k)]
            parts.append(count(c["removed_faces"], "face removed", "faces removed") + (f" ({', '.join(why)})"
                                                                                       if why else ""))
        for kind, one, many in (("non_manifold_edges", "non-manifold edge split", "non-manifold edges split"),
                                ("cut_edges", "edge cut to orient", "edges cut to orient"),
                                ("detached_faces", "face detached", "faces detached"),
                                ("split_vertices", "vertex split", "vertices split"),
                                ("flipped_faces", "face flipped", "faces flipped"),
                                ("removed_vertices", "unused vertex removed", "unused vertices removed")):
            if c.get(kind):
                parts.append(count(c[kind], one, many))
        if not parts:
            return "repair: nothing to change"
        return "repair: " + ", ".join(parts)

    def __str__(self) -> str:
        lines = [self.summary()]
        lines += [f"  {line}" for line in self.changes[:SHOWN_CHANGES]]
        if len(self.changes) > SHOWN_CHANGES:
            lines.append(f"  ... {len(self.changes) - SHOWN_CHANGES} more (see report.changes)")
        return "\n".join(lines)

    def __bool__(self) -> bool:
        return bool(self.changes)


def repair(vertices, faces, merge_tolerance: float = 0.0, *, remove_unused: bool = False,
           orient: bool = True):
    """Make a manifold, consistently oriented mesh from a face soup, and report every change.

    Parameters
    ----------
    vertices : (V, 3) array_like of float
        Vertex positions (finite). Not changed.
    faces : (F, k) array_like of int, or sequence of index sequences
        Vertex indices of each face (any sizes; faces of fewer than 3
        vertices are removed). Not changed.
    merge_tolerance : float, default 0.0
        Vertices at distance ``<= merge_tolerance`` are merged (0: exactly
        equal positions only). Merging is transitive along chains of close
        vertices.
    remove_unused : bool, default False
        Also remove vertices that no face uses (isolated vertices are kept
        by default: they are valid in a :class:`~halfedge.SurfaceMesh`).
    orient : bool, default True
        Flip faces so that each component is consistently oriented (the
        smaller part of each component is flipped). With False, faces that
        disagree with a glued neighbour are detached instead of flipped.

    Returns
    -------
    mesh : SurfaceMesh
        A mesh that :meth:`~halfedge.SurfaceMesh.validate` accepts.
    report : RepairReport
        The changes, and ``vertex_map`` / ``face_map`` to the input.

    Raises
    ------
    NonFiniteCoordinatesError
        A coordinate is NaN or infinite.
    IndexOutOfRangeError
        A face uses a vertex index outside ``0 .. V-1``.
    MeshError
        Wrong shapes or types, or a negative ``merge_tolerance``.

    Examples
    --------
    Two triangles given with their shared vertices duplicated, one of them
    flipped:

    >>> import numpy as np
    >>> import halfedge as he
    >>> vertices = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]
    >>> mesh, report = he.repair(vertices, [[0, 1, 2], [3, 4, 5]])
    >>> mesh.n_vertices, mesh.n_faces, mesh.n_boundary_loops
    (4, 2, 1)
    >>> print(report)
    repair: 2 merged vertices, 1 face flipped
      vertex 3 merged into vertex 1 (distance 0)
      vertex 4 merged into vertex 2 (distance 0)
      face 1 flipped (component 0: 1 of 2 faces flipped)
    >>> report.vertex_map.tolist(), report.face_map.tolist()
    ([0, 1, 2, 5], [0, 1])
    """
    from .mesh import SurfaceMesh

    positions = as_vertices_reference(vertices)
    flat, sizes = _flatten_faces(faces)
    n_input = positions.shape[0]
    if flat.size and (flat.min() < 0 or flat.max() >= n_input):
        c = int(np.flatnonzero((flat < 0) | (flat >= n_input))[0])
        f = int(np.searchsorted(np.cumsum(sizes), c, side="right"))
        raise IndexOutOfRangeError(f"repair: face {f} uses vertex index {int(flat[c])}, out of range for "
                                   f"{n_input} vertices")
    try:
        tolerance = float(merge_tolerance)
    except (TypeError, ValueError):
        raise MeshError(f"repair: merge_tolerance must be a number, got {merge_tolerance!r}") from None
    if not tolerance >= 0 or not np.isfinite(tolerance):
        raise MeshError(f"repair: merge_tolerance must be finite and >= 0, got {merge_tolerance!r}")

    report = RepairReport()
    counts = report.counts
    for kind in ("merged_vertices", "removed_faces", "degenerate_faces", "duplicate_faces", "non_manifold_edges",
                 "cut_edges", "detached_faces", "split_vertices", "flipped_faces", "removed_vertices"):
        counts[kind] = 0
    changes = report.changes

    # === 1. merge vertices
    representative = _merge_groups(positions, tolerance)
    merged = np.flatnonzero(representative != np.arange(n_input))
    counts["merged_vertices"] = merged.size
    if merged.size:
        distance = np.linalg.norm(positions[merged] - positions[representative[merged]], axis=1)
        changes += [f"vertex {v} merged into vertex {r} (distance {d:.3g})"
                    for v, r, d in zip(merged.tolist(), representative[merged].tolist(), distance.tolist())]
    corners = representative[flat]

    # === 2. remove bad and repeated faces
    n_faces = sizes.size
    face_of = np.repeat(np.arange(n_faces, dtype=INDEX), sizes)
    start = np.zeros(n_faces, dtype=INDEX)
    np.cumsum(sizes[:-1], out=start[1:])
    keep = np.ones(n_faces, dtype=bool)
    reason = {}
    small = np.flatnonzero(sizes < 3)
    for f in small.tolist():
        reason[f] = f"face {f} removed: {int(sizes[f])} vertices (a face needs 3)"
    keep[small] = False
    repeats = _faces_with_repeats(corners, face_of, n_faces, n_input)
    repeats = repeats[keep[repeats]]
    for f in repeats.tolist():
        face = corners[start[f]:start[f] + sizes[f]]
        uniq, count = np.unique(face, return_counts=True)
        twice = uniq[count > 1].tolist()
        given = flat[start[f]:start[f] + sizes[f]].tolist()
        reason[f] = (f"face {f} removed: repeats vertex {', '.join(map(str, twice))} "
                     f"({given}{' after merging' if given != face.tolist() else ''})")
    keep[repeats] = False
    flat_area = np.flatnonzero(keep & _zero_area(positions, corners, start, sizes))
    for f in flat_area.tolist():
        reason[f] = f"face {f} removed: zero area (vertices {corners[start[f]:start[f] + sizes[f]].tolist()})"
    keep[flat_area] = False
    counts["degenerate_faces"] = len(reason)
    duplicate_of = _duplicate_faces(corners, start, sizes, keep, n_input)
    dupes = np.flatnonzero(duplicate_of >= 0)
    for f in dupes.tolist():
        reason[f] = f"face {f} removed: duplicate of face {int(duplicate_of[f])}"
    keep[dupes] = False
    counts["duplicate_faces"] = dupes.size
    counts["removed_faces"] = len(reason)
    changes += [reason[f] for f in sorted(reason)]

    # the surviving faces, as flat corners
    face_map = np.flatnonzero(keep)
    sizes_kept = sizes[face_map]
    corner_keep = keep[face_of]
    corners = corners[corner_keep]
    n_kept = face_map.size
    start_kept = np.zeros(n_kept, dtype=INDEX)
    np.cumsum(sizes_kept[:-1], out=start_kept[1:])
    kept_of = np.repeat(np.arange(n_kept, dtype=INDEX), sizes_kept)
    nxt = np.arange(1, corners.size + 1, dtype=INDEX)
    nxt[start_kept + sizes_kept - 1] = start_kept

    # === 3.-5. glue, orient, split (repeated if a detached face still meets its edge)
    detached_faces = np.zeros(n_kept, dtype=bool)
    cut_edges = set()
    for _ in range(n_kept + 2):
        glue, edge_report = _glue(corners, nxt, kept_of, n_input, detached_faces, cut_edges)
        parity, cuts = _orientation(glue, corners, corners[nxt], kept_of, n_kept, orient)
        if cuts:
            cut_edges |= cuts
            continue
        copies, n_out, copy_of = _split_vertices(glue, corners, nxt, corners.size)
        out_corners = copies
        bad_faces = _faces_on_bad_edges(out_corners, nxt, kept_of, parity, n_out)
        if bad_faces.size == 0:
            break
        detached_faces[bad_faces] = True
    else:  # pragma: no cover - every round detaches at least one more face
        raise MeshError("repair: could not make the mesh manifold")

    kept_ids = face_map
    for (a, b, members, detached) in edge_report:
        members_in = [int(kept_ids[m]) for m in members]
        gone = [int(kept_ids[m]) for m in detached]
        changes.append(f"edge ({a}, {b}) is shared by {len(members)} faces {', '.join(map(str, members_in))}: "
                       f"face{'s' if len(gone) > 1 else ''} {', '.join(map(str, gone))} detached")
    counts["non_manifold_edges"] = len(edge_report)
    for f in np.flatnonzero(detached_faces).tolist():
        changes.append(f"face {int(kept_ids[f])} detached along all its edges (it met a non-manifold edge "
                       f"through a fan)")
    for (a, b) in sorted(cut_edges):
        changes.append(f"edge ({a}, {b}) cut: the faces on it cannot be oriented consistently")
    counts["cut_edges"] = len(cut_edges)
    counts["detached_faces"] = int(detached_faces.sum())

    # flipping: reverse each flipped face's corners after its first
    flipped = parity.astype(bool)
    if flipped.any():
        component = _face_components(glue, kept_of, n_kept)
        total = np.bincount(component)
        flips = np.bincount(component, weights=flipped)
        which = np.flatnonzero(flipped)
        changes += [f"face {f} flipped (component {k}: {int(flips[k])} of {total[k]} faces flipped)"
                    for f, k in zip(kept_ids[which].tolist(), component[which].tolist())]
        order = np.arange(corners.size, dtype=INDEX)
        rows = np.flatnonzero(flipped[kept_of])
        offset = rows - start_kept[kept_of[rows]]
        size = sizes_kept[kept_of[rows]]
        order[rows] = np.where(offset == 0, rows, start_kept[kept_of[rows]] + size - offset)
        out_corners = out_corners[order]
    counts["flipped_faces"] = int(flipped.sum())

    # vertex ids: the kept input vertices in order (merged ones and, if asked, unused ones dropped),
    # then the extra copies of split vertices
    used = np.zeros(n_input, dtype=bool)
    used[corners] = True
    base = representative == np.arange(n_input)
    if remove_unused:
        unused = np.flatnonzero(base & ~used)
        counts["removed_vertices"] = unused.size
        changes += [f"vertex {v} removed: no face uses it" for v in unused.tolist()]
        base &= used
    base_ids = np.flatnonzero(base)
    new_id = np.full(n_input, -1, dtype=INDEX)
    new_id[base_ids] = np.arange(base_ids.size, dtype=INDEX)
    # copy_of[c] = input vertex of copy c; the first copy of a vertex reuses its id
    is_first = np.ones(n_out, dtype=bool)
    order = np.argsort(copy_of, kind="stable")
    sorted_vertices = copy_of[order]
    leading = np.ones(order.size, dtype=bool)
    leading[1:] = sorted_vertices[1:] != sorted_vertices[:-1]
    is_first[order[~leading]] = False
    copy_id = np.empty(n_out, dtype=INDEX)
    copy_id[is_first] = new_id[copy_of[is_first]]
    extra = order[~leading]
    copy_id[extra] = base_ids.size + np.arange(extra.size, dtype=INDEX)
    vertex_map = np.concatenate([base_ids, copy_of[extra]])
    split = np.unique(copy_of[extra])
    counts["split_vertices"] = split.size
    if split.size:
        groups = np.split(copy_id[order], np.flatnonzero(leading)[1:])
        by_vertex = {int(sorted_vertices[i]): g for i, g in zip(np.flatnonzero(leading), groups)}
        for v in split.tolist():
            ids = by_vertex[v]
            changes.append(f"vertex {v} split into {', '.join(map(str, ids.tolist()))} ({ids.size} fans)")

    final = copy_id[out_corners]
    out_positions = positions[vertex_map]
    if np.all(sizes_kept == sizes_kept[0]) if sizes_kept.size else True:
        k = int(sizes_kept[0]) if sizes_kept.size else 3
        out_faces = final.reshape(-1, k)
    else:
        out_faces = np.split(final, start_kept[1:])
    mesh = SurfaceMesh(out_positions, out_faces)
    report.vertex_map = vertex_map
    report.face_map = face_map.astype(INDEX)
    report.flipped = flipped
    for array in (report.vertex_map, report.face_map, report.flipped):
        array.flags.writeable = False
    return mesh, report


# ============================================================ the steps
def _flatten_faces(faces):
    """(corners, sizes): the flat int64 vertex ids of every face and the face sizes (a copy)."""
    if isinstance(faces, np.ndarray) and faces.dtype != object:
        if faces.ndim != 2:
            raise MeshError(f"repair: faces must be an (F, k) array or a list of index sequences, "
                            f"got shape {faces.shape}")
        if faces.dtype == np.bool_ or not np.issubdtype(faces.dtype, np.integer):
            raise MeshError(f"repair: faces must hold integer vertex indices, got dtype {faces.dtype}")
        return faces.astype(INDEX).reshape(-1), np.full(faces.shape[0], faces.shape[1], dtype=INDEX)
    try:
        rows = [np.asarray(f).reshape(-1) for f in faces]
    except (TypeError, ValueError) as exc:
        raise MeshError(f"repair: faces must be an (F, k) array or a list of index sequences: {exc}") from None
    sizes = np.array([r.size for r in rows], dtype=INDEX)
    flat = np.concatenate(rows) if rows else np.zeros(0, dtype=INDEX)
    if flat.size and (flat.dtype == np.bool_ or not np.issubdtype(flat.dtype, np.integer)):
        raise MeshError(f"repair: faces must hold integer vertex indices, got dtype {flat.dtype}")
    return flat.astype(INDEX), sizes


def _merge_groups(positions: np.ndarray, tolerance: float) -> np.ndarray:
    """(V,) int64: the smallest vertex of each vertex's merge group (itself if alone)."""
    n = positions.shape[0]
    if n == 0:
        return np.zeros(0, dtype=INDEX)
    if tolerance == 0:
        _, first, inverse = np.unique(positions, axis=0, return_index=True, return_inverse=True)
        return first[inverse.reshape(-1)].astype(INDEX)
    from scipy.spatial import cKDTree

    pairs = cKDTree(positions).query_pairs(tolerance, output_type="ndarray")
    if pairs.size == 0:
        return np.arange(n, dtype=INDEX)
    graph = sparse.coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n, n))
    _, label = csgraph.connected_components(graph, directed=False)
    smallest = np.full(label.max() + 1, n, dtype=INDEX)
    np.minimum.at(smallest, label, np.arange(n, dtype=INDEX))
    return smallest[label]


def _faces_with_repeats(corners, face_of, n_faces, n_vertices) -> np.ndarray:
    """Faces in which a vertex id occurs twice."""
    key = np.sort(face_of * max(n_vertices, 1) + corners)
    same = key[1:] == key[:-1]
    return np.unique(key[1:][same] // max(n_vertices, 1))


def _zero_area(positions, corners, start, sizes) -> np.ndarray:
    """(F,) bool: faces whose vector area (Newell's) is exactly zero.

    Computed from the corners relative to the first, scaled by the face's
    largest coordinate difference before the products, so that neither
    tiny nor huge coordinates underflow or overflow to a wrong zero.
    """
    n_faces = sizes.size
    if n_faces == 0:
        return np.zeros(0, dtype=bool)
    ok = sizes >= 3
    face_of = np.repeat(np.arange(n_faces), sizes)
    origin = positions[corners[start[face_of]]]
    rel = positions[corners] - origin
    scale = np.zeros(n_faces)
    np.maximum.at(scale, face_of, np.abs(rel).max(axis=1))
    with np.errstate(invalid="ignore", divide="ignore"):
        rel = rel / np.where(scale > 0, scale, 1.0)[face_of, None]
    nxt = np.arange(1, corners.size + 1)
    nxt[start + sizes - 1] = start
    cross = np.cross(rel, rel[nxt])
    total = np.zeros((n_faces, 3))
    np.add.at(total, face_of, cross)
    zero = ~(np.abs(total).max(axis=1) > 0)
    return zero & ok


def _duplicate_faces(corners, start, sizes, keep, n_vertices) -> np.ndarray:
    """(F,) int64: for each kept face with the vertex set of an earlier kept face, that face; else -1."""
    n_faces = sizes.size
    result = np.full(n_faces, -1, dtype=INDEX)
    ids = np.flatnonzero(keep)
    if ids.size < 2:
        return result
    width = int(sizes[ids].max())
    table = np.full((ids.size, width + 1), -1, dtype=INDEX)
    table[:, 0] = sizes[ids]
    rows = np.repeat(np.arange(ids.size), sizes[ids])
    columns = np.arange(rows.size) - np.repeat(np.cumsum(sizes[ids]) - sizes[ids], sizes[ids])
    face_of = np.repeat(np.arange(n_faces), sizes)
    table[rows, 1 + columns] = corners[keep[face_of]]
    table[:, 1:] = np.sort(np.where(table[:, 1:] < 0, np.iinfo(INDEX).max, table[:, 1:]), axis=1)
    _, first, inverse = np.unique(table, axis=0, return_index=True, return_inverse=True)
    inverse = inverse.reshape(-1)
    original = ids[first[inverse]]
    dup = original != ids
    result[ids[dup]] = original[dup]
    return result


def _glue(corners, nxt, face_of, n_vertices, detached_faces, cut_edges):
    """Which corners are glued across an edge, and the non-manifold edges.

    Returns ``(glue, edge_report)``: ``glue`` (G, 2) int64 pairs of corners
    ``(c, d)`` whose halfedges (``c -> nxt[c]``) lie on the same edge and
    are glued; ``edge_report``: ``(a, b, faces, detached faces)`` for every
    edge with more than two faces (kept-face ids).
    """
    tips = corners[nxt]
    lo, hi = np.minimum(corners, tips), np.maximum(corners, tips)
    key = lo * max(n_vertices, 1) + hi
    order = np.argsort(key, kind="stable")
    k = key[order]
    boundary = np.ones(k.size + 1, dtype=bool)
    boundary[1:-1] = k[1:] != k[:-1]
    starts = np.flatnonzero(boundary[:-1])
    counts = np.diff(np.flatnonzero(boundary))
    pairs = starts[counts == 2]
    glue = np.stack([order[pairs], order[pairs + 1]], axis=1) if pairs.size else np.zeros((0, 2), dtype=INDEX)
    edge_report = []
    crowded = np.flatnonzero(counts > 2)
    if crowded.size:
        # how well each face is attached elsewhere: its edges with exactly two faces (a fin has none)
        per_corner = np.empty(k.size, dtype=INDEX)
        per_corner[order] = np.repeat(counts, counts)
        attached = np.bincount(face_of, weights=per_corner == 2, minlength=int(face_of.max()) + 1)
    chosen = []
    for s, n in zip(starts[crowded].tolist(), counts[crowded].tolist()):
        members = order[s:s + n]                      # corners, in face order (stable sort)
        # glue the two best-attached faces (so fins and stray faces are the ones detached), preferring,
        # among equally attached ones, a mate that runs the edge the other way (no flip needed)
        members = members[np.argsort(-attached[face_of[members]], kind="stable")]
        first = members[0]
        rest = members[1:]
        best = rest[attached[face_of[rest]] == attached[face_of[rest]].max()]
        opposite = best[corners[best] != corners[first]]
        mate = opposite[0] if opposite.size else best[0]
        chosen.append((first, mate))
        a, b = int(lo[first]), int(hi[first])
        faces_here = sorted(face_of[members].tolist())
        edge_report.append((a, b, faces_here, sorted(int(face_of[m]) for m in members if m not in (first, mate))))
    if chosen:
        glue = np.concatenate([glue, np.array(chosen, dtype=INDEX)])
    if glue.size and (detached_faces.any() or cut_edges):
        ok = ~(detached_faces[face_of[glue[:, 0]]] | detached_faces[face_of[glue[:, 1]]])
        if cut_edges:
            c = glue[:, 0]
            names = list(zip(lo[c].tolist(), hi[c].tolist()))
            ok &= np.array([name not in cut_edges for name in names], dtype=bool)
        glue = glue[ok]
    return glue, edge_report


def _orientation(glue, corners, tips, face_of, n_faces, orient: bool):
    """(F,) int8 parity (1: flip this face) flipping the fewest faces per component, and edges to cut.

    Works on the oriented double cover: node ``2f + s`` is face ``f`` flipped
    (``s = 1``) or not. A glued pair of faces running their edge the same
    way links ``(f, s)`` with ``(g, 1 - s)``; the other way, ``(f, s)`` with
    ``(g, s)``. A component of faces is orientable exactly when ``2f`` and
    ``2f + 1`` fall in different components of the cover.
    """
    parity = np.zeros(n_faces, dtype=np.int8)
    if glue.size == 0:
        return parity, set()
    f, g = face_of[glue[:, 0]], face_of[glue[:, 1]]
    same = corners[glue[:, 0]] == corners[glue[:, 1]]
    if not orient:
        return parity, _edge_names(glue[same], corners, tips)
    s = same.astype(INDEX)
    rows = np.concatenate([2 * f, 2 * f + 1])
    cols = np.concatenate([2 * g + s, 2 * g + 1 - s])
    cover = sparse.coo_matrix((np.ones(rows.size), (rows, cols)), shape=(2 * n_faces, 2 * n_faces))
    _, label = csgraph.connected_components(cover, directed=False)
    up, down = label[0::2], label[1::2]
    if (up == down).any():
        cut = _cuts_for_non_orientable(f, g, same, np.flatnonzero(up == down))
        return parity, _edge_names(glue[cut], corners, tips)
    component = _face_components(glue, face_of, n_faces)
    anchor = np.full(component.max() + 1, n_faces, dtype=INDEX)
    np.minimum.at(anchor, component, np.arange(n_faces, dtype=INDEX))
    # relative to the component's smallest face: flipped when (f, 0) is not with (anchor, 0)
    relative = (up != up[anchor[component]]).astype(np.int8)
    flips = np.bincount(component, weights=relative, minlength=anchor.size)
    size = np.bincount(component, minlength=anchor.size)
    invert = flips > size - flips
    parity = np.where(invert[component], 1 - relative, relative).astype(np.int8)
    return parity, set()


def _edge_names(pairs, corners, tips):
    """The undirected edges ``(a, b)``, ``a < b``, of the first corner of each glued pair."""
    c = pairs[:, 0]
    return set(zip(np.minimum(corners[c], tips[c]).tolist(), np.maximum(corners[c], tips[c]).tolist()))


def _cuts_for_non_orientable(f, g, same, bad_faces):
    """Glued pairs to cut so that the non-orientable components become orientable.

    A breadth-first orientation from each non-orientable component's first
    face: the non-tree pairs that disagree with it are cut (a Python loop,
    only over those components).
    """
    adjacency = {}
    for i, (a, b) in enumerate(zip(f.tolist(), g.tolist())):
        adjacency.setdefault(a, []).append((b, i))
        adjacency.setdefault(b, []).append((a, i))
    parity = {}
    tree = set()
    cut = []
    for root in bad_faces.tolist():
        if root in parity:
            continue
        parity[root] = 0
        queue = [root]
        while queue:
            a = queue.pop()
            for b, i in adjacency.get(a, ()):
                want = parity[a] ^ int(same[i])
                if b not in parity:
                    parity[b] = want
                    tree.add(i)
                    queue.append(b)
                elif i not in tree and parity[b] != want:
                    cut.append(i)
    return np.array(sorted(set(cut)), dtype=INDEX)


def _face_components(glue, face_of, n_faces):
    """(F,) int64: component of every face through the glued pairs, numbered by smallest face."""
    if glue.size == 0:
        return np.arange(n_faces, dtype=INDEX)
    f, g = face_of[glue[:, 0]], face_of[glue[:, 1]]
    graph = sparse.coo_matrix((np.ones(f.size), (f, g)), shape=(n_faces, n_faces))
    _, label = csgraph.connected_components(graph, directed=False)
    # number components by their smallest face
    first = np.full(label.max() + 1, n_faces, dtype=INDEX)
    np.minimum.at(first, label, np.arange(n_faces, dtype=INDEX))
    rank = np.empty_like(first)
    rank[np.argsort(first)] = np.arange(first.size)
    return rank[label]


def _split_vertices(glue, corners, nxt, n_corners):
    """One vertex copy per fan: ``(copy of every corner, number of copies, input vertex of each copy)``.

    Corners at the same vertex are joined through every glued edge: for
    corners ``c`` (``u -> v``) and ``d`` glued, ``d`` running ``v -> u``
    joins ``c`` with ``nxt[d]`` and ``nxt[c]`` with ``d``; ``d`` running
    ``u -> v`` (one face will be flipped) joins ``c`` with ``d`` and
    ``nxt[c]`` with ``nxt[d]``.
    """
    c, d = glue[:, 0], glue[:, 1]
    same = corners[c] == corners[d]
    a1 = c
    b1 = np.where(same, d, nxt[d])
    a2 = nxt[c]
    b2 = np.where(same, nxt[d], d)
    rows = np.concatenate([a1, a2])
    cols = np.concatenate([b1, b2])
    graph = sparse.coo_matrix((np.ones(rows.size), (rows, cols)), shape=(n_corners, n_corners))
    n_out, label = csgraph.connected_components(graph, directed=False)
    copy_of = np.empty(n_out, dtype=INDEX)
    copy_of[label] = corners
    # number the copies by their first corner, so that output is deterministic
    first = np.full(n_out, n_corners, dtype=INDEX)
    np.minimum.at(first, label, np.arange(n_corners, dtype=INDEX))
    rank = np.empty(n_out, dtype=INDEX)
    rank[np.argsort(first)] = np.arange(n_out, dtype=INDEX)
    out = rank[label]
    copy_of_ranked = np.empty(n_out, dtype=INDEX)
    copy_of_ranked[rank] = copy_of
    return out, n_out, copy_of_ranked


def _faces_on_bad_edges(copies, nxt, face_of, parity, n_out) -> np.ndarray:
    """Faces on an output edge with more than two faces, or two running it the same way after flipping."""
    tail = copies
    tip = copies[nxt]
    flip = parity[face_of].astype(bool)
    tail, tip = np.where(flip, tip, tail), np.where(flip, tail, tip)
    lo, hi = np.minimum(tail, tip), np.maximum(tail, tip)
    key = lo * max(n_out, 1) + hi
    order = np.argsort(key, kind="stable")
    k = key[order]
    boundary = np.ones(k.size + 1, dtype=bool)
    boundary[1:-1] = k[1:] != k[:-1]
    starts = np.flatnonzero(boundary[:-1])
    counts = np.diff(np.flatnonzero(boundary))
    # every corner of a crowded edge but the first, and the second of two running the same way
    crowded = np.repeat(counts > 2, counts)
    crowded[starts] = False
    pair = starts[counts == 2]
    same = pair[tail[order[pair]] == tail[order[pair + 1]]]
    return np.unique(np.concatenate([face_of[order[crowded]], face_of[order[same + 1]]]))
