"""Each finger's closing sweep as first-touch maps: where the finger meets what, and when.

A finger driven by one motor (or two) cannot put its tip on a chosen point; it closes
along a fixed path until some phalanx meets the object, as GraspIt's auto-grasp closes
a hand, but per finger. That path is the same for every grasp frame; only the object
moves. So it is computed once per hand: the finger's actuated space is swept (its
flexion joints from the open posture to their closing limits together, in ``steps``
steps; an abduction joint, such as a thumb's rotation, held at each of ``columns``
values across its range: one sweep per column), and for each column a voxel grid (edge
``voxel``, root frame) records the first step at which the finger's real collision
geometry (every link of its chain, surface and interior points) covers each voxel, and
the link that covers it. A frame's search then looks its object samples up in the map:
the smallest step among them is where the finger first touches the object, give or
take one step and one voxel (link_contacts.py refines it with the exact collision
test). Lengths in metres, joint values in radians, every point in the root frame.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...base.lazy import lazy_module
from ...base.voxels import voxel_index, voxel_values
from ...hand.finger import Finger
from ...hand.model import HandModel
from ...hand.urdf import shape_mesh

trimesh = lazy_module('trimesh')
spatial = lazy_module('scipy.spatial')

SWEEP_STEPS = 48     # closing steps per column
SWEEP_COLUMNS = 9    # values of the abduction joint (a thumb's rotation), when there is one
SWEEP_VOXEL = 1.5e-3  # m
PALM_REACH = 0.04    # m: the palm's approach goes this far back and forth from the frame
PALM_STEP = 1.0e-3   # m


@dataclass
class FingerSweep:
    """One finger's sweeps: per column, its configurations and its first-touch map.

    ``configs[c]`` (steps, k): the finger's actuated joint values along column ``c``;
    ``first[c]`` (nx, ny, nz) int16: first step covering each voxel (-1: never);
    ``link[c]`` the same shape, int8: index into ``links`` of the link covering it then;
    ``origin`` (3,) and ``voxel``: the grids' placement (all columns share one box, whose
    border cells hold -1, so that look-ups of points outside answer "never").
    ``direction[c]`` (k,): d(actuated values)/d(step) along the column; ``surfaces``:
    per link, points on its collision geometry (link frame, ``voxel`` / 2 apart), and
    ``trees`` their k-d trees: the distance of a point to the real geometry.
    """

    finger: int
    links: tuple[str, ...]
    configs: list[np.ndarray]
    direction: list[np.ndarray]
    first: list[np.ndarray]
    link: list[np.ndarray]
    origin: np.ndarray
    voxel: float
    surfaces: list[np.ndarray]
    trees: list[spatial.cKDTree]

    def first_touch(self, column: int, points: np.ndarray) -> np.ndarray:
        """First step (int; -1: never) at which the finger covers each point (N,3; root)."""
        return voxel_values(self.first[column], self.origin, self.voxel, points)

    def first_touches(self, points: np.ndarray) -> list[np.ndarray]:
        """first_touch of every column: the points' cells found once (the columns share them)."""
        index = voxel_index(self.first[0].shape, self.origin, self.voxel,
                            np.atleast_2d(points))
        return [first.ravel()[index] for first in self.first]

    def config(self, column: int, t: float) -> np.ndarray:
        """Actuated values at continuous step ``t`` of a column (linear between steps)."""
        configs = self.configs[column]
        t = min(max(t, 0.0), len(configs) - 1.0)
        lo = int(np.floor(t))
        hi = min(lo + 1, len(configs) - 1)
        return configs[lo] + (t - lo) * (configs[hi] - configs[lo])


def column_configs(hand: HandModel, finger: Finger, steps: int = SWEEP_STEPS,
                   columns: int = SWEEP_COLUMNS) -> list[np.ndarray]:
    """Return the configurations (steps, k) of each column of a finger's sweep (module doc).

    The flexion joints go from the open posture (clipped to the ranges) to their
    closing-side limits together; the abduction joint, if any, takes ``columns`` values
    from its lower to its upper limit (one column when the finger has none).
    """
    start = np.clip(hand.open_q[finger.cols], finger.lower, finger.upper)
    end = np.where(finger.closing > 0, finger.upper,
                   np.where(finger.closing < 0, finger.lower, start))
    abduction = [i for i in range(len(finger.cols)) if i not in set(finger.flex.tolist())]
    out = []
    values = [None] if not abduction else np.linspace(finger.lower[abduction[0]],
                                                      finger.upper[abduction[0]], columns)
    for value in values:
        t = np.linspace(0.0, 1.0, steps)[:, None]
        configs = start + t * (end - start)
        if value is not None:
            configs[:, abduction[0]] = value
        out.append(configs)
    return out


