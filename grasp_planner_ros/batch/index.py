"""The batch output folder: one grasp list per (hand, object) pair and ``index.jsonl``.

``DIR/<hand name>/<object id>.json``: the list, written atomically (never half-written).
``DIR/index.jsonl``: one JSON object per finished pair, appended after its list is in
place and flushed to disk: ``hand`` (as the catalogue gives it), ``hand_name``,
``object``, ``status`` ("done" or "failed"), ``grasps``, ``seconds``, ``list`` (path
relative to DIR), ``error`` (failed only), ``mesh``, ``scale`` and ``options`` (the
planner options, so the node can serve the list with the parameters it was made with).
A pair may appear more than once (a failure, then a success on a later run): the last
line counts. A line cut by a crash is ignored, so the pair is done again.
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

INDEX = 'index.jsonl'
STATUSES = ('done', 'failed')


def list_path(hand_name: str, object_id: str) -> str:
    """Return the list's path relative to the output folder."""
    return f'{hand_name}/{object_id}.json'


def read_index(folder: str | Path) -> dict[tuple[str, str], dict[str, Any]]:
    """Return the last entry per (hand, object) of ``folder``'s index (empty if none).

    Lines that are not complete JSON objects with a known status (a write cut by a
    crash) are skipped.
    """
    path = Path(folder) / INDEX
    if not path.is_file():
        return {}
    entries: dict[tuple[str, str], dict[str, Any]] = {}
    for line in path.read_text(errors='replace').splitlines():
        try:
            entry = json.loads(line)
        except json.JSONDecodeError:
            continue
        if isinstance(entry, dict) and entry.get('status') in STATUSES \
                and isinstance(entry.get('hand'), str) and isinstance(entry.get('object'), str):
            entries[(entry['hand'], entry['object'])] = entry
    return entries


def is_done(folder: str | Path, entry: dict[str, Any] | None) -> bool:
    """Whether an index entry says done and its list file is there."""
    return (entry is not None and entry.get('status') == 'done'
            and isinstance(entry.get('list'), str) and (Path(folder) / entry['list']).is_file())


def append_entry(folder: str | Path, entry: dict[str, Any]) -> None:
    """Append one entry to the index as a single line, flushed to disk.

    A previous line cut by a crash (no final newline) is ended first, so the new entry
    stays readable.
    """
    path = Path(folder) / INDEX
    line = json.dumps(entry, sort_keys=True) + '\n'
    with open(path, 'ab') as f:
        if f.tell() > 0:
            with open(path, 'rb') as r:
                r.seek(-1, os.SEEK_END)
                if r.read(1) != b'\n':
                    line = '\n' + line
        f.write(line.encode())
        f.flush()
        os.fsync(f.fileno())
