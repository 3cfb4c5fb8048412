"""Force-direction filter: the axis is the closing direction; thresholds reject/keep."""
import numpy as np

from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.quality.filters import (CREASE_SHARE, clear_of_sharp_edges, force_axis,
                                                    force_direction_ok)


def test_axis_is_largest_singular_direction_along_closing_motion():
    hand = load_hand('sah_right')
    f = hand.fingers[1]
    q = hand.with_finger(hand.rest_q, f, np.array([0.0, 0.5, 0.5]))
    axis = force_axis(hand, q, f)
    step = hand.with_finger(q, f, np.array([0.0, 0.5, 0.5]) + np.array([0, 1e-4, 1e-4]))
    closing = hand.tip_position(step, f) - hand.tip_position(q, f)
    cos = axis @ closing / np.linalg.norm(closing)
    assert cos > np.cos(np.radians(30))
    jac = hand.tip_jacobian(q, f)[:, f.flex]
    assert abs(np.linalg.norm(axis) - 1) < 1e-9
    # Largest force-ellipsoid direction: no unit direction does better (2000 of them).
    dirs = np.random.default_rng(0).normal(size=(2000, 3))
    dirs /= np.linalg.norm(dirs, axis=1, keepdims=True)
    best = np.linalg.norm(jac.T @ axis)
    assert np.all(np.linalg.norm(dirs @ jac, axis=1) <= best + 1e-12)
    assert best > 1.01 * np.linalg.norm(jac.T @ np.linalg.svd(jac)[0][:, 1])  # strictly


def test_force_direction_threshold():
    axis = np.array([0.0, 0.0, -1.0])
    assert force_direction_ok(axis, np.array([0.0, 0.0, 1.0]), 60)
    tilted = np.array([np.sin(np.radians(59)), 0.0, np.cos(np.radians(59))])
    assert force_direction_ok(axis, tilted, 60)
    tilted = np.array([np.sin(np.radians(61)), 0.0, np.cos(np.radians(61))])
    assert not force_direction_ok(axis, tilted, 60)
    assert not force_direction_ok(axis, np.array([0.0, 0.0, -1.0]), 60)


def test_sharp_edge_distance_is_halved_on_flat_patches_only():
    d = np.array([0.02, 0.010, 0.010, 0.005, 0.005])
    flat = np.array([False, False, True, True, False])
    assert CREASE_SHARE == 0.5
    assert clear_of_sharp_edges(d, flat, 0.013).tolist() == [True, False, True, False, False]
