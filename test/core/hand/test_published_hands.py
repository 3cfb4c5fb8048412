"""Hands as published: URIs, xacro, root links, closing signs, couplings, tip geometry."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.core.hand.closing_signs import sign_from_limits
from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.hand.report import describe
from grasp_planner_ros.core.hand.urdf_source import normalised_urdf, resolve_uri
from grasp_planner_ros.core.objects.model import load_mesh
from grasp_planner_ros.core.physics.convex import convex_parts
from grasp_planner_ros.core.physics.protocol import PhysicsValidator, pre_grasp_pose
from grasp_planner_ros.core.physics.validation import validate_list
from grasp_planner_ros.core.search.planner import PlannerParams, plan

from ...conftest import SHIPPED_OBJECTS
from ...grasp_checker import GraspChecker
from ...published_hands import TIP_RADIUS, write_coupled_hand, write_pad_hand


@pytest.fixture(scope='module')
def hands(tmp_path_factory):
    folder = tmp_path_factory.mktemp('published')
    return {'pad': write_pad_hand(folder), 'coupled': write_coupled_hand(folder),
            'folder': folder}


def test_package_uris_resolve_like_ros(tmp_path, monkeypatch):
    pkg = tmp_path / 'src' / 'my_hand_description'
    (pkg / 'urdf').mkdir(parents=True)
    (pkg / 'meshes').mkdir()
    urdf = pkg / 'urdf' / 'hand.urdf'
    # Upward search: the URDF is inside the package; the package name is not dropped.
    assert resolve_uri('package://my_hand_description/meshes/x.stl', urdf, 'm') == \
        pkg / 'meshes' / 'x.stl'
    # A folder whose package.xml names the package, whatever the folder is called.
    other = tmp_path / 'checkout'
    other.mkdir()
    (other / 'package.xml').write_text('<package format="3"><name>renamed_pkg</name>'
                                       '</package>')
    inside = other / 'urdf' / 'a.urdf'
    assert resolve_uri('package://renamed_pkg/m/y.stl', inside, 'm') == other / 'm' / 'y.stl'
    # The ament index comes first.
    prefix = tmp_path / 'install'
    (prefix / 'share' / 'my_hand_description').mkdir(parents=True)
    monkeypatch.setenv('AMENT_PREFIX_PATH', str(prefix))
    assert resolve_uri('package://my_hand_description/meshes/x.stl', urdf, 'm') == \
        prefix / 'share' / 'my_hand_description' / 'meshes' / 'x.stl'
    # ROS_PACKAGE_PATH, a few levels down.
    monkeypatch.setenv('AMENT_PREFIX_PATH', '')
    monkeypatch.setenv('ROS_PACKAGE_PATH', str(tmp_path / 'src'))
    elsewhere = tmp_path / 'robot.urdf'
    assert resolve_uri('package://my_hand_description/a', elsewhere, 'm') == pkg / 'a'
    assert resolve_uri('file:///abs/x.stl', urdf, 'm').as_posix() == '/abs/x.stl'
    assert resolve_uri('meshes/z.stl', urdf, 'm') == pkg / 'urdf' / 'meshes' / 'z.stl'
    with pytest.raises(PlannerInputError, match="package 'nowhere_pkg' .*looked in"):
        resolve_uri('package://nowhere_pkg/x.stl', urdf, "mesh of link 'tip'")


def test_normalised_urdf_cuts_at_the_root_link_and_opens_continuous_joints():
    text = ('<robot name="r"><link name="base"/><link name="palm"/><link name="f"/>'
            '<link name="other"/>'
            '<joint name="b2p" type="fixed"><parent link="base"/><child link="palm"/></joint>'
            '<joint name="roll" type="continuous"><parent link="palm"/><child link="f"/>'
            '<axis xyz="0 0 1"/></joint>'
            '<joint name="b2o" type="revolute"><parent link="base"/><child link="other"/>'
            '<limit lower="0" upper="1"/></joint></robot>')
    out = normalised_urdf(text, 'r.urdf', 'palm')
    assert '"base"' not in out and '"other"' not in out and 'b2p' not in out
    assert 'type="revolute"' in out and f'upper="{math.pi!r}"' in out
    # A root below a movable joint (a hand on an arm): the subtree alone.
    alone = normalised_urdf(text, 'r.urdf', 'other')
    assert '"other"' in alone and '<joint' not in alone and '"palm"' not in alone


def test_xacro_hand_with_arguments_and_a_root_above_the_palm(hands):
    hand = load_hand(hands['pad'])
    assert 'rh_base_link' not in hand.urdf.links  # above the root link: cut away
    assert hand.urdf.joint_type['rh_wrist_roll'] == 'revolute'  # was continuous
    assert len(hand.joint_names) == 17 and len(hand.fingers) == 4
    wrong = hands['pad'].parent / 'wrong_prefix.yaml'  # in the package, as a user's would be
    wrong.write_text(hands['pad'].read_text().replace('{prefix: "rh_"}', '{prefix: "lh_"}'))
    with pytest.raises(PlannerInputError, match="root_link 'rh_palm' is not a link"):
        load_hand(wrong)


def test_closing_signs_from_negative_axes_and_the_description(hands):
    hand = load_hand(hands['pad'])
    for f in hand.fingers:
        assert list(f.closing) == [0.0, -1.0, -1.0, -1.0], f.name
    assert sign_from_limits(-0.07, 1.3, 'revolute') == 1
    assert sign_from_limits(-1.6, 0.2, 'revolute') == -1
    assert sign_from_limits(-0.5, 0.5, 'revolute') == 0
    override = hands['pad'].parent / 'override.yaml'
    override.write_text(hands['pad'].read_text() + 'closing: {rh_index_j1: 1}\n')
    index = next(f for f in load_hand(override).fingers if f.name == 'index')
    assert list(index.closing) == [0.0, 1.0, -1.0, -1.0]


def test_pad_fit_agrees_with_the_capsule_fingertip(hands):
    hand = load_hand(hands['pad'])
    for f in hand.fingers:
        tip = f.tip
        assert tip.source == 'pad fit' and f.pad_link.endswith('_distal')
        # The tip frame sits on the pad, 9 mm off the capsule end's centre (y sign: pad side).
        side = -1.0 if f.name == 'thumb' else 1.0
        true_centre = np.array([0.0, -side * TIP_RADIUS, 0.0])
        assert np.linalg.norm(tip.centre - true_centre) < 1e-3
        assert abs(tip.radius - TIP_RADIUS) < 1e-3 and tip.cap_deg >= 45
        # Independent check against the analytic capsule (not the mesh the fit used): every
        # sphere point in the cap is within 1 mm of the capsule surface.
        dirs = np.random.default_rng(1).normal(size=(4000, 3))
        dirs /= np.linalg.norm(dirs, axis=1)[:, None]
        dirs = dirs[dirs @ tip.axis >= math.cos(math.radians(tip.cap_deg))]
        points = tip.centre + tip.radius * dirs - true_centre  # capsule-end frame
        axial = np.clip(points[:, 2], -0.014, 0.0)
        gap = np.abs(np.linalg.norm(points - np.c_[0 * axial, 0 * axial, axial], axis=1)
                     - TIP_RADIUS)
        assert len(gap) > 100 and gap.max() < 1e-3


def test_mimic_chains_spread_and_palm_segment(hands):
    hand = load_hand(hands['coupled'])
    assert len(hand.mimic) == 13
    chain = hand.mimic['index_tip2']  # tip2 = 0.5 tip1, tip1 = 0.4 dist
    assert chain.joint == 'index_dist' and chain.multiplier == pytest.approx(0.2)
    assert hand.mimic['ring_spread'].joint == 'index_spread'  # master later in the file
    q = hand.rest_q.copy()
    index = next(f for f in hand.fingers if f.name == 'index')
    q = hand.with_finger(q, index, np.array([0.0, -0.2, -0.3, -0.5]))
    names = hand.joint_names
    assert q[names.index('index_tip2')] == pytest.approx(0.2 * -0.5)
    # The finger Jacobian includes the chain: compare with finite differences.
    jac = hand.tip_jacobian(q, index)
    for k in range(4):
        step = np.zeros(4)
        step[k] = 1e-6
        moved = hand.with_finger(q, index, q[index.cols] + step)
        numeric = (hand.tip_position(moved, index) - hand.tip_position(q, index)) / 1e-6
        assert np.allclose(jac[:, k], numeric, atol=1e-5)


def test_a_joint_that_moves_several_fingers_is_refused(tmp_path):
    desc = write_coupled_hand(tmp_path, fixed=False)
    with pytest.raises(PlannerInputError, match="joint 'thumb_opposition' of finger 'thumb' "
                       "also moves finger '(ring|little)' through its mimic joint "
                       "'palm_segment_joint'.*fixed_joints"):
        load_hand(desc)
    text = desc.read_text().replace('[thumb_opposition, ', '[')
    desc.write_text(text.replace('fixed_joints: {}', 'fixed_joints: {thumb_opposition: 0.2}'))
    with pytest.raises(PlannerInputError, match="joint 'index_spread' of finger 'index' also "
                       "moves finger '(ring|little)'"):
        load_hand(desc)


MUG = SHIPPED_OBJECTS / 'mug.obj'


@pytest.fixture(scope='module')
def mug_lists(hands, shared_cache):
    """Each published-style hand's list on the shipped mug (30 x 72 frames), and a cache.

    The Ability's on 15 x 72: its closing sweeps cost about 30 ms a frame, and its list
    is long (75 grasps at 30 x 72) for the checker's mesh distances.
    """
    cache = shared_cache
    return {name: plan(hands.get(name, name), MUG, 1.0,
                       PlannerParams(positions=15 if name == 'ability_right' else 30,
                                     orientations=72), cache_dir=cache)
            for name in ('pad', 'coupled', 'allegro_right', 'ability_right')}, cache


@pytest.mark.parametrize('name', ['pad', 'coupled', 'allegro_right', 'ability_right'])
def test_published_hands_plan_correct_grasps_on_the_mug(mug_lists, name):
    result = mug_lists[0][name]
    assert len(result.grasps) >= 20
    checker = GraspChecker(result, load_mesh(MUG, 1.0))
    problems = {g.rank: checker.problems(g) for g in result.grasps}
    assert {k: v for k, v in problems.items() if v} == {}


def fingers_only(grasp):
    """A copy of ``grasp`` listing its fingers' contacts only, for the touching counts.

    A power grasp's palm contact (the palm's approach touch) is not a MuJoCo contact
    after the squeeze: the fingers hold the object 0.1 to 3 mm off the palm (the Ability
    left's mug, 11 power grasps of the best 30, the palm brought in along the approach
    as the protocol does). The contacts a grasp lists play no part in its replay (its
    postures do).
    """
    return dataclasses.replace(grasp, contacts=[c for c in grasp.contacts
                                                if c.finger != 'palm'])


@pytest.mark.parametrize('name', ['pad', 'coupled', 'ability_right'])
def test_published_style_hands_hold_the_mug_in_physics(mug_lists, name):
    """MuJoCo (DexGraspBench protocol): most of the best grasps hold, tips touch as listed.

    The Allegro's physics is checked in test_physics.py. The Ability hand's meshes are
    concave: MuJoCo gets their convex parts (about 40 s of CoACD, once).
    """
    lists, cache = mug_lists
    result = dataclasses.replace(lists[name], grasps=[fingers_only(g)
                                                      for g in lists[name].grasps])
    summary = validate_list(result, 10, cache_dir=cache)
    assert summary['held'] >= 8, [g.physics for g in result.grasps[:10]]
    checked = result.grasps[:10]
    # Fingertip contacts stay touching through the squeeze; the Ability's closing-sweep
    # contacts on a proximal phalanx come off as the coupled distal one curls on (on
    # the mug, 0 of 7 stay; 24 of 38 on the distal links): a lower bar for them.
    share = 0.5 if any(f.get('contacts') == 'sweep' for f in result.hand['fingers']) else 0.8
    assert sum(g.physics['tips_touching'] for g in checked) >= \
        share * sum(g.physics['contacts'] for g in checked)


def test_one_motor_hand_grasps_hold_touching_on_the_links_they_name(mug_lists):
    """Ability (one motor a finger): sweep contacts on any phalanx, held in MuJoCo.

    The validator counts a contact touched only where the MuJoCo geoms of the link the
    contact names meet the object within 5 mm of the listed point.
    """
    lists, cache = mug_lists  # the Ability's convex parts are cached there already
    result = lists['ability_right']
    hand = load_hand('ability_right')
    validator = PhysicsValidator(hand, convex_parts(load_mesh(MUG, 1.0), cache), cache_dir=cache)
    best = [fingers_only(g) for g in result.grasps[:5]]
    assert len(best) == 5
    outcomes = [validator.validate(g) for g in best]
    assert sum(o.success for o in outcomes) >= 4
    assert sum(o.tips_touching for o in outcomes) >= 0.5 * sum(o.contacts for o in outcomes)
    # Named on another finger's link, the same contacts are not found touching.
    wrong = {f.name: f.pad_link for f in hand.fingers}
    shifted = [dataclasses.replace(g, contacts=[dataclasses.replace(
        c, link=wrong['thumb' if c.finger != 'thumb' else 'index']) for c in g.contacts])
        for g in best[:2]]
    assert sum(validator.validate(g).tips_touching for g in shifted) == 0


def test_a_power_grasp_replay_starts_with_the_palm_clear_of_the_object(mug_lists):
    """The protocol's pre-grasp backs a power grasp's wrist off along its approach.

    At the grasp pose the palm, exact on the mesh, sits inside MuJoCo's fatter convex
    object (that pushed the free object off before the fingers closed); at the
    pre-grasp pose, fingers opened, it is clear, and the replay starts there (unless an
    opened finger would sit deeper in the fatter object there: then at the grasp pose).
    """
    lists, cache = mug_lists
    result = lists['ability_right']
    hand = load_hand('ability_right')
    validator = PhysicsValidator(hand, convex_parts(load_mesh(MUG, 1.0), cache), cache_dir=cache)
    power = [g for g in result.grasps[:10] if g.palm_touches]
    assert len(power) >= 3
    at_palm, at_start, backed_off = [], [], 0
    for g in power:
        palm = np.eye(4)
        palm[:3, :3] = Rotation.from_quat(g.palm_pose['orientation']).as_matrix()
        palm[:3, 3] = g.palm_pose['position']
        pre = hand.configuration(g.joint_names, g.pre_grasp_positions)
        start = pre_grasp_pose(g, palm)
        assert np.allclose(np.linalg.norm(start[:3, 3] - palm[:3, 3]), 0.01)
        replay_start, wrist = validator._start(g, pre, palm)
        if wrist is not None:
            backed_off += 1
            assert np.array_equal(replay_start, start)
            assert np.array_equal(wrist[1], palm[:3, 3])
        link, = (c.link for c in g.contacts if c.finger == 'palm')
        palm_geoms = validator._link_geoms[link]
        for pose, out in ((palm, at_palm), (start, at_start)):
            validator._reset(pre, pose)
            d = validator.data
            out.append(max([-float(c.dist) for c in d.contact[:d.ncon]
                            if {int(c.geom1), int(c.geom2)} & palm_geoms
                            and {int(c.geom1), int(c.geom2)} & validator._object_geoms],
                           default=0.0))
    assert max(at_palm) > 1e-3 and max(at_start) < 2e-4, (at_palm, at_start)
    assert backed_off >= len(power) // 2
    other = next(g for g in result.grasps if not g.palm_touches)
    assert np.array_equal(pre_grasp_pose(other, np.eye(4)), np.eye(4))


def test_checker_sees_mesh_fingertips_pushed_into_the_object(hands):
    result = plan(hands['pad'], MUG, 1.0, PlannerParams(positions=20, orientations=72))
    checker = GraspChecker(result, load_mesh(MUG, 1.0))
    g = result.grasps[0]
    assert checker.problems(g) == []
    c = g.contacts[0]
    pushed = type(g)(**{**g.__dict__, 'palm_pose': {
        'position': list(np.array(g.palm_pose['position']) - 0.004 * np.array(c.normal)),
        'orientation': g.palm_pose['orientation']}})
    found = checker.problems(pushed)
    assert any('penetrates' in p and '_distal' in p for p in found), found


def test_tip_centre_is_reported_and_used(hands):
    result = plan(hands['pad'], MUG, 1.0, PlannerParams(positions=10, orientations=72))
    fingers = {f['name']: f for f in result.hand['fingers']}
    assert fingers['index']['tip_source'] == 'pad fit'
    assert abs(fingers['index']['tip_centre'][1] + TIP_RADIUS) < 1e-3


def test_editing_a_hand_mesh_computes_a_new_list(tmp_path):
    """The cache keys cover the hand's collision meshes."""
    desc = write_pad_hand(tmp_path / 'hands')
    cache = tmp_path / 'cache'
    params = PlannerParams(positions=8, orientations=24)
    first = plan(desc, MUG, 1.0, params, cache_dir=cache)
    assert plan(desc, MUG, 1.0, params, cache_dir=cache).stats['cached'] is True
    import trimesh
    tip = desc.parents[1] / 'meshes' / 'fingertip.stl'
    trimesh.creation.capsule(height=12.0, radius=8.5, count=[24, 24]).export(tip)
    again = plan(desc, MUG, 1.0, params, cache_dir=cache)
    assert again.stats['cached'] is False
    assert again.stats['cache_key'] != first.stats['cache_key']
    assert len(list((cache / 'workspaces').glob('*.npz'))) == 2  # the hand models too


