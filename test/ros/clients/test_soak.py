"""Load: eight client processes call the running node at once; every answer checked."""
from __future__ import annotations

import pytest
import rclpy
from grasp_planner_interfaces.srv import GetGrasps

from grasp_planner_ros.ros.clients.soak import run_soak, summary

from ..conftest import call, wait_for_service


@pytest.fixture(scope='module')
def node(default_node):
    client_node = rclpy.create_node('soak_ready')
    client = wait_for_service(client_node, GetGrasps, '/grasp_planner/get_grasps')
    for obj in ('box', 'mug'):  # the lists are ready before the clients start
        assert call(client_node, client, GetGrasps.Request(object_id=obj, max_count=1)).success
    client_node.destroy_node()
    return default_node


def test_eight_clients_get_complete_unmixed_answers(node):
    reports = run_soak('/grasp_planner/get_grasps', ['box', 'mug'], clients=8, seconds=6.0,
                       timeout=120.0)
    totals = summary(reports, 6.0)
    problems = [p for r in reports for p in r.problems]
    assert totals['lost'] == totals['failed'] == totals['mismatched'] == 0, problems[:5]
    assert all(r.calls >= 5 for r in reports), [r.calls for r in reports]
    assert node.proc.poll() is None
