"""~/select_grasps over real DDS: a table under the object, bad requests, frames."""
from __future__ import annotations

import math

import pytest
import rclpy
from geometry_msgs.msg import Point, Pose, PoseStamped
from grasp_planner_interfaces.srv import GetGrasps, SelectGrasps
from shape_msgs.msg import Mesh, MeshTriangle, Plane, SolidPrimitive

from ..conftest import call, listed_ranks, wait_for_service


@pytest.fixture(scope='module')
def node(default_node):
    client_node = rclpy.create_node('select_client')
    get = wait_for_service(client_node, GetGrasps, '/grasp_planner/get_grasps')
    select = wait_for_service(client_node, SelectGrasps, '/grasp_planner/select_grasps')
    yield default_node, client_node, get, select
    client_node.destroy_node()


def request(z=0.5, table=True, count=200) -> SelectGrasps.Request:
    req = SelectGrasps.Request(object_id='box', max_count=count)
    req.object_pose = PoseStamped()
    req.object_pose.header.frame_id = 'world'
    req.object_pose.pose.position.z = z
    req.object_pose.pose.orientation.w = 1.0
    if table:   # the table top touches the box bottom (box is 8 cm tall, centred)
        req.use_support_plane = True
        req.support_plane = Plane(coef=[0.0, 0.0, 1.0, -(z - 0.04)])
    return req


def test_table_removes_grasps_and_poses_are_in_the_request_frame(node):
    _, client_node, get, select = node
    full = call(client_node, get, GetGrasps.Request(object_id='box', max_count=1000))
    free = call(client_node, select, request(table=False))
    # Without obstacles only open-hand approaches through the box itself are rejected.
    assert free.success and free.grasps
    assert "rejected: none" in free.message or \
        "rejected: {'approach_hits_object'" in free.message, free.message
    assert len(free.grasps) == 200 or free.examined == full.total_count
    on_table = call(client_node, select, request())
    assert on_table.success, on_table.message
    assert 0 < len(on_table.grasps) < len(free.grasps)
    assert 'grasp_collides' in on_table.message
    ranks = [g.rank for g in on_table.grasps]
    # In rank order; those with fingers that touch nothing moved out of the table's way
    # (core/selection/free_fingers.py) after the others, and the message counts them.
    listed = listed_ranks(on_table)
    assert listed == sorted(listed) and listed == ranks[:len(listed)] and listed
    by_rank = {g.rank: g for g in full.grasps}
    for g in on_table.grasps:
        assert g.palm_pose.header.frame_id == 'world'
        local = by_rank[g.rank].palm_pose.pose.position
        p = g.palm_pose.pose.position
        assert (p.x, p.y) == pytest.approx((local.x, local.y), abs=1e-9)
        assert p.z == pytest.approx(local.z + 0.5, abs=1e-9)
        assert p.z > 0.46          # the palm never sits under the table top
    again = call(client_node, select, request())
    assert [g.rank for g in again.grasps] == ranks


def test_obstacle_primitives_and_bad_requests(node):
    proc, client_node, _, select = node
    req = request(table=False)
    wall = SolidPrimitive(type=SolidPrimitive.BOX, dimensions=[0.02, 2.0, 2.0])
    req.primitives = [wall]
    req.primitive_poses = [Pose()]
    req.primitive_poses[0].position.x = 0.06
    req.primitive_poses[0].position.z = 0.5
    req.primitive_poses[0].orientation.w = 1.0
    walled = call(client_node, select, req)
    assert walled.success and walled.grasps
    assert all(g.palm_pose.pose.position.x < 0.06 for g in walled.grasps)
    bad = request()
    bad.object_pose.pose.orientation.w = 2.0
    r = call(client_node, select, bad)
    assert not r.success and 'unit quaternion' in r.message
    bad = request()
    bad.object_pose.pose.position.x = math.nan
    assert 'finite' in call(client_node, select, bad).message
    bad = request()
    bad.primitives = [wall]
    assert 'one pose per primitive' in call(client_node, select, bad).message
    bad = request()
    bad.object_pose.header.frame_id = ''
    assert 'frame_id' in call(client_node, select, bad).message
    bad = request(count=0)
    assert 'max_count' in call(client_node, select, bad).message
    bad = request()
    bad.object_id = '/etc/passwd'
    assert 'unknown object id' in call(client_node, select, bad).message
    huge = request()  # a mesh over max_request_triangles is refused before it is built
    huge.meshes = [Mesh(vertices=[Point(), Point(x=0.1), Point(y=0.1)],
                        triangles=[MeshTriangle(vertex_indices=[0, 1, 2])] * 100_001)]
    huge.mesh_poses = [Pose()]
    huge.mesh_poses[0].orientation.w = 1.0
    r = call(client_node, select, huge)
    assert not r.success and 'max_request_triangles' in r.message, r.message
    far = request()
    far.object_pose.pose.position.x = 1e300
    r = call(client_node, select, far)
    assert not r.success and 'object_pose.pose.position' in r.message and \
        'max_distance' in r.message
    long_id = request()
    long_id.object_id = 'x' * 100_000
    r = call(client_node, select, long_id)
    assert not r.success and 'unknown object id' in r.message and len(r.message) < 500
    assert call(client_node, select, request()).success and proc.proc.poll() is None