def test_the_published_ability_urdf_needs_its_mimic_fix(tmp_path):
    """example-robot-data's Ability hand names mimic leaders that do not exist: without
    the shipped description's ``mimic`` entry the load fails naming the joint."""
    from grasp_planner_ros.core.hand.model import resolve_hand_path
    text = resolve_hand_path('ability_right').read_text()
    cut = text[:text.index('mimic:')] + text[text.index('# Rest'):]
    desc = tmp_path / 'ability.yaml'
    desc.write_text(cut)
    with pytest.raises(PlannerInputError, match="mimic joint 'Right_index_q2' follows "
                                                "'index_q1', which is not a joint"):
        load_hand(desc)
    hand = load_hand('ability_right')
    assert [len(f.cols) for f in hand.fingers] == [2, 1, 1, 1, 1]
    assert hand.mimic['Right_index_q2'].joint == 'Right_index_q1'
    report = describe(hand)
    assert report.count('contacts: closing sweep (1 actuated joint: the finger closes') == 4
    assert 'contacts: closing sweep (2 actuated joints: the finger closes' in report
    assert 'contacts: touch' not in describe(load_hand('sah_right'))


def test_xacro_find_resolves_like_package_uris(tmp_path):
    """``$(find pkg)`` in a xacro file and in the files it includes, without an install."""
    desc = write_pad_hand(tmp_path)
    urdf = desc.parents[1] / 'urdf'
    (urdf / 'tip_frame.xacro').write_text(
        '<?xml version="1.0"?>\n<robot xmlns:xacro="http://www.ros.org/wiki/xacro">\n'
        '  <xacro:property name="tip_mesh" '
        'value="$(find pad_hand_description)/meshes/fingertip.stl"/>\n</robot>\n')
    text = (urdf / 'pad_hand.urdf.xacro').read_text()
    text = text.replace('<xacro:arg name="prefix"', '<xacro:include filename='
                        '"$(find pad_hand_description)/urdf/tip_frame.xacro"/>\n'
                        '  <xacro:arg name="prefix"')
    text = text.replace('package://pad_hand_description/meshes/fingertip.stl', '${tip_mesh}')
    (urdf / 'pad_hand.urdf.xacro').write_text(text)
    hand = load_hand(desc)
    mesh = hand.urdf.shapes['rh_index_distal'][0]
    assert mesh.kind == 'mesh' and len(mesh.vertices) > 100
    (urdf / 'pad_hand.urdf.xacro').write_text(text.replace('$(find pad_hand_description)',
                                                           '$(find no_such_description)'))
    with pytest.raises(PlannerInputError, match=r'\$\(find no_such_description\).*not found'):
        load_hand(desc)
