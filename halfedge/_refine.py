"""Intrinsic Delaunay refinement with signposts (the machinery of :func:`halfedge.intrinsic.refine_delaunay`).

Sharp, Soliman and Crane 2019, *Navigating intrinsic triangulations*
(section 5 and the Delaunay refinement of section 6.3): Chew's second
algorithm run on edge lengths. Every intrinsic halfedge carries a
*signpost*, the direction it leaves its tail in, as an angle in
``[0, Theta)`` around the tail (``Theta`` the vertex's angle sum, measured
counter-clockwise from the vertex's first halfedge; 0 to ``Theta`` across
the fan of a boundary vertex). Signposts make the triangulation navigable:
a geodesic leaving a vertex in a known direction can be traced straight
across the triangles of the input mesh, which is how every inserted vertex
gets its location on the input surface (input face and barycentric
coordinates), and straight across the intrinsic triangles, which is how a
circumcentre is found.

One round of refinement, all in numpy over the halfedge arrays:

1. the triangles with a corner below the angle bound (except those at a
   vertex whose angle sum is below 60 degrees, where no triangulation can
   meet the bound, and at a corner of degree one) and the boundary edges
   opposite an obtuse angle (whose cotan weight would be negative);
2. the circumcentre of every bad triangle, traced from its barycentre
   across the intrinsic triangles; a trace that leaves through a boundary
   edge splits that edge at its midpoint instead (Chew);
3. an independent set of insertions: each claims the triangles it changes
   and their neighbours, the largest circumradius wins a conflict, so no
   two insertions of a round touch the same triangle or lie next to each
   other;
4. the insertions (a point in a triangle: 1 -> 3 triangles; on an edge:
   2 -> 4, on a boundary edge 1 -> 2), the new vertices' locations on the
   input surface by tracing one new edge from an old corner, their
   signposts from the direction the trace arrives in;
5. edge flips (vectorized rounds of independent flips, signposts kept) until
   every interior edge is Delaunay again.

The private names stay in this module; :mod:`halfedge.intrinsic` calls
:func:`refine` and :class:`Navigator`.
"""

from __future__ import annotations

import math

import numpy as np

__all__ = ["refine", "Refined", "Navigator", "SHARP_ANGLE_SUM", "SNAP"]

INDEX = np.int64
TWO_PI = 2.0 * math.pi

#: A vertex whose angle sum (cone angle, or interior angle at a boundary vertex) is below this (60
#: degrees) is *sharp*: no triangulation around it meets a 30 degree bound, so its triangles are not refined.
SHARP_ANGLE_SUM = math.pi / 3.0
#: A located point this close (in barycentric coordinates) to an edge of its triangle is put on the edge.
SNAP = 1e-6
#: An angle counts as below the bound only if it is below ``bound * (1 - ANGLE_SLACK)`` (rounding).
ANGLE_SLACK = 1e-9
#: A boundary edge is split when the angle opposite it exceeds 90 degrees by more than this (radians).
OBTUSE_SLACK = 1e-9
#: A walk whose barycentric rate of change towards a side is below this (relative) runs along it, not out.
WALK_PARALLEL = 1e-12
#: A triangle with ``2 A <= FLAT_TRIANGLE * l^2`` has no interior for a walk (a degenerate input face).
FLAT_TRIANGLE = 1e-14
#: Steps of one straight-line trace across triangles before it is cut off (never reached in practice).
MAX_TRACE_STEPS = 100_000


# ------------------------------------------------------------------------------ triangle geometry

def four_areas(a, b, c):
    """4 * area of triangles with sides a, b, c (Heron in Kahan's stable ordering, 0 if invalid)."""
    low, high = np.minimum(a, b), np.maximum(a, b)                # sorted x >= y >= z by a network
    z, middle = np.minimum(low, c), np.maximum(low, c)
    x, y = np.maximum(high, middle), np.minimum(high, middle)
    x_minus_y = x - y
    product = (x + (y + z)) * (z - x_minus_y) * (z + x_minus_y) * (x + (y - z))
    return np.sqrt(np.maximum(product, 0.0))


def corner_angles(l0, l1, l2):
    """``(angles (3, n), four_area (n,))`` of triangles with sides ``l0 = |c0 c1|, l1 = |c1 c2|, l2 = |c2 c0|``.

    ``angles[i]`` is the angle at corner ``c_i``: ``atan2(4 A, l^2 + l'^2 - l_opp^2)``, exact at 0 and pi.
    """
    four = four_areas(l0, l1, l2)
    s0, s1, s2 = l0 * l0, l1 * l1, l2 * l2
    angles = np.arctan2(four, np.stack([s0 + s2 - s1, s0 + s1 - s2, s1 + s2 - s0]))
    return angles, four


def layouts(l0, l1, l2):
    """(n, 3, 2): corner 0 at the origin, corner 1 at ``(l0, 0)``, corner 2 above the x axis."""
    four = four_areas(l0, l1, l2)
    with np.errstate(divide="ignore", invalid="ignore"):
        half_inverse = np.where(l0 > 0, 0.5 / l0, 0.0)
    P = np.zeros((l0.size, 3, 2))
    P[:, 1, 0] = l0
    P[:, 2, 0] = (l0 * l0 + l2 * l2 - l1 * l1) * half_inverse
    P[:, 2, 1] = four * half_inverse
    return P


def _ccw_angle(u, w):
    """(n,) angle from the 2D vectors u to w, counter-clockwise, in (-pi, pi]."""
    return np.arctan2(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0], u[:, 0] * w[:, 0] + u[:, 1] * w[:, 1])


def _heading(v):
    return np.arctan2(v[:, 1], v[:, 0])


def _unit(v):
    n = np.sqrt(v[:, 0] ** 2 + v[:, 1] ** 2)
    return v / np.where(n > 0, n, 1.0)[:, None]


def _rot90(v):
    return np.stack([-v[:, 1], v[:, 0]], axis=1)


def fan_directions(nxt, face, tail, n_vertices, corner_angle):
    """Signposts of a triangulation walked around every vertex: ``(direction (H,), angle_sum (V,), rank (H,))``.

    ``corner_angle[h]``: the angle at ``tail(h)`` in ``face(h)``. A boundary
    vertex's fan starts (direction 0) at its interior halfedge along a
    boundary edge and ends at its boundary halfedge (direction = angle sum);
    an interior vertex's starts at its lowest outgoing halfedge. All vertices
    are walked at once, one step per round. ``rank[h]``: the position of an
    interior halfedge in its tail's fan (-1 for boundary halfedges).
    """
    H = nxt.size
    ids = np.arange(H, dtype=INDEX)
    interior = face >= 0
    start = np.full(n_vertices, -1, dtype=INDEX)
    inner = ids[interior][::-1]
    start[tail[inner]] = inner                               # the lowest outgoing interior halfedge
    first_of_fan = ids[interior & (face[ids ^ 1] < 0)]
    start[tail[first_of_fan]] = first_of_fan
    direction = np.zeros(H)
    rank = np.full(H, -1, dtype=INDEX)
    angle_sum = np.zeros(n_vertices)
    cur = start[start >= 0]
    first = cur.copy()
    acc = np.zeros(cur.size)
    for step in range(H + 1):
        if not cur.size:
            break
        direction[cur] = acc
        rank[cur] = step
        acc = acc + corner_angle[cur]
        turned = nxt[nxt[cur]] ^ 1                            # twin(prev(h)): the next one counter-clockwise
        on_boundary = face[turned] < 0
        stop = on_boundary | (turned == first)
        direction[turned[on_boundary]] = acc[on_boundary]
        angle_sum[tail[cur[stop]]] = acc[stop]
        keep = ~stop
        cur, first, acc = turned[keep], first[keep], acc[keep]
    return direction, angle_sum, rank


