"""Candidate pools: a batch's entries come back frame by frame, in their order."""
import numpy as np

from grasp_planner_ros.core.search.contact_search.pools import FramePools, Pool


def test_frame_pools_slice_each_frame_out():
    frame = np.array([0, 0, 2, 2, 2, 3])  # frame 1 has no candidate
    n = len(frame)
    pool = Pool(np.arange(n) + 10, np.arange(3 * n, dtype=float).reshape(n, 3),
                np.arange(n) + 100, -np.arange(3 * n, dtype=float).reshape(n, 3),
                np.linspace(0, 1, n), None)
    batch = FramePools([pool], [frame], 4)
    assert batch.pool(0, 0).samples.tolist() == [10, 11]
    assert len(batch.pool(1, 0).samples) == 0
    third = batch.pool(2, 0)
    assert third.samples.tolist() == [12, 13, 14] and third.seeds.tolist() == [102, 103, 104]
    np.testing.assert_array_equal(third.targets, pool.targets[2:5])
    np.testing.assert_array_equal(third.inverted, pool.inverted[2:5])
    assert batch.pool(3, 0).cos.tolist() == [1.0] and batch.pool(3, 0).sphere is None
    assert [batch.count(k, 0) for k in range(4)] == [2, 0, 3, 1]


def test_without_drops_samples_frame_by_frame_in_one_pass():
    frame = np.array([0, 0, 2, 2, 2, 3])
    n = len(frame)
    samples = np.array([5, 1, 5, 2, 3, 1])
    pool = Pool(samples, np.arange(3 * n, dtype=float).reshape(n, 3), np.arange(n) + 100,
                -np.arange(3 * n, dtype=float).reshape(n, 3), np.linspace(0, 1, n),
                np.arange(n) + 7)
    batch = FramePools([pool], [frame], 4)
    drop = np.zeros(8, dtype=bool)
    drop[[1, 3]] = True  # sample 1 (frames 0 and 3) and sample 3 (frame 2)
    fewer = batch.without(drop)
    for k in range(4):
        want = batch.pool(k, 0).where(~drop[batch.pool(k, 0).samples])
        got = fewer.pool(k, 0)
        for name in ('samples', 'targets', 'seeds', 'inverted', 'cos', 'sphere'):
            np.testing.assert_array_equal(getattr(got, name), getattr(want, name))
    assert [fewer.count(k, 0) for k in range(4)] == [1, 0, 2, 0]
    assert fewer.pool(2, 0).samples.tolist() == [5, 2]
