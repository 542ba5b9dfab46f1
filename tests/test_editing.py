"""Topology editing: flips, splits, collapses, garbage collection.

Random operation sequences on random meshes are replayed in OpenMesh, an
independent implementation of the same operations: after every step the
live faces (ids and vertex order), the ``next``/``tail``/``face`` arrays of
live halfedges and the ``is_flip_ok``/``is_collapse_ok`` answers must agree.
"""

import os
from collections import Counter

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import halfedge as he
from halfedge import MeshError, NonManifoldEdgeError, NotATriangleMeshError, SurfaceMesh, shapes
from halfedge.testing import meshes

from conftest import require_package


@pytest.fixture(scope="module")
def om():
    """openmesh, for the cross-checks (the tests that do not compare with OpenMesh run without it)."""
    return require_package("openmesh", "openmesh", "openmesh is the reference these edits are compared with")

# HALFEDGE_EDIT_EXAMPLES=1000 for a longer search
SETTINGS = settings(max_examples=int(os.environ.get("HALFEDGE_EDIT_EXAMPLES", 30)), deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


# ------------------------------------------------------------------ helpers
def live_faces(mesh):
    """{face id: vertex list} of the live faces, from the circulators."""
    return {f: list(mesh.face_vertices(f)) for f in range(mesh.n_faces) if not mesh.is_deleted_face(f)}


def om_live_faces(theirs):
    return {f.idx(): [v.idx() for v in theirs.fv(f)] for f in theirs.faces() if not theirs.is_deleted(f)}


def face_set(faces):
    """Faces as a set of tuples rotated to start at their smallest vertex (orientation kept)."""
    out = set()
    for face in faces:
        face = list(face)
        i = face.index(min(face))
        out.add(tuple(face[i:] + face[:i]))
    return out


def assert_matches_openmesh(ours, theirs):
    assert (ours.n_vertices, ours.n_edges, ours.n_faces) == (theirs.n_vertices(), theirs.n_edges(), theirs.n_faces())
    assert live_faces(ours) == om_live_faces(theirs)
    assert ours.deleted_vertices().tolist() == [theirs.is_deleted(v) for v in theirs.vertices()]
    assert ours.deleted_edges().tolist() == [theirs.is_deleted(e) for e in theirs.edges()]
    live = np.flatnonzero(~np.repeat(ours.deleted_edges(), 2))
    hh = [theirs.halfedge_handle(int(h)) for h in live]
    assert ours.halfedge_next[live].tolist() == [theirs.next_halfedge_handle(h).idx() for h in hh]
    assert ours.halfedge_tail[live].tolist() == [theirs.from_vertex_handle(h).idx() for h in hh]
    assert ours.halfedge_face[live].tolist() == [theirs.face_handle(h).idx() for h in hh]


def assert_circulators_consistent(mesh):
    """Vertex fans agree with the face list, for live elements (works with pending deletions)."""
    faces = live_faces(mesh)
    parallel = {}                                   # v: the other end of every live edge at v
    for e in range(mesh.n_edges):
        if not mesh.is_deleted_edge(e):
            a, b = mesh.edge_vertices(e)
            parallel.setdefault(a, []).append(b)
            parallel.setdefault(b, []).append(a)
    around = {}
    for f, vs in faces.items():
        for v in vs:
            around.setdefault(v, set()).add(f)
    for v in range(mesh.n_vertices):
        if mesh.is_deleted_vertex(v):
            continue
        assert set(mesh.adjacent_faces(v)) == around.get(v, set())
        ring = list(mesh.adjacent_vertices(v))
        assert len(ring) == mesh.degree(v)
        # a neighbour repeats only across parallel edges (collapsing an edge of a tetrahedron, which
        # OpenMesh allows too, leaves two faces on the same three vertices; splitting one of their
        # edges then joins the new vertex to the opposite one twice)
        assert Counter(ring) == Counter(w for w in parallel.get(v, ()))
        for h in mesh.outgoing_halfedges(v):
            assert mesh.tail(h) == v and not mesh.is_deleted_edge(mesh.edge(h))


def assert_bulk_equals_circulators(mesh):
    fv = mesh.fv_indices()
    for f in range(mesh.n_faces):
        assert fv[f].tolist() == list(mesh.face_vertices(f))
    vv, vf = mesh.vv_indices(), mesh.vf_indices()
    for v in range(mesh.n_vertices):
        ring = list(mesh.adjacent_vertices(v))
        assert vv[v, :len(ring)].tolist() == ring and (vv[v, len(ring):] == -1).all()
        fan = list(mesh.adjacent_faces(v))
        assert vf[v, :len(fan)].tolist() == fan
    assert mesh.ev_indices().tolist() == [list(mesh.edge_vertices(e)) for e in range(mesh.n_edges)]
    assert mesh.vertex_degrees().tolist() == [mesh.degree(v) for v in range(mesh.n_vertices)]


def live_counts(mesh):
    return (mesh.n_vertices - int(mesh.deleted_vertices().sum()), mesh.n_edges - int(mesh.deleted_edges().sum()),
            mesh.n_faces - int(mesh.deleted_faces().sum()))


OPERATIONS = st.lists(st.tuples(st.sampled_from(["flip", "split_edge", "split_face", "collapse"]),
                                st.floats(0, 1, exclude_max=True), st.floats(0, 1)), max_size=25)


def apply(ours, theirs, op, where, t):
    """Apply one operation to both meshes; return the expected change of the live counts, or None if refused."""
    if op == "split_face":
        f = int(where * ours.n_faces)
        if ours.is_deleted_face(f):
            return None
        v = ours.split_face(f, (t, 1 - t, 0.5))
        theirs.split(theirs.face_handle(f), theirs.add_vertex(ours.positions[v]))
        return (1, 3, 2)
    e = int(where * ours.n_edges)
    if ours.is_deleted_edge(e):
        assert not ours.is_flip_ok(e) and not ours.is_collapse_ok(e)
        return None
    boundary = ours.is_boundary_edge(e)
    if op == "flip":
        ok = ours.is_flip_ok(e)
        assert ok == theirs.is_flip_ok(theirs.edge_handle(e))
        if not ok:
            with pytest.raises(MeshError, match=f"cannot flip edge {e}"):
                ours.flip_edge(e)
            return None
        ours.flip_edge(e)
        theirs.flip(theirs.edge_handle(e))
        return (0, 0, 0)
    if op == "split_edge":
        v = ours.split_edge(e, t)
        theirs.split(theirs.edge_handle(e), theirs.add_vertex(ours.positions[v]))
        return (1, 2, 1) if boundary else (1, 3, 2)
    ok = ours.is_collapse_ok(e)
    if ok != theirs.is_collapse_ok(theirs.halfedge_handle(2 * e)):
        # our one extra condition: OpenMesh would collapse an edge with a parallel twin into a loop
        a, b = ours.edge_vertices(e)
        assert not ok and list(ours.adjacent_vertices(a)).count(b) > 1
        with pytest.raises(MeshError, match="the collapse would turn the others into loops"):
            ours.collapse_edge(e, t)
        return None
    if not ok:
        with pytest.raises(MeshError, match=f"cannot collapse edge {e}"):
            ours.collapse_edge(e, t)
        return None
    ours.collapse_edge(e, t)
    theirs.collapse(theirs.halfedge_handle(2 * e))
    return (-1, -2, -1) if boundary else (-1, -3, -2)


def test_collapsed_tetrahedron_then_split_has_parallel_edges_like_openmesh(om):
    """Found by hypothesis in a fresh environment: after collapsing an edge of a tetrahedron (OpenMesh
    allows it: two faces remain on three vertices), splitting an edge joins the new vertex to the
    opposite one by two edges, so it appears twice in that vertex's ring, in OpenMesh as here."""
    for e in range(6):
        ours = he.shapes.tetrahedron()
        theirs = om.TriMesh(ours.positions, ours.fv_indices())
        assert ours.is_collapse_ok(0) == theirs.is_collapse_ok(theirs.halfedge_handle(0)) == True  # noqa: E712
        ours.collapse_edge(0, 0.0)
        theirs.collapse(theirs.halfedge_handle(0))
        if ours.is_deleted_edge(e):
            continue
        v = ours.split_edge(e, 0.0)
        theirs.split(theirs.edge_handle(e), theirs.add_vertex(ours.positions[v]))
        ours.validate()
        assert_matches_openmesh(ours, theirs)
        assert_circulators_consistent(ours)
        for x in range(ours.n_vertices):
            if not ours.is_deleted_vertex(x):
                mine = list(ours.adjacent_vertices(x))
                assert Counter(mine) == Counter(w.idx() for w in theirs.vv(theirs.vertex_handle(x)))


def test_collapse_of_a_parallel_edge_is_refused_where_openmesh_makes_a_loop(om):
    """Found by hypothesis: collapse an edge of a tetrahedron, split edge 1 (the new vertex is joined
    to the opposite one twice), collapse one of those two edges: OpenMesh leaves the other as a loop."""
    ours = he.shapes.tetrahedron()
    theirs = om.TriMesh(ours.positions, ours.fv_indices())
    ours.collapse_edge(0, 0.5)
    theirs.collapse(theirs.halfedge_handle(0))
    v = ours.split_edge(1, 0.5)
    theirs.split(theirs.edge_handle(1), theirs.add_vertex(ours.positions[v]))
    assert theirs.is_collapse_ok(theirs.halfedge_handle(14))
    theirs.collapse(theirs.halfedge_handle(14))
    loops = [h.idx() for h in theirs.halfedges() if not theirs.is_deleted(theirs.edge_handle(h))
             and theirs.from_vertex_handle(h).idx() == theirs.to_vertex_handle(h).idx()]
    assert loops                                         # OpenMesh's result has a loop edge
    assert not ours.is_collapse_ok(7)
    with pytest.raises(MeshError, match="cannot collapse edge 7 .* joined by 2 edges"):
        ours.collapse_edge(7)
    ours.validate()


# ------------------------------------------------------------------ property tests
@SETTINGS
@given(meshes(kind="any", max_points=30, relabel=True), OPERATIONS)
def test_random_edits_match_openmesh_and_keep_invariants(om, mesh, operations):
    theirs = om.TriMesh(mesh.positions, mesh.fv_indices())
    chi = mesh.euler_characteristic()
    loops = mesh.n_boundary_loops
    mesh.vertex_data["position"] = mesh.positions
    mesh.vertex_data["label"] = np.arange(mesh.n_vertices)
    mesh.face_data["label"] = np.arange(mesh.n_faces)
    for op, where, t in operations:
        before = live_counts(mesh)
        face_labels = mesh.face_data["label"].copy()
        change = apply(mesh, theirs, op, where, t)
        mesh.validate()
        after = live_counts(mesh)
        assert tuple(np.subtract(after, before)) == (change or (0, 0, 0))
        assert mesh.euler_characteristic() == chi          # no operation changes the topology
        assert mesh.n_boundary_loops == loops
        assert_matches_openmesh(mesh, theirs)
        # attributes: one row per id; interpolated like positions; face labels passed to the pieces
        live_v = ~mesh.deleted_vertices()
        assert len(mesh.vertex_data["position"]) == mesh.n_vertices
        np.testing.assert_allclose(mesh.vertex_data["position"][live_v], mesh.positions[live_v], rtol=0, atol=1e-12)
        assert mesh.face_data["label"].shape == (mesh.n_faces,)
        if op == "split_face" and change:
            f = int(where * (mesh.n_faces - 2))
            assert (mesh.face_data["label"][-2:] == face_labels[f]).all()
    assert_circulators_consistent(mesh)
    faces_before = live_faces(mesh)
    labels_before = mesh.vertex_data["label"].copy()
    maps = mesh.garbage_collection()
    mesh.validate()
    assert not mesh.has_garbage() and mesh.euler_characteristic() == chi
    assert mesh.n_faces == len(faces_before)
    for f, vs in faces_before.items():
        assert list(mesh.face_vertices(maps.faces[f])) == maps.vertices[vs].tolist()
    assert (mesh.vertex_data["label"] == labels_before[maps.vertices >= 0]).all()
    np.testing.assert_allclose(mesh.vertex_data["position"], mesh.positions, rtol=0, atol=1e-12)
    assert_circulators_consistent(mesh)
    assert_bulk_equals_circulators(mesh)
    ev = np.sort(mesh.ev_indices(), axis=1)
    if len(np.unique(ev, axis=0)) < len(ev):
        # parallel edges (a collapsed tetrahedron, then a split): a face list cannot say which of two
        # edges joining the same vertices a face uses, so it builds no mesh, and says so
        with pytest.raises(NonManifoldEdgeError):
            SurfaceMesh(mesh.positions, mesh.fv_indices())
        return
    # the edited mesh is the mesh its face list builds (up to halfedge numbering)
    rebuilt = SurfaceMesh(mesh.positions, mesh.fv_indices())
    assert face_set(rebuilt.fv_indices()) == face_set(mesh.fv_indices())
    assert rebuilt.boundary_vertex_mask().tolist() == mesh.boundary_vertex_mask().tolist()
    # edits go on working on the collected mesh (OpenMesh's own compaction numbers differently, so
    # compare with a fresh OpenMesh copy of it, whose numbering equals the rebuilt mesh's)
    ours, theirs = rebuilt, om.TriMesh(rebuilt.positions, rebuilt.fv_indices())
    for op, where, t in operations[:8]:
        apply(ours, theirs, op, where, t)
        ours.validate()
        assert_matches_openmesh(ours, theirs)
    for op, where, t in operations[:8]:
        e = int(where * mesh.n_edges)
        if op == "flip" and mesh.is_flip_ok(e):
            mesh.flip_edge(e)
        elif op == "collapse" and mesh.is_collapse_ok(e):
            mesh.collapse_edge(e, t)
        elif op == "split_edge" and not mesh.is_deleted_edge(e):
            mesh.split_edge(e, t)
        mesh.validate()


@SETTINGS
@given(meshes(kind="any", max_points=40, relabel=True), st.floats(0, 1, exclude_max=True))
def test_flip_twice_is_identity(mesh, where):
    e = int(where * mesh.n_edges)
    faces = face_set(mesh.fv_indices())
    if not mesh.is_flip_ok(e):
        a, b = mesh.tail(mesh.prev(2 * e)), mesh.tail(mesh.prev(2 * e + 1))   # the opposite corners
        assert mesh.is_boundary_edge(e) or a == b or b in mesh.adjacent_vertices(a)
        return
    mesh.flip_edge(e)
    mesh.validate()
    assert face_set(mesh.fv_indices()) != faces
    assert mesh.is_flip_ok(e)
    mesh.flip_edge(e)
    mesh.validate()
    assert face_set(mesh.fv_indices()) == faces


def position_faces(mesh):
    """Live faces as a set of tuples of vertex positions, each rotated to start at its smallest position."""
    p = mesh.positions
    out = set()
    for vs in live_faces(mesh).values():
        corners = [tuple(p[v].tolist()) for v in vs]
        i = corners.index(min(corners))
        out.add(tuple(corners[i:] + corners[:i]))
    return out


def split_every_edge(mesh, t=0.25):
    """Split each edge of ``mesh`` once, in id order; return ``[(new vertex, v0, v1), ...]``."""
    splits = []
    for e in range(mesh.n_edges):            # new edges get ids >= n_edges: every original edge once
        v0, v1 = mesh.edge_vertices(e)
        splits.append((mesh.split_edge(e, t), v0, v1))
    return splits


@SETTINGS
@given(meshes(kind="any", max_points=40))
def test_split_every_edge_then_collapse_back(mesh):
    """Split every edge, check the faces, then undo every split by a collapse: the face set comes back.

    Each original triangle (a, b, c) must end up as four triangles with the same orientation that
    tile it exactly: their corners are a, b, c and the three new vertices of its edges, their areas
    sum to its area, and each new vertex sits at (1 - t) p0 + t p1 on its edge.
    """
    t = 0.25
    n_v, n_e, n_f = mesh.n_vertices, mesh.n_edges, mesh.n_faces
    faces_before = position_faces(mesh)
    original = {f: list(mesh.face_vertices(f)) for f in range(n_f)}
    area_before = face_vector_areas(mesh)
    mesh.face_data["origin"] = np.arange(n_f)
    splits = split_every_edge(mesh, t)
    mesh.validate()
    assert (mesh.n_vertices, mesh.n_faces) == (n_v + n_e, 4 * n_f)
    assert mesh.n_edges == 2 * n_e + 3 * n_f              # E + 3 E_interior + 2 E_boundary
    new_vertex_of = {}
    for v, v0, v1 in splits:
        np.testing.assert_allclose(mesh.positions[v], (1 - t) * mesh.positions[v0] + t * mesh.positions[v1],
                                   rtol=0, atol=1e-12)
        new_vertex_of[frozenset((v0, v1))] = v
        for end in (v0, v1):                 # the two halves of the old edge are edges now
            assert end in mesh.adjacent_vertices(v)
    area_after = face_vector_areas(mesh)
    origin = mesh.face_data["origin"]
    for f, (a, b, c) in original.items():
        pieces = np.flatnonzero(origin == f)
        assert pieces.size == 4
        allowed = {a, b, c} | {new_vertex_of[frozenset(pair)] for pair in ((a, b), (b, c), (c, a))}
        assert set(mesh.fv_indices()[pieces].ravel()) == allowed
        # same orientation and an exact tiling: the vector areas add up to the original one
        np.testing.assert_allclose(area_after[pieces].sum(axis=0), area_before[f], rtol=1e-9, atol=1e-12)
        assert (area_after[pieces] @ area_before[f] > 0).all()
    # undo, last split first: collapse each new vertex into the old edge's first end, which keeps its place
    for v, v0, _ in reversed(splits):
        e = next(edge for edge in mesh.adjacent_edges(v) if set(mesh.edge_vertices(edge)) == {v, v0})
        assert mesh.is_collapse_ok(e)
        mesh.collapse_edge(e, 1.0 if mesh.edge_vertices(e)[1] == v0 else 0.0)
    mesh.validate()
    mesh.garbage_collection()
    mesh.validate()
    assert (mesh.n_vertices, mesh.n_edges, mesh.n_faces) == (n_v, n_e, n_f)
    assert position_faces(mesh) == faces_before


def face_vector_areas(mesh):
    """(F, 3) half the cross product of each triangle's edges (area times unit normal)."""
    p = mesh.positions[mesh.fv_indices()]
    return 0.5 * np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0])


