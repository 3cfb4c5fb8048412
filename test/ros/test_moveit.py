"""Grasps as moveit_msgs/Grasp: the conversion against a moveit_msgs built by colcon.

moveit_msgs has no PyPI wheel, so this builds an ament interface package named
moveit_msgs holding the two types the conversion fills, with moveit_msgs' field layout
(Grasp.msg and GripperTranslation.msg of moveit_msgs 2.x: names, types, order), and runs
the conversion in a process that imports it; the result goes through CDR and back.
Without a moveit_msgs the conversion is one clear error.
"""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from grasp_planner_ros.core.errors import PlannerInputError
from grasp_planner_ros.ros.moveit import to_moveit_grasps

VENV = Path(sys.executable).parent.parent
FIELDS = {  # moveit_msgs/msg/Grasp.msg and GripperTranslation.msg, field by field
    'Grasp': ['string id', 'trajectory_msgs/JointTrajectory pre_grasp_posture',
              'trajectory_msgs/JointTrajectory grasp_posture',
              'geometry_msgs/PoseStamped grasp_pose', 'float64 grasp_quality',
              'GripperTranslation pre_grasp_approach', 'GripperTranslation post_grasp_retreat',
              'GripperTranslation post_place_retreat', 'float32 max_contact_force',
              'string[] allowed_touch_objects'],
    'GripperTranslation': ['geometry_msgs/Vector3Stamped direction', 'float32 desired_distance',
                           'float32 min_distance'],
}
CMAKE = '''
cmake_minimum_required(VERSION 3.16)
project(moveit_msgs)
find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
foreach(_pkg builtin_interfaces std_msgs geometry_msgs trajectory_msgs service_msgs)
  find_package(${_pkg} REQUIRED)
  set(_target ${_pkg}::${_pkg}__rosidl_generator_py)
  if(TARGET ${_target})
    get_target_property(_dirs ${_target} INTERFACE_INCLUDE_DIRECTORIES)
    list(FILTER _dirs EXCLUDE REGEX "^/opt/python")
    list(APPEND _dirs ${Python3_INCLUDE_DIRS})
    set_target_properties(${_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_dirs}")
  endif()
endforeach()
rosidl_generate_interfaces(${PROJECT_NAME} "msg/Grasp.msg" "msg/GripperTranslation.msg"
  DEPENDENCIES builtin_interfaces std_msgs geometry_msgs trajectory_msgs)
ament_export_dependencies(rosidl_default_runtime)
ament_package()
'''
PACKAGE = '''<?xml version="1.0"?>
<package format="3">
  <name>moveit_msgs</name><version>2.0.0</version>
  <description>moveit_msgs Grasp and GripperTranslation, built for a test</description>
  <maintainer email="test@example.com">test</maintainer><license>BSD</license>
  <buildtool_depend>ament_cmake</buildtool_depend>
  <buildtool_depend>rosidl_default_generators</buildtool_depend>
  <depend>geometry_msgs</depend><depend>trajectory_msgs</depend><depend>std_msgs</depend>
  <exec_depend>rosidl_default_runtime</exec_depend>
  <member_of_group>rosidl_interface_packages</member_of_group>
  <export><build_type>ament_cmake</build_type></export>
</package>
'''
PROBE = textwrap.dedent('''
    import sys
    from rclpy.serialization import deserialize_message, serialize_message
    from moveit_msgs.msg import Grasp as MoveItGrasp
    from builtin_interfaces.msg import Time
    sys.path.insert(0, sys.argv[1])
    from test.ros.test_conversions import _list
    from grasp_planner_ros.ros import conversions
    from grasp_planner_ros.ros.moveit import to_moveit_grasps
    ours = conversions.grasp_msgs(_list(), 'mug', 'mug_frame', Time(sec=7), 'ab' * 32, 5)
    moved = [deserialize_message(serialize_message(m), MoveItGrasp)
             for m in to_moveit_grasps(ours, 'mug')]
    assert len(moved) == len(ours) == 5
    for g, m in zip(ours, moved):
        assert m.id == g.id and m.grasp_quality == g.quality
        assert m.grasp_pose == g.palm_pose and m.grasp_pose.header.frame_id == 'mug_frame'
        assert m.pre_grasp_posture == g.pre_grasp_posture
        assert m.grasp_posture == g.grasp_posture and len(m.grasp_posture.points) == 2
        a, b = m.pre_grasp_approach, g.pre_grasp_approach
        assert a.direction == b.direction and a.direction.header.frame_id == 'mug_frame'
        # float32 on the wire: equal to float32 precision
        assert abs(a.desired_distance - b.desired_distance) < 1e-6
        assert abs(a.min_distance - b.min_distance) < 1e-6
        assert abs(a.desired_distance - 0.1) < 1e-6 and abs(a.min_distance - 0.05) < 1e-6
        assert m.max_contact_force == 5.0 and list(m.allowed_touch_objects) == ['mug']
    old = conversions.grasp_msgs(_list(executable=False), 'mug', 'mug_frame', Time(), 'ab', 5)
    assert all(m.max_contact_force == 0.0 and not m.grasp_posture.points
               for m in to_moveit_grasps(old, 'mug'))
    print('converted', len(moved))
''')


