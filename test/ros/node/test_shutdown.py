"""Time budgets, shutdown in every state, input bounds: no slow request stalls the others.

- A hopeless arm scene (the arm's base ring below the table top) answers within its
  budget with ``stopped_early``, while get_grasps keeps answering and a second arm
  selection is refused at once.
- SIGINT and SIGTERM end the node within seconds, 20 times: idle, computing, serving;
  each recording is complete (rosbags reads it through its summary) and no job process
  of the node is left.
- 1000 random select requests with values from ordinary to absurd: no internal error,
  no success for a pose beyond max_distance.
"""
from __future__ import annotations

import random
import signal
import threading
import time

import pytest
import rclpy
from grasp_planner_interfaces.action import ComputeGrasps
from grasp_planner_interfaces.srv import GetGrasps, SelectGrasps
from rclpy.action import ActionClient
from rclpy.executors import SingleThreadedExecutor
from shape_msgs.msg import SolidPrimitive

from ...processes import descendants, wait_gone
from ..conftest import NodeProcess, call, spin_until, start_goal, wait_for_service, write_params

NODE = '/grasp_planner'
CYCLE = '/cycle_planner'  # the nodes started and stopped, beside the module's node


@pytest.fixture(scope='module')
def clients(default_node):
    node = rclpy.create_node('budget_client')
    yield (node, wait_for_service(node, GetGrasps, f'{NODE}/get_grasps'),
           wait_for_service(node, SelectGrasps, f'{NODE}/select_grasps'))
    node.destroy_node()


def hopeless(samples: int = 1000) -> SelectGrasps.Request:
    """The mug on a table top at z = 0.5; the arm's base ring at z = 0, under the table."""
    req = SelectGrasps.Request(object_id='mug', max_count=5, use_arm=True,
                               base_ring_min=0.3, base_ring_max=0.9, base_samples=samples)
    req.object_pose.header.frame_id = 'world'
    req.object_pose.pose.position.z = 0.5
    req.object_pose.pose.orientation.w = 1.0
    req.use_support_plane = True
    req.support_plane.coef = [0.0, 0.0, 1.0, -0.45]  # z < 0.45 is solid
    return req


