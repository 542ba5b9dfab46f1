"""The cotan Laplace-Beltrami operator and mass matrices (practical Q6).

* :func:`cotan_laplacian` -- the weak (integrated) cotan Laplacian ``L``,
  (V, V), symmetric positive semi-definite:
  ``L_ij = -w_ij`` on edges, ``L_ii = sum_k w_ik``,
  ``w_ij = (cot alpha_ij + cot beta_ij) / 2``, a single cotangent on boundary edges.
  It is the P1 finite-element stiffness matrix ``L = G^T A G``, and ``-L``
  is libigl's ``igl.cotmatrix`` (negative semi-definite).
* :func:`mass_matrix` -- diagonal vertex areas ``M``: ``"barycentric"``
  (a third of the adjacent triangle areas, the practical's choice) or
  ``"voronoi"`` (mixed Voronoi areas, Meyer et al. 2003, as libigl's
  ``MASSMATRIX_TYPE_VORONOI``).
* :func:`laplace_beltrami` -- the pointwise operator ``Delta_cotan f = M^-1 L f``.

Sign convention: ``L`` and ``M^-1 L`` are *positive* semi-definite; they
discretize ``-Delta`` (minus the analyst's Laplacian), which is the
practical's ``Delta f := -div(grad f)``: with the practical's (unnormalized)
divergence, ``-div(grad f) = 2 L f`` exactly. On the unit sphere
``M^-1 L z ~ 2 z``. See docs/conventions.md for the derivation.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from . import circulation
from ._checks import (
    MASS_KINDS,
    cached_matrix,
    check_degenerate,
    check_method,
    vertex_function,
)
from .geometry import edge_cotan_weights, face_geometry, own_triangulation
from .intrinsic import laplacian_from_edge_weights

__all__ = ["cotan_laplacian", "mass_matrix", "laplace_beltrami", "MASS_KINDS"]


# ======================================================== cotan Laplacian
def cotan_laplacian(mesh, method: str = "vectorized", degenerate: str = "raise") -> sp.csr_matrix:
    """The weak cotan Laplace-Beltrami operator of the practical.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh (boundaries, several components and isolated vertices
        are fine; an isolated vertex has an all-zero row).
    method : {"vectorized", "circulation"}
        ``"vectorized"`` builds L from the (E,) weights of
        :func:`~halfedge.operators.edge_cotan_weights` in numpy
        (:func:`~halfedge.operators.intrinsic.laplacian_from_edge_weights`);
        ``"circulation"`` is :func:`halfedge.operators.circulation.cotan_laplacian`,
        which walks each vertex's one ring with ``mesh.outgoing_halfedges``
        (the specification).
    degenerate : {"raise", "clamp"}
        What to do with degenerate faces (see :mod:`halfedge.operators.geometry`).

    Returns
    -------
    (V, V) scipy.sparse.csr_matrix
        ``L_ij = -w_ij`` for every edge ``ij``, ``L_ii = sum_k w_ik``, 0
        elsewhere, with ``w_ij = (cot alpha_ij + cot beta_ij) / 2`` where
        ``alpha_ij``, ``beta_ij`` are the angles opposite the edge in its two
        triangles (one cotangent for a boundary edge). Symmetric, positive
        semi-definite, rows and columns sum to 0; its kernel is the functions
        constant on each connected component. ``L f`` is 0 at interior
        vertices for linear ``f`` on a flat mesh. Equals ``G^T A G`` and
        ``-igl.cotmatrix(V, F)``. One stored entry per halfedge plus the
        diagonal (canonical format). Cached: see *Notes*.

    Raises
    ------
    NotATriangleMeshError
        A face is not a triangle (use ``mesh.triangulated()``).
    DegenerateGeometryError
        A face is degenerate and ``degenerate="raise"``.

    Notes
    -----
    Computed once per mesh (``mesh.cached``). Every call returns a new
    ``csr_matrix`` sharing the cached read-only ``data``, ``indices`` and
    ``indptr``: use it freely in products, sums, slicing and solvers, but
    call ``.copy()`` before writing into it.

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import cotan_laplacian
    >>> mesh = shapes.vertex_onering(6)      # six equilateral triangles
    >>> L = cotan_laplacian(mesh, method="circulation")
    >>> round(float(L[0, 1]), 6), round(float(L[0, 0]), 6)   # -w with w = cot(60 deg); 6 w
    (-0.57735, 3.464102)

    The circulation path (:func:`halfedge.operators.circulation.cotan_laplacian`)
    is, for each vertex ``i``::

        for h in mesh.outgoing_halfedges(i):          # counter-clockwise, h = i -> j
            j = mesh.tip(h)
            w = (halfedge_cotan(mesh, h) + halfedge_cotan(mesh, mesh.twin(h))) / 2   # 0 on the boundary
            L[i, j] = -w
            L[i, i] += w
    """
    check_method(method, "cotan_laplacian")
    check_degenerate(degenerate, "cotan_laplacian")
    if method == "circulation":
        face_geometry(mesh, degenerate, "cotan_laplacian")            # raises naming the degenerate faces
        return cached_matrix(mesh, ("cotan_laplacian", method, degenerate),
                             lambda: circulation.cotan_laplacian(mesh, degenerate))
    own_triangulation(mesh, degenerate, "cotan_laplacian")
    return cached_matrix(mesh, ("cotan_laplacian", method, degenerate), lambda: laplacian_from_edge_weights(
        mesh.halfedge_tail, edge_cotan_weights(mesh, "clamp"), mesh.n_vertices))


# ============================================================ mass matrix
def mass_matrix(mesh, kind: str = "barycentric", method: str = "vectorized",
                degenerate: str = "raise") -> sp.csr_matrix:
    """Diagonal matrix of vertex areas.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    kind : {"barycentric", "voronoi"}
        ``"barycentric"`` (default, the practical's choice): ``M_ii`` is one
        third of the total area of the triangles around ``i``.
        ``"voronoi"``: the mixed Voronoi area of Meyer, Desbrun, Schroeder and
        Barr (2003): in a triangle without obtuse angle, vertex ``i`` of
        ``(i, j, k)`` gets ``(|x_j - x_i|^2 cot k + |x_k - x_i|^2 cot j) / 8``
        (its Voronoi cell); in an obtuse triangle it gets ``area / 2`` if the
        obtuse angle is at ``i`` and ``area / 4`` otherwise. Equals libigl's
        ``igl.massmatrix(V, F, igl.MASSMATRIX_TYPE_VORONOI)``.
    method : {"vectorized", "circulation"}
        numpy over the faces (:mod:`halfedge.operators.intrinsic`), or
        :func:`halfedge.operators.circulation.mass_matrix`, a loop over each
        vertex's adjacent faces.
    degenerate : {"raise", "clamp"}
        Only used by ``"voronoi"`` (cotangents): with ``"clamp"`` a degenerate
        face gives a third of its area to each vertex. ``"barycentric"`` never
        raises (areas are always defined).

    Returns
    -------
    (V, V) scipy.sparse.csr_matrix
        Diagonal, non-negative (0 for isolated vertices); the diagonal sums to
        the surface area for both kinds, and the kinds agree on meshes of
        equilateral triangles. Cached: see *Notes*.

    Raises
    ------
    ValueError
        Unknown ``kind``.
    NotATriangleMeshError, DegenerateGeometryError

    Notes
    -----
    Computed once per mesh (``mesh.cached``). Every call returns a new
    ``csr_matrix`` sharing the cached read-only ``data``, ``indices`` and
    ``indptr``: use it freely in products, sums, slicing and solvers, but
    call ``.copy()`` before writing into it.

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import mass_matrix
    >>> mesh = shapes.grid(1, 1)             # two right triangles of area 1/2
    >>> mass_matrix(mesh, method="circulation").diagonal().round(6).tolist()
    [0.333333, 0.166667, 0.166667, 0.333333]
    >>> mass_matrix(mesh, "voronoi").diagonal().tolist()
    [0.25, 0.25, 0.25, 0.25]

    The circulation path (:func:`halfedge.operators.circulation.mass_matrix`)
    is, for each vertex ``i``::

        for t in mesh.adjacent_faces(i):
            M[i, i] += face_area(mesh, t) / 3             # barycentric
    """
    if kind not in MASS_KINDS:
        raise ValueError(f"mass_matrix: kind must be one of {MASS_KINDS}, got {kind!r}")
    check_method(method, "mass_matrix")
    check_degenerate(degenerate, "mass_matrix")
    if kind == "barycentric":
        degenerate = "clamp"                # areas are always defined: never raises
    if method == "circulation":
        face_geometry(mesh, degenerate, "mass_matrix")
        compute = lambda: circulation.mass_matrix(mesh, kind, degenerate)       # noqa: E731
    else:
        triangulation = own_triangulation(mesh, degenerate, "mass_matrix")
        compute = lambda: triangulation.mass_matrix(kind)                       # noqa: E731
    return cached_matrix(mesh, ("mass_matrix", kind, method, degenerate), compute)


# ======================================================== Laplace-Beltrami
def laplace_beltrami(mesh, f, kind: str = "barycentric", method: str = "vectorized",
                     degenerate: str = "raise") -> np.ndarray:
    """The cotan Laplace-Beltrami operator applied to vertex values: ``M^-1 L f`` (practical Q6).

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    f : (V,) or (V, k) array_like of float
        One value per vertex, or ``k`` functions (columns).
    kind : {"barycentric", "voronoi"}
        The mass matrix (see :func:`mass_matrix`); the practical uses barycentric.
    method : {"vectorized", "circulation"}
        Passed to :func:`cotan_laplacian` and :func:`mass_matrix`.
    degenerate : {"raise", "clamp"}

    Returns
    -------
    (V,) float64 array, or (V, k)
        ``(Delta_cotan f)_i = (L f)_i / M_ii = sum_j w_ij (f_i - f_j) / M_ii``;
        0 at isolated vertices (no area). **Sign**: positive semi-definite,
        i.e. it approximates ``-Delta f`` (the analyst's Laplacian with the
        opposite sign), the practical's ``Delta f := -div(grad f)``: pointwise
        ``-div(grad f)_i / (2 M_ii)``. Positive at a strict local minimum
        (when the weights are positive); on the unit sphere ``z`` gives about
        ``2 z``; zero at interior vertices for linear ``f`` on a flat mesh.

    Raises
    ------
    MeshError
        ``f`` has the wrong shape.
    NotATriangleMeshError, DegenerateGeometryError

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import laplace_beltrami
    >>> mesh = shapes.icosphere(3)
    >>> z = mesh.positions[:, 2]
    >>> v = int(z.argmax())                       # the north pole, z = 1
    >>> round(float(laplace_beltrami(mesh, z)[v]), 1)   # -Delta z = 2 z on the unit sphere
    2.0
    >>> bool(abs(laplace_beltrami(mesh, z, method="circulation") - laplace_beltrami(mesh, z)).max() < 1e-12)
    True
    """
    check_method(method, "laplace_beltrami")
    mesh.require_triangles("laplace_beltrami")
    values, squeeze = vertex_function(mesh, f, "laplace_beltrami")
    L = cotan_laplacian(mesh, method=method, degenerate=degenerate)
    area = mass_matrix(mesh, kind=kind, method=method, degenerate=degenerate).diagonal()
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where((area > 0)[:, None], (L @ values) / area[:, None], 0.0)
    return out[:, 0] if squeeze else out
