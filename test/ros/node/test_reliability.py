"""Reliability of the running node: limits, faults (SIGKILL, SIGTERM), a shared cache dir.

Every node here is a separate process over real DDS; the cache and the MCAP file are
checked with the readers users have (GraspCache, the plain mcap reader).
"""
from __future__ import annotations

import json
import signal

import pytest
import rclpy
from action_msgs.msg import GoalStatus
from grasp_planner_interfaces.action import ComputeGrasps
from grasp_planner_interfaces.srv import GetGrasps
from mcap.reader import make_reader
from rclpy.action import ActionClient

from grasp_planner_ros.core.lists.cache import GraspCache
from grasp_planner_ros.ros.bags.recording import read_messages

from ..conftest import (NodeProcess, call, goal_result, spin_until, start_goal, wait_for_service,
                        write_params)

LIMITED, FAULT = 'limited_planner', 'fault_planner'  # one node name per test: no cross-talk


def cache_entries_valid(folder) -> int:
    """Number of grasp-list entries in a cache folder; each must load (asserted)."""
    entries = sorted(folder.glob('*.json'))
    cache = GraspCache(folder)
    for entry in entries:
        assert cache.load(entry.stem) is not None, f'{entry} is not a valid entry'
    return len(entries)


@pytest.fixture(scope='module')
def limited(ros, node_dir):
    """A node with tight limits and nothing precomputed."""
    cache = node_dir / 'limited_cache'
    params = write_params(node_dir / 'limited.yaml', node_name=LIMITED, cache_dir=str(cache),
                          precompute_at_start='false', max_compute_seconds=0.2,
                          max_action_seconds=4.0, max_frames=30000,
                          max_grasps_per_response=50, max_concurrent_computations=1)
    proc = NodeProcess(params, node_dir / 'limited.log', name=LIMITED)
    client_node = rclpy.create_node('limits_client')
    client = wait_for_service(client_node, GetGrasps, f'/{LIMITED}/get_grasps')
    action = ActionClient(client_node, ComputeGrasps, f'/{LIMITED}/compute_grasps')
    assert action.wait_for_server(timeout_sec=30)
    yield proc, client_node, client, action, cache
    action.destroy()
    client_node.destroy_node()
    assert proc.stop() == 0, (node_dir / 'limited.log').read_text()


def test_limits_refuse_with_messages_naming_them(limited):
    proc, client_node, client, action, cache = limited
    slow = call(client_node, client, GetGrasps.Request(object_id='box', max_count=5),
                resend=False)
    assert not slow.success and 'time budget' in slow.message
    assert 'max_compute_seconds' in slow.message
    assert not list(cache.glob('*.json')), 'a stopped computation stored a list'
    many = call(client_node, client, GetGrasps.Request(object_id='box', max_count=51))
    assert not many.success and 'max_grasps_per_response' in many.message
    status, result = goal_result(client_node, start_goal(
        client_node, action, ComputeGrasps.Goal(object_id='box', positions=200,
                                                orientations=200)))
    assert status == GoalStatus.STATUS_ABORTED and 'max_frames' in result.message
    assert '40000 frames' in result.message

    # One long computation runs; a second one at the same time is refused.
    feedback: list = []
    long = start_goal(client_node, action, ComputeGrasps.Goal(
        object_id='box', positions=100, orientations=300), feedback)
    spin_until(client_node, lambda: feedback)
    status2, second = goal_result(client_node, start_goal(
        client_node, action, ComputeGrasps.Goal(object_id='mug')))
    assert status2 == GoalStatus.STATUS_ABORTED
    assert 'max_concurrent_computations' in second.message
    status, result = goal_result(client_node, long)
    assert status == GoalStatus.STATUS_ABORTED and 'time budget' in result.message
    assert 'max_action_seconds = 4 s' in result.message and result.seconds < 30
    assert not list(cache.glob('*.json'))

    # Within the limits everything works, and the node kept serving throughout.
    status, result = goal_result(client_node, start_goal(
        client_node, action, ComputeGrasps.Goal(object_id='box', positions=10,
                                                orientations=20)))
    assert status == GoalStatus.STATUS_SUCCEEDED and result.success, result.message
    assert cache_entries_valid(cache) == 1
    assert proc.proc.poll() is None


