"""RViz markers of the best grasps: palm arrows, contacts, friction cones, hand shapes."""
from __future__ import annotations

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Pose, Vector3
from grasp_planner_interfaces.msg import Grasp
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from ...core.hand.model import HandModel
from ...core.pictures.scene import PlacedShape, cone_triangles, placed_shapes, shape_mesh
from .conversions import matrices_to_poses, pose_to_matrix


def _points(corners: np.ndarray) -> list[Point]:
    """Point messages of (K,3) corners (m): a TRIANGLE_LIST's, three per triangle."""
    return [Point(x=x, y=y, z=z) for x, y, z in np.asarray(corners, dtype=float).tolist()]


def _shape_marker(placed: PlacedShape, pose: Pose, header: Header, ns: str, marker_id: int,
                  colour: ColorRGBA) -> Marker:
    """Build the marker of one placed hand shape at ``pose`` (its placed pose's message).

    A primitive, or triangles for a mesh (placed, so the marker's own pose is identity).
    """
    shape = placed.shape
    marker = Marker(header=header, ns=ns, id=marker_id, action=Marker.ADD, color=colour)
    if shape.kind == 'mesh':
        marker.type = Marker.TRIANGLE_LIST
        marker.pose.orientation.w = 1.0
        marker.scale = Vector3(x=1.0, y=1.0, z=1.0)
        marker.points = _points(shape_mesh(shape, placed.pose).triangles.reshape(-1, 3))
        return marker
    marker.pose = pose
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
        if g.contacts:
            corners = cone_triangles(
                [[c.position.x, c.position.y, c.position.z] for c in g.contacts],
                [[c.normal.x, c.normal.y, c.normal.z] for c in g.contacts], friction)
            cones.points = _points(corners.reshape(-1, 3))
        out.markers += [arrow, dots, cones]
        if hand is not None:
            q = hand.configuration(list(g.joint_state.name), list(g.joint_state.position))
            palm = pose_to_matrix(g.palm_pose.pose, f'grasp {rank} palm_pose')
            colour = ColorRGBA(r=0.3, g=0.5, b=0.86, a=0.5 * fade)
            shapes = placed_shapes(hand, q, palm)
            poses = matrices_to_poses(np.array([s.pose for s in shapes]))
            out.markers += [_shape_marker(placed, pose, header, f'hand_{rank}', i, colour)
                            for i, (placed, pose) in enumerate(zip(shapes, poses))]
    return out
