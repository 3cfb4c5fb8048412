#!/usr/bin/env python3
"""Node benchmark: service latency, alone and under heavy requests, and warm start-up.

The node runs as its own process (its console script); this script is the second
process that calls ``~/get_grasps`` 200 times for 10, 100 and 1000 grasps, in the Grasp[]
and the packed form, and reports p50 / p99; then the same for 100 grasps while a third
process keeps two hopeless arm selections (each runs its full 3 s budget) and one long
computation (a compute_grasps goal) running; then restarts the node on the warm cache
and times process start to service ready.

``--baseline DIR``: run the under-load figures for the node of another checkout too
(DIR's package on the same venv), in the same minutes, for a before/after.
"""
from __future__ import annotations

import argparse
import os
import random
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(100, 150)))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

import rclpy  # noqa: E402
from grasp_planner_interfaces.action import ComputeGrasps  # noqa: E402
from grasp_planner_interfaces.srv import GetGrasps, SelectGrasps  # noqa: E402
from rclpy.action import ActionClient  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from grasp_planner_ros.ros.clients.client import call_service  # noqa: E402
from machine import machine_line  # noqa: E402 (benchmarks/ is on sys.path)

EXECUTOR: SingleThreadedExecutor  # the client's own executor, as a real client has

BIN = Path(sys.executable).parent
PARAMS = """grasp_planner:
  ros__parameters:
    hand_description: sah_right
    object_ids: [mug]
    objects:
      mug: {{mesh: mug.obj, frame_id: mug}}
    positions: 120
    orientations: 140
    workers: 2
    max_arm_selections: 2
    cache_dir: {cache}
    precompute_at_start: true
"""


