"""A depth camera's view of the scene as obstacles: points in a KD-tree, hand shapes against it.

What a point means (world frame, m): a point within ``object_margin`` of the target's
mesh at its pose is the object itself and dropped; with a support plane, a point on it
or below it (less than the clearance above ``n.x = d``) is the table, which the plane
already models, and dropped; so is a point with (almost) no other within a few
millimetres, which a seen surface never leaves (sensor noise: grazing returns, flying
pixels); every other point is an obstacle. Space the camera did not
see (behind the obstacles' visible faces) is taken as free: only observed surface is an
obstacle, so a neighbour's hidden back side is not avoided beyond the clearance.

A hand (or arm) collision shape collides with the cloud when an obstacle point lies
within ``clearance`` of it. Per request the points are cropped to the region the hand
can reach, thinned to one point per voxel of ``clearance`` (so that no gap between
neighbouring points of one surface is wider than the clearance allows a shape to pass
through) and put in one scipy cKDTree; a shape's test is one ball query around its
bounding sphere and, for the points found, an exact distance in the shape's frame:
spheres, boxes and cylinders exactly, meshes by their convex hull's face planes (a bound
from below outside, so the test errs towards a collision).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import trimesh
from scipy.spatial import cKDTree

from ..base.errors import PlannerInputError
from ..hand.urdf import CollisionShape

MIN_VOXEL = 0.002  # m: the thinning never keeps more than one point per 2 mm cube
SURFACE_SPACING = 0.003  # m: samples of the target's surface for the object margin
OUTLIER_NEIGHBOURS = 2  # a kept point has at least this many others within 2.5 voxels


def surface_samples(mesh: trimesh.Trimesh, spacing: float = SURFACE_SPACING,
                    limit: int = 60000) -> np.ndarray:
    """Points (M,3; mesh frame, m) on the mesh's surface about ``spacing`` apart; seeded."""
    count = int(min(max(mesh.area / spacing ** 2, 200), limit))
    points, _ = trimesh.sample.sample_surface(mesh, count, seed=0)
    return np.vstack([np.asarray(points, float), np.asarray(mesh.vertices, float)])


def thin(points: np.ndarray, voxel: float) -> np.ndarray:
    """One point per occupied voxel of size ``voxel`` (m): the first of each, in order."""
    if len(points) == 0:
        return points
    keys = np.floor(points / voxel).astype(np.int64)
    keys -= keys.min(axis=0)
    span = keys.max(axis=0) + 1
    flat = (keys[:, 0] * span[1] + keys[:, 1]) * span[2] + keys[:, 2]
    _, first = np.unique(flat, return_index=True)
    return points[np.sort(first)]


def isolated_dropped(points: np.ndarray, voxel: float) -> np.ndarray:
    """Keep the thinned points that have OUTLIER_NEIGHBOURS others within 2.5 voxels.

    A surface seen by the camera leaves a point in every voxel it crosses, so a point
    with (almost) no neighbour is noise: a return at a grazing angle, a flying pixel.
    PCL's RadiusOutlierRemoval does the same.
    """
    if len(points) <= OUTLIER_NEIGHBOURS:
        return points[:0]
    # the k nearest include the point itself; a k-NN query is 3 x cheaper than a count
    gaps, _ = cKDTree(points).query(points, k=OUTLIER_NEIGHBOURS + 1,
                                    distance_upper_bound=2.5 * voxel)
    return points[np.isfinite(gaps[:, -1])]


@dataclass
class PointShape:
    """One collision shape as a distance to points in its own frame (m)."""

    kind: str
    params: tuple
    planes: np.ndarray | None = None  # mesh: (F,4) unit normals and offsets of its hull

    @classmethod
    def of(cls, shape: CollisionShape) -> 'PointShape':
        """Return the point test of a URDF collision shape (its geometry, not its origin)."""
        if shape.kind != 'mesh':
            return cls(shape.kind, tuple(float(v) for v in shape.params))
        hull = trimesh.Trimesh(shape.vertices, shape.faces, process=False).convex_hull
        normals = np.asarray(hull.face_normals, float)
        offsets = np.einsum('ij,ij->i', normals, hull.vertices[hull.faces[:, 0]])
        return cls('mesh', (), np.column_stack([normals, offsets]))

    def inner_radius(self) -> float:
        """Radius (m) of a ball about the shape's origin inside it (0 for a mesh)."""
        if self.kind == 'sphere':
            return self.params[0]
        if self.kind == 'box':
            return min(self.params) / 2
        if self.kind == 'cylinder':
            return min(self.params[0], self.params[1] / 2)
        return 0.0

    def distance(self, local: np.ndarray) -> np.ndarray:
        """Return how far (m) points in the shape's frame are from it: negative inside."""
        if self.kind == 'sphere':
            return np.linalg.norm(local, axis=1) - self.params[0]
        if self.kind == 'box':
            q = np.abs(local) - np.asarray(self.params) / 2
            outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
            return outside + np.minimum(np.max(q, axis=1), 0.0)
        if self.kind == 'cylinder':
            radius, length = self.params
            q = np.column_stack([np.hypot(local[:, 0], local[:, 1]) - radius,
                                 np.abs(local[:, 2]) - length / 2])
            outside = np.linalg.norm(np.maximum(q, 0.0), axis=1)
            return outside + np.minimum(np.max(q, axis=1), 0.0)
        return np.max(local @ self.planes[:, :3].T - self.planes[:, 3], axis=1)


