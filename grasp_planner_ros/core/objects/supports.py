"""Resting poses of an object on a flat support: where a table cuts the grasps.

An object standing on a table leaves the hand only the half-space above the table's
plane. The planner (search/planner.py, ``PlannerParams.supports``) searches again,
with that plane as an obstacle, every frame whose grasp would cut it, so that a list
holds grasps for picks from a table as well as the paper's free-floating ones.

A Support is one resting pose, given by the plane it rests on in the object frame:
``up`` the unit normal pointing away from the table into the object, ``height`` (m)
the plane's offset along it (the object's lowest point along ``up``): the table is
the solid {x : x . up <= height}. The poses are trimesh's stable poses (the convex
hull's faces on which the centre of mass projects inside), with the probability of
coming to rest on each when dropped in a random orientation (quasi-static).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..base.errors import PlannerInputError
from ..base.lazy import lazy_module
from ..base.options import MAX_SUPPORTS

trimesh = lazy_module('trimesh')

# Hull faces whose normals are this close are one resting pose: a smooth mesh's rounded
# base is many small faces, trimesh gives a pose for each (a bar's three poses were eight).
SAME_PLANE_DEG = 5.0


@dataclass(frozen=True)
class Support:
    """A resting pose: its support plane and the probability of resting there.

    ``up``: the plane's unit normal (object frame), ``height``: its offset (m) along it.
    """

    up: np.ndarray
    height: float
    probability: float

    def heights(self, points: np.ndarray) -> np.ndarray:
        """Height (m) of each point (N,3; object frame) above the support plane."""
        return np.asarray(points) @ self.up - self.height

    def to_dict(self) -> dict:
        """JSON-ready fields (the list's stats)."""
        return {'up': [round(float(v), 6) for v in self.up], 'height': round(self.height, 6),
                'probability': round(self.probability, 4)}


def centre_of_mass(mesh: trimesh.Trimesh) -> np.ndarray:
    """Return the centre of mass (m, object frame) at uniform density.

    A mesh that is not watertight has no volume of its own: its convex hull's centre
    (an open bottle, a teapot whose lid is a separate shell).
    """
    return np.asarray(mesh.center_mass if mesh.is_watertight else mesh.convex_hull.center_mass)


def check_count(count: object) -> None:
    """Raise PlannerInputError ('supports') unless ``count`` is an integer in 0..MAX_SUPPORTS."""
    if not isinstance(count, int) or isinstance(count, bool) or not 0 <= count <= MAX_SUPPORTS:
        raise PlannerInputError('supports', f'must be an integer in 0..{MAX_SUPPORTS}, '
                                f'got {count!r}')


def plane_support(plane: tuple[float, float, float, float]) -> Support:
    """Return the one support of an object known to stand on ``plane`` (a, b, c, d).

    a x + b y + c z + d = 0 in the object frame (m), normal up: a cloud's table, where
    the object was seen. Probability 1.
    """
    normal = np.asarray(plane[:3], float)
    length = float(np.linalg.norm(normal))
    return Support(normal / length, -float(plane[3]) / length, 1.0)


def stable_supports(mesh: trimesh.Trimesh, count: int) -> list[Support]:
    """Return the ``count`` most probable resting poses of ``mesh`` (m), most probable first.

    Fewer when the object has fewer; poses within SAME_PLANE_DEG are one (the first's
    plane, their probabilities summed); deterministic (no sampling noise).
    """
    check_count(count)
    if count == 0:
        return []
    transforms, probabilities = trimesh.poses.compute_stable_poses(
        mesh, center_mass=centre_of_mass(mesh), sigma=0.0, n_samples=1, threshold=0.0)
    ups: list[np.ndarray] = []
    shares: list[float] = []
    near = math.cos(math.radians(SAME_PLANE_DEG))
    for transform, probability in zip(transforms, probabilities):
        up = np.asarray(transform)[2, :3]  # world z in the object frame
        up = up / np.linalg.norm(up)
        same = next((k for k, u in enumerate(ups) if u @ up >= near), None)
        if same is not None:
            shares[same] += float(probability)
        else:
            ups.append(up)
            shares.append(float(probability))
    order = sorted(range(len(ups)), key=lambda k: -shares[k])[:count]
    return [Support(ups[k], float(np.min(mesh.vertices @ ups[k])), shares[k]) for k in order]
