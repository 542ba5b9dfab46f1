"""Exercise mode: the practical as student exercises, and a checker that shrinks counterexamples.

>>> import tempfile
>>> import halfedge.exercise as ex
>>> folder = tempfile.mkdtemp()
>>> _ = ex.new_exercise(folder)                  # practical.py: skeletons raising NotImplementedError
>>> results = ex.check_exercise(folder, ["Q2"], examples=5)
>>> results[0]["status"], ex.exit_status(results)
('not started', 1)

Modules
-------
:mod:`~halfedge.exercise.solution`
    the model answer (circulation code); its docstrings are the skeleton's.
:mod:`~halfedge.exercise.skeleton`
    :func:`new_exercise`, :func:`skeleton_source`.
:mod:`~halfedge.exercise.questions`
    per question: inputs, references (:mod:`halfedge.operators`,
    :mod:`halfedge.solvers`), pipelines of building blocks, known mistakes.
:mod:`~halfedge.exercise.compare`
    shapes, tolerance, the first differing element, simple relations.
:mod:`~halfedge.exercise.checker`
    :func:`check_exercise`: one child process per question, hypothesis
    search and shrinking, inheritance and hints.

The command is ``halfedge exercise new DIR`` / ``halfedge exercise check
DIR``; docs/teaching.md explains it for teachers.
"""

from .checker import DEFAULT_EXAMPLES, DEFAULT_TIMEOUT, check_exercise, exit_status
from .questions import QUESTIONS, find_question, question_ids
from .skeleton import STUDENT_FUNCTIONS, new_exercise, skeleton_source

__all__ = [
    "check_exercise",
    "exit_status",
    "new_exercise",
    "skeleton_source",
    "QUESTIONS",
    "STUDENT_FUNCTIONS",
    "question_ids",
    "find_question",
    "DEFAULT_EXAMPLES",
    "DEFAULT_TIMEOUT",
]
