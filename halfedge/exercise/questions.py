"""The exercises: what each question's functions take and return, their references, and known mistakes.

Every question has

* its student functions (names and signatures of the issue, fixed: the
  checker calls them by name) and the kind of each output
  (:mod:`halfedge.exercise.compare`);
* how its inputs are drawn by hypothesis (small integers, so that a
  counterexample can be checked by hand) and made deterministically for the
  probe and real meshes;
* the **reference**: pyhalfedge's own operator or solver
  (:mod:`halfedge.operators`, :mod:`halfedge.solvers`);
* a **pipeline**: the same computation written from building blocks
  (:class:`Blocks`: face areas, normals, gradient, divergence, L, M, heat),
  so that a student's earlier function can replace a block (a failure of
  Q10 that disappears when the pipeline uses the student's gradient is
  inherited from Q3), and with switches that reproduce the common mistakes;
* the **known mistakes**: each a variant of the pipeline (or a test of the
  output) with a one-line hint, plus hints for the simple relations of
  :func:`halfedge.exercise.compare.relations` (sign, factor, offset,
  boundary only).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg  # noqa: F401  (sp.linalg.spsolve)

import halfedge.operators as ops
from halfedge import solvers

__all__ = ["QUESTIONS", "Question", "Blocks", "Mistake", "BLOCK_QUESTION", "question_ids", "find_question"]

#: Which question each building block (student function) belongs to.
BLOCK_QUESTION = {
    "face_area": "Q2", "face_normal": "Q2", "gradient": "Q3", "divergence": "Q4", "curl": "Q5",
    "cotan_laplacian": "Q6", "mass_matrix": "Q6", "solve_laplace": "Q7", "heat": "Q8",
    "geodesic_distance": "Q10",
}


class Blocks:
    """The building blocks of the pipelines: the reference ones, or a student's in their place.

    ``overrides`` maps a block name to a callable with the block's signature
    below, returning a checked output (the checker wraps the student's
    function so that it does).
    """

    NAMES = ("face_area", "face_normal", "gradient", "divergence", "cotan_laplacian", "mass_matrix", "heat")

    def __init__(self, overrides=None):
        self.overrides = dict(overrides or {})

    def face_area(self, mesh):          # (F,)
        if "face_area" in self.overrides:
            return self.overrides["face_area"](mesh)
        return np.asarray(ops.face_areas(mesh))

    def face_normal(self, mesh):        # (F, 3)
        if "face_normal" in self.overrides:
            return self.overrides["face_normal"](mesh)
        return np.asarray(ops.face_normals(mesh))

    def gradient(self, mesh, u):        # (F, 3)
        if "gradient" in self.overrides:
            return self.overrides["gradient"](mesh, u)
        return gradient_pipeline(mesh, u, self)

    def divergence(self, mesh, X):      # (V,)
        if "divergence" in self.overrides:
            return self.overrides["divergence"](mesh, X)
        return divergence_pipeline(mesh, X, self)

    def cotan_laplacian(self, mesh):    # (V, V) csr
        if "cotan_laplacian" in self.overrides:
            return self.overrides["cotan_laplacian"](mesh)
        return ops.cotan_laplacian(mesh)

    def mass_matrix(self, mesh):        # (V, V) csr
        if "mass_matrix" in self.overrides:
            return self.overrides["mass_matrix"](mesh)
        return mass_pipeline(mesh, self)

    def heat(self, mesh, source, t):    # (V,)
        if "heat" in self.overrides:
            return self.overrides["heat"](mesh, source, t)
        return heat_pipeline(mesh, source, t, self)


REFERENCE_BLOCKS = Blocks()


# ------------------------------------------------------------ pipelines
def _corners(mesh):
    """(F, 3) vertex ids and the (F, 3, 3) edge vectors e_jk opposite each corner i."""
    fv = mesh.fv_indices()
    x = mesh.positions
    e_opposite = x[np.roll(fv, -2, axis=1)] - x[np.roll(fv, -1, axis=1)]    # corner c: x[c+2] - x[c+1]
    return fv, e_opposite


def gradient_pipeline(mesh, u, blocks, area_factor=2.0):
    """``grad u_t = sum_i u_i (n_t x e_jk) / (2 a_t)`` with the blocks' areas and normals."""
    fv, e = _corners(mesh)
    a, n = blocks.face_area(mesh), blocks.face_normal(mesh)
    terms = np.cross(n[:, None, :], e) * np.asarray(u, float)[fv][:, :, None]
    return terms.sum(axis=1) / (area_factor * a)[:, None]


