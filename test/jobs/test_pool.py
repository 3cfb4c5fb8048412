"""The job processes, ROS-free: real worker processes, real plans and selections.

Each job's answer is compared with the same call made in this process; cancel, a past
deadline, bad input, a worker killed mid-job, a replacement that cannot start, a dead
worker whose socket another process holds open, a full pool and the host's own death
(SIGKILL) are each checked for what they must leave: an error, a replacement, no
process behind.
"""
from __future__ import annotations

import ctypes
import dataclasses
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from grasp_planner_ros.core.base.errors import PlannerInputError, PlanningStopped
from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.search.plan_keys import plan_key
from grasp_planner_ros.core.search.planner import PlannerParams, hand_grasp_centre, plan
from grasp_planner_ros.core.selection.environment import Environment, Obstacle
from grasp_planner_ros.core.selection.selector import GraspSelector, list_object_mesh
from grasp_planner_ros.jobs.pool import RESTART_DELAYS, JobFailed, JobPool
from grasp_planner_ros.jobs.tasks import PlanJob, SelectJob, WarmJob, WorkerSetup

from ..conftest import SHIPPED_OBJECTS
from ..processes import alive, descendants, wait_gone

BOX = SHIPPED_OBJECTS / 'box.stl'
SMALL = PlannerParams(positions=10, orientations=12)
LONG = PlannerParams(positions=300, orientations=300)  # minutes: stopped long before
LIMITS = (1_000_000, 1 << 30)
PIDFD_GETFD = 438  # the system call's number on x86-64 and arm64


@pytest.fixture(scope='module')
def cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp('jobs_cache')


@pytest.fixture(scope='module')
def pool(cache):
    jobs = JobPool(WorkerSetup('sah_right', 'arm6', str(cache), nice=5), 2)
    yield jobs
    jobs.close()


def test_a_plan_in_a_job_process_is_the_plan_of_this_process(pool, cache, tmp_path):
    seen: list = []
    remote = pool.run(PlanJob(str(BOX), 1.0, SMALL, 1, LIMITS), lambda *p: seen.append(p))
    local = plan('sah_right', BOX, 1.0, SMALL, cache_dir=tmp_path)
    assert len(remote.grasps) == len(local.grasps) > 0
    assert [g.to_dict() for g in remote.grasps] == [g.to_dict() for g in local.grasps]
    assert remote.stats['cache_key'] == plan_key(load_hand('sah_right'), BOX, 1.0, SMALL)
    assert seen and seen[-1][0] == seen[-1][1] == remote.stats['frames']
    assert [d for d, _, _ in seen] == sorted(d for d, _, _ in seen)
    workers = {p for p in pool.pids}
    assert os.getpid() not in workers and all(alive(p) for p in workers)
    assert all(os.getpriority(os.PRIO_PROCESS, p) >= 5 for p in workers)


def test_cancel_and_deadline_stop_a_computation_and_store_nothing(pool, cache):
    started = time.monotonic()
    seen: list = []
    with pytest.raises(PlanningStopped):
        pool.run(PlanJob(str(BOX), 1.0, LONG, 1, LIMITS), lambda *p: seen.append(p),
                 should_stop=lambda: bool(seen))
    assert time.monotonic() - started < 120.0 and seen[-1][0] < seen[-1][1]
    with pytest.raises(PlanningStopped):
        pool.run(PlanJob(str(BOX), 1.0, LONG, 1, LIMITS, deadline=time.monotonic() - 1.0))
    key = plan_key(load_hand('sah_right'), BOX, 1.0, LONG)
    assert not any(key in p.name for p in cache.rglob('*'))
    # The pool still works after both.
    assert pool.run(PlanJob(str(BOX), 1.0, SMALL, 1, LIMITS)).grasps


def test_bad_input_comes_back_as_the_planner_s_error(pool, tmp_path):
    missing = tmp_path / 'nope.stl'
    with pytest.raises(PlannerInputError, match='nope.stl: mesh file not found'):
        pool.run(PlanJob(str(missing), 1.0, SMALL, 1, LIMITS))


