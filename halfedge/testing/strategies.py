"""Hypothesis strategies for random manifold meshes, for property-based tests.

Every strategy draws a :class:`halfedge.SurfaceMesh` that is a valid
oriented 2-manifold (``mesh.validate()`` passes), with faces
counter-clockwise around the outward normal, and with known topology:

==============================  =====================  ==============  ============
strategy                        surface                boundary loops  chi
==============================  =====================  ==============  ============
:func:`delaunay_disks`          flat disk in z = 0     1               1
:func:`convex_hull_spheres`     convex sphere          0               2
:func:`perturbed_tori`          bumpy torus            0               0
:func:`multi_boundary_meshes`   disk/sphere/tube with  >= 2            2 - loops
                                holes
:func:`perturbed_quad_grids`    flat quad grid in a    1               1
                                random plane
==============================  =====================  ==============  ============

:func:`meshes` draws from any of them. All strategies share the keyword
arguments

``min_points``, ``max_points``
    Range of the number of points the surface is built from (the vertex
    count, except that :func:`multi_boundary_meshes` removes one vertex per
    hole).
``min_angle``
    If given (degrees), only meshes whose smallest triangle corner angle is
    at least this are drawn, so that numerical identities can be tested with
    a fixed tolerance. Up to about 20 degrees works well; with a larger
    bound hypothesis may give up (``FailedHealthCheck``). Without it, no
    corner angle is below ``ANGLE_FLOOR`` (1 degree) anyway.
``relabel``
    Randomly permute the vertices and the faces and rotate each face's
    vertex list (orientation is kept), so a test cannot rely on the
    generator's ordering.
``polygons``
    Merge some pairs of adjacent triangles into (convex, possibly
    non-planar) quads; at least one pair is merged whenever one can be.

Randomness comes from hypothesis: the sizes are drawn as integers (they
shrink towards small meshes) and the geometry from a numpy generator seeded
by a drawn integer, so failures replay and shrink.

Examples
--------
>>> from hypothesis import given, settings
>>> from halfedge.testing import meshes
>>> @settings(max_examples=20, deadline=None)
... @given(meshes(kind="closed"))
... def test_closed_euler(mesh):
...     assert mesh.euler_characteristic() in (0, 2)
>>> test_closed_euler()
"""

from __future__ import annotations

import functools
import inspect
from collections import namedtuple
from typing import Iterable

import numpy as np
from hypothesis import assume
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.spatial import ConvexHull, Delaunay

from ..mesh import SurfaceMesh
from ..shapes import grid_faces

__all__ = [
    "delaunay_disks",
    "convex_hull_spheres",
    "perturbed_tori",
    "multi_boundary_meshes",
    "perturbed_quad_grids",
    "meshes",
    "MESH_KINDS",
    "ANGLE_FLOOR",
]

#: Names accepted by ``meshes(kind=...)``, and the strategy each stands for.
MESH_KINDS = {
    "disk": ("disk",),
    "sphere": ("sphere",),
    "torus": ("torus",),
    "multi_boundary": ("multi_boundary",),
    "closed": ("sphere", "torus"),
    "boundary": ("disk", "multi_boundary"),
    "any": ("disk", "sphere", "torus", "multi_boundary"),
}

_SEEDS = st.integers(min_value=0, max_value=2**32 - 1)
_AREA_EPS = 1e-10      # relative to the squared point spacing
#: No drawn mesh has a triangle corner angle below this (degrees), even
#: without ``min_angle``: nearly degenerate triangles make numerical
#: identities fail for reasons that are not bugs.
ANGLE_FLOOR = 1.0


