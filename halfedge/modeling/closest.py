"""Closest points on triangle meshes and polylines, exact, vectorized.

:class:`ClosestPoint` answers "which point of this surface is nearest to
each query point" for many points at once: a k-d tree of the triangle
centroids (scipy's ``cKDTree``) gives candidates, the point-triangle
distance of Ericson (*Real-Time Collision Detection*, 5.1.5) is computed for
all of them in numpy, and the search is widened, only for the points that
need it, until no triangle outside the candidates can be nearer: a triangle
lies within its circumscribing radius ``r`` of its centroid, so once the
best distance ``d`` is found, every triangle closer than ``d`` has its
centroid within ``d + r_max``. The answers are exact (to rounding), not
sampled. :class:`ClosestPointOnSegments` does the same for polylines
(boundaries, feature lines).

Used by remeshing (projection onto the input), by the quality measures
(Hausdorff distance) and to carry attributes by barycentric interpolation.
"""

from __future__ import annotations

import numpy as np

from .vectors import dot

__all__ = ["ClosestPoint", "ClosestPointOnSegments", "closest_points_on_triangles", "closest_points_on_segments",
           "squared_distances_to_triangles"]

# candidates taken from the k-d tree at first (then widened where needed)
_FIRST_CANDIDATES = 8


def closest_points_on_triangles(p, a, b, c):
    """(k, 3) closest points of the triangles ``(a, b, c)`` to ``p`` and their (k, 3) barycentric coordinates.

    All arguments are (k, 3) arrays (row ``i`` is one query and one triangle).
    Degenerate triangles are handled (the nearest point of their edges).

    >>> import numpy as np
    >>> q, w = closest_points_on_triangles(np.array([[0.2, 0.2, 1.0]]), np.zeros((1, 3)),
    ...                                    np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]]))
    >>> q.round(12).tolist(), w.round(12).tolist()
    ([[0.2, 0.2, 0.0]], [[0.6, 0.2, 0.2]])
    """
    ab, ac, ap = b - a, c - a, p - a
    d1, d2 = dot(ab, ap), dot(ac, ap)
    bp = p - b
    d3, d4 = dot(ab, bp), dot(ac, bp)
    cp = p - c
    d5, d6 = dot(ab, cp), dot(ac, cp)
    va = d3 * d6 - d5 * d4
    vb = d5 * d2 - d1 * d6
    vc = d1 * d4 - d3 * d2
    k = p.shape[0]
    w = np.empty((k, 3))
    done = np.zeros(k, dtype=bool)

    def put(mask, w0, w1, w2):
        mask = mask & ~done
        w[mask, 0], w[mask, 1], w[mask, 2] = w0[mask], w1[mask], w2[mask]
        done[mask] = True

    one, zero = np.ones(k), np.zeros(k)
    with np.errstate(divide="ignore", invalid="ignore"):
        put((d1 <= 0) & (d2 <= 0), one, zero, zero)                      # vertex a
        put((d3 >= 0) & (d4 <= d3), zero, one, zero)                     # vertex b
        put((d6 >= 0) & (d5 <= d6), zero, zero, one)                     # vertex c
        t = d1 / (d1 - d3)
        put((vc <= 0) & (d1 >= 0) & (d3 <= 0), 1 - t, t, zero)           # edge ab
        t = d2 / (d2 - d6)
        put((vb <= 0) & (d2 >= 0) & (d6 <= 0), 1 - t, zero, t)           # edge ac
        t = (d4 - d3) / ((d4 - d3) + (d5 - d6))
        put((va <= 0) & ((d4 - d3) >= 0) & ((d5 - d6) >= 0), zero, 1 - t, t)   # edge bc
        denom = va + vb + vc
        v, u = vb / denom, vc / denom
        inside = ~done & np.isfinite(v) & np.isfinite(u)
        put(inside, 1 - v - u, v, u)                                     # inside the face
    rest = ~done                                                         # degenerate: best of the three edges
    if rest.any():
        best = None
        for (x, y, i, j) in ((a, b, 0, 1), (a, c, 0, 2), (b, c, 1, 2)):
            q, t = closest_points_on_segments(p[rest], x[rest], y[rest])
            dist = dot(p[rest] - q, p[rest] - q)
            cand = np.zeros((int(rest.sum()), 3))
            cand[:, i], cand[:, j] = 1 - t, t
            if best is None:
                best, best_w = dist, cand
            else:
                better = dist < best
                best = np.where(better, dist, best)
                best_w[better] = cand[better]
        w[rest] = best_w
    q = w[:, [0]] * a + w[:, [1]] * b + w[:, [2]] * c
    return q, w


