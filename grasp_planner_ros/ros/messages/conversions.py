"""Grasp list (core format) <-> ROS messages.

Frames: every pose is stamped with the object's frame id (the object mesh frame after
scaling), metres, quaternions (x, y, z, w); a select answer's in its request frame. On
the latched topics, grasp i is pose i of the PoseArray and the i-th JointState (one per
grasp, every hand joint once), all with one stamp.

A list can also travel packed (packed.py); RViz markers are built in markers.py; the
postures, approach and physics fields in executable.py.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseArray, PoseStamped, Quaternion, Vector3
from grasp_planner_interfaces.msg import Contact, Grasp
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from shape_msgs.msg import SolidPrimitive
from std_msgs.msg import Header

from ...core.base.errors import PlannerInputError
from ...core.lists.grasp_list import Grasp as CoreGrasp
from ...core.lists.grasp_list import GraspList
from ...core.selection.environment import Obstacle, pose_matrix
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
        msg.contacts = [Contact(finger=c.finger, link=c.link,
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


def restamp(grasps: list[Grasp], stamp: Time) -> None:
    """Set ``stamp`` on every header of the grasp messages (their frames unchanged)."""
    for g in grasps:
        for header in (g.palm_pose.header, g.joint_state.header, g.pre_grasp_posture.header,
                       g.grasp_posture.header, g.pre_grasp_approach.direction.header):
            header.stamp = stamp


@dataclass(frozen=True)
class RequestLimits:
    """Bounds on a request's geometry: coordinates (m), obstacles, mesh size."""

    max_distance: float = 100.0
    max_obstacles: int = 256
    max_triangles: int = 100_000
    max_vertices: int = 100_000


def pose_to_matrix(pose: Pose, where: str, max_distance: float | None = None):
    """4x4 matrix of a geometry_msgs/Pose (PlannerInputError naming ``where`` if invalid).

    ``max_distance`` (m): refuse a position with a coordinate beyond it.
    """
    p, q = pose.position, pose.orientation
    m = pose_matrix([p.x, p.y, p.z], [q.x, q.y, q.z, q.w], where)
    if max_distance is not None and np.abs(m[:3, 3]).max() > max_distance:
        raise PlannerInputError(f'{where}.position', f'coordinates beyond the max_distance '
                                f'limit ({max_distance:g} m): {m[:3, 3].tolist()}')
    return m


def matrix_to_pose(m) -> Pose:
    """geometry_msgs/Pose of a 4x4 matrix (m)."""
    return matrices_to_poses(np.asarray(m, float)[None])[0]


def matrices_to_poses(ms: np.ndarray) -> list[Pose]:
    """geometry_msgs/Poses of (N,4,4) matrices (m): one scipy Rotation call for them all.

    A call costs about 0.3 ms whatever N, so a marker array's 90 shapes take one.
    """
    if not len(ms):
        return []
    quats = Rotation.from_matrix(ms[:, :3, :3]).as_quat().tolist()
    return [Pose(position=Point(x=x, y=y, z=z), orientation=Quaternion(x=a, y=b, z=c, w=d))
            for (x, y, z), (a, b, c, d) in zip(ms[:, :3, 3].tolist(), quats)]


def obstacles_from_request(request, limits: RequestLimits = RequestLimits()
                           ) -> list[Obstacle]:
    """Obstacles of a SelectGrasps request (shape_msgs, poses in the request frame).

    Raises PlannerInputError naming the bad field (non-unit quaternion, NaN, bad size,
    a value over one of ``limits``), before any geometry is built. Plain data (no
    collision objects), so a job process can take them.
    """
    bound = limits.max_distance
    count = len(request.primitives) + len(request.meshes)
    if count > limits.max_obstacles:
        raise PlannerInputError('primitives, meshes', f'{count} obstacles, over the '
                                f'max_obstacles limit ({limits.max_obstacles})')
    triangles = sum(len(m.triangles) for m in request.meshes)
    vertices = sum(len(m.vertices) for m in request.meshes)
    if triangles > limits.max_triangles:
        raise PlannerInputError('meshes', f'{triangles} triangles, over the '
                                f'max_request_triangles limit ({limits.max_triangles})')
    if vertices > limits.max_vertices:
        raise PlannerInputError('meshes', f'{vertices} vertices, over the '
                                f'max_request_vertices limit ({limits.max_vertices})')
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
        if len(dims) < n or not all(np.isfinite(dims[:n])) or min(dims[:n]) <= 0 or \
                max(dims[:n]) > 2 * bound:
            raise PlannerInputError(where, f'needs {n} positive dimensions up to twice the '
                                    f'max_distance limit ({bound:g} m), got {dims}')
        params = tuple(dims[:3]) if kind == 'box' else (
            (dims[0],) if kind == 'sphere' else (dims[1], dims[0]))  # cylinder: r, height
        obstacles.append(Obstacle(kind, params,
                                  pose_to_matrix(pose, f'primitive_poses[{i}]', bound)))
    for i, (mesh, pose) in enumerate(zip(request.meshes, request.mesh_poses)):
        vertices = np.array([[v.x, v.y, v.z] for v in mesh.vertices], dtype=float)
        faces = np.array([t.vertex_indices for t in mesh.triangles], dtype=np.int64)
        if len(faces) == 0 or not np.all(np.isfinite(vertices)) or \
                faces.max(initial=0) >= len(vertices):
            raise PlannerInputError(f'meshes[{i}]', 'needs triangles indexing finite vertices')
        if np.abs(vertices).max() > bound:
            raise PlannerInputError(f'meshes[{i}].vertices', f'coordinates beyond the '
                                    f'max_distance limit ({bound:g} m)')
        obstacles.append(Obstacle('mesh', (), pose_to_matrix(pose, f'mesh_poses[{i}]', bound),
                                  trimesh.Trimesh(vertices, faces, process=False)))
    if request.use_support_plane:
        a, b, c, d = (float(v) for v in request.support_plane.coef)
        norm = float(np.linalg.norm([a, b, c]))
        if not np.isfinite([a, b, c, d]).all() or norm == 0:
            raise PlannerInputError('support_plane', 'coefficients must be finite, normal '
                                    'not zero')
        if abs(d) / norm > bound:
            raise PlannerInputError('support_plane', f'the plane is beyond the max_distance '
                                    f'limit ({bound:g} m) from the origin')
        obstacles.append(Obstacle('plane', (a / norm, b / norm, c / norm, -d / norm)))
    return obstacles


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
        msg = grasp_msgs(GraspList({}, {}, 0.0, [s.world_grasp()]), object_id, frame_id,
                         stamp, key, 1)[0]
        msg.palm_pose = PoseStamped(header=header, pose=matrix_to_pose(s.palm_pose))
        out.append(msg)
    return out
