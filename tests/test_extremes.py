"""Numeric extremes: scale-invariant geometry is the same for a mesh scaled by 1e-150 and 1e150.

Angles, cotangents, normals and the smallest / largest angle of ``halfedge
info`` are computed on edges scaled by a power of two before any square, so
that they neither under- nor overflow; beyond the float range a clear error.
"""

import numpy as np
import pytest

import halfedge as he
from halfedge import operators as ops
from halfedge.errors import DegenerateGeometryError
from halfedge import shapes
from halfedge.apps.info import summary
from halfedge.modeling import mesh_quality
from halfedge.operators import circulation

SCALES = (1e-150, 1e150, 2.0 ** -490, 1e300)
RTOL = 1e-12


def meshes():
    rng = np.random.default_rng(7)
    sphere = shapes.icosphere(2)
    torus = shapes.torus(12, 8)
    disk = shapes.disk(4)
    return [m.with_positions(m.positions * [1.0, 0.7, 0.4] + rng.normal(0, 0.02, m.positions.shape))
            for m in (sphere, torus, disk)]


def quantities(mesh):
    return {
        "corner_angles": ops.corner_angles(mesh),
        "halfedge_cotans": ops.halfedge_cotans(mesh),
        "edge_cotan_weights": ops.edge_cotan_weights(mesh),
        "face_normals": ops.face_normals(mesh),
        "vertex_normals area": ops.vertex_normals(mesh, "area"),
        "vertex_normals angle": ops.vertex_normals(mesh, "angle"),
    }


@pytest.mark.parametrize("scale", SCALES)
def test_angles_cotangents_normals_are_scale_invariant(scale):
    for mesh in meshes():
        base = quantities(mesh)
        scaled = quantities(mesh.with_positions(mesh.positions * scale))
        for name, value in base.items():
            got = scaled[name]
            assert np.isfinite(got).all(), name
            # relative to each value; cotangents near a right angle are near 0, so relative to the largest
            atol = RTOL * float(np.abs(value).max()) if "cot" in name else RTOL
            np.testing.assert_allclose(got, value, rtol=RTOL, atol=atol, err_msg=name)


@pytest.mark.parametrize("scale", SCALES)
def test_info_angles_and_lengths_are_scale_invariant(scale):
    for mesh in meshes():
        s0 = summary(mesh)
        s1 = summary(mesh.with_positions(mesh.positions * scale))
        for key in ("smallest_angle_deg", "largest_angle_deg"):
            np.testing.assert_allclose(s1[key], s0[key], rtol=RTOL, atol=0, err_msg=key)
        assert s1["obtuse_faces"] == s0["obtuse_faces"]
        assert len(s1["degenerate_faces"]) == len(s0["degenerate_faces"]) == 0
        np.testing.assert_allclose(s1["edge_length_max"] / scale, s0["edge_length_max"], rtol=1e-12, atol=0)


def test_the_issues_triangle_near_1e308():
    # largest angle 135 degrees; the squared lengths overflowed and info said 90
    corners = np.array([[0, 0, 0], [1, 0, 0], [-1, 1, 0]], float)
    for scale in (1.0, 1e-150, 1e150, 1e300, 8e307):
        s = summary(he.SurfaceMesh(corners * scale, [[0, 1, 2]]))
        np.testing.assert_allclose(s["largest_angle_deg"], 135.0, rtol=1e-12, atol=0)
        np.testing.assert_allclose(s["smallest_angle_deg"], np.degrees(np.arctan2(1, 3)), rtol=1e-12, atol=0)
        q = mesh_quality(he.SurfaceMesh(corners * scale, [[0, 1, 2]]))
        np.testing.assert_allclose(q["max_angle_deg"], 135.0, rtol=1e-12, atol=0)
        np.testing.assert_allclose(q["edge_length_max"], np.sqrt(5) * scale, rtol=1e-12, atol=0)


def test_edge_vectors_that_overflow_give_a_clear_error():
    corners = np.array([[0, 0, 0], [1, 0, 0], [-1, 1, 0]], float) * 1e308
    with pytest.raises(he.NonFiniteCoordinatesError, match="coordinates out of range: the edge vectors of face 0"):
        summary(he.SurfaceMesh(corners, [[0, 1, 2]]))


@pytest.mark.parametrize("scale", (1e-150, 1e150))
def test_the_circulation_path_is_scale_invariant_too(scale):
    mesh = meshes()[0]
    big = mesh.with_positions(mesh.positions * scale)
    for h in range(0, mesh.n_halfedges, 37):
        np.testing.assert_allclose(circulation.halfedge_cotan(big, h), circulation.halfedge_cotan(mesh, h),
                                   rtol=1e-11, atol=1e-12)
    for f in range(0, mesh.n_faces, 29):
        np.testing.assert_allclose(list(circulation.face_normal(big, f)), list(circulation.face_normal(mesh, f)),
                                   rtol=RTOL, atol=RTOL)


def test_ordinary_meshes_are_unchanged_bit_for_bit():
    # the rescue path runs only where a square could under- or overflow: elsewhere the same bits as before
    mesh = meshes()[1]
    geo = ops.geometry.raw_face_geometry(mesh, "test")
    assert not geo.exponent.any()
    assert geo.scaled_cross is geo.cross and geo.scaled_two_area is geo.two_area


def test_flat_faces_of_a_huge_mesh_are_still_degenerate():
    V = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0]], float)
    F = [[0, 1, 3], [1, 2, 3], [0, 2, 1]]
    for scale in (1.0, 1e-150, 1e150):
        assert ops.degenerate_faces(he.SurfaceMesh(V * scale, F)).tolist() == [2]


def test_cotangents_of_huge_coordinates_are_the_unscaled_ones():
    mesh = shapes.icosphere(2)
    huge = mesh.with_positions(np.asarray(mesh.positions) * 1e200)
    np.testing.assert_allclose(ops.halfedge_cotans(huge), ops.halfedge_cotans(mesh), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("scale", [1e-200, 1e-300])
def test_cotangents_of_tiny_coordinates_say_they_are_out_of_range(scale):
    mesh = shapes.icosphere(2)
    tiny = mesh.with_positions(np.asarray(mesh.positions) * scale)
    with pytest.raises(DegenerateGeometryError, match="coordinates are out of range"):
        ops.cotan_laplacian(tiny)
    with pytest.raises(DegenerateGeometryError, match="coordinates are out of range"):
        ops.halfedge_cotans(tiny)
