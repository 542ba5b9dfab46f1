"""Mesh smoothing: explicit Laplacian, Taubin, implicit (Desbrun et al.) and conformalized mean curvature flow.

=======================================  ===============================================================
function                                 one iteration (X: the (V, 3) positions)
=======================================  ===============================================================
:func:`laplacian_smooth`                 ``X <- X - step D^-1 L X``: each vertex moves ``step`` of the way
                                         to the (weighted) average of its neighbours
:func:`taubin_smooth`                    the same step with ``lam > 0``, then with ``mu < -lam``
                                         (Taubin 1995: smooths without shrinking)
:func:`implicit_smooth`                  ``(M + t L) X' = M X`` (Desbrun, Meyer, Schroeder and Barr
                                         1999), one factorization for every iteration
:func:`conformal_mean_curvature_flow`    ``(M_k + t L_0) X_{k+1} = M_k X_k`` (Kazhdan, Solomon and
                                         Ben-Chen 2012): the stiffness of the original mesh, the mass
                                         of the current one
=======================================  ===============================================================

``L`` is the cotan Laplacian (:func:`halfedge.operators.cotan_laplacian`,
positive semi-definite, ``L_ij = -w_ij``) or, with ``weights="uniform"``,
the graph Laplacian (``w_ij = 1``: the "umbrella"); ``D`` its diagonal, so
``D^-1 L X`` is the vertex minus the weighted average of its neighbours;
``M`` the lumped mass matrix.

Every function **returns a new mesh** (``mesh.with_positions(X)``: the same
connectivity, new positions) and never changes its argument. Boundary
vertices are kept where they are (``boundary="fixed"``, the default) or
smoothed like the others (``boundary="free"``: their average is over all
their neighbours, as PyGEL3D's ``laplacian_smooth``). Isolated vertices
never move. ``return_change=True`` also returns a :class:`ShapeChange`: the
surface area and enclosed volume before and after (:func:`shape_change`);
smoothing shrinks, Taubin's and the flows' normalization less so.

Long runs show a progress bar on a terminal (tqdm, when installed;
``progress=False`` turns it off).

>>> import numpy as np
>>> from halfedge import shapes
>>> from halfedge.solvers import laplacian_smooth
>>> mesh = shapes.icosphere(3)
>>> noisy = mesh.with_positions(mesh.positions * (1 + 0.05 * np.random.default_rng(0).normal(size=(642, 1))))
>>> smooth, change = laplacian_smooth(noisy, iterations=5, return_change=True)
>>> smooth is not noisy and bool(change.area_after < change.area_before)
True
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

import halfedge.operators as ops
from halfedge.errors import MeshError
from halfedge.operators.intrinsic import laplacian_from_edge_weights

from . import linear
from ._common import check_mass_kind

__all__ = [
    "laplacian_smooth",
    "taubin_smooth",
    "implicit_smooth",
    "conformal_mean_curvature_flow",
    "shape_change",
    "ShapeChange",
    "surface_area",
    "enclosed_volume",
    "SMOOTHING_WEIGHTS",
    "BOUNDARY_MODES",
]

#: ``weights=``: the graph Laplacian (every edge weight 1) or the cotan Laplacian.
SMOOTHING_WEIGHTS = ("uniform", "cotan")

#: ``boundary=``: boundary vertices kept in place, or smoothed like the others.
BOUNDARY_MODES = ("fixed", "free")


# ======================================================== area and volume
def surface_area(mesh) -> float:
    """Total area of a triangle mesh, ``sum_t a_t``.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.

    Returns
    -------
    float
        The sum of the face areas (the sum of any mass matrix).

    Examples
    --------
    >>> from halfedge import shapes
    >>> surface_area(shapes.grid(2, 2))
    1.0
    """
    return float(ops.face_areas(mesh).sum())


def enclosed_volume(mesh) -> float:
    """Signed volume enclosed by a closed triangle mesh; NaN if the mesh has a boundary.

    ``sum_t x_i . (x_j x x_k) / 6`` over the faces ``t = (i, j, k)`` (the
    divergence theorem): positive when the faces are counter-clockwise
    around the outward normal, independent of the origin for a closed mesh.
    A mesh with boundary encloses no volume: NaN.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.

    Returns
    -------
    float
        The signed volume, NaN for a mesh with boundary.

    Raises
    ------
    NotATriangleMeshError

    Examples
    --------
    >>> from halfedge import shapes
    >>> round(enclosed_volume(shapes.cube(2.0).triangulated()), 12)
    8.0
    """
    mesh.require_triangles("enclosed_volume")
    if not mesh.is_closed():
        return float("nan")
    p = mesh.positions[mesh.fv_indices()]
    return float(np.einsum("ij,ij->", p[:, 0], np.cross(p[:, 1], p[:, 2])) / 6.0)


@dataclass(frozen=True)
class ShapeChange:
    """Surface area and enclosed volume before and after a smoothing (volumes NaN for meshes with boundary)."""

    area_before: float
    area_after: float
    volume_before: float
    volume_after: float

    @property
    def area_ratio(self) -> float:
        """``area_after / area_before``."""
        return self.area_after / self.area_before if self.area_before else float("nan")

    @property
    def volume_ratio(self) -> float:
        """``volume_after / volume_before`` (NaN for meshes with boundary)."""
        return self.volume_after / self.volume_before if self.volume_before else float("nan")

    def __str__(self) -> str:
        text = f"area {self.area_before:.6g} -> {self.area_after:.6g} ({100 * (self.area_ratio - 1):+.2f}%)"
        if np.isfinite(self.volume_before):
            text += (f", volume {self.volume_before:.6g} -> {self.volume_after:.6g} "
                     f"({100 * (self.volume_ratio - 1):+.2f}%)")
        else:
            text += ", volume: not enclosed (the mesh has a boundary)"
        return text


def shape_change(before, after) -> ShapeChange:
    """Area and volume of two meshes, typically a mesh and its smoothed copy.

    Parameters
    ----------
    before, after : SurfaceMesh
        Two triangle meshes (the same connectivity is not required).

    Returns
    -------
    ShapeChange
        :func:`surface_area` and :func:`enclosed_volume` of both, with their
        ratios (``area_ratio``, ``volume_ratio``).

    Examples
    --------
    >>> from halfedge import shapes
    >>> sphere = shapes.icosphere(2)
    >>> change = shape_change(sphere, sphere.with_positions(sphere.positions * 2.0))
    >>> round(change.area_ratio, 12), round(change.volume_ratio, 12)
    (4.0, 8.0)
    """
    return ShapeChange(surface_area(before), surface_area(after), enclosed_volume(before), enclosed_volume(after))


# ======================================================== shared checks
def _progress(iterable, total: int, desc: str, progress):
    """``iterable`` with a tqdm bar on a terminal (shown after half a second), or as it is."""
    if progress is False or total < 2:
        return iterable
    try:
        from tqdm import tqdm
    except ImportError:                      # tqdm comes with the viz extra
        return iterable
    disable = None if progress is None else not progress
    return tqdm(iterable, total=total, desc=desc, leave=False, delay=0.5, disable=disable, file=sys.stderr)


def _check_common(mesh, caller: str, weights: str, boundary: str, iterations) -> int:
    mesh.require_triangles(caller)
    if weights not in SMOOTHING_WEIGHTS:
        raise ValueError(f"{caller}: weights must be one of {SMOOTHING_WEIGHTS}, got {weights!r}")
    if boundary not in BOUNDARY_MODES:
        raise ValueError(f"{caller}: boundary must be one of {BOUNDARY_MODES}, got {boundary!r}")
    if isinstance(iterations, bool) or int(iterations) != iterations or iterations < 0:
        raise ValueError(f"{caller}: iterations must be an integer >= 0, got {iterations!r}")
    return int(iterations)


def _check_number(value, caller: str, name: str, low: float, high: float, *, open_low=True) -> float:
    """``value`` as a float in ``(low, high]`` (``[low, high]`` if not ``open_low``), else ValueError."""
    try:
        x = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{caller}: {name} must be a number, got {value!r}") from None
    ok = np.isfinite(x) and (x > low if open_low else x >= low) and x <= high
    if not ok:
        bracket = "(" if open_low else "["
        raise ValueError(f"{caller}: {name} must be in {bracket}{low:g}, {high:g}], got {value!r}")
    return x


def _moving(mesh, boundary: str) -> np.ndarray:
    """(V,) bool: the vertices a smoothing moves (not isolated; not on the boundary if it is fixed)."""
    moving = mesh.vertex_halfedge >= 0
    if boundary == "fixed":
        moving = moving & ~mesh.boundary_vertex_mask()
    return moving


def _graph_laplacian(mesh):
    """The uniform ("umbrella") Laplacian: ``L_ij = -1`` on edges, ``L_ii`` = the degree."""
    return laplacian_from_edge_weights(mesh.halfedge_tail, np.ones(mesh.n_edges), mesh.n_vertices)


def _result(mesh, X, return_change: bool, caller: str):
    if not np.isfinite(X).all():
        raise MeshError(f"{caller}: the smoothed positions are not finite (the step or the time is too "
                        "large for this mesh, or its triangles degenerated)")
    smoothed = mesh.with_positions(X)
    return (smoothed, shape_change(mesh, smoothed)) if return_change else smoothed


# ======================================================== explicit smoothing
def _averaging_matrix(mesh, halfedge_weights, moving) -> sp.csr_matrix:
    """``D^-1 W`` on the ``moving`` rows (zero rows elsewhere): ``(A X)_i`` is the weighted average of the
    neighbours of ``i``, with ``W[tail(h), tip(h)] = halfedge_weights[h]`` and ``D = diag(W 1)``.

    Built by one counting sort of the halfedges by tail (scipy's COO -> CSR); the column indices
    within a row are left unsorted, which products do not need.
    """
    n = mesh.n_vertices
    W = sp.csr_matrix((halfedge_weights, (mesh.halfedge_tail, mesh.halfedge_tip)), shape=(n, n))
    with np.errstate(divide="ignore", invalid="ignore"):
        scale = np.where(moving, 1.0 / np.bincount(mesh.halfedge_tail, weights=halfedge_weights, minlength=n), 0.0)
    W.data *= np.repeat(scale, np.diff(W.indptr))
    return W


def _umbrella_steps(mesh, X, steps, weights: str, moving, caller: str, progress):
    """Apply ``X <- X - s D^-1 L X = X + s (A X - X)`` on the ``moving`` rows for each step size ``s`` of
    ``steps``, ``A = D^-1 W`` the neighbours' (weighted) average: one sparse product per step."""
    mask = moving.astype(np.float64)[:, None]
    if weights == "uniform":
        A = _averaging_matrix(mesh, np.ones(mesh.n_halfedges), moving)
    current = mesh
    for s in _progress(steps, len(steps), caller, progress):
        if weights == "cotan":                               # the weights of the current geometry
            w = ops.edge_cotan_weights(current)
            A = _averaging_matrix(mesh, np.repeat(w, 2), moving)   # halfedges 2e, 2e + 1 of edge e
        step = A @ X
        step -= X
        step *= s * mask
        X = X + step
        if weights == "cotan":
            current = mesh.with_positions(X)
    return X


def laplacian_smooth(mesh, iterations: int = 1, step: float = 0.5, weights: str = "uniform",
                     boundary: str = "fixed", *, return_change: bool = False, progress=None):
    """Explicit Laplacian smoothing: every vertex moves ``step`` of the way to the average of its neighbours.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh. Not changed.
    iterations : int
        Number of steps (>= 0; 0 returns an unchanged copy).
    step : float
        In ``(0, 1]``: the fraction of the way to the neighbours' average
        (1 jumps onto it; larger steps overshoot and are refused).
    weights : {"uniform", "cotan"}
        ``"uniform"`` (default): the plain average of the neighbours (the
        umbrella operator; moves vertices along the surface too, towards a
        regular mesh). ``"cotan"``: the cotangent-weighted average, which
        moves vertices along the mean curvature normal only; the weights are
        recomputed from the current geometry at every step.
    boundary : {"fixed", "free"}
        Keep the boundary vertices (default) or smooth them too (their
        average is over all their neighbours; the boundary shrinks).
    return_change : bool
        Also return the :class:`ShapeChange` (area, volume before and after).
    progress : bool or None
        A tqdm progress bar: None (default) on a terminal for long runs, or
        always / never.

    Returns
    -------
    SurfaceMesh, or (SurfaceMesh, ShapeChange)
        A new mesh with the connectivity of ``mesh`` and positions
        ``X <- X - step D^-1 L X`` iterated, ``D`` the diagonal of ``L``
        (``weights="uniform"``: ``X_i <- X_i + step (mean_j X_j - X_i)``).
        Equals PyGEL3D's ``laplacian_smooth(m, step, iterations)`` with
        ``boundary="free"``.

    Raises
    ------
    ValueError
        ``step`` not in ``(0, 1]`` (a negative step roughens), unknown
        ``weights`` / ``boundary``, negative ``iterations``.
    NotATriangleMeshError, DegenerateGeometryError
        Polygon faces; a degenerate triangle with ``weights="cotan"``.

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.solvers import laplacian_smooth
    >>> disk = shapes.disk(4)
    >>> smooth = laplacian_smooth(disk, iterations=3)
    >>> bool((smooth.positions[disk.boundary_vertex_mask()] == disk.positions[disk.boundary_vertex_mask()]).all())
    True
    """
    caller = "laplacian_smooth"
    iterations = _check_common(mesh, caller, weights, boundary, iterations)
    step = _check_number(step, caller, "step", 0.0, 1.0)
    X = np.array(mesh.positions)
    X = _umbrella_steps(mesh, X, [step] * iterations, weights, _moving(mesh, boundary), caller, progress)
    return _result(mesh, X, return_change, caller)


def taubin_smooth(mesh, iterations: int = 10, lam: float = 0.5, mu: float = -0.53, weights: str = "uniform",
                  boundary: str = "fixed", *, return_change: bool = False, progress=None):
    """Taubin's (1995) lambda|mu smoothing: a shrinking step then an inflating one, so the shape keeps its size.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh. Not changed.
    iterations : int
        Number of (lam, mu) pairs of steps (>= 0).
    lam : float
        The smoothing step, in ``(0, 1]``.
    mu : float
        The inflating step, negative with ``lam < -mu <= 1``; the pass-band
        frequency is ``k_PB = 1 / lam + 1 / mu`` (> 0). The defaults
        ``0.5, -0.53`` give ``k_PB = 0.113`` (PyGEL3D's ``taubin_smooth`` uses
        ``0.5, -0.52``).
    weights : {"uniform", "cotan"}
        As for :func:`laplacian_smooth`.
    boundary : {"fixed", "free"}
        As for :func:`laplacian_smooth`.
    return_change, progress :
        As for :func:`laplacian_smooth`.

    Returns
    -------
    SurfaceMesh, or (SurfaceMesh, ShapeChange)
        ``X <- X - lam D^-1 L X`` then ``X <- X - mu D^-1 L X``, iterated.

    Raises
    ------
    ValueError
        ``lam`` not in ``(0, 1]``, ``mu >= 0``, ``-mu <= lam`` or ``-mu > 1``.

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.solvers import laplacian_smooth, taubin_smooth
    >>> sphere = shapes.icosphere(3)
    >>> _, shrunk = laplacian_smooth(sphere, 10, return_change=True)
    >>> _, kept = taubin_smooth(sphere, 10, return_change=True)
    >>> bool(abs(kept.volume_ratio - 1) < abs(shrunk.volume_ratio - 1) / 10)
    True
    """
    caller = "taubin_smooth"
    iterations = _check_common(mesh, caller, weights, boundary, iterations)
    lam = _check_number(lam, caller, "lam", 0.0, 1.0)
    try:
        mu_value = float(mu)
    except (TypeError, ValueError):
        raise ValueError(f"{caller}: mu must be a number, got {mu!r}") from None
    if not (np.isfinite(mu_value) and mu_value < 0):
        raise ValueError(f"{caller}: mu must be negative (the inflating step), got {mu!r}")
    if not (-mu_value > lam and -mu_value <= 1.0):
        raise ValueError(f"{caller}: mu must satisfy lam < -mu <= 1 (a positive pass-band 1/lam + 1/mu), "
                         f"got lam = {lam:g}, mu = {mu_value:g}")
    X = np.array(mesh.positions)
    X = _umbrella_steps(mesh, X, [lam, mu_value] * iterations, weights, _moving(mesh, boundary), caller,
                        progress)
    return _result(mesh, X, return_change, caller)


# ======================================================== implicit smoothing
def _check_time(t, caller: str) -> float:
    try:
        x = float(t)
    except (TypeError, ValueError):
        raise ValueError(f"{caller}: t must be a positive number, got {t!r}") from None
    if not (np.isfinite(x) and x > 0):
        raise ValueError(f"{caller}: t must be a positive finite time, got {t!r}")
    return x


def _solver(A, fixed, backend):
    """A solve of ``A X = B`` with the rows ``fixed`` kept at their values."""
    if fixed.size:
        dirichlet = linear.DirichletSolver(A, fixed, backend=backend, check_symmetric=False)
        return lambda B, X: dirichlet.solve(B, X[fixed])
    factorization = linear.factorize(A, backend, check_symmetric=False)
    return lambda B, X: factorization.solve(B)


def implicit_smooth(mesh, t: float, iterations: int = 1, weights: str = "cotan", mass: str = "barycentric",
                    boundary: str = "fixed", *, backend: str = "auto", return_change: bool = False,
                    progress=None):
    """Implicit fairing (Desbrun, Meyer, Schroeder and Barr 1999): backward Euler steps of ``dX/dt = Delta X``.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh. Not changed.
    t : float
        Time step, > 0. With the cotan weights it is an area (length^2): a
        feature of size ``s`` is damped by about ``1 / (1 + t / s^2)`` per
        step, so ``t = h^2`` (``h`` the mean edge length) removes noise and
        ``t = (0.1 size)^2`` rounds the shape. With ``weights="uniform"`` it
        is dimensionless (a number of edge hops squared).
    iterations : int
        Number of steps (>= 0). Every step solves with the same
        factorization: ``M`` and ``L`` are those of ``mesh`` (the linearized
        flow of the paper). For a flow whose mass follows the shape, see
        :func:`conformal_mean_curvature_flow`.
    weights : {"cotan", "uniform"}
        ``(M + t L) X' = M X`` with the cotan Laplacian and the lumped mass
        (default), or ``(I + t L_u) X' = X`` with the graph Laplacian.
    mass : {"barycentric", "voronoi"}
        The mass matrix for ``weights="cotan"``.
    boundary : {"fixed", "free"}
        Dirichlet rows for the boundary vertices (default) or none
        (natural boundary conditions).
    backend : str
        Linear solver backend (:func:`halfedge.solvers.factorize`).
    return_change, progress :
        As for :func:`laplacian_smooth`.

    Returns
    -------
    SurfaceMesh, or (SurfaceMesh, ShapeChange)
        A new mesh with ``X_{k+1} = (M + t L)^-1 M X_k`` after ``iterations``
        steps. Unconditionally stable; shrinks (a sphere of radius R becomes
        about ``R / (1 + 2 t / R^2)`` per step).

    Raises
    ------
    ValueError
        ``t <= 0``, unknown options.

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.solvers import implicit_smooth
    >>> sphere = shapes.icosphere(4)
    >>> round(float(abs(implicit_smooth(sphere, 0.01).positions).max(axis=0).max()), 3)   # 1 / 1.02
    0.98
    """
    caller = "implicit_smooth"
    iterations = _check_common(mesh, caller, weights, boundary, iterations)
    t = _check_time(t, caller)
    check_mass_kind(mass)
    if weights == "cotan":
        M = ops.mass_matrix(mesh, mass)
        A = (M + t * ops.cotan_laplacian(mesh)).tocsr()
    else:
        M = sp.diags((mesh.vertex_halfedge >= 0).astype(float), format="csr")   # I, but 0 at isolated vertices
        A = (M + t * _graph_laplacian(mesh)).tocsr()
    fixed = np.flatnonzero(~_moving(mesh, boundary))
    solve = _solver(A, fixed, backend)
    X = np.array(mesh.positions)
    for _ in _progress(range(iterations), iterations, caller, progress):
        X = solve(M @ X, X)
    return _result(mesh, X, return_change, caller)


def conformal_mean_curvature_flow(mesh, t: float, iterations: int = 1, mass: str = "barycentric",
                                  boundary: str = "fixed", normalize=None, *, backend: str = "auto",
                                  return_change: bool = False, progress=None):
    """Conformalized mean curvature flow (Kazhdan, Solomon and Ben-Chen 2012).

    Each step solves ``(M_k + t L_0) X_{k+1} = M_k X_k``: ``L_0`` is the
    cotan Laplacian of the original ``mesh`` (its conformal structure: the
    flow does not pinch off necks as mean curvature flow does) and ``M_k``
    the mass matrix of the current positions, so every step factors anew.
    A genus-0 surface flows to a round sphere.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh. Not changed.
    t : float
        Time step (an area, as for :func:`implicit_smooth`), > 0. After
        normalization the surface keeps its area ``A``: ``t = 1e-3 A`` to
        ``1e-2 A`` gives a sphere in some tens of steps.
    iterations : int
        Number of steps (>= 0).
    mass : {"barycentric", "voronoi"}
        The mass matrix ``M_k``.
    boundary : {"fixed", "free"}
        Boundary vertices kept (default) or free.
    normalize : bool or None
        After every step, translate and scale the surface about its
        area-weighted centroid so that its centroid and area are those of
        ``mesh`` (the paper normalizes to unit area). Default (None): on,
        unless some boundary vertex is fixed (moving it would contradict
        ``boundary="fixed"``; True is then an error).
    backend : str
        Linear solver backend.
    return_change, progress :
        As for :func:`laplacian_smooth`.

    Returns
    -------
    SurfaceMesh, or (SurfaceMesh, ShapeChange)

    Raises
    ------
    ValueError
        ``t <= 0``; ``normalize=True`` with fixed boundary vertices.
    MeshError
        The flow degenerated (non-finite positions; a smaller ``t`` helps).

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> from halfedge.solvers import conformal_mean_curvature_flow
    >>> box = shapes.subdivide(shapes.cube().triangulated(), 3)
    >>> ball = conformal_mean_curvature_flow(box, 0.05, iterations=20)
    >>> r = np.linalg.norm(ball.positions - ball.positions.mean(axis=0), axis=1)
    >>> bool(r.std() / r.mean() < 0.01)                      # round
    True
    """
    caller = "conformal_mean_curvature_flow"
    iterations = _check_common(mesh, caller, "cotan", boundary, iterations)
    t = _check_time(t, caller)
    check_mass_kind(mass)
    moving = _moving(mesh, boundary)
    fixed = np.flatnonzero(~moving)
    pinned = bool((mesh.vertex_halfedge[fixed] >= 0).any())      # a fixed boundary vertex (not isolated)
    if normalize is None:
        normalize = not pinned
    elif normalize and pinned:
        raise ValueError(f"{caller}: normalize=True moves every vertex, but boundary='fixed' keeps the "
                         "boundary vertices: pass boundary='free' or normalize=False")
    L0 = ops.cotan_laplacian(mesh)
    used = mesh.vertex_halfedge >= 0                             # isolated vertices never move
    X = np.array(mesh.positions)
    current = mesh
    target_area = surface_area(mesh)
    target_centroid = _centroid(mesh)
    for _ in _progress(range(iterations), iterations, caller, progress):
        M = ops.mass_matrix(current, mass)
        X = _solver((M + t * L0).tocsr(), fixed, backend)(M @ X, X)
        if not np.isfinite(X).all():
            break
        current = mesh.with_positions(X)
        if normalize:
            area = surface_area(current)
            if not area > 0:
                break
            centroid = _centroid(current)
            X[used] = target_centroid + (X[used] - centroid) * np.sqrt(target_area / area)
            current = mesh.with_positions(X)
    return _result(mesh, X, return_change, caller)


def _centroid(mesh) -> np.ndarray:
    """Area-weighted centroid of the surface (of its triangles)."""
    a = ops.face_areas(mesh)
    centres = mesh.positions[mesh.fv_indices()].mean(axis=1)
    return (a[:, None] * centres).sum(axis=0) / a.sum()
