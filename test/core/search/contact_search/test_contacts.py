"""Contact search (Algorithm 2): IK placements on the pad, the two workspace models."""
import numpy as np
import pytest

from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.core.hand.model import IK_TOLERANCE
from grasp_planner_ros.core.search.planner import PlannerParams

from ...conftest import frames_of


def test_placements_reach_their_targets_on_the_pad(planners):
    planner = planners['reach']
    hand, search = planner.hand, planner.search
    normals = planner.obj.samples.normals
    reached = off_pad = 0
    for i, rot, trans in frames_of(planner, 11):
        pools = search.finder.frame_pools([planner.frames.palm_pose(i)])
        for fi, finger in enumerate(hand.fingers):
            samples, targets, seeds = search.finder.ordered(pools.pool(0, fi))
            for s, target, q in zip(samples, targets, search.placements(
                    fi, hand.rest_q, targets, seeds, samples, rot)):
                # Independent of the batch kinematics: pinocchio's own frame placements.
                values = hand.finger_ik(hand.rest_q, finger, target, hand.rest_q[finger.cols])
                if q is None:
                    off_pad += values is not None
                    continue
                reached += 1
                assert np.linalg.norm(hand.tip_position(q, finger) - target) < IK_TOLERANCE
                tip_rot = hand.link_poses(q)[finger.tip_link][:3, :3]
                direction = tip_rot.T @ -(normals[s] @ rot)
                assert float(direction @ finger.tip.axis) >= finger.tip.cos_cap - 1e-9
                assert np.all(q >= hand.lower - 1e-12) and np.all(q <= hand.upper + 1e-12)
    assert reached > 100 and off_pad > 0, (reached, off_pad)


def test_reach_model_finds_more_grasps_than_the_sphere_model(planners):
    found = {model: sum(p.search.search(i, p.frames.palm_pose(i)) is not None
                        for i in range(0, len(p.frames), 3))
             for model, p in planners.items()}
    assert found['reach'] > found['spheres'] > 0


def test_unknown_contact_model_is_refused():
    with pytest.raises(PlannerInputError, match='contact_model'):
        PlannerParams(contact_model='voxels').validate()
