"""Shared fixtures: the real meshes of ../shared/data (skipped with a reason when absent)."""

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data"


def data_path(name: str) -> Path:
    """Path of a mesh in ../shared/data, or skip the test saying why."""
    path = DATA / name
    if not path.exists():
        pytest.skip(f"{path} not found: the real test meshes live in ../shared/data beside the repository")
    return path


@pytest.fixture(scope="session")
def spot_path():
    return data_path("spot.obj")


@pytest.fixture(scope="session")
def bunnyhead_path():
    return data_path("bunnyhead.obj")


@pytest.fixture(scope="session")
def spot(spot_path):
    import halfedge as he
    return he.read_mesh(spot_path)


@pytest.fixture(scope="session")
def bunnyhead(bunnyhead_path):
    import halfedge as he
    return he.read_mesh(bunnyhead_path)
