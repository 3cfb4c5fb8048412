"""The node as ROS users drive it: the real ros2 command line and ros2 launch.

ros2cli, launch and launch_ros are the upstream Jazzy sources of ../shared/ros_sources,
installed into the venv by the test set-up (tools/install_ros_tools.sh); the package is
found through the venv's ament index (tools/register_ament.py). Every command is the
``ros2`` console script in its own process, as a user types it; each test asserts what
the command printed.
"""
from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from ..conftest import write_params

BIN = Path(sys.executable).parent
VENV = BIN.parent
ROOT = Path(__file__).resolve().parents[3]
NODE = '/cli_planner'
TOPICS = {'grasp_poses': 'geometry_msgs/msg/PoseArray',
          'grasp_joint_states': 'sensor_msgs/msg/JointState',
          'pre_grasp_poses': 'geometry_msgs/msg/PoseArray',
          'pre_grasp_joint_states': 'sensor_msgs/msg/JointState',
          'squeeze_joint_states': 'sensor_msgs/msg/JointState',
          'grasp_markers': 'visualization_msgs/msg/MarkerArray',
          'grasp_list_info': 'grasp_planner_interfaces/msg/GraspListInfo'}
# Graph queries go through the ros2 daemon, as a user's do (it keeps the graph between
# commands; stopped when the module ends); the param verbs wait up to 10 s for the node;
# latched topics are echoed as a user subscribes to them.
PARAM = ('--timeout', '10')
LATCHED = ('--once', '--no-daemon', '--qos-durability', 'transient_local',
           '--qos-reliability', 'reliable')


def ros2(*args: str, timeout: float = 90.0, check: bool = True
         ) -> subprocess.CompletedProcess:
    """Run ``ros2 ARGS`` and return what it printed (a failure shows it all)."""
    done = subprocess.run([str(BIN / 'ros2'), *args], capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL)
    if check:
        assert done.returncode == 0, f'ros2 {" ".join(args)}: exit {done.returncode}\n' \
            f'{done.stdout}\n{done.stderr}'
    return done


class Started:
    """A command (``ros2 run`` / ``ros2 launch``) in its own session, its output in a file.

    Stopped as a terminal's Ctrl-C stops it: SIGINT to its whole process group.
    """

    def __init__(self, args: list[str], log: Path) -> None:
        self.log = log
        self.proc = subprocess.Popen([str(BIN / 'ros2'), *args], stdout=open(log, 'w'),
                                     stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                     start_new_session=True)

    def wait_for(self, text: str, timeout: float = 300.0) -> None:
        deadline = time.monotonic() + timeout
        while text not in self.log.read_text():
            assert self.proc.poll() is None, self.log.read_text()
            assert time.monotonic() < deadline, f'no {text!r} in:\n{self.log.read_text()}'
            time.sleep(0.2)

    def stop(self, timeout: float = 30.0) -> int:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait()
        return self.proc.returncode


def until(condition, what: str, timeout: float = 60.0) -> None:
    """Ask again until ``condition()`` holds (the graph takes a moment to show a node)."""
    deadline = time.monotonic() + timeout
    while not condition():
        assert time.monotonic() < deadline, f'{what}: not seen in {timeout:g} s'
        time.sleep(0.5)


@pytest.fixture(scope='module')
def daemon():
    """The ros2 daemon the param verbs start: stopped when the module ends."""
    yield
    ros2('daemon', 'stop', check=False)


@pytest.fixture(scope='module')
def cli_node(ros, node_dir, list_cache, daemon):
    """The node started by ``ros2 run``, as the README says."""
    params = write_params(node_dir / 'cli.yaml', node_name='/**', cache_dir=str(list_cache))
    node = Started(['run', 'grasp_planner_ros', 'grasp_planner_node', '--ros-args',
                    '--params-file', str(params), '-r', f'__node:={NODE[1:]}'],
                   node_dir / 'cli.log')
    node.wait_for('serving ')
    yield node
    assert node.stop() == 0, node.log.read_text()


def test_the_package_is_in_the_venv_s_ament_index(daemon):
    assert ros2('pkg', 'prefix', 'grasp_planner_ros').stdout.strip() == str(VENV)
    exes = ros2('pkg', 'executables', 'grasp_planner_ros').stdout.split()
    assert {'grasp_planner_node', 'grasp_planner_lifecycle_node'} <= set(exes)
    xml = ros2('pkg', 'xml', 'grasp_planner_ros', '--tag', 'name').stdout.strip()
    assert xml == 'grasp_planner_ros'


