"""Grasp-list cache: one file per content hash of every input of a computation.

The key hashes the URDF bytes, the hand description bytes, the mesh bytes, the
scale, every planner parameter and the format and algorithm versions, so a change
to any of them computes a new list and an unchanged input loads the stored one.
Entries are written atomically (grasp_list.atomic_write_text); an entry that does
not parse or validate is reported and treated as absent.
"""
from __future__ import annotations

import hashlib
import json
import logging
from pathlib import Path
from typing import Any

from .errors import PlannerInputError
from .grasp_list import VERSION, GraspList, read_grasp_list, write_grasp_list

ALGORITHM_VERSION = 1
_log = logging.getLogger(__name__)


def cache_key(files: list[Path], values: dict[str, Any]) -> str:
    """SHA-256 hex digest of the files' bytes and the JSON of ``values``."""
    digest = hashlib.sha256()
    digest.update(f'grasp_list v{VERSION} algorithm v{ALGORITHM_VERSION}\n'.encode())
    for f in files:
        digest.update(hashlib.sha256(Path(f).read_bytes()).digest())
    digest.update(json.dumps(values, sort_keys=True, default=str).encode())
    return digest.hexdigest()


class GraspCache:
    """A folder of ``<key>.json`` grasp lists."""

    def __init__(self, folder: str | Path) -> None:
        self.folder = Path(folder).expanduser()

    def path(self, key: str) -> Path:
        """Where the entry of ``key`` lives."""
        return self.folder / f'{key}.json'

    def load(self, key: str) -> GraspList | None:
        """Return the stored list, or None when absent or unreadable (logged)."""
        path = self.path(key)
        if not path.is_file():
            return None
        try:
            return read_grasp_list(path)
        except PlannerInputError as exc:
            _log.warning('ignoring unreadable cache entry %s', exc)
            return None

    def store(self, key: str, grasp_list: GraspList) -> Path:
        """Write the entry atomically and return its path."""
        path = self.path(key)
        write_grasp_list(grasp_list, path)
        return path
