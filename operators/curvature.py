"""Discrete curvature of triangle meshes: Gaussian, geodesic, mean and principal.

==========================================  ======  ===================================================
function                                    shape   definition
==========================================  ======  ===================================================
:func:`angle_defect`                        (V,)    ``2 pi - sum of the corner angles`` at an interior
                                                    vertex (integrated Gaussian curvature); 0 at a
                                                    boundary vertex
:func:`boundary_geodesic_curvature`         (V,)    ``pi - sum of the corner angles`` at a boundary
                                                    vertex (the boundary's turning angle); 0 inside
:func:`gaussian_curvature`                  (V,)    ``angle_defect / A_i``, ``A_i`` the vertex area
:func:`mean_curvature_normal`               (V, 3)  ``H n = (L X)_i / (2 A_i)``
:func:`mean_curvature`                      (V,)    ``H = sign(Hn . n_i) |Hn|``
:func:`principal_curvatures`                4x      ``k_max, k_min`` (V,) and unit directions
                                                    ``d_max, d_min`` (V, 3): the eigenpairs of the
                                                    averaged shape operator
:func:`curvature_normals`                   (V, 3)  the vertex normals of Max (1999) that
                                                    :func:`principal_curvatures` differentiates
==========================================  ======  ===================================================

Signs (docs/conventions.md, section 9): faces are counter-clockwise around
the outward normal, and every curvature is **positive on a sphere**: a
sphere of radius R has ``K = 1 / R^2``, ``H = 1 / R``, ``k_max = k_min = 1 / R``,
and ``mean_curvature_normal`` points outward (along ``+n``). ``H`` is the
mean of the principal curvatures, ``(k_max + k_min) / 2``, not their sum.

**Gauss-Bonnet holds exactly** (to rounding), on every triangle mesh, of
any genus, with or without boundary::

    sum(angle_defect(mesh)) + sum(boundary_geodesic_curvature(mesh)) == 2 pi chi

with ``chi = mesh.euler_characteristic()``, because each triangle's three
angles sum to pi. An isolated vertex (in no face) is a point, with
``chi = 1``: its angle sum is 0, so its angle defect is ``2 pi``, and the
pointwise curvatures (divided by its zero area) are NaN there.

Every function takes ``method="vectorized"`` (default: numpy over the face
arrays, no Python loop over elements) or ``method="circulation"`` (the
one-ring sums of :mod:`halfedge.operators.circulation`, walked with the
circulators: the specification); the tests hold them equal.

>>> import numpy as np
>>> from halfedge import shapes
>>> from halfedge import operators as ops
>>> mesh = shapes.torus(32, 16)                        # genus 1: chi = 0
>>> abs(float(ops.angle_defect(mesh).sum())) < 1e-10
True
>>> sphere = shapes.icosphere(3, radius=2.0)
>>> k_max, k_min, d_max, d_min = ops.principal_curvatures(sphere)
>>> bool(np.allclose(k_max, 0.5, rtol=1e-12, atol=0) and np.allclose(k_min, 0.5, rtol=1e-12, atol=0))
True
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from halfedge.errors import DegenerateGeometryError

from . import circulation
from ._checks import (
    MASS_KINDS,
    cached_array,
    check_degenerate,
    check_method,
    few,
)
from .geometry import blocks, corner_angles, face_geometry, vertex_normals
from .laplacian import cotan_laplacian, mass_matrix

__all__ = [
    "angle_defect",
    "boundary_geodesic_curvature",
    "gaussian_curvature",
    "mean_curvature_normal",
    "mean_curvature",
    "principal_curvatures",
    "curvature_normals",
    "tangent_frames",
    "PrincipalCurvatures",
    "NORMAL_WEIGHTINGS",
]

#: The result of :func:`principal_curvatures`: unpacks as ``k_max, k_min, d_max, d_min``.
PrincipalCurvatures = namedtuple("PrincipalCurvatures", "k_max k_min d_max d_min")
PrincipalCurvatures.__doc__ = """Principal curvatures and directions per vertex (what :func:`principal_curvatures` returns).

