"""halfedge.modeling: subdivision, decimation, remeshing, hole filling.

References: libigl (``igl.loop``, ``igl.loop_matrix``) for Loop subdivision,
vertex for vertex; identities (counts, Euler characteristic, validation,
determinism, the argument left unchanged, attributes carried) for the rest,
on hypothesis meshes and on the real meshes spot and bunnyhead.
"""

import os
import warnings

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from halfedge import MeshError, NotATriangleMeshError, SurfaceMesh, modeling, shapes
from halfedge.testing import meshes

from conftest import missing, require_data, require_package, require_renderer

# HALFEDGE_MODELING_EXAMPLES=500 for a longer search
SETTINGS = settings(max_examples=int(os.environ.get("HALFEDGE_MODELING_EXAMPLES", 15)), deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


@pytest.fixture(scope="module")
def igl():
    return require_package("igl", reason="libigl is the reference of Loop subdivision")


def arrays(mesh):
    """Everything an algorithm could change in its argument."""
    return (np.array(mesh.positions), np.array(mesh.fv_indices()), np.array(mesh.halfedge_next),
            {k: np.array(v) for k, v in mesh.vertex_data.items()},
            {k: np.array(v) for k, v in mesh.face_data.items()})


def assert_unchanged(mesh, before):
    after = arrays(mesh)
    for a, b in zip(before[:3], after[:3]):
        np.testing.assert_array_equal(a, b)
    for d0, d1 in zip(before[3:], after[3:]):
        assert d0.keys() == d1.keys()
        for k in d0:
            np.testing.assert_array_equal(d0[k], d1[k])


def assert_same_mesh(a, b):
    np.testing.assert_array_equal(a.fv_indices(), b.fv_indices())
    np.testing.assert_array_equal(a.positions, b.positions)


def with_attributes(mesh):
    """A copy of ``mesh`` with a float vertex attribute equal to the positions, an int one and a face label."""
    out = SurfaceMesh(np.array(mesh.positions), mesh.fv_indices())
    out.vertex_data["xyz"] = np.array(mesh.positions)
    out.vertex_data["label"] = np.arange(mesh.n_vertices) % 3
    out.face_data["id"] = np.arange(mesh.n_faces)
    return out


# ============================================================== Loop subdivision
@pytest.mark.parametrize("levels", [1, 2])
def test_loop_equals_igl_on_spot(igl, spot, levels):
    """Must show: Loop of a closed mesh equals igl.loop to 1e-12, vertex for vertex, same face order."""
    fine = modeling.loop_subdivide(spot, levels)
    V, F = igl.loop(np.asarray(spot.positions), np.asarray(spot.fv_indices(), dtype=np.int64), levels)
    np.testing.assert_allclose(fine.positions, V, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(fine.fv_indices(), F)


@pytest.mark.parametrize("make", [lambda: shapes.torus(12, 8), lambda: shapes.grid(4, 3), lambda: shapes.disk(3)],
                         ids=["torus", "grid", "disk"])
def test_loop_equals_igl_with_and_without_boundary(igl, make):
    """libigl's boundary rule (1/8, 3/4, 1/8 and midpoints) is ours: equal with boundary too."""
    mesh = make()
    V, F = igl.loop(np.asarray(mesh.positions), np.asarray(mesh.fv_indices(), dtype=np.int64), 1)
    fine = modeling.loop_subdivide(mesh, 1)
    np.testing.assert_allclose(fine.positions, V, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(fine.fv_indices(), F)


def test_loop_matrix_equals_igl(igl, bunnyhead):
    S, faces = modeling.loop_matrix(bunnyhead, return_faces=True)
    S_igl, F_igl = igl.loop_matrix(np.asarray(bunnyhead.fv_indices(), dtype=np.int64), bunnyhead.n_vertices)
    assert abs(S - S_igl).max() <= 1e-15
    np.testing.assert_array_equal(faces, F_igl)


@SETTINGS
@given(meshes(kind="any", max_points=40))
def test_loop_counts_and_identities(mesh):
    before = arrays(mesh)
    fine = modeling.loop_subdivide(mesh, 1)
    fine.validate()
    assert (fine.n_vertices, fine.n_faces) == (mesh.n_vertices + mesh.n_edges, 4 * mesh.n_faces)
    assert fine.euler_characteristic() == mesh.euler_characteristic()
    assert fine.n_boundary_loops == mesh.n_boundary_loops
    S = modeling.loop_matrix(mesh)
    np.testing.assert_allclose(np.asarray(S.sum(axis=1)).ravel(), 1.0, rtol=0, atol=1e-12)   # affine
    assert abs(S - modeling.loop_matrix(mesh, method="circulation")).max() <= 1e-14
    assert_same_mesh(fine, modeling.loop_subdivide(mesh, 1))                               # deterministic
    assert_unchanged(mesh, before)


# ============================================================== Catmull-Clark and sqrt3
@SETTINGS
@given(meshes(kind="any", max_points=40, polygons=True))
def test_catmull_clark_any_polygons_to_quads(mesh):
    before = arrays(mesh)
    quads = modeling.catmull_clark(mesh, 1)
    quads.validate()
    assert np.all(quads.face_sizes() == 4)
    assert quads.n_vertices == mesh.n_vertices + mesh.n_edges + mesh.n_faces
    assert quads.n_faces == int(mesh.face_sizes().sum())
    assert quads.euler_characteristic() == mesh.euler_characteristic()
    S = modeling.catmull_clark_matrix(mesh)
    assert abs(S - modeling.catmull_clark_matrix(mesh, method="circulation")).max() <= 1e-14
    assert_unchanged(mesh, before)


def test_catmull_clark_of_a_cube():
    """Two levels on a cube (all valence 3, quads): 98 vertices, 96 quads; the limit shrinks inside the cube."""
    cube = shapes.cube()
    smooth = modeling.catmull_clark(cube, 2)
    smooth.validate()
    assert (smooth.n_vertices, smooth.n_faces) == (98, 96)
    assert np.abs(smooth.positions).max() <= np.abs(cube.positions).max() + 1e-12


@SETTINGS
@given(meshes(kind="closed", max_points=40))
def test_sqrt3_counts(mesh):
    fine = modeling.sqrt3_subdivide(mesh, 1)
    fine.validate()
    assert (fine.n_vertices, fine.n_faces) == (mesh.n_vertices + mesh.n_faces, 3 * mesh.n_faces)
    assert fine.euler_characteristic() == mesh.euler_characteristic()
    two = modeling.sqrt3_subdivide(mesh, 2)
    assert two.n_faces == 9 * mesh.n_faces
    assert abs(modeling.sqrt3_matrix(mesh) - modeling.sqrt3_matrix(mesh, method="circulation")).max() <= 1e-14


@SETTINGS
@given(meshes(kind="boundary", max_points=40))
def test_sqrt3_with_boundary_validates(mesh):
    fine = modeling.sqrt3_subdivide(mesh, 2)
    fine.validate()
    assert fine.euler_characteristic() == mesh.euler_characteristic()
    assert fine.n_boundary_loops == mesh.n_boundary_loops


@pytest.mark.parametrize("subdivide", [modeling.loop_subdivide, modeling.catmull_clark, modeling.sqrt3_subdivide])
def test_subdivision_carries_attributes(subdivide):
    """A float attribute equal to the positions stays equal to them (the same stencil); labels stay labels."""
    mesh = with_attributes(shapes.icosphere(1))
    fine = subdivide(mesh, 1)
    np.testing.assert_allclose(fine.vertex_data["xyz"], fine.positions, rtol=0, atol=1e-12)
    assert set(np.unique(fine.vertex_data["label"])) <= {0, 1, 2}
    assert fine.face_data["id"].shape == (fine.n_faces,)
    assert fine.face_data["id"].max() < mesh.n_faces


def test_zero_levels_is_a_copy():
    mesh = shapes.icosphere(1)
    copy = modeling.loop_subdivide(mesh, 0)
    assert copy is not mesh
    assert_same_mesh(copy, mesh)


def test_subdivision_bad_input():
    """Must show: Catmull-Clark on an empty mesh is a clear error; so are bad levels and polygons for Loop."""
    empty = SurfaceMesh(np.zeros((0, 3)), np.zeros((0, 3), dtype=np.int64))
    with pytest.raises(MeshError, match="catmull_clark: the mesh has no faces"):
        modeling.catmull_clark(empty, 1)
    with pytest.raises(MeshError, match="no faces"):
        modeling.loop_subdivide(empty, 1)
    with pytest.raises(MeshError, match="levels must be an integer >= 0"):
        modeling.loop_subdivide(shapes.icosphere(0), -1)
    with pytest.raises(MeshError, match="levels must be an integer >= 0"):
        modeling.sqrt3_subdivide(shapes.icosphere(0), 1.5)
    quad = SurfaceMesh(np.eye(4, 3), [[0, 1, 2, 3]])
    with pytest.raises(NotATriangleMeshError):
        modeling.loop_subdivide(quad, 1)


# ============================================================== decimation
@pytest.mark.parametrize("method, level, target", [("rounds", 3, 200), ("greedy", 2, 80)])
def test_decimate_icosphere(method, level, target):
    mesh = shapes.icosphere(level)
    before = arrays(mesh)
    coarse, maps = modeling.decimate(mesh, target_faces=target, method=method)
    coarse.validate()
    assert coarse.n_faces in (target - 1, target)
    assert coarse.genus() == 0 and coarse.is_closed()
    assert maps.vertices.shape == (coarse.n_vertices,) and maps.faces.shape == (coarse.n_faces,)
    assert maps.collapsed_into.shape == (mesh.n_vertices,)
    np.testing.assert_array_equal(maps.collapsed_into[maps.vertices], np.arange(coarse.n_vertices))
    # every output vertex stays close to the sphere (the quadric keeps it on the planes)
    r = np.linalg.norm(coarse.positions, axis=1)
    assert np.all(np.abs(r - 1) < 0.05)
    assert_unchanged(mesh, before)


def test_decimate_spot_quality(spot):
    coarse, _maps = modeling.decimate(spot, target_faces=spot.n_faces // 5)
    coarse.validate()
    assert coarse.genus() == spot.genus()
    assert coarse.n_faces <= spot.n_faces // 5


def test_decimate_keeps_boundary():
    grid = shapes.grid(12, 12)
    coarse, maps = modeling.decimate(grid, target_faces=60)
    coarse.validate()
    assert coarse.n_boundary_loops == 1
    # boundary vertices slide only along the (straight) sides of the square: they stay on them
    X = np.asarray(coarse.positions)
    b = coarse.boundary_vertex_mask()
    lo, hi = np.asarray(grid.positions).min(axis=0), np.asarray(grid.positions).max(axis=0)
    on_side = (np.isclose(X[b, 0], lo[0], rtol=0, atol=1e-9) | np.isclose(X[b, 0], hi[0], rtol=0, atol=1e-9)
               | np.isclose(X[b, 1], lo[1], rtol=0, atol=1e-9) | np.isclose(X[b, 1], hi[1], rtol=0, atol=1e-9))
    assert on_side.all()


@SETTINGS
@given(meshes(kind="any", min_points=12, max_points=50), st.floats(0.3, 0.8))
def test_decimate_properties(mesh, fraction):
    mesh = with_attributes(mesh)
    before = arrays(mesh)
    target = max(modeling.minimum_faces(mesh), int(fraction * mesh.n_faces))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")                       # constraints may stop above a small target
        coarse, maps = modeling.decimate(mesh, target_faces=target)
        again, _ = modeling.decimate(mesh, target_faces=target)
    coarse.validate()
    assert coarse.euler_characteristic() == mesh.euler_characteristic()
    assert coarse.n_boundary_loops == mesh.n_boundary_loops
    assert coarse.n_faces <= mesh.n_faces
    assert_same_mesh(coarse, again)
    assert_unchanged(mesh, before)
    # attributes: labels are the survivors' rows, face ids the faces' origins
    np.testing.assert_array_equal(coarse.vertex_data["label"], mesh.vertex_data["label"][maps.vertices])
    np.testing.assert_array_equal(coarse.face_data["id"], maps.faces)
    assert coarse.vertex_data["xyz"].shape == (coarse.n_vertices, 3)


def test_decimate_bad_input():
    """Must show: decimating below the topology's minimum is a clear error."""
    with pytest.raises(MeshError, match="below the topology's minimum of 4 faces"):
        modeling.decimate(shapes.icosphere(1), target_faces=2)
    with pytest.raises(MeshError, match="below the topology's minimum of 14 faces"):
        modeling.decimate(shapes.torus(12, 8), target_faces=10)
    with pytest.raises(MeshError, match="give target_faces"):
        modeling.decimate(shapes.icosphere(1))
    with pytest.raises(MeshError, match="metric must be one of"):
        modeling.decimate(shapes.icosphere(1), target_faces=20, metric="volume")
    assert modeling.minimum_faces(shapes.icosphere(1)) == 4
    assert modeling.minimum_faces(shapes.torus(12, 8)) == 14


def test_decimate_target_error_and_metric():
    """A flat grid at error ~0 collapses to its two corner triangles; a larger error leaves fewer faces."""
    flat, _ = modeling.decimate(shapes.grid(10, 10), target_error=1e-9)
    flat.validate()
    assert flat.n_faces == 2 and flat.n_boundary_loops == 1
    np.testing.assert_allclose(np.asarray(flat.positions)[:, 2], 0.0, rtol=0, atol=1e-12)
    sphere = shapes.icosphere(3)
    counts = [modeling.decimate(sphere, target_error=e)[0].n_faces for e in (1e-4, 1e-2, 5e-2)]
    assert counts[0] >= counts[1] >= counts[2] and counts[2] < sphere.n_faces
    short, _ = modeling.decimate(sphere, target_faces=100, metric="edge_length")
    short.validate()
    assert short.n_faces in (99, 100) and short.genus() == 0


def test_decimate_compacting_less_often_changes_nothing(bunnyhead, monkeypatch):
    """The working mesh is compacted only now and then; compacting every round gives the same output, bit for bit."""
    from halfedge.modeling import decimation
    rng = np.random.default_rng(3)
    ico = shapes.icosphere(4)
    noisy = SurfaceMesh(np.asarray(ico.positions) * (1 + 0.05 * rng.random((ico.n_vertices, 1))), ico.fv_indices())
    for mesh, target in ((bunnyhead, 400), (noisy, 500)):      # a boundary; features (feature_angle=60)
        lazy = modeling.decimate(mesh, target_faces=target)
        monkeypatch.setattr(decimation, "COMPACT_FRACTION", 0.0)
        every = modeling.decimate(mesh, target_faces=target)
        monkeypatch.undo()
        assert_same_mesh(lazy[0], every[0])
        for a, b in zip(lazy[1], every[1]):
            np.testing.assert_array_equal(a, b)


def test_decimate_spot_hausdorff_against_qslim(igl, spot):
    """The symmetric Hausdorff distance to the input over ``igl.qslim``'s at the same face count, at 5 targets: median
    at most 1.2 and none above 1.6 (measured: median 1.16, largest 1.32; collapsing in a random order instead of by
    cost gives 3-4x at 600 and 1,200, so this can fail). One worst vertex decides each ratio, hence the median."""
    V, F = np.asarray(spot.positions), np.asarray(spot.fv_indices(), dtype=np.int64)
    ratios = []
    for target in (300, 600, 900, 1200, 2000):
        Vq, Fq = (np.ascontiguousarray(a) for a in igl.qslim(V, F, target)[:2])
        coarse, _ = modeling.decimate(spot, target_faces=target)
        coarse.validate()
        ratios.append(max(modeling.hausdorff_distance(spot, coarse))
                      / max(modeling.hausdorff_distance(spot, SurfaceMesh(Vq, Fq))))
    assert np.median(ratios) <= 1.2 and max(ratios) <= 1.6, ratios


def test_working_mesh_degrees_and_boundary_follow_the_collapses(bunnyhead):
    """WorkingMesh updates its degrees and boundary mask through a collapse instead of recounting: against a recount
    after each of 8 rounds of independent collapses (with a boundary, with and without compaction)."""
    from halfedge.modeling.rounds import WorkingMesh, collapse_normals_ok, independent_collapses
    W = WorkingMesh(bunnyhead)
    rng = np.random.default_rng(0)
    for round_ in range(8):
        edges = np.flatnonzero(~W.edge_deleted)
        ends = np.stack([W.tail[0::2], W.tail[1::2]], axis=1)
        priority = np.full(W.n_edges, np.inf)
        priority[edges] = rng.random(edges.size)
        chosen = independent_collapses(np.where(ends >= 0, ends, W.n_vertices), priority, W.n_vertices + 1)
        h = 2 * chosen
        ok = W.collapse_ok(h)
        h = h[ok]
        h = h[collapse_normals_ok(W, h, W.positions[W.tail[h ^ 1]], 0.0)]
        W.degrees(), W.boundary_vertices()                       # cached before the edit
        W.collapse(h)
        if round_ % 3 == 2:
            W.compact()
        live = W.tail >= 0
        np.testing.assert_array_equal(W.degrees(), np.bincount(W.tail[live], minlength=W.n_vertices))
        boundary = np.zeros(W.n_vertices, dtype=bool)
        boundary[W.tail[live & (W.face == -1)]] = True
        np.testing.assert_array_equal(W.boundary_vertices(), boundary)
        assert h.size > 20
    W.compact()
    out = W.to_mesh()
    out.validate()
    assert out.n_boundary_loops == bunnyhead.n_boundary_loops


def test_decimate_bunnyhead_keeps_its_boundary(bunnyhead):
    coarse, _ = modeling.decimate(bunnyhead, target_faces=300)
    coarse.validate()
    assert coarse.n_faces <= 300 and coarse.n_boundary_loops == 1 and coarse.genus() == 0


def test_decimate_warns_when_the_constraints_stop_it():
    """A torus cannot reach the 14-face Moebius-Csaszar minimum by these collapses: a warning says where it stopped."""
    with pytest.warns(UserWarning, match="decimate: stopped at"):
        out, _ = modeling.decimate(shapes.torus(40, 20), target_faces=14)
    out.validate()
    assert out.genus() == 1


def test_decimate_to_the_minimum_of_a_sphere():
    tetra, _ = modeling.decimate(shapes.icosphere(1), target_faces=4)
    tetra.validate()
    assert (tetra.n_vertices, tetra.n_faces) == (4, 4)


# ============================================================== remeshing
def test_remesh_spot_quality(igl, spot):
    """Must show: spot remeshed to its mean edge length, >= 90% of edges within [0.8, 1.33] L, angles >= 20 deg."""
    V, F = np.asarray(spot.positions), np.asarray(spot.fv_indices(), dtype=np.int64)
    L = float(igl.avg_edge_length(V, F))
    before = arrays(spot)
    out = modeling.remesh(spot, target_edge_length=L)
    out.validate()
    assert out.genus() == spot.genus() and out.is_closed()
    X, e = np.asarray(out.positions), np.asarray(out.ev_indices())
    ratio = np.linalg.norm(X[e[:, 0]] - X[e[:, 1]], axis=1) / L
    assert np.mean((ratio >= 0.8) & (ratio <= 1.33)) >= 0.90
    angles = np.degrees(igl.internal_angles(X, np.asarray(out.fv_indices(), dtype=np.int64)))
    assert angles.min() >= 20.0
    assert_unchanged(spot, before)


def boundary_segments(mesh):
    """(k, 2) vertex pairs of the boundary edges of ``mesh``."""
    ev, face = np.asarray(mesh.ev_indices()), np.asarray(mesh.halfedge_face)
    return ev[(face[0::2] < 0) | (face[1::2] < 0)]


@pytest.mark.parametrize("name", ["spot", "bunnyhead"])
def test_remesh_real_meshes_meet_the_goals(request, name):
    """Must show: the default remesh to the mean edge length L of spot and bunnyhead has >= 90% of edges in
    [0.8, 1.33] L, no angle below 20 degrees, Hausdorff distance to the input below 0.2 L, and keeps the boundary
    on the input's boundary polyline."""
    from halfedge.modeling.closest import ClosestPointOnSegments
    mesh = request.getfixturevalue(name)
    L = modeling.mesh_quality(mesh)["edge_length_mean"]
    before = arrays(mesh)
    out = modeling.remesh(mesh, target_edge_length=L)
    q = modeling.mesh_quality(out, reference=mesh, target_edge_length=L)
    assert q["valid"] and q["genus"] == mesh.genus() and q["boundary_loops"] == mesh.n_boundary_loops
    assert q["edges_within_target"] >= 0.90
    assert q["min_angle_deg"] >= 20.0
    assert q["hausdorff"] < 0.2 * L
    if mesh.n_boundary_loops:
        on = ClosestPointOnSegments(mesh.positions, boundary_segments(mesh))
        Y = np.asarray(out.positions)[np.unique(boundary_segments(out))]
        np.testing.assert_allclose(on.query(Y)[0], Y, rtol=0, atol=1e-9 * L)
    assert_unchanged(mesh, before)


@pytest.mark.parametrize("factor", [0.8, 0.9, 1.1, 1.25])
def test_remesh_bunnyhead_angles_at_other_target_lengths(bunnyhead, factor):
    """No sliver at other target lengths either: at 0.9 L a triangle of 4 degrees stayed next to a fixed
    boundary corner until the clean-up could leave an edge of up to 2 L."""
    L = factor * modeling.mesh_quality(bunnyhead)["edge_length_mean"]
    q = modeling.mesh_quality(modeling.remesh(bunnyhead, target_edge_length=L), reference=bunnyhead,
                              target_edge_length=L)
    assert q["valid"] and q["min_angle_deg"] >= 20.0
    assert q["edges_within_target"] >= 0.85


def test_remesh_follows_a_pointed_tip():
    """Must show: the finely sampled tips of an elongated ellipsoid (radius of curvature 1/16 of its length) stay
    within 0.2 L of the default remesh; uniform edges (max_deviation=None) cut them at over 0.3 L."""
    sphere = shapes.icosphere(3)
    mesh = SurfaceMesh(np.asarray(sphere.positions) * [1.0, 1.0, 4.0], sphere.fv_indices())
    L = modeling.mesh_quality(mesh)["edge_length_mean"]
    uniform = modeling.mesh_quality(modeling.remesh(mesh, target_edge_length=L, max_deviation=None), reference=mesh)
    assert uniform["hausdorff"] > 0.3 * L                     # the shape is hard enough to need the refinement
    out = modeling.remesh(mesh, target_edge_length=L)
    q = modeling.mesh_quality(out, reference=mesh, target_edge_length=L)
    assert q["hausdorff"] < 0.2 * L
    assert q["valid"] and q["genus"] == 0
    assert q["edges_within_target"] >= 0.90 and q["min_angle_deg"] >= 20.0
    tight = modeling.mesh_quality(modeling.remesh(mesh, target_edge_length=L, max_deviation=0.1 * L),
                                  reference=mesh)
    assert tight["hausdorff"] < q["hausdorff"]               # a smaller bound refines further


@SETTINGS
@given(meshes(kind="any", min_points=10, max_points=40), st.floats(0.7, 1.5))
def test_remesh_properties(mesh, scale):
    mesh = with_attributes(mesh)
    X, e = np.asarray(mesh.positions), np.asarray(mesh.ev_indices())
    L = scale * float(np.linalg.norm(X[e[:, 0]] - X[e[:, 1]], axis=1).mean())
    before = arrays(mesh)
    out = modeling.remesh(mesh, target_edge_length=L, iterations=3)
    out.validate()
    assert out.euler_characteristic() == mesh.euler_characteristic()
    assert out.n_boundary_loops == mesh.n_boundary_loops
    assert_same_mesh(out, modeling.remesh(mesh, target_edge_length=L, iterations=3))
    assert_unchanged(mesh, before)
    assert out.vertex_data["xyz"].shape == (out.n_vertices, 3)
    assert out.face_data["id"].shape == (out.n_faces,)


def test_remesh_bad_input():
    """Must show: remeshing with a non-positive length is a clear error."""
    sphere = shapes.icosphere(1)
    for bad in (0, -0.1, float("nan"), float("inf")):
        with pytest.raises(MeshError, match="target_edge_length must be a positive, finite length"):
            modeling.remesh(sphere, target_edge_length=bad)
    with pytest.raises(MeshError):
        modeling.remesh(sphere, target_edge_length=0.3, iterations=-1)
    for bad in (0, -0.1, float("nan"), "tight"):
        with pytest.raises(MeshError, match="max_deviation must be a positive"):
            modeling.remesh(sphere, target_edge_length=0.3, max_deviation=bad)


# ============================================================== hole filling
def test_fill_holes_bunnyhead(bunnyhead):
    """Must show: bunnyhead with its hole filled is closed, manifold (validates), genus 0."""
    before = arrays(bunnyhead)
    closed = modeling.fill_holes(bunnyhead)
    closed.validate()
    assert closed.is_closed() and closed.genus() == 0 and closed.n_components == 1
    assert closed.euler_characteristic() == 2
    # the input's vertices first, unchanged
    np.testing.assert_array_equal(np.asarray(closed.positions)[:bunnyhead.n_vertices], bunnyhead.positions)
    # the patch stays within the hole's reach (fairing does not explode)
    lo, hi = np.asarray(bunnyhead.positions).min(axis=0), np.asarray(bunnyhead.positions).max(axis=0)
    pad = 0.25 * np.linalg.norm(hi - lo)
    assert np.all(np.asarray(closed.positions) >= lo - pad) and np.all(np.asarray(closed.positions) <= hi + pad)
    assert_unchanged(bunnyhead, before)


def test_triangulate_loop_square():
    square = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]], float)
    assert modeling.triangulate_loop(square, np.zeros((4, 3))).tolist() == [[0, 1, 3], [1, 2, 3]]
    with pytest.raises(MeshError):
        modeling.triangulate_loop(square[:2], np.zeros((2, 3)))


@SETTINGS
@given(meshes(kind="boundary", min_points=8, max_points=50), st.booleans())
def test_fill_holes_properties(mesh, refine):
    mesh = with_attributes(mesh)
    before = arrays(mesh)
    closed = modeling.fill_holes(mesh, refine=refine)
    closed.validate()
    assert closed.is_closed()
    # each component gains one disk per loop: chi + loops
    assert closed.euler_characteristic() == mesh.euler_characteristic() + mesh.n_boundary_loops
    assert closed.genus() == mesh.genus()
    np.testing.assert_array_equal(np.asarray(closed.positions)[:mesh.n_vertices], mesh.positions)
    np.testing.assert_array_equal(closed.vertex_data["label"][:mesh.n_vertices], mesh.vertex_data["label"])
    np.testing.assert_allclose(closed.vertex_data["xyz"][:mesh.n_vertices], mesh.positions, rtol=0, atol=0)
    assert closed.face_data["id"].shape == (closed.n_faces,)
    assert_same_mesh(closed, modeling.fill_holes(mesh, refine=refine))
    assert_unchanged(mesh, before)


def test_fill_holes_max_boundary_length():
    """Only loops of at most max_boundary_length edges are filled."""
    ring = shapes.grid(6, 6)
    loop = ring.n_boundary_loops and len(ring.boundary_loops()[0])
    assert modeling.fill_holes(ring, max_boundary_length=loop - 1).n_boundary_loops == 1
    assert modeling.fill_holes(ring, max_boundary_length=loop).n_boundary_loops == 0
    with pytest.raises(MeshError, match="max_boundary_length"):
        modeling.fill_holes(ring, max_boundary_length=0)


def test_fill_holes_closed_mesh_is_a_copy():
    sphere = shapes.icosphere(1)
    copy = modeling.fill_holes(sphere)
    assert copy is not sphere
    assert_same_mesh(copy, sphere)


# ============================================================== the commands
MOCK = ["--gl", "mock", "--size", "320x240"]


@pytest.fixture
def polyscope():
    return require_package("polyscope", "viz", reason="the commands draw with polyscope")


def run_command(capsys, *argv):
    from halfedge.apps.cli import main
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.mark.parametrize("command, data, extra, expect", [
    ("subdivide", "spot.obj", [], ["5,856 -> 23,424 faces", "valid (manifold, oriented): True, True -> True, True"]),
    ("subdivide", None, ["--scheme", "catmull-clark"], ["catmull-clark subdivision"]),
    ("subdivide", "bunnyhead.obj", ["--scheme", "sqrt3", "--levels", "2"], ["3,000 -> 27,000 faces"]),
    ("decimate", "spot.obj", ["--faces", "1000"], ["5,856 -> 1,000 faces", "Hausdorff distance to the input"]),
    ("decimate", None, [], ["9,216 -> 922 faces"]),
    ("remesh", "spot.obj", [], ["edges within [0.8, 1.33]", "Hausdorff distance to the input"]),
    ("fill-holes", "bunnyhead.obj", [], ["1 -> 0 boundary loop(s)", "0, 2, 0"]),
    ("fill-holes", None, ["--no-refine"], ["1 -> 0 boundary loop(s)"]),
])
def test_commands_write_the_result(polyscope, capsys, tmp_path, command, data, extra, expect):
    import halfedge as he
    mesh = [require_data(data)] if data else []
    out_path = tmp_path / "out.obj"
    code, out, err = run_command(capsys, command, *mesh, "-o", out_path, *MOCK, "--screenshot",
                                 tmp_path / "p.png", *extra)
    assert code == 0, err
    for fragment in expect:
        assert fragment in out, out
    result = he.read_mesh(out_path)
    result.validate()
    assert f"wrote {out_path}" in out


@pytest.mark.parametrize("argv, fragments", [
    (["decimate", "--faces", "3"], ["below the topology's minimum of 14 faces"]),
    (["remesh", "--length", "0"], ["target_edge_length must be a positive, finite length"]),
    (["remesh", "--length", "-1"], ["target_edge_length must be a positive, finite length"]),
    (["subdivide", "--levels", "-1"], ["levels must be an integer >= 0"]),
])
def test_commands_bad_arguments(capsys, tmp_path, argv, fragments):
    code, out, err = run_command(capsys, *argv, "-o", tmp_path / "o.obj", "--no-screenshot")
    assert code == 1
    lines = [line for line in err.splitlines() if line.strip()]
    assert len(lines) == 1 and "Traceback" not in err, err
    for fragment in fragments:
        assert fragment in lines[0]
    assert not (tmp_path / "o.obj").exists()


def test_commands_render_before_and_after_headless(tmp_path):
    """The four commands render their before/after pictures with EGL (in parallel); both halves are drawn."""
    import subprocess
    import sys
    from pathlib import Path

    require_renderer()
    Image = require_package("PIL.Image", "bench", reason="the pictures are decoded with Pillow")
    script = Path(sys.executable).with_name("halfedge")
    if not script.exists():
        missing("the halfedge console script is not installed beside this Python (pip install -e .)")
    env = dict(os.environ)
    for k in ("DISPLAY", "WAYLAND_DISPLAY", "HALFEDGE_GL"):
        env.pop(k, None)
    spot, bunny = require_data("spot.obj"), require_data("bunnyhead.obj")
    jobs = {}
    for command, mesh in (("subdivide", spot), ("decimate", spot), ("remesh", bunny), ("fill-holes", bunny)):
        png = tmp_path / f"{command}.png"
        argv = [str(script), command, str(mesh), "-o", str(tmp_path / f"{command}.obj"), "--gl", "egl",
                "--size", "480x320", "--screenshot", str(png), "-q"]
        jobs[command] = (subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                                          cwd=tmp_path), png)
    for command, (proc, png) in jobs.items():
        _out, err = proc.communicate(timeout=300)
        assert proc.returncode == 0, f"{command}: {err}"
        with Image.open(png) as im:
            pixels = np.asarray(im.convert("RGB")).astype(int)
        assert pixels.shape == (320, 480, 3)
        drawn = (np.abs(pixels - 255).sum(axis=2) > 60)
        left, right = drawn[:, :240], drawn[:, 240:]
        assert left.mean() > 0.03 and right.mean() > 0.03, f"{command}: a panel is blank"
        # the result is drawn blue-grey, the input grey: the right half has more blue than red
        blue = (pixels[..., 2] - pixels[..., 0] > 20)
        assert blue[:, 240:].mean() > blue[:, :240].mean(), f"{command}: the result panel is not the result's colour"


# ============================================================== the docstring examples
@pytest.mark.parametrize("name", ["", ".carry", ".closest", ".decimation", ".holes", ".quality", ".remeshing",
                                  ".rounds", ".subdivision", ".vectors"])
def test_docstring_examples(name):
    import doctest
    import importlib
    module = importlib.import_module("halfedge.modeling" + name)
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0
