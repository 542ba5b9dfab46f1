"""Geodesic distance by the heat method (Crane, Weischedel, Wardetzky 2013; practical Q8-Q12).

Three steps, for a source set ``gamma`` and a short time ``t``:

1. heat:      ``(M + t L) u = delta_gamma``                (one backward Euler step)
2. direction: ``X = -grad u / |grad u|``                    (per face)
3. Poisson:   ``L phi = -div(X) / 2``                       (least-squares ``grad phi ~ X``)

with ``L`` the positive semi-definite weak cotan Laplacian, ``M`` the lumped
mass matrix and ``div`` the practical's unnormalised vertex divergence
``div(U)_i = -sum_t u_t . (n_t x e_jk)``, for which ``-div(grad f) = 2 L f``.
Then ``phi`` is shifted so that it is ~0 on the sources (see
:class:`HeatGeodesics` for the rule) and reported as the distance.

:func:`halfedge.solvers.geodesics_in_heat` is the same method in forty
readable lines on the practical's operators; :class:`HeatGeodesics` is the
prefactored solver, equal to it (tests), whose fast machinery (in-plane
frames, batches, work arrays, MKL products, the underflow fallback) lives
one layer down in :mod:`halfedge.solvers._heat_engine`.

Everything that does not depend on the sources is built once per
:class:`HeatGeodesics` object, lazily: the factorization of ``M + t L`` (and
of its Dirichlet block if the boundary condition needs it) and the
factorization of ``L`` with one vertex per connected component pinned.
Changing the source changes only right-hand sides (practical Q12), and
:meth:`HeatGeodesics.distances` solves many source sets at once with
many-right-hand-side solves.  ``docs/heat-method.md`` has the measurements
behind the defaults.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

import halfedge.operators as ops
from halfedge.errors import NotATriangleMeshError

from . import linear
from ._common import check_mass_kind, component_first_vertices
from ._heat_engine import (
    HeatUnderflowError,
    HeatUnderflowWarning,
    Report,
    Sources,
    Workspace,
    batch_width,
    clear_rhs,
    decouple,
    face_points,
    heat_rhs,
    heat_system,
    intrinsic_operators,
    lost_heat,
    mesh_operators,
    negative_distance,
    negative_heat,
    one_ring_fit,
    parse_sources,
    ring_table,
    vertex_ring_fit,
    patch_underflow,
    polygon_operators,
    SHIFTS,
    shift_to_sources,
    source_points,
    store_fields,
    unit_rescaled,
)

__all__ = ["HeatGeodesics", "geodesic_distance", "HeatUnderflowError", "HeatUnderflowWarning",
           "BOUNDARY_CONDITIONS", "INTRINSIC_MOLLIFY_FACTOR", "REFINE_RESOLUTION", "FIRST_USE_QDLDL_MAX_N",
           "default_settings", "default_shift", "corner_turning", "SHIFTS",
           "curvature_variation", "DEFAULT_T_COEF", "CONSTANT_CURVATURE_T_COEF", "BOUNDARY_T_COEF",
           "POLYGON_T_COEF", "REFINED_CONSTANT_CURVATURE_T_COEF", "CONSTANT_CURVATURE_TOLERANCE", "CORNER_DEGREES",
           "parse_sources", "source_points", "one_ring_fit"]

#: Boundary conditions for the heat step on meshes with boundary.
BOUNDARY_CONDITIONS = ("neumann", "dirichlet", "average")

#: ``refine=True`` refines a mesh coarser than this many vertices' worth of spacing (see ``max_circumradius``;
#: the sweep behind the value is in docs/heat-method.md, "Intrinsic Delaunay refinement").
REFINE_RESOLUTION = 40000

#: Up to this many unknowns ``backend="auto"`` factors on first use with QDLDL (one ordering shared
#: by the heat and Poisson systems, the second factored in place): its fixed cost is below PARDISO's
#: there (docs/design/solvers.md).
FIRST_USE_QDLDL_MAX_N = 1200

#: The default rule (docs/heat-method.md, "The default rule", has the accuracy battery behind it):
#: t_coef on closed meshes whose Gaussian curvature varies ...
DEFAULT_T_COEF = 0.8
#: ... on closed meshes of constant Gaussian curvature (spheres: the heat kernel is radially symmetric,
#: so a longer time does not bend the direction field and only averages the discretisation noise) ...
CONSTANT_CURVATURE_T_COEF = 2.0
#: ... on meshes with boundary, where the heat is the average of its Neumann and Dirichlet solutions ...
BOUNDARY_T_COEF = 0.8
#: ... except on polygons of constant curvature (a disk whose boundary turns only at its corners: straight
#: sides, at which the averaged condition cancels the mirror image of the heat, so that, as on a sphere,
#: a longer time only averages the discretisation noise).
POLYGON_T_COEF = 1.4
#: "Constant Gaussian curvature": :func:`curvature_variation` (the area-weighted standard deviation of
#: the two-ring averaged Gaussian curvature, times the area over 4 pi) is below this.
CONSTANT_CURVATURE_TOLERANCE = 0.5
#: ``refine=True`` where the curvature is constant: on the fine, irregular refined triangulation a longer
#: time averages out the direction noise that shorter ones leave (docs/heat-method.md).
REFINED_CONSTANT_CURVATURE_T_COEF = 4.0
#: A boundary vertex is a corner when the boundary turns there by more than this (degrees); a boundary
#: "turns at its corners" when they hold more than half of its total turning (:func:`corner_turning`).
CORNER_DEGREES = 30.0

#: Intrinsic mollification of ``intrinsic_delaunay=True`` (geometry-central's robust heat method uses 1e-5):
#: lengths grow only where a triangle is within 1e-5 mean edge lengths of degenerate.
INTRINSIC_MOLLIFY_FACTOR = 1e-5


def curvature_variation(mesh, mean_edge_length=None):
    """How far the Gaussian curvature is from constant, independent of the resolution: ``std(K~) A / (4 pi)``.

    ``K~`` is the Gaussian curvature averaged over each interior vertex's
    two-ring (the angle defects, ``2 pi`` minus the corner angles, summed with
    the weights of ``(I + adjacency)^2`` and divided by the barycentric areas
    summed the same way: the pointwise angle defect over area is noisy on an
    irregular triangulation of a sphere, its two-ring average is not); the
    standard deviation is area-weighted over the interior vertices and
    multiplied by the total area ``A`` over ``4 pi``, which makes it
    dimensionless and the same for the same surface at any resolution. It is
    0 on flat meshes, below 0.03 on meshes of a sphere (regular or random),
    and above 1 on tori, pretzels, real and noisy meshes (docs/heat-method.md).

    Parameters
    ----------
    mesh : SurfaceMesh
        Triangle mesh.
    mean_edge_length : float, optional
        Unused (kept for the callers of the first version of the rule).

    Returns
    -------
    float
        ``0.0`` when the mesh has no interior vertex.

    Examples
    --------
    >>> import halfedge as he
    >>> curvature_variation(he.shapes.grid(4, 4))
    0.0
    >>> round(curvature_variation(he.shapes.icosphere(4)), 2)
    0.0
    >>> coarse, fine = (curvature_variation(he.shapes.torus(n, n // 2)) for n in (48, 192))
    >>> bool(coarse > 1 and fine > 1)                 # a torus at any resolution
    True
    """
    fv = np.asarray(mesh.fv_indices())
    nv = mesh.n_vertices
    angle_sum = np.bincount(fv.ravel(), weights=np.asarray(ops.corner_angles(mesh)).ravel(), minlength=nv)
    area = np.bincount(fv.ravel(), weights=np.repeat(np.asarray(ops.face_areas(mesh)) / 3.0, 3), minlength=nv)
    interior = ~np.asarray(mesh.boundary_vertex_mask()) & (area > 0)
    if not interior.any():
        return 0.0
    ends = np.asarray(mesh.ev_indices())
    ring = sp.coo_matrix((np.ones(2 * len(ends)), (ends.ravel(), ends[:, ::-1].ravel())), shape=(nv, nv)).tocsr()
    ring = ring + sp.identity(nv, format="csr")
    defect = np.where(interior, 2.0 * np.pi - angle_sum, 0.0)
    inner_area = np.where(interior, area, 0.0)
    summed_defect, summed_area = ring @ (ring @ defect), ring @ (ring @ inner_area)
    a = area[interior]
    k = summed_defect[interior] / summed_area[interior]
    mean = float((a * k).sum() / a.sum())
    return float(np.sqrt((a * (k - mean) ** 2).sum() / a.sum()) * area.sum() / (4.0 * np.pi))


def corner_turning(mesh):
    """The fraction of the boundary's turning that happens at its corners (0 on a closed mesh).

    The boundary turns at a boundary vertex by ``pi`` minus its angle sum (its
    geodesic curvature); a corner turns by more than ``CORNER_DEGREES``. A
    polygon (a grid, a strip, a parallelogram) turns only at its corners (1.0);
    a round disk turns a little at every vertex (0.0); a scanned patch's ragged
    boundary lies in between.

    Returns
    -------
    float
        In [0, 1]; 0.0 when the boundary does not turn at all (a cylinder).

    Examples
    --------
    >>> import halfedge as he
    >>> corner_turning(he.shapes.grid(6, 6))
    1.0
    >>> corner_turning(he.shapes.disk(8))
    0.0
    """
    boundary = np.asarray(mesh.boundary_vertex_mask())
    if not boundary.any():
        return 0.0
    fv = np.asarray(mesh.fv_indices())
    angle_sum = np.bincount(fv.ravel(), weights=np.asarray(ops.corner_angles(mesh)).ravel(),
                            minlength=mesh.n_vertices)
    turning = np.abs(np.pi - angle_sum[boundary])
    total = turning.sum()
    if not total > 1e-9:
        return 0.0
    return float(turning[turning > np.radians(CORNER_DEGREES)].sum() / total)


def _is_a_disk(mesh):
    """Euler characteristic 1 over the vertices in faces (isolated vertices do not count)."""
    used = int((np.asarray(mesh.vertex_halfedge) >= 0).sum())
    return used - mesh.n_edges + mesh.n_faces == 1


def _rule(mesh, intrinsic_delaunay=True, refine=False):
    """(t_coef, boundary, shift, reason): the default rule (see :func:`default_settings`)."""
    if not intrinsic_delaunay:
        return 1.0, "neumann", "source", "the practical's method (intrinsic_delaunay=False)"
    variation = curvature_variation(mesh)
    constant = variation < CONSTANT_CURVATURE_TOLERANCE
    if refine and constant:
        return (REFINED_CONSTANT_CURVATURE_T_COEF, "neumann" if mesh.is_closed() else "average", "one_ring",
                f"refine=True, constant Gaussian curvature ({variation:.2g})")
    if mesh.is_closed():
        if constant:
            return (CONSTANT_CURVATURE_T_COEF, "neumann", "one_ring",
                    f"closed, constant Gaussian curvature ({variation:.2g})")
        return DEFAULT_T_COEF, "neumann", "source", f"closed, varying Gaussian curvature ({variation:.2g})"
    if constant and mesh.n_boundary_loops == 1 and _is_a_disk(mesh):
        corners = corner_turning(mesh)
        if corners > 0.5:
            return (POLYGON_T_COEF, "average", "one_ring",
                    f"with boundary, a polygon of constant Gaussian curvature ({variation:.2g}; "
                    f"{corners:.0%} of the boundary's turning at corners)")
    return (BOUNDARY_T_COEF, "average", "one_ring",
            f"with boundary, {'constant' if constant else 'varying'} Gaussian curvature ({variation:.2g})")


def default_shift(mesh, intrinsic_delaunay=True):
    """The ``shift`` that ``HeatGeodesics(mesh)`` uses by default: ``"source"`` or ``"one_ring"``.

    ``"source"`` on closed meshes whose Gaussian curvature varies and with
    ``intrinsic_delaunay=False`` (the practical's), ``"one_ring"`` elsewhere
    (:func:`default_settings` states the whole rule).

    Examples
    --------
    >>> import halfedge as he
    >>> default_shift(he.shapes.torus(32, 16)), default_shift(he.shapes.grid(6, 6))
    ('source', 'one_ring')
    """
    return _rule(mesh, intrinsic_delaunay)[2]


def default_settings(mesh, intrinsic_delaunay=True, mean_edge_length=None):
    """The ``t_coef`` and boundary condition that ``HeatGeodesics(mesh)`` uses by default.

    The rule, chosen on the accuracy battery of ``python -m benchmarks --stage
    accuracy`` (docs/heat-method.md), on the intrinsic Delaunay triangulation:
    **on a closed mesh, Neumann and t_coef = 2 where the Gaussian curvature is
    constant (:func:`curvature_variation` below
    ``CONSTANT_CURVATURE_TOLERANCE``), 0.8 where it varies; on a mesh with
    boundary, the average of the Neumann and Dirichlet heat with t_coef = 1.4
    on a polygon of constant curvature (one boundary loop of a disk, turning
    at its corners: :func:`corner_turning` above 0.5) and 0.8 elsewhere; the
    distance's constant is fit on the sources' one rings
    (``shift="one_ring"``) except on closed meshes of varying curvature,
    where it is 0 at the sources** (:func:`default_shift`). With
    ``intrinsic_delaunay=False`` the defaults are the practical's
    (``t_coef = 1``, Neumann, ``shift="source"``), so that the solver equals
    :func:`halfedge.solvers.geodesics_in_heat`.

    Parameters
    ----------
    mesh : SurfaceMesh
    intrinsic_delaunay : bool
    mean_edge_length : float, optional
        Unused (kept for the callers of the first version of the rule).

    Returns
    -------
    t_coef : float
    boundary : str
    reason : str
        The clause of the rule that applied, for messages and reports.

    Examples
    --------
    >>> import halfedge as he
    >>> default_settings(he.shapes.icosphere(3))[:2]
    (2.0, 'neumann')
    >>> default_settings(he.shapes.torus(32, 16))[:2]
    (0.8, 'neumann')
    >>> default_settings(he.shapes.grid(6, 6))[:2]       # a flat polygon
    (1.4, 'average')
    >>> default_settings(he.shapes.disk(4))[:2]          # flat, but a round boundary
    (0.8, 'average')
    """
    t_coef, boundary, _, reason = _rule(mesh, intrinsic_delaunay)
    return t_coef, boundary, reason


class HeatGeodesics:
    """Geodesic distances by the heat method, prefactored for many queries.

    Parameters
    ----------
    mesh : SurfaceMesh
        Triangle mesh (positive cotan weights are not required), or a
        polygon mesh with ``intrinsic_delaunay=False`` (see that parameter).  Several
        connected components are fine (each is solved separately; those
        without a source get distance ``inf``).
    t_coef : float or "auto", optional
        Time step ``t = t_coef * h^2``, h the mean edge length (of the
        intrinsic triangulation by default).  Default (``None`` or
        ``"auto"``): the rule of :func:`default_settings`, chosen on the
        accuracy battery (docs/heat-method.md): **2 on closed meshes of
        constant Gaussian curvature (spheres), 1.4 on polygons of constant
        curvature (flat sheets with straight sides), else 0.8**
        (``t_coef = 1`` with ``intrinsic_delaunay=False``, the practical's;
        4 where the curvature is constant with ``refine=True``).  Larger ``t`` smooths
        the distance (more robust on bad meshes, less accurate near the
        source and where the curvature varies); smaller ``t`` is sharper but
        the heat underflows on large meshes (:class:`HeatUnderflowWarning`).
    boundary : {"average", "neumann", "dirichlet"} or "auto", optional
        Boundary condition of the heat step on meshes with boundary:
        ``"neumann"`` (insulated, ``du/dn = 0``), ``"dirichlet"``
        (``u = 0`` on the boundary, which bends the distance isolines
        towards the boundary) or ``"average"``, the mean of the two heat
        solutions (the paper's section 3.2.2, libigl's choice).  Default
        (``None`` or ``"auto"``): ``"average"`` with the intrinsic Delaunay
        triangulation, refined or not (it beats Neumann on the battery's
        scanned and flat meshes), ``"neumann"`` with
        ``intrinsic_delaunay=False`` (the practical's).  Irrelevant on closed
        meshes.  The Poisson step always has natural boundary conditions.
    backend : str
        Linear solver backend of :func:`halfedge.solvers.linear.factorize`
        (``"auto"``, ``"scipy"``, ``"cholespy"``, ``"pardiso"``, ``"qdldl"``,
        ``"amg"``). With the iterative ``"amg"`` only the Poisson step is iterative and
        the heat step uses the ``"auto"`` direct backend: the heat decays
        exponentially away from the sources, and an iterative solution is
        accurate only to ``rtol * max(u)``, so its gradient far from the
        source would be noise, while a direct (Cholesky) solve keeps the tiny
        entries accurate (all direct backends agree to 1e-8).

        Which backend ``"auto"`` takes depends on when the systems are
        factored. On first use (a query without :meth:`precompute`) it is
        QDLDL up to :data:`FIRST_USE_QDLDL_MAX_N` unknowns and PARDISO above,
        when installed: the heat and Poisson systems share one analysis
        (:func:`~halfedge.solvers.factorize_shared`), the cheapest way to a
        first answer at every size measured. :meth:`precompute`
        prepares for many queries: it takes :func:`~halfedge.solvers.auto_backend`,
        i.e. cholespy below 20,000 vertices, whose solves cost 1.2 to 3 times
        less per column there, and PARDISO (still one shared analysis) above
        (``docs/design/solvers.md``). Give a backend by name to choose yourself.
    mass : {"barycentric", "voronoi"}
        Lumped mass matrix (barycentric: the practical's, and
        geometry-central's / potpourri3d's).
    intrinsic_delaunay : bool or None
        None (default): True on a triangle mesh, False on a polygon mesh.
        True: run the three steps on the intrinsic Delaunay
        triangulation of the mesh's tufted cover
        (:func:`halfedge.intrinsic.intrinsic_delaunay` with ``tufted=True``:
        same vertices and metric, edges flipped by their lengths until every
        cotan weight, boundary edges included, is >= 0; mollified by
        ``INTRINSIC_MOLLIFY_FACTOR`` where a triangle is nearly degenerate),
        with ``h`` the mean length of its edges. This is potpourri3d's
        robust mode. False: the practical's method on the mesh's own
        triangles (libigl's and potpourri3d's ``use_robust=False``; equal to
        :func:`halfedge.solvers.geodesics_in_heat`). Chosen by accuracy
        against exact distances (docs/heat-method.md): never worse beyond
        noise on spot, bunnyhead, icospheres and random flat disks, and far
        better on meshes of obtuse triangles, where the mesh's own Laplacian
        has negative weights and its heat step breaks down. On a closed mesh
        that is already Delaunay the two are identical.
        ``normalized_gradient`` then shows ``-grad u / |grad u|`` of the same
        heat ``u`` on the mesh's faces (the Poisson step integrates X on the
        intrinsic triangles). On a polygon mesh (quads, mixed; only
        ``intrinsic_delaunay=False``) the three steps use the polygon operators
        of de Goes, Butts and Desbrun (2020), which are the practical's on
        triangles: :func:`halfedge.operators.polygon_laplacian`, the lumped
        :func:`~halfedge.operators.polygon_mass_matrix` and the polygon
        gradient and divergence (as geometry-central's
        ``PolygonMeshHeatSolver``); sources are vertices or ``(edge, t)``
        points (a ``(face, b)`` point needs a triangle face).
    refine : bool
        True: run the three steps on the intrinsic Delaunay *refinement* of
        the mesh (:func:`halfedge.intrinsic.refine_delaunay`, mollified like
        ``intrinsic_delaunay=True``): vertices are inserted until every
        triangle's angles are at least ``min_angle`` (except at vertices
        whose angle sum is below 60 degrees), which fixes the heat method's
        breakdown on coarse meshes of slivers. ``L``, ``M`` and ``G`` then act
        on the V + K vertices of the refined triangulation (``h`` is its mean
        edge length); :meth:`distance` and :meth:`distances` report the
        distance at the mesh's V vertices, :meth:`refined_distance` at all
        of them (their locations: ``intrinsic.vertex_positions()``). Points on
        edges and in faces are located in the refined triangles (an
        ``(edge, t)`` point as the same point in a face of the edge).
        ``t_coef``, ``boundary`` and ``shift`` follow the same default rule
        (decided on the input mesh), with ``h`` the refined triangulation's
        mean edge length, except ``t_coef = 4`` where the curvature is
        constant (``REFINED_CONSTANT_CURVATURE_T_COEF``). Default False.
    min_angle : float
        The angle bound of the refinement in degrees, in (0, 30] (default 25).
    max_insertions : int or None
        The refinement's insertion cap (default ``10 V + 1000``, plus room for
        the size bound); reaching it warns
        (:class:`halfedge.intrinsic.RefinementCapWarning`).
    max_circumradius : float, "auto" or None
        The refinement's size bound: triangles with a larger circumradius are
        refined too. ``"auto"`` (default): ``sqrt(A / REFINE_RESOLUTION)``, A
        the surface area, so that a coarse mesh is refined to about
        ``REFINE_RESOLUTION / 1.5`` vertices' worth of spacing (the heat
        method's error grows with the spacing, and refining does not change
        the surface); a mesh finer than that is left to the angle bound.
        None: the angle bound only.
    stabilization : float
        The polygon Laplacian's stabilization (``lambda > 0`` of
        :func:`halfedge.operators.polygon_laplacian`, default 1, as
        potpourri3d's ``PolygonMeshHeatSolver``); used on polygon meshes only
        (it has no effect on triangles). It changes the accuracy
        (docs/heat-method.md, "Polygon meshes").
    shift : {"source", "one_ring"} or "auto", optional
        How the Poisson solution's free constant is fixed. ``"source"``: the
        distance is 0 at the sources (the practical's; the weighted mean
        over a point source's corners, see Notes). ``"one_ring"``: the
        constant is fit on the vertices around the sources, where the
        distance is known exactly and the solution is smooth
        (:func:`one_ring_fit`): the Poisson
        solution is a cone at a source vertex, whose apex a linear element
        cannot carry, so its value there is off by a fraction of an edge
        length and the source shift moves the whole field by that much. The
        distance is still exactly 0 at source vertices. Default (``None``
        or ``"auto"``): ``"one_ring"`` except on closed meshes of varying
        curvature (:func:`default_shift`; docs/heat-method.md has the
        measurements).

    Attributes
    ----------
    mesh : SurfaceMesh
    t : float
        The time step actually used.
    mean_edge_length : float
    boundary : str
        The boundary condition actually used.
    shift : str
        The shift actually used (``"source"`` or ``"one_ring"``).
    t_coef : float
        The ``t_coef`` actually used.
    default_reason : str or None
        Which clause of the default rule chose ``t_coef`` / ``boundary`` /
        ``shift`` (None when all three were given).
    backend, heat_backend : str
        Backend requested for the Poisson step and for the heat step (the
        same, except ``"auto"`` for the heat step when ``backend="amg"``).
    factorizations : dict
        The factorizations made so far (keys ``"heat_neumann"``,
        ``"heat_dirichlet"``, ``"poisson"``); each is made once, on first use
        (or by :meth:`precompute`).
    intrinsic : IntrinsicTriangulation or None
        The intrinsic Delaunay triangulation (``intrinsic_delaunay=True``),
        or its refinement (``refine=True``: ``intrinsic.n_insertions``
        vertices inserted).

    Notes
    -----
    **Sources.** A source set is a vertex id, a sequence of vertex ids,
    points on edges given as ``(edge, t)`` tuples with a float ``t`` in
    [0, 1] (the point ``(1 - t) p0 + t p1`` of ``mesh.edge_vertices(edge)``,
    as :meth:`SurfaceMesh.split_edge` places a vertex), or points inside
    faces given as ``(face, (b0, b1, b2))`` pairs with barycentric
    coordinates relative to ``mesh.fv_indices()[face]`` (each in [0, 1],
    summing to 1); a sequence may mix them (``(3, 5)`` with an integer
    second item is two vertex ids).  The heat step's right-hand side is the
    integrated Dirac delta of the source set: 1 at each source vertex,
    ``(1 - t, t)`` at an edge point's two ends, the barycentric coordinates
    at a face point's three corners.  For one vertex source this is the practical's
    ``M U0`` up to the factor ``M_ss`` (irrelevant: only the direction of
    ``grad u`` is used).

    **Normalisation.** Where ``|grad u|^2`` is outside [1e-200, 1e200]
    ``grad u`` is divided by its largest absolute component before taking
    the norm (as libigl does): far from the source ``|grad u|^2`` underflows
    on a large mesh although ``grad u`` itself is representable.  Faces
    where ``grad u`` is exactly 0 get ``X = 0``.  Where ``u`` itself
    underflows (|u| < 1e-318: 0, or subnormal with fewer than 16 bits;
    subnormal values with more bits are still accurate), X is taken from
    the heat at time 2t (4t, ...) on the affected faces and a
    :class:`HeatUnderflowWarning` says so; :class:`HeatUnderflowError` is
    raised only if even ``1024 t`` underflows.  If the result goes below
    ``-0.05 max(d)`` (the heat step broke down, typically at a source next
    to strongly negative cotan weights), a ``RuntimeWarning`` suggests a
    larger ``t_coef``.

    **Regularisation.** ``L`` is singular (constants per component).
    Rather than factoring ``L + eps I`` (potpourri3d's choice, which biases
    the solution and costs accuracy on fine meshes), one vertex per
    component is pinned to 0: its row and column are replaced by an
    identity row, which is Dirichlet elimination without re-indexing.  The
    right-hand side ``-div(X) / 2`` sums to zero over every component (each
    face's contributions cancel), so this is an exact solution, defined up
    to the constant that the shift below fixes (the same solution as
    libigl's mean-zero constraint: with libigl's settings,
    ``boundary="average", mass="voronoi"``, the distances equal
    ``igl.heat_geodesics_solve``'s up to rounding).  Dirichlet rows of the
    heat step are handled the same way.

    **Shift.** On every component with sources, ``phi`` is shifted by one
    constant. With ``shift="source"`` it makes the weighted mean of
    ``phi - d_expected`` over the source corners 0: for vertex sources that
    is the mean of ``phi`` over the source vertices; for a point source the
    corners count with their barycentric weights and ``d_expected`` is the
    straight-line distance from the point to the corner (as in
    geometry-central). With ``shift="one_ring"`` the same mean is taken
    over the one rings of the source corners instead, each ring vertex
    expected at its exact distance from the source on the cone of its
    corner, and source vertices are then set to 0.  With
    several sources ``phi`` is not exactly equal on all of them (the
    normalised field is not exactly integrable), so the shifted distance is
    slightly negative at some sources and slightly positive at others; a
    single constant shift keeps the shape of ``phi``.  (CGAL instead
    reports ``min_s |phi - phi(s)|``, which folds the values between the
    smallest and largest source value towards 0 and about halves
    distances near a boundary used as the source set, cgal#9565.)

    Examples
    --------
    >>> import halfedge as he
    >>> from halfedge.solvers import HeatGeodesics
    >>> mesh = he.shapes.icosphere(3)
    >>> solver = HeatGeodesics(mesh)
    >>> d = solver.distance(0)                  # factors on first use
    >>> d2 = solver.distance([0, 5])            # reuses the factorizations
    >>> D = solver.distances([0, 1, 2])         # (3, V), many right-hand sides at once
    >>> bool(abs(d.max() - 3.1416) < 0.1)       # the antipode on the unit sphere: ~pi
    True
    """

    def __init__(self, mesh, t_coef=None, boundary=None, backend="auto", *, mass="barycentric",
                 intrinsic_delaunay=None, refine=False, min_angle=25.0, max_insertions=None,
                 max_circumradius="auto", stabilization=1.0, shift=None):
        if mesh.n_faces == 0:
            raise ValueError("HeatGeodesics needs a mesh with at least one face")
        self.polygon = not mesh.is_triangle_mesh()
        if intrinsic_delaunay is None:
            intrinsic_delaunay = not self.polygon
        if self.polygon and (intrinsic_delaunay or refine):
            raise NotATriangleMeshError(
                f"HeatGeodesics: {'refine=True' if refine else 'intrinsic_delaunay=True'} needs a triangle mesh; "
                f"on a polygon mesh (face {int(np.flatnonzero(np.asarray(mesh.face_sizes()) != 3)[0])} is not a "
                "triangle) use intrinsic_delaunay=False (the polygon operators, the default there) or "
                "mesh.triangulated()")
        if self.polygon:
            ops.polygon.check_polygon_mass(mass, "HeatGeodesics")
        try:
            self.stabilization = float(stabilization)
        except (TypeError, ValueError):
            raise ValueError(f"stabilization must be a non-negative number, got {stabilization!r}") from None
        if not (np.isfinite(self.stabilization) and self.stabilization > 0):
            raise ValueError(f"stabilization must be a positive finite number (with 0 the polygon Laplacian has "
                             f"checkerboard functions in its kernel and cannot be factored), got {stabilization!r}")
        self.intrinsic_delaunay = bool(intrinsic_delaunay)
        auto_t = t_coef is None or (isinstance(t_coef, str) and t_coef == "auto")
        auto_bc = boundary is None or boundary == "auto"
        auto_shift = shift is None or (isinstance(shift, str) and shift == "auto")
        self.default_reason = None
        if auto_t or auto_bc or auto_shift:
            rule_t, rule_bc, rule_shift, self.default_reason = _rule(mesh, self.intrinsic_delaunay, refine)
            shift = rule_shift if auto_shift else shift
            t_coef = rule_t if auto_t else t_coef
            boundary = rule_bc if auto_bc else boundary
        try:
            t_coef = float(t_coef)
        except (TypeError, ValueError):
            raise ValueError(f"t_coef must be a positive number or 'auto', got {t_coef!r}") from None
        if not (np.isfinite(t_coef) and t_coef > 0):
            raise ValueError(f"t_coef must be positive and finite, got {t_coef}")
        if not (isinstance(shift, str) and shift in SHIFTS):
            raise ValueError(f"shift must be one of {SHIFTS} or 'auto', got {shift!r}")
        if boundary not in BOUNDARY_CONDITIONS:
            raise ValueError(f"boundary must be one of {BOUNDARY_CONDITIONS} or 'auto', got {boundary!r}")
        if backend != "auto" and not (backend in linear.BACKENDS and linear.backend_available(backend)):
            linear.factorize(sp.eye(1, format="csr"), backend)  # raises the solver module's clear error
        self.mesh = mesh
        self.t_coef = t_coef
        self.boundary = boundary
        self.shift = shift
        self.backend = backend
        self.heat_backend = "auto" if backend == "amg" else backend
        self.mass = check_mass_kind(mass)
        self.refine = bool(refine)
        if isinstance(min_angle, bool) or not isinstance(min_angle, (int, float, np.integer, np.floating)) \
                or not 0.0 < float(min_angle) <= 30.0:
            raise ValueError(f"min_angle must be a number of degrees in (0, 30] (the refinement's angle bound), "
                             f"got {min_angle!r}")
        self.intrinsic = None
        if self.refine:
            from halfedge.intrinsic import refine_delaunay
            if not self.intrinsic_delaunay:
                raise ValueError("refine=True runs on an intrinsic triangulation: it cannot be combined with "
                                 "intrinsic_delaunay=False")
            if isinstance(max_circumradius, str):
                if max_circumradius != "auto":
                    raise ValueError(f"max_circumradius must be a length, 'auto' or None, got {max_circumradius!r}")
                max_circumradius = float(np.sqrt(np.asarray(ops.face_areas(mesh)).sum() / REFINE_RESOLUTION))
            self.intrinsic = refine_delaunay(mesh, min_angle, max_insertions, max_circumradius=max_circumradius,
                                             mollify_factor=INTRINSIC_MOLLIFY_FACTOR)
            self.mean_edge_length = self.intrinsic.mean_edge_length()
        elif self.intrinsic_delaunay:
            # built now: t comes from its edges (the spacing the method runs on, as geometry-central)
            from halfedge.intrinsic import intrinsic_delaunay as build_intrinsic
            self.intrinsic = build_intrinsic(mesh, mollify_factor=INTRINSIC_MOLLIFY_FACTOR, tufted=True)
            self.mean_edge_length = self.intrinsic.mean_edge_length()
        else:
            V, ev = np.asarray(mesh.positions), mesh.ev_indices()
            d = V.take(ev[:, 1], axis=0) - V.take(ev[:, 0], axis=0)     # take: ~4x faster than V[ev[:, 1]]
            self.mean_edge_length = float(np.sqrt(np.einsum("ij,ij->i", d, d)).mean())
        if not self.mean_edge_length > 0:
            raise ValueError("HeatGeodesics: the mean edge length is 0 (all vertices coincide)")
        self.t = t_coef * self.mean_edge_length ** 2
        self.factorizations = {}
        self._for_many_queries = False      # set by precompute(): see the class's ``backend``
        self._ops = None                                   # the matrices, built on first use
        self._rings = None                                 # the one rings of shift="one_ring", likewise
        self._labels = np.asarray(mesh.connected_components())
        self._n_components = int(self._labels.max()) + 1
        self._isolated = np.asarray(mesh.vertex_halfedge) < 0
        self._boundary_mask = np.asarray(mesh.boundary_vertex_mask())
        self._n = mesh.n_vertices                          # unknowns: the vertices L and M act on
        if self.refine:                                    # ... and the inserted ones
            inserted_in = np.asarray(mesh.fv_indices())[self.intrinsic.inserted_faces, 0]
            self._labels = np.concatenate([self._labels, self._labels[inserted_in]])
            self._isolated = np.concatenate([self._isolated, np.zeros(inserted_in.size, bool)])
            self._boundary_mask = self.intrinsic.boundary_vertex_mask()
            self._n = self.intrinsic.n_vertices
        self._has_boundary = bool(self._boundary_mask.any())
        # vertices whose heat is 0 by construction (isolated; the boundary for Dirichlet): never "lost"
        self._no_heat = self._isolated | (self._boundary_mask if boundary == "dirichlet" else False)
        # Poisson regularisation: one pinned vertex (phi = 0) per component
        self._pins = np.zeros(self._n, bool)
        self._pins[component_first_vertices(self._labels)] = True
        self._pin_ids = np.flatnonzero(self._pins)

    # ------------------------------------------------------------------ factor M + tL and L, once
    def precompute(self):
        """Build the operators and factor ``M + t L`` and ``L`` now, ready for many queries.

        Without it the systems are factored on first use. With
        ``backend="auto"`` the two differ in the backend they take (see
        ``backend``): the one with the cheapest solves here, the one with the
        cheapest factorization on first use. Does nothing if the systems are
        already factored.

        Returns
        -------
        self
        """
        self._for_many_queries = True
        try:
            for name in self._heat_factor_names():
                self._factor(name)
            self._factor("poisson")
        finally:
            self._for_many_queries = False
        if self.shift == "one_ring":
            self._ring_table()
        return self

    def _ring_table(self):
        """The input mesh's one rings for ``shift="one_ring"`` (:func:`ring_table`), built on first use."""
        if self._rings is None:
            self._rings = ring_table(self.mesh)
        return self._rings

    def _operators(self):
        """L, M, the in-plane gradient G (2F, V) and ``-div / 2`` (V, 2F): a HeatOperators, made once."""
        if self._ops is None:
            if self.intrinsic_delaunay:
                self._ops = intrinsic_operators(self.intrinsic, self.mass)
            elif self.polygon:
                self._ops = polygon_operators(self.mesh, self.mass, self.stabilization)
            else:
                self._ops = mesh_operators(self.mesh, self.mass)
        return self._ops

    def _factor(self, name, scale=1):
        """The factorization ``name``, made once: "heat_neumann" / "heat_dirichlet" or "poisson".

        The heat systems are ``M + (scale t) L`` (``scale > 1`` only when the
        heat underflows), with isolated vertices (and, for Dirichlet, the
        boundary) decoupled; the Poisson system is ``L`` with one vertex per
        component pinned.
        """
        key = name if scale == 1 else f"{name}@{scale}t"
        fac = self.factorizations.get(key)
        if fac is None:
            heat_backend, poisson_backend = self._resolved(self.heat_backend), self._resolved(self.backend)
            if scale == 1 and heat_backend == poisson_backend and heat_backend in ("pardiso", "qdldl"):
                # one analysis for every system of the three steps: all are needed for a distance
                names = self._heat_factor_names() + ("poisson",)
                # regular by construction (a pinned vertex per component, decoupled rows): no kernel check
                # positive definite too (a PSD Laplacian plus M or a pin): no pivot check
                facs = linear.factorize_shared([self._system(n, 1) for n in names], heat_backend,
                                               check_symmetric=False, check_kernel=False, check_definite=False)
                self.factorizations.update(zip(names, facs))
                fac = self.factorizations[key]
            else:
                backend = poisson_backend if name == "poisson" else heat_backend
                fac = self.factorizations[key] = linear.factorize(self._system(name, scale), backend,
                                                                  check_symmetric=False)
        return fac

    def _resolved(self, backend):
        """The backend name ``backend`` stands for now ("auto" resolved: see the class's ``backend``)."""
        name = str(backend).lower()
        if name != "auto":
            return name
        if not self._for_many_queries:
            if self._n <= FIRST_USE_QDLDL_MAX_N and linear.backend_available("qdldl"):
                return "qdldl"
            if linear.backend_available("pardiso"):
                return "pardiso"
        return linear.auto_backend(self._n)

    def _system(self, name, scale):
        """The matrix of system ``name`` (see :meth:`_factor`), its fixed rows decoupled."""
        L, M = self._operators().L, self._operators().M
        if name == "poisson":
            return decouple(L, self._pins)
        return decouple(heat_system(L, M, scale * self.t), self._heat_fixed(name))

    def _heat_factor_names(self):
        if not self._has_boundary or self.boundary == "neumann":
            return ("heat_neumann",)
        if self.boundary == "dirichlet":
            return ("heat_dirichlet",)
        return ("heat_neumann", "heat_dirichlet")

    def _heat_fixed(self, name):
        """(V,) bool: rows decoupled in the heat system (isolated vertices; boundary for Dirichlet)."""
        if name == "heat_dirichlet":
            return self._isolated | self._boundary_mask
        return self._isolated

    # ------------------------------------------------------------------ the three steps
    def _fields(self, sources, report, ws=None):
        """Distance fields (V, k) of parsed source sets: the three steps."""
        U = self._solve_heat_flow(sources, ws=ws)                   # 1. (M + t L) u = delta
        X = self._normalize_gradient(U, sources, report, ws)        # 2. X = -grad u / |grad u|
        D = self._solve_poisson(X, sources, ws)                     # 3. L phi = -div(X) / 2, shifted
        negative_distance(D, sources, self._n_components, report)
        return D

    def _solve_heat_flow(self, sources, scale=1, ws=None):
        """Step 1: ``(M + scale t L) u = delta`` for each source set: (V, k).

        ``delta`` is the integrated Dirac delta of the set; with
        ``boundary="average"`` the Neumann and Dirichlet solutions are
        averaged.  The right-hand sides are built here, finite and in the
        memory order the backend takes (``rhs_order``), so they go to
        ``solve_into`` without the checks of ``solve``.  ``ws``: a
        :class:`Workspace` for the right-hand sides and the first solution.
        """
        names = self._heat_factor_names()
        order = self._factor(names[0], scale).rhs_order
        k = len(sources)
        delta = heat_rhs(sources, self._n, order, None if ws is None else ws.array("rhs", k, order))
        if self._has_boundary and self.boundary == "dirichlet":
            for s in sources:
                if (self._boundary_mask[s.verts] | (s.weights <= 0)).all():
                    raise ValueError(
                        f"source {s.text} lies on the boundary, where boundary='dirichlet' fixes u = 0; "
                        "use boundary='average' or 'neumann'")
        U = None
        for name in names:
            fixed = self._heat_fixed(name)
            b = delta
            if fixed.any():
                b = delta.copy(order="K")
                b[fixed] = 0.0
            u = self._factor(name, scale).solve_into(
                b, ws.array("heat", k, order) if U is None and ws is not None else None)
            if U is None:
                U = u
            else:
                U += u
                U *= 0.5
        if ws is not None:
            clear_rhs(delta, sources)
        return U

    def _normalize_gradient(self, U, sources, report, ws=None):
        """Step 2: ``X = -grad u / |grad u|`` per face, in-plane components: (2, F, k).

        Stable for tiny and huge gradients; where the heat underflowed, X
        comes from the heat at 2t, 4t, ... (:func:`patch_underflow`).
        """
        X = self._operators().normalized_gradient(U, ws)
        u_min = U.min()
        negative_heat(U, sources, report, u_min)
        lost = lost_heat(U, sources, self._labels, self._n_components, self._no_heat, u_min)
        if lost is not None:
            patch_underflow(X, lost, sources, self._operators().faces, self._directions_at, report)
        return X

    def _solve_poisson(self, X, sources, ws=None):
        """Step 3: ``L phi = -div(X) / 2``, shifted to ~0 on the sources; inf where no source: (V, k)."""
        fac = self._factor("poisson")
        b = self._operators().half_divergence(X, fac.rhs_order, ws)
        b[self._pin_ids] = 0.0
        # (b is finite: X is a unit or zero field, NaN only if the heat was, which a direct solve excludes)
        phi = fac.solve_into(b, None if ws is None else ws.array("phi", X.shape[2], fac.rhs_order))
        return shift_to_sources(phi, sources, self._labels, self._n_components)

    def _directions_at(self, sources, scale):
        """Steps 1-2 at time ``scale * t`` for the underflow fallback: X and the heat still lost."""
        U = self._solve_heat_flow(sources, scale)
        X = self._operators().normalized_gradient(U)
        return X, lost_heat(U, sources, self._labels, self._n_components, self._no_heat)

    # ------------------------------------------------------------------ public queries
    def distance(self, sources):
        """Geodesic distance from a source set to every vertex.

        Parameters
        ----------
        sources : int, sequence, (edge, t) or (face, barycentric) pair
            A vertex id, a sequence of vertex ids and/or ``(edge, t)`` and
            ``(face, (b0, b1, b2))`` points (see the class notes).  Several
            sources give the distance to the nearest one.

        Returns
        -------
        d : ndarray, shape (V,)
            Approximate geodesic distance, ~0 at the sources (exactly 0 for
            one vertex source), ``inf`` on components without a source.

        Raises
        ------
        IndexOutOfRangeError
            A source vertex, edge or face id is out of range.
        ValueError
            Empty source set, bad barycentric coordinates, an edge position
            ``t`` outside [0, 1], a source on the boundary with
            ``boundary="dirichlet"``.
        HeatUnderflowError
            ``u`` underflowed even at time ``1024 t``: use a larger ``t_coef``.

        Warns
        -----
        HeatUnderflowWarning
            ``u`` underflowed far from the sources and the longer-time
            fallback was used there.
        RuntimeWarning
            The distance goes far below 0 (the heat step broke down).

        Examples
        --------
        >>> import halfedge as he
        >>> solver = HeatGeodesics(he.shapes.icosphere(2))
        >>> float(solver.distance(0)[0])                        # one source: exactly 0 there
        0.0
        >>> d_edge = solver.distance((5, 0.25))                 # a quarter along edge 5
        >>> d = solver.distance([0, 7])                         # several: ~0 at each
        >>> bool(abs(d[[0, 7]]).max() < 1e-3 * d.max())
        True
        """
        report = Report(self)
        d = self._fields([self._parse(sources)], report)[:self.mesh.n_vertices, 0]
        report.emit(1)
        return d

    def refined_distance(self, sources):
        """The distance at every vertex the method runs on: the mesh's V, then the K inserted ones.

        With ``refine=True`` the inserted vertex ``V + k`` lies on the mesh at
        ``intrinsic.vertex_positions()[V + k]`` (input face
        ``intrinsic.inserted_faces[k]``, barycentric coordinates
        ``intrinsic.inserted_barycentric[k]``); otherwise this is
        :meth:`distance`.

        Returns
        -------
        d : ndarray, shape (V + K,)
            ``d[:V] == distance(sources)``.

        Examples
        --------
        >>> import halfedge as he
        >>> solver = HeatGeodesics(he.shapes.icosphere(1), refine=True, min_angle=30.0)
        >>> solver.refined_distance(0).shape == (solver.intrinsic.n_vertices,)
        True
        """
        report = Report(self)
        d = self._fields([self._parse(sources)], report)[:, 0]
        report.emit(1)
        return d

    def _parse(self, sources):
        """:func:`parse_sources` on the mesh; with ``refine=True`` points (on edges, in faces) are located in the refined triangles."""
        parsed = parse_sources(self.mesh, sources)
        if self.shift == "one_ring":
            if parsed.vertex is not None:                    # one vertex: slices of the ring table
                parsed.fit = vertex_ring_fit(self._ring_table(), parsed.vertex)
            else:
                parsed.fit = one_ring_fit(self.mesh, sources)
        if not self.refine or parsed.vertex is not None or isinstance(sources, np.ndarray):
            return parsed                                    # (an array holds vertex ids only)
        items = face_points(self.mesh, sources)
        verts, weights, expected = [], [], []
        points = [item for item in items if not isinstance(item, int)]
        if points:
            f, b = self.intrinsic.locate([p[0] for p in points], [p[1] for p in points])
            layouts = ops.intrinsic.face_layouts_from_lengths(self.intrinsic.lengths[f])
            corners = np.asarray(self.intrinsic.faces)[f]
        k = 0
        for item in items:
            if isinstance(item, int):                        # an input vertex keeps its id
                verts.append([item])
                weights.append([1.0])
                expected.append([0.0])
                continue
            layout = layouts[k]
            verts.append(corners[k])
            weights.append(b[k])
            expected.append(np.linalg.norm(layout - b[k] @ layout, axis=1))
            k += 1
        return Sources(np.concatenate(verts).astype(np.int64), np.concatenate(weights), np.concatenate(expected),
                       parsed.text, fit=parsed.fit)

    def distances(self, list_of_sources):
        """Distance fields of many independent source sets at once.

        The heat and Poisson steps are solved for all source sets with one
        many-right-hand-side solve each, in equal batches no wider than the
        factorizations solve best (``Factorization.best_columns``, at most
        32) and narrower where the work arrays would pass about 256 MB, all
        batches sharing one set of work arrays.  The results equal separate
        :meth:`distance` calls up to rounding (with MKL installed the
        batches' sparse products sum in another order).

        Parameters
        ----------
        list_of_sources : sequence
            Each item is a source set as accepted by :meth:`distance`; e.g.
            ``[0, 5, [7, 9]]`` gives the fields of vertex 0, of vertex 5 and of
            the set {7, 9}.

        Returns
        -------
        D : ndarray, shape (k, V)
            ``D[j] == distance(list_of_sources[j])`` up to rounding.

        Examples
        --------
        >>> import halfedge as he
        >>> solver = HeatGeodesics(he.shapes.icosphere(2))
        >>> D = solver.distances([0, 5, [7, 9]])
        >>> D.shape
        (3, 162)
        """
        if isinstance(list_of_sources, np.ndarray):
            list_of_sources = list_of_sources.tolist()
        if not isinstance(list_of_sources, (list, tuple)) or len(list_of_sources) == 0:
            raise ValueError("distances() needs a non-empty sequence of source sets")
        parsed = [self._parse(s) for s in list_of_sources]
        nv = self._n
        factors = [self._factor(name) for name in self._heat_factor_names()] + [self._factor("poisson")]
        batch = batch_width(len(parsed), nv, self.mesh.n_faces, min(f.best_columns for f in factors))
        out = np.empty((len(parsed), nv))
        report = Report(self)
        ws = Workspace(nv, self._operators().G.shape[0], batch)
        for start in range(0, len(parsed), batch):
            store_fields(out, start, self._fields(parsed[start:start + batch], report, ws))
        report.emit(len(parsed))
        return out if nv == self.mesh.n_vertices else np.ascontiguousarray(out[:, :self.mesh.n_vertices])

    def heat(self, sources):
        """The heat ``u`` of step 1, ``(M + t L) u = delta_sources`` (practical Q8/Q9).

        Returns
        -------
        u : ndarray, shape (V,)
            Positive on the components of the sources when the cotan weights
            are positive, 0 elsewhere; averaged over the Neumann and
            Dirichlet solutions for ``boundary="average"``.
        """
        return self._solve_heat_flow([self._parse(sources)])[:self.mesh.n_vertices, 0]

    def normalized_gradient(self, sources):
        """The unit field ``X = -grad u / |grad u|`` of step 2 (practical Q9).

        Returns
        -------
        X : ndarray, shape (F, 3)
            Unit vectors tangent to the faces, pointing away from the
            sources; 0 on faces where ``grad u`` is exactly 0. With
            ``intrinsic_delaunay=True`` the step-2 field lives on the
            intrinsic triangles; this returns ``-grad u / |grad u|`` of the
            same heat ``u`` on the mesh's own faces (what Q9 draws).
        """
        if self.intrinsic_delaunay:
            # X of the intrinsic triangles has no place on the mesh's faces: show the direction of the
            # same heat u there instead (what the Poisson step integrates is the intrinsic X)
            return unit_rescaled(np.asarray(ops.gradient(self.mesh, self.heat(sources))).T).T
        X = self._directions(sources)
        return self._operators().to_3d(X[:, :, 0])

    def divergence_of_x(self, sources):
        """The practical's divergence ``div(X)_i = -sum_t X_t . (n_t x e_jk)`` (practical Q9).

        Returns
        -------
        div : ndarray, shape (V,)
            Positive at the sources (X diverges there), negative where
            fronts meet (the cut locus); sums to 0 over every component.
            Step 3 solves ``L phi = -div / 2``.
        """
        X = self._directions(sources)
        return -2.0 * (self._operators().Dh @ X.reshape(-1, 1))[:self.mesh.n_vertices, 0]

    def _directions(self, sources):
        """Steps 1-2 for one public call (its warnings emitted): X (2, F, 1)."""
        parsed = [self._parse(sources)]
        report = Report(self)
        X = self._normalize_gradient(self._solve_heat_flow(parsed), parsed, report)
        report.emit(1, stacklevel=4)
        return X

    def __repr__(self):
        made = ", ".join(f"{k}:{getattr(v, 'backend', '?')}" for k, v in self.factorizations.items()) or "none yet"
        return (f"<HeatGeodesics V={self.mesh.n_vertices} t={self.t:.3g} (t_coef={self.t_coef:g}) "
                f"boundary={self.boundary!r} factorizations: {made}>")


def geodesic_distance(mesh, sources, **kwargs):
    """Heat-method geodesic distance from ``sources`` (one shot).

    Parameters
    ----------
    mesh : SurfaceMesh
        Triangle mesh.
    sources :
        As for :meth:`HeatGeodesics.distance`.
    **kwargs :
        ``t_coef``, ``boundary``, ``backend``, ``mass``, ``intrinsic_delaunay``,
        ``refine``, ``min_angle``, ``max_insertions``, ``max_circumradius``
        of :class:`HeatGeodesics`.

    Returns
    -------
    d : ndarray, shape (V,)

    Notes
    -----
    Factors two or three sparse matrices each call: for several queries on
    the same mesh keep a :class:`HeatGeodesics` object.

    Examples
    --------
    >>> import halfedge as he
    >>> d = geodesic_distance(he.shapes.icosphere(2), 0)
    >>> d.shape
    (162,)
    """
    return HeatGeodesics(mesh, **kwargs).distance(sources)