# ======================================================== geometry helpers
def _corner_angles(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 3) corner angles in degrees; column i is the angle at faces[:, i]."""
    p = vertices[faces]
    angles = np.empty(faces.shape, dtype=float)
    for i in range(3):
        u = p[:, (i + 1) % 3] - p[:, i]
        w = p[:, (i + 2) % 3] - p[:, i]
        angles[:, i] = np.arctan2(np.linalg.norm(np.cross(u, w), axis=1), np.einsum("ij,ij->i", u, w))
    return np.degrees(angles)


def _face_normals(vertices: np.ndarray, faces: np.ndarray) -> np.ndarray:
    """(F, 3) area vectors (twice the area times the unit normal)."""
    p = vertices[faces]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


def _random_rotation(rng: np.random.Generator) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    return q


def _dart_throw(rng, sample, n: int, separation: float, existing: np.ndarray) -> np.ndarray:
    """``n`` points from ``sample(rng, k)``, each ``>= separation`` from all others.

    The separation shrinks by 20% whenever 20 n candidates in a row fail,
    so it always terminates with exactly ``n`` points.
    """
    accepted = [p for p in existing]
    dim = existing.shape[1]
    out = []
    failures = 0
    while len(out) < n:
        for candidate in sample(rng, 64):
            if accepted:
                distance = np.min(np.linalg.norm(np.asarray(accepted) - candidate, axis=1))
            else:
                distance = np.inf
            if distance >= separation:
                accepted.append(candidate)
                out.append(candidate)
                failures = 0
                if len(out) == n:
                    break
            else:
                failures += 1
                if failures > 20 * n:
                    separation *= 0.8
                    failures = 0
    return np.asarray(out, dtype=float).reshape(-1, dim)


def _spacing(n_points: int, area: float, perimeter: float) -> float:
    """Hexagonal-lattice spacing h with ``perimeter / h + area / (sqrt(3)/2 h^2) = n``."""
    a = area / (np.sqrt(3.0) / 2.0)
    x = (-perimeter + np.sqrt(perimeter**2 + 4.0 * a * n_points)) / (2.0 * a)
    return 1.0 / x


# ======================================================== surface builders
def _delaunay_disk_arrays(rng: np.random.Generator, n_points: int, spaced: bool):
    """Delaunay triangulation of a jittered boundary circle plus interior points."""
    h = _spacing(n_points, np.pi, 2.0 * np.pi)
    n_boundary = int(np.clip(round(2.0 * np.pi / h), 3, n_points))
    n_interior = n_points - n_boundary
    jitter = 0.1 if spaced else 0.3
    theta = 2.0 * np.pi * (np.arange(n_boundary) + rng.uniform(-jitter, jitter, n_boundary)
                           + rng.uniform()) / n_boundary
    boundary = np.stack([np.cos(theta), np.sin(theta)], axis=1)
    gaps = np.diff(np.append(theta, theta[0] + 2.0 * np.pi))
    inradius = float(np.min(np.cos(gaps / 2.0)))     # of the boundary polygon
    rho = 0.95 * inradius

    def sample(rng, k):
        r = rho * np.sqrt(rng.uniform(size=k))
        a = rng.uniform(0.0, 2.0 * np.pi, size=k)
        return np.stack([r * np.cos(a), r * np.sin(a)], axis=1)

    separation = h * (0.5 if spaced else rng.uniform(0.02, 0.6))
    interior = _dart_throw(rng, sample, n_interior, separation, boundary)
    points = np.vstack([boundary, interior])
    if spaced:
        # a few rounds of Laplacian smoothing of the interior points on the
        # Delaunay graph: each moves to the mean of its neighbours (so stays
        # inside the boundary polygon), which evens out the triangles
        for _ in range(3):
            edges, _counts = _edges(Delaunay(points).simplices)
            total = np.zeros_like(points)
            np.add.at(total, edges[:, 0], points[edges[:, 1]])
            np.add.at(total, edges[:, 1], points[edges[:, 0]])
            degree = np.bincount(edges.ravel(), minlength=n_points)
            points[n_boundary:] = total[n_boundary:] / degree[n_boundary:, None]
    triangulation = Delaunay(points)
    faces = triangulation.simplices.astype(np.int64)
    assume(np.unique(faces).size == n_points)         # qhull dropped no point
    vertices = np.column_stack([points, np.zeros(n_points)])
    area2 = _face_normals(vertices, faces)[:, 2]
    assume(np.all(np.abs(area2) > _AREA_EPS * h * h))
    faces[area2 < 0] = faces[area2 < 0][:, [0, 2, 1]]
    return vertices, faces


def _sphere_arrays(rng: np.random.Generator, n_points: int, spaced: bool):
    """Convex hull of points on the unit sphere, faces turned outward."""
    h = _spacing(n_points, 4.0 * np.pi, 0.0)
    if spaced:
        k = np.arange(n_points) + 0.5
        z = 1.0 - 2.0 * k / n_points
        phi = np.pi * (1.0 + np.sqrt(5.0)) * k
        r = np.sqrt(1.0 - z * z)
        points = np.stack([r * np.cos(phi), r * np.sin(phi), z], axis=1)
        points += rng.uniform(-0.1, 0.1, points.shape) * h
        points = points @ _random_rotation(rng).T
    else:
        def sample(rng, k):
            p = rng.normal(size=(k, 3))
            return p / np.linalg.norm(p, axis=1, keepdims=True)

        separation = h * rng.uniform(0.05, 0.6)
        points = _dart_throw(rng, sample, n_points, separation, np.empty((0, 3)))
    points /= np.linalg.norm(points, axis=1, keepdims=True)
    hull = ConvexHull(points)
    assume(hull.vertices.size == n_points)           # every point is a hull vertex
    faces = hull.simplices.astype(np.int64)
    normals = _face_normals(points, faces)
    areas2 = np.linalg.norm(normals, axis=1)
    assume(np.all(areas2 > _AREA_EPS * h * h))
    centre = points.mean(axis=0)
    inward = np.einsum("ij,ij->i", normals, points[faces].mean(axis=1) - centre) < 0
    faces[inward] = faces[inward][:, [0, 2, 1]]
    return points, faces


def _torus_arrays(rng: np.random.Generator, n_major: int, n_minor: int, spaced: bool):
    """Torus grid with random radii, radial bumps, random diagonals and a random pose.

    ``spaced`` keeps the jitter small and the cells near square (which
    needs ``n_major >= 2.5 n_minor``).
    """
    major = 1.0
    aspect = n_minor / n_major * np.exp(rng.uniform(-0.3, 0.3))
    minor = float(np.clip(aspect, 0.15, 0.45 if spaced else 0.6)) * major
    bump = rng.uniform(0.0, 0.05 if spaced else 0.3)
    jitter = 0.05 if spaced else 0.2
    u = 2.0 * np.pi * (np.arange(n_major) + rng.uniform(-jitter, jitter, n_major)) / n_major
    v = 2.0 * np.pi * (np.arange(n_minor) + rng.uniform(-jitter, jitter, n_minor)) / n_minor
    uu, vv = np.meshgrid(u, v, indexing="xy")
    r = minor * (1.0 + bump * rng.uniform(-1.0, 1.0, uu.shape))
    rho = major + r * np.cos(vv)
    vertices = np.stack([rho * np.cos(uu), rho * np.sin(uu), r * np.sin(vv)], axis=-1).reshape(-1, 3)
    flip = rng.uniform(size=n_major * n_minor) < rng.uniform()
    faces = grid_faces(n_major, n_minor, wrap_u=True, wrap_v=True, flip=flip)
    return vertices @ _random_rotation(rng).T, faces


def _tube_arrays(rng: np.random.Generator, n_around: int, n_along: int):
    """Open cylinder (two boundary loops) with bumps and random diagonals."""
    cell = 2.0 * np.pi / n_around
    u = cell * (np.arange(n_around) + rng.uniform(-0.2, 0.2, n_around))
    z = cell * np.cumsum(np.append(0.0, rng.uniform(0.7, 1.3, n_along)))
    uu, zz = np.meshgrid(u, z, indexing="xy")
    r = 1.0 + rng.uniform(0.0, 0.2) * rng.uniform(-1.0, 1.0, uu.shape)
    vertices = np.stack([r * np.cos(uu), r * np.sin(uu), zz], axis=-1).reshape(-1, 3)
    flip = rng.uniform(size=n_around * n_along) < rng.uniform()
    faces = grid_faces(n_around, n_along, wrap_u=True, wrap_v=False, flip=flip)
    return vertices @ _random_rotation(rng).T, faces


# ======================================================== combinatorics helpers
def _edges(faces: np.ndarray):
    """Undirected edges (E, 2) and how many faces use each."""
    tails = faces.ravel()
    tips = np.roll(faces, -1, axis=1).ravel()
    pairs = np.sort(np.stack([tails, tips], axis=1), axis=1)
    edges, counts = np.unique(pairs, axis=0, return_counts=True)
    return edges, counts


def _adjacency(edges: np.ndarray, n_vertices: int):
    data = np.ones(2 * len(edges))
    rows = np.concatenate([edges[:, 0], edges[:, 1]])
    cols = np.concatenate([edges[:, 1], edges[:, 0]])
    return coo_matrix((data, (rows, cols)), shape=(n_vertices, n_vertices)).tocsr()


def _punch_holes(rng: np.random.Generator, vertices: np.ndarray, faces: np.ndarray, n_holes: int):
    """Remove the stars of up to ``n_holes`` vertices, keeping a manifold.

    A removed vertex and all its neighbours are interior, and removed
    vertices are at least 3 edges apart, so the new boundary loops (their
    links) share no vertex with each other or with the old boundary.
    Returns ``(vertices, faces, holes_made)``.
    """
    n = vertices.shape[0]
    edges, counts = _edges(faces)
    on_boundary = np.zeros(n, dtype=bool)
    on_boundary[edges[counts == 1].ravel()] = True
    adjacency = _adjacency(edges, n)
    near_boundary = on_boundary | (adjacency @ on_boundary.astype(float) > 0)
    within_two = ((adjacency + adjacency @ adjacency) > 0).tolil()
    blocked = near_boundary.copy()
    chosen = []
    for v in rng.permutation(n):
        if len(chosen) == n_holes:
            break
        if blocked[v]:
            continue
        chosen.append(int(v))
        blocked[v] = True
        blocked[within_two.rows[v]] = True
    if not chosen:
        return vertices, faces, 0
    keep_face = ~np.isin(faces, chosen).any(axis=1)
    keep_vertex = np.ones(n, dtype=bool)
    keep_vertex[chosen] = False
    new_index = np.cumsum(keep_vertex) - 1
    return vertices[keep_vertex], new_index[faces[keep_face]], len(chosen)


def _merge_into_quads(rng: np.random.Generator, vertices: np.ndarray, faces: np.ndarray,
                      fraction: float) -> list:
    """Merge random pairs of adjacent triangles into quads (list of faces).

    A pair (a, b, c), (b, a, d) becomes the quad (b, c, a, d) only if the quad
    is convex (corner angles at a and b below 175 degrees), its diagonal
    c-d is not already an edge (so any fan triangulation of it is valid),
    and a and b keep degree >= 3 (>= 2 on the boundary). The first eligible
    pair is always merged, later ones with probability ``fraction``.
    """
    n = vertices.shape[0]
    edges, counts = _edges(faces)
    degree = np.bincount(edges.ravel(), minlength=n)
    on_boundary = np.zeros(n, dtype=bool)
    on_boundary[edges[counts == 1].ravel()] = True
    min_degree = np.where(on_boundary, 2, 3)
    edge_set = {(int(a), int(b)) for a, b in edges}
    angles = _corner_angles(vertices, faces)
    corner = {}
    for f, face in enumerate(faces.tolist()):
        for i in range(3):
            corner[(face[i], face[(i + 1) % 3])] = (f, i)
    merged = np.zeros(len(faces), dtype=bool)
    quads = []
    forced = True
    for e in rng.permutation(len(edges)):
        if counts[e] != 2:
            continue
        a, b = int(edges[e, 0]), int(edges[e, 1])
        f1, i1 = corner[(a, b)]
        f2, i2 = corner[(b, a)]
        if merged[f1] or merged[f2]:
            continue
        if degree[a] - 1 < min_degree[a] or degree[b] - 1 < min_degree[b]:
            continue
        c = int(faces[f1, (i1 + 2) % 3])
        d = int(faces[f2, (i2 + 2) % 3])
        if (min(c, d), max(c, d)) in edge_set:
            continue
        angle_a = angles[f1, i1] + angles[f2, (i2 + 1) % 3]
        angle_b = angles[f1, (i1 + 1) % 3] + angles[f2, i2]
        if angle_a >= 175.0 or angle_b >= 175.0:
            continue
        if not forced and rng.uniform() >= fraction:
            continue
        forced = False
        merged[f1] = merged[f2] = True
        degree[a] -= 1
        degree[b] -= 1
        quads.append([b, c, a, d])
    return [list(face) for face in faces[~merged].tolist()] + quads


def _relabel(rng: np.random.Generator, vertices: np.ndarray, faces: list):
    """Permute vertices and faces, rotate every face's vertex list."""
    n = vertices.shape[0]
    new_of_old = rng.permutation(n)
    new_vertices = np.empty_like(vertices)
    new_vertices[new_of_old] = vertices
    out = []
    for f in rng.permutation(len(faces)):
        face = [int(new_of_old[v]) for v in faces[f]]
        s = int(rng.integers(len(face)))
        out.append(face[s:] + face[:s])
    return new_vertices, out


