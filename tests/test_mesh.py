"""Connectivity identities of SurfaceMesh, on named shapes and hypothesis meshes."""

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import halfedge as he
from conftest import require_package
from halfedge import SurfaceMesh, shapes
from halfedge.testing import strategies as hst

SETTINGS = settings(max_examples=40, deadline=None)
ANY_MESH = hst.meshes(kind="any", relabel=True, max_points=60)
ANY_POLY_MESH = hst.meshes(kind="any", relabel=True, polygons=True, max_points=60)


def check_identities(mesh: SurfaceMesh, faces=None):
    """Every identity of the half-edge structure that must hold on any manifold mesh."""
    mesh.validate()
    H, E, V, F = mesh.n_halfedges, mesh.n_edges, mesh.n_vertices, mesh.n_faces
    h = np.arange(H)
    twin = mesh.halfedge_twin
    assert H == 2 * E
    # twin is an involution without fixed points, and swaps tail and tip
    assert (twin[twin] == h).all() and (twin != h).all()
    assert (mesh.halfedge_tail[twin] == mesh.halfedge_tip).all()
    # next and prev are inverse permutations; next cycles have the face sizes
    assert (mesh.halfedge_prev[mesh.halfedge_next] == h).all()
    sizes = [len(list(mesh.face_halfedges(f))) for f in range(F)]
    assert sizes == mesh.face_sizes().tolist()
    # Euler characteristic and degrees
    assert mesh.euler_characteristic() == V - E + F
    assert mesh.vertex_degrees().sum() == 2 * E
    # faces as given
    if faces is not None:
        for f, given_face in enumerate(faces):
            assert list(mesh.face_vertices(f)) == list(given_face)
    fv = mesh.fv_indices()
    for f in range(F):
        assert [int(x) for x in fv[f] if x >= 0] == list(mesh.face_vertices(f))
        assert [int(x) for x in mesh.fh_indices()[f] if x >= 0] == list(mesh.face_halfedges(f))
        assert [int(x) for x in mesh.fe_indices()[f] if x >= 0] == list(mesh.face_edges(f))
        # face_faces is symmetric
        for g in mesh.face_faces(f):
            assert f in list(mesh.face_faces(g))
    # vertex circulators agree with the bulk arrays and with each other
    vv, vf, vh = mesh.vv_indices(), mesh.vf_indices(), mesh.vh_indices()
    boundary_mask = mesh.boundary_vertex_mask()
    for v in range(V):
        out = list(mesh.outgoing_halfedges(v))
        assert len(out) == mesh.degree(v) == mesh.vertex_degrees()[v]
        assert [x for x in vh[v] if x >= 0] == out
        assert list(mesh.incoming_halfedges(v)) == [o ^ 1 for o in out]
        assert all(mesh.tail(o) == v for o in out)
        assert list(mesh.adjacent_vertices(v)) == [mesh.tip(o) for o in out] == [x for x in vv[v] if x >= 0]
        assert list(mesh.adjacent_edges(v)) == [o // 2 for o in out]
        assert list(mesh.adjacent_faces(v)) == [x for x in vf[v] if x >= 0]
        assert list(mesh.adjacent_faces(v)) == [mesh.face(o) for o in out if mesh.face(o) >= 0]
        assert mesh.is_boundary_vertex(v) == boundary_mask[v]
        if boundary_mask[v]:
            # contiguous fan: the outgoing boundary halfedge is last, the first one runs along a boundary edge
            assert mesh.is_boundary_halfedge(out[-1])
            assert mesh.is_boundary_halfedge(out[0] ^ 1)
            assert sum(mesh.is_boundary_halfedge(o) for o in out) == 1
            assert len(list(mesh.adjacent_faces(v))) == len(out) - 1
    # boundary loops cover every boundary halfedge exactly once, each loop closed under next
    loops = mesh.boundary_loops()
    covered = [b for loop in loops for b in loop]
    assert sorted(covered) == np.flatnonzero(mesh.halfedge_face == -1).tolist()
    for loop in loops:
        for a, b in zip(loop, loop[1:] + loop[:1]):
            assert mesh.next(a) == b
    assert mesh.n_boundary_loops == len(loops)
    assert mesh.is_closed() == (len(loops) == 0)
    # edges
    ev, ef = mesh.ev_indices(), mesh.ef_indices()
    for e in range(E):
        assert mesh.edge_vertices(e) == tuple(ev[e])
        assert mesh.halfedge_of_edge(e) == 2 * e
        assert (mesh.face(2 * e), mesh.face(2 * e + 1)) == tuple(ef[e])
        assert mesh.is_boundary_edge(e) == mesh.boundary_edge_mask()[e]


@SETTINGS
@given(ANY_MESH)
def test_identities_on_random_meshes(mesh):
    check_identities(mesh)


@SETTINGS
@given(ANY_POLY_MESH)
def test_identities_on_random_polygon_meshes(mesh):
    check_identities(mesh)


@SETTINGS
@given(hst.meshes(kind="any", max_points=60))
def test_rebuild_from_bulk_faces_gives_same_mesh(mesh):
    again = SurfaceMesh(mesh.positions, mesh.fv_indices(), padding=-1)
    assert (again.halfedge_next == mesh.halfedge_next).all()
    assert (again.halfedge_tail == mesh.halfedge_tail).all()
    assert (again.halfedge_face == mesh.halfedge_face).all()


@SETTINGS
@given(hst.delaunay_disks(max_points=60))
def test_vertex_circulation_is_counter_clockwise_on_flat_disks(mesh):
    """Around every vertex of a flat disk (normal +z), consecutive neighbours turn left."""
    P = mesh.positions
    for v in range(mesh.n_vertices):
        ring = list(mesh.adjacent_vertices(v))
        pairs = zip(ring, ring[1:]) if mesh.is_boundary_vertex(v) else zip(ring, ring[1:] + ring[:1])
        for a, b in pairs:
            d1, d2 = P[a] - P[v], P[b] - P[v]
            assert d1[0] * d2[1] - d1[1] * d2[0] > 0


@pytest.mark.parametrize("make, chi, loops", [
    (shapes.tetrahedron, 2, 0), (shapes.cube, 2, 0), (lambda: shapes.icosphere(2), 2, 0),
    (lambda: shapes.torus(8, 5), 0, 0), (lambda: shapes.grid(4, 3), 1, 1), (lambda: shapes.disk(3), 1, 1),
    (lambda: shapes.cylinder(8, 3), 0, 2), (lambda: shapes.vertex_onering(7), 1, 1),
])
def test_identities_on_shapes(make, chi, loops):
    mesh = make()
    check_identities(mesh)
    assert mesh.euler_characteristic() == chi
    assert mesh.n_boundary_loops == loops


def test_two_triangles_by_hand():
    #  3 --- 2        faces (0 1 2) and (0 2 3), normal +z
    #  |   / |
    #  | /   |
    #  0 --- 1
    mesh = SurfaceMesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]])
    assert (mesh.n_vertices, mesh.n_edges, mesh.n_faces) == (4, 5, 2)
    # edges in order of first appearance: (0,1) (1,2) (2,0) (2,3) (3,0)
    assert mesh.ev_indices().tolist() == [[0, 1], [1, 2], [2, 0], [2, 3], [3, 0]]
    assert mesh.ef_indices().tolist() == [[0, -1], [0, -1], [0, 1], [1, -1], [1, -1]]
    assert list(mesh.face_vertices(1)) == [0, 2, 3]
    assert list(mesh.adjacent_vertices(0)) == [1, 2, 3]
    assert list(mesh.adjacent_faces(0)) == [0, 1]
    assert list(mesh.adjacent_vertices(2)) == [3, 0, 1]
    assert list(mesh.face_faces(0)) == [1]
    assert mesh.boundary_loop_vertices() == [[1, 0, 3, 2]]
    h = mesh.halfedge_of_face(0)
    assert (mesh.tail(h), mesh.tip(h)) == (0, 1)
    assert mesh.next(mesh.next(mesh.next(h))) == h
    assert mesh.prev(h) == mesh.next(mesh.next(h))
    assert mesh.twin(h) == h ^ 1 and mesh.edge(h) == 0
    assert mesh.is_boundary_halfedge(mesh.twin(h))
    assert not mesh.is_closed() and mesh.is_triangle_mesh()


