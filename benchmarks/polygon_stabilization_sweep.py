"""The polygon heat method's error against the stabilization of its two steps (docs/heat-method.md).

The heat step uses L(lambda_h), the Poisson step L(lambda_p) (HeatGeodesics uses one ``stabilization`` for
both); mean relative error against exact distances on the triangulated mesh, three sources.

    PYTHONPATH=. nice -n 15 python benchmarks/polygon_stabilization_sweep.py
"""
import numpy as np
import scipy.sparse.linalg as spla

from halfedge import shapes, operators as ops
from halfedge.modeling import catmull_clark
from benchmarks.bench_polygon_heat import exact_distances


def heat_dist(m, s, lh, lp):
    n = m.n_vertices
    G = ops.polygon_gradient_matrix(m); A = np.repeat(ops.polygon_areas(m), 3); M = ops.polygon_mass_matrix(m)
    ev = m.ev_indices(); h = np.linalg.norm(m.positions[ev[:, 0]] - m.positions[ev[:, 1]], axis=1).mean()
    u = spla.splu((M + h * h * ops.polygon_laplacian(m, stabilization=lh)).tocsc()).solve(np.eye(n)[s])
    X = -(G @ u).reshape(-1, 3); X /= np.linalg.norm(X, axis=1, keepdims=True)
    b = G.T @ (A * X.ravel())
    L = ops.polygon_laplacian(m, stabilization=lp).tolil(); L[s, :] = 0; L[s, s] = 1; b[s] = 0
    return spla.splu(L.tocsc()).solve(b)


for name, m in (("torus48", shapes.torus(48, 24, quads=True)), ("sphere16", shapes.quad_sphere(16)),
                ("cc cube", catmull_clark(shapes.cube(), 4)), ("cc pent", catmull_clark(shapes.polygon_disk(5, height=0.4), 3))):
    rng = np.random.default_rng(0); srcs = rng.choice(m.n_vertices, 3, replace=False)
    ex = {s: exact_distances(m, s) for s in srcs}
    out = []
    for lh, lp in ((1, 1), (1, 0.1), (0.1, 1), (0.1, 0.1), (1, 0.3), (0.3, 0.3)):
        e = np.mean([np.abs(heat_dist(m, s, lh, lp) - ex[s]).mean() / ex[s].mean() for s in srcs])
        out.append(f"h{lh}/p{lp}: {100*e:.2f}%")
    print(name, "  ".join(out), flush=True)
