"""Candidates (Algorithm 2's queries): each workspace model's, best aligned first."""
import numpy as np
import pytest

from grasp_planner_ros.core.base.voxels import CoveringGrid
from grasp_planner_ros.core.search.contact_search._candidates import FingerSeeds
from grasp_planner_ros.core.search.contact_search._candidates import near_in_frames
from grasp_planner_ros.core.search.models.workspace import reach_union

from ...conftest import PARAMS, frames_of


def test_candidates_lie_in_their_model_and_come_best_aligned_first(planners):
    checked = 0
    for model, planner in planners.items():
        finder = planner.search.finder
        for i, rot, trans in frames_of(planner):
            pools = finder.frame_pools([planner.frames.palm_pose(i)])
            for fi, finger in enumerate(planner.hand.fingers):
                ws = planner.workspaces[fi]
                pool = pools.pool(0, fi)
                # The compiled loop's order, the first max_candidates (what it tries).
                placer = planner.search._placers[fi]
                order = placer.order(pool.cos, pool.inverted, None, pool.sphere)
                assert sorted(order.tolist()) == list(range(len(pool.samples)))
                chosen = order[:PARAMS.max_candidates]
                samples, targets, seeds = (pool.samples[chosen], pool.targets[chosen],
                                           pool.seeds[chosen])
                assert len(samples) <= PARAMS.max_candidates
                if not len(samples):
                    continue
                checked += len(samples)
                smp = planner.obj.samples
                # Targets are the samples' fingertip centres, in the root frame.
                centres = smp.points[samples] + finger.tip_radius * smp.normals[samples]
                np.testing.assert_allclose(targets, (centres - trans) @ rot, atol=1e-12)
                if model == 'spheres':
                    d = np.linalg.norm(targets[:, None] - ws.centres[None], axis=2)
                    assert np.all((d <= ws.radii[None]).any(axis=1))
                else:
                    assert np.all(ws.reach.lookup(targets) == seeds)
                cos = np.einsum('ij,ij->i', ws.reach.axes[seeds],
                                -(smp.normals[samples] @ rot))
                assert np.all(cos >= finder.min_cos - 1e-12)
                assert np.all(np.diff(cos) <= 1e-12)
    assert checked > 1000


def test_the_compiled_seed_screen_keeps_what_the_reach_map_and_the_cosine_keep(planners):
    """candidates.cpp's FingerSeeds against the finger's own reach map, looked up in numpy."""
    planner = planners['reach']
    finder, ws = planner.search.finder, planner.workspaces[1]
    rng = np.random.default_rng(4)
    reach = ws.reach.points[rng.integers(len(ws.reach.points), size=20000)]
    local = reach + rng.normal(scale=0.005, size=reach.shape)  # in and out of the reach
    inverted = rng.normal(size=(20000, 3))
    inverted /= np.linalg.norm(inverted, axis=1)[:, None]
    seed = ws.reach.lookup(local)  # the clamped look-up of the map itself
    cos = np.einsum('ij,ij->i', ws.reach.axes[seed], inverted)
    expected = np.flatnonzero((seed >= 0) & (cos >= finder.min_cos))
    grid = CoveringGrid(ws.reach.grid, ws.reach.origin, ws.reach.voxel, local.min(axis=0),
                        local.max(axis=0), -1)
    screen = FingerSeeds(grid.values.astype(np.int32), grid.origin, grid.voxel, *grid.strides,
                         ws.reach.axes)
    keep, seeds, cosines = screen.eligible(local, inverted, finder.min_cos)
    assert 100 < len(keep) < len(local)
    np.testing.assert_array_equal(keep, expected)
    np.testing.assert_array_equal(seeds, seed[expected])
    np.testing.assert_allclose(cosines, cos[expected], rtol=0, atol=1e-15)
    with pytest.raises(IndexError, match='beyond the covering grid'):
        screen.eligible(grid.origin - 1.0 + np.zeros((1, 3)), inverted[:1], 0.0)
    with pytest.raises(ValueError, match='positive voxel'):
        FingerSeeds(grid.values.astype(np.int32), grid.origin, 0.0, *grid.strides,
                    ws.reach.axes)


def test_samples_move_to_the_hand_frames_and_the_unreached_ones_drop(planners):
    """near_in_frames against numpy: x R - t R per frame, the reach maps' union kept."""
    planner = planners['reach']
    finder = planner.search.finder
    m = len(planner.frames.quaternions)
    position = len(planner.frames.positions) // 2
    poses = np.array([planner.frames.palm_pose(position * m + i) for i in range(m)])
    rots, trans = poses[:, :3, :3], poses[:, :3, 3]
    rows = np.ascontiguousarray(rots.reshape(-1, 9))
    finder.near_batch(rots, trans)
    near, centres, normals = next(iter(finder._near_at[1].values()))  # the tree's answer
    entry, local, inverted, frame = near_in_frames(centres, normals, rows, trans, None)
    n = len(centres)
    assert np.array_equal(frame, np.repeat(np.arange(m), n))  # none dropped, frame-major
    assert np.array_equal(entry, np.tile(np.arange(n), m))
    moved = np.einsum('nk,mkj->mnj', centres, rots) - np.einsum('mk,mkj->mj', trans, rots)[:, None]
    np.testing.assert_allclose(local, moved.reshape(-1, 3), rtol=0, atol=1e-15)
    np.testing.assert_allclose(inverted, -np.einsum('nk,mkj->mnj', normals, rots).reshape(-1, 3),
                               rtol=0, atol=1e-15)
    # With the union: the entries in its cells (a superset of every finger's own map).
    grid, origin, voxel = reach_union([ws.reach for ws in planner.workspaces])
    union = CoveringGrid(grid, origin, voxel, finder.centre - finder.reach_radius,
                         finder.centre + finder.reach_radius, False)
    x, y, z = ((local - union.origin) * (1.0 / union.voxel)).astype(np.intp).T
    inside = union.values[x * union.strides[0] + y * union.strides[1] + z]
    kept = near_in_frames(centres, normals, rows, trans, finder._union)
    assert 0 < inside.sum() < len(local)
    assert np.array_equal(kept[0], entry[inside]) and np.array_equal(kept[3], frame[inside])
    reached = np.zeros(len(local), dtype=bool)
    for ws in planner.workspaces:
        reached |= ws.reach.lookup(local) >= 0
    assert reached.any() and not np.any(reached & ~inside)
    with pytest.raises(ValueError, match='disagree'):
        near_in_frames(centres, normals[:5], np.zeros((1, 9)), np.zeros((1, 3)), None)
