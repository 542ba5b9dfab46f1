"""Argument checks, caching and small helpers shared by the operators (private).

Every public operator validates its arguments here, so that error messages
are uniform: they name the operator, the expected shape or the offending
faces, and how to fix the input.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from halfedge._build import readonly
from halfedge.errors import DegenerateGeometryError, MeshError

#: Prefix of every cache key used by :mod:`halfedge.operators` (see ``SurfaceMesh.cached``).
CACHE_PREFIX = "halfedge.operators"

#: The two assembly paths every operator offers.
METHODS = ("vectorized", "circulation")

#: The vertex areas of the (diagonal) mass matrices: a third of the adjacent triangles' area, or
#: the mixed Voronoi area (:func:`halfedge.operators.mass_matrix`). The one definition of the kinds.
MASS_KINDS = ("barycentric", "voronoi")

#: What to do with degenerate faces (see :data:`DEGENERACY_TOLERANCE`).
DEGENERATE_OPTIONS = ("raise", "clamp")

#: A triangle is *degenerate* when ``4 * area <= DEGENERACY_TOLERANCE * (l0^2 + l1^2 + l2^2)``
#: or its geometry is not finite. Since ``(l0^2 + l1^2 + l2^2) / (4 area)`` is the sum of the
#: triangle's three corner cotangents, this says: the cotangents sum to at least 1e12, i.e.
#: some corner angle is within about 1e-12 radians of 0 or pi. Scale invariant.
DEGENERACY_TOLERANCE = 1e-12

_LISTED = 10  # how many offending elements an error message lists


def check_method(method: str, caller: str) -> str:
    if method not in METHODS:
        raise ValueError(f"{caller}: method must be one of {METHODS}, got {method!r}")
    return method


def check_degenerate(degenerate: str, caller: str) -> bool:
    """Validate the ``degenerate`` option; return True for ``"clamp"``."""
    if degenerate not in DEGENERATE_OPTIONS:
        raise ValueError(f"{caller}: degenerate must be one of {DEGENERATE_OPTIONS}, got {degenerate!r}")
    return degenerate == "clamp"


def few(indices) -> str:
    """'3, 17, 42' or '3, 17, ... (25 in all)' for an error message."""
    indices = np.asarray(indices).ravel()
    shown = ", ".join(str(int(i)) for i in indices[:_LISTED])
    return shown + (f", ... ({indices.size} in all)" if indices.size > _LISTED else "")


#: Coordinates whose largest magnitude is outside this range make squared lengths and areas
#: underflow or overflow (an area is a coordinate to the 4th power in the cotangent formulas).
COORDINATE_RANGE = (1e-100, 1e100)


def raise_degenerate_faces(caller: str, faces, positions=None) -> None:
    """Raise DegenerateGeometryError naming ``faces``; say so when the coordinates are out of range."""
    faces = np.asarray(faces)
    noun = "face" if faces.size == 1 else "faces"
    why = ""
    if positions is not None and np.size(positions):
        scale = float(np.max(np.abs(positions)))
        if np.isfinite(scale) and not COORDINATE_RANGE[0] <= scale <= COORDINATE_RANGE[1]:
            why = (f"; the coordinates are out of range (largest magnitude {scale:.3g}, outside "
                   f"[{COORDINATE_RANGE[0]:g}, {COORDINATE_RANGE[1]:g}]): areas underflow or overflow, "
                   f"rescale the mesh (mesh.with_positions(x / scale))")
    raise DegenerateGeometryError(
        f"{caller}: {faces.size} degenerate {noun} (zero or near-zero area, or non-finite geometry, "
        f"so cotangents or 1/area are infinite): {noun} {few(faces)}{why}; pass degenerate='clamp' to "
        f"clamp their areas (see halfedge.operators.DEGENERACY_TOLERANCE and docs/conventions.md)")


def vertex_function(mesh, f, caller: str, name: str = "f"):
    """``f`` as a (V, k) float64 array, and whether it was given as (V,)."""
    n = mesh.n_vertices
    array = np.asarray(f)
    if array.dtype.kind not in "biuf" or array.ndim not in (1, 2) or array.shape[0] != n:
        raise MeshError(
            f"{caller}: {name} must be a real array of shape (V,) or (V, k) with V = {n} "
            f"(one value per vertex), got shape {array.shape} and dtype {array.dtype}")
    array = array.astype(np.float64, copy=False)
    return (array[:, None], True) if array.ndim == 1 else (array, False)


def face_vector_field(mesh, U, caller: str, name: str = "U"):
    """``U`` as an (F, 3, k) float64 array, and whether it was given as (F, 3)."""
    n = mesh.n_faces
    array = np.asarray(U)
    if (array.dtype.kind not in "biuf" or array.ndim not in (2, 3) or array.shape[0] != n
            or array.shape[1] != 3):
        raise MeshError(
            f"{caller}: {name} must be a real array of shape (F, 3) or (F, 3, k) with F = {n} "
            f"(one 3-vector per face), got shape {array.shape} and dtype {array.dtype}")
    array = array.astype(np.float64, copy=False)
    return (array[:, :, None], True) if array.ndim == 2 else (array, False)


def cached_array(mesh, key: tuple, compute):
    """``compute()`` cached on the mesh, returned as a read-only array."""
    return mesh.cached((CACHE_PREFIX,) + key, lambda: readonly(np.ascontiguousarray(compute())))


def cached_matrix(mesh, key: tuple, compute):
    """``compute()`` (a canonical CSR matrix) cached on the mesh with read-only buffers.

    Every call returns a new ``csr_matrix`` object sharing the cached
    ``data``, ``indices`` and ``indptr`` (no copy): arithmetic, products,
    slicing, transposes and conversions work as usual, but writing into the
    matrix (``L[i, j] = x``, ``L.data *= 2``, ``setdiag``) raises
    ``ValueError: assignment destination is read-only``; call ``.copy()`` first.
    """
    def frozen():
        matrix = compute()
        matrix.sum_duplicates()            # canonical: sorted indices, no duplicates
        for array in (matrix.data, matrix.indices, matrix.indptr):
            array.flags.writeable = False
        return matrix
    matrix = mesh.cached((CACHE_PREFIX,) + key, frozen)
    view = sp.csr_matrix((matrix.data, matrix.indices, matrix.indptr), shape=matrix.shape, copy=False)
    view.has_canonical_format = True
    return view


def csr_from_coo(values, rows, cols, shape) -> sp.csr_matrix:
    """Canonical CSR matrix (sorted column indices, duplicates summed) from COO arrays.

    ``rows`` and ``cols`` may be int32 or int64 arrays (used as they are) or sequences.
    """
    def index_array(x):
        x = np.asarray(x)
        return x if x.dtype in (np.int32, np.int64) else x.astype(np.int64)
    matrix = sp.coo_matrix((np.asarray(values, dtype=np.float64), (index_array(rows), index_array(cols))),
                           shape=shape).tocsr()
    matrix.sum_duplicates()  # no-op when already canonical; guarantees sorted indices
    return matrix


def csr_from_triplets(triplets: list, shape) -> sp.csr_matrix:
    """Canonical CSR matrix from a list of ``(row, column, value)`` (the circulation paths)."""
    if not triplets:
        return sp.csr_matrix(shape)
    rows, cols, values = zip(*triplets)
    return csr_from_coo(values, rows, cols, shape)
