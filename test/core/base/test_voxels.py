"""Voxel look-ups: a grid grown to hold a box answers as the clamped look-up does."""
import numpy as np

from grasp_planner_ros.core.base.voxels import CoveringGrid, voxel_index, voxel_values


def _look_up(covering, points):
    """The look-up CoveringGrid's doc gives (candidates.cpp makes it in C++)."""
    x, y, z = ((points - covering.origin) * (1.0 / covering.voxel)).astype(np.intp).T
    return covering.values[x * covering.strides[0] + y * covering.strides[1] + z]


def test_covering_grid_answers_like_the_clamped_lookup_in_its_box():
    rng = np.random.default_rng(3)
    grid = np.full((9, 7, 8), -1, dtype=np.int32)
    inner = rng.random((7, 5, 6)) < 0.4  # the outer layer stays empty, as in the maps
    grid[1:-1, 1:-1, 1:-1][inner] = np.arange(int(inner.sum()), dtype=np.int32)
    origin, voxel = np.array([-0.01, 0.02, -0.03]), 0.004
    lo, hi = origin - 0.01, origin + 0.01 + np.array(grid.shape) * voxel
    covering = CoveringGrid(grid, origin, voxel, lo, hi, -1)
    points = lo + rng.random((20000, 3)) * (hi - lo)
    expected = voxel_values(grid, origin, voxel, points)
    assert np.array_equal(_look_up(covering, points), expected)
    assert (expected >= 0).sum() > 500  # the test reaches filled cells, not just empty ones


def test_covering_grid_keeps_a_grid_bigger_than_the_box():
    grid = np.zeros((5, 5, 5), dtype=bool)
    grid[2, 2, 2] = True
    covering = CoveringGrid(grid, np.zeros(3), 1.0, np.full(3, 2.2), np.full(3, 2.8), False)
    assert covering.values.size == 125 and covering.values.sum() == 1
    assert _look_up(covering, np.array([[2.5, 2.5, 2.5], [1.5, 2.5, 2.5]])).tolist() == \
        [True, False]


def test_a_few_points_get_the_values_many_points_get():
    """voxel_values' plain-Python path (a link's few shapes) equals its numpy path."""
    rng = np.random.default_rng(4)
    grid = rng.integers(-1, 50, size=(6, 9, 7)).astype(np.int32)
    origin, voxel = np.array([0.01, -0.02, 0.0]), 0.003
    points = origin - 0.01 + rng.random((400, 3)) * (np.array(grid.shape) * voxel + 0.02)
    many = voxel_values(grid, origin, voxel, points)  # clamped onto the border cells too
    few = np.concatenate([voxel_values(grid, origin, voxel, points[i:i + 4])
                          for i in range(0, 400, 4)])
    assert few.dtype == many.dtype and np.array_equal(few, many)
    assert voxel_values(grid, origin, voxel, points[0]).shape == (1,)


def test_one_index_looks_up_every_grid_of_one_placement():
    """voxel_index: the cells voxel_values reads, inside, outside and on the border."""
    rng = np.random.default_rng(5)
    grids = [rng.integers(-1, 40, size=(5, 8, 6)).astype(np.int16) for _ in range(3)]
    origin, voxel = np.array([-0.02, 0.0, 0.01]), 0.0025
    points = origin - 0.005 + rng.random((3000, 3)) * (np.array((5, 8, 6)) * voxel + 0.01)
    points[:4] = origin + np.array([[0, 0, 0], [5, 8, 6], [-1e-12, 0, 0], [4.999, 7.999, 5.999]]
                                   ) * voxel
    index = voxel_index(grids[0].shape, origin, voxel, points)
    for grid in grids:
        assert np.array_equal(grid.ravel()[index], voxel_values(grid, origin, voxel, points))
