"""Hand model: FK against the SAH closed form, mimic joints, IK, bad descriptions."""
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.core.hand.model import load_hand, resolve_hand_path

L1, L2, L3 = 0.067816, 0.029980, 0.029


def closed_form(q1, q2, q3):
    """SAH_HAND.md fingertip centre in the finger base frame."""
    a = L1 * np.cos(q2) + L2 * np.cos(q2 + q3) + L3 * np.cos(q2 + 2 * q3)
    return np.array([-np.sin(q1) * a, np.cos(q1) * a,
                     -(L1 * np.sin(q2) + L2 * np.sin(q2 + q3) + L3 * np.sin(q2 + 2 * q3))])


@pytest.mark.parametrize('finger', ['thumb', 'fore', 'middle', 'ring'])
def test_sah_fk_matches_closed_form(finger):
    hand = load_hand('sah_right')
    f = next(f for f in hand.fingers if f.name == finger)
    rng = np.random.default_rng(0)
    for _ in range(5):
        values = rng.uniform(f.lower, f.upper)
        q = hand.with_finger(hand.rest_q, f, values)
        tip = hand.tip_position(q, f)
        jid = hand.model.getJointId(f.joints[0])
        base = hand.data.oMi[hand.model.parents[jid]] * hand.model.jointPlacements[jid]
        np.testing.assert_allclose(base.actInv(tip), closed_form(*values), atol=1e-9)


def test_mimic_joint_follows_and_jacobian_includes_it():
    hand = load_hand('sah_right')
    f = hand.fingers[1]
    q = hand.with_finger(hand.rest_q, f, np.array([0.1, 0.4, 0.7]))
    assert q[hand.joint_names.index('fore_j4')] == pytest.approx(0.7)
    jac = hand.tip_jacobian(q, f)
    eps = 1e-6
    q2 = hand.with_finger(q, f, np.array([0.1, 0.4, 0.7 + eps]))
    numeric = (hand.tip_position(q2, f) - hand.tip_position(q, f)) / eps
    np.testing.assert_allclose(jac[:, 2], numeric, atol=1e-5)


@pytest.mark.parametrize('name', ['sah_right', 'tri_finger'])
def test_ik_reaches_reachable_targets(name):
    hand = load_hand(name)
    rng = np.random.default_rng(1)
    for f in hand.fingers:
        for _ in range(5):
            goal = rng.uniform(f.lower + 0.1, f.upper - 0.1)
            target = hand.tip_position(hand.with_finger(hand.rest_q, f, goal), f)
            seed = np.clip(goal + rng.normal(0, 0.15, len(goal)), f.lower, f.upper)
            sol = hand.finger_ik(hand.rest_q, f, target, seed)
            assert sol is not None
            assert np.all(sol >= f.lower) and np.all(sol <= f.upper)
            reached = hand.tip_position(hand.with_finger(hand.rest_q, f, sol), f)
            assert np.linalg.norm(reached - target) < 5e-4


def test_ik_refuses_unreachable_target():
    hand = load_hand('sah_right')
    f = hand.fingers[0]
    assert hand.finger_ik(hand.rest_q, f, np.array([1.0, 1.0, 1.0]), hand.rest_q[f.cols]) is None


def test_thumb_first_and_held_joint():
    hand = load_hand('sah_right')
    assert hand.fingers[0].name == 'thumb'
    assert hand.rest_q[hand.joint_names.index('thumb_opposition')] == pytest.approx(np.pi / 2)
    assert pin.neutral(hand.model).shape == hand.rest_q.shape


def _write(tmp_path, text, urdf=None):
    desc = tmp_path / 'hand.yaml'
    src = resolve_hand_path('sah_right').parent
    text = text.replace('URDF', str(urdf or src / 'sah_right.urdf'))
    desc.write_text(text)
    return desc


GOOD = (resolve_hand_path('sah_right').read_text()
        .replace('urdf: sah_right.urdf', 'urdf: URDF'))


@pytest.mark.parametrize('edit,message', [
    (lambda t: t.replace('tip_link: ring_tip', 'tip_link: ring_nail'),
     "'ring_nail' is not a link"),
    (lambda t: t.replace('[ring_j1, ring_j2, ring_j3]', '[ring_j1, ring_j2, ring_jX]'),
     "joint 'ring_jX' is not a movable joint"),
    (lambda t: t.replace('root_link: palm', 'root_link: wrist'), "root_link 'wrist'"),
    (lambda t: t.replace('thumb: thumb', 'thumb: pinky'), "thumb 'pinky'"),
    (lambda t: t + '\nfingers: [unclosed\n', 'malformed YAML'),
    (lambda t: t.replace('tip_radius: 0.013}', 'tip_radius: -1}', 1), 'tip_radius must be'),
    (lambda t: t.replace('joint_margin: 0.1', 'joint_margin: 0.7'), "'joint_margin' must be"),
    (lambda t: t + '\nmimic: {ring_j3: {joint: ring_j2, gain: 1}}\n', "mimic 'ring_j3' must be"),
    (lambda t: t + '\nmimic: {ring_j3: {joint: ring_j2, multiplier: .nan}}\n',
     'must be finite numbers'),
    (lambda t: t + '\nmimic: {ring_j3: {joint: ring_j9}}\n', "mimic: 'ring_j9' is not a joint"),
])
def test_bad_descriptions_name_file_and_problem(tmp_path, edit, message):
    path = _write(tmp_path, edit(GOOD))
    with pytest.raises(PlannerInputError) as err:
        load_hand(path)
    assert message in str(err.value)
    assert str(path) in str(err.value)


