"""Grasp list <-> messages: the packed form round-trips through CDR to the Grasp form."""
from __future__ import annotations

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from grasp_planner_interfaces.msg import PackedGrasps
from rclpy.serialization import deserialize_message, serialize_message

from grasp_planner_ros.core.base.errors import PlannerInputError
from grasp_planner_ros.core.lists.grasp_list import Contact, Grasp, GraspList
from grasp_planner_ros.ros.messages import conversions
from grasp_planner_ros.ros.messages.markers import markers
from grasp_planner_ros.ros.messages.packed import pack_list, packed_msg, unpack_grasps

NAMES = ['j0', 'j1', 'j2']


def _list(executable: bool = True) -> GraspList:
    """Five grasps; ``executable``: with version 2's postures and approach, and physics."""
    grasps = []
    for rank in range(5):
        contacts = [Contact(finger, [0.01 * rank, 0.02 * k, -0.03], [0.0, 0.6, 0.8],
                            0.9 - 0.1 * k, f'{finger}_{"proximal" if rank == k else "distal"}')
                    for k, finger in enumerate(['thumb', 'first', 'middle'][:3 - rank % 2])]
        grasp = Grasp(rank, {'position': [0.1, 0.2 * rank, 0.3],
                             'orientation': [0.0, 0.0, 0.6, 0.8]},
                      NAMES, [0.1 * rank, -0.2, 0.3], contacts, 0.9 - 0.1 * rank,
                      peak_force=1.5 + rank)
        if executable:
            grasp.pre_grasp_positions = [0.1 * rank - 0.05, -0.25, 0.2]
            grasp.squeeze_positions = [0.1 * rank + 0.05, -0.15, 0.4]
            grasp.approach = {'direction': [0.0, 0.6, 0.8], 'distance': 0.1,
                              'min_distance': 0.05}
            if rank < 3:
                grasp.physics = {'success': rank != 1, 'directions_held': 6 - 5 * (rank == 1),
                                 'max_shift': 0.01 * rank, 'max_turn_deg': 2.0 + rank,
                                 'penetration': 0.001, 'tips_touching': 3 - rank % 2,
                                 'contacts': 3 - rank % 2}
        grasps.append(grasp)
    hand = {'fingers': [{'name': n} for n in ('thumb', 'first', 'middle')]}
    return GraspList(hand, {}, 0.5, grasps)


def test_packed_round_trip_equals_grasp_messages():
    grasps = _list()
    stamp = Time(sec=3, nanosec=4)
    packed = packed_msg(pack_list(grasps), 4, 'obj', stamp,
                        conversions.grasp_id_prefix('cup', 'abcdef' * 4))
    wire = deserialize_message(serialize_message(packed), PackedGrasps)
    got = unpack_grasps(wire)
    want = conversions.grasp_msgs(grasps, 'cup', 'obj', stamp, 'abcdef' * 4, 4)
    assert len(got) == 4 and got == want
    assert len(wire.contact_starts) == 5 and wire.contact_starts[-1] == 3 + 2 + 3 + 2
    g = got[1]
    points = [list(p.positions) for p in g.grasp_posture.points]
    assert np.allclose(points, [[0.1, -0.2, 0.3], [0.15, -0.15, 0.4]])
    assert list(g.pre_grasp_posture.points[0].positions) == pytest.approx([0.05, -0.25, 0.2])
    assert g.grasp_posture.points[1].time_from_start.sec == 1
    assert g.pre_grasp_approach.desired_distance == pytest.approx(0.1)
    assert g.pre_grasp_approach.direction.header.frame_id == 'obj'
    assert g.physics.validated and not g.physics.success and g.physics.directions_held == 1
    assert not got[3].physics.validated and got[0].peak_force == 1.5
    # Each contact names its link in both forms (list format 3).
    assert [c.link for c in got[1].contacts] == ['thumb_distal', 'first_proximal']
    assert sorted(wire.link_names) == sorted(f'{f}_{p}' for f in ('thumb', 'first', 'middle')
                                             for p in ('proximal', 'distal'))


def test_version_1_lists_travel_without_postures():
    grasps = _list(executable=False)
    wire = deserialize_message(serialize_message(
        packed_msg(pack_list(grasps), 5, 'obj', Time(), conversions.grasp_id_prefix('x', 'k'))),
        PackedGrasps)
    assert not wire.pre_grasp_positions and not wire.approach_directions
    got = unpack_grasps(wire)
    assert got == conversions.grasp_msgs(grasps, 'x', 'obj', Time(), 'k', 5)
    assert not got[0].grasp_posture.points and not got[0].physics.validated


def test_inconsistent_packed_message_is_refused():
    packed = packed_msg(pack_list(_list()), 5, 'obj', Time(), 'x/')
    packed.contact_fingers[0] = 7  # no such finger
    with pytest.raises(PlannerInputError, match='packed_grasps'):
        unpack_grasps(packed)
    short = packed_msg(pack_list(_list()), 5, 'obj', Time(), 'x/')
    short.palm_poses = short.palm_poses[:-1]
    with pytest.raises(PlannerInputError, match='packed_grasps'):
        unpack_grasps(short)


def test_markers_show_the_posed_hand_and_cones():
    from visualization_msgs.msg import Marker

    from grasp_planner_ros.core.hand.model import load_hand
    from grasp_planner_ros.core.search.planner import PlannerParams, plan

    from ...conftest import SHIPPED_OBJECTS

    hand = load_hand('tri_finger')
    grasps = plan(hand, SHIPPED_OBJECTS / 'box.stl', 1.0,
                  PlannerParams(positions=20, orientations=30))
    msgs = conversions.grasp_msgs(grasps, 'box', 'box_frame', Time(), 'k' * 12, 3)
    array = markers(msgs, 'box_frame', Time(), 2, hand, 0.5)
    shapes = sum(len(v) for v in hand.urdf.shapes.values())
    for rank in (0, 1):
        hand_markers = [m for m in array.markers if m.ns == f'hand_{rank}']
        assert len(hand_markers) == shapes
        assert all(m.header.frame_id == 'box_frame' for m in hand_markers)
        tips = [np.array([m.pose.position.x, m.pose.position.y, m.pose.position.z])
                for m in hand_markers if m.type == Marker.SPHERE]
        for c in msgs[rank].contacts:
            p = np.array([c.position.x, c.position.y, c.position.z])
            assert min(np.linalg.norm(t - p) for t in tips) < 0.02
        [cones] = [m for m in array.markers if m.ns == 'friction_cones' and m.id == rank]
        assert len(cones.points) == 3 * 16 * len(msgs[rank].contacts)
        corners = np.array([[q.x, q.y, q.z] for q in cones.points]).reshape(-1, 16, 3, 3)
        for c, cone in zip(msgs[rank].contacts, corners):
            apex = np.array([c.position.x, c.position.y, c.position.z])
            normal = np.array([c.normal.x, c.normal.y, c.normal.z])
            assert np.allclose(cone[:, 0], apex)  # every triangle from the contact
            sides = cone[:, 1:].reshape(-1, 3) - apex
            cosines = sides @ normal / np.linalg.norm(sides, axis=1) / np.linalg.norm(normal)
            assert np.allclose(np.arccos(cosines), np.arctan(0.5))  # half-angle atan(mu)
    assert not [m for m in array.markers if m.ns == 'hand_2']
