"""The practical's operators as the practical writes them: loops over the circulators.

This file is the readable specification of :mod:`halfedge.operators`: one
function per formula, in the order of the practical's questions, each a loop
over the mesh's circulators whose lines read like the formulas. The
operators' ``method="circulation"`` calls these functions; the default
``method="vectorized"`` computes the same values with numpy on the halfedge
arrays, and the tests hold the two equal (to 1e-12, with the same sparsity
pattern for matrices).

========  ============================================  ===================================================
question  quantity                                      function
========  ============================================  ===================================================
Q2        edge vector, area, normal of a face           :func:`halfedge_vector`, :func:`face_area`,
                                                        :func:`face_normal`, :func:`double_area`
Q3        gradient of a vertex function                 :func:`gradient`, :func:`gradient_matrix`
Q4        divergence of a face vector field             :func:`divergence`, :func:`divergence_matrix`
Q5        curl, rotation by 90 degrees                  :func:`curl`, :func:`curl_matrix`, :func:`rotate`
Q6        cotangent, cotan Laplacian, vertex area,      :func:`halfedge_cotan`, :func:`cotan_laplacian`,
          mass matrix                                   :func:`vertex_area`, :func:`mass_matrix`
--------  --------------------------------------------  ---------------------------------------------------
K         corner angle, angle defect (Gaussian          :func:`corner_angle`, :func:`angle_defect`,
          curvature), boundary turning angle            :func:`boundary_geodesic_curvature`
H         mean curvature normal ``sum w (x_i - x_j)``   :func:`mean_curvature_normal`
II        Max's vertex normal, a face's shape           :func:`max_normal`, :func:`face_shape_operator`,
          operator (the gradient of the normals) and    :func:`second_fundamental_form`,
          its form, tangent frames, principal           :func:`tangent_frame`, :func:`rotate_onto`,
          curvatures                                    :func:`principal_curvatures`
uv        mean-value weight (Tutte embedding)           :func:`mean_value_weight`
P         polygon meshes (de Goes, Butts and Desbrun    :func:`polygon_vector_area`, :func:`polygon_centroid`,
          2020): vector area, centroid, area and        :func:`polygon_area_and_normal`,
          normal, hat gradients, gradient,              :func:`polygon_hat_gradients`, :func:`polygon_gradient`,
          divergence, curl, rotation, the stabilized    :func:`polygon_gradient_matrix`, :func:`polygon_divergence`,
          Laplacian's element matrix and assembly,      :func:`polygon_divergence_matrix`, :func:`polygon_curl`,
          the lumped vertex area and mass matrix;       :func:`polygon_curl_matrix`, :func:`polygon_rotate`,
          the virtual refinement of Bunge et al.        :func:`polygon_laplacian_element`,
          (2020): virtual vertex, element, Laplacian    :func:`polygon_laplacian`, :func:`polygon_vertex_area`,
                                                        :func:`polygon_mass_matrix`, :func:`polygon_virtual_vertex`,
                                                        :func:`polygon_virtual_refinement_element`,
                                                        :func:`polygon_virtual_refinement_laplacian`
========  ============================================  ===================================================

Rows K to uv are the neighbouring practicals' one-ring formulas (curvature
and parameterization): the specification of :mod:`halfedge.operators.curvature`
and of the mean-value weights of :func:`halfedge.solvers.tutte_embedding`.
Row P is the practical's operators on any polygon mesh, the specification of
:mod:`halfedge.operators.polygon`: the practical's ``e_jk`` becomes the chord
``x_prev - x_next`` between a corner's neighbours in its face.

Notation (docs/conventions.md): a face ``t = (i, j, k)`` lists its vertices
counter-clockwise around the outward normal ``n_t``; ``a_t`` is its area and
``e_jk = x_k - x_j`` the edge opposite ``i``. Walking around vertex ``i``,
an outgoing halfedge ``h = i -> j`` has the face ``t = face(h)`` on its
left (-1 on the boundary), and ``next(h)`` is ``j -> k``: the practical's
``e_jk``.

Vectors are :class:`Vec3`, with the arithmetic of the formulas
(``u + v``, ``u - v``, ``s * u``, ``u / s``, ``u.dot(v)``, ``u.cross(v)``,
``u.norm()``). Functions are one vertex function ``f`` (a sequence of V
numbers) or one face field ``U`` (F rows of 3 numbers); the results are
numpy arrays and scipy sparse matrices.

Degenerate faces (zero or near-zero area, :func:`halfedge.operators.degenerate_faces`)
make ``1 / area`` meaningless: by default a function that divides by an area
raises :class:`halfedge.DegenerateGeometryError` naming the face;
``degenerate="clamp"`` bounds the divisor below instead
(:func:`double_area`, docs/conventions.md section 6).

>>> from halfedge import shapes
>>> from halfedge.operators import circulation
>>> mesh = shapes.vertex_onering(6)                 # six equilateral triangles around vertex 0
>>> round(circulation.halfedge_cotan(mesh, 0), 6)   # cot 60 degrees
0.57735
>>> L = circulation.cotan_laplacian(mesh)
>>> round(float(L[0, 0]), 6)                        # six edges of weight cot 60
3.464102
"""

from __future__ import annotations

import math

import numpy as np
import scipy.sparse as sp

from halfedge.errors import DegenerateGeometryError

from ._checks import CACHE_PREFIX, DEGENERACY_TOLERANCE, csr_from_triplets

__all__ = [
    "Vec3",
    "vertex_positions",
    "halfedge_vector",
    "face_area",
    "double_area",
    "face_normal",
    "gradient",
    "gradient_matrix",
    "divergence",
    "divergence_matrix",
    "curl",
    "curl_matrix",
    "rotate",
    "halfedge_cotan",
    "cotan_laplacian",
    "vertex_area",
    "mass_matrix",
    # the neighbouring practicals: curvature and parameterization
    "corner_angle",
    "angle_defect",
    "boundary_geodesic_curvature",
    "mean_curvature_normal",
    "max_normal",
    "face_shape_operator",
    "second_fundamental_form",
    "tangent_frame",
    "rotate_onto",
    "principal_curvatures",
    "mean_value_weight",
    # polygon meshes (de Goes, Butts and Desbrun 2020)
    "polygon_vector_area",
    "polygon_centroid",
    "polygon_area_and_normal",
    "polygon_hat_gradients",
    "polygon_gradient",
    "polygon_gradient_matrix",
    "polygon_divergence",
    "polygon_divergence_matrix",
    "polygon_curl",
    "polygon_curl_matrix",
    "polygon_rotate",
    "polygon_laplacian_element",
    "polygon_laplacian",
    "polygon_vertex_area",
    "polygon_mass_matrix",
    "polygon_virtual_vertex",
    "polygon_virtual_refinement_element",
    "polygon_virtual_refinement_laplacian",
]


