"""Solver failure modes get clear errors: which component, which source, which backend and what to try."""

import numpy as np
import pytest
import scipy.sparse as sp

import halfedge as he
from halfedge import operators as ops
from halfedge import shapes, solvers


def two_disks():
    disk = shapes.disk(3)
    V = np.vstack([disk.positions, disk.positions + [5.0, 0, 0]])
    F = np.vstack([disk.fv_indices(), disk.fv_indices() + disk.n_vertices])
    return he.SurfaceMesh(V, F), np.flatnonzero(disk.boundary_vertex_mask()), disk.n_vertices


def test_dirichlet_component_without_a_fixed_vertex_is_named():
    mesh, boundary, n = two_disks()
    with pytest.raises(ValueError, match=rf"component 1 \({n} vertices: {n}, {n + 1}, .*has no fixed vertex"):
        solvers.solve_laplace(mesh, fixed=boundary, values=0.0)
    # at the matrix level the rows of the free block are named
    with pytest.raises(np.linalg.LinAlgError, match=rf"connected block 1 of the matrix \(unknowns \[{n}, {n + 1}, .*\) has no fixed unknown"):
        solvers.DirichletSolver(ops.cotan_laplacian(mesh), boundary).solve(None, np.zeros(boundary.size))
    # one fixed vertex per component is enough
    u = solvers.solve_laplace(mesh, fixed=np.concatenate([boundary, boundary + n]), values=1.0)
    np.testing.assert_allclose(u, 1.0, rtol=0, atol=1e-12)


@pytest.mark.parametrize("t", [0.0, -1.0, np.nan, np.inf])
def test_heat_time_must_be_positive_and_finite(t):
    mesh = shapes.disk(3)
    with pytest.raises(ValueError, match="t_coef must be positive and finite"):
        solvers.HeatGeodesics(mesh, t_coef=t)
    with pytest.raises(ValueError, match="t_coef must be positive and finite"):
        solvers.geodesic_distance(mesh, 0, t_coef=t)
    with pytest.raises(ValueError, match="t_coef must be positive and finite"):
        solvers.geodesics_in_heat(mesh, 0, t_coef=t)
    with pytest.raises(ValueError, match="t must be a positive finite time step"):
        solvers.heat_diffusion(mesh, np.ones(mesh.n_vertices), t)


@pytest.mark.parametrize("sources", [[], np.array([], dtype=int), ()])
def test_empty_sources(sources):
    mesh = shapes.disk(3)
    with pytest.raises(ValueError, match="empty source set"):
        solvers.HeatGeodesics(mesh).distance(sources)
    with pytest.raises(ValueError, match="non-empty sequence"):
        solvers.geodesics_in_heat(mesh, sources)


@pytest.mark.parametrize("sources, where", [([0, 0], "items 0 and 1"), ([3, 5, 3], "items 0 and 2"),
                                            (np.array([7, 7]), "items 0 and 1")])
def test_repeated_sources(sources, where):
    # a repeated vertex got twice the heat: the distance of [0, 0, 5] was 0.058 off that of [0, 5]
    mesh = shapes.disk(4)
    v = int(np.asarray(sources)[0])
    with pytest.raises(ValueError, match=rf"source vertex {v} is given twice \({where}\)"):
        solvers.HeatGeodesics(mesh).distance(sources)
    with pytest.raises(ValueError, match=rf"source vertex {v} is given twice"):
        solvers.geodesics_in_heat(mesh, sources)
    with pytest.raises(ValueError, match=rf"source vertex {v} is given twice"):
        solvers.geodesic_distance(mesh, sources)


def test_out_of_range_sources_name_the_vertex():
    mesh = shapes.disk(3)
    with pytest.raises(he.IndexOutOfRangeError, match="source vertex 999 is out of range"):
        solvers.HeatGeodesics(mesh).distance([999])


@pytest.mark.parametrize("matrix", [[[1.0, 2.0], [2.0, 1.0]], [[1.0, 1.0], [1.0, 1.0]]])
def test_a_failed_factorization_names_the_backend_and_what_to_try(matrix):
    A = sp.csr_matrix(np.array(matrix))
    for backend in solvers.available_backends():
        if backend == "amg":
            continue
        with pytest.raises(np.linalg.LinAlgError, match=rf"the {backend} backend could not factor the matrix .*"
                                                       r"symmetric positive definite"):
            solvers.factorize(A, backend=backend)
