"""halfedge.operators.curvature: Gauss-Bonnet, the signs, known surfaces, the two paths, the peers.

* Gauss-Bonnet to 1e-10 on hypothesis meshes of every kind (disks, spheres,
  tori, several boundary loops, relabelled), on closed plates with 0 to 3
  holes (genus 0 to 3, drawn by hypothesis with random noise), on spot and
  bunnyhead, with an isolated vertex and with two components;
* principal curvatures: exact on spheres (any radius, any triangulation of
  points on the sphere) and cylinders, within 0.2% of the analytic values on
  a fine torus and converging, the directions (unit, orthogonal, tangent,
  right-handed, along the axis on a cylinder); signs on a saddle and on a
  sphere turned inside out;
* the circulation path equals the vectorized one (1e-12) for every function;
* peers: ``igl.gaussian_curvature`` (angle defect, 2 pi - sum at the
  boundary too), PyGEL3D's ``gaussian_curvature`` and ``mean_curvature``
  (mixed Voronoi areas), ``igl.principal_curvature`` on spot (a different
  estimator: the agreement is measured, with loose bounds);
* errors and caching.
"""

from __future__ import annotations

import doctest

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import halfedge as he
from conftest import require_package
from halfedge import operators as ops
from halfedge import shapes
from halfedge.operators import circulation, curvature
from halfedge.testing import meshes

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
FEW = settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
GB_TOL = 1e-10


def gauss_bonnet_residual(mesh) -> float:
    total = ops.angle_defect(mesh).sum() + ops.boundary_geodesic_curvature(mesh).sum()
    return abs(total - 2 * np.pi * mesh.euler_characteristic())


# ----------------------------------------------------------------- closed surfaces of genus g
def plate_with_holes(n_holes: int, rng=None, noise: float = 0.0, relabel: bool = False) -> he.SurfaceMesh:
    """A closed genus-``n_holes`` surface: a thick plate pierced by ``n_holes`` square holes.

    Seen from above (z up), with ``n_holes = 2``; cells marked ``#`` are holes::

        +--+--+--+--+--+--+--+--+--+
        |  |#####|  |  |#####|  |  |    top and bottom: the cells triangulated (bottom reversed),
        +--+#####+--+--+#####+--+--+    walls: every boundary loop of the top joined to the
        |  |#####|  |  |#####|  |  |    bottom by a strip of two triangles per edge
        +--+--+--+--+--+--+--+--+--+

    chi = 2 - 2 g with g = n_holes. ``noise`` moves every vertex by a normal
    deviate of that size (cells are 1 wide, walls 1 high).
    """
    nx, ny = 4 * max(n_holes, 1) + 1, 4
    holes = {(4 * k + dx, 1 + dy) for k in range(n_holes) for dx in (1, 2) for dy in (0, 1)}
    index = lambda x, y: y * (nx + 1) + x                                           # noqa: E731
    top = []
    for cx in range(nx):
        for cy in range(ny):
            if (cx, cy) in holes:
                continue
            a, b, c, d = index(cx, cy), index(cx + 1, cy), index(cx + 1, cy + 1), index(cx, cy + 1)
            top += [(a, b, c), (a, c, d)]
    used = np.unique(np.array(top))
    new = -np.ones((nx + 1) * (ny + 1), dtype=np.int64)
    new[used] = np.arange(used.size)
    top = new[np.array(top)]
    grid = np.array([(x, y) for y in range(ny + 1) for x in range(nx + 1)], dtype=float)[used]
    n = used.size
    vertices = np.vstack([np.c_[grid, np.full(n, 0.5)], np.c_[grid, np.full(n, -0.5)]])
    planar = he.SurfaceMesh(vertices[:n], top)
    faces = [tuple(f) for f in top] + [(c + n, b + n, a + n) for a, b, c in top]
    for loop in planar.boundary_loops():
        for h in loop:                                   # boundary halfedge i -> j of the top
            i, j = planar.tail(h), planar.tip(h)
            faces += [(i, j, j + n), (i, j + n, i + n)]
    if rng is not None and noise:
        vertices = vertices + rng.normal(scale=noise, size=vertices.shape)
    if relabel and rng is not None:
        perm = rng.permutation(len(vertices))
        moved = np.empty_like(vertices)
        moved[perm] = vertices
        vertices, faces = moved, [tuple(perm[list(f)]) for f in faces]
        faces = [faces[k] for k in rng.permutation(len(faces))]
    mesh = he.SurfaceMesh(vertices, faces)
    mesh.validate()
    assert mesh.is_closed() and mesh.euler_characteristic() == 2 - 2 * n_holes
    return mesh