@pytest.mark.parametrize("make", [shapes.tetrahedron, lambda: shapes.icosphere(1), lambda: shapes.grid(3, 2),
                                  lambda: shapes.disk(2)])
def test_split_every_edge_matches_openmesh(om, make):
    """The same sequence of splits in OpenMesh gives the same faces, ids and halfedges."""
    ours = make()
    theirs = om.TriMesh(ours.positions, ours.fv_indices())
    for e in range(ours.n_edges):
        v = ours.split_edge(e, 0.25)
        theirs.split(theirs.edge_handle(e), theirs.add_vertex(ours.positions[v]))
    ours.validate()
    assert_matches_openmesh(ours, theirs)


# ------------------------------------------------------------------ small named cases
def square():
    """Two triangles (0, 1, 2), (0, 2, 3) on the unit square; the diagonal 0-2 is edge 1."""
    return SurfaceMesh([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 3]])


def test_flip_square_diagonal():
    mesh = square()
    e = next(e for e in range(mesh.n_edges) if set(mesh.edge_vertices(e)) == {0, 2})
    fv_before = mesh.fv_indices()
    mesh.flip_edge(e)
    mesh.validate()
    assert set(mesh.edge_vertices(e)) == {1, 3}
    assert face_set(mesh.fv_indices()) == face_set([[1, 2, 3], [1, 3, 0]])
    assert fv_before.tolist() == [[0, 1, 2], [0, 2, 3]]       # arrays handed out never change
    with pytest.raises(MeshError, match="boundary edge"):
        mesh.flip_edge(0)
    assert not mesh.is_flip_ok(0)


