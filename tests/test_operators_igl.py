"""halfedge.operators against an independent implementation: libigl (python bindings 2.6).

libigl's conventions: ``igl.cotmatrix`` is negative semi-definite (ours is
``L = -igl.cotmatrix``); ``igl.grad`` has component-major rows (row ``c F + t``
is component c on face t; ours is ``3 t + c``); ``igl.massmatrix`` with
``igl.MASSMATRIX_TYPE_VORONOI`` is Meyer et al.'s mixed Voronoi area.
Everything must agree to 1e-12 relative (to the largest entry).
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from hypothesis import HealthCheck, given, settings

from conftest import require_package
from halfedge import operators as ops
from halfedge.testing import meshes

SETTINGS = settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
RTOL = 1e-12


@pytest.fixture(scope="module")
def igl():
    return require_package("igl", reason="libigl is the independent reference of these tests")


def arrays(mesh):
    return np.ascontiguousarray(mesh.positions), np.ascontiguousarray(mesh.fv_indices())


def relative_difference(a, b) -> float:
    if sp.issparse(a) or sp.issparse(b):
        a, b = sp.csr_matrix(a), sp.csr_matrix(b)
        return abs(a - b).max() / abs(b).max()
    a, b = np.asarray(a), np.asarray(b)
    return np.abs(a - b).max() / np.abs(b).max()


def component_major(G, n_faces):
    """Reorder our rows 3 t + c into libigl's c F + t."""
    return G[np.arange(3 * n_faces).reshape(n_faces, 3).T.ravel()]


def check_against_igl(igl, mesh):
    V, F = arrays(mesh)
    n_f = mesh.n_faces
    for method in ops.METHODS:
        assert relative_difference(ops.cotan_laplacian(mesh, method=method), -igl.cotmatrix(V, F)) < RTOL
        assert relative_difference(ops.mass_matrix(mesh, "voronoi", method=method),
                                   igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)) < RTOL
        assert relative_difference(ops.mass_matrix(mesh, "barycentric", method=method),
                                   igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_BARYCENTRIC)) < RTOL
        assert relative_difference(component_major(ops.gradient_matrix(mesh, method=method), n_f),
                                   igl.grad(V, F)) < RTOL
    assert relative_difference(ops.face_areas(mesh), igl.doublearea(V, F) / 2) < RTOL
    assert relative_difference(ops.corner_angles(mesh), igl.internal_angles(V, F)) < RTOL
    assert relative_difference(ops.face_normals(mesh), igl.per_face_normals(V, F, np.array([0.0, 0, 1]))) < RTOL
    for weighting, kind in (("area", igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_AREA),
                            ("angle", igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_ANGLE)):
        assert relative_difference(ops.vertex_normals(mesh, weighting), igl.per_vertex_normals(V, F, kind)) < RTOL


def test_against_libigl_on_the_real_meshes(igl, spot, bunnyhead):
    for mesh in (spot, bunnyhead):
        check_against_igl(igl, mesh)


@SETTINGS
@given(mesh=meshes(max_points=60, relabel=True))
def test_against_libigl_on_random_meshes(igl, mesh):
    check_against_igl(igl, mesh)


def test_libigl_sign_convention_is_the_opposite_of_ours(igl, spot):
    V, F = arrays(spot)
    eigenvalues = np.linalg.eigvalsh(igl.cotmatrix(V, F)[:200, :200].toarray())
    assert eigenvalues.max() <= 1e-10          # libigl: negative semi-definite
    assert (ops.cotan_laplacian(spot).diagonal() > 0).all()
