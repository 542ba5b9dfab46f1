"""Bad input gets a specific MeshError naming the element; nothing crashes or hangs."""

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

import halfedge as he
from halfedge import SurfaceMesh, shapes
from halfedge.testing import meshes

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


# ------------------------------------------------------------ seeded defects
def _seed_defect(mesh, defect: str, data):
    """(V, F) of ``mesh`` with exactly one defect of the kind ``defect`` injected by hypothesis."""
    V = np.array(mesh.positions)
    F = [list(row) for row in mesh.fv_indices().tolist()]
    n_v, n_f = len(V), len(F)
    f = data.draw(st.integers(0, n_f - 1), label="face")
    if defect == "index out of range":
        F[f][data.draw(st.integers(0, 2), label="corner")] = data.draw(
            st.one_of(st.integers(n_v, n_v + 5), st.integers(-5, -1)), label="index")
    elif defect == "repeated vertex":
        a, b, _ = F[f]
        F[f] = [a, b, a] if data.draw(st.booleans(), label="which") else [a, b, b]
    elif defect == "too few vertices":
        F[f] = F[f][:data.draw(st.integers(0, 2), label="size")]
    elif defect == "non-finite coordinate":
        V[data.draw(st.integers(0, n_v - 1), label="vertex"), data.draw(st.integers(0, 2), label="axis")] = \
            data.draw(st.sampled_from([np.nan, np.inf, -np.inf]), label="value")
    elif defect == "third face on an edge":
        interior = [e for e in range(mesh.n_edges) if not mesh.is_boundary_edge(e)]
        assume(interior)                           # an edge with two faces gets a third
        a, b = mesh.edge_vertices(interior[f % len(interior)])
        V = np.vstack([V, V[a] + V[b] + 1.0])
        F.append([b, a, n_v] if data.draw(st.booleans(), label="direction") else [a, b, n_v])
    elif defect == "flipped face":
        # a face with a neighbour across an edge: reversing it repeats a directed edge there
        inner = [g for g in range(n_f) if any(True for _ in mesh.face_faces(g))]
        assume(inner)                              # a single triangle can be flipped freely
        g = inner[f % len(inner)]
        F[g] = F[g][::-1]
    elif defect == "bowtie vertex":
        # a second copy of the mesh glued to the first at one vertex: two fans there
        v = data.draw(st.integers(0, n_v - 1), label="glued vertex")
        if mesh.halfedge_of_vertex(v) < 0:
            v = int(mesh.fv_indices()[0, 0])
        shift = np.arange(n_v) + n_v
        shift[v] = v
        V = np.vstack([V, V + 10.0])
        F = F + [[int(shift[i]) for i in row] for row in F]
    else:  # pragma: no cover
        raise AssertionError(defect)
    return V, F


EXPECTED_ERROR = {
    "index out of range": he.IndexOutOfRangeError,
    "repeated vertex": he.DegenerateFaceError,
    "too few vertices": he.DegenerateFaceError,
    "non-finite coordinate": he.NonFiniteCoordinatesError,
    "third face on an edge": he.NonManifoldEdgeError,
    "flipped face": he.InconsistentOrientationError,
    "bowtie vertex": he.NonManifoldVertexError,
}


@settings(max_examples=200, deadline=None)
@given(meshes(kind="any", max_points=25, relabel=True), st.sampled_from(sorted(EXPECTED_ERROR)), st.data())
def test_each_seeded_defect_raises_its_own_error(mesh, defect, data):
    """One defect of each kind, seeded into a valid random mesh, raises exactly its MeshError subclass."""
    V, F = _seed_defect(mesh, defect, data)
    with pytest.raises(he.MeshError) as info:
        SurfaceMesh(V, F)
    assert type(info.value) is EXPECTED_ERROR[defect], f"{defect}: {type(info.value).__name__}: {info.value}"