@st.composite
def genus_plates(draw):
    """Closed surfaces of genus 0 to 3 with random noise and labels."""
    n_holes = draw(st.integers(0, 3), label="genus")
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1), label="seed"))
    return plate_with_holes(n_holes, rng, noise=draw(st.sampled_from([0.0, 0.05, 0.15])), relabel=True)


# ================================================================= Gauss-Bonnet
@SETTINGS
@given(meshes(max_points=80, relabel=True))
def test_gauss_bonnet_exactly_on_every_kind_of_mesh(mesh):
    assert gauss_bonnet_residual(mesh) < GB_TOL


@FEW
@given(genus_plates())
def test_gauss_bonnet_exactly_on_closed_surfaces_of_genus_0_to_3(mesh):
    assert mesh.is_closed()
    assert gauss_bonnet_residual(mesh) < GB_TOL
    assert abs(circulation.angle_defect(mesh).sum() - 2 * np.pi * mesh.euler_characteristic()) < GB_TOL


@pytest.mark.parametrize("genus", [0, 1, 2, 3])
def test_gauss_bonnet_on_each_genus(genus):
    mesh = plate_with_holes(genus, np.random.default_rng(genus), noise=0.1)
    assert mesh.euler_characteristic() == 2 - 2 * genus
    assert gauss_bonnet_residual(mesh) < GB_TOL
    assert np.all(ops.boundary_geodesic_curvature(mesh) == 0)


def test_gauss_bonnet_on_tori_spot_bunnyhead_and_big_meshes(spot, bunnyhead):
    for mesh in (shapes.torus(64, 32), shapes.torus(7, 3, 1.0, 0.6), spot, bunnyhead, shapes.icosphere(6),
                 shapes.open_cone(7), shapes.cylinder(16, 5)):
        assert gauss_bonnet_residual(mesh) < GB_TOL, mesh
    flat = shapes.disk(12)
    assert np.abs(ops.angle_defect(flat)).max() < 1e-12               # flat inside
    assert abs(ops.boundary_geodesic_curvature(flat).sum() - 2 * np.pi) < GB_TOL


def test_gauss_bonnet_with_an_isolated_vertex_and_two_components():
    sphere, torus = shapes.icosphere(2), shapes.torus(12, 6)
    V = np.vstack([sphere.positions, torus.positions + 5.0, [[9.0, 9.0, 9.0]]])
    F = np.vstack([sphere.fv_indices(), torus.fv_indices() + sphere.n_vertices])
    mesh = he.SurfaceMesh(V, F)
    assert mesh.euler_characteristic() == 2 + 0 + 1
    assert gauss_bonnet_residual(mesh) < GB_TOL
    assert ops.angle_defect(mesh)[-1] == 2 * np.pi                    # a point: chi = 1
    assert np.isnan(ops.gaussian_curvature(mesh)[-1]) and np.isnan(ops.mean_curvature(mesh)[-1])
    pc = ops.principal_curvatures(mesh)
    assert np.isnan(pc.k_max[-1]) and np.isnan(pc.d_min[-1]).all()
    assert np.isfinite(pc.k_max[:-1]).all()


def test_angle_defect_against_libigl(bunnyhead, spot):
    igl = require_package("igl", reason="libigl's gaussian_curvature is the reference")
    for mesh in (spot, bunnyhead, shapes.disk(6)):
        V, F = np.ascontiguousarray(mesh.positions), np.ascontiguousarray(mesh.fv_indices())
        theirs = igl.gaussian_curvature(V, F)                          # 2 pi - sum at every vertex
        boundary = mesh.boundary_vertex_mask()
        ours = np.where(boundary, ops.boundary_geodesic_curvature(mesh) + np.pi, ops.angle_defect(mesh))
        np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-12)


