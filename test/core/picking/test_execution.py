"""One grasp executed: a selected grasp lifts the mug; open hands, bad approaches fail.

What the object did is read from MuJoCo's state directly, not from the outcome.
"""
import numpy as np
import pytest

from grasp_planner_ros.core.picking.execution import execute
from grasp_planner_ros.core.picking.trials import grasp_postures


def _first(sah_mug):
    chosen = sah_mug.selector.select(sah_mug.rest, sah_mug.env, 1).grasps[0]
    return chosen, grasp_postures(sah_mug.hand, chosen.grasp)


def _hand_object_contacts(scene) -> int:
    d = scene.data
    return sum(1 for c in d.contact[:d.ncon]
               if {int(c.geom1), int(c.geom2)} & scene.object_geoms
               and {int(c.geom1), int(c.geom2)} & scene.hand_geoms)


def test_the_first_selected_grasp_lifts_the_mug(sah_mug):
    chosen, (q, q_open, q_squeeze) = _first(sah_mug)
    scene = sah_mug.scene
    z0 = sah_mug.rest[2, 3]
    outcome = execute(scene, sah_mug.rest, chosen.palm_pose, sah_mug.selector.axis, 0.1,
                      q_open, q, q_squeeze)
    assert outcome.success, outcome
    assert scene.data.xpos[scene.object_body][2] - z0 > 0.08
    assert _hand_object_contacts(scene) >= 3
    palm = scene.data.xpos[scene.palm_body]
    assert abs(palm[2] - (chosen.palm_pose[2, 3] + 0.1)) < 0.01  # the wrist rose 10 cm


def test_a_hand_that_never_closes_leaves_the_mug_on_the_table(sah_mug):
    chosen, (q, q_open, q_squeeze) = _first(sah_mug)
    scene = sah_mug.scene
    outcome = execute(scene, sah_mug.rest, chosen.palm_pose, sah_mug.selector.axis, 0.1,
                      q_open, q_open, q_open)
    assert not outcome.success and outcome.failure == 'lift'
    assert abs(scene.data.xpos[scene.object_body][2] - sah_mug.rest[2, 3]) < 0.005


def test_an_approach_through_the_mug_is_caught(sah_mug):
    """A side grasp's palm driven on along its approach until its origin meets the mug's
    centre: the hand runs into the mug."""
    axis = sah_mug.selector.axis
    chosen = next(s for s in sah_mug.selector.select(sah_mug.rest, sah_mug.env, 20).grasps
                  if abs((s.palm_pose[:3, :3] @ axis)[2]) < 0.2)
    q, q_open, q_squeeze = grasp_postures(sah_mug.hand, chosen.grasp)
    scene = sah_mug.scene
    deep = chosen.palm_pose.copy()
    along = deep[:3, :3] @ axis
    deep[:3, 3] += along * ((sah_mug.rest[:3, 3] - deep[:3, 3]) @ along)
    outcome = execute(scene, sah_mug.rest, deep, sah_mug.selector.axis, 0.1,
                      q_open, q, q_squeeze)
    moved = np.linalg.norm(scene.data.xpos[scene.object_body] - sah_mug.rest[:3, 3])
    assert outcome.failure == 'approach' and moved > 0.01


def test_a_hand_driven_into_the_table_is_caught(sah_mug):
    chosen, (q, q_open, q_squeeze) = _first(sah_mug)
    scene = sah_mug.scene
    low = chosen.palm_pose.copy()
    low[2, 3] -= chosen.palm_pose[2, 3] + 0.02  # the palm 2 cm below the table top
    outcome = execute(scene, sah_mug.rest, low, sah_mug.selector.axis, 0.1,
                      q_open, q, q_squeeze)
    d = scene.data
    table_hits = [c for c in d.contact[:d.ncon]
                  if {int(c.geom1), int(c.geom2)} & scene.table_geoms
                  and {int(c.geom1), int(c.geom2)} & scene.hand_geoms and c.dist < -0.002]
    assert outcome.failure == 'table' and table_hits


def test_slip_and_turn_are_measured_from_the_closed_grasp_to_the_end_of_the_hold(sah_mug):
    """The outcome's slip and turn: the object's motion in the palm frame from the end of
    the closing to the end of the hold (read here from MuJoCo at each phase); the hold
    alone is reported beside them."""
    from scipy.spatial.transform import Rotation
    chosen, (q, q_open, q_squeeze) = _first(sah_mug)
    scene = sah_mug.scene
    seen = {}

    def in_palm(name, s):
        d = s.data
        palm, body = np.eye(4), np.eye(4)
        palm[:3, :3], palm[:3, 3] = d.xmat[s.palm_body].reshape(3, 3), d.xpos[s.palm_body]
        body[:3, :3], body[:3, 3] = d.xmat[s.object_body].reshape(3, 3), d.xpos[s.object_body]
        seen[name] = np.linalg.inv(palm) @ body

    outcome = execute(scene, sah_mug.rest, chosen.palm_pose, sah_mug.selector.axis, 0.1,
                      q_open, q, q_squeeze, in_palm)
    assert outcome.success, outcome

    def motion(a, b):
        turn = Rotation.from_matrix(a[:3, :3].T @ b[:3, :3]).magnitude()
        return np.linalg.norm(b[:3, 3] - a[:3, 3]), np.degrees(turn)
    slip, turn = motion(seen['close'], seen['hold'])
    assert outcome.slip == pytest.approx(slip, abs=1e-9)
    assert outcome.turn_deg == pytest.approx(turn, abs=1e-6)
    hold_slip, hold_turn = motion(seen['lift'], seen['hold'])
    assert outcome.hold_slip == pytest.approx(hold_slip, abs=1e-9)
    assert outcome.hold_turn_deg == pytest.approx(hold_turn, abs=1e-6)
    assert outcome.held_in_hold_only


def test_a_pick_that_turned_only_while_lifted_is_told_apart():
    from grasp_planner_ros.core.picking.execution import PickOutcome
    turned = PickOutcome(False, 'slip', 0.0, 0.0, 0.09, 0.005, 40.0, 0.0,
                         hold_slip=0.001, hold_turn_deg=1.0)
    assert turned.held_in_hold_only  # the hold alone would have counted it picked
    in_hold = PickOutcome(False, 'slip', 0.0, 0.0, 0.09, 0.005, 40.0, 0.0,
                          hold_slip=0.001, hold_turn_deg=30.0)
    assert not in_hold.held_in_hold_only
    stayed = PickOutcome(False, 'lift', 0.0, 0.0, 0.01, 0.0, 0.0, 0.0)
    assert not stayed.held_in_hold_only