def _finish(rng: np.random.Generator, vertices: np.ndarray, faces: np.ndarray,
            min_angle, relabel: bool, polygons: bool) -> SurfaceMesh:
    """Apply the shared options to a triangle mesh and build the SurfaceMesh."""
    floor = ANGLE_FLOOR if min_angle is None else max(ANGLE_FLOOR, float(min_angle))
    assume(float(_corner_angles(vertices, faces).min()) >= floor)
    face_list: list | np.ndarray = faces
    if polygons:
        face_list = _merge_into_quads(rng, vertices, faces, rng.uniform(0.2, 1.0))
    if relabel:
        if not isinstance(face_list, list):
            face_list = face_list.tolist()
        vertices, face_list = _relabel(rng, vertices, face_list)
    if isinstance(face_list, list) and len({len(f) for f in face_list}) == 1:
        face_list = np.asarray(face_list, dtype=np.int64)
    return SurfaceMesh(vertices, face_list)


def _check_range(min_points: int, max_points: int, floor: int, name: str):
    min_points = max(int(min_points), floor)
    if max_points < min_points:
        raise ValueError(f"{name}: max_points={max_points} is below min_points={min_points} "
                         f"(this strategy needs at least {floor} points)")
    return min_points, int(max_points)


def _range_checked_now(floor: int):
    """Check ``min_points`` / ``max_points`` when the strategy is made, not at its first draw.

    A composite strategy runs its body only when an example is drawn, so a
    bad range would surface inside hypothesis's engine, after the test
    started; checked here it raises ``ValueError`` at the call, naming the
    strategy.
    """
    def wrap(make):
        signature = inspect.signature(make)

        @functools.wraps(make)
        def checked(*args, **kwargs):
            bound = signature.bind(*args, **kwargs)
            bound.apply_defaults()
            _check_range(bound.arguments["min_points"], bound.arguments["max_points"], floor, make.__name__)
            return make(*args, **kwargs)
        return checked
    return wrap


