"""Errors raised by pyhalfedge.

Every error is a :class:`MeshError` (itself a :class:`ValueError`), and each
message names the offending element(s), so that a shrunk hypothesis
counterexample or a bad file is readable at a glance::

    NonManifoldEdgeError: edge (12, 40) is shared by 3 faces: 7, 19, 233
"""

from __future__ import annotations

__all__ = [
    "MeshError",
    "NonManifoldEdgeError",
    "NonManifoldVertexError",
    "InconsistentOrientationError",
    "DegenerateFaceError",
    "IndexOutOfRangeError",
    "NonFiniteCoordinatesError",
    "InvalidMeshError",
    "NotATriangleMeshError",
    "DegenerateGeometryError",
    "MeshFileError",
]


class MeshError(ValueError):
    """Base class of every error about a mesh, its data or its file."""


class NonManifoldEdgeError(MeshError):
    """An edge is used by more than two faces."""


class NonManifoldVertexError(MeshError):
    """The faces around a vertex form more than one fan (a bowtie)."""


class InconsistentOrientationError(MeshError):
    """Two faces use the same directed edge, so their orientations disagree."""


class DegenerateFaceError(MeshError):
    """A face has fewer than three vertices or repeats a vertex."""


class IndexOutOfRangeError(MeshError):
    """A vertex, face, edge or halfedge index is negative or too large."""


class NonFiniteCoordinatesError(MeshError):
    """A vertex coordinate is NaN or infinite."""


class InvalidMeshError(MeshError):
    """A connectivity invariant does not hold (raised by ``validate()``)."""


class NotATriangleMeshError(MeshError):
    """A triangle-only operation was given a mesh with polygon faces."""


class DegenerateGeometryError(MeshError):
    """A face has zero area or non-finite geometry where an operator needs it."""


class MeshFileError(MeshError):
    """A mesh file cannot be read or written; the message names file and line."""