class Vec3:
    """A 3-vector with the arithmetic of the formulas.

    ``u + v``, ``u - v``, ``-u``, ``s * u``, ``u * s``, ``u / s``, ``u.dot(v)``, ``u.cross(v)``, ``u.norm()``.

    Iterating gives ``x, y, z`` (so ``np.array(list(u))`` or ``tuple(u)`` work).

    >>> u, v = Vec3(1.0, 0.0, 0.0), Vec3(0.0, 2.0, 0.0)
    >>> u.cross(v), (u + v).dot(v), (3 * u - v / 2).dot(3 * u - v / 2)
    (Vec3(0.0, 0.0, 2.0), 4.0, 10.0)
    """

    __slots__ = ("x", "y", "z")

    def __init__(self, x: float, y: float, z: float):
        self.x, self.y, self.z = x, y, z

    def __add__(self, other: "Vec3") -> "Vec3":
        return Vec3(self.x + other.x, self.y + other.y, self.z + other.z)

    def __sub__(self, other: "Vec3") -> "Vec3":
        return Vec3(self.x - other.x, self.y - other.y, self.z - other.z)

    def __neg__(self) -> "Vec3":
        return Vec3(-self.x, -self.y, -self.z)

    def __mul__(self, s: float) -> "Vec3":
        return Vec3(self.x * s, self.y * s, self.z * s)

    __rmul__ = __mul__

    def __truediv__(self, s: float) -> "Vec3":
        return Vec3(self.x / s, self.y / s, self.z / s)

    def dot(self, other: "Vec3") -> float:
        return self.x * other.x + self.y * other.y + self.z * other.z

    def cross(self, other: "Vec3") -> "Vec3":
        return Vec3(self.y * other.z - self.z * other.y,
                    self.z * other.x - self.x * other.z,
                    self.x * other.y - self.y * other.x)

    def norm(self) -> float:
        # math.hypot scales before squaring: exact for tiny and huge vectors (1e-300 .. 1e300)
        return math.hypot(self.x, self.y, self.z)

    def __iter__(self):
        yield self.x
        yield self.y
        yield self.z

    def __repr__(self) -> str:
        return f"Vec3({self.x!r}, {self.y!r}, {self.z!r})"


def vertex_positions(mesh) -> list:
    """The vertex positions ``x`` as a list of :class:`Vec3` (made once per mesh).

    >>> from halfedge import shapes
    >>> vertex_positions(shapes.grid(1, 1))[3]
    Vec3(1.0, 1.0, 0.0)
    """
    return mesh.cached((CACHE_PREFIX, "circulation", "positions"),
                       lambda: [Vec3(*p) for p in mesh.positions.tolist()])


# ================================================== Q2: per-element geometry
def halfedge_vector(mesh, h: int) -> Vec3:
    """The edge vector of halfedge ``h``: ``x[tip(h)] - x[tail(h)]``.

    >>> from halfedge import shapes
    >>> mesh = shapes.grid(1, 1)
    >>> h = mesh.halfedge_of_face(0)                  # from vertex 0 to vertex 1
    >>> halfedge_vector(mesh, h)
    Vec3(1.0, 0.0, 0.0)
    """
    x = vertex_positions(mesh)
    return x[mesh.tip(h)] - x[mesh.tail(h)]


def face_area(mesh, f: int) -> float:
    """Area ``a_t`` of triangle ``f = (i, j, k)``: ``|(x_j - x_i) x (x_k - x_i)| / 2`` (never clamped).

    >>> from halfedge import shapes
    >>> face_area(shapes.grid(1, 1), 0)
    0.5
    """
    x = vertex_positions(mesh)
    i, j, k = mesh.face_vertices(f)
    return (x[j] - x[i]).cross(x[k] - x[i]).norm() / 2


def double_area(mesh, f: int, degenerate: str = "raise") -> float:
    """``2 a_t = |(x_j - x_i) x (x_k - x_i)|``, the doubled area of triangle ``f`` that the formulas divide by.

    With ``degenerate="clamp"`` a degenerate triangle gets
    ``max(2 a_t, DEGENERACY_TOLERANCE / 2 * (l0^2 + l1^2 + l2^2))``, and ``inf``
    (so that what is divided by it is 0) when its vertices coincide;
    ``"raise"`` raises DegenerateGeometryError for it.

    >>> from halfedge import shapes
    >>> double_area(shapes.grid(1, 1), 0)
    1.0
    """
    x = vertex_positions(mesh)
    i, j, k = mesh.face_vertices(f)
    return _divisor(x[j] - x[i], x[k] - x[i], f, degenerate)


def face_normal(mesh, f: int, degenerate: str = "raise") -> Vec3:
    """Unit outward normal ``n_t = N / |N|`` of triangle ``f = (i, j, k)``, ``N = (x_j - x_i) x (x_k - x_i)``.

    >>> from halfedge import shapes
    >>> face_normal(shapes.grid(1, 1), 0)             # flat grids face +z
    Vec3(0.0, 0.0, 1.0)
    """
    x = vertex_positions(mesh)
    i, j, k = mesh.face_vertices(f)
    a, b = x[j] - x[i], x[k] - x[i]
    return a.cross(b) / _divisor(a, b, f, degenerate)


def _divisor(a: Vec3, b: Vec3, face: int, degenerate: str) -> float:
    """``|a x b|`` for two edges of triangle ``face`` leaving one corner, after the degeneracy policy."""
    two_area = a.cross(b).norm()
    c = b - a
    total = a.dot(a) + b.dot(b) + c.dot(c)                 # l0^2 + l1^2 + l2^2
    if not _is_degenerate(two_area, total, face, degenerate):
        return two_area
    clamped = max(two_area, 0.5 * DEGENERACY_TOLERANCE * total)
    return clamped if math.isfinite(clamped) and clamped > 0 else math.inf


def _is_degenerate(two_area: float, total: float, face: int, degenerate: str) -> bool:
    """The test of :func:`halfedge.operators.degenerate_faces` for one triangle; raises unless ``degenerate="clamp"``.

    ``two_area`` is twice its area and ``total`` the sum of its squared edge lengths.
    """
    if 2.0 * two_area > DEGENERACY_TOLERANCE * total and math.isfinite(total):
        return False
    if degenerate != "clamp":
        raise DegenerateGeometryError(
            f"face {face} is degenerate (zero or near-zero area, or non-finite geometry): pass "
            f"degenerate='clamp' to clamp its area (see halfedge.operators.DEGENERACY_TOLERANCE)")
    return True


# ============================================================ Q3: gradient
def gradient(mesh, f, degenerate: str = "raise") -> np.ndarray:
    """Per-face gradient of a vertex function (Q3): ``grad f_t = sum_i f_i grad phi_i``.

    ``grad phi_i = (n_t x e_jk) / (2 a_t)`` for the corner ``i`` of ``t = (i, j, k)``.

    Parameters
    ----------
    mesh : SurfaceMesh
        A triangle mesh.
    f : sequence of V floats
    degenerate : {"raise", "clamp"}

    Returns
    -------
    (F, 3) float64 array

    Examples
    --------
    >>> from halfedge import shapes
    >>> mesh = shapes.grid(2, 2)
    >>> gradient(mesh, 3 * mesh.positions[:, 0])[0].round(12).tolist()
    [3.0, 0.0, 0.0]
    """
    x = vertex_positions(mesh)
    f = np.asarray(f, dtype=np.float64).tolist()
    grad = []
    for t in range(mesh.n_faces):
        i, j, k = mesh.face_vertices(t)
        n, two_area = face_normal(mesh, t, degenerate), double_area(mesh, t, degenerate)
        g = Vec3(0.0, 0.0, 0.0)
        for a, b, c in ((i, j, k), (j, k, i), (k, i, j)):     # each corner a, with e_bc opposite it
            grad_phi = n.cross(x[c] - x[b]) / two_area
            g = g + f[a] * grad_phi
        grad.append(tuple(g))
    return np.array(grad, dtype=np.float64).reshape(mesh.n_faces, 3)


