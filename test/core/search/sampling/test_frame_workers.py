"""Frame workers: each runs numpy's BLAS on one thread (spinning threads starved two workers)."""
import multiprocessing

import numpy as np
from threadpoolctl import threadpool_info

from grasp_planner_ros.core.search.sampling.frame_workers import _start_worker


def _blas_threads(_: int) -> list[int]:
    return [pool['num_threads'] for pool in threadpool_info() if pool['user_api'] == 'blas']


def test_a_worker_runs_blas_on_one_thread():
    np.ones((2, 2)) @ np.ones((2, 2))  # numpy's OpenBLAS is loaded
    assert _blas_threads(0), 'numpy loads no BLAS library threadpoolctl can see'
    with multiprocessing.get_context('fork').Pool(2, initializer=_start_worker) as pool:
        for threads in pool.map(_blas_threads, range(2)):
            assert threads and set(threads) == {1}
