"""The latched grasp topics as a subscriber that knows nothing of the project reads them.

Pose i of ~/grasp_poses and the i-th JointState of the list's stamp on
~/grasp_joint_states, applied to the hand's URDF by an independent forward kinematics
(test/grasp_checker.py, the standard XML parser), put the fingers on the contacts the
service answered for grasp i; pre-grasp pose and JointState i hold the fingers away from
them, squeeze JointState i pushes the fingertips past them.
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

from grasp_planner_ros.ros.node.topics import LATCHED, latched

from ...grasp_checker import link_poses, primitive_sdf, quat_matrix, read_robot
from ..conftest import call, spin_until, wait_for_service

NODE = '/grasp_planner'
URDF = Path(__file__).parents[3] / 'grasp_planner_ros/resources/hands/sah_right/sah_right.urdf'


POSES = ('grasp_poses', 'pre_grasp_poses')
STATES = ('grasp_joint_states', 'pre_grasp_joint_states', 'squeeze_joint_states')


def collect_all(client_node, count: int, stamp, timeout: float = 30.0) -> dict:
    """Fresh latched subscribers on every grasp topic: the messages of one list, by topic.

    ``stamp``: the answer's; the topics follow the answer, so wait for its list. PoseArray
    topics give their message of that stamp, JointState topics the list of it, 'info' the
    GraspListInfo.
    """
    got = {name: [] for name in POSES + STATES + ('info',)}
    subs = [client_node.create_subscription(PoseArray, f'{NODE}/{name}', got[name].append,
                                            LATCHED) for name in POSES]
    subs += [client_node.create_subscription(JointState, f'{NODE}/{name}', got[name].append,
                                             latched(count)) for name in STATES]
    subs.append(client_node.create_subscription(GraspListInfo, f'{NODE}/grasp_list_info',
                                                got['info'].append, LATCHED))

    def of_list(name: str) -> list:
        stamp = got['info'][-1].header.stamp
        return [m for m in got[name] if m.header.stamp == stamp]

    def complete() -> bool:
        if not got['info'] or got['info'][-1].header.stamp != stamp:
            return False
        n = got['info'][-1].count
        return all(len(of_list(p)) == 1 for p in POSES) and \
            all(len(of_list(s)) >= n for s in STATES)
    try:
        spin_until(client_node, complete, timeout, 'one complete list on the topics')
    finally:
        for sub in subs:
            client_node.destroy_subscription(sub)
    out = {p: of_list(p)[-1] for p in POSES}
    out.update({s: of_list(s) for s in STATES})
    out['info'] = got['info'][-1]
    return out


def collect(client_node, count: int, stamp, timeout: float = 30.0):
    """The PoseArray, the JointStates and the info of the answer of ``stamp`` on the topics."""
    got = collect_all(client_node, count, stamp, timeout)
    return got['grasp_poses'], got['grasp_joint_states'], got['info']


def signed_distance(robot, poses: dict, point) -> float:
    """Signed distance (m) of a point to the posed hand's collision shapes (< 0: inside)."""
    best = np.inf
    for link, shapes in robot.shapes.items():
        for kind, attrib, origin in shapes:
            if link not in poses:
                continue
            m = poses[link] @ origin
            local = (np.asarray(point, float) - m[:3, 3]) @ m[:3, :3]
            best = min(best, float(primitive_sdf(kind, attrib, local[None])[0]))
    return best


def surface_distance(robot, poses: dict, point) -> float:
    """Distance (m) from a point to the nearest collision surface of the posed hand."""
    return abs(signed_distance(robot, poses, point))


def posed_links(robot, pose, js) -> dict:
    """Link poses (4x4, message frame) of the hand at palm ``pose`` in JointState ``js``."""
    base = np.eye(4)
    base[:3, :3] = quat_matrix([pose.orientation.x, pose.orientation.y,
                                pose.orientation.z, pose.orientation.w])
    base[:3, 3] = [pose.position.x, pose.position.y, pose.position.z]
    return link_poses(robot, dict(zip(js.name, js.position)), base)


@pytest.fixture(scope='module')
def client(default_node):
    client_node = rclpy.create_node('topics_client')
    yield client_node, wait_for_service(client_node, GetGrasps, f'{NODE}/get_grasps')
    client_node.destroy_node()