def test_missing_urdf(tmp_path):
    path = _write(tmp_path, GOOD, urdf=tmp_path / 'none.urdf')
    with pytest.raises(PlannerInputError, match='cannot read URDF'):
        load_hand(path)


def test_degree_unit_leaves_prismatic_joints_in_metres(tmp_path):
    """angle_unit: degree converts revolute values only; a prismatic value stays metres."""
    src = resolve_hand_path('tri_finger').parent
    urdf = (src / 'tri_finger.urdf').read_text().replace('</robot>', (
        '<link name="slider"/><joint name="palm_slide" type="prismatic"><parent link="palm"/>'
        '<child link="slider"/><axis xyz="0 0 1"/>'
        '<limit lower="0" upper="0.05" effort="1" velocity="1"/></joint></robot>'))
    (tmp_path / 'hand.urdf').write_text(urdf)
    text = (src / 'tri_finger.yaml').read_text().replace('urdf: tri_finger.urdf',
                                                         f'urdf: {tmp_path / "hand.urdf"}')
    assert 'angle_unit: degree' in text and 'fixed_joints' not in text
    text += 'fixed_joints: {palm_slide: 0.01}\n'
    desc = tmp_path / 'hand.yaml'
    desc.write_text(text)
    hand = load_hand(desc)
    assert hand.rest_q[hand.joint_names.index('palm_slide')] == pytest.approx(0.01)


def test_a_finger_folded_onto_itself_collides(tmp_path):
    """Links of one finger are tested against each other, not only against other fingers."""
    import trimesh

    from grasp_planner_ros.core.search.models.collision import HandCollider
    source = Path(__file__).parents[3] / 'grasp_planner_ros/resources/hands/tri_finger'
    urdf = (source / 'tri_finger.urdf').read_text()
    j3 = '<joint name="finger_a_j3"'
    head, tail = urdf.split(j3)
    tail = tail.replace('upper="1.745329252"', 'upper="3.000000000"', 1)  # folds back
    (tmp_path / 'long.urdf').write_text(head + j3 + tail)
    (tmp_path / 'long.yaml').write_text((source / 'tri_finger.yaml').read_text().replace(
        'urdf: tri_finger.urdf', f'urdf: {tmp_path / "long.urdf"}'))
    hand = load_hand(tmp_path / 'long.yaml')
    far = trimesh.creation.icosphere(radius=0.01)
    far.apply_translation([10.0, 10.0, 10.0])  # the object is nowhere near
    collider = HandCollider(hand, far)
    finger = [f.name for f in hand.fingers].index('finger_a')
    names = list(hand.joint_names)
    q = np.array(hand.rest_q, dtype=float)
    straight = q.copy()
    q[names.index('finger_a_j3')] = 2.9
    folded = hand.link_poses(q)
    # Independent geometry: folded, the tip sphere (r 10 mm) reaches within the proximal
    # cylinder's radius (8 mm) of its axis, far from the palm.
    tip = folded['finger_a_tip'][:3, 3]
    prox = folded['finger_a_proximal']
    axis, origin = prox[:3, 1], prox[:3, 3]
    along = float(np.clip((tip - origin) @ axis, 0.0, 0.06))
    assert np.linalg.norm(tip - origin - along * axis) < 0.010 + 0.008
    assert not collider.finger_collides(np.eye(4), straight, finger, [])
    assert collider.finger_collides(np.eye(4), q, finger, [])


def test_a_mimic_entry_replaces_the_urdf_coupling(tmp_path):
    """The description's mimic sets a coupling the URDF has wrong (or lacks)."""
    entry = '\nmimic: {ring_j4: {joint: ring_j3, multiplier: 0.5, offset: 0.1}}\n'
    coupled = load_hand(_write(tmp_path, GOOD + entry))
    f = next(f for f in coupled.fingers if f.name == 'ring')
    q = coupled.with_finger(coupled.rest_q, f, np.array([0.0, 0.3, 0.8]))
    names = coupled.joint_names
    assert q[names.index('ring_j4')] == pytest.approx(0.5 * 0.8 + 0.1)
    assert coupled.mimic['ring_j4'].multiplier == pytest.approx(0.5)
    plain = load_hand('sah_right')
    assert plain.mimic['ring_j4'].multiplier == pytest.approx(1.0)


def test_free_postures_fold_fingers_within_limits():
    """Rest, open, then toward curled in, curled in, opened wide; mimics follow."""
    hand = load_hand('sah_right')
    postures = hand.free_postures
    np.testing.assert_array_equal(postures[0], hand.rest_q)
    np.testing.assert_array_equal(postures[1], hand.open_q)
    curled, wide = postures[-2], postures[-1]
    for f in hand.fingers:
        for k, col in enumerate(f.cols):
            if f.closing[k] == 0:  # abduction: stays at rest
                assert curled[col] == wide[col] == hand.rest_q[col]
                continue
            closed_end = f.upper[k] if f.closing[k] > 0 else f.lower[k]
            open_end = f.lower[k] if f.closing[k] > 0 else f.upper[k]
            assert curled[col] == pytest.approx(closed_end)
            assert wide[col] == pytest.approx(open_end)
    for q in postures:
        assert np.all(q >= hand.lower - 1e-12) and np.all(q <= hand.upper + 1e-12)
        again = q.copy()
        hand.apply_mimic(again)
        np.testing.assert_allclose(again, q, atol=1e-12)
