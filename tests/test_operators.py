"""Properties and identities of halfedge.operators (docs/conventions.md lists them).

Every identity is checked on random meshes (hypothesis strategies of
halfedge.testing) and on the real meshes spot and bunnyhead. The circulation
(teaching) path is checked against the vectorized one in test_circulation.py,
comparisons against libigl live in test_operators_igl.py.
"""

from __future__ import annotations

import doctest
import math

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

import halfedge as he
from halfedge import operators as ops
from halfedge import shapes
from halfedge.operators import geometry as geometry_module
from halfedge.operators import intrinsic as intrinsic_module
from halfedge.operators import laplacian as laplacian_module
from halfedge.operators import vector_calculus as vector_calculus_module
from halfedge.testing import delaunay_disks, meshes

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
FEW = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])

SEEDS = st.integers(0, 2**32 - 1)
ANY = meshes(max_points=60, relabel=True)
CLOSED = meshes("closed", max_points=40, min_angle=10, relabel=True)
FLAT = delaunay_disks(min_points=6, max_points=40, relabel=True)

# --------------------------------------------------------------- helpers


def assert_close(actual, expected, rtol=1e-12, what=""):
    """``max |actual - expected| <= rtol * max |expected|`` (entrywise relative to the scale)."""
    if sp.issparse(actual) or sp.issparse(expected):
        diff = abs(sp.csr_matrix(actual) - sp.csr_matrix(expected)).max()
        scale = abs(sp.csr_matrix(expected)).max()
    else:
        actual, expected = np.asarray(actual, float), np.asarray(expected, float)
        assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != {expected.shape}"
        diff = np.abs(actual - expected).max() if actual.size else 0.0
        scale = np.abs(expected).max() if expected.size else 0.0
    assert diff <= rtol * max(scale, 1e-300), f"{what}: max difference {diff:.3g} (scale {scale:.3g})"


def random_values(seed, shape):
    return np.random.default_rng(seed).normal(size=shape)


def edge_weights(mesh):
    cot = ops.halfedge_cotans(mesh)
    return 0.5 * (cot[0::2] + cot[1::2])


def equilateral_grid(n=6):
    """A flat parallelogram of 2 n^2 equilateral triangles, counter-clockwise seen from +z."""
    ii, jj = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="xy")
    vertices = np.stack([ii + 0.5 * jj, jj * math.sqrt(3) / 2, 0 * ii], axis=-1).reshape(-1, 3).astype(float)
    index = lambda i, j: j * (n + 1) + i  # noqa: E731
    faces = []
    for j in range(n):
        for i in range(n):
            faces.append([index(i, j), index(i + 1, j), index(i, j + 1)])
            faces.append([index(i + 1, j), index(i + 1, j + 1), index(i, j + 1)])
    return he.SurfaceMesh(vertices, faces)


def disjoint_union(a, b):
    faces = np.vstack([a.fv_indices(), b.fv_indices() + a.n_vertices])
    return he.SurfaceMesh(np.vstack([a.positions, b.positions + 10.0]), faces)


def flat_with_degenerate_face():
    """A flat strip of four triangles; face 2 = (0, 2, 1) has collinear vertices (zero area)."""
    vertices = [[0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0], [3, 1, 0]]
    return he.SurfaceMesh(vertices, [[0, 1, 3], [1, 2, 3], [0, 2, 1], [2, 4, 3]])


ALL_OPERATOR_CALLS = {
    "face_areas": lambda m: ops.face_areas(m),
    "face_normals": lambda m: ops.face_normals(m),
    "corner_angles": lambda m: ops.corner_angles(m),
    "halfedge_cotans": lambda m: ops.halfedge_cotans(m),
    "edge_cotan_weights": lambda m: ops.edge_cotan_weights(m),
    "vertex_normals": lambda m: ops.vertex_normals(m),
    "gradient": lambda m: ops.gradient(m, np.zeros(m.n_vertices)),
    "gradient_matrix": lambda m: ops.gradient_matrix(m),
    "divergence": lambda m: ops.divergence(m, np.zeros((m.n_faces, 3))),
    "divergence_matrix": lambda m: ops.divergence_matrix(m),
    "curl": lambda m: ops.curl(m, np.zeros((m.n_faces, 3))),
    "curl_matrix": lambda m: ops.curl_matrix(m),
    "rotate": lambda m: ops.rotate(m, np.zeros((m.n_faces, 3))),
    "cotan_laplacian": lambda m: ops.cotan_laplacian(m),
    "mass_matrix": lambda m: ops.mass_matrix(m),
    "laplace_beltrami": lambda m: ops.laplace_beltrami(m, np.zeros(m.n_vertices)),
}