def wedge_table_from_ranks(tail, rank, direction, n_vertices):
    """:func:`wedge_table` of a fan walk's ranks (no sort: each halfedge goes to ``ptr[tail] + rank``)."""
    inner = np.flatnonzero(rank >= 0)
    ptr = np.zeros(n_vertices + 1, dtype=INDEX)
    np.cumsum(np.bincount(tail[inner], minlength=n_vertices), out=ptr[1:])
    halfedges = np.empty(inner.size, dtype=INDEX)
    halfedges[ptr[tail[inner]] + rank[inner]] = inner
    return ptr, halfedges, direction[halfedges]


def wedge_table(tail, face, direction, n_vertices):
    """``(ptr (V + 1,), halfedges, starts)``: every vertex's interior outgoing halfedges by direction.

    The halfedges of vertex ``v`` are ``halfedges[ptr[v]:ptr[v + 1]]``, in
    increasing ``starts`` (their signposts): the wedge between one and the
    next is one corner of a triangle.
    """
    inner = np.flatnonzero(face >= 0)
    order = np.lexsort((direction[inner], tail[inner]))
    halfedges = inner[order].astype(INDEX)
    ptr = np.zeros(n_vertices + 1, dtype=INDEX)
    np.cumsum(np.bincount(tail[halfedges], minlength=n_vertices), out=ptr[1:])
    return ptr, halfedges, direction[halfedges]


def wedge_of(ptr, starts, v, phi, theta):
    """``(k, offset)``: the wedge of vertex ``v`` holding direction ``phi``, and ``phi`` minus its start.

    A direction before the first signpost of an interior vertex belongs to
    the last wedge, which wraps around through ``theta``.
    """
    k = find_wedges(ptr, starts, v, phi)
    offset = phi - starts[k]
    wrap = offset < 0
    if wrap.any():
        k = np.where(wrap, ptr[v + 1] - 1, k)
        offset = np.where(wrap, phi + theta - starts[k], offset)
    return k, offset


def find_wedges(ptr, starts, v, phi):
    """Index into the wedge table of the wedge of vertex ``v`` holding direction ``phi`` (binary search)."""
    lo = ptr[v].copy()
    hi = ptr[v + 1] - 1
    while True:
        open_ = lo < hi
        if not open_.any():
            return lo
        mid = (lo + hi + 1) // 2
        ok = open_ & (starts[np.minimum(mid, starts.size - 1)] <= phi)
        lo = np.where(ok, mid, lo)
        hi = np.where(open_ & ~ok, mid - 1, hi)


# ------------------------------------------------------------------------------ straight-line walks

class _Faces:
    """What a walk needs of a triangulation: layouts, sides, the slot of a halfedge, its face."""

    def layout(self, f):            # (n, 3, 2)
        raise NotImplementedError

    def side(self, f, i):           # halfedge from corner i to corner i + 1 of face f
        raise NotImplementedError

    def slot(self, h):              # i such that side(face(h), i) == h
        raise NotImplementedError

    def face_of(self, h):
        raise NotImplementedError


def walk(faces: _Faces, face, bary, vec):
    """Trace straight lines across triangles, unfolding each into the next.

    Parameters
    ----------
    faces : _Faces
    face : (n,) int
        Start triangles.
    bary : (n, 3) float
        Start points in barycentric coordinates of their triangles.
    vec : (n, 2) float
        Displacements in the start triangles' layouts (their length is the distance to go).

    Returns
    -------
    face, bary : (n,), (n, 3)
        End points.
    direction : (n, 2)
        Unit direction of travel at the end point, in its triangle's layout.
    hit : (n,) int
        The halfedge through which a walk left the surface (-1 if none); it
        then ends on that boundary edge.
    """
    n = face.size
    face = np.array(face, dtype=INDEX)
    bary = np.array(bary, dtype=float).reshape(n, 3)
    length = np.sqrt(vec[:, 0] ** 2 + vec[:, 1] ** 2)
    direction = _unit(np.array(vec, dtype=float).reshape(n, 2))
    hit = np.full(n, -1, dtype=INDEX)
    remaining = length.copy()
    active = np.flatnonzero(length > 0)
    rows = np.arange(n)
    entered = np.full(n, -1, dtype=INDEX)        # corner opposite the side a walk came in through

    for _ in range(MAX_TRACE_STEPS):
        if not active.size:
            break
        F = face[active]
        P = faces.layout(F)
        d = direction[active]
        b = bary[active]
        e1, e2 = P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]
        det = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
        flat = ~(det > FLAT_TRIANGLE * (e1 * e1).sum(axis=1))
        if flat.any():
            # a zero-area (input) triangle cannot be unfolded: the walk ends where it entered it
            active, F, P, d, b, e1, e2, det = (x[~flat] for x in (active, F, P, d, b, e1, e2, det))
            if not active.size:
                break
        db1 = (d[:, 0] * e2[:, 1] - d[:, 1] * e2[:, 0]) / det
        db2 = (e1[:, 0] * d[:, 1] - e1[:, 1] * d[:, 0]) / det
        db = np.stack([-db1 - db2, db1, db2], axis=1)
        # a side is an exit only if the walk moves away from it (not along it: rounding would leave
        # through an edge the walk runs on, e.g. a boundary edge, at once)
        leaving = db < -WALK_PARALLEL * np.abs(db).max(axis=1, keepdims=True)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.where(leaving, np.maximum(b, 0.0) / -db, np.inf)
        r = rows[:active.size]
        came = entered[active]
        back = came >= 0
        s[r[back], came[back]] = np.inf          # never straight back out (a walk along an edge would bounce)
        exit_corner = np.argmin(s, axis=1)
        s_exit = s[r, exit_corner]
        ends = s_exit >= remaining[active]
        # walks that end in this triangle
        done = active[ends]
        bary[done] = b[ends] + remaining[done, None] * db[ends]
        # the others cross the side opposite their exit corner
        go = ~ends
        moving = active[go]
        if not moving.size:
            break
        i = exit_corner[go]
        b_edge = b[go] + s_exit[go, None] * db[go]
        b_edge[r[:moving.size], i] = 0.0
        remaining[moving] -= s_exit[go]
        h = faces.side(F[go], (i + 1) % 3)
        twin = h ^ 1
        G = faces.face_of(twin)
        out = G < 0
        if out.any():                                           # left through a boundary edge
            stopped = moving[out]
            hit[stopped] = h[out]
            bary[stopped] = b_edge[out]
            remaining[stopped] = 0.0
        stay = ~out
        moving, i, b_edge, h, twin, G = moving[stay], i[stay], b_edge[stay], h[stay], twin[stay], G[stay]
        Pf = P[go][stay]
        j = faces.slot(twin)
        m = moving.size
        rm = rows[:m]
        new_b = np.zeros((m, 3))
        new_b[rm, j] = b_edge[rm, (i + 2) % 3]
        new_b[rm, (j + 1) % 3] = b_edge[rm, (i + 1) % 3]
        # the direction keeps its components along and across the shared edge (unfolding)
        e_f = _unit(Pf[rm, (i + 2) % 3] - Pf[rm, (i + 1) % 3])
        d = direction[moving]
        along = (d * e_f).sum(axis=1)
        across = (d * _rot90(e_f)).sum(axis=1)
        Pg = faces.layout(G)
        e_g = _unit(Pg[rm, (j + 1) % 3] - Pg[rm, j])
        direction[moving] = -along[:, None] * e_g - across[:, None] * _rot90(e_g)
        face[moving] = G
        bary[moving] = new_b
        entered[moving] = (j + 2) % 3
        active = moving
    bary = np.clip(bary, 0.0, None)
    total = bary.sum(axis=1, keepdims=True)
    bary /= np.where(total > 0, total, 1.0)
    return face, bary, direction, hit


