"""The incremental SO(3) grid: unit quaternions, dispersion per level, prefixes."""
import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from grasp_planner_ros.core.search.sampling.so3_grid import (healpix_nest_centres, level_for,
                                                             so3_grid)

RANDOM = Rotation.random(20000, random_state=3).as_quat()


def dispersion(grid: np.ndarray) -> float:
    """Largest distance arccos|q.q'| of a random rotation to its nearest grid point."""
    return float(np.arccos(np.clip(np.abs(RANDOM @ grid.T).max(axis=1), 0, 1)).max())


@pytest.mark.parametrize('count,bound', [(72, 0.50), (576, 0.25), (4608, 0.12)])
def test_dispersion_halves_per_level(count, bound):
    assert dispersion(so3_grid(count)) < bound


def test_prefix_between_levels_is_well_spread():
    assert dispersion(so3_grid(300)) < dispersion(so3_grid(72))
    assert dispersion(so3_grid(30)) < 1.0


def test_unit_distinct_deterministic():
    g = so3_grid(576)
    assert np.allclose(np.linalg.norm(g, axis=1), 1.0)
    dots = np.abs(g @ g.T)
    np.fill_diagonal(dots, 0)
    assert dots.max() < 0.999
    assert np.array_equal(g, so3_grid(576))


def test_level_sizes():
    assert [level_for(n) for n in (1, 72, 73, 576, 577, 4608)] == [0, 0, 1, 1, 2, 2]


def test_healpix_centres_have_equal_area_rings():
    theta, _ = healpix_nest_centres(1, np.arange(12))
    z = np.round(np.cos(theta), 6)
    assert sorted(set(z)) == [-0.666667, 0.0, 0.666667]


def test_bad_count():
    with pytest.raises(ValueError):
        so3_grid(0)
