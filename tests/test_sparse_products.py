"""The sparse-times-dense products of the heat method's batches (halfedge.solvers._mkl)."""

import numpy as np
import pytest
import scipy.sparse as sp

from conftest import missing
from halfedge.solvers import _mkl
from halfedge.solvers._mkl import SparseProduct


def random_sparse(m, n, density, seed):
    return sp.random(m, n, density=density, format="csr", random_state=np.random.default_rng(seed))


@pytest.mark.parametrize("shape", [(50, 30), (1, 7), (400, 1000)])
@pytest.mark.parametrize("k", [2, 16, 33])
def test_product_equals_scipy(shape, k):
    A = random_sparse(*shape, 0.05, seed=k)
    B = np.random.default_rng(1).standard_normal((shape[1], k))
    ref = A @ B
    P = SparseProduct(A, expected_columns=16)
    out = np.full((shape[0], k), np.nan)
    C = P.matmul(B, out)
    assert C.shape == ref.shape and C.flags.c_contiguous
    assert np.abs(C - ref).max() <= 1e-14 * max(1.0, np.abs(ref).max())
    if P.uses_mkl:
        assert C is out                                   # written in place, no new array


def test_product_takes_a_copy_of_the_matrix():
    A = random_sparse(20, 20, 0.2, seed=3)
    B = np.random.default_rng(0).standard_normal((20, 4))
    ref = A @ B
    P = SparseProduct(A)
    A.data[:] = 0.0                                       # the caller's matrix changes afterwards
    assert np.abs(P.matmul(B) - ref).max() <= 1e-14 * np.abs(ref).max()


def test_fortran_ordered_input_and_a_wrong_out():
    A = random_sparse(30, 40, 0.1, seed=4)
    B = np.asfortranarray(np.random.default_rng(0).standard_normal((40, 5)))
    P = SparseProduct(A)
    C = P.matmul(B, out=np.empty((30, 4)))               # wrong shape: a new array instead
    assert np.abs(C - A @ B).max() <= 1e-14 * np.abs(A @ B).max()


def test_shape_mismatch_is_an_error():
    P = SparseProduct(random_sparse(10, 12, 0.3, seed=5))
    if not P.uses_mkl:
        missing("MKL (brought by pypardiso, in the README's install) is not loadable here; "
                "the scipy fallback raises scipy's own error")
    with pytest.raises(ValueError, match="shape mismatch"):
        P.matmul(np.zeros((11, 3)))


def test_without_mkl_falls_back_to_scipy(monkeypatch):
    monkeypatch.setattr(_mkl, "mkl_library", lambda: None)  # as if MKL were not installed
    A = random_sparse(25, 25, 0.2, seed=6)
    B = np.random.default_rng(0).standard_normal((25, 3))
    P = SparseProduct(A)
    assert not P.uses_mkl
    assert np.abs(P.matmul(B) - A @ B).max() == 0.0


def test_ilp64_interface_is_not_used(monkeypatch):
    monkeypatch.setenv("MKL_INTERFACE_LAYER", "ILP64")
    assert _mkl.load_mkl_runtime() is None


QUIET_CHECK = """
import numpy as np, scipy.sparse as sp
from halfedge.solvers import _mkl
P = _mkl.SparseProduct(sp.random(300, 300, density=0.05, format="csr", random_state=0))
P.matmul(np.ones((300, 8)))                  # MKL has loaded its OpenMP runtime now
runtime = _mkl.openmp_runtime()
if runtime is None:
    print("no-runtime")
else:
    runtime.kmp_set_blocktime(123)
    with _mkl.quiet_openmp():
        inside = runtime.kmp_get_blocktime()
    print(inside, runtime.kmp_get_blocktime())
"""


def test_quiet_openmp_restores_the_callers_blocktime():
    """In a fresh interpreter: once another library has loaded GNU OpenMP (the test session does),
    MKL runs on GNU threading and quiet_openmp has nothing to do."""
    import subprocess
    import sys
    if _mkl.mkl_library() is None:
        missing("MKL (brought by pypardiso, in the README's install) is not loadable here")
    out = subprocess.run([sys.executable, "-c", QUIET_CHECK], capture_output=True, text=True, check=True,
                         timeout=120).stdout.split()
    if out == ["no-runtime"]:
        pytest.skip("MKL runs on another threading layer here")
    assert out == ["0", "123"]                             # 0 inside, the caller's 123 restored


def test_quiet_openmp_without_the_runtime_does_nothing(monkeypatch):
    monkeypatch.setattr(_mkl, "openmp_runtime", lambda: None)
    with _mkl.quiet_openmp():
        pass
