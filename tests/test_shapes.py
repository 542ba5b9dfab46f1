"""Counts, topology, orientation and geometry of the named shapes."""

from __future__ import annotations

import doctest

import numpy as np
import pytest

from halfedge import MeshError, NotATriangleMeshError, SurfaceMesh, shapes


# ----------------------------------------------------------------- helpers
def directed_edges(mesh: SurfaceMesh) -> np.ndarray:
    """(sum of face sizes, 2) array of the directed edges of all faces."""
    pairs = []
    for face in mesh.fv_indices():
        face = face[face >= 0]
        pairs.append(np.stack([face, np.roll(face, -1)], axis=1))
    return np.vstack(pairs)


def triangles(mesh: SurfaceMesh) -> np.ndarray:
    return (mesh if mesh.is_triangle_mesh() else mesh.triangulated()).fv_indices()


def area_vectors(mesh: SurfaceMesh) -> np.ndarray:
    """(T, 3): twice the area times the unit normal of every (fan) triangle."""
    p = mesh.positions[triangles(mesh)]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


def signed_volume(mesh: SurfaceMesh) -> float:
    p = mesh.positions[triangles(mesh)]
    return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0)


def corner_angles(mesh: SurfaceMesh) -> np.ndarray:
    p = mesh.positions[triangles(mesh)]
    out = []
    for i in range(3):
        u, w = p[:, (i + 1) % 3] - p[:, i], p[:, (i + 2) % 3] - p[:, i]
        out.append(np.arctan2(np.linalg.norm(np.cross(u, w), axis=1), np.einsum("ij,ij->i", u, w)))
    return np.degrees(np.stack(out, axis=1))


# name -> (factory, V, E, F, boundary loops, chi)
SHAPES = {
    "tetrahedron": (shapes.tetrahedron, 4, 6, 4, 0, 2),
    "cube": (shapes.cube, 8, 12, 6, 0, 2),
    "icosphere0": (lambda: shapes.icosphere(0), 12, 30, 20, 0, 2),
    "icosphere1": (lambda: shapes.icosphere(1), 42, 120, 80, 0, 2),
    "icosphere3": (lambda: shapes.icosphere(3), 642, 1920, 1280, 0, 2),
    "torus": (shapes.torus, 512, 1536, 1024, 0, 0),
    "torus_small": (lambda: shapes.torus(3, 3), 9, 27, 18, 0, 0),
    "torus_quads": (lambda: shapes.torus(6, 4, quads=True), 24, 48, 24, 0, 0),
    "grid": (shapes.grid, 121, 320, 200, 1, 1),
    "grid_3x2": (lambda: shapes.grid(3, 2), 12, 23, 12, 1, 1),
    "grid_1x1": (lambda: shapes.grid(1, 1), 4, 5, 2, 1, 1),
    "grid_quads": (lambda: shapes.grid(3, 2, quads=True), 12, 17, 6, 1, 1),
    "disk": (shapes.disk, 217, 600, 384, 1, 1),
    "disk_1": (lambda: shapes.disk(1), 7, 12, 6, 1, 1),
    "cylinder": (shapes.cylinder, 288, 800, 512, 2, 0),
    "cylinder_1": (lambda: shapes.cylinder(3, 1), 6, 12, 6, 2, 0),
    "cylinder_quads": (lambda: shapes.cylinder(5, 2, quads=True), 15, 25, 10, 2, 0),
    "vertex_onering": (shapes.vertex_onering, 7, 12, 6, 1, 1),
    "vertex_onering_3": (lambda: shapes.vertex_onering(3), 4, 6, 3, 1, 1),
    "open_cone": (lambda: shapes.open_cone(5), 6, 10, 5, 1, 1),
    "l_shape": (shapes.l_shape, 65, 160, 96, 1, 1),
    "l_shape_1": (lambda: shapes.l_shape(1), 8, 13, 6, 1, 1),
}

CLOSED = ["tetrahedron", "cube", "icosphere0", "icosphere1", "icosphere3", "torus",
          "torus_small", "torus_quads"]
