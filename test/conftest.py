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


@pytest.fixture(scope='session')
def shared_cache(tmp_path_factory) -> Path:
    """One cache folder for the test modules that plan the same hands and objects.

    Hand models (the Ability's closing sweeps: tens of seconds), CoACD parts of hand
    meshes and of the mug (about half a minute each) are built once for the session.
    Tests of the caches themselves use their own folders.
    """
    return tmp_path_factory.mktemp('shared_cache')
