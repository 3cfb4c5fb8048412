"""Frame workers: each runs BLAS on one thread (spinning threads starved two workers)."""
import os
import subprocess
import sys

import numpy as np
from threadpoolctl import threadpool_info

from grasp_planner_ros.core.search.sampling.frame_workers import worker_pool


def _blas_threads(_: int) -> dict[str, int]:
    return {pool['filepath']: pool['num_threads'] for pool in threadpool_info()
            if pool['user_api'] == 'blas'}


def test_a_worker_runs_blas_on_one_thread():
    """numpy's and scipy's OpenBLAS, scipy's loaded after the module (at first use)."""
    import scipy.linalg
    np.ones((2, 2)) @ np.ones((2, 2))  # numpy's OpenBLAS is loaded
    scipy.linalg.lu_factor(np.eye(2))
    parent = _blas_threads(0)
    assert len(parent) >= 2, f'numpy and scipy load no BLAS threadpoolctl can see: {parent}'
    with worker_pool(2) as pool:
        for threads in pool.map(_blas_threads, range(2)):
            assert threads.keys() == parent.keys() and set(threads.values()) == {1}, threads


def test_the_planning_command_runs_a_blas_loaded_later_on_one_thread():
    """one_blas_thread early (the CLI's, the job worker's), scipy's BLAS loaded after it."""
    code = ('from grasp_planner_ros.core.search.sampling.frame_workers import one_blas_thread\n'
            'one_blas_thread()\n'
            'import scipy.linalg\n'
            'from threadpoolctl import threadpool_info\n'
            'print(sorted({p["num_threads"] for p in threadpool_info() '
            'if p["user_api"] == "blas"}), len(threadpool_info()))\n')
    env = {k: v for k, v in os.environ.items() if k != 'OPENBLAS_NUM_THREADS'}
    out = subprocess.run([sys.executable, '-c', code], capture_output=True, text=True,
                         timeout=120, check=True, env=env).stdout.split()
    assert out[0] == '[1]' and int(out[1]) >= 2, out
