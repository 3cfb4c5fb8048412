"""Grasp list (core format) <-> ROS messages.

Frames: every pose is stamped with the object's frame id (the object mesh frame after
scaling), metres, quaternions (x, y, z, w). The joint states of all grasps travel in
one sensor_msgs/JointState: blocks of len(joint names) entries, one block per grasp,
in the order of the PoseArray (best first); the block size is the number of distinct
names, so a reader splits it unambiguously (``split_joint_states``).

A list can also travel packed (packed.py); RViz markers are built in markers.py; the
postures, approach and physics fields in executable.py.
"""
from __future__ import annotations

import dataclasses

import numpy as np
import trimesh
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseArray, PoseStamped, Quaternion, Vector3
from grasp_planner_interfaces.msg import Contact, Grasp
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from shape_msgs.msg import SolidPrimitive
from std_msgs.msg import Header

from ..core.environment import Environment, Obstacle, pose_matrix
from ..core.errors import PlannerInputError
from ..core.grasp_list import Grasp as CoreGrasp
from ..core.grasp_list import GraspList
from ..core.scene import grasp_palm_pose
from .executable import approach_msg, physics_msg, set_postures


def _pose(g: CoreGrasp) -> Pose:
    p, q = g.palm_pose['position'], g.palm_pose['orientation']
    return Pose(position=Point(x=p[0], y=p[1], z=p[2]),
                orientation=Quaternion(x=q[0], y=q[1], z=q[2], w=q[3]))


def grasp_msgs(grasps: GraspList, object_id: str, frame_id: str, stamp: Time,
               key: str, count: int) -> list[Grasp]:
    """Convert the first ``count`` grasps of a list to grasp_planner_interfaces/Grasp."""
    header = Header(stamp=stamp, frame_id=frame_id)
    out = []
    for g in grasps.grasps[:count]:
        msg = Grasp()
        msg.id = f'{grasp_id_prefix(object_id, key)}{g.rank}'
        msg.rank = g.rank
        msg.palm_pose = PoseStamped(header=header, pose=_pose(g))
        msg.joint_state = JointState(header=header, name=list(g.joint_names),
                                     position=list(g.joint_positions))
        msg.contacts = [Contact(finger=c.finger,
                                position=Point(x=c.position[0], y=c.position[1],
                                               z=c.position[2]),
                                normal=Vector3(x=c.normal[0], y=c.normal[1], z=c.normal[2]),
                                curvature_score=c.curvature_score) for c in g.contacts]
        msg.quality = g.quality
        msg.peak_force = g.peak_force or 0.0
        set_postures(msg, header, g.joint_names, g.joint_positions, g.pre_grasp_positions,
                     g.squeeze_positions)
        a = g.approach or {}
        msg.pre_grasp_approach = approach_msg(header, a.get('direction'), a.get('distance', 0.0),
                                              a.get('min_distance', 0.0))
        msg.physics = physics_msg(g.physics)
        out.append(msg)
    return out


def grasp_id_prefix(object_id: str, key: str) -> str:
    """Prefix of the ids of a list's grasps: ``<object_id>/<cache key prefix>/``."""
    return f'{object_id}/{key[:12]}/'


def pose_array(grasps: list[Grasp], frame_id: str, stamp: Time) -> PoseArray:
    """Palm poses of the grasps, best first."""
    return PoseArray(header=Header(stamp=stamp, frame_id=frame_id),
                     poses=[g.palm_pose.pose for g in grasps])


def joint_states(grasps: list[Grasp], frame_id: str, stamp: Time) -> JointState:
    """All grasps' joint states in one message, one block per grasp (module doc)."""
    msg = JointState(header=Header(stamp=stamp, frame_id=frame_id))
    for g in grasps:
        msg.name.extend(g.joint_state.name)
        msg.position.extend(g.joint_state.position)
    return msg


def split_joint_states(msg: JointState) -> list[dict[str, float]]:
    """Inverse of ``joint_states``: one {joint: value} per grasp, in order."""
    size = len(set(msg.name))
    if size == 0:
        return []
    return [dict(zip(msg.name[i:i + size], msg.position[i:i + size]))
            for i in range(0, len(msg.name), size)]


def pose_to_matrix(pose: Pose, where: str):
    """4x4 matrix of a geometry_msgs/Pose (PlannerInputError naming ``where`` if invalid)."""
    p, q = pose.position, pose.orientation
    return pose_matrix([p.x, p.y, p.z], [q.x, q.y, q.z, q.w], where)