# ======================================================= per-element geometry


@SETTINGS
@given(ANY)
def test_face_geometry_conventions(mesh):
    fv, fh = mesh.fv_indices(), mesh.fh_indices()
    x = mesh.positions
    areas, normals, angles = ops.face_areas(mesh), ops.face_normals(mesh), ops.corner_angles(mesh)
    vectors = ops.edge_vectors(mesh)
    # edge vectors: tip - tail, antisymmetric under twin, and fh[f, i] goes fv[f, i] -> fv[f, i+1]
    assert np.array_equal(vectors, x[mesh.halfedge_tip] - x[mesh.halfedge_tail])
    assert np.array_equal(vectors[mesh.halfedge_twin], -vectors)
    for i in range(3):
        assert np.array_equal(vectors[fh[:, i]], x[fv[:, (i + 1) % 3]] - x[fv[:, i]])
    # areas, unit normals orthogonal to the edges, angles summing to pi
    assert (areas > 0).all()
    assert_close(np.linalg.norm(normals, axis=1), np.ones(mesh.n_faces), 1e-14, "unit normals")
    for i in range(3):
        assert np.abs((normals * vectors[fh[:, i]]).sum(axis=1)).max() < 1e-12
    assert_close(angles.sum(axis=1), np.full(mesh.n_faces, np.pi), 1e-14, "angle sums")
    cross = np.cross(x[fv[:, 1]] - x[fv[:, 0]], x[fv[:, 2]] - x[fv[:, 0]])
    assert_close(areas, 0.5 * np.linalg.norm(cross, axis=1), 1e-14, "areas")
    # the cotangent of fh[f, i] is that of the angle at corner i + 2; boundary halfedges have 0
    cot = ops.halfedge_cotans(mesh)
    for i in range(3):
        assert_close(cot[fh[:, i]], 1 / np.tan(angles[:, (i + 2) % 3]), 1e-10, "cot vs angle")
    assert (cot[mesh.boundary_halfedge_mask()] == 0).all()


@FEW
@given(meshes("closed", max_points=60, min_angle=10))
def test_vertex_normals_point_outward_and_are_unit(mesh):
    for weighting in ("area", "angle"):
        normals = ops.vertex_normals(mesh, weighting)
        assert_close(np.linalg.norm(normals, axis=1), np.ones(mesh.n_vertices), 1e-14, weighting)
    sphere = shapes.icosphere(3)
    assert (np.sum(ops.vertex_normals(sphere) * sphere.positions, axis=1) > 0.999).all()


def test_vertex_normals_of_a_flat_grid_and_a_closed_sheet():
    assert np.allclose(ops.vertex_normals(shapes.grid(3, 3), "angle"), [0, 0, 1], rtol=0, atol=1e-15)
    # two copies of a triangle, one per side: the normals cancel at every vertex
    sheet = he.SurfaceMesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2], [0, 2, 1]])
    with pytest.raises(he.DegenerateGeometryError, match="vertex 0, 1, 2"):
        ops.vertex_normals(sheet)
    assert (ops.vertex_normals(sheet, degenerate="clamp") == 0).all()


# ============================================================ cotan Laplacian


@SETTINGS
@given(ANY)
def test_laplacian_symmetric_zero_row_sums_psd_kernel(mesh):
    L = ops.cotan_laplacian(mesh)
    assert isinstance(L, sp.csr_matrix) and L.shape == (mesh.n_vertices,) * 2
    assert abs(L - L.T).max() == 0                                    # exactly symmetric
    scale = abs(L).max()
    assert np.abs(L @ np.ones(mesh.n_vertices)).max() <= 1e-13 * scale  # rows (and columns) sum to 0
    eigenvalues = np.linalg.eigvalsh(L.toarray())
    assert eigenvalues[0] >= -1e-10 * max(scale, 1.0)
    kernel = int((eigenvalues < 1e-8 * eigenvalues[-1]).sum())
    assert kernel == mesh.n_components == 1


