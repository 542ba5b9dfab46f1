"""halfedge.operators.circulation: the practical's loops equal the vectorized operators.

The circulation module is the readable specification; these tests hold it
equal to the vectorized numpy paths (1e-12 relative to the largest entry,
and the same stored pattern for matrices) on hypothesis meshes of every
kind and on spot / bunnyhead, through both entry points: the public
operators' ``method="circulation"`` and the module's own functions.
"""

from __future__ import annotations

import doctest
import math
import re

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import halfedge as he
from halfedge import operators as ops
from halfedge import shapes
from halfedge.operators import circulation
from halfedge.operators.circulation import Vec3
from halfedge.testing import meshes

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
FEW = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])
SEEDS = st.integers(0, 2**32 - 1)
ANY = meshes(max_points=60, relabel=True)
RTOL = 1e-12


def assert_close(actual, expected, rtol=RTOL, what=""):
    """``max |actual - expected| <= rtol * max |expected|``, and the same stored pattern for matrices."""
    if sp.issparse(actual) or sp.issparse(expected):
        actual, expected = sp.csr_matrix(actual), sp.csr_matrix(expected)
        assert actual.shape == expected.shape, what
        assert actual.has_canonical_format and expected.has_canonical_format, what
        assert np.array_equal(actual.indptr, expected.indptr), f"{what}: row pointers differ"
        assert np.array_equal(actual.indices, expected.indices), f"{what}: column indices differ"
        diff, scale = np.abs(actual.data - expected.data).max(initial=0), np.abs(expected.data).max(initial=0)
    else:
        actual, expected = np.asarray(actual, float), np.asarray(expected, float)
        assert actual.shape == expected.shape, f"{what}: shape {actual.shape} != {expected.shape}"
        diff = np.abs(actual - expected).max(initial=0)
        scale = np.abs(expected).max(initial=0)
    assert diff <= rtol * max(scale, 1e-300), f"{what}: max difference {diff:.3g} (scale {scale:.3g})"


def random_values(seed, shape):
    return np.random.default_rng(seed).normal(size=shape)


def assert_paths_agree(mesh, seed=0):
    """Every public operator: method="circulation" equals method="vectorized"."""
    f = random_values(seed, (mesh.n_vertices, 2))
    U = random_values(seed + 1, (mesh.n_faces, 3))
    for name, call in [
        ("cotan_laplacian", lambda m: ops.cotan_laplacian(mesh, method=m)),
        ("mass barycentric", lambda m: ops.mass_matrix(mesh, "barycentric", method=m)),
        ("mass voronoi", lambda m: ops.mass_matrix(mesh, "voronoi", method=m)),
        ("gradient_matrix", lambda m: ops.gradient_matrix(mesh, method=m)),
        ("divergence_matrix", lambda m: ops.divergence_matrix(mesh, method=m)),
        ("curl_matrix", lambda m: ops.curl_matrix(mesh, method=m)),
        ("gradient", lambda m: ops.gradient(mesh, f, method=m)),
        ("divergence", lambda m: ops.divergence(mesh, U, method=m)),
        ("curl", lambda m: ops.curl(mesh, U, method=m)),
        ("rotate", lambda m: ops.rotate(mesh, U, method=m)),
        ("laplace_beltrami", lambda m: ops.laplace_beltrami(mesh, f, method=m)),
        ("laplace_beltrami voronoi", lambda m: ops.laplace_beltrami(mesh, f, "voronoi", method=m)),
    ]:
        assert_close(call("circulation"), call("vectorized"), RTOL, name)


def assert_module_matches_bulk(mesh, seed=0):
    """The module's functions, called directly, equal the vectorized operators and bulk arrays."""
    f = random_values(seed, mesh.n_vertices)
    U = random_values(seed + 1, (mesh.n_faces, 3))
    assert_close(circulation.cotan_laplacian(mesh), ops.cotan_laplacian(mesh), what="cotan_laplacian")
    for kind in ops.MASS_KINDS:
        assert_close(circulation.mass_matrix(mesh, kind), ops.mass_matrix(mesh, kind), what=f"mass {kind}")
    assert_close(circulation.gradient_matrix(mesh), ops.gradient_matrix(mesh), what="gradient_matrix")
    assert_close(circulation.divergence_matrix(mesh), ops.divergence_matrix(mesh), what="divergence_matrix")
    assert_close(circulation.curl_matrix(mesh), ops.curl_matrix(mesh), what="curl_matrix")
    assert_close(circulation.gradient(mesh, f), ops.gradient(mesh, f), what="gradient")
    assert_close(circulation.divergence(mesh, U), ops.divergence(mesh, U), what="divergence")
    assert_close(circulation.curl(mesh, U), ops.curl(mesh, U), what="curl")
    assert_close(circulation.rotate(mesh, U), ops.rotate(mesh, U), what="rotate")


