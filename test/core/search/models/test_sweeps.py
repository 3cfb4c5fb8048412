"""Closing sweeps: the first-touch maps against an independent FK and signed distances."""
from __future__ import annotations

from pathlib import Path

import numpy as np

from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.search.models.sweeps import build_sweep, column_configs
from grasp_planner_ros.core.search.models.workspace_cache import load_sweeps

from ....grasp_checker import link_poses, primitive_sdf, read_robot


def _signed_distance(robot, poses, links, point) -> float:
    """Smallest signed distance (m, negative inside) of a root-frame point to the links."""
    best = np.inf
    for link in links:
        for kind, attrib, origin in robot.shapes.get(link, []):
            m = poses[link] @ origin
            local = (np.asarray(point) - m[:3, 3]) @ m[:3, :3]
            best = min(best, float(primitive_sdf(kind, attrib, local[None])[0]))
    return best


def test_first_touch_map_marks_where_the_finger_first_covers_space():
    """A voxel's first step: the finger covers its centre then, and did not cover it before.

    The tri_finger's links are primitives: their signed distances are exact. Covered at
    step s means within a voxel (and a half, the map's point spacing) of the geometry;
    not covered at s - 1 means not deeper inside than that.
    """
    hand = load_hand('tri_finger')
    finger = hand.fingers[1]
    sweep = build_sweep(hand, 1)
    desc = hand.desc
    robot = read_robot(Path(desc.urdf), desc.urdf_args, desc.root_link)
    assert set(sweep.links) <= set(finger.links) and sweep.links
    first = sweep.first[0]
    cells = np.argwhere(first >= 1)
    rng = np.random.default_rng(3)
    chosen = cells[rng.choice(len(cells), size=min(120, len(cells)), replace=False)]
    slack = 1.5 * sweep.voxel * np.sqrt(3)
    for cell in chosen:
        step = int(first[tuple(cell)])
        centre = sweep.origin + (cell + 0.5) * sweep.voxel
        distances = []
        for s in (step, step - 1):
            q = hand.with_finger(hand.rest_q, finger, sweep.configs[0][s])
            poses = link_poses(robot, dict(zip(hand.joint_names, q.tolist())), np.eye(4))
            distances.append(_signed_distance(robot, poses, sweep.links, centre))
        assert distances[0] <= slack, (cell, step, distances)
        assert distances[1] >= -slack, (cell, step, distances)


def test_every_column_looked_up_at_once_answers_as_each_alone():
    """FingerSweep.first_touches (one cell index for every column) against first_touch."""
    hand = load_hand('ability_right')
    sweep = build_sweep(hand, 0, steps=10, columns=3)  # the thumb: a column per rotation
    rng = np.random.default_rng(6)
    top = sweep.origin + np.array(sweep.first[0].shape) * sweep.voxel
    points = sweep.origin - 0.01 + rng.random((5000, 3)) * (top - sweep.origin + 0.02)
    together = sweep.first_touches(points)
    assert len(together) == 3
    for column, steps in enumerate(together):
        alone = sweep.first_touch(column, points)
        assert steps.dtype == alone.dtype and np.array_equal(steps, alone)
        assert (alone >= 0).sum() > 50  # points the finger does cover, not only misses
    few = sweep.first_touches(points[:3])
    assert all(np.array_equal(f, sweep.first_touch(c, points[:3])) for c, f in enumerate(few))


def test_columns_close_from_the_open_posture_and_hold_the_abduction():
    """The thumb of the Ability: its rotation held per column, its flexion closing."""
    hand = load_hand('ability_right')
    thumb = hand.fingers[0]
    columns = column_configs(hand, thumb, steps=10, columns=3)
    assert len(columns) == 3
    flex = int(thumb.flex[0])
    rotation = 1 - flex
    for c in columns:
        assert np.ptp(c[:, rotation]) == 0  # held
        assert c[0, flex] == np.clip(hand.open_q[thumb.cols][flex], thumb.lower[flex],
                                     thumb.upper[flex])
        limit = thumb.upper[flex] if thumb.closing[flex] > 0 else thumb.lower[flex]
        assert c[-1, flex] == limit
    assert [c[0, rotation] for c in columns] == list(np.linspace(thumb.lower[rotation],
                                                                 thumb.upper[rotation], 3))
    assert len(column_configs(hand, hand.fingers[1], 10, 3)) == 1  # no abduction: one column


def test_sweeps_are_cached(tmp_path):
    hand = load_hand('ability_right')
    built = load_sweeps(hand, [1, 2], tmp_path)
    assert len(list((tmp_path / 'sweeps').glob('*.npz'))) == 1
    again = load_sweeps(hand, [1, 2], tmp_path)
    for i in (1, 2):
        assert again[i].links == built[i].links
        assert all(np.array_equal(a, b) for a, b in zip(again[i].first, built[i].first))
        assert np.array_equal(again[i].surfaces[0], built[i].surfaces[0])