def gradient_matrix(mesh, degenerate: str = "raise") -> sp.csr_matrix:
    """(3F, V) gradient matrix: ``G[3t + c, a] = (grad phi_a)_c`` for the three vertices ``a`` of each face ``t``.

    ``(G @ f).reshape(F, 3) == gradient(mesh, f)``.

    >>> from halfedge import shapes
    >>> gradient_matrix(shapes.grid(2, 2)).shape
    (24, 9)
    """
    x = vertex_positions(mesh)
    entries = []                                          # (row, column, value)
    for t in range(mesh.n_faces):
        i, j, k = mesh.face_vertices(t)
        n, two_area = face_normal(mesh, t, degenerate), double_area(mesh, t, degenerate)
        for a, b, c in ((i, j, k), (j, k, i), (k, i, j)):
            grad_phi = n.cross(x[c] - x[b]) / two_area
            entries += [(3 * t + component, a, value) for component, value in enumerate(grad_phi)]
    return csr_from_triplets(entries, (3 * mesh.n_faces, mesh.n_vertices))


# ========================================================== Q4: divergence
def divergence(mesh, U, degenerate: str = "raise") -> np.ndarray:
    """The practical's vertex divergence: ``div(U)_i = - sum over faces t = (i, j, k) around i of u_t . (n_t x e_jk)``.

    Parameters
    ----------
    mesh : SurfaceMesh
    U : F rows of 3 floats
    degenerate : {"raise", "clamp"}

    Returns
    -------
    (V,) float64 array
        Not divided by any area (twice the weak divergence, see docs/conventions.md).

    Examples
    --------
    >>> import numpy as np
    >>> from halfedge import shapes
    >>> mesh = shapes.vertex_onering(6)
    >>> f = -np.sum(mesh.positions ** 2, axis=1)      # maximum at the centre: a sink
    >>> bool(divergence(mesh, gradient(mesh, f))[0] < 0)
    True
    """
    u = _vectors(U)
    div = [0.0] * mesh.n_vertices
    for i in range(mesh.n_vertices):
        for h in mesh.outgoing_halfedges(i):              # h = i -> j, counter-clockwise
            t = mesh.face(h)
            if t == -1:
                continue                                  # the outgoing boundary halfedge has no face
            e_jk = halfedge_vector(mesh, mesh.next(h))    # j -> k: the edge of t opposite i
            div[i] -= u[t].dot(face_normal(mesh, t, degenerate).cross(e_jk))
    return np.array(div, dtype=np.float64)


def divergence_matrix(mesh, degenerate: str = "raise") -> sp.csr_matrix:
    """(V, 3F) divergence matrix: ``D[i, 3t + c] = -(n_t x e_jk)_c`` for each face ``t = (i, j, k)`` around ``i``.

    >>> from halfedge import shapes
    >>> divergence_matrix(shapes.grid(2, 2)).shape
    (9, 24)
    """
    entries = []                                          # (row, column, value)
    for i in range(mesh.n_vertices):
        for h in mesh.outgoing_halfedges(i):              # h = i -> j in face t = (i, j, k)
            t = mesh.face(h)
            if t == -1:
                continue
            n_cross_e = face_normal(mesh, t, degenerate).cross(halfedge_vector(mesh, mesh.next(h)))
            entries += [(i, 3 * t + c, -value) for c, value in enumerate(n_cross_e)]
    return csr_from_triplets(entries, (mesh.n_vertices, 3 * mesh.n_faces))


# ================================================== Q5: curl and rotation
def curl(mesh, U) -> np.ndarray:
    """The practical's vertex curl: ``curl(U)_i = sum over faces t = (i, j, k) around i of u_t . e_jk``.

    Needs no area or normal: degenerate faces are fine.

    >>> import numpy as np
    >>> from halfedge import shapes
    >>> mesh = shapes.vertex_onering(6)
    >>> f = np.sin(mesh.positions[:, 0])
    >>> abs(float(curl(mesh, gradient(mesh, f))[0])) < 1e-14     # curl grad = 0 inside
    True
    """
    u = _vectors(U)
    result = [0.0] * mesh.n_vertices
    for i in range(mesh.n_vertices):
        for h in mesh.outgoing_halfedges(i):              # h = i -> j, counter-clockwise
            t = mesh.face(h)
            if t == -1:
                continue
            e_jk = halfedge_vector(mesh, mesh.next(h))    # j -> k: the edge of t opposite i
            result[i] += u[t].dot(e_jk)
    return np.array(result, dtype=np.float64)


def curl_matrix(mesh) -> sp.csr_matrix:
    """(V, 3F) curl matrix: ``C[i, 3t + c] = (e_jk)_c`` for each face ``t = (i, j, k)`` around ``i``.

    >>> from halfedge import shapes
    >>> curl_matrix(shapes.grid(2, 2)).shape
    (9, 24)
    """
    entries = []                                          # (row, column, value)
    for i in range(mesh.n_vertices):
        for h in mesh.outgoing_halfedges(i):              # h = i -> j in face t = (i, j, k)
            t = mesh.face(h)
            if t == -1:
                continue
            e_jk = halfedge_vector(mesh, mesh.next(h))
            entries += [(i, 3 * t + c, value) for c, value in enumerate(e_jk)]
    return csr_from_triplets(entries, (mesh.n_vertices, 3 * mesh.n_faces))


def rotate(mesh, U, degenerate: str = "raise") -> np.ndarray:
    """Rotation by 90 degrees in each face, anticlockwise seen from outside: ``Rot u_t = n_t x u_t``.

    >>> from halfedge import shapes
    >>> rotate(shapes.grid(1, 1), [[1, 0, 0], [0, 1, 0]]).tolist()
    [[0.0, 1.0, 0.0], [-1.0, 0.0, 0.0]]
    """
    u = _vectors(U)
    rotated = [tuple(face_normal(mesh, t, degenerate).cross(u[t])) for t in range(mesh.n_faces)]
    return np.array(rotated, dtype=np.float64).reshape(mesh.n_faces, 3)


# ================================================ Q6: the cotan Laplacian
def halfedge_cotan(mesh, h: int, degenerate: str = "raise") -> float:
    """Cotangent of the angle opposite halfedge ``h`` in its face; 0 for a boundary halfedge.

    The corner opposite ``h`` is ``o = tip(next(h))``; with ``a = x[tail(h)] - x[o]``
    and ``b = x[tip(h)] - x[o]``, ``cot = a . b / |a x b|`` (negative for an obtuse angle).

    >>> from halfedge import shapes
    >>> mesh = shapes.grid(1, 1)                       # right isosceles triangles
    >>> [round(halfedge_cotan(mesh, h), 12) + 0.0 for h in mesh.face_halfedges(0)]
    [1.0, 1.0, 0.0]
    """
    t = mesh.face(h)
    if t == -1:
        return 0.0
    x = vertex_positions(mesh)
    o = x[mesh.tip(mesh.next(h))]                         # the corner opposite h
    a, b = x[mesh.tail(h)] - o, x[mesh.tip(h)] - o
    return a.dot(b) / _divisor(a, b, t, degenerate)


