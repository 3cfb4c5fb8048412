"""Convex decomposition of an object for the physics validation (CoACD), cached.

MuJoCo collides meshes as their convex hulls, so a concave object (a mug) must be given
as convex parts. ``coacd`` (Wei et al., SIGGRAPH 2022) computes them; the result is
cached under ``<cache>/convex/<key>.npz`` (key: mesh bytes, scale, threshold), written
atomically; an unreadable entry is recomputed. Vertices in metres, object frame.
"""
from __future__ import annotations

import hashlib
import io
import logging
from pathlib import Path

import numpy as np
import trimesh

from .grasp_list import atomic_write_bytes

THRESHOLD = 0.02  # CoACD concavity threshold (default 0.05): parts within ~2 % of the size
MAX_PARTS = 64
_log = logging.getLogger(__name__)


def _key(mesh: trimesh.Trimesh, threshold: float) -> str:
    digest = hashlib.sha256(f'coacd/1 {threshold} {MAX_PARTS}'.encode())
    digest.update(np.ascontiguousarray(mesh.vertices, dtype=np.float64).tobytes())
    digest.update(np.ascontiguousarray(mesh.faces, dtype=np.int64).tobytes())
    return digest.hexdigest()[:32]


def convex_parts(mesh: trimesh.Trimesh, cache_dir: Path | None = None,
                 threshold: float = THRESHOLD) -> list[trimesh.Trimesh]:
    """Convex parts of ``mesh`` (metres, object frame), from the cache when present."""
    path = cache_dir / 'convex' / f'{_key(mesh, threshold)}.npz' if cache_dir else None
    if path is not None and path.is_file() and not path.is_symlink():
        try:
            with np.load(path, allow_pickle=False) as data:
                count = int(data['count'])
                return [trimesh.Trimesh(data[f'v{i}'], data[f'f{i}'], process=False)
                        for i in range(count)]
        except (OSError, KeyError, ValueError) as exc:
            _log.warning('recomputing unreadable convex cache %s: %s', path, exc)
    import coacd
    coacd.set_log_level('error')
    found = coacd.run_coacd(coacd.Mesh(np.asarray(mesh.vertices), np.asarray(mesh.faces)),
                            threshold=threshold, max_convex_hull=MAX_PARTS, seed=0)
    parts = [trimesh.Trimesh(v, f, process=True).convex_hull for v, f in found]
    if path is not None:
        arrays = {'count': np.array(len(parts))}
        for i, p in enumerate(parts):
            arrays[f'v{i}'], arrays[f'f{i}'] = p.vertices, p.faces
        buffer = io.BytesIO()
        np.savez(buffer, **arrays)
        atomic_write_bytes(path, buffer.getvalue())
    return parts
