"""The node over real DDS: service, topics, action with feedback and cancel, bad requests."""
from __future__ import annotations

import subprocess
import threading
import time

import numpy as np
import pytest
import rclpy
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from action_msgs.msg import GoalStatus
from geometry_msgs.msg import PoseArray
from grasp_planner_interfaces.action import ComputeGrasps
from grasp_planner_interfaces.srv import GetGrasps, SelectGrasps
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from shape_msgs.msg import SolidPrimitive
from visualization_msgs.msg import MarkerArray

from grasp_planner_ros.ros.messages.packed import unpack_grasps
from grasp_planner_ros.ros.node.topics import LATCHED

from ..conftest import (BIN, NodeProcess, call, goal_result, listed_ranks, spin_until,
                        start_goal, wait_for_service, write_params)

SERVICE = '/grasp_planner/get_grasps'


@pytest.fixture(scope='module')
def node(default_node):
    client_node = rclpy.create_node('test_client')
    client = wait_for_service(client_node, GetGrasps, SERVICE)
    yield default_node, client_node, client
    client_node.destroy_node()


@pytest.fixture(scope='module')
def select_client(node):
    """A ~/select_grasps client of the module's node, once the service is up."""
    _, client_node, _ = node
    return wait_for_service(client_node, SelectGrasps, '/grasp_planner/select_grasps')


def latest(client_node, msg_type, topic, stamp, timeout=20.0):
    """The message of ``stamp`` a fresh transient-local subscriber gets on ``topic``.

    The topics follow the answer (sent by the node's own thread): wait for its stamp (a
    MarkerArray's: its first marker's).
    """
    got = []

    def answered() -> bool:
        msg = got[-1] if got else None
        header = getattr(msg, 'header', None) or (msg.markers[0].header if msg and msg.markers
                                                  else None)
        return header is not None and header.stamp == stamp
    sub = client_node.create_subscription(msg_type, topic, got.append, LATCHED)
    try:
        spin_until(client_node, answered, timeout, f'the message of the answer on {topic}')
    finally:
        client_node.destroy_subscription(sub)
    return got[-1]


def test_service_returns_sorted_list_and_topics_match(node):
    _, client_node, client = node
    resp = call(client_node, client, GetGrasps.Request(object_id='box', max_count=8))
    assert resp.success, resp.message
    assert 0 < len(resp.grasps) <= 8 and resp.total_count >= len(resp.grasps)
    assert [g.rank for g in resp.grasps] == list(range(len(resp.grasps)))
    qualities = [g.quality for g in resp.grasps]
    assert qualities == sorted(qualities, reverse=True)
    g0 = resp.grasps[0]
    assert g0.palm_pose.header.frame_id == 'box_frame'
    assert len(g0.contacts) >= 3 and len(g0.joint_state.name) == 17
    q = g0.palm_pose.pose.orientation
    assert abs(q.x ** 2 + q.y ** 2 + q.z ** 2 + q.w ** 2 - 1) < 1e-9
    stamp = g0.palm_pose.header.stamp
    poses = latest(client_node, PoseArray, '/grasp_planner/grasp_poses', stamp)
    assert poses.header.frame_id == 'box_frame'
    assert len(poses.poses) == min(100, resp.total_count)  # topic_grasp_count
    assert [(p.position.x, p.orientation.w) for p in poses.poses[:len(resp.grasps)]] == \
        [(g.palm_pose.pose.position.x, g.palm_pose.pose.orientation.w) for g in resp.grasps]
    markers = latest(client_node, MarkerArray, '/grasp_planner/grasp_markers', stamp)
    hand = [m for m in markers.markers if m.ns == 'hand_0']
    assert len(hand) > 10 and all(m.header.frame_id == 'box_frame' for m in hand)
    assert {m.ns for m in markers.markers} >= {'palm', 'contacts', 'friction_cones'}


def test_packed_answer_holds_the_same_grasps(node):
    _, client_node, client = node
    plain = call(client_node, client, GetGrasps.Request(object_id='mug', max_count=30))
    packed = call(client_node, client, GetGrasps.Request(object_id='mug', max_count=30,
                                                         packed=True))
    assert plain.success and packed.success, packed.message
    assert not packed.grasps and len(packed.packed_grasps.ranks) == len(plain.grasps) > 3
    assert packed.packed_grasps.header.frame_id == 'mug_frame'
    unpacked = unpack_grasps(packed.packed_grasps)
    for a, b in zip(unpacked, plain.grasps):
        assert (a.id, a.rank, a.quality) == (b.id, b.rank, b.quality)
        assert a.palm_pose.pose == b.palm_pose.pose
        assert a.palm_pose.header.frame_id == b.palm_pose.header.frame_id
        assert list(a.joint_state.name) == list(b.joint_state.name)
        assert list(a.joint_state.position) == list(b.joint_state.position)
        assert a.contacts == b.contacts


