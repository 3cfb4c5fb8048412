"""Point clouds from files: x, y, z (m) of PLY, PCD and .npy files as an (N,3) array.

PLY (ASCII or binary) through trimesh, PCD (ascii, binary and binary_compressed) through
pypcd4, .npy (an N x 3 array of numbers) through numpy: the formats a depth camera's
driver or PCL writes. Rows with a NaN or infinite coordinate are dropped (organised
clouds mark missing depth so). Every problem raises PlannerInputError naming the file.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .errors import PlannerInputError

SUFFIXES = ('.ply', '.pcd', '.npy')


def read_points(path: str | Path) -> np.ndarray:
    """Return the finite points (N,3 float64, the file's frame and units) of a cloud file."""
    path = Path(path)
    where = str(path)
    suffix = path.suffix.lower()
    if suffix not in SUFFIXES:
        raise PlannerInputError(where, f'unknown point cloud format {path.suffix!r} '
                                f'(expected {", ".join(SUFFIXES)})')
    if not path.is_file():
        raise PlannerInputError(where, 'no such file')
    try:
        if suffix == '.npy':
            points = np.load(path, allow_pickle=False)
        elif suffix == '.pcd':
            from pypcd4 import PointCloud
            cloud = PointCloud.from_path(path)
            missing = [n for n in 'xyz' if n not in cloud.fields]
            if missing:
                raise PlannerInputError(where, f'no {", ".join(missing)} field (has '
                                        f'{", ".join(cloud.fields)})')
            points = cloud.numpy(('x', 'y', 'z'))
        else:
            import trimesh
            loaded = trimesh.load(path, force=None, process=False)
            points = getattr(loaded, 'vertices', None)
            if points is None:
                raise PlannerInputError(where, 'holds no vertices')
    except PlannerInputError:
        raise
    except Exception as exc:  # each reader has its own exceptions for a damaged file
        first = (str(exc).splitlines() or [''])[0]
        raise PlannerInputError(where, f'cannot read it as {suffix[1:].upper()}: '
                                f'{type(exc).__name__}: {first}') from None
    points = np.asarray(points)
    if points.ndim != 2 or points.shape[1] != 3 or not np.issubdtype(points.dtype, np.number):
        raise PlannerInputError(where, f'expected N x 3 numbers, got shape {points.shape} of '
                                f'{points.dtype}')
    points = points.astype(float)
    kept = points[np.all(np.isfinite(points), axis=1)]
    if not len(kept):
        raise PlannerInputError(where, f'no finite point (of {len(points)})')
    return kept