# ======================================================== public strategies
@_range_checked_now(3)
@st.composite
def delaunay_disks(draw, min_points: int = 3, max_points: int = 60, min_angle: float | None = None,
                   relabel: bool = False, polygons: bool = False) -> SurfaceMesh:
    """Flat triangulated disks: Delaunay triangulations in the plane z = 0.

    Points on a jittered unit circle (the boundary, in convex position) plus
    interior points strictly inside it, either a jittered hexagonal lattice
    (well-shaped triangles) or random points with a random minimum
    separation (arbitrary, including obtuse and thin triangles); triangulated
    by ``scipy.spatial.Delaunay``. Every point is a vertex, no triangle has
    zero area.

    Parameters
    ----------
    min_points, max_points : int, optional
        Range of the vertex count V (at least 3).
    min_angle : float, optional
        Smallest allowed triangle corner angle, in degrees. Only lattice-like
        point sets are drawn then.
    relabel, polygons : bool, optional
        See the module docstring.

    Returns
    -------
    SearchStrategy[SurfaceMesh]
        Meshes with chi = 1 and one boundary loop; face normals +z.
    """
    min_points, max_points = _check_range(min_points, max_points, 3, "delaunay_disks")
    n_points = draw(st.integers(min_points, max_points), label="n_points")
    spaced = True if min_angle is not None else draw(st.booleans(), label="spaced")
    rng = np.random.default_rng(draw(_SEEDS, label="seed"))
    vertices, faces = _delaunay_disk_arrays(rng, n_points, spaced)
    return _finish(rng, vertices, faces, min_angle, relabel, polygons)