class InputSurface(_Faces):
    """The input mesh as walks see it: face layouts from the true edge lengths, and its vertices' wedges."""

    def __init__(self, mesh):
        self.fv = np.asarray(mesh.fv_indices(), dtype=INDEX)
        self.fh = np.asarray(mesh.fh_indices(), dtype=INDEX)
        nxt = np.asarray(mesh.halfedge_next, dtype=INDEX)
        self.face = np.asarray(mesh.halfedge_face, dtype=INDEX)
        tail = np.asarray(mesh.halfedge_tail, dtype=INDEX)
        self.positions = np.asarray(mesh.positions, dtype=float)
        d = self.positions.take(tail[1::2], axis=0) - self.positions.take(tail[0::2], axis=0)
        self.edge_length = np.sqrt(np.einsum("ij,ij->i", d, d))         # (E,): once per edge
        l0, l1, l2 = (self.edge_length[self.fh[:, i] >> 1] for i in range(3))
        self.P = layouts(l0, l1, l2)
        angles, four = corner_angles(l0, l1, l2)
        # the cotangent opposite every side, for the first Delaunay test: (l^2 + l'^2 - l_opp^2) / 4 A
        with np.errstate(divide="ignore", invalid="ignore"):
            self.side_cot = np.stack([(l1 * l1 + l2 * l2 - l0 * l0) / four, (l2 * l2 + l0 * l0 - l1 * l1) / four,
                                      (l0 * l0 + l1 * l1 - l2 * l2) / four])
        H = nxt.size
        self.slot_of = np.zeros(H, dtype=INDEX)
        self.heading = np.zeros(H)
        corner = np.zeros(H)
        for i in range(3):
            h = self.fh[:, i]
            self.slot_of[h] = i
            self.heading[h] = _heading(self.P[:, (i + 1) % 3] - self.P[:, i])
            corner[h] = angles[i]
        direction, self.angle_sum, rank = fan_directions(nxt, self.face, tail, mesh.n_vertices, corner)
        self.ptr, self.wedge_halfedge, self.wedge_start = wedge_table_from_ranks(tail, rank, direction,
                                                                                 mesh.n_vertices)
        self.direction = direction
        self.boundary = np.zeros(mesh.n_vertices, dtype=bool)
        self.boundary[tail[self.face < 0]] = True

    def layout(self, f):
        return self.P[f]

    def side(self, f, i):
        return self.fh[f, i]

    def slot(self, h):
        return self.slot_of[h]

    def face_of(self, h):
        return self.face[h]

    def start_at_vertices(self, v, phi):
        """``(face, bary, direction)`` of walks leaving input vertices ``v`` at angles ``phi`` (input metric)."""
        theta = self.angle_sum[v]
        phi = np.where(self.boundary[v], np.clip(phi, 0.0, theta), np.mod(phi, np.where(theta > 0, theta, 1.0)))
        k, offset = wedge_of(self.ptr, self.wedge_start, v, phi, theta)
        h = self.wedge_halfedge[k]
        f = self.face[h]
        slot = self.slot_of[h]
        bary = np.zeros((v.size, 3))
        bary[np.arange(v.size), slot] = 1.0
        angle = self.heading[h] + offset
        return f, bary, np.stack([np.cos(angle), np.sin(angle)], axis=1)

    def points(self, f, bary):
        """(n, 3) positions in space of points given by input face and barycentric coordinates."""
        return np.einsum("ni,nij->nj", bary, self.positions[self.fv[f]])


# ------------------------------------------------------------------------------ the working triangulation

class _Growable:
    """Arrays that grow by doubling: ``self.<name>`` is the buffer; counts say how much is used."""

    def _grow(self, names, needed):
        for name in names:
            a = getattr(self, name)
            if a.shape[0] < needed:
                size = max(needed, 2 * a.shape[0], 16)
                b = np.zeros((size,) + a.shape[1:], dtype=a.dtype)
                b[:a.shape[0]] = a
                setattr(self, name, b)