def cotan_laplacian(mesh, degenerate: str = "raise") -> sp.csr_matrix:
    """(V, V) weak cotan Laplacian (Q6): ``L_ij = -w_ij`` on edges, ``L_ii = sum_j w_ij``.

    ``w_ij = (cot alpha_ij + cot beta_ij) / 2``, the angles opposite the edge ``ij``.

    Symmetric positive semi-definite; rows sum to 0. One entry per outgoing
    halfedge of each vertex, plus the diagonal.

    >>> from halfedge import shapes
    >>> L = cotan_laplacian(shapes.vertex_onering(6))
    >>> round(float(L[0, 1]), 6), round(float(L[1, 2]), 6)   # interior edge; boundary edge: one cotangent
    (-0.57735, -0.288675)
    """
    entries = []                                          # (row, column, value)
    for i in range(mesh.n_vertices):
        diagonal = 0.0
        for h in mesh.outgoing_halfedges(i):              # h = i -> j, counter-clockwise
            j = mesh.tip(h)
            w = (halfedge_cotan(mesh, h, degenerate) + halfedge_cotan(mesh, mesh.twin(h), degenerate)) / 2
            entries.append((i, j, -w))                    # L_ij = -w_ij
            diagonal += w                                 # L_ii = sum_j w_ij
        entries.append((i, i, diagonal))
    return csr_from_triplets(entries, (mesh.n_vertices, mesh.n_vertices))


def vertex_area(mesh, v: int, kind: str = "barycentric", degenerate: str = "raise") -> float:
    """The area of vertex ``v``: a third of its faces' areas (``"barycentric"``), or its mixed Voronoi area.

    ``"voronoi"`` (Meyer, Desbrun, Schroeder and Barr 2003): in a face
    ``t = (v, j, k)`` without obtuse angle, ``v`` gets its Voronoi cell
    ``(|x_j - x_v|^2 cot k + |x_k - x_v|^2 cot j) / 8``; in an obtuse face it
    gets ``a_t / 2`` if the obtuse angle is at ``v``, else ``a_t / 4``. With
    ``degenerate="clamp"`` a degenerate face gives it a third of its area.

    >>> from halfedge import shapes
    >>> mesh = shapes.grid(1, 1)                       # two right triangles of area 1/2
    >>> round(vertex_area(mesh, 0), 6), vertex_area(mesh, 0, "voronoi")
    (0.333333, 0.25)
    """
    if kind == "barycentric":
        return sum(face_area(mesh, t) for t in mesh.adjacent_faces(v)) / 3
    if kind != "voronoi":
        raise ValueError(f"vertex_area: kind must be 'barycentric' or 'voronoi', got {kind!r}")
    x = vertex_positions(mesh)
    total = 0.0
    for h in mesh.outgoing_halfedges(v):                  # h = v -> j in face t = (v, j, k)
        t = mesh.face(h)
        if t == -1:
            continue
        j, k = mesh.tip(h), mesh.tip(mesh.next(h))
        area = face_area(mesh, t)
        vj, vk, jk = x[j] - x[v], x[k] - x[v], x[k] - x[j]
        dot_v, dot_j, dot_k = vj.dot(vk), -vj.dot(jk), vk.dot(jk)   # the signs of the cosines
        if _is_degenerate(2 * area, vj.dot(vj) + vk.dot(vk) + jk.dot(jk), t, degenerate):
            total += area / 3
        elif dot_v < 0:                                   # obtuse at v
            total += area / 2
        elif dot_j < 0 or dot_k < 0:                      # obtuse elsewhere
            total += area / 4
        else:
            cot_j, cot_k = dot_j / (2 * area), dot_k / (2 * area)
            total += (vj.dot(vj) * cot_k + vk.dot(vk) * cot_j) / 8
    return total


def mass_matrix(mesh, kind: str = "barycentric", degenerate: str = "raise") -> sp.csr_matrix:
    """(V, V) diagonal mass matrix ``M_ii = vertex_area(mesh, i, kind)``.

    >>> from halfedge import shapes
    >>> mass_matrix(shapes.grid(1, 1)).diagonal().round(6).tolist()
    [0.333333, 0.166667, 0.166667, 0.333333]
    """
    areas = [vertex_area(mesh, i, kind, degenerate) for i in range(mesh.n_vertices)]
    n = mesh.n_vertices
    return sp.csr_matrix((np.array(areas, dtype=np.float64), np.arange(n), np.arange(n + 1)), shape=(n, n))


def _vectors(U) -> list:
    """A face field (F rows of 3 numbers) as a list of :class:`Vec3`."""
    return [Vec3(*row) for row in np.asarray(U, dtype=np.float64).reshape(-1, 3).tolist()]


# ======================= the neighbouring practicals: curvature and parameterization
def corner_angle(mesh, h: int) -> float:
    """The angle of ``face(h)`` at ``tail(h)``, between ``h`` and the edge back from the third corner; 0 on the boundary.

    For ``h = i -> j`` in the face ``t = (i, j, k)``: the angle at ``i``
    between ``a = x_j - x_i`` and ``b = x_k - x_i``, ``atan2(|a x b|, a . b)``.

    >>> from halfedge import shapes
    >>> mesh = shapes.grid(1, 1)                       # face 0 = (0, 1, 3): angles 45, 90, 45 degrees
    >>> [round(math.degrees(corner_angle(mesh, h)), 9) for h in mesh.face_halfedges(0)]
    [45.0, 90.0, 45.0]
    """
    if mesh.face(h) == -1:
        return 0.0
    x = vertex_positions(mesh)
    i, j, k = mesh.tail(h), mesh.tip(h), mesh.tip(mesh.next(h))
    a, b = x[j] - x[i], x[k] - x[i]
    return math.atan2(a.cross(b).norm(), a.dot(b))


def _angle_sum(mesh, i: int) -> float:
    """Sum of the corner angles of the faces around vertex ``i``."""
    return sum(corner_angle(mesh, h) for h in mesh.outgoing_halfedges(i))   # 0 for the boundary halfedge


def angle_defect(mesh) -> np.ndarray:
    """Integrated Gaussian curvature: ``2 pi - sum of the angles at i`` inside, 0 at a boundary vertex.

    An isolated vertex has no angle: its defect is ``2 pi``. With
    :func:`boundary_geodesic_curvature`, Gauss-Bonnet holds exactly:
    ``sum(angle_defect) + sum(boundary_geodesic_curvature) = 2 pi chi``.

    >>> from halfedge import shapes
    >>> round(float(angle_defect(shapes.tetrahedron()).sum() / math.pi), 12)    # 2 pi chi, chi = 2
    4.0
    """
    defect = [0.0] * mesh.n_vertices
    for i in range(mesh.n_vertices):
        if not mesh.is_boundary_vertex(i):
            defect[i] = 2 * math.pi - _angle_sum(mesh, i)
    return np.array(defect, dtype=np.float64)


def boundary_geodesic_curvature(mesh) -> np.ndarray:
    """The boundary's turning angle: ``pi - sum of the angles at i`` at a boundary vertex, 0 elsewhere.

    >>> from halfedge import shapes
    >>> round(float(boundary_geodesic_curvature(shapes.grid(2, 2)).sum() / math.pi), 12)   # a disk: 2 pi
    2.0
    """
    turning = [0.0] * mesh.n_vertices
    for i in range(mesh.n_vertices):
        if mesh.is_boundary_vertex(i):
            turning[i] = math.pi - _angle_sum(mesh, i)
    return np.array(turning, dtype=np.float64)


