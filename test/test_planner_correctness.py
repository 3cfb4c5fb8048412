"""Planner output checked by the independent checker, several objects, both hands."""
import dataclasses
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
import trimesh

from grasp_planner_ros.core.objects.model import load_mesh
from grasp_planner_ros.core.search.planner import PlannerParams, plan

from .conftest import SHARED_OBJECTS, SHIPPED_OBJECTS
from .grasp_checker import GraspChecker, link_poses, quat_matrix, read_robot


def _primitive(tmp_path: Path, name: str) -> Path:
    mesh = {'box': trimesh.creation.box((0.05, 0.04, 0.07)),
            'sphere': trimesh.creation.icosphere(subdivisions=3, radius=0.025),
            'cylinder': trimesh.creation.cylinder(radius=0.025, height=0.12)}[name]
    path = tmp_path / f'{name}.stl'
    mesh.export(path)
    return path


CASES = [
    ('sah_right', 'horse', 1.0, 60, 60, 'reach'),
    ('sah_right', 'horse', 1.0, 60, 60, 'spheres'),
    ('tri_finger', 'horse', 1.0, 60, 60, 'reach'),
    ('sah_right', 'teapot', 0.001, 40, 40, 'reach'),
    ('tri_finger', 'bottle', 0.001, 40, 60, 'reach'),
    ('sah_right', 'mug', 1.0, 40, 40, 'reach'),
    ('tri_finger', 'mug', 1.0, 40, 40, 'spheres'),
    ('sah_right', 'box', 1.0, 30, 40, 'reach'),
    ('tri_finger', 'sphere', 1.0, 30, 40, 'reach'),
    ('sah_right', 'cylinder', 1.0, 30, 40, 'reach'),
]


@pytest.mark.parametrize('hand,obj,scale,positions,orientations,model', CASES)
def test_every_grasp_is_correct(tmp_path, hand, obj, scale, positions, orientations, model):
    if obj in ('box', 'sphere', 'cylinder'):
        mesh_path = _primitive(tmp_path, obj)
    elif obj == 'mug':
        mesh_path = SHIPPED_OBJECTS / 'mug.obj'
    else:
        mesh_path = SHARED_OBJECTS / f'{obj}.off'
    result = plan(hand, mesh_path, scale, PlannerParams(positions=positions,
                                                        orientations=orientations,
                                                        contact_model=model))
    assert result.grasps, f'no grasp found for {hand} on {obj}'
    checker = GraspChecker(result, load_mesh(mesh_path, scale))
    problems = {g.rank: checker.problems(g) for g in result.grasps}
    assert {k: v for k, v in problems.items() if v} == {}
    assert checker.order_problems() == []
    assert [g.rank for g in result.grasps] == list(range(len(result.grasps)))


def test_checker_catches_broken_grasps(tmp_path):
    """The checker is not vacuous: moved palm, bad joint, normals off the mesh, no closure."""
    mesh_path = SHARED_OBJECTS / 'horse.off'
    result = plan('sah_right', mesh_path, 1.0, PlannerParams(positions=40, orientations=40))
    checker = GraspChecker(result, load_mesh(mesh_path, 1.0))
    g = result.grasps[0]
    assert checker.problems(g) == []
    moved = type(g)(**{**g.__dict__, 'palm_pose': {
        'position': list(np.array(g.palm_pose['position']) + [0.0, 0.0, 0.01]),
        'orientation': g.palm_pose['orientation']}})
    assert any('off its contact' in p for p in checker.problems(moved))
    bad_joint = type(g)(**{**g.__dict__, 'joint_positions': [v + 3.0 for v in
                                                             g.joint_positions]})
    assert any('outside' in p for p in checker.problems(bad_joint))
    one_side = type(g)(**{**g.__dict__, 'contacts': [
        type(c)(**{**c.__dict__, 'normal': [0.0, 0.0, 1.0]}) for c in g.contacts]})
    assert any('off the mesh normal' in p for p in checker.problems(one_side))
    c0 = g.contacts[0]
    one_point = type(g)(**{**g.__dict__, 'contacts': [
        type(c)(**{**c.__dict__, 'position': c0.position, 'normal': c0.normal})
        for c in g.contacts]})
    assert 'contacts are not force closure (with the mesh normals)' in \
        checker.problems(one_point)
    # The force-direction check is live: at a 1 degree threshold real grasps fail it.
    strict = GraspChecker(result, load_mesh(mesh_path, 1.0), force_angle_deg=1.0)
    assert any('force axis is' in p for g in result.grasps[:5] for p in strict.problems(g))