def divergence_pipeline(mesh, X, blocks, per_area=False):
    """``div(X)_i = -sum_t x_t . (n_t x e_jk)`` with the blocks' normals (``per_area``: each term / 2 a_t)."""
    fv, e = _corners(mesh)
    n = blocks.face_normal(mesh)
    terms = -np.einsum("fk,fck->fc", np.asarray(X, float), np.cross(n[:, None, :], e))
    if per_area:
        terms = terms / (2 * blocks.face_area(mesh))[:, None]
    return np.bincount(fv.ravel(), terms.ravel(), minlength=mesh.n_vertices)


def mass_pipeline(mesh, blocks, fraction=1.0 / 3.0):
    """``M_ii = sum_{t ∋ i} a_t / 3`` with the blocks' areas."""
    fv = mesh.fv_indices()
    a = blocks.face_area(mesh)
    m = np.bincount(fv.ravel(), np.repeat(fraction * a, 3), minlength=mesh.n_vertices)
    return sp.diags(m).tocsr()


def laplace_pipeline(mesh, fixed, values, blocks, lift=1.0):
    """``L_ff u_f = -lift L_fc values``, ``u_c = values``."""
    L = sp.csr_matrix(blocks.cotan_laplacian(mesh))
    fixed = np.asarray(fixed, dtype=np.int64)
    free = np.setdiff1d(np.arange(mesh.n_vertices), fixed)
    u = np.zeros(mesh.n_vertices)
    u[fixed] = values
    if free.size:
        u[free] = _solve(L[free][:, free], -lift * (L[free][:, fixed] @ u[fixed]))
    return u


def _solve(A, b):
    """``A x = b`` by SuperLU: quiet on a singular or indefinite student matrix (the pipelines take any)."""
    x = sp.linalg.spsolve(sp.csc_matrix(A), b)
    return np.asarray(x, dtype=float)


def heat_pipeline(mesh, source, t, blocks, rhs="M", lhs="M+tL", t_scale=1.0, explicit=False):
    """``(M + t L) u = M u0`` (and the mistaken variants of the switches)."""
    L = sp.csr_matrix(blocks.cotan_laplacian(mesh))
    M = sp.csr_matrix(blocks.mass_matrix(mesh))
    n = mesh.n_vertices
    u0 = np.zeros(n)
    u0[source] = 1.0
    t = t * t_scale
    if explicit:
        m = M.diagonal()
        return u0 - t * (L @ u0) / m
    identity = sp.identity(n, format="csr")
    A = {"M+tL": M + t * L, "M-tL": M - t * L, "I+tL": identity + t * L}[lhs]
    b = M @ u0 if rhs == "M" else u0
    return _solve(A, b)


def mean_edge_length(mesh, per_face=False):
    """``h``: the mean over the edges (``per_face``: over the faces' three edges, interior ones twice)."""
    if per_face:
        fv = mesh.fv_indices()
        x = mesh.positions
        return float(np.linalg.norm(x[np.roll(fv, -1, axis=1)] - x[fv], axis=2).mean())
    return float(np.linalg.norm(ops.edge_vectors(mesh), axis=1).mean())


def geodesic_pipeline(mesh, source, t_coef, blocks, t_power=2, normalize=True, poisson=-0.5,
                      h_per_face=False):
    """The heat method from blocks: heat, X = -grad u / |grad u|, L phi = -div(X) / 2, phi[source] = 0."""
    h = mean_edge_length(mesh, h_per_face)
    t = t_coef * h ** t_power
    u = np.asarray(blocks.heat(mesh, source, t), float)
    g = np.asarray(blocks.gradient(mesh, u), float)
    if normalize:
        norm = np.linalg.norm(g, axis=1, keepdims=True)
        X = np.divide(-g, norm, out=np.zeros_like(g), where=norm > 0)
    else:
        X = -g
    b = poisson * np.asarray(blocks.divergence(mesh, X), float)
    L = sp.csr_matrix(blocks.cotan_laplacian(mesh))
    free = np.setdiff1d(np.arange(mesh.n_vertices), [source])
    phi = np.zeros(mesh.n_vertices)
    phi[free] = _solve(L[free][:, free], b[free])
    return phi - phi[source]


