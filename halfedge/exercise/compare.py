"""Comparing a student's output with the reference: shapes, tolerance, the first differing element.

Outputs come in four kinds, each with its element type:

============  ===========  ==============================================
kind          shape        element
============  ===========  ==============================================
``"face"``    (F,)         a face (``face_area``)
``"facevec"`` (F, 3)       a face (``face_normal``, ``gradient``)
``"vertex"``  (V,)         a vertex (divergence, curl, solvers)
``"matrix"``  (V, V)       an entry ``(i, j)``: a vertex if ``i == j``, else an edge
============  ===========  ==============================================

Two values are equal when ``|actual - expected| <= RTOL |expected| + ATOL
scale`` for every component, ``scale`` being the largest ``|expected|`` of
the output (1 if it is all zeros): a student computing the same formula in
another order, or with another direct solver, is equal; a mistake of any
constant factor, sign or term is not.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

__all__ = [
    "RTOL", "ATOL", "KINDS", "OutputError", "Difference",
    "to_output", "per_face_scalar", "per_face_vector", "difference", "describe_element",
    "matching", "relations",
]

RTOL = 1e-6
ATOL = 1e-8

KINDS = ("face", "facevec", "vertex", "matrix")

#: Largest mesh whose matrices are compared as dense arrays.
_DENSE_LIMIT = 400


class OutputError(Exception):
    """A student's function returned something that is not an output of the expected kind and shape."""


def _shape_text(kind: str, mesh) -> str:
    V, F = mesh.n_vertices, mesh.n_faces
    return {"face": f"({F},)", "facevec": f"({F}, 3) = (F, 3), one vector per face",
            "vertex": f"({V},) = (V,), one value per vertex",
            "matrix": f"({V}, {V}) = (V, V)"}[kind]


def to_output(kind: str, raw, mesh, name: str):
    """The student's return value ``raw`` as a float ndarray (or csr_matrix for ``"matrix"``).

    Parameters
    ----------
    kind : {"face", "facevec", "vertex", "matrix"}
        The output's kind (the module's table gives the shapes).
    raw : object
        What the student's function returned: a list, an array, a scipy.sparse
        matrix (only for ``"matrix"``).
    mesh : SurfaceMesh
        The mesh it was called on (for the expected shape).
    name : str
        The function's name, for the message.

    Returns
    -------
    ndarray of float, or scipy.sparse.csr_matrix for ``"matrix"``

    Raises
    ------
    OutputError
        ``raw`` is None, not numbers, or of the wrong shape; the message says
        what was expected.

    Examples
    --------
    >>> import halfedge as he
    >>> mesh = he.shapes.grid(1, 1)                    # 4 vertices, 2 faces
    >>> to_output("vertex", [0, 1, 2, 3], mesh, "curl").shape
    (4,)
    >>> to_output("vertex", [[0, 1, 2, 3]], mesh, "curl")  # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    halfedge.exercise.compare.OutputError: curl returned shape (1, 4); expected (4,) = (V,), ... reshape it to (4,))
    """
    V, F = mesh.n_vertices, mesh.n_faces
    if kind == "matrix":
        if sp.issparse(raw):
            A = sp.csr_matrix(raw, dtype=float)
        else:
            try:
                A = np.asarray(raw, dtype=float)
            except (TypeError, ValueError):
                raise OutputError(f"{name} returned {type(raw).__name__}, not a matrix; expected a "
                                  f"{_shape_text(kind, mesh)} scipy.sparse matrix") from None
            if A.shape == (V,):
                raise OutputError(f"{name} returned shape ({V},), a vector; expected a {_shape_text(kind, mesh)} "
                                  "matrix (a diagonal one: scipy.sparse.diags(values))")
            if A.ndim != 2:
                raise OutputError(f"{name} returned shape {A.shape}; expected {_shape_text(kind, mesh)}")
            A = sp.csr_matrix(A)
        if A.shape != (V, V):
            raise OutputError(f"{name} returned shape {A.shape}; expected {_shape_text(kind, mesh)}")
        return A
    if sp.issparse(raw):
        raise OutputError(f"{name} returned a sparse matrix of shape {raw.shape}; expected an array of shape "
                          f"{_shape_text(kind, mesh)}")
    if raw is None:
        raise OutputError(f"{name} returned None (a missing return statement?); expected an array of shape "
                          f"{_shape_text(kind, mesh)}")
    try:
        a = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        raise OutputError(f"{name} returned {type(raw).__name__}, not numbers; expected an array of shape "
                          f"{_shape_text(kind, mesh)}") from None
    expected = {"face": (F,), "facevec": (F, 3), "vertex": (V,)}[kind]
    if a.shape != expected:
        fix = ""
        if a.size == int(np.prod(expected)):
            fix = f" (the right number of values: reshape it to {expected})"
        raise OutputError(f"{name} returned shape {a.shape}; expected {_shape_text(kind, mesh)}{fix}")
    return a


