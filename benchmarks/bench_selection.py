#!/usr/bin/env python3
"""Online selection benchmark: a 1000-grasp horse list (SAH), on a table by a wall.

The horse stands upright on the table, 8 cm from a wall.

Times to the first valid grasp and to all valid grasps, without an arm and with the
arm6 test arm (bases sampled in a ring around the object); medians of repeated runs.
"""
from __future__ import annotations

import logging
import statistics
import time
from pathlib import Path


import numpy as np

from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.search.planner import PlannerParams, hand_grasp_centre, plan
from grasp_planner_ros.core.selection.arm import ArmModel, ring_bases
from grasp_planner_ros.core.selection.environment import Environment, Obstacle, pose_matrix
from grasp_planner_ros.core.selection.selector import GraspSelector
from machine import machine_line  # noqa: E402 (benchmarks/ is on sys.path)

ROOT = Path(__file__).resolve().parents[1]
HORSE = ROOT.parent / 'shared' / 'objects' / 'horse.off'


def timed(fn, repeats: int) -> tuple[float, object]:
    """Median wall time (ms) of ``fn()`` and its last result."""
    times, result = [], None
    for _ in range(repeats):
        t0 = time.perf_counter()
        result = fn()
        times.append((time.perf_counter() - t0) * 1000)
    return statistics.median(times), result


def main() -> None:
    """Print a markdown table of the four timings."""
    print(machine_line() + '\n', flush=True)
    logging.getLogger('trimesh').setLevel(logging.ERROR)
    hand = load_hand('sah_right')
    grasps = plan(hand, HORSE, 1.0, PlannerParams(positions=160, orientations=140),
                  workers=2, cache_dir=ROOT / 'out' / 'cache')
    grasps.grasps = grasps.grasps[:1000]
    selector = GraspSelector(hand, grasps, hand_grasp_centre(hand), 0.1)
    # Upright (the mesh's y axis up) with its hooves on the table z = 0.
    half = np.sqrt(0.5)
    obj = pose_matrix([0.5, 0.0, 0.0766], [half, 0.0, 0.0, half], 'horse')
    env = Environment([Obstacle('plane', (0.0, 0.0, 1.0, 0.0)),
                       Obstacle('box', (0.02, 1.0, 1.0),
                                pose_matrix([0.5, 0.13, 0.5], [0, 0, 0, 1], 'wall'))])
    arm = ArmModel('arm6')
    bases = ring_bases(obj[:3, 3], 0.3, 0.9, 30)
    print(f'| case ({len(grasps.grasps)} grasps) | first valid (ms) | all valid (ms) | '
          f'valid |\n|---|---|---|---|')
    cases = (('no arm', {}), ('arm6, 30 ring bases', {'arm': arm, 'bases': bases}))
    for label, kwargs in cases:
        first, _ = timed(lambda: selector.select(obj, env, 1, **kwargs), 5)
        every, res = timed(lambda: selector.select(obj, env, None, **kwargs), 1)
        print(f'| {label} | {first:.1f} | {every:.0f} | {len(res.grasps)} |')


if __name__ == '__main__':
    main()
