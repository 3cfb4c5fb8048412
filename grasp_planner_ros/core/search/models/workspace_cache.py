"""A hand's models, computed once and cached: finger workspaces, reach maps, sweeps.

The finger workspaces (Algorithm 1 and the reach map), with them the hand's grasp
centre (workspace.grasp_centre, where frames are centred), and, for the fingers that
sweep, their closing sweeps (sweeps.py). Entries live in ``<cache>/workspaces/`` and
``<cache>/sweeps/``, ``<key>.npz`` (array_cache.py: checked by a SHA-256, confined to
their folder); the key covers the hand's files, its model fingerprint and the
parameters. A process keeps the last hand models it loaded in memory (a node's job
process or a benchmark plans again and again for one hand: reading and checking the
Allegro's 85 MB entry took about 0.09 s of each plan, the file in the page cache), keyed
by the entry file's identity (device, inode, size, modification time), so a rewritten
entry is read and checked again; an entry modified less than a second before it was read
is not kept (a rewrite in the same clock tick keeps its time).
"""
from __future__ import annotations

import dataclasses
import logging
import time
from collections import OrderedDict
from pathlib import Path

import numpy as np

from ...base.lazy import lazy_module
from ...hand.model import HandModel
from ...lists.array_cache import load_arrays, store_arrays
from ...lists.cache import cache_key
from .sweeps import SWEEP_COLUMNS, SWEEP_STEPS, SWEEP_VOXEL, FingerSweep, build_sweep
from .workspace import FingerWorkspace, ReachMap, WorkspaceParams, grasp_centre, hand_workspaces

spatial = lazy_module('scipy.spatial')

FORMAT = 'spheres+reach-map/7'  # change when the cached arrays change
_log = logging.getLogger(__name__)
HandModels = tuple[list[FingerWorkspace], np.ndarray]  # workspaces, grasp centre (m)
KEPT_MODELS = 2  # hand models a process keeps in memory, the first loaded go first
SETTLED_NS = 1_000_000_000  # an entry younger than this when read is not kept (ns)
_kept: OrderedDict[tuple, HandModels] = OrderedDict()


def _identity(path: Path) -> tuple | None:
    """Return what tells an entry file from any rewrite of it, or None (no such file)."""
    try:
        st = path.lstat()
    except OSError:
        return None
    return (str(path), st.st_dev, st.st_ino, st.st_size, st.st_mtime_ns)


def _keep(identity: tuple | None, models: HandModels) -> None:
    """Keep loaded models in memory, if their entry is settled (module doc), read-only."""
    if identity is None or time.time_ns() - identity[-1] < SETTLED_NS:
        return
    for w in models[0]:
        for a in (w.centres, w.radii,
                  *(getattr(w.reach, f.name) for f in dataclasses.fields(w.reach))):
            if isinstance(a, np.ndarray):
                a.flags.writeable = False
    models[1].flags.writeable = False
    _kept[identity] = models
    while len(_kept) > KEPT_MODELS:
        _kept.popitem(last=False)


def _key(hand: HandModel, params: WorkspaceParams) -> str:
    return cache_key(hand.source_files(), {'format': FORMAT, 'model': hand.fingerprint(),
                                           'params': dataclasses.astuple(params)})[:32]


def _workspaces(arrays: dict[str, np.ndarray], fingers: int) -> list[FingerWorkspace] | None:
    try:
        return [FingerWorkspace(arrays[f'c{i}'], arrays[f'r{i}'],
                                ReachMap(arrays[f'o{i}'], float(arrays[f'v{i}']),
                                         arrays[f'g{i}'], arrays[f'p{i}'], arrays[f'q{i}'],
                                         arrays[f'a{i}'], arrays[f'j{i}'], arrays[f's{i}']))
                for i in range(fingers)]
    except KeyError:
        return None


