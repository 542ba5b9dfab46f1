"""Sparse matrix times dense block products, through MKL's sparse BLAS when MKL is installed.

The heat method's batches multiply fixed sparse matrices (the gradient
``G``, 2F x V, and ``-div / 2``, V x 2F) by blocks of 16 to 32 columns.
scipy's ``csr @ dense`` is single-threaded and returns a fresh array every
call; MKL's inspector-executor routine ``mkl_sparse_d_mm`` writes into a
given array and is several times faster there (docs/design/solvers.md).
MKL comes with pypardiso (the default install on x86_64); without it, or
with MKL's 64-bit-integer interface selected, :class:`SparseProduct` falls
back to scipy.  Both give the same sums up to rounding (1e-16 relative).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import sys

import numpy as np
import scipy.sparse as sp

__all__ = ["SparseProduct", "mkl_library", "load_mkl_runtime", "point_pypardiso_at_mkl", "openmp_runtime",
           "quiet_openmp"]

_SPARSE_INDEX_BASE_ZERO = 0
_SPARSE_OPERATION_NON_TRANSPOSE = 10
_SPARSE_MATRIX_TYPE_GENERAL = 20
_SPARSE_LAYOUT_ROW_MAJOR = 101
_SPARSE_STATUS_SUCCESS = 0


class _MatrixDescr(ctypes.Structure):
    _fields_ = [("type", ctypes.c_int), ("mode", ctypes.c_int), ("diag", ctypes.c_int)]


_GENERAL = _MatrixDescr(_SPARSE_MATRIX_TYPE_GENERAL, 0, 0)
_LIB = None            # None: not looked for yet; False: not available


_NAMES = ("libmkl_rt.so.2", "libmkl_rt.so.3", "libmkl_rt.so", "mkl_rt.2.dll", "mkl_rt.dll",
          "libmkl_rt.2.dylib", "libmkl_rt.dylib")


def _wheel_paths():
    """Existing mkl_rt files where the mkl wheel (a dependency of pypardiso) puts them.

    That is ``<prefix>/lib`` (``Library/bin`` on Windows), which the loader
    does not search: looked at before the system paths.
    """
    for prefix in dict.fromkeys((sys.prefix, sys.base_prefix)):
        for folder in ("lib", os.path.join("Library", "bin")):
            for name in _NAMES:
                path = os.path.join(prefix, folder, name)
                if os.path.exists(path):
                    yield path


def _candidate_paths():
    env = os.environ.get("PYPARDISO_MKL_RT")
    if env:
        yield env
    yield from _wheel_paths()
    yield from _NAMES
    found = ctypes.util.find_library("mkl_rt")
    if found:
        yield found


def point_pypardiso_at_mkl():
    """Set ``PYPARDISO_MKL_RT`` to the mkl wheel's ``mkl_rt`` if it is unset and that file exists.

    pypardiso looks for ``mkl_rt`` with ``ctypes.util.find_library`` and,
    failing that (the usual case with the mkl wheel, whose ``<prefix>/lib``
    the loader does not search), walks the whole of ``sys.prefix``: about
    2 s in a fresh process here.  Looking in ``<prefix>/lib`` first costs a
    few ``stat`` calls.  An existing ``PYPARDISO_MKL_RT`` is left as it is.
    """
    if "PYPARDISO_MKL_RT" not in os.environ:
        path = next(_wheel_paths(), None)
        if path is not None:
            os.environ["PYPARDISO_MKL_RT"] = path


def load_mkl_runtime():
    """MKL's runtime library as a fresh ``ctypes.CDLL``, or None (absent, or its ILP64 interface selected)."""
    if "ILP64" in os.environ.get("MKL_INTERFACE_LAYER", "").upper():
        return None                     # 64-bit MKL_INT: the int32 arrays below would be misread
    for path in _candidate_paths():
        try:
            return ctypes.CDLL(path)
        except OSError:
            continue
    try:                                # pypardiso's own search (slow: it walks sys.prefix)
        import pypardiso
        path = getattr(pypardiso.PyPardisoSolver().libmkl, "_name", None)
        return ctypes.CDLL(path) if path else None
    except Exception:
        return None


def mkl_library():
    """MKL's runtime library (``mkl_rt``) with the sparse BLAS prototypes set, or None.

    Loaded once: a private ``ctypes.CDLL`` instance, so the argument types
    set here do not touch other users of the same library (pypardiso).
    """
    global _LIB
    if _LIB is None:
        lib = load_mkl_runtime()
        try:
            i32, vp = ctypes.c_int32, ctypes.c_void_p
            lib.mkl_sparse_d_create_csr.argtypes = [ctypes.POINTER(vp), ctypes.c_int, i32, i32, vp, vp, vp, vp]
            lib.mkl_sparse_d_mm.argtypes = [ctypes.c_int, ctypes.c_double, vp, _MatrixDescr, ctypes.c_int,
                                            vp, i32, i32, ctypes.c_double, vp, i32]
            lib.mkl_sparse_set_mm_hint.argtypes = [vp, ctypes.c_int, _MatrixDescr, ctypes.c_int, i32, i32]
            lib.mkl_sparse_optimize.argtypes = [vp]
            lib.mkl_sparse_destroy.argtypes = [vp]
        except AttributeError:          # no library, or an MKL without these entry points
            lib = None
        _LIB = lib if lib is not None else False
    return _LIB or None


_IOMP = None          # not found (yet): MKL loads its OpenMP runtime on its first threaded call