def test_isolated_vertices_are_kept_and_reported():
    mesh = SurfaceMesh([[0, 0, 0], [9, 9, 9], [1, 0, 0], [0, 1, 0]], [[0, 2, 3]])
    assert mesh.n_vertices == 4
    assert mesh.isolated_vertices().tolist() == [1]
    assert list(mesh.adjacent_vertices(1)) == []
    assert mesh.halfedge_of_vertex(1) == -1 and mesh.degree(1) == 0
    assert not mesh.is_boundary_vertex(1)
    assert mesh.n_components == 2
    mesh.validate()


def test_mixed_polygons_and_padding():
    V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [2, 1, 0], [1, 1, 0], [0, 1, 0]], float)
    faces = [[0, 1, 4, 5], [1, 2, 3], [1, 3, 4]]
    mesh = SurfaceMesh(V, faces)
    check_identities(mesh, faces)
    assert mesh.fv_indices().tolist() == [[0, 1, 4, 5], [1, 2, 3, -1], [1, 3, 4, -1]]
    assert not mesh.is_triangle_mesh()
    again = SurfaceMesh(V, mesh.fv_indices(), padding=-1)
    assert again.fv_indices().tolist() == mesh.fv_indices().tolist()
    tri, parent = mesh.triangulated(return_face_index=True)
    assert tri.is_triangle_mesh() and tri.n_faces == 4 and parent.tolist() == [0, 0, 1, 2]
    assert mesh.n_faces == 3  # unchanged