def squared_distances_to_triangles(p, a, b, c):
    """(k,) squared distance of each point ``p`` to its triangle ``(a, b, c)`` (all (k, 3)), branch-free.

    The projection onto the plane where it falls inside the triangle, else
    the nearest of the three edges.
    """
    ab, ac = b - a, c - a
    n = np.empty_like(ab)
    n[:, 0] = ab[:, 1] * ac[:, 2] - ab[:, 2] * ac[:, 1]
    n[:, 1] = ab[:, 2] * ac[:, 0] - ab[:, 0] * ac[:, 2]
    n[:, 2] = ab[:, 0] * ac[:, 1] - ab[:, 1] * ac[:, 0]
    nn = dot(n, n)
    ap = p - a
    with np.errstate(divide="ignore", invalid="ignore"):
        h = dot(ap, n) / nn
        q = ap - h[:, None] * n                       # the projection, relative to a
        # barycentric coordinates of the projection: q = s ab + t ac
        d00, d01, d11 = dot(ab, ab), dot(ab, ac), dot(ac, ac)
        d20, d21 = dot(q, ab), dot(q, ac)
        s = (d11 * d20 - d01 * d21) / nn
        t = (d00 * d21 - d01 * d20) / nn
    inside = (s >= 0) & (t >= 0) & (s + t <= 1) & (nn > 0)
    plane = np.where(inside, h * h * nn, np.inf)
    best = plane
    for x, y in ((a, b), (b, c), (c, a)):
        e, _t = closest_points_on_segments(p, x, y)
        e = p - e
        best = np.minimum(best, dot(e, e))
    return best


def closest_points_on_segments(p, a, b):
    """(k, 3) closest points of the segments ``[a, b]`` to ``p``, and (k,) their parameter ``t`` in [0, 1]."""
    d = b - a
    length2 = dot(d, d)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(length2 > 0, dot(p - a, d) / length2, 0.0)
    t = np.clip(np.nan_to_num(t), 0.0, 1.0)
    return a + t[:, None] * d, t


class _Search:
    """Exact nearest primitive by a k-d tree of primitive centres, widened until nothing nearer can hide."""

    def __init__(self, centres, radius):
        from scipy.spatial import cKDTree
        self.tree = cKDTree(centres)
        self.centres = centres
        self.n = centres.shape[0]
        self.radii = radius
        self.radius = float(radius.max()) if radius.size else 0.0

    def nearest(self, points, distance_to, radii):
        """(best primitive (k,), best squared distance (k,)) for the query points.

        ``distance_to(point_rows, primitives)`` returns squared distances (m,)
        for pairs of query rows and primitive ids; ``radii`` (n,) bound each
        primitive around its centre. The candidates of a point are its 8
        nearest centres; where the 8th is nearer than the best distance found
        plus the largest radius, also every centre within that reach (pairs
        from ``cKDTree.sparse_distance_matrix``, points grouped by reach): no
        primitive beyond it can be nearer. Only candidates whose bounding
        sphere is nearer than the best so far are measured exactly.
        """
        from scipy.spatial import cKDTree
        k = points.shape[0]
        m = min(_FIRST_CANDIDATES, self.n)
        dist, idx = self.tree.query(points, k=m)
        dist, idx = dist.reshape(k, m), idx.reshape(k, m)
        best = idx[:, 0].copy()
        best_d2 = distance_to(np.arange(k), best)
        lower = np.maximum(dist - radii[idx], 0.0)
        r, c = np.nonzero(lower ** 2 < best_d2[:, None])
        best, best_d2 = _improve(best, best_d2, r, idx[r, c], distance_to)
        if m == self.n:
            return best, best_d2
        reach = np.sqrt(best_d2) + self.radius
        todo = np.flatnonzero(dist[:, -1] < reach)
        # group by reach (powers of two): one pair search per group, in C
        scale = max(self.radius, 1e-300)
        group = np.floor(np.log2(np.maximum(reach[todo] / scale, 1.0))).astype(np.int64)
        for g in np.unique(group):
            rows = todo[group == g]
            pairs = cKDTree(points[rows]).sparse_distance_matrix(self.tree, float(reach[rows].max()),
                                                                 output_type="ndarray")
            pr, pc = rows[pairs["i"]], pairs["j"].astype(np.int64)
            keep = (pairs["v"] <= reach[pr]) & (np.maximum(pairs["v"] - radii[pc], 0.0) ** 2 < best_d2[pr])
            best, best_d2 = _improve(best, best_d2, pr[keep], pc[keep], distance_to)
        return best, best_d2


