"""Frames drawn for a resting pose: the approach down at the table, over the footprint."""
import numpy as np
import pytest
import trimesh

from grasp_planner_ros.core.objects.supports import stable_supports
from grasp_planner_ros.core.search.sampling import support_frames as sf


def _flat_box() -> trimesh.Trimesh:
    """A 10 x 4 x 2 cm box, turned 30 degrees about z and moved off the origin."""
    box = trimesh.creation.box((0.10, 0.04, 0.02))
    box.apply_transform(trimesh.transformations.rotation_matrix(np.radians(30), (0, 0, 1)))
    box.apply_translation((0.01, -0.02, 0.03))
    return box


def test_the_footprint_axes_follow_the_long_side():
    box = _flat_box()
    up = np.array([0.0, 0.0, 1.0])
    long, short = sf.footprint_axes(box.vertices, up)
    turned = np.array([np.cos(np.radians(30)), np.sin(np.radians(30)), 0.0])
    assert abs(long @ turned) == pytest.approx(1.0, abs=1e-9)
    assert abs(short @ turned) == pytest.approx(0.0, abs=1e-9)
    assert short @ up == pytest.approx(0.0, abs=1e-12)


def test_every_orientation_points_the_approach_down_at_the_table():
    up = np.array([0.0, 0.0, 1.0])
    long = np.array([1.0, 0.0, 0.0])
    axis = np.array([0.3, 0.1, 0.9])
    axis /= np.linalg.norm(axis)
    rotations = sf.approach_rotations(axis, up, long)
    tilts = [t for t in sf.TILTS_DEG for _ in range(1 if t == 0 else sf.SIDES)]
    assert len(rotations) == len(tilts) * sf.ROLLS
    for rot in rotations:
        np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-12)
        assert np.linalg.det(rot) == pytest.approx(1.0)
    down = np.degrees(np.arccos(np.clip(-(rotations @ axis) @ up, -1, 1)))
    np.testing.assert_allclose(down, np.repeat(tilts, sf.ROLLS), atol=1e-5)
    # straight down: the rolls turn the hand about the vertical in equal steps
    flat = rotations[:sf.ROLLS]
    first = flat @ np.cross(axis, np.eye(3)[np.argmin(np.abs(axis))])
    angles = np.degrees(np.arctan2(first[:, 1], first[:, 0]))
    steps = np.diff(np.unwrap(np.radians(angles)))
    np.testing.assert_allclose(np.abs(steps), 2 * np.pi / sf.ROLLS, atol=1e-9)


def test_the_grasp_centre_sits_over_the_footprint_below_the_top():
    box = _flat_box()
    support = stable_supports(box, 1)[0]  # a 10 x 4 cm face
    centre = np.array([0.02, 0.0, 0.1])
    axis = centre / np.linalg.norm(centre)
    groups = sf.support_frames(box.vertices, support, axis, centre)
    assert len(groups) == len(sf.SPOTS) * len(sf.HEIGHT_SHARES)
    height = float(np.ptp(support.heights(box.vertices)))
    assert height == pytest.approx(0.02)
    per_position = (1 + sf.SIDES * (len(sf.TILTS_DEG) - 1)) * sf.ROLLS
    levels = []
    for poses in groups:
        assert len(poses) == per_position
        points = np.array([p[:3, :3] @ centre + p[:3, 3] for p in poses])
        np.testing.assert_allclose(points, points[:1].repeat(len(points), axis=0), atol=1e-12)
        levels.append(support.heights(points[:1])[0] / height)
        assert box.contains(points[:1])[0]  # over the box, inside it
        palms = np.array([p[:3, 3] for p in poses])
        assert np.all(support.heights(palms) > height)  # the palm above the object
    np.testing.assert_allclose(sorted(set(np.round(levels, 9))), sf.HEIGHT_SHARES)


def test_only_probable_low_poses_get_frames():
    box = _flat_box()
    flat, side = stable_supports(box, 3)[0], stable_supports(box, 3)[2]
    assert sf.has_frames(box.vertices, flat)  # 2 cm high
    tall = trimesh.creation.box((0.10, 0.10, 0.10))  # 10 cm high on every face
    assert not sf.has_frames(tall.vertices, stable_supports(tall, 1)[0])
    unlikely = type(side)(side.up, side.height, sf.MIN_PROBABILITY / 2)
    assert not sf.has_frames(box.vertices, unlikely)


def test_a_coarse_grid_gets_fewer_rolls_never_fewer_than_four():
    per_roll = len(sf.SPOTS) * len(sf.HEIGHT_SHARES) * (1 + sf.SIDES * (len(sf.TILTS_DEG) - 1))
    assert sf.rolls(60 * 60) == sf.ROLLS == 12
    assert sf.rolls(20 * 36) == sf.MIN_ROLLS == 4
    assert sf.rolls(2 * per_roll * 7) == 7
    up, long = np.array([0.0, 0.0, 1.0]), np.array([1.0, 0.0, 0.0])
    axis = np.array([0.0, 0.0, 1.0])
    four = sf.approach_rotations(axis, up, long, 4)[:4]  # straight down, 90 degrees apart
    sideways = four @ np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(np.abs(sideways @ long), [1, 0, 1, 0], atol=1e-12)
