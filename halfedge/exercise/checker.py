"""``check_exercise``: run a student's ``practical.py`` against the references, one child process per question.

For each question the child process

1. imports ``DIR/practical.py`` and calls each function once on a
   tetrahedron: ``NotImplementedError`` raised by the function itself means
   *not started*;
2. lets hypothesis (:func:`hypothesis.find`, seeded, no database) search the
   random meshes of :mod:`halfedge.testing` (disks, spheres, tori, meshes with
   holes; relabelled or not, scaled, moved) and random small-integer inputs
   for a case where the student's output differs from the reference, raises,
   or has the wrong shape, and shrink it to the smallest such case;
3. if none is found, checks the real meshes (``DIR/meshes/``, copied there
   by ``halfedge exercise new --mesh``) or generated shapes;
4. explains a failure: the first differing element, whether the failure is
   inherited (the question's pipeline with the student's earlier function in
   place of the reference block gives the student's output), and which common
   mistake (or simple relation: sign, factor, offset, boundary only) the
   output matches, confirmed on three probe meshes.

The parent enforces the time limit (the child also interrupts a student
call that runs past it, so that the traceback shows where), survives a
crash of the child, and never shows the checker's own traceback lines: only
those of files in the student's folder.
"""

from __future__ import annotations

import contextlib
import faulthandler
import importlib.util
import linecache
import re
import itertools
import math
import multiprocessing
import os
import random
import signal
import sys
import tempfile
import time
import traceback
import warnings
from pathlib import Path

import numpy as np

from .compare import (
    OutputError,
    describe_element,
    difference,
    factor_text,
    matching,
    per_face_scalar,
    per_face_vector,
    relations,
    to_output,
)
from .questions import BLOCK_QUESTION, QUESTIONS, Blocks, find_question

__all__ = ["check_exercise", "exit_status", "Case", "DEFAULT_EXAMPLES", "DEFAULT_TIMEOUT", "MESH_SUFFIXES"]

DEFAULT_EXAMPLES = 50
DEFAULT_TIMEOUT = 120.0
#: Seconds the parent waits beyond the time limit before it kills a child stuck outside Python code.
KILL_GRACE = 5.0
MESH_SUFFIXES = (".obj", ".off", ".ply")
#: A counterexample mesh with more faces than this is reported by the neighbourhood of its element.
FULL_MESH_FACES = 200
_OUTPUT_LIMIT = 4000


# ============================================================ cases
class Case:
    """A mesh (vertices, faces) and the inputs of one check; picklable, rebuilt into a fresh mesh each use."""

    def __init__(self, vertices, faces, inputs, source="random mesh", path=None):
        self.vertices = np.asarray(vertices, float)
        self.faces = np.asarray(faces, np.int64)
        self.inputs = dict(inputs)
        self.source = source
        self.path = path

    def mesh(self):
        from halfedge import SurfaceMesh
        return SurfaceMesh(self.vertices, self.faces)

    @property
    def n_faces(self) -> int:
        return int(self.faces.shape[0])

    def __repr__(self):
        return f"<Case {self.source}: {len(self.vertices)} vertices, {self.n_faces} faces>"


def describe_mesh(mesh, source="random mesh") -> str:
    """One line for a counterexample's mesh: what it is (disk, closed, torus, holes) and its size.

    >>> import halfedge as he
    >>> describe_mesh(he.shapes.grid(1, 1))
    'a disk (1 boundary loop): 4 vertices, 2 faces'
    >>> describe_mesh(he.shapes.tetrahedron(), "tetrahedron")
    'tetrahedron (4 vertices, 4 faces)'
    """
    V, F = mesh.n_vertices, mesh.n_faces
    counts = f"{V:,} vertices, {F:,} face{'s' if F != 1 else ''}"
    if source != "random mesh":
        return f"{source} ({counts})"
    loops = mesh.n_boundary_loops
    if loops == 0:
        genus = (2 - mesh.euler_characteristic()) // 2
        what = "a closed sphere-like mesh" if genus == 0 else ("a torus" if genus == 1 else f"a closed mesh of genus {genus}")
    elif loops == 1 and mesh.euler_characteristic() == 1:
        what = "a disk (1 boundary loop)"
    else:
        what = f"a mesh with {loops} boundary loops"
    return f"{what}: {counts}"


_MESHES = None


def _mesh_strategy():
    """Small random meshes of every kind, simplest first (hypothesis shrinks towards the first branches)."""
    global _MESHES
    if _MESHES is None:
        from hypothesis import strategies as st

        from halfedge.testing import convex_hull_spheres, delaunay_disks, multi_boundary_meshes, perturbed_tori
        _MESHES = st.one_of(
            delaunay_disks(max_points=10), convex_hull_spheres(max_points=10),
            delaunay_disks(max_points=24, relabel=True), convex_hull_spheres(max_points=24, relabel=True),
            perturbed_tori(max_points=18, relabel=True), multi_boundary_meshes(max_points=36, relabel=True))
    return _MESHES


def case_strategy(question):
    """Hypothesis strategy of :class:`Case` for ``question``: a random mesh, scaled and moved, and inputs."""
    from hypothesis import strategies as st

    from halfedge import SurfaceMesh

    @st.composite
    def cases(draw):
        mesh = draw(_mesh_strategy())
        scale = draw(st.sampled_from([1.0, 2.0]))
        shift = np.array(draw(st.sampled_from([(0.0, 0.0, 0.0), (0.5, -1.0, 2.0)])))
        vertices = np.asarray(mesh.positions) * scale + shift
        faces = mesh.fv_indices()
        moved = SurfaceMesh(vertices, faces)
        return Case(vertices, faces, question.draw_inputs(draw, moved))

    return cases()