class Triangulation(_Growable, _Faces):
    """The intrinsic triangulation being refined: halfedge arrays, lengths, signposts, vertex locations.

    Halfedge ``h`` of edge ``h >> 1``; ``nxt``, ``tail``, ``face`` (-1 on the
    boundary, whose halfedges' ``nxt`` is not kept), ``direction`` (the
    signpost); per edge ``length``; per face ``fh`` (its first halfedge);
    per vertex ``angle_sum``, ``boundary``, ``sharp`` and, for inserted
    vertices, ``loc_face``, ``loc_bary`` (on the input surface) and
    ``frame`` (the heading, in ``loc_face``'s layout, of direction 0). A
    boundary halfedge whose twin is in a face also knows the input boundary
    halfedge it lies on, ``bnd_input``, and the parameters ``bnd_t0, bnd_t1``
    of its ends along it.
    """

    def __init__(self, mesh, surface: InputSurface, epsilon: float):
        self.surface = surface
        nxt = np.array(mesh.halfedge_next, dtype=INDEX)
        self.nH = nxt.size
        self.nE = self.nH // 2
        self.nF = mesh.n_faces
        self.nV = self.n_input = mesh.n_vertices
        self.nxt = nxt
        self.tail = np.array(mesh.halfedge_tail, dtype=INDEX)
        self.face = np.array(mesh.halfedge_face, dtype=INDEX)
        self.nxt[self.face < 0] = -1
        self.fh = np.array(surface.fh[:, 0], dtype=INDEX)
        self.length = surface.edge_length + epsilon
        self.length[(self.face[0::2] < 0) & (self.face[1::2] < 0)] = 0.0
        if epsilon == 0:
            self.direction = surface.direction.copy()
            self.angle_sum = surface.angle_sum.copy()
        else:                                                 # the mollified metric's own angles
            h0 = self.fh[:self.nF]
            h1 = self.nxt[h0]
            h2 = self.nxt[h1]
            angles, _ = corner_angles(self.length[h0 >> 1], self.length[h1 >> 1], self.length[h2 >> 1])
            corner = np.zeros(self.nH)
            corner[h0], corner[h1], corner[h2] = angles
            self.direction, self.angle_sum, _ = fan_directions(self.nxt, self.face, self.tail, self.nV, corner)
        self.boundary = surface.boundary.copy()
        self.has_boundary = bool((self.face < 0).any())
        self.sharp = (self.angle_sum < SHARP_ANGLE_SUM) & (self.angle_sum > 0)
        self.loc_face = np.full(self.nV, -1, dtype=INDEX)
        self.loc_bary = np.zeros((self.nV, 3))
        self.frame = np.zeros(self.nV)
        ids = np.arange(self.nH, dtype=INDEX)
        on_input_boundary = (self.face >= 0) & (self.face[ids ^ 1] < 0)
        self.bnd_input = np.where(on_input_boundary, ids, -1)
        self.bnd_t0 = np.zeros(self.nH)
        self.bnd_t1 = np.ones(self.nH)
        self.touched = np.ones(self.nF, dtype=bool)            # faces whose quality is to be checked

    # --------------------------------------------------------------- sizes
    def reserve(self, n_vertices, n_edges, n_faces):
        self._grow(("angle_sum", "boundary", "sharp", "loc_face", "loc_bary", "frame"), self.nV + n_vertices)
        self._grow(("length",), self.nE + n_edges)
        self._grow(("nxt", "tail", "face", "direction", "bnd_input", "bnd_t0", "bnd_t1"),
                   2 * (self.nE + n_edges))
        self._grow(("fh", "touched"), self.nF + n_faces)

    # --------------------------------------------------------------- what walks need
    def sides_of(self, f):
        h0 = self.fh[f]
        h1 = self.nxt[h0]
        return h0, h1, self.nxt[h1]

    def side_lengths(self, f):
        h0, h1, h2 = self.sides_of(f)
        return self.length[h0 >> 1], self.length[h1 >> 1], self.length[h2 >> 1]

    def layout(self, f):
        return layouts(*self.side_lengths(f))

    def side(self, f, i):
        h = self.fh[f]
        h = np.where(i >= 1, self.nxt[h], h)
        return np.where(i >= 2, self.nxt[h], h)

    def slot(self, h):
        h0 = self.fh[self.face[h]]
        return np.where(h == h0, 0, np.where(h == self.nxt[h0], 1, 2))

    def face_of(self, h):
        return self.face[h]

    def wrap(self, angle, v):
        """Angles at vertices ``v`` brought into ``[0, Theta)`` (interior) or ``[0, Theta]`` (boundary)."""
        theta = self.angle_sum[v]
        return np.where(self.boundary[v], np.clip(angle, 0.0, theta), np.mod(angle, theta))

    # --------------------------------------------------------------- tracing on the input surface
    def trace_on_input(self, v, phi, distance):
        """Walk on the input surface from vertices ``v`` (any kind) at signpost angles ``phi``.

        Returns ``(face, bary, direction)`` of the end points (``direction``:
        the unit direction of arrival, in the end face's layout).
        """
        s = self.surface
        n = v.size
        face = np.empty(n, dtype=INDEX)
        bary = np.empty((n, 3))
        heading = np.empty((n, 2))
        inp = v < self.n_input
        if inp.any():
            vi = v[inp]
            scale = s.angle_sum[vi] / np.where(self.angle_sum[vi] > 0, self.angle_sum[vi], 1.0)
            face[inp], bary[inp], heading[inp] = s.start_at_vertices(vi, phi[inp] * scale)
        new = ~inp
        if new.any():
            vn = v[new]
            face[new] = self.loc_face[vn]
            bary[new] = self.loc_bary[vn]
            angle = phi[new] + self.frame[vn]
            heading[new] = np.stack([np.cos(angle), np.sin(angle)], axis=1)
        f, b, d, _ = walk(s, face, bary, heading * distance[:, None])
        return f, b, d

    # --------------------------------------------------------------- quality
    def bad_faces(self, faces, bound, max_radius=math.inf):
        """``(bad, priority)``: the faces among ``faces`` to refine, and their circumradii.

        A face is bad if it has a corner below ``bound`` (radians) or a
        circumradius above ``max_radius``, and no corner at a sharp vertex.
        """
        h0, h1, h2 = self.sides_of(faces)
        l0, l1, l2 = self.length[h0 >> 1], self.length[h1 >> 1], self.length[h2 >> 1]
        s0, s1, s2 = l0 * l0, l1 * l1, l2 * l2
        # angle < bound  <=>  cos(angle) > cos(bound): cos at c_i from the law of cosines, no arctan
        limit = math.cos(bound * (1.0 - ANGLE_SLACK))
        small = np.stack([s0 + s2 - s1 > 2.0 * limit * l0 * l2, s0 + s1 - s2 > 2.0 * limit * l0 * l1,
                          s1 + s2 - s0 > 2.0 * limit * l1 * l2])
        four = four_areas(l0, l1, l2)
        corners = np.stack([self.tail[h0], self.tail[h1], self.tail[h2]])
        # a corner of degree one (both its sides are one loop edge) cannot get a larger angle
        degree_one = np.stack([h2 == (h0 ^ 1), h0 == (h1 ^ 1), h1 == (h2 ^ 1)])
        small &= ~degree_one
        protected = self.sharp[corners].any(axis=0)
        with np.errstate(divide="ignore", invalid="ignore"):
            radius = l0 * l1 * l2 / four
        bad = (small.any(axis=0) | (radius > max_radius)) & ~protected & (four > 0)
        return faces[bad], radius[bad]

    def encroached_boundary(self, faces):
        """Interior halfedges of ``faces`` on a boundary edge with an obtuse angle opposite (not at a sharp vertex)."""
        h0, h1, h2 = self.sides_of(faces)
        on_boundary = (self.face[h0 ^ 1] < 0) | (self.face[h1 ^ 1] < 0) | (self.face[h2 ^ 1] < 0)
        if not on_boundary.any():
            return np.zeros(0, dtype=INDEX)
        h0, h1, h2 = h0[on_boundary], h1[on_boundary], h2[on_boundary]
        l0, l1, l2 = self.length[h0 >> 1], self.length[h1 >> 1], self.length[h2 >> 1]
        found = []
        # obtuse opposite: cos < -sin(OBTUSE_SLACK), i.e. b^2 + c^2 - a^2 < -2 b c sin(slack)
        slack = 2.0 * math.sin(OBTUSE_SLACK)
        for h, a, b, c in ((h0, l0, l1, l2), (h1, l1, l2, l0), (h2, l2, l0, l1)):
            candidate = (self.face[h ^ 1] < 0) & (b * b + c * c - a * a < -slack * b * c)
            candidate &= ~(self.sharp[self.tail[h]] | self.sharp[self.tail[h ^ 1]])
            found.append(h[candidate])
        return np.concatenate(found)

    # --------------------------------------------------------------- insertions
    def split_faces(self, F, q):
        """Insert a vertex at layout position ``q`` (n, 2) inside each face ``F`` (distinct): 1 -> 3 triangles."""
        n = F.size
        self.reserve(n, 3 * n, 2 * n)
        h0, h1, h2 = self.sides_of(F)
        a, b, c = self.tail[h0], self.tail[h1], self.tail[h2]
        P = layouts(self.length[h0 >> 1], self.length[h1 >> 1], self.length[h2 >> 1])
        p = self.nV + np.arange(n, dtype=INDEX)
        ea = self.nE + np.arange(n, dtype=INDEX)
        eb, ec = ea + n, ea + 2 * n
        f1 = self.nF + np.arange(n, dtype=INDEX)
        f2 = f1 + n
        self.nV += n
        self.nE += 3 * n
        self.nH = 2 * self.nE
        self.nF += 2 * n
        xa, pa, xb, pb, xc, pc = 2 * ea, 2 * ea + 1, 2 * eb, 2 * eb + 1, 2 * ec, 2 * ec + 1
        self.length[ea] = np.linalg.norm(q - P[:, 0], axis=1)
        self.length[eb] = np.linalg.norm(q - P[:, 1], axis=1)
        self.length[ec] = np.linalg.norm(q - P[:, 2], axis=1)
        self.tail[xa], self.tail[xb], self.tail[xc] = a, b, c
        self.tail[pa] = self.tail[pb] = self.tail[pc] = p
        # f = (h0, b->p, p->a), f1 = (h1, c->p, p->b), f2 = (h2, a->p, p->c)
        for first, second, third, f in ((h0, xb, pa, F), (h1, xc, pb, f1), (h2, xa, pc, f2)):
            self.nxt[first], self.nxt[second], self.nxt[third] = second, third, first
            self.face[first] = self.face[second] = self.face[third] = f
            self.fh[f] = first
        self.touched[F] = True
        self.touched[f1] = True
        self.touched[f2] = True
        # signposts of the spokes from the old corners: the corner's side plus the angle to the new vertex
        self.direction[xa] = self.wrap(self.direction[h0] + _ccw_angle(P[:, 1] - P[:, 0], q - P[:, 0]), a)
        self.direction[xb] = self.wrap(self.direction[h1] + _ccw_angle(P[:, 2] - P[:, 1], q - P[:, 1]), b)
        self.direction[xc] = self.wrap(self.direction[h2] + _ccw_angle(P[:, 0] - P[:, 2], q - P[:, 2]), c)
        self.angle_sum[p] = TWO_PI
        self.boundary[p] = False
        self.sharp[p] = False
        self.bnd_input[[xa, pa, xb, pb, xc, pc]] = -1
        # the new vertex's location: walk the input surface along the spoke from the nearest corner
        rel = np.stack([_heading(P[:, k] - q) for k in range(3)], axis=1)        # headings of p -> a, b, c
        dist = np.stack([self.length[ea], self.length[eb], self.length[ec]], axis=1)
        k = np.argmin(dist, axis=1)
        rows = np.arange(n)
        spoke = np.stack([xa, xb, xc], axis=1)[rows, k]
        corner = np.stack([a, b, c], axis=1)[rows, k]
        self._place(p, corner, spoke, dist[rows, k], rel - rel[rows, k][:, None], np.stack([pa, pb, pc], axis=1))
        return p

    def _place(self, p, corner, spoke, distance, relative, outgoing):
        """Locate new interior vertices ``p`` by walking ``spoke`` (corner -> p) on the input surface.

        ``relative`` (n, k): the angles of ``outgoing`` (n, k) (p's halfedges)
        measured counter-clockwise from the halfedge back along the spoke.
        """
        f, b, d = self.trace_on_input(corner, self.direction[spoke], distance)
        self.loc_face[p] = f
        self.loc_bary[p] = b
        self.frame[p] = 0.0
        back = _heading(-d)                                     # p -> corner, in the end face's layout
        self.direction[outgoing] = np.mod(back[:, None] + relative, TWO_PI)

    def split_edges(self, h, s):
        """Insert a vertex on the edges of the interior halfedges ``h`` (distinct faces), at ``s`` from ``tail(h)``.

        Two triangles become four (one becomes two on a boundary edge). On a
        boundary edge the new vertex lies on the input boundary edge, between
        the locations of the edge's ends.
        """
        n = h.size
        t = h ^ 1
        inner = self.face[t] >= 0
        m = int(inner.sum())
        self.reserve(n, 2 * n + m, n + m)
        hb1 = self.nxt[h]
        hb2 = self.nxt[hb1]
        b, c = self.tail[hb1], self.tail[hb2]
        l = self.length[h >> 1]
        P = layouts(l, self.length[hb1 >> 1], self.length[hb2 >> 1])       # a, b, c
        q = np.stack([s * l, np.zeros(n)], axis=1)
        p = self.nV + np.arange(n, dtype=INDEX)
        en = self.nE + np.arange(n, dtype=INDEX)                            # p - b
        ec = en + n                                                         # c - p
        ed = np.full(n, -1, dtype=INDEX)
        ed[inner] = self.nE + 2 * n + np.arange(m, dtype=INDEX)             # d - p
        f = self.face[h]
        f_new = self.nF + np.arange(n, dtype=INDEX)
        g_new = np.full(n, -1, dtype=INDEX)
        g_new[inner] = self.nF + n + np.arange(m, dtype=INDEX)
        self.nV += n
        self.nE += 2 * n + m
        self.nH = 2 * self.nE
        self.nF += n + m
        pb, bp, cp, pc = 2 * en, 2 * en + 1, 2 * ec, 2 * ec + 1
        old_t_direction = self.direction[t]
        # side f: (h: a->p, p->c, hb2: c->a) and f_new: (p->b, hb1: b->c, c->p)
        self.length[h >> 1] = s * l
        self.length[en] = (1.0 - s) * l
        self.length[ec] = np.linalg.norm(P[:, 2] - q, axis=1)
        self.tail[t], self.tail[pb], self.tail[bp], self.tail[cp], self.tail[pc] = p, p, b, c, p
        self.nxt[h], self.nxt[pc], self.nxt[hb2] = pc, hb2, h
        self.nxt[pb], self.nxt[hb1], self.nxt[cp] = hb1, cp, pb
        self.face[pc] = f
        self.face[pb] = self.face[hb1] = self.face[cp] = f_new
        self.fh[f] = h
        self.fh[f_new] = pb
        self.touched[f] = True
        self.touched[f_new] = True
        self.direction[cp] = self.wrap(self.direction[hb2] + _ccw_angle(P[:, 0] - P[:, 2], q - P[:, 2]), c)
        self.direction[bp] = old_t_direction                                  # b -> p goes where b -> a went
        self.angle_sum[p] = TWO_PI
        self.sharp[p] = False
        self.boundary[p] = ~inner
        self.bnd_input[[pb, bp, cp, pc]] = -1
        psi_c = _heading(P[:, 2] - q)                                         # p -> c, from p -> b (heading 0)
        # side g: (t: p->a, a->d, d->p) and g_new: (b->p, p->d, t2: d->b)
        hi = h[inner]
        ti, t1 = t[inner], self.nxt[t[inner]]
        t2 = self.nxt[t1]
        d = self.tail[t2]
        ei = ed[inner]
        dp, pd = 2 * ei, 2 * ei + 1
        li = l[inner]
        si = s[inner]
        Q = layouts(li, self.length[t1 >> 1], self.length[t2 >> 1])          # b, a, d
        qg = np.stack([(1.0 - si) * li, np.zeros(m)], axis=1)
        self.length[ei] = np.linalg.norm(Q[:, 2] - qg, axis=1)
        self.tail[dp], self.tail[pd] = d, p[inner]
        g, gi_new = self.face[ti], g_new[inner]
        bpi = bp[inner]
        self.nxt[ti], self.nxt[t1], self.nxt[dp] = t1, dp, ti
        self.nxt[bpi], self.nxt[pd], self.nxt[t2] = pd, t2, bpi
        self.face[dp] = g
        self.face[bpi] = self.face[pd] = self.face[t2] = gi_new
        self.fh[g] = ti
        self.fh[gi_new] = bpi
        self.touched[g] = True
        self.touched[gi_new] = True
        self.direction[dp] = self.wrap(self.direction[t2] + _ccw_angle(Q[:, 0] - Q[:, 2], qg - Q[:, 2]), d)
        self.bnd_input[[dp, pd]] = -1
        # interior vertices: located by walking from the nearer end of the split edge
        if m:
            pi = p[inner]
            relative = np.stack([np.zeros(m), psi_c[inner], np.full(m, math.pi),
                                 math.pi + _heading(Q[:, 2] - qg)], axis=1)   # p->b, p->c, p->a, p->d
            outgoing = np.stack([pb[inner], pc[inner], ti, pd], axis=1)
            from_a = si <= 0.5
            corner = np.where(from_a, self.tail[hi], b[inner])
            spoke = np.where(from_a, hi, bpi)
            dist = np.where(from_a, si, 1.0 - si) * li
            relative = relative - np.where(from_a, math.pi, 0.0)[:, None]      # measured from p -> corner
            self._place(pi, corner, spoke, dist, relative, outgoing)
        # boundary vertices: on the input boundary edge, at the parameter between the edge's ends
        out = ~inner
        if out.any():
            hb, pbo, po = h[out], pb[out], p[out]
            so = s[out]
            H_in = self.bnd_input[hb]
            t0, t1_ = self.bnd_t0[hb], self.bnd_t1[hb]
            tau = t0 + so * (t1_ - t0)
            self.bnd_input[pbo] = H_in
            self.bnd_t0[pbo], self.bnd_t1[pbo] = tau, t1_
            self.bnd_t1[hb] = tau
            self.face[t[out]] = -1
            self.face[bp[out]] = -1
            self.nxt[t[out]] = self.nxt[bp[out]] = -1
            surf = self.surface
            fin = surf.face[H_in]
            j = surf.slot_of[H_in]
            bary = np.zeros((out.sum(), 3))
            rows = np.arange(bary.shape[0])
            bary[rows, j] = 1.0 - tau
            bary[rows, (j + 1) % 3] = tau
            self.loc_face[po] = fin
            self.loc_bary[po] = bary
            self.frame[po] = surf.heading[H_in]                                # direction 0: along the boundary
            self.angle_sum[po] = math.pi
            self.direction[pbo] = 0.0
            self.direction[pc[out]] = psi_c[out]
            self.direction[t[out]] = math.pi
        return p

    # --------------------------------------------------------------- flips
    def flip_to_delaunay(self, edges, tolerance):
        """Flip non-Delaunay interior edges among ``edges`` (and those they affect) until none is left.

        Vectorized rounds of flips no two of which share a triangle; the
        signposts of the flipped edges come from their clockwise neighbours.
        Returns the number of flips.
        """
        n_flips = 0
        unowned = np.iinfo(INDEX).max
        owner = np.full(self.nF, unowned, dtype=INDEX)
        slot = np.empty(self.nE, dtype=INDEX)

        def distinct(e):                      # the distinct edges of e (each one's last copy), no sort
            slot[e] = np.arange(e.size)
            return e[slot[e] == np.arange(e.size)]
        active = distinct(np.asarray(edges, dtype=INDEX))
        while active.size:
            a0 = 2 * active
            b0 = a0 + 1
            fa, fb = self.face[a0], self.face[b0]
            inner = (fa >= 0) & (fb >= 0) & (fa != fb)          # (an edge inside one triangle cannot flip)
            active, a0, b0 = active[inner], a0[inner], b0[inner]
            if not active.size:
                break
            a1, b1 = self.nxt[a0], self.nxt[b0]
            a2, b2 = self.nxt[a1], self.nxt[b1]
            L = self.length
            l0 = L[active]
            la1, la2, lb1, lb2 = L[a1 >> 1], L[a2 >> 1], L[b1 >> 1], L[b2 >> 1]
            four_a, four_b = four_areas(l0, la1, la2), four_areas(l0, lb1, lb2)
            with np.errstate(divide="ignore", invalid="ignore"):
                cot_sum = ((la1 * la1 + la2 * la2 - l0 * l0) / four_a + (lb1 * lb1 + lb2 * lb2 - l0 * l0) / four_b)
            flip = cot_sum < -tolerance
            active = active[flip]
            if not active.size:
                break
            fa, fb = self.face[2 * active], self.face[2 * active + 1]
            np.minimum.at(owner, fa, active)
            np.minimum.at(owner, fb, active)
            chosen = (owner[fa] == active) & (owner[fb] == active)
            owner[fa] = unowned
            owner[fb] = unowned
            outer = self._flip(active[chosen])
            n_flips += int(chosen.sum())
            active = distinct(np.concatenate([active[~chosen], outer]))
        return n_flips

    def _flip(self, edges):
        """Flip independent interior edges (lengths, connectivity, signposts); returns the quads' outer edges."""
        a0 = 2 * edges
        b0 = a0 + 1
        nxt, tail, face, L = self.nxt, self.tail, self.face, self.length
        a1, b1 = nxt[a0], nxt[b0]
        a2, b2 = nxt[a1], nxt[b1]
        fa, fb = face[a0], face[b0]
        l0 = L[edges]
        la1, la2, lb1, lb2 = L[a1 >> 1], L[a2 >> 1], L[b1 >> 1], L[b2 >> 1]
        # quad laid out with tail(a0) at the origin, tip(a0) on the x axis, k above and m below
        with np.errstate(divide="ignore", invalid="ignore"):
            half_inverse = 0.5 / l0
        xk = (l0 * l0 + la2 * la2 - la1 * la1) * half_inverse
        yk = np.sqrt(np.maximum(la2 * la2 - xk * xk, 0.0))
        xm = (l0 * l0 + lb1 * lb1 - lb2 * lb2) * half_inverse
        ym = np.sqrt(np.maximum(lb1 * lb1 - xm * xm, 0.0))
        l_new = np.hypot(xk - xm, yk + ym)
        k, m = tail[a2], tail[b2]
        # a0: m -> k in fa = (a0, a2, b1); b0: k -> m in fb = (b0, b2, a1)
        angle_m = np.arctan2(four_areas(l_new, lb2, la1), l_new * l_new + lb2 * lb2 - la1 * la1)
        angle_k = np.arctan2(four_areas(l_new, la2, lb1), l_new * l_new + la2 * la2 - lb1 * lb1)
        self.direction[a0] = self.wrap(self.direction[b2] + angle_m, m)
        self.direction[b0] = self.wrap(self.direction[a2] + angle_k, k)
        L[edges] = l_new
        tail[a0] = m
        tail[b0] = k
        nxt[a0], nxt[a2], nxt[b1] = a2, b1, a0
        nxt[b0], nxt[b2], nxt[a1] = b2, a1, b0
        face[a1] = fb
        face[b1] = fa
        self.fh[fa] = a0
        self.fh[fb] = b0
        self.touched[fa] = True
        self.touched[fb] = True
        return np.concatenate([a1 >> 1, a2 >> 1, b1 >> 1, b2 >> 1])

    # --------------------------------------------------------------- the refinement rounds
    def circumcentres(self, faces):
        """Trace from the barycentres of ``faces`` to their circumcentres: ``(face, bary, hit)``."""
        P = self.layout(faces)
        x1, x2, y2 = P[:, 1, 0], P[:, 2, 0], P[:, 2, 1]
        centre = np.stack([0.5 * x1, (x2 * x2 + y2 * y2 - x1 * x2) / (2.0 * y2)], axis=1)
        start = P.mean(axis=1)
        bary = np.full((faces.size, 3), 1.0 / 3.0)
        f, b, _, hit = walk(self, faces, bary, centre - start)
        return f, b, hit

    def encroaching(self, faces, q):
        """(n,) the boundary edge (its interior halfedge) whose diametral circle holds ``q``, or -1.

        ``q`` (n, 2): points in the layouts of ``faces``. The boundary sides
        of each face and of its three neighbours (unfolded into its layout)
        are tested: the point is inside the circle on a side ``u w`` when
        the angle ``u q w`` is obtuse, ``(u - q) . (w - q) < 0``. Of several,
        the one seen under the largest angle.
        """
        n = faces.size
        best = np.full(n, -1, dtype=INDEX)
        if not self.has_boundary:
            return best
        P = self.layout(faces)
        rows = np.arange(n)
        best_cos = np.zeros(n)

        def test(h, u, w):
            nonlocal best, best_cos
            du, dw = u - q, w - q
            norm = np.sqrt((du * du).sum(axis=1) * (dw * dw).sum(axis=1))
            with np.errstate(divide="ignore", invalid="ignore"):
                cos = (du * dw).sum(axis=1) / norm
            take = (self.face[h ^ 1] < 0) & (cos < -OBTUSE_SLACK) & (cos < best_cos)
            best = np.where(take, h, best)
            best_cos = np.where(take, cos, best_cos)

        for i in range(3):
            h = self.side(faces, np.full(n, i))
            u, w = P[rows, i], P[rows, (i + 1) % 3]
            test(h, u, w)
            t = h ^ 1
            inner = self.face[t] >= 0
            if not inner.any():
                continue
            t1 = np.where(inner, self.nxt[np.where(inner, t, 0)], 0)
            t2 = np.where(inner, self.nxt[t1], 0)
            l_uw = self.length[h >> 1]
            l_ux, l_wx = self.length[t1 >> 1], self.length[t2 >> 1]     # t: w -> u, t1: u -> x, t2: x -> w
            e = _unit(w - u)
            with np.errstate(divide="ignore", invalid="ignore"):
                a = (l_uw * l_uw + l_ux * l_ux - l_wx * l_wx) / (2.0 * l_uw)
            height = np.sqrt(np.maximum(l_ux * l_ux - a * a, 0.0))
            x = u + a[:, None] * e - height[:, None] * _rot90(e)          # across the side, outside the face
            test(np.where(inner, t1, h), u, x)
            test(np.where(inner, t2, h), x, w)
        return best

    def neighbours(self, f):
        """(n, 3) the faces across the three sides of faces ``f`` (-1 across a boundary)."""
        h0, h1, h2 = self.sides_of(f)
        return np.stack([self.face[h0 ^ 1], self.face[h1 ^ 1], self.face[h2 ^ 1]], axis=1)


