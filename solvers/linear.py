"""Sparse symmetric positive definite linear solvers behind one interface.

``halfedge.solvers.linear`` factors a sparse symmetric positive definite
matrix once and then solves for one or many right-hand sides.  Several
backends are supported; only ``"scipy"`` is always available:

========== ============================================================== =====================
name       what it is                                                     install
========== ============================================================== =====================
scipy      SuperLU (``scipy.sparse.linalg.splu``) without pivoting on a    always (scipy)
           symmetric fill-reducing ordering: SuperLU's MMD on A + A^T up
           to :data:`SCIPY_MMD_MAX_N` unknowns, nested dissection computed
           here beyond (:func:`nested_dissection_ordering`)
cholespy   CHOLMOD-based Cholesky of ``cholespy.CholeskySolverD`` (its     ``pip install cholespy``
           wheel bundles reference BLAS: fast solves, slow factor)
qdldl      QDLDL's simplicial LDL^T after an AMD ordering                  ``pip install qdldl``
           (``qdldl.Solver``): the lowest fixed cost, for small matrices
           (the heat method's first query up to 1,200 unknowns); one
           right-hand side per call
pardiso    Intel MKL PARDISO, real SPD mode (``mtype=2``), via pypardiso   ``pip install pypardiso``
           (x86_64 / AMD64 only; pulls MKL)
amg        iterative: conjugate gradients (``scipy.sparse.linalg.cg``)     ``pip install pyamg``
           preconditioned by a pyamg smoothed-aggregation V-cycle, to
           relative residual ``rtol=1e-12`` (default); good for
           ``M + t L`` on huge meshes, slow for a Laplacian with one
           pinned vertex (ill-conditioned)
========== ============================================================== =====================

``backend="auto"`` picks cholespy below :data:`AUTO_SMALL_N` unknowns when
it is installed, else the first installed backend of :data:`AUTO_ORDER`
(``pardiso``, ``cholespy``, ``scipy``; direct backends only, never
``"amg"``).  The measurements behind that order, and behind every other
choice of this module, are in ``docs/design/solvers.md``.

Main entry points
-----------------
factorize(A, backend="auto") -> Factorization
    ``.solve(b)`` for ``b`` of shape ``(n,)`` or ``(n, k)``; for callers that
    solve batch after batch, ``.solve_into(b, x)`` writes into a
    preallocated ``x`` without the checks of ``solve``, ``.rhs_order`` is
    the memory order it takes without a copy and ``.best_columns`` the
    batch width it solves best.
DirichletSolver(A, fixed, backend="auto")
    Factors the free block once; ``.solve(b, values)`` imposes ``x[fixed] = values``.
solve_dirichlet(A, b, fixed, values, backend="auto")
    One-shot version of :class:`DirichletSolver`.

Preconditions
-------------
``A`` must be symmetric positive definite (after elimination of the fixed
rows and columns for the Dirichlet solvers).  A cotan Laplacian ``L`` of a
closed mesh is only positive *semi*-definite (constants are in its kernel):
factor ``M + t L`` (``t > 0``), pin at least one vertex per connected
component with :class:`DirichletSolver`, or regularise (``L + eps M``).
Factoring a singular or indefinite matrix raises
:class:`numpy.linalg.LinAlgError` (``"amg"`` cannot detect it up front; its
CG then fails to converge and raises the same error).
"""

from __future__ import annotations

import ctypes
import importlib
import os
import time

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as sla
from scipy.sparse.csgraph import breadth_first_order, connected_components

from ._common import vertex_index_array
from ._mkl import point_pypardiso_at_mkl, quiet_openmp

__all__ = [
    "BACKENDS",
    "AUTO_ORDER",
    "AUTO_SMALL_N",
    "PARDISO_MINIMUM_DEGREE_MAX_N",
    "SCIPY_MMD_MAX_N",
    "auto_backend",
    "available_backends",
    "backend_available",
    "factorize",
    "factorize_shared",
    "Factorization",
    "DirichletSolver",
    "solve_dirichlet",
    "nested_dissection_ordering",
]

#: Every backend name understood by :func:`factorize` (besides ``"auto"``).
BACKENDS = ("scipy", "cholespy", "pardiso", "qdldl", "amg")

#: Preference order of ``backend="auto"`` (first installed one wins): PARDISO factors fastest, cholespy
#: solves about as fast; direct backends only.
AUTO_ORDER = ("pardiso", "cholespy", "scipy")

#: Below this many unknowns ``backend="auto"`` prefers cholespy when it is installed: there its solves
#: cost less per call than PARDISO's, which matters more than its slower factorization.
AUTO_SMALL_N = 20_000

_PIP_NAMES = {
    "cholespy": "cholespy",
    "pardiso": "pypardiso",
    "qdldl": "qdldl",
    "amg": "pyamg",
}

_MODULES = {}  # backend name -> imported module, or None if not importable


def _import_backend(name):
    """Import and cache the module behind a backend; None if unavailable."""
    if name in _MODULES:
        return _MODULES[name]
    mod = None
    try:
        if name == "scipy":
            mod = sla
        elif name == "cholespy":
            mod = importlib.import_module("cholespy")
            mod.CholeskySolverD  # noqa: B018  (AttributeError -> unavailable)
        elif name == "pardiso":
            point_pypardiso_at_mkl()       # pypardiso makes a solver on import, which walks sys.prefix
            mod = importlib.import_module("pypardiso")
            mod.PyPardisoSolver  # noqa: B018
        elif name == "qdldl":
            mod = importlib.import_module("qdldl")
            mod.Solver  # noqa: B018
        elif name == "amg":
            mod = importlib.import_module("pyamg")
    except Exception:  # ImportError, OSError (missing MKL), AttributeError ...
        mod = None
    _MODULES[name] = mod
    return mod


def available_backends():
    """Names of the backends that can be used on this installation.

    Returns
    -------
    tuple of str
        Subset of :data:`BACKENDS`, in that order; always contains ``"scipy"``.
    """
    return tuple(name for name in BACKENDS if _import_backend(name) is not None)


def backend_available(name):
    """Whether backend ``name`` can be used here (importing only that backend's module, once).

    Parameters
    ----------
    name : str
        One of :data:`BACKENDS`.

    Returns
    -------
    bool

    Examples
    --------
    >>> backend_available("scipy")
    True
    """
    if name not in BACKENDS:
        raise ValueError(f"unknown backend {name!r}; the backends are {BACKENDS}")
    return _import_backend(name) is not None


def auto_backend(n=None):
    """The backend ``backend="auto"`` resolves to for an ``n x n`` matrix (``n=None``: a large one).

    Returns
    -------
    str
        cholespy below :data:`AUTO_SMALL_N` unknowns when installed, else the
        first installed backend of :data:`AUTO_ORDER`.
    """
    return _resolve_backend("auto", n)


def _resolve_backend(backend, n=None):
    if not isinstance(backend, str):
        raise ValueError(f"backend must be a string, got {backend!r}")
    name = backend.lower()
    if name == "auto":
        if n is not None and n < AUTO_SMALL_N and _import_backend("cholespy") is not None:
            return "cholespy"
        for cand in AUTO_ORDER:
            if _import_backend(cand) is not None:
                return cand
        return "scipy"  # unreachable: scipy is always there
    if name not in BACKENDS:
        raise ValueError(
            f"unknown linear solver backend {backend!r}; known backends: "
            f"'auto', {', '.join(repr(b) for b in BACKENDS)}; "
            f"installed: {', '.join(available_backends())}"
        )
    if _import_backend(name) is None:
        raise ValueError(
            f"linear solver backend {name!r} is not installed (pip install {_PIP_NAMES[name]}); "
            f"installed backends: {', '.join(available_backends())}"
        )
    return name


# ----------------------------------------------------------------------------------------------
# input checking
# ----------------------------------------------------------------------------------------------

