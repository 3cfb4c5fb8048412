"""Poses of a grasp list's entries as matrices (kept apart: the list format needs no numpy)."""
from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from .grasp_list import Grasp


def grasp_palm_pose(grasp: Grasp) -> np.ndarray:
    """4x4 palm pose of a grasp of a list (object frame; the quaternion is normalised)."""
    m = np.eye(4)
    m[:3, :3] = Rotation.from_quat(grasp.palm_pose['orientation']).as_matrix()
    m[:3, 3] = grasp.palm_pose['position']
    return m