def test_hopeless_arm_request_stops_at_its_budget_and_others_keep_their_latency(clients):
    node, get, select = clients
    assert call(node, get, GetGrasps.Request(object_id='mug', max_count=5)).success
    answers = {}

    def slow() -> None:
        other = rclpy.create_node('hopeless_client')
        client = other.create_client(SelectGrasps, f'{NODE}/select_grasps')
        assert client.wait_for_service(timeout_sec=30)
        start = time.monotonic()
        answers['slow'] = call(other, client, hopeless(), resend=False)
        answers['slow_seconds'] = time.monotonic() - start
        other.destroy_node()
    thread = threading.Thread(target=slow)
    thread.start()
    time.sleep(0.5)  # the hopeless request is running
    second = call(node, select, hopeless(10), resend=False)
    latencies = []
    while thread.is_alive():
        start = time.monotonic()
        assert call(node, get, GetGrasps.Request(object_id='box', max_count=20)).success
        latencies.append(time.monotonic() - start)
    thread.join()
    slow_answer = answers['slow']
    assert slow_answer.success and slow_answer.stopped_early, slow_answer.message
    assert 'stopped early' in slow_answer.message and not slow_answer.grasps
    assert answers['slow_seconds'] < 3.0 + 1.5  # max_select_arm_seconds and the transport
    assert not second.success and 'max_arm_selections' in second.message
    # Answered all along: the selection runs in a job process. A bound on behaviour (the
    # median of several answers), not on speed: latency figures are bench_node.py's.
    assert len(latencies) >= 5 and sorted(latencies)[len(latencies) // 2] < 0.5, latencies


class NoFirstAnswer(AssertionError):
    """A fresh node never answered its first request."""


def _state_cycle(tmp_path, i: int, state: str, sig: int, node) -> None:
    """Start a node, bring it to ``state``, stop it with ``sig``; check exit and recording.

    Each start has its own node name: a client of the previous start's name could be
    matched by that node's endpoints while DDS still lists them, and send its first
    request to a node that is gone. Any failure shows the node's log.
    """
    rec = tmp_path / f'cycle{i}.mcap'
    name = f'{CYCLE}_{i}'
    params = write_params(tmp_path / f'p{i}.yaml', node_name='/**',
                          cache_dir=str(tmp_path / 'cache'), record_path=str(rec),
                          object_ids="['box']", precompute_at_start='false', positions=10,
                          orientations=12)
    proc = NodeProcess(params, tmp_path / f'cycle{i}.log', name=name[1:])
    made: list = []
    try:
        get = wait_for_service(node, GetGrasps, f'{name}/get_grasps', 60)
        made.append(get)
        try:
            first = call(node, get, GetGrasps.Request(object_id='box', max_count=3))
        except AssertionError as exc:
            raise NoFirstAnswer(str(exc)) from exc
        assert first.success
        if state == 'computing':
            action = ActionClient(node, ComputeGrasps, f'{name}/compute_grasps')
            made.append(action)
            assert action.wait_for_server(timeout_sec=30)
            feedback: list = []
            start_goal(node, action, ComputeGrasps.Goal(object_id='box', positions=300,
                                                        orientations=300), feedback)
            spin_until(node, lambda: feedback, 60, 'feedback of the long goal')
        elif state == 'serving':
            select = wait_for_service(node, SelectGrasps, f'{name}/select_grasps', 30)
            made.append(select)
            for _ in range(6):
                select.call_async(hopeless(1000))
            executor = SingleThreadedExecutor()
            executor.add_node(node)
            executor.spin_once(timeout_sec=0.3)
            executor.remove_node(node)
            executor.shutdown()
        workers = descendants(proc.proc.pid)
        assert len(workers) >= 2, f'job processes: {workers}'
        start = time.monotonic()
        code = proc.stop(sig, timeout=15.0)
        took = time.monotonic() - start
        assert code == 0, f'exit {code}'
        assert took < 12.0, f'{took:.1f} s to stop'
        assert wait_gone(workers) == set(), 'job processes left behind'
    except (AssertionError, TimeoutError) as exc:
        alive = proc.proc.poll() is None
        if alive:  # the node's threads into its log (faulthandler on SIGUSR1): where it waits
            proc.proc.send_signal(signal.SIGUSR1)
            time.sleep(1.0)
        raise (NoFirstAnswer if isinstance(exc, NoFirstAnswer) else AssertionError)(
            f'cycle {i} ({state}, signal {sig}): {exc}; node '
            f'{"running" if alive else f"exited {proc.proc.returncode}"}'
            f', its log:\n{proc.log.read_text()}') from exc
    finally:
        if proc.proc.poll() is None:
            proc.proc.kill()
        for client in made:
            if isinstance(client, ActionClient):
                client.destroy()
            else:
                node.destroy_client(client)
    from rosbags.highlevel import AnyReader
    with AnyReader([rec]) as reader:  # complete: summary and footer written
        assert sum(1 for _ in reader.messages()) > 0


def test_sigint_and_sigterm_end_the_node_in_every_state_20_times(ros, tmp_path):
    """Twenty cycles; a cycle whose first request got no answer runs once more, anew.

    Rarely a fresh Fast DDS participant links one way only (conftest's shared-memory
    clean-up makes it rarer, not impossible): the node then never sees the request, which
    is not what this test is about. That cycle then runs again with a new node; every
    check of the repeated cycle must pass, and a second lost first request fails.
    """
    node = rclpy.create_node('shutdown_client')
    try:
        for i in range(20):
            state = ('idle', 'computing', 'serving')[i % 3]
            sig = (signal.SIGINT, signal.SIGTERM)[i % 2]
            try:
                _state_cycle(tmp_path, i, state, sig, node)
            except NoFirstAnswer:
                _state_cycle(tmp_path, i + 100, state, sig, node)
    finally:
        node.destroy_node()


def _random_request(rng: random.Random) -> tuple[SelectGrasps.Request, bool]:
    """A select request; True when some position or distance is beyond max_distance."""
    def number() -> float:
        return rng.choice([0.0, 0.1, -0.3, 1.0, 50.0, 150.0, -1e6, 1e300, float('inf'),
                           float('nan'), rng.uniform(-2, 2)])
    req = SelectGrasps.Request(object_id=rng.choice(['box', 'mug', 'nope']),
                               max_count=rng.choice([0, 1, 5, 10001]),
                               approach_distance=rng.choice([0.0, 0.05, 3.0, -1.0, 1e300]))
    req.object_pose.header.frame_id = rng.choice(['world', 'world', ''])
    p = req.object_pose.pose
    p.position.x, p.position.y, p.position.z = number(), number(), number()
    p.orientation.w = rng.choice([1.0, 1.0, 0.0, 2.0])
    far = max(abs(p.position.x), abs(p.position.y), abs(p.position.z)) > 100.0
    for _ in range(rng.choice([0, 0, 1, 3])):
        req.primitives.append(SolidPrimitive(type=rng.choice([1, 2, 3, 9]),
                                             dimensions=[abs(number()), 0.1, 0.1]))
        pose = type(p)()
        pose.position.x, pose.orientation.w = number(), 1.0
        far |= not abs(pose.position.x) <= 100.0
        req.primitive_poses.append(pose)
    if rng.random() < 0.2:
        req.use_arm = True
        req.base_ring_min, req.base_ring_max = 0.3, rng.choice([float('inf'), 1e300, 500.0])
        far = True
    return req, far


def test_a_thousand_random_requests_no_internal_error_no_absurd_success(clients):
    node, _, select = clients
    rng = random.Random(20)
    successes = 0
    for _ in range(1000):
        req, far = _random_request(rng)
        answer = call(node, select, req, timeout=30)
        assert 'internal error' not in answer.message, answer.message
        assert answer.message
        if far:
            assert not answer.success, answer.message
        successes += answer.success
    assert successes > 0  # the ordinary requests among them are served
