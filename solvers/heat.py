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

Everything that does not depend on the sources is built once per
:class:`HeatGeodesics` object, lazily: the factorization of ``M + t L`` (and
of its Dirichlet block if the boundary condition needs it), the
factorization of ``L`` with one vertex per connected component pinned, the
sparse gradient ``G`` (2F, V) in an orthonormal frame of each face's plane
and the matrix ``-D / 2 = G^T diag(area)`` (V, 2F).  Changing the source
changes only right-hand sides (practical Q12), and
:meth:`HeatGeodesics.distances` solves many source sets at once with
many-right-hand-side solves.  ``docs/heat-method.md`` has the measurements
behind the defaults.
"""

from __future__ import annotations

import numbers
import warnings

import numpy as np
import scipy.sparse as sp

from halfedge.errors import IndexOutOfRangeError

from . import linear
from ._mkl import SparseProduct
from ._common import check_mass_kind, check_triangle_mesh, component_first_vertices, operators

__all__ = ["HeatGeodesics", "geodesic_distance", "HeatUnderflowError", "HeatUnderflowWarning",
           "BOUNDARY_CONDITIONS"]

#: Boundary conditions for the heat step on meshes with boundary.
BOUNDARY_CONDITIONS = ("neumann", "dirichlet", "average")

# right-hand-side columns per batch in .distances(): bounds the (2F, k) work arrays to ~_BATCH_BYTES
_BATCH_BYTES = 256 * 2**20
# ... but at least _BATCH_MIN columns (multi-right-hand-side solves are 2-3x cheaper per column from
# about 16 columns on: 44 vs 111 ms per column at 750k vertices with PARDISO) and at most _BATCH_MAX
# (100 sources, median of 5, batches of 16 / 32 / 64 columns: spot 16.8 / 16.0 / 19.1 ms, bunnyhead
# 11.3 / 10.8 / 11.2 ms, 47k-vertex spot 660 / 548 / 591 ms: smaller work arrays stay in cache)
_BATCH_MIN, _BATCH_MAX = 16, 32

# |grad u|^2 below this is computed after rescaling (see _normalized_gradient)
_SMALL_SQUARED_NORM = 1e-200
# elements (faces x columns) per block of the normalisation
_NORMALIZE_BLOCK = 65536
# one-column divergence with the CSR Dh below this many faces (X in cache), the CSC Dh above
_CSR_DIVERGENCE_MAX_FACES = 65536

# |u| below this has fewer than ~16 significant bits (subnormal): treated as lost to underflow
_LOST_HEAT = 1e-318
# the underflow fallback tries the heat at 2t, 4t, ..., 2**_MAX_DOUBLINGS t
_MAX_DOUBLINGS = 10

# warn when min(d) < -_NEGATIVE_TOLERANCE * max(d) (the method's own error is ~1-2% of max(d))
_NEGATIVE_TOLERANCE = 0.05

# warn when min(u) < -_NEGATIVE_HEAT_TOLERANCE * max(u). Measured with the mesh's own Laplacian: on
# bunnyhead every source dips below 0 somewhere (median -1e-8), sources down to -1.2e-3 still have
# 1.6-3.5% error, while vertex 1231 (-1.2e-2: 68% error) and a grid of obtuse triangles (-2.9e-2: 39%)
# have broken down
_NEGATIVE_HEAT_TOLERANCE = 5e-3

#: Intrinsic mollification of ``intrinsic_delaunay=True`` (geometry-central's robust heat method uses 1e-5):
#: lengths grow only where a triangle is within 1e-5 mean edge lengths of degenerate.
INTRINSIC_MOLLIFY_FACTOR = 1e-5


def _decouple(A, fixed):
    """A with the rows and columns of ``fixed`` replaced by (scaled) identity rows.

    For a right-hand side that is 0 on ``fixed`` the solution is 0 there and
    the free rows solve ``A_ff x_f = b_f``: the same as eliminating the
    fixed rows and columns (Dirichlet value 0), without gathering the free
    rows at every solve.  The identity entries get the mean diagonal of the
    free block, so that pivot-based checks see no scale change.
    """
    A = sp.csr_matrix(A)
    if not fixed.any():
        return A
    n = A.shape[0]
    rows = np.repeat(np.arange(n), np.diff(A.indptr))
    keep = ~(fixed[rows] | fixed[A.indices])
    d = A.diagonal()
    scale = float(d[~fixed].mean()) if (~fixed).any() else 1.0
    counts = np.bincount(rows[keep], minlength=n)
    # a fixed row keeps no entry: insert its diagonal where the row starts
    fixed_rows = np.flatnonzero(fixed)
    at = (np.cumsum(counts) - counts)[fixed_rows]
    data = np.insert(A.data[keep], at, scale)
    indices = np.insert(A.indices[keep], at, fixed_rows)
    counts[fixed_rows] += 1
    indptr = np.zeros(n + 1, dtype=A.indptr.dtype)
    np.cumsum(counts, out=indptr[1:])
    return sp.csr_matrix((data, indices, indptr), shape=A.shape)


def _fortran_copy(a, rows=256, out=None, order="F"):
    """A Fortran-ordered copy of the C-ordered (n, k) array ``a``, a block of rows at a time.

    ``np.asfortranarray`` transposes the whole array in one strided pass,
    5x slower at (164k, 64) (157 vs 35 ms) than blocks of rows that stay in
    cache. ``out``: an (n, k) Fortran-ordered destination (e.g. the
    transpose of a C-ordered (k, n) block) instead of a new array; the
    same blocks copy a Fortran-ordered ``a`` into a C-ordered ``out`` (or a
    new one with ``order="C"``).
    """
    if out is None:
        out = np.empty(a.shape, order=order)
    for i in range(0, a.shape[0], rows):
        out[i:i + rows] = a[i:i + rows]
    return out


class _Workspace:
    """Work arrays of :meth:`HeatGeodesics.distances`, reused by every batch of one call.

    A fresh (V, k) or (2F, k) array per step and batch costs its first
    touch of fresh pages (at 11.7k vertices and 32 columns, 12 MB per
    gradient: about a fifth of the time of a whole batch outside the
    solves).  Each array here is flat, sized for the largest batch; a batch
    of k columns uses its first ``rows * k`` entries, contiguous in the
    order the consumer wants.  The right-hand-side array is kept zero
    between batches: only the source entries are set, then cleared.
    """

    def __init__(self, n_vertices, n_gradient_rows, k_max):
        self.k_max = k_max
        self._rows = {"rhs": n_vertices, "heat": n_vertices, "heat_c": n_vertices, "grad": n_gradient_rows,
                      "div": n_vertices, "div_f": n_vertices, "phi": n_vertices}
        self._flat = {}

    def array(self, name, k, order="C"):
        """The (rows, k) work array ``name`` in memory order ``order`` (zeros for "rhs")."""
        flat = self._flat.get(name)
        rows = self._rows[name]
        if flat is None:
            flat = self._flat[name] = (np.zeros if name == "rhs" else np.empty)(rows * self.k_max)
        return flat[:rows * k].reshape((rows, k), order=order)


def _face_frames(P, fv, normals):
    """(2, F, 3): orthonormal in-plane axes e1 = unit(p1 - p0), e2 = n x e1 of every face."""
    e1 = P[fv[:, 1]] - P[fv[:, 0]]
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(normals, e1)
    e2 /= np.linalg.norm(e2, axis=1, keepdims=True)
    return np.stack([e1, e2])


def _in_plane_gradient(G3, frame):
    """(2F, V) in-plane gradient from the (3F, V) one (rows 3 f + c): row a F + f = e_a(f) . grad."""
    nf = frame.shape[1]
    if G3.nnz == 9 * nf and np.array_equal(G3.indptr, np.arange(0, 9 * nf + 1, 3)):
        data = G3.data.reshape(nf, 3, 3)             # (face, component c, corner)
        idx = G3.indices.reshape(nf, 3, 3)
        if (idx[:, 1] == idx[:, 0]).all() and (idx[:, 2] == idx[:, 0]).all():
            data2 = (frame[:, :, 0, None] * data[None, :, 0, :] + frame[:, :, 1, None] * data[None, :, 1, :]
                     + frame[:, :, 2, None] * data[None, :, 2, :])
            indices = np.broadcast_to(idx[:, 0], (2, nf, 3))
            return sp.csr_matrix((data2.ravel(), indices.ravel(), np.arange(0, 6 * nf + 1, 3)),
                                 shape=(2 * nf, G3.shape[1]))
    rows = np.repeat(np.arange(2 * nf), 3)
    cols = (3 * np.arange(nf)[None, :, None] + np.arange(3)[None, None, :]).repeat(2, axis=0).ravel()
    B = sp.csr_matrix((frame.ravel(), (rows, cols)), shape=(2 * nf, 3 * nf))
    return (B @ G3).tocsr()


def _unit_rescaled(g):
    """-g / |g| for a (d, n) array of tiny or huge vectors: divide by the largest component first."""
    ma = np.abs(g).max(axis=0)
    ma[ma == 0] = 1.0
    g = g / ma
    nrm = np.sqrt((g * g).sum(axis=0))
    nrm[nrm == 0] = 1.0          # grad u == 0 exactly: X = 0 there
    return g / -nrm


def _unit_rescaled_pair(g0, g1):
    """:func:`_unit_rescaled` of 2-D vectors given as two (n,) component arrays (same arithmetic)."""
    ma = np.maximum(np.abs(g0), np.abs(g1))
    ma[ma == 0] = 1.0
    g0 = g0 / ma
    g1 = g1 / ma
    nrm = np.sqrt(g0 * g0 + g1 * g1)
    nrm[nrm == 0] = 1.0
    nrm = -nrm
    return g0 / nrm, g1 / nrm


class HeatUnderflowWarning(RuntimeWarning):
    """The heat ``u`` underflowed to 0 far from the sources; the fallback was used.

    The heat of one backward Euler step decays exponentially with the
    distance (like ``exp(-d / sqrt(t))``), so on a large mesh with a small
    ``t`` it falls below the smallest double and its gradient is lost
    there.  On those faces the direction field is then taken from the heat
    at time 2t (4t, ... if needed); the distance stays accurate (see
    ``HeatGeodesics`` notes), but a larger ``t_coef`` avoids the extra
    factorization.
    """


class HeatUnderflowError(ArithmeticError):
    """The heat underflowed even at time ``2**10 t``: ``t_coef`` is far too small."""


class _Report:
    """Problems met while computing distance fields, reported once per public call as warnings."""

    def __init__(self, solver):
        self.solver = solver
        self.underflow = []     # (vertices lost, source text)
        self.negative = []      # (min d, max d, source text)
        self.negative_heat = []  # (min u / max u, source text)
        self.scale = 1

    def emit(self, total, stacklevel=3):
        s = self.solver
        if self.underflow:
            n, text = max(self.underflow)
            many = f"{len(self.underflow)} of {total} source sets, e.g. " if total > 1 else ""
            warnings.warn(
                f"heat method: u underflowed to 0 far from the sources ({many}{n} vertices for source {text}; "
                f"t = {s.t:.3g}, t_coef={s.t_coef:g}); there the direction field was taken from the heat at "
                f"time up to {self.scale} t. A larger t_coef avoids it.", HeatUnderflowWarning, stacklevel=stacklevel)
        if self.negative_heat:
            ratio, text = min(self.negative_heat)
            many = f"{len(self.negative_heat)} of {total} source sets, e.g. " if total > 1 else ""
            fix = "" if s.intrinsic_delaunay else "intrinsic_delaunay=True (the default) or "
            warnings.warn(
                f"heat method: the heat u goes negative ({many}down to {ratio:.3g} times its maximum for source "
                f"{text}), which the heat step cannot do with non-negative cotan weights: the direction field "
                f"is unreliable there. Use {fix}a larger t_coef (e.g. t_coef={2 * s.t_coef:g}).",
                RuntimeWarning, stacklevel=stacklevel)
        if self.negative:
            lo, hi, text = min(self.negative)
            many = f"{len(self.negative)} of {total} source sets, e.g. " if total > 1 else ""
            warnings.warn(
                f"heat method: the distance goes far below 0 ({many}down to {lo:.3g} with maximum {hi:.3g} "
                f"from source {text}); the heat step is unreliable there, typically because of negative "
                f"cotan weights (obtuse triangles) next to the source. Use a larger t_coef "
                f"(e.g. t_coef={2 * s.t_coef:g}) or "
                + ("a better triangulation." if s.intrinsic_delaunay else "intrinsic_delaunay=True (the default)."),
                RuntimeWarning, stacklevel=stacklevel)


class _Sources:
    """Parsed source set: corner vertices with weights, and expected distances for the shift."""

    __slots__ = ("verts", "weights", "expected", "text", "vertex")

    def __init__(self, verts, weights, expected, text, vertex=None):
        self.verts = verts          # (n,) int64 vertex ids (three per point source)
        self.weights = weights      # (n,) float heat injected at each (barycentric coordinates)
        self.expected = expected    # (n,) exact distance from the source point to that vertex
        self.text = text
        # the vertex id when the set is that one vertex (weight 1, expected distance 0): the
        # right-hand side is a unit column and the shift is phi at that vertex (the fast paths)
        self.vertex = vertex


# weights and expected distances of a one-vertex source set, shared by all of them (read-only)
_ONE = np.ones(1)
_ZERO = np.zeros(1)
_ONE.flags.writeable = _ZERO.flags.writeable = False


def _is_int(x):
    return isinstance(x, (numbers.Integral, np.integer)) and not isinstance(x, (bool, np.bool_))


def _is_point(x):
    """A (face, barycentric) pair: a 2-sequence whose second item is a 3-sequence."""
    if isinstance(x, (tuple, list)) and len(x) == 2 and _is_int(x[0]):
        b = x[1]
        return isinstance(b, (tuple, list, np.ndarray)) and np.ndim(b) == 1 and len(b) == 3
    return False


class HeatGeodesics:
    """Geodesic distances by the heat method, prefactored for many queries.

    Parameters
    ----------
    mesh : SurfaceMesh
        Triangle mesh; positive cotan weights are not required.  Several
        connected components are fine (each is solved separately; those
        without a source get distance ``inf``).
    t_coef : float
        Time step ``t = t_coef * h^2``, h the mean edge length (the paper's
        and libigl's / geometry-central's choice is ``t_coef = 1``).  Larger
        ``t`` smooths the distance (more robust on bad meshes, but less
        accurate near the source and around sharp features); smaller ``t``
        is sharper but the heat underflows on large meshes
        (:class:`HeatUnderflowWarning`).
    boundary : {"neumann", "average", "dirichlet"}
        Boundary condition of the heat step on meshes with boundary:
        ``"neumann"`` (insulated, ``du/dn = 0``), ``"dirichlet"``
        (``u = 0`` on the boundary, which bends the distance isolines
        towards the boundary) or ``"average"``, the mean of the two heat
        solutions (the paper's section 3.2.2, libigl's choice).  Default
        ``"neumann"``: at ``t_coef=1`` it is the most accurate against
        exact distances on bunnyhead (2.87% mean error over 300 sources vs
        2.89% average, 3.47% Dirichlet) and on flat grids (0.46% vs 0.70% and
        1.52% on an 80x80 grid); ``"average"`` wins at ``t_coef=2`` and on
        round disks (docs/heat-method.md).  Irrelevant on closed meshes.
        The Poisson step always has natural boundary conditions.
    backend : str
        Linear solver backend of :func:`halfedge.solvers.linear.factorize`
        (``"auto"``, ``"scipy"``, ``"cholespy"``, ``"pardiso"``,
        ``"cholmod"``, ``"amg"``).  With the iterative ``"amg"`` only the
        Poisson step is iterative and the heat step uses the ``"auto"``
        direct backend: the heat decays exponentially (u ~ 1e-54 of its
        maximum at 47k vertices), and an iterative solution is accurate only
        to ``rtol * max(u)``, so its gradient far from the source is noise
        (measured: mean distance error 42% of the maximum at 47k vertices
        with an iterative heat step), while a direct (Cholesky) solve keeps
        the tiny entries accurate (all direct backends agree to 1e-8).
    mass : {"barycentric", "voronoi"}
        Lumped mass matrix (barycentric: the practical's, and
        geometry-central's / potpourri3d's).
    intrinsic_delaunay : bool
        True (default): run the three steps on the intrinsic Delaunay
        triangulation of the mesh's tufted cover
        (:func:`halfedge.intrinsic.intrinsic_delaunay` with ``tufted=True``:
        same vertices and metric, edges flipped by their lengths until every
        cotan weight, boundary edges included, is >= 0; mollified by
        ``INTRINSIC_MOLLIFY_FACTOR`` where a triangle is nearly degenerate),
        with ``h`` the mean length of its edges. This is potpourri3d's
        robust mode (measured agreement: 1e-5 .. 2e-4 of the maximum).
        False: the practical's method on the mesh's own triangles (libigl's
        and potpourri3d's ``use_robust=False``). Chosen by accuracy against
        exact distances (docs/heat-method.md): never worse beyond noise on
        spot, bunnyhead, icospheres and random flat disks, and 30% -> 0.4%
        mean error on a mesh of obtuse triangles, where the mesh's own
        Laplacian has negative weights and its heat step breaks down. On a
        closed mesh that is already Delaunay the two are identical.
        ``normalized_gradient`` then shows ``-grad u / |grad u|`` of the same
        heat ``u`` on the mesh's faces (the Poisson step integrates X on the
        intrinsic triangles).

    Attributes
    ----------
    mesh : SurfaceMesh
    t : float
        The time step actually used.
    mean_edge_length : float
    boundary : str
    backend, heat_backend : str
        Backend requested for the Poisson step and for the heat step (the
        same, except ``"auto"`` for the heat step when ``backend="amg"``).
    factorizations : dict
        The factorizations made so far (keys ``"heat_neumann"``,
        ``"heat_dirichlet"``, ``"poisson"``); each is made once, on first use.

    Notes
    -----
    **Sources.** A source set is a vertex id, a sequence of vertex ids, or
    points inside faces given as ``(face, (b0, b1, b2))`` pairs with
    barycentric coordinates relative to ``mesh.fv_indices()[face]`` (each
    in [0, 1], summing to 1); a sequence may mix vertex ids and points.
    The heat step's right-hand side is the integrated Dirac delta of the
    source set: 1 at each source vertex, the barycentric coordinates at a
    point's three corners.  For one vertex source this is the practical's
    ``M U0`` up to the factor ``M_ss`` (irrelevant: only the direction of
    ``grad u`` is used).

    **Normalisation.** Where ``|grad u|^2`` is outside [1e-200, 1e200]
    ``grad u`` is divided by its largest absolute component before taking
    the norm (as libigl does): far from the source ``|grad u|^2`` underflows
    (u ~ 1e-290 at 750k vertices) although ``grad u`` itself is
    representable.  Faces where ``grad u`` is exactly 0 get ``X = 0``.
    Where ``u`` itself underflows (|u| < 1e-318: 0, or subnormal with fewer
    than 16 bits; measured at 750k vertices, subnormal u down to 5e-315
    still gives distances equal to libigl's to 3e-9), X is taken from the
    heat at time 2t (4t, ...) on the affected faces and a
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
    ``boundary="average", mass="voronoi"``, the distances agree with
    ``igl.heat_geodesics_solve`` to about 1e-13).  Dirichlet rows of the
    heat step are handled the same way.

    **Shift.** On every component with sources, ``phi`` is shifted by one
    constant so that the weighted mean of ``phi - d_expected`` over the
    source corners is 0: for vertex sources that is the mean of ``phi``
    over the source vertices; for a point source the corners count with
    their barycentric weights and ``d_expected`` is the straight-line
    distance from the point to the corner (as in geometry-central).  With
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

    def __init__(self, mesh, t_coef=1.0, boundary="neumann", backend="auto", *, mass="barycentric",
                 intrinsic_delaunay=True):
        check_triangle_mesh(mesh, "HeatGeodesics")
        t_coef = float(t_coef)
        if not (np.isfinite(t_coef) and t_coef > 0):
            raise ValueError(f"t_coef must be positive and finite, got {t_coef}")
        if boundary not in BOUNDARY_CONDITIONS:
            raise ValueError(f"boundary must be one of {BOUNDARY_CONDITIONS}, got {boundary!r}")
        if backend != "auto" and backend not in linear.available_backends():
            linear.factorize(sp.eye(1, format="csr"), backend)  # raises the solver module's clear error
        self.mesh = mesh
        self.t_coef = t_coef
        self.boundary = boundary
        self.backend = backend
        self.heat_backend = "auto" if backend == "amg" else backend
        self.mass = check_mass_kind(mass)
        self.intrinsic_delaunay = bool(intrinsic_delaunay)
        self.intrinsic = None  # the IntrinsicTriangulation, once built
        V = np.asarray(mesh.positions)
        ev = mesh.ev_indices()
        if ev.shape[0] == 0:
            raise ValueError("HeatGeodesics needs a mesh with at least one face")
        if self.intrinsic_delaunay:
            # built now: t comes from its edges (the spacing the method runs on, as geometry-central)
            from ..intrinsic import intrinsic_delaunay as build_intrinsic
            idt = self.intrinsic = build_intrinsic(mesh, mollify_factor=INTRINSIC_MOLLIFY_FACTOR, tufted=True)
            self.mean_edge_length = idt.mean_edge_length()
        else:
            self.mean_edge_length = float(np.linalg.norm(V[ev[:, 1]] - V[ev[:, 0]], axis=1).mean())
        if not self.mean_edge_length > 0:
            raise ValueError("HeatGeodesics: the mean edge length is 0 (all vertices coincide)")
        self.t = t_coef * self.mean_edge_length ** 2
        self.factorizations = {}
        self._labels = np.asarray(mesh.connected_components())
        self._n_components = int(self._labels.max()) + 1
        self._isolated = np.asarray(mesh.vertex_halfedge) < 0
        self._boundary_mask = np.asarray(mesh.boundary_vertex_mask())
        self._has_boundary = bool(self._boundary_mask.any())
        self._ops = None
        self._products = {}
        # Poisson regularisation: one pinned vertex (phi = 0) per component
        self._pins = np.zeros(mesh.n_vertices, bool)
        self._pins[component_first_vertices(self._labels)] = True
        self._pin_ids = np.flatnonzero(self._pins)

    # ------------------------------------------------------------------ precomputed pieces
    def _operators(self):
        """L, M, the in-plane gradient G (2F, V) and Dh = -div / 2 = G^T diag(area) (V, 2F)."""
        if self._ops is None and self.intrinsic_delaunay:
            self._ops = self._intrinsic_operators()
        if self._ops is None:
            ops = operators()
            mesh = self.mesh
            L = sp.csr_matrix(ops.cotan_laplacian(mesh))
            M = sp.csr_matrix(ops.mass_matrix(mesh, kind=self.mass))
            # gradients in an orthonormal frame (e1, e2) of each face's plane: grad u is tangent, so
            # its two in-plane components carry it exactly, and the gradient, the normalisation and
            # the divergence cost 2/3 of the work in 3-D.  Row a * F + f of G is component a on f.
            frame = _face_frames(np.asarray(mesh.positions), mesh.fv_indices(),
                                 np.asarray(ops.face_normals(mesh), dtype=float))
            G = _in_plane_gradient(sp.csr_matrix(ops.gradient_matrix(mesh)), frame)
            # the practical's divergence is D = -2 G3^T diag(area) (grad phi_i = n x e_jk / (2 area)),
            # so the Poisson right-hand side -div(X) / 2 is G^T diag(area) X: a transpose of G,
            # cheaper than assembling divergence_matrix (the tests check that it equals -D / 2)
            area = np.tile(np.asarray(ops.face_areas(mesh), dtype=float), 2)
            Dh = G.T.tocsr()
            Dh.data *= area[Dh.indices]
            self._frame = frame
            self._ops = {"L": L, "M": M, "G": G, "Dh": Dh, "faces": np.asarray(mesh.fv_indices())}
        if "Dh_csc" not in self._ops:
            # the same matrix column by column, for products with many columns or a large X: the
            # product then reads X (2F, k) in order and scatters into the much smaller (V, k) result
            # (ico 164k, 64 columns: 87 vs 154 ms); same products summed in the same order as CSR
            self._ops["Dh_csc"] = self._ops["Dh"].tocsc()
        return self._ops

    def _intrinsic_operators(self):
        """The same operators on the intrinsic Delaunay triangulation, from edge lengths only.

        On a mesh with boundary the triangulation is that of the tufted
        cover (mesh and mirror image glued along the boundary), folded back
        onto the mesh's vertices, so that boundary edges get non-negative
        weights too (Sharp and Crane 2020; what potpourri3d's robust mode
        solves). Lengths are mollified by ``INTRINSIC_MOLLIFY_FACTOR`` where a
        triangle is nearly degenerate (not at all on a sane mesh). Its faces
        are not the mesh's, so the gradient lives in the 2D frame of each
        intrinsic triangle (:func:`halfedge.intrinsic.face_layouts_from_lengths`).
        """
        from ..intrinsic import face_layouts_from_lengths
        idt = self.intrinsic
        layout = face_layouts_from_lengths(idt.lengths)
        area = np.tile(0.5 * layout[:, 1, 0] * layout[:, 2, 1], 2)
        G = idt.gradient_matrix()                                   # (2F', V)
        faces = idt.faces if idt.cover_vertex_of is None else idt.cover_vertex_of[idt.faces]
        weight = area if idt.cover_vertex_of is None else 0.5 * area   # L = G^T diag(A) G / 2 on a cover
        multiplicity = idt.mirror_multiplicity()
        if multiplicity is not None:
            # one face of each mirror pair, counted twice: the same folded fields at half the work
            kept = np.flatnonzero(multiplicity)
            rows = np.concatenate([kept, kept + idt.faces.shape[0]])
            G, weight, faces = G[rows], np.tile(multiplicity[kept], 2) * weight[rows], faces[kept]
        Dh = G.T.tocsr()
        Dh.data *= weight[Dh.indices]
        self._frame = None
        return {"L": idt.laplacian(), "M": idt.mass_matrix(self.mass), "G": G, "Dh": Dh, "faces": faces}

    def _product(self, name):
        """:class:`~._mkl.SparseProduct` of operator ``name`` ("G" or "Dh") for batches, made once."""
        prod = self._products.get(name)
        if prod is None:
            prod = self._products[name] = SparseProduct(self._operators()[name], expected_columns=_BATCH_MAX)
        return prod

    def _factor(self, name, scale=1):
        """The factorization ``name`` ("heat_neumann", "heat_dirichlet", "poisson"), made once.

        ``scale > 1`` (heat only) is the heat matrix at time ``scale * t``, made
        only when the heat underflows (see ``_patch_underflow``).
        """
        key = name if scale == 1 else f"{name}@{scale}t"
        fac = self.factorizations.get(key)
        if fac is not None:
            return fac
        ops = self._operators()
        if name == "poisson":
            A, fixed, backend = ops["L"], self._pins, self.backend
        else:
            A = ops["M"] + (scale * self.t) * ops["L"]
            fixed, backend = self._heat_fixed(name), self.heat_backend
        fac = linear.factorize(_decouple(A, fixed), backend, check_symmetric=False)
        self.factorizations[key] = fac
        return fac

    def _heat_fixed(self, name):
        """(V,) bool: rows decoupled in the heat system (isolated vertices; boundary for Dirichlet)."""
        if name == "heat_dirichlet":
            return self._isolated | self._boundary_mask
        return self._isolated

    def precompute(self):
        """Build the operators and every factorization now (else done on first use).

        Returns
        -------
        self
        """
        for name in self._heat_factor_names():
            self._factor(name)
        self._factor("poisson")
        return self

    def _heat_factor_names(self):
        if not self._has_boundary or self.boundary == "neumann":
            return ("heat_neumann",)
        if self.boundary == "dirichlet":
            return ("heat_dirichlet",)
        return ("heat_neumann", "heat_dirichlet")

    # ------------------------------------------------------------------ sources
    def _parse(self, sources):
        mesh = self.mesh
        nv, nf = mesh.n_vertices, mesh.n_faces
        if _is_int(sources):                       # the common case, without the generic machinery
            v = int(sources)
            if not 0 <= v < nv:
                raise IndexOutOfRangeError(f"source vertex {v} is out of range (mesh has {nv} vertices)")
            return _Sources(np.array([v], np.int64), _ONE, _ZERO, repr(sources), v)
        if _is_point(sources):
            items = [sources]
        elif isinstance(sources, np.ndarray):
            if sources.ndim != 1 or not np.issubdtype(sources.dtype, np.integer):
                raise ValueError("a source array must be a 1-D array of vertex ids, got "
                                 f"shape {sources.shape} dtype {sources.dtype}")
            items = sources.tolist()
        elif isinstance(sources, (list, tuple)):
            items = list(sources)
        else:
            raise ValueError(f"sources must be a vertex id, a sequence of vertex ids or (face, barycentric) "
                             f"pairs, got {type(sources).__name__}")
        if len(items) == 0:
            raise ValueError("empty source set: give at least one source vertex or point")
        verts, weights, expected = [], [], []
        fv = None
        P = np.asarray(mesh.positions)
        for item in items:
            if _is_int(item):
                v = int(item)
                if not 0 <= v < nv:
                    raise IndexOutOfRangeError(f"source vertex {v} is out of range (mesh has {nv} vertices)")
                verts.append(v)
                weights.append(1.0)
                expected.append(0.0)
            elif _is_point(item):
                f = int(item[0])
                if not 0 <= f < nf:
                    raise IndexOutOfRangeError(f"source face {f} is out of range (mesh has {nf} faces)")
                b = np.asarray(item[1], dtype=float)
                if not np.isfinite(b).all() or (b < -1e-12).any() or abs(b.sum() - 1.0) > 1e-9:
                    raise ValueError(f"barycentric coordinates {b.tolist()} of the source in face {f} must "
                                     "be in [0, 1] and sum to 1")
                b = np.clip(b, 0.0, None)
                b = b / b.sum()
                if fv is None:
                    fv = mesh.fv_indices()
                corners = fv[f, :3]
                point = b @ P[corners]
                verts.extend(int(c) for c in corners)
                weights.extend(b.tolist())
                expected.extend(np.linalg.norm(P[corners] - point, axis=1).tolist())
            else:
                raise ValueError(f"invalid source {item!r}: expected a vertex id or a (face, (b0, b1, b2)) pair")
        vertex = verts[0] if len(items) == 1 and _is_int(items[0]) else None
        return _Sources(np.array(verts, np.int64), np.array(weights), np.array(expected), repr(sources), vertex)

    def _rhs(self, parsed, order="C", out=None):
        """(V, k) heat right-hand sides (integrated Dirac deltas), in memory order ``order``.

        ``out``: a zero (V, k) array to write them into (see :meth:`_clear_rhs`).
        """
        B = np.zeros((self.mesh.n_vertices, len(parsed)), order=order) if out is None else out
        for j, s in enumerate(parsed):
            if s.vertex is not None:
                B[s.vertex, j] = 1.0
            else:
                np.add.at(B[:, j], s.verts, s.weights)
        return B

    @staticmethod
    def _clear_rhs(B, parsed):
        """Zero the entries :meth:`_rhs` set, leaving ``B`` all zero again."""
        for j, s in enumerate(parsed):
            B[s.verts, j] = 0.0

    # ------------------------------------------------------------------ the three steps
    def _sourced_components(self, parsed):
        """(C, k) bool: component c holds a source of field j."""
        S = np.zeros((self._n_components, len(parsed)), bool)
        for j, s in enumerate(parsed):
            S[self._labels[s.verts[s.weights > 0]], j] = True
        return S

    def _heat(self, parsed, scale=1, ws=None):
        """(V, k) heat at time ``scale * t`` for each source set.

        The right-hand sides are built here (finite, float64, in the memory
        order the backend takes without a copy), so they go to the
        factorization's ``_solve_real`` without the checks of its public
        ``solve``.  ``ws``: a :class:`_Workspace` holding the right-hand
        sides and the (first) solution.
        """
        names = self._heat_factor_names()
        order = self._factor(names[0], scale)._rhs_order
        k = len(parsed)
        B = self._rhs(parsed, order, None if ws is None else ws.array("rhs", k, order))
        if "heat_dirichlet" in names and self.boundary == "dirichlet":
            for s in parsed:
                on = self._boundary_mask[s.verts] | (s.weights <= 0)
                if on.all():
                    raise ValueError(
                        f"source {s.text} lies on the boundary, where boundary='dirichlet' fixes u = 0; "
                        "use boundary='average' or 'neumann'")
        U = None
        for name in names:
            fac = self._factor(name, scale)
            fixed = self._heat_fixed(name)
            Bi = B
            if fixed.any():
                Bi = B.copy(order="K")
                Bi[fixed] = 0.0
            if U is None and ws is not None:
                Ui = fac._solve_into(Bi, ws.array("heat", k, order))
            else:
                Ui = fac._solve_real(Bi)
            if U is None:
                U = Ui
            else:
                U += Ui
                U *= 0.5
        if ws is not None:
            self._clear_rhs(B, parsed)
        return U

    def _lost(self, U, parsed, u_min=None):
        """(V, k) bool: heat lost to underflow (|u| < 1e-318) where a source should reach."""
        if (U.min() if u_min is None else u_min) >= _LOST_HEAT:   # the usual case, no temporary
            return None
        sourced = self._sourced_components(parsed)
        exempt = self._isolated | (self._boundary_mask if self.boundary == "dirichlet" else False)
        lost = (np.abs(U) < _LOST_HEAT) & sourced[self._labels] & ~exempt[:, None]
        return lost if lost.any() else None

    def _directions(self, parsed, report, ws=None):
        """Steps 1-2 with the underflow fallback: X (2, F, k)."""
        U = self._heat(parsed, ws=ws)
        X = self._normalized_gradient(U, ws)
        u_min = U.min()
        if u_min < 0:                   # impossible with non-negative weights (M + tL is an M-matrix)
            lo, hi = U.min(axis=0), U.max(axis=0)
            report.negative_heat += [(float(lo[j] / hi[j]), parsed[j].text)
                                     for j in np.flatnonzero(lo < -_NEGATIVE_HEAT_TOLERANCE * hi)]
        lost = self._lost(U, parsed, u_min)
        if lost is not None:
            self._patch_underflow(X, lost, parsed, report)
        return X

    def _patch_underflow(self, X, lost, parsed, report):
        """Replace X on faces whose heat underflowed by X from the heat at 2t, 4t, ... (in place).

        Far from the source the heat of one backward Euler step falls below
        the smallest double (1e-308; subnormal values down to 1e-318 still
        carry 16 or more bits and are used as they are).  On the faces with a
        corner lost to underflow, ``grad u`` has no information, and setting
        X = 0 there (as libigl does) makes the distance wrong by up to 8e-3 of
        its maximum even when only 0.1% of the vertices underflow (measured:
        47k-vertex spot with u flushed to 0 below a threshold).  The heat at a
        longer time decays more slowly: X is taken from the heat at 2t on
        those faces (4t, 8t, ... where that underflows too), which changed the
        distance by at most 6e-3 of its maximum with 20% of the vertices
        flushed (mean error 0.776% instead of 0.757%).  Each longer time
        costs one more factorization, made once.
        """
        fv = self._operators()["faces"]
        cols = np.flatnonzero(lost.any(axis=0))
        sub = [parsed[j] for j in cols]
        faces = lost[:, cols][fv].any(axis=1)              # (F, kc): faces still to fix
        n_lost = lost.sum(axis=0)[cols]
        scale = 1
        while faces.any():
            scale *= 2
            if scale > 2 ** _MAX_DOUBLINGS:
                j = int(np.flatnonzero(faces.any(axis=0))[0])
                raise HeatUnderflowError(
                    f"heat method: u underflowed to 0 at {int(n_lost[j])} vertices for source {sub[j].text}, "
                    f"even at time {scale // 2} t (t = {self.t:.3g}, t_coef={self.t_coef:g}): "
                    f"use a larger t_coef (e.g. t_coef={scale * self.t_coef:g})")
            U2 = self._heat(sub, scale)
            X2 = self._normalized_gradient(U2)
            lost2 = self._lost(U2, sub)
            faces2 = lost2[fv].any(axis=1) if lost2 is not None else np.zeros_like(faces)
            fix = faces & ~faces2
            f_idx, c_idx = np.nonzero(fix)
            X[:, f_idx, cols[c_idx]] = X2[:, f_idx, c_idx]
            faces &= faces2
        report.underflow += [(int(n), p.text) for n, p in zip(n_lost, sub)]
        report.scale = max(report.scale, scale)

    def _normalized_gradient(self, U, ws=None):
        """X = -grad u / |grad u| per face, in the faces' in-plane frames: (2, F, k).

        Stable: where ``|grad u|^2`` would lose precision, underflow or
        overflow (outside [1e-200, 1e200], e.g. grad u ~ 1e-160 far from the
        source on a large mesh), the gradient is first divided by its largest
        absolute component, as libigl does.  The normalisation runs in
        blocks of faces so that its temporaries stay small and in cache; a
        block whose squared norms are all in range (two reductions tell) skips
        the per-entry test.
        """
        G = self._operators()["G"]
        nf, k = G.shape[0] // 2, U.shape[1]           # the mesh's faces, or the intrinsic triangles
        if k == 1:
            # one column (a single query): the same arithmetic as the blocks below in six numpy
            # calls instead of a dozen, without np.errstate; a query that finds the caches cold
            # pays for every call (spot: 0.39 ms cold vs 0.09 ms warm for the blocks)
            g = G @ U[:, 0]
            planes = g.reshape(2, nf)
            n2 = np.einsum("ij,ij->j", planes, planes)
            if n2.min() >= _SMALL_SQUARED_NORM and n2.max() <= 1.0 / _SMALL_SQUARED_NORM:   # (no NaN)
                np.sqrt(n2, out=n2)
                np.divide(-1.0, n2, out=n2)
                np.multiply(planes, n2, out=planes)
                return g.reshape(2, nf, 1)
            g = g.reshape(2, nf, 1)                    # tiny, huge or zero norms somewhere
        elif self._product("G").uses_mkl:
            if not U.flags.c_contiguous:               # PARDISO's Fortran-ordered solution (k > 1)
                U = _fortran_copy(U, out=None if ws is None else ws.array("heat_c", k), order="C")
            g = self._product("G").matmul(U, None if ws is None else ws.array("grad", k)).reshape(2, nf, k)
        else:
            g = (G @ U).reshape(2, nf, k)
        block = max(1024, _NORMALIZE_BLOCK // k)
        n2_buf = np.empty((min(block, nf), k))
        tmp_buf = np.empty_like(n2_buf)
        # (entries flagged small are overwritten below: their inf / nan products are harmless)
        with np.errstate(over="ignore", under="ignore", invalid="ignore", divide="ignore"):
            for a in range(0, nf, block):
                gb = g[:, a:a + block]
                n2, tmp = n2_buf[:gb.shape[1]], tmp_buf[:gb.shape[1]]
                np.multiply(gb[0], gb[0], out=n2)
                np.multiply(gb[1], gb[1], out=tmp)
                n2 += tmp
                # outside [1e-200, 1e200] (or NaN) the squares lose precision or under/overflow;
                # two reductions tell whether the block has any such entry (usually not)
                lo, hi = _SMALL_SQUARED_NORM, 1.0 / _SMALL_SQUARED_NORM
                small = None
                if not (n2.min() >= lo and n2.max() <= hi):
                    small = np.flatnonzero(~((n2 >= lo) & (n2 <= hi)))   # flat, in the (rows, k) planes
                np.sqrt(n2, out=n2)
                np.divide(-1.0, n2, out=n2)          # (inf or nan at the small entries, replaced below)
                if small is not None:
                    g0, g1 = gb[0].reshape(-1), gb[1].reshape(-1)           # views: gb[a] is contiguous
                    g0[small], g1[small] = _unit_rescaled_pair(g0[small], g1[small])   # already -g / |g|
                    n2.reshape(-1)[small] = 1.0
                np.multiply(gb, n2, out=gb)
        return g

    def _to_3d(self, X):
        """(F, 3) vectors from (2, F) in-plane components."""
        if self._frame is None:
            raise ValueError("with intrinsic_delaunay=True, X lives on the intrinsic triangles, not on the "
                             "mesh's faces: use intrinsic_delaunay=False to get it per mesh face")
        return X[0][:, None] * self._frame[0] + X[1][:, None] * self._frame[1]

    def _poisson(self, X, parsed, ws=None):
        """Solve L phi = -div(X)/2 per column, shift, inf on components without a source: (V, k)."""
        k, nf = X.shape[2], X.shape[1]
        ops = self._operators()
        fac = self._factor("poisson")
        if k > 1 and self._product("Dh").uses_mkl:
            b = self._product("Dh").matmul(X.reshape(-1, k), None if ws is None else ws.array("div", k))
            if fac._rhs_order == "F":
                b = _fortran_copy(b, out=None if ws is None else ws.array("div_f", k, "F"))
        elif k == 1:
            Dh = ops["Dh"] if nf < _CSR_DIVERGENCE_MAX_FACES else ops["Dh_csc"]
            b = (Dh @ X.reshape(-1))[:, None]
        else:
            b = ops["Dh_csc"] @ X.reshape(-1, k)
            if fac._rhs_order == "F":
                b = _fortran_copy(b, out=None if ws is None else ws.array("div_f", k, "F"))
        b[self._pin_ids] = 0.0
        # (b is finite: X is a unit or zero field, NaN only if the heat was, which a direct solve excludes)
        if ws is None:
            phi = fac._solve_real(b)
        else:
            phi = fac._solve_into(b, ws.array("phi", k, fac._rhs_order))
        # shift: one constant per (component, field) so that the mean of phi - expected over the
        # weighted source corners is 0
        labels = self._labels
        if self._n_components == 1 and all(s.vertex is not None for s in parsed):
            # one vertex per source set: the mean is phi there (weight 1, expected 0; the general
            # formula below gives the same value, exactly)
            phi -= phi[parsed[0].vertex, 0] if k == 1 else phi[[s.vertex for s in parsed], np.arange(k)]
            return phi
        shift = np.zeros((self._n_components, k))
        wsum = np.zeros((self._n_components, k))
        for j, s in enumerate(parsed):
            c = labels[s.verts]
            np.add.at(shift[:, j], c, s.weights * (phi[s.verts, j] - s.expected))
            np.add.at(wsum[:, j], c, s.weights)
        sourced = wsum > 0
        shift = np.where(sourced, shift / np.where(sourced, wsum, 1.0), 0.0)
        if self._n_components == 1:
            phi -= shift[0]
            return phi
        return np.where(sourced[labels], phi - shift[labels], np.inf)

    def _fields(self, parsed, report, ws=None):
        X = self._directions(parsed, report, ws)
        D = self._poisson(X, parsed, ws)
        self._check_result(D, parsed, report)
        return D

    def _check_result(self, D, parsed, report):
        """Warn when the distance goes far below 0: the heat step broke down (negative weights)."""
        if self._n_components == 1 and D.shape[1] == 1:
            lo, hi = D.min(), D.max()
            if not lo < -_NEGATIVE_TOLERANCE * max(hi, 0.0):       # the usual case, in two reductions
                return
            lo, hi = np.array([lo]), np.array([hi])
        elif self._n_components == 1:
            lo, hi = D.min(axis=0), D.max(axis=0)
        else:
            finite = np.isfinite(D)
            lo = np.where(finite, D, np.inf).min(axis=0)
            hi = np.where(finite, D, -np.inf).max(axis=0)
        bad = np.flatnonzero(lo < -_NEGATIVE_TOLERANCE * np.maximum(hi, 0.0))
        report.negative += [(float(lo[j]), float(hi[j]), parsed[j].text) for j in bad]

    # ------------------------------------------------------------------ public queries
    def distance(self, sources):
        """Geodesic distance from a source set to every vertex.

        Parameters
        ----------
        sources : int, sequence, or (face, barycentric) pair
            A vertex id, a sequence of vertex ids and/or ``(face, (b0, b1, b2))``
            points (see the class notes).  Several sources give the distance
            to the nearest one.

        Returns
        -------
        d : ndarray, shape (V,)
            Approximate geodesic distance, ~0 at the sources (exactly 0 for
            one vertex source), ``inf`` on components without a source.

        Raises
        ------
        IndexOutOfRangeError
            A source vertex or face id is out of range.
        ValueError
            Empty source set, bad barycentric coordinates, a source on the
            boundary with ``boundary="dirichlet"``.
        HeatUnderflowError
            ``u`` underflowed even at time ``1024 t``: use a larger ``t_coef``.

        Warns
        -----
        HeatUnderflowWarning
            ``u`` underflowed far from the sources and the longer-time
            fallback was used there.
        RuntimeWarning
            The distance goes far below 0 (the heat step broke down).
        """
        report = _Report(self)
        d = self._fields([self._parse(sources)], report)[:, 0]
        report.emit(1)
        return d

    def distances(self, list_of_sources):
        """Distance fields of many independent source sets at once.

        The heat and Poisson steps are solved for all source sets with one
        many-right-hand-side solve each, in equal batches of at most 32
        source sets (20 with cholespy, whose time per column grows beyond;
        fewer where the work arrays would pass about 256 MB), all batches
        sharing one set of work arrays.  100 sources cost 0.22-0.28x the
        time of 100 potpourri3d calls on 1.5k-187k vertices
        (``docs/benchmarks.md``).  The results equal separate
        :meth:`distance` calls up to rounding (about 1e-15 of the maximum:
        with MKL installed the batches' sparse products sum in another
        order).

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
        """
        if isinstance(list_of_sources, np.ndarray):
            list_of_sources = list_of_sources.tolist()
        if not isinstance(list_of_sources, (list, tuple)) or len(list_of_sources) == 0:
            raise ValueError("distances() needs a non-empty sequence of source sets")
        parsed = [self._parse(s) for s in list_of_sources]
        nv, nf = self.mesh.n_vertices, self.mesh.n_faces
        # (and at most what the backends solve best per column: cholespy 20, see linear.py)
        widest = min([_BATCH_MAX] + [self._factor(name)._best_columns for name in self._heat_factor_names()]
                     + [self._factor("poisson")._best_columns])
        batch = int(np.clip(_BATCH_BYTES // (8 * (3 * nf + 5 * nv)), min(_BATCH_MIN, widest), widest))
        # equal batches (100 sources: 4 x 25, not 3 x 32 + 4: a narrow last batch costs nearly a full one)
        n_batches = -(-len(parsed) // batch)
        batch = -(-len(parsed) // n_batches)
        out = np.empty((len(parsed), nv))
        report = _Report(self)
        # (measured: overlapping the next batch's heat solve with this batch's Poisson step on a
        # second thread, with PARDISO, which releases the GIL, gained nothing on 2 cores: 11.7k
        # vertices 90 vs 87 ms, 47k 440 vs 455 ms per 100 sources; the two contend for the cache)
        ws = _Workspace(nv, self._operators()["G"].shape[0], batch)
        for start in range(0, len(parsed), batch):
            self._store(out, start, self._fields(parsed[start:start + batch], report, ws))
        report.emit(len(parsed))
        return out

    @staticmethod
    def _store(out, start, fields):
        """out[start:start + k] = fields.T for (V, k) fields."""
        if fields.flags.c_contiguous:
            _fortran_copy(fields, out=out[start:start + fields.shape[1]].T)   # the transpose, in blocks
        else:
            out[start:start + fields.shape[1]] = fields.T

    def heat(self, sources):
        """The heat ``u`` of step 1, ``(M + t L) u = delta_sources`` (practical Q8/Q9).

        Returns
        -------
        u : ndarray, shape (V,)
            Positive on the components of the sources when the cotan weights
            are positive, 0 elsewhere; averaged over the Neumann and
            Dirichlet solutions for ``boundary="average"``.
        """
        return self._heat([self._parse(sources)])[:, 0]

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
            u = self.heat(sources)
            return _unit_rescaled(np.asarray(operators().gradient(self.mesh, u)).T).T
        report = _Report(self)
        X = self._directions([self._parse(sources)], report)
        report.emit(1)
        return self._to_3d(X[:, :, 0])

    def divergence_of_x(self, sources):
        """The practical's divergence ``div(X)_i = -sum_t X_t . (n_t x e_jk)`` (practical Q9).

        Returns
        -------
        div : ndarray, shape (V,)
            Positive at the sources (X diverges there), negative where
            fronts meet (the cut locus); sums to 0 over every component.
            Step 3 solves ``L phi = -div / 2``.
        """
        report = _Report(self)
        X = self._directions([self._parse(sources)], report)
        report.emit(1)
        return -2.0 * (self._operators()["Dh"] @ X.reshape(-1, 1))[:, 0]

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
        ``t_coef``, ``boundary``, ``backend``, ``mass`` of :class:`HeatGeodesics`.

    Returns
    -------
    d : ndarray, shape (V,)

    Notes
    -----
    Factors two or three sparse matrices each call: for several queries on
    the same mesh keep a :class:`HeatGeodesics` object.
    """
    return HeatGeodesics(mesh, **kwargs).distance(sources)
