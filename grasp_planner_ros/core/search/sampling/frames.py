"""Grasp frames (paper 3.1): a position grid in the object's AABB x the SO(3) grid.

A grasp frame is the pose of the hand's grasp centre (the point nearest to all
finger workspaces, see workspace.grasp_centre; for power grasps, the point between the
thumb and the fingers, workspace.opposition_centre) in the object frame; the palm
(root link) pose follows from it. Frame i is position i // M with orientation
i % M (M orientations); after the grid's P x M frames come those drawn for the resting
poses (support_frames.py), each searched with its support's table only. Units: metres,
object frame.
"""
from __future__ import annotations

import numpy as np

from ...base.lazy import lazy_module
from .so3_grid import so3_grid

spatial = lazy_module('scipy.spatial')


def position_grid(lower: np.ndarray, upper: np.ndarray, count: int) -> np.ndarray:
    """About ``count`` cell centres of a regular grid in the box [lower, upper] (m).

    The step is the one whose grid count is closest to ``count`` (ties: more points);
    flat boxes get one layer along their thin axes.
    """
    if count <= 0:
        raise ValueError(f'position count must be positive, got {count}')
    ext = np.maximum(upper - lower, 1e-9)
    best, best_n = None, None
    for step in np.geomspace(ext.max() * 2, ext.max() / (4 * count), 400):
        n = np.maximum(1, np.ceil(ext / step - 1e-9)).astype(int)
        total = int(np.prod(n))
        if best is None or abs(total - count) < abs(int(np.prod(best_n)) - count):
            best, best_n = step, n
        if total > 4 * count:
            break
    n = best_n
    axes = [lower[i] + (np.arange(n[i]) + 0.5) * ext[i] / n[i] for i in range(3)]
    return np.stack(np.meshgrid(*axes, indexing='ij'), axis=-1).reshape(-1, 3)


class GraspFrames:
    """The sampled grasp frames.

    Positions (P,3) m and orientations (M,4) xyzw, then the supports' frames; the palm
    pose of frame i is available as a 4x4 matrix (object frame, m).
    """

    def __init__(self, lower: np.ndarray, upper: np.ndarray, positions: int,
                 orientations: int, grasp_centre: np.ndarray) -> None:
        self.positions = position_grid(np.asarray(lower), np.asarray(upper), positions)
        self.quaternions = so3_grid(orientations)
        self.rotations = spatial.transform.Rotation.from_quat(self.quaternions).as_matrix()
        self.grasp_centre = np.asarray(grasp_centre, dtype=float)
        self.grid_size = len(self.positions) * len(self.quaternions)
        self._support_poses: list[np.ndarray] = []
        self._support_of: list[int] = []
        self._group_of: list[int] = []  # the position (a group of frames) of each

    def add_support_frames(self, groups: list[list[np.ndarray]], support: int) -> None:
        """Append a support's frames: palm poses (4x4, object frame, m) by position."""
        for poses in groups:
            group = self._group_of[-1] + 1 if self._group_of else len(self.positions)
            self._support_poses += [np.asarray(p, dtype=float) for p in poses]
            self._support_of += [support] * len(poses)
            self._group_of += [group] * len(poses)

    def __len__(self) -> int:
        return self.grid_size + len(self._support_poses)

    def support_of(self, index: int) -> int | None:
        """Return the support whose table alone frame ``index`` is searched with, or None."""
        return None if index < self.grid_size else self._support_of[index - self.grid_size]

    def group_of(self, index: int) -> int:
        """Return the position of frame ``index`` (frames at one position share pools)."""
        if index < self.grid_size:
            return index // len(self.quaternions)
        return self._group_of[index - self.grid_size]

    def palm_pose(self, index: int) -> np.ndarray:
        """4x4 pose of the hand root link in the object frame for frame ``index``."""
        if index >= self.grid_size:
            return self._support_poses[index - self.grid_size].copy()
        m = len(self.quaternions)
        rot = self.rotations[index % m]
        out = np.eye(4)
        out[:3, :3] = rot
        out[:3, 3] = self.positions[index // m] - rot @ self.grasp_centre
        return out
