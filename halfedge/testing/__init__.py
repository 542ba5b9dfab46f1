"""Helpers for testing code that uses pyhalfedge.

:mod:`halfedge.testing.strategies` holds hypothesis strategies for random
manifold meshes and for bad ones (face soups with defects, meshes with bad
geometry; see docs/testing.md); :mod:`halfedge.testing.fuzz` is the mutation
fuzzer of the mesh readers. Its names are re-exported here, so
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
    "face_soups",
    "bad_meshes",
    "FaceSoup",
    "DEFECTS",
    "MESH_DEFECTS",
)

__all__ = list(_STRATEGY_NAMES)


def __getattr__(name: str):
    if name in _STRATEGY_NAMES:
        from . import strategies

        return getattr(strategies, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_STRATEGY_NAMES))
