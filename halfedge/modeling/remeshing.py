"""Isotropic remeshing (Botsch and Kobbelt 2004): edges of one length, triangles close to equilateral.

:func:`remesh` repeats, ``iterations`` times, the five steps of Botsch and
Kobbelt's *A remeshing approach to multiresolution modeling* (SGP 2004),
each step a few rounds of independent operations in numpy
(:mod:`halfedge.modeling.rounds`):

1. **split** every edge longer than ``4/3 L`` at its midpoint (rounds: the
   longest edge of its two faces first);
2. **collapse** every edge shorter than ``4/5 L`` into its midpoint, unless
   that would make an edge longer than ``4/3 L`` or break the link
   conditions or flip a face (rounds: the shortest edge around its endpoints'
   one-rings first);
3. **flip** edges that bring the valences of their four vertices closer to 6
   (4 on the boundary) (rounds: no two flips share a vertex);
4. **tangential relaxation**: every vertex moves towards the centroid of its
   neighbours, in its tangent plane;
5. **projection** back onto the input surface.

Boundaries and feature edges (dihedral angle above ``feature_angle``) are
kept: their edges are split and collapsed only along them, never flipped;
their vertices slide along them and are projected onto the input's
boundary and feature polylines; corners (a vertex with other than two
boundary or feature edges, or a boundary vertex where the boundary turns by
more than ``feature_angle``) never move.

Adaptive sizing (``max_deviation``, default ``0.2 L``): each vertex carries
a local target length (``L`` at first; steps 1 and 2 use the mean of an
edge's two ends, as pmp-library's adaptive remeshing). From the second
iteration on, every input vertex farther than ``max_deviation / 2`` from
the working surface lowers the lengths of the face nearest it to its
longest edge times ``sqrt(max_deviation / 2 / distance)`` (a chord's
distance to a curved surface grows with the square of its length), so the
finely sampled tips of an input are not cut by ``L``-long chords
(Botsch and Kobbelt's approximation-error criterion).

A last pass (``min_angle``) removes what the five steps leave behind on
curved or anisotropic inputs: flips that raise the smallest angle of a pair
of triangles and collapses of the shortest edge of a triangle with a tiny
angle, each then relaxed and projected again.
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from ..errors import MeshError
from ..mesh import SurfaceMesh
from .carry import carry_face_data, carry_vertex_data
from .closest import ClosestPoint, ClosestPointOnSegments
from .rounds import (
    WorkingMesh,
    collapse_normals_ok,
    constrained_collapses,
    independent_by_vertices,
    independent_collapses,
    independent_edges,
)
from .vectors import cross, dot

__all__ = ["remesh", "feature_edges"]

#: Bounds of Botsch and Kobbelt: split above 4/3 L, collapse below 4/5 L.
SPLIT_ABOVE = 4.0 / 3.0

#: The longest edge (in units of L) that collapsing the shortest edge of a bad triangle may leave, after
#: a first pass at SPLIT_ABOVE (the smallest-angle clean-up).
SLIVER_COLLAPSE_LONGEST = 2.0
COLLAPSE_BELOW = 4.0 / 5.0

# rounds of each step per iteration (each round takes what is independent of the others)
_SPLIT_ROUNDS = 12
_COLLAPSE_ROUNDS = 8
_FLIP_ROUNDS = 4
# the refinement aims at this share of max_deviation (relaxation and the clean-up move the surface after it)
_DEVIATION_SHARE = 0.5


def feature_edges(mesh, feature_angle: float | None) -> np.ndarray:
    """(E,) bool: interior edges whose two faces meet at a dihedral angle above ``feature_angle`` degrees.

    ``None`` gives no feature edges.

    >>> from halfedge import shapes
    >>> int(feature_edges(shapes.cube().triangulated(), 45.0).sum())    # the 12 edges of the cube
    12
    """
    n_e = mesh.n_edges
    if feature_angle is None:
        return np.zeros(n_e, dtype=bool)
    X = np.asarray(mesh.positions)
    fv = np.asarray(mesh.fv_indices())
    N = cross(X[fv[:, 1]] - X[fv[:, 0]], X[fv[:, 2]] - X[fv[:, 0]])
    norm = np.sqrt(dot(N, N))
    n = N / np.where(norm > 0, norm, 1.0)[:, None]
    face = np.asarray(mesh.halfedge_face)
    f0, f1 = face[0::2], face[1::2]
    inner = (f0 >= 0) & (f1 >= 0)
    cos = dot(n[np.maximum(f0, 0)], n[np.maximum(f1, 0)])
    return inner & (cos < math.cos(math.radians(float(feature_angle))))


# ============================================================== state
class Remesher:
    """The working mesh and what each vertex and edge carries through the steps."""

    def __init__(self, mesh, length, feature_angle, preserve_boundary, locked_vertices=None, project=True,
                 max_deviation=None):
        self.W = W = WorkingMesh(mesh)
        self.L = float(length)
        n_v, n_e = W.n_vertices, W.n_edges
        boundary = W.boundary_edges()
        feature = feature_edges(mesh, feature_angle)
        self.constrained_edge = feature | (boundary if preserve_boundary else np.zeros(n_e, dtype=bool))
        self.constrained = np.zeros(n_v, dtype=bool)
        e = np.flatnonzero(self.constrained_edge)
        self.constrained[W.tail[2 * e]] = True
        self.constrained[W.tail[2 * e + 1]] = True
        count = np.bincount(np.concatenate([W.tail[2 * e], W.tail[2 * e + 1]]), minlength=n_v)
        self.corner = self.constrained & (count != 2)
        eb = np.flatnonzero(boundary & self.constrained_edge)
        if feature_angle is not None and eb.size:          # where the boundary turns sharply
            ends = (W.tail[2 * eb], W.tail[2 * eb + 1])
            on_boundary = np.bincount(np.concatenate(ends), minlength=n_v)
            sharp = _turning(W.positions, *ends, np.where(count == 2, on_boundary, 0)) > float(feature_angle)
            self.corner |= sharp
        if locked_vertices is not None:                   # hole filling: the mesh around the patch stays
            self.corner |= locked_vertices
            self.constrained |= locked_vertices
            locked_edges = locked_vertices[W.tail[0::2]] & locked_vertices[W.tail[1::2]]
            self.constrained_edge |= locked_edges
        self.locked_edge = np.zeros(n_e, dtype=bool) if locked_vertices is None else locked_edges
        # the input surface and its constraint lines, for the projection
        self.project = project
        X, fv = np.asarray(mesh.positions), np.asarray(mesh.fv_indices())
        self.input_positions = X
        self.input_faces = fv
        self.surface = ClosestPoint(X, fv) if project else None
        segments = np.stack([W.tail[2 * e], W.tail[2 * e + 1]], axis=1)
        self.lines = ClosestPointOnSegments(X, segments) if (project and e.size) else None
        self.input_segments = segments
        self.input_corner = np.flatnonzero(self.corner)
        # per vertex: the input face it was last projected onto (a hint for the next projection)
        self.hint = np.full(n_v, -1, dtype=np.int64)
        vh = np.asarray(mesh.vertex_halfedge)
        face = np.asarray(mesh.halfedge_face)
        has = vh >= 0
        self.hint[has] = np.where(face[vh[has]] >= 0, face[vh[has]], face[vh[has] ^ 1])
        self.corner_origin = np.full(n_v, -1, dtype=np.int64)
        self.corner_origin[self.corner] = np.flatnonzero(self.corner)
        self._input_vf = None
        # adaptive sizing: the local target length of each working vertex
        self.deviation = None if (max_deviation is None or not project) else float(max_deviation)
        self.size = None
        if self.deviation is not None:
            self.size = np.full(n_v, self.L)
            self.input_used = np.unique(fv)

    # ------------------------------------------------------------------ helpers
    def lengths(self) -> np.ndarray:
        W = self.W
        d = W.positions[W.tail[1::2]] - W.positions[W.tail[0::2]]
        return np.sqrt(dot(d, d))

    def edge_targets(self) -> np.ndarray | float:
        """The target length of each edge: ``L``, or the mean of its two vertices' local lengths."""
        if self.size is None:
            return self.L
        W = self.W
        return 0.5 * (self.size[W.tail[0::2]] + self.size[W.tail[1::2]])

    def _remap_after_compact(self, maps) -> None:
        kv, ke = maps.vertices >= 0, maps.edges >= 0
        for name in ("constrained", "corner", "hint", "corner_origin"):
            setattr(self, name, getattr(self, name)[kv])
        if self.size is not None:
            self.size = self.size[kv]
        self.constrained_edge = self.constrained_edge[ke]
        self.locked_edge = self.locked_edge[ke]

    # ------------------------------------------------------------------ 1. split
    def split_long_edges(self) -> int:
        W = self.W
        total = 0
        for _ in range(_SPLIT_ROUNDS):
            length = self.lengths()
            long = (length > SPLIT_ABOVE * self.edge_targets()) & ~self.locked_edge
            if not long.any():
                break
            edge_faces = np.stack([W.face[0::2], W.face[1::2]], axis=1)
            chosen = independent_edges(edge_faces, np.where(long, -length, np.inf), W.n_faces)
            a, b = W.tail[2 * chosen], W.tail[2 * chosen + 1]
            n_e = W.n_edges
            new = W.split(chosen, 0.5 * (W.positions[a] + W.positions[b]))
            k = chosen.size
            grown = W.n_edges - n_e
            flags = np.zeros(grown, dtype=bool)
            flags[:k] = self.constrained_edge[chosen]          # the other half of a split edge: v -> b
            self.constrained_edge = np.concatenate([self.constrained_edge, flags])
            self.locked_edge = np.concatenate([self.locked_edge, np.zeros(grown, dtype=bool)])
            self.constrained = np.concatenate([self.constrained, self.constrained_edge[chosen]])
            self.corner = np.concatenate([self.corner, np.zeros(k, dtype=bool)])
            self.hint = np.concatenate([self.hint, self.hint[a]])
            if self.size is not None:
                self.size = np.concatenate([self.size, 0.5 * (self.size[a] + self.size[b])])
            self.corner_origin = np.concatenate([self.corner_origin, np.full(k, -1, dtype=np.int64)])
            total += new.size
        return total

    # ------------------------------------------------------------------ 2. collapse
    def collapse_short_edges(self, below=None, edges=None, rounds=_COLLAPSE_ROUNDS, uniform=False,
                             longest=SPLIT_ABOVE) -> int:
        W, L = self.W, self.L
        total = 0
        for _ in range(rounds):
            length = self.lengths()
            bound = COLLAPSE_BELOW * self.edge_targets() if below is None else below
            a, b = W.tail[0::2], W.tail[1::2]
            short = (length < bound) & ~self.locked_edge
            if edges is not None:
                short &= edges(self)
            if not short.any():
                break
            keep_a, keep_b, invalid = constrained_collapses(self.constrained[a], self.constrained[b],
                                                            self.corner[a], self.corner[b], self.constrained_edge)
            ok = short & ~invalid
            cand = np.flatnonzero(ok)
            if not cand.size:
                break
            xa, xb = W.positions[a[cand]], W.positions[b[cand]]
            point = 0.5 * (xa + xb)
            point[keep_a[cand]] = xa[keep_a[cand]]
            point[keep_b[cand]] = xb[keep_b[cand]]
            h = 2 * cand + keep_a[cand]                             # tail(h) goes: b when a is kept
            rings = W.outgoing(W.tail[h]), W.outgoing(W.tail[h ^ 1])
            good = W.collapse_ok(h, rings=rings)
            # no edge of the merged vertex longer than the split bound
            out = np.concatenate(rings, axis=1)
            far = np.where(out >= 0, W.tail[out ^ 1], -1)
            d = W.positions[np.maximum(far, 0)] - point[:, None, :]
            if self.size is None or uniform:
                long_bound = longest * L
            else:                                            # the merged vertex takes the smaller size
                merged = np.minimum(self.size[a[cand]], self.size[b[cand]])
                long_bound = longest * 0.5 * (merged[:, None] + self.size[np.maximum(far, 0)])
            too_long = ((np.einsum("kdi,kdi->kd", d, d) > long_bound ** 2) & (far >= 0)).any(axis=1)
            good &= ~too_long
            check = np.flatnonzero(good)
            if check.size:
                good[check] = collapse_normals_ok(W, h[check], point[check], 0.0,
                                                  (rings[0][check], rings[1][check]))
            priority = np.full(W.n_edges, np.inf)
            priority[cand[good]] = length[cand[good]]
            chosen_edges = independent_collapses(np.stack([a, b], axis=1), priority, W.n_vertices)
            if not chosen_edges.size:
                break
            where = np.searchsorted(cand, chosen_edges)
            h = 2 * chosen_edges + keep_a[chosen_edges]
            self._collapse(h, point[where])
            total += chosen_edges.size
        return total

    def _collapse(self, h, points) -> None:
        W = self.W
        v0, v1 = W.tail[h], W.tail[h ^ 1]
        self.constrained[v1] |= self.constrained[v0]
        self.corner_origin[v1] = np.where(self.corner[v1], self.corner_origin[v1], self.corner_origin[v0])
        self.corner[v1] |= self.corner[v0]
        if self.size is not None:
            self.size[v1] = np.minimum(self.size[v1], self.size[v0])
        inner = W.face[h] >= 0
        hn, hp = W.next[h], W.prev[h]
        self.constrained_edge[hn[inner] >> 1] |= self.constrained_edge[hp[inner] >> 1]
        self.locked_edge[hn[inner] >> 1] |= self.locked_edge[hp[inner] >> 1]
        o = h ^ 1
        inner = W.face[o] >= 0
        on, op = W.next[o], W.prev[o]
        self.constrained_edge[op[inner] >> 1] |= self.constrained_edge[on[inner] >> 1]
        self.locked_edge[op[inner] >> 1] |= self.locked_edge[on[inner] >> 1]
        W.collapse(h, points)
        self._remap_after_compact(W.compact())

    # ------------------------------------------------------------------ 3. flip
    def _flip_geometry_ok(self, e) -> np.ndarray:
        """The two new triangles keep the orientation of the old ones and are not degenerate."""
        W = self.W
        h = 2 * e
        a, b = W.tail[h], W.tail[h ^ 1]
        c = W.tail[W.prev[h]]
        d = W.tail[W.prev[h ^ 1]]
        X = W.positions
        n_old = cross(X[b] - X[a], X[c] - X[a]) + cross(X[a] - X[b], X[d] - X[b])
        n1 = cross(X[d] - X[a], X[c] - X[a])                      # (a, d, c)
        n2 = cross(X[b] - X[d], X[c] - X[d])                      # (d, b, c)
        scale = dot(X[c] - X[d], X[c] - X[d]) + dot(X[b] - X[a], X[b] - X[a])
        return ((dot(n1, n_old) > 0) & (dot(n2, n_old) > 0) & (np.sqrt(dot(n1, n1)) > 1e-8 * scale)
                & (np.sqrt(dot(n2, n2)) > 1e-8 * scale))

    def _flippable(self):
        W = self.W
        e = np.arange(W.n_edges)
        inner = (W.face[0::2] >= 0) & (W.face[1::2] >= 0) & ~self.constrained_edge & ~self.locked_edge
        cand = e[inner]
        ok = W.flip_ok(cand)
        cand = cand[ok]
        return cand[self._flip_geometry_ok(cand)]

    def _apply_flips(self, cand, gain) -> int:
        W = self.W
        h = 2 * cand
        quad = np.stack([W.tail[h], W.tail[h ^ 1], W.tail[W.prev[h]], W.tail[W.prev[h ^ 1]]], axis=1)
        chosen = independent_by_vertices(quad, np.where(gain > 0, -gain, np.inf), W.n_vertices)
        W.flip(cand[chosen])
        return chosen.size

    def equalize_valences(self) -> int:
        W = self.W
        total = 0
        for _ in range(_FLIP_ROUNDS):
            cand = self._flippable()
            if not cand.size:
                break
            degree = W.degrees()
            target = np.where(W.boundary_vertices(), 4, 6)
            h = 2 * cand
            a, b = W.tail[h], W.tail[h ^ 1]
            c, d = W.tail[W.prev[h]], W.tail[W.prev[h ^ 1]]
            dev = lambda v, delta: (degree[v] + delta - target[v]) ** 2  # noqa: E731
            before = dev(a, 0) + dev(b, 0) + dev(c, 0) + dev(d, 0)
            after = dev(a, -1) + dev(b, -1) + dev(c, 1) + dev(d, 1)
            flipped = self._apply_flips(cand, (before - after).astype(np.float64))
            total += flipped
            if not flipped:
                break
        return total

    def improve_angles(self, rounds: int = 4) -> int:
        """Flips that raise the smallest angle of the two triangles at an edge (keeping valences within 1 of 6)."""
        W = self.W
        total = 0
        for _ in range(rounds):
            cand = self._flippable()
            if not cand.size:
                break
            h = 2 * cand
            a, b = W.tail[h], W.tail[h ^ 1]
            c, d = W.tail[W.prev[h]], W.tail[W.prev[h ^ 1]]
            X = W.positions
            before = np.minimum(_min_angle(X[a], X[b], X[c]), _min_angle(X[b], X[a], X[d]))
            after = np.minimum(_min_angle(X[a], X[d], X[c]), _min_angle(X[d], X[b], X[c]))
            degree = W.degrees()
            keep = (degree[a] > 4) & (degree[b] > 4) & (degree[c] < 8) & (degree[d] < 8)
            gain = np.where(keep, after - before, 0.0)
            flipped = self._apply_flips(cand, np.where(gain > 1e-3, gain, 0.0))
            total += flipped
            if not flipped:
                break
        return total

    # ------------------------------------------------------------------ 4. relaxation
    def relax(self, weight: float = 1.0) -> None:
        W = self.W
        X = W.positions
        n_v = W.n_vertices
        tail, tip = W.tail, W.tail.reshape(-1, 2)[:, ::-1].reshape(-1)
        live = tail >= 0
        A = sp.csr_matrix((np.ones(int(live.sum())), (tail[live], tip[live])), shape=(n_v, n_v))
        degree = np.asarray(A.sum(axis=1)).ravel()
        centroid = (A @ X) / np.maximum(degree, 1)[:, None]
        normal = _vertex_normals(W)
        move = centroid - X
        move -= dot(move, normal)[:, None] * normal                  # in the tangent plane
        free = ~self.constrained & (degree > 0)
        # constrained, not corners: along the line through their two constrained neighbours
        line = self.constrained & ~self.corner
        if line.any():
            e = np.flatnonzero(self.constrained_edge)
            ends = np.concatenate([W.tail[2 * e], W.tail[2 * e + 1]])
            others = np.concatenate([W.tail[2 * e + 1], W.tail[2 * e]])
            C = sp.csr_matrix((np.ones(ends.size), (ends, others)), shape=(n_v, n_v))
            count = np.asarray(C.sum(axis=1)).ravel()
            mean = (C @ X) / np.maximum(count, 1)[:, None]
            two = line & (count == 2)
            # tangent: the direction between the two constrained neighbours
            first = np.full(n_v, -1, dtype=np.int64)
            second = np.full(n_v, -1, dtype=np.int64)
            order = np.argsort(ends, kind="stable")
            se, so = ends[order], others[order]
            starts = np.searchsorted(se, np.arange(n_v))
            has = count >= 1
            first[has] = so[starts[has]]
            has2 = count >= 2
            second[has2] = so[starts[has2] + 1]
            t = X[np.maximum(second, 0)] - X[np.maximum(first, 0)]
            t /= np.maximum(np.sqrt(dot(t, t)), 1e-300)[:, None]
            along = mean - X
            along = dot(along, t)[:, None] * t
            move[two] = along[two]
            free |= two
        X[free] += weight * move[free]

    # ------------------------------------------------------------------ 5. projection
    def _input_vertex_faces(self):
        if self._input_vf is None:
            fv = self.input_faces
            n_v = self.input_positions.shape[0]
            rows = fv.reshape(-1)
            cols = np.repeat(np.arange(fv.shape[0]), 3)
            self._input_vf = sp.csr_matrix((np.ones(rows.size, dtype=np.int8), (rows, cols)),
                                           shape=(n_v, fv.shape[0]))
        return self._input_vf

    def project_to_input(self) -> None:
        if not self.project:
            return
        W = self.W
        X = W.positions
        free = ~self.constrained
        idx = np.flatnonzero(free & (W.vertex_halfedge >= 0))
        if idx.size:
            q, face, _w = self.surface.query(X[idx])
            X[idx] = q
            self.hint[idx] = face
        line = np.flatnonzero(self.constrained & ~self.corner)
        if line.size and self.lines is not None:
            q, _s, _t = self.lines.query(X[line])
            X[line] = q

    # ------------------------------------------------------------------ 6. deviation
    def input_distances(self):
        """(distance of each used input vertex to the working surface, the working face nearest it)."""
        W = self.W
        X = self.input_positions[self.input_used]
        q, face, _w = ClosestPoint(W.positions, W.face_vertices()).query(X)
        return np.sqrt(dot(q - X, q - X)), face

    def shrink_sizes(self, target) -> int:
        """Lower the local lengths of the faces that an input vertex is farther than ``target`` from.

        The distance of a chord to a curved surface grows with the square
        of its length, so each such face's vertices get the face's longest
        edge times ``sqrt(target / distance)`` (at most, and at least
        ``L / 10``); the next split step then refines the face.
        """
        W = self.W
        d, face = self.input_distances()
        far = d > target
        if not far.any():
            return 0
        fv = W.face_vertices()[face[far]]
        X = W.positions
        edge = np.stack([X[fv[:, 1]] - X[fv[:, 0]], X[fv[:, 2]] - X[fv[:, 1]], X[fv[:, 0]] - X[fv[:, 2]]], axis=1)
        longest = np.sqrt(np.einsum("kji,kji->kj", edge, edge).max(axis=1))
        size = np.maximum(longest * np.sqrt(target / d[far]), 0.1 * self.L)
        for c in range(3):
            np.minimum.at(self.size, fv[:, c], size)
        return int(far.sum())

    # ------------------------------------------------------------------ the result
    def result(self, mesh) -> SurfaceMesh:
        W = self.W
        out = W.to_mesh()
        n_in = mesh.n_vertices
        X = np.asarray(out.positions)
        rows, cols, vals = [], [], []
        corner = np.flatnonzero(self.corner_origin >= 0)
        rows.append(corner)
        cols.append(self.corner_origin[corner])
        vals.append(np.ones(corner.size))
        other = np.flatnonzero(self.corner_origin < 0)
        if other.size and self.surface is not None:
            _q, face, w = self.surface.query(X[other])
            fv = self.input_faces[face]
            rows += [other] * 3
            cols += [fv[:, 0], fv[:, 1], fv[:, 2]]
            vals += [w[:, 0], w[:, 1], w[:, 2]]
        weights = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                                shape=(out.n_vertices, n_in))
        if len(mesh.vertex_data):
            carry_vertex_data(mesh, out, weights)
        if len(mesh.face_data) and self.surface is not None:
            fvo = np.asarray(out.fv_indices())
            _q, parent, _w = self.surface.query(X[fvo].mean(axis=1))
            carry_face_data(mesh, out, parent)
        return out