# ------------------------------------------------------------ mistakes
class Mistake:
    """A common mistake: either a variant output (``output(mesh, inputs)``) or a test of the output.

    Parameters
    ----------
    function : str
        The student function it is a mistake of.
    name : str
        Short id (in the JSON ``mistake`` key and the tests).
    hint : str
        One line for the student.
    output : callable, optional
        ``output(mesh, inputs) -> expected output if the mistake were made``.
    test : callable, optional
        ``test(actual, mesh, inputs) -> bool``: the output shows the mistake.
    """

    def __init__(self, function, name, hint, output=None, test=None):
        self.function, self.name, self.hint = function, name, hint
        self.output, self.test = output, test


def _laplacian_from_weights(mesh, w):
    ev = mesh.ev_indices()
    n = mesh.n_vertices
    W = sp.csr_matrix((np.concatenate([w, w]), (np.concatenate([ev[:, 0], ev[:, 1]]),
                                                 np.concatenate([ev[:, 1], ev[:, 0]]))), shape=(n, n))
    return (sp.diags(np.asarray(W.sum(axis=1)).ravel()) - W).tocsr()


def laplacian_boundary_twice(mesh):
    """The cotan Laplacian with each boundary edge's one cotangent counted twice (the Q6 mistake).

    Equal to :func:`halfedge.operators.cotan_laplacian` on a closed mesh.

    >>> import halfedge as he
    >>> import halfedge.operators as ops
    >>> closed, disk = he.shapes.icosphere(1), he.shapes.grid(2, 2)
    >>> [bool(abs(laplacian_boundary_twice(m) - ops.cotan_laplacian(m)).max() < 1e-12) for m in (closed, disk)]
    [True, False]
    """
    cot = np.asarray(ops.halfedge_cotans(mesh))
    w = (cot[0::2] + cot[1::2]) / 2
    w = np.where(np.asarray(mesh.boundary_edge_mask()), 2 * w, w)
    return _laplacian_from_weights(mesh, w)


def _laplacian_no_diagonal(mesh):
    L = ops.cotan_laplacian(mesh)
    return (L - sp.diags(L.diagonal())).tocsr()


def _laplace_beltrami_matrix(mesh):
    m = ops.mass_matrix(mesh).diagonal()
    return (sp.diags(1.0 / m) @ ops.cotan_laplacian(mesh)).tocsr()


def _fixed_not_imposed(actual, mesh, inputs):
    fixed, values = inputs["fixed"], np.asarray(inputs["values"], float)
    scale = max(1.0, float(np.abs(values).max(initial=0.0)))
    return bool(np.abs(np.asarray(actual)[fixed] - values).max(initial=0.0) > 1e-8 * scale)


# ------------------------------------------------------------ questions
class Question:
    """One question of the practical as an exercise (see the module docstring)."""

    id = ""
    number = ""
    title = ""
    section = ""
    #: (name, kind, call text) of each student function, in the order they are checked.
    functions: tuple = ()
    #: For each function, the blocks its pipeline can take from the student.
    upstream: dict = {}
    mistakes: tuple = ()
    #: Hints for the relations of compare.relations: {(function, relation): text}; "factor:2" for a factor.
    relation_hints: dict = {}

    def draw_inputs(self, draw, mesh) -> dict:
        return {}

    def make_inputs(self, mesh, rng) -> dict:
        return {}

    def call_args(self, function, mesh, inputs) -> tuple:
        """The arguments after ``mesh`` (copies: the student may write into them)."""
        return ()

    def reference(self, function, mesh, inputs):
        raise NotImplementedError

    def pipeline(self, function, mesh, inputs, blocks):
        return self.reference(function, mesh, inputs)

    def accepted(self, function, mesh, inputs, expected) -> list:
        """The outputs accepted as right (the reference, and equivalent conventions)."""
        return [expected]

    def scale(self, function, mesh, inputs):
        """The natural magnitude of the output (a floor for the absolute tolerance), or None."""
        return None

    def kind(self, function) -> str:
        return dict((name, kind) for name, kind, _ in self.functions)[function]

    def call_text(self, function) -> str:
        return dict((name, text) for name, _, text in self.functions)[function]

    def mistakes_of(self, function) -> list:
        return [m for m in self.mistakes if m.function == function]

    def describe_inputs(self, inputs) -> str:
        return ", ".join(f"{k} = {_short(v)}" for k, v in inputs.items())

    def __repr__(self):
        return f"<exercise {self.id}: {self.title}>"


