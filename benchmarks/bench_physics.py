#!/usr/bin/env python3
"""Physics benchmark: how many of each shipped hand's best 30 grasps hold in MuJoCo.

For each hand and object (horse 70 x 72 frames, the others 60 x 60; shared/objects and
the shipped objects), the list is planned (cached hand models) with the paper's curvature
ranking over the full joint ranges, and with the defaults (robust ranking, ranking.py,
and the hand's joint-range margin: 10 % for the SAH and Allegro), and the best 30 of
each are replayed with the
DexGraspBench protocol (core/physics/protocol.py). Prints a markdown table (success
rates, validation seconds and grasps per second of the robust list); writes
out/bench_physics.json.
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

from grasp_planner_ros.core.base.resources import SHIPPED_OBJECTS
from grasp_planner_ros.core.hand.model import load_hand
from grasp_planner_ros.core.objects.model import load_mesh
from grasp_planner_ros.core.physics.convex import convex_parts
from grasp_planner_ros.core.physics.protocol import PhysicsValidator
from grasp_planner_ros.core.search.planner import PlannerParams, plan
from machine import machine_line  # noqa: E402 (benchmarks/ is on sys.path)

ROOT = Path(__file__).resolve().parents[1]
SHARED = ROOT.parent / 'shared' / 'objects'
OBJECTS = [('horse', SHARED / 'horse.off', 1.0, 70, 72),
           ('mug', SHIPPED_OBJECTS / 'mug.obj', 1.0, 60, 60),
           ('bottle', SHARED / 'bottle.off', 0.001, 60, 60),
           ('teapot', SHARED / 'teapot.off', 0.001, 60, 60),
           ('box', SHIPPED_OBJECTS / 'box.stl', 1.0, 60, 60),
           ('can', SHIPPED_OBJECTS / 'can.stl', 1.0, 60, 60)]
HANDS = ['sah_right', 'tri_finger', 'allegro_right', 'allegro_left', 'ability_right',
         'ability_left']


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument('--top', type=int, default=30)
    parser.add_argument('--cache-dir', default=str(ROOT / 'out' / 'bench_cache'))
    parser.add_argument('--hands', nargs='*', default=HANDS)
    args = parser.parse_args()
    print(machine_line() + '\n', flush=True)
    cache = Path(args.cache_dir)
    rows = []
    print('| hand | object | grasps (paper, full ranges / defaults) | best 30 hold (paper, '
          'full ranges) | best 30 hold (defaults) | validation s | grasps/s |')
    print('|---|---|---|---|---|---|---|')
    for hand_name in args.hands:
        hand = load_hand(hand_name)
        for name, path, scale, positions, orientations in OBJECTS:
            validator = PhysicsValidator(hand, convex_parts(load_mesh(path, scale), cache))
            held, sizes, counts, seconds = {}, {}, {}, 0.0
            for ranking, margin in (('paper', 0.0), ('robust', None)):
                result = plan(hand_name, path, scale,
                              PlannerParams(positions=positions, orientations=orientations,
                                            ranking=ranking, joint_margin=margin),
                              cache_dir=cache)
                sizes[ranking] = len(result.grasps)
                start = time.perf_counter()
                held[ranking] = sum(validator.validate(g).success
                                    for g in result.grasps[:args.top])
                seconds = time.perf_counter() - start
                counts[ranking] = min(args.top, len(result.grasps))
            row = {'hand': hand_name, 'object': name,
                   'grasps': f"{sizes['paper']} / {sizes['robust']}",
                   'validated': counts, 'held_paper': held['paper'],
                   'held_robust': held['robust'], 'seconds': round(seconds, 2),
                   'grasps_per_second': round(counts['robust'] / seconds, 2) if seconds else 0.0}
            rows.append(row)
            paper, robust = (f'{held[r]}/{counts[r]} ({held[r] / counts[r]:.0%})'
                             if counts[r] else '-' for r in ('paper', 'robust'))
            print(f"| {hand_name} | {name} | {row['grasps']} | {paper} | {robust} | "
                  f"{row['seconds']} | {row['grasps_per_second']} |", flush=True)
    out = ROOT / 'out' / 'bench_physics.json'
    out.parent.mkdir(exist_ok=True)
    out.write_text(json.dumps(rows, indent=1))


if __name__ == '__main__':
    main()