@FEW
@given(CLOSED, CLOSED)
def test_laplacian_kernel_dimension_is_the_number_of_components(a, b):
    mesh = disjoint_union(a, b)
    assert mesh.n_components == 2 and mesh.is_closed()
    eigenvalues = np.linalg.eigvalsh(ops.cotan_laplacian(mesh).toarray())
    assert int((eigenvalues < 1e-8 * eigenvalues[-1]).sum()) == 2


@FEW
@given(CLOSED)
def test_laplacian_structure_off_diagonal_entries_are_minus_edge_weights(mesh):
    L = ops.cotan_laplacian(mesh)
    w = edge_weights(mesh)
    assert np.array_equal(ops.edge_cotan_weights(mesh), w)            # the chain: halfedge cot -> edge weight
    ev = mesh.ev_indices()
    assert_close(np.asarray(L[ev[:, 0], ev[:, 1]]).ravel(), -w, 1e-15, "L_ij = -w_ij")
    assert L.nnz == mesh.n_halfedges + mesh.n_vertices
    assert_close(L.diagonal(), np.bincount(ev.ravel(), weights=np.repeat(w, 2), minlength=mesh.n_vertices),
                 1e-13, "L_ii = sum w")


@SETTINGS
@given(FLAT, st.floats(-3, 3), st.floats(-3, 3), st.floats(-3, 3))
def test_laplacian_of_linear_functions_vanishes_at_interior_vertices_of_flat_meshes(mesh, a, b, c):
    x = mesh.positions
    f = a * x[:, 0] + b * x[:, 1] + c
    interior = ~mesh.boundary_vertex_mask()
    L = ops.cotan_laplacian(mesh)
    scale = abs(L).max() * (abs(a) + abs(b) + abs(c) + 1)
    assert np.abs((L @ f)[interior]).max(initial=0) <= 1e-12 * scale
    assert np.abs(ops.laplace_beltrami(mesh, f)[interior]).max(initial=0) <= 1e-9 * scale


def test_laplacian_of_a_regular_fan_and_a_boundary_edge_single_cotangent():
    L = ops.cotan_laplacian(shapes.vertex_onering(6))
    w = 1 / math.sqrt(3)                      # (cot 60 + cot 60) / 2
    assert math.isclose(L[0, 1], -w, rel_tol=1e-14, abs_tol=0)
    assert math.isclose(L[0, 0], 6 * w, rel_tol=1e-14, abs_tol=0)
    assert math.isclose(L[1, 2], -w / 2, rel_tol=1e-14, abs_tol=0)   # boundary edge: one cotangent / 2


def test_laplace_beltrami_sign_and_scale_on_the_unit_sphere():
    mesh = shapes.icosphere(4)
    z = mesh.positions[:, 2]
    for kind, worst in (("voronoi", 1e-2), ("barycentric", 0.3)):
        # -Delta z = 2 z on the unit sphere: M^-1 L is positive. The barycentric areas are off at
        # the 12 valence-5 vertices (no pointwise convergence there), but right in the mean.
        lb = ops.laplace_beltrami(mesh, z, kind)
        error = lb - 2 * z
        area = ops.mass_matrix(mesh, kind).diagonal()
        assert np.abs(error).max() < worst
        assert np.sqrt((area * error ** 2).sum() / (area * (2 * z) ** 2).sum()) < 1e-2
    M = ops.mass_matrix(mesh)
    assert_close(ops.laplace_beltrami(mesh, z), (ops.cotan_laplacian(mesh) @ z) / M.diagonal(), 1e-15, "M^-1 L")


# ================================================================ mass matrix


@SETTINGS
@given(ANY)
def test_mass_matrices_sum_to_the_surface_area(mesh):
    area = ops.face_areas(mesh).sum()
    for kind in ops.MASS_KINDS:
        for method in ops.METHODS:
            M = ops.mass_matrix(mesh, kind, method=method)
            assert M.shape == (mesh.n_vertices,) * 2 and M.nnz == mesh.n_vertices
            assert (M.diagonal() > 0).all()
            assert math.isclose(M.sum(), area, rel_tol=1e-12, abs_tol=0), (kind, method)
            assert abs(M - sp.diags(M.diagonal())).max() == 0


@pytest.mark.parametrize("mesh", [shapes.icosphere(0), equilateral_grid(5)], ids=["icosahedron", "grid"])
def test_voronoi_equals_barycentric_on_equilateral_meshes(mesh):
    areas = ops.face_areas(mesh)
    assert np.ptp(areas) < 1e-12 * areas.max()
    assert_close(ops.mass_matrix(mesh, "voronoi"), ops.mass_matrix(mesh, "barycentric"), 1e-12, "M")