# ===================================================== the two paths are equal


@SETTINGS
@given(ANY, SEEDS)
def test_circulation_and_vectorized_paths_agree(mesh, seed):
    assert_paths_agree(mesh, seed)


@FEW
@given(ANY, SEEDS)
def test_circulation_module_called_directly_matches_the_vectorized_operators(mesh, seed):
    assert_module_matches_bulk(mesh, seed)


def test_circulation_and_vectorized_paths_agree_on_real_meshes(spot, bunnyhead):
    for mesh in (spot, bunnyhead):
        assert_paths_agree(mesh, seed=7)
        assert_module_matches_bulk(mesh, seed=8)


# ==================================================== per-element geometry


@FEW
@given(ANY)
def test_per_element_geometry_matches_the_bulk_arrays(mesh):
    each = [circulation.halfedge_cotan(mesh, h) for h in range(mesh.n_halfedges)]
    assert_close(each, ops.halfedge_cotans(mesh), RTOL, "halfedge cotangents (vectors vs lengths)")
    assert all(each[h] == 0.0 for h in np.flatnonzero(mesh.boundary_halfedge_mask()))
    normals = [tuple(circulation.face_normal(mesh, t)) for t in range(mesh.n_faces)]
    assert_close(normals, ops.face_normals(mesh), RTOL, "face normals")
    areas = [circulation.face_area(mesh, t) for t in range(mesh.n_faces)]
    assert_close(areas, ops.face_areas(mesh), RTOL, "face areas")
    assert_close([circulation.double_area(mesh, t) for t in range(mesh.n_faces)], 2 * ops.face_areas(mesh),
                 RTOL, "double areas")
    vectors = [tuple(circulation.halfedge_vector(mesh, h)) for h in range(mesh.n_halfedges)]
    assert_close(vectors, ops.edge_vectors(mesh), 0, "edge vectors")
    for kind in ops.MASS_KINDS:
        each = [circulation.vertex_area(mesh, v, kind) for v in range(mesh.n_vertices)]
        assert_close(each, ops.mass_matrix(mesh, kind).diagonal(), RTOL, f"vertex areas {kind}")


def test_per_element_geometry_of_a_known_triangle():
    # the 3-4-5 right triangle: right angle at vertex 0, area 6
    mesh = he.SurfaceMesh([[0, 0, 0], [3, 0, 0], [0, 4, 0]], [[0, 1, 2]])
    assert circulation.face_area(mesh, 0) == 6.0
    assert tuple(circulation.face_normal(mesh, 0)) == (0.0, 0.0, 1.0)
    h = mesh.halfedge_of_face(0)                       # 0 -> 1, opposite vertex 2 (cot = 4 / 3)
    assert tuple(circulation.halfedge_vector(mesh, h)) == (3.0, 0.0, 0.0)
    assert math.isclose(circulation.halfedge_cotan(mesh, h), 4 / 3, rel_tol=1e-15, abs_tol=0)
    assert circulation.halfedge_cotan(mesh, mesh.twin(h)) == 0.0          # boundary halfedge
    assert math.isclose(circulation.halfedge_cotan(mesh, mesh.next(mesh.next(h))), 3 / 4,
                        rel_tol=1e-15, abs_tol=0)  # 2 -> 0, opposite vertex 1
    # Voronoi: the right angle at 0 is not obtuse; the circumcentre is the midpoint of 1-2
    assert [circulation.vertex_area(mesh, v, "voronoi") for v in range(3)] == pytest.approx(
        [3.0, 1.5, 1.5], rel=1e-15, abs=0)
    assert [circulation.vertex_area(mesh, v) for v in range(3)] == pytest.approx([2.0] * 3, rel=1e-15, abs=0)


def test_vec3_arithmetic_reads_like_the_formulas():
    u, v = Vec3(1.0, 2.0, 3.0), Vec3(-2.0, 0.5, 4.0)
    assert tuple(u + v) == (-1.0, 2.5, 7.0) and tuple(u - v) == (3.0, 1.5, -1.0)
    assert tuple(2 * u) == tuple(u * 2) == (2.0, 4.0, 6.0) and tuple(-u) == (-1.0, -2.0, -3.0)
    assert tuple(u / 2) == (0.5, 1.0, 1.5)
    assert u.dot(v) == 11.0
    assert tuple(u.cross(v)) == tuple(np.cross(list(u), list(v)))
    assert u.cross(v).dot(u) == 0.0 and u.norm() == math.sqrt(14.0)
    assert repr(Vec3(1.0, 0.0, -1.0)) == "Vec3(1.0, 0.0, -1.0)"
    with pytest.raises(AttributeError):
        u.w = 1.0                                      # __slots__: a typo is an error


