"""The host side of the job workers: a fixed number of processes, each job on an idle one.

``JobPool(setup, size)`` starts ``size`` worker processes (worker.py) at once; ``run``
takes an idle one (waiting up to ``wait`` seconds, else JobFailed 'busy'), sends it the
job and waits for the answer in the calling thread: progress goes to ``progress`` in
that thread, ``should_stop`` is polled every 0.1 s and sends a cancel once it turns
True. The answer is returned; a worker's error is raised as the matching exception
(PlanningStopped, PlannerInputError, or JobFailed with the detail). A worker that dies
is replaced at once (a start that fails is logged and tried again, then at the next
request) and the job it ran fails with JobFailed (kind 'died'): an error, never a hang.
``close`` ends every worker (and so their own frame workers).
"""
from __future__ import annotations

import dataclasses
import itertools
import logging
import os
import queue
import signal
import socket
import subprocess
import sys
import threading
import time
from collections.abc import Callable
from multiprocessing.connection import Connection
from typing import Any

from ..core.base.errors import PlannerInputError, PlanningStopped, StopCheck
from .tasks import Progress, WorkerSetup

_log = logging.getLogger(__name__)
POLL_SECONDS = 0.1
RESTART_DELAYS = (1.0, 3.0)  # seconds before each further try to replace a dead worker
LIVENESS_SECONDS = 1.0  # how often a silent worker's process is checked (_Worker._read)


class JobFailed(Exception):
    """A job could not run or ended without an answer; ``kind`` says how.

    'busy' (no worker free in time), 'died' (its worker process ended), 'closed' (the
    pool is closing), 'internal' (an unexpected error inside the job: its type and text).
    """

    def __init__(self, kind: str, message: str) -> None:
        super().__init__(message)
        self.kind = kind