def test_flip_refused_when_edge_exists():
    mesh = shapes.tetrahedron()
    assert not any(mesh.is_flip_ok(e) for e in range(mesh.n_edges))
    with pytest.raises(MeshError, match="already joined"):
        mesh.flip_edge(0)


def test_split_boundary_edge():
    mesh = square()
    v = mesh.split_edge(0, 0.25)                    # edge 0 is 0 -> 1
    mesh.validate()
    assert v == 4 and mesh.n_faces == 3 and mesh.n_edges == 7
    np.testing.assert_allclose(mesh.positions[v], [0.25, 0, 0], rtol=0, atol=1e-15)
    [loop] = mesh.boundary_loop_vertices()
    assert sorted(loop) == [0, 1, 2, 3, 4]
    i = loop.index(v)
    assert {loop[i - 1], loop[(i + 1) % 5]} == {0, 1}
    assert mesh.is_boundary_vertex(v) and list(mesh.adjacent_vertices(v))[0] in (0, 1)
    assert mesh.euler_characteristic() == 1


def test_split_face_and_collapse_back():
    mesh = shapes.tetrahedron()
    v = mesh.split_face(0, (1, 1, 2))
    mesh.validate()
    corners = mesh.fv_indices()[0]
    assert mesh.degree(v) == 3 and mesh.n_faces == 6
    e = next(mesh.adjacent_edges(v))
    assert mesh.is_collapse_ok(e)
    mesh.collapse_edge(e)
    mesh.validate()
    assert mesh.has_garbage() and mesh.euler_characteristic() == 2
    maps = mesh.garbage_collection()
    assert mesh.n_faces == 4 and (maps.vertices >= 0).sum() == 4
    assert len(corners) == 3