Attributes
----------
k_max, k_min : (V,) ndarray
    The larger and the smaller principal curvature (``k_max >= k_min``); on a sphere of
    radius R, with its outward normals, both are ``1 / R``.
d_max, d_min : (V, 3) ndarray
    Unit principal directions, orthogonal to each other and to the vertex normal.

Examples
--------
>>> import halfedge as he, halfedge.operators as ops
>>> k_max, k_min, d_max, d_min = ops.principal_curvatures(he.shapes.icosphere(3, radius=2.0))
>>> bool(abs(k_min.mean() - 0.5) < 1e-2)
True
"""

#: Vertex normals :func:`principal_curvatures` can differentiate: Max's weights (default, exact on
#: spheres), or those of :func:`halfedge.operators.vertex_normals`.
NORMAL_WEIGHTINGS = ("max", "area", "angle")

TWO_PI = 2.0 * np.pi


def _check_kind(kind: str, caller: str) -> str:
    if kind not in MASS_KINDS:
        raise ValueError(f"{caller}: kind must be one of {MASS_KINDS} (the vertex area), got {kind!r}")
    return kind


def _corner_angle_sums(mesh) -> np.ndarray:
    """(V,) sum of the corner angles at each vertex (0 for an isolated vertex)."""
    def compute():
        angles = corner_angles(mesh)
        return np.bincount(mesh.fv_indices().ravel(), weights=angles.ravel(), minlength=mesh.n_vertices)
    return cached_array(mesh, ("curvature", "angle_sums"), compute)


def _vertex_areas(mesh, kind: str, degenerate: str) -> np.ndarray:
    """(V,) diagonal of the mass matrix, NaN at isolated vertices (so that dividing by it gives NaN)."""
    areas = np.array(mass_matrix(mesh, kind, degenerate=degenerate).diagonal())
    areas[mesh.vertex_halfedge < 0] = np.nan
    return areas


# ====================================================== Gaussian curvature
def angle_defect(mesh, method: str = "vectorized") -> np.ndarray:
    """Integrated Gaussian curvature: the angle defect of every vertex.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh (any genus, boundaries, several components and
        isolated vertices are fine; degenerate faces too: their angles are
        0, 0 and pi).
    method : {"vectorized", "circulation"}
        numpy over the corner angles of :func:`halfedge.operators.corner_angles`,
        or :func:`halfedge.operators.circulation.angle_defect`, which sums
        :func:`~halfedge.operators.circulation.corner_angle` around each
        vertex with ``mesh.outgoing_halfedges``.

    Returns
    -------
    (V,) float64 array
        ``2 pi - sum_t theta_i^t`` at an interior vertex (the angles of its
        faces at it), 0 at a boundary vertex (its curvature is in
        :func:`boundary_geodesic_curvature`), ``2 pi`` at an isolated vertex.
        Positive at a convex (sphere-like) vertex, negative at a saddle, 0 at
        an interior vertex of a flat mesh. ``sum(angle_defect) +
        sum(boundary_geodesic_curvature) = 2 pi chi`` exactly (to rounding).
        libigl's ``igl.gaussian_curvature(V, F)`` is ``2 pi - sum`` at every
        vertex: equal inside, ``pi`` more than our turning angle at the
        boundary.

    Raises
    ------
    NotATriangleMeshError

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import angle_defect
    >>> cube = shapes.cube().triangulated()
    >>> angle_defect(cube).round(12).tolist()[:3]          # pi / 2 at each of the 8 corners
    [1.570796326795, 1.570796326795, 1.570796326795]
    """
    check_method(method, "angle_defect")
    mesh.require_triangles("angle_defect")
    if method == "circulation":
        return circulation.angle_defect(mesh)

    def compute():
        return np.where(mesh.boundary_vertex_mask(), 0.0, TWO_PI - _corner_angle_sums(mesh))
    return cached_array(mesh, ("curvature", "angle_defect"), compute)


def boundary_geodesic_curvature(mesh, method: str = "vectorized") -> np.ndarray:
    """Integrated geodesic curvature of the boundary: the turning angle at every boundary vertex.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    method : {"vectorized", "circulation"}
        As for :func:`angle_defect`.

    Returns
    -------
    (V,) float64 array
        ``pi - sum_t theta_i^t`` at a boundary vertex (how much the boundary
        turns there, positive where it turns towards the surface, as a convex
        polygon's corners), 0 at interior and isolated vertices. A flat
        disk's boundary turns by ``2 pi`` in all.

    Raises
    ------
    NotATriangleMeshError

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import boundary_geodesic_curvature
    >>> kg = boundary_geodesic_curvature(shapes.grid(3, 3))
    >>> round(float(kg.sum()), 12), round(float(kg[0]), 12)       # corners turn by pi / 2
    (6.28318530718, 1.570796326795)
    """
    check_method(method, "boundary_geodesic_curvature")
    mesh.require_triangles("boundary_geodesic_curvature")
    if method == "circulation":
        return circulation.boundary_geodesic_curvature(mesh)

    def compute():
        return np.where(mesh.boundary_vertex_mask(), np.pi - _corner_angle_sums(mesh), 0.0)
    return cached_array(mesh, ("curvature", "boundary_geodesic_curvature"), compute)


def gaussian_curvature(mesh, kind: str = "voronoi", method: str = "vectorized",
                       degenerate: str = "raise") -> np.ndarray:
    """Pointwise Gaussian curvature: the angle defect divided by the vertex area.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    kind : {"voronoi", "barycentric"}
        The vertex area ``A_i`` (:func:`halfedge.operators.mass_matrix`):
        mixed Voronoi (default, Meyer, Desbrun, Schroeder and Barr 2003, as
        PyGEL3D's ``gaussian_curvature``) or a third of the adjacent faces.
    method : {"vectorized", "circulation"}
        Of the angle defect and of the vertex areas.
    degenerate : {"raise", "clamp"}
        For the Voronoi areas (see :func:`halfedge.operators.mass_matrix`).

    Returns
    -------
    (V,) float64 array
        ``K_i = angle_defect_i / A_i``: ``1 / R^2`` on a sphere of radius R,
        0 at boundary vertices, NaN at isolated vertices (no area).

    Raises
    ------
    NotATriangleMeshError, DegenerateGeometryError

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import gaussian_curvature
    >>> K = gaussian_curvature(shapes.icosphere(4, radius=2.0))
    >>> bool(abs(K.mean() - 0.25) < 1e-3)
    True
    """
    _check_kind(kind, "gaussian_curvature")
    check_degenerate(degenerate, "gaussian_curvature")
    defect = angle_defect(mesh, method)
    areas = _vertex_areas(mesh, kind, degenerate) if method == "vectorized" else np.array(
        [np.nan if mesh.vertex_halfedge[i] < 0 else circulation.vertex_area(mesh, i, kind, degenerate)
         for i in range(mesh.n_vertices)])
    with np.errstate(divide="ignore", invalid="ignore"):
        return defect / areas


# ========================================================= mean curvature
def mean_curvature_normal(mesh, kind: str = "voronoi", method: str = "vectorized",
                          degenerate: str = "raise") -> np.ndarray:
    """The mean curvature normal ``H n`` from the cotan Laplacian of the positions.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    kind : {"voronoi", "barycentric"}
        The vertex area ``A_i`` (mixed Voronoi by default, as Meyer et al.
        2003 and PyGEL3D).
    method : {"vectorized", "circulation"}
        ``L @ X`` in numpy, or :func:`halfedge.operators.circulation.mean_curvature_normal`,
        the one-ring sum ``sum_j w_ij (x_i - x_j)`` walked with the circulators.
    degenerate : {"raise", "clamp"}
        What to do with degenerate faces.

    Returns
    -------
    (V, 3) float64 array
        ``(L X)_i / (2 A_i) = sum_j w_ij (x_i - x_j) / (2 A_i)`` with ``L``
        the weak cotan Laplacian (positive semi-definite) and ``w_ij`` the
        cotan weights ``(cot alpha + cot beta) / 2``. This is ``H n`` with
        ``H = (k_max + k_min) / 2``: on a sphere of radius R it is ``n / R``,
        pointing outward (``M^-1 L`` discretizes ``-Delta`` and
        ``Delta x = -2 H n``). libigl's tutorial ``HN = -M^-1 cotmatrix X``
        is twice this. At a boundary vertex the sum also holds the
        boundary's own curvature (in the tangent plane): it is not a mean
        curvature there. NaN rows at isolated vertices.

    Raises
    ------
    NotATriangleMeshError, DegenerateGeometryError

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> from halfedge.operators import mean_curvature_normal
    >>> mesh = shapes.icosphere(4, radius=2.0)
    >>> Hn = mean_curvature_normal(mesh)
    >>> bool(np.allclose(Hn, mesh.positions / 4.0, rtol=0, atol=5e-3))   # n / R with n = x / R
    True
    """
    _check_kind(kind, "mean_curvature_normal")
    check_method(method, "mean_curvature_normal")
    check_degenerate(degenerate, "mean_curvature_normal")
    mesh.require_triangles("mean_curvature_normal")
    if method == "circulation":
        cotan_laplacian(mesh, degenerate=degenerate)                 # raises naming the degenerate faces
        return circulation.mean_curvature_normal(mesh, kind, degenerate)

    def compute():
        LX = cotan_laplacian(mesh, degenerate=degenerate) @ mesh.positions
        with np.errstate(divide="ignore", invalid="ignore"):
            return LX / (2.0 * _vertex_areas(mesh, kind, degenerate))[:, None]
    return cached_array(mesh, ("curvature", "mean_curvature_normal", kind, degenerate), compute)


def mean_curvature(mesh, kind: str = "voronoi", method: str = "vectorized",
                   degenerate: str = "raise") -> np.ndarray:
    """Signed mean curvature: the length of :func:`mean_curvature_normal`, signed by the vertex normal.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    kind : {"voronoi", "barycentric"}
        The vertex area.
    method : {"vectorized", "circulation"}
        Of :func:`mean_curvature_normal`.
    degenerate : {"raise", "clamp"}

    Returns
    -------
    (V,) float64 array
        ``H_i = sign(Hn_i . n_i) |Hn_i|`` with ``n_i`` the area-weighted
        vertex normal (:func:`halfedge.operators.vertex_normals`): ``1 / R``
        on a sphere of radius R, positive where the surface bends away from
        its outward normal (convex), negative where it bends towards it.
        ``H = (k_max + k_min) / 2``. As PyGEL3D's ``mean_curvature`` and
        libigl's tutorial (up to libigl's factor 2). NaN at isolated vertices.

    Raises
    ------
    NotATriangleMeshError, DegenerateGeometryError

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import mean_curvature
    >>> H = mean_curvature(shapes.icosphere(4, radius=2.0))
    >>> bool(abs(H.mean() - 0.5) < 1e-3)
    True
    """
    Hn = mean_curvature_normal(mesh, kind, method, degenerate)
    n = vertex_normals(mesh, "area", degenerate)
    return np.sign(np.einsum("ij,ij->i", Hn, n)) * np.sqrt(np.einsum("ij,ij->i", Hn, Hn))


# ===================================================== principal curvatures
def curvature_normals(mesh, method: str = "vectorized", degenerate: str = "raise") -> np.ndarray:
    """Unit vertex normals with the weights of Max (1999): exact for vertices on a sphere.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    method : {"vectorized", "circulation"}
        numpy over the corners, or :func:`halfedge.operators.circulation.max_normal`
        vertex by vertex.
    degenerate : {"raise", "clamp"}
        A degenerate face raises (default), naming it; with ``"clamp"`` it
        counts with its (tiny) area vector, and a face with a zero-length
        edge (an infinite weight) is left out.

    Returns
    -------
    (V, 3) float64 read-only array
        ``n_i`` = normalized ``sum_t N_t / (|a_t|^2 |b_t|^2)`` over the faces
        ``t`` of ``i``, where ``a_t``, ``b_t`` are the two edges of ``t``
        leaving ``i`` and ``N_t = a_t x b_t`` (twice the area times the unit
        normal). When the vertex and its neighbours lie on a sphere this is
        the sphere's normal exactly (N. Max, *Weights for computing vertex
        normals from facet normals*, 1999); the normals that
        :func:`principal_curvatures` differentiates by default. Zero rows at
        isolated vertices. Cached.

    Raises
    ------
    NotATriangleMeshError, DegenerateGeometryError

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> from halfedge.operators import curvature_normals
    >>> mesh = shapes.icosphere(2, radius=3.0)
    >>> bool(np.allclose(curvature_normals(mesh), mesh.positions / 3.0, rtol=0, atol=1e-14))
    True
    """
    check_method(method, "curvature_normals")
    mesh.require_triangles("curvature_normals")
    geo = face_geometry(mesh, degenerate, "curvature_normals")
    if method == "circulation":
        return np.array([tuple(circulation.max_normal(mesh, i, degenerate)) for i in range(mesh.n_vertices)],
                        dtype=np.float64).reshape(mesh.n_vertices, 3)

    def compute():
        fv = mesh.fv_indices()
        n_v = mesh.n_vertices
        total = np.zeros((n_v, 3))
        with np.errstate(divide="ignore", invalid="ignore"):
            for c in range(3):                           # corner c: edges e_c and -e_{c+2} leave fv[c]
                weight = 1.0 / (geo.sq_lengths[c] * geo.sq_lengths[(c + 2) % 3])
                weight[~np.isfinite(weight)] = 0.0       # a dropped (clamped) face
                for d in range(3):
                    total[:, d] += np.bincount(fv[:, c], weights=geo.cross[d] * weight, minlength=n_v)
        length = np.sqrt(np.einsum("ij,ij->i", total, total))
        used = mesh.vertex_halfedge >= 0
        bad = used & ~(length > 0)
        if bad.any() and degenerate == "raise":
            raise DegenerateGeometryError(
                f"curvature_normals: the weighted normal sum vanishes at vertex {few(np.flatnonzero(bad))} "
                f"(faces folded onto each other); pass degenerate='clamp' to get zero vectors there")
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where((length > 0)[:, None], total / length[:, None], 0.0)
    return cached_array(mesh, ("curvature", "curvature_normals", degenerate), compute)


def _normals_for(mesh, normals, degenerate: str, caller: str) -> np.ndarray:
    """The (V, 3) unit normals named by ``normals`` (or given as an array)."""
    if isinstance(normals, str):
        if normals not in NORMAL_WEIGHTINGS:
            raise ValueError(f"{caller}: normals must be one of {NORMAL_WEIGHTINGS} or a (V, 3) array, "
                             f"got {normals!r}")
        if normals == "max":
            return curvature_normals(mesh, degenerate=degenerate)
        return vertex_normals(mesh, normals, degenerate)
    array = np.asarray(normals, dtype=np.float64)
    if array.shape != (mesh.n_vertices, 3) or not np.isfinite(array).all():
        raise ValueError(f"{caller}: normals must be a finite (V, 3) array with V = {mesh.n_vertices}, "
                         f"got shape {array.shape}")
    length = np.sqrt(np.einsum("ij,ij->i", array, array))
    used = mesh.vertex_halfedge >= 0
    if (used & ~(length > 0)).any():
        raise ValueError(f"{caller}: normals has zero rows at vertex {few(np.flatnonzero(used & ~(length > 0)))}")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where((length > 0)[:, None], array / length[:, None], 0.0)


def tangent_frames(normals: np.ndarray):
    """An orthonormal tangent basis ``(c1, c2)`` at each unit normal, with ``c1 x c2 = n``.

    Duff, Burgess, Christensen, Hery, Kensler, Liani and Villemin, *Building
    an orthonormal basis, revisited* (2017): branch-free and continuous
    except across ``n_z = 0``.

    Parameters
    ----------
    normals : (V, 3) array of unit vectors

    Returns
    -------
    c1, c2 : (V, 3) arrays

    Examples
    --------
    >>> import numpy as np
    >>> n = np.array([[0.0, 0.0, 1.0], [0.0, 0.6, -0.8]])
    >>> c1, c2 = tangent_frames(n)
    >>> bool(np.allclose(np.cross(c1, c2), n, rtol=0, atol=1e-15))
    True
    """
    n = np.asarray(normals, dtype=np.float64)
    nx, ny, nz = n[:, 0], n[:, 1], n[:, 2]
    sign = np.where(nz >= 0.0, 1.0, -1.0)
    a = -1.0 / (sign + nz)
    b = nx * ny * a
    c1 = np.stack([1.0 + sign * nx * nx * a, sign * b, -sign * nx], axis=1)
    c2 = np.stack([b, sign + ny * ny * a, -ny], axis=1)
    return c1, c2


def _rotate_into(v, n_from, n_to):
    """Rotate the (k, 3) vectors ``v`` (orthogonal to ``n_from``) by the smallest rotation taking
    the unit ``n_from`` to the unit ``n_to`` (Rodrigues). Rows whose normals are opposite are NaN."""
    c = np.einsum("ij,ij->i", n_from, n_to)[:, None]
    k = np.cross(n_from, n_to)
    with np.errstate(divide="ignore", invalid="ignore"):
        return v * c + np.cross(k, v) + k * (np.einsum("ij,ij->i", k, v)[:, None] / (1.0 + c))


def _eigen(e, f, g, c1, c2, n):
    """Eigenpairs of the symmetric 2x2 tensors ``[[e, f], [f, g]]`` in the frames ``(c1, c2)``."""
    mean = 0.5 * (e + g)
    radius = np.hypot(0.5 * (e - g), f)
    theta = 0.5 * np.arctan2(2.0 * f, e - g)           # the direction of the larger eigenvalue
    d_max = np.cos(theta)[:, None] * c1 + np.sin(theta)[:, None] * c2
    d_min = np.cross(n, d_max)
    return mean + radius, mean - radius, d_max, d_min


def principal_curvatures(mesh, normals="max", method: str = "vectorized",
                         degenerate: str = "raise") -> PrincipalCurvatures:
    """Principal curvatures and directions at every vertex, from per-face shape operators.

    The estimator is Rusinkiewicz's (*Estimating curvatures and their
    derivatives on triangle meshes*, 2004), with the per-face shape operator
    written as a gradient: on face ``t`` the vertex normals ``n_i`` are
    interpolated linearly, and the practical's gradient (Q3,
    ``grad phi_i = (n_t x e_jk) / (2 a_t)``) of that interpolant is the
    derivative of the normal, the shape operator ``S_t u = D_u n =
    sum_i n_i (grad phi_i . u)``. At each vertex, the symmetric part of the
    ``S_t`` of its faces is expressed in the vertex's tangent frame (each
    face's plane rotated onto the vertex's by the smallest rotation, as
    Rusinkiewicz does) and averaged with the face areas as weights; its
    eigenvalues are the principal curvatures and its eigenvectors the
    directions.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh, faces counter-clockwise around the outward normal.
    normals : {"max", "area", "angle"} or (V, 3) array
        The vertex normals that are differentiated: ``"max"`` (default, the
        weights of Max 1999, :func:`curvature_normals`, exact for vertices
        on a sphere, so that spheres and cylinders come out exact), the
        ``"area"`` or ``"angle"`` normals of
        :func:`halfedge.operators.vertex_normals`, or your own (normalized here).
    method : {"vectorized", "circulation"}
        numpy over the faces, or :func:`halfedge.operators.circulation.principal_curvatures`
        (a loop over each vertex's faces with the circulators).
    degenerate : {"raise", "clamp"}
        Degenerate faces make ``grad phi`` infinite: raise naming them, or
        (``"clamp"``) bound their area as the other operators do.

    Returns
    -------
    PrincipalCurvatures
        A named tuple ``(k_max, k_min, d_max, d_min)``: ``k_max >= k_min``,
        (V,) each; ``d_max``, ``d_min`` (V, 3) unit vectors orthogonal to
        each other and to the vertex normal ``n``, with
        ``d_max x d_min = n``. Signs: positive on a sphere with outward
        normals (``1 / R`` for radius R), ``1 / R`` and 0 on a cylinder with
        ``d_min`` along the axis; ``(k_max + k_min) / 2`` is the mean
        curvature and ``k_max k_min`` the Gaussian curvature (other
        estimators than :func:`mean_curvature` and :func:`gaussian_curvature`,
        so the values differ on general meshes). Where ``k_max = k_min``
        (umbilics: a sphere) the directions are an arbitrary orthonormal
        tangent pair. NaN values and directions at isolated vertices.

    Raises
    ------
    NotATriangleMeshError, DegenerateGeometryError
    ValueError
        Unknown ``normals``, or an array of the wrong shape.

    Notes
    -----
    libigl's ``igl.principal_curvature`` fits a quadric to a ball of radius
    5 edge lengths (a smoother, slower estimate: its values differ on noisy
    meshes; docs/geometry.md gives the agreement on spot); PyGEL3D's
    ``principal_curvatures`` fits one to the one-ring.

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> from halfedge.operators import principal_curvatures
    >>> mesh = shapes.cylinder(32, 8, radius=0.5, height=2.0)      # axis z
    >>> k_max, k_min, d_max, d_min = principal_curvatures(mesh)
    >>> bool(np.allclose(k_max, 2.0, rtol=1e-12, atol=0) and np.allclose(k_min, 0.0, rtol=0, atol=1e-12))
    True
    >>> bool(np.allclose(abs(d_min[:, 2]), 1.0, rtol=1e-12, atol=0))       # along the axis
    True
    """
    check_method(method, "principal_curvatures")
    check_degenerate(degenerate, "principal_curvatures")
    mesh.require_triangles("principal_curvatures")
    geo = face_geometry(mesh, degenerate, "principal_curvatures")
    n = _normals_for(mesh, normals, degenerate, "principal_curvatures")
    if method == "circulation":
        k_max, k_min, d_max, d_min = circulation.principal_curvatures(mesh, n, degenerate)
        return PrincipalCurvatures(k_max, k_min, d_max, d_min)
    fv = mesh.fv_indices()
    n_v, n_f = mesh.n_vertices, mesh.n_faces
    c1, c2 = tangent_frames(n)
    sums = np.zeros((4, n_v))                                # weight, e, f, g
    for part in blocks(n_f):
        corners = fv[part]
        area = geo.area[part]
        scale = geo.inv_two_area[part] ** 2                    # grad phi_a = N x e_{a+1} / |N|^2
        N = geo.cross[:, part].T                               # (b, 3) area vectors
        unit = N * geo.inv_two_area[part][:, None]             # face normals n_t
        # shape operator S_t = sum_a n_a (grad phi_a)^T, as a (b, 3, 3) matrix S[t, c, d]
        S = np.zeros((corners.shape[0], 3, 3))
        for a in range(3):
            grad_phi = np.cross(N, geo.edges[(a + 1) % 3][:, part].T) * scale[:, None]
            S += n[corners[:, a]][:, :, None] * grad_phi[:, None, :]
        S = 0.5 * (S + S.transpose(0, 2, 1))
        for a in range(3):
            v = corners[:, a]
            u1 = _rotate_into(c1[v], n[v], unit)               # the vertex frame, in the face's plane
            u2 = _rotate_into(c2[v], n[v], unit)
            Su1, Su2 = np.einsum("tcd,td->tc", S, u1), np.einsum("tcd,td->tc", S, u2)
            terms = (np.einsum("ij,ij->i", u1, Su1), np.einsum("ij,ij->i", u1, Su2),
                     np.einsum("ij,ij->i", u2, Su2))
            weight = np.where(np.isfinite(terms[0] + terms[1] + terms[2]), area, 0.0)   # folded: left out
            sums[0] += np.bincount(v, weights=weight, minlength=n_v)
            for row, term in enumerate(terms, start=1):
                sums[row] += np.bincount(v, weights=np.where(weight > 0, term * weight, 0.0), minlength=n_v)
    with np.errstate(divide="ignore", invalid="ignore"):
        e, f, g = sums[1] / sums[0], sums[2] / sums[0], sums[3] / sums[0]
    k_max, k_min, d_max, d_min = _eigen(e, f, g, c1, c2, n)
    isolated = ~(sums[0] > 0)
    if isolated.any():
        k_max[isolated] = k_min[isolated] = np.nan
        d_max[isolated] = d_min[isolated] = np.nan
    return PrincipalCurvatures(k_max, k_min, d_max, d_min)
