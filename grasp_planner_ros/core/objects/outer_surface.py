"""Outer-surface estimate for meshes as CAD exports and scans come: open, hollow, many shells.

A CAD export is often several closed or open shells that overlap where the part's
bodies meet (a toy brick: a top plate, four walls, studs, inner tubes), and it can be
open and hollow. Two things then go wrong for a grasp planner: surfaces that lie
inside the part (a wall's top face under the plate, the inner walls of a cavity) are
taken for graspable, and the borders of each shell count as sharp edges although they
lie flat on the part's outer face, so whole walls fall under the sharp-edge filter.

The rule: a surface sample is on the *outer surface* when at least ``OUTER_VISIBILITY``
(one half) of the directions of its outward hemisphere see out of the part. Rays are
marched through an occupancy grid of the surface (voxels of ``voxel`` m, every voxel
that a dense surface sample falls in), from just off the sample to the border of the
grid; a ray that leaves the grid escapes. A sharp edge (dihedral angle over the limit)
is a crease of the part unless, just beside it, one of its two faces lies against
another shell (most of its hemisphere rays are blocked within two voxels: a wall's top
face under the plate, a stud's base on it) or neither face is outer; so the borders
between shells go, and a cavity's rim stays. Meshes that are one watertight body skip
all this: every sample is outer and every sharp edge counts, as before. Known limit:
where two shells meet at an angle (a stud on the plate) the mesh has no edge, so that
concave crease is not seen.
"""
from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np

from ..base.lazy import lazy_module

trimesh = lazy_module('trimesh')
ndimage = lazy_module('scipy.ndimage')

OUTER_VISIBILITY = 0.5  # share of the outward hemisphere that must see out of the part
RAYS = 48  # directions on the sphere; about half of them lie in a sample's hemisphere
_CHUNK = 8192  # rays marched at once


def needs_estimate(mesh: trimesh.Trimesh) -> bool:
    """Tell whether a mesh needs the estimate: not one watertight body."""
    return not mesh.is_watertight or mesh.body_count > 1


def seal_size(mesh: trimesh.Trimesh) -> float:
    """Half-width (m) of the surface holes closed before finding the enclosed space."""
    return float(max(0.003, max(mesh.extents) / 80.0))


def voxel_size(mesh: trimesh.Trimesh) -> float:
    """Voxel (m) of the occupancy grid: 1/96 of the largest extent, at most 2 mm."""
    return float(min(0.002, max(mesh.extents) / 96.0))


def _directions(count: int) -> np.ndarray:
    """Spread ``count`` unit vectors (count,3) evenly on the sphere (Fibonacci lattice)."""
    i = np.arange(count) + 0.5
    z = 1.0 - 2.0 * i / count
    a = math.pi * (3.0 - math.sqrt(5.0)) * i
    r = np.sqrt(1.0 - z * z)
    return np.stack([r * np.cos(a), r * np.sin(a), z], axis=1)


