"""Client side: call a service from a long-lived client at a steady latency.

rclpy 7.1 (Jazzy) ``Executor.spin_until_future_complete(future, timeout_sec=...)``
restarts its wait generator on every pass when given a timeout, so the tasks that run
each answered future's done callbacks are never pruned: a client calling in a loop
gets slower with every call (3 tasks per call, +0.07 ms per call here; ros2/rclpy#1159
describes the restart). Spinning ``spin_once`` until the future is done prunes them.

ROS 2 services do not resend a request whose answer never arrives, and with Fast DDS a
rare answer is lost (here about 1 in 10 000 calls from 8 busy clients, and the first
call after a server restart whose old endpoint is still in the graph; see
ros2/rcl#1163). ``retry_after`` resends such a request; use it for requests that are
safe to repeat (reading a cached list is; starting a long computation is not).
"""
from __future__ import annotations

import time
from typing import Any

from rclpy.client import Client
from rclpy.executors import Executor


def call_service(executor: Executor, client: Client, request: Any, timeout: float = 60.0,
                 retry_after: float | None = None) -> tuple[Any | None, int]:
    """Send ``request`` and spin ``executor`` until the answer.

    Returns (answer or None after ``timeout`` s, requests sent). With ``retry_after``
    (s), a request unanswered for that long is sent again.
    """
    end = time.monotonic() + timeout
    sent = 0
    while time.monotonic() < end:
        future = client.call_async(request)
        sent += 1
        give_up = min(end, time.monotonic() + (retry_after or timeout))
        while not future.done() and time.monotonic() < give_up:
            executor.spin_once(timeout_sec=min(max(give_up - time.monotonic(), 0.0), 1.0))
        if future.done():
            return future.result(), sent
        client.remove_pending_request(future)
    return None, sent