def probe_cases(question, seed: int) -> list:
    """Three fixed meshes (a disk with one interior vertex, a closed icosahedron, a grid), jittered and moved."""
    from halfedge import SurfaceMesh, shapes

    rng = np.random.default_rng(10_007 + seed)
    out = []
    for name, mesh in (("one-ring", shapes.vertex_onering(5)), ("icosahedron", shapes.icosphere(0)),
                       ("grid", shapes.grid(3, 2))):
        x = np.asarray(mesh.positions) + rng.uniform(-0.08, 0.08, mesh.positions.shape) + [0.3, -0.2, 0.7]
        moved = SurfaceMesh(x, mesh.fv_indices())
        out.append(Case(x, mesh.fv_indices(), question.make_inputs(moved, rng), source=f"probe {name}"))
    return out


def tetrahedron_case(question, seed: int) -> Case:
    """The regular tetrahedron with ``question``'s inputs: the probe that tells written from not started."""
    from halfedge import shapes
    mesh = shapes.tetrahedron()
    return Case(mesh.positions, mesh.fv_indices(), question.make_inputs(mesh, np.random.default_rng(seed)),
                source="tetrahedron")


# ============================================================ the student's code
class StudentTimeout(BaseException):
    """Raised inside the student's code by the interval timer (a BaseException: ``except Exception`` lets it by)."""


class Hang(BaseException):
    """A student function ran past the time limit: the check of this question stops here."""

    def __init__(self, function, traceback_lines, seconds):
        super().__init__(function)
        self.function, self.traceback_lines, self.seconds = function, traceback_lines, seconds


class StudentError(Exception):
    """The student's code raised (or is missing a function)."""

    def __init__(self, function, message, traceback_lines=(), not_started=False, raised_in=None, exc_type=None,
                 callers=()):
        super().__init__(message)
        self.callers = list(callers)            # practical.py's question functions on the stack, innermost first
        self.function, self.message = function, message
        self.traceback_lines = list(traceback_lines)
        self.not_started = not_started
        self.raised_in = raised_in
        self.exc_type = exc_type


def _inside(filename: str, directory: Path) -> bool:
    try:
        return Path(filename).resolve().is_relative_to(directory)
    except (OSError, ValueError):
        return False


def student_traceback(exc: BaseException, directory: Path) -> tuple:
    """(lines, innermost student function name): the traceback restricted to files in ``directory``."""
    frames = [fr for fr in traceback.extract_tb(exc.__traceback__) if _inside(fr.filename, directory)]
    lines = []
    if frames:
        lines.append("Traceback (your code only, most recent call last):")
        for fr in frames:
            lines.append(f'  File "{_relative(fr.filename, directory)}", line {fr.lineno}, in {fr.name}')
            if fr.line:
                lines.append(f"    {fr.line.strip()}")
    if not isinstance(exc, StudentTimeout):
        text = "".join(traceback.format_exception_only(type(exc), exc)).rstrip("\n")
        for line in text.splitlines():
            lines.append(line.replace(str(directory) + os.sep, ""))
    return lines, (frames[-1].name if frames else None)


def practical_functions_in(exc: BaseException, directory: Path) -> list:
    """The question functions of practical.py on ``exc``'s traceback, innermost first, each once.

    The student's own helpers (``def my_cotan(...)``) are skipped: the
    function they serve owns the failure.
    """
    names = [fr.name for fr in traceback.extract_tb(exc.__traceback__) if _inside(fr.filename, directory)]
    return list(dict.fromkeys(n for n in reversed(names) if n in BLOCK_QUESTION))


def _relative(filename: str, directory: Path) -> str:
    try:
        return str(Path(filename).resolve().relative_to(directory))
    except ValueError:
        return filename


def _on_alarm(signum, frame):
    raise StudentTimeout()


