"""Contact search (Algorithm 2): the compiled placements on the pad, the workspace models."""
from collections import Counter

import numpy as np
import pytest

from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.core.hand.kinematics import FingerBatch
from grasp_planner_ros.core.hand.model import IK_TOLERANCE
from grasp_planner_ros.core.quality.filters import force_axis, force_direction_ok
from grasp_planner_ros.core.search.contact_search._placer import FingerPlacer
from grasp_planner_ros.core.search.planner import PlannerParams

from ...conftest import frames_of


def _first_by_python(planner, fi, pose, pool, push):
    """The candidate loop in Python, from pinocchio's Python API: the first passing sample."""
    hand, search, collider = planner.hand, planner.search, planner.search.collider
    finger, rot = hand.fingers[fi], pose[:3, :3]
    score = pool.cos if push is None else pool.cos - pool.inverted @ push
    chosen = np.argsort(-score, kind='stable')[:planner.params.max_candidates]
    m = search.ws[fi].reach
    seeds = pool.seeds[chosen]
    steps = FingerBatch(hand, finger).step_matrices(m.jacobians[seeds])
    d = pool.targets[chosen] - m.points[seeds]
    stepped = np.clip(m.configs[seeds] + np.einsum('nki,ni->nk', steps, d), finger.lower,
                      finger.upper)
    for s, target, values in zip(pool.samples[chosen], pool.targets[chosen], stepped):
        trial = hand.with_finger(hand.rest_q, finger, values)
        if np.linalg.norm(hand.tip_position(trial, finger) - target) >= IK_TOLERANCE:
            values = hand.finger_ik(hand.rest_q, finger, target, values)
            if values is None:
                continue
            trial = hand.with_finger(hand.rest_q, finger, values)
        tip_rot = hand.link_poses(trial)[finger.tip_link][:3, :3]
        direction = tip_rot.T @ -(planner.obj.samples.normals[s] @ rot)
        if not finger.tip.contact_ok(direction) or collider.finger_collides(
                pose, trial, fi, [], inside=False):
            continue
        if force_direction_ok(rot @ force_axis(hand, trial, finger),
                              planner.obj.samples.normals[s], planner.params.force_angle_deg):
            return s
    return -1


