"""The package as a full ROS 2 install sees it: built by colcon, run from the install tree.

``ros2 run grasp_planner_ros grasp_planner_node`` executes
``<prefix>/lib/grasp_planner_ros/grasp_planner_node`` of the package found in the ament
index; this builds the package with the venv's colcon into a temporary install prefix
and starts it from there with the real ``ros2 launch`` (test set-up) and the installed
launch file and config, importing the installed copy, not the source tree.
"""
import os
import random
import signal
import subprocess
import sys
from pathlib import Path

from .processes import children as _children

ROOT = Path(__file__).resolve().parents[1]
VENV = Path(sys.executable).parent.parent


def test_colcon_install_is_complete_and_runs(tmp_path):
    env = dict(os.environ, AMENT_PREFIX_PATH=str(VENV), CMAKE_PREFIX_PATH=str(VENV),
               PATH=f'{VENV / "bin"}{os.pathsep}{os.environ["PATH"]}')
    build = subprocess.run(
        [str(VENV / 'bin' / 'colcon'), '--log-base', str(tmp_path / 'log'), 'build',
         '--base-paths', str(ROOT), '--packages-select', 'grasp_planner_ros',
         '--build-base', str(tmp_path / 'build'), '--install-base', str(tmp_path / 'install')],
        cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stdout + build.stderr
    prefix = tmp_path / 'install' / 'grasp_planner_ros'
    assert (prefix / 'share/ament_index/resource_index/packages/grasp_planner_ros').is_file()
    assert (prefix / 'share/grasp_planner_ros/package.xml').is_file()
    assert (prefix / 'share/grasp_planner_ros/config/default.yaml').is_file()
    assert (prefix / 'share/grasp_planner_ros/launch/grasp_planner.launch.py').is_file()
    for exe in ('grasp_planner_node', 'grasp_planner_lifecycle_node', 'grasp-planner',
                'grasp_planner_demo'):
        assert os.access(prefix / 'lib/grasp_planner_ros' / exe, os.X_OK), exe
    site = prefix / 'lib' / f'python{sys.version_info.major}.{sys.version_info.minor}' / \
        'site-packages'
    source = ROOT / 'grasp_planner_ros' / 'resources'
    shipped = sorted(p.relative_to(source) for p in source.rglob('*') if p.is_file())
    installed = site / 'grasp_planner_ros' / 'resources'
    assert shipped and all((installed / p).is_file() for p in shipped), \
        [str(p) for p in shipped if not (installed / p).is_file()]

    run_env = dict(env, PYTHONPATH=str(site))
    probe = subprocess.run(
        [sys.executable, '-c', 'import grasp_planner_ros; print(grasp_planner_ros.__file__); '
         'from grasp_planner_ros.core.hand.model import load_hand; '
         'from grasp_planner_ros.core.selection.arm import ArmModel; '
         'print(load_hand("sah_right").name, len(ArmModel("arm6").model.names))'],
        cwd=tmp_path, env=run_env, capture_output=True, text=True, timeout=120)
    assert probe.returncode == 0, probe.stderr
    assert probe.stdout.splitlines()[0].startswith(str(site)), probe.stdout
    # ros2 launch (the real one, test set-up) of the installed launch file, with the
    # installed config: the install overlays the venv, so its node is the one started.
    config = prefix / 'share/grasp_planner_ros/config/default.yaml'
    params = tmp_path / 'small.yaml'
    params.write_text(config.read_text().replace('object_ids: [mug, box, can]',
                                                 'object_ids: [box]')
                      .replace('positions: 60', 'positions: 10')
                      .replace('orientations: 60', 'orientations: 12')
                      .replace('~/.cache/grasp_planner_ros', str(tmp_path / 'cache')))
    domain = str(random.randint(100, 160))
    node_env = dict(run_env, ROS_DOMAIN_ID=domain, ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST',
                    AMENT_PREFIX_PATH=f'{prefix}{os.pathsep}{VENV}')
    launch = subprocess.Popen(
        [str(VENV / 'bin' / 'ros2'), 'launch', 'grasp_planner_ros', 'grasp_planner.launch.py',
         f'params_file:={params}', 'namespace:=installed'],
        cwd=tmp_path, env=node_env, stdout=open(tmp_path / 'node.log', 'w'),
        stderr=subprocess.STDOUT, start_new_session=True)
    try:
        demo = subprocess.run([str(prefix / 'lib/grasp_planner_ros/grasp_planner_demo'),
                               '--object', 'box', '--count', '3', '--service',
                               '/installed/grasp_planner/get_grasps', '--timeout', '120'],
                              cwd=tmp_path, env=node_env, capture_output=True, text=True,
                              timeout=180)
        started = [Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0')
                   for pid in _children(launch.pid)]
    finally:
        os.killpg(launch.pid, signal.SIGINT)  # as Ctrl-C in a terminal
        assert launch.wait(30) == 0, (tmp_path / 'node.log').read_text()
    node_exe = str(prefix / 'lib/grasp_planner_ros/grasp_planner_node').encode()
    assert any(node_exe in argv for argv in started), started
    assert demo.returncode == 0, demo.stderr + (tmp_path / 'node.log').read_text()
    assert "grasps for 'box'" in demo.stdout and len(demo.stdout.splitlines()) >= 5

    params = tmp_path / 'bad.yaml'
    params.write_text('/**:\n  ros__parameters:\n    positions: 0\n')
    node = subprocess.run([str(prefix / 'lib/grasp_planner_ros/grasp_planner_node'),
                           '--ros-args', '--params-file', str(params)],
                          cwd=tmp_path, env=run_env, capture_output=True, text=True,
                          timeout=120)
    assert node.returncode == 2 and 'parameter positions' in node.stderr, node.stderr
