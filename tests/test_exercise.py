"""Exercise mode: ``halfedge exercise new`` / ``check`` and the checker behind them.

The planted mistakes are each one edit of the model answer
(``halfedge/exercise/solution.py``, itself checked to pass): the checker
must fail the right question, on a counterexample of at most 8 faces, and
recognise the mistake. Small ``examples`` keep this file at about a minute:
the planted mistakes show on the first random cases, and shrinking takes
them to one to three triangles.
"""

from __future__ import annotations

import doctest
import inspect
import io
import json
import subprocess
import sys
import time
from contextlib import redirect_stdout
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from scipy import sparse as sp

from conftest import require_data, require_package, require_renderer

import halfedge as he
import halfedge.exercise as ex
import halfedge.operators as ops
from halfedge import shapes, solvers
from halfedge.exercise import checker, compare, questions, solution
from halfedge.exercise.skeleton import STUDENT_FUNCTIONS, skeleton_source, solution_source
from halfedge.testing import meshes

EXAMPLES = 10

OPERATORS_SOLUTION = '''\
"""A correct practical.py written with the library's own operators and solvers."""
import numpy as np
import halfedge.operators as ops
from halfedge import solvers


def face_area(mesh, f):
    return ops.face_areas(mesh)[f]


def face_normal(mesh, f):
    return ops.face_normals(mesh)[f]


def gradient(mesh, u):
    return ops.gradient(mesh, u)


def divergence(mesh, X):
    return ops.divergence(mesh, X)


def curl(mesh, X):
    return ops.curl(mesh, X)


def cotan_laplacian(mesh):
    return ops.cotan_laplacian(mesh)


def mass_matrix(mesh):
    return ops.mass_matrix(mesh)


def solve_laplace(mesh, fixed, values):
    return solvers.solve_laplace(mesh, fixed, values)


def heat(mesh, source, t):
    u0 = np.zeros(mesh.n_vertices)
    u0[source] = 1.0
    return solvers.heat_diffusion(mesh, u0, t)


def geodesic_distance(mesh, source, t_coef=1.0):
    d = solvers.HeatGeodesics(mesh, t_coef=t_coef, intrinsic_delaunay=False).distance(source)
    return d - d.min()          # the paper's shift, min d = 0: accepted as well
'''


def cli(*args, cwd=None, timeout=300):
    """Run the installed ``halfedge`` command of this Python environment."""
    return subprocess.run([sys.executable, "-m", "halfedge.apps.cli", *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, cwd=cwd)


def write_student(folder: Path, source: str) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "practical.py").write_text(source)
    return folder


def planted(folder: Path, edits) -> Path:
    """The model answer with each (old, new) edit made; every ``old`` occurs exactly once."""
    source = solution_source()
    for old, new in edits:
        assert source.count(old) == 1, f"the model answer has {source.count(old)} copies of {old!r}"
        source = source.replace(old, new)
    return write_student(folder, source)


def check(folder, questions=None, **kwargs):
    kwargs.setdefault("examples", EXAMPLES)
    return {r["question"]: r for r in ex.check_exercise(folder, questions, **kwargs)}


# ============================================================ the Must show items
def test_new_then_check_json_reports_every_question_not_started(tmp_path):
    folder = tmp_path / "student"
    made = cli("exercise", "new", folder)
    assert made.returncode == 0, made.stderr
    assert (folder / "practical.py").is_file() and (folder / "README.md").is_file()
    run = cli("exercise", "check", folder, "--json")
    assert run.returncode == 1, run.stderr
    results = json.loads(run.stdout)
    assert [r["question"] for r in results] == ["Q2", "Q3", "Q4", "Q5", "Q6", "Q7", "Q8", "Q10"]
    for r in results:
        assert r["status"] == "not started"
        assert r["counterexample"] is None and r["hint"] is None
        assert set(r) >= {"question", "status", "counterexample", "hint", "seconds"}


def test_model_answer_passes_every_question(tmp_path):
    folder = tmp_path / "key"
    ex.new_exercise(folder, solution=True)
    results = ex.check_exercise(folder, examples=EXAMPLES)
    assert [r["status"] for r in results] == ["pass"] * 8, [r["message"] for r in results]
    assert ex.exit_status(results) == 0
    assert all(r["search"]["examples"] == EXAMPLES for r in results)
    assert all(r["search"]["meshes"] == ["icosphere(2)", "disk(4)", "torus(24, 12)"] for r in results)


