"""Sharp edges of a mesh and the distance of surface points to them (paper 3.6.1).

The sharp-edge filter keeps contacts at least a fingertip radius from any edge sharper
than the threshold angle. Units: metres, in the mesh frame.
"""
from __future__ import annotations

import math

import numpy as np

from ..base.errors import PlanningStopped, StopCheck
from ..base.lazy import lazy_module

trimesh = lazy_module('trimesh')
spatial = lazy_module('scipy.spatial')


def sharp_edges(mesh: trimesh.Trimesh, angle_deg: float,
                seen: np.ndarray | None = None) -> np.ndarray:
    """Return the sharp edges of a mesh.

    Edges (E,2,3) whose dihedral angle (between the adjacent face normals) exceeds
    ``angle_deg``. Boundary edges of open meshes are not included: in real meshes they
    are mostly seams between unstitched patches (the teapot), not creases. ``seen`` (F,
    bool): only edges between two such faces count (a solid from one view: where the
    view ends is no crease of the object).
    """
    angles = np.degrees(mesh.face_adjacency_angles)
    sharp = angles > angle_deg
    if seen is not None:
        sharp &= seen[mesh.face_adjacency].all(axis=1)
    edges = mesh.face_adjacency_edges[sharp]
    return mesh.vertices[edges] if len(edges) else np.zeros((0, 2, 3))


_BLOCK = 1024  # points per block of the sharp-edge distance
_PAIRS = 1 << 18  # point-segment pairs per block of its exhaustive pass


def _segment_distance(p: np.ndarray, a: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Distance (m) of points p (M,3) to the segments a + t d, t in [0, 1] (M,3 each)."""
    dd = np.maximum(np.einsum('ij,ij->i', d, d), 1e-300)
    t = np.clip(np.einsum('ij,ij->i', p - a, d) / dd, 0.0, 1.0)
    diff = p - a - t[:, None] * d
    return np.sqrt(np.einsum('ij,ij->i', diff, diff))


def _poll(should_stop: StopCheck | None) -> None:
    if should_stop is not None and should_stop():
        raise PlanningStopped('stopped while measuring the distance to sharp edges')


def distance_to_segments(points: np.ndarray, segments: np.ndarray, reach: float = math.inf,
                         should_stop: StopCheck | None = None) -> np.ndarray:
    """Distance (m) of each point (N,3) to the nearest segment (E,2,3).

    Exact up to ``reach`` (m), inf beyond it and where there is no segment. Memory stays
    bounded whatever E: with a finite reach the segments are cut into pieces no longer
    than ``reach`` and only the pieces whose midpoints lie within 1.5 reach of a point are
    measured (a k-d tree); with an infinite reach, blocks of points x segments.
    ``should_stop`` is polled between blocks (PlanningStopped).
    """
    best = np.full(len(points), np.inf)
    if len(segments) == 0 or len(points) == 0:
        return best
    if math.isfinite(reach):
        a, d = segments[:, 0], segments[:, 1] - segments[:, 0]
        count = np.maximum(1, np.ceil(np.linalg.norm(d, axis=1) / reach)).astype(np.int64)
        owner = np.repeat(np.arange(len(segments)), count)
        k = np.arange(len(owner)) - np.repeat(np.cumsum(count) - count, count)
        starts = a[owner] + (k / count[owner])[:, None] * d[owner]
        steps = d[owner] / count[owner][:, None]
        tree = spatial.cKDTree(starts + 0.5 * steps)
        for lo in range(0, len(points), _BLOCK):
            _poll(should_stop)
            near = tree.query_ball_point(points[lo:lo + _BLOCK], r=1.5 * reach)
            sizes = np.fromiter((len(n) for n in near), np.int64, len(near))
            if not sizes.sum():
                continue
            pi = np.repeat(np.arange(lo, lo + len(near)), sizes)
            si = np.fromiter((j for n in near for j in n), np.int64, int(sizes.sum()))
            dist = _segment_distance(points[pi], starts[si], steps[si])
            np.minimum.at(best, pi, dist)
        best[best > reach] = np.inf
        return best
    a, d = segments[:, 0], segments[:, 1] - segments[:, 0]
    per = max(1, _PAIRS // len(points[:_BLOCK]))
    for lo in range(0, len(points), _BLOCK):
        p = points[lo:lo + _BLOCK]
        for s in range(0, len(segments), per):
            _poll(should_stop)
            n, e = len(p), len(a[s:s + per])
            dist = _segment_distance(np.repeat(p, e, axis=0), np.tile(a[s:s + per], (n, 1)),
                                     np.tile(d[s:s + per], (n, 1))).reshape(n, e)
            best[lo:lo + n] = np.minimum(best[lo:lo + n], dist.min(axis=1))
    return best