def test_bad_requests_fail_clearly_and_node_keeps_serving(node):
    proc, client_node, client = node
    unknown = call(client_node, client, GetGrasps.Request(object_id='../../etc/passwd',
                                                          max_count=5))
    assert not unknown.success and 'unknown object id' in unknown.message
    zero = call(client_node, client, GetGrasps.Request(object_id='box', max_count=0))
    assert not zero.success and 'max_count' in zero.message
    empty = call(client_node, client, GetGrasps.Request(object_id='', max_count=5))
    assert not empty.success
    good = call(client_node, client, GetGrasps.Request(object_id='mug', max_count=3))
    assert good.success and len(good.grasps) == 3 and good.from_cache
    assert proc.proc.poll() is None


def test_every_answer_has_a_fresh_stamp(node):
    _, client_node, client = node
    first = call(client_node, client, GetGrasps.Request(object_id='box', max_count=4))
    time.sleep(0.3)
    second = call(client_node, client, GetGrasps.Request(object_id='box', max_count=4))
    assert first.success and second.success and second.from_cache

    def stamps(resp):
        return {(h.stamp.sec, h.stamp.nanosec) for g in resp.grasps
                for h in (g.palm_pose.header, g.joint_state.header, g.grasp_posture.header)}
    assert len(stamps(first)) == len(stamps(second)) == 1  # one stamp per answer
    (s1, n1), = stamps(first)
    (s2, n2), = stamps(second)
    assert (s2 + n2 * 1e-9) - (s1 + n1 * 1e-9) >= 0.25
    assert abs(time.time() - (s2 + n2 * 1e-9)) < 5.0


