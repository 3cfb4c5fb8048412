"""Fixtures: the node as a separate process from its console script, and a client node.

Every test session uses its own ROS domain id, limited to localhost, so that parallel
runs and other ROS graphs on the machine do not interfere. Before a node starts (and
before the test process's own participant), Fast DDS's zombie shared-memory files are
removed (``fastdds shm clean``: only those no live process holds): the suite kills nodes
on purpose (SIGKILL), each leaves its port segment in /dev/shm, and a later participant
that reuses a zombie port got a one-way link, discovered but never served (a cycle of
test_shutdown.py saw its first request unanswered for 120 s, the node's log showing it
up, rarely). Fast DDS ignores FASTDDS_BUILTIN_TRANSPORTS
under ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST (measured: the SHM ports stay mapped).
"""
from __future__ import annotations

import os
import random
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(50, 99)))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

import rclpy  # noqa: E402  (after the environment is set)
from rclpy.action import ActionClient  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue  # noqa: E402
from rcl_interfaces.srv import SetParameters  # noqa: E402

from grasp_planner_ros.ros.clients.client import call_service  # noqa: E402

BIN = Path(sys.executable).parent
BUSY = ('is computing', 'computation(s) already running')  # answers of a busy node


def write_params(path: Path, node_name: str = 'grasp_planner', **overrides) -> Path:
    """A params file for a small, fast node (box and mug, few frames, 2 job processes).

    ``node_name``: the node the parameters are for ('/**' for any node). Two job
    processes instead of the default three: the suite starts some fifty nodes, and each
    job process imports the planner (about 1 s of CPU).
    """
    values = {'hand_description': 'sah_right', 'object_ids': "['box', 'mug']",
              'positions': 25, 'orientations': 30, 'precompute_at_start': 'true',
              'job_processes': 2,
              'max_compute_seconds': 60.0, 'record_path': "''", 'cache_dir': "''"}
    values.update(overrides)
    lines = [f'{node_name}:', '  ros__parameters:']
    lines += [f'    {k}: {v}' for k, v in values.items()]
    lines += ['    objects:', '      box: {mesh: box.stl, frame_id: box_frame}',
              '      mug: {mesh: mug.obj, frame_id: mug_frame}']
    path.write_text('\n'.join(lines) + '\n')
    return path


def clean_zombie_shm() -> None:
    """Remove the shared-memory files of dead Fast DDS participants (module doc)."""
    subprocess.run([str(BIN / 'fastdds'), 'shm', 'clean'], capture_output=True, timeout=60,
                   check=True)


