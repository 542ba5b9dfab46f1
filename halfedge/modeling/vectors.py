"""Row-wise 3-vector arithmetic on (n, 3) arrays, written out by components.

``np.cross`` on (n, 3) arrays spends most of its time moving axes (about 16 ms
for 140k rows here, against under 2 ms for the component formulas), and the
modeling algorithms take cross products of every face or candidate in every
round.
"""

from __future__ import annotations

import numpy as np

__all__ = ["cross", "dot", "norm"]


def cross(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(n, 3) row-wise ``u x v``.

    >>> cross(np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]])).tolist()
    [[0.0, 0.0, 1.0]]
    """
    out = np.empty(np.broadcast_shapes(u.shape, v.shape))
    u0, u1, u2 = u[..., 0], u[..., 1], u[..., 2]
    v0, v1, v2 = v[..., 0], v[..., 1], v[..., 2]
    out[..., 0] = u1 * v2 - u2 * v1
    out[..., 1] = u2 * v0 - u0 * v2
    out[..., 2] = u0 * v1 - u1 * v0
    return out


def dot(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(n,) row-wise ``u . v``."""
    return u[..., 0] * v[..., 0] + u[..., 1] * v[..., 1] + u[..., 2] * v[..., 2]


def norm(u: np.ndarray) -> np.ndarray:
    """(n,) row-wise Euclidean length."""
    return np.sqrt(dot(u, u))