def test_two_clients_at_once_get_complete_answers(node):
    _, client_node, client = node
    other = rclpy.create_node('test_client_2')
    client2 = other.create_client(GetGrasps, SERVICE)
    assert client2.wait_for_service(timeout_sec=20)
    results = {}

    def ask(name, n, c, obj, count):
        executor = SingleThreadedExecutor()
        fut = c.call_async(GetGrasps.Request(object_id=obj, max_count=count))
        rclpy.spin_until_future_complete(n, fut, executor=executor, timeout_sec=60)
        results[name] = fut.result()
        executor.shutdown()

    threads = [threading.Thread(target=ask, args=('a', client_node, client, 'box', 50)),
               threading.Thread(target=ask, args=('b', other, client2, 'mug', 40))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    other.destroy_node()
    assert results['a'].success and results['b'].success
    assert results['a'].grasps[0].palm_pose.header.frame_id == 'box_frame'
    assert results['b'].grasps[0].palm_pose.header.frame_id == 'mug_frame'
    assert len(results['a'].grasps) == min(50, results['a'].total_count)
    assert len(results['b'].grasps) == min(40, results['b'].total_count)


def test_action_reports_progress_and_result(node):
    _, client_node, _ = node
    action = ActionClient(client_node, ComputeGrasps, '/grasp_planner/compute_grasps')
    assert action.wait_for_server(timeout_sec=20)
    feedback = []
    handle = start_goal(client_node, action, ComputeGrasps.Goal(
        object_id='box', positions=20, orientations=40), feedback)
    status, result = goal_result(client_node, handle)
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    assert result.success and result.grasp_count > 0
    assert feedback and feedback[-1].frames_done == feedback[-1].frames_total > 0
    done = [f.frames_done for f in feedback]
    assert done == sorted(done)
    action.destroy()


def test_action_cancel_and_unknown_object(node):
    proc, client_node, client = node
    action = ActionClient(client_node, ComputeGrasps, '/grasp_planner/compute_grasps')
    assert action.wait_for_server(timeout_sec=20)
    feedback = []
    handle = start_goal(client_node, action, ComputeGrasps.Goal(
        object_id='mug', positions=300, orientations=500), feedback)
    spin_until(client_node, lambda: feedback, what='feedback before the cancel')
    cancel = handle.cancel_goal_async()
    rclpy.spin_until_future_complete(client_node, cancel, timeout_sec=30)
    status, result = goal_result(client_node, handle, 60)
    assert status == GoalStatus.STATUS_CANCELED
    assert 'canceled' in result.message
    status, result = goal_result(client_node, start_goal(
        client_node, action, ComputeGrasps.Goal(object_id='nope')), 30)
    assert status == GoalStatus.STATUS_ABORTED
    assert 'unknown object id' in result.message
    again = call(client_node, client, GetGrasps.Request(object_id='mug', max_count=2))
    assert again.success and proc.proc.poll() is None
    action.destroy()


@pytest.mark.parametrize('override,message', [
    ({'hand_description': 'no_such_hand.yaml'}, 'hand_description'),
    ({'positions': 0}, 'positions'),
    ({'friction': 0.9}, 'friction'),
    ({'contact_model': 'voxels'}, 'contact_model'),
    ({'ranking': 'best'}, 'ranking'),
    ({'physics_top': -1}, 'physics_top'),
])
def test_bad_parameters_stop_the_node_with_a_message(tmp_path, override, message):
    params = write_params(tmp_path / 'p.yaml', cache_dir=str(tmp_path / 'c'), **override)
    r = subprocess.run([str(BIN / 'grasp_planner_node'), '--ros-args', '--params-file',
                        str(params)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert message in r.stderr and 'Traceback' not in r.stderr


def test_missing_mesh_parameter(tmp_path):
    params = write_params(tmp_path / 'p.yaml', cache_dir=str(tmp_path / 'c'))
    params.write_text(params.read_text().replace('mesh: box.stl', 'mesh: /nope/box.stl'))
    r = subprocess.run([str(BIN / 'grasp_planner_node'), '--ros-args', '--params-file',
                        str(params)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2
    assert 'objects.box.mesh' in r.stderr and 'not found' in r.stderr


TEXT = st.text(st.characters(blacklist_categories=('Cs',), blacklist_characters='\x00'),
               max_size=40)
IDS = st.one_of(st.sampled_from(['box', 'mug', '', '../../etc/passwd', '/etc/passwd',
                                 'box/../mug', 'box ', 'BOX']), TEXT)
COUNTS = st.one_of(st.integers(0, 2 ** 32 - 1), st.sampled_from([0, 1, 10000, 10001]))
ANY_FLOAT = st.one_of(st.floats(width=64), st.sampled_from([0.0, 1.0, -1.0, 1e308]))
POSE = st.one_of(st.lists(ANY_FLOAT, min_size=7, max_size=7),
                 st.just([0.0, 0.0, 0.5, 0.0, 0.0, 0.0, 1.0]),
                 st.just([0.3, -0.1, 0.0, 0.0, 0.7071068, 0.0, 0.7071068]))
FUZZ = settings(max_examples=60, deadline=None,
                suppress_health_check=[HealthCheck.function_scoped_fixture])


@FUZZ
@given(object_id=IDS, count=COUNTS, packed=st.booleans())
def test_random_get_requests_are_all_answered(node, object_id, count, packed):
    proc, client_node, client = node
    resp = call(client_node, client, GetGrasps.Request(object_id=object_id, max_count=count,
                                                       packed=packed), timeout=30)
    valid = object_id in ('box', 'mug') and 0 < count <= 10000
    assert resp.success == valid, resp.message
    assert resp.message
    if valid:
        got = len(resp.packed_grasps.ranks) if packed else len(resp.grasps)
        assert got == min(count, resp.total_count)
    assert proc.proc.poll() is None


@FUZZ
@given(object_id=st.sampled_from(['box', 'mug', 'nope']), frame=st.sampled_from(['world', '']),
       pose=POSE, prims=st.lists(st.tuples(st.integers(0, 6), st.lists(ANY_FLOAT, max_size=3),
                                           POSE), max_size=3),
       distance=ANY_FLOAT, count=COUNTS, use_arm=st.booleans(),
       samples=st.integers(0, 2000))
def test_random_select_requests_are_all_answered(node, select_client, object_id, frame, pose,
                                                 prims, distance, count, use_arm, samples):
    proc, client_node, _ = node
    req = SelectGrasps.Request(object_id=object_id, max_count=count, approach_distance=distance,
                               use_arm=use_arm, base_samples=samples)
    req.object_pose.header.frame_id = frame
    p = req.object_pose.pose
    (p.position.x, p.position.y, p.position.z, p.orientation.x, p.orientation.y,
     p.orientation.z, p.orientation.w) = pose
    for kind, dims, where in prims:
        req.primitives.append(SolidPrimitive(type=kind, dimensions=dims))
        pp = type(p)()
        (pp.position.x, pp.position.y, pp.position.z, pp.orientation.x, pp.orientation.y,
         pp.orientation.z, pp.orientation.w) = where
        req.primitive_poses.append(pp)
    resp = call(client_node, select_client, req, timeout=30)
    assert resp.message
    norm = float(np.linalg.norm(pose[3:]))
    if not np.all(np.isfinite(pose)) or abs(norm - 1) > 1e-3 or not frame:
        assert not resp.success, resp.message
    if object_id == 'nope' or count == 0 or count > 10000:
        assert not resp.success
    if resp.success:  # a valid request: its answer is consistent with it
        assert len(resp.grasps) <= count and resp.examined >= len(resp.grasps)
        assert all(g.palm_pose.header.frame_id == frame for g in resp.grasps)
        listed = listed_ranks(resp)  # rank order but for free fingers moved (last)
        assert listed == sorted(listed)
    assert 'internal error' not in resp.message
    assert proc.proc.poll() is None


FIELD = st.tuples(st.sampled_from(['x', 'y', 'z', 'rgb']), st.integers(0, 40),
                  st.integers(0, 9), st.integers(0, 3))


@FUZZ
@given(fields=st.lists(FIELD, max_size=5), width=st.integers(0, 40), height=st.integers(0, 3),
       step=st.integers(0, 48), pad=st.integers(-4, 8), cut=st.integers(-8, 8),
       frame=st.sampled_from(['world', 'camera', '']), clearance=ANY_FLOAT,
       values=st.sampled_from(['normal', 'nan', 'huge']))
def test_random_clouds_are_all_answered(node, select_client, fields, width, height, step, pad,
                                        cut, frame, clearance, values):
    """Malformed and odd PointCloud2 scene clouds: each gets an answer, the node stays up."""
    from sensor_msgs.msg import PointCloud2, PointField
    proc, client_node, _ = node
    req = SelectGrasps.Request(object_id='box', max_count=5, cloud_clearance=clearance)
    req.object_pose.header.frame_id = 'world'
    req.object_pose.pose.position.z = 0.5
    req.object_pose.pose.orientation.w = 1.0
    row = max(width * step + pad, 0)
    fill = {'normal': 0.3, 'nan': float('nan'), 'huge': 1e30}[values]
    data = (np.full(max(row * height + cut, 0) // 4 + 1, fill, dtype='<f4').tobytes()
            [:max(row * height + cut, 0)])
    req.scene_cloud = PointCloud2(
        height=height, width=width, point_step=step, row_step=row, data=data,
        fields=[PointField(name=n, offset=o, datatype=t, count=c) for n, o, t, c in fields])
    req.scene_cloud.header.frame_id = frame
    resp = call(client_node, select_client, req, timeout=30)
    assert resp.message and 'internal error' not in resp.message, resp.message
    if width * height and frame != 'world':
        assert not resp.success and 'frame' in resp.message
    if resp.success:
        assert all(g.palm_pose.header.frame_id == 'world' for g in resp.grasps)
    assert proc.proc.poll() is None


def test_contact_model_parameter_reaches_the_planner(ros, tmp_path, spawned):
    """A node set to the paper's sphere model and ranking serves the list plan() gives."""
    from grasp_planner_ros.core.search.planner import PlannerParams, plan

    from ...conftest import SHIPPED_OBJECTS
    params = write_params(tmp_path / 'p.yaml', node_name='/**', object_ids="['box']",
                          contact_model='spheres', ranking='paper',
                          cache_dir=str(tmp_path / 'c'))
    proc = NodeProcess(params, tmp_path / 'node.log', name='spheres_planner')
    spawned.append(proc)
    client_node = rclpy.create_node('spheres_client')
    try:
        client = wait_for_service(client_node, GetGrasps, '/spheres_planner/get_grasps')
        resp = call(client_node, client, GetGrasps.Request(object_id='box', max_count=10000))
        assert resp.success, resp.message
    finally:
        client_node.destroy_node()
        assert proc.stop() == 0, (tmp_path / 'node.log').read_text()
    lists = {(model, ranking): plan('sah_right', SHIPPED_OBJECTS / 'box.stl', 1.0,
                                    PlannerParams(positions=25, orientations=30,
                                                  contact_model=model, ranking=ranking))
             for model, ranking in (('spheres', 'paper'), ('reach', 'paper'),
                                    ('spheres', 'robust'))}
    served = [(round(g.quality, 9), round(g.palm_pose.pose.position.x, 9)) for g in resp.grasps]
    expected = {model: [(round(g.quality, 9), round(g.palm_pose['position'][0], 9))
                        for g in result.grasps] for model, result in lists.items()}
    assert served == expected['spheres', 'paper'] and served != expected['reach', 'paper']
    assert served != expected['spheres', 'robust']  # the ranking parameter reached it too
