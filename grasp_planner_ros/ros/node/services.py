"""The node's services: ``~/get_grasps`` (a sorted list) and ``~/select_grasps`` (paper 3.7).

Every numeric request field is checked before use (counts, distances, poses within
``max_distance``, obstacle and mesh sizes), so bad input gets ``success: false`` with
the field's name, never an internal error. A selection runs under a time budget
(``max_select_seconds``, with the arm ``max_select_arm_seconds``) and answers with the
grasps found so far and ``stopped_early`` when it runs out; at most
``max_arm_selections`` arm selections run at once, others are refused at once, so they
never hold the executor threads that cheap requests need. A selection runs in one of the
node's job processes (jobs/): the handler checks the request, waits and converts. A
request's ``scene_cloud`` is read here (its points, within ``max_cloud_points`` and in the
request frame) and made obstacles in the job process (core/selection/scene_cloud.py).
"""
from __future__ import annotations

import math

import numpy as np
from grasp_planner_interfaces.srv import GetGrasps, SelectGrasps
from sensor_msgs.msg import JointState

from ...core.selection.arm import ring_bases
from ...jobs.tasks import SelectAnswer, SelectJob
from ..messages import clouds, conversions
from ..messages.packed import packed_msg
from .catalogue import RequestError
from .state import ServerState


def check_count(server: ServerState, count: int) -> None:
    """Refuse a max_count of 0 or over the max_grasps_per_response limit."""
    if count <= 0:
        raise RequestError('max_count must be positive')
    if count > server.limits['max_grasps_per_response']:
        raise RequestError(f'max_count {count} is over the max_grasps_per_response limit '
                           f'({server.limits["max_grasps_per_response"]})')


def get_grasps(server: ServerState, request: GetGrasps.Request,
               response: GetGrasps.Response) -> None:
    """Fill a GetGrasps response: the first max_count grasps of the object's list."""
    check_count(server, request.max_count)
    grasp_list, from_cache = server.list_for(request.object_id)
    store, stamp = server.store, server.now()
    first = store.first_note(request.object_id, grasp_list)
    entry = store.entry(request.object_id)
    key = grasp_list.stats.get('cache_key', '')
    # One conversion (and one restamp) serves the answer and the topics.
    msgs = store.messages(request.object_id, grasp_list,
                          max(request.max_count, server.topics.count), stamp)
    if request.packed:
        response.packed_grasps = packed_msg(
            store.packed(request.object_id, grasp_list), request.max_count, entry.frame_id,
            stamp, conversions.grasp_id_prefix(request.object_id, key))
        served = len(response.packed_grasps.ranks)
    else:
        response.grasps = msgs[:request.max_count]
        served = len(response.grasps)
    response.success = True
    response.total_count = len(grasp_list.grasps)
    response.from_cache = from_cache
    origin = 'cached' if from_cache else 'computed'
    response.message = (f'{served} of {len(grasp_list.grasps)} grasps for '
                        f'{request.object_id!r} ({origin})' + first)
    server.topics.publish(msgs, entry.frame_id, request.object_id, 'get_grasps', key,
                          len(grasp_list.grasps), stamp, same_as_last=True)


def _distance(value: float, name: str, bound: float, low: float = 0.0) -> float:
    """Return a request distance (m) checked finite and in [low, bound] (RequestError)."""
    if not (math.isfinite(value) and low <= value <= bound):
        raise RequestError(f'{name} must be in [{low:g}, {bound:g}] m (max_distance), got '
                           f'{value}')
    return value


def _bases(server: ServerState, request: SelectGrasps.Request, object_pose) -> list:
    """Return the arm base poses a request asks for (checked before any is built)."""
    bound = server.limits['max_distance']
    if request.use_base_pose:
        return [conversions.pose_to_matrix(request.base_pose, 'base_pose', bound)]
    r_min = _distance(request.base_ring_min, 'base_ring_min', bound)
    r_max = _distance(request.base_ring_max, 'base_ring_max', bound)
    if r_min == 0 and r_max == 0:
        r_min, r_max = 0.3, 0.9
    if r_min > r_max:
        raise RequestError(f'base_ring_min ({r_min}) must not exceed base_ring_max ({r_max})')
    count = request.base_samples or 30
    if count > 1000:
        raise RequestError(f'base_samples must be at most 1000, got {count}')
    return ring_bases(object_pose[:3, 3], r_min, r_max, count)


