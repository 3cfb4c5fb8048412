"""Batch kinematics: every position and Jacobian equals pinocchio's, for both hands."""
import numpy as np
import pytest

from grasp_planner_ros.core.hand.kinematics import FingerBatch
from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.quality.filters import force_axes, force_axis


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


@pytest.mark.parametrize('name', ['allegro_right', 'ability_right'])
def test_force_axis_of_one_placement_matches_the_batch_svd(name):
    """Three flexion joints (Allegro) and one (Ability): force_axis agrees with force_axes."""
    hand = load_hand(name)
    rng = np.random.default_rng(8)
    for finger in hand.fingers:
        values = finger.lower + rng.random((25, len(finger.cols))) * (finger.upper - finger.lower)
        jacs = FingerBatch(hand, finger).tip_jacobians(values)
        for v, axis in zip(values, force_axes(jacs, finger)):
            q = hand.with_finger(hand.rest_q, finger, v)
            np.testing.assert_allclose(force_axis(hand, q, finger), axis, atol=1e-9)


def test_step_matrices_give_the_damped_least_squares_step():
    hand = load_hand('sah_right')
    finger = hand.fingers[2]
    batch = FingerBatch(hand, finger)
    rng = np.random.default_rng(2)
    values = 0.3 * (finger.lower + finger.upper) + 0.1 * rng.random((30, len(finger.cols)))
    points, jacs = batch.tip_positions(values), batch.tip_jacobians(values)
    targets = points + rng.normal(scale=0.002, size=points.shape)  # a few mm away
    steps = batch.step_matrices(jacs)
    stepped = np.clip(values + np.einsum('nki,ni->nk', steps, targets - points), finger.lower,
                      finger.upper)
    for v, jac, p, t, s in zip(values, jacs, points, targets, stepped):
        dual = np.linalg.solve(jac @ jac.T + 1e-6 * np.eye(3), t - p)
        np.testing.assert_allclose(s, np.clip(v + jac.T @ dual, finger.lower, finger.upper),
                                   atol=1e-12)
    # From 2 mm the linear step lands within a fraction of a millimetre of the target.
    miss = np.linalg.norm(batch.tip_positions(stepped) - targets, axis=1)
    assert np.median(miss) < 3e-4