def _min_angle(p, q, r) -> np.ndarray:
    """(k,) smallest corner angle (radians) of the triangles (p, q, r)."""
    def angle(o, u, v):
        a, b = u - o, v - o
        return np.arctan2(np.sqrt(dot(cross(a, b), cross(a, b))), dot(a, b))
    return np.minimum(np.minimum(angle(p, q, r), angle(q, r, p)), angle(r, p, q))


def _turning(X, a, b, count) -> np.ndarray:
    """(V,) degrees by which the polyline of the segments ``(a, b)`` turns at each vertex with two of them (else 0)."""
    n_v = X.shape[0]
    ends = np.concatenate([a, b])
    others = np.concatenate([b, a])
    order = np.argsort(ends, kind="stable")
    se, so = ends[order], others[order]
    two = np.flatnonzero(count == 2)
    start = np.searchsorted(se, two)
    u = X[two] - X[so[start]]
    v = X[so[start + 1]] - X[two]
    nu, nv = np.sqrt(dot(u, u)), np.sqrt(dot(v, v))
    cos = dot(u, v) / np.maximum(nu * nv, 1e-300)
    out = np.zeros(n_v)
    out[two] = np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))
    return out


def _vertex_normals(W) -> np.ndarray:
    """(V, 3) area-weighted unit vertex normals of the working mesh."""
    X = W.positions
    fv = W.face_vertices()
    N = cross(X[fv[:, 1]] - X[fv[:, 0]], X[fv[:, 2]] - X[fv[:, 0]])
    n_v = W.n_vertices
    out = np.zeros((n_v, 3))
    for c in range(3):
        for i in range(3):
            out[:, i] += np.bincount(fv[:, c], weights=N[:, i], minlength=n_v)
    return out / np.maximum(np.sqrt(dot(out, out)), 1e-300)[:, None]