def test_a_selection_in_a_job_process_is_the_selection_of_this_process(pool, cache):
    grasps = pool.run(PlanJob(str(BOX), 1.0, SMALL, 1, LIMITS))
    key = grasps.stats['cache_key']
    pose = np.eye(4)
    pose[:3, 3] = (0.5, 0.0, 0.045)  # standing on the table (z = 0), 5 mm above it
    table = [Obstacle('plane', (0.0, 0.0, 1.0, 0.0))]
    job = SelectJob(key, grasps, 0.1, pose, table, 1000, False, None, 60.0)
    first = pool.run(job)
    for worker in pool.workers:  # every worker: the list travels to each once
        again = pool.run(dataclasses.replace(job, grasp_list=None) if key in worker.known
                         else job, on=worker)
        assert [s.rank for s in again.selection.grasps] == \
            [s.rank for s in first.selection.grasps]
    hand = load_hand('sah_right')
    local = GraspSelector(hand, grasps, hand_grasp_centre(hand, cache), 0.1,
                          object_mesh=list_object_mesh(grasps)).select(
        pose, Environment(table), 1000)
    assert [s.rank for s in first.selection.grasps] == [s.rank for s in local.grasps]
    assert [s.grasp.pre_grasp_positions for s in first.selection.grasps] == \
        [s.grasp.pre_grasp_positions for s in local.grasps]  # the postures checked
    assert 0 < len(local.grasps) < len(grasps.grasps)  # the table rules some out
    assert dict(first.selection.rejected) == dict(local.rejected)
    assert pool.run_everywhere(WarmJob(key, grasps)) == ['', '']  # arm6 loads


def test_a_worker_killed_mid_job_fails_that_job_and_is_replaced(pool):
    before = set(pool.pids)
    seen: list = []

    def kill_once_running(*p) -> None:
        if not seen:
            running = [w for w in pool.workers if w.job_id is not None]
            os.kill(running[0].pid, signal.SIGKILL)
        seen.append(p)
    with pytest.raises(JobFailed, match='ended with exit -9; it was replaced') as err:
        pool.run(PlanJob(str(BOX), 1.0, LONG, 1, LIMITS), kill_once_running)
    assert err.value.kind == 'died'
    assert len(pool.pids) == 2 and set(pool.pids) != before
    assert pool.run(PlanJob(str(BOX), 1.0, SMALL, 1, LIMITS)).grasps  # the pool serves on


def _wait_for(condition, seconds: float = 60.0) -> bool:
    deadline = time.monotonic() + seconds
    while not condition() and time.monotonic() < deadline:
        time.sleep(0.05)
    return condition()


def test_a_replacement_that_cannot_start_is_tried_again(cache, monkeypatch):
    """A start refused (as fork is at a process limit): tried again, then by the next request."""
    logged: list[str] = []
    jobs = JobPool(WorkerSetup('sah_right', 'arm6', str(cache), nice=5), 1, log=logged.append)
    refused: list[int] = []
    real = subprocess.Popen

    def refuse(times: int):
        def popen(*args, **kwargs):
            if len(refused) < times:
                refused.append(1)
                raise OSError(11, 'Resource temporarily unavailable')
            return real(*args, **kwargs)
        return popen
    try:
        # Refused once: the dead worker's own retry starts another, no request needed.
        first = jobs.pids[0]
        monkeypatch.setattr(subprocess, 'Popen', refuse(1))
        os.kill(first, signal.SIGKILL)
        assert _wait_for(lambda: len(jobs.pids) == 1 and jobs.pids[0] != first), logged
        assert len(refused) == 1 and any('Resource temporarily' in m for m in logged), logged
        # Refused every time: no worker, until the next request starts one.
        second = jobs.pids[0]
        refused.clear()
        monkeypatch.setattr(subprocess, 'Popen', refuse(1000))
        os.kill(second, signal.SIGKILL)
        assert _wait_for(lambda: any('next request tries again' in m for m in logged)), logged
        assert jobs.pids == [] and len(refused) == 1 + len(RESTART_DELAYS)
        monkeypatch.undo()
        assert jobs.run(PlanJob(str(BOX), 1.0, SMALL, 1, LIMITS)).grasps
        assert len(jobs.pids) == 1 and jobs.pids[0] not in (first, second)
    finally:
        monkeypatch.undo()
        jobs.close()


