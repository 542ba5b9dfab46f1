"""The polygon operators (de Goes, Butts and Desbrun 2020): halfedge.operators.polygon and circulation row P.

What is checked (docs/conventions.md, section 10):

* on triangle meshes every polygon operator equals the practical's cotan
  operator (Laplacian, barycentric mass, gradient, divergence, curl,
  rotation) to 1e-12 relative;
* circulation and vectorized paths agree (same values, same pattern);
* linear precision on planar quad grids with perturbed interior vertices:
  ``L x = 0`` at interior vertices to 1e-12, the gradient of a linear
  function is exact;
* ``L`` symmetric positive semi-definite, constants its kernel (quad torus,
  quad sphere, mixed and non-planar meshes);
* the practical's identities: ``div U = curl Rot U``, ``curl U = -div Rot U``,
  ``curl grad = 0`` inside (triangles and quads), ``-D G = 2 L`` without
  stabilization, mass sums to the area;
* bad input: a face repeating a vertex, a zero-area polygon: errors naming the face.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from hypothesis import given, settings
from hypothesis import strategies as st

import halfedge as he
from halfedge import DegenerateGeometryError, SurfaceMesh, shapes
from halfedge import operators as ops
from halfedge.operators import circulation
from halfedge.testing import meshes, perturbed_quad_grids

from conftest import require_package

FAST = settings(max_examples=15, deadline=None)


def rel(A, B) -> float:
    """max |A - B| / max |B| for arrays or sparse matrices."""
    A = A.toarray() if sp.issparse(A) else np.asarray(A)
    B = B.toarray() if sp.issparse(B) else np.asarray(B)
    scale = max(float(np.abs(B).max()) if B.size else 0.0, 1e-300)
    return float(np.abs(A - B).max()) / scale if A.size else 0.0


def same_pattern(A, B) -> bool:
    A, B = sp.csr_matrix(A), sp.csr_matrix(B)
    return np.array_equal(A.indptr, B.indptr) and np.array_equal(A.indices, B.indices)


def interior(mesh) -> np.ndarray:
    return ~np.asarray(mesh.boundary_vertex_mask())


def nonplanar_torus():
    """A quad torus with its vertices pushed off their cells' planes."""
    mesh = shapes.torus(10, 6, quads=True)
    rng = np.random.default_rng(3)
    return mesh.with_positions(mesh.positions + rng.normal(scale=0.03, size=mesh.positions.shape))


POLYGON_MESHES = {
    "cube": shapes.cube,
    "quad_torus": lambda: shapes.torus(8, 6, quads=True),
    "nonplanar_torus": nonplanar_torus,
    "quad_sphere": lambda: shapes.quad_sphere(3),
    "polygon_disk": lambda: shapes.polygon_disk(5),
    "nonplanar_polygon_disk": lambda: shapes.polygon_disk(6, height=0.4),
    "quad_grid": lambda: shapes.grid(3, 2, quads=True),
    "quad_grid_with_holes": lambda: shapes.grid_with_holes(7, 6, holes=((1, 1, 3, 3), (4, 2, 6, 5))),
}


@pytest.fixture(params=sorted(POLYGON_MESHES))
def polygon_mesh(request):
    return POLYGON_MESHES[request.param]()


# ------------------------------------------------------------------ geometry
def test_per_polygon_geometry_equals_the_circulation(polygon_mesh):
    mesh = polygon_mesh
    x = mesh.positions
    for f in range(mesh.n_faces):
        corners = list(mesh.face_vertices(f))
        assert np.allclose(tuple(circulation.polygon_vector_area(mesh, f)), ops.polygon_vector_areas(mesh)[f],
                           rtol=1e-12, atol=1e-15)
        assert np.allclose(tuple(circulation.polygon_centroid(mesh, f)), x[corners].mean(axis=0),
                           rtol=1e-12, atol=1e-15)
        assert np.allclose(ops.polygon_centroids(mesh)[f], x[corners].mean(axis=0), rtol=1e-12, atol=1e-15)
        area, n = circulation.polygon_area_and_normal(mesh, f)
        assert np.isclose(area, ops.polygon_areas(mesh)[f], rtol=1e-12, atol=0)
        assert np.allclose(tuple(n), ops.polygon_normals(mesh)[f], rtol=1e-12, atol=1e-15)
        d = len(corners)
        E = ops.polygon_edge_vectors(mesh)[f]
        assert np.allclose(E[:d], [tuple(circulation.halfedge_vector(mesh, h)) for h in mesh.face_halfedges(f)],
                           rtol=0, atol=1e-15)
        assert not E[d:].any()
        # the vector area is origin-independent: 1/2 sum x_i x x_{i+1}
        shoelace = 0.5 * np.cross(x[corners], x[np.roll(corners, -1)]).sum(axis=0)
        assert np.allclose(ops.polygon_vector_areas(mesh)[f], shoelace, rtol=1e-10, atol=1e-12)