def per_face_scalar(raw, name: str, f: int) -> float:
    """One ``face_area(mesh, f)`` result as a float (a 0-d array or numpy scalar is fine).

    Raises :class:`OutputError` for None, a non-number or a non-scalar.

    >>> import numpy as np
    >>> per_face_scalar(np.float32(0.5), "face_area", 0)
    0.5
    """
    if raw is None:
        raise OutputError(f"{name}(mesh, {f}) returned None (a missing return statement?); expected a float")
    try:
        a = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        raise OutputError(f"{name}(mesh, {f}) returned {type(raw).__name__}; expected a float") from None
    if a.shape != ():
        raise OutputError(f"{name}(mesh, {f}) returned shape {a.shape}; expected one number (a float)")
    return float(a)


def per_face_vector(raw, name: str, f: int) -> np.ndarray:
    """One ``face_normal(mesh, f)`` result as a (3,) array (a Vec3 or a list is fine).

    Raises :class:`OutputError` for None, a non-number or a shape other than (3,).

    >>> per_face_vector((0, 0, 1), "face_normal", 2)
    array([0., 0., 1.])
    """
    if raw is None:
        raise OutputError(f"{name}(mesh, {f}) returned None (a missing return statement?); expected a (3,) array")
    try:
        a = np.asarray(raw if isinstance(raw, np.ndarray) else list(raw), dtype=float)
    except (TypeError, ValueError):
        raise OutputError(f"{name}(mesh, {f}) returned {type(raw).__name__}; expected a (3,) array") from None
    if a.shape != (3,):
        raise OutputError(f"{name}(mesh, {f}) returned shape {a.shape}; expected (3,)")
    return a


# ------------------------------------------------------------ elements
def _dense(A):
    return A.toarray() if sp.issparse(A) else np.asarray(A)


def _scale(expected, floor=None) -> float:
    """The output's magnitude for the absolute tolerance: its largest |value|, at least ``floor``."""
    m = _largest(expected)
    if floor is not None:
        m = max(m, float(floor))
    return m if m > 0 else 1.0


def _largest(expected) -> float:
    if sp.issparse(expected):
        data = np.abs(expected.data)
        m = float(data.max()) if data.size else 0.0
    else:
        e = np.abs(np.asarray(expected))
        m = float(e[np.isfinite(e)].max()) if np.isfinite(e).any() else 0.0
    return m


def _close(actual, expected, scale):
    """Elementwise closeness (NaN is never close)."""
    with np.errstate(invalid="ignore"):
        return np.abs(actual - expected) <= RTOL * np.abs(expected) + ATOL * scale


def matching(kind: str, actual, expected, scale=None) -> bool:
    """True when the two outputs are equal within the tolerance (same shape).

    ``scale``: the natural magnitude of the output (e.g. ``max|u| / h`` for a
    gradient), a floor for the scale of the absolute tolerance, so that two
    values that are both rounding noise around 0 are equal.

    >>> matching("vertex", [1.0, 2.0 + 1e-9], [1.0, 2.0]), matching("vertex", [1.0, 2.1], [1.0, 2.0])
    (True, False)
    """
    if kind == "matrix":
        if actual.shape != expected.shape:
            return False
        scale = _scale(expected, scale)
        if actual.shape[0] <= _DENSE_LIMIT:
            return bool(_close(_dense(actual), _dense(expected), scale).all())
        d = (sp.csr_matrix(actual) - sp.csr_matrix(expected)).tocoo()
        e = _entries(sp.csr_matrix(expected), d.row, d.col)
        if not np.isfinite(sp.csr_matrix(actual).data).all():
            return False
        return bool((np.abs(d.data) <= RTOL * np.abs(e) + ATOL * scale).all())
    a, e = np.asarray(actual, float), np.asarray(expected, float)
    if a.shape != e.shape:
        return False
    return bool(_close(a, e, _scale(e, scale)).all())


def _entries(M, rows, cols) -> np.ndarray:
    """``M[rows[k], cols[k]]`` as a flat array (scipy returns a matrix or a sparse row, by version)."""
    if len(rows) == 0:
        return np.zeros(0)
    r = M[rows, cols]
    return np.asarray(r.toarray() if sp.issparse(r) else r, dtype=float).ravel()


