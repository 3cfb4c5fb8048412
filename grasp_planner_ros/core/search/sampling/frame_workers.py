"""The planner's frames over worker processes (fork), chunk by chunk, in frame order.

Each worker is a fork of the parent holding the built Planner; chunks of frames go to
the pool and their candidates and stage counts come back in order, so the list is the
same for any worker count.
"""
from __future__ import annotations

import multiprocessing
import os
import signal
from collections import Counter
from collections.abc import Sized
from typing import Protocol

import numpy  # noqa: F401  (its OpenBLAS is loaded before _BLAS looks for it)
from threadpoolctl import ThreadpoolController

from ...base.errors import PlanningStopped, StopCheck
from ..results import Candidate, Progress


class FramePlanner(Protocol):
    """What the workers run: the built Planner (planner.py, which calls run_frames)."""

    frames: Sized

    def run(self, frames: range, progress: Progress | None = None,
            should_stop: StopCheck | None = None) -> list[Candidate]:
        """Search ``frames`` (indices) in order; the grasps that passed every stage."""

    def counts(self) -> dict[str, int]:
        """Frames and grasps per stage since the counts were last reset (this process)."""

    def reset_counts(self) -> None:
        """Forget the counts (a worker's chunk counts only its own frames)."""


_WORKER: FramePlanner | None = None
# The BLAS libraries loaded, found once, at import (in the importing thread, before a
# host like the node starts its own): finding them walks the loaded libraries, which in
# a forked child, or beside another thread's dlopen, can wait on the loader's lock.
_BLAS = ThreadpoolController()


def one_blas_thread(controller: ThreadpoolController | None = None) -> None:
    """Run BLAS on one thread from now on, in a process that plans and nothing else.

    A pool worker, or the CLI: the planner's products are small, and the spinning
    threads cost (_start_worker). The libraries ``controller`` found (default: those
    loaded when this module was imported) are limited now; an OpenBLAS loaded later
    (scipy's, imported at first use) reads OPENBLAS_NUM_THREADS when it loads. Not for a
    host whose other threads may run BLAS.
    """
    os.environ['OPENBLAS_NUM_THREADS'] = '1'
    (controller or _BLAS).limit(limits=1, user_api='blas')


def _start_worker(controller: ThreadpoolController | None = None) -> None:
    """Start a pool worker: one BLAS thread, SIGTERM at its default and SIGINT ignored.

    ``controller``: the parent's BLAS libraries, found just before it forked (worker_pool).

    numpy's OpenBLAS starts a thread per core and keeps them spinning between products:
    with two workers on two cores the four threads left each worker a fraction of a core
    (horse, 5400 frames: 2.6 s on 2 workers, 1.1 s with one BLAS thread each). The
    one-worker run in the caller's process leaves its BLAS alone: changing the thread
    count while another of its threads runs BLAS (the node's) is not safe.
    A forked worker inherits its parent's handlers; the node's SIGTERM handler only sets
    an event, so the pool's terminate (a SIGTERM to each worker, also at the end of every
    run) left a worker blocked on the task queue alive and the parent waiting for it
    forever. Ctrl-C is the parent's to handle: it stops the pool.
    """
    one_blas_thread(controller)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_chunk(bounds: tuple[int, int]) -> tuple[list[Candidate], dict[str, int]]:
    assert _WORKER is not None
    _WORKER.reset_counts()
    found = _WORKER.run(range(*bounds))
    return found, _WORKER.counts()


def worker_pool(workers: int) -> multiprocessing.pool.Pool:
    """Fork ``workers`` planning processes (_start_worker), each on one BLAS thread.

    The parent's BLAS libraries are found here, in the calling thread before the fork:
    by now the planner's models are built, so scipy's, loaded at first use, is among them.
    """
    return multiprocessing.get_context('fork').Pool(
        workers, initializer=_start_worker, initargs=(ThreadpoolController(),))


def run_frames(planner: FramePlanner, workers: int, progress: Progress | None,
               should_stop: StopCheck | None = None) -> tuple[list[Candidate], dict[str, int]]:
    """All frames of the planner with ``workers`` processes; same result for any count."""
    total = len(planner.frames)
    if workers <= 1:
        found = planner.run(range(total), progress, should_stop)
        if progress is not None:
            progress(total, total, len(found))
        return found, planner.counts()
    global _WORKER
    _WORKER = planner
    chunk = max(50, min(500, total // (workers * 8) + 1))
    bounds = [(a, min(a + chunk, total)) for a in range(0, total, chunk)]
    found_all: list[Candidate] = []
    counts: Counter = Counter()
    done = 0
    with worker_pool(workers) as pool:
        for (found, c), (a, b) in zip(pool.imap(_run_chunk, bounds), bounds):
            if should_stop is not None and should_stop():
                pool.terminate()
                raise PlanningStopped(f'stopped after {done} of {total} frames')
            found_all += found
            counts.update(c)
            done += b - a
            if progress is not None:
                progress(done, total, len(found_all))
    _WORKER = None
    return found_all, dict(counts)
