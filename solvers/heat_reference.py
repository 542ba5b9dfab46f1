"""The practical's Heat Method (Q8-Q10) as it reads on paper: the readable reference.

:func:`geodesics_in_heat` follows Crane, Weischedel and Wardetzky (2013),
"Geodesics in heat", step by step, on the practical's operators of
:mod:`halfedge.operators` and the solver of :func:`halfedge.solvers.factorize`.
:class:`halfedge.solvers.HeatGeodesics` (``intrinsic_delaunay=False``)
computes the same distances with prefactored matrices, batches and a
fallback where the heat underflows; the tests hold the two equal.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

import halfedge.operators as ops
from halfedge.errors import IndexOutOfRangeError

from .linear import factorize

__all__ = ["geodesics_in_heat"]


def geodesics_in_heat(mesh, sources, t_coef=1.0):
    """Geodesic distance from ``sources`` by the heat method, written as the paper's steps.

    With ``L`` the cotan Laplacian (positive semi-definite), ``M`` the
    barycentric mass matrix and ``t = t_coef * h^2`` (``h`` the mean edge
    length):

    1. heat flow, one backward Euler step: ``(M + t L) u = delta``.  ``delta``
       is the integrated Dirac delta, 1 at each source vertex: the
       practical's ``M U0`` with ``U0 = 1 / M_ss`` at a source (a unit of
       heat there).  For one source, the practical's ``U0 = 1`` gives ``u``
       times ``M_ss``: the same ``X``, hence the same distance; with several
       sources ``delta`` heats them equally, where ``M U0`` would weight
       them by their areas.
    2. ``X = -grad u / |grad u|`` per face (0 where ``grad u = 0``).
    3. Poisson: ``grad phi`` closest to ``X`` in the least-squares sense,
       ``div(grad phi) = div(X)``.  The practical's divergence is not divided
       by areas and ``-div(grad f) = 2 L f`` (docs/conventions.md), so this
       is ``L phi = -div(X) / 2``, solved with one vertex per connected
       component fixed to 0 (``L`` is singular).
    4. Shift: on each component with a source, ``phi`` minus its mean over
       the sources there, so that a single source is at distance 0;
       components without a source get ``inf``.

    Parameters
    ----------
    mesh : SurfaceMesh
        Triangle mesh (several components and boundaries are fine; the heat
        step has natural, Neumann, boundary conditions).
    sources : int or sequence of int
        Source vertex id(s); a repeated id heats its vertex once per
        occurrence.
    t_coef : float
        ``t = t_coef * h^2``, positive.

    Returns
    -------
    d : ndarray, shape (V,)
        Distance to the nearest source; ``inf`` on components without one.

    Raises
    ------
    IndexOutOfRangeError
        A source vertex out of range.
    ValueError
        No source, a non-integer id, or a ``t_coef`` that is not positive.
    NotATriangleMeshError, DegenerateGeometryError
        Polygon faces, degenerate triangles.

    Notes
    -----
    No safeguards beyond the paper's: where the heat underflows to 0 far
    from the sources (a small ``t`` on a large mesh), ``X`` is 0 there, and
    a tiny ``|grad u|`` is normalised as it is.  :class:`HeatGeodesics`
    patches both, prefactors, batches many sources and offers the intrinsic
    Delaunay Laplacian, robust on obtuse triangles.

    Examples
    --------
    >>> import numpy as np, halfedge as he
    >>> from halfedge.solvers import geodesics_in_heat
    >>> sphere = he.shapes.icosphere(3)
    >>> d = geodesics_in_heat(sphere, 0)
    >>> float(d[0]), bool(abs(d.max() - np.pi) < 0.1)      # the antipode of the unit sphere: ~pi
    (0.0, True)
    """
    mesh.require_triangles("geodesics_in_heat")
    sources = _source_ids(sources, mesh.n_vertices)
    if not (np.isfinite(t_coef) and t_coef > 0):
        raise ValueError(f"t_coef must be positive and finite, got {t_coef}")
    n = mesh.n_vertices
    L = ops.cotan_laplacian(mesh)
    M = ops.mass_matrix(mesh)
    h = np.linalg.norm(ops.edge_vectors(mesh), axis=1).mean()    # every edge twice: the mean edge length
    t = t_coef * h ** 2

    # === Build RHS: a unit of heat at every source
    delta = np.zeros(n)
    np.add.at(delta, sources, 1.0)

    # === Solve heat flow: (M + t L) u = delta (an isolated vertex, in no face, keeps its own heat)
    isolated = sp.diags((mesh.vertex_halfedge < 0).astype(float))
    u = factorize(M + t * L + isolated).solve(delta)

    # === Normalize gradient: X = -grad u / |grad u|, per face
    grad_u = ops.gradient(mesh, u)
    norm = np.linalg.norm(grad_u, axis=1, keepdims=True)
    X = np.divide(-grad_u, norm, out=np.zeros_like(grad_u), where=norm > 0)

    # === Solve Poisson: L phi = -div(X) / 2, with phi = 0 at the first vertex of each component
    b = -0.5 * ops.divergence(mesh, X)
    labels = mesh.connected_components()
    free = np.ones(n, bool)
    free[np.unique(labels, return_index=True)[1]] = False
    phi = np.zeros(n)
    phi[free] = factorize(L[free][:, free]).solve(b[free])

    # === Shift: 0 on the sources (their mean, per component); inf where no source can reach
    d = np.full(n, np.inf)
    for c in np.unique(labels[sources]):
        component = labels == c
        d[component] = phi[component] - phi[sources[labels[sources] == c]].mean()
    return d


def _source_ids(sources, n):
    """(k,) int64 source vertex ids, checked."""
    ids = np.atleast_1d(np.asarray(sources))
    if ids.ndim != 1 or ids.size == 0 or not np.issubdtype(ids.dtype, np.integer):
        raise ValueError(f"sources must be a vertex id or a non-empty sequence of vertex ids, got {sources!r}")
    bad = (ids < 0) | (ids >= n)
    if bad.any():
        raise IndexOutOfRangeError(f"source vertex {int(ids[bad][0])} is out of range (mesh has {n} vertices)")
    _check_repeats(ids.tolist())
    return ids.astype(np.int64)


def _check_repeats(ids) -> None:
    """Raise ValueError naming a source vertex given twice (it would get twice the heat)."""
    seen = {}
    for position, v in enumerate(ids):
        if v in seen:
            raise ValueError(f"source vertex {v} is given twice (items {seen[v]} and {position}): it would get "
                             "twice the heat and pull the distance towards it; give each source once "
                             "(e.g. np.unique(sources))")
        seen[v] = position
