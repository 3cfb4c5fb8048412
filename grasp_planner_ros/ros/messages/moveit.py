"""Grasp messages as moveit_msgs/Grasp, for MoveIt's pick pipeline.

moveit_msgs is not a dependency (it has no PyPI wheel); where it can be imported (a ROS 2
install with MoveIt), ``to_moveit_grasps`` copies each grasp field by field:
``grasp_pose`` is the hand root link's pose (MoveIt's end-effector parent link must be
that link, or the caller composes the fixed transform between them), ``grasp_quality``
the ranking quality, ``pre_grasp_posture`` / ``grasp_posture`` the fingers opened and the
contact-then-squeeze trajectory, ``pre_grasp_approach`` the palm's straight approach,
``max_contact_force`` the force per contact the squeeze targets were computed for (0: a
version 1 grasp without them), ``allowed_touch_objects`` the grasped object. The
retreats are left empty: they depend on the scene (e.g. a lift in the world frame), which
the planner does not know.
"""
from __future__ import annotations

from typing import Any

from grasp_planner_interfaces.msg import Grasp

from ...core.base.errors import PlannerInputError
from ...core.hand.postures import SQUEEZE_FORCE
from .executable import has_postures


def moveit_types() -> tuple[Any, Any]:
    """Import the moveit_msgs Grasp and GripperTranslation classes (a clear error if absent)."""
    try:
        from moveit_msgs.msg import Grasp as MoveItGrasp, GripperTranslation
    except ImportError as exc:
        raise PlannerInputError(
            'moveit_msgs', f'cannot be imported ({exc}): source a ROS 2 install that has '
            'MoveIt (apt: ros-jazzy-moveit-msgs) to convert grasps to moveit_msgs/Grasp'
        ) from None
    return MoveItGrasp, GripperTranslation


def to_moveit_grasps(grasps: list[Grasp], object_id: str,
                     squeeze_force: float = SQUEEZE_FORCE) -> list[Any]:
    """Convert ``grasps`` (same frames and stamps) to moveit_msgs/Grasp, in rank order.

    ``squeeze_force``: N per contact that the list's squeeze postures were computed for
    (the planner's ``squeeze_force``, the node parameter of that name).
    """
    moveit_grasp, translation = moveit_types()
    out = []
    for g in grasps:
        a = g.pre_grasp_approach
        out.append(moveit_grasp(
            id=g.id, pre_grasp_posture=g.pre_grasp_posture, grasp_posture=g.grasp_posture,
            grasp_pose=g.palm_pose, grasp_quality=float(g.quality),
            pre_grasp_approach=translation(direction=a.direction,
                                           desired_distance=a.desired_distance,
                                           min_distance=a.min_distance),
            max_contact_force=squeeze_force if has_postures(g) else 0.0,
            allowed_touch_objects=[object_id]))
    return out
