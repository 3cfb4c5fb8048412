"""Finger workspace models: the paper's sphere set (3.4, Algorithm 1) and a reach map.

Algorithm 1: W samples the fingertip centre over a grid of the (slightly reduced) joint ranges
strictly inside the bounds; E holds the positions with one joint at a bound and
the others sampled. Spheres are placed greedily at the interior point farthest
from E and from the spheres already placed, biggest first. The spheres cover about
half of the reachable space (the rest is a layer near the joint limits, thinner than
any useful sphere), so the contact search also uses a reach map: voxels reached by
a dense sampling of the full joint ranges, each with a seed configuration and its
force axis (see contacts.py for the order in which the two are used). Everything is in
metres in the hand root frame, with the held joints at their fixed values.
"""
from __future__ import annotations

import itertools
from dataclasses import dataclass

import numpy as np

from ...base.lazy import lazy_module
from ...base.voxels import voxel_values
from ...hand.finger import Finger
from ...hand.kinematics import FingerBatch
from ...hand.model import HandModel
from ...quality.filters import force_axes

spatial = lazy_module('scipy.spatial')

LOW_DOF_TUBE = 2  # voxels: a low-DOF finger's map holds the voxels this close to a sample


@dataclass(frozen=True)
class WorkspaceParams:
    """Parameters of Algorithm 1 and of the reach map.

    Grid points per joint, range reduction (fraction of each range at each end),
    maximum sphere count and minimum radius (m); the reach map's voxel edge (m) and
    its cap on sampled configurations.
    """

    grid_points: int = 14
    range_margin: float = 0.02
    max_spheres: int = 300
    min_radius: float = 0.002
    reach_voxel: float = 0.002
    reach_samples: int = 1_000_000


@dataclass
class ReachMap:
    """Voxels of the space the fingertip centre reaches over the full joint ranges.

    ``grid`` (int32, voxel edge ``voxel`` m from ``origin``, root frame) holds for each
    voxel the index of one sampled configuration whose tip centre lies in it, the one
    nearest the voxel centre, or -1. Per sample: tip centre ``points`` (M,3 m), actuated
    joint values ``configs`` (M,k rad), used to seed the IK, and the unit force axis
    ``axes`` (M,3, filters.force_axis) there, used to pre-screen contacts, the tip
    Jacobian ``jacobians`` (M,3,k) and its damped least-squares step matrix ``steps``
    (M,k,3, FingerBatch.step_matrices), for the first IK step (built and cached with the
    map, so a plan does not recompute them). The sphere
    set is the paper's model of the same space, inside it; the map also covers the
    thin layer near the joint limits that no sphere reaches.
    """

    origin: np.ndarray
    voxel: float
    grid: np.ndarray
    points: np.ndarray
    configs: np.ndarray
    axes: np.ndarray
    jacobians: np.ndarray
    steps: np.ndarray

    def lookup(self, points: np.ndarray) -> np.ndarray:
        """Sample index for each point (root frame, m); -1 outside the reached voxels.

        The grid's outer layer is empty, so points beyond it are clamped onto it.
        """
        return voxel_values(self.grid, self.origin, self.voxel, points).astype(np.intp)

    def closest(self, point: np.ndarray) -> int:
        """Index of the sample nearest to one point (root frame, m), without a tree."""
        return int(np.argmin(np.sum((self.points - point) ** 2, axis=1)))

    def nearest(self, points: np.ndarray) -> np.ndarray:
        """Index of the sample nearest to each point (root frame, m; a KD-tree, built once)."""
        if not hasattr(self, '_tree'):
            self._tree = spatial.cKDTree(self.points)
        return self._tree.query(points)[1]


