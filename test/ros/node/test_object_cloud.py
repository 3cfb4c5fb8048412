"""compute_grasps for an object known only from one depth view, over real DDS.

The cloud: a can on a table seen once (test/core/objects/cloud_views.py), as a driver
publishes it (sensor_msgs_py.create_cloud, x y z float32 and rgb), in the camera's
frame; the object it becomes is served by get_grasps and select_grasps like a
catalogued one.
"""
from __future__ import annotations

import numpy as np
import pytest
import rclpy
from action_msgs.msg import GoalStatus
from geometry_msgs.msg import Point, PoseStamped
from grasp_planner_interfaces.action import ComputeGrasps
from grasp_planner_interfaces.srv import GetGrasps, SelectGrasps
from rcl_interfaces.srv import SetParameters
from rclpy.action import ActionClient
from shape_msgs.msg import Plane

from ...core.objects.cloud_views import standing_cylinder, view_cloud, view_from
from ..conftest import call, goal_result, set_parameter, spin_until, start_goal, wait_for_service
from .test_select_cloud import cloud_msg

FRAME = 'camera_link'


@pytest.fixture(scope='module')
def node(default_node):
    client_node = rclpy.create_node('object_cloud_client')
    get = wait_for_service(client_node, GetGrasps, '/grasp_planner/get_grasps')
    select = wait_for_service(client_node, SelectGrasps, '/grasp_planner/select_grasps')
    action = ActionClient(client_node, ComputeGrasps, '/grasp_planner/compute_grasps')
    assert action.wait_for_server(timeout_sec=20)
    yield default_node, client_node, get, select, action
    action.destroy()
    client_node.destroy_node()


def can_goal(points: np.ndarray | None = None) -> ComputeGrasps.Goal:
    """A goal for the can seen from 0.7 m, 40 degrees down, in FRAME (the table z = 0)."""
    eye = view_from(40.0, 30.0, 0.7, [0.0, 0.0, 0.06])
    if points is None:
        points = view_cloud(standing_cylinder(), eye, seed=2)
    goal = ComputeGrasps.Goal(positions=30, orientations=30, support=[0.0, 0.0, 1.0, 0.0])
    goal.object_cloud = cloud_msg(points, frame=FRAME)
    goal.viewpoint = Point(x=float(eye[0]), y=float(eye[1]), z=float(eye[2]))
    return goal


def on_table(object_id: str) -> SelectGrasps.Request:
    """A select_grasps request for the cloud's object where it was seen, on its table."""
    req = SelectGrasps.Request(object_id=object_id, max_count=3)
    req.object_pose = PoseStamped()
    req.object_pose.header.frame_id = FRAME
    req.object_pose.pose.orientation.w = 1.0
    req.use_support_plane = True
    req.support_plane = Plane(coef=[0.0, 0.0, 1.0, 0.0])
    return req


def test_a_cloud_becomes_an_object_served_like_the_others(node):
    proc, client_node, get, select, action = node
    feedback = []
    status, result = goal_result(client_node, start_goal(client_node, action, can_goal(),
                                                         feedback), 300)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    assert result.object_id.startswith('cloud_') and result.grasp_count > 0
    assert feedback and feedback[-1].frames_done == feedback[-1].frames_total
    listed = call(client_node, get, GetGrasps.Request(object_id=result.object_id,
                                                      max_count=5))
    assert listed.success and listed.total_count == result.grasp_count
    assert all(g.palm_pose.header.frame_id == FRAME for g in listed.grasps)
    picked = call(client_node, select, on_table(result.object_id))
    assert picked.success and picked.grasps, picked.message
    # The same cloud again: the same object, its list from the cache.
    status, again = goal_result(client_node, start_goal(client_node, action, can_goal()), 60)
    assert status == GoalStatus.STATUS_SUCCEEDED and again.object_id == result.object_id
    assert again.from_cache and again.grasp_count == result.grasp_count
    # Its squeeze is the node's cloud_squeeze_force: another one plans another list.
    setter = wait_for_service(client_node, SetParameters, '/grasp_planner/set_parameters')
    set_parameter(client_node, setter, 'cloud_squeeze_force', 9.0)
    try:
        status, firmer = goal_result(client_node, start_goal(client_node, action,
                                                             can_goal()), 300)
    finally:
        set_parameter(client_node, setter, 'cloud_squeeze_force', 5.0)
    assert status == GoalStatus.STATUS_SUCCEEDED and firmer.object_id == result.object_id
    assert not firmer.from_cache
    status, back = goal_result(client_node, start_goal(client_node, action, can_goal()), 60)
    assert back.from_cache and back.grasp_count == result.grasp_count
    assert proc.proc.poll() is None


def test_a_first_coarser_list_is_served_while_the_full_one_computes(node):
    proc, client_node, get, select, action = node
    setter = wait_for_service(client_node, SetParameters, '/grasp_planner/set_parameters')
    goal = can_goal()
    goal.positions = goal.orientations = 90  # the full list: seconds (not the 30 x 30 cached)
    feedback = []
    for name in ('cloud_first_positions', 'cloud_first_orientations'):
        set_parameter(client_node, setter, name, 10)
    try:
        handle = start_goal(client_node, action, goal, feedback)
        spin_until(client_node, lambda: any(f.first_list_grasps for f in feedback), 300,
                   'a first list')
        first = next(f for f in feedback if f.first_list_grasps)
        assert first.object_id.startswith('cloud_')
        picked = call(client_node, select, on_table(first.object_id), wait_computing=False)
        status, result = goal_result(client_node, handle, 300)
    finally:
        for name in ('cloud_first_positions', 'cloud_first_orientations'):
            set_parameter(client_node, setter, name, 0)
    # Answered while the full list computed: from the first one, and saying so.
    assert picked.success and picked.grasps, picked.message
    assert 'from a first list' in picked.message, picked.message
    assert status == GoalStatus.STATUS_SUCCEEDED and result.object_id == first.object_id
    assert not result.from_cache and result.grasp_count > first.first_list_grasps
    assert feedback[-1].frames_done == feedback[-1].frames_total > 8000
    listed = call(client_node, get, GetGrasps.Request(object_id=result.object_id, max_count=1))
    assert listed.success and listed.total_count == result.grasp_count
    assert 'first list' not in listed.message, listed.message
    assert proc.proc.poll() is None


def test_bad_clouds_are_failed_goals_naming_the_problem(node):
    proc, client_node, get, _, action = node
    few = can_goal()
    few.object_cloud = cloud_msg(np.random.default_rng(0).uniform(0, 0.05, (50, 3)), FRAME)
    unnamed = can_goal()
    unnamed.object_cloud.header.frame_id = ''
    support = can_goal()
    support.support = [0.0, 0.0, 1.0]
    completion = can_goal()
    completion.completion = 'guess'
    for goal, words in ((ComputeGrasps.Goal(), ['object_id or an object_cloud']),
                        (few, ['object cloud', '50 points', 'fewer than the 100']),
                        (unnamed, ['frame_id is empty']),
                        (support, ['support must be 4 numbers']),
                        (completion, ['completion must be one of'])):
        status, result = goal_result(client_node, start_goal(client_node, action, goal), 60)
        assert status == GoalStatus.STATUS_ABORTED and not result.success
        assert all(w in result.message for w in words), result.message
    assert call(client_node, get, GetGrasps.Request(object_id='box', max_count=1)).success
    assert proc.proc.poll() is None