def _short(v):
    a = np.asarray(v)
    if a.ndim == 0:
        return repr(a.item())
    return np.array2string(a, separator=", ", max_line_width=10**6, threshold=40)


def _small_ints(draw, st, n, low=-3, high=3):
    return np.array(draw(st.lists(st.integers(low, high), min_size=n, max_size=n)), dtype=float)


class FaceGeometry(Question):
    id, number, title = "Q2", "2", "face area and normal"
    section = "Basic Differential Operators, question 2"
    functions = (("face_area", "face", "face_area(mesh, f)"), ("face_normal", "facevec", "face_normal(mesh, f)"))
    mistakes = (
        Mistake("face_normal", "not_unit", "face_normal must have length 1: divide N = (x_j - x_i) x (x_k - x_i) "
                "by its length |N|",
                output=lambda mesh, inputs: np.cross(*_two_edges(mesh))),
        Mistake("face_normal", "half_area_vector", "face_normal must have length 1: n = N / |N|, not N / 2",
                output=lambda mesh, inputs: np.cross(*_two_edges(mesh)) / 2),
    )
    relation_hints = {
        ("face_area", "factor:2"): "twice the area: a_t = |(x_j - x_i) x (x_k - x_i)| / 2, half the length of "
                                   "the cross product",
        ("face_area", "factor:0.5"): "half the area: a_t = |(x_j - x_i) x (x_k - x_i)| / 2 (divide by 2 once)",
        ("face_normal", "sign"): "the normal points inward: clockwise orientation; take the vertices in the order "
                                 "mesh.face_vertices(f) gives them (counter-clockwise): N = (x_j - x_i) x (x_k - x_i)",
    }

    def reference(self, function, mesh, inputs):
        return np.asarray(ops.face_areas(mesh) if function == "face_area" else ops.face_normals(mesh))

    def scale(self, function, mesh, inputs):
        return 1.0 if function == "face_normal" else None


def _two_edges(mesh):
    fv, x = mesh.fv_indices(), mesh.positions
    return x[fv[:, 1]] - x[fv[:, 0]], x[fv[:, 2]] - x[fv[:, 0]]


class Gradient(Question):
    id, number, title = "Q3", "3", "gradient"
    section = "Basic Differential Operators, question 3"
    functions = (("gradient", "facevec", "gradient(mesh, u)"),)
    upstream = {"gradient": ("face_area", "face_normal")}
    relation_hints = {
        ("gradient", "sign"): "the sign is flipped: grad phi_i = (n_t x e_jk) / (2 a_t) with n_t outward and "
                              "e_jk = x_k - x_j counter-clockwise (the edge opposite i); check the order of the "
                              "cross product and the direction of the edge",
        ("gradient", "factor:2"): "twice the gradient: grad phi_i = (n_t x e_jk) / (2 a_t): divide by twice the "
                                  "area (the factor 2 is missing)",
        ("gradient", "factor:0.5"): "half the gradient: grad phi_i = (n_t x e_jk) / (2 a_t): divide by 2 a_t, not "
                                    "4 a_t (face_area is already a_t)",
    }

    def draw_inputs(self, draw, mesh):
        from hypothesis import strategies as st
        return {"u": _small_ints(draw, st, mesh.n_vertices)}

    def make_inputs(self, mesh, rng):
        return {"u": rng.uniform(-1.0, 1.0, mesh.n_vertices)}

    def call_args(self, function, mesh, inputs):
        return (np.array(inputs["u"], float),)

    def reference(self, function, mesh, inputs):
        return np.asarray(ops.gradient(mesh, inputs["u"]))

    def scale(self, function, mesh, inputs):
        return float(np.abs(inputs["u"]).max(initial=0.0)) / mean_edge_length(mesh)

    def pipeline(self, function, mesh, inputs, blocks):
        return gradient_pipeline(mesh, inputs["u"], blocks)