def mean_curvature_normal(mesh, kind: str = "voronoi", degenerate: str = "raise") -> np.ndarray:
    """``H n = sum_j w_ij (x_i - x_j) / (2 A_i)``: the cotan Laplacian of the positions over twice the vertex area.

    ``w_ij = (cot alpha_ij + cot beta_ij) / 2`` and ``A_i = vertex_area(mesh, i, kind)``;
    positive along the outward normal on a sphere (``n / R``). NaN rows at isolated vertices.

    >>> from halfedge import shapes
    >>> mesh = shapes.icosphere(3)
    >>> round(float(mean_curvature_normal(mesh)[0].dot(mesh.positions[0])), 2)   # n / R . n, R = 1
    1.0
    """
    x = vertex_positions(mesh)
    result = []
    for i in range(mesh.n_vertices):
        if mesh.halfedge_of_vertex(i) == -1:
            result.append((math.nan,) * 3)
            continue
        total = Vec3(0.0, 0.0, 0.0)
        for h in mesh.outgoing_halfedges(i):              # h = i -> j, counter-clockwise
            j = mesh.tip(h)
            w = (halfedge_cotan(mesh, h, degenerate) + halfedge_cotan(mesh, mesh.twin(h), degenerate)) / 2
            total = total + w * (x[i] - x[j])
        result.append(tuple(total / (2 * vertex_area(mesh, i, kind, degenerate))))
    return np.array(result, dtype=np.float64).reshape(mesh.n_vertices, 3)


def max_normal(mesh, i: int, degenerate: str = "raise") -> Vec3:
    """Max's (1999) vertex normal: ``sum_t (a x b) / (|a|^2 |b|^2)`` over the faces ``t = (i, j, k)``, normalized.

    ``a = x_j - x_i`` and ``b = x_k - x_i`` are the edges of ``t`` leaving
    ``i``; exact for vertices on a sphere. With ``degenerate="clamp"`` a face
    with a zero-length edge is left out; the zero vector if nothing is left.

    >>> from halfedge import shapes
    >>> max_normal(shapes.grid(2, 2), 4)
    Vec3(0.0, 0.0, 1.0)
    """
    x = vertex_positions(mesh)
    total = Vec3(0.0, 0.0, 0.0)
    for h in mesh.outgoing_halfedges(i):                  # h = i -> j in face t = (i, j, k)
        t = mesh.face(h)
        if t == -1:
            continue
        j, k = mesh.tip(h), mesh.tip(mesh.next(h))
        a, b = x[j] - x[i], x[k] - x[i]
        _is_degenerate(a.cross(b).norm(), a.dot(a) + b.dot(b) + (b - a).dot(b - a), t, degenerate)  # raises
        if a.dot(a) * b.dot(b) == 0:
            continue                                      # a zero-length edge (clamped): left out
        total = total + a.cross(b) / (a.dot(a) * b.dot(b))
    length = total.norm()
    if length == 0 and mesh.halfedge_of_vertex(i) != -1 and degenerate != "clamp":
        raise DegenerateGeometryError(f"vertex {i}: the weighted normal sum vanishes (faces folded onto "
                                      f"each other); pass degenerate='clamp' to get the zero vector")
    return total / length if length > 0 else total


def face_shape_operator(mesh, t: int, normals, degenerate: str = "raise") -> list:
    """The shape operator of face ``t``: the gradient of the interpolated vertex normals.

    Returns the pairs ``(n_a, grad phi_a)`` of the three corners ``a`` of
    ``t``: the derivative of the normal along a vector ``u`` of the face is
    ``S u = sum_a n_a (grad phi_a . u)``, with the practical's
    ``grad phi_a = (n_t x e_bc) / (2 a_t)`` (Q3). ``normals`` is a (V, 3)
    sequence of unit vertex normals.

    >>> from halfedge import shapes
    >>> mesh = shapes.icosphere(1, radius=2.0)
    >>> S = face_shape_operator(mesh, 0, mesh.positions / 2.0)
    >>> u = halfedge_vector(mesh, mesh.halfedge_of_face(0))
    >>> round(second_fundamental_form(S, u, u) / u.dot(u), 12)     # 1 / R along every direction
    0.5
    """
    x = vertex_positions(mesh)
    i, j, k = mesh.face_vertices(t)
    n_t, two_area = face_normal(mesh, t, degenerate), double_area(mesh, t, degenerate)
    pairs = []
    for a, b, c in ((i, j, k), (j, k, i), (k, i, j)):     # each corner a, with e_bc opposite it
        grad_phi = n_t.cross(x[c] - x[b]) / two_area
        pairs.append((Vec3(*(float(c) for c in normals[a])), grad_phi))
    return pairs


def second_fundamental_form(shape_operator: list, u: Vec3, w: Vec3) -> float:
    """``II(u, w) = (w . S u + u . S w) / 2`` for the pairs of :func:`face_shape_operator` (the symmetric part of S).

    >>> S = [(Vec3(1.0, 0.0, 0.0), Vec3(1.0, 0.0, 0.0))]          # S u = e_x (e_x . u)
    >>> second_fundamental_form(S, Vec3(1.0, 0.0, 0.0), Vec3(1.0, 0.0, 0.0))
    1.0
    """
    Su = Vec3(0.0, 0.0, 0.0)
    Sw = Vec3(0.0, 0.0, 0.0)
    for n_a, grad_phi in shape_operator:
        Su = Su + n_a * grad_phi.dot(u)
        Sw = Sw + n_a * grad_phi.dot(w)
    return (w.dot(Su) + u.dot(Sw)) / 2


def tangent_frame(n: Vec3) -> tuple:
    """An orthonormal tangent basis ``(c1, c2)`` at the unit normal ``n``, with ``c1 x c2 = n`` (Duff et al. 2017).

    >>> c1, c2 = tangent_frame(Vec3(0.0, 0.6, 0.8))
    >>> round(c1.dot(c2), 15) + 0.0, round(c1.norm(), 15), c1.cross(c2)
    (0.0, 1.0, Vec3(0.0, 0.6, 0.8))
    """
    sign = 1.0 if n.z >= 0 else -1.0
    a = -1.0 / (sign + n.z)
    b = n.x * n.y * a
    return (Vec3(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x), Vec3(b, sign + n.y * n.y * a, -n.y))


def rotate_onto(v: Vec3, n_from: Vec3, n_to: Vec3) -> Vec3:
    """``v`` (orthogonal to ``n_from``) turned by the smallest rotation taking ``n_from`` to ``n_to`` (Rodrigues).

    >>> rotate_onto(Vec3(1.0, 0.0, 0.0), Vec3(0.0, 0.0, 1.0), Vec3(1.0, 0.0, 0.0))
    Vec3(0.0, 0.0, -1.0)
    """
    c = n_from.dot(n_to)
    k = n_from.cross(n_to)
    if 1.0 + c == 0.0:
        return Vec3(math.nan, math.nan, math.nan)       # opposite normals: no smallest rotation
    return v * c + k.cross(v) + k * (k.dot(v) / (1.0 + c))