FLAT = ["grid", "grid_3x2", "grid_1x1", "grid_quads", "disk", "disk_1", "vertex_onering",
        "vertex_onering_3", "l_shape", "l_shape_1"]


@pytest.fixture(params=sorted(SHAPES))
def named(request):
    factory, *expected = SHAPES[request.param]
    return request.param, factory(), expected


# ----------------------------------------------------------------- topology
def test_counts_and_euler_characteristic(named):
    name, mesh, (V, E, F, loops, chi) = named
    assert isinstance(mesh, SurfaceMesh)
    mesh.validate()
    assert (mesh.n_vertices, mesh.n_edges, mesh.n_faces) == (V, E, F), name
    assert mesh.n_boundary_loops == loops
    assert mesh.euler_characteristic() == V - E + F == chi
    assert mesh.is_closed() == (loops == 0)
    assert mesh.n_components == 1
    assert mesh.isolated_vertices().size == 0


def test_each_directed_edge_used_once(named):
    _name, mesh, _expected = named
    pairs = directed_edges(mesh)
    assert np.unique(pairs, axis=0).shape[0] == pairs.shape[0]


def test_is_triangle_mesh_unless_quads(named):
    name, mesh, _expected = named
    assert mesh.is_triangle_mesh() == (name != "cube" and not name.endswith("quads"))


@pytest.mark.parametrize("s", [0, 1, 2, 4])
def test_icosphere_counts_formula(s):
    mesh = shapes.icosphere(s)
    assert mesh.n_vertices == 10 * 4**s + 2
    assert mesh.n_faces == 20 * 4**s
    assert mesh.n_edges == 30 * 4**s


@pytest.mark.parametrize("n", [1, 2, 5])
def test_disk_counts_formula(n):
    mesh = shapes.disk(n)
    assert (mesh.n_vertices, mesh.n_faces) == (3 * n * (n + 1) + 1, 6 * n * n)


@pytest.mark.parametrize("n", [1, 2, 3])
def test_l_shape_counts_formula(n):
    mesh = shapes.l_shape(n)
    assert (mesh.n_vertices, mesh.n_faces) == (3 * n * n + 4 * n + 1, 6 * n * n)


@pytest.mark.parametrize("nx, ny", [(1, 1), (4, 3), (2, 7)])
def test_grid_boundary_is_one_loop_around(nx, ny):
    mesh = shapes.grid(nx, ny)
    (loop,) = mesh.boundary_loop_vertices()
    assert len(loop) == 2 * (nx + ny)
    assert np.count_nonzero(~mesh.boundary_vertex_mask()) == (nx - 1) * (ny - 1)


def test_cylinder_loops_are_the_two_rims():
    mesh = shapes.cylinder(7, 3, height=2.0)
    loops = mesh.boundary_loop_vertices()
    assert all(len(loop) == 7 for loop in loops)
    for loop in loops:
        assert np.ptp(mesh.positions[loop, 2]) == 0.0
    assert sorted(mesh.positions[loop[0], 2] for loop in loops) == [0.0, 2.0]


@pytest.mark.parametrize("k", [3, 4, 6, 11])
def test_vertex_onering(k):
    mesh = shapes.vertex_onering(k)
    assert not mesh.is_boundary_vertex(0)
    assert all(mesh.is_boundary_vertex(v) for v in range(1, k + 1))
    assert mesh.degree(0) == k
    ring = list(mesh.adjacent_vertices(0))     # counter-clockwise: 1, 2, ..., k up to rotation
    start = ring.index(1)
    assert ring[start:] + ring[:start] == list(range(1, k + 1))
    np.testing.assert_allclose(mesh.positions[0], 0.0, rtol=0, atol=0)
    np.testing.assert_allclose(np.linalg.norm(mesh.positions[1:], axis=1), 1.0, rtol=1e-14, atol=0)