class _FaceField(Question):
    def draw_inputs(self, draw, mesh):
        from hypothesis import strategies as st
        return {"X": _small_ints(draw, st, 3 * mesh.n_faces, -2, 2).reshape(-1, 3)}

    def make_inputs(self, mesh, rng):
        return {"X": rng.normal(size=(mesh.n_faces, 3))}

    def call_args(self, function, mesh, inputs):
        return (np.array(inputs["X"], float),)

    def scale(self, function, mesh, inputs):
        return float(np.abs(inputs["X"]).max(initial=0.0)) * mean_edge_length(mesh)


class Divergence(_FaceField):
    id, number, title = "Q4", "4", "divergence"
    section = "Basic Differential Operators, question 4"
    functions = (("divergence", "vertex", "divergence(mesh, X)"),)
    upstream = {"divergence": ("face_normal",)}
    mistakes = (
        Mistake("divergence", "divided_by_vertex_area",
                "the practical's divergence is integrated: do not divide by the vertex area M_ii",
                output=lambda mesh, inputs: ops.divergence(mesh, inputs["X"]) / ops.mass_matrix(mesh).diagonal()),
        Mistake("divergence", "divided_by_face_area",
                "each face's term is x_t . (n_t x e_jk), not divided by the face's area (that is x_t . grad phi_i)",
                output=lambda mesh, inputs: divergence_pipeline(mesh, inputs["X"], REFERENCE_BLOCKS, per_area=True)),
    )
    relation_hints = {
        ("divergence", "sign"): "the sign is flipped: div(X)_i = - sum_t x_t . (n_t x e_jk), with the minus, and "
                                "e_jk = x_k - x_j counter-clockwise",
        ("divergence", "factor:0.5"): "half the practical's divergence: this is the weak divergence -G^T A X; the "
                                      "practical's div(X)_i = -sum_t x_t . (n_t x e_jk) is twice it",
        ("divergence", "factor:2"): "twice the divergence: div(X)_i = -sum_t x_t . (n_t x e_jk), each face of the "
                                    "one-ring once (no factor 2)",
    }

    def reference(self, function, mesh, inputs):
        return np.asarray(ops.divergence(mesh, inputs["X"]))

    def pipeline(self, function, mesh, inputs, blocks):
        return divergence_pipeline(mesh, inputs["X"], blocks)


class Curl(_FaceField):
    id, number, title = "Q5", "5", "curl"
    section = "Basic Differential Operators, question 5"
    functions = (("curl", "vertex", "curl(mesh, X)"),)
    relation_hints = {
        ("curl", "sign"): "the sign is flipped: curl(X)_i = sum_t x_t . e_jk with e_jk = x_k - x_j, from j to k "
                          "counter-clockwise (next(h) of h = i -> j); the clockwise edge x_j - x_k flips it",
    }

    def reference(self, function, mesh, inputs):
        return np.asarray(ops.curl(mesh, inputs["X"]))


