"""The lifecycle node driven as a lifecycle manager drives it (lifecycle_msgs services)."""
from __future__ import annotations

import time

import rclpy
from grasp_planner_interfaces.srv import GetGrasps
from lifecycle_msgs.msg import State, Transition
from lifecycle_msgs.srv import ChangeState, GetState

from ..conftest import NodeProcess, call, wait_for_service, write_params

NAME = '/managed_planner'


class LifecycleProcess(NodeProcess):
    """grasp_planner_lifecycle_node from its console script."""

    EXECUTABLE = 'grasp_planner_lifecycle_node'


def change(node, client, transition: int) -> bool:
    return call(node, client, ChangeState.Request(
        transition=Transition(id=transition))).success


def state(node, client) -> int:
    return call(node, client, GetState.Request()).current_state.id


def test_configure_activate_deactivate_cleanup_shutdown(ros, tmp_path, spawned):
    params = write_params(tmp_path / 'p.yaml', node_name='/**', object_ids="['box']",
                          cache_dir=str(tmp_path / 'c'), positions=10, orientations=12)
    proc = LifecycleProcess(params, tmp_path / 'node.log', name=NAME[1:])
    spawned.append(proc)
    node = rclpy.create_node('lifecycle_manager')
    try:
        get_state = wait_for_service(node, GetState, f'{NAME}/get_state')
        change_state = wait_for_service(node, ChangeState, f'{NAME}/change_state')
        assert state(node, get_state) == State.PRIMARY_STATE_UNCONFIGURED
        grasps = node.create_client(GetGrasps, f'{NAME}/get_grasps')
        assert not grasps.wait_for_service(timeout_sec=1.0)  # nothing served yet
        assert change(node, change_state, Transition.TRANSITION_CONFIGURE)
        assert state(node, get_state) == State.PRIMARY_STATE_INACTIVE
        assert not grasps.wait_for_service(timeout_sec=1.0)
        assert change(node, change_state, Transition.TRANSITION_ACTIVATE)
        assert state(node, get_state) == State.PRIMARY_STATE_ACTIVE
        resp = call(node, wait_for_service(node, GetGrasps, f'{NAME}/get_grasps'),
                    GetGrasps.Request(object_id='box', max_count=2))
        assert resp.success, resp.message
        assert change(node, change_state, Transition.TRANSITION_DEACTIVATE)
        deadline = time.monotonic() + 15.0  # the graph forgets the server
        while grasps.service_is_ready():
            assert time.monotonic() < deadline, 'get_grasps still offered after deactivate'
            time.sleep(0.2)
        assert change(node, change_state, Transition.TRANSITION_CLEANUP)
        assert state(node, get_state) == State.PRIMARY_STATE_UNCONFIGURED
        assert change(node, change_state, Transition.TRANSITION_UNCONFIGURED_SHUTDOWN)
        assert state(node, get_state) == State.PRIMARY_STATE_FINALIZED
    finally:
        node.destroy_node()
    assert proc.stop() == 0, (tmp_path / 'node.log').read_text()


def test_a_bad_configuration_fails_the_transition_and_the_node_stays(ros, tmp_path, spawned):
    params = write_params(tmp_path / 'p.yaml', node_name='/**', object_ids="['ghost']",
                          cache_dir=str(tmp_path / 'c'))
    proc = LifecycleProcess(params, tmp_path / 'node.log', name=NAME[1:])
    spawned.append(proc)
    node = rclpy.create_node('lifecycle_manager_2')
    try:
        change_state = wait_for_service(node, ChangeState, f'{NAME}/change_state')
        assert not change(node, change_state, Transition.TRANSITION_CONFIGURE)
        get_state = wait_for_service(node, GetState, f'{NAME}/get_state')
        assert state(node, get_state) == State.PRIMARY_STATE_UNCONFIGURED
        assert proc.proc.poll() is None
    finally:
        node.destroy_node()
    assert proc.stop() == 0
    assert 'objects.ghost.mesh: not set' in (tmp_path / 'node.log').read_text()
