"""Per-element geometry of triangle meshes: areas, normals, edge vectors, angles, cotangents.

Conventions (docs/conventions.md): halfedge ``fh[f, i]`` goes from ``fv[f, i]``
to ``fv[f, i+1]`` and is opposite the corner ``fv[f, i+2]`` (indices mod 3);
its *edge vector* is ``tip - tail``. The *cotangent of a halfedge* is the
cotangent of the angle opposite it in its face (0 for a boundary halfedge).

Bulk functions (one numpy array per mesh, cached on the mesh with
``mesh.cached`` and returned read-only):

======================  ========  ===================================================
function                shape     value
======================  ========  ===================================================
:func:`face_areas`      (F,)      triangle areas
:func:`face_normals`    (F, 3)    unit normals ``(x1 - x0) x (x2 - x0) / |.|``
:func:`edge_vectors`    (H, 3)    ``x[tip(h)] - x[tail(h)]`` for every halfedge
:func:`corner_angles`   (F, 3)    angle at ``fv[f, c]``, in [0, pi]
:func:`halfedge_cotans`  (H,)     cot of the angle opposite ``h``; 0 on the boundary
:func:`edge_cotan_weights`  (E,)  the edge's cotan weight ``(cot[2e] + cot[2e + 1]) / 2``
:func:`vertex_normals`  (V, 3)    area- or angle-weighted unit vertex normals
:func:`degenerate_faces`  (n,)    faces the operators refuse (see below)
======================  ========  ===================================================

The cotangents are those of the cotangent chain of
:mod:`halfedge.operators.intrinsic`, on the mesh's edge lengths: the cotan
Laplacian is assembled from exactly these edge weights (``L_ij = -w_ij``).
The per-element versions (one halfedge, one face) are in
:mod:`halfedge.operators.circulation`.

Degenerate faces
----------------
A triangle is *degenerate* when ``4 area <= DEGENERACY_TOLERANCE * (l0^2 + l1^2 + l2^2)``
(``DEGENERACY_TOLERANCE = 1e-12``) or its geometry is not finite. The left
over the right is ``1 / (cot a0 + cot a1 + cot a2)``, so this flags exactly the
triangles with a corner angle within about 1e-12 radians of 0 or pi, whose
cotangents and ``1 / area`` are infinite or meaningless. Every function that
divides by an area or needs a unit face normal takes ``degenerate=``:

``"raise"`` (default)
    raise :class:`halfedge.DegenerateGeometryError` naming the faces.
``"clamp"``
    replace the doubled area ``|N|`` of each degenerate face by
    ``max(|N|, DEGENERACY_TOLERANCE / 2 * (l0^2 + l1^2 + l2^2))`` wherever it is
    divided by (cotangents ``dot / |N|``, normals ``N / |N|``, gradients), so
    every cotangent is at most ``1 / DEGENERACY_TOLERANCE`` in magnitude; a face
    whose three vertices coincide (or whose geometry overflows) is dropped:
    its cotangents, normal and gradients are 0. The normal of a clamped face
    is shorter than 1. Areas themselves (:func:`face_areas`, mass matrices)
    are never clamped.

"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from halfedge.errors import DegenerateGeometryError
from halfedge.intrinsic import IntrinsicTriangulation

from .intrinsic import (
    degenerate_triangles_from_lengths,
    edge_cotan_weights_from_halfedges,
    halfedge_cotans_from_corners,
)
from ._checks import (
    CACHE_PREFIX,
    DEGENERACY_TOLERANCE,
    cached_array,
    check_degenerate,
    few,
    raise_degenerate_faces,
    readonly,
)

__all__ = [
    "DEGENERACY_TOLERANCE",
    "face_areas",
    "face_normals",
    "edge_vectors",
    "corner_angles",
    "halfedge_cotans",
    "edge_cotan_weights",
    "vertex_normals",
    "degenerate_faces",
    "own_triangulation",
]

#: Per-face geometry in component-major layout, shared by the vectorized paths.
#: ``edges[i, d]`` (3, 3, F): component d of the edge vector of ``fh[:, i]`` (fv[i] -> fv[i+1]);
#: ``cross`` (3, F): ``N = e0 x e1`` (``|N|`` = twice the area, along the outward normal);
#: ``area`` (F,): true areas ``|N| / 2``;
#: ``corner_dots`` (3, F): ``a . b`` at the corner opposite ``fh[:, i]`` (corner ``i + 2``), where
#: ``a``, ``b`` are the edges leaving that corner (``= -e_{i+1} . e_{i+2}``), so that
#: ``cot[i] = corner_dots[i] / |N|``; ``sq_lengths`` (3, F): ``|e_i|^2``;
#: ``degenerate`` (F,) bool; ``two_area`` (F,): the doubled area divided by (``|N|``, clamped in
#: clamp mode, inf for a dropped face); ``inv_two_area`` (F,): ``1 / two_area`` (0 if dropped).
#:
#: Scale before squaring: the products of a face whose doubled area falls outside [2^-450, 2^450]
#: are computed on its edges divided by ``2^exponent`` (``exponent`` (F,) int: that of the face's
#: largest edge component, 0 for the other faces). Powers of two scale exactly, so for ordinary
#: coordinates the values are the same bits as unscaled arithmetic; for coordinates near 1e-150 or 1e150 the
#: ``scaled_*`` fields (``scaled_cross``, ``scaled_dots``, ``scaled_sq``, ``scaled_two_area``: the
#: same quantities in units of ``2^(2 exponent)``) stay exact where the squares would under- or
#: overflow. Scale-invariant results (angles, cotangents, normals, the degeneracy test) are
#: computed from them; the fields in true units are ``ldexp(scaled, 2 exponent)`` (inf or 0 when
#: the true value is out of the float range). ``scaled_divisor`` (F,): ``scaled_two_area`` after the
#: degeneracy policy (as ``two_area``), for the unit normals.
FaceGeometry = namedtuple("FaceGeometry", "edges cross area corner_dots sq_lengths degenerate two_area inv_two_area "
                                          "exponent scaled_cross scaled_dots scaled_sq scaled_two_area scaled_divisor")

#: Faces per block of the vectorized passes: the temporaries of a block stay in cache.
BLOCK = 1 << 14


def blocks(n: int, size: int = BLOCK):
    """Slices ``[start, stop)`` covering ``range(n)`` in blocks of ``size``."""
    return [slice(start, min(n, start + size)) for start in range(0, n, size)]


# ====================================================== vectorized geometry
def _raw_face_geometry(mesh) -> FaceGeometry:
    """Edge vectors, cross products, corner dots and the degeneracy test of every triangle.

    Computed block by block (explicit component arithmetic on (block,) arrays
    into preallocated outputs, so that the temporaries of one block stay in
    cache): a few dozen numpy calls per block, no Python loop over faces.
    Faces whose doubled area is outside ``[2^-450, 2^450]`` (where a square
    may have under- or overflowed: coordinates near 1e-150 or 1e150, or flat
    faces) are computed again on their edges scaled by a power of two (see
    :data:`FaceGeometry`), so that nothing under- or overflows for
    coordinates between about 1e-300 and 1e300.
    """
    fv = mesh.fv_indices()
    n_faces = fv.shape[0]
    points = np.ascontiguousarray(mesh.positions.T)          # (3, V)
    corners_of = np.ascontiguousarray(fv.T)                  # (3, F)
    edges = np.empty((3, 3, n_faces))                         # (edge i, component d, F)
    cross = np.empty((3, n_faces))
    two_area = np.empty(n_faces)
    corner_dots = np.empty((3, n_faces))
    sq_lengths = np.empty((3, n_faces))
    degenerate = np.empty(n_faces, dtype=bool)
    scratch = np.empty(BLOCK)
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        for part in blocks(n_faces, BLOCK):
            x = points.take(corners_of[:, part], axis=1)      # (component, corner, block)
            e = edges[:, :, part]                             # (edge, component, block)
            for i in range(3):
                np.subtract(x[:, (i + 1) % 3], x[:, i], out=e[i])
            _products(e, cross[:, part], two_area[part], corner_dots[:, part], sq_lengths[:, part],
                      degenerate[part], scratch[:part.stop - part.start])
        exponent = np.zeros(n_faces, dtype=np.int32)
        scaled = [cross, corner_dots, sq_lengths, two_area]
        # scale before squaring where a square may have under- or overflowed
        rescue = np.flatnonzero(~((two_area > 2.0 ** -450) & (two_area < 2.0 ** 450)))
        if rescue.size:
            e = edges[:, :, rescue]
            _, k = np.frexp(np.abs(e).max(axis=(0, 1)))
            k[~np.isfinite(e).all(axis=(0, 1))] = 0
            m = rescue.size
            parts = [np.empty((3, m)), np.empty((3, m)), np.empty((3, m)), np.empty(m)]
            flat = np.empty(m, dtype=bool)
            _products(np.ldexp(e, -k), parts[0], parts[3], parts[1], parts[2], flat, np.empty(m))
            exponent[rescue] = k
            degenerate[rescue] = flat
            scaled = [array.copy() for array in scaled]
            for true, scaled_array, part in zip((cross, corner_dots, sq_lengths, two_area), scaled, parts):
                scaled_array[..., rescue] = part
                true[..., rescue] = np.ldexp(part, 2 * k)       # exact, or 0 / inf out of the float range
    scaled_cross, scaled_dots, scaled_sq, scaled_two_area = scaled
    for array in (edges, cross, corner_dots, sq_lengths, two_area, degenerate, exponent, *scaled):
        array.flags.writeable = False
    return FaceGeometry(edges, cross, readonly(0.5 * two_area), corner_dots, sq_lengths, degenerate,
                        two_area, None, exponent, scaled_cross, scaled_dots, scaled_sq, scaled_two_area, None)


def _products(e, n, w, dots, sq, degenerate, tmp) -> None:
    """Cross product, its length, corner dots, squared lengths and the degeneracy test of (3, 3, m) edges.

    Writes ``n`` (3, m) ``= e0 x e1``, ``w`` (m,) ``= |n|``, ``dots`` (3, m)
    ``= -e_{i+1} . e_{i+2}``, ``sq`` (3, m) ``= |e_i|^2`` and ``degenerate``
    (m,) ``~(|N| > tol / 2 * sum l^2)``; ``tmp`` is (m,) scratch.
    """
    (ax, ay, az), (bx, by, bz), _ = e                        # e0, e1
    for d, (p, q, r, t) in enumerate(((ay, bz, az, by), (az, bx, ax, bz), (ax, by, ay, bx))):
        np.multiply(p, q, out=n[d])
        np.multiply(r, t, out=tmp)
        n[d] -= tmp                                           # N = e0 x e1
    np.multiply(n[0], n[0], out=w)
    for d in (1, 2):
        np.multiply(n[d], n[d], out=tmp)
        w += tmp
    np.sqrt(w, out=w)                                         # |N| = 2 area
    for i in range(3):                                        # -e_{i+1} . e_{i+2}
        p, q = e[(i + 1) % 3], e[(i + 2) % 3]
        np.multiply(p[0], q[0], out=dots[i])
        for d in (1, 2):
            np.multiply(p[d], q[d], out=tmp)
            dots[i] += tmp
        np.negative(dots[i], out=dots[i])
    for i in range(3):                                        # |e_i|^2 = -e_i . (e_{i+1} + e_{i+2})
        np.add(dots[(i + 1) % 3], dots[(i + 2) % 3], out=sq[i])
    # degenerate unless 4 area > tol * (l0^2 + l1^2 + l2^2), i.e. |N| > tol / 2 * sum (scale-invariant);
    # the comparison is False for NaN, so non-finite faces are caught too
    np.add(sq[0], sq[1], out=tmp)
    tmp += sq[2]
    tmp *= 0.5 * DEGENERACY_TOLERANCE
    np.greater(w, tmp, out=degenerate)
    np.logical_not(degenerate, out=degenerate)


def _clamped(two_area, sq_lengths, degenerate):
    """``two_area`` after the clamp policy: raised to ``tol / 2 * sum l^2`` where degenerate, inf if dropped."""
    total = sq_lengths.sum(axis=0)
    out = np.where(degenerate, np.maximum(two_area, 0.5 * DEGENERACY_TOLERANCE * total), two_area)
    dropped = ~(np.isfinite(out) & (out > 0)) | ~np.isfinite(total)
    out[dropped] = np.inf
    return out, dropped


def _finish(raw: FaceGeometry, clamp: bool) -> FaceGeometry:
    """Add the divided-by quantities: ``|N|`` (clamped or not) and its inverse, in true and scaled units."""
    two_area, scaled = raw.two_area, raw.scaled_two_area
    with np.errstate(divide="ignore", over="ignore", invalid="ignore"):
        if clamp and raw.degenerate.any():
            two_area, dropped = _clamped(two_area, raw.sq_lengths, raw.degenerate)
            scaled, _ = _clamped(scaled, raw.scaled_sq, raw.degenerate)
            scaled[dropped] = np.inf
            inv = np.where(dropped, 0.0, 1.0 / two_area)
        else:
            inv = 1.0 / two_area
    return raw._replace(two_area=readonly(two_area), inv_two_area=readonly(inv), scaled_divisor=readonly(scaled))


def raw_face_geometry(mesh, caller: str) -> FaceGeometry:
    """The cached :data:`FaceGeometry` without the divided-by fields (never raises for degeneracy)."""
    mesh.require_triangles(caller)
    return mesh.cached((CACHE_PREFIX, "face_geometry", "raw"), lambda: _raw_face_geometry(mesh))


def face_geometry(mesh, degenerate: str = "raise", caller: str = "face_geometry") -> FaceGeometry:
    """The cached :data:`FaceGeometry` of a triangle mesh, after the degeneracy policy.

    Raises NotATriangleMeshError for polygon meshes, and DegenerateGeometryError
    (naming the faces) if ``degenerate="raise"`` and a face is degenerate.
    """
    clamp = check_degenerate(degenerate, caller)
    raw = raw_face_geometry(mesh, caller)
    if not clamp and raw.degenerate.any():
        raise_degenerate_faces(caller, np.flatnonzero(raw.degenerate), mesh.positions)
    return mesh.cached((CACHE_PREFIX, "face_geometry", clamp), lambda: _finish(raw, clamp))


def degenerate_faces(mesh) -> np.ndarray:
    """Faces that the operators reject as degenerate.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.

    Returns
    -------
    (n,) int64 array
        Increasing face indices ``f`` with ``4 area_f <= DEGENERACY_TOLERANCE *
        (l0^2 + l1^2 + l2^2)`` (a corner angle within ~1e-12 rad of 0 or pi) or
        non-finite geometry. Empty for a healthy mesh.

    Examples
    --------
    >>> import halfedge as he
    >>> from halfedge.operators import degenerate_faces
    >>> mesh = he.SurfaceMesh([[0, 0, 0], [1, 0, 0], [2, 0, 0], [1, 1, 0]], [[0, 1, 3], [1, 2, 3], [0, 2, 1]])
    >>> degenerate_faces(mesh)   # face 2 is the flat triangle 0, 2, 1
    array([2])
    """
    return np.flatnonzero(raw_face_geometry(mesh, "degenerate_faces").degenerate)


def face_areas(mesh) -> np.ndarray:
    """Area of every triangle.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh (degenerate faces are fine: their area is 0 or tiny).

    Returns
    -------
    (F,) float64 read-only array
        ``|(x1 - x0) x (x2 - x0)| / 2`` for face ``(x0, x1, x2)``. Cached.

    Raises
    ------
    NotATriangleMeshError
        A face is not a triangle (use ``mesh.triangulated()``).

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import face_areas
    >>> face_areas(shapes.grid(1, 1)).tolist()
    [0.5, 0.5]
    """
    return raw_face_geometry(mesh, "face_areas").area


def face_normals(mesh, degenerate: str = "raise") -> np.ndarray:
    """Unit outward normal of every triangle.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh; faces counter-clockwise around the outward normal.
    degenerate : {"raise", "clamp"}
        What to do with degenerate faces (module docstring); with ``"clamp"``
        their normal is ``N / max(|N|, eps)``, shorter than 1 (0 if N = 0).

    Returns
    -------
    (F, 3) float64 read-only array
        ``n_f = N_f / |N_f|`` with ``N_f = (x1 - x0) x (x2 - x0)``. Cached.

    Raises
    ------
    NotATriangleMeshError, DegenerateGeometryError

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import face_normals
    >>> face_normals(shapes.grid(1, 1))[0].tolist()   # flat grids face +z
    [0.0, 0.0, 1.0]
    """
    geo = face_geometry(mesh, degenerate, "face_normals")
    def compute():
        with np.errstate(divide="ignore", invalid="ignore"):
            return (geo.scaled_cross * (1.0 / geo.scaled_divisor)).T   # scale-invariant: from the scaled fields
    return cached_array(mesh, ("face_normals", degenerate), compute)


def edge_vectors(mesh) -> np.ndarray:
    """The vector of every halfedge, tip minus tail.

    Parameters
    ----------
    mesh : SurfaceMesh
        Any mesh (polygons too).

    Returns
    -------
    (H, 3) float64 read-only array
        ``x[tip(h)] - x[tail(h)]``; boundary halfedges included, and
        ``edge_vectors(mesh)[h ^ 1] == -edge_vectors(mesh)[h]``. For a
        triangle, ``fh[f, i]`` gives the practical's ``e_jk`` of the corner
        ``fv[f, i - 1]``. Cached.

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import edge_vectors
    >>> mesh = shapes.grid(1, 1)
    >>> h = mesh.halfedge_of_face(0)
    >>> (mesh.tail(h), mesh.tip(h)), edge_vectors(mesh)[h].tolist()
    ((0, 1), [1.0, 0.0, 0.0])
    """
    def compute():
        positions = mesh.positions
        return positions[mesh.halfedge_tip] - positions[mesh.halfedge_tail]
    return cached_array(mesh, ("edge_vectors",), compute)


def corner_angles(mesh) -> np.ndarray:
    """Interior angle of every triangle corner.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh. Never raises for degenerate faces: a flat triangle
        has angles (0, 0, pi); a corner at a zero-length edge gets angle 0.

    Returns
    -------
    (F, 3) float64 read-only array
        ``angles[f, c]`` is the angle at vertex ``fv[f, c]`` between the edges
        to ``fv[f, c+1]`` and ``fv[f, c+2]``, computed as
        ``atan2(|a x b|, a . b)`` (accurate for tiny and near-pi angles); the
        rows sum to pi. Cached.

    Raises
    ------
    NotATriangleMeshError

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> from halfedge.operators import corner_angles
    >>> np.degrees(corner_angles(shapes.grid(1, 1))[0]).round(6).tolist()
    [45.0, 90.0, 45.0]
    """
    geo = raw_face_geometry(mesh, "corner_angles")

    def compute():
        # corner c is opposite fh[:, c + 1]; |a x b| = |N| at every corner; atan2 of the scaled
        # values (the same ratio), so that tiny and huge coordinates give the same angles
        w = geo.scaled_two_area
        return np.stack([np.arctan2(w, geo.scaled_dots[(c + 1) % 3]) for c in range(3)], axis=1)
    return cached_array(mesh, ("corner_angles",), compute)


def own_triangulation(mesh, degenerate: str = "raise", caller: str = "own_triangulation") -> IntrinsicTriangulation:
    """The mesh's triangulation as an :class:`~halfedge.intrinsic.IntrinsicTriangulation` (cached).

    Its edge lengths, corner cotangents and areas (computed once, with
    ``degenerate="clamp"``) are what the vectorized cotangents, Laplacian and
    mass matrices are made of (``IntrinsicTriangulation.of_mesh``). Raises
    NotATriangleMeshError for a polygon mesh, and DegenerateGeometryError
    naming the faces with ``4 A <= DEGENERACY_TOLERANCE * (a^2 + b^2 + c^2)``
    when ``degenerate="raise"`` (the test of :func:`degenerate_faces`, here
    from the edge lengths).
    """
    mesh.require_triangles(caller)
    clamp = check_degenerate(degenerate, caller)

    def compute():
        triangulation = IntrinsicTriangulation.of_mesh(mesh, degenerate="clamp")
        flat = degenerate_triangles_from_lengths(triangulation.lengths, areas=triangulation.areas)
        for array in (triangulation.lengths, triangulation.cotangents, triangulation.areas, flat):
            array.flags.writeable = False
        return triangulation, flat
    triangulation, flat = mesh.cached((CACHE_PREFIX, "own_triangulation"), compute)
    if not clamp and flat.any():
        raise_degenerate_faces(caller, np.flatnonzero(flat), mesh.positions)
    return triangulation


def halfedge_cotans(mesh, degenerate: str = "raise") -> np.ndarray:
    """Cotangent of the angle opposite every halfedge.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    degenerate : {"raise", "clamp"}
        What to do with degenerate faces (module docstring).

    Returns
    -------
    (H,) float64 read-only array
        ``cot[h]`` is the cotangent of the angle at ``tip(next(h))`` (the
        corner of ``face(h)`` opposite ``h``); 0 for boundary halfedges.
        Negative opposite an obtuse angle. Computed from the edge lengths,
        ``(b^2 + c^2 - a^2) / (4 A)`` (:mod:`halfedge.operators.intrinsic`);
        :func:`halfedge.operators.circulation.halfedge_cotan` computes one from
        the edge vectors, ``a . b / |a x b|``. Cached.

    Raises
    ------
    NotATriangleMeshError, DegenerateGeometryError

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import halfedge_cotans
    >>> mesh = shapes.grid(1, 1)      # face 0 has angles 45, 90, 45 degrees at its corners 0, 1, 2
    >>> (halfedge_cotans(mesh)[mesh.fh_indices()[0]].round(12) + 0.0).tolist()   # fh[0, i] is opposite corner i+2
    [1.0, 1.0, 0.0]
    """
    triangulation = own_triangulation(mesh, degenerate, "halfedge_cotans")

    def compute():
        return halfedge_cotans_from_corners(triangulation.face_halfedges, triangulation.cotangents,
                                            mesh.n_halfedges)
    return cached_array(mesh, ("halfedge_cotans",), compute)


def edge_cotan_weights(mesh, degenerate: str = "raise") -> np.ndarray:
    """The cotan weight of every edge, ``w_e = (cot alpha + cot beta) / 2`` (the practical's ``omega_ij``).

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    degenerate : {"raise", "clamp"}
        What to do with degenerate faces (module docstring).

    Returns
    -------
    (E,) float64 read-only array
        ``w_e = (cot[2e] + cot[2e + 1]) / 2`` with ``cot`` of
        :func:`halfedge_cotans`: a boundary edge has one cotangent, halved.
        :func:`halfedge.operators.cotan_laplacian` is ``L_ij = -w_ij``,
        ``L_ii = sum_j w_ij``. Cached.

    Raises
    ------
    NotATriangleMeshError, DegenerateGeometryError

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import edge_cotan_weights
    >>> mesh = shapes.vertex_onering(6)         # six equilateral triangles around vertex 0
    >>> edge_cotan_weights(mesh)[mesh.halfedge_of_vertex(0) // 2].round(6)   # cot 60 degrees
    np.float64(0.57735)
    """
    cot = halfedge_cotans(mesh, degenerate)

    def compute():
        return edge_cotan_weights_from_halfedges(cot)
    return cached_array(mesh, ("edge_cotan_weights",), compute)


def vertex_normals(mesh, weighting: str = "area", degenerate: str = "raise") -> np.ndarray:
    """Unit vertex normals: a weighted sum of the adjacent face normals, normalized.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    weighting : {"area", "angle"}
        ``"area"`` (default): ``sum_t area_t n_t`` (the sum of the cross
        products ``N_t``, libigl's ``PER_VERTEX_NORMALS_WEIGHTING_TYPE_AREA``);
        ``"angle"``: ``sum_t theta_t n_t`` with ``theta_t`` the corner angle of
        ``t`` at the vertex (Thuermer and Wuethrich 1998; libigl's ``ANGLE``).
    degenerate : {"raise", "clamp"}
        What to do with degenerate faces (module docstring); with ``"clamp"``
        a vertex whose weighted sum vanishes gets the zero vector.

    Returns
    -------
    (V, 3) float64 read-only array
        Unit normals; isolated vertices get the zero vector. Cached.

    Raises
    ------
    NotATriangleMeshError
    DegenerateGeometryError
        A face is degenerate, or the weighted sum at a vertex is zero (faces
        folded onto each other), with ``degenerate="raise"``.

    Examples
    --------
    >>> from halfedge import shapes
    >>> from halfedge.operators import vertex_normals
    >>> vertex_normals(shapes.grid(2, 2))[4].tolist()
    [0.0, 0.0, 1.0]
    """
    if weighting not in ("area", "angle"):
        raise ValueError(f"vertex_normals: weighting must be 'area' or 'angle', got {weighting!r}")
    geo = face_geometry(mesh, degenerate, "vertex_normals")

    def compute():
        fv = mesh.fv_indices()
        n_v = mesh.n_vertices
        if weighting == "area":
            # N_t at each corner, relative to the largest face's scale (2^(2 exponent)): the weights of
            # faces far smaller than the largest underflow to 0, as they should
            top = int(geo.exponent.max()) if geo.exponent.size else 0
            relative = np.ldexp(geo.scaled_cross, 2 * (geo.exponent.astype(np.int64) - top))
            weighted = [np.repeat(relative[d], 3) for d in range(3)]
            corners = fv.ravel()
        else:
            with np.errstate(divide="ignore", invalid="ignore"):
                unit = geo.scaled_cross * (1.0 / geo.scaled_divisor)
            angles = corner_angles(mesh).T                                 # (3 corners, F)
            weighted = [(angles * unit[d]).ravel() for d in range(3)]
            corners = fv.T.ravel()
        total = np.stack([np.bincount(corners, weights=w, minlength=n_v) for w in weighted], axis=1)
        # scale before squaring by a power of two (exact) so that the length neither under- nor overflows
        _, peak = np.frexp(np.abs(total).max(axis=1))
        direction = np.ldexp(total, -peak[:, None])
        length = np.sqrt((direction * direction).sum(axis=1))
        used = mesh.vertex_halfedge >= 0
        bad = used & ~(length > 0)
        if bad.any() and degenerate == "raise":
            raise DegenerateGeometryError(
                f"vertex_normals: the weighted normal sum vanishes at vertex {few(np.flatnonzero(bad))} "
                f"(faces folded onto each other); pass degenerate='clamp' to get zero vectors there")
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where((length > 0)[:, None], direction / length[:, None], 0.0)
    return cached_array(mesh, ("vertex_normals", weighting, degenerate), compute)
