"""Picks per resting pose tried while planning: records that hold, an order that uses them.

Each recorded pick or drop is executed again here and judged from MuJoCo's state (the
object's height), not from the pass's outcome.
"""
import copy
import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.picking.execution import execute
from grasp_planner_ros.core.picking.support_picks import by_lift, plan_with_picks
from grasp_planner_ros.core.picking.trials import grasp_postures, settle
from grasp_planner_ros.core.search.planner import PlannerParams, hand_grasp_centre, plan
from grasp_planner_ros.core.selection.environment import Environment, Obstacle
from grasp_planner_ros.core.selection.selector import GraspSelector

from ...conftest import SHIPPED_OBJECTS

TABLE = Environment([Obstacle('plane', (0.0, 0.0, 1.0, 0.0))])


def test_the_recorded_picks_pick_and_the_drops_drop(sah_mug):
    params = PlannerParams(positions=30, orientations=40, supports=2, pick_checks=1)
    path = SHIPPED_OBJECTS / 'mug.obj'
    checked = plan_with_picks(sah_mug.hand, path, 1.0, params, cache_dir=sah_mug.cache)
    records = checked.stats['support_picks']
    assert len(records) == len(checked.stats['supports']) == 2
    assert checked.stats['pick_checks'] == 1
    scene, hand = sah_mug.scene, sah_mug.hand
    selector = GraspSelector(hand, checked, sah_mug.selector.axis, 0.1,
                             object_mesh=sah_mug.mesh)
    unrecorded = copy.deepcopy(checked)  # the same list, walked in rank order
    del unrecorded.stats['support_picks']
    every = GraspSelector(hand, unrecorded, sah_mug.selector.axis, 0.1, object_mesh=sah_mug.mesh)
    by_rank = {g.rank: g for g in checked.grasps}
    z = np.array([0.0, 0.0, 1.0])
    for record in records:
        assert len(record['picked']) <= 1 and len(record['picked'] + record['dropped']) <= 3
        pose = np.eye(4)
        pose[:3, :3] = Rotation.align_vectors([z], [record['up']])[0].as_matrix()
        rest, _ = settle(scene, pose, sah_mug.mesh.vertices)
        assert rest[:3, :3].T @ z == pytest.approx(record['up'], abs=1e-3)
        answer = selector.select(rest, TABLE, 3)
        # the pose's picks first, its drops left out
        assert [s.rank for s in answer.grasps][:len(record['picked'])] == record['picked']
        assert not {s.rank for s in answer.grasps} & set(record['dropped'])
        for rank in record['picked'] + record['dropped'][:1]:
            chosen = next(s for s in every.select(rest, TABLE).grasps if s.rank == rank)
            q, q_pre, q_squeeze = grasp_postures(hand, chosen.grasp)
            execute(scene, rest, chosen.palm_pose, selector.axis, 0.1, q_pre, q, q_squeeze)
            rose = scene.data.xpos[scene.object_body][2] - rest[2, 3]
            assert (rose > 0.08) == (rank in record['picked']), (rank, rose)
        assert by_rank  # the records name listed grasps
        assert set(record['picked'] + record['dropped']) <= set(by_rank)
    again = plan_with_picks(sah_mug.hand, path, 1.0, params, cache_dir=sah_mug.cache)
    assert again.stats['cached'] and again.stats['support_picks'] == records
    plain = plan_with_picks(sah_mug.hand, path, 1.0,
                            dataclasses.replace(params, pick_checks=0), cache_dir=sah_mug.cache)
    assert 'support_picks' not in plain.stats and plain.stats['cache_key'] != \
        checked.stats['cache_key']  # the count is part of the key


def test_the_order_follows_the_records_only_in_their_pose_on_a_table(sah_mug):
    hand, grasps = load_hand('sah_right'), copy.deepcopy(sah_mug.grasps)
    valid = [s.rank for s in sah_mug.selector.select(np.eye(4), TABLE).grasps]
    assert len(valid) >= 4
    picked, dropped = [valid[3], valid[2]], [valid[0], valid[1]]
    grasps.stats['support_picks'] = [{'up': [0.0, 0.0, 1.0], 'picked': picked,
                                      'dropped': dropped, 'settled': True}]
    selector = GraspSelector(hand, grasps, hand_grasp_centre(hand, sah_mug.cache), 0.1,
                             object_mesh=sah_mug.mesh)
    upright = selector.select(np.eye(4), TABLE)
    assert [s.rank for s in upright.grasps][:2] == sorted(picked)
    assert not {s.rank for s in upright.grasps} & set(dropped)
    assert upright.rejected['dropped_in_simulation'] == 2
    assert [s.rank for s in upright.grasps][2:] == [r for r in valid if r not in picked + dropped]
    tilted = np.eye(4)
    tilted[:3, :3] = Rotation.from_euler('x', 30, degrees=True).as_matrix()
    for pose, env in ((tilted, TABLE), (np.eye(4), Environment([]))):
        plain = selector.select(pose, env)
        assert 'dropped_in_simulation' not in plain.rejected
        ranks = [s.rank for s in plain.grasps]
        assert ranks == [s.rank for s in sah_mug.selector.select(pose, env).grasps]