def _improve(best, best_d2, rows, candidates, distance_to):
    """Replace ``best`` where one of the (rows, candidates) pairs is nearer."""
    if rows.size:
        d2 = distance_to(rows, candidates)
        order = np.lexsort((d2, rows))
        first = np.ones(order.size, dtype=bool)
        first[1:] = rows[order][1:] != rows[order][:-1]
        rr, cc, dd = rows[order][first], candidates[order][first], d2[order][first]
        better = dd < best_d2[rr]
        best[rr[better]] = cc[better]
        best_d2[rr[better]] = dd[better]
    return best, best_d2


class ClosestPoint:
    """The nearest point of a triangle mesh to many query points at once.

    Parameters
    ----------
    vertices : (V, 3) array_like
    faces : (F, 3) int array_like

    Examples
    --------
    >>> from halfedge import shapes
    >>> grid = shapes.grid(4, 4)
    >>> cp = ClosestPoint(grid.positions, grid.fv_indices())
    >>> point, face, bary = cp.query([[0.3, 0.6, 2.0]])
    >>> point.round(12).tolist()
    [[0.3, 0.6, 0.0]]
    """

    def __init__(self, vertices, faces):
        self.vertices = np.asarray(vertices, dtype=np.float64)
        self.faces = np.asarray(faces, dtype=np.int64).reshape(-1, 3)
        tri = self.vertices[self.faces]
        centres = tri.mean(axis=1)
        radius = np.sqrt(np.max(((tri - centres[:, None, :]) ** 2).sum(axis=2), axis=1)) if len(tri) else np.zeros(0)
        self._search = _Search(centres, radius) if len(tri) else None

    def query(self, points):
        """The closest points (k, 3), their faces (k,) and barycentric coordinates (k, 3) in those faces."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if self._search is None:
            raise ValueError("ClosestPoint: the mesh has no faces")
        tri = self.faces

        def distance_to(rows, faces):
            a, b, c = (self.vertices[tri[faces, i]] for i in range(3))
            return squared_distances_to_triangles(points[rows], a, b, c)

        face, _d2 = self._search.nearest(points, distance_to, self._search.radii)
        a, b, c = (self.vertices[tri[face, i]] for i in range(3))
        q, w = closest_points_on_triangles(points, a, b, c)
        return q, face, w

    def distances(self, points) -> np.ndarray:
        """(k,) distance of each point to the mesh."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        q, _f, _w = self.query(points)
        return np.sqrt(dot(q - points, q - points))


class ClosestPointOnSegments:
    """The nearest point of a set of segments (k, 2) of ``vertices`` to many query points at once."""

    def __init__(self, vertices, segments):
        self.vertices = np.asarray(vertices, dtype=np.float64)
        self.segments = np.asarray(segments, dtype=np.int64).reshape(-1, 2)
        a, b = self.vertices[self.segments[:, 0]], self.vertices[self.segments[:, 1]]
        radius = 0.5 * np.sqrt(dot(b - a, b - a))
        self._search = _Search(0.5 * (a + b), radius) if len(a) else None

    def query(self, points):
        """The closest points (k, 3), their segments (k,) and parameters ``t`` (k,) along them."""
        points = np.asarray(points, dtype=np.float64).reshape(-1, 3)
        if self._search is None:
            raise ValueError("ClosestPointOnSegments: there are no segments")
        seg = self.segments

        def distance_to(rows, s):
            q, _ = closest_points_on_segments(points[rows], self.vertices[seg[s, 0]], self.vertices[seg[s, 1]])
            e = q - points[rows]
            return dot(e, e)

        s, _d2 = self._search.nearest(points, distance_to, self._search.radii)
        q, t = closest_points_on_segments(points, self.vertices[seg[s, 0]], self.vertices[seg[s, 1]])
        return q, s, t
