"""Replay an MCAP recording: republish its messages on their topics, or print them.

Each topic is republished with the QoS it was recorded with (latched topics stay
latched, so a late subscriber still gets them), in recorded order and timing (scaled
by ``rate``); the node then stays up ``hold`` seconds before exiting.
"""
from __future__ import annotations

import time
from pathlib import Path

import rclpy

from .recording import message_class, qos_from_yaml, read_messages


def print_recording(path: str | Path) -> int:
    """Print one line per recorded message; return the message count."""
    count = 0
    for topic, type_name, msg, stamp, _ in read_messages(path):
        count += 1
        size = ''
        for field in ('poses', 'grasps', 'markers', 'name'):
            if hasattr(msg, field):
                size = f' {field}={len(getattr(msg, field))}'
                break
        print(f'{stamp / 1e9:.3f} {topic} [{type_name}]{size}')
    return count


def replay(path: str | Path, rate: float = 1.0, hold: float = 5.0) -> int:
    """Republish every recorded message; return the message count."""
    records = list(read_messages(path))
    rclpy.init()
    node = rclpy.create_node('grasp_planner_replay')
    try:
        publishers = {}
        for topic, type_name, _, _, qos in records:
            if topic not in publishers:
                publishers[topic] = node.create_publisher(message_class(type_name), topic,
                                                          qos_from_yaml(qos))
        start_wall = time.monotonic()
        first = records[0][3] if records else 0
        for topic, _, msg, stamp, _ in records:
            due = (stamp - first) / 1e9 / max(rate, 1e-6)
            while time.monotonic() - start_wall < due:
                rclpy.spin_once(node, timeout_sec=min(0.05, due))
            publishers[topic].publish(msg)
        end = time.monotonic() + hold
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.1)
        return len(records)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