def _as_square_csr(A, check_symmetric=True, what="A"):
    """Validated float64 CSR copy-or-view of A (never modified afterwards)."""
    if sp.issparse(A):
        if A.ndim != 2:
            raise ValueError(f"{what} must be a 2-D matrix, got shape {A.shape}")
        M = A.tocsr()  # view-safe: we never write into M's buffers
    else:
        arr = np.asarray(A)
        if arr.ndim != 2:
            raise ValueError(f"{what} must be a 2-D (sparse) matrix, got an array of shape {arr.shape}")
        M = sp.csr_matrix(arr)
    if M.shape[0] != M.shape[1]:
        raise ValueError(f"{what} must be square, got shape {M.shape}")
    if np.iscomplexobj(M.data):
        raise ValueError(f"{what} must be real (complex matrices are not supported)")
    if M.dtype != np.float64:
        if not (np.issubdtype(M.dtype, np.floating) or np.issubdtype(M.dtype, np.integer)
                or M.dtype == np.bool_):
            raise ValueError(f"{what} must have a real numeric dtype, got {M.dtype}")
        M = M.astype(np.float64)
    if not np.isfinite(M.data).all():
        bad = np.flatnonzero(~np.isfinite(M.data))[0]
        row = np.searchsorted(M.indptr, bad, side="right") - 1
        raise ValueError(
            f"{what} has non-finite entries (first at row {row}, column {M.indices[bad]}: {M.data[bad]})"
        )
    if not M.has_canonical_format:
        M = M.copy()
        M.sum_duplicates()  # sorts indices too; on our own copy
    if check_symmetric and M.nnz:
        D = M - M.T
        scale = np.abs(M.data).max()
        asym = np.abs(D.data).max() if D.nnz else 0.0
        if asym > 1e-10 * scale:
            raise ValueError(
                f"{what} is not symmetric: max |A - A^T| = {asym:.3g} (max |A| = {scale:.3g}); "
                "these solvers need a symmetric positive definite matrix"
            )
    return M


def _check_rhs(b, n, what="b"):
    """b as a float array of shape (n,) or (n, k); complex allowed (solved per part)."""
    if sp.issparse(b):
        b = b.toarray()
    arr = np.asarray(b)
    if arr.ndim not in (1, 2) or arr.shape[0] != n:
        raise ValueError(f"{what} must have shape ({n},) or ({n}, k), got {arr.shape}")
    if not (np.issubdtype(arr.dtype, np.number) or arr.dtype == np.bool_):
        raise ValueError(f"{what} must be numeric, got dtype {arr.dtype}")
    if not np.isfinite(arr).all():
        raise ValueError(f"{what} has non-finite entries")
    if np.iscomplexobj(arr):
        return arr.astype(np.complex128, copy=False)
    return arr.astype(np.float64, copy=False)


# ----------------------------------------------------------------------------------------------
# fill-reducing ordering (for the scipy backend)
# ----------------------------------------------------------------------------------------------

def _group_rank(lab, ngroups):
    """Rank of each element inside its group, group sizes, grouping order, group starts."""
    order = np.argsort(lab, kind="stable")
    counts = np.bincount(lab, minlength=ngroups)
    first = np.cumsum(counts) - counts
    rank = np.empty(lab.size, np.int64)
    rank[order] = np.arange(lab.size) - first[lab[order]]
    return rank, counts, order, first


def _bfs_levels(indptr, indices, src):
    """BFS distance to the nearest source; every vertex must be reachable from ``src``."""
    m = indptr.size - 1
    # one C-level BFS from a virtual super-source linked to all sources
    ip = np.empty(m + 2, np.int32)
    ip[: m + 1] = indptr
    ip[m + 1] = indptr[-1] + src.size
    ix = np.concatenate([indices, src.astype(np.int32)])
    Ha = sp.csr_matrix((np.ones(ix.size), ix, ip), shape=(m + 1, m + 1))  # float64: no conversion inside
    order, pred = breadth_first_order(Ha, m, directed=True, return_predecessors=True)
    pos = np.empty(m + 1, np.int64)
    pos[order] = np.arange(m + 1)
    ppos = pos[pred[order[1:]]]  # positions of the parents: non-decreasing in BFS order
    sizes = []
    lo, hi = 0, src.size  # level k occupies order[1 + lo: 1 + hi]
    while lo < m:
        sizes.append(hi - lo)
        lo, hi = hi, int(np.searchsorted(ppos, hi + 1, side="left"))
    depth = np.empty(m, np.int64)
    depth[order[1:]] = np.repeat(np.arange(len(sizes)), sizes)
    return depth


def _subgraph(indptr, indices, keep_mask, rows):
    """CSR pattern of the subgraph induced by ``keep_mask`` (renumbered); rows = row of each entry."""
    m = indptr.size - 1
    newid = np.cumsum(keep_mask) - 1
    ok = keep_mask[rows] & keep_mask[indices]
    cnt = np.bincount(rows[ok], minlength=m)[keep_mask]
    ip = np.zeros(cnt.size + 1, np.int32)
    np.cumsum(cnt, out=ip[1:])
    return ip, newid[indices[ok]].astype(np.int32)


_ND_SWEEPS = 1  # BFS sweeps towards a pseudo-peripheral start (more gave no less fill)


def nested_dissection_ordering(A, leaf_size=16):
    """Fill-reducing symmetric ordering of a sparse matrix by nested dissection.

    Each connected piece of the graph of ``A`` is split by a level set of a
    breadth-first search from a pseudo-peripheral vertex (the level near the
    median with the fewest vertices, thinned to the vertices that touch the
    next level); the two halves are numbered first, the separator last, and
    the halves are dissected again, all pieces of one depth at once with
    vectorised numpy / scipy.csgraph calls.  Pieces of at most ``leaf_size``
    vertices keep their original order.

    It costs O(nnz log n) and, unlike SuperLU's minimum degree orderings,
    neither its cost nor its fill depends on the input numbering; on mesh
    Laplacians its fill is lower than MMD's on ``A + A^T`` at large sizes
    (measurements: ``docs/design/solvers.md``).

    Parameters
    ----------
    A : sparse matrix, shape (n, n)
        Only the sparsity pattern of ``A + A^T`` is used (diagonal ignored).
    leaf_size : int
        Pieces at most this large are not dissected further.

    Returns
    -------
    perm : ndarray of int64, shape (n,)
        A permutation: ``A[perm][:, perm]`` is the reordered matrix.
    """
    A = sp.csr_matrix(A)
    n = A.shape[0]
    if A.shape != (n, n):
        raise ValueError(f"A must be square, got shape {A.shape}")
    indptr, indices = _symmetric_pattern(A)
    perm = np.full(n, -1, np.int64)
    active = np.arange(n)            # global ids of the vertices still to be placed
    lo = np.zeros(n, np.int64)       # first position of the region each active vertex belongs to
    leaf_size = max(int(leaf_size), 1)
    while active.size:               # one depth of the dissection: every piece at once
        m = active.size
        pieces = _place_pieces(indptr, indices, lo)
        lab, start, size = pieces.labels, pieces.start, pieces.size
        leaf = size[lab] <= leaf_size
        perm[start[lab[leaf]] + pieces.rank[leaf]] = active[leaf]
        if leaf.all():
            break
        # Split every piece (the small ones too: cheaper than extracting the big ones first; the
        # results for the small ones are discarded).
        d, maxd = _peripheral_levels(indptr, indices, pieces)
        sv = _separator_levels(d, maxd, pieces)
        inS = _thin_separator(indptr, indices, d, sv, pieces) & ~leaf
        # numbering: side A (levels <= sv) first, then side B, the separator last
        inA = (d <= sv) & ~inS
        nA = np.bincount(lab, inA, minlength=pieces.count).astype(np.int64)
        nS = np.bincount(lab, inS, minlength=pieces.count).astype(np.int64)
        sl = lab[inS]
        srank, _, _, _ = _group_rank(sl, pieces.count)
        perm[start[sl] + size[sl] - nS[sl] + srank] = active[inS]
        keep = ~inS & ~leaf
        lo = np.where(inA, start[lab], start[lab] + nA[lab])[keep]
        active = active[keep]
        indptr, indices = _subgraph(indptr, indices, keep, np.repeat(np.arange(m), np.diff(indptr)))
    return perm


def _symmetric_pattern(A):
    """int32 (indptr, indices) of the pattern of ``A + A^T`` without its diagonal, sorted."""
    n = A.shape[0]
    G = sp.csr_matrix((np.ones(A.nnz, np.int8), A.indices, A.indptr), shape=(n, n))
    G = (G + G.T).tocsr()
    G.setdiag(0)
    G.eliminate_zeros()
    G.sort_indices()
    return G.indptr.astype(np.int32), G.indices.astype(np.int32)


class _Pieces:
    """The connected pieces of one depth of the dissection and where their numbers go."""

    __slots__ = ("count", "labels", "rank", "size", "order", "first", "start")

    def __init__(self, count, labels, rank, size, order, first, start):
        self.count = count        # number of pieces
        self.labels = labels      # (m,) piece of each active vertex
        self.rank = rank          # (m,) rank of the vertex inside its piece (original order)
        self.size = size          # (count,) vertices per piece
        self.order = order        # (m,) vertices grouped by piece
        self.first = first        # (count,) start of each piece in ``order``
        self.start = start        # (count,) first position of each piece in the permutation


