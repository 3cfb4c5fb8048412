"""The latched grasp topics as a subscriber that knows nothing of the project reads them.

Pose i of ~/grasp_poses and the i-th JointState of the list's stamp on
~/grasp_joint_states, applied to the hand's URDF by an independent forward kinematics
(test/grasp_checker.py, the standard XML parser), put the fingers on the contacts the
service answered for grasp i.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import PoseArray
from grasp_planner_interfaces.msg import GraspListInfo
from grasp_planner_interfaces.srv import GetGrasps, SelectGrasps
from sensor_msgs.msg import JointState

from grasp_planner_ros.ros.topics import LATCHED, latched

from ..grasp_checker import link_poses, primitive_sdf, quat_matrix, read_robot
from .conftest import call, spin_until, wait_for_service

NODE = '/grasp_planner'
URDF = Path(__file__).parents[2] / 'grasp_planner_ros/resources/hands/sah_right/sah_right.urdf'


def collect(client_node, count: int, timeout: float = 30.0):
    """Fresh latched subscribers: the PoseArray, info and the JointStates of one list."""
    got = {'poses': [], 'joints': [], 'info': []}
    subs = [client_node.create_subscription(PoseArray, f'{NODE}/grasp_poses',
                                            got['poses'].append, LATCHED),
            client_node.create_subscription(JointState, f'{NODE}/grasp_joint_states',
                                            got['joints'].append, latched(count)),
            client_node.create_subscription(GraspListInfo, f'{NODE}/grasp_list_info',
                                            got['info'].append, LATCHED)]

    def complete() -> bool:
        if not (got['info'] and got['poses']):
            return False
        stamp = got['info'][-1].header.stamp
        return len([j for j in got['joints'] if j.header.stamp == stamp]) >= \
            got['info'][-1].count
    try:
        spin_until(client_node, complete, timeout, 'one complete list on the topics')
    finally:
        for sub in subs:
            client_node.destroy_subscription(sub)
    info = got['info'][-1]
    joints = [j for j in got['joints'] if j.header.stamp == info.header.stamp]
    return got['poses'][-1], joints, info


def surface_distance(robot, poses: dict, point) -> float:
    """Distance (m) from a point to the nearest collision surface of the posed hand."""
    best = np.inf
    for link, shapes in robot.shapes.items():
        for kind, attrib, origin in shapes:
            if link not in poses:
                continue
            m = poses[link] @ origin
            local = (np.asarray(point, float) - m[:3, 3]) @ m[:3, :3]
            best = min(best, abs(float(primitive_sdf(kind, attrib, local[None])[0])))
    return best


@pytest.fixture(scope='module')
def client(default_node):
    client_node = rclpy.create_node('topics_client')
    yield client_node, wait_for_service(client_node, GetGrasps, f'{NODE}/get_grasps')
    client_node.destroy_node()


def test_pose_i_and_joint_state_i_display_grasp_i(client):
    client_node, get = client
    resp = call(client_node, get, GetGrasps.Request(object_id='mug', max_count=10000))
    assert resp.success and len(resp.grasps) > 10, resp.message
    poses, joints, info = collect(client_node, 100)
    n = min(100, len(resp.grasps))  # topic_grasp_count
    assert (info.object_id, info.request, info.count, info.total_count) == \
        ('mug', 'get_grasps', n, resp.total_count)
    assert info.header.frame_id == poses.header.frame_id == 'mug_frame'
    assert poses.header.stamp == info.header.stamp and len(poses.poses) == n
    assert len(joints) == n
    robot = read_robot(URDF)
    for i, (pose, js) in enumerate(zip(poses.poses, joints)):
        assert len(js.name) == len(set(js.name)) == len(info.joint_names)
        assert list(js.name) == list(info.joint_names)
        assert js.header.frame_id == 'mug_frame'
        grasp = resp.grasps[i]
        assert pose == grasp.palm_pose.pose  # same order as the service answer
        if i >= 10:
            continue
        base = np.eye(4)
        base[:3, :3] = quat_matrix([pose.orientation.x, pose.orientation.y,
                                    pose.orientation.z, pose.orientation.w])
        base[:3, 3] = [pose.position.x, pose.position.y, pose.position.z]
        links = link_poses(robot, dict(zip(js.name, js.position)), base)
        for c in grasp.contacts:
            gap = surface_distance(robot, links, [c.position.x, c.position.y, c.position.z])
            assert gap < 3e-3, f'grasp {i}: contact {gap * 1000:.1f} mm off the hand'


def test_a_select_republishes_in_its_frame_and_says_so(client):
    client_node, get = client
    select = wait_for_service(client_node, SelectGrasps, f'{NODE}/select_grasps')
    req = SelectGrasps.Request(object_id='box', max_count=7)
    req.object_pose.header.frame_id = 'table'
    req.object_pose.pose.position.x = 0.4
    req.object_pose.pose.orientation.w = 1.0
    resp = call(client_node, select, req)
    assert resp.success and resp.grasps, resp.message
    poses, joints, info = collect(client_node, 100)
    assert (info.object_id, info.request, info.count) == ('box', 'select_grasps',
                                                          len(resp.grasps))
    assert info.header.frame_id == poses.header.frame_id == 'table'
    assert [p.position.x for p in poses.poses] == \
        [g.palm_pose.pose.position.x for g in resp.grasps]
    assert [list(j.position) for j in joints] == \
        [list(g.joint_state.position) for g in resp.grasps]