class LaplacianAndMass(Question):
    id, number, title = "Q6", "6", "cotan Laplacian and mass matrix"
    section = "Laplace-Beltrami, question 6"
    functions = (("cotan_laplacian", "matrix", "cotan_laplacian(mesh)"),
                 ("mass_matrix", "matrix", "mass_matrix(mesh)"))
    upstream = {"mass_matrix": ("face_area",)}
    mistakes = (
        Mistake("cotan_laplacian", "boundary_edge_twice",
                "boundary edge counted twice: a boundary edge has one opposite angle, so w_ij = cot alpha_ij / 2 "
                "there (one cotangent, halved)",
                output=lambda mesh, inputs: laplacian_boundary_twice(mesh)),
        Mistake("cotan_laplacian", "no_diagonal",
                "the diagonal is missing: L_ii = sum_k w_ik, so that every row sums to 0",
                output=lambda mesh, inputs: _laplacian_no_diagonal(mesh)),
        Mistake("cotan_laplacian", "laplace_beltrami",
                "this is M^-1 L: cotan_laplacian is the weak form L, without the mass matrix",
                output=lambda mesh, inputs: _laplace_beltrami_matrix(mesh)),
        Mistake("mass_matrix", "voronoi",
                "these are mixed Voronoi areas: the practical's mass matrix is barycentric, "
                "M_ii = sum of a third of the areas of the faces around i",
                output=lambda mesh, inputs: ops.mass_matrix(mesh, "voronoi")),
    )
    relation_hints = {
        ("cotan_laplacian", "sign"): "the sign is flipped: the weak L is positive semi-definite, L_ii = +sum_k w_ik "
                                     "and L_ij = -w_ij (libigl's cotmatrix is its negative)",
        ("cotan_laplacian", "factor:2"): "twice L: w_ij = (cot alpha_ij + cot beta_ij) / 2, the 1/2 is missing",
        ("cotan_laplacian", "factor:0.5"): "half of L: w_ij = (cot alpha_ij + cot beta_ij) / 2, halved once only",
        ("cotan_laplacian", "boundary"): "wrong only on the boundary: a boundary edge has one face, hence one "
                                         "cotangent: w_ij = cot alpha_ij / 2",
        ("mass_matrix", "factor:3"): "three times M: M_ii = sum_t a_t / 3, a third of each face's area",
        ("mass_matrix", "factor:2"): "twice M: M_ii = sum_t a_t / 3 with a_t the area (not twice the area)",
        ("mass_matrix", "factor:0.5"): "half of M: M_ii = sum_t a_t / 3 with a_t the area |N| / 2, halved once",
    }

    def reference(self, function, mesh, inputs):
        return ops.cotan_laplacian(mesh) if function == "cotan_laplacian" else ops.mass_matrix(mesh)

    def pipeline(self, function, mesh, inputs, blocks):
        if function == "mass_matrix":
            return mass_pipeline(mesh, blocks)
        return self.reference(function, mesh, inputs)


class Laplace(Question):
    id, number, title = "Q7", "7", "Laplace's equation with Dirichlet values"
    section = "Laplace-Beltrami, question 7"
    functions = (("solve_laplace", "vertex", "solve_laplace(mesh, fixed, values)"),)
    upstream = {"solve_laplace": ("cotan_laplacian",)}
    mistakes = (
        Mistake("solve_laplace", "fixed_not_imposed",
                "u[fixed] must equal values exactly (the Dirichlet condition): set them, and solve for the others",
                test=_fixed_not_imposed),
        Mistake("solve_laplace", "no_lift",
                "the free values solve L_ff u_f = -L_fc values: the fixed values' term is missing from the "
                "right-hand side",
                output=lambda mesh, inputs: laplace_pipeline(mesh, inputs["fixed"], inputs["values"],
                                                             REFERENCE_BLOCKS, lift=0.0)),
        Mistake("solve_laplace", "lift_sign",
                "L_ff u_f = -L_fc values: the minus sign is missing (moving the known term to the right flips it)",
                output=lambda mesh, inputs: laplace_pipeline(mesh, inputs["fixed"], inputs["values"],
                                                             REFERENCE_BLOCKS, lift=-1.0)),
    )

    def draw_inputs(self, draw, mesh):
        from hypothesis import strategies as st
        V = mesh.n_vertices
        fixed = draw(st.lists(st.integers(0, V - 1), min_size=1, max_size=V - 1, unique=True))
        return {"fixed": np.array(fixed, dtype=np.int64), "values": _small_ints(draw, st, len(fixed))}

    def make_inputs(self, mesh, rng):
        boundary = np.flatnonzero(mesh.boundary_vertex_mask())
        if boundary.size == 0:
            boundary = np.sort(rng.choice(mesh.n_vertices, size=min(10, mesh.n_vertices - 1), replace=False))
        x = mesh.positions[boundary]
        return {"fixed": boundary.astype(np.int64), "values": x @ np.array([1.0, -2.0, 0.5]) + np.sin(3 * x[:, 0])}

    def call_args(self, function, mesh, inputs):
        return (np.array(inputs["fixed"], dtype=np.int64), np.array(inputs["values"], float))

    def reference(self, function, mesh, inputs):
        return np.asarray(solvers.solve_laplace(mesh, inputs["fixed"], inputs["values"]))

    def scale(self, function, mesh, inputs):
        return float(np.abs(inputs["values"]).max(initial=0.0))

    def pipeline(self, function, mesh, inputs, blocks):
        return laplace_pipeline(mesh, inputs["fixed"], inputs["values"], blocks)


