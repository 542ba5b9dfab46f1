"""Helpers for testing code that uses pyhalfedge.

:mod:`halfedge.testing.strategies` holds hypothesis strategies for random
manifold meshes (see docs/testing.md). Its names are re-exported here, so
``from halfedge.testing import meshes`` works; hypothesis (in the ``test``
extra) is imported only when one of them is first used.
"""

from __future__ import annotations

_STRATEGY_NAMES = (
    "delaunay_disks",
    "convex_hull_spheres",
    "perturbed_tori",
    "multi_boundary_meshes",
    "perturbed_quad_grids",
    "meshes",
    "MESH_KINDS",
    "ANGLE_FLOOR",
)

__all__ = list(_STRATEGY_NAMES)


def __getattr__(name: str):
    if name in _STRATEGY_NAMES:
        from . import strategies

        return getattr(strategies, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_STRATEGY_NAMES))