def test_sigkill_mid_computation_then_sigterm_and_restart(ros, tmp_path, spawned):
    cache, rec = tmp_path / 'cache', tmp_path / 'killed.mcap'
    params = write_params(tmp_path / 'p.yaml', node_name=FAULT, cache_dir=str(cache),
                          record_path=str(rec),
                          precompute_at_start='false', max_compute_seconds=0.0)
    client_node = rclpy.create_node('fault_client')
    proc = NodeProcess(params, tmp_path / 'killed.log', name=FAULT)
    spawned.append(proc)
    client = wait_for_service(client_node, GetGrasps, f'/{FAULT}/get_grasps')
    action = ActionClient(client_node, ComputeGrasps, f'/{FAULT}/compute_grasps')
    assert action.wait_for_server(timeout_sec=30)
    refused = call(client_node, client, GetGrasps.Request(object_id='box', max_count=3))
    assert not refused.success and 'computing is disabled' in refused.message
    status, result = goal_result(client_node, start_goal(
        client_node, action, ComputeGrasps.Goal(object_id='box')))
    assert status == GoalStatus.STATUS_SUCCEEDED, result.message
    feedback: list = []
    start_goal(client_node, action, ComputeGrasps.Goal(object_id='mug', positions=200,
                                                       orientations=100), feedback)
    spin_until(client_node, lambda: feedback and feedback[-1].frames_done > 0)
    proc.proc.send_signal(signal.SIGKILL)
    proc.proc.wait(30)

    # Nothing half-written: the one finished list is valid, the killed one is absent; the
    # recording holds everything up to its last complete chunk (the box goal's own result,
    # written last, may sit in the chunk the kill cut short).
    assert cache_entries_valid(cache) == 1
    records = list(read_messages(rec))
    topics = [r[0] for r in records]
    assert f'/{FAULT}/get_grasps/answers' in topics
    assert f'/{FAULT}/grasp_poses' in topics
    refused_rec = [r[2] for r in records if r[0] == f'/{FAULT}/get_grasps/answers']
    assert refused_rec[0].message == refused.message

    # A restarted node serves the finished list from the cache; SIGTERM closes the file.
    rec2 = tmp_path / 'restart.mcap'
    params.write_text(params.read_text().replace(str(rec), str(rec2)))
    proc = NodeProcess(params, tmp_path / 'restart.log', name=FAULT)
    spawned.append(proc)
    client = wait_for_service(client_node, GetGrasps, f'/{FAULT}/get_grasps')
    again = call(client_node, client, GetGrasps.Request(object_id='box', max_count=3))
    assert again.success and again.from_cache and len(again.grasps) == 3
    assert proc.stop(signal.SIGTERM) == 0, (tmp_path / 'restart.log').read_text()
    with open(rec2, 'rb') as handle:
        reader = make_reader(handle)
        summary = reader.get_summary()
        assert summary is not None  # footer and summary written: a complete file
        assert summary.statistics.message_count == len(list(reader.iter_messages())) > 0
    client_node.destroy_node()


def test_two_nodes_share_one_cache_dir(ros, tmp_path, spawned):
    cache = tmp_path / 'shared_cache'
    params = write_params(tmp_path / 'p.yaml', node_name='/**', cache_dir=str(cache),
                          max_compute_seconds=0.0)
    nodes = [NodeProcess(params, tmp_path / f'{n}.log', name=n)
             for n in ('planner_a', 'planner_b')]  # both compute box and mug at start
    spawned += nodes
    client_node = rclpy.create_node('shared_client')
    try:
        answers = {name: wait_for_service(client_node, GetGrasps, f'/{name}/get_grasps')
                   for name in ('planner_a', 'planner_b')}
        lists = {}
        for name, client in answers.items():
            for obj in ('box', 'mug'):
                resp = call(client_node, client, GetGrasps.Request(object_id=obj,
                                                                   max_count=1000))
                assert resp.success, resp.message
                lists[name, obj] = [(g.rank, g.quality, g.palm_pose.pose.position.x,
                                     list(g.joint_state.position)) for g in resp.grasps]
        for obj in ('box', 'mug'):
            assert lists['planner_a', obj] == lists['planner_b', obj]
        assert cache_entries_valid(cache) == 2
        assert not [p for p in cache.rglob('*.tmp')], 'temporary files left behind'
        for entry in cache.glob('*.json'):
            assert json.loads(entry.read_text())['format'] == 'grasp_planner_ros/cache_entry'
    finally:
        client_node.destroy_node()
        codes = [n.stop() for n in nodes]
    assert codes == [0, 0], [(tmp_path / f'{n}.log').read_text()
                             for n in ('planner_a', 'planner_b')]
