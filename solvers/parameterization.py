"""Flattening a mesh into the plane: Tutte embeddings, harmonic maps, least-squares conformal maps.

================================  ===================================================================
function                          what it solves
================================  ===================================================================
:func:`tutte_embedding`           a disk onto a circle or a square: every interior vertex a weighted
                                  average of its neighbours (Tutte 1963, Floater 1997 / 2003)
:func:`harmonic_map`              ``L u = 0`` (cotan weights) with prescribed ``u`` on the boundary,
                                  or on any fixed vertices
:func:`lscm`                      least-squares conformal map (Levy, Petitjean, Ray and Maillot 2002,
                                  in the form of Mullen, Tong, Alliez and Desbrun 2008): minimize
                                  ``E_D(u) - A(u)`` with two (or more) pinned vertices
:func:`parameterization_distortion`  per-face angle, conformal and area distortion, flipped faces
================================  ===================================================================

Coordinates are returned as a (V, 2) array ``uv``; faces keep their
counter-clockwise orientation in the plane (a face with a negative signed
area in ``uv`` is *flipped*). A Tutte embedding with positive weights
(``"uniform"``, ``"mean_value"``) of a disk onto a convex polygon never
flips a triangle (Tutte's and Floater's theorems); cotan weights are
negative opposite obtuse angles and can flip.

>>> import numpy as np
>>> from halfedge import shapes
>>> from halfedge.solvers import tutte_embedding, parameterization_distortion
>>> disk = shapes.disk(6)
>>> x = np.array(disk.positions); x[:, 2] = 1 - x[:, 0] ** 2 - x[:, 1] ** 2      # a dome
>>> dome = disk.with_positions(x)
>>> uv = tutte_embedding(dome)                                                  # (V, 2)
>>> bool(parameterization_distortion(dome, uv).flipped.any())
False
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla

import halfedge.operators as ops
from halfedge.errors import MeshError
from halfedge.operators import circulation

from . import linear
from ._common import describe_component, vertex_index_array

__all__ = [
    "tutte_embedding",
    "harmonic_map",
    "lscm",
    "mean_value_weights",
    "boundary_loop_positions",
    "parameterization_distortion",
    "Distortion",
    "BOUNDARY_SHAPES",
    "TUTTE_WEIGHTS",
]

#: Convex polygons a disk's boundary can be mapped onto (``boundary=``).
BOUNDARY_SHAPES = ("circle", "square")

#: Edge weights of :func:`tutte_embedding` (``weights=``).
TUTTE_WEIGHTS = ("uniform", "cotan", "mean_value")

#: Per-face distortion of a parameterization (see :func:`parameterization_distortion`).
Distortion = namedtuple("Distortion", "angle conformal area flipped")


# ====================================================== topology
def _topology(mesh) -> tuple:
    """(components, boundary loops, genus or None) of the surface; isolated vertices count as components."""
    components = mesh.n_components
    loops = mesh.n_boundary_loops
    genus = None
    if components == 1:
        genus = (2 - mesh.euler_characteristic() - loops) // 2
    return components, loops, genus


def _require_disk(mesh, caller: str) -> None:
    """Raise a MeshError saying what the mesh is unless it is a topological disk."""
    mesh.require_triangles(caller)
    components, loops, genus = _topology(mesh)
    need = (f"{caller} needs a topological disk (one connected component with one boundary loop, "
            "genus 0)")
    if mesh.n_faces == 0:
        raise MeshError(f"{need}: this mesh has no faces")
    if components > 1:
        labels = mesh.connected_components()
        isolated = mesh.isolated_vertices()
        detail = (f"; {describe_component(labels, int(labels[isolated[0]]), mesh)}" if isolated.size else
                  f"; {describe_component(labels, 1, mesh)}")
        raise MeshError(f"{need}: this mesh has {components} connected components{detail} "
                        "(parameterize each component on its own)")
    if loops == 0:
        raise MeshError(f"{need}: this mesh is closed (no boundary loop, genus {genus}); cut it open "
                        "along a path of edges first")
    if loops > 1:
        raise MeshError(f"{need}: this mesh has {loops} boundary loops (genus {genus}); fill the holes, "
                        "or cut between them, first")
    if genus != 0:
        raise MeshError(f"{need}: this mesh has one boundary loop but genus {genus}; cut it along "
                        f"{2 * genus} loops first")


# ====================================================== boundary
def boundary_loop_positions(mesh, shape: str = "circle"):
    """Put a disk's boundary loop on the unit circle or on the square ``[-1, 1]^2``, spaced by arc length.

    Parameters
    ----------
    mesh : SurfaceMesh
        A topological disk.
    shape : {"circle", "square"}
        ``"circle"``: the unit circle, vertex ``k`` of the loop at the angle
        ``2 pi s_k / s`` (``s_k`` the length of the boundary from the loop's
        first vertex, ``s`` its total length; as libigl's
        ``map_vertices_to_circle``). ``"square"``: the four boundary vertices
        nearest to the quarters of the length are put on the corners, the
        others spread by arc length along the sides (a triangle with its
        three vertices on one side is flat: the square can give zero-area
        triangles, the circle cannot).

    Returns
    -------
    vertices : (k,) int64 array
        The boundary loop, counter-clockwise around the disk seen from
        outside (the reverse of ``mesh.boundary_loop_vertices()``), starting
        at that loop's first vertex.
    uv : (k, 2) float64 array
        Their positions, counter-clockwise.

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> vertices, uv = boundary_loop_positions(shapes.grid(2, 2), "square")
    >>> uv.tolist()[:3]
    [[1.0, -1.0], [1.0, 0.0], [1.0, 1.0]]
    """
    if shape not in BOUNDARY_SHAPES:
        raise ValueError(f"boundary must be one of {BOUNDARY_SHAPES}, got {shape!r}")
    loop = mesh.boundary_loop_vertices()[0]
    vertices = np.array([loop[0]] + loop[:0:-1], dtype=np.int64)   # the mesh on the left: counter-clockwise
    x = mesh.positions[vertices]
    lengths = np.linalg.norm(np.roll(x, -1, axis=0) - x, axis=1)
    total = float(lengths.sum())
    if not total > 0:
        raise MeshError("the boundary loop has zero length")
    s = np.concatenate([[0.0], np.cumsum(lengths)[:-1]]) / total        # in [0, 1)
    if shape == "circle":
        angle = 2 * np.pi * s
        return vertices, np.stack([np.cos(angle), np.sin(angle)], axis=1)
    k = vertices.size
    if k < 4:
        raise MeshError(f"boundary='square' needs at least 4 boundary vertices, this loop has {k}")
    corners = [0]
    for quarter in (0.25, 0.5, 0.75):                                  # nearest to each quarter, in order
        lo = corners[-1] + 1
        hi = k - (3 - len(corners))                                    # leave room for the others
        candidates = np.arange(lo, hi)
        corners.append(int(candidates[np.argmin(np.abs(s[candidates] - quarter))]))
    corners.append(k)
    points = np.array([[1.0, -1.0], [1.0, 1.0], [-1.0, 1.0], [-1.0, -1.0], [1.0, -1.0]])
    s_closed = np.append(s, 1.0)
    uv = np.empty((k, 2))
    for side in range(4):
        a, b = corners[side], corners[side + 1]
        fraction = (s_closed[a:b] - s_closed[a]) / (s_closed[b] - s_closed[a])
        uv[a:b] = points[side] + fraction[:, None] * (points[side + 1] - points[side])
    return vertices, uv


# ====================================================== weights
def mean_value_weights(mesh, method: str = "vectorized") -> np.ndarray:
    """Floater's (2003) mean-value weight of every halfedge.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    method : {"vectorized", "circulation"}
        numpy over the corner angles, or
        :func:`halfedge.operators.circulation.mean_value_weight` halfedge by halfedge.

    Returns
    -------
    (H,) float64 array
        For ``h = i -> j``: ``w[h] = (tan(alpha / 2) + tan(beta / 2)) / |x_j - x_i|``
        with ``alpha``, ``beta`` the angles at ``i`` of the two faces of the
        edge (one on the boundary). Positive; the weight of row ``i``,
        column ``j`` (not symmetric: ``w[h ^ 1]`` uses the angles at ``j``).

    Examples
    --------
    >>> import math
    >>> from halfedge import shapes
    >>> w = mean_value_weights(shapes.vertex_onering(6))
    >>> bool(abs(w[0] - 2 * math.tan(math.pi / 6)) < 1e-12)            # two 60 degree angles, length 1
    True
    """
    ops_method = method
    if method not in ops.METHODS:
        raise ValueError(f"mean_value_weights: method must be one of {ops.METHODS}, got {method!r}")
    mesh.require_triangles("mean_value_weights")
    if ops_method == "circulation":
        return np.array([circulation.mean_value_weight(mesh, h) for h in range(mesh.n_halfedges)])
    half_tan = np.tan(0.5 * ops.corner_angles(mesh))                    # (F, 3): at fv[f, c]
    at_tail = np.zeros(mesh.n_halfedges)
    at_tail[mesh.fh_indices().ravel()] = half_tan.ravel()               # fh[f, c] leaves fv[f, c]
    other = at_tail[mesh.halfedge_next[np.arange(mesh.n_halfedges) ^ 1]]   # at i, in the face across
    length = np.linalg.norm(ops.edge_vectors(mesh), axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        return (at_tail + other) / length


def _weight_matrix(mesh, weights: str) -> sp.csr_matrix:
    """(V, V) ``L_w = diag(sum_j w_ij) - W``: row i is ``sum_j w_ij (u_i - u_j)``."""
    tail, tip = mesh.halfedge_tail, mesh.halfedge_tip
    if weights == "cotan":
        return ops.cotan_laplacian(mesh)
    if weights == "uniform":
        w = np.ones(mesh.n_halfedges)
    else:
        w = mean_value_weights(mesh)
    n = mesh.n_vertices
    W = sp.csr_matrix((w, (tail, tip)), shape=(n, n))
    return (sp.diags(np.asarray(W.sum(axis=1)).ravel()) - W).tocsr()


def _solve_fixed(A, fixed, values, symmetric: bool, backend: str) -> np.ndarray:
    """``A u = 0`` on the free rows with ``u[fixed] = values`` ((k, 2)); returns (n, 2)."""
    if symmetric:
        return linear.DirichletSolver(A, fixed, backend=backend, check_symmetric=False).solve(None, values)
    n = A.shape[0]
    free = np.ones(n, bool)
    free[fixed] = False
    rows = A[free]
    u = np.empty((n, values.shape[1]))
    u[fixed] = values
    u[free] = sla.splu(rows[:, free].tocsc()).solve(-(rows[:, fixed] @ values))
    return u


# ====================================================== Tutte and harmonic maps
def tutte_embedding(mesh, boundary: str = "circle", weights: str = "mean_value", *,
                    backend: str = "auto") -> np.ndarray:
    """Tutte's embedding of a disk: the boundary on a convex polygon, each interior vertex an average of its neighbours.

    Parameters
    ----------
    mesh : SurfaceMesh
        A topological disk: one connected component, one boundary loop,
        genus 0 (anything else raises, saying what the mesh is).
    boundary : {"circle", "square"}
        The convex polygon the boundary loop is mapped onto, spaced by arc
        length (:func:`boundary_loop_positions`).
    weights : {"mean_value", "uniform", "cotan"}
        ``"mean_value"`` (default, Floater 2003: positive, and reproduces a
        flat mesh's own layout when its boundary is convex),
        ``"uniform"`` (Tutte 1963: the barycentre of the neighbours), or
        ``"cotan"`` (the discrete harmonic map, :func:`harmonic_map`;
        negative weights opposite obtuse angles can flip triangles).
    backend : str
        Linear solver backend for the symmetric weights
        (:func:`halfedge.solvers.factorize`); the mean-value system is not
        symmetric and is solved by SuperLU.

    Returns
    -------
    (V, 2) float64 array
        ``uv`` with ``sum_j w_ij (uv_i - uv_j) = 0`` at every interior
        vertex. With the default circle and positive weights no triangle is
        flipped or degenerate (every signed area in ``uv`` is positive).

    Raises
    ------
    MeshError
        Not a disk: the message says whether the mesh is closed, has k
        boundary loops, a genus or several components.
    ValueError
        Unknown ``boundary`` or ``weights``.

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> from halfedge.solvers import tutte_embedding
    >>> uv = tutte_embedding(shapes.vertex_onering(6), weights="uniform")
    >>> bool(np.allclose(uv[0], 0.0, rtol=0, atol=1e-15))                  # the centre: the mean of the ring
    True
    >>> tutte_embedding(shapes.torus(8, 4))
    Traceback (most recent call last):
    ...
    halfedge.errors.MeshError: tutte_embedding needs a topological disk (one connected component with one boundary loop, genus 0): this mesh is closed (no boundary loop, genus 1); cut it open along a path of edges first
    """
    if weights not in TUTTE_WEIGHTS:
        raise ValueError(f"tutte_embedding: weights must be one of {TUTTE_WEIGHTS}, got {weights!r}")
    if boundary not in BOUNDARY_SHAPES:
        raise ValueError(f"tutte_embedding: boundary must be one of {BOUNDARY_SHAPES}, got {boundary!r}")
    _require_disk(mesh, "tutte_embedding")
    vertices, uv = boundary_loop_positions(mesh, boundary)
    return _solve_fixed(_weight_matrix(mesh, weights), vertices, uv, weights != "mean_value", backend)


def harmonic_map(mesh, boundary: str = "circle", fixed=None, fixed_uv=None, *, backend: str = "auto") -> np.ndarray:
    """The discrete harmonic map: ``L u = 0`` with the cotan Laplacian, ``u`` prescribed on some vertices.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh: a disk when ``fixed`` is None.
    boundary : {"circle", "square"}
        Without ``fixed``: the disk's boundary loop on this polygon
        (:func:`boundary_loop_positions`); the map is then
        ``tutte_embedding(mesh, boundary, "cotan")``.
    fixed : array_like of int, optional
        Vertex ids (or a (V,) mask) whose positions are given by ``fixed_uv``;
        at least one per connected component.
    fixed_uv : (k, 2) array_like, optional
        Their positions, in the order of ``fixed``.
    backend : str
        Linear solver backend.

    Returns
    -------
    (V, 2) float64 array
        ``(L u)_i = 0`` at every vertex not fixed; equals libigl's
        ``igl.harmonic(V, F, fixed, fixed_uv, 1)``. With a convex boundary
        and positive cotan weights (e.g. a Delaunay mesh) no triangle flips.

    Raises
    ------
    MeshError
        ``fixed`` is None and the mesh is not a disk.
    ValueError
        ``fixed_uv`` missing or of the wrong shape; a component without a
        fixed vertex.

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> from halfedge.solvers import harmonic_map
    >>> grid = shapes.grid(4, 4)
    >>> b = np.flatnonzero(grid.boundary_vertex_mask())
    >>> uv = harmonic_map(grid, fixed=b, fixed_uv=2 * grid.positions[b, :2])   # linear data: reproduced
    >>> bool(np.allclose(uv, 2 * grid.positions[:, :2], rtol=0, atol=1e-12))
    True
    """
    if fixed is None:
        if fixed_uv is not None:
            raise ValueError("harmonic_map: fixed_uv is given without fixed (the vertices it places)")
        return tutte_embedding(mesh, boundary, "cotan", backend=backend)
    mesh.require_triangles("harmonic_map")
    fixed, values = _pins(mesh, fixed, fixed_uv, "harmonic_map", per_component=1)
    return _solve_fixed(ops.cotan_laplacian(mesh), fixed, values, True, backend)


def _pins(mesh, fixed, fixed_uv, caller: str, per_component: int):
    """Validated (fixed ids, (k, 2) positions), with ``per_component`` pins in every connected component."""
    fixed = vertex_index_array(fixed, mesh.n_vertices, "fixed")
    if fixed_uv is None:
        raise ValueError(f"{caller}: fixed_uv (the (k, 2) positions of the fixed vertices) is missing")
    values = np.asarray(fixed_uv, dtype=np.float64)
    if values.shape != (fixed.size, 2):
        raise ValueError(f"{caller}: fixed_uv must have shape ({fixed.size}, 2), one uv per fixed vertex, "
                         f"got {values.shape}")
    if not np.isfinite(values).all():
        raise ValueError(f"{caller}: fixed_uv has non-finite entries")
    labels = mesh.connected_components()
    counts = np.bincount(labels[fixed], minlength=int(labels.max()) + 1)
    short = np.flatnonzero(counts < per_component)
    if short.size:
        c = int(short[0])
        raise ValueError(f"{caller}: {describe_component(labels, c, mesh)} has {int(counts[c])} fixed "
                         f"vertices; it needs at least {per_component} (the map is otherwise not unique)")
    return fixed, values


# ====================================================== least-squares conformal maps
def _conformal_energy_matrix(mesh) -> sp.csr_matrix:
    """(2V, 2V) ``Q`` with ``z^T Q z / 2 = E_D(u, v) - A(u, v)`` for ``z = [u; v]``.

    ``E_D = (u^T L u + v^T L v) / 2`` is the Dirichlet energy (cotan ``L``) and
    ``A = sum over boundary halfedges i -> j of (u_j v_i - u_i v_j) / 2`` the
    signed area enclosed by the boundary in the plane.
    """
    n = mesh.n_vertices
    L = ops.cotan_laplacian(mesh)
    boundary = np.flatnonzero(mesh.boundary_halfedge_mask())
    i, j = mesh.halfedge_tail[boundary], mesh.halfedge_tip[boundary]
    # A = sum (u_j v_i - u_i v_j) / 2 as the symmetric form z^T S z: S[u_j, v_i] = S[v_i, u_j] = 1/4, ...
    rows = np.concatenate([j, n + i, i, n + j])
    cols = np.concatenate([n + i, j, n + j, i])
    vals = np.concatenate([np.full(2 * i.size, 0.25), np.full(2 * i.size, -0.25)])
    S = sp.csr_matrix((vals, (rows, cols)), shape=(2 * n, 2 * n))
    return (sp.block_diag([L, L], format="csr") - 2.0 * S).tocsr()


def _default_pins(mesh):
    """Two boundary vertices far apart on the longest boundary loop, at (0, 0) and (their distance, 0)."""
    x = mesh.positions
    loops = mesh.boundary_loop_vertices()
    lengths = [np.linalg.norm(x[np.roll(loop, -1)] - x[loop], axis=1).sum() for loop in loops]
    loop = np.array(loops[int(np.argmax(lengths))])
    a = loop[np.argmax(np.linalg.norm(x[loop] - x[loop[0]], axis=1))]
    b = loop[np.argmax(np.linalg.norm(x[loop] - x[a], axis=1))]
    return np.array([a, b]), np.array([[0.0, 0.0], [float(np.linalg.norm(x[b] - x[a])), 0.0]])


def lscm(mesh, fixed=None, fixed_uv=None, *, backend: str = "auto") -> np.ndarray:
    """Least-squares conformal map: the flattening that best preserves angles, with pinned vertices.

    Minimizes the conformal energy ``E_C(u, v) = E_D(u, v) - A(u, v)``
    (Mullen, Tong, Alliez and Desbrun 2008), equal to Levy et al.'s (2002)
    least-squares conformality ``sum_t a_t |grad v - n_t x grad u|^2 / 2``:
    ``E_D`` is the Dirichlet energy of the cotan Laplacian and ``A`` the
    signed area enclosed by the boundary's image. ``E_C >= 0``, and 0
    exactly for a conformal (angle-preserving) map. The minimizer is unique
    once two vertices are pinned (conformal maps of a disk are determined
    up to a similarity).

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh with at least one boundary loop (a closed mesh has
        no conformal flattening: cut it open first).
    fixed : array_like of int, optional
        Pinned vertex ids (at least two per connected component), as
        libigl's ``b``. Default: on the longest boundary loop, the vertex
        ``a`` farthest from the loop's first vertex and the vertex ``b``
        farthest from ``a`` (so the mesh is connected).
    fixed_uv : (k, 2) array_like, optional
        Their positions, as libigl's ``bc``. Default (with ``fixed`` None):
        ``a`` at (0, 0) and ``b`` at (``|x_b - x_a|``, 0), which keeps the
        mesh's scale.
    backend : str
        Linear solver backend (the 2V x 2V system is symmetric positive
        definite after the pins are eliminated).

    Returns
    -------
    (V, 2) float64 array
        ``uv``, equal to libigl's ``igl.lscm(V, F, fixed, fixed_uv)[0]``
        with the same pins. On a flat mesh pinned at its own coordinates it
        is the identity. Triangles may flip on difficult meshes (check with
        :func:`parameterization_distortion`).

    Raises
    ------
    MeshError
        The mesh is closed, or (default pins) not connected.
    ValueError
        ``fixed_uv`` missing or of the wrong shape; a component with fewer
        than two pins.

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> from halfedge.solvers import lscm
    >>> grid = shapes.grid(4, 4)                        # flat: LSCM is a similarity of the layout
    >>> uv = lscm(grid, fixed=[0, 24], fixed_uv=[[0.0, 0.0], [1.0, 1.0]])
    >>> bool(np.allclose(uv, grid.positions[:, :2], rtol=0, atol=1e-12))
    True
    """
    mesh.require_triangles("lscm")
    if mesh.is_closed():
        _, _, genus = _topology(mesh)
        raise MeshError(f"lscm needs a mesh with a boundary: this mesh is closed"
                        f"{'' if genus is None else f' (genus {genus})'}; cut it open along a path of edges first")
    if fixed is None:
        if fixed_uv is not None:
            raise ValueError("lscm: fixed_uv is given without fixed (the vertices it pins)")
        if mesh.n_components > 1:
            raise MeshError(f"lscm: this mesh has {mesh.n_components} connected components; the default "
                            "pins are two vertices of one boundary loop: pass fixed= and fixed_uv= with two "
                            "vertices per component")
        fixed, values = _default_pins(mesh)
    else:
        fixed, values = _pins(mesh, fixed, fixed_uv, "lscm", per_component=2)
    n = mesh.n_vertices
    z = _solve_fixed(_conformal_energy_matrix(mesh), np.concatenate([fixed, fixed + n]),
                     np.concatenate([values[:, 0], values[:, 1]])[:, None], True, backend)
    return np.stack([z[:n, 0], z[n:, 0]], axis=1)


# ====================================================== distortion
def parameterization_distortion(mesh, uv) -> Distortion:
    """Per-face distortion of a parameterization ``uv`` of a triangle mesh.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh (degenerate faces give NaN / inf entries).
    uv : (V, 2) array_like
        Plane coordinates of the vertices.

    Returns
    -------
    Distortion
        Named tuple of (F,) arrays, from the singular values
        ``s1 >= s2`` of each face's Jacobian (3D face -> plane):

        ``angle``
            the largest change of a corner angle, in radians (0 for a
            similarity of the face);
        ``conformal``
            ``s1 / s2`` (1 for a conformal face; inf for a face flattened to
            a segment);
        ``area``
            the face's area ratio ``s1 s2``, signed (negative when flipped),
            divided by the whole surface's ratio (1 where the face keeps its
            share of the area);
        ``flipped``
            bool: the face's signed area in ``uv`` is not positive (flipped or
            degenerate).

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> grid = shapes.grid(2, 2)
    >>> d = parameterization_distortion(grid, grid.positions[:, :2] * [2.0, 1.0])   # stretched along x
    >>> d.conformal.round(12).tolist()[:2], d.area.round(12).tolist()[:2], bool(d.flipped.any())
    ([2.0, 2.0], [1.0, 1.0], False)
    """
    mesh.require_triangles("parameterization_distortion")
    uv = np.asarray(uv, dtype=np.float64)
    if uv.shape != (mesh.n_vertices, 2):
        raise ValueError(f"parameterization_distortion: uv must have shape ({mesh.n_vertices}, 2), got {uv.shape}")
    fv = mesh.fv_indices()
    p = mesh.positions[fv]
    q = uv[fv]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        b1 = e1 / np.linalg.norm(e1, axis=1)[:, None]
        n = np.cross(e1, e2)
        b2 = np.cross(n / np.linalg.norm(n, axis=1)[:, None], b1)
        P = np.stack([np.stack([np.einsum("ij,ij->i", e1, b1), np.einsum("ij,ij->i", e2, b1)], axis=1),
                      np.stack([np.einsum("ij,ij->i", e1, b2), np.einsum("ij,ij->i", e2, b2)], axis=1)], axis=1)
        Q = np.stack([q[:, 1] - q[:, 0], q[:, 2] - q[:, 0]], axis=2)            # (F, 2, 2): columns = edges
        J = Q @ np.linalg.inv(P)
        a, b, c, d = J[:, 0, 0], J[:, 0, 1], J[:, 1, 0], J[:, 1, 1]
        det = a * d - b * c
        # singular values of [[a, b], [c, d]]: (|(a + d, c - b)| +- |(a - d, c + b)|) / 2
        r1, r2 = np.hypot(a + d, c - b), np.hypot(a - d, c + b)
        s1, s2 = (r1 + r2) / 2, np.abs(r1 - r2) / 2
        conformal = s1 / s2
        area_3d = np.linalg.norm(n, axis=1) / 2
        area_uv = det * area_3d
        area = det / (abs(area_uv.sum()) / area_3d.sum())
        angles_3d = ops.corner_angles(mesh)
        angles_uv = np.stack([_angle(q[:, c], q[:, (c + 1) % 3], q[:, (c + 2) % 3]) for c in range(3)], axis=1)
        angle = np.abs(angles_uv - angles_3d).max(axis=1)
    signed = ((q[:, 1, 0] - q[:, 0, 0]) * (q[:, 2, 1] - q[:, 0, 1])
              - (q[:, 1, 1] - q[:, 0, 1]) * (q[:, 2, 0] - q[:, 0, 0]))
    return Distortion(angle, conformal, area, ~(signed > 0))


def _angle(o, a, b):
    """(F,) angle at ``o`` between ``a - o`` and ``b - o`` in the plane (unsigned)."""
    u, w = a - o, b - o
    return np.arctan2(np.abs(u[:, 0] * w[:, 1] - u[:, 1] * w[:, 0]), np.einsum("ij,ij->i", u, w))
