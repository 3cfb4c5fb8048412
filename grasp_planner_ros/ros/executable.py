"""The executable part of a grasp as messages: postures, approach, physics result.

Shaped like moveit_msgs/Grasp: ``pre_grasp_posture`` is a JointTrajectory of one point
(the fingers opened), ``grasp_posture`` one of two points (the contact posture at
0.5 s, the squeeze targets at 1 s: a position-controlled hand ends pressing with the
stated force), ``pre_grasp_approach`` the palm's straight approach (unit direction in
the header frame, desired and minimum distance in metres). A grasp of a version 1 list
has none of them: empty trajectories and a zero approach.
"""
from __future__ import annotations

from builtin_interfaces.msg import Duration
from geometry_msgs.msg import Vector3, Vector3Stamped
from grasp_planner_interfaces.msg import Grasp, GripperTranslation, PhysicsResult
from std_msgs.msg import Header
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

CONTACT_TIME = Duration(sec=0, nanosec=500_000_000)
SQUEEZE_TIME = Duration(sec=1, nanosec=0)


def set_postures(msg: Grasp, header: Header, names: list[str], grasp: list[float],
                 pre: list[float] | None, squeeze: list[float] | None) -> None:
    """Fill ``pre_grasp_posture`` and ``grasp_posture`` (module doc); joint values in rad."""
    if pre is None or squeeze is None:
        return
    msg.pre_grasp_posture = JointTrajectory(header=header, joint_names=list(names), points=[
        JointTrajectoryPoint(positions=list(pre), time_from_start=Duration())])
    msg.grasp_posture = JointTrajectory(header=header, joint_names=list(names), points=[
        JointTrajectoryPoint(positions=list(grasp), time_from_start=CONTACT_TIME),
        JointTrajectoryPoint(positions=list(squeeze), time_from_start=SQUEEZE_TIME)])


def approach_msg(header: Header, direction: list[float] | None, distance: float = 0.0,
                 min_distance: float = 0.0) -> GripperTranslation:
    """Build the palm's approach (``direction`` unit, ``header``'s frame; None: none)."""
    if direction is None:
        return GripperTranslation(direction=Vector3Stamped(header=header))
    x, y, z = (float(v) for v in direction)
    return GripperTranslation(direction=Vector3Stamped(header=header, vector=Vector3(x=x, y=y,
                                                                                     z=z)),
                              desired_distance=float(distance), min_distance=float(min_distance))


def physics_msg(result: dict | None) -> PhysicsResult:
    """Convert a grasp list's ``physics`` entry (physics.py) to a message (None: not run)."""
    if result is None:
        return PhysicsResult()
    return PhysicsResult(validated=True, success=bool(result['success']),
                         directions_held=int(result['directions_held']),
                         max_shift=float(result['max_shift']),
                         max_turn_deg=float(result['max_turn_deg']),
                         penetration=float(result['penetration']),
                         tips_touching=int(result['tips_touching']))
