"""Fixtures of the core tests: planners on the horse for both contact models."""
import dataclasses

import pytest

from grasp_planner_ros.core.search.planner import PlannerParams, build_planner

from ..conftest import SHARED_OBJECTS

PARAMS = PlannerParams(positions=30, orientations=30)


@pytest.fixture(scope='module')
def planners(tmp_path_factory):
    cache = tmp_path_factory.mktemp('hand')
    horse = SHARED_OBJECTS / 'horse.off'
    return {model: build_planner('sah_right', horse, 1.0,
                                 dataclasses.replace(PARAMS, contact_model=model), cache)
            for model in ('reach', 'spheres')}


def frames_of(planner, step=7):
    for i in range(0, len(planner.frames), step):
        pose = planner.frames.palm_pose(i)
        yield i, pose[:3, :3], pose[:3, 3]
