"""A select_grasps answer over real DDS, executed in MuJoCo from its messages alone.

The mug rests where the simulation let it settle on a table; the node is asked for
grasps there; the first answered grasp is executed from what the messages carry (palm
pose, pre-grasp posture, grasp and squeeze postures, approach direction and distance,
all in the request frame): the mug must come up with the hand. With the node's pick
checks on, every answered grasp must.
"""
from __future__ import annotations

import shutil
from types import SimpleNamespace

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseStamped
from grasp_planner_interfaces.srv import SelectGrasps
from rcl_interfaces.srv import SetParameters
from scipy.spatial.transform import Rotation
from shape_msgs.msg import Plane

from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.objects.model import load_mesh
from grasp_planner_ros.core.physics.convex import convex_parts
from grasp_planner_ros.core.picking.execution import execute
from grasp_planner_ros.core.picking.scene import build_scene
from grasp_planner_ros.core.picking.trials import settle
from grasp_planner_ros.core.selection.environment import Environment, Obstacle

from ...conftest import SHIPPED_OBJECTS
from ..conftest import call, set_parameter, wait_for_service


def _matrix(pose) -> np.ndarray:
    m = np.eye(4)
    q = pose.orientation
    m[:3, :3] = Rotation.from_quat([q.x, q.y, q.z, q.w]).as_matrix()
    m[:3, 3] = (pose.position.x, pose.position.y, pose.position.z)
    return m


@pytest.fixture(scope='module')
def mug_on_table(shared_cache):
    """The SAH's pick scene of the mug alone on a table, and where the mug settled there."""
    hand = load_hand('sah_right')
    mesh = load_mesh(SHIPPED_OBJECTS / 'mug.obj')
    scene = build_scene(hand, convex_parts(mesh, shared_cache),
                        Environment([Obstacle('plane', (0.0, 0.0, 1.0, 0.0))]),
                        cache_dir=shared_cache)
    start = np.eye(4)
    start[:3, :3] = Rotation.from_euler('z', 0.6).as_matrix()
    start[:3, 3] = (0.3, -0.1, 0.0)
    rest, settled = settle(scene, start, mesh.vertices)
    assert settled
    return SimpleNamespace(hand=hand, scene=scene, rest=rest)


def _request(rest: np.ndarray, table: bool = True) -> SelectGrasps.Request:
    req = SelectGrasps.Request(object_id='mug', max_count=3)
    req.object_pose = PoseStamped()
    req.object_pose.header.frame_id = 'world'
    p = req.object_pose.pose
    p.position.x, p.position.y, p.position.z = (float(v) for v in rest[:3, 3])
    (p.orientation.x, p.orientation.y, p.orientation.z,
     p.orientation.w) = (float(v) for v in Rotation.from_matrix(rest[:3, :3]).as_quat())
    req.use_support_plane = table
    req.support_plane = Plane(coef=[0.0, 0.0, 1.0, 0.0])
    return req


def _execute(mug_on_table, g):
    """Execute one answered grasp from what its message carries; the outcome."""
    hand, scene = mug_on_table.hand, mug_on_table.scene
    palm = _matrix(g.palm_pose.pose)
    names = list(g.pre_grasp_posture.joint_names)
    q_pre = hand.configuration(names, list(g.pre_grasp_posture.points[0].positions))
    touch, squeeze = g.grasp_posture.points
    q = hand.configuration(list(g.grasp_posture.joint_names), list(touch.positions))
    q_squeeze = hand.configuration(list(g.grasp_posture.joint_names), list(squeeze.positions))
    d = g.pre_grasp_approach.direction.vector
    axis = palm[:3, :3].T @ np.array([d.x, d.y, d.z])  # the approach in the palm frame
    return execute(scene, mug_on_table.rest, palm, axis, g.pre_grasp_approach.desired_distance,
                   q_pre, q, q_squeeze)


def test_the_first_answered_grasp_picks_the_mug(default_node, mug_on_table):
    client = rclpy.create_node('pick_client')
    try:
        select = wait_for_service(client, SelectGrasps, '/grasp_planner/select_grasps')
        answer = call(client, select, _request(mug_on_table.rest))
    finally:
        client.destroy_node()
    assert answer.success and answer.grasps, answer.message
    g = answer.grasps[0]
    assert g.palm_pose.header.frame_id == 'world'
    outcome = _execute(mug_on_table, g)
    assert outcome.success, outcome
    scene = mug_on_table.scene
    assert scene.data.xpos[scene.object_body][2] - mug_on_table.rest[2, 3] > 0.08


def test_pick_checked_answers_pick_and_say_so(default_node, mug_on_table, shared_cache,
                                              list_cache):
    """select_pick_checks set: the answer says its grasps were tried in MuJoCo, and each
    one picks here, executed from its message; without a support plane it says why not."""
    # The node's cache gets the convex parts the tests made already (CoACD is slow).
    shutil.copytree(shared_cache / 'convex', list_cache / 'convex', dirs_exist_ok=True)
    client = rclpy.create_node('pick_check_client')
    try:
        setter = wait_for_service(client, SetParameters, '/grasp_planner/set_parameters')
        select = wait_for_service(client, SelectGrasps, '/grasp_planner/select_grasps')
        set_parameter(client, setter, 'max_select_seconds', 60.0)
        set_parameter(client, setter, 'select_pick_checks', 6)
        try:
            answer = call(client, select, _request(mug_on_table.rest))
            plain = call(client, select, _request(mug_on_table.rest, table=False))
        finally:
            set_parameter(client, setter, 'select_pick_checks', 0)
            set_parameter(client, setter, 'max_select_seconds', 0.5)
    finally:
        client.destroy_node()
    assert answer.success and answer.grasps, answer.message
    assert 'pick-checked in MuJoCo: ' in answer.message, answer.message
    for g in answer.grasps:
        assert _execute(mug_on_table, g).success
    assert plain.success and 'not pick-checked: no support plane' in plain.message
