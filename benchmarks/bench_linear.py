"""Benchmark of the sparse SPD backends of halfedge.solvers.linear against potpourri3d.

Test matrices are built here (no dependency on the rest of pyhalfedge): a
frequency-f geodesic icosphere (10 f^2 + 2 vertices; f = 32, 69, 137, 274 gives
10k, 47k, 187k, 750k), its cotan Laplacian L (positive semi-definite) and
barycentric lumped mass M, and the heat-method matrix A = M + t L with
t = (mean edge length)^2.

For every installed backend: factor time of A, a warm single solve, a solve
with 100 right-hand sides at once, and the heat-method precompute (factor
A and L with vertex 0 pinned, via DirichletSolver) and per-source solve (one
solve with each).  potpourri3d's MeshHeatMethodDistanceSolver(V, F)
construction and compute_distance(0) on the same mesh are the reference.
Times are wall-clock seconds, median of --repeat runs; "cpu" is process CPU
time of the factorization (all threads), which is what to compare when the
machine is shared.

    python3 benchmarks/bench_linear.py                     # 10k, 47k, 187k
    python3 benchmarks/bench_linear.py --sizes 750k --repeat 1
    python3 benchmarks/bench_linear.py --backends scipy,cholespy --sizes 47k
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time

import numpy as np
import scipy.sparse as sp

SIZES = {"1k": 10, "10k": 32, "47k": 69, "187k": 137, "750k": 274}


# ---------------------------------------------------------------------------------------------
# meshes and matrices
# ---------------------------------------------------------------------------------------------

def icosphere(freq):
    """Geodesic icosphere: every icosahedron face split into freq^2 triangles, projected.

    Returns V (10 f^2 + 2, 3) and F (20 f^2, 3), consistently oriented (outward).
    """
    phi = (1 + 5 ** 0.5) / 2
    V0 = np.array([[-1, phi, 0], [1, phi, 0], [-1, -phi, 0], [1, -phi, 0],
                   [0, -1, phi], [0, 1, phi], [0, -1, -phi], [0, 1, -phi],
                   [phi, 0, -1], [phi, 0, 1], [-phi, 0, -1], [-phi, 0, 1]], float)
    V0 /= np.linalg.norm(V0, axis=1, keepdims=True)
    F0 = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11],
                   [1, 5, 9], [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8],
                   [3, 9, 4], [3, 4, 2], [3, 2, 6], [3, 6, 8], [3, 8, 9],
                   [4, 9, 5], [2, 4, 11], [6, 2, 10], [8, 6, 7], [9, 8, 1]])
    n = freq
    ii, jj = np.meshgrid(np.arange(n + 1), np.arange(n + 1), indexing="ij")
    keep = ii + jj <= n
    ii, jj = ii[keep], jj[keep]
    P = ii.size
    idx = -np.ones((n + 1, n + 1), np.int64)
    idx[ii, jj] = np.arange(P)
    s = np.add.outer(np.arange(n), np.arange(n))
    a, b, c, d = idx[:-1, :-1], idx[1:, :-1], idx[:-1, 1:], idx[1:, 1:]
    T = np.vstack([np.stack([a[s <= n - 1], b[s <= n - 1], c[s <= n - 1]], 1),
                   np.stack([b[s <= n - 2], d[s <= n - 2], c[s <= n - 2]], 1)])
    bary = np.stack([n - ii - jj, ii, jj], 1)            # integer barycentric coordinates
    pts = np.einsum("pk,fkd->fpd", bary / n, V0[F0])      # (20, P, 3)
    # identify shared points exactly: key = integer weight of each of the 12 corners
    key = np.zeros((20, P, 12), np.int64)
    for k in range(3):
        key[np.arange(20)[:, None], np.arange(P)[None, :], F0[:, k][:, None]] += bary[None, :, k]
    _, first, inv = np.unique(key.reshape(-1, 12), axis=0, return_index=True, return_inverse=True)
    X = pts.reshape(-1, 3)[first]
    X /= np.linalg.norm(X, axis=1, keepdims=True)
    F = inv.ravel()[(T[None] + (np.arange(20) * P)[:, None, None]).reshape(-1, 3)]
    assert len(X) == 10 * n * n + 2 and len(F) == 20 * n * n
    return X, F


def cotan_laplacian(V, F):
    """Positive semi-definite cotan Laplacian L, lumped barycentric mass M, mean edge length."""
    n = len(V)
    P = V[F]
    area2 = np.linalg.norm(np.cross(P[:, 1] - P[:, 0], P[:, 2] - P[:, 0]), axis=1)
    I, J, W = [], [], []
    for k in range(3):
        i, j, o = F[:, (k + 1) % 3], F[:, (k + 2) % 3], F[:, k]
        cot = np.einsum("ij,ij->i", V[i] - V[o], V[j] - V[o]) / area2
        I += [i, j]
        J += [j, i]
        W += [-0.5 * cot, -0.5 * cot]
    off = sp.coo_matrix((np.concatenate(W), (np.concatenate(I), np.concatenate(J))), shape=(n, n)).tocsr()
    L = (off - sp.diags(np.asarray(off.sum(axis=1)).ravel())).tocsc()
    M = sp.diags(np.bincount(F.ravel(), np.repeat(area2 / 6, 3), minlength=n)).tocsc()
    E = np.concatenate([F[:, [0, 1]], F[:, [1, 2]], F[:, [2, 0]]])
    h = np.linalg.norm(V[E[:, 0]] - V[E[:, 1]], axis=1).mean()
    return L, M, h


# ---------------------------------------------------------------------------------------------
# timing
# ---------------------------------------------------------------------------------------------

def timed(fn, repeat):
    """(median wall, median cpu, last result) over `repeat` calls."""
    walls, cpus, out = [], [], None
    for _ in range(repeat):
        out = None
        c0, t0 = time.process_time(), time.perf_counter()
        out = fn()
        walls.append(time.perf_counter() - t0)
        cpus.append(time.process_time() - c0)
    return statistics.median(walls), statistics.median(cpus), out


def fmt(x, star=""):
    if x is None:
        return "-"
    if x >= 10:
        return f"{x:.1f}{star}"
    if x >= 0.1:
        return f"{x:.2f}{star}"
    if x >= 0.01:
        return f"{x:.3f}{star}"
    return f"{x:.4f}{star}"


def bench_backend(lin, name, A, L, repeat, nrhs, rng):
    n = A.shape[0]
    row = {"backend": name}
    tf, cf, fac = timed(lambda: lin.factorize(A, name), repeat)
    row["factor"], row["factor_cpu"] = tf, cf
    b = rng.standard_normal(n)
    B = rng.standard_normal((n, nrhs))
    fac.solve(b)  # warm
    row["solve"], _, x = timed(lambda: fac.solve(b), max(repeat, 3))
    row["res"] = np.linalg.norm(A @ x - b) / np.linalg.norm(b)
    k = nrhs
    star = ""
    if name == "amg" and n > 60000:   # 100 CG solves take minutes: time 10, scale by 10
        k, star = max(1, nrhs // 10), "*"
    tB, _, X = timed(lambda: fac.solve(B[:, :k]), max(1, min(repeat, 3)))
    row["solve100"] = tB * (nrhs / k)
    row["solve100_star"] = star
    row["resB"] = np.linalg.norm(A @ X - B[:, :k]) / np.linalg.norm(B[:, :k])
    # heat method: factor A and L with vertex 0 pinned; one solve with each per source
    def precompute():
        return lin.factorize(A, name), lin.DirichletSolver(L, [0], backend=name)
    row["heat_pre"], row["heat_pre_cpu"], (fa, fl) = timed(precompute, repeat)
    delta = np.zeros(n)
    delta[0] = 1.0

    def per_source():
        u = fa.solve(delta)
        div = u - u.mean()
        return fl.solve(div)
    per_source()
    row["heat_solve"], _, _ = timed(per_source, max(repeat, 3))
    fac = fa = fl = None     # free the factorizations before the next backend
    return row


def bench_pp3d(V, F, repeat):
    try:
        import potpourri3d as pp3d
    except ImportError:
        return None
    out = {}
    out["pre"], out["pre_cpu"], solver = timed(lambda: pp3d.MeshHeatMethodDistanceSolver(V, F), repeat)
    solver.compute_distance(0)
    out["dist"], _, _ = timed(lambda: solver.compute_distance(0), max(repeat, 3))
    return out


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default="10k,47k,187k", help=f"comma list of {', '.join(SIZES)}")
    ap.add_argument("--backends", default="all", help="comma list (default: all installed but qdldl)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--nrhs", type=int, default=100)
    ap.add_argument("--no-pp3d", action="store_true")
    args = ap.parse_args(argv)

    from halfedge.solvers import linear as lin

    # qdldl (small matrices, one right-hand side per call) only when named: its 100 columns at 750k would dominate
    names = tuple(b for b in lin.available_backends() if b != "qdldl") if args.backends == "all" \
        else tuple(args.backends.split(","))
    rng = np.random.default_rng(0)
    try:
        ncpu = len(os.sched_getaffinity(0))
    except AttributeError:
        ncpu = os.cpu_count()
    print(f"# bench_linear: python {sys.version.split()[0]}, numpy {np.__version__}, "
          f"{ncpu} cpus, load average {os.getloadavg()[0]:.2f}, auto -> {lin.factorize(sp.identity(2)).backend}")
    print(f"# backends: {', '.join(names)}; times in seconds, median of {args.repeat}")
    header = ("| n | backend | factor | factor cpu | solve | solve x{k} | heat precompute | "
              "(/pp3d) | heat per-source | (/pp3d) | rel. residual |").format(k=args.nrhs)
    print(header)
    print("|" + "---|" * (header.count("|") - 1))
    for size in args.sizes.split(","):
        freq = SIZES[size]
        V, F = icosphere(freq)
        L, M, h = cotan_laplacian(V, F)
        A = (M + h * h * L).tocsc()
        n = A.shape[0]
        ref = None if args.no_pp3d else bench_pp3d(V, F, args.repeat)
        if ref is not None:
            print(f"| {n} | potpourri3d | | | | | {fmt(ref['pre'])} (cpu {fmt(ref['pre_cpu'])}) | 1 | "
                  f"{fmt(ref['dist'])} | 1 | |", flush=True)
        for name in names:
            r = bench_backend(lin, name, A, L, args.repeat, args.nrhs, rng)
            rp = f"{r['heat_pre'] / ref['pre']:.2f}" if ref else "-"
            rs = f"{r['heat_solve'] / ref['dist']:.2f}" if ref else "-"
            print(f"| {n} | {name} | {fmt(r['factor'])} | {fmt(r['factor_cpu'])} | {fmt(r['solve'])} | "
                  f"{fmt(r['solve100'], r['solve100_star'])} | {fmt(r['heat_pre'])} (cpu {fmt(r['heat_pre_cpu'])}) | "
                  f"{rp} | {fmt(r['heat_solve'])} | {rs} | {max(r['res'], r['resB']):.0e} |", flush=True)
    print("# heat precompute = factorize(M + tL) + DirichletSolver(L, [0]); per-source = one solve with "
          "each; pp3d = MeshHeatMethodDistanceSolver(V, F) / compute_distance(0) (mesh setup, "
          "operators and gradient/divergence included there, not here).  * = timed on 10 RHS, x10.")


if __name__ == "__main__":
    main()