def test_operators_solution_passes_on_the_practicals_meshes(tmp_path):
    """A practical.py of halfedge.operators calls passes, through the command, on spot and bunnyhead too."""
    folder = tmp_path / "ops"
    made = cli("exercise", "new", folder, "--mesh", require_data("spot.obj"), require_data("bunnyhead.obj"))
    assert made.returncode == 0, made.stderr
    assert sorted(p.name for p in (folder / "meshes").iterdir()) == ["bunnyhead.obj", "spot.obj"]
    (folder / "practical.py").write_text(OPERATORS_SOLUTION)
    run = cli("exercise", "check", folder, "--json", "--examples", EXAMPLES)
    assert run.returncode == 0, run.stdout + run.stderr
    results = json.loads(run.stdout)
    assert [r["status"] for r in results] == ["pass"] * 8
    assert all(r["search"]["meshes"] == ["bunnyhead.obj", "spot.obj"] for r in results)


# (id, question, edits of the model answer, recognised mistake, words of the hint)
MISTAKES = [
    ("sign flipped", "Q4", [("div[i] -= X[t] @", "div[i] += X[t] @")], "sign", "the minus"),
    ("factor 2", "Q3", [("cross(n, e_jk) / (2 * a)", "cross(n, e_jk) / a")], "factor:2", "twice the area"),
    ("factor 1/2", "Q4", [("div[i] -= X[t] @ cross(face_normal(mesh, t), e_jk)",
                           "div[i] -= X[t] @ cross(face_normal(mesh, t), e_jk) / 2")], "factor:0.5", "weak"),
    ("boundary edge counted twice", "Q6",
     [("w = (_cotan(mesh, h) + _cotan(mesh, mesh.twin(h))) / 2",
       "w = (_cotan(mesh, h) + _cotan(mesh, mesh.twin(h))) / (1 if mesh.is_boundary_edge(mesh.edge(h)) else 2)")],
     "boundary_edge_twice", "counted twice"),
    ("clockwise orientation", "Q2", [("N = cross(x[j] - x[i], x[k] - x[i])", "N = cross(x[k] - x[i], x[j] - x[i])")],
     "sign", "clockwise"),
    ("Voronoi instead of barycentric mass", "Q6",
     [("    areas = np.zeros(mesh.n_vertices)\n",
       "    import halfedge.operators as ops\n    return ops.mass_matrix(mesh, 'voronoi')\n")], "voronoi", "barycentric"),
    ("t not scaled by h^2", "Q10", [("t = t_coef * np.mean(lengths) ** 2", "t = t_coef")], "t_not_scaled", "h^2"),
    ("heat right-hand side without M", "Q8", [("(M + t * L).tocsc(), M @ u0)", "(M + t * L).tocsc(), u0)")],
     "rhs_without_mass", "M u0"),
    ("Dirichlet values not moved to the right-hand side", "Q7",
     [("b = -L[free][:, fixed] @ u[fixed]", "b = np.zeros(free.size)")], "no_lift", "right-hand side"),
    ("X not normalised", "Q10", [("X = np.divide(-g, norm, out=np.zeros_like(g), where=norm > 0)", "X = -g")],
     "x_not_normalized", "normalise"),
    ("curl along the clockwise edge", "Q5",
     [("c[i] += X[t] @ (x[mesh.tip(n)] - x[mesh.tail(n)])", "c[i] += X[t] @ (x[mesh.tail(n)] - x[mesh.tip(n)])")],
     "sign", "clockwise"),
    ("libigl's sign of L", "Q6", [("vals.append(-w)", "vals.append(w)"), ("vals.append(diagonal)", "vals.append(-diagonal)")],
     "sign", "positive semi-definite"),
    ("cotan weights not halved", "Q6",
     [("w = (_cotan(mesh, h) + _cotan(mesh, mesh.twin(h))) / 2", "w = _cotan(mesh, h) + _cotan(mesh, mesh.twin(h))")],
     "factor:2", "the 1/2 is missing"),
    ("whole face areas in M", "Q6", [("for t in mesh.adjacent_faces(i)) / 3", "for t in mesh.adjacent_faces(i))")],
     "factor:3", "a third"),
    ("distance not shifted", "Q10", [("    return phi - phi[source]\n", "    return phi + 1.0\n")], "offset",
     "phi[source]"),
    ("h over the faces' edges", "Q10",
     [("for a, b in (mesh.edge_vertices(e) for e in range(mesh.n_edges))]",
       "for tri in mesh.fv_indices() for a, b in ((tri[0], tri[1]), (tri[1], tri[2]), (tri[2], tri[0]))]")],
     "h_over_face_edges", "twice"),
    ("boundary halfedge not skipped", "Q4",
     [("            if t == -1:\n                continue                          # the outgoing boundary halfedge "
       "has no face\n", "")], "boundary_error", "face(h) == -1"),
]


