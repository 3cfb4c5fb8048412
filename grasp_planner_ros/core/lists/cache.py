"""Grasp-list cache: one file per content hash of every input of a computation.

The key hashes the URDF bytes, the hand description bytes, the mesh bytes, the
scale, every planner parameter and the format and algorithm versions, so a change
to any of them computes a new list and an unchanged input loads the stored one.
An entry is a small wrapper (``format: grasp_planner_ros/cache_entry``, ``version``,
``sha256`` of the canonical JSON of the list, ``grasp_list``) written atomically
(grasp_list.atomic_write_text). An entry that is truncated, altered (checksum
mismatch), of a foreign version or otherwise invalid is reported in the log and
treated as absent, so it is recomputed and overwritten, never served. Only regular
files directly inside the folder are read: a symbolic link (which could point anywhere)
is refused the same way.
"""
from __future__ import annotations

import functools
import hashlib
import json
import logging
import os
from pathlib import Path
from typing import Any

from ..base.errors import PlannerInputError
from .grasp_list import VERSION, GraspList, atomic_write_text, from_dict

ALGORITHM_VERSION = 7  # bump when the planner gives other lists for the same inputs
ENTRY_FORMAT = 'grasp_planner_ros/cache_entry'
ENTRY_VERSION = 1
_log = logging.getLogger(__name__)


def cache_key(files: list[Path], values: dict[str, Any]) -> str:
    """SHA-256 hex digest of the files' bytes and the JSON of ``values``."""
    digest = hashlib.sha256()
    digest.update(f'grasp_list v{VERSION} algorithm v{ALGORITHM_VERSION}\n'.encode())
    for f in files:
        stat = Path(f).stat()
        digest.update(_file_digest(os.path.abspath(f), stat.st_mtime_ns, stat.st_size))
    digest.update(json.dumps(values, sort_keys=True, default=str).encode())
    return digest.hexdigest()


def confined_file(path: Path, folder: Path) -> bool:
    """Tell whether ``path`` is a regular file (not a symlink) directly inside ``folder``."""
    return (path.is_file() and not path.is_symlink()
            and path.resolve().parent == folder.resolve())


@functools.lru_cache(maxsize=256)
def _file_digest(path: str, mtime_ns: int, size: int) -> bytes:
    """SHA-256 of a file's bytes, remembered while its modification time and size hold."""
    return hashlib.sha256(Path(path).read_bytes()).digest()


class GraspCache:
    """A folder of ``<key>.json`` grasp lists."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder).expanduser()

    def path(self, key: str) -> Path:
        """Where the entry of ``key`` lives."""
        return self.folder / f'{key}.json'

    def load(self, key: str) -> GraspList | None:
        """Return the stored list, or None when absent or invalid (logged)."""
        path = self.path(key)
        if not path.exists() and not path.is_symlink():
            return None
        if not confined_file(path, self.folder):
            _log.warning('cache entry %s is not a regular file in %s: refused, recomputing',
                         path, self.folder)
            return None
        try:
            entry = json.loads(path.read_text())
            if not isinstance(entry, dict) or entry.get('format') != ENTRY_FORMAT:
                raise ValueError('not a cache entry')
            if entry.get('version') != ENTRY_VERSION:
                raise ValueError(f'foreign entry version {entry.get("version")!r}')
            doc = entry.get('grasp_list')
            if _checksum(doc) != entry.get('sha256'):
                raise ValueError('checksum mismatch (altered or corrupted)')
            return from_dict(doc, str(path))
        except (OSError, UnicodeDecodeError, ValueError, PlannerInputError) as exc:
            _log.warning('cache entry %s is invalid (%s): recomputing', path, exc)
            return None

    def store(self, key: str, grasp_list: GraspList) -> Path:
        """Write the entry (list and checksum) atomically and return its path."""
        path = self.path(key)
        doc = grasp_list.to_dict()
        entry = {'format': ENTRY_FORMAT, 'version': ENTRY_VERSION, 'sha256': _checksum(doc),
                 'grasp_list': doc}
        atomic_write_text(path, json.dumps(entry) + '\n')
        return path


def _checksum(doc: Any) -> str:
    """SHA-256 of the canonical JSON text of a document."""
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()
