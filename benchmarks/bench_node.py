#!/usr/bin/env python3
"""Node benchmark: service latency for a cached 1000-grasp list and warm start-up time.

The node runs as its own process (its console script); this script is the second
process that calls ``~/get_grasps`` 200 times for 1000 grasps and reports p50 / p99,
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

BIN = Path(sys.executable).parent
PARAMS = """grasp_planner:
  ros__parameters:
    hand_description: sah_right
    object_ids: [mug]
    objects:
      mug: {{mesh: mug.obj, frame_id: mug}}
    positions: 120
    orientations: 120
    workers: 2
    cache_dir: {cache}
    precompute_at_start: true
"""


def start(params: Path) -> subprocess.Popen:
    """Start the node process."""
    return subprocess.Popen([str(BIN / 'grasp_planner_node'), '--ros-args', '--params-file',
                             str(params)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def wait_ready(node, client, timeout: float = 900.0) -> float:
    """Seconds until the service answers."""
    t0 = time.perf_counter()
    while not client.wait_for_service(timeout_sec=0.05):
        if time.perf_counter() - t0 > timeout:
            raise TimeoutError('node did not come up')
    return time.perf_counter() - t0


def main() -> None:
    """Run both measurements and print a markdown table."""
    folder = Path(tempfile.mkdtemp(prefix='bench_node_'))
    params = folder / 'params.yaml'
    params.write_text(PARAMS.format(cache=folder / 'cache'))
    rclpy.init()
    node = rclpy.create_node('bench_client')
    client = node.create_client(GetGrasps, '/grasp_planner/get_grasps')
    proc = start(params)
    cold = wait_ready(node, client)
    request = GetGrasps.Request(object_id='mug', max_count=1000)
    latencies, count = [], 0
    for i in range(201):
        t0 = time.perf_counter()
        future = client.call_async(request)
        rclpy.spin_until_future_complete(node, future, timeout_sec=60)
        dt = time.perf_counter() - t0
        resp = future.result()
        assert resp is not None and resp.success, resp
        count = len(resp.grasps)
        if i:  # the first call warms the connection
            latencies.append(dt * 1000)
    proc.send_signal(signal.SIGINT)
    proc.wait(60)
    t0 = time.perf_counter()
    proc = start(params)
    wait_ready(node, client)
    warm_total = time.perf_counter() - t0
    proc.send_signal(signal.SIGINT)
    proc.wait(60)
    lat = sorted(latencies)
    p50 = statistics.median(lat)
    p99 = lat[int(0.99 * (len(lat) - 1))]
    print('| measurement | value |\n|---|---|')
    print(f'| grasps per response | {count} |')
    print(f'| service latency p50 (ms), 200 calls | {p50:.1f} |')
    print(f'| service latency p99 (ms) | {p99:.1f} |')
    print(f'| start-up to service ready, warm cache (s) | {warm_total:.2f} |')
    print(f'| start-up, cold cache, computing the list (s) | {cold:.1f} |')
    node.destroy_node()
    rclpy.try_shutdown()


if __name__ == '__main__':
    main()