def test_degree_groups_cover_every_face_once():
    mesh = shapes.polygon_disk(5)
    groups = ops.polygon_degree_groups(mesh)
    assert [d for d, *_ in groups] == [3, 4, 5]
    faces = np.concatenate([g[1] for g in groups])
    assert sorted(faces.tolist()) == list(range(mesh.n_faces))
    fv, fh = mesh.fv_indices(), mesh.fh_indices()
    for d, fs, corners, halfedges in groups:
        assert np.array_equal(corners, fv[fs, :d]) and np.array_equal(halfedges, fh[fs, :d])
        assert not corners.flags.writeable


def test_quad_sphere_is_a_closed_outward_sphere():
    for n in (1, 2, 5):
        mesh = shapes.quad_sphere(n, radius=2.0)
        mesh.validate()
        assert (mesh.n_vertices, mesh.n_edges, mesh.n_faces) == (6 * n * n + 2, 12 * n * n, 6 * n * n)
        assert mesh.is_closed() and mesh.euler_characteristic() == 2
        assert np.allclose(np.linalg.norm(mesh.positions, axis=1), 2.0, rtol=1e-12, atol=0)
        outward = np.einsum("ij,ij->i", ops.polygon_normals(mesh), ops.polygon_centroids(mesh))
        assert (outward > 0).all()


def test_polygon_disk_counts_and_orientation():
    mesh = shapes.polygon_disk(5)
    mesh.validate()
    assert (mesh.n_vertices, mesh.n_faces, mesh.n_boundary_loops) == (15, 11, 1)
    assert np.allclose(ops.polygon_normals(mesh), [0.0, 0.0, 1.0], rtol=0, atol=1e-15)


# ------------------------------------------------------------------ triangles: the cotan operators
@FAST
@given(meshes(kind="any", max_points=40, min_angle=5.0, relabel=True))
def test_on_triangle_meshes_the_polygon_operators_are_the_cotan_ones(mesh):
    assert rel(ops.polygon_laplacian(mesh, stabilization=1.0), ops.cotan_laplacian(mesh)) < 1e-12
    assert rel(ops.polygon_laplacian(mesh, stabilization=0.0), ops.cotan_laplacian(mesh)) < 1e-12
    assert rel(ops.polygon_mass_matrix(mesh), ops.mass_matrix(mesh, "barycentric")) < 1e-12
    assert rel(ops.polygon_gradient_matrix(mesh), ops.gradient_matrix(mesh)) < 1e-12
    assert rel(ops.polygon_divergence_matrix(mesh), ops.divergence_matrix(mesh)) < 1e-12
    assert rel(ops.polygon_curl_matrix(mesh), ops.curl_matrix(mesh)) < 1e-12
    assert rel(ops.polygon_areas(mesh), ops.face_areas(mesh)) < 1e-12
    assert rel(ops.polygon_normals(mesh), ops.face_normals(mesh)) < 1e-12
    U = np.random.default_rng(0).normal(size=(mesh.n_faces, 3))
    assert rel(ops.polygon_rotate(mesh, U), ops.rotate(mesh, U)) < 1e-12
    # the same stored pattern as the cotan Laplacian: one entry per halfedge plus the diagonal
    assert same_pattern(ops.polygon_laplacian(mesh), ops.cotan_laplacian(mesh))


# ------------------------------------------------------------------ the two paths
def test_circulation_equals_vectorized(polygon_mesh):
    mesh = polygon_mesh
    for name, kwargs in (("polygon_laplacian", {"stabilization": 1.0}), ("polygon_laplacian", {"stabilization": 0.3}),
                         ("polygon_mass_matrix", {}), ("polygon_gradient_matrix", {}),
                         ("polygon_divergence_matrix", {}), ("polygon_curl_matrix", {})):
        A = getattr(ops, name)(mesh, method="vectorized", **kwargs)
        B = getattr(ops, name)(mesh, method="circulation", **kwargs)
        assert rel(B, A) < 1e-12, name
        assert same_pattern(A, B), name
    rng = np.random.default_rng(1)
    f, U = rng.normal(size=(mesh.n_vertices, 2)), rng.normal(size=(mesh.n_faces, 3))
    assert rel(ops.polygon_gradient(mesh, f, method="circulation"), ops.polygon_gradient(mesh, f)) < 1e-12
    for name in ("polygon_divergence", "polygon_curl", "polygon_rotate"):
        assert rel(getattr(ops, name)(mesh, U, method="circulation"), getattr(ops, name)(mesh, U)) < 1e-12, name


