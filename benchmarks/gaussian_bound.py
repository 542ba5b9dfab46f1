"""Why the angle defect from (V, F) cannot reach 1.0x libigl: the unavoidable parts, timed alone.

``python -m benchmarks.gaussian_bound [--level 7] [--rounds 15]``

libigl's ``gaussian_curvature(V, F)`` is one compiled loop over the faces
with no connectivity. From (V, F) ours must at least build the
``SurfaceMesh`` (the equal-work rule of docs/benchmarks.md), compute one
transcendental per corner (``arctan2``; two per face suffice, the third
angle being ``pi`` minus the other two) and add the angles into the
vertices. This script times those parts alone on icosphere(``level``),
alternating with libigl round by round, and prints each as a ratio to
libigl's whole call: their sum is a lower bound of what any numpy angle
defect from (V, F) can reach, before any geometry (gathering the corner
coordinates is timed too, for scale).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import halfedge as he
import halfedge.operators as ops


def alternated_medians(parts: dict, rounds: int) -> dict:
    """{name: median seconds} of each callable of ``parts``, all called once per round, in turn."""
    times = {name: [] for name in parts}
    for _ in range(rounds):
        for name, function in parts.items():
            start = time.perf_counter()
            function()
            times[name].append(time.perf_counter() - start)
    return {name: float(np.median(t)) for name, t in times.items()}


def main(argv=None) -> dict:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--level", type=int, default=7)
    p.add_argument("--rounds", type=int, default=15)
    args = p.parse_args(argv)
    import igl

    mesh = he.shapes.icosphere(args.level)
    V, F = np.asarray(mesh.positions), np.asarray(mesh.fv_indices()).astype(np.int64)
    rng = np.random.default_rng(0)
    two_f = 2 * F.shape[0]
    w, d, out = rng.random(two_f), rng.random(two_f) - 0.5, np.empty(two_f)
    corners, weights = F.ravel().copy(), rng.random(F.size)
    parts = {
        "libigl gaussian_curvature(V, F)": lambda: igl.gaussian_curvature(V, F),
        "ours: angle_defect(SurfaceMesh(V, F))": lambda: ops.angle_defect(he.SurfaceMesh(V, F)),
        "SurfaceMesh(V, F) alone": lambda: he.SurfaceMesh(V, F),
        "arctan2 of 2F values (into a buffer)": lambda: np.arctan2(w, d, out=out),
        "bincount of 3F angles into V": lambda: np.bincount(corners, weights=weights, minlength=V.shape[0]),
        "gather V[F] (for scale)": lambda: V[F],
    }
    medians = alternated_medians(parts, args.rounds)
    base = medians["libigl gaussian_curvature(V, F)"]
    print(f"icosphere({args.level}): {V.shape[0]:,} vertices, {F.shape[0]:,} faces; medians of {args.rounds} rounds")
    for name, seconds in medians.items():
        print(f"{name:40s} {seconds * 1e3:8.1f} ms  {seconds / base:5.2f}x libigl")
    bound = sum(medians[k] for k in ("SurfaceMesh(V, F) alone", "arctan2 of 2F values (into a buffer)",
                                     "bincount of 3F angles into V")) / base
    print(f"lower bound (build + arctan2 + bincount): {bound:.2f}x libigl")
    return {"medians": medians, "bound": bound}


if __name__ == "__main__":
    main()