def test_paper_ranking_is_still_selectable():
    mesh_path = SHIPPED_OBJECTS / 'mug.obj'
    params = PlannerParams(positions=30, orientations=40)
    robust = plan('sah_right', mesh_path, 1.0, params)
    paper = plan('sah_right', mesh_path, 1.0, dataclasses.replace(params, ranking='paper'))
    assert robust.stats['ranking'] == 'robust' and paper.stats['ranking'] == 'paper'
    checker = GraspChecker(paper, load_mesh(mesh_path, 1.0))
    assert {g.rank: p for g in paper.grasps if (p := checker.problems(g))} == {}
    assert checker.order_problems() == []  # includes the paper's pairwise rule
    # Same grasps, other order: the robust ranking demotes grasps that need force.
    key = (lambda g: tuple(round(v, 9) for v in g.palm_pose['position']))
    assert sorted(map(key, robust.grasps)) == sorted(map(key, paper.grasps))
    assert [key(g) for g in robust.grasps] != [key(g) for g in paper.grasps]
    weak = [g for g in robust.grasps if g.peak_force > 2.0]
    assert weak and all(g.quality < max(c.curvature_score for c in g.contacts) for g in weak)


@pytest.mark.parametrize('hand', ['allegro_right', 'ability_right'])
def test_grasps_for_supports_keep_the_list_and_clear_their_table(hand, shared_cache):
    """``supports``: the free list unchanged, and each added grasp clear of a table.

    The added grasps are found with the table of one of the mug's resting poses as an
    obstacle (raised by the planner's clearance): the checker's own kinematics and
    shapes put the lowest point of the hand above one of those tables, and every added
    grasp passes the checker. Ability: its sweeping fingers and power grasps too.
    """
    mesh_path = SHIPPED_OBJECTS / 'mug.obj'
    # Ability: each frame gives every closing thumb column, so that fewer frames cut
    # both tables: 36 orientations for a few grasps with them (2 at 20 x 36); one
    # support (the most probable), as each support's own frames cost it a minute here.
    base = PlannerParams(positions=20, orientations=24 if hand == 'allegro_right' else 36)
    count = 2 if hand == 'allegro_right' else 1
    free = plan(hand, mesh_path, 1.0, base, cache_dir=shared_cache)
    both = plan(hand, mesh_path, 1.0, dataclasses.replace(base, supports=count),
                cache_dir=shared_cache)

    def key(g) -> tuple:
        return tuple(np.round(g.joint_positions + g.palm_pose['position'], 9))
    kept = {key(g) for g in free.grasps}
    assert kept <= {key(g) for g in both.grasps}
    added = [g for g in both.grasps if key(g) not in kept]
    stages = both.stats['stages']
    assert len(added) == stages['support_grasps'] + stages.get('support_frame_grasps', 0)
    assert stages['support_grasps'] > 0
    supports = both.stats['supports']
    assert len(supports) == count and 'supports' not in free.stats
    mesh = load_mesh(mesh_path, 1.0)
    checker = GraspChecker(both, mesh)
    # 3 mm, less the 1 mm the collider's fingertip shapes are shrunk by
    clearance = both.stats['support_clearance'] - 0.001
    assert clearance == pytest.approx(0.002)
    for g in added:
        above = max(checker.lowest(g, s['up']) - s['height'] for s in supports)
        assert above >= clearance - 1e-6, f'grasp {g.rank} cuts every table ({above:.4f} m)'
        assert checker.problems(g) == [], g.rank
    # Most free grasps cut each table: the added ones are what a pick from it can use.
    for s in supports:
        clear = sum(checker.lowest(g, s['up']) - s['height'] > 0 for g in free.grasps)
        assert clear < len(free.grasps)


