"""halfedge.solvers parameterization: Tutte, harmonic maps, LSCM, distortion.

* Tutte embeddings flip no triangle on bunnyhead and on hypothesis disks
  (flat Delaunay disks and the same disks lifted onto random bumps,
  relabelled) with uniform and mean-value weights; the uniform weights put
  every interior vertex at the mean of its neighbours; the mean-value
  weights reproduce a flat disk with a convex boundary; circulation and
  vectorized mean-value weights agree; the boundary goes onto the circle by
  arc length, or onto the square with vertices on its corners;
* ``harmonic_map`` equals ``igl.harmonic``; ``lscm`` with two pins equals
  ``igl.lscm`` with the same pins to 1e-8 (bunnyhead, lifted hypothesis
  disks, a disk with holes); LSCM is exact (a similarity) on flat meshes and
  its energy is minimal;
* the distortion measures on known maps (identity, stretch, flip);
* not a disk (closed, two boundary loops, genus 1 with a boundary, two
  components, an isolated vertex), bad pins: clear errors.
"""

from __future__ import annotations

import doctest

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import halfedge as he
from conftest import require_package
from halfedge import shapes, solvers
from halfedge.solvers import parameterization
from halfedge.testing import delaunay_disks, meshes

SETTINGS = settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
FEW = settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.too_slow])


def signed_areas(mesh, uv):
    q = uv[mesh.fv_indices()]
    a, b = q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]
    return 0.5 * (a[:, 0] * b[:, 1] - a[:, 1] * b[:, 0])


@st.composite
def lifted_disks(draw, **kwargs):
    """Delaunay disks lifted onto a random smooth bump: curved disks (z = a sum of Gaussians)."""
    disk = draw(delaunay_disks(**kwargs))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1), label="bumps"))
    x = np.array(disk.positions)
    for centre, height in zip(rng.uniform(-0.8, 0.8, (3, 2)), rng.uniform(-0.6, 0.6, 3)):
        x[:, 2] += height * np.exp(-np.sum((x[:, :2] - centre) ** 2, axis=1) / 0.2)
    return disk.with_positions(x)


# ================================================================ Tutte
@SETTINGS
@given(st.one_of(delaunay_disks(max_points=80, relabel=True), lifted_disks(max_points=80, relabel=True)),
       st.sampled_from(["uniform", "mean_value"]))
def test_tutte_flips_no_triangle_on_hypothesis_disks(mesh, weights):
    uv = solvers.tutte_embedding(mesh, weights=weights)
    assert np.all(signed_areas(mesh, uv) > 0)
    assert not solvers.parameterization_distortion(mesh, uv).flipped.any()


@pytest.mark.parametrize("weights", ["mean_value", "uniform"])
@pytest.mark.parametrize("boundary", ["circle", "square"])
def test_tutte_flips_no_triangle_on_bunnyhead(bunnyhead, weights, boundary):
    uv = solvers.tutte_embedding(bunnyhead, boundary, weights)
    assert np.all(signed_areas(bunnyhead, uv) > 0)
    inside = ~bunnyhead.boundary_vertex_mask()
    assert np.all(np.abs(uv[inside]).max(axis=1) < 1)                    # strictly inside the polygon


def test_uniform_tutte_is_the_mean_of_the_neighbours(bunnyhead):
    uv = solvers.tutte_embedding(bunnyhead, weights="uniform")
    for v in range(0, bunnyhead.n_vertices, 7):
        if not bunnyhead.is_boundary_vertex(v):
            ring = list(bunnyhead.adjacent_vertices(v))
            np.testing.assert_allclose(uv[v], uv[ring].mean(axis=0), rtol=0, atol=1e-12)