@FAST
@given(meshes(kind="any", max_points=40, min_angle=5.0, relabel=True, polygons=True))
def test_circulation_equals_vectorized_on_random_polygon_meshes(mesh):
    # disks, spheres, tori and meshes with several holes, some triangle pairs merged into quads
    assert rel(ops.polygon_laplacian(mesh, method="circulation"), ops.polygon_laplacian(mesh)) < 1e-12
    L = ops.polygon_laplacian(mesh)
    assert abs(L - L.T).max() == 0.0 and np.abs(L @ np.ones(mesh.n_vertices)).max() < 1e-12 * np.abs(L).max()
    assert rel(ops.polygon_gradient_matrix(mesh, method="circulation"), ops.polygon_gradient_matrix(mesh)) < 1e-12
    assert rel(ops.polygon_mass_matrix(mesh, method="circulation"), ops.polygon_mass_matrix(mesh)) < 1e-12


def test_the_element_matrix_is_the_sum_of_the_two_energies():
    mesh = shapes.polygon_disk(5, height=0.3)
    u = np.random.default_rng(2).normal(size=mesh.n_vertices)
    for f in range(mesh.n_faces):
        corners, K = circulation.polygon_laplacian_element(mesh, f, 2.0)
        g = ops.polygon_gradient(mesh, u)[f]
        area = ops.polygon_areas(mesh)[f]
        E = ops.polygon_edge_vectors(mesh)[f, :len(corners)]
        residual = (u[np.roll(corners, -1)] - u[corners]) - E @ g
        energy = area * g @ g + 2.0 * residual @ residual
        assert np.isclose(u[corners] @ np.asarray(K) @ u[corners], energy, rtol=1e-12, atol=1e-14)


# ------------------------------------------------------------------ linear precision
@FAST
@given(perturbed_quad_grids(relabel=True), st.sampled_from([0.0, 1.0, 3.0]))
def test_linear_precision_on_perturbed_planar_quad_grids(mesh, stabilization):
    L = ops.polygon_laplacian(mesh, stabilization=stabilization)
    x = mesh.positions
    inside = interior(mesh)
    scale = np.abs(L).max() * np.abs(x).max()
    for a in (x[:, 0], x[:, 1], x[:, 2], x @ [0.3, -1.2, 2.0] + 5.0):
        assert np.abs((L @ a)[inside]).max() <= 1e-12 * scale
    # the gradient of a linear function is exact: a projected on the (common) plane
    normal = ops.polygon_normals(mesh)[0]
    a = np.array([0.3, -1.2, 2.0])
    tangent = a - (a @ normal) * normal
    assert np.allclose(ops.polygon_gradient(mesh, x @ a), tangent, rtol=0, atol=1e-12 * np.abs(a).max())


@FAST
@given(meshes(kind="disk", min_points=8, max_points=50, min_angle=5.0, relabel=True, polygons=True),
       st.sampled_from([0.0, 1.0]))
def test_linear_precision_on_random_planar_polygon_disks(mesh, stabilization):
    # Delaunay disks with adjacent triangles merged into convex quads: planar, mixed triangles and quads
    L = ops.polygon_laplacian(mesh, stabilization=stabilization)
    x = mesh.positions
    scale = np.abs(L).max() * np.abs(x).max()
    inside = interior(mesh)
    for a in (x[:, 0], x[:, 1], x @ [0.7, -0.4, 0.0] + 1.0):
        assert np.all(np.abs((L @ a)[inside]) <= 1e-12 * scale)


def test_linear_precision_fails_off_the_plane_only_through_the_geometry():
    # the same L on a non-planar mesh does not reproduce linear functions: the test above is not vacuous
    mesh = shapes.polygon_disk(5, height=0.4)
    L = ops.polygon_laplacian(mesh)
    assert np.abs((L @ mesh.positions[:, 0])[interior(mesh)]).max() > 1e-3
    flat = shapes.polygon_disk(5)
    L = ops.polygon_laplacian(flat)
    for a in flat.positions.T[:2]:
        assert np.abs((L @ a)[interior(flat)]).max() < 1e-12 * np.abs(L).max()


# ------------------------------------------------------------------ symmetric PSD, constants in the kernel
@pytest.mark.parametrize("name", ["quad_torus", "nonplanar_torus", "quad_sphere", "nonplanar_polygon_disk"])
def test_laplacian_is_symmetric_psd_with_constant_kernel(name):
    mesh = POLYGON_MESHES[name]()
    L = ops.polygon_laplacian(mesh, stabilization=1.0)
    assert abs(L - L.T).max() == 0.0
    assert np.abs(L @ np.ones(mesh.n_vertices)).max() < 1e-12 * np.abs(L).max()
    eig = np.linalg.eigvalsh(L.toarray())
    assert eig[0] >= -1e-10 * eig[-1]
    assert eig[1] > 1e-6 * eig[-1]                     # one component: the constants and nothing else
    # without stabilization the kernel of a quad mesh is larger (the checkerboard (-1)^(i+j) on an even grid)
    if name == "quad_torus":
        eig0 = np.linalg.eigvalsh(ops.polygon_laplacian(mesh, stabilization=0.0).toarray())
        assert eig0[1] < 1e-10 * eig0[-1]


