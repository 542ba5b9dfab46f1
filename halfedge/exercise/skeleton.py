"""``new_exercise``: the student's folder, with ``practical.py`` made from the model answer's docstrings.

The skeleton is generated from :mod:`halfedge.exercise.solution`: each
student function keeps its signature and docstring, and its body becomes
``raise NotImplementedError("Q3: see the practical, section ...")``; the
model answer's private helpers are left out. So the docstrings the student
reads are the ones the tests run as doctests on the model answer.
"""

from __future__ import annotations

import ast
import shutil
from pathlib import Path

from .questions import BLOCK_QUESTION, QUESTIONS

__all__ = ["skeleton_source", "solution_source", "student_readme", "new_exercise", "STUDENT_FUNCTIONS"]

_HERE = Path(__file__).resolve().parent

#: The functions of ``practical.py``, in the practical's order.
STUDENT_FUNCTIONS = tuple(f for q in QUESTIONS.values() for f, _, _ in q.functions)
#: Helpers of the model answer given to the student as they are.
GIVEN_HELPERS = ("cross",)

_HEADER = '''\
"""My answers to the CGDI practical "Discrete Differential Operators on Meshes and Dirichlet Problems".

Write each function below (replace its ``raise NotImplementedError`` line),
then check your work from this folder:

    halfedge exercise check .                  # every question
    halfedge exercise check . --question Q3    # one question
    python -m doctest -v practical.py          # the examples of the docstrings

The checker compares your functions with pyhalfedge's reference on random
small meshes and, where one differs, shows the smallest mesh on which it
does (see README.md). Later questions may call your earlier functions.

The mesh (a halfedge.SurfaceMesh; conventions in pyhalfedge's
docs/conventions.md):

* ``mesh.positions``: (V, 3) array; ``mesh.n_vertices``, ``mesh.n_faces``,
  ``mesh.n_edges``; ``mesh.fv_indices()``: (F, 3) vertex ids of the faces.
* Faces are counter-clockwise around the outward normal.
  ``mesh.face_vertices(f)`` gives face f's vertices in that order,
  ``mesh.face_halfedges(f)`` its halfedges.
* A halfedge ``h`` goes from ``mesh.tail(h)`` to ``mesh.tip(h)`` and has the
  face ``mesh.face(h)`` on its left (-1 for a boundary halfedge);
  ``mesh.next(h)``, ``mesh.twin(h)``; ``mesh.edge_vertices(e)``.
* ``mesh.outgoing_halfedges(i)`` turns counter-clockwise around vertex i
  (``mesh.adjacent_vertices(i)``, ``mesh.adjacent_faces(i)`` likewise). For an
  outgoing ``h = i -> j`` with face ``t = mesh.face(h)``, the face is
  ``(i, j, k)`` with ``k = mesh.tip(mesh.next(h))``, and ``mesh.next(h)`` is
  ``j -> k``: the practical's ``e_jk``, the edge opposite ``i``.
* ``mesh.boundary_vertex_mask()``: (V,) bool; ``mesh.is_boundary_vertex(i)``.
"""
'''


def solution_source() -> str:
    """The model answer's source (``halfedge/exercise/solution.py``)."""
    return (_HERE / "solution.py").read_text()


def skeleton_source() -> str:
    """The text of the student's ``practical.py``: signatures and docstrings, bodies ``raise NotImplementedError``.

    >>> text = skeleton_source()
    >>> 'def gradient(mesh, u):' in text, text.count("raise NotImplementedError(")
    (True, 10)
    """
    source = solution_source()
    lines = source.splitlines()
    tree = ast.parse(source)
    imports, helpers, functions = [], [], []
    for node in tree.body:
        if isinstance(node, (ast.Import, ast.ImportFrom)):
            imports.append("\n".join(lines[node.lineno - 1:node.end_lineno]))
        elif isinstance(node, ast.FunctionDef) and node.name in GIVEN_HELPERS:
            helpers.append("\n".join(lines[node.lineno - 1:node.end_lineno]))
        elif isinstance(node, ast.FunctionDef) and node.name in STUDENT_FUNCTIONS:
            doc = node.body[0]
            if not (isinstance(doc, ast.Expr) and isinstance(doc.value, ast.Constant)):
                raise RuntimeError(f"solution.{node.name} has no docstring")
            head = "\n".join(lines[node.lineno - 1:doc.end_lineno])
            qid = BLOCK_QUESTION[node.name]
            section = QUESTIONS[qid].section
            functions.append(f'{head}\n    raise NotImplementedError("{qid}: see the practical, section {section}")')
    blocks = ["\n".join(imports)] + helpers
    current = None
    for text in functions:
        name = text.split("(", 1)[0].split()[-1]
        label = {"Q10": "Q9-Q10"}.get(BLOCK_QUESTION[name], BLOCK_QUESTION[name])
        if label != current:
            text = "# " + "-" * 66 + f" {label}\n" + text
            current = label
        blocks.append(text)
    return _HEADER + "\n" + "\n\n\n".join(blocks) + "\n"


def student_readme() -> str:
    """The student's ``README.md``: how to run the checker and read a counterexample.

    It ships as package data (``halfedge/exercise/student_readme.md``), so a
    non-editable install writes it too.

    Returns
    -------
    str
        Markdown text.

    Examples
    --------
    >>> "halfedge exercise check" in student_readme()
    True
    """
    return (_HERE / "student_readme.md").read_text()


def new_exercise(directory, meshes=(), *, solution=False, force=False) -> list:
    """Write a student folder: ``practical.py`` (the skeleton), ``README.md`` and ``meshes/``.

    Parameters
    ----------
    directory : path
        Created if needed.
    meshes : sequence of path
        Mesh files (OBJ, OFF, PLY) copied to ``directory/meshes/``: the
        checker tests on them after the random meshes.
    solution : bool
        Write the model answer instead of the skeleton (for teachers).
    force : bool
        Overwrite an existing ``practical.py`` (else FileExistsError).

    Returns
    -------
    list of Path
        The files written.

    Examples
    --------
    >>> import tempfile
    >>> folder = tempfile.mkdtemp()
    >>> [p.name for p in new_exercise(folder)]
    ['practical.py', 'README.md']
    """
    import halfedge as he

    from .checker import MESH_SUFFIXES

    directory = Path(directory)
    practical = directory / "practical.py"
    if practical.exists() and not force:
        raise FileExistsError(f"{practical} exists: it may hold a student's work; pass --force (force=True) "
                              "to overwrite it")
    sources = []
    for m in meshes:
        path = Path(m)
        if path.suffix.lower() not in MESH_SUFFIXES:
            raise ValueError(f"--mesh {path}: the checker reads {', '.join(MESH_SUFFIXES)} files")
        he.read_mesh(path)                     # a clear error now rather than in every check
        sources.append(path)
    directory.mkdir(parents=True, exist_ok=True)
    practical.write_text(solution_source() if solution else skeleton_source())
    readme = directory / "README.md"
    readme.write_text(student_readme())
    written = [practical, readme]
    if sources:
        (directory / "meshes").mkdir(exist_ok=True)
        for path in sources:
            target = directory / "meshes" / path.name
            shutil.copyfile(path, target)
            written.append(target)
    return written
