"""Shared fixtures and the skip rules of the suite.

A test that needs something optional asks for it through one of the
``require_*`` helpers below, never with a bare ``pytest.skip`` or
``pytest.importorskip``:

* :func:`require_data` -- a real mesh of ``../shared/data``;
* :func:`require_package` -- a package that the README's install
  (``pip install -e ".[all]"``) brings;
* :func:`require_renderer` -- polyscope's headless (EGL) renderer.

On a developer's machine a missing piece skips the test with the reason.
Under ``CI=true`` (set by ``.ci/run``) it *fails* the test with the same
reason: CI installs exactly what the README says, so a skip there means the
README's promise is broken, and a green run must not hide it.
"""

from __future__ import annotations

import importlib
import os
import subprocess
import sys
import tempfile
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data"


def in_ci() -> bool:
    """True when running under CI (``CI`` set to ``true`` or ``1``)."""
    return os.environ.get("CI", "").strip().lower() in ("1", "true", "yes")


def missing(reason: str):
    """Skip the calling test with ``reason``, or fail it under CI (see the module docstring)."""
    if in_ci():
        pytest.fail(f"CI=true: {reason} (CI installs what the README says, so this must not be skipped)",
                    pytrace=False)
    pytest.skip(reason)


def require_data(name: str) -> Path:
    """Path of a mesh in ../shared/data; skip (fail under CI) when it is absent."""
    path = DATA / name
    if not path.exists():
        missing(f"{path} not found: the real test meshes live in ../shared/data beside the repository")
    return path


# kept for the tests written before the require_* names
data_path = require_data


def require_package(module: str, extra: str = "test", reason: str | None = None):
    """Import and return ``module``; skip (fail under CI) when it cannot be imported.

    ``extra`` names the ``pyproject.toml`` extra that installs it, for the message.
    """
    try:
        return importlib.import_module(module)
    except Exception as exc:        # ImportError, or OSError for a missing shared library
        why = reason or f"{module} is needed here"
        missing(f"{why}: could not import {module!r} ({type(exc).__name__}: {exc}); "
                f"pip install -e '.[{extra}]'")


_RENDERER = None


def require_renderer() -> None:
    """Skip (fail under CI) unless polyscope can render headless (EGL) in a fresh interpreter."""
    global _RENDERER
    require_package("polyscope", "viz")
    if _RENDERER is None:
        code = ("import polyscope as ps; ps.set_allow_headless_backends(True); "
                "ps.init(); print('ok')")
        try:
            with tempfile.TemporaryDirectory() as scratch:     # (ImGui writes imgui.ini into the cwd)
                proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120,
                                      cwd=scratch)
            _RENDERER = "" if proc.returncode == 0 and "ok" in proc.stdout else (
                proc.stderr.strip().splitlines() or ["polyscope.init() failed"])[-1]
        except subprocess.TimeoutExpired:
            _RENDERER = "polyscope.init() did not return within 120 s"
    if _RENDERER:
        missing(f"headless rendering (EGL) is not available here: {_RENDERER}; on Debian/Ubuntu: "
                "apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 libopengl0 libx11-6")


@pytest.fixture(scope="session")
def spot_path():
    return require_data("spot.obj")


@pytest.fixture(scope="session")
def bunnyhead_path():
    return require_data("bunnyhead.obj")


@pytest.fixture(scope="session")
def spot(spot_path):
    import halfedge as he
    return he.read_mesh(spot_path)


@pytest.fixture(scope="session")
def bunnyhead(bunnyhead_path):
    import halfedge as he
    return he.read_mesh(bunnyhead_path)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item, call):
    """Under CI, a leftover ``pytest.importorskip`` skip fails too (the require_* rule, as a safety net)."""
    outcome = yield
    report = outcome.get_result()
    if in_ci() and report.skipped and isinstance(report.longrepr, tuple):
        reason = str(report.longrepr[2])
        if "could not import" in reason or "not found: the real test meshes" in reason:
            report.outcome = "failed"
            report.longrepr = f"CI=true: skipped for a missing dependency or data: {reason}"