def principal_curvatures(mesh, normals, degenerate: str = "raise") -> tuple:
    """Principal curvatures and directions: the area-weighted average of the faces' shape operators (Rusinkiewicz 2004).

    At each vertex ``i`` with unit normal ``n_i`` (``normals``, (V, 3)) and
    tangent frame ``(c1, c2)``: for every face ``t`` around ``i``, turn the
    frame into the plane of ``t`` (:func:`rotate_onto`) and add
    ``a_t II_t`` in that frame (:func:`second_fundamental_form` of
    :func:`face_shape_operator`); divide by the sum of the areas. The
    eigenvalues of the 2x2 result are ``k_max >= k_min``, its eigenvectors
    ``d_max`` and ``d_min = n_i x d_max``.

    Returns ``(k_max (V,), k_min (V,), d_max (V, 3), d_min (V, 3))``; NaN at isolated vertices.

    >>> from halfedge import shapes
    >>> mesh = shapes.icosphere(2, radius=2.0)
    >>> k_max, k_min, d_max, d_min = principal_curvatures(mesh, mesh.positions / 2.0)
    >>> round(float(k_max[0]), 12), round(float(k_min[0]), 12)
    (0.5, 0.5)
    """
    normals = np.asarray(normals, dtype=np.float64).tolist()
    k_max, k_min, d_max, d_min = [], [], [], []
    for i in range(mesh.n_vertices):
        n = Vec3(*normals[i])
        c1, c2 = tangent_frame(n)
        e = f = g = weight = 0.0
        for h in mesh.outgoing_halfedges(i):              # h = i -> j in face t
            t = mesh.face(h)
            if t == -1:
                continue
            S = face_shape_operator(mesh, t, normals, degenerate)
            n_t = face_normal(mesh, t, degenerate)
            u1, u2 = rotate_onto(c1, n, n_t), rotate_onto(c2, n, n_t)
            terms = (second_fundamental_form(S, u1, u1), second_fundamental_form(S, u1, u2),
                     second_fundamental_form(S, u2, u2))
            if not all(math.isfinite(value) for value in terms):
                continue                                  # a face folded against the vertex normal
            a_t = face_area(mesh, t)
            e, f, g, weight = e + a_t * terms[0], f + a_t * terms[1], g + a_t * terms[2], weight + a_t
        if not weight > 0:
            k_max.append(math.nan), k_min.append(math.nan)
            d_max.append((math.nan,) * 3), d_min.append((math.nan,) * 3)
            continue
        e, f, g = e / weight, f / weight, g / weight
        mean, radius = (e + g) / 2, math.hypot((e - g) / 2, f)
        theta = math.atan2(2 * f, e - g) / 2              # the direction of the larger eigenvalue
        direction = math.cos(theta) * c1 + math.sin(theta) * c2
        k_max.append(mean + radius), k_min.append(mean - radius)
        d_max.append(tuple(direction)), d_min.append(tuple(n.cross(direction)))
    shape = (mesh.n_vertices, 3)
    return (np.array(k_max, dtype=np.float64), np.array(k_min, dtype=np.float64),
            np.array(d_max, dtype=np.float64).reshape(shape), np.array(d_min, dtype=np.float64).reshape(shape))


def mean_value_weight(mesh, h: int) -> float:
    """Floater's (2003) mean-value weight of halfedge ``h = i -> j``: ``(tan(alpha / 2) + tan(beta / 2)) / |x_j - x_i|``.

    ``alpha`` and ``beta`` are the angles at ``i`` in the two faces of the
    edge (:func:`corner_angle`; a missing face adds 0). Positive, and not
    symmetric: the weight of ``j -> i`` uses the angles at ``j``.

    >>> from halfedge import shapes
    >>> mesh = shapes.vertex_onering(6)                 # equilateral: two 60 degree angles at 0
    >>> round(mean_value_weight(mesh, mesh.halfedge_of_vertex(0)), 12) == round(2 * math.tan(math.pi / 6), 12)
    True
    """
    alpha = corner_angle(mesh, h)                         # in face(h), at i
    beta = corner_angle(mesh, mesh.next(mesh.twin(h)))    # in the face across the edge, at i
    return (math.tan(alpha / 2) + math.tan(beta / 2)) / halfedge_vector(mesh, h).norm()


# ======================= polygon meshes (de Goes, Butts and Desbrun 2020)
def polygon_vector_area(mesh, f: int) -> Vec3:
    """Vector area of polygon ``f = (x_0, ..., x_{d-1})``: ``1/2 sum_i (x_i - x_0) x (x_{i+1} - x_0)``.

    Points outward (faces are counter-clockwise); its length is the area of
    a planar polygon. For a triangle it is ``N / 2`` of :func:`face_normal`.

    >>> from halfedge import shapes
    >>> polygon_vector_area(shapes.cube(2.0), 1)             # the face z = +1
    Vec3(0.0, 0.0, 4.0)
    """
    x = vertex_positions(mesh)
    corners = list(mesh.face_vertices(f))
    total = Vec3(0.0, 0.0, 0.0)
    for a, b in zip(corners[1:-1], corners[2:]):          # the fan of triangles (x_0, x_a, x_b)
        total = total + (x[a] - x[corners[0]]).cross(x[b] - x[corners[0]])
    return total / 2


def polygon_centroid(mesh, f: int) -> Vec3:
    """The mean of the vertices of face ``f``; with the unit vector area it gives the best-fit plane.

    >>> from halfedge import shapes
    >>> polygon_centroid(shapes.cube(), 1)
    Vec3(0.0, 0.0, 0.5)
    """
    x = vertex_positions(mesh)
    corners = list(mesh.face_vertices(f))
    total = Vec3(0.0, 0.0, 0.0)
    for i in corners:
        total = total + x[i]
    return total / len(corners)


def polygon_area_and_normal(mesh, f: int) -> tuple:
    """``(A_f, n_f)``: the length and the direction of the vector area; raises for a zero-area face.

    The test is that of the triangles (:data:`DEGENERACY_TOLERANCE`):
    degenerate when ``4 A_f <= DEGENERACY_TOLERANCE * sum_i |e_i|^2``.

    >>> from halfedge import shapes
    >>> polygon_area_and_normal(shapes.grid(1, 1, quads=True), 0)
    (1.0, Vec3(0.0, 0.0, 1.0))
    """
    a = polygon_vector_area(mesh, f)
    area = a.norm()
    total = sum(halfedge_vector(mesh, h).dot(halfedge_vector(mesh, h)) for h in mesh.face_halfedges(f))
    if not (4 * area > DEGENERACY_TOLERANCE * total and math.isfinite(total)):
        raise DegenerateGeometryError(
            f"face {f} (vertices {list(mesh.face_vertices(f))}) has zero or near-zero vector area, or "
            f"non-finite geometry: the polygon operators divide by its area")
    return area, a / area


def polygon_hat_gradients(mesh, f: int) -> list:
    """The pairs ``(i, grad phi_i)`` of the corners of face ``f``: ``grad phi_i = n_f x (x_prev - x_next) / (2 A_f)``.

    ``x_prev`` and ``x_next`` are the corners before and after ``i`` in ``f``
    (for a triangle ``(i, j, k)``, ``x_prev - x_next = x_k - x_j = e_jk``: the
    practical's ``grad phi_i``).

    >>> from halfedge import shapes
    >>> [(i, tuple(g)) for i, g in polygon_hat_gradients(shapes.grid(1, 1, quads=True), 0)][0]
    (0, (-0.5, -0.5, 0.0))
    """
    x = vertex_positions(mesh)
    area, n = polygon_area_and_normal(mesh, f)
    corners = list(mesh.face_vertices(f))
    d = len(corners)
    pairs = []
    for c, i in enumerate(corners):
        prev, nxt = corners[c - 1], corners[(c + 1) % d]
        pairs.append((i, n.cross(x[prev] - x[nxt]) / (2 * area)))
    return pairs


