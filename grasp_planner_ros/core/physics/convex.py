"""Convex decomposition of an object for the physics validation (CoACD), cached.

MuJoCo collides meshes as their convex hulls, so a concave object (a mug) must be given
as convex parts. ``coacd`` (Wei et al., SIGGRAPH 2022) computes them; the result is
cached under ``<cache>/convex/<key>.npz`` (key: mesh bytes, settings; array_cache.py:
checksummed, confined, written atomically); a damaged entry is recomputed. Vertices in
metres, in the mesh's frame. Concave hand link meshes use ``HAND_SETTINGS``: coarser
(parts within ~5 %) and a shorter search, about ten times faster (a full mesh hand such
as the Ability: ~40 s once, then cached).
"""
from __future__ import annotations

import hashlib
import logging
from pathlib import Path

import numpy as np
import trimesh

from ..lists.array_cache import load_arrays, store_arrays

THRESHOLD = 0.02  # CoACD concavity threshold (default 0.05): parts within ~2 % of the size
MAX_PARTS = 64
HAND_SETTINGS = {'max_convex_hull': 16, 'mcts_iterations': 20, 'mcts_max_depth': 2,
                 'mcts_nodes': 10, 'resolution': 500, 'preprocess_resolution': 30}
HAND_THRESHOLD = 0.05
_log = logging.getLogger(__name__)


def _key(mesh: trimesh.Trimesh, threshold: float, settings: dict) -> str:
    digest = hashlib.sha256(f'coacd/2 {threshold} {MAX_PARTS} {sorted(settings.items())}'
                            .encode())
    digest.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    digest.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    return digest.hexdigest()[:32]


def convex_parts(mesh: trimesh.Trimesh, cache_dir: Path | None = None,
                 threshold: float = THRESHOLD, settings: dict | None = None
                 ) -> list[trimesh.Trimesh]:
    """Convex parts of ``mesh`` (metres, its frame), from the cache when present.

    ``settings``: further run_coacd arguments (e.g. HAND_SETTINGS).
    """
    settings = dict(settings or {})
    path = cache_dir / 'convex' / f'{_key(mesh, threshold, settings)}.npz' if cache_dir \
        else None
    arrays = load_arrays(path, 'convex cache')
    if arrays is not None and 'count' in arrays:
        try:
            return [trimesh.Trimesh(arrays[f'v{i}'], arrays[f'f{i}'], process=False)
                    for i in range(int(arrays['count']))]
        except KeyError as exc:
            _log.warning('recomputing convex cache %s: missing array %s', path, exc)
    import coacd
    coacd.set_log_level('error')
    found = coacd.run_coacd(coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)),
                            threshold=threshold, seed=0,
                            **{'max_convex_hull': MAX_PARTS, **settings})
    parts = [trimesh.Trimesh(v, f, process=True).convex_hull for v, f in found]
    arrays = {'count': np.array(len(parts))}
    for i, p in enumerate(parts):
        arrays[f'v{i}'], arrays[f'f{i}'] = p.vertices, p.faces
    store_arrays(path, arrays)
    return parts