class Heat(Question):
    id, number, title = "Q8", "8", "one backward Euler step of the heat equation"
    section = "Geodesic in Heat, question 8"
    functions = (("heat", "vertex", "heat(mesh, source, t)"),)
    upstream = {"heat": ("cotan_laplacian", "mass_matrix")}
    mistakes = (
        Mistake("heat", "rhs_without_mass",
                "the right-hand side is M u0: solve (M + t L) u = M u0 (you solved with u0)",
                output=lambda mesh, inputs: heat_pipeline(mesh, inputs["source"], inputs["t"], REFERENCE_BLOCKS,
                                                          rhs="I")),
        Mistake("heat", "minus_tL",
                "(M + t L) u = M u0: with the positive semi-definite L the sign of t L is +",
                output=lambda mesh, inputs: heat_pipeline(mesh, inputs["source"], inputs["t"], REFERENCE_BLOCKS,
                                                          lhs="M-tL")),
        Mistake("heat", "no_mass",
                "the mass matrix is missing: (M + t L) u = M u0, not (I + t L) u = u0",
                output=lambda mesh, inputs: heat_pipeline(mesh, inputs["source"], inputs["t"], REFERENCE_BLOCKS,
                                                          lhs="I+tL", rhs="I")),
        Mistake("heat", "t_scaled_here",
                "heat(mesh, source, t) takes the time step t itself: t = t_coef * h^2 belongs to geodesic_distance",
                output=lambda mesh, inputs: heat_pipeline(mesh, inputs["source"], inputs["t"], REFERENCE_BLOCKS,
                                                          t_scale=mean_edge_length(mesh) ** 2)),
        Mistake("heat", "explicit_euler",
                "u0 - t M^-1 L u0 is the explicit (forward) Euler step: solve the backward one, (M + t L) u = M u0",
                output=lambda mesh, inputs: heat_pipeline(mesh, inputs["source"], inputs["t"], REFERENCE_BLOCKS,
                                                          explicit=True)),
    )

    def draw_inputs(self, draw, mesh):
        from hypothesis import strategies as st
        return {"source": draw(st.integers(0, mesh.n_vertices - 1)),
                "t": draw(st.sampled_from([0.5, 0.05, 3.0]))}

    def make_inputs(self, mesh, rng):
        return {"source": int(rng.integers(mesh.n_vertices)), "t": float(mean_edge_length(mesh) ** 2)}

    def call_args(self, function, mesh, inputs):
        return (int(inputs["source"]), float(inputs["t"]))

    def reference(self, function, mesh, inputs):
        u0 = np.zeros(mesh.n_vertices)
        u0[inputs["source"]] = 1.0
        return np.asarray(solvers.heat_diffusion(mesh, u0, inputs["t"]))

    def pipeline(self, function, mesh, inputs, blocks):
        return heat_pipeline(mesh, inputs["source"], inputs["t"], blocks)


def _geodesic_variant(**switches):
    return lambda mesh, inputs: geodesic_pipeline(mesh, inputs["source"], inputs["t_coef"], REFERENCE_BLOCKS,
                                                  **switches)