class Difference:
    """Where a student's output first differs from the expected one.

    Attributes
    ----------
    kind : str
    index : int or (int, int)
        The first differing element (lowest face / vertex id; row-major entry).
    expected, actual : float or list of float
        Their values there.
    n_differ, n_total : int
        How many elements differ, of how many.
    differing : ndarray of bool
        Per element (faces, vertices) or per entry of the dense matrix (small meshes).
    """

    def __init__(self, kind, index, expected, actual, n_differ, n_total, differing=None, nonfinite=False):
        self.kind, self.index = kind, index
        self.expected, self.actual = expected, actual
        self.n_differ, self.n_total = n_differ, n_total
        self.differing = differing
        self.nonfinite = nonfinite


def _value(v):
    v = np.asarray(v, dtype=float)
    if v.ndim == 0:
        return _json_float(v)
    return [_json_float(x) for x in v.ravel()]


def _json_float(x):
    x = float(x)
    if np.isnan(x):
        return "nan"
    if np.isinf(x):
        return "inf" if x > 0 else "-inf"
    return x


def difference(kind: str, actual, expected, scale=None):
    """None when ``actual`` equals ``expected``, else a :class:`Difference` at the first differing element.

    The first element is the lowest face or vertex id, or the first entry in
    row-major order for a matrix.

    >>> d = difference("vertex", [1.0, 2.0, 4.0, 4.0], [1.0, 2.0, 3.0, 4.0])
    >>> d.index, d.expected, d.actual, d.n_differ
    (2, 3.0, 4.0, 1)
    >>> difference("vertex", [1.0, 2.0], [1.0, 2.0]) is None
    True
    """
    if kind == "matrix":
        if actual.shape[0] <= _DENSE_LIMIT:
            a, e = _dense(actual), _dense(expected)
            ok = _close(a, e, _scale(expected, scale))
            if ok.all():
                return None
            rows, cols = np.nonzero(~ok)
            i, j = int(rows[0]), int(cols[0])
            return Difference(kind, (i, j), _value(e[i, j]), _value(a[i, j]), int((~ok).sum()), ok.size,
                              ~ok, nonfinite=not np.isfinite(a[i, j]))
        A, E = sp.csr_matrix(actual), sp.csr_matrix(expected)
        scale = _scale(E, scale)
        d = (A - E).tocoo()
        e = _entries(E, d.row, d.col)
        bad = ~(np.abs(d.data) <= RTOL * np.abs(e) + ATOL * scale)
        if not bad.any():
            return None
        order = np.lexsort((d.col[bad], d.row[bad]))
        i, j = int(d.row[bad][order[0]]), int(d.col[bad][order[0]])
        a_ij = float(A[i, j])
        return Difference(kind, (i, j), _value(E[i, j]), _value(a_ij), int(bad.sum()),
                          A.shape[0] * A.shape[1], nonfinite=not np.isfinite(a_ij))
    a, e = np.asarray(actual, float), np.asarray(expected, float)
    ok = _close(a, e, _scale(e, scale))
    if ok.ndim == 2:
        ok = ok.all(axis=1)
    if ok.all():
        return None
    k = int(np.flatnonzero(~ok)[0])
    return Difference(kind, k, _value(e[k]), _value(a[k]), int((~ok).sum()), ok.size, ~ok,
                      nonfinite=not np.isfinite(a[k]).all())


def describe_element(kind: str, index, mesh) -> dict:
    """A JSON-ready description of an element: ``{"kind", "index", "boundary", "text"}``.

    A face also has ``"vertices"``; a matrix entry ``(i, j)`` has ``"edge"``
    (None on the diagonal or when ``i`` and ``j`` share no edge).

    >>> import halfedge as he
    >>> mesh = he.shapes.grid(1, 1)                    # faces (0, 1, 3) and (0, 3, 2)
    >>> describe_element("matrix", (0, 3), mesh)["text"]
    'entry (0, 3), edge 0-3 (interior)'
    >>> describe_element("face", 1, mesh)["text"]
    'face 1 = (0, 3, 2) (on the boundary)'
    """
    if kind in ("face", "facevec"):
        f = int(index)
        boundary = bool(any(mesh.face(h ^ 1) == -1 for h in mesh.face_halfedges(f)))
        verts = [int(v) for v in mesh.face_vertices(f)]
        text = f"face {f} = {tuple(verts)}" + (" (on the boundary)" if boundary else "")
        return {"kind": "face", "index": f, "vertices": verts, "boundary": boundary, "text": text}
    if kind == "vertex":
        v = int(index)
        boundary = bool(mesh.is_boundary_vertex(v))
        return {"kind": "vertex", "index": v, "boundary": boundary,
                "text": f"vertex {v}" + (" (on the boundary)" if boundary else " (interior)")}
    i, j = (int(x) for x in index)
    if i == j:
        boundary = bool(mesh.is_boundary_vertex(i))
        return {"kind": "entry", "index": [i, j], "edge": None, "boundary": boundary,
                "text": f"diagonal entry ({i}, {i}), vertex {i}" + (" (on the boundary)" if boundary else "")}
    e = _edge_between(mesh, i, j)
    if e is None:
        return {"kind": "entry", "index": [i, j], "edge": None, "boundary": False,
                "text": f"entry ({i}, {j}): vertices {i} and {j} share no edge, the entry must be 0"}
    boundary = bool(mesh.is_boundary_edge(e))
    return {"kind": "entry", "index": [i, j], "edge": e, "boundary": boundary,
            "text": f"entry ({i}, {j}), edge {i}-{j}" + (" (a boundary edge)" if boundary else " (interior)")}