def test_collapse_refused_by_link_condition():
    triangle = SurfaceMesh(np.eye(3), [[0, 1, 2]])
    assert not triangle.is_collapse_ok(0)
    with pytest.raises(MeshError, match="both boundary edges"):
        triangle.collapse_edge(0)
    # an interior edge between two boundary vertices
    strip = shapes.grid(3, 1)
    bad = [e for e in range(strip.n_edges) if not strip.is_boundary_edge(e)]
    assert bad and not any(strip.is_collapse_ok(e) for e in bad)
    with pytest.raises(MeshError, match="boundary vertices"):
        strip.collapse_edge(bad[0])


def test_collapse_position_and_vertex_data():
    mesh = shapes.icosphere(1)
    mesh.vertex_data["x"] = mesh.positions[:, 0]
    mesh.vertex_data["id"] = np.arange(mesh.n_vertices)
    mesh.face_data["f"] = np.arange(mesh.n_faces)
    v0, v1 = mesh.edge_vertices(7)
    p0, p1 = mesh.positions[v0].copy(), mesh.positions[v1].copy()
    kept = mesh.collapse_edge(7, 0.25)
    assert kept == v1 and mesh.is_deleted_vertex(v0)
    np.testing.assert_allclose(mesh.positions[v1], 0.75 * p0 + 0.25 * p1, rtol=1e-15, atol=1e-15)
    assert mesh.vertex_data["x"][v1] == pytest.approx(0.75 * p0[0] + 0.25 * p1[0])
    assert mesh.vertex_data["id"][v1] == v0                 # ints: the row with the larger weight
    assert list(mesh.adjacent_vertices(v0)) == []           # a deleted vertex has no ring
    with pytest.raises(MeshError, match="garbage_collection"):
        mesh.fv_indices()
    with pytest.raises(MeshError, match="deleted"):
        mesh.collapse_edge(7)
    with pytest.raises(MeshError, match="deleted"):
        list(mesh.face_vertices(int(np.flatnonzero(mesh.deleted_faces())[0])))
    maps = mesh.garbage_collection()
    assert maps.vertices[v0] == -1 and mesh.n_vertices == 41
    assert mesh.vertex_data["id"].shape == (41,) and mesh.face_data["f"].shape == (78,)
    assert mesh.face_data["f"].tolist() == np.flatnonzero(maps.faces >= 0).tolist()
    assert not maps.halfedges.flags.writeable
    assert mesh.fv_indices().shape == (78, 3)


