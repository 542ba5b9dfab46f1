"""Helpers shared by the PDE solvers (private)."""

from __future__ import annotations

import numpy as np

from halfedge.errors import IndexOutOfRangeError
from halfedge.operators import MASS_KINDS


def check_mass_kind(mass):
    """``mass`` if it is one of :data:`halfedge.operators.MASS_KINDS`, else ValueError."""
    if mass not in MASS_KINDS:
        raise ValueError(f"mass must be one of {MASS_KINDS}, got {mass!r}")
    return mass


def vertex_index_array(fixed, n, what="fixed"):
    """Boolean mask (n,) or integer indices -> int64 indices in the order given, validated.

    Integral floats are accepted; out-of-range ids raise IndexOutOfRangeError
    (a ValueError), duplicates and other types a ValueError naming ``what``.
    """
    arr = np.asarray(fixed)
    if arr.dtype == np.bool_:
        if arr.shape != (n,):
            raise ValueError(f"boolean mask {what!r} must have shape ({n},), got {arr.shape}")
        return np.flatnonzero(arr)
    if arr.ndim == 0:
        arr = arr.reshape(1)
    if arr.ndim != 1:
        raise ValueError(f"{what!r} must be a boolean mask or a 1-D array of vertex ids, got shape {arr.shape}")
    if arr.size == 0:
        return np.zeros(0, np.int64)
    integral_floats = (np.issubdtype(arr.dtype, np.floating) and np.all(np.isfinite(arr))
                       and np.all(arr == np.round(arr)))
    if not (np.issubdtype(arr.dtype, np.integer) or integral_floats):
        raise ValueError(f"{what!r} vertex ids must be integers, got dtype {arr.dtype}")
    arr = arr.astype(np.int64)
    bad = (arr < 0) | (arr >= n)
    if bad.any():
        raise IndexOutOfRangeError(f"{what}: vertex {int(arr[bad][0])} is out of range (mesh has {n} vertices)")
    srt = np.sort(arr)
    dup = srt[1:] == srt[:-1]
    if dup.any():
        raise ValueError(f"{what}: vertex {int(srt[1:][dup][0])} is given more than once")
    return arr


def component_first_vertices(labels):
    """(C,) int64: the smallest vertex id of every connected component."""
    _, first = np.unique(labels, return_index=True)
    return first.astype(np.int64)


def describe_component(labels, c, mesh):
    """Component ``c`` in words for an error message: "vertex 7 is isolated", "component 2 (...)"."""
    verts = np.flatnonzero(labels == c)
    if verts.size == 1 and mesh.vertex_halfedge[verts[0]] < 0:
        return f"vertex {int(verts[0])} is isolated (in no face)"
    shown = ", ".join(str(int(v)) for v in verts[:5])
    return f"component {int(c)} ({verts.size} vertices: {shown}{', ...' if verts.size > 5 else ''})"
