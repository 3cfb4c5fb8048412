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

from ...core.base.errors import PlannerInputError
from ...core.lists.grasp_list import PALM_FINGER, GraspList
from .executable import approach_msg, physics_msg, set_postures


_PHYSICS = ('directions_held', 'max_shift', 'max_turn_deg', 'penetration', 'tips_touching')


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
    link_names: list[str]          # the links that touch, once (first appearance order)
    contact_links: np.ndarray      # (C,) uint16 index into link_names
    peak_forces: np.ndarray        # (N,) N per N of load, 0: not computed
    pre_grasp: np.ndarray          # (N, J) rad, or (0, J) when the list has no postures
    squeeze: np.ndarray            # (N, J) rad, or (0, J)
    approach_directions: np.ndarray  # (N, 3) object frame, or (0, 3)
    approach_distances: np.ndarray   # (N, 2) desired, min (m), or (0, 2)
    physics_success: np.ndarray    # (N,) int8: -1 not validated, 0 failed, 1 held
    physics: np.ndarray            # (N, 5): directions held, max shift (m), max turn (deg),
    #                                penetration (m), tips touching; zeros if not validated


def pack_list(grasps: GraspList) -> PackedList:
    """Flat arrays of a whole list (built once per list; ``packed_msg`` slices them)."""
    fingers = [f['name'] for f in grasps.hand.get('fingers', [])]
    gs = grasps.grasps
    if any(g.palm_touches for g in gs) and PALM_FINGER not in fingers:
        fingers.append(PALM_FINGER)  # power grasps' palm contacts
    names = list(gs[0].joint_names) if gs else []
    if any(list(g.joint_names) != names for g in gs):
        raise PlannerInputError('grasp list', 'grasps name different joints; cannot pack')
    contacts = [c for g in gs for c in g.contacts]
    unknown = {c.finger for c in contacts} - set(fingers)
    if unknown or len(fingers) > 255:
        raise PlannerInputError('grasp list', f'contacts of fingers not in the hand: {unknown}')
    starts = np.concatenate([[0], np.cumsum([len(g.contacts) for g in gs])])
    link_index = {name: i for i, name in enumerate(dict.fromkeys(c.link for c in contacts))}
    executable = bool(gs) and all(g.pre_grasp_positions is not None and
                                  g.squeeze_positions is not None and g.approach for g in gs)
    rows = gs if executable else []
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
        curvature_scores=np.array([c.curvature_score for c in contacts], dtype=float),
        link_names=list(link_index),
        contact_links=np.array([link_index[c.link] for c in contacts], dtype=np.uint16),
        peak_forces=np.array([g.peak_force or 0.0 for g in gs], dtype=float),
        pre_grasp=np.array([g.pre_grasp_positions for g in rows],
                           dtype=float).reshape(len(rows), len(names)),
        squeeze=np.array([g.squeeze_positions for g in rows],
                         dtype=float).reshape(len(rows), len(names)),
        approach_directions=np.array([g.approach['direction'] for g in rows],
                                     dtype=float).reshape(-1, 3),
        approach_distances=np.array([[g.approach['distance'], g.approach['min_distance']]
                                     for g in rows], dtype=float).reshape(-1, 2),
        physics_success=np.array([-1 if g.physics is None else int(bool(g.physics['success']))
                                  for g in gs], dtype=np.int8),
        physics=np.array([[0.0] * 5 if g.physics is None else
                          [g.physics[k] for k in _PHYSICS] for g in gs],
                         dtype=float).reshape(len(gs), 5))


def _flat(values: np.ndarray, code: str) -> array.array:
    dtype = {'d': np.float64, 'I': np.uint32, 'H': np.uint16, 'B': np.uint8,
             'b': np.int8}[code]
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
        curvature_scores=_flat(packed.curvature_scores[:c], 'd'),
        link_names=list(packed.link_names),
        contact_links=_flat(packed.contact_links[:c], 'H'),
        peak_forces=_flat(packed.peak_forces[:n], 'd'),
        pre_grasp_positions=_flat(packed.pre_grasp[:n], 'd'),
        squeeze_positions=_flat(packed.squeeze[:n], 'd'),
        approach_directions=_flat(packed.approach_directions[:n], 'd'),
        approach_distances=_flat(packed.approach_distances[:n], 'd'),
        physics_success=_flat(packed.physics_success[:n], 'b'),
        physics_directions_held=_flat(packed.physics[:n, 0], 'B'),
        physics_max_shift=_flat(packed.physics[:n, 1], 'd'),
        physics_max_turn_deg=_flat(packed.physics[:n, 2], 'd'),
        physics_penetration=_flat(packed.physics[:n, 3], 'd'),
        physics_tips_touching=_flat(packed.physics[:n, 4], 'B'))