def _place_pieces(indptr, indices, lo):
    """Connected pieces of the active graph, each given a sub-interval of its region's interval.

    ``lo``: (m,) first position of the region each active vertex belongs to;
    the pieces of one region get consecutive sub-intervals, in order of
    their labels.
    """
    m = indptr.size - 1
    H = sp.csr_matrix((np.ones(indices.size), indices, indptr), shape=(m, m))
    # H is symmetric: its strong components are its components (and need no transpose)
    count, lab = connected_components(H, directed=True, connection="strong")
    rank, size, order, first = _group_rank(lab, count)
    clo = np.zeros(count, np.int64)
    clo[lab] = lo
    co = np.lexsort((np.arange(count), clo))
    cs = size[co]
    cum = np.cumsum(cs) - cs
    rstart = clo[co]
    newreg = np.r_[True, rstart[1:] != rstart[:-1]]
    base = np.maximum.accumulate(np.where(newreg, cum, 0))
    start = np.empty(count, np.int64)
    start[co] = rstart + cum - base
    return _Pieces(count, lab, rank, size, order, first, start)


def _peripheral_levels(indptr, indices, pieces):
    """BFS levels (m,) from a pseudo-peripheral vertex of every piece, and each piece's depth (count,).

    Sweeps of "the farthest vertex from the last source", from each piece's
    first vertex.
    """
    lab, order, first = pieces.labels, pieces.order, pieces.first
    src = order[first]
    for sweep in range(_ND_SWEEPS + 1):
        d = _bfs_levels(indptr, indices, src)
        maxd = np.maximum.reduceat(d[order], first)
        if sweep < _ND_SWEEPS:
            far = np.flatnonzero(d == maxd[lab])
            _, fi = np.unique(lab[far], return_index=True)
            src = far[fi]
    return d, maxd


def _separator_levels(d, maxd, pieces):
    """(m,) the separating level of each vertex's piece.

    From the histogram of levels per piece: the level with the fewest
    vertices among those whose middle lies within 35-65 % of the piece (not
    level 0), else the median level.
    """
    lab, size, count = pieces.labels, pieces.size, pieces.count
    off = np.cumsum(maxd + 1) - (maxd + 1)
    cnt = np.bincount(off[lab] + d, minlength=int(off[-1] + maxd[-1] + 1))
    kcomp = np.repeat(np.arange(count), maxd + 1)
    ccum = np.cumsum(cnt) - cnt
    before = ccum - ccum[off][kcomp]
    lvl = np.arange(cnt.size) - off[kcomp]
    half = size[kcomp] // 2
    frac = (before + 0.5 * cnt) / size[kcomp]
    ok = (np.abs(frac - 0.5) <= 0.15) & (lvl > 0)
    med = (before <= half) & (before + cnt > half)
    has = np.bincount(kcomp, ok, minlength=count) > 0
    ok |= med & ~has[kcomp]
    cand = np.flatnonzero(ok)
    cand = cand[np.lexsort((cnt[cand], kcomp[cand]))]
    sel = cand[np.r_[True, kcomp[cand][1:] != kcomp[cand][:-1]]]
    return lvl[sel][lab]


def _thin_separator(indptr, indices, d, sv, pieces):
    """(m,) bool: the separator, thinned to the level-sv vertices that touch level sv + 1.

    A level-sv vertex without a level-(sv + 1) neighbour can join side A; a
    piece whose thinned separator would be empty keeps its whole level.
    """
    lab = pieces.labels
    deg = np.diff(indptr)
    inS = d == sv
    sidx = np.flatnonzero(inS)
    sdeg = deg[sidx]
    ent = np.repeat(indptr[sidx] - (np.cumsum(sdeg) - sdeg), sdeg) + np.arange(sdeg.sum())
    srow = np.repeat(sidx, sdeg)
    thin = np.zeros(d.size, bool)
    thin[srow[d[indices[ent]] == sv[srow] + 1]] = True
    empty = np.bincount(lab, thin, minlength=pieces.count) == 0
    return thin | (empty[lab] & inS)


#: Up to this many unknowns the scipy backend lets SuperLU order (MMD on A + A^T), beyond it uses
#: :func:`nested_dissection_ordering` (cheaper there, and its cost does not depend on the input numbering).
SCIPY_MMD_MAX_N = 50_000


# ----------------------------------------------------------------------------------------------
# factorizations
# ----------------------------------------------------------------------------------------------

def _check_constant_kernel(M, diag):
    """Raise if a connected block of M has zero row sums (a Laplacian without Dirichlet data).

    Not every backend exposes its pivots, and a singular matrix can factor with a
    pivot that is merely tiny, so this common mistake is caught here for all of them.
    """
    if M.shape[0] == 0:
        return
    rowsum = np.asarray(M.sum(axis=1)).ravel()
    zero = np.abs(rowsum) <= 1e-10 * diag
    if not zero.any():
        return
    ncomp, lab = connected_components(M, directed=False)
    allzero = np.bincount(lab, ~zero, minlength=ncomp) == 0
    if allzero.any():
        c = int(np.flatnonzero(allzero)[0])
        verts = np.flatnonzero(lab == c)
        raise np.linalg.LinAlgError(
            f"matrix is singular: its rows {verts[:5].tolist()}{'...' if verts.size > 5 else ''} "
            f"({verts.size} rows, a connected block) sum to zero, so constants are in the kernel; "
            "a Laplacian needs Dirichlet data (DirichletSolver with at least one fixed vertex per "
            "connected component) or regularisation (e.g. L + eps M)")


class Factorization:
    """A factored symmetric positive definite matrix (returned by :func:`factorize`).

    ``solve(b)`` is the general entry point: it checks and converts ``b``.
    A caller that solves batch after batch with right-hand sides it builds
    itself (the heat method's :meth:`~halfedge.solvers.HeatGeodesics.distances`)
    uses :meth:`solve_into` instead: no checks, no conversion, and the
    solution written into an array it reuses; :attr:`rhs_order` says which
    memory order of ``b`` and ``x`` the backend takes without a copy, and
    :attr:`best_columns` how many columns it solves best in one call.

    Attributes
    ----------
    backend : str
        Name of the backend actually used (``"scipy"``, ``"cholespy"``, ...).
    n : int
        Size of the matrix.
    shape : tuple of int
        ``(n, n)``.
    factor_seconds : float
        Wall-clock time spent in the factorization (ordering included).
    rhs_order : {"F", "C"}
        Memory order of an ``(n, k)`` right-hand side (and solution) that
        :meth:`solve_into` uses as it is; any other order costs a copy, or
        is refused by :meth:`solve_into`.  ``"F"`` (column-major) for the
        Fortran-based solvers (SuperLU, PARDISO), ``"C"`` for cholespy.
    best_columns : int
        Columns per call beyond which the time per column grows: a caller
        with many right-hand sides solves them in batches of at most this
        many.  Its value per backend comes from measurements
        (``docs/design/solvers.md``).
    """

    backend = None
    rhs_order = "F"
    best_columns = 32

    def __init__(self, A):
        self.n = A.shape[0]
        self.shape = (self.n, self.n)
        self.factor_seconds = float("nan")

    def solve(self, b):
        """Solve ``A x = b``.

        Parameters
        ----------
        b : array_like, shape (n,) or (n, k)
            Right-hand side(s), finite.  Complex ``b`` is solved as real and
            imaginary parts.

        Returns
        -------
        x : ndarray, same shape as ``b``
            float64 (complex128 for complex ``b``).

        Examples
        --------
        >>> import numpy as np, scipy.sparse as sp
        >>> from halfedge.solvers import factorize
        >>> fac = factorize(sp.diags([2.0, 4.0]).tocsr())
        >>> bool(np.allclose(fac.solve([2.0, 2.0]), [1.0, 0.5], rtol=1e-14, atol=0.0))
        True
        """
        b = _check_rhs(b, self.n)
        if np.iscomplexobj(b):
            return self._solve_real(np.ascontiguousarray(b.real)) + 1j * self._solve_real(
                np.ascontiguousarray(b.imag))
        if b.size == 0:
            return np.zeros(b.shape)
        return self._solve_real(b)

    __call__ = solve

    def solve_into(self, b, x=None):
        """Solve ``A x = b`` for a right-hand side the caller built, into ``x``.

        The fast path of repeated solves: unlike :meth:`solve` it neither
        checks that ``b`` is finite nor converts it, and it writes the
        solution into ``x`` when given (reusing one array batch after batch
        saves the first touch of fresh pages every call).

        Parameters
        ----------
        b : ndarray, shape (n,) or (n, k)
            float64, finite (not checked), contiguous in :attr:`rhs_order`
            (an ``(n,)`` or ``(n, 1)`` array is in both orders).  Not
            modified.
        x : ndarray, optional
            Destination of the same shape, float64, contiguous in
            :attr:`rhs_order`; ``None`` allocates it.

        Returns
        -------
        x : ndarray, same shape as ``b``
            The solution (the array ``x`` when given).

        Raises
        ------
        ValueError
            ``b`` or ``x`` has the wrong shape, dtype or memory order.

        Examples
        --------
        >>> import numpy as np, scipy.sparse as sp
        >>> from halfedge.solvers import factorize
        >>> fac = factorize(sp.diags([2.0, 4.0, 8.0]).tocsr())
        >>> b = np.ones((3, 2), order=fac.rhs_order)
        >>> x = np.empty((3, 2), order=fac.rhs_order)
        >>> fac.solve_into(b, x) is x
        True
        >>> bool(np.allclose(x[:, 0], [0.5, 0.25, 0.125], rtol=1e-14, atol=0.0))
        True
        """
        if not _takes(self, b):
            _refuse(self, b, "b")
        if x is None:
            return self._solve_real(b) if b.size else np.zeros(b.shape, order=self.rhs_order)
        if x.shape != b.shape:
            raise ValueError(f"solve_into: x has shape {x.shape}, b has {b.shape}")
        if not _takes(self, x):
            _refuse(self, x, "x")
        if b.size == 0:
            return x
        return self._solve_into(b, x)

    def _solve_real(self, b):  # pragma: no cover - abstract
        raise NotImplementedError

    def _solve_into(self, b, x):
        """The backend's solve into ``x`` (checked by :meth:`solve_into`); this default copies."""
        x[...] = self._solve_real(b)
        return x

    def __repr__(self):
        return f"<Factorization backend={self.backend!r} n={self.n} factor_seconds={self.factor_seconds:.3g}>"


