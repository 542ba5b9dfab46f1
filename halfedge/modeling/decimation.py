"""Mesh decimation by edge collapses: quadric error metrics (Garland and Heckbert 1997), in rounds.

:func:`decimate` removes vertices by collapsing edges, cheapest first, until
the mesh has ``target_faces`` faces or no collapse is cheaper than
``target_error``. Two ways to run the same algorithm:

``method="rounds"`` (default)
    each round computes every edge's cost and placement in numpy, tests the
    cheapest candidates (link conditions as ``SurfaceMesh.is_collapse_ok``,
    normal flips, boundary and feature constraints), takes every candidate
    that is the cheapest edge around its two endpoints' one-rings
    (:func:`halfedge.modeling.rounds.independent_collapses`: no two taken
    collapses touch a common face), then, in a few more passes, the cheapest
    of those left between them, and applies them all at once
    (:meth:`halfedge.modeling.rounds.WorkingMesh.collapse`). "Cheapest" is by
    cost bucket (quantiles), finer near the target. Near the target only as
    many as needed are taken, cheapest first.
``method="greedy"``
    the textbook algorithm, for tests and for reading: a priority queue of
    edges, one :meth:`SurfaceMesh.collapse_edge` at a time, each checked
    with :meth:`SurfaceMesh.is_collapse_ok` and by circulating the one-rings.

Cost (``metric="quadric"``): each vertex carries the quadric ``Q = sum_f a_f
K_f`` of the planes of its input faces (``K_f = p p^T``, ``p = (n, -n . x)``,
weighted by area ``a_f``); collapsing ``(a, b)`` to ``x`` costs
``(x, 1)^T (Q_a + Q_b) (x, 1)``, at the ``x`` that minimizes it (a 3x3 solve;
the best point of the segment when the system is singular). Boundary edges
and feature edges (dihedral angle above ``feature_angle``) add planes through
the edge perpendicular to their faces, weighted ``CONSTRAINT_WEIGHT`` times
the squared edge length, and their vertices can only slide along them:
an edge joining a constrained vertex to a free one collapses onto the
constrained vertex, two constrained vertices only along a constrained edge,
and corners (a constrained vertex with other than two constrained edges)
never move. ``metric="edge_length"`` collapses the shortest edge into its
midpoint (the work of ``igl.decimate``), with the same constraints.

Every collapse keeps the surface's topology (manifold, same genus, same
boundary loops): a target below the topology's minimum
(:func:`minimum_faces`) raises; if constraints stop the collapses before the
target, a warning says where it stopped.
"""

from __future__ import annotations

import heapq
import math
import warnings
from collections import namedtuple

import numpy as np
import scipy.sparse as sp

from ..errors import MeshError
from ..mesh import SurfaceMesh
from .carry import carry_face_data, carry_vertex_data
from .rounds import (EXCLUDED, WorkingMesh, collapse_normals_ok, constrained_collapses,
                     independent_collapses_by_rank)
from .vectors import cross, dot

__all__ = [
    "decimate",
    "DecimationMaps",
    "minimum_faces",
    "METRICS",
    "CONSTRAINT_WEIGHT",
    "plane_quadrics",
    "quadric_errors",
    "quadric_minimizers",
]

#: ``metric=`` choices of :func:`decimate`.
METRICS = ("quadric", "edge_length")

#: Weight of the constraint planes of boundary and feature edges, per squared edge length.
CONSTRAINT_WEIGHT = 100.0

#: The index maps of :func:`decimate` (int64 arrays).
#: ``vertices`` (V_out,): the input vertex each output vertex is (the survivor of its collapses);
#: ``faces`` (F_out,): the input face each output face is (with relabelled corners);
#: ``collapsed_into`` (V_in,): the output vertex each input vertex was merged into.
DecimationMaps = namedtuple("DecimationMaps", "vertices faces collapsed_into")

# quadric coefficients: (A00, A01, A02, A11, A12, A22, b0, b1, b2, c) with Q(x) = x^T A x + 2 b^T x + c
_N_COEF = 10

#: Each round considers the cheapest this fraction of the edges (or 3x the collapses still needed, if fewer).
CANDIDATE_FRACTION = 0.5

#: Cost buckets of a round's candidates: within one, the order is pseudo-random (see ``_round_keys``).
COST_BUCKETS = 4

#: ... or about this many times the collapses still needed, if fewer (the last rounds go slower).
NEED_FACTOR = 3.0

#: The optimal point may lie at most this many edge lengths from the edge's midpoint (else: the best point of the
#: edge). Planes of nearly parallel faces meet far away; the quadric is small there but the surface is not.
PLACEMENT_REACH = 1.0

#: Knuth's multiplicative hash (odd: a bijection of 32-bit integers) orders the edges within a cost bucket.
HASH_MULTIPLIER = 2654435761

#: Selection passes per round (each takes independent local minima among the candidates left free).
SELECTION_PASSES = 4

#: Within this many times the target's faces, a round orders its candidates by ``NEAR_TARGET_BUCKETS`` cost
#: buckets instead of ``COST_BUCKETS``, and an edge near an accepted collapse still blocks the dearer buckets'
#: edges around it: the last collapses decide the error, so their order is kept closer to the greedy one.
NEAR_TARGET = 2.0
NEAR_TARGET_BUCKETS = 32

