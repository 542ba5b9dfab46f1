"""Small named meshes, built deterministically from numpy arrays.

Every generator returns a :class:`halfedge.SurfaceMesh` whose faces are
counter-clockwise around the outward normal: seen from outside for closed
shapes and open tubes, seen from ``+z`` for flat shapes. The vertex and face
order of each shape is stated in its docstring, so tests can name elements
(``vertex_onering()`` has its interior vertex at index 0).

================================  ========  ========  ======  =====
shape                             V         F         loops   chi
================================  ========  ========  ======  =====
``tetrahedron()``                 4         4         0       2
``cube()`` (quads)                8         6         0       2
``icosphere(s)``                  10*4^s+2  20*4^s    0       2
``torus(m, n)``                   m*n       2*m*n     0       0
``grid(nx, ny)``                  (nx+1)(ny+1)  2*nx*ny  1    1
``disk(n)``                       3n(n+1)+1 6n^2      1       1
``cylinder(m, n)``                m(n+1)    2*m*n     2       0
``vertex_onering(k)``             k+1       k         1       1
``open_cone(k)``                  k+1       k         1       1
``l_shape(n)``                    3n^2+4n+1 6n^2      1       1
``pretzel(g, levels)``            varies    varies    0       2-2g
``quad_sphere(n)`` (quads)        6n^2+2    6n^2      0       2
``polygon_disk(k)`` (mixed)       3k        2k+1      1       1
================================  ========  ========  ======  =====

:func:`subdivide` refines any triangle mesh 1-to-4 (midpoint subdivision),
vectorized, for building large benchmark meshes.

>>> from halfedge import shapes
>>> mesh = shapes.icosphere(2)
>>> mesh.n_vertices, mesh.n_faces, mesh.euler_characteristic()
(162, 320, 2)
"""

from __future__ import annotations

import numpy as np

from .errors import MeshError, NotATriangleMeshError
from .mesh import SurfaceMesh

__all__ = [
    "tetrahedron",
    "cube",
    "icosphere",
    "torus",
    "grid",
    "disk",
    "cylinder",
    "vertex_onering",
    "open_cone",
    "l_shape",
    "pretzel",
    "subdivide",
    "quad_sphere",
    "polygon_disk",
    "grid_with_holes",
]


# --------------------------------------------------------------- helpers
def grid_faces(nu: int, nv: int, wrap_u: bool, wrap_v: bool, quads: bool = False,
               flip: np.ndarray | None = None) -> np.ndarray:
    """Faces of an ``nu`` x ``nv`` grid of cells, counter-clockwise in (u, v).

    A helper of the shapes here and of :mod:`halfedge.testing.strategies`
    (not in ``__all__``).

    Vertex ``(i, j)`` has index ``j * nu_vertices + i`` with
    ``nu_vertices = nu if wrap_u else nu + 1`` (and likewise along v), so
    a wrapped direction identifies its last column of vertices with its first.
    Cell ``(i, j)`` (index ``j * nu + i``) has corners ``a = (i, j)``,
    ``b = (i+1, j)``, ``c = (i+1, j+1)``, ``d = (i, j+1)``; it becomes the
    quad ``(a, b, c, d)`` or the triangles ``2k, 2k+1`` = ``(a, b, c), (a, c, d)``
    (or ``(a, b, d), (b, c, d)`` where ``flip`` is True).
    """
    nu_vertices = nu if wrap_u else nu + 1
    nv_vertices = nv if wrap_v else nv + 1
    i, j = np.meshgrid(np.arange(nu), np.arange(nv), indexing="xy")
    i, j = i.ravel(), j.ravel()

    def index(ii, jj):
        return (jj % nv_vertices) * nu_vertices + (ii % nu_vertices)

    a, b, c, d = index(i, j), index(i + 1, j), index(i + 1, j + 1), index(i, j + 1)
    if quads:
        return np.stack([a, b, c, d], axis=1).astype(np.int64)
    first = np.stack([a, b, c], axis=1)
    second = np.stack([a, c, d], axis=1)
    if flip is not None:
        flip = np.asarray(flip, dtype=bool).ravel()
        first[flip] = np.stack([a, b, d], axis=1)[flip]
        second[flip] = np.stack([b, c, d], axis=1)[flip]
    return np.stack([first, second], axis=1).reshape(-1, 3).astype(np.int64)


