"""Quality numbers of a modeling result: counts, topology, edge lengths, angles, distance to the input.

:func:`mesh_quality` is what the ``halfedge subdivide | decimate | remesh |
fill-holes`` commands print, and what the benchmarks report.
"""

from __future__ import annotations

import numpy as np

from .closest import ClosestPoint
from .vectors import dot, norm

__all__ = ["mesh_quality", "hausdorff_distance"]


def _corner_angles(X, fv):
    """(F, 3) corner angles (radians) of a triangle array."""
    out = np.empty(fv.shape, dtype=np.float64)
    for k in range(3):
        o, u, v = X[fv[:, k]], X[fv[:, (k + 1) % 3]], X[fv[:, (k + 2) % 3]]
        a, b = _unit(u - o), _unit(v - o)     # unit vectors first: the same angles at any scale
        out[:, k] = np.arctan2(norm(np.cross(a, b)), dot(a, b))
    return out


def _unit(u):
    """(n, 3) ``u / |u|`` scaled before squaring (0 for a zero vector)."""
    peak = np.abs(u).max(axis=1, keepdims=True)
    with np.errstate(invalid="ignore", divide="ignore"):
        u = np.where(peak > 0, u / np.where(peak > 0, peak, 1.0), 0.0)
        length = norm(u)[:, None]
        return np.where(length > 0, u / np.where(length > 0, length, 1.0), 0.0)


def hausdorff_distance(a, b) -> tuple[float, float]:
    """(from ``a`` to ``b``, from ``b`` to ``a``): the largest distance of a vertex of one to the other surface.

    The vertex-sampled one-sided distances (as ``igl.hausdorff`` samples
    them); their maximum is the symmetric Hausdorff distance. Triangle meshes.

    Examples
    --------
    >>> from halfedge import shapes
    >>> sphere = shapes.icosphere(2)
    >>> [round(d, 12) for d in hausdorff_distance(sphere, sphere)]
    [0.0, 0.0]
    """
    xa, fa = np.asarray(a.positions, dtype=np.float64), np.asarray(a.fv_indices())
    xb, fb = np.asarray(b.positions, dtype=np.float64), np.asarray(b.fv_indices())
    used_a = np.unique(fa)
    used_b = np.unique(fb)
    ab = float(ClosestPoint(xb, fb).distances(xa[used_a]).max(initial=0.0))
    ba = float(ClosestPoint(xa, fa).distances(xb[used_b]).max(initial=0.0))
    return ab, ba


def _mean(values) -> float:
    """The mean, scaled by the largest value (no overflow near 1e308); nan when empty."""
    if not values.size:
        return float("nan")
    top = float(np.abs(values).max())
    return top * float((values / top).mean()) if 0 < top < np.inf else float(values.mean())


def mesh_quality(mesh, reference=None, target_edge_length: float | None = None) -> dict:
    """Counts, topology and shape of ``mesh``, and its distance to ``reference``.

    Parameters
    ----------
    mesh : SurfaceMesh
    reference : SurfaceMesh, optional
        The input the result was made from: adds the Hausdorff distances.
        Triangle meshes only (a polygon ``mesh`` is triangulated).
    target_edge_length : float, optional
        Adds the fraction of edges within ``[0.8, 1.33]`` of it.

    Returns
    -------
    dict
        ``vertices``, ``edges``, ``faces``, ``boundary_loops``,
        ``euler_characteristic``, ``genus``, ``closed``, ``valid`` (``validate()``
        passes), ``edge_length_mean / min / max``, ``min_angle_deg``,
        ``max_angle_deg``; with ``reference``: ``hausdorff_to_input``
        (vertices of ``mesh`` to the input), ``hausdorff_from_input`` and
        ``hausdorff`` (their maximum); with ``target_edge_length``:
        ``edges_within_target``.

    Examples
    --------
    >>> from halfedge import shapes
    >>> q = mesh_quality(shapes.icosphere(1))
    >>> q["faces"], q["genus"], q["valid"], round(q["min_angle_deg"], 1)
    (80, 0, True, 55.6)
    """
    from ..errors import MeshError
    try:
        mesh.validate()
        valid = True
    except MeshError:
        valid = False
    tri = mesh if mesh.is_triangle_mesh() else mesh.triangulated()
    X = np.asarray(mesh.positions, dtype=np.float64)
    ev = np.asarray(mesh.ev_indices())
    d = X[ev[:, 1]] - X[ev[:, 0]] if ev.size else np.zeros((0, 3))
    lengths = np.hypot(np.hypot(d[:, 0], d[:, 1]), d[:, 2])        # no overflow of the squares near 1e308
    fv = np.asarray(tri.fv_indices())
    angles = np.degrees(_corner_angles(np.asarray(tri.positions, dtype=np.float64), fv)) if fv.size else np.zeros(0)
    q = {
        "vertices": mesh.n_vertices, "edges": mesh.n_edges, "faces": mesh.n_faces,
        "boundary_loops": mesh.n_boundary_loops, "euler_characteristic": mesh.euler_characteristic(),
        "genus": mesh.genus(), "closed": mesh.is_closed(), "valid": valid,
        "edge_length_mean": _mean(lengths),
        "edge_length_min": float(lengths.min()) if lengths.size else float("nan"),
        "edge_length_max": float(lengths.max()) if lengths.size else float("nan"),
        "min_angle_deg": float(angles.min()) if angles.size else float("nan"),
        "max_angle_deg": float(angles.max()) if angles.size else float("nan"),
    }
    if target_edge_length is not None and lengths.size:
        r = lengths / float(target_edge_length)
        q["edges_within_target"] = float(np.mean((r >= 0.8) & (r <= 1.33)))
    if reference is not None:
        ref = reference if reference.is_triangle_mesh() else reference.triangulated()
        to, back = hausdorff_distance(tri, ref)
        q["hausdorff_to_input"], q["hausdorff_from_input"], q["hausdorff"] = to, back, max(to, back)
    return q
