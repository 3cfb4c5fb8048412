"""Grasp frames drawn for a resting pose: the hand over the object, above its table.

The box grid's frames (frames.py) are drawn for the free-floating object, and on a
table most of them put the palm or a finger below the table's plane; a low object (a
plate, a bar lying flat) keeps almost none. For each probable support (objects/supports.py)
on which the object is low (has_frames), these frames put the hand's grasp centre at
half and three quarters of the object's height above the table, over a cross of spots
on its footprint, and point the approach axis down at it: straight down and tilted 20
and 35 degrees towards the four sides of the footprint, each at rolls about the approach
axis measured from the footprint's long axis (so the pinches across the short side and
along the long one are drawn exactly). The heights and tilts are those that gave grasps
on the most low resting poses of the generated tuning shapes (docs/method.md). The
planner searches them with that support's table only.
Units: metres, object frame.
"""
from __future__ import annotations

import numpy as np

from ...base.lazy import lazy_module
from ...objects.supports import Support

spatial = lazy_module('scipy.spatial')

MIN_PROBABILITY = 0.02  # a resting pose less likely gets no frames of its own
MAX_HEIGHT = 0.08  # m: a higher object keeps box-grid frames clear of its table
TILTS_DEG = (0.0, 20.0, 35.0)  # the approach axis from the table's normal (downwards)
SIDES = 4  # tilt azimuths: towards either end of the footprint's two axes
ROLLS = 12  # about the approach axis, over the full turn (fewer for a coarse grid: rolls)
MIN_ROLLS = 4  # the two pinches along the footprint's axes, either way round
# The grasp centre over the footprint: (share of its long, of its short extent), a cross
# through its middle; at these shares of the object's height above the table.
SPOTS = ((0.5, 0.5), (0.3, 0.5), (0.7, 0.5), (0.5, 0.3), (0.5, 0.7))
HEIGHT_SHARES = (0.5, 0.75)


def footprint_axes(vertices: np.ndarray, up: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Return the footprint's long and short axes (unit, perpendicular to ``up``).

    The principal axes of the vertices (N,3; m) projected on the table's plane.
    """
    seed = np.eye(3)[int(np.argmin(np.abs(up)))]
    a = seed - (seed @ up) * up
    a /= np.linalg.norm(a)
    b = np.cross(up, a)
    flat = np.column_stack([vertices @ a, vertices @ b])
    _, vecs = np.linalg.eigh(np.cov((flat - flat.mean(axis=0)).T))
    long = vecs[0, 1] * a + vecs[1, 1] * b  # the largest eigenvalue's vector
    return long, np.cross(up, long)


def _basis(first: np.ndarray, hint: np.ndarray) -> np.ndarray:
    """Return the rotation of columns ``first`` (unit), ``hint`` normal to it, their cross."""
    second = hint - (hint @ first) * first
    if np.linalg.norm(second) < 1e-6:
        second = np.cross(first, np.eye(3)[int(np.argmin(np.abs(first)))])
    second /= np.linalg.norm(second)
    return np.column_stack([first, second, np.cross(first, second)])


def rolls(grid_frames: int) -> int:
    """Return the rolls per direction for a box grid of ``grid_frames`` frames.

    ROLLS, or fewer (down to MIN_ROLLS) so that a support gets at most half as many
    frames as the box grid: a list planned coarsely stays coarse (60 x 60 frames and
    more keep every roll).
    """
    per_roll = len(SPOTS) * len(HEIGHT_SHARES) * (1 + SIDES * (len(TILTS_DEG) - 1))
    return max(MIN_ROLLS, min(ROLLS, grid_frames // (2 * per_roll)))


def approach_rotations(axis: np.ndarray, up: np.ndarray, long: np.ndarray,
                       roll_count: int = ROLLS) -> np.ndarray:
    """Return the hand orientations (K,3,3) of a support: root frame to object frame.

    ``axis``: the hand's approach axis (unit, root frame); each rotation turns it to one
    of the downward directions (TILTS_DEG, SIDES) and the root frame's first axis
    perpendicular to it to the footprint's ``long`` axis rolled by one of ``roll_count``
    equal steps.
    """
    hand = _basis(axis, np.eye(3)[int(np.argmin(np.abs(axis)))])
    short = np.cross(up, long)
    out = []
    for tilt in np.radians(TILTS_DEG):
        sides = [0.0] if tilt == 0.0 else np.arange(SIDES) * 2 * np.pi / SIDES
        for side in sides:
            d = -np.cos(tilt) * up + np.sin(tilt) * (np.cos(side) * long + np.sin(side) * short)
            base = _basis(d, long) @ hand.T
            for roll in np.arange(roll_count) * 2 * np.pi / roll_count:
                out.append(spatial.transform.Rotation.from_rotvec(roll * d).as_matrix() @ base)
    return np.array(out)


def support_positions(vertices: np.ndarray, support: Support, long: np.ndarray) -> np.ndarray:
    """Return the grasp centre's positions (K,3; m): SPOTS at each of HEIGHT_SHARES."""
    up = support.up
    short = np.cross(up, long)
    height = float(np.max(support.heights(vertices)))
    along, across = vertices @ long, vertices @ short
    out = []
    for share in HEIGHT_SHARES:
        for s_long, s_short in SPOTS:
            a = along.min() + s_long * np.ptp(along)
            b = across.min() + s_short * np.ptp(across)
            out.append(a * long + b * short + (support.height + share * height) * up)
    return np.array(out)


def has_frames(vertices: np.ndarray, support: Support) -> bool:
    """Whether the support gets frames of its own: probable, and the object low on it."""
    return (support.probability >= MIN_PROBABILITY
            and float(np.max(support.heights(vertices))) <= MAX_HEIGHT)


def support_frames(vertices: np.ndarray, support: Support, axis: np.ndarray,
                   centre: np.ndarray, roll_count: int = ROLLS) -> list[list[np.ndarray]]:
    """Return the palm poses (4x4, object frame, m) of a support's frames, by position.

    ``vertices``: the object's (N,3; m); ``axis``: the hand's approach axis (unit, root
    frame); ``centre``: the point of the hand put on each position (m, root frame);
    ``roll_count``: rolls per direction (rolls).
    """
    long, _ = footprint_axes(vertices, support.up)
    rotations = approach_rotations(axis, support.up, long, roll_count)
    out = []
    for p in support_positions(vertices, support, long):
        poses = []
        for rot in rotations:
            pose = np.eye(4)
            pose[:3, :3] = rot
            pose[:3, 3] = p - rot @ centre
            poses.append(pose)
        out.append(poses)
    return out