@pytest.mark.parametrize("name, qid, edits, mistake, words", MISTAKES, ids=[m[0] for m in MISTAKES])
def test_planted_mistake_fails_its_question_with_a_small_counterexample(tmp_path, name, qid, edits, mistake, words):
    folder = planted(tmp_path / "student", edits)
    result = check(folder, [qid])[qid]
    assert result["status"] == "fail", result["message"]
    ce = result["counterexample"]
    assert ce is not None and ce["mesh"] == "random mesh"
    assert 1 <= len(ce["faces"]) <= 8, f"{len(ce['faces'])} faces"
    assert len(ce["vertices"]) == int(np.max(ce["faces"])) + 1
    assert result["mistake"] == mistake, (result["mistake"], result["hint"])
    assert words in result["hint"]
    if mistake != "boundary_error":
        assert ce["element"] is not None and ce["expected"] != ce["actual"]
    assert result["inherited_from"] == []


def test_failures_downstream_of_a_wrong_function_are_inherited(tmp_path):
    """Clockwise normals: Q3 and Q4 use the student's face_normal, so their failures are Q2's."""
    folder = planted(tmp_path / "student", [MISTAKES[4][2][0]])
    results = check(folder, ["Q2", "Q3", "Q4", "Q5"])
    assert results["Q2"]["mistake"] == "sign"
    for q in ("Q3", "Q4"):
        assert results[q]["status"] == "fail"
        assert results[q]["inherited_from"] == ["Q2"] and results[q]["mistake"] == "inherited"
        assert "face_normal" in results[q]["hint"]
    assert results["Q5"]["status"] == "pass"          # the curl needs no normal


def test_heat_method_is_checked_with_the_students_own_functions(tmp_path):
    """Q10 with a sign-flipped divergence is inherited from Q4; with a gradient twice too long it passes
    (X = -grad u / |grad u| cancels the factor), since the student's Q10 composes their own functions."""
    flipped = check(planted(tmp_path / "div", [MISTAKES[0][2][0]]), ["Q10"])["Q10"]
    assert flipped["status"] == "fail" and flipped["inherited_from"] == ["Q4"]
    assert len(flipped["counterexample"]["faces"]) <= 8
    doubled = check(planted(tmp_path / "grad", [MISTAKES[1][2][0]]), ["Q3", "Q10"])
    assert doubled["Q3"]["status"] == "fail" and doubled["Q10"]["status"] == "pass"


def test_an_exception_in_an_earlier_function_is_inherited_only_when_that_function_is_at_fault(tmp_path):
    """Q10 calls the student's gradient, which raises on face 1: Q10's failure is Q3's, and its traceback
    shows both of the student's frames. A divergence passing face -1 to face_normal is Q4's own bug, and
    Q10's failure through it is Q4's."""
    folder = planted(tmp_path / "student", [
        ("        a, n = face_area(mesh, f), face_normal(mesh, f)\n",
         "        a, n = face_area(mesh, f), face_normal(mesh, f)\n        if f == 1:\n"
         "            raise ValueError('my bug in face ' + str(f))\n")])
    r = check(folder, ["Q10"])["Q10"]
    assert r["status"] == "fail" and r["inherited_from"] == ["Q3"] and r["mistake"] == "inherited"
    assert r["hint"].startswith("inherited from Q3: your gradient, called by geodesic_distance, raised ValueError")
    frames = [line for line in r["traceback"] if line.startswith('  File "practical.py"')]
    assert frames[0].endswith("in geodesic_distance") and frames[-1].endswith("in gradient")
    own = check(planted(tmp_path / "div", MISTAKES[-1][2]), ["Q4", "Q10"])
    assert own["Q4"]["inherited_from"] == [] and own["Q4"]["mistake"] == "boundary_error"
    assert own["Q10"]["inherited_from"] == ["Q4"] and "your divergence" in own["Q10"]["hint"]


