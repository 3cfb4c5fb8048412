"""plan() with worker processes: the same list as one worker (a support's own frames
included), whatever signal handlers the calling process installed (the node swallows
SIGTERM: the pool's workers must not); the cache key of a validated list; where
power-grasp frames are centred."""
from __future__ import annotations

import dataclasses
import subprocess
import sys
import textwrap

import numpy as np

from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.search import plan_keys
from grasp_planner_ros.core.search.params import PlannerParams
from grasp_planner_ros.core.search.planner import build_planner

from ...conftest import SHIPPED_OBJECTS

SCRIPT = textwrap.dedent('''
    import os, signal, sys, threading
    from grasp_planner_ros.core.search.planner import PlannerParams, plan
    signal.signal(signal.SIGTERM, lambda *_: None)  # what the node's handler amounts to
    params = PlannerParams(positions=10, orientations=20)
    one = plan('sah_right', sys.argv[1], 1.0, params, workers=1).to_dict()['grasps']
    for run in range(4):
        got = {}
        worker = threading.Thread(target=lambda: got.update(
            grasps=plan('sah_right', sys.argv[1], 1.0, params, workers=2).to_dict()['grasps']),
            daemon=True)
        worker.start()  # from a thread, as the node's precompute runs it
        worker.join(60)
        if worker.is_alive():
            print(f'run {run}: still waiting for its pool after 60 s', flush=True)
            os._exit(3)  # an exit would wait for the stuck pool too
        assert got['grasps'] == one and one, run
    low = PlannerParams(positions=4, orientations=8, supports=1)  # the support's own frames
    lists = [plan('sah_right', sys.argv[1], 1.0, low, workers=n) for n in (1, 2)]
    assert lists[0].stats['stages']['support_frame_grasps'] > 0
    assert lists[0].to_dict()['grasps'] == lists[1].to_dict()['grasps']
    print('ok')
''')


def test_two_workers_finish_and_match_one_under_the_nodes_sigterm_handler():
    r = subprocess.run([sys.executable, '-c', SCRIPT, str(SHIPPED_OBJECTS / 'box.stl')],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and 'ok' in r.stdout, r.stdout + r.stderr


def test_a_validated_list_is_keyed_by_the_replay_revision(monkeypatch):
    """Stored physics results follow the replay: a new revision is a new list; others stay."""
    hand, box = load_hand('sah_right'), SHIPPED_OBJECTS / 'box.stl'
    plain = PlannerParams(positions=4, orientations=4)
    checked = dataclasses.replace(plain, physics_top=3)
    key = plan_keys.plan_key
    before = key(hand, box, 1.0, plain), key(hand, box, 1.0, checked)
    monkeypatch.setattr(plan_keys, 'REPLAY_REVISION', plan_keys.REPLAY_REVISION + 1)
    after = key(hand, box, 1.0, plain), key(hand, box, 1.0, checked)
    assert before[0] == after[0] and before[1] != after[1]


def test_power_grasp_frames_centre_between_the_thumb_and_the_fingers(shared_cache, monkeypatch):
    """Every finger sweeping (the Ability): the frames put the point between the thumb's
    and the other fingers' workspaces on their positions, and the list's key says so;
    the SAH (fingertips placed by IK) keeps the paper's grasp centre and its key."""
    box = SHIPPED_OBJECTS / 'box.stl'
    params = PlannerParams(positions=4, orientations=4)
    ability = build_planner('ability_right', box, 1.0, params, shared_cache)
    means = [w.centres.mean(axis=0) for w in ability.workspaces]
    between = (means[0] + np.mean(means[1:], axis=0)) / 2
    np.testing.assert_allclose(ability.frames.grasp_centre, between, atol=1e-12)
    # The paper's centre sits nearer the one-motor fingers: 1.8 cm from it here.
    assert np.linalg.norm(ability.centre - between) > 0.01
    sah = build_planner('sah_right', box, 1.0, params, shared_cache)
    np.testing.assert_allclose(sah.frames.grasp_centre, sah.centre, atol=0)
    keys = [plan_keys.plan_key(p.hand, box, 1.0, params) for p in (ability, sah)]
    monkeypatch.setattr(plan_keys, 'power_grasps', lambda hand, sweeping: False)
    assert plan_keys.plan_key(ability.hand, box, 1.0, params) != keys[0]
    assert plan_keys.plan_key(sah.hand, box, 1.0, params) == keys[1]
