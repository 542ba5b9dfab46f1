"""Cross-check of connectivity against OpenMesh, an independent half-edge implementation.

OpenMesh-python's ``vv``/``vf`` circulators turn clockwise (a counter-clockwise
fan 1..6 comes out as 6, 5, ..., 1), so its sequences are compared reversed,
up to the starting element.
"""

import numpy as np
import pytest
from conftest import require_package
from hypothesis import HealthCheck, given, settings

import halfedge as he
from halfedge import SurfaceMesh, shapes
from halfedge.testing import strategies as hst


@pytest.fixture(scope="module")
def om():
    return require_package("openmesh", "openmesh", "openmesh is needed for the OpenMesh cross-check")


def same_cycle(a, b):
    """True if list b is a rotation of list a."""
    if len(a) != len(b):
        return False
    if not a:
        return True
    doubled = b + b
    return any(doubled[i:i + len(a)] == a for i in range(len(b)))


def assert_matches_openmesh(ours: SurfaceMesh, theirs):
    assert (ours.n_vertices, ours.n_edges, ours.n_faces, ours.n_halfedges) == (
        theirs.n_vertices(), theirs.n_edges(), theirs.n_faces(), theirs.n_halfedges())
    for vh in theirs.vertices():
        v = vh.idx()
        their_vv = [u.idx() for u in theirs.vv(vh)][::-1]
        their_vf = [f.idx() for f in theirs.vf(vh)][::-1]
        ring = list(ours.adjacent_vertices(v))
        fan = list(ours.adjacent_faces(v))
        assert same_cycle(ring, their_vv), (v, ring, their_vv)
        assert same_cycle(fan, their_vf), (v, fan, their_vf)
        assert ours.is_boundary_vertex(v) == theirs.is_boundary(vh)
        if ours.is_boundary_vertex(v):
            # boundary fans are not cyclic: the order must match exactly
            assert fan == their_vf
            # OpenMesh keeps the outgoing boundary halfedge at a boundary vertex; ours is the one before it
            assert ours.halfedge_of_vertex(v) == ours.twin(ours.prev(theirs.halfedge_handle(vh).idx()))
    for fh in theirs.faces():
        assert list(ours.face_vertices(fh.idx())) == [u.idx() for u in theirs.fv(fh)]
    assert ours.boundary_edge_mask().tolist() == [theirs.is_boundary(eh) for eh in theirs.edges()]
    # element-for-element numbering: halfedge arrays and edge vertices
    hh = [theirs.halfedge_handle(i) for i in range(theirs.n_halfedges())]
    assert ours.halfedge_next.tolist() == [theirs.next_halfedge_handle(h).idx() for h in hh]
    assert ours.halfedge_tail.tolist() == [theirs.from_vertex_handle(h).idx() for h in hh]
    assert ours.halfedge_face.tolist() == [theirs.face_handle(h).idx() for h in hh]
    assert ours.ev_indices().tolist() == theirs.ev_indices().tolist()


@pytest.mark.parametrize("name", ["spot.obj", "bunnyhead.obj"])
def test_real_meshes_match_openmesh(name, request, om):
    path = request.getfixturevalue("spot_path" if name == "spot.obj" else "bunnyhead_path")
    ours = he.read_mesh(path)
    theirs = om.read_trimesh(str(path))
    assert_matches_openmesh(ours, theirs)
    # OpenMesh's OBJ reader parses coordinates as float32; ours keeps the file's float64 digits
    assert np.array_equal(ours.positions.astype(np.float32), theirs.points().astype(np.float32))
    assert np.array_equal(ours.fv_indices(), theirs.face_vertex_indices())


@pytest.mark.parametrize("make", [
    shapes.tetrahedron, lambda: shapes.icosphere(2), lambda: shapes.torus(9, 6), lambda: shapes.grid(5, 4),
    lambda: shapes.disk(3), lambda: shapes.cylinder(7, 3), lambda: shapes.vertex_onering(5),
])
def test_shapes_match_openmesh(make, om):
    ours = make()
    assert_matches_openmesh(ours, om.TriMesh(ours.positions, ours.fv_indices()))


def test_cube_quads_match_openmesh_polymesh(om):
    ours = shapes.cube()
    theirs = ours.to_openmesh()
    assert isinstance(theirs, om.PolyMesh)
    assert_matches_openmesh(ours, theirs)


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(ours=hst.meshes(kind="any", relabel=True, max_points=50))
def test_random_meshes_match_openmesh(om, ours):
    assert_matches_openmesh(ours, om.TriMesh(ours.positions, ours.fv_indices()))


def test_openmesh_round_trip(om):
    mesh = shapes.icosphere(1)
    back = SurfaceMesh.from_openmesh(mesh.to_openmesh())
    assert np.array_equal(back.positions, mesh.positions)
    assert np.array_equal(back.fv_indices(), mesh.fv_indices())
    poly = SurfaceMesh.from_openmesh(shapes.cube().to_openmesh())
    assert poly.face_sizes().tolist() == [4] * 6