@pytest.mark.parametrize('bad', [-1, 21, 1.5, True])
def test_bad_counts_are_named(bad):
    with pytest.raises(PlannerInputError, match='pick_checks'):
        plan_with_picks('sah_right', SHIPPED_OBJECTS / 'mug.obj', 1.0,
                        PlannerParams(supports=1, pick_checks=bad))


@pytest.mark.parametrize('bad', [-0.001, 0.05, float('nan'), True])
def test_bad_presses_are_named(bad):
    with pytest.raises(PlannerInputError, match='table_press: must be in'):
        PlannerParams(supports=1, table_press=bad).validate()


def test_a_press_needs_a_table():
    with pytest.raises(PlannerInputError, match='table_press: needs supports or a table'):
        PlannerParams(table_press=0.01).validate()
    PlannerParams(table_press=0.01, table=(0.0, 0.0, 1.0, 0.0)).validate()


def _pinch(elevation_deg: float, rank: int) -> SimpleNamespace:
    """A selected grasp (its contacts only) pinching a 3 cm ball at one elevation."""
    a, e = np.radians([0.0, 120.0, 240.0]), np.radians(elevation_deg)
    points = 0.03 * np.stack([np.cos(a) * np.cos(e), np.sin(a) * np.cos(e),
                              np.full(3, np.sin(e))], 1)
    contacts = [SimpleNamespace(position=list(p), normal=list(p / 0.03)) for p in points]
    return SimpleNamespace(rank=rank, grasp=SimpleNamespace(contacts=contacts))


def test_tries_go_by_lift_capacity_ties_in_their_order():
    """Contacts under the widest section first, those pressing from above last."""
    grasps = [_pinch(40, 0), _pinch(0, 1), _pinch(-30, 2), _pinch(0, 3), _pinch(60, 4)]
    ordered = by_lift(grasps, np.array([0.0, 0.0, 1.0]), np.zeros(3), 0.5)
    assert [g.rank for g in ordered] == [2, 1, 3, 0, 4]
    # On its side (the table's normal along x) the same contacts rank otherwise.
    sideways = by_lift(grasps, np.array([1.0, 0.0, 0.0]), np.zeros(3), 0.5)
    assert [g.rank for g in sideways] != [2, 1, 3, 0, 4]


def test_checks_need_supports_and_the_pass():
    with pytest.raises(PlannerInputError, match='pick_checks: needs supports or a table'):
        PlannerParams(pick_checks=1).validate()
    PlannerParams(pick_checks=1, table=(0.0, 0.0, 1.0, 0.0)).validate()  # a cloud's table
    with pytest.raises(PlannerInputError, match='plan_with_picks'):
        plan('sah_right', SHIPPED_OBJECTS / 'mug.obj', 1.0,
             PlannerParams(supports=1, pick_checks=1))


def test_a_cloud_solid_checked_on_its_table_picks_the_true_can(tmp_path, shared_cache):
    """The node's path for a cloud goal with a support: plan_with_picks on the cloud's solid.

    One record (the table the can was seen on: the cloud frame's up), the solid's convex
    parts the coarse ones, and the grasp the selection then answers first, executed on the
    TRUE can in MuJoCo, lifts it (judged from the can's height, not the pass's outcome).
    """
    from grasp_planner_ros.core.physics import convex
    from grasp_planner_ros.core.picking.scene import build_scene
    from grasp_planner_ros.core.picking.support_picks import COARSE
    from grasp_planner_ros.core.search.cloud_plans import cloud_params, cloud_solid_file
    from grasp_planner_ros.core.objects.model import load_mesh

    from ..objects.cloud_views import standing_cylinder, view_cloud, view_from
    can = standing_cylinder()
    eye = view_from(40.0, 30.0, 0.7, [0.0, 0.0, 0.06])
    plane = (0.0, 0.0, 1.0, 0.0)
    solid_path = cloud_solid_file(view_cloud(can, eye, seed=2), eye, tmp_path, plane,
                                  completion='mirror')
    params = cloud_params(PlannerParams(positions=25, orientations=30, squeeze_force=10.0,
                                        pick_checks=1), eye, plane, 'mirror')
    hand = load_hand('sah_right')
    cache = shared_cache
    checked = plan_with_picks(hand, solid_path, 1.0, params, cache_dir=cache)
    (record,) = checked.stats['support_picks']
    assert np.allclose(record['up'], [0.0, 0.0, 1.0], atol=0.02) and len(record['picked']) == 1
    solid = load_mesh(solid_path)
    stored = {p.stem for p in (cache / 'convex').glob('*.npz')}
    assert convex._key(solid, *COARSE) in stored
    assert convex._key(solid, convex.THRESHOLD, {}) not in stored
    true_scene = build_scene(hand, convex.convex_parts(can, shared_cache), TABLE,
                             cache_dir=shared_cache)
    rest, settled = settle(true_scene, np.eye(4), can.vertices)
    assert settled and np.allclose(rest[:3, 3], 0.0, atol=0.005)
    selector = GraspSelector(hand, checked, hand_grasp_centre(hand, shared_cache),
                             object_mesh=solid)
    (chosen,) = selector.select(np.eye(4), TABLE, 1).grasps
    assert chosen.rank == record['picked'][0]
    q, q_pre, q_squeeze = grasp_postures(hand, chosen.grasp)
    outcome = execute(true_scene, rest, chosen.palm_pose, selector.axis, selector.distance,
                      q_pre, q, q_squeeze)
    assert outcome.rise > 0.08, outcome