_FLOAT64 = np.dtype(np.float64)


def _takes(fac, a):
    """Whether :meth:`Factorization.solve_into` takes ``a`` as ``b`` or ``x`` (O(1) checks)."""
    return (isinstance(a, np.ndarray) and a.dtype == _FLOAT64 and 1 <= a.ndim <= 2 and a.shape[0] == fac.n
            and (a.flags.f_contiguous if fac.rhs_order == "F" else a.flags.c_contiguous))


def _refuse(fac, a, what):
    """Raise the ValueError that says why :meth:`Factorization.solve_into` does not take ``a``."""
    if not isinstance(a, np.ndarray) or a.dtype != _FLOAT64 or a.ndim not in (1, 2) or a.shape[0] != fac.n:
        desc = f"{a.dtype} array of shape {a.shape}" if isinstance(a, np.ndarray) else type(a).__name__
        raise ValueError(f"solve_into: {what} must be a float64 array of shape ({fac.n},) or ({fac.n}, k), "
                         f"got a {desc}")
    raise ValueError(f"solve_into: {what} must be contiguous in memory order {fac.rhs_order!r} "
                     f"(Factorization.rhs_order of backend {fac.backend!r})")


class _ScipyFactorization(Factorization):
    backend = "scipy"

    def __init__(self, A):
        super().__init__(A)
        n = self.n
        opts = dict(diag_pivot_thresh=0.0, options={"SymmetricMode": True})
        if n <= SCIPY_MMD_MAX_N:
            self._perm = None
            lu = sla.splu(A.tocsc(), permc_spec="MMD_AT_PLUS_A", **opts)
        else:
            p = nested_dissection_ordering(A)
            self._perm = p
            lu = sla.splu(A[p][:, p].tocsc(), permc_spec="NATURAL", **opts)
        # no pivoting on a symmetric ordering: U's diagonal is D of A = L D L^T,
        # all positive iff A is positive definite
        piv = lu.U.diagonal()
        big = np.abs(piv).max() if piv.size else 1.0
        if piv.size and (not np.all(np.isfinite(piv)) or piv.min() <= 1e-13 * big):
            raise np.linalg.LinAlgError(
                f"matrix is not positive definite (smallest pivot {piv.min():.3g}, largest {big:.3g}); "
                "a Laplacian needs Dirichlet data (DirichletSolver) or regularisation"
            )
        self._lu = lu

    def _solve_real(self, b):
        p = self._perm
        if p is None:
            return self._lu.solve(b)
        x = np.empty_like(b)
        x[p] = self._lu.solve(b[p])
        return x


class _CholespyFactorization(Factorization):
    backend = "cholespy"
    rhs_order = "C"
    best_columns = 20          # its time per column grows beyond (docs/design/solvers.md)

    def __init__(self, A):
        super().__init__(A)
        cholespy = _MODULES["cholespy"]
        C = A.tocsc()
        try:
            self._solver = cholespy.CholeskySolverD(
                self.n,
                C.indptr.astype(np.int32),           # fresh copies: A is never handed over
                C.indices.astype(np.int32),
                np.array(C.data, dtype=np.float64),
                cholespy.MatrixType.CSC,
            )
        except ValueError as exc:  # "Matrix is not positive definite!"
            raise np.linalg.LinAlgError(f"cholespy: {exc}") from exc

    def _solve_real(self, b):
        b = np.ascontiguousarray(b, dtype=np.float64)
        return self._solve_into(b, np.empty_like(b))

    def _solve_into(self, b, x):
        if b.ndim == 2 and b.shape[1] == 1:           # (n, 1) C-ordered: contiguous views (cholespy reads b only)
            self._solver.solve(b.reshape(-1), x.reshape(-1))
        else:
            self._solver.solve(b, x)
        return x


def _pardiso_threads():
    """Threads for PARDISO: honour MKL's own variables, else the CPUs this process may use."""
    if any(v in os.environ for v in ("MKL_NUM_THREADS", "MKL_DOMAIN_NUM_THREADS", "OMP_NUM_THREADS")):
        return None
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):  # pragma: no cover - not Linux
        return max(1, os.cpu_count() or 1)


_PARDISO_SERIAL_MAX_N = 20_000

#: Below this many unknowns PARDISO orders by minimum degree, above by METIS nested dissection: on the
#: heat method's pairs of mesh matrices the minimum-degree analysis is 2-3 times faster and its factor
#: solves as fast up to 25k unknowns; at 40k its solves are 20% slower (docs/design/solvers.md).
PARDISO_MINIMUM_DEGREE_MAX_N = 30_000
_MKL_DOMAIN_PARDISO = ctypes.c_int(4)           # MKL_DOMAIN_PARDISO of mkl_service.h
_C_DOUBLE_P = ctypes.POINTER(ctypes.c_double)


_PARDISO_TEMPLATE = []       # the first PyPardisoSolver made: its loaded, prototyped library


def _pardiso_template():
    """pypardiso's solver object made once: its ``libmkl`` (``pardiso`` prototyped) serves every handle."""
    if not _PARDISO_TEMPLATE:
        point_pypardiso_at_mkl()
        solver = _MODULES["pardiso"].PyPardisoSolver(mtype=2)   # real symmetric positive definite
        if "PYPARDISO_MKL_RT" not in os.environ:
            # pypardiso searches the whole of sys.prefix for mkl_rt on every new solver when ctypes
            # cannot find it, which is slow: tell it where the first search found it
            path = getattr(solver.libmkl, "_name", None)
            if path and os.path.isabs(path):
                os.environ["PYPARDISO_MKL_RT"] = path
        _PARDISO_TEMPLATE.append(solver)
    return _PARDISO_TEMPLATE[0]


class _PardisoHandle:
    """A fresh PARDISO handle (``pt``) and ``iparm`` on the template's library: what the direct calls need."""

    __slots__ = ("libmkl", "pt", "iparm")

    def __init__(self, template):
        self.libmkl = template.libmkl
        self.pt = np.zeros(64, dtype=template._pt_type[1])      # PARDISO's opaque handle, zero before phase 11
        self.iparm = np.zeros(64, dtype=np.int32)