def test_tetrahedron_ring_of_vertex_0():
    # counter-clockwise around the outward normal: 1, 3, 2 up to the starting neighbour
    ring = list(shapes.tetrahedron().adjacent_vertices(0))
    start = ring.index(1)
    assert ring[start:] + ring[:start] == [1, 3, 2]


# ----------------------------------------------------------------- orientation
@pytest.mark.parametrize("name", CLOSED)
def test_closed_shapes_have_positive_volume(name):
    mesh = SHAPES[name][0]()
    assert signed_volume(mesh) > 0


def test_volumes():
    assert signed_volume(shapes.cube()) == pytest.approx(1.0)
    assert signed_volume(shapes.cube(2.0)) == pytest.approx(8.0)
    edge = np.sqrt(8.0 / 3.0)  # regular tetrahedron inscribed in the unit sphere
    assert signed_volume(shapes.tetrahedron()) == pytest.approx(edge**3 / (6 * np.sqrt(2)))
    assert signed_volume(shapes.icosphere(4, radius=2.0)) == pytest.approx(4 / 3 * np.pi * 8, rel=5e-3)
    torus = shapes.torus(128, 64, major_radius=2.0, minor_radius=0.5)
    assert signed_volume(torus) == pytest.approx(2 * np.pi**2 * 2.0 * 0.25, rel=5e-3)


@pytest.mark.parametrize("name", [n for n in CLOSED if n != "torus_small"])
def test_closed_shapes_face_normals_point_outward(name):
    mesh = SHAPES[name][0]()
    p = mesh.positions[triangles(mesh)]
    centroid = p.mean(axis=1)
    if name.startswith("torus"):
        # away from the tube's centre line (the circle of radius R in z = 0)
        radial = centroid * [1.0, 1.0, 0.0]
        radial /= np.linalg.norm(radial, axis=1, keepdims=True)
        outward = centroid - radial * 1.0
    else:
        outward = centroid
    assert np.all(np.einsum("ij,ij->i", area_vectors(mesh), outward) > 0)


@pytest.mark.parametrize("name", FLAT)
def test_flat_shapes_lie_in_z0_with_normals_plus_z(name):
    mesh = SHAPES[name][0]()
    np.testing.assert_array_equal(mesh.positions[:, 2], 0.0)
    normals = area_vectors(mesh)
    assert np.all(normals[:, 2] > 0)
    np.testing.assert_allclose(normals[:, :2], 0.0, rtol=0, atol=1e-15)


def test_tube_and_cone_normals_point_away_from_axis():
    for mesh in (shapes.cylinder(), shapes.open_cone(7, height=0.5)):
        p = mesh.positions[triangles(mesh)]
        radial = p.mean(axis=1) * [1.0, 1.0, 0.0]
        assert np.all(np.einsum("ij,ij->i", area_vectors(mesh), radial) > 0)
    assert np.all(area_vectors(shapes.open_cone(7, height=0.5))[:, 2] > 0)


# ----------------------------------------------------------------- geometry
@pytest.mark.parametrize("radius", [1.0, 0.25])
def test_icosphere_vertices_on_sphere(radius):
    mesh = shapes.icosphere(3, radius=radius)
    np.testing.assert_allclose(np.linalg.norm(mesh.positions, axis=1), radius, rtol=1e-14, atol=0)


def test_torus_vertices_on_torus():
    R, r = 1.5, 0.5
    p = shapes.torus(10, 7, R, r).positions
    distance_to_core = np.hypot(np.hypot(p[:, 0], p[:, 1]) - R, p[:, 2])
    np.testing.assert_allclose(distance_to_core, r, rtol=1e-12, atol=0)


def test_flat_areas():
    def area(mesh):
        return 0.5 * np.linalg.norm(area_vectors(mesh), axis=1).sum()
    assert area(shapes.grid(4, 3, width=2.0, height=3.0)) == pytest.approx(6.0)
    assert area(shapes.grid(2, 2, width=2.0)) == pytest.approx(4.0)
    assert area(shapes.l_shape(3)) == pytest.approx(3.0)
    hexagon = 6 * np.sqrt(3) / 4
    assert area(shapes.vertex_onering(6)) == pytest.approx(hexagon)
    assert area(shapes.disk(1)) == pytest.approx(hexagon)
    assert area(shapes.disk(30)) == pytest.approx(np.pi, rel=1e-2)


