"""plan() with worker processes: the same list as one worker, whatever signal handlers the
calling process installed (the node swallows SIGTERM: the pool's workers must not)."""
from __future__ import annotations

import subprocess
import sys
import textwrap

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
    print('ok')
''')


def test_two_workers_finish_and_match_one_under_the_nodes_sigterm_handler():
    r = subprocess.run([sys.executable, '-c', SCRIPT, str(SHIPPED_OBJECTS / 'box.stl')],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0 and 'ok' in r.stdout, r.stdout + r.stderr
