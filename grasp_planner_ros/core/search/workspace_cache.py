"""The finger workspaces of a hand (Algorithm 1 and the reach map), computed once, cached.

With them the hand's grasp centre (workspace.grasp_centre, where frames are centred).
Entries live in ``<cache>/workspaces/<key>.npz`` (array_cache.py: checked by a SHA-256,
confined to their folder); the key covers the hand's files, its model fingerprint and
the workspace parameters.
"""
from __future__ import annotations

import dataclasses
import logging
from pathlib import Path

import numpy as np

from ..hand.model import HandModel
from ..lists.array_cache import load_arrays, store_arrays
from ..lists.cache import cache_key
from .workspace import FingerWorkspace, ReachMap, WorkspaceParams, grasp_centre, hand_workspaces

FORMAT = 'spheres+reach-map/6'  # change when the cached arrays change
_log = logging.getLogger(__name__)


def _key(hand: HandModel, params: WorkspaceParams) -> str:
    return cache_key(hand.source_files(), {'format': FORMAT, 'model': hand.fingerprint(),
                                           'params': dataclasses.astuple(params)})[:32]


def _workspaces(arrays: dict[str, np.ndarray], fingers: int) -> list[FingerWorkspace] | None:
    try:
        return [FingerWorkspace(arrays[f'c{i}'], arrays[f'r{i}'],
                                ReachMap(arrays[f'o{i}'], float(arrays[f'v{i}']),
                                         arrays[f'g{i}'], arrays[f'p{i}'], arrays[f'q{i}'],
                                         arrays[f'a{i}'], arrays[f'j{i}']))
                for i in range(fingers)]
    except KeyError:
        return None


def load_hand_models(hand: HandModel, params: WorkspaceParams, cache_dir: Path | None
                     ) -> tuple[list[FingerWorkspace], np.ndarray]:
    """Algorithm 1 for every finger and the grasp centre (m, root frame), cached (npz).

    Computed once per hand and workspace parameters. A damaged, altered or symlinked
    entry is reported, recomputed and replaced.
    """
    path = cache_dir / 'workspaces' / f'{_key(hand, params)}.npz' if cache_dir else None
    arrays = load_arrays(path, 'workspace cache')
    if arrays is not None:
        found = _workspaces(arrays, len(hand.fingers))
        if found is not None and 'centre' in arrays:
            return found, np.asarray(arrays['centre'], dtype=float)
        _log.warning('recomputing workspace cache %s: arrays missing', path)
    workspaces = hand_workspaces(hand, params)
    centre = grasp_centre(workspaces)
    arrays = {'centre': centre}
    for i, w in enumerate(workspaces):
        m = w.reach
        arrays.update({f'c{i}': w.centres, f'r{i}': w.radii, f'o{i}': m.origin,
                       f'v{i}': np.array(m.voxel), f'g{i}': m.grid, f'p{i}': m.points,
                       f'q{i}': m.configs, f'a{i}': m.axes, f'j{i}': m.jacobians})
    store_arrays(path, arrays)
    return workspaces, centre


def load_workspaces(hand: HandModel, params: WorkspaceParams,
                    cache_dir: Path | None) -> list[FingerWorkspace]:
    """Algorithm 1 for every finger, computed once per hand and cached (load_hand_models)."""
    return load_hand_models(hand, params, cache_dir)[0]