def test_disk_triangles_are_well_shaped():
    mesh = shapes.disk(12)
    assert corner_angles(mesh).min() > 30.0
    (loop,) = mesh.boundary_loop_vertices()
    np.testing.assert_allclose(np.linalg.norm(mesh.positions[loop], axis=1), 1.0, rtol=1e-14, atol=0)


def test_l_shape_reentrant_corner_at_origin():
    mesh = shapes.l_shape(2)
    p = mesh.positions
    origin = int(np.flatnonzero(np.all(p == 0.0, axis=1))[0])
    assert mesh.is_boundary_vertex(origin)
    assert not np.any((p[:, 0] > 0) & (p[:, 1] < 0))     # the removed quadrant
    # interior angle 3 pi / 2 at the re-entrant corner
    angles = corner_angles(mesh)
    fv = mesh.fv_indices()
    assert angles[fv == origin].sum() == pytest.approx(270.0)


# ----------------------------------------------------------------- subdivide
@pytest.mark.parametrize("factory", [shapes.tetrahedron, lambda: shapes.grid(3, 2),
                                     lambda: shapes.cylinder(5, 2), lambda: shapes.torus(4, 3)])
def test_subdivide_counts_and_topology(factory):
    mesh = factory()
    fine = shapes.subdivide(mesh)
    fine.validate()
    V, E, F = mesh.n_vertices, mesh.n_edges, mesh.n_faces
    assert (fine.n_vertices, fine.n_edges, fine.n_faces) == (V + E, 2 * E + 3 * F, 4 * F)
    assert fine.euler_characteristic() == mesh.euler_characteristic()
    assert fine.n_boundary_loops == mesh.n_boundary_loops
    np.testing.assert_array_equal(fine.positions[:V], mesh.positions)
    # vertex V + e is the midpoint of edge e
    ev = mesh.ev_indices()
    np.testing.assert_allclose(fine.positions[V:], mesh.positions[ev].mean(axis=1), rtol=1e-15, atol=1e-15)
    # children keep the orientation of their parent
    parent = np.repeat(area_vectors(mesh), 4, axis=0)
    assert np.all(np.einsum("ij,ij->i", area_vectors(fine), parent) > 0)


def test_subdivide_levels_and_area():
    mesh = shapes.grid(2, 2)
    twice = shapes.subdivide(mesh, levels=2)
    assert twice.n_faces == 16 * mesh.n_faces
    assert 0.5 * np.linalg.norm(area_vectors(twice), axis=1).sum() == pytest.approx(1.0)
    assert shapes.subdivide(mesh, levels=0) is mesh


def test_subdivide_rejects_polygons():
    with pytest.raises(NotATriangleMeshError, match="face 0"):
        shapes.subdivide(shapes.cube())


def test_icosphere_subdivision_matches_subdivide_counts():
    assert shapes.icosphere(2).n_faces == shapes.subdivide(shapes.icosphere(0), 2).n_faces


# ----------------------------------------------------------------- errors and docs
@pytest.mark.parametrize("call", [
    lambda: shapes.torus(2, 8), lambda: shapes.torus(8, 2),
    lambda: shapes.torus(minor_radius=1.0, major_radius=1.0),
    lambda: shapes.grid(0, 3), lambda: shapes.disk(0), lambda: shapes.cylinder(2, 3),
    lambda: shapes.cylinder(5, 0), lambda: shapes.vertex_onering(2), lambda: shapes.open_cone(2),
    lambda: shapes.icosphere(-1), lambda: shapes.l_shape(0),
])
def test_bad_parameters_raise(call):
    with pytest.raises(MeshError):
        call()


def test_docstring_examples():
    failures, tried = doctest.testmod(shapes, verbose=False)
    assert tried > 10
    assert failures == 0