def test_the_compiled_candidate_loop_places_the_tip_as_the_python_api_does(planners):
    """placer.cpp against the same loop in Python; its contacts checked on their own."""
    planner = planners['reach']
    hand, search = planner.hand, planner.search
    normals = planner.obj.samples.normals
    cases = agree = placed = 0
    for n, (i, rot, trans) in enumerate(frames_of(planner, 11)):
        pose = planner.frames.palm_pose(i)
        pools = search.finder.frame_pools([pose])
        for fi, finger in enumerate(hand.fingers):
            pool = pools.pool(0, fi)
            if not len(pool.samples):
                continue
            cases += 1
            push = None if n % 2 else search.fingers_push  # with and without a push
            expected = _first_by_python(planner, fi, pose, pool, push)
            found = search._first_contact(fi, pose, hand.rest_q, pool, push, [])
            agree += (-1 if found is None else found[1]) == expected
            if found is None:
                continue
            placed += 1
            q, s = found
            target = pool.targets[list(pool.samples).index(s)]
            assert np.linalg.norm(hand.tip_position(q, finger) - target) < IK_TOLERANCE
            tip_rot = hand.link_poses(q)[finger.tip_link][:3, :3]
            assert float(tip_rot.T @ -(normals[s] @ rot) @ finger.tip.axis) >= \
                finger.tip.cos_cap - 1e-9
            assert np.all(q >= hand.lower - 1e-12) and np.all(q <= hand.upper + 1e-12)
            assert not search.collider.finger_collides(pose, q, fi, [], inside=False)
            assert force_direction_ok(rot @ force_axis(hand, q, finger), normals[s],
                                      planner.params.force_angle_deg)
    # Float order (Eigen against numpy's BLAS) may flip a borderline case, rarely.
    assert placed > 50 and cases - agree <= max(1, cases // 100), (cases, agree, placed)


def test_the_compiled_order_puts_the_best_aligned_first(planners):
    planner = planners['reach']
    search = planner.search
    pools = [search.finder.frame_pools([planner.frames.palm_pose(i)]).pool(0, 0)
             for i in range(0, len(planner.frames), 5)]
    pool = max(pools, key=lambda p: len(p.cos))  # the biggest thumb pool
    push = search.fingers_push
    order = search._placers[0].order(pool.cos, pool.inverted, push, None)
    score = pool.cos - pool.inverted @ push
    assert len(order) == len(pool.cos) > 10
    assert np.all(np.diff(score[order]) <= 1e-12) and not np.all(np.diff(order) == 1)
    spheres = np.arange(len(pool.cos))[::-1]  # ties (all cosines equal) go to the lower index
    order = search._placers[0].order(np.zeros(len(pool.cos)), pool.inverted, None, spheres)
    assert order.tolist() == list(range(len(pool.cos)))[::-1]


def test_a_finger_without_contact_takes_its_first_free_posture_that_hits_nothing(planners):
    """placer.cpp's free postures against the collider's own test, posture by posture."""
    planner = planners['reach']
    hand, search, collider = planner.hand, planner.search, planner.search.collider
    taken = Counter()
    for i, rot, trans in frames_of(planner, 5):
        pose = planner.frames.palm_pose(i)
        for fi, finger in enumerate(hand.fingers):
            free = [hand.with_finger(hand.rest_q, finger, posture[finger.cols])
                    for posture in hand.free_postures]
            clear = [k for k, q in enumerate(free)
                     if not collider.finger_collides(pose, q, fi, [], inside=False)]
            found = search._free_posture(pose, hand.rest_q, fi, [])
            if not clear:
                assert found is None
                taken['none'] += 1
                continue
            np.testing.assert_array_equal(found, free[clear[0]])
            taken[clear[0]] += 1
    # Every outcome seen: the rest posture, a later one, none clear.
    assert taken[0] and taken['none'] and sum(v for k, v in taken.items() if k not in (0, 'none'))


def test_the_compiled_loop_refuses_arrays_that_do_not_fit(planners):
    planner = planners['reach']
    search, hand = planner.search, planner.hand
    placer = search._placers[1]
    data = search.collider.finger_query(planner.frames.palm_pose(0), 1, [])
    two = np.zeros(2, dtype=np.int64)
    with pytest.raises(ValueError, match='disagree'):
        placer.first(hand.rest_q, data, two, np.zeros((3, 3)), two, np.zeros((2, 3)),
                     np.zeros(2), None, None, np.eye(3))
    with pytest.raises(ValueError, match='out of range'):
        placer.first(hand.rest_q, data, two, np.zeros((2, 3)), two - 1, np.zeros((2, 3)),
                     np.zeros(2), None, None, np.eye(3))
    f = hand.fingers[1]
    with pytest.raises(ValueError, match='column is out of q'):
        m = search.ws[1].reach
        FingerPlacer(hand.model, search.collider.geometry, f.cols + float(hand.model.nq),
                     hand.mimic_table(), f.tip_frame, f.select, f.flex.astype(float),
                     f.closing, f.lower, f.upper, tip_radius=f.tip_radius, whole_cap=True,
                     cap_axis=np.ones(3), cos_cap=0.0, force_cos=0.0, tolerance=1e-3,
                     iterations=3, stall=0.9, damping=1e-6, touch_cos=0.9,
                     seed_values=m.configs, seed_points=m.points,
                     seed_steps=np.zeros((len(m.points), 9)), normals=planner.obj.samples.normals,
                     max_candidates=8, free_postures=np.zeros((1, 3)))


def test_reach_model_finds_more_grasps_than_the_sphere_model(planners):
    found = {model: sum(p.search.search(i, p.frames.palm_pose(i)) is not None
                        for i in range(0, len(p.frames), 3))
             for model, p in planners.items()}
    assert found['reach'] > found['spheres'] > 0


def test_unknown_contact_model_is_refused():
    with pytest.raises(PlannerInputError, match='contact_model'):
        PlannerParams(contact_model='voxels').validate()
