"""The grasp planner node: serves sorted grasp lists over a service, an action and topics.

Parameters: ros/parameters.py (declared with descriptors and checked at start; a bad
value stops the node with its name) and ``config/default.yaml``. Interfaces: service
``~/get_grasps`` (grasp_planner_interfaces/GetGrasps), service ``~/select_grasps``
(SelectGrasps: the valid grasps where the object is, paper 3.7), action
``~/compute_grasps`` (ComputeGrasps), and
latched topics ``~/grasp_poses`` (PoseArray), ``~/grasp_joint_states`` (one JointState,
one block per grasp, see conversions) and ``~/grasp_markers`` (MarkerArray) holding the
last served list. With ``record_path`` set, everything published and every service and
action result goes into an MCAP file.
"""
from __future__ import annotations

import dataclasses
import math
import os
import sys
import threading
import time
from pathlib import Path

import rclpy
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.executors import ExternalShutdownException, MultiThreadedExecutor
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from geometry_msgs.msg import PoseArray
from grasp_planner_interfaces.action import ComputeGrasps
from grasp_planner_interfaces.srv import GetGrasps, SelectGrasps
from sensor_msgs.msg import JointState
from visualization_msgs.msg import MarkerArray

from ..core.errors import PlannerInputError
from ..core.grasp_list import GraspList
from ..core.planner import (PlannerParams, PlanningStopped, hand_grasp_centre, load_cached,
                            plan, plan_key)
from ..core.arm import ArmModel, ring_bases
from ..core.selection import GraspSelector
from . import conversions
from .markers import markers
from .packed import PackedList, pack_list, packed_msg
from .parameters import ConfigError, declare, frames_problem, read_configuration
from .recording import McapRecorder

LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)
# Services keep more answers than the default depth of 10: with many clients and large
# answers a reliable keep-last writer would otherwise overwrite answers not yet
# acknowledged (measured: 1 to 2 lost answers per 7000 calls from 8 clients).
SERVICES = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE,
                      durability=DurabilityPolicy.VOLATILE)
RESULTS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.VOLATILE)


class RequestError(Exception):
    """A request cannot be served: the message says why."""