def request_cloud(server: ServerState, cloud, name: str) -> np.ndarray:
    """Return the finite points (N,3, the cloud's frame) of a request's PointCloud2 ``name``.

    RequestError for a cloud over ``max_cloud_points`` (width x height) or malformed.
    """
    count, limit = cloud.width * cloud.height, int(server.limits['max_cloud_points'])
    if count > limit:
        raise RequestError(f'{name} has {count} points, over the max_cloud_points limit '
                           f'({limit})')
    try:
        return clouds.cloud_xyz(cloud, name)
    except clouds.CloudError as exc:
        raise RequestError(str(exc)) from None


def scene_points(server: ServerState, request: SelectGrasps.Request
                 ) -> tuple[np.ndarray | None, float]:
    """Return a request's cloud points (N,3 float32, request frame) and clearance (m).

    None without a cloud. RequestError for a cloud in another frame than object_pose (the
    node has no tf: transform it first), a clearance out of (0, 0.1] m, a cloud over
    ``max_cloud_points``, malformed, without a finite point, or beyond ``max_distance``.
    """
    cloud = request.scene_cloud
    clearance = request.cloud_clearance or float(server.limits['cloud_clearance'])
    if clouds.is_empty(cloud):
        return None, clearance
    frame = request.object_pose.header.frame_id
    if cloud.header.frame_id != frame:
        raise RequestError(f'scene_cloud is in frame {cloud.header.frame_id!r} but object_pose '
                           f'in {frame!r}: transform the cloud into the request frame first '
                           '(the node has no tf)')
    if not (math.isfinite(clearance) and 0 < clearance <= 0.1):
        raise RequestError(f'cloud_clearance must be in (0, 0.1] m, got {clearance}')
    count = cloud.width * cloud.height
    points = request_cloud(server, cloud, 'scene_cloud')
    if not len(points):
        raise RequestError(f'scene_cloud: none of its {count} points is finite (all NaN or '
                           'inf)')
    bound = server.limits['max_distance']
    if float(np.abs(points).max()) > bound:
        raise RequestError(f'scene_cloud: a point lies beyond max_distance ({bound:g} m)')
    return np.asarray(points, dtype=np.float32), clearance


def select_grasps(server: ServerState, request: SelectGrasps.Request,
                  response: SelectGrasps.Response) -> None:
    """Fill a SelectGrasps response: the valid grasps where the object is, best first."""
    check_count(server, request.max_count)
    frame = request.object_pose.header.frame_id
    if not frame:
        raise RequestError('object_pose.header.frame_id is empty')
    bound = server.limits['max_distance']
    distance = request.approach_distance or 0.1
    if not (math.isfinite(distance) and 0 < distance <= min(2.0, bound)):
        raise RequestError(f'approach_distance must be in (0, 2] m, got {distance}')
    pose = conversions.pose_to_matrix(request.object_pose.pose, 'object_pose.pose', bound)
    obstacles = conversions.obstacles_from_request(request, server.request_limits())
    cloud, clearance = scene_points(server, request)
    bases = _bases(server, request, pose) if request.use_arm else None
    budget = float(server.limits['max_select_arm_seconds' if request.use_arm
                                 else 'max_select_seconds'])
    with server.arm_slot(request.use_arm):
        grasp_list, _ = server.list_for(request.object_id)
        first = server.store.first_note(request.object_id, grasp_list)
        key = grasp_list.stats.get('cache_key', '')
        # The budget is the search's (the job process builds a list's models once, outside
        # it); waiting for a free job process may take as long again.
        answer: SelectAnswer = server.jobs.run(
            SelectJob(key, grasp_list, distance, pose, obstacles, request.max_count,
                      request.use_arm, bases, budget, cloud, clearance,
                      float(server.limits['cloud_object_margin']),
                      int(server.limits['select_pick_checks'])),
            should_stop=server.stopping.is_set, wait=budget)
    result = answer.selection
    if request.use_arm:
        response.arm_states = [JointState(header=request.object_pose.header,
                                          name=answer.arm_joint_names,
                                          position=s.arm.q.tolist()) for s in result.grasps]
        response.base_poses = [conversions.matrix_to_pose(s.arm.base) for s in result.grasps]
    stamp = server.now()
    grasps = conversions.selected_msgs(result, request.object_id, frame, stamp, key)
    response.success, response.grasps = True, grasps
    response.examined, response.stopped_early = result.examined, result.stopped_early
    early = (f'; stopped early: the {budget:g} s budget ran out'
             if result.stopped_early else '')
    response.message = result.summary(len(grasp_list.grasps)) + early + first
    server.topics.publish(grasps, frame, request.object_id, 'select_grasps', key,
                          len(grasps), stamp)