def openmp_runtime():
    """Intel's OpenMP runtime if MKL has loaded it (never loads it), with the blocktime calls; or None.

    Looked up again on every call until found (a failed lookup costs a few
    microseconds, and only PARDISO's one-off phases ask).
    """
    global _IOMP
    if _IOMP is None:
        lib = None
        noload = getattr(os, "RTLD_NOLOAD", None)
        names = ("libiomp5.so", "libiomp5.dylib") if noload is not None else ("libiomp5md.dll",)
        for name in names:
            try:
                lib = ctypes.CDLL(name, mode=noload if noload is not None else ctypes.DEFAULT_MODE)
                lib.kmp_get_blocktime.restype = ctypes.c_int
                lib.kmp_set_blocktime.argtypes = [ctypes.c_int]
                break
            except (OSError, AttributeError):
                lib = None
        _IOMP = lib
    return _IOMP


class quiet_openmp:
    """Context: OpenMP regions that this thread starts inside let their workers sleep at once.

    After a parallel region, Intel's OpenMP workers spin for ``KMP_BLOCKTIME``
    (200 ms by default) before sleeping, which slows whatever runs next on
    the other cores (e.g. cholespy's solves right after a threaded PARDISO
    factorization).  Inside this context the blocktime is 0 (the regions' workers
    read it when the region starts); the caller's own setting is restored
    on exit.  Used around PARDISO's threaded phases (one-off), not around
    the products of a batch, whose workers are better kept spinning.  Does
    nothing when MKL runs on another threading layer (GNU, TBB, sequential).
    """

    __slots__ = ("_lib", "_before")

    def __enter__(self):
        self._lib = lib = openmp_runtime()
        if lib is not None:
            self._before = lib.kmp_get_blocktime()
            lib.kmp_set_blocktime(0)
        return self

    def __exit__(self, *exc):
        if self._lib is not None:
            self._lib.kmp_set_blocktime(self._before)
        return False


class SparseProduct:
    """``A @ B`` for a fixed sparse ``A`` and C-ordered dense blocks ``B``.

    Parameters
    ----------
    A : sparse matrix, shape (m, n)
        Copied (as CSR, int32 indices); later changes to ``A`` are not seen.
    expected_columns : int
        Typical number of columns of ``B``: a hint for MKL's optimisation.

    Notes
    -----
    MKL runs the product on its own threads (``MKL_NUM_THREADS``; all
    cores by default: ``MKL_Set_Num_Threads_Local(1)`` did not make it
    sequential).

    Attributes
    ----------
    uses_mkl : bool
        Whether products go through MKL (else scipy).
    """

    def __init__(self, A, expected_columns=16):
        A = sp.csr_matrix(A, dtype=np.float64, copy=True)
        A.sort_indices()
        self.shape = A.shape
        self._A = A
        self._handle = None
        lib = mkl_library()
        if lib is None or A.nnz >= 2**31 or max(A.shape) >= 2**31:
            return
        self._indptr = A.indptr.astype(np.int32)
        self._indices = A.indices.astype(np.int32)
        self._data = np.ascontiguousarray(A.data)
        handle = ctypes.c_void_p()
        status = lib.mkl_sparse_d_create_csr(
            ctypes.byref(handle), _SPARSE_INDEX_BASE_ZERO, A.shape[0], A.shape[1],
            self._indptr.ctypes.data, self._indptr.ctypes.data + 4, self._indices.ctypes.data,
            self._data.ctypes.data)
        if status != _SPARSE_STATUS_SUCCESS:
            return
        self._lib = lib
        self._handle = handle
        with quiet_openmp():
            lib.mkl_sparse_set_mm_hint(handle, _SPARSE_OPERATION_NON_TRANSPOSE, _GENERAL,
                                       _SPARSE_LAYOUT_ROW_MAJOR, int(expected_columns), 1000)
            lib.mkl_sparse_optimize(handle)

    @property
    def uses_mkl(self):
        return self._handle is not None

    def matmul(self, B, out=None):
        """``A @ B``: (m, k) C-ordered float64.

        Parameters
        ----------
        B : ndarray, shape (n, k)
            C-contiguous float64 (copied otherwise).
        out : ndarray, shape (m, k), optional
            C-contiguous float64 destination (used by the MKL path only; the
            scipy path returns a new array).
        """
        if self._handle is None:
            return self._A @ B
        B = np.ascontiguousarray(B, dtype=np.float64)
        k = B.shape[1]
        if B.shape[0] != self.shape[1]:
            raise ValueError(f"shape mismatch: A is {self.shape}, B is {B.shape}")
        if out is None or out.shape != (self.shape[0], k) or not out.flags.c_contiguous:
            out = np.empty((self.shape[0], k))
        # (no quiet_openmp() here: MKL's workers spinning between the products of a batch are
        # ready for the next one, which is faster; docs/design/solvers.md)
        status = self._lib.mkl_sparse_d_mm(_SPARSE_OPERATION_NON_TRANSPOSE, 1.0, self._handle, _GENERAL,
                                           _SPARSE_LAYOUT_ROW_MAJOR, B.ctypes.data, k, k, 0.0, out.ctypes.data, k)
        if status != _SPARSE_STATUS_SUCCESS:       # pragma: no cover - out of memory inside MKL
            return self._A @ B
        return out

    def __del__(self):
        handle, self._handle = getattr(self, "_handle", None), None
        if handle is not None:
            try:
                self._lib.mkl_sparse_destroy(handle)
            except Exception:  # pragma: no cover - interpreter shutdown
                pass
