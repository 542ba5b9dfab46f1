"""The fast machinery under :class:`halfedge.solvers.HeatGeodesics` (private module, public names).

:mod:`halfedge.solvers.heat` shows the heat method as its steps; this
module holds what makes them fast and robust, tested equal to the readable
reference :func:`halfedge.solvers.geodesics_in_heat`:

* :class:`HeatOperators`: ``L``, ``M``, the gradient ``G`` in an orthonormal
  frame of each face's plane (2F, V) and ``Dh = -div / 2 = G^T diag(area)``
  (V, 2F), with their products for one column (scipy) or a batch of columns
  (MKL's sparse BLAS when installed, :mod:`halfedge.solvers._mkl`), and the
  stable normalisation of ``grad u``;
* :func:`parse_sources`, :func:`heat_rhs`: source sets (vertex ids and
  points in faces) and their integrated Dirac deltas;
* :func:`lost_heat`, :func:`patch_underflow`: where the heat underflows to
  0, the direction field is taken from the heat at 2t, 4t, ...;
* :func:`shift_to_sources`: one constant per component and field, fit at
  the source corners or (:func:`one_ring_fit`) on the rings around them;
* :class:`Workspace`, :func:`batch_width`, :func:`store_fields`: the work
  arrays and batches of :meth:`HeatGeodesics.distances`;
* :class:`Report`: the warnings of one public call.

The measurements behind every constant here are in ``docs/heat-method.md``
and ``docs/design/solvers.md``.
"""

from __future__ import annotations

import numbers
import warnings

import numpy as np
import scipy.sparse as sp

from halfedge.errors import IndexOutOfRangeError

from ._mkl import SparseProduct

__all__ = [
    "HeatUnderflowWarning", "HeatUnderflowError", "HeatOperators", "mesh_operators", "intrinsic_operators",
    "decouple", "fortran_copy", "Workspace", "batch_width", "store_fields", "Sources", "parse_sources", "source_points", "face_points",
    "heat_rhs", "clear_rhs", "unit_rescaled", "lost_heat", "patch_underflow", "shift_to_sources",
    "vertex_fan", "cone_distance", "one_ring_fit", "ring_table", "vertex_ring_fit", "SHIFTS",
    "negative_heat", "negative_distance", "Report",
]

#: Right-hand-side columns per batch of ``distances()`` are chosen so that the (2F, k) and (V, k) work
#: arrays stay within about this many bytes ...
BATCH_BYTES = 256 * 2**20
#: ... with at least BATCH_MIN columns (a many-right-hand-side solve costs much less per column than
#: one column at a time) and at most BATCH_MAX (wider batches no longer stay in cache).
BATCH_MIN, BATCH_MAX = 16, 32

#: ``|grad u|^2`` outside [SMALL_SQUARED_NORM, 1 / SMALL_SQUARED_NORM] loses precision, underflows or
#: overflows: such gradients are rescaled before their norm is taken.
SMALL_SQUARED_NORM = 1e-200
#: Entries (faces x columns) per block of the normalisation: its temporaries stay in cache.
NORMALIZE_BLOCK = 65536
#: A one-column divergence uses the CSR ``Dh`` below this many faces (X then fits in cache), the CSC
#: ``Dh`` above (it reads X in order).
CSR_DIVERGENCE_MAX_FACES = 65536

#: ``|u|`` below this is 0 or subnormal with fewer than 16 significant bits: lost to underflow.
LOST_HEAT = 1e-318
#: The underflow fallback tries the heat at 2t, 4t, ..., 2**MAX_DOUBLINGS t.
MAX_DOUBLINGS = 10

#: How the distance's constant is fixed: 0 at the source corners (the practical's), or fit on the
#: one rings around them (:func:`one_ring_fit`).
SHIFTS = ("source", "one_ring")

#: Warn when min(d) < -NEGATIVE_TOLERANCE * max(d): far more than the method's own error near a source.
NEGATIVE_TOLERANCE = 0.05
#: Warn when min(u) < -NEGATIVE_HEAT_TOLERANCE * max(u): the heat step oscillates (negative cotan
#: weights) and the distance is unreliable; tiny negative values are harmless.
NEGATIVE_HEAT_TOLERANCE = 5e-3


class HeatUnderflowWarning(RuntimeWarning):
    """The heat ``u`` underflowed to 0 far from the sources; the fallback was used.

    The heat of one backward Euler step decays exponentially with the
    distance (like ``exp(-d / sqrt(t))``), so on a large mesh with a small
    ``t`` it falls below the smallest double and its gradient is lost
    there.  On those faces the direction field is then taken from the heat
    at time 2t (4t, ... if needed); the distance stays accurate
    (docs/heat-method.md), but a larger ``t_coef`` avoids the extra
    factorization.
    """


class HeatUnderflowError(ArithmeticError):
    """The heat underflowed even at time ``2**10 t``: ``t_coef`` is far too small."""


# ------------------------------------------------------------------------------ operators

def decouple(A, fixed):
    """A with the rows and columns of ``fixed`` replaced by (scaled) identity rows.

    For a right-hand side that is 0 on ``fixed`` the solution is 0 there and
    the free rows solve ``A_ff x_f = b_f``: the same as eliminating the
    fixed rows and columns (Dirichlet value 0), without gathering the free
    rows at every solve.  The identity entries get the mean diagonal of the
    free block, so that pivot-based checks see no scale change.

    Parameters
    ----------
    A : sparse matrix, shape (n, n)
    fixed : ndarray of bool, shape (n,)

    Returns
    -------
    scipy.sparse.csr_matrix, shape (n, n)
        A new matrix (``A`` itself, as CSR, when nothing is fixed).  Where
        every fixed row has its diagonal entry, the pattern of ``A`` is kept
        (the decoupled entries are explicit zeros), so that systems built
        from one matrix share a pattern (:func:`~halfedge.solvers.factorize_shared`).
    """
    A = A if sp.isspmatrix_csr(A) else sp.csr_matrix(A)      # (a new CSR object costs ~25 us on small meshes)
    if not fixed.any():
        return A
    n = A.shape[0]
    rows = np.repeat(np.arange(n), np.diff(A.indptr))
    d = A.diagonal()
    scale = float(d[~fixed].mean()) if (~fixed).any() else 1.0
    on_diagonal = rows == A.indices
    if np.count_nonzero(on_diagonal & fixed[rows]) == np.count_nonzero(fixed):
        data = A.data.copy()
        data[fixed[rows] | fixed[A.indices]] = 0.0
        data[on_diagonal & fixed[rows]] = scale
        return sp.csr_matrix((data, A.indices.copy(), A.indptr.copy()), shape=A.shape)
    keep = ~(fixed[rows] | fixed[A.indices])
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