def test_bad_student_code_gets_a_message_per_question_and_the_check_finishes(tmp_path, monkeypatch):
    """Raises, wrong shape, NaN, a Python loop forever, a hang where no signal gets in, a crash, no return."""
    monkeypatch.setattr(checker, "KILL_GRACE", 1.0)
    folder = planted(tmp_path / "student", [
        ('    x = mesh.positions\n    i, j, k = mesh.face_vertices(f)\n    return float(',
         '    print("area of face", f)\n    x = mesh.positions\n    i, j, k = mesh.face_vertices(f)\n    return float('),
        ("        a, n = face_area(mesh, f), face_normal(mesh, f)\n",
         "        a, n = face_area(mesh, f), face_normal(mesh, f)\n        if f == 1:\n"
         "            raise ValueError('my bug in face ' + str(f))\n"),
        ("            div[i] -= X[t] @ cross(face_normal(mesh, t), e_jk)\n    return div",
         "            div[i] -= X[t] @ cross(face_normal(mesh, t), e_jk)\n    return div[:, None]"),
        ("            c[i] += X[t] @ (x[mesh.tip(n)] - x[mesh.tail(n)])\n",
         "            c[i] += X[t] @ (x[mesh.tip(n)] - x[mesh.tail(n)])\n            while h >= 0:\n"
         "                h = h + 1 - 1\n"),
        ("    areas = np.zeros(mesh.n_vertices)\n",
         "    import signal\n    signal.pthread_sigmask(signal.SIG_BLOCK, [signal.SIGALRM])\n    while True:\n"
         "        pass\n"),
        ("        u[free] = spla.spsolve(A.tocsc(), b)\n    return u",
         "        u[free] = spla.spsolve(A.tocsc(), b)\n    u[free[:1]] = np.nan\n    return u"),
        ("    L, M = cotan_laplacian(mesh), mass_matrix(mesh)\n    u0 = np.zeros",
         "    import os, signal\n    os.kill(os.getpid(), signal.SIGSEGV)\n    L, M = cotan_laplacian(mesh), "
         "mass_matrix(mesh)\n    u0 = np.zeros"),
        ("    x = mesh.positions\n    lengths = [", "    return None\n    x = mesh.positions\n    lengths = ["),
    ])
    start = time.monotonic()
    results = check(folder, timeout=4.0)
    assert time.monotonic() - start < 60
    assert results["Q2"]["status"] == "pass" and "area of face" in results["Q2"]["output"]
    for r in results.values():
        text = "\n".join(r["traceback"])
        assert "halfedge/exercise" not in text and "checker.py" not in text and "hypothesis" not in text
    q3 = results["Q3"]
    assert q3["status"] == "fail" and "raised ValueError: my bug in face 1" in q3["message"]
    assert q3["traceback"][1].startswith('  File "practical.py", line ') and q3["traceback"][1].endswith("in gradient")
    assert q3["traceback"][-1] == "ValueError: my bug in face 1"
    assert 2 <= len(q3["counterexample"]["faces"]) <= 8          # a mesh with a face 1
    assert "returned shape (3, 1); expected (3,)" in results["Q4"]["message"]
    q5 = results["Q5"]
    assert "did not return within the time limit of 4 s" in q5["message"]
    assert q5["traceback"][-1].strip().startswith(("while h >= 0", "h = h + 1 - 1"))
    assert "stopped" in results["Q6"]["message"] and results["Q6"]["phase"] == "time limit"
    assert "returned nan at vertex" in results["Q7"]["message"]
    assert "died (killed by SIGSEGV)" in results["Q8"]["message"]
    assert results["Q8"]["traceback"][1].endswith("in heat") and "os.kill" in results["Q8"]["traceback"][2]
    assert "returned None (a missing return statement?)" in results["Q10"]["message"]
    assert ex.exit_status(list(results.values())) == 1