def load_hand_models(hand: HandModel, params: WorkspaceParams, cache_dir: Path | None
                     ) -> HandModels:
    """Algorithm 1 for every finger and the grasp centre (m, root frame), cached (npz).

    Computed once per hand and workspace parameters. A damaged, altered or symlinked
    entry is reported, recomputed and replaced. The models are shared: read them only.
    """
    path = cache_dir / 'workspaces' / f'{_key(hand, params)}.npz' if cache_dir else None
    identity = _identity(path) if path is not None else None
    kept = _kept.get(identity) if identity is not None else None
    if kept is not None:
        return kept
    arrays = load_arrays(path, 'workspace cache')
    if arrays is not None:
        found = _workspaces(arrays, len(hand.fingers))
        if found is not None and 'centre' in arrays:
            models = found, np.asarray(arrays['centre'], dtype=float)
            _keep(identity, models)
            return models
        _log.warning('recomputing workspace cache %s: arrays missing', path)
    workspaces = hand_workspaces(hand, params)
    centre = grasp_centre(workspaces)
    arrays = {'centre': centre}
    for i, w in enumerate(workspaces):
        m = w.reach
        arrays.update({f'c{i}': w.centres, f'r{i}': w.radii, f'o{i}': m.origin,
                       f'v{i}': np.array(m.voxel), f'g{i}': m.grid, f'p{i}': m.points,
                       f'q{i}': m.configs, f'a{i}': m.axes, f'j{i}': m.jacobians,
                       f's{i}': m.steps})
    store_arrays(path, arrays)
    return workspaces, centre


def load_workspaces(hand: HandModel, params: WorkspaceParams,
                    cache_dir: Path | None) -> list[FingerWorkspace]:
    """Algorithm 1 for every finger, computed once per hand and cached (load_hand_models)."""
    return load_hand_models(hand, params, cache_dir)[0]


SWEEP_FORMAT = 'first-touch-maps/1'  # change when the cached sweep arrays change


def load_sweeps(hand: HandModel, fingers: list[int], cache_dir: Path | None
                ) -> dict[int, FingerSweep]:
    """Return the closing sweeps (first-touch maps, sweeps.py) of ``fingers``, cached (npz).

    Built once per hand (about a second a finger); keyed like the workspaces.
    """
    key = cache_key(hand.source_files(), {'format': SWEEP_FORMAT, 'model': hand.fingerprint(),
                                          'fingers': list(fingers),
                                          'sweep': [SWEEP_STEPS, SWEEP_COLUMNS, SWEEP_VOXEL]})
    path = cache_dir / 'sweeps' / f'{key[:32]}.npz' if cache_dir else None
    arrays = load_arrays(path, 'sweep cache')
    if arrays is not None:
        try:
            return {i: _sweep(arrays, i) for i in fingers}
        except KeyError:
            _log.warning('recomputing sweep cache %s: arrays missing', path)
    sweeps = {i: build_sweep(hand, i) for i in fingers}
    arrays = {}
    for i, s in sweeps.items():
        arrays.update({f'{i}_links': np.array(s.links), f'{i}_origin': s.origin,
                       f'{i}_voxel': np.array(s.voxel), f'{i}_columns': np.array(len(s.configs))})
        for c in range(len(s.configs)):
            arrays.update({f'{i}_{c}_configs': s.configs[c], f'{i}_{c}_direction': s.direction[c],
                           f'{i}_{c}_first': s.first[c], f'{i}_{c}_link': s.link[c]})
        for k, surface in enumerate(s.surfaces):
            arrays[f'{i}_surface{k}'] = surface
    store_arrays(path, arrays)
    return sweeps


def _sweep(arrays: dict[str, np.ndarray], i: int) -> FingerSweep:
    links = tuple(str(n) for n in arrays[f'{i}_links'])
    columns = range(int(arrays[f'{i}_columns']))
    surfaces = [arrays[f'{i}_surface{k}'] for k in range(len(links))]
    return FingerSweep(i, links, [arrays[f'{i}_{c}_configs'] for c in columns],
                       [arrays[f'{i}_{c}_direction'] for c in columns],
                       [arrays[f'{i}_{c}_first'] for c in columns],
                       [arrays[f'{i}_{c}_link'] for c in columns],
                       arrays[f'{i}_origin'], float(arrays[f'{i}_voxel']), surfaces,
                       [spatial.cKDTree(p) for p in surfaces])
