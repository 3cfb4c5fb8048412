"""Sweep contacts end to end: one-motor hands, the contacts option, the independent checker."""
from __future__ import annotations

import dataclasses

import pytest

from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.lists.grasp_list import PALM_FINGER
from grasp_planner_ros.core.objects.model import load_mesh
from grasp_planner_ros.core.search.planner import PlannerParams, plan

from ....conftest import SHIPPED_OBJECTS
from ....grasp_checker import GraspChecker

MUG = SHIPPED_OBJECTS / 'mug.obj'
PARAMS = PlannerParams(positions=8, orientations=72)


@pytest.fixture(scope='module')
def ability(shared_cache):
    return {mode: plan('ability_right', MUG, 1.0, dataclasses.replace(PARAMS, contacts=mode),
                       cache_dir=shared_cache, cache_lists=False)
            for mode in ('auto', 'tips')}


def test_one_motor_fingers_touch_where_they_first_meet_the_object(ability):
    """The best grasps pass the independent checker; contacts lie on the links they name.

    (test_published_hands.py checks every grasp of a longer Ability list.)
    """
    result = ability['auto']
    hand = load_hand('ability_right')
    chain = {f.name: set(f.links) for f in hand.fingers}
    # A power grasp's palm contact lies on a link no finger moves.
    chain['palm'] = set(hand.urdf.shapes) - set().union(*chain.values())
    assert len(result.grasps) >= 6
    assert {f['contacts'] for f in result.hand['fingers']} == {'sweep'}
    checker = GraspChecker(result, load_mesh(MUG, 1.0))
    for g in result.grasps:
        if g.rank < 5:
            assert checker.problems(g) == [], g.rank
        assert all(c.link in chain[c.finger] for c in g.contacts)
        assert any(c.finger == 'thumb' for c in g.contacts) and len(g.contacts) >= 3
    assert any(c.finger == 'palm' for g in result.grasps for c in g.contacts)
    assert checker.order_problems() == []
    # More grasps than placing each tip by IK (the paper's search) finds here.
    assert len(result.grasps) > len(ability['tips'].grasps)


def test_the_checker_refuses_a_contact_named_on_the_wrong_link(ability):
    result = ability['auto']
    checker = GraspChecker(result, load_mesh(MUG, 1.0))
    g = result.grasps[0]
    other = next(c.link for c in g.contacts if c.finger != 'thumb')
    moved = dataclasses.replace(g, contacts=[dataclasses.replace(c, link=other)
                                             if c.finger == 'thumb' else c for c in g.contacts])
    assert any('off the collision geometry of' in p for p in checker.problems(moved))


def test_squeeze_closes_each_sweeping_finger_further(ability):
    """The squeeze posture presses on: every contact finger moves on along its closing."""
    hand = load_hand('ability_right')
    for g in ability['auto'].grasps[:5]:
        q = dict(zip(g.joint_names, g.joint_positions))
        tight = dict(zip(g.joint_names, g.squeeze_positions))
        for c in g.contacts:
            if c.finger == PALM_FINGER:
                continue  # a power grasp's palm contact: no joint to close
            f = next(f for f in hand.fingers if f.name == c.finger)
            i = int(f.flex[0])
            joint = f.joints[i]
            assert (tight[joint] - q[joint]) * f.closing[i] > 0, (g.rank, joint)


def test_tips_mode_places_tips_only(ability):
    result = ability['tips']
    hand = load_hand('ability_right')
    pads = {f.name: f.pad_link for f in hand.fingers}
    assert {f['contacts'] for f in result.hand['fingers']} == {'tip'}
    assert all(c.link == pads[c.finger] for g in result.grasps for c in g.contacts)


def test_a_bad_contacts_option_is_named():
    with pytest.raises(PlannerInputError, match='contacts: must be one of auto, tips, links'):
        plan('ability_right', MUG, 1.0, dataclasses.replace(PARAMS, contacts='palms'))
