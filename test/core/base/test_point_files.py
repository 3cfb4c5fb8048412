"""Point cloud files: PLY, PCD and .npy read back as written by their own libraries."""
import numpy as np
import pytest
import trimesh
from pypcd4 import Encoding, PointCloud

from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.core.base.point_files import read_points

POINTS = np.random.default_rng(3).normal(0, 0.1, (500, 3)).astype(np.float32)


@pytest.mark.parametrize('encoding', [Encoding.ASCII, Encoding.BINARY,
                                      Encoding.BINARY_COMPRESSED])
def test_pcd_in_every_encoding_with_missing_points(tmp_path, encoding):
    points = POINTS.copy()
    points[::50] = np.nan  # an organised cloud's missing depth
    path = tmp_path / 'cloud.pcd'
    PointCloud.from_xyz_points(points).save(path, encoding=encoding)
    read = read_points(path)
    assert read.shape == (490, 3) and read.dtype == np.float64
    assert read == pytest.approx(points[np.isfinite(points).all(axis=1)], abs=1e-6)


def test_pcd_with_more_fields(tmp_path):
    path = tmp_path / 'cloud.pcd'
    rgb = np.random.default_rng(1).integers(0, 2 ** 24, (len(POINTS), 1)).astype(np.float32)
    PointCloud.from_xyzi_points(np.hstack([POINTS, rgb])).save(path)
    assert read_points(path) == pytest.approx(POINTS, abs=1e-6)


@pytest.mark.parametrize('encoding', ['ascii', 'binary'])
def test_ply_both_encodings(tmp_path, encoding):
    path = tmp_path / 'cloud.ply'
    trimesh.PointCloud(POINTS).export(path, encoding=encoding)
    assert read_points(path) == pytest.approx(POINTS, abs=1e-6)


def test_npy(tmp_path):
    np.save(tmp_path / 'cloud.npy', POINTS.astype(np.float64))
    assert read_points(tmp_path / 'cloud.npy') == pytest.approx(POINTS, abs=1e-6)


def test_bad_files_name_the_file_and_the_problem(tmp_path):
    cases = {'cloud.xyz': 'unknown point cloud format', 'missing.pcd': 'no such file'}
    for name, problem in cases.items():
        with pytest.raises(PlannerInputError, match=problem) as err:
            read_points(tmp_path / name)
        assert name in str(err.value)
    (tmp_path / 'garbage.pcd').write_text('not a point cloud')
    with pytest.raises(PlannerInputError, match='cannot read it as PCD') as err:
        read_points(tmp_path / 'garbage.pcd')
    assert '\n' not in str(err.value)
    np.save(tmp_path / 'flat.npy', np.zeros((10, 2)))
    with pytest.raises(PlannerInputError, match='N x 3'):
        read_points(tmp_path / 'flat.npy')
    np.save(tmp_path / 'nan.npy', np.full((10, 3), np.nan))
    with pytest.raises(PlannerInputError, match='no finite point'):
        read_points(tmp_path / 'nan.npy')
    np.save(tmp_path / 'text.npy', np.array([['a', 'b', 'c']]))
    with pytest.raises(PlannerInputError, match='N x 3 numbers'):
        read_points(tmp_path / 'text.npy')
