"""Intrinsic Delaunay triangulation (halfedge.intrinsic) and the operators from edge lengths (halfedge.operators.intrinsic)."""

import os

import numpy as np
import pytest
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from hypothesis import HealthCheck, given, settings

from conftest import require_package
from halfedge import DegenerateGeometryError, MeshError, SurfaceMesh, shapes
from halfedge.intrinsic import face_edge_lengths, intrinsic_delaunay
from halfedge.operators import intrinsic as length_ops
from halfedge.operators.intrinsic import (
    cotan_laplacian_from_lengths,
    face_layouts_from_lengths,
    gradient_matrix_from_lengths,
    mass_matrix_from_lengths,
)
from halfedge.testing import delaunay_disks, meshes

SETTINGS = settings(max_examples=int(os.environ.get("HALFEDGE_INTRINSIC_EXAMPLES", 40)), deadline=None,
                    suppress_health_check=[HealthCheck.too_slow])


def relative_difference(a, b):
    return abs(a - b).max() / max(abs(b).max(), 1e-300)


def off_diagonal(L):
    coo = sp.coo_matrix(L)
    return coo.data[coo.row != coo.col]


def triangle_areas(mesh):
    p = mesh.positions[mesh.fv_indices()]
    return 0.5 * np.linalg.norm(np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]), axis=1)