def _fields(path: Path) -> list[str]:
    """Field names of a .msg / .srv / .action file (comments, constants left out)."""
    names = []
    for line in path.read_text().splitlines():
        line = line.split('#', 1)[0].strip()
        if line and line != '---' and '=' not in line:
            names.append(line.split()[1])
    return names


@pytest.mark.parametrize('definition', sorted(
    (ROOT / 'msg_defs').glob('*/*.*')), ids=lambda p: p.name)
def test_interface_show_prints_every_project_type(definition, daemon):
    kind = definition.parent.name
    if kind not in ('msg', 'srv', 'action'):
        pytest.fail(f'unexpected interface folder {kind}')
    shown = ros2('interface', 'show',
                 f'grasp_planner_interfaces/{kind}/{definition.stem}').stdout
    for name in _fields(definition):
        assert re.search(rf'^\S+\s+{name}\b', shown, re.M), (name, shown)


def test_node_and_topic_list_info_and_echo(cli_node):
    until(lambda: NODE in ros2('node', 'list').stdout.split(), 'the node in ros2 node list')
    until(lambda: all(f'{NODE}/{t} [{k}]' in ros2('topic', 'list', '-t').stdout
                      for t, k in TOPICS.items()), 'every topic in ros2 topic list -t')
    for topic, kind in TOPICS.items():
        info = ros2('topic', 'info', '-v', f'{NODE}/{topic}').stdout
        assert 'Publisher count: 1' in info and 'TRANSIENT_LOCAL' in info, info
    answer = ros2('service', 'call', f'{NODE}/get_grasps',
                  'grasp_planner_interfaces/srv/GetGrasps',
                  '{object_id: box, max_count: 3}').stdout
    assert 'success=True' in answer, answer[-2000:]
    assert re.search(r"message=.3 of \d+ grasps for 'box'", answer), answer[:2000]
    for topic, kind in TOPICS.items():  # a late echo gets the list get_grasps just served
        echoed = ros2('topic', 'echo', *LATCHED, f'{NODE}/{topic}', kind).stdout
        assert 'box_frame' in echoed, (topic, echoed)
    info = ros2('topic', 'echo', *LATCHED, f'{NODE}/grasp_list_info',
                TOPICS['grasp_list_info']).stdout
    assert 'object_id: box' in info and 'request: get_grasps' in info, info


def test_service_call_of_select_grasps(cli_node):
    answer = ros2('service', 'call', f'{NODE}/select_grasps',
                  'grasp_planner_interfaces/srv/SelectGrasps',
                  '{object_id: mug, max_count: 2, object_pose: {header: {frame_id: world}, '
                  'pose: {position: {x: 0.5}, orientation: {w: 1.0}}}}').stdout
    assert 'success=True' in answer and 'valid grasps among the first' in answer, answer
    assert "frame_id='world'" in answer


def test_param_describe_set_get_and_refusals(cli_node):
    described = ros2('param', 'describe', *PARAM, NODE, 'positions').stdout
    assert 'Type: integer' in described and 'Min value: 1' in described, described
    assert 'Max value: 1000000' in described
    done = ros2('param', 'set', *PARAM, NODE, 'max_select_seconds', '0.25').stdout
    assert 'Set parameter successful' in done, done
    got = ros2('param', 'get', *PARAM, NODE, 'max_select_seconds').stdout
    assert 'Double value is: 0.25' in got, got
    low = ros2('param', 'set', *PARAM, NODE, 'positions', '0', check=False)
    assert 'Setting parameter failed' in low.stderr and '1000000' in low.stderr, low.stderr
    assert 'Integer value is: 25' in ros2('param', 'get', *PARAM, NODE, 'positions').stdout
    fixed = ros2('param', 'set', *PARAM, NODE, 'cache_dir', '/tmp/elsewhere', check=False)
    assert 'Setting parameter failed' in fixed.stderr and 'read-only' in fixed.stderr, \
        fixed.stderr
    listed = ros2('param', 'list', NODE).stdout.split()
    assert {'job_processes', 'positions', 'objects.mug.mesh'} <= set(listed)


