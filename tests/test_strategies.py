"""The public hypothesis strategies draw valid manifold meshes of the promised kind."""

from __future__ import annotations

import doctest

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from halfedge import SurfaceMesh, shapes
from halfedge.testing import (
    ANGLE_FLOOR,
    convex_hull_spheres,
    delaunay_disks,
    meshes,
    multi_boundary_meshes,
    perturbed_tori,
)
from halfedge.testing import strategies as strategies_module

FAST = settings(max_examples=40, deadline=None)


# ----------------------------------------------------------------- helpers
def fan_triangles(mesh: SurfaceMesh) -> np.ndarray:
    return (mesh if mesh.is_triangle_mesh() else mesh.triangulated()).fv_indices()


def area_vectors(mesh: SurfaceMesh) -> np.ndarray:
    p = mesh.positions[fan_triangles(mesh)]
    return np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


def signed_volume(mesh: SurfaceMesh) -> float:
    p = mesh.positions[fan_triangles(mesh)]
    return float(np.einsum("ij,ij->i", p[:, 0], np.cross(p[:, 1], p[:, 2])).sum() / 6.0)


def min_corner_angle(mesh: SurfaceMesh) -> float:
    """Smallest corner angle of the faces (polygon corners for polygons), degrees."""
    smallest = 180.0
    positions = mesh.positions
    for face in mesh.fv_indices():
        face = face[face >= 0]
        p = positions[face]
        u = np.roll(p, -1, axis=0) - p
        w = np.roll(p, 1, axis=0) - p
        angle = np.arctan2(np.linalg.norm(np.cross(u, w), axis=1), np.einsum("ij,ij->i", u, w))
        smallest = min(smallest, float(np.degrees(angle).min()))
    return smallest


def check_manifold(mesh: SurfaceMesh) -> None:
    """validate() plus the facts the strategies promise on top of it."""
    assert isinstance(mesh, SurfaceMesh)
    mesh.validate()
    assert mesh.isolated_vertices().size == 0
    assert mesh.n_components == 1
    assert mesh.euler_characteristic() == mesh.n_vertices - mesh.n_edges + mesh.n_faces
    # every directed edge is used by at most one face
    pairs = []
    for face in mesh.fv_indices():
        face = face[face >= 0]
        pairs.append(np.stack([face, np.roll(face, -1)], axis=1))
    pairs = np.vstack(pairs)
    assert np.unique(pairs, axis=0).shape[0] == pairs.shape[0]
    # boundary loops are simple and pairwise disjoint (no bowtie vertex)
    loop_vertices = [v for loop in mesh.boundary_loop_vertices() for v in loop]
    assert len(loop_vertices) == len(set(loop_vertices))
    # no (nearly) degenerate face
    assert min_corner_angle(mesh) >= ANGLE_FLOOR - 1e-9


# ----------------------------------------------------------------- each strategy
@FAST
@given(delaunay_disks())
def test_delaunay_disks_are_flat_disks(mesh):
    check_manifold(mesh)
    assert mesh.is_triangle_mesh()
    assert mesh.euler_characteristic() == 1
    assert mesh.n_boundary_loops == 1
    np.testing.assert_array_equal(mesh.positions[:, 2], 0.0)
    assert np.all(area_vectors(mesh)[:, 2] > 0)           # counter-clockwise seen from +z
    assert np.all(np.linalg.norm(mesh.positions, axis=1) <= 1.0 + 1e-12)


@FAST
@given(convex_hull_spheres())
def test_convex_hull_spheres_are_closed_outward_spheres(mesh):
    check_manifold(mesh)
    assert mesh.is_closed()
    assert mesh.euler_characteristic() == 2
    assert mesh.n_faces == 2 * mesh.n_vertices - 4
    np.testing.assert_allclose(np.linalg.norm(mesh.positions, axis=1), 1.0, rtol=1e-12, atol=0)
    assert signed_volume(mesh) > 0
    # convex: every vertex is on the inner side of every face plane
    p = mesh.positions
    fv = mesh.fv_indices()
    normals = area_vectors(mesh)
    offsets = np.einsum("ij,ij->i", normals, p[fv[:, 0]])
    assert np.all(normals @ p.T <= offsets[:, None] + 1e-9)


@FAST
@given(perturbed_tori())
def test_perturbed_tori_have_genus_one(mesh):
    check_manifold(mesh)
    assert mesh.is_closed()
    assert mesh.euler_characteristic() == 0
    assert mesh.n_faces == 2 * mesh.n_vertices
    assert signed_volume(mesh) > 0


@FAST
@given(multi_boundary_meshes())
def test_multi_boundary_meshes_have_several_loops(mesh):
    check_manifold(mesh)
    loops = mesh.n_boundary_loops
    assert loops >= 2
    assert mesh.euler_characteristic() == 2 - loops      # genus 0


@FAST
@given(multi_boundary_meshes(max_holes=2))
def test_multi_boundary_max_holes(mesh):
    check_manifold(mesh)
    assert 2 <= mesh.n_boundary_loops <= 4                # a tube with two holes has 4


@pytest.mark.parametrize("strategy, low, high", [
    (delaunay_disks, 3, 12), (delaunay_disks, 40, 45), (convex_hull_spheres, 4, 7),
    (convex_hull_spheres, 50, 50), (perturbed_tori, 9, 30), (perturbed_tori, 60, 80),
])
def test_vertex_count_in_range(strategy, low, high):
    @settings(max_examples=25, deadline=None)
    @given(strategy(min_points=low, max_points=high))
    def check(mesh):
        assert low <= mesh.n_vertices <= high

    check()


