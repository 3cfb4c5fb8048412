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
import pinocchio as pin

from ..base.errors import PlannerInputError
from ..base.lazy import lazy_module
from .urdf_source import load_urdf_text, normalised_urdf, resolve_uri

trimesh = lazy_module('trimesh')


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
    source: Path | None = None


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
    text: str = ''

    def mesh_files(self) -> list[Path]:
        """Every mesh file the collision geometry was read from, sorted."""
        return sorted({s.source for shapes in self.shapes.values() for s in shapes
                       if s.source is not None})

    def resolved_mimic(self, where: str) -> dict[str, Mimic]:
        """Each mimic joint as a function of the first joint of its chain that is no mimic.

        Chains (a mimic of a mimic) are composed, in any file order; a cycle or a mimic of
        an unknown joint is a PlannerInputError naming the joint.
        """
        out = {}
        for name in self.mimic:
            mult, off, seen, lead = 1.0, 0.0, [name], name
            while lead in self.mimic:
                m = self.mimic[lead]
                mult, off = mult * m.multiplier, off + mult * m.offset
                lead = m.joint
                if lead in seen:
                    raise PlannerInputError(where, f'mimic joints form a cycle: {seen}')
                seen.append(lead)
            if lead not in self.joint_type:
                raise PlannerInputError(where, f'mimic joint {name!r} follows {lead!r}, which '
                                        'is not a joint of the URDF')
            out[name] = Mimic(lead, mult, off)
        return out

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


def shape_mesh(shape: CollisionShape, pose: np.ndarray, sections: int = 16,
               subdivisions: int = 2) -> trimesh.Trimesh:
    """Triangle mesh of a collision shape placed at ``pose`` (4x4, m).

    Cylinders get ``sections`` sides, spheres ``subdivisions`` icosphere levels.
    """
    if shape.kind == 'box':
        mesh = trimesh.creation.box(extents=shape.params)
    elif shape.kind == 'cylinder':
        mesh = trimesh.creation.cylinder(radius=shape.params[0], height=shape.params[1],
                                         sections=sections)
    elif shape.kind == 'sphere':
        mesh = trimesh.creation.icosphere(subdivisions=subdivisions, radius=shape.params[0])
    else:
        mesh = trimesh.Trimesh(shape.vertices, shape.faces, process=False)
    mesh.apply_transform(pose)
    return mesh


def _origin(elem: ET.Element | None) -> np.ndarray:
    m = np.eye(4)
    if elem is None:
        return m
    xyz = [float(v) for v in elem.get('xyz', '0 0 0').split()]
    rpy = [float(v) for v in elem.get('rpy', '0 0 0').split()]
    m[:3, :3] = pin.rpy.rpyToMatrix(*rpy)  # URDF: Rz(yaw) Ry(pitch) Rx(roll)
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
        mesh_path = resolve_uri(child.get('filename', ''), path, f'mesh of link {link!r}')
        scale = [float(v) for v in child.get('scale', '1 1 1').split()]
        try:
            mesh = trimesh.load(mesh_path, force='mesh')
        except (OSError, ValueError) as exc:
            raise PlannerInputError(str(mesh_path), f'cannot read collision mesh of link '
                                    f'{link!r}: {exc}') from None
        vertices = np.asarray(mesh.vertices, dtype=float) * np.asarray(scale)
        return CollisionShape('mesh', (), origin, vertices, np.asarray(mesh.faces), mesh_path)
    raise PlannerInputError(str(path), f'link {link!r} has unsupported geometry <{child.tag}>')


def read_urdf(path: Path, args: dict[str, str] | None = None,
              root_link: str | None = None, root_where: str | None = None,
              mimic: dict[str, tuple[str, float, float]] | None = None) -> UrdfInfo:
    """Load ``path`` (URDF or xacro with ``args``) and parse it (see parse_urdf).

    With ``root_link``, the tree is cut there; ``mimic`` overrides couplings
    (urdf_source.normalised_urdf; errors about them name ``root_where``).
    """
    return parse_urdf(normalised_urdf(load_urdf_text(path, args), str(path), root_link,
                                      root_where, mimic), path)


def parse_urdf(text: str, path: Path) -> UrdfInfo:
    """Parse normalised URDF ``text`` (urdf_source); ``path``: its file, for mesh names.

    Raises PlannerInputError naming the file on any problem.
    """
    root = ET.fromstring(text)
    info = UrdfInfo(name=root.get('name', path.stem), text=text)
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
