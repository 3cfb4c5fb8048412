"""Exact CDR sizes: what cdr.serialize keeps is what rosbags (independently) encodes."""
from __future__ import annotations

import pytest
from geometry_msgs.msg import Pose, PoseArray
from grasp_planner_interfaces.msg import Grasp, GraspListInfo, RecordedAnswer
from rclpy.serialization import deserialize_message, serialize_message
from rosbags.typesys import Stores, get_typestore
from rosbags.typesys.msg import get_types_from_msg
from sensor_msgs.msg import JointState
from shape_msgs.msg import SolidPrimitive
from std_msgs.msg import Empty, String
from visualization_msgs.msg import Marker, MarkerArray

from grasp_planner_ros.ros.bags.cdr import serialize, serialized_size
from grasp_planner_ros.ros.bags.recording import definition_text, type_name_of

MESSAGES = [
    JointState(name=['a', 'bb', 'ccc'], position=[1.0, 2.0, 3.0]),  # empty double sequences
    JointState(),
    String(data='x' * 7),
    Empty(),
    PoseArray(poses=[Pose() for _ in range(3)]),
    SolidPrimitive(type=1, dimensions=[0.1, 0.2, 0.3]),  # bounded sequence
    MarkerArray(markers=[Marker(text='m', ns='n' * 5), Marker()]),
    GraspListInfo(object_id='mug', joint_names=['j1', 'j2'], count=2),
    RecordedAnswer(interface='get_grasps', grasps=[Grasp(id='g', rank=3), Grasp()]),
]


@pytest.mark.parametrize('msg', MESSAGES, ids=lambda m: type(m).__name__)
def test_serialized_bytes_are_exactly_the_content(msg):
    name = type_name_of(msg)
    store = get_typestore(Stores.EMPTY)
    store.register(get_types_from_msg(definition_text(name), name))
    data = serialize(msg)
    assert len(data) == serialized_size(msg) <= len(serialize_message(msg))
    decoded = store.deserialize_cdr(data, name)  # refuses bytes past the content
    assert len(store.serialize_cdr(decoded, name)) == len(data)
    assert deserialize_message(data, type(msg)) == msg


def test_rclpy_buffer_is_longer_than_the_content():
    """Why cdr.py exists: rclpy pads a JointState with empty sequences by 8 bytes."""
    msg = MESSAGES[0]
    assert len(serialize_message(msg)) == len(serialize(msg)) + 8