def _fan(k: int, apex_height: float, radius: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertex 0 at ``(0, 0, apex_height)``, vertices 1..k on a circle in z = 0."""
    if k < 3:
        raise MeshError(f"a fan needs at least 3 neighbours, got k={k}")
    angle = 2.0 * np.pi * np.arange(k) / k
    ring = np.stack([radius * np.cos(angle), radius * np.sin(angle), np.zeros(k)], axis=1)
    vertices = np.vstack([[0.0, 0.0, apex_height], ring])
    spoke = np.arange(1, k + 1)
    faces = np.stack([np.zeros(k, dtype=np.int64), spoke, spoke % k + 1], axis=1)
    return vertices, faces


def _check_at_least(name: str, value: int, minimum: int) -> int:
    value = int(value)
    if value < minimum:
        raise MeshError(f"{name} must be at least {minimum}, got {value}")
    return value


def _midpoint_subdivision(vertices: np.ndarray, faces: np.ndarray,
                          corner_edges: np.ndarray | None = None):
    """Loop-free 1-to-4 split of a triangle soup.

    ``corner_edges[f, i]`` is the id of the edge from ``faces[f, i]`` to
    ``faces[f, (i+1) % 3]`` (edge ids 0..E-1); when not given, edges are
    numbered here by sorting their vertex pairs. The midpoint of edge ``e``
    becomes vertex ``V + e``. Child ``4f + i`` (i < 3) is the corner triangle
    at ``faces[f, i]``, child ``4f + 3`` the middle one; all keep the
    parent's orientation. Returns ``(vertices, faces, edge_vertices)``.
    """
    n_vertices = vertices.shape[0]
    if corner_edges is None:
        tails = faces.ravel()
        tips = faces[:, [1, 2, 0]].ravel()
        low, high = np.minimum(tails, tips), np.maximum(tails, tips)
        _keys, first, inverse = np.unique(low * n_vertices + high, return_index=True,
                                         return_inverse=True)
        corner_edges = inverse.reshape(-1, 3)
        edge_vertices = np.stack([low[first], high[first]], axis=1)
    else:
        corner_edges = np.asarray(corner_edges, dtype=np.int64)
        n_edges = int(corner_edges.max()) + 1 if corner_edges.size else 0
        edge_vertices = np.empty((n_edges, 2), dtype=np.int64)
        edge_vertices[corner_edges.ravel(), 0] = faces.ravel()
        edge_vertices[corner_edges.ravel(), 1] = faces[:, [1, 2, 0]].ravel()
    midpoints = 0.5 * (vertices[edge_vertices[:, 0]] + vertices[edge_vertices[:, 1]])
    new_vertices = np.vstack([vertices, midpoints])
    m = corner_edges + n_vertices          # m[:, i] is the midpoint of edge (f_i, f_{i+1})
    v0, v1, v2 = faces[:, 0], faces[:, 1], faces[:, 2]
    m01, m12, m20 = m[:, 0], m[:, 1], m[:, 2]
    children = np.stack([
        np.stack([v0, m01, m20], axis=1),
        np.stack([v1, m12, m01], axis=1),
        np.stack([v2, m20, m12], axis=1),
        np.stack([m01, m12, m20], axis=1),
    ], axis=1).reshape(-1, 3)
    return new_vertices, children.astype(np.int64), edge_vertices


# --------------------------------------------------------------- closed shapes
def tetrahedron() -> SurfaceMesh:
    """The regular tetrahedron inscribed in the unit sphere.

    Returns
    -------
    SurfaceMesh
        V = 4, E = 6, F = 4 triangles; closed, genus 0 (chi = 2); outward
        normals. The faces are ``(0, 3, 2), (0, 1, 3), (0, 2, 1), (1, 2, 3)``,
        so counter-clockwise around vertex 0 its neighbours are 1, 3, 2.

    Examples
    --------
    >>> mesh = tetrahedron()
    >>> mesh.n_vertices, mesh.n_edges, mesh.n_faces, mesh.is_closed()
    (4, 6, 4, True)
    """
    vertices = np.array([[1.0, 1.0, 1.0],
                         [-1.0, -1.0, 1.0],
                         [-1.0, 1.0, -1.0],
                         [1.0, -1.0, -1.0]]) / np.sqrt(3.0)
    faces = np.array([[0, 3, 2], [0, 1, 3], [0, 2, 1], [1, 2, 3]])
    return SurfaceMesh(vertices, faces)


def cube(size: float = 1.0) -> SurfaceMesh:
    """An axis-aligned cube of edge length ``size`` centred at the origin, as quads.

    Parameters
    ----------
    size : float, optional
        Edge length (default 1).

    Returns
    -------
    SurfaceMesh
        V = 8, E = 12, F = 6 quads; closed, genus 0 (chi = 2); outward normals.
        Vertex ``i`` has coordinates ``size * (bit0 - 1/2, bit1 - 1/2, bit2 - 1/2)``
        where ``bit0, bit1, bit2`` are the bits of ``i`` (x fastest).
        Faces are -z, +z, -y, +y, -x, +x in that order.

    Examples
    --------
    >>> mesh = cube()
    >>> mesh.n_vertices, mesh.n_edges, mesh.n_faces, mesh.is_triangle_mesh()
    (8, 12, 6, False)
    """
    bits = (np.arange(8)[:, None] >> np.arange(3)) & 1
    vertices = size * (bits - 0.5)
    faces = np.array([
        [0, 2, 3, 1],  # z = -1/2
        [4, 5, 7, 6],  # z = +1/2
        [0, 1, 5, 4],  # y = -1/2
        [2, 6, 7, 3],  # y = +1/2
        [0, 4, 6, 2],  # x = -1/2
        [1, 3, 7, 5],  # x = +1/2
    ])
    return SurfaceMesh(vertices, faces)


def _icosahedron() -> tuple[np.ndarray, np.ndarray]:
    t = (1.0 + np.sqrt(5.0)) / 2.0
    vertices = np.array([
        [-1, t, 0], [1, t, 0], [-1, -t, 0], [1, -t, 0],
        [0, -1, t], [0, 1, t], [0, -1, -t], [0, 1, -t],
        [t, 0, -1], [t, 0, 1], [-t, 0, -1], [-t, 0, 1],
    ], dtype=float)
    faces = np.array([
        [0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
        [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
        [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
        [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1],
    ], dtype=np.int64)
    return vertices / np.linalg.norm(vertices, axis=1, keepdims=True), faces


def icosphere(subdivisions: int = 0, radius: float = 1.0) -> SurfaceMesh:
    """A sphere from a repeatedly midpoint-subdivided icosahedron.

    Each level splits every triangle 1-to-4 at its edge midpoints and projects
    the new vertices onto the sphere (vectorized: no Python loop over faces;
    ``icosphere(8)`` has 1.3 million faces).

    Parameters
    ----------
    subdivisions : int, optional
        Number of 1-to-4 levels s >= 0 (default 0: the icosahedron).
    radius : float, optional
        Sphere radius; every vertex is at exactly this distance from the origin
        (up to rounding).

    Returns
    -------
    SurfaceMesh
        V = 10 * 4^s + 2, E = 30 * 4^s, F = 20 * 4^s triangles; closed, genus 0
        (chi = 2); outward normals. The first 12 vertices are the icosahedron's;
        each level appends one vertex per edge of the previous level.

    Examples
    --------
    >>> mesh = icosphere(1)
    >>> mesh.n_vertices, mesh.n_faces
    (42, 80)
    """
    subdivisions = _check_at_least("subdivisions", subdivisions, 0)
    vertices, faces = _icosahedron()
    for _ in range(subdivisions):
        vertices, faces, _edges = _midpoint_subdivision(vertices, faces)
        vertices /= np.linalg.norm(vertices, axis=1, keepdims=True)
    return SurfaceMesh(radius * vertices, faces)


def torus(n_major: int = 32, n_minor: int = 16, major_radius: float = 1.0,
          minor_radius: float = 0.4, quads: bool = False) -> SurfaceMesh:
    """A torus of revolution around the z axis, as a periodic grid.

    Vertex ``j * n_major + i`` is at angle ``u = 2 pi i / n_major`` around the
    z axis and ``v = 2 pi j / n_minor`` around the tube:
    ``((R + r cos v) cos u, (R + r cos v) sin u, r sin v)``.

    Parameters
    ----------
    n_major : int, optional
        Number of cells around the z axis (>= 3).
    n_minor : int, optional
        Number of cells around the tube (>= 3).
    major_radius, minor_radius : float, optional
        R (distance from the z axis to the tube's centre line) and r < R.
    quads : bool, optional
        Keep the grid cells as quads instead of splitting each into two
        triangles.

    Returns
    -------
    SurfaceMesh
        V = n_major * n_minor, E = 3V (triangles) or 2V (quads), F = 2V
        triangles or V quads; closed, genus 1 (chi = 0); outward normals.

    Examples
    --------
    >>> mesh = torus(8, 4)
    >>> mesh.n_vertices, mesh.n_faces, mesh.euler_characteristic()
    (32, 64, 0)
    """
    n_major = _check_at_least("n_major", n_major, 3)
    n_minor = _check_at_least("n_minor", n_minor, 3)
    if not 0 < minor_radius < major_radius:
        raise MeshError(f"need 0 < minor_radius < major_radius, got {minor_radius}, {major_radius}")
    u = 2.0 * np.pi * np.arange(n_major) / n_major
    v = 2.0 * np.pi * np.arange(n_minor) / n_minor
    uu, vv = np.meshgrid(u, v, indexing="xy")
    rho = major_radius + minor_radius * np.cos(vv)
    vertices = np.stack([rho * np.cos(uu), rho * np.sin(uu), minor_radius * np.sin(vv)], axis=-1)
    faces = grid_faces(n_major, n_minor, wrap_u=True, wrap_v=True, quads=quads)
    return SurfaceMesh(vertices.reshape(-1, 3), faces)


# --------------------------------------------------------------- open shapes
def grid(nx: int = 10, ny: int = 10, width: float = 1.0, height: float | None = None,
         quads: bool = False) -> SurfaceMesh:
    """A flat rectangular grid ``[0, width] x [0, height]`` in the plane z = 0.

    Vertex ``j * (nx + 1) + i`` is at ``(i * width / nx, j * height / ny, 0)``.
    Cell ``(i, j)`` is split along its diagonal from ``(i, j)`` to
    ``(i+1, j+1)`` into triangles ``2k`` and ``2k + 1`` with ``k = j * nx + i``.

    Parameters
    ----------
    nx, ny : int, optional
        Number of cells along x and y (>= 1).
    width : float, optional
        Extent along x (default 1).
    height : float, optional
        Extent along y (default: ``width``).
    quads : bool, optional
        Keep the cells as quads.

    Returns
    -------
    SurfaceMesh
        V = (nx+1)(ny+1), F = 2 nx ny triangles (or nx ny quads); a disk
        (chi = 1) with one boundary loop; normals +z.

    Examples
    --------
    >>> mesh = grid(2, 3)
    >>> mesh.n_vertices, mesh.n_faces, mesh.n_boundary_loops
    (12, 12, 1)
    """
    nx = _check_at_least("nx", nx, 1)
    ny = _check_at_least("ny", ny, 1)
    height = width if height is None else height
    x = np.linspace(0.0, width, nx + 1)
    y = np.linspace(0.0, height, ny + 1)
    xx, yy = np.meshgrid(x, y, indexing="xy")
    vertices = np.stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)], axis=1)
    faces = grid_faces(nx, ny, wrap_u=False, wrap_v=False, quads=quads)
    return SurfaceMesh(vertices, faces)


def _ring_strip(inner: np.ndarray, outer: np.ndarray, inner_angle: np.ndarray,
                outer_angle: np.ndarray) -> np.ndarray:
    """Triangulate the strip between two concentric rings (counter-clockwise).

    Zips the rings by angle: every step advances either the inner or the
    outer ring, whichever's next edge midpoint comes first.
    """
    n_in, n_out = inner.size, outer.size
    two_pi = 2.0 * np.pi
    out_key = 0.5 * (outer_angle + np.append(outer_angle[1:], outer_angle[0] + two_pi))
    if n_in == 1:
        in_key = np.empty(0)
    else:
        in_key = 0.5 * (inner_angle + np.append(inner_angle[1:], inner_angle[0] + two_pi))
    keys = np.concatenate([in_key, out_key])
    is_outer = np.concatenate([np.zeros(in_key.size, bool), np.ones(n_out, bool)])
    order = np.argsort(keys, kind="stable")
    is_outer = is_outer[order]
    i = np.cumsum(~is_outer) - (~is_outer)      # inner steps taken before this one
    j = np.cumsum(is_outer) - is_outer          # outer steps taken before this one
    a, a_next = inner[i % n_in], inner[(i + 1) % n_in]
    b, b_next = outer[j % n_out], outer[(j + 1) % n_out]
    third = np.where(is_outer, b_next, a_next)
    return np.stack([a, b, third], axis=1)


def disk(n_rings: int = 8, radius: float = 1.0) -> SurfaceMesh:
    """A flat disk in z = 0 made of concentric rings of nearly equilateral triangles.

    Vertex 0 is the centre; ring k = 1..n_rings has 6k vertices at radius
    ``k * radius / n_rings``, starting at angle 0 and turning
    counter-clockwise. Neighbouring rings are zipped together by angle, so
    the triangles are close to equilateral (all corner angles above 30 degrees).

    Parameters
    ----------
    n_rings : int, optional
        Number of rings (>= 1); ``disk(1)`` is a hexagon fan.
    radius : float, optional
        Radius of the outermost ring.

    Returns
    -------
    SurfaceMesh
        V = 3 n (n + 1) + 1, F = 6 n^2 triangles; a disk (chi = 1) with one
        boundary loop (the outer ring); normals +z.

    Examples
    --------
    >>> mesh = disk(2)
    >>> mesh.n_vertices, mesh.n_faces, mesh.n_boundary_loops
    (19, 24, 1)
    """
    n_rings = _check_at_least("n_rings", n_rings, 1)
    points = [np.zeros((1, 3))]
    faces = []
    prev_ids, prev_angle, start = np.array([0]), np.array([0.0]), 1
    for k in range(1, n_rings + 1):
        count = 6 * k
        angle = 2.0 * np.pi * np.arange(count) / count
        r = radius * k / n_rings
        points.append(np.stack([r * np.cos(angle), r * np.sin(angle), np.zeros(count)], axis=1))
        ids = np.arange(start, start + count)
        faces.append(_ring_strip(prev_ids, ids, prev_angle, angle))
        prev_ids, prev_angle, start = ids, angle, start + count
    return SurfaceMesh(np.vstack(points), np.vstack(faces))


def cylinder(n_around: int = 32, n_along: int = 8, radius: float = 1.0, height: float = 1.0,
             quads: bool = False) -> SurfaceMesh:
    """An open tube around the z axis from z = 0 to z = ``height`` (no caps).

    Vertex ``j * n_around + i`` is at angle ``2 pi i / n_around`` and height
    ``j * height / n_along``.

    Parameters
    ----------
    n_around : int, optional
        Number of cells around the axis (>= 3).
    n_along : int, optional
        Number of cells along the axis (>= 1).
    radius, height : float, optional
    quads : bool, optional
        Keep the cells as quads.

    Returns
    -------
    SurfaceMesh
        V = n_around (n_along + 1), F = 2 n_around n_along triangles (or
        n_around n_along quads); an annulus (chi = 0) with two boundary loops;
        normals point away from the axis.

    Examples
    --------
    >>> mesh = cylinder(8, 2)
    >>> mesh.n_vertices, mesh.n_boundary_loops, mesh.euler_characteristic()
    (24, 2, 0)
    """
    n_around = _check_at_least("n_around", n_around, 3)
    n_along = _check_at_least("n_along", n_along, 1)
    u = 2.0 * np.pi * np.arange(n_around) / n_around
    z = np.linspace(0.0, height, n_along + 1)
    uu, zz = np.meshgrid(u, z, indexing="xy")
    vertices = np.stack([radius * np.cos(uu), radius * np.sin(uu), zz], axis=-1).reshape(-1, 3)
    faces = grid_faces(n_around, n_along, wrap_u=True, wrap_v=False, quads=quads)
    return SurfaceMesh(vertices, faces)


def vertex_onering(k: int = 6, radius: float = 1.0) -> SurfaceMesh:
    """One interior vertex and its ring: a flat fan of k triangles in z = 0.

    Vertex 0 is at the origin; vertex ``i`` (1..k) is at angle
    ``2 pi (i - 1) / k`` on the circle of radius ``radius``; face ``i - 1`` is
    ``(0, i, i % k + 1)``.

    Parameters
    ----------
    k : int, optional
        Number of neighbours (>= 3).
    radius : float, optional

    Returns
    -------
    SurfaceMesh
        V = k + 1, E = 2k, F = k triangles; a disk (chi = 1), one boundary loop
        (vertices 1..k); vertex 0 is the only interior vertex; normals +z.

    Examples
    --------
    >>> mesh = vertex_onering(5)
    >>> mesh.degree(0), mesh.is_boundary_vertex(0), mesh.n_boundary_loops
    (5, False, 1)
    """
    vertices, faces = _fan(int(k), 0.0, radius)
    return SurfaceMesh(vertices, faces)


def open_cone(k: int = 6, height: float = 1.0, radius: float = 1.0) -> SurfaceMesh:
    """The mantle of a cone: apex 0 at ``(0, 0, height)`` over a k-gon in z = 0.

    Like :func:`vertex_onering` with the centre lifted, so the apex has angle
    sum below 2 pi (positive angle defect) when ``height != 0``.

    Parameters
    ----------
    k : int, optional
        Number of base vertices (>= 3).
    height, radius : float, optional

    Returns
    -------
    SurfaceMesh
        V = k + 1, E = 2k, F = k triangles; a disk (chi = 1), one boundary loop
        (the base polygon, vertices 1..k); normals point up and away from the
        axis (for ``height > 0``).

    Examples
    --------
    >>> open_cone(4).n_faces
    4
    """
    vertices, faces = _fan(int(k), float(height), radius)
    return SurfaceMesh(vertices, faces)


def l_shape(n: int = 4) -> SurfaceMesh:
    """The classic L-shaped domain ``[-1, 1]^2`` minus the quadrant ``(0, 1] x [-1, 0)``.

    A flat triangulated grid in z = 0 with ``n`` cells per unit length (cell
    diagonals as in :func:`grid`); the re-entrant corner (interior angle
    3 pi / 2) is at the origin.

    Parameters
    ----------
    n : int, optional
        Cells per unit length (>= 1).

    Returns
    -------
    SurfaceMesh
        V = 3 n^2 + 4 n + 1, F = 6 n^2 triangles; a disk (chi = 1) with one
        boundary loop; normals +z. Vertices are numbered row by row (y, then x
        increasing), skipping the removed quadrant.

    Examples
    --------
    >>> mesh = l_shape(1)
    >>> mesh.n_vertices, mesh.n_faces, mesh.n_boundary_loops
    (8, 6, 1)
    """
    n = _check_at_least("n", n, 1)
    cells = 2 * n
    faces = grid_faces(cells, cells, wrap_u=False, wrap_v=False)
    i, j = np.meshgrid(np.arange(cells), np.arange(cells), indexing="xy")
    removed_cell = ((i >= n) & (j < n)).ravel()
    faces = faces[np.repeat(~removed_cell, 2)]
    coords = np.linspace(-1.0, 1.0, cells + 1)
    xx, yy = np.meshgrid(coords, coords, indexing="xy")
    vertices = np.stack([xx.ravel(), yy.ravel(), np.zeros(xx.size)], axis=1)
    used = np.zeros(vertices.shape[0], dtype=bool)
    used[faces.ravel()] = True
    new_index = np.cumsum(used) - 1
    return SurfaceMesh(vertices[used], new_index[faces])


# --------------------------------------------------------------- refinement
def subdivide(mesh: SurfaceMesh, levels: int = 1) -> SurfaceMesh:
    """1-to-4 midpoint subdivision of a triangle mesh (positions are not smoothed).

    Vectorized: each level costs a few numpy passes over the faces. Old
    vertices keep their indices; at each level the midpoint of edge ``e``
    becomes vertex ``V + e`` (edges numbered as in the mesh being split), and
    face ``f`` becomes faces ``4f .. 4f+3`` (the corner triangles at its
    first, second and third vertex, then the middle one), with the same
    orientation. Boundaries and genus are kept.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    levels : int, optional
        Number of times to subdivide (default 1).

    Returns
    -------
    SurfaceMesh
        V' = V + E, E' = 2E + 3F, F' = 4F per level.

    Raises
    ------
    NotATriangleMeshError
        ``mesh`` has a face with more than three vertices.

    Examples
    --------
    >>> subdivide(tetrahedron()).n_faces
    16
    """
    levels = _check_at_least("levels", levels, 0)
    if not mesh.is_triangle_mesh():
        sizes = mesh.face_sizes()
        bad = int(np.flatnonzero(sizes != 3)[0])
        raise NotATriangleMeshError(f"subdivide needs triangles; face {bad} has {int(sizes[bad])} vertices")
    for _ in range(levels):
        vertices, faces, _edges = _midpoint_subdivision(
            np.asarray(mesh.positions), mesh.fv_indices(), mesh.fe_indices())
        mesh = SurfaceMesh(vertices, faces)
    return mesh


# --------------------------------------------------------------- higher genus
def _voxel_boundary(solid: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Outward triangles of the boundary of a set of unit voxels (vertices at the grid corners)."""
    S = np.pad(solid, 1)
    shape = np.array(S.shape) + 1
    quads = []
    for axis in range(3):
        others = [d for d in range(3) if d != axis]
        diff = np.diff(S.astype(np.int8), axis=axis)          # +1: solid on the far side of the face
        for sign in (1, -1):
            idx = np.argwhere(diff == sign)
            if idx.size == 0:
                continue
            idx[:, axis] += 1                                   # the face's coordinate along axis
            corners = []
            for du, dv in ((0, 0), (1, 0), (1, 1), (0, 1)):
                c = idx.copy()
                c[:, others[0]] += du
                c[:, others[1]] += dv
                corners.append(np.ravel_multi_index(c.T, shape))
            q = np.stack(corners, axis=1)
            # (others[0], others[1], axis) is right-handed for axis 0 and 2; the normal must leave the solid
            if (sign == 1) != (axis == 1):
                q = q[:, ::-1]
            quads.append(q)
    Q = np.concatenate(quads)
    used, inverse = np.unique(Q, return_inverse=True)
    Q = inverse.reshape(Q.shape)
    V = np.stack(np.unravel_index(used, shape), axis=1).astype(float)
    return V, np.concatenate([Q[:, [0, 1, 2]], Q[:, [0, 2, 3]]])


def pretzel(genus: int = 2, levels: int = 2, smoothing: int = 20) -> SurfaceMesh:
    """A smooth closed surface of genus ``genus``: a ladder of voxels with ``genus`` holes, smoothed.

    The boundary of a ``(2 genus + 1) x 3 x 1`` block of unit voxels with every
    other middle voxel removed (one hole each) is triangulated, refined by
    ``levels`` midpoint subdivisions and smoothed by ``smoothing * 2**levels``
    Taubin steps (lambda 0.5, mu -0.53, umbrella weights), which round it into a
    pretzel centred at the origin (voxels of side 1: about 5 x 3 x 1 for genus 2).
    Irregular valence at the voxel corners; angles 25-110 degrees.

    Parameters
    ----------
    genus : int
        Number of handles (>= 1).
    levels : int
        Midpoint subdivisions (>= 0); genus 2 has 198, 798, 3198 vertices at levels 1, 2, 3.
    smoothing : int
        Taubin steps before refinement (>= 0); ``smoothing * 2**levels`` are run on the refined mesh.

    Returns
    -------
    SurfaceMesh
        Closed, one component, Euler characteristic ``2 - 2 genus``, outward normals.

    Examples
    --------
    >>> mesh = pretzel(2, levels=1)
    >>> mesh.euler_characteristic(), mesh.is_closed()
    (-2, True)
    """
    import scipy.sparse as sp
    genus = _check_at_least("genus", genus, 1)
    levels = int(levels)
    if levels < 0 or smoothing < 0:
        raise MeshError(f"levels and smoothing must be >= 0, got {levels}, {smoothing}")
    solid = np.ones((2 * genus + 1, 3, 1), bool)
    solid[1::2, 1, :] = False
    V, F = _voxel_boundary(solid)
    mesh = subdivide(SurfaceMesh(V, F), levels) if levels else SurfaceMesh(V, F)
    V, F = np.asarray(mesh.positions, float).copy(), np.asarray(mesh.fv_indices())
    i = F[:, [0, 1, 2, 1, 2, 0]].ravel()
    j = F[:, [1, 2, 0, 0, 1, 2]].ravel()
    A = sp.csr_matrix((np.ones(i.size), (i, j)), shape=(len(V), len(V)))
    A.data[:] = 1.0                                             # each neighbour once
    W = sp.diags(1.0 / np.asarray(A.sum(axis=1)).ravel()) @ A  # umbrella: mean of the neighbours
    for _ in range(smoothing * 2 ** levels):
        V += 0.5 * (W @ V - V)
        V -= 0.53 * (W @ V - V)
    return SurfaceMesh(V - V.mean(axis=0), F)


# --------------------------------------------------------------- polygon meshes
def quad_sphere(n: int = 8, radius: float = 1.0) -> SurfaceMesh:
    """A cube-sphere: each face of a cube cut into ``n`` x ``n`` quads, pushed onto the sphere.

    The grid on each cube face is equi-angular (``tan`` spacing, as in
    cubed-sphere climate grids), so the quads are closer to square than
    those of a uniform grid projected radially. The quads are not planar
    (each is a patch of the sphere); their vertices lie on the sphere.

    Parameters
    ----------
    n : int, optional
        Quads along each edge of a cube face (>= 1).
    radius : float, optional

    Returns
    -------
    SurfaceMesh
        V = 6 n^2 + 2, E = 12 n^2, F = 6 n^2 quads; closed, genus 0; outward
        normals. The eight cube corners are the vertices of degree 3.

    Examples
    --------
    >>> mesh = quad_sphere(4)
    >>> mesh.n_vertices, mesh.n_faces, mesh.euler_characteristic(), mesh.is_triangle_mesh()
    (98, 96, 2, False)
    """
    n = _check_at_least("n", n, 1)
    ticks = np.arange(n + 1)
    faces, keys, base = [], [], 0
    for axis in range(3):
        for side in (0, n):
            u_axis, v_axis = (axis + 1) % 3, (axis + 2) % 3
            uu, vv = np.meshgrid(ticks, ticks, indexing="xy")
            lattice = np.zeros((n + 1, n + 1, 3), dtype=np.int64)
            lattice[..., axis], lattice[..., u_axis], lattice[..., v_axis] = side, uu, vv
            keys.append(lattice.reshape(-1, 3))
            cells = grid_faces(n, n, wrap_u=False, wrap_v=False, quads=True) + base
            base += (n + 1) ** 2
            # (u, v) is counter-clockwise seen from +axis: keep it on the + side, reverse it on the - side
            faces.append(cells if side == n else cells[:, ::-1])
    keys = np.concatenate(keys)
    unique, inverse = np.unique(keys, axis=0, return_inverse=True)
    faces = inverse.reshape(-1)[np.concatenate(faces)]
    cube_point = np.tan((unique / n - 0.5) * (np.pi / 2))          # equi-angular: in [-1, 1]
    vertices = radius * cube_point / np.linalg.norm(cube_point, axis=1, keepdims=True)
    return SurfaceMesh(vertices, faces)


def polygon_disk(k: int = 5, height: float = 0.0) -> SurfaceMesh:
    """A flat disk of mixed polygons: a central ``k``-gon, a ring of ``k`` quads, ``k`` triangles outside.

    Vertex ``i < k`` is the central polygon's corner ``i`` (radius 1), vertex
    ``k + i`` the outer corner of quad ``i`` (radius 2), vertex ``2k + i`` the
    tip of triangle ``i`` (radius 3, halfway between). Face 0 is the
    ``k``-gon, faces ``1 .. k`` the quads, faces ``k+1 .. 2k`` the triangles.

    Parameters
    ----------
    k : int, optional
        Degree of the central polygon (>= 3; 5 gives a triangle-quad-pentagon mesh).
    height : float, optional
        ``z`` of the ring of radius 2 (0: a planar mesh; otherwise the quads are
        not planar, a test case for the polygon operators).

    Returns
    -------
    SurfaceMesh
        V = 3k, F = 2k + 1 (one k-gon, k quads, k triangles), one boundary loop.

    Examples
    --------
    >>> mesh = polygon_disk(5)
    >>> sorted(set(mesh.face_sizes().tolist())), mesh.n_boundary_loops
    ([3, 4, 5], 1)
    """
    k = _check_at_least("k", k, 3)
    angle = 2 * np.pi * np.arange(k) / k
    half = angle + np.pi / k
    ring = lambda r, a, z: np.stack([r * np.cos(a), r * np.sin(a), np.full(k, z)], axis=1)   # noqa: E731
    vertices = np.concatenate([ring(1.0, angle, 0.0), ring(2.0, angle, height), ring(3.0, half, 0.0)])
    i = np.arange(k)
    j = (i + 1) % k
    faces = [list(range(k))]
    faces += np.stack([i, k + i, k + j, j], axis=1).tolist()
    faces += np.stack([k + i, 2 * k + i, k + j], axis=1).tolist()
    return SurfaceMesh(vertices, faces)


def grid_with_holes(nx: int = 12, ny: int = 12, holes=((2, 2, 5, 5), (7, 6, 10, 9)), width: float = 1.0,
                    height: float | None = None, quads: bool = True) -> SurfaceMesh:
    """A flat grid with rectangular holes: several boundary loops (quads by default).

    The grid of :func:`grid` (``nx`` x ``ny`` cells of ``[0, width] x [0,
    height]``) without the cells of each hole; vertices left with no face
    are removed (the others keep their order).

    Parameters
    ----------
    nx, ny : int, optional
        Number of cells along x and y (>= 1).
    holes : sequence of (i0, j0, i1, j1), optional
        Cell rectangles ``i0 <= i < i1``, ``j0 <= j < j1`` to cut out. Each
        must be non-empty and lie at least one cell inside the grid, and two
        holes at least one cell apart (otherwise a vertex would join two
        boundary loops: a non-manifold vertex).
    width, height : float, optional
        As for :func:`grid`.
    quads : bool, optional
        Quad cells (default) or each cell split into two triangles.

    Returns
    -------
    SurfaceMesh
        One outer boundary loop and one per hole; chi = 1 - len(holes);
        normals +z.

    Raises
    ------
    ValueError
        A hole that is empty, touches the outer boundary, or touches or
        overlaps another hole (named by its index).

    Examples
    --------
    >>> mesh = grid_with_holes()
    >>> mesh.n_boundary_loops, mesh.euler_characteristic(), mesh.is_triangle_mesh()
    (3, -1, False)
    """
    nx = _check_at_least("nx", nx, 1)
    ny = _check_at_least("ny", ny, 1)
    holes = [tuple(int(c) for c in hole) for hole in holes]
    for k, (i0, j0, i1, j1) in enumerate(holes):
        if not (i0 < i1 and j0 < j1):
            raise ValueError(f"grid_with_holes: hole {k} {holes[k]} is empty (need i0 < i1 and j0 < j1)")
        if not (1 <= i0 and i1 <= nx - 1 and 1 <= j0 and j1 <= ny - 1):
            raise ValueError(f"grid_with_holes: hole {k} {holes[k]} must lie at least one cell inside the "
                             f"{nx} x {ny} grid")
        for m, (a0, b0, a1, b1) in enumerate(holes[:k]):
            if i0 <= a1 and a0 <= i1 and j0 <= b1 and b0 <= j1:
                raise ValueError(f"grid_with_holes: holes {m} {holes[m]} and {k} {holes[k]} touch or overlap "
                                 "(keep at least one cell between them)")
    base = grid(nx, ny, width, height, quads=True)
    keep = np.ones((ny, nx), dtype=bool)                      # cell (i, j) is quad j * nx + i
    for i0, j0, i1, j1 in holes:
        keep[j0:j1, i0:i1] = False
    cells = np.asarray(base.fv_indices()).reshape(ny * nx, 4)[keep.ravel()]
    used = np.unique(cells)
    new_id = np.full(base.n_vertices, -1, dtype=np.int64)
    new_id[used] = np.arange(used.size)
    faces = new_id[cells]
    if not quads:                                            # the diagonal of grid(): (i, j) to (i+1, j+1)
        faces = np.concatenate([faces[:, [0, 1, 2]], faces[:, [0, 2, 3]]]).reshape(2, -1, 3)
        faces = faces.transpose(1, 0, 2).reshape(-1, 3)
    return SurfaceMesh(np.asarray(base.positions)[used], faces)
