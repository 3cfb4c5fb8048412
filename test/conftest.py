"""Shared fixtures: paths of the shared test meshes and the shipped objects."""
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SHARED_OBJECTS = ROOT.parent / 'shared' / 'objects'
SHIPPED_OBJECTS = ROOT / 'grasp_planner_ros' / 'resources' / 'objects'


@pytest.fixture
def shared_objects() -> Path:
    """Folder of the real test meshes (horse, bottle, teapot)."""
    if not SHARED_OBJECTS.is_dir():
        pytest.fail(f'shared test meshes missing at {SHARED_OBJECTS}')
    return SHARED_OBJECTS
