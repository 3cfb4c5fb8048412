"""Algorithm 1: spheres inside the finger workspace, biggest first, near the lab figures."""
import numpy as np
import pytest

from grasp_planner_ros.core.hand.model import IK_DAMPING, load_hand
from grasp_planner_ros.core.search.models.workspace import (WorkspaceParams, finger_workspace,
                                                            grasp_centre, hand_workspaces)


LAB = WorkspaceParams(range_margin=0.05, max_spheres=64, min_radius=0.004)


@pytest.fixture(scope='module')
def sah():
    hand = load_hand('sah_right')
    return hand, hand_workspaces(hand, WorkspaceParams())


def test_sah_sphere_set_matches_lab_figures():
    """With the lab's settings (about 51 spheres down to 3.9 mm) the figures match."""
    hand = load_hand('sah_right')
    workspaces = hand_workspaces(hand, LAB)
    middle = workspaces[[f.name for f in hand.fingers].index('middle')]
    assert 40 <= len(middle.radii) <= 70
    assert 0.014 <= middle.radii[0] <= 0.022
    assert middle.radii[-1] >= LAB.min_radius
    assert np.all(np.diff(middle.radii) <= 1e-12)
    f = hand.fingers[[f.name for f in hand.fingers].index('middle')]
    jid = hand.model.getJointId(f.joints[0])
    hand.tip_position(hand.rest_q, f)
    base = hand.data.oMi[hand.model.parents[jid]] * hand.model.jointPlacements[jid]
    local = base.actInv(middle.centres[0])
    # Signed, per axis: measured (0.0014, 0.0807, -0.0742) against the lab's
    # (0.0014, 0.0809, -0.0672); the lab's sampling of the ranges is not known exactly.
    lab = np.array([0.0014, 0.0809, -0.0672])
    assert np.all(np.abs(local - lab) <= [0.002, 0.002, 0.008]), local


def test_voxel_lookup_finds_the_biggest_containing_sphere(sah):
    _, workspaces = sah
    w = workspaces[1]
    rng = np.random.default_rng(2)
    pts = w.centres[rng.integers(0, len(w.radii), 500)] + rng.normal(0, 0.01, (500, 3))
    d = np.linalg.norm(pts[:, None] - w.centres[None], axis=2) <= w.radii[None]
    exact = np.where(d.any(axis=1), np.argmax(d, axis=1), -1)
    found = w.sphere_of(pts)
    assert np.all(found[found >= 0] == exact[found >= 0])
    assert np.mean(found == exact) > 0.97


def test_spheres_do_not_overlap_and_hold_reachable_points(sah):
    hand, workspaces = sah
    f, w = hand.fingers[1], workspaces[1]
    gaps = np.linalg.norm(w.centres[:, None] - w.centres[None], axis=2) - \
        (w.radii[:, None] + w.radii[None])
    np.fill_diagonal(gaps, 1.0)
    assert gaps.min() > -1e-9
    rng = np.random.default_rng(0)
    for c, r in zip(w.centres[:10], w.radii[:10]):
        target = c + rng.normal(size=3) * r / 3 / np.sqrt(3)
        seed = w.reach.configs[w.reach.nearest(target[None])[0]]
        assert hand.finger_ik(hand.rest_q, f, target, seed) is not None


def test_second_hand_and_grasp_centre_is_reachable():
    hand = load_hand('tri_finger')
    workspaces = hand_workspaces(hand, WorkspaceParams())
    centre = grasp_centre(workspaces)
    for w in workspaces:
        assert len(w.radii) > 20
        assert np.min(np.linalg.norm(w.reach.points - centre, axis=1)) < 0.02


def test_sphere_count_is_bounded():
    hand = load_hand('tri_finger')
    w = finger_workspace(hand, hand.fingers[0], WorkspaceParams(max_spheres=5))
    assert len(w.radii) == 5