def test_voronoi_areas_of_an_obtuse_and_a_right_triangle():
    obtuse = he.SurfaceMesh([[0, 0, 0], [4, 0, 0], [1, 0.5, 0]], [[0, 1, 2]])   # obtuse at vertex 2
    area = 1.0
    for method in ops.METHODS:
        assert_close(ops.mass_matrix(obtuse, "voronoi", method=method).diagonal(),
                     [area / 4, area / 4, area / 2], 1e-14, "obtuse")
    right = he.SurfaceMesh([[0, 0, 0], [2, 0, 0], [0, 1, 0]], [[0, 1, 2]])      # right angle at 0
    # circumcentre at the midpoint of the hypotenuse: vertex 0 gets half, the others a quarter
    assert_close(ops.mass_matrix(right, "voronoi").diagonal(), [0.5, 0.25, 0.25], 1e-14, "right")
    acute = equilateral_grid(1)
    assert_close(ops.mass_matrix(acute, "voronoi").diagonal()[[0, 3]],
                 ops.face_areas(acute)[[0, 1]] / 3, 1e-14, "equilateral")


# ================================================== gradient, div, curl, rot


@SETTINGS
@given(ANY, st.lists(st.floats(-5, 5), min_size=4, max_size=4))
def test_gradient_of_a_linear_function_is_its_projection_onto_each_face(mesh, coefficients):
    a, b = np.array(coefficients[:3]), coefficients[3]
    f = mesh.positions @ a + b
    n = ops.face_normals(mesh)
    expected = a - (n @ a)[:, None] * n
    error = np.abs(ops.gradient(mesh, f) - expected).max()
    assert error <= 1e-11 * (np.abs(a).sum() + abs(b) + 1.0)


@SETTINGS
@given(FLAT, st.lists(st.floats(-5, 5), min_size=2, max_size=2))
def test_gradient_of_a_linear_function_on_a_flat_mesh_is_exactly_constant(mesh, coefficients):
    a = np.array([*coefficients, 0.0])
    grad = ops.gradient(mesh, mesh.positions @ a)
    assert np.abs(grad - a).max() <= 1e-12 * max(np.abs(a).max(), 1.0)


@SETTINGS
@given(ANY, SEEDS)
def test_gradient_is_tangent_and_kills_constants(mesh, seed):
    f = random_values(seed, mesh.n_vertices)
    grad = ops.gradient(mesh, f)
    n = ops.face_normals(mesh)
    assert np.abs((grad * n).sum(axis=1)).max() <= 1e-12 * max(np.abs(grad).max(), 1e-300)
    assert np.abs(ops.gradient(mesh, np.full(mesh.n_vertices, 3.5))).max() <= 1e-12 * np.abs(grad).max()
    G = ops.gradient_matrix(mesh)
    assert G.shape == (3 * mesh.n_faces, mesh.n_vertices)
    assert_close((G @ f).reshape(-1, 3), grad, 0, "G @ f")


@SETTINGS
@given(ANY, SEEDS)
def test_curl_of_a_gradient_vanishes_inside_and_telescopes_on_the_boundary(mesh, seed):
    f = random_values(seed, mesh.n_vertices)
    c = ops.curl(mesh, ops.gradient(mesh, f))
    expected = np.zeros(mesh.n_vertices)
    for v in np.flatnonzero(mesh.boundary_vertex_mask()):
        ring = list(mesh.adjacent_vertices(v))
        # faces (v, r_m, r_{m+1}) of the counter-clockwise fan: sum of f[r_{m+1}] - f[r_m]
        expected[v] = f[ring[-1]] - f[ring[0]]
    assert np.abs(c - expected).max() <= 1e-12 * np.abs(f).max() * 10