def test_positions_are_read_only_and_copied():
    V = np.eye(3)
    mesh = SurfaceMesh(V, [[0, 1, 2]])
    V[0, 0] = 5.0
    assert mesh.positions[0, 0] == 1.0
    with pytest.raises(ValueError):
        mesh.positions[0, 0] = 2.0
    with pytest.raises(ValueError):
        mesh.halfedge_next[0] = 1
    moved = mesh.with_positions(2 * np.eye(3))
    assert moved.positions[0, 0] == 2.0 and mesh.positions[0, 0] == 1.0
    assert (moved.halfedge_next == mesh.halfedge_next).all()


def test_user_faces_are_not_changed():
    F = np.array([[0, 1, 2], [0, 2, 3]])
    copy = F.copy()
    SurfaceMesh(np.random.default_rng(0).random((4, 3)), F)
    assert (F == copy).all()


def test_attributes_checked_and_copied():
    mesh = shapes.tetrahedron()
    temperature = np.arange(4.0)
    mesh.vertex_data["t"] = temperature
    temperature[0] = 99
    assert mesh.vertex_data["t"][0] == 0.0
    mesh.face_data["n"] = np.zeros((4, 3))
    mesh.edge_data["w"] = np.ones(6)
    mesh.halfedge_data["c"] = np.ones(12)
    assert set(mesh.vertex_data) == {"t"} and len(mesh.face_data) == 1
    with pytest.raises(he.MeshError, match="vertex attribute 'bad' needs one row per vertex"):
        mesh.vertex_data["bad"] = np.zeros(5)
    with pytest.raises(he.MeshError, match="edge"):
        mesh.edge_data["bad"] = 3.0
    del mesh.vertex_data["t"]
    assert "t" not in mesh.vertex_data


@pytest.mark.parametrize("call, arg", [
    ("outgoing_halfedges", 4), ("adjacent_vertices", -1), ("adjacent_faces", 100), ("face_vertices", 4),
    ("next", 12), ("tail", -1), ("halfedge_of_vertex", 4), ("halfedge_of_face", -2), ("edge_vertices", 6),
])
def test_navigation_rejects_out_of_range_indices(call, arg):
    mesh = shapes.tetrahedron()
    with pytest.raises(he.IndexOutOfRangeError, match="out of range"):
        result = getattr(mesh, call)(arg)
        list(result) if hasattr(result, "__next__") else result


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**31 - 1))
def test_openmesh_numbering_reproduced_on_relabelled_spheres(seed):
    """Halfedge ids, next, tail and face arrays equal OpenMesh's element for element."""
    om = require_package("openmesh", "openmesh", "openmesh is needed for the numbering cross-check")
    rng = np.random.default_rng(seed)
    mesh = shapes.icosphere(1)
    perm = rng.permutation(mesh.n_faces)
    faces = np.roll(mesh.fv_indices()[perm], rng.integers(3), axis=1)
    ours = SurfaceMesh(mesh.positions, faces)
    theirs = om.TriMesh(mesh.positions, faces)
    _assert_same_numbering(ours, theirs)


