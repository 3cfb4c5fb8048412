"""Plan every (hand, object) pair of a catalogue on Ray; resume what a run left undone.

Each pair is one Ray task running the same ``plan`` call as ``grasp-planner plan``
(one process per pair, ``workers=1`` inside it: Ray gives the parallelism). What a
task receives: the hand as the catalogue names it (a shipped name, or a path that must
exist on every node), the mesh file's bytes and name (so worker nodes need no copy of
the meshes), the scale and the planner options; with ``address`` (an existing
cluster) the grasp_planner_ros package itself is shipped too (Ray ``py_modules``), its
dependencies must be installed on the nodes. A task returns the list; the driver
writes it (atomically) and appends the index entry (index.py), so nothing on the
workers' disks matters but their hand-model cache (lists are not cached there). A
mesh that cannot be read, a planner error and a worker that dies (after Ray's retries)
make the pair "failed" with the message; the others go on. A second run skips the
pairs already done.
"""
from __future__ import annotations

import logging
import os
import tempfile
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..core.base.errors import PlannerInputError
from ..core.hand.model import load_hand, resolve_hand_path
from ..core.lists.grasp_list import from_dict, write_grasp_list
from . import index
from .catalogue import Catalogue, CatalogueObject

TASK_RETRIES = 2  # Ray resubmits a task whose worker died this many times
_log = logging.getLogger(__name__)
PairProgress = Callable[[dict[str, Any]], None]  # called with each finished index entry


@dataclass
class BatchSummary:
    """What a run did: pairs done now, failed now, skipped (done before), wall seconds."""

    done: int
    failed: int
    skipped: int
    seconds: float


def plan_pair(hand: str, mesh_path: str, mesh_bytes: bytes, scale: float,
              options: dict[str, Any], cache_dir: str | None) -> dict[str, Any]:
    """Plan one pair (runs in a Ray worker): {'list': list dict, 'seconds'} or {'error'}.

    The mesh (``mesh_path`` on the driver) is written under its own file name into a
    private folder, so the list names the object as ``plan`` on the original file does;
    an error message names the driver's path.
    """
    from ..core.search.planner import PlannerParams, plan
    start = time.perf_counter()
    mesh = Path(mesh_path)
    try:
        with tempfile.TemporaryDirectory(prefix='grasp_batch_') as folder:
            mesh = Path(folder) / Path(mesh_path).name
            mesh.write_bytes(mesh_bytes)
            params = PlannerParams(**options)
            planning = plan
            if params.pick_checks:  # MuJoCo: imported for lists that try picks only
                from ..core.picking.support_picks import plan_with_picks
                planning = plan_with_picks
            result = planning(hand, mesh, scale, params, workers=1, cache_dir=cache_dir,
                              cache_lists=False)
    except PlannerInputError as exc:
        return {'error': str(exc).replace(str(mesh), mesh_path)}
    except Exception as exc:  # anything a bad input can raise: recorded, never fatal
        return {'error': f'{type(exc).__name__}: {exc}'.replace(str(mesh), mesh_path)}
    return {'list': result.to_dict(), 'seconds': time.perf_counter() - start}


def _entry(hand: str, hand_name: str, obj: CatalogueObject, options: dict[str, Any],
           **values: Any) -> dict[str, Any]:
    return {'hand': hand, 'hand_name': hand_name, 'object': obj.id, 'mesh': str(obj.mesh),
            'scale': obj.scale, 'options': options, **values}


def _failed(hand: str, hand_name: str, obj: CatalogueObject, options: dict[str, Any],
            error: str) -> dict[str, Any]:
    return _entry(hand, hand_name, obj, options, status='failed', grasps=0, seconds=0.0,
                  error=error)


def _start_ray(workers: int, address: str | None) -> Any:
    import ray
    from .. import __file__ as package_init
    if address:
        try:
            ray.init(address=address, logging_level=logging.WARNING,
                     runtime_env={'py_modules': [str(Path(package_init).parent)]})
        except (ConnectionError, RuntimeError, ValueError) as exc:
            raise PlannerInputError(f'--address {address}', f'cannot connect to the Ray '
                                    f'cluster: {exc} (a cluster with token authentication '
                                    'needs RAY_AUTH_MODE=token and its token here too, see '
                                    'docs/batch.md)') from None
    else:
        ray.init(num_cpus=workers, include_dashboard=False, logging_level=logging.WARNING,
                 object_store_memory=256 * 2 ** 20)
    return ray


