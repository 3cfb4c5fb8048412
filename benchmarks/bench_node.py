#!/usr/bin/env python3
"""Node benchmark: service latency for a cached 1000-grasp list and warm start-up time.

The node runs as its own process (its console script); this script is the second
process that calls ``~/get_grasps`` 200 times for 10, 100 and 1000 grasps, in the Grasp[]
and the packed form, and reports p50 / p99,
then restarts the node on the warm cache and times process start to service ready.
"""
from __future__ import annotations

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
from grasp_planner_interfaces.srv import GetGrasps  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from grasp_planner_ros.ros.client import call_service  # noqa: E402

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
    cache_dir: {cache}
    precompute_at_start: true
"""


def start(params: Path) -> subprocess.Popen:
    """Start the node process."""
    return subprocess.Popen([str(BIN / 'grasp_planner_node'), '--ros-args', '--params-file',
                             str(params)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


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


def main() -> None:
    """Run both measurements and print a markdown table."""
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
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
