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
    points = np.atleast_2d(points)
    if len(points) <= _FEW:
        return _few_values(grid, origin, voxel, points)
    return grid.ravel()[voxel_index(grid.shape, origin, voxel, points)]


def voxel_index(shape: tuple[int, ...], origin: np.ndarray, voxel: float, points: np.ndarray
                ) -> np.ndarray:
    """Flat indices (N,) into C-ordered grids of ``shape`` of the cells holding points (N,3).

    voxel_values' cells (clamped onto the border), for looking up several grids that
    share one placement (a sweep's columns) with one index.
    """
    cell = ((points - origin) * (1.0 / voxel)).astype(np.intp)
    np.maximum(cell, 0, out=cell)
    np.minimum(cell, np.array(shape) - 1, out=cell)
    _, ny, nz = shape
    return (cell[:, 0] * ny + cell[:, 1]) * nz + cell[:, 2]


_FEW = 24  # up to this many points, plain Python beats numpy's per-call overhead


def _few_values(grid: np.ndarray, origin: np.ndarray, voxel: float, points: np.ndarray
                ) -> np.ndarray:
    """voxel_values for a few points (a link's shapes), the same arithmetic in plain Python."""
    inv = 1.0 / voxel
    ox, oy, oz = np.asarray(origin, dtype=float).tolist()
    nx, ny, nz = grid.shape
    flat = grid.ravel()
    out = []
    for x, y, z in points.tolist():
        i = min(max(int((x - ox) * inv), 0), nx - 1)
        j = min(max(int((y - oy) * inv), 0), ny - 1)
        k = min(max(int((z - oz) * inv), 0), nz - 1)
        out.append(flat[(i * ny + j) * nz + k])
    return np.array(out, dtype=grid.dtype)


class CoveringGrid:
    """A voxel grid grown to hold a box, so that look-ups of points in it need no clamping.

    Made from a C-ordered 3-D ``grid`` (edge ``voxel`` m from ``origin``), the new cells
    set to ``fill``; ``lo`` and ``hi`` (3,; m, the grid's frame) are the box's corners.
    The contact search looks up millions of points a frame position (in C++:
    contact_search/candidates.cpp): the cell of a point p in the box is
    ``(p - origin) * (1 / voxel)`` truncated, at ``values[x * strides[0] + y * strides[1]
    + z]``; clamping them onto the border cells would cost as much as the look-up.
    """

    def __init__(self, grid: np.ndarray, origin: np.ndarray, voxel: float, lo: np.ndarray,
                 hi: np.ndarray, fill: int | bool) -> None:
        shape = np.array(grid.shape)
        first = np.minimum(np.floor((np.asarray(lo) - origin) / voxel).astype(int) - 2, 0)
        last = np.maximum(np.ceil((np.asarray(hi) - origin) / voxel).astype(int) + 2, shape)
        grown = np.full(tuple(last - first), fill, dtype=grid.dtype)
        a = -first
        grown[a[0]:a[0] + shape[0], a[1]:a[1] + shape[1], a[2]:a[2] + shape[2]] = grid
        self.values = grown.ravel()
        self.origin = np.asarray(origin, dtype=float) + first * voxel
        self.voxel = float(voxel)
        self.strides = (grown.shape[1] * grown.shape[2], grown.shape[2])