def run_batch(catalogue: Catalogue, out: str | Path, workers: int = 2,
              address: str | None = None, cache_dir: str | None = None,
              progress: PairProgress | None = None) -> BatchSummary:
    """Plan every pair of ``catalogue`` not yet done in ``out`` (module doc).

    ``workers``: CPUs of the local Ray instance (ignored with ``address``, an existing
    cluster's address); ``cache_dir``: the hand-model cache on each worker (None: none;
    the lists are kept in ``out`` only). Raises PlannerInputError for a bad hand or
    options before any planning.
    """
    start = time.perf_counter()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    catalogue.params()  # bad options fail now, named
    names = {}
    for hand in catalogue.hands:
        names[hand] = load_hand(resolve_hand_path(hand)).name
    previous = index.read_index(out)
    todo, skipped, failed = [], 0, 0
    for hand, obj in catalogue.pairs():
        if index.is_done(out, previous.get((hand, obj.id))):
            skipped += 1
            continue
        todo.append((hand, obj))

    def record(entry: dict[str, Any]) -> None:
        index.append_entry(out, entry)
        if progress is not None:
            progress(entry)

    tasks = []
    for hand, obj in todo:
        problem = _unreadable(obj.mesh)
        if problem:
            failed += 1
            record(_failed(hand, names[hand], obj, catalogue.options, problem))
        else:
            tasks.append((hand, obj))
    done = 0
    if tasks:
        ray = _start_ray(workers, address)
        try:
            remote = ray.remote(max_retries=TASK_RETRIES, num_cpus=1)(plan_pair)
            # A bounded number of tasks in flight: the meshes' bytes enter the object store
            # as their tasks start, not all at once (a catalogue of thousands).
            window = max(4, 2 * int(ray.cluster_resources().get('CPU', 1)))
            waiting = iter(tasks)
            pending: dict[Any, tuple[str, CatalogueObject]] = {}
            while True:
                for hand, obj in waiting:
                    try:
                        data = obj.mesh.read_bytes()
                    except OSError as exc:
                        failed += 1
                        record(_failed(hand, names[hand], obj, catalogue.options,
                                       _unreadable(obj.mesh, exc)))
                        continue
                    pending[remote.remote(hand, str(obj.mesh), data, obj.scale,
                                          catalogue.options, cache_dir)] = (hand, obj)
                    if len(pending) >= window:
                        break
                if not pending:
                    break
                ready, _ = ray.wait(list(pending), num_returns=1)
                for ref in ready:
                    hand, obj = pending.pop(ref)
                    try:
                        result = ray.get(ref)
                    except ray.exceptions.RayError as exc:
                        result = {'error': f'{type(exc).__name__}: '
                                           f'{str(exc).strip().splitlines()[0]}'}
                    ok = _finish(out, hand, names[hand], obj, catalogue.options, result, record)
                    done += ok
                    failed += not ok
        finally:
            if not address:
                ray.shutdown()
    return BatchSummary(done, failed, skipped, time.perf_counter() - start)


def _unreadable(mesh: Path, error: OSError | None = None) -> str:
    """Why a mesh file cannot be read ('' when it can); ``error``: the read's own error."""
    if error is not None:
        why = error.strerror or str(error)
    elif mesh.is_file() and os.access(mesh, os.R_OK):
        return ''
    else:
        why = 'No such file or directory' if not mesh.exists() else 'not a readable file'
    return f'{mesh}: cannot read the mesh file: {why}'


def _finish(out: Path, hand: str, hand_name: str, obj: CatalogueObject,
            options: dict[str, Any], result: dict[str, Any],
            record: Callable[[dict[str, Any]], None]) -> bool:
    """Write a pair's list and its index entry; True when it is done."""
    if 'error' in result:
        record(_failed(hand, hand_name, obj, options, result['error']))
        return False
    grasp_list = from_dict(result['list'], f'result of {hand} / {obj.id}')
    grasp_list.object['mesh'] = str(obj.mesh)  # the driver's file, as plan would write
    relative = index.list_path(hand_name, obj.id)
    (out / relative).parent.mkdir(parents=True, exist_ok=True)
    write_grasp_list(grasp_list, out / relative)
    record(_entry(hand, hand_name, obj, options, status='done',
                  grasps=len(grasp_list.grasps), seconds=round(result['seconds'], 3),
                  list=relative))
    return True