@_range_checked_now(4)
@st.composite
def convex_hull_spheres(draw, min_points: int = 4, max_points: int = 60,
                        min_angle: float | None = None, relabel: bool = False,
                        polygons: bool = False) -> SurfaceMesh:
    """Closed convex genus-0 meshes: convex hulls of points on the unit sphere.

    The points are either a jittered, randomly rotated Fibonacci lattice
    (well-shaped triangles) or random with a random minimum separation;
    ``scipy.spatial.ConvexHull`` triangulates them and every face is turned
    outward (qhull's orientation is arbitrary). Every point is a vertex, on
    the unit sphere.

    Parameters
    ----------
    min_points, max_points : int, optional
        Range of the vertex count V (at least 4).
    min_angle : float, optional
        Smallest allowed corner angle in degrees (only lattice points then).
    relabel, polygons : bool, optional
        See the module docstring.

    Returns
    -------
    SearchStrategy[SurfaceMesh]
        Closed meshes with chi = 2, outward normals, F = 2V - 4 triangles
        (before merging into polygons).
    """
    min_points, max_points = _check_range(min_points, max_points, 4, "convex_hull_spheres")
    n_points = draw(st.integers(min_points, max_points), label="n_points")
    spaced = True if min_angle is not None else draw(st.booleans(), label="spaced")
    rng = np.random.default_rng(draw(_SEEDS, label="seed"))
    vertices, faces = _sphere_arrays(rng, n_points, spaced)
    return _finish(rng, vertices, faces, min_angle, relabel, polygons)