def link_points(hand: HandModel, link: str, spacing: float) -> tuple[np.ndarray, np.ndarray]:
    """Points (N,3; link frame) on, and inside, a link's collision shapes, ``spacing`` apart.

    The interior is filled only for closed shapes (a voxel fill of an open mesh is
    meaningless); the sweep's step is short enough for the surface alone to cover.
    """
    surfaces, inside = [np.zeros((0, 3))], [np.zeros((0, 3))]
    for shape in hand.urdf.shapes.get(link, []):
        mesh = shape_mesh(shape, shape.origin)
        count = max(16, int(mesh.area / spacing ** 2))
        surface, _ = trimesh.sample.sample_surface(mesh, count, seed=11)
        surfaces += [surface, mesh.vertices]
        if mesh.is_watertight and mesh.volume > 0:
            inside.append(mesh.voxelized(pitch=2 * spacing).fill().points)
    return np.vstack(surfaces), np.vstack(inside)


def build_sweep(hand: HandModel, index: int, steps: int = SWEEP_STEPS,
                columns: int = SWEEP_COLUMNS, voxel: float = SWEEP_VOXEL) -> FingerSweep:
    """Sweep finger ``index`` of ``hand`` and build its first-touch maps (module doc)."""
    finger = hand.fingers[index]
    links = tuple(n for n in finger.links if hand.urdf.shapes.get(n))
    parts = [link_points(hand, n, 0.5 * voxel) for n in links]
    surfaces = [surface for surface, _ in parts]
    local = [np.vstack([surface, inside]) for surface, inside in parts]
    configs = column_configs(hand, finger, steps, columns)
    placed = []  # per column, per step: the points in the root frame
    for column in configs:
        per_step = []
        for values in column:
            poses = hand.link_poses(hand.with_finger(hand.rest_q, finger, values))
            per_step.append(np.vstack([p @ poses[n][:3, :3].T + poses[n][:3, 3]
                                       for n, p in zip(links, local)]))
        placed.append(per_step)
    owner = np.concatenate([np.full(len(p), i, dtype=np.int8) for i, p in enumerate(local)])
    first, link, origin = _maps(placed, owner, voxel)
    direction = [(c[-1] - c[0]) / max(len(c) - 1, 1) for c in configs]
    return FingerSweep(index, links, configs, direction, first, link, origin, float(voxel),
                       surfaces, [spatial.cKDTree(p) for p in surfaces])


def build_palm_approach(hand: HandModel, links: list[str], axis: np.ndarray,
                        reach: float = PALM_REACH, step: float = PALM_STEP,
                        voxel: float = SWEEP_VOXEL) -> FingerSweep:
    """Return the palm's straight approach as a sweep: where the palm links first meet what.

    The links (those no finger moves, at rest) move along ``axis`` (unit, root frame)
    from ``-reach`` to ``+reach`` m in steps of ``step``: step k puts the palm
    ``-reach + k * step`` m ahead of the frame. One column; ``configs[0]`` holds that
    offset per step (m), ``direction[0]`` the offset per step; ``finger`` is -1.
    """
    links = [n for n in links if hand.urdf.shapes.get(n)]
    parts = [link_points(hand, n, 0.5 * voxel) for n in links]
    surfaces = [surface for surface, _ in parts]
    poses = hand.link_poses(hand.rest_q)
    at_rest = np.vstack([np.vstack([s, i]) @ poses[n][:3, :3].T + poses[n][:3, 3]
                         for n, (s, i) in zip(links, parts)])
    owner = np.concatenate([np.full(len(s) + len(i), k, dtype=np.int8)
                            for k, (s, i) in enumerate(parts)])
    offsets = np.arange(-reach, reach + 0.5 * step, step)
    unit = np.asarray(axis, dtype=float) / np.linalg.norm(axis)
    first, link, origin = _maps([[at_rest + t * unit for t in offsets]], owner, voxel)
    return FingerSweep(-1, tuple(links), [offsets[:, None]], [np.array([step])], first, link,
                       origin, float(voxel), surfaces, [spatial.cKDTree(p) for p in surfaces])


def _maps(placed: list[list[np.ndarray]], owner: np.ndarray, voxel: float
          ) -> tuple[list[np.ndarray], list[np.ndarray], np.ndarray]:
    """First-touch and link grids of point clouds per column and step, in one box."""
    lo = np.min([pts.min(axis=0) for column in placed for pts in column], axis=0)
    hi = np.max([pts.max(axis=0) for column in placed for pts in column], axis=0)
    origin = lo - 2 * voxel  # a border of "never" cells on every side
    shape = tuple(np.ceil((hi - origin) / voxel).astype(int) + 2)
    first, link = [], []
    for per_step in placed:
        f = np.full(shape, -1, dtype=np.int16)
        owner_grid = np.full(shape, -1, dtype=np.int8)
        flat, flat_owner = f.ravel(), owner_grid.ravel()
        for step, pts in enumerate(per_step):
            cell = ((pts - origin) / voxel).astype(np.intp)
            idx = np.ravel_multi_index(cell.T, shape)
            new = flat[idx] < 0
            flat[idx[new]] = step
            flat_owner[idx[new]] = owner[new]
        first.append(f)
        link.append(owner_grid)
    return first, link, origin
