"""The node's job processes over real DDS: heavy work outside the node's own process.

- Cheap requests are answered while the heavy ones run: get_grasps keeps answering
  during two arm selections and a computation, all of them in job processes (children
  of the node, seen in /proc), and each heavy request gets its own answer.
- A job process killed in the middle of a selection: that request is answered with an
  error naming the death, the process is replaced, the next selection is served.
- SIGKILL of the node leaves no job process behind (SIGINT and SIGTERM: test_shutdown).
- The latched topics exist before the first list is served.
"""
from __future__ import annotations

import os
import signal
import threading
import time

import pytest
import rclpy
from grasp_planner_interfaces.action import ComputeGrasps
from grasp_planner_interfaces.srv import GetGrasps, SelectGrasps
from rclpy.action import ActionClient

from ...processes import children, wait_gone
from ..conftest import (NodeProcess, call, goal_result, spin_until, start_goal, wait_for_service,
                        write_params)
from .test_shutdown import hopeless

NAME = 'jobs_planner'
TOPICS = ('grasp_poses', 'grasp_joint_states', 'pre_grasp_poses', 'pre_grasp_joint_states',
          'squeeze_joint_states', 'grasp_markers', 'grasp_list_info')


@pytest.fixture(scope='module')
def busy_node(ros, node_dir, list_cache):
    """A node allowing two arm selections at once, with four job processes."""
    params = write_params(node_dir / 'jobs.yaml', node_name='/**', cache_dir=str(list_cache),
                          max_arm_selections=2, job_processes=4)
    proc = NodeProcess(params, node_dir / 'jobs.log', name=NAME)
    proc.wait_ready()
    client = rclpy.create_node('jobs_client')
    yield proc, client
    client.destroy_node()
    assert proc.stop() == 0, proc.log.read_text()


def _in_thread(target, answers: dict, key: str) -> threading.Thread:
    def run() -> None:
        other = rclpy.create_node(f'jobs_{key}_client')
        try:
            answers[key] = target(other)
        finally:
            other.destroy_node()
    thread = threading.Thread(target=run)
    thread.start()
    return thread


def test_get_grasps_answers_while_arm_selections_and_a_computation_run(busy_node):
    proc, client = busy_node
    get = wait_for_service(client, GetGrasps, f'/{NAME}/get_grasps')
    assert call(client, get, GetGrasps.Request(object_id='mug', max_count=5)).success
    workers = children(proc.proc.pid)
    assert len(workers) == 4, workers

    def select(node):
        srv = wait_for_service(node, SelectGrasps, f'/{NAME}/select_grasps', 30)
        return call(node, srv, hopeless(), resend=False)

    def compute(node):
        action = ActionClient(node, ComputeGrasps, f'/{NAME}/compute_grasps')
        assert action.wait_for_server(timeout_sec=30)
        handle = start_goal(node, action, ComputeGrasps.Goal(object_id='box', positions=40,
                                                             orientations=44))
        return goal_result(node, handle)
    answers: dict = {}
    threads = [_in_thread(select, answers, 'a'), _in_thread(select, answers, 'b'),
               _in_thread(compute, answers, 'compute')]
    time.sleep(0.5)
    latencies, busy_seen = [], 0
    while any(t.is_alive() for t in threads[:2]):
        busy_seen = max(busy_seen, sum(_running(p) for p in workers))
        start = time.monotonic()
        assert call(client, get, GetGrasps.Request(object_id='box', max_count=100)).success
        latencies.append(time.monotonic() - start)
    for t in threads:
        t.join(300)
    for key in 'ab':
        assert answers[key].success and answers[key].stopped_early, answers[key].message
    status, result = answers['compute']
    assert result.success and result.grasp_count > 0, result.message
    # The heavy work ran in the job processes: several of them busy at once.
    assert busy_seen >= 2, busy_seen
    # Answered all along (a node busy in its own process answered 1 or 2 in 3 s; here 9
    # with two benchmarks beside the suite, 10 and more on a quiet machine): the bound is
    # on behaviour, the latency figures are the benchmark's (bench_node.py).
    assert len(latencies) >= 5 and sorted(latencies)[len(latencies) // 2] < 0.5, latencies


def _running(pid: int) -> bool:
    """The process is on a core or waiting for one (state R), from /proc."""
    try:
        with open(f'/proc/{pid}/stat') as f:
            return f.read().rsplit(')', 1)[1].split()[0] == 'R'
    except FileNotFoundError:
        return False


def test_a_job_process_killed_mid_selection_is_an_error_answer_and_is_replaced(busy_node):
    proc, client = busy_node
    workers = children(proc.proc.pid)
    answers: dict = {}

    def select(node):
        srv = wait_for_service(node, SelectGrasps, f'/{NAME}/select_grasps', 30)
        return call(node, srv, hopeless(), resend=False, timeout=60)
    thread = _in_thread(select, answers, 'killed')
    deadline = time.monotonic() + 30
    while not any(_running(p) for p in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    for pid in workers:
        os.kill(pid, signal.SIGKILL)
    thread.join(60)
    assert not thread.is_alive(), 'the request was never answered'
    answer = answers['killed']
    assert not answer.success and 'ended with exit -9' in answer.message, answer.message
    assert wait_gone(workers) == set()
    deadline = time.monotonic() + 60
    while len(children(proc.proc.pid)) < 4 and time.monotonic() < deadline:
        time.sleep(0.2)
    replaced = children(proc.proc.pid)
    log = proc.log.read_text()[-4000:]
    assert len(replaced) == 4 and not replaced & workers, (replaced, workers, log)
    srv = wait_for_service(client, SelectGrasps, f'/{NAME}/select_grasps')
    plain = SelectGrasps.Request(object_id='mug', max_count=3)
    plain.object_pose.header.frame_id = 'world'
    plain.object_pose.pose.orientation.w = 1.0
    again = call(client, srv, plain, timeout=60)
    assert again.success and again.grasps, again.message
    assert 'job process' in proc.log.read_text()  # the node said it replaced them


def test_sigkill_of_the_node_leaves_no_job_process(ros, tmp_path):
    params = write_params(tmp_path / 'p.yaml', node_name='/**', object_ids="['box']",
                          precompute_at_start='false', cache_dir=str(tmp_path / 'c'),
                          job_processes=3)
    proc = NodeProcess(params, tmp_path / 'kill.log', name='killed_planner')
    try:
        deadline = time.monotonic() + 60
        while len(children(proc.proc.pid)) < 3 and time.monotonic() < deadline:
            time.sleep(0.2)
        workers = children(proc.proc.pid)
        assert len(workers) == 3, proc.log.read_text()
        proc.proc.kill()
        proc.proc.wait()
        assert wait_gone(workers) == set()
    finally:
        if proc.proc.poll() is None:
            proc.proc.kill()


def test_latched_topics_exist_before_the_first_list_is_served(ros, tmp_path):
    params = write_params(tmp_path / 'p.yaml', node_name='/**', object_ids="['box']",
                          precompute_at_start='false', cache_dir=str(tmp_path / 'c'))
    proc = NodeProcess(params, tmp_path / 'topics.log', name='fresh_planner')
    client = rclpy.create_node('topics_client')
    try:
        wait_for_service(client, GetGrasps, '/fresh_planner/get_grasps', 60)
        wanted = {f'/fresh_planner/{t}' for t in TOPICS}

        def published() -> bool:
            return all(client.get_publishers_info_by_topic(t) for t in wanted)
        spin_until(client, published, 30, 'publishers of every latched topic')
    finally:
        client.destroy_node()
        assert proc.stop() == 0, proc.log.read_text()