@SETTINGS
@given(meshes(kind="any", max_points=60, relabel=True))
def test_intrinsic_delaunay_weights_are_nonnegative(mesh):
    idt = intrinsic_delaunay(mesh)
    L = idt.laplacian()
    assert L.shape == (mesh.n_vertices, mesh.n_vertices)
    # every interior edge's cotan weight is >= 0 (boundary edges cannot be flipped)
    weights = idt.edge_cotan_weights()
    interior = ~mesh.boundary_edge_mask()
    assert (weights[interior] >= -1e-12).all()
    # a flip may join a vertex to itself (a loop edge: its weight cancels on the diagonal)
    h = idt.face_halfedges.reshape(-1)
    loop = np.zeros(weights.size, bool)
    loop[h // 2] = idt.faces.reshape(-1) == idt.faces[:, [1, 2, 0]].reshape(-1)
    assert weights[~loop].sum() == pytest.approx(-off_diagonal(L).sum() / 2, rel=1e-9, abs=1e-12)
    if mesh.is_closed():
        assert (off_diagonal(L) <= 1e-12 * abs(L).max()).all()
    assert abs(L - L.T).max() <= 1e-12 * abs(L).max()
    assert abs(L @ np.ones(mesh.n_vertices)).max() <= 1e-10 * abs(L).max()
    # flips keep the metric: the intrinsic area is the surface area
    assert idt.mass_matrix().sum() == pytest.approx(triangle_areas(mesh).sum(), rel=1e-10, abs=0)
    assert idt.mass_matrix("galerkin").sum() == pytest.approx(triangle_areas(mesh).sum(), rel=1e-10, abs=0)
    assert idt.faces.shape == (mesh.n_faces, 3) and (idt.lengths > 0).all()


@SETTINGS
@given(meshes(kind="any", max_points=60, relabel=True))
def test_equals_libigl_intrinsic_delaunay_cotmatrix(mesh):
    igl = require_package("igl", reason="libigl is an independent reference")
    theirs, _, _ = igl.intrinsic_delaunay_cotmatrix(mesh.positions, mesh.fv_indices())
    ours = intrinsic_delaunay(mesh).laplacian()
    assert relative_difference(ours, -theirs) <= 1e-10         # libigl's cotmatrix is negative semi-definite


@pytest.mark.parametrize("name", ["spot", "bunnyhead"])
def test_equals_libigl_on_real_meshes(name, request):
    igl = require_package("igl", reason="libigl is an independent reference")
    mesh = request.getfixturevalue(name)
    theirs, _, _ = igl.intrinsic_delaunay_cotmatrix(mesh.positions, mesh.fv_indices())
    idt = intrinsic_delaunay(mesh)
    assert idt.n_flips > 0
    L = idt.laplacian()
    assert relative_difference(L, -theirs) <= 1e-10
    assert (off_diagonal(L) <= 1e-12 * abs(L).max()).all()


@SETTINGS
@given(delaunay_disks(max_points=60))
def test_delaunay_mesh_needs_no_flip(mesh):
    idt = intrinsic_delaunay(mesh)
    assert idt.n_flips == 0
    assert (idt.faces == mesh.fv_indices()).all()
    np.testing.assert_allclose(idt.lengths, face_edge_lengths(mesh.positions, mesh.fv_indices()), rtol=0, atol=0)


@pytest.mark.parametrize("make", [lambda: shapes.icosphere(2), shapes.tetrahedron])
def test_named_delaunay_meshes_need_no_flip(make):
    assert intrinsic_delaunay(make()).n_flips == 0


def test_obtuse_strip_is_flipped_and_fixed():
    # a long thin rhombus split along its long diagonal: the two opposite angles are near 180 degrees
    mesh = SurfaceMesh([[0, 0, 0], [1, -0.1, 0], [2, 0, 0], [1, 0.1, 0]], [[0, 1, 2], [0, 2, 3]])
    L_plain = cotan_laplacian_from_lengths(mesh.fv_indices(), face_edge_lengths(mesh.positions, mesh.fv_indices()))
    assert (off_diagonal(L_plain) > 0).any()
    idt = intrinsic_delaunay(mesh)
    assert idt.n_flips == 1
    assert sorted(map(sorted, idt.faces.tolist())) == [[0, 1, 3], [1, 2, 3]]
    # the new diagonal 1-3 is planar here, so its length is the Euclidean distance 0.2
    assert sorted(idt.lengths.ravel().tolist())[:2] == pytest.approx([0.2, 0.2], rel=1e-12, abs=0)
    assert (off_diagonal(idt.laplacian()) <= 0).all()


@SETTINGS
@given(meshes(kind="boundary", max_points=60, relabel=True))
def test_harmonic_functions_satisfy_the_maximum_principle(mesh):
    L = intrinsic_delaunay(mesh).laplacian().tocsr()
    boundary = mesh.boundary_vertex_mask()
    interior = np.flatnonzero(~boundary & (mesh.vertex_degrees() > 0))
    if interior.size == 0:
        return
    rng = np.random.default_rng(0)
    u = np.zeros(mesh.n_vertices)
    u[boundary] = rng.uniform(-1, 1, boundary.sum())
    b = np.flatnonzero(boundary)
    rhs = -L[interior][:, b] @ u[b]
    u[interior] = spla.spsolve(L[interior][:, interior].tocsc(), rhs)
    assert u[interior].max() <= u[b].max() + 1e-9
    assert u[interior].min() >= u[b].min() - 1e-9


@pytest.mark.parametrize("name", ["spot", "bunnyhead"])
def test_voronoi_mass_from_lengths_equals_libigl(name, request):
    igl = require_package("igl", reason="libigl is an independent reference")
    mesh = request.getfixturevalue(name)
    V, F = np.asarray(mesh.positions), np.asarray(mesh.fv_indices())
    M = mass_matrix_from_lengths(F, face_edge_lengths(V, F), kind="voronoi")
    assert relative_difference(M, igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)) <= 1e-12


def test_lengths_operators_match_libigl_extrinsic():
    igl = require_package("igl", reason="libigl is an independent reference")
    mesh = shapes.icosphere(2)
    F = mesh.fv_indices()
    lengths = face_edge_lengths(mesh.positions, F)
    assert relative_difference(cotan_laplacian_from_lengths(F, lengths), -igl.cotmatrix(mesh.positions, F)) < 1e-12
    np.testing.assert_allclose(lengths, igl.edge_lengths(mesh.positions, F), rtol=1e-15, atol=0)
    M = mass_matrix_from_lengths(F, lengths, kind="barycentric")
    assert relative_difference(M, igl.massmatrix(mesh.positions, F, igl.MASSMATRIX_TYPE_BARYCENTRIC)) < 1e-12