def test_unimportable_practical_and_sys_exit_are_reported(tmp_path):
    broken = write_student(tmp_path / "broken", solution_source().replace("def curl(mesh, X):", "def curl(mesh, X)"))
    r = check(broken, ["Q3"])["Q3"]
    assert r["status"] == "fail" and "cannot be imported: SyntaxError" in r["message"]
    assert any("practical.py" in line for line in r["traceback"])
    exits = planted(tmp_path / "exits", [("    return c\n", "    raise SystemExit(2)\n")])
    r = check(exits, ["Q5"])["Q5"]
    assert r["status"] == "fail" and "called sys.exit()" in r["message"]


def test_a_partly_written_question_fails_and_says_what_is_missing(tmp_path):
    source = solution_source().replace(
        "    areas = np.zeros(mesh.n_vertices)\n", "    raise NotImplementedError('Q6')\n")
    r = check(write_student(tmp_path / "half", source), ["Q6", "Q8"])
    assert r["Q6"]["status"] == "fail" and "mass_matrix not started" in r["Q6"]["message"]
    assert r["Q6"]["functions"] == {"cotan_laplacian": "pass", "mass_matrix": "not started"}
    assert r["Q8"]["status"] == "fail" and "which is not written yet (Q6 not started)" in r["Q8"]["message"]
    assert r["Q8"]["inherited_from"] == ["Q6"]


def test_same_seed_same_counterexample_and_it_reproduces(tmp_path):
    """Deterministic under --seed; the reproduce lines rebuild the mesh and give the actual value."""
    folder = planted(tmp_path / "student", [MISTAKES[3][2][0]])          # boundary edge twice
    first = check(folder, ["Q7"], seed=5)["Q7"]
    again = check(folder, ["Q7"], seed=5)["Q7"]
    assert first["status"] == "fail" and first["inherited_from"] == ["Q6"]
    for key in ("vertices", "faces", "inputs", "element", "expected", "actual"):
        assert first["counterexample"][key] == again["counterexample"][key]
    code = first["counterexample"]["reproduce"]
    sys.path.insert(0, str(folder))
    sys.modules.pop("practical", None)
    try:
        out = io.StringIO()
        namespace = {}
        with redirect_stdout(out):
            exec(code.replace("print(", "result = ("), namespace)
    finally:
        sys.path.remove(str(folder))
        sys.modules.pop("practical", None)
    v = first["counterexample"]["element"]["index"]
    np.testing.assert_allclose(namespace["result"][v], first["counterexample"]["actual"], rtol=1e-12, atol=1e-12)


def test_failure_on_a_real_mesh_reports_the_neighbourhood(tmp_path):
    """A mistake random meshes cannot show (only above 100 vertices) is found on the folder's mesh."""
    obj = tmp_path / "sphere.obj"
    he.write_mesh(obj, shapes.icosphere(3))
    folder = tmp_path / "student"
    ex.new_exercise(folder, [obj])
    planted(folder, [("    return c\n", "    return c if mesh.n_vertices < 100 else 2 * c\n")])
    r = check(folder, ["Q5"])["Q5"]
    assert r["status"] == "fail" and r["phase"] == "sphere.obj" and r["mistake"] == "factor:2"
    ce = r["counterexample"]
    assert ce["description"].startswith("sphere.obj (642 vertices") and "vertex_ids" in ce
    v = ce["element"]["index"]
    assert v in ce["vertex_ids"] and len(ce["faces"]) == 5 + (v >= 12)          # the one-ring of vertex v


# ============================================================ the command
def test_check_command_text_report_and_errors(tmp_path, capsys):
    from halfedge.apps.cli import main

    folder = planted(tmp_path / "student", [MISTAKES[1][2][0]])
    assert main(["exercise", "check", str(folder), "--question", "gradient", "-v", "--examples", str(EXAMPLES)]) == 1
    text = capsys.readouterr().out
    assert "Q3   gradient" in text and "fail" in text and "hint: twice the gradient" in text
    assert "mesh:" in text and "inputs:    u = " in text and "to reproduce" in text
    assert "0 of 1 question pass, 1 fails, 0 not started" in text
    for argv, words in ((["check", folder, "--question", "Q11"], "unknown question 'Q11'"),
                        (["new", folder], "--force"),
                        (["check", tmp_path / "nowhere"], "halfedge exercise new")):
        assert main(["exercise", *map(str, argv)]) == 1
        assert words in capsys.readouterr().err
    assert main(["exercise", "check", str(folder), "--examples", "0"]) == 2       # a usage error


