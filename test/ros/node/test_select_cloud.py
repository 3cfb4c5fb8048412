"""~/select_grasps with a depth camera's PointCloud2 over real DDS, and its recording.

The scene: the test box (8 cm, at z = 0.5) on a table, a wall beside it. The cloud holds
points on the box (the object's own: not obstacles), on the table, on the wall's face and
missing ones (NaN), as a camera driver publishes them (sensor_msgs_py.create_cloud).
"""
from __future__ import annotations

import hashlib

import numpy as np
import pytest
import rclpy
from geometry_msgs.msg import Pose
from grasp_planner_interfaces.srv import SelectGrasps
from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
from rcl_interfaces.srv import SetParameters
from sensor_msgs.msg import PointField
from sensor_msgs_py import point_cloud2
from shape_msgs.msg import SolidPrimitive
from std_msgs.msg import Header

from ..conftest import NodeProcess, call, wait_for_service, write_params
from .test_select import request

WALL_X = 0.05  # the wall's face towards the box (the box spans x in [-0.03, 0.03])


def scene_points(rng=np.random.default_rng(11)) -> np.ndarray:
    """Box surface, table top, the wall's face (3 mm grid), 1 mm noise, every 50th NaN."""
    half = np.array([0.03, 0.025, 0.04])  # the test box: 6 x 5 x 8 cm
    box = rng.uniform(-1, 1, (6000, 3)) * half
    side = rng.integers(0, 3, 6000)
    box[np.arange(6000), side] = np.sign(rng.uniform(-1, 1, 6000)) * half[side]
    box[:, 2] += 0.5
    table = np.column_stack([rng.uniform(-0.3, 0.3, 20000), rng.uniform(-0.3, 0.3, 20000),
                             np.full(20000, 0.46)])
    y, z = np.meshgrid(np.arange(-0.3, 0.3, 0.003), np.arange(0.46, 0.8, 0.003))
    wall = np.column_stack([np.full(y.size, WALL_X), y.ravel(), z.ravel()])
    points = np.vstack([box, table, wall]) + rng.normal(0, 0.001, (26000 + y.size, 3))
    points[::50] = np.nan
    return points


def cloud_msg(points: np.ndarray, frame: str = 'world'):
    """An unorganised cloud as drivers publish it: x y z float32 and an rgb field."""
    fields = [PointField(name='x', offset=0, datatype=PointField.FLOAT32, count=1),
              PointField(name='y', offset=4, datatype=PointField.FLOAT32, count=1),
              PointField(name='z', offset=8, datatype=PointField.FLOAT32, count=1),
              PointField(name='rgb', offset=12, datatype=PointField.FLOAT32, count=1)]
    rows = np.hstack([points, np.zeros((len(points), 1))])
    return point_cloud2.create_cloud(Header(frame_id=frame), fields, [tuple(r) for r in rows])


@pytest.fixture(scope='module')
def node(default_node):
    client_node = rclpy.create_node('cloud_client')
    select = wait_for_service(client_node, SelectGrasps, '/grasp_planner/select_grasps')
    params = wait_for_service(client_node, SetParameters,
                              '/grasp_planner/set_parameters')
    yield default_node, client_node, select, params
    client_node.destroy_node()


def with_cloud(cloud, count=200) -> SelectGrasps.Request:
    req = request(count=count)
    req.scene_cloud = cloud
    return req


def test_cloud_points_are_obstacles_like_the_wall_they_show(node):
    proc, client_node, select, _ = node
    free = call(client_node, select, request())
    walled = request()
    walled.primitives = [SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.02, 0.6, 0.4])]
    pose = Pose()
    pose.position.x, pose.position.z, pose.orientation.w = WALL_X + 0.01, 0.63, 1.0
    walled.primitive_poses = [pose]
    wall = call(client_node, select, walled)
    seen = call(client_node, select, with_cloud(cloud_msg(scene_points())))
    assert free.success and wall.success and seen.success, seen.message
    ranks = {g.rank for g in seen.grasps}
    assert ranks and ranks < {g.rank for g in free.grasps}
    assert ranks <= {g.rank for g in wall.grasps}
    assert all(g.palm_pose.pose.position.x < WALL_X for g in seen.grasps)
    assert all(g.palm_pose.header.frame_id == 'world' for g in seen.grasps)
    # The object's and the table's own points are not obstacles: a cloud of them alone
    # selects what no cloud selects.
    points = scene_points()
    own = points[~(np.abs(points[:, 0] - WALL_X) < 0.006)]
    alone = call(client_node, select, with_cloud(cloud_msg(own)))
    assert [g.rank for g in alone.grasps] == [g.rank for g in free.grasps[:len(alone.grasps)]]
    assert len(alone.grasps) == len(free.grasps)
    assert proc.proc.poll() is None


