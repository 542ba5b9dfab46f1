"""Bad meshes (halfedge.testing.strategies.face_soups / bad_meshes): specific errors or correct answers.

Every public operator and solver given a mesh with isolated vertices, several
components, zero-area triangles or sub-1-degree slivers either answers
correctly (its identities hold) or raises a specific MeshError; every face
soup is rejected by SurfaceMesh with a specific error (or accepted when its
defects are harmless) and repaired into a valid mesh with consistent maps.
"""

import numpy as np
from hypothesis import HealthCheck, given, settings

import halfedge as he
from halfedge import operators as ops
from halfedge import solvers
from halfedge.testing import DEFECTS, MESH_DEFECTS, bad_meshes, face_soups

SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def specific(error: Exception) -> bool:
    """A subclass of MeshError, not the bare base class."""
    return isinstance(error, he.MeshError) and type(error) is not he.MeshError


@SETTINGS
@given(face_soups())
def test_surface_mesh_rejects_a_soup_with_a_specific_error_and_repair_fixes_it(soup):
    try:
        he.SurfaceMesh(soup.vertices, soup.faces)
        built = True
    except he.MeshError as error:
        assert specific(error), repr(error)
        built = False
    if set(soup.defects) <= {"isolated_vertices", "slivers", "components"}:
        assert built, soup.defects          # these alone never break the connectivity
    mesh, report = he.repair(soup.vertices, soup.faces)
    mesh.validate()
    V = np.asarray(soup.vertices)
    np.testing.assert_array_equal(mesh.positions, V[report.vertex_map])
    assert report.face_map.size == mesh.n_faces and np.all(np.diff(report.face_map) > 0)
    for f_out, f_in in enumerate(report.face_map.tolist()):
        out_positions = {tuple(p) for p in mesh.positions[list(mesh.face_vertices(f_out))]}
        assert out_positions == {tuple(p) for p in V[soup.faces[f_in]]}
    if built:                  # a soup that builds loses only its zero-area faces
        assert mesh.n_faces == len(soup.faces) - report.counts["removed_faces"]
        if "duplicate_vertices" not in soup.defects:   # (merging a copy can make a bowtie, then split it)
            assert report.counts["split_vertices"] == report.counts["non_manifold_edges"] == 0
    c = report.counts
    assert c["removed_faces"] == c["duplicate_faces"] + c["degenerate_faces"] == len(soup.faces) - mesh.n_faces
    assert len(report.changes) == sum(c[k] for k in ("merged_vertices", "removed_faces", "non_manifold_edges",
                                                     "cut_edges", "detached_faces", "split_vertices",
                                                     "flipped_faces", "removed_vertices"))


def check_operator(name, compute, identity):
    """Run one operator: it answers and the identity holds, or it raises a specific MeshError."""
    try:
        value = compute()
    except he.MeshError as error:
        assert specific(error), f"{name}: {error!r}"
        return None
    identity(value)
    return value


@SETTINGS
@given(bad_meshes())
def test_operators_answer_correctly_or_raise_a_specific_error(mesh):
    mesh.validate()
    n = mesh.n_vertices
    ones = np.ones(n)
    area = check_operator("face_areas", lambda: ops.face_areas(mesh),
                          lambda a: (np.all(a >= 0), np.isfinite(a).all()))
    if area is None:                               # polygon component: every triangle operator refuses
        for op in (ops.cotan_laplacian, ops.corner_angles, ops.face_normals, ops.mass_matrix):
            check_operator(op.__name__, lambda op=op: op(mesh), lambda value: None)
        return

    def angles_sum_to_pi(angles):
        np.testing.assert_allclose(angles.sum(axis=1), np.pi, rtol=0, atol=1e-9)
    check_operator("corner_angles", lambda: ops.corner_angles(mesh), angles_sum_to_pi)

    def mass_is_area(M):
        np.testing.assert_allclose(M.diagonal().sum(), area.sum(), rtol=1e-12, atol=0)
        assert np.all(M.diagonal()[mesh.isolated_vertices()] == 0)
    check_operator("mass_matrix", lambda: ops.mass_matrix(mesh), mass_is_area)

    def laplacian_identities(L):
        scale = max(abs(L).max(), 1.0)
        assert abs(L - L.T).max() <= 1e-12 * scale
        np.testing.assert_allclose(L @ ones, 0.0, rtol=0, atol=1e-10 * scale)
    for degenerate in ("raise", "clamp"):
        L = check_operator(f"cotan_laplacian {degenerate}", lambda: ops.cotan_laplacian(mesh, degenerate=degenerate),
                           laplacian_identities)
        if degenerate == "clamp":
            assert L is not None, "clamp mode always answers"
        elif ops.degenerate_faces(mesh).size == 0:
            assert L is not None, "a mesh without degenerate faces gets its Laplacian"

    def unit_rows(N):
        np.testing.assert_allclose(np.linalg.norm(N, axis=1), 1.0, rtol=0, atol=1e-12)
    check_operator("face_normals", lambda: ops.face_normals(mesh), unit_rows)

    def unit_or_zero(N):
        length = np.linalg.norm(N, axis=1)
        used = mesh.vertex_halfedge >= 0
        np.testing.assert_allclose(length[used], 1.0, rtol=0, atol=1e-12)
        assert np.all(length[~used] == 0)
    check_operator("vertex_normals", lambda: ops.vertex_normals(mesh), unit_or_zero)

    def constant_has_no_gradient(G):
        np.testing.assert_allclose(G, 0.0, rtol=0, atol=1e-9)
    check_operator("gradient", lambda: ops.gradient(mesh, ones), constant_has_no_gradient)

    def geodesics(d):
        labels = mesh.connected_components()
        mine = labels == labels[source]
        assert d[source] == 0 and np.all(d[mine] >= -1e-12) and np.isfinite(d[mine]).all()
        assert np.all(np.isinf(d[~mine]))
    source = int(mesh.fv_indices()[0, 0])
    check_operator("HeatGeodesics", lambda: solvers.HeatGeodesics(mesh).distance(source), geodesics)

    def gauss_bonnet(defect):
        total = defect.sum() + ops.boundary_geodesic_curvature(mesh).sum()
        np.testing.assert_allclose(total, 2 * np.pi * mesh.euler_characteristic(), rtol=0, atol=1e-9)
    check_operator("angle_defect", lambda: ops.angle_defect(mesh), gauss_bonnet)

    boundary = np.flatnonzero(mesh.boundary_vertex_mask())
    if boundary.size:
        x = mesh.positions[:, 0]

        def dirichlet(u):
            np.testing.assert_array_equal(u[boundary], x[boundary])
            L = ops.cotan_laplacian(mesh)
            free = np.setdiff1d(np.arange(n), boundary)
            residual = (L @ u)[free]
            np.testing.assert_allclose(residual, 0.0, rtol=0, atol=1e-8 * max(abs(L).max(), 1.0))
        try:
            check_operator("solve_laplace", lambda: solvers.solve_laplace(mesh, values=lambda p: p[:, 0]), dirichlet)
        except ValueError as error:   # a component without boundary (or an isolated vertex): named
            assert not isinstance(error, he.MeshError) and "component" in str(error), error


def test_the_defect_lists():
    assert set(MESH_DEFECTS) <= set(DEFECTS)
    assert len(DEFECTS) == 9
