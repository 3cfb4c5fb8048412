"""Executable grasps: pre-grasp, squeeze and approach as the planner lists them."""
import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.hand.postures import SERVO_GAIN, SQUEEZE_FORCE
from grasp_planner_ros.core.search.planner import PlannerParams, plan

from ...conftest import SHIPPED_OBJECTS


def test_postures_open_and_press_each_contact_finger():
    result = plan('sah_right', SHIPPED_OBJECTS / 'mug.obj', 1.0,
                  PlannerParams(positions=20, orientations=40))
    hand = load_hand('sah_right')
    assert result.grasps
    for g in result.grasps[:10]:
        q = hand.configuration(g.joint_names, g.joint_positions)
        pre = hand.configuration(g.joint_names, g.pre_grasp_positions)
        tight = hand.configuration(g.joint_names, g.squeeze_positions)
        rot = Rotation.from_quat(g.palm_pose['orientation']).as_matrix()
        touching = {c.finger: c for c in g.contacts}
        for f in hand.fingers:
            if f.name not in touching:
                assert np.allclose(pre[f.cols], q[f.cols]) and np.allclose(tight[f.cols],
                                                                           q[f.cols])
                continue
            push = -(rot.T @ np.asarray(touching[f.name].normal))  # root frame
            here = hand.tip_position(q, f)
            assert (hand.tip_position(tight, f) - here) @ push > 0  # presses into the object
            assert (hand.tip_position(pre, f) - here) @ push < 0    # opens away from it
            assert np.all(pre[f.cols] >= f.lower - 1e-9) and np.all(pre[f.cols] <= f.upper
                                                                    + 1e-9)
            # The squeeze offset is the servo offset for the stated force: kp dq = J^T f.
            jac = hand.tip_jacobian(q, f)
            assert np.allclose(SERVO_GAIN * (tight[f.cols] - q[f.cols]),
                               jac.T @ push * SQUEEZE_FORCE, atol=1e-9)
        a = g.approach
        assert abs(np.linalg.norm(a['direction']) - 1) < 1e-9
        assert a['distance'] > a['min_distance'] > 0
        # Towards the contacts: the palm moves along the direction to reach the grasp.
        centroid = np.mean([c.position for c in g.contacts], axis=0)
        assert (centroid - np.asarray(g.palm_pose['position'])) @ a['direction'] > 0


def test_joint_margin_from_the_description_keeps_fingers_off_their_limits():
    """sah_right.yaml asks for a 10 % margin: every listed finger joint stays inside it."""
    hand = load_hand('sah_right')
    assert hand.desc.joint_margin == 0.1
    for margin, inside in ((None, True), (0.0, False)):
        result = plan('sah_right', SHIPPED_OBJECTS / 'mug.obj', 1.0,
                      PlannerParams(positions=20, orientations=40, joint_margin=margin))
        worst = 1.0
        for g in result.grasps:
            q = hand.configuration(g.joint_names, g.joint_positions)
            for f in hand.fingers:
                if f.name in {c.finger for c in g.contacts}:
                    span = f.upper - f.lower
                    worst = min(worst, float(np.min(np.minimum(q[f.cols] - f.lower,
                                                               f.upper - q[f.cols]) / span)))
        assert (worst >= 0.1 - 1e-9) == inside, (margin, worst)


def test_a_harder_squeeze_presses_harder_and_opens_no_further():
    """squeeze_force 10: the same grasps, the squeeze offset doubled, the pre-grasp kept."""
    params = PlannerParams(positions=20, orientations=40)
    base = plan('sah_right', SHIPPED_OBJECTS / 'mug.obj', 1.0, params)
    hard = plan('sah_right', SHIPPED_OBJECTS / 'mug.obj', 1.0,
                dataclasses.replace(params, squeeze_force=2 * SQUEEZE_FORCE))
    assert hard.stats['cache_key'] != base.stats['cache_key']
    assert len(hard.grasps) == len(base.grasps) > 0
    for a, b in zip(base.grasps, hard.grasps):
        assert a.joint_positions == b.joint_positions
        assert a.pre_grasp_positions == b.pre_grasp_positions
        q = np.array(a.joint_positions)
        np.testing.assert_allclose(np.array(b.squeeze_positions) - q,
                                   2 * (np.array(a.squeeze_positions) - q), atol=1e-12)
    assert any(x != y for x, y in zip(base.grasps[0].squeeze_positions,
                                      hard.grasps[0].squeeze_positions))
    for bad in (0.0, -1.0, 101.0, float('nan')):
        with pytest.raises(PlannerInputError, match='squeeze_force'):
            dataclasses.replace(params, squeeze_force=bad).validate()