# ============================================================== the function
def _check(mesh, target_edge_length, iterations, feature_angle):
    if not isinstance(mesh, SurfaceMesh):
        raise MeshError(f"remesh needs a halfedge.SurfaceMesh, got {type(mesh).__name__}")
    if mesh.has_garbage():
        raise MeshError("remesh: the mesh has deleted elements; call mesh.garbage_collection() first")
    mesh.require_triangles("remesh")
    if mesh.n_faces == 0:
        raise MeshError("remesh: the mesh has no faces")
    try:
        length = float(target_edge_length)
    except (TypeError, ValueError):
        raise MeshError(f"remesh: target_edge_length must be a positive number, got {target_edge_length!r}") from None
    if not (length > 0 and math.isfinite(length)):
        raise MeshError(f"remesh: target_edge_length must be a positive, finite length, got {target_edge_length!r}")
    if isinstance(iterations, bool) or int(iterations) != iterations or iterations < 0:
        raise MeshError(f"remesh: iterations must be a non-negative integer, got {iterations!r}")
    if feature_angle is not None and not 0 < float(feature_angle) <= 180:
        raise MeshError(f"remesh: feature_angle must lie in (0, 180] degrees or be None, got {feature_angle}")
    X = np.asarray(mesh.positions)
    diagonal = float(np.linalg.norm(X.max(axis=0) - X.min(axis=0))) if X.size else 0.0
    if length < 1e-4 * diagonal:
        raise MeshError(f"remesh: target_edge_length {length:g} is below 1e-4 of the bounding-box diagonal "
                        f"({diagonal:g}): that would make over 10^8 faces")
    return length, int(iterations)


