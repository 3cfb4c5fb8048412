"""The parts of a URDF the planner needs that pinocchio does not expose directly.

Pinocchio builds the kinematic model; this module reads, with the standard XML
parser, the joint limits and mimic couplings (to keep joint values consistent)
and the collision geometry of each link (for python-fcl).
"""
from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.spatial.transform import Rotation

from .errors import PlannerInputError


@dataclass(frozen=True)
class CollisionShape:
    """One collision element of a link.

    ``kind`` is 'box' (params: size x, y, z), 'cylinder' (radius, length along
    the local z axis), 'sphere' (radius) or 'mesh' (vertices, faces, in metres
    after the URDF scale). ``origin`` is the 4x4 pose of the shape in its link
    frame (metres).
    """

    kind: str
    params: tuple[float, ...]
    origin: np.ndarray
    vertices: np.ndarray | None = None
    faces: np.ndarray | None = None


@dataclass(frozen=True)
class Mimic:
    """A coupled joint: q = multiplier * q[joint] + offset (radians)."""

    joint: str
    multiplier: float
    offset: float


@dataclass
class UrdfInfo:
    """Joint types, limits (rad), mimic couplings, tree edges and link shapes."""

    name: str
    joint_type: dict[str, str] = field(default_factory=dict)
    limits: dict[str, tuple[float, float]] = field(default_factory=dict)
    mimic: dict[str, Mimic] = field(default_factory=dict)
    joint_parent: dict[str, str] = field(default_factory=dict)
    joint_child: dict[str, str] = field(default_factory=dict)
    links: list[str] = field(default_factory=list)
    shapes: dict[str, list[CollisionShape]] = field(default_factory=dict)

    def descendants(self, links: set[str]) -> set[str]:
        """Return the given links and every link below them in the tree."""
        out = set(links)
        grew = True
        while grew:
            grew = False
            for joint, child in self.joint_child.items():
                if self.joint_parent[joint] in out and child not in out:
                    out.add(child)
                    grew = True
        return out

    def parent_joint_of(self, link: str) -> str | None:
        """Name of the joint whose child is ``link`` (None for the root)."""
        for joint, child in self.joint_child.items():
            if child == link:
                return joint
        return None


def _origin(elem: ET.Element | None) -> np.ndarray:
    m = np.eye(4)
    if elem is None:
        return m
    xyz = [float(v) for v in elem.get('xyz', '0 0 0').split()]
    rpy = [float(v) for v in elem.get('rpy', '0 0 0').split()]
    m[:3, :3] = Rotation.from_euler('xyz', rpy).as_matrix()
    m[:3, 3] = xyz
    return m


def _shape(path: Path, link: str, geom: ET.Element, origin: np.ndarray) -> CollisionShape:
    child = next(iter(geom), None)
    if child is None:
        raise PlannerInputError(str(path), f'link {link!r} has an empty <geometry>')
    if child.tag == 'box':
        size = tuple(float(v) for v in child.get('size', '').split())
        return CollisionShape('box', size, origin)
    if child.tag == 'cylinder':
        return CollisionShape('cylinder', (float(child.get('radius')),
                                           float(child.get('length'))), origin)
    if child.tag == 'sphere':
        return CollisionShape('sphere', (float(child.get('radius')),), origin)
    if child.tag == 'mesh':
        import trimesh
        filename = child.get('filename', '')
        if filename.startswith('package://'):
            filename = filename.split('/', 3)[-1]
        if filename.startswith('file://'):
            filename = filename[len('file://'):]
        mesh_path = (path.parent / filename).resolve()
        scale = [float(v) for v in child.get('scale', '1 1 1').split()]
        try:
            mesh = trimesh.load(mesh_path, force='mesh')
        except (OSError, ValueError) as exc:
            raise PlannerInputError(str(mesh_path), f'cannot read collision mesh of link '
                                    f'{link!r}: {exc}') from None
        vertices = np.asarray(mesh.vertices, dtype=float) * np.asarray(scale)
        return CollisionShape('mesh', (), origin, vertices, np.asarray(mesh.faces))
    raise PlannerInputError(str(path), f'link {link!r} has unsupported geometry <{child.tag}>')


def read_urdf(path: Path) -> UrdfInfo:
    """Parse ``path``; raise PlannerInputError naming the file on any problem."""
    try:
        root = ET.parse(path).getroot()
    except OSError as exc:
        raise PlannerInputError(str(path), f'cannot read URDF: {exc.strerror}') from None
    except ET.ParseError as exc:
        raise PlannerInputError(str(path), f'malformed URDF XML: {exc}') from None
    if root.tag != 'robot':
        raise PlannerInputError(str(path), 'not a URDF: the root element is not <robot>')
    info = UrdfInfo(name=root.get('name', path.stem))
    try:
        for link in root.findall('link'):
            name = link.get('name')
            info.links.append(name)
            info.shapes[name] = [
                _shape(path, name, col.find('geometry'), _origin(col.find('origin')))
                for col in link.findall('collision')]
        for joint in root.findall('joint'):
            name = joint.get('name')
            info.joint_type[name] = joint.get('type')
            info.joint_parent[name] = joint.find('parent').get('link')
            info.joint_child[name] = joint.find('child').get('link')
            lim = joint.find('limit')
            if joint.get('type') in ('revolute', 'prismatic'):
                if lim is None:
                    raise PlannerInputError(str(path), f'joint {name!r} has no <limit>')
                info.limits[name] = (float(lim.get('lower', 0)), float(lim.get('upper', 0)))
            mim = joint.find('mimic')
            if mim is not None:
                info.mimic[name] = Mimic(mim.get('joint'), float(mim.get('multiplier', 1)),
                                         float(mim.get('offset', 0)))
    except (AttributeError, TypeError, ValueError) as exc:
        raise PlannerInputError(str(path), f'malformed URDF element: {exc}') from None
    return info