def heat_system(L, M, t):
    """``M + t L`` as CSR on the pattern of ``L`` (explicit zeros kept) when ``L`` has every diagonal entry.

    scipy's sum drops the entries that come out exactly 0 (a cotan weight
    of a right angle), which would give the heat system another pattern
    than the Poisson system ``L`` and cost PARDISO a second analysis.
    ``M`` is diagonal.
    """
    L = L if sp.isspmatrix_csr(L) else sp.csr_matrix(L)
    n = L.shape[0]
    rows = np.repeat(np.arange(n), np.diff(L.indptr))
    on_diagonal = np.flatnonzero(rows == L.indices)
    if on_diagonal.size != n or not L.has_canonical_format:
        return (M + t * L).tocsr()
    data = t * L.data
    data[on_diagonal] += M.diagonal()
    return sp.csr_matrix((data, L.indices, L.indptr), shape=L.shape)


def face_frames(P, fv, normals):
    """(2, F, 3): orthonormal in-plane axes e1 = unit(p1 - p0), e2 = n x e1 of every face."""
    e1 = P[fv[:, 1]] - P[fv[:, 0]]
    e1 /= np.linalg.norm(e1, axis=1, keepdims=True)
    e2 = np.cross(normals, e1)
    e2 /= np.linalg.norm(e2, axis=1, keepdims=True)
    return np.stack([e1, e2])


def in_plane_gradient(G3, frame):
    """(2F, V) in-plane gradient from the (3F, V) one (rows 3 f + c): row a F + f = e_a(f) . grad.

    When the three rows of every face share their columns (the face's
    corners, as ``gradient_matrix`` and ``polygon_gradient_matrix`` build
    them), the products are formed entry by entry; otherwise by a sparse
    product.
    """
    nf = frame.shape[1]
    counts = np.diff(G3.indptr)
    if G3.shape[0] == 3 * nf and G3.has_canonical_format:
        d = counts[0::3]
        if np.array_equal(d, counts[1::3]) and np.array_equal(d, counts[2::3]):
            start = G3.indptr[0:-1:3]                              # first entry of each face's row 3 f
            face = np.repeat(np.arange(nf), d)
            first = np.arange(d.sum()) + np.repeat(start - (np.cumsum(d) - d), d)   # entries of the rows 3 f
            idx, step = G3.indices, d[face]
            if np.array_equal(idx[first], idx[first + step]) and np.array_equal(idx[first], idx[first + 2 * step]):
                data = G3.data
                x, y, z = data[first], data[first + step], data[first + 2 * step]
                data2 = np.concatenate([frame[a, face, 0] * x + frame[a, face, 1] * y + frame[a, face, 2] * z
                                        for a in (0, 1)])
                indptr = np.zeros(2 * nf + 1, dtype=np.int64)
                np.cumsum(np.tile(d, 2), out=indptr[1:])
                return sp.csr_matrix((data2, np.tile(idx[first], 2), indptr), shape=(2 * nf, G3.shape[1]))
    rows = np.repeat(np.arange(2 * nf), 3)
    cols = (3 * np.arange(nf)[None, :, None] + np.arange(3)[None, None, :]).repeat(2, axis=0).ravel()
    B = sp.csr_matrix((frame.ravel(), (rows, cols)), shape=(2 * nf, 3 * nf))
    return (B @ G3).tocsr()


def mesh_operators(mesh, mass):
    """:class:`HeatOperators` of the mesh's own triangles (the practical's operators).

    The gradient is kept in an orthonormal frame (e1, e2) of each face's
    plane: ``grad u`` is tangent, so its two in-plane components carry it
    exactly, and the gradient, the normalisation and the divergence cost
    2/3 of the work in 3-D.  The practical's divergence is
    ``D = -2 G3^T diag(area)`` (``grad phi_i = n x e_jk / (2 area)``), so the
    Poisson right-hand side ``-div(X) / 2`` is ``G^T diag(area) X``: a
    transpose of ``G``, cheaper than assembling ``divergence_matrix`` (the
    tests check that it equals ``-D / 2``).
    """
    import halfedge.operators as ops
    L = sp.csr_matrix(ops.cotan_laplacian(mesh))
    M = sp.csr_matrix(ops.mass_matrix(mesh, kind=mass))
    frame = face_frames(np.asarray(mesh.positions), mesh.fv_indices(),
                        np.asarray(ops.face_normals(mesh), dtype=float))
    G = in_plane_gradient(sp.csr_matrix(ops.gradient_matrix(mesh)), frame)
    area = np.tile(np.asarray(ops.face_areas(mesh), dtype=float), 2)
    Dh = G.T.tocsr()
    Dh.data *= area[Dh.indices]
    return HeatOperators(L, M, G, Dh, np.asarray(mesh.fv_indices()), frame)


def polygon_operators(mesh, mass, stabilization):
    """:class:`HeatOperators` of a polygon mesh: de Goes, Butts and Desbrun's (2020) operators.

    ``L`` is :func:`halfedge.operators.polygon_laplacian` (with its
    ``stabilization``), ``M`` the lumped :func:`~halfedge.operators.polygon_mass_matrix`
    (the barycentric mass on triangles), ``G`` the polygon gradient in an
    orthonormal frame of each face's best-fit plane (the gradient is tangent
    to it, so two components carry it exactly) and ``Dh = G^T diag(area)``,
    which is ``-div / 2`` for the polygon divergence ``D = -2 G^T A``. As in
    geometry-central's ``PolygonMeshHeatSolver`` the Poisson step solves with
    the stabilized ``L`` against the divergence of the unit field. ``L``,
    ``M`` and ``G`` are the operators' cached matrices (read-only buffers). ``faces``
    holds each face's corners, padded with its first corner (not -1), so
    that a face's corners index vertex arrays directly.
    """
    import halfedge.operators as ops
    ops.polygon.check_polygon_mass(mass, "HeatGeodesics")
    L = ops.polygon_laplacian(mesh, stabilization=stabilization)
    M = ops.polygon_mass_matrix(mesh)
    G = ops.polygon_in_plane_gradient_matrix(mesh)           # (2F, V) in the frames below
    frame = ops.polygon_face_frames(mesh)
    area = np.tile(ops.polygon_areas(mesh), 2)
    # G^T diag(area) as CSC on G's own arrays: no conversion (its products sum as the CSR one's)
    Dh = sp.csc_matrix((G.data * np.repeat(area, np.diff(G.indptr)), G.indices, G.indptr),
                       shape=(G.shape[1], G.shape[0]))
    fv = np.asarray(mesh.fv_indices())
    faces = np.where(fv >= 0, fv, fv[:, :1])
    return HeatOperators(L, M, G, Dh, faces, frame)