def polygon_gradient(mesh, f) -> np.ndarray:
    """Per-face gradient on a polygon mesh: ``grad f_t = sum_{i in t} f_i grad phi_i`` (:func:`polygon_hat_gradients`).

    >>> from halfedge import shapes
    >>> mesh = shapes.grid(2, 2, quads=True)
    >>> polygon_gradient(mesh, 3 * mesh.positions[:, 1])[0].round(12).tolist()
    [0.0, 3.0, 0.0]
    """
    f = np.asarray(f, dtype=np.float64).tolist()
    grad = []
    for t in range(mesh.n_faces):
        g = Vec3(0.0, 0.0, 0.0)
        for i, grad_phi in polygon_hat_gradients(mesh, t):
            g = g + f[i] * grad_phi
        grad.append(tuple(g))
    return np.array(grad, dtype=np.float64).reshape(mesh.n_faces, 3)


def polygon_gradient_matrix(mesh) -> sp.csr_matrix:
    """(3F, V): ``G[3t + c, i] = (grad phi_i)_c`` for every corner ``i`` of every face ``t``.

    >>> from halfedge import shapes
    >>> polygon_gradient_matrix(shapes.cube()).shape
    (18, 8)
    """
    entries = []
    for t in range(mesh.n_faces):
        for i, grad_phi in polygon_hat_gradients(mesh, t):
            entries += [(3 * t + c, i, value) for c, value in enumerate(grad_phi)]
    return csr_from_triplets(entries, (3 * mesh.n_faces, mesh.n_vertices))


def _chords_around(mesh, i: int):
    """``(t, x_prev - x_next)`` for the faces ``t`` around vertex ``i``, counter-clockwise.

    For the outgoing halfedge ``h = i -> next`` of face ``t``, the corner
    before ``i`` in ``t`` is the tail of ``prev(h)``.
    """
    x = vertex_positions(mesh)
    for h in mesh.outgoing_halfedges(i):
        t = mesh.face(h)
        if t == -1:
            continue                                      # the outgoing boundary halfedge has no face
        yield t, x[mesh.tail(mesh.prev(h))] - x[mesh.tip(h)]


def polygon_divergence(mesh, U) -> np.ndarray:
    """``div(U)_i = - sum over faces t around i of u_t . (n_t x (x_prev - x_next))`` (Q4 on polygons).

    >>> from halfedge import shapes
    >>> mesh = shapes.grid(2, 2, quads=True)
    >>> f = -np.sum((mesh.positions - 0.5) ** 2, axis=1)     # maximum at the centre: a sink
    >>> bool(polygon_divergence(mesh, polygon_gradient(mesh, f))[4] < 0)
    True
    """
    u = _vectors(U)
    div = [0.0] * mesh.n_vertices
    for i in range(mesh.n_vertices):
        for t, chord in _chords_around(mesh, i):
            n = polygon_area_and_normal(mesh, t)[1]
            div[i] -= u[t].dot(n.cross(chord))
    return np.array(div, dtype=np.float64)


def polygon_divergence_matrix(mesh) -> sp.csr_matrix:
    """(V, 3F): ``D[i, 3t + c] = -(n_t x (x_prev - x_next))_c`` for each face ``t`` around ``i``.

    >>> from halfedge import shapes
    >>> polygon_divergence_matrix(shapes.cube()).shape
    (8, 18)
    """
    entries = []
    for i in range(mesh.n_vertices):
        for t, chord in _chords_around(mesh, i):
            n = polygon_area_and_normal(mesh, t)[1]
            entries += [(i, 3 * t + c, -value) for c, value in enumerate(n.cross(chord))]
    return csr_from_triplets(entries, (mesh.n_vertices, 3 * mesh.n_faces))


def polygon_curl(mesh, U) -> np.ndarray:
    """``curl(U)_i = sum over faces t around i of u_t . P_t (x_prev - x_next)`` (Q5 on polygons).

    ``P_t c = c - (c . n_t) n_t`` keeps the part of the chord in the face's
    best-fit plane (the whole chord on a planar face).

    >>> from halfedge import shapes
    >>> mesh = shapes.grid(2, 2, quads=True)
    >>> f = np.sin(mesh.positions[:, 0]) * mesh.positions[:, 1]
    >>> abs(float(polygon_curl(mesh, polygon_gradient(mesh, f))[4])) < 1e-14     # curl grad = 0 inside
    True
    """
    u = _vectors(U)
    result = [0.0] * mesh.n_vertices
    for i in range(mesh.n_vertices):
        for t, chord in _chords_around(mesh, i):
            n = polygon_area_and_normal(mesh, t)[1]
            result[i] += u[t].dot(chord - n * chord.dot(n))
    return np.array(result, dtype=np.float64)


def polygon_curl_matrix(mesh) -> sp.csr_matrix:
    """(V, 3F): ``C[i, 3t + c] = (P_t (x_prev - x_next))_c`` for each face ``t`` around ``i``.

    >>> from halfedge import shapes
    >>> polygon_curl_matrix(shapes.cube()).shape
    (8, 18)
    """
    entries = []
    for i in range(mesh.n_vertices):
        for t, chord in _chords_around(mesh, i):
            n = polygon_area_and_normal(mesh, t)[1]
            entries += [(i, 3 * t + c, value) for c, value in enumerate(chord - n * chord.dot(n))]
    return csr_from_triplets(entries, (mesh.n_vertices, 3 * mesh.n_faces))


def polygon_rotate(mesh, U) -> np.ndarray:
    """``Rot u_t = n_t x u_t`` with the unit vector area ``n_t`` of each polygon.

    >>> from halfedge import shapes
    >>> polygon_rotate(shapes.grid(1, 1, quads=True), [[1.0, 0.0, 0.0]]).tolist()
    [[0.0, 1.0, 0.0]]
    """
    u = _vectors(U)
    rotated = [tuple(polygon_area_and_normal(mesh, t)[1].cross(u[t])) for t in range(mesh.n_faces)]
    return np.array(rotated, dtype=np.float64).reshape(mesh.n_faces, 3)


def polygon_laplacian_element(mesh, f: int, stabilization: float = 1.0) -> tuple:
    """The (d, d) element matrix of face ``f``: ``A_f grad phi_a . grad phi_b + lambda sum_k r_k[a] r_k[b]``.

    ``r_k`` is the residual of edge ``k`` (the halfedge from corner ``k`` to
    ``k + 1``) for the hat functions: the exact difference
    ``phi_b(x_{k+1}) - phi_b(x_k)`` minus the difference the face's constant
    gradient predicts, ``e_k . grad phi_b``. For ``u = sum_b u_b phi_b``,
    ``u^T K u = A_f |grad u|^2 + lambda sum_k ((u_{k+1} - u_k) - e_k . grad u)^2``.
    Returns ``(corners, K)`` with ``K`` a list of rows.

    >>> from halfedge import shapes
    >>> corners, K = polygon_laplacian_element(shapes.grid(1, 1, quads=True), 0)
    >>> corners, [round(value, 12) for value in K[0]]
    ([0, 1, 3, 2], [1.5, -1.0, 0.5, -1.0])
    """
    area = polygon_area_and_normal(mesh, f)[0]
    pairs = polygon_hat_gradients(mesh, f)
    corners = [i for i, _ in pairs]
    d = len(corners)
    residuals = []                                        # residuals[k][b] = r_k of phi_b
    for k, h in enumerate(mesh.face_halfedges(f)):        # h: corner k -> corner k + 1
        e = halfedge_vector(mesh, h)
        residuals.append([(1.0 if b == (k + 1) % d else 0.0) - (1.0 if b == k else 0.0) - e.dot(grad_phi)
                          for b, (_, grad_phi) in enumerate(pairs)])
    K = [[area * pairs[a][1].dot(pairs[b][1])
          + stabilization * sum(r[a] * r[b] for r in residuals) for b in range(d)] for a in range(d)]
    return corners, K


