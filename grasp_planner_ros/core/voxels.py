"""Look-ups in voxel grids: the reach maps, the sphere-set maps, the object's enclosed space."""
from __future__ import annotations

import numpy as np


def voxel_values(grid: np.ndarray, origin: np.ndarray, voxel: float, points: np.ndarray
                 ) -> np.ndarray:
    """Values (grid's dtype) of a C-ordered 3-D grid (edge ``voxel`` m from ``origin``) at points.

    Points are clamped onto the border cells (truncation, not floor: cells just below
    zero land on the border too), so a grid whose border cells hold "nothing" answers
    "nothing" for every point outside it.
    """
    cell = ((np.atleast_2d(points) - origin) * (1.0 / voxel)).astype(np.intp)
    np.maximum(cell, 0, out=cell)
    np.minimum(cell, np.array(grid.shape) - 1, out=cell)
    _, ny, nz = grid.shape
    return grid.ravel()[(cell[:, 0] * ny + cell[:, 1]) * nz + cell[:, 2]]