def test_draw_renders_the_counterexample_with_the_face_highlighted(tmp_path):
    require_renderer()
    from PIL import Image

    folder = planted(tmp_path / "student", [MISTAKES[4][2][0]])          # clockwise normals
    run = cli("exercise", "check", folder, "--question", "Q2", "Q6", "--draw", "--size", "400x300", "--json",
              "--examples", EXAMPLES)
    results = json.loads(run.stdout)
    picture = folder / "counterexamples" / "Q2.png"
    assert results[0]["picture"] == str(picture) and "picture" not in results[1]
    rgb = np.asarray(Image.open(picture).convert("RGB")).astype(int)
    assert rgb.shape == (300, 400, 3)
    red = (rgb[..., 0] > 180) & (rgb[..., 1] < 140) & (rgb[..., 2] < 140)
    blue = (rgb[..., 2] > 120) & (rgb[..., 0] < 90)
    assert red.mean() > 0.02, "the differing face is not drawn red"
    assert blue.sum() > 50, "the expected normal (a blue arrow) is missing"


# ============================================================ the pieces
def test_skeleton_is_the_model_answer_without_bodies():
    source = skeleton_source()
    namespace = {}
    exec(compile(source, "practical.py", "exec"), namespace)
    for name in STUDENT_FUNCTIONS:
        fn = namespace[name]
        assert inspect.signature(fn) == inspect.signature(getattr(solution, name))
        assert fn.__doc__ == getattr(solution, name).__doc__
        qid = questions.BLOCK_QUESTION[name]
        with pytest.raises(NotImplementedError, match=f"^{qid}: see the practical, section "):
            fn(shapes.tetrahedron(), *([0] if name in ("face_area", "face_normal") else
                                       [None] * (len(inspect.signature(fn).parameters) - 1)))
    assert "def cross(a, b)" in source and "_cotan" not in source
    assert inspect.signature(namespace["geodesic_distance"]).parameters["t_coef"].default == 1.0


def test_every_data_file_of_the_package_ships_in_a_wheel():
    """pyproject's package-data covers each non-Python file that new_exercise reads (the student README):
    an editable install reads them from the checkout, a wheel only has what package-data lists."""
    import fnmatch

    tomllib = require_package("tomllib", reason="reading pyproject.toml needs Python >= 3.11's tomllib")
    root = Path(ex.__file__).resolve().parent
    config = tomllib.loads((root.parents[1] / "pyproject.toml").read_text())["tool"]["setuptools"]
    patterns = config["package-data"]["halfedge.exercise"]
    data = [p.relative_to(root).as_posix() for p in root.rglob("*")
            if p.is_file() and p.suffix not in (".py", ".pyc") and "__pycache__" not in p.parts]
    assert "student_readme.md" in data
    for name in data:
        assert any(fnmatch.fnmatch(name, pattern) for pattern in patterns), f"{name} is not in package-data"
    assert config["package-dir"]["halfedge.exercise"] == "halfedge/exercise"


def test_model_answer_docstring_examples():
    failed, attempted = doctest.testmod(solution, optionflags=doctest.ELLIPSIS)
    assert attempted >= 30 and failed == 0


def test_package_docstring_examples():
    from halfedge.exercise import skeleton

    for module in (ex, checker, skeleton, questions, compare):
        failed, attempted = doctest.testmod(module)
        assert failed == 0, module.__name__


