"""The pick tests' shared models: the SAH's mug list, the mug's convex parts, a table."""
from types import SimpleNamespace

import numpy as np
import pytest

from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.objects.model import load_mesh
from grasp_planner_ros.core.physics.convex import convex_parts
from grasp_planner_ros.core.picking.scene import build_scene
from grasp_planner_ros.core.picking.trials import settle
from grasp_planner_ros.core.search.planner import PlannerParams, hand_grasp_centre, plan
from grasp_planner_ros.core.selection.environment import Environment, Obstacle
from grasp_planner_ros.core.selection.selector import GraspSelector

from ...conftest import SHIPPED_OBJECTS

TABLE = Obstacle('plane', (0.0, 0.0, 1.0, 0.0))


@pytest.fixture(scope='package')
def sah_mug(shared_cache):
    """SAH, the shipped mug (30 x 40 frames), its scene on a table at z = 0, its selector,
    and the mug's resting pose (upright) there."""
    cache = shared_cache
    hand = load_hand('sah_right')
    path = SHIPPED_OBJECTS / 'mug.obj'
    grasps = plan(hand, path, 1.0, PlannerParams(positions=30, orientations=40),
                  cache_dir=cache)
    mesh = load_mesh(path)
    parts = convex_parts(mesh, cache)
    env = Environment([TABLE])
    scene = build_scene(hand, parts, env, cache_dir=cache)
    selector = GraspSelector(hand, grasps, hand_grasp_centre(hand, cache), 0.1,
                             object_mesh=mesh)
    rest, settled = settle(scene, np.eye(4), mesh.vertices)
    assert settled
    return SimpleNamespace(hand=hand, grasps=grasps, mesh=mesh, parts=parts, env=env,
                           scene=scene, selector=selector, rest=rest, cache=cache)