def _assert_same_numbering(ours, theirs):
    n = theirs.n_halfedges()
    assert ours.n_halfedges == n
    hh = [theirs.halfedge_handle(i) for i in range(n)]
    assert ours.halfedge_next.tolist() == [theirs.next_halfedge_handle(h).idx() for h in hh]
    assert ours.halfedge_tail.tolist() == [theirs.from_vertex_handle(h).idx() for h in hh]
    assert ours.halfedge_face.tolist() == [theirs.face_handle(h).idx() for h in hh]
    assert ours.ev_indices().tolist() == theirs.ev_indices().tolist()


def test_a_mesh_is_freed_without_the_cyclic_garbage_collector():
    """No reference cycle keeps a (possibly huge) mesh and its caches alive after its last use."""
    import gc
    import weakref
    from halfedge import operators
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        mesh = shapes.icosphere(2)
        mesh.vertex_data["t"] = np.zeros(mesh.n_vertices)
        operators.cotan_laplacian(mesh)
        list(mesh.adjacent_vertices(0))
        ref = weakref.ref(mesh)
        del mesh
        assert ref() is None
    finally:
        if was_enabled:
            gc.enable()


# ------------------------------------------------------------------ the fast and reference build paths
def _both_paths(V, F):
    """The fast build and the reference build give the same arrays (the fast one derives prev and face)."""
    from halfedge import _build
    faces_fast = _build.as_face_list(F, len(V))
    faces_ref = _build.as_face_list_reference(F, len(V))
    for name in ("corners", "start", "size", "uniform"):
        assert np.array_equal(getattr(faces_fast, name), getattr(faces_ref, name))
    fast = _build.build_connectivity(faces_fast, len(V))
    ref = _build.build_connectivity_reference(faces_ref, len(V))
    assert ref.prev is not None and ref.face is not None
    H = fast.next.size
    closed_triangles = faces_fast.uniform == 3 and H == faces_fast.corners.size
    derived = {
        "prev": fast.prev if fast.prev is not None else _build.prev_halfedges(fast.next, closed_triangles),
        "face": fast.face if fast.face is not None else _build.halfedge_faces(fast.corner_halfedge, faces_fast, H),
    }
    for name in ("next", "vertex_halfedge", "face_halfedge", "corner_halfedge", "tail", "prev", "face"):
        a, b = derived.get(name, getattr(fast, name)), getattr(ref, name)
        assert a.dtype == b.dtype == np.int64 and np.array_equal(a, b), name
        assert not a.flags.writeable and not b.flags.writeable, name
    assert np.array_equal(_build.as_vertices(V), _build.as_vertices_reference(V))
    # and the derived arrays are what they say, independently of either path
    prev, face, tail = derived["prev"], derived["face"], fast.tail
    assert np.array_equal(prev[fast.next], np.arange(H))
    assert np.array_equal(face[fast.corner_halfedge], np.repeat(np.arange(F.shape[0]), F.shape[1]))
    assert (face >= 0).sum() == F.size
    assert np.array_equal(tail[fast.corner_halfedge], F.reshape(-1))
    assert np.array_equal(tail[fast.next], tail[np.arange(H) ^ 1])   # tail(next(h)) = tip(h)


@pytest.mark.parametrize("make", [lambda: shapes.icosphere(3), lambda: shapes.grid(7, 4), lambda: shapes.cylinder(),
                                  lambda: shapes.torus(), lambda: shapes.cube(), lambda: shapes.disk(4)])
def test_fast_build_equals_reference_on_shapes(make):
    mesh = make()
    _both_paths(np.asarray(mesh.positions), np.asarray(mesh.fv_indices()))


@settings(max_examples=40, deadline=None)
@given(hst.meshes(kind="any", max_points=50, relabel=True))
def test_fast_build_equals_reference_on_random_meshes(mesh):
    F = np.asarray(mesh.fv_indices())
    if (F < 0).any():
        return                      # mixed polygons take the reference path anyway
    _both_paths(np.asarray(mesh.positions), F)