def _hold_socket_of(pid: int) -> int:
    """Copy the job worker's end of its socket into this process (pidfd_getfd, Linux 5.6).

    A process that holds it, as an orphan of the worker's group would, keeps the host
    from ever seeing the socket end when the worker dies.
    """
    libc = ctypes.CDLL(None, use_errno=True)
    fd = int(Path(f'/proc/{pid}/cmdline').read_bytes().split(b'\0')[3])  # worker FD NICE
    pidfd = os.pidfd_open(pid)
    try:
        copy = libc.syscall(PIDFD_GETFD, pidfd, fd, 0)
    finally:
        os.close(pidfd)
    if copy < 0:
        pytest.skip(f'pidfd_getfd refused here: {os.strerror(ctypes.get_errno())}')
    return copy


def test_a_dead_worker_whose_socket_stays_open_is_replaced(cache):
    jobs = JobPool(WorkerSetup('sah_right', 'arm6', str(cache), nice=5), 1)
    try:
        assert jobs.wait_ready(120)
        first = jobs.pids[0]
        held = _hold_socket_of(first)
        try:
            os.kill(first, signal.SIGKILL)
            # Noticed by the process check, not by the socket (held open here).
            assert _wait_for(lambda: len(jobs.pids) == 1 and jobs.pids[0] != first, 30)
            assert not alive(first)
            assert jobs.run(PlanJob(str(BOX), 1.0, SMALL, 1, LIMITS)).grasps
        finally:
            os.close(held)
    finally:
        jobs.close()


def test_a_full_pool_refuses_after_its_wait(cache):
    jobs = JobPool(WorkerSetup('sah_right', 'arm6', str(cache)), 1)
    try:
        seen: list = []
        stop = threading.Event()
        long = threading.Thread(target=lambda: pytest.raises(
            PlanningStopped, jobs.run, PlanJob(str(BOX), 1.0, LONG, 1, LIMITS),
            lambda *p: seen.append(p), stop.is_set))
        long.start()
        deadline = time.monotonic() + 120
        while not seen and time.monotonic() < deadline:
            time.sleep(0.05)
        with pytest.raises(JobFailed, match='all 1 job processes are busy') as err:
            jobs.run(PlanJob(str(BOX), 1.0, SMALL, 1, LIMITS), wait=0.5)
        assert err.value.kind == 'busy'
        stop.set()
        long.join(60)
        assert not long.is_alive()
    finally:
        jobs.close()


def test_close_ends_every_worker_and_its_frame_workers(cache):
    jobs = JobPool(WorkerSetup('sah_right', 'arm6', str(cache)), 2)
    seen: list = []
    runner = threading.Thread(target=lambda: pytest.raises(
        JobFailed, jobs.run, PlanJob(str(BOX), 1.0, LONG, 2, LIMITS),
        lambda *p: seen.append(p)))
    runner.start()
    deadline = time.monotonic() + 120
    while not seen and time.monotonic() < deadline:
        time.sleep(0.05)
    assert seen, 'the long plan never reported progress'
    below = descendants(os.getpid()) & (set(jobs.pids) | {
        k for p in jobs.pids for k in descendants(p)})
    assert len(below) >= 2 + 2  # two workers, two frame workers of the running plan
    jobs.close()
    runner.join(30)
    assert not runner.is_alive()
    assert wait_gone(below) == set()


HOST = """
import sys, time
from grasp_planner_ros.jobs.pool import JobPool
from grasp_planner_ros.jobs.tasks import WorkerSetup
jobs = JobPool(WorkerSetup('sah_right', 'arm6', sys.argv[1]), 2)
assert jobs.wait_ready(120)
print(' '.join(map(str, jobs.pids)), flush=True)
time.sleep(600)
"""


def test_workers_end_when_their_host_is_killed(cache):
    host = subprocess.Popen([sys.executable, '-c', HOST, str(cache)], stdout=subprocess.PIPE,
                            text=True)
    try:
        pids = {int(p) for p in host.stdout.readline().split()}
        assert len(pids) == 2 and all(alive(p) for p in pids)
        host.kill()
        host.wait()
        assert wait_gone(pids) == set()
    finally:
        if host.poll() is None:
            host.kill()
