"""The node's grasp lists: looked up in memory and in the cache, or computed, one per object.

A list is known by its cache key (hand, mesh, scale, planner parameters), so a change of
the planner parameters simply makes the next look-up load or compute another list. While
an object is computing, other requests for it are answered at once with the progress
("computing, 42 % done") instead of waiting, or, where a compute_grasps goal asked for
one, with a first, coarser list of it (serve_first) until the full one is there.
Computations run in the node's job processes (jobs/pool.py): the calling thread only
waits, relays progress and cancels. Messages of a list are converted once per (object,
key): a served list never changes.
"""
from __future__ import annotations

import threading
import time
from collections.abc import Callable
from pathlib import Path

from ...core.base.errors import PlannerInputError
from ...core.hand.model import HandModel
from ...core.lists.grasp_list import GraspList, read_grasp_list
from ...core.objects.model import MAX_FACES, MAX_MESH_BYTES
from ...core.search.plan_keys import plan_key
from ...core.search.planner import PlannerParams, PlanningStopped, load_cached
from ...jobs.pool import JobFailed, JobPool
from ...jobs.tasks import PlanJob
from ..messages import conversions
from ..messages.packed import PackedList, pack_list
from .parameters import CatalogueEntry, frames_problem, short


def _batch_list(path: Path, key: str) -> GraspList | None:
    """Return a batch folder's list when it was made from the same inputs (cache key)."""
    try:
        found = read_grasp_list(path)
    except PlannerInputError:
        return None
    if found.stats.get('cache_key') != key:
        return None  # the hand, mesh or options changed since the batch: compute anew
    found.stats['cached'] = True
    return found


class RequestError(Exception):
    """A request cannot be served: the message says why."""