@SETTINGS
@given(ANY, SEEDS)
def test_div_is_curl_of_rot_and_curl_is_minus_div_of_rot(mesh, seed):
    U = random_values(seed, (mesh.n_faces, 3))       # not even tangent: only the tangent part counts
    rot = ops.rotate(mesh, U)
    assert_close(ops.curl(mesh, rot), ops.divergence(mesh, U), 1e-12, "div U = curl Rot U")
    assert_close(-ops.divergence(mesh, rot), ops.curl(mesh, U), 1e-12, "curl U = -div Rot U")
    n = ops.face_normals(mesh)
    tangent = U - (U * n).sum(axis=1)[:, None] * n
    assert_close(ops.rotate(mesh, rot), -tangent, 1e-12, "Rot Rot u = -u (tangent part)")
    assert np.abs((rot * n).sum(axis=1)).max() <= 1e-12 * np.abs(U).max()


def test_rotation_is_anticlockwise_seen_from_outside():
    mesh = shapes.grid(1, 1)                        # normals +z, seen from above
    assert_close(ops.rotate(mesh, [[1, 0, 0], [0, 1, 0]]), [[0, 1, 0], [-1, 0, 0]], 0, "Rot")


@SETTINGS
@given(ANY, SEEDS)
def test_minus_div_grad_is_twice_the_cotan_laplacian(mesh, seed):
    f = random_values(seed, mesh.n_vertices)
    L = ops.cotan_laplacian(mesh)
    assert_close(-ops.divergence(mesh, ops.gradient(mesh, f)), 2 * (L @ f), 1e-12, "-div grad f = 2 L f")
    G, D = ops.gradient_matrix(mesh), ops.divergence_matrix(mesh)
    assert_close(-(D @ G), 2 * L, 1e-12, "-D G = 2 L")


@SETTINGS
@given(ANY)
def test_matrix_identities_L_is_GtAG_and_D_is_minus_2_GtA(mesh):
    G = ops.gradient_matrix(mesh)
    A = sp.diags(np.repeat(ops.face_areas(mesh), 3))
    L = ops.cotan_laplacian(mesh)
    assert_close(G.T @ A @ G, L, 1e-12, "L = G^T A G")
    assert_close(ops.divergence_matrix(mesh), -2 * (G.T @ A), 1e-12, "D = -2 G^T A")
    C = ops.curl_matrix(mesh)
    interior = ~mesh.boundary_vertex_mask()
    CG = (C @ G).toarray()[interior]
    assert np.abs(CG).max(initial=0) <= 1e-12 * abs(G).max()


@FEW
@given(FLAT, SEEDS, st.booleans())
def test_divergence_of_a_gradient_is_negative_at_a_sink_and_positive_at_a_source(mesh, seed, maximum):
    w = edge_weights(mesh)
    ev = mesh.ev_indices()
    positive = np.ones(mesh.n_vertices, bool)
    positive[ev[w <= 1e-9].ravel()] = False          # vertices with a non-positive incident weight
    candidates = np.flatnonzero(positive & (mesh.vertex_degrees() > 0))
    assume(candidates.size > 0)
    v = int(candidates[seed % candidates.size])
    f = random_values(seed, mesh.n_vertices)
    ring = list(mesh.adjacent_vertices(v))
    f[v] = f[ring].max() + 1.0 if maximum else f[ring].min() - 1.0
    div = ops.divergence(mesh, ops.gradient(mesh, f))[v]
    assert (div < 0) if maximum else (div > 0)       # strict maximum: a sink; minimum: a source
    lb = ops.laplace_beltrami(mesh, f)[v]
    assert (lb > 0) if maximum else (lb < 0)          # M^-1 L = -div grad / (2 M): opposite sign


def test_several_functions_at_once():
    mesh = shapes.icosphere(1)
    f = random_values(3, (mesh.n_vertices, 4))
    U = random_values(4, (mesh.n_faces, 3, 2))
    for method in ops.METHODS:
        grad = ops.gradient(mesh, f, method=method)
        assert grad.shape == (mesh.n_faces, 3, 4)
        for k in range(4):
            assert_close(grad[:, :, k], ops.gradient(mesh, f[:, k], method=method), 1e-15, "grad column")
        lb = ops.laplace_beltrami(mesh, f, method=method)
        assert lb.shape == (mesh.n_vertices, 4)
        assert_close(lb[:, 1], ops.laplace_beltrami(mesh, f[:, 1], method=method), 1e-15, "lb column")
        for op in (ops.divergence, ops.curl):
            out = op(mesh, U, method=method)
            assert out.shape == (mesh.n_vertices, 2)
            assert_close(out[:, 1], op(mesh, U[:, :, 1], method=method), 1e-15, op.__name__)
        rot = ops.rotate(mesh, U, method=method)
        assert rot.shape == U.shape
        assert_close(rot[:, :, 0], ops.rotate(mesh, U[:, :, 0], method=method), 0, "rotate column")