class GraspPlannerNode(Node):
    """Serves the grasp lists of a catalogue of objects for one hand."""

    def __init__(self) -> None:
        super().__init__('grasp_planner')
        declare(self)
        # Limits are read once (validated in _configure): requests check against these.
        self.max_frames = int(self._get('max_frames'))
        self.max_grasps = int(self._get('max_grasps_per_response'))
        self.max_concurrent = int(self._get('max_concurrent_computations'))
        self.max_action = float(self._get('max_action_seconds'))
        self.max_compute = float(self._get('max_compute_seconds'))
        self.hand, self.catalogue, self.params = read_configuration(self._get)
        self.cache_dir = Path(self._get('cache_dir')).expanduser()
        self.marker_count = int(self._get('marker_count'))
        self.workers = int(self._get('workers'))
        self._lists: dict[str, GraspList] = {}
        # Messages of a list, converted once per (object, cache key): a served list never
        # changes, and converting 1000 grasps per call would dominate the latency.
        self._msgs: dict[tuple[str, str], list] = {}
        self._topic_msgs: dict[tuple[str, str, int], tuple] = {}
        self._packed: dict[tuple[str, str], PackedList] = {}
        self._last_served: tuple[str, str, int] | None = None  # what the topics hold
        self._busy: set[str] = set()
        self._lock = threading.Lock()
        record = self._get('record_path')
        self.recorder = McapRecorder(Path(record).expanduser()) if record else None
        group = ReentrantCallbackGroup()
        self.pub_poses = self.create_publisher(PoseArray, '~/grasp_poses', LATCHED)
        self.pub_joints = self.create_publisher(JointState, '~/grasp_joint_states', LATCHED)
        self.pub_markers = self.create_publisher(MarkerArray, '~/grasp_markers', LATCHED)
        self.srv = self.create_service(GetGrasps, '~/get_grasps', self._on_get_grasps,
                                       qos_profile=SERVICES, callback_group=group)
        self.select_srv = self.create_service(SelectGrasps, '~/select_grasps',
                                              self._on_select_grasps, qos_profile=SERVICES,
                                              callback_group=group)
        self._selectors: dict[tuple[str, str], GraspSelector] = {}
        self.action = ActionServer(self, ComputeGrasps, '~/compute_grasps', self._execute,
                                   goal_callback=lambda _: GoalResponse.ACCEPT,
                                   cancel_callback=lambda _: CancelResponse.ACCEPT,
                                   goal_service_qos_profile=SERVICES,
                                   result_service_qos_profile=SERVICES,
                                   cancel_service_qos_profile=SERVICES,
                                   callback_group=group)
        self._results_topic = f'{self.get_fully_qualified_name()}/get_grasps/responses'
        self._select_topic = f'{self.get_fully_qualified_name()}/select_grasps/responses'
        self._action_topic = f'{self.get_fully_qualified_name()}/compute_grasps/results'
        if self._get('precompute_at_start'):
            for object_id in self.catalogue:
                self._list_for(object_id, compute=True, deadline=None)
        self.get_logger().info(f'serving {len(self.catalogue)} objects for hand '
                               f'{self.hand.name}: {", ".join(self.catalogue)}')

    # -- parameters ---------------------------------------------------------------------
    def _get(self, name: str):
        return self.get_parameter(name).value

    def _check_frames(self, params: PlannerParams) -> None:
        """Refuse a computation over the max_frames limit (RequestError)."""
        problem = frames_problem(params, self.max_frames)
        if problem:
            raise RequestError(problem)

    # -- lists ------------------------------------------------------------------------
    def _params_for(self, positions: int = 0, orientations: int = 0) -> PlannerParams:
        p = self.params
        return dataclasses.replace(p, positions=positions or p.positions,
                                   orientations=orientations or p.orientations)

    def _list_for(self, object_id: str, compute: bool, deadline: float | None,
                  params: PlannerParams | None = None, progress=None, should_stop=None,
                  budget: str = '') -> tuple[GraspList, bool]:
        """Return the list of an object and whether it came from a cache (memory or disk).

        ``deadline`` (time.monotonic) bounds a computation; ``budget`` names that limit in
        the message of a computation stopped by it.
        """
        if object_id not in self.catalogue:
            raise RequestError(f'unknown object id {object_id!r}; catalogue: '
                               f'{", ".join(sorted(self.catalogue))}')
        entry = self.catalogue[object_id]
        params = params or self.params
        key = plan_key(self.hand, entry.mesh, entry.scale, params)
        with self._lock:
            known = self._lists.get(object_id)
            if known is not None and known.stats.get('cache_key') == key:
                return known, True
            if object_id in self._busy:
                raise RequestError(f'object {object_id!r} is still computing; try again '
                                   'later or follow the compute_grasps action')
        cached = load_cached(self.hand, entry.mesh, entry.scale, params, self.cache_dir)
        if cached is not None:
            with self._lock:
                self._lists[object_id] = cached
            return cached, True
        if not compute:
            raise RequestError(f'no cached list for {object_id!r} and computing is disabled '
                               '(max_compute_seconds = 0); use the compute_grasps action')
        self._check_frames(params)
        with self._lock:
            if object_id in self._busy:
                raise RequestError(f'object {object_id!r} is still computing')
            if len(self._busy) >= self.max_concurrent:
                raise RequestError(f'{len(self._busy)} computation(s) already running '
                                   f'(max_concurrent_computations = {self.max_concurrent}); '
                                   'try again later')
            self._busy.add(object_id)
        try:
            def stop() -> bool:
                return (deadline is not None and time.monotonic() > deadline) or \
                    bool(should_stop and should_stop())
            result = plan(self.hand, entry.mesh, entry.scale, params, workers=self.workers,
                          cache_dir=self.cache_dir, progress=progress, should_stop=stop)
        except PlanningStopped as exc:
            if deadline is not None and time.monotonic() > deadline:
                raise RequestError(f'computing {object_id!r} exceeded its time budget '
                                   f'({budget}, {exc}); nothing was stored') from None
            raise
        finally:
            with self._lock:
                self._busy.discard(object_id)
        with self._lock:
            self._lists[object_id] = result
        return result, False

    # -- publishing -------------------------------------------------------------------
    def _publish(self, publisher, msg, qos: QoSProfile) -> None:
        publisher.publish(msg)
        if self.recorder is not None:
            self.recorder.write(publisher.topic_name, msg, qos)

    def _serve(self, object_id: str, grasp_list: GraspList, count: int) -> None:
        """Publish the first ``count`` grasps of a list on the latched topics."""
        key = (object_id, grasp_list.stats.get('cache_key', ''), count)
        with self._lock:
            if self._last_served == key:
                return  # the latched topics already hold this list
            self._last_served = key
            cached = self._topic_msgs.get(key)
        if cached is None:
            grasps = self._messages(object_id, grasp_list, count)
            frame = self.catalogue[object_id].frame_id
            stamp = grasps[0].palm_pose.header.stamp if grasps else \
                self.get_clock().now().to_msg()
            cached = self._topic_messages(grasps, frame, stamp)
            with self._lock:
                self._topic_msgs[key] = cached
        self._publish_topics(cached)

    def _topic_messages(self, grasps: list, frame: str, stamp) -> tuple:
        """PoseArray, JointState and MarkerArray of grasp messages (in ``frame``)."""
        return (conversions.pose_array(grasps, frame, stamp),
                conversions.joint_states(grasps, frame, stamp),
                markers(grasps, frame, stamp, self.marker_count, self.hand,
                        self.params.friction))

    def _publish_topics(self, messages: tuple) -> None:
        """Publish (and record) the messages of ``_topic_messages`` on the latched topics."""
        for publisher, msg in zip((self.pub_poses, self.pub_joints, self.pub_markers), messages):
            self._publish(publisher, msg, LATCHED)

    def _messages(self, object_id: str, grasp_list: GraspList, count: int) -> list:
        """Grasp messages of the first ``count`` grasps (converted once per list)."""
        key = (object_id, grasp_list.stats.get('cache_key', ''))
        with self._lock:
            msgs = self._msgs.get(key)
        if msgs is None:
            entry = self.catalogue[object_id]
            msgs = conversions.grasp_msgs(grasp_list, object_id, entry.frame_id,
                                          self.get_clock().now().to_msg(), key[1],
                                          len(grasp_list.grasps))
            with self._lock:
                self._msgs[key] = msgs
        return msgs[:count]

    def _packed_msg(self, object_id: str, grasp_list: GraspList, count: int):
        """Build the PackedGrasps of the first ``count`` grasps (arrays made once per list)."""
        key = (object_id, grasp_list.stats.get('cache_key', ''))
        with self._lock:
            packed = self._packed.get(key)
        if packed is None:
            packed = pack_list(grasp_list)
            with self._lock:
                self._packed[key] = packed
        return packed_msg(packed, count, self.catalogue[object_id].frame_id,
                          self.get_clock().now().to_msg(),
                          conversions.grasp_id_prefix(object_id, key[1]))

    @property
    def _budget(self) -> str:
        return (f'max_compute_seconds = {self.max_compute:g} s; use the compute_grasps '
                'action for longer computations')

    def _check_count(self, count: int) -> None:
        """Refuse a max_count of 0 or over the max_grasps_per_response limit."""
        if count <= 0:
            raise RequestError('max_count must be positive')
        if count > self.max_grasps:
            raise RequestError(f'max_count {count} is over the max_grasps_per_response limit '
                               f'({self.max_grasps})')

    # -- services ---------------------------------------------------------------------
    def _answer(self, label: str, topic: str, response, fill):
        """Run ``fill()`` for a service response; a failure becomes a clear message.

        Request and input errors give ``success: false`` with their message; anything
        else is logged and answered as an internal error, so the node keeps serving.
        The response is recorded when recording is on.
        """
        try:
            fill()
        except (RequestError, PlannerInputError) as exc:
            response.success, response.message = False, str(exc)
        except Exception as exc:  # the node must survive any request
            self.get_logger().error(f'{label} failed: {type(exc).__name__}: {exc}')
            response.success = False
            response.message = f'internal error: {type(exc).__name__}: {exc}'
        if self.recorder is not None:
            self.recorder.write(topic, response, RESULTS)
        return response

    def _on_get_grasps(self, request: GetGrasps.Request, response: GetGrasps.Response
                       ) -> GetGrasps.Response:
        return self._answer('get_grasps', self._results_topic, response,
                            lambda: self._get_grasps(request, response))

    def _get_grasps(self, request: GetGrasps.Request, response: GetGrasps.Response) -> None:
        self._check_count(request.max_count)
        deadline = time.monotonic() + self.max_compute if self.max_compute > 0 else None
        grasp_list, from_cache = self._list_for(request.object_id,
                                                compute=self.max_compute > 0,
                                                deadline=deadline, budget=self._budget)
        if request.packed:
            response.packed_grasps = self._packed_msg(request.object_id, grasp_list,
                                                      request.max_count)
            served = len(response.packed_grasps.ranks)
        else:
            response.grasps = self._messages(request.object_id, grasp_list,
                                             request.max_count)
            served = len(response.grasps)
        response.success = True
        response.total_count = len(grasp_list.grasps)
        response.from_cache = from_cache
        origin = 'cached' if from_cache else 'computed'
        response.message = (f'{served} of {len(grasp_list.grasps)} grasps for '
                            f'{request.object_id!r} ({origin})')
        self._serve(request.object_id, grasp_list, request.max_count)

    def _on_select_grasps(self, request: SelectGrasps.Request,
                          response: SelectGrasps.Response) -> SelectGrasps.Response:
        return self._answer('select_grasps', self._select_topic, response,
                            lambda: self._select_grasps(request, response))

    def _select_grasps(self, request: SelectGrasps.Request,
                       response: SelectGrasps.Response) -> None:
        self._check_count(request.max_count)
        frame = request.object_pose.header.frame_id
        if not frame:
            raise RequestError('object_pose.header.frame_id is empty')
        distance = request.approach_distance or 0.1
        if not (math.isfinite(distance) and 0 < distance < 2.0):
            raise RequestError(f'approach_distance must be in (0, 2) m, got {distance}')
        pose = conversions.pose_to_matrix(request.object_pose.pose, 'object_pose')
        env = conversions.environment_from_request(request)
        deadline = time.monotonic() + self.max_compute if self.max_compute > 0 else None
        grasp_list, _ = self._list_for(request.object_id, compute=self.max_compute > 0,
                                       deadline=deadline, budget=self._budget)
        key = grasp_list.stats.get('cache_key', '')
        with self._lock:
            selector = self._selectors.get((request.object_id, key))
        if selector is None or selector.distance != distance:
            selector = GraspSelector(self.hand, grasp_list,
                                     hand_grasp_centre(self.hand, self.cache_dir), distance)
            with self._lock:
                self._selectors[(request.object_id, key)] = selector
        arm, bases = None, None
        if request.use_arm:
            arm, bases = self._arm_and_bases(request, pose)
        result = selector.select(pose, env, request.max_count, arm, bases)
        if arm is not None:
            response.arm_states = [JointState(header=request.object_pose.header,
                                              name=list(arm.model.names)[1:],
                                              position=s.arm.q.tolist())
                                   for s in result.grasps]
            response.base_poses = [conversions.matrix_to_pose(s.arm.base)
                                   for s in result.grasps]
        grasps = conversions.selected_msgs(result, request.object_id, frame,
                                           self.get_clock().now().to_msg(), key)
        response.success, response.grasps = True, grasps
        response.examined = result.examined
        response.message = (f'{len(grasps)} valid grasps among the first '
                            f'{result.examined} of {len(grasp_list.grasps)}; rejected: '
                            f'{dict(result.rejected) or "none"}')
        with self._lock:
            self._last_served = None
        self._publish_topics(self._topic_messages(grasps, frame,
                                                  self.get_clock().now().to_msg()))

    def _arm_and_bases(self, request, object_pose):
        """Return the arm model (loaded once) and the base poses a request asks for."""
        if getattr(self, '_arm', None) is None:
            self._arm = ArmModel(self._get('arm_description'))
        if request.use_base_pose:
            return self._arm, [conversions.pose_to_matrix(request.base_pose, 'base_pose')]
        r_min, r_max = request.base_ring_min, request.base_ring_max
        if r_min == 0 and r_max == 0:
            r_min, r_max = 0.3, 0.9
        count = request.base_samples or 30
        if count > 1000:
            raise RequestError(f'base_samples must be at most 1000, got {count}')
        return self._arm, ring_bases(object_pose[:3, 3], r_min, r_max, count)

    # -- action -----------------------------------------------------------------------
    def _execute(self, goal_handle) -> ComputeGrasps.Result:
        req = goal_handle.request
        result = ComputeGrasps.Result()
        start = time.monotonic()
        last = [0.0]

        def progress(done: int, total: int, found: int) -> None:
            now = time.monotonic()
            if now - last[0] > 0.2 or done == total:
                last[0] = now
                goal_handle.publish_feedback(ComputeGrasps.Feedback(
                    frames_done=done, frames_total=total, grasps_found=found))
        try:
            params = self._params_for(req.positions, req.orientations)
            params.validate()
            limit = self.max_action
            grasp_list, from_cache = self._list_for(
                req.object_id, compute=True, deadline=start + limit if limit > 0 else None,
                params=params, progress=progress,
                should_stop=lambda: goal_handle.is_cancel_requested,
                budget=f'max_action_seconds = {limit:g} s')
            result.success, result.from_cache = True, from_cache
            result.grasp_count = len(grasp_list.grasps)
            result.message = (f'{result.grasp_count} grasps for {req.object_id!r} '
                              f'({"cached" if from_cache else "computed"})')
            self._serve(req.object_id, grasp_list, len(grasp_list.grasps))
            goal_handle.succeed()
        except PlanningStopped as exc:
            result.success, result.message = False, f'canceled: {exc}'
            goal_handle.canceled()
        except (RequestError, PlannerInputError) as exc:
            result.success, result.message = False, str(exc)
            goal_handle.abort()
        except Exception as exc:  # the node must survive any goal
            self.get_logger().error(f'compute_grasps failed: {type(exc).__name__}: {exc}')
            result.success = False
            result.message = f'internal error: {type(exc).__name__}: {exc}'
            goal_handle.abort()
        result.seconds = time.monotonic() - start
        if self.recorder is not None:
            self.recorder.write(self._action_topic, result, RESULTS)
        return result

    def close(self) -> None:
        """Finish the MCAP file (a normal shutdown)."""
        if self.recorder is not None:
            self.recorder.close()


def main(args: list[str] | None = None) -> int:
    """Entry point of ``grasp_planner_node`` (standard --ros-args are accepted)."""
    rclpy.init(args=args if args is not None else sys.argv)
    try:
        node = GraspPlannerNode()
    except ConfigError as exc:
        print(f'grasp_planner_node: error: {exc}', file=sys.stderr)
        rclpy.try_shutdown()
        return 2
    executor = MultiThreadedExecutor(num_threads=max(4, (os.cpu_count() or 2)))
    executor.add_node(node)
    try:
        executor.spin()
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.close()
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == '__main__':
    sys.exit(main())