class Student:
    """The student's module, called with a time limit, outputs checked and converted."""

    def __init__(self, path: Path, deadline: float, limit: float):
        self.path = Path(path).resolve()
        self.directory = self.path.parent
        self.deadline = deadline
        self.limit = limit
        self.start = deadline - limit
        self.seconds = 0.0
        self.module = None
        self._started = {}
        self._timer = hasattr(signal, "setitimer")
        if self._timer:
            signal.signal(signal.SIGALRM, _on_alarm)

    # ---------------------------------------------------------- timing
    @contextlib.contextmanager
    def _timed(self, function: str):
        remaining = self.deadline - time.monotonic()
        if remaining <= 0:
            raise Hang(function, [], self.limit)
        start = time.perf_counter()
        if self._timer:
            signal.setitimer(signal.ITIMER_REAL, remaining)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("default")
                yield
        except StudentTimeout as exc:
            lines, _ = student_traceback(exc, self.directory)
            raise Hang(function, lines, self.limit) from None
        finally:
            if self._timer:
                signal.setitimer(signal.ITIMER_REAL, 0)
            self.seconds += time.perf_counter() - start

    def load(self) -> None:
        """Import ``practical.py`` (its module-level code runs under the time limit too)."""
        if str(self.directory) not in sys.path:
            sys.path.insert(0, str(self.directory))
        spec = importlib.util.spec_from_file_location("practical", self.path)
        module = importlib.util.module_from_spec(spec)
        sys.modules["practical"] = module
        try:
            with self._timed("import practical"):
                spec.loader.exec_module(module)
        except Exception as exc:
            lines, _ = student_traceback(exc, self.directory)
            raise StudentError(None, f"{self.path.name} cannot be imported: {type(exc).__name__}: {exc}",
                               lines, exc_type=type(exc).__name__) from None
        except SystemExit:
            raise StudentError(None, f"{self.path.name} calls sys.exit() when it is imported") from None
        self.module = module

    # ---------------------------------------------------------- calls
    def _function(self, name):
        fn = getattr(self.module, name, None)
        if not callable(fn):
            raise StudentError(name, f"{self.path.name} has no function {name}", not_started=False)
        return fn

    def _raise(self, name, exc, call_text):
        lines, innermost = student_traceback(exc, self.directory)
        if isinstance(exc, NotImplementedError):
            if innermost == name:
                raise StudentError(name, f"{name} is not written yet (NotImplementedError)", lines,
                                   not_started=True, exc_type="NotImplementedError") from None
            if innermost in BLOCK_QUESTION:
                raise StudentError(name, f"{name} calls {innermost}, which is not written yet "
                                   f"({BLOCK_QUESTION[innermost]} not started)", lines, raised_in=innermost,
                                   exc_type="NotImplementedError") from None
        raise StudentError(name, f"{call_text} raised {type(exc).__name__}: {exc}", lines, raised_in=innermost,
                           exc_type=type(exc).__name__, callers=practical_functions_in(exc, self.directory)) from None

    def call(self, name, mesh, *args, call_text=None):
        fn = self._function(name)
        call_text = call_text or f"{name}(mesh, ...)"
        try:
            with self._timed(name):
                return fn(mesh, *args)
        except (Hang, StudentTimeout):
            raise
        except SystemExit:
            raise StudentError(name, f"{call_text} called sys.exit()") from None
        except Exception as exc:
            self._raise(name, exc, call_text)

    def per_face(self, name, mesh, convert):
        """``[name(mesh, f) for f in faces]``, converted by ``convert(raw, name, f)``."""
        fn = self._function(name)
        raw = []
        f = 0
        try:
            with self._timed(name):
                for f in range(mesh.n_faces):
                    raw.append(fn(mesh, f))
        except (Hang, StudentTimeout):
            raise
        except SystemExit:
            raise StudentError(name, f"{name}(mesh, {f}) called sys.exit()") from None
        except Exception as exc:
            self._raise(name, exc, f"{name}(mesh, {f})")
        return np.array([convert(r, name, i) for i, r in enumerate(raw)], dtype=float)

    def output(self, question, function, mesh, inputs):
        """The student's output of ``function`` on ``mesh`` and ``inputs``, checked (kind, shape)."""
        kind = question.kind(function)
        if question.id == "Q2":
            values = self.per_face(function, mesh, per_face_scalar if kind == "face" else per_face_vector)
            return to_output(kind, values, mesh, function)
        raw = self.call(function, mesh, *question.call_args(function, mesh, inputs),
                        call_text=question.call_text(function))
        return to_output(kind, raw, mesh, function)

    def started(self, name, seed=0) -> bool:
        """Whether ``name`` is written (does not raise NotImplementedError itself on a tetrahedron)."""
        if name not in self._started:
            question = QUESTIONS[BLOCK_QUESTION[name]]
            case = tetrahedron_case(question, seed)
            try:
                self.output(question, name, case.mesh(), case.inputs)
                self._started[name] = True
            except StudentError as exc:
                self._started[name] = not exc.not_started
            except OutputError:
                self._started[name] = True
        return self._started[name]

    def block(self, name):
        """The student's ``name`` as a :class:`Blocks` override (same signature, checked output)."""
        kinds = {"face_area": "face", "face_normal": "facevec", "gradient": "facevec", "divergence": "vertex",
                 "cotan_laplacian": "matrix", "mass_matrix": "matrix", "heat": "vertex"}
        kind = kinds[name]
        if name in ("face_area", "face_normal"):
            convert = per_face_scalar if kind == "face" else per_face_vector
            return lambda mesh: to_output(kind, self.per_face(name, mesh, convert), mesh, name)
        return lambda mesh, *args: to_output(kind, self.call(name, mesh, *(np.array(a) if isinstance(a, np.ndarray)
                                                                            else a for a in args)), mesh, name)


# ============================================================ evaluating one case
class Failure:
    """What went wrong on one case: an error, a bad output, or different values."""

    def __init__(self, function, kind, message, error=None, diff=None, actual=None, expected=None, scale=None):
        self.function, self.kind, self.message = function, kind, message
        self.error, self.diff = error, diff
        self.actual, self.expected = actual, expected
        self.scale = scale