class _PardisoPattern:
    """One PARDISO handle and one analysed sparsity pattern, shared by up to ``maxfct`` numerical factors.

    PARDISO keeps several numerical factorizations of matrices with the same
    pattern in one handle (its ``maxfct`` / ``mnum`` arguments) after a
    single analysis (ordering and symbolic factorization, phase 11).  A lone
    matrix is the case ``maxfct = 1`` (analysis and factorization in one
    call, phase 12).  The handle's memory is released when the last
    factorization using it is gone.
    """

    def __init__(self, indptr, indices, maxfct):
        # Call MKL's pardiso() directly, with the library pypardiso loaded and prototyped: its public
        # solve() compares the whole matrix with a stored copy and rebuilds the 1-based index arrays
        # on every call, and a new PyPardisoSolver per matrix costs a library load.
        template = _pardiso_template()
        self.direct = all(hasattr(template, a) for a in ("_mkl_pardiso", "pt", "iparm", "_pt_type", "libmkl"))
        if self.direct:
            self.solver = _PardisoHandle(template)
        else:  # pragma: no cover - other pypardiso versions
            self.solver = _MODULES["pardiso"].PyPardisoSolver(mtype=2)
        self.n = len(indptr) - 1
        self.maxfct = maxfct
        self.threads, self.solve_threads = _pardiso_thread_counts(self.n)
        self.ia = (indptr + 1).astype(np.int32)   # PARDISO's default: 1-based indices
        self.ja = (indices + 1).astype(np.int32)
        self.perm = np.zeros(1, np.int32)
        # explicit parameters (iparm[0] = 1): MKL's defaults (iparm[0] = 0) give much slower solves
        ip = self.solver.iparm
        ip[:] = 0
        ip[0] = 1     # use the values below; 0 for everything else
        ip[1] = 0 if self.n < PARDISO_MINIMUM_DEGREE_MAX_N else 2   # ordering: minimum degree, or METIS
        ip[9] = 8     # pivot perturbation 1e-8 (not used for SPD)
        ip[17] = -1   # report nnz(L) in iparm[17]
        self._fixed = None

    def call(self, phase, mnum, a, b, x, nrhs):
        """One call of MKL's ``pardiso()`` for matrix number ``mnum`` (values ``a``): the error code.

        The ctypes arguments that never change (handle, pattern, ``iparm``,
        ...) are built once, on the first call.
        """
        s = self.solver
        if self._fixed is None:
            i32, p32 = ctypes.c_int32, ctypes.POINTER(ctypes.c_int32)
            self._fixed = (s.pt.ctypes.data_as(s.libmkl.pardiso.argtypes[0]),   # pt, as pypardiso declared it
                           ctypes.byref(i32(self.maxfct)), ctypes.byref(i32(2)),  # maxfct, mtype: real SPD
                           ctypes.byref(i32(self.n)), self.ia.ctypes.data_as(p32), self.ja.ctypes.data_as(p32),
                           self.perm.ctypes.data_as(p32), s.iparm.ctypes.data_as(p32),
                           ctypes.byref(i32(0)))                                 # msglvl
        pt, maxfct, mtype, n, ia, ja, perm, iparm, msglvl = self._fixed
        nt = self.solve_threads if phase == 33 else self.threads
        if nt is not None:
            try:
                s.libmkl.MKL_Domain_Set_Num_Threads(ctypes.c_int(nt), _MKL_DOMAIN_PARDISO)
            except AttributeError:  # pragma: no cover - MKL without the domain API
                self.threads = self.solve_threads = None
        err = ctypes.c_int32(0)
        call_args = (pt, maxfct, ctypes.byref(ctypes.c_int32(mnum)), mtype, ctypes.byref(ctypes.c_int32(phase)),
                     n, a.ctypes.data_as(_C_DOUBLE_P), ia, ja, perm, ctypes.byref(ctypes.c_int32(nrhs)), iparm,
                     msglvl, b.ctypes.data_as(_C_DOUBLE_P), x.ctypes.data_as(_C_DOUBLE_P), ctypes.byref(err))
        # the library's pardiso, as pypardiso prototyped it (ctypes returns the same function object)
        pardiso = s.libmkl.pardiso
        if phase == 33:                       # one thread: no OpenMP workers
            pardiso(*call_args)
        else:
            # the threaded factorization's workers would spin afterwards (KMP_BLOCKTIME), slowing
            # whatever runs next on the other cores (see quiet_openmp)
            with quiet_openmp():
                pardiso(*call_args)
        return err.value

    def release(self):
        s = getattr(self, "solver", None)
        if s is None:
            return
        try:
            if self.direct:
                dummy = np.zeros(1)
                self.call(-1, 1, dummy, dummy, dummy, 1)   # release the memory of every matrix of the handle
            else:  # pragma: no cover
                s.free_memory(everything=True)
        except Exception:
            pass
        finally:
            self.solver = None

    def __del__(self):
        self.release()


def _pardiso_thread_counts(n):
    """(factorization threads, solve threads) of the PARDISO domain, set per call (``None``: MKL's own).

    ``MKL_NUM_THREADS``, ``MKL_DOMAIN_NUM_THREADS`` or ``OMP_NUM_THREADS``
    in the environment take precedence.  Otherwise the factorization runs
    on one thread below ``_PARDISO_SERIAL_MAX_N`` unknowns (threads cost
    more than they save there) and on every usable CPU above; solves run
    on one thread: the triangular solves synchronise the threads at every
    level of the elimination tree, which is slow when other processes
    keep the cores busy (docs/design/solvers.md).
    """
    nt = _pardiso_threads()
    if nt is None:
        return None, None
    return (1 if n < _PARDISO_SERIAL_MAX_N else nt), 1


def _pardiso_error(err):
    return np.linalg.LinAlgError(
        f"PARDISO could not factor the matrix (error {err}; -4 means a zero or negative "
        "pivot: the matrix is not positive definite)")


class _PardisoFactorization(Factorization):
    """MKL PARDISO (real SPD mode) through pypardiso's handle, called directly where possible.

    Alone (``pattern`` None) it analyses and factors ``A`` in one call; made
    by :func:`factorize_shared` it is factor number ``mnum`` of a
    :class:`_PardisoPattern` whose analysis is already done.  PARDISO's SPD
    mode reads the upper triangle, CSR, sorted, with the full diagonal
    (``factorize`` checked that the diagonal is positive, so every row has
    its diagonal entry).
    """

    backend = "pardiso"

    def __init__(self, A, pattern=None, mnum=1, values=None):
        super().__init__(A)
        if pattern is None:
            U = sp.triu(A, format="csr")
            U.sort_indices()
            pattern, values = _PardisoPattern(U.indptr, U.indices, 1), U.data
        self._pattern, self._mnum = pattern, mnum
        self._a = np.ascontiguousarray(values, dtype=np.float64)
        if not pattern.direct:  # pragma: no cover - other pypardiso versions
            self._U = sp.csr_matrix((self._a, pattern.ja - 1, pattern.ia - 1), shape=A.shape)
            err = self._factor_public(_MODULES["pardiso"])
        else:
            dummy = np.zeros(self.n)
            err = pattern.call(12 if pattern.maxfct == 1 else 22, mnum, self._a, dummy, dummy.copy(), 1)
        if err != 0:
            if pattern.maxfct == 1:
                pattern.release()
            raise _pardiso_error(err)

    def _factor_public(self, pypardiso):  # pragma: no cover - other pypardiso versions
        """The factorization through pypardiso's public ``factorize``: the error code (0 on success)."""
        try:
            self._pattern.solver.factorize(self._U)
        except pypardiso.pardiso_wrapper.PyPardisoError as exc:
            return exc.value
        return 0

    def _solve_real(self, b):
        if not self._pattern.direct:  # pragma: no cover
            return self._pattern.solver.solve(self._U, np.asfortranarray(b))
        b = np.asfortranarray(b, dtype=np.float64)
        return self._solve_into(b, np.empty_like(b, order="F"))

    def _solve_into(self, b, x):
        if not self._pattern.direct:  # pragma: no cover
            x[...] = self._solve_real(b)
            return x
        err = self._pattern.call(33, self._mnum, self._a, b, x, 1 if b.ndim == 1 else b.shape[1])
        if err != 0:
            raise np.linalg.LinAlgError(f"PARDISO solve failed with error {err}")
        return x


def _qdldl_solver(indptr, indices, data, n, check_definite=True):
    """A ``qdldl.Solver`` of the matrix whose upper triangle is the CSC arrays given; LinAlgError unless it is SPD.

    QDLDL factors quasi-definite matrices as ``P^T L D L^T P`` without
    complaint when ``D`` has negative entries, so the pivots are checked
    here (reading them back copies the factor: a quarter of an ordering
    and factorization at 700 unknowns) unless ``check_definite`` is False.
    """
    U = sp.csc_matrix((data, indices, indptr), shape=(n, n))
    solver = _MODULES["qdldl"].Solver(U, upper=True)
    if check_definite:
        _check_qdldl_pivots(solver)
    return solver