def intrinsic_operators(idt, mass):
    """:class:`HeatOperators` of an intrinsic triangulation, from edge lengths only.

    On a mesh with boundary the triangulation is that of the tufted cover
    (mesh and mirror image glued along the boundary), folded back onto the
    mesh's vertices, so that boundary edges get non-negative weights too
    (Sharp and Crane 2020; what potpourri3d's robust mode solves).  Its
    faces are not the mesh's, so the gradient lives in the 2D frame of each
    intrinsic triangle (:func:`halfedge.operators.intrinsic.face_layouts_from_lengths`)
    and there is no frame to map X back onto the mesh's faces.  Of each
    mirror pair of triangles only one is kept, counted twice: the same
    folded fields for half the work.
    """
    from halfedge.operators.intrinsic import face_layouts_from_lengths
    layout = face_layouts_from_lengths(idt.lengths)
    area = np.tile(0.5 * layout[:, 1, 0] * layout[:, 2, 1], 2)
    G = idt.gradient_matrix()                                   # (2F', V)
    faces = idt.faces if idt.cover_vertex_of is None else idt.cover_vertex_of[idt.faces]
    weight = area if idt.cover_vertex_of is None else 0.5 * area   # L = G^T diag(A) G / 2 on a cover
    multiplicity = idt.mirror_multiplicity()
    if multiplicity is not None:
        kept = np.flatnonzero(multiplicity)
        rows = np.concatenate([kept, kept + idt.faces.shape[0]])
        G, weight, faces = G[rows], np.tile(multiplicity[kept], 2) * weight[rows], faces[kept]
    Dh = G.T.tocsr()
    Dh.data *= weight[Dh.indices]
    return HeatOperators(idt.laplacian(), idt.mass_matrix(mass), G, Dh, faces, None)


class HeatOperators:
    """The matrices of the heat method and their products with one or many columns.

    Attributes
    ----------
    L, M : scipy.sparse.csr_matrix, shape (V, V)
        Cotan Laplacian (positive semi-definite) and lumped mass matrix.
    G : scipy.sparse.csr_matrix, shape (2F, V)
        In-plane gradient: row ``a F + f`` is component ``a`` on face ``f``.
    Dh, Dh_csc : sparse matrix, shape (V, 2F)
        ``-div / 2 = G^T diag(area)`` as CSR and CSC (the same products,
        summed in the same order); the one not given is made on first use.
    faces : ndarray, shape (F, 3), or (F, kmax) on a polygon mesh
        The vertices of each face of ``G``'s rows (a polygon padded with its first vertex).
    frame : ndarray, shape (2, F, 3), or None
        The in-plane axes of the mesh's faces (None on an intrinsic
        triangulation, whose triangles are not the mesh's).
    """

    def __init__(self, L, M, G, Dh, faces, frame):
        self.L, self.M, self.G, self.faces, self.frame = L, M, G, faces, frame
        self._Dh_csr, self._Dh_csc = (Dh, None) if Dh.format == "csr" else (None, Dh.tocsc())
        self.n_faces = G.shape[0] // 2
        self._products = {}

    @property
    def Dh(self):
        """``Dh`` as CSR (made from the CSC one on first use when only that was given)."""
        if self._Dh_csr is None:
            self._Dh_csr = self._Dh_csc.tocsr()
        return self._Dh_csr

    @property
    def Dh_csc(self):
        """``Dh`` as CSC, made on first use (not every query needs it).

        Column by column, for many columns or a large X: the product then
        reads X (2F, k) in order and scatters into the much smaller (V, k)
        result.
        """
        if self._Dh_csc is None:
            self._Dh_csc = self.Dh.tocsc()
        return self._Dh_csc

    def product(self, name):
        """:class:`~halfedge.solvers._mkl.SparseProduct` of ``"G"`` or ``"Dh"`` for batches, made once."""
        prod = self._products.get(name)
        if prod is None:
            prod = self._products[name] = SparseProduct(getattr(self, name), expected_columns=BATCH_MAX)
        return prod

    def normalized_gradient(self, U, ws=None):
        """X = -grad u / |grad u| per face, in the faces' in-plane frames: (2, F, k).

        Stable: where ``|grad u|^2`` would lose precision, underflow or
        overflow (outside [1e-200, 1e200], e.g. grad u ~ 1e-160 far from the
        source on a large mesh), the gradient is first divided by its
        largest absolute component, as libigl does.  Faces where ``grad u``
        is exactly 0 get ``X = 0``.

        Parameters
        ----------
        U : ndarray, shape (V, k)
            Heat, any memory order (not modified).
        ws : Workspace, optional
            Work arrays for the gradient of a batch.
        """
        nf, k = self.n_faces, U.shape[1]
        if k == 1:
            g = self.G @ U[:, 0]
            if normalize_one_column(g.reshape(2, nf)):
                return g.reshape(2, nf, 1)
            g = g.reshape(2, nf, 1)                    # tiny, huge or zero norms somewhere
        elif self.product("G").uses_mkl:
            if not U.flags.c_contiguous:               # PARDISO's Fortran-ordered solution (k > 1)
                U = fortran_copy(U, out=None if ws is None else ws.array("heat_c", k), order="C")
            g = self.product("G").matmul(U, None if ws is None else ws.array("grad", k)).reshape(2, nf, k)
        else:
            g = (self.G @ U).reshape(2, nf, k)
        normalize_blocks(g)
        return g

    def half_divergence(self, X, order, ws=None):
        """``-div(X) / 2 = Dh X`` for X (2, F, k): (V, k) in memory order ``order`` ("C" or "F")."""
        k = X.shape[2]
        if k > 1 and self.product("Dh").uses_mkl:
            b = self.product("Dh").matmul(X.reshape(-1, k), None if ws is None else ws.array("div", k))
        elif k == 1:
            small = self.n_faces < CSR_DIVERGENCE_MAX_FACES and self._Dh_csr is not None
            Dh = self._Dh_csr if small else self.Dh_csc
            return (Dh @ X.reshape(-1))[:, None]       # (V, 1): in both orders
        else:
            b = self.Dh_csc @ X.reshape(-1, k)
        if order == "F":
            b = fortran_copy(b, out=None if ws is None else ws.array("div_f", k, "F"))
        return b

    def to_3d(self, X):
        """(F, 3) vectors from (2, F) in-plane components on the mesh's faces."""
        if self.frame is None:
            raise ValueError("with intrinsic_delaunay=True, X lives on the intrinsic triangles, not on the "
                             "mesh's faces: use intrinsic_delaunay=False to get it per mesh face")
        return X[0][:, None] * self.frame[0] + X[1][:, None] * self.frame[1]


def normalize_one_column(planes):
    """Normalise the (2, F) gradient of one column in place to ``-g / |g|``; False if a norm is out of range.

    The same arithmetic as :func:`normalize_blocks` in fewer numpy calls
    (one query pays for every call with cold caches).  Nothing is written
    when it returns False.
    """
    n2 = np.einsum("ij,ij->j", planes, planes)
    if not (n2.min() >= SMALL_SQUARED_NORM and n2.max() <= 1.0 / SMALL_SQUARED_NORM):   # (or NaN)
        return False
    np.sqrt(n2, out=n2)
    np.divide(-1.0, n2, out=n2)
    np.multiply(planes, n2, out=planes)
    return True


