"""Finger workspace model (paper 3.4, Algorithm 1): a set of spheres inside it.

W samples the fingertip centre over a grid of the (slightly reduced) joint ranges
strictly inside the bounds; E holds the positions with one joint at a bound and
the others sampled. Spheres are placed greedily at the interior point farthest
from E and from the spheres already placed, biggest first. Everything is in
metres in the hand root frame, with the held joints at their fixed values.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.distance import cdist

from .filters import force_axis
from .hand import Finger, HandModel


@dataclass(frozen=True)
class WorkspaceParams:
    """Parameters of Algorithm 1.

    Grid points per joint, range reduction (fraction of each range at each end),
    maximum sphere count and minimum radius (m).
    """

    grid_points: int = 14
    range_margin: float = 0.02
    max_spheres: int = 300
    min_radius: float = 0.002


@dataclass
class FingerWorkspace:
    """A finger's sphere set and interior grid.

    Spheres (centres (K,3) m, radii (K,), biggest first) and the interior grid:
    tip centres (N,3), their actuated joint values (N,k), used to seed the IK, and
    the unit force axis (N,3, filters.force_axis) there, used to pre-screen contacts.
    """

    centres: np.ndarray
    radii: np.ndarray
    grid_points: np.ndarray
    grid_configs: np.ndarray
    grid_axes: np.ndarray

    def __post_init__(self) -> None:
        self.grid_tree = cKDTree(self.grid_points)
        self._build_voxels()

    def _build_voxels(self) -> None:
        """Build the voxel map of the sphere set.

        Each voxel holds the index of the biggest sphere containing its centre (-1:
        none), so a point finds its sphere by one lookup.
        """
        lo = (self.centres - self.radii[:, None]).min(axis=0)
        hi = (self.centres + self.radii[:, None]).max(axis=0)
        self.voxel = max(float(self.radii.min()) / 2.0, 1e-3)
        self.voxel_origin = lo
        shape = np.ceil((hi - lo) / self.voxel).astype(int) + 1
        grid = np.full(shape, -1, dtype=np.int32)
        for k in range(len(self.radii) - 1, -1, -1):
            c, r = self.centres[k], self.radii[k]
            a = np.maximum(np.floor((c - r - lo) / self.voxel).astype(int), 0)
            b = np.minimum(np.ceil((c + r - lo) / self.voxel).astype(int) + 1, shape)
            axes = [lo[i] + (np.arange(a[i], b[i]) + 0.5) * self.voxel for i in range(3)]
            gx, gy, gz = np.meshgrid(*axes, indexing='ij')
            inside = (gx - c[0]) ** 2 + (gy - c[1]) ** 2 + (gz - c[2]) ** 2 <= r * r
            block = grid[a[0]:b[0], a[1]:b[1], a[2]:b[2]]
            block[inside] = k
        self.voxels = grid
        mid = 0.5 * (lo + hi)
        self.bound_centre = mid
        self.bound_radius = float(np.max(np.linalg.norm(self.centres - mid, axis=1)
                                         + self.radii))

    def sphere_of(self, points: np.ndarray) -> np.ndarray:
        """Index of the biggest sphere containing each point (root frame, m); -1 if none."""
        cell = np.floor((points - self.voxel_origin) / self.voxel).astype(int)
        valid = np.all((cell >= 0) & (cell < np.array(self.voxels.shape)), axis=1)
        out = np.full(len(points), -1, dtype=int)
        cv = cell[valid]
        out[valid] = self.voxels[cv[:, 0], cv[:, 1], cv[:, 2]]
        hit = out >= 0
        d = np.linalg.norm(points[hit] - self.centres[out[hit]], axis=1)
        out[np.flatnonzero(hit)[d > self.radii[out[hit]]]] = -1
        return out


def _grid_size(params: WorkspaceParams, dof: int) -> int:
    """Points per joint so that the interior grid stays near grid_points ** 3 samples."""
    return max(3, int(round(params.grid_points ** (3.0 / max(dof, 3)))))


def _positions(hand: HandModel, finger: Finger, configs: np.ndarray) -> np.ndarray:
    base = hand.rest_q
    return np.array([hand.tip_position(hand.with_finger(base, finger, c), finger)
                     for c in configs])


def finger_workspace(hand: HandModel, finger: Finger, params: WorkspaceParams
                     ) -> FingerWorkspace:
    """Algorithm 1 for one finger."""
    span = finger.upper - finger.lower
    lo = finger.lower + params.range_margin * span
    hi = finger.upper - params.range_margin * span
    n = _grid_size(params, len(lo))
    # Interior: n values per joint strictly inside [lo, hi] (cell centres).
    axes = [lo[i] + (np.arange(n) + 0.5) / n * (hi[i] - lo[i]) for i in range(len(lo))]
    interior = np.array(list(itertools.product(*axes)))
    envelope = []
    for j in range(len(lo)):
        others = [np.linspace(lo[i], hi[i], n) for i in range(len(lo)) if i != j]
        for bound in (lo[j], hi[j]):
            for combo in itertools.product(*others):
                envelope.append(np.insert(np.array(combo), j, bound))
    w = _positions(hand, finger, interior)
    e = _positions(hand, finger, np.array(envelope))
    d = cKDTree(e).query(w)[0]
    alive = np.ones(len(w), dtype=bool)
    centres, radii = [], []
    while len(centres) < params.max_spheres and alive.any():
        idx = np.flatnonzero(alive)
        best = idx[np.argmax(d[idx])]
        radius = float(d[best])
        if radius < params.min_radius:
            break
        centre = w[best]
        centres.append(centre)
        radii.append(radius)
        dist = np.linalg.norm(w - centre, axis=1)
        alive &= dist > radius
        d = np.minimum(d, dist - radius)
    base = hand.rest_q
    axes = np.array([force_axis(hand, hand.with_finger(base, finger, c), finger)
                     for c in interior])
    return FingerWorkspace(np.array(centres).reshape(-1, 3), np.array(radii), w, interior, axes)


def hand_workspaces(hand: HandModel, params: WorkspaceParams) -> list[FingerWorkspace]:
    """Algorithm 1 for every finger, in the hand's finger order (thumb first)."""
    return [finger_workspace(hand, f, params) for f in hand.fingers]


def grasp_centre(workspaces: list[FingerWorkspace]) -> np.ndarray:
    """Return the point (m, root frame) nearest to all finger workspaces at once.

    It is the
    minimiser over a grid of max over fingers of the distance to that finger's
    sphere set (negative inside). Grasp frames are centred there (paper 3.1).
    """
    allc = np.vstack([w.centres for w in workspaces])
    lo, hi = allc.min(axis=0), allc.max(axis=0)
    axes = [np.linspace(lo[i], hi[i], 25) for i in range(3)]
    grid = np.array(list(itertools.product(*axes)))
    worst = np.full(len(grid), -np.inf)
    for w in workspaces:
        dist = cdist(grid, w.centres) - w.radii[None]
        worst = np.maximum(worst, dist.min(axis=1))
    return grid[int(np.argmin(worst))]