def test_edits_invalidate_caches_and_keep_handed_out_arrays():
    mesh = shapes.icosphere(1)
    calls = []
    mesh.cached("n", lambda: calls.append(1) or mesh.n_faces)
    nxt, positions, fv = mesh.halfedge_next, mesh.positions, mesh.fv_indices()
    copies = nxt.copy(), positions.copy(), fv.copy()
    mesh.flip_edge(3)
    v = mesh.split_edge(5)
    mesh.collapse_edge(9)
    assert mesh.cached("n", lambda: calls.append(1) or mesh.n_faces) == 82 and len(calls) == 2
    assert (nxt == copies[0]).all() and (positions == copies[1]).all() and (fv == copies[2]).all()
    assert mesh.positions.shape == (43, 3) and not mesh.positions.flags.writeable
    assert mesh.n_vertices == 43 and v == 42


def test_with_positions_meshes_do_not_share_edits():
    mesh = shapes.icosphere(1)
    other = mesh.with_positions(mesh.positions * 2)
    fv = other.fv_indices().copy()
    mesh.flip_edge(3)
    mesh.split_edge(4)
    other.validate()
    assert (other.fv_indices() == fv).all()
    other.split_face(0)
    mesh.validate()
    other.validate()


def test_many_splits_grow_amortized():
    mesh = shapes.tetrahedron()
    for i in range(300):
        mesh.split_edge(i % mesh.n_edges)
    mesh.validate()
    assert mesh.n_vertices == 304 and mesh.n_faces == 4 + 600
    assert mesh._buffers["_next"].shape[0] < 2 * mesh.n_halfedges + 64