def test_errors():
    with pytest.raises(DegenerateGeometryError, match="face 0"):
        cotan_laplacian_from_lengths([[0, 1, 2]], [[1.0, 1.0, 2.0]])
    with pytest.raises(MeshError, match=r"\(F, 3\)"):
        cotan_laplacian_from_lengths([[0, 1, 2]], [[1.0, 1.0]])
    with pytest.raises(MeshError, match="kind"):
        mass_matrix_from_lengths([[0, 1, 2]], [[1.0, 1.0, 1.0]], kind="mixed")
    with pytest.raises(DegenerateGeometryError, match=r"face 0;.*degenerate='clamp'"):
        length_ops.vertex_areas_from_lengths([[0, 1, 2]], [[1.0, 1.0, 2.0]], 3, "voronoi")
    flat = length_ops.vertex_areas_from_lengths([[0, 1, 2]], [[1.0, 1.0, 2.0]], 3, "voronoi", degenerate="clamp")
    assert flat.tolist() == [0.0, 0.0, 0.0]                    # thirds of a zero area
    with pytest.raises(MeshError, match="degenerate must be"):
        length_ops.cotangents_from_lengths([[1.0, 1.0, 1.0]], degenerate="ignore")
    mesh = shapes.icosphere(1)
    mesh.collapse_edge(0)
    with pytest.raises(MeshError, match="garbage_collection"):
        intrinsic_delaunay(mesh)


# ---------------------------------------------------------------- gradient from lengths (2D frames)
@settings(max_examples=25, deadline=None)
@given(meshes(kind="any", max_points=50, min_angle=5))
def test_gradient_from_lengths_matches_extrinsic_gradient_and_laplacian(mesh):
    from halfedge import operators

    faces = np.asarray(mesh.fv_indices())
    lengths = face_edge_lengths(mesh.positions, faces)
    G = gradient_matrix_from_lengths(faces, lengths, mesh.n_vertices)
    f = np.random.default_rng(1).standard_normal(mesh.n_vertices)
    in_plane = (G @ f).reshape(2, -1)
    extrinsic = np.asarray(operators.gradient(mesh, f))
    scale = np.abs(extrinsic).max()
    # the 2D frame is an isometry of each face's plane: same gradient lengths, same dot products
    assert np.allclose(np.linalg.norm(in_plane, axis=0), np.linalg.norm(extrinsic, axis=1), rtol=0,
                       atol=1e-10 * scale)
    layout = face_layouts_from_lengths(lengths)
    area = np.tile(0.5 * layout[:, 1, 0] * layout[:, 2, 1], 2)
    stiffness = (G.T @ sp.diags(area) @ G).toarray()
    L = operators.cotan_laplacian(mesh).toarray()
    assert np.allclose(stiffness, L, rtol=0, atol=1e-10 * np.abs(L).max())


def test_gradient_from_lengths_on_intrinsic_delaunay_reproduces_its_laplacian(bunnyhead):
    idt = intrinsic_delaunay(bunnyhead)
    assert idt.n_flips > 0
    G = gradient_matrix_from_lengths(idt.faces, idt.lengths, idt.n_vertices)
    layout = face_layouts_from_lengths(idt.lengths)
    area = np.tile(0.5 * layout[:, 1, 0] * layout[:, 2, 1], 2)
    L = idt.laplacian()
    assert abs(G.T @ sp.diags(area) @ G - L).max() <= 1e-10 * abs(L).max()


# ================================================================ tufted cover, mollification
def sheared_grid(n, shear=2.0):
    """A flat parallelogram of obtuse triangles (116 degrees at shear 2); boundary, convex."""
    grid = shapes.grid(n, n)
    V = np.array(grid.positions)
    V[:, 0] += shear * V[:, 1]
    return SurfaceMesh(V, grid.fv_indices())


def robust_laplacian():
    return require_package("robust_laplacian", reason="robust-laplacian is the independent tufted reference")


@pytest.mark.parametrize("make", [lambda: sheared_grid(12), lambda: sheared_grid(20, 5.0),
                                  lambda: shapes.disk(6), lambda: shapes.cylinder()])
def test_tufted_cover_equals_robust_laplacian(make):
    rl = robust_laplacian()
    mesh = make()
    idt = intrinsic_delaunay(mesh, tufted=True)
    L_ref, M_ref = rl.mesh_laplacian(np.asarray(mesh.positions), np.asarray(mesh.fv_indices()), mollify_factor=0.0)
    assert relative_difference(idt.laplacian(), L_ref) <= 1e-10
    assert relative_difference(idt.mass_matrix(), M_ref) <= 1e-10