class Refined:
    """Plain result of :func:`refine`: the final arrays and counts (read by :mod:`halfedge.intrinsic`)."""

    def __init__(self, tri: Triangulation, n_flips, n_insertions, n_boundary_splits, n_rounds, n_left, cap_hit):
        nV, nE, nF = tri.nV, tri.nE, tri.nF
        self.n_vertices, self.n_input_vertices = nV, tri.n_input
        self.nxt = tri.nxt[:2 * nE].copy()
        self.tail = tri.tail[:2 * nE].copy()
        self.face = tri.face[:2 * nE].copy()
        self.length = tri.length[:nE].copy()
        self.face_halfedge = tri.fh[:nF].copy()
        self.direction = tri.direction[:2 * nE].copy()
        self.angle_sum = tri.angle_sum[:nV].copy()
        self.inserted_faces = tri.loc_face[tri.n_input:nV].copy()
        self.inserted_barycentric = tri.loc_bary[tri.n_input:nV].copy()
        self.inserted_frame = tri.frame[tri.n_input:nV].copy()
        self.boundary = tri.boundary[:nV].copy()
        self.sharp = tri.sharp[:nV].copy()
        self.n_flips, self.n_insertions, self.n_boundary_splits = n_flips, n_insertions, n_boundary_splits
        self.n_rounds, self.n_left, self.cap_hit = n_rounds, n_left, cap_hit