def test_polygon_meshes_are_refused():
    cube = shapes.cube()
    with pytest.raises(NotATriangleMeshError):
        cube.flip_edge(0)
    with pytest.raises(NotATriangleMeshError):
        cube.split_edge(0)
    with pytest.raises(NotATriangleMeshError):
        cube.is_collapse_ok(0)


def test_bad_arguments():
    mesh = shapes.tetrahedron()
    with pytest.raises(he.IndexOutOfRangeError):
        mesh.split_edge(99)
    with pytest.raises(MeshError, match=r"\[0, 1\]"):
        mesh.split_edge(0, 1.5)
    with pytest.raises(MeshError, match="barycentric"):
        mesh.split_face(0, (1, -1, 0))
    with pytest.raises(MeshError, match="barycentric"):
        mesh.split_face(0, (1, 1))
    mesh.validate()
    assert mesh.n_vertices == 4


def test_split_edge_attributes():
    mesh = square()
    mesh.vertex_data["u"] = np.array([0.0, 1.0, 2.0, 3.0])
    mesh.edge_data["w"] = np.arange(mesh.n_edges) + 10
    mesh.halfedge_data["h"] = np.arange(mesh.n_halfedges) + 100
    mesh.face_data["c"] = np.array(["a", "b"])
    e = next(e for e in range(mesh.n_edges) if set(mesh.edge_vertices(e)) == {0, 2})
    v0 = mesh.edge_vertices(e)[0]
    v = mesh.split_edge(e, 0.5)
    assert mesh.vertex_data["u"][v] == pytest.approx(1.0)
    # edge 5 is the other half of e (from v to v0), edges 6, 7 join v to the opposite corners
    assert mesh.edge_vertices(5) == (v, v0)
    assert mesh.edge_data["w"][5:].tolist() == [10 + e, 0, 0]
    # each halfedge row goes to the half in the same direction: 2e + 1 ran towards v0, as 10 does now
    assert mesh.halfedge_data["h"][10:12].tolist() == [100 + 2 * e + 1, 100 + 2 * e]
    assert mesh.halfedge_data["h"][12:].tolist() == [0, 0, 0, 0]
    assert mesh.face_data["c"].tolist() == ["a", "b", "a", "b"]


@pytest.mark.parametrize("make", [shapes.tetrahedron, lambda: shapes.icosphere(1), lambda: shapes.grid(4, 3),
                                  lambda: shapes.disk(2), lambda: shapes.cylinder(6, 2), lambda: shapes.torus(6, 4),
                                  lambda: shapes.vertex_onering(5)])
def test_every_single_operation_matches_openmesh(om, make):
    """Each operation on each element of small named meshes, boundary edges included."""
    base = make()
    n_edges, n_faces = base.n_edges, base.n_faces
    for e in range(n_edges):
        for op in ("flip", "split_edge", "collapse"):
            ours = make()
            theirs = om.TriMesh(ours.positions, ours.fv_indices())
            apply(ours, theirs, op, (e + 0.5) / n_edges, 0.3)
            ours.validate()
            assert_matches_openmesh(ours, theirs)
            assert_circulators_consistent(ours)
    for f in range(n_faces):
        ours = make()
        theirs = om.TriMesh(ours.positions, ours.fv_indices())
        apply(ours, theirs, "split_face", (f + 0.5) / n_faces, 0.3)
        ours.validate()
        assert_matches_openmesh(ours, theirs)
