"""A grasp list as grasp_planner_interfaces/PackedGrasps: one flat array per field.

Python clients read this form far faster than Grasp[] (rclpy builds a Python object per
nested message); ``pack_list`` builds the arrays once per list, ``packed_msg`` slices them
per request, ``unpack_grasps`` turns a packed message back into Grasp messages. Frames
and units as in conversions.py.
"""
from __future__ import annotations

import array
from dataclasses import dataclass

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseStamped, Quaternion, Vector3
from grasp_planner_interfaces.msg import Contact, Grasp, PackedGrasps
from sensor_msgs.msg import JointState
from std_msgs.msg import Header

from ..core.errors import PlannerInputError
from ..core.grasp_list import GraspList


@dataclass(frozen=True)
class PackedList:
    """A grasp list as flat arrays in PackedGrasps' layout (units and frames as there)."""

    ranks: np.ndarray              # (N,) uint32
    qualities: np.ndarray          # (N,)
    palm_poses: np.ndarray         # (N, 7) x y z qx qy qz qw, object frame (m)
    joint_names: list[str]
    joint_positions: np.ndarray    # (N, J) rad
    finger_names: list[str]
    contact_starts: np.ndarray     # (N + 1,) uint32
    contact_fingers: np.ndarray    # (C,) uint8, index into finger_names
    contact_positions: np.ndarray  # (C, 3) object frame (m)
    contact_normals: np.ndarray    # (C, 3) outward unit normals
    curvature_scores: np.ndarray   # (C,)


def pack_list(grasps: GraspList) -> PackedList:
    """Flat arrays of a whole list (built once per list; ``packed_msg`` slices them)."""
    fingers = [f['name'] for f in grasps.hand.get('fingers', [])]
    gs = grasps.grasps
    names = list(gs[0].joint_names) if gs else []
    if any(list(g.joint_names) != names for g in gs):
        raise PlannerInputError('grasp list', 'grasps name different joints; cannot pack')
    contacts = [c for g in gs for c in g.contacts]
    unknown = {c.finger for c in contacts} - set(fingers)
    if unknown or len(fingers) > 255:
        raise PlannerInputError('grasp list', f'contacts of fingers not in the hand: {unknown}')
    starts = np.concatenate([[0], np.cumsum([len(g.contacts) for g in gs])])
    return PackedList(
        ranks=np.array([g.rank for g in gs], dtype=np.uint32),
        qualities=np.array([g.quality for g in gs], dtype=float),
        palm_poses=np.array([g.palm_pose['position'] + g.palm_pose['orientation']
                             for g in gs], dtype=float).reshape(-1, 7),
        joint_names=names,
        joint_positions=np.array([g.joint_positions for g in gs],
                                 dtype=float).reshape(len(gs), len(names)),
        finger_names=fingers,
        contact_starts=starts.astype(np.uint32),
        contact_fingers=np.array([fingers.index(c.finger) for c in contacts], dtype=np.uint8),
        contact_positions=np.array([c.position for c in contacts], dtype=float).reshape(-1, 3),
        contact_normals=np.array([c.normal for c in contacts], dtype=float).reshape(-1, 3),
        curvature_scores=np.array([c.curvature_score for c in contacts], dtype=float))


def _flat(values: np.ndarray, code: str) -> array.array:
    dtype = {'d': np.float64, 'I': np.uint32, 'B': np.uint8}[code]
    return array.array(code, np.ascontiguousarray(values, dtype=dtype).tobytes())


def packed_msg(packed: PackedList, count: int, frame_id: str, stamp: Time,
               id_prefix: str) -> PackedGrasps:
    """Build the PackedGrasps of the first ``count`` grasps (poses in ``frame_id``)."""
    n = min(count, len(packed.ranks))
    c = int(packed.contact_starts[n])
    return PackedGrasps(
        header=Header(stamp=stamp, frame_id=frame_id), id_prefix=id_prefix,
        ranks=_flat(packed.ranks[:n], 'I'), qualities=_flat(packed.qualities[:n], 'd'),
        palm_poses=_flat(packed.palm_poses[:n], 'd'), joint_names=list(packed.joint_names),
        joint_positions=_flat(packed.joint_positions[:n], 'd'),
        finger_names=list(packed.finger_names),
        contact_starts=_flat(packed.contact_starts[:n + 1], 'I'),
        contact_fingers=_flat(packed.contact_fingers[:c], 'B'),
        contact_positions=_flat(packed.contact_positions[:c], 'd'),
        contact_normals=_flat(packed.contact_normals[:c], 'd'),
        curvature_scores=_flat(packed.curvature_scores[:c], 'd'))


def unpack_grasps(msg: PackedGrasps) -> list[Grasp]:
    """Grasp messages of a PackedGrasps, best first (PlannerInputError if inconsistent)."""
    n, j = len(msg.ranks), len(msg.joint_names)
    starts = list(msg.contact_starts)
    c = starts[-1] if starts else 0
    if (len(msg.qualities) != n or len(msg.palm_poses) != 7 * n
            or len(msg.joint_positions) != j * n or len(starts) != n + 1
            or len(msg.contact_fingers) != c or len(msg.contact_positions) != 3 * c
            or len(msg.contact_normals) != 3 * c or len(msg.curvature_scores) != c
            or any(b < a for a, b in zip(starts, starts[1:]))
            or any(f >= len(msg.finger_names) for f in msg.contact_fingers)):
        raise PlannerInputError('packed_grasps', 'array lengths do not match the layout')
    out = []
    for i in range(n):
        p = msg.palm_poses[7 * i:7 * i + 7]
        pose = Pose(position=Point(x=p[0], y=p[1], z=p[2]),
                    orientation=Quaternion(x=p[3], y=p[4], z=p[5], w=p[6]))
        contacts = [Contact(finger=msg.finger_names[msg.contact_fingers[k]],
                            position=Point(x=msg.contact_positions[3 * k],
                                           y=msg.contact_positions[3 * k + 1],
                                           z=msg.contact_positions[3 * k + 2]),
                            normal=Vector3(x=msg.contact_normals[3 * k],
                                           y=msg.contact_normals[3 * k + 1],
                                           z=msg.contact_normals[3 * k + 2]),
                            curvature_score=msg.curvature_scores[k])
                    for k in range(starts[i], starts[i + 1])]
        out.append(Grasp(id=f'{msg.id_prefix}{msg.ranks[i]}', rank=msg.ranks[i],
                         palm_pose=PoseStamped(header=msg.header, pose=pose),
                         joint_state=JointState(header=msg.header, name=list(msg.joint_names),
                                                position=list(msg.joint_positions[j * i:
                                                                                  j * i + j])),
                         contacts=contacts, quality=msg.qualities[i]))
    return out