@pytest.mark.parametrize('name', ['sah_right', 'tri_finger'])
def test_reach_map_holds_what_the_finger_reaches(name):
    """Tips of random configurations over the full ranges fall in mapped voxels, and each
    voxel's seed is a real configuration whose tip lies in that voxel."""
    hand = load_hand(name)
    rng = np.random.default_rng(3)
    for f, w in zip(hand.fingers, hand_workspaces(hand, WorkspaceParams())):
        m = w.reach
        values = f.lower + rng.random((400, len(f.cols))) * (f.upper - f.lower)
        tips = np.array([hand.tip_position(hand.with_finger(hand.rest_q, f, v), f)
                         for v in values])
        assert np.mean(m.lookup(tips) >= 0) > 0.98
        for i in rng.integers(0, len(m.points), 30):
            tip = hand.tip_position(hand.with_finger(hand.rest_q, f, m.configs[i]), f)
            np.testing.assert_allclose(tip, m.points[i], atol=1e-9)
            assert m.lookup(tip[None])[0] == i
            jac = hand.tip_jacobian(hand.with_finger(hand.rest_q, f, m.configs[i]), f)
            np.testing.assert_allclose(m.jacobians[i], jac, atol=1e-9)
            # the cached first IK step: damped least squares J^T (J J^T + damping)^-1
            np.testing.assert_allclose(m.steps[i], jac.T @ np.linalg.inv(jac @ jac.T + IK_DAMPING),
                                       rtol=1e-6, atol=1e-9)
        far = w.centres[0] + np.array([1.0, 0.0, 0.0])
        assert m.lookup(far[None])[0] == -1


def test_reach_map_seeds_make_the_ik_converge(sah):
    hand, workspaces = sah
    rng = np.random.default_rng(4)
    f, m = hand.fingers[2], workspaces[2].reach
    values = f.lower + rng.random((100, len(f.cols))) * (f.upper - f.lower)
    solved = 0
    for v in values:
        target = hand.tip_position(hand.with_finger(hand.rest_q, f, v), f)
        index = m.lookup(target[None])[0]
        assert np.linalg.norm(m.points[index] - target) < 2 * m.voxel
        sol = hand.finger_ik(hand.rest_q, f, target, m.configs[index], iterations=3)
        solved += sol is not None
    assert solved >= 97


def test_a_low_dof_finger_map_holds_a_tube_around_its_curve():
    """A one-joint finger's tip runs on a curve: the map holds the voxels near it, each
    with the curve sample nearest, so a candidate a few mm off the curve finds a seed."""
    hand = load_hand('ability_right')
    f = next(f for f in hand.fingers if f.name == 'index')
    assert len(f.cols) == 1
    m = finger_workspace(hand, f, WorkspaceParams()).reach
    values = np.linspace(f.lower[0], f.upper[0], 2000)[:, None]
    curve = np.array([hand.tip_position(hand.with_finger(hand.rest_q, f, v), f)
                      for v in values])
    for i in range(0, len(m.points), max(1, len(m.points) // 20)):  # seeds lie on it
        tip = hand.tip_position(hand.with_finger(hand.rest_q, f, m.configs[i]), f)
        np.testing.assert_allclose(tip, m.points[i], atol=1e-9)
    rng = np.random.default_rng(5)
    pick = curve[rng.integers(0, len(curve), 300)]
    off = rng.normal(size=(300, 3))
    off *= (1.5 * m.voxel * rng.random(300) / np.linalg.norm(off, axis=1))[:, None]
    seeds = m.lookup(pick + off)
    assert np.all(seeds >= 0)  # within 1.5 voxels of the curve: always a seed
    assert np.all(np.linalg.norm(m.points[seeds] - (pick + off), axis=1) < 3 * m.voxel)
    far = pick + 4 * m.voxel * off / np.linalg.norm(off, axis=1)[:, None]
    assert np.mean(m.lookup(far) >= 0) < 0.5
