"""Selected grasps tried in physics before they are answered: drops out, picks kept.

Whether a grasp picked is read from MuJoCo's state after the check (the object's height),
not from the checker's outcome.
"""
import dataclasses

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from grasp_planner_ros.core.picking.pick_check import REJECTED, PickChecker, unchecked_reason
from grasp_planner_ros.core.selection.answers import Selection
from grasp_planner_ros.core.selection.environment import Environment, Obstacle


@pytest.fixture(scope='module')
def checker(sah_mug):
    return PickChecker(sah_mug.hand, sah_mug.mesh, sah_mug.selector.axis, 0.1, sah_mug.cache)


def _never_closing(sah_mug, chosen):
    """The same grasp with its grasp and squeeze postures the pre-grasp: it cannot lift."""
    g = chosen.grasp
    return dataclasses.replace(chosen, grasp=dataclasses.replace(
        g, joint_positions=list(g.pre_grasp_positions),
        squeeze_positions=list(g.pre_grasp_positions)))


def test_a_grasp_that_drops_is_left_out_and_one_that_picks_is_answered(sah_mug, checker):
    found = sah_mug.selector.select(sah_mug.rest, sah_mug.env, 2)
    good = found.grasps[0]
    bad = _never_closing(sah_mug, found.grasps[1])
    selection = Selection([bad, good], found.rejected.copy(), found.examined)
    checked, outcomes = checker.check(selection, sah_mug.rest, sah_mug.env, 1)
    assert [s.rank for s in checked.grasps] == [good.rank] and checked.grasps[0].pick_checked
    assert checked.rejected[REJECTED] == 1 and len(outcomes) == 2
    scene = checker.scene  # its state is the last execution's: the good grasp's, lifted
    assert scene.data.xpos[scene.object_body][2] - sah_mug.rest[2, 3] > 0.08
    assert not found.grasps[1].pick_checked  # the selection's own grasps are not marked
    again, _ = checker.check(Selection([bad]), sah_mug.rest, sah_mug.env, 1)
    assert again.grasps == [] and again.rejected[REJECTED] == 1
    assert abs(scene.data.xpos[scene.object_body][2] - sah_mug.rest[2, 3]) < 0.005


def test_the_check_runs_on_a_raised_tilted_table(sah_mug, checker):
    """The table 0.3 m up and tilted 10 degrees: the scene is turned level, the pick holds."""
    tilt = np.eye(4)
    tilt[:3, :3] = Rotation.from_euler('x', 10, degrees=True).as_matrix()
    tilt[:3, 3] = (0.2, -0.1, 0.3)
    normal = tilt[:3, 2]
    env = Environment([Obstacle('plane', (*normal, float(normal @ tilt[:3, 3])))])
    found = sah_mug.selector.select(sah_mug.rest, sah_mug.env, 1)
    moved = dataclasses.replace(found.grasps[0], palm_pose=tilt @ found.grasps[0].palm_pose)
    checked, outcomes = checker.check(Selection([moved]), tilt @ sah_mug.rest, env, 1)
    assert len(checked.grasps) == 1 and outcomes[0].success


def test_an_object_resting_on_something_else_is_not_checked(sah_mug, checker):
    """The mug 3 cm above the table (as if on a neighbour): alone it would fall, so the
    grasps are answered unchecked, none executed."""
    leaning = sah_mug.rest.copy()
    leaning[2, 3] += 0.03
    found = sah_mug.selector.select(sah_mug.rest, sah_mug.env, 2)
    bad = _never_closing(sah_mug, found.grasps[0])
    checked, outcomes = checker.check(Selection([bad, found.grasps[1]]), leaning,
                                      sah_mug.env, 1)
    assert outcomes == [], outcomes
    assert [s.rank for s in checked.grasps] == [bad.rank]
    assert not checked.grasps[0].pick_checked and not checked.rejected[REJECTED]
    assert checker.rests_alone(sah_mug.rest)


def test_answers_without_an_upward_plane_are_not_checked_and_say_why():
    assert unchecked_reason(Environment([])) == 'not pick-checked: no support plane'
    down = Environment([Obstacle('plane', (0.0, 0.0, -1.0, 0.0))])
    assert 'does not face up' in unchecked_reason(down)
    assert unchecked_reason(Environment([Obstacle('plane', (0.0, 0.1, 1.0, 0.2))])) == ''