def polygon_laplacian(mesh, stabilization: float = 1.0) -> sp.csr_matrix:
    """(V, V) polygon Laplacian: the element matrices of :func:`polygon_laplacian_element` added face by face.

    >>> from halfedge import shapes
    >>> L = polygon_laplacian(shapes.cube())
    >>> bool(abs(L.sum(axis=1)).max() < 1e-12)
    True
    """
    entries = []
    for f in range(mesh.n_faces):
        corners, K = polygon_laplacian_element(mesh, f, stabilization)
        entries += [(a, b, K[p][q]) for p, a in enumerate(corners) for q, b in enumerate(corners)]
    L = csr_from_triplets(entries, (mesh.n_vertices, mesh.n_vertices))
    return ((L + L.T) * 0.5).tocsr()


def polygon_vertex_area(mesh, v: int) -> float:
    """Lumped area of vertex ``v``: ``sum over faces t around v of A_t / d_t`` (a third of each triangle).

    >>> from halfedge import shapes
    >>> polygon_vertex_area(shapes.grid(1, 1, quads=True), 0)
    0.25
    """
    return sum(polygon_vector_area(mesh, t).norm() / len(list(mesh.face_vertices(t))) for t in mesh.adjacent_faces(v))


def polygon_mass_matrix(mesh) -> sp.csr_matrix:
    """(V, V) diagonal lumped mass ``M_ii = polygon_vertex_area(mesh, i)``.

    >>> from halfedge import shapes
    >>> polygon_mass_matrix(shapes.cube(2.0)).diagonal().tolist()[:2]
    [3.0, 3.0]
    """
    areas = [polygon_vertex_area(mesh, i) for i in range(mesh.n_vertices)]
    n = mesh.n_vertices
    return sp.csr_matrix((np.array(areas, dtype=np.float64), np.arange(n), np.arange(n + 1)), shape=(n, n))


def polygon_virtual_vertex(mesh, f: int) -> tuple:
    """Bunge et al.'s (2020) virtual vertex of face ``f``: ``(weights, p)`` with ``p = sum_i w_i x_i``.

    ``p`` minimizes ``sum_i |(x_i - p) x (x_{i+1} - p)|^2``, the squared areas
    of the fan of triangles around it: with ``e_i = x_{i+1} - x_i`` and
    ``c_i = x_i x x_{i+1}`` (coordinates centred at the vertex mean) that area
    vector is ``c_i + e_i x p``, and the normal equations are
    ``sum_i (|e_i|^2 I - e_i e_i^T) p = sum_i e_i x c_i``. The weights are the
    minimum-norm affine ones (``sum w_i = 1``) reproducing ``p``.

    >>> from halfedge import shapes
    >>> w, p = polygon_virtual_vertex(shapes.grid(1, 1, quads=True), 0)
    >>> [round(x, 12) for x in w], p
    ([0.25, 0.25, 0.25, 0.25], Vec3(0.5, 0.5, 0.0))
    """
    x = vertex_positions(mesh)
    corners = list(mesh.face_vertices(f))
    d = len(corners)
    centre = polygon_centroid(mesh, f)
    y = [x[i] - centre for i in corners]
    A = np.zeros((3, 3))
    rhs = Vec3(0.0, 0.0, 0.0)
    for k in range(d):
        e, c = y[(k + 1) % d] - y[k], y[k].cross(y[(k + 1) % d])
        A += e.dot(e) * np.eye(3) - np.outer(tuple(e), tuple(e))
        rhs = rhs + e.cross(c)
    p = np.linalg.solve(A, np.array(tuple(rhs)))
    B = np.array([[*tuple(v), 1.0] for v in y]).T          # (4, d): sum_i w_i (y_i, 1) = (p, 1)
    w = np.linalg.pinv(B, rcond=1e-10) @ np.append(p, 1.0)       # a planar polygon: B has rank 3
    return w.tolist(), Vec3(*p.tolist()) + centre


def polygon_virtual_refinement_element(mesh, f: int) -> tuple:
    """``(corners, K)``: the (d, d) element matrix of face ``f`` in the virtual-refinement Laplacian.

    The fan triangles ``(x_i, x_{i+1}, p)`` around the virtual vertex ``p``
    (:func:`polygon_virtual_vertex`) get the practical's cotan weights on the
    d + 1 nodes (``p`` last); the value at ``p`` is ``sum_i w_i u_i``, so node
    ``p``'s rows and columns are spread onto the corners with the weights:
    ``K = Q^T K_fan Q``, ``Q = [I; w^T]``.

    >>> from halfedge import shapes
    >>> corners, K = polygon_virtual_refinement_element(shapes.grid(1, 1, quads=True), 0)
    >>> corners, [round(value, 12) for value in K[0]]
    ([0, 1, 3, 2], [0.75, -0.25, -0.25, -0.25])
    """
    x = vertex_positions(mesh)
    weights, p = polygon_virtual_vertex(mesh, f)
    corners = list(mesh.face_vertices(f))
    d = len(corners)
    fan = [[0.0] * (d + 1) for _ in range(d + 1)]            # node d is the virtual vertex
    for k in range(d):
        nodes = (k, (k + 1) % d, d)
        points = (x[corners[k]], x[corners[(k + 1) % d]], p)
        for c in range(3):                                   # the corner c, opposite the edge (c + 1, c + 2)
            o, u, v = points[c], points[(c + 1) % 3], points[(c + 2) % 3]
            two_area = (u - o).cross(v - o).norm()
            total = (u - o).dot(u - o) + (v - o).dot(v - o) + (v - u).dot(v - u)
            if not 2 * two_area > DEGENERACY_TOLERANCE * total:
                raise DegenerateGeometryError(
                    f"face {f} (vertices {corners}): the fan triangle {k} around its virtual vertex has zero area")
            half_cot = (u - o).dot(v - o) / two_area / 2
            a, b = nodes[(c + 1) % 3], nodes[(c + 2) % 3]
            fan[a][b] -= half_cot
            fan[b][a] -= half_cot
            fan[a][a] += half_cot
            fan[b][b] += half_cot
    Q = [[1.0 if r == s else 0.0 for s in range(d)] for r in range(d)] + [weights]
    K = [[sum(Q[r][a] * fan[r][s] * Q[s][b] for r in range(d + 1) for s in range(d + 1)) for b in range(d)]
         for a in range(d)]
    return corners, K


def polygon_virtual_refinement_laplacian(mesh) -> sp.csr_matrix:
    """(V, V) virtual-refinement Laplacian (Bunge et al. 2020): the elements of :func:`polygon_virtual_refinement_element`.

    >>> from halfedge import shapes
    >>> L = polygon_virtual_refinement_laplacian(shapes.cube())
    >>> bool(abs(L.sum(axis=1)).max() < 1e-12)
    True
    """
    entries = []
    for f in range(mesh.n_faces):
        polygon_area_and_normal(mesh, f)                     # raises for a zero-area polygon
        corners, K = polygon_virtual_refinement_element(mesh, f)
        entries += [(a, b, K[p][q]) for p, a in enumerate(corners) for q, b in enumerate(corners)]
    L = csr_from_triplets(entries, (mesh.n_vertices, mesh.n_vertices))
    return ((L + L.T) * 0.5).tocsr()
