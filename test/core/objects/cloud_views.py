"""One depth view of a mesh, ray cast with trimesh: the clouds the cloud tests plan from.

Independent of the planner and of the MuJoCo camera (core/picking/camera.py): rays from
the viewpoint through a square grid that covers the mesh's bounding sphere, the first
hit of each (trimesh's ray-triangle intersector), grazing hits beyond 80 degrees
dropped, and seeded Gaussian noise along the ray. Units: metres.
"""
from __future__ import annotations

import numpy as np
import trimesh


def view_cloud(mesh: trimesh.Trimesh, eye: np.ndarray, rays: int = 110,
               noise: float = 0.0005, seed: int = 0) -> np.ndarray:
    """Return the points (N,3) of ``mesh`` seen from ``eye`` (module doc)."""
    eye = np.asarray(eye, float)
    centre = mesh.bounding_sphere.primitive.center
    radius = mesh.bounding_sphere.primitive.radius
    z = centre - eye
    dist = float(np.linalg.norm(z))
    z /= dist
    x = np.cross([0.0, 0.0, 1.0], z)
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    half = np.arctan(radius / dist)
    t = np.tan(np.linspace(-half, half, rays))
    u, v = np.meshgrid(t, t)
    directions = z + u.reshape(-1, 1) * x + v.reshape(-1, 1) * y
    directions /= np.linalg.norm(directions, axis=1, keepdims=True)
    hits, ray_index, faces = mesh.ray.intersects_location(
        np.tile(eye, (len(directions), 1)), directions, multiple_hits=False)
    cos = np.abs(np.einsum('ij,ij->i', mesh.face_normals[faces], directions[ray_index]))
    keep = cos > np.cos(np.radians(80.0))
    rng = np.random.default_rng(seed)
    return hits[keep] + directions[ray_index[keep]] * rng.normal(0.0, noise, (keep.sum(), 1))


def standing_cylinder(radius: float = 0.033, height: float = 0.12) -> trimesh.Trimesh:
    """A can standing on the table z = 0 (m)."""
    can = trimesh.creation.cylinder(radius=radius, height=height, sections=64)
    can.apply_translation([0.0, 0.0, height / 2])
    return can


def view_from(elevation_deg: float, bearing_deg: float, distance: float,
              target: np.ndarray) -> np.ndarray:
    """The viewpoint (m) ``distance`` from ``target``, up ``elevation_deg`` at a bearing."""
    e, b = np.radians(elevation_deg), np.radians(bearing_deg)
    return np.asarray(target, float) + distance * np.array(
        [np.cos(e) * np.cos(b), np.cos(e) * np.sin(b), np.sin(e)])