def _quiet_reference(question, function, mesh, inputs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return question.reference(function, mesh, inputs)


def evaluate(question, student, case, functions):
    """None if every function in ``functions`` is right on ``case``, else the first :class:`Failure`."""
    mesh_ref = case.mesh()
    for function in functions:
        mesh = case.mesh()
        try:
            actual = student.output(question, function, mesh, case.inputs)
        except StudentError as exc:
            return Failure(function, "error", exc.message, error=exc)
        except OutputError as exc:
            return Failure(function, "output", str(exc))
        expected = _quiet_reference(question, function, mesh_ref, case.inputs)
        accepted = question.accepted(function, mesh_ref, case.inputs, expected)
        scale = question.scale(function, mesh_ref, case.inputs)
        if any(matching(question.kind(function), actual, e, scale) for e in accepted):
            continue
        best = min(accepted, key=lambda e: _distance(question.kind(function), actual, e))
        diff = difference(question.kind(function), actual, best, scale)
        return Failure(function, "value", "", diff=diff, actual=actual, expected=best, scale=scale)
    return None


def _distance(kind, a, e):
    import scipy.sparse as sp
    d = (a - e)
    d = np.abs(d.toarray() if sp.issparse(d) else np.asarray(d))
    return float(np.nan_to_num(d, nan=np.inf).max(initial=0.0))


class _StopSearch(BaseException):
    """The search's share of the time limit is used up (a BaseException: hypothesis lets it through)."""


#: Shares of the question's time limit: random cases are drawn until the first, shrinking stops at the
#: second (the smallest failing case found so far is reported), the rest is for the real meshes.
SEARCH_SHARE, SHRINK_SHARE = 0.4, 0.6


def _size(case):
    return (case.n_faces, len(case.vertices), sum(float(np.abs(np.asarray(v, float)).sum())
                                                   for v in case.inputs.values()))


def search(question, student, functions, seed, examples, start, timeout):
    """The smallest random case on which a function fails (hypothesis shrinks it).

    Returns ``(case or None, cases tried, complete)``; ``complete`` is False
    when the time limit's share ran out first (then the smallest failing case
    seen so far, or None if none failed yet).
    """
    from hypothesis import HealthCheck, Phase, Verbosity, find, settings
    from hypothesis.errors import NoSuchExample

    # no "explain" phase: it reruns some hundred cases to say which draws matter, which we do not print
    conditions = settings(max_examples=max(1, int(examples)), database=None, deadline=None,
                          verbosity=Verbosity.quiet, suppress_health_check=list(HealthCheck), print_blob=False,
                          phases=[Phase.explicit, Phase.generate, Phase.shrink])
    state = {"tried": 0, "best": None}

    def fails(case):
        now = time.monotonic() - start
        if now > (SHRINK_SHARE if state["best"] is not None else SEARCH_SHARE) * timeout:
            raise _StopSearch()
        _Reporter.current.case(case)
        failed = evaluate(question, student, case, functions) is not None
        if state["best"] is None:
            state["tried"] += 1
        if failed and (state["best"] is None or _size(case) < _size(state["best"])):
            state["best"] = case
        return failed

    try:
        return find(case_strategy(question), fails, settings=conditions, random=random.Random(seed)), \
            state["tried"], True
    except NoSuchExample:
        return None, state["tried"], True
    except _StopSearch:
        return state["best"], state["tried"], False


# ============================================================ explaining a failure
def inherited_from(question, function, student, case, failure):
    """(question ids, blocks) when the output is the pipeline's with some of the student's earlier functions."""
    names = [b for b in question.upstream.get(function, ()) if student.started(b)]
    kind = question.kind(function)
    for size in range(1, len(names) + 1):
        for subset in itertools.combinations(names, size):
            blocks = Blocks({b: student.block(b) for b in subset})
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    composed = question.pipeline(function, case.mesh(), case.inputs, blocks)
            except (StudentError, OutputError, ArithmeticError, ValueError, IndexError, RuntimeError,
                    np.linalg.LinAlgError):
                continue
            if matching(kind, composed, failure.expected, failure.scale):
                continue                      # these blocks are right on this case: nothing is inherited
            accepted = question.accepted(function, case.mesh(), case.inputs, composed)
            if any(matching(kind, failure.actual, c, failure.scale) for c in accepted):
                qs = sorted({BLOCK_QUESTION[b] for b in subset}, key=lambda q: list(QUESTIONS).index(q))
                return qs, list(subset)
    return None


def upstream_raises(function, student, case, seed) -> bool:
    """Whether the student's earlier ``function`` raises on ``case``'s mesh with its own question's inputs.

    When a later function fails because an earlier one it calls raised, the
    earlier one is at fault only if it raises on valid arguments too: a
    divergence that passes face -1 to ``face_normal`` is the divergence's bug.
    """
    question = QUESTIONS[BLOCK_QUESTION[function]]
    mesh = case.mesh()
    try:
        student.output(question, function, mesh, question.make_inputs(mesh, np.random.default_rng(seed)))
    except StudentError as exc:
        return not exc.not_started
    except OutputError:
        return False
    return False


_GENERIC = {
    "sign": "the values have the opposite sign: a sign is flipped",
    "zero": "the output is all zeros",
    "boundary": "only elements on the boundary differ: check the boundary case (a boundary halfedge has face -1, "
                "a boundary edge has one face)",
}


def _relation_key(name, detail):
    if name == "factor":
        for value in (2.0, 0.5, 3.0, 1 / 3, 4.0, 0.25):
            if abs(detail - value) <= 1e-6 * value:
                return f"factor:{value:g}"
        return "factor"
    return name


def _relation_hint(question, function, name, detail):
    key = _relation_key(name, detail)
    text = question.relation_hints.get((function, key)) or question.relation_hints.get((function, name))
    if text:
        return text
    if name == "factor":
        return f"the values are {factor_text(detail)} the expected ones: a constant factor is wrong"
    if name == "offset":
        return f"the values are the expected ones plus a constant ({detail:.4g})"
    return _GENERIC[name]


def _relation_holds(name, detail, kind, actual, expected, mesh, scale):
    found = relations(kind, actual, expected, mesh, scale)
    for other, value in found:
        if other != name:
            continue
        if name == "factor" and abs(value - detail) > 1e-6 * abs(detail):
            continue
        return True
    return name == "boundary" and matching(kind, actual, expected, scale)


def recognise(question, function, student, case, failure, seed):
    """(mistake id, hint) for the common mistake or relation the output shows, confirmed on the probes."""
    kind = question.kind(function)
    mesh = case.mesh()
    candidates = []        # (id, hint, holds(case, actual, expected, mesh))

    def scale_of(c, msh):
        return question.scale(function, msh, c.inputs)

    for m in question.mistakes_of(function):
        if m.output is not None:
            def holds(c, a, e, msh, m=m):
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore")
                    try:
                        return matching(kind, a, m.output(msh, c.inputs), scale_of(c, msh))
                    except (ArithmeticError, ValueError, RuntimeError, np.linalg.LinAlgError):
                        return False
        else:
            def holds(c, a, e, msh, m=m):
                return bool(m.test(a, msh, c.inputs))
        candidates.append((m.name, m.hint, holds))
    for name, detail in relations(kind, failure.actual, failure.expected, mesh, failure.scale):
        def holds(c, a, e, msh, name=name, detail=detail):
            return _relation_holds(name, detail, kind, a, e, msh, scale_of(c, msh))
        key = _relation_key(name, detail)
        candidates.append((key, _relation_hint(question, function, name, detail), holds))
    here = [c for c in candidates if c[2](case, failure.actual, failure.expected, mesh)]
    if not here:
        return None, None
    probes = []
    for probe in probe_cases(question, seed):
        pm = probe.mesh()
        try:
            a = student.output(question, function, pm, probe.inputs)
        except (StudentError, OutputError):
            continue
        e = _quiet_reference(question, function, probe.mesh(), probe.inputs)
        accepted = question.accepted(function, pm, probe.inputs, e)
        e = min(accepted, key=lambda x: _distance(kind, a, x))
        probes.append((probe, a, e, pm))
    for cid, hint, holds in here:
        if all(holds(p, a, e, pm) for p, a, e, pm in probes):
            return cid, hint
    return here[0][0], here[0][1]


def _error_hint(question, function, student, case, seed):
    """For an exception on a mesh with boundary: whether the same function works on a closed mesh."""
    mesh = case.mesh()
    if mesh.is_closed():
        return None, None
    closed = [p for p in probe_cases(question, seed) if p.mesh().is_closed()]
    for probe in closed:
        try:
            student.output(question, function, probe.mesh(), probe.inputs)
        except (StudentError, OutputError):
            return None, None
    return "boundary_error", ("fails only on meshes with a boundary: a boundary halfedge has mesh.face(h) == -1 "
                              "(skip it; U[-1] is the last face, not an error), and a boundary vertex's fan is open")


# ============================================================ reporting
def _jsonable(value):
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, dict):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (np.integer,)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return v
    return value


