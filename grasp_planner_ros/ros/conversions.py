"""Grasp list (core format) <-> ROS messages.

Frames: every pose is stamped with the object's frame id (the object mesh frame after
scaling), metres, quaternions (x, y, z, w). The joint states of all grasps travel in
one sensor_msgs/JointState: blocks of len(joint names) entries, one block per grasp,
in the order of the PoseArray (best first); the block size is the number of distinct
names, so a reader splits it unambiguously (``split_joint_states``).

A list can also travel packed (grasp_planner_interfaces/PackedGrasps: one flat array per
field), which Python clients read far faster than Grasp[]; ``pack_list`` builds the
arrays once per list, ``packed_msg`` slices them per request, ``unpack_grasps`` turns a
packed message back into Grasp messages.
"""
from __future__ import annotations

import array
from dataclasses import dataclass

import numpy as np
import trimesh
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, PoseArray, PoseStamped, Quaternion, Vector3
from grasp_planner_interfaces.msg import Contact, Grasp, PackedGrasps
from scipy.spatial.transform import Rotation
from sensor_msgs.msg import JointState
from shape_msgs.msg import SolidPrimitive
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from ..core.environment import Environment, Obstacle, pose_matrix
from ..core.errors import PlannerInputError
from ..core.grasp_list import Grasp as CoreGrasp
from ..core.grasp_list import GraspList
from ..core.hand import HandModel
from ..core.scene import PlacedShape, friction_cone, placed_shapes, shape_mesh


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
        out.append(msg)
    return out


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


def _triangle_points(mesh: trimesh.Trimesh) -> list[Point]:
    """Corners of every triangle of a mesh, three per triangle (a TRIANGLE_LIST's points)."""
    return [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in
            mesh.triangles.reshape(-1, 3)]


def _shape_marker(placed: PlacedShape, header: Header, ns: str, marker_id: int,
                  colour: ColorRGBA) -> Marker:
    """Build the marker of one placed hand shape (a primitive, or triangles for a mesh)."""
    shape = placed.shape
    marker = Marker(header=header, ns=ns, id=marker_id, action=Marker.ADD, color=colour)
    if shape.kind == 'mesh':
        marker.type = Marker.TRIANGLE_LIST
        marker.pose.orientation.w = 1.0
        marker.scale = Vector3(x=1.0, y=1.0, z=1.0)
        marker.points = _triangle_points(shape_mesh(shape, placed.pose))
        return marker
    marker.pose = matrix_to_pose(placed.pose)
    p = shape.params
    if shape.kind == 'box':
        marker.type, marker.scale = Marker.CUBE, Vector3(x=p[0], y=p[1], z=p[2])
    elif shape.kind == 'cylinder':
        marker.type = Marker.CYLINDER
        marker.scale = Vector3(x=2 * p[0], y=2 * p[0], z=p[1])
    else:
        marker.type = Marker.SPHERE
        marker.scale = Vector3(x=2 * p[0], y=2 * p[0], z=2 * p[0])
    return marker


def markers(grasps: list[Grasp], frame_id: str, stamp: Time, top: int = 5,
            hand: HandModel | None = None, friction: float = 0.5) -> MarkerArray:
    """Build RViz markers of the best grasps (in ``frame_id``).

    Per grasp: a palm arrow, contact spheres, friction cones (apex at the contact,
    half-angle atan(friction)) and, with ``hand``, every URDF collision shape of the
    hand at the grasp's palm pose and joint values (namespace ``hand_<rank>``).
    """
    out = MarkerArray()
    out.markers.append(Marker(header=Header(stamp=stamp, frame_id=frame_id),
                              action=Marker.DELETEALL))
    for g in grasps[:top]:
        header = Header(stamp=stamp, frame_id=frame_id)
        fade = 1.0 - 0.6 * g.rank / max(top, 1)
        rank = int(g.rank)
        arrow = Marker(header=header, ns='palm', id=rank, type=Marker.ARROW,
                       action=Marker.ADD, pose=g.palm_pose.pose,
                       scale=Vector3(x=0.05, y=0.005, z=0.005),
                       color=ColorRGBA(r=0.1, g=0.4, b=1.0, a=fade))
        dots = Marker(header=header, ns='contacts', id=rank, type=Marker.SPHERE_LIST,
                      action=Marker.ADD, scale=Vector3(x=0.008, y=0.008, z=0.008),
                      color=ColorRGBA(r=1.0, g=0.2, b=0.1, a=fade))
        dots.pose.orientation.w = 1.0
        dots.points = [c.position for c in g.contacts]
        cones = Marker(header=header, ns='friction_cones', id=rank,
                       type=Marker.TRIANGLE_LIST, action=Marker.ADD,
                       scale=Vector3(x=1.0, y=1.0, z=1.0),
                       color=ColorRGBA(r=1.0, g=0.6, b=0.05, a=0.6 * fade))
        cones.pose.orientation.w = 1.0
        for c in g.contacts:
            cone = friction_cone(np.array([c.position.x, c.position.y, c.position.z]),
                                 np.array([c.normal.x, c.normal.y, c.normal.z]), friction)
            cones.points += _triangle_points(cone)
        out.markers += [arrow, dots, cones]
        if hand is not None:
            q = hand.configuration(list(g.joint_state.name), list(g.joint_state.position))
            palm = pose_to_matrix(g.palm_pose.pose, f'grasp {rank} palm_pose')
            colour = ColorRGBA(r=0.3, g=0.5, b=0.86, a=0.5 * fade)
            out.markers += [_shape_marker(placed, header, f'hand_{rank}', i, colour)
                            for i, placed in enumerate(placed_shapes(hand, q, palm))]
    return out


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
    """Grasp messages of a selection: palm poses in the request frame (``frame_id``)."""
    header = Header(stamp=stamp, frame_id=frame_id)
    out = []
    for s in selection.grasps:
        msg = grasp_msgs(GraspList({}, {}, 0.0, [s.grasp]), object_id, frame_id, stamp,
                         key, 1)[0]
        msg.palm_pose = PoseStamped(header=header, pose=matrix_to_pose(s.palm_pose))
        out.append(msg)
    return out