def _check_qdldl_pivots(solver):
    d = solver.factors()[1]
    if d.size and not (np.isfinite(d).all() and d.min() > 1e-13 * np.abs(d).max()):
        raise np.linalg.LinAlgError(
            f"matrix is not positive definite (smallest LDL^T pivot {d.min():.3g}, largest {np.abs(d).max():.3g})")


class _QdldlSlot:
    """One ``qdldl.Solver`` (ordering and symbolic factorization done) shared by matrices of one pattern.

    It holds one numerical factor at a time: ``holder`` is the
    factorization whose matrix it holds.
    """

    __slots__ = ("solver", "holder")

    def __init__(self, solver, holder):
        self.solver, self.holder = solver, holder


class _QdldlFactorization(Factorization):
    """QDLDL's simplicial LDL^T after an AMD ordering (``qdldl.Solver``); cheapest on small matrices.

    Alone it orders and factors ``A`` at once. Made by
    :func:`factorize_shared`, the factorizations share one solver (one
    ordering and symbolic factorization): the first matrix is factored at
    once, every other one numerically, in place, when it is first solved
    (its pivots are checked then). A factorization that finds the shared
    solver holding another matrix after it has held its own gets a solver
    of its own (one more ordering), so that alternating solves do not
    re-factor every time.
    """

    backend = "qdldl"
    best_columns = 1            # one right-hand side per call: a column loop

    def __init__(self, A, upper=None, slot=None, check_definite=True):
        super().__init__(A)
        if upper is None:
            upper = _upper_on_one_pattern([A], lower=True)
            upper = upper[0], upper[1], upper[2][0]
        self._upper = upper                  # (indptr, indices, data) of the upper triangle, CSC
        self._own = None
        self._slot = slot
        self._held = False
        self._check = check_definite
        if slot is None:
            self._own = _qdldl_solver(*upper, self.n, check_definite)
        elif slot.solver is None:            # the first of a shared set: order and factor now
            slot.solver, slot.holder = _qdldl_solver(*upper, self.n, check_definite), self
            self._held = True

    def _solver(self):
        if self._own is not None:
            return self._own
        slot = self._slot
        if slot.holder is self:
            return slot.solver
        t0 = time.perf_counter()
        if self._held:                       # factored there before: alternation, take a solver of its own
            self._own = _qdldl_solver(*self._upper, self.n, False)       # checked when first factored
            solver = self._own
        else:
            indptr, indices, data = self._upper
            try:
                slot.solver.update(sp.csc_matrix((data, indices, indptr), shape=self.shape), upper=True)
                if self._check:
                    _check_qdldl_pivots(slot.solver)
            except (np.linalg.LinAlgError, RuntimeError, ValueError) as exc:
                slot.holder = None           # its factor is now neither matrix's
                raise _factorization_failed("qdldl", exc) from exc
            slot.holder, self._held, solver = self, True, slot.solver
        self.factor_seconds += time.perf_counter() - t0
        return solver

    def _solve_real(self, b):
        return self._solve_into(b, np.empty(b.shape, order="F"))

    def _solve_into(self, b, x):
        solver = self._solver()
        if b.ndim == 1:
            x[:] = solver.solve(b)
        else:
            for j in range(b.shape[1]):
                x[:, j] = solver.solve(b[:, j])
        return x


def _cg_rtol_name():
    import inspect

    try:
        return "rtol" if "rtol" in inspect.signature(sla.cg).parameters else "tol"  # scipy < 1.12: tol
    except (TypeError, ValueError):  # pragma: no cover
        return "rtol"


_CG_RTOL = _cg_rtol_name()


class _AmgFactorization(Factorization):
    """Not a factorization: a smoothed-aggregation AMG hierarchy used as a CG preconditioner."""

    backend = "amg"

    def __init__(self, A, rtol=1e-12, maxiter=None):
        super().__init__(A)
        pyamg = _MODULES["amg"]
        self._A = A.tocsr(copy=True)
        self.rtol = float(rtol)
        self.maxiter = maxiter
        self._ml = pyamg.smoothed_aggregation_solver(self._A, symmetry="hermitian")
        self._M = self._ml.aspreconditioner(cycle="V")
        self.iterations = []

    def _solve_real(self, b):
        cols = b[:, None] if b.ndim == 1 else b
        out = np.empty(cols.shape)
        self.iterations = []
        for j in range(cols.shape[1]):
            rhs = np.ascontiguousarray(cols[:, j])
            if not rhs.any():
                out[:, j] = 0.0
                self.iterations.append(0)
                continue
            it = [0]

            def cb(_xk, it=it):
                it[0] += 1

            x, info = sla.cg(self._A, rhs, atol=0.0, M=self._M, callback=cb,
                             maxiter=self.maxiter if self.maxiter is not None else max(1000, self.n),
                             **{_CG_RTOL: self.rtol})
            if info != 0 or not np.all(np.isfinite(x)):
                res = np.linalg.norm(self._A @ x - rhs) / np.linalg.norm(rhs)
                raise np.linalg.LinAlgError(
                    f"AMG-preconditioned CG did not reach rtol={self.rtol:g} (info={info}, relative "
                    f"residual {res:.3g}); is the matrix positive definite?")
            out[:, j] = x
            self.iterations.append(it[0])
        return out[:, 0] if b.ndim == 1 else out


_CLASSES = {
    "scipy": _ScipyFactorization,
    "cholespy": _CholespyFactorization,
    "pardiso": _PardisoFactorization,
    "qdldl": _QdldlFactorization,
    "amg": _AmgFactorization,
}


def factorize(A, backend="auto", *, check_symmetric=True, rtol=1e-12, maxiter=None):
    """Factor a sparse symmetric positive definite matrix for repeated solves.

    Parameters
    ----------
    A : sparse matrix or array_like, shape (n, n)
        Symmetric positive definite, finite, real.  Any scipy sparse format
        (or a dense array).  It is never modified; backends that need another
        format or index type work on a copy.  Positive *semi*-definite
        matrices such as a closed mesh's cotan Laplacian are singular: add
        Dirichlet data (:class:`DirichletSolver`) or regularise first.
    backend : {"auto", "scipy", "cholespy", "pardiso", "qdldl", "amg"}
        ``"auto"`` takes cholespy below :data:`AUTO_SMALL_N` unknowns when it
        is installed (its solves cost less per call there), else the first
        installed backend of :data:`AUTO_ORDER` (``pardiso``, ``cholespy``,
        ``scipy``): PARDISO is the fastest to factor at every size and about
        as fast as cholespy to solve.  ``.backend`` of the result tells
        which (:func:`auto_backend` says it beforehand).  ``"amg"`` is
        iterative and never chosen by ``"auto"``.  The measured factor and
        solve times of every backend are in ``docs/design/solvers.md``
        (``benchmarks/bench_linear.py``).
    check_symmetric : bool
        Raise ``ValueError`` if ``max|A - A^T| > 1e-10 max|A|`` (costs one
        transpose; the Cholesky backends read only one triangle).
    rtol, maxiter :
        Only for ``backend="amg"``: CG stops at relative residual
        ``||b - A x|| <= rtol ||b||`` (default 1e-12) or after ``maxiter``
        iterations (default ``max(1000, n)``), raising ``LinAlgError`` then.

    Returns
    -------
    Factorization
        ``.solve(b)`` for ``b`` of shape ``(n,)`` or ``(n, k)`` (same shape
        returned), ``.solve_into(b, x)``, ``.rhs_order``,
        ``.best_columns``, ``.backend``, ``.n``, ``.factor_seconds``.

    Raises
    ------
    ValueError
        Unknown or uninstalled backend (the message lists the installed
        ones), non-square, non-finite, complex or non-symmetric ``A``.
    numpy.linalg.LinAlgError
        ``A`` is not (numerically) positive definite.

    Examples
    --------
    >>> import numpy as np, scipy.sparse as sp
    >>> from halfedge.solvers import factorize
    >>> A = sp.diags([[-1.0] * 3, [4.0] * 4, [-1.0] * 3], [-1, 0, 1]).tocsr()
    >>> fac = factorize(A, backend="scipy")
    >>> x = fac.solve(np.ones(4))
    >>> bool(np.abs(A @ x - 1.0).max() < 1e-14)
    True
    """
    M = _as_square_csr(A, check_symmetric=check_symmetric)
    return _factorize_checked(M, _resolve_backend(backend, M.shape[0]), True, rtol, maxiter)


