"""call_service: steady latency in a loop, and a resend when an answer does not come."""
from __future__ import annotations

import threading
import time

import rclpy
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import MultiThreadedExecutor, SingleThreadedExecutor
from std_srvs.srv import Trigger

from grasp_planner_ros.ros.clients.client import call_service


def test_resend_after_silence_and_no_task_build_up(ros):
    server = rclpy.create_node('slow_server')
    calls = []

    def answer(request, response):
        calls.append(time.monotonic())
        if len(calls) == 1:
            time.sleep(3.0)  # the first request is answered far too late
        response.success, response.message = True, f'answer {len(calls)}'
        return response

    server.create_service(Trigger, '/slow_trigger', answer,
                          callback_group=ReentrantCallbackGroup())
    server_exec = MultiThreadedExecutor(num_threads=3)
    server_exec.add_node(server)
    spinner = threading.Thread(target=server_exec.spin, daemon=True)
    spinner.start()
    client_node = rclpy.create_node('trigger_client')
    executor = SingleThreadedExecutor()
    executor.add_node(client_node)
    client = client_node.create_client(Trigger, '/slow_trigger')
    try:
        assert client.wait_for_service(timeout_sec=20)
        answer_, sent = call_service(executor, client, Trigger.Request(), timeout=20,
                                     retry_after=1.0)
        assert answer_ is not None and sent == 2 and answer_.message == 'answer 2'
        for _ in range(200):
            answered, sent = call_service(executor, client, Trigger.Request(), timeout=20)
            assert answered is not None and sent == 1
        assert len(executor._tasks) < 10  # done tasks are pruned: no slowdown over time
    finally:
        executor.shutdown()
        server_exec.shutdown()
        client_node.destroy_node()
        server.destroy_node()
