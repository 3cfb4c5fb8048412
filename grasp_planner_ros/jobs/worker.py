"""A job worker process: ``python -m grasp_planner_ros.jobs.worker FD NICE`` (pool.py).

FD is this process's end of a socket pair with its host. The host sends the
``WorkerSetup`` first, then ``('job', id, job)`` and ``('cancel', id)``; the worker
answers ``('ready', pid)`` once its models are loaded, then per job
``('progress', id, (done, total, found))`` (at most every 0.1 s) and one
``('done', id, result)`` or ``('error', id, kind, detail)``. Kinds: 'stopped' (cancel
or deadline: core.errors.PlanningStopped), 'input' ((subject, problem) of a
PlannerInputError), 'internal' (anything else, with its type).

Its life is the host's: it leads its own process group (the pool starts it in a new
session, so a terminal's Ctrl-C is the host's to handle), and when the socket closes
(the host closed the pool, exited, or was killed, SIGKILL included) it kills its group,
itself and the planner's frame workers with it: no process outlives the host.
"""
from __future__ import annotations

import os
import queue
import signal
import sys
import threading
import time
from multiprocessing.connection import Connection

from typing import TYPE_CHECKING

from ..core.base.errors import PlannerInputError, PlanningStopped

if TYPE_CHECKING:
    from .tasks import WorkerSetup

PROGRESS_SECONDS = 0.1


def _end_group() -> None:
    """Leave now, with every process of this worker's group (the frame workers)."""
    if os.getpgid(0) == os.getpid():
        os.killpg(0, signal.SIGKILL)
    os._exit(0)


class _Inbox:
    """Reads the host's messages in a thread: jobs queued, cancels flagged at once."""

    def __init__(self, conn: Connection) -> None:
        self.conn = conn
        self.jobs: queue.Queue = queue.Queue()
        self.current: int | None = None
        self.cancel = threading.Event()
        threading.Thread(target=self._read, name='inbox', daemon=True).start()

    def _read(self) -> None:
        while True:
            try:
                message = self.conn.recv()
            except (EOFError, OSError):
                _end_group()  # the host is gone or closed the pool
                return
            if message[0] == 'job':
                self.jobs.put(message)
            elif message[0] == 'cancel' and message[1] == self.current:
                self.cancel.set()


def serve(conn: Connection) -> None:
    """Run jobs from ``conn`` until the host closes it (module doc)."""
    from ..core.search.sampling.frame_workers import one_blas_thread
    from .tasks import WorkerState  # after main() took its niceness: the imports are heavy
    setup: WorkerSetup = conn.recv()
    one_blas_thread()  # a process that only plans: the small products run best on one thread
    inbox = _Inbox(conn)
    state = WorkerState(setup)
    conn.send(('ready', os.getpid()))
    while True:
        _, job_id, job = inbox.jobs.get()
        inbox.cancel.clear()
        inbox.current = job_id
        last = [0.0]

        def progress(done: int, total: int, found: int, job_id: int = job_id) -> None:
            now = time.monotonic()
            if now - last[0] >= PROGRESS_SECONDS or done >= total:
                last[0] = now
                conn.send(('progress', job_id, (done, total, found)))
        try:
            answer = ('done', job_id, state.run(job, progress, inbox.cancel.is_set))
        except PlanningStopped as exc:
            answer = ('error', job_id, 'stopped', str(exc))
        except PlannerInputError as exc:
            answer = ('error', job_id, 'input', (exc.subject, exc.problem))
        except Exception as exc:  # the worker answers every job, whatever happens in it
            answer = ('error', job_id, 'internal', f'{type(exc).__name__}: {exc}')
        inbox.current = None
        try:
            conn.send(answer)
        except OSError:
            raise
        except Exception as exc:  # an answer that pickle refuses
            conn.send(('error', job_id, 'internal', f'answer not sent: {exc}'))


def main(argv: list[str] | None = None) -> None:
    """Entry point: ``FD NICE``: serve the host on socket FD, at niceness NICE (0-19)."""
    argv = sys.argv[1:] if argv is None else argv
    os.nice(max(0, min(19, int(argv[1]))))  # first: every import after it yields to the host
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the host stops its workers
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    try:
        serve(Connection(int(argv[0])))
    except (EOFError, OSError):
        pass
    _end_group()


if __name__ == '__main__':
    main()