class SceneCloud:
    """Obstacle points of a scene (world frame, m) in a KD-tree, tested against shapes."""

    def __init__(self, points: np.ndarray, clearance: float) -> None:
        if not (np.isfinite(clearance) and clearance > 0):
            raise PlannerInputError('cloud_clearance', f'must be positive, got {clearance}')
        self.clearance = float(clearance)
        self.points = np.asarray(points, dtype=float).reshape(-1, 3)
        self.tree = cKDTree(self.points) if len(self.points) else None

    @classmethod
    def from_scene(cls, points: np.ndarray, clearance: float, object_pose: np.ndarray,
                   object_surface: cKDTree | None, object_margin: float,
                   plane: tuple | None = None, region: tuple[np.ndarray, float] | None = None
                   ) -> 'SceneCloud':
        """Make the obstacle points of a raw cloud (module doc: object and table dropped).

        ``points``: (N,3) float32 or float64, world; rows with a NaN or infinite coordinate
        never pass. ``object_surface``: a KD-tree of the target's surface samples in its
        frame (surface_samples); ``plane``: (nx, ny, nz, d), the solid below n.x = d;
        ``region``: (centre, radius) beyond which no tested shape can reach. The masks run
        on the raw array's own precision; only the points they keep are copied.
        """
        p = np.asarray(points)
        if p.dtype not in (np.float32, np.float64):
            p = p.astype(float)
        if p.ndim != 2 or p.shape[1] != 3:
            raise PlannerInputError('scene_cloud', f'points must be an N x 3 array, got shape '
                                    f'{p.shape}')
        # The table first (most of a table-top view), then the region; NaN compares false,
        # so missing points drop out of either test.
        if plane is not None:
            n = np.asarray(plane[:3], float)
            n /= np.linalg.norm(n)
            p = p[p @ n.astype(p.dtype) > plane[3] + clearance]
        if region is not None:
            centre, radius = region
            d = p - np.asarray(centre, p.dtype)
            p = p[np.einsum('ij,ij->i', d, d) <= radius ** 2]
        elif plane is None:
            p = p[np.isfinite(p).all(axis=1)]
        p = thin(p.astype(float), max(clearance, MIN_VOXEL))
        if object_surface is not None and len(p):
            local = (p - object_pose[:3, 3]) @ object_pose[:3, :3]
            near, _ = object_surface.query(local, distance_upper_bound=object_margin)
            p = p[~np.isfinite(near)]
        return cls(isolated_dropped(p, max(clearance, MIN_VOXEL)), clearance)

    def nearest(self, centres: np.ndarray, reach: np.ndarray) -> np.ndarray:
        """Distance (m) from each centre (M,3; world) to its nearest point; inf beyond ``reach``.

        ``reach`` (M,): how far each centre's search goes. One KD-tree query per band of
        reaches within a factor of two: a search bounded by the palm's reach (9 cm) for a
        fingertip's (2 cm) costs the query three to four times over.
        """
        out = np.full(len(centres), np.inf)
        if self.tree is None or not len(centres):
            return out
        band = np.floor(np.log2(reach / reach.min())).astype(int)
        for b in np.unique(band):
            sel = np.flatnonzero(band == b)
            bound = float(reach[sel].max())
            out[sel] = self.tree.query(centres[sel], distance_upper_bound=bound)[0]
        return out

    def classify(self, centres: np.ndarray, radii: np.ndarray, inner: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        """Settle shapes by their nearest point alone: (certainly hit, certainly clear).

        ``centres`` (..., S, 3; world), ``radii`` (S,) bounding and ``inner`` (S,)
        inscribed radii about each shape's origin (m): a point nearer than the inscribed
        radius plus the clearance is within the clearance of the shape, a shape whose
        nearest point is beyond its bounding radius plus the clearance is clear.
        """
        shape = centres.shape[:-1]
        if self.tree is None:
            return np.zeros(shape, bool), np.ones(shape, bool)
        reach = radii + self.clearance
        nearest = self.nearest(centres.reshape(-1, 3),
                               np.broadcast_to(reach, shape).reshape(-1)).reshape(shape)
        return nearest < inner + self.clearance, nearest > reach

    def hits(self, placed: np.ndarray, shapes: list[PointShape], radii: np.ndarray,
             tested: np.ndarray | None = None) -> bool:
        """Whether a shape at the poses ``placed`` (N,S,4,4; world) comes within the clearance.

        ``radii`` (S,): each shape's bounding radius; ``tested`` (N,S): only those.
        """
        if self.tree is None:
            return False
        centres = placed[..., :3, 3].reshape(-1, 3)
        reach = np.broadcast_to(radii + self.clearance, placed.shape[:2]).reshape(-1)
        mask = np.ones(len(centres), bool) if tested is None else tested.reshape(-1)
        nearest = self.nearest(centres[mask], reach[mask])
        candidates = np.flatnonzero(mask)[nearest <= reach[mask]]
        s = placed.shape[1]
        for flat in candidates:
            m = placed.reshape(-1, 4, 4)[flat]
            idx = self.tree.query_ball_point(m[:3, 3], reach[flat])
            if idx:
                local = (self.points[idx] - m[:3, 3]) @ m[:3, :3]
                if np.any(shapes[flat % s].distance(local) < self.clearance):
                    return True
        return False