def refine(mesh, epsilon: float, min_angle_degrees: float, max_insertions: int, tolerance: float,
           progress=None, max_radius: float = math.inf) -> Refined:
    """Flip to intrinsic Delaunay, then refine until no triangle (but those exempted) has an angle below the bound.

    Parameters
    ----------
    mesh : SurfaceMesh
        Triangle mesh (checked by the caller).
    epsilon : float
        Added to every edge length (intrinsic mollification; 0 for none).
    min_angle_degrees : float
        In (0, 30] (checked by the caller).
    max_insertions : int
        The cap on inserted vertices.
    tolerance : float
        Flip an interior edge when its cotan sum is below ``-tolerance``.
    progress : callable, optional
        ``progress(n_insertions)`` after every round.
    max_radius : float, optional
        Also refine triangles whose circumradius is larger (a size bound).

    Returns
    -------
    Refined

    Raises
    ------
    DegenerateGeometryError
        A triangle of the intrinsic Delaunay triangulation has zero area.
    """
    surface = InputSurface(mesh)
    tri = Triangulation(mesh, surface, epsilon)
    if epsilon == 0:                                  # the first test from the faces' cotangents: 1 area per face
        cot = np.zeros(tri.nH)
        for i in range(3):
            cot[surface.fh[:, i]] = surface.side_cot[i]
        with np.errstate(invalid="ignore"):
            first = np.flatnonzero(cot[0::2] + cot[1::2] < -tolerance)
    else:
        first = np.arange(tri.nE, dtype=INDEX)
    n_flips = tri.flip_to_delaunay(first, tolerance)
    all_faces = np.arange(tri.nF, dtype=INDEX)
    _, four = corner_angles(*tri.side_lengths(all_faces))
    if (four <= 0).any():
        from .errors import DegenerateGeometryError
        f = int(np.flatnonzero(four <= 0)[0])
        raise DegenerateGeometryError(
            f"refine_delaunay: intrinsic triangle {f} (vertices {tri.tail[list(tri.sides_of(np.array([f])))].ravel().tolist()}) "
            "has zero area: use mollify_factor > 0 (e.g. 1e-5)")
    bound = math.radians(min_angle_degrees)
    n_insertions = n_boundary_splits = n_rounds = 0
    pending = np.zeros(0, dtype=INDEX)          # faces of insertions that lost a conflict (not touched again)
    stuck = np.zeros(0, dtype=INDEX)            # bad faces whose circumcentre sits on a vertex
    cap_hit = False
    n_left = 0
    while True:
        touched = np.flatnonzero(tri.touched[:tri.nF])
        tri.touched[pending] = True
        check = np.flatnonzero(tri.touched[:tri.nF])          # touched or pending, each once
        tri.touched[:tri.nF] = False
        bad, radius = tri.bad_faces(check, bound, max_radius)
        if stuck.size:
            keep = ~np.isin(bad, stuck[~np.isin(stuck, touched)])
            bad, radius = bad[keep], radius[keep]
        encroached = tri.encroached_boundary(check)
        if not bad.size and not encroached.size:
            break
        if n_insertions >= max_insertions:
            cap_hit = True
            n_left = int(bad.size + encroached.size)
            break
        n_rounds += 1
        cand = _candidates(tri, bad, radius, encroached)
        if cand is None:
            break
        kind_edge, cand_face, cand_bary, cand_h, cand_s, priority, near_vertex = cand
        if near_vertex.size:
            stuck = np.unique(np.concatenate([stuck, near_vertex]))
        if not priority.size:
            break
        won, rank = _independent(tri, kind_edge, cand_face, cand_h, priority)
        chosen = np.flatnonzero(won)
        budget = max_insertions - n_insertions
        if chosen.size > budget:
            chosen = chosen[np.argsort(rank[chosen])[:budget]]
        lost = np.flatnonzero(~won)
        pending = np.where(kind_edge[lost], tri.face[np.maximum(cand_h[lost], 0)], cand_face[lost])
        pending = np.concatenate([pending, bad])          # bad faces stay candidates until touched or fixed
        # --- insert
        face_ins = chosen[~kind_edge[chosen]]
        edge_ins = chosen[kind_edge[chosen]]
        link = []
        if face_ins.size:
            F = cand_face[face_ins]
            q = np.einsum("ni,nij->nj", cand_bary[face_ins], tri.layout(F))
            h0, h1, h2 = tri.sides_of(F)
            link.append(np.concatenate([h0 >> 1, h1 >> 1, h2 >> 1]))
            tri.split_faces(F, q)
        if edge_ins.size:
            h = cand_h[edge_ins]
            hb1 = tri.nxt[h]
            inner = tri.face[h ^ 1] >= 0
            t1 = tri.nxt[(h ^ 1)[inner]]
            link.append(np.concatenate([hb1 >> 1, tri.nxt[hb1] >> 1, t1 >> 1, tri.nxt[t1] >> 1]))
            n_boundary_splits += int((~inner).sum())
            tri.split_edges(h, cand_s[edge_ins])
        n_insertions += chosen.size
        if link:
            n_flips += tri.flip_to_delaunay(np.concatenate(link), tolerance)
        if progress is not None:
            progress(n_insertions)
    return Refined(tri, n_flips, n_insertions, n_boundary_splits, n_rounds, n_left, cap_hit)