def _check_deviation(max_deviation, length):
    if max_deviation is None:
        return None
    if isinstance(max_deviation, str):
        if max_deviation == "auto":
            return 0.2 * length
        raise MeshError(f"remesh: max_deviation must be a positive length, 'auto' or None, got {max_deviation!r}")
    try:
        value = float(max_deviation)
    except (TypeError, ValueError):
        raise MeshError(f"remesh: max_deviation must be a positive length, 'auto' or None, "
                        f"got {max_deviation!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise MeshError(f"remesh: max_deviation must be a positive, finite length, got {max_deviation!r}")
    return value


def remesh(mesh, target_edge_length: float, iterations: int = 5, *, feature_angle: float | None = 45.0,
           preserve_boundary: bool = True, min_angle: float | None = 20.0,
           max_deviation: float | str | None = "auto", progress: bool = False) -> SurfaceMesh:
    """Isotropic remeshing of a triangle mesh (Botsch and Kobbelt 2004).

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh, with or without boundary. Not changed.
    target_edge_length : float
        ``L``, the edge length to reach (a length in the mesh's units, > 0).
        Edges end up between ``4/5 L`` and ``4/3 L``.
    iterations : int
        Rounds of split, collapse, flip, relaxation, projection (default 5).
    feature_angle : float or None
        Edges with a dihedral angle above this (degrees) are features, kept
        like the boundary; a boundary vertex where the boundary turns by more
        than this is a corner (never moves). None: no features, no such
        corners.
    preserve_boundary : bool
        Keep boundary vertices on the input boundary (default; False lets
        them move like interior vertices, still projected on the surface).
    min_angle : float or None
        Target of the final clean-up (degrees): angle-raising flips and
        collapses of the shortest edge of triangles with a smaller angle.
        None: the plain algorithm.
    max_deviation : float, "auto" or None
        Adaptive refinement (a length in the mesh's units): after each
        iteration, the faces that a vertex of the input is farther than
        half of this from get shorter local target lengths (by the square
        root of the ratio, as a chord's distance to a curved surface grows
        with the square of its length; at least ``L / 10``), so that the
        highly curved parts (tips, ears, horns) are not cut by ``L``-long
        chords. ``"auto"`` (default): ``0.2 * target_edge_length``. None:
        uniform ``L`` everywhere (Botsch and Kobbelt's plain algorithm).
    progress : bool
        Show a progress bar (tqdm) on a terminal.

    Returns
    -------
    SurfaceMesh
        A new triangle mesh of the same topology (genus, boundary loops).
        ``vertex_data``: float attributes are interpolated at each vertex's
        closest point of the input (barycentric in its input face), other
        dtypes take the corner of largest weight; ``face_data``: the row of
        the input face nearest each new face's centroid.

    Raises
    ------
    MeshError
        A non-positive or non-finite ``target_edge_length`` (or one so small
        that the mesh would explode), bad ``iterations``, a non-positive
        ``max_deviation``, no faces, polygon faces (``NotATriangleMeshError``).

    Examples
    --------
    >>> from halfedge import shapes
    >>> sphere = remesh(shapes.icosphere(2), target_edge_length=0.2)
    >>> sphere.euler_characteristic(), sphere.n_vertices > 162
    (2, True)
    """
    length, iterations = _check(mesh, target_edge_length, iterations, feature_angle)
    max_deviation = _check_deviation(max_deviation, length)
    state = Remesher(mesh, length, feature_angle, bool(preserve_boundary), max_deviation=max_deviation)
    bar = None
    if progress:
        try:
            from tqdm import tqdm
            bar = tqdm(total=iterations, desc="remesh", unit="iteration", leave=False, disable=None)
        except ImportError:                                   # pragma: no cover
            bar = None
    for i in range(iterations):
        if i and state.deviation is not None:            # where the last iteration cut the input too far
            state.shrink_sizes(_DEVIATION_SHARE * state.deviation)
        state.split_long_edges()
        state.collapse_short_edges()
        state.equalize_valences()
        state.relax()
        state.project_to_input()
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    if min_angle is not None and iterations:
        _clean_up(state, math.radians(float(min_angle)))
    return state.result(mesh)


def _clean_up(state, angle) -> None:
    """Raise the smallest angles: flips, then collapses of the shortest edge of bad triangles; relax and project."""
    W = state.W
    for attempt in range(3):
        state.improve_angles()
        X = W.positions
        fv = W.face_vertices()
        bad = _min_angle(X[fv[:, 0]], X[fv[:, 1]], X[fv[:, 2]]) < angle
        if not bad.any():
            break
        # the shortest edge of each bad triangle
        fh = W.face_halfedge
        h = np.stack([fh, W.next[fh], W.prev[fh]], axis=1)
        d = X[W.tail[h ^ 1]] - X[W.tail[h]]
        shortest = h[np.arange(h.shape[0]), np.argmin(np.einsum("fki,fki->fk", d, d), axis=1)] >> 1
        mark = np.zeros(W.n_edges, dtype=bool)
        mark[shortest[bad]] = True
        # after a first pass, a collapse may leave edges up to 2 L: one long edge is better than a sliver
        # (whose collapse the 4/3 L bound refused, e.g. next to a fixed boundary corner)
        state.collapse_short_edges(below=np.inf, edges=lambda s: mark, rounds=1, uniform=True,
                                   longest=SPLIT_ABOVE if attempt == 0 else SLIVER_COLLAPSE_LONGEST)
        state.improve_angles()
        state.relax(0.5)
        state.project_to_input()