@FEW
@given(delaunay_disks(min_points=10, max_points=60, relabel=True))
def test_mean_value_weights_reproduce_a_flat_disk_with_convex_boundary(disk):
    # Floater's mean-value coordinates are exact for planar points: with the boundary at its own
    # positions, the interior comes back where it was (delaunay_disks have a convex boundary)
    vertices = np.array(disk.boundary_loop_vertices()[0])
    L = parameterization._weight_matrix(disk, "mean_value")
    uv = parameterization._solve_fixed(L, vertices, disk.positions[vertices, :2], False, "auto")
    np.testing.assert_allclose(uv, disk.positions[:, :2], rtol=0, atol=1e-10)


@SETTINGS
@given(meshes(max_points=40, relabel=True))
def test_mean_value_weights_circulation_equals_vectorized(mesh):
    mesh = mesh if mesh.is_triangle_mesh() else mesh.triangulated()
    a = solvers.mean_value_weights(mesh)
    b = solvers.mean_value_weights(mesh, method="circulation")
    np.testing.assert_allclose(b, a, rtol=1e-12, atol=0)
    assert np.all(a > 0)


def test_boundary_on_the_circle_by_arc_length_and_on_the_square(bunnyhead):
    vertices, uv = solvers.boundary_loop_positions(bunnyhead, "circle")
    assert sorted(vertices.tolist()) == sorted(bunnyhead.boundary_loop_vertices()[0])
    np.testing.assert_allclose(np.linalg.norm(uv, axis=1), 1.0, rtol=0, atol=1e-15)
    x = bunnyhead.positions[vertices]
    lengths = np.linalg.norm(np.roll(x, -1, axis=0) - x, axis=1)
    steps = np.mod(np.diff(np.arctan2(uv[:, 1], uv[:, 0]), append=np.arctan2(uv[0, 1], uv[0, 0])), 2 * np.pi)
    np.testing.assert_allclose(steps, 2 * np.pi * lengths / lengths.sum(), rtol=1e-10, atol=1e-13)
    vertices, uv = solvers.boundary_loop_positions(bunnyhead, "square")
    corners = {(1.0, -1.0), (1.0, 1.0), (-1.0, 1.0), (-1.0, -1.0)}
    assert corners <= {tuple(p) for p in uv.tolist()}
    assert np.all(np.isclose(np.abs(uv), 1.0, rtol=0, atol=1e-15).any(axis=1))   # on a side


def test_harmonic_map_against_libigl(bunnyhead):
    igl = require_package("igl", reason="libigl's harmonic is the reference")
    V, F = np.ascontiguousarray(bunnyhead.positions), np.ascontiguousarray(bunnyhead.fv_indices())
    vertices, uv = solvers.boundary_loop_positions(bunnyhead, "circle")
    ours = solvers.harmonic_map(bunnyhead)
    np.testing.assert_allclose(ours, igl.harmonic(V, F, vertices, uv, 1), rtol=0, atol=1e-10)
    np.testing.assert_allclose(ours, solvers.tutte_embedding(bunnyhead, weights="cotan"), rtol=0, atol=1e-12)
    b = np.array([3, 40, 500])
    bc = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 2.0]])
    np.testing.assert_allclose(solvers.harmonic_map(bunnyhead, fixed=b, fixed_uv=bc),
                               igl.harmonic(V, F, b, bc, 1), rtol=0, atol=1e-10)


