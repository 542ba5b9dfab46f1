"""Carrying per-element attributes from an input mesh to the mesh an algorithm returns.

Every function of :mod:`halfedge.modeling` returns a new mesh whose
``vertex_data`` and ``face_data`` are made from the input's by one of two
rules, the same as topology editing (:mod:`halfedge.editing`) uses:

* a new vertex is a linear combination of input vertices (a subdivision
  stencil, a collapse, a point on an edge): float and complex arrays get the
  same combination (``W @ rows``); other dtypes (ints, bools, labels) get the
  row of the input vertex with the largest weight, never an average;
* a new face lies in one input face (its *parent*): it gets the parent's row.

``edge_data`` and ``halfedge_data`` are not carried: the returned mesh's edges
are numbered afresh by its build.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = ["carry_vertex_data", "carry_face_data", "largest_weight_columns"]


def largest_weight_columns(weights: sp.spmatrix) -> np.ndarray:
    """(n,) int64: for each row of ``weights``, the column of its largest entry (-1 for an empty row).

    Ties go to the smallest column.

    >>> import scipy.sparse as sp
    >>> largest_weight_columns(sp.csr_matrix([[0.25, 0.75, 0.0], [0.5, 0.5, 0.0]])).tolist()
    [1, 0]
    """
    coo = sp.coo_matrix(weights)
    out = np.full(coo.shape[0], -1, dtype=np.int64)
    if coo.nnz:
        order = np.lexsort((coo.col, -coo.data, coo.row))
        rows = coo.row[order]
        first = np.ones(order.size, dtype=bool)
        first[1:] = rows[1:] != rows[:-1]
        out[rows[first]] = coo.col[order][first]
    return out


def carry_vertex_data(source, target, weights) -> None:
    """Set ``target.vertex_data`` from ``source.vertex_data`` through the (V_target, V_source) ``weights``.

    Parameters
    ----------
    source, target : SurfaceMesh
        ``target`` is a mesh made by an algorithm (it is written to); ``source`` is read.
    weights : (V_target, V_source) sparse matrix
        Row ``i`` says which input vertices target vertex ``i`` is made from.
        Float and complex arrays: ``weights @ rows``; other dtypes: the row of
        the largest weight (:func:`largest_weight_columns`).
    """
    if not len(source.vertex_data):
        return
    weights = sp.csr_matrix(weights)
    pick = None
    for name in source.vertex_data:
        rows = np.asarray(source.vertex_data[name])
        if np.issubdtype(rows.dtype, np.inexact):
            flat = rows.reshape(rows.shape[0], -1)
            mixed = np.asarray(weights @ flat).reshape((weights.shape[0],) + rows.shape[1:])
            target.vertex_data[name] = mixed.astype(rows.dtype, copy=False)
        else:
            if pick is None:
                pick = largest_weight_columns(weights)
            target.vertex_data[name] = rows[np.maximum(pick, 0)]


def carry_face_data(source, target, parent: np.ndarray) -> None:
    """Set ``target.face_data`` from ``source.face_data``: target face ``f`` gets the row of ``parent[f]``.

    Parameters
    ----------
    source, target : SurfaceMesh
    parent : (F_target,) int array
        The input face each target face lies in.
    """
    parent = np.asarray(parent, dtype=np.int64)
    for name in source.face_data:
        target.face_data[name] = np.asarray(source.face_data[name])[parent]
