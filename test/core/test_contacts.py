"""Contact search (Algorithm 2): candidates from each workspace model, IK placements."""
import dataclasses

import numpy as np
import pytest

from grasp_planner_ros.core.errors import PlannerInputError
from grasp_planner_ros.core.hand import IK_TOLERANCE
from grasp_planner_ros.core.planner import PlannerParams, build_planner

from ..conftest import SHARED_OBJECTS

PARAMS = PlannerParams(positions=30, orientations=30)


@pytest.fixture(scope='module')
def planners(tmp_path_factory):
    cache = tmp_path_factory.mktemp('hand')
    horse = SHARED_OBJECTS / 'horse.off'
    return {model: build_planner('sah_right', horse, 1.0,
                                 dataclasses.replace(PARAMS, contact_model=model), cache)
            for model in ('reach', 'spheres')}


def _frames(planner, step=7):
    for i in range(0, len(planner.frames), step):
        pose = planner.frames.palm_pose(i)
        yield i, pose[:3, :3], pose[:3, 3]


def test_candidates_lie_in_their_model_and_come_best_aligned_first(planners):
    checked = 0
    for model, planner in planners.items():
        search = planner.search
        for _, rot, trans in _frames(planner):
            near = search.near_samples(rot, trans)
            for fi, finger in enumerate(planner.hand.fingers):
                ws = planner.workspaces[fi]
                samples, targets, seeds = search.candidates(fi, near[finger.tip_radius])
                assert len(samples) <= PARAMS.max_candidates
                if not len(samples):
                    continue
                checked += len(samples)
                smp = planner.obj.samples
                # Targets are the samples' fingertip centres, in the root frame.
                centres = smp.points[samples] + finger.tip_radius * smp.normals[samples]
                np.testing.assert_allclose(targets, (centres - trans) @ rot, atol=1e-12)
                if model == 'spheres':
                    d = np.linalg.norm(targets[:, None] - ws.centres[None], axis=2)
                    assert np.all((d <= ws.radii[None]).any(axis=1))
                else:
                    assert np.all(ws.reach.lookup(targets) == seeds)
                cos = np.einsum('ij,ij->i', ws.reach.axes[seeds],
                                -(smp.normals[samples] @ rot))
                assert np.all(cos >= search.min_cos - 1e-12)
                assert np.all(np.diff(cos) <= 1e-12)
    assert checked > 1000


def test_placements_reach_their_targets_on_the_pad(planners):
    planner = planners['reach']
    hand, search = planner.hand, planner.search
    normals = planner.obj.samples.normals
    reached = off_pad = 0
    for _, rot, trans in _frames(planner, 11):
        near = search.near_samples(rot, trans)
        for fi, finger in enumerate(hand.fingers):
            samples, targets, seeds = search.candidates(fi, near[finger.tip_radius])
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