def _edge_between(mesh, i: int, j: int):
    for h in mesh.outgoing_halfedges(i):
        if mesh.tip(h) == j:
            return int(h >> 1)
    return None


def element_boundary_mask(kind: str, mesh):
    """Per element: on the boundary (faces with a boundary edge, boundary vertices; matrix: dense (V, V))."""
    if kind in ("face", "facevec"):
        return np.asarray(mesh.boundary_halfedge_mask()[mesh.fh_indices() ^ 1].any(axis=1))
    b = np.asarray(mesh.boundary_vertex_mask())
    if kind == "vertex":
        return b
    V = mesh.n_vertices
    mask = np.zeros((V, V), bool)
    ev = mesh.ev_indices()
    be = np.asarray(mesh.boundary_edge_mask())
    mask[ev[be, 0], ev[be, 1]] = mask[ev[be, 1], ev[be, 0]] = True
    mask[np.flatnonzero(b), np.flatnonzero(b)] = True
    return mask


# ------------------------------------------------------------ relations
_NAMED_FACTORS = {2.0: "twice", 0.5: "half", 3.0: "three times", 1 / 3: "a third of", 4.0: "four times",
                  0.25: "a quarter of", -2.0: "minus twice", -0.5: "minus half"}


def _flat(kind, x):
    return _dense(x).ravel() if kind == "matrix" else np.asarray(x, float).ravel()


def relations(kind: str, actual, expected, mesh, scale=None) -> list:
    """Simple relations between a wrong output and the expected one, most specific first.

    Each is ``(name, detail)``: ``("sign", None)`` for ``actual = -expected``,
    ``("factor", c)`` for ``actual = c expected`` (c != 1), ``("offset", c)``
    for ``actual = expected + c``, ``("zero", None)`` for an all-zero
    output, ``("boundary", None)`` when every differing element lies on the
    boundary.

    >>> import halfedge as he
    >>> mesh = he.shapes.grid(1, 1)
    >>> relations("vertex", [2.0, 4.0, 6.0, 8.0], [1.0, 2.0, 3.0, 4.0], mesh)
    [('factor', 2.0)]
    """
    a, e = _flat(kind, actual), _flat(kind, expected)
    if a.shape != e.shape or not np.isfinite(a).all():
        return []
    scale = _scale(e, scale)
    found = []
    if np.abs(e).max(initial=0.0) > ATOL * scale:
        if _close(a, -e, scale).all():
            found.append(("sign", -1.0))
        else:
            c = float(a @ e / (e @ e))
            if abs(c - 1.0) > 1e-6 and abs(c) > 1e-9 and _close(a, c * e, scale).all():
                found.append(("factor", c))
        if not (np.abs(a) > ATOL * scale).any():
            found.append(("zero", None))
    if kind == "vertex" and a.size > 1:
        d = a - e
        c = float(np.median(d))
        if abs(c) > ATOL * scale and _close(a, e + c, scale).all():
            found.append(("offset", c))
    differ = ~_close(a, e, scale)
    if kind == "facevec":
        differ = differ.reshape(-1, 3).any(axis=1)
    on_boundary = element_boundary_mask(kind, mesh).ravel()
    if differ.any() and not differ[~on_boundary].any() and (~on_boundary).any():
        found.append(("boundary", None))
    return found


def factor_text(c: float) -> str:
    """``2.0`` -> ``"twice"``, ``0.5`` -> ``"half"``, other -> ``"1.37 times"``."""
    for value, name in _NAMED_FACTORS.items():
        if abs(c - value) <= 1e-6 * abs(value):
            return name
    return f"{c:.4g} times"