def _neighbourhood(mesh, element):
    """Vertices and faces around an element of a large mesh: (vertex ids, (k, 3) faces in those ids)."""
    if element is None:
        return None
    if element["kind"] == "face":
        seeds = element["vertices"]
    elif element["kind"] == "vertex":
        seeds = [element["index"]]
    else:
        seeds = list(dict.fromkeys(element["index"]))
    faces = sorted({f for v in seeds for f in mesh.adjacent_faces(v)})
    fv = mesh.fv_indices()[faces]
    ids = np.unique(fv)
    return ids, np.searchsorted(ids, fv)


def counterexample(question, case, failure, mesh):
    """The JSON-ready counterexample of a failure on ``case``."""
    out = {"mesh": case.path or case.source, "description": describe_mesh(mesh, case.source),
           "function": failure.function, "call": question.call_text(failure.function)}
    if case.n_faces <= FULL_MESH_FACES:
        out["vertices"] = _jsonable(case.vertices)
        out["faces"] = _jsonable(case.faces)
        out["inputs"] = _jsonable(case.inputs)
    else:
        out["inputs"] = {k: (_jsonable(v) if np.ndim(v) == 0 else f"array of shape {np.shape(v)}")
                         for k, v in case.inputs.items()}
    out["element"] = out["expected"] = out["actual"] = None
    if failure.diff is not None:
        d = failure.diff
        element = describe_element(d.kind, d.index, mesh)
        out["element"] = element
        out["expected"], out["actual"] = _jsonable(d.expected), _jsonable(d.actual)
        out["differing"] = f"{d.n_differ} of {d.n_total} {_unit(d.kind)} differ"
        if case.n_faces > FULL_MESH_FACES:
            ids, faces = _neighbourhood(mesh, element)
            out["vertices"] = _jsonable(mesh.positions[ids])
            out["faces"] = _jsonable(faces)
            out["vertex_ids"] = _jsonable(ids)
            out["note"] = ("vertices and faces are the faces around the element; vertex_ids gives their ids in "
                           "the mesh, which the element refers to")
    if failure.error is not None:
        out["error"] = failure.error.traceback_lines[-1] if failure.error.traceback_lines else failure.message
    if case.n_faces <= FULL_MESH_FACES:
        out["reproduce"] = reproduce_code(question, case, failure.function)
    return out


def _unit(kind):
    return {"face": "faces", "facevec": "faces", "vertex": "vertices", "matrix": "entries"}[kind]


def reproduce_code(question, case, function) -> str:
    """Python lines that rebuild the counterexample and call the student's function on it."""
    def arr(a, dtype=None):
        a = np.asarray(a)
        body = repr(a.astype(int).tolist() if dtype == "int" else a.astype(float).tolist())
        return f"np.array({body})"

    lines = ["import numpy as np", "import halfedge as he", "import practical", "",
             f"mesh = he.SurfaceMesh({arr(case.vertices)},", f"                       {arr(case.faces, 'int')})"]
    names = []
    for key, value in case.inputs.items():
        if np.ndim(value) == 0:
            lines.append(f"{key} = {np.asarray(value).item()!r}")
        else:
            lines.append(f"{key} = {arr(value, 'int' if np.asarray(value).dtype.kind in 'iu' else None)}")
        names.append(key)
    if question.id == "Q2":
        lines.append(f"print([practical.{function}(mesh, f) for f in range(mesh.n_faces)])")
    else:
        lines.append(f"print(practical.{function}(mesh{''.join(', ' + n for n in names)}))")
    return "\n".join(lines)


