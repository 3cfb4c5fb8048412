"""What the node serves, attached to a plain or a lifecycle rclpy node.

``GraspServer`` holds the configuration (hand, catalogue, planner parameters, limits),
the lists (catalogue.py), the latched topics (topics.py), the recording, the job
processes (jobs/pool.py: every computation, selection and model build runs there, so
the node's own threads only look lists up, convert and send), and the service and
action handlers (services.py, action.py). It precomputes the lists in a background
thread, so the services answer from the first moment ("computing, N % done" until a
list is ready), and logs its progress per list. A set_parameters request
is checked with the start-up rules and then applied (the lists follow their new cache
keys, recomputed in the background) or refused with the reason.

Threads: every service and the action share a reentrant callback group; the executor
has a thread for each request that may run long (``max_concurrent_computations``
computations, ``max_arm_selections`` arm selections, one more for the action) plus four
for the cheap ones, and a long request over its bound is refused at once instead of
queued (a queue of length zero per kind), so cheap requests always find a thread; the
long ones wait there for their job process, holding no lock the cheap ones need.
"""
from __future__ import annotations

import contextlib
import hashlib
import threading
import time
from pathlib import Path
from collections.abc import Callable, Iterator
from typing import Any

from grasp_planner_interfaces.action import ComputeGrasps
from grasp_planner_interfaces.msg import RecordedAnswer
from grasp_planner_interfaces.srv import GetGrasps, SelectGrasps
from rcl_interfaces.msg import SetParametersResult
from rclpy.action import ActionServer, CancelResponse, GoalResponse
from rclpy.callback_groups import ReentrantCallbackGroup
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Header

from ...core.base import lazy
from ...core.base.errors import PlannerInputError
from ...core.hand.model import HandModel
from ...core.lists.grasp_list import GraspList
from ...core.search.planner import PlannerParams
from ...jobs.pool import JobFailed, JobPool
from ...jobs.tasks import WarmJob, WorkerSetup
from ..bags.recording import McapRecorder
from ..messages import clouds
from ..messages.conversions import RequestLimits
from . import action, services
from .catalogue import ListStore, RequestError
from .parameters import PLANNER_FIELDS, CatalogueEntry, ConfigError, check_change, short
from .topics import RESULTS, GraspTopics

# Services keep more answers than the default depth of 10: with many clients and large
# answers a reliable keep-last writer would otherwise overwrite answers not yet
# acknowledged (measured: 1 to 2 lost answers per 7000 calls from 8 clients).
SERVICES = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
LIMITS = ('max_compute_seconds', 'max_action_seconds', 'max_select_seconds',
          'max_select_arm_seconds', 'max_arm_selections', 'max_frames',
          'max_grasps_per_response', 'max_concurrent_computations', 'max_request_triangles',
          'max_request_vertices', 'max_obstacles', 'max_distance', 'max_cloud_points',
          'cloud_clearance', 'cloud_object_margin', 'record_clouds', 'cloud_squeeze_force',
          'cloud_first_positions', 'cloud_first_orientations', 'select_pick_checks')


def executor_threads(get: Callable[[str], Any]) -> int:
    """Return the threads the executor needs so that cheap requests never wait."""
    return 4 + 1 + int(get('max_concurrent_computations')) + int(get('max_arm_selections'))


