#!/usr/bin/env python3
"""Load benchmark: 8 client processes call ``~/get_grasps`` at once for 60 s.

The node runs as its own process on a warm cache (mug and box, the test sampling
counts); each client cycles through 1, 10 and 100 grasps in both answer forms and
checks every answer against its first answer to the same request (grasp_planner_ros.ros
.soak). Prints calls/s, p50 / p99 latency and the lost, failed and mixed-up counts.
Usage: ``bench_load.py [SECONDS] [CLIENTS]``.
"""
from __future__ import annotations

import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault('ROS_DOMAIN_ID', str(random.randint(151, 200)))
os.environ['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'

import rclpy  # noqa: E402
from grasp_planner_interfaces.srv import GetGrasps  # noqa: E402
from rclpy.executors import SingleThreadedExecutor  # noqa: E402

from grasp_planner_ros.ros.clients.client import call_service  # noqa: E402
from grasp_planner_ros.ros.clients.soak import run_soak, summary  # noqa: E402
from machine import machine_line  # noqa: E402 (benchmarks/ is on sys.path)

BIN = Path(sys.executable).parent
PARAMS = """grasp_planner:
  ros__parameters:
    hand_description: sah_right
    object_ids: [mug, box]
    objects:
      mug: {{mesh: mug.obj, frame_id: mug}}
      box: {{mesh: box.stl, frame_id: box}}
    positions: 25
    orientations: 30
    workers: 2
    cache_dir: {cache}
"""


def main() -> int:
    """Start the node, wait until it serves both lists, run the soak, print a table."""
    seconds = float(sys.argv[1]) if len(sys.argv) > 1 else 60.0
    clients = int(sys.argv[2]) if len(sys.argv) > 2 else 8
    print(machine_line() + '\n', flush=True)
    folder = Path(tempfile.mkdtemp(prefix='bench_load_'))
    params = folder / 'params.yaml'
    params.write_text(PARAMS.format(cache=folder / 'cache'))
    proc = subprocess.Popen([str(BIN / 'grasp_planner_node'), '--ros-args', '--params-file',
                             str(params)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        rclpy.init()
        node = rclpy.create_node('bench_load_ready')
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        client = node.create_client(GetGrasps, '/grasp_planner/get_grasps')
        assert client.wait_for_service(timeout_sec=120)
        for obj in ('mug', 'box'):  # the node answers at once: 'computing' until it is done
            request = GetGrasps.Request(object_id=obj, max_count=1)
            deadline = time.monotonic() + 900
            while True:
                resp, _ = call_service(executor, client, request, 900)
                if resp is not None and (resp.success or 'is computing' not in resp.message):
                    break
                assert time.monotonic() < deadline, 'the lists were not computed in time'
                time.sleep(0.5)
            assert resp is not None and resp.success, resp
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
        totals = summary(run_soak('/grasp_planner/get_grasps', ['mug', 'box'], clients,
                                  seconds), seconds)
    finally:
        proc.send_signal(signal.SIGINT)
        proc.wait(60)
    print('| clients | seconds | calls | calls/s | p50 (ms) | p99 (ms) | resent | lost | '
          'failed | mixed up |\n|---|---|---|---|---|---|---|---|---|---|')
    print(f"| {clients} | {seconds:g} | {totals['calls']} | {totals['calls_per_s']:.0f} | "
          f"{totals['p50_ms']:.1f} | {totals['p99_ms']:.1f} | {totals['retried']} | "
          f"{totals['lost']} | {totals['failed']} | {totals['mismatched']} |")
    print(f'node exit status after SIGINT: {proc.returncode}')
    return 1 if totals['lost'] or totals['failed'] or totals['mismatched'] else 0


if __name__ == '__main__':
    sys.exit(main())