# ==================================================================== errors


def flat_with_degenerate_face():
    """A flat strip of four triangles; face 2 = (0, 2, 1) has collinear vertices (zero area)."""
    vertices = [[0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0], [3, 1, 0]]
    return he.SurfaceMesh(vertices, [[0, 1, 3], [1, 2, 3], [0, 2, 1], [2, 4, 3]])


@pytest.mark.parametrize("call", [
    lambda m: circulation.cotan_laplacian(m),
    lambda m: circulation.gradient(m, np.zeros(m.n_vertices)),
    lambda m: circulation.gradient_matrix(m),
    lambda m: circulation.divergence(m, np.zeros((m.n_faces, 3))),
    lambda m: circulation.divergence_matrix(m),
    lambda m: circulation.rotate(m, np.zeros((m.n_faces, 3))),
    lambda m: circulation.mass_matrix(m, "voronoi"),
    lambda m: circulation.face_normal(m, 2),
    lambda m: circulation.halfedge_cotan(m, m.halfedge_of_face(2)),
], ids=["L", "grad", "G", "div", "D", "rot", "M voronoi", "normal", "cotan"])
def test_a_degenerate_face_raises_naming_it_unless_clamped(call):
    mesh = flat_with_degenerate_face()
    with pytest.raises(he.DegenerateGeometryError, match=r"face 2 is degenerate.*degenerate='clamp'"):
        call(mesh)


def test_clamped_direct_calls_equal_the_clamped_operators():
    mesh = flat_with_degenerate_face()
    assert_close(circulation.cotan_laplacian(mesh, "clamp"), ops.cotan_laplacian(mesh, degenerate="clamp"),
                 what="L")
    assert_close(circulation.gradient_matrix(mesh, "clamp"), ops.gradient_matrix(mesh, degenerate="clamp"),
                 what="G")
    assert_close(circulation.mass_matrix(mesh, "voronoi", "clamp"),
                 ops.mass_matrix(mesh, "voronoi", degenerate="clamp"), what="M")
    # what never divides by an area never raises
    circulation.curl_matrix(mesh)
    circulation.mass_matrix(mesh)
    assert circulation.face_area(mesh, 2) == 0.0
    with pytest.raises(ValueError, match="kind"):
        circulation.vertex_area(mesh, 0, "lumped")


# ========================================================= the module reads


def test_the_module_docstring_table_lists_every_function_in_question_order():
    doc = circulation.__doc__
    table = doc[doc.index("question"):doc.index("Notation")]
    listed = re.findall(r":func:`(\w+)`", table)
    functions = [name for name in circulation.__all__ if callable(getattr(circulation, name))
                 and name not in ("Vec3", "vertex_positions")]
    assert sorted(listed) == sorted(functions)
    # defined in the file in the order the table gives (the practical's question order)
    import inspect
    lines = {name: inspect.getsourcelines(getattr(circulation, name))[1] for name in functions}
    questions = re.findall(r"^(Q\d+)\s+.*?(?=^Q\d|\Z)", table, flags=re.S | re.M)
    assert questions == ["Q2", "Q3", "Q4", "Q5", "Q6"]
    blocks = re.split(r"^Q\d+\s", table, flags=re.M)[1:]
    first_line = [min(lines[n] for n in re.findall(r":func:`(\w+)`", block)) for block in blocks]
    assert first_line == sorted(first_line)


def test_docstring_examples():
    result = doctest.testmod(circulation, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0 and result.attempted > 10


def test_shapes_of_results_and_a_mesh_without_faces():
    mesh = he.SurfaceMesh(np.zeros((2, 3)), np.zeros((0, 3), dtype=int))
    assert circulation.gradient(mesh, [1.0, 2.0]).shape == (0, 3)
    assert circulation.rotate(mesh, np.zeros((0, 3))).shape == (0, 3)
    assert circulation.divergence(mesh, np.zeros((0, 3))).tolist() == [0.0, 0.0]
    assert circulation.cotan_laplacian(mesh).nnz == 2                   # the zero diagonal
    sphere = shapes.icosphere(1)
    assert circulation.gradient(sphere, np.zeros(sphere.n_vertices)).shape == (sphere.n_faces, 3)