def start(params: Path, tree: Path | None = None) -> subprocess.Popen:
    """Start the node process (``tree``: the package of that checkout instead)."""
    if tree is None:
        command = [str(BIN / 'grasp_planner_node')]
        env = None
    else:
        command = [sys.executable, '-m', 'grasp_planner_ros.ros.node.plain_node']
        env = {**os.environ, 'PYTHONPATH': str(tree)}
    return subprocess.Popen(command + ['--ros-args', '--params-file', str(params)], env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def wait_ready(node, client, timeout: float = 900.0) -> float:
    """Seconds until the service answers a request successfully (not just advertised)."""
    t0 = time.perf_counter()
    request = GetGrasps.Request(object_id='mug', max_count=1)
    while time.perf_counter() - t0 < timeout:
        if client.wait_for_service(timeout_sec=0.05):
            resp, _ = call_service(EXECUTOR, client, request, timeout)
            if resp is not None and resp.success:
                return time.perf_counter() - t0
    raise TimeoutError('node did not come up')


def latency(node, client, count: int, packed: bool, calls: int = 200
            ) -> tuple[float, float, int]:
    """p50 and p99 (ms) of ``calls`` service calls for ``count`` grasps, and the size.

    ``packed``: ask for the PackedGrasps form (flat arrays) instead of Grasp[].
    """
    request = GetGrasps.Request(object_id='mug', max_count=count, packed=packed)
    times, size = [], 0
    for i in range(calls + 1):
        t0 = time.perf_counter()
        resp, sent = call_service(EXECUTOR, client, request)
        assert sent == 1
        dt = time.perf_counter() - t0
        assert resp is not None and resp.success, resp
        size = len(resp.packed_grasps.ranks) if packed else len(resp.grasps)
        if i:  # the first call warms the connection
            times.append(dt * 1000)
    times.sort()
    return statistics.median(times), times[int(0.99 * (len(times) - 1))], size


def hopeless() -> SelectGrasps.Request:
    """An arm selection that runs its whole budget: the arm's base ring under the table."""
    req = SelectGrasps.Request(object_id='mug', max_count=5, use_arm=True,
                               base_ring_min=0.3, base_ring_max=0.9, base_samples=1000)
    req.object_pose.header.frame_id = 'world'
    req.object_pose.pose.position.z = 0.5
    req.object_pose.pose.orientation.w = 1.0
    req.use_support_plane = True
    req.support_plane.coef = [0.0, 0.0, 1.0, -0.45]
    return req


def load() -> None:
    """The load process: two arm selections and one computation, renewed until killed."""
    rclpy.init()
    node = rclpy.create_node('bench_load')
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    select = node.create_client(SelectGrasps, '/grasp_planner/select_grasps')
    action = ActionClient(node, ComputeGrasps, '/grasp_planner/compute_grasps')
    assert select.wait_for_service(timeout_sec=60) and action.wait_for_server(timeout_sec=60)
    selects = [select.call_async(hopeless()) for _ in range(2)]

    def new_goal():
        return action.send_goal_async(ComputeGrasps.Goal(object_id='mug', positions=2000,
                                                         orientations=72))
    goal, result = new_goal(), None
    print('load on', flush=True)
    while True:
        executor.spin_once(timeout_sec=0.05)
        selects = [f if not f.done() else select.call_async(hopeless()) for f in selects]
        if result is None and goal.done():
            handle = goal.result()
            if handle is not None and handle.accepted:
                result = handle.get_result_async()
            else:
                goal = new_goal()  # refused (a computation still running): ask again
        elif result is not None and result.done():
            goal, result = new_goal(), None


def under_load(node, client, params: Path, tree: Path | None) -> tuple[float, list[tuple]]:
    """Warm start-up (s), and get_grasps p50 / p99 for 100 grasps alone and under load."""
    t0 = time.perf_counter()
    proc = start(params, tree)
    wait_ready(node, client)
    warm = time.perf_counter() - t0
    alone = [latency(node, client, 100, packed) for packed in (False, True)]
    loader = subprocess.Popen([sys.executable, __file__, '--load'], stdout=subprocess.PIPE,
                              text=True)
    assert loader.stdout.readline().strip() == 'load on'
    time.sleep(2.0)  # the selections and the computation are running
    loaded = [latency(node, client, 100, packed, calls=300) for packed in (False, True)]
    loader.kill()
    loader.wait()
    proc.send_signal(signal.SIGINT)
    proc.wait(60)
    return warm, alone + loaded


def main() -> None:
    """Run the measurements and print markdown tables."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument('--baseline', type=Path, help='another checkout to compare with')
    parser.add_argument('--load', action='store_true', help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.load:
        load()
        return
    print(machine_line() + '\n', flush=True)
    folder = Path(tempfile.mkdtemp(prefix='bench_node_'))
    params = folder / 'params.yaml'
    params.write_text(PARAMS.format(cache=folder / 'cache'))
    rclpy.init()
    node = rclpy.create_node('bench_client')
    global EXECUTOR
    EXECUTOR = SingleThreadedExecutor()
    EXECUTOR.add_node(node)
    client = node.create_client(GetGrasps, '/grasp_planner/get_grasps')
    proc = start(params)
    cold = wait_ready(node, client)
    rows = [(latency(node, client, n, False), latency(node, client, n, True))
            for n in (10, 100, 1000)]
    proc.send_signal(signal.SIGINT)
    proc.wait(60)
    trees = [('this tree', None)] + ([(str(args.baseline), args.baseline.resolve())]
                                     if args.baseline else [])
    loads = [(name, under_load(node, client, params, tree)) for name, tree in trees]
    t0 = time.perf_counter()
    proc = start(params)
    wait_ready(node, client)
    warm_total = time.perf_counter() - t0
    proc.send_signal(signal.SIGINT)
    proc.wait(60)
    print('| grasps per response | Grasp[] p50 (ms) | p99 (ms) | packed p50 (ms) | p99 (ms) |'
          '\n|---|---|---|---|---|')
    for (p50, p99, size), (k50, k99, ksize) in rows:
        assert size == ksize
        print(f'| {size} | {p50:.1f} | {p99:.1f} | {k50:.1f} | {k99:.1f} |')
    print(f'\nStart-up to first successful call, warm cache: {warm_total:.2f} s; cold cache '
          f'(computing the {rows[-1][0][2]}+ grasp list, 2 workers): {cold:.1f} s')
    print('\nget_grasps, 100 grasps, alone and while two arm selections and a computation '
          'run:\n\n| node | warm start (s) | alone p50 / p99 (ms) | packed | under load '
          'p50 / p99 (ms) | packed |\n|---|---|---|---|---|---|')
    for name, (warm, figures) in loads:
        cells = ' | '.join(f'{p50:.1f} / {p99:.1f}' for p50, p99, _ in figures)
        print(f'| {name} | {warm:.2f} | {cells} |')
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