def test_arm_reachability_and_out_of_reach(node):
    proc, client_node, _, select = node
    req = request(z=0.04, count=3)
    req.object_pose.pose.position.x = 0.5
    req.use_arm = True
    res = call(client_node, select, req)
    assert res.success and res.grasps, res.message
    assert len(res.arm_states) == len(res.base_poses) == len(res.grasps)
    assert len(res.arm_states[0].name) == 6
    assert all(abs(v) <= math.pi + 1e-9 for s in res.arm_states for v in s.position)
    far = request(z=0.04, count=3)
    far.object_pose.pose.position.x = 3.0
    far.use_arm, far.use_base_pose = True, True
    far.base_pose.orientation.w = 1.0
    none = call(client_node, select, far)
    assert none.success and not none.grasps
    assert 'arm_unreachable' in none.message
    assert proc.proc.poll() is None


def test_no_grasp_where_the_object_lies_is_said_so(node):
    _, client_node, _, select = node
    buried = request()
    buried.support_plane = Plane(coef=[0.0, 0.0, 1.0, -2.0])  # solid up to z = 2 m
    answer = call(client_node, select, buried)
    assert answer.success and not answer.grasps and not answer.stopped_early
    assert answer.message.startswith('no grasp: none of the '), answer.message
    assert 'grasp_collides' in answer.message


def test_every_position_comes_back_in_the_request_frame(node):
    """An object moved and turned: palm, contacts, normals and approach all follow it."""
    import numpy as np
    from scipy.spatial.transform import Rotation

    _, client_node, get, select = node
    listed = {g.rank: g for g in call(client_node, get, GetGrasps.Request(
        object_id='box', max_count=1000)).grasps}
    turn = Rotation.from_euler('xyz', [0.3, -0.5, 1.1])
    shift = np.array([0.4, -0.25, 0.9])
    req = request(table=False, count=5)
    req.object_pose.pose.position.x, req.object_pose.pose.position.y, \
        req.object_pose.pose.position.z = shift
    q = turn.as_quat()
    o = req.object_pose.pose.orientation
    o.x, o.y, o.z, o.w = q
    res = call(client_node, select, req)
    assert res.success and res.grasps

    def vec(v):
        return np.array([v.x, v.y, v.z])

    for g in res.grasps:
        local = listed[g.rank]
        assert np.allclose(vec(g.palm_pose.pose.position),
                           turn.apply(vec(local.palm_pose.pose.position)) + shift, atol=1e-9)
        for c, lc in zip(g.contacts, local.contacts):
            assert np.allclose(vec(c.position), turn.apply(vec(lc.position)) + shift,
                               atol=1e-9)
            assert np.allclose(vec(c.normal), turn.apply(vec(lc.normal)), atol=1e-9)
        a, la = g.pre_grasp_approach, local.pre_grasp_approach
        assert a.direction.header.frame_id == 'world'
        assert np.allclose(vec(a.direction.vector), turn.apply(vec(la.direction.vector)),
                           atol=1e-9)
        assert len(g.grasp_posture.points) == 2 and g.grasp_posture.joint_names