def _positive_diagonal(M, what="matrix", entry="A"):
    """The diagonal of ``M``; LinAlgError naming the first entry that is not positive."""
    diag = M.diagonal()
    if diag.size and not np.all(diag > 0):
        i = int(np.flatnonzero(~(diag > 0))[0])
        raise np.linalg.LinAlgError(
            f"{what} is not positive definite: diagonal entry {entry}[{i}, {i}] = {diag[i]:.3g} <= 0")
    return diag


def _factorize_checked(M, name, check_kernel=False, rtol=1e-12, maxiter=None):
    """:func:`factorize` of a validated canonical CSR ``M`` with backend ``name`` (resolved)."""
    diag = _positive_diagonal(M)
    if check_kernel:
        _check_constant_kernel(M, diag)
    t0 = time.perf_counter()
    if M.shape[0] == 0:
        fac = _EmptyFactorization(M, name)
    elif name == "amg":
        fac = _AmgFactorization(M, rtol=rtol, maxiter=maxiter)
    else:
        try:
            fac = _CLASSES[name](M)
        except (np.linalg.LinAlgError, RuntimeError, ValueError, ArithmeticError) as exc:
            raise _factorization_failed(name, exc) from exc
    fac.factor_seconds = time.perf_counter() - t0
    return fac


def factorize_shared(matrices, backend="auto", *, check_symmetric=True, check_kernel=True, check_definite=True):
    """Factor several symmetric positive definite matrices of one size, sharing the ordering where possible.

    With PARDISO the matrices are put on the union of their sparsity
    patterns (explicit zeros where one lacks an entry) and analysed once
    (fill-reducing ordering and symbolic factorization); each then costs
    one numerical factorization.  The heat method's ``M + t L`` and ``L``
    are such a pair: the analysis is about two thirds of a factorization
    there (``docs/design/solvers.md``).  With QDLDL the matrices share one
    solver (one AMD ordering and symbolic factorization): the first is
    factored now, each other one numerically, in place, when it is first
    solved, so a matrix after the first that is not positive definite
    raises ``LinAlgError`` at its first solve (and the factorizations of one
    set must not solve from several threads at once: one may be re-factoring
    the shared solver). The other backends factor each matrix on its own,
    exactly as :func:`factorize` does.

    Parameters
    ----------
    matrices : sequence of sparse matrices, each shape (n, n)
        Symmetric positive definite, finite, real, all of the same ``n``
        (same pattern not required).  Never modified.
    backend : str
        As for :func:`factorize` (``"auto"`` resolved once, for ``n``); not ``"amg"``.
    check_symmetric : bool
        As for :func:`factorize`.
    check_kernel : bool
        Raise ``LinAlgError`` for a connected block of rows that all sum to
        0 (a Laplacian without Dirichlet data), as :func:`factorize` always
        does. A caller whose systems are regular by construction (the heat
        method's, with one pinned vertex per component) skips the
        connected-components pass it costs; a singular matrix then fails in
        the factorization or gives a meaningless solution.
    check_definite : bool
        QDLDL only (the other backends always detect it): read the pivots
        of each LDL^T factor back and raise ``LinAlgError`` unless all are
        positive. QDLDL factors an indefinite matrix without complaint; a
        caller whose matrices are positive definite by construction skips
        the copy of the factor this costs.

    Returns
    -------
    list of Factorization
        One per matrix, in order; each solves on its own.  ``factor_seconds``
        of each includes an equal share of the common analysis.

    Raises
    ------
    ValueError
        As :func:`factorize`; also matrices of different sizes, an empty
        sequence, or ``backend="amg"``.
    numpy.linalg.LinAlgError
        One of the matrices is not (numerically) positive definite (the
        message says which, by its position).

    Examples
    --------
    >>> import numpy as np, scipy.sparse as sp
    >>> from halfedge.solvers import factorize_shared
    >>> A = sp.diags([[-1.0] * 3, [4.0] * 4, [-1.0] * 3], [-1, 0, 1]).tocsr()
    >>> first, second = factorize_shared([A, A + sp.eye(4)], backend="scipy")
    >>> bool(np.abs((A + sp.eye(4)) @ second.solve(np.ones(4)) - 1.0).max() < 1e-14)
    True
    """
    mats = [_as_square_csr(A, check_symmetric=check_symmetric, what=f"matrices[{i}]")
            for i, A in enumerate(matrices)]
    if not mats:
        raise ValueError("factorize_shared: no matrices given")
    n = mats[0].shape[0]
    if any(M.shape[0] != n for M in mats):
        raise ValueError(f"factorize_shared: the matrices differ in size: {[M.shape for M in mats]}")
    name = _resolve_backend(backend, n)
    if name == "amg":
        raise ValueError("factorize_shared: backend 'amg' is iterative, there is nothing to share; use factorize")
    if name == "qdldl" and n and len(mats) > 1:
        if check_kernel:
            for i, M in enumerate(mats):
                _check_constant_kernel(M, _positive_diagonal(M, f"matrices[{i}]", ""))
        t0 = time.perf_counter()
        indptr, indices, values = _upper_on_one_pattern(mats, lower=True)
        slot, out = _QdldlSlot(None, None), []
        for i, (M, V) in enumerate(zip(mats, values)):
            if not check_kernel:
                _positive_diagonal(M, f"matrices[{i}]", "")
            try:
                fac = _QdldlFactorization(M, (indptr, indices, V), slot, check_definite)
            except (np.linalg.LinAlgError, RuntimeError, ValueError) as exc:
                raise _factorization_failed(name, np.linalg.LinAlgError(f"matrices[{i}]: {exc}")) from exc
            fac.factor_seconds = time.perf_counter() - t0 if i == 0 else 0.0
            t0 = time.perf_counter()
            out.append(fac)
        return out
    if name != "pardiso" or n == 0 or len(mats) == 1:
        if not check_kernel:
            return [_factorize_checked(M, name) for M in mats]
        return [factorize(M, name, check_symmetric=False) for M in mats]
    for i, M in enumerate(mats):
        diag = _positive_diagonal(M, f"matrices[{i}]", "")
        if check_kernel:
            _check_constant_kernel(M, diag)
    t0 = time.perf_counter()
    indptr, indices, values = _upper_on_one_pattern(mats)
    pattern = _PardisoPattern(indptr, indices, len(mats))
    if not pattern.direct:  # pragma: no cover - other pypardiso versions: no shared handle
        return [factorize(M, name, check_symmetric=False) for M in mats]
    dummy = np.zeros(n)
    err = pattern.call(11, 1, values[0], dummy, dummy.copy(), 1)
    if err != 0:
        pattern.release()
        raise _factorization_failed(name, _pardiso_error(err))
    analysis = time.perf_counter() - t0
    out = []
    for i, (M, V) in enumerate(zip(mats, values)):
        t1 = time.perf_counter()
        try:
            fac = _PardisoFactorization(M, pattern, i + 1, V)
        except np.linalg.LinAlgError as exc:
            raise _factorization_failed(name, np.linalg.LinAlgError(f"matrices[{i}]: {exc}")) from exc
        fac.factor_seconds = time.perf_counter() - t1 + analysis / len(mats)
        out.append(fac)
    return out


def _upper_on_one_pattern(mats, lower=False):
    """The upper triangles of canonical CSR matrices on one pattern: (indptr, indices, [data per matrix]).

    Matrices of one pattern (the heat method's, whose decoupled rows keep
    explicit zeros) share it as it is; otherwise the union of the patterns
    is built, with explicit zeros where a matrix lacks an entry. With
    ``lower=True`` the lower triangles instead: for a symmetric matrix
    these are the CSC arrays of its upper triangle (what QDLDL reads).
    """
    first, n = mats[0], mats[0].shape[0]
    if all(np.array_equal(M.indptr, first.indptr) and np.array_equal(M.indices, first.indices) for M in mats[1:]):
        rows = np.repeat(np.arange(n), np.diff(first.indptr))
        keep = first.indices <= rows if lower else first.indices >= rows
        indptr = np.zeros(n + 1, dtype=first.indices.dtype)       # scipy's index type: no conversion later
        np.cumsum(np.bincount(rows[keep], minlength=n), out=indptr[1:])
        return indptr, first.indices[keep], [M.data[keep] for M in mats]
    triangles = [(sp.tril if lower else sp.triu)(M, format="coo") for M in mats]
    rows = np.concatenate([U.row for U in triangles])
    cols = np.concatenate([U.col for U in triangles])
    sizes = np.cumsum([0] + [U.nnz for U in triangles])
    values = []
    for i, U in enumerate(triangles):
        data = np.zeros(sizes[-1])
        data[sizes[i]:sizes[i + 1]] = U.data
        # the same (row, col) list for every matrix: the same sorted, summed pattern (zeros kept)
        values.append(sp.csr_matrix((data, (rows, cols)), shape=(n, n)))
    return values[0].indptr, values[0].indices, [V.data for V in values]


