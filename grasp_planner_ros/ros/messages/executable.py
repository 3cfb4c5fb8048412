"""The executable part of a grasp as messages: postures, approach, physics result.

Shaped like moveit_msgs/Grasp: ``pre_grasp_posture`` is a JointTrajectory of one point
(the fingers opened), ``grasp_posture`` one of two points (the contact posture at
0.5 s, the squeeze targets at 1 s: a position-controlled hand ends pressing with the
stated force), ``pre_grasp_approach`` the palm's straight approach (unit direction in
the header frame, desired and minimum distance in metres). A grasp of a version 1 list
has none of them: empty trajectories and a zero approach.
"""
from __future__ import annotations

from builtin_interfaces.msg import Duration, Time
from geometry_msgs.msg import Point, Pose, PoseArray, Vector3, Vector3Stamped
from grasp_planner_interfaces.msg import Grasp, GripperTranslation, PhysicsResult
from sensor_msgs.msg import JointState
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


def has_postures(grasp: Grasp) -> bool:
    """Whether ``grasp`` carries a pre-grasp and a squeeze posture (version 2 lists)."""
    return bool(grasp.pre_grasp_posture.points) and len(grasp.grasp_posture.points) >= 2


def pre_grasp_pose(grasp: Grasp) -> Pose:
    """Palm pose where the approach starts: ``desired_distance`` back along its direction.

    Same orientation as the grasp's palm pose, same frame; a grasp without an approach
    (version 1 list) gives its palm pose itself.
    """
    p, a = grasp.palm_pose.pose.position, grasp.pre_grasp_approach
    d, back = a.direction.vector, float(a.desired_distance)
    return Pose(position=Point(x=p.x - d.x * back, y=p.y - d.y * back, z=p.z - d.z * back),
                orientation=grasp.palm_pose.pose.orientation)


def pre_grasp_pose_array(grasps: list[Grasp], frame_id: str, stamp: Time) -> PoseArray:
    """Each grasp's pre-grasp palm pose (``pre_grasp_pose``), in rank order."""
    return PoseArray(header=Header(stamp=stamp, frame_id=frame_id),
                     poses=[pre_grasp_pose(g) for g in grasps])


def posture_states(grasps: list[Grasp], frame_id: str, stamp: Time, which: str
                   ) -> list[JointState]:
    """One JointState per grasp of its ``which`` posture: 'grasp', 'pre_grasp' or 'squeeze'.

    Every hand joint once (rad), in the grasp's joint_state order and the PoseArray's
    grasp order; a grasp without postures (version 1 list) gives its grasp posture.
    """
    header = Header(stamp=stamp, frame_id=frame_id)
    out = []
    for g in grasps:
        positions = list(g.joint_state.position)
        if which != 'grasp' and has_postures(g):
            point = g.pre_grasp_posture.points[0] if which == 'pre_grasp' else \
                g.grasp_posture.points[-1]
            by_name = dict(zip(g.grasp_posture.joint_names, point.positions))
            positions = [by_name.get(n, v) for n, v in zip(g.joint_state.name, positions)]
        out.append(JointState(header=header, name=list(g.joint_state.name),
                              position=positions))
    return out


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
    """Convert a grasp list's ``physics`` entry (physics/protocol.py) to a message (None: none)."""
    if result is None:
        return PhysicsResult()
    return PhysicsResult(validated=True, success=bool(result['success']),
                         directions_held=int(result['directions_held']),
                         max_shift=float(result['max_shift']),
                         max_turn_deg=float(result['max_turn_deg']),
                         penetration=float(result['penetration']),
                         tips_touching=int(result['tips_touching']))
