"""The ``~/compute_grasps`` action: compute (or load) a list, with feedback and cancel.

Feedback every 0.2 s: frames done, frames total, grasps found. A goal runs under
``max_action_seconds``; cancelling it, or the node shutting down, stops the computation
at its next check and stores nothing. A goal without an object id plans for the object
its ``object_cloud`` shows (one depth view, at most ``max_cloud_points``): the object
gets an id (``cloud_<hash>``, in the result) and is served like a catalogued one; with
``cloud_first_positions`` / ``cloud_first_orientations`` giving fewer frames, a first,
coarser list of it is planned and served (get_grasps, select_grasps, the topics) while
the full list computes, and the feedback's ``first_list_grasps`` says it is there.
"""
from __future__ import annotations

import time
from collections.abc import Callable

from grasp_planner_interfaces.action import ComputeGrasps

from ...core.base.errors import PlannerInputError
from ...core.base.options import COMPLETIONS
from ..messages.clouds import is_empty
from ...core.lists.grasp_list import GraspList
from ...core.search.planner import PlannerParams, PlanningStopped
from ...jobs.pool import JobFailed
from .catalogue import RequestError
from .parameters import cloud_first_params, cloud_goal_params, with_planner
from .services import request_cloud
from .state import ServerState


def execute(server: ServerState, goal_handle) -> ComputeGrasps.Result:
    """Run one compute_grasps goal; the result says what happened (never raises)."""
    req = goal_handle.request
    result = ComputeGrasps.Result()
    start = time.monotonic()
    last = [0.0]
    first_grasps = [0]
    object_id = req.object_id

    def progress(done: int, total: int, found: int) -> None:
        now = time.monotonic()
        if now - last[0] > 0.2 or done == total:
            last[0] = now
            goal_handle.publish_feedback(ComputeGrasps.Feedback(
                frames_done=done, frames_total=total, grasps_found=found,
                object_id=object_id, first_list_grasps=first_grasps[0]))
    try:
        if not object_id:
            object_id = cloud_object(server, req)
        result.object_id = object_id
        params = with_planner(server.store.params_for(object_id, server.params),
                              req.positions, req.orientations)
        params.validate()
        first = cloud_first_params(params, server.limits.__getitem__) \
            if not req.object_id else None
        if first is not None and server.store.cached(object_id, params, first=False) is None:
            first_list, _ = _computed(server, goal_handle, object_id, first, start, progress)
            server.store.serve_first(object_id, first_list)
            first_grasps[0] = len(first_list.grasps)
            _publish(server, object_id, first_list)
            last[0] = 0.0  # said at once
            progress(0, 0, 0)  # the full list's frames: not known yet
        try:
            grasp_list, from_cache = _computed(server, goal_handle, object_id, params, start,
                                               progress)
        finally:
            server.store.serve_first(object_id, None)
        result.success, result.from_cache = True, from_cache
        result.grasp_count = len(grasp_list.grasps)
        result.message = (f'{result.grasp_count} grasps for {object_id!r} '
                          f'({"cached" if from_cache else "computed"})')
        _publish(server, object_id, grasp_list)
        goal_handle.succeed()
    except PlanningStopped as exc:
        result.success, result.message = False, f'canceled: {exc}'
        goal_handle.canceled()
    except (RequestError, PlannerInputError) as exc:
        result.success, result.message = False, str(exc)
        goal_handle.abort()
    except JobFailed as exc:  # its job process died, or none was free: said as it is
        if exc.kind == 'internal':
            server.node.get_logger().error(f'compute_grasps failed: {exc}')
        result.success, result.message = False, str(exc)
        goal_handle.abort()
    except Exception as exc:  # the node must survive any goal
        server.node.get_logger().error(f'compute_grasps failed: {type(exc).__name__}: {exc}')
        result.success = False
        result.message = f'internal error: {type(exc).__name__}: {exc}'
        goal_handle.abort()
    result.seconds = time.monotonic() - start
    server.record_answer('compute_grasps', object_id, result)
    return result


def _computed(server: ServerState, goal_handle, object_id: str, params: PlannerParams,
              start: float, progress: Callable[[int, int, int], None]
              ) -> tuple[GraspList, bool]:
    """Return (the object's list for ``params``, from a cache?) within the goal's budget."""
    limit = server.limits['max_action_seconds']
    return server.store.get(object_id, params, compute=True,
                            deadline=start + limit if limit > 0 else None,
                            budget=f'max_action_seconds = {limit:g} s', progress=progress,
                            should_stop=lambda: goal_handle.is_cancel_requested, first=False)


def _publish(server: ServerState, object_id: str, grasp_list: GraspList) -> None:
    """Put a list the goal computed or loaded on the node's topics."""
    entry, stamp = server.store.entry(object_id), server.now()
    server.topics.publish(
        server.store.messages(object_id, grasp_list, server.topics.count, stamp),
        entry.frame_id, object_id, 'compute_grasps', grasp_list.stats.get('cache_key', ''),
        len(grasp_list.grasps), stamp, same_as_last=True)


def cloud_object(server: ServerState, req) -> str:
    """Make the object of a goal's ``object_cloud`` and return its id (RequestError).

    Its list is planned (and then served) with the goal's frames, where it gives them.
    """
    cloud = req.object_cloud
    if is_empty(cloud):
        raise RequestError('a goal needs an object_id or an object_cloud (one depth view '
                           'of the object, with its viewpoint)')
    if not cloud.header.frame_id:
        raise RequestError('object_cloud.header.frame_id is empty: the frame of its points '
                           "becomes the list's object frame")
    completion = req.completion or 'mirror'
    if completion not in COMPLETIONS:
        raise RequestError(f'completion must be one of {", ".join(COMPLETIONS)} or empty, '
                           f'got {req.completion!r}')
    support = list(req.support)
    if support and len(support) != 4:
        raise RequestError(f'support must be 4 numbers (a, b, c, d) or none, got {len(support)}')
    view = (req.viewpoint.x, req.viewpoint.y, req.viewpoint.z)
    return server.store.add_cloud(request_cloud(server, cloud, 'object_cloud'), view,
                                  support or None, completion, cloud.header.frame_id,
                                  with_planner(cloud_goal_params(server.params,
                                                                 server.limits.__getitem__),
                                               req.positions, req.orientations),
                                  int(server.limits['max_cloud_points']))
