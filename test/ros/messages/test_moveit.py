"""Grasps as moveit_msgs/Grasp, against the real moveit_msgs.

moveit_msgs (with octomap_msgs and object_recognition_msgs) has no PyPI wheel: the test
set-up builds the upstream sources of ../shared/ros_sources with colcon into the venv
(tools/install_ros_tools.sh). Every field the conversion fills is compared after a trip
through CDR; the message definition the conversion relies on is read from the installed
package; without moveit_msgs the conversion is one clear error.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from builtin_interfaces.msg import Time
from rclpy.serialization import deserialize_message, serialize_message

from grasp_planner_ros.ros.messages import conversions
from grasp_planner_ros.ros.messages.moveit import to_moveit_grasps

from .test_conversions import _list

VENV = Path(sys.executable).parent.parent
FIELDS = {  # what to_moveit_grasps fills, as moveit_msgs 2.x defines it
    'Grasp': ['string id', 'trajectory_msgs/JointTrajectory pre_grasp_posture',
              'trajectory_msgs/JointTrajectory grasp_posture',
              'geometry_msgs/PoseStamped grasp_pose', 'float64 grasp_quality',
              'GripperTranslation pre_grasp_approach', 'GripperTranslation post_grasp_retreat',
              'GripperTranslation post_place_retreat', 'float32 max_contact_force',
              'string[] allowed_touch_objects'],
    'GripperTranslation': ['geometry_msgs/Vector3Stamped direction', 'float32 desired_distance',
                           'float32 min_distance'],
}


def _definition(name: str) -> list[str]:
    """The field lines of the installed moveit_msgs/msg/<name>.msg (comments dropped)."""
    text = (VENV / 'share' / 'moveit_msgs' / 'msg' / f'{name}.msg').read_text()
    lines = (line.split('#', 1)[0].strip() for line in text.splitlines())
    return [' '.join(line.split()) for line in lines if line]


def test_the_installed_definitions_are_the_fields_the_conversion_fills():
    for name, fields in FIELDS.items():
        assert _definition(name) == fields, name


def test_grasps_convert_to_moveit_msgs_field_by_field():
    from moveit_msgs.msg import Grasp as MoveItGrasp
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
        assert m.post_grasp_retreat.desired_distance == 0.0  # the scene's to choose
    # A list planned with another squeeze force states it.
    assert {m.max_contact_force for m in to_moveit_grasps(ours, 'mug', 10.0)} == {10.0}
    old = conversions.grasp_msgs(_list(executable=False), 'mug', 'mug_frame', Time(), 'ab', 5)
    assert all(m.max_contact_force == 0.0 and not m.grasp_posture.points
               for m in to_moveit_grasps(old, 'mug'))


PROBE = '''
import sys
sys.modules['moveit_msgs'] = None  # as on a machine without MoveIt
from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.ros.messages.moveit import to_moveit_grasps
try:
    to_moveit_grasps([], 'mug')
except PlannerInputError as exc:
    print(exc)
'''


def test_without_moveit_msgs_the_conversion_says_what_is_missing():
    done = subprocess.run([sys.executable, '-c', PROBE], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith('moveit_msgs: cannot be imported'), done.stdout
    assert 'ros-jazzy-moveit-msgs' in done.stdout