def test_bad_input_beyond_int32_products_gets_the_exact_error():
    """More than 46341 vertices: keys min * V + max overflow int32, so the fallback must widen the corners."""
    grid = shapes.grid(300, 200)        # 60,501 vertices, faces numbered row by row
    V, F = np.asarray(grid.positions), np.asarray(grid.fv_indices())
    assert len(V) ** 2 > 2**31
    f = F.shape[0] - 7                 # a face at the far end, so its vertex ids are large
    with pytest.raises(he.NonManifoldEdgeError, match=r"edge \((\d+), (\d+)\) is shared by 3 faces") as error:
        SurfaceMesh(V, np.vstack([F, F[f:f + 1]]))     # face f twice: its interior edges have 3 faces
    named = re.match(r"edge \((\d+), (\d+)\) is shared by 3 faces: (\d+), (\d+), (\d+)", str(error.value))
    a, b, *faces = map(int, named.groups())
    assert {a, b} <= set(F[f].tolist()) and f in faces and F.shape[0] in faces
    flipped = F.copy()
    flipped[f] = flipped[f, ::-1]
    with pytest.raises(he.InconsistentOrientationError, match=r"faces (\d+) and (\d+) both use the directed edge"
                       r" \((\d+) -> (\d+)\)") as error:
        SurfaceMesh(V, flipped)
    g, h, a, b = map(int, re.search(r"faces (\d+) and (\d+) .* \((\d+) -> (\d+)\)", str(error.value)).groups())
    assert f in (g, h) and {a, b} <= set(F[f].tolist())
    # a second grid sharing only the last vertex of the first: a bowtie there
    shifted = F + len(V) - 1
    both = np.vstack([F, np.where(shifted == len(V) - 1, len(V) - 1, shifted)])
    V2 = np.vstack([V, V[1:] + 10.0])
    with pytest.raises(he.NonManifoldVertexError, match=r"vertex %d is a bowtie" % (len(V) - 1)):
        SurfaceMesh(V2, both)


def test_reference_path_widens_int32_corners():
    """The fast face list keeps int32 corners; the reference keys min * V + max must not wrap around.

    With V = 70000, (61356 * 70000 + 67296) wraps in int32 to the key of (0, 20000): the two
    edges (0 -> 20000) and (67296 -> 61356) would be paired as one interior edge.
    """
    from halfedge import _build
    faces = np.array([[0, 20000, 1], [67296, 61356, 2]])
    face_list = _build.as_face_list(faces, 70000)
    assert face_list.corners.dtype == np.int32
    conn = _build.build_connectivity_reference(face_list, 70000)
    assert conn.next.size == 12                       # two separate triangles: 6 edges, none shared
    assert (conn.face == -1).sum() == 6
    fast = _build.build_connectivity(face_list, 70000)
    assert np.array_equal(fast.next, conn.next) and np.array_equal(fast.tail, conn.tail)


@pytest.mark.parametrize("make", [lambda: shapes.icosphere(2), lambda: shapes.grid(6, 5), lambda: shapes.cube()])
def test_prev_and_face_derived_on_first_use(make):
    """The build leaves prev and face to first use; they are then the inverse of next and the faces of the corners."""
    mesh = make()
    fresh = SurfaceMesh(mesh.positions, mesh.fv_indices(), padding=-1)
    prev, face = fresh.halfedge_prev, fresh.halfedge_face
    H = fresh.n_halfedges
    assert np.array_equal(prev[fresh.halfedge_next], np.arange(H))
    fh = fresh.fh_indices()
    rows = np.repeat(np.arange(fresh.n_faces), fh.shape[1]).reshape(fh.shape)
    assert np.array_equal(face[fh[fh >= 0]], rows[fh >= 0])
    assert (face >= 0).sum() == (fh >= 0).sum()
    assert not prev.flags.writeable and not face.flags.writeable
    # a copy made before first use derives the same arrays
    copy = fresh.with_positions(fresh.positions)
    assert np.array_equal(copy.halfedge_prev, prev) and np.array_equal(copy.halfedge_face, face)
    assert fresh.is_closed() == (mesh.n_boundary_loops == 0) == (not fresh.boundary_vertex_mask().any())