class ListStore:
    """Grasp lists of a catalogue for one hand; thread-safe."""

    def __init__(self, hand: HandModel, catalogue: dict[str, CatalogueEntry],
                 cache_dir: Path, workers: int, stop: threading.Event, jobs: JobPool) -> None:
        self.hand, self.catalogue, self.cache_dir = hand, catalogue, cache_dir
        self.jobs = jobs
        self.workers = workers
        self.max_concurrent = 1
        self.max_frames = 200_000
        self.mesh_limits = (MAX_FACES, MAX_MESH_BYTES)  # bind every computation, not only start
        self._stop = stop  # set at shutdown: every computation ends at its next check
        self._lists: dict[str, GraspList] = {}
        self._progress: dict[str, tuple[int, int]] = {}  # object -> (frames done, total)
        self._first: dict[str, GraspList] = {}  # object -> its first list, while computing
        self.queued: set[str] = set()  # objects the background precompute will do next
        self._msgs: dict[tuple[str, str], list] = {}
        self._packed: dict[tuple[str, str], PackedList] = {}
        self._lock = threading.Lock()

    def entry(self, object_id: str) -> CatalogueEntry:
        """Return the catalogue entry of an object (RequestError naming the known ids)."""
        if object_id not in self.catalogue:
            raise RequestError(f'unknown object id {short(object_id, 64)!r}; catalogue: '
                               f'{", ".join(sorted(self.catalogue))}')
        return self.catalogue[object_id]

    def add_cloud(self, points, viewpoint: tuple[float, float, float], support,
                  completion: str, frame_id: str, params: PlannerParams,
                  max_points: int) -> str:
        """Make an object of one depth view's points and return its id (cloud_<hash>).

        The solid (core/search/cloud_plans.py) is written once into the cache's clouds/
        folder; the object joins the catalogue with ``params`` planning it from that view
        (contacts on the seen or completed surface). The same cloud gets the same id:
        sent again, after a restart too, its list loads from the cache.
        """
        from ...core.search.cloud_plans import cloud_params, cloud_solid_file
        path = cloud_solid_file(points, viewpoint, self.cache_dir / 'clouds', support,
                                None, max_points, completion)
        entry = CatalogueEntry(path, 1.0, frame_id,
                               cloud_params(params, viewpoint, support, completion))
        with self._lock:
            self.catalogue[path.stem] = entry
        return path.stem

    def params_for(self, object_id: str, params: PlannerParams) -> PlannerParams:
        """Return the planner parameters of an object's list: its batch's, else ``params``."""
        entry = self.catalogue.get(object_id)
        return entry.params if entry is not None and entry.params is not None else params

    def _computing(self, object_id: str) -> RequestError:
        done, total = self._progress.get(object_id, (0, 0))
        share = f', {100 * done // total} % done' if total else ', queued'
        return RequestError(f'object {object_id!r} is computing{share}; try again later or '
                            'follow the compute_grasps action')

    def cached(self, object_id: str, params: PlannerParams, first: bool = True
               ) -> GraspList | None:
        """Return the list of an object from memory or the disk cache, or None.

        ``first``: a first list served for it (serve_first) answers instead.
        """
        entry = self.entry(object_id)
        key = plan_key(self.hand, entry.mesh, entry.scale, params)
        with self._lock:
            known = self._lists.get(object_id)
            if known is not None and known.stats.get('cache_key') == key:
                return known
            if first and object_id in self._first:
                return self._first[object_id]
            if object_id in self._progress or object_id in self.queued:
                raise self._computing(object_id)
        found = load_cached(self.hand, entry.mesh, entry.scale, params, self.cache_dir)
        if found is None and entry.list_file is not None:
            found = _batch_list(entry.list_file, key)
        if found is not None:
            with self._lock:
                self._lists[object_id] = found
        return found

    def serve_first(self, object_id: str, grasp_list: GraspList | None) -> None:
        """Serve ``grasp_list`` for the object until called again with None.

        A compute_grasps goal's first, coarser list (fewer frames), answered to every
        look-up of the object while its full list computes.
        """
        with self._lock:
            if grasp_list is None:
                self._first.pop(object_id, None)
            else:
                self._first[object_id] = grasp_list

    def first_note(self, object_id: str, grasp_list: GraspList) -> str:
        """Return what an answer from ``grasp_list`` says when it is a first list, else ''."""
        with self._lock:
            if self._first.get(object_id) is not grasp_list:
                return ''
        frames = grasp_list.stats.get('frames', '?')
        return (f'; from a first list ({frames} grasp frames) while the full list computes: '
                'ask again when the compute_grasps goal ends')

    def get(self, object_id: str, params: PlannerParams, compute: bool,
            deadline: float | None, budget: str = '',
            progress: Callable[[int, int, int], None] | None = None,
            should_stop: Callable[[], bool] | None = None, first: bool = True
            ) -> tuple[GraspList, bool]:
        """Return the list of an object and whether it came from a cache (memory or disk).

        ``deadline`` (time.monotonic) bounds a computation; ``budget`` names that limit in
        the message of a computation stopped by it; ``first``: as in cached (False: the
        list of ``params`` itself, as the goal that serves a first list wants).
        """
        found = self.cached(object_id, params, first)
        if found is not None:
            return found, True
        if not compute:
            raise RequestError(f'no cached list for {object_id!r} and computing is disabled '
                               '(max_compute_seconds = 0); use the compute_grasps action')
        problem = frames_problem(params, self.max_frames)
        if problem:
            raise RequestError(problem)
        entry = self.entry(object_id)
        with self._lock:
            if object_id in self._progress:
                raise self._computing(object_id)
            if len(self._progress) >= self.max_concurrent:
                raise RequestError(f'{len(self._progress)} computation(s) already running '
                                   f'(max_concurrent_computations = {self.max_concurrent}); '
                                   'try again later')
            self._progress[object_id] = (0, params.positions * params.orientations)

        def report(done: int, total: int, grasps: int) -> None:
            self._progress[object_id] = (done, total)
            if progress is not None:
                progress(done, total, grasps)

        def stop() -> bool:
            return self._stop.is_set() or \
                (deadline is not None and time.monotonic() > deadline) or \
                bool(should_stop and should_stop())
        job = PlanJob(str(entry.mesh), entry.scale, params, self.workers, self.mesh_limits,
                      deadline)
        try:
            result = self.jobs.run(job, report, stop, wait=None if deadline is None
                                   else max(0.0, deadline - time.monotonic()))
        except JobFailed as exc:
            if self._stop.is_set() or exc.kind == 'closed':
                raise RequestError('the node is shutting down') from None
            raise
        except PlanningStopped as exc:
            if self._stop.is_set():
                raise RequestError('the node is shutting down') from None
            if deadline is not None and time.monotonic() > deadline:
                raise RequestError(f'computing {object_id!r} exceeded its time budget '
                                   f'({budget}, {exc}); nothing was stored') from None
            raise
        finally:
            with self._lock:
                self._progress.pop(object_id, None)
        with self._lock:
            self._lists[object_id] = result
        return result, False

    def messages(self, object_id: str, grasp_list: GraspList, count: int, stamp) -> list:
        """Return the grasp messages of the first ``count`` grasps, stamped ``stamp``.

        Converted once per list; each answer sets its own stamp on the headers (a served
        list's content never changes, its stamp is the time of the answer).
        """
        key = (object_id, grasp_list.stats.get('cache_key', ''))
        with self._lock:
            msgs = self._msgs.get(key)
        if msgs is None:
            entry = self.catalogue[object_id]
            msgs = conversions.grasp_msgs(grasp_list, object_id, entry.frame_id, stamp,
                                          key[1], len(grasp_list.grasps))
            with self._lock:
                self._msgs[key] = msgs
        out = msgs[:count]
        conversions.restamp(out, stamp)
        return out

    def packed(self, object_id: str, grasp_list: GraspList) -> PackedList:
        """Return the packed arrays of a list (made once per list)."""
        key = (object_id, grasp_list.stats.get('cache_key', ''))
        with self._lock:
            packed = self._packed.get(key)
        if packed is None:
            packed = pack_list(grasp_list)
            with self._lock:
                self._packed[key] = packed
        return packed
