"""An object's cloud from one depth view, cleaned, smoothed and triangulated as it was seen.

The first steps of a one-view object (cloud_solid.py builds the solid on them): the
checks of the input, ``clean_cloud`` (the table, outliers, duplicates), ``smoothed``
(plane-fit normals turned to the viewpoint), ``seen_surface`` (the triangles of what
the camera saw) and ``taubin`` (the rest of the sensor's noise). Units: metres; every
array in the cloud's frame.
"""
from __future__ import annotations

import numpy as np
import trimesh
from scipy.sparse import coo_matrix
from scipy.spatial import Delaunay, cKDTree

from ..base.errors import PlannerInputError

SUPPORT_MARGIN = 0.005   # m above the support plane that still counts as the table
OUTLIER_K = 12           # neighbours of the outlier test
OUTLIER_SIGMA = 2.0      # standard deviations beyond the mean neighbour distance: outlier
VOXEL = 0.003            # m: one point per cube of this edge
SMOOTH_K = 24            # neighbours of the local plane fit
TAUBIN_STEPS = 10        # Taubin smoothing passes over the seen surface's mesh
MAX_EDGE_STEPS = 4.0     # longest triangle edge across the view, in VOXEL edges
MIN_POINTS = 100         # fewer (after cleaning): no surface to plan on
MAX_POINTS = 1_000_000   # default bound on the points of one object's cloud
MIN_ISLAND = 20          # triangles: smaller parts of the seen surface are stray points


def check_cloud(points: np.ndarray, viewpoint: object, max_points: int = MAX_POINTS
                ) -> tuple[np.ndarray, np.ndarray]:
    """Return the cloud (N,3 float) and viewpoint (3,) or raise PlannerInputError.

    Refused: not N x 3 numbers, a NaN or infinite coordinate, fewer than MIN_POINTS or
    more than ``max_points`` points, no viewpoint or a viewpoint among the points.
    """
    pts = np.asarray(points)
    if pts.ndim != 2 or pts.shape[1] != 3 or not np.issubdtype(pts.dtype, np.number):
        raise PlannerInputError('object cloud', f'expected N x 3 numbers, got shape '
                                f'{pts.shape} of {pts.dtype}')
    pts = pts.astype(float)
    bad = int(np.sum(~np.all(np.isfinite(pts), axis=1)))
    if bad:
        raise PlannerInputError('object cloud', f'{bad} of {len(pts)} points have a NaN or '
                                'infinite coordinate (drop them first)')
    if len(pts) < MIN_POINTS:
        raise PlannerInputError('object cloud', f'{len(pts)} points, fewer than the '
                                f'{MIN_POINTS} a surface needs')
    if len(pts) > max_points:
        raise PlannerInputError('object cloud', f'{len(pts)} points, over the limit of '
                                f'{max_points}')
    if viewpoint is None:
        raise PlannerInputError('viewpoint', 'missing: where the camera was, in the '
                                "cloud's frame (m), tells the seen side from the hidden one")
    view = np.asarray(viewpoint, dtype=float).reshape(-1)
    if view.shape != (3,) or not np.all(np.isfinite(view)):
        raise PlannerInputError('viewpoint', f'must be 3 finite numbers, got {viewpoint!r}')
    if float(np.min(np.linalg.norm(pts - view, axis=1))) < 0.01:
        raise PlannerInputError('viewpoint', 'lies within 1 cm of the cloud: it must be the '
                                "camera's position in the cloud's frame")
    return pts, view


def unit_plane(support: object) -> np.ndarray | None:
    """Return a plane (a, b, c, d) with a unit normal, or None; PlannerInputError if bad."""
    if support is None:
        return None
    plane = np.asarray(support, dtype=float).reshape(-1)
    norm = float(np.linalg.norm(plane[:3])) if plane.shape == (4,) else 0.0
    if plane.shape != (4,) or not np.all(np.isfinite(plane)) or norm < 1e-9:
        raise PlannerInputError('support', f'must be a plane a, b, c, d (a x + b y + c z + d = '
                                f'0, normal up) with a nonzero normal, got {support!r}')
    return plane / norm


def clean_cloud(points: np.ndarray, support: np.ndarray | None = None) -> np.ndarray:
    """Drop the table, the outliers and the duplicates (module doc, step 1)."""
    pts = points
    if support is not None:
        pts = pts[pts @ support[:3] + support[3] > SUPPORT_MARGIN]
    if len(pts) > OUTLIER_K:
        dist, _ = cKDTree(pts).query(pts, k=OUTLIER_K + 1)
        mean = dist[:, 1:].mean(axis=1)
        pts = pts[mean <= mean.mean() + OUTLIER_SIGMA * mean.std()]
    if len(pts):
        cells = np.floor(pts / VOXEL).astype(np.int64)
        _, owner = np.unique(cells, axis=0, return_inverse=True)
        owner = owner.reshape(-1)
        sums = np.zeros((owner.max() + 1, 3))
        np.add.at(sums, owner, pts)
        pts = sums / np.bincount(owner)[:, None]
    return pts