# ================================================================= known surfaces
@pytest.mark.parametrize("radius", [1.0, 0.3, 7.0])
def test_sphere_all_curvatures(radius):
    mesh = shapes.icosphere(5, radius=radius)                          # a fine sphere: 10,242 vertices
    k_max, k_min, d_max, d_min = ops.principal_curvatures(mesh)
    np.testing.assert_allclose(k_max, 1 / radius, rtol=0.02, atol=0)  # the bound; in fact exact:
    np.testing.assert_allclose(k_min, 1 / radius, rtol=1e-9, atol=0)
    np.testing.assert_allclose(k_max, 1 / radius, rtol=1e-9, atol=0)
    np.testing.assert_allclose(ops.mean_curvature(mesh), 1 / radius, rtol=0.01, atol=0)
    np.testing.assert_allclose(ops.gaussian_curvature(mesh), 1 / radius ** 2, rtol=0.02, atol=0)
    Hn = ops.mean_curvature_normal(mesh)                               # outward: along +x / R
    np.testing.assert_allclose(np.einsum("ij,ij->i", Hn, mesh.positions / radius), 1 / radius, rtol=0.01, atol=0)
    # with the other normals the estimator is 2-7% off on the icosphere's uneven triangles
    angle = ops.principal_curvatures(mesh, normals="angle")
    assert np.abs(angle.k_max * radius - 1).max() < 0.04
    exact = ops.principal_curvatures(mesh, normals=mesh.positions * 3.0)   # normalized inside
    np.testing.assert_allclose(exact.k_min, 1 / radius, rtol=1e-9, atol=0)


@FEW
@given(meshes(kind="sphere", min_points=20, max_points=120, relabel=True))
def test_principal_curvatures_exact_for_any_triangulation_of_a_sphere(mesh):
    # convex_hull_spheres puts every vertex on the unit sphere: Max's normals are x, so the
    # interpolated normal field is x itself on every face and its gradient the identity
    k_max, k_min, d_max, d_min = ops.principal_curvatures(mesh)
    np.testing.assert_allclose(k_max, 1.0, rtol=1e-9, atol=0)
    np.testing.assert_allclose(k_min, 1.0, rtol=1e-9, atol=0)
    np.testing.assert_allclose(ops.curvature_normals(mesh), mesh.positions, rtol=0, atol=1e-12)


def test_cylinder_values_and_directions():
    radius, height = 0.4, 3.0
    mesh = shapes.cylinder(48, 12, radius=radius, height=height)
    assert mesh.n_boundary_loops == 2
    k_max, k_min, d_max, d_min = ops.principal_curvatures(mesh)
    np.testing.assert_allclose(k_max, 1 / radius, rtol=1e-10, atol=0)
    np.testing.assert_allclose(k_min, 0.0, rtol=0, atol=1e-10)
    axis = np.array([0.0, 0.0, 1.0])
    np.testing.assert_allclose(np.abs(d_min @ axis), 1.0, rtol=0, atol=1e-10)      # along the axis
    radial = mesh.positions * [1, 1, 0] / radius
    np.testing.assert_allclose(d_max @ axis, 0.0, rtol=0, atol=1e-10)             # around it
    np.testing.assert_allclose(np.einsum("ij,ij->i", d_max, radial), 0.0, rtol=0, atol=1e-10)
    H = ops.mean_curvature(mesh)
    interior = ~mesh.boundary_vertex_mask()
    np.testing.assert_allclose(H[interior], 0.5 / radius, rtol=0.01, atol=0)      # H = 1 / (2 R)
    assert np.abs(ops.gaussian_curvature(mesh)[interior]).max() < 1e-9            # developable


def torus_errors(n_major, n_minor, R=1.0, r=0.4):
    mesh = shapes.torus(n_major, n_minor, R, r)
    x = mesh.positions
    cos_v = (np.hypot(x[:, 0], x[:, 1]) - R) / r
    k_max, k_min, d_max, d_min = ops.principal_curvatures(mesh)
    # 1 / r around the tube; cos v / (R + r cos v) along it (negative on the inner side: a saddle)
    return np.abs(k_max - 1 / r).max() * r, np.abs(k_min - cos_v / (R + r * cos_v)).max() * r, mesh, d_max