def _candidates(tri, bad, radius, encroached):
    """The round's insertions: ``(kind_edge, face, bary, halfedge, s, priority, near_vertex)``.

    A bad face's circumcentre goes into the face it lies in, or onto a side
    it lies on (within :data:`SNAP`), or, when its trace leaves through a
    boundary edge, onto that edge's midpoint (Chew); an encroached boundary
    edge is split at its midpoint, before anything else (priority inf).
    ``near_vertex``: bad faces whose circumcentre falls on a vertex (skipped).
    """
    n_bad = bad.size
    target_face, b, hit = tri.circumcentres(bad) if n_bad else (bad, np.zeros((0, 3)), bad)
    at_boundary = hit >= 0
    on_edge = at_boundary.copy()
    edge_h = np.where(at_boundary, hit, -1).astype(INDEX)
    edge_s = np.full(n_bad, 0.5)
    inside = ~at_boundary
    if inside.any():                                   # a circumcentre in a boundary edge's diametral circle
        idx = np.flatnonzero(inside)                   # splits that edge instead (Chew, Ruppert)
        q = np.einsum("ni,nij->nj", b[idx], tri.layout(target_face[idx]))
        enc = tri.encroaching(target_face[idx], q)
        hit_edge = enc >= 0
        edge_h[idx[hit_edge]] = enc[hit_edge]
        on_edge[idx[hit_edge]] = True
        inside[idx[hit_edge]] = False
    small = b < SNAP
    near = inside & (small.sum(axis=1) >= 2)
    snap = np.flatnonzero(inside & (small.sum(axis=1) == 1))
    if snap.size:                                      # on a side of its face: split that side
        corner = np.argmin(b[snap], axis=1)
        rows = np.arange(snap.size)
        h = tri.side(target_face[snap], (corner + 1) % 3)      # from corner + 1 to corner + 2
        w1, w2 = b[snap][rows, (corner + 1) % 3], b[snap][rows, (corner + 2) % 3]
        edge_h[snap] = h
        edge_s[snap] = np.where(tri.face[h ^ 1] < 0, 0.5, w2 / (w1 + w2))
        on_edge[snap] = True
    use = ~near
    n_enc = encroached.size
    return (np.concatenate([on_edge[use], np.ones(n_enc, dtype=bool)]),
            np.concatenate([target_face[use], np.full(n_enc, -1, dtype=INDEX)]),
            np.concatenate([b[use], np.zeros((n_enc, 3))]),
            np.concatenate([edge_h[use], encroached]),
            np.concatenate([edge_s[use], np.full(n_enc, 0.5)]),
            np.concatenate([radius[use], np.full(n_enc, np.inf)]),
            bad[near])