@settings(max_examples=15, deadline=None)
@given(meshes(kind="any", max_points=30, relabel=True))
def test_pipelines_with_reference_blocks_are_the_library(mesh):
    """The checker's own building-block formulas equal pyhalfedge's operators and solvers."""
    rng = np.random.default_rng(mesh.n_vertices)
    blocks = questions.Blocks()
    u, X = rng.normal(size=mesh.n_vertices), rng.normal(size=(mesh.n_faces, 3))
    np.testing.assert_allclose(questions.gradient_pipeline(mesh, u, blocks), ops.gradient(mesh, u),
                               rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(questions.divergence_pipeline(mesh, X, blocks), ops.divergence(mesh, X),
                               rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(questions.mass_pipeline(mesh, blocks).toarray(), ops.mass_matrix(mesh).toarray(),
                               rtol=1e-12, atol=1e-15)
    fixed = np.array([0, mesh.n_vertices - 1])
    np.testing.assert_allclose(questions.laplace_pipeline(mesh, fixed, [1.0, -2.0], blocks),
                               solvers.solve_laplace(mesh, fixed, [1.0, -2.0]), rtol=1e-8, atol=1e-8)
    u0 = np.zeros(mesh.n_vertices)
    u0[1] = 1.0
    np.testing.assert_allclose(questions.heat_pipeline(mesh, 1, 0.1, blocks),
                               solvers.heat_diffusion(mesh, u0, 0.1), rtol=1e-8, atol=1e-12)
    d = solvers.geodesics_in_heat(mesh, 1, 2.0)
    np.testing.assert_allclose(questions.geodesic_pipeline(mesh, 1, 2.0, blocks), d, rtol=1e-8, atol=1e-8 * d.max())
    twice = questions.laplacian_boundary_twice(mesh)
    L = ops.cotan_laplacian(mesh)
    assert (abs(twice - L).max() <= 1e-12 * abs(L).max()) == mesh.is_closed()


def test_compare_shapes_elements_and_relations():
    mesh = shapes.vertex_onering(5)
    V, F = mesh.n_vertices, mesh.n_faces
    assert compare.to_output("vertex", list(range(V)), mesh, "f").shape == (V,)
    for raw, words in ((np.zeros((V, 1)), "returned shape (6, 1); expected (6,) = (V,)"),
                       (sp.identity(V), "returned a sparse matrix"), (None, "returned None"),
                       ("abc", "not numbers")):
        with pytest.raises(compare.OutputError, match=None) as info:
            compare.to_output("vertex", raw, mesh, "f")
        assert words in str(info.value)
    with pytest.raises(compare.OutputError, match=r"a vector; expected a \(6, 6\)"):
        compare.to_output("matrix", np.ones(V), mesh, "mass_matrix")
    assert compare.per_face_vector(ops.circulation.face_normal(mesh, 0), "face_normal", 0).shape == (3,)
    L = ops.cotan_laplacian(mesh)
    assert compare.difference("matrix", L, L) is None
    wrong = L.tolil()
    wrong[2, 4] = 0.5
    d = compare.difference("matrix", wrong.tocsr(), L)
    assert d.index == (2, 4) and d.n_differ == 1
    assert compare.describe_element("matrix", (2, 4), mesh)["text"].endswith("share no edge, the entry must be 0")
    assert compare.describe_element("matrix", (1, 2), mesh)["boundary"] is True
    e = ops.divergence(mesh, np.ones((F, 3)))
    assert ("sign", -1.0) in compare.relations("vertex", -e, e, mesh)
    assert ("factor", pytest.approx(3.0)) in compare.relations("vertex", 3 * e, e, mesh)
    boundary_only = e + mesh.boundary_vertex_mask()
    assert ("boundary", None) in compare.relations("vertex", boundary_only, e, mesh)
    assert compare.matching("vertex", e + 1e-9 * abs(e).max(), e)
    assert not compare.matching("vertex", e + 1e-4 * abs(e).max(), e)


def test_question_names_and_exit_status():
    assert ex.find_question("Q9") == ex.find_question("10") == "Q10"
    assert ex.find_question("gradient") == ex.find_question("q3") == "Q3"
    with pytest.raises(ValueError, match="unknown question 'Q1'"):
        ex.find_question("Q1")
    assert ex.exit_status([{"status": "not started"}]) == 1
    assert ex.exit_status([{"status": "pass"}, {"status": "not started"}]) == 0
    assert ex.exit_status([{"status": "pass"}, {"status": "fail"}]) == 1


def test_teaching_page_lists_every_recognised_mistake():
    page = (Path(__file__).resolve().parents[1] / "docs" / "teaching.md").read_text()
    for q in ex.QUESTIONS.values():
        for m in q.mistakes:
            assert f"`{m.name}`" in page, m.name
