"""The readable heat method (halfedge.solvers.geodesics_in_heat) against the fast one and against truth.

``HeatGeodesics(mesh, intrinsic_delaunay=False)`` runs the same method on
the mesh's own triangles through other code: in-plane frames, a
transposed-gradient divergence, decoupled rows instead of eliminated ones,
batches. The two must agree to 1e-10 of the maximum distance on every mesh,
with one and with several sources; the reference itself is checked against
exact distances so that the pair cannot be wrong together.
"""

import warnings

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

import halfedge as he
from conftest import require_package
from halfedge import operators as ops
from halfedge.solvers import HeatGeodesics, geodesics_in_heat
from halfedge.testing import meshes

TOLERANCE = 1e-10        # relative to the maximum distance


def max_difference(a, b):
    """max |a - b| / max |b| over the finite entries; the infinite ones must coincide."""
    assert np.array_equal(np.isinf(a), np.isinf(b))
    finite = np.isfinite(b)
    return np.abs(a[finite] - b[finite]).max() / np.abs(b[finite]).max()


def fast(mesh, sources, t_coef=1.0):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")         # obtuse meshes: the fast solver warns, the reference does not
        return HeatGeodesics(mesh, t_coef=t_coef, intrinsic_delaunay=False).distance(sources)


@pytest.mark.parametrize("name", ["spot", "bunnyhead"])
def test_equals_heat_geodesics_on_the_real_meshes(name, request):
    mesh = request.getfixturevalue(name)
    rng = np.random.default_rng(7)
    for sources in (0, mesh.n_vertices - 1, rng.choice(mesh.n_vertices, 3, replace=False).tolist(),
                    rng.choice(mesh.n_vertices, 12, replace=False)):
        d = geodesics_in_heat(mesh, sources)
        assert max_difference(d, fast(mesh, sources)) <= TOLERANCE, sources
        assert np.isfinite(d).all() and d.max() > 0


@pytest.mark.parametrize("t_coef", [0.5, 4.0])
def test_equals_heat_geodesics_at_other_times(spot, t_coef):
    assert max_difference(geodesics_in_heat(spot, [5, 900], t_coef), fast(spot, [5, 900], t_coef)) <= TOLERANCE


@settings(max_examples=40, deadline=None)
@given(meshes(kind="any", min_points=4, max_points=80, relabel=True), st.data())
def test_equals_heat_geodesics_on_random_meshes(mesh, data):
    n = mesh.n_vertices
    one = data.draw(st.integers(0, n - 1), label="source")
    several = data.draw(st.lists(st.integers(0, n - 1), min_size=2, max_size=5, unique=True), label="sources")
    for sources in (one, several):
        assert max_difference(geodesics_in_heat(mesh, sources), fast(mesh, sources)) <= TOLERANCE


def test_equals_heat_geodesics_on_two_components_and_an_isolated_vertex():
    a = he.shapes.icosphere(2)
    V = np.vstack([a.positions, np.asarray(a.positions) + [5.0, 0, 0], [[9.0, 9.0, 9.0]]])
    mesh = he.SurfaceMesh(V, np.vstack([a.fv_indices(), a.fv_indices() + a.n_vertices]))
    isolated = mesh.n_vertices - 1
    for sources in (3, [3, a.n_vertices + 8], [3, isolated]):
        d = geodesics_in_heat(mesh, sources)
        assert max_difference(d, fast(mesh, sources)) <= TOLERANCE
    assert np.isinf(geodesics_in_heat(mesh, 3)[a.n_vertices:]).all()
    assert geodesics_in_heat(mesh, [3, isolated])[isolated] == 0.0


def test_the_steps_are_the_practicals(spot):
    """Rebuild the three steps from the operators by hand, with the practical's M U0 (U0 = 1 at the
    source): one source, so the same X and the same distance as the integrated delta."""
    s = 17
    L, M = ops.cotan_laplacian(spot), ops.mass_matrix(spot)
    t = np.linalg.norm(ops.edge_vectors(spot), axis=1).mean() ** 2
    u0 = np.zeros(spot.n_vertices)
    u0[s] = 1.0
    u = np.linalg.solve((M + t * L).toarray(), M @ u0)
    g = ops.gradient(spot, u)
    X = -g / np.linalg.norm(g, axis=1, keepdims=True)
    # least squares: min sum_t a_t |grad phi - X|^2 <=> L phi = -div(X) / 2 (the practical's divergence)
    b = -0.5 * ops.divergence(spot, X)
    keep = np.arange(spot.n_vertices) != s
    phi = np.zeros(spot.n_vertices)
    phi[keep] = np.linalg.solve(L.toarray()[keep][:, keep], b[keep])
    assert max_difference(geodesics_in_heat(spot, s), phi) <= TOLERANCE


def test_against_exact_geodesics(spot, bunnyhead):
    pygeodesic = require_package("pygeodesic.geodesic")
    for mesh, limit in ((spot, 0.010), (bunnyhead, 0.016)):
        V, F = np.asarray(mesh.positions, dtype=np.float64), np.asarray(mesh.fv_indices(), dtype=np.int64)
        exact, _ = pygeodesic.PyGeodesicAlgorithmExact(V, F).geodesicDistances(np.array([0]))
        d = geodesics_in_heat(mesh, 0)
        assert d[0] == 0.0
        assert np.abs(d - exact).mean() / exact.max() <= limit


def test_great_circles_on_the_sphere():
    mesh = he.shapes.icosphere(4)
    P = np.asarray(mesh.positions)
    great_circle = np.arccos(np.clip(P @ P[0], -1.0, 1.0))
    assert np.abs(geodesics_in_heat(mesh, 0) - great_circle).mean() / np.pi < 0.006


def test_several_sources_are_near_the_nearest_one(spot):
    d = geodesics_in_heat(spot, [0, 1000, 2000])
    single = np.stack([geodesics_in_heat(spot, s) for s in (0, 1000, 2000)])
    assert np.abs(d - single.min(axis=0)).mean() <= 0.015 * d.max()


def test_bad_input():
    mesh = he.shapes.icosphere(1)
    with pytest.raises(he.IndexOutOfRangeError, match="source vertex 42"):
        geodesics_in_heat(mesh, 42)
    with pytest.raises(he.IndexOutOfRangeError, match="source vertex -1"):
        geodesics_in_heat(mesh, [0, -1])
    with pytest.raises(ValueError, match="non-empty sequence of vertex ids"):
        geodesics_in_heat(mesh, [])
    with pytest.raises(ValueError, match="non-empty sequence of vertex ids"):
        geodesics_in_heat(mesh, [0.5])
    with pytest.raises(ValueError, match="t_coef"):
        geodesics_in_heat(mesh, 0, t_coef=0.0)
    with pytest.raises(he.NotATriangleMeshError, match="face 0 has 4 vertices"):
        geodesics_in_heat(he.shapes.grid(3, 3, quads=True), 0)


def test_the_reference_reads_as_the_papers_steps():
    """About forty lines, the four steps named in order (geometry-central's computeDistance)."""
    import inspect
    from halfedge.solvers import heat_reference
    source = inspect.getsource(heat_reference.geodesics_in_heat)
    body = source[source.index('"""', source.index('"""') + 3) + 3:]
    code = [line for line in body.splitlines() if line.strip() and not line.strip().startswith("#")]
    assert len(code) <= 40, len(code)
    steps = ["# === Build RHS", "# === Solve heat flow", "# === Normalize gradient", "# === Solve Poisson"]
    positions = [body.index(step) for step in steps]
    assert positions == sorted(positions)
