"""A grasp as geometry: the posed hand's shapes, contact dots and friction cones.

Everything is in the object frame (metres) of a grasp list: the hand's URDF collision
shapes placed at the grasp's palm pose and joint values, a small sphere at each contact
and each contact's friction cone (apex at the contact, axis along the outward normal,
half-angle atan(mu): the forces the fingertip can press with lie in the mirror of this
cone, inside the object). Used by the renderer, the glTF export and the RViz markers.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh

from ..hand.model import HandModel
from ..hand.urdf import CollisionShape, shape_mesh
from ..lists.grasp_list import Grasp, GraspList
from ..lists.poses import grasp_palm_pose

CONE_HEIGHT = 0.025    # m, drawn length of a friction cone
CONTACT_RADIUS = 0.004  # m, drawn radius of a contact dot


@dataclass(frozen=True)
class PlacedShape:
    """A URDF collision shape of ``link`` at ``pose`` (4x4, object frame)."""

    link: str
    shape: CollisionShape
    pose: np.ndarray


def placed_shapes(hand: HandModel, q: np.ndarray, palm_pose: np.ndarray) -> list[PlacedShape]:
    """Every collision shape of the hand at configuration ``q`` and palm pose (4x4)."""
    poses = hand.link_poses(q)
    return [PlacedShape(link, shape, palm_pose @ poses[link] @ shape.origin)
            for link in hand.urdf.links for shape in hand.urdf.shapes.get(link, [])]


def grasp_shapes(hand: HandModel, grasp: Grasp) -> list[PlacedShape]:
    """Place the hand's collision shapes at a grasp of a list (object frame)."""
    q = hand.configuration(grasp.joint_names, grasp.joint_positions)
    return placed_shapes(hand, q, grasp_palm_pose(grasp))


def cone_triangles(points: np.ndarray, normals: np.ndarray, friction: float,
                   height: float = CONE_HEIGHT, sections: int = 16) -> np.ndarray:
    """Triangles (C, sections, 3, 3) of open cones at C contacts, as friction_cone builds.

    ``points`` (C,3) the apexes, ``normals`` (C,3) their axes (normalised here): one
    numpy pass for all of them (the RViz markers draw every contact of five grasps).
    """
    p = np.asarray(points, dtype=float).reshape(-1, 3)
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    helper = np.where((np.abs(n[:, 0]) < 0.9)[:, None], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0])
    a = np.cross(n, helper)
    a /= np.linalg.norm(a, axis=1, keepdims=True)
    b = np.cross(n, a)
    angles = np.linspace(0.0, 2 * np.pi, sections, endpoint=False)
    r = height * friction
    rim = (p + height * n)[:, None] + r * (np.cos(angles)[None, :, None] * a[:, None]
                                           + np.sin(angles)[None, :, None] * b[:, None])
    apex = np.broadcast_to(p[:, None], rim.shape)
    return np.stack([apex, rim, np.roll(rim, -1, axis=1)], axis=2)


def friction_cone(point: np.ndarray, normal: np.ndarray, friction: float,
                  height: float = CONE_HEIGHT, sections: int = 16) -> trimesh.Trimesh:
    """Open cone mesh: apex at ``point``, axis along the unit ``normal``, half-angle atan(mu)."""
    rim = cone_triangles(point, normal, friction, height, sections)[0, :, 1]
    vertices = np.vstack([np.asarray(point, dtype=float).reshape(1, 3), rim])
    faces = [[0, 1 + i, 1 + (i + 1) % sections] for i in range(sections)]
    return trimesh.Trimesh(vertices, np.array(faces), process=False)


def contact_dot(point: np.ndarray, radius: float = CONTACT_RADIUS) -> trimesh.Trimesh:
    """Build a small sphere at a contact point."""
    dot = trimesh.creation.icosphere(subdivisions=1, radius=radius)
    dot.apply_translation(point)
    return dot


@dataclass
class GraspScene:
    """Meshes of one grasp: the object, each hand shape, contact dots and cones."""

    object_mesh: trimesh.Trimesh
    hand: list[tuple[str, trimesh.Trimesh]]
    contacts: list[trimesh.Trimesh]
    cones: list[trimesh.Trimesh]


def grasp_scene(hand: HandModel, grasps: GraspList, rank: int,
                object_mesh: trimesh.Trimesh) -> GraspScene:
    """Build the geometry of the grasp of rank ``rank`` (IndexError when there is none)."""
    by_rank = {g.rank: g for g in grasps.grasps}
    if rank not in by_rank:
        raise IndexError(f'no grasp of rank {rank} (the list has {len(grasps.grasps)})')
    g = by_rank[rank]
    hand_meshes = [(s.link, shape_mesh(s.shape, s.pose)) for s in grasp_shapes(hand, g)]
    mu = float(grasps.friction_coefficient)
    return GraspScene(object_mesh, hand_meshes,
                      [contact_dot(np.array(c.position)) for c in g.contacts],
                      [friction_cone(np.array(c.position), np.array(c.normal), mu)
                       for c in g.contacts])


def export_glb(scene: GraspScene) -> bytes:
    """Encode a grasp scene as glTF binary: one named, coloured mesh per part."""
    out = trimesh.Scene()
    parts = [('object', scene.object_mesh, (200, 200, 205, 255))]
    parts += [(f'hand_{link}_{i}', m, (80, 130, 220, 255))
              for i, (link, m) in enumerate(scene.hand)]
    parts += [(f'contact_{i}', m, (230, 50, 40, 255)) for i, m in enumerate(scene.contacts)]
    parts += [(f'cone_{i}', m, (250, 170, 30, 140)) for i, m in enumerate(scene.cones)]
    for name, mesh, colour in parts:
        mesh = mesh.copy()
        mesh.visual = trimesh.visual.ColorVisuals(mesh, face_colors=colour)
        out.add_geometry(mesh, node_name=name, geom_name=name)
    return out.export(file_type='glb')