def test_torus_principal_curvatures_converge_to_the_analytic_values():
    coarse = torus_errors(100, 40)
    fine = torus_errors(200, 80)
    assert max(fine[:2]) < 2e-3                                       # relative to 1 / r
    assert fine[0] < coarse[0] / 3 and fine[1] < coarse[1] / 3        # second order
    mesh, d_max = fine[2], fine[3]
    x = mesh.positions
    around_tube = x - np.c_[x[:, :2] / np.hypot(x[:, 0], x[:, 1])[:, None], np.zeros(len(x))]
    tube_normal = around_tube / np.linalg.norm(around_tube, axis=1)[:, None]
    meridian = np.cross(tube_normal, np.c_[-x[:, 1], x[:, 0], np.zeros(len(x))])   # along the small circle
    meridian /= np.linalg.norm(meridian, axis=1)[:, None]
    assert np.abs(np.einsum("ij,ij->i", d_max, meridian)).min() > 0.999


def test_directions_are_an_orthonormal_tangent_frame(spot):
    n = ops.curvature_normals(spot)
    k_max, k_min, d_max, d_min = ops.principal_curvatures(spot)
    assert np.all(k_max >= k_min)
    for d in (d_max, d_min):
        np.testing.assert_allclose(np.linalg.norm(d, axis=1), 1.0, rtol=0, atol=1e-12)
        np.testing.assert_allclose(np.einsum("ij,ij->i", d, n), 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.einsum("ij,ij->i", d_max, d_min), 0.0, rtol=0, atol=1e-12)
    np.testing.assert_allclose(np.cross(d_max, d_min), n, rtol=0, atol=1e-12)


def test_signs_on_a_saddle_a_flat_grid_and_an_inside_out_sphere():
    grid = shapes.grid(20, 20, 2.0)
    x = np.array(grid.positions) - [1.0, 1.0, 0.0]
    flat = he.SurfaceMesh(x, grid.fv_indices())
    pc = ops.principal_curvatures(flat)
    assert np.abs(pc.k_max).max() < 1e-12 and np.abs(pc.k_min).max() < 1e-12
    # z = (x^2 - y^2) / 2 with the normal up: along x the surface bends towards the normal (as the
    # inside of a sphere: k = -1), along y away from it (as a sphere seen from outside: k = +1)
    x[:, 2] = 0.5 * (x[:, 0] ** 2 - x[:, 1] ** 2)
    saddle = he.SurfaceMesh(x, grid.fv_indices())
    centre = int(np.argmin(np.linalg.norm(x[:, :2], axis=1)))
    pc = ops.principal_curvatures(saddle)
    assert abs(pc.k_max[centre] - 1) < 0.02 and abs(pc.k_min[centre] + 1) < 0.02
    assert abs(abs(pc.d_max[centre, 1]) - 1) < 1e-6 and abs(abs(pc.d_min[centre, 0]) - 1) < 1e-6
    assert ops.angle_defect(saddle)[centre] < 0 and ops.gaussian_curvature(saddle)[centre] < 0
    sphere = shapes.icosphere(3, radius=2.0)
    inside_out = he.SurfaceMesh(sphere.positions, sphere.fv_indices()[:, ::-1])
    np.testing.assert_allclose(ops.principal_curvatures(inside_out).k_max, -0.5, rtol=1e-9, atol=0)
    assert np.all(ops.mean_curvature(inside_out) < 0)
    np.testing.assert_allclose(ops.mean_curvature_normal(inside_out), ops.mean_curvature_normal(sphere),
                               rtol=1e-12, atol=1e-14)                 # Hn is geometric: it does not flip
    np.testing.assert_allclose(ops.gaussian_curvature(inside_out), ops.gaussian_curvature(sphere),
                               rtol=1e-14, atol=0)