def test_action_send_goal_with_feedback_and_cancel(cli_node, tmp_path):
    done = ros2('action', 'send_goal', '--feedback', f'{NODE}/compute_grasps',
                'grasp_planner_interfaces/action/ComputeGrasps',
                '{object_id: box, positions: 14, orientations: 16}', timeout=300).stdout
    assert 'Feedback:' in done and 'frames_total:' in done, done
    assert 'Goal finished with status: SUCCEEDED' in done and 'success: true' in done, done
    goal = Started(['action', 'send_goal', '--feedback', f'{NODE}/compute_grasps',
                    'grasp_planner_interfaces/action/ComputeGrasps',
                    '{object_id: box, positions: 300, orientations: 300}'],
                   tmp_path / 'goal.log')
    goal.wait_for('Feedback:', 120)
    # Ctrl-C on send_goal cannot cancel in this Jazzy ros2cli (rclpy's SIGINT handler
    # shuts the context down first: "Exception while canceling goal: None", ros2/rclpy
    # #1390, fixed by ros2/ros2cli#956 after it): cancel as a second terminal would, by
    # the action's cancel service (a zero goal id and stamp: every goal).
    cancel = ros2('service', 'call', f'{NODE}/compute_grasps/_action/cancel_goal',
                  'action_msgs/srv/CancelGoal', '{}').stdout
    assert 'return_code=0' in cancel and 'goals_canceling=[action_msgs.msg.GoalInfo' in \
        cancel, cancel
    goal.wait_for('Goal finished with status: CANCELED', 120)
    assert goal.proc.wait(30) == 0
    assert 'canceled' in goal.log.read_text()  # the result's message


def test_lifecycle_transitions_with_ros2_lifecycle(ros, tmp_path, daemon):
    params = write_params(tmp_path / 'p.yaml', node_name='/**', object_ids="['box']",
                          cache_dir=str(tmp_path / 'c'), positions=10, orientations=12)
    managed = Started(['run', 'grasp_planner_ros', 'grasp_planner_lifecycle_node',
                       '--ros-args', '--params-file', str(params), '-r',
                       '__node:=cli_managed'], tmp_path / 'managed.log')
    try:
        until(lambda: '/cli_managed' in ros2('lifecycle', 'nodes').stdout.split(),
              'the lifecycle node in ros2 lifecycle nodes')
        assert 'unconfigured [1]' in ros2('lifecycle', 'get', '/cli_managed').stdout
        for transition, state in (('configure', 'inactive [2]'), ('activate', 'active [3]'),
                                  ('deactivate', 'inactive [2]'),
                                  ('cleanup', 'unconfigured [1]'),
                                  ('shutdown', 'finalized [4]')):
            assert 'Transitioning successful' in ros2('lifecycle', 'set', '/cli_managed',
                                                      transition).stdout
            assert state in ros2('lifecycle', 'get', '/cli_managed').stdout
    finally:
        assert managed.stop() == 0, managed.log.read_text()


@pytest.mark.parametrize('arguments, name, lifecycle', [
    ([], '/grasp_planner', False),
    (['namespace:=left_hand'], '/left_hand/grasp_planner', False),
    (['lifecycle:=true'], '/grasp_planner', True)], ids=['plain', 'namespace', 'lifecycle'])
def test_ros2_launch(arguments, name, lifecycle, ros, tmp_path, list_cache, daemon):
    params = write_params(tmp_path / 'p.yaml', node_name='/**', cache_dir=str(list_cache))
    launch = Started(['launch', 'grasp_planner_ros', 'grasp_planner.launch.py',
                      f'params_file:={params}', *arguments], tmp_path / 'launch.log')
    try:
        if lifecycle:
            until(lambda: name in ros2('lifecycle', 'nodes').stdout.split(),
                  f'{name} in ros2 lifecycle nodes')
            assert 'unconfigured [1]' in ros2('lifecycle', 'get', name).stdout
            ros2('lifecycle', 'set', name, 'configure')
            ros2('lifecycle', 'set', name, 'activate')
        else:
            launch.wait_for('serving ')
        answer = ros2('service', 'call', f'{name}/get_grasps',
                      'grasp_planner_interfaces/srv/GetGrasps',
                      '{object_id: mug, max_count: 2}').stdout
        assert 'success=True' in answer or 'is computing' in answer, answer
        until(lambda: name in ros2('node', 'list').stdout.split(), f'{name} listed')
    finally:
        assert launch.stop() == 0, launch.log.read_text()