def test_psd_on_a_larger_quad_torus_by_lanczos():
    mesh = shapes.torus(40, 20, quads=True)
    L = ops.polygon_laplacian(mesh)
    small = spla.eigsh(L + 1e-8 * sp.eye(mesh.n_vertices), k=2, sigma=0, which="LM", return_eigenvectors=False)
    small = np.sort(small) - 1e-8
    assert abs(small[0]) < 1e-9 and small[1] > 1e-4


# ------------------------------------------------------------------ the practical's identities
def test_identities_of_the_practical(polygon_mesh):
    mesh = polygon_mesh
    rng = np.random.default_rng(4)
    U = rng.normal(size=(mesh.n_faces, 3))
    f = np.sin(2 * mesh.positions[:, 0]) + mesh.positions[:, 1] * mesh.positions[:, 2]
    div, curl, rot = ops.polygon_divergence, ops.polygon_curl, ops.polygon_rotate
    scale = np.abs(U).max() * np.abs(mesh.positions).max()
    assert np.allclose(div(mesh, U), curl(mesh, rot(mesh, U)), rtol=0, atol=1e-12 * scale)
    assert np.allclose(curl(mesh, U), -div(mesh, rot(mesh, U)), rtol=0, atol=1e-12 * scale)
    G, D = ops.polygon_gradient_matrix(mesh), ops.polygon_divergence_matrix(mesh)
    assert rel(-D @ G, 2 * ops.polygon_laplacian(mesh, stabilization=0.0)) < 1e-12
    assert np.abs(G @ np.ones(mesh.n_vertices)).max() < 1e-12 * np.abs(G).max()
    g = ops.polygon_gradient(mesh, f)
    assert np.abs(np.einsum("ij,ij->i", g, ops.polygon_normals(mesh))).max() < 1e-12 * np.abs(g).max()
    if set(mesh.face_sizes().tolist()) <= {3, 4}:                   # curl grad = 0 inside, triangles and quads
        assert np.abs(curl(mesh, g)[interior(mesh)]).max() < 1e-12 * np.abs(g).max() * np.abs(mesh.positions).max()
    area = ops.polygon_areas(mesh).sum()
    assert np.isclose(ops.polygon_mass_matrix(mesh).diagonal().sum(), area, rtol=1e-12, atol=0)


def test_sources_and_sinks_have_the_practical_sign():
    mesh = shapes.grid(4, 4, quads=True)
    centre = int(np.argmin(np.linalg.norm(mesh.positions - [0.5, 0.5, 0.0], axis=1)))
    f = np.sum((mesh.positions - mesh.positions[centre]) ** 2, axis=1)          # minimum: a source
    assert ops.polygon_divergence(mesh, ops.polygon_gradient(mesh, f))[centre] > 0
    assert ops.polygon_divergence(mesh, ops.polygon_gradient(mesh, -f))[centre] < 0


def test_rotation_is_anticlockwise_seen_from_outside():
    mesh = shapes.cube()
    U = np.cross(ops.polygon_normals(mesh), [1.0, 2.0, 3.0])
    R = ops.polygon_rotate(mesh, U)
    assert np.allclose(np.einsum("ij,ij->i", np.cross(U, R), ops.polygon_normals(mesh)),
                       np.einsum("ij,ij->i", U, U), rtol=1e-12, atol=1e-12)


# ------------------------------------------------------------------ bad input
def test_a_face_repeating_a_vertex_is_refused_naming_it():
    with pytest.raises(he.DegenerateFaceError, match="face 1 repeats a vertex"):
        SurfaceMesh(np.eye(3).tolist() + [[1.0, 1.0, 0.0]], [[0, 1, 2], [1, 3, 2, 3]])


