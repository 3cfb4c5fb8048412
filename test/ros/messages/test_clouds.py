"""PointCloud2 <-> numpy against ROS 2's own sensor_msgs_py (test set-up: ros_sources).

Clouds are made by sensor_msgs_py.point_cloud2.create_cloud in the layouts drivers
publish (packed float32 x y z, x y z with rgb and intensity, float64, organised with
missing points, big-endian) and read back by both readers; padded rows (row_step over
width x point_step), which sensor_msgs_py does not read, against the points written.
"""
import numpy as np
import pytest
from sensor_msgs.msg import PointCloud2, PointField
from sensor_msgs_py import point_cloud2
from std_msgs.msg import Header

from grasp_planner_ros.ros.messages.clouds import CloudError, cloud_xyz, is_empty, xyz_cloud

RNG = np.random.default_rng(5)
HEADER = Header(frame_id='camera')
F32, F64 = PointField.FLOAT32, PointField.FLOAT64


def fields(layout) -> list[PointField]:
    return [PointField(name=n, offset=o, datatype=t, count=1) for n, o, t in layout]


def reference(cloud: PointCloud2) -> np.ndarray:
    """x, y, z by sensor_msgs_py, NaN rows skipped, as float64."""
    rows = point_cloud2.read_points(cloud, field_names=('x', 'y', 'z'), skip_nans=True)
    return np.column_stack([rows['x'], rows['y'], rows['z']]).astype(float)


LAYOUTS = {
    'xyz32': [('x', 0, F32), ('y', 4, F32), ('z', 8, F32)],
    'xyz rgb intensity, padded': [('x', 0, F32), ('y', 4, F32), ('z', 8, F32),
                                  ('rgb', 16, F32), ('intensity', 20, F32)],
    'xyz64': [('x', 0, F64), ('y', 8, F64), ('z', 16, F64)],
    'z first, mixed': [('z', 0, F64), ('intensity', 8, F32), ('x', 12, F32), ('y', 16, F64)],
}


@pytest.mark.parametrize('name', LAYOUTS)
def test_layouts_read_as_sensor_msgs_py_reads_them(name):
    layout = fields(LAYOUTS[name])
    values = RNG.normal(0, 1, (300, len(layout)))
    values[::17, 0] = np.nan  # missing depth
    cloud = point_cloud2.create_cloud(HEADER, layout, [tuple(v) for v in values])
    ours = cloud_xyz(cloud)
    assert ours.shape == (300 - len(values[::17]), 3)
    assert ours == pytest.approx(reference(cloud), rel=1e-6)


@pytest.mark.parametrize('padding', [0, 4])
def test_organised_big_endian_cloud_with_and_without_row_padding(padding):
    points = RNG.normal(0, 1, (6, 8, 3)).astype('>f4')
    points[2, 3] = np.nan
    step, width, height = 12, 8, 6
    rows = np.zeros((height, width * step + padding), dtype=np.uint8)
    rows[:, :width * step] = points.reshape(height, -1).view(np.uint8)
    cloud = PointCloud2(header=HEADER, height=height, width=width, is_bigendian=True,
                        fields=fields(LAYOUTS['xyz32']), point_step=step,
                        row_step=width * step + padding, data=rows.tobytes(), is_dense=False)
    ours = cloud_xyz(cloud)
    expected = points.reshape(-1, 3).astype(float)
    assert ours == pytest.approx(expected[np.isfinite(expected).all(axis=1)], rel=1e-6)
    if not padding:  # sensor_msgs_py reads rows back to back: it ignores row_step
        assert ours == pytest.approx(reference(cloud), rel=1e-6)


def test_xyz_cloud_round_trip_and_empty():
    points = RNG.normal(0, 1, (50, 3))
    cloud = xyz_cloud(points, HEADER)
    assert reference(cloud) == pytest.approx(points, rel=1e-6)
    assert cloud_xyz(cloud) == pytest.approx(points, rel=1e-6)
    assert is_empty(PointCloud2()) and not is_empty(cloud)
    assert cloud_xyz(xyz_cloud(np.zeros((0, 3)), HEADER)).shape == (0, 3)


def test_malformed_clouds_name_the_field():
    good = xyz_cloud(RNG.normal(0, 1, (10, 3)), HEADER)

    def broken(**change):
        c = xyz_cloud(RNG.normal(0, 1, (10, 3)), HEADER)
        for k, v in change.items():
            setattr(c, k, v)
        return c

    cases = [(broken(fields=fields([('x', 0, F32), ('y', 4, F32)])), 'no z field'),
             (broken(fields=fields([('x', 0, PointField.INT16), ('y', 4, F32),
                                    ('z', 8, F32)])), 'field x has datatype 3'),
             (broken(point_step=8, row_step=80), 'does not fit in point_step 8'),
             (broken(row_step=130), 'data holds 120 bytes'),
             (broken(data=bytes(good.data)[:-4]), 'data holds 116 bytes'),
             (broken(row_step=60), 'row_step 60 is less than width x point_step')]
    for cloud, problem in cases:
        with pytest.raises(CloudError, match=problem):
            cloud_xyz(cloud)