def test_pose_i_and_joint_state_i_display_grasp_i(client):
    client_node, get = client
    resp = call(client_node, get, GetGrasps.Request(object_id='mug', max_count=10000))
    assert resp.success and len(resp.grasps) > 10, resp.message
    poses, joints, info = collect(client_node, 100, resp.grasps[0].palm_pose.header.stamp)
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
        links = posed_links(robot, pose, js)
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
    poses, joints, info = collect(client_node, 100, resp.grasps[0].palm_pose.header.stamp)
    assert (info.object_id, info.request, info.count) == ('box', 'select_grasps',
                                                          len(resp.grasps))
    assert info.header.frame_id == poses.header.frame_id == 'table'
    assert [p.position.x for p in poses.poses] == \
        [g.palm_pose.pose.position.x for g in resp.grasps]
    assert [list(j.position) for j in joints] == \
        [list(g.joint_state.position) for g in resp.grasps]


def test_answers_back_to_back_leave_the_last_one_on_the_topics(client):
    """The topics follow the answers in their order: the last call's list stays latched."""
    client_node, get = client
    select = wait_for_service(client_node, SelectGrasps, f'{NODE}/select_grasps')
    answers = []
    for frame in ('table', 'world', 'camera'):
        req = SelectGrasps.Request(object_id='box', max_count=3)
        req.object_pose.header.frame_id = frame
        req.object_pose.pose.position.x = 0.4
        req.object_pose.pose.orientation.w = 1.0
        answers.append(call(client_node, select, req))
        assert answers[-1].success and answers[-1].grasps, answers[-1].message
    last = answers[-1]
    poses, joints, info = collect(client_node, 100, last.grasps[0].palm_pose.header.stamp)
    assert info.header.frame_id == poses.header.frame_id == 'camera'
    assert [p.position.x for p in poses.poses] == \
        [g.palm_pose.pose.position.x for g in last.grasps]
    stamps = [a.grasps[0].palm_pose.header.stamp for a in answers]
    assert len({(s.sec, s.nanosec) for s in stamps}) == 3  # one stamp per answer


def test_pre_grasp_and_squeeze_topics_open_and_press_grasp_i(client):
    """Message i of the executable topics is grasp i: away from its contacts, then past."""
    client_node, get = client
    resp = call(client_node, get, GetGrasps.Request(object_id='mug', max_count=10000))
    assert resp.success and len(resp.grasps) > 10, resp.message
    got = collect_all(client_node, 100, resp.grasps[0].palm_pose.header.stamp)
    n = min(100, len(resp.grasps))
    assert got['info'].has_postures and got['info'].count == n
    assert len(got['pre_grasp_poses'].poses) == n
    assert len(got['pre_grasp_joint_states']) == len(got['squeeze_joint_states']) == n
    robot = read_robot(URDF)
    for i, grasp in enumerate(resp.grasps[:n]):
        pre_pose = got['pre_grasp_poses'].poses[i]
        pre, squeeze = got['pre_grasp_joint_states'][i], got['squeeze_joint_states'][i]
        assert list(pre.name) == list(squeeze.name) == list(got['info'].joint_names)
        assert list(pre.position) == list(grasp.pre_grasp_posture.points[0].positions)
        assert list(squeeze.position) == list(grasp.grasp_posture.points[-1].positions)
        # The palm moves from pre-grasp pose i to pose i straight along the approach.
        palm = grasp.palm_pose.pose
        a = grasp.pre_grasp_approach
        step = np.subtract([palm.position.x, palm.position.y, palm.position.z],
                           [pre_pose.position.x, pre_pose.position.y, pre_pose.position.z])
        direction = [a.direction.vector.x, a.direction.vector.y, a.direction.vector.z]
        assert a.desired_distance >= a.min_distance > 0
        assert np.linalg.norm(step) == pytest.approx(a.desired_distance, abs=1e-6)
        assert np.allclose(step / np.linalg.norm(step), direction, atol=1e-6)
        assert pre_pose.orientation == palm.orientation
        if i >= 10:
            continue
        at_pre = posed_links(robot, pre_pose, pre)
        opened = posed_links(robot, palm, pre)
        pressed = posed_links(robot, palm, squeeze)
        for c in grasp.contacts:
            point = [c.position.x, c.position.y, c.position.z]
            # Before the approach the hand is well clear of every contact; at the palm
            # pose the opened fingers do not reach it yet; the squeeze goes past it.
            assert signed_distance(robot, at_pre, point) > 0.02, f'grasp {i} {c.finger}'
            assert signed_distance(robot, opened, point) > 1e-3, f'grasp {i} {c.finger}'
            assert signed_distance(robot, pressed, point) < -0.5e-3, f'grasp {i} {c.finger}'