# ================================================================ LSCM
def two_pins(mesh):
    loop = mesh.boundary_loop_vertices()[0]
    return np.array([loop[0], loop[len(loop) // 2]]), np.array([[0.0, 0.0], [1.0, 0.0]])


def test_lscm_equals_libigl_with_the_same_two_pins(bunnyhead):
    igl = require_package("igl", reason="libigl's lscm is the reference")
    V, F = np.ascontiguousarray(bunnyhead.positions), np.ascontiguousarray(bunnyhead.fv_indices())
    b, bc = two_pins(bunnyhead)
    theirs = igl.lscm(V, F, b, bc)[0]
    ours = solvers.lscm(bunnyhead, b, bc)
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-8)             # measured 1.7e-13
    assert np.abs(ours - theirs).max() < 1e-10
    assert not solvers.parameterization_distortion(bunnyhead, ours).flipped.any()


@FEW
@given(st.one_of(lifted_disks(min_points=12, max_points=80, relabel=True),
                 meshes(kind="multi_boundary", max_points=80, relabel=True)))
def test_lscm_equals_libigl_on_hypothesis_meshes(mesh):
    igl = require_package("igl", reason="libigl's lscm is the reference")
    mesh = mesh if mesh.is_triangle_mesh() else mesh.triangulated()
    V, F = np.ascontiguousarray(mesh.positions), np.ascontiguousarray(mesh.fv_indices())
    b, bc = two_pins(mesh)
    np.testing.assert_allclose(solvers.lscm(mesh, b, bc), igl.lscm(V, F, b, bc)[0], rtol=0, atol=1e-8)


def test_lscm_is_a_similarity_on_flat_meshes_and_its_energy_is_minimal(bunnyhead):
    disk = shapes.disk(6)
    b = np.array(disk.boundary_loop_vertices()[0])[[0, 9]]
    angle, scale = 0.7, 2.5
    R = scale * np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    target = disk.positions[:, :2] @ R.T + [1.0, -2.0]
    np.testing.assert_allclose(solvers.lscm(disk, b, target[b]), target, rtol=0, atol=1e-12)
    Q = parameterization._conformal_energy_matrix(disk)
    z = np.concatenate([target[:, 0], target[:, 1]])
    assert abs(z @ Q @ z) < 1e-10                                          # conformal: E_C = 0
    # on a curved mesh, moving the free vertices raises the energy
    uv = solvers.lscm(bunnyhead)
    Q = parameterization._conformal_energy_matrix(bunnyhead)
    n = bunnyhead.n_vertices
    energy = lambda u: float(np.concatenate([u[:, 0], u[:, 1]]) @ Q @ np.concatenate([u[:, 0], u[:, 1]]))  # noqa: E731
    pins, _ = parameterization._default_pins(bunnyhead)
    rng = np.random.default_rng(0)
    for _ in range(3):
        bump = rng.normal(scale=1e-3, size=(n, 2))
        bump[pins] = 0
        assert energy(uv + bump) > energy(uv)


def test_lscm_default_pins_keep_the_scale(bunnyhead):
    uv = solvers.lscm(bunnyhead)
    pins, positions = parameterization._default_pins(bunnyhead)
    np.testing.assert_allclose(uv[pins], positions, rtol=0, atol=1e-14)
    x = bunnyhead.positions
    assert positions[1, 0] == pytest.approx(np.linalg.norm(x[pins[1]] - x[pins[0]]), rel=1e-15, abs=0)
    d = solvers.parameterization_distortion(bunnyhead, uv)
    assert not d.flipped.any() and np.median(d.conformal) < 1.3


# ================================================================ distortion
def test_distortion_of_known_maps():
    grid = shapes.grid(3, 3)
    xy = grid.positions[:, :2]
    d = solvers.parameterization_distortion(grid, xy)
    np.testing.assert_allclose(d.conformal, 1.0, rtol=1e-12, atol=0)
    np.testing.assert_allclose(d.area, 1.0, rtol=1e-12, atol=0)
    np.testing.assert_allclose(d.angle, 0.0, rtol=0, atol=1e-12)
    d = solvers.parameterization_distortion(grid, xy * [3.0, 1.0])
    np.testing.assert_allclose(d.conformal, 3.0, rtol=1e-12, atol=0)
    np.testing.assert_allclose(d.area, 1.0, rtol=1e-12, atol=0)              # uniform stretch: shares kept
    assert d.angle.max() > 0.3
    mirrored = solvers.parameterization_distortion(grid, xy * [-1.0, 1.0])
    assert mirrored.flipped.all() and np.all(mirrored.area < 0)
    uv = xy.copy()
    uv[5] = uv[6]                                                          # two faces collapse to segments
    assert solvers.parameterization_distortion(grid, uv).flipped.any()
    with pytest.raises(ValueError, match=r"\(16, 2\)"):
        solvers.parameterization_distortion(grid, xy[:5])


# ================================================================ errors
def genus_one_with_a_hole():
    torus = shapes.torus(12, 6)
    return he.SurfaceMesh(torus.positions, torus.fv_indices()[1:])


@pytest.mark.parametrize("make, words", [
    (lambda: shapes.icosphere(2), "this mesh is closed (no boundary loop, genus 0)"),
    (lambda: shapes.torus(12, 6), "closed (no boundary loop, genus 1)"),
    (lambda: shapes.cylinder(12, 4), "this mesh has 2 boundary loops (genus 0)"),
    (genus_one_with_a_hole, "one boundary loop but genus 1"),
    (lambda: he.SurfaceMesh(np.vstack([shapes.disk(2).positions, [[5.0, 5.0, 5.0]]]), shapes.disk(2).fv_indices()),
     "2 connected components; vertex 19 is isolated"),
    (lambda: he.SurfaceMesh(np.vstack([shapes.disk(2).positions, shapes.disk(2).positions + 3.0]),
                            np.vstack([shapes.disk(2).fv_indices(), shapes.disk(2).fv_indices() + 19])),
     "2 connected components; component 1 (19 vertices"),
])
def test_tutte_says_what_the_mesh_is_when_it_is_not_a_disk(make, words):
    mesh = make()
    for call in (solvers.tutte_embedding, solvers.harmonic_map):
        with pytest.raises(he.MeshError, match="needs a topological disk") as info:
            call(mesh)
        assert words in str(info.value)


def test_bad_options_and_pins():
    disk = shapes.disk(3)
    with pytest.raises(ValueError, match="weights must be one of"):
        solvers.tutte_embedding(disk, weights="harmonic")
    with pytest.raises(ValueError, match="boundary must be one of"):
        solvers.tutte_embedding(disk, boundary="triangle")
    with pytest.raises(he.MeshError, match="lscm needs a mesh with a boundary: this mesh is closed"):
        solvers.lscm(shapes.icosphere(1))
    with pytest.raises(ValueError, match="fixed_uv"):
        solvers.lscm(disk, fixed=[0, 5])
    with pytest.raises(ValueError, match=r"shape \(2, 2\)"):
        solvers.lscm(disk, fixed=[0, 5], fixed_uv=[[0.0, 0.0]])
    with pytest.raises(ValueError, match="at least 2"):
        solvers.lscm(disk, fixed=[0], fixed_uv=[[0.0, 0.0]])
    with pytest.raises(he.IndexOutOfRangeError, match="999"):
        solvers.lscm(disk, fixed=[0, 999], fixed_uv=[[0.0, 0.0], [1.0, 0.0]])
    with pytest.raises(ValueError, match="more than once"):
        solvers.lscm(disk, fixed=[4, 4], fixed_uv=[[0.0, 0.0], [1.0, 0.0]])
    two = he.SurfaceMesh(np.vstack([disk.positions, disk.positions + 3.0]),
                         np.vstack([disk.fv_indices(), disk.fv_indices() + disk.n_vertices]))
    with pytest.raises(he.MeshError, match="2 connected components"):
        solvers.lscm(two)
    n = disk.n_vertices
    uv = solvers.lscm(two, fixed=[0, 5, n, n + 5], fixed_uv=[[0, 0], [1, 0], [3, 0], [4, 0]])
    np.testing.assert_allclose(uv[n:] - uv[:n], np.tile([3.0, 0.0], (n, 1)), rtol=0, atol=1e-12)  # two copies
    with pytest.raises(ValueError, match="component 1 .* has 1 fixed vertices; it needs at least 2"):
        solvers.lscm(two, fixed=[0, 5, n], fixed_uv=[[0, 0], [1, 0], [3, 0]])
    with pytest.raises(he.NotATriangleMeshError):
        solvers.tutte_embedding(shapes.grid(2, 2, quads=True))


def test_docstring_examples():
    result = doctest.testmod(parameterization, optionflags=doctest.NORMALIZE_WHITESPACE)
    assert result.failed == 0 and result.attempted > 10