# ================================================================= the two paths
def assert_paths_agree(mesh, rtol=1e-12, kinds=ops.MASS_KINDS, normals_kinds=("max", "area")):
    for name in ("angle_defect", "boundary_geodesic_curvature", "curvature_normals"):
        a, b = getattr(ops, name)(mesh), getattr(ops, name)(mesh, method="circulation")
        np.testing.assert_allclose(b, a, rtol=0, atol=rtol * max(np.abs(a).max(), 1.0), err_msg=name)
    h = np.linalg.norm(ops.edge_vectors(mesh), axis=1).mean()          # the curvature scale of flat meshes: 1 / h
    for kind in kinds:
        for name, power in (("gaussian_curvature", 2), ("mean_curvature", 1), ("mean_curvature_normal", 1)):
            a = getattr(ops, name)(mesh, kind)
            b = getattr(ops, name)(mesh, kind, method="circulation")
            scale = max(np.nanmax(np.abs(a)), h ** -power)
            np.testing.assert_allclose(b, a, rtol=0, atol=rtol * scale, err_msg=name)
    for normals in normals_kinds:
        a = ops.principal_curvatures(mesh, normals)
        b = ops.principal_curvatures(mesh, normals, method="circulation")
        scale = max(np.abs(a.k_max).max(), np.abs(a.k_min).max(), 1e-300)
        for x, y in zip(a[:2], b[:2]):
            np.testing.assert_allclose(y, x, rtol=0, atol=rtol * scale)
        # the directions are defined where the curvatures differ; d and -d are the same direction
        distinct = (a.k_max - a.k_min) > 1e-6 * scale
        for x, y in zip(a[2:], b[2:]):
            cos = np.abs(np.einsum("ij,ij->i", x[distinct], y[distinct]))
            np.testing.assert_allclose(cos, 1.0, rtol=0, atol=1e-8)


@SETTINGS
@given(meshes(max_points=40, relabel=True, min_angle=5))
def test_circulation_and_vectorized_curvatures_agree(mesh):
    assert_paths_agree(mesh)


def test_circulation_and_vectorized_curvatures_agree_on_real_meshes(bunnyhead):
    assert_paths_agree(bunnyhead, kinds=("voronoi",), normals_kinds=("max",))
    assert_paths_agree(shapes.torus(20, 9))


def test_circulation_building_blocks():
    mesh = shapes.icosphere(1, radius=2.0)
    S = circulation.face_shape_operator(mesh, 3, mesh.positions / 2.0)
    for h in mesh.face_halfedges(3):
        u = circulation.halfedge_vector(mesh, h)
        assert abs(circulation.second_fundamental_form(S, u, u) - u.dot(u) / 2.0) < 1e-14
    c1, c2 = circulation.tangent_frame(circulation.Vec3(0.0, 0.0, -1.0))
    assert tuple(c1.cross(c2)) == (0.0, 0.0, -1.0)
    v = circulation.rotate_onto(c1, circulation.Vec3(0.0, 0.0, -1.0), circulation.Vec3(1.0, 0.0, 0.0))
    assert abs(v.dot(circulation.Vec3(1.0, 0.0, 0.0))) < 1e-15 and abs(v.norm() - 1) < 1e-15
    frames = curvature.tangent_frames(np.array([[0.0, 0.0, -1.0], [0.6, 0.0, 0.8]]))
    np.testing.assert_allclose(np.cross(*frames), [[0.0, 0.0, -1.0], [0.6, 0.0, 0.8]], rtol=0, atol=1e-15)


# ================================================================= peers
def pygel_ids(g, mesh):
    """Our vertex v is PyGEL's vertex ids[v] (Manifold.from_triangles renumbers)."""
    from scipy.spatial import cKDTree
    distance, ids = cKDTree(g.positions()).query(mesh.positions)
    assert distance.max() == 0
    return ids


def test_gaussian_and_mean_curvature_against_pygel3d(spot):
    hmesh = require_package("pygel3d.hmesh", reason="PyGEL3D is the reference for the pointwise curvatures")
    for mesh in (spot, shapes.torus(24, 12)):
        g = hmesh.Manifold.from_triangles(np.ascontiguousarray(mesh.positions), np.ascontiguousarray(mesh.fv_indices()))
        ids = pygel_ids(g, mesh)
        K = np.array([g.gaussian_curvature(int(v)) for v in ids])
        H = np.array([g.mean_curvature(int(v)) for v in ids])
        np.testing.assert_allclose(ops.gaussian_curvature(mesh), K, rtol=1e-9, atol=1e-9 * np.abs(K).max())
        np.testing.assert_allclose(ops.mean_curvature(mesh), H, rtol=1e-9, atol=1e-9 * np.abs(H).max())


