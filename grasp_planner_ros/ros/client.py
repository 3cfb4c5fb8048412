"""Client side: call a service from a long-lived client at a steady latency.

rclpy 7.1 (Jazzy) ``Executor.spin_until_future_complete(future, timeout_sec=...)``
restarts its wait generator on every pass when given a timeout, so the tasks that run
each answered future's done callbacks are never pruned: a client calling in a loop
gets slower with every call (3 tasks per call, +0.07 ms per call here; ros2/rclpy#1159
describes the restart). Spinning ``spin_once`` until the future is done prunes them.
"""
from __future__ import annotations

import time
from typing import Any

from rclpy.client import Client
from rclpy.executors import Executor


def call_service(executor: Executor, client: Client, request: Any,
                 timeout: float = 60.0) -> Any | None:
    """Send ``request`` and spin ``executor`` until the answer; None after ``timeout`` s."""
    future = client.call_async(request)
    end = time.monotonic() + timeout
    while not future.done():
        left = end - time.monotonic()
        if left <= 0:
            client.remove_pending_request(future)
            return None
        executor.spin_once(timeout_sec=min(left, 1.0))
    return future.result()