class GraspServer:
    """The grasp planner's services, action, topics and lists on ``node``."""

    def __init__(self, node: Node, get: Callable[[str], Any], hand: HandModel,
                 catalogue: dict[str, CatalogueEntry], params: PlannerParams) -> None:
        lazy.import_now()  # before the executor's threads use them (core/base/lazy)
        self.node, self.get, self.hand, self.params = node, get, hand, params
        self.stopping = threading.Event()
        self.limits: dict[str, Any] = {name: get(name) for name in LIMITS}
        cache_dir = Path(get('cache_dir')).expanduser()
        self.jobs = JobPool(WorkerSetup(str(get('hand_description')),
                                        str(get('arm_description')), str(cache_dir),
                                        int(get('job_niceness'))),
                            int(get('job_processes')), node.get_logger().warning)
        node.get_logger().info(f'job processes: {" ".join(map(str, self.jobs.pids))}')
        self.store = ListStore(hand, catalogue, cache_dir, int(get('workers')), self.stopping,
                               self.jobs)
        self.store.mesh_limits = (int(get('max_mesh_faces')), int(get('max_mesh_bytes')))
        record = get('record_path')
        self.recorder = McapRecorder(Path(record).expanduser()) if record else None
        if self.recorder is not None:
            node.get_logger().info(f'recording to {self.recorder.path}')
        self.topics: GraspTopics | None = None
        self._interfaces: list = []
        self._arm_warned = False
        self._arm_running = 0
        self._lock = threading.Lock()
        self._apply_limits()
        self._wake = node.create_guard_condition(lambda: None)
        self._precompute: threading.Thread | None = None
        self._pending_precompute = False
        node.add_on_set_parameters_callback(self._on_set_parameters)
        self._taking_parameters = True

    # -- life cycle -----------------------------------------------------------------
    def open(self) -> None:
        """Create the topics, services and action (serving starts)."""
        node, group = self.node, ReentrantCallbackGroup()
        self.topics = GraspTopics(node, self.hand, int(self.get('topic_grasp_count')),
                                  self.recorder)
        self._apply_limits()
        fqn = node.get_fully_qualified_name()
        self._answer_topics = {name: f'{fqn}/{name}/answers'
                               for name in ('get_grasps', 'select_grasps', 'compute_grasps')}
        self._interfaces = [
            node.create_service(GetGrasps, '~/get_grasps', self._on_get_grasps,
                                qos_profile=SERVICES, callback_group=group),
            node.create_service(SelectGrasps, '~/select_grasps', self._on_select_grasps,
                                qos_profile=SERVICES, callback_group=group),
            ActionServer(node, ComputeGrasps, '~/compute_grasps',
                         lambda goal: action.execute(self, goal),
                         goal_callback=lambda _: GoalResponse.ACCEPT,
                         cancel_callback=lambda _: CancelResponse.ACCEPT,
                         goal_service_qos_profile=SERVICES,
                         result_service_qos_profile=SERVICES,
                         cancel_service_qos_profile=SERVICES, callback_group=group)]

    def close_interfaces(self) -> None:
        """Remove services, action and topics (a lifecycle deactivate)."""
        for item in self._interfaces:
            if isinstance(item, ActionServer):
                item.destroy()
            else:
                self.node.destroy_service(item)
        self._interfaces = []
        if self.topics is not None:
            self.topics.destroy()
            self.topics = None
        # Entities in the executor's wait set are destroyed when the wait returns: wake it.
        self._wake.trigger()

    def start_precompute(self) -> None:
        """Load or compute every catalogued list in a background thread."""
        with self._lock:
            if self._precompute is not None and self._precompute.is_alive():
                self._pending_precompute = True  # run again with the latest parameters
                return
            self._precompute = threading.Thread(target=self._precompute_all,
                                                name='precompute', daemon=True)
            self._precompute.start()

    def _precompute_all(self) -> None:
        log = self.node.get_logger()
        while True:
            params = self.params
            self.store.queued.update(self.store.catalogue)
            ready = []
            for object_id in self.store.catalogue:
                if self.stopping.is_set():
                    return
                found = self._precompute_one(object_id, self.store.params_for(object_id, params),
                                             log)
                if found is not None:
                    ready.append(found)
            # Then the models a select needs, in every job process (budgets are searches):
            # after every list, so that none waits for the job processes to start.
            for found in ready:
                self._warm(found, log)
            with self._lock:
                if not self._pending_precompute or self.stopping.is_set():
                    break
                self._pending_precompute = False
        if self.stopping.is_set():
            return
        log.info(f'serving {len(self.store.catalogue)} objects for hand {self.hand.name}: '
                 f'{", ".join(self.store.catalogue)}')

    def _warm(self, found: GraspList, log) -> None:
        """Build the selection models of a list in every job process; warn of a bad arm."""
        try:
            warnings = self.jobs.run_everywhere(
                WarmJob(found.stats.get('cache_key', ''), found), self.stopping.is_set)
        except JobFailed as exc:
            if not self.stopping.is_set():
                log.warning(f'selection models not built: {exc}')
            return
        problem = next((w for w in warnings if w), '')
        if problem and not self._arm_warned:
            self._arm_warned = True
            log.warning(f'arm_description: {problem} (select_grasps with use_arm will fail)')

    def _precompute_one(self, object_id: str, params: PlannerParams, log
                        ) -> GraspList | None:
        """Load or compute one list (None when it cannot be had: logged)."""
        start, last = time.monotonic(), [time.monotonic()]

        def progress(done: int, total: int, found: int) -> None:
            if time.monotonic() - last[0] >= 2.0:
                last[0] = time.monotonic()
                log.info(f'{object_id}: {100 * done // max(total, 1)} % of {total} frames, '
                         f'{found} grasps so far')
        try:
            self.store.queued.discard(object_id)
            found = self.store.cached(object_id, params)
            if found is None:
                log.info(f'{object_id}: computing {params.positions * params.orientations} '
                         'frames')
                found, _ = self.store.get(object_id, params, compute=True, deadline=None,
                                          progress=progress)
                log.info(f'{object_id}: {len(found.grasps)} grasps computed in '
                         f'{time.monotonic() - start:.1f} s')
            else:
                log.info(f'{object_id}: {len(found.grasps)} grasps loaded from the cache')
            return found
        except (RequestError, PlannerInputError, JobFailed) as exc:
            if not self.stopping.is_set():
                log.warning(f'{object_id}: not precomputed: {exc}')
            return None
        finally:
            self.store.queued.discard(object_id)

    def stop(self, timeout: float = 5.0) -> None:
        """Stop computations, the job processes and the precompute thread (shutdown).

        Requests waiting for a job process are then answered "shutting down".
        """
        self.stopping.set()
        self.jobs.close()
        if self._precompute is not None:
            self._precompute.join(timeout)

    def close(self) -> None:
        """Send the queued topics, finish the recording; stop taking parameter changes."""
        if self._taking_parameters:
            self._taking_parameters = False
            self.node.remove_on_set_parameters_callback(self._on_set_parameters)
        if self.topics is not None:
            self.topics.stop()
        if self.recorder is not None:
            self.recorder.close()

    # -- parameters -------------------------------------------------------------------
    def _apply_limits(self, get: Callable[[str], Any] | None = None) -> None:
        """Hand the current limits and settings (``get``: name -> value) to the parts."""
        get = get or self.get
        self.store.max_concurrent = int(self.limits['max_concurrent_computations'])
        self.store.max_frames = int(self.limits['max_frames'])
        self.store.workers = int(get('workers'))
        if self.topics is not None:
            self.topics.marker_count = int(get('marker_count'))
            self.topics.friction = self.params.friction

    def _on_set_parameters(self, changed: list) -> SetParametersResult:
        changes = {p.name: p.value for p in changed}
        try:
            params = check_change(self.get, changes)
        except ConfigError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        replan = any(name in PLANNER_FIELDS for name in changes) and params != self.params
        self.params = params
        for name, value in changes.items():
            if name in self.limits:
                self.limits[name] = value
        self._apply_limits(lambda name: changes[name] if name in changes else self.get(name))
        if replan and self.get('precompute_at_start'):
            self.start_precompute()
        return SetParametersResult(successful=True)

    # -- helpers for the handlers -----------------------------------------------------
    def now(self):
        """Return the node clock's time as a message stamp."""
        return self.node.get_clock().now().to_msg()

    def request_limits(self) -> RequestLimits:
        """Geometry limits of a select request (parameters)."""
        lim = self.limits
        return RequestLimits(float(lim['max_distance']), int(lim['max_obstacles']),
                             int(lim['max_request_triangles']),
                             int(lim['max_request_vertices']))

    def list_for(self, object_id: str) -> tuple[GraspList, bool]:
        """Return the list of an object for a service request (computed within its budget)."""
        limit = float(self.limits['max_compute_seconds'])
        return self.store.get(object_id, self.store.params_for(object_id, self.params),
                              compute=limit > 0,
                              deadline=time.monotonic() + limit if limit > 0 else None,
                              budget=f'max_compute_seconds = {limit:g} s; use the '
                              'compute_grasps action for longer computations')

    @contextlib.contextmanager
    def arm_slot(self, use_arm: bool) -> Iterator[None]:
        """Hold one of the max_arm_selections slots (RequestError when none is free)."""
        if not use_arm:
            yield
            return
        limit = int(self.limits['max_arm_selections'])
        with self._lock:
            if self._arm_running >= limit:
                raise RequestError(f'{self._arm_running} arm selection(s) already running '
                                   f'(max_arm_selections = {limit}); try again later')
            self._arm_running += 1
        try:
            yield
        finally:
            with self._lock:
                self._arm_running -= 1

    # -- answers ----------------------------------------------------------------------
    def record_answer(self, interface: str, object_id: str, answer: Any,
                      request: Any = None) -> None:
        """Copy an answer into the recording as a RecordedAnswer (bag readers decode it).

        A select request's scene_cloud is recorded as its point count and the SHA-256 of
        its data, and whole only with ``record_clouds`` (a 640 x 480 cloud is about 5 MB).
        """
        if self.recorder is None:
            return
        msg = RecordedAnswer(header=Header(stamp=self.now()), interface=interface,
                             object_id=short(object_id), success=answer.success,
                             message=answer.message)
        cloud = getattr(request, 'scene_cloud', None)
        if cloud is not None and not clouds.is_empty(cloud):
            msg.cloud_points = cloud.width * cloud.height
            msg.cloud_sha256 = hashlib.sha256(bytes(cloud.data)).hexdigest()
            if self.limits['record_clouds']:
                msg.scene_cloud = cloud
        for name in ('grasps', 'packed_grasps', 'total_count', 'examined', 'from_cache',
                     'seconds', 'arm_states', 'base_poses'):
            if hasattr(answer, name):
                setattr(msg, name, getattr(answer, name))
        if hasattr(answer, 'grasp_count'):
            msg.total_count = answer.grasp_count
        if getattr(answer, 'grasps', None):
            msg.header.frame_id = answer.grasps[0].palm_pose.header.frame_id
        elif getattr(answer, 'packed_grasps', None) is not None and answer.packed_grasps.ranks:
            msg.header.frame_id = answer.packed_grasps.header.frame_id
        self.recorder.write(self._answer_topics[interface], msg, RESULTS)

    def _answer(self, interface: str, request, response, fill):
        """Run ``fill()`` for a service response; a failure becomes a clear message.

        Request and input errors give ``success: false`` with their message; anything
        else is logged and answered as an internal error, so the node keeps serving.
        """
        try:
            if self.stopping.is_set():
                raise RequestError('the node is shutting down')
            fill()
        except (RequestError, PlannerInputError) as exc:
            response.success, response.message = False, str(exc)
        except JobFailed as exc:
            if exc.kind == 'internal':
                self.node.get_logger().error(f'{interface} failed: {exc}')
            response.success = False
            response.message = 'the node is shutting down' if self.stopping.is_set() \
                else str(exc)
        except Exception as exc:  # the node must survive any request
            self.node.get_logger().error(f'{interface} failed: {type(exc).__name__}: {exc}')
            response.success = False
            response.message = f'internal error: {type(exc).__name__}: {exc}'
        self.record_answer(interface, request.object_id, response, request)
        return response

    def _on_get_grasps(self, request, response):
        return self._answer('get_grasps', request, response,
                            lambda: services.get_grasps(self, request, response))

    def _on_select_grasps(self, request, response):
        return self._answer('select_grasps', request, response,
                            lambda: services.select_grasps(self, request, response))
