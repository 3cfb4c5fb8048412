"""Hand collider: answers that do not depend on the tests run before them."""
import numpy as np

from grasp_planner_ros.core.hand.model import load_hand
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