@pytest.fixture(scope='module')
def moveit_prefix(tmp_path_factory) -> Path:
    """An install prefix holding the moveit_msgs package built here."""
    root = tmp_path_factory.mktemp('moveit')
    pkg = root / 'src' / 'moveit_msgs'
    (pkg / 'msg').mkdir(parents=True)
    for name, fields in FIELDS.items():
        (pkg / 'msg' / f'{name}.msg').write_text('\n'.join(fields) + '\n')
    (pkg / 'CMakeLists.txt').write_text(CMAKE)
    (pkg / 'package.xml').write_text(PACKAGE)
    env = dict(os.environ, AMENT_PREFIX_PATH=str(VENV), CMAKE_PREFIX_PATH=str(VENV),
               PATH=f'{VENV / "bin"}{os.pathsep}{os.environ["PATH"]}')
    build = subprocess.run(
        [str(VENV / 'bin' / 'colcon'), '--log-base', str(root / 'log'), 'build',
         '--base-paths', str(root / 'src'), '--merge-install',
         '--build-base', str(root / 'build'), '--install-base', str(root / 'install'),
         '--cmake-args', f'-DPython3_EXECUTABLE={VENV / "bin" / "python"}',
         '-DBUILD_TESTING=OFF'],
        cwd=root, env=env, capture_output=True, text=True, timeout=900)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-3000:]
    return root / 'install'


def test_without_moveit_msgs_the_conversion_says_what_is_missing():
    with pytest.raises(PlannerInputError, match='moveit_msgs: cannot be imported'):
        to_moveit_grasps([], 'mug')


def test_grasps_convert_to_moveit_msgs_field_by_field(moveit_prefix):
    site = moveit_prefix / 'lib' / f'python{sys.version_info.major}.{sys.version_info.minor}' \
        / 'site-packages'
    env = dict(os.environ, PYTHONPATH=f'{site}{os.pathsep}{os.environ.get("PYTHONPATH", "")}',
               LD_LIBRARY_PATH=f'{moveit_prefix / "lib"}{os.pathsep}'
                               f'{os.environ.get("LD_LIBRARY_PATH", "")}',
               AMENT_PREFIX_PATH=f'{moveit_prefix}{os.pathsep}{VENV}')
    root = Path(__file__).resolve().parents[2]
    probe = subprocess.run([sys.executable, '-c', PROBE, str(root)], cwd=root, env=env,
                           capture_output=True, text=True, timeout=300)
    assert probe.returncode == 0, probe.stdout + probe.stderr
    assert 'converted 5' in probe.stdout