#: The working mesh is compacted (deleted elements dropped) once this fraction of its edges is deleted, and at the end.
COMPACT_FRACTION = 0.25


# ============================================================== quadrics
def plane_quadrics(normals: np.ndarray, points: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """(10, k) quadrics ``w (n . x + d)^2`` of the planes through ``points`` (k, 3) with unit ``normals`` (k, 3).

    Rows ``(A00, A01, A02, A11, A12, A22, b0, b1, b2, c)`` of
    ``Q(x) = x^T A x + 2 b^T x + c``: ``A = w n n^T``, ``b = w d n``, ``c = w d^2``,
    ``d = -n . p``. One row per coefficient (each contiguous: the arithmetic
    of the rounds reads them row by row); quadrics add up.

    >>> Q = plane_quadrics(np.array([[0.0, 0.0, 1.0]]), np.array([[0.0, 0.0, 2.0]]), np.array([1.0]))
    >>> float(quadric_errors(Q, np.array([[5.0, 1.0, 5.0]]))[0])    # squared distance to the plane z = 2
    9.0
    """
    n = np.asarray(normals, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    d = -dot(n, np.asarray(points, dtype=np.float64))
    nx, ny, nz = n[:, 0], n[:, 1], n[:, 2]
    wx, wy, wz = w * nx, w * ny, w * nz
    out = np.empty((_N_COEF, n.shape[0]))
    for row, (u, v) in enumerate(((wx, nx), (wx, ny), (wx, nz), (wy, ny), (wy, nz), (wz, nz),
                                  (wx, d), (wy, d), (wz, d), (w * d, d))):
        np.multiply(u, v, out=out[row])
    return out


def quadric_errors(Q: np.ndarray, x: np.ndarray) -> np.ndarray:
    """(k,) ``Q_i(x_i)`` for quadrics (10, k) and points (k, 3); clamped at 0 (it is a sum of squares)."""
    X, Y, Z = x[:, 0], x[:, 1], x[:, 2]
    q = Q
    value = (X * (q[0] * X + 2 * (q[1] * Y + q[2] * Z + q[6])) + Y * (q[3] * Y + 2 * (q[4] * Z + q[7]))
             + Z * (q[5] * Z + 2 * q[8]) + q[9])
    return np.maximum(value, 0.0)


def quadric_minimizers(Q: np.ndarray, a: np.ndarray, b: np.ndarray):
    """(k, 3) points minimizing each quadric (10, k), and (k,) bool: solved by the 3x3 system.

    The system ``A x = -b`` is solved by Cramer's rule where it is well
    conditioned (``|det A|`` above ``1e-9`` of ``|A00 A11 A22| + |A00 cof00|``);
    elsewhere the point of the segment ``[a, b]`` (k, 3) that minimizes the
    quadric (:func:`segment_minimizers`).
    """
    A00, A01, A02, A11, A12, A22, b0, b1, b2 = Q[:9]
    c00 = A11 * A22 - A12 * A12
    c01 = A02 * A12 - A01 * A22
    c02 = A01 * A12 - A02 * A11
    c11 = A00 * A22 - A02 * A02
    c12 = A01 * A02 - A00 * A12
    c22 = A00 * A11 - A01 * A01
    det = A00 * c00 + A01 * c01 + A02 * c02
    scale = np.abs(A00 * A11 * A22) + np.abs(c00 * A00) + 1e-300
    solved = np.abs(det) > 1e-9 * scale
    inverse = -1.0 / np.where(solved, det, 1.0)
    x = np.empty((Q.shape[1], 3))
    x[:, 0] = (c00 * b0 + c01 * b1 + c02 * b2) * inverse
    x[:, 1] = (c01 * b0 + c11 * b1 + c12 * b2) * inverse
    x[:, 2] = (c02 * b0 + c12 * b1 + c22 * b2) * inverse
    if not solved.all():
        bad = np.flatnonzero(~solved)
        x[bad] = segment_minimizers(Q.take(bad, axis=1), a.take(bad, axis=0), b.take(bad, axis=0))
    return x, solved


def segment_minimizers(Q: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(k, 3) the point of each segment ``[a, b]`` that minimizes its quadric (10, k): a 1-D quadratic in ``t``."""
    d = b - a
    q = Q
    dx, dy, dz = d[:, 0], d[:, 1], d[:, 2]
    ax, ay, az = a[:, 0], a[:, 1], a[:, 2]
    Ad = (q[0] * dx + q[1] * dy + q[2] * dz, q[1] * dx + q[3] * dy + q[4] * dz, q[2] * dx + q[4] * dy + q[5] * dz)
    curvature = dx * Ad[0] + dy * Ad[1] + dz * Ad[2]
    slope = ax * Ad[0] + ay * Ad[1] + az * Ad[2] + dx * q[6] + dy * q[7] + dz * q[8]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(curvature > 1e-300, -slope / curvature, 0.5)
    t = np.clip(np.nan_to_num(t, nan=0.5), 0.0, 1.0)
    return a + t[:, None] * d


# ============================================================== topology
def minimum_faces(mesh) -> int:
    """The fewest faces a triangulation of ``mesh``'s surface (each component's genus and boundary loops) can have.

    Closed orientable genus ``g``: ``2 (V_min - 2 + 2 g)`` with Heawood's
    ``V_min = ceil((7 + sqrt(1 + 48 g)) / 2)`` (10 for ``g = 2``): 4 faces
    for a sphere (the tetrahedron), 14 for a torus (Moebius-Csaszar).
    With ``b`` boundary loops: ``5 b - 4 + 4 g`` (each loop at least a
    triangle, no interior vertex; a disk needs 1 face). Summed over the
    components with faces. :func:`decimate` refuses a smaller target.

    >>> from halfedge import shapes
    >>> minimum_faces(shapes.icosphere(2)), minimum_faces(shapes.torus(12, 8)), minimum_faces(shapes.disk(3))
    (4, 14, 1)
    """
    total = 0
    for genus, loops in _components_topology(mesh):
        if loops == 0:
            v_min = 10 if genus == 2 else math.ceil((7 + math.sqrt(1 + 48 * genus)) / 2)
            total += 2 * (v_min - 2 + 2 * genus)
        else:
            total += 5 * loops - 4 + 4 * genus
    return total


def _components_topology(mesh):
    """[(genus, boundary loops)] of each connected component that has faces."""
    labels = np.asarray(mesh.connected_components())
    tail = np.asarray(mesh.halfedge_tail)
    fv = np.asarray(mesh.fv_indices())
    n_c = int(labels.max()) + 1 if labels.size else 0
    v = np.bincount(labels, minlength=n_c)
    e = np.bincount(labels[tail[0::2]], minlength=n_c)
    f = np.bincount(labels[fv[:, 0]], minlength=n_c) if fv.size else np.zeros(n_c, dtype=np.int64)
    loops = np.zeros(n_c, dtype=np.int64)
    for loop in mesh.boundary_loop_vertices():
        loops[labels[loop[0]]] += 1
    out = []
    for c in np.flatnonzero(f > 0):
        chi = int(v[c] - e[c] + f[c])
        out.append(((2 - chi - int(loops[c])) // 2, int(loops[c])))
    return out


# ============================================================== setup shared by both paths
def _check_arguments(mesh, target_faces, target_error, metric, feature_angle, max_normal_deviation, method):
    if not isinstance(mesh, SurfaceMesh):
        raise MeshError(f"decimate needs a halfedge.SurfaceMesh, got {type(mesh).__name__}")
    if mesh.has_garbage():
        raise MeshError("decimate: the mesh has deleted elements; call mesh.garbage_collection() first")
    mesh.require_triangles("decimate")
    if mesh.n_faces == 0:
        raise MeshError("decimate: the mesh has no faces")
    if metric not in METRICS:
        raise MeshError(f"decimate: metric must be one of {', '.join(METRICS)}, got {metric!r}")
    if method not in ("rounds", "greedy"):
        raise MeshError(f"decimate: method must be 'rounds' or 'greedy', got {method!r}")
    if target_faces is None and target_error is None:
        raise MeshError("decimate: give target_faces (a face count) or target_error (a distance), or both")
    if target_faces is not None:
        if isinstance(target_faces, bool) or int(target_faces) != target_faces or target_faces < 0:
            raise MeshError(f"decimate: target_faces must be a non-negative integer, got {target_faces!r}")
        target_faces = int(target_faces)
        low = minimum_faces(mesh)
        if target_faces < low:
            topology = ", ".join(f"genus {g} with {b} boundary loop(s)" for g, b in _components_topology(mesh))
            raise MeshError(f"decimate: target_faces={target_faces} is below the topology's minimum of {low} faces "
                            f"({topology}); collapses keep the topology, so at least {low} faces remain")
    if target_error is not None:
        target_error = float(target_error)
        if not target_error >= 0 or not math.isfinite(target_error):
            raise MeshError(f"decimate: target_error must be a finite distance >= 0, got {target_error!r}")
    if feature_angle is not None:
        feature_angle = float(feature_angle)
        if not 0 < feature_angle <= 180:
            raise MeshError(f"decimate: feature_angle must lie in (0, 180] degrees or be None, got {feature_angle}")
    max_normal_deviation = float(max_normal_deviation)
    if not 0 < max_normal_deviation <= 180:
        raise MeshError(f"decimate: max_normal_deviation must lie in (0, 180] degrees, got {max_normal_deviation}")
    return target_faces, target_error, feature_angle, max_normal_deviation


def _initial_quadrics(X, fv, face_of_h, tail, nxt, feature_angle, preserve_boundary):
    """Vertex quadrics (10, V), vertex weights (V,), constrained (boundary or feature) edges (E,) and vertices (V,)."""
    n_v = X.shape[0]
    corners = np.ascontiguousarray(fv.T)          # contiguous columns: take and bincount copy strided indices
    x0, x1, x2 = (X.take(corners[c], axis=0) for c in range(3))      # take: several times faster than X[idx]
    N = cross(x1 - x0, x2 - x0)
    double_area = np.sqrt(dot(N, N))
    with np.errstate(invalid="ignore", divide="ignore"):
        n = np.where(double_area[:, None] > 0, N / double_area[:, None], 0.0)
    area = 0.5 * double_area
    K = plane_quadrics(n, x0, area)
    Q = np.zeros((_N_COEF, n_v))
    weight = np.zeros(n_v)
    for c in range(3):                                     # each face's quadric to its three corners
        for i in range(_N_COEF):
            Q[i] += np.bincount(corners[c], weights=K[i], minlength=n_v)
        weight += np.bincount(corners[c], weights=area, minlength=n_v)
    n_e = tail.size // 2
    f0, f1 = face_of_h[0::2], face_of_h[1::2]
    boundary = (f0 < 0) | (f1 < 0)
    feature = np.zeros(n_e, dtype=bool)
    if feature_angle is not None:
        inner = ~boundary
        cos = dot(n.take(np.maximum(f0, 0), axis=0), n.take(np.maximum(f1, 0), axis=0))
        feature = inner & (cos < math.cos(math.radians(feature_angle)))
    constrained_edge = feature | (boundary if preserve_boundary else np.zeros(n_e, dtype=bool))
    # constraint planes through each constrained edge, perpendicular to each of its faces
    h = np.arange(tail.size)
    sides = h[constrained_edge[h >> 1] & (face_of_h >= 0)]
    if sides.size:
        a, b = tail[sides], tail[sides ^ 1]
        d = X[b] - X[a]
        length2 = dot(d, d)
        m = cross(d, n[face_of_h[sides]])
        norm = np.linalg.norm(m, axis=1)
        good = norm > 0
        m = m[good] / norm[good, None]
        C = plane_quadrics(m, X[a[good]], CONSTRAINT_WEIGHT * length2[good])
        for end in (a[good], b[good]):
            for i in range(_N_COEF):
                Q[i] += np.bincount(end, weights=C[i], minlength=n_v)
    constrained = np.zeros(n_v, dtype=bool)
    e = np.flatnonzero(constrained_edge)
    constrained[tail[2 * e]] = True
    constrained[tail[2 * e + 1]] = True
    return Q, weight, constrained_edge, constrained


def _corners(constrained, constrained_edge, tail, n_v):
    """Constrained vertices with other than two constrained edges."""
    e = np.flatnonzero(constrained_edge)
    count = np.bincount(np.concatenate([tail[2 * e], tail[2 * e + 1]]), minlength=n_v)
    return constrained & (count != 2)


def _plan(X, Q, weight, a, b, constrained, corner, constrained_edge, metric):
    """For edges (a, b): which end goes (0: a, 1: b), the merged point (k, 3), the cost and the error (distance).

    Invalid collapses (constraints) get an infinite cost.
    """
    ca, cb = constrained.take(a), constrained.take(b)
    ka, kb = corner.take(a), corner.take(b)
    Qab = Q.take(a, axis=1) + Q.take(b, axis=1)          # take: 1.5-4x faster than fancy indexing here
    xa, xb = X.take(a, axis=0), X.take(b, axis=0)
    if metric == "quadric":
        point, _ = quadric_minimizers(Qab, xa, xb)
        if PLACEMENT_REACH is not None:
            mid, d = 0.5 * (xa + xb), xb - xa
            off = point - mid
            far = dot(off, off) > PLACEMENT_REACH ** 2 * dot(d, d)
            if far.any():
                far = np.flatnonzero(far)
                point[far] = segment_minimizers(Qab.take(far, axis=1), xa.take(far, axis=0), xb.take(far, axis=0))
    else:
        point = 0.5 * (xa + xb)
    along = ca & cb & constrained_edge
    if metric == "quadric" and along.any():
        along = np.flatnonzero(along)
        point[along] = segment_minimizers(Qab.take(along, axis=1), xa.take(along, axis=0), xb.take(along, axis=0))
    keep_a, keep_b, invalid = constrained_collapses(ca, cb, ka, kb, constrained_edge)
    point[keep_a] = xa[keep_a]
    point[keep_b] = xb[keep_b]
    remove = np.where(keep_a, 1, 0)                        # remove b when a is kept, else a
    if metric == "quadric":
        cost = quadric_errors(Qab, point)
        with np.errstate(divide="ignore", invalid="ignore"):
            error = np.sqrt(cost / np.maximum(weight[a] + weight[b], 1e-300))
    else:
        d = xa - xb
        cost = dot(d, d)
        error = np.sqrt(cost)
    cost = np.where(invalid, np.inf, cost)
    return remove, point, cost, error


# ============================================================== rounds

def _select_round(W, a, b, keys, cost, remove, point, faces_gone, need, cos_limit, near_target=False):
    """The collapses of one round: local minima of ``keys``, checked, in passes, as a greedy loop would take them.

    Each pass takes the independent local minima
    (:func:`halfedge.modeling.rounds.independent_collapses_by_rank`) of the
    keys of the candidates still competing and checks them (link conditions,
    normals). A checked edge leaves the competition (accepted, or rejected as
    a greedy loop would skip it), and so does every edge near an accepted
    collapse (an end in its closed one-ring): it cannot be taken this round.
    So the later passes fill the space between the accepted collapses. Within
    a cost bucket the keys are in hash order anyway; cheaper buckets still go
    first. ``near_target``: an edge that leaves for being near an accepted
    collapse keeps blocking the candidates of dearer buckets around it (as a
    ``blockers`` key just after its own bucket's), so that a fill pass does not
    take an edge while a cheaper neighbour waits for the next round. Passes
    repeat until enough faces go or nothing is found; then the cheapest that
    are needed are returned.
    """
    n_v = W.n_vertices
    accepted = []
    found = 0
    blocked = np.zeros(n_v, dtype=bool)
    rank = keys.copy()
    competing = np.flatnonzero(rank < EXCLUDED)
    blockers = np.full(n_v + 1, EXCLUDED, dtype=np.int64) if near_target else None
    passes = 0
    while passes < SELECTION_PASSES and competing.size:
        # slot n_v: deleted edges' -1
        chosen = independent_collapses_by_rank((a, b), rank, n_v + 1, competing, blockers)
        if not chosen.size:
            break
        h = 2 * chosen + remove.take(chosen)
        both = W.outgoing(np.concatenate([W.tail.take(h), W.tail.take(h ^ 1)]))     # one walk for both ends
        rings = both[: h.size], both[h.size:]
        ok = W.collapse_ok(h, rings=rings)
        check = np.flatnonzero(ok)
        if check.size:
            ok[check] = collapse_normals_ok(W, h.take(check), point.take(chosen.take(check), axis=0), cos_limit,
                                             (rings[0].take(check, axis=0), rings[1].take(check, axis=0)))
        rank[chosen] = EXCLUDED
        good = np.flatnonzero(ok)
        if not good.size:
            competing = competing[rank.take(competing) < EXCLUDED]
            continue                               # only rejections: the next pass sees their neighbours
        passes += 1
        accepted.append(chosen.take(good))
        found += int(faces_gone.take(chosen.take(good)).sum())
        if found >= need:
            break
        # the accepted collapses' ends and their neighbours (the tips of their outgoing halfedges)
        blocked[a.take(chosen.take(good))] = True
        blocked[b.take(chosen.take(good))] = True
        for ring in rings:
            out = ring.take(good, axis=0).ravel()
            blocked[W.tail.take(out.take(np.flatnonzero(out >= 0)) ^ 1)] = True
        alive = rank.take(competing) < EXCLUDED
        near = blocked.take(a.take(competing)) | blocked.take(b.take(competing))
        if near_target:                # they still block the edges of dearer buckets around them
            waiting = competing[alive & near]
            key = rank.take(waiting) | (np.int64(1) << 32)        # after their bucket's candidates
            np.minimum.at(blockers, a.take(waiting), key)
            np.minimum.at(blockers, b.take(waiting), key)
        competing = competing[alive & ~near]
    if not accepted:
        return np.zeros(0, dtype=np.int64)
    chosen = np.concatenate(accepted)
    chosen = chosen[np.argsort(cost[chosen], kind="stable")]
    gone = np.cumsum(faces_gone[chosen])
    return chosen[: int(np.searchsorted(gone, need)) + 1]


def _round_keys(cost, need, buckets=COST_BUCKETS, ids=None):
    """(E,) distinct int64 keys of the round's candidates (:data:`EXCLUDED` for the others), or None.

    The candidates are the cheapest ``CANDIDATE_FRACTION`` of the edges (or
    about 3x the collapses still needed, if fewer), from the quantiles of an
    even sample of the finite costs. A key is the candidate's cost bucket
    (``buckets`` quantiles of the candidates) then a hash of its edge id:
    a cost field is smooth over the surface, so its local minima are few;
    within one bucket the hash order (a bijection of 32-bit integers, so keys
    are distinct) has dense local minima. Cheaper buckets still go first.
    ``ids`` (E,): the id of each edge in the compacted mesh, if the mesh has deleted edges (their costs are inf).
    """
    finite = np.flatnonzero(np.isfinite(cost))
    if not finite.size:
        return None
    values = cost.take(finite)
    sample = np.sort(values[:: max(1, values.size // 4096)])
    n_edges = cost.size if ids is None else int(ids[-1]) + 1                # live edges
    fraction = min(CANDIDATE_FRACTION * n_edges, max(64, NEED_FACTOR * need)) / values.size
    if fraction < 1.0:
        cut = sample[min(sample.size - 1, int(fraction * sample.size))]
        inside = values <= cut
        finite, values = finite.compress(inside), values.compress(inside)
        sample = sample[sample <= cut]
    if buckets == 0:                        # exact cost order
        keys = np.full(cost.size, EXCLUDED, dtype=np.int64)
        keys[finite[np.argsort(values, kind="stable")]] = np.arange(finite.size)
        return keys
    bounds = sample[(np.arange(1, buckets) * sample.size) // buckets]
    if bounds.size <= 4:                                     # how many bounds each value reaches: a few compares
        bucket = np.zeros(values.size, dtype=np.int64)       # are faster than searchsorted
        for bound in bounds:
            bucket += values >= bound
    else:
        bucket = np.searchsorted(bounds, values, side="right").astype(np.int64)
    hashed = finite if ids is None else ids.take(finite)
    mix = (hashed.astype(np.uint64) * np.uint64(HASH_MULTIPLIER)) % np.uint64(4294967296)     # Knuth's hash
    keys = np.full(cost.size, EXCLUDED, dtype=np.int64)
    keys[finite] = (bucket << 33) | mix.astype(np.int64)       # bit 32: see _select_round
    return keys


def _decimate_rounds(mesh, target_faces, target_error, metric, feature_angle, preserve_boundary, cos_limit,
                     progress):
    W = WorkingMesh(mesh)
    n_in = W.n_vertices
    X = W.positions
    Q, weight, constrained_edge, constrained = _initial_quadrics(
        X, W.face_vertices(), W.face, W.tail, W.next, feature_angle, preserve_boundary)
    corner = _corners(constrained, constrained_edge, W.tail, n_in)
    origin = np.arange(n_in)                      # input id of each current vertex
    owner = np.arange(n_in)                       # current id of each input vertex
    face_origin = np.arange(W.n_faces)
    target = target_faces if target_faces is not None else 0
    n_faces = W.n_faces
    bar = _progress_bar(progress, n_faces - target)
    plan = v1 = None                         # plan: (remove, point, cost, error) of every edge
    compacted = True
    while n_faces > target:
        tail = W.tail
        # the ends, contiguous (take copies a strided index array each call); -1 at deleted edges
        a, b = tail[0::2].copy(), tail[1::2].copy()
        if plan is None:
            plan = _plan(W.positions, Q, weight, a, b, constrained, corner, constrained_edge, metric)
        else:                                  # only the edges at a merged vertex changed
            dirty = np.zeros(W.n_vertices + 1, dtype=bool)      # the last slot stands for a deleted edge's -1
            dirty[v1] = True
            redo = np.flatnonzero(dirty.take(a) | dirty.take(b))
            for array, value in zip(plan, _plan(W.positions, Q, weight, a.take(redo), b.take(redo), constrained,
                                                corner, constrained_edge.take(redo), metric)):
                array[redo] = value
            if not compacted:
                plan[2][W.edge_deleted] = np.inf
        remove, point, cost, error = plan
        if target_error is not None:
            cost = np.where(error <= target_error, cost, np.inf)
        boundary_edge = W.boundary_edges()
        faces_gone = np.where(boundary_edge, 1, 2)
        need = n_faces - target
        ids = None if compacted else np.cumsum(~W.edge_deleted) - 1     # the ids a compact mesh would give
        near_target = n_faces <= NEAR_TARGET * target
        keys = _round_keys(cost, need, NEAR_TARGET_BUCKETS if near_target else COST_BUCKETS, ids)
        if keys is None:
            break
        chosen = _select_round(W, a, b, keys, cost, remove, point, faces_gone, need, cos_limit, near_target)
        if not chosen.size:
            break
        h = 2 * chosen + remove[chosen]
        v0, v1 = tail[h], tail[h ^ 1]
        # carry the bookkeeping to the survivor v1 before the arrays change
        for row in Q:                          # row by row: 3x faster than Q[:, v1] += Q[:, v0]
            row[v1] += row.take(v0)
        weight[v1] += weight[v0]
        constrained[v1] |= constrained[v0]
        corner[v1] |= corner[v0]
        inner = W.face[h] >= 0
        hn, hp = W.next[h], W.prev[h]
        constrained_edge[hn[inner] >> 1] |= constrained_edge[hp[inner] >> 1]
        o = h ^ 1
        inner_o = W.face[o] >= 0
        on, op = W.next[o], W.prev[o]
        constrained_edge[op[inner_o] >> 1] |= constrained_edge[on[inner_o] >> 1]
        merged = np.arange(W.n_vertices)
        merged[v0] = v1
        owner = merged.take(owner)
        W.collapse(h, point[chosen])
        removed = int(faces_gone[chosen].sum())
        n_faces -= removed
        compacted = n_faces <= target or W.edge_deleted.sum() > COMPACT_FRACTION * W.n_edges
        if compacted:
            maps = W.compact()
            kept_v, kept_e = maps.vertices >= 0, maps.edges >= 0
            owner = maps.vertices.take(owner)
            v1 = maps.vertices.take(v1)
            Q, weight = Q.compress(kept_v, axis=1), weight.compress(kept_v)
            constrained, corner = constrained.compress(kept_v), corner.compress(kept_v)
            origin = origin.compress(kept_v)
            constrained_edge = constrained_edge.compress(kept_e)
            face_origin = face_origin.compress(maps.faces >= 0)
            plan = tuple(array.compress(kept_e, axis=0) for array in plan)   # 4x faster than array[mask] on (E, 3)
        if bar is not None:
            bar.update(removed)
    if bar is not None:
        bar.close()
    if not compacted:
        maps = W.compact()
        owner = maps.vertices.take(owner)
        origin = origin.compress(maps.vertices >= 0)
        face_origin = face_origin.compress(maps.faces >= 0)
    out = W.to_mesh()
    return out, origin, face_origin, owner


def _progress_bar(progress, total):
    if not progress or total <= 0:
        return None
    try:
        from tqdm import tqdm
    except ImportError:                                  # pragma: no cover - tqdm is in the viz extra
        return None
    return tqdm(total=int(total), desc="decimate", unit="faces", leave=False, disable=None)


# ============================================================== greedy reference
def _decimate_greedy(mesh, target_faces, target_error, metric, feature_angle, preserve_boundary, cos_limit):
    """The textbook loop: a priority queue, one checked ``collapse_edge`` at a time (small meshes)."""
    work = SurfaceMesh(np.asarray(mesh.positions), mesh.fv_indices())
    X = np.array(work.positions)
    fv = np.asarray(work.fv_indices())
    tail = np.asarray(work.halfedge_tail)
    Q, weight, constrained_edge_mask, constrained = _initial_quadrics(
        X, fv, np.asarray(work.halfedge_face), tail, np.asarray(work.halfedge_next), feature_angle,
        preserve_boundary)
    corner = _corners(constrained, constrained_edge_mask, tail, work.n_vertices)
    constrained_edges = {frozenset((int(tail[2 * e]), int(tail[2 * e + 1])))
                         for e in np.flatnonzero(constrained_edge_mask)}
    origin = list(range(work.n_vertices))
    merged_into = list(range(work.n_vertices))          # a removed vertex points to the vertex it went into
    target = target_faces if target_faces is not None else 0
    stamp = [0] * work.n_vertices
    heap = []

    def plan(e):
        a, b = work.edge_vertices(e)
        on = np.array([frozenset((a, b)) in constrained_edges])
        remove, point, cost, error = _plan(X, Q, weight, np.array([a]), np.array([b]), constrained, corner, on,
                                           metric)
        if target_error is not None and error[0] > target_error:
            return None
        return a, b, int(remove[0]), point[0], float(cost[0])

    def push(e):
        p = plan(e)
        if p is not None and math.isfinite(p[4]):
            a, b = p[0], p[1]
            heapq.heappush(heap, (p[4], e, a, b, stamp[a], stamp[b]))

    def simplicial(a, b):
        """The two conditions WorkingMesh.collapse_ok adds to is_collapse_ok, by circulation."""
        h = next(g for g in work.outgoing_halfedges(a) if work.tip(g) == b)
        faces = sum(1 for g in (h, work.twin(h)) if not work.is_boundary_halfedge(g))
        for g in (h, work.twin(h)):
            if not work.is_boundary_halfedge(g):
                corner_v = work.tip(work.next(g))
                low = 2 if work.is_boundary_vertex(corner_v) else 3
                if work.degree(corner_v) - 1 < low:
                    return False
        low = 2 if (work.is_boundary_vertex(a) or work.is_boundary_vertex(b)) else 3
        return work.degree(a) + work.degree(b) - 2 - faces >= low

    def normals_ok(a, b, point):
        for v in (a, b):
            for f in work.adjacent_faces(v):
                corners = list(work.face_vertices(f))
                if a in corners and b in corners:
                    continue
                old = [X[c] for c in corners]
                new = [point if c in (a, b) else X[c] for c in corners]
                n_old = np.cross(old[1] - old[0], old[2] - old[0])
                e1, e2 = new[1] - new[0], new[2] - new[0]
                n_new = np.cross(e1, e2)
                lengths = e1 @ e1 + e2 @ e2 + (e2 - e1) @ (e2 - e1)
                if not (n_old @ n_new > cos_limit * np.linalg.norm(n_old) * np.linalg.norm(n_new)):
                    return False
                if not 2 * np.linalg.norm(n_new) > 1e-10 * lengths:
                    return False
        return True

    for e in range(work.n_edges):
        push(e)
    n_faces = work.n_faces
    while n_faces > target and heap:
        cost, e, a, b, sa, sb = heapq.heappop(heap)
        if work.is_deleted_edge(e) or stamp[a] != sa or stamp[b] != sb:
            continue
        if not work.is_collapse_ok(e) or not simplicial(a, b):
            continue
        _a, _b, remove, point, _cost = plan(e)
        if not normals_ok(a, b, point):
            continue
        gone = 2 - int(work.is_boundary_edge(e))
        if n_faces - gone < target - 1:
            continue
        survivor = work.collapse_edge(e, 1.0)             # tail(2e) = a goes, b survives (ids only)
        removed_vertex = a if survivor == b else b
        kept_origin = origin[b] if remove == 0 else origin[a]
        for other in [w for w in work.adjacent_vertices(survivor)]:
            key = frozenset((removed_vertex, other))
            if key in constrained_edges:
                constrained_edges.discard(key)
                constrained_edges.add(frozenset((survivor, other)))
        constrained_edges.discard(frozenset((a, b)))
        X[survivor] = point
        Q[:, survivor] = Q[:, a] + Q[:, b]
        weight[survivor] = weight[a] + weight[b]
        constrained[survivor] = constrained[a] | constrained[b]
        corner[survivor] = corner[a] | corner[b]
        origin[survivor] = kept_origin
        merged_into[removed_vertex] = survivor
        n_faces -= gone
        # only the survivor's quadric and position changed: its edges get new costs (the entries of the
        # others stay right; their link and normal conditions are checked again when they are popped)
        stamp[survivor] += 1
        stamp[removed_vertex] += 1
        for g in list(work.outgoing_halfedges(survivor)):
            push(work.edge(g))
    owner = []
    for v in range(len(merged_into)):                    # follow each vertex to the one that survived
        w = v
        while merged_into[w] != w:
            w = merged_into[w]
        owner.append(w)
    maps = work.garbage_collection()
    kept = np.flatnonzero(maps.vertices >= 0)
    out = SurfaceMesh(X[kept], work.fv_indices())
    face_origin = np.flatnonzero(maps.faces >= 0)
    return out, np.asarray(origin)[kept], face_origin, maps.vertices[np.asarray(owner)]


# ============================================================== the function
def decimate(mesh, target_faces: int | None = None, target_error: float | None = None, metric: str = "quadric", *,
             feature_angle: float | None = 60.0, preserve_boundary: bool = True, max_normal_deviation: float = 90.0,
             method: str = "rounds", progress: bool = False):
    """Simplify a triangle mesh by edge collapses (Garland and Heckbert 1997): ``(mesh, maps)``.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh (any genus, with or without boundary). Not changed.
    target_faces : int, optional
        Stop when at most this many faces remain (the result has
        ``target_faces`` or ``target_faces - 1`` faces: an interior collapse
        removes two). At least :func:`minimum_faces` (else ``MeshError``).
    target_error : float, optional
        Collapse only while the error stays at most this distance: for
        ``"quadric"`` the root-mean-square distance of the merged vertex to
        the planes of the input faces it stands for (area-weighted), for
        ``"edge_length"`` the edge's length. With both targets, whichever
        comes first stops.
    metric : {"quadric", "edge_length"}
        Quadric error with optimal placement (default), or shortest edge first
        into its midpoint (``igl.decimate``'s choice).
    feature_angle : float or None
        Edges whose faces meet at a dihedral angle above this (degrees) are
        features: kept like the boundary. None: no features.
    preserve_boundary : bool
        Boundary vertices slide only along the boundary (default). False
        treats boundary edges like interior ones (the boundary may shrink).
    max_normal_deviation : float
        A collapse may not turn any remaining face's normal by more than this
        (degrees; 90 rejects the fold-overs, default).
    method : {"rounds", "greedy"}
        Independent collapses in rounds, in numpy (default), or the
        one-at-a-time reference (a priority queue, small meshes).
    progress : bool
        Show a progress bar (tqdm) on a terminal.

    Returns
    -------
    mesh : SurfaceMesh
        A new triangle mesh, manifold, with the input's genus and boundary
        loops. ``vertex_data``: floats are the mean over the input vertices
        merged into each vertex, other dtypes the surviving input vertex's
        row; ``face_data``: each face keeps its input face's row.
    maps : DecimationMaps
        ``vertices`` (V_out,) input id of each output vertex (as libigl's ``I``),
        ``faces`` (F_out,) input id of each output face (libigl's ``J``),
        ``collapsed_into`` (V_in,) output vertex of each input vertex.

    Raises
    ------
    MeshError
        No target, a target below the topology's minimum, a bad option,
        polygon faces (``NotATriangleMeshError``).

    Warns
    -----
    UserWarning
        When the constraints (boundary, features, link conditions, normal
        flips) stop the collapses above ``target_faces``.

    Examples
    --------
    >>> from halfedge import shapes
    >>> coarse, maps = decimate(shapes.icosphere(3), target_faces=200)
    >>> coarse.n_faces, coarse.euler_characteristic(), maps.collapsed_into.shape
    (200, 2, (642,))
    """
    target_faces, target_error, feature_angle, max_normal_deviation = _check_arguments(
        mesh, target_faces, target_error, metric, feature_angle, max_normal_deviation, method)
    cos_limit = math.cos(math.radians(max_normal_deviation))
    if method == "rounds":
        out, origin, face_origin, owner = _decimate_rounds(
            mesh, target_faces, target_error, metric, feature_angle, bool(preserve_boundary), cos_limit, progress)
    else:
        out, origin, face_origin, owner = _decimate_greedy(
            mesh, target_faces, target_error, metric, feature_angle, bool(preserve_boundary), cos_limit)
    if target_faces is not None and out.n_faces > target_faces and target_error is None:
        warnings.warn(f"decimate: stopped at {out.n_faces} faces (target {target_faces}): no remaining collapse "
                      "keeps the mesh manifold with its boundary, features and face orientations", stacklevel=2)
    maps = DecimationMaps(np.asarray(origin, dtype=np.int64), np.asarray(face_origin, dtype=np.int64),
                          np.asarray(owner, dtype=np.int64))
    n_in = mesh.n_vertices
    cluster = sp.csr_matrix((np.ones(n_in), (maps.collapsed_into, np.arange(n_in))), shape=(out.n_vertices, n_in))
    sizes = np.asarray(cluster.sum(axis=1)).ravel()
    mean = sp.diags(1.0 / np.maximum(sizes, 1)) @ cluster
    survivor = sp.csr_matrix((np.ones(out.n_vertices), (np.arange(out.n_vertices), maps.vertices)),
                             shape=(out.n_vertices, n_in))
    _carry_decimated(mesh, out, mean, survivor)
    carry_face_data(mesh, out, maps.faces)
    return out, maps


def _carry_decimated(mesh, out, mean, survivor) -> None:
    """Floats: the cluster mean; other dtypes: the survivor's row."""
    floats = {k: v for k, v in mesh.vertex_data.items() if np.issubdtype(np.asarray(v).dtype, np.inexact)}
    carry_vertex_data(mesh, out, survivor)
    for name, rows in floats.items():
        rows = np.asarray(rows)
        out.vertex_data[name] = np.asarray(mean @ rows.reshape(rows.shape[0], -1)).reshape(
            (out.n_vertices,) + rows.shape[1:]).astype(rows.dtype, copy=False)
