"""Parameters as ROS tools see them: descriptors with ranges, checked changes, namespaces."""
from __future__ import annotations

import signal
import subprocess
import time
from pathlib import Path

import pytest
import rclpy
from grasp_planner_interfaces.srv import GetGrasps
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import DescribeParameters, GetParameters, SetParameters

from ..conftest import BIN, call, wait_for_service, write_params

NODE = '/grasp_planner'
ROOT = Path(__file__).parents[3]


def value(v) -> ParameterValue:
    """A ParameterValue of a Python value."""
    if isinstance(v, bool):
        return ParameterValue(type=ParameterType.PARAMETER_BOOL, bool_value=v)
    if isinstance(v, int):
        return ParameterValue(type=ParameterType.PARAMETER_INTEGER, integer_value=v)
    if isinstance(v, float):
        return ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=v)
    return ParameterValue(type=ParameterType.PARAMETER_STRING, string_value=v)


@pytest.fixture(scope='module')
def clients(default_node):
    node = rclpy.create_node('param_client')
    yield (node, wait_for_service(node, SetParameters, f'{NODE}/set_parameters'),
           wait_for_service(node, GetParameters, f'{NODE}/get_parameters'),
           wait_for_service(node, DescribeParameters, f'{NODE}/describe_parameters'),
           wait_for_service(node, GetGrasps, f'{NODE}/get_grasps'))
    node.destroy_node()


def set_one(clients, name: str, v):
    node, setter = clients[0], clients[1]
    resp = call(node, setter, SetParameters.Request(
        parameters=[Parameter(name=name, value=value(v))]))
    return resp.results[0]


def test_descriptors_carry_ranges_and_read_only(clients):
    node, describe = clients[0], clients[3]
    resp = call(node, describe, DescribeParameters.Request(
        names=['friction', 'positions', 'hand_description', 'objects.box.mesh',
               'max_select_seconds']))
    d = {x.name: x for x in resp.descriptors}
    assert d['friction'].floating_point_range[0].to_value == 0.5
    assert d['positions'].integer_range[0].from_value == 1
    assert d['max_select_seconds'].floating_point_range[0].from_value > 0
    assert d['hand_description'].read_only and d['objects.box.mesh'].read_only
    assert not d['friction'].read_only and d['friction'].description


@pytest.mark.parametrize('name,bad,reason', [
    ('friction', 5.0, ''),                      # outside the descriptor's range
    ('friction', 0.0, 'friction'),              # in range, refused by the planner's rule
    ('positions', -1, ''),
    ('contact_model', 'bogus', 'contact_model'),
    ('ranking', 'best', 'ranking'),
    ('hand_description', 'tri_finger', 'read-only'),
    ('orientations', 1_000_000, 'max_frames'),
    ('supports', 21, ''),
    ('squeeze_force', 0.0, ''),
])
def test_bad_values_are_refused_with_the_reason(clients, name, bad, reason):
    result = set_one(clients, name, bad)
    assert not result.successful and reason in result.reason
    node, getter = clients[0], clients[2]
    now = call(node, getter, GetParameters.Request(names=[name])).values[0]
    assert (now.double_value, now.integer_value, now.string_value) != (bad, bad, bad)


def test_an_accepted_change_applies_to_the_next_list(clients):
    node, get = clients[0], clients[4]
    before = call(node, get, GetGrasps.Request(object_id='box', max_count=3))
    assert before.success
    result = set_one(clients, 'ranking', 'paper')
    assert result.successful, result.reason
    after = call(node, get, GetGrasps.Request(object_id='box', max_count=3))  # recomputed
    assert after.success, after.message
    key = lambda r: r.grasps[0].id.split('/')[1]  # noqa: E731 (the cache key prefix)
    assert key(after) != key(before)
    assert set_one(clients, 'ranking', 'robust').successful
    back = call(node, get, GetGrasps.Request(object_id='box', max_count=3))
    assert key(back) == key(before) and back.from_cache
    # supports: a list with the grasps for the box's resting poses, under its own key
    assert set_one(clients, 'supports', 2).successful
    tables = call(node, get, GetGrasps.Request(object_id='box', max_count=10000))
    assert tables.success, tables.message
    assert key(tables) != key(before)
    assert set_one(clients, 'supports', 0).successful
    free = call(node, get, GetGrasps.Request(object_id='box', max_count=10000))
    assert key(free) == key(before) and free.from_cache
    assert len(tables.grasps) > len(free.grasps)


def test_shipped_config_serves_two_hands_in_two_namespaces(ros, tmp_path, spawned):
    """The shipped config, unchanged but for sizes: a left and a right hand side by side."""
    config = (ROOT / 'config/default.yaml').read_text()
    assert config.splitlines()[2] == '/**:'
    small = tmp_path / 'small.yaml'
    small.write_text(config.replace('positions: 60', 'positions: 12')
                     .replace('orientations: 60', 'orientations: 12')
                     .replace('object_ids: [mug, box, can]', 'object_ids: [box]'))
    procs = {}
    for ns, hand, name in (('left_hand', 'allegro_left', 'planner'),
                           ('right_hand', 'sah_right', 'grasp_planner')):
        log = tmp_path / f'{ns}.log'
        procs[ns] = (subprocess.Popen(
            [str(BIN / 'grasp_planner_node'), '--ros-args', '--params-file', str(small),
             '-r', f'__ns:=/{ns}', '-r', f'__node:={name}', '-p', f'hand_description:={hand}',
             '-p', f'cache_dir:={tmp_path / "cache"}'], stdout=open(log, 'w'),
            stderr=subprocess.STDOUT), log)
    node = rclpy.create_node('ns_client')
    try:
        answers = {}
        for ns, name in (('left_hand', 'planner'), ('right_hand', 'grasp_planner')):
            client = wait_for_service(node, GetGrasps, f'/{ns}/{name}/get_grasps')
            answers[ns] = call(node, client, GetGrasps.Request(object_id='box', max_count=2))
            assert answers[ns].success, answers[ns].message
        joints = {ns: set(a.grasps[0].joint_state.name) for ns, a in answers.items()}
        assert joints['left_hand'] != joints['right_hand']  # each its own hand
    finally:
        node.destroy_node()
        for proc, log in procs.values():
            proc.terminate()
            try:
                code = proc.wait(20)
            except subprocess.TimeoutExpired:
                proc.send_signal(signal.SIGUSR1)  # its stacks into the log
                time.sleep(1)
                proc.kill()
                code = 'hung'
            assert code == 0, log.read_text()


@pytest.mark.parametrize('key,override,message', [
    ('other_node', {}, '.mesh: not set'),  # a file keyed for another node
    ('grasp_planner', {'positions': -5}, 'positions'),  # outside its range
    ('grasp_planner', {'friction': "'high'"}, 'friction'),  # wrong type
])
def test_unusable_parameter_files_exit_2_with_one_line(tmp_path, key, override, message):
    params = write_params(tmp_path / 'p.yaml', node_name=key, cache_dir=str(tmp_path / 'c'),
                          **override)
    r = subprocess.run([str(BIN / 'grasp_planner_node'), '--ros-args', '--params-file',
                        str(params)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2, r.stderr
    assert message in r.stderr and 'Traceback' not in r.stderr
    assert len(r.stderr.strip().splitlines()) == 1, r.stderr
