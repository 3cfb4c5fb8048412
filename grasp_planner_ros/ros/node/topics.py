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
list carry the stamp of the answer that put it there: pose i and the i-th JointState of
that stamp on each JointState topic are one grasp. The JointState histories can still
hold grasps of an earlier, longer list; they carry that list's stamp.

The lists are built and sent by one thread of their own, in the order the answers gave
them, so a service answers without waiting for them (a select's markers and its five
topics took about half of a bare select_grasps): a client that reads the topics after a
call waits for the message with its answer's stamp (the GraspListInfo last).
"""
from __future__ import annotations

import queue
import threading
import time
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
        self._lock = threading.Lock()  # the check of _last and the queue's order, together
        self._lists: queue.Queue = queue.Queue()  # lists to send; None stops the sender
        self._sender = threading.Thread(target=self._send_lists, name='grasp_topics',
                                        daemon=True)
        self._sender.start()

    def flush(self, timeout: float = 5.0) -> bool:
        """Wait until every list handed to publish is sent (False: ``timeout`` s ran out)."""
        end = time.monotonic() + timeout
        with self._lists.all_tasks_done:
            while self._lists.unfinished_tasks:
                left = end - time.monotonic()
                if left <= 0:
                    return False
                self._lists.all_tasks_done.wait(left)
        return True

    def stop(self) -> None:
        """Send what is queued, then stop the sender (later lists are not sent)."""
        if self._sender.is_alive():
            self.flush()
            self._lists.put(None)
            self._sender.join(5.0)

    def destroy(self) -> None:
        """Stop the sender (after what is queued) and remove the publishers from the node."""
        self.stop()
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
                total: int, stamp, same_as_last: bool = False) -> None:
        """Queue the first ``count`` grasp messages as the current list, stamped ``stamp``.

        ``stamp``: the answer's (builtin_interfaces/Time). ``same_as_last``: skip when the
        topics hold this list already (a cached list served again; a select always
        republishes, its poses depend on the request). Returns at once; the sender thread
        builds and sends the messages.
        """
        ident = (object_id, key, request, frame_id)
        with self._lock:
            if same_as_last and self._last == ident:
                return
            self._last = ident
            self._lists.put((list(grasps[:self.count]), frame_id, object_id, request, key,
                             total, stamp))

    def _send_lists(self) -> None:
        """Send the queued lists in order until None (the sender thread)."""
        while True:
            item = self._lists.get()
            try:
                if item is None:
                    return
                self._send_list(*item)
            except Exception as exc:  # a failed list must not stop the later ones
                self.node.get_logger().error(f'grasp topics: list not sent: '
                                             f'{type(exc).__name__}: {exc}')
            finally:
                self._lists.task_done()

    def _send_list(self, grasps: list, frame_id: str, object_id: str, request: str, key: str,
                   total: int, stamp) -> None:
        """Publish (and record) every topic's messages of one list, info last."""
        self._send(self.poses, conversions.pose_array(grasps, frame_id, stamp), LATCHED)
        for msg in posture_states(grasps, frame_id, stamp, 'grasp'):
            self._send(self.joints, msg, self.joint_qos)
        self._send(self.pre_poses, pre_grasp_pose_array(grasps, frame_id, stamp), LATCHED)
        for pub, which in ((self.pre_joints, 'pre_grasp'), (self.squeeze_joints, 'squeeze')):
            for msg in posture_states(grasps, frame_id, stamp, which):
                self._send(pub, msg, self.joint_qos)
        self._send(self.markers, markers(grasps, frame_id, stamp, self.marker_count,
                                         self.hand, self.friction), LATCHED)
        names = list(grasps[0].joint_state.name) if grasps else list(self.hand.joint_names)
        self._send(self.info, GraspListInfo(
            header=Header(stamp=stamp, frame_id=frame_id), object_id=short(object_id),
            request=request, cache_key=key, count=len(grasps), total_count=total,
            joint_names=names, has_postures=bool(grasps) and all(map(has_postures, grasps))),
            LATCHED)