def _failure_message(question, failure, mesh, case):
    where = describe_mesh(mesh, case.source)
    if failure.kind == "value":
        d = failure.diff
        element = describe_element(d.kind, d.index, mesh)["text"]
        if d.nonfinite:
            return (f"{failure.function} returned {d.actual if np.ndim(d.actual) == 0 else d.actual} at {element} "
                    f"(not a finite number) on {where}")
        return (f"{failure.function} differs from the reference at {element} ({d.n_differ} of {d.n_total} "
                f"{_unit(d.kind)} differ) on {where}")
    return f"{failure.message} on {where}"


class _Reporter:
    """The child's messages to the parent: the case being checked (for a crash), then the result."""

    current = None

    def __init__(self, conn):
        self.conn = conn
        self.last = None

    def case(self, case):
        summary = {"source": case.source, "n_vertices": len(case.vertices), "n_faces": case.n_faces}
        if case.n_faces <= FULL_MESH_FACES:
            summary["vertices"] = _jsonable(case.vertices)
            summary["faces"] = _jsonable(case.faces)
        if summary != self.last:
            self.last = summary
            self.conn.send(("case", summary))


def _result(question, status, **fields):
    out = {"question": question.id, "title": question.title,
           "functions": {f: None for f, _, _ in question.functions}, "status": status,
           "counterexample": None, "hint": None, "message": None, "traceback": [], "inherited_from": [],
           "mistake": None, "phase": None, "search": None}
    out.update(fields)
    return out


def check_question(question, student, seed, examples, real_meshes):
    """The result of one question (runs in the child process)."""
    functions = [f for f, _, _ in question.functions]
    status = {}
    probe = tetrahedron_case(question, seed)
    _Reporter.current.case(probe)
    for function in functions:
        try:
            student.output(question, function, probe.mesh(), probe.inputs)
            status[function] = "started"
        except StudentError as exc:
            status[function] = "not started" if exc.not_started else "started"
        except OutputError:
            status[function] = "started"
    todo = [f for f in functions if status[f] == "started"]
    if not todo:
        return _result(question, "not started", functions=status,
                       message=f"not started: {', '.join(functions)} raise{'s' if len(functions) == 1 else ''} "
                               "NotImplementedError")
    case, tried, complete = search(question, student, todo, seed, examples, student.start, student.limit)
    phase = "random meshes"
    searched = {"examples": tried}
    if not complete:
        searched["note"] = (f"the time limit ({student.limit:g} s) allowed {tried} of {examples} random cases"
                            + (" and part of the shrinking" if case is not None else ""))
    failure = evaluate(question, student, case, todo) if case is not None else None
    if case is not None and failure is None:          # pragma: no cover - a flaky student function
        return _result(question, "fail", functions={**status, **{f: "fail" for f in todo}},
                       message="the functions give different results on the same input (random or "
                               "order-dependent state?)", phase=phase, search=searched)
    if failure is None:
        searched["meshes"] = []
        for path, mesh in real_meshes():
            searched["meshes"].append(path.name)
            case = Case(mesh.positions, mesh.fv_indices(),
                        question.make_inputs(mesh, np.random.default_rng(seed)), source=path.name, path=str(path))
            _Reporter.current.case(case)
            failure = evaluate(question, student, case, todo)
            if failure is not None:
                phase = path.name
                break
    if failure is None:
        final = {**status, **{f: "pass" for f in todo}}
        missing = [f for f in functions if status[f] == "not started"]
        if missing:
            return _result(question, "fail", functions=final, search=searched,
                           message=f"{', '.join(todo)} pass{'es' if len(todo) == 1 else ''}; "
                                   f"{', '.join(missing)} not started yet")
        return _result(question, "pass", functions=final, search=searched)
    mesh = case.mesh()
    final = {f: ("not started" if status[f] == "not started" else "pass") for f in functions}
    final[failure.function] = "fail"
    fields = {"functions": final, "phase": phase, "search": searched,
              "message": _failure_message(question, failure, mesh, case),
              "counterexample": counterexample(question, case, failure, mesh)}
    if failure.error is not None:
        fields["traceback"] = failure.error.traceback_lines
        raised_in = failure.error.raised_in
        if (failure.error.exc_type == "NotImplementedError" and raised_in in BLOCK_QUESTION
                and raised_in != failure.function):          # calls an earlier function not written yet
            fields["inherited_from"] = [BLOCK_QUESTION[raised_in]]
        elif failure.error.exc_type not in (None, "NotImplementedError"):
            at_fault = None
            try:                   # the innermost earlier function that raises on its own inputs is at fault
                for name in failure.error.callers:
                    if BLOCK_QUESTION[name] == question.id:
                        break
                    if upstream_raises(name, student, case, seed):
                        at_fault = name
                        break
            except Hang:           # the failure stands; only its explanation ran out of time
                pass
            if at_fault is not None:
                upstream = BLOCK_QUESTION[at_fault]
                fields["inherited_from"] = [upstream]
                fields["mistake"] = "inherited"
                fields["hint"] = (f"inherited from {upstream}: your {at_fault}, called by {failure.function}, "
                                  f"raised {failure.error.exc_type} on this mesh; fix {upstream} first")
        if (failure.error.not_started is False and failure.error.exc_type not in (None, "NotImplementedError")
                and fields.get("mistake") is None):
            fields["mistake"], fields["hint"] = _error_hint(question, failure.function, student, case, seed)
    elif failure.kind == "value":
        try:
            inherited = inherited_from(question, failure.function, student, case, failure)
            if inherited:
                qs, blocks = inherited
                fields["inherited_from"] = qs
                fields["mistake"] = "inherited"
                fields["hint"] = (f"inherited from {', '.join(qs)}: {failure.function} gives what the reference "
                                  f"computes with your {', '.join(blocks)}; fix {', '.join(qs)} first")
            else:
                fields["mistake"], fields["hint"] = recognise(question, failure.function, student, case, failure,
                                                              seed)
        except Hang:            # the failure stands; only its explanation ran out of time
            searched["note"] = (f"the time limit ({student.limit:g} s) ran out while the checker looked for the "
                                "cause (your earlier functions on this mesh, the probe meshes)")
    return _result(question, "fail", **fields)