def test_an_under_actuated_hand_of_our_own(tmp_path, shared_cache):
    """chain_hand (test/underactuated_hands.py): one motor per finger through mimic chains,
    a two-motor thumb, a ring finger whose bent tip cannot touch a flat face.

    The chains are composed (the distal joint follows the motor at 0.8 x 1.0), the box
    (30 x 72 frames) gets grasps that all pass the checker, the ring finger touches it
    with its phalanges, never with its bent-back tip sphere (the checker's FK), and the
    best grasps hold in MuJoCo.
    """
    from grasp_planner_ros.core.hand.model import load_hand
    from grasp_planner_ros.core.physics.validation import validate_list

    from .underactuated_hands import PHALANGES, TIP_RADIUS, write_chain_hand

    desc = write_chain_hand(tmp_path)
    hand = load_hand(desc)
    assert len(hand.mimic) == 7
    assert (hand.mimic['index_dist'].joint, hand.mimic['index_dist'].multiplier) == \
        ('index_prox', pytest.approx(0.8))
    assert [len(f.cols) for f in hand.fingers] == [2, 1, 1, 1]
    box = SHIPPED_OBJECTS / 'box.stl'
    result = plan(desc, box, 1.0, PlannerParams(positions=30, orientations=72),
                  cache_dir=shared_cache)
    assert len(result.grasps) >= 40  # 56 measured (16 with the frames at the grasp centre)
    # A frame gives every thumb rotation whose contacts close: palm poses repeat.
    poses = Counter(tuple(np.round(g.palm_pose['position'] + g.palm_pose['orientation'], 9))
                    for g in result.grasps)
    assert max(poses.values()) >= 2
    checker = GraspChecker(result, load_mesh(box, 1.0))
    assert {g.rank: p for g in result.grasps if (p := checker.problems(g))} == {}
    ring = [(g, c) for g in result.grasps for c in g.contacts if c.finger == 'ring']
    assert ring
    robot = read_robot(desc.parent.parent / 'urdf' / 'chain_hand.urdf')
    for g, c in ring:
        palm = np.eye(4)
        palm[:3, :3] = quat_matrix(g.palm_pose['orientation'])
        palm[:3, 3] = g.palm_pose['position']
        dist = link_poses(robot, dict(zip(g.joint_names, g.joint_positions)),
                          palm)['ring_dist_link']
        sphere = dist[:3, :3] @ [0.0, 0.002, PHALANGES[2][1]] + dist[:3, 3]  # on its back
        assert np.linalg.norm(np.asarray(c.position) - sphere) > TIP_RADIUS + 1.5e-3, g.rank
    tips = {f.tip_link for f in hand.fingers}
    assert any(c.link not in tips for g in result.grasps for c in g.contacts)
    validate_list(result, 3, shared_cache)
    assert [g.physics['success'] for g in result.grasps[:3]] == [True] * 3


def test_a_low_box_gets_grasps_from_above_its_table(tmp_path, shared_cache):
    """A box lying flat (9 x 5 x 3 cm): the frames drawn over its footprint give grasps
    that clear the table it rests on (the checker's kinematics), where the box grid's
    few frames give none that do."""
    path = tmp_path / 'low_box.stl'
    trimesh.creation.box((0.09, 0.05, 0.03)).export(path)
    params = PlannerParams(positions=8, orientations=12, supports=1)
    grasps = plan('allegro_right', path, 1.0, params, cache_dir=shared_cache)
    stages = grasps.stats['stages']
    assert stages.get('support_grasps', 0) == 0
    free = stages.get('force_closure', 0)
    assert stages['support_frame_grasps'] == grasps.stats['grasps'] - free
    # spots, heights, directions, rolls (the fewest: a coarse grid, support_frames.rolls)
    assert grasps.stats['support_frames'] == 5 * 2 * 9 * 4
    support = grasps.stats['supports'][0]
    checker = GraspChecker(grasps, load_mesh(path, 1.0))
    clear = [g for g in grasps.grasps
             if checker.lowest(g, support['up']) - support['height'] >= 0.002 - 1e-6]
    assert len(clear) >= stages['support_frame_grasps'] > 0
    assert all(checker.problems(g) == [] for g in clear)


# The Allegro's rigid fingertips: each tip sphere's link and the distal phalanx it is
# fixed to (its URDF), written out here rather than taken from the code under test.
ALLEGRO_TIPS = {f'link_{k}.0{end}' for k in (3, 7, 11, 15) for end in ('', '_tip')}


def test_fingertips_press_the_table_no_deeper_than_asked(tmp_path, shared_cache):
    """``table_press``: the low box gets grasps whose fingertips lie below its table, none
    deeper than the press, every other link clear of it (the checker's kinematics), and
    more of them than without."""
    path = tmp_path / 'low_box.stl'
    trimesh.creation.box((0.09, 0.05, 0.03)).export(path)
    press = 0.01
    params = PlannerParams(positions=8, orientations=12, supports=1)
    plain = plan('allegro_right', path, 1.0, params, cache_dir=shared_cache)
    pressed = plan('allegro_right', path, 1.0, dataclasses.replace(params, table_press=press),
                   cache_dir=shared_cache)
    assert pressed.stats['table_press'] == press
    support = pressed.stats['supports'][0]
    checker = GraspChecker(pressed, load_mesh(path, 1.0))
    added = pressed.grasps[pressed.stats['grasps'] - pressed.stats['stages']
                           ['support_frame_grasps']:]
    assert (pressed.stats['stages']['support_frame_grasps']
            > plain.stats['stages']['support_frame_grasps'])
    deepest = []
    for g in added:
        tips = checker.lowest(g, support['up'], lambda n: n in ALLEGRO_TIPS) - support['height']
        rest = checker.lowest(g, support['up'], lambda n: n not in ALLEGRO_TIPS) \
            - support['height']
        assert rest >= pressed.stats['support_clearance'] - 0.001, f'grasp {g.rank}: {rest}'
        assert tips >= pressed.stats['support_clearance'] - press - 0.001, \
            f'grasp {g.rank}: fingertip {tips:.4f} m'
        assert checker.problems(g) == []
        deepest.append(tips)
    assert min(deepest) < 0.0  # some fingertip rests below the table: the press is used