def set_parameter(client_node, client, name: str, value: int):
    param = Parameter(name=name, value=ParameterValue(type=ParameterType.PARAMETER_INTEGER,
                                                      integer_value=value))
    result = call(client_node, client, SetParameters.Request(parameters=[param]))
    assert result.results[0].successful, result.results[0].reason


def test_bad_clouds_are_failed_answers_naming_the_problem(node):
    proc, client_node, select, params = node
    points = scene_points()[:2000]
    cases = []
    other = with_cloud(cloud_msg(points, frame='camera_depth_optical_frame'))
    cases.append((other, ["'camera_depth_optical_frame'", "'world'", 'no tf']))
    no_x = cloud_msg(points)
    no_x.fields = [f for f in no_x.fields if f.name != 'x']
    cases.append((with_cloud(no_x), ['no x field']))
    short = cloud_msg(points)
    short.data = bytes(short.data)[:-16]
    cases.append((with_cloud(short), ['data holds', 'row_step x height']))
    step = cloud_msg(points)
    step.point_step, step.row_step = 8, 8 * step.width
    cases.append((with_cloud(step), ['point_step 8']))
    cases.append((with_cloud(cloud_msg(np.full((100, 3), np.nan))), ['none of its 100 points']))
    far = with_cloud(cloud_msg(np.array([[1e9, 0.0, 0.0]])))
    cases.append((far, ['max_distance']))
    clear = with_cloud(cloud_msg(points))
    clear.cloud_clearance = 5.0
    cases.append((clear, ['cloud_clearance']))
    for req, words in cases:
        answer = call(client_node, select, req)
        assert not answer.success and all(w in answer.message for w in words), answer.message
    set_parameter(client_node, params, 'max_cloud_points', 1000)
    try:
        answer = call(client_node, select, with_cloud(cloud_msg(points)))
        assert not answer.success and 'max_cloud_points' in answer.message
        assert '2000 points' in answer.message, answer.message
    finally:
        set_parameter(client_node, params, 'max_cloud_points', 1_000_000)
    assert call(client_node, select, with_cloud(cloud_msg(points))).success
    assert proc.proc.poll() is None


def test_recordings_keep_a_cloud_whole_only_when_asked(ros, tmp_path, spawned, list_cache):
    from rosbags.highlevel import AnyReader
    points = scene_points()[:3000]
    cloud = cloud_msg(points)
    digest = hashlib.sha256(bytes(cloud.data)).hexdigest()
    answers = {}
    for whole in (False, True):
        rec = tmp_path / f'whole_{whole}.mcap'
        params = write_params(tmp_path / f'p{whole}.yaml', node_name='/**',
                              cache_dir=str(list_cache),
                              record_path=str(rec), record_clouds=str(whole).lower())
        proc = NodeProcess(params, tmp_path / f'node{whole}.log', name='cloud_recorder')
        spawned.append(proc)
        proc.wait_ready()
        client_node = rclpy.create_node('cloud_recorder_client')
        try:
            select = wait_for_service(client_node, SelectGrasps,
                                      '/cloud_recorder/select_grasps')
            assert call(client_node, select, with_cloud(cloud, count=3)).success
        finally:
            client_node.destroy_node()
        assert proc.stop() == 0, (tmp_path / f'node{whole}.log').read_text()
        with AnyReader([rec]) as reader:  # rosbags, from the file's own definitions
            conns = [c for c in reader.connections if c.topic.endswith('select_grasps/answers')]
            answers[whole] = [reader.deserialize(raw, c.msgtype)
                              for c, _, raw in reader.messages(connections=conns)]
    for whole, (answer,) in answers.items():
        assert answer.success and answer.cloud_points == len(points)
        assert answer.cloud_sha256 == digest
    assert answers[False][0].scene_cloud.width == 0
    kept = answers[True][0].scene_cloud
    assert kept.width == len(points) and kept.header.frame_id == 'world'
    assert hashlib.sha256(bytes(kept.data)).hexdigest() == digest