def test_identities_on_real_meshes(spot, bunnyhead):
    for mesh in (spot, bunnyhead):
        x = mesh.positions
        f = np.sin(3 * x[:, 0]) + x[:, 1] * x[:, 2]
        L, G = ops.cotan_laplacian(mesh), ops.gradient_matrix(mesh)
        grad = ops.gradient(mesh, f)
        assert_close(-ops.divergence(mesh, grad), 2 * (L @ f), 1e-12, "-div grad = 2 L")
        A = sp.diags(np.repeat(ops.face_areas(mesh), 3))
        assert_close(G.T @ A @ G, L, 1e-12, "L = G^T A G")
        U = np.cos(np.arange(3 * mesh.n_faces)).reshape(-1, 3)
        assert_close(ops.curl(mesh, ops.rotate(mesh, U)), ops.divergence(mesh, U), 1e-12, "div = curl Rot")
        c = ops.curl(mesh, grad)
        boundary = mesh.boundary_vertex_mask()
        assert np.abs(c[~boundary]).max() < 1e-12 * np.abs(f).max()
        for v in np.flatnonzero(boundary):
            ring = list(mesh.adjacent_vertices(v))
            assert abs(c[v] - (f[ring[-1]] - f[ring[0]])) < 1e-12
        assert abs(L - L.T).max() == 0 and np.abs(L @ np.ones(mesh.n_vertices)).max() < 1e-12 * abs(L).max()
        for kind in ops.MASS_KINDS:
            assert math.isclose(ops.mass_matrix(mesh, kind).sum(), ops.face_areas(mesh).sum(), rel_tol=1e-12,
                                abs_tol=0)
    assert spot.is_closed() and bunnyhead.n_boundary_loops == 1


# ===================================================================== errors


POLYGON_MESHES = [shapes.cube(), shapes.grid(2, 2, quads=True)]


@pytest.mark.parametrize("name", sorted(ALL_OPERATOR_CALLS))
def test_polygon_meshes_are_rejected_with_a_pointer_to_triangulated(name):
    for mesh in POLYGON_MESHES:
        with pytest.raises(he.NotATriangleMeshError, match=r"triangulated\(\)"):
            ALL_OPERATOR_CALLS[name](mesh)
        with pytest.raises(he.NotATriangleMeshError, match="face 0 has 4 vertices"):
            ALL_OPERATOR_CALLS[name](mesh)
        ALL_OPERATOR_CALLS[name](mesh.triangulated())          # the advice works


@FEW
@given(meshes(max_points=30, polygons=True))
def test_random_polygon_meshes_are_rejected(mesh):
    assume(not mesh.is_triangle_mesh())
    for method in ops.METHODS:
        with pytest.raises(he.NotATriangleMeshError):
            ops.cotan_laplacian(mesh, method=method)
        with pytest.raises(he.NotATriangleMeshError):
            ops.gradient(mesh, np.zeros(mesh.n_vertices), method=method)
    assert ops.edge_vectors(mesh).shape == (mesh.n_halfedges, 3)    # defined for polygons


DEGENERATE_SENSITIVE = ["face_normals", "halfedge_cotans", "edge_cotan_weights", "vertex_normals", "gradient",
                        "gradient_matrix", "divergence", "divergence_matrix", "rotate", "cotan_laplacian",
                        "laplace_beltrami"]


@pytest.mark.parametrize("name", DEGENERATE_SENSITIVE)
def test_degenerate_faces_raise_naming_the_face(name):
    mesh = flat_with_degenerate_face()
    assert ops.degenerate_faces(mesh).tolist() == [2]
    with pytest.raises(he.DegenerateGeometryError, match=r"1 degenerate face .*face 2;.*degenerate='clamp'"):
        ALL_OPERATOR_CALLS[name](mesh)


def test_degenerate_faces_circulation_raises_too_and_voronoi_mass():
    mesh = flat_with_degenerate_face()
    for method in ops.METHODS:
        with pytest.raises(he.DegenerateGeometryError, match="face 2"):
            ops.cotan_laplacian(mesh, method=method)
        with pytest.raises(he.DegenerateGeometryError, match="face 2"):
            ops.mass_matrix(mesh, "voronoi", method=method)
        ops.mass_matrix(mesh, "barycentric", method=method)          # areas are always defined