class NodeProcess:
    """grasp_planner_node started from its console script."""

    EXECUTABLE = 'grasp_planner_node'

    def __init__(self, params: Path, log: Path, name: str = 'grasp_planner') -> None:
        self.log = log
        clean_zombie_shm()
        # A crash (a rare SIGSEGV at shutdown under load) prints its Python stack
        # into the log, which the failing assertion shows.
        self.proc = subprocess.Popen(
            [str(BIN / self.EXECUTABLE), '--ros-args', '--params-file', str(params),
             '-r', f'__node:={name}'],
            stdout=open(log, 'w'), stderr=subprocess.STDOUT,
            env={**os.environ, 'PYTHONFAULTHANDLER': '1'})

    def wait_ready(self, timeout: float = 300.0) -> None:
        """Wait for the end of the cold start: the log's "serving N objects" line."""
        deadline = time.monotonic() + timeout
        while 'serving ' not in self.log.read_text():
            assert self.proc.poll() is None, self.log.read_text()
            assert time.monotonic() < deadline, f'cold start not over: {self.log.read_text()}'
            time.sleep(0.2)

    def stop(self, sig: int = signal.SIGINT, timeout: float = 30.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.send_signal(signal.SIGUSR1)  # the node dumps its stacks to the log
                time.sleep(1.0)
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode


@pytest.fixture(scope='session')
def ros():
    """rclpy initialised once for the test process."""
    clean_zombie_shm()
    rclpy.init()
    yield
    rclpy.try_shutdown()


@pytest.fixture(scope='module')
def node_dir(tmp_path_factory):
    return tmp_path_factory.mktemp('node')


@pytest.fixture(scope='module')
def default_node(ros, node_dir, list_cache):
    """The node with the default test parameters (lists computed once per session)."""
    params = write_params(node_dir / 'default.yaml', cache_dir=str(list_cache))
    proc = NodeProcess(params, node_dir / 'default.log')
    proc.wait_ready()
    yield proc
    assert proc.stop() == 0, (node_dir / 'default.log').read_text()


@pytest.fixture
def spawned():
    """Node processes a test starts: any still running when it ends are killed."""
    procs: list = []
    yield procs
    for p in procs:
        if p.proc.poll() is None:
            p.proc.kill()
            p.proc.wait()


@pytest.fixture(scope='session')
def list_cache(tmp_path_factory):
    """One cache dir for the nodes with the default test parameters: computed once."""
    return tmp_path_factory.mktemp('lists')


def wait_for_service(client_node, srv_type, name: str, timeout: float = 120.0):
    """A client for ``name`` once the service is up."""
    client = client_node.create_client(srv_type, name)
    deadline = time.monotonic() + timeout
    while not client.wait_for_service(timeout_sec=1.0):
        if time.monotonic() > deadline:
            raise TimeoutError(f'service {name} did not come up')
    return client


def call(client_node, client, request, timeout: float = 120.0, resend: bool = True,
         wait_computing: bool = True):
    """Call a service and wait for the answer.

    ``resend``: send the request again after 10 s without an answer (Fast DDS rarely loses
    one). A test that asserts what the *first* request answers (a time budget running
    out) must not resend: on a loaded machine the second request can answer first,
    with "still computing". ``wait_computing``: while the answer says the list is
    computing, or that another list is (the node's cold start, and its recompute after a
    planner parameter changes, run in the background), ask again every 0.5 s.
    """
    deadline = time.monotonic() + timeout
    while True:
        executor = SingleThreadedExecutor()
        executor.add_node(client_node)
        try:
            answer, _ = call_service(executor, client, request,
                                     max(deadline - time.monotonic(), 1.0),
                                     retry_after=10.0 if resend else None)
        finally:
            executor.remove_node(client_node)
            executor.shutdown()
        assert answer is not None, 'no answer in time'
        if not (wait_computing and not getattr(answer, 'success', True)
                and any(m in getattr(answer, 'message', '') for m in BUSY)
                and time.monotonic() < deadline):
            return answer
        time.sleep(0.5)


def start_goal(client_node, action: ActionClient, goal, feedback: list | None = None):
    """Send a goal and return its accepted handle."""
    send = action.send_goal_async(
        goal, feedback_callback=(lambda f: feedback.append(f.feedback)) if feedback is not None
        else None)
    rclpy.spin_until_future_complete(client_node, send, timeout_sec=30)
    handle = send.result()
    assert handle is not None and handle.accepted
    return handle


def goal_result(client_node, handle, timeout: float = 300.0):
    """(status, result) of a goal once it ends."""
    res = handle.get_result_async()
    rclpy.spin_until_future_complete(client_node, res, timeout_sec=timeout)
    assert res.done(), 'goal did not end in time'
    return res.result().status, res.result().result


def spin_until(client_node, condition, timeout: float = 60.0, what: str = 'condition'
               ) -> None:
    """Spin the client until ``condition()`` holds (``what`` names it on a timeout)."""
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f'{what}: not met in time'
        rclpy.spin_once(client_node, timeout_sec=0.05)


def clean(path: Path) -> None:
    """Remove a folder if present."""
    shutil.rmtree(path, ignore_errors=True)


def set_parameter(client_node, client, name: str, value: float | int) -> None:
    """Set one double (or, given an int, integer) parameter of the node; it must be accepted."""
    if isinstance(value, int):
        typed = ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=value)
    else:
        typed = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value)
    result = call(client_node, client,
                  SetParameters.Request(parameters=[Parameter(name=name, value=typed)]))
    assert result.results[0].successful, result.results[0].reason


def listed_ranks(answer) -> list[int]:
    """A select_grasps answer's ranks before those with free fingers moved (which come
    last, counted in its message: core/selection/free_fingers.py)."""
    ranks = [g.rank for g in answer.grasps]
    moved = re.search(r'; (\d+) with fingers that touch nothing moved', answer.message)
    return ranks[:len(ranks) - (int(moved.group(1)) if moved else 0)]