@pytest.mark.parametrize("name", ["bunnyhead", "spot"])
def test_tufted_cover_equals_robust_laplacian_on_real_meshes(name, request):
    rl = robust_laplacian()
    mesh = request.getfixturevalue(name)
    idt = intrinsic_delaunay(mesh, tufted=True)
    L_ref, M_ref = rl.mesh_laplacian(np.asarray(mesh.positions), np.asarray(mesh.fv_indices()), mollify_factor=0.0)
    assert relative_difference(idt.laplacian(), L_ref) <= 1e-10
    assert relative_difference(idt.mass_matrix(), M_ref) <= 1e-10
    if mesh.is_closed():      # the cover of a closed mesh is the mesh itself
        assert idt.cover_vertex_of is None
        assert relative_difference(idt.laplacian(), intrinsic_delaunay(mesh).laplacian()) == 0


@SETTINGS
@given(meshes(kind="boundary", max_points=60, relabel=True))
def test_tufted_weights_are_nonnegative_on_every_edge(mesh):
    idt = intrinsic_delaunay(mesh, tufted=True)
    L = idt.laplacian()
    scale = abs(L).max()
    assert off_diagonal(L).max(initial=0.0) <= 1e-10 * scale            # boundary edges too
    assert abs(L @ np.ones(mesh.n_vertices)).max() <= 1e-10 * scale
    assert idt.mass_matrix().sum() == pytest.approx(triangle_areas(mesh).sum(), rel=1e-10, abs=0)
    G = idt.gradient_matrix()                                             # G^T A G / 2 = L on the cover
    layout_area = np.tile(0.5 * _double_areas(idt.lengths), 2)
    assert abs(0.5 * G.T @ sp.diags(layout_area) @ G - L).max() <= 1e-9 * scale


def _double_areas(lengths):
    a, b, c = lengths.T
    s = (a + b + c) / 2
    return 2 * np.sqrt(np.maximum(s * (s - a) * (s - b) * (s - c), 0))


def test_plain_triangulation_keeps_negative_boundary_weights_that_the_cover_removes():
    mesh = sheared_grid(10)
    plain, cover = intrinsic_delaunay(mesh), intrinsic_delaunay(mesh, tufted=True)
    assert (off_diagonal(plain.laplacian()) > 1e-9).any()               # obtuse angles opposite boundary edges
    assert (off_diagonal(cover.laplacian()) <= 1e-12).all()
    assert cover.cover_vertex_of.size == mesh.n_vertices + (~mesh.boundary_vertex_mask()).sum()


def test_flip_may_create_a_loop_edge():
    # the tufted cover of a grid corner ends with a degree-2 vertex whose last flip joins a vertex to itself
    idt = intrinsic_delaunay(sheared_grid(3), tufted=True)
    faces = idt.cover_vertex_of[idt.faces]
    loops = (faces == np.roll(faces, 1, axis=1)).any(axis=1)
    assert loops.any()
    assert (off_diagonal(idt.laplacian()) <= 1e-12).all()


def flat_needle_mesh():
    """A zero-area triangle on the boundary (its 180-degree angle faces a boundary edge: no flip cures it)."""
    return SurfaceMesh([[0, 0, 0], [1, 0, 0], [2, 0, 0], [1, -1, 0], [0.2, -1.5, 0], [1.8, -1.5, 0]],
                       [[0, 1, 2], [0, 3, 1], [1, 3, 2], [0, 4, 3], [3, 5, 2], [3, 4, 5]])


def test_a_degenerate_triangle_that_flips_cannot_fix_raises():
    with pytest.raises(DegenerateGeometryError, match="face 0"):
        intrinsic_delaunay(flat_needle_mesh())


def test_a_degenerate_triangle_inside_is_flipped_away():
    sphere = shapes.icosphere(1)
    V, F = np.array(sphere.positions), np.array(sphere.fv_indices())
    a, b, c = F[0]
    V[c] = 0.5 * (V[a] + V[b])                 # face 0 has zero area and a 180-degree angle at c
    idt = intrinsic_delaunay(SurfaceMesh(V, F))
    assert idt.n_flips >= 1
    assert (off_diagonal(idt.laplacian()) <= 1e-12).all()