def matrix_to_pose(m) -> Pose:
    """geometry_msgs/Pose of a 4x4 matrix (m)."""
    q = Rotation.from_matrix(m[:3, :3]).as_quat()
    return Pose(position=Point(x=float(m[0, 3]), y=float(m[1, 3]), z=float(m[2, 3])),
                orientation=Quaternion(x=float(q[0]), y=float(q[1]), z=float(q[2]),
                                       w=float(q[3])))


def environment_from_request(request):
    """Environment of a SelectGrasps request (shape_msgs, poses in the request frame).

    Raises PlannerInputError naming the bad field (non-unit quaternion, NaN, bad size).
    """
    if len(request.primitives) != len(request.primitive_poses):
        raise PlannerInputError('primitive_poses', 'needs one pose per primitive')
    if len(request.meshes) != len(request.mesh_poses):
        raise PlannerInputError('mesh_poses', 'needs one pose per mesh')
    obstacles = []
    kinds = {SolidPrimitive.BOX: ('box', 3), SolidPrimitive.SPHERE: ('sphere', 1),
             SolidPrimitive.CYLINDER: ('cylinder', 2)}
    for i, (prim, pose) in enumerate(zip(request.primitives, request.primitive_poses)):
        where = f'primitives[{i}]'
        if prim.type not in kinds:
            raise PlannerInputError(where, f'unsupported type {prim.type} (BOX, SPHERE, '
                                    'CYLINDER)')
        kind, n = kinds[prim.type]
        dims = [float(v) for v in prim.dimensions]
        if len(dims) < n or not all(np.isfinite(dims[:n])) or min(dims[:n]) <= 0:
            raise PlannerInputError(where, f'needs {n} positive dimensions, got {dims}')
        params = tuple(dims[:3]) if kind == 'box' else (
            (dims[0],) if kind == 'sphere' else (dims[1], dims[0]))  # cylinder: r, height
        obstacles.append(Obstacle(kind, params, pose_to_matrix(pose, f'primitive_poses[{i}]')))
    for i, (mesh, pose) in enumerate(zip(request.meshes, request.mesh_poses)):
        vertices = np.array([[v.x, v.y, v.z] for v in mesh.vertices], dtype=float)
        faces = np.array([t.vertex_indices for t in mesh.triangles], dtype=np.int64)
        if len(faces) == 0 or not np.all(np.isfinite(vertices)) or \
                faces.max(initial=0) >= len(vertices):
            raise PlannerInputError(f'meshes[{i}]', 'needs triangles indexing finite vertices')
        obstacles.append(Obstacle('mesh', (), pose_to_matrix(pose, f'mesh_poses[{i}]'),
                                  trimesh.Trimesh(vertices, faces, process=False)))
    if request.use_support_plane:
        a, b, c, d = (float(v) for v in request.support_plane.coef)
        norm = float(np.linalg.norm([a, b, c]))
        if not np.isfinite([a, b, c, d]).all() or norm == 0:
            raise PlannerInputError('support_plane', 'coefficients must be finite, normal '
                                    'not zero')
        obstacles.append(Obstacle('plane', (a / norm, b / norm, c / norm, -d / norm)))
    return Environment(obstacles)


def selected_msgs(selection, object_id: str, frame_id: str, stamp: Time, key: str
                  ) -> list[Grasp]:
    """Grasp messages of a selection, every position and vector in the request frame.

    The palm pose, the contacts (points and normals) and the approach direction are
    turned from the object frame into ``frame_id`` by the object's pose there (the
    selected palm pose times the inverse of the listed one).
    """
    header = Header(stamp=stamp, frame_id=frame_id)
    out = []
    for s in selection.grasps:
        g = s.grasp
        obj = s.palm_pose @ np.linalg.inv(grasp_palm_pose(g))
        rot, shift = obj[:3, :3], obj[:3, 3]
        moved = dataclasses.replace(
            g, contacts=[dataclasses.replace(c, position=(rot @ c.position + shift).tolist(),
                                             normal=(rot @ c.normal).tolist())
                         for c in g.contacts],
            approach=None if g.approach is None else {
                **g.approach, 'direction': (rot @ g.approach['direction']).tolist()})
        msg = grasp_msgs(GraspList({}, {}, 0.0, [moved]), object_id, frame_id, stamp,
                         key, 1)[0]
        msg.palm_pose = PoseStamped(header=header, pose=matrix_to_pose(s.palm_pose))
        out.append(msg)
    return out
