"""``grasp-planner batch`` on a local Ray instance (2 CPUs), run as a user runs it.

Five meshes and a missing one: six index entries, five lists that pass the independent
checker and equal what ``plan`` gives alone, the missing mesh failed with its message;
a second run skips the pairs done and takes a fraction of the first; a worker killed
in the middle of a pair: Ray runs the pair again, nothing is left half-written; a
broken mesh fails in the worker with the planner's message.
"""
from __future__ import annotations

import json
import os
import secrets
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from grasp_planner_ros.batch.index import read_index
from grasp_planner_ros.core.lists.grasp_list import read_grasp_list
from grasp_planner_ros.core.objects.model import load_mesh
from grasp_planner_ros.core.search.planner import PlannerParams, plan

from ..conftest import SHARED_OBJECTS, SHIPPED_OBJECTS
from ..grasp_checker import GraspChecker

BIN = Path(sys.executable).parent
OPTIONS = {'positions': 10, 'orientations': 24}
OBJECTS = [('horse', SHARED_OBJECTS / 'horse.off', 1.0),
           ('bottle', SHARED_OBJECTS / 'bottle.off', 0.001),
           ('teapot', SHARED_OBJECTS / 'teapot.off', 0.001),
           ('mug', SHIPPED_OBJECTS / 'mug.obj', 1.0),
           ('box', SHIPPED_OBJECTS / 'box.stl', 1.0)]


def _catalogue(path: Path, objects: list, options: dict) -> Path:
    lines = ['hands: [sah_right]'] + [f'{k}: {v}' for k, v in options.items()] + ['objects:']
    lines += [f'  - {{id: {i}, mesh: {m}, scale: {s}}}' for i, m, s in objects]
    path.write_text('\n'.join(lines) + '\n')
    return path


def _batch(catalogue: Path, out: Path, cache: Path, workers: int = 2) -> subprocess.Popen:
    return subprocess.Popen([str(BIN / 'grasp-planner'), 'batch', str(catalogue), '--out',
                             str(out), '--workers', str(workers), '--cache-dir', str(cache),
                             '--no-progress'], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)


def _same_as_plan(listed, mesh: Path, scale: float, options: dict) -> None:
    alone = plan('sah_right', mesh, scale, PlannerParams(**options))
    got, want = listed.to_dict(), alone.to_dict()
    got.pop('stats'), want.pop('stats')
    assert got == want, f'{mesh.name}: the batch list differs from plan alone'


@pytest.fixture(scope='module')
def first_run(tmp_path_factory):
    folder = tmp_path_factory.mktemp('batch')
    objects = OBJECTS + [('ghost', folder / 'nowhere' / 'ghost.stl', 1.0)]
    catalogue = _catalogue(folder / 'catalogue.yaml', objects, OPTIONS)
    out, cache = folder / 'out', folder / 'cache'
    start = time.monotonic()
    proc = _batch(catalogue, out, cache)
    text, _ = proc.communicate(timeout=900)
    return {'catalogue': catalogue, 'out': out, 'cache': cache, 'code': proc.returncode,
            'text': text, 'seconds': time.monotonic() - start}


def test_five_done_one_failed_every_list_checked_and_equal_to_plan(first_run):
    out = first_run['out']
    assert first_run['code'] == 1, first_run['text']  # a pair failed
    assert '5 done now, 0 done before, 1 failed' in first_run['text'], first_run['text']
    lines = (out / 'index.jsonl').read_text().splitlines()
    assert len(lines) == 6
    entries = {json.loads(line)['object']: json.loads(line) for line in lines}
    cache = first_run['cache']  # the workers' cache: hand models only, the lists are in out
    assert list((cache / 'workspaces').glob('*.npz')) and not list(cache.glob('*.json'))
    ghost = entries.pop('ghost')
    assert ghost['status'] == 'failed' and ghost['grasps'] == 0
    assert 'ghost.stl' in ghost['error'] and 'cannot read the mesh file' in ghost['error']
    for object_id, mesh, scale in OBJECTS:
        entry = entries[object_id]
        assert entry['status'] == 'done' and entry['hand'] == 'sah_right', entry
        assert entry['list'] == f'sah_right/{object_id}.json' and entry['options'] == OPTIONS
        assert entry['mesh'] == str(mesh.resolve()) and entry['scale'] == scale
        listed = read_grasp_list(out / entry['list'])
        assert len(listed.grasps) == entry['grasps'] > 0, object_id
        assert listed.object['mesh'] == str(mesh.resolve())
        checker = GraspChecker(listed, load_mesh(mesh, scale))
        problems = {g.rank: checker.problems(g) for g in listed.grasps}
        assert {k: v for k, v in problems.items() if v} == {}, object_id
        _same_as_plan(listed, mesh, scale, OPTIONS)


