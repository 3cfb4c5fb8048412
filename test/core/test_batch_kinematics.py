"""Batch kinematics: every position and Jacobian equals pinocchio's, for both hands."""
import numpy as np
import pytest

from grasp_planner_ros.core.batch_kinematics import FingerBatch
from grasp_planner_ros.core.filters import force_axes, force_axis
from grasp_planner_ros.core.hand import load_hand


@pytest.mark.parametrize('name', ['sah_right', 'tri_finger'])
def test_positions_and_jacobians_match_pinocchio(name):
    hand = load_hand(name)
    rng = np.random.default_rng(5)
    for finger in hand.fingers:
        batch = FingerBatch(hand, finger)
        values = finger.lower + rng.random((40, len(finger.cols))) * (finger.upper - finger.lower)
        tips = batch.tip_positions(values)
        jacs = batch.tip_jacobians(values)
        axes = force_axes(jacs, finger)
        for v, tip, jac, axis in zip(values, tips, jacs, axes):
            q = hand.with_finger(hand.rest_q, finger, v)
            np.testing.assert_allclose(tip, hand.tip_position(q, finger), atol=1e-12)
            np.testing.assert_allclose(jac, hand.tip_jacobian(q, finger), atol=1e-12)
            np.testing.assert_allclose(axis, force_axis(hand, q, finger), atol=1e-9)


def test_configurations_keep_rest_and_follow_mimics():
    hand = load_hand('sah_right')
    finger = hand.fingers[1]
    values = np.array([[0.1, 0.2, 0.3], [0.0, 0.5, 0.9]])
    q = FingerBatch(hand, finger).configurations(values)
    for row, v in zip(q, values):
        np.testing.assert_array_equal(row, hand.with_finger(hand.rest_q, finger, v))