@pytest.mark.parametrize("tufted", [False, True])
def test_mollification_makes_a_degenerate_mesh_usable(tufted):
    mesh = flat_needle_mesh()
    idt = intrinsic_delaunay(mesh, mollify_factor=1e-5, tufted=tufted)
    assert idt.mollify_epsilon > 0
    L = idt.laplacian()
    assert np.isfinite(L.data).all()
    # epsilon is the smallest shift making every triangle delta-valid: the worst corner has slack delta exactly
    # (delta = 1e-5 x the mean input edge length, over the cover's edges: interior edges count twice there)
    V, ev = np.asarray(mesh.positions), mesh.ev_indices()
    edge_length = np.linalg.norm(V[ev[:, 1]] - V[ev[:, 0]], axis=1)
    copies = np.where(mesh.boundary_edge_mask(), 1, 2) if tufted else np.ones_like(edge_length)
    delta = 1e-5 * (edge_length * copies).sum() / copies.sum()
    lengths = face_edge_lengths(V, mesh.fv_indices()) + idt.mollify_epsilon
    slack = lengths.sum(axis=1, keepdims=True) - 2 * lengths
    assert slack.min() == pytest.approx(delta, rel=1e-6, abs=0)
    if tufted:
        assert off_diagonal(L).max() <= 1e-10 * abs(L).max()
        # geometry-central takes delta from a slightly different mean edge length (epsilon 1.36e-5 vs our
        # 1.23e-5 here), and cotangents near a 180-degree angle scale like 1 / epsilon: agreement to 1e-3
        rl = robust_laplacian()
        L_ref, M_ref = rl.mesh_laplacian(np.asarray(mesh.positions), np.asarray(mesh.fv_indices()),
                                         mollify_factor=1e-5)
        assert relative_difference(L, L_ref) <= 1e-3
        assert relative_difference(idt.mass_matrix(), M_ref) <= 1e-3


def test_mollification_leaves_a_good_mesh_alone(spot):
    assert intrinsic_delaunay(spot, mollify_factor=1e-5).mollify_epsilon == 0.0
    with pytest.raises(MeshError, match="mollify_factor"):
        intrinsic_delaunay(spot, mollify_factor=-1.0)


@SETTINGS
@given(meshes(kind="boundary", max_points=60, relabel=True))
def test_mirror_multiplicity_halves_the_cover_exactly(mesh):
    idt = intrinsic_delaunay(mesh, tufted=True)
    weight = idt.mirror_multiplicity()
    assert set(np.unique(weight)) <= {0.0, 1.0, 2.0}
    assert weight.sum() == idt.faces.shape[0]                 # every face is stood for exactly once
    # the kept faces, weighted, give the folded Laplacian G^T A G / 2 of the whole cover
    G = idt.gradient_matrix()
    area = np.tile(0.5 * _double_areas(idt.lengths), 2)
    full = 0.5 * G.T @ sp.diags(area) @ G
    half = 0.5 * G.T @ sp.diags(area * np.tile(weight, 2)) @ G
    assert abs(half - full).max() <= 1e-10 * abs(full).max()
    assert intrinsic_delaunay(shapes.icosphere(1), tufted=True).mirror_multiplicity() is None   # closed: no cover


# ================================================================ the cotangent chain from lengths
def test_corner_cotangents_of_known_triangles_and_zero_area():
    cot, four_area = length_ops.corner_cotangents(np.array([5.0, 2.0, 0.0]), np.array([4.0, 1.0, 0.0]),
                                                  np.array([3.0, 1.0, 0.0]))
    np.testing.assert_allclose(cot[:, 0], [0.0, 0.75, 4 / 3], rtol=1e-15, atol=1e-15)   # 3-4-5: right angle at 0
    assert four_area.tolist()[:2] == [24.0, 0.0] and four_area[2] == 0.0
    assert cot[:, 1].tolist() == [-np.inf, np.inf, np.inf]            # flat: 180 degrees at corner 0
    assert np.isinf(cot[:, 2]).all()                                  # all sides 0: never raises