def reach_union(maps: list[ReachMap]) -> tuple[np.ndarray, np.ndarray, float]:
    """Return a grid (bool, root frame) marking each voxel overlapping a reached voxel of a map.

    Returns (grid, origin (3,) m, voxel edge m). A superset of the union of the maps'
    reached voxels (their grids need not align), so a point it leaves out is in no
    map: the contact search drops such points before each finger's own lookup.
    """
    voxel = min(m.voxel for m in maps)
    cells = [m.origin + (np.argwhere(m.grid >= 0) + 0.5) * m.voxel for m in maps]
    slack = 1e-6 * voxel  # round-off at voxel borders stays inside the superset
    corners = [(c - m.voxel / 2 - slack, c + m.voxel / 2 + slack) for c, m in zip(cells, maps)]
    origin = np.min([lo.min(axis=0) for lo, _ in corners], axis=0) - voxel
    top = np.max([hi.max(axis=0) for _, hi in corners], axis=0) + voxel
    grid = np.zeros(np.ceil((top - origin) / voxel).astype(int) + 1, dtype=bool)
    for lo, hi in corners:
        first = np.floor((lo - origin) / voxel).astype(int)
        last = np.floor((hi - origin) / voxel).astype(int)
        span = int((last - first).max())
        for offset in itertools.product(range(span + 1), repeat=3):
            cell = np.minimum(first + np.array(offset), last)
            grid[cell[:, 0], cell[:, 1], cell[:, 2]] = True
    return grid, origin, voxel


