"""Plans for objects known only from one depth view: ``plan_from_cloud``.

The cloud becomes a closed solid (objects/cloud_solid.py: the seen surface and the volume
it hides), written once as ``cloud_<id>.ply`` in a folder of such solids, where ``<id>``
is a content hash of the cloud, the viewpoint, the support and the depth bound; the
list is planned on that mesh with contacts on the seen surface only
(PlannerParams.viewpoint) and cached like any other. From then on the solid is an object
like a catalogued mesh: its list's object frame is the cloud's frame.
"""
from __future__ import annotations

import dataclasses
import hashlib
from pathlib import Path

import numpy as np

from ..base.errors import StopCheck
from ..lists.grasp_list import GraspList, atomic_write_bytes
from ..objects.cloud_solid import checked_solid
from ..objects.cloud_surface import MAX_POINTS, check_cloud, unit_plane
from .params import PlannerParams
from .planner import ListPass, plan
from .results import Progress

SOLID_PREFIX = 'cloud_'
ID_CHARS = 16  # hex digits of the content hash in an object's id
SOLID_REVISION = 2  # how cloud_solid builds a solid: a new one gets new ids


def cloud_id(points: np.ndarray, viewpoint: np.ndarray, support: np.ndarray | None,
             depth: float | None, completion: str) -> str:
    """Return the object id of a cloud: ``cloud_`` and 16 hex digits of its content hash."""
    digest = hashlib.sha256(f'cloud solid v{SOLID_REVISION}\n'.encode())
    digest.update(np.ascontiguousarray(points, dtype=np.float64).tobytes())
    digest.update(np.asarray(viewpoint, np.float64).tobytes())
    digest.update(b'-' if support is None else np.asarray(support, np.float64).tobytes())
    digest.update(f'{depth!r} {completion}'.encode())
    return SOLID_PREFIX + digest.hexdigest()[:ID_CHARS]


def cloud_solid_file(points: np.ndarray, viewpoint: object, folder: str | Path,
                     support: object = None, depth: float | None = None,
                     max_points: int = MAX_POINTS, completion: str = 'none') -> Path:
    """Return the solid's mesh file in ``folder``, built and written (atomically) if new.

    Arguments as objects/cloud_solid.object_solid; PlannerInputError on bad input.
    """
    pts, view = check_cloud(points, viewpoint, max_points)
    plane = unit_plane(support)
    path = Path(folder) / f'{cloud_id(pts, view, plane, depth, completion)}.ply'
    if not path.is_file():
        solid = checked_solid(pts, view, plane, depth, completion)
        atomic_write_bytes(path, solid.export(file_type='ply'))
    return path


def cloud_params(params: PlannerParams, viewpoint: object, support: object,
                 completion: str) -> PlannerParams:
    """Return ``params`` for a cloud's solid: contacts as seen, its table as its support.

    ``viewpoint`` and ``support`` as cloud_solid_file takes them (checked there). No
    resting poses of the solid's own; pick checks (``params.pick_checks``) and a
    fingertips' press (``params.table_press``) only with a support: the picks are tried
    on the solid standing on that table (a guess of the object,
    picking/support_picks.py), and without one there is neither a pose to try nor a
    table to press.
    """
    view = tuple(float(v) for v in np.asarray(viewpoint, float).reshape(-1))
    plane = unit_plane(support)
    seen_on = plane is not None
    return dataclasses.replace(params, viewpoint=view, completed=completion != 'none',
                               supports=0, pick_checks=params.pick_checks if seen_on else 0,
                               table_press=params.table_press if seen_on else 0.0,
                               table=tuple(float(v) for v in plane) if seen_on else None)


def plan_from_cloud(hand: str | Path, points: np.ndarray, viewpoint: object,
                    params: PlannerParams | None = None, *, solids_dir: str | Path,
                    support: object = None, depth: float | None = None,
                    completion: str = 'none', max_points: int = MAX_POINTS, workers: int = 1,
                    cache_dir: str | Path | None = None, progress: Progress | None = None,
                    should_stop: StopCheck | None = None, cache_lists: bool = True,
                    pick_pass: ListPass | None = None) -> GraspList:
    """Plan (or load) the list of an object seen from one viewpoint.

    ``points`` (N,3, m) and ``viewpoint`` (3, m) in one frame, the list's object frame;
    ``support``: the plane (a, b, c, d, normal up) it stands on in that frame, or None;
    ``depth``: the hidden volume's reach behind the seen surface (m; None: the cloud's
    width across the view); ``completion``: 'mirror' guesses the hidden back by symmetry
    (cloud_solid.mirrored_solid) and lets contacts onto it; ``solids_dir``: where the
    solid is written. The rest as planner.plan, whose ``params`` this sets for the
    solid (cloud_params: the support is its table, no resting poses of its own);
    ``pick_pass`` runs its pick checks (picking/support_picks.pick_pass).
    Raises PlannerInputError on bad input.
    """
    params = params or PlannerParams()
    path = cloud_solid_file(points, viewpoint, solids_dir, support, depth, max_points,
                            completion)
    params = cloud_params(params, viewpoint, support, completion)
    return plan(hand, path, 1.0, params, workers=workers, cache_dir=cache_dir,
                progress=progress, should_stop=should_stop, cache_lists=cache_lists,
                pick_pass=pick_pass)
