"""Bad input gets a specific MeshError naming the element; nothing crashes or hangs."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import halfedge as he
from halfedge import SurfaceMesh, shapes

SQUARE = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0], [0.5, -1, 0]], float)


def test_every_error_is_a_mesh_error_and_a_value_error():
    for name in he.errors.__all__:
        cls = getattr(he, name)
        assert issubclass(cls, he.MeshError) and issubclass(cls, ValueError)


def test_non_manifold_edge_names_edge_and_faces():
    faces = [[0, 1, 2], [1, 0, 3], [0, 1, 6]]
    with pytest.raises(he.NonManifoldEdgeError, match=r"edge \(0, 1\) is shared by 3 faces: 0, 1, 2"):
        SurfaceMesh(SQUARE, faces)


def test_inconsistent_orientation_names_both_faces():
    with pytest.raises(he.InconsistentOrientationError, match=r"faces 0 and 1 both use the directed edge \(2 -> 0\)"):
        SurfaceMesh(SQUARE, [[0, 1, 2], [3, 2, 0]])


def test_boundary_bowtie_names_vertex():
    # two triangles touching at vertex 1 only
    with pytest.raises(he.NonManifoldVertexError, match=r"vertex 1 .*2 separate fans"):
        SurfaceMesh(SQUARE, [[0, 1, 3], [1, 4, 5]])


def test_closed_bowtie_names_vertex_and_fans():
    # two tetrahedra glued at one vertex: no boundary anywhere, two closed fans at vertex 0
    t = shapes.tetrahedron()
    V = np.vstack([t.positions, t.positions[1:] + [3.0, 0, 0]])
    F1 = t.fv_indices()
    F2 = np.where(F1 == 0, 0, F1 + 3)
    with pytest.raises(he.NonManifoldVertexError, match=r"vertex 0 is non-manifold: its faces form 2 separate fans"):
        SurfaceMesh(V, np.vstack([F1, F2]))


@pytest.mark.parametrize("faces, pattern", [
    ([[0, 1, 1]], r"face 0 repeats a vertex: \[0, 1, 1\]"),
    ([[0, 1, 2], [2, 3]], r"face 1 has 2 vertices \[2, 3\]; a face needs at least 3"),
    ([[0, 1, 2, 3], [3, 2, 5, 3]], r"face 1 repeats a vertex"),
])
def test_degenerate_faces(faces, pattern):
    with pytest.raises(he.DegenerateFaceError, match=pattern):
        SurfaceMesh(SQUARE, faces)


@pytest.mark.parametrize("faces, pattern", [
    ([[0, 1, 2], [0, 2, 7]], r"face 1 uses vertex index 7, out of range for 7 vertices"),
    (np.array([[0, 1, -1]]), r"face 0 uses vertex index -1"),
])
def test_indices_out_of_range(faces, pattern):
    with pytest.raises(he.IndexOutOfRangeError, match=pattern):
        SurfaceMesh(SQUARE, faces)


def test_non_finite_coordinates_name_the_vertex():
    V = SQUARE.copy()
    V[2, 1] = np.nan
    with pytest.raises(he.NonFiniteCoordinatesError, match=r"vertex 2 has non-finite coordinates"):
        SurfaceMesh(V, [[0, 1, 2]])
    V[2, 1] = np.inf
    with pytest.raises(he.NonFiniteCoordinatesError, match="vertex 2"):
        SurfaceMesh(V, [[0, 1, 2]])


@pytest.mark.parametrize("vertices, faces, pattern", [
    (np.zeros((3, 2)), [[0, 1, 2]], r"shape \(V, 3\), got \(3, 2\)"),
    (np.zeros(9), [[0, 1, 2]], r"shape \(V, 3\)"),
    ([["a", "b", "c"]] * 3, [[0, 1, 2]], "numbers"),
    (np.eye(3), np.array([[0.0, 1.0, 2.0]]), "integer vertex indices, got dtype float64"),
    (np.eye(3), np.array([0, 1, 2]), r"\(F, k\) array"),
    (np.eye(3), [[0, 1.5, 2]], "integer"),
    (np.eye(3), [[0, 1, [2]]], "faces"),
    (np.eye(3), 5, "faces must be"),
    (np.eye(3), np.array([[True, False, True]]), "dtype bool"),
])
def test_wrong_shapes_and_dtypes(vertices, faces, pattern):
    with pytest.raises(he.MeshError, match=pattern):
        SurfaceMesh(vertices, faces)


def test_padding_only_at_row_ends():
    with pytest.raises(he.MeshError, match="padding value -1 may only appear at the end"):
        SurfaceMesh(SQUARE, np.array([[0, -1, 1, 2]]), padding=-1)


def test_validate_names_the_failing_halfedge():
    mesh = shapes.icosphere(1)
    broken = mesh.with_positions(mesh.positions)
    nxt = broken._next.copy()
    nxt[[5, 7]] = nxt[[7, 5]]  # corrupt two next pointers
    broken._next = nxt
    with pytest.raises(he.InvalidMeshError, match=r"halfedge \d+"):
        broken.validate()
    broken = mesh.with_positions(mesh.positions)
    vh = broken._vertex_halfedge.copy()
    vh[3] = vh[4]
    broken._vertex_halfedge = vh
    with pytest.raises(he.InvalidMeshError, match=r"vertex 3: its halfedge \d+ does not leave it"):
        broken.validate()


@settings(max_examples=300, deadline=2000)
@given(
    st.integers(1, 8),
    st.lists(st.lists(st.integers(-2, 9), min_size=0, max_size=5), min_size=0, max_size=8),
)
def test_random_garbage_faces_give_mesh_error_or_a_valid_mesh(n_vertices, faces):
    V = np.random.default_rng(0).random((n_vertices, 3))
    try:
        mesh = SurfaceMesh(V, faces)
    except he.MeshError:
        return
    mesh.validate()
    for v in range(mesh.n_vertices):
        list(mesh.adjacent_vertices(v))