def test_nearly_degenerate_and_coincident_faces_are_caught():
    # a sliver whose apex is 1e-14 above its base: cotangents of about 1e14
    sliver = he.SurfaceMesh([[0, 0, 0], [1, 0, 0], [0.5, 1e-14, 0]], [[0, 1, 2]])
    assert ops.degenerate_faces(sliver).tolist() == [0]
    thin = he.SurfaceMesh([[0, 0, 0], [1, 0, 0], [0.5, 1e-6, 0]], [[0, 1, 2]])      # fine: cot ~ 5e5
    assert ops.degenerate_faces(thin).size == 0 and np.isfinite(ops.halfedge_cotans(thin)).all()
    # two coincident vertices
    pinched = he.SurfaceMesh([[0, 0, 0], [1, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 3], [1, 2, 3]])
    assert ops.degenerate_faces(pinched).tolist() == [1]
    with pytest.raises(he.DegenerateGeometryError, match="face 1"):
        ops.gradient_matrix(pinched)


def test_clamped_operators_are_finite_and_keep_their_identities():
    for mesh in (flat_with_degenerate_face(),
                 he.SurfaceMesh([[0, 0, 0], [1, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 3], [1, 2, 3]]),
                 he.SurfaceMesh([[0, 0, 0], [0, 0, 0], [0, 0, 0], [0, 1, 0]], [[0, 1, 2], [1, 0, 3]])):
        for method in ops.METHODS:
            L = ops.cotan_laplacian(mesh, method=method, degenerate="clamp")
            assert np.isfinite(L.data).all() and abs(L - L.T).max() == 0
            assert np.abs(L @ np.ones(mesh.n_vertices)).max() <= 1e-12 * abs(L).max()
            assert abs(L).max() <= 4 / ops.DEGENERACY_TOLERANCE
            M = ops.mass_matrix(mesh, "voronoi", method=method, degenerate="clamp")
            assert math.isclose(M.sum(), ops.face_areas(mesh).sum(), rel_tol=1e-12, abs_tol=1e-300)
            G = ops.gradient_matrix(mesh, method=method, degenerate="clamp")
            assert np.isfinite(G.data).all()
            f = np.arange(mesh.n_vertices, dtype=float)
            grad = ops.gradient(mesh, f, method=method, degenerate="clamp")
            assert np.isfinite(ops.divergence(mesh, grad, method=method, degenerate="clamp")).all()
            assert np.isfinite(ops.laplace_beltrami(mesh, f, method=method, degenerate="clamp")).all()
            normals = ops.face_normals(mesh, degenerate="clamp")
            assert np.isfinite(normals).all() and (np.linalg.norm(normals, axis=1) <= 1 + 1e-15).all()
        for name, call in [("L", lambda m: ops.cotan_laplacian(mesh, method=m, degenerate="clamp")),
                           ("G", lambda m: ops.gradient_matrix(mesh, method=m, degenerate="clamp")),
                           ("M", lambda m: ops.mass_matrix(mesh, "voronoi", method=m, degenerate="clamp"))]:
            assert_close(call("circulation"), call("vectorized"), 1e-12, name)


def test_bad_shapes_of_f_and_U_say_the_expected_shape():
    mesh = shapes.icosphere(0)
    V, F = mesh.n_vertices, mesh.n_faces
    for call in (ops.gradient, ops.laplace_beltrami):
        for bad in (np.zeros(V + 1), np.zeros((V, 2, 2)), np.zeros((1, V)), "abc", np.zeros(V, complex)):
            with pytest.raises(he.MeshError, match=rf"\(V,\) or \(V, k\) with V = {V}"):
                call(mesh, bad)
    for call in (ops.divergence, ops.curl, ops.rotate):
        for bad in (np.zeros((F, 2)), np.zeros(3 * F), np.zeros((F + 1, 3)), np.zeros((F, 3, 1, 1))):
            with pytest.raises(he.MeshError, match=rf"\(F, 3\) or \(F, 3, k\) with F = {F}"):
                call(mesh, bad)