def smoothed(points: np.ndarray, viewpoint: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the points moved onto their local planes and those planes' unit normals.

    Normals (N,3) point towards ``viewpoint`` (module doc, step 2).
    """
    k = min(SMOOTH_K, len(points))
    _, near = cKDTree(points).query(points, k=k)
    hood = points[near]                                   # (N,k,3)
    centre = hood.mean(axis=1)
    spread = hood - centre[:, None]
    _, vectors = np.linalg.eigh(np.einsum('nki,nkj->nij', spread, spread))
    normals = vectors[:, :, 0]                            # smallest axis of each fit
    towards = viewpoint - points
    normals *= np.where(np.einsum('ij,ij->i', normals, towards) < 0, -1.0, 1.0)[:, None]
    offset = np.einsum('ij,ij->i', points - centre, normals)
    return points - offset[:, None] * normals, normals


def view_frame(points: np.ndarray, viewpoint: np.ndarray) -> np.ndarray:
    """Rotation (3x3, columns x, y, z) of a virtual camera at the viewpoint facing the cloud."""
    z = points.mean(axis=0) - viewpoint
    z /= np.linalg.norm(z)
    helper = np.eye(3)[int(np.argmin(np.abs(z)))]
    x = np.cross(helper, z)
    x /= np.linalg.norm(x)
    return np.column_stack([x, np.cross(z, x), z])


def border_edges(triangles: np.ndarray) -> np.ndarray:
    """Return the edges (B,2) that only one triangle has, as that triangle winds them."""
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    _, first, counts = np.unique(np.sort(edges, axis=1), axis=0, return_index=True,
                                 return_counts=True)
    return edges[first[counts == 1]]


def _manifold(triangles: np.ndarray) -> np.ndarray:
    """Drop triangles until every vertex's fan is one disc, and the small islands.

    Where two parts of the seen surface touch at a single vertex, walls along the border
    would share an edge among four faces (not a closed solid); the triangles at such a
    vertex go, again until none is left. Islands of fewer than MIN_ISLAND triangles
    (stray points) go too.
    """
    for _ in range(100):
        border = border_edges(triangles)
        per_vertex = np.bincount(border.ravel(), minlength=int(triangles.max(initial=0)) + 1)
        pinched = per_vertex > 2
        if not pinched.any():
            break
        triangles = triangles[~pinched[triangles].any(axis=1)]
        if len(triangles) == 0:
            return triangles
    if len(triangles) == 0:
        return triangles
    adjacency = trimesh.graph.face_adjacency(faces=triangles)
    labels = trimesh.graph.connected_component_labels(adjacency, node_count=len(triangles))
    sizes = np.bincount(labels)
    return triangles[sizes[labels] >= MIN_ISLAND]


def seen_surface(points: np.ndarray, viewpoint: np.ndarray) -> np.ndarray:
    """Return the triangles (M,3 indices into ``points``) of the seen surface (step 3).

    Wound so that their normals face the viewpoint.
    """
    local = (points - viewpoint) @ view_frame(points, viewpoint)
    if np.any(local[:, 2] <= 0):
        raise PlannerInputError('viewpoint', 'some points lie beside or behind it: it must '
                                'be where the camera that saw them was')
    image = local[:, :2] / local[:, 2:3]                  # view directions, a plane at z = 1
    try:
        triangles = Delaunay(image).simplices
    except Exception as exc:  # qhull fails on points in a line
        raise PlannerInputError('object cloud', f'cannot triangulate its view: '
                                f'{type(exc).__name__}') from None
    corners = image[triangles]                            # (M,3,2)
    depths = local[triangles, 2]
    # Lateral length (m) of each edge: its length in the image times its mean depth.
    edges = np.linalg.norm(corners - np.roll(corners, 1, axis=1), axis=2) \
        * 0.5 * (depths + np.roll(depths, 1, axis=1))
    triangles = _manifold(triangles[edges.max(axis=1) <= MAX_EDGE_STEPS * VOXEL])
    if len(triangles) == 0:
        raise PlannerInputError('object cloud', 'its view has no surface (no triangle left)')
    a, b, c = (points[triangles[:, i]] for i in range(3))
    normal = np.cross(b - a, c - a)
    away = np.einsum('ij,ij->i', normal, viewpoint - (a + b + c) / 3) < 0
    triangles[away] = triangles[away][:, ::-1]
    return triangles


def taubin(points: np.ndarray, triangles: np.ndarray, steps: int = TAUBIN_STEPS,
           shrink: float = 0.5, inflate: float = -0.53) -> np.ndarray:
    """Return the vertices after Taubin's smoothing (umbrella operator); the border stays.

    The border's vertices have few neighbours: moved, they would fold triangles onto
    each other (degenerate walls, an open solid).
    """
    edges = np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    edges = np.unique(np.sort(edges, axis=1), axis=0)
    n = len(points)
    rows, cols = np.concatenate([edges[:, 0], edges[:, 1]]), np.concatenate([edges[:, 1],
                                                                            edges[:, 0]])
    adjacency = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n, n)).tocsr()
    degree = np.maximum(np.asarray(adjacency.sum(axis=1)).ravel(), 1.0)
    free = np.ones(n, dtype=bool)
    free[border_edges(triangles).ravel()] = False
    out = points.copy()
    for _ in range(steps):
        for factor in (shrink, inflate):
            move = adjacency @ out / degree[:, None] - out
            out[free] += factor * move[free]
    return out