def _grid_size(draw, min_points: int, max_points: int, min_u: int, min_v: int,
               ratio: float = 0.0):
    """Draw (nu, nv): nv >= min_v, nu >= max(min_u, ratio * nv), nu * nv in range if possible."""
    top_v = min_v
    while (top_v + 1) * max(min_u, int(np.ceil(ratio * (top_v + 1)))) <= max_points:
        top_v += 1
    nv = draw(st.integers(min_v, top_v), label="n_minor")
    low = max(min_u, int(np.ceil(ratio * nv)), -(-min_points // nv))
    nu = draw(st.integers(low, max(low, max_points // nv)), label="n_major")
    return nu, nv


@_range_checked_now(9)
@st.composite
def perturbed_tori(draw, min_points: int = 9, max_points: int = 120,
                   min_angle: float | None = None, relabel: bool = False,
                   polygons: bool = False) -> SurfaceMesh:
    """Closed genus-1 meshes: bumpy tori triangulated as periodic grids.

    A torus of revolution sampled on an ``n_major`` x ``n_minor`` grid
    (both >= 3) with jittered grid angles, random tube radius, random radial
    bumps of each vertex, random choice of diagonal per grid cell and a
    random rotation. Half the draws (all of them with ``min_angle``) have
    near-square cells: small jitter and ``n_major >= 2.5 n_minor``.

    Parameters
    ----------
    min_points, max_points : int, optional
        Range of V = n_major * n_minor (at least 9; the near-square draws
        need at least 24).
    min_angle : float, optional
        Smallest allowed corner angle in degrees.
    relabel, polygons : bool, optional
        See the module docstring.

    Returns
    -------
    SearchStrategy[SurfaceMesh]
        Closed meshes with chi = 0 (genus 1), outward normals, F = 2V
        triangles (before merging into polygons).
    """
    min_points, max_points = _check_range(min_points, max_points, 9, "perturbed_tori")
    spaced = True if min_angle is not None else draw(st.booleans(), label="spaced")
    n_major, n_minor = _grid_size(draw, min_points, max_points, 3, 3, 2.5 if spaced else 0.0)
    rng = np.random.default_rng(draw(_SEEDS, label="seed"))
    vertices, faces = _torus_arrays(rng, n_major, n_minor, spaced)
    return _finish(rng, vertices, faces, min_angle, relabel, polygons)


@st.composite
def perturbed_quad_grids(draw, min_cells: int = 2, max_cells: int = 8, jitter: float = 0.3,
                         relabel: bool = False) -> SurfaceMesh:
    """Planar quad meshes: an ``nx`` x ``ny`` grid of quads, interior vertices moved, in a random plane.

    The unit-spaced grid's interior vertices move by up to ``jitter`` cell
    sizes in each direction (so every quad stays convex for ``jitter < 0.5``),
    the cells get random aspect, and the grid is rotated into a random plane
    of 3-space and translated. Every face is planar (the whole mesh is), the
    test case of the polygon operators' linear precision.

    Parameters
    ----------
    min_cells, max_cells : int, optional
        Range of ``nx`` and ``ny`` (drawn independently, at least 1).
    jitter : float, optional
        Largest displacement of an interior vertex, in cells (below 0.5).
    relabel : bool, optional
        See the module docstring.

    Returns
    -------
    SearchStrategy[SurfaceMesh]
        ``(nx + 1)(ny + 1)`` vertices, ``nx ny`` convex planar quads, one boundary loop.

    Examples
    --------
    >>> from hypothesis import given, settings
    >>> @settings(max_examples=5, deadline=None)
    ... @given(perturbed_quad_grids())
    ... def test_quads(mesh):
    ...     assert set(mesh.face_sizes().tolist()) == {4}
    >>> test_quads()
    """
    if not 1 <= min_cells <= max_cells:
        raise ValueError(f"perturbed_quad_grids: need 1 <= min_cells <= max_cells, got {min_cells}, {max_cells}")
    if not 0 <= jitter < 0.5:
        raise ValueError(f"perturbed_quad_grids: jitter must be in [0, 0.5), got {jitter}")
    nx = draw(st.integers(min_cells, max_cells), label="nx")
    ny = draw(st.integers(min_cells, max_cells), label="ny")
    rng = np.random.default_rng(draw(_SEEDS, label="seed"))
    i, j = np.meshgrid(np.arange(nx + 1), np.arange(ny + 1), indexing="xy")
    uv = np.stack([i.ravel(), j.ravel()], axis=1).astype(float)
    interior = (uv[:, 0] > 0) & (uv[:, 0] < nx) & (uv[:, 1] > 0) & (uv[:, 1] < ny)
    uv[interior] += rng.uniform(-jitter, jitter, size=(int(interior.sum()), 2))
    uv *= rng.uniform(0.5, 2.0, size=2)
    vertices = np.concatenate([uv, np.zeros((uv.shape[0], 1))], axis=1) @ _random_rotation(rng).T
    vertices += rng.uniform(-2.0, 2.0, size=3)
    faces = grid_faces(nx, ny, wrap_u=False, wrap_v=False, quads=True)
    if relabel:
        vertices, face_list = _relabel(rng, vertices, faces.tolist())
        faces = np.asarray(face_list, dtype=np.int64)
    return SurfaceMesh(vertices, faces)


@_range_checked_now(30)
@st.composite
def multi_boundary_meshes(draw, min_points: int = 30, max_points: int = 120, max_holes: int = 4,
                          min_angle: float | None = None, relabel: bool = False,
                          polygons: bool = False) -> SurfaceMesh:
    """Genus-0 meshes with two or more boundary loops.

    One of: a Delaunay disk (as :func:`delaunay_disks`) with 1..max_holes
    holes; a convex-hull sphere (as :func:`convex_hull_spheres`) with
    2..max_holes holes; an open bumpy tube (two loops) with 0..max_holes
    holes. A hole is the removed star of a vertex; removed vertices are
    interior, not adjacent to a boundary and at least three edges apart,
    so every boundary loop is a simple cycle and no vertex lies on two loops
    (no bowties).

    Parameters
    ----------
    min_points, max_points : int, optional
        Range of the number of points before the holes are made (at least
        30, so that holes fit).
    max_holes : int, optional
        Most holes to make (>= 2).
    min_angle : float, optional
        Smallest allowed corner angle in degrees.
    relabel, polygons : bool, optional
        See the module docstring.

    Returns
    -------
    SearchStrategy[SurfaceMesh]
        Meshes with b >= 2 boundary loops and chi = 2 - b.
    """
    min_points, max_points = _check_range(min_points, max_points, 30, "multi_boundary_meshes")
    max_holes = max(int(max_holes), 2)
    base = draw(st.sampled_from(["disk", "sphere", "tube"]), label="base")
    if base == "tube":
        n_around, n_rows = _grid_size(draw, min_points, max_points, 6, 3)
        n_along = n_rows - 1              # V = n_around * (n_along + 1)
        n_holes = draw(st.integers(0, max_holes), label="n_holes")
    else:
        n_points = draw(st.integers(min_points, max_points), label="n_points")
        n_holes = draw(st.integers(1 if base == "disk" else 2, max_holes), label="n_holes")
    spaced = True if min_angle is not None else draw(st.booleans(), label="spaced")
    rng = np.random.default_rng(draw(_SEEDS, label="seed"))
    if base == "disk":
        vertices, faces = _delaunay_disk_arrays(rng, n_points, spaced)
    elif base == "sphere":
        vertices, faces = _sphere_arrays(rng, n_points, spaced)
    else:
        vertices, faces = _tube_arrays(rng, n_around, n_along)
    vertices, faces, made = _punch_holes(rng, vertices, faces, n_holes)
    loops = {"disk": 1, "sphere": 0, "tube": 2}[base] + made
    assume(loops >= 2)
    return _finish(rng, vertices, faces, min_angle, relabel, polygons)


_STRATEGIES = {
    "disk": delaunay_disks,
    "sphere": convex_hull_spheres,
    "torus": perturbed_tori,
    "multi_boundary": multi_boundary_meshes,
}


def meshes(kind: str | Iterable[str] = "any", *, min_points: int = 3, max_points: int = 60,
           min_angle: float | None = None, relabel: bool = False,
           polygons: bool = False) -> st.SearchStrategy:
    """Random manifold meshes of the given kind(s): the union of the strategies above.

    Parameters
    ----------
    kind : str or iterable of str, optional
        ``"disk"``, ``"sphere"``, ``"torus"``, ``"multi_boundary"``, or the
        groups ``"closed"`` (sphere, torus), ``"boundary"`` (disk,
        multi_boundary) and ``"any"`` (default); see ``MESH_KINDS``.
    min_points, max_points : int, optional
        Size range passed to each strategy; each raises ``min_points`` to its
        own floor (3 disk, 4 sphere, 9 torus, 30 multi_boundary) and
        ``max_points`` to at least that floor.
    min_angle : float, optional
        Smallest allowed triangle corner angle in degrees.
    relabel : bool, optional
        Random vertex and face permutation and rotation of each face's
        vertex list (orientation kept).
    polygons : bool, optional
        Merge some adjacent triangle pairs into quads.

    Returns
    -------
    SearchStrategy[SurfaceMesh]

    Examples
    --------
    >>> from hypothesis import given
    >>> @given(meshes(kind=["disk", "torus"], max_points=40, relabel=True))
    ... def test_counts(mesh):
    ...     mesh.validate()
    """
    names = [kind] if isinstance(kind, str) else list(kind)
    chosen: list[str] = []
    for name in names:
        if name not in MESH_KINDS:
            raise ValueError(f"unknown mesh kind {name!r}; choose from {sorted(MESH_KINDS)}")
        chosen += [k for k in MESH_KINDS[name] if k not in chosen]
    floors = {"disk": 3, "sphere": 4, "torus": 9, "multi_boundary": 30}
    parts = []
    for name in chosen:
        low = max(min_points, floors[name])
        parts.append(_STRATEGIES[name](min_points=low, max_points=max(max_points, low),
                                       min_angle=min_angle, relabel=relabel, polygons=polygons))
    return st.one_of(parts)


# ======================================================== bad meshes
#: the defect classes of :func:`face_soups` (and, for the ones a SurfaceMesh accepts, :func:`bad_meshes`)
DEFECTS = ("non_manifold_edge", "bowtie", "flipped_faces", "duplicate_faces", "duplicate_vertices",
           "isolated_vertices", "components", "degenerate_faces", "slivers")

#: the defects that keep a valid SurfaceMesh (connectivity is manifold and oriented; geometry is bad)
MESH_DEFECTS = ("isolated_vertices", "components", "degenerate_faces", "slivers")

#: a face soup of :func:`face_soups`: (V, 3) float vertices, a list of faces, the defects put in
FaceSoup = namedtuple("FaceSoup", "vertices faces defects")


def _offset_point(rng, vertices, around, scale):
    """A new point near ``vertices[around]`` (off the surface, at about ``scale``)."""
    return vertices[around].mean(axis=0) + rng.normal(0.0, 1.0, 3) * scale


def _add_defect(rng, defect: str, vertices: np.ndarray, faces: list, scale: float):
    """Put one defect into (vertices, faces); returns the new (vertices, faces)."""
    V = [vertices]
    n = vertices.shape[0]
    new = []

    def point(p):
        V.append(np.asarray(p, float)[None])
        new.append(n + len(new))
        return new[-1]
    if defect == "non_manifold_edge":            # a fin: a third face on an existing edge
        f = faces[int(rng.integers(len(faces)))]
        i = int(rng.integers(len(f)))
        a, b = f[i], f[(i + 1) % len(f)]
        faces = faces + [[a, b, point(_offset_point(rng, vertices, [a, b], scale))]]
    elif defect == "bowtie":                     # a triangle touching the surface at one vertex only
        v = int(faces[int(rng.integers(len(faces)))][0])
        p, q = (point(vertices[v] + rng.normal(0.0, 1.0, 3) * scale) for _ in range(2))
        faces = faces + [[v, p, q]]
    elif defect == "flipped_faces":
        which = rng.choice(len(faces), size=min(len(faces), int(rng.integers(1, 4))), replace=False)
        faces = [f[::-1] if i in set(which.tolist()) else f for i, f in enumerate(faces)]
    elif defect == "duplicate_faces":
        f = faces[int(rng.integers(len(faces)))]
        faces = faces + [list(f[::-1]) if rng.random() < 0.5 else list(f)]
    elif defect == "duplicate_vertices":         # some faces use a copy of a vertex at the same position
        v = int(faces[int(rng.integers(len(faces)))][0])
        copy = point(vertices[v])
        users = [i for i, f in enumerate(faces) if v in f]
        keep = set(rng.choice(users, size=max(1, len(users) // 2), replace=False).tolist())
        faces = [[copy if (x == v and i in keep) else x for x in f] for i, f in enumerate(faces)]
    elif defect == "isolated_vertices":
        for _ in range(int(rng.integers(1, 4))):
            point(vertices.mean(axis=0) + rng.normal(0.0, 1.0, 3) * 3 * scale)
    elif defect == "components":                 # a separate triangle, or a square (a polygon face), far away
        base = vertices.max(axis=0) + 4 * scale
        a, b, c = point(base), point(base + [scale, 0, 0]), point(base + [0, scale, 0])
        if rng.random() < 0.5:
            faces = faces + [[a, b, c]]
        else:
            faces = faces + [[a, b, point(base + [scale, scale, 0]), c]]
    elif defect == "degenerate_faces":           # zero area: three collinear points, or a repeated index
        base = vertices.min(axis=0) - 4 * scale
        if rng.random() < 0.5:
            a, b, c = (point(base + [t * scale, 0, 0]) for t in (0.0, 1.0, 2.0))
            faces = faces + [[a, c, b]]
        else:
            a, b = point(base), point(base + [scale, 0, 0])
            faces = faces + [[a, b, b]]
    elif defect == "slivers":                    # a triangle with a corner angle below 1 degree
        base = vertices.min(axis=0) - [0, 8 * scale, 0]
        angle = np.radians(rng.uniform(0.01, 0.9))
        a, b = point(base), point(base + [scale, 0, 0])
        c = point(base + [scale * np.cos(angle) * 0.7, scale * np.sin(angle) * 0.7, 0])
        faces = faces + [[a, b, c]]
    else:
        raise ValueError(f"unknown defect {defect!r}; choose from {DEFECTS}")
    return np.vstack(V), faces


def _check_defects(defects, allowed, name):
    defects = (defects,) if isinstance(defects, str) else tuple(defects)
    unknown = [d for d in defects if d not in allowed]
    if unknown or not defects:
        raise ValueError(f"{name}: defects must be a non-empty subset of {allowed}, got {defects!r}")
    return defects


@st.composite
def face_soups(draw, defects=DEFECTS, *, max_defects: int = 4, min_points: int = 4,
               max_points: int = 40) -> FaceSoup:
    """Face soups with defects: what scanners and exporters write.

    A random manifold triangle mesh of :func:`meshes` (min_points ..
    max_points points) as arrays, with 1 to ``max_defects`` defects drawn
    from ``defects`` (repeats allowed) put in:

    ``non_manifold_edge``
        a third face on an edge (a fin);
    ``bowtie``
        a triangle touching the surface at one vertex only;
    ``flipped_faces``
        1-3 faces with their vertex order reversed;
    ``duplicate_faces``
        a copy of a face (same or reversed order);
    ``duplicate_vertices``
        a copy of a vertex at the same position, used by some of its faces;
    ``isolated_vertices``
        1-3 vertices no face uses;
    ``components``
        a separate triangle, or a square (a polygon face), far away;
    ``degenerate_faces``
        a zero-area triangle (collinear, or with a repeated index);
    ``slivers``
        a separate triangle with a corner angle below 1 degree.

    Returns
    -------
    FaceSoup
        ``(vertices, faces, defects)``: (V, 3) float64, a list of lists of
        vertex ids, and the defects put in (in order). Most are rejected by
        :class:`~halfedge.SurfaceMesh` with a specific error;
        :func:`halfedge.repair` makes a valid mesh of every one.

    Examples
    --------
    >>> from hypothesis import given, settings
    >>> import halfedge as he
    >>> @settings(max_examples=10, deadline=None)
    ... @given(face_soups(["bowtie", "flipped_faces"]))
    ... def test_repair(soup):
    ...     mesh, report = he.repair(soup.vertices, soup.faces)
    ...     mesh.validate()
    >>> test_repair()
    """
    defects = _check_defects(defects, DEFECTS, "face_soups")
    mesh = draw(meshes(kind="any", min_points=min_points, max_points=max_points), label="base")
    rng = np.random.default_rng(draw(_SEEDS, label="seed"))
    chosen = draw(st.lists(st.sampled_from(defects), min_size=1, max_size=max(1, int(max_defects))), label="defects")
    vertices = np.array(mesh.positions)
    faces = mesh.fv_indices().tolist()
    ev = mesh.ev_indices()
    scale = float(np.linalg.norm(vertices[ev[:, 1]] - vertices[ev[:, 0]], axis=1).mean())
    for defect in chosen:
        vertices, faces = _add_defect(rng, defect, vertices, faces, scale)
    return FaceSoup(vertices, faces, tuple(chosen))


@st.composite
def bad_meshes(draw, defects=MESH_DEFECTS, *, max_defects: int = 3, min_points: int = 4,
               max_points: int = 40) -> SurfaceMesh:
    """Valid meshes with bad geometry or unusual topology (every one builds; many operators must refuse).

    A :func:`face_soups` soup restricted to the defects a
    :class:`~halfedge.SurfaceMesh` accepts (``MESH_DEFECTS``: isolated
    vertices, several components, zero-area triangles, triangles with a
    corner below 1 degree); a repeated-index face is dropped, so the mesh
    builds. Operators on it must either answer correctly (their identities
    hold) or raise a specific :class:`~halfedge.MeshError` such as
    :class:`~halfedge.DegenerateGeometryError`.

    Returns
    -------
    SurfaceMesh
        A mesh that ``validate()`` accepts (a polygon mesh when a square
        component went in).

    Examples
    --------
    >>> from hypothesis import given, settings
    >>> @settings(max_examples=10, deadline=None)
    ... @given(bad_meshes())
    ... def test_valid(mesh):
    ...     mesh.validate()
    >>> test_valid()
    """
    defects = _check_defects(defects, MESH_DEFECTS, "bad_meshes")
    soup = draw(face_soups(defects, max_defects=max_defects, min_points=min_points, max_points=max_points))
    faces = [f for f in soup.faces if len(set(f)) == len(f)]
    return SurfaceMesh(soup.vertices, faces)