def _factorization_failed(name: str, exc: Exception) -> np.linalg.LinAlgError:
    """A LinAlgError naming the backend that failed, why, and what to try."""
    others = [b for b in available_backends() if b not in (name, "amg")]
    text = str(exc) or type(exc).__name__
    return np.linalg.LinAlgError(
        f"the {name} backend could not factor the matrix "
        f"({'' if isinstance(exc, np.linalg.LinAlgError) else type(exc).__name__ + ': '}{text}); check that it is symmetric positive definite (a Laplacian needs Dirichlet data or "
        f"regularisation such as L + eps M, and degenerate faces can make it indefinite: see "
        f"halfedge.operators.degenerate_faces)" + (f", or try backend={others[0]!r}" if others else ""))


class _EmptyFactorization(Factorization):
    def __init__(self, A, name):
        super().__init__(A)
        self.backend = name

    def _solve_real(self, b):
        return np.zeros(b.shape)


# ----------------------------------------------------------------------------------------------
# Dirichlet problems
# ----------------------------------------------------------------------------------------------

class DirichletSolver:
    """Solve ``A x = b`` with prescribed values ``x[fixed] = values``, factoring once.

    The fixed rows and columns are eliminated: the free block ``A_ff`` is
    factored at construction and each :meth:`solve` computes
    ``A_ff x_f = b_f - A_fc values``.

    Parameters
    ----------
    A : sparse matrix, shape (n, n)
        Symmetric; ``A_ff`` (the rows and columns not fixed) must be positive
        definite.  For a cotan Laplacian that means at least one fixed vertex
        in every connected component.  Not modified.
    fixed : array_like
        Boolean mask of shape (n,) or integer indices (no duplicates, each in
        ``0 <= i < n``; negative indices are rejected).  The order of indices
        is the order of ``values`` in :meth:`solve`.
    backend : str
        As for :func:`factorize`.
    **kwargs :
        Passed to :func:`factorize` (``check_symmetric``, ``rtol``, ``maxiter``).

    Attributes
    ----------
    n : int
    fixed : ndarray of int64, shape (n_fixed,)
    free : ndarray of int64, shape (n - n_fixed,)
    factorization : Factorization
        Of ``A_ff``.
    backend : str
    factor_seconds : float
    """

    def __init__(self, A, fixed, backend="auto", **kwargs):
        M = _as_square_csr(A, check_symmetric=kwargs.pop("check_symmetric", True))
        n = M.shape[0]
        self.n = n
        self.fixed = vertex_index_array(fixed, n, "fixed")
        mask = np.zeros(n, bool)
        mask[self.fixed] = True
        self.free = np.flatnonzero(~mask)
        t0 = time.perf_counter()
        rows = M[self.free]
        self._A_ff = rows[:, self.free]
        self._A_fc = rows[:, self.fixed].tocsr()
        try:
            self.factorization = factorize(self._A_ff, backend, check_symmetric=False, **kwargs)
        except np.linalg.LinAlgError:
            self._check_every_block_is_fixed(M)   # a clearer message in the caller's ids, if that is the cause
            raise
        self.factor_seconds = time.perf_counter() - t0
        self.backend = self.factorization.backend

    def _check_every_block_is_fixed(self, M) -> None:
        """Raise naming the unknowns (original ids) of a connected block of A with no fixed unknown.

        A Laplacian restricted to such a block has constants in its kernel; the
        factorization refuses it, naming rows of the reduced matrix. Called
        only once a factorization has failed, so it costs nothing otherwise.
        """
        if self.fixed.size == 0 or M.shape[0] == 0:
            return
        ncomp, labels = connected_components(M, directed=False)
        if ncomp == 1:
            return
        has_fixed = np.zeros(ncomp, bool)
        has_fixed[labels[self.fixed]] = True
        free_blocks = np.flatnonzero(~has_fixed)
        rowsum = np.abs(np.asarray(M.sum(axis=1)).ravel())
        diag = np.abs(M.diagonal())
        for c in free_blocks.tolist():
            members = np.flatnonzero(labels == c)
            if np.all(rowsum[members] <= 1e-10 * np.maximum(diag[members], 1e-300)):
                raise np.linalg.LinAlgError(
                    f"connected block {c} of the matrix (unknowns {members[:5].tolist()}"
                    f"{'...' if members.size > 5 else ''}, {members.size} in all) has no fixed unknown, and its rows "
                    "sum to zero: the solution is only defined up to a constant there; fix at least one unknown "
                    "(vertex) per connected component")

    def solve(self, b=None, values=0.0):
        """Solve with Dirichlet values.

        Parameters
        ----------
        b : array_like, shape (n,) or (n, k), optional
            Right-hand side; its entries at fixed rows are ignored.  ``None``
            means zero.
        values : scalar or array_like, shape (n_fixed,) or (n_fixed, k)
            Values at ``fixed`` (in its order).  A scalar or a 1-D array is
            used for every column.

        Returns
        -------
        x : ndarray, shape (n,) or (n, k)
            ``x[fixed] == values`` exactly and the free rows of ``A x = b``
            hold.  Two-dimensional if ``b`` or ``values`` is.
        """
        n, nc = self.n, self.fixed.size
        vals = np.asarray(values)
        if not (np.issubdtype(vals.dtype, np.number) or vals.dtype == np.bool_):
            raise ValueError(f"values must be numeric, got dtype {vals.dtype}")
        if vals.ndim == 0:
            vals = np.full(nc, vals.item())
        elif vals.ndim > 2 or vals.shape[0] != nc:
            raise ValueError(f"values must be a scalar or have shape ({nc},) or ({nc}, k), got {vals.shape}")
        if not np.all(np.isfinite(vals)):
            raise ValueError("values has non-finite entries")
        if b is None:
            b = np.zeros((n, vals.shape[1]) if vals.ndim == 2 else n)
        b = _check_rhs(b, n)
        k = None
        if b.ndim == 2:
            k = b.shape[1]
        if vals.ndim == 2:
            if k is not None and vals.shape[1] != k:
                raise ValueError(f"values has {vals.shape[1]} columns but b has {k}")
            k = vals.shape[1]
        if k is not None:
            if b.ndim == 1:
                b = np.repeat(b[:, None], k, axis=1)
            if vals.ndim == 1:
                vals = np.repeat(vals[:, None], k, axis=1)
        dtype = np.result_type(b.dtype, vals.dtype, np.float64)
        rhs = b[self.free] - self._A_fc @ vals if nc else b[self.free]
        x = np.empty(b.shape, dtype=dtype)
        x[self.free] = self.factorization.solve(rhs)
        x[self.fixed] = vals
        return x

    __call__ = solve

    def __repr__(self):
        return (f"<DirichletSolver backend={self.backend!r} n={self.n} n_fixed={self.fixed.size} "
                f"factor_seconds={self.factor_seconds:.3g}>")


def solve_dirichlet(A, b, fixed, values, backend="auto", **kwargs):
    """Solve ``A x = b`` subject to ``x[fixed] = values`` (one shot).

    Eliminates the fixed rows and columns, solves
    ``A_ff x_f = b_f - A_fc values`` and returns the full vector.  For many
    solves with the same ``A`` and ``fixed`` use :class:`DirichletSolver`.

    Parameters
    ----------
    A : sparse matrix, shape (n, n)
        Symmetric, with ``A_ff`` positive definite (see :class:`DirichletSolver`).
    b : array_like, shape (n,) or (n, k), or None
        Right-hand side; entries at fixed rows are ignored.
    fixed : array_like
        Boolean mask (n,) or integer indices without duplicates.
    values : scalar or array_like, shape (n_fixed,) or (n_fixed, k)
    backend : str
        As for :func:`factorize`.

    Returns
    -------
    x : ndarray, shape (n,) or (n, k)
        With ``x[fixed] == values``.
    """
    return DirichletSolver(A, fixed, backend=backend, **kwargs).solve(b, values)
