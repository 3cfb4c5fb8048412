"""Cache entries of numpy arrays (npz) that are checked before use: workspaces, convex parts.

An entry is ``<cache>/<kind>/<key>.npz`` holding the arrays and a SHA-256 over their
names, dtypes, shapes and bytes. It is used only when it is a regular file directly in
its folder (no symbolic link on the way) and the checksum matches; anything else
(truncated, bit-flipped, foreign, a link) is reported and the caller recomputes. Writes
are atomic and replace a planted link instead of writing through it.
"""
from __future__ import annotations

import hashlib
import io
import logging
import zipfile
import zlib
from pathlib import Path

import numpy as np

from .cache import confined_file
from .grasp_list import atomic_write_bytes

_log = logging.getLogger(__name__)


def arrays_digest(arrays: dict[str, np.ndarray]) -> str:
    """Return the SHA-256 of named arrays: names, dtypes, shapes and bytes, in name order."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f'{name}|{a.dtype.str}|{a.shape}|'.encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _read(path: Path) -> dict[str, np.ndarray]:
    """Read an entry's arrays; ValueError when it is damaged in any way."""
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays = {name: data[name] for name in data.files}
    except (OSError, EOFError, KeyError, ValueError, zipfile.BadZipFile, zlib.error) as exc:
        raise ValueError(f'unreadable ({type(exc).__name__}: {exc})') from None
    digest = arrays.pop('sha256', None)
    if digest is None or str(digest) != arrays_digest(arrays):
        raise ValueError('checksum mismatch (altered or damaged)')
    return arrays


def load_arrays(path: Path | None, what: str) -> dict[str, np.ndarray] | None:
    """Return the arrays of a sound entry, or None (absent, or refused with a warning).

    ``what`` names the cache in the warning, e.g. 'workspace cache'.
    """
    if path is None or not (path.exists() or path.is_symlink()):
        return None
    if path.parent.is_symlink() or not confined_file(path, path.parent):
        _log.warning('refusing %s %s: not a regular file in the cache folder (a symbolic '
                     'link?)', what, path)
        return None
    try:
        return _read(path)
    except ValueError as exc:
        _log.warning('recomputing %s %s: %s', what, path, exc)
        return None


def store_arrays(path: Path | None, arrays: dict[str, np.ndarray]) -> None:
    """Write an entry atomically with its checksum (nothing when ``path`` is None)."""
    if path is None or path.parent.is_symlink():
        return
    buffer = io.BytesIO()
    np.savez(buffer, **arrays, sha256=np.array(arrays_digest(arrays)))
    if path.is_symlink():
        path.unlink()  # replace the link itself, never write through it
    atomic_write_bytes(path, buffer.getvalue())
