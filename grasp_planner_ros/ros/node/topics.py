"""The latched grasp topics and the recording of everything the node sends.

Topics (all transient-local and reliable, so a late subscriber gets the last list):
``~/grasp_poses`` (geometry_msgs/PoseArray, the best ``topic_grasp_count`` palm poses),
``~/grasp_joint_states`` (sensor_msgs/JointState, one message per grasp in rank order,
every hand joint once; depth ``topic_grasp_count``), the executable part of the same
grasps in the same order: ``~/pre_grasp_poses`` (PoseArray: the palm where the approach
starts), ``~/pre_grasp_joint_states`` (fingers opened) and ``~/squeeze_joint_states``
(targets past contact for the stated squeeze force), then ``~/grasp_markers``
(MarkerArray) and ``~/grasp_list_info`` (GraspListInfo: object, request, cache key,
count, whether the postures are there), published in that order. All messages of one
list carry one stamp: pose i and the i-th JointState of that stamp on each JointState
topic are one grasp. The JointState histories can still hold grasps of an earlier,
longer list; they carry that list's stamp.
"""
from __future__ import annotations

import threading
from typing import Any

from geometry_msgs.msg import PoseArray
from grasp_planner_interfaces.msg import GraspListInfo
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Header
from visualization_msgs.msg import MarkerArray

from ...core.hand.model import HandModel
from ..bags.recording import McapRecorder
from ..messages import conversions
from ..messages.executable import has_postures, posture_states, pre_grasp_pose_array
from ..messages.markers import markers
from .parameters import short


def latched(depth: int = 1) -> QoSProfile:
    """Reliable, transient-local QoS keeping the last ``depth`` messages."""
    return QoSProfile(depth=depth, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL)


LATCHED = latched()
RESULTS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)


class GraspTopics:
    """Publishers of the latched grasp topics; records each message when recording."""

    def __init__(self, node: Node, hand: HandModel, count: int,
                 recorder: McapRecorder | None) -> None:
        self.node, self.hand, self.count, self.recorder = node, hand, count, recorder
        self.joint_qos = latched(count)
        self.poses = node.create_publisher(PoseArray, '~/grasp_poses', LATCHED)
        self.joints = node.create_publisher(JointState, '~/grasp_joint_states', self.joint_qos)
        self.pre_poses = node.create_publisher(PoseArray, '~/pre_grasp_poses', LATCHED)
        self.pre_joints = node.create_publisher(JointState, '~/pre_grasp_joint_states',
                                                self.joint_qos)
        self.squeeze_joints = node.create_publisher(JointState, '~/squeeze_joint_states',
                                                    self.joint_qos)
        self.markers = node.create_publisher(MarkerArray, '~/grasp_markers', LATCHED)
        self.info = node.create_publisher(GraspListInfo, '~/grasp_list_info', LATCHED)
        self.marker_count = 5
        self.friction = 0.5
        self._last: tuple | None = None  # (object, key, request, frame) on the topics now
        self._lock = threading.Lock()  # one list at a time, so messages never interleave

    def destroy(self) -> None:
        """Remove the publishers from the node."""
        for pub in (self.poses, self.joints, self.pre_poses, self.pre_joints,
                    self.squeeze_joints, self.markers, self.info):
            self.node.destroy_publisher(pub)

    def record(self, topic: str, msg: Any, qos: QoSProfile) -> None:
        """Write ``msg`` into the recording, if there is one."""
        if self.recorder is not None:
            self.recorder.write(topic, msg, qos)

    def _send(self, publisher, msg, qos: QoSProfile) -> None:
        publisher.publish(msg)
        self.record(publisher.topic_name, msg, qos)

    def publish(self, grasps: list, frame_id: str, object_id: str, request: str, key: str,
                total: int, same_as_last: bool = False) -> None:
        """Publish the first ``count`` grasp messages as the current list.

        ``same_as_last``: skip when the topics hold this list already (a cached list
        served again; a select always republishes, its poses depend on the request).
        """
        ident = (object_id, key, request, frame_id)
        with self._lock:
            if same_as_last and self._last == ident:
                return
            self._last = ident
            grasps = grasps[:self.count]
            stamp = self.node.get_clock().now().to_msg()
            self._send(self.poses, conversions.pose_array(grasps, frame_id, stamp), LATCHED)
            for msg in posture_states(grasps, frame_id, stamp, 'grasp'):
                self._send(self.joints, msg, self.joint_qos)
            self._send(self.pre_poses, pre_grasp_pose_array(grasps, frame_id, stamp), LATCHED)
            for pub, which in ((self.pre_joints, 'pre_grasp'), (self.squeeze_joints, 'squeeze')):
                for msg in posture_states(grasps, frame_id, stamp, which):
                    self._send(pub, msg, self.joint_qos)
            self._send(self.markers, markers(grasps, frame_id, stamp, self.marker_count,
                                             self.hand, self.friction), LATCHED)
            names = list(grasps[0].joint_state.name) if grasps else \
                list(self.hand.joint_names)
            self._send(self.info, GraspListInfo(
                header=Header(stamp=stamp, frame_id=frame_id), object_id=short(object_id),
                request=request, cache_key=key, count=len(grasps), total_count=total,
                joint_names=names, has_postures=bool(grasps) and all(map(has_postures, grasps))),
                LATCHED)