def test_editing_a_mesh_before_prev_and_face_are_used():
    """An edit on a fresh mesh (prev and face not derived yet) gives what it gives after they are used."""
    def edited(touch):
        mesh = shapes.icosphere(2)
        mesh = SurfaceMesh(mesh.positions, mesh.fv_indices())
        if touch:
            mesh.halfedge_prev, mesh.halfedge_face, list(mesh.adjacent_vertices(0))
        mesh.flip_edge(5)
        mesh.split_edge(17, 0.25)
        list(mesh.adjacent_faces(3))
        mesh.collapse_edge(40)
        mesh.garbage_collection()
        mesh.validate()
        return mesh
    a, b = edited(False), edited(True)
    for name in ("halfedge_next", "halfedge_prev", "halfedge_tail", "halfedge_face", "vertex_halfedge",
                 "face_halfedge"):
        assert np.array_equal(getattr(a, name), getattr(b, name)), name
    assert [list(a.adjacent_vertices(v)) for v in range(a.n_vertices)] == \
        [list(b.adjacent_vertices(v)) for v in range(b.n_vertices)]


def test_docstring_examples():
    import doctest
    import halfedge.mesh
    for module in (halfedge.mesh, he):
        failures, tried = doctest.testmod(module, verbose=False)
        assert tried > 0 and failures == 0, module.__name__


def test_attribute_store_outlives_its_mesh():
    """``read_mesh(p).vertex_data["u"]`` frees the mesh before the lookup: the store keeps its rows."""
    import gc
    mesh = shapes.tetrahedron()
    mesh.vertex_data["u"] = np.arange(4.0)
    mesh.face_data["f"] = np.arange(4)
    a, b = mesh.edge_vertices(0)
    mesh.split_edge(0)                            # the sizes change after the stores were made
    vertex_data, face_data = mesh.vertex_data, mesh.face_data
    del mesh
    gc.collect()
    assert vertex_data["u"].tolist() == [0.0, 1.0, 2.0, 3.0, (a + b) / 2]
    assert face_data["f"].shape == (6,)
    with pytest.raises(he.MeshError, match="5 rows"):
        vertex_data["v"] = np.zeros(4)


@pytest.mark.parametrize("seed", range(12))
def test_connected_components_equal_scipys_on_shuffled_pieces(seed):
    """Labels against scipy's undirected components of the vertex graph, renumbered by first vertex."""
    import scipy.sparse as sp
    from scipy.sparse.csgraph import connected_components
    rng = np.random.default_rng(seed)
    pieces = [shapes.icosphere(1), shapes.torus(8, 5), shapes.disk(2), shapes.grid(3, 4), shapes.cylinder(6, 2)]
    chosen = [pieces[i] for i in rng.choice(len(pieces), size=int(rng.integers(1, 5)))]
    V, F, offset = [], [], 0
    for piece in chosen:
        V.append(np.asarray(piece.positions) + offset)
        F.append(np.asarray(piece.fv_indices()) + sum(len(v) for v in V[:-1]))
        offset += 3.0
    V.append(rng.random((int(rng.integers(0, 3)), 3)) - 10.0)          # isolated vertices
    V = np.vstack(V)
    perm = rng.permutation(len(V))                                     # shuffled ids
    inverse = np.argsort(perm)
    mesh = SurfaceMesh(V[perm], inverse[np.vstack(F)])
    labels = np.asarray(mesh.connected_components())
    fv = np.asarray(mesh.fv_indices())
    rows = np.concatenate([fv[:, 0], fv[:, 1], fv[:, 2]])
    cols = np.concatenate([fv[:, 1], fv[:, 2], fv[:, 0]])
    graph = sp.csr_matrix((np.ones(rows.size), (rows, cols)), shape=(mesh.n_vertices,) * 2)
    count, expected = connected_components(graph, directed=False)
    _, first = np.unique(expected, return_index=True)
    order = np.empty(count, dtype=np.int64)
    order[expected[np.sort(first)]] = np.arange(count)
    assert mesh.n_components == count == len(chosen) + (len(V) - sum(p.n_vertices for p in chosen))
    np.testing.assert_array_equal(labels, order[expected])


def test_genus_of_closed_open_and_several_components():
    two_tori = shapes.torus(12, 8)
    V = np.vstack([two_tori.positions, two_tori.positions + 5.0, [[9.0, 9.0, 9.0]]])
    F = np.vstack([two_tori.fv_indices(), two_tori.fv_indices() + two_tori.n_vertices])
    mesh = SurfaceMesh(V, F)                        # two tori and an isolated vertex
    assert (mesh.genus(), mesh.n_components, mesh.euler_characteristic()) == (2, 3, 1)
    assert shapes.icosphere(2).genus() == 0 and shapes.disk(3).genus() == 0 and shapes.cylinder(8, 3).genus() == 0