def test_a_second_run_skips_what_is_done(first_run):
    out = first_run['out']
    before = {k: v for k, v in read_index(out).items() if v['status'] == 'done'}
    lists = {p: p.stat().st_mtime_ns for p in out.glob('*/*.json')}
    start = time.monotonic()
    proc = _batch(first_run['catalogue'], out, first_run['cache'])
    text, _ = proc.communicate(timeout=300)
    seconds = time.monotonic() - start
    assert proc.returncode == 1 and '0 done now, 5 done before, 1 failed' in text, text
    assert {k: v for k, v in read_index(out).items() if v['status'] == 'done'} == before
    assert {p: p.stat().st_mtime_ns for p in out.glob('*/*.json')} == lists  # untouched
    # Nothing to plan: no Ray start, no task; it takes under 30 % of the first run.
    assert seconds < 0.3 * first_run['seconds'], (seconds, first_run['seconds'])


def _plan_pair_pid() -> int | None:
    """Pid of a Ray worker running a pair (its process title is ray::plan_pair)."""
    for entry in Path('/proc').iterdir():
        if not entry.name.isdigit():
            continue
        try:
            if (entry / 'cmdline').read_bytes().startswith(b'ray::plan_pair'):
                return int(entry.name)
        except OSError:
            continue
    return None


def test_a_worker_killed_mid_pair_is_retried_and_nothing_is_half_written(tmp_path):
    broken = tmp_path / 'broken.stl'
    broken.write_bytes(b'solid x\n facet normal garbage\n' + os.urandom(300))
    options = {'positions': 30, 'orientations': 40}
    horse = SHARED_OBJECTS / 'horse.off'
    catalogue = _catalogue(tmp_path / 'catalogue.yaml',
                           [('horse', horse, 1.0), ('broken', broken, 1.0)], options)
    out = tmp_path / 'out'
    proc = _batch(catalogue, out, tmp_path / 'cache', workers=1)  # tasks in order: horse first
    killed = None
    deadline = time.monotonic() + 120
    while killed is None and proc.poll() is None and time.monotonic() < deadline:
        pid = _plan_pair_pid()
        if pid is not None:
            time.sleep(1.0)  # inside plan: imports done, planning
            os.kill(pid, signal.SIGKILL)
            killed = pid
        time.sleep(0.05)
    text, _ = proc.communicate(timeout=600)
    assert killed is not None, f'no plan_pair worker seen: {text}'
    assert proc.returncode == 1, text
    entries = read_index(out)
    assert entries[('sah_right', 'horse')]['status'] == 'done', text
    assert entries[('sah_right', 'broken')]['status'] == 'failed'
    assert 'broken.stl' in entries[('sah_right', 'broken')]['error']
    assert 'mesh has no triangles' in entries[('sah_right', 'broken')]['error']
    assert sorted(p.relative_to(out).as_posix() for p in out.rglob('*') if p.is_file()) == \
        ['index.jsonl', 'sah_right/horse.json']  # no partial or temporary file
    _same_as_plan(read_grasp_list(out / 'sah_right' / 'horse.json'), horse, 1.0, options)


def test_an_existing_cluster_by_address(tmp_path):
    """ray start --head (token authentication, 2 CPUs), then batch --address: the package
    is shipped to the cluster's workers (py_modules) and the lists come back."""
    ray = BIN / 'ray'
    with socket.socket() as s:
        s.bind(('127.0.0.1', 0))
        port = s.getsockname()[1]
    env = {**os.environ, 'RAY_AUTH_MODE': 'token', 'RAY_AUTH_TOKEN': secrets.token_hex(32)}
    started = subprocess.run([str(ray), 'start', '--head', '--num-cpus', '2', '--port',
                              str(port), '--node-ip-address', '127.0.0.1',
                              '--include-dashboard', 'false', '--disable-usage-stats'],
                             env=env, capture_output=True, text=True, timeout=120)
    try:
        assert started.returncode == 0, started.stdout + started.stderr
        options = {'positions': 8, 'orientations': 16}
        catalogue = _catalogue(tmp_path / 'catalogue.yaml',
                               [('mug', SHIPPED_OBJECTS / 'mug.obj', 1.0)], options)
        out = tmp_path / 'out'
        r = subprocess.run([str(BIN / 'grasp-planner'), 'batch', str(catalogue), '--out',
                            str(out), '--address', f'127.0.0.1:{port}', '--cache-dir',
                            str(tmp_path / 'cache'), '--no-progress'],
                           env=env, capture_output=True, text=True, timeout=600)
        assert r.returncode == 0, r.stdout + r.stderr
        assert read_index(out)[('sah_right', 'mug')]['status'] == 'done'
        _same_as_plan(read_grasp_list(out / 'sah_right' / 'mug.json'),
                      SHIPPED_OBJECTS / 'mug.obj', 1.0, options)
        wrong = {**env, 'RAY_AUTH_TOKEN': secrets.token_hex(32)}  # not the cluster's token
        r = subprocess.run([str(BIN / 'grasp-planner'), 'batch', str(catalogue), '--out',
                            str(tmp_path / 'other'), '--address', f'127.0.0.1:{port}',
                            '--no-progress'], env=wrong, capture_output=True, text=True,
                           timeout=300)
        assert r.returncode == 2 and 'cannot connect to the Ray cluster' in r.stderr, r.stderr
        assert 'Traceback' not in r.stderr
    finally:
        subprocess.run([str(ray), 'stop', '--force'], env=env, capture_output=True, timeout=120)
