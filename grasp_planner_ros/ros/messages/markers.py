"""RViz markers of the best grasps: palm arrows, contacts, friction cones, hand shapes."""
from __future__ import annotations

import numpy as np
import trimesh
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, Vector3
from grasp_planner_interfaces.msg import Grasp
from std_msgs.msg import ColorRGBA, Header
from visualization_msgs.msg import Marker, MarkerArray

from ...core.hand.model import HandModel
from ...core.pictures.scene import PlacedShape, friction_cone, placed_shapes, shape_mesh
from .conversions import matrix_to_pose, pose_to_matrix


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
