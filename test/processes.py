"""Processes as /proc shows them: alive (zombies are not), descendants, waiting for an end.

Read from /proc, not from the code under test, so that a test of "no process left
behind" does not trust the pool's own bookkeeping.
"""
from __future__ import annotations

import time
from pathlib import Path


def alive(pid: int) -> bool:
    """The process exists and is not a zombie."""
    try:
        stat = Path(f'/proc/{pid}/stat').read_text()
    except (FileNotFoundError, ProcessLookupError):
        return False
    return stat.rsplit(')', 1)[1].split()[0] != 'Z'


def _parent(stat: str) -> int:
    """The parent process id (field 4) of a /proc/PID/stat text."""
    return int(stat.rsplit(')', 1)[1].split()[1])


def children(pid: int) -> set[int]:
    """The live direct children of ``pid``, by each process's parent id in /proc.

    Not /proc/PID/task/*/children: that lists each thread's own children, and a child
    whose forking thread ends moves to another thread's list; a read in between misses
    it (a job process started by the pool's reader thread, which ends right after).
    """
    found: set[int] = set()
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            stat = (entry / 'stat').read_text()
        except (FileNotFoundError, ProcessLookupError):
            continue
        if _parent(stat) == pid and stat.rsplit(')', 1)[1].split()[0] != 'Z':
            found.add(int(entry.name))
    return found


def descendants(pid: int) -> set[int]:
    """Every process below ``pid``: children, theirs, and so on."""
    found: set[int] = set()
    todo = [pid]
    while todo:
        kids = children(todo.pop()) - found
        found |= kids
        todo += kids
    return found


def wait_gone(pids: set[int], timeout: float = 20.0) -> set[int]:
    """Wait until none of ``pids`` is alive; return those still alive at the timeout."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not any(alive(p) for p in pids):
            return set()
        time.sleep(0.1)
    return {p for p in pids if alive(p)}
