"""A model answer to the exercises: the practical's formulas as loops over the circulators.

This is the teacher's key. ``halfedge exercise new DIR`` writes the same
functions with the same docstrings to ``DIR/practical.py``, each body
replaced by ``raise NotImplementedError``; ``halfedge exercise new DIR
--solution`` writes this file instead. It passes every question of
``halfedge exercise check`` (tests/test_exercise.py), and its docstring
examples are the values of pyhalfedge's reference operators.

Written for reading, not speed: one Python loop over faces or vertices per
operator, with numpy 3-vectors, as a student would write it.
"""

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

__all__ = [
    "face_area",
    "face_normal",
    "gradient",
    "divergence",
    "curl",
    "cotan_laplacian",
    "mass_matrix",
    "solve_laplace",
    "heat",
    "geodesic_distance",
]


def cross(a, b):
    """``a x b`` for two 3-vectors (``np.cross`` costs some 0.1 ms a call: too slow in a loop)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


# ------------------------------------------------------------------ Q2
def face_area(mesh, f):
    """Q2. Area ``a_t`` of the triangle ``f``.

    For the face ``t = (i, j, k)`` (``mesh.face_vertices(f)``, counter-clockwise
    around the outward normal) with positions ``x = mesh.positions``::

        a_t = |(x_j - x_i) x (x_k - x_i)| / 2

    Parameters
    ----------
    mesh : halfedge.SurfaceMesh
        Triangle mesh.
    f : int
        Face id, ``0 <= f < mesh.n_faces``.

    Returns
    -------
    float
        The area, > 0 for a non-degenerate triangle.

    Examples
    --------
    >>> import halfedge as he
    >>> round(float(face_area(he.shapes.grid(1, 1), 0)), 6)     # half of the unit square
    0.5
    """
    x = mesh.positions
    i, j, k = mesh.face_vertices(f)
    return float(np.linalg.norm(cross(x[j] - x[i], x[k] - x[i]))) / 2


def face_normal(mesh, f):
    """Q2. Unit outward normal ``n_t`` of the triangle ``f``.

    With ``t = (i, j, k)`` as :func:`face_area` takes it::

        N = (x_j - x_i) x (x_k - x_i),    n_t = N / |N|

    The vertices must be taken in the order ``mesh.face_vertices(f)`` gives
    them (counter-clockwise seen from outside): the other order gives the
    inward normal ``-n_t``. ``|N| = 2 a_t``.

    Parameters
    ----------
    mesh : halfedge.SurfaceMesh
        Triangle mesh.
    f : int
        Face id.

    Returns
    -------
    ndarray, shape (3,)
        Unit vector, pointing out of the surface.

    Examples
    --------
    >>> import halfedge as he
    >>> face_normal(he.shapes.grid(1, 1), 0).round(6).tolist()  # flat grids face +z
    [0.0, 0.0, 1.0]
    """
    x = mesh.positions
    i, j, k = mesh.face_vertices(f)
    N = cross(x[j] - x[i], x[k] - x[i])
    return N / np.linalg.norm(N)


# ------------------------------------------------------------------ Q3
def gradient(mesh, u):
    """Q3. Per-face gradient of the piecewise linear vertex function ``u``.

    In the face ``t = (i, j, k)``::

        grad u_t = u_i grad phi_i + u_j grad phi_j + u_k grad phi_k,
        grad phi_i = (n_t x e_jk) / (2 a_t),    e_jk = x_k - x_j

    ``e_jk`` is the edge opposite the corner ``i``, oriented
    counter-clockwise. Circulate with ``mesh.face_halfedges(f)``: a halfedge
    ``h`` goes from ``mesh.tail(h)`` (j) to ``mesh.tip(h)`` (k), and the
    corner opposite it is ``i = mesh.tip(mesh.next(h))``. Use
    :func:`face_area` and :func:`face_normal`.

    Parameters
    ----------
    mesh : halfedge.SurfaceMesh
        Triangle mesh.
    u : ndarray, shape (V,)
        One value per vertex.

    Returns
    -------
    ndarray, shape (F, 3)
        Row ``f`` is the (constant) gradient of ``u`` on face ``f``, a vector
        in the plane of the face. For a linear function ``u = a . x`` on a flat
        mesh, every row is ``a`` (projected on the plane).

    Examples
    --------
    >>> import halfedge as he
    >>> mesh = he.shapes.grid(2, 2)                             # flat, in z = 0
    >>> g = gradient(mesh, 3 * mesh.positions[:, 0])            # u = 3 x
    >>> g.round(6)[0].tolist()
    [3.0, 0.0, 0.0]
    """
    x = mesh.positions
    grad = np.zeros((mesh.n_faces, 3))
    for f in range(mesh.n_faces):
        a, n = face_area(mesh, f), face_normal(mesh, f)
        for h in mesh.face_halfedges(f):          # h = j -> k, the edge opposite the corner i
            i = mesh.tip(mesh.next(h))
            e_jk = x[mesh.tip(h)] - x[mesh.tail(h)]
            grad[f] += u[i] * cross(n, e_jk) / (2 * a)
    return grad


# ------------------------------------------------------------------ Q4
def divergence(mesh, X):
    """Q4. Divergence of the per-face vector field ``X`` at every vertex.

    The practical's (unnormalised) divergence at vertex ``i``::

        div(X)_i = - sum_{t = (i, j, k) around i}  x_t . (n_t x e_jk)

    It is an integrated quantity: it is not divided by any vertex area (it
    equals ``-2 G^T A X``, twice the weak divergence), and
    ``-div(grad u) = 2 L u``. It is positive at sources and negative at
    sinks. Circulate with ``mesh.outgoing_halfedges(i)``: for ``h = i -> j``
    with ``t = mesh.face(h)`` (skip ``t == -1``, the boundary), ``next(h)``
    goes from ``j`` to ``k`` and is the edge ``e_jk``. Use :func:`face_normal`.

    Parameters
    ----------
    mesh : halfedge.SurfaceMesh
        Triangle mesh.
    X : ndarray, shape (F, 3)
        One vector per face.

    Returns
    -------
    ndarray, shape (V,)

    Examples
    --------
    >>> import halfedge as he
    >>> mesh = he.shapes.vertex_onering(6)                      # vertex 0 in the middle
    >>> X = mesh.positions[mesh.fv_indices()].mean(axis=1)      # pointing away from vertex 0
    >>> bool(divergence(mesh, X)[0] > 0)                        # a source
    True
    """
    x = mesh.positions
    div = np.zeros(mesh.n_vertices)
    for i in range(mesh.n_vertices):
        for h in mesh.outgoing_halfedges(i):      # h = i -> j, counter-clockwise around i
            t = mesh.face(h)
            if t == -1:
                continue                          # the outgoing boundary halfedge has no face
            n = mesh.next(h)                      # j -> k
            e_jk = x[mesh.tip(n)] - x[mesh.tail(n)]
            div[i] -= X[t] @ cross(face_normal(mesh, t), e_jk)
    return div


# ------------------------------------------------------------------ Q5
def curl(mesh, X):
    """Q5. Curl of the per-face vector field ``X`` at every vertex.

    The practical's (scalar, unnormalised) curl at vertex ``i``::

        curl(X)_i = sum_{t = (i, j, k) around i}  x_t . e_jk

    with ``e_jk = x_k - x_j`` oriented counter-clockwise (``next(h)`` of
    ``h = i -> j``, as in :func:`divergence`). ``curl(grad u)_i = 0`` at
    interior vertices, and ``div(X) = curl(Rot X)`` with
    ``Rot x_t = n_t x x_t``.

    Parameters
    ----------
    mesh : halfedge.SurfaceMesh
        Triangle mesh.
    X : ndarray, shape (F, 3)
        One vector per face.

    Returns
    -------
    ndarray, shape (V,)

    Examples
    --------
    >>> import halfedge as he
    >>> mesh = he.shapes.vertex_onering(6)
    >>> u = mesh.positions[:, 0] ** 2
    >>> round(float(curl(mesh, gradient(mesh, u))[0]), 9) + 0.0  # curl grad = 0 inside
    0.0
    """
    x = mesh.positions
    c = np.zeros(mesh.n_vertices)
    for i in range(mesh.n_vertices):
        for h in mesh.outgoing_halfedges(i):
            t = mesh.face(h)
            if t == -1:
                continue
            n = mesh.next(h)
            c[i] += X[t] @ (x[mesh.tip(n)] - x[mesh.tail(n)])
    return c


# ------------------------------------------------------------------ Q6
def _cotan(mesh, h):
    """Cotangent of the angle opposite halfedge ``h`` in its face; 0 on the boundary."""
    if mesh.face(h) == -1:
        return 0.0
    x = mesh.positions
    o = x[mesh.tip(mesh.next(h))]                 # the corner opposite h
    a, b = x[mesh.tail(h)] - o, x[mesh.tip(h)] - o
    return float(a @ b / np.linalg.norm(cross(a, b)))


def cotan_laplacian(mesh):
    """Q6. The weak cotan Laplacian ``L``, a (V, V) sparse matrix.

    ::

        L_ij = -w_ij                 if ij is an edge
        L_ii = sum_{k in N(i)} w_ik
        w_ij = (cot alpha_ij + cot beta_ij) / 2

    ``alpha_ij`` and ``beta_ij`` are the angles opposite the edge ``ij`` in
    its two faces. A boundary edge has one face, so a single cotangent:
    ``w_ij = cot alpha_ij / 2``. With ``h = i -> j`` and
    ``o = mesh.tip(mesh.next(h))`` the corner opposite ``h``,
    ``cot = a . b / |a x b|`` for ``a = x_i - x_o``, ``b = x_j - x_o``; the
    other angle is opposite ``mesh.twin(h)``.

    ``L`` is symmetric positive semi-definite (the negative of libigl's
    ``cotmatrix``), its rows and columns sum to 0, and ``L u = 0`` at the
    interior vertices of a flat mesh for a linear ``u``.

    Parameters
    ----------
    mesh : halfedge.SurfaceMesh
        Triangle mesh.

    Returns
    -------
    scipy.sparse matrix, shape (V, V)

    Examples
    --------
    >>> import halfedge as he
    >>> L = cotan_laplacian(he.shapes.vertex_onering(6))        # equilateral: cot 60 = 0.577
    >>> round(float(L[0, 0]), 6), round(float(L[0, 1]), 6), round(float(L[1, 2]), 6)
    (3.464102, -0.57735, -0.288675)
    """
    rows, cols, vals = [], [], []
    for i in range(mesh.n_vertices):
        diagonal = 0.0
        for h in mesh.outgoing_halfedges(i):      # h = i -> j
            j = mesh.tip(h)
            w = (_cotan(mesh, h) + _cotan(mesh, mesh.twin(h))) / 2
            rows.append(i)
            cols.append(j)
            vals.append(-w)                       # L_ij = -w_ij
            diagonal += w                         # L_ii = sum_j w_ij
        rows.append(i)
        cols.append(i)
        vals.append(diagonal)
    n = mesh.n_vertices
    return sp.csr_matrix((vals, (rows, cols)), shape=(n, n))


def mass_matrix(mesh):
    """Q6. The barycentric mass matrix ``M``, (V, V) diagonal.

    ::

        M_ii = sum_{faces t around i} a_t / 3

    a third of the area of each face around vertex ``i``
    (``mesh.adjacent_faces(i)``, :func:`face_area`). Its entries sum to the
    surface area. (The mixed Voronoi areas of Meyer et al. are another
    choice; the practical uses this one.)

    Parameters
    ----------
    mesh : halfedge.SurfaceMesh
        Triangle mesh.

    Returns
    -------
    scipy.sparse matrix, shape (V, V)
        Diagonal, positive for every vertex in a face.

    Examples
    --------
    >>> import halfedge as he
    >>> M = mass_matrix(he.shapes.grid(1, 1))                   # two triangles of area 1/2
    >>> M.diagonal().round(6).tolist()
    [0.333333, 0.166667, 0.166667, 0.333333]
    """
    areas = np.zeros(mesh.n_vertices)
    for i in range(mesh.n_vertices):
        areas[i] = sum(face_area(mesh, t) for t in mesh.adjacent_faces(i)) / 3
    return sp.diags(areas).tocsr()


# ------------------------------------------------------------------ Q7
def solve_laplace(mesh, fixed, values):
    """Q7. Harmonic function with Dirichlet values: ``L u = 0`` with ``u[fixed] = values``.

    The fixed vertices are removed from the linear system (the practical's
    warning): with ``c`` the fixed and ``f`` the free vertices, solve::

        L_ff u_f = - L_fc values

    and put ``u_c = values``. ``L_ff`` is positive definite when every
    connected component has a fixed vertex. ``solve_laplace(mesh,
    boundary, g0)`` is the practical's problem on ``bunnyhead.obj``, with
    ``boundary = np.flatnonzero(mesh.boundary_vertex_mask())``. Use
    :func:`cotan_laplacian`.

    Parameters
    ----------
    mesh : halfedge.SurfaceMesh
        Triangle mesh.
    fixed : ndarray of int, shape (n,)
        Distinct vertex ids, at least one per connected component.
    values : ndarray, shape (n,)
        ``values[m]`` is the value at vertex ``fixed[m]``.

    Returns
    -------
    ndarray, shape (V,)
        ``u[fixed] == values`` and ``(L u)_i = 0`` at every free vertex.

    Examples
    --------
    >>> import numpy as np, halfedge as he
    >>> mesh = he.shapes.disk(3)
    >>> boundary = np.flatnonzero(mesh.boundary_vertex_mask())
    >>> x = mesh.positions[:, 0]
    >>> u = solve_laplace(mesh, boundary, x[boundary])          # linear boundary data...
    >>> bool(np.abs(u - x).max() < 1e-12)                       # ...gives the linear function
    True
    """
    fixed = np.asarray(fixed)
    L = sp.csr_matrix(cotan_laplacian(mesh))
    free = np.setdiff1d(np.arange(mesh.n_vertices), fixed)
    u = np.zeros(mesh.n_vertices)
    u[fixed] = values
    if free.size:
        A = L[free][:, free]
        b = -L[free][:, fixed] @ u[fixed]
        u[free] = spla.spsolve(A.tocsc(), b)
    return u


# ------------------------------------------------------------------ Q8
def heat(mesh, source, t):
    """Q8. One backward Euler step of the heat equation from a unit source.

    Solve::

        (M + t L) u = M u0

    with ``u0`` 0 everywhere but 1.0 at the vertex ``source``, ``L`` the
    cotan Laplacian and ``M`` the barycentric mass matrix. This is
    ``du/dt = Delta u`` with ``-Delta ~ M^-1 L``, one implicit step of length
    ``t``: ``(I - t Delta) u = u0``, multiplied by ``M``. ``t`` is the time
    step itself (here no ``h^2``: :func:`geodesic_distance` chooses it).
    Use :func:`cotan_laplacian` and :func:`mass_matrix`.

    Parameters
    ----------
    mesh : halfedge.SurfaceMesh
        Triangle mesh.
    source : int
        Vertex id of the source.
    t : float
        Time step, > 0.

    Returns
    -------
    ndarray, shape (V,)
        ``u > 0`` near the source, decaying away from it; the total heat
        ``sum_i M_ii u_i`` is ``M_ss``, as for ``u0``.

    Examples
    --------
    >>> import halfedge as he
    >>> u = heat(he.shapes.icosphere(2), 0, 0.01)
    >>> int(u.argmax()), bool(u.min() > 0)
    (0, True)
    """
    L, M = cotan_laplacian(mesh), mass_matrix(mesh)
    u0 = np.zeros(mesh.n_vertices)
    u0[source] = 1.0
    return spla.spsolve((M + t * L).tocsc(), M @ u0)


# ------------------------------------------------------------------ Q9-Q10
def geodesic_distance(mesh, source, t_coef=1.0):
    """Q9-Q10. Geodesic distance from ``source`` by the heat method (Crane et al. 2013).

    1. ``t = t_coef * h^2``, ``h`` the mean edge length of the mesh;
    2. heat: ``u = heat(mesh, source, t)``;
    3. ``X = -grad u / |grad u|`` on every face (:func:`gradient`), the unit
       vector pointing away from the source;
    4. Poisson: the ``phi`` whose gradient is closest to ``X`` satisfies
       ``div(grad phi) = div(X)``. With the practical's unnormalised
       :func:`divergence`, ``-div(grad phi) = 2 L phi``, so solve::

           L phi = -div(X) / 2

       ``L`` is singular (constants are in its kernel): fix one vertex, e.g.
       ``phi[source] = 0``, and solve for the others (as in
       :func:`solve_laplace`);
    5. shift ``phi`` so that the source is at distance 0.

    Parameters
    ----------
    mesh : halfedge.SurfaceMesh
        Connected triangle mesh.
    source : int
        Vertex id of the source.
    t_coef : float, optional
        Time step in units of the squared mean edge length (default 1,
        the paper's choice).

    Returns
    -------
    ndarray, shape (V,)
        Approximate geodesic distance, 0 at the source. (The checker also
        accepts the paper's shift, ``min(phi) = 0``.)

    Examples
    --------
    >>> import numpy as np, halfedge as he
    >>> d = geodesic_distance(he.shapes.icosphere(3), 0)        # unit sphere
    >>> float(d[0]), bool(abs(d.max() - np.pi) < 0.1)           # the antipode is ~pi away
    (0.0, True)
    """
    x = mesh.positions
    lengths = [np.linalg.norm(x[b] - x[a]) for a, b in (mesh.edge_vertices(e) for e in range(mesh.n_edges))]
    t = t_coef * np.mean(lengths) ** 2

    u = heat(mesh, source, t)

    g = gradient(mesh, u)
    norm = np.linalg.norm(g, axis=1, keepdims=True)
    X = np.divide(-g, norm, out=np.zeros_like(g), where=norm > 0)

    b = -divergence(mesh, X) / 2
    phi = _solve_poisson_fixing_one_vertex(mesh, b, source)
    return phi - phi[source]


def _solve_poisson_fixing_one_vertex(mesh, b, vertex):
    """``L phi = b`` with ``phi[vertex] = 0`` (``b`` must sum to 0 on a connected mesh)."""
    L = sp.csr_matrix(cotan_laplacian(mesh))
    free = np.setdiff1d(np.arange(mesh.n_vertices), [vertex])
    phi = np.zeros(mesh.n_vertices)
    phi[free] = spla.spsolve(L[free][:, free].tocsc(), b[free])
    return phi