def unpack_grasps(msg: PackedGrasps) -> list[Grasp]:
    """Grasp messages of a PackedGrasps, best first (PlannerInputError if inconsistent)."""
    n, j = len(msg.ranks), len(msg.joint_names)
    starts = list(msg.contact_starts)
    c = starts[-1] if starts else 0
    if (len(msg.qualities) != n or len(msg.palm_poses) != 7 * n
            or len(msg.joint_positions) != j * n or len(starts) != n + 1
            or len(msg.contact_fingers) != c or len(msg.contact_positions) != 3 * c
            or len(msg.contact_normals) != 3 * c or len(msg.curvature_scores) != c
            or len(msg.contact_links) != c
            or any(k >= len(msg.link_names) for k in msg.contact_links)
            or len(msg.peak_forces) != n or len(msg.physics_success) != n
            or any(len(getattr(msg, f'physics_{k}')) != n for k in _PHYSICS)
            or len(msg.pre_grasp_positions) not in (0, j * n)
            or len(msg.squeeze_positions) != len(msg.pre_grasp_positions)
            or len(msg.approach_directions) != 3 * n * bool(msg.pre_grasp_positions)
            or len(msg.approach_distances) != 2 * n * bool(msg.pre_grasp_positions)
            or any(b < a for a, b in zip(starts, starts[1:]))
            or any(f >= len(msg.finger_names) for f in msg.contact_fingers)):
        raise PlannerInputError('packed_grasps', 'array lengths do not match the layout')
    out = []
    for i in range(n):
        p = msg.palm_poses[7 * i:7 * i + 7]
        pose = Pose(position=Point(x=p[0], y=p[1], z=p[2]),
                    orientation=Quaternion(x=p[3], y=p[4], z=p[5], w=p[6]))
        contacts = [Contact(finger=msg.finger_names[msg.contact_fingers[k]],
                            link=msg.link_names[msg.contact_links[k]],
                            position=Point(x=msg.contact_positions[3 * k],
                                           y=msg.contact_positions[3 * k + 1],
                                           z=msg.contact_positions[3 * k + 2]),
                            normal=Vector3(x=msg.contact_normals[3 * k],
                                           y=msg.contact_normals[3 * k + 1],
                                           z=msg.contact_normals[3 * k + 2]),
                            curvature_score=msg.curvature_scores[k])
                    for k in range(starts[i], starts[i + 1])]
        positions = list(msg.joint_positions[j * i:j * i + j])
        grasp = Grasp(id=f'{msg.id_prefix}{msg.ranks[i]}', rank=msg.ranks[i],
                      palm_pose=PoseStamped(header=msg.header, pose=pose),
                      joint_state=JointState(header=msg.header, name=list(msg.joint_names),
                                             position=positions),
                      contacts=contacts, quality=msg.qualities[i],
                      peak_force=msg.peak_forces[i])
        if msg.pre_grasp_positions:
            set_postures(grasp, msg.header, list(msg.joint_names), positions,
                         list(msg.pre_grasp_positions[j * i:j * i + j]),
                         list(msg.squeeze_positions[j * i:j * i + j]))
            grasp.pre_grasp_approach = approach_msg(
                msg.header, list(msg.approach_directions[3 * i:3 * i + 3]),
                *msg.approach_distances[2 * i:2 * i + 2])
        else:
            grasp.pre_grasp_approach = approach_msg(msg.header, None)
        success = msg.physics_success[i]
        grasp.physics = physics_msg(None if success < 0 else {
            'success': success, **{k: getattr(msg, f'physics_{k}')[i] for k in _PHYSICS}})
        out.append(grasp)
    return out