def _independent(tri, kind_edge, cand_face, cand_h, priority):
    """``(won, rank)``: insertions whose claimed faces no better-ranked insertion claims.

    An insertion claims the faces it changes (its face, or the two faces of
    its edge) and their neighbours; rank 0 is the largest priority.
    """
    n = priority.size
    order = np.argsort(-priority, kind="stable")
    rank = np.empty(n, dtype=INDEX)
    rank[order] = np.arange(n, dtype=INDEX)
    changed = np.full((n, 2), -1, dtype=INDEX)
    changed[~kind_edge, 0] = cand_face[~kind_edge]
    eh = cand_h[kind_edge]
    changed[kind_edge, 0] = tri.face[eh]
    changed[kind_edge, 1] = tri.face[eh ^ 1]
    around = np.full((n, 6), -1, dtype=INDEX)
    for col in range(2):
        has = changed[:, col] >= 0
        around[has, 3 * col:3 * col + 3] = tri.neighbours(changed[has, col])
    claims = np.concatenate([changed, around], axis=1)
    dummy = tri.nF
    slots = np.where(claims >= 0, claims, dummy)
    owner = np.full(tri.nF + 1, np.iinfo(INDEX).max, dtype=INDEX)
    np.minimum.at(owner, slots.ravel(), np.repeat(rank, slots.shape[1]))
    won = ((owner[slots] == rank[:, None]) | (slots == dummy)).all(axis=1)
    return won, rank


class Navigator:
    """Walks on a finished (refined) intrinsic triangulation and on its input surface.

    Parameters
    ----------
    mesh : SurfaceMesh
        The input mesh.
    face_halfedges : (F, 3) int
        The intrinsic triangles' halfedges.
    halfedge_tail, lengths_of_edges, directions, angle_sums
        The triangulation's arrays (per halfedge, per edge, per halfedge, per vertex).
    inserted_faces, inserted_barycentric
        Locations of the vertices after the input's.
    boundary : (V',) bool
    """

    def __init__(self, mesh, face_halfedges, halfedge_tail, lengths_of_edges, directions, angle_sums,
                 inserted_faces, inserted_barycentric, boundary):
        surface = InputSurface(mesh)
        self.surface = surface
        n_h = halfedge_tail.size
        tri = Triangulation.__new__(Triangulation)
        tri.surface = surface
        tri.n_input = mesh.n_vertices
        tri.nV = angle_sums.size
        tri.nE = n_h // 2
        tri.nH = n_h
        tri.nF = face_halfedges.shape[0]
        tri.nxt = np.full(n_h, -1, dtype=INDEX)
        tri.face = np.full(n_h, -1, dtype=INDEX)
        for i in range(3):
            tri.nxt[face_halfedges[:, i]] = face_halfedges[:, (i + 1) % 3]
            tri.face[face_halfedges[:, i]] = np.arange(tri.nF)
        tri.tail = np.asarray(halfedge_tail, dtype=INDEX)
        tri.fh = np.asarray(face_halfedges[:, 0], dtype=INDEX)
        tri.length = np.asarray(lengths_of_edges, dtype=float)
        tri.direction = np.asarray(directions, dtype=float)
        tri.angle_sum = np.asarray(angle_sums, dtype=float)
        n_in = mesh.n_vertices
        tri.loc_face = np.concatenate([np.full(n_in, -1, dtype=INDEX), np.asarray(inserted_faces, dtype=INDEX)])
        tri.loc_bary = np.concatenate([np.zeros((n_in, 3)), np.asarray(inserted_barycentric, dtype=float)])
        tri.boundary = np.asarray(boundary, dtype=bool)
        tri.has_boundary = bool(tri.boundary.any())
        # direction 0 of an inserted vertex: heading 0 of its face, or along its input boundary edge
        tri.frame = np.zeros(tri.nV)
        on_edge = np.flatnonzero(tri.boundary[n_in:])
        if on_edge.size:
            f, b = tri.loc_face[n_in + on_edge], tri.loc_bary[n_in + on_edge]
            zero = np.argmin(b, axis=1)
            tri.frame[n_in + on_edge] = surface.heading[surface.fh[f, (zero + 1) % 3]]
        self.tri = tri
        self.ptr, self.wedge_halfedge, self.wedge_start = wedge_table(tri.tail, tri.face, tri.direction, tri.nV)

    def trace_halfedges(self, halfedges):
        """Walk each intrinsic halfedge on the input surface from its tail: ``(face, bary)`` where it ends."""
        h = np.asarray(halfedges, dtype=INDEX)
        tri = self.tri
        f, b, _ = tri.trace_on_input(tri.tail[h], tri.direction[h], tri.length[h >> 1])
        return f, b

    def to_intrinsic(self, faces, bary):
        """Points of the input surface (input face, barycentric) as (intrinsic face, barycentric).

        Walks in the intrinsic triangulation from the input face's corner
        with the smallest coordinate (far from the point, so the direction is
        well defined), as geometry-central's ``equivalentPointOnIntrinsic``.
        """
        faces = np.asarray(faces, dtype=INDEX)
        bary = np.asarray(bary, dtype=float).reshape(-1, 3)
        s, tri = self.surface, self.tri
        n = faces.size
        rows = np.arange(n)
        k = np.argmin(bary, axis=1)
        P = s.P[faces]
        q = np.einsum("ni,nij->nj", bary, P)
        vec = q - P[rows, k]
        v = s.fv[faces, k]
        h_in = s.fh[faces, k]
        phi_in = s.direction[h_in] + _ccw_angle(P[rows, (k + 1) % 3] - P[rows, k], vec)
        phi = phi_in * tri.angle_sum[v] / np.where(s.angle_sum[v] > 0, s.angle_sum[v], 1.0)
        theta = tri.angle_sum[v]
        phi = np.where(tri.boundary[v], np.clip(phi, 0.0, theta), np.mod(phi, theta))
        w, offset = wedge_of(self.ptr, self.wedge_start, v, phi, theta)
        h = self.wedge_halfedge[w]
        f0 = tri.face[h]
        slot = tri.slot(h)
        start = np.zeros((n, 3))
        start[rows, slot] = 1.0
        Pi = tri.layout(f0)
        heading = _heading(Pi[rows, (slot + 1) % 3] - Pi[rows, slot]) + offset
        dist = np.linalg.norm(vec, axis=1)
        f, b, _, _ = walk(tri, f0, start, np.stack([np.cos(heading), np.sin(heading)], axis=1) * dist[:, None])
        return f, b

    def to_input(self, faces, bary):
        """Points of the intrinsic triangulation (intrinsic face, barycentric) as (input face, barycentric).

        Walks on the input surface from the intrinsic face's corner with the
        smallest coordinate (geometry-central's ``equivalentPointOnInput``).
        """
        faces = np.asarray(faces, dtype=INDEX)
        bary = np.asarray(bary, dtype=float).reshape(-1, 3)
        tri = self.tri
        n = faces.size
        rows = np.arange(n)
        k = np.argmin(bary, axis=1)
        P = tri.layout(faces)
        q = np.einsum("ni,nij->nj", bary, P)
        vec = q - P[rows, k]
        h = tri.side(faces, k)
        phi = tri.direction[h] + _ccw_angle(P[rows, (k + 1) % 3] - P[rows, k], vec)
        v = tri.tail[h]
        phi = tri.wrap(phi, v)
        f, b, _ = tri.trace_on_input(v, phi, np.linalg.norm(vec, axis=1))
        return f, b