# ----------------------------------------------------------------- options
@pytest.mark.parametrize("kind", ["disk", "sphere", "torus", "multi_boundary"])
def test_min_angle_filter_is_respected(kind):
    @settings(max_examples=25, deadline=None)
    @given(meshes(kind=kind, min_angle=20.0))
    def check(mesh):
        check_manifold(mesh)
        assert min_corner_angle(mesh) >= 20.0

    check()


def check_topology(mesh: SurfaceMesh) -> None:
    """Closed meshes are spheres or tori; the others are genus 0 with holes."""
    if mesh.is_closed():
        assert mesh.euler_characteristic() in (0, 2)
    else:
        assert mesh.euler_characteristic() == 2 - mesh.n_boundary_loops


@FAST
@given(meshes(relabel=True))
def test_relabelled_meshes_are_valid(mesh):
    check_manifold(mesh)
    check_topology(mesh)


@FAST
@given(st.integers(0, 2**32 - 1), st.sampled_from(["disk", "torus", "mixed"]))
def test_relabel_keeps_the_mesh(seed, which):
    rng = np.random.default_rng(seed)
    base = {"disk": shapes.disk(2), "torus": shapes.torus(5, 3),
            "mixed": SurfaceMesh(shapes.cube().positions,
                                 [[0, 2, 3, 1], [4, 5, 7], [4, 7, 6], [0, 1, 5, 4], [2, 6, 7, 3],
                                  [0, 4, 6, 2], [1, 3, 7, 5]])}[which]
    faces = [list(f[f >= 0]) for f in base.fv_indices()]
    vertices, new_faces = strategies_module._relabel(rng, np.array(base.positions), faces)
    mesh = SurfaceMesh(vertices, new_faces)
    mesh.validate()
    assert (mesh.n_vertices, mesh.n_edges, mesh.n_faces, mesh.n_boundary_loops) == \
        (base.n_vertices, base.n_edges, base.n_faces, base.n_boundary_loops)
    assert signed_volume(mesh) == pytest.approx(signed_volume(base))

    # the same faces, as cycles of positions (orientation kept, start rotated)
    def canonical(positions, face_list):
        out = set()
        for face in face_list:
            pts = [tuple(positions[v]) for v in face]
            k = pts.index(min(pts))
            out.add(tuple(pts[k:] + pts[:k]))
        return out

    assert canonical(vertices, new_faces) == canonical(base.positions, faces)


@FAST
@given(meshes(kind="any", min_points=10, polygons=True))
def test_polygons_option_merges_triangles_into_quads(mesh):
    check_manifold(mesh)
    sizes = mesh.face_sizes()
    assert set(np.unique(sizes)) <= {3, 4}
    assert sizes.max() == 4
    check_topology(mesh)


@FAST
@given(delaunay_disks(polygons=True, relabel=True))
def test_polygon_disks_stay_flat_and_counter_clockwise(mesh):
    check_manifold(mesh)
    assert mesh.euler_characteristic() == 1
    # quads are convex, so every fan triangle of every rotation is counter-clockwise
    assert np.all(area_vectors(mesh)[:, 2] > 0)
    assert mesh.triangulated().n_edges >= mesh.n_edges


@FAST
@given(convex_hull_spheres(polygons=True))
def test_polygon_meshes_triangulate_back(mesh):
    check_manifold(mesh)
    tri = mesh.triangulated()
    tri.validate()
    n_quads = int(np.count_nonzero(mesh.face_sizes() == 4))
    assert tri.n_faces == mesh.n_faces + n_quads
    assert tri.euler_characteristic() == 2


# ----------------------------------------------------------------- the union strategy
@pytest.mark.parametrize("kind, chis, closed", [
    ("disk", {1}, False), ("sphere", {2}, True), ("torus", {0}, True),
    ("closed", {0, 2}, True), (["sphere", "torus"], {0, 2}, True),
])
def test_meshes_kinds(kind, chis, closed):
    @settings(max_examples=25, deadline=None)
    @given(meshes(kind=kind, max_points=40))
    def check(mesh):
        check_manifold(mesh)
        assert mesh.euler_characteristic() in chis
        assert mesh.is_closed() == closed

    check()


@FAST
@given(meshes(kind="boundary"))
def test_meshes_boundary_kind(mesh):
    check_manifold(mesh)
    assert mesh.n_boundary_loops >= 1
    assert mesh.euler_characteristic() == 2 - mesh.n_boundary_loops


def test_unknown_kind_and_bad_range_raise():
    with pytest.raises(ValueError, match="unknown mesh kind"):
        meshes(kind="klein_bottle")

    # a bad range raises when the strategy is made, not inside hypothesis's engine at the first draw
    for make, low in ((delaunay_disks, 10), (convex_hull_spheres, 10), (perturbed_tori, 20), (multi_boundary_meshes, 40)):
        with pytest.raises(ValueError, match=f"{make.__name__}: max_points=5 is below min_points={low}"):
            make(min_points=low, max_points=5)
        with pytest.raises(ValueError, match="max_points=5 is below"):
            make(low, 5)                                      # positionally too


def test_module_docstring_example():
    failures, tried = doctest.testmod(strategies_module, verbose=False)
    assert tried >= 3
    assert failures == 0
