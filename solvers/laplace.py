"""Laplace, Poisson and heat-diffusion problems on triangle and polygon meshes (practical Q7-Q8).

All three use the weak cotan Laplacian ``L`` of :func:`halfedge.operators.cotan_laplacian`
(symmetric positive semi-definite: ``L_ii = sum_j w_ij``, ``L_ij = -w_ij``,
``w_ij = (cot a_ij + cot b_ij) / 2``) and a lumped mass matrix ``M``
(:func:`halfedge.operators.mass_matrix`). The smooth (analyst's) Laplace-Beltrami
operator ``Delta`` below, negative semi-definite, is discretised by ``-M^{-1} L``;
the practical's ``Delta_cotan = M^{-1} L`` (:func:`halfedge.operators.laplace_beltrami`)
is its negative, see docs/conventions.md:

========================  ==========================  ====================================
problem                   smooth                      discrete (solved here)
========================  ==========================  ====================================
:func:`solve_laplace`     Delta u = 0, u = g on S     L u = 0 on free rows, u = g on S
:func:`solve_poisson`     -Delta u = f, u = g on S    L u = M f on free rows, u = g on S
:func:`heat_diffusion`    du/dt = Delta u             (M + t L) U = M U0 (backward Euler)
========================  ==========================  ====================================

On a polygon mesh (quads, mixed, non-planar faces) ``L`` is
:func:`halfedge.operators.polygon_laplacian` (de Goes, Butts and Desbrun
2020, with its ``stabilization``, default 1) and ``M`` the lumped
:func:`halfedge.operators.polygon_mass_matrix`; both are the cotan
Laplacian and the barycentric mass on triangles, and ``L`` is exact on
linear functions of a planar mesh, so the statements below hold there too.
Only ``mass="barycentric"`` (the lumped mass) exists on polygon meshes.

Fixed (Dirichlet) vertices are eliminated from the system, not penalised:
:class:`halfedge.solvers.linear.DirichletSolver` factors the free block
``L_ff`` and solves ``L_ff u_f = b_f - L_fc g`` (the practical's warning after Q7).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

import halfedge.operators as ops

from . import linear
from ._common import (
    check_mass_kind,
    component_first_vertices,
    describe_component,
    vertex_index_array,
)

__all__ = ["solve_laplace", "solve_poisson", "heat_diffusion"]


def _vertex_values(values, positions, fixed, what="values"):
    """Evaluate ``values`` at the fixed vertices: array/scalar or callable of positions."""
    nc = fixed.size
    if callable(values):
        vals = np.asarray(values(np.array(positions[fixed])), dtype=float)
    else:
        vals = np.asarray(values, dtype=float)
    if vals.ndim == 0:
        vals = np.full(nc, float(vals))
    if vals.ndim not in (1, 2) or vals.shape[0] != nc:
        raise ValueError(f"{what} must have shape ({nc},) or ({nc}, k) (one per fixed vertex), got {vals.shape}")
    if not np.isfinite(vals).all():
        raise ValueError(f"{what} has non-finite entries")
    return vals


def _component_sums(labels, X, ncomp):
    """(C, k) sums of the rows of X (V, k) over each connected component."""
    S = sp.csr_matrix((np.ones(labels.size), (labels, np.arange(labels.size))), shape=(ncomp, labels.size))
    return np.asarray(S @ X)


def _laplacian(mesh, stabilization=1.0):
    """The cotan Laplacian on a triangle mesh; the polygon Laplacian on a polygon mesh."""
    if mesh.is_triangle_mesh():
        return ops.cotan_laplacian(mesh)
    if not (isinstance(stabilization, (int, float, np.integer, np.floating)) and stabilization > 0):
        raise ValueError(f"stabilization must be a positive number on a polygon mesh (with 0 the polygon "
                         f"Laplacian has checkerboard functions in its kernel), got {stabilization!r}")
    return ops.polygon_laplacian(mesh, stabilization=stabilization)


def _operators(mesh, caller, mass="barycentric", stabilization=1.0):
    """``(L, M)``: the cotan Laplacian and ``mass`` on a triangle mesh; the polygon ones on a polygon mesh."""
    if mesh.is_triangle_mesh():
        return ops.cotan_laplacian(mesh), ops.mass_matrix(mesh, kind=mass)
    ops.polygon.check_polygon_mass(mass, caller)
    return _laplacian(mesh, stabilization), ops.polygon_mass_matrix(mesh)


def _fixed_vertices(mesh, fixed):
    if fixed is None:
        return np.flatnonzero(mesh.boundary_vertex_mask())
    return vertex_index_array(fixed, mesh.n_vertices, "fixed")


def solve_laplace(mesh, fixed=None, values=None, *, backend="auto", intrinsic_delaunay=False, stabilization=1.0):
    """Harmonic interpolation: solve ``L u = 0`` with ``u[fixed] = values`` (practical Q7).

    The fixed rows and columns of ``L`` are eliminated and the free block
    ``L_ff u_f = -L_fc values`` is solved, so ``u`` is the discrete harmonic
    function with these Dirichlet values.  A linear function on a flat mesh
    is reproduced exactly (L annihilates linear functions at interior
    vertices); with positive cotan weights (e.g. a Delaunay triangulation)
    ``u`` obeys the maximum principle:
    ``min(values) <= u <= max(values)``.

    Parameters
    ----------
    mesh : SurfaceMesh
        Triangle or polygon mesh.
    fixed : array_like, optional
        Boolean mask (V,) or vertex ids (no duplicates) of the Dirichlet
        vertices.  Default: the boundary vertices ``mesh.boundary_vertex_mask()``.
    values : array_like or callable
        Dirichlet values in the order of ``fixed`` (for the default, in
        increasing vertex order): a scalar, an array (V_fixed,) or
        (V_fixed, k) for k problems at once, or a callable taking the
        (V_fixed, 3) positions of the fixed vertices and returning such an
        array, e.g. ``lambda p: p[:, 0] ** 2``.  Required.
    backend : str
        Linear solver backend, see :func:`halfedge.solvers.linear.factorize`.
    stabilization : float
        ``lambda > 0`` of :func:`halfedge.operators.polygon_laplacian`, on polygon meshes only.
    intrinsic_delaunay : bool
        Use the cotan Laplacian of the intrinsic Delaunay triangulation
        (:func:`halfedge.intrinsic.intrinsic_delaunay`), whose interior
        weights are all >= 0, so that ``u`` obeys the maximum principle
        whenever the boundary is fixed. (Not the tufted cover: it couples
        vertices across the boundary, a reflection that suits Neumann
        problems and is much less accurate for Dirichlet data.) Default
        False: the mesh's own cotan Laplacian (the practical's), which is
        also the more accurate one for smooth Dirichlet data on meshes of
        obtuse triangles, and equal on Delaunay meshes (measurements:
        docs/heat-method.md).

    Returns
    -------
    u : ndarray, shape (V,) or (V, k)
        ``u[fixed] == values`` exactly; ``(L u)[i] = 0`` (up to the solver's
        rounding) at every free vertex ``i``.

    Raises
    ------
    ValueError
        ``values`` missing or of the wrong shape; a connected component
        (or an isolated vertex) has no fixed vertex, so ``u`` would only be
        defined up to a constant there (the message names it).
    NotATriangleMeshError
        ``intrinsic_delaunay=True`` on a polygon mesh.
    IndexOutOfRangeError
        A fixed vertex id is out of range.

    Examples
    --------
    >>> import halfedge as he
    >>> from halfedge.solvers import solve_laplace
    >>> mesh = he.shapes.disk(6)
    >>> u = solve_laplace(mesh, values=lambda p: p[:, 0])   # linear boundary data
    >>> bool(abs(u - mesh.positions[:, 0]).max() < 1e-12)
    True
    """
    if intrinsic_delaunay:
        mesh.require_triangles("solve_laplace(intrinsic_delaunay=True)")
    if values is None:
        raise ValueError("solve_laplace needs Dirichlet values (array, scalar or callable of positions)")
    fixed = _fixed_vertices(mesh, fixed)
    if fixed.size == 0:
        raise ValueError("solve_laplace: no vertex is fixed (a closed mesh has no boundary: pass fixed=...)")
    vals = _vertex_values(values, mesh.positions, fixed)
    labels = mesh.connected_components()
    has_fixed = np.zeros(int(labels.max()) + 1, bool)
    has_fixed[labels[fixed]] = True
    if not has_fixed.all():
        c = int(np.flatnonzero(~has_fixed)[0])
        raise ValueError(
            f"solve_laplace: {describe_component(labels, c, mesh)} has no fixed vertex, so the "
            "harmonic function is only defined up to a constant there; fix at least one vertex "
            "per connected component")
    if intrinsic_delaunay:
        from halfedge.intrinsic import intrinsic_delaunay as build_intrinsic
        L = build_intrinsic(mesh).laplacian()
    else:
        L = _laplacian(mesh, stabilization)
    return linear.DirichletSolver(L, fixed, backend=backend, check_symmetric=False).solve(None, vals)


def solve_poisson(mesh, f, fixed=None, values=None, *, mass="barycentric", backend="auto", stabilization=1.0):
    """Solve the Poisson problem ``L u = M f`` (i.e. ``-Delta_cotan u = f``) with Dirichlet data.

    Sign: ``L`` is positive semi-definite, so this is ``-Delta u = f`` for the
    (negative semi-definite) Laplace-Beltrami operator ``Delta = -M^{-1} L``;
    for ``f > 0`` with zero boundary values ``u`` is positive inside.

    Components without Dirichlet data (closed components, or any component
    on which no vertex is fixed) have natural (Neumann) boundary conditions
    and the problem is solvable only if ``1^T M f = 0`` there (the
    compatibility condition: total source = 0).  This function *enforces*
    it: on each such component the M-weighted mean of ``f``,
    ``(1^T M f) / (1^T M 1)``, is subtracted first, and of the solutions
    (defined up to a constant) the one with zero M-weighted mean,
    ``1^T M u = 0``, is returned.  Call ``f - mean`` yourself beforehand if you
    want to check that your data was compatible.

    Parameters
    ----------
    mesh : SurfaceMesh
        Triangle or polygon mesh.
    f : array_like or callable
        Vertex function (V,) or (V, k), or a callable of the (V, 3) positions.
    fixed : array_like, optional
        Boolean mask (V,) or vertex ids of the Dirichlet vertices.  Default:
        the boundary vertices; pass ``fixed=[]`` for natural boundary
        conditions everywhere (then every component gets the zero-mean rule).
    values : array_like or callable, optional
        Dirichlet values at ``fixed`` as in :func:`solve_laplace`; default 0.
    mass : {"barycentric", "voronoi"}
        Mass matrix of :func:`halfedge.operators.mass_matrix`.
    backend : str
        Linear solver backend, see :func:`halfedge.solvers.linear.factorize`.
    stabilization : float
        ``lambda > 0`` of :func:`halfedge.operators.polygon_laplacian`, on polygon meshes only.

    Returns
    -------
    u : ndarray, shape (V,) or (V, k)
        ``u[fixed] == values``; ``L u = M f`` (after the mean removal above)
        on every free vertex; ``1^T M u = 0`` on components without fixed
        vertices.

    Raises
    ------
    ValueError
        Shape errors; an isolated vertex (no face, zero mass) that is not
        fixed.
    MeshError
        ``mass="voronoi"`` on a polygon mesh.
    """
    check_mass_kind(mass)
    n = mesh.n_vertices
    fv = np.asarray(f(np.array(mesh.positions)) if callable(f) else f, dtype=float)
    if fv.ndim not in (1, 2) or fv.shape[0] != n:
        raise ValueError(f"f must have shape ({n},) or ({n}, k), got {fv.shape}")
    if not np.isfinite(fv).all():
        raise ValueError("f has non-finite entries")
    fixed = _fixed_vertices(mesh, fixed)
    vals = _vertex_values(0.0 if values is None else values, mesh.positions, fixed)
    labels = mesh.connected_components()
    ncomp = int(labels.max()) + 1 if n else 0
    has_fixed = np.zeros(ncomp, bool)
    has_fixed[labels[fixed]] = True
    L, M = _operators(mesh, "solve_poisson", mass, stabilization)
    m = np.asarray(M.diagonal(), dtype=float)
    free_comp = np.flatnonzero(~has_fixed)
    comp_mass = np.bincount(labels, m, minlength=ncomp)
    empty = free_comp[comp_mass[free_comp] <= 0]
    if empty.size:
        raise ValueError(f"solve_poisson: {describe_component(labels, int(empty[0]), mesh)} has no "
                         "fixed vertex and zero area; fix it or remove it")
    f2 = fv[:, None] if fv.ndim == 1 else fv
    vals2 = vals[:, None] if vals.ndim == 1 else vals
    k = max(f2.shape[1], vals2.shape[1])
    b = np.broadcast_to(m[:, None] * f2, (n, k)).copy()
    vals2 = np.broadcast_to(vals2, (fixed.size, k))
    free_vertex = ~has_fixed[labels]
    all_fixed = fixed
    if free_comp.size:
        # compatibility: remove the M-weighted mean of f on each component without Dirichlet data
        safe_mass = np.where(comp_mass > 0, comp_mass, 1.0)[:, None]
        mean_f = _component_sums(labels, b, ncomp) / safe_mass
        b[free_vertex] -= m[free_vertex, None] * mean_f[labels[free_vertex]]
        # the solution is defined up to a constant there: pin one vertex, fix the mean afterwards
        pins = component_first_vertices(labels)[free_comp]
        all_fixed = np.concatenate([fixed, pins])
        vals2 = np.concatenate([vals2, np.zeros((pins.size, k))])
    u = linear.DirichletSolver(L, all_fixed, backend=backend, check_symmetric=False).solve(b, vals2)
    if free_comp.size:
        mean_u = _component_sums(labels, m[:, None] * u, ncomp) / safe_mass
        u[free_vertex] -= mean_u[labels[free_vertex]]
    if fv.ndim == 1 and (vals.ndim == 1):
        return u[:, 0]
    return u


def heat_diffusion(mesh, u0, t, steps=1, *, mass="barycentric", backend="auto", stabilization=1.0):
    """Diffuse heat by backward Euler steps ``(M + t L) U_{n+1} = M U_n`` (practical Q8).

    One step is the practical's ``(M + t L) U = M U0``: the implicit
    discretisation of ``du/dt = Delta u`` with ``Delta = -M^{-1} L`` and time
    step ``t``, unconditionally stable.  ``M + t L`` is factored once and
    reused for every step.  Natural (Neumann, insulated) boundary conditions.
    Total heat is conserved exactly, ``1^T M U_{n+1} = 1^T M U_n`` (because
    ``1^T L = 0``), and when all cotan weights are positive ``M + t L`` is an
    M-matrix, so nonnegative ``u0`` stays nonnegative (and becomes positive
    on the whole component of a positive entry).

    Parameters
    ----------
    mesh : SurfaceMesh
        Triangle or polygon mesh.
    u0 : array_like, shape (V,) or (V, k)
        Initial temperature per vertex (k fields at once for 2-D input).
        A Dirac source of unit heat at vertex s is ``u0 = e_s / M_ss``.
    t : float
        Time step, > 0 (the heat method uses ``t = h^2``, h the mean edge
        length).
    steps : int
        Number of steps (>= 1), total time ``steps * t``.
    mass : {"barycentric", "voronoi"}
        Mass matrix (see :func:`halfedge.operators.mass_matrix`).
    backend : str
        Linear solver backend, see :func:`halfedge.solvers.linear.factorize`.
    stabilization : float
        ``lambda > 0`` of :func:`halfedge.operators.polygon_laplacian`, on polygon meshes only.

    Returns
    -------
    U : ndarray, same shape as ``u0``
        Temperature after ``steps`` steps.  Isolated vertices (in no face)
        exchange no heat and keep their ``u0``.
    """
    check_mass_kind(mass)
    n = mesh.n_vertices
    U = np.array(u0, dtype=float)
    if U.ndim not in (1, 2) or U.shape[0] != n:
        raise ValueError(f"u0 must have shape ({n},) or ({n}, k), got {U.shape}")
    if not np.isfinite(U).all():
        raise ValueError("u0 has non-finite entries")
    t = float(t)
    if not (np.isfinite(t) and t > 0):
        raise ValueError(f"t must be a positive finite time step, got {t}")
    if int(steps) != steps or steps < 1:
        raise ValueError(f"steps must be an integer >= 1, got {steps!r}")
    L, M = _operators(mesh, "heat_diffusion", mass, stabilization)
    m = np.asarray(M.diagonal(), dtype=float)
    A = (M + t * L).tocsr()
    used = mesh.vertex_halfedge >= 0
    if used.all():
        fac = linear.factorize(A, backend, check_symmetric=False)
        for _ in range(int(steps)):
            U = fac.solve(m.reshape((n,) + (1,) * (U.ndim - 1)) * U)
        return U
    keep = np.flatnonzero(used)
    fac = linear.factorize(A[keep][:, keep], backend, check_symmetric=False)
    mk = m[keep].reshape((keep.size,) + (1,) * (U.ndim - 1))
    for _ in range(int(steps)):
        U[keep] = fac.solve(mk * U[keep])
    return U