def normalize_blocks(g):
    """Normalise the (2, F, k) gradients ``g`` in place to ``-g / |g|``, in blocks of faces.

    A block whose squared norms are all in range (two reductions tell)
    skips the per-entry test; out-of-range entries go through
    :func:`unit_rescaled_pair`.
    """
    nf, k = g.shape[1], g.shape[2]
    block = max(1024, NORMALIZE_BLOCK // k)
    n2_buf = np.empty((min(block, nf), k))
    tmp_buf = np.empty_like(n2_buf)
    lo, hi = SMALL_SQUARED_NORM, 1.0 / SMALL_SQUARED_NORM
    # (entries flagged small are overwritten below: their inf / nan products are harmless)
    with np.errstate(over="ignore", under="ignore", invalid="ignore", divide="ignore"):
        for a in range(0, nf, block):
            gb = g[:, a:a + block]
            n2, tmp = n2_buf[:gb.shape[1]], tmp_buf[:gb.shape[1]]
            np.multiply(gb[0], gb[0], out=n2)
            np.multiply(gb[1], gb[1], out=tmp)
            n2 += tmp
            small = None
            if not (n2.min() >= lo and n2.max() <= hi):
                small = np.flatnonzero(~((n2 >= lo) & (n2 <= hi)))   # flat, in the (rows, k) planes
            np.sqrt(n2, out=n2)
            np.divide(-1.0, n2, out=n2)          # (inf or nan at the small entries, replaced below)
            if small is not None:
                g0, g1 = gb[0].reshape(-1), gb[1].reshape(-1)           # views: gb[a] is contiguous
                g0[small], g1[small] = unit_rescaled_pair(g0[small], g1[small])   # already -g / |g|
                n2.reshape(-1)[small] = 1.0
            np.multiply(gb, n2, out=gb)


def unit_rescaled(g):
    """-g / |g| for a (d, n) array of tiny or huge vectors: divide by the largest component first."""
    ma = np.abs(g).max(axis=0)
    ma[ma == 0] = 1.0
    g = g / ma
    nrm = np.sqrt((g * g).sum(axis=0))
    nrm[nrm == 0] = 1.0          # grad u == 0 exactly: X = 0 there
    return g / -nrm


def unit_rescaled_pair(g0, g1):
    """:func:`unit_rescaled` of 2-D vectors given as two (n,) component arrays (same arithmetic)."""
    ma = np.maximum(np.abs(g0), np.abs(g1))
    ma[ma == 0] = 1.0
    g0 = g0 / ma
    g1 = g1 / ma
    nrm = np.sqrt(g0 * g0 + g1 * g1)
    nrm[nrm == 0] = 1.0
    nrm = -nrm
    return g0 / nrm, g1 / nrm


# ------------------------------------------------------------------------------ batches

def fortran_copy(a, rows=256, out=None, order="F"):
    """A Fortran-ordered copy of the C-ordered (n, k) array ``a``, a block of rows at a time.

    ``np.asfortranarray`` transposes the whole array in one strided pass,
    much slower on tall arrays than blocks of rows that stay in cache.
    ``out``: an (n, k) Fortran-ordered destination (e.g. the transpose of a
    C-ordered (k, n) block) instead of a new array; the same blocks copy a
    Fortran-ordered ``a`` into a C-ordered ``out`` (or a new one with
    ``order="C"``).
    """
    if out is None:
        out = np.empty(a.shape, order=order)
    for i in range(0, a.shape[0], rows):
        out[i:i + rows] = a[i:i + rows]
    return out


class Workspace:
    """Work arrays of :meth:`HeatGeodesics.distances`, reused by every batch of one call.

    A fresh (V, k) or (2F, k) array per step and batch would pay for the
    first touch of its fresh pages every time.  Each array here is flat,
    sized for the largest batch; a batch of k columns uses its first
    ``rows * k`` entries, contiguous in the order the consumer wants.  The
    right-hand-side array is kept zero between batches: only the source
    entries are set, then cleared (:func:`clear_rhs`).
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


def batch_width(n_sets, n_vertices, n_faces, best_columns):
    """Columns per batch for ``n_sets`` source sets: equal batches within the limits above.

    At most :data:`BATCH_MAX` and the narrowest ``best_columns`` of the
    factorizations used, at least :data:`BATCH_MIN` (unless that is wider),
    fewer where the work arrays would pass :data:`BATCH_BYTES`; then evened
    out (100 sets: 4 x 25, not 3 x 32 + 4: a narrow last batch costs nearly
    a full one).
    """
    widest = min(BATCH_MAX, best_columns)
    batch = int(np.clip(BATCH_BYTES // (8 * (3 * n_faces + 5 * n_vertices)), min(BATCH_MIN, widest), widest))
    n_batches = -(-n_sets // batch)
    return -(-n_sets // n_batches)


def store_fields(out, start, fields):
    """``out[start:start + k] = fields.T`` for (V, k) fields (the transpose in cache-sized blocks)."""
    if fields.flags.c_contiguous:
        fortran_copy(fields, out=out[start:start + fields.shape[1]].T)
    else:
        out[start:start + fields.shape[1]] = fields.T


# ------------------------------------------------------------------------------ sources

class Sources:
    """Parsed source set: corner vertices with weights, and expected distances for the shift."""

    __slots__ = ("verts", "weights", "expected", "text", "vertex", "fit")

    def __init__(self, verts, weights, expected, text, vertex=None, fit=None):
        self.verts = verts          # (n,) int64 vertex ids (three per point source)
        self.weights = weights      # (n,) float heat injected at each (barycentric coordinates)
        self.expected = expected    # (n,) exact distance from the source point to that vertex
        self.text = text
        # the vertex id when the set is that one vertex (weight 1, expected distance 0): the
        # right-hand side is a unit column and the shift is phi at that vertex (the fast paths)
        self.vertex = vertex
        # (verts, weights, expected) the shift is fit on instead of the corners: one_ring_fit
        self.fit = fit


# weights and expected distances of a one-vertex source set, shared by all of them (read-only)
_ONE = np.ones(1)
_ZERO = np.zeros(1)
_ONE.flags.writeable = _ZERO.flags.writeable = False


def _is_int(x):
    return isinstance(x, (numbers.Integral, np.integer)) and not isinstance(x, (bool, np.bool_))


def _is_real(x):
    return isinstance(x, (numbers.Real, np.floating)) and not isinstance(x, (bool, np.bool_))


def _is_point(x):
    """A (face, barycentric) pair: a 2-sequence whose second item is a 3-sequence."""
    if isinstance(x, (tuple, list)) and len(x) == 2 and _is_int(x[0]):
        b = x[1]
        if isinstance(b, np.ndarray):
            return b.ndim == 1 and b.size == 3
        # (not np.ndim: a sequence such as [40, (30, (0.2, 0.3, 0.5))] is ragged, and numpy raises on it)
        return isinstance(b, (tuple, list)) and len(b) == 3 and all(_is_real(c) for c in b)
    return False


def _is_edge_point(x):
    """An (edge, t) pair: a 2-tuple of an integer edge id and a non-integer real number t.

    Only a *tuple* whose second item is a float is an edge point: ``[3, 5]`` and
    ``(3, 5)`` stay two vertex ids, ``(3, 0.5)`` and ``(3, 1.0)`` are points on edge 3.
    """
    return (isinstance(x, tuple) and len(x) == 2 and _is_int(x[0]) and _is_real(x[1])
            and not _is_int(x[1]))


def _source_vertex(v, nv):
    v = int(v)
    if not 0 <= v < nv:
        raise IndexOutOfRangeError(f"source vertex {v} is out of range (mesh has {nv} vertices)")
    return v


def _point_corners(mesh, item):
    """(corners, barycentric weights, distances from the point to the corners) of a (face, b) source."""
    nf = mesh.n_faces
    f = int(item[0])
    if not 0 <= f < nf:
        raise IndexOutOfRangeError(f"source face {f} is out of range (mesh has {nf} faces)")
    b = np.asarray(item[1], dtype=float)
    if not np.isfinite(b).all() or (b < -1e-12).any() or abs(b.sum() - 1.0) > 1e-9:
        raise ValueError(f"barycentric coordinates {b.tolist()} of the source in face {f} must "
                         "be in [0, 1] and sum to 1")
    b = np.clip(b, 0.0, None)
    b = b / b.sum()
    if not mesh.is_triangle_mesh() and int(mesh.face_sizes()[f]) != 3:
        raise ValueError(f"source face {f} has {int(mesh.face_sizes()[f])} vertices: a (face, (b0, b1, b2)) "
                         "point needs a triangle; on a polygon face give a vertex or an (edge, t) point")
    corners = mesh.fv_indices()[f, :3]
    P = np.asarray(mesh.positions)[corners]
    return corners, b, np.linalg.norm(P - b @ P, axis=1)


def _edge_point_ends(mesh, item):
    """(ends, weights (1 - t, t), distances from the point to the ends) of an (edge, t) source.

    The point is ``(1 - t) p0 + t p1`` for ``(v0, v1) = mesh.edge_vertices(edge)``, the
    convention of :meth:`SurfaceMesh.split_edge`: ``t = 0`` is ``v0``, ``t = 1`` is ``v1``.
    Its heat goes to the two ends with the weights of linear interpolation along the edge,
    which is the barycentric rule of a face point on that edge (with the third weight 0).
    """
    ne = mesh.n_edges
    e = int(item[0])
    if not 0 <= e < ne:
        raise IndexOutOfRangeError(f"source edge {e} is out of range (mesh has {ne} edges)")
    t = float(item[1])
    if not (np.isfinite(t) and 0.0 <= t <= 1.0):
        raise ValueError(f"the position t = {t} of the source on edge {e} must be in [0, 1]")
    ends = np.asarray(mesh.ev_indices()[e], dtype=np.int64)
    length = float(np.linalg.norm(np.subtract(*np.asarray(mesh.positions)[ends[::-1]])))
    return ends, np.array([1.0 - t, t]), np.array([t * length, (1.0 - t) * length])


def parse_sources(mesh, sources):
    """A :class:`Sources` from a vertex id, a sequence of ids and/or points on edges and in faces.

    A point on an edge is an ``(edge, t)`` tuple with a float ``t`` in [0, 1]
    (``(1 - t) p0 + t p1`` along ``mesh.edge_vertices(edge)``); a point in a
    face is ``(face, (b0, b1, b2))``; a sequence may mix them with vertex ids.

    Raises
    ------
    IndexOutOfRangeError
        A vertex, edge or face id out of range (the message names it).
    ValueError
        An empty set, a vertex id given twice (its heat would count twice and
        bias the distance of a multi-source set), bad barycentric coordinates,
        ``t`` outside [0, 1], or an item of another type.
    """
    nv = mesh.n_vertices
    if _is_int(sources):                       # the common case, without the generic machinery
        v = int(sources)
        if not 0 <= v < nv:
            raise IndexOutOfRangeError(f"source vertex {v} is out of range (mesh has {nv} vertices)")
        return Sources(np.array([v], np.int64), _ONE, _ZERO, repr(sources), v)
    if _is_point(sources) or _is_edge_point(sources):
        items = [sources]
    elif isinstance(sources, np.ndarray):
        if sources.ndim != 1 or not np.issubdtype(sources.dtype, np.integer):
            raise ValueError("a source array must be a 1-D array of vertex ids, got "
                             f"shape {sources.shape} dtype {sources.dtype}")
        items = sources.tolist()
    elif isinstance(sources, (list, tuple)):
        items = list(sources)
    else:
        raise ValueError(f"sources must be a vertex id, a sequence of vertex ids, (edge, t) or "
                         f"(face, barycentric) points, got {type(sources).__name__}")
    if len(items) == 0:
        raise ValueError("empty source set: give at least one source vertex or point")
    _check_repeated_vertices(items)
    verts, weights, expected = [], [], []
    for item in items:
        if _is_int(item):
            verts.append(_source_vertex(item, nv))
            weights.append(1.0)
            expected.append(0.0)
            continue
        if _is_point(item):
            corners, b, dist = _point_corners(mesh, item)
        elif _is_edge_point(item):
            corners, b, dist = _edge_point_ends(mesh, item)
        else:
            raise ValueError(f"invalid source {item!r}: expected a vertex id, an (edge, t) pair with a float t "
                             "or a (face, (b0, b1, b2)) pair")
        verts.extend(int(c) for c in corners)
        weights.extend(b.tolist())
        expected.extend(dist.tolist())
    vertex = verts[0] if len(items) == 1 and _is_int(items[0]) else None
    return Sources(np.array(verts, np.int64), np.array(weights), np.array(expected), repr(sources), vertex)


# ------------------------------------------------------------------------------ the one-ring fit

def vertex_fan(mesh, positions, v):
    """The fan of vertex ``v`` by circulation: its ring and the ring's polar coordinates on the cone of ``v``.

    Walks ``mesh.outgoing_halfedges(v)`` (counter-clockwise; on the boundary
    from the interior halfedge along one boundary edge to the outgoing
    boundary halfedge). The angle coordinate of each outgoing halfedge is the
    sum of the corner angles at ``v`` before it, so the fan laid out flat is
    the cone of ``v``: ``(r, theta)`` polar coordinates in which every face of
    the fan is its own triangle, unbent.

    Returns
    -------
    halfedges : (n,) int64 array
        The outgoing halfedges, in order.
    tips : (n,) int64 array
        The ring vertices (their tips).
    lengths : (n,) float array
        The edge lengths ``|p_tip - p_v|``: the exact distances on the surface.
    theta : (n,) float array
        The angle coordinate of each halfedge, ``theta[0] = 0``.
    total : float or None
        The angle sum of ``v`` (the cone's angle) when the fan is closed,
        None for a boundary vertex (the fan is open and nothing wraps).
    """
    hs = np.fromiter(mesh.outgoing_halfedges(v), np.int64)
    tips = np.fromiter(mesh.adjacent_vertices(v), np.int64, hs.size)     # the same walk: tip of each
    edges = positions[tips] - positions[v]
    lengths = np.sqrt(np.einsum("ij,ij->i", edges, edges))
    nxt = np.roll(edges, -1, axis=0)                 # the corner of face(h_i) lies between h_i and h_(i+1)
    corner = np.arctan2(np.linalg.norm(np.cross(edges, nxt), axis=1), np.einsum("ij,ij->i", edges, nxt))
    closed = hs.size > 0 and mesh.face(int(hs[-1])) >= 0
    theta = np.concatenate([[0.0], np.cumsum(corner[:-1])]) if hs.size else np.zeros(0)
    return hs, tips, lengths, theta, (float(corner.sum()) if closed else None)


def cone_distance(r, theta_p, lengths, theta, total):
    """Distances from the point ``(r, theta_p)`` to the points ``(lengths, theta)`` on the cone of a vertex.

    The straight segment in the unrolled fan when the angle between them is
    below pi (the shorter way round on a closed fan), else the path through
    the apex, ``r + length``: the exact geodesic distance on the cone.
    """
    delta = np.abs(theta - theta_p)
    if total is not None:
        delta = np.minimum(delta, total - delta)
    straight = np.sqrt(np.maximum(r * r + lengths * lengths - 2.0 * r * lengths * np.cos(delta), 0.0))
    return np.where(delta < np.pi, straight, r + lengths)


def _fan_entries(mesh, P, k, weight, r=0.0, toward=None, in_face=None, point=None):
    """(ring vertices, expected distances, weights) of corner ``k`` for a source point near it.

    The point is at distance ``r`` from ``k``: along the halfedge to ``toward``
    (an edge point), inside face ``in_face`` at ``point`` (a face point), or
    at ``k`` itself (``r = 0``, a vertex source).
    """
    hs, tips, lengths, theta, total = vertex_fan(mesh, P, k)
    if tips.size == 0:
        return tips, lengths, lengths
    if r == 0.0:
        expected = lengths
    else:
        if toward is not None:
            theta_p = theta[np.flatnonzero(tips == toward)[0]]
        else:
            i = next(i for i, h in enumerate(hs) if mesh.face(int(h)) == in_face)
            a, b = P[tips[i]] - P[k], point - P[k]
            theta_p = theta[i] + np.arctan2(np.linalg.norm(np.cross(a, b)), a @ b)
        expected = cone_distance(r, theta_p, lengths, theta, total)
    return tips, expected, np.full(tips.size, weight / tips.size)


def ring_table(mesh):
    """Every vertex's one ring at once, for :func:`vertex_ring_fit`: (indptr, ring, lengths).

    ``ring[indptr[v]:indptr[v + 1]]`` are the neighbours of ``v`` (in no
    particular order) and ``lengths`` the edge lengths to them, built from
    the edges in numpy (one stable sort by the first end).
    """
    ev = np.asarray(mesh.ev_indices(), dtype=np.int64)
    P = np.asarray(mesh.positions, dtype=float)
    d = P[ev[:, 1]] - P[ev[:, 0]]
    length = np.sqrt(np.einsum("ij,ij->i", d, d))
    first = np.concatenate([ev[:, 0], ev[:, 1]])
    order = np.argsort(first, kind="stable")
    ring = np.concatenate([ev[:, 1], ev[:, 0]])[order]
    indptr = np.zeros(mesh.n_vertices + 1, dtype=np.int64)
    np.cumsum(np.bincount(first, minlength=mesh.n_vertices), out=indptr[1:])
    return indptr, ring, np.concatenate([length, length])[order]


def vertex_ring_fit(table, v):
    """:func:`one_ring_fit` of one source vertex from a :func:`ring_table`: (ring, None, lengths, [v]).

    ``None`` weights mean equal ones (the plain mean over the ring); an
    isolated vertex is fit on itself.
    """
    indptr, ring, lengths = table
    a, b = indptr[v], indptr[v + 1]
    zeros = np.array([v], dtype=np.int64)
    if a == b:
        return zeros, None, np.zeros(1), zeros
    return ring[a:b], None, lengths[a:b], zeros


def one_ring_fit(mesh, sources):
    """Where and to what the distance's constant is fit with ``shift="one_ring"``: (verts, weights, expected, zeros).

    The Poisson step's solution is a cone at a source vertex, and a linear
    element cannot carry a cone's apex: its value there is off by a fraction
    of an edge length, and a shift that makes it 0 moves the whole field by
    that much. This fit takes the constant from the vertices *around* the
    source instead, where the distance is smooth and known exactly:

    * a source vertex ``s``: its one ring, each neighbour ``j`` expected at the
      edge length ``|p_j - p_s|``, weight ``1 / deg(s)``;
    * a point in a face or on an edge: the one rings of its corners, each
      corner ``k`` with its barycentric weight spread over its ring, each ring
      vertex expected at its exact distance from the point on the cone of
      ``k`` (:func:`cone_distance`). As the point moves to a corner this
      becomes that vertex's fit, so the distance is continuous in the source.

    With several sources a vertex in more than one ring takes the smallest
    expected distance and the sum of the weights; source vertices themselves
    are left out of the fit (they are apexes), and the shifted distance is set
    to its exact value 0 there. When nothing is left (every neighbour is a
    source, or the source is isolated) the source corners themselves are used,
    which is ``shift="source"``. The fit is always on the input mesh (its
    vertices are the first ``V`` of an intrinsic or refined triangulation).

    Parameters
    ----------
    mesh : SurfaceMesh
        The input mesh (triangles or polygons; face points need triangles).
    sources : int, sequence, (edge, t) or (face, barycentric) pair
        A source set as :meth:`HeatGeodesics.distance` takes it, checked by
        :func:`parse_sources`.

    Returns
    -------
    verts : (n,) int64 array
    weights : (n,) float array
        Positive; they sum to the number of source items.
    expected : (n,) float array
    zeros : (m,) int64 array
        The source vertices (vertex items, and points that are a vertex:
        ``t`` of 0 or 1, a barycentric coordinate of 1), where the distance
        is 0.

    Examples
    --------
    >>> import halfedge as he
    >>> grid = he.shapes.grid(2, 2)                     # vertex 4 is the middle one
    >>> verts, weights, expected, zeros = one_ring_fit(grid, 4)
    >>> sorted(verts.tolist()) == sorted(grid.adjacent_vertices(4))
    True
    >>> bool(abs(weights.sum() - 1.0) < 1e-12)
    True
    """
    P = np.asarray(mesh.positions, dtype=float)
    if _is_int(sources):                                 # the common case: the ring and its edge lengths
        v = _source_vertex(sources, mesh.n_vertices)
        ring = np.fromiter(mesh.adjacent_vertices(v), np.int64)
        zeros = np.array([v], np.int64)
        if ring.size == 0:
            return zeros, np.ones(1), np.zeros(1), zeros
        edges = P[ring] - P[v]
        return ring, np.full(ring.size, 1.0 / ring.size), np.sqrt(np.einsum("ij,ij->i", edges, edges)), zeros
    parsed = parse_sources(mesh, sources)                # validates every item
    if _is_point(sources) or _is_edge_point(sources):
        items = [sources]
    else:
        items = sources.tolist() if isinstance(sources, np.ndarray) else list(sources)
    fv = mesh.fv_indices()
    parts = []
    apexes = set()
    for item in items:
        if _is_int(item):
            apexes.add(int(item))
            parts.append(_fan_entries(mesh, P, int(item), 1.0))
        elif _is_edge_point(item):
            ends, w, dist = _edge_point_ends(mesh, item)
            for k, other, wk, rk in ((ends[0], ends[1], w[0], dist[0]), (ends[1], ends[0], w[1], dist[1])):
                if wk == 1.0:                                # the point is that vertex
                    apexes.add(int(k))
                if wk > 0:
                    parts.append(_fan_entries(mesh, P, int(k), wk, rk, toward=int(other)))
        else:
            corners, w, dist = _point_corners(mesh, item)
            f = int(item[0])
            point = w @ P[fv[f, :3]]
            for k, wk, rk in zip(corners, w, dist):
                if wk == 1.0:
                    apexes.add(int(k))
                if wk > 0:
                    parts.append(_fan_entries(mesh, P, int(k), wk, rk, in_face=f, point=point))
    verts = np.concatenate([p[0] for p in parts])
    expected = np.concatenate([p[1] for p in parts])
    weights = np.concatenate([p[2] for p in parts])
    zeros = np.fromiter(apexes, np.int64, len(apexes))
    if apexes:
        keep = ~np.isin(verts, zeros)
        verts, expected, weights = verts[keep], expected[keep], weights[keep]
    if verts.size == 0:
        return parsed.verts, parsed.weights, parsed.expected, zeros
    ids, inverse = np.unique(verts, return_inverse=True)
    if ids.size == verts.size:
        return verts, weights, expected, zeros
    smallest = np.full(ids.size, np.inf)
    np.minimum.at(smallest, inverse, expected)
    return ids, np.bincount(inverse, weights, ids.size), smallest, zeros


def _check_repeated_vertices(items) -> None:
    """Raise ValueError naming a source vertex id given twice (its heat would count twice)."""
    seen = {}
    for position, item in enumerate(items):
        if _is_int(item):
            v = int(item)
            if v in seen:
                raise ValueError(f"source vertex {v} is given twice (items {seen[v]} and {position}): it would get "
                                 "twice the heat and pull the distance towards it; give each source once "
                                 "(e.g. np.unique(sources))")
            seen[v] = position


def source_points(mesh, sources):
    """(n, 3) positions of the items of a source set (vertices, edge points, face points), for drawing.

    Accepts what :func:`parse_sources` accepts; an invalid item raises the same errors.
    """
    parse_sources(mesh, sources)                         # validates every item
    P = np.asarray(mesh.positions, dtype=float)
    if _is_int(sources) or _is_point(sources) or _is_edge_point(sources):
        sources = [sources]
    out = []
    for item in (sources.tolist() if isinstance(sources, np.ndarray) else sources):
        if _is_int(item):
            out.append(P[int(item)])
        elif _is_edge_point(item):
            a, b = mesh.ev_indices()[int(item[0])]
            out.append((1.0 - float(item[1])) * P[a] + float(item[1]) * P[b])
        else:
            b = np.asarray(item[1], dtype=float)
            out.append((b / b.sum()) @ P[mesh.fv_indices()[int(item[0]), :3]])
    return np.array(out).reshape(-1, 3)


def face_points(mesh, sources):
    """The items of a source set with every point as a ``(face, (b0, b1, b2))`` pair; vertex ids stay ints.

    An ``(edge, t)`` point becomes the same point in a face of the edge (the
    face of halfedge ``2e``, or of ``2e + 1`` on a boundary edge), with the
    weights ``(1 - t, t)`` at the edge's ends and 0 at the third corner.
    This is how a refined triangulation locates the points of any kind.

    Parameters
    ----------
    mesh : SurfaceMesh
    sources :
        What :func:`parse_sources` accepts (validated by it).

    Returns
    -------
    list
        One item per source item: an int, or ``(face, (3,) ndarray)`` with
        barycentric coordinates relative to ``mesh.fv_indices()[face]``.

    Examples
    --------
    >>> import halfedge as he
    >>> square = he.shapes.grid(1, 1)
    >>> face_points(square, 3)
    [3]
    >>> f, b = face_points(square, [(0, 0.25)])[0]
    >>> sorted(b.tolist())
    [0.0, 0.25, 0.75]
    """
    parse_sources(mesh, sources)                         # validates every item
    if _is_int(sources) or _is_point(sources) or _is_edge_point(sources):
        sources = [sources]
    items = sources.tolist() if isinstance(sources, np.ndarray) else list(sources)
    fv = mesh.fv_indices()
    out = []
    for item in items:
        if _is_int(item):
            out.append(int(item))
            continue
        if _is_point(item):
            f = int(item[0])
            corners, weights, _ = _point_corners(mesh, item)
        else:
            e = int(item[0])
            f0, f1 = mesh.ef_indices()[e]
            f = int(f0 if f0 >= 0 else f1)
            if f < 0:
                raise ValueError(f"source edge {e} is in no face: the heat method has no triangle to put it in")
            corners, weights, _ = _edge_point_ends(mesh, item)
        b = np.zeros(3)
        for c, w in zip(corners, weights):
            b[np.flatnonzero(fv[f, :3] == c)[0]] += w
        out.append((f, b))
    return out


def heat_rhs(parsed, n_vertices, order="C", out=None):
    """(V, k) integrated Dirac deltas of the source sets, in memory order ``order``.

    1 at a source vertex, the barycentric coordinates at a point's three
    corners.  ``out``: a zero (V, k) array to write them into (then
    :func:`clear_rhs` makes it zero again).
    """
    B = np.zeros((n_vertices, len(parsed)), order=order) if out is None else out
    for j, s in enumerate(parsed):
        if s.vertex is not None:
            B[s.vertex, j] = 1.0
        else:
            np.add.at(B[:, j], s.verts, s.weights)
    return B


def clear_rhs(B, parsed):
    """Zero the entries :func:`heat_rhs` set, leaving ``B`` all zero again."""
    for j, s in enumerate(parsed):
        B[s.verts, j] = 0.0


def shift_to_sources(phi, parsed, labels, n_components):
    """phi shifted per (component, field) to ~0 on the sources; inf on components without one: (V, k).

    The constant makes the weighted mean of ``phi - expected`` over the
    source corners 0 (for one source vertex that is ``phi`` there), or over
    the vertices of ``s.fit`` when a set has one (``shift="one_ring"``:
    :func:`one_ring_fit`).  ``phi`` is shifted in place when the mesh has
    one component.
    """
    k = phi.shape[1]
    if n_components == 1 and k == 1 and parsed[0].fit is not None and parsed[0].fit[1] is None:
        verts, _, expected, zeros = parsed[0].fit                # one vertex's ring (the common query)
        column = phi[:, 0]
        column -= (column.take(verts).sum() - expected.sum()) / verts.size
        column[zeros] = 0.0                                       # the exact value at a source vertex
        return phi
    if n_components == 1 and all(s.vertex is not None and s.fit is None for s in parsed):
        # one vertex per source set (weight 1, expected 0): the general formula below gives this value
        phi -= phi[parsed[0].vertex, 0] if k == 1 else phi[[s.vertex for s in parsed], np.arange(k)]
        return phi
    if n_components == 1:
        fits = [s.fit if s.fit is not None else (s.verts, s.weights, s.expected, s.verts[:0]) for s in parsed]
        if k == 1:
            verts, weights, expected, zeros = fits[0]
            if weights is None:                                 # equal weights: the mean over the ring
                phi -= (phi[verts, 0].sum() - expected.sum()) / verts.size
            else:
                phi -= (weights @ (phi[verts, 0] - expected)) / weights.sum()
            phi[zeros, 0] = 0.0                                 # the exact value at a source vertex
            return phi
        # all fields at once: one gather and two bincounts instead of a loop of small products
        sizes = np.array([f[0].size for f in fits])
        cols = np.repeat(np.arange(k), sizes)
        verts = np.concatenate([f[0] for f in fits])
        if all(f[1] is None for f in fits):                     # vertex sources: equal weights per ring
            weights = np.repeat(1.0 / sizes, sizes)
        else:
            weights = np.concatenate([np.full(f[0].size, 1.0 / f[0].size) if f[1] is None else f[1] for f in fits])
        misfit = weights * (phi[verts, cols] - np.concatenate([f[2] for f in fits]))
        phi -= np.bincount(cols, misfit, k) / np.bincount(cols, weights, k)
        zeros = np.concatenate([f[3] for f in fits])
        if zeros.size:
            phi[zeros, np.repeat(np.arange(k), [f[3].size for f in fits])] = 0.0
        return phi
    shift = np.zeros((n_components, k))
    wsum = np.zeros((n_components, k))
    for j, s in enumerate(parsed):
        verts, weights, expected = s.fit[:3] if s.fit is not None else (s.verts, s.weights, s.expected)
        if weights is None:
            weights = np.full(verts.size, 1.0 / verts.size)
        c = labels[verts]
        np.add.at(shift[:, j], c, weights * (phi[verts, j] - expected))
        np.add.at(wsum[:, j], c, weights)
    sourced = wsum > 0
    shift = np.where(sourced, shift / np.where(sourced, wsum, 1.0), 0.0)
    out = np.where(sourced[labels], phi - shift[labels], np.inf)
    for j, s in enumerate(parsed):
        if s.fit is not None:
            out[s.fit[3], j] = 0.0
    return out


# ------------------------------------------------------------------------------ underflow and checks

def lost_heat(U, parsed, labels, n_components, exempt, u_min=None):
    """(V, k) bool: heat lost to underflow (|u| < LOST_HEAT) where a source should reach; None if none.

    ``exempt``: (V,) vertices whose heat is 0 by construction (isolated
    vertices, the boundary under ``boundary="dirichlet"``).
    """
    if (U.min() if u_min is None else u_min) >= LOST_HEAT:   # the usual case, no temporary
        return None
    sourced = np.zeros((n_components, len(parsed)), bool)     # component c holds a source of field j
    for j, s in enumerate(parsed):
        sourced[labels[s.verts[s.weights > 0]], j] = True
    lost = (np.abs(U) < LOST_HEAT) & sourced[labels] & ~exempt[:, None]
    return lost if lost.any() else None


def patch_underflow(X, lost, parsed, faces, directions_at, report):
    """Replace X on faces whose heat underflowed by X from the heat at 2t, 4t, ... (in place).

    Far from the source the heat of one backward Euler step falls below
    the smallest double (subnormal values with 16 or more bits are used as
    they are).  On the faces with a corner lost to underflow ``grad u`` has
    no information; setting X = 0 there (as libigl does) is much less
    accurate than taking X from the heat at a longer time, which decays
    more slowly (docs/heat-method.md).  Each longer time costs one more
    factorization, made once by the caller.

    Parameters
    ----------
    X : ndarray, shape (2, F, k)
        Normalised gradients, patched in place.
    lost : ndarray of bool, shape (V, k)
        From :func:`lost_heat`.
    parsed : list of Sources
    faces : ndarray, shape (F, 3)
    directions_at : callable
        ``directions_at(sub, scale) -> (X2, lost2)``: the normalised
        gradients (2, F, len(sub)) of the heat at ``scale * t`` for the
        source sets ``sub`` and their lost heat (or None).
    report : Report
    """
    cols = np.flatnonzero(lost.any(axis=0))
    sub = [parsed[j] for j in cols]
    to_fix = lost[:, cols][faces].any(axis=1)              # (F, kc): faces still to fix
    n_lost = lost.sum(axis=0)[cols]
    scale = 1
    while to_fix.any():
        scale *= 2
        if scale > 2 ** MAX_DOUBLINGS:
            s = report.solver
            j = int(np.flatnonzero(to_fix.any(axis=0))[0])
            raise HeatUnderflowError(
                f"heat method: u underflowed to 0 at {int(n_lost[j])} vertices for source {sub[j].text}, "
                f"even at time {scale // 2} t (t = {s.t:.3g}, t_coef={s.t_coef:g}): "
                f"use a larger t_coef (e.g. t_coef={scale * s.t_coef:g})")
        X2, lost2 = directions_at(sub, scale)
        still = lost2[faces].any(axis=1) if lost2 is not None else np.zeros_like(to_fix)
        f_idx, c_idx = np.nonzero(to_fix & ~still)
        X[:, f_idx, cols[c_idx]] = X2[:, f_idx, c_idx]
        to_fix &= still
    report.underflow += [(int(n), p.text) for n, p in zip(n_lost, sub)]
    report.scale = max(report.scale, scale)


def negative_heat(U, parsed, report, u_min):
    """Record the source sets whose heat goes below ``-NEGATIVE_HEAT_TOLERANCE`` times its maximum.

    Impossible with non-negative cotan weights (``M + t L`` is then an
    M-matrix), so ``u_min < 0`` is rare and this costs nothing otherwise.
    """
    if u_min < 0:
        lo, hi = U.min(axis=0), U.max(axis=0)
        report.negative_heat += [(float(lo[j] / hi[j]), parsed[j].text)
                                 for j in np.flatnonzero(lo < -NEGATIVE_HEAT_TOLERANCE * hi)]


def negative_distance(D, parsed, n_components, report):
    """Record the fields that go far below 0 (the heat step broke down, typically negative weights)."""
    if n_components == 1 and D.shape[1] == 1:
        lo, hi = D.min(), D.max()
        if not lo < -NEGATIVE_TOLERANCE * max(hi, 0.0):       # the usual case, in two reductions
            return
        lo, hi = np.array([lo]), np.array([hi])
    elif n_components == 1:
        lo, hi = D.min(axis=0), D.max(axis=0)
    else:
        finite = np.isfinite(D)
        lo = np.where(finite, D, np.inf).min(axis=0)
        hi = np.where(finite, D, -np.inf).max(axis=0)
    bad = np.flatnonzero(lo < -NEGATIVE_TOLERANCE * np.maximum(hi, 0.0))
    report.negative += [(float(lo[j]), float(hi[j]), parsed[j].text) for j in bad]


class Report:
    """Problems met while computing distance fields, reported once per public call as warnings.

    ``solver``: the :class:`HeatGeodesics` (its public ``t``, ``t_coef`` and
    ``intrinsic_delaunay`` go into the messages).
    """

    def __init__(self, solver):
        self.solver = solver
        self.underflow = []     # (vertices lost, source text)
        self.negative = []      # (min d, max d, source text)
        self.negative_heat = []  # (min u / max u, source text)
        self.scale = 1

    def emit(self, total, stacklevel=3):
        """Warn once per kind of problem; ``total``: the number of source sets of the call."""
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