def test_bad_options_are_value_errors():
    mesh = shapes.icosphere(0)
    with pytest.raises(ValueError, match="method must be one of"):
        ops.cotan_laplacian(mesh, method="loops")
    with pytest.raises(ValueError, match="kind must be one of"):
        ops.mass_matrix(mesh, "lumped")
    with pytest.raises(ValueError, match="degenerate must be one of"):
        ops.gradient_matrix(mesh, degenerate="ignore")
    with pytest.raises(ValueError, match="weighting"):
        ops.vertex_normals(mesh, "uniform")


# ============================================================ caching, misc


def test_results_are_cached_read_only_and_never_stale():
    mesh = shapes.icosphere(2)
    areas = ops.face_areas(mesh)
    assert ops.face_areas(mesh) is areas and not areas.flags.writeable
    with pytest.raises(ValueError):
        areas[0] = 1.0
    L1, L2 = ops.cotan_laplacian(mesh), ops.cotan_laplacian(mesh)
    assert L1 is not L2 and np.shares_memory(L1.data, L2.data)
    with pytest.raises(ValueError, match="read-only"):
        L1[0, 0] = 5.0
    copy = L1.copy()
    copy[0, 0] = 5.0                                    # a copy can be modified
    assert L2[0, 0] != 5.0
    bigger = mesh.with_positions(2 * mesh.positions)   # moving vertices makes a new mesh
    assert_close(ops.face_areas(bigger), 4 * areas, 1e-15, "areas scale")
    assert_close(ops.mass_matrix(bigger), 4 * ops.mass_matrix(mesh), 1e-15, "mass scales")
    assert_close(ops.cotan_laplacian(bigger), L1, 1e-13, "L is scale invariant")
    assert_close(ops.gradient_matrix(bigger), ops.gradient_matrix(mesh) / 2, 1e-13, "G scales")


def test_isolated_vertices_get_zero_rows_and_zero_values():
    mesh = he.SurfaceMesh([[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5]], [[0, 1, 2]])
    f = np.array([1.0, 2.0, 4.0, 8.0])
    for method in ops.METHODS:
        L = ops.cotan_laplacian(mesh, method=method)
        assert (L.toarray()[3] == 0).all() and L.nnz == mesh.n_halfedges + mesh.n_vertices
        assert ops.mass_matrix(mesh, method=method).diagonal()[3] == 0
        assert ops.laplace_beltrami(mesh, f, method=method)[3] == 0
        assert ops.divergence(mesh, ops.gradient(mesh, f), method=method)[3] == 0
    assert (ops.vertex_normals(mesh)[3] == 0).all()
    eigenvalues = np.linalg.eigvalsh(L.toarray())
    assert int((eigenvalues < 1e-10).sum()) == mesh.n_components == 2


def test_a_mesh_without_faces_and_zero_functions_give_empty_results_of_the_right_shape():
    mesh = he.SurfaceMesh(np.zeros((2, 3)), np.zeros((0, 3), dtype=int))
    for method in ops.METHODS:
        assert ops.cotan_laplacian(mesh, method=method).nnz == 2          # the zero diagonal
        assert ops.gradient_matrix(mesh, method=method).shape == (0, 2)
        assert ops.divergence_matrix(mesh, method=method).shape == (2, 0)
        assert ops.gradient(mesh, np.ones(2), method=method).shape == (0, 3)
        assert ops.rotate(mesh, np.zeros((0, 3)), method=method).shape == (0, 3)
        assert ops.curl(mesh, np.zeros((0, 3, 2)), method=method).shape == (2, 2)
        assert (ops.laplace_beltrami(mesh, np.ones(2), method=method) == 0).all()
    sphere = shapes.icosphere(0)
    for method in ops.METHODS:
        assert ops.gradient(sphere, np.zeros((12, 0)), method=method).shape == (20, 3, 0)
        assert ops.divergence(sphere, np.zeros((20, 3, 0)), method=method).shape == (12, 0)


@pytest.mark.parametrize("module", [ops, geometry_module, vector_calculus_module, laplacian_module, intrinsic_module],
                         ids=lambda m: m.__name__)
def test_docstring_examples(module):
    result = doctest.testmod(module, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0 and result.attempted > 0


def test_every_public_operator_has_a_numpydoc_docstring():
    for name in ops.__all__:
        obj = getattr(ops, name)
        doc = obj.__doc__ or ""
        if isinstance(obj, type):           # result types: their fields are documented
            assert "Attributes" in doc and "Examples" in doc, name
        elif callable(obj):
            assert "Parameters" in doc and "Returns" in doc and "Examples" in doc, name