def test_a_zero_area_polygon_raises_naming_it():
    # quad 1 has its four vertices on the line x = 1: zero vector area
    V = [[0.0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [1, -1, 0], [1, -2, 0]]
    mesh = SurfaceMesh(V, [[0, 1, 2, 3], [2, 1, 4, 5]])
    assert ops.degenerate_polygons(mesh).tolist() == [1]
    for name in ("polygon_laplacian", "polygon_gradient_matrix", "polygon_divergence_matrix", "polygon_normals"):
        with pytest.raises(DegenerateGeometryError, match=r"face 1\b"):
            getattr(ops, name)(mesh)
    with pytest.raises(DegenerateGeometryError, match=r"face 1 \(vertices \[2, 1, 4, 5\]\)"):
        circulation.polygon_laplacian(mesh)
    assert ops.polygon_mass_matrix(mesh).diagonal().sum() == pytest.approx(1.0, rel=1e-12, abs=0)  # never raises


def test_a_bowtie_quad_whose_halves_cancel_is_degenerate():
    mesh = SurfaceMesh([[0.0, 0, 0], [1, 1, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2, 3]])
    assert ops.degenerate_polygons(mesh).tolist() == [0]
    with pytest.raises(DegenerateGeometryError, match="face 0"):
        ops.polygon_laplacian(mesh)


def test_bad_options_and_shapes():
    mesh = shapes.cube()
    for bad in (-1.0, float("nan"), "x"):
        with pytest.raises(ValueError, match="stabilization"):
            ops.polygon_laplacian(mesh, stabilization=bad)
    with pytest.raises(ValueError, match="method"):
        ops.polygon_laplacian(mesh, method="loops")
    with pytest.raises(he.MeshError, match=r"shape \(F, 3\)"):
        ops.polygon_divergence(mesh, np.zeros((5, 3)))
    with pytest.raises(he.MeshError, match=r"shape \(V,\)"):
        ops.polygon_gradient(mesh, np.zeros(3))


def test_results_are_cached_and_read_only():
    mesh = shapes.quad_sphere(2)
    L1, L2 = ops.polygon_laplacian(mesh), ops.polygon_laplacian(mesh)
    assert L1 is not L2 and np.shares_memory(L1.data, L2.data)
    with pytest.raises(ValueError):
        L1.data[0] = 1.0
    assert not ops.polygon_areas(mesh).flags.writeable
    moved = mesh.with_positions(2 * mesh.positions)
    assert np.isclose(ops.polygon_areas(moved).sum(), 4 * ops.polygon_areas(mesh).sum(), rtol=1e-12, atol=0)


# ------------------------------------------------------------------ the virtual refinement (Bunge et al. 2020)
VR = {"kind": "virtual_refinement"}


@FAST
@given(meshes(kind="any", max_points=30, min_angle=5.0, relabel=True))
def test_virtual_refinement_is_the_cotan_laplacian_on_triangles(mesh):
    assert rel(ops.polygon_laplacian(mesh, **VR), ops.cotan_laplacian(mesh)) < 1e-12
    w = ops.virtual_vertex_weights(mesh)          # a triangle's virtual vertex: its centroid
    assert np.allclose(w, 1.0 / 3.0, rtol=0, atol=1e-12)


def test_virtual_refinement_paths_agree_and_are_psd(polygon_mesh):
    mesh = polygon_mesh
    A = ops.polygon_laplacian(mesh, method="vectorized", **VR)
    B = ops.polygon_laplacian(mesh, method="circulation", **VR)
    assert rel(B, A) < 1e-12 and same_pattern(A, B)
    assert abs(A - A.T).max() == 0.0
    assert np.abs(A @ np.ones(mesh.n_vertices)).max() < 1e-12 * np.abs(A).max()
    eig = np.linalg.eigvalsh(A.toarray())
    assert eig[0] >= -1e-10 * eig[-1] and eig[1] > 1e-6 * eig[-1]
    w = ops.virtual_vertex_weights(mesh)
    assert np.allclose(w.sum(axis=1), 1.0, rtol=0, atol=1e-12)
    for f in range(mesh.n_faces):
        d = len(list(mesh.face_vertices(f)))
        weights, p = circulation.polygon_virtual_vertex(mesh, f)
        assert np.allclose(weights, w[f, :d], rtol=0, atol=1e-12)
        assert np.allclose(tuple(p), w[f, :d] @ mesh.positions[mesh.fv_indices()[f, :d]], rtol=0, atol=1e-12)


def test_the_virtual_vertex_minimizes_the_squared_fan_areas():
    mesh = shapes.polygon_disk(6, height=0.4)
    rng = np.random.default_rng(6)
    for f in range(mesh.n_faces):
        X = mesh.positions[list(mesh.face_vertices(f))]
        p = ops.virtual_vertex_weights(mesh)[f, :len(X)] @ X

        def energy(q):
            return float((np.linalg.norm(np.cross(X - q, np.roll(X, -1, axis=0) - q), axis=1) ** 2).sum())
        for _ in range(5):
            assert energy(p) <= energy(p + 1e-3 * rng.normal(size=3))


@FAST
@given(perturbed_quad_grids(relabel=True))
def test_virtual_refinement_linear_precision_on_perturbed_quad_grids(mesh):
    L = ops.polygon_laplacian(mesh, **VR)
    x = mesh.positions
    scale = np.abs(L).max() * np.abs(x).max()
    for a in (x[:, 0], x[:, 1], x @ [0.3, -1.2, 2.0] + 5.0):
        assert np.abs((L @ a)[interior(mesh)]).max() <= 1e-12 * scale


def test_virtual_refinement_options():
    with pytest.raises(ValueError, match="kind must be one of"):
        ops.polygon_laplacian(shapes.cube(), kind="bunge")
    assert ops.POLYGON_LAPLACIANS == ("de_goes", "virtual_refinement")
    # the stabilization does not enter the virtual refinement
    assert rel(ops.polygon_laplacian(shapes.cube(), stabilization=5.0, **VR), ops.polygon_laplacian(shapes.cube(), **VR)) == 0


# ------------------------------------------------------------------ solvers on polygon meshes
def test_heat_geodesics_on_polygon_meshes_use_the_polygon_operators():
    from halfedge.solvers import HeatGeodesics
    mesh = shapes.quad_sphere(12)
    solver = HeatGeodesics(mesh)
    assert solver.intrinsic_delaunay is False and solver.polygon
    s = int(np.argmax(mesh.positions[:, 2]))                # the centre of the cube face z = +1
    d = solver.distance(s)
    exact = np.arccos(np.clip(mesh.positions @ mesh.positions[s], -1.0, 1.0))      # great-circle distance
    assert d[s] == 0.0 and np.abs(d - exact).mean() < 0.07 * exact.mean()          # 5.2% measured
    with pytest.raises(he.NotATriangleMeshError, match="intrinsic_delaunay=False"):
        HeatGeodesics(mesh, intrinsic_delaunay=True)
    with pytest.raises(he.MeshError, match="lumped"):
        HeatGeodesics(mesh, mass="voronoi")
    with pytest.raises(ValueError, match="needs a triangle"):
        solver.distance((0, (0.2, 0.3, 0.5)))
    for bad in (-1.0, 0.0):
        with pytest.raises(ValueError, match="stabilization"):
            HeatGeodesics(mesh, stabilization=bad)
    # the stabilization reaches the polygon Laplacian: 0.3 is more accurate on this sphere (docs/heat-method.md)
    d3 = HeatGeodesics(mesh, stabilization=0.3).distance(s)
    assert np.abs(d3 - exact).mean() < 0.5 * np.abs(d - exact).mean()
    # on a triangle mesh nothing changes: the default is still the intrinsic Delaunay triangulation
    assert HeatGeodesics(shapes.icosphere(1)).intrinsic_delaunay is True


def test_heat_geodesics_equal_potpourri3d_polygon_solver():
    pp3d = require_package("potpourri3d", "test", "the polygon heat method is compared with potpourri3d's")
    from halfedge.modeling import catmull_clark
    from halfedge.solvers import HeatGeodesics
    mesh = catmull_clark(shapes.polygon_disk(6, height=0.4), 2)
    mesh = mesh.with_positions(mesh.positions + np.random.default_rng(1).normal(scale=0.02, size=mesh.positions.shape))
    faces = [list(mesh.face_vertices(f)) for f in range(mesh.n_faces)]
    theirs = pp3d.PolygonMeshHeatSolver(np.asarray(mesh.positions), faces).compute_distance(np.array([3]))
    ours = HeatGeodesics(mesh).distance(3)
    assert np.allclose(ours, theirs - theirs[3], rtol=0, atol=1e-10 * theirs.max())


def test_grid_with_holes_counts_and_errors():
    mesh = shapes.grid_with_holes()
    assert (mesh.n_vertices, mesh.n_faces, mesh.n_boundary_loops, mesh.euler_characteristic()) == (161, 126, 3, -1)
    assert set(mesh.face_sizes().tolist()) == {4} and mesh.validate() is None
    assert np.allclose(ops.polygon_vector_areas(mesh)[:, 2].sum(), 1.0 - 18 / 144, rtol=0, atol=1e-12)
    triangles = shapes.grid_with_holes(quads=False)
    assert triangles.is_triangle_mesh() and triangles.n_faces == 2 * mesh.n_faces
    assert np.array_equal(triangles.positions, mesh.positions)
    for holes, words in ((((0, 2, 3, 3),), "inside"), (((2, 2, 2, 5),), "empty"),
                         (((2, 2, 5, 5), (5, 5, 8, 8)), "touch")):        # corner to corner: a bowtie vertex
        with pytest.raises(ValueError, match=words):
            shapes.grid_with_holes(holes=holes)


def test_linear_precision_and_geodesics_on_a_quad_grid_with_holes():
    """Several boundary loops: L x = 0 inside with perturbed interior vertices; heat = potpourri3d's."""
    mesh = shapes.grid_with_holes()
    inside = interior(mesh)
    rng = np.random.default_rng(4)
    x = np.array(mesh.positions)
    x[inside, :2] += rng.uniform(-0.02, 0.02, size=(inside.sum(), 2))
    mesh = mesh.with_positions(x)
    L = ops.polygon_laplacian(mesh)
    scale = np.abs(L).max() * np.abs(x).max()
    for a in (x[:, 0], x[:, 1], x @ [0.3, -1.2, 0.0] + 5.0):
        assert np.abs((L @ a)[inside]).max() <= 1e-12 * scale
    assert np.abs((L @ x[:, 0])[~inside]).max() > 1e-3 * scale      # the boundary rows are not zero
    pp3d = require_package("potpourri3d", "test", "the polygon heat method is compared with potpourri3d's")
    from halfedge.solvers import HeatGeodesics
    faces = [list(mesh.face_vertices(f)) for f in range(mesh.n_faces)]
    theirs = pp3d.PolygonMeshHeatSolver(x, faces).compute_distance(np.array([0]))
    ours = HeatGeodesics(mesh).distance(0)
    assert np.allclose(ours, theirs - theirs[0], rtol=0, atol=1e-10 * theirs.max())
    far = int(np.argmax(ours))
    assert np.linalg.norm(x[far] - x[0]) > 1.0                     # the far corner of the unit square


def test_laplace_poisson_heat_on_polygon_meshes():
    from halfedge.solvers import heat_diffusion, solve_laplace, solve_poisson
    grid = shapes.grid(5, 4, quads=True)
    P = grid.positions.copy()
    inside = interior(grid)
    P[inside, :2] += np.random.default_rng(5).uniform(-0.04, 0.04, size=(int(inside.sum()), 2))
    grid = grid.with_positions(P)
    u = solve_laplace(grid, values=lambda p: 2 * p[:, 0] - p[:, 1] + 1)            # linear data: exact
    assert np.allclose(u, 2 * P[:, 0] - P[:, 1] + 1, rtol=0, atol=1e-12)
    with pytest.raises(he.NotATriangleMeshError):
        solve_laplace(grid, values=0.0, intrinsic_delaunay=True)
    with pytest.raises(ValueError, match="stabilization"):
        solve_laplace(grid, values=0.0, stabilization=0.0)
    sphere = shapes.quad_sphere(8)
    z = sphere.positions[:, 2]
    u = solve_poisson(sphere, 2 * z, fixed=[])                                     # -Delta z = 2 z on the sphere
    assert np.abs(u - z).max() < 0.02
    with pytest.raises(he.MeshError, match="lumped"):
        solve_poisson(sphere, z, fixed=[], mass="voronoi")
    m = ops.polygon_mass_matrix(sphere).diagonal()
    U = heat_diffusion(sphere, np.eye(sphere.n_vertices)[0] / m[0], 0.01, steps=3)
    assert np.isclose(m @ U, 1.0, rtol=1e-12, atol=0)          # heat is conserved (not positive everywhere: L has
    #                                                            positive off-diagonal entries, no maximum principle)
    # triangle meshes: the same results as before (the cotan operators)
    tri = shapes.disk(4)
    expected = sp.linalg.spsolve(sp.csc_matrix(ops.mass_matrix(tri) + 0.1 * ops.cotan_laplacian(tri)),
                                 ops.mass_matrix(tri) @ tri.positions[:, 0])
    assert np.allclose(heat_diffusion(tri, tri.positions[:, 0], 0.1), expected, rtol=1e-10, atol=1e-12)


def test_geodesics_command_on_a_quad_mesh(tmp_path):
    from halfedge.apps.cli import main
    from halfedge.solvers import HeatGeodesics
    path, out = tmp_path / "quads.obj", tmp_path / "d.npz"
    mesh = shapes.quad_sphere(6)
    he.write_mesh(path, mesh)
    assert main(["geodesics", str(path), "--no-screenshot", "-q", "--save", str(out)]) == 0
    saved = np.load(out)
    d = saved["vertex/distance"]
    assert np.allclose(d, HeatGeodesics(he.read_mesh(path)).distance(0), rtol=1e-12, atol=1e-12)
    assert main(["geodesics", str(path), "--no-screenshot", "-q", "--refine"]) != 0      # needs triangles


def test_the_practical_command_on_polygon_meshes(tmp_path):
    """``halfedge practical`` on a quad torus and a quad grid with holes: every step, the report says which operators."""
    from halfedge.apps.cli import main
    closed, opened = tmp_path / "torus.obj", tmp_path / "holes.obj"
    he.write_mesh(closed, shapes.torus(16, 8, quads=True))
    he.write_mesh(opened, shapes.grid_with_holes(7, 6, holes=((1, 1, 3, 3), (4, 2, 6, 5))))
    out = tmp_path / "practical"
    assert main(["practical", "--mesh", str(closed), "--boundary-mesh", str(opened), "--out", str(out), "-q",
                 "--t-coefs", "1", "10"]) == 0
    report = (out / "report.md").read_text()
    assert "**Polygon meshes.** The closed mesh and the mesh with boundary have faces" in report
    assert "## Q12" in report and "FAIL" not in report


@pytest.mark.parametrize("command", ["heat", "gradient", "laplacian", "laplace", "identities"])
def test_practical_commands_on_polygon_meshes(command, tmp_path):
    from halfedge.apps.cli import main
    path = tmp_path / "polygons.obj"
    he.write_mesh(path, shapes.polygon_disk(7) if command == "laplace" else shapes.quad_sphere(4))
    argv = [command, str(path), "-q"] + ([] if command == "identities" else ["--no-screenshot"])
    if command == "gradient":
        argv += ["--save", str(tmp_path / "g.npz")]
    assert main(argv) == 0
    if command == "gradient":
        mesh = he.read_mesh(path)
        saved = np.load(tmp_path / "g.npz")
        assert np.allclose(saved["face/grad_f"], ops.polygon_gradient(mesh, saved["vertex/f"]), rtol=1e-12, atol=1e-12)


def test_in_plane_gradient_entry_by_entry_equals_the_sparse_product():
    # the heat method's (2F, V) gradient: the fast path (rows of a face sharing columns) against B @ G3
    from halfedge.solvers._heat_engine import in_plane_gradient
    from halfedge.modeling import catmull_clark
    rng = np.random.default_rng(5)
    for mesh in (shapes.polygon_disk(7, height=0.3), catmull_clark(shapes.polygon_disk(5, height=0.4), 1),
                 shapes.icosphere(1), shapes.grid_with_holes(6, 6, [(1, 1, 3, 3)])):
        G3 = sp.csr_matrix(ops.polygon_gradient_matrix(mesh))
        nf = mesh.n_faces
        frame = rng.standard_normal((2, nf, 3))
        rows = np.repeat(np.arange(2 * nf), 3)
        cols = (3 * np.arange(nf)[None, :, None] + np.arange(3)[None, None, :]).repeat(2, axis=0).ravel()
        B = sp.csr_matrix((frame.ravel(), (rows, cols)), shape=(2 * nf, 3 * nf))
        fast = in_plane_gradient(G3, frame)
        assert fast.has_canonical_format and fast.shape == (2 * nf, mesh.n_vertices)
        np.testing.assert_allclose(fast.toarray(), (B @ G3).toarray(), rtol=1e-15, atol=1e-15)


def test_face_frames_are_orthonormal_in_the_best_fit_planes(polygon_mesh):
    mesh = polygon_mesh
    frames, normals = ops.polygon_face_frames(mesh), ops.polygon_normals(mesh)
    e1, e2 = frames
    eye = np.einsum("aic,bic->iab", np.stack([e1, e2, normals]), np.stack([e1, e2, normals]))
    np.testing.assert_allclose(eye, np.broadcast_to(np.eye(3), eye.shape), rtol=0, atol=1e-14)
    np.testing.assert_allclose(np.cross(normals, e1), e2, rtol=0, atol=1e-15)      # right-handed
    # e1 along the first edge, projected (the longest projected edge only where that one vanishes)
    first = ops.polygon_edge_vectors(mesh)[:, 0]
    first = first - np.einsum("ic,ic->i", first, normals)[:, None] * normals
    np.testing.assert_allclose(e1, first / np.linalg.norm(first, axis=1, keepdims=True), rtol=0, atol=1e-14)


def test_face_frame_of_a_polygon_whose_first_edge_has_zero_length():
    # corners 0 and 1 at one position: the face keeps its area, e1 comes from the longest edge
    mesh = SurfaceMesh([[0.0, 0, 0], [0.0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2, 3]])
    e1, e2 = ops.polygon_face_frames(mesh)[:, 0]
    assert np.all(np.isfinite(e1)) and abs(np.linalg.norm(e1) - 1) < 1e-15 and abs(e1[2]) < 1e-15
    np.testing.assert_allclose(np.abs(e1), [np.sqrt(0.5), np.sqrt(0.5), 0.0], rtol=0, atol=1e-15)   # edge 2 -> 3
    G2 = ops.polygon_in_plane_gradient_matrix(mesh)
    f = 2.0 * mesh.positions[:, 0] - mesh.positions[:, 1]
    grad = (G2 @ f)[0] * e1 + (G2 @ f)[1] * e2
    np.testing.assert_allclose(grad, [2.0, -1.0, 0.0], rtol=0, atol=1e-14)


@pytest.mark.parametrize("name", ["nonplanar_polygon_disk", "quad_grid_with_holes", "nonplanar_torus", "cube"])
def test_in_plane_gradient_is_the_gradient_in_the_face_frames(name):
    # against the (3F, V) gradient, assembled independently: G2[a F + f] = e_a(f) . G3[3 f : 3 f + 3]
    mesh = POLYGON_MESHES[name]()
    G2, G3 = ops.polygon_in_plane_gradient_matrix(mesh), ops.polygon_gradient_matrix(mesh)
    frames, nf = ops.polygon_face_frames(mesh), mesh.n_faces
    U = np.random.default_rng(2).standard_normal((mesh.n_vertices, 3))
    full = (G3 @ U).reshape(nf, 3, 3)
    expected = np.concatenate([np.einsum("fc,fck->fk", frames[a], full) for a in (0, 1)])
    np.testing.assert_allclose(G2 @ U, expected, rtol=1e-12, atol=1e-13)
    assert G2.shape == (2 * nf, mesh.n_vertices) and G2.has_canonical_format
    assert np.abs(G2 @ np.ones(mesh.n_vertices)).max() < 1e-12 * np.abs(G2).max()
    # the two components carry the whole gradient: it is tangent
    back = sum(np.einsum("fk,fc->fck", (G2 @ U)[a * nf:(a + 1) * nf], frames[a]) for a in (0, 1))
    np.testing.assert_allclose(back, full, rtol=1e-12, atol=1e-12)
    with pytest.raises(ValueError, match="read-only"):
        G2.data[0] = 1.0