@SETTINGS
@given(meshes(kind="any", max_points=60, relabel=True))
def test_the_chain_from_lengths_equals_the_per_corner_assembly_and_libigl(mesh):
    faces, fh = mesh.fv_indices(), mesh.fh_indices()
    lengths = face_edge_lengths(mesh.positions, faces)
    cot = length_ops.cotangents_from_lengths(lengths)
    halfedge_cot = length_ops.halfedge_cotans_from_corners(fh, cot, mesh.n_halfedges)
    assert (halfedge_cot[mesh.boundary_halfedge_mask()] == 0).all()
    for i in range(3):                     # fh[:, i] is opposite corner i + 2
        assert np.array_equal(halfedge_cot[fh[:, i]], cot[:, (i + 2) % 3])
    weights = length_ops.edge_cotan_weights_from_halfedges(halfedge_cot)
    L = length_ops.laplacian_from_edge_weights(mesh.halfedge_tail, weights, mesh.n_vertices)
    per_corner = cotan_laplacian_from_lengths(faces, lengths, mesh.n_vertices)     # no halfedges: per triangle
    per_edge = cotan_laplacian_from_lengths(faces, lengths, mesh.n_vertices, face_halfedges=fh)
    assert relative_difference(L, per_corner) <= 1e-14 and relative_difference(L, per_edge) == 0
    assert L.has_canonical_format and L.nnz == mesh.n_halfedges + mesh.n_vertices
    igl = require_package("igl", reason="libigl is an independent reference")
    assert relative_difference(L, -igl.cotmatrix(mesh.positions, faces)) <= 1e-12
    areas = igl.doublearea(mesh.positions, faces) / 2          # from cross products: an independent formula
    np.testing.assert_allclose(length_ops.face_areas_from_lengths(lengths), areas, rtol=0, atol=1e-12 * areas.max())
    assert not length_ops.degenerate_triangles_from_lengths(lengths).any()


def test_laplacian_from_edge_weights_sums_repeated_edges_and_cancels_loops():
    # edges 0-1 twice (weights 1 and 2), a loop at vertex 2 (weight 5), edge 1-2 (weight 3)
    tail = np.array([0, 1, 1, 0, 2, 2, 1, 2])
    L = length_ops.laplacian_from_edge_weights(tail, [1.0, 2.0, 5.0, 3.0], 3).toarray()
    assert L.tolist() == [[3.0, -3.0, 0.0], [-3.0, 6.0, -3.0], [0.0, -3.0, 3.0]]
    with pytest.raises(MeshError, match="two entries per edge weight"):
        length_ops.laplacian_from_edge_weights([0, 1, 2], [1.0], 3)


@SETTINGS
@given(meshes(kind="any", max_points=60, relabel=True))
def test_flips_keep_cotangents_and_areas_equal_to_those_of_the_final_lengths(mesh):
    idt = intrinsic_delaunay(mesh)
    geometry = length_ops.triangle_geometry_from_lengths(idt.lengths, "clamp")
    scale = max(np.abs(geometry.cotangents).max(), 1.0)
    assert np.abs(idt.cotangents - geometry.cotangents).max() <= 1e-13 * scale
    np.testing.assert_allclose(idt.areas, geometry.areas, rtol=1e-14, atol=0)
    # the stored tails are those of the faces
    assert np.array_equal(idt.halfedge_tail[idt.face_halfedges], idt.faces)


def test_a_triangulation_without_tails_or_cotangents_gives_the_same_operators(bunnyhead):
    import dataclasses
    idt = intrinsic_delaunay(bunnyhead, tufted=True)
    bare = dataclasses.replace(idt, cotangents=None, areas=None, halfedge_tail=None)
    assert relative_difference(bare.laplacian(), idt.laplacian()) <= 1e-14
    for kind in ("barycentric", "voronoi", "galerkin"):
        assert relative_difference(bare.mass_matrix(kind), idt.mass_matrix(kind)) <= 1e-14
    assert relative_difference(bare.edge_cotan_weights(), idt.edge_cotan_weights()) <= 1e-14


def test_the_operators_live_in_operators_and_the_core_does_not_import_them():
    import subprocess
    import sys
    import halfedge.intrinsic as core_intrinsic
    for name in ("face_layouts_from_lengths", "gradient_matrix_from_lengths", "cotan_laplacian_from_lengths",
                 "mass_matrix_from_lengths"):
        assert not hasattr(core_intrinsic, name)              # one home: halfedge.operators.intrinsic
    code = ("import sys, halfedge, halfedge.intrinsic, halfedge.testing; "
            "print(any(k.startswith('halfedge.operators') for k in sys.modules))")
    assert subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          check=True).stdout.strip() == "False"


def test_docstring_examples_of_the_triangulation_module():
    import doctest
    import halfedge.intrinsic as core_intrinsic
    result = doctest.testmod(core_intrinsic, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0 and result.attempted > 3