class _Worker:
    """One worker process and its socket; a reader thread sorts what it sends."""

    def __init__(self, setup: WorkerSetup, on_death: Callable[[_Worker], None]) -> None:
        host, child = socket.socketpair()
        self.proc = subprocess.Popen(
            [sys.executable, '-m', 'grasp_planner_ros.jobs.worker', str(child.fileno()),
             str(setup.nice)],
            pass_fds=(child.fileno(),), stdin=subprocess.DEVNULL, start_new_session=True)
        child.close()
        self.conn = Connection(host.detach())
        self.conn.send(setup)
        self.known: set[str] = set()  # keys of the lists this process holds
        self.job_id: int | None = None
        self.replies: queue.Queue = queue.Queue()
        self.ready = threading.Event()
        self.dead = False
        self._send_lock = threading.Lock()
        self._on_death = on_death
        threading.Thread(target=self._read, name=f'job-worker-{self.proc.pid}',
                         daemon=True).start()

    @property
    def pid(self) -> int:
        """The worker's process id."""
        return self.proc.pid

    def send(self, message: tuple) -> None:
        """Send a message; a worker that has gone is noticed by the reader thread."""
        with self._send_lock:
            try:
                self.conn.send(message)
            except OSError:
                pass

    def _read(self) -> None:
        """Sort the worker's messages until it ends, then report its death.

        It ends when its socket does, or when the process has exited though the socket
        stays open (checked every LIVENESS_SECONDS: a process of its group that outlived
        it holds the socket's other end), or on a message that cannot be read. Whatever
        ends the loop, the worker's group is killed, the worker reaped and its death
        reported: a reader that stopped silently left a killed worker unreplaced.
        """
        try:
            while True:
                try:
                    if not self.conn.poll(LIVENESS_SECONDS):
                        if self._exited():
                            break
                        continue
                    message = self.conn.recv()
                except (EOFError, OSError):
                    break
                if message[0] == 'ready':
                    self.ready.set()
                elif message[1] == self.job_id:
                    self.replies.put(message)
        finally:
            self.dead = True
            self.conn.close()
            self._kill_group()
            try:
                code = self.proc.wait(timeout=5.0)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                code = self.proc.wait()
            self._on_death(self)  # replaced before its job's error answer: "try again"
            self.replies.put(('died', self.job_id, code))

    def _exited(self) -> bool:
        """Whether the worker process has ended, without reaping it (its id stays taken)."""
        try:
            return os.waitid(os.P_PID, self.proc.pid,
                             os.WEXITED | os.WNOHANG | os.WNOWAIT) is not None
        except ChildProcessError:  # reaped already
            return True

    def _kill_group(self) -> None:
        """Kill every process left in the worker's group (it leads one: the pool's session).

        Before the worker is reaped, while the group's id cannot belong to anyone else.
        """
        if self.proc.returncode is not None:
            return
        try:
            os.killpg(self.proc.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass

    def close(self) -> None:
        """Shut the socket down: the worker sees its end and ends with its group.

        A shutdown, not a close: closing a descriptor that the reader thread is blocked
        on neither wakes that thread nor tells the peer.
        """
        try:
            sock = socket.socket(fileno=os.dup(self.conn.fileno()))
        except OSError:
            return  # closed already
        try:
            sock.shutdown(socket.SHUT_RDWR)
        except OSError:
            pass
        finally:
            sock.close()


class JobPool:
    """``size`` worker processes for heavy jobs (module doc); thread-safe."""

    def __init__(self, setup: WorkerSetup, size: int,
                 log: Callable[[str], None] | None = None) -> None:
        if size < 1:
            raise ValueError(f'a job pool needs at least one process, got {size}')
        self.setup = setup
        self._log = log or _log.warning
        self._ids = itertools.count(1)
        self._cond = threading.Condition()
        self._closing = False
        self._idle: list[_Worker] = []
        self.workers: list[_Worker] = []
        self.size = size
        with self._cond:
            for _ in range(size):
                self._start()

    def _start(self) -> None:
        """Start a worker and count it idle (with ``_cond`` held)."""
        worker = _Worker(self.setup, self._died)
        self.workers.append(worker)
        self._idle.append(worker)

    def _add(self) -> bool:
        """Start a worker (with ``_cond`` held); one that cannot start is logged, not raised.

        Returns whether it started. The pool has fewer workers until a later try
        (``_died``'s, or the next request's in ``_take``) starts the missing one.
        """
        try:
            self._start()
        except (OSError, subprocess.SubprocessError) as exc:
            self._log(f'could not start a job process ({exc})')
            return False
        return True

    def _died(self, worker: _Worker) -> None:
        """Replace a worker that ended: at once, else after each of RESTART_DELAYS (s).

        Called from the dead worker's reader thread (which waits out the delays) before
        its job gets the error answer; after the last failed try the next request tries.
        """
        with self._cond:
            if worker in self.workers:
                self.workers.remove(worker)
            if worker in self._idle:
                self._idle.remove(worker)
            if self._closing:
                return
            started = self._add()
            self._cond.notify_all()
        self._log(f'job process {worker.pid} ended (exit {worker.proc.returncode}); '
                  + ('another started' if started else 'trying again'))
        if started:
            return
        for delay in RESTART_DELAYS:
            time.sleep(delay)
            with self._cond:
                if self._closing or len(self.workers) >= self.size or self._add():
                    self._cond.notify_all()
                    return
        self._log('no job process started in its place; the next request tries again')

    @property
    def pids(self) -> list[int]:
        """Process ids of the workers now."""
        with self._cond:
            return [w.pid for w in self.workers]

    def wait_ready(self, timeout: float) -> bool:
        """Wait until every worker has loaded its models (True) or ``timeout`` s passed."""
        deadline = time.monotonic() + timeout
        for worker in list(self.workers):
            if not worker.ready.wait(max(0.0, deadline - time.monotonic())):
                return False
        return True

    def _take(self, wait: float | None, should_stop: StopCheck | None,
              on: _Worker | None) -> _Worker:
        deadline = None if wait is None else time.monotonic() + wait
        with self._cond:
            if not self._closing and len(self.workers) < self.size:
                self._add()  # a start that failed before: once per request
            while True:
                if self._closing:
                    raise JobFailed('closed', 'the job processes are shutting down')
                if on is not None and on.dead:
                    raise JobFailed('died', f'job process {on.pid} has ended')
                free = [w for w in self._idle if on is None or w is on]
                if free:
                    # The ready ones first: a replacement still loading answers later.
                    worker = next((w for w in free if w.ready.is_set()), free[0])
                    self._idle.remove(worker)
                    return worker
                left = None if deadline is None else deadline - time.monotonic()
                if (left is not None and left <= 0) or (should_stop and should_stop()):
                    busy = len(self.workers)
                    raise JobFailed('busy', f'all {busy} job processes are busy '
                                    '(parameter job_processes); try again later')
                self._cond.wait(POLL_SECONDS if left is None else min(left, POLL_SECONDS))

    def _give_back(self, worker: _Worker) -> None:
        with self._cond:
            worker.job_id = None
            if not worker.dead and worker in self.workers and not self._closing:
                self._idle.append(worker)
            self._cond.notify_all()

    def run(self, job: Any, progress: Progress | None = None,
            should_stop: StopCheck | None = None, wait: float | None = None,
            on: _Worker | None = None) -> Any:
        """Run ``job`` on an idle worker (``on``: that one) and return its answer (module doc).

        ``wait``: seconds to wait for a free worker (None: until one is free or
        ``should_stop``). A job with a ``key`` and a ``grasp_list`` sends the list only
        to a worker that does not hold it yet.
        """
        worker = self._take(wait, should_stop, on)
        try:
            job_id = next(self._ids)
            worker.job_id = job_id
            key = getattr(job, 'key', None)
            if key is not None and key in worker.known:
                job = dataclasses.replace(job, grasp_list=None)
            worker.send(('job', job_id, job))
            answer = self._wait(worker, job_id, progress, should_stop)
            if key is not None:
                worker.known.add(key)
            return answer
        finally:
            self._give_back(worker)

    def _wait(self, worker: _Worker, job_id: int, progress: Progress | None,
              should_stop: StopCheck | None) -> Any:
        cancelled = False
        while True:
            try:
                message = worker.replies.get(timeout=POLL_SECONDS)
            except queue.Empty:
                message = None
            if not cancelled and should_stop is not None and should_stop():
                worker.send(('cancel', job_id))
                cancelled = True
            if message is None:
                continue
            kind = message[0]
            if kind == 'progress':
                if progress is not None:
                    progress(*message[2])
            elif kind == 'done':
                return message[2]
            elif kind == 'error':
                self._raise(message[2], message[3])
            elif kind == 'died':
                if self._closing:
                    raise JobFailed('closed', 'the job processes are shutting down')
                replaced = ('it was replaced, try again' if len(self.workers) >= self.size
                            else 'none could be started in its place yet, try again later')
                raise JobFailed('died', f'the job process running this request (pid '
                                f'{worker.pid}) ended with exit {message[2]}; {replaced}')

    @staticmethod
    def _raise(kind: str, detail: Any) -> None:
        if kind == 'stopped':
            raise PlanningStopped(detail)
        if kind == 'input':
            raise PlannerInputError(*detail)
        raise JobFailed('internal', f'internal error: {detail}')

    def run_everywhere(self, job: Any, should_stop: StopCheck | None = None) -> list[Any]:
        """Run ``job`` once on every worker (one after the other); their answers."""
        answers = []
        for worker in list(self.workers):
            try:
                answers.append(self.run(job, should_stop=should_stop, on=worker))
            except JobFailed as exc:
                if exc.kind == 'closed' or (should_stop and should_stop()):
                    raise
        return answers

    def close(self, timeout: float = 3.0) -> None:
        """End every worker: close the sockets, wait up to ``timeout`` s, kill what is left."""
        with self._cond:
            self._closing = True
            workers = list(self.workers)
            self._cond.notify_all()
        for worker in workers:
            worker.close()
        deadline = time.monotonic() + timeout
        for worker in workers:
            try:
                worker.proc.wait(max(0.0, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                worker.proc.kill()
                worker.proc.wait()