def _real_meshes(paths):
    """Generator of (path-like, mesh): the given mesh files, else three generated shapes."""
    import halfedge as he
    from halfedge import shapes

    def generate():
        if paths:
            for p in paths:
                mesh = he.read_mesh(p)
                if not mesh.is_triangle_mesh():
                    mesh = mesh.triangulated()
                yield Path(p), mesh
        else:
            yield Path("icosphere(2)"), shapes.icosphere(2)
            yield Path("disk(4)"), shapes.disk(4)
            yield Path("torus(24, 12)"), shapes.torus(24, 12)
    return generate


def _child_main(conn, qid, practical, seed, examples, timeout, mesh_paths, output_path):
    """Entry point of the child process of one question."""
    fd = os.open(output_path, os.O_WRONLY | os.O_TRUNC)
    os.dup2(fd, 1)
    os.dup2(fd, 2)
    os.close(fd)
    devnull = os.open(os.devnull, os.O_RDONLY)
    os.dup2(devnull, 0)
    sys.stdin = open(os.devnull)
    # new Python streams on fds 1 and 2: the parent's may be anything (a test runner's capture, a pipe)
    sys.stdout = open(1, "w", buffering=1, closefd=False, errors="replace")
    sys.stderr = open(2, "w", buffering=1, closefd=False, errors="replace")
    faulthandler.enable(file=sys.stderr)      # a crash leaves its Python stack in the output: see _crash_frames
    sys.dont_write_bytecode = True            # leave no __pycache__ in the student's folder
    warnings.simplefilter("ignore")
    question = QUESTIONS[qid]
    reporter = _Reporter(conn)
    _Reporter.current = reporter
    start = time.monotonic()
    student = Student(practical, start + timeout, timeout)
    try:
        try:
            student.load()
        except StudentError as exc:
            result = _result(question, "fail", message=exc.message, traceback=exc.traceback_lines, phase="import")
        else:
            result = check_question(question, student, seed, examples, _real_meshes(mesh_paths))
    except Hang as hang:
        where = reporter.last
        on = f" on {where['source']} ({where['n_vertices']} vertices, {where['n_faces']} faces)" if where else ""
        result = _result(question, "fail", traceback=hang.traceback_lines, phase="time limit",
                         message=f"{hang.function} did not return within the time limit of {timeout:g} s{on}: "
                                 "an infinite loop, or far too slow",
                         counterexample=_timeout_counterexample(where, hang.function))
    except BaseException as exc:     # the checker's own error: say so; its traceback apart from the student's
        result = _result(question, "fail", phase="internal",
                         message=f"internal error of the checker (please report it): {type(exc).__name__}: {exc}",
                         internal_traceback=traceback.format_exc().splitlines())
    sys.stdout.flush()
    sys.stderr.flush()
    conn.send(("result", _jsonable(result)))
    conn.close()


def _timeout_counterexample(where, function):
    if not where:
        return None
    out = {"mesh": where["source"], "function": function, "element": None, "expected": None, "actual": None}
    if "vertices" in where:
        out["vertices"], out["faces"] = where["vertices"], where["faces"]
    return out


# ============================================================ the parent
def _preload():
    """Import what every child needs once, before forking (a second or more per child otherwise)."""
    import hypothesis  # noqa: F401
    import scipy.spatial  # noqa: F401

    import halfedge.testing.strategies  # noqa: F401
    from halfedge import solvers  # noqa: F401
    _mesh_strategy()


def _context():
    methods = multiprocessing.get_all_start_methods()
    return multiprocessing.get_context("fork" if "fork" in methods else "spawn")


def _signal_name(code):
    try:
        return signal.Signals(-code).name
    except (ValueError, AttributeError):
        return f"signal {-code}"


_FAULT_FRAME = re.compile(r'^\s*File "(?P<file>.+)", line (?P<line>\d+) in (?P<name>\S+)')


def _crash_frames(output: str, directory: Path):
    """Split a crashed child's output into (the student's own output, traceback lines of the student's frames)."""
    start = output.find("Fatal Python error:")
    if start < 0:
        return output, []
    frames = []
    for line in output[start:].splitlines():
        m = _FAULT_FRAME.match(line)
        if m and _inside(m["file"], directory):
            frames.append((m["file"], int(m["line"]), m["name"]))
    lines = []
    if frames:
        lines.append("Traceback (your code only, most recent call last):")
        for file, number, name in reversed(frames):          # faulthandler lists the most recent first
            lines.append(f'  File "{_relative(file, directory)}", line {number}, in {name}')
            code = linecache.getline(file, number).strip()
            if code:
                lines.append(f"    {code}")
    return output[:start], lines


def _read_output(path):
    try:
        return Path(path).read_text(errors="replace")
    except OSError:
        return ""


def _truncated(text):
    if len(text) > _OUTPUT_LIMIT:
        text = text[:_OUTPUT_LIMIT] + f"\n... ({len(text) - _OUTPUT_LIMIT} more characters)"
    return text