@dataclass
class FingerWorkspace:
    """A finger's sphere set (centres (K,3) m, radii (K,), biggest first) and reach map."""

    centres: np.ndarray
    radii: np.ndarray
    reach: ReachMap

    def _build_voxels(self) -> None:
        """Build the voxel map of the sphere set (on first use: only the sphere model needs it).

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

    def sphere_of(self, points: np.ndarray) -> np.ndarray:
        """Index of the biggest sphere containing each point (root frame, m); -1 if none.

        Points beyond the grid are clamped onto its border; the exact distance test
        then rejects them.
        """
        if not hasattr(self, 'voxels'):
            self._build_voxels()
        out = voxel_values(self.voxels, self.voxel_origin, self.voxel, points).astype(np.intp)
        hit = np.flatnonzero(out >= 0)
        diff = points[hit] - self.centres[out[hit]]
        outside = np.einsum('ij,ij->i', diff, diff) > self.radii[out[hit]] ** 2
        out[hit[outside]] = -1
        return out


def _grid_size(params: WorkspaceParams, dof: int) -> int:
    """Points per joint so that the interior grid stays near grid_points ** 3 samples."""
    return max(3, int(round(params.grid_points ** (3.0 / max(dof, 3)))))


def sphere_set(batch: FingerBatch, params: WorkspaceParams) -> tuple[np.ndarray, np.ndarray]:
    """Algorithm 1 for one finger: sphere centres (K,3 m, root frame) and radii, biggest first."""
    finger = batch.finger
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
    w = batch.tip_positions(interior)
    d = spatial.cKDTree(batch.tip_positions(np.array(envelope))).query(w)[0]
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
    return np.array(centres).reshape(-1, 3), np.array(radii)


def reach_map(batch: FingerBatch, params: WorkspaceParams) -> ReachMap:
    """Sample the full joint ranges densely (tip steps under one voxel) into a ReachMap.

    The count per joint follows from the tip's motion bound per unit of that joint;
    when the product exceeds ``reach_samples`` the steps grow evenly (the map then
    may miss voxels, which only removes candidates). A finger with fewer than three
    actuated joints reaches a curve or a surface, which a tip centre candidate almost
    never lies on: its map also holds the voxels within ``LOW_DOF_TUBE`` voxels of a
    sample (each with the nearest sample), and the contact search accepts there a
    configuration whose tip sphere touches the candidate's surface point
    (contacts.py).
    """
    finger, h = batch.finger, params.reach_voxel
    span = finger.upper - finger.lower
    counts = np.maximum(np.ceil(span * batch.displacement_bounds() / h), 1).astype(int) + 1
    scale = (params.reach_samples / float(np.prod(counts))) ** (1.0 / len(counts))
    if scale < 1.0:
        counts = np.maximum((counts * scale).astype(int), 2)
    axes = [np.linspace(finger.lower[i], finger.upper[i], counts[i]) for i in range(len(span))]
    values = np.stack(np.meshgrid(*axes, indexing='ij'), axis=-1).reshape(-1, len(span))
    points = np.vstack([batch.tip_positions(values[a:a + 100_000])
                        for a in range(0, len(values), 100_000)])
    origin = points.min(axis=0) - 1.5 * h  # an empty outer layer (lookup clamps onto it)
    cell = np.floor((points - origin) / h).astype(np.intp)
    shape = tuple(cell.max(axis=0) + 2)
    linear = np.ravel_multi_index(cell.T, shape)
    off = points - (origin + (cell + 0.5) * h)
    order = np.lexsort((np.einsum('ij,ij->i', off, off), linear))
    occupied, first = np.unique(linear[order], return_index=True)
    chosen = order[first]
    if finger.low_dof:
        origin = origin - LOW_DOF_TUBE * h
        shape = tuple(n + 2 * LOW_DOF_TUBE for n in shape)
        occupied, nearest = _tube(points[chosen], origin, h, shape)
        chosen = chosen[nearest]
    grid = np.full(shape, -1, dtype=np.int32)
    grid.flat[occupied] = np.arange(len(chosen), dtype=np.int32)
    configs = values[chosen]
    jacobians = batch.tip_jacobians(configs)
    return ReachMap(origin, h, grid, points[chosen], configs,
                    force_axes(jacobians, finger), jacobians, batch.step_matrices(jacobians))


def _tube(points: np.ndarray, origin: np.ndarray, h: float, shape: tuple
          ) -> tuple[np.ndarray, np.ndarray]:
    """Return the voxels (flat indices) within ``LOW_DOF_TUBE`` voxels of ``points``.

    Also returns the index of the point nearest each voxel centre.
    """
    cell = np.floor((points - origin) / h).astype(np.intp)
    reach = range(-LOW_DOF_TUBE, LOW_DOF_TUBE + 1)
    around = np.unique(np.vstack([cell + np.array(o) for o in itertools.product(reach, repeat=3)]),
                       axis=0)
    dist, nearest = spatial.cKDTree(points).query(origin + (around + 0.5) * h,
                                                  distance_upper_bound=LOW_DOF_TUBE * h)
    keep = np.isfinite(dist)
    return np.ravel_multi_index(around[keep].T, shape), nearest[keep]


def finger_workspace(hand: HandModel, finger: Finger, params: WorkspaceParams
                     ) -> FingerWorkspace:
    """Algorithm 1 and the reach map for one finger."""
    batch = FingerBatch(hand, finger)
    centres, radii = sphere_set(batch, params)
    return FingerWorkspace(centres, radii, reach_map(batch, params))


def hand_workspaces(hand: HandModel, params: WorkspaceParams) -> list[FingerWorkspace]:
    """Algorithm 1 for every finger, in the hand's finger order (thumb first)."""
    return [finger_workspace(hand, f, params) for f in hand.fingers]


def opposition_centre(workspaces: list[FingerWorkspace]) -> np.ndarray:
    """Return the midpoint (m, root frame) between the thumb's and the other fingers' reach.

    The mean of the thumb's (finger 0) sphere centres and the mean of the other
    fingers' means: where an object held between the thumb and the fingers it opposes
    sits in a power grasp.
    """
    means = [w.centres.mean(axis=0) for w in workspaces]
    return 0.5 * (means[0] + np.mean(means[1:], axis=0))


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
        dist = spatial.distance.cdist(grid, w.centres) - w.radii[None]
        worst = np.maximum(worst, dist.min(axis=1))
    return grid[int(np.argmin(worst))]
