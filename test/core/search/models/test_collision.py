"""Hand collider: answers that do not depend on the tests run before them; links inside."""
import numpy as np
import pytest

from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.search.models._inside import EnclosedSpace
from grasp_planner_ros.core.search.planner import PlannerParams, build_planner


def test_a_frame_gets_the_same_grasp_whatever_ran_before(shared_objects, tmp_path):
    """pinocchio's GJK reused the last result as its next guess (collision._fresh_guesses).

    On the horse, frame 2638 (70 x 72 frames) found its grasp only when the search had
    started at frame 2478 or before: a test borderline at the solver's tolerance flipped
    with the history, so a worker's list depended on where its chunk began.
    """
    planner = build_planner(load_hand('sah_right'), shared_objects / 'horse.off', 1.0,
                            PlannerParams(positions=70, orientations=72), tmp_path)
    search, frames = planner.search, planner.frames

    def answer(start: int, frame: int = 2638):
        for i in range(start, frame):
            search.search(i, frames.palm_pose(i))
        found = search.search(frame, frames.palm_pose(frame))
        return None if found is None else (found.contacts, np.round(found.q, 9).tolist())

    alone = answer(2638)
    assert alone is not None
    assert answer(2478) == alone and answer(2479) == alone


def test_the_compiled_enclosed_space_test_agrees_with_the_object_model(shared_objects,
                                                                       tmp_path):
    """inside.cpp against ObjectModel.enclosed on the shapes' centres, moved in numpy."""
    planner = build_planner(load_hand('sah_right'), shared_objects / 'horse.off', 1.0,
                            PlannerParams(positions=6, orientations=12), tmp_path)
    collider, hand, obj = planner.collider, planner.hand, planner.obj
    data, shapes = collider._all_fingers
    grid = obj.interior
    inner = grid.origin + (np.argwhere(grid.values) + 0.5) * grid.voxel  # enclosed voxels
    rng = np.random.default_rng(5)
    answers = []
    for k in range(300):
        q = hand.rest_q + rng.uniform(-0.3, 0.3, len(hand.rest_q))
        collider.fingers_inside(np.eye(4), q)  # places the shapes in data (root frame)
        pose = np.eye(4)
        pose[:3, :3] = np.linalg.qr(rng.normal(size=(3, 3)))[0]
        # Every other trial puts a random shape's centre in a random enclosed voxel.
        shape = data.oMg[int(rng.choice(shapes))].translation
        target = inner[rng.integers(len(inner))] if k % 2 else obj.centre
        pose[:3, 3] = target + rng.normal(scale=0.004, size=3) - pose[:3, :3] @ shape
        collider.fingers_inside(pose, q)
        centres = np.array([data.oMg[g].translation for g in shapes.tolist()])
        expected = bool(obj.enclosed(centres @ pose[:3, :3].T + pose[:3, 3]).any())
        assert collider._inside(pose, data, shapes) == expected
        answers.append(expected)
    assert 0 < sum(answers) < len(answers)  # both answers seen
    with pytest.raises(IndexError, match='beyond the geometry data'):
        collider._interior.holds(data, np.array([10 ** 6]), np.eye(3), np.zeros(3))
    with pytest.raises(ValueError, match='disagree'):
        EnclosedSpace(np.zeros(8, dtype=np.uint8), np.array([2, 2, 3]), np.zeros(3), 0.01)