def _run_question(ctx, qid, practical, seed, examples, timeout, mesh_paths):
    question = QUESTIONS[qid]
    with tempfile.NamedTemporaryFile("w", prefix=f"halfedge-exercise-{qid}-", suffix=".txt", delete=False) as tmp:
        output_path = tmp.name
    receive, send = ctx.Pipe(duplex=False)
    sys.stdout.flush()
    sys.stderr.flush()
    process = ctx.Process(target=_child_main, daemon=True,
                          args=(send, qid, str(practical), seed, examples, timeout, mesh_paths, output_path))
    start = time.monotonic()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)    # fork() in a process with threads (3.12+)
        process.start()
    send.close()
    deadline = start + timeout + KILL_GRACE
    result, last, timed_out = None, None, False
    try:
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                timed_out = True
                break
            if receive.poll(min(remaining, 0.25)):
                try:
                    message = receive.recv()
                except (EOFError, OSError):
                    break
                if message[0] == "case":
                    last = message[1]
                else:
                    result = message[1]
                    break
            elif not process.is_alive() and not receive.poll(0):
                break
    finally:
        process.join(timeout=2.0 if result is not None else 0.1)
        if process.is_alive():
            process.kill()
            process.join()
        receive.close()
    seconds = time.monotonic() - start
    if result is None:
        on = f" on {last['source']} ({last['n_vertices']} vertices, {last['n_faces']} faces)" if last else ""
        if timed_out:
            message = (f"did not finish within the time limit of {timeout:g} s{on} and was stopped "
                       "(stuck outside Python code: a huge computation?)")
        else:
            code = process.exitcode
            why = f"killed by {_signal_name(code)}" if code is not None and code < 0 else f"exit status {code}"
            message = f"the process running your code died ({why}){on}"
        ce = _timeout_counterexample(last, ", ".join(f for f, _, _ in question.functions))
        result = _jsonable(_result(question, "fail", message=message, counterexample=ce,
                                   phase="time limit" if timed_out else "crash"))
    result["seconds"] = round(seconds, 3)
    output = _read_output(output_path)
    if result.get("phase") == "crash":
        output, frames = _crash_frames(output, Path(practical).parent)
        result["traceback"] = frames
    with contextlib.suppress(OSError):
        os.unlink(output_path)
    output = _truncated(output)
    if output.strip():
        result["output"] = output
    return result


def check_exercise(directory, questions=None, *, seed=0, examples=DEFAULT_EXAMPLES, timeout=DEFAULT_TIMEOUT,
                   meshes=None, progress=None):
    """Check ``directory/practical.py`` question by question; returns one result dict per question.

    Parameters
    ----------
    directory : path
        The student's folder (``halfedge exercise new`` made it), holding
        ``practical.py`` and optionally ``meshes/`` with OBJ / OFF / PLY files.
    questions : sequence of str, optional
        Question ids (``"Q3"``, ``"3"``, ``"Q9"`` = ``"Q10"``) or function
        names; default all, in the practical's order.
    seed : int
        Seed of hypothesis's search (and of the inputs on the real meshes):
        the same seed gives the same counterexamples.
    examples : int
        Random cases hypothesis tries per question before shrinking (>= 1).
    timeout : float
        Seconds allowed per question (the whole check of it, student code
        and checker); a student function still running then is interrupted
        and reported.
    meshes : sequence of path, optional
        Real meshes checked after the random ones; default the files of
        ``directory/meshes``, or generated shapes when there are none.
    progress : callable, optional
        ``progress(question_id, result_or_None)``, called before (None) and
        after each question.

    Returns
    -------
    list of dict
        ``{"question", "title", "status": "pass" | "fail" | "not started",
        "functions", "counterexample", "hint", "message", "traceback",
        "inherited_from", "mistake", "phase", "seconds"[, "output"]}``; see
        docs/teaching.md.

    Examples
    --------
    >>> import tempfile, halfedge.exercise as ex
    >>> folder = tempfile.mkdtemp()
    >>> _ = ex.new_exercise(folder)
    >>> [r["status"] for r in ex.check_exercise(folder, ["Q3"], examples=5)]
    ['not started']
    """
    directory = Path(directory)
    practical = directory / "practical.py"
    if not practical.is_file():
        raise FileNotFoundError(f"{practical} not found: make the folder with `halfedge exercise new {directory}`")
    ids = list(dict.fromkeys(find_question(q) for q in questions)) if questions else list(QUESTIONS)
    if int(examples) < 1:
        raise ValueError(f"examples must be at least 1, got {examples}")
    if not (timeout > 0):
        raise ValueError(f"timeout must be positive, got {timeout}")
    if meshes is None:
        folder = directory / "meshes"
        meshes = sorted(p for p in folder.iterdir() if p.suffix.lower() in MESH_SUFFIXES) if folder.is_dir() else []
    mesh_paths = [str(Path(p).resolve()) for p in meshes]
    ctx = _context()
    if ctx.get_start_method() == "fork":
        _preload()
    results = []
    for qid in ids:
        if progress:
            progress(qid, None)
        result = _run_question(ctx, qid, practical.resolve(), int(seed), int(examples), float(timeout), mesh_paths)
        results.append(result)
        if progress:
            progress(qid, result)
    return results


def exit_status(results) -> int:
    """0 when at least one question is implemented and every implemented one passes, else 1.

    >>> exit_status([{"status": "pass"}, {"status": "not started"}]), exit_status([{"status": "not started"}])
    (0, 1)
    """
    implemented = [r for r in results if r["status"] != "not started"]
    return 0 if implemented and all(r["status"] == "pass" for r in implemented) else 1