class Geodesics(Question):
    id, number, title = "Q10", "9-10", "geodesic distance by the heat method"
    section = "Geodesic in Heat, questions 9 and 10"
    functions = (("geodesic_distance", "vertex", "geodesic_distance(mesh, source, t_coef)"),)
    upstream = {"geodesic_distance": ("heat", "gradient", "divergence", "cotan_laplacian", "mass_matrix")}
    mistakes = (
        Mistake("geodesic_distance", "t_not_scaled",
                "t = t_coef * h^2 with h the mean edge length: you used t = t_coef, not scaled by h^2",
                output=_geodesic_variant(t_power=0)),
        Mistake("geodesic_distance", "t_scaled_by_h",
                "t = t_coef * h^2: you used h, not h squared",
                output=_geodesic_variant(t_power=1)),
        Mistake("geodesic_distance", "x_not_normalized",
                "X = -grad u / |grad u|: normalise the gradient on every face",
                output=_geodesic_variant(normalize=False)),
        Mistake("geodesic_distance", "h_over_face_edges",
                "h is the mean length of the mesh's edges, each once: averaging the faces' edges counts the "
                "interior edges twice",
                output=_geodesic_variant(h_per_face=True)),
    )
    relation_hints = {
        ("geodesic_distance", "sign"): "the distance is negative: X = -grad u / |grad u| (the minus: u decreases "
                                       "away from the source) and L phi = -div(X) / 2",
        ("geodesic_distance", "factor:2"): "twice the distance: -div(grad phi) = 2 L phi, so the Poisson step is "
                                           "L phi = -div(X) / 2",
        ("geodesic_distance", "factor:0.5"): "half the distance: the Poisson step is L phi = -div(X) / 2 (divide "
                                             "by 2 once)",
        ("geodesic_distance", "offset"): "off by a constant: shift phi so that the source is at distance 0 "
                                         "(phi - phi[source])",
    }

    def draw_inputs(self, draw, mesh):
        from hypothesis import strategies as st
        return {"source": draw(st.integers(0, mesh.n_vertices - 1)),
                "t_coef": draw(st.sampled_from([1.0, 0.5, 3.0]))}

    def make_inputs(self, mesh, rng):
        return {"source": int(rng.integers(mesh.n_vertices)), "t_coef": 1.0}

    def call_args(self, function, mesh, inputs):
        return (int(inputs["source"]), float(inputs["t_coef"]))

    def reference(self, function, mesh, inputs):
        return np.asarray(solvers.geodesics_in_heat(mesh, inputs["source"], inputs["t_coef"]))

    def pipeline(self, function, mesh, inputs, blocks):
        return geodesic_pipeline(mesh, inputs["source"], inputs["t_coef"], blocks)

    def scale(self, function, mesh, inputs):
        return mean_edge_length(mesh)

    def accepted(self, function, mesh, inputs, expected):
        return [expected, expected - expected.min()]        # the source at 0, or the paper's min(phi) = 0


#: The questions in the practical's order, by id.
QUESTIONS = {q.id: q for q in (FaceGeometry(), Gradient(), Divergence(), Curl(), LaplacianAndMass(), Laplace(),
                               Heat(), Geodesics())}

_ALIASES = {"Q9": "Q10"}


def question_ids() -> list:
    """The question ids in the practical's order.

    >>> question_ids()
    ['Q2', 'Q3', 'Q4', 'Q5', 'Q6', 'Q7', 'Q8', 'Q10']
    """
    return list(QUESTIONS)


def find_question(name: str) -> str:
    """The question id for ``"Q3"``, ``"q3"``, ``"3"``, ``"Q9"`` (= Q10) or a function name (``"gradient"``).

    Raises ValueError, listing the choices, for anything else.

    >>> find_question("gradient"), find_question("9"), find_question("q6")
    ('Q3', 'Q10', 'Q6')
    """
    text = str(name).strip()
    key = text.upper()
    if key.isdigit():
        key = "Q" + key
    key = _ALIASES.get(key, key)
    if key in QUESTIONS:
        return key
    for q in QUESTIONS.values():
        if text in (f for f, _, _ in q.functions):
            return q.id
    choices = ", ".join(QUESTIONS) + " (Q9 is Q10), or a function name"
    raise ValueError(f"unknown question {name!r}: choose from {choices}")
