"""Fixtures: the node as a separate process from its console script, and a client node.

Every test session uses its own ROS domain id, limited to localhost, so that parallel
runs and other ROS graphs on the machine do not interfere.
"""
from __future__ import annotations

import os
import random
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

BIN = Path(sys.executable).parent


def write_params(path: Path, **overrides) -> Path:
    """A params file for a small, fast node (box and mug, few frames)."""
    values = {'hand_description': 'sah_right', 'object_ids': "['box', 'mug']",
              'positions': 25, 'orientations': 30, 'precompute_at_start': 'true',
              'max_compute_seconds': 60.0, 'record_path': "''", 'cache_dir': "''"}
    values.update(overrides)
    lines = ['grasp_planner:', '  ros__parameters:']
    lines += [f'    {k}: {v}' for k, v in values.items()]
    lines += ['    objects:', '      box: {mesh: box.stl, frame_id: box_frame}',
              '      mug: {mesh: mug.obj, frame_id: mug_frame}']
    path.write_text('\n'.join(lines) + '\n')
    return path


class NodeProcess:
    """grasp_planner_node started from its console script."""

    def __init__(self, params: Path, log: Path) -> None:
        self.log = log
        self.proc = subprocess.Popen(
            [str(BIN / 'grasp_planner_node'), '--ros-args', '--params-file', str(params)],
            stdout=open(log, 'w'), stderr=subprocess.STDOUT)

    def stop(self, sig: int = signal.SIGINT, timeout: float = 30.0) -> int:
        if self.proc.poll() is None:
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        return self.proc.returncode


@pytest.fixture(scope='session')
def ros():
    """rclpy initialised once for the test process."""
    rclpy.init()
    yield
    rclpy.try_shutdown()


@pytest.fixture(scope='module')
def node_dir(tmp_path_factory):
    return tmp_path_factory.mktemp('node')


def wait_for_service(client_node, srv_type, name: str, timeout: float = 120.0):
    """A client for ``name`` once the service is up."""
    client = client_node.create_client(srv_type, name)
    deadline = time.monotonic() + timeout
    while not client.wait_for_service(timeout_sec=1.0):
        if time.monotonic() > deadline:
            raise TimeoutError(f'service {name} did not come up')
    return client


def call(client_node, client, request, timeout: float = 120.0):
    """Call a service and wait for the answer."""
    future = client.call_async(request)
    rclpy.spin_until_future_complete(client_node, future, timeout_sec=timeout)
    assert future.done(), 'no answer in time'
    return future.result()


def clean(path: Path) -> None:
    """Remove a folder if present."""
    shutil.rmtree(path, ignore_errors=True)