def test_principal_curvatures_against_libigl_on_spot(spot):
    igl = require_package("igl", reason="libigl's principal_curvature is compared on spot")
    V, F = np.ascontiguousarray(spot.positions), np.ascontiguousarray(spot.fv_indices())
    ours = ops.principal_curvatures(spot)
    # a quadric fit to a ball of radius 2 edge lengths: close to our one-ring estimate
    # (measured: median |difference| 0.10 / 0.06 of the median |k|, correlation 0.97 / 0.91)
    pd1, pd2, pv1, pv2, bad = igl.principal_curvature(V, F, 2)
    scale = np.median(np.abs(np.r_[pv1, pv2]))
    assert np.median(np.abs(ours.k_max - pv1)) < 0.15 * scale and np.median(np.abs(ours.k_min - pv2)) < 0.1 * scale
    assert np.corrcoef(ours.k_max, pv1)[0, 1] > 0.95 and np.corrcoef(ours.k_min, pv2)[0, 1] > 0.88
    # its default radius 5 smooths more (measured: 0.31 / 0.31, correlation 0.71 / 0.74; docs/geometry.md)
    pd1, pd2, pv1, pv2, bad = igl.principal_curvature(V, F)
    scale = np.median(np.abs(np.r_[pv1, pv2]))
    assert np.median(np.abs(ours.k_max - pv1)) < 0.35 * scale
    assert np.median(np.abs(ours.k_min - pv2)) < 0.35 * scale
    assert np.corrcoef(ours.k_max, pv1)[0, 1] > 0.6 and np.corrcoef(ours.k_min, pv2)[0, 1] > 0.6
    anisotropic = (pv1 - pv2) > scale
    assert np.median(np.abs(np.einsum("ij,ij->i", ours.d_max, pd1))[anisotropic]) > 0.98
    # both are signed alike: the mean curvature has the same sign at 89% of the vertices
    assert np.mean(np.sign(ours.k_max + ours.k_min) == np.sign(pv1 + pv2)) > 0.85


# ================================================================= errors, caching, docs
def test_errors_name_the_problem():
    with pytest.raises(he.NotATriangleMeshError, match="angle_defect"):
        ops.angle_defect(shapes.cube())
    with pytest.raises(he.NotATriangleMeshError, match="principal_curvatures"):
        ops.principal_curvatures(shapes.cube())
    bad = he.SurfaceMesh([[0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0]], [[0, 1, 3], [1, 2, 3], [0, 2, 1]])
    for function in (ops.principal_curvatures, ops.mean_curvature, ops.gaussian_curvature, ops.curvature_normals):
        with pytest.raises(he.DegenerateGeometryError, match="face 2|faces 2"):
            function(bad)
    assert np.isfinite(ops.angle_defect(bad)).all()                    # angles need no area
    clamped = ops.principal_curvatures(bad, degenerate="clamp")
    assert clamped.k_max.shape == (4,)
    with pytest.raises(ValueError, match="kind"):
        ops.gaussian_curvature(shapes.icosphere(1), kind="lumped")
    with pytest.raises(ValueError, match="normals"):
        ops.principal_curvatures(shapes.icosphere(1), normals="mean")
    with pytest.raises(ValueError, match=r"\(V, 3\)"):
        ops.principal_curvatures(shapes.icosphere(1), normals=np.ones((3, 3)))
    with pytest.raises(ValueError, match="method"):
        ops.angle_defect(shapes.icosphere(1), method="loops")


def test_results_are_cached_read_only_and_never_stale():
    mesh = shapes.icosphere(2)
    defect = ops.angle_defect(mesh)
    assert ops.angle_defect(mesh) is defect and not defect.flags.writeable
    moved = mesh.with_positions(mesh.positions * 2.0)
    np.testing.assert_allclose(ops.angle_defect(moved), defect, rtol=1e-13, atol=1e-15)     # scale invariant
    np.testing.assert_allclose(ops.gaussian_curvature(moved), ops.gaussian_curvature(mesh) / 4, rtol=1e-12, atol=0)
    np.testing.assert_allclose(ops.mean_curvature(moved), ops.mean_curvature(mesh) / 2, rtol=1e-12, atol=0)


def test_docstring_examples():
    result = doctest.testmod(curvature, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0 and result.attempted > 20