def surface_lattice(vertices: np.ndarray, faces: np.ndarray, spacing: float,
                    chunk: int = 1_000_000) -> Iterator[np.ndarray]:
    """Yield points (n,3) covering every triangle, neighbours at most ``spacing`` (m) apart.

    A triangle whose longest edge is L gets the barycentric lattice of step 1 / k,
    k = ceil(L / spacing): the lattice's edges are the triangle's edges over k, so none is
    longer than ``spacing`` (the subdivision's guarantee, without building a mesh).
    Batches of about ``chunk`` points bound the memory.
    """
    tri = np.asarray(vertices, dtype=float)[np.asarray(faces)]
    longest = np.max(np.linalg.norm(tri - np.roll(tri, 1, axis=1), axis=2), axis=1)
    steps = np.maximum(1, np.ceil(longest / spacing)).astype(int)
    for k in np.unique(steps):
        i, j = np.meshgrid(np.arange(k + 1), np.arange(k + 1), indexing='ij')
        keep = i + j <= k
        weights = np.stack([i[keep], j[keep], k - i[keep] - j[keep]], axis=1) / k  # (m,3)
        group = tri[steps == k]
        per = max(1, chunk // len(weights))
        for lo in range(0, len(group), per):
            yield np.einsum('mv,tvc->tmc', weights, group[lo:lo + per]).reshape(-1, 3)


class Occupancy:
    """Voxels (bool grid) that the mesh surface passes through; origin is the grid corner."""

    def __init__(self, mesh: trimesh.Trimesh, voxel: float) -> None:
        self.voxel = voxel
        self.origin = mesh.bounds[0] - 2 * voxel
        self.shape = tuple(np.ceil((mesh.extents + 4 * voxel) / voxel).astype(int) + 1)
        # Points on every triangle no further than half a voxel apart mark a surface
        # without gaps (26-connected), which a 6-connected flood cannot cross.
        self.grid = np.zeros(self.shape, dtype=bool)
        for points in surface_lattice(mesh.vertices, mesh.faces, 0.5 * voxel):
            idx = self.index(points)
            self.grid[idx[:, 0], idx[:, 1], idx[:, 2]] = True

    def enclosed(self, seal: float) -> np.ndarray:
        """Voxels (bool grid) inside the part: empty, and cut off from the grid's border.

        Holes in the surface up to about 2 ``seal`` (m) wide (a scan's missing patches)
        are closed first: the surface is grown by ``seal``, the enclosed space of the
        grown surface found, then grown back by ``seal`` within the original space.
        """
        k = max(1, int(math.ceil(seal / self.voxel)))
        grown = ndimage.binary_dilation(self.grid, iterations=k)
        core = ndimage.binary_fill_holes(grown) & ~grown
        return ndimage.binary_dilation(core, iterations=k, mask=~self.grid) & ~self.grid

    def index(self, points: np.ndarray) -> np.ndarray:
        """Voxel indices (N,3) of points (N,3) inside the grid."""
        return np.clip(np.floor((points - self.origin) / self.voxel).astype(int), 0,
                       np.array(self.shape) - 1)

    def march(self, starts: np.ndarray, directions: np.ndarray
              ) -> tuple[np.ndarray, np.ndarray]:
        """March rays: whether each escapes (N,) and how far (m) it went before a hit (N,).

        The distance of an escaping ray is inf.
        """
        out = np.zeros(len(starts), dtype=bool)
        far = np.full(len(starts), np.inf)
        step = 0.7 * self.voxel
        length = float(np.linalg.norm(np.array(self.shape) * self.voxel))
        ts = np.arange(0.0, length + step, step)
        upper = np.array(self.shape)
        for lo in range(0, len(starts), _CHUNK):
            s, d = starts[lo:lo + _CHUNK], directions[lo:lo + _CHUNK]
            alive = np.ones(len(s), dtype=bool)
            done = np.zeros(len(s), dtype=bool)
            for t in ts:
                live = np.flatnonzero(alive & ~done)
                if not len(live):
                    break
                cell = np.floor((s[live] + t * d[live] - self.origin) / self.voxel).astype(int)
                outside = np.any((cell < 0) | (cell >= upper), axis=1)
                done[live[outside]] = True  # left the grid: escaped
                inside = live[~outside]
                c = cell[~outside]
                hit = self.grid[c[:, 0], c[:, 1], c[:, 2]]
                alive[inside[hit]] = False
                far[lo + inside[hit]] = t
            out[lo:lo + _CHUNK] = done & alive
        return out, far


def visibility(occupancy: Occupancy, points: np.ndarray, normals: np.ndarray,
               rays: int = RAYS) -> np.ndarray:
    """Share (N,) of each point's outward hemisphere that sees out of the part.

    Rays start 1.5 voxels off the surface along the normal and 1.5 voxels along their
    direction, clear of the point's own voxel.
    """
    return _hemisphere(occupancy, points, normals, rays)[0]


def _hemisphere(occupancy: Occupancy, points: np.ndarray, normals: np.ndarray,
                rays: int = RAYS, offset: float = 1.5) -> tuple[np.ndarray, np.ndarray]:
    """Shares (N,) of each point's hemisphere rays that escape, and that hit at once.

    "At once": within 2 voxels of the start, i.e. the point faces another shell's
    surface (a face lying on or inside another body).
    """
    dirs = _directions(rays)
    cos = normals @ dirs.T  # (N, rays)
    pi, di = np.nonzero(cos > 0.05)
    v = occupancy.voxel
    starts = points[pi] + offset * v * normals[pi] + offset * v * dirs[di]
    free, far = occupancy.march(starts, dirs[di])
    total = np.maximum(np.bincount(pi, minlength=len(points)), 1)
    seen = np.bincount(pi, weights=free.astype(float), minlength=len(points)) / total
    blocked = np.bincount(pi, weights=(far <= 2 * v).astype(float),
                          minlength=len(points)) / total
    return seen, blocked


def _beside(mesh: trimesh.Trimesh, occupancy: Occupancy, ends: np.ndarray,
            faces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Hemisphere shares (seen, blocked) just beside edges (E,2,3) on the given faces (E,)."""
    mid = ends.mean(axis=1)
    along = ends[:, 1] - ends[:, 0]
    along /= np.maximum(np.linalg.norm(along, axis=1, keepdims=True), 1e-12)
    towards = mesh.triangles_center[faces] - mid
    towards -= np.einsum('ij,ij->i', towards, along)[:, None] * along
    towards /= np.maximum(np.linalg.norm(towards, axis=1, keepdims=True), 1e-12)
    beside = mid + 0.5 * occupancy.voxel * towards
    return _hemisphere(occupancy, beside, mesh.face_normals[faces], offset=1.0)


def part_sharp_edges(mesh: trimesh.Trimesh, occupancy: Occupancy, angle_deg: float
                     ) -> np.ndarray:
    """Sharp edges (E,2,3) that are creases of the part, not borders between shells.

    An edge where two faces meet at a dihedral angle over ``angle_deg`` is kept when,
    just beside it (half a voxel in on each face), neither face lies against another
    shell (most hemisphere rays blocked at once) and at least one face is outer. Where
    shells share an edge (more than two faces on it: two boxes' corners merged) every
    pair of its faces is weighed the same way.
    """
    pairs = mesh.face_adjacency
    angles = np.degrees(mesh.face_adjacency_angles)
    edge_ids = mesh.face_adjacency_edges
    shared = [g for g in trimesh.grouping.group_rows(mesh.edges_sorted) if len(g) > 2]
    extra_pairs, extra_edges = [], []
    for group in shared:
        faces = mesh.edges_face[group]
        for i in range(len(faces)):
            for j in range(i + 1, len(faces)):
                extra_pairs.append((faces[i], faces[j]))
                extra_edges.append(mesh.edges_sorted[group[0]])
    if extra_pairs:
        extra_pairs = np.array(extra_pairs)
        n = mesh.face_normals
        cos = np.einsum('ij,ij->i', n[extra_pairs[:, 0]], n[extra_pairs[:, 1]])
        pairs = np.vstack([pairs, extra_pairs])
        angles = np.concatenate([angles, np.degrees(np.arccos(np.clip(cos, -1, 1)))])
        edge_ids = np.vstack([edge_ids, np.array(extra_edges)])
    sharp = np.flatnonzero(angles > angle_deg)
    if not len(sharp):
        return np.zeros((0, 2, 3))
    ends = mesh.vertices[edge_ids[sharp]]  # (E,2,3)
    keep = np.ones(len(sharp), dtype=bool)
    outer = np.zeros(len(sharp), dtype=bool)
    for side in (0, 1):
        seen, blocked = _beside(mesh, occupancy, ends, pairs[sharp, side])
        keep &= blocked < 0.5
        outer |= seen >= OUTER_VISIBILITY
    return ends[keep & outer]
