"""The scene around the object for online selection (paper 3.7): obstacles with poses.

Obstacles: a support plane (the solid half-space below it), boxes, cylinders, spheres
and meshes, each with a pose in the world frame (metres, quaternions x, y, z, w).
Read from YAML (``obstacles: [{type: box, size: [x, y, z], position: [...],
orientation: [...]}, ...]``) or built in code; python-fcl objects are made once. A depth
camera's points come beside them as a SceneCloud (scene_cloud.py).
"""
from __future__ import annotations

import copy
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import fcl
import numpy as np
import yaml
from scipy.spatial.transform import Rotation

from ..base.errors import PlannerInputError
from ..objects.model import load_mesh
from ..search.models.collision import bounding_radius, fcl_mesh
from .scene_cloud import SceneCloud


def pose_matrix(position: Any, orientation: Any, where: str) -> np.ndarray:
    """4x4 pose from a position (m) and an (x, y, z, w) quaternion; validated."""
    p = np.asarray(position, dtype=float)
    q = np.asarray(orientation, dtype=float)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        raise PlannerInputError(where, f'position must be 3 finite numbers, got {position!r}')
    if q.shape != (4,) or not np.all(np.isfinite(q)) or abs(np.linalg.norm(q) - 1) > 1e-3:
        raise PlannerInputError(where, f'orientation must be a unit quaternion (x, y, z, w), '
                                f'got {orientation!r}')
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat(q).as_matrix()
    m[:3, 3] = p
    return m


@dataclass
class Obstacle:
    """One obstacle: ``kind`` in box/cylinder/sphere/mesh/plane, its shape and world pose.

    box: size (x, y, z); cylinder: radius, length (along local z); sphere: radius;
    mesh: a trimesh mesh; plane: unit normal n and offset d, the solid being n.x <= d.
    """

    kind: str
    params: tuple = ()
    pose: np.ndarray = field(default_factory=lambda: np.eye(4))
    mesh: Any = None

    def bounding_radius(self) -> float:
        """Radius (m) of a sphere about the pose origin holding the obstacle (not planes)."""
        return bounding_radius(self.kind, self.params,
                               self.mesh.vertices if self.mesh is not None else None)

    def collision_object(self) -> fcl.CollisionObject:
        """Build the python-fcl object of this obstacle, placed at its pose."""
        if self.kind == 'plane':
            n, d = np.asarray(self.params[:3], float), float(self.params[3])
            return fcl.CollisionObject(fcl.Halfspace(n / np.linalg.norm(n), d), fcl.Transform())
        if self.kind == 'box':
            geom = fcl.Box(*self.params)
        elif self.kind == 'cylinder':
            geom = fcl.Cylinder(*self.params)
        elif self.kind == 'sphere':
            geom = fcl.Sphere(*self.params)
        else:
            geom = fcl_mesh(self.mesh.vertices, self.mesh.faces)
        return fcl.CollisionObject(geom, fcl.Transform(self.pose[:3, :3], self.pose[:3, 3]))


class Environment:
    """A list of obstacles with their fcl objects, and the obstacle points of a cloud."""

    def __init__(self, obstacles: list[Obstacle], cloud: SceneCloud | None = None) -> None:
        self.obstacles = list(obstacles)
        self.objects = [o.collision_object() for o in self.obstacles]
        self.cloud = cloud

    def with_cloud(self, cloud: SceneCloud | None) -> 'Environment':
        """Return this environment with ``cloud`` for its obstacle points (fcl objects shared)."""
        other = copy.copy(self)
        other.cloud = cloud
        return other

    @property
    def empty(self) -> bool:
        """Whether nothing can collide with the hand here (no obstacle, no cloud point)."""
        return not self.obstacles and (self.cloud is None or self.cloud.grid is None)

    def plane(self) -> tuple | None:
        """Return the first support plane's (nx, ny, nz, d), or None."""
        return next((o.params for o in self.obstacles if o.kind == 'plane'), None)

    @classmethod
    def from_dict(cls, doc: Any, where: str = 'obstacles') -> 'Environment':
        """Build from ``{obstacles: [...]}`` (see module doc); PlannerInputError if bad."""
        items = doc.get('obstacles', []) if isinstance(doc, dict) else None
        if not isinstance(items, list):
            raise PlannerInputError(where, "expected a mapping with a list 'obstacles'")
        out = []
        for i, item in enumerate(items):
            w = f'{where}: obstacles[{i}]'
            if not isinstance(item, dict):
                raise PlannerInputError(w, 'each obstacle must be a mapping')
            kind = item.get('type')
            pose = pose_matrix(item.get('position', [0, 0, 0]),
                               item.get('orientation', [0, 0, 0, 1]), w)
            try:
                if kind == 'box':
                    size = tuple(float(v) for v in item['size'])
                    if len(size) != 3 or min(size) <= 0:
                        raise ValueError('size must be 3 positive numbers')
                    out.append(Obstacle('box', size, pose))
                elif kind == 'cylinder':
                    out.append(Obstacle('cylinder', (_positive(item['radius']),
                                                     _positive(item['length'])), pose))
                elif kind == 'sphere':
                    out.append(Obstacle('sphere', (_positive(item['radius']),), pose))
                elif kind == 'mesh':
                    mesh = load_mesh(Path(item['file']), float(item.get('scale', 1.0)))
                    out.append(Obstacle('mesh', (), pose, mesh))
                elif kind == 'plane':
                    n = [float(v) for v in item['normal']]
                    if len(n) != 3 or not math.isfinite(sum(n)) or np.linalg.norm(n) == 0:
                        raise ValueError('normal must be 3 numbers, not all zero')
                    out.append(Obstacle('plane', (*n, float(item.get('offset', 0.0)))))
                else:
                    raise ValueError(f'unknown obstacle type {kind!r} (box, cylinder, sphere, '
                                     'mesh, plane)')
            except (KeyError, TypeError, ValueError) as exc:
                raise PlannerInputError(w, str(exc).strip("'")) from None
        return cls(out)

    @classmethod
    def from_yaml(cls, path: str | Path) -> 'Environment':
        """Read an obstacle file (PlannerInputError naming the file if bad)."""
        try:
            doc = yaml.safe_load(Path(path).read_text())
        except OSError as exc:
            raise PlannerInputError(str(path), f'cannot read obstacles: {exc.strerror}') from None
        except yaml.YAMLError as exc:
            raise PlannerInputError(str(path), f'malformed YAML: {exc}'.replace('\n', ' '))
        return cls.from_dict(doc or {}, str(path))


def _positive(value: Any) -> float:
    v = float(value)
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f'must be positive, got {value!r}')
    return v
